/* qmb_step.c - the step pipeline, reset, accessors.
 *
 * One call per control step:
 *   1. validate the input (a bad value is skipped, never used): encoders and
 *      their rates (given, or differenced and bounded), force sensors, IMU;
 *   2. the feet's loads from the force sensors, lift-off (qmb_contact.c);
 *   3. predict (eq. 2): the root with the common mode (qmb_common.c), every
 *      other body with its own UKF (qmb_ukf.c), in sub-steps of at most
 *      opt.dt_sub (a gap in the data is predicted, not skipped);
 *   4. measurement updates: gyros (on their axes), position fixes;
 *   5. project onto the position constraints (eq. 29-31),
 *   6. project onto the motion constraints (eq. 35),
 *   7. a body whose state became absurd is placed again by the kinematics;
 *      touchdowns (anchors at the step's estimate), zero tracking, stuck
 *      contacts (qmb_contact.c);
 *   8. kinematic links, whole-body centre of mass.
 */
#include <string.h>

#include "qmb_internal.h"
#include "qmb_la.h"
#include "qmb_quat.h"

#define NX QMB_NX

/* beyond these a state is not a robot's (qmb_step re-initialises it) */
#define POS_LIMIT QMB_R(1e5)    /* m from the origin */
#define VEL_LIMIT QMB_R(100)    /* m/s */
#define ANGVEL_LIMIT QMB_R(1e3) /* rad/s */

void qmb_count(unsigned long *c) {
  if (*c < (unsigned long)-1) (*c)++;
}

static void init_own_cov(const qmb_body *b, qmb_real N[NX * NX]) {
  qmb_la_zero(N, NX * NX);
  for (int i = 0; i < 6; i++) N[i * NX + i] = b->pos_std0 * b->pos_std0;
  for (int i = 6; i < 12; i++) N[i * NX + i] = b->vel_std0 * b->vel_std0;
}

void qmb_input_clear(qmb_input *in, qmb_real dt) {
  if (!in) return;
  memset(in, 0, sizeof *in);
  in->dt = dt;
}

/* place every body by forward kinematics from the root's state (the root's
 * velocity carried rigidly); only bodies in mask (bit b) when mask != ~0 */
static void place_by_kinematics(const qmb_model *m, qmb_data *d, unsigned mask) {
  qmb_real pos[QMB_MAX_BODIES][3], quat[QMB_MAX_BODIES][4], t[3], rp[3];
  const qmb_state *xr = &d->x[0];
  qmb_quat_rotate(t, xr->q, m->body[0].ipos);
  for (int i = 0; i < 3; i++) rp[i] = xr->p[i] - t[i];
  qmb_fk(m, rp, xr->q, d->enc, pos, quat);
  for (int b = 1; b < m->nbody; b++) {
    if (!(mask & (1u << b))) continue;
    qmb_state *x = &d->x[b];
    qmb_real r[3], wr[3];
    qmb_quat_rotate(t, quat[b], m->body[b].ipos);
    for (int i = 0; i < 3; i++) x->p[i] = pos[b][i] + t[i];
    qmb_la_copy(x->q, quat[b], 4);
    for (int i = 0; i < 3; i++) r[i] = x->p[i] - xr->p[i];
    qmb_v3_cross(wr, xr->w, r);
    for (int i = 0; i < 3; i++) {
      x->v[i] = xr->v[i] + wr[i];
      x->w[i] = xr->w[i];
    }
    init_own_cov(&m->body[b], d->N[b]);
  }
}

qmb_status qmb_reset_(const qmb_model *m, qmb_data *d, const qmb_real root_pos[3],
                      const qmb_real root_quat[4], const qmb_real *enc, unsigned long caller_tag,
                      unsigned long data_size) {
  if (!m || !d || !root_pos || !root_quat) return QMB_ERR_NULL;
  if (caller_tag != QMB_CONFIG_TAG || data_size != (unsigned long)sizeof(qmb_data))
    return QMB_ERR_CONFIG;
  qmb_status st = qmb_model_check(m);
  if (st != QMB_OK) return st;
  if (enc) {
    for (int i = 0; i < m->nenc; i++) {
      if (!qmb_finite(enc[i]) || QMB_FABS(enc[i]) > m->opt.enc_max) return QMB_ERR_STATE;
    }
  }
  qmb_real q0[4];
  qmb_la_copy(q0, root_quat, 4);
  if (!qmb_la_finite(root_pos, 3) || !qmb_quat_normalize(q0)) return QMB_ERR_STATE;
  for (int i = 0; i < 3; i++) {
    if (QMB_FABS(root_pos[i]) > POS_LIMIT) return QMB_ERR_STATE;
  }

  memset(d, 0, sizeof *d);
  d->config_tag = QMB_CONFIG_TAG;
  d->model = m;
  d->model_sum = qmb_model_sum(m);
  if (enc) {
    qmb_la_copy(d->enc, enc, m->nenc);
    d->enc_seen = 1;
  }
  qmb_real t[3];
  qmb_quat_rotate(t, q0, m->body[0].ipos);
  for (int i = 0; i < 3; i++) d->x[0].p[i] = root_pos[i] + t[i];
  qmb_la_copy(d->x[0].q, q0, 4);
  /* "upright" is the start attitude: the world's up in root axes (the
   * no-support rule's fall test; any model's root frame) */
  {
    const qmb_real g = qmb_v3_norm(m->gravity);
    qmb_real up[3];
    for (int i = 0; i < 3; i++) up[i] = g > 0 ? -m->gravity[i] / g : (i == 2);
    qmb_quat_rotate_inv(d->up_root, q0, up);
  }
  place_by_kinematics(m, d, ~0u);
  qmb_cm_init(m, d);
  qmb_drift_reset(m, d);
  qmb_constraint_order(m, d);
  qmb_kin_update(m, d, d->enc, 0, 0);
  qmb_com_update(m, d);
  d->gyro_lead = m->opt.gyro_lead;
  d->min_pivot = 1;
  d->initialised = 1;
  return QMB_OK;
}

/* d was set up by qmb_reset with this library's configuration and the model
 * m (the same table, or an identical copy) */
static qmb_status data_check(const qmb_model *m, const qmb_data *d) {
  if (!d->initialised) return QMB_ERR_NOT_INIT;
  if (d->config_tag != QMB_CONFIG_TAG) return QMB_ERR_CONFIG;
  if (m != d->model && qmb_model_sum(m) != d->model_sum) return QMB_ERR_MODEL;
  return QMB_OK;
}

static int state_sane(const qmb_state *x) {
  if (!qmb_state_finite(x)) return 0;
  for (int i = 0; i < 3; i++) {
    if (QMB_FABS(x->p[i]) > POS_LIMIT || QMB_FABS(x->v[i]) > VEL_LIMIT ||
        QMB_FABS(x->w[i]) > ANGVEL_LIMIT)
      return 0;
  }
  return 1;
}

qmb_status qmb_set_body(const qmb_model *m, qmb_data *d, int body, const qmb_state *x,
                        const qmb_real *cov) {
  if (!m || !d || !x) return QMB_ERR_NULL;
  qmb_status chk = data_check(m, d);
  if (chk != QMB_OK) return chk;
  if (body < 0 || body >= m->nbody) return QMB_ERR_RANGE;
  qmb_state n = *x;
  if (!qmb_quat_normalize(n.q) || !state_sane(&n)) return QMB_ERR_STATE;
  if (cov) {
    /* the symmetric part of cov is what is checked and kept */
    qmb_real *L = d->scratch.Pn, F[NX * NX];
    if (!qmb_la_finite(cov, NX * NX)) return QMB_ERR_NOT_SPD;
    qmb_la_copy(L, cov, NX * NX);
    qmb_la_symmetrize(L, NX);
    qmb_la_copy(F, L, NX * NX);
    /* positive definite, not singular to rounding: every pivot at least
     * sqrt(eps) of its diagonal (a pivot of a singular matrix is rounding
     * noise, and so is every one after it: a fuzzer's B B^T of rank 11 had
     * pivots 1.5e-10, 0.05, 3e-5, 0.17 of their diagonals, passed, and its
     * reported marginal then failed the semidefinite check; fuzz
     * regress/set_body_singular) */
    qmb_real mr = 0;
    if (qmb_la_chol(F, NX, NX, &mr) != 0 || !(mr > QMB_SQRT(QMB_EPS))) return QMB_ERR_NOT_SPD;
    qmb_cov_hygiene(&m->opt, L);
    if (body == 0) {
      /* the root's block of the common mode; its correlations go */
      for (int i = 0; i < NX; i++) {
        for (int j = 0; j < QMB_NC; j++) {
          d->Pc[i * QMB_NC + j] = d->Pc[j * QMB_NC + i] = 0;
        }
      }
      for (int i = 0; i < NX; i++) {
        for (int j = 0; j < NX; j++) d->Pc[i * QMB_NC + j] = L[i * NX + j];
      }
      for (int c = 0; c < m->ncontact; c++) {
        if (d->contact_active[c]) qmb_cm_anchor_set(m, d, c, 0, NULL, NULL);
      }
    } else {
      qmb_la_copy(d->N[body], L, NX * NX);
    }
  }
  d->x[body] = n;
  if (body == 0) qmb_drift_restart(d, cov != NULL);
  qmb_com_update(m, d);
  return QMB_OK;
}

/* encoders and their rates into d->enc / d->enc_rate, and the variance of
 * the rates the motion rows use; returns fault bits */
static unsigned take_encoders(const qmb_model *m, qmb_data *d, const qmb_input *in) {
  unsigned f = 0;
  const qmb_options *o = &m->opt;
  const qmb_real dt = in->dt;
  int n = (in->enc_n >= 0 && in->enc_n <= QMB_MAX_ENCODERS) ? in->enc_n : 0;
  const int differenced = !in->has_enc_rate;
  d->enc_rate_var = differenced ? 2 * o->enc_noise * o->enc_noise / (dt * dt) : 0;
  for (int i = 0; i < m->nenc; i++) {
    qmb_real old = d->enc[i], now = old;
    int ok =
        i < n && in->enc_valid[i] && qmb_finite(in->enc[i]) && QMB_FABS(in->enc[i]) <= o->enc_max;
    if (ok)
      now = in->enc[i];
    else
      f |= QMB_FAULT_ENC;
    qmb_real rate = d->enc_rate[i];
    if (differenced) {
      /* a rate no joint can have is a spike of the samples: the last one is
       * held */
      qmb_real r = d->enc_seen ? (now - old) / dt : 0;
      if (QMB_FABS(r) <= o->enc_rate_max)
        rate = r;
      else
        f |= QMB_FAULT_ENC_RATE;
    } else if (ok && qmb_finite(in->enc_rate[i]) && QMB_FABS(in->enc_rate[i]) <= o->enc_rate_max) {
      rate = in->enc_rate[i];
    } else {
      f |= QMB_FAULT_ENC_RATE;
    }
    d->enc[i] = now;
    d->enc_rate[i] = rate;
  }
  /* the first complete sample starts the differencing */
  if (!(f & QMB_FAULT_ENC)) d->enc_seen = 1;
  return f;
}

/* force sensors: cell_ok[i] for every sensor; returns fault bits. A reading
 * that is not finite, beyond fsr_max, or below -fsr_cell_max (no zero
 * offset is that large) is rejected. */
static unsigned take_fsr(const qmb_model *m, const qmb_input *in, unsigned char *cell_ok) {
  unsigned f = 0;
  const qmb_options *o = &m->opt;
  int nf = (in->fsr_n >= 0 && in->fsr_n <= QMB_MAX_FSR) ? in->fsr_n : 0;
  for (int i = 0; i < m->nfsr; i++) {
    qmb_real r = i < nf ? in->fsr[i] : 0;
    cell_ok[i] = i < nf && in->fsr_valid[i] && qmb_finite(r) && QMB_FABS(r) <= o->fsr_max &&
                 r >= -o->fsr_cell_max;
    if (!cell_ok[i]) f |= QMB_FAULT_FSR;
  }
  return f;
}

static int acc_ok(const qmb_imu *u, const qmb_imu_sample *s) {
  if (!s->acc_valid || !qmb_la_finite(s->acc, 3)) return 0;
  for (int a = 0; a < 3; a++) {
    if (u->acc_range > 0 && QMB_FABS(s->acc[a]) >= u->acc_range) return 0;
  }
  return 1;
}

/* the root accelerometer's specific force less its bias, in root axes (ub,
 * through the mount) and in world axes (u, the estimated attitude) */
static void acc_axes(const qmb_imu *ri, const qmb_data *d, const qmb_real acc[3], qmb_real ub[3],
                     qmb_real u[3]) {
  qmb_real ac[3];
  for (int i = 0; i < 3; i++) ac[i] = acc[i] - d->acc_bias[i];
  qmb_quat_rotate(ub, ri->quat, ac);
  qmb_quat_rotate(u, d->x[0].q, ub);
}

static unsigned gyro_mask(const qmb_imu *u, const qmb_imu_sample *s) {
  unsigned mask = 0;
  for (int a = 0; a < 3; a++) {
    unsigned bit = 1u << a;
    if (!(u->gyro_axes & bit) || !(s->gyro_valid & bit) || !qmb_finite(s->gyro[a])) continue;
    if (u->gyro_range > 0 && QMB_FABS(s->gyro[a]) >= u->gyro_range) continue;
    mask |= bit;
  }
  return mask;
}

static qmb_status worse(qmb_status a, qmb_status b) { return b > a ? b : a; }

/* the IMU whose accelerometer drives body b in this step (NULL: none) */
static const qmb_imu *driving_imu(const qmb_model *m, const qmb_input *in, int b, unsigned *f,
                                  const qmb_real **acc) {
  for (int i = 0; i < m->nimu; i++) {
    const qmb_imu *u = &m->imu[i];
    if (u->body != b || !u->has_acc) continue;
    if (acc_ok(u, &in->imu[i])) {
      *acc = in->imu[i].acc;
      return u;
    }
    *f |= QMB_FAULT_ACC;
  }
  *acc = NULL;
  return NULL;
}

/* 3. predict every body over dt in sub-steps */
static qmb_status predict(const qmb_model *m, qmb_data *d, const qmb_input *in, unsigned *f) {
  qmb_status st = QMB_OK;
  const qmb_real dt = in->dt;
  int nsub = 1;
  while (dt / (qmb_real)nsub > m->opt.dt_sub && nsub < QMB_MAX_SUBSTEPS) nsub++;
  const qmb_real h = dt / (qmb_real)nsub;
  for (int k = 0; k < nsub; k++) {
    /* an IMU sample describes the motion of the last imu_hold seconds of
     * the interval (a gap's earlier sub-steps: the unknown input instead) */
    const int held = (qmb_real)(nsub - k) * h <= m->opt.imu_hold + QMB_R(0.5) * h;
    for (int b = 0; b < m->nbody; b++) {
      const qmb_real *acc;
      const qmb_imu *imu = driving_imu(m, in, b, f, &acc);
      if (!held) imu = NULL, acc = NULL;
      /* the root with the common mode; a body with an accelerometer of its
       * own by its UKF; the others by the first-order model (linear) */
      qmb_status s = b == 0 ? qmb_cm_predict(m, d, h, imu, acc)
                     : acc  ? qmb_ukf_predict(m, d, b, h, imu, acc)
                            : qmb_ekf_predict(m, d, b, h);
      if (s == QMB_OK) continue;
      /* reset only what broke: this body's covariance */
      if (b == 0) {
        qmb_cm_init(m, d);
        for (int c = 0; c < m->ncontact; c++) {
          if (d->contact_active[c]) qmb_cm_anchor_set(m, d, c, 0, NULL, NULL);
        }
      } else {
        init_own_cov(&m->body[b], d->N[b]);
      }
      st = worse(st, s);
    }
  }
  return st;
}

/* the biases' bound, QMB_BIAS_BOUND times their prior std (bias_bound);
 * an estimate within QMB_BIAS_AT of it is held there */
#define QMB_BIAS_BOUND 10
#define QMB_BIAS_AT QMB_R(0.95)

/* 4. gyro update of the body carrying imu: z = R_m^T R^T w (+ bias), linear
 * in the error to second order: dz = M ([w]x dtheta + dw), M = R_m^T R^T */
static qmb_status update_gyro(const qmb_model *m, qmb_data *d, const qmb_imu *u, const qmb_real *g,
                              unsigned mask, qmb_real dt) {
  const int b = u->body, root_imu = (u == qmb_root_imu(m));
  const qmb_state *x = &d->x[b];
  qmb_real q[4], M[9], W[9], H[3][NX], Hbg[3][3], nu[3], rv[3], wb[3];
  qmb_quat_mul(q, x->q, u->quat);
  qmb_quat_rotate_inv(wb, q, x->w);
  qmb_quat_to_mat(M, q); /* R(q R_m); M = its transpose */
  qmb_v3_skew(W, x->w);
  int n = 0;
  for (int a = 0; a < 3; a++) {
    if (!(mask & (1u << a))) continue;
    qmb_la_zero(H[n], NX);
    qmb_la_zero(Hbg[n], 3);
    for (int c = 0; c < 3; c++) {
      qmb_real t = 0;
      for (int k = 0; k < 3; k++) t += M[k * 3 + a] * W[k * 3 + c];
      H[n][3 + c] = t;
      H[n][9 + c] = M[c * 3 + a];
    }
    Hbg[n][a] = 1;
    nu[n] = g[a] - wb[a] - (root_imu ? d->gyro_bias[a] : 0);
    rv[n] = u->gyro_noise * u->gyro_noise / dt;
    n++;
  }
  return qmb_cm_update(m, d, b, n, (const qmb_real(*)[NX])H,
                       root_imu ? (const qmb_real(*)[3])Hbg : NULL, nu, rv);
}

/* a world-frame position fix of a body point */
static qmb_status update_posfix(const qmb_model *m, qmb_data *d, const qmb_posfix *pf,
                                const qmb_real z[3]) {
  const int b = pf->body;
  qmb_real t[3], r[3], H[3][NX], nu[3], rv[3];
  for (int i = 0; i < 3; i++) t[i] = pf->pos[i] - m->body[b].ipos[i];
  qmb_quat_rotate(r, d->x[b].q, t);
  int n = 0;
  for (int a = 0; a < 3; a++) {
    if (!(pf->axes & (1u << a))) continue;
    qmb_la_zero(H[n], NX);
    H[n][a] = 1;
    /* -[r]x row a */
    qmb_real S[9];
    qmb_v3_skew(S, r);
    for (int c = 0; c < 3; c++) H[n][3 + c] = -S[a * 3 + c];
    nu[n] = z[a] - d->x[b].p[a] - r[a];
    rv[n] = pf->noise * pf->noise;
    n++;
  }
  if (n == 0) return QMB_OK;
  return qmb_cm_update(m, d, b, n, (const qmb_real(*)[NX])H, NULL, nu, rv);
}

/* 7. a body whose state is not finite or absurd: the root from its state at
 * the start of the step (at rest), the others placed by the kinematics */
static void repair(const qmb_model *m, qmb_data *d, const qmb_state *root0) {
  unsigned bad = 0;
  for (int b = 0; b < m->nbody; b++) {
    if (!state_sane(&d->x[b])) bad |= 1u << b;
  }
  if (!bad) return;
  if (bad & 1u) {
    d->x[0] = *root0;
    if (!state_sane(&d->x[0])) d->x[0] = d->scratch.x0[0];
    qmb_la_zero(d->x[0].v, 3);
    qmb_la_zero(d->x[0].w, 3);
    qmb_cm_init(m, d);
    bad = ~0u;
  }
  place_by_kinematics(m, d, bad);
  for (int c = 0; c < m->ncontact; c++) {
    if (d->contact_active[c]) qmb_cm_anchor_set(m, d, c, 0, NULL, NULL);
  }
  d->faults |= QMB_FAULT_REINIT;
  for (int b = 0; b < m->nbody; b++) {
    if (bad & (1u << b)) {
      d->body_faults[b] |= QMB_FAULT_REINIT;
      qmb_count(&d->count.reinit);
    }
  }
}

/* No support (lifted, fallen): a walking biped is never off the ground for
 * long and stands upright. Latched when no contact was active for
 * opt.support_gap, or when the quasi-static accelerometer says the root is
 * tilted beyond opt.fall_tilt; released after opt.support_gap of unbroken
 * contact with the root upright (a falling or lying robot's feet touch in
 * flickers of tens of ms). While latched, two pseudo measurements keep the
 * inertial integration from running away: the root's velocity is 0 within
 * opt.no_support_vel and, when |acc| is within 3 sigma of g, the specific
 * force is gravity within opt.no_support_acc (tilt and accelerometer bias
 * observable without contacts). Both on the common mode. */
static qmb_status no_support(const qmb_model *m, qmb_data *d, const qmb_input *in, qmb_real dt) {
  if (m->ncontact == 0) return QMB_OK;
  int any = 0;
  for (int c = 0; c < m->ncontact; c++) any |= d->contact_active[c];
  d->unsupported = any ? 0 : d->unsupported + dt;
  d->supported = any ? d->supported + dt : 0;

  /* the accelerometer's specific force in world axes (the estimated root
   * attitude) and its tilt in root axes */
  const qmb_imu *ri = qmb_root_imu(m);
  const int k = ri ? (int)(ri - m->imu) : -1;
  qmb_real ub[3] = {0, 0, 0}, u[3] = {0, 0, 0};
  int quasi = 0, tilted = 0;
  const qmb_real g = qmb_v3_norm(m->gravity);
  if (ri && ri->has_acc && ri->body == 0 && acc_ok(ri, &in->imu[k])) {
    acc_axes(ri, d, in->imu[k].acc, ub, u);
    const qmb_real n = qmb_v3_norm(ub);
    quasi = QMB_FABS(n - g) < 3 * m->opt.no_support_acc;
    tilted = quasi && n > 0 && m->opt.fall_tilt > 0 &&
             qmb_v3_dot(ub, d->up_root) < n * QMB_COS(m->opt.fall_tilt);
  }
  if (d->unsupported > m->opt.support_gap || tilted) d->no_support = 1;
  if (d->supported > m->opt.support_gap && !tilted) d->no_support = 0;
  if (!d->no_support) return QMB_OK;
  d->faults |= QMB_FAULT_NO_SUPPORT;

  qmb_status st = QMB_OK;
  qmb_real Hc[3][QMB_NC], nu[3], rv[3];
  if (m->opt.no_support_vel > 0) {
    for (int i = 0; i < 3; i++) {
      qmb_la_zero(Hc[i], QMB_NC);
      Hc[i][6 + i] = 1;
      nu[i] = -d->x[0].v[i];
      rv[i] = m->opt.no_support_vel * m->opt.no_support_vel;
    }
    st = worse(st, qmb_cm_update_common(m, d, 3, (const qmb_real(*)[QMB_NC])Hc, nu, rv));
  }
  if (quasi && m->opt.no_support_acc > 0) {
    /* h = R Q (acc - ba) + g = 0; R = exp(dth) R^: dh/dth = -[u]x,
     * dh/dba = -R^ Q */
    qmb_real RQ[4], M[9], S[9];
    qmb_quat_mul(RQ, d->x[0].q, ri->quat);
    qmb_quat_to_mat(M, RQ);
    qmb_v3_skew(S, u);
    for (int i = 0; i < 3; i++) {
      qmb_la_zero(Hc[i], QMB_NC);
      nu[i] = -(u[i] + m->gravity[i]);
      rv[i] = m->opt.no_support_acc * m->opt.no_support_acc;
      for (int j = 0; j < 3; j++) {
        Hc[i][3 + j] = -S[i * 3 + j];
        Hc[i][QMB_CM_BA + j] = -M[i * 3 + j];
      }
    }
    st = worse(st, qmb_cm_update_common(m, d, 3, (const qmb_real(*)[QMB_NC])Hc, nu, rv));
  }
  return st;
}

/* standing still on its feet (no lift-off, slip or joint motion for
 * opt.gyro_bias_hold_time: walk_hold), the root does not turn about the
 * vertical: its rate there is 0 within opt.still_rate, which teaches a
 * vertical gyro its bias (the horizontal axes have the tilt: gravity and
 * the feet; a robot still settling on a slope turns about them). Without a
 * gyro axis near the vertical (the NAO V3/V4's) there is no bias to learn,
 * and the contacts hold the heading: not used. */
static qmb_status standstill(const qmb_model *m, qmb_data *d) {
  const qmb_imu *ri = qmb_root_imu(m);
  if (!ri || !(ri->gyro_axes & (1u << d->bg_axis)) || !(m->opt.still_rate > 0) ||
      !(m->opt.gyro_bias_hold_time > 0) || d->bg_hold > 0 || !d->still_ref_valid || d->no_support ||
      !(d->supported > 0))
    return QMB_OK;
  qmb_real Hc[1][QMB_NC], nu[1], rv[1];
  qmb_la_zero(Hc[0], QMB_NC);
  Hc[0][11] = 1; /* the root's angular velocity about the world's z */
  nu[0] = -d->x[0].w[2];
  rv[0] = m->opt.still_rate * m->opt.still_rate;
  /* a gyro that reads a turn 5 sigma beyond what standing still allows is
   * not taught by it (a bias far off is learnt by the contacts first) */
  if (nu[0] * nu[0] > 25 * (d->Pc[11 * QMB_NC + 11] + rv[0])) return QMB_OK;
  qmb_count(&d->count.still);
  return qmb_cm_update_common(m, d, 1, (const qmb_real(*)[QMB_NC])Hc, nu, rv);
}

/* whether the step is taken; a refused one changes only the status and the
 * refusal counter, and nothing at all when d is not ours to write */
static qmb_status step_admit(const qmb_model *m, qmb_data *d, const qmb_input *in) {
  qmb_status chk = data_check(m, d);
  if (chk == QMB_ERR_NOT_INIT || chk == QMB_ERR_CONFIG) return chk; /* d is not ours to write */
  if (chk == QMB_OK) {
    const qmb_real dt = in->dt;
    if (!qmb_finite(dt) || !(dt >= m->opt.dt_min) || !(dt <= m->opt.dt_max)) chk = QMB_ERR_DT;
  }
  if (chk != QMB_OK) {
    /* refused: only the status and the refusal counter change */
    qmb_count(&d->count.rejected);
    d->status = chk;
  }
  return chk;
}

/* a shock freezes the accelerometer bias (qmb_cm_keep_save) */
static void shock_hold(const qmb_model *m, qmb_data *d, const qmb_input *in, qmb_real dt) {
  const qmb_imu *ri = qmb_root_imu(m);
  const int k = ri ? (int)(ri - m->imu) : -1;
  d->ba_hold = d->ba_hold > dt ? d->ba_hold - dt : 0;
  if (ri && ri->has_acc && acc_ok(ri, &in->imu[k]) &&
      QMB_FABS(qmb_v3_norm(in->imu[k].acc) - qmb_v3_norm(m->gravity)) > m->opt.acc_bias_learn_acc)
    d->ba_hold = m->opt.acc_bias_learn_time;
  if (d->ba_hold > 0) qmb_count(&d->count.ba_frozen);
}

/* moving freezes the gyro bias about the axis nearest the vertical
 * (qmb_cm_keep_save) for opt.gyro_bias_hold_time after every lift-off, slip
 * and joint motion (an encoder opt.still_enc from where it stood): the
 * contacts' heading comes through the kinematics, whose errors (link
 * lengths, encoder offsets, soles that twist) turn it as the joints move, at
 * a rate a bias learnt from it would take up; standing still, the contacts'
 * heading is right and the gyro's vertical reading is its bias */
static void walk_hold(const qmb_model *m, qmb_data *d, qmb_real dt) {
  const qmb_imu *ri = qmb_root_imu(m);
  d->bg_hold = d->bg_hold > dt ? d->bg_hold - dt : 0;
  const unsigned long ev = d->count.liftoffs + d->count.slips;
  int moved = ev != d->bg_events;
  d->bg_events = ev;
  for (int i = 0; i < m->nenc && d->still_ref_valid && !moved; i++) {
    moved = QMB_FABS(d->enc[i] - d->still_ref[i]) > m->opt.still_enc;
  }
  if (moved || !d->still_ref_valid) {
    qmb_la_copy_n(d->still_ref, d->enc, m->nenc);
    d->still_ref_valid = d->enc_seen;
  }
  if (moved) d->bg_hold = m->opt.gyro_bias_hold_time;
  if (!ri) return;
  /* the world's up in the gyro's axes */
  qmb_real q[4], up[3], u[3];
  qmb_quat_mul(q, d->x[ri->body].q, ri->quat);
  for (int i = 0; i < 3; i++) u[i] = -m->gravity[i];
  qmb_quat_rotate_inv(up, q, u);
  int k = 0;
  for (int i = 1; i < 3; i++) {
    if (QMB_FABS(up[i]) > QMB_FABS(up[k])) k = i;
  }
  d->bg_axis = k;
  if (d->bg_hold > 0) qmb_count(&d->count.bg_frozen);
}

/* the root gyro's rate of change on the axes accepted this step and the
 * last (the gyro lead's extrapolation; without a lead nothing is kept, and
 * a lead set later starts one reading after). Over a step shorter than half
 * the lead (time-stamp jitter) the difference is taken over half the lead:
 * the lead never extrapolates more than twice the last change, so a short
 * step's noise does not become a spike. */
static void gyro_rate(const qmb_model *m, qmb_data *d, const qmb_input *in, qmb_real dt) {
  const qmb_imu *ri = qmb_root_imu(m);
  unsigned ok = 0;
  if (ri && d->gyro_lead > 0) {
    const qmb_imu_sample *s = &in->imu[ri - m->imu];
    const qmb_real h = dt > d->gyro_lead / 2 ? dt : d->gyro_lead / 2;
    /* two readings' noise (the density over the step, as the update has it) */
    const qmb_real rv = 2 * ri->gyro_noise * ri->gyro_noise / dt / (h * h);
    ok = gyro_mask(ri, s);
    for (int a = 0; a < 3; a++) {
      const int both = (ok & d->gyro_prev_ok) >> a & 1u;
      d->gyro_rate[a] = both ? (s->gyro[a] - d->gyro_prev[a]) / h : 0;
      d->gyro_rate_var[a] = both ? rv : 0;
      if (ok & (1u << a)) d->gyro_prev[a] = s->gyro[a];
    }
  }
  d->gyro_prev_ok = ok;
}

/* the velocity's lag: the sensors' latencies (the encoders', the force
 * sensors', the IMU's beyond the gyro lead) make the estimate follow the
 * motion late, by an amount the filter does not know; its velocity is then
 * off by about lag x the acceleration (measured on the realistic profile:
 * the forward error fits -6 to -10 ms of the forward acceleration). Reported
 * as a consider term like the gyro's scale: Var = vel_lag_std^2 a a^T, with
 * a the root's acceleration from its accelerometer (specific force turned
 * to the world by the step's final attitude, gravity added back); no
 * reading, no term. A saturated reading, which the updates refuse, counts
 * here as it reads: the acceleration is at least that, and a shock is when
 * the lag matters most */
static void lag_part(const qmb_model *m, qmb_data *d, const qmb_input *in) {
  const qmb_imu *ri = qmb_root_imu(m);
  const qmb_real s2 = m->opt.vel_lag_std * m->opt.vel_lag_std;
  if (!(s2 > 0) || !ri || !ri->has_acc) return;
  const qmb_imu_sample *s = &in->imu[ri - m->imu];
  if (!s->acc_valid || !qmb_la_finite(s->acc, 3)) return;
  qmb_real ub[3], a[3];
  acc_axes(ri, d, s->acc, ub, a);
  for (int i = 0; i < 3; i++) a[i] += m->gravity[i];
  for (int i = 0; i < 3; i++) {
    for (int j = 0; j < 3; j++) d->drift_V[i * 3 + j] = s2 * a[i] * a[j];
  }
  if (!qmb_la_finite(d->drift_V, 9)) qmb_la_zero(d->drift_V, 9);
}

/* the lag (above), and the velocity noise no constraint sees: the joints'
 * play and the links' flex move the robot by what the encoders do not
 * read, and the filter, which counts them as noise on every step's
 * angles, infers from those angles a velocity more certain than it is
 * (measured on the realistic profile, seeds 1-3: the torso's velocity
 * error 6.7 mm/s RMS in its best-known direction against a reported 4.4;
 * without the play, the velocity NEES meets its target). Reported, like
 * the lag, as a consider term: opt.vel_noise_std^2 on every axis of every
 * body's velocity, with or without a reading */
static void vel_lag(const qmb_model *m, qmb_data *d, const qmb_input *in) {
  qmb_la_zero(d->drift_V, 9);
  lag_part(m, d, in);
  const qmb_real n2 = m->opt.vel_noise_std * m->opt.vel_noise_std;
  for (int i = 0; i < 3; i++) d->drift_V[i * 4] += n2;
}

/* the axes of the root's gyro whose bias estimate is held at its bound
 * (bias_bound): they read what the contacts and the kinematics contradict
 * beyond any plausible bias, and are rejected (QMB_FAULT_GYRO) so that the
 * rest of the robot holds the attitude instead of the axis turning it (a
 * 3-axis gyro 0.5 rad/s off on MuJoCo's humanoid: 120 m and 108 degrees in
 * 7 s when such an axis still counted). Nothing updates a rejected axis's
 * bias, so it stays rejected until qmb_reset. */
static unsigned gyro_at_bound(const qmb_model *m, const qmb_data *d) {
  const qmb_real lim = QMB_BIAS_AT * QMB_BIAS_BOUND * m->opt.gyro_bias_std0;
  unsigned bad = 0;
  if (!(lim > 0)) return 0; /* no bias estimated */
  for (int a = 0; a < 3; a++) bad |= QMB_FABS(d->gyro_bias[a]) >= lim ? 1u << a : 0;
  return bad;
}

/* the measurement updates: gyros, position fixes (input faults into *f) */
static qmb_status measure(const qmb_model *m, qmb_data *d, const qmb_input *in, qmb_real dt,
                          unsigned *f) {
  qmb_status st = QMB_OK;
  for (int i = 0; i < m->nimu; i++) {
    const qmb_imu *u = &m->imu[i];
    unsigned mask = gyro_mask(u, &in->imu[i]);
    if (u == qmb_root_imu(m)) mask &= ~gyro_at_bound(m, d);
    if (mask != (u->gyro_axes & 7u)) *f |= QMB_FAULT_GYRO;
    if (mask) st = worse(st, update_gyro(m, d, u, in->imu[i].gyro, mask, dt));
  }
  for (int i = 0; i < m->nposfix; i++) {
    if (!(in->posfix_valid & (1u << i))) continue;
    if (!qmb_la_finite(in->posfix[i], 3)) {
      *f |= QMB_FAULT_POSFIX;
      continue;
    }
    st = worse(st, update_posfix(m, d, &m->posfix[i], in->posfix[i]));
  }
  return st;
}

/* The biases within QMB_BIAS_BOUND times their prior std: a real IMU's
 * bias is within a few sigma of its data sheet's; an estimate far beyond is
 * the filter explaining inputs that contradict each other (loaded feet under
 * a robot whose accelerometer says it lies on its back would otherwise be
 * learnt as a 9 m/s^2 bias in half a second, which then hides the fall). It
 * is held at the bound and flagged on every step it is there (within
 * QMB_BIAS_AT); the accelerometer's contradiction stays in the
 * innovations, a gyro axis there is rejected (gyro_at_bound). Returns
 * QMB_FAULT_BIAS or 0. */
static unsigned bias_bound(const qmb_model *m, qmb_data *d) {
  const qmb_real lim[2] = {QMB_BIAS_BOUND * m->opt.gyro_bias_std0,
                           QMB_BIAS_BOUND * m->opt.acc_bias_std0};
  qmb_real *b[2] = {d->gyro_bias, d->acc_bias};
  unsigned f = 0;
  for (int k = 0; k < 2; k++) {
    for (int i = 0; i < 3; i++) {
      if (lim[k] > 0 ? QMB_FABS(b[k][i]) < QMB_BIAS_AT * lim[k] : b[k][i] == 0) continue;
      f = QMB_FAULT_BIAS;
      if (QMB_FABS(b[k][i]) > lim[k]) b[k][i] = b[k][i] > 0 ? lim[k] : -lim[k];
    }
  }
  return f;
}

/* the step's faults (f: the inputs'), status and counters */
static qmb_status step_end(const qmb_model *m, qmb_data *d, qmb_status st, unsigned f,
                           qmb_real dt) {
  d->faults |= f;
  for (int b = 0; b < m->nbody; b++) d->faults |= d->body_faults[b];
  if (f & QMB_FAULT_INPUT_MASK) st = worse(st, QMB_WARN_INPUT);
  if (d->faults & QMB_FAULT_REINIT) st = worse(st, QMB_WARN_NUMERIC);
  if (f & QMB_FAULT_INPUT_MASK) qmb_count(&d->count.input_faults);
  if (st == QMB_WARN_NUMERIC) qmb_count(&d->count.numeric_faults);
  if (d->faults & (QMB_FAULT_POS_PROJ | QMB_FAULT_VEL_PROJ)) qmb_count(&d->count.proj_fail);
  if (d->faults & QMB_FAULT_NOT_CONV) qmb_count(&d->count.not_converged);
  d->count.iter_total += (unsigned long)d->iter;
  qmb_count(&d->count.steps);
  d->time += dt;
  d->status = st;
  return st;
}

qmb_status qmb_step(const qmb_model *m, qmb_data *d, const qmb_input *in) {
  if (!m || !d || !in) return QMB_ERR_NULL;
  const qmb_status chk = step_admit(m, d, in);
  if (chk != QMB_OK) return chk;
  const qmb_real dt = in->dt;
  qmb_status st = QMB_OK;
  d->faults = 0;
  d->min_pivot = 1;
  d->iter = 0;
  for (int b = 0; b < m->nbody; b++) d->body_faults[b] = 0;
  qmb_hinge_cache_clear(d);
  const qmb_state root0 = d->x[0];

  /* 1. input */
  unsigned f = take_encoders(m, d, in);
  unsigned char cell_ok[QMB_MAX_FSR];
  f |= take_fsr(m, in, cell_ok);

  /* 2. the feet's loads (lift-off) */
  qmb_contact_loads(m, d, in, cell_ok);
  shock_hold(m, d, in, dt);
  walk_hold(m, d, dt);

  /* 3. predict */
  st = worse(st, predict(m, d, in, &f));

  /* 4. measurement updates */
  st = worse(st, measure(m, d, in, dt, &f));
  gyro_rate(m, d, in, dt);
  st = worse(st, no_support(m, d, in, dt));
  st = worse(st, standstill(m, d));

  /* 5.-6. constraints */
  d->res_pos_before = d->res_pos_after = 0;
  d->res_vel_before = d->res_vel_after = 0;
  d->nrow_pos = d->nrow_vel = 0;
  if (m->opt.project_pos) st = worse(st, qmb_project_pos(m, d));
  if (m->opt.project_vel) st = worse(st, qmb_project_vel(m, d));

  /* 7. nothing absurd leaves the step; touchdowns on the step's estimate */
  f |= bias_bound(m, d);
  repair(m, d, &root0);
  qmb_contact_decide(m, d, in, dt, cell_ok);
  for (int c = 0; c < m->ncontact; c++) {
    /* a slipped foot's softer motion rows run out (opt.slip_soften_time) */
    d->slip_soft[c] = d->slip_soft[c] > dt ? d->slip_soft[c] - dt : 0;
  }

  /* 8. outputs */
  qmb_kin_update(m, d, d->enc, dt, 1);
  qmb_com_update(m, d);
  qmb_drift_step(m, d);
  vel_lag(m, d, in);
  return step_end(m, d, st, f, dt);
}

qmb_status qmb_get_body(const qmb_model *m, const qmb_data *d, int body, qmb_body_out *out) {
  if (!m || !d || !out) return QMB_ERR_NULL;
  qmb_status chk = data_check(m, d);
  if (chk != QMB_OK) return chk;
  if (body < 0 || body >= m->nbody) return QMB_ERR_RANGE;
  const qmb_state *x = &d->x[body];
  qmb_real t[3], P[NX * NX];
  out->x = *x;
  /* the gyro lead: the rate of change on the gyro's axes, in world axes */
  const qmb_imu *ri = qmb_root_imu(m);
  if (d->gyro_lead > 0 && ri) {
    qmb_real q[4], lb[3], lw[3];
    for (int a = 0; a < 3; a++) lb[a] = d->gyro_lead * d->gyro_rate[a];
    qmb_quat_mul(q, d->x[0].q, ri->quat);
    qmb_quat_rotate(lw, q, lb);
    for (int a = 0; a < 3; a++) out->x.w[a] += lw[a];
  }
  qmb_quat_rotate(t, x->q, m->body[body].ipos);
  for (int i = 0; i < 3; i++) out->frame_pos[i] = x->p[i] - t[i];
  qmb_cm_marginal(d, body, P);
  for (int i = 0; i < NX; i++) {
    qmb_real v = P[i * NX + i];
    out->std[i] = v > 0 ? QMB_SQRT(v) : 0;
  }
  return QMB_OK;
}

qmb_status qmb_set_gyro_lead(const qmb_model *m, qmb_data *d, qmb_real seconds) {
  if (!m || !d) return QMB_ERR_NULL;
  qmb_status chk = data_check(m, d);
  if (chk != QMB_OK) return chk;
  if (!(seconds >= 0) || !(seconds <= QMB_GYRO_LEAD_MAX)) return QMB_ERR_RANGE;
  d->gyro_lead = seconds;
  return QMB_OK;
}

qmb_status qmb_get_cov(const qmb_model *m, const qmb_data *d, int body, qmb_real cov[NX * NX]) {
  if (!m || !d || !cov) return QMB_ERR_NULL;
  qmb_status chk = data_check(m, d);
  if (chk != QMB_OK) return chk;
  if (body < 0 || body >= m->nbody) return QMB_ERR_RANGE;
  qmb_cm_marginal(d, body, cov);
  return QMB_OK;
}

void qmb_get_com(const qmb_data *d, qmb_real com[3], qmb_real com_vel[3]) {
  if (!d) return;
  for (int i = 0; i < 3; i++) {
    if (com) com[i] = d->com[i];
    if (com_vel) com_vel[i] = d->com_vel[i];
  }
}
