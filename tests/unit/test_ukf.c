/* test_ukf.c - the per-body quaternion UKF of the non-root bodies: its
 * partitioned transform against the full 12-D unscented transform. */
#include "ref_ukf.h"

static qmb_data d;

/* root + one limb on a ball joint */
static void two_bodies(qmb_model *m, rng_t *r) {
  static const int parent[2] = {-1, 0};
  tm_tree(r, m, 2, parent, 3);
  m->body[1].acc_std = 3;
  m->body[1].angacc_std = 30;
  ck_assert_int_eq(qmb_model_check(m), QMB_OK);
}

/* body 1 at a random state (turned by up to 3 rad, velocity in [-1, 1) m/s,
 * angular velocity in [-3, 3) rad/s per axis) with a random covariance P
 * (rng_spd with scale and eps) */
static void random_body1(rng_t *r, const qmb_model *m, qmb_real P[144], double scale, double eps) {
  rng_spd(r, P, 12, scale, eps);
  qmb_state x = d.x[1];
  rng_quat(r, x.q, 3.0);
  for (int i = 0; i < 3; i++) {
    x.v[i] = (qmb_real)rng_s(r);
    x.w[i] = (qmb_real)(3 * rng_s(r));
  }
  ck_assert_int_eq(qmb_set_body(m, &d, 1, &x, P), QMB_OK);
}

/* two_bodies, reset at the origin, upright, every hinge at 0 */
static void two_bodies_reset(qmb_model *m, rng_t *r) {
  two_bodies(m, r);
  const qmb_real p0[3] = {0, 0, 0}, q0[4] = {1, 0, 0, 0};
  ck_assert_int_eq(qmb_reset(m, &d, p0, q0, NULL), QMB_OK);
}

/* the partitioned transform agrees with the unscented transform over all 12
 * error states, for a free limb and for one driven by an accelerometer
 * mounted off its centre of mass with a rotated mount; iterations 4 and 5
 * give the centre point a weight (ukf_kappa 2: every w0 term counts), 6
 * and 7 make both transforms linear (below) */
START_TEST(test_partitioned_matches_full) {
  rng_t r = {77 + (uint64_t)_i};
  qmb_model m;
  two_bodies(&m, &r);
  if (_i >= 4) m.opt.ukf_kappa = 2;
  const int driven = _i & 1;
  if (driven) {
    m.nimu = 1;
    qmb_imu *u = &m.imu[0];
    u->body = 1;
    rng_quat(&r, u->quat, 1.0);
    u->pos[0] = (qmb_real)0.02;
    u->pos[2] = (qmb_real)0.05;
    u->has_acc = 1;
    u->acc_noise = (qmb_real)0.01;
    u->gyro_noise = (qmb_real)0.01;
    ck_assert_int_eq(qmb_model_check(&m), QMB_OK);
  }
  const qmb_real p0[3] = {0.1, 0.2, 0.3}, q0[4] = {1, 0, 0, 0};
  ck_assert_int_eq(qmb_reset(&m, &d, p0, q0, NULL), QMB_OK);
  qmb_real P[144];
  random_body1(&r, &m, P, 0.03, 1e-6);
  /* 6, 7: the rotation and angular velocity nearly known (std / 1000, no
   * angular acceleration spread), where both transforms are linear and
   * must agree to rounding, every dt^2 term included */
  const int lin = _i >= 6;
  if (lin) {
    m.body[1].angacc_std = (qmb_real)1e-3;
    for (int i = 0; i < 12; i++) {
      for (int j = 0; j < 12; j++) {
        const int ri = (i >= 3 && i < 6) || i >= 9, rj = (j >= 3 && j < 6) || j >= 9;
        P[i * 12 + j] *= (qmb_real)((ri ? 1e-3 : 1) * (rj ? 1e-3 : 1));
      }
    }
    ck_assert_int_eq(qmb_set_body(&m, &d, 1, &d.x[1], P), QMB_OK);
  }
  /* the library's own copy after hygiene is the reference's start */
  qmb_state xr = d.x[1];
  qmb_real Pr[144];
  qmb_la_copy(Pr, d.N[1], 144);
  const qmb_real acc[3] = {0.3, -0.2, 9.9};
  for (int k = 0; k < 20; k++) {
    ck_assert_int_eq(
        qmb_ukf_predict(&m, &d, 1, (qmb_real)0.005, driven ? &m.imu[0] : NULL, driven ? acc : NULL),
        QMB_OK);
    ck_assert(ref_predict(&m, &m.body[1], &xr, Pr, 0.005, driven ? &m.imu[0] : NULL,
                          driven ? acc : NULL));
  }
  qmb_real dx[12];
  tm_boxminus(dx, &d.x[1], &xr);
  /* the two sigma sets differ in their spread (n + kappa = 6 vs 12), so the
   * means differ in the fourth moments: ~1e-6 here after 20 steps */
  for (int i = 0; i < 12; i++)
    ck_assert_msg(fabs(dx[i]) < (lin ? TOL(1e-11, 1e-5) : TOL(1e-5, 1e-4)), "mean %d: %g", i,
                  dx[i]);
  for (int i = 0; i < 12; i++) {
    for (int j = 0; j < 12; j++) {
      double a = d.N[1][i * 12 + j], b = Pr[i * 12 + j];
      double sc = sqrt(Pr[i * 13] * Pr[j * 13]);
      /* (float: the nearly known states' small entries are rounding) */
      ck_assert_msg(
          fabs(a - b) < (lin ? TOL(1e-8, 1e-3) : TOL(5e-3, 8e-3)) * sc + (lin ? TOL(0, 1e-7) : 0),
          "P[%d][%d] %g vs %g", i, j, a, b);
    }
  }
  /* and the prediction did something: the covariance grew */
  ck_assert(d.N[1][6 * 13] > P[6 * 13]);
}
END_TEST

/* a body without an IMU: its first-order prediction equals the unscented
 * one for the small own covariances of the limbs, and stays close (the
 * transform's second-order terms) for a large one */
START_TEST(test_first_order_matches_ukf) {
  rng_t r = {88 + (uint64_t)_i};
  qmb_model m;
  two_bodies(&m, &r);
  const qmb_real p0[3] = {0.1, 0.2, 0.3}, q0[4] = {1, 0, 0, 0};
  ck_assert_int_eq(qmb_reset(&m, &d, p0, q0, NULL), QMB_OK);
  const double scale = _i == 0 ? 1e-3 : 0.03;
  qmb_real P[144];
  random_body1(&r, &m, P, scale, 1e-8);
  static qmb_data e;
  e = d;
  for (int k = 0; k < 20; k++) {
    ck_assert_int_eq(qmb_ukf_predict(&m, &d, 1, (qmb_real)0.005, NULL, NULL), QMB_OK);
    ck_assert_int_eq(qmb_ekf_predict(&m, &e, 1, (qmb_real)0.005), QMB_OK);
  }
  qmb_real dx[12];
  tm_boxminus(dx, &d.x[1], &e.x[1]);
  /* the means differ in the second-order terms the first-order model leaves
   * out (the rotation of correlated (dtheta, dw)): of the order of the
   * variances, per step */
  double vmax = 0;
  for (int i = 0; i < 12; i++) vmax = P[i * 13] > vmax ? P[i * 13] : vmax;
  for (int i = 0; i < 12; i++) {
    ck_assert_msg(fabs(dx[i]) < 20 * vmax + TOL(1e-12, 1e-6), "mean %d: %g (variance %g)", i, dx[i],
                  vmax);
    for (int j = 0; j < 12; j++) {
      double a = d.N[1][i * 12 + j], b = e.N[1][i * 12 + j];
      double sc = sqrt(d.N[1][i * 13] * d.N[1][j * 13]);
      /* relative to the scale: the higher-order terms of exp/log at these
       * variances (case 0: up to 0.026 rad^2) are a few 1e-3 */
      ck_assert_msg(fabs(a - b) < (_i == 0 ? 5e-3 : 0.02) * sc, "P[%d][%d] %g vs %g (scale %g)", i,
                    j, a, b, sc);
    }
  }
}
END_TEST

/* the first-order prediction is F N F^T + Q with one F on both sides,
 * also when a body turns by a radian in a step (an encoder jump, a long
 * step): the rotation rows of F are [0, R(dt w), 0, dt Jl(dt w)], and F N F^T
 * is a covariance (case 0: 60 rad/s about a tilted axis over 20 ms; case 1:
 * 2 rad/s over 5 ms) */
START_TEST(test_first_order_fast_turn) {
  rng_t r = {99 + (uint64_t)_i};
  qmb_model m;
  two_bodies_reset(&m, &r);
  qmb_real P[144];
  rng_spd(&r, P, 12, 0.01, 1e-6);
  qmb_state x = d.x[1];
  const double wn = _i == 0 ? 60 : 2, dt = _i == 0 ? 0.02 : 0.005;
  const double ax[3] = {0.48, -0.6, 0.64}; /* unit */
  for (int i = 0; i < 3; i++) x.w[i] = (qmb_real)(wn * ax[i]);
  ck_assert_int_eq(qmb_set_body(&m, &d, 1, &x, P), QMB_OK);
  qmb_real N0[144];
  qmb_la_copy(N0, d.N[1], 144);
  ck_assert_int_eq(qmb_ekf_predict(&m, &d, 1, (qmb_real)dt), QMB_OK);
  /* the reference: F built whole, F N0 F^T + Q with Q as the library adds it */
  qmb_real dth[3], qw[4], Rw[9], Jl[9];
  for (int i = 0; i < 3; i++) dth[i] = (qmb_real)dt * x.w[i];
  qmb_quat_exp(qw, dth);
  qmb_quat_to_mat(Rw, qw);
  qmb_so3_jl(Jl, dth);
  qmb_real F[144] = {0}, FN[144], ref[144];
  for (int i = 0; i < 12; i++) F[i * 13] = 1;
  for (int i = 0; i < 3; i++) {
    F[i * 12 + 6 + i] = (qmb_real)dt;
    for (int j = 0; j < 3; j++) {
      F[(3 + i) * 12 + 3 + j] = Rw[i * 3 + j];
      F[(3 + i) * 12 + 9 + j] = (qmb_real)dt * Jl[i * 3 + j];
    }
  }
  qmb_la_mul(FN, F, N0, 12, 12, 12);
  qmb_la_mul_bt(ref, FN, F, 12, 12, 12);
  qmb_add_input_noise(&m.body[1], NULL, 0, (qmb_real)dt, ref, 12);
  for (int i = 0; i < 12; i++) {
    for (int j = 0; j < 12; j++) {
      const double a = d.N[1][i * 12 + j], b = ref[i * 12 + j];
      const double sc = sqrt(ref[i * 13] * ref[j * 13]);
      ck_assert_msg(fabs(a - b) < TOL(1e-12, 1e-5) * sc, "N'[%d][%d] %g vs %g", i, j, a, b);
    }
  }
  qmb_real L[144];
  qmb_la_copy(L, d.N[1], 144);
  ck_assert_int_eq(qmb_la_chol(L, 12, 12, NULL), 0);
}
END_TEST

/* a refused prediction leaves the body as it was and says so */
START_TEST(test_predict_refuses_broken_covariance) {
  rng_t r = {5};
  qmb_model m;
  two_bodies_reset(&m, &r);
  qmb_state keep = d.x[1];
  d.N[1][3 * 13] = -1; /* a rotation variance < 0: no factor */
  ck_assert_int_eq(qmb_ukf_predict(&m, &d, 1, (qmb_real)0.005, NULL, NULL), QMB_WARN_NUMERIC);
  ck_assert(d.body_faults[1] & QMB_FAULT_PREDICT);
  ck_assert(memcmp(&keep, &d.x[1], sizeof keep) == 0);
  /* qmb_step resets only that body's own covariance and goes on */
  qmb_input in;
  qmb_input_clear(&in, (qmb_real)0.005);
  d.N[1][3 * 13] = -1;
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_WARN_NUMERIC);
  ck_assert(d.N[1][3 * 13] > 0);
  ck_assert(d.count.numeric_faults == 1);
}
END_TEST

/* a state is finite when every component of p, q, v and w is */
START_TEST(test_state_finite) {
  rng_t r = {7};
  qmb_model m;
  two_bodies_reset(&m, &r);
  const qmb_state x = d.x[1];
  ck_assert(qmb_state_finite(&x));
  for (int k = 0; k < 13; k++) {
    qmb_state y = x;
    qmb_real *c = k < 3 ? &y.p[k] : k < 7 ? &y.q[k - 3] : k < 10 ? &y.v[k - 7] : &y.w[k - 10];
    *c = (qmb_real)(k & 1 ? NAN : INFINITY);
    ck_assert_msg(!qmb_state_finite(&y), "component %d", k);
  }
}
END_TEST

/* a prediction that ends off the finite numbers is refused and leaves the
 * body as it was: from an infinite velocity (0), from a process noise whose
 * variance overflows (1) */
START_TEST(test_predict_refuses_overflow) {
  rng_t r = {9};
  qmb_model m;
  two_bodies_reset(&m, &r);
  if (_i == 0)
    d.x[1].v[0] = (qmb_real)INFINITY;
  else
    m.body[1].acc_std = (qmb_real)TOL(1e200, 1e30);
  const qmb_state keep = d.x[1];
  qmb_real N0[144];
  qmb_la_copy(N0, d.N[1], 144);
  d.body_faults[1] = 0;
  ck_assert_int_eq(qmb_ukf_predict(&m, &d, 1, (qmb_real)0.005, NULL, NULL), QMB_WARN_NUMERIC);
  ck_assert(d.body_faults[1] & QMB_FAULT_PREDICT);
  ck_assert(memcmp(&keep, &d.x[1], sizeof keep) == 0);
  ck_assert(memcmp(N0, d.N[1], sizeof N0) == 0);
}
END_TEST

/* an updated own covariance: variances below opt.var_min (or NaN) are
 * raised to it (0), one above the position ceiling is scaled down to it
 * with its correlations kept, flagged QMB_FAULT_COV_CLAMP (1), a matrix
 * that is not positive definite is refused with QMB_FAULT_UPDATE and the
 * body keeps its covariance (2) */
START_TEST(test_accept_cov) {
  rng_t r = {13};
  qmb_model m;
  two_bodies_reset(&m, &r);
  qmb_real Nn[144], ref[144], N0[144];
  rng_spd(&r, Nn, 12, 0.1, 1e-3);
  qmb_la_copy(N0, d.N[1], 144);
  d.body_faults[1] = 0;
  if (_i == 0) {
    for (int i = 0; i < 12; i++) Nn[i * 12 + 4] = Nn[4 * 12 + i] = 0;
    Nn[7 * 13] = (qmb_real)NAN;
    for (int i = 0; i < 12; i++) Nn[i * 12 + 7] = Nn[7 * 12 + i] = 0;
    qmb_la_copy(ref, Nn, 144);
    ref[4 * 13] = ref[7 * 13] = m.opt.var_min;
    ck_assert_int_eq(qmb_accept_cov(&m, &d, 1, Nn), 1);
    ck_assert(memcmp(d.N[1], ref, sizeof ref) == 0);
    ck_assert(!(d.body_faults[1] & QMB_FAULT_COV_CLAMP));
  } else if (_i == 1) {
    qmb_la_copy(ref, Nn, 144);
    for (int i = 0; i < 12; i++) Nn[i * 12 + 1] *= 10, Nn[12 + i] *= 10;
    ck_assert(Nn[13] > 4 * m.opt.var_max_pos);
    const double f = sqrt((double)m.opt.var_max_pos / (double)Nn[13]);
    ck_assert_int_eq(qmb_accept_cov(&m, &d, 1, Nn), 1);
    ck_assert(d.body_faults[1] & QMB_FAULT_COV_CLAMP);
    ck_assert(fabs(d.N[1][13] - m.opt.var_max_pos) < TOL(1e-12, 1e-6));
    for (int i = 0; i < 12; i++) {
      if (i == 1) continue;
      const double want = 10 * f * ref[i * 12 + 1];
      ck_assert(fabs(d.N[1][i * 12 + 1] - want) < TOL(1e-12, 1e-6) * (1 + fabs(want)));
      ck_assert(d.N[1][12 + i] == d.N[1][i * 12 + 1]);
    }
  } else {
    Nn[0 * 12 + 2] = Nn[2 * 12 + 0] = 2 * sqrt((double)Nn[0] * (double)Nn[2 * 13]);
    ck_assert_int_eq(qmb_accept_cov(&m, &d, 1, Nn), 0);
    ck_assert(d.body_faults[1] & QMB_FAULT_UPDATE);
    ck_assert(memcmp(d.N[1], N0, sizeof N0) == 0);
  }
}
END_TEST

/* an update of the pose's information, Nn = N - N6 M N6^T: its leading
 * 6 x 6 block decides (qmb_accept_cov_pose). M = L^-T D L^-1 with N66 =
 * L L^T gives Nn66 = L (I - D) L^T, so Nn is positive definite iff every
 * entry of D is below 1: 0.98 is accepted (0), 1.02 refused with
 * QMB_FAULT_UPDATE and the old covariance kept (1), both as qmb_accept_cov
 * decides on the same matrix and with its result; a NaN among the
 * velocities is refused (2); no information changes nothing (3) */
START_TEST(test_accept_cov_pose) {
  rng_t r = {29};
  qmb_model m;
  two_bodies_reset(&m, &r);
  qmb_real N[144], L[36], Nn[144], Nf[144], N0[144];
  rng_spd(&r, N, 12, 0.1, 1e-3);
  qmb_la_copy(d.N[1], N, 144);
  qmb_la_copy(N0, N, 144);
  for (int i = 0; i < 6; i++) {
    for (int j = 0; j < 6; j++) L[i * 6 + j] = N[i * 12 + j];
  }
  ck_assert_int_eq(qmb_la_chol(L, 6, 6, NULL), 0);
  /* Li = L^-1 (column by column), M = Li^T D Li */
  double Li[36], M[36];
  for (int c = 0; c < 6; c++) {
    qmb_real e[6] = {0};
    e[c] = 1;
    qmb_la_fwd_subst(L, 6, 6, e, 0);
    for (int i = 0; i < 6; i++) Li[i * 6 + c] = e[i];
  }
  const double dmax = _i == 1 ? 1.02 : 0.98;
  const double D[6] = {0.3, -2,  0.5, 0.1,
                       0,   dmax}; /* dmax last: every smaller leading block is positive definite */
  for (int i = 0; i < 6; i++) {
    for (int j = 0; j < 6; j++) {
      double t = 0;
      for (int k = 0; k < 6; k++) t += Li[k * 6 + i] * D[k] * Li[k * 6 + j];
      M[i * 6 + j] = _i == 3 ? 0 : t;
    }
  }
  for (int i = 0; i < 12; i++) {
    for (int j = 0; j < 12; j++) {
      double t = 0;
      for (int p = 0; p < 6; p++) {
        for (int q = 0; q < 6; q++) t += (double)N[i * 12 + p] * M[p * 6 + q] * N[j * 12 + q];
      }
      Nn[i * 12 + j] = (qmb_real)(N[i * 12 + j] - t);
    }
  }
  if (_i == 2) Nn[8 * 12 + 10] = (qmb_real)NAN;
  /* the whole matrix's check, for comparison */
  qmb_la_copy(Nf, Nn, 144);
  const int full = qmb_accept_cov(&m, &d, 1, Nf);
  qmb_real Nfull[144];
  qmb_la_copy(Nfull, d.N[1], 144);
  qmb_la_copy(d.N[1], N0, 144);
  d.body_faults[1] = 0;
  const int got = qmb_accept_cov_pose(&m, &d, 1, Nn);
  ck_assert_int_eq(got, _i == 0 || _i == 3);
  ck_assert_int_eq(got, full);
  ck_assert(memcmp(d.N[1], Nfull, sizeof Nfull) == 0);
  if (got) {
    ck_assert(!(d.body_faults[1] & QMB_FAULT_UPDATE));
  } else {
    ck_assert(d.body_faults[1] & QMB_FAULT_UPDATE);
    ck_assert(memcmp(d.N[1], N0, sizeof N0) == 0);
  }
  if (_i == 3) ck_assert(memcmp(d.N[1], N, sizeof N) == 0);
}
END_TEST

int main(void) {
  const check_test tests[] = {{test_partitioned_matches_full, 8},
                              {test_first_order_matches_ukf, 2},
                              {test_first_order_fast_turn, 2},
                              {test_predict_refuses_broken_covariance, 1},
                              {test_state_finite, 1},
                              {test_predict_refuses_overflow, 2},
                              {test_accept_cov, 3},
                              {test_accept_cov_pose, 4}};
  return CHECK_RUN_TABLE("ukf", "core", 0, tests);
}
