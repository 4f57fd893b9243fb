/* qmb_common_kf.c - the common mode's Kalman filter (qmb_common.c has the
 * state, its layout and its life cycle): the root's prediction, a
 * partitioned quaternion UKF with the accelerometer as its input, and the
 * Kalman updates of a body's measurement on the common mode and that body's
 * own part. */
#include "qmb_internal.h"
#include "qmb_la.h"
#include "qmb_quat.h"

#define NX QMB_NX
#define NC QMB_NC

/* --- the root's prediction ---------------------------------------------------
 *
 * Eq. 2 for the root, the accelerometer as its force input,
 *   a = R(q) R_m (acc - b_a) + g - w x (w x R(q) r_imu),
 * on the common-mode state s = (z, r): z = (dtheta, domega) of the root, r =
 * everything else (dp, dv, the biases, the anchors). z' = g(z) is nonlinear
 * (the unscented transform: 12 + 1 sigma points of 6-D); r moves linearly,
 *   r' = F r + B a(z),  F: p += dt v - dt^2/2 C b_a, v -= dt C b_a (C = R R_m),
 *   B = [dt^2/2 I; dt I] on (p, v),
 * and every covariance with r follows from the regression of r on z, exact
 * for Gaussian states: Cov(r, f(z)) = P_rz P_zz^-1 Cov(z, f(z)). */
static const int ZI[6] = {3, 4, 5, 9, 10, 11};

static int is_z(int i) { return (i >= 3 && i < 6) || (i >= 9 && i < 12); }

/* rows (or columns, stride) of M indexed in the common-mode layout: apply
 * F in place; C = R R_m (3x3) */
static void apply_F(qmb_real *M, int stride, int step, int n, qmb_real dt, const qmb_real C[9],
                    int has_acc) {
  const qmb_real h2 = QMB_R(0.5) * dt * dt;
  /* M[i] is the row (column) i: element (i, j) at M[i * stride + j * step] */
  for (int j = 0; j < n; j++) {
    qmb_real ba[3] = {0, 0, 0};
    if (has_acc) {
      for (int a = 0; a < 3; a++) ba[a] = M[(QMB_CM_BA + a) * stride + j * step];
    }
    for (int i = 0; i < 3; i++) {
      qmb_real cb = C[i * 3] * ba[0] + C[i * 3 + 1] * ba[1] + C[i * 3 + 2] * ba[2];
      qmb_real *p = &M[i * stride + j * step], *v = &M[(6 + i) * stride + j * step];
      *p += dt * *v - h2 * cb;
      *v -= dt * cb;
    }
  }
}

/* the accelerometer in the root's axes, bias corrected, its lever arm from
 * the root's CoM, and the rotation C of the IMU's axes to the world's (all
 * zero without an accelerometer sample) */
static void cm_input(const qmb_model *m, const qmb_data *d, const qmb_imu *imu, const qmb_real *acc,
                     qmb_real acc_b[3], qmb_real r_imu[3], qmb_real C[9]) {
  for (int i = 0; i < 3; i++) acc_b[i] = r_imu[i] = 0;
  qmb_la_zero(C, 9);
  if (!acc) return;
  qmb_real ac[3];
  for (int i = 0; i < 3; i++) ac[i] = acc[i] - d->acc_bias[i];
  qmb_quat_rotate(acc_b, imu->quat, ac);
  for (int i = 0; i < 3; i++) r_imu[i] = imu->pos[i] - m->body[0].ipos[i];
  qmb_real qc[4];
  qmb_quat_mul(qc, d->x[0].q, imu->quat);
  qmb_quat_to_mat(C, qc);
}

/* Pn = the propagated common-mode covariance before the process noise:
 * F P F^T, the z block from the points (S), the cross terms through the
 * gain, and with an accelerometer the input's terms
 * F Cov(r, a) B^T + B Cov(a, r) F^T + B Saa B^T */
static void cm_propagate_cov(qmb_data *d, const qmb_real K[6][9], const qmb_real S[81], int nf,
                             qmb_real dt, const qmb_real C[9], int has_acc) {
  const qmb_real *P = d->Pc;
  qmb_real *Pn = d->scratch.cm.Pn;
  const qmb_real h2 = QMB_R(0.5) * dt * dt;
  /* W = P[:, z] K (the z rows are overwritten below): Cov(s, z') in
   * columns 0..5 (before F), Cov(s, a) in 6..8; the rows of the states not
   * in use are zero */
  static const int nz = 6;
  qmb_real(*WK)[9] = d->scratch.cm.WK;
  int act[NC];
  const int na = qmb_cm_active(d, act);
  qmb_la_zero(&WK[0][0], NC * 9);
  for (int ia = 0; ia < na; ia++) {
    const int i = act[ia];
    for (int j = 0; j < nf; j++) {
      qmb_real t = 0;
      for (int k = 0; k < nz; k++) t += P[i * NC + ZI[k]] * K[k][j];
      WK[i][j] = t;
    }
  }
  apply_F(&WK[0][0], 9, 1, nf, dt, C, has_acc);
  /* F P F^T on the r block (rows then columns; F keeps a zero column or
   * row zero) */
  qmb_la_copy(Pn, P, NC * NC);
  for (int ia = 0; ia < na; ia++) apply_F(Pn + act[ia], NC, 1, 1, dt, C, has_acc);
  for (int ia = 0; ia < na; ia++) apply_F(Pn + act[ia] * NC, 1, NC, 1, dt, C, has_acc);
  /* the z columns (and rows), then the r r terms of the input, non-zero
   * where B is on the row or the column (p and v of the root) */
  for (int i = 0; i < NC; i++) {
    const qmb_real Bi = (i < 3) ? h2 : (i >= 6 && i < 9) ? dt : 0;
    if (is_z(i)) {
      const int iz = (i < 6) ? i - 3 : i - 6; /* z index 0..5 */
      for (int jz = 0; jz < 6; jz++) Pn[i * NC + ZI[jz]] = S[iz * 9 + jz];
      continue;
    }
    for (int jz = 0; jz < 6; jz++) {
      qmb_real t = WK[i][jz];
      if (has_acc && Bi != 0) t += Bi * S[(6 + i % 3) * 9 + jz];
      Pn[i * NC + ZI[jz]] = t;
      Pn[ZI[jz] * NC + i] = t;
    }
    if (!has_acc) continue;
    for (int j = 0; j < NC; j++) {
      const qmb_real Bj = (j < 3) ? h2 : (j >= 6 && j < 9) ? dt : 0;
      if (is_z(j) || (Bi == 0 && Bj == 0)) continue;
      qmb_real t = 0;
      if (Bj != 0) t += WK[i][6 + j % 3] * Bj;
      if (Bi != 0) t += Bi * WK[j][6 + i % 3];
      if (Bi != 0 && Bj != 0) t += Bi * Bj * S[(6 + i % 3) * 9 + 6 + j % 3];
      Pn[i * NC + j] += t;
    }
  }
}

/* process noise on Pn: the inputs' noise on the root (the accelerometer's,
 * or without one the body's acceleration spread), the bias and slip random
 * walks */
static void cm_process_noise(const qmb_model *m, qmb_data *d, const qmb_imu *imu, int has_acc,
                             qmb_real dt) {
  qmb_real *Pn = d->scratch.cm.Pn;
  const qmb_body *bd = &m->body[0];
  const qmb_options *o = &m->opt;
  qmb_add_input_noise(bd, imu, has_acc, dt, Pn, NC);
  const qmb_imu *ri = qmb_root_imu(m);
  if (ri) {
    for (int i = 0; i < 3; i++) {
      if (ri->gyro_axes & (1u << i)) {
        Pn[(QMB_CM_BG + i) * NC + QMB_CM_BG + i] += o->gyro_bias_walk * o->gyro_bias_walk * dt;
      }
      if (ri->has_acc) {
        Pn[(QMB_CM_BA + i) * NC + QMB_CM_BA + i] += o->acc_bias_walk * o->acc_bias_walk * dt;
      }
    }
  }
  for (int c = 0; c < m->ncontact; c++) {
    if (!d->contact_active[c]) continue;
    const int a0 = QMB_CM_ANCHOR(c);
    const qmb_real sp[6] = {o->slip_pos,  o->slip_pos,  o->slip_z,
                            o->slip_tilt, o->slip_tilt, o->slip_yaw};
    for (int i = 0; i < 6; i++) {
      /* without support (fallen, qmb_step.c) a foot's touch anchors
       * little: it may roll about its sole's edge */
      const qmb_real v = d->no_support ? (i < 3 ? o->no_support_vel : 1) : sp[i];
      Pn[(a0 + i) * NC + a0 + i] += v * v * dt;
    }
  }
}

qmb_status qmb_cm_predict(const qmb_model *m, qmb_data *d, qmb_real dt, const qmb_imu *imu,
                          const qmb_real *acc) {
  qmb_real *P = d->Pc, *Pn = d->scratch.cm.Pn;
  const qmb_state *x = &d->x[0];
  const qmb_options *o = &m->opt;
  const qmb_real lam = (qmb_real)6 + o->ukf_kappa;
  const qmb_real w0 = o->ukf_kappa / lam, wi = QMB_R(0.5) / lam;
  qmb_real Lz[36];
  for (int i = 0; i < 6; i++) {
    for (int j = 0; j < 6; j++) Lz[i * 6 + j] = lam * P[ZI[i] * NC + ZI[j]];
  }
  if (qmb_la_chol(Lz, 6, 6, NULL) != 0) {
    d->body_faults[0] |= QMB_FAULT_PREDICT;
    return QMB_WARN_NUMERIC;
  }
  qmb_real acc_b[3], r_imu[3], C[9];
  cm_input(m, d, imu, acc, acc_b, r_imu, C);
  /* sigma points: input at the start of the step, rotation relative to the
   * propagated centre */
  qmb_real q0[4], dz[13][6], e[13][3], a[13][3], em[3], am[3];
  qmb_ukf_rot_points(m, x, Lz, dt, w0, wi, acc ? acc_b : NULL, r_imu, q0, dz, e, a, em, am);
  qmb_real S[81], K[6][9];
  const int nf = acc ? 9 : 6;
  qmb_ukf_point_stats(Lz, (const qmb_real(*)[6])dz, (const qmb_real(*)[3])e,
                      (const qmb_real(*)[3])a, em, am, acc != NULL, w0, wi, S, K);
  cm_propagate_cov(d, (const qmb_real(*)[9])K, S, nf, dt, C, acc != NULL);
  cm_process_noise(m, d, imu, acc != NULL, dt);
  /* the mean */
  qmb_state xn;
  qmb_ukf_mean(&xn, x, dt, q0, em, am);
  /* (the hygiene below mirrors Pn's upper triangle: the lower one does not count) */
  if (!qmb_state_finite(&xn) || !qmb_la_finite_upper(Pn, NC)) {
    d->body_faults[0] |= QMB_FAULT_PREDICT;
    return QMB_WARN_NUMERIC;
  }
  qmb_la_copy(P, Pn, NC * NC);
  /* (finite: checked above) */
  if (qmb_cm_hygiene(&m->opt, d->Pc, NC, qmb_cm_vel_mask()))
    d->body_faults[0] |= QMB_FAULT_COV_CLAMP;
  d->x[0] = xn;
  return QMB_OK;
}

/* --- Kalman update of a measurement of one body on the common mode -------- */

/* the terms of a Kalman update of nz <= 3 rows Hc on the common mode and H
 * on body fb's own part N (own): PHt = Pc Hc^T over the states in use (act,
 * na), NHt = N H^T, and the innovation covariance Sm = Hc PHt + H NHt + R
 * (stride 3) */
static void cm_innov_cov(const qmb_data *d, int fb, int own, int nz, const qmb_real Hc[][NC],
                         const qmb_real H[][NX], const qmb_real *rvar, const int *act, int na,
                         qmb_real PHt[NC][3], qmb_real NHt[NX][3], qmb_real Sm[9]) {
  for (int i = 0; i < NC; i++) {
    for (int r = 0; r < nz; r++) PHt[i][r] = 0;
  }
  /* the columns H touches (the gyro: the root's rotation, angular
   * velocity and bias) */
  int hc[NC], nh = 0;
  for (int k = 0; k < na; k++) {
    int any = 0;
    for (int r = 0; r < nz; r++) any |= Hc[r][act[k]] != 0;
    if (any) hc[nh++] = act[k];
  }
  for (int a = 0; a < na; a++) {
    const qmb_real *Pi = d->Pc + act[a] * NC;
    for (int r = 0; r < nz; r++) {
      qmb_real t = 0;
      for (int k = 0; k < nh; k++) t += Pi[hc[k]] * Hc[r][hc[k]];
      PHt[act[a]][r] = t;
    }
  }
  /* body b's own part (the root has none: N[0] = 0, its rows would all be
   * zero) */
  const qmb_real *N = d->N[fb];
  for (int i = 0; i < NX && own; i++) {
    for (int r = 0; r < nz; r++) {
      qmb_real t = 0;
      for (int k = 0; k < NX; k++) t += N[i * NX + k] * H[r][k];
      NHt[i][r] = t;
    }
  }
  for (int r = 0; r < nz; r++) {
    for (int s = 0; s < nz; s++) {
      qmb_real t = 0;
      for (int k = 0; k < nh; k++) t += Hc[r][hc[k]] * PHt[hc[k]][s];
      for (int k = 0; k < NX && own; k++) t += H[r][k] * NHt[k][s];
      Sm[r * 3 + s] = t;
    }
    Sm[r * 3 + r] += rvar[r];
  }
}

/* the updated covariances' upper triangles (the hygiene mirrors them), the
 * common mode's states in use only: Pn = Pc - Kc PHt^T, and with own
 * Nn = N - Kn NHt^T */
static void cm_downdate(qmb_data *d, int fb, int own, int nz, const int *act, int na,
                        const qmb_real Kc[NC][3], const qmb_real PHt[NC][3],
                        const qmb_real Kn[NX][3], const qmb_real NHt[NX][3]) {
  qmb_real *Pn = d->scratch.cm.Pn;
  qmb_la_copy(Pn, d->Pc, NC * NC);
  qmb_cm_keep keep;
  qmb_cm_keep_save(d, d->Pc, &keep);
  for (int a = 0; a < na; a++) {
    const int i = act[a];
    for (int b2 = a; b2 < na; b2++) {
      const int j = act[b2];
      qmb_real t = 0;
      for (int r = 0; r < nz; r++) t += Kc[i][r] * PHt[j][r];
      Pn[i * NC + j] -= t;
    }
  }
  qmb_cm_keep_restore(&keep, Pn);
  const qmb_real *N = d->N[fb];
  qmb_real *Nn = d->scratch.Pn;
  for (int i = 0; i < NX && own; i++) {
    for (int j = i; j < NX; j++) {
      qmb_real t = 0;
      for (int r = 0; r < nz; r++) t += Kn[i][r] * NHt[j][r];
      Nn[i * NX + j] = N[i * NX + j] - t;
    }
  }
}

/* the Kalman update of nz <= 3 measurement rows Hc on the common mode and,
 * if H != NULL, H on body b's own part (b > 0) */
static qmb_status cm_update_core(const qmb_model *m, qmb_data *d, int b, int nz,
                                 const qmb_real Hc[][NC], const qmb_real H[][NX],
                                 const qmb_real *nu, const qmb_real *rvar) {
  qmb_real PHt[NC][3], NHt[NX][3], Sm[9];
  const int own = H != NULL && b > 0;
  const int fb = b > 0 ? b : 0; /* where a failure is flagged */
  /* over the states in use (the others have zero rows and columns) */
  int act[NC];
  const int na = qmb_cm_active(d, act);
  cm_innov_cov(d, fb, own, nz, Hc, H, rvar, act, na, PHt, NHt, Sm);
  if (qmb_la_chol(Sm, nz, 3, NULL) != 0) {
    d->body_faults[fb] |= QMB_FAULT_UPDATE;
    return QMB_WARN_NUMERIC;
  }
  /* gains K = PHt S^-1 (row by row; the states not in use have zero rows),
   * displacements, covariances */
  qmb_real Kc[NC][3], Kn[NX][3], dc[NC], dn[NX];
  qmb_la_zero(dc, NC);
  for (int a = 0; a < na; a++) {
    const int i = act[a];
    for (int r = 0; r < nz; r++) Kc[i][r] = PHt[i][r];
    qmb_la_chol_solve(Sm, nz, 3, Kc[i]);
    for (int r = 0; r < nz; r++) dc[i] += Kc[i][r] * nu[r];
  }
  for (int i = 0; i < NX && own; i++) {
    for (int r = 0; r < nz; r++) Kn[i][r] = NHt[i][r];
    qmb_la_chol_solve(Sm, nz, 3, Kn[i]);
    dn[i] = 0;
    for (int r = 0; r < nz; r++) dn[i] += Kn[i][r] * nu[r];
  }
  cm_downdate(d, fb, own, nz, act, na, (const qmb_real(*)[3])Kc, (const qmb_real(*)[3])PHt,
              (const qmb_real(*)[3])Kn, (const qmb_real(*)[3])NHt);
  qmb_real *Pn = d->scratch.cm.Pn, *Nn = d->scratch.Pn;
  /* (Pn's lower triangle is the old one: the hygiene mirrors its upper) */
  if (!qmb_la_finite(dc, NC) || !qmb_la_finite_upper(Pn, NC) ||
      (own && (!qmb_la_finite(dn, NX) || !qmb_la_finite_upper(Nn, NX)))) {
    d->body_faults[fb] |= QMB_FAULT_UPDATE;
    return QMB_WARN_NUMERIC;
  }
  qmb_la_copy(d->Pc, Pn, NC * NC);
  if (qmb_cm_hygiene(&m->opt, d->Pc, NC, qmb_cm_vel_mask()))
    d->body_faults[0] |= QMB_FAULT_COV_CLAMP;
  if (own) {
    qmb_la_mirror(Nn, NX);
    qmb_la_copy(d->N[b], Nn, NX * NX);
    if (qmb_cov_hygiene(&m->opt, d->N[b])) d->body_faults[b] |= QMB_FAULT_COV_CLAMP;
    qmb_state_boxplus(&d->x[b], dn);
  }
  qmb_cm_apply(m, d, dc);
  return QMB_OK;
}

qmb_status qmb_cm_update(const qmb_model *m, qmb_data *d, int b, int nz, const qmb_real H[][NX],
                         const qmb_real Hbg[][3], const qmb_real *nu, const qmb_real *rvar) {
  qmb_real T[NX * NX], Hc[3][NC];
  qmb_cm_transport(d, b, T);
  for (int r = 0; r < nz; r++) {
    qmb_la_zero(Hc[r], NC);
    for (int j = 0; j < NX; j++) {
      qmb_real t = 0;
      for (int k = 0; k < NX; k++) t += H[r][k] * T[k * NX + j];
      Hc[r][j] = t;
    }
    if (Hbg) {
      for (int j = 0; j < 3; j++) Hc[r][QMB_CM_BG + j] = Hbg[r][j];
    }
  }
  return cm_update_core(m, d, b, nz, (const qmb_real(*)[NC])Hc, H, nu, rvar);
}

qmb_status qmb_cm_update_common(const qmb_model *m, qmb_data *d, int nz, const qmb_real Hc[][NC],
                                const qmb_real *nu, const qmb_real *rvar) {
  return cm_update_core(m, d, 0, nz, Hc, NULL, nu, rvar);
}
