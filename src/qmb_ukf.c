/* qmb_ukf.c - one quaternion unscented Kalman filter per rigid body.
 *
 * State (p, q, v, w) in world coordinates; the filter works on the 12-D
 * error state (dp, dtheta, dv, dw) with q = exp(dtheta) * q_hat. The process
 * model is the paper's eq. 2 with the input u = (f, tau):
 *  - a body carrying an accelerometer uses it as the force input,
 *    a = R(q) R_mount acc + g - w x (w x r_imu) (r_imu: sensor offset from the
 *    centre of mass; the unknown angular acceleration term is left to noise);
 *  - every other input is a zero-mean Gaussian (eq. 9-11) of std acc_std
 *    and angacc_std.
 * The input noise enters as additive process noise. Weights: symmetric set
 * with spread n + kappa; kappa = 0 gives the centre no weight, which keeps
 * every weight positive.
 *
 * Here: the prediction of every non-root body's mean and its own part N_b
 * of the covariance (the root's, with the common mode, is in
 * qmb_common.c), by the partitioned transform: sigma points on the
 * rotational half only, the linear half exact. */
#include "qmb_internal.h"
#include "qmb_la.h"
#include "qmb_quat.h"

#define NX QMB_NX

void qmb_sigma_column(const qmb_real *L, int n, int k, qmb_real *dz) {
  if (k == 0) {
    qmb_la_zero(dz, n);
    return;
  }
  const int col = (k - 1) % n;
  const qmb_real sg = k <= n ? QMB_R(1) : QMB_R(-1);
  for (int r = 0; r < n; r++) dz[r] = sg * L[r * n + col];
}

int qmb_cov_hygiene(const qmb_options *o, qmb_real P[NX * NX]) {
  static const unsigned char vel[NX] = {0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1};
  return qmb_cm_hygiene(o, P, NX, vel);
}

int qmb_state_finite(const qmb_state *x) {
  return qmb_la_finite(x->p, 3) && qmb_la_finite(x->q, 4) && qmb_la_finite(x->v, 3) &&
         qmb_la_finite(x->w, 3);
}

/* Nn if positive definite after the floors and the hygiene (which keep a
 * positive definite matrix so: a diagonal raised, rows and columns scaled) */
static int accept_checked(const qmb_model *m, qmb_data *d, int b, qmb_real *Nn, int pd) {
  for (int r = 0; r < NX; r++) {
    if (!(Nn[r * NX + r] > m->opt.var_min)) Nn[r * NX + r] = m->opt.var_min;
  }
  if (qmb_cov_hygiene(&m->opt, Nn)) d->body_faults[b] |= QMB_FAULT_COV_CLAMP;
  if (!pd) {
    qmb_real L[NX * NX];
    qmb_la_copy(L, Nn, NX * NX);
    /* (hygiene mirrored the upper triangle; a NaN or Inf in it fails the
     * factorisation) */
    if (qmb_la_chol(L, NX, NX, NULL) != 0) {
      d->body_faults[b] |= QMB_FAULT_UPDATE;
      return 0;
    }
  }
  qmb_la_copy(d->N[b], Nn, NX * NX);
  return 1;
}

int qmb_accept_cov(const qmb_model *m, qmb_data *d, int b, qmb_real *Nn) {
  return accept_checked(m, d, b, Nn, 0);
}

/* Nn = N - N E M E^T N (E: the first six columns of the identity; N = N_b
 * positive definite, M symmetric) is positive definite iff its leading
 * 6 x 6 block N66 - N66 M N66 is: Nn = N^1/2 (I - N^1/2 E M E^T N^1/2)
 * N^1/2, and the eigenvalues of N^1/2 E M E^T N^1/2 other than zero are
 * those of N66^1/2 M N66^1/2, so both factors in the middle are positive
 * definite together (the velocities' covariance given the pose is N's).
 * A 6 x 6 factorisation of the update as it came (its upper triangle, as
 * the hygiene's; every entry finite)
 * decides, then the floors and the hygiene; if it fails, the whole matrix
 * after them, as qmb_accept_cov (an eighth of its products when it holds:
 * 3 % of a nao step on the Geode estimate) */
int qmb_accept_cov_pose(const qmb_model *m, qmb_data *d, int b, qmb_real *Nn) {
  qmb_real L[6 * 6]; /* the pose block's lower triangle, from Nn's upper one */
  for (int i = 0; i < 6; i++) {
    for (int j = 0; j <= i; j++) L[i * 6 + j] = Nn[j * NX + i];
  }
  const int pd = qmb_la_finite_upper(Nn, NX) && qmb_la_chol(L, 6, 6, NULL) == 0;
  return accept_checked(m, d, b, Nn, pd);
}

/* accept a new state and own covariance for body b if both are sane */
static qmb_status commit(const qmb_model *m, qmb_data *d, int b, const qmb_state *x, qmb_real *Nn,
                         unsigned fault) {
  /* (the hygiene below mirrors the upper triangle: the lower one does not
   * count) */
  if (!qmb_state_finite(x) || !qmb_la_finite_upper(Nn, NX)) {
    d->body_faults[b] |= fault;
    return QMB_WARN_NUMERIC;
  }
  for (int i = 0; i < NX; i++) {
    if (!(Nn[i * NX + i] > 0)) {
      d->body_faults[b] |= fault;
      return QMB_WARN_NUMERIC;
    }
  }
  if (qmb_cov_hygiene(&m->opt, Nn)) d->body_faults[b] |= QMB_FAULT_COV_CLAMP;
  d->x[b] = *x;
  qmb_la_copy(d->N[b], Nn, NX * NX);
  return QMB_OK;
}

void qmb_add_input_noise(const qmb_body *bd, const qmb_imu *imu, int has_acc, qmb_real dt,
                         qmb_real *P, int n) {
  const qmb_real h2 = QMB_R(0.5) * dt * dt;
  qmb_real va = bd->acc_std * bd->acc_std;
  if (has_acc) va = imu->acc_noise * imu->acc_noise / dt;
  qmb_real vw = bd->angacc_std * bd->angacc_std;
  const qmb_real q11 = h2 * h2, q12 = h2 * dt, q22 = dt * dt;
  for (int i = 0; i < 3; i++) {
    P[i * n + i] += q11 * va;
    P[i * n + 6 + i] += q12 * va;
    P[(6 + i) * n + i] += q12 * va;
    P[(6 + i) * n + 6 + i] += q22 * va;
    P[(3 + i) * n + 3 + i] += q11 * vw;
    P[(3 + i) * n + 9 + i] += q12 * vw;
    P[(9 + i) * n + 3 + i] += q12 * vw;
    P[(9 + i) * n + 9 + i] += q22 * vw;
  }
}

void qmb_ukf_mean(qmb_state *xn, const qmb_state *x, qmb_real dt, const qmb_real q0[4],
                  const qmb_real em[3], const qmb_real am[3]) {
  const qmb_real h2 = QMB_R(0.5) * dt * dt;
  *xn = *x;
  for (int i = 0; i < 3; i++) {
    xn->p[i] += dt * x->v[i] + h2 * am[i];
    xn->v[i] += dt * am[i];
  }
  qmb_la_copy(xn->q, q0, 4);
  qmb_quat_boxplus(xn->q, em);
}

void qmb_acc_input(const qmb_model *m, const qmb_real q[4], const qmb_real w[3],
                   const qmb_real acc_b[3], const qmb_real r_imu[3], qmb_real a[3]) {
  qmb_real rw[3], wr[3], wwr[3];
  qmb_quat_rotate(a, q, acc_b);
  qmb_quat_rotate(rw, q, r_imu);
  qmb_v3_cross(wr, w, rw);
  qmb_v3_cross(wwr, w, wr);
  for (int i = 0; i < 3; i++) a[i] += m->gravity[i] - wwr[i];
}

/* Partitioned transform. With the error state split into y = (dp, dv) and
 * z = (dtheta, dw), eq. 2 reads
 *   y' = F y + B a(z),  z' = g(z),   F = [I dt I; 0 I], B = [dt^2/2 I; dt I],
 * where a(z) is the mean acceleration input: y never enters the nonlinear
 * part. The unscented transform is then needed on z alone (12 + 1 sigma
 * points of 6-D instead of 24 + 1 of 12-D), y' is propagated exactly, and
 * for Gaussian states every cross covariance with y follows from the linear
 * regression of y on z, Cov(y, f(z)) = Sigma_yz Sigma_zz^-1 Cov(z, f(z)),
 * since E[y | z] is linear in z. The tests compare it with the full 12-D
 * transform. */
static const int ZI[6] = {3, 4, 5, 9, 10, 11}; /* z = (dtheta, dw) */
static const int YI[6] = {0, 1, 2, 6, 7, 8};   /* y = (dp, dv) */

/* The 13 sigma points of the rotational error z = (dtheta, dw) (L: the
 * factor of lam * P_zz) propagated over dt: the input at the start of the
 * step (acc_b: the accelerometer in body axes, NULL: none; a[k], mean am),
 * the rotation relative to the propagated centre q0 (e[k], mean em). Shared
 * by the bodies' UKF and the root's (qmb_common.c). */
void qmb_ukf_rot_points(const qmb_model *m, const qmb_state *x, const qmb_real L[36], qmb_real dt,
                        qmb_real w0, qmb_real wi, const qmb_real *acc_b, const qmb_real r_imu[3],
                        qmb_real q0[4], qmb_real dz[13][6], qmb_real e[13][3], qmb_real a[13][3],
                        qmb_real em[3], qmb_real am[3]) {
  qmb_real dth[3];
  qmb_la_copy(q0, x->q, 4);
  for (int i = 0; i < 3; i++) dth[i] = dt * x->w[i];
  qmb_quat_boxplus_raw(q0, dth);
  qmb_la_zero(em, 3);
  qmb_la_zero(am, 3);
  for (int k = 0; k < 13; k++) {
    qmb_sigma_column(L, 6, k, dz[k]);
    qmb_real q[4], w[3];
    qmb_la_copy(q, x->q, 4);
    qmb_quat_boxplus_raw(q, dz[k]);
    for (int i = 0; i < 3; i++) w[i] = x->w[i] + dz[k][3 + i];
    qmb_real wt = (k == 0) ? w0 : wi;
    qmb_la_zero(a[k], 3);
    if (acc_b) {
      qmb_acc_input(m, q, w, acc_b, r_imu, a[k]);
      for (int i = 0; i < 3; i++) am[i] += wt * a[k][i];
    }
    qmb_la_zero(e[k], 3);
    if (k == 0) continue;
    qmb_real dq[4];
    for (int i = 0; i < 3; i++) dth[i] = dt * w[i];
    qmb_quat_boxplus_raw(q, dth);
    qmb_quat_mul_conj(dq, q, q0);
    qmb_quat_log(e[k], dq);
    for (int i = 0; i < 3; i++) em[i] += wi * e[k][i];
  }
}

void qmb_ukf_point_stats(const qmb_real Lz[36], const qmb_real dz[13][6], const qmb_real e[13][3],
                         const qmb_real a[13][3], const qmb_real em[3], const qmb_real am[3],
                         int has_acc, qmb_real w0, qmb_real wi, qmb_real S[81], qmb_real K[6][9]) {
  const int ns = 2 * 6 + 1;
  /* the deviations Z[k] = (z' (6), then the input a (3)) (w' = w: its
   * deviations are the points' own, mean 0) */
  qmb_real Z[13][9];
  for (int k = 0; k < ns; k++) {
    for (int i = 0; i < 3; i++) {
      Z[k][i] = e[k][i] - em[i];
      Z[k][3 + i] = dz[k][3 + i];
      Z[k][6 + i] = has_acc ? a[k][i] - am[i] : 0;
    }
  }
  const int nf = has_acc ? 9 : 6;
  /* covariances of (z', a) */
  for (int i = 0; i < nf; i++) {
    for (int j = i; j < nf; j++) {
      qmb_real t = 0;
      for (int k = 1; k < ns; k++) t += Z[k][i] * Z[k][j];
      S[i * 9 + j] = S[j * 9 + i] = wi * t + w0 * Z[0][i] * Z[0][j];
    }
  }
  /* K = Sigma_zz^-1 Cov(z, (z', a)). The points are z +- Lz e_c with
   * Lz Lz^T = lam Sigma_zz, so Cov(z, f) = wi Lz E with E[c] = f(+c) - f(-c),
   * and K = lam wi Lz^-T E = Lz^-T E / 2: one back substitution a column */
  for (int j = 0; j < nf; j++) {
    qmb_real col[6];
    for (int c = 0; c < 6; c++) col[c] = QMB_R(0.5) * (Z[1 + c][j] - Z[7 + c][j]);
    qmb_la_back_subst_env(Lz, 6, 6, NULL, NULL, col);
    for (int i = 0; i < 6; i++) K[i][j] = col[i];
  }
}

/* U = F Sigma_yz K: the propagated y's covariance with z' (cols 0..5) and
 * with a (cols 6..8), nf columns */
static void cross_cov(const qmb_real *P, const qmb_real K[6][9], int nf, qmb_real dt,
                      qmb_real U[6][9]) {
  /* U = Sigma_yz K: Cov(y, z') (cols 0..5) and Cov(y, a) (cols 6..8) */
  for (int i = 0; i < 6; i++) {
    for (int j = 0; j < nf; j++) {
      qmb_real t = 0;
      for (int k = 0; k < 6; k++) t += P[YI[i] * NX + ZI[k]] * K[k][j];
      U[i][j] = t;
    }
  }
  /* F U (rows p' = p + dt v) */
  for (int i = 0; i < 3; i++) {
    for (int j = 0; j < nf; j++) U[i][j] += dt * U[i + 3][j];
  }
}

/* the new covariance Pn from the old one P, U and S (without the process
 * noise) */
static void predicted_cov(const qmb_real *P, qmb_real U[6][9], const qmb_real S[81], int has_acc,
                          qmb_real dt, qmb_real *Pn) {
  const qmb_real h2 = QMB_R(0.5) * dt * dt;
  for (int i = 0; i < 6; i++) {
    const qmb_real Bi = i < 3 ? h2 : dt;
    for (int j = 0; j < 6; j++) {
      const qmb_real Bj = j < 3 ? h2 : dt;
      int yi = YI[i], yj = YI[j];
      /* y'y' = F Syy F^T (+ F Sya B^T + B Say F^T + B Saa B^T) */
      qmb_real v = P[yi * NX + yj];
      if (i < 3) v += dt * P[(yi + 6) * NX + yj];
      if (j < 3) v += dt * P[yi * NX + yj + 6];
      if (i < 3 && j < 3) v += dt * dt * P[(yi + 6) * NX + yj + 6];
      /* y'z' = F Syz' (+ B Saz') */
      qmb_real t = U[i][j];
      if (has_acc) {
        v += U[i][6 + j % 3] * Bj + Bi * U[j][6 + i % 3] + Bi * Bj * S[(6 + i % 3) * 9 + 6 + j % 3];
        t += Bi * S[(6 + i % 3) * 9 + j];
      }
      Pn[yi * NX + yj] = v;
      Pn[yi * NX + ZI[j]] = t;
      Pn[ZI[j] * NX + yi] = t;
      Pn[ZI[i] * NX + ZI[j]] = S[i * 9 + j];
    }
  }
}

qmb_status qmb_ukf_predict(const qmb_model *m, qmb_data *d, int b, qmb_real dt, const qmb_imu *imu,
                           const qmb_real *acc) {
  const qmb_body *bd = &m->body[b];
  const qmb_real *P = d->N[b];
  const qmb_state *x = &d->x[b];
  const qmb_real lam = (qmb_real)6 + m->opt.ukf_kappa;
  const qmb_real w0 = m->opt.ukf_kappa / lam, wi = QMB_R(0.5) / lam;
  qmb_real Lz[36];
  for (int i = 0; i < 6; i++) {
    for (int j = 0; j < 6; j++) Lz[i * 6 + j] = lam * P[ZI[i] * NX + ZI[j]];
  }
  if (qmb_la_chol(Lz, 6, 6, NULL) != 0) {
    d->body_faults[b] |= QMB_FAULT_PREDICT;
    return QMB_WARN_NUMERIC;
  }
  qmb_real acc_b[3] = {0, 0, 0}, r_imu[3] = {0, 0, 0};
  if (acc) {
    qmb_quat_rotate(acc_b, imu->quat, acc);
    for (int i = 0; i < 3; i++) r_imu[i] = imu->pos[i] - bd->ipos[i];
  }
  /* propagate the points: input at the start of the step, rotation relative
   * to the propagated centre */
  qmb_real q0[4], dz[13][6], e[13][3], a[13][3], em[3], am[3];
  qmb_ukf_rot_points(m, x, Lz, dt, w0, wi, acc ? acc_b : NULL, r_imu, q0, dz, e, a, em, am);
  qmb_real S[81], K[6][9], U[6][9];
  qmb_ukf_point_stats(Lz, (const qmb_real(*)[6])dz, (const qmb_real(*)[3])e,
                      (const qmb_real(*)[3])a, em, am, acc != NULL, w0, wi, S, K);
  cross_cov(P, (const qmb_real(*)[9])K, acc ? 9 : 6, dt, U);
  qmb_real *Pn = d->scratch.Pn;
  predicted_cov(P, U, S, acc != NULL, dt, Pn);
  qmb_add_input_noise(bd, imu, acc != NULL, dt, Pn, NX);
  qmb_state xn;
  qmb_ukf_mean(&xn, x, dt, q0, em, am);
  return commit(m, d, b, &xn, Pn, QMB_FAULT_PREDICT);
}

/* A body without sensors of its own has nothing nonlinear to transform:
 * with the zero-mean input its model is linear in the error state to first
 * order (p' = p + dt v, q' = exp(dt w) q, v and w constant):
 *   dtheta' = R(dt w) dtheta + dt Jl(dt w) dw,  dp' = dp + dt dv,
 * and N' = F N F^T + Q exactly as the unscented transform would give for a
 * covariance this small (test_ukf compares the two). */
qmb_status qmb_ekf_predict(const qmb_model *m, qmb_data *d, int b, qmb_real dt) {
  const qmb_body *bd = &m->body[b];
  const qmb_real *P = d->N[b];
  qmb_real *Pn = d->scratch.Pn;
  qmb_real Rw[9], Jw[9], qw[4], dth[3];
  for (int i = 0; i < 3; i++) dth[i] = dt * d->x[b].w[i];
  qmb_quat_exp(qw, dth);
  qmb_quat_to_mat(Rw, qw);
  qmb_so3_jl(Jw, dth);
  for (int i = 0; i < 9; i++) Jw[i] *= dt;
  /* T = F P (rows), then Pn = T F^T (columns) with the same F: it acts on
   * the p rows (+dt v) and the theta rows (R dtheta + dt Jl dw; F on one
   * side and dt I for dt Jl on the other is not a covariance: with dt |w|
   * of a radian it has negative variances) */
  qmb_real T[NX * NX];
  for (int c = 0; c < NX; c++) {
    for (int i = 0; i < 3; i++) {
      T[i * NX + c] = P[i * NX + c] + dt * P[(6 + i) * NX + c];
      T[(3 + i) * NX + c] = Rw[i * 3] * P[3 * NX + c] + Rw[i * 3 + 1] * P[4 * NX + c] +
                            Rw[i * 3 + 2] * P[5 * NX + c] + Jw[i * 3] * P[9 * NX + c] +
                            Jw[i * 3 + 1] * P[10 * NX + c] + Jw[i * 3 + 2] * P[11 * NX + c];
      T[(6 + i) * NX + c] = P[(6 + i) * NX + c];
      T[(9 + i) * NX + c] = P[(9 + i) * NX + c];
    }
  }
  /* (the upper triangle only: commit mirrors it) */
  for (int r = 0; r < NX; r++) {
    const qmb_real *t = T + r * NX;
    for (int i = 0; i < 3; i++) {
      if (i >= r) Pn[r * NX + i] = t[i] + dt * t[6 + i];
      if (3 + i < r) continue;
      Pn[r * NX + 3 + i] = Rw[i * 3] * t[3] + Rw[i * 3 + 1] * t[4] + Rw[i * 3 + 2] * t[5] +
                           Jw[i * 3] * t[9] + Jw[i * 3 + 1] * t[10] + Jw[i * 3 + 2] * t[11];
    }
    for (int i = 0; i < 3; i++) {
      if (6 + i >= r) Pn[r * NX + 6 + i] = t[6 + i];
      if (9 + i >= r) Pn[r * NX + 9 + i] = t[9 + i];
    }
  }
  qmb_add_input_noise(bd, NULL, 0, dt, Pn, NX);
  qmb_state xn = d->x[b];
  for (int i = 0; i < 3; i++) xn.p[i] += dt * xn.v[i];
  qmb_quat_boxplus(xn.q, dth);
  return commit(m, d, b, &xn, Pn, QMB_FAULT_PREDICT);
}
