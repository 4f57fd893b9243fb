/* ref_ukf.h - test-only reference filters: the unscented transform over a
 * body's whole 12-D error state (what the library's partitioned transform
 * must agree with), and an unscented gyro update. Plain and slow on
 * purpose; never part of libqmb. */
#ifndef QMB_REF_UKF_H
#define QMB_REF_UKF_H

#include "test_util.h"

#define REF_NS (2 * QMB_NX + 1)

/* sigma points of (x, P) with spread 12 + kappa: deviations dev[k] and
 * states sig[k] */
static inline int ref_sigma(const qmb_state *x, const qmb_real *P, double kappa,
                            qmb_real dev[REF_NS][QMB_NX], qmb_state sig[REF_NS]) {
  qmb_real L[QMB_NX * QMB_NX];
  const double lam = QMB_NX + kappa;
  for (int i = 0; i < QMB_NX * QMB_NX; i++) L[i] = (qmb_real)(lam * P[i]);
  if (qmb_la_chol(L, QMB_NX, QMB_NX, NULL) != 0) return 0;
  for (int k = 0; k < REF_NS; k++) {
    qmb_sigma_column(L, QMB_NX, k, dev[k]);
    tm_boxplus(&sig[k], x, dev[k]);
  }
  return 1;
}

static inline void ref_weights(double kappa, double *w0, double *wi) {
  const double lam = QMB_NX + kappa;
  *w0 = kappa / lam;
  *wi = 0.5 / lam;
}

/* the full 12-D unscented prediction of one body's (x, P) over dt (eq. 2),
 * with the accelerometer of imu (sensor axes) or the zero-mean input */
static inline int ref_predict(const qmb_model *m, const qmb_body *bd, qmb_state *x, qmb_real *P,
                              double dt, const qmb_imu *imu, const qmb_real *acc) {
  static qmb_real dev[REF_NS][QMB_NX];
  static qmb_state sig[REF_NS];
  double w0, wi;
  ref_weights((double)m->opt.ukf_kappa, &w0, &wi);
  if (!ref_sigma(x, P, (double)m->opt.ukf_kappa, dev, sig)) return 0;
  qmb_real acc_b[3] = {0, 0, 0}, r_imu[3] = {0, 0, 0};
  if (acc) {
    qmb_quat_rotate(acc_b, imu->quat, acc);
    for (int i = 0; i < 3; i++) r_imu[i] = imu->pos[i] - bd->ipos[i];
  }
  for (int k = 0; k < REF_NS; k++) {
    qmb_state *s = &sig[k];
    qmb_real a[3] = {0, 0, 0}, dth[3];
    if (acc) qmb_acc_input(m, s->q, s->w, acc_b, r_imu, a);
    for (int i = 0; i < 3; i++) {
      s->p[i] += (qmb_real)(dt * s->v[i] + 0.5 * dt * dt * a[i]);
      s->v[i] += (qmb_real)(dt * a[i]);
      dth[i] = (qmb_real)(dt * s->w[i]);
    }
    qmb_quat_boxplus_raw(s->q, dth);
  }
  /* mean: linear parts weighted, rotation as the mean error about the centre */
  qmb_state xn = sig[0];
  double e[REF_NS][3], em[3] = {0, 0, 0}, pm[3] = {0}, vm[3] = {0}, wm[3] = {0};
  for (int k = 0; k < REF_NS; k++) {
    double w = k == 0 ? w0 : wi;
    qmb_real dq[4], lg[3];
    qmb_quat_mul_conj(dq, sig[k].q, sig[0].q);
    qmb_quat_log(lg, dq);
    for (int i = 0; i < 3; i++) {
      e[k][i] = lg[i];
      em[i] += w * lg[i];
      pm[i] += w * sig[k].p[i];
      vm[i] += w * sig[k].v[i];
      wm[i] += w * sig[k].w[i];
    }
  }
  qmb_real emr[3];
  for (int i = 0; i < 3; i++) {
    xn.p[i] = (qmb_real)pm[i];
    xn.v[i] = (qmb_real)vm[i];
    xn.w[i] = (qmb_real)wm[i];
    emr[i] = (qmb_real)em[i];
  }
  qmb_quat_boxplus(xn.q, emr);
  for (int k = 0; k < REF_NS; k++) {
    for (int i = 0; i < 3; i++) {
      dev[k][i] = (qmb_real)(sig[k].p[i] - pm[i]);
      dev[k][3 + i] = (qmb_real)(e[k][i] - em[i]);
      dev[k][6 + i] = (qmb_real)(sig[k].v[i] - vm[i]);
      dev[k][9 + i] = (qmb_real)(sig[k].w[i] - wm[i]);
    }
  }
  for (int i = 0; i < QMB_NX; i++) {
    for (int j = 0; j < QMB_NX; j++) {
      double s = 0;
      for (int k = 0; k < REF_NS; k++) s += (k == 0 ? w0 : wi) * dev[k][i] * dev[k][j];
      P[i * QMB_NX + j] = (qmb_real)s;
    }
  }
  /* process noise of the inputs, as the library's */
  const double h2 = 0.5 * dt * dt;
  double va = (double)bd->acc_std * bd->acc_std, vw = (double)bd->angacc_std * bd->angacc_std;
  if (acc) va = (double)imu->acc_noise * imu->acc_noise / dt;
  for (int i = 0; i < 3; i++) {
    P[i * 12 + i] += (qmb_real)(h2 * h2 * va);
    P[i * 12 + 6 + i] += (qmb_real)(h2 * dt * va);
    P[(6 + i) * 12 + i] += (qmb_real)(h2 * dt * va);
    P[(6 + i) * 12 + 6 + i] += (qmb_real)(dt * dt * va);
    P[(3 + i) * 12 + 3 + i] += (qmb_real)(h2 * h2 * vw);
    P[(3 + i) * 12 + 9 + i] += (qmb_real)(h2 * dt * vw);
    P[(9 + i) * 12 + 3 + i] += (qmb_real)(h2 * dt * vw);
    P[(9 + i) * 12 + 9 + i] += (qmb_real)(dt * dt * vw);
  }
  *x = xn;
  return 1;
}

/* the unscented gyro update of a body's (x, P): z = axes of R_m^T R^T w
 * (+ bias, given), noise variance rvar per axis */
static inline int ref_gyro_update(const qmb_imu *imu, qmb_state *x, qmb_real *P, double kappa,
                                  const qmb_real *z, unsigned mask, const qmb_real bias[3],
                                  double rvar) {
  static qmb_real dev[REF_NS][QMB_NX];
  static qmb_state sig[REF_NS];
  double w0, wi;
  ref_weights(kappa, &w0, &wi);
  if (!ref_sigma(x, P, kappa, dev, sig)) return 0;
  double zs[REF_NS][3], zm[3] = {0, 0, 0};
  int nz = 0;
  for (int k = 0; k < REF_NS; k++) {
    qmb_real wb[3], ws[3];
    qmb_quat_rotate_inv(wb, sig[k].q, sig[k].w);
    qmb_quat_rotate_inv(ws, imu->quat, wb);
    nz = 0;
    for (int a = 0; a < 3; a++) {
      if (mask & (1u << a)) zs[k][nz++] = ws[a] + bias[a];
    }
    for (int i = 0; i < nz; i++) zm[i] += (k == 0 ? w0 : wi) * zs[k][i];
  }
  double S[9] = {0}, C[QMB_NX][3] = {{0}};
  for (int k = 0; k < REF_NS; k++) {
    double w = k == 0 ? w0 : wi;
    for (int i = 0; i < nz; i++) {
      for (int j = 0; j < nz; j++) S[i * 3 + j] += w * (zs[k][i] - zm[i]) * (zs[k][j] - zm[j]);
      for (int r = 0; r < QMB_NX; r++) C[r][i] += w * dev[k][r] * (zs[k][i] - zm[i]);
    }
  }
  for (int i = 0; i < nz; i++) S[i * 3 + i] += rvar;
  qmb_real Sl[9];
  for (int i = 0; i < 9; i++) Sl[i] = (qmb_real)S[i];
  if (qmb_la_chol(Sl, nz, 3, NULL) != 0) return 0;
  qmb_real K[QMB_NX][3], dx[QMB_NX];
  int n = 0;
  double nu[3];
  for (int a = 0; a < 3; a++) {
    if (mask & (1u << a)) {
      nu[n] = z[a] - zm[n];
      n++;
    }
  }
  for (int r = 0; r < QMB_NX; r++) {
    for (int j = 0; j < nz; j++) K[r][j] = (qmb_real)C[r][j];
    qmb_la_chol_solve(Sl, nz, 3, K[r]);
    double t = 0;
    for (int j = 0; j < nz; j++) t += K[r][j] * nu[j];
    dx[r] = (qmb_real)t;
  }
  for (int r = 0; r < QMB_NX; r++) {
    for (int c = 0; c < QMB_NX; c++) {
      double t = 0;
      for (int j = 0; j < nz; j++) t += K[r][j] * C[c][j];
      P[r * QMB_NX + c] -= (qmb_real)t;
    }
  }
  qmb_state xn;
  tm_boxplus(&xn, x, dx);
  *x = xn;
  return 1;
}

#endif /* QMB_REF_UKF_H */
