/* est_filters.c - the estimator node's three filters, side by side on every
 * sample: "qmb" (QMB-UKF, the set's QMB table), "ukf" (the one-body UKF, its
 * baseline table) and "leg_odometry" (tools/legodo on the QMB table). Inputs
 * are mapped from the samples by name; each filter's estimate is published as
 * one qmb.estimate_t on QMB_ESTIMATE with its measured step time. */
#include <math.h>
#include <string.h>

#include "est_node.h"
#include "qmb_port.h"
#include "qmb_tool.h"

static qmb_data g_data[2]; /* caller-owned storage, as on the robot */
static legodo g_lo;

int est_filters_setup(est_node *n, const est_model_set *set) {
  n->models = set;
  est_filter *f = n->f;
  f[0].name = "qmb";
  f[0].kind = EST_KIND_QMB;
  f[0].t = &set->qmb;
  f[0].d = &g_data[0];
  f[1].name = "ukf";
  f[1].kind = EST_KIND_QMB;
  f[1].t = &set->ukf;
  f[1].d = &g_data[1];
  f[2].name = "leg_odometry";
  f[2].kind = EST_KIND_LEGODO;
  f[2].t = &set->qmb;
  f[2].lo = &g_lo;
  for (int k = 0; k < EST_NFILT; k++) {
    qmb_status st = f[k].kind == EST_KIND_QMB ? qmb_model_check(f[k].t->m)
                                              : legodo_init(f[k].lo, f[k].t->m, NULL);
    if (st < 0) {
      qt_warn("%s: model %s: %s", f[k].name, f[k].t->name, qmb_status_str(st));
      return -1;
    }
  }
  /* truth_t.contact is (left, right): the side of each model contact from
   * its body's name (l... / L... is left) */
  const qmb_model *m = f[0].t->m;
  for (int c = 0; c < m->ncontact; c++) {
    const char *bn = f[0].t->body_name[m->contact[c].body];
    n->contact_side[c] = (bn[0] == 'l' || bn[0] == 'L')   ? 0
                         : (bn[0] == 'r' || bn[0] == 'R') ? 1
                                                          : -1;
  }
  return 0;
}

/* ---- name maps ------------------------------------------------------------------ */

static int find_name(const char (*names)[EST_NAME_LEN], int n, const char *name) {
  for (int i = 0; i < n; i++)
    if (strcmp(names[i], name) == 0) return i;
  return -1;
}

void est_filters_map(est_node *n) {
  const est_names *nm = &n->names;
  for (int k = 0; k < EST_NFILT; k++) {
    est_filter *f = &n->f[k];
    const qmb_model *m = f->t->m;
    int miss = 0;
    for (int i = 0; i < m->nenc; i++) {
      f->enc_map[i] = find_name(nm->enc, nm->nenc, f->t->enc_name[i]);
      if (f->enc_map[i] < 0) {
        qt_warn("%s: encoder %s not in the samples (passed invalid)", f->name, f->t->enc_name[i]);
        miss++;
      }
    }
    for (int i = 0; i < m->nfsr; i++) {
      f->fsr_map[i] = find_name(nm->fsr, nm->nfsr, f->t->fsr_name[i]);
      if (f->fsr_map[i] < 0) {
        qt_warn("%s: force sensor %s not in the samples (passed invalid)", f->name,
                f->t->fsr_name[i]);
        miss++;
      }
    }
    for (int b = 0; b < m->nbody; b++) {
      f->body_map[b] = find_name(nm->body, nm->nbody, f->t->body_name[b]);
      if (f->body_map[b] < 0 && !n->start_from_pose)
        qt_warn("%s: body %s not in the truth (starts from kinematics)", f->name,
                f->t->body_name[b]);
    }
    qt_warn("%s: %d bodies, %d encoders, %d force sensors mapped by name%s", f->name, m->nbody,
            m->nenc, m->nfsr, miss ? " (some missing)" : "");
  }
}

/* ---- inputs ----------------------------------------------------------------------- */

static int finite_n(const double *x, int n) {
  for (int i = 0; i < n; i++)
    if (!isfinite(x[i])) return 0;
  return 1;
}

/* the sample as a qmb_input in model order; for QMB-UKF a negative force
 * reading (a cell's offset) is passed as 0 (the library refuses negative ones) */
static void make_input(const est_filter *f, const est_sample *s, double dt, qmb_input *in) {
  const qmb_model *m = f->t->m;
  qmb_input_clear(in, (qmb_real)dt);
  for (int i = 0; i < m->nimu && i < 1; i++) { /* the sample has one IMU */
    qmb_imu_sample *u = &in->imu[i];
    u->acc_valid = s->acc_valid && finite_n(s->acc, 3);
    u->gyro_valid = 0;
    for (int k = 0; k < 3; k++) {
      u->acc[k] = (qmb_real)s->acc[k];
      u->gyro[k] = (qmb_real)s->gyro[k];
      if (s->gyro_valid[k] && isfinite(s->gyro[k])) u->gyro_valid |= 1u << k;
    }
  }
  in->enc_n = m->nenc;
  for (int i = 0; i < m->nenc; i++) {
    int j = f->enc_map[i];
    int ok = j >= 0 && j < s->nenc;
    in->enc[i] = ok ? (qmb_real)s->enc[j] : 0;
    in->enc_valid[i] = (unsigned char)(ok && s->enc_valid[j]);
  }
  in->has_enc_rate = 0; /* differenced by the library */
  in->fsr_n = m->nfsr;
  for (int i = 0; i < m->nfsr; i++) {
    int j = f->fsr_map[i];
    int ok = j >= 0 && j < s->nfsr && isfinite(s->fsr[j]);
    double v = ok ? s->fsr[j] : 0;
    if (f->kind == EST_KIND_QMB && v < 0) v = 0;
    in->fsr[i] = (qmb_real)v;
    in->fsr_valid[i] = (unsigned char)ok;
  }
}

/* ---- publishing ------------------------------------------------------------------- */

/* every body's state (NaN where the library refuses it) and covariance
 * diagonal, the contacts */
typedef struct est_states_ {
  double pos[QMB_MAX_BODIES][3], quat[QMB_MAX_BODIES][4], vel[QMB_MAX_BODIES][3];
  double angvel[QMB_MAX_BODIES][3], cov[QMB_MAX_BODIES][12];
  int8_t contact[QMB_MAX_CONTACTS];
} est_states;

/* QMB-UKF's (or the one-body UKF's) estimate into x and e */
static void qmb_states(const est_filter *f, est_states *x, qmb_estimate_t *e) {
  const qmb_model *m = f->t->m;
  const qmb_data *d = f->d;
  for (int b = 0; b < m->nbody; b++) {
    qmb_body_out o;
    memset(&o, 0, sizeof o);
    if (qmb_get_body(m, d, b, &o) < 0) {
      for (int k = 0; k < 3; k++) o.x.p[k] = o.x.v[k] = o.x.w[k] = (qmb_real)NAN;
      for (int k = 0; k < 4; k++) o.x.q[k] = (qmb_real)NAN;
    }
    for (int k = 0; k < 3; k++) {
      x->pos[b][k] = (double)o.x.p[k];
      x->vel[b][k] = (double)o.x.v[k];
      x->angvel[b][k] = (double)o.x.w[k];
    }
    for (int k = 0; k < 4; k++) x->quat[b][k] = (double)o.x.q[k];
    for (int k = 0; k < 12; k++) x->cov[b][k] = (double)o.std[k] * (double)o.std[k];
  }
  qmb_real com[3], com_vel[3];
  qmb_get_com(d, com, com_vel);
  for (int k = 0; k < 3; k++) {
    e->com[k] = (double)com[k];
    e->com_vel[k] = (double)com_vel[k];
  }
  e->res_pos_before = (double)d->res_pos_before;
  e->res_pos_after = (double)d->res_pos_after;
  e->res_vel_before = (double)d->res_vel_before;
  e->res_vel_after = (double)d->res_vel_after;
  e->iter = d->iter;
  e->faults = (int32_t)d->faults;
  qmb_real P0[QMB_NX * QMB_NX];
  e->has_cov = qmb_get_cov(m, d, 0, P0) == QMB_OK;
  for (int r = 0; r < 12; r++)
    for (int c = 0; c < 12; c++) e->root_cov[r][c] = e->has_cov ? (double)P0[r * 12 + c] : 0;
  for (int k = 0; k < 3; k++) {
    e->gyro_bias[k] = (double)d->gyro_bias[k];
    e->acc_bias[k] = (double)d->acc_bias[k];
  }
  for (int c = 0; c < m->ncontact; c++) x->contact[c] = (int8_t)(d->contact_active[c] != 0);
}

/* leg odometry's estimate into x and e (no covariance: zeros) */
static void legodo_states(const est_filter *f, est_states *x, qmb_estimate_t *e) {
  const qmb_model *m = f->t->m;
  legodo_out o;
  legodo_get(f->lo, &o);
  for (int b = 0; b < m->nbody; b++) {
    memcpy(x->pos[b], o.body[b].pos, sizeof x->pos[b]);
    memcpy(x->quat[b], o.body[b].quat, sizeof x->quat[b]);
    memcpy(x->vel[b], o.body[b].vel, sizeof x->vel[b]);
    for (int k = 0; k < 3; k++) x->angvel[b][k] = o.body[b].w[k] + o.w_lead[k];
  }
  memcpy(e->com, o.com, sizeof e->com);
  memcpy(e->com_vel, o.com_vel, sizeof e->com_vel);
  memcpy(e->gyro_bias, o.gyro_bias, sizeof e->gyro_bias);
  e->faults = (int32_t)f->lo->faults;
  e->has_cov = 0; /* no covariance: root_cov and cov_diag are zeros */
  for (int c = 0; c < m->ncontact && c < QMB_MAX_CONTACTS; c++)
    x->contact[c] = (int8_t)(c == o.support);
}

static void publish(est_node *n, est_filter *f, const est_sample *s, int st, int64_t ns) {
  const qmb_model *m = f->t->m;
  int nb = m->nbody;
  est_states x;
  double *rp[5][QMB_MAX_BODIES];
  char *names[QMB_MAX_BODIES];
  qmb_estimate_t e;
  memset(&e, 0, sizeof e);
  memset(&x, 0, sizeof x);
  if (f->kind == EST_KIND_QMB)
    qmb_states(f, &x, &e);
  else
    legodo_states(f, &x, &e);
  for (int b = 0; b < nb; b++) {
    rp[0][b] = x.pos[b];
    rp[1][b] = x.quat[b];
    rp[2][b] = x.vel[b];
    rp[3][b] = x.angvel[b];
    rp[4][b] = x.cov[b];
    names[b] = (char *)f->t->body_name[b];
  }
  e.utime = s->utime;
  e.seq = s->seq;
  e.filter = (char *)f->name;
  e.nbody = nb;
  e.body_name = names;
  e.pos = rp[0];
  e.quat = rp[1];
  e.vel = rp[2];
  e.angvel = rp[3];
  e.cov_diag = rp[4];
  e.status = (int32_t)st;
  e.compute_ns = ns;
  e.ncontact = m->ncontact;
  e.contact = x.contact;
  if (n->publish && qmb_estimate_t_publish(n->lcm, "QMB_ESTIMATE", &e) != 0) n->publish_errors++;
  if (n->log) {
    static char buf[1 << 16];
    int len = qmb_estimate_t_encode(buf, 0, (int)sizeof buf, &e);
    if (len > 0) est_log_write(n, "QMB_ESTIMATE", buf, len, (int64_t)(qmb_port_now_ns() / 1000u));
  }
}

/* ---- start -------------------------------------------------------------------------- */

/* one filter at the root pose (p, q) and the sample's encoders; with a truth,
 * every estimated body found in it is set to its true state */
static int start_one(est_filter *f, const est_sample *s, const est_truth *t, const qmb_real p[3],
                     const qmb_real q[4]) {
  const qmb_model *m = f->t->m;
  qmb_real enc[QMB_MAX_ENCODERS];
  for (int i = 0; i < m->nenc; i++) {
    int j = f->enc_map[i];
    enc[i] =
        (j >= 0 && j < s->nenc && s->enc_valid[j] && isfinite(s->enc[j])) ? (qmb_real)s->enc[j] : 0;
  }
  qmb_status st =
      f->kind == EST_KIND_QMB ? qmb_reset(m, f->d, p, q, enc) : legodo_reset(f->lo, p, q, enc);
  if (st < 0) {
    qt_warn("%s: reset: %s", f->name, qmb_status_str(st));
    return -1;
  }
  int set = 0;
  for (int b = 0; t && f->kind == EST_KIND_QMB && b < m->nbody; b++) {
    int i = f->body_map[b];
    if (i < 0 || i >= t->nbody) continue;
    qmb_state x;
    for (int k = 0; k < 3; k++) {
      x.p[k] = (qmb_real)t->pos[i][k];
      x.v[k] = (qmb_real)t->vel[i][k];
      x.w[k] = (qmb_real)t->angvel[i][k];
    }
    for (int k = 0; k < 4; k++) x.q[k] = (qmb_real)t->quat[i][k];
    st = qmb_set_body(m, f->d, b, &x, NULL);
    if (st < 0)
      qt_warn("%s: qmb_set_body(%s): %s", f->name, f->t->body_name[b], qmb_status_str(st));
    else
      set++;
  }
  if (t && f->kind == EST_KIND_QMB)
    qt_warn("%s: started at seq %lld from the truth (%d of %d bodies set)", f->name,
            (long long)s->seq, set, m->nbody);
  else
    qt_warn("%s: started at seq %lld from the %s root pose and the encoders", f->name,
            (long long)s->seq, t ? "true" : "given");
  return 0;
}

int est_filters_start(est_node *n, const est_sample *s, const est_truth *t) {
  qmb_real p[3], q[4];
  if (t) {
    int tb = n->f[0].body_map[0];
    if (tb < 0 || tb >= t->nbody) {
      qt_warn("the root body %s is not in the truth", n->f[0].t->body_name[0]);
      return -1;
    }
    for (int k = 0; k < 3; k++) p[k] = (qmb_real)t->frame_pos[tb][k];
    for (int k = 0; k < 4; k++) q[k] = (qmb_real)t->quat[tb][k];
  } else {
    for (int k = 0; k < 3; k++) p[k] = (qmb_real)n->start_pos[k];
    for (int k = 0; k < 4; k++) q[k] = (qmb_real)n->start_quat[k];
  }
  uint64_t ns[EST_NFILT];
  for (int k = 0; k < EST_NFILT; k++) {
    uint64_t t0 = qmb_port_now_ns();
    if (start_one(&n->f[k], s, t, p, q) != 0) return -1;
    /* the gyro's latency, as the source declares it (meta_t) */
    est_filter *f = &n->f[k];
    if (f->kind == EST_KIND_QMB)
      (void)qmb_set_gyro_lead(f->t->m, f->d, (qmb_real)n->imu_latency);
    else
      f->lo->p.gyro_lead = n->imu_latency;
    ns[k] = qmb_port_now_ns() - t0;
  }
  /* the first estimate is the start state; its time is that of the start */
  for (int k = 0; k < EST_NFILT; k++) publish(n, &n->f[k], s, QMB_OK, (int64_t)ns[k]);
  return 0;
}

/* ---- one step ------------------------------------------------------------------------- */

void est_filters_step(est_node *n, const est_sample *s, double dt) {
  for (int k = 0; k < EST_NFILT; k++) {
    est_filter *f = &n->f[k];
    const qmb_model *m = f->t->m;
    qmb_input in;
    make_input(f, s, dt, &in);
    uint64_t t0 = qmb_port_now_ns();
    qmb_status st = f->kind == EST_KIND_QMB ? qmb_step(m, f->d, &in) : legodo_step(f->lo, &in);
    uint64_t ns = qmb_port_now_ns() - t0;
    f->steps++;
    if (st < 0) {
      if (st == QMB_ERR_DT && dt > (double)m->opt.dt_max) f->long_gaps++;
      if (f->errors < 5)
        qt_warn("%s: seq %lld: step refused: %s (dt %.4f s)", f->name, (long long)s->seq,
                qmb_status_str(st), dt);
      f->errors++;
    } else if (st > 0) {
      f->warnings++;
    }
    if (st >= 0) {
      unsigned faults = f->kind == EST_KIND_QMB ? f->d->faults : f->lo->faults;
      for (int b = 0; f->kind == EST_KIND_QMB && b < m->nbody; b++)
        if (f->d->body_faults[b]) {
          f->body_fault_steps[b]++;
          f->body_fault_bits[b] |= f->d->body_faults[b];
        }
      for (int bit = 0; bit < EST_NFAULT; bit++)
        if (faults & (1u << bit)) f->fault_steps[bit]++;
    }
    if (ns > f->ns_max) f->ns_max = ns;
    f->ns_sum += (double)ns;
    publish(n, f, s, st, (int64_t)ns);
  }
}
