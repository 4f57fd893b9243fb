/* eval_metrics.c - the errors of every estimate against the truth of its
 * sample and their statistics (see eval.h and the error definitions at the
 * top of qmb_eval.c). */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "eval.h"
#include "qmb_tool.h"

#define QNAN ((double)NAN)

double eval_rms(double sq, long n) { return n > 0 ? sqrt(sq / (double)n) : QNAN; }

static double norm3(const double v[3]) { return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]); }

static void sub3(double r[3], const double a[3], const double b[3]) {
  for (int k = 0; k < 3; k++) r[k] = a[k] - b[k];
}

/* e^T P^-1 e of a symmetric 3x3 block (Cholesky, the block symmetrised);
 * NaN when P is not positive definite */
static double nees3(const double P[9], const double e[3]) {
  double a = P[0], b = 0.5 * (P[1] + P[3]), c = 0.5 * (P[2] + P[6]);
  double d = P[4], f = 0.5 * (P[5] + P[7]), g = P[8];
  if (!(a > 0)) return QNAN;
  double l00 = sqrt(a), l10 = b / l00, l20 = c / l00;
  double s11 = d - l10 * l10;
  if (!(s11 > 0)) return QNAN;
  double l11 = sqrt(s11), l21 = (f - l20 * l10) / l11;
  double s22 = g - l20 * l20 - l21 * l21;
  if (!(s22 > 0)) return QNAN;
  double l22 = sqrt(s22);
  double y0 = e[0] / l00, y1 = (e[1] - l10 * y0) / l11, y2 = (e[2] - l20 * y0 - l21 * y1) / l22;
  return y0 * y0 + y1 * y1 + y2 * y2;
}

/* the errors of estimate e against truth t (body: the filter's root) */
static void compute_err(eval_err *o, const eval_truth *t, const eval_body *tb, const eval_est *e) {
  sub3(o->pos, e->com, t->com);
  sub3(o->vel, e->com_vel, t->com_vel);
  sub3(o->w, e->root.angvel, tb->angvel);
  o->pos_n = norm3(o->pos);
  o->vel_n = norm3(o->vel);
  o->w_n = norm3(o->w);
  double qe[4], qt[4], qi[4], qerr[4];
  memcpy(qe, e->root.quat, sizeof qe);
  memcpy(qt, tb->quat, sizeof qt);
  qt_quat_normalize(qe);
  qt_quat_normalize(qt);
  /* world-frame error rotation q_err = q_est (x) q_true^-1 */
  qt_quat_conj(qi, qt);
  qt_quat_mul(qerr, qe, qi);
  if (qerr[0] < 0)
    for (int k = 0; k < 4; k++) qerr[k] = -qerr[k];
  o->rot = qt_quat_angle(qerr);
  qt_quat_to_rpy(qerr, &o->rpy[0], &o->rpy[1], &o->rpy[2]);
  o->tilt = qt_tilt_between(qe, qt);
  /* the torso's angular velocity in its own axes, the estimate's in the
   * estimated axes, the truth's in the true ones: what a body-mounted gyro
   * measures, and so the figure to hold against the raw gyro (a heading
   * error, which no 2-axis gyro can see, turns the world-frame vector but
   * not this one; o->w keeps the world-frame error) */
  {
    double we[3], wt[3];
    qt_quat_rotate_inv(we, qe, e->root.angvel);
    qt_quat_rotate_inv(wt, qt, tb->angvel);
    sub3(o->w_torso, we, wt);
  }
  for (int b = 0; b < EVAL_NBLOCK; b++) o->nees[b] = QNAN;
  if (e->has_cov) {
    double d[EVAL_NBLOCK][3];
    sub3(d[EVAL_BPOS], e->root.pos, tb->pos);
    qt_quat_log(d[EVAL_BROT], qerr);
    sub3(d[EVAL_BVEL], e->root.vel, tb->vel);
    memcpy(d[EVAL_BANG], o->w, sizeof d[EVAL_BANG]);
    for (int b = 0; b < EVAL_NBLOCK; b++) o->nees[b] = nees3(e->cov[b], d[b]);
  }
}

static int cmp_i64(const void *a, const void *b) {
  int64_t x = *(const int64_t *)a, y = *(const int64_t *)b;
  return (x > y) - (x < y);
}

/* accumulates one matched estimate; returns 1 when its errors are finite */
static int accumulate(eval_stats *s, const eval_est *e, const eval_err *o) {
  s->steps++;
  s->ns[s->nns++] = e->compute_ns;
  int bad = e->nonfinite || !isfinite(o->pos_n) || !isfinite(o->rot) || !isfinite(o->vel_n) ||
            !isfinite(o->w_n) || !isfinite(o->tilt);
  if (bad) {
    /* a non-finite step makes the final values non-finite (reported as
     * null) but stays out of RMS / max */
    s->nan_steps++;
    s->pos_final = s->rot_final = s->yaw_final = QNAN;
    return 0;
  }
  s->ok++;
  s->pos_final = o->pos_n;
  s->rot_final = o->rot;
  s->yaw_final = fabs(o->rpy[2]);
  s->pos_sq += o->pos_n * o->pos_n;
  if (o->pos_n > s->pos_max) s->pos_max = o->pos_n;
  s->yaw_sq += o->rpy[2] * o->rpy[2];
  s->tilt_sq += o->tilt * o->tilt;
  s->vel_sq += o->vel_n * o->vel_n;
  s->w_sq += o->w_n * o->w_n;
  for (int k = 0; k < 3; k++) s->w_torso_sq[k] += o->w_torso[k] * o->w_torso[k];
  if (e->has_cov) {
    s->cov_steps++;
    int any_bad = 0;
    for (int b = 0; b < EVAL_NBLOCK; b++) {
      if (!isfinite(o->nees[b])) {
        any_bad = 1;
        continue;
      }
      s->nees_sum[b] += o->nees[b];
      s->nees_n[b]++;
      if (o->nees[b] <= EVAL_CHI2_3_95) s->nees_in[b]++;
    }
    s->cov_bad += any_bad;
  }
  return 1;
}

static void finish(eval_stats *s) {
  s->ns_median = s->ns_max = QNAN;
  if (s->nns > 0) {
    qsort(s->ns, (size_t)s->nns, sizeof *s->ns, cmp_i64);
    long h = s->nns / 2;
    s->ns_median =
        (s->nns % 2) ? (double)s->ns[h] : 0.5 * ((double)s->ns[h - 1] + (double)s->ns[h]);
    s->ns_max = (double)s->ns[s->nns - 1];
  }
  if (s->ok == 0) s->pos_final = s->rot_final = s->yaw_final = s->pos_max = QNAN;
}

/* relative time of truth sample i */
static double t_rel(const eval_log *L, long i) {
  return ((double)L->truth[i].utime - (double)L->truth[0].utime) * 1e-6;
}

/* the gyro's mean at rest: the samples before the first step (every foot
 * of the truth in contact) and within the first EVAL_REST_MAX_S seconds */
static void gyro_rest(const eval_log *L, eval_gyro_ref *g) {
  double sum[3] = {0, 0, 0};
  long j = 0, i = 0;
  g->rest_end_s = 0;
  for (; i < L->ntruth; i++) {
    const eval_truth *t = &L->truth[i];
    /* in microseconds: exact for any realistic time stamp */
    double us = (double)t->utime - (double)L->truth[0].utime;
    if (!t->standing || us >= EVAL_REST_MAX_S * 1e6) break;
    while (j < L->ngyro && L->gyro[j].seq < t->seq) j++;
    if (j < L->ngyro && L->gyro[j].seq == t->seq)
      for (int k = 0; k < 3; k++)
        if (L->gyro[j].valid[k]) {
          sum[k] += L->gyro[j].w[k];
          g->rest_n[k]++;
        }
  }
  g->rest_end_s = i < L->ntruth ? t_rel(L, i) : (L->ntruth ? t_rel(L, L->ntruth - 1) : 0);
  for (int k = 0; k < 3; k++)
    g->rest_mean[k] = g->rest_n[k] >= EVAL_REST_MIN_N ? sum[k] / (double)g->rest_n[k] : QNAN;
}

void eval_run(const eval_log *L, eval_result *R, eval_row_fn row, void *ctx) {
  memset(&R->s, 0, sizeof R->s);
  memset(&R->g, 0, sizeof R->g);
  R->rows = L->ntruth;
  R->duration = R->distance = QNAN;
  if (L->ntruth > 0) {
    const eval_truth *a = &L->truth[0], *b = &L->truth[L->ntruth - 1];
    R->duration = t_rel(L, L->ntruth - 1);
    R->distance = hypot(b->com[0] - a->com[0], b->com[1] - a->com[1]);
  }
  for (int f = 0; f < EVAL_NFILT; f++) {
    R->s[f].present = L->nest[f] > 0;
    R->s[f].ns = qt_calloc((size_t)L->ntruth, sizeof *R->s[f].ns);
  }
  eval_gyro_ref *g = &R->g;
  gyro_rest(L, g);

  long j[EVAL_NFILT] = {0}, jg = 0;
  for (long i = 0; i < L->ntruth; i++) {
    const eval_truth *t = &L->truth[i];
    const eval_est *e[EVAL_NFILT];
    const eval_err *op[EVAL_NFILT];
    eval_err o[EVAL_NFILT];
    int ok[EVAL_NFILT];
    for (int f = 0; f < EVAL_NFILT; f++) {
      e[f] = NULL;
      op[f] = NULL;
      ok[f] = 0;
      while (j[f] < L->nest[f] && L->est[f][j[f]].seq < t->seq) j[f]++;
      if (j[f] < L->nest[f] && L->est[f][j[f]].seq == t->seq && t->have_root[f]) {
        e[f] = &L->est[f][j[f]];
        compute_err(&o[f], t, &t->root[f], e[f]);
        op[f] = &o[f];
        ok[f] = accumulate(&R->s[f], e[f], &o[f]);
      }
    }
    /* the raw gyro: its reading less its mean at rest against the true
     * angular velocity in the IMU (= torso) axes */
    const eval_gyro *gs = NULL;
    double gerr[3] = {QNAN, QNAN, QNAN};
    while (jg < L->ngyro && L->gyro[jg].seq < t->seq) jg++;
    if (jg < L->ngyro && L->gyro[jg].seq == t->seq && t->have_imu) {
      gs = &L->gyro[jg];
      double qt[4], wb[3];
      memcpy(qt, t->imu_quat, sizeof qt);
      qt_quat_normalize(qt);
      qt_quat_rotate_inv(wb, qt, t->imu_angvel);
      g->samples++;
      for (int k = 0; k < 3; k++) {
        if (!gs->valid[k]) continue;
        g->axes[k] = 1;
        if (!isfinite(g->rest_mean[k])) continue;
        gerr[k] = gs->w[k] - g->rest_mean[k] - wb[k];
        g->err_sq[k] += gerr[k] * gerr[k];
        g->err_n[k]++;
        for (int f = 0; f < EVAL_NFILT; f++)
          if (ok[f]) {
            R->s[f].gcmp_sq[k] += o[f].w_torso[k] * o[f].w_torso[k];
            R->s[f].gcmp_n[k]++;
          }
      }
    }
    if (row) row(ctx, t, t_rel(L, i), e, op, gs, gerr);
  }
  for (int f = 0; f < EVAL_NFILT; f++) finish(&R->s[f]);
}

void eval_result_free(eval_result *R) {
  for (int f = 0; f < EVAL_NFILT; f++) {
    free(R->s[f].ns);
    R->s[f].ns = NULL;
  }
}
