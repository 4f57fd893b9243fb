/* replay_csv.c - a CSV sensor log (layout v1, README.md) as an LCM event log
 * of qmb.meta_t, qmb.sensor_t and, where the rows carry ground truth,
 * qmb.truth_t - the messages qmb-sim publishes, so the estimator node and the
 * evaluator run on it unchanged.
 *
 * Two passes: the first checks every line (malformed lines and rows whose time
 * does not advance are reported with their line numbers and skipped) and finds
 * the nominal dt (metadata, --dt, or the median interval); the second writes
 * the events. A sample's seq is its time in nominal steps (never less than the
 * previous seq + 1), so missing samples show as seq gaps; its utime is its
 * time since the first row in microseconds. The truth of a row is written with
 * its sample once the next row is read (central differences need it). */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>

#include <lcm/eventlog.h>

#include "qmb_lcm_check.h"
#include "qmb_tool.h"
#include "replay.h"

#define MAX_COLS 512
#define MAX_ENC 64
#define MAX_FSR 16
#define NAME_LEN 64
#define REPORT_MAX 20 /* malformed lines reported one by one */

void replay_note(replay_stats *st, const char *fmt, ...) {
  if (!st || st->nnotes == REPLAY_MAX_NOTES) return;
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(st->notes[st->nnotes], sizeof st->notes[0], fmt, ap);
  va_end(ap);
  qt_warn("%s", st->notes[st->nnotes]);
  st->nnotes++;
}

/* ---- columns ------------------------------------------------------------------------ */

typedef struct cols_ {
  int n;
  char name[MAX_COLS][NAME_LEN + 16];
  int t, acc[3], gyro[3];
  int tp[3], tq[4], tv[3], tw[3], tcom[3], tcomvel[3];
  int nenc, enc[MAX_ENC];
  char enc_name[MAX_ENC][NAME_LEN];
  int nfsr, fsr[MAX_FSR];
  char fsr_name[MAX_FSR][NAME_LEN];
} cols;

static int all_cols(const int *c, int n) {
  for (int i = 0; i < n; i++)
    if (c[i] < 0) return 0;
  return 1;
}

static char *trim(char *s) {
  while (*s == ' ' || *s == '\t') s++;
  size_t n = strlen(s);
  while (n > 0 && (s[n - 1] == ' ' || s[n - 1] == '\t' || s[n - 1] == '\r')) s[--n] = 0;
  return s;
}

/* splits line in place at commas; returns the field count (at most max) */
static int split(char *line, char **f, int max) {
  int n = 0;
  char *p = line;
  for (;;) {
    char *c = strchr(p, ',');
    if (c) *c = 0;
    if (n < max) f[n] = trim(p);
    n++;
    if (!c) break;
    p = c + 1;
  }
  return n;
}

/* the column c in one of the named groups: "acc_" x y z etc. */
static int axis_of(const char *name, const char *prefix, const char *axes) {
  size_t n = strlen(prefix);
  if (strncmp(name, prefix, n) != 0 || strlen(name) != n + 1) return -1;
  const char *a = strchr(axes, name[n]);
  return a ? (int)(a - axes) : -1;
}

/* column i named s in one of the fixed groups (t, acc_x, truth_qw, ...): 1,
 * or 0 if it is none of them */
static int fixed_column(cols *c, const char *s, int i) {
  int a;
  if (strcmp(s, "t") == 0)
    c->t = i;
  else if ((a = axis_of(s, "acc_", "xyz")) >= 0)
    c->acc[a] = i;
  else if ((a = axis_of(s, "gyro_", "xyz")) >= 0)
    c->gyro[a] = i;
  else if ((a = axis_of(s, "truth_p", "xyz")) >= 0)
    c->tp[a] = i;
  else if ((a = axis_of(s, "truth_q", "wxyz")) >= 0)
    c->tq[a] = i;
  else if ((a = axis_of(s, "truth_v", "xyz")) >= 0)
    c->tv[a] = i;
  else if ((a = axis_of(s, "truth_w", "xyz")) >= 0)
    c->tw[a] = i;
  else if ((a = axis_of(s, "truth_com_", "xyz")) >= 0)
    c->tcom[a] = i;
  else if ((a = axis_of(s, "truth_comvel_", "xyz")) >= 0)
    c->tcomvel[a] = i;
  else
    return 0;
  return 1;
}

/* column i named s an encoder ("enc:NAME") or a force sensor ("fsr:NAME"):
 * 1, 0 if it is neither, -1 if there are too many or its name is too long */
static int sensor_column(cols *c, const char *s, int i, long lineno) {
  if (strncmp(s, "enc:", 4) == 0 && s[4]) {
    if (c->nenc == MAX_ENC || strlen(s + 4) >= NAME_LEN) {
      qt_warn("line %ld: too many encoder columns or a name too long (%s)", lineno, s);
      return -1;
    }
    c->enc[c->nenc] = i;
    qt_strlcpy(c->enc_name[c->nenc++], s + 4, NAME_LEN);
    return 1;
  }
  if (strncmp(s, "fsr:", 4) == 0 && s[4]) {
    if (c->nfsr == MAX_FSR || strlen(s + 4) >= NAME_LEN) {
      qt_warn("line %ld: too many force-sensor columns or a name too long (%s)", lineno, s);
      return -1;
    }
    c->fsr[c->nfsr] = i;
    qt_strlcpy(c->fsr_name[c->nfsr++], s + 4, NAME_LEN);
    return 1;
  }
  return 0;
}

static int header(cols *c, char *line, long lineno, replay_stats *st) {
  char *f[MAX_COLS];
  int n = split(line, f, MAX_COLS);
  if (n > MAX_COLS) {
    qt_warn("line %ld: %d columns; at most %d", lineno, n, MAX_COLS);
    return -1;
  }
  memset(c, 0, sizeof *c);
  c->n = n;
  int *groups[] = {&c->t, c->acc, c->gyro, c->tp, c->tq, c->tv, c->tw, c->tcom, c->tcomvel};
  const int sizes[] = {1, 3, 3, 3, 4, 3, 3, 3, 3};
  for (size_t g = 0; g < sizeof sizes / sizeof sizes[0]; g++)
    for (int k = 0; k < sizes[g]; k++) groups[g][k] = -1;
  int encrate = 0, unknown = 0;
  char unknown_list[120] = "";
  for (int i = 0; i < n; i++) {
    const char *s = f[i];
    if (strlen(s) >= NAME_LEN + 8) {
      qt_warn("line %ld: column %d: name too long", lineno, i + 1);
      return -1;
    }
    for (int j = 0; j < i; j++)
      if (strcmp(c->name[j], s) == 0) {
        qt_warn("line %ld: column %s twice", lineno, s);
        return -1;
      }
    qt_strlcpy(c->name[i], s, sizeof c->name[i]);
    if (fixed_column(c, s, i)) continue;
    int sensor = sensor_column(c, s, i, lineno);
    if (sensor < 0) return -1;
    if (sensor) continue;
    if (strncmp(s, "encrate:", 8) == 0) {
      encrate++;
    } else if (unknown++ < 4) {
      size_t l = strlen(unknown_list);
      snprintf(unknown_list + l, sizeof unknown_list - l, "%s%s", l ? " " : "", s);
    }
  }
  if (c->t < 0) {
    qt_warn("line %ld: no column t", lineno);
    return -1;
  }
  if (encrate)
    replay_note(st,
                "%d encrate: columns ignored (sensor_t has no rates: the encoders are "
                "differenced)",
                encrate);
  if (unknown)
    replay_note(st, "%d unknown columns ignored: %s%s", unknown, unknown_list,
                unknown > 4 ? " ..." : "");
  return 0;
}

/* ---- rows --------------------------------------------------------------------------------- */

typedef struct row_ {
  long line;
  double v[MAX_COLS]; /* NaN: not measured */
  int64_t seq, utime;
  double enc[MAX_ENC]; /* encoders held (the last finite value) */
  int have_truth;
  double com[3];
  int have_com;
} row;

static int is_nan_word(const char *s) {
  return (s[0] == 'n' || s[0] == 'N') && (s[1] == 'a' || s[1] == 'A') &&
         (s[2] == 'n' || s[2] == 'N') && !s[3];
}

/* one data line; 0, or -1 (why in *why) */
static int parse_row(const cols *c, char *line, row *r, char *why, size_t cap) {
  char *f[MAX_COLS];
  int n = split(line, f, MAX_COLS);
  if (n != c->n) {
    snprintf(why, cap, "%d fields, the header has %d", n, c->n);
    return -1;
  }
  for (int i = 0; i < n; i++) {
    if (!f[i][0] || is_nan_word(f[i])) {
      r->v[i] = (double)NAN;
    } else if (qt_parse_double(f[i], -1e300, 1e300, &r->v[i]) != 0) {
      snprintf(why, cap, "column %s: '%.32s' is not a finite number", c->name[i], f[i]);
      return -1;
    }
  }
  if (!isfinite(r->v[c->t])) {
    snprintf(why, cap, "no time (column t)");
    return -1;
  }
  return 0;
}

/* a reader of the data lines: header and metadata handled on the way */
typedef struct reader_ {
  FILE *fp;
  char *buf;
  size_t cap;
  long lineno;
  int have_header, quiet;
  cols c;
  double meta_dt;
  double last_t;
  int have_last;
} reader;

static int reader_open(reader *rd, const char *path, int quiet) {
  memset(rd, 0, sizeof *rd);
  rd->fp = fopen(path, "r");
  if (!rd->fp) {
    qt_warn("cannot read %s: %s", path, strerror(errno));
    return -1;
  }
  rd->quiet = quiet;
  return 0;
}

static void reader_close(reader *rd) {
  if (rd->fp) fclose(rd->fp);
  free(rd->buf);
  rd->fp = NULL;
  rd->buf = NULL;
}

/* the next good data row: 1, 0 at the end, -1 on a fatal error */
static int next_row(reader *rd, row *r, replay_stats *st) {
  ssize_t len;
  while ((len = getline(&rd->buf, &rd->cap, rd->fp)) >= 0) {
    rd->lineno++;
    if (!rd->quiet) st->lines++;
    if (len > 0 && rd->buf[len - 1] == '\n') rd->buf[--len] = 0;
    if (len > 0 && rd->buf[len - 1] == '\r') rd->buf[--len] = 0;
    if (rd->lineno == 1) {
      if (strcmp(rd->buf, "# qmb-csv 1") != 0) {
        qt_warn("line 1: not a qmb CSV log (the first line must be '# qmb-csv 1')");
        return -1;
      }
      continue;
    }
    if (rd->buf[0] == '#') {
      if (rd->have_header) continue;
      const char *kv = rd->buf + 1;
      while (*kv == ' ') kv++;
      if (strncmp(kv, "dt=", 3) == 0 && qt_parse_double(kv + 3, 1e-6, 10, &rd->meta_dt) != 0) {
        qt_warn("line %ld: bad '# dt=' value", rd->lineno);
        return -1;
      }
      continue;
    }
    if (!rd->have_header) {
      if (header(&rd->c, rd->buf, rd->lineno, rd->quiet ? NULL : st) != 0) return -1;
      rd->have_header = 1;
      continue;
    }
    if (!rd->buf[0]) continue; /* an empty line */
    char why[160];
    r->line = rd->lineno;
    if (parse_row(&rd->c, rd->buf, r, why, sizeof why) != 0) {
      if (!rd->quiet && st->malformed++ < REPORT_MAX)
        qt_warn("line %ld: malformed: %s", rd->lineno, why);
      continue;
    }
    double t = r->v[rd->c.t];
    if (rd->have_last && !(t > rd->last_t)) {
      if (!rd->quiet && st->not_increasing++ < REPORT_MAX)
        qt_warn("line %ld: time %.9g s is not after the previous row's %.9g s; skipped", rd->lineno,
                t, rd->last_t);
      continue;
    }
    rd->last_t = t;
    rd->have_last = 1;
    return 1;
  }
  if (!rd->have_header) {
    qt_warn("no header line");
    return -1;
  }
  return 0;
}

static int cmp_double(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

/* ---- writing ------------------------------------------------------------------------------- */

typedef struct writer_ {
  lcm_eventlog_t *log;
  int64_t events;
} writer;

static int put(writer *w, const char *ch, const void *buf, int len, int64_t ts) {
  lcm_eventlog_event_t ev;
  memset(&ev, 0, sizeof ev);
  ev.eventnum = w->events++;
  ev.timestamp = ts;
  ev.channellen = (int32_t)strlen(ch);
  ev.channel = (char *)ch;
  ev.datalen = len;
  ev.data = (void *)buf;
  return lcm_eventlog_write_event(w->log, &ev);
}

static double val(const row *r, int col) { return col >= 0 ? r->v[col] : (double)NAN; }

static int finite_cols(const row *r, const int *c, int n) {
  for (int i = 0; i < n; i++)
    if (!isfinite(val(r, c[i]))) return 0;
  return 1;
}

/* central (or one-sided) difference of x between rows a and b */
static void diff3(double out[3], const double a[3], double ta, const double b[3], double tb) {
  for (int k = 0; k < 3; k++) out[k] = (b[k] - a[k]) / (tb - ta);
}

typedef struct conv_ {
  const cols *c;
  const est_model_set *set;
  writer w;
  replay_stats *st;
  double dt, t0;
  int enc_map[QMB_MAX_ENCODERS]; /* model encoder -> CSV encoder column index */
} conv;

static void frame_quat(const conv *cv, const row *r, double q[4]) {
  for (int k = 0; k < 4; k++) q[k] = val(r, cv->c->tq[k]);
  qt_quat_normalize(q);
}

/* the sample of row cur (prev may be NULL) */
static int emit_sensor(conv *cv, const row *prev, const row *cur) {
  const cols *c = cv->c;
  replay_stats *st = cv->st;
  static uint8_t buf[1 << 16];
  qmb_sensor_t s;
  memset(&s, 0, sizeof s);
  s.utime = cur->utime;
  s.seq = cur->seq;
  s.dt = prev ? (double)(cur->utime - prev->utime) * 1e-6 : 0;
  s.acc_valid = finite_cols(cur, c->acc, 3);
  for (int k = 0; k < 3; k++) {
    s.acc[k] = val(cur, c->acc[k]);
    s.gyro[k] = val(cur, c->gyro[k]);
    s.gyro_valid[k] = (int8_t)isfinite(s.gyro[k]);
    if (c->acc[k] >= 0 && !isfinite(s.acc[k])) st->unmeasured++;
    if (c->gyro[k] >= 0 && !isfinite(s.gyro[k])) st->unmeasured++;
  }
  double enc[MAX_ENC], fsr[MAX_FSR];
  int8_t enc_valid[MAX_ENC];
  s.nenc = c->nenc;
  for (int i = 0; i < c->nenc; i++) {
    enc[i] = val(cur, c->enc[i]);
    enc_valid[i] = (int8_t)isfinite(enc[i]);
    if (!enc_valid[i]) st->unmeasured++;
  }
  s.nfsr = c->nfsr;
  for (int i = 0; i < c->nfsr; i++) {
    fsr[i] = val(cur, c->fsr[i]);
    if (!isfinite(fsr[i])) st->unmeasured++;
    if (fsr[i] < 0) st->negative_fsr++;
  }
  s.enc = enc;
  s.enc_valid = enc_valid;
  s.fsr = fsr;
  int len = qmb_sensor_t_encode(buf, 0, (int)sizeof buf, &s);
  if (len < 0 || put(&cv->w, "QMB_SENSOR", buf, len, s.utime) != 0) return -1;
  st->rows++;
  return 0;
}

/* the true velocities of row cur: from its columns, else differenced
 * between the rows a and b (times ta, tb; a == b: zero) */
typedef struct truth_vel_ {
  double v[3], w[3], com[3], comvel[3];
} truth_vel;

static void truth_velocities(const conv *cv, const row *cur, const row *a, const row *b,
                             truth_vel *tv) {
  const cols *c = cv->c;
  double ta = (double)a->utime * 1e-6, tb = (double)b->utime * 1e-6;
  if (finite_cols(cur, c->tv, 3)) {
    for (int k = 0; k < 3; k++) tv->v[k] = val(cur, c->tv[k]);
  } else if (a != b) {
    double pa[3], pb[3];
    for (int k = 0; k < 3; k++) {
      pa[k] = val(a, c->tp[k]);
      pb[k] = val(b, c->tp[k]);
    }
    diff3(tv->v, pa, ta, pb, tb);
  } else {
    memset(tv->v, 0, sizeof tv->v);
  }
  if (finite_cols(cur, c->tw, 3)) {
    for (int k = 0; k < 3; k++) tv->w[k] = val(cur, c->tw[k]);
  } else if (a != b) {
    double qa[4], qb[4], qi[4], dq[4];
    frame_quat(cv, a, qa);
    frame_quat(cv, b, qb);
    qt_quat_conj(qi, qa);
    qt_quat_mul(dq, qb, qi);
    qt_quat_log(tv->w, dq);
    for (int k = 0; k < 3; k++) tv->w[k] /= tb - ta;
  } else {
    memset(tv->w, 0, sizeof tv->w);
  }
  if (cur->have_com) {
    memcpy(tv->com, cur->com, sizeof tv->com);
  } else {
    memset(tv->com, 0, sizeof tv->com);
  }
  if (finite_cols(cur, c->tcomvel, 3)) {
    for (int k = 0; k < 3; k++) tv->comvel[k] = val(cur, c->tcomvel[k]);
  } else if (a != b && a->have_com && b->have_com) {
    diff3(tv->comvel, a->com, ta, b->com, tb);
  } else {
    memset(tv->comvel, 0, sizeof tv->comvel);
  }
}

/* the truth of row cur: the root body (the table's body 0); prev and next
 * may be NULL */
static int emit_truth(conv *cv, const row *prev, const row *cur, const row *next) {
  const cols *c = cv->c;
  static uint8_t buf[1 << 16];
  const qmb_model *m = cv->set->qmb.m;
  double fp[3], q[4], ip[3], rip[3];
  for (int k = 0; k < 3; k++) {
    fp[k] = val(cur, c->tp[k]);
    ip[k] = (double)m->body[0].ipos[k];
  }
  frame_quat(cv, cur, q);
  const row *a = prev && prev->have_truth ? prev : cur, *b = next && next->have_truth ? next : cur;
  truth_vel tv;
  truth_velocities(cv, cur, a, b, &tv);
  /* body 0's centre of mass and its velocity from the frame origin */
  double pos[3], vel[3], cr[3], *w = tv.w;
  qt_quat_rotate(rip, q, ip);
  cr[0] = w[1] * rip[2] - w[2] * rip[1];
  cr[1] = w[2] * rip[0] - w[0] * rip[2];
  cr[2] = w[0] * rip[1] - w[1] * rip[0];
  for (int k = 0; k < 3; k++) {
    pos[k] = fp[k] + rip[k];
    vel[k] = tv.v[k] + cr[k];
  }
  double *rp[5] = {pos, q, vel, w, fp};
  qmb_truth_t t;
  memset(&t, 0, sizeof t);
  t.utime = cur->utime;
  t.seq = cur->seq;
  t.nbody = 1;
  t.pos = &rp[0];
  t.quat = &rp[1];
  t.vel = &rp[2];
  t.angvel = &rp[3];
  t.frame_pos = &rp[4];
  memcpy(t.com, tv.com, sizeof tv.com);
  memcpy(t.com_vel, tv.comvel, sizeof tv.comvel);
  t.ncontact = 0;
  int len = qmb_truth_t_encode(buf, 0, (int)sizeof buf, &t);
  if (len < 0 || put(&cv->w, "QMB_TRUTH", buf, len, t.utime) != 0) return -1;
  cv->st->truth_rows++;
  return 0;
}

/* the sample (and truth) of row cur; prev and next may be NULL */
static int emit(conv *cv, const row *prev, const row *cur, const row *next) {
  if (emit_sensor(cv, prev, cur) != 0) return -1;
  return cur->have_truth ? emit_truth(cv, prev, cur, next) : 0;
}

/* derived values of a freshly read row: seq, utime, held encoders, truth, CoM */
static void derive(conv *cv, const row *prev, row *r) {
  const cols *c = cv->c;
  double t = r->v[c->t];
  r->utime = (int64_t)llround((t - cv->t0) * 1e6);
  int64_t seq = (int64_t)llround((t - cv->t0) / cv->dt);
  r->seq = prev && seq <= prev->seq ? prev->seq + 1 : seq;
  for (int i = 0; i < c->nenc; i++) {
    double e = r->v[c->enc[i]];
    r->enc[i] = isfinite(e) ? e : (prev ? prev->enc[i] : 0);
  }
  r->have_truth = all_cols(c->tp, 3) && all_cols(c->tq, 4) && finite_cols(r, c->tp, 3) &&
                  finite_cols(r, c->tq, 4);
  r->have_com = 0;
  if (finite_cols(r, c->tcom, 3)) {
    for (int k = 0; k < 3; k++) r->com[k] = r->v[c->tcom[k]];
    r->have_com = 1;
  } else if (r->have_truth) {
    const qmb_model *m = cv->set->qmb.m;
    qmb_real enc[QMB_MAX_ENCODERS], p[3], q[4], com[3];
    double qq[4];
    frame_quat(cv, r, qq);
    for (int k = 0; k < 3; k++) p[k] = (qmb_real)r->v[c->tp[k]];
    for (int k = 0; k < 4; k++) q[k] = (qmb_real)qq[k];
    for (int i = 0; i < m->nenc; i++) enc[i] = cv->enc_map[i] >= 0 ? r->enc[cv->enc_map[i]] : 0;
    if (qmb_kinematic_com(m, p, q, enc, com) == QMB_OK) {
      for (int k = 0; k < 3; k++) r->com[k] = (double)com[k];
      r->have_com = 1;
    }
  }
}

static int write_meta(conv *cv, double duration, int have_truth) {
  const cols *c = cv->c;
  static uint8_t buf[1 << 16];
  char *enc[MAX_ENC], *fsr[MAX_FSR], *body[1];
  for (int i = 0; i < c->nenc; i++) enc[i] = (char *)c->enc_name[i];
  for (int i = 0; i < c->nfsr; i++) fsr[i] = (char *)c->fsr_name[i];
  body[0] = (char *)cv->set->qmb.body_name[0];
  qmb_meta_t mt;
  memset(&mt, 0, sizeof mt);
  mt.utime = 0;
  mt.model = "csv";
  mt.scenario = "replay";
  mt.seed = 0;
  mt.dt = cv->dt;
  mt.duration = duration;
  mt.nenc = c->nenc;
  mt.enc_name = enc;
  mt.nfsr = c->nfsr;
  mt.fsr_name = fsr;
  mt.nbody = have_truth ? 1 : 0;
  mt.body_name = body;
  char options[64];
  snprintf(options, sizeof options, "source=csv imu_latency=%.9g", cv->st->imu_latency);
  mt.options = options;
  int len = qmb_meta_t_encode(buf, 0, (int)sizeof buf, &mt);
  return len < 0 ? -1 : put(&cv->w, "QMB_META", buf, len, 0);
}

/* pass 1: every line checked; the rows' times (*nt of them, malloc'ed), the
 * columns and the metadata's dt; NULL if the file is unusable */
static double *pass1_times(const char *path, replay_stats *st, row *r, cols *c, double *meta_dt,
                           size_t *nt) {
  reader rd;
  if (reader_open(&rd, path, 0) != 0) return NULL;
  size_t capt = 0;
  double *times = NULL;
  int res;
  *nt = 0;
  while ((res = next_row(&rd, r, st)) == 1) {
    if (*nt == capt) {
      capt = capt ? 2 * capt : 4096;
      double *nt2 = realloc(times, capt * sizeof *times);
      if (!nt2) qt_die("out of memory");
      times = nt2;
    }
    times[(*nt)++] = r->v[rd.c.t];
  }
  *c = rd.c;
  *meta_dt = rd.meta_dt;
  reader_close(&rd);
  if (res < 0 || *nt == 0) {
    if (res == 0) qt_warn("%s: no data row", path);
    free(times);
    return NULL;
  }
  return times;
}

/* the nominal dt (metadata, --dt, the median interval or 5 ms), the uneven
 * intervals, gaps and missing samples; returns the log's duration */
static double nominal_dt(replay_stats *st, double meta_dt, double dt_opt, const double *times,
                         size_t nt) {
  st->t0 = times[0];
  if (meta_dt > 0) {
    st->dt = meta_dt;
    st->dt_from = "metadata";
  } else if (dt_opt > 0) {
    st->dt = dt_opt;
    st->dt_from = "--dt";
  } else if (nt >= 2) {
    double *d = qt_calloc(nt - 1, sizeof *d);
    for (size_t i = 1; i < nt; i++) d[i - 1] = times[i] - times[i - 1];
    qsort(d, nt - 1, sizeof *d, cmp_double);
    st->dt = d[(nt - 1) / 2];
    st->dt_from = "median";
    free(d);
  } else {
    st->dt = 0.005;
    st->dt_from = "default";
  }
  for (size_t i = 1; i < nt; i++) {
    double d = times[i] - times[i - 1];
    if (fabs(d - st->dt) > 0.1 * st->dt) st->uneven++;
    if (d >= 1.5 * st->dt) {
      st->gaps++;
      st->missing += (long)llround(d / st->dt) - 1;
    }
  }
  return times[nt - 1] - times[0] + st->dt;
}

/* the model's encoders in the CSV; notes on what is not there */
static void map_columns(conv *cv, int truth_cols) {
  const cols *c = cv->c;
  const est_model_set *set = cv->set;
  replay_stats *st = cv->st;
  const qmb_model *m = set->qmb.m;
  int miss = 0;
  for (int i = 0; i < m->nenc; i++) {
    cv->enc_map[i] = -1;
    for (int j = 0; j < c->nenc; j++)
      if (strcmp(c->enc_name[j], set->qmb.enc_name[i]) == 0) cv->enc_map[i] = j;
    miss += cv->enc_map[i] < 0;
  }
  if (miss) replay_note(st, "%d of the model's %d encoders have no enc: column", miss, m->nenc);
  if (truth_cols) {
    if (!all_cols(c->tcom, 3)) {
      st->com_from_kinematics = 1;
      replay_note(st,
                  "no truth_com_* columns: the true CoM is computed from the true root pose "
                  "and the encoders with the model table %s",
                  set->qmb.name);
    }
    if (!all_cols(c->tcomvel, 3)) {
      st->comvel_differenced = 1;
      replay_note(st, "no truth_comvel_* columns: the true CoM velocity is differenced (central)");
    }
    if (!all_cols(c->tv, 3) || !all_cols(c->tw, 3)) {
      st->rootvel_missing = 1;
      replay_note(st,
                  "no truth_v* / truth_w* columns: the root's true velocities are "
                  "differenced (central)");
    }
  } else if (c->tp[0] >= 0 || c->tq[0] >= 0) {
    replay_note(st,
                "incomplete truth columns (truth_px..pz and truth_qw..qz are needed): no "
                "ground truth");
  }
}

/* pass 2: the rows through a ring of three (previous, current, next) */
static int pass2_rows(conv *cv, const char *path, row *ring[3]) {
  reader rd;
  if (reader_open(&rd, path, 1) != 0) return -1;
  row *prev = NULL, *cur = NULL, *next = ring[0];
  int k = 0, res = 0, rc = 0;
  while (rc == 0 && (res = next_row(&rd, next, cv->st)) == 1) {
    derive(cv, cur, next);
    if (cur && emit(cv, prev, cur, next) != 0) rc = -1;
    prev = cur;
    cur = next;
    k++;
    next = ring[k % 3];
  }
  if (res < 0) rc = -1;
  if (rc == 0 && cur && emit(cv, prev, cur, NULL) != 0) rc = -1;
  reader_close(&rd);
  return rc;
}

int replay_csv_convert(const char *path, const char *out, const est_model_set *set, double dt_opt,
                       replay_stats *st) {
  static row r0, r1, r2;
  cols c;
  double meta_dt;
  size_t nt;
  double *times = pass1_times(path, st, &r0, &c, &meta_dt, &nt);
  if (!times) return -1;
  int truth_cols = all_cols(c.tp, 3) && all_cols(c.tq, 4);
  double duration = nominal_dt(st, meta_dt, dt_opt, times, nt);
  free(times);

  conv cv;
  memset(&cv, 0, sizeof cv);
  cv.c = &c;
  cv.set = set;
  cv.st = st;
  cv.dt = st->dt;
  cv.t0 = st->t0;
  map_columns(&cv, truth_cols);

  cv.w.log = lcm_eventlog_create(out, "w");
  if (!cv.w.log) {
    qt_warn("cannot write %s: %s", out, strerror(errno));
    return -1;
  }
  int rc = write_meta(&cv, duration, truth_cols);
  row *ring[3] = {&r0, &r1, &r2};
  if (rc == 0 && pass2_rows(&cv, path, ring) != 0) rc = -1;
  lcm_eventlog_destroy(cv.w.log);
  if (rc != 0) qt_warn("writing %s failed", out);
  if (st->truth_rows == 0 && truth_cols) replay_note(st, "no row has complete ground truth");
  return rc;
}
