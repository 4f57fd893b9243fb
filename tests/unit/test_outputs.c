/* test_outputs.c - what the estimator's outputs must say where the other
 * suites do not look: force sensors out of range, an IMU mounted turned in
 * its body, the centre-of-mass velocity of kinematic links, position fixes,
 * the noise densities and the bias random walk in the covariances, the
 * variance floor and ceiling, hinge offsets, the motion rows as derivatives
 * of the position rows, the projection's iteration bound, the twist range,
 * the gyro lead.
 * Each test kills a mutant of tests/mutation that the other suites let
 * live (tests/mutation/README.md). */
#include "test_util.h"

static qmb_data d;

/* a torso alone (the one-body filter): no joints, contacts or encoders; its
 * IMU, if turned, mounted turned by 90 degrees about the body's x axis, with
 * a 3-axis gyro (a 2-axis one would leave the body's y rate unobserved in
 * that mount, and the tilt uncertainty alone would take the mean of gravity
 * down) */
static void one_body(qmb_model *m, int turned) {
  tm_biped(m);
  m->nbody = 1;
  m->njoint = 0;
  m->ncontact = 0;
  m->nfsr = 0;
  m->nenc = 0;
  const qmb_real ax[3] = {1, 0, 0};
  if (turned) qmb_quat_axis_angle(m->imu[0].quat, ax, (qmb_real)1.5707963267948966);
  m->imu[0].gyro_axes = 7;
  ck_assert_int_eq(qmb_model_check(m), QMB_OK);
}

static void one_body_reset(const qmb_model *m) {
  const qmb_real p[3] = {0, 0, (qmb_real)0.3}, q[4] = {1, 0, 0, 0};
  ck_assert_int_eq(qmb_reset(m, &d, p, q, NULL), QMB_OK);
}

/* a force sensor that reads infinite, beyond fsr_max or far below zero is
 * rejected (QMB_FAULT_FSR, QMB_WARN_INPUT), and its foot keeps its contact
 * state and its load */
START_TEST(test_fsr_out_of_range) {
  TM_BIPED_STANDING(m, d, enc, in);
  for (int k = 0; k < 20; k++) {
    tm_biped_input(&in, enc, 30, 30);
    ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_OK);
  }
  ck_assert(d.contact_active[0] && d.contact_active[1]);
  const qmb_real bad[] = {INFINITY, -INFINITY, 2 * m.opt.fsr_max, -2 * m.opt.fsr_cell_max, NAN};
  for (unsigned i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    const qmb_real load = d.contact_force[1];
    tm_biped_input(&in, enc, 30, 0); /* the right foot unloaded, but one cell is bad */
    in.fsr[5] = bad[i];
    ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_WARN_INPUT);
    ck_assert(d.faults & QMB_FAULT_FSR);
    ck_assert(!(d.faults & QMB_FAULT_FSR_SAT));
    ck_assert(d.contact_active[1]); /* held, not lifted off */
    ck_assert(d.contact_force[1] == load);
    ck_assert(qmb_la_finite(d.com, 3) && qmb_la_finite(d.com_vel, 3));
  }
  /* an invalid flag alone is rejected too, a clean sample is clean */
  tm_biped_input(&in, enc, 30, 30);
  in.fsr_valid[2] = 0;
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_WARN_INPUT);
  ck_assert(d.faults & QMB_FAULT_FSR);
  tm_biped_input(&in, enc, 30, 30);
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_OK);
  ck_assert_uint_eq(d.faults, 0);
}
END_TEST

/* the accelerometer of a torso at rest, mounted turned: it reads gravity
 * along its own (turned) axes; the estimate must stay at rest (a filter that
 * ignored the mount would see 9.81 m/s^2 sideways) */
START_TEST(test_acc_mount_rotation) {
  qmb_model m;
  one_body(&m, 1);
  one_body_reset(&m);
  const qmb_real up[3] = {0, 0, (qmb_real)9.81};
  qmb_real a[3];
  qmb_quat_rotate_inv(a, m.imu[0].quat, up);
  ck_assert(fabs((double)a[2]) < 1e-6); /* the mount matters here */
  qmb_input in;
  for (int k = 0; k < 200; k++) { /* 1 s */
    qmb_input_clear(&in, (qmb_real)0.005);
    in.imu[0].acc_valid = 1;
    qmb_la_copy(in.imu[0].acc, a, 3);
    in.imu[0].gyro_valid = 7;
    ck_assert_int_ge(qmb_step(&m, &d, &in), 0);
  }
  const qmb_state *x = &d.x[0];
  ck_assert_msg(qmb_v3_norm(x->v) < 0.02, "torso speed %g m/s", (double)qmb_v3_norm(x->v));
  ck_assert_msg(fabs((double)x->p[0]) < 0.05 && fabs((double)x->p[1]) < 0.05 &&
                    fabs((double)x->p[2] - 0.3 - (double)m.body[0].ipos[2]) < 0.05,
                "torso at %g %g %g", (double)x->p[0], (double)x->p[1], (double)x->p[2]);
}
END_TEST

/* the gyro of a torso turning about the world's z axis (its own z), mounted
 * turned about x: the turn shows on the gyro's y axis. The estimated angular
 * velocity must follow the turn, not the raw axes */
START_TEST(test_gyro_mount_rotation) {
  qmb_model m;
  one_body(&m, 1);
  one_body_reset(&m);
  const qmb_real w[3] = {0, 0, (qmb_real)0.4};
  qmb_state x = d.x[0];
  qmb_la_copy(x.w, w, 3);
  ck_assert_int_eq(qmb_set_body(&m, &d, 0, &x, NULL), QMB_OK);
  qmb_real g[3];
  qmb_quat_rotate_inv(g, m.imu[0].quat, w); /* body axes = world axes turned about z */
  ck_assert(fabs((double)g[1]) > 0.3);
  qmb_input in;
  for (int k = 0; k < 100; k++) {
    qmb_input_clear(&in, (qmb_real)0.005);
    in.imu[0].gyro_valid = 7; /* no accelerometer sample: the zero-mean input model */
    qmb_la_copy(in.imu[0].gyro, g, 3);
    ck_assert_int_ge(qmb_step(&m, &d, &in), 0);
  }
  const qmb_real *we = d.x[0].w;
  ck_assert_msg(
      fabs((double)we[0]) < 0.05 && fabs((double)we[1]) < 0.05 && fabs((double)we[2] - 0.4) < 0.05,
      "angular velocity %g %g %g", (double)we[0], (double)we[1], (double)we[2]);
}
END_TEST

/* the centre-of-mass velocity is the derivative of the centre of mass: a
 * turning torso carrying a kinematic link (an arm) that swings on its own
 * encoder. com_vel at step k against the central difference of com over
 * steps k-1, k+1 */
START_TEST(test_com_velocity_kinematic_link) {
  qmb_model m;
  one_body(&m, 0);
  m.nenc = 1;
  m.nkin = 1;
  qmb_kin *l = &m.kin[0];
  memset(l, 0, sizeof *l);
  l->body = 0;
  l->parent = -1;
  l->pos[1] = (qmb_real)0.1; /* a shoulder */
  l->quat[0] = 1;
  l->hinge.axis[1] = 1;
  l->hinge.encoder = 0;
  l->hinge.scale = 1;
  l->mass = (qmb_real)2.0; /* heavier than the torso: its motion dominates */
  l->ipos[2] = (qmb_real)-0.12;
  ck_assert_int_eq(qmb_model_check(&m), QMB_OK);
  const qmb_real p[3] = {0, 0, (qmb_real)0.3}, q[4] = {1, 0, 0, 0}, e0[1] = {0};
  ck_assert_int_eq(qmb_reset(&m, &d, p, q, e0), QMB_OK);
  qmb_state x = d.x[0];
  x.w[0] = (qmb_real)0.5; /* the torso rolls */
  ck_assert_int_eq(qmb_set_body(&m, &d, 0, &x, NULL), QMB_OK);
  const qmb_real dt = (qmb_real)0.005, rate = (qmb_real)1.5;
  qmb_real com[3][3] = {{0}}, vel[3] = {0, 0, 0};
  double worst = 0, speed = 0;
  for (int k = 0; k < 60; k++) {
    qmb_input in;
    qmb_input_clear(&in, dt);
    in.imu[0].gyro_valid = 7;
    qmb_quat_rotate_inv(in.imu[0].gyro, d.x[0].q, d.x[0].w);
    in.enc_n = 1;
    in.enc[0] = rate * dt * (qmb_real)(k + 1);
    in.enc_valid[0] = 1;
    ck_assert_int_ge(qmb_step(&m, &d, &in), 0);
    qmb_la_copy(com[0], com[1], 3);
    qmb_la_copy(com[1], com[2], 3);
    qmb_la_copy(com[2], d.com, 3);
    if (k >= 3) {
      /* com[1] is step k-1's; vel its com_vel */
      for (int i = 0; i < 3; i++) {
        double fd = ((double)com[2][i] - (double)com[0][i]) / (2 * (double)dt);
        double e = fabs(fd - (double)vel[i]);
        if (e > worst) worst = e;
      }
      speed = qmb_v3_norm(vel);
    }
    qmb_la_copy(vel, d.com_vel, 3);
  }
  ck_assert_msg(speed > 0.05, "the centre of mass moves (%g m/s)", speed);
  ck_assert_msg(worst < 0.1 * speed, "com_vel differs from d com / dt by %g m/s (speed %g)", worst,
                speed);
}
END_TEST

/* two position fixes on the torso, 0.2 m apart: they observe its heading.
 * Started 0.1 rad off in yaw, the estimate must turn to the truth and put
 * both points where they were measured (the lever-arm column of the fixes'
 * Jacobian decides which way it turns) */
START_TEST(test_position_fix_heading) {
  qmb_model m;
  one_body(&m, 0);
  m.nposfix = 2;
  for (int i = 0; i < 2; i++) {
    memset(&m.posfix[i], 0, sizeof m.posfix[i]);
    m.posfix[i].body = 0;
    m.posfix[i].pos[0] = (qmb_real)(i == 0 ? 0.1 : -0.1);
    m.posfix[i].pos[1] = (qmb_real)0.02;
    m.posfix[i].axes = 7;
    m.posfix[i].noise = (qmb_real)0.001;
  }
  ck_assert_int_eq(qmb_model_check(&m), QMB_OK);
  one_body_reset(&m);
  /* the truth: at rest, as reset; the estimate turned by 0.1 rad about z */
  qmb_real fix[2][3], t[3];
  for (int i = 0; i < 2; i++) {
    for (int k = 0; k < 3; k++) t[k] = m.posfix[i].pos[k] - m.body[0].ipos[k];
    qmb_quat_rotate(fix[i], d.x[0].q, t);
    for (int k = 0; k < 3; k++) fix[i][k] += d.x[0].p[k];
  }
  const qmb_real q0[4] = {d.x[0].q[0], d.x[0].q[1], d.x[0].q[2], d.x[0].q[3]};
  qmb_state x = d.x[0];
  const qmb_real yaw[3] = {0, 0, (qmb_real)0.1};
  qmb_quat_boxplus(x.q, yaw);
  ck_assert_int_eq(qmb_set_body(&m, &d, 0, &x, NULL), QMB_OK);
  for (int k = 0; k < 100; k++) {
    qmb_input in;
    qmb_input_clear(&in, (qmb_real)0.005);
    in.imu[0].acc_valid = 1;
    in.imu[0].acc[2] = (qmb_real)9.81;
    in.imu[0].gyro_valid = 7;
    in.posfix_valid = 3;
    qmb_la_copy(in.posfix[0], fix[0], 3);
    qmb_la_copy(in.posfix[1], fix[1], 3);
    ck_assert_int_ge(qmb_step(&m, &d, &in), 0);
  }
  qmb_real dq[4], e[3];
  qmb_quat_mul_conj(dq, d.x[0].q, q0);
  qmb_quat_log(e, dq);
  ck_assert_msg(qmb_v3_norm(e) < 0.01, "heading error %g rad", (double)qmb_v3_norm(e));
  for (int i = 0; i < 2; i++) {
    for (int k = 0; k < 3; k++) t[k] = m.posfix[i].pos[k] - m.body[0].ipos[k];
    qmb_real r[3];
    qmb_quat_rotate(r, d.x[0].q, t);
    for (int k = 0; k < 3; k++)
      ck_assert_msg(fabs((double)(d.x[0].p[k] + r[k] - fix[i][k])) < 0.003,
                    "fix %d axis %d off by %g", i, k, (double)(d.x[0].p[k] + r[k] - fix[i][k]));
  }
}
END_TEST

/* one step of a model with only the prediction running (no gyro sample, no
 * projection); returns the step's status */
static qmb_status predict_once(const qmb_model *m, qmb_data *x, const qmb_real *enc) {
  const qmb_real p[3] = {0, 0, (qmb_real)0.3}, q[4] = {1, 0, 0, 0};
  ck_assert_int_eq(qmb_reset(m, x, p, q, enc), QMB_OK);
  qmb_input in;
  qmb_input_clear(&in, (qmb_real)0.005);
  in.enc_n = m->nenc;
  for (int i = 0; i < m->nenc; i++) {
    in.enc[i] = enc[i];
    in.enc_valid[i] = 1;
  }
  for (int i = 0; i < m->nimu; i++) {
    in.imu[i].acc_valid = 1;
    qmb_quat_rotate_inv(in.imu[i].acc, m->imu[i].quat, (const qmb_real[3]){0, 0, (qmb_real)9.81});
  }
  return qmb_step(m, x, &in);
}

/* the accelerometers' noise is a density: over a step of dt its velocity
 * variance is noise^2 dt. Two models that differ only in that noise differ
 * by exactly (s1^2 - s2^2) dt in the predicted velocity variances: the
 * root's (common mode) and a thigh's with an accelerometer of its own */
START_TEST(test_acc_noise_density) {
  static qmb_model m1, m2;
  static qmb_data d2;
  tm_biped(&m1);
  m1.nbody = 2;
  m1.njoint = 1;
  m1.ncontact = 0;
  m1.nfsr = 0;
  m1.nenc = 3;
  m1.opt.project_pos = m1.opt.project_vel = 0;
  m1.nimu = 2;
  m1.imu[1] = m1.imu[0];
  m1.imu[1].body = 1;
  m1.imu[1].gyro_axes = 0;
  ck_assert_int_eq(qmb_model_check(&m1), QMB_OK);
  const qmb_real dt = (qmb_real)0.005, s1 = (qmb_real)0.05, s2 = (qmb_real)0.01;
  const qmb_real enc[3] = {0, 0, (qmb_real)-0.3};
  for (int imu = 0; imu < 2; imu++) {
    m2 = m1;
    m1.imu[imu].acc_noise = s1;
    m2.imu[imu].acc_noise = s2;
    ck_assert_int_ge(predict_once(&m1, &d, enc), 0);
    ck_assert_int_ge(predict_once(&m2, &d2, enc), 0);
    const double want = (double)((s1 * s1 - s2 * s2) * dt);
    for (int i = 6; i < 9; i++) {
      double got = imu == 0 ? (double)(d.Pc[i * QMB_NC + i] - d2.Pc[i * QMB_NC + i])
                            : (double)(d.N[1][i * QMB_NX + i] - d2.N[1][i * QMB_NX + i]);
      ck_assert_msg(fabs(got - want) < TOL(1e-3, 1e-2) * want,
                    "IMU %d: velocity variance %d grows by %g more, want %g", imu, i - 6, got,
                    want);
    }
    m1.imu[imu].acc_noise = m2.imu[imu].acc_noise = (qmb_real)0.01;
  }
}
END_TEST

/* the gyro bias is a random walk: without gyro samples its variance grows
 * by gyro_bias_walk^2 dt a step, on the axes the gyro has */
START_TEST(test_gyro_bias_walk) {
  qmb_model m;
  one_body(&m, 1);
  m.imu[0].gyro_axes = 3;
  m.opt.gyro_bias_walk = (qmb_real)0.01;
  one_body_reset(&m);
  const qmb_real dt = (qmb_real)0.005;
  const int bg = QMB_CM_BG * QMB_NC + QMB_CM_BG;
  const double v0 = (double)d.Pc[bg];
  ck_assert(fabs(v0 - (double)(m.opt.gyro_bias_std0 * m.opt.gyro_bias_std0)) < TOL(1e-12, 1e-8));
  for (int k = 0; k < 40; k++) {
    qmb_input in;
    qmb_input_clear(&in, dt);
    in.imu[0].acc_valid = 1;
    qmb_quat_rotate_inv(in.imu[0].acc, m.imu[0].quat, (const qmb_real[3]){0, 0, (qmb_real)9.81});
    ck_assert_int_ge(qmb_step(&m, &d, &in), 0);
  }
  const double want = v0 + 40 * (double)(m.opt.gyro_bias_walk * m.opt.gyro_bias_walk * dt);
  ck_assert_msg(fabs((double)d.Pc[bg] - want) < TOL(1e-6, 1e-3) * want,
                "gyro bias variance %g, want %g", (double)d.Pc[bg], want);
  const int bz = (QMB_CM_BG + 2) * QMB_NC + QMB_CM_BG + 2;
  ck_assert(d.Pc[bz] == 0); /* no z axis: not a state */
}
END_TEST

/* the gyro's noise is a density too: a torso at rest whose gyro reads
 * white noise of that density (noise / sqrt(dt) a sample) must report an
 * angular-velocity standard deviation that matches its actual error (a
 * filter that took the density for a per-sample variance would claim 14x
 * too little at 5 ms) */
START_TEST(test_gyro_noise_consistent) {
  qmb_model m;
  one_body(&m, 1);
  m.imu[0].gyro_noise = (qmb_real)0.002;
  /* a smooth angular velocity and a known bias: the estimate averages the
   * samples and its variance is set by the gyro's noise */
  m.body[0].angacc_std = 1;
  m.opt.gyro_bias_std0 = (qmb_real)1e-4;
  m.opt.gyro_bias_walk = (qmb_real)1e-6;
  one_body_reset(&m);
  const qmb_real dt = (qmb_real)0.005;
  const double sd = (double)m.imu[0].gyro_noise / sqrt((double)dt);
  rng_t r = {11};
  double e2 = 0, v = 0;
  int n = 0;
  for (int k = 0; k < 800; k++) {
    qmb_input in;
    qmb_input_clear(&in, dt);
    in.imu[0].acc_valid = 1;
    qmb_quat_rotate_inv(in.imu[0].acc, m.imu[0].quat, (const qmb_real[3]){0, 0, (qmb_real)9.81});
    in.imu[0].gyro_valid = 7;
    for (int a = 0; a < 3; a++) in.imu[0].gyro[a] = (qmb_real)(sd * rng_n(&r));
    ck_assert_int_ge(qmb_step(&m, &d, &in), 0);
    if (k < 200) continue;
    qmb_body_out o;
    ck_assert_int_eq(qmb_get_body(&m, &d, 0, &o), QMB_OK);
    for (int a = 0; a < 3; a++) {
      e2 += (double)(o.x.w[a] * o.x.w[a]);
      v += (double)(o.std[9 + a] * o.std[9 + a]);
      n++;
    }
  }
  const double ratio = sqrt(e2 / v);
  ck_assert_msg(ratio > 0.4 && ratio < 3,
                "angular velocity error RMS %g rad/s, reported std %g (ratio %g)", sqrt(e2 / n),
                sqrt(v / n), ratio);
}
END_TEST

/* with nothing to measure, the variances grow until the ceilings
 * (var_max_pos, var_max_vel) hold them, flagged with QMB_FAULT_COV_CLAMP;
 * the covariance stays positive definite */
START_TEST(test_variance_ceiling) {
  qmb_model m;
  one_body(&m, 1);
  m.opt.var_max_pos = (qmb_real)0.01;
  m.opt.var_max_vel = (qmb_real)0.05;
  one_body_reset(&m);
  int clamped = 0;
  for (int k = 0; k < 600; k++) { /* 3 s without a sensor */
    qmb_input in;
    qmb_input_clear(&in, (qmb_real)0.005);
    ck_assert_int_ge(qmb_step(&m, &d, &in), 0);
    clamped |= (d.faults & QMB_FAULT_COV_CLAMP) != 0;
  }
  ck_assert(clamped);
  qmb_real P[QMB_NX * QMB_NX];
  ck_assert_int_eq(qmb_get_cov(&m, &d, 0, P), QMB_OK);
  for (int i = 0; i < QMB_NX; i++) {
    const double lim = (double)(i < 6 ? m.opt.var_max_pos : m.opt.var_max_vel);
    ck_assert_msg((double)P[i * QMB_NX + i] <= lim * (1 + 1e-6), "variance %d is %g > %g", i,
                  (double)P[i * QMB_NX + i], lim);
  }
  ck_assert_int_eq(qmb_la_chol(P, QMB_NX, QMB_NX, NULL), 0);
}
END_TEST

/* a near-perfect measurement (a position fix of 1 nm) would take the
 * position variances to 1e-4 var_min; the floor var_min holds them there
 * (flagged), so that the covariance stays well conditioned */
START_TEST(test_variance_floor) {
  qmb_model m;
  one_body(&m, 1);
  m.nposfix = 1;
  memset(&m.posfix[0], 0, sizeof m.posfix[0]);
  m.posfix[0].body = 0;
  qmb_la_copy(m.posfix[0].pos, m.body[0].ipos, 3);
  m.posfix[0].axes = 7;
  m.posfix[0].noise = (qmb_real)(1e-2 * sqrt((double)m.opt.var_min)); /* 1 nm (float: 0.1 um) */
  ck_assert_int_eq(qmb_model_check(&m), QMB_OK);
  one_body_reset(&m);
  const qmb_real fix[3] = {d.x[0].p[0], d.x[0].p[1], d.x[0].p[2]};
  for (int k = 0; k < 5; k++) {
    qmb_input in;
    qmb_input_clear(&in, (qmb_real)0.005);
    in.posfix_valid = 1;
    qmb_la_copy(in.posfix[0], fix, 3);
    ck_assert_int_ge(qmb_step(&m, &d, &in), 0);
    ck_assert(d.faults & QMB_FAULT_COV_CLAMP);
  }
  for (int i = 0; i < 3; i++) {
    const double v = (double)d.Pc[i * QMB_NC + i];
    ck_assert_msg(v >= (double)m.opt.var_min * (1 - 1e-6),
                  "position variance %d is %g < var_min %g", i, v, (double)m.opt.var_min);
    ck_assert(v < 1e3 * (double)m.opt.var_min); /* and the fix did reach it */
  }
}
END_TEST

/* a hinge's encoder offset is added to the reading: the kinematics with
 * reading e and offset o are those with reading e + o and no offset */
START_TEST(test_hinge_offset) {
  static qmb_model m, z;
  tm_biped(&m);
  z = m;
  m.joint[1].hinge[0].offset = (qmb_real)0.2;  /* left knee */
  m.joint[0].hinge[1].offset = (qmb_real)-0.1; /* left hip roll */
  qmb_real enc[12] = {0}, enc_z[12];
  enc[3] = (qmb_real)0.5;
  qmb_la_copy(enc_z, enc, 12);
  enc_z[3] += (qmb_real)0.2;
  enc_z[1] += (qmb_real)-0.1;
  const qmb_real p[3] = {0, 0, (qmb_real)0.3}, q[4] = {1, 0, 0, 0};
  qmb_real pa[QMB_MAX_BODIES][3], qa[QMB_MAX_BODIES][4], pb[QMB_MAX_BODIES][3],
      qb[QMB_MAX_BODIES][4];
  ck_assert_int_eq(qmb_forward_kinematics(&m, p, q, enc, pa, qa), QMB_OK);
  ck_assert_int_eq(qmb_forward_kinematics(&z, p, q, enc_z, pb, qb), QMB_OK);
  for (int b = 0; b < m.nbody; b++) {
    for (int i = 0; i < 3; i++) ck_assert(fabs((double)(pa[b][i] - pb[b][i])) < TOL(1e-12, 1e-6));
    for (int i = 0; i < 4; i++) ck_assert(fabs((double)(qa[b][i] - qb[b][i])) < TOL(1e-12, 1e-6));
  }
  /* and the offsets do move the leg */
  ck_assert_int_eq(qmb_forward_kinematics(&z, p, q, enc, pb, qb), QMB_OK);
  ck_assert(fabs((double)(pa[3][0] - pb[3][0])) + fabs((double)(pa[3][1] - pb[3][1])) > 0.01);
}
END_TEST

/* a contact's motion rows are the time derivative of its position rows:
 * the foot moved by (v, w) over a short h changes the position residual by
 * h times the velocity residual */
START_TEST(test_contact_velocity_rows) {
  TM_BIPED_STANDING(m, d, enc, in);
  for (int k = 0; k < 10; k++) {
    tm_biped_input(&in, enc, 30, 30);
    ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_OK);
  }
  ck_assert(d.contact_active[0]);
  const int f = m.contact[0].body;
  const qmb_real v[3] = {(qmb_real)0.02, (qmb_real)-0.01, (qmb_real)0.03};
  const qmb_real w[3] = {(qmb_real)0.4, (qmb_real)-0.3, (qmb_real)0.5};
  qmb_la_copy(d.x[f].v, v, 3);
  qmb_la_copy(d.x[f].w, w, 3);
  int nrow, nb = qmb_constraint_vel(&m, &d, &nrow, 0);
  qmb_real cv[3] = {0, 0, 0}, c0[3] = {0, 0, 0}, c1[3] = {0, 0, 0};
  int found = 0;
  for (int k = 0; k < nb; k++) {
    const qmb_block *bk = &d.scratch.blk[k];
    if (bk->kind == QMB_KIND_CVEL && bk->contact == 0) qmb_la_copy(cv, bk->c, 3), found++;
  }
  nb = qmb_constraint_pos(&m, &d, &nrow, 1);
  for (int k = 0; k < nb; k++) {
    const qmb_block *bk = &d.scratch.blk[k];
    if (bk->kind == QMB_KIND_CPOS && bk->contact == 0) qmb_la_copy(c0, bk->c, 3), found++;
  }
  const qmb_real h = (qmb_real)1e-4;
  qmb_real hw[3];
  for (int i = 0; i < 3; i++) {
    d.x[f].p[i] += h * v[i];
    hw[i] = h * w[i];
  }
  qmb_quat_boxplus(d.x[f].q, hw); /* world-frame rotation */
  nb = qmb_constraint_pos(&m, &d, &nrow, 1);
  for (int k = 0; k < nb; k++) {
    const qmb_block *bk = &d.scratch.blk[k];
    if (bk->kind == QMB_KIND_CPOS && bk->contact == 0) qmb_la_copy(c1, bk->c, 3), found++;
  }
  ck_assert_int_eq(found, 3);
  for (int i = 0; i < 3; i++) {
    const double rate = (double)(c1[i] - c0[i]) / (double)h;
    ck_assert_msg(fabs(rate - (double)cv[i]) < TOL(1e-5, 2e-2),
                  "axis %d: d C_pos / dt %g, C_vel %g", i, rate, (double)cv[i]);
  }
}
END_TEST

/* a gyro on a limb (not the root) informs that limb's own part as well:
 * its angular-velocity variances fall below those of the same step without
 * the sample */
START_TEST(test_limb_gyro_own_update) {
  static qmb_model m;
  static qmb_data d2;
  tm_biped(&m);
  m.opt.project_pos = m.opt.project_vel = 0;
  m.nimu = 2;
  m.imu[1] = m.imu[0];
  m.imu[1].body = 2; /* a shank */
  m.imu[1].has_acc = 0;
  m.imu[1].gyro_axes = 7;
  ck_assert_int_eq(qmb_model_check(&m), QMB_OK);
  qmb_real enc[12];
  tm_biped_stand(&m, &d, enc);
  d2 = d;
  qmb_input in;
  tm_biped_input(&in, enc, 30, 30);
  in.imu[1].gyro_valid = 7;
  ck_assert_int_ge(qmb_step(&m, &d, &in), 0);
  in.imu[1].gyro_valid = 0;
  ck_assert_int_ge(qmb_step(&m, &d2, &in), 0);
  for (int i = 9; i < 12; i++) {
    const double with = (double)d.N[2][i * QMB_NX + i], without = (double)d2.N[2][i * QMB_NX + i];
    ck_assert_msg(with < 0.9 * without,
                  "shank angular velocity variance %d: %g with the gyro, %g without", i - 9, with,
                  without);
  }
}
END_TEST

/* opt.max_iter bounds the position solves of a step, and a step that does
 * not reach the tolerance uses every one of them (flagged) */
START_TEST(test_max_iter_used) {
  for (int it = 1; it <= 4; it++) {
    qmb_model m;
    tm_biped(&m);
    m.opt.max_iter = it;
    m.opt.max_lin = 1;
    m.opt.tol = (qmb_real)1e-30; /* never reached */
    qmb_real enc[12];
    tm_biped_stand(&m, &d, enc);
    qmb_input in;
    tm_biped_input(&in, enc, 30, 30);
    ck_assert_int_ge(qmb_step(&m, &d, &in), 0);
    qmb_state x = d.x[2];
    const qmb_real w[3] = {(qmb_real)0.5, (qmb_real)0.15, 0};
    qmb_quat_boxplus(x.q, w);
    ck_assert_int_eq(qmb_set_body(&m, &d, 2, &x, NULL), QMB_OK);
    ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_WARN_NOT_CONVERGED);
    ck_assert(d.faults & QMB_FAULT_NOT_CONV);
    ck_assert_int_eq(d.iter, it);
    ck_assert_msg(d.res_pos_after < 0.25 * d.res_pos_before, "%d solves: residual %g -> %g", it,
                  (double)d.res_pos_before, (double)d.res_pos_after);
  }
}
END_TEST

/* a loaded sole's zero-angular-velocity rows: the world's horizontal axes
 * (the sole rolls) with comp_contact_angvel, the vertical (it pivots) with
 * comp_contact_angvel_yaw */
START_TEST(test_contact_angvel_compliance) {
  TM_BIPED_STANDING(m, d, enc, in);
  m.opt.comp_contact_angvel = (qmb_real)0.09;
  m.opt.comp_contact_angvel_yaw = (qmb_real)0.004;
  ck_assert_int_eq(qmb_model_check(&m), QMB_OK);
  tm_biped_input(&in, enc, 30, 30);
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_OK);
  ck_assert(d.contact_active[0] && d.contact_active[1]);
  int nrow, nb = qmb_constraint_vel(&m, &d, &nrow, 0), found = 0;
  for (int k = 0; k < nb; k++) {
    const qmb_block *bk = &d.scratch.blk[k];
    if (bk->kind != QMB_KIND_CANG) continue;
    found++;
    ck_assert_int_eq(bk->nrow, 3);
    for (int i = 0; i < 3; i++) {
      const double want = i < 2 ? 0.09 : 0.004;
      ck_assert_msg(fabs((double)bk->comp[i] - want) < 1e-6 * want,
                    "row %d: compliance %g, want %g", i, (double)bk->comp[i], want);
      for (int j = 0; j < 6; j++) ck_assert(bk->J[0][i][j] == (j == 3 + i ? 1 : 0));
    }
  }
  ck_assert_int_eq(found, 2);
}
END_TEST

/* the joint velocity rows' compliance carries the encoder rates' variance
 * on the lever arms of the hinge offsets downstream of each hinge:
 * comp_joint_vel + sum_j |down_j|^2 var(rate) */
START_TEST(test_velocity_row_compliance) {
  qmb_model m;
  tm_biped(&m);
  const qmb_real o1[3] = {0, (qmb_real)0.01, (qmb_real)-0.02},
                 o2[3] = {(qmb_real)0.015, 0, (qmb_real)-0.01};
  qmb_la_copy(m.joint[0].hinge[1].pos, o1, 3); /* left hip: roll and pitch offsets */
  qmb_la_copy(m.joint[0].hinge[2].pos, o2, 3);
  ck_assert_int_eq(qmb_model_check(&m), QMB_OK);
  qmb_real enc[12];
  tm_biped_stand(&m, &d, enc); /* hip yaw and roll 0: the offsets keep their lengths and sum */
  qmb_input in;
  tm_biped_input(&in, enc, 30, 30);
  ck_assert_int_ge(qmb_step(&m, &d, &in), 0);
  ck_assert(d.enc_rate_var > 0); /* differenced rates */
  int nrow, nb = qmb_constraint_vel(&m, &d, &nrow, 0), found = 0;
  double lever = 0;
  for (int i = 0; i < 3; i++) {
    lever += (double)((o1[i] + o2[i]) * (o1[i] + o2[i]) + o2[i] * o2[i]);
  }
  const double want = (double)m.opt.comp_joint_vel + lever * (double)d.enc_rate_var;
  for (int k = 0; k < nb; k++) {
    const qmb_block *bk = &d.scratch.blk[k];
    if (bk->kind != QMB_KIND_JVEL || bk->body[1] != 1) continue;
    found = 1;
    for (int i = 0; i < bk->nrow; i++)
      ck_assert_msg(fabs((double)bk->comp[i] - want) < TOL(1e-9, 1e-4) * want,
                    "compliance %g, want %g", (double)bk->comp[i], want);
  }
  ck_assert(found);
}
END_TEST

/* the twist about an axis is an angle in (-pi, pi], the same for q and -q
 * (one rotation) */
START_TEST(test_twist_range) {
  const qmb_real ax[3] = {0, 1, 0};
  for (int k = -7; k <= 7; k++) {
    const qmb_real th = (qmb_real)(0.45 * k);
    qmb_real q[4], nq[4];
    qmb_quat_axis_angle(q, ax, th);
    for (int i = 0; i < 4; i++) nq[i] = -q[i];
    const double a = (double)qmb_quat_twist(q, ax), b = (double)qmb_quat_twist(nq, ax);
    const double pi = 3.14159265358979323846;
    double want = fmod((double)th + pi, 2 * pi);
    if (want <= 0) want += 2 * pi;
    want -= pi;
    ck_assert_msg(a > -pi && a <= pi && b > -pi && b <= pi, "twist of %g: %g and %g", (double)th, a,
                  b);
    ck_assert_msg(fabs(a - want) < TOL(1e-12, 1e-5) && fabs(b - want) < TOL(1e-12, 1e-5),
                  "twist of %g: %g and %g, want %g", (double)th, a, b, want);
  }
}
END_TEST

/* the gyro lead: the reported angular velocities lead by lead x the gyro's
 * rate of change on its axes, every body by the same vector; none without
 * two accepted readings; over a step shorter than half the lead, no more
 * than twice the last change; out of range refused, nothing changed */
static void lead_diff(const qmb_model *m, qmb_real lead, qmb_real w[QMB_MAX_BODIES][3]) {
  qmb_body_out a, b;
  for (int k = 0; k < m->nbody; k++) {
    ck_assert_int_eq(qmb_set_gyro_lead(m, &d, 0), QMB_OK);
    ck_assert_int_eq(qmb_get_body(m, &d, k, &a), QMB_OK);
    ck_assert_int_eq(qmb_set_gyro_lead(m, &d, lead), QMB_OK);
    ck_assert_int_eq(qmb_get_body(m, &d, k, &b), QMB_OK);
    for (int i = 0; i < 3; i++) w[k][i] = b.x.w[i] - a.x.w[i];
  }
}

START_TEST(test_gyro_lead) {
  TM_BIPED_STANDING(m, d, enc, in);
  ck_assert(d.gyro_lead == 0);
  const qmb_real c = 2, lead = (qmb_real)0.01, dt = (qmb_real)0.005;
  ck_assert_int_eq(qmb_set_gyro_lead(&m, &d, lead), QMB_OK);
  qmb_real w[QMB_MAX_BODIES][3];
  for (int k = 0; k < 40; k++) {
    tm_biped_input(&in, enc, 30, 30);
    in.imu[0].gyro[0] = c * dt * (qmb_real)k;
    in.imu[0].gyro[1] = -c * dt * (qmb_real)k / 2;
    ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_OK);
  }
  lead_diff(&m, lead, w);
  /* lead x rate in world axes (the IMU is mounted straight) */
  qmb_real want[3];
  const qmb_real rb[3] = {lead * c, -lead * c / 2, 0};
  qmb_quat_rotate(want, d.x[0].q, rb);
  for (int b = 0; b < m.nbody; b++) {
    for (int i = 0; i < 3; i++)
      ck_assert_msg(fabs((double)(w[b][i] - want[i])) < TOL(1e-12, 1e-6),
                    "body %d axis %d: %g, want %g", b, i, (double)w[b][i], (double)want[i]);
  }
  ck_assert(fabs((double)want[0]) > 0.019);
  /* a step of 1 ms: the change over half the lead, not over 1 ms */
  tm_biped_input(&in, enc, 30, 30);
  in.dt = (qmb_real)0.001;
  in.imu[0].gyro[0] = c * dt * 40 + (qmb_real)0.002;
  in.imu[0].gyro[1] = -c * dt * 20;
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_OK);
  lead_diff(&m, lead, w);
  const qmb_real rb2[3] = {2 * (c * dt + (qmb_real)0.002), -c * dt, 0};
  qmb_quat_rotate(want, d.x[0].q, rb2);
  for (int i = 0; i < 3; i++) ck_assert(fabs((double)(w[0][i] - want[i])) < TOL(1e-12, 1e-6));
  /* an axis not read this step: no lead on it, nor on the next step */
  for (int k = 0; k < 2; k++) {
    tm_biped_input(&in, enc, 30, 30);
    in.imu[0].gyro_valid = k == 0 ? 2 : 3;
    in.imu[0].gyro[0] = (qmb_real)(0.5 + k);
    (void)qmb_step(&m, &d, &in);
  }
  ck_assert(d.gyro_rate[0] == 0);
  /* out of range: refused, the lead kept */
  ck_assert_int_eq(qmb_set_gyro_lead(&m, &d, lead), QMB_OK);
  const qmb_real bad[] = {(qmb_real)-1e-3, (qmb_real)NAN, (qmb_real)INFINITY,
                          QMB_GYRO_LEAD_MAX * (qmb_real)1.01};
  for (unsigned i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    ck_assert_int_eq(qmb_set_gyro_lead(&m, &d, bad[i]), QMB_ERR_RANGE);
    ck_assert(d.gyro_lead == lead);
  }
  ck_assert_int_eq(qmb_set_gyro_lead(NULL, &d, lead), QMB_ERR_NULL);
  /* the range's ends are in it */
  ck_assert_int_eq(qmb_set_gyro_lead(&m, &d, QMB_GYRO_LEAD_MAX), QMB_OK);
  ck_assert(d.gyro_lead == QMB_GYRO_LEAD_MAX);
  ck_assert_int_eq(qmb_set_gyro_lead(&m, &d, 0), QMB_OK);
  ck_assert(d.gyro_lead == 0);
  /* the option sets it at reset; beyond the maximum the model is refused */
  m.opt.gyro_lead = (qmb_real)0.02;
  tm_biped_stand(&m, &d, enc);
  ck_assert(d.gyro_lead == (qmb_real)0.02);
  m.opt.gyro_lead = QMB_GYRO_LEAD_MAX;
  ck_assert_int_eq(qmb_model_check(&m), QMB_OK);
  m.opt.gyro_lead = QMB_GYRO_LEAD_MAX * 2;
  ck_assert_int_eq(qmb_model_check(&m), QMB_ERR_MODEL);
  m.opt.gyro_lead = 0;
  ck_assert_int_eq(qmb_set_gyro_lead(&m, NULL, lead), QMB_ERR_NULL);
  static qmb_data fresh; /* never reset */
  ck_assert_int_eq(qmb_set_gyro_lead(&m, &fresh, lead), QMB_ERR_NOT_INIT);
}
END_TEST

/* a lead shorter than two steps: the rate of change over the step; a model
 * without a root IMU: a lead changes no output */
START_TEST(test_gyro_lead_short) {
  TM_BIPED_STANDING(m, d, enc, in);
  const qmb_real lead = (qmb_real)0.004, dt = (qmb_real)0.005;
  ck_assert_int_eq(qmb_set_gyro_lead(&m, &d, lead), QMB_OK);
  for (int k = 0; k < 2; k++) {
    tm_biped_input(&in, enc, 30, 30);
    in.imu[0].gyro[0] = (qmb_real)(0.01 * k);
    ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_OK);
  }
  ck_assert_msg(fabs((double)d.gyro_rate[0] - 0.01 / dt) < TOL(1e-9, 1e-4), "%g",
                (double)d.gyro_rate[0]);
  m.nimu = 0;
  tm_biped_stand(&m, &d, enc);
  ck_assert_int_eq(qmb_set_gyro_lead(&m, &d, lead), QMB_OK);
  tm_biped_input(&in, enc, 30, 30);
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_OK);
  d.x[0].w[0] = (qmb_real)0.3;
  qmb_body_out o;
  ck_assert_int_eq(qmb_get_body(&m, &d, 0, &o), QMB_OK);
  ck_assert(o.x.w[0] == d.x[0].w[0] && o.x.w[1] == d.x[0].w[1] && o.x.w[2] == d.x[0].w[2]);
}
END_TEST

/* the gyro lead's noise: the reported angular velocity adds lead x a
 * difference of two readings over h (h: the step, or half the lead if
 * longer), so its reported covariance adds lead^2 2 sigma^2 / h^2 on the
 * gyro's axes (sigma^2 = gyro_noise^2 / dt, as the update has it), turned
 * to the world; on an axis not read, none */
static void lead_noise_check(const qmb_model *m, qmb_real lead, qmb_real dt, qmb_real h,
                             unsigned axes) {
  static qmb_data d0;
  d0 = d;
  qmb_la_zero(d0.drift_W, 9);
  qmb_real P[144], P0[144], R[9], q[4];
  ck_assert_int_eq(qmb_get_cov(m, &d, 0, P), QMB_OK);
  ck_assert_int_eq(qmb_get_cov(m, &d0, 0, P0), QMB_OK);
  qmb_quat_mul(q, d.x[0].q, m->imu[0].quat);
  qmb_quat_to_mat(R, q);
  const double sn = m->imu[0].gyro_noise, v = lead * lead * 2 * sn * sn / dt / (h * h);
  for (int i = 0; i < 3; i++) {
    for (int j = 0; j < 3; j++) {
      double want = 0;
      for (int a = 0; a < 3; a++) {
        if (axes & (1u << a)) want += R[i * 3 + a] * v * R[j * 3 + a];
      }
      const double got = P[(9 + i) * 12 + 9 + j] - P0[(9 + i) * 12 + 9 + j];
      ck_assert_msg(fabs(got - want) < TOL(1e-9, 1e-4) * v, "[%d][%d] %g, want %g", i, j, got,
                    want);
    }
  }
}

START_TEST(test_gyro_lead_noise) {
  qmb_model m;
  tm_biped(&m);
  m.opt.gyro_scale_std = 0; /* the lead's part alone */
  qmb_real enc[12];
  tm_biped_stand(&m, &d, enc);
  qmb_input in;
  const qmb_real lead = (qmb_real)0.01, dt = (qmb_real)0.005;
  ck_assert_int_eq(qmb_set_gyro_lead(&m, &d, lead), QMB_OK);
  for (int k = 0; k < 3; k++) {
    tm_biped_input(&in, enc, 30, 30);
    in.imu[0].gyro[0] = (qmb_real)(0.02 * k);
    ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_OK);
  }
  lead_noise_check(&m, lead, dt, dt, 3);
  /* a 1 ms step: the difference over half the lead */
  tm_biped_input(&in, enc, 30, 30);
  in.dt = (qmb_real)0.001;
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_OK);
  lead_noise_check(&m, lead, in.dt, lead / 2, 3);
  /* the x axis not read: no lead there, and no noise of one */
  tm_biped_input(&in, enc, 30, 30);
  in.imu[0].gyro_valid = 2;
  (void)qmb_step(&m, &d, &in);
  lead_noise_check(&m, lead, dt, dt, 2);
  /* no lead, no noise of one */
  ck_assert_int_eq(qmb_set_gyro_lead(&m, &d, 0), QMB_OK);
  tm_biped_input(&in, enc, 30, 30);
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_OK);
  for (int i = 0; i < 9; i++) ck_assert(d.drift_W[i] == 0);
}
END_TEST

/* what qmb_get_cov adds for d.drift_V, on every stride-th body: W (3 x 3,
 * world axes) on the velocity block, nothing elsewhere, within tol */
static void drift_v_check(const qmb_model *m, const double W[9], double tol, int stride) {
  static qmb_data d0;
  d0 = d;
  qmb_la_zero(d0.drift_V, 9);
  for (int b = 0; b < m->nbody; b += stride) {
    qmb_real P[144], P0[144];
    ck_assert_int_eq(qmb_get_cov(m, &d, b, P), QMB_OK);
    ck_assert_int_eq(qmb_get_cov(m, &d0, b, P0), QMB_OK);
    for (int i = 0; i < 12; i++) {
      for (int j = 0; j < 12; j++) {
        const int v = i >= 6 && i < 9 && j >= 6 && j < 9;
        const double want = v ? W[(i - 6) * 3 + j - 6] : 0;
        const double got = P[i * 12 + j] - P0[i * 12 + j];
        ck_assert_msg(fabs(got - want) < tol, "body %d [%d][%d] %g, want %g", b, i, j, got, want);
      }
    }
  }
}

/* the velocity's lag (opt.vel_lag_std): what qmb_get_cov adds for it is
 * vel_lag_std^2 a a^T on every body's velocity, with a the root's
 * acceleration from its accelerometer (the IMU mounted askew: its reading
 * turned through the mount and the step's attitude, gravity added back),
 * rigidly (the same dv on every body); no reading, no term; 0 turns it off;
 * qmb_set_body with a covariance reports what was set until the next step */
static void vel_lag_check(const qmb_model *m, const qmb_real f[3], double scale) {
  qmb_real q[4], ac[3], a[3];
  qmb_quat_mul(q, d.x[0].q, m->imu[0].quat);
  for (int i = 0; i < 3; i++) ac[i] = f[i] - d.acc_bias[i];
  qmb_quat_rotate(a, q, ac);
  for (int i = 0; i < 3; i++) a[i] += m->gravity[i];
  const double s2 = (double)m->opt.vel_lag_std * m->opt.vel_lag_std * scale;
  const double na2 = (double)qmb_v3_dot(a, a);
  ck_assert(scale == 0 || na2 > 0.5); /* the case has an acceleration to report */
  double W[9];
  for (int i = 0; i < 9; i++) W[i] = s2 * a[i / 3] * a[i % 3];
  drift_v_check(m, W, TOL(1e-9, 1e-4) * (s2 * na2 + 1e-12), 2);
}

START_TEST(test_vel_lag) {
  qmb_model m;
  tm_biped(&m);
  const qmb_real ax[3] = {0.2, 0.7, -0.4};
  qmb_quat_axis_angle(m.imu[0].quat, ax, (qmb_real)0.5);
  qmb_quat_normalize(m.imu[0].quat);
  m.opt.vel_noise_std = 0; /* the lag alone (test_vel_noise: the noise) */
  ck_assert_int_eq(qmb_model_check(&m), QMB_OK);
  ck_assert(m.opt.vel_lag_std > 0);
  qmb_real enc[12];
  tm_biped_stand(&m, &d, enc);
  qmb_input in;
  tm_biped_input(&in, enc, 30, 30);
  /* the reading at rest, plus 1.5 m/s^2 along the sensor's axes */
  const qmb_real f[3] = {in.imu[0].acc[0] + (qmb_real)1.2, in.imu[0].acc[1] - (qmb_real)0.9,
                         in.imu[0].acc[2]};
  qmb_la_copy(in.imu[0].acc, f, 3);
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_OK);
  vel_lag_check(&m, f, 1);
  /* a saturated reading counts as it reads (a lower bound of the shock) */
  const qmb_real range = m.imu[0].acc_range;
  m.imu[0].acc_range = (qmb_real)fabs((double)f[0]);
  ck_assert_int_eq(qmb_model_check(&m), QMB_OK);
  (void)qmb_step(&m, &d, &in);
  vel_lag_check(&m, f, 1);
  m.imu[0].acc_range = range;
  /* an accelerometer reading not valid: no term */
  in.imu[0].acc_valid = 0;
  (void)qmb_step(&m, &d, &in);
  for (int i = 0; i < 9; i++) ck_assert(d.drift_V[i] == 0);
  /* set with a covariance: what was set, until the next step */
  in.imu[0].acc_valid = 1;
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_OK);
  ck_assert(d.drift_V[0] > 0);
  qmb_real C[144] = {0};
  for (int i = 0; i < 12; i++) C[i * 13] = (qmb_real)1e-4;
  const qmb_state x = d.x[0];
  ck_assert_int_eq(qmb_set_body(&m, &d, 0, &x, C), QMB_OK);
  for (int i = 0; i < 9; i++) ck_assert(d.drift_V[i] == 0);
  /* 0 turns it off */
  const qmb_real lag = m.opt.vel_lag_std;
  m.opt.vel_lag_std = 0;
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_OK);
  vel_lag_check(&m, f, 0);
  /* a reading whose square overflows (no range set): nothing rather than inf */
  m.opt.vel_lag_std = lag;
  m.imu[0].acc_range = 0;
  in.imu[0].acc[0] = (qmb_real)1e200;
  (void)qmb_step(&m, &d, &in);
  for (int i = 0; i < 9; i++) ck_assert(d.drift_V[i] == 0);
  /* a reading that is not a number: none */
  in.imu[0].acc[0] = f[0];
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_OK);
  ck_assert(d.drift_V[0] > 0);
  in.imu[0].acc[1] = (qmb_real)NAN;
  (void)qmb_step(&m, &d, &in);
  for (int i = 0; i < 9; i++) ck_assert(d.drift_V[i] == 0);
}
END_TEST

/* the velocity's noise (opt.vel_noise_std): qmb_get_cov adds its square on
 * every axis of every body's velocity and nowhere else, with or without an
 * accelerometer reading, on top of the lag; qmb_set_body with a covariance
 * reports what was set until the next step; 0 turns it off */
static void vel_noise_check(const qmb_model *m, double n2) {
  const double W[9] = {n2, 0, 0, 0, n2, 0, 0, 0, n2};
  drift_v_check(m, W, TOL(1e-12, 1e-6) + TOL(1e-9, 1e-4) * n2, 1);
}

START_TEST(test_vel_noise) {
  qmb_model m;
  tm_biped(&m);
  m.opt.vel_lag_std = 0; /* the noise alone */
  ck_assert(m.opt.vel_noise_std > 0);
  ck_assert_int_eq(qmb_model_check(&m), QMB_OK);
  const double n2 = (double)m.opt.vel_noise_std * m.opt.vel_noise_std;
  qmb_real enc[12];
  tm_biped_stand(&m, &d, enc);
  qmb_input in;
  tm_biped_input(&in, enc, 30, 30);
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_OK);
  vel_noise_check(&m, n2);
  /* no accelerometer reading: the noise all the same */
  in.imu[0].acc_valid = 0;
  (void)qmb_step(&m, &d, &in);
  vel_noise_check(&m, n2);
  in.imu[0].acc_valid = 1;
  /* on top of the lag: the lag's a a^T plus the noise's diagonal */
  m.opt.vel_lag_std = (qmb_real)0.01;
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_OK);
  ck_assert(d.drift_V[1] != 0 || d.drift_V[2] != 0 || d.drift_V[5] != 0);
  for (int i = 0; i < 3; i++) ck_assert(d.drift_V[i * 4] >= n2 * (1 - 1e-6));
  m.opt.vel_lag_std = 0;
  /* set with a covariance: what was set, until the next step */
  qmb_real C[144] = {0};
  for (int i = 0; i < 12; i++) C[i * 13] = (qmb_real)1e-4;
  const qmb_state x = d.x[0];
  ck_assert_int_eq(qmb_set_body(&m, &d, 0, &x, C), QMB_OK);
  for (int i = 0; i < 9; i++) ck_assert(d.drift_V[i] == 0);
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_OK);
  vel_noise_check(&m, n2);
  /* 0 turns it off */
  m.opt.vel_noise_std = 0;
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_OK);
  for (int i = 0; i < 9; i++) ck_assert(d.drift_V[i] == 0);
}
END_TEST

int main(void) {
  const check_test tests[] = {{test_fsr_out_of_range, 1},
                              {test_acc_mount_rotation, 1},
                              {test_gyro_mount_rotation, 1},
                              {test_com_velocity_kinematic_link, 1},
                              {test_position_fix_heading, 1},
                              {test_acc_noise_density, 1},
                              {test_gyro_bias_walk, 1},
                              {test_gyro_noise_consistent, 1},
                              {test_variance_ceiling, 1},
                              {test_variance_floor, 1},
                              {test_hinge_offset, 1},
                              {test_contact_velocity_rows, 1},
                              {test_limb_gyro_own_update, 1},
                              {test_max_iter_used, 1},
                              {test_velocity_row_compliance, 1},
                              {test_contact_angvel_compliance, 1},
                              {test_twist_range, 1},
                              {test_gyro_lead, 1},
                              {test_gyro_lead_short, 1},
                              {test_gyro_lead_noise, 1},
                              {test_vel_lag, 1},
                              {test_vel_noise, 1}};
  return CHECK_RUN_TABLE("outputs", "outputs", 0, tests);
}
