/* test_common.c - the common mode: the root's filter with the IMU biases,
 * measurement updates, the rigid transport to the bodies, the bodies' whole
 * covariances, consistency (NEES). */
#include "ref_ukf.h"

static qmb_data d;

static void one_body(qmb_model *m) {
  rng_t r = {1};
  tm_model(m, "one", 1, 0, &r);
}

/* an IMU on the root, off its centre of mass, with a rotated mount */
static void add_imu(qmb_model *m, unsigned axes, double acc_noise, double gyro_noise) {
  m->nimu = 1;
  qmb_imu *u = &m->imu[0];
  u->body = 0;
  u->pos[0] = (qmb_real)-0.03;
  u->pos[1] = (qmb_real)0.02;
  u->pos[2] = (qmb_real)0.05;
  const qmb_real rv[3] = {0.2, -0.4, 0.7};
  qmb_quat_exp(u->quat, rv);
  u->has_acc = 1;
  u->gyro_axes = axes;
  u->acc_noise = (qmb_real)acc_noise;
  u->gyro_noise = (qmb_real)gyro_noise;
}

/* the linear-Gaussian toy: one body without IMU, acceleration std sa and no
 * angular acceleration, a position fix of all three axes with noise sz at
 * lever_x (body x) from its centre of mass; no projection */
static void linear_toy(qmb_model *m, double sa, double sz, double lever_x) {
  one_body(m);
  m->body[0].acc_std = (qmb_real)sa;
  m->body[0].angacc_std = 0;
  m->nposfix = 1;
  m->posfix[0].body = 0;
  qmb_la_copy(m->posfix[0].pos, m->body[0].ipos, 3);
  m->posfix[0].pos[0] += (qmb_real)lever_x;
  m->posfix[0].axes = 7;
  m->posfix[0].noise = (qmb_real)sz;
  m->opt.project_pos = m->opt.project_vel = 0;
}

/* one body with a two-axis (x, y) gyro of noise gyro_noise and no
 * accelerometer (add_imu), the gyro bias known to be zero */
static void gyro_body(qmb_model *m, double gyro_noise) {
  one_body(m);
  add_imu(m, 3, 1, gyro_noise);
  m->imu[0].has_acc = 0;
  m->opt.gyro_bias_std0 = 0;
}

/* the IMU sample of a body moving with CoM acceleration a (world), angular
 * velocity w (world, constant), orientation q: specific force at the site
 * and gyro, sensor axes, plus biases */
static void imu_sample(const qmb_model *m, const qmb_state *t, const qmb_real a[3], qmb_input *in,
                       const qmb_real bg[3], const qmb_real ba[3]) {
  const qmb_imu *u = &m->imu[0];
  qmb_real qs[4], r[3], rw[3], wr[3], wwr[3], f[3];
  qmb_quat_mul(qs, t->q, u->quat);
  for (int i = 0; i < 3; i++) r[i] = u->pos[i] - m->body[0].ipos[i];
  qmb_quat_rotate(rw, t->q, r);
  qmb_v3_cross(wr, t->w, rw);
  qmb_v3_cross(wwr, t->w, wr);
  for (int i = 0; i < 3; i++) f[i] = a[i] + wwr[i] - m->gravity[i];
  qmb_quat_rotate_inv(in->imu[0].acc, qs, f);
  qmb_quat_rotate_inv(in->imu[0].gyro, qs, t->w);
  for (int i = 0; i < 3; i++) {
    in->imu[0].acc[i] += ba ? ba[i] : 0;
    in->imu[0].gyro[i] += bg ? bg[i] : 0;
  }
  in->imu[0].acc_valid = 1;
  in->imu[0].gyro_valid = 7;
}

/* the filter's own covariance: without the tilt bias, the gyro's scale
 * error and the velocity's lag and noise (the drift is 0 here) */
static void root_cov(qmb_real P[144]) {
  d.drift_tilt = 0;
  qmb_la_zero(d.drift_W, 9);
  qmb_la_zero(d.drift_V, 9);
  ck_assert_int_eq(qmb_get_cov(d.model, &d, 0, P), QMB_OK);
}

/* the reference Kalman filter on (p, v), its prediction: F = [I dt I; 0 I],
 * Q = sa^2 [dt^4/4 dt^3/2; dt^3/2 dt^2] */
static void ref_kf_predict(const double x[6], const double K6[36], double dt, double sa,
                           double xn[6], double Pn[36]) {
  for (int i = 0; i < 3; i++) {
    xn[i] = x[i] + dt * x[3 + i];
    xn[3 + i] = x[3 + i];
  }
  for (int i = 0; i < 6; i++) {
    for (int j = 0; j < 6; j++) {
      double v = K6[i * 6 + j];
      if (i < 3) v += dt * K6[(i + 3) * 6 + j];
      if (j < 3) v += dt * K6[i * 6 + j + 3];
      if (i < 3 && j < 3) v += dt * dt * K6[(i + 3) * 6 + j + 3];
      Pn[i * 6 + j] = v;
    }
  }
  double va = sa * sa;
  for (int i = 0; i < 3; i++) {
    Pn[i * 6 + i] += va * dt * dt * dt * dt / 4;
    Pn[i * 6 + 3 + i] += va * dt * dt * dt / 2;
    Pn[(3 + i) * 6 + i] += va * dt * dt * dt / 2;
    Pn[(3 + i) * 6 + 3 + i] += va * dt * dt;
  }
}

/* its update with the position z (noise sz per axis), H = [I 0] */
static void ref_kf_update(const double xn[6], const double Pn[36], const double z[3], double sz,
                          double x[6], double K6[36]) {
  qmb_real Sm[9];
  for (int i = 0; i < 3; i++) {
    for (int j = 0; j < 3; j++) Sm[i * 3 + j] = (qmb_real)(Pn[i * 6 + j] + (i == j ? sz * sz : 0));
  }
  ck_assert_int_eq(qmb_la_chol(Sm, 3, 3, NULL), 0);
  double Kg[6][3];
  for (int i = 0; i < 6; i++) {
    qmb_real row[3] = {(qmb_real)Pn[i * 6], (qmb_real)Pn[i * 6 + 1], (qmb_real)Pn[i * 6 + 2]};
    qmb_la_chol_solve(Sm, 3, 3, row);
    for (int j = 0; j < 3; j++) Kg[i][j] = row[j];
  }
  double nu[3];
  for (int i = 0; i < 3; i++) nu[i] = z[i] - xn[i];
  for (int i = 0; i < 6; i++) {
    x[i] = xn[i];
    for (int j = 0; j < 3; j++) x[i] += Kg[i][j] * nu[j];
  }
  for (int i = 0; i < 6; i++) {
    for (int j = 0; j < 6; j++) {
      double s = 0;
      for (int l = 0; l < 3; l++) s += Kg[i][l] * Pn[l * 6 + j];
      K6[i * 6 + j] = Pn[i * 6 + j] - s;
    }
  }
}

/* the root's state and its (p, v) covariance (rows idx of the 12) equal the
 * reference's (x, K6) after step k */
static void check_root_is_kf(const double x[6], const double K6[36], const int idx[6], int k) {
  qmb_real Pq[144];
  root_cov(Pq);
  for (int i = 0; i < 3; i++) {
    ck_assert_msg(fabs(d.x[0].p[i] - x[i]) < TOL(1e-11, 1e-5), "p step %d", k);
    ck_assert_msg(fabs(d.x[0].v[i] - x[3 + i]) < TOL(1e-10, 1e-4), "v step %d", k);
  }
  for (int i = 0; i < 6; i++) {
    for (int j = 0; j < 6; j++) {
      double u = Pq[idx[i] * 12 + idx[j]], ref = K6[i * 6 + j];
      ck_assert_msg(fabs(u - ref) <= TOL(1e-9, 1e-3) * fabs(K6[i * 6 + i]) + TOL(1e-15, 1e-9),
                    "P[%d][%d] step %d: %g vs %g", i, j, k, u, ref);
    }
  }
}

/* On a linear-Gaussian system the filter must be the Kalman filter: a body
 * without accelerometer (zero-mean acceleration input) is a constant-velocity
 * model in (p, v), and a position fix of a point off its centre of mass
 * (a lever arm, linear while the body does not turn) is linear. */
START_TEST(test_linear_kf_equivalence) {
  qmb_model m;
  const double sa = 2.0, sz = 0.05, dt = 0.005;
  linear_toy(&m, sa, sz, 0.1); /* a lever arm of 0.1 m */
  ck_assert_int_eq(qmb_model_check(&m), QMB_OK);
  const qmb_real p0[3] = {0.1, -0.2, 0.3}, q0[4] = {1, 0, 0, 0};
  ck_assert_int_eq(qmb_reset(&m, &d, p0, q0, NULL), QMB_OK);

  /* random SPD covariance in (p, v); the rotation known exactly (so the
   * lever arm does not turn) */
  rng_t r = {2024};
  qmb_real S6[36], P[144];
  rng_spd(&r, S6, 6, 0.05, 1e-4);
  memset(P, 0, sizeof P);
  const int idx[6] = {0, 1, 2, 6, 7, 8};
  for (int i = 0; i < 6; i++) {
    for (int j = 0; j < 6; j++) P[idx[i] * 12 + idx[j]] = S6[i * 6 + j];
  }
  for (int i = 3; i < 6; i++) P[i * 12 + i] = P[(i + 6) * 12 + i + 6] = (qmb_real)1e-14;
  qmb_state x0 = d.x[0];
  x0.v[0] = (qmb_real)0.3;
  x0.v[2] = (qmb_real)-0.1;
  ck_assert_int_eq(qmb_set_body(&m, &d, 0, &x0, P), QMB_OK);
  qmb_real lever[3];
  for (int i = 0; i < 3; i++) lever[i] = m.posfix[0].pos[i] - m.body[0].ipos[i];

  /* reference Kalman filter on (p, v) */
  double x[6], K6[36];
  for (int i = 0; i < 3; i++) {
    x[i] = x0.p[i];
    x[3 + i] = x0.v[i];
  }
  for (int i = 0; i < 36; i++) K6[i] = S6[i];
  qmb_input in;
  for (int k = 0; k < 60; k++) {
    qmb_input_clear(&in, (qmb_real)dt);
    in.posfix_valid = 1;
    for (int i = 0; i < 3; i++)
      in.posfix[0][i] = (qmb_real)(p0[i] + lever[i] + 0.02 * k * dt + sz * rng_n(&r));
    ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_OK);
    double Pn[36], xn[6], z[3];
    ref_kf_predict(x, K6, dt, sa, xn, Pn);
    /* the lever arm is a constant offset */
    for (int i = 0; i < 3; i++) z[i] = in.posfix[0][i] - lever[i];
    ref_kf_update(xn, Pn, z, sz, x, K6);
    check_root_is_kf(x, K6, idx, k);
  }
  /* a fix that is not finite is skipped and flagged: the step is the
   * prediction alone (the reference without its update) */
  qmb_input_clear(&in, (qmb_real)dt);
  in.posfix_valid = 1;
  in.posfix[0][0] = (qmb_real)NAN;
  const unsigned long nf = d.count.input_faults;
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_WARN_INPUT);
  ck_assert(d.faults & QMB_FAULT_POSFIX);
  ck_assert_uint_eq(d.count.input_faults, nf + 1);
  double Pn[36], xn[6];
  ref_kf_predict(x, K6, dt, sa, xn, Pn);
  check_root_is_kf(xn, Pn, idx, 60);
  /* the CoM accessor: the body's centre of mass and its velocity, either
   * output optional */
  qmb_real com[3], vel[3];
  qmb_get_com(&d, com, vel);
  for (int i = 0; i < 3; i++) ck_assert(com[i] == d.com[i] && vel[i] == d.com_vel[i]);
  ck_assert(qmb_v3_norm(d.com_vel) > 0); /* it moves at 0.02 m/s */
  qmb_get_com(&d, NULL, vel);
  qmb_get_com(&d, com, NULL);
  qmb_get_com(NULL, com, vel);
}
END_TEST

/* A single body spinning and accelerating under exact IMU input (the IMU
 * off the centre of mass, rotated mount) is tracked; quaternions stay unit,
 * covariances symmetric positive definite. Wrong lever-arm signs or an
 * ignored mount rotation make it fail. */
START_TEST(test_spinning_body_exact_imu) {
  qmb_model m;
  one_body(&m);
  add_imu(&m, 7, 1e-4, 1e-4);
  m.body[0].acc_std = 0;
  m.body[0].angacc_std = (qmb_real)1e-3;
  m.body[0].pos_std0 = (qmb_real)1e-4;
  m.body[0].vel_std0 = (qmb_real)1e-4;
  m.opt.gyro_bias_std0 = m.opt.acc_bias_std0 = 0; /* exact sensors */
  ck_assert_int_eq(qmb_model_check(&m), QMB_OK);
  const qmb_real p0[3] = {0, 0, 1};
  qmb_real q0[4] = {0.9, 0.1, -0.3, 0.2};
  qmb_quat_normalize(q0);
  ck_assert_int_eq(qmb_reset(&m, &d, p0, q0, NULL), QMB_OK);
  qmb_state t = d.x[0];
  const qmb_real w[3] = {0.3, -0.5, 1.0};
  qmb_la_copy(t.w, w, 3);
  ck_assert_int_eq(qmb_set_body(&m, &d, 0, &t, NULL), QMB_OK);
  const double dt = 0.005;
  qmb_input in;
  for (int k = 0; k < 400; k++) {
    double tk = k * dt;
    qmb_real a[3] = {(qmb_real)(0.5 * cos(tk)), (qmb_real)(0.3 * sin(2 * tk)), (qmb_real)0.2};
    qmb_input_clear(&in, (qmb_real)dt);
    imu_sample(&m, &t, a, &in, NULL, NULL);
    ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_OK);
    /* truth with the same discretisation as eq. 2 */
    qmb_real dth[3];
    for (int i = 0; i < 3; i++) {
      t.p[i] += (qmb_real)(dt * t.v[i] + 0.5 * dt * dt * a[i]);
      t.v[i] += (qmb_real)(dt * a[i]);
      dth[i] = (qmb_real)(dt * t.w[i]);
    }
    qmb_quat_boxplus(t.q, dth);
    const qmb_real *q = d.x[0].q;
    ck_assert(fabs(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3] - 1) < TOL(1e-12, 1e-5));
    qmb_real P[144], L[144];
    root_cov(P);
    for (int i = 0; i < 12; i++) {
      for (int j = 0; j < 12; j++) ck_assert(P[i * 12 + j] == P[j * 12 + i]);
    }
    qmb_la_copy(L, P, 144);
    ck_assert_int_eq(qmb_la_chol(L, 12, 12, NULL), 0);
  }
  qmb_real dx[12];
  tm_boxminus(dx, &d.x[0], &t);
  for (int i = 0; i < 3; i++) {
    ck_assert_msg(fabs(dx[i]) < TOL(2e-5, 2e-3), "position error %g", dx[i]);
    ck_assert_msg(fabs(dx[3 + i]) < TOL(2e-5, 2e-3), "rotation error %g", dx[3 + i]);
    ck_assert_msg(fabs(dx[6 + i]) < TOL(1e-4, 5e-3), "velocity error %g", dx[6 + i]);
    ck_assert_msg(fabs(dx[9 + i]) < TOL(1e-4, 5e-3), "angular velocity error %g", dx[9 + i]);
  }
}
END_TEST

/* two-axis gyro (the NAO's): an update uses exactly the present axes, and a
 * rotation about the missing axis is not observed */
START_TEST(test_gyro_subset) {
  qmb_model m;
  gyro_body(&m, 1e-3);
  const qmb_real id[4] = {1, 0, 0, 0};
  qmb_la_copy(m.imu[0].quat, id, 4);
  m.body[0].angacc_std = 1;
  ck_assert_int_eq(qmb_model_check(&m), QMB_OK);
  const qmb_real p0[3] = {0, 0, 0};
  ck_assert_int_eq(qmb_reset(&m, &d, p0, id, NULL), QMB_OK);
  qmb_input in;
  for (int k = 0; k < 100; k++) {
    qmb_input_clear(&in, (qmb_real)0.005);
    in.imu[0].gyro_valid = 7; /* z given but not in the model: ignored */
    in.imu[0].gyro[0] = (qmb_real)0.2;
    in.imu[0].gyro[1] = (qmb_real)-0.1;
    in.imu[0].gyro[2] = 5;
    ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_OK);
  }
  qmb_real wb[3], P[144];
  qmb_quat_rotate_inv(wb, d.x[0].q, d.x[0].w);
  ck_assert_msg(fabs(wb[0] - 0.2) < TOL(0.01, 0.02), "wx %g", wb[0]);
  ck_assert_msg(fabs(wb[1] + 0.1) < TOL(0.01, 0.02), "wy %g", wb[1]);
  ck_assert_msg(fabs(wb[2]) < 0.1, "wz %g (unobserved: stays at its prior)", wb[2]);
  root_cov(P);
  ck_assert(P[11 * 12 + 11] > 10 * P[9 * 12 + 9]);
  ck_assert(P[11 * 12 + 11] > 10 * P[10 * 12 + 10]);
}
END_TEST

/* a body at rest (a position fix holds it): a constant gyro bias is
 * estimated on the axes that exist, and the angular-velocity output is
 * bias-free; an accelerometer bias along z is estimated too */
START_TEST(test_bias_converges) {
  qmb_model m;
  one_body(&m);
  add_imu(&m, 3, 0.01, 0.001);
  /* a mount turned about the vertical only: with a tilted two-axis gyro the
   * rate about the missing axis has a vertical part that no sensor sees,
   * and the biases are not observable any more */
  const qmb_real yaw_mount[3] = {0, 0, 0.7};
  qmb_quat_exp(m.imu[0].quat, yaw_mount);
  m.nposfix = 1;
  m.posfix[0].body = 0;
  qmb_la_copy(m.posfix[0].pos, m.body[0].ipos, 3);
  m.posfix[0].axes = 7;
  m.posfix[0].noise = (qmb_real)0.001;
  m.body[0].angacc_std = (qmb_real)0.1;
  m.opt.gyro_bias_std0 = (qmb_real)0.05;
  m.opt.acc_bias_std0 = (qmb_real)0.2;
  ck_assert_int_eq(qmb_model_check(&m), QMB_OK);
  const qmb_real p0[3] = {0, 0, 0.3}, q0[4] = {1, 0, 0, 0};
  ck_assert_int_eq(qmb_reset(&m, &d, p0, q0, NULL), QMB_OK);
  qmb_state t = d.x[0];
  rng_t r = {11};
  const qmb_real bg[3] = {0.03, -0.02, 0.5 /* absent axis */}, ba[3] = {0, 0, 0.15};
  const qmb_real zero[3] = {0, 0, 0};
  qmb_input in;
  for (int k = 0; k < 4000; k++) {
    qmb_input_clear(&in, (qmb_real)0.005);
    imu_sample(&m, &t, zero, &in, bg, ba);
    for (int i = 0; i < 3; i++) {
      in.imu[0].gyro[i] += (qmb_real)(0.014 * rng_n(&r));
      in.imu[0].acc[i] += (qmb_real)(0.14 * rng_n(&r));
    }
    in.posfix_valid = 1;
    for (int i = 0; i < 3; i++) in.posfix[0][i] = (qmb_real)(t.p[i] + 0.001 * rng_n(&r));
    ck_assert_int_ge(qmb_step(&m, &d, &in), 0);
  }
  ck_assert_msg(fabs(d.gyro_bias[0] - bg[0]) < 0.003, "gyro bias x %g", d.gyro_bias[0]);
  ck_assert_msg(fabs(d.gyro_bias[1] - bg[1]) < 0.003, "gyro bias y %g", d.gyro_bias[1]);
  ck_assert(d.gyro_bias[2] == 0); /* no z gyro: no z bias state */
  ck_assert_msg(fabs(d.acc_bias[2] - ba[2] * 1) < 0.02, "acc bias z %g", d.acc_bias[2]);
  /* x and y rates bias-free (z has no gyro: it wanders) */
  qmb_real wb[3];
  qmb_quat_rotate_inv(wb, d.x[0].q, d.x[0].w);
  qmb_real ws[3];
  qmb_quat_rotate_inv(ws, m.imu[0].quat, wb);
  for (int i = 0; i < 2; i++) ck_assert_msg(fabs(ws[i]) < 0.005, "w %d %g", i, ws[i]);
  /* the bias states are consistent: their variance covers the error */
  const qmb_real *Pc = d.Pc;
  for (int i = 0; i < 2; i++) {
    double sd = sqrt(Pc[(QMB_CM_BG + i) * QMB_NC + QMB_CM_BG + i]);
    ck_assert_msg(fabs(d.gyro_bias[i] - bg[i]) < 4 * sd, "bias %d error %g sd %g", i,
                  d.gyro_bias[i] - bg[i], sd);
  }
}
END_TEST

/* the root reset at p0, then at a random state (turned by up to 3 rad;
 * velocity in [-1, 1) per axis if vel; angular velocity in [-ws, ws)) with a
 * random covariance P (rng_spd with scale); xr, Pr: the library's copy after
 * hygiene (a reference's start) */
static void random_root(rng_t *r, const qmb_model *m, const qmb_real p0[3], double scale, int vel,
                        double ws, qmb_real P[144], qmb_state *xr, qmb_real Pr[144]) {
  const qmb_real q0[4] = {1, 0, 0, 0};
  ck_assert_int_eq(qmb_reset(m, &d, p0, q0, NULL), QMB_OK);
  rng_spd(r, P, 12, scale, 1e-6);
  qmb_state x = d.x[0];
  rng_quat(r, x.q, 3.0);
  for (int i = 0; i < 3; i++) {
    if (vel) x.v[i] = (qmb_real)rng_s(r);
    x.w[i] = (qmb_real)(ws * rng_s(r));
  }
  ck_assert_int_eq(qmb_set_body(m, &d, 0, &x, P), QMB_OK);
  *xr = d.x[0];
  root_cov(Pr);
}

/* the gyro update (a Kalman update, linear to second order) agrees with an
 * unscented update of the root's whole error state */
START_TEST(test_gyro_update_matches_ukf) {
  qmb_model m;
  gyro_body(&m, 1e-4);
  m.opt.project_pos = m.opt.project_vel = 0;
  ck_assert_int_eq(qmb_model_check(&m), QMB_OK);
  rng_t r = {900 + (uint64_t)_i};
  const qmb_real p0[3] = {0, 0, 0}, q0[4] = {1, 0, 0, 0};
  qmb_real P[144], Pr[144];
  qmb_state xr;
  random_root(&r, &m, p0, 0.005, 0, 1, P, &xr, Pr);
  /* one step: the filter's prediction first; the reference starts from it */
  m.body[0].angacc_std = 0;
  m.body[0].acc_std = 0;
  qmb_input in;
  qmb_input_clear(&in, (qmb_real)1e-4);
  const qmb_real g[3] = {0.4, -0.3, 0};
  in.imu[0].gyro_valid = 3;
  qmb_la_copy(in.imu[0].gyro, g, 3);
  ck_assert_int_eq(qmb_reset(&m, &d, p0, q0, NULL), QMB_OK);
  ck_assert_int_eq(qmb_set_body(&m, &d, 0, &xr, Pr), QMB_OK);
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_OK);
  /* reference: predict over 1e-4 s exactly as the filter would (negligible),
   * then the unscented update */
  ck_assert(ref_predict(&m, &m.body[0], &xr, Pr, 1e-4, NULL, NULL));
  const qmb_real nob[3] = {0, 0, 0};
  ck_assert(ref_gyro_update(&m.imu[0], &xr, Pr, 0, g, 3, nob,
                            (double)m.imu[0].gyro_noise * m.imu[0].gyro_noise / 1e-4));
  qmb_real dx[12], Pq[144];
  tm_boxminus(dx, &d.x[0], &xr);
  root_cov(Pq);
  for (int i = 0; i < 12; i++) {
    double sd = sqrt(P[i * 13]);
    ck_assert_msg(fabs(dx[i]) < 0.03 * sd, "mean %d: %g of std %g", i, dx[i], sd);
  }
  for (int i = 0; i < 12; i++) {
    for (int j = 0; j < 12; j++) {
      double sc = sqrt(P[i * 13] * P[j * 13]);
      ck_assert_msg(fabs(Pq[i * 12 + j] - Pr[i * 12 + j]) < 0.03 * sc, "P[%d][%d] %g vs %g", i, j,
                    Pq[i * 12 + j], Pr[i * 12 + j]);
    }
  }
}
END_TEST

/* the root's prediction with its accelerometer as the input (eq. 2: a
 * rotated mount off the centre of mass, the biases known) agrees with the
 * full 12-D unscented prediction; iterations 2 and 3 give the centre point
 * a weight (ukf_kappa 2) */
START_TEST(test_root_predict_matches_ukf) {
  qmb_model m;
  one_body(&m);
  add_imu(&m, 0, 0.02, 0.01);
  m.opt.gyro_bias_std0 = m.opt.acc_bias_std0 = 0;
  m.opt.gyro_bias_walk = m.opt.acc_bias_walk = 0;
  m.opt.project_pos = m.opt.project_vel = 0;
  /* the rotation's spread small enough that the two sigma sets' different
   * fourth moments do not show (with 50 rad/s^2 they differ by 3-8 % in a
   * cross term after 20 steps, at kappa 2) */
  m.body[0].angacc_std = 5;
  if (_i >= 2) m.opt.ukf_kappa = 2;
  ck_assert_int_eq(qmb_model_check(&m), QMB_OK);
  rng_t r = {950 + (uint64_t)_i};
  const qmb_real p0[3] = {0.1, 0.2, 0.3};
  qmb_real P[144], Pr[144];
  qmb_state xr;
  random_root(&r, &m, p0, 0.02, 1, 2, P, &xr, Pr);
  /* a specific force far from gravity's, so that the rotation's spread
   * moves the velocity */
  const qmb_real acc[3] = {_i & 1 ? 3.0 : 0.3, -1.2, 9.0};
  for (int k = 0; k < 20; k++) {
    ck_assert_int_eq(qmb_cm_predict(&m, &d, (qmb_real)0.005, &m.imu[0], acc), QMB_OK);
    ck_assert(ref_predict(&m, &m.body[0], &xr, Pr, 0.005, &m.imu[0], acc));
  }
  qmb_real dx[12], Pq[144];
  tm_boxminus(dx, &d.x[0], &xr);
  root_cov(Pq);
  /* the two sigma sets differ in their spread (6 + kappa vs 12 + kappa):
   * the means in the fourth moments */
  for (int i = 0; i < 12; i++)
    ck_assert_msg(fabs(dx[i]) < TOL(1e-5, 1e-4), "mean %d: %g", i, dx[i]);
  for (int i = 0; i < 12; i++) {
    for (int j = 0; j < 12; j++) {
      const double sc = sqrt(Pr[i * 13] * Pr[j * 13]);
      ck_assert_msg(fabs(Pq[i * 12 + j] - Pr[i * 12 + j]) < TOL(5e-3, 8e-3) * sc,
                    "P[%d][%d] %g vs %g", i, j, Pq[i * 12 + j], Pr[i * 12 + j]);
    }
  }
  /* the velocity's variance grew by more than the input noise alone: the
   * rotation's uncertainty went through the accelerometer */
  ck_assert(Pq[6 * 13] > P[6 * 13] + 20 * 0.005 * 0.02 * 0.02);
}
END_TEST

/* the biases' random walks: a prediction adds gyro_bias_walk^2 dt to the
 * variance of each measured gyro axis' bias and acc_bias_walk^2 dt to each
 * accelerometer bias' (F keeps the biases), and nothing between axes */
START_TEST(test_bias_walk) {
  qmb_model m;
  one_body(&m);
  add_imu(&m, 3, 0.02, 0.01); /* gyro x and y */
  m.opt.gyro_bias_walk = (qmb_real)0.003;
  m.opt.acc_bias_walk = (qmb_real)0.005;
  m.opt.project_pos = m.opt.project_vel = 0;
  ck_assert_int_eq(qmb_model_check(&m), QMB_OK);
  const qmb_real p0[3] = {0, 0, 0}, q0[4] = {1, 0, 0, 0};
  ck_assert_int_eq(qmb_reset(&m, &d, p0, q0, NULL), QMB_OK);
  static qmb_real P0[QMB_NC * QMB_NC];
  qmb_la_copy(P0, d.Pc, QMB_NC * QMB_NC);
  const qmb_real acc[3] = {0.1, -0.2, 9.8}, dt = (qmb_real)0.005;
  const int n = 40;
  for (int k = 0; k < n; k++) ck_assert_int_eq(qmb_cm_predict(&m, &d, dt, &m.imu[0], acc), QMB_OK);
  for (int i = 0; i < 3; i++) {
    const int g = QMB_CM_BG + i, a = QMB_CM_BA + i;
    const double wg = i < 2 ? n * 0.003 * 0.003 * (double)dt : 0;
    const double wa = n * 0.005 * 0.005 * (double)dt;
    ck_assert_msg(fabs(d.Pc[g * QMB_NC + g] - P0[g * QMB_NC + g] - wg) <=
                      TOL(1e-12, 1e-6) * (wg + P0[g * QMB_NC + g]),
                  "gyro bias %d: %g", i, d.Pc[g * QMB_NC + g] - P0[g * QMB_NC + g]);
    ck_assert_msg(fabs(d.Pc[a * QMB_NC + a] - P0[a * QMB_NC + a] - wa) <=
                      TOL(1e-12, 1e-6) * (wa + P0[a * QMB_NC + a]),
                  "acc bias %d: %g", i, d.Pc[a * QMB_NC + a] - P0[a * QMB_NC + a]);
    for (int j = 0; j < 3; j++) {
      if (j == i) continue;
      ck_assert(d.Pc[a * QMB_NC + QMB_CM_BA + j] == P0[a * QMB_NC + QMB_CM_BA + j]);
      ck_assert(d.Pc[g * QMB_NC + QMB_CM_BG + j] == P0[g * QMB_NC + QMB_CM_BG + j]);
    }
  }
}
END_TEST

/* the whole robot displaced rigidly by the root error e (relative
 * configuration fixed in the root's frame): body b's error is T_b e to
 * first order; and the bodies' covariances T Pc T^T + N_b are those of
 * that construction (Monte Carlo) */
static const int tree5[] = {-1, 0, 1, 0, 3};

static void rigid_displace(const qmb_state *x, int n, const qmb_real e[12], qmb_state *y) {
  qmb_real R[4], dth[3];
  for (int i = 0; i < 3; i++) dth[i] = e[3 + i];
  qmb_quat_exp(R, dth);
  const qmb_state *r = &x[0];
  for (int b = 0; b < n; b++) {
    qmb_real rel[3], wrel[3], wr[3], u[3], t[3];
    for (int i = 0; i < 3; i++) rel[i] = x[b].p[i] - r->p[i];
    qmb_v3_cross(wr, r->w, rel);
    for (int i = 0; i < 3; i++) {
      u[i] = x[b].v[i] - r->v[i] - wr[i]; /* velocity in the moving root frame, world axes */
      wrel[i] = x[b].w[i] - r->w[i];
    }
    qmb_real rel2[3], u2[3], wrel2[3], w2[3];
    qmb_quat_rotate(rel2, R, rel);
    qmb_quat_rotate(u2, R, u);
    qmb_quat_rotate(wrel2, R, wrel);
    for (int i = 0; i < 3; i++) w2[i] = r->w[i] + e[9 + i];
    qmb_v3_cross(t, w2, rel2);
    for (int i = 0; i < 3; i++) {
      y[b].p[i] = r->p[i] + e[i] + rel2[i];
      y[b].v[i] = r->v[i] + e[6 + i] + t[i] + u2[i];
      y[b].w[i] = w2[i] + wrel2[i];
    }
    qmb_quat_mul(y[b].q, R, x[b].q);
  }
}

/* the random five-body tree (tree5) reset at p0 with random encoder angles,
 * turned by a random rotation (quat_spread > 0) or upright, every body
 * moving and turning at random */
static void tree5_moving(rng_t *r, qmb_model *m, const qmb_real p0[3], double quat_spread) {
  tm_tree(r, m, 5, tree5, 2);
  ck_assert_int_eq(qmb_model_check(m), QMB_OK);
  qmb_real enc[QMB_MAX_ENCODERS], q0[4] = {1, 0, 0, 0};
  for (int i = 0; i < m->nenc; i++) enc[i] = (qmb_real)rng_s(r);
  if (quat_spread > 0) rng_quat(r, q0, quat_spread);
  ck_assert_int_eq(qmb_reset(m, &d, p0, q0, enc), QMB_OK);
  for (int b = 0; b < m->nbody; b++) {
    for (int i = 0; i < 3; i++) {
      d.x[b].v[i] = (qmb_real)(0.5 * rng_s(r));
      d.x[b].w[i] = (qmb_real)(2 * rng_s(r));
    }
  }
}

START_TEST(test_transport_rigid_motion) {
  rng_t r = {31 + (uint64_t)_i};
  qmb_model m;
  const qmb_real p0[3] = {0.2, -0.1, 0.4};
  tree5_moving(&r, &m, p0, 3.0);
  qmb_real e[12];
  const double h = TOL(1e-6, 1e-3);
  for (int i = 0; i < 12; i++) e[i] = (qmb_real)(h * rng_n(&r));
  qmb_state y[QMB_MAX_BODIES];
  rigid_displace(d.x, m.nbody, e, y);
  for (int b = 0; b < m.nbody; b++) {
    qmb_real T[144], dx[12], te[12];
    qmb_cm_transport(&d, b, T);
    tm_boxminus(dx, &y[b], &d.x[b]);
    for (int i = 0; i < 12; i++) {
      double s = 0;
      for (int k = 0; k < 12; k++) s += T[i * 12 + k] * e[k];
      te[i] = (qmb_real)s;
    }
    for (int i = 0; i < 12; i++)
      ck_assert_msg(fabs(dx[i] - te[i]) < TOL(1e-11, 1e-5), "body %d row %d: %g vs %g", b, i, dx[i],
                    te[i]);
  }
}
END_TEST

#ifndef QMB_USE_FLOAT
START_TEST(test_marginal_is_rigid_plus_own) {
  rng_t r = {47};
  qmb_model m;
  const qmb_real p0[3] = {0, 0, 0.4};
  tree5_moving(&r, &m, p0, 0);
  d.drift_tilt = 0; /* the tilt bias: test_drift_is_rigid */
  /* a common mode and own parts, small enough for first order */
  qmb_real Pr[144], Lr[144], Lb[144];
  rng_spd(&r, Pr, 12, 1e-3, 1e-8);
  for (int i = 0; i < 12; i++) {
    for (int j = 0; j < 12; j++) d.Pc[i * QMB_NC + j] = Pr[i * 12 + j];
  }
  const int b = 4;
  rng_spd(&r, d.N[b], 12, 5e-4, 1e-8);
  qmb_la_copy(Lr, Pr, 144);
  qmb_la_copy(Lb, d.N[b], 144);
  ck_assert_int_eq(qmb_la_chol(Lr, 12, 12, NULL), 0);
  ck_assert_int_eq(qmb_la_chol(Lb, 12, 12, NULL), 0);
  const int nmc = 20000;
  static double acc[144];
  memset(acc, 0, sizeof acc);
  for (int k = 0; k < nmc; k++) {
    qmb_real e[12] = {0}, n[12] = {0}, z1[12], z2[12], dx[12];
    for (int i = 0; i < 12; i++) {
      z1[i] = (qmb_real)rng_n(&r);
      z2[i] = (qmb_real)rng_n(&r);
    }
    for (int i = 0; i < 12; i++) {
      for (int j = 0; j <= i; j++) {
        e[i] += Lr[i * 12 + j] * z1[j];
        n[i] += Lb[i * 12 + j] * z2[j];
      }
    }
    qmb_state y[QMB_MAX_BODIES];
    rigid_displace(d.x, m.nbody, e, y);
    qmb_state yb;
    tm_boxplus(&yb, &y[b], n);
    tm_boxminus(dx, &yb, &d.x[b]);
    for (int i = 0; i < 12; i++) {
      for (int j = 0; j < 12; j++) acc[i * 12 + j] += (double)dx[i] * dx[j];
    }
  }
  qmb_real P[144];
  ck_assert_int_eq(qmb_get_cov(&m, &d, b, P), QMB_OK);
  for (int i = 0; i < 12; i++) {
    for (int j = 0; j < 12; j++) {
      double mc = acc[i * 12 + j] / nmc, sc = sqrt(P[i * 13] * P[j * 13]);
      ck_assert_msg(fabs(mc - P[i * 12 + j]) < 0.05 * sc, "[%d][%d] mc %g vs %g", i, j, mc,
                    P[i * 12 + j]);
    }
  }
}
END_TEST

/* the frame drift's z = (dx, dy, dpsi, eps, kappa) */
#define ND QMB_NDRIFT
enum { PSI = 2, EPS = 3, KAP = 4 };

/* the frame drift (qmb_drift_*) and the tilt bias: what qmb_get_cov adds for
 * them is the covariance of a rigid move of the whole estimate, a turn about
 * the vertical through the root, a tilt about the horizontal axes through it
 * and a shift, applied to every body's state as such a move does (positions
 * about the root, orientations, velocities and angular velocities turned):
 * Monte Carlo against the reported difference */
START_TEST(test_drift_is_rigid) {
  rng_t r = {53};
  qmb_model m;
  const qmb_real p0[3] = {0.3, -0.2, 0.4};
  tree5_moving(&r, &m, p0, 0);
  qmb_real Z[ND * ND];
  rng_spd(&r, Z, ND, 1e-2, 1e-6);
  qmb_la_copy(d.drift_P, Z, ND * ND);
  d.drift_Pz[0] = (qmb_real)4e-5;
  const double st = 0.02;
  qmb_real L[ND * ND];
  qmb_la_copy(L, Z, ND * ND);
  ck_assert_int_eq(qmb_la_chol(L, ND, ND, NULL), 0);
  static qmb_data d0;
  d0 = d;
  qmb_la_zero(d0.drift_P, ND * ND);
  qmb_la_zero(d0.drift_Pz, 4);
  d.drift_tilt = (qmb_real)(st * st);
  d0.drift_tilt = 0;
  const int nmc = 20000;
  for (int b = 0; b < m.nbody; b += 2) {
    static double acc[144];
    memset(acc, 0, sizeof acc);
    for (int k = 0; k < nmc; k++) {
      qmb_real u[ND], z[ND] = {0};
      for (int i = 0; i < ND; i++) u[i] = (qmb_real)rng_n(&r);
      for (int i = 0; i < ND; i++) {
        for (int j = 0; j <= i; j++) z[i] += L[i * ND + j] * u[j];
      }
      const qmb_real dz = (qmb_real)(sqrt(4e-5) * rng_n(&r));
      /* the move: turn by (tilt, tilt, z[2]) about the root, shift by
       * (z[0], z[1], dz) */
      qmb_real rz[4], e[3] = {(qmb_real)(st * rng_n(&r)), (qmb_real)(st * rng_n(&r)), z[2]};
      qmb_real t[3], dx[12];
      qmb_quat_exp(rz, e);
      qmb_state y = d.x[b];
      for (int i = 0; i < 3; i++) t[i] = d.x[b].p[i] - d.x[0].p[i];
      qmb_quat_rotate(y.p, rz, t);
      const qmb_real sh[3] = {z[0], z[1], dz};
      for (int i = 0; i < 3; i++) y.p[i] += d.x[0].p[i] + sh[i];
      qmb_quat_mul(y.q, rz, d.x[b].q);
      qmb_quat_rotate(y.v, rz, d.x[b].v);
      qmb_quat_rotate(y.w, rz, d.x[b].w);
      tm_boxminus(dx, &y, &d.x[b]);
      for (int i = 0; i < 12; i++) {
        for (int j = 0; j < 12; j++) acc[i * 12 + j] += (double)dx[i] * dx[j];
      }
    }
    qmb_real P[144], P0[144];
    ck_assert_int_eq(qmb_get_cov(&m, &d, b, P), QMB_OK);
    ck_assert_int_eq(qmb_get_cov(&m, &d0, b, P0), QMB_OK);
    for (int i = 0; i < 12; i++) {
      for (int j = 0; j < 12; j++) {
        const double mc = acc[i * 12 + j] / nmc, rep = P[i * 12 + j] - P0[i * 12 + j];
        const double sc = sqrt(acc[i * 13] / nmc * acc[j * 13] / nmc) + 1e-9;
        ck_assert_msg(fabs(mc - rep) < 0.05 * sc, "body %d [%d][%d] mc %g vs %g", b, i, j, mc, rep);
      }
    }
  }
}
END_TEST

/* the gyro's scale error (opt.gyro_scale_std): what qmb_get_cov adds for it
 * is the covariance of the angular velocity a gyro off by a random scale on
 * each of its axes gives, turned through the IMU's mount (here not the
 * body's axes) and transported to every body as a rigid error of the root's
 * angular velocity (dv_b = dw x r_b): Monte Carlo against the reported
 * difference; an axis the gyro does not have gets none */
/* the biped with its IMU mounted askew, every body turning at w, the scale
 * error's covariance taken at a step's end */
static const qmb_real gs_w[3] = {0.4, -1.1, 0.7};
static void gyro_scale_setup(qmb_model *m, qmb_real enc[12]) {
  tm_biped(m);
  const qmb_real ax[3] = {0.3, -0.5, 0.8};
  qmb_quat_axis_angle(m->imu[0].quat, ax, (qmb_real)0.7);
  qmb_quat_normalize(m->imu[0].quat);
  ck_assert_int_eq(qmb_model_check(m), QMB_OK);
  tm_biped_stand(m, &d, enc);
  for (int b = 0; b < m->nbody; b++) qmb_la_copy(d.x[b].w, gs_w, 3);
  qmb_drift_step(m, &d);
}

START_TEST(test_gyro_scale_reported) {
  qmb_model m;
  qmb_real enc[12];
  gyro_scale_setup(&m, enc);
  const qmb_real s = m.opt.gyro_scale_std;
  ck_assert(s > 0);
  static qmb_data d0;
  d0 = d;
  qmb_la_zero(d0.drift_W, 9);
  qmb_real q[4], wb[3];
  qmb_quat_mul(q, d.x[0].q, m.imu[0].quat);
  qmb_quat_rotate_inv(wb, q, gs_w);
  rng_t r = {71};
  const int nmc = 20000;
  for (int b = 0; b < m.nbody; b += 3) {
    static double acc[144];
    memset(acc, 0, sizeof acc);
    qmb_real rb[3];
    for (int i = 0; i < 3; i++) rb[i] = d.x[b].p[i] - d.x[0].p[i];
    for (int k = 0; k < nmc; k++) {
      qmb_real e[3] = {0}, dw[3], dv[3], dx[12] = {0};
      for (int a = 0; a < 3; a++) {
        const double n = rng_n(&r);
        if (m.imu[0].gyro_axes & (1u << a)) e[a] = (qmb_real)(s * n) * wb[a];
      }
      qmb_quat_rotate(dw, q, e);
      qmb_v3_cross(dv, dw, rb);
      for (int i = 0; i < 3; i++) {
        dx[6 + i] = dv[i];
        dx[9 + i] = dw[i];
      }
      for (int i = 0; i < 12; i++) {
        for (int j = 0; j < 12; j++) acc[i * 12 + j] += (double)dx[i] * dx[j];
      }
    }
    qmb_real P[144], P0[144];
    ck_assert_int_eq(qmb_get_cov(&m, &d, b, P), QMB_OK);
    ck_assert_int_eq(qmb_get_cov(&m, &d0, b, P0), QMB_OK);
    const double sc = 0.05 * s * s * qmb_v3_dot(gs_w, gs_w);
    for (int i = 0; i < 144; i++) {
      const double mc = acc[i] / nmc, rep = P[i] - P0[i];
      ck_assert_msg(fabs(mc - rep) < sc, "body %d [%d][%d] mc %g vs %g", b, i / 12, i % 12, mc,
                    rep);
    }
  }
  /* the gyro's z axis is absent: no scale error about it */
  qmb_real R[9], z[3] = {0};
  qmb_quat_to_mat(R, q);
  for (int i = 0; i < 3; i++) {
    for (int j = 0; j < 3; j++) z[i] += d.drift_W[i * 3 + j] * R[j * 3 + 2];
  }
  ck_assert(qmb_v3_dot(z, z) < 1e-24);
}
END_TEST

/* a rate beyond any range reports nothing rather than inf; 0 turns it off;
 * set with a covariance, the root reports what was set until the next step */
START_TEST(test_gyro_scale_edges) {
  qmb_model m;
  qmb_real enc[12];
  gyro_scale_setup(&m, enc);
  static qmb_data d0;
  d0 = d;
  d0.x[0].w[0] = (qmb_real)1e200;
  qmb_drift_step(&m, &d0);
  for (int i = 0; i < 9; i++) ck_assert(d0.drift_W[i] == 0);
  qmb_model m0 = m;
  m0.opt.gyro_scale_std = 0;
  ck_assert_int_eq(qmb_model_check(&m0), QMB_OK);
  tm_biped_stand(&m0, &d0, enc);
  qmb_la_copy(d0.x[0].w, gs_w, 3);
  qmb_drift_step(&m0, &d0);
  for (int i = 0; i < 9; i++) ck_assert(d0.drift_W[i] == 0);
  qmb_real C[144] = {0};
  for (int i = 0; i < 12; i++) C[i * 13] = (qmb_real)1e-4;
  const qmb_state x = d.x[0];
  ck_assert(d.drift_W[0] > 0);
  ck_assert_int_eq(qmb_set_body(&m, &d, 0, &x, C), QMB_OK);
  for (int i = 0; i < 9; i++) ck_assert(d.drift_W[i] == 0);
}
END_TEST

/* the drift at reset, and the distance walked counted in strides */
START_TEST(test_drift_stride) {
  TM_BIPED_STAND(m, d, enc);
  (void)enc;
  const qmb_options *o = &m.opt;
  const qmb_real ss = o->drift_scale_std, q = o->drift_yaw_walk * o->drift_yaw_walk,
                 sg = o->drift_grade_std, k2 = o->drift_yaw_rate_std * o->drift_yaw_rate_std;
  ck_assert(ss > 0 && q > 0 && sg > 0 && k2 > 0);
  /* (x87: ss * ss may be held in a register wider than drift_P's entries) */
  ck_assert(fabs(d.drift_P[EPS * ND + EPS] - ss * ss) <= 1e-15);
  ck_assert(fabs(d.drift_P[KAP * ND + KAP] - k2) <= 1e-15);
  for (int i = 0; i < ND * ND; i++) {
    if (i != EPS * ND + EPS && i != KAP * ND + KAP) ck_assert(d.drift_P[i] == 0);
  }
  ck_assert(fabs(d.drift_Pz[3] - sg * sg) <= 1e-15 && d.drift_Pz[0] == 0);
  /* the biped's feet stand 2 x 0.05 m apart (tm_biped) */
  ck_assert_msg(fabs(d.drift_turn - 0.05) < 1e-6, "%g", (double)d.drift_turn);
  /* the stride: sway back and forth never counts; a slow walk counts in strides */
  ck_assert(o->drift_stride > 0.02);
  for (int k = 0; k < 200; k++) {
    d.x[0].p[1] += (qmb_real)(k % 2 ? -0.02 : 0.02);
    qmb_drift_step(&m, &d);
  }
  ck_assert(d.drift_P[0] == 0 && d.drift_P[PSI * ND + PSI] == 0 && d.drift_Pz[0] == 0);
  for (int k = 0; k < 1000; k++) {
    d.x[0].p[0] += (qmb_real)0.001;
    qmb_drift_step(&m, &d);
  }
  /* Cov(dpsi, kappa) = k2 x the distance counted, and Var(dpsi) = q C + k2 C^2 */
  const double counted = d.drift_P[PSI * ND + KAP] / k2;
  ck_assert_msg(counted > 1 - o->drift_stride - 1e-9 && counted < 1 + 1e-9, "%g", counted);
  const double vpsi = q * counted + k2 * counted * counted;
  ck_assert(fabs(d.drift_P[PSI * ND + PSI] - vpsi) < TOL(1e-9, 1e-4) * vpsi);
  ck_assert(fabs(d.drift_P[0] - ss * ss * (d.x[0].p[0] - d.drift_prev[0] - 1) *
                                    (d.x[0].p[0] - d.drift_prev[0] - 1)) < 1e-12);
}
END_TEST

/* the drift's growth along a straight walk (closed forms of the discrete
 * recursion, every step counted) and over a turn on the spot; it stops at
 * its ceilings */
START_TEST(test_drift_growth) {
  TM_BIPED_STAND(m, d, enc);
  (void)enc;
  m.opt.drift_stride = (qmb_real)1e-9;
  const qmb_options *o = &m.opt;
  const qmb_real ss = o->drift_scale_std, q = o->drift_yaw_walk * o->drift_yaw_walk,
                 sg = o->drift_grade_std, k2 = o->drift_yaw_rate_std * o->drift_yaw_rate_std;
  const int n = 400;
  const double h = 0.0025, S = n * h; /* 1 m along x */
  for (int k = 0; k < n; k++) {
    d.x[0].p[0] += (qmb_real)h;
    qmb_drift_step(&m, &d);
  }
  const double *Z = d.drift_P;
  const double tol = TOL(1e-9, 1e-4);
  ck_assert(fabs(Z[0] - ss * ss * S * S) < tol * ss * ss * S * S); /* dx = eps S */
  ck_assert(fabs(Z[EPS] - ss * ss * S) < tol * ss * ss * S);       /* Cov(dx, eps) */
  /* dpsi after i steps: kappa i h + a random walk of q i h; dy = h sum dpsi */
  const double vpsi = q * S + k2 * S * S, si = (n - 1.0) * n / 2;
  ck_assert(fabs(Z[PSI * ND + PSI] - vpsi) < tol * vpsi);
  const double vy =
      q * h * h * h * (n - 1.0) * n * (2.0 * n - 1) / 6 + k2 * h * h * h * h * si * si;
  ck_assert_msg(fabs(Z[ND + 1] - vy) < tol * vy, "%g vs %g", Z[ND + 1], vy);
  const double cy = q * h * h * si + k2 * h * h * si * S; /* Cov(dy, dpsi) */
  ck_assert_msg(fabs(Z[ND + PSI] - cy) < tol * cy, "%g vs %g", Z[ND + PSI], cy);
  const double cyk = k2 * h * h * si; /* Cov(dy, kappa) */
  ck_assert_msg(fabs(Z[ND + KAP] - cyk) < tol * cyk, "%g vs %g", Z[ND + KAP], cyk);
  ck_assert(fabs(Z[PSI * ND + KAP] - k2 * S) < tol * k2 * S); /* Cov(dpsi, kappa) */
  ck_assert(Z[1] == 0 && Z[PSI] == 0 && Z[KAP] == 0 && Z[ND + EPS] == 0);
  ck_assert(fabs(Z[EPS * ND + EPS] - ss * ss) <= 1e-15 && fabs(Z[KAP * ND + KAP] - k2) <= 1e-15);
  ck_assert(fabs(d.drift_Pz[0] - sg * sg * S * S) < tol * sg * sg * S * S);
  ck_assert(fabs(d.drift_Pz[1] - sg * sg * S) < tol * sg * sg * S);
  /* a turn on the spot: the feet walk on a circle of half the stance width */
  const qmb_real z22 = d.drift_P[PSI * ND + PSI], zk = d.drift_P[PSI * ND + KAP];
  qmb_real axis[3] = {0, 0, 1}, rq[4];
  qmb_quat_axis_angle(rq, axis, (qmb_real)0.01);
  for (int k = 0; k < 100; k++) {
    qmb_quat_mul(d.x[0].q, rq, d.x[0].q);
    qmb_drift_step(&m, &d);
  }
  const double arc = 0.05 * 1.0, turn = q * arc + 2 * arc * zk + k2 * arc * arc;
  ck_assert_msg(fabs(d.drift_P[PSI * ND + PSI] - z22 - turn) < TOL(1e-9, 1e-3) * turn, "%g",
                d.drift_P[PSI * ND + PSI]);
  /* a jump of 10 km: the ceilings keep the drift where it was, finite */
  qmb_real keep[ND * ND];
  qmb_la_copy(keep, d.drift_P, ND * ND);
  d.x[0].p[0] += (qmb_real)1e4;
  qmb_drift_step(&m, &d);
  ck_assert(memcmp(keep, d.drift_P, sizeof keep) == 0);
  ck_assert(qmb_la_finite(d.drift_Pz, 4) && d.drift_Pz[0] <= 1e6);
  /* each ceiling and a non-finite product on its own: the drift stays as it was */
  static const int at[5] = {0, ND + 1, PSI * ND + PSI, EPS * ND + EPS, -1};
  static const double put[5] = {1e6, 1e6, 9.87, INFINITY, 0};
  for (int c = 0; c < 5; c++) {
    qmb_la_copy(d.drift_P, keep, ND * ND);
    if (at[c] >= 0) d.drift_P[at[c]] = put[c];
    qmb_real before[ND * ND], z[4];
    qmb_la_copy(before, d.drift_P, ND * ND);
    qmb_la_copy(z, d.drift_Pz, 4);
    d.drift_Pz[0] = c == 4 ? 1e6 : z[0]; /* the height's ceiling */
    d.drift_Pz[3] = c == 3 ? INFINITY : z[3];
    const qmb_real pz0 = d.drift_Pz[0];
    d.x[0].p[1] += (qmb_real)0.01;
    qmb_drift_step(&m, &d);
    if (c < 4) ck_assert_msg(memcmp(before, d.drift_P, sizeof before) == 0, "case %d", c);
    if (c >= 3) ck_assert_msg(d.drift_Pz[0] == pz0, "case %d", c);
    d.drift_Pz[3] = z[3];
  }
  /* a non-finite motion counts nothing (and the next step starts from it) */
  qmb_la_copy(d.drift_P, keep, ND * ND);
  d.x[0].p[0] = (qmb_real)INFINITY;
  qmb_drift_step(&m, &d);
  ck_assert(memcmp(keep, d.drift_P, sizeof keep) == 0);
}
END_TEST

/* the drift changes no estimate: a standing biped stepped with and without
 * a large drift ends in the same states and covariances, bit for bit; and
 * qmb_set_body with a covariance starts the offset and heading drift again
 * (the scale's uncertainty stays) */
START_TEST(test_drift_no_feedback) {
  TM_BIPED_STANDING(m, d, enc, in);
  static qmb_data d1;
  d1 = d;
  const qmb_real Z[ND * ND] = {0.1,  0.01, 0.02, 0.01, 0.01, 0.01, 0.1,  0.01, 0.01,
                               0.01, 0.02, 0.01, 0.05, 0,    0.02, 0.01, 0.01, 0,
                               0.01, 0,    0.01, 0.01, 0.02, 0,    0.03};
  qmb_la_copy(d1.drift_P, Z, ND * ND);
  d1.drift_Pz[0] = (qmb_real)0.2;
  for (int k = 0; k < 40; k++) {
    tm_biped_input(&in, enc, k < 20 ? 30 : 0, 30); /* the left foot lifts at 20 */
    in.imu[0].gyro[0] = (qmb_real)(0.01 * k);
    ck_assert_int_eq(qmb_step(&m, &d, &in), qmb_step(&m, &d1, &in));
  }
  ck_assert(memcmp(d.x, d1.x, sizeof d.x) == 0);
  ck_assert(memcmp(d.Pc, d1.Pc, sizeof d.Pc) == 0);
  ck_assert(memcmp(d.N, d1.N, sizeof d.N) == 0);
  ck_assert(memcmp(d.contact_active, d1.contact_active, sizeof d.contact_active) == 0);
  qmb_real P[144], P1[144];
  ck_assert_int_eq(qmb_get_cov(&m, &d1, 0, P1), QMB_OK);
  ck_assert_int_eq(qmb_get_cov(&m, &d, 0, P), QMB_OK);
  ck_assert(P1[0] > P[0] + 0.09 && P1[2 * 13] > P[2 * 13] + 0.19);
  /* set the root with a covariance: the offset and heading drift go */
  qmb_real C[144] = {0};
  for (int i = 0; i < 12; i++) C[i * 13] = (qmb_real)1e-4;
  const qmb_state x = d1.x[0];
  ck_assert_int_eq(qmb_set_body(&m, &d1, 0, &x, C), QMB_OK);
  for (int i = 0; i < ND; i++) { /* the robot's constants (eps, kappa) stay */
    for (int j = 0; j < ND; j++) {
      const int k = i * ND + j;
      ck_assert(i >= EPS && j >= EPS ? d1.drift_P[k] == Z[k] : d1.drift_P[k] == 0);
    }
  }
  ck_assert(d1.drift_Pz[0] == 0 && d1.drift_Pz[3] == d.drift_Pz[3]);
  ck_assert_int_eq(qmb_get_cov(&m, &d1, 0, P1), QMB_OK);
  for (int i = 0; i < 144; i++) ck_assert(fabs(P1[i] - C[i]) < TOL(1e-12, 1e-7));
  /* without one only the start of the motion moves: no jump counts */
  qmb_state y = d1.x[0];
  y.p[0] += 5;
  ck_assert_int_eq(qmb_set_body(&m, &d1, 0, &y, NULL), QMB_OK);
  qmb_drift_step(&m, &d1);
  for (int i = 0; i < EPS * ND; i++) ck_assert(fabs(d1.drift_P[i]) < 1e-12); /* x87: a rounding */
  /* the tilt bias, gone while the set covariance stood, counts again */
  const double st = m.opt.tilt_bias_std;
  ck_assert(st > 0 && fabs(d1.drift_tilt - st * st) <= 1e-15);
  ck_assert_int_eq(qmb_get_cov(&m, &d1, 0, P1), QMB_OK);
  ck_assert(fabs(P1[3 * 13] - C[3 * 13] - st * st) < TOL(1e-12, 1e-7));
  ck_assert(fabs(P1[5 * 13] - C[5 * 13]) < TOL(1e-12, 1e-7));
}
END_TEST

/* Consistency of the linear-Gaussian toy: a body moving with random
 * accelerations of the modelled std, position fixes of the modelled noise;
 * over many runs the NEES of the position and velocity blocks averages to
 * their dimension (3), and 95 % stay under chi^2_3(0.95) = 7.81. */
START_TEST(test_nees_linear_toy) {
  qmb_model m;
  const double sa = 1.0, sz = 0.01, dt = 0.005;
  linear_toy(&m, sa, sz, 0);
  m.body[0].pos_std0 = (qmb_real)0.01;
  m.body[0].vel_std0 = (qmb_real)0.01;
  ck_assert_int_eq(qmb_model_check(&m), QMB_OK);
  rng_t r = {4711};
  const int runs = 200, steps = 100;
  double nees_p = 0, nees_v = 0;
  int in_p = 0, in_v = 0;
  for (int run = 0; run < runs; run++) {
    const qmb_real p0[3] = {0, 0, 0}, q0[4] = {1, 0, 0, 0};
    ck_assert_int_eq(qmb_reset(&m, &d, p0, q0, NULL), QMB_OK);
    /* the truth starts at the prior's draw */
    double tp[3], tv[3];
    for (int i = 0; i < 3; i++) {
      tp[i] = d.x[0].p[i] + 0.01 * rng_n(&r);
      tv[i] = 0.01 * rng_n(&r);
    }
    qmb_input in;
    for (int k = 0; k < steps; k++) {
      for (int i = 0; i < 3; i++) {
        double a = sa * rng_n(&r);
        tp[i] += dt * tv[i] + 0.5 * dt * dt * a;
        tv[i] += dt * a;
      }
      qmb_input_clear(&in, (qmb_real)dt);
      in.posfix_valid = 1;
      for (int i = 0; i < 3; i++) in.posfix[0][i] = (qmb_real)(tp[i] + sz * rng_n(&r));
      ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_OK);
    }
    qmb_real P[144], A[9], B[9], ep[3], ev[3];
    root_cov(P);
    for (int i = 0; i < 3; i++) {
      ep[i] = (qmb_real)(d.x[0].p[i] - tp[i]);
      ev[i] = (qmb_real)(d.x[0].v[i] - tv[i]);
      for (int j = 0; j < 3; j++) {
        A[i * 3 + j] = P[i * 12 + j];
        B[i * 3 + j] = P[(6 + i) * 12 + 6 + j];
      }
    }
    ck_assert_int_eq(qmb_la_chol(A, 3, 3, NULL), 0);
    ck_assert_int_eq(qmb_la_chol(B, 3, 3, NULL), 0);
    qmb_la_fwd_subst(A, 3, 3, ep, 0);
    qmb_la_fwd_subst(B, 3, 3, ev, 0);
    double np = (double)qmb_v3_dot(ep, ep), nv = (double)qmb_v3_dot(ev, ev);
    nees_p += np;
    nees_v += nv;
    in_p += np < 7.81;
    in_v += nv < 7.81;
  }
  nees_p /= runs;
  nees_v /= runs;
  /* the mean of 200 chi^2_3 draws: std 0.17 */
  ck_assert_msg(nees_p > 2.5 && nees_p < 3.5, "position NEES %g", nees_p);
  ck_assert_msg(nees_v > 2.5 && nees_v < 3.5, "velocity NEES %g", nees_v);
  ck_assert_msg(in_p > 0.9 * runs && in_v > 0.9 * runs, "under 7.81: %d %d of %d", in_p, in_v,
                runs);
}
END_TEST
#endif

/* the anchors' slip random walk: while a foot is loaded, its anchor's
 * position and rotation variances grow by the slip process noise per axis
 * (opt.slip_pos, slip_z, slip_tilt, slip_yaw, each a std per sqrt(s)) times
 * dt in one prediction (the prediction moves the root's rows only); without
 * support by no_support_vel (position) and 1 rad/sqrt(s); a released foot's
 * anchor has no variance at all */
START_TEST(test_anchor_slip_walk) {
  TM_BIPED_STAND(m, d, enc);
  (void)enc;
  m.opt.slip_pos = (qmb_real)2e-3;
  m.opt.slip_z = (qmb_real)5e-4;
  m.opt.slip_tilt = (qmb_real)5e-3;
  m.opt.slip_yaw = (qmb_real)3e-3;
  m.opt.no_support_vel = (qmb_real)0.5;
  d.contact_active[0] = 1;
  d.contact_active[1] = 0;
  qmb_cm_anchor_set(&m, &d, 0, 1, NULL, NULL);
  qmb_cm_anchor_clear(&d, 1);
  const qmb_real dt = (qmb_real)0.005;
  const double sp[6] = {2e-3, 2e-3, 5e-4, 5e-3, 5e-3, 3e-3};
  for (int nosup = 0; nosup < 2; nosup++) {
    d.no_support = nosup;
    qmb_real P0[QMB_NC * QMB_NC];
    qmb_la_copy(P0, d.Pc, QMB_NC * QMB_NC);
    ck_assert_int_eq(qmb_cm_predict(&m, &d, dt, &m.imu[0], NULL), QMB_OK);
    for (int i = 0; i < 6; i++) {
      const int a = QMB_CM_ANCHOR(0) + i, r = QMB_CM_ANCHOR(1) + i;
      const double v = nosup ? (i < 3 ? 0.5 : 1.0) : sp[i];
      const double got = (double)(d.Pc[a * QMB_NC + a] - P0[a * QMB_NC + a]);
      ck_assert_msg(fabs(got - v * v * (double)dt) < TOL(1e-9, 1e-2) * v * v * (double)dt,
                    "anchor axis %d, no support %d: %g, expected %g", i, nosup, got,
                    v * v * (double)dt);
      ck_assert(d.Pc[r * QMB_NC + r] == 0);
    }
  }
}
END_TEST

/* the anchors and the common mode's covariance of a and b agree */
static int same_anchors(const qmb_data *a, const qmb_data *b) {
  return memcmp(a->anchor_pos, b->anchor_pos, sizeof a->anchor_pos) == 0 &&
         memcmp(a->anchor_quat, b->anchor_quat, sizeof a->anchor_quat) == 0 &&
         memcmp(a->Pc, b->Pc, sizeof a->Pc) == 0;
}

/* the floor rule's covariance: that of (height, tilt) = the loaded anchor's
 * (0) + an independent unevenness, for the new anchor (1): row i of its
 * height (if height) and tilt is the loaded one's row sigma(i), plus the
 * unevenness' variance on the diagonal; every other entry as before */
static void check_floor_cov(const qmb_data *base, const qmb_data *e, const qmb_options *o,
                            int height) {
  const int an = QMB_CM_ANCHOR(1), ar = QMB_CM_ANCHOR(0);
  int sg[QMB_NC];
  for (int i = 0; i < QMB_NC; i++)
    sg[i] = (i >= an + 3 - height && i <= an + 4) ? ar + (i - an) : i;
  for (int i = 0; i < QMB_NC; i++) {
    for (int j = 0; j < QMB_NC; j++) {
      double want = base->Pc[sg[i] * QMB_NC + sg[j]];
      if (i == j && i == an + 2 && height)
        want += (double)o->floor_height_std * o->floor_height_std;
      if (i == j && (i == an + 3 || i == an + 4))
        want += (double)o->floor_tilt_std * o->floor_tilt_std;
      ck_assert_msg(fabs(e->Pc[i * QMB_NC + j] - want) <= TOL(1e-15, 1e-6) * fabs(want),
                    "Pc[%d][%d] %g, want %g", i, j, (double)e->Pc[i * QMB_NC + j], want);
    }
  }
}

/* the floor rule at a touchdown (qmb_cm_floor): the new anchor takes the
 * height and the normal of the other active anchor, each only when its std
 * is > 0; a normal opposite to the other's has no defined turn: kept;
 * without another active anchor nothing changes */
START_TEST(test_floor_rule) {
  TM_BIPED_STANDING(m, d, enc, in);
  for (int k = 0; k < 3; k++) {
    tm_biped_input(&in, enc, 30, 30);
    ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_OK);
  }
  ck_assert(d.contact_active[0] && d.contact_active[1]);
  static qmb_data base;
  const qmb_real ex[3] = {1, 0, 0}, ez[3] = {0, 0, 1};
  qmb_real qt[4], qy[4], n0[3], n1[3];
  qmb_quat_axis_angle(qt, ex, (qmb_real)0.1);
  qmb_quat_axis_angle(qy, ez, (qmb_real)0.3);
  qmb_quat_mul(d.anchor_quat[1], qt, qy); /* tilted by 0.1 rad, turned */
  d.anchor_pos[1][2] = d.anchor_pos[0][2] + (qmb_real)0.005;
  /* a dense common-mode covariance (after 3 steps most cross terms are
   * still 0, which hides a term on a wrong entry) */
  rng_t r = {4242};
  static double B[QMB_NC][QMB_NC];
  for (int i = 0; i < QMB_NC; i++) {
    for (int j = 0; j < QMB_NC; j++) B[i][j] = 1e-3 * rng_s(&r);
  }
  for (int i = 0; i < QMB_NC; i++) {
    for (int j = 0; j < QMB_NC; j++) {
      double t = i == j ? 1e-8 : 0;
      for (int k = 0; k < QMB_NC; k++) t += B[i][k] * B[j][k];
      d.Pc[i * QMB_NC + j] = (qmb_real)t;
    }
  }
  base = d;
  const qmb_options opt = m.opt;
  m.opt.floor_tilt_std = m.opt.floor_height_std = 0;
  qmb_cm_floor(&m, &d, 1);
  ck_assert(same_anchors(&d, &base));
  ck_assert(memcmp(d.Pc, base.Pc, sizeof d.Pc) == 0);
  m.opt = opt;
  qmb_cm_floor(&m, &d, 1);
  ck_assert(d.anchor_pos[1][2] == d.anchor_pos[0][2]);
  check_floor_cov(&base, &d, &opt, 1);
  /* the tilt alone (the height's copy comes last and would hide a stray
   * entry in the height's row) */
  static qmb_data tilt_only;
  tilt_only = base;
  m.opt.floor_height_std = 0;
  qmb_cm_floor(&m, &tilt_only, 1);
  check_floor_cov(&base, &tilt_only, &m.opt, 0);
  m.opt = opt;
  qmb_quat_rotate(n0, d.anchor_quat[0], ez);
  qmb_quat_rotate(n1, d.anchor_quat[1], ez);
  for (int i = 0; i < 3; i++) ck_assert(fabs(n1[i] - n0[i]) < TOL(1e-12, 1e-6));
  /* upside down against a level anchor */
  d = base;
  const qmb_real level[4] = {1, 0, 0, 0}, flipped[4] = {0, 1, 0, 0};
  qmb_la_copy(d.anchor_quat[0], level, 4);
  qmb_la_copy(d.anchor_quat[1], flipped, 4);
  qmb_cm_floor(&m, &d, 1);
  for (int i = 0; i < 4; i++) ck_assert(d.anchor_quat[1][i] == flipped[i]);
  ck_assert(d.anchor_pos[1][2] == d.anchor_pos[0][2]);
  ck_assert(qmb_la_finite(d.Pc, QMB_NC * QMB_NC));
  /* alone on the floor */
  d = base;
  d.contact_active[0] = 0;
  qmb_cm_floor(&m, &d, 1);
  ck_assert(same_anchors(&d, &base));
}
END_TEST

/* the inverse of a 3 x 3 matrix in place (by cofactors), and a^T S b */
static void ref_inv3(double S[9]) {
  const double c[9] = {
      S[4] * S[8] - S[5] * S[7], S[2] * S[7] - S[1] * S[8], S[1] * S[5] - S[2] * S[4],
      S[5] * S[6] - S[3] * S[8], S[0] * S[8] - S[2] * S[6], S[2] * S[3] - S[0] * S[5],
      S[3] * S[7] - S[4] * S[6], S[1] * S[6] - S[0] * S[7], S[0] * S[4] - S[1] * S[3]};
  const double det = S[0] * c[0] + S[1] * c[3] + S[2] * c[6];
  for (int i = 0; i < 9; i++) S[i] = c[i] / det;
}
static double quad3(const double a[3], const double S[9], const double b[3]) {
  double t = 0;
  for (int i = 0; i < 3; i++) {
    for (int j = 0; j < 3; j++) t += a[i] * S[i * 3 + j] * b[j];
  }
  return t;
}

/* a two-body tree at rest with a random root covariance (12 states) and a
 * random own covariance of body 1 */
static void kf_two(qmb_model *m, rng_t *r) {
  static const int parent[2] = {-1, 0};
  tm_tree(r, m, 2, parent, 3);
  ck_assert_int_eq(qmb_model_check(m), QMB_OK);
  const qmb_real p0[3] = {0, 0, 0.5}, q0[4] = {1, 0, 0, 0};
  ck_assert_int_eq(qmb_reset(m, &d, p0, q0, NULL), QMB_OK);
  qmb_real Pr[144];
  rng_spd(r, Pr, 12, 0.05, 1e-4);
  qmb_la_zero(d.Pc, QMB_NC * QMB_NC);
  for (int i = 0; i < 12; i++) {
    for (int j = 0; j < 12; j++) d.Pc[i * QMB_NC + j] = Pr[i * 12 + j];
  }
  rng_spd(r, d.N[1], 12, 0.05, 1e-4);
}

/* The update of a body's own part with the common mode: a position fix of
 * body 1 against the dense Kalman update of the two independent parts,
 * S = Hc Pc Hc^T + H N H^T + R, Pc -= Pc Hc^T S^-1 Hc Pc and
 * N -= N H^T S^-1 H N (Hc = H T, the transport at the body); with a floor
 * above the posterior's smallest own variance the variances below it (of
 * both parts) are raised to it, flagged QMB_FAULT_COV_CLAMP (variant 1);
 * variant 2 measures a dense combination of all 12 error states */
START_TEST(test_own_update_dense) {
  rng_t r = {101};
  qmb_model m;
  kf_two(&m, &r);
  qmb_real H[3][QMB_NX] = {{0}}, T[144], nu[3] = {0.01, -0.02, 0.005}, rv[3] = {1e-3, 2e-3, 1e-3};
  /* 0, 1: the position rows; 2: a dense H over all 12 error states */
  for (int i = 0; i < 3; i++) {
    for (int j = 0; j < QMB_NX; j++) H[i][j] = (qmb_real)(_i == 2 ? 0.5 * rng_s(&r) : i == j);
  }
  qmb_cm_transport(&d, 1, T);
  double Hc[3][QMB_NC] = {{0}}, PH[QMB_NC][3], NH[12][3], S[9], Pc1[QMB_NC * QMB_NC], N1[144];
  for (int i = 0; i < 3; i++) {
    for (int j = 0; j < 12; j++) {
      for (int k = 0; k < 12; k++) Hc[i][j] += H[i][k] * T[k * 12 + j];
    }
  }
  for (int k = 0; k < QMB_NC; k++) {
    for (int i = 0; i < 3; i++) {
      PH[k][i] = 0;
      for (int j = 0; j < QMB_NC; j++) PH[k][i] += d.Pc[k * QMB_NC + j] * Hc[i][j];
      if (k < 12) {
        NH[k][i] = 0;
        for (int j = 0; j < 12; j++) NH[k][i] += d.N[1][k * 12 + j] * H[i][j];
      }
    }
  }
  for (int i = 0; i < 3; i++) {
    for (int j = 0; j < 3; j++) {
      S[i * 3 + j] = i == j ? rv[i] : 0;
      for (int k = 0; k < 12; k++) S[i * 3 + j] += H[i][k] * NH[k][j];
      for (int k = 0; k < QMB_NC; k++) S[i * 3 + j] += Hc[i][k] * PH[k][j];
    }
  }
  ref_inv3(S);
  for (int k = 0; k < QMB_NC; k++) {
    for (int l = 0; l < QMB_NC; l++)
      Pc1[k * QMB_NC + l] = d.Pc[k * QMB_NC + l] - quad3(PH[k], S, PH[l]);
  }
  for (int k = 0; k < 12; k++) {
    for (int l = 0; l < 12; l++) N1[k * 12 + l] = d.N[1][k * 12 + l] - quad3(NH[k], S, NH[l]);
  }
  double lo = 1e30;
  for (int k = 0; k < 12; k++) lo = N1[k * 13] < lo ? N1[k * 13] : lo;
  if (_i == 1) m.opt.var_min = (qmb_real)(2 * lo);
  d.body_faults[1] = 0;
  ck_assert_int_eq(qmb_cm_update(&m, &d, 1, 3, (const qmb_real(*)[QMB_NX])H, NULL, nu, rv), QMB_OK);
  ck_assert_int_eq((d.body_faults[1] & QMB_FAULT_COV_CLAMP) != 0, _i == 1);
  const double vmin = _i == 1 ? 2 * lo : 0; /* (the floor of both parts) */
  for (int k = 0; k < QMB_NC * QMB_NC; k++) {
    const double want = k % (QMB_NC + 1) == 0 && Pc1[k] > 0 && Pc1[k] < vmin ? vmin : Pc1[k];
    ck_assert_msg(fabs(d.Pc[k] - want) < TOL(1e-12, 1e-6), "Pc %d: %g vs %g", k, (double)d.Pc[k],
                  want);
  }
  for (int k = 0; k < 144; k++) {
    const double want = k % 13 == 0 && N1[k] < vmin ? vmin : N1[k];
    ck_assert_msg(fabs(d.N[1][k] - want) < TOL(1e-12, 1e-6), "N %d: %g vs %g", k, (double)d.N[1][k],
                  want);
  }
}
END_TEST

/* refused updates leave the estimate as it was, flagged QMB_FAULT_UPDATE:
 * an innovation covariance that is not positive definite (negative noise
 * variances, 0), an innovation that is not a number through the common mode
 * (1) and, with no common mode in use, through the own part only (2), an
 * own covariance far from positive definite whose downdate overflows (3: a
 * huge covariance of a measured and an unmeasured state; the innovation
 * covariance and the displacements stay finite) */
START_TEST(test_update_refused) {
  static qmb_data d0;
  rng_t r = {103};
  qmb_model m;
  kf_two(&m, &r);
  if (_i == 2) qmb_la_zero(d.Pc, QMB_NC * QMB_NC);
  qmb_real H[3][QMB_NX] = {{0}}, nu[3] = {0.01, -0.02, 0.005}, rv[3] = {1e-3, 1e-3, 1e-3};
  for (int i = 0; i < 3; i++) H[i][i] = 1;
  if (_i == 0) rv[0] = rv[1] = rv[2] = -10;
  if (_i == 1 || _i == 2) nu[1] = (qmb_real)NAN;
  if (_i == 3) d.N[1][5 * 12] = d.N[1][5] = (qmb_real)TOL(1e200, 1e30);
  d.body_faults[1] = 0;
  d0 = d;
  ck_assert_int_eq(qmb_cm_update(&m, &d, 1, 3, (const qmb_real(*)[QMB_NX])H, NULL, nu, rv),
                   QMB_WARN_NUMERIC);
  ck_assert(d.body_faults[1] & QMB_FAULT_UPDATE);
  ck_assert(memcmp(d.x, d0.x, sizeof d.x) == 0);
  ck_assert(memcmp(d.Pc, d0.Pc, sizeof d.Pc) == 0);
  ck_assert(memcmp(d.N, d0.N, sizeof d.N) == 0);
}
END_TEST

/* a root prediction whose process noise overflows the covariance is
 * refused: QMB_FAULT_PREDICT, the root as it was */
START_TEST(test_root_predict_overflow) {
  static qmb_data d0;
  rng_t r = {107};
  qmb_model m;
  kf_two(&m, &r);
  m.body[0].acc_std = (qmb_real)TOL(1e200, 1e30);
  d.body_faults[0] = 0;
  d0 = d;
  ck_assert_int_eq(qmb_cm_predict(&m, &d, (qmb_real)0.005, NULL, NULL), QMB_WARN_NUMERIC);
  ck_assert(d.body_faults[0] & QMB_FAULT_PREDICT);
  ck_assert(memcmp(&d.x[0], &d0.x[0], sizeof d.x[0]) == 0);
  ck_assert(memcmp(d.Pc, d0.Pc, sizeof d.Pc) == 0);
}
END_TEST

/* an anchor placed at a given pose takes it (both given; with one of them
 * missing the sole's); placed at the sole's own pose it is the default
 * placement, covariance and all */
START_TEST(test_anchor_set_given_pose) {
  static qmb_data d0, dr;
  TM_BIPED_STAND(m, d, enc);
  (void)enc;
  d0 = d;
  qmb_real sp[3], sq[4];
  qmb_contact_sole(&m, &d, 0, sp, sq);
  qmb_cm_anchor_set(&m, &d, 0, 1, NULL, NULL);
  dr = d;
  d = d0;
  qmb_cm_anchor_set(&m, &d, 0, 1, sp, sq);
  ck_assert(memcmp(d.Pc, dr.Pc, sizeof d.Pc) == 0);
  ck_assert(memcmp(d.anchor_pos[0], dr.anchor_pos[0], sizeof d.anchor_pos[0]) == 0);
  ck_assert(memcmp(d.anchor_quat[0], dr.anchor_quat[0], sizeof d.anchor_quat[0]) == 0);
  d = d0;
  const qmb_real pos[3] = {0.3, -0.1, 0.02}, quat[4] = {0, 1, 0, 0};
  qmb_cm_anchor_set(&m, &d, 0, 1, pos, NULL); /* (the sole's) */
  ck_assert(memcmp(d.anchor_pos[0], dr.anchor_pos[0], sizeof d.anchor_pos[0]) == 0);
  ck_assert(memcmp(d.Pc, dr.Pc, sizeof d.Pc) == 0);
  d = d0;
  qmb_cm_anchor_set(&m, &d, 0, 1, pos, quat);
  for (int i = 0; i < 3; i++) ck_assert(d.anchor_pos[0][i] == pos[i]);
  for (int i = 0; i < 4; i++) ck_assert(d.anchor_quat[0][i] == quat[i]);
  ck_assert(memcmp(d.Pc, dr.Pc, sizeof d.Pc) != 0); /* (the lever arm changed) */
  ck_assert_int_ge(qmb_cm_check(&m, &d), 0);
}
END_TEST

/* the common mode's check: a NaN in the upper triangle or a negative
 * variance is broken (-1); a NaN in the lower one does not count (mirrored
 * from the upper) */
START_TEST(test_cm_check_broken) {
  static qmb_data d0;
  rng_t r = {109};
  qmb_model m;
  kf_two(&m, &r);
  d0 = d;
  ck_assert_int_eq(qmb_cm_check(&m, &d), 0);
  d = d0;
  d.Pc[2 * QMB_NC + 5] = (qmb_real)NAN;
  ck_assert_int_eq(qmb_cm_check(&m, &d), -1);
  d = d0;
  d.Pc[5 * QMB_NC + 2] = (qmb_real)NAN;
  ck_assert_int_eq(qmb_cm_check(&m, &d), 0);
  ck_assert(d.Pc[5 * QMB_NC + 2] == d.Pc[2 * QMB_NC + 5]);
  d = d0;
  d.Pc[20 * (QMB_NC + 1)] = -1;
  ck_assert_int_eq(qmb_cm_check(&m, &d), -1);
}
END_TEST

/* the hygiene without a mask of velocity-like states: every ceiling is
 * opt.var_max_pos (with the mask a velocity's is var_max_vel) */
START_TEST(test_hygiene_no_mask) {
  qmb_model m;
  qmb_default_options(&m.opt);
  const qmb_real v = (qmb_real)(0.5 * (m.opt.var_max_pos + m.opt.var_max_vel));
  qmb_real P[4] = {v, 0, 0, v};
  const unsigned char mask[2] = {0, 1};
  ck_assert_int_eq(qmb_cm_hygiene(&m.opt, P, 2, mask), 1);
  ck_assert(fabs(P[0] - m.opt.var_max_pos) < TOL(1e-12, 1e-6) && P[3] == v);
  P[0] = P[3] = v;
  ck_assert_int_eq(qmb_cm_hygiene(&m.opt, P, 2, NULL), 1);
  ck_assert(fabs(P[0] - m.opt.var_max_pos) < TOL(1e-12, 1e-6));
  ck_assert(fabs(P[3] - m.opt.var_max_pos) < TOL(1e-12, 1e-6));
}
END_TEST

int main(void) {
  const check_test tests[] = {
      {test_anchor_slip_walk, 1},
      {test_linear_kf_equivalence, 1},
      {test_floor_rule, 1},
      {test_spinning_body_exact_imu, 1},
      {test_gyro_subset, 1},
      {test_bias_converges, 1},
      {test_gyro_update_matches_ukf, 4},
      {test_root_predict_matches_ukf, 4},
      {test_bias_walk, 1},
      {test_transport_rigid_motion, 4},
      {test_own_update_dense, 3},
      {test_update_refused, 4},
      {test_root_predict_overflow, 1},
      {test_anchor_set_given_pose, 1},
      {test_cm_check_broken, 1},
      {test_hygiene_no_mask, 1},
#ifndef QMB_USE_FLOAT
      {test_marginal_is_rigid_plus_own, 1},
      {test_drift_is_rigid, 1},
      {test_gyro_scale_reported, 1},
      {test_gyro_scale_edges, 1},
      {test_drift_stride, 1},
      {test_drift_growth, 1},
      {test_drift_no_feedback, 1},
      {test_nees_linear_toy, 1},
#endif
  };
  return CHECK_RUN_TABLE("common", "core", 60, tests);
}
