/* regress_dump.c - the estimates of a run log (qmb-replay's run.lcmlog, or
 * qmb-estimator --log) as the CSV files of the replay regression
 * (tests/regress/README.md).
 *
 *   qmb-regress-dump [--every N] RUNLOG OUTDIR NAME
 *
 * Per filter F (the estimate_t.filter names, e.g. qmb, leg_odometry, ukf):
 *   OUTDIR/NAME_F.csv        every N-th sample (seq % N == 0; default 10):
 *                            seq, utime, every estimated body's centre of
 *                            mass and orientation, the root body's velocity,
 *                            angular velocity and error-state variances
 *                            (cov_diag), CoM and CoM velocity, contacts,
 *                            status, faults, projection solves, residuals,
 *                            biases; numbers with %.17g
 *   OUTDIR/NAME_F_steps.csv  every sample: seq, contacts, status, faults, iter
 * The wall-clock time of the step (compute_ns) is left out. A payload that
 * does not decode, or a filter whose body or contact count changes within
 * the log, is an error (exit 1); a bad command line exits 2. */
#define _POSIX_C_SOURCE 200809L
#include <getopt.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <lcm/eventlog.h>

#include "qmb_lcm_check.h"
#include "qmb_tool.h"

#define MAX_FILTERS 8

typedef struct filter_ {
  char name[32];
  int nbody, ncontact;
  FILE *every, *steps;
  long rows, steps_rows;
} filter;

static FILE *open_csv(const char *dir, const char *name, const char *filt, const char *suffix) {
  char path[4096];
  int n = snprintf(path, sizeof path, "%s/%s_%s%s.csv", dir, name, filt, suffix);
  if (n < 0 || (size_t)n >= sizeof path) qt_die("path too long: %s/%s_%s", dir, name, filt);
  FILE *fp = fopen(path, "w");
  if (!fp) qt_die("cannot write %s", path);
  return fp;
}

static void header(filter *f, const qmb_estimate_t *e) {
  static const char *const ax = "xyz", *const qa = "wxyz";
  static const char *const var[4] = {"dp", "dth", "dv", "dw"};
  FILE *fp = f->every;
  fputs("seq,utime", fp);
  for (int b = 0; b < e->nbody; b++) {
    for (int k = 0; k < 3; k++) fprintf(fp, ",%s.pos_%c", e->body_name[b], ax[k]);
    for (int k = 0; k < 4; k++) fprintf(fp, ",%s.quat_%c", e->body_name[b], qa[k]);
    if (b == 0) {
      for (int k = 0; k < 3; k++) fprintf(fp, ",%s.vel_%c", e->body_name[b], ax[k]);
      for (int k = 0; k < 3; k++) fprintf(fp, ",%s.angvel_%c", e->body_name[b], ax[k]);
      for (int g = 0; g < 4; g++)
        for (int k = 0; k < 3; k++) fprintf(fp, ",%s.var_%s_%c", e->body_name[b], var[g], ax[k]);
    }
  }
  fputs(",com_x,com_y,com_z,com_vel_x,com_vel_y,com_vel_z,has_cov", fp);
  for (int c = 0; c < e->ncontact; c++) fprintf(fp, ",contact_%d", c);
  fputs(",status,faults,iter,res_pos_before,res_pos_after,res_vel_before,res_vel_after", fp);
  fputs(",gyro_bias_x,gyro_bias_y,gyro_bias_z,acc_bias_x,acc_bias_y,acc_bias_z\n", fp);
  fputs("seq", f->steps);
  for (int c = 0; c < e->ncontact; c++) fprintf(f->steps, ",contact_%d", c);
  fputs(",status,faults,iter\n", f->steps);
}

static void put(FILE *fp, const double *v, int n) {
  for (int k = 0; k < n; k++) fprintf(fp, ",%.17g", v[k]);
}

static void row(filter *f, const qmb_estimate_t *e, int every) {
  if (e->seq % every == 0) {
    FILE *fp = f->every;
    fprintf(fp, "%lld,%lld", (long long)e->seq, (long long)e->utime);
    for (int b = 0; b < e->nbody; b++) {
      put(fp, e->pos[b], 3);
      put(fp, e->quat[b], 4);
      if (b == 0) {
        put(fp, e->vel[b], 3);
        put(fp, e->angvel[b], 3);
        put(fp, e->cov_diag[b], 12);
      }
    }
    put(fp, e->com, 3);
    put(fp, e->com_vel, 3);
    fprintf(fp, ",%d", e->has_cov ? 1 : 0);
    for (int c = 0; c < e->ncontact; c++) fprintf(fp, ",%d", e->contact[c] ? 1 : 0);
    fprintf(fp, ",%d,%d,%d", e->status, e->faults, e->iter);
    const double res[4] = {e->res_pos_before, e->res_pos_after, e->res_vel_before,
                           e->res_vel_after};
    put(fp, res, 4);
    put(fp, e->gyro_bias, 3);
    put(fp, e->acc_bias, 3);
    fputc('\n', fp);
    f->rows++;
  }
  fprintf(f->steps, "%lld", (long long)e->seq);
  for (int c = 0; c < e->ncontact; c++) fprintf(f->steps, ",%d", e->contact[c] ? 1 : 0);
  fprintf(f->steps, ",%d,%d,%d\n", e->status, e->faults, e->iter);
  f->steps_rows++;
}

int main(int argc, char **argv) {
  qt_set_prog("qmb-regress-dump");
  static const char usage[] = "usage: qmb-regress-dump [--every N] RUNLOG OUTDIR NAME";
  static const struct option lo[] = {
      {"every", required_argument, 0, 'e'}, {"help", no_argument, 0, 'h'}, {0, 0, 0, 0}};
  int every = 10;
  opterr = 0;
  int c;
  while ((c = getopt_long(argc, argv, ":", lo, NULL)) != -1) {
    switch (c) {
      case 'e': every = qt_opt_int("--every", optarg, 1, 1000000); break;
      case 'h': puts(usage); return 0;
      default: qt_usage_error("%s", usage);
    }
  }
  if (argc - optind != 3) qt_usage_error("%s", usage);
  const char *runlog = argv[optind], *dir = argv[optind + 1], *name = argv[optind + 2];
  if (!name[0] || strchr(name, '/')) qt_usage_error("NAME must be a plain file-name part");
  lcm_eventlog_t *log = lcm_eventlog_create(runlog, "r");
  if (!log) qt_die("cannot read %s", runlog);
  static filter f[MAX_FILTERS];
  int nf = 0;
  long bad = 0;
  lcm_eventlog_event_t *ev;
  while ((ev = lcm_eventlog_read_next_event(log)) != NULL) {
    if (strcmp(ev->channel, "QMB_ESTIMATE") == 0) {
      qmb_estimate_t e;
      if (qmb_estimate_t_decode_checked(ev->data, ev->datalen, &e) != 0) {
        bad++;
      } else {
        int i = 0;
        while (i < nf && strcmp(f[i].name, e.filter) != 0) i++;
        if (i == nf) {
          if (nf == MAX_FILTERS) qt_die("%s: more than %d filters", runlog, MAX_FILTERS);
          if (!e.filter[0] || strlen(e.filter) >= sizeof f[i].name ||
              strspn(e.filter, "abcdefghijklmnopqrstuvwxyz0123456789_") != strlen(e.filter))
            qt_die("%s: filter name \"%.40s\" not usable in a file name", runlog, e.filter);
          qt_strlcpy(f[i].name, e.filter, sizeof f[i].name);
          f[i].nbody = e.nbody;
          f[i].ncontact = e.ncontact;
          f[i].every = open_csv(dir, name, e.filter, "");
          f[i].steps = open_csv(dir, name, e.filter, "_steps");
          header(&f[i], &e);
          nf++;
        }
        if (e.nbody != f[i].nbody || e.ncontact != f[i].ncontact)
          qt_die("%s: filter %s: %d bodies, %d contacts at seq %lld; %d, %d before", runlog,
                 f[i].name, e.nbody, e.ncontact, (long long)e.seq, f[i].nbody, f[i].ncontact);
        row(&f[i], &e, every);
        qmb_estimate_t_decode_cleanup(&e);
      }
    }
    lcm_eventlog_free_event(ev);
  }
  lcm_eventlog_destroy(log);
  if (bad) qt_die("%s: %ld estimate payloads do not decode", runlog, bad);
  if (nf == 0) qt_die("%s: no qmb.estimate_t", runlog);
  for (int i = 0; i < nf; i++) {
    if (fclose(f[i].every) != 0 || fclose(f[i].steps) != 0)
      qt_die("writing %s/%s_%s*.csv failed", dir, name, f[i].name);
    fprintf(stderr, "qmb-regress-dump: %s: %ld rows (every %d), %ld steps\n", f[i].name, f[i].rows,
            every, f[i].steps_rows);
  }
  return 0;
}
