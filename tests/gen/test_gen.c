/* test_gen.c - the generated qmb models against MuJoCo.
 *
 * For random joint configurations (seeded) and random free-joint poses of the
 * model (MJCF, or the URDF as qmb-gen prepared it) a table was generated
 * from: set qpos (tied joints through their equality polynomial, joints
 * without an encoder at their zero angle), mj_forward, read the encoders
 * from the joints the table names, then
 *   - qmb_forward_kinematics() must give MuJoCo's xpos / xquat of every
 *     estimated body (<= 1e-9 m / rad),
 *   - qmb_kinematic_com() must give subtree_com of the root (<= 1e-9 m),
 *   - an independent reference implementation of the qmb_model semantics
 *     (ref_kin.c, written from the comments of qmb_model.h, hinge offsets
 *     included) must agree as well, so a failure says whether the table or
 *     the library is wrong;
 *   - a table generated as an approximation (--axis-tol) must be off by more
 *     than 1e-6 m but no more than twice what the generator reported, and
 *     the library must still compute exactly what the table says;
 *   - the IMU and contact sites must sit where the model (or the --site /
 *     URDF sensor definition) puts them.
 * Plus qmb_model_check() == QMB_OK, the generator's error cases and exit
 * codes, and MuJoCo's sample models.
 *
 * One source, several executables (one per library build): the models of
 * this executable are chosen by QMB_GEN_TEST_* definitions.
 */
#define _POSIX_C_SOURCE 200809L
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>

#include <mujoco/mujoco.h>

#include "../check_main.h"
#include "qmb_tool.h"
#include "ref_kin.h"

#include "qmb/qmb.h"

#ifdef QMB_GEN_TEST_NAO
#include "qmb_model_nao.h"
#include "qmb_model_nao_baseline.h"
#endif
#ifdef QMB_GEN_TEST_NAO_FULL
#include "qmb_model_nao_full.h"
#endif
#ifdef QMB_GEN_TEST_MODELS
#include "qmb_model_gen_jntpos.h"
#include "qmb_model_gen_offsets.h"
#include "qmb_model_gen_test.h"
#include "qmb_model_gen_test_b.h"
#include "qmb_model_gen_test_root.h"
#include "qmb_model_gen_world_fixed.h"
#endif
#ifdef QMB_GEN_TEST_HUMANOID
#include "qmb_model_humanoid.h"
#endif
#ifdef QMB_GEN_TEST_OP3
#include "qmb_model_op3.h"
#include "qmb_model_op3_approx.h"
#endif

#ifdef QMB_USE_FLOAT
#define TOL_POS 1e-4
#define TOL_ROT 1e-4
#define TOL_SITE_ROT 1e-4
#else
#define TOL_POS 1e-9
#define TOL_ROT 1e-9
#define TOL_SITE_ROT 1e-8 /* site_xmat -> quaternion costs a little */
#endif
#define NTRIAL 300

/* a site the table uses that is not in the MuJoCo model (defined by --site
 * or a URDF sensor): its body and position there, identity orientation */
typedef struct vsite_ {
  const char *body;
  double pos[3];
} vsite;

typedef struct model_case_ {
  const char *label;
  const qmb_model *m;
  const char *const *body_name;
  const char *const *enc_name;
  const char *xml;
  /* > 0: the table is an approximation that the generator measured as this
   * large (its KIN_ERR); the library must still follow the table exactly */
  double approx;
  /* virtual sites: [0] the IMU, [1..] the contacts; NULL: model sites */
  const vsite *vsites;
} model_case;

#define CASE(lbl, name, xml, approx, vs)                                                    \
  {                                                                                         \
    lbl, &qmb_model_##name, qmb_model_##name##_body_name, qmb_model_##name##_enc_name, xml, \
        approx, vs                                                                          \
  }

#ifdef QMB_GEN_TEST_MODELS
static const vsite world_fixed_sites[] = {{"pelvis", {0.01, 0, 0.02}}};
#endif
#ifdef QMB_GEN_TEST_HUMANOID
/* tools/gen/robots/humanoid.qmbgen */
static const vsite humanoid_sites[] = {{"torso", {0, 0, 0}},
                                       {"left_foot", {0.035, 0.01, -0.027}},
                                       {"right_foot", {0.035, -0.01, -0.027}}};
#endif
#ifdef QMB_GEN_TEST_OP3
/* tools/gen/robots/op3_like.qmbgen and the URDF's sensors */
static const vsite op3_sites[] = {
    {"imu_link", {0, 0, 0}}, {"l_sole", {0, 0, 0}}, {"r_sole", {0, 0, 0}}};
#endif

static const model_case cases[] = {
#ifdef QMB_GEN_TEST_NAO
    CASE("nao", nao, QMB_GEN_TEST_NAO_XML, 0, NULL),
    CASE("nao_baseline", nao_baseline, QMB_GEN_TEST_NAO_XML, 0, NULL),
#endif
#ifdef QMB_GEN_TEST_NAO_FULL
    CASE("nao_full", nao_full, QMB_GEN_TEST_NAO_XML, 0, NULL),
#endif
#ifdef QMB_GEN_TEST_MODELS
    CASE("gen_test", gen_test, QMB_GEN_TEST_MODEL_XML, 0, NULL),
    CASE("gen_test_b", gen_test_b, QMB_GEN_TEST_MODEL_XML, 0, NULL),
    CASE("gen_test_root", gen_test_root, QMB_GEN_TEST_MODEL_XML, 0, NULL),
    CASE("gen_offsets", gen_offsets, QMB_GEN_TEST_MODEL_DIR "/offset_axes.xml", 0, NULL),
    CASE("gen_jntpos", gen_jntpos, QMB_GEN_TEST_MODEL_DIR "/jntpos.xml", 0, NULL),
    CASE("gen_world_fixed", gen_world_fixed, QMB_GEN_TEST_WORLD_FIXED_PREPARED, 0,
         world_fixed_sites),
#endif
#ifdef QMB_GEN_TEST_HUMANOID
    CASE("humanoid", humanoid, QMB_GEN_TEST_HUMANOID_XML, 0, humanoid_sites),
#endif
#ifdef QMB_GEN_TEST_OP3
    CASE("op3", op3, QMB_GEN_TEST_OP3_PREPARED, 0, op3_sites),
    CASE("op3_approx", op3_approx, QMB_GEN_TEST_OP3_APPROX_PREPARED, QMB_MODEL_OP3_APPROX_KIN_ERR,
         op3_sites),
#endif
};
#define NCASE ((int)(sizeof cases / sizeof cases[0]))

/* ------------------------------------------------------------------------- */
/* a small seeded generator (xorshift64*), independent of libc's rand()      */

static unsigned long long rng_state;

static double urand(void) {
  rng_state ^= rng_state >> 12;
  rng_state ^= rng_state << 25;
  rng_state ^= rng_state >> 27;
  return (double)((rng_state * 2685821657736338717ULL) >> 11) * (1.0 / 9007199254740992.0);
}

static double nrand(void) {
  double u = urand(), v = urand();
  if (u < 1e-300) u = 1e-300;
  return sqrt(-2.0 * log(u)) * cos(6.283185307179586 * v);
}

/* ------------------------------------------------------------------------- */
/* comparisons                                                                */

__attribute__((unused)) static double v3norm(const qmb_real v[3]) {
  return sqrt((double)(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]));
}

static double dist3(const double a[3], const double b[3]) {
  double d0 = a[0] - b[0], d1 = a[1] - b[1], d2 = a[2] - b[2];
  return sqrt(d0 * d0 + d1 * d1 + d2 * d2);
}

/* rotation angle between two unit quaternions (sign-blind) */
static double qangle(const double a[4], const double b[4]) {
  double ac[4] = {a[0], -a[1], -a[2], -a[3]}, d[4], v;
  qt_quat_mul(d, ac, b);
  v = sqrt(d[1] * d[1] + d[2] * d[2] + d[3] * d[3]);
  return 2.0 * atan2(v, fabs(d[0]));
}

/* the encoder of joint j (by the table's encoder names), or -1 */
static int joint_encoder(const mjModel *mm, const model_case *c, int j) {
  int i;
  for (i = 0; i < c->m->nenc; i++)
    if (mj_name2id(mm, mjOBJ_JOINT, c->enc_name[i]) == j) return i;
  return -1;
}

/* a random configuration: free joints anywhere, hinges within their limits */
static void random_qpos(const mjModel *mm, mjData *md, const model_case *cs) {
  int j, k, e;
  mju_copy(md->qpos, mm->qpos0, mm->nq);
  for (j = 0; j < mm->njnt; j++) {
    int a = mm->jnt_qposadr[j];
    if (mm->jnt_type[j] == mjJNT_FREE) {
      double q[4], n = 0;
      for (k = 0; k < 3; k++) md->qpos[a + k] = 2.0 * urand() - 1.0;
      for (k = 0; k < 4; k++) {
        q[k] = nrand();
        n += q[k] * q[k];
      }
      n = sqrt(n);
      for (k = 0; k < 4; k++) md->qpos[a + 3 + k] = q[k] / n;
    } else if (mm->jnt_type[j] == mjJNT_HINGE) {
      double lo = -3.0, hi = 3.0;
      if (mm->jnt_limited[j]) {
        lo = mm->jnt_range[2 * j];
        hi = mm->jnt_range[2 * j + 1];
      }
      md->qpos[a] = lo + (hi - lo) * urand();
    }
  }
  /* a hinge with no encoder and no equality stays at its zero angle */
  for (j = 0; j < mm->njnt; j++) {
    int measured;
    if (mm->jnt_type[j] != mjJNT_HINGE) continue;
    measured = joint_encoder(mm, cs, j) >= 0;
    for (e = 0; e < mm->neq; e++)
      if (mm->eq_type[e] == mjEQ_JOINT && mm->eq_active[e] && mm->eq_obj1id[e] == j) measured = 1;
    if (!measured) md->qpos[mm->jnt_qposadr[j]] = mm->qpos0[mm->jnt_qposadr[j]];
  }
  /* tied joints: joint1 - ref1 = poly(joint2 - ref2) (MuJoCo's equality) */
  for (e = 0; e < mm->neq; e++) {
    const mjtNum *c = mm->eq_data + (size_t)e * mjNEQDATA;
    int j1 = mm->eq_obj1id[e], j2 = mm->eq_obj2id[e], a1, a2;
    double x = 0, y;
    if (mm->eq_type[e] != mjEQ_JOINT || !mm->eq_active[e]) continue;
    a1 = mm->jnt_qposadr[j1];
    if (j2 >= 0) {
      a2 = mm->jnt_qposadr[j2];
      x = md->qpos[a2] - mm->qpos0[a2];
    }
    y = c[0] + x * (c[1] + x * (c[2] + x * (c[3] + x * c[4])));
    md->qpos[a1] = mm->qpos0[a1] + y;
  }
}

/* largest equality-constraint residual MuJoCo sees (checks our reading of
 * the equality semantics independently of the generator) */
static double equality_residual(const mjModel *mm, const mjData *md) {
  double r = 0;
  int i;
  for (i = 0; i < md->nefc; i++)
    if (md->efc_type[i] == mjCNSTR_EQUALITY && fabs(md->efc_pos[i]) > r) r = fabs(md->efc_pos[i]);
  (void)mm;
  return r;
}

static int find_root(const mjModel *mm, const char *name) {
  int b = mj_name2id(mm, mjOBJ_BODY, name);
  return b;
}

/* the largest errors over the random configurations: qmb's FK and CoM
 * against MuJoCo (max_*), the reference implementation of the table against
 * MuJoCo (ref_*), qmb against the reference (lr), MuJoCo's equality residual */
typedef struct fk_err_ {
  double max_p, max_q, max_c, ref_p, ref_q, ref_c, max_eq, lr;
  int nreport, neq_rows;
} fk_err;

/* the case's bodies and encoders as MuJoCo ids and qpos addresses */
static void map_names(const model_case *c, const mjModel *mm, int *body_id, int *enc_adr) {
  const qmb_model *m = c->m;
  for (int i = 0; i < m->nbody; i++) {
    ck_assert_ptr_nonnull(c->body_name[i]);
    body_id[i] = mj_name2id(mm, mjOBJ_BODY, c->body_name[i]);
    ck_assert_msg(body_id[i] > 0, "%s: no body %s", c->label, c->body_name[i]);
  }
  ck_assert_ptr_null(c->body_name[m->nbody]);
  /* encoder i reads the hinge enc_name[i] (what its jointpos sensor would) */
  for (int i = 0; i < m->nenc; i++) {
    ck_assert_ptr_nonnull(c->enc_name[i]);
    int j = mj_name2id(mm, mjOBJ_JOINT, c->enc_name[i]);
    ck_assert_msg(j >= 0 && mm->jnt_type[j] == mjJNT_HINGE, "%s: encoder %d: no hinge %s", c->label,
                  i, c->enc_name[i]);
    enc_adr[i] = mm->jnt_qposadr[j];
  }
  ck_assert_ptr_null(c->enc_name[m->nenc]);
}

/* every body of trial t (MuJoCo's state in md): qmb's FK (pos, quat) and
 * the reference's (fp, fq) against MuJoCo */
static void body_errors(const model_case *c, const mjData *md, const int *body_id, int t,
                        qmb_real pos[][3], qmb_real quat[][4], double fp[][3], double fq[][4],
                        fk_err *r) {
  for (int i = 0; i < c->m->nbody; i++) {
    double lp[3], lq[4], dp, dq;
    const double *xp = md->xpos + 3 * body_id[i], *xq = md->xquat + 4 * body_id[i];
    for (int k = 0; k < 3; k++) lp[k] = (double)pos[i][k];
    for (int k = 0; k < 4; k++) lq[k] = (double)quat[i][k];
    dp = dist3(lp, xp);
    dq = qangle(lq, xq);
    if (dp > r->max_p) r->max_p = dp;
    if (dq > r->max_q) r->max_q = dq;
    if (dist3(fp[i], xp) > r->ref_p) r->ref_p = dist3(fp[i], xp);
    if (qangle(fq[i], xq) > r->ref_q) r->ref_q = qangle(fq[i], xq);
    if (dist3(lp, fp[i]) > r->lr) r->lr = dist3(lp, fp[i]);
    if (qangle(lq, fq[i]) > r->lr) r->lr = qangle(lq, fq[i]);
    if (!c->approx && (dp > TOL_POS || dq > TOL_ROT) && r->nreport++ < 8) {
      fprintf(stderr,
              "%s trial %d body %d (%s): qmb_forward_kinematics pos err %.3g m, rot err %.3g rad; "
              "reference pos err %.3g, rot err %.3g\n",
              c->label, t, i, c->body_name[i], dp, dq, dist3(fp[i], xp), qangle(fq[i], xq));
    }
  }
}

/* one random configuration through MuJoCo, qmb and the reference */
static void fk_trial(const model_case *c, const mjModel *mm, mjData *md, const int *body_id,
                     const int *enc_adr, int root, int t, fk_err *r) {
  const qmb_model *m = c->m;
  qmb_real enc[QMB_MAX_ENCODERS], rp[3], rq[4], pos[QMB_MAX_BODIES][3], quat[QMB_MAX_BODIES][4];
  qmb_real com[3];
  double enc_d[QMB_MAX_ENCODERS], p0[3], q0[4], fp[QMB_MAX_BODIES][3], fq[QMB_MAX_BODIES][4], fc[3],
      lc[3];
  random_qpos(mm, md, c);
  mj_forward(mm, md);
  double e = equality_residual(mm, md);
  if (e > r->max_eq) r->max_eq = e;
  for (int i = 0; i < md->nefc; i++) r->neq_rows += md->efc_type[i] == mjCNSTR_EQUALITY;
  for (int i = 0; i < m->nenc; i++) {
    enc_d[i] = md->qpos[enc_adr[i]];
    enc[i] = (qmb_real)enc_d[i];
  }
  for (int k = 0; k < 3; k++) {
    p0[k] = md->xpos[3 * root + k];
    rp[k] = (qmb_real)p0[k];
  }
  for (int k = 0; k < 4; k++) {
    q0[k] = md->xquat[4 * root + k];
    rq[k] = (qmb_real)q0[k];
  }
  ck_assert_int_eq(qmb_forward_kinematics(m, rp, rq, enc, pos, quat), QMB_OK);
  ck_assert_int_eq(qmb_kinematic_com(m, rp, rq, enc, com), QMB_OK);
  ref_fk(m, p0, q0, enc_d, fp, fq, fc);
  body_errors(c, md, body_id, t, pos, quat, fp, fq, r);
  for (int k = 0; k < 3; k++) lc[k] = (double)com[k];
  if (dist3(lc, md->subtree_com + 3 * root) > r->max_c)
    r->max_c = dist3(lc, md->subtree_com + 3 * root);
  if (dist3(fc, md->subtree_com + 3 * root) > r->ref_c)
    r->ref_c = dist3(fc, md->subtree_com + 3 * root);
  if (dist3(lc, fc) > r->lr) r->lr = dist3(lc, fc);
}

/* the figures on stdout and the assertions on them */
static void fk_verdict(const model_case *c, const mjModel *mm, const fk_err *r) {
  printf(
      "gen %-16s %d trials: qmb FK max err %.2e m, %.2e rad; qmb CoM max err %.2e m | "
      "reference FK %.2e m, %.2e rad, CoM %.2e m | qmb vs reference %.1e | MuJoCo equality "
      "residual %.1e\n",
      c->label, NTRIAL, r->max_p, r->max_q, r->max_c, r->ref_p, r->ref_q, r->ref_c, r->lr,
      r->max_eq);
  fflush(stdout);
  ck_assert_msg(r->max_eq < 1e-12, "%s: the test's equality handling is wrong (%g)", c->label,
                r->max_eq);
  ck_assert_msg(mm->neq == 0 || r->neq_rows > 0, "%s: MuJoCo made no equality rows", c->label);
  /* the library computes what the table says */
  ck_assert_msg(r->lr <= TOL_POS, "%s: qmb's kinematics differ from the table's by %g", c->label,
                r->lr);
  if (c->approx > 0) {
    /* an approximated table: off by about what the generator reported */
    ck_assert_msg(r->ref_p > 1e-6 && r->ref_p <= 2 * c->approx && r->ref_c <= 2 * c->approx,
                  "%s: approximation error %g m (CoM %g m), the generator reported %g m", c->label,
                  r->ref_p, r->ref_c, c->approx);
  } else {
    /* the table first (reference implementation vs MuJoCo), then the library */
    ck_assert_msg(r->ref_p <= TOL_POS && r->ref_q <= TOL_ROT && r->ref_c <= TOL_POS,
                  "%s: the generated table disagrees with MuJoCo: %g m, %g rad, CoM %g m", c->label,
                  r->ref_p, r->ref_q, r->ref_c);
    ck_assert_msg(r->max_p <= TOL_POS && r->max_q <= TOL_ROT,
                  "%s: qmb_forward_kinematics disagrees with MuJoCo: %g m, %g rad", c->label,
                  r->max_p, r->max_q);
    ck_assert_msg(r->max_c <= TOL_POS, "%s: qmb_kinematic_com disagrees with subtree_com: %g m",
                  c->label, r->max_c);
  }
}

START_TEST(test_fk_com) {
  const model_case *c = &cases[_i];
  char err[512] = "";
  mjModel *mm = mj_loadXML(c->xml, NULL, err, (int)sizeof err);
  int body_id[QMB_MAX_BODIES], enc_adr[QMB_MAX_ENCODERS];
  ck_assert_msg(mm != NULL, "cannot load %s: %s", c->xml, err);
  mjData *md = mj_makeData(mm);
  ck_assert_ptr_nonnull(md);
  ck_assert_int_eq(qmb_model_check(c->m), QMB_OK);
  map_names(c, mm, body_id, enc_adr);
  int root = find_root(mm, c->body_name[0]);
  fk_err r;
  memset(&r, 0, sizeof r);
  rng_state = 0x9e3779b97f4a7c15ULL ^ (unsigned long long)(_i + 1);
  for (int t = 0; t < NTRIAL; t++) fk_trial(c, mm, md, body_id, enc_adr, root, t, &r);
  fk_verdict(c, mm, &r);
  mj_deleteData(md);
  mj_deleteModel(mm);
}
END_TEST

/* the generated table's counts and placements that the tests above do not see */
START_TEST(test_table) {
  const model_case *c = &cases[_i];
  const qmb_model *m = c->m;
  char err[512] = "";
  mjModel *mm = mj_loadXML(c->xml, NULL, err, (int)sizeof err);
  int k;
  ck_assert_ptr_nonnull(mm);
  ck_assert_int_eq(qmb_model_check(m), QMB_OK);
  for (k = 0; k < 3; k++) ck_assert(m->gravity[k] == (qmb_real)mm->opt.gravity[k]);
  ck_assert_int_le(m->nimu, 1);
  if (m->nimu) ck_assert_int_lt(m->imu[0].body, m->nbody);
  for (k = 0; k < m->ncontact; k++) ck_assert_int_gt(m->contact[k].nfsr, 0);
  if (m->ncontact) ck_assert(m->opt.contact_off_frac < m->opt.contact_on_frac);
  /* the IMU / contact sites: the table's placement must give MuJoCo's site pose */
  {
    mjData *md = mj_makeData(mm);
    qmb_real enc[QMB_MAX_ENCODERS] = {0}, pos[QMB_MAX_BODIES][3], quat[QMB_MAX_BODIES][4], rp[3],
             rq[4];
    int i, n, root = mj_name2id(mm, mjOBJ_BODY, c->body_name[0]);
    rng_state = 12345u + (unsigned long long)_i;
    random_qpos(mm, md, c);
    mj_forward(mm, md);
    for (n = 0; n < m->nenc; n++) {
      int j = mj_name2id(mm, mjOBJ_JOINT, c->enc_name[n]);
      ck_assert_int_ge(j, 0);
      enc[n] = (qmb_real)md->qpos[mm->jnt_qposadr[j]];
    }
    for (k = 0; k < 3; k++) rp[k] = (qmb_real)md->xpos[3 * root + k];
    for (k = 0; k < 4; k++) rq[k] = (qmb_real)md->xquat[4 * root + k];
    ck_assert_int_eq(qmb_forward_kinematics(m, rp, rq, enc, pos, quat), QMB_OK);
    for (i = 0; i < m->nimu + m->ncontact; i++) {
      const qmb_real *sp = i < m->nimu ? m->imu[i].pos : m->contact[i - m->nimu].pos;
      const qmb_real *sq = i < m->nimu ? m->imu[i].quat : m->contact[i - m->nimu].quat;
      int b = i < m->nimu ? m->imu[i].body : m->contact[i - m->nimu].body;
      double bq[4], u[3], w[3], p[3], q[4], sqd[4], xq[4];
      int sid = -1, best = -1;
      double bestd = 1e30;
      for (k = 0; k < 4; k++) bq[k] = (double)quat[b][k];
      for (k = 0; k < 3; k++) u[k] = (double)sp[k];
      rq_rot(w, bq, u);
      for (k = 0; k < 3; k++) p[k] = (double)pos[b][k] + w[k];
      for (k = 0; k < 4; k++) sqd[k] = (double)sq[k];
      qt_quat_mul(q, bq, sqd);
      if (c->vsites) {
        /* a site of the generator's: MuJoCo's body pose and the definition */
        const vsite *v = &c->vsites[i + (m->nimu ? 0 : 1)];
        int vb = mj_name2id(mm, mjOBJ_BODY, v->body);
        double vp[3];
        ck_assert_int_gt(vb, 0);
        rq_rot(vp, md->xquat + 4 * vb, v->pos);
        for (k = 0; k < 3; k++) vp[k] += md->xpos[3 * vb + k];
        ck_assert_msg(dist3(p, vp) < TOL_POS + 2 * c->approx &&
                          qangle(q, md->xquat + 4 * vb) < TOL_ROT + 2 * c->approx,
                      "%s: site %d (on %s) placed %g m / %g rad off", c->label, i, v->body,
                      dist3(p, vp), qangle(q, md->xquat + 4 * vb));
        continue;
      }
      /* the nearest site must coincide in position and orientation */
      for (sid = 0; sid < mm->nsite; sid++) {
        double dd = dist3(p, md->site_xpos + 3 * sid);
        if (dd < bestd) {
          bestd = dd;
          best = sid;
        }
      }
      ck_assert_int_ge(best, 0);
      mju_mat2Quat(xq, md->site_xmat + 9 * best);
      ck_assert_msg(bestd < TOL_POS && qangle(q, xq) < TOL_SITE_ROT,
                    "%s: site %s placed %g m / %g rad off", c->label,
                    mj_id2name(mm, mjOBJ_SITE, best), bestd, qangle(q, xq));
    }
    mj_deleteData(md);
  }
  mj_deleteModel(mm);
}
END_TEST

#ifdef QMB_GEN_TEST_MODELS
/* options given on the command line reach the table */
START_TEST(test_options) {
  const qmb_model *m = &qmb_model_gen_test;
  qmb_options def;
  qmb_default_options(&def);
  ck_assert_int_eq(m->opt.max_iter, 3);
  ck_assert_int_eq(m->opt.project_vel, 0);
  ck_assert(m->opt.comp_joint_pos == (qmb_real)2.5e-9);
  ck_assert_double_eq((double)m->opt.tol, (double)def.tol);
  ck_assert_double_eq((double)m->body[1].angacc_std, 33.0);
  ck_assert_double_eq((double)m->body[2].angacc_std, 50.0);
  ck_assert_int_eq(m->imu[0].gyro_axes, 7u);
  ck_assert_int_eq(m->imu[0].has_acc, 1);
  /* gen_test_b: imu_mount is welded (no hinge), u1's joint has one unmeasured hinge */
  ck_assert_int_eq(qmb_model_gen_test_b.nbody, 6);
  ck_assert_int_eq(qmb_model_gen_test_b.joint[0].nhinge, 0);
  ck_assert_int_eq(qmb_model_gen_test_b.imu[0].body, 1);
  ck_assert_int_eq(qmb_model_gen_test_b.joint[3].nhinge, 2);
  ck_assert_int_eq(qmb_model_gen_test_b.joint[3].hinge[0].encoder, -1);
  ck_assert_int_eq(qmb_model_gen_test_b.joint[4].hinge[0].encoder, -1);
  /* baseline-like: no contacts without estimated feet */
  ck_assert_int_eq(qmb_model_gen_test_root.ncontact, 0);
  ck_assert_int_eq(qmb_model_gen_test_root.nbody, 1);
  /* k2 and imu_mount have no joint: folded into k1's link and the base */
  {
    int k, found = 0;
    for (k = 0; qmb_model_gen_test_root_kin_name[k]; k++) {
      ck_assert_str_ne(qmb_model_gen_test_root_kin_name[k], "k2");
      ck_assert_str_ne(qmb_model_gen_test_root_kin_name[k], "imu_mount");
      found += strcmp(qmb_model_gen_test_root_kin_name[k], "k1#1") == 0;
    }
    ck_assert_int_eq(found, 1);
  }
  /* the hinges 5 cm apart: one offset of 5 cm */
  {
    const qmb_joint *J = &qmb_model_gen_offsets.joint[0];
    ck_assert_int_eq(J->nhinge, 2);
    ck_assert_double_eq_tol(v3norm(J->hinge[0].pos), 0, 1e-15);
    ck_assert_double_eq_tol(v3norm(J->hinge[1].pos), 0.05, 1e-12);
  }
  /* world_fixed.urdf: pelvis (2 kg) folded into the massless root link, the
   * massless link between the hip hinges weighs 0, the Gazebo IMU */
  ck_assert_int_eq(qmb_model_gen_world_fixed.nbody, 2);
  ck_assert_double_eq_tol((double)qmb_model_gen_world_fixed.body[0].mass, 2.0, 1e-12);
  ck_assert_int_eq(qmb_model_gen_world_fixed.nkin, 1);
  ck_assert(qmb_model_gen_world_fixed.kin[0].mass == 0);
  ck_assert_int_eq(qmb_model_gen_world_fixed.imu[0].has_acc, 1);
  ck_assert_int_eq(qmb_model_gen_world_fixed.imu[0].gyro_axes, 7u);
}
END_TEST

/* run qmb-gen, capture stderr; returns the exit status */
static int run_gen(const char *args, char *out, size_t n) {
  char cmd[4096];
  FILE *p;
  size_t len = 0;
  int st;
  snprintf(cmd, sizeof cmd, "'%s' --out-dir '%s' %s 2>&1", QMB_GEN_EXE, QMB_GEN_TEST_TMP, args);
  p = popen(cmd, "r");
  ck_assert_ptr_nonnull(p);
  while (len + 1 < n) {
    size_t r = fread(out + len, 1, n - 1 - len, p);
    if (r == 0) break;
    len += r;
  }
  out[len] = '\0';
  {
    char sink[4096]; /* the rest, so that the generator never blocks */
    while (fread(sink, 1, sizeof sink, p) > 0) continue;
  }
  st = pclose(p);
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

/* the generator's refusals: exit status and a message naming the reason */
#define D QMB_GEN_TEST_MODEL_DIR "/"
static void expect(int want_rc, const char *args, const char *const *needles) {
  char out[16384];
  int rc = run_gen(args, out, sizeof out), i;
  ck_assert_msg(rc == want_rc, "qmb-gen %s: exit %d, expected %d; output:\n%.2000s", args, rc,
                want_rc, out);
  for (i = 0; needles && needles[i]; i++)
    ck_assert_msg(strstr(out, needles[i]) != NULL, "qmb-gen %s: no '%s' in:\n%.2000s", args,
                  needles[i], out);
}
#define EXPECT(rc, args, ...)                         \
  do {                                                \
    static const char *const n_[] = {__VA_ARGS__, 0}; \
    expect(rc, args, n_);                             \
  } while (0)

START_TEST(test_errors) {
  /* hinges 5 cm apart: exact offsets; with the first unmeasured none is allowed */
  EXPECT(0, "--name ok --bodies base,tip --imu-site none --no-contacts " D "offset_axes.xml",
         "hinge offsets");
  EXPECT(1,
         "--name bad --bodies base,tip --encoders jb --imu-site none --no-contacts " D
         "offset_axes.xml",
         "do not meet", "unmeasured hinge 'ja'", "'base'", "'tip'", "--axis-tol");
  EXPECT(0,
         "--name ok --bodies base,tip --encoders jb --axis-tol 0.06 --imu-site none "
         "--no-contacts " D "offset_axes.xml",
         "approximation");
  /* merging the far hinge into a kinematic link is fine as well */
  EXPECT(0, "--name ok --bodies base,link,tip --imu-site none --no-contacts " D "offset_axes.xml",
         "3 bodies, 2 joints");
  EXPECT(1, "--name bad --bodies base,nosuchbody " QMB_GEN_TEST_MODEL_XML, "nosuchbody");
  EXPECT(1, "--name bad --bodies arm " QMB_GEN_TEST_MODEL_XML, "free joint");
  EXPECT(1,
         "--name bad --bodies base,arm,fore --contact sole_a:fsr_a_ --imu-site "
         "nosite " QMB_GEN_TEST_MODEL_XML,
         "nosite");
  /* no silent defaults: a missing IMU, missing contact sites */
  EXPECT(1, "--name bad --bodies base,tip --no-contacts " D "offset_axes.xml", "no IMU",
         "--imu-site none");
  EXPECT(1, "--name bad --bodies base,arm,fore " QMB_GEN_TEST_MODEL_XML, "contact site 'sole_l'",
         "--no-contacts");
  EXPECT(1, "--name bad --bodies base --contact sole_a:fsr_a_ " QMB_GEN_TEST_MODEL_XML, "sole_a",
         "estimated body");
  EXPECT(1, "--name bad --bodies base,arm,fore --contact sole_a:fsr_x_ " QMB_GEN_TEST_MODEL_XML,
         "fsr_x_", "one normal force");
  /* a sensor on a link that moves through a joint */
  EXPECT(1, "--name bad --bodies base,tip --no-contacts --imu-site k2_site " D "jntpos.xml",
         "k2_site", "kinematic link");
  /* u1 and u2 merged: ju1 and ju3 are both unmeasured in one joint */
  EXPECT(1, "--name bad --bodies base,u2 --no-contacts " QMB_GEN_TEST_MODEL_XML, "unmeasured",
         "'u2'");
  /* defaults are printed */
  EXPECT(0, "--name ok --bodies base,arm,fore --contact sole_a:fsr_a_ " QMB_GEN_TEST_MODEL_XML,
         "default: encoders = the 7 jointpos sensors", "default: gyro axes xyz",
         "default: contact thresholds", "self-check at 200 configurations");
  /* a URDF: a fixed joint to "world" becomes floating, meshes are not read */
  EXPECT(0, "--name ok --list " D "world_fixed.urdf", "made floating", "[free world_to_base]",
         "URDF sensor pelvis_imu (accelerometer) (gyro)", "elements dropped");
  /* bad command lines: exit status 2 */
  EXPECT(2, "--name bad --no-contacts --opt no_such_field=1 " QMB_GEN_TEST_MODEL_XML,
         "no_such_field");
  EXPECT(2, "--name bad --opt max_iter=2.5 " QMB_GEN_TEST_MODEL_XML, "max_iter");
  EXPECT(2, "--name bad --acc-noise -1 " QMB_GEN_TEST_MODEL_XML, "--acc-noise");
  EXPECT(2, "--name bad --acc-noise 1x " QMB_GEN_TEST_MODEL_XML, "--acc-noise");
  EXPECT(2, "--name bad --contact-on nan " QMB_GEN_TEST_MODEL_XML, "--contact-on");
  EXPECT(2, "--name bad --gyro-axes xq " QMB_GEN_TEST_MODEL_XML, "--gyro-axes");
  EXPECT(2, "--name bad --site foo " QMB_GEN_TEST_MODEL_XML, "--site");
  EXPECT(2, "--name bad --frobnicate " QMB_GEN_TEST_MODEL_XML, "frobnicate");
  EXPECT(2, "--name bad --opts-file /nonexistent/x.qmbgen " QMB_GEN_TEST_MODEL_XML,
         "/nonexistent/x.qmbgen");
  EXPECT(2, "--name 1bad " QMB_GEN_TEST_MODEL_XML, "C identifier");
  EXPECT(2, "--name bad", "no model file");
}
END_TEST

#ifdef QMB_GEN_TEST_SAMPLES_DIR
/* MuJoCo's 18 sample models (libmujoco-samples), as they are: which ones the
 * generator accepts (structure only: no IMU, no contacts, the root alone)
 * and, for each refusal, that the message names the reason */
static const struct sample_ {
  const char *file, *refusal; /* NULL: accepted */
} samples[] = {
    {"adhesion/active_adhesion.xml", NULL},
    {"composite/cloth.xml", NULL},
    {"composite/grid2pin.xml", "no body with a free joint"},
    {"composite/loop.xml", NULL},
    {"composite/particle.xml", "no body with a free joint"},
    {"composite/rope.xml", NULL},
    {"composite/scene.xml", "no body with a free joint"},
    {"composite/softbox.xml", "is a slide joint"},
    {"flag/flag.xml", "no body with a free joint"},
    {"hammock/hammock.xml", NULL},
    {"hammock/humanoid_body.xml", NULL},
    {"humanoid/22_humanoids.xml", NULL},
    {"humanoid/humanoid.xml", NULL},
    {"humanoid100/humanoid100.xml", NULL},
    {"humanoid100/humanoid_body.xml", NULL},
    {"mug/mug.xml", NULL},
    {"slider_crank/slider_crank.xml", "no body with a free joint"},
    {"tendon_arm/arm26.xml", "no body with a free joint"},
};

START_TEST(test_samples) {
  char args[1024], out[16384], cmd[1024];
  int i, n = 0, nacc = 0;
  FILE *p;
  /* the package still has exactly these models */
  snprintf(cmd, sizeof cmd, "find '%s' -name '*.xml' | wc -l", QMB_GEN_TEST_SAMPLES_DIR);
  p = popen(cmd, "r");
  ck_assert_ptr_nonnull(p);
  ck_assert_int_eq(fscanf(p, "%d", &n), 1);
  pclose(p);
  ck_assert_int_eq(n, (int)(sizeof samples / sizeof samples[0]));
  for (i = 0; i < n; i++) {
    int rc;
    snprintf(args, sizeof args, "--name sample --imu-site none --no-contacts '%s/%s'",
             QMB_GEN_TEST_SAMPLES_DIR, samples[i].file);
    rc = run_gen(args, out, sizeof out);
    printf("sample %-32s %s", samples[i].file, rc == 0 ? "accepted" : "refused: ");
    if (rc != 0) {
      const char *l = strstr(out, "qmb-gen: ");
      while (l && strstr(l, "qmb-gen: note:") == l) l = strstr(l + 1, "qmb-gen: ");
      printf("%.*s", l ? (int)strcspn(l + 9, "\n") : 0, l ? l + 9 : "");
    }
    printf("\n");
    nacc += rc == 0;
    if (samples[i].refusal) {
      ck_assert_msg(rc == 1, "%s: exit %d, expected a refusal:\n%.2000s", samples[i].file, rc, out);
      ck_assert_msg(strstr(out, samples[i].refusal) != NULL, "%s: no '%s' in:\n%s", samples[i].file,
                    samples[i].refusal, out);
    } else {
      ck_assert_msg(rc == 0 && strstr(out, "self-check at 200 configurations"),
                    "%s: exit %d, expected acceptance:\n%.2000s", samples[i].file, rc, out);
    }
  }
  printf("samples: %d of %d accepted\n", nacc, n);
  fflush(stdout);
}
END_TEST
#endif
#endif

#if defined QMB_GEN_TEST_HUMANOID || defined QMB_GEN_TEST_OP3
/* the robots of tools/gen/robots: what their tables must hold */
START_TEST(test_robot) {
  /* the library this test is linked with is sized by the table's
   * generated capacities header */
  ck_assert(qmb_config_tag() == QMB_CONFIG_TAG);
#ifdef QMB_GEN_TEST_HUMANOID
  {
    const qmb_model *m = &qmb_model_humanoid;
    int h;
    ck_assert_int_eq(QMB_MAX_ROWS, 6 * (7 + 2));
    ck_assert_int_eq(QMB_MAX_BODIES, 8);
    ck_assert_int_eq(QMB_MAX_KIN, 8);
    ck_assert_int_eq(m->nenc, 21);
    /* abdomen z, y at one point, x 13 cm below it */
    ck_assert_double_eq_tol(v3norm(m->joint[0].hinge[1].pos), 0, 1e-15);
    ck_assert_double_eq_tol(v3norm(m->joint[0].hinge[2].pos), 0.13, 1e-12);
    /* the hips meet at one point */
    for (h = 0; h < 3; h++) ck_assert(v3norm(m->joint[1].hinge[h].pos) == 0);
    ck_assert_int_eq(m->imu[0].gyro_axes, 7u);
    ck_assert_str_eq(qmb_model_humanoid_fsr_name[0], "sole_l");
  }
#endif
#ifdef QMB_GEN_TEST_OP3
  {
    const qmb_model *m = &qmb_model_op3;
    ck_assert_int_eq(QMB_MAX_KIN, 14);
    ck_assert_int_eq(m->nbody, 7);
    ck_assert_int_eq(m->nenc, 20);
    /* body + battery */
    ck_assert_double_eq_tol((double)m->body[0].mass, 1.55, 1e-12);
    /* hip: one 12 mm offset (roll beside yaw); ankle: 30 mm */
    ck_assert_double_eq_tol(v3norm(m->joint[0].hinge[1].pos), 0.012, 1e-12);
    ck_assert_double_eq_tol(v3norm(m->joint[0].hinge[2].pos), 0, 1e-15);
    ck_assert_double_eq_tol(v3norm(m->joint[2].hinge[1].pos), 0.030, 1e-12);
    ck_assert_int_eq(m->imu[0].has_acc, 1);
    ck_assert_int_eq(m->imu[0].gyro_axes, 7u);
    ck_assert_int_eq(m->nfsr, 2);
    ck_assert_int_eq(m->contact[1].fsr[0], 1);
    /* the approximated table: no offsets, an error the generator measured */
    ck_assert(v3norm(qmb_model_op3_approx.joint[0].hinge[1].pos) == 0);
    ck_assert(QMB_MODEL_OP3_APPROX_KIN_ERR > 1e-3 && QMB_MODEL_OP3_APPROX_KIN_ERR < 0.1);
    ck_assert(QMB_MODEL_OP3_KIN_ERR < 1e-9);
  }
#endif
}
END_TEST
#endif

int main(void) {
  const check_test tests[] = {
    {test_fk_com, NCASE},
    {test_table, NCASE},
#ifdef QMB_GEN_TEST_MODELS
    {test_options, 1},
    {test_errors, 1},
#ifdef QMB_GEN_TEST_SAMPLES_DIR
    {test_samples, 1},
#endif
#endif
#if defined QMB_GEN_TEST_HUMANOID || defined QMB_GEN_TEST_OP3
    {test_robot, 1},
#endif
  };
  return CHECK_RUN_TABLE("gen", "models", 240, tests);
}
