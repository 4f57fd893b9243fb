/* gen_joint.c - qmb-gen: the qmb_joint between an estimated body C and its
 * nearest estimated ancestor P.
 *
 * The MuJoCo path P -> B1 -> ... -> C is a product of body transforms
 * T(pos) R(quat) and, per hinge j of a body, T(p_j) H_j T(-p_j) (MuJoCo
 * turns a hinge about its jnt_pos). Rotations after the first hinge are
 * pushed to the right (R(q) H(u) = H(R(q) u) R(q), R(q) T(v) = T(R(q) v) R(q)),
 * so the chain reads
 *     T(a) R(Q) * prod_k [T(c_k) H_k T(-c_k)] * T(c_end) R(M)
 * in the joint frame (where the first hinge turns): hinge k turns about the
 * line L_k through c_k along u_k. A hinge commutes with a translation along
 * its own axis, so any point p_k on L_k serves as its origin:
 *     T(a + Q p_1) R(Q) H_1 T(p_2 - p_1) H_2 ... H_n T(c_end - p_n) R(M).
 * If all axes pass through one point X (within GEN_EPS_AXIS), p_k = X and
 * the joint is a single point whatever the body offsets between the hinges
 * were. If they miss X by at most --axis-tol, they are merged into X anyway
 * (an approximation; the self-check reports what it costs). Otherwise the
 * hinge origins are written exactly as hinge.pos offsets, chosen short: the
 * first on its axis where it comes nearest the second axis, each next one on
 * its axis nearest the previous origin (a yaw-roll-pitch hip whose roll axis
 * passes 12 mm beside the yaw axis gets one 12 mm offset) - except after an
 * unmeasured hinge, where the library
 * allows none: the hinges from the unmeasured one on must meet (or be merged
 * within --axis-tol), else the joint is refused. X is the least-squares
 * point of the axes (pseudo-inverse: of a line set, the point nearest the
 * first hinge's origin).
 */
#include <math.h>
#include <string.h>

#include "gen.h"

typedef struct chain_ {
  int started, nh;
  double a[3], Q[4], M[4], cur[3];
  double c[GEN_MAX_CHAIN_HINGE][3], u[GEN_MAX_CHAIN_HINGE][3];
  int jid[GEN_MAX_CHAIN_HINGE], bid[GEN_MAX_CHAIN_HINGE];
} chain;

static void ch_translate(chain *ch, const double v[3]) {
  double t[3];
  int k;
  if (!ch->started) {
    q_rot(t, ch->Q, v);
    for (k = 0; k < 3; k++) ch->a[k] += t[k];
  } else if (v_norm(v) > GEN_EPS_POS) {
    q_rot(t, ch->M, v);
    for (k = 0; k < 3; k++) ch->cur[k] += t[k];
  }
}

static void ch_rotate(chain *ch, const double q[4]) {
  if (!ch->started)
    qt_quat_mul(ch->Q, ch->Q, q);
  else
    qt_quat_mul(ch->M, ch->M, q);
}

/* the point nearest to all lines (c_k, u_k), k in [k0, k1); its largest
 * distance from a line in *miss */
static void common_point(const chain *ch, int k0, int k1, double X[3], double *miss) {
  mjtNum A[9] = {0}, ev[3], V[9], quat[4];
  double b[3] = {0, 0, 0}, y[3];
  int k, r, c;
  for (k = k0; k < k1; k++) {
    const double *u = ch->u[k], *p = ch->c[k];
    double up = u[0] * p[0] + u[1] * p[1] + u[2] * p[2];
    for (r = 0; r < 3; r++) {
      for (c = 0; c < 3; c++) A[3 * r + c] += (r == c) - u[r] * u[c];
      b[r] += p[r] - u[r] * up;
    }
  }
  mju_eig3(ev, V, quat, A);
  /* X = V diag(1/ev) V^T b over the eigenvalues that are not ~0 (parallel
   * axes leave a direction free: the point nearest the first origin) */
  for (r = 0; r < 3; r++) {
    y[r] = 0;
    if (ev[r] > 1e-6) {
      for (c = 0; c < 3; c++) y[r] += (double)V[3 * c + r] * b[c];
      y[r] /= (double)ev[r];
    }
  }
  for (r = 0; r < 3; r++) {
    X[r] = 0;
    for (c = 0; c < 3; c++) X[r] += (double)V[3 * r + c] * y[c];
  }
  *miss = 0;
  for (k = k0; k < k1; k++) {
    const double *u = ch->u[k], *p = ch->c[k];
    double d[3], s, e[3];
    for (r = 0; r < 3; r++) d[r] = X[r] - p[r];
    s = d[0] * u[0] + d[1] * u[1] + d[2] * u[2];
    for (r = 0; r < 3; r++) e[r] = d[r] - s * u[r];
    if (v_norm(e) > *miss) *miss = v_norm(e);
  }
}

/* the point of line k nearest X */
static void on_axis(const chain *ch, int k, const double X[3], double p[3]) {
  const double *u = ch->u[k], *c = ch->c[k];
  double s = (X[0] - c[0]) * u[0] + (X[1] - c[1]) * u[1] + (X[2] - c[2]) * u[2];
  int r;
  for (r = 0; r < 3; r++) p[r] = c[r] + s * u[r];
}

/* short hinge origins: p_1 on L_1 nearest L_2, p_k on L_k nearest p_(k-1) */
static void short_origins(const chain *ch, double (*p)[3]) {
  double X[3], miss;
  int k;
  common_point(ch, 0, ch->nh < 2 ? ch->nh : 2, X, &miss);
  on_axis(ch, 0, X, p[0]);
  for (k = 1; k < ch->nh; k++) on_axis(ch, k, p[k - 1], p[k]);
}

/* the joint's translations from hinge origins p[0..nh) */
static void write_origins(const chain *ch, const double (*p)[3], double pos_parent[3],
                          double (*hpos)[3], double pos_child[3]) {
  double t[3], Mc[4];
  int k, r;
  memcpy(pos_parent, ch->a, 3 * sizeof(double));
  if (v_norm(p[0]) > 0) {
    q_rot(t, ch->Q, p[0]);
    for (r = 0; r < 3; r++) pos_parent[r] += t[r];
  }
  for (k = 0; k < ch->nh; k++)
    for (r = 0; r < 3; r++) hpos[k][r] = k ? p[k][r] - p[k - 1][r] : 0;
  /* C = ... H_n T(c_end - p_n) R(M): the last origin in C is -R(M)^T (c_end - p_n) */
  for (r = 0; r < 3; r++) t[r] = ch->cur[r] - p[ch->nh - 1][r];
  qt_quat_conj(Mc, ch->M);
  q_rot(pos_child, Mc, t);
  for (r = 0; r < 3; r++) pos_child[r] = -pos_child[r];
}

/* the nearest estimated ancestor P of body c and the path of bodies from c
 * up to (not including) P, child first */
static int chain_path(const gen *g, int c, int path[1024], int *np) {
  const mjModel *m = g->m;
  int P = m->body_parentid[c];
  while (P > 0 && g->est[P] < 0) P = m->body_parentid[P];
  if (P <= 0) qt_die("body '%s' has no estimated ancestor", bname(m, c));
  *np = 0;
  for (int b = c; b != P; b = m->body_parentid[b]) {
    if (*np >= 1024) qt_die("chain too long");
    path[(*np)++] = b;
  }
  return P;
}

/* the chain of frames and hinges from P down the path to body c */
static void walk_chain(const gen *g, int P, int c, const int *path, int np, chain *ch) {
  const mjModel *m = g->m;
  memset(ch, 0, sizeof *ch);
  q_ident(ch->Q);
  q_ident(ch->M);
  for (int i = np - 1; i >= 0; i--) {
    int jids[GEN_MAX_CHAIN_HINGE], b = path[i];
    double bp[3], bq[4];
    int nh = gen_body_hinges(g, b, jids);
    for (int k = 0; k < 3; k++) bp[k] = (double)m->body_pos[3 * b + k];
    for (int k = 0; k < 4; k++) bq[k] = (double)m->body_quat[4 * b + k];
    q_normalize(bq);
    ch_translate(ch, bp);
    ch_rotate(ch, bq);
    for (int h = 0; h < nh; h++) {
      double jp[3], u[3], n;
      for (int k = 0; k < 3; k++) jp[k] = (double)m->jnt_pos[3 * jids[h] + k];
      for (int k = 0; k < 3; k++) u[k] = (double)m->jnt_axis[3 * jids[h] + k];
      n = v_norm(u);
      for (int k = 0; k < 3; k++) u[k] /= n;
      ch_translate(ch, jp);
      if (ch->nh >= GEN_MAX_CHAIN_HINGE || ch->nh >= QMB_MAX_HINGES)
        qt_die(
            "the joint between '%s' and '%s' has more than %d hinges; estimate an "
            "intermediate body too (add it to --bodies)",
            bname(m, P), bname(m, c), QMB_MAX_HINGES);
      if (!ch->started) ch->started = 1;
      memcpy(ch->c[ch->nh], ch->cur, sizeof ch->cur);
      q_rot(ch->u[ch->nh], ch->M, u);
      ch->jid[ch->nh] = jids[h];
      ch->bid[ch->nh] = b;
      ch->nh++;
      for (int k = 0; k < 3; k++) jp[k] = -jp[k];
      ch_translate(ch, jp);
    }
  }
  q_normalize(ch->Q);
}

/* the hinges' axes and encoders; the index of the one unmeasured hinge, or
 * -1 (more than one: an error) */
static int joint_hinges(gen *g, g_joint *J, const chain *ch, int P, int c) {
  const mjModel *m = g->m;
  int ku = -1, nunm = 0;
  J->nhinge = ch->nh;
  for (int h = 0; h < ch->nh; h++) {
    memcpy(J->hinge[h].axis, ch->u[h], sizeof ch->u[h]);
    gen_hinge_encoder(g, ch->jid[h], &J->hinge[h], 1);
    if (J->hinge[h].encoder < 0) {
      nunm++;
      ku = h;
    }
  }
  if (nunm > 1)
    qt_die("the joint between '%s' and '%s' has %d unmeasured hinges (at most one is allowed)",
           bname(m, P), bname(m, c), nunm);
  return ku;
}

/* the joint's form and the hinge origins p it is written with: one common
 * point (exact or within --axis-tol), else the offsets, with the hinges
 * from the unmeasured one ku on meeting at one point */
static void joint_form(const gen *g, const gen_args *a, g_joint *J, const chain *ch, int P, int c,
                       int ku, double p[][3]) {
  const mjModel *m = g->m;
  double X[3], miss;
  common_point(ch, 0, ch->nh, X, &miss);
  /* the exact form: every hinge origin on its own axis */
  short_origins(ch, p);
  write_origins(ch, (const double(*)[3])p, J->ex_pos_parent, J->ex_hinge_pos, J->ex_pos_child);
  J->miss = miss;
  if (miss <= GEN_EPS_AXIS || miss <= a->axis_tol.v) {
    J->form = miss <= GEN_EPS_AXIS ? G_JOINT_POINT : G_JOINT_APPROX;
    for (int h = 0; h < ch->nh; h++) memcpy(p[h], X, sizeof X);
    return;
  }
  J->form = G_JOINT_OFFSETS;
  if (ku < 0 || ku >= ch->nh - 1) return;
  /* no offsets after the unmeasured hinge: its axis and the later ones
   * must meet (or be merged) */
  double Y[3], missu;
  common_point(ch, ku, ch->nh, Y, &missu);
  if (missu > GEN_EPS_AXIS && missu > a->axis_tol.v)
    qt_die(
        "the hinge axes between estimated bodies '%s' and '%s' do not meet at one point "
        "after the unmeasured hinge '%s' (body '%s'): they miss by %g m, and the library "
        "allows no offset after an unmeasured hinge. Estimate one of the bodies between "
        "them as well (add it to --bodies), measure the hinge (--encoders), or merge the "
        "axes approximately with --axis-tol %g",
        bname(m, P), bname(m, c), jname(m, ch->jid[ku]), bname(m, ch->bid[ku]), missu, missu);
  if (missu > GEN_EPS_AXIS) {
    J->form = G_JOINT_APPROX;
    J->miss = missu;
  }
  for (int h = ku; h < ch->nh; h++) memcpy(p[h], Y, sizeof Y);
}

void gen_build_joint(gen *g, const gen_args *a, int c) {
  int path[1024], np;
  chain ch;
  double p[GEN_MAX_CHAIN_HINGE][3], hpos[GEN_MAX_CHAIN_HINGE][3];
  int P = chain_path(g, c, path, &np);
  g_joint *J = &g->joint[g->njoint++];
  memset(J, 0, sizeof *J);
  J->parent = g->est[P];
  J->child = g->est[c];
  walk_chain(g, P, c, path, np, &ch);
  memcpy(J->quat_parent, ch.Q, sizeof ch.Q);
  if (!ch.started) {
    /* a weld: the joint frame is the child's frame */
    memcpy(J->pos_parent, ch.a, sizeof ch.a);
    q_ident(J->quat_child);
    J->form = G_JOINT_WELD;
    return;
  }
  int ku = joint_hinges(g, J, &ch, P, c);
  joint_form(g, a, J, &ch, P, c, ku, p);
  write_origins(&ch, (const double(*)[3])p, J->pos_parent, hpos, J->pos_child);
  for (int h = 0; h < ch.nh; h++) memcpy(J->hinge[h].pos, hpos[h], sizeof hpos[h]);
  double Mc[4];
  qt_quat_conj(Mc, ch.M);
  memcpy(J->quat_child, Mc, sizeof Mc);
  q_normalize(J->quat_child);
}

const char *gen_joint_form(const g_joint *J, char *buf, size_t n) {
  double off = 0;
  int h;
  for (h = 0; h < J->nhinge; h++) off += v_norm(J->hinge[h].pos);
  switch (J->form) {
    case G_JOINT_WELD: snprintf(buf, n, "weld"); break;
    case G_JOINT_POINT:
      snprintf(buf, n, J->nhinge > 1 ? "axes meet at one point" : "one hinge");
      break;
    case G_JOINT_APPROX:
      snprintf(buf, n, "axes merged at one point, they miss it by up to %.3g m (approximation)%s",
               J->miss, off > 0 ? ", other hinges with offsets" : "");
      break;
    default: snprintf(buf, n, "hinge offsets (hinge.pos), %.6g m in all", off);
  }
  return buf;
}
