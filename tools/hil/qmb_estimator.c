/* qmb_estimator.c - qmb-estimator: the host-in-the-loop estimator node.
 *
 * Subscribes to QMB_SENSOR (samples), QMB_TRUTH (only for the initial state
 * and diagnostics) and QMB_META (the names of the sample arrays); runs three
 * filters side by side on every sample - "qmb" (QMB-UKF), "ukf" (the one-body
 * UKF) and "leg_odometry" (tools/legodo) - with the tables of the model set
 * chosen by --model, and publishes one qmb.estimate_t per filter on
 * QMB_ESTIMATE with the measured time of its step.
 *
 * Start: from the true state of the first sample that has both a sensor_t
 * and a truth_t (qmb_reset with the true torso frame pose and that sample's
 * encoders, then qmb_set_body for every estimated body found in the truth by
 * name; leg odometry from the same root pose), or with --start-pose from a
 * given root pose and the first sample's encoders. The estimate published for
 * that first sample is the start state; every later sample is one step of
 * each filter, with dt = the utime difference to the last sample taken.
 *
 * Bad input never stops the node: every payload is decoded with the checked
 * decoders (lcm_types/qmb_lcm_check.h: bad ones counted by channel and kind,
 * then dropped); meta_t beyond the node's capacity is refused and the next
 * good one used; seq and utime are checked by est_seq (out of range, late,
 * inconsistent: dropped and counted; a restarted source: the filters start
 * again, counted). The parts: see est_node.h.
 *
 * End of run: (a) the run's last sample (utime >= meta_t.duration - 1.5 dt)
 * was processed and then 0.5 s passed without a message; (b) --idle-timeout
 * seconds without any message; (c) the end of a file:// log; (d) SIGINT /
 * SIGTERM. Exit status 0; 1 when nothing was ever estimated or LCM failed;
 * 2 for a bad command line. */
#define _POSIX_C_SOURCE 200809L
#include <getopt.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "est_node.h"
#include "est_pose.h"
#include "qmb_port.h"
#include "qmb_tool.h"

static volatile sig_atomic_t g_stop;
static void on_signal(int s) {
  (void)s;
  g_stop = 1;
}

typedef struct options_ {
  const char *url, *logpath, *model;
  double idle, startup;
  int progress;
  int have_pose;
  double pos[3], quat[4];
} options;

static void usage(FILE *fp) {
  fputs(
      "usage: qmb-estimator [options]\n"
      "  Runs QMB-UKF (\"qmb\"), the one-body UKF (\"ukf\") and leg odometry\n"
      "  (\"leg_odometry\") on every QMB_SENSOR sample, starting from the first\n"
      "  QMB_TRUTH (or --start-pose); publishes qmb.estimate_t on QMB_ESTIMATE,\n"
      "  one per filter and sample, with the time of each step.\n"
      "  --lcm-url URL        LCM provider (default: LCM's default); a file://\n"
      "                       log is replayed (nothing published: use --log)\n"
      "  --log FILE           write every message received and every estimate\n"
      "                       to an LCM log\n",
      fp);
  est_usage_model_pose(fp, "instead of the truth (which is then not needed)");
  fputs(
      "  --idle-timeout S     stop after S s without a message (default 5; 0 never)\n"
      "  --startup-timeout S  give up when no message came in S s (default 30; 0 never)\n"
      "  --progress           a progress line on stderr per simulated second\n"
      "  --help               this text\n"
      "  Stops by itself when the run's last sample (meta_t.duration) was\n"
      "  processed and 0.5 s passed without a message, at the end of a\n"
      "  file:// log, after the idle timeout, or on SIGINT/SIGTERM.\n"
      "  Exit status: 0 done; 1 nothing estimated, or an LCM or model failure;\n"
      "  2 a bad command line.\n",
      fp);
}

static void parse_options(int argc, char **argv, options *o) {
  enum { O_URL = 1, O_LOG, O_MODEL, O_POSE, O_IDLE, O_STARTUP, O_PROGRESS };
  static const struct option opts[] = {{"lcm-url", required_argument, 0, O_URL},
                                       {"log", required_argument, 0, O_LOG},
                                       {"model", required_argument, 0, O_MODEL},
                                       {"start-pose", required_argument, 0, O_POSE},
                                       {"idle-timeout", required_argument, 0, O_IDLE},
                                       {"startup-timeout", required_argument, 0, O_STARTUP},
                                       {"progress", no_argument, 0, O_PROGRESS},
                                       {"help", no_argument, 0, 'h'},
                                       {0, 0, 0, 0}};
  memset(o, 0, sizeof *o);
  o->model = "nao";
  o->idle = 5.0;
  o->startup = 30.0;
  for (int c; (c = qt_getopt(argc, argv, opts, usage)) != -1;) {
    switch (c) {
      case O_URL: o->url = optarg; break;
      case O_LOG: o->logpath = optarg; break;
      case O_MODEL: o->model = optarg; break;
      case O_POSE:
        est_parse_pose("--start-pose", optarg, o->pos, o->quat);
        o->have_pose = 1;
        break;
      case O_IDLE: o->idle = qt_opt_double("--idle-timeout", optarg, 0, 1e6); break;
      case O_STARTUP: o->startup = qt_opt_double("--startup-timeout", optarg, 0, 1e6); break;
      case O_PROGRESS: o->progress = 1; break;
    }
  }
  if (optind < argc) qt_usage_error("unexpected argument %s (see --help)", argv[optind]);
  est_model_require(o->model);
}

/* polls LCM until the run is over; 0, or 1 when LCM failed or nothing came */
static int run(est_node *n, const options *o, int replay) {
  uint64_t start_ns = qmb_port_now_ns();
  while (!g_stop) {
    if (lcm_handle_timeout(n->lcm, 20) < 0) {
      if (replay) return 0; /* end of the log */
      qt_warn("lcm_handle_timeout failed");
      return 1;
    }
    est_core_process(n);
    est_diag_progress(n, 0);
    uint64_t now = qmb_port_now_ns();
    if (n->msgs == 0) {
      if (o->startup > 0 && (double)(now - start_ns) * 1e-9 > o->startup) {
        qt_warn("no message in %.1f s; giving up", o->startup);
        return 1;
      }
      continue;
    }
    double quiet = (double)(now - n->last_msg_ns) * 1e-9;
    if (n->ended && quiet > 0.5) return 0;
    if (o->idle > 0 && quiet > o->idle) {
      if (!n->ended) qt_warn("no message for %.1f s before the planned end; stopping", o->idle);
      return 0;
    }
  }
  return 0;
}

int main(int argc, char **argv) {
  qt_set_prog("qmb-estimator");
  options o;
  parse_options(argc, argv, &o);
  static est_node n;
  memset(&n, 0, sizeof n);
  n.publish = 1;
  n.progress = o.progress;
  n.progress_seq = -1;
  for (int i = 0; i < EST_RING; i++) n.est_seq[i] = -1;
  est_seq_init(&n.seq, 0.005);
  n.start_from_pose = o.have_pose;
  memcpy(n.start_pos, o.pos, sizeof n.start_pos);
  memcpy(n.start_quat, o.quat, sizeof n.start_quat);
  int replay = o.url && strncmp(o.url, "file://", 7) == 0;
  if (replay) n.publish = 0;
  if (est_filters_setup(&n, est_model_find(o.model)) != 0) return 1;

  int rc = 1;
  if (est_lcm_open(&n, o.url, o.logpath, replay) == 0) {
    signal(SIGINT, on_signal);
    signal(SIGTERM, on_signal);
    qt_warn("model %s; listening on %s%s", o.model, o.url ? o.url : "(LCM default)",
            replay ? " (replay of a log)" : "");
    rc = run(&n, &o, replay);
    est_core_process(&n);
    est_diag_progress(&n, 1);
    est_diag_report(&n);
  }
  est_lcm_close(&n);
  if (!n.initialised && n.processed == 0) {
    qt_warn("never started (%s)", o.have_pose ? "no sample" : "no sample with its truth");
    rc = 1;
  }
  return rc;
}
