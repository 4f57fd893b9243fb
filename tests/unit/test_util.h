/* test_util.h - shared helpers of the unit suites: a seeded generator and
 * small random models (test code only). */
#ifndef QMB_TEST_UTIL_H
#define QMB_TEST_UTIL_H

#include <check.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "qmb/qmb.h"
#include "qmb_internal.h"
#include "qmb_la.h"
#include "qmb_quat.h"

#include "../check_main.h"

#ifdef QMB_USE_FLOAT
#define TOL(d, f) (f)
#else
#define TOL(d, f) (d)
#endif

typedef struct {
  uint64_t s;
} rng_t;

static inline double rng_u(rng_t *r) { /* uniform [0, 1) */
  r->s ^= r->s << 13;
  r->s ^= r->s >> 7;
  r->s ^= r->s << 17;
  return (double)(r->s >> 11) * (1.0 / 9007199254740992.0);
}
static inline double rng_s(rng_t *r) { return 2.0 * rng_u(r) - 1.0; } /* [-1, 1) */
static inline double rng_n(rng_t *r) {                                /* standard normal */
  double u = rng_u(r) + 1e-300, v = rng_u(r);
  return sqrt(-2.0 * log(u)) * cos(6.283185307179586 * v);
}
static inline void rng_unit3(rng_t *r, qmb_real v[3]) {
  double a[3] = {rng_n(r), rng_n(r), rng_n(r)};
  double n = sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]);
  for (int i = 0; i < 3; i++) v[i] = (qmb_real)(a[i] / n);
}
static inline void rng_quat(rng_t *r, qmb_real q[4], double max_angle) {
  qmb_real ax[3], w[3];
  rng_unit3(r, ax);
  double ang = max_angle * rng_u(r);
  for (int i = 0; i < 3; i++) w[i] = (qmb_real)(ang * ax[i]);
  qmb_quat_exp(q, w);
}

/* random SPD n x n: A = B B^T + eps I */
static inline void rng_spd(rng_t *r, qmb_real *A, int n, double scale, double eps) {
  double B[QMB_NX * QMB_NX];
  for (int i = 0; i < n * n; i++) B[i] = scale * rng_s(r);
  for (int i = 0; i < n; i++) {
    for (int j = 0; j < n; j++) {
      double s = 0;
      for (int k = 0; k < n; k++) s += B[i * n + k] * B[j * n + k];
      A[i * n + j] = (qmb_real)(s + (i == j ? eps : 0));
    }
  }
}

static inline void tm_body(rng_t *r, qmb_body *b) {
  b->mass = (qmb_real)(0.2 + rng_u(r));
  for (int i = 0; i < 3; i++) b->ipos[i] = (qmb_real)(0.03 * rng_s(r));
  for (int i = 0; i < 9; i++) b->inertia[i] = 0;
  b->inertia[0] = b->inertia[4] = b->inertia[8] = (qmb_real)1e-3;
  b->acc_std = 5;
  b->angacc_std = 50;
  b->pos_std0 = (qmb_real)0.01;
  b->vel_std0 = (qmb_real)0.1;
}

/* the start of every test model: zeros, the configuration tag, the name,
 * nbody random bodies (tm_body, drawn from r in order) and njoint joints
 * to be filled in, gravity -9.81 m/s^2 along z, the default options */
static inline void tm_model(qmb_model *m, const char *name, int nbody, int njoint, rng_t *r) {
  memset(m, 0, sizeof *m);
  m->config_tag = QMB_CONFIG_TAG;
  m->name = name;
  m->nbody = nbody;
  m->njoint = njoint;
  m->gravity[2] = (qmb_real)-9.81;
  qmb_default_options(&m->opt);
  for (int i = 0; i < nbody; i++) tm_body(r, &m->body[i]);
}

/* a tree model: parent[i] for bodies 1..n-1 (parent[i] < i), random joint
 * frames, 1..max_hinge hinges with random axes, each measured */
static inline void tm_tree(rng_t *r, qmb_model *m, int n, const int *parent, int max_hinge) {
  tm_model(m, "test", n, n - 1, r);
  int ne = 0;
  for (int j = 0; j < n - 1; j++) {
    qmb_joint *jt = &m->joint[j];
    jt->parent = parent[j + 1];
    jt->child = j + 1;
    for (int i = 0; i < 3; i++) {
      jt->pos_parent[i] = (qmb_real)(0.1 * rng_s(r));
      jt->pos_child[i] = (qmb_real)(0.1 * rng_s(r));
    }
    rng_quat(r, jt->quat_parent, 1.0);
    rng_quat(r, jt->quat_child, 1.0);
    jt->nhinge = 1 + (int)(rng_u(r) * max_hinge);
    if (jt->nhinge > max_hinge) jt->nhinge = max_hinge;
    for (int k = 0; k < jt->nhinge; k++) {
      rng_unit3(r, jt->hinge[k].axis);
      jt->hinge[k].encoder = ne++;
      jt->hinge[k].scale = 1;
    }
  }
  m->nenc = ne;
}

/* bodies placed by forward kinematics (feasible, at rest) */
static inline void tm_place(const qmb_model *m, qmb_data *d, const qmb_real *enc,
                            const qmb_real root_p[3], const qmb_real root_q[4]) {
  ck_assert_int_eq(qmb_reset(m, d, root_p, root_q, enc), QMB_OK);
}

/* error-state difference a [-] b of one body */
static inline void tm_boxminus(qmb_real dx[QMB_NX], const qmb_state *a, const qmb_state *b) {
  qmb_real dq[4];
  for (int i = 0; i < 3; i++) {
    dx[i] = a->p[i] - b->p[i];
    dx[6 + i] = a->v[i] - b->v[i];
    dx[9 + i] = a->w[i] - b->w[i];
  }
  qmb_quat_mul_conj(dq, a->q, b->q);
  qmb_quat_log(dx + 3, dq);
}

static inline void tm_boxplus(qmb_state *x, const qmb_state *x0, const qmb_real dx[QMB_NX]) {
  *x = *x0;
  for (int i = 0; i < 3; i++) {
    x->p[i] += dx[i];
    x->v[i] += dx[6 + i];
    x->w[i] += dx[9 + i];
  }
  qmb_quat_boxplus(x->q, dx + 3);
}

/* touchdown / lift-off thresholds in newtons for this model's weight */
static inline void tm_contact_forces(qmb_model *m, qmb_real on, qmb_real off) {
  qmb_real mass = 0;
  for (int i = 0; i < m->nbody; i++) mass += m->body[i].mass;
  for (int k = 0; k < m->nkin; k++) mass += m->kin[k].mass;
  qmb_real w = mass * qmb_v3_norm(m->gravity);
  m->opt.contact_on_frac = on / w;
  m->opt.contact_off_frac = off / w;
}

/* a small biped like the NAO's default model: torso 0; per leg thigh,
 * shank, foot; hip 3 hinges (z, x, y), knee y, ankle y then x; a contact
 * under each foot with four force sensors; an IMU (3-axis acc, x-y gyro) */
static inline void tm_biped(qmb_model *m) {
  rng_t r = {7};
  tm_model(m, "biped", 7, 6, &r);
  const qmb_real ex[3] = {1, 0, 0}, ey[3] = {0, 1, 0}, ez[3] = {0, 0, 1};
  int e = 0;
  for (int leg = 0; leg < 2; leg++) {
    qmb_real side = leg == 0 ? (qmb_real)0.05 : (qmb_real)-0.05;
    int t = 1 + 3 * leg;
    qmb_joint *hip = &m->joint[t - 1], *knee = &m->joint[t], *ank = &m->joint[t + 1];
    hip->parent = 0;
    hip->child = t;
    knee->parent = t;
    knee->child = t + 1;
    ank->parent = t + 1;
    ank->child = t + 2;
    qmb_joint *js[3] = {hip, knee, ank};
    for (int k = 0; k < 3; k++) {
      js[k]->quat_parent[0] = js[k]->quat_child[0] = 1;
    }
    hip->pos_parent[1] = side;
    hip->pos_parent[2] = (qmb_real)-0.085;
    knee->pos_parent[2] = (qmb_real)-0.1;
    ank->pos_parent[2] = (qmb_real)-0.1029;
    hip->nhinge = 3;
    qmb_la_copy(hip->hinge[0].axis, ez, 3);
    qmb_la_copy(hip->hinge[1].axis, ex, 3);
    qmb_la_copy(hip->hinge[2].axis, ey, 3);
    knee->nhinge = 1;
    qmb_la_copy(knee->hinge[0].axis, ey, 3);
    ank->nhinge = 2;
    qmb_la_copy(ank->hinge[0].axis, ey, 3);
    qmb_la_copy(ank->hinge[1].axis, ex, 3);
    for (int k = 0; k < 3; k++) {
      for (int h = 0; h < js[k]->nhinge; h++) {
        js[k]->hinge[h].encoder = e++;
        js[k]->hinge[h].scale = 1;
      }
    }
    qmb_contact *c = &m->contact[leg];
    c->body = t + 2;
    c->pos[0] = (qmb_real)0.02;
    c->pos[2] = (qmb_real)-0.045;
    c->quat[0] = 1;
    c->nfsr = 4;
    for (int k = 0; k < 4; k++) c->fsr[k] = 4 * leg + k;
  }
  m->nenc = e;
  m->ncontact = 2;
  m->nfsr = 8;
  m->nimu = 1;
  m->imu[0].body = 0;
  m->imu[0].quat[0] = 1;
  m->imu[0].pos[2] = (qmb_real)0.03;
  m->imu[0].has_acc = 1;
  m->imu[0].gyro_axes = 3;
  m->imu[0].acc_noise = (qmb_real)0.01;
  m->imu[0].gyro_noise = (qmb_real)0.001;
  m->imu[0].acc_range = (qmb_real)19.6;
  m->imu[0].gyro_range = (qmb_real)8.7;
  m->body[0].acc_std = (qmb_real)0.1;
  tm_contact_forces(m, 10, 5);
}

/* standing biped: bent knees, both soles on the floor at z = 0 */
static inline void tm_biped_stand(const qmb_model *m, qmb_data *d, qmb_real enc[12]) {
  const qmb_real a = (qmb_real)0.3;
  for (int leg = 0; leg < 2; leg++) {
    qmb_real *j = enc + 6 * leg;
    j[0] = 0;
    j[1] = 0;
    j[2] = -a;
    j[3] = 2 * a;
    j[4] = -a;
    j[5] = 0;
  }
  const qmb_real q[4] = {1, 0, 0, 0}, p0[3] = {0, 0, 0};
  qmb_real pos[QMB_MAX_BODIES][3], quat[QMB_MAX_BODIES][4];
  qmb_forward_kinematics(m, p0, q, enc, pos, quat);
  /* sole height below the torso origin */
  qmb_real s[3];
  qmb_quat_rotate(s, quat[3], m->contact[0].pos);
  qmb_real root[3] = {0, 0, -(pos[3][2] + s[2])};
  ck_assert_int_eq(qmb_reset(m, d, root, q, enc), QMB_OK);
}

/* an input sample of the standing biped: gravity on the accelerometer,
 * encoders, each foot loaded with force f[leg] */
static inline void tm_biped_input(qmb_input *in, const qmb_real enc[12], qmb_real fl, qmb_real fr) {
  qmb_input_clear(in, (qmb_real)0.005);
  in->imu[0].acc_valid = 1;
  in->imu[0].acc[2] = (qmb_real)9.81;
  in->imu[0].gyro_valid = 3;
  in->enc_n = 12;
  for (int i = 0; i < 12; i++) {
    in->enc[i] = enc[i];
    in->enc_valid[i] = 1;
  }
  in->fsr_n = 8;
  for (int k = 0; k < 8; k++) {
    in->fsr[k] = (k < 4 ? fl : fr) / 4;
    in->fsr_valid[k] = 1;
  }
}

/* the model m (tm_biped) and the data d standing on both feet
 * (tm_biped_stand) with its encoder angles enc */
#define TM_BIPED_STAND(m, d, enc) \
  qmb_model m;                    \
  tm_biped(&m);                   \
  qmb_real enc[12];               \
  tm_biped_stand(&m, &d, enc)

/* the set-up of most biped tests: TM_BIPED_STAND and an input in to fill */
#define TM_BIPED_STANDING(m, d, enc, in) \
  TM_BIPED_STAND(m, d, enc);             \
  qmb_input in

#endif /* QMB_TEST_UTIL_H */
