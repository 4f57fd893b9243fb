/* qmb_replay.c - qmb-replay: QMB-UKF, leg odometry and the one-body UKF on a
 * recorded log of a real robot (README.md).
 *
 * The input is a CSV sensor log (layout v1) or an LCM event log of
 * qmb.sensor_t (+ qmb.meta_t, optional qmb.truth_t). A CSV log becomes an
 * LCM log of the same messages the simulator publishes (replay_csv.c); then
 * the estimator node replays it (qmb-estimator --lcm-url file://...), and with
 * ground truth the evaluator and the plot script write the same errors.csv,
 * report.json, table and figures as qmb-hil. Every run writes estimates.csv
 * (all filters' estimates) and replay.json (what the input held and what was
 * done with it). Exit status: 0 done, 1 failure (unreadable input, no sample,
 * a tool failed), 2 a bad command line. */
#define _XOPEN_SOURCE 700
#include <errno.h>
#include <fcntl.h>
#include <getopt.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "est_models.h"
#include "est_pose.h"
#include "qmb_tool.h"
#include "replay.h"

#ifndef QMB_REPLAY_ESTIMATOR
#define QMB_REPLAY_ESTIMATOR "qmb-estimator"
#endif
#ifndef QMB_REPLAY_EVAL
#define QMB_REPLAY_EVAL "qmb-eval"
#endif
#ifndef QMB_REPLAY_PLOT
#define QMB_REPLAY_PLOT "qmb_plot.py"
#endif
#ifndef QMB_REPLAY_PYTHON
#define QMB_REPLAY_PYTHON "/usr/bin/python3"
#endif

typedef struct options_ {
  const char *input, *out, *model, *format, *pose_arg;
  double dt, imu_latency;
  int plots, keep;
  double pos[3], quat[4];
} options;

static void usage(FILE *fp) {
  fputs(
      "usage: qmb-replay [options] --out DIR FILE\n"
      "  Runs QMB-UKF (\"qmb\"), leg odometry (\"leg_odometry\") and the one-body\n"
      "  UKF (\"ukf\") on a recorded log of a robot, through the estimator node\n"
      "  (qmb-estimator). FILE is\n"
      "    - a CSV sensor log, layout v1 (first line \"# qmb-csv 1\"; the layout\n"
      "      is in tools/replay/README.md): columns t, acc_x..z, gyro_x..z,\n"
      "      enc:<name>, fsr:<name>, optional truth_*; or\n"
      "    - an LCM event log of qmb.sensor_t with qmb.meta_t (optional\n"
      "      qmb.truth_t), e.g. one qmb-sim or qmb-estimator --log wrote.\n"
      "  With ground truth in FILE: DIR/errors.csv, DIR/report.json, the table\n"
      "  (stdout) and the figures, as qmb-hil writes them (qmb-eval, qmb_plot.py);\n"
      "  the filters start from the first row with truth. Without: --start-pose\n"
      "  is needed. Always: DIR/estimates.csv (every filter's estimates: CoM,\n"
      "  torso frame pose and velocities, status), DIR/run.lcmlog (input and\n"
      "  estimates), DIR/estimator.log, DIR/replay.json (what the input held:\n"
      "  rows, malformed lines, gaps and missing samples, uneven time stamps,\n"
      "  negative force readings, unmeasured fields, what was computed).\n"
      "  Malformed CSV lines are reported with their line numbers and skipped.\n"
      "  --out DIR            output folder (made if missing)\n",
      fp);
  est_usage_model_pose(fp, "(needed without ground truth; with it, used instead)");
  fputs(
      "  --format F           auto (default: by content), csv or lcm\n"
      "  --dt S               CSV: the nominal sample interval when the file has no\n"
      "                       \"# dt=\" line (default: the median interval)\n"
      "  --imu-latency S      CSV: how old the IMU samples are at their time stamp\n"
      "                       (s, 0..0.1; default 0): the filters' gyro lead (an LCM\n"
      "                       log's meta_t declares its own)\n"
      "  --no-plots           no figures\n"
      "  --keep               keep DIR/input.lcmlog (the CSV as LCM events)\n"
      "  --help               this text\n"
      "  Exit status: 0 done; 1 unreadable input, no sample, or a tool failed;\n"
      "  2 a bad command line.\n",
      fp);
}

static void parse_options(int argc, char **argv, options *o) {
  enum { O_OUT = 1, O_MODEL, O_POSE, O_FORMAT, O_DT, O_NOPLOTS, O_KEEP, O_LATENCY };
  static const struct option opts[] = {{"out", required_argument, 0, O_OUT},
                                       {"model", required_argument, 0, O_MODEL},
                                       {"start-pose", required_argument, 0, O_POSE},
                                       {"format", required_argument, 0, O_FORMAT},
                                       {"dt", required_argument, 0, O_DT},
                                       {"imu-latency", required_argument, 0, O_LATENCY},
                                       {"no-plots", no_argument, 0, O_NOPLOTS},
                                       {"keep", no_argument, 0, O_KEEP},
                                       {"help", no_argument, 0, 'h'},
                                       {0, 0, 0, 0}};
  memset(o, 0, sizeof *o);
  o->model = "nao";
  o->format = "auto";
  o->plots = 1;
  for (int c; (c = qt_getopt(argc, argv, opts, usage)) != -1;) {
    switch (c) {
      case O_OUT: o->out = optarg; break;
      case O_MODEL: o->model = optarg; break;
      case O_POSE:
        est_parse_pose("--start-pose", optarg, o->pos, o->quat);
        o->pose_arg = optarg;
        break;
      case O_FORMAT:
        if (strcmp(optarg, "auto") != 0 && strcmp(optarg, "csv") != 0 && strcmp(optarg, "lcm") != 0)
          qt_usage_error("--format: '%s' is not auto, csv or lcm", optarg);
        o->format = optarg;
        break;
      case O_DT: o->dt = qt_opt_double("--dt", optarg, 1e-6, 10); break;
      case O_LATENCY: o->imu_latency = qt_opt_double("--imu-latency", optarg, 0, 0.1); break;
      case O_NOPLOTS: o->plots = 0; break;
      case O_KEEP: o->keep = 1; break;
    }
  }
  if (optind == argc) qt_usage_error("no input file (see --help)");
  if (argc - optind > 1) qt_usage_error("one input file, not %d (see --help)", argc - optind);
  o->input = argv[optind];
  est_model_require(o->model);
  if (!o->out) qt_usage_error("--out DIR is needed (see --help)");
}

/* ---- helpers --------------------------------------------------------------------------- */

static const char *tool(const char *env, const char *def) {
  const char *s = getenv(env);
  return s && *s ? s : def;
}

/* runs argv, its stderr into errpath (NULL: ours); its exit status, or 128 + signal */
static int run(char *const argv[], const char *errpath) {
  fflush(NULL);
  pid_t pid = fork();
  if (pid < 0) qt_die("fork: %s", strerror(errno));
  if (pid == 0) {
    if (errpath) {
      int fd = open(errpath, O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (fd < 0 || dup2(fd, 2) < 0) _exit(127);
      close(fd);
    }
    execv(argv[0], argv);
    fprintf(stderr, "qmb-replay: cannot run %s: %s\n", argv[0], strerror(errno));
    _exit(127);
  }
  int status;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) qt_die("waitpid: %s", strerror(errno));
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

static void make_dirs(const char *dir) {
  char p[PATH_MAX];
  qt_path(p, sizeof p, "--out", "%s", dir);
  for (char *s = p + 1;; s++) {
    if (*s == '/' || !*s) {
      char c = *s;
      *s = 0;
      if (mkdir(p, 0755) != 0 && errno != EEXIST) qt_die("cannot make %s: %s", p, strerror(errno));
      *s = c;
      if (!c) break;
    }
  }
}

/* the lines of a tool's log that say what it did */
static void echo_lines(const char *path, const char *const *keys, int nkeys) {
  FILE *fp = fopen(path, "r");
  if (!fp) return;
  char line[1024];
  while (fgets(line, sizeof line, fp))
    for (int k = 0; k < nkeys; k++)
      if (strstr(line, keys[k])) {
        fputs(line, stderr);
        break;
      }
  fclose(fp);
}

static void json_str(FILE *fp, const char *s) {
  fputc('"', fp);
  for (; *s; s++) {
    if (*s == '"' || *s == '\\')
      fprintf(fp, "\\%c", *s);
    else if ((unsigned char)*s < 0x20)
      fprintf(fp, "\\u%04x", (unsigned char)*s);
    else
      fputc(*s, fp);
  }
  fputc('"', fp);
}

static void write_report(const char *path, const options *o, const replay_stats *st, long estimates,
                         int truth) {
  FILE *fp = fopen(path, "w");
  if (!fp) qt_die("cannot write %s: %s", path, strerror(errno));
  fputs("{\n  \"input\": ", fp);
  json_str(fp, o->input);
  fprintf(fp, ",\n  \"format\": \"%s\",\n  \"model\": ", st->format);
  json_str(fp, o->model);
  fprintf(fp,
          ",\n  \"lines\": %ld,\n  \"samples\": %ld,\n  \"malformed_lines\": %ld,\n"
          "  \"time_not_increasing\": %ld,\n  \"bad_payloads\": %ld,\n  \"dt_s\": %.9g,\n"
          "  \"dt_from\": \"%s\",\n  \"uneven_intervals\": %ld,\n  \"gaps\": %ld,\n"
          "  \"missing_samples\": %ld,\n  \"negative_force_readings\": %ld,\n"
          "  \"unmeasured_fields\": %ld,\n  \"truth_samples\": %ld,\n"
          "  \"true_com_from_kinematics\": %s,\n  \"true_com_velocity_differenced\": %s,\n"
          "  \"true_root_velocity_differenced\": %s,\n  \"start\": \"%s\",\n"
          "  \"estimates\": %ld,\n  \"evaluated\": %s,\n  \"notes\": [",
          st->lines, st->rows, st->malformed, st->not_increasing, st->bad_payloads, st->dt,
          st->dt_from ? st->dt_from : "none", st->uneven, st->gaps, st->missing, st->negative_fsr,
          st->unmeasured, st->truth_rows, st->com_from_kinematics ? "true" : "false",
          st->comvel_differenced ? "true" : "false", st->rootvel_missing ? "true" : "false",
          o->pose_arg ? "start-pose" : "first ground truth", estimates, truth ? "true" : "false");
  for (int i = 0; i < st->nnotes; i++) {
    fputs(i ? ", " : "", fp);
    json_str(fp, st->notes[i]);
  }
  fputs("]\n}\n", fp);
  if (fclose(fp) != 0) qt_die("writing %s failed", path);
}

/* the output files in --out */
typedef struct paths_ {
  char input_log[PATH_MAX], run_log[PATH_MAX], est_log[PATH_MAX], csv[PATH_MAX], json[PATH_MAX];
} paths;

/* the input as an LCM log the node can replay (a CSV converted into
 * p->input_log); returns its path, or NULL (the reason is printed) */
static const char *prepare_input(const options *o, const est_model_set *set, const paths *p,
                                 replay_stats *st, int *lcm) {
  memset(st, 0, sizeof *st);
  st->first_truth_seq = -1;
  *lcm = strcmp(o->format, "lcm") == 0 ||
         (strcmp(o->format, "auto") == 0 && replay_is_lcm_log(o->input));
  if (*lcm && o->imu_latency > 0) {
    fprintf(stderr, "%s: --imu-latency is for CSV input: an LCM log's meta_t declares it\n",
            qt_prog());
    return NULL;
  }
  st->imu_latency = o->imu_latency;
  if (*lcm) {
    st->format = "lcm";
    if (replay_lcm_scan(o->input, st) != 0) return NULL;
    st->t0 = 0; /* estimates keep the log's own time */
    return o->input;
  }
  st->format = "csv";
  if (replay_csv_convert(o->input, p->input_log, set, o->dt, st) != 0) return NULL;
  return p->input_log;
}

/* what the input held, on stderr */
static void print_input_stats(const options *o, const replay_stats *st, int lcm) {
  fprintf(stderr,
          "qmb-replay: %s (%s): %ld samples, dt %.6g s (%s), %ld gaps (%ld samples missing), %ld "
          "uneven intervals, %ld negative force readings, %ld unmeasured fields, %ld with ground "
          "truth",
          o->input, st->format, st->rows, st->dt, st->dt_from ? st->dt_from : "none", st->gaps,
          st->missing, st->uneven, st->negative_fsr, st->unmeasured, st->truth_rows);
  if (!lcm)
    fprintf(stderr, "; %ld lines, %ld malformed, %ld with time not increasing (skipped)", st->lines,
            st->malformed, st->not_increasing);
  fputc('\n', stderr);
}

/* the estimator node replays the log into p->run_log */
static void run_estimator(const options *o, const char *log, const paths *p) {
  char abs[PATH_MAX], url[PATH_MAX + 32];
  if (!realpath(log, abs)) qt_die("%s: %s", log, strerror(errno));
  qt_path(url, sizeof url, "log path", "file://%s?speed=0", abs);
  const char *est = tool("QMB_REPLAY_ESTIMATOR", QMB_REPLAY_ESTIMATOR);
  char *eargv[16];
  int k = 0;
  eargv[k++] = (char *)est;
  eargv[k++] = "--lcm-url";
  eargv[k++] = url;
  eargv[k++] = "--log";
  eargv[k++] = (char *)p->run_log;
  eargv[k++] = "--model";
  eargv[k++] = (char *)o->model;
  if (o->pose_arg) {
    eargv[k++] = "--start-pose";
    eargv[k++] = (char *)o->pose_arg;
  }
  eargv[k] = NULL;
  int rc = run(eargv, p->est_log);
  static const char *const keys[] = {"processed", "restarts", "bad payloads", "never started"};
  echo_lines(p->est_log, keys, 4);
  if (rc != 0) qt_die("the estimator failed (exit %d); see %s", rc, p->est_log);
}

/* with ground truth: the evaluator and the figures */
static void evaluate(const options *o, const paths *p) {
  const char *ev = tool("QMB_REPLAY_EVAL", QMB_REPLAY_EVAL);
  char *vargv[] = {(char *)ev,         "--out", (char *)o->out, "--experiment", "replay",
                   (char *)p->run_log, NULL};
  int rc = run(vargv, NULL);
  if (rc != 0) qt_die("qmb-eval failed (exit %d)", rc);
  if (!o->plots) return;
  const char *py = tool("QMB_REPLAY_PYTHON", QMB_REPLAY_PYTHON);
  const char *plot = tool("QMB_REPLAY_PLOT", QMB_REPLAY_PLOT);
  char title[PATH_MAX + 32];
  snprintf(title, sizeof title, "qmb-replay: %s", o->input);
  char *pargv[] = {(char *)py, (char *)plot, (char *)o->out, "--title", title, NULL};
  rc = run(pargv, NULL);
  if (rc != 0) qt_die("%s failed (exit %d)", plot, rc);
}

int main(int argc, char **argv) {
  qt_set_prog("qmb-replay");
  options o;
  parse_options(argc, argv, &o);
  const est_model_set *set = est_model_find(o.model);
  make_dirs(o.out);
  static paths p;
  qt_path(p.input_log, sizeof p.input_log, "--out", "%s/input.lcmlog", o.out);
  qt_path(p.run_log, sizeof p.run_log, "--out", "%s/run.lcmlog", o.out);
  qt_path(p.est_log, sizeof p.est_log, "--out", "%s/estimator.log", o.out);
  qt_path(p.csv, sizeof p.csv, "--out", "%s/estimates.csv", o.out);
  qt_path(p.json, sizeof p.json, "--out", "%s/replay.json", o.out);
  if (access(o.input, R_OK) != 0) qt_die("cannot read %s: %s", o.input, strerror(errno));

  static replay_stats st;
  int lcm;
  const char *log = prepare_input(&o, set, &p, &st, &lcm);
  if (!log) return 1;
  print_input_stats(&o, &st, lcm);
  if (st.rows == 0) qt_die("%s: no sample", o.input);
  int truth = st.truth_rows > 0;
  if (!truth && !o.pose_arg)
    qt_die("%s has no ground truth: give the start with --start-pose X,Y,Z,QW,QX,QY,QZ", o.input);

  run_estimator(&o, log, &p);
  long n = replay_write_estimates(p.run_log, p.csv, set, st.t0);
  if (n < 0) return 1;
  fprintf(stderr, "qmb-replay: %ld estimates in %s\n", n, p.csv);
  if (truth) evaluate(&o, &p);
  write_report(p.json, &o, &st, n, truth);
  if (!lcm && !o.keep) remove(p.input_log);
  fprintf(stderr, "qmb-replay: done; results in %s\n", o.out);
  return 0;
}
