/* qmb_la.c - small dense linear algebra. */
#include "qmb_la.h"

int qmb_la_finite(const qmb_real *a, int n) {
  /* one test at the end: a non-finite entry has every exponent bit set */
  int bad = 0;
  for (int i = 0; i < n; i++) bad |= !qmb_finite(a[i]);
  return !bad;
}

int qmb_la_finite_upper(const qmb_real *A, int n) {
  int bad = 0;
  for (int i = 0; i < n; i++) {
    const qmb_real *r = A + (size_t)i * (size_t)n;
    for (int j = i; j < n; j++) bad |= !qmb_finite(r[j]);
  }
  return !bad;
}

void qmb_la_zero_n(qmb_real *a, int n) {
  if (n > 0) memset(a, 0, (size_t)n * sizeof *a); /* IEEE 754: +0 is all zero bits */
}

void qmb_la_copy_n(qmb_real *dst, const qmb_real *src, int n) {
  if (n > 0) memcpy(dst, src, (size_t)n * sizeof *dst); /* string moves: no x87 */
}

qmb_real qmb_la_maxabs(const qmb_real *a, int n) {
  qmb_real m = 0;
  for (int i = 0; i < n; i++) {
    qmb_real x = QMB_FABS(a[i]);
    if (x > m || !qmb_finite(x)) m = x;
  }
  return m;
}

qmb_real qmb_la_dot(const qmb_real *a, const qmb_real *b, int n) {
  qmb_real s = 0;
  for (int i = 0; i < n; i++) s += a[i] * b[i];
  return s;
}

qmb_real qmb_v3_norm(const qmb_real a[3]) { return QMB_SQRT(qmb_v3_dot(a, a)); }

void qmb_v3_skew(qmb_real S[9], const qmb_real v[3]) {
  S[0] = 0;
  S[1] = -v[2];
  S[2] = v[1];
  S[3] = v[2];
  S[4] = 0;
  S[5] = -v[0];
  S[6] = -v[1];
  S[7] = v[0];
  S[8] = 0;
}

void qmb_la_mul(qmb_real *C, const qmb_real *A, const qmb_real *B, int n, int m, int p) {
  for (int i = 0; i < n; i++) {
    for (int j = 0; j < p; j++) {
      qmb_real s = 0;
      for (int k = 0; k < m; k++) s += A[i * m + k] * B[k * p + j];
      C[i * p + j] = s;
    }
  }
}

void qmb_la_mul_bt(qmb_real *C, const qmb_real *A, const qmb_real *B, int n, int m, int p) {
  for (int i = 0; i < n; i++) {
    for (int j = 0; j < p; j++) {
      qmb_real s = 0;
      for (int k = 0; k < m; k++) s += A[i * m + k] * B[j * m + k];
      C[i * p + j] = s;
    }
  }
}

void qmb_la_mirror(qmb_real *A, int n) {
  for (int i = 1; i < n; i++) {
    for (int j = 0; j < i; j++) A[i * n + j] = A[j * n + i];
  }
}

void qmb_la_symmetrize(qmb_real *A, int n) {
  for (int i = 0; i < n; i++) {
    for (int j = 0; j < i; j++) {
      qmb_real s = QMB_R(0.5) * (A[i * n + j] + A[j * n + i]);
      A[i * n + j] = s;
      A[j * n + i] = s;
    }
  }
}

/* up-looking (row by row) Cholesky; the reciprocals of the pivots are kept
 * so the inner loop multiplies instead of dividing (FDIV costs 4x FMUL on
 * the x87) */
int qmb_la_chol_env(qmb_real *A, int n, int lda, const int *first, qmb_real *min_rel) {
  qmb_real inv[QMB_LA_MAX_N];
  return qmb_la_chol_env_r(A, n, lda, first, min_rel, inv, 0);
}

int qmb_la_chol_env_r(qmb_real *A, int n, int lda, const int *first, qmb_real *min_rel,
                      qmb_real *inv, int from) {
  qmb_real *row[QMB_LA_MAX_N]; /* where each row starts */
  int fst[QMB_LA_MAX_N];
  qmb_real mr = 1;
  if (n > QMB_LA_MAX_N) return 1;
  for (int i = 0; i < n; i++) {
    row[i] = A + qmb_la_row(i, lda);
    fst[i] = first ? first[i] : 0;
  }
  for (int i = from > 0 ? from : 0; i < n; i++) {
    qmb_real *ri = row[i];
    const int fi = fst[i];
    for (int j = fi; j < i; j++) {
      const qmb_real *rj = row[j];
      const int k0 = fi > fst[j] ? fi : fst[j];
      qmb_real s = ri[j];
      for (int k = k0; k < j; k++) s -= ri[k] * rj[k];
      ri[j] = s * inv[j];
    }
    qmb_real a = ri[i], d = a;
    for (int k = fi; k < i; k++) d -= ri[k] * ri[k];
    if (!(d > 0) || !qmb_finite(d)) {
      if (min_rel) *min_rel = 0;
      return i + 1;
    }
    if (a > 0 && d < mr * a) mr = d / a;
    qmb_real l = QMB_SQRT(d);
    ri[i] = l;
    inv[i] = QMB_R(1) / l;
    for (int k = i + 1; k < n && lda; k++) ri[k] = 0; /* a dense matrix's upper part */
  }
  if (min_rel) *min_rel = mr;
  return 0;
}

int qmb_la_chol(qmb_real *A, int n, int lda, qmb_real *min_rel) {
  return qmb_la_chol_env(A, n, lda, NULL, min_rel);
}

/* Takahashi's recurrence for Z = A^-1 = L^-T L^-1 on the envelope: for
 * column j from the last, Z_ij = (delta_ij / L_jj - sum_{k>j} L_kj Z_ki) / L_jj
 * (i >= j), the sum over the rows k below j that L's column j reaches
 * (first[k] <= j). Every Z_ki needed lies in the envelope (first[max] <=
 * j <= min), so Z overwrites L in place; column j of L is copied first. */
void qmb_la_chol_inv_env(qmb_real *L, int n, int lda, const int *first, int j0, int j1) {
  qmb_real col[QMB_LA_MAX_N];
  int rows[QMB_LA_MAX_N];
  size_t off[QMB_LA_MAX_N]; /* where each row starts */
  for (int k = 0; k < n; k++) off[k] = qmb_la_row(k, lda);
  for (int j = j1 - 1; j >= j0; j--) {
    int nr = 0;
    for (int k = j + 1; k < n; k++) {
      if ((first ? first[k] : 0) <= j) {
        rows[nr] = k;
        col[nr++] = L[off[k] + j];
      }
    }
    const qmb_real ljj = L[off[j] + j], rl = QMB_R(1) / ljj;
    /* rows i > j of column j (in the envelope: the same rows), then the
     * diagonal; Z_ik for the rows k before i is in row i, for those from i
     * on in column i */
    for (int a = 0; a < nr; a++) {
      const int i = rows[a];
      const qmb_real *ri = L + off[i];
      qmb_real t = 0;
      for (int b = 0; b < a; b++) t += col[b] * ri[rows[b]];
      for (int b = a; b < nr; b++) t += col[b] * L[off[rows[b]] + i];
      L[off[i] + j] = -t * rl;
    }
    qmb_real t = 0;
    for (int b = 0; b < nr; b++) t += col[b] * L[off[rows[b]] + j];
    L[off[j] + j] = (rl - t) * rl;
  }
}

void qmb_la_fwd_subst_env(const qmb_real *L, int n, int lda, const int *first,
                          const qmb_real *rdiag, qmb_real *b, int from) {
  for (int i = from; i < n; i++) {
    const qmb_real *ri = L + qmb_la_row(i, lda);
    int k0 = first ? first[i] : 0;
    if (k0 < from) k0 = from;
    qmb_real s = b[i];
    for (int k = k0; k < i; k++) s -= ri[k] * b[k];
    b[i] = rdiag ? s * rdiag[i] : s / ri[i];
  }
}

void qmb_la_fwd_subst(const qmb_real *L, int n, int lda, qmb_real *b, int from) {
  qmb_la_fwd_subst_env(L, n, lda, NULL, NULL, b, from);
}

void qmb_la_back_subst_env(const qmb_real *L, int n, int lda, const int *first,
                           const qmb_real *rdiag, qmb_real *b) {
  /* row by row of L, from the last */
  for (int i = n - 1; i >= 0; i--) {
    const qmb_real *ri = L + qmb_la_row(i, lda);
    qmb_real x = rdiag ? b[i] * rdiag[i] : b[i] / ri[i];
    b[i] = x;
    for (int k = first ? first[i] : 0; k < i; k++) b[k] -= ri[k] * x;
  }
}

void qmb_la_chol_solve_env(const qmb_real *L, int n, int lda, const int *first,
                           const qmb_real *rdiag, qmb_real *b) {
  qmb_la_fwd_subst_env(L, n, lda, first, rdiag, b, 0);
  qmb_la_back_subst_env(L, n, lda, first, rdiag, b);
}

void qmb_la_chol_solve(const qmb_real *L, int n, int lda, qmb_real *b) {
  qmb_la_chol_solve_env(L, n, lda, NULL, NULL, b);
}
