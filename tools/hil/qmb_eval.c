/* qmb_eval.c - qmb-eval: turn an LCM log of a host-in-the-loop run into the
 * paper's error curves (sec. 7, Figures 2 and 3) for every filter of the
 * estimate stream ("qmb" = QMB-UKF, "leg_odometry", "ukf" = the one-body
 * UKF), their consistency and the gyro's own error as a reference.
 *
 *   qmb-eval [options] LOG
 *     --out DIR          write DIR/errors.csv and DIR/report.json (default: .)
 *     --experiment NAME  name in the report (default: meta_t.scenario)
 *     --quiet            no comparison table
 *     --list-filters     only print the filters found in LOG, one a line
 *
 * Estimates (QMB_ESTIMATE) are matched to ground truth (QMB_TRUTH) and to the
 * sensor sample (QMB_SENSOR) by seq. Error definitions (all in the world
 * frame, estimate minus truth):
 *   CoM position error   e_p = com_est - com_true (whole-body CoM), per axis
 *                        and |e_p|
 *   CoM velocity error   e_v = com_vel_est - com_vel_true, per axis and |e_v|
 *   torso rotation error q_err = q_est (x) q_true^-1 (the world-frame error
 *                        rotation, the library's left perturbation); total
 *                        angle = 2 atan2(|vec(q_err)|, |w(q_err)|); roll,
 *                        pitch, yaw = the Z-Y-X Euler angles of q_err
 *   torso tilt error     angle between the estimated and the true torso z
 *                        axis in the world (blind to yaw)
 *   torso angular-velocity error e_w = w_est - w_true, per axis (world and,
 *                        rotated by the true torso orientation, torso axes)
 * The torso is the estimate's body 0 (the root), found in the truth by name.
 *
 * Consistency (filters that send has_cov): the NEES e^T P^-1 e of each 3-D
 * block of the root's error state with the full 3x3 block P of root_cov:
 * position e = pos_est[0] - pos_true[torso] (the torso's CoM), orientation
 * e = log(q_err) (world-frame rotation vector), velocity e = vel_est[0] -
 * vel_true[torso] (torso CoM velocity), angular velocity e = e_w. Per block
 * the mean NEES (3 when consistent) and the share of steps with NEES <=
 * 7.81 (the chi^2_3 95 % bound: 95 % when consistent).
 *
 * Sensor reference: the raw gyro on its measured axes, less its mean at rest
 * (the samples before the first step, i.e. while every foot of the truth is
 * in contact, within the first 0.4 s; at least 10), against the true torso
 * angular velocity in the torso axes (the IMU's axes are the torso's); each
 * filter's torso-axis angular-velocity error on the same axes and samples
 * beside it: an estimator should not be worse than its own sensor.
 *
 * Exit status: 0 done; 1 the log cannot be read, holds no truth, or is
 * damaged (corrupt events skipped, events lost: the outputs are still
 * written, the damage is counted in report.json "log"); 2 usage. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <getopt.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "eval.h"
#include "qmb_tool.h"

#define PATH_CAP 4096

typedef struct options_ {
  const char *out, *log, *experiment;
  int quiet, list;
} options;

static void usage(FILE *f) {
  fputs(
      "usage: qmb-eval [--out DIR] [--experiment NAME] [--quiet] LOG\n"
      "       qmb-eval --list-filters LOG\n"
      "  Reads an LCM log of a host-in-the-loop run (QMB_META, QMB_TRUTH,\n"
      "  QMB_SENSOR, QMB_ESTIMATE), matches the estimates of the filters \"qmb\",\n"
      "  \"leg_odometry\" and \"ukf\" to the truth by seq, and writes\n"
      "  DIR/errors.csv (one row per truth sample) and DIR/report.json; prints\n"
      "  the comparison table (errors, NEES, the raw gyro as a reference).\n"
      "  Exit status: 0 done, 1 unreadable, empty or damaged log, 2 usage.\n",
      f);
}

static void parse_options(int argc, char **argv, options *o) {
  static const struct option longopts[] = {
      {"out", required_argument, NULL, 'o'}, {"experiment", required_argument, NULL, 'e'},
      {"quiet", no_argument, NULL, 'q'},     {"list-filters", no_argument, NULL, 'l'},
      {"help", no_argument, NULL, 'h'},      {NULL, 0, NULL, 0}};
  memset(o, 0, sizeof *o);
  o->out = ".";
  for (int c; (c = qt_getopt(argc, argv, longopts, usage)) != -1;) {
    switch (c) {
      case 'o':
        if (!*optarg) qt_usage_error("--out needs a folder");
        o->out = optarg;
        break;
      case 'e': o->experiment = optarg; break;
      case 'q': o->quiet = 1; break;
      case 'l': o->list = 1; break;
    }
  }
  if (optind >= argc) {
    usage(stderr);
    exit(2);
  }
  if (argc - optind > 1)
    qt_usage_error("one log, not %d (%s, %s, ...)", argc - optind, argv[optind], argv[optind + 1]);
  o->log = argv[optind];
}

/* mkdir -p; exit 1 on failure */
static void make_dirs(const char *dir) {
  char buf[PATH_CAP];
  qt_path(buf, sizeof buf, "--out", "%s", dir);
  for (char *p = buf + 1; *p; p++) {
    if (*p != '/') continue;
    *p = 0;
    if (mkdir(buf, 0777) != 0 && errno != EEXIST)
      qt_die("cannot create %s: %s", buf, strerror(errno));
    *p = '/';
  }
  if (mkdir(buf, 0777) != 0 && errno != EEXIST)
    qt_die("cannot create %s: %s", buf, strerror(errno));
}

/* says what is wrong with the log; returns 1 when it is damaged */
static int report_damage(const char *path, const eval_log *L) {
  const eval_counts *n = &L->n;
  if (n->decode_errors || n->duplicates || n->unmatched_est || n->truth_seq_gaps || n->other_filter)
    qt_warn(
        "%s: %ld undecodable messages, %ld duplicates, %ld estimates without truth, %ld "
        "jumps in the truth's seq, %ld estimates of unknown filters: dropped or counted",
        path, n->decode_errors, n->duplicates, n->unmatched_est, n->truth_seq_gaps,
        n->other_filter);
  for (int c = 0; c < EVAL_NCH; c++)
    qmb_lcm_drops_print(stderr, qt_prog(), eval_channel_name[c], &L->drops[c]);
  for (int f = 0; f < EVAL_NFILT; f++)
    if (L->nest[f] > 0 && L->root_truth[f] < 0 && L->have_meta)
      qt_warn(
          "%s: the root body \"%s\" of filter %s is not in the truth; compared with the "
          "truth's body 0",
          path, L->root_name[f], eval_filter_name[f]);
  if (n->resyncs || n->events_lost) {
    qt_warn(
        "*** %s IS DAMAGED: %ld corrupt stretch(es), %lld bytes skipped, %lld events lost; "
        "the evaluation covers only what could be read ***",
        path, n->resyncs, (long long)n->bytes_skipped, (long long)n->events_lost);
    return 1;
  }
  return 0;
}

int main(int argc, char **argv) {
  qt_set_prog("qmb-eval");
  options o;
  parse_options(argc, argv, &o);
  if (o.list) return eval_log_list_filters(o.log, stdout) == 0 ? 0 : 1;

  /* every output path fits, or nothing is written */
  char csv_path[PATH_CAP], json_path[PATH_CAP];
  qt_path(csv_path, sizeof csv_path, "--out", "%s/errors.csv", o.out);
  qt_path(json_path, sizeof json_path, "--out", "%s/report.json", o.out);

  eval_log L;
  if (eval_log_read(o.log, &L) != 0) {
    eval_log_free(&L);
    return 1;
  }
  int damaged = report_damage(o.log, &L);
  if (L.ntruth == 0) {
    qt_warn("%s holds no QMB_TRUTH message", o.log);
    eval_log_free(&L);
    return 1;
  }
  make_dirs(o.out);

  eval_result R;
  memset(&R, 0, sizeof R);
  R.experiment =
      o.experiment ? o.experiment : (L.have_meta && L.scenario[0] ? L.scenario : "unknown");
  eval_csv csv;
  eval_csv_open(&csv, csv_path);
  eval_run(&L, &R, eval_csv_row, &csv);
  eval_csv_close(&csv);
  eval_write_report(json_path, &L, &R);
  if (!o.quiet) {
    eval_print_table(stdout, &L, &R);
    printf("  wrote %s and %s\n", csv_path, json_path);
  }
  for (int f = 0; f < EVAL_NFILT; f++)
    if (!R.s[f].present)
      qt_warn("filter %s: no estimate in the log (reported as absent)", eval_filter_name[f]);
  eval_result_free(&R);
  eval_log_free(&L);
  return damaged ? 1 : 0;
}
