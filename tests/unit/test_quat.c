/* test_quat.c - quaternions and SO(3) maps against analytic results. */
#include "test_util.h"

static void mat_of(qmb_real R[9], const qmb_real q[4]) { qmb_quat_to_mat(R, q); }

START_TEST(test_axis_angle_rotate) {
  /* 90 degrees about z maps x to y */
  const qmb_real z[3] = {0, 0, 1}, x[3] = {1, 0, 0};
  qmb_real q[4], r[3];
  qmb_quat_axis_angle(q, z, (qmb_real)1.5707963267948966);
  qmb_quat_rotate(r, q, x);
  ck_assert(fabs(r[0]) < TOL(1e-15, 1e-6) && fabs(r[1] - 1) < TOL(1e-15, 1e-6));
  qmb_quat_rotate_inv(r, q, r);
  ck_assert(fabs(r[0] - 1) < TOL(1e-15, 1e-6));
}
END_TEST

START_TEST(test_mul_matches_matrices) {
  rng_t r = {777};
  for (int t = 0; t < 100; t++) {
    qmb_real a[4], b[4], ab[4], Ra[9], Rb[9], Rab[9], RaRb[9];
    rng_quat(&r, a, 3.1);
    rng_quat(&r, b, 3.1);
    qmb_quat_mul(ab, a, b);
    mat_of(Ra, a);
    mat_of(Rb, b);
    mat_of(Rab, ab);
    qmb_la_mul(RaRb, Ra, Rb, 3, 3, 3);
    for (int i = 0; i < 9; i++) ck_assert(fabs(Rab[i] - RaRb[i]) < TOL(1e-14, 1e-5));
    qmb_real v[3] = {(qmb_real)rng_s(&r), (qmb_real)rng_s(&r), (qmb_real)rng_s(&r)}, r1[3], r2[3];
    qmb_quat_rotate(r1, a, v);
    qmb_m3_mulv(r2, Ra, v);
    for (int i = 0; i < 3; i++) ck_assert(fabs(r1[i] - r2[i]) < TOL(1e-14, 1e-5));
  }
}
END_TEST

START_TEST(test_exp_log) {
  rng_t r = {99};
  for (int t = 0; t < 200; t++) {
    qmb_real w[3], ax[3], q[4], w2[3];
    rng_unit3(&r, ax);
    double ang = (t < 20) ? 1e-9 * t : 3.1 * rng_u(&r);
    for (int i = 0; i < 3; i++) w[i] = (qmb_real)(ang * ax[i]);
    qmb_quat_exp(q, w);
    double n = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
    ck_assert(fabs(n - 1) < TOL(1e-15, 1e-6));
    qmb_quat_log(w2, q);
    for (int i = 0; i < 3; i++) ck_assert(fabs(w[i] - w2[i]) < TOL(1e-13, 1e-5));
    /* -q is the same rotation */
    for (int i = 0; i < 4; i++) q[i] = -q[i];
    qmb_quat_log(w2, q);
    for (int i = 0; i < 3; i++) ck_assert(fabs(w[i] - w2[i]) < TOL(1e-13, 1e-5));
  }
  /* analytic: rotation of pi/2 about x */
  qmb_real q[4] = {(qmb_real)0.7071067811865476, (qmb_real)0.7071067811865476, 0, 0}, w[3];
  qmb_quat_log(w, q);
  ck_assert(fabs(w[0] - 1.5707963267948966) < TOL(1e-14, 1e-6));
}
END_TEST

/* exp(phi + eps) = exp(Jl(phi) eps) exp(phi) to second order */
START_TEST(test_left_jacobian) {
  rng_t r = {4242};
  for (int t = 0; t < 50; t++) {
    qmb_real phi[3], ax[3], J[9], Ji[9], I[9];
    rng_unit3(&r, ax);
    double ang = (t < 5) ? 1e-5 * t : 2.5 * rng_u(&r);
    for (int i = 0; i < 3; i++) phi[i] = (qmb_real)(ang * ax[i]);
    qmb_so3_jl(J, phi);
    qmb_so3_jl_inv(Ji, phi);
    qmb_la_mul(I, J, Ji, 3, 3, 3);
    for (int i = 0; i < 9; i++) ck_assert(fabs(I[i] - (i % 4 == 0)) < TOL(1e-12, 1e-4));
#ifndef QMB_USE_FLOAT
    const double h = 1e-6;
    for (int c = 0; c < 3; c++) {
      qmb_real p2[3] = {phi[0], phi[1], phi[2]}, q1[4], q2[4], dq[4], e[3];
      p2[c] += h;
      qmb_quat_exp(q1, phi);
      qmb_quat_exp(q2, p2);
      qmb_quat_mul_conj(dq, q2, q1);
      qmb_quat_log(e, dq);
      for (int i = 0; i < 3; i++) ck_assert(fabs(e[i] / h - J[i * 3 + c]) < 1e-5);
    }
#endif
  }
}
END_TEST

START_TEST(test_normalize_twist) {
  qmb_real q[4] = {2, 0, 0, 0};
  ck_assert(qmb_quat_normalize(q) && q[0] == 1);
  qmb_real z[4] = {0, 0, 0, 0};
  ck_assert(!qmb_quat_normalize(z));
  qmb_real n[4] = {NAN, 0, 0, 0};
  ck_assert(!qmb_quat_normalize(n));
  /* twist about z of (rotation 0.7 about z) * (0.2 about x) is ~0.7 */
  const qmb_real ez[3] = {0, 0, 1}, ex[3] = {1, 0, 0};
  qmb_real a[4], b[4], c[4];
  qmb_quat_axis_angle(a, ez, (qmb_real)0.7);
  ck_assert(fabs(qmb_quat_twist(a, ez) - 0.7) < TOL(1e-14, 1e-6));
  qmb_quat_axis_angle(b, ex, (qmb_real)-2.9);
  ck_assert(fabs(qmb_quat_twist(b, ex) + 2.9) < TOL(1e-13, 1e-5));
  qmb_quat_mul(c, a, b);
  /* swing about z after the twist about x: the twist is recovered */
  ck_assert(fabs(qmb_quat_twist(c, ex) + 2.9) < TOL(1e-13, 1e-5));
  /* a half turn is +pi either way round: the range is (-pi, pi] */
  const qmb_real h1[4] = {0, 1, 0, 0}, h2[4] = {0, -1, 0, 0};
  ck_assert(fabs(qmb_quat_twist(h1, ex) - 3.14159265358979) < TOL(1e-12, 1e-6));
  ck_assert(fabs(qmb_quat_twist(h2, ex) - 3.14159265358979) < TOL(1e-12, 1e-6));
}
END_TEST

int main(void) {
  const check_test tests[] = {{test_axis_angle_rotate, 1},
                              {test_mul_matches_matrices, 1},
                              {test_exp_log, 1},
                              {test_left_jacobian, 1},
                              {test_normalize_twist, 1}};
  return CHECK_RUN_TABLE("quat", "core", 0, tests);
}
