/* test_la.c - dense linear algebra against analytic results. */
#include "test_util.h"

START_TEST(test_mul) {
  const qmb_real A[6] = {1, 2, 3, 4, 5, 6};    /* 2 x 3 */
  const qmb_real B[6] = {7, 8, 9, 10, 11, 12}; /* 3 x 2 */
  qmb_real C[4];
  qmb_la_mul(C, A, B, 2, 3, 2);
  ck_assert(C[0] == 58 && C[1] == 64 && C[2] == 139 && C[3] == 154);
  const qmb_real Bt[6] = {7, 9, 11, 8, 10, 12}; /* B^T, 2 x 3 */
  qmb_la_mul_bt(C, A, Bt, 2, 3, 2);
  ck_assert(C[0] == 58 && C[1] == 64 && C[2] == 139 && C[3] == 154);
}
END_TEST

START_TEST(test_vec3) {
  const qmb_real a[3] = {1, 0, 0}, b[3] = {0, 1, 0};
  qmb_real c[3], S[9], r[3];
  qmb_v3_cross(c, a, b);
  ck_assert(c[0] == 0 && c[1] == 0 && c[2] == 1);
  qmb_v3_skew(S, a);
  qmb_m3_mulv(r, S, b); /* a x b */
  ck_assert(r[0] == 0 && r[1] == 0 && r[2] == 1);
  qmb_m3_mulvt(r, S, b); /* -a x b */
  ck_assert(r[2] == -1);
  ck_assert(qmb_v3_norm((qmb_real[3]){3, 4, 0}) == 5);
}
END_TEST

/* Cholesky of random SPD matrices: L L^T = A to 1e-12 relative (double) */
START_TEST(test_chol_spd) {
  rng_t r = {12345u + (uint64_t)_i};
  static qmb_real A[48 * 48], L[48 * 48];
  for (int trial = 0; trial < 20; trial++) {
    int n = 1 + (int)(rng_u(&r) * 48);
    double B[48 * 48];
    for (int i = 0; i < n * n; i++) B[i] = rng_s(&r);
    for (int i = 0; i < n; i++) {
      for (int j = 0; j < n; j++) {
        double s = 0;
        for (int k = 0; k < n; k++) s += B[i * n + k] * B[j * n + k];
        A[i * n + j] = (qmb_real)(s + (i == j ? 0.1 : 0.0));
      }
    }
    qmb_la_copy(L, A, n * n);
    qmb_real mr;
    ck_assert_int_eq(qmb_la_chol(L, n, n, &mr), 0);
    ck_assert(mr > 0 && mr <= 1);
    /* the smallest pivot relative to its diagonal: min_i L_ii^2 / A_ii */
    double want = 1;
    for (int i = 0; i < n; i++) {
      const double t = (double)L[i * n + i] * L[i * n + i] / A[i * n + i];
      if (t < want) want = t;
    }
    ck_assert_msg(fabs(mr - want) <= TOL(1e-12, 1e-5) * want, "min_rel %g, want %g", (double)mr,
                  want);
    double amax = 0, emax = 0;
    for (int i = 0; i < n; i++) {
      for (int j = 0; j < n; j++) {
        double s = 0;
        for (int k = 0; k < n; k++) s += (double)L[i * n + k] * L[j * n + k];
        double e = fabs(s - A[i * n + j]);
        if (e > emax) emax = e;
        if (fabs(A[i * n + j]) > amax) amax = fabs(A[i * n + j]);
        if (j > i) ck_assert(L[i * n + j] == 0);
      }
    }
    ck_assert_msg(emax / amax < TOL(1e-12, 1e-5), "n %d rel err %g", n, emax / amax);
    /* solve A x = b */
    qmb_real b[48], x[48];
    for (int i = 0; i < n; i++) x[i] = b[i] = (qmb_real)rng_s(&r);
    qmb_la_chol_solve(L, n, n, x);
    double rmax = 0, bmax = 0;
    for (int i = 0; i < n; i++) {
      double s = 0;
      for (int k = 0; k < n; k++) s += (double)A[i * n + k] * x[k];
      if (fabs(s - b[i]) > rmax) rmax = fabs(s - b[i]);
      if (fabs(b[i]) > bmax) bmax = fabs(b[i]);
    }
    ck_assert_msg(rmax / (amax * bmax) < TOL(1e-10, 1e-2), "solve residual %g", rmax);
  }
}
END_TEST

/* indefinite and semi-definite matrices: failure with the pivot index */
START_TEST(test_chol_indefinite) {
  qmb_real A[9] = {4, 2, 0, 2, 1, 0, 0, 0, 1}; /* rank-deficient leading 2x2 */
  ck_assert_int_eq(qmb_la_chol(A, 3, 3, NULL), 2);
  qmb_real B[4] = {1, 2, 2, 1}; /* eigenvalues 3, -1 */
  qmb_real mr = 1;
  ck_assert_int_eq(qmb_la_chol(B, 2, 2, &mr), 2);
  ck_assert(mr == 0);
  qmb_real C[1] = {-1};
  ck_assert_int_eq(qmb_la_chol(C, 1, 1, NULL), 1);
  qmb_real D[1] = {NAN};
  ck_assert_int_eq(qmb_la_chol(D, 1, 1, NULL), 1);
  qmb_real E[4] = {1, 0, 0, (qmb_real)INFINITY}; /* a pivot not finite */
  mr = 1;
  ck_assert_int_eq(qmb_la_chol(E, 2, 2, &mr), 2);
  ck_assert(mr == 0);
  /* beyond the capacity: refused, untouched */
  enum { M = QMB_LA_MAX_N + 1 };
  static qmb_real F[M * M];
  for (int i = 0; i < M; i++) F[i * M + i] = 1;
  ck_assert_int_ne(qmb_la_chol(F, M, M, NULL), 0);
  for (int i = 0; i < M * M; i++) ck_assert(F[i] == (i % (M + 1) == 0 ? 1 : 0));
  /* n = 0 zeroes nothing */
  qmb_real z[1] = {3};
  qmb_la_zero(z, 0);
  ck_assert(z[0] == 3);
}
END_TEST

/* the inverse of a dense factor (first = NULL): A^-1 */
START_TEST(test_chol_inv_dense) {
  qmb_real A[9] = {4, 1, 0.5, 1, 3, 0.25, 0.5, 0.25, 2}, L[9];
  qmb_la_copy(L, A, 9);
  ck_assert_int_eq(qmb_la_chol(L, 3, 3, NULL), 0);
  qmb_la_chol_inv_env(L, 3, 3, NULL, 0, 3);
  for (int i = 0; i < 3; i++) {
    for (int j = 0; j < 3; j++) {
      double t = 0; /* (A Z)_ij, Z symmetric from its lower triangle */
      for (int k = 0; k < 3; k++) t += A[i * 3 + k] * (k >= j ? L[k * 3 + j] : L[j * 3 + k]);
      ck_assert_msg(fabs(t - (i == j)) < TOL(1e-12, 1e-5), "%d %d %g", i, j, t);
    }
  }
}
END_TEST

START_TEST(test_finite_maxabs) {
  qmb_real a[3] = {1, -3, 2};
  ck_assert(qmb_la_finite(a, 3));
  ck_assert(qmb_la_maxabs(a, 3) == 3);
  a[1] = INFINITY;
  ck_assert(!qmb_la_finite(a, 3));
  a[1] = NAN;
  ck_assert(!qmb_la_finite(a, 3));
  ck_assert(!qmb_finite(qmb_la_maxabs(a, 3)));
}
END_TEST

/* an SPD N x N matrix (dense storage) with a random envelope: row i zero
 * left of first[i] */
static void env_spd(rng_t *r, int N, qmb_real *A, int *first) {
  /* a random envelope: blocks coupling to a few earlier blocks */
  for (int i = 0; i < N; i++) {
    int f = i - (int)(rng_u(r) * 12);
    first[i] = f < 0 ? 0 : f;
    if (i > 0 && first[i] > first[i - 1] + 6) first[i] = first[i - 1] + 6;
    if (first[i] > i) first[i] = i;
  }
  /* SPD with that sparsity: A = B B^T where row i of B is zero left of
   * first[i] and first is non-decreasing enough to keep the envelope */
  for (int i = 1; i < N; i++)
    if (first[i] < first[i - 1]) first[i] = first[i - 1];
  static double B[64 * 64];
  memset(B, 0, sizeof B);
  ck_assert(N <= 64);
  for (int i = 0; i < N; i++)
    for (int k = first[i]; k <= i; k++) B[i * N + k] = rng_s(r) + (k == i ? 2.0 : 0.0);
  for (int i = 0; i < N; i++) {
    for (int j = 0; j < N; j++) {
      double t = 0;
      for (int k = 0; k < N; k++) t += B[i * N + k] * B[j * N + k];
      A[i * N + j] = (qmb_real)t;
    }
  }
  for (int i = 0; i < N; i++)
    for (int j = 0; j < first[i]; j++) ck_assert(A[i * N + j] == 0);
}

/* the envelope Cholesky equals the dense one on a matrix with an envelope
 * (row i zero left of first[i]), and so do its solves */
START_TEST(test_chol_envelope) {
  rng_t r = {4711 + (uint64_t)_i};
  enum { N = 40 };
  static qmb_real A[N * N], L1[N * N], L2[N * N];
  int first[N];
  env_spd(&r, N, A, first);
  qmb_la_copy(L1, A, N * N);
  qmb_la_copy(L2, A, N * N);
  ck_assert_int_eq(qmb_la_chol(L1, N, N, NULL), 0);
  ck_assert_int_eq(qmb_la_chol_env(L2, N, N, first, NULL), 0);
  for (int i = 0; i < N * N; i++)
    ck_assert(fabs(L1[i] - L2[i]) <= TOL(1e-12, 1e-4) * (1 + fabs(L1[i])));
  qmb_real b1[N], b2[N];
  for (int i = 0; i < N; i++) b1[i] = b2[i] = (qmb_real)rng_s(&r);
  qmb_la_chol_solve(L1, N, N, b1);
  qmb_la_chol_solve_env(L2, N, N, first, NULL, b2);
  for (int i = 0; i < N; i++)
    ck_assert(fabs(b1[i] - b2[i]) <= TOL(1e-10, 1e-2) * (1 + fabs(b1[i])));
  /* the selected inverse: A^-1 inside the envelope, from the solves of unit
   * vectors (the dense factor) */
  /* in two calls: the trailing half first (its own entries are complete
   * after it), then the rest */
  static qmb_real L3[N * N], L4[N * N];
  qmb_la_copy(L3, L2, N * N);
  qmb_la_copy(L4, L2, N * N);
  qmb_la_chol_inv_env(L3, N, N, first, N / 2, N);
  qmb_la_chol_inv_env(L2, N, N, first, N / 2, N);
  for (int i = N / 2; i < N; i++)
    for (int j = N / 2; j <= i; j++) ck_assert(L3[i * N + j] == L2[i * N + j]);
  for (int i = 0; i < N; i++)
    for (int j = 0; j < N / 2 && j <= i; j++) ck_assert(L3[i * N + j] == L4[i * N + j]);
  qmb_la_chol_inv_env(L2, N, N, first, 0, N / 2);
  double amax = 0;
  for (int j = 0; j < N; j++) {
    qmb_real e[N];
    qmb_la_zero(e, N);
    e[j] = 1;
    qmb_la_chol_solve(L1, N, N, e);
    for (int i = j; i < N; i++) {
      if (first[i] > j) continue; /* outside the envelope: not computed */
      if (fabs(e[i]) > amax) amax = fabs(e[i]);
      ck_assert_msg(fabs(L2[i * N + j] - e[i]) <= TOL(1e-10, 1e-2) * (1 + fabs(e[i])),
                    "Z[%d][%d] %g vs %g", i, j, (double)L2[i * N + j], (double)e[i]);
    }
  }
  ck_assert(amax > 0.01);
}
END_TEST

/* the factor made again from row `from` on (the rows before kept, with
 * their reciprocal pivots) equals a whole factorisation of the changed
 * matrix: three rows from `from` on made decoupled rows of the identity,
 * as a slipped contact's in the projection; and the solves with the
 * reciprocal pivots equal those that divide */
START_TEST(test_chol_refactor) {
  rng_t r = {907 + (uint64_t)_i};
  enum { N = 40 };
  static qmb_real A[N * N], L1[N * N], L2[N * N];
  qmb_real rd1[N], rd2[N];
  int first[N];
  env_spd(&r, N, A, first);
  const int from = 5 + 7 * _i;
  qmb_la_copy(L2, A, N * N);
  ck_assert_int_eq(qmb_la_chol_env_r(L2, N, N, first, NULL, rd2, 0), 0);
  for (int k = from; k < from + 3; k++) {
    for (int j = 0; j < N; j++) A[k * N + j] = A[j * N + k] = (j == k);
  }
  qmb_la_copy(L1, A, N * N);
  ck_assert_int_eq(qmb_la_chol_env_r(L1, N, N, first, NULL, rd1, 0), 0);
  for (int i = from; i < N; i++) qmb_la_copy(L2 + i * N, A + i * N, N);
  ck_assert_int_eq(qmb_la_chol_env_r(L2, N, N, first, NULL, rd2, from), 0);
  for (int i = 0; i < N; i++) {
    ck_assert(fabs(rd1[i] - rd2[i]) <= TOL(1e-12, 1e-4) * fabs(rd1[i]));
    ck_assert(fabs(rd1[i] * L1[i * N + i] - 1) <= TOL(1e-14, 1e-6));
    for (int j = first[i]; j <= i; j++)
      ck_assert(fabs(L1[i * N + j] - L2[i * N + j]) <=
                TOL(1e-12, 1e-4) * (1 + fabs(L1[i * N + j])));
  }
  qmb_real b1[N], b2[N];
  for (int i = 0; i < N; i++) b1[i] = b2[i] = (qmb_real)rng_s(&r);
  qmb_la_chol_solve_env(L1, N, N, first, NULL, b1);
  qmb_la_chol_solve_env(L2, N, N, first, rd2, b2);
  for (int i = 0; i < N; i++)
    ck_assert(fabs(b1[i] - b2[i]) <= TOL(1e-10, 1e-2) * (1 + fabs(b1[i])));
  for (int k = from; k < from + 3; k++) ck_assert(L2[k * N + k] == 1);
}
END_TEST

int main(void) {
  const check_test tests[] = {{test_mul, 1},
                              {test_vec3, 1},
                              {test_chol_spd, 3},
                              {test_chol_indefinite, 1},
                              {test_chol_envelope, 5},
                              {test_finite_maxabs, 1},
                              {test_chol_inv_dense, 1},
                              {test_chol_refactor, 4}};
  return CHECK_RUN_TABLE("la", "core", 0, tests);
}
