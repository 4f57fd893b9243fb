/* legodo.c - leg odometry (see legodo.h and README.md). */
#include "legodo.h"

#include <math.h>
#include <string.h>

#include "qmb_tool.h"

#define TWO_PI 6.283185307179586

void legodo_default_params(legodo_params *p) {
  p->switch_margin = 0.2;
  p->unloaded_frac = 0.2;
  p->zero_tau = 0.2;
  p->zero_max = 15.0;
  p->acc_gain = 0.3;
  p->acc_gate = 2.0;
  p->acc_bias_gain = 0.4;
  p->acc_comp = 1.0;
  p->acc_comp_cutoff = 10.0;
  p->bias_tau = 2.0;
  p->bias_prior = 0.5;
  p->still_time = 0.1;
  p->still_gyro = 0.05;
  p->still_kin_rate = 0.02;
  p->still_cutoff = 2.0;
  p->still_acc = 0.5;
  p->vel_cutoff = 15.0;
  p->angvel_cutoff = 5.0;
  p->level_anchor = 1;
  p->gyro_lead = 0;
}

static int params_ok(const legodo_params *p) {
  const double v[] = {p->switch_margin, p->unloaded_frac, p->zero_tau,       p->zero_max,
                      p->acc_gain,      p->acc_gate,      p->acc_bias_gain,  p->bias_tau,
                      p->still_time,    p->still_gyro,    p->still_kin_rate, p->still_cutoff,
                      p->still_acc,     p->vel_cutoff,    p->angvel_cutoff,  p->gyro_lead};
  for (size_t i = 0; i < sizeof v / sizeof v[0]; i++)
    if (!isfinite(v[i]) || v[i] < 0) return 0;
  return p->zero_tau > 0 && p->acc_comp_cutoff > 0 && p->still_cutoff > 0 && p->bias_tau > 0 &&
         p->vel_cutoff > 0 && p->angvel_cutoff > 0 && p->unloaded_frac < 1 && p->gyro_lead <= 0.1;
}

/* ---- small helpers ------------------------------------------------------------ */

static void vadd_rot(double r[3], const double a[3], const double q[4], const double v[3],
                     double s) { /* r = a + s R(q) v */
  double t[3];
  qt_quat_rotate(t, q, v);
  for (int k = 0; k < 3; k++) r[k] = a[k] + s * t[k];
}

static double yaw_of(const double q[4]) {
  double y;
  qt_quat_to_rpy(q, NULL, NULL, &y);
  return y;
}

/* q <- Rz(yaw - yaw(q)) q: the heading replaced, roll and pitch (Z-Y-X) kept */
static void set_yaw(double q[4], double yaw) {
  double r[4];
  qt_quat_from_rpy(r, 0, 0, yaw - yaw_of(q));
  qt_quat_mul(q, r, q);
  qt_quat_normalize(q);
}

/* exact first-order low-pass gain for a step of dt at cut-off fc */
static double lp_gain(double fc, double dt) { return 1.0 - exp(-TWO_PI * fc * dt); }

static double norm3(const double v[3]) { return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

/* ---- kinematics ---------------------------------------------------------------- */

/* the soles' poses in the torso frame for the held encoders */
static qmb_status soles(legodo *lo) {
  const qmb_model *m = lo->m;
  qmb_real enc[QMB_MAX_ENCODERS], p0[3] = {0, 0, 0}, q0[4] = {1, 0, 0, 0};
  qmb_real pos[QMB_MAX_BODIES][3], quat[QMB_MAX_BODIES][4];
  for (int i = 0; i < m->nenc; i++) enc[i] = (qmb_real)lo->enc[i];
  qmb_status st = qmb_forward_kinematics(m, p0, q0, enc, pos, quat);
  if (st < 0) return st;
  for (int c = 0; c < m->ncontact; c++) {
    const qmb_contact *ct = &m->contact[c];
    double bp[3], bq[4], cp[3], cq[4];
    for (int k = 0; k < 3; k++) {
      bp[k] = (double)pos[ct->body][k];
      cp[k] = (double)ct->pos[k];
    }
    for (int k = 0; k < 4; k++) {
      bq[k] = (double)quat[ct->body][k];
      cq[k] = (double)ct->quat[k];
    }
    vadd_rot(lo->sole_pos[c], bp, bq, cp, 1.0);
    qt_quat_mul(lo->sole_quat[c], bq, cq);
    qt_quat_normalize(lo->sole_quat[c]);
  }
  return QMB_OK;
}

/* the bodies, the centre of mass and their velocities from the torso pose;
 * shift: a jump of the torso position that is not motion (anchor levelled) */
static qmb_status outputs(legodo *lo, double dt, const double shift[3], const double w_torso[3]) {
  const qmb_model *m = lo->m;
  qmb_real enc[QMB_MAX_ENCODERS], rp[3], rq[4], com[3];
  qmb_real pos[QMB_MAX_BODIES][3], quat[QMB_MAX_BODIES][4];
  for (int i = 0; i < m->nenc; i++) enc[i] = (qmb_real)lo->enc[i];
  for (int k = 0; k < 3; k++) rp[k] = (qmb_real)lo->pos[k];
  for (int k = 0; k < 4; k++) rq[k] = (qmb_real)lo->quat[k];
  qmb_status st = qmb_forward_kinematics(m, rp, rq, enc, pos, quat);
  if (st >= 0) st = qmb_kinematic_com(m, rp, rq, enc, com);
  if (st < 0) return st;
  double av = dt > 0 ? lp_gain(lo->p.vel_cutoff, dt) : 0;
  double aw = dt > 0 ? lp_gain(lo->p.angvel_cutoff, dt) : 0;
  for (int b = 0; b < m->nbody; b++) {
    legodo_body *o = &lo->body[b];
    double fp[3], q[4], ip[3], p[3];
    for (int k = 0; k < 3; k++) {
      fp[k] = (double)pos[b][k];
      ip[k] = (double)m->body[b].ipos[k];
    }
    for (int k = 0; k < 4; k++) q[k] = (double)quat[b][k];
    qt_quat_normalize(q);
    vadd_rot(p, fp, q, ip, 1.0);
    if (dt > 0) {
      double dq[4], qc[4], w[3];
      qt_quat_conj(qc, o->quat);
      qt_quat_mul(dq, q, qc);
      qt_quat_log(w, dq);
      for (int k = 0; k < 3; k++) {
        double v = (p[k] - o->pos[k] - shift[k]) / dt;
        o->vel[k] += av * (v - o->vel[k]);
        o->w[k] += aw * (w[k] / dt - o->w[k]);
      }
    }
    memcpy(o->pos, p, sizeof p);
    memcpy(o->quat, q, sizeof q);
  }
  if (w_torso) memcpy(lo->body[0].w, w_torso, 3 * sizeof(double));
  for (int k = 0; k < 3; k++) {
    if (dt > 0)
      lo->com_vel[k] += av * (((double)com[k] - lo->com[k] - shift[k]) / dt - lo->com_vel[k]);
    lo->com[k] = (double)com[k];
  }
  return QMB_OK;
}

/* ---- set-up --------------------------------------------------------------------- */

qmb_status legodo_init(legodo *lo, const qmb_model *m, const legodo_params *p) {
  if (!lo || !m) return QMB_ERR_NULL;
  qmb_status st = qmb_model_check(m);
  if (st < 0) return st;
  if (m->ncontact < 1) return QMB_ERR_MODEL;
  legodo_params def;
  legodo_default_params(&def);
  if (!p) p = &def;
  if (!params_ok(p)) return QMB_ERR_RANGE;
  memset(lo, 0, sizeof *lo);
  lo->m = m;
  lo->p = *p;
  double mass = 0;
  for (int b = 0; b < m->nbody; b++) mass += (double)m->body[b].mass;
  for (int k = 0; k < m->nkin; k++) mass += (double)m->kin[k].mass;
  lo->weight = mass * norm3((const double[3]){(double)m->gravity[0], (double)m->gravity[1],
                                              (double)m->gravity[2]});
  if (!(lo->weight > 0)) return QMB_ERR_MODEL;
  /* the complementary filter needs the IMU on the torso */
  lo->imu_body = (m->nimu > 0 && m->imu[0].body == 0) ? 0 : -1;
  lo->support = -1;
  return QMB_OK;
}

qmb_status legodo_reset(legodo *lo, const qmb_real root_pos[3], const qmb_real root_quat[4],
                        const qmb_real *enc) {
  if (!lo || !lo->m || !root_pos || !root_quat) return QMB_ERR_NULL;
  const qmb_model *m = lo->m;
  double q[4];
  for (int k = 0; k < 4; k++) q[k] = (double)root_quat[k];
  for (int k = 0; k < 3; k++)
    if (!isfinite((double)root_pos[k])) return QMB_ERR_STATE;
  if (!isfinite(q[0] + q[1] + q[2] + q[3]) || !qt_quat_normalize(q)) return QMB_ERR_STATE;
  for (int i = 0; i < m->nenc; i++) {
    double e = enc ? (double)enc[i] : 0.0;
    if (!isfinite(e)) return QMB_ERR_STATE;
    lo->enc[i] = lo->enc_prev[i] = e;
  }
  for (int k = 0; k < 3; k++) lo->pos[k] = (double)root_pos[k];
  memcpy(lo->quat, q, sizeof q);
  qmb_status st = soles(lo);
  if (st < 0) return st;
  memcpy(lo->sole_quat_prev, lo->sole_quat, sizeof lo->sole_quat);
  memset(lo->zero, 0, sizeof lo->zero);
  memset(lo->load, 0, sizeof lo->load);
  memset(lo->load_valid, 0, sizeof lo->load_valid);
  memset(lo->gyro_bias, 0, sizeof lo->gyro_bias);
  memset(lo->w_kin, 0, sizeof lo->w_kin);
  memset(lo->w_still, 0, sizeof lo->w_still);
  memset(lo->acc_kin, 0, sizeof lo->acc_kin);
  memset(lo->vel_prev, 0, sizeof lo->vel_prev);
  memset(lo->body, 0, sizeof lo->body);
  memset(lo->com_vel, 0, sizeof lo->com_vel);
  lo->support = -1;
  lo->have_floor = 0;
  lo->still_for = 0;
  lo->time = 0;
  lo->steps = lo->switches = lo->refused = lo->acc_gated = lo->bias_updates = lo->zero_updates = 0;
  lo->faults = 0;
  const double none[3] = {0, 0, 0};
  st = outputs(lo, 0, none, NULL);
  if (st < 0) return st;
  lo->initialised = 1;
  return QMB_OK;
}

/* ---- one step --------------------------------------------------------------------- */

static void read_encoders(legodo *lo, const qmb_input *in) {
  const qmb_model *m = lo->m;
  memcpy(lo->enc_prev, lo->enc, sizeof lo->enc);
  for (int i = 0; i < m->nenc; i++) {
    double e = i < in->enc_n ? (double)in->enc[i] : (double)NAN;
    if (i < in->enc_n && in->enc_valid[i] && isfinite(e) && fabs(e) <= (double)m->opt.enc_max)
      lo->enc[i] = e;
    else
      lo->faults |= QMB_FAULT_ENC;
  }
}

/* summed load of every foot, each cell less its zero (negative readings are data) */
static void read_loads(legodo *lo, const qmb_input *in) {
  const qmb_model *m = lo->m;
  for (int c = 0; c < m->ncontact; c++) {
    const qmb_contact *ct = &m->contact[c];
    double sum = 0;
    int n = 0;
    for (int j = 0; j < ct->nfsr; j++) {
      int i = ct->fsr[j];
      double f = i < in->fsr_n ? (double)in->fsr[i] : (double)NAN;
      if (i < in->fsr_n && in->fsr_valid[i] && isfinite(f) && fabs(f) <= (double)m->opt.fsr_max) {
        sum += f - lo->zero[i];
        n++;
      } else {
        lo->faults |= QMB_FAULT_FSR;
      }
    }
    lo->load_valid[c] = n > 0;
    lo->load[c] = n > 0 ? sum : 0;
  }
}

/* the zero of every cell of a clearly unloaded foot follows its reading */
static void track_zeros(legodo *lo, const qmb_input *in, double dt) {
  const qmb_model *m = lo->m;
  int s = lo->support;
  double W = lo->weight, f = lo->p.unloaded_frac;
  if (s < 0 || !lo->load_valid[s] || lo->load[s] < (1 - f) * W) return;
  double a = 1.0 - exp(-dt / lo->p.zero_tau);
  for (int c = 0; c < m->ncontact; c++) {
    if (c == s || !lo->load_valid[c] || lo->load[c] > f * W) continue;
    const qmb_contact *ct = &m->contact[c];
    for (int j = 0; j < ct->nfsr; j++) {
      int i = ct->fsr[j];
      double r = i < in->fsr_n ? (double)in->fsr[i] : (double)NAN;
      if (!(i < in->fsr_n && in->fsr_valid[i] && isfinite(r) && fabs(r) <= (double)m->opt.fsr_max))
        continue;
      double z = lo->zero[i] + a * (r - lo->zero[i]);
      lo->zero[i] = fmax(-lo->p.zero_max, fmin(lo->p.zero_max, z));
    }
    lo->zero_updates++;
  }
}

/* the sole of contact c becomes the support at the current torso pose */
static void set_anchor(legodo *lo, int c) {
  vadd_rot(lo->anchor_pos, lo->pos, lo->quat, lo->sole_pos[c], 1.0);
  qt_quat_mul(lo->anchor_quat, lo->quat, lo->sole_quat[c]);
  qt_quat_normalize(lo->anchor_quat);
  if (lo->p.level_anchor) {
    if (!lo->have_floor) {
      lo->floor_z = lo->anchor_pos[2];
      lo->have_floor = 1;
    }
    lo->anchor_pos[2] = lo->floor_z;
    qt_quat_from_rpy(lo->anchor_quat, 0, 0, yaw_of(lo->anchor_quat));
  }
  lo->support = c;
}

/* the torso pose from the support's anchor: heading of the kinematic chain
 * into the filter's orientation (or all of it without an IMU), then the position */
static void torso_from_anchor(legodo *lo) {
  int s = lo->support;
  double qk[4], sc[4];
  qt_quat_conj(sc, lo->sole_quat[s]);
  qt_quat_mul(qk, lo->anchor_quat, sc);
  qt_quat_normalize(qk);
  if (lo->imu_body < 0)
    memcpy(lo->quat, qk, sizeof qk);
  else
    set_yaw(lo->quat, yaw_of(qk));
  vadd_rot(lo->pos, lo->anchor_pos, lo->quat, lo->sole_pos[s], -1.0);
}

/* kinematic body rate: q = a s^-1 with a fixed -> q_prev^-1 q = s_prev s^-1;
 * low-passed into w_kin and w_still */
static void kinematic_rate(legodo *lo, double dt) {
  int s = lo->support;
  double wk[3] = {0, 0, 0};
  if (s < 0) return;
  double sc[4], dq[4];
  qt_quat_conj(sc, lo->sole_quat[s]);
  qt_quat_mul(dq, lo->sole_quat_prev[s], sc);
  qt_quat_log(wk, dq);
  double a = lp_gain(lo->p.angvel_cutoff, dt), b = lp_gain(lo->p.still_cutoff, dt);
  for (int k = 0; k < 3; k++) {
    lo->w_kin[k] += a * (wk[k] / dt - lo->w_kin[k]);
    lo->w_still[k] += b * (wk[k] / dt - lo->w_still[k]);
  }
}

/* the IMU-axes body rate wi: the gyro less its bias on its axes, the
 * kinematic rate wkin_i on the others; *gdev the largest |gyro - bias -
 * kinematic rate|; 0 if a gyro axis was invalid */
static int gyro_rate(legodo *lo, const qmb_imu *imu, const qmb_imu_sample *u,
                     const double wkin_i[3], double wi[3], double *gdev) {
  int gyro_ok = 1;
  memcpy(wi, wkin_i, 3 * sizeof wi[0]);
  *gdev = 0;
  for (int k = 0; k < 3; k++) {
    if (!(imu->gyro_axes & (1u << k))) continue;
    double g = (double)u->gyro[k];
    if ((u->gyro_valid & (1u << k)) && isfinite(g)) {
      wi[k] = g - lo->gyro_bias[k];
      *gdev = fmax(*gdev, fabs(wi[k] - wkin_i[k]));
    } else {
      gyro_ok = 0;
      lo->faults |= QMB_FAULT_GYRO;
    }
  }
  return gyro_ok;
}

/* the accelerometer's gravity direction pulls the tilt: the correction
 * rate corr (body axes) and the Mahony integral on the gyro bias; *an the
 * compensated specific force's norm, gn gravity's; 0 if there is no usable
 * accelerometer sample */
static int acc_correction(legodo *lo, const qmb_imu *imu, const qmb_imu_sample *u,
                          const double mq[4], double dt, double gn, double corr[3], double *an) {
  const qmb_model *m = lo->m;
  double ai[3], ab[3];
  int acc_ok = u->acc_valid && imu->has_acc;
  for (int k = 0; k < 3; k++) {
    ai[k] = (double)u->acc[k];
    if (!isfinite(ai[k])) acc_ok = 0;
  }
  if (u->acc_valid && !acc_ok) lo->faults |= QMB_FAULT_ACC;
  if (!acc_ok) return 0;
  qt_quat_rotate(ab, mq, ai);
  if (lo->p.acc_comp > 0) { /* less the torso's kinematic acceleration */
    double ak[3];
    qt_quat_rotate_inv(ak, lo->quat, lo->acc_kin);
    for (int k = 0; k < 3; k++) ab[k] -= lo->p.acc_comp * ak[k];
  }
  *an = norm3(ab);
  if (!(*an > 0 && fabs(*an - gn) <= lo->p.acc_gate)) {
    lo->acc_gated++;
    return 1;
  }
  double up_w[3], up_b[3];
  for (int k = 0; k < 3; k++) up_w[k] = -(double)m->gravity[k] / gn;
  qt_quat_rotate_inv(up_b, lo->quat, up_w);
  double e[3] = {(ab[1] * up_b[2] - ab[2] * up_b[1]) / *an,
                 (ab[2] * up_b[0] - ab[0] * up_b[2]) / *an,
                 (ab[0] * up_b[1] - ab[1] * up_b[0]) / *an};
  for (int k = 0; k < 3; k++) corr[k] = lo->p.acc_gain * e[k];
  /* the integral part (Mahony): the gyro bias on the gyro's axes */
  double ei[3];
  qt_quat_rotate_inv(ei, mq, e);
  for (int k = 0; k < 3; k++)
    if (imu->gyro_axes & (1u << k)) lo->gyro_bias[k] -= lo->p.acc_bias_gain * ei[k] * dt;
  return 1;
}

/* the torso still on its support foot (kinematics) and the gyro agreeing
 * with it (still): the gyro reads its bias (the kinematic rate taken off) */
static void bias_at_rest(legodo *lo, const qmb_imu *imu, const qmb_imu_sample *u,
                         const double wkin_i[3], int still, double dt) {
  lo->still_for = still ? lo->still_for + dt : 0;
  if (!still || lo->still_for < lo->p.still_time) return;
  /* a running mean over the still time, the estimate so far weighted as
   * bias_prior seconds of it; at most the weight of bias_tau */
  double a = dt / fmin(lo->still_for - lo->p.still_time + dt + lo->p.bias_prior, lo->p.bias_tau);
  for (int k = 0; k < 3; k++)
    if (imu->gyro_axes & (1u << k))
      lo->gyro_bias[k] += a * ((double)u->gyro[k] - wkin_i[k] - lo->gyro_bias[k]);
  lo->bias_updates++;
}

/* complementary filter of the torso orientation; w_world: the torso's angular
 * velocity (gyro axes from the gyro, the others from the kinematics) */
static void attitude(legodo *lo, const qmb_input *in, double dt, double w_world[3]) {
  const qmb_model *m = lo->m;
  kinematic_rate(lo, dt);
  if (lo->imu_body < 0) {
    qt_quat_rotate(w_world, lo->quat, lo->w_kin);
    return;
  }
  const qmb_imu *imu = &m->imu[0];
  const qmb_imu_sample *u = &in->imu[0];
  double mq[4], wi[3], wb[3], corr[3] = {0, 0, 0}, gdev, an = 0;
  for (int k = 0; k < 4; k++) mq[k] = (double)imu->quat[k];
  qt_quat_normalize(mq);
  double wkin_i[3];
  qt_quat_rotate_inv(wkin_i, mq, lo->w_kin); /* kinematic rate in IMU axes */
  int gyro_ok = gyro_rate(lo, imu, u, wkin_i, wi, &gdev);
  qt_quat_rotate(wb, mq, wi);
  double gn =
      norm3((const double[3]){(double)m->gravity[0], (double)m->gravity[1], (double)m->gravity[2]});
  int acc_ok = acc_correction(lo, imu, u, mq, dt, gn, corr, &an);
  double wt[3], dq[4];
  for (int k = 0; k < 3; k++) wt[k] = (wb[k] + corr[k]) * dt;
  qt_quat_exp(dq, wt);
  qt_quat_mul(lo->quat, lo->quat, dq);
  qt_quat_normalize(lo->quat);
  qt_quat_rotate(w_world, lo->quat, wb);
  int still = gyro_ok && acc_ok && norm3(lo->w_still) < lo->p.still_kin_rate &&
              gdev < lo->p.still_gyro && fabs(an - gn) < lo->p.still_acc;
  bias_at_rest(lo, imu, u, wkin_i, still, dt);
}

/* the gyro lead (p.gyro_lead), as qmb's: the gyro's rate of change from its
 * last two accepted readings (over at least half the lead) leads every
 * body's angular velocity on the gyro's axes */
static void gyro_lead(legodo *lo, const qmb_input *in, double dt) {
  unsigned ok = 0;
  double lb[3] = {0, 0, 0};
  memset(lo->w_lead, 0, sizeof lo->w_lead);
  if (lo->imu_body >= 0 && lo->p.gyro_lead > 0) {
    const qmb_imu *imu = &lo->m->imu[0];
    const qmb_imu_sample *u = &in->imu[0];
    const double h = dt > lo->p.gyro_lead / 2 ? dt : lo->p.gyro_lead / 2;
    for (int k = 0; k < 3; k++) {
      const unsigned bit = 1u << k;
      const double g = (double)u->gyro[k];
      if (!(imu->gyro_axes & bit) || !(u->gyro_valid & bit) || !isfinite(g) ||
          (imu->gyro_range > 0 && fabs(g) >= (double)imu->gyro_range))
        continue;
      if (lo->gyro_prev_ok & bit) lb[k] = lo->p.gyro_lead * (g - lo->gyro_prev[k]) / h;
      lo->gyro_prev[k] = g;
      ok |= bit;
    }
  }
  lo->gyro_prev_ok = ok;
  if (!ok) return;
  double mq[4], q[4];
  for (int k = 0; k < 4; k++) mq[k] = (double)lo->m->imu[0].quat[k];
  qt_quat_normalize(mq);
  qt_quat_mul(q, lo->quat, mq);
  qt_quat_rotate(lo->w_lead, q, lb);
}

qmb_status legodo_step(legodo *lo, const qmb_input *in) {
  if (!lo || !in) return QMB_ERR_NULL;
  if (!lo->initialised) return QMB_ERR_NOT_INIT;
  double dt = (double)in->dt;
  if (!isfinite(dt) || !(dt > 0)) {
    lo->refused++;
    return QMB_ERR_DT;
  }
  const qmb_model *m = lo->m;
  lo->faults = 0;
  read_loads(lo, in);
  /* the first support: the more loaded foot, anchored at the start pose (the
   * soles are still those of the start's encoders) */
  if (lo->support < 0) {
    int best = 0;
    for (int c = 1; c < m->ncontact; c++)
      if (lo->load_valid[c] && (!lo->load_valid[best] || lo->load[c] > lo->load[best])) best = c;
    set_anchor(lo, best);
  }
  memcpy(lo->sole_quat_prev, lo->sole_quat, sizeof lo->sole_quat);
  read_encoders(lo, in);
  qmb_status st = soles(lo);
  if (st < 0) return st;
  double w_world[3];
  attitude(lo, in, dt, w_world);
  torso_from_anchor(lo);

  /* switch when another foot carries more by the margin */
  int s = lo->support, to = -1;
  double ls = lo->load_valid[s] ? lo->load[s] : 0, best = ls + lo->p.switch_margin * lo->weight;
  for (int c = 0; c < m->ncontact; c++)
    if (c != s && lo->load_valid[c] && lo->load[c] > best) {
      best = lo->load[c];
      to = c;
    }
  double shift[3] = {0, 0, 0};
  if (to >= 0) {
    double before[3];
    memcpy(before, lo->pos, sizeof before);
    set_anchor(lo, to);
    torso_from_anchor(lo);
    for (int k = 0; k < 3; k++) shift[k] = lo->pos[k] - before[k];
    lo->switches++;
  }
  track_zeros(lo, in, dt);

  st = outputs(lo, dt, shift, w_world);
  if (st < 0) return st;
  gyro_lead(lo, in, dt);
  double aa = lp_gain(lo->p.acc_comp_cutoff, dt);
  for (int k = 0; k < 3; k++) {
    lo->acc_kin[k] += aa * ((lo->body[0].vel[k] - lo->vel_prev[k]) / dt - lo->acc_kin[k]);
    lo->vel_prev[k] = lo->body[0].vel[k];
  }
  lo->time += dt;
  lo->steps++;
  return lo->faults ? QMB_WARN_INPUT : QMB_OK;
}

void legodo_get(const legodo *lo, legodo_out *out) {
  memset(out, 0, sizeof *out);
  const qmb_model *m = lo->m;
  memcpy(out->frame_pos, lo->pos, sizeof out->frame_pos);
  out->nbody = m ? m->nbody : 0;
  out->body = lo->body;
  memcpy(out->com, lo->com, sizeof out->com);
  memcpy(out->com_vel, lo->com_vel, sizeof out->com_vel);
  out->support = lo->support;
  memcpy(out->load, lo->load, sizeof out->load);
  memcpy(out->gyro_bias, lo->gyro_bias, sizeof out->gyro_bias);
  memcpy(out->w_lead, lo->w_lead, sizeof out->w_lead);
}
