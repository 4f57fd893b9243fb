/* est_diag.c - what the estimator node tells about itself: a progress line
 * per simulated second, diagnostics against the truth (never fed to the
 * filters: CoM error of every filter, qmb's body positions and contact
 * states), and the report at exit (counters, step times, fault bits by name
 * from qmb_fault_str, bad payloads by channel). */
#include <math.h>
#include <string.h>

#include "est_node.h"
#include "qmb_tool.h"

static const est_truth *truth_at(const est_node *n, int64_t seq) {
  const est_truth *t = &n->tr[est_ring(seq)];
  return t->valid && t->seq == seq ? t : NULL;
}

static double dist3(const double a[3], const double b[3]) {
  return sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
              (a[2] - b[2]) * (a[2] - b[2]));
}

/* the estimates of seq against its truth, once both are in */
void est_diag_truth(est_node *n, int64_t seq) {
  int i = est_ring(seq);
  const est_truth *t = truth_at(n, seq);
  if (!t || n->compared[i] || n->est_seq[i] != seq) return;
  n->compared[i] = 1;
  n->diag_n++;
  for (int k = 0; k < EST_NFILT; k++) {
    double e = dist3(n->est_com[i][k], t->com);
    if (!isfinite(e)) continue;
    n->com_n[k]++;
    n->com_sq[k] += e * e;
    n->com_last[k] = e;
  }
  const est_filter *f = &n->f[0];
  for (int b = 0; b < f->t->m->nbody; b++) {
    int tb = f->body_map[b];
    if (tb < 0 || tb >= t->nbody) continue;
    double e = dist3(n->est_pos[i][b], t->pos[tb]);
    n->body_sq[b] += e * e;
    n->body_last[b] = e;
    if (e > n->body_max[b]) n->body_max[b] = e;
  }
  for (int c = 0; c < f->t->m->ncontact; c++) {
    int side = n->contact_side[c];
    if (side < 0 || side >= t->ncontact) continue;
    int est = n->est_contact[i][c], tru = t->contact[side] != 0;
    if (est == tru)
      n->contact_agree[c]++;
    else if (est)
      n->contact_est_only[c]++;
    else
      n->contact_truth_only[c]++;
  }
}

static void com_of(const est_filter *f, double com[3]) {
  if (f->kind == EST_KIND_QMB) {
    qmb_real c[3], cv[3];
    qmb_get_com(f->d, c, cv);
    for (int j = 0; j < 3; j++) com[j] = (double)c[j];
  } else {
    memcpy(com, f->lo->com, 3 * sizeof(double));
  }
}

/* the estimates of a sample just processed */
void est_diag_note(est_node *n, const est_sample *s) {
  int i = est_ring(s->seq);
  for (int k = 0; k < EST_NFILT; k++) com_of(&n->f[k], n->est_com[i][k]);
  n->est_seq[i] = s->seq;
  n->compared[i] = 0;
  const est_filter *f = &n->f[0];
  for (int b = 0; b < f->t->m->nbody; b++)
    for (int j = 0; j < 3; j++) n->est_pos[i][b][j] = (double)f->d->x[b].p[j];
  for (int c = 0; c < f->t->m->ncontact; c++) n->est_contact[i][c] = f->d->contact_active[c] != 0;
  est_diag_truth(n, s->seq);
  double t = (double)(s->utime - n->first_utime) * 1e-6;
  if (n->progress && t + 1e-9 >= n->next_progress) {
    n->next_progress = floor(t + 1e-9) + 1.0;
    n->progress_seq = s->seq;
    n->progress_t = t;
  }
}

static double com_err(const est_node *n, int k, int64_t seq) {
  const est_truth *t = truth_at(n, seq);
  if (!t || n->est_seq[est_ring(seq)] != seq) return NAN;
  return dist3(n->est_com[est_ring(seq)][k], t->com);
}

/* the pending progress line, once the truth of its sample is in (or force) */
void est_diag_progress(est_node *n, int force) {
  if (n->progress_seq < 0) return;
  if (!force && !truth_at(n, n->progress_seq) && n->seq.last_seq < n->progress_seq + EST_RING / 2)
    return;
  fprintf(stderr,
          "%s: t=%6.2f/%.2f s  samples %ld  lost %ld  late %ld  CoM error qmb %.3f m, ukf %.3f m, "
          "leg_odometry %.3f m\n",
          qt_prog(), n->progress_t, n->duration, n->processed, n->lost, n->late,
          com_err(n, 0, n->progress_seq), com_err(n, 1, n->progress_seq),
          com_err(n, 2, n->progress_seq));
  n->progress_seq = -1;
}

void est_diag_report(const est_node *n) {
  const char *p = qt_prog();
  fprintf(stderr,
          "%s: %ld samples received, %ld processed, %ld lost (%ld gaps), %ld late, %ld out of "
          "range, %ld inconsistent, %ld dropped before the start, %ld queue overflows, %ld "
          "publish errors\n",
          p, n->received, n->processed, n->lost, n->gap_events, n->late, n->out_of_range,
          n->inconsistent, n->dropped_before_start, n->queue_overflow, n->publish_errors);
  fprintf(stderr,
          "%s: %ld restarts of the source, %ld resyncs; %ld meta_t (%ld refused), %ld truth_t "
          "refused\n",
          p, n->restarts, n->resyncs, n->metas, n->meta_refused, n->truth_refused);
  long bad = 0;
  for (int c = 0; c < EST_NCH; c++) {
    qmb_lcm_drops_print(stderr, p, est_channel_name(c), &n->drops[c]);
    bad += n->drops[c].total;
  }
  fprintf(stderr, "%s: %ld bad payloads dropped\n", p, bad);
  for (int k = 0; k < EST_NFILT; k++) {
    const est_filter *f = &n->f[k];
    fprintf(
        stderr,
        "%s: %s: %ld steps, %ld errors (%ld gaps beyond dt_max), %ld warnings, mean %.1f us, max "
        "%.1f us",
        p, f->name, f->steps, f->errors, f->long_gaps, f->warnings,
        f->steps ? f->ns_sum / (double)f->steps * 1e-3 : 0.0, (double)f->ns_max * 1e-3);
    if (f->kind == EST_KIND_QMB) {
      const qmb_counters *c = &f->d->count;
      fprintf(stderr,
              "; touchdowns %lu, liftoffs %lu, slips %lu, projection failures %lu, not "
              "converged %lu\n",
              c->touchdowns, c->liftoffs, c->slips, c->proj_fail, c->not_converged);
    } else {
      const legodo *lo = f->lo;
      fprintf(stderr,
              "; support switches %ld, accelerometer gated %ld, bias updates %ld, FSR zero "
              "updates %ld\n",
              lo->switches, lo->acc_gated, lo->bias_updates, lo->zero_updates);
    }
    for (int bit = 0; bit < EST_NFAULT; bit++)
      if (f->fault_steps[bit])
        fprintf(stderr, "%s: %s: fault %s in %ld of %ld steps\n", p, f->name,
                qmb_fault_str(1u << bit), f->fault_steps[bit], f->steps);
    for (int b = 0; b < f->t->m->nbody; b++)
      if (f->body_fault_steps[b]) {
        fprintf(stderr, "%s: %s: body %s: faults in %ld steps:", p, f->name, f->t->body_name[b],
                f->body_fault_steps[b]);
        for (int bit = 0; bit < EST_NFAULT; bit++)
          if (f->body_fault_bits[b] & (1u << bit)) fprintf(stderr, " %s", qmb_fault_str(1u << bit));
        fputc('\n', stderr);
      }
  }
  if (n->diag_n > 0) {
    const est_filter *f = &n->f[0];
    fprintf(stderr, "%s: against the truth over %ld samples (diagnostics):\n", p, n->diag_n);
    for (int k = 0; k < EST_NFILT; k++)
      if (n->com_n[k])
        fprintf(stderr, "%s:   %-12s CoM error RMS %.4f m, last %.4f m\n", p, n->f[k].name,
                sqrt(n->com_sq[k] / (double)n->com_n[k]), n->com_last[k]);
    for (int b = 0; b < f->t->m->nbody; b++)
      if (f->body_map[b] >= 0)
        fprintf(stderr, "%s:   qmb body %-10s position error RMS %.4f m, max %.4f m, last %.4f m\n",
                p, f->t->body_name[b], sqrt(n->body_sq[b] / (double)n->diag_n), n->body_max[b],
                n->body_last[b]);
    for (int c = 0; c < f->t->m->ncontact; c++)
      if (n->contact_side[c] >= 0)
        fprintf(stderr,
                "%s:   qmb contact on %-8s agrees with the truth in %ld samples; estimated only "
                "%ld, true only %ld\n",
                p, f->t->body_name[f->t->m->contact[c].body], n->contact_agree[c],
                n->contact_est_only[c], n->contact_truth_only[c]);
  }
}
