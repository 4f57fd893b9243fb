/* est_lcm.c - the estimator node's LCM side: subscriptions, checked decoding
 * (every bad payload counted by channel and kind, then dropped), bounded
 * copies of the messages, the --log recorder. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "est_node.h"
#include "qmb_port.h"
#include "qmb_tool.h"

static const char *const g_channel[EST_NCH] = {"QMB_SENSOR", "QMB_TRUTH", "QMB_META"};

void est_log_write(est_node *n, const char *channel, const void *data, int len, int64_t ts) {
  if (!n->log) return;
  lcm_eventlog_event_t ev;
  memset(&ev, 0, sizeof ev);
  ev.eventnum = n->log_events++;
  ev.timestamp = ts;
  ev.channellen = (int32_t)strlen(channel);
  ev.datalen = len;
  ev.channel = (char *)channel;
  ev.data = (void *)data;
  if (lcm_eventlog_write_event(n->log, &ev) != 0) {
    qt_warn("writing the log failed: %s", strerror(errno));
    lcm_eventlog_destroy(n->log);
    n->log = NULL;
  }
}

/* the recorder: every message received, as received */
static void on_raw(const lcm_recv_buf_t *rb, const char *channel, void *user) {
  est_node *n = user;
  est_log_write(n, channel, rb->data, (int)rb->data_size, rb->recv_utime);
}

static void heard(est_node *n) {
  n->msgs++;
  n->last_msg_ns = qmb_port_now_ns();
}

/* ---- meta_t ------------------------------------------------------------------- */

/* a bounded copy of a name list; 0 if it does not fit */
static int copy_names(char (*dst)[EST_NAME_LEN], int cap, char *const *src, int n) {
  if (n < 0 || n > cap) return 0;
  for (int i = 0; i < n; i++) {
    if (strnlen(src[i], EST_NAME_LEN) >= EST_NAME_LEN) return 0;
    qt_strlcpy(dst[i], src[i], EST_NAME_LEN);
  }
  return 1;
}

/* meta_t.options' "imu_latency=S": how old the IMU samples are at their
 * time stamp (s), the filters' gyro lead; 0 without the key. A value that
 * is not a number within 0..QMB_GYRO_LEAD_MAX is refused (0) with a
 * warning. */
static double options_imu_latency(const char *opt) {
  static const char key[] = "imu_latency=";
  const size_t kl = sizeof key - 1;
  for (const char *p = opt; p && (p = strstr(p, key)) != NULL; p += kl) {
    if (p != opt && p[-1] != ' ') continue;
    char *end;
    const double v = strtod(p + kl, &end);
    if (end == p + kl || (*end && *end != ' ') || !isfinite(v) || v < 0 ||
        v > (double)QMB_GYRO_LEAD_MAX) {
      qt_warn("meta_t: imu_latency not a number of seconds in 0..%g: ignored (no gyro lead)",
              (double)QMB_GYRO_LEAD_MAX);
      return 0;
    }
    return v;
  }
  return 0;
}

static void on_meta(const lcm_recv_buf_t *rb, const char *ch, void *user) {
  (void)ch;
  est_node *n = user;
  heard(n);
  qmb_meta_t m;
  int r = qmb_meta_t_decode_checked(rb->data, (long)rb->data_size, &m);
  if (r < 0) {
    qmb_lcm_drops_add(&n->drops[EST_CH_META], r);
    return;
  }
  n->metas++;
  static est_names nm;
  int ok = copy_names(nm.enc, EST_MAX_ENC, m.enc_name, m.nenc) &&
           copy_names(nm.fsr, EST_MAX_FSR, m.fsr_name, m.nfsr) &&
           copy_names(nm.body, EST_MAX_BODY, m.body_name, m.nbody) && isfinite(m.dt) && m.dt > 0 &&
           m.dt < 10 && isfinite(m.duration) && m.duration >= 0;
  if (!ok) {
    if (n->meta_refused++ < 3)
      qt_warn(
          "meta_t refused: beyond this node's capacity (%d enc, %d fsr, %d bodies, names < %d "
          "bytes) or a bad dt / duration",
          m.nenc, m.nfsr, m.nbody, EST_NAME_LEN);
  } else {
    nm.nenc = m.nenc;
    nm.nfsr = m.nfsr;
    nm.nbody = m.nbody;
    if (!n->have_meta) {
      n->have_meta = 1;
      n->names = nm;
      n->duration = m.duration;
      n->dt = m.dt;
      n->imu_latency = options_imu_latency(m.options);
      est_seq_init(&n->seq, m.dt);
      fprintf(stderr,
              "%s: run: model %.*s, scenario %.*s, seed %lld, dt %g s, %g s, gyro lead %g s\n",
              qt_prog(), EST_NAME_LEN, m.model, EST_NAME_LEN, m.scenario, (long long)m.seed, m.dt,
              m.duration, n->imu_latency);
      est_filters_map(n);
    } else if (memcmp(&nm, &n->names, sizeof nm) != 0) {
      /* the names stay those of the run; a restart of the source adopts these */
      if (!n->names_pending) qt_warn("a meta_t with other names: taken at a restart of the source");
      n->names_next = nm;
      n->names_pending = 1;
      n->next_duration = m.duration;
      n->next_dt = m.dt;
    }
    est_core_meta(n, m.utime);
  }
  qmb_meta_t_decode_cleanup(&m);
}

/* ---- truth_t ------------------------------------------------------------------ */

static void on_truth(const lcm_recv_buf_t *rb, const char *ch, void *user) {
  (void)ch;
  est_node *n = user;
  heard(n);
  qmb_truth_t m;
  int r = qmb_truth_t_decode_checked(rb->data, (long)rb->data_size, &m);
  if (r < 0) {
    qmb_lcm_drops_add(&n->drops[EST_CH_TRUTH], r);
    return;
  }
  if (m.seq < 0 || m.seq > EST_SEQ_MAX || m.utime < 0 || m.utime > EST_UTIME_MAX) {
    n->truth_refused++;
  } else {
    est_truth *t = &n->tr[est_ring(m.seq)];
    t->valid = 1;
    t->utime = m.utime;
    t->seq = m.seq;
    memcpy(t->com, m.com, sizeof t->com);
    t->ncontact = m.ncontact < 2 ? m.ncontact : 2;
    for (int c = 0; c < t->ncontact; c++) t->contact[c] = m.contact[c];
    t->nbody = m.nbody < EST_MAX_BODY ? m.nbody : EST_MAX_BODY;
    for (int b = 0; b < t->nbody; b++) {
      memcpy(t->pos[b], m.pos[b], sizeof t->pos[b]);
      memcpy(t->quat[b], m.quat[b], sizeof t->quat[b]);
      memcpy(t->vel[b], m.vel[b], sizeof t->vel[b]);
      memcpy(t->angvel[b], m.angvel[b], sizeof t->angvel[b]);
      memcpy(t->frame_pos[b], m.frame_pos[b], sizeof t->frame_pos[b]);
    }
    if (n->initialised) est_diag_truth(n, m.seq);
  }
  qmb_truth_t_decode_cleanup(&m);
}

/* ---- sensor_t ----------------------------------------------------------------- */

static void on_sensor(const lcm_recv_buf_t *rb, const char *ch, void *user) {
  (void)ch;
  est_node *n = user;
  heard(n);
  qmb_sensor_t m;
  int r = qmb_sensor_t_decode_checked(rb->data, (long)rb->data_size, &m);
  if (r < 0) {
    qmb_lcm_drops_add(&n->drops[EST_CH_SENSOR], r);
    return;
  }
  n->received++;
  static est_sample s;
  memset(&s, 0, sizeof s);
  s.utime = m.utime;
  s.seq = m.seq;
  s.dt = m.dt;
  s.acc_valid = m.acc_valid != 0;
  memcpy(s.acc, m.acc, sizeof s.acc);
  for (int k = 0; k < 3; k++) s.gyro_valid[k] = m.gyro_valid[k] != 0;
  memcpy(s.gyro, m.gyro, sizeof s.gyro);
  s.nenc = m.nenc < EST_MAX_ENC ? m.nenc : EST_MAX_ENC;
  for (int i = 0; i < s.nenc; i++) {
    s.enc[i] = m.enc[i];
    s.enc_valid[i] = m.enc_valid[i] != 0;
  }
  s.nfsr = m.nfsr < EST_MAX_FSR ? m.nfsr : EST_MAX_FSR;
  for (int i = 0; i < s.nfsr; i++) s.fsr[i] = m.fsr[i];
  qmb_sensor_t_decode_cleanup(&m);
  est_core_queue(n, &s);
}

/* ---- set-up and tear-down ------------------------------------------------------ */

int est_lcm_open(est_node *n, const char *url, const char *logpath, int replay) {
  n->lcm = lcm_create(url);
  if (!n->lcm) {
    qt_warn("cannot create LCM for %s", url ? url : "(default)");
    return -1;
  }
  int k = 0;
  if (logpath) {
    n->log = lcm_eventlog_create(logpath, "w");
    if (!n->log) {
      qt_warn("cannot write %s: %s", logpath, strerror(errno));
      return -1;
    }
    n->sub[k++] = lcm_subscribe(n->lcm, "QMB_(SENSOR|TRUTH|META)", on_raw, n);
  }
  lcm_msg_handler_t h[EST_NCH] = {on_sensor, on_truth, on_meta};
  for (int c = EST_NCH - 1; c >= 0; c--) { /* meta, truth, sensor */
    lcm_subscription_t *s = lcm_subscribe(n->lcm, g_channel[c], h[c], n);
    if (!s) {
      qt_warn("cannot subscribe to %s", g_channel[c]);
      return -1;
    }
    /* keep up with 200 Hz bursts without losing samples in the kernel */
    if (!replay && c != EST_CH_META) lcm_subscription_set_queue_capacity(s, 200);
    n->sub[k++] = s;
  }
  return 0;
}

void est_lcm_close(est_node *n) {
  for (int k = 0; k < EST_NCH + 1; k++)
    if (n->sub[k]) {
      lcm_unsubscribe(n->lcm, n->sub[k]);
      n->sub[k] = NULL;
    }
  if (n->log) lcm_eventlog_destroy(n->log);
  n->log = NULL;
  if (n->lcm) lcm_destroy(n->lcm);
  n->lcm = NULL;
}

const char *est_channel_name(int c) { return c >= 0 && c < EST_NCH ? g_channel[c] : "?"; }
