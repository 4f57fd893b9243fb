/* qmb_model.c - default options, status strings, model check. */
#include "qmb_internal.h"
#include "qmb_la.h"

const char *qmb_status_str(qmb_status s) {
  switch (s) {
    case QMB_OK: return "ok";
    case QMB_WARN_INPUT: return "some sensor values rejected";
    case QMB_WARN_NOT_CONVERGED: return "position projection not converged";
    case QMB_WARN_PROJECTION: return "projection could not be solved";
    case QMB_WARN_NUMERIC: return "a body's filter step was refused";
    case QMB_ERR_NULL: return "null pointer";
    case QMB_ERR_MODEL: return "inconsistent model";
    case QMB_ERR_CAPACITY: return "model exceeds compile-time capacity";
    case QMB_ERR_DT: return "bad time step";
    case QMB_ERR_STATE: return "state not finite";
    case QMB_ERR_NOT_SPD: return "matrix not positive definite";
    case QMB_ERR_RANGE: return "index out of range";
    case QMB_ERR_NOT_INIT: return "not initialised (call qmb_reset)";
    case QMB_ERR_CONFIG: return "configuration mismatch (capacities, scalar type or version)";
  }
  return "unknown status";
}

const char *qmb_fault_str(unsigned bit) {
  switch (bit) {
    case QMB_FAULT_ACC: return "acc";
    case QMB_FAULT_GYRO: return "gyro";
    case QMB_FAULT_ENC: return "enc";
    case QMB_FAULT_ENC_RATE: return "enc_rate";
    case QMB_FAULT_FSR: return "fsr";
    case QMB_FAULT_POSFIX: return "posfix";
    case QMB_FAULT_PREDICT: return "predict";
    case QMB_FAULT_UPDATE: return "update";
    case QMB_FAULT_POS_PROJ: return "pos_proj";
    case QMB_FAULT_VEL_PROJ: return "vel_proj";
    case QMB_FAULT_NOT_CONV: return "not_conv";
    case QMB_FAULT_SMALL_PIVOT: return "small_pivot";
    case QMB_FAULT_COV_CLAMP: return "cov_clamp";
    case QMB_FAULT_SLIP: return "slip";
    case QMB_FAULT_CONTACT: return "contact";
    case QMB_FAULT_FSR_SAT: return "fsr_sat";
    case QMB_FAULT_REINIT: return "reinit";
    case QMB_FAULT_NO_SUPPORT: return "no_support";
    case QMB_FAULT_BIAS: return "bias";
    default: return "unknown";
  }
}

#define QMB_STR2_(x) #x
#define QMB_STR_(x) QMB_STR2_(x)

const char *qmb_version(void) {
  return QMB_STR_(QMB_VERSION_MAJOR) "." QMB_STR_(QMB_VERSION_MINOR) "." QMB_STR_(
      QMB_VERSION_PATCH);
}

unsigned long qmb_config_tag(void) { return QMB_CONFIG_TAG; }

unsigned long qmb_model_sum(const qmb_model *m) {
  /* FNV-1a over the bytes of the table */
  const unsigned char *p = (const unsigned char *)m;
  unsigned long h = 2166136261UL;
  for (unsigned long i = 0; i < (unsigned long)sizeof *m; i++) {
    h ^= p[i];
    h = (h * 16777619UL) & 0xffffffffUL;
  }
  return h;
}

/* Defaults, for a small humanoid with 12-bit encoders and a MEMS IMU.
 * Compliances are the variances of the constraint "measurements": joint
 * rows ~ encoder resolution (12 bit: 1.53 mrad LSB, 0.44 mrad std), contact
 * rows ~ a sole that gives by a millimetre and rolls by 10 mrad within one
 * step; a foot "at rest" moves by 3 cm/s and turns by 0.1 rad/s (the soles
 * of a walking NAO in the simulator: 3, 4 and 10 mm/s, 0.095 rad/s RMS
 * while loaded), on the horizontal axes and about the vertical alike: the
 * realistic profile's loaded soles turn faster (0.25-0.32 rad/s RMS about
 * x, 0.14-0.17 about y, 0.11-0.125 about z), but rows that loose let the
 * heading drift on long walks (README.md, "measured, not taken"). The
 * encoder rates' own variance is added to the angular-velocity rows
 * (enc_noise). The slip gate: chi^2 of 25 for three rows (p = 1.5e-5;
 * 20 and 16 measured, README.md). Anchors carry their own
 * uncertainty: placement at touchdown (a new foothold's heading within 1.1
 * degrees: in double support the kinematics of both legs tells it better
 * than the touchdown instant does) and a random walk while loaded (slip_*).
 * Float builds use looser numbers so the factorisation keeps its
 * precision. */
#ifdef QMB_USE_FLOAT
#define BY_TYPE(dbl, flt) QMB_R(flt)
#else
#define BY_TYPE(dbl, flt) QMB_R(dbl)
#endif

/* the reported covariances' consider terms (they change no estimate), as
 * measured on the realistic profile (README "Results"): the frame drift;
 * the tilt bias (0.5 degree: roll 0.47, pitch 0.37 RMS, seeds 1-3); the
 * velocity's lag (10 ms: the forward error's fit) and noise (7 mm/s: the
 * joints' play, chosen on seeds 1-3 and held on seeds 4-12) */
static void consider_defaults(qmb_options *o) {
  o->drift_scale_std = QMB_R(0.03);
  o->drift_yaw_walk = QMB_R(0.063);
  o->drift_yaw_rate_std = QMB_R(0.19);
  o->drift_grade_std = QMB_R(0.01);
  o->drift_stride = QMB_R(0.05);
  o->tilt_bias_std = QMB_R(0.0087);
  o->vel_lag_std = QMB_R(0.01);
  o->vel_noise_std = QMB_R(0.007);
}

/* moving, the contacts' heading errs like a gyro bias; standing still it
 * is right (qmb_step.c, walk_hold and standstill): the vertical gyro bias
 * is held for 1 s after a lift-off, a slip or a joint turned by 0.01 rad
 * (23 x enc_noise: no encoder's noise), and standing still the root's
 * vertical rate is 0 within 0.005 rad/s (a standing NAO's servos) */
static void still_defaults(qmb_options *o) {
  o->gyro_bias_hold_time = QMB_R(1.0);
  o->still_enc = QMB_R(0.01);
  o->still_rate = QMB_R(0.005);
}

void qmb_default_options(qmb_options *o) {
  if (!o) return;
  o->dt_min = QMB_R(1e-4);
  o->dt_max = QMB_R(1.0);
  o->dt_sub = QMB_R(0.01);
  o->imu_hold = QMB_R(0.03);
  o->max_iter = 2;
  o->max_lin = 1;
  o->relin_rot = QMB_R(0.02);
  o->project_pos = 1;
  o->project_vel = 1;
  /* the scalar type's precision sets these: BY_TYPE(double, float) */
  o->tol = BY_TYPE(1e-5, 2e-5);
  o->comp_joint_pos = BY_TYPE(1e-8, 1e-7);
  o->comp_joint_rot = BY_TYPE(2e-7, 1e-6);
  o->pivot_warn = BY_TYPE(1e-10, 1e-5);
  o->var_min = BY_TYPE(1e-14, 1e-10);
  o->comp_contact_pos = QMB_R(1e-6);
  o->comp_contact_rot = QMB_R(1e-4);
  o->comp_joint_vel = QMB_R(1e-6);
  o->comp_joint_angvel = QMB_R(1e-4);
  o->comp_contact_vel = QMB_R(1e-3);
  o->comp_contact_angvel = QMB_R(1e-2);
  o->comp_contact_angvel_yaw = QMB_R(1e-2);
  o->var_max_pos = QMB_R(1.0);
  o->var_max_vel = QMB_R(100.0);
  o->ukf_kappa = 0;
  o->enc_max = QMB_R(6.2831853);
  o->enc_rate_max = QMB_R(50.0);
  o->enc_noise = QMB_R(4.4e-4);
  o->fsr_max = QMB_R(1000.0);
  o->gyro_bias_std0 = QMB_R(0.02);
  o->gyro_bias_walk = QMB_R(5e-4);
  o->gyro_scale_std = QMB_R(0.05);
  o->acc_bias_std0 = QMB_R(0.1);
  o->acc_bias_walk = QMB_R(1e-3);
  o->contact_on_frac = QMB_R(0.08);
  o->contact_off_frac = QMB_R(0.04);
  o->fsr_cell_max = QMB_R(1000.0);
  o->fsr_zero_tau = QMB_R(0.2);
  o->swing_height = QMB_R(0.01);
  o->swing_speed = QMB_R(0.3);
  o->stuck_time = QMB_R(0.15);
  o->anchor_pos_std0 = QMB_R(1e-3);
  o->anchor_rot_std0 = QMB_R(2e-2);
  o->slip_pos = QMB_R(2e-3);
  o->slip_z = QMB_R(5e-4);
  o->slip_tilt = QMB_R(5e-3);
  o->slip_yaw = QMB_R(3e-3);
  o->slip_gate = QMB_R(25);
  /* a sole that slipped tends to go on sliding and pivoting (a slippery
   * patch, a foot pushed round): for 0.5 s its zero-velocity rows count 2x
   * less and its zero-angular-velocity rows 30x (README, "Slipped feet": the
   * measurements; the linear rows stay stiff enough for the velocity gate to
   * see a sliding foot at once) */
  o->slip_soften_vel = QMB_R(2);
  o->slip_soften_angvel = QMB_R(30);
  o->slip_soften_time = QMB_R(0.5);
  consider_defaults(o);
  /* shocks (an impact, a hard landing) leave errors the accelerometer bias
   * must not absorb (as PX4's EKF2 inhibits its bias learning): 4 m/s^2 is
   * above what walking gives (measured: 2.4 on the twin, 6.3 peak on the
   * realistic profile's hardest landings), below an impact's 9 */
  o->acc_bias_learn_acc = QMB_R(4.0);
  o->acc_bias_learn_time = QMB_R(0.5);
  still_defaults(o);
  /* a walking biped is never airborne for long: without any contact for
   * 0.5 s it is lifted or lying on the floor, and inertial integration alone
   * would run away (the one-body UKF: tens of metres in 20 s) */
  o->support_gap = QMB_R(0.5);
  o->no_support_vel = QMB_R(0.5);
  o->no_support_acc = QMB_R(1.0);
  /* walking, the NAO's torso stays within 20 degrees of upright; 60 is down */
  o->fall_tilt = QMB_R(1.05);
  /* a flat floor: footholds agree within 0.5 degree and 3 mm */
  o->floor_tilt_std = QMB_R(0.01);
  o->floor_height_std = QMB_R(0.003);
  /* the gyro's latency is the robot's, not the filter's: none unless told */
  o->gyro_lead = 0;
}

/* a model's lengths, masses, inertias and gravity within what a robot can
 * have: finite is not enough (a finite but absurd offset puts the bodies a
 * light-year away, a CoM at 1e300 m overflows) */
#define MODEL_LEN QMB_R(100)     /* m: any offset or lever arm */
#define MODEL_MASS QMB_R(1e4)    /* kg: any body or link */
#define MODEL_INERTIA QMB_R(1e4) /* kg m^2 */
static int bounded(const qmb_real *v, int n, qmb_real lim) {
  for (int i = 0; i < n; i++) {
    if (!qmb_finite(v[i]) || QMB_FABS(v[i]) > lim) return 0;
  }
  return 1;
}
static int len_ok(const qmb_real v[3]) { return bounded(v, 3, MODEL_LEN); }

static int unit3(const qmb_real v[3]) {
  qmb_real n = qmb_v3_norm(v);
  return qmb_finite(n) && QMB_FABS(n - 1) < QMB_R(1e-4);
}

static int unit4(const qmb_real q[4]) {
  qmb_real n = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
  return qmb_finite(n) && QMB_FABS(n - 1) < QMB_R(1e-4);
}

static int hinge_ok(const qmb_model *m, const qmb_hinge *h) {
  if (!unit3(h->axis) || !len_ok(h->pos)) return 0;
  if (h->encoder < -1 || h->encoder >= m->nenc) return 0;
  /* 0 reads as 1; anything else a plausible gear ratio */
  qmb_real sc = QMB_FABS(h->scale);
  return (h->scale == 0 || (sc >= QMB_R(1e-3) && sc <= QMB_R(1e3))) && qmb_finite(h->offset) &&
         QMB_FABS(h->offset) <= QMB_R(100);
}

/* a standard deviation whose variance is a usable positive number */
static int std_ok(qmb_real s) {
  const qmb_real v = qmb_round(s * s);
  return s > 0 && qmb_finite(v) && v > 0 && v < QMB_R(1e12);
}

static int nonzero3(const qmb_real v[3]) { return v[0] != 0 || v[1] != 0 || v[2] != 0; }

/* the counts against the capacities, the tree, gravity */
static qmb_status check_counts(const qmb_model *m) {
  if (m->nbody < 1 || m->njoint < 0 || m->nkin < 0 || m->nimu < 0 || m->nposfix < 0 ||
      m->ncontact < 0 || m->nenc < 0 || m->nfsr < 0)
    return QMB_ERR_MODEL;
  if (m->nbody > QMB_MAX_BODIES || m->njoint > QMB_MAX_JOINTS || m->nkin > QMB_MAX_KIN ||
      m->nimu > QMB_MAX_IMUS || m->nposfix > QMB_MAX_POSFIX || m->ncontact > QMB_MAX_CONTACTS ||
      m->nenc > QMB_MAX_ENCODERS || m->nfsr > QMB_MAX_FSR)
    return QMB_ERR_CAPACITY;
  /* every joint gives at most 6 rows, every contact 6 */
  if (6 * (m->njoint + m->ncontact) > QMB_MAX_ROWS) return QMB_ERR_CAPACITY;
  /* a tree: joint j attaches body j + 1 to an earlier body */
  if (m->njoint != m->nbody - 1) return QMB_ERR_MODEL;
  if (!bounded(m->gravity, 3, QMB_R(100))) return QMB_ERR_MODEL;
  return QMB_OK;
}

/* the bodies' masses, inertias, input noise and initial spreads */
static qmb_status check_bodies(const qmb_model *m) {
  for (int i = 0; i < m->nbody; i++) {
    const qmb_body *b = &m->body[i];
    if (!(b->mass > 0) || !(b->mass <= MODEL_MASS)) return QMB_ERR_MODEL;
    if (!len_ok(b->ipos) || !bounded(b->inertia, 9, MODEL_INERTIA)) return QMB_ERR_MODEL;
    if (!(b->acc_std >= 0) || !(b->angacc_std >= 0) || !qmb_finite(b->acc_std * b->acc_std) ||
        !qmb_finite(b->angacc_std * b->angacc_std) || !std_ok(b->pos_std0) || !std_ok(b->vel_std0))
      return QMB_ERR_MODEL;
  }
  return QMB_OK;
}

/* the joints and their hinges */
static qmb_status check_joints(const qmb_model *m) {
  for (int j = 0; j < m->njoint; j++) {
    const qmb_joint *jt = &m->joint[j];
    if (jt->child != j + 1 || jt->parent < 0 || jt->parent >= jt->child) return QMB_ERR_MODEL;
    if (jt->nhinge < 0 || jt->nhinge > QMB_MAX_HINGES) return QMB_ERR_MODEL;
    if (!len_ok(jt->pos_parent) || !len_ok(jt->pos_child) || !unit4(jt->quat_parent) ||
        !unit4(jt->quat_child))
      return QMB_ERR_MODEL;
    int unmeasured = 0;
    for (int k = 0; k < jt->nhinge; k++) {
      if (!hinge_ok(m, &jt->hinge[k])) return QMB_ERR_MODEL;
      /* an offset after an unmeasured hinge would move with an angle that
       * only the estimate knows: not supported */
      if (unmeasured && nonzero3(jt->hinge[k].pos)) return QMB_ERR_MODEL;
      if (jt->hinge[k].encoder < 0) unmeasured++;
    }
    if (unmeasured > 1) return QMB_ERR_MODEL;
  }
  return QMB_OK;
}

/* the kinematic links */
static qmb_status check_kin(const qmb_model *m) {
  for (int k = 0; k < m->nkin; k++) {
    const qmb_kin *l = &m->kin[k];
    if (l->body < 0 || l->body >= m->nbody || l->parent < -1 || l->parent >= k)
      return QMB_ERR_MODEL;
    if (l->parent >= 0 && m->kin[l->parent].body != l->body) return QMB_ERR_MODEL;
    if (!len_ok(l->pos) || !unit4(l->quat) || !len_ok(l->ipos)) return QMB_ERR_MODEL;
    if (!(l->mass >= 0) || !(l->mass <= MODEL_MASS)) return QMB_ERR_MODEL;
    if (nonzero3(l->hinge.pos)) return QMB_ERR_MODEL; /* a link's offset is its pos */
    qmb_real an = qmb_v3_norm(l->hinge.axis);
    if (an != 0 && !hinge_ok(m, &l->hinge)) return QMB_ERR_MODEL;
    if (an == 0 && (l->hinge.encoder < -1 || l->hinge.encoder >= m->nenc)) return QMB_ERR_MODEL;
  }
  return QMB_OK;
}

/* the IMUs, position fixes and contacts */
static qmb_status check_sensors(const qmb_model *m) {
  for (int i = 0; i < m->nimu; i++) {
    const qmb_imu *u = &m->imu[i];
    if (u->body < 0 || u->body >= m->nbody || u->gyro_axes > 7u) return QMB_ERR_MODEL;
    if (!len_ok(u->pos) || !unit4(u->quat)) return QMB_ERR_MODEL;
    if (!std_ok(u->acc_noise) || !std_ok(u->gyro_noise) || !(u->acc_range >= 0) ||
        !(u->gyro_range >= 0) || !qmb_finite(u->acc_range) || !qmb_finite(u->gyro_range))
      return QMB_ERR_MODEL;
  }
  for (int i = 0; i < m->nposfix; i++) {
    const qmb_posfix *p = &m->posfix[i];
    if (p->body < 0 || p->body >= m->nbody || p->axes > 7u || !std_ok(p->noise) || !len_ok(p->pos))
      return QMB_ERR_MODEL;
  }
  for (int c = 0; c < m->ncontact; c++) {
    const qmb_contact *ct = &m->contact[c];
    if (ct->body < 0 || ct->body >= m->nbody) return QMB_ERR_MODEL;
    if (ct->nfsr < 0 || ct->nfsr > QMB_MAX_FSR_PER_CONTACT) return QMB_ERR_CAPACITY;
    for (int k = 0; k < ct->nfsr; k++) {
      if (ct->fsr[k] < 0 || ct->fsr[k] >= m->nfsr) return QMB_ERR_MODEL;
    }
    if (!len_ok(ct->pos) || !unit4(ct->quat)) return QMB_ERR_MODEL;
  }
  return QMB_OK;
}

/* every one of v[0..n) at least 0 and finite */
static int all_nonneg(const qmb_real *v, unsigned n) {
  for (unsigned i = 0; i < n; i++) {
    if (!(v[i] >= 0) || !qmb_finite(v[i])) return 0;
  }
  return 1;
}

/* the options */
static qmb_status check_options(const qmb_options *o) {
  if (!(o->dt_min > 0) || !(o->dt_max >= o->dt_min) || !(o->dt_sub > 0) ||
      !(o->dt_max <= o->dt_sub * QMB_MAX_SUBSTEPS) || !qmb_finite(o->dt_max))
    return QMB_ERR_MODEL;
  if (!(o->tol > 0) || !qmb_finite(o->tol) || o->max_iter < 1 || o->max_iter > QMB_MAX_ITER ||
      o->max_lin < 1 || o->max_lin > o->max_iter)
    return QMB_ERR_MODEL;
  const qmb_real nonneg[] = {o->comp_joint_pos,
                             o->comp_joint_rot,
                             o->comp_contact_pos,
                             o->comp_contact_rot,
                             o->comp_joint_vel,
                             o->comp_joint_angvel,
                             o->comp_contact_vel,
                             o->comp_contact_angvel,
                             o->comp_contact_angvel_yaw,
                             o->pivot_warn,
                             o->var_min,
                             o->ukf_kappa,
                             o->enc_noise,
                             o->gyro_bias_std0,
                             o->gyro_bias_walk,
                             o->gyro_scale_std,
                             o->acc_bias_std0,
                             o->acc_bias_walk,
                             o->anchor_pos_std0,
                             o->anchor_rot_std0,
                             o->slip_pos,
                             o->slip_z,
                             o->slip_tilt,
                             o->slip_yaw,
                             o->slip_gate,
                             o->slip_soften_time,
                             o->drift_scale_std,
                             o->drift_yaw_walk,
                             o->drift_yaw_rate_std,
                             o->drift_grade_std,
                             o->tilt_bias_std,
                             o->floor_tilt_std,
                             o->floor_height_std,
                             o->acc_bias_learn_acc,
                             o->acc_bias_learn_time,
                             o->gyro_bias_hold_time,
                             o->still_enc,
                             o->still_rate,
                             o->support_gap,
                             o->no_support_vel,
                             o->no_support_acc,
                             o->fall_tilt,
                             o->gyro_lead,
                             o->vel_lag_std,
                             o->vel_noise_std,
                             o->relin_rot};
  if (!all_nonneg(nonneg, sizeof nonneg / sizeof nonneg[0])) return QMB_ERR_MODEL;
  if (!(o->gyro_lead <= QMB_GYRO_LEAD_MAX) || !(o->vel_lag_std <= 1)) return QMB_ERR_MODEL;
  if (!(o->vel_noise_std <= 10)) return QMB_ERR_MODEL; /* m/s: more is no walking robot's */
  if (!(o->slip_soften_vel >= 1) || !(o->slip_soften_vel <= QMB_R(1e6)) ||
      !(o->slip_soften_angvel >= 1) || !(o->slip_soften_angvel <= QMB_R(1e6)))
    return QMB_ERR_MODEL;
  /* the reported covariances' consider terms within what they can mean (a
   * finite but absurd std would square to inf): scales and grades up to 1,
   * angles and angle rates up to pi */
  const qmb_real unit[] = {o->drift_scale_std, o->drift_grade_std, o->gyro_scale_std};
  const qmb_real angle[] = {o->tilt_bias_std, o->drift_yaw_walk, o->drift_yaw_rate_std};
  for (int i = 0; i < 3; i++) {
    if (!(unit[i] <= 1) || !(angle[i] <= QMB_R(3.14159265358979))) return QMB_ERR_MODEL;
  }
  if (!(o->var_max_pos > o->var_min) || !(o->var_max_vel > o->var_min) || !(o->enc_max > 0) ||
      !(o->enc_rate_max > 0) || !(o->fsr_max > 0))
    return QMB_ERR_MODEL;
  if (!(o->contact_off_frac >= 0) || !(o->contact_on_frac > o->contact_off_frac) ||
      !(o->contact_on_frac <= 1))
    return QMB_ERR_MODEL;
  const qmb_real positive[] = {o->fsr_cell_max, o->fsr_zero_tau, o->swing_height, o->swing_speed,
                               o->stuck_time,   o->imu_hold,     o->drift_stride};
  for (unsigned i = 0; i < sizeof positive / sizeof positive[0]; i++) {
    if (!(positive[i] > 0) || !qmb_finite(positive[i])) return QMB_ERR_MODEL;
  }
  return QMB_OK;
}

qmb_status qmb_model_check_(const qmb_model *m, unsigned long caller_tag,
                            unsigned long model_size) {
  if (!m) return QMB_ERR_NULL;
  /* the caller, the table and the library must see the same structs */
  if (caller_tag != QMB_CONFIG_TAG || model_size != (unsigned long)sizeof(qmb_model) ||
      m->config_tag != QMB_CONFIG_TAG)
    return QMB_ERR_CONFIG;
  qmb_status st = check_counts(m);
  if (st == QMB_OK) st = check_bodies(m);
  if (st == QMB_OK) st = check_joints(m);
  if (st == QMB_OK) st = check_kin(m);
  if (st == QMB_OK) st = check_sensors(m);
  if (st == QMB_OK) st = check_options(&m->opt);
  return st;
}
