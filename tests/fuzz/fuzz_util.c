/* fuzz_util.c - the reader, nominal inputs and the contract checks of the
 * library's fuzz harnesses (see fuzz_util.h). */
#include "fuzz_util.h"

#include <float.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef QMB_FUZZ_NO_GET_COV
/* a library without qmb_get_cov keeps each body's whole covariance in d->P */
static qmb_status get_cov(const qmb_model *m, const qmb_data *d, int b, qmb_real *cov) {
  if (b < 0 || b >= m->nbody) return QMB_ERR_RANGE;
  memcpy(cov, d->P[b], sizeof(qmb_real) * QMB_NX * QMB_NX);
  return QMB_OK;
}
#else
#define get_cov qmb_get_cov
#endif

/* --- the reader ----------------------------------------------------------- */
uint8_t fz_u8(fz_in *in) {
  if (in->n == 0) return 0;
  in->n--;
  return *in->p++;
}

uint32_t fz_u32(fz_in *in) {
  uint32_t v = 0;
  for (int i = 0; i < 4; i++) v = v << 8 | fz_u8(in);
  return v;
}

double fz_f64(fz_in *in) {
  uint64_t u = 0;
  for (int i = 0; i < 8; i++) u = u << 8 | fz_u8(in);
  double v;
  memcpy(&v, &u, sizeof v);
  return v;
}

int fz_left(const fz_in *in) { return in->n > 0; }

int fz_int(fz_in *in, int limit) {
  uint8_t b = fz_u8(in);
  if (limit < 1) limit = 1;
  if (b < 224) return b % limit;
  switch (b - 224) {
    case 0: return -1;
    case 1: return -2;
    case 2: return limit;
    case 3: return limit + 1;
    case 4: return 2 * limit;
    case 5: return INT_MAX;
    case 6: return INT_MIN;
    case 7: return 255;
    default: return (int)fz_u32(in);
  }
}

qmb_real fz_real(fz_in *in, qmb_real nominal, qmb_real scale) {
  uint8_t b = fz_u8(in);
  if (b < 192) { /* 0 -> nominal, 1..95 above it, 96..191 below */
    int k = b < 96 ? b : b - 192;
    return nominal + scale * (qmb_real)(k / 96.0);
  }
  switch (b - 192) {
    case 0: return 0;
    case 1: return (qmb_real)-0.0;
    case 2: return (qmb_real)NAN;
    case 3: return (qmb_real)INFINITY;
    case 4: return (qmb_real)-INFINITY;
    case 5: return (qmb_real)DBL_MAX;
    case 6: return (qmb_real)-DBL_MAX;
    case 7: return (qmb_real)DBL_MIN;
    case 8: return (qmb_real)4.9e-324;
    case 9: return (qmb_real)1e-300;
    case 10: return (qmb_real)1e300;
    case 11: return (qmb_real)-1e300;
    case 12: return nominal * (qmb_real)1e-3;
    case 13: return nominal * (qmb_real)1e-6;
    case 14: return nominal * 20;
    case 15: return -nominal;
    case 16: return nominal + scale * 1000;
    case 17: return nominal - scale * 1000;
    case 18: return nominal + scale * 1e9;
    case 19: return nominal * (1 + (qmb_real)DBL_EPSILON);
    default: return (qmb_real)fz_f64(in);
  }
}

/* --- nominal inputs ------------------------------------------------------- */
static qmb_real weight(const qmb_model *m) {
  qmb_real mass = 0;
  for (int b = 0; b < m->nbody; b++) mass += m->body[b].mass;
  for (int k = 0; k < m->nkin; k++) mass += m->kin[k].mass;
  return mass * 9.81;
}

void fz_nominal_input(const qmb_model *m, qmb_input *in, qmb_real dt) {
  qmb_input_clear(in, dt);
  for (int i = 0; i < m->nimu && i < QMB_MAX_IMUS; i++) {
    in->imu[i].acc_valid = m->imu[i].has_acc;
    in->imu[i].acc[2] = (qmb_real)9.81;
    in->imu[i].gyro_valid = m->imu[i].gyro_axes;
  }
  in->enc_n = m->nenc;
  for (int i = 0; i < m->nenc && i < QMB_MAX_ENCODERS; i++) in->enc_valid[i] = 1;
  in->fsr_n = m->nfsr;
  qmb_real per = m->ncontact > 0 ? weight(m) / (qmb_real)m->ncontact : 0;
  for (int c = 0; c < m->ncontact && c < QMB_MAX_CONTACTS; c++) {
    const qmb_contact *ct = &m->contact[c];
    for (int k = 0; k < ct->nfsr && k < QMB_MAX_FSR_PER_CONTACT; k++) {
      int i = ct->fsr[k];
      if (i < 0 || i >= QMB_MAX_FSR) continue;
      in->fsr[i] = per / (qmb_real)ct->nfsr;
      in->fsr_valid[i] = 1;
    }
  }
}

/* groups of fields the first byte selects for fuzzing */
enum {
  G_DT = 1,
  G_ACC = 2,
  G_GYRO = 4,
  G_ENC = 8,
  G_RATE = 16,
  G_FSR = 32,
  G_POSFIX = 64,
  G_COUNTS = 128
};

void fz_fuzzed_input(const qmb_model *m, fz_in *r, qmb_input *in) {
  unsigned g = fz_u8(r);
  qmb_real dt = (qmb_real)0.005;
  if (g & G_DT) { /* fine steps near 5 ms, or gaps up to +-1 s */
    qmb_real scale = (fz_u8(r) & 1) ? 1 : (qmb_real)0.005;
    dt = fz_real(r, dt, scale);
  }
#ifdef QMB_FUZZ_OPEN_TINY_DT
  /* open: no minimum dt, differenced encoder rates unbounded */
  if (dt > 0 && dt < (qmb_real)4e-3) dt = (qmb_real)0.005;
#endif
  fz_nominal_input(m, in, dt);
  for (int i = 0; i < QMB_MAX_IMUS; i++) {
    qmb_imu_sample *s = &in->imu[i];
    if (g & G_ACC) {
      s->acc_valid = fz_int(r, 2);
      for (int a = 0; a < 3; a++) s->acc[a] = fz_real(r, s->acc[a], 20);
    }
    if (g & G_GYRO) {
      s->gyro_valid = fz_u8(r);
      for (int a = 0; a < 3; a++) s->gyro[a] = fz_real(r, 0, 9);
    }
  }
  if (g & G_COUNTS) {
    in->enc_n = fz_int(r, QMB_MAX_ENCODERS + 1);
    in->fsr_n = fz_int(r, QMB_MAX_FSR + 1);
    in->has_enc_rate = fz_int(r, 2);
  }
  for (int i = 0; i < QMB_MAX_ENCODERS; i++) {
    if (g & G_ENC) {
      in->enc_valid[i] = fz_u8(r);
      in->enc[i] = fz_real(r, 0, (qmb_real)1.5);
    }
    if (g & G_RATE) in->enc_rate[i] = fz_real(r, 0, 5);
  }
  if (g & G_FSR) {
    for (int i = 0; i < QMB_MAX_FSR; i++) {
      in->fsr_valid[i] = fz_u8(r);
      in->fsr[i] = fz_real(r, in->fsr[i], 30);
    }
  }
  if (g & G_POSFIX) {
    in->posfix_valid = fz_u8(r);
    for (int i = 0; i < QMB_MAX_POSFIX; i++) {
      for (int a = 0; a < 3; a++) in->posfix[i][a] = fz_real(r, a == 2 ? (qmb_real)0.3 : 0, 1);
    }
  }
}

void fz_reset_nominal(const qmb_model *m, qmb_data *d) {
  const qmb_real pos[3] = {0, 0, (qmb_real)0.333}, quat[4] = {1, 0, 0, 0};
  qmb_status st = qmb_reset(m, d, pos, quat, NULL);
  if (st != QMB_OK) fz_fail("qmb_reset of the nominal pose: %s", qmb_status_str(st));
  fz_check_data(m, d, "qmb_reset (nominal)");
}

/* --- the contract -------------------------------------------------------- */
void fz_fail(const char *what, ...) {
  va_list ap;
  va_start(ap, what);
  fprintf(stderr, "qmb contract violated: ");
  vfprintf(stderr, what, ap);
  fprintf(stderr, "\n");
  va_end(ap);
  abort();
}

void fz_check_status(qmb_status st, const char *call) {
  static const char *unknown;
  if (!unknown) unknown = qmb_status_str((qmb_status)0x7fff);
  if (strcmp(qmb_status_str(st), unknown) == 0)
    fz_fail("%s returned status %d, which the library does not name", call, (int)st);
}

static int finite_n(const qmb_real *v, int n, qmb_real bound) {
  for (int i = 0; i < n; i++) {
    if (!isfinite(v[i]) || fabs(v[i]) > bound) return 0;
  }
  return 1;
}

#define FAIL_AT(what, i) fz_fail("after %s: body %d: %s", call, i, what)

/* the most negative pivot of a Cholesky factorisation of the correlation
 * matrix of the n x n covariance P (states with a zero variance left out):
 * >= 0 for a covariance, a few 1e-13 below for one that is singular to
 * rounding */
static double min_corr_pivot(const qmb_real *P, int n) {
  double A[QMB_NX][QMB_NX], sd[QMB_NX], worst = 1;
  for (int i = 0; i < n; i++) sd[i] = P[i * n + i] > 0 ? sqrt((double)P[i * n + i]) : 0;
  for (int i = 0; i < n; i++) {
    for (int j = 0; j < n; j++)
      A[i][j] = sd[i] > 0 && sd[j] > 0 ? (double)P[i * n + j] / (sd[i] * sd[j]) : 0;
  }
  for (int k = 0; k < n; k++) {
    if (!(sd[k] > 0)) continue;
    double p = A[k][k];
    for (int j = 0; j < k; j++) p -= A[k][j] * A[k][j];
    if (p < worst) worst = p;
    const double l = p > 1e-12 ? sqrt(p) : 0;
    A[k][k] = l;
    for (int i = k + 1; i < n; i++) {
      double t = A[i][k];
      for (int j = 0; j < k; j++) t -= A[i][j] * A[k][j];
      A[i][k] = l > 0 ? t / l : 0;
    }
  }
  return worst;
}

void fz_check_data(const qmb_model *m, const qmb_data *d, const char *call) {
  static qmb_real cov[QMB_NX * QMB_NX];
  for (int b = 0; b < m->nbody; b++) {
    qmb_body_out o;
    qmb_status st = qmb_get_body(m, d, b, &o);
    if (st != QMB_OK) fz_fail("after %s: qmb_get_body(%d): %s", call, b, qmb_status_str(st));
    if (!finite_n(o.x.p, 3, FZ_MAX_POS)) FAIL_AT("position not finite or absurd", b);
    if (!finite_n(o.x.v, 3, FZ_MAX_VEL)) FAIL_AT("velocity not finite or absurd", b);
    if (!finite_n(o.x.w, 3, FZ_MAX_ANGVEL)) FAIL_AT("angular velocity not finite or absurd", b);
    if (!finite_n(o.frame_pos, 3, 2 * FZ_MAX_POS)) FAIL_AT("frame origin not finite", b);
    if (!finite_n(o.std, QMB_NX, (qmb_real)DBL_MAX)) FAIL_AT("std not finite", b);
    double qn = 0;
    for (int i = 0; i < 4; i++) qn += (double)o.x.q[i] * o.x.q[i];
    if (!(fabs(qn - 1) < 1e-6)) fz_fail("after %s: body %d: |q|^2 = %g", call, b, qn);
    st = get_cov(m, d, b, cov);
    if (st != QMB_OK) fz_fail("after %s: qmb_get_cov(%d): %s", call, b, qmb_status_str(st));
    if (!finite_n(cov, QMB_NX * QMB_NX, (qmb_real)DBL_MAX)) FAIL_AT("covariance not finite", b);
    for (int i = 0; i < QMB_NX; i++) {
      qmb_real pii = cov[i * QMB_NX + i];
      if (!(pii >= 0)) fz_fail("after %s: body %d: variance %d = %g < 0", call, b, i, pii);
      for (int j = 0; j < i; j++) {
        qmb_real a = cov[i * QMB_NX + j], c = cov[j * QMB_NX + i];
        if (fabs(a - c) > 1e-9 * (fabs(a) + fabs(c)) + 1e-300)
          fz_fail("after %s: body %d: covariance not symmetric at (%d,%d): %g vs %g", call, b, i, j,
                  a, c);
      }
    }
    /* a covariance, not only its diagonal: positive semi-definite (to
     * rounding of the scalar type) */
    const double piv = min_corr_pivot(cov, QMB_NX);
    if (piv < (sizeof(qmb_real) == sizeof(float) ? -1e-3 : -1e-7))
      fz_fail("after %s: body %d: covariance not positive semi-definite (correlation pivot %g)",
              call, b, piv);
  }
  qmb_real com[3], com_vel[3];
  qmb_get_com(d, com, com_vel);
  if (!finite_n(com, 3, FZ_MAX_POS) || !finite_n(com_vel, 3, FZ_MAX_VEL))
    fz_fail("after %s: centre of mass or its velocity not finite or absurd", call);
  for (int c = 0; c < m->ncontact; c++) {
    if (!isfinite(d->contact_force[c])) fz_fail("after %s: contact %d: force not finite", call, c);
    if (d->contact_active[c] &&
        (!finite_n(d->anchor_pos[c], 3, FZ_MAX_POS) || !finite_n(d->anchor_quat[c], 4, 2)))
      fz_fail("after %s: contact %d: anchor not finite", call, c);
  }
  const qmb_real res[4] = {d->res_pos_before, d->res_pos_after, d->res_vel_before,
                           d->res_vel_after};
  if (!finite_n(res, 4, (qmb_real)DBL_MAX)) fz_fail("after %s: a residual is not finite", call);
}

void fz_check_unchanged(const qmb_data *before, const qmb_data *d, int step_refusal, qmb_status st,
                        const char *call) {
  static qmb_data tmp;
  tmp = *d;
  if (step_refusal) {
    if (d->status != st && d->status != before->status)
      fz_fail("refused %s: d->status = %d, neither the old one nor the returned %d", call,
              (int)d->status, (int)st);
    tmp.status = before->status;
    tmp.count.rejected = before->count.rejected;
  }
  const unsigned char *a = (const unsigned char *)before, *b = (const unsigned char *)&tmp;
  size_t s0 = offsetof(qmb_data, scratch), s1 = s0 + sizeof before->scratch;
  for (size_t i = 0; i < sizeof tmp; i++) {
    if (i >= s0 && i < s1) continue;
    if (a[i] != b[i])
      fz_fail("refused %s (%s) changed the data at byte %zu of qmb_data", call, qmb_status_str(st),
              i);
  }
}

/* QMB_FUZZ_VERBOSE=1: one line per step */
static void trace_step(const qmb_model *m, const qmb_data *d, const qmb_input *in, qmb_status st) {
  static int verbose = -1;
  if (verbose < 0) verbose = getenv("QMB_FUZZ_VERBOSE") != NULL;
  if (!verbose) return;
  double wmax = 0;
  for (int b = 0; b < m->nbody; b++) {
    for (int i = 0; i < 3; i++) {
      if (!(fabs(d->x[b].w[i]) <= wmax)) wmax = fabs(d->x[b].w[i]);
    }
  }
  fprintf(
      stderr,
      "qmb_step(dt %g, acc_valid %d, enc_n %d, fsr_n %d, rate %d): %d, faults 0x%x, max |w| %g\n",
      (double)in->dt, in->imu[0].acc_valid, in->enc_n, in->fsr_n, in->has_enc_rate, (int)st,
      d->faults, wmax);
}

qmb_status fz_step(const qmb_model *m, qmb_data *d, const qmb_input *in) {
  static qmb_data before;
  before = *d;
  qmb_status st = qmb_step(m, d, in);
  trace_step(m, d, in, st);
  fz_check_status(st, "qmb_step");
  if (st < 0) {
    fz_check_unchanged(&before, d, 1, st, "qmb_step");
  } else {
    if (d->status != st) fz_fail("qmb_step returned %d but d->status = %d", st, d->status);
    fz_check_data(m, d, "qmb_step");
  }
  return st;
}
