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
#include "regress_csv.h"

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

/* the estimate as the tables' row; nothing is copied (pointers into e) */
static void to_row(const qmb_estimate_t *e, regress_est *r) {
  memset(r, 0, sizeof *r);
  r->seq = e->seq;
  r->utime = e->utime;
  r->nbody = e->nbody;
  r->body_name = (const char *const *)e->body_name;
  r->pos = (const double *const *)e->pos;
  r->quat = (const double *const *)e->quat;
  r->vel = e->vel[0];
  r->angvel = e->angvel[0];
  r->var = e->cov_diag[0];
  memcpy(r->com, e->com, sizeof r->com);
  memcpy(r->com_vel, e->com_vel, sizeof r->com_vel);
  r->has_cov = e->has_cov ? 1 : 0;
  r->ncontact = e->ncontact;
  for (int c = 0; c < e->ncontact; c++) r->contact[c] = e->contact[c] ? 1 : 0;
  r->status = e->status;
  r->faults = e->faults;
  r->iter = e->iter;
  r->res[0] = e->res_pos_before;
  r->res[1] = e->res_pos_after;
  r->res[2] = e->res_vel_before;
  r->res[3] = e->res_vel_after;
  memcpy(r->gyro_bias, e->gyro_bias, sizeof r->gyro_bias);
  memcpy(r->acc_bias, e->acc_bias, sizeof r->acc_bias);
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
          if (e.nbody < 1 || e.ncontact > REGRESS_MAX_CONTACTS)
            qt_die("%s: filter %s: %d bodies, %d contacts", runlog, e.filter, e.nbody, e.ncontact);
          f[i].every = open_csv(dir, name, e.filter, "");
          f[i].steps = open_csv(dir, name, e.filter, "_steps");
          regress_est r;
          to_row(&e, &r);
          regress_csv_header(f[i].every, f[i].steps, &r);
          nf++;
        }
        if (e.nbody != f[i].nbody || e.ncontact != f[i].ncontact)
          qt_die("%s: filter %s: %d bodies, %d contacts at seq %lld; %d, %d before", runlog,
                 f[i].name, e.nbody, e.ncontact, (long long)e.seq, f[i].nbody, f[i].ncontact);
        regress_est r;
        to_row(&e, &r);
        f[i].rows += regress_csv_row(f[i].every, f[i].steps, &r, every);
        f[i].steps_rows++;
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
