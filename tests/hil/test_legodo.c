/* test_legodo.c - unit tests of leg odometry (tools/legodo) on the NAO table:
 * standing still stays put; a scripted walk (encoders from the model's own
 * kinematics, feet flat, one foot on the floor at a time, loads moved over in
 * double support) gives exact odometry; the support switches with hysteresis;
 * force-sensor zero offsets of 2 N do not change the support decisions. */
#include <check.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "../check_main.h"
#include "legodo.h"
#include "qmb_model_nao.h"
#include "qmb_tool.h"

#define DT 0.005
#define PI 3.141592653589793
#define G 9.81

static const qmb_model *M(void) { return &qmb_model_nao; }

static int enc_index(const char *name) {
  for (int i = 0; i < M()->nenc; i++)
    if (strcmp(qmb_model_nao_enc_name[i], name) == 0) return i;
  ck_abort_msg("no encoder %s", name);
  return -1;
}

static uint64_t g_rng;
static double gauss(void) {
  double u[2];
  for (int i = 0; i < 2; i++) {
    g_rng ^= g_rng << 13;
    g_rng ^= g_rng >> 7;
    g_rng ^= g_rng << 17;
    u[i] = ((double)(g_rng >> 11) + 0.5) / 9007199254740992.0;
  }
  return sqrt(-2 * log(u[0])) * cos(6.283185307179586 * u[1]);
}

static int norm_lt(const double v[3], double x) {
  return sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]) < x;
}

static double weight(void) {
  double m = 0;
  for (int b = 0; b < M()->nbody; b++) m += M()->body[b].mass;
  for (int k = 0; k < M()->nkin; k++) m += M()->kin[k].mass;
  return m * G;
}

/* an input: encoders, per-foot loads spread over the 4 cells (+ offsets),
 * accelerometer and gyro of an upright, still torso (+ bias and noise) */
typedef struct sense_ {
  double enc[QMB_MAX_ENCODERS];
  double load[2];
  const double *offset; /* per cell, or NULL */
  double gyro_bias[2], gyro_noise, acc_noise;
} sense;

static void make_input(const sense *s, qmb_input *in) {
  const qmb_model *m = M();
  qmb_input_clear(in, DT);
  in->enc_n = m->nenc;
  for (int i = 0; i < m->nenc; i++) {
    in->enc[i] = s->enc[i];
    in->enc_valid[i] = 1;
  }
  in->fsr_n = m->nfsr;
  for (int c = 0; c < 2; c++)
    for (int j = 0; j < m->contact[c].nfsr; j++) {
      int i = m->contact[c].fsr[j];
      in->fsr[i] = s->load[c] / m->contact[c].nfsr + (s->offset ? s->offset[i] : 0);
      in->fsr_valid[i] = 1;
    }
  /* the IMU's axes: specific force of gravity for an upright torso */
  double up[3] = {0, 0, G}, a[3];
  double mq[4];
  for (int k = 0; k < 4; k++) mq[k] = m->imu[0].quat[k];
  qt_quat_rotate_inv(a, mq, up);
  in->imu[0].acc_valid = 1;
  for (int k = 0; k < 3; k++) in->imu[0].acc[k] = a[k] + s->acc_noise * gauss();
  in->imu[0].gyro_valid = 3u;
  for (int k = 0; k < 2; k++) in->imu[0].gyro[k] = s->gyro_bias[k] + s->gyro_noise * gauss();
}

/* soles of both feet in the torso frame */
static void soles(const double *enc, double pos[2][3], double quat[2][4]) {
  const qmb_model *m = M();
  qmb_real e[QMB_MAX_ENCODERS], p0[3] = {0, 0, 0}, q0[4] = {1, 0, 0, 0};
  qmb_real bp[QMB_MAX_BODIES][3], bq[QMB_MAX_BODIES][4];
  for (int i = 0; i < m->nenc; i++) e[i] = enc[i];
  ck_assert_int_eq(qmb_forward_kinematics(m, p0, q0, e, bp, bq), QMB_OK);
  for (int c = 0; c < 2; c++) {
    const qmb_contact *ct = &m->contact[c];
    double q[4] = {bq[ct->body][0], bq[ct->body][1], bq[ct->body][2], bq[ct->body][3]};
    double cp[3] = {ct->pos[0], ct->pos[1], ct->pos[2]}, r[3];
    double cq[4] = {ct->quat[0], ct->quat[1], ct->quat[2], ct->quat[3]};
    qt_quat_rotate(r, q, cp);
    for (int k = 0; k < 3; k++) pos[c][k] = bp[ct->body][k] + r[k];
    qt_quat_mul(quat[c], q, cq);
  }
}

/* ---- the scripted walk ------------------------------------------------------------- */

/* leg angles: hip pitch h, knee k, the ankle keeping the sole parallel to the
 * torso (its sign found once from the model's kinematics) */
static double g_ankle_sign;

static void set_leg(double *enc, int left, double h, double k) {
  const char *side = left ? "L" : "R";
  char n[32];
  snprintf(n, sizeof n, "%sHipPitch", side);
  enc[enc_index(n)] = h;
  snprintf(n, sizeof n, "%sKneePitch", side);
  enc[enc_index(n)] = k;
  snprintf(n, sizeof n, "%sAnklePitch", side);
  enc[enc_index(n)] = g_ankle_sign * (h + k);
}

static void find_ankle_sign(void) {
  double enc[QMB_MAX_ENCODERS] = {0}, p[2][3], q[2][4];
  for (int s = -1; s <= 1; s += 2) {
    g_ankle_sign = s;
    set_leg(enc, 1, 0.3, 0.5);
    set_leg(enc, 0, -0.2, 0.4);
    soles(enc, p, q);
    if (qt_quat_angle(q[0]) < 1e-9 && qt_quat_angle(q[1]) < 1e-9) return;
  }
  ck_abort_msg("no ankle sign keeps the soles level");
}

#define PHI 0.2  /* hip pitch at double support (rad) */
#define KNEE 0.5 /* swing knee at mid-swing (rad) */
#define N_SS 80  /* single-support samples (0.4 s) */
#define N_DS 20  /* double-support samples (0.1 s) */
#define N_STEPS 12

typedef struct walk_ {
  double enc[QMB_MAX_ENCODERS];
  double load[2];
  int stance; /* contact index on the floor in single support */
} walk;

/* sample j of step s (stance = the left foot in even steps) */
static void walk_at(int s, int j, walk *w) {
  double W = weight();
  memset(w, 0, sizeof *w);
  int st = s % 2 == 0 ? 0 : 1, sw = 1 - st;
  w->stance = st;
  if (j < N_SS) {
    double u = (double)(j + 1) / N_SS; /* 0 -> 1 over the single support */
    set_leg(w->enc, st == 0, PHI - 2 * PHI * u, 0);
    set_leg(w->enc, sw == 0, -PHI + 2 * PHI * u, KNEE * sin(PI * u));
    w->load[st] = W;
  } else {
    double u = (double)(j - N_SS + 1) / N_DS; /* load moves over */
    set_leg(w->enc, st == 0, -PHI, 0);
    set_leg(w->enc, sw == 0, PHI, 0);
    w->load[st] = (1 - u) * W;
    w->load[sw] = u * W;
  }
}

/* the start: both feet down (the double-support pose), torso level */
static void walk_start(walk *w, double p0[3]) {
  memset(w, 0, sizeof *w);
  set_leg(w->enc, 1, PHI, 0);
  set_leg(w->enc, 0, -PHI, 0);
  w->load[0] = 0.6 * weight();
  w->load[1] = 0.4 * weight();
  p0[0] = 0.1;
  p0[1] = -0.2;
  p0[2] = 0.33;
}

/* the walk's start (p0: the torso's position) and leg odometry reset there,
 * torso level */
static void start_walk(legodo *lo, walk *w, double p0[3]) {
  walk_start(w, p0);
  qmb_real rp[3] = {p0[0], p0[1], p0[2]}, rq[4] = {1, 0, 0, 0}, e[QMB_MAX_ENCODERS];
  for (int i = 0; i < M()->nenc; i++) e[i] = w->enc[i];
  ck_assert_int_eq(legodo_reset(lo, rp, rq, e), QMB_OK);
}

/* start_walk, and the sensors se at the walk's start: its encoders, no load,
 * no errors */
static void start_sensed(legodo *lo, walk *w, double p0[3], sense *se) {
  start_walk(lo, w, p0);
  memset(se, 0, sizeof *se);
  memcpy(se->enc, w->enc, sizeof se->enc);
}

/* runs the walk; returns the largest deviation from the truth (torso pose,
 * CoM) and the support switches; support[s] = the support in the middle of
 * single support s */
typedef struct walk_result_ {
  double err_pos, err_rot, err_com, end_x, start_x, mean_vx;
  long switches;
  int support[N_STEPS];
  double zero[QMB_MAX_FSR];
} walk_result;

static void run_walk(const legodo_params *par, const double *offset, walk_result *r) {
  legodo lo;
  ck_assert_int_eq(legodo_init(&lo, M(), par), QMB_OK);
  walk w;
  double p[3], sp[2][3], sq[2][4];
  start_walk(&lo, &w, p);
  /* the truth: the stance sole stays where it was at the start (left foot) */
  soles(w.enc, sp, sq);
  double anchor[3] = {p[0] + sp[0][0], p[1] + sp[0][1], p[2] + sp[0][2]};
  int on = 0;
  memset(r, 0, sizeof *r);
  r->start_x = p[0];
  double vsum = 0;
  long vn = 0;
  for (int s = 0; s < N_STEPS; s++) {
    for (int j = 0; j < N_SS + N_DS; j++) {
      walk_at(s, j, &w);
      sense se = {.offset = offset};
      memcpy(se.enc, w.enc, sizeof se.enc);
      memcpy(se.load, w.load, sizeof se.load);
      qmb_input in;
      make_input(&se, &in);
      qmb_status st = legodo_step(&lo, &in);
      ck_assert_int_ge(st, 0);
      soles(w.enc, sp, sq);
      if (j == N_SS) { /* double support: the swing foot is down, it carries next */
        int nw = 1 - on;
        for (int k = 0; k < 3; k++) anchor[k] = anchor[k] - sp[on][k] + sp[nw][k];
        on = nw;
      }
      double tp[3];
      for (int k = 0; k < 3; k++) tp[k] = anchor[k] - sp[on][k];
      legodo_out o;
      legodo_get(&lo, &o);
      double dp = 0;
      for (int k = 0; k < 3; k++) dp = fmax(dp, fabs(o.frame_pos[k] - tp[k]));
      r->err_pos = fmax(r->err_pos, dp);
      r->err_rot = fmax(r->err_rot, qt_quat_angle(o.body[0].quat));
      qmb_real tq[4] = {1, 0, 0, 0}, tpr[3] = {tp[0], tp[1], tp[2]}, com[3], e[QMB_MAX_ENCODERS];
      for (int i = 0; i < M()->nenc; i++) e[i] = w.enc[i];
      ck_assert_int_eq(qmb_kinematic_com(M(), tpr, tq, e, com), QMB_OK);
      for (int k = 0; k < 3; k++) r->err_com = fmax(r->err_com, fabs(o.com[k] - com[k]));
      if (j == N_SS / 2) r->support[s] = o.support;
      if (s >= 2) {
        vsum += o.com_vel[0];
        vn++;
      }
      r->end_x = o.frame_pos[0];
    }
  }
  r->switches = lo.switches;
  r->mean_vx = vsum / (double)vn;
  memcpy(r->zero, lo.zero, sizeof r->zero);
}

/* stride: the distance the torso advances per step, from the kinematics of
 * the double-support pose alone */
static double stride(void) {
  walk w;
  double p0[3], sp[2][3], sq[2][4];
  walk_start(&w, p0);
  soles(w.enc, sp, sq);
  return sp[0][0] - sp[1][0];
}

/* the walk keeps the torso level and the gyro reads zero, but the script's
 * accelerometer reads gravity alone while the torso accelerates: the tilt
 * filter's pull is off here, so any deviation is the odometry's own */
static void walk_params(legodo_params *p) {
  legodo_default_params(p);
  p->acc_gain = 0;
  p->acc_bias_gain = 0;
}

START_TEST(scripted_walk_exact) {
  find_ankle_sign();
  legodo_params par;
  walk_params(&par);
  walk_result r;
  run_walk(&par, NULL, &r);
  ck_assert_msg(r.err_pos < 1e-9, "torso position off the truth by %g m", r.err_pos);
  ck_assert_msg(r.err_rot < 1e-9, "torso rotation off by %g rad", r.err_rot);
  ck_assert_msg(r.err_com < 1e-9, "CoM off by %g m", r.err_com);
  /* independent of the truth bookkeeping: N steps of one stride each */
  double d = fabs(r.end_x - r.start_x), want = N_STEPS * fabs(stride());
  ck_assert_msg(fabs(d - want) < 1e-9, "walked %.9f m, %d strides are %.9f m", d, N_STEPS, want);
  ck_assert_msg(want > 0.3, "the script should walk (%.3f m)", want);
  /* one switch per step (the start picks the more loaded left foot) */
  ck_assert_int_eq(r.switches, N_STEPS);
  for (int s = 0; s < N_STEPS; s++) ck_assert_int_eq(r.support[s], s % 2);
  /* the low-passed CoM velocity averages to the walking speed */
  double v = fabs(stride()) / ((N_SS + N_DS) * DT);
  ck_assert_msg(fabs(fabs(r.mean_vx) - v) < 0.02 * v, "mean CoM speed %.4f, walking %.4f m/s",
                fabs(r.mean_vx), v);
}
END_TEST

START_TEST(fsr_offsets_keep_support) {
  find_ankle_sign();
  legodo_params par;
  walk_params(&par);
  walk_result clean, off;
  run_walk(&par, NULL, &clean);
  double offset[QMB_MAX_FSR];
  g_rng = 0x1234567u;
  for (int i = 0; i < M()->nfsr; i++) offset[i] = 2.0 * gauss(); /* zero offsets, sigma 2 N */
  run_walk(&par, offset, &off);
  for (int s = 0; s < N_STEPS; s++) ck_assert_int_eq(off.support[s], clean.support[s]);
  ck_assert_int_eq(off.switches, clean.switches);
  ck_assert_msg(off.err_pos < 1e-9, "odometry off by %g m with offsets", off.err_pos);
  /* the zeros were learnt while each foot swung */
  for (int i = 0; i < M()->nfsr; i++)
    ck_assert_msg(fabs(off.zero[i] - offset[i]) < 0.3, "cell %d: zero %.3f, offset %.3f N", i,
                  off.zero[i], offset[i]);
  /* offsets three times larger still do not move a decision */
  for (int i = 0; i < M()->nfsr; i++) offset[i] *= 3;
  run_walk(&par, offset, &off);
  for (int s = 0; s < N_STEPS; s++) ck_assert_int_eq(off.support[s], clean.support[s]);
  ck_assert_msg(off.err_pos < 1e-9, "odometry off by %g m with 6 N offsets", off.err_pos);
}
END_TEST

/* ---- standing still ------------------------------------------------------------------ */

START_TEST(standing_still) {
  find_ankle_sign();
  legodo lo;
  ck_assert_int_eq(legodo_init(&lo, M(), NULL), QMB_OK);
  walk w;
  double p[3];
  start_walk(&lo, &w, p);
  g_rng = 99;
  sense se = {.gyro_bias = {0.01, -0.012}, .gyro_noise = 0.0087, .acc_noise = 0.15};
  memcpy(se.enc, w.enc, sizeof se.enc);
  double W = weight();
  legodo_out o;
  double vmean[3] = {0, 0, 0};
  for (int k = 0; k < 2000; k++) { /* 10 s */
    se.load[0] = 0.5 * W + 0.4 * gauss();
    se.load[1] = 0.5 * W + 0.4 * gauss();
    qmb_input in;
    make_input(&se, &in);
    ck_assert_int_ge(legodo_step(&lo, &in), 0);
    legodo_get(&lo, &o);
    for (int j = 0; k >= 1800 && j < 3; j++) vmean[j] += o.com_vel[j] / 200;
  }
  double d = 0;
  for (int k = 0; k < 3; k++) d += (o.frame_pos[k] - p[k]) * (o.frame_pos[k] - p[k]);
  ck_assert_msg(sqrt(d) < 1e-3, "moved %.5f m standing still", sqrt(d));
  double tilt = qt_quat_angle(o.body[0].quat);
  ck_assert_msg(tilt < 0.2 * PI / 180, "tilted by %.3f deg", tilt * 180 / PI);
  /* the velocity is the differenced kinematics: noise from the tilt filter, no drift */
  ck_assert_msg(norm_lt(o.com_vel, 5e-3), "CoM velocity %.5f %.5f %.5f", o.com_vel[0], o.com_vel[1],
                o.com_vel[2]);
  ck_assert_msg(norm_lt(vmean, 5e-4), "CoM velocity over the last second %.5f %.5f %.5f", vmean[0],
                vmean[1], vmean[2]);
  ck_assert_msg(fabs(o.gyro_bias[0] - 0.01) < 2e-3 && fabs(o.gyro_bias[1] + 0.012) < 2e-3,
                "gyro bias %.4f %.4f", o.gyro_bias[0], o.gyro_bias[1]);
  ck_assert_msg(lo.bias_updates > 1000, "bias learnt in %ld steps", lo.bias_updates);
  ck_assert_int_eq(lo.switches, 0);
}
END_TEST

/* ---- hysteresis ------------------------------------------------------------------------- */

START_TEST(switch_hysteresis) {
  find_ankle_sign();
  legodo_params par;
  legodo_default_params(&par);
  legodo lo;
  ck_assert_int_eq(legodo_init(&lo, M(), &par), QMB_OK);
  walk w;
  double p[3];
  sense se;
  start_sensed(&lo, &w, p, &se);
  double W = weight(), m = par.switch_margin;
  /* difference left - right, as a fraction of the weight, sample by sample */
  int n = 0, expect_switch_at[2] = {-1, -1}, ns = 0;
  double diff[1200];
  for (int k = 0; k < 200; k++) diff[n++] = -0.01;                   /* starts on the right foot */
  for (int k = 0; k < 300; k++) diff[n++] = 0.9 * m * sin(0.05 * k); /* inside the band */
  for (int k = 0; k < 100; k++) {
    diff[n] = 0.9 * m + 0.2 * m * k / 99.0; /* crosses +margin once */
    if (expect_switch_at[0] < 0 && diff[n] > m) expect_switch_at[0] = n;
    n++;
  }
  for (int k = 0; k < 300; k++) diff[n++] = 0.3 * m + 0.6 * m * cos(0.07 * k); /* down to -0.3 m */
  for (int k = 0; k < 100; k++) {
    diff[n] = -0.9 * m - 0.2 * m * k / 99.0;
    if (expect_switch_at[1] < 0 && diff[n] < -m) expect_switch_at[1] = n;
    n++;
  }
  int got[4] = {-1, -1, -1, -1}, last = -2;
  for (int k = 0; k < n; k++) {
    se.load[0] = 0.5 * W * (1 + diff[k]);
    se.load[1] = 0.5 * W * (1 - diff[k]);
    qmb_input in;
    make_input(&se, &in);
    ck_assert_int_ge(legodo_step(&lo, &in), 0);
    legodo_out o;
    legodo_get(&lo, &o);
    if (k > 0 && o.support != last && ns < 4) got[ns++] = k;
    if (k == 0) ck_assert_int_eq(o.support, 1);
    last = o.support;
  }
  ck_assert_int_eq(ns, 2);
  ck_assert_int_eq(got[0], expect_switch_at[0]);
  ck_assert_int_eq(got[1], expect_switch_at[1]);
  ck_assert_int_eq(lo.switches, 2);
}
END_TEST

/* ---- bad input ------------------------------------------------------------------------------ */

START_TEST(bad_dt_and_gaps) {
  find_ankle_sign();
  legodo lo;
  ck_assert_int_eq(legodo_init(&lo, M(), NULL), QMB_OK);
  qmb_input in;
  qmb_input_clear(&in, DT);
  ck_assert_int_eq(legodo_step(&lo, &in), QMB_ERR_NOT_INIT);
  walk w;
  double p[3];
  sense se;
  start_sensed(&lo, &w, p, &se);
  se.load[0] = se.load[1] = 0.5 * weight();
  make_input(&se, &in);
  legodo before = lo;
  const qmb_real bad[] = {0, -DT, (qmb_real)NAN, (qmb_real)INFINITY};
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    in.dt = bad[i];
    ck_assert_int_eq(legodo_step(&lo, &in), QMB_ERR_DT);
    ck_assert_int_eq(memcmp(lo.body, before.body, sizeof lo.body), 0);
  }
  in.dt = 2.5; /* a long gap is a step like any other */
  ck_assert_int_ge(legodo_step(&lo, &in), 0);
  legodo_out o;
  legodo_get(&lo, &o);
  for (int k = 0; k < 3; k++) ck_assert(fabs(o.frame_pos[k] - p[k]) < 1e-6);
  /* a non-finite encoder is held, counted as a fault */
  in.dt = DT;
  in.enc[enc_index("LKneePitch")] = (qmb_real)NAN;
  ck_assert_int_eq(legodo_step(&lo, &in), QMB_WARN_INPUT);
  ck_assert(lo.faults & QMB_FAULT_ENC);
  legodo_get(&lo, &o);
  ck_assert(isfinite(o.com[0]) && isfinite(o.frame_pos[2]));
}
END_TEST

int main(void) {
  const check_test tests[] = {{scripted_walk_exact, 1},
                              {fsr_offsets_keep_support, 1},
                              {standing_still, 1},
                              {switch_hysteresis, 1},
                              {bad_dt_and_gaps, 1}};
  return CHECK_RUN_TABLE("legodo", "legodo", 60, tests);
}
