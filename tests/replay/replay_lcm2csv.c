/* replay_lcm2csv.c - writes a simulator LCM log (qmb.meta_t, sensor_t,
 * truth_t) as a CSV sensor log, layout v1 (tools/replay/README.md), for the
 * qmb-replay tests.
 *
 *   replay_lcm2csv [--jitter S] [--seed N] [--no-truth] [--no-com] LOG CSV
 *
 * --jitter S: every time stamp moves by a uniform amount in [-S, S] (seeded;
 * the readings stay those of the nominal instant, as on a robot whose clock
 * jitters); --no-truth: sensor columns only; --no-com: no truth_com_* and
 * truth_comvel_* columns (qmb-replay computes them). The root body is the
 * truth's first body (the torso); its frame-origin velocity is the CoM
 * velocity less w x (CoM - origin). Invalid readings are written empty (the
 * gyro's missing z axis), sensors with %.9g, truth with %.17g. */
#define _POSIX_C_SOURCE 200809L
#include <getopt.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <lcm/eventlog.h>

#include "qmb_lcm_check.h"
#include "qmb_tool.h"

static uint64_t g_rng = 0x853c49e6748fea9bull;
static double uniform(void) { /* [-1, 1) */
  g_rng ^= g_rng >> 12;
  g_rng ^= g_rng << 25;
  g_rng ^= g_rng >> 27;
  return (double)((g_rng * 2685821657736338717ull) >> 11) / 4503599627370496.0 - 1.0;
}

/* the CSV's metadata and header line from the log's meta_t; truth: the
 * root's truth columns, com: the CoM's too */
static void write_header(FILE *out, const qmb_meta_t *m, int truth, int com) {
  fprintf(out, "# qmb-csv 1\n# robot=nao\n# dt=%.9g\n# source=qmb-sim %s seed %lld\n", m->dt,
          m->scenario, (long long)m->seed);
  fputs("t,acc_x,acc_y,acc_z,gyro_x,gyro_y,gyro_z", out);
  for (int i = 0; i < m->nenc; i++) fprintf(out, ",enc:%s", m->enc_name[i]);
  for (int i = 0; i < m->nfsr; i++) fprintf(out, ",fsr:%s", m->fsr_name[i]);
  if (truth) {
    fputs(
        ",truth_px,truth_py,truth_pz,truth_qw,truth_qx,truth_qy,truth_qz,truth_vx,"
        "truth_vy,truth_vz,truth_wx,truth_wy,truth_wz",
        out);
    if (com)
      fputs(
          ",truth_com_x,truth_com_y,truth_com_z,truth_comvel_x,truth_comvel_y,"
          "truth_comvel_z",
          out);
  }
  fputc('\n', out);
}

/* one sample with its truth as a CSV row, its time late by jitter s */
static void write_row(FILE *out, const qmb_sensor_t *s, const qmb_truth_t *t, int nenc, int nfsr,
                      int truth, int com, double jitter) {
  double tt = (double)s->utime * 1e-6 + jitter;
  fprintf(out, "%.9f", tt);
  for (int k = 0; k < 3; k++) fprintf(out, s->acc_valid ? ",%.9g" : ",", s->acc[k]);
  for (int k = 0; k < 3; k++) {
    if (s->gyro_valid[k])
      fprintf(out, ",%.9g", s->gyro[k]);
    else
      fputc(',', out);
  }
  for (int i = 0; i < nenc; i++) {
    if (s->enc_valid[i])
      fprintf(out, ",%.9g", s->enc[i]);
    else
      fputs(",nan", out);
  }
  for (int i = 0; i < nfsr; i++) fprintf(out, ",%.9g", s->fsr[i]);
  if (truth) {
    const double *p = t->frame_pos[0], *q = t->quat[0], *w = t->angvel[0];
    double r[3], v[3];
    for (int k = 0; k < 3; k++) r[k] = t->pos[0][k] - p[k];
    double cr[3] = {w[1] * r[2] - w[2] * r[1], w[2] * r[0] - w[0] * r[2],
                    w[0] * r[1] - w[1] * r[0]};
    for (int k = 0; k < 3; k++) v[k] = t->vel[0][k] - cr[k];
    for (int k = 0; k < 3; k++) fprintf(out, ",%.17g", p[k]);
    for (int k = 0; k < 4; k++) fprintf(out, ",%.17g", q[k]);
    for (int k = 0; k < 3; k++) fprintf(out, ",%.17g", v[k]);
    for (int k = 0; k < 3; k++) fprintf(out, ",%.17g", w[k]);
    if (com) {
      for (int k = 0; k < 3; k++) fprintf(out, ",%.17g", t->com[k]);
      for (int k = 0; k < 3; k++) fprintf(out, ",%.17g", t->com_vel[k]);
    }
  }
  fputc('\n', out);
}

int main(int argc, char **argv) {
  qt_set_prog("replay_lcm2csv");
  double jitter = 0;
  int truth = 1, com = 1;
  static const struct option lo[] = {{"jitter", required_argument, 0, 'j'},
                                     {"seed", required_argument, 0, 's'},
                                     {"no-truth", no_argument, 0, 't'},
                                     {"no-com", no_argument, 0, 'c'},
                                     {0, 0, 0, 0}};
  opterr = 0;
  int c;
  while ((c = getopt_long(argc, argv, ":", lo, NULL)) != -1) {
    switch (c) {
      case 'j': jitter = qt_opt_double("--jitter", optarg, 0, 1); break;
      case 's':
        g_rng ^= (uint64_t)qt_opt_long("--seed", optarg, 0, 1000000000) * 0x9e3779b97f4a7c15ull;
        break;
      case 't': truth = 0; break;
      case 'c': com = 0; break;
      default: qt_usage_error("usage: replay_lcm2csv [--jitter S] [--seed N] [--no-truth] LOG CSV");
    }
  }
  if (argc - optind != 2) qt_usage_error("usage: replay_lcm2csv [options] LOG CSV");
  lcm_eventlog_t *in = lcm_eventlog_create(argv[optind], "r");
  FILE *out = fopen(argv[optind + 1], "w");
  if (!in || !out) qt_die("cannot open the files");
  int have_meta = 0, nenc = 0, nfsr = 0;
  static qmb_sensor_t s;
  int have_s = 0;
  long rows = 0;
  lcm_eventlog_event_t *ev;
  while ((ev = lcm_eventlog_read_next_event(in)) != NULL) {
    if (strcmp(ev->channel, "QMB_META") == 0 && !have_meta) {
      qmb_meta_t m;
      if (qmb_meta_t_decode_checked(ev->data, ev->datalen, &m) == 0) {
        have_meta = 1;
        nenc = m.nenc;
        nfsr = m.nfsr;
        write_header(out, &m, truth, com);
        qmb_meta_t_decode_cleanup(&m);
      }
    } else if (strcmp(ev->channel, "QMB_SENSOR") == 0 && have_meta) {
      if (have_s) qmb_sensor_t_decode_cleanup(&s);
      have_s = qmb_sensor_t_decode_checked(ev->data, ev->datalen, &s) == 0;
      if (have_s && (s.nenc != nenc || s.nfsr != nfsr)) qt_die("sample arrays differ from meta_t");
    } else if (strcmp(ev->channel, "QMB_TRUTH") == 0 && have_s) {
      qmb_truth_t t;
      if (qmb_truth_t_decode_checked(ev->data, ev->datalen, &t) == 0 && t.seq == s.seq &&
          t.nbody > 0) {
        write_row(out, &s, &t, nenc, nfsr, truth, com, jitter * uniform());
        rows++;
      }
      qmb_truth_t_decode_cleanup(&t);
    }
    lcm_eventlog_free_event(ev);
  }
  if (have_s) qmb_sensor_t_decode_cleanup(&s);
  lcm_eventlog_destroy(in);
  if (fclose(out) != 0) qt_die("writing the CSV failed");
  if (!rows) qt_die("no sample with its truth");
  printf("rows %ld\n", rows);
  return 0;
}
