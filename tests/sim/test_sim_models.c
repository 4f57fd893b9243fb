/* Unit tests of the realistic robot's building blocks: two-leg IK with the shared
 * HipYawPitch, gait variation, FSR and IMU error models, the servo with play, elasticity and
 * motor limits, sample timing and latency, slip statistics, the floor, the model mismatch. */
#include <check.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include <mujoco/mujoco.h>

#include "sim_floor.h"
#include "sim_mismatch.h"
#include "sim_robot.h"
#include "sim_sensors.h"
#include "sim_servo.h"
#include "sim_slip.h"
#include "sim_timing.h"
#include "sim_mujoco_test.h"
#include "sim_test_util.h"
#include "sim_walk.h"

/* ---- two legs, one HipYawPitch -------------------------------------------- */
START_TEST(legs_ik_shared_hip_yaw_pitch) {
  const double hip[2][3] = {{0, 0.05, -0.085}, {0, -0.05, -0.085}};
  const double th[2] = {0.1, 0.1}, tb[2] = {0.1029, 0.1029};
  /* a pose with HipYawPitch 0.15 rad: the feet it reaches are consistent by construction */
  double q[2][6] = {{0.15, 0.05, -0.4, 0.8, -0.42, -0.03}, {0.15, -0.04, -0.5, 0.9, -0.38, 0.02}};
  double ank[2][3], R[2][9];
  for (int s = 0; s < 2; s++) sim_leg_fk6(hip[s], s, q[s], th[s], tb[s], ank[s], R[s]);
  double qs[2][6], res;
  sim_legs_ik(hip, (const double(*)[3])ank, (const double(*)[9])R, th, tb, NULL, qs, &res);
  ck_assert_double_lt(res, 1e-9);
  for (int s = 0; s < 2; s++)
    for (int k = 0; k < 6; k++) ck_assert_double_eq_tol(qs[s][k], q[s][k], 1e-6);
  /* warm start from a nearby solution converges to the same */
  double guess[2][6];
  memcpy(guess, q, sizeof guess);
  guess[0][0] += 0.01;
  guess[1][3] -= 0.01;
  sim_legs_ik(hip, (const double(*)[3])ank, (const double(*)[9])R, th, tb,
              (const double(*)[6])guess, qs, &res);
  ck_assert_double_lt(res, 1e-9);
  ck_assert_double_eq_tol(qs[0][0], 0.15, 1e-6);
  /* HipYawPitch = 0 agrees with the analytic IK */
  double q0[6] = {0, 0.05, -0.4, 0.8, -0.42, -0.03}, a[3], Rf[9], fa[3], fR[9];
  sim_leg_fk6(hip[0], 0, q0, th[0], tb[0], a, Rf);
  sim_leg_fk(hip[0], q0, th[0], tb[0], fa, fR);
  for (int i = 0; i < 3; i++) ck_assert_double_eq_tol(a[i], fa[i], 1e-15);
  /* the left HipYawPitch turns the left foot by -a/sqrt2 (yaw), the right one by +a/sqrt2 */
  double qy[6] = {0.1, 0, 0, 0, 0, 0}, ay[3], Ry[9];
  sim_leg_fk6(hip[0], 0, qy, th[0], tb[0], ay, Ry);
  ck_assert_double_eq_tol(atan2(Ry[3], Ry[0]), -0.1 / sqrt(2), 3e-3);
  sim_leg_fk6(hip[1], 1, qy, th[1], tb[1], ay, Ry);
  ck_assert_double_eq_tol(atan2(Ry[3], Ry[0]), 0.1 / sqrt(2), 3e-3);
}
END_TEST

/* ---- gait variation ---------------------------------------------------------- */
START_TEST(gait_variation_keeps_the_mean) {
  static sim_walk a, b, c;
  sim_walk_params p;
  sim_walk_default_params(&p);
  ck_assert_int_eq(sim_walk_init(&c, &p, 9.81), 0); /* no variation */
  p.var_length = 0.1;
  p.var_time = 0.05;
  p.var_lateral = 0.003;
  p.var_yaw = 0.0175;
  p.var_turn = 0.1;
  p.seed = 1;
  ck_assert_int_eq(sim_walk_init(&a, &p, 9.81), 0);
  p.seed = 2;
  ck_assert_int_eq(sim_walk_init(&b, &p, 9.81), 0);
  double len = p.speed * p.step_duration, dmax = 0;
  for (int i = 1; i <= 40; i++) {
    ck_assert_double_eq(c.step[i].x, i * len);
    ck_assert_double_eq(fabs(c.step[i].y), p.foot_y);
    ck_assert_double_eq(c.step[i].yaw, 0);
    dmax = fmax(dmax, hypot(a.step[i].x - b.step[i].x, a.step[i].y - b.step[i].y));
    /* boundaries jittered around the grid, never accumulating */
    ck_assert_double_le(fabs(a.t_end[i] - (p.t_start + i * p.step_duration)),
                        p.var_time * p.step_duration + 1e-12);
    ck_assert_double_gt(a.t_end[i] - a.t_end[i - 1], 0.5 * p.step_duration);
  }
  ck_assert_double_gt(dmax, 0.003);
  ck_assert_double_le(fabs(a.turn), p.var_turn);
  ck_assert_double_ne(a.turn, b.turn);
  /* along the arc, step 40 is where 40 nominal steps lead (to a step length's tenth) */
  double s40 = fabs(a.turn) > 0 ? 2 * sin(0.5 * a.turn * 40 * len) / a.turn : 40 * len;
  /* the path point under the footprint: the lateral offset taken off along its yaw */
  const sim_footprint *f = &a.step[40];
  double lat = p.foot_y; /* step 40 lands the left foot */
  double mid = hypot(f->x + sin(f->yaw) * lat, f->y - cos(f->yaw) * lat);
  ck_assert_double_eq_tol(mid, s40, 0.1 * len + 0.004);
  /* the torso faces the mean of the feet */
  sim_walk_out o;
  for (int k = 0; k < 2000; k++) {
    sim_walk_step(&a, &o);
    ck_assert_double_eq_tol(o.torso_yaw, 0.5 * (o.foot_yaw[0] + o.foot_yaw[1]), 1e-15);
  }
}
END_TEST

/* ---- sensor error models -------------------------------------------------------- */
START_TEST(fsr_offset_gain_clip) {
  sim_sensor_cfg c;
  sim_sensor_ideal_cfg(&c);
  c.fsr_offset = 1.5;
  c.fsr_gain = 0.25;
  c.fsr_max = 25;
  c.fsr_clip = 0;
  static sim_sensors s;
  double so = 0;
  int n = 0;
  for (unsigned seed = 1; seed <= 300; seed++) {
    sim_sensors_init(&s, &c, seed, SIM_NJ);
    for (int k = 0; k < SIM_NFSR; k++, n++) {
      so += s.fsr_offset[k] * s.fsr_offset[k];
      ck_assert_double_le(fabs(s.fsr_gain[k] - 1), 0.25);
    }
  }
  ck_assert_double_eq_tol(sqrt(so / n), 1.5, 0.1);
  sim_sensors_init(&s, &c, 7, SIM_NJ);
  double f[SIM_NFSR] = {0, 0, 0, 0, 10, 10, 40, 40}, r[SIM_NFSR];
  sim_sensor_fsr(&s, f, r);
  for (int k = 0; k < SIM_NFSR; k++) {
    double want = s.fsr_gain[k] * f[k] + s.fsr_offset[k];
    ck_assert_double_eq_tol(r[k], want > 25 ? 25 : want, 1e-12); /* negatives stay */
  }
  c.fsr_clip = 1;
  sim_sensors_init(&s, &c, 7, SIM_NJ);
  sim_sensor_fsr(&s, f, r);
  for (int k = 0; k < SIM_NFSR; k++) ck_assert_double_ge(r[k], 0);
}
END_TEST

START_TEST(imu_scale_and_misalignment) {
  sim_sensor_cfg c;
  sim_sensor_ideal_cfg(&c);
  c.acc_scale = 0.01;
  c.gyro_scale = 0.05;
  c.imu_misalign = 1.0 * M_PI / 180;
  static sim_sensors s;
  sim_sensors_init(&s, &c, 3, SIM_NJ);
  const double *R = s.imu_rot;
  /* a rotation (orthonormal) by exactly the configured angle */
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) {
      double d = R[i] * R[j] + R[3 + i] * R[3 + j] + R[6 + i] * R[6 + j];
      ck_assert_double_eq_tol(d, i == j, 1e-12);
    }
  ck_assert_double_eq_tol(acos(0.5 * (R[0] + R[4] + R[8] - 1)), c.imu_misalign, 1e-9);
  for (int i = 0; i < 3; i++) {
    ck_assert_double_le(fabs(s.acc_gain[i] - 1), 0.01);
    ck_assert_double_le(fabs(s.gyro_gain[i] - 1), 0.05);
  }
  /* gravity read in the rotated, scaled axes: R' g, times the gains */
  double g[3] = {0, 0, 9.81}, a[3];
  sim_sensor_acc(&s, g, a);
  for (int i = 0; i < 3; i++) ck_assert_double_eq_tol(a[i], s.acc_gain[i] * R[6 + i] * 9.81, 1e-12);
  /* a rate about the missing z axis leaks into x and y */
  double w[3] = {0, 0, 1}, o[3];
  int v[3];
  c.gyro_axes = 2;
  sim_sensors_init(&s, &c, 3, SIM_NJ);
  sim_sensor_gyro(&s, w, 0.005, o, v);
  for (int i = 0; i < 2; i++) ck_assert_double_eq_tol(o[i], s.gyro_gain[i] * R[6 + i], 1e-12);
  ck_assert_double_gt(hypot(o[0], o[1]), 0);
  ck_assert_double_eq(o[2], 0);
}
END_TEST

/* ---- servo: play, elasticity, motor limits ------------------------------------------ */
START_TEST(servo_play_elasticity_limits) {
  static sim_robot r;
  mjData *d;
  mjModel *m = st_load_nao_robot(&r, &d);
  sim_servo_cfg c = {1, 0.5 * M_PI / 180, 0.1 * M_PI / 180, 0.1, 3000, 1, 0};
  static sim_servo s;
  ck_assert_int_eq(sim_servo_init(&s, &c, m, &r, NULL), 0);
  ck_assert_double_eq(m->actuator_gainprm[0], 1); /* torque motors now */
  ck_assert_double_eq(m->actuator_biasprm[1], 0);
  double sp[SIM_NJ];
  for (int i = 0; i < SIM_NJ; i++) { /* mid-range, where no setpoint is clamped */
    d->qpos[r.act_qadr[i]] = 0.5 * (s.umin[i] + s.umax[i]);
    sp[i] = d->qpos[r.act_qadr[i]] + 0.004;
  }
  sim_servo_apply(&s, m, d, &r, sp);
  for (int i = 0; i < SIM_NJ; i++) {
    double t = d->ctrl[i], b = s.play[i];
    double defl = b * tanh(t / 0.1) + t / 3000;
    ck_assert_double_eq_tol(s.defl[i], defl, 1e-12);
    /* tau = kp (setpoint - q - deflection) */
    ck_assert_double_eq_tol(t, s.kp[i] * (0.004 - defl), 1e-9);
    ck_assert_double_gt(t, 0);
  }
  ck_assert_double_eq(s.play[10], c.hip_play);   /* LHipYawPitch */
  ck_assert_double_eq(s.play[13], c.joint_play); /* LKneePitch */
  /* a joint moving at the motor's no-load speed gets no torque forward, stall torque back */
  int k = 13, dof = r.act_vadr[k];
  for (int i = 0; i < SIM_NJ; i++) sp[i] = d->qpos[r.act_qadr[i]] + 1.0;
  d->qvel[dof] = s.noload[k];
  sim_servo_apply(&s, m, d, &r, sp);
  ck_assert_double_le(d->ctrl[k], 1e-12);
  for (int i = 0; i < SIM_NJ; i++) sp[i] = d->qpos[r.act_qadr[i]] - 1.0;
  sim_servo_apply(&s, m, d, &r, sp);
  ck_assert_double_eq_tol(d->ctrl[k], -s.stall[k], 1e-12);
  ck_assert_int_gt(s.saturated, 0);
  double st, nl;
  sim_servo_motor(13, &st, &nl); /* KneePitch: motor 1, ratio B */
  ck_assert_double_eq(st, 7.78);
  ck_assert_double_eq(nl, 6.40239);
  sim_robot_free(&r);
  mj_deleteData(d);
  mj_deleteModel(m);
}
END_TEST

/* ---- timing: jitter, drops, latency ---------------------------------------------------- */
START_TEST(timing_jitter_drops_delay) {
  static sim_timing t;
  sim_timing_cfg c = {0, 0, 0, 0, 0, 1};
  sim_timing_init(&t, &c, 1, 5);
  for (long k = 0; k < 100; k++) {
    ck_assert_int_eq(sim_timing_instant(&t, k), 5 * k);
    ck_assert_int_eq(sim_timing_dropped(&t, k), 0);
  }
  c.jitter = 1;
  sim_timing_init(&t, &c, 1, 5);
  long last = -1, lo = 1000, hi = 0;
  for (long k = 0; k < 20000; k++) {
    long at = sim_timing_instant(&t, k);
    ck_assert_int_ge(at, 5 * k);
    /* late by at most 4 dt, or one physics step after the sample before */
    ck_assert(at <= 5 * k + 20 || at == last + 1);
    if (k) {
      lo = at - last < lo ? at - last : lo;
      hi = at - last > hi ? at - last : hi;
    }
    last = at;
  }
  ck_assert_int_eq(lo, 1);  /* 0.2 dt */
  ck_assert_int_eq(hi, 25); /* 5 dt */
  /* drops in bursts of 21 */
  c.jitter = 0;
  c.drop = 0.01;
  c.burst = 21;
  sim_timing_init(&t, &c, 2, 5);
  int run = 0, bursts = 0;
  for (long k = 0; k < 100000; k++) {
    int dr = sim_timing_dropped(&t, k);
    if (dr) run++;
    if (!dr && run) {
      ck_assert_int_eq(run % 21, 0);
      bursts++;
      run = 0;
    }
  }
  ck_assert_int_gt(bursts, 200);
  /* each group its own delay */
  c.drop = 0;
  c.delay_imu = 1;
  c.delay_enc = 2;
  c.delay_fsr = 3;
  sim_timing_init(&t, &c, 3, 5);
  for (long k = 0; k < 50; k++) {
    sim_reading now, out;
    memset(&now, 0, sizeof now);
    now.acc[0] = now.gyro[1] = (double)k;
    now.enc[5] = (double)k;
    now.fsr[7] = (double)k;
    sim_timing_delay(&t, k, &now, &out);
    ck_assert_double_eq(out.acc[0], k < 1 ? 0 : k - 1);
    ck_assert_double_eq(out.gyro[1], k < 1 ? 0 : k - 1);
    ck_assert_double_eq(out.enc[5], k < 2 ? 0 : k - 2);
    ck_assert_double_eq(out.fsr[7], k < 3 ? 0 : k - 3);
  }
}
END_TEST

/* ---- slip statistics ------------------------------------------------------------------- */
START_TEST(slip_per_stance) {
  sim_slip s;
  sim_slip_init(&s, 10);
  double f[2], p[2][3] = {{0}}, y[2] = {0, 0};
  for (int k = 0; k < 300; k++) {
    int loaded = k >= 50 && k < 150; /* left foot: one stance that slides 3 mm and turns */
    f[0] = loaded ? 40 : 0;
    f[1] = k < 200 ? 20 : 5; /* right foot: one still stance */
    if (loaded) {
      p[0][0] = 0.00003 * (k - 50);
      y[0] = 0.0002 * (k - 50);
    }
    sim_slip_update(&s, f, (const double(*)[3])p, y);
  }
  sim_slip_finish(&s);
  ck_assert_int_eq(s.n, 2);
  ck_assert_double_eq_tol(s.max_d, 0.00003 * 99, 1e-12);
  ck_assert_double_eq_tol(s.max_yaw, 0.0002 * 99, 1e-12);
  ck_assert_double_eq_tol(s.sum_d, 0.00003 * 99, 1e-12);
}
END_TEST

/* ---- the floor ---------------------------------------------------------------------------- */
START_TEST(floor_plane_and_tiles) {
  sim_floor_cfg c;
  memset(&c, 0, sizeof c);
  c.contact = 1;
  c.friction = 0.6;
  c.timeconst = 0.05;
  c.dampratio = 1;
  c.height = 0.02;
  c.slope = 2 * M_PI / 180;
  c.azimuth = 0;
  c.rough_len = 0.2;
  double lo[2] = {0, -0.05}, hi[2] = {1, 0.05};
  char err[512];
  mjModel *m = sim_floor_load(QMB_TEST_NAO_XML, &c, lo, hi, 1, err, sizeof err);
  ck_assert_msg(m != NULL, "%s", err);
  sim_floor f;
  ck_assert_int_eq(sim_floor_apply(&f, m, &c, err, sizeof err), 0);
  ck_assert_int_eq(f.tiles, -1);
  mjData *d = mj_makeData(m);
  mj_kinematics(m, d);
  /* a plane through (0, 0, 0.02) rising 2 degrees along +x */
  ck_assert_double_eq_tol(sim_floor_height(&f, m, d, 0, 0.3), 0.02, 1e-12);
  ck_assert_double_eq_tol(sim_floor_height(&f, m, d, 1, 0), 0.02 + tan(c.slope), 1e-9);
  ck_assert_double_eq(m->geom_friction[3 * f.feet[0]], 0.6);
  ck_assert_int_eq(m->geom_condim[f.feet[0]], 3);
  ck_assert_double_eq(m->geom_solref[mjNREF * f.plane], 0.05);
  mj_deleteData(d);
  mj_deleteModel(m);
  /* tiles of 0.2 m at heights in +- 4 mm, level */
  c.slope = 0;
  c.rough = 0.004;
  m = sim_floor_load(QMB_TEST_NAO_XML, &c, lo, hi, 1, err, sizeof err);
  ck_assert_msg(m != NULL, "%s", err);
  ck_assert_int_eq(sim_floor_apply(&f, m, &c, err, sizeof err), 0);
  ck_assert_int_ge(f.tiles, 0);
  ck_assert_int_eq(m->geom_contype[f.plane], 0);
  d = mj_makeData(m);
  mj_kinematics(m, d);
  double hmin = 1, hmax = -1;
  for (double x = -0.9; x < 1.9; x += 0.2)
    for (double y = -1; y < 1; y += 0.2) {
      double h = sim_floor_height(&f, m, d, x + 0.013, y + 0.017) - 0.02;
      ck_assert_double_le(fabs(h), 0.004 + 1e-9);
      hmin = fmin(hmin, h);
      hmax = fmax(hmax, h);
    }
  ck_assert_double_gt(hmax - hmin, 0.004);
  for (int g = 0; g < m->ngeom; g++)
    if (sim_floor_is_floor(&f, m, g)) ck_assert_double_eq(m->geom_friction[3 * g], 0.6);
  mj_deleteData(d);
  mj_deleteModel(m);
}
END_TEST

/* ---- model mismatch ------------------------------------------------------------------------ */
START_TEST(mismatch_within_bounds) {
  mjModel *m = st_load_nao(), *n = st_load_nao();
  mjData *d = mj_makeData(m);
  sim_mismatch_cfg c = {0.1, 0.015, 0.003};
  int torso = mj_name2id(m, mjOBJ_BODY, "torso");
  sim_mismatch_apply(m, d, &c, 5, torso);
  double dm = 0, dl = 0, dc = 0;
  for (int b = 1; b < m->nbody; b++) {
    dm = fmax(dm, fabs(m->body_mass[b] / n->body_mass[b] - 1));
    for (int i = 0; i < 3; i++) {
      dc = fmax(dc, fabs(m->body_ipos[3 * b + i] - n->body_ipos[3 * b + i]));
      if (n->body_pos[3 * b + i] != 0)
        dl = fmax(dl, fabs(m->body_pos[3 * b + i] / n->body_pos[3 * b + i] - 1));
    }
  }
  ck_assert_double_le(dm, 0.1);
  ck_assert_double_gt(dm, 0.03);
  ck_assert_double_le(dl, 0.015 + 1e-12);
  ck_assert_double_gt(dl, 0.003);
  ck_assert_double_le(dc, 0.003);
  ck_assert_double_gt(dc, 0.001);
  /* the CoM moves in the simulation, not only in the table */
  mj_kinematics(m, d);
  mj_comPos(m, d);
  mjData *dn = mj_makeData(n);
  mj_kinematics(n, dn);
  ck_assert_double_gt(fabs(d->xipos[3 * torso] - dn->xipos[3 * torso]) +
                          fabs(d->xipos[3 * torso + 1] - dn->xipos[3 * torso + 1]),
                      1e-5);
  mj_deleteData(dn);
  mj_deleteData(d);
  mj_deleteModel(m);
  mj_deleteModel(n);
}
END_TEST

int main(void) {
  st_fail_on_mujoco_warnings();
  const TTest *const tests[] = {legs_ik_shared_hip_yaw_pitch,
                                gait_variation_keeps_the_mean,
                                fsr_offset_gain_clip,
                                imu_scale_and_misalignment,
                                servo_play_elasticity_limits,
                                timing_jitter_drops_delay,
                                slip_per_stance,
                                floor_plane_and_tiles,
                                mismatch_within_bounds};
  return st_run_suite("sim_models", 30, tests, (int)(sizeof tests / sizeof tests[0]));
}
