/* qmb_contact.c - stance detection from the foot force sensors and the
 * feet's kinematics.
 *
 * A foot's load is the sum of its force sensors, each less its tracked zero
 * offset; a cell at or above opt.fsr_cell_max counts as that much
 * (QMB_FAULT_FSR_SAT). Thresholds are fractions of the robot's weight, with
 * hysteresis (contact_on_frac / contact_off_frac). The kinematics of the
 * current estimate decide too: a sole higher than the lowest other sole by
 * opt.swing_height is in swing. While a foot is in swing its sensors'
 * zeros are tracked (first order, opt.fsr_zero_tau): whatever an unloaded
 * foot reads is offset. A foot touches down only when its load says so and
 * its kinematics does not contradict it (not in swing, not moving faster
 * than opt.swing_speed relative to the other sole). A contact whose foot the
 * kinematics puts in swing for opt.stuck_time is released and flagged
 * (QMB_FAULT_CONTACT): a stuck force sensor never holds an anchor silently.
 * The loads (and a lift-off by the load) come first in a step; the decisions
 * that need the kinematics come at its end, from the constrained estimate
 * of the step (consistent with its encoders; after a gap in the data the
 * foot is where it is now, not where it was): touchdown, with the anchor
 * set at the estimated sole with the foot's covariance (qmb_cm_anchor_set;
 * it constrains from the next step on), zero tracking, stuck contacts.
 * If one of a foot's sensors is invalid, its state is held. */
#include "qmb_internal.h"
#include "qmb_la.h"
#include "qmb_quat.h"

void qmb_contact_sole(const qmb_model *m, const qmb_data *d, int c, qmb_real pos[3],
                      qmb_real quat[4]) {
  const qmb_contact *ct = &m->contact[c];
  const qmb_state *x = &d->x[ct->body];
  qmb_real t[3], r[3];
  for (int i = 0; i < 3; i++) t[i] = ct->pos[i] - m->body[ct->body].ipos[i];
  qmb_quat_rotate(r, x->q, t);
  for (int i = 0; i < 3; i++) pos[i] = x->p[i] + r[i];
  qmb_quat_mul(quat, x->q, ct->quat);
  qmb_quat_normalize(quat);
}

/* the kinematic cues of every contact: its sole's height above the lowest
 * other sole and its speed relative to it (differences between steps; 0, 0
 * without another sole), from the estimate */
static void cues(const qmb_model *m, qmb_data *d, qmb_real dt, qmb_real *h, qmb_real *v) {
  qmb_real p[QMB_MAX_CONTACTS][3], q[4];
  for (int c = 0; c < m->ncontact; c++) qmb_contact_sole(m, d, c, p[c], q);
  for (int c = 0; c < m->ncontact; c++) {
    int low = -1;
    for (int o = 0; o < m->ncontact; o++) {
      if (o != c && (low < 0 || p[o][2] < p[low][2])) low = o;
    }
    h[c] = v[c] = 0;
    if (low < 0) continue;
    qmb_real rel[3], dv[3];
    for (int i = 0; i < 3; i++) {
      rel[i] = p[c][i] - p[low][i];
      dv[i] = (rel[i] - d->sole_rel[c][i]) / dt;
    }
    h[c] = rel[2];
    v[c] = d->sole_rel_valid ? qmb_v3_norm(dv) : 0;
    qmb_la_copy(d->sole_rel[c], rel, 3);
  }
  d->sole_rel_valid = 1;
}

static int sensors_ok(const qmb_contact *ct, const unsigned char *cell_ok) {
  int ok = 1;
  for (int k = 0; k < ct->nfsr; k++) ok &= cell_ok[ct->fsr[k]];
  return ok;
}

static void release(qmb_data *d, int c) {
  qmb_cm_anchor_clear(d, c);
  d->contact_active[c] = 0;
  d->swing_time[c] = 0;
  d->slip_soft[c] = 0;
  qmb_count(&d->count.liftoffs);
}

void qmb_contact_loads(const qmb_model *m, qmb_data *d, const qmb_input *in,
                       const unsigned char *cell_ok) {
  const qmb_options *o = &m->opt;
  const qmb_real off = o->contact_off_frac * d->mass * qmb_v3_norm(m->gravity);
  for (int c = 0; c < m->ncontact; c++) {
    const qmb_contact *ct = &m->contact[c];
    if (!sensors_ok(ct, cell_ok)) continue; /* hold the state */
    qmb_real f = 0;
    for (int k = 0; k < ct->nfsr; k++) {
      const int i = ct->fsr[k];
      qmb_real r = in->fsr[i];
      if (r >= o->fsr_cell_max) {
        r = o->fsr_cell_max;
        d->faults |= QMB_FAULT_FSR_SAT;
      }
      f += r - d->fsr_zero[i];
    }
    d->contact_force[c] = f;
    if (d->contact_active[c] && f < off) release(d, c);
  }
}

void qmb_contact_decide(const qmb_model *m, qmb_data *d, const qmb_input *in, qmb_real dt,
                        const unsigned char *cell_ok) {
  const qmb_options *o = &m->opt;
  const qmb_real on = o->contact_on_frac * d->mass * qmb_v3_norm(m->gravity);
  const qmb_real alpha = dt / (o->fsr_zero_tau + dt);
  qmb_real h[QMB_MAX_CONTACTS], vrel[QMB_MAX_CONTACTS];
  cues(m, d, dt, h, vrel);
  for (int c = 0; c < m->ncontact; c++) {
    const qmb_contact *ct = &m->contact[c];
    if (!sensors_ok(ct, cell_ok)) continue;
    const int swing = h[c] > o->swing_height;
    if (swing) {
      /* what an unloaded foot reads is offset */
      for (int k = 0; k < ct->nfsr; k++) {
        const int i = ct->fsr[k];
        if (in->fsr[i] < o->fsr_cell_max) d->fsr_zero[i] += alpha * (in->fsr[i] - d->fsr_zero[i]);
      }
    }
    if (!d->contact_active[c]) {
      d->swing_time[c] = 0;
      if (d->contact_force[c] > on && !swing && vrel[c] < o->swing_speed) {
        qmb_cm_anchor_set(m, d, c, 1, NULL, NULL);
        d->contact_active[c] = 1;
        qmb_cm_floor(m, d, c);
        qmb_count(&d->count.touchdowns);
      }
      continue;
    }
    /* in contact while the kinematics says the foot is up: for long, the
     * sensors are wrong (stuck, offset) */
    d->swing_time[c] = swing ? d->swing_time[c] + dt : 0;
    if (d->swing_time[c] > o->stuck_time) {
      d->faults |= QMB_FAULT_CONTACT;
      qmb_count(&d->count.stuck);
      release(d, c);
    }
  }
}
