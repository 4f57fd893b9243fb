/* test_model.c - qmb_model_check: every class of field it guards, and the
 * default options. */
#include "test_util.h"

static qmb_model m, bad;

static void base(void) {
  tm_biped(&m);
  m.nkin = 1;
  m.kin[0].body = 0;
  m.kin[0].parent = -1;
  m.kin[0].quat[0] = 1;
  m.kin[0].mass = (qmb_real)0.5;
  m.kin[0].hinge.axis[2] = 1;
  m.kin[0].hinge.encoder = 0;
  m.nposfix = 1;
  m.posfix[0].body = 1;
  m.posfix[0].axes = 7;
  m.posfix[0].noise = (qmb_real)0.01;
  ck_assert_int_eq(qmb_model_check(&m), QMB_OK);
}

#define EXPECT(st, what)                                          \
  do {                                                            \
    bad = m;                                                      \
    what;                                                         \
    ck_assert_msg(qmb_model_check(&bad) == (st), "%s: %s", #what, \
                  qmb_status_str(qmb_model_check(&bad)));         \
  } while (0)

START_TEST(test_counts_and_capacities) {
  base();
  EXPECT(QMB_ERR_MODEL, bad.nbody = 0);
  EXPECT(QMB_ERR_MODEL, bad.nkin = -1);
  EXPECT(QMB_ERR_CAPACITY, bad.nbody = QMB_MAX_BODIES + 1);
  EXPECT(QMB_ERR_CAPACITY, bad.nkin = QMB_MAX_KIN + 1);
  EXPECT(QMB_ERR_CAPACITY, bad.nimu = QMB_MAX_IMUS + 1);
  EXPECT(QMB_ERR_CAPACITY, bad.nenc = QMB_MAX_ENCODERS + 1);
  EXPECT(QMB_ERR_CAPACITY, bad.nfsr = QMB_MAX_FSR + 1);
  EXPECT(QMB_ERR_CAPACITY, bad.contact[0].nfsr = QMB_MAX_FSR_PER_CONTACT + 1);
  EXPECT(QMB_ERR_MODEL, bad.njoint = 5); /* not a tree */
  /* every count below 0 */
  EXPECT(QMB_ERR_MODEL, bad.njoint = -1);
  EXPECT(QMB_ERR_MODEL, bad.nimu = -1);
  EXPECT(QMB_ERR_MODEL, bad.nposfix = -1);
  EXPECT(QMB_ERR_MODEL, bad.ncontact = -1);
  EXPECT(QMB_ERR_MODEL, bad.nenc = -1);
  EXPECT(QMB_ERR_MODEL, bad.nfsr = -1);
  /* every count beyond its capacity */
  EXPECT(QMB_ERR_CAPACITY, bad.njoint = QMB_MAX_JOINTS + 1);
  EXPECT(QMB_ERR_CAPACITY, bad.nposfix = QMB_MAX_POSFIX + 1);
  EXPECT(QMB_ERR_CAPACITY, bad.ncontact = QMB_MAX_CONTACTS + 1);
  /* each count within its capacity, the rows (6 per joint and contact) not */
  bad = m;
  bad.nbody = QMB_MAX_BODIES;
  bad.njoint = QMB_MAX_JOINTS;
  bad.ncontact = QMB_MAX_CONTACTS;
  const int rows = 6 * (QMB_MAX_JOINTS + QMB_MAX_CONTACTS);
  ck_assert_int_eq(qmb_model_check(&bad), rows > QMB_MAX_ROWS ? QMB_ERR_CAPACITY : QMB_ERR_MODEL);
  EXPECT(QMB_ERR_CONFIG, bad.config_tag = 0);
}
END_TEST

START_TEST(test_bodies_and_joints) {
  base();
  EXPECT(QMB_ERR_MODEL, bad.body[3].mass = 0);
  EXPECT(QMB_ERR_MODEL, bad.body[3].mass = (qmb_real)NAN);
  EXPECT(QMB_ERR_MODEL, bad.body[1].ipos[2] = (qmb_real)INFINITY);
  EXPECT(QMB_ERR_MODEL, bad.body[1].inertia[4] = (qmb_real)NAN);
  EXPECT(QMB_ERR_MODEL, bad.body[2].acc_std = -1);
  /* initial stds whose variance is 0 or infinite */
  EXPECT(QMB_ERR_MODEL, bad.body[2].pos_std0 = 0);
  EXPECT(QMB_ERR_MODEL, bad.body[2].pos_std0 = (qmb_real)1e-200);
  EXPECT(QMB_ERR_MODEL, bad.body[2].vel_std0 = (qmb_real)1e200);
  EXPECT(QMB_ERR_MODEL, bad.body[2].angacc_std = (qmb_real)1e200);
  EXPECT(QMB_ERR_MODEL, bad.body[2].angacc_std = -1);
  EXPECT(QMB_ERR_MODEL, bad.body[2].acc_std = (qmb_real)1e200); /* its variance infinite */
  EXPECT(QMB_ERR_MODEL, bad.body[2].pos_std0 = (qmb_real)1e7);  /* variance finite, > 1e12 */
  EXPECT(QMB_ERR_MODEL, bad.joint[2].parent = 5);               /* not earlier than its child */
  EXPECT(QMB_ERR_MODEL, bad.joint[2].parent = -1);
  EXPECT(QMB_ERR_MODEL, bad.joint[2].child = 4);
  EXPECT(QMB_ERR_MODEL, bad.joint[0].nhinge = QMB_MAX_HINGES + 1);
  EXPECT(QMB_ERR_MODEL, bad.joint[0].nhinge = -1);
  EXPECT(QMB_ERR_MODEL, bad.joint[0].quat_parent[0] = 2);
  EXPECT(QMB_ERR_MODEL, bad.joint[0].quat_parent[1] = (qmb_real)NAN);
  EXPECT(QMB_ERR_MODEL, bad.joint[1].quat_child[0] = (qmb_real)0.5);
  EXPECT(QMB_ERR_MODEL, bad.joint[0].pos_child[1] = (qmb_real)NAN);
  /* finite but absurd: an offset, a mass, an inertia, gravity beyond what a
   * robot has (100 m, 1e4 kg, 1e4 kg m^2, 100 m/s^2) */
  EXPECT(QMB_ERR_MODEL, bad.joint[3].pos_parent[1] = (qmb_real)1e6);
  EXPECT(QMB_OK, bad.joint[3].pos_parent[1] = (qmb_real)50);
  EXPECT(QMB_ERR_MODEL, bad.body[1].mass = (qmb_real)1e5);
  EXPECT(QMB_ERR_MODEL, bad.body[1].inertia[0] = (qmb_real)1e5);
  EXPECT(QMB_ERR_MODEL, bad.body[1].ipos[0] = (qmb_real)-1e3);
  EXPECT(QMB_ERR_MODEL, bad.gravity[2] = (qmb_real)-1e3);
  EXPECT(QMB_ERR_MODEL, bad.joint[0].hinge[1].pos[2] = (qmb_real)1e300);
  EXPECT(QMB_ERR_MODEL, bad.joint[0].hinge[0].axis[0] = (qmb_real)0.5); /* not unit */
  EXPECT(QMB_ERR_MODEL, bad.joint[0].hinge[0].axis[1] = (qmb_real)NAN);
  EXPECT(QMB_ERR_MODEL, bad.joint[0].hinge[0].encoder = 99);
  EXPECT(QMB_ERR_MODEL, bad.joint[0].hinge[0].encoder = -2);
  EXPECT(QMB_ERR_MODEL, bad.joint[0].hinge[0].scale = (qmb_real)1e308);
  EXPECT(QMB_ERR_MODEL, bad.joint[0].hinge[0].scale = (qmb_real)1e-9);
  EXPECT(QMB_ERR_MODEL, bad.joint[0].hinge[0].offset = (qmb_real)NAN);
  EXPECT(QMB_ERR_MODEL, bad.joint[0].hinge[0].offset = 200); /* finite, beyond 100 rad */
  EXPECT(QMB_OK, bad.joint[0].hinge[0].offset = -100);
  EXPECT(QMB_OK, bad.joint[0].hinge[0].scale = -1);             /* a reversed encoder */
  EXPECT(QMB_OK, bad.joint[0].hinge[0].scale = (qmb_real)1e-3); /* the range's ends */
  EXPECT(QMB_OK, bad.joint[0].hinge[0].scale = (qmb_real)-1e3);
  EXPECT(QMB_ERR_MODEL, bad.joint[0].hinge[0].scale = (qmb_real)1.01e3);
  EXPECT(QMB_ERR_MODEL, bad.joint[0].hinge[0].encoder = bad.joint[0].hinge[1].encoder = -1);
  EXPECT(QMB_ERR_MODEL, bad.joint[0].hinge[1].pos[0] = (qmb_real)NAN);
  /* an offset after an unmeasured hinge; before it is fine */
  EXPECT(QMB_ERR_MODEL, bad.joint[0].hinge[0].encoder = -1; bad.joint[0].hinge[2].pos[1] = 0.01);
  EXPECT(QMB_ERR_MODEL, bad.joint[0].hinge[0].encoder = -1; bad.joint[0].hinge[1].pos[2] = 0.01);
  EXPECT(QMB_OK, bad.joint[0].hinge[2].encoder = -1; bad.joint[0].hinge[1].pos[1] = 0.01);
}
END_TEST

START_TEST(test_links_sensors_contacts) {
  base();
  EXPECT(QMB_ERR_MODEL, bad.kin[0].body = 7);
  EXPECT(QMB_ERR_MODEL, bad.kin[0].body = -1);
  EXPECT(QMB_ERR_MODEL, bad.kin[0].parent = 0); /* not earlier than itself */
  EXPECT(QMB_ERR_MODEL, bad.kin[0].parent = -2);
  /* a second link on the first: on the same body only */
  bad = m;
  bad.nkin = 2;
  bad.kin[1] = bad.kin[0];
  bad.kin[1].parent = 0;
  ck_assert_int_eq(qmb_model_check(&bad), QMB_OK);
  bad.kin[1].body = 1;
  ck_assert_int_eq(qmb_model_check(&bad), QMB_ERR_MODEL);
  EXPECT(QMB_ERR_MODEL, bad.kin[0].ipos[2] = (qmb_real)NAN);
  EXPECT(QMB_ERR_MODEL, bad.kin[0].mass = -1);
  EXPECT(QMB_ERR_MODEL, bad.kin[0].mass = (qmb_real)5.7e305);
  EXPECT(QMB_ERR_MODEL, bad.kin[0].pos[1] = (qmb_real)1e9);
  EXPECT(QMB_ERR_MODEL, bad.imu[0].pos[0] = (qmb_real)1e9);
  EXPECT(QMB_ERR_MODEL, bad.contact[0].pos[0] = (qmb_real)1e9);
  EXPECT(QMB_ERR_MODEL, bad.kin[0].hinge.encoder = 50);
  EXPECT(QMB_ERR_MODEL, bad.kin[0].hinge.pos[0] = (qmb_real)0.1); /* a link's offset is its pos */
  EXPECT(QMB_ERR_MODEL, bad.kin[0].hinge.pos[2] = (qmb_real)0.1);
  /* a fixed link (no axis): its encoder index is still checked */
  EXPECT(QMB_OK, bad.kin[0].hinge.axis[2] = 0);
  EXPECT(QMB_ERR_MODEL, bad.kin[0].hinge.axis[2] = 0; bad.kin[0].hinge.encoder = -2);
  EXPECT(QMB_ERR_MODEL, bad.kin[0].hinge.axis[2] = 0; bad.kin[0].hinge.encoder = 12);
  EXPECT(QMB_ERR_MODEL, bad.kin[0].quat[0] = 0);
  EXPECT(QMB_ERR_MODEL, bad.imu[0].body = 7);
  EXPECT(QMB_ERR_MODEL, bad.imu[0].body = -1);
  EXPECT(QMB_ERR_MODEL, bad.imu[0].gyro_range = -1);
  EXPECT(QMB_ERR_MODEL, bad.imu[0].acc_range = (qmb_real)INFINITY);
  EXPECT(QMB_ERR_MODEL, bad.imu[0].gyro_range = (qmb_real)INFINITY);
  EXPECT(QMB_OK, bad.imu[0].acc_range = bad.imu[0].gyro_range = 0); /* no range limit */
  EXPECT(QMB_ERR_MODEL, bad.imu[0].gyro_axes = 8);
  EXPECT(QMB_ERR_MODEL, bad.imu[0].acc_noise = 0);
  EXPECT(QMB_ERR_MODEL, bad.imu[0].gyro_noise = (qmb_real)INFINITY);
  EXPECT(QMB_ERR_MODEL, bad.imu[0].acc_range = -1);
  EXPECT(QMB_ERR_MODEL, bad.imu[0].quat[3] = 1);
  EXPECT(QMB_ERR_MODEL, bad.posfix[0].body = -1);
  EXPECT(QMB_ERR_MODEL, bad.posfix[0].noise = 0);
  EXPECT(QMB_ERR_MODEL, bad.posfix[0].axes = 9);
  EXPECT(QMB_ERR_MODEL, bad.posfix[0].body = 7);
  EXPECT(QMB_ERR_MODEL, bad.posfix[0].pos[1] = (qmb_real)1e9);
  EXPECT(QMB_ERR_MODEL, bad.contact[0].body = 9);
  EXPECT(QMB_ERR_MODEL, bad.contact[1].body = -1);
  EXPECT(QMB_ERR_CAPACITY, bad.contact[1].nfsr = -1);
  EXPECT(QMB_OK, bad.contact[1].nfsr = 0); /* a contact without force sensors */
  EXPECT(QMB_ERR_MODEL, bad.contact[0].fsr[2] = 8);
  EXPECT(QMB_ERR_MODEL, bad.contact[0].fsr[1] = -1);
  EXPECT(QMB_ERR_MODEL, bad.contact[0].quat[0] = 0);
  EXPECT(QMB_ERR_MODEL, bad.gravity[2] = (qmb_real)NAN);
}
END_TEST

/* a slipped foot's softer rows (opt.slip_soften_*): factors of at least 1,
 * a time of at least 0 */
START_TEST(test_options_slip_soften) {
  base();
  EXPECT(QMB_ERR_MODEL, bad.opt.slip_soften_vel = (qmb_real)0.5); /* would stiffen */
  EXPECT(QMB_ERR_MODEL, bad.opt.slip_soften_vel = (qmb_real)NAN);
  EXPECT(QMB_ERR_MODEL, bad.opt.slip_soften_angvel = (qmb_real)0.5);
  EXPECT(QMB_ERR_MODEL, bad.opt.slip_soften_angvel = (qmb_real)INFINITY);
  EXPECT(QMB_ERR_MODEL, bad.opt.slip_soften_time = -1);
  EXPECT(QMB_ERR_MODEL, bad.opt.slip_soften_time = (qmb_real)NAN);
  EXPECT(QMB_OK, bad.opt.slip_soften_vel = bad.opt.slip_soften_angvel = 1);
  EXPECT(QMB_OK, bad.opt.slip_soften_time = 0);
}
END_TEST

/* the standstill's options (the vertical gyro bias held while moving, the
 * root's rate standing still): at least 0 and finite; 0 turns them off */
START_TEST(test_options_still) {
  base();
  EXPECT(QMB_ERR_MODEL, bad.opt.gyro_bias_hold_time = -1);
  EXPECT(QMB_ERR_MODEL, bad.opt.gyro_bias_hold_time = (qmb_real)INFINITY);
  EXPECT(QMB_ERR_MODEL, bad.opt.still_enc = (qmb_real)NAN);
  EXPECT(QMB_ERR_MODEL, bad.opt.still_enc = (qmb_real)-0.01);
  EXPECT(QMB_ERR_MODEL, bad.opt.still_rate = (qmb_real)-1e-3);
  EXPECT(QMB_ERR_MODEL, bad.opt.still_rate = (qmb_real)INFINITY);
  EXPECT(QMB_OK, bad.opt.gyro_bias_hold_time = bad.opt.still_enc = bad.opt.still_rate = 0);
}
END_TEST

START_TEST(test_options) {
  base();
  EXPECT(QMB_ERR_MODEL, bad.opt.dt_min = 0);
  EXPECT(QMB_ERR_MODEL, bad.opt.dt_max = bad.opt.dt_min / 2);
  EXPECT(QMB_ERR_MODEL, bad.opt.dt_sub = 0);
  EXPECT(QMB_ERR_MODEL, bad.opt.dt_max = 100); /* more sub-steps than the bound */
  /* an infinite gap within infinitely long sub-steps */
  EXPECT(QMB_ERR_MODEL, bad.opt.dt_max = bad.opt.dt_sub = (qmb_real)INFINITY);
  EXPECT(QMB_ERR_MODEL, bad.opt.tol = 0);
  EXPECT(QMB_ERR_MODEL, bad.opt.tol = (qmb_real)INFINITY);
  EXPECT(QMB_ERR_MODEL, bad.opt.max_iter = 0);
  EXPECT(QMB_ERR_MODEL, bad.opt.max_iter = QMB_MAX_ITER + 1);
  EXPECT(QMB_ERR_MODEL, bad.opt.max_lin = 0);
  EXPECT(QMB_ERR_MODEL, bad.opt.max_lin = bad.opt.max_iter + 1);
  EXPECT(QMB_OK, bad.opt.max_lin = bad.opt.max_iter);
  EXPECT(QMB_ERR_MODEL, bad.opt.comp_joint_rot = -1);
  EXPECT(QMB_ERR_MODEL, bad.opt.comp_contact_vel = (qmb_real)NAN);
  EXPECT(QMB_ERR_MODEL, bad.opt.var_max_pos = bad.opt.var_min);
  EXPECT(QMB_ERR_MODEL, bad.opt.var_max_vel = bad.opt.var_min);
  EXPECT(QMB_ERR_MODEL, bad.opt.enc_max = 0);
  EXPECT(QMB_ERR_MODEL, bad.opt.enc_rate_max = 0);
  EXPECT(QMB_ERR_MODEL, bad.opt.fsr_max = (qmb_real)NAN);
  EXPECT(QMB_ERR_MODEL, bad.opt.enc_noise = -1);
  EXPECT(QMB_ERR_MODEL, bad.opt.gyro_bias_walk = (qmb_real)INFINITY);
  EXPECT(QMB_ERR_MODEL, bad.opt.slip_yaw = -1);
  EXPECT(QMB_ERR_MODEL, bad.opt.drift_scale_std = -1);
  EXPECT(QMB_ERR_MODEL, bad.opt.drift_yaw_walk = (qmb_real)NAN);
  EXPECT(QMB_ERR_MODEL, bad.opt.drift_yaw_rate_std = -1);
  EXPECT(QMB_ERR_MODEL, bad.opt.drift_yaw_rate_std = (qmb_real)INFINITY);
  EXPECT(QMB_ERR_MODEL, bad.opt.drift_grade_std = (qmb_real)INFINITY);
  EXPECT(QMB_ERR_MODEL, bad.opt.drift_stride = 0);
  EXPECT(QMB_ERR_MODEL, bad.opt.tilt_bias_std = -1);
  EXPECT(QMB_ERR_MODEL, bad.opt.tilt_bias_std = (qmb_real)NAN);
  EXPECT(QMB_ERR_MODEL, bad.opt.tilt_bias_std = (qmb_real)INFINITY);
  EXPECT(QMB_ERR_MODEL, bad.opt.gyro_scale_std = -1);
  EXPECT(QMB_ERR_MODEL, bad.opt.gyro_scale_std = (qmb_real)NAN);
  EXPECT(QMB_ERR_MODEL, bad.opt.vel_lag_std = -1);
  EXPECT(QMB_ERR_MODEL, bad.opt.vel_lag_std = 2); /* a lag of over a second is none */
  /* finite but absurd consider terms (they would square to inf) */
  EXPECT(QMB_ERR_MODEL, bad.opt.tilt_bias_std = (qmb_real)1e300);
  EXPECT(QMB_ERR_MODEL, bad.opt.tilt_bias_std = 4);
  EXPECT(QMB_ERR_MODEL, bad.opt.drift_yaw_walk = 4);
  EXPECT(QMB_ERR_MODEL, bad.opt.drift_yaw_rate_std = 4);
  EXPECT(QMB_ERR_MODEL, bad.opt.drift_scale_std = 2);
  EXPECT(QMB_ERR_MODEL, bad.opt.drift_grade_std = 2);
  EXPECT(QMB_ERR_MODEL, bad.opt.gyro_scale_std = 2);
  EXPECT(QMB_OK, bad.opt.tilt_bias_std = 3);
  EXPECT(QMB_ERR_MODEL, bad.opt.vel_lag_std = (qmb_real)NAN);
  EXPECT(QMB_ERR_MODEL, bad.opt.vel_noise_std = -1);
  EXPECT(QMB_ERR_MODEL, bad.opt.vel_noise_std = (qmb_real)NAN);
  EXPECT(QMB_ERR_MODEL, bad.opt.vel_noise_std = (qmb_real)INFINITY);
  EXPECT(QMB_ERR_MODEL, bad.opt.vel_noise_std = 11); /* more is no walking robot's */
  EXPECT(QMB_OK, bad.opt.vel_noise_std = 10);
  EXPECT(QMB_OK, bad.opt.drift_scale_std = bad.opt.drift_yaw_walk = bad.opt.drift_grade_std =
                     bad.opt.drift_yaw_rate_std = bad.opt.tilt_bias_std = bad.opt.gyro_scale_std =
                         bad.opt.vel_lag_std = bad.opt.vel_noise_std = 0);
  EXPECT(QMB_ERR_MODEL, bad.opt.contact_off_frac = bad.opt.contact_on_frac); /* no hysteresis */
  EXPECT(QMB_ERR_MODEL, bad.opt.contact_on_frac = 2);
  EXPECT(QMB_ERR_MODEL, bad.opt.contact_off_frac = -1);
  EXPECT(QMB_OK, bad.opt.contact_off_frac = 0); /* lift-off only at no load */
  EXPECT(QMB_OK, bad.opt.contact_on_frac = 1);  /* touchdown at the whole weight */
  EXPECT(QMB_OK, bad.opt.gyro_lead = QMB_GYRO_LEAD_MAX);
  EXPECT(QMB_OK, bad.body[0].mass = (qmb_real)1e4); /* the largest plausible mass */
  EXPECT(QMB_ERR_MODEL, bad.body[0].mass = (qmb_real)1.001e4);
  EXPECT(QMB_ERR_MODEL, bad.opt.imu_hold = (qmb_real)INFINITY);
  EXPECT(QMB_ERR_MODEL, bad.opt.fsr_cell_max = 0);
  EXPECT(QMB_ERR_MODEL, bad.opt.fsr_zero_tau = 0);
  EXPECT(QMB_ERR_MODEL, bad.opt.swing_height = (qmb_real)NAN);
  EXPECT(QMB_ERR_MODEL, bad.opt.stuck_time = 0);
  /* rows beyond the capacity */
  bad = m;
  bad.ncontact = QMB_MAX_CONTACTS;
  int rows = 6 * (bad.njoint + bad.ncontact);
  ck_assert_int_eq(qmb_model_check(&bad), rows <= QMB_MAX_ROWS ? QMB_OK : QMB_ERR_CAPACITY);
}
END_TEST

/* the defaults are a valid model's and each is what qmb_model.c documents */
START_TEST(test_defaults) {
  qmb_options o;
  memset(&o, 0xff, sizeof o);
  qmb_default_options(&o);
  base();
  m.opt = o;
  ck_assert_int_eq(qmb_model_check(&m), QMB_OK);
  ck_assert(o.dt_max >= 1 && o.dt_min <= (qmb_real)1e-4);
  ck_assert(o.contact_on_frac > o.contact_off_frac);
  ck_assert(o.project_pos == 1 && o.project_vel == 1);
  qmb_default_options(NULL); /* no crash */
}
END_TEST

int main(void) {
  const check_test tests[] = {{test_counts_and_capacities, 1},
                              {test_bodies_and_joints, 1},
                              {test_links_sensors_contacts, 1},
                              {test_options, 1},
                              {test_options_slip_soften, 1},
                              {test_options_still, 1},
                              {test_defaults, 1}};
  return CHECK_RUN_TABLE("model", "core", 0, tests);
}
