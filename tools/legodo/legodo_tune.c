/* legodo_tune.c - legodo-tune: leg odometry alone on a simulator log, with
 * any parameter set on the command line, scored against the log's truth with
 * qmb-eval's error definitions. The tool the defaults of legodo_params were
 * chosen with (README.md).
 *
 *   legodo-tune [--set NAME=VALUE ...] [--model nao|nao_full] LOG...
 *
 * Prints one JSON object per log: com_pos_err_final_m, com_pos_err_rms_m,
 * com_pos_err_max_m, yaw_err_final_rad, tilt_err_rms_rad, com_vel_err_rms_mps,
 * ang_vel_err_rms_radps, switches, steps. Starts from the truth of the first
 * sample, as the estimator node does. */
#define _POSIX_C_SOURCE 200809L
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <lcm/eventlog.h>

#include "est_models.h"
#include "legodo.h"
#include "qmb_lcm_check.h"
#include "qmb_tool.h"

#define MAXN 64

static int g_trace; /* --trace: every support switch on stderr */

static void usage(FILE *fp) {
  fputs(
      "usage: legodo-tune [options] LOG...\n"
      "  Runs leg odometry on simulator LCM logs (qmb.sensor_t + truth_t + meta_t)\n"
      "  and prints its errors against the truth as one JSON line per log.\n"
      "  --set NAME=VALUE  a legodo_params field (repeatable), e.g. acc_gain=0.3\n"
      "  --model NAME      model set (default nao)\n"
      "  --trace           every support switch on stderr (time, loads, true contacts)\n"
      "  --help\n",
      fp);
}

typedef struct param_ {
  const char *name;
  size_t off;
} param;

#define P(f) \
  { #f, offsetof(legodo_params, f) }
static const param g_params[] = {
    P(switch_margin), P(unloaded_frac), P(zero_tau),        P(zero_max),       P(acc_gain),
    P(acc_bias_gain), P(acc_comp),      P(acc_comp_cutoff), P(acc_gate),       P(bias_tau),
    P(bias_prior),    P(still_time),    P(still_gyro),      P(still_kin_rate), P(still_cutoff),
    P(still_acc),     P(vel_cutoff),    P(angvel_cutoff)};
#undef P

static void set_param(legodo_params *p, const char *arg) {
  const char *eq = strchr(arg, '=');
  if (!eq) qt_usage_error("--set wants NAME=VALUE: %s", arg);
  size_t n = (size_t)(eq - arg);
  if (n == strlen("level_anchor") && strncmp(arg, "level_anchor", n) == 0) {
    p->level_anchor = qt_opt_int("--set level_anchor", eq + 1, 0, 1);
    return;
  }
  for (size_t i = 0; i < sizeof g_params / sizeof g_params[0]; i++)
    if (strlen(g_params[i].name) == n && strncmp(arg, g_params[i].name, n) == 0) {
      *(double *)(void *)((char *)p + g_params[i].off) = qt_opt_double("--set", eq + 1, 0, 1e6);
      return;
    }
  qt_usage_error("--set: no parameter %.*s", (int)n, arg);
}

typedef struct score_ {
  long n, nv;
  double sq, mx, last, tilt_sq, vel_sq, w_sq, yaw_last;
  double roll_sum, roll_sq, pitch_sum, pitch_sq;
} score;

static int find(char names[][64], int n, const char *s) {
  for (int i = 0; i < n; i++)
    if (strcmp(names[i], s) == 0) return i;
  return -1;
}

/* one log's channel names mapped onto the model's, from its QMB_META */
typedef struct names_ {
  int have_meta, torso;
  int enc_map[QMB_MAX_ENCODERS], fsr_map[QMB_MAX_FSR];
} names;

static void read_meta(names *nm, const est_model_set *set, const qmb_meta_t *mt) {
  static char enc_names[MAXN][64], fsr_names[MAXN][64], body_names[MAXN][64];
  const qmb_model *m = set->qmb.m;
  if (mt->nenc > MAXN || mt->nfsr > MAXN || mt->nbody > MAXN) return;
  for (int i = 0; i < mt->nenc; i++) qt_strlcpy(enc_names[i], mt->enc_name[i], 64);
  for (int i = 0; i < mt->nfsr; i++) qt_strlcpy(fsr_names[i], mt->fsr_name[i], 64);
  for (int i = 0; i < mt->nbody; i++) qt_strlcpy(body_names[i], mt->body_name[i], 64);
  for (int i = 0; i < m->nenc; i++)
    nm->enc_map[i] = find(enc_names, mt->nenc, set->qmb.enc_name[i]);
  for (int i = 0; i < m->nfsr; i++)
    nm->fsr_map[i] = find(fsr_names, mt->nfsr, set->qmb.fsr_name[i]);
  nm->torso = find(body_names, mt->nbody, set->qmb.body_name[0]);
  nm->have_meta = 1;
}

/* the library's input from a sensor sample, dt since the previous one */
static void fill_input(qmb_input *in, const qmb_model *m, const names *nm, const qmb_sensor_t *s,
                       int64_t last_utime) {
  qmb_input_clear(in, (qmb_real)((double)(s->utime - last_utime) * 1e-6));
  in->imu[0].acc_valid = s->acc_valid;
  for (int k = 0; k < 3; k++) {
    in->imu[0].acc[k] = (qmb_real)s->acc[k];
    in->imu[0].gyro[k] = (qmb_real)s->gyro[k];
    if (s->gyro_valid[k]) in->imu[0].gyro_valid |= 1u << k;
  }
  in->enc_n = m->nenc;
  for (int i = 0; i < m->nenc; i++) {
    int j = nm->enc_map[i];
    in->enc[i] = j >= 0 && j < s->nenc ? (qmb_real)s->enc[j] : 0;
    in->enc_valid[i] = (unsigned char)(j >= 0 && j < s->nenc && s->enc_valid[j]);
  }
  in->fsr_n = m->nfsr;
  for (int i = 0; i < m->nfsr; i++) {
    int j = nm->fsr_map[i];
    in->fsr[i] = j >= 0 && j < s->nfsr ? (qmb_real)s->fsr[j] : 0;
    in->fsr_valid[i] = (unsigned char)(j >= 0 && j < s->nfsr);
  }
}

/* one estimate's errors against the truth of its sample added to the score */
static void score_add(score *sc, const legodo_out *o, const qmb_truth_t *t, int torso) {
  double e2 = 0, v2 = 0, w2 = 0;
  for (int k = 0; k < 3; k++) {
    e2 += (o->com[k] - t->com[k]) * (o->com[k] - t->com[k]);
    v2 += (o->com_vel[k] - t->com_vel[k]) * (o->com_vel[k] - t->com_vel[k]);
    w2 += (o->body[0].w[k] - t->angvel[torso][k]) * (o->body[0].w[k] - t->angvel[torso][k]);
  }
  double qi[4], qe[4], r, pch, y;
  qt_quat_conj(qi, t->quat[torso]);
  qt_quat_mul(qe, o->body[0].quat, qi);
  qt_quat_to_rpy(qe, &r, &pch, &y);
  double tilt = qt_tilt_between(o->body[0].quat, t->quat[torso]);
  sc->n++;
  sc->sq += e2;
  sc->mx = fmax(sc->mx, sqrt(e2));
  sc->last = sqrt(e2);
  sc->tilt_sq += tilt * tilt;
  sc->vel_sq += v2;
  sc->w_sq += w2;
  sc->yaw_last = fabs(y);
  sc->roll_sum += r;
  sc->roll_sq += r * r;
  sc->pitch_sum += pch;
  sc->pitch_sq += pch * pch;
}

/* the state of one log's replay */
typedef struct tune_run_ {
  const qmb_model *m;
  legodo *lo;
  names nm;
  int started, last_support;
  int64_t last_utime;
  score sc;
} tune_run;

/* a sensor sample and its truth: start (first sample: from the truth) or
 * step leg odometry, trace a support switch, score the estimate */
static void on_sample(tune_run *r, const qmb_sensor_t *s, const qmb_truth_t *t) {
  int torso = r->nm.torso;
  qmb_input in;
  fill_input(&in, r->m, &r->nm, s, r->last_utime);
  if (!r->started) {
    qmb_real rp[3], rq[4];
    for (int k = 0; k < 3; k++) rp[k] = (qmb_real)t->frame_pos[torso][k];
    for (int k = 0; k < 4; k++) rq[k] = (qmb_real)t->quat[torso][k];
    qmb_status st = legodo_reset(r->lo, rp, rq, in.enc);
    if (st < 0) qt_die("legodo_reset: %s", qmb_status_str(st));
    r->started = 1;
  } else if (legodo_step(r->lo, &in) < 0) {
    qt_die("legodo_step refused seq %lld", (long long)s->seq);
  }
  r->last_utime = s->utime;
  legodo_out o;
  legodo_get(r->lo, &o);
  if (g_trace && o.support != r->last_support)
    fprintf(stderr, "t %.3f support %d loads %.1f %.1f true contacts %d %d\n",
            (double)s->utime * 1e-6, o.support, o.load[0], o.load[1],
            t->ncontact > 0 ? t->contact[0] : -1, t->ncontact > 1 ? t->contact[1] : -1);
  r->last_support = o.support;
  score_add(&r->sc, &o, t, torso);
}

static void print_score(const char *path, const score *sc, const legodo *lo) {
  double n = (double)sc->n;
  printf(
      "{\"log\": \"%s\", \"com_pos_err_final_m\": %.6f, \"com_pos_err_rms_m\": %.6f, "
      "\"com_pos_err_max_m\": %.6f, \"yaw_err_final_rad\": %.6f, \"tilt_err_rms_rad\": %.6f, "
      "\"com_vel_err_rms_mps\": %.6f, \"ang_vel_err_rms_radps\": %.6f, \"switches\": %ld, "
      "\"bias_updates\": %ld, \"steps\": %ld, \"roll_err_mean_rad\": %.6f, \"roll_err_std_rad\": "
      "%.6f, \"pitch_err_mean_rad\": %.6f, \"pitch_err_std_rad\": %.6f}\n",
      path, sc->last, sqrt(sc->sq / n), sc->mx, sc->yaw_last, sqrt(sc->tilt_sq / n),
      sqrt(sc->vel_sq / n), sqrt(sc->w_sq / n), lo->switches, lo->bias_updates, sc->n,
      sc->roll_sum / n, sqrt(fmax(0, sc->roll_sq / n - (sc->roll_sum / n) * (sc->roll_sum / n))),
      sc->pitch_sum / n,
      sqrt(fmax(0, sc->pitch_sq / n - (sc->pitch_sum / n) * (sc->pitch_sum / n))));
}

static void run_log(const char *path, const est_model_set *set, const legodo_params *p) {
  static legodo lo;
  static qmb_sensor_t pending;
  tune_run r = {.m = set->qmb.m, .lo = &lo, .nm = {.torso = -1}, .last_support = -2};
  qmb_status st = legodo_init(&lo, r.m, p);
  if (st < 0) qt_die("legodo_init: %s", qmb_status_str(st));
  lcm_eventlog_t *log = lcm_eventlog_create(path, "r");
  if (!log) qt_die("cannot read %s", path);
  int have_pending = 0;
  lcm_eventlog_event_t *ev;
  while ((ev = lcm_eventlog_read_next_event(log)) != NULL) {
    if (strcmp(ev->channel, "QMB_META") == 0 && !r.nm.have_meta) {
      qmb_meta_t mt;
      if (qmb_meta_t_decode_checked(ev->data, ev->datalen, &mt) == 0) {
        read_meta(&r.nm, set, &mt);
        qmb_meta_t_decode_cleanup(&mt);
      }
    } else if (strcmp(ev->channel, "QMB_SENSOR") == 0 && r.nm.have_meta) {
      if (have_pending) qmb_sensor_t_decode_cleanup(&pending);
      have_pending = qmb_sensor_t_decode_checked(ev->data, ev->datalen, &pending) == 0;
    } else if (strcmp(ev->channel, "QMB_TRUTH") == 0 && have_pending && r.nm.torso >= 0) {
      qmb_truth_t t;
      if (qmb_truth_t_decode_checked(ev->data, ev->datalen, &t) == 0) {
        if (t.seq == pending.seq && r.nm.torso < t.nbody) on_sample(&r, &pending, &t);
        qmb_truth_t_decode_cleanup(&t);
      }
    }
    lcm_eventlog_free_event(ev);
  }
  if (have_pending) qmb_sensor_t_decode_cleanup(&pending);
  lcm_eventlog_destroy(log);
  if (!r.sc.n) qt_die("%s: no sample with its truth", path);
  print_score(path, &r.sc, &lo);
}

int main(int argc, char **argv) {
  qt_set_prog("legodo-tune");
  legodo_params p;
  legodo_default_params(&p);
  const char *model = "nao";
  static const struct option opts[] = {{"set", required_argument, 0, 's'},
                                       {"model", required_argument, 0, 'm'},
                                       {"trace", no_argument, 0, 't'},
                                       {"help", no_argument, 0, 'h'},
                                       {0, 0, 0, 0}};
  for (int c; (c = qt_getopt(argc, argv, opts, usage)) != -1;) {
    switch (c) {
      case 's': set_param(&p, optarg); break;
      case 'm': model = optarg; break;
      case 't': g_trace = 1; break;
    }
  }
  if (optind >= argc) qt_usage_error("no log given (see --help)");
  const est_model_set *set = est_model_find(model);
  if (!set) qt_usage_error("--model %s: no such model set", model);
  for (int i = optind; i < argc; i++) run_log(argv[i], set, &p);
  return 0;
}
