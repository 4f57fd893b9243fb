/* Unit tests of the simulator's building blocks: PRNG, ZMP preview control,
 * leg inverse kinematics, sensor models, FSR split, and the LCM types'
 * round trip through memq://. */
#include <check.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <lcm/lcm.h>
#include <mujoco/mujoco.h>

#include "qmb_estimate_t.h"
#include "qmb_meta_t.h"
#include "qmb_sensor_t.h"
#include "qmb_truth_t.h"

#include "sim_preview.h"
#include "sim_rng.h"
#include "sim_robot.h"
#include "sim_sensors.h"
#include "sim_mujoco_test.h"
#include "sim_test_util.h"
#include "sim_walk.h"

/* ---- rng ---------------------------------------------------------------- */
START_TEST(rng_reproducible) {
  sim_rng a, b, c;
  sim_rng_seed(&a, 42, 1);
  sim_rng_seed(&b, 42, 1);
  sim_rng_seed(&c, 42, 2);
  int same_c = 0;
  for (int i = 0; i < 1000; i++) {
    uint64_t x = sim_rng_next(&a), y = sim_rng_next(&b), z = sim_rng_next(&c);
    ck_assert_uint_eq(x, y);
    same_c += x == z;
  }
  ck_assert_int_lt(same_c, 2);
}
END_TEST

START_TEST(rng_gauss_moments) {
  sim_rng r;
  sim_rng_seed(&r, 7, 0);
  double s = 0, s2 = 0;
  int n = 200000;
  for (int i = 0; i < n; i++) {
    double u = sim_rng_uniform(&r);
    ck_assert(u >= 0 && u < 1);
    double g = sim_rng_gauss(&r);
    s += g;
    s2 += g * g;
  }
  double mean = s / n, sd = sqrt(s2 / n - mean * mean);
  ck_assert_double_lt(fabs(mean), 0.01);
  ck_assert_double_lt(fabs(sd - 1), 0.01);
}
END_TEST

/* ---- preview control ---------------------------------------------------- */
START_TEST(preview_tracks_step) {
  sim_preview p;
  ck_assert_int_eq(sim_preview_init(&p, 0.005, 0.26, 9.81, 320, 1.0, 1e-6), 0);
  ck_assert(p.gi > 0);
  /* preview gains decay to ~0 at the end of the horizon */
  ck_assert_double_lt(fabs(p.gd[p.n - 1]), 1e-3 * fabs(p.gd[0]));
  sim_cart c;
  memset(&c, 0, sizeof c);
  static double pref[SIM_PREVIEW_MAX + 1];
  double maxerr_ss = 0;
  for (int k = 0; k < 1200; k++) {
    for (int j = 0; j <= p.n; j++)
      pref[j] = (k + j) * 0.005 >= 2.0 ? 0.05 : 0.0; /* a 5 cm step at t = 2 s */
    double z = sim_preview_step(&p, &c, pref);
    if (k * 0.005 > 3.5) maxerr_ss = fmax(maxerr_ss, fabs(z - 0.05));
    ck_assert_double_lt(fabs(z), 0.08); /* bounded */
  }
  ck_assert_double_lt(maxerr_ss, 2e-4);
  ck_assert_double_lt(fabs(c.x[0] - 0.05), 1e-3); /* CoM ends above the ZMP */
}
END_TEST

START_TEST(preview_anticipates) {
  /* the CoM starts to move before the reference steps (preview) */
  sim_preview p;
  ck_assert_int_eq(sim_preview_init(&p, 0.005, 0.26, 9.81, 320, 1.0, 1e-6), 0);
  sim_cart c;
  memset(&c, 0, sizeof c);
  static double pref[SIM_PREVIEW_MAX + 1];
  for (int k = 0; k < 380; k++) { /* up to t = 1.9 s */
    for (int j = 0; j <= p.n; j++) pref[j] = (k + j) * 0.005 >= 2.0 ? 0.05 : 0.0;
    sim_preview_step(&p, &c, pref);
  }
  ck_assert_double_gt(fabs(c.x[0]), 1e-3);
}
END_TEST

/* ---- leg IK ------------------------------------------------------------- */
static void rot_rpy(double R[9], double r, double p, double y) {
  double cr = cos(r), sr = sin(r), cp = cos(p), sp = sin(p), cy = cos(y), sy = sin(y);
  double M[9] = {cy * cp,
                 cy * sp * sr - sy * cr,
                 cy * sp * cr + sy * sr,
                 sy * cp,
                 sy * sp * sr + cy * cr,
                 sy * sp * cr - cy * sr,
                 -sp,
                 cp * sr,
                 cp * cr};
  memcpy(R, M, sizeof M);
}

START_TEST(leg_ik_inverts_fk) {
  sim_rng r;
  sim_rng_seed(&r, 3, 0);
  double hip[3] = {0, 0.05, -0.085};
  for (int it = 0; it < 2000; it++) {
    double q[6] = {0,
                   0.6 * (sim_rng_uniform(&r) - 0.5),
                   -1.2 * sim_rng_uniform(&r),
                   0.05 + 1.8 * sim_rng_uniform(&r),
                   1.2 * (sim_rng_uniform(&r) - 0.5),
                   0.6 * (sim_rng_uniform(&r) - 0.5)};
    double a[3], R[9], q2[6], a2[3], R2[9];
    sim_leg_fk(hip, q, 0.1, 0.1029, a, R);
    ck_assert_int_eq(sim_leg_ik(hip, a, R, 0.1, 0.1029, q2), 0);
    sim_leg_fk(hip, q2, 0.1, 0.1029, a2, R2);
    for (int i = 0; i < 3; i++) ck_assert_double_lt(fabs(a[i] - a2[i]), 1e-9);
    for (int i = 0; i < 9; i++) ck_assert_double_lt(fabs(R[i] - R2[i]), 1e-9);
    for (int i = 0; i < 6; i++) ck_assert_double_lt(fabs(q[i] - q2[i]), 1e-7);
  }
}
END_TEST

START_TEST(leg_ik_flat_foot) {
  /* a flat foot below the hip gives hip + knee + ankle pitch = 0, roll sum = 0 */
  double hip[3] = {0, 0.05, -0.085}, ank[3] = {0.02, 0.06, -0.27}, R[9], q[6];
  rot_rpy(R, 0, 0, 0);
  ck_assert_int_eq(sim_leg_ik(hip, ank, R, 0.1, 0.1029, q), 0);
  ck_assert_double_lt(fabs(q[2] + q[3] + q[4]), 1e-12);
  ck_assert_double_lt(fabs(q[1] + q[5]), 1e-12);
  ck_assert_double_gt(q[3], 0);
  /* out of reach: clamped, flagged */
  double far[3] = {0, 0.05, -0.5};
  ck_assert_int_eq(sim_leg_ik(hip, far, R, 0.1, 0.1029, q), 1);
  ck_assert_double_lt(fabs(q[3]), 1e-9);
}
END_TEST

/* ---- walking pattern ---------------------------------------------------- */
START_TEST(walk_plan_alternates) {
  static sim_walk w;
  sim_walk_params p;
  sim_walk_default_params(&p);
  ck_assert_int_eq(sim_walk_init(&w, &p, 9.81), 0);
  sim_walk_out o;
  int last = -1, changes = 0;
  double maxlift = 0;
  for (int k = 0; k < 4000; k++) {
    sim_walk_step(&w, &o);
    if (o.support && o.support != last) {
      if (last > 0) changes++;
      last = o.support;
    }
    /* the stance foot stays on the floor */
    if (o.support == 1) ck_assert_double_eq_tol(o.ankle[0][2], p.sole_height, 1e-12);
    if (o.support == 2) ck_assert_double_eq_tol(o.ankle[1][2], p.sole_height, 1e-12);
    maxlift = fmax(maxlift, fmax(o.ankle[0][2], o.ankle[1][2]) - p.sole_height);
    /* the CoM stays near the ZMP reference */
    ck_assert_double_lt(fabs(o.com[1] - 0), 0.06);
  }
  ck_assert_int_ge(changes, 37);
  ck_assert_double_eq_tol(maxlift, p.step_height, 1e-4);
  /* 20 s at 0.07 m/s, walking from t = 0.5 s */
  ck_assert_double_eq_tol(o.com[0], 0.07 * 19.5, 0.05);
}
END_TEST

START_TEST(walk_stops_after_max_steps) {
  static sim_walk w;
  sim_walk_params p;
  sim_walk_default_params(&p);
  p.max_steps = 4;
  ck_assert_int_eq(sim_walk_init(&w, &p, 9.81), 0);
  sim_walk_out o;
  for (int k = 0; k < 1200; k++) sim_walk_step(&w, &o);
  ck_assert_double_eq_tol(o.ankle[0][0], o.ankle[1][0], 1e-12);
  ck_assert_double_eq_tol(o.ankle[0][0], 4 * p.speed * p.step_duration, 1e-12);
  ck_assert_int_eq(o.support, 0);
  ck_assert_double_eq_tol(o.com[0], o.ankle[0][0] + p.zmp_dx, 2e-3);
}
END_TEST

/* ---- sensors ------------------------------------------------------------ */
START_TEST(sensor_noise_std) {
  sim_sensor_cfg c;
  sim_sensor_ideal_cfg(&c);
  c.acc_noise = 0.15;
  c.gyro_noise = 0.0087;
  c.gyro_axes = 2;
  c.enc_noise = 0.002;
  c.fsr_noise = 0.5;
  static sim_sensors s;
  sim_sensors_init(&s, &c, 11, SIM_NJ);
  int n = 20000;
  double sa = 0, sg = 0, se = 0, sf = 0;
  double f0[3] = {0.3, -0.2, 9.81}, w0[3] = {0.1, -0.05, 0.2}, q0[SIM_NJ] = {0};
  double fs0[SIM_NFSR] = {10, 10, 10, 10, 12, 12, 12, 12};
  for (int i = 0; i < n; i++) {
    double a[3], g[3], e[SIM_NJ], f[SIM_NFSR];
    int v[3];
    sim_sensor_acc(&s, f0, a);
    sim_sensor_gyro(&s, w0, 0.005, g, v);
    sim_sensor_enc(&s, q0, e);
    sim_sensor_fsr(&s, fs0, f);
    ck_assert(v[0] && v[1] && !v[2]);
    ck_assert_double_eq(g[2], 0);
    for (int k = 0; k < 3; k++) sa += (a[k] - f0[k]) * (a[k] - f0[k]);
    for (int k = 0; k < 2; k++) sg += (g[k] - w0[k]) * (g[k] - w0[k]);
    for (int k = 0; k < SIM_NJ; k++) se += e[k] * e[k];
    for (int k = 0; k < SIM_NFSR; k++) sf += (f[k] - fs0[k]) * (f[k] - fs0[k]);
  }
  ck_assert_double_eq_tol(sqrt(sa / (3.0 * n)), 0.15, 0.015 * 0.2);
  ck_assert_double_eq_tol(sqrt(sg / (2.0 * n)), 0.0087, 0.0087 * 0.02);
  ck_assert_double_eq_tol(sqrt(se / ((double)SIM_NJ * n)), 0.002, 0.002 * 0.02);
  ck_assert_double_eq_tol(sqrt(sf / ((double)SIM_NFSR * n)), 0.5, 0.5 * 0.02);
}
END_TEST

START_TEST(sensor_quantise_saturate_bias) {
  sim_sensor_cfg c;
  sim_sensor_default_cfg(&c);
  c.acc_noise = 0;
  c.acc_bias = 0;
  c.gyro_noise = c.gyro_bias = c.gyro_bias_walk = 0;
  static sim_sensors s;
  sim_sensors_init(&s, &c, 5, SIM_NJ);
  double f[3] = {0.1234, -30, 9.81}, a[3];
  sim_sensor_acc(&s, f, a);
  ck_assert_double_eq_tol(a[1], -c.acc_range / c.acc_quant * c.acc_quant, 0.5 * c.acc_quant);
  for (int k = 0; k < 3; k++) {
    double r = a[k] / c.acc_quant;
    ck_assert_double_lt(fabs(r - nearbyint(r)), 1e-9);
  }
  ck_assert_double_le(fabs(a[0] - f[0]), 0.5 * c.acc_quant + 1e-12);
  double q[SIM_NJ], e[SIM_NJ];
  for (int i = 0; i < SIM_NJ; i++) q[i] = 0.3 + 0.01 * i;
  sim_sensor_enc(&s, q, e);
  for (int i = 0; i < SIM_NJ; i++) {
    ck_assert_double_le(fabs(e[i] - q[i]), 0.5 * 2 * M_PI / 4096 + 1e-12);
    double r = e[i] / (2 * M_PI / 4096);
    ck_assert_double_lt(fabs(r - nearbyint(r)), 1e-9);
  }
  /* encoder offsets: constant, seeded, std as configured */
  sim_sensor_cfg c2;
  sim_sensor_ideal_cfg(&c2);
  c2.enc_offset = 0.01;
  double so = 0;
  int n = 0;
  for (unsigned seed = 1; seed <= 200; seed++) {
    sim_sensors_init(&s, &c2, seed, SIM_NJ);
    for (int i = 0; i < SIM_NJ; i++, n++) so += s.enc_offset[i] * s.enc_offset[i];
  }
  ck_assert_double_eq_tol(sqrt(so / n), 0.01, 0.001);
  /* gyro bias random walk grows like sqrt(t) */
  sim_sensor_cfg c3;
  sim_sensor_ideal_cfg(&c3);
  c3.gyro_bias_walk = 0.001;
  double sb = 0;
  for (unsigned seed = 1; seed <= 200; seed++) {
    sim_sensors_init(&s, &c3, seed, SIM_NJ);
    double w[3] = {0}, g[3];
    int v[3];
    for (int k = 0; k < 2000; k++) /* 10 s */
      sim_sensor_gyro(&s, w, 0.005, g, v);
    sb += s.gyro_bias[0] * s.gyro_bias[0];
  }
  ck_assert_double_eq_tol(sqrt(sb / 200), 0.001 * sqrt(10.0), 0.001 * sqrt(10.0) * 0.15);
}
END_TEST

START_TEST(sensor_fsr_nonnegative_saturation) {
  sim_sensor_cfg c;
  sim_sensor_ideal_cfg(&c);
  c.fsr_noise = 1.0;
  c.fsr_max = 25;
  static sim_sensors s;
  sim_sensors_init(&s, &c, 9, SIM_NJ);
  double f0[SIM_NFSR] = {0, 0, 0, 0, 50, 50, 1, 1}, f[SIM_NFSR];
  for (int i = 0; i < 1000; i++) {
    sim_sensor_fsr(&s, f0, f);
    for (int k = 0; k < SIM_NFSR; k++) {
      ck_assert_double_ge(f[k], 0);
      ck_assert_double_le(f[k], 25);
    }
  }
}
END_TEST

/* ---- robot conventions, FSR split on the standing model ----------------- */
START_TEST(robot_fsr_split_standing) {
  static sim_robot r;
  mjData *d;
  mjModel *m = st_load_nao_robot(&r, &d);
  static sim_walk w;
  sim_walk_params p;
  sim_walk_default_params(&p);
  p.walk = 0;
  ck_assert_int_eq(sim_walk_init(&w, &p, 9.81), 0);
  sim_walk_out o;
  sim_walk_step(&w, &o);
  double q[SIM_NJ], torso[3];
  ck_assert_int_eq(sim_robot_pose(&r, &o, q, torso), 0);
  sim_robot_set_state(&r, d, q, torso);
  mj_forward(m, d);
  /* the CoM correction puts the whole-body CoM on the reference */
  for (int i = 0; i < 3; i++)
    ck_assert_double_lt(fabs(d->subtree_com[3 * r.torso + i] - o.com[i]), 1e-6);
  /* soles on the floor */
  for (int s = 0; s < 2; s++) ck_assert_double_lt(fabs(d->site_xpos[3 * r.sole_site[s] + 2]), 1e-9);
  for (int i = 0; i < SIM_NJ; i++) d->ctrl[i] = q[i];
  for (int i = 0; i < 1000; i++) mj_step(m, d);
  mj_forward(m, d);
  double fsr[SIM_NFSR], ff[2];
  int nc[2];
  sim_robot_fsr(&r, d, fsr, ff, nc);
  double tot = 0;
  for (int k = 0; k < SIM_NFSR; k++) {
    ck_assert_double_ge(fsr[k], 0);
    tot += fsr[k];
  }
  ck_assert_int_ge(nc[0], 3);
  ck_assert_int_ge(nc[1], 3);
  ck_assert_double_eq_tol(tot, ff[0] + ff[1], 1e-9);
  /* standing still: the feet carry the weight */
  double weight = mj_getTotalmass(m) * 9.81;
  ck_assert_double_eq_tol(tot, weight, 0.02 * weight);
  /* and every FSR sees some of it (no four-corner trap) */
  for (int k = 0; k < SIM_NFSR; k++) ck_assert_double_gt(fsr[k], 1.0);
  for (int i = 0; i < mjNWARNING; i++) ck_assert_int_eq(d->warning[i].number, 0);
  sim_robot_free(&r);
  mj_deleteData(d);
  mj_deleteModel(m);
}
END_TEST

START_TEST(truth_velocity_matches_finite_difference) {
  /* mj_objectVelocity(mjOBJ_BODY, world) = CoM velocity and angular velocity */
  mjModel *m = st_load_nao();
  mjData *d = mj_makeData(m);
  sim_rng rng;
  sim_rng_seed(&rng, 1, 0);
  for (int i = 0; i < m->nv; i++) d->qvel[i] = sim_rng_gauss(&rng);
  d->qpos[2] = 1.0;
  m->opt.gravity[2] = 0;
  m->opt.disableflags |= mjDSBL_CONTACT;
  mj_forward(m, d);
  int nb = m->nbody;
  double *p0 = malloc(sizeof(double) * 3 * nb), *q0 = malloc(sizeof(double) * 4 * nb);
  double *v = malloc(sizeof(double) * 6 * nb), com0[3], comv[3];
  mj_subtreeVel(m, d);
  int torso = mj_name2id(m, mjOBJ_BODY, "torso");
  mju_copy3(com0, d->subtree_com + 3 * torso);
  mju_copy3(comv, d->subtree_linvel + 3 * torso);
  for (int b = 1; b < nb; b++) {
    mju_copy3(p0 + 3 * b, d->xipos + 3 * b);
    mju_copy4(q0 + 4 * b, d->xquat + 4 * b);
    mj_objectVelocity(m, d, mjOBJ_BODY, b, v + 6 * b, 0);
  }
  /* position-level finite difference: integrate qpos by qvel * h */
  double h = 1e-7;
  mj_integratePos(m, d->qpos, d->qvel, h);
  mj_kinematics(m, d);
  mj_comPos(m, d);
  for (int b = 1; b < nb; b++) {
    for (int i = 0; i < 3; i++)
      ck_assert_double_lt(fabs((d->xipos[3 * b + i] - p0[3 * b + i]) / h - v[6 * b + 3 + i]), 1e-4);
    /* world angular velocity: q1 = exp(w h) q0 -> w = 2 vec(q1 q0*) / h */
    double q0c[4], dq[4], w[3];
    mju_negQuat(q0c, q0 + 4 * b);
    mju_mulQuat(dq, d->xquat + 4 * b, q0c);
    for (int i = 0; i < 3; i++) {
      w[i] = 2 * dq[i + 1] / h;
      ck_assert_double_lt(fabs(w[i] - v[6 * b + i]), 1e-4);
    }
  }
  for (int i = 0; i < 3; i++)
    ck_assert_double_lt(fabs((d->subtree_com[3 * torso + i] - com0[i]) / h - comv[i]), 1e-4);
  free(p0);
  free(q0);
  free(v);
  mj_deleteData(d);
  mj_deleteModel(m);
}
END_TEST

/* the accelerometer reads the acceleration of the simulated motion: the
 * change of the IMU site's velocity over the physics step that follows, and
 * gravity, in the site's axes. MuJoCo's own sensor does not (it takes
 * mj_forward's qacc, the Euler step integrates the joints' damping
 * implicitly): the state here (random joint rates, servos off their
 * setpoints, in the air) tells the two apart. */
START_TEST(accelerometer_matches_the_motion) {
  static sim_robot r;
  mjData *d;
  mjModel *m = st_load_nao_robot(&r, &d);
  sim_rng rng;
  sim_rng_seed(&rng, 2, 0);
  d->qpos[2] = 1.0;
  for (int i = 0; i < m->nv; i++) d->qvel[i] = 0.5 * sim_rng_gauss(&rng);
  for (int i = 0; i < SIM_NJ; i++) d->ctrl[i] = d->qpos[r.act_qadr[i]] + 0.05 * sim_rng_gauss(&rng);
  mj_forward(m, d);
  double f[3], v0[6], v1[6], R[9], fs[3], e_new = 0, e_mj = 0;
  sim_robot_acc(&r, d, f);
  mju_copy3(fs, d->sensordata + r.acc_adr);
  mju_copy(R, d->site_xmat + 9 * r.imu_site, 9);
  mj_objectVelocity(m, d, mjOBJ_SITE, r.imu_site, v0, 0);
  mj_step(m, d);
  mj_forward(m, d);
  mj_objectVelocity(m, d, mjOBJ_SITE, r.imu_site, v1, 0);
  double a[3], ab[3];
  for (int i = 0; i < 3; i++) a[i] = (v1[3 + i] - v0[3 + i]) / m->opt.timestep - m->opt.gravity[i];
  mju_mulMatTVec(ab, R, a, 3, 3);
  for (int i = 0; i < 3; i++) {
    e_new += (f[i] - ab[i]) * (f[i] - ab[i]);
    e_mj += (fs[i] - ab[i]) * (fs[i] - ab[i]);
  }
  e_new = sqrt(e_new);
  e_mj = sqrt(e_mj);
  /* measured: 0.014 against MuJoCo's 0.87 (m/s^2; |f| is 31 m/s^2 here) */
  ck_assert_msg(e_new < 0.05, "reading off the motion by %g m/s^2", e_new);
  ck_assert_msg(e_mj > 10 * e_new, "MuJoCo's sensor off by %g, ours by %g", e_mj, e_new);
  sim_robot_free(&r);
  mj_deleteData(d);
  mj_deleteModel(m);
}
END_TEST

/* ---- LCM round trip through memq:// -------------------------------------- */
static int got;
static qmb_sensor_t *rx_sensor;
static qmb_truth_t *rx_truth;
static qmb_meta_t *rx_meta;
static qmb_estimate_t *rx_est;

static void h_sensor(const lcm_recv_buf_t *rb, const char *ch, const qmb_sensor_t *m, void *u) {
  (void)rb;
  (void)ch;
  (void)u;
  rx_sensor = qmb_sensor_t_copy(m);
  got++;
}
static void h_truth(const lcm_recv_buf_t *rb, const char *ch, const qmb_truth_t *m, void *u) {
  (void)rb;
  (void)ch;
  (void)u;
  rx_truth = qmb_truth_t_copy(m);
  got++;
}
static void h_meta(const lcm_recv_buf_t *rb, const char *ch, const qmb_meta_t *m, void *u) {
  (void)rb;
  (void)ch;
  (void)u;
  rx_meta = qmb_meta_t_copy(m);
  got++;
}
static void h_est(const lcm_recv_buf_t *rb, const char *ch, const qmb_estimate_t *m, void *u) {
  (void)rb;
  (void)ch;
  (void)u;
  rx_est = qmb_estimate_t_copy(m);
  got++;
}

static double **rows(double *flat, int n, int w) {
  double **r = malloc(sizeof(double *) * (size_t)n);
  for (int i = 0; i < n; i++) r[i] = flat + (size_t)w * (size_t)i;
  return r;
}

/* the values the round trip sends (the messages point into them) */
enum { NB = 3 };
static double rt_enc[3] = {0.1, -0.2, 0.3}, rt_fsr[2] = {1.5, 2.5};
static int8_t rt_ev[3] = {1, 0, 1};
static double rt_pos[NB * 3], rt_quat[NB * 4], rt_vel[NB * 3], rt_av[NB * 3], rt_fp[NB * 3],
    rt_cov[NB * 12];
static char *rt_bn[NB] = {"torso", "a", "b"};

static void rt_values(void) {
  for (int i = 0; i < NB * 3; i++) {
    rt_pos[i] = i + 0.5;
    rt_vel[i] = -i;
    rt_av[i] = 0.1 * i;
    rt_fp[i] = 2 * i;
  }
  for (int i = 0; i < NB * 4; i++) rt_quat[i] = 0.25 * i;
  for (int i = 0; i < NB * 12; i++) rt_cov[i] = 1e-3 * i;
}

static void rt_send_sensor(lcm_t *lcm, qmb_sensor_t *s) {
  *s = (qmb_sensor_t){.utime = 12345,
                      .seq = 7,
                      .dt = 0.005,
                      .acc_valid = 1,
                      .acc = {0.1, 0.2, 9.81},
                      .gyro_valid = {1, 1, 0},
                      .gyro = {0.01, -0.02, 0},
                      .nenc = 3,
                      .enc = rt_enc,
                      .enc_valid = rt_ev,
                      .nfsr = 2,
                      .fsr = rt_fsr};
  ck_assert_int_eq(qmb_sensor_t_publish(lcm, "QMB_SENSOR", s), 0);
}

static void rt_send_truth(lcm_t *lcm, qmb_truth_t *t) {
  static int8_t con[2] = {1, 0};
  static double cf[2] = {50.0, 0.0};
  *t = (qmb_truth_t){.utime = 5,
                     .seq = 1,
                     .nbody = NB,
                     .pos = rows(rt_pos, NB, 3),
                     .quat = rows(rt_quat, NB, 4),
                     .vel = rows(rt_vel, NB, 3),
                     .angvel = rows(rt_av, NB, 3),
                     .frame_pos = rows(rt_fp, NB, 3),
                     .com = {1, 2, 3},
                     .com_vel = {4, 5, 6},
                     .ncontact = 2,
                     .contact = con,
                     .contact_force = cf};
  ck_assert_int_eq(qmb_truth_t_publish(lcm, "QMB_TRUTH", t), 0);
}

static void rt_send_meta(lcm_t *lcm) {
  char *en[2] = {"HeadYaw", "HeadPitch"}, *fn[1] = {"fsr_l_fl"};
  qmb_meta_t mt = {.utime = 9,
                   .model = "nao.xml",
                   .scenario = "walk",
                   .seed = 42,
                   .dt = 0.005,
                   .duration = 20,
                   .nenc = 2,
                   .enc_name = en,
                   .nfsr = 1,
                   .fsr_name = fn,
                   .nbody = NB,
                   .body_name = rt_bn,
                   .options = "seed=42"};
  ck_assert_int_eq(qmb_meta_t_publish(lcm, "QMB_META", &mt), 0);
}

static void rt_send_estimate(lcm_t *lcm, qmb_estimate_t *e) {
  *e = (qmb_estimate_t){.utime = 5,
                        .seq = 1,
                        .filter = "qmb",
                        .nbody = NB,
                        .body_name = rt_bn,
                        .pos = rows(rt_pos, NB, 3),
                        .quat = rows(rt_quat, NB, 4),
                        .vel = rows(rt_vel, NB, 3),
                        .angvel = rows(rt_av, NB, 3),
                        .cov_diag = rows(rt_cov, NB, 12),
                        .com = {1, 1, 1},
                        .com_vel = {2, 2, 2},
                        .res_pos_before = 0.1,
                        .res_pos_after = 0.01,
                        .res_vel_before = 0.2,
                        .res_vel_after = 0.02,
                        .iter = 3,
                        .status = -2,
                        .faults = 5,
                        .compute_ns = 123456789};
  ck_assert_int_eq(qmb_estimate_t_publish(lcm, "QMB_ESTIMATE", e), 0);
}

static void rt_check_sensor(const qmb_sensor_t *s) {
  ck_assert_int_eq(rx_sensor->utime, 12345);
  ck_assert_int_eq(rx_sensor->seq, 7);
  ck_assert_double_eq(rx_sensor->dt, 0.005);
  ck_assert_int_eq(rx_sensor->acc_valid, 1);
  for (int i = 0; i < 3; i++) {
    ck_assert_double_eq(rx_sensor->acc[i], s->acc[i]);
    ck_assert_double_eq(rx_sensor->gyro[i], s->gyro[i]);
    ck_assert_int_eq(rx_sensor->gyro_valid[i], s->gyro_valid[i]);
    ck_assert_double_eq(rx_sensor->enc[i], rt_enc[i]);
    ck_assert_int_eq(rx_sensor->enc_valid[i], rt_ev[i]);
  }
  ck_assert_int_eq(rx_sensor->nfsr, 2);
  ck_assert_double_eq(rx_sensor->fsr[1], 2.5);
}

static void rt_check_truth(const qmb_truth_t *t) {
  ck_assert_int_eq(rx_truth->nbody, NB);
  for (int b = 0; b < NB; b++) {
    for (int i = 0; i < 3; i++) {
      ck_assert_double_eq(rx_truth->pos[b][i], rt_pos[3 * b + i]);
      ck_assert_double_eq(rx_truth->vel[b][i], rt_vel[3 * b + i]);
      ck_assert_double_eq(rx_truth->angvel[b][i], rt_av[3 * b + i]);
      ck_assert_double_eq(rx_truth->frame_pos[b][i], rt_fp[3 * b + i]);
    }
    for (int i = 0; i < 4; i++) ck_assert_double_eq(rx_truth->quat[b][i], rt_quat[4 * b + i]);
  }
  for (int i = 0; i < 3; i++) {
    ck_assert_double_eq(rx_truth->com[i], t->com[i]);
    ck_assert_double_eq(rx_truth->com_vel[i], t->com_vel[i]);
  }
  ck_assert_int_eq(rx_truth->ncontact, 2);
  ck_assert_int_eq(rx_truth->contact[0], 1);
  ck_assert_int_eq(rx_truth->contact[1], 0);
  ck_assert_double_eq(rx_truth->contact_force[0], 50.0);
}

static void rt_check_meta_estimate(void) {
  ck_assert_str_eq(rx_meta->model, "nao.xml");
  ck_assert_str_eq(rx_meta->scenario, "walk");
  ck_assert_int_eq(rx_meta->seed, 42);
  ck_assert_double_eq(rx_meta->dt, 0.005);
  ck_assert_double_eq(rx_meta->duration, 20);
  ck_assert_int_eq(rx_meta->nenc, 2);
  ck_assert_str_eq(rx_meta->enc_name[1], "HeadPitch");
  ck_assert_str_eq(rx_meta->fsr_name[0], "fsr_l_fl");
  ck_assert_str_eq(rx_meta->body_name[2], "b");
  ck_assert_str_eq(rx_meta->options, "seed=42");

  ck_assert_str_eq(rx_est->filter, "qmb");
  ck_assert_int_eq(rx_est->nbody, NB);
  ck_assert_str_eq(rx_est->body_name[0], "torso");
  for (int b = 0; b < NB; b++)
    for (int i = 0; i < 12; i++) ck_assert_double_eq(rx_est->cov_diag[b][i], rt_cov[12 * b + i]);
  ck_assert_double_eq(rx_est->quat[2][3], rt_quat[11]);
  ck_assert_double_eq(rx_est->res_vel_after, 0.02);
  ck_assert_int_eq(rx_est->iter, 3);
  ck_assert_int_eq(rx_est->status, -2);
  ck_assert_int_eq(rx_est->faults, 5);
  ck_assert_int_eq(rx_est->compute_ns, 123456789);
  ck_assert_double_eq(rx_est->com_vel[2], 2);
}

START_TEST(lcm_types_roundtrip_memq) {
  lcm_t *lcm = lcm_create("memq://");
  ck_assert_ptr_nonnull(lcm);
  qmb_sensor_t_subscribe(lcm, "QMB_SENSOR", h_sensor, NULL);
  qmb_truth_t_subscribe(lcm, "QMB_TRUTH", h_truth, NULL);
  qmb_meta_t_subscribe(lcm, "QMB_META", h_meta, NULL);
  qmb_estimate_t_subscribe(lcm, "QMB_ESTIMATE", h_est, NULL);
  rt_values();
  qmb_sensor_t s;
  qmb_truth_t t;
  qmb_estimate_t e;
  rt_send_sensor(lcm, &s);
  rt_send_truth(lcm, &t);
  rt_send_meta(lcm);
  rt_send_estimate(lcm, &e);

  for (int i = 0; i < 10 && got < 4; i++) lcm_handle_timeout(lcm, 100);
  ck_assert_int_eq(got, 4);
  rt_check_sensor(&s);
  rt_check_truth(&t);
  rt_check_meta_estimate();

  qmb_sensor_t_destroy(rx_sensor);
  qmb_truth_t_destroy(rx_truth);
  qmb_meta_t_destroy(rx_meta);
  qmb_estimate_t_destroy(rx_est);
  free(t.pos);
  free(t.quat);
  free(t.vel);
  free(t.angvel);
  free(t.frame_pos);
  free(e.pos);
  free(e.quat);
  free(e.vel);
  free(e.angvel);
  free(e.cov_diag);
  lcm_destroy(lcm);
}
END_TEST

int main(void) {
  st_fail_on_mujoco_warnings();
  const TTest *const tests[] = {rng_reproducible,
                                rng_gauss_moments,
                                preview_tracks_step,
                                preview_anticipates,
                                leg_ik_inverts_fk,
                                leg_ik_flat_foot,
                                walk_plan_alternates,
                                walk_stops_after_max_steps,
                                sensor_noise_std,
                                sensor_quantise_saturate_bias,
                                sensor_fsr_nonnegative_saturation,
                                robot_fsr_split_standing,
                                truth_velocity_matches_finite_difference,
                                accelerometer_matches_the_motion,
                                lcm_types_roundtrip_memq};
  return st_run_suite("sim_core", 20, tests, (int)(sizeof tests / sizeof tests[0]));
}
