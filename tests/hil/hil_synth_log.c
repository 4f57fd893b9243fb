/* hil_synth_log.c - writes a synthetic LCM log with known errors for the
 * evaluator tests (check_eval_synth.py checks qmb-eval's report against the
 * values built in here; check_eval_damage.py mangles it).
 *
 *   hil_synth_log [--filters LIST] [--wild-seq SEQ] LOG
 *     --filters LIST  comma-separated filters to write (default
 *                     qmb,leg_odometry,ukf)
 *     --wild-seq SEQ  the truth of sample 300 carries seq SEQ instead
 *
 * 1001 samples at 5 ms (5 s). The truth CoM walks +x at 0.07 m/s, the torso
 * yaws at 0.1 rad/s (world z); both feet are in contact until 0.5 s, then
 * the left one lifts. The gyro (x, y measured) reads bias (0.01, -0.02) plus
 * an error of +-0.003 (alternating) on x and 0.004 on y from 0.5 s on.
 *   "qmb": CoM off by (0.01, 0, 0), torso CoM too; torso exact otherwise;
 *          CoM and torso velocity off by (0, 0.02, 0); estimate for seq 500
 *          missing. root_cov: position block [[2,1,0],[1,2,0],[0,0,1]] 1e-4
 *          (NEES 2/3), velocity 4e-4 I (NEES 1), the rest 1e-4 I.
 *   "leg_odometry": CoM off by (0, 0, 0.005), roll off by 0.01 rad,
 *          angular velocity off by (0.02, 0, 0) (world); no covariance.
 *   "ukf": CoM and torso CoM off by (0, 0.1 t, 0), yaw off by 0.2 rad,
 *          angular velocity off by (0, 0, 0.3); seq 700 non-finite.
 *          root_cov: position 0.0025 I (NEES 4 t^2), orientation 0.01 I
 *          (NEES 4), velocity 1e-4 I, angular velocity 0.03 I (NEES 3).
 * Encoded with the generated codecs. */
#define _POSIX_C_SOURCE 200809L
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <lcm/eventlog.h>

#include "qmb_estimate_t.h"
#include "qmb_meta_t.h"
#include "qmb_sensor_t.h"
#include "qmb_tool.h"
#include "qmb_truth_t.h"

#define N 1001
#define NB 2
#define WILD_AT 300

static lcm_eventlog_t *g_log;
static int64_t g_eventnum;
static char g_buf[1 << 16];

static void put(const char *ch, int len, int64_t ts) {
  if (len < 0) qt_die("encoding a %s message failed", ch);
  lcm_eventlog_event_t ev;
  memset(&ev, 0, sizeof ev);
  ev.eventnum = g_eventnum++;
  ev.timestamp = ts;
  ev.channellen = (int32_t)strlen(ch);
  ev.datalen = len;
  ev.channel = (char *)ch;
  ev.data = g_buf;
  if (lcm_eventlog_write_event(g_log, &ev) != 0) qt_die("writing the log failed");
}

/* the generated codecs take arrays of row pointers */
static double **rows(double **ptr, double *base, int n, int w) {
  for (int i = 0; i < n; i++) ptr[i] = base + (size_t)i * (size_t)w;
  return ptr;
}

/* the bodies of a truth_t or an estimate_t msg: pos, quat, vel, angvel of
 * the nb bodies of the state st (through the row pointers rp[0..3][nb]), com
 * and com_vel */
#define SET_BODIES(msg, rp, st, nb)                           \
  do {                                                        \
    (msg).pos = rows((rp)[0], (st).pos[0], nb, 3);            \
    (msg).quat = rows((rp)[1], (st).quat[0], nb, 4);          \
    (msg).vel = rows((rp)[2], (st).vel[0], nb, 3);            \
    (msg).angvel = rows((rp)[3], (st).angvel[0], nb, 3);      \
    memcpy((msg).com, (st).com, sizeof(msg).com);             \
    memcpy((msg).com_vel, (st).com_vel, sizeof(msg).com_vel); \
  } while (0)

static void yaw_quat(double q[4], double yaw) {
  q[0] = cos(yaw / 2);
  q[1] = 0;
  q[2] = 0;
  q[3] = sin(yaw / 2);
}

static void write_meta(void) {
  char *names[NB] = {"torso", "l_thigh"};
  qmb_meta_t meta;
  memset(&meta, 0, sizeof meta);
  meta.model = "synthetic.xml";
  meta.scenario = "walk";
  meta.options = "synthetic=1";
  meta.seed = 42;
  meta.dt = 0.005;
  meta.duration = 5.0;
  meta.nbody = NB;
  meta.body_name = names;
  put("QMB_META", qmb_meta_t_encode(g_buf, 0, sizeof g_buf, &meta), 0);
}

/* the true state of sample k */
typedef struct state_ {
  double pos[NB][3], quat[NB][4], vel[NB][3], angvel[NB][3], com[3], com_vel[3];
} state;

static void truth_state(state *s, double t) {
  memset(s, 0, sizeof *s);
  for (int b = 0; b < NB; b++) {
    yaw_quat(s->quat[b], 0.1 * t);
    s->pos[b][0] = 0.07 * t;
    s->pos[b][2] = 0.3 - 0.1 * b;
    s->vel[b][0] = 0.07;
    s->angvel[b][2] = 0.1;
  }
  s->com[0] = 0.07 * t;
  s->com[2] = 0.25;
  s->com_vel[0] = 0.07;
}

static void write_truth(const state *s, int k, int64_t seq, int64_t ut) {
  double t = k * 0.005;
  double fpos[NB][3];
  memset(fpos, 0, sizeof fpos);
  int8_t contact[2] = {t < 0.5, 1};
  double cforce[2] = {t < 0.5 ? 25 : 0, 50};
  state c = *s;
  qmb_truth_t tr;
  memset(&tr, 0, sizeof tr);
  tr.utime = ut;
  tr.seq = seq;
  tr.nbody = NB;
  double *rp[5][NB];
  SET_BODIES(tr, rp, c, NB);
  tr.frame_pos = rows(rp[4], fpos[0], NB, 3);
  tr.ncontact = 2;
  tr.contact = contact;
  tr.contact_force = cforce;
  put("QMB_TRUTH", qmb_truth_t_encode(g_buf, 0, sizeof g_buf, &tr), ut);
}

static void write_sensor(int k, int64_t ut) {
  double t = k * 0.005;
  qmb_sensor_t s;
  memset(&s, 0, sizeof s);
  s.utime = ut;
  s.seq = k;
  s.dt = k ? 0.005 : 0;
  s.acc_valid = 1;
  s.acc[2] = 9.81;
  s.gyro_valid[0] = s.gyro_valid[1] = 1;
  s.gyro[0] = 0.01 + (k % 2 ? -0.003 : 0.003);
  s.gyro[1] = -0.02 + (t >= 0.5 ? 0.004 : 0);
  put("QMB_SENSOR", qmb_sensor_t_encode(g_buf, 0, sizeof g_buf, &s), ut);
}

static void diag_block(double cov[12][12], int blk, double v) {
  for (int i = 0; i < 3; i++) cov[3 * blk + i][3 * blk + i] = v;
}

/* filter f: 0 qmb, 1 leg_odometry, 2 ukf */
static void write_estimate(const state *s, int f, int k, int64_t ut) {
  static const char *const fname[3] = {"qmb", "leg_odometry", "ukf"};
  double t = k * 0.005;
  int nb = f == 0 ? NB : 1;
  char *en[NB] = {"torso", "l_thigh"};
  state e = *s;
  double ecov[NB][12];
  memset(ecov, 0, sizeof ecov);
  qmb_estimate_t m;
  memset(&m, 0, sizeof m);
  m.utime = ut;
  m.seq = k;
  m.filter = (char *)fname[f];
  m.nbody = nb;
  m.body_name = en;
  if (f == 0) {
    e.com[0] += 0.01;
    e.pos[0][0] += 0.01;
    e.com_vel[1] += 0.02;
    e.vel[0][1] += 0.02;
    m.has_cov = 1;
    for (int b = 0; b < 4; b++) diag_block(m.root_cov, b, b == 2 ? 4e-4 : 1e-4);
    m.root_cov[0][0] = m.root_cov[1][1] = 2e-4;
    m.root_cov[0][1] = m.root_cov[1][0] = 1e-4;
  } else if (f == 1) {
    e.com[2] += 0.005;
    double qr[4] = {cos(0.005), sin(0.005), 0, 0}, q[4];
    qt_quat_mul(q, qr, e.quat[0]);
    memcpy(e.quat[0], q, sizeof q);
    e.angvel[0][0] += 0.02;
  } else {
    e.com[1] += 0.1 * t;
    e.pos[0][1] += 0.1 * t;
    yaw_quat(e.quat[0], 0.1 * t + 0.2);
    e.angvel[0][2] += 0.3;
    if (k == 700) e.com[2] = NAN;
    m.has_cov = 1;
    diag_block(m.root_cov, 0, 0.0025);
    diag_block(m.root_cov, 1, 0.01);
    diag_block(m.root_cov, 2, 1e-4);
    diag_block(m.root_cov, 3, 0.03);
  }
  double *ep[5][NB];
  SET_BODIES(m, ep, e, nb);
  m.cov_diag = rows(ep[4], ecov[0], nb, 12);
  int8_t contact[2] = {1, 1};
  m.ncontact = 2;
  m.contact = contact;
  m.compute_ns = f == 0 ? 100000 + k : (f == 1 ? 500 : 1000);
  put("QMB_ESTIMATE", qmb_estimate_t_encode(g_buf, 0, sizeof g_buf, &m), ut + 100);
}

int main(int argc, char **argv) {
  qt_set_prog("hil_synth_log");
  static const struct option longopts[] = {{"filters", required_argument, NULL, 'f'},
                                           {"wild-seq", required_argument, NULL, 'w'},
                                           {NULL, 0, NULL, 0}};
  int want[3] = {1, 1, 1}, wild = 0;
  int64_t wild_seq = 0;
  int c;
  while ((c = getopt_long(argc, argv, "", longopts, NULL)) != -1) {
    if (c == 'f') {
      want[0] = strstr(optarg, "qmb") != NULL;
      want[1] = strstr(optarg, "leg_odometry") != NULL;
      want[2] = strstr(optarg, "ukf") != NULL;
    } else if (c == 'w') {
      wild = 1;
      wild_seq = qt_opt_i64("--wild-seq", optarg, INT64_MIN, INT64_MAX);
    } else {
      qt_usage_error("usage: hil_synth_log [--filters LIST] [--wild-seq SEQ] LOG");
    }
  }
  if (argc - optind != 1)
    qt_usage_error("usage: hil_synth_log [--filters LIST] [--wild-seq SEQ] LOG");
  g_log = lcm_eventlog_create(argv[optind], "w");
  if (!g_log) qt_die("cannot write %s", argv[optind]);
  write_meta();
  for (int k = 0; k < N; k++) {
    double t = k * 0.005;
    int64_t ut = 1000000 + (int64_t)k * 5000; /* non-zero start: time is relative */
    state s;
    truth_state(&s, t);
    write_sensor(k, ut);
    write_truth(&s, k, wild && k == WILD_AT ? wild_seq : k, ut);
    for (int f = 0; f < 3; f++) {
      if (!want[f] || (f == 0 && k == 500)) continue;
      write_estimate(&s, f, k, ut);
    }
  }
  lcm_eventlog_destroy(g_log);
  return 0;
}
