/* qmb_la.h - small dense linear algebra (internal).
 * Row-major flat arrays, output argument first, sizes explicit. */
#ifndef QMB_LA_H
#define QMB_LA_H

#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include "qmb/qmb_types.h"

#ifdef QMB_USE_FLOAT
#define QMB_SQRT sqrtf
#define QMB_SIN sinf
#define QMB_COS cosf
#define QMB_ATAN2 atan2f
#define QMB_FABS fabsf
#define QMB_EPS 1.1920929e-7f
#else
#define QMB_SQRT sqrt
#define QMB_SIN sin
#define QMB_COS cos
#define QMB_ATAN2 atan2
#define QMB_FABS fabs
#define QMB_EPS 2.220446049250313e-16
#endif
#define QMB_R(x) ((qmb_real)(x))

/* debug assertion: programmer errors only; the handler lives in port/ */
#ifdef QMB_ENABLE_ASSERT
#include "qmb_port.h"
#define QMB_ASSERT(c) ((c) ? (void)0 : qmb_port_assert_failed(__FILE__, __LINE__, #c))
#else
#define QMB_ASSERT(c) ((void)0)
#endif

/* finite: not NaN, not +-Inf - the exponent bits of the IEEE 754 value
 * are not all ones (integer work only: no x87 operation; works under
 * -ffast-math too) */
#ifdef QMB_USE_FLOAT
static inline int qmb_finite(qmb_real x) {
  uint32_t u;
  memcpy(&u, &x, sizeof u);
  return (u & 0x7f800000u) != 0x7f800000u;
}
#else
static inline int qmb_finite(qmb_real x) {
  uint64_t u;
  memcpy(&u, &x, sizeof u);
  /* the exponent is in the high word: one 32-bit test on the i586 */
  return ((uint32_t)(u >> 32) & 0x7ff00000u) != 0x7ff00000u;
}
#endif
int qmb_la_finite(const qmb_real *a, int n);
/* the upper triangle (diagonal included) of the n x n matrix A finite: for
 * a matrix whose lower triangle is about to be the mirror of its upper
 * (qmb_la_mirror, the hygiene) the same test as qmb_la_finite on all of it,
 * at about half the work */
int qmb_la_finite_upper(const qmb_real *A, int n);
/* x rounded to qmb_real: where a result must be exactly what is stored
 * (an x87 register would keep a square that underflows in double) */
static inline qmb_real qmb_round(qmb_real x) {
  volatile qmb_real r = x; /* a store to memory rounds; a copy would not */
  return r;
}

void qmb_la_zero_n(qmb_real *a, int n);
void qmb_la_copy_n(qmb_real *dst, const qmb_real *src, int n);
/* a = 0, dst = src (n entries): a short one in place (most are 3 to 12
 * entries, where a call to memset or memcpy costs more than the stores),
 * a long one by the string functions; bit patterns kept (memcpy: no x87
 * load, which would quiet a signalling NaN) */
static inline void qmb_la_zero(qmb_real *a, int n) {
  if (n > 16) {
    qmb_la_zero_n(a, n);
    return;
  }
  for (int i = 0; i < n; i++) a[i] = 0;
}
static inline void qmb_la_copy(qmb_real *dst, const qmb_real *src, int n) {
  if (n > 16) {
    qmb_la_copy_n(dst, src, n);
    return;
  }
  for (int i = 0; i < n; i++) memcpy(&dst[i], &src[i], sizeof *dst);
}
qmb_real qmb_la_maxabs(const qmb_real *a, int n);
qmb_real qmb_la_dot(const qmb_real *a, const qmb_real *b, int n);

/* 3-vectors */
/* (the small products inline: a call costs as much as their work) */
static inline void qmb_v3_cross(qmb_real r[3], const qmb_real a[3], const qmb_real b[3]) {
  qmb_real x = a[1] * b[2] - a[2] * b[1];
  qmb_real y = a[2] * b[0] - a[0] * b[2];
  qmb_real z = a[0] * b[1] - a[1] * b[0];
  r[0] = x;
  r[1] = y;
  r[2] = z;
}

static inline qmb_real qmb_v3_dot(const qmb_real a[3], const qmb_real b[3]) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

qmb_real qmb_v3_norm(const qmb_real a[3]);
void qmb_v3_skew(qmb_real S[9], const qmb_real v[3]);
/* r = M v, r = M^T v for 3x3 M */
static inline void qmb_m3_mulv(qmb_real r[3], const qmb_real M[9], const qmb_real v[3]) {
  qmb_real x = M[0] * v[0] + M[1] * v[1] + M[2] * v[2];
  qmb_real y = M[3] * v[0] + M[4] * v[1] + M[5] * v[2];
  qmb_real z = M[6] * v[0] + M[7] * v[1] + M[8] * v[2];
  r[0] = x;
  r[1] = y;
  r[2] = z;
}

static inline void qmb_m3_mulvt(qmb_real r[3], const qmb_real M[9], const qmb_real v[3]) {
  qmb_real x = M[0] * v[0] + M[3] * v[1] + M[6] * v[2];
  qmb_real y = M[1] * v[0] + M[4] * v[1] + M[7] * v[2];
  qmb_real z = M[2] * v[0] + M[5] * v[1] + M[8] * v[2];
  r[0] = x;
  r[1] = y;
  r[2] = z;
}

/* C(n x p) = A(n x m) B(m x p) */
void qmb_la_mul(qmb_real *C, const qmb_real *A, const qmb_real *B, int n, int m, int p);
/* C(n x p) = A(n x m) B(p x m)^T */
void qmb_la_mul_bt(qmb_real *C, const qmb_real *A, const qmb_real *B, int n, int m, int p);

/* A = (A + A^T) / 2 for n x n */
void qmb_la_symmetrize(qmb_real *A, int n);
/* the strict upper triangle copied onto the lower (no arithmetic: for
 * matrices whose computation is symmetric up to rounding) */
void qmb_la_mirror(qmb_real *A, int n);

/* Matrices of the factorisations are stored row by row: dense with leading
 * dimension lda, or (lda = QMB_LA_PACKED) the lower triangle packed, row i
 * at i (i + 1) / 2 - dense storage of the triangle, every zero in it kept. */
#define QMB_LA_PACKED 0
static inline size_t qmb_la_row(int i, int lda) {
  return lda ? (size_t)i * (size_t)lda : (size_t)i * (size_t)(i + 1) / 2;
}

/* In-place Cholesky A = L L^T of the n x n matrix A (leading dimension lda;
 * only the lower triangle is read; L is written to the lower triangle, the
 * strict upper triangle is zeroed). Returns 0 on success or k + 1 when
 * pivot k is not positive (A then holds garbage from row k on). *min_rel
 * (optional) receives the smallest pivot^2 / A_kk ratio seen. */
int qmb_la_chol(qmb_real *A, int n, int lda, qmb_real *min_rel);
/* the same with an envelope: row i of A (and so of L) is zero left of
 * column first[i] (first[i] <= i); the work skips those zeros, and the
 * entries there are neither read nor written (they may hold anything: every
 * reader of an envelope factor takes first). first = NULL is the dense
 * case. n <= QMB_LA_MAX_N. */
int qmb_la_chol_env(qmb_real *A, int n, int lda, const int *first, qmb_real *min_rel);
/* the same, and rdiag[i] = 1 / L_ii for the solves below (a division
 * costs four multiplications on an x87); rows [0, from) are a factor
 * already, with their rdiag (a matrix whose rows from `from` on changed) */
int qmb_la_chol_env_r(qmb_real *A, int n, int lda, const int *first, qmb_real *min_rel,
                      qmb_real *rdiag, int from);
/* the entries of A^-1 within the envelope of the factor L (first as for
 * qmb_la_chol_env), in place of L, column by column from j1 - 1 down to
 * j0: column j needs L's column j and A^-1 of the rows and columns after
 * it, so a first call has j1 = n and a later one may go on from where the
 * last stopped (j1 = its j0). Afterwards the envelope's lower triangle
 * from row and column j0 on holds A^-1 (symmetric); L's columns >= j0 are
 * gone, its columns < j0 are intact. */
void qmb_la_chol_inv_env(qmb_real *L, int n, int lda, const int *first, int j0, int j1);
/* solve L L^T x = b in place (b of length n) with the factor of qmb_la_chol.
 * The _env solves take the envelope (first, or NULL) and rdiag: the
 * diagonal's reciprocals of qmb_la_chol_env_r, or NULL (divide). */
void qmb_la_chol_solve(const qmb_real *L, int n, int lda, qmb_real *b);
void qmb_la_chol_solve_env(const qmb_real *L, int n, int lda, const int *first,
                           const qmb_real *rdiag, qmb_real *b);
/* solve L^T x = b in place */
void qmb_la_back_subst_env(const qmb_real *L, int n, int lda, const int *first,
                           const qmb_real *rdiag, qmb_real *b);
/* solve L y = b in place, b[0..from) known to be zero */
void qmb_la_fwd_subst(const qmb_real *L, int n, int lda, qmb_real *b, int from);
void qmb_la_fwd_subst_env(const qmb_real *L, int n, int lda, const int *first,
                          const qmb_real *rdiag, qmb_real *b, int from);

/* the largest matrix the factorisation takes */
#define QMB_LA_MAX_N (QMB_MAX_ROWS > QMB_NX_LA ? QMB_MAX_ROWS : QMB_NX_LA)
#define QMB_NX_LA 12

#endif /* QMB_LA_H */
