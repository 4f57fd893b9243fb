/* regress_step.c - QMB-UKF (the default NAO table) on a sensor dump, the
 * estimates as the tables of the replay regression (tests/regress/README.md).
 * The same source builds for the host and for the Geode (i586/x87, static;
 * run under qemu-i386 -cpu pentium2), so the two builds can be compared.
 *
 *   qmb-regress-step [--every N] --start-pose X,Y,Z,QW,QX,QY,QZ DUMP OUTDIR NAME
 *
 * DUMP is a sensor dump (qmb-sim --dump-sensors, tools/sim/qmb_sensor_dump.h);
 * the filter starts by qmb_reset from the given torso frame pose (world, m;
 * unit quaternion w x y z) and the first sample's encoders, at rest, and then
 * steps through samples 1 .. n-1 (bench_walk_input: the benchmark's input).
 * Writes OUTDIR/NAME_qmb.csv (every N-th step, default 10) and
 * OUTDIR/NAME_qmb_steps.csv (every step), the columns of regress_dump.c.
 * Exit status: 0 done, 1 unreadable input or a refused start or step, 2 a bad
 * command line. */
#define _POSIX_C_SOURCE 200809L
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <qmb/qmb.h>

#include "bench_walk.h"
#include "qmb_model_nao.h"
#include "qmb_tool.h"
#include "regress_csv.h"

static qmb_data data; /* the caller-owned storage */
static qmb_input input;

static void parse_pose(const char *s, double p[7]) {
  char buf[512];
  if (strlen(s) >= sizeof buf) qt_usage_error("--start-pose: too long");
  qt_strlcpy(buf, s, sizeof buf);
  char *save = NULL, *tok = strtok_r(buf, ",", &save);
  for (int i = 0; i < 7; i++, tok = strtok_r(NULL, ",", &save)) {
    if (!tok) qt_usage_error("--start-pose: 7 numbers X,Y,Z,QW,QX,QY,QZ, got %d", i);
    p[i] = qt_opt_double("--start-pose", tok, i < 3 ? -1e3 : -1, i < 3 ? 1e3 : 1);
  }
  if (tok) qt_usage_error("--start-pose: more than 7 numbers");
  double n = sqrt(p[3] * p[3] + p[4] * p[4] + p[5] * p[5] + p[6] * p[6]);
  if (fabs(n - 1) > 1e-6) qt_usage_error("--start-pose: quaternion norm %.9g, not 1", n);
}

static FILE *open_csv(const char *dir, const char *name, const char *suffix) {
  char path[4096];
  int n = snprintf(path, sizeof path, "%s/%s_qmb%s.csv", dir, name, suffix);
  if (n < 0 || (size_t)n >= sizeof path) qt_die("path too long: %s/%s", dir, name);
  FILE *fp = fopen(path, "w");
  if (!fp) qt_die("cannot write %s", path);
  return fp;
}

/* the state after a step as the tables' row */
static void to_row(const qmb_model *m, int64_t seq, double t, regress_est *r) {
  static double pos[QMB_MAX_BODIES][3], quat[QMB_MAX_BODIES][4], vel[3], angvel[3], var[12];
  static const double *pp[QMB_MAX_BODIES], *qp[QMB_MAX_BODIES];
  memset(r, 0, sizeof *r);
  for (int b = 0; b < m->nbody; b++) {
    qmb_body_out o;
    if (qmb_get_body(m, &data, b, &o) < 0) qt_die("qmb_get_body(%d) refused", b);
    for (int k = 0; k < 3; k++) pos[b][k] = (double)o.x.p[k];
    for (int k = 0; k < 4; k++) quat[b][k] = (double)o.x.q[k];
    if (b == 0) {
      for (int k = 0; k < 3; k++) {
        vel[k] = (double)o.x.v[k];
        angvel[k] = (double)o.x.w[k];
      }
      for (int k = 0; k < 12; k++) var[k] = (double)o.std[k] * (double)o.std[k];
    }
    pp[b] = pos[b];
    qp[b] = quat[b];
  }
  r->seq = seq;
  r->utime = (int64_t)llround(t * 1e6);
  r->nbody = m->nbody;
  r->body_name = qmb_model_nao_body_name;
  r->pos = pp;
  r->quat = qp;
  r->vel = vel;
  r->angvel = angvel;
  r->var = var;
  qmb_real com[3], com_vel[3];
  qmb_get_com(&data, com, com_vel);
  for (int k = 0; k < 3; k++) {
    r->com[k] = (double)com[k];
    r->com_vel[k] = (double)com_vel[k];
    r->gyro_bias[k] = (double)data.gyro_bias[k];
    r->acc_bias[k] = (double)data.acc_bias[k];
  }
  r->has_cov = 1;
  r->ncontact = m->ncontact;
  for (int c = 0; c < m->ncontact; c++) r->contact[c] = data.contact_active[c] != 0;
  r->status = (int)data.status;
  r->faults = (int)data.faults;
  r->iter = data.iter;
  r->res[0] = (double)data.res_pos_before;
  r->res[1] = (double)data.res_pos_after;
  r->res[2] = (double)data.res_vel_before;
  r->res[3] = (double)data.res_vel_after;
}

int main(int argc, char **argv) {
  qt_set_prog("qmb-regress-step");
  static const char usage[] =
      "usage: qmb-regress-step [--every N] --start-pose X,Y,Z,QW,QX,QY,QZ DUMP OUTDIR NAME";
  static const struct option lo[] = {{"every", required_argument, 0, 'e'},
                                     {"start-pose", required_argument, 0, 'p'},
                                     {"help", no_argument, 0, 'h'},
                                     {0, 0, 0, 0}};
  int every = 10, have_pose = 0;
  double pose[7];
  opterr = 0;
  int c;
  while ((c = getopt_long(argc, argv, ":", lo, NULL)) != -1) {
    switch (c) {
      case 'e': every = qt_opt_int("--every", optarg, 1, 1000000); break;
      case 'p':
        parse_pose(optarg, pose);
        have_pose = 1;
        break;
      case 'h': puts(usage); return 0;
      default: qt_usage_error("%s", usage);
    }
  }
  if (argc - optind != 3 || !have_pose) qt_usage_error("%s", usage);
  const char *dump = argv[optind], *dir = argv[optind + 1], *name = argv[optind + 2];
  if (!name[0] || strchr(name, '/')) qt_usage_error("NAME must be a plain file-name part");
  const qmb_model *m = &qmb_model_nao;
  if (qmb_model_check(m) != QMB_OK) qt_die("the NAO table fails qmb_model_check");
  if (m->ncontact > REGRESS_MAX_CONTACTS) qt_die("%d contacts", m->ncontact);
  bench_walk w;
  if (bench_walk_read(dump, &w) != 0) qt_die("cannot read the sensor dump %s", dump);
  if (w.n < 2) qt_die("%s: fewer than 2 samples", dump);
  qmb_real p[3], q[4], enc[QMB_MAX_ENCODERS];
  memset(enc, 0, sizeof enc);
  for (int i = 0; i < w.s[0].nenc && i < QMB_MAX_ENCODERS; i++) enc[i] = (qmb_real)w.s[0].enc[i];
  for (int k = 0; k < 3; k++) p[k] = (qmb_real)pose[k];
  for (int k = 0; k < 4; k++) q[k] = (qmb_real)pose[3 + k];
  qmb_status st = qmb_reset(m, &data, p, q, enc);
  if (st != QMB_OK) qt_die("qmb_reset: %s", qmb_status_str(st));
  FILE *fe = open_csv(dir, name, ""), *fs = open_csv(dir, name, "_steps");
  regress_est r;
  long rows = 0;
  for (int k = 1; k < w.n; k++) {
    bench_walk_input(&w, k, m, &input);
    st = qmb_step(m, &data, &input);
    if (st < 0) qt_die("%s: sample %d: qmb_step refused: %s", dump, k, qmb_status_str(st));
    to_row(m, k, w.s[k].t - w.s[0].t, &r);
    if (k == 1) regress_csv_header(fe, fs, &r);
    rows += regress_csv_row(fe, fs, &r, every);
  }
  if (fclose(fe) != 0 || fclose(fs) != 0) qt_die("writing %s/%s_qmb*.csv failed", dir, name);
  fprintf(stderr, "qmb-regress-step: %d steps, %ld rows (every %d)\n", w.n - 1, rows, every);
  bench_walk_free(&w);
  return 0;
}
