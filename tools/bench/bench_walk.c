/* bench_walk.c - walk files and the synthetic walk of the benchmark.
 *
 * A walk file is the simulator's sensor dump (qmb-sim --dump-sensors FILE;
 * format in tools/sim/qmb_sensor_dump.h): IMU, encoders in the model's
 * encoder order, force sensors, every 5 ms. It holds no ground truth, so the
 * replay starts the filter from forward kinematics (see qmb_bench_run.c).
 */
#define _POSIX_C_SOURCE 200809L
#include "bench_walk.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "qmb_sensor_dump.h"

static int rd(FILE *f, void *p, size_t n) { return fread(p, 1, n, f) == n ? 0 : -1; }

static void classify(bench_walk *w) {
  w->single_support = w->double_support = 0;
  for (int k = 0; k < w->n; k++) {
    const bench_sample *s = &w->s[k];
    double l = 0, r = 0;
    for (int i = 0; i < s->nfsr && i < 4; i++) l += s->fsr[i];
    for (int i = 4; i < s->nfsr && i < 8; i++) r += s->fsr[i];
    int nl = l > 5.0, nr = r > 5.0;
    if (nl && nr)
      w->double_support++;
    else if (nl || nr)
      w->single_support++;
  }
}

int bench_walk_read(const char *path, bench_walk *w) {
  memset(w, 0, sizeof *w);
  FILE *f = fopen(path, "rb");
  if (!f) return -1;
  qmb_sensor_dump_header h;
  if (rd(f, &h, sizeof h) || memcmp(h.magic, QMB_SENSOR_DUMP_MAGIC, 8) ||
      h.version != QMB_SENSOR_DUMP_VERSION || h.header_size != sizeof h ||
      h.record_size != sizeof(qmb_sensor_dump_record) || h.nrecords == 0 || h.nrecords > 1000000 ||
      h.nenc > BENCH_NENC || h.nfsr > BENCH_NFSR || !(h.dt > 0)) {
    fclose(f);
    return -1;
  }
  w->n = (int)h.nrecords;
  w->dt = h.dt;
  w->s = calloc((size_t)w->n, sizeof *w->s);
  if (!w->s) {
    fclose(f);
    return -1;
  }
  for (int k = 0; k < w->n; k++) {
    qmb_sensor_dump_record r;
    bench_sample *s = &w->s[k];
    if (rd(f, &r, sizeof r)) {
      bench_walk_free(w);
      fclose(f);
      return -1;
    }
    s->t = r.t;
    s->acc_valid = (r.valid & QMB_SENSOR_DUMP_ACC) != 0;
    s->gyro_valid = ((r.valid & QMB_SENSOR_DUMP_GYRO_X) ? 1u : 0u) |
                    ((r.valid & QMB_SENSOR_DUMP_GYRO_Y) ? 2u : 0u) |
                    ((r.valid & QMB_SENSOR_DUMP_GYRO_Z) ? 4u : 0u);
    s->enc_valid = (r.valid & QMB_SENSOR_DUMP_ENC) != 0;
    for (int i = 0; i < 3; i++) {
      s->acc[i] = r.acc[i];
      s->gyro[i] = r.gyro[i];
    }
    s->nenc = (int)h.nenc;
    s->nfsr = (int)h.nfsr;
    for (int i = 0; i < s->nenc; i++) s->enc[i] = r.enc[i];
    for (int i = 0; i < s->nfsr; i++) s->fsr[i] = r.fsr[i];
  }
  fclose(f);
  classify(w);
  return 0;
}

void bench_walk_free(bench_walk *w) {
  free(w->s);
  memset(w, 0, sizeof *w);
}

/* Synthetic walk: a 1 s gait cycle (two steps), 20 % double support per
 * step; sagittal leg angles follow smooth periodic curves, the torso sways,
 * the IMU sees gravity plus the sway. Not kinematically exact (the feet
 * slide a little against their anchors), which only makes the projections
 * work harder. Encoder order as in the simulator's dump: HeadYaw, HeadPitch,
 * L ShoulderPitch, ShoulderRoll, ElbowYaw, ElbowRoll (2..5), R (6..9),
 * L HipYawPitch, HipRoll, HipPitch, KneePitch, AnklePitch, AnkleRoll
 * (10..15), R HipRoll .. AnkleRoll (16..20; R HipYawPitch is coupled to 10).
 * Force sensors 0..3 left sole, 4..7 right sole. */
#define SYN_PI 3.14159265358979323846

/* the feet's loads at gait phase ph (0..1; the gait period is 1 s):
 * [0, .1) double, [.1, .4) left single, [.4, .6) double, [.6, .9) right
 * single, [.9, 1) double support; rng the forces' noise */
static void synthetic_loads(bench_sample *s, double ph, unsigned *rng) {
  int l_on = !(ph >= 0.6 && ph < 0.9);
  int r_on = !(ph >= 0.1 && ph < 0.4);
  double wl = 0, wr = 0;
  if (l_on && r_on) {
    double a = (ph < 0.1)   ? 0.5 + 5 * ph
               : (ph < 0.6) ? 0.5 - 2.5 * (ph - 0.4)
                            : 0.5 - 5 * (ph - 0.9);
    if (a < 0) a = 0;
    if (a > 1) a = 1;
    wl = a;
    wr = 1 - a;
  } else if (l_on) {
    wl = 1;
  } else {
    wr = 1;
  }
  const double weight = 5.2 * 9.81;
  for (int i = 0; i < 4; i++) {
    *rng = *rng * 1103515245u + 12345u;
    double n1 = ((*rng >> 8) & 0xffff) / 65536.0 - 0.5;
    s->fsr[i] = wl * weight / 4 * (1 + 0.2 * n1);
    s->fsr[4 + i] = wr * weight / 4 * (1 - 0.2 * n1);
  }
}

/* the encoders at time t, gait phase ph */
static void synthetic_joints(bench_sample *s, double t, double ph) {
  const double pi = SYN_PI;
  for (int leg = 0; leg < 2; leg++) {
    double lp = ph + (leg ? 0.5 : 0.0);
    double sw = sin(2 * pi * lp);
    double lift = 0.5 * (1 - cos(2 * pi * lp));
    /* L: 10..15 (HipYawPitch first), R: 16..20 (HipYawPitch coupled to 10) */
    double *e = leg ? &s->enc[15] : &s->enc[10];
    if (!leg) e[0] = 0;
    e[1] = (leg ? -1 : 1) * 0.05 * sin(2 * pi * ph);
    e[2] = -0.45 + 0.25 * sw;
    e[3] = 0.9 + 0.35 * lift;
    e[4] = -0.45 - 0.25 * sw - 0.1 * lift;
    e[5] = -e[1];
  }
  s->enc[0] = 0.05 * sin(2 * pi * t / 3);
  s->enc[1] = 0.1;
  for (int arm = 0; arm < 2; arm++) {
    double *e = &s->enc[2 + 4 * arm];
    e[0] = 1.4 + 0.2 * sin(2 * pi * (ph + (arm ? 0.0 : 0.5)));
    e[1] = arm ? -0.2 : 0.2;
    e[2] = arm ? 1.4 : -1.4;
    e[3] = arm ? 0.5 : -0.5;
  }
}

/* the IMU and the root's pose at time t, gait phase ph (period T) */
static void synthetic_torso(bench_sample *s, double t, double ph, double T) {
  const double pi = SYN_PI;
  double sway = 0.03 * sin(2 * pi * ph);
  s->acc[0] = 0.3 * sin(4 * pi * ph);
  s->acc[1] = -9.81 * sin(sway) + 0.2 * cos(2 * pi * ph);
  s->acc[2] = 9.81 * cos(sway) + 0.4 * cos(4 * pi * ph);
  s->gyro[0] = 0.03 * 2 * pi / T * cos(2 * pi * ph);
  s->gyro[1] = 0.02 * sin(4 * pi * ph);
  s->gyro[2] = 0;
  s->gyro_valid = 3;
  s->root_pos[0] = 0.07 * t;
  s->root_pos[1] = 0.02 * sin(2 * pi * ph);
  s->root_pos[2] = 0.31;
  s->root_quat[0] = cos(sway / 2);
  s->root_quat[1] = sin(sway / 2);
}

void bench_walk_synthetic(bench_walk *w, double seconds) {
  const double dt = 0.005, T = 1.0;
  memset(w, 0, sizeof *w);
  w->dt = dt;
  w->n = (int)(seconds / dt + 0.5);
  if (w->n < 1) w->n = 1;
  w->s = calloc((size_t)w->n, sizeof *w->s);
  if (!w->s) {
    w->n = 0;
    return;
  }
  unsigned rng = 12345u;
  for (int k = 0; k < w->n; k++) {
    bench_sample *s = &w->s[k];
    double t = k * dt;
    double ph = fmod(t, T) / T; /* 0..1 */
    s->t = t;
    s->acc_valid = 1;
    s->enc_valid = 1;
    s->has_root = 1;
    s->nenc = 21;
    s->nfsr = 8;
    synthetic_loads(s, ph, &rng);
    synthetic_joints(s, t, ph);
    synthetic_torso(s, t, ph, T);
  }
  classify(w);
}

void bench_walk_input(const bench_walk *w, int k, const qmb_model *m, qmb_input *in) {
  const bench_sample *s = &w->s[k];
  double dt = k > 0 ? s->t - w->s[k - 1].t : w->dt;
  if (!(dt > 0)) dt = w->dt;
  qmb_input_clear(in, (qmb_real)dt);
  if (m->nimu > 0) {
    in->imu[0].acc_valid = s->acc_valid;
    in->imu[0].gyro_valid = s->gyro_valid;
    for (int i = 0; i < 3; i++) {
      in->imu[0].acc[i] = (qmb_real)s->acc[i];
      in->imu[0].gyro[i] = (qmb_real)s->gyro[i];
    }
  }
  int ne = m->nenc < s->nenc ? s->nenc : m->nenc;
  if (ne > QMB_MAX_ENCODERS) ne = QMB_MAX_ENCODERS;
  in->enc_n = ne;
  for (int i = 0; i < ne; i++) {
    in->enc[i] = (qmb_real)(i < s->nenc ? s->enc[i] : 0.0);
    in->enc_valid[i] = (unsigned char)s->enc_valid;
  }
  in->has_enc_rate = 0;
  int nf = m->nfsr < s->nfsr ? s->nfsr : m->nfsr;
  if (nf > QMB_MAX_FSR) nf = QMB_MAX_FSR;
  in->fsr_n = nf;
  for (int i = 0; i < nf; i++) {
    in->fsr[i] = (qmb_real)(i < s->nfsr ? s->fsr[i] : 0.0);
    in->fsr_valid[i] = 1;
  }
}
