/* qmb-sim --csv: the CSV sensor log (layout v1) holds exactly the published samples, with
 * their real time stamps, and the truth of the same instants; time jitter and lost samples
 * show in it as they do on LCM. argv[1] = path of qmb-sim. */
#define _DEFAULT_SOURCE
#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "sim_test_util.h"

static const char *sim_exe;

static const char *const truth_cols[] = {
    "truth_px",    "truth_py",       "truth_pz",       "truth_qw",      "truth_qx",
    "truth_qy",    "truth_qz",       "truth_vx",       "truth_vy",      "truth_vz",
    "truth_wx",    "truth_wy",       "truth_wz",       "truth_com_x",   "truth_com_y",
    "truth_com_z", "truth_comvel_x", "truth_comvel_y", "truth_comvel_z"};
static const char *const imu_cols[6] = {"acc_x", "acc_y", "acc_z", "gyro_x", "gyro_y", "gyro_z"};

/* the metadata comments and the column set: the IMU, every encoder and
 * force sensor of the log's meta_t, the truth */
static void check_columns(const st_csv *c, const st_log *l) {
  ck_assert_int_ge(c->ncomment, 2);
  ck_assert_str_eq(c->comment[0], "# qmb-csv 1\n");
  int has_dt = 0;
  for (int i = 0; i < c->ncomment; i++) has_dt |= !strcmp(c->comment[i], "# dt=0.005\n");
  ck_assert(has_dt);
  ck_assert_int_eq(c->ncol, 7 + 21 + 8 + 19);
  ck_assert_str_eq(c->name[0], "t");
  for (int i = 0; i < 6; i++) ck_assert_int_ge(st_csv_col(c, imu_cols[i]), 0);
  char name[64];
  ck_assert_int_eq(l->nenc, 21);
  for (int i = 0; i < l->nenc; i++) {
    snprintf(name, sizeof name, "enc:%s", l->enc_name[i]);
    ck_assert_msg(st_csv_col(c, name) >= 0, "no column %s", name);
  }
  for (int i = 0; i < l->nfsr; i++) {
    snprintf(name, sizeof name, "fsr:%s", l->fsr_name[i]);
    ck_assert_msg(st_csv_col(c, name) >= 0, "no column %s", name);
  }
  for (size_t i = 0; i < sizeof truth_cols / sizeof truth_cols[0]; i++)
    ck_assert_msg(st_csv_col(c, truth_cols[i]) >= 0, "no column %s", truth_cols[i]);
}

/* row r holds the values of the sample s and the truth t */
static void check_row_values(const st_csv *c, const st_log *l, int r, const st_sample *s,
                             const st_truth *t) {
  char name[64];
  for (int k = 0; k < 3; k++) ck_assert_double_eq(st_csv_get(c, r, imu_cols[k]), s->acc[k]);
  for (int k = 0; k < 3; k++) {
    double g = st_csv_get(c, r, imu_cols[3 + k]);
    if (s->gyro_valid[k])
      ck_assert_double_eq(g, s->gyro[k]);
    else
      ck_assert(isnan(g));
  }
  for (int k = 0; k < 21; k++) {
    snprintf(name, sizeof name, "enc:%s", l->enc_name[k]);
    ck_assert_double_eq(st_csv_get(c, r, name), s->enc[k]);
  }
  for (int k = 0; k < 8; k++) {
    snprintf(name, sizeof name, "fsr:%s", l->fsr_name[k]);
    ck_assert_double_eq(st_csv_get(c, r, name), s->fsr[k]);
  }
  /* truth_cols: p x y z, q w x y z, v x y z, w x y z, com, comvel */
  for (int k = 0; k < 3; k++) {
    ck_assert_double_eq(st_csv_get(c, r, truth_cols[k]), t->frame_pos[k]);
    ck_assert_double_eq(st_csv_get(c, r, truth_cols[10 + k]), t->angvel[k]);
    ck_assert_double_eq(st_csv_get(c, r, truth_cols[13 + k]), t->com[k]);
    ck_assert_double_eq(st_csv_get(c, r, truth_cols[16 + k]), t->com_vel[k]);
  }
  for (int k = 0; k < 4; k++) ck_assert_double_eq(st_csv_get(c, r, truth_cols[3 + k]), t->quat[k]);
}

/* the largest difference between the root frame origin's velocity and the
 * central difference of its position */
static double frame_velocity_error(const st_csv *c, const st_log *l) {
  double verr = 0;
  for (int r = 1; r + 1 < c->nrow; r++) {
    if (l->s[r + 1].seq - l->s[r - 1].seq != 2) continue;
    double h = st_csv_get(c, r + 1, "t") - st_csv_get(c, r - 1, "t");
    for (int k = 0; k < 3; k++) {
      double fd = (st_csv_get(c, r + 1, truth_cols[k]) - st_csv_get(c, r - 1, truth_cols[k])) / h;
      verr = fmax(verr, fabs(fd - st_csv_get(c, r, truth_cols[7 + k])));
    }
  }
  return verr;
}

START_TEST(csv_equals_the_lcm_samples) {
  ck_assert_int_eq(st_run(sim_exe,
                          "--duration 5 --seed 4 --time-jitter 0.5 --drop 0.01 "
                          "--drop-burst 3 --csv rt.csv --log rt.lcm"),
                   0);
  st_csv *c = st_csv_read("rt.csv");
  st_log *l = st_log_read("rt.lcm");
  check_columns(c, l);

  /* one row per published sample, the same values */
  ck_assert_int_eq(c->nrow, l->nsensor);
  ck_assert_int_eq(l->ntruth, l->nsensor);
  ck_assert_int_lt(c->nrow, 1000); /* some were lost */
  int gaps = 0, uneven = 0;
  double dtmin = 1, dtmax = 0;
  for (int r = 0; r < c->nrow; r++) {
    const st_sample *s = &l->s[r];
    const st_truth *t = &l->t[r];
    ck_assert_int_eq(t->seq, s->seq);
    double tr = st_csv_get(c, r, "t");
    ck_assert_double_eq(tr, (double)s->utime * 1e-6);
    if (r > 0) {
      double dt = tr - st_csv_get(c, r - 1, "t");
      ck_assert_double_gt(dt, 0);
      ck_assert_double_eq_tol(s->dt, dt, 1e-9);
      int64_t ds = s->seq - l->s[r - 1].seq;
      ck_assert_int_ge(ds, 1);
      if (ds > 1) {
        gaps++;
        ck_assert_int_eq((ds - 1) % 3, 0); /* bursts of 3 */
      }
      if (ds == 1) {
        dtmin = fmin(dtmin, dt);
        dtmax = fmax(dtmax, dt);
        uneven += fabs(dt - 0.005) > 1e-9;
      }
    }
    check_row_values(c, l, r, s, t);
  }
  double verr = frame_velocity_error(c, l);
  fprintf(stderr,
          "csv: %d rows = published samples, %d gaps (bursts of 3), %d uneven intervals, "
          "dt %.3f .. %.3f s, frame velocity vs differences %.4f m/s\n",
          c->nrow, gaps, uneven, dtmin, dtmax, verr);
  ck_assert_int_gt(gaps, 0);
  ck_assert_int_gt(uneven, 0);
  ck_assert_double_lt(verr, 0.05);
  st_csv_free(c);
  st_log_free(l);
}
END_TEST

START_TEST(jitter_extremes) {
  /* --time-jitter 1: intervals from one physics step (0.2 dt) to 5 dt */
  ck_assert_int_eq(st_run(sim_exe, "--duration 5 --time-jitter 1 --csv jit.csv"), 0);
  st_csv *c = st_csv_read("jit.csv");
  double lo = 1, hi = 0;
  for (int r = 1; r < c->nrow; r++) {
    double dt = st_csv_get(c, r, "t") - st_csv_get(c, r - 1, "t");
    lo = fmin(lo, dt);
    hi = fmax(hi, dt);
  }
  fprintf(stderr, "jitter 1: %d samples, dt %.4f .. %.4f s\n", c->nrow, lo, hi);
  ck_assert_int_eq(c->nrow, 1000);
  ck_assert_double_ge(lo, 0.001 - 1e-9);
  ck_assert_double_le(hi, 0.025 + 1e-9);
  ck_assert_double_lt(lo, 0.0025);
  ck_assert_double_gt(hi, 0.015);
  st_csv_free(c);
}
END_TEST

int main(int argc, char **argv) {
  sim_exe = st_sim_exe(argc, argv, "test_sim_csv");
  const TTest *const tests[] = {csv_equals_the_lcm_samples, jitter_extremes};
  return st_run_suite("sim_csv", 60, tests, (int)(sizeof tests / sizeof tests[0]));
}
