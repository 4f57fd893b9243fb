/* gen_check.c - qmb-gen: the self-check, before anything is written.
 *
 * At seeded random configurations (free-joint pose, hinges within their
 * ranges, unmeasured hinges at their reference, tied joints through their
 * equality) the table's forward kinematics - as qmb_model.h defines them -
 * must give MuJoCo's (mj_kinematics) pose of every estimated body, IMU and
 * contact site, and its centre of mass MuJoCo's subtree_com of the root,
 * within GEN_CHECK_TOL. Joints merged approximately (--axis-tol) are checked
 * in their exact form (hinge origins on their axes); the table as written
 * is measured as well and its errors are reported, not refused.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "gen.h"

static unsigned long long chk_rng = 0x2545f4914f6cdd1dULL;

static double chk_urand(void) {
  chk_rng ^= chk_rng >> 12;
  chk_rng ^= chk_rng << 25;
  chk_rng ^= chk_rng >> 27;
  return (double)((chk_rng * 2685821657736338717ULL) >> 11) * (1.0 / 9007199254740992.0);
}

static void chk_hinge(double q[4], const g_hinge *h, const double *enc) {
  double ang, s, hq[4];
  if (h->jid < 0 || h->encoder < 0) return; /* fixed, or unmeasured: angle 0 */
  ang = h->scale * (enc[h->encoder] + h->offset);
  s = sin(0.5 * ang);
  hq[0] = cos(0.5 * ang);
  hq[1] = s * h->axis[0];
  hq[2] = s * h->axis[1];
  hq[3] = s * h->axis[2];
  qt_quat_mul(q, q, hq);
}

static void random_config(const gen *g, mjData *d) {
  const mjModel *m = g->m;
  int j, k, e;
  mju_copy(d->qpos, m->qpos0, m->nq);
  for (j = 0; j < m->njnt; j++) {
    int adr = m->jnt_qposadr[j];
    if (m->jnt_type[j] == mjJNT_FREE) {
      double q[4];
      for (k = 0; k < 3; k++) d->qpos[adr + k] = chk_urand() - 0.5;
      for (k = 0; k < 4; k++) q[k] = chk_urand() - 0.5;
      q_normalize(q);
      for (k = 0; k < 4; k++) d->qpos[adr + 3 + k] = q[k];
    } else if (m->jnt_type[j] == mjJNT_HINGE) {
      double lo = -3.0, hi = 3.0;
      if (m->jnt_limited[j]) {
        lo = (double)m->jnt_range[2 * j];
        hi = (double)m->jnt_range[2 * j + 1];
      }
      d->qpos[adr] = lo + (hi - lo) * chk_urand();
    }
  }
  for (j = 0; j < m->njnt; j++) {
    g_hinge h;
    if (m->jnt_type[j] != mjJNT_HINGE) continue;
    gen_hinge_encoder(g, j, &h, 0);
    if (h.encoder < 0) d->qpos[m->jnt_qposadr[j]] = m->qpos0[m->jnt_qposadr[j]];
  }
  for (e = 0; e < m->neq; e++) {
    const mjtNum *c = m->eq_data + (size_t)e * mjNEQDATA;
    int j1 = m->eq_obj1id[e], j2 = m->eq_obj2id[e];
    double x;
    if (m->eq_type[e] != mjEQ_JOINT || !m->eq_active[e] || j2 < 0) continue;
    x = (double)(d->qpos[m->jnt_qposadr[j2]] - m->qpos0[m->jnt_qposadr[j2]]);
    if (c[2] != 0 || c[3] != 0 || c[4] != 0) continue;
    d->qpos[m->jnt_qposadr[j1]] = m->qpos0[m->jnt_qposadr[j1]] + c[0] + c[1] * x;
  }
}

/* the table's body poses (exact: approximated joints in their exact form) */
static void table_fk(const gen *g, int exact, const double *enc, double (*bp)[3], double (*bq)[4]) {
  int j, h, k;
  for (j = 0; j < g->njoint; j++) {
    const g_joint *J = &g->joint[j];
    int ex = exact && J->form == G_JOINT_APPROX;
    const double *pp = ex ? J->ex_pos_parent : J->pos_parent;
    const double *pc = ex ? J->ex_pos_child : J->pos_child;
    double q[4], qc[4], v[3], anc[3];
    int a = J->parent, b = J->child;
    qt_quat_mul(q, bq[a], J->quat_parent);
    q_rot(anc, bq[a], pp);
    for (h = 0; h < J->nhinge; h++) {
      const double *hp = ex ? J->ex_hinge_pos[h] : J->hinge[h].pos;
      q_rot(v, q, hp);
      for (k = 0; k < 3; k++) anc[k] += v[k];
      chk_hinge(q, &J->hinge[h], enc);
    }
    qt_quat_conj(qc, J->quat_child);
    qt_quat_mul(bq[b], q, qc);
    q_rot(v, bq[b], pc);
    for (k = 0; k < 3; k++) bp[b][k] = bp[a][k] + anc[k] - v[k];
  }
}

static double dist3(const double a[3], const mjtNum *b) {
  double d[3] = {a[0] - (double)b[0], a[1] - (double)b[1], a[2] - (double)b[2]};
  return v_norm(d);
}

/* MuJoCo's pose of a site used by the table */
static void site_ref(const gen *g, const mjData *d, const g_site *s, double p[3], double q[4]) {
  int k;
  if (s->kind == G_SITE_MODEL) {
    mjtNum xq[4];
    for (k = 0; k < 3; k++) p[k] = (double)d->site_xpos[3 * s->id + k];
    mju_mat2Quat(xq, d->site_xmat + 9 * s->id);
    for (k = 0; k < 4; k++) q[k] = (double)xq[k];
  } else {
    for (k = 0; k < 3; k++) p[k] = (double)d->xpos[3 * s->mjbody + k];
    for (k = 0; k < 4; k++) q[k] = (double)d->xquat[4 * s->mjbody + k];
    q_normalize(q);
    pose_mul(p, q, s->lpos, s->lquat);
  }
  (void)g;
}

/* a site's errors: position, orientation */
static void site_err(const gen *g, const mjData *d, const g_site *s, double (*bp)[3],
                     double (*bq)[4], double *ep, double *eq) {
  double p[3], q[4], rp[3], rq[4], v[3];
  int k;
  site_ref(g, d, s, rp, rq);
  memcpy(p, bp[s->body], sizeof p);
  memcpy(q, bq[s->body], sizeof q);
  q_rot(v, q, s->pos);
  for (k = 0; k < 3; k++) p[k] += v[k];
  qt_quat_mul(q, q, s->quat);
  for (k = 0; k < 3; k++) v[k] = p[k] - rp[k];
  *ep = v_norm(v);
  /* site_xmat -> quat loses a little: 1e-9 is still far above it */
  *eq = q_angle_between(q, rq);
}

static double maxd(double a, double b) { return a > b ? a : b; }

/* the table's forward kinematics of one configuration */
typedef struct check_buf_ {
  double (*bp)[3], (*bq)[4]; /* estimated bodies */
  double (*kp)[3], (*kq)[4]; /* kinematic links */
  double *enc;
} check_buf;

/* the table's bodies against MuJoCo's: the largest position and rotation
 * errors into *ep, *eq; their mass-weighted CoMs added to com, *mass */
static void body_errors(const gen *g, const mjData *d, const check_buf *w, double *ep, double *eq,
                        double com[3], double *mass) {
  double v[3];
  for (int i = 0; i < g->nbody; i++) {
    const g_body *B = &g->body[i];
    double xq[4];
    *ep = maxd(*ep, dist3(w->bp[i], d->xpos + 3 * B->bid));
    for (int k = 0; k < 4; k++) xq[k] = (double)d->xquat[4 * B->bid + k];
    *eq = maxd(*eq, q_angle_between(w->bq[i], xq));
    q_rot(v, w->bq[i], B->ipos);
    for (int k = 0; k < 3; k++) com[k] += B->mass * (w->bp[i][k] + v[k]);
    *mass += B->mass;
  }
}

/* the kinematic links' poses and their mass-weighted CoMs added to com */
static void kin_com(const gen *g, const check_buf *w, double com[3], double *mass) {
  double v[3];
  for (int i = 0; i < g->nkin; i++) {
    const g_kin *K = &g->kin[i];
    const double *pp = K->parent < 0 ? w->bp[K->body] : w->kp[K->parent];
    const double *pq = K->parent < 0 ? w->bq[K->body] : w->kq[K->parent];
    q_rot(v, pq, K->pos);
    for (int k = 0; k < 3; k++) w->kp[i][k] = pp[k] + v[k];
    qt_quat_mul(w->kq[i], pq, K->quat);
    chk_hinge(w->kq[i], &K->hinge, w->enc);
    q_rot(v, w->kq[i], K->ipos);
    for (int k = 0; k < 3; k++) com[k] += K->mass * (w->kp[i][k] + v[k]);
    *mass += K->mass;
  }
}

/* one configuration (in d) through the table's exact or as-written
 * kinematics; the errors against MuJoCo into g->check */
static void check_pass(gen *g, const mjData *d, const check_buf *w, int exact, int approx) {
  g_check *c = &g->check;
  double ep = 0, eq = 0, ec, com[3] = {0, 0, 0}, mass = 0, sp, sq;
  for (int k = 0; k < 3; k++) w->bp[0][k] = (double)d->xpos[3 * g->root + k];
  for (int k = 0; k < 4; k++) w->bq[0][k] = (double)d->xquat[4 * g->root + k];
  table_fk(g, exact, w->enc, w->bp, w->bq);
  body_errors(g, d, w, &ep, &eq, com, &mass);
  kin_com(g, w, com, &mass);
  for (int k = 0; k < 3; k++) com[k] = com[k] / mass;
  ec = dist3(com, d->subtree_com + 3 * g->root);
  if (g->nimu) {
    site_err(g, d, &g->imu.site, w->bp, w->bq, &sp, &sq);
    ep = maxd(ep, sp);
    eq = maxd(eq, sq);
    if (!exact || !approx) c->imu = maxd(c->imu, sp);
  }
  for (int i = 0; i < g->ncontact; i++) {
    site_err(g, d, &g->contact[i].site, w->bp, w->bq, &sp, &sq);
    ep = maxd(ep, sp);
    eq = maxd(eq, sq);
    if (!exact || !approx) c->sole = maxd(c->sole, sp);
  }
  if (exact) {
    c->exact_pos = maxd(c->exact_pos, ep);
    c->exact_rot = maxd(c->exact_rot, eq);
    c->exact_com = maxd(c->exact_com, ec);
  }
  if (!exact || !approx) {
    c->pos = maxd(c->pos, ep);
    c->rot = maxd(c->rot, eq);
    c->com = maxd(c->com, ec);
  }
}

void gen_self_check(gen *g, int ntrial) {
  const mjModel *m = g->m;
  mjData *d = mj_makeData(m);
  check_buf w;
  w.bp = qt_calloc((size_t)g->nbody, sizeof(double[3]));
  w.bq = qt_calloc((size_t)g->nbody, sizeof(double[4]));
  w.kp = qt_calloc((size_t)g->nkin + 1, sizeof(double[3]));
  w.kq = qt_calloc((size_t)g->nkin + 1, sizeof(double[4]));
  w.enc = qt_calloc((size_t)g->nenc + 1, sizeof(double));
  g_check *c = &g->check;
  int approx = 0;
  if (!d) qt_die("out of memory");
  for (int j = 0; j < g->njoint; j++) approx |= g->joint[j].form == G_JOINT_APPROX;
  memset(c, 0, sizeof *c);
  for (int t = 0; t < ntrial; t++) {
    random_config(g, d);
    mj_kinematics(m, d);
    mj_comPos(m, d);
    for (int i = 0; i < g->nenc; i++) w.enc[i] = (double)d->qpos[m->jnt_qposadr[g->enc_jid[i]]];
    for (int pass = 0; pass < (approx ? 2 : 1); pass++) check_pass(g, d, &w, pass == 0, approx);
  }
  c->done = 1;
  c->ntrial = ntrial;
  if (c->exact_pos > GEN_CHECK_TOL || c->exact_rot > GEN_CHECK_TOL || c->exact_com > GEN_CHECK_TOL)
    qt_die(
        "self-check failed: the generated table's kinematics differ from MuJoCo's by up to "
        "%g m, %g rad, CoM %g m; this model uses something qmb-gen does not map correctly "
        "(please report it with the model)",
        c->exact_pos, c->exact_rot, c->exact_com);
  free(w.bp);
  free(w.bq);
  free(w.kp);
  free(w.kq);
  free(w.enc);
  mj_deleteData(d);
}
