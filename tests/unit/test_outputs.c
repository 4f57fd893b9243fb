/* test_outputs.c - what qmb_step's outputs must say, checked where the other
 * suites do not look: force-sensor values out of range, an IMU mounted
 * rotated in its body, the centre-of-mass velocity of kinematic links on a
 * turning host (written against survivors of tests/mutation). */
#include "test_util.h"

static qmb_data d;

/* a torso alone (the one-body filter): no joints, contacts or encoders; the
 * IMU mounted turned by 90 degrees about the body's x axis, with a 3-axis
 * gyro (a 2-axis one would leave the body's y rate unobserved in that mount,
 * and the tilt uncertainty alone would take the mean of gravity down) */
static void one_body(qmb_model *m) {
  tm_biped(m);
  m->nbody = 1;
  m->njoint = 0;
  m->ncontact = 0;
  m->nfsr = 0;
  m->nenc = 0;
  const qmb_real ax[3] = {1, 0, 0};
  qmb_quat_axis_angle(m->imu[0].quat, ax, (qmb_real)1.5707963267948966);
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
  qmb_model m;
  tm_biped(&m);
  qmb_real enc[12];
  tm_biped_stand(&m, &d, enc);
  qmb_input in;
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
  one_body(&m);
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
  one_body(&m);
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
  one_body(&m);
  qmb_la_zero(m.imu[0].quat, 4);
  m.imu[0].quat[0] = 1;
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
  qmb_real com[3][3], vel[3] = {0, 0, 0};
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

static Suite *suite(void) {
  Suite *s = suite_create("outputs");
  TCase *tc = tcase_create("outputs");
  tcase_add_test(tc, test_fsr_out_of_range);
  tcase_add_test(tc, test_acc_mount_rotation);
  tcase_add_test(tc, test_gyro_mount_rotation);
  tcase_add_test(tc, test_com_velocity_kinematic_link);
  suite_add_tcase(s, tc);
  return s;
}

RUN_SUITE(suite)
