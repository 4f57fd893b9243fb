#include "sim_preview.h"
#include <math.h>
#include <string.h>

/* 4x4 helpers for the augmented system */
static void mat4_mul(double r[4][4], double a[4][4], double b[4][4]) {
  double t[4][4];
  for (int i = 0; i < 4; i++)
    for (int j = 0; j < 4; j++) {
      double s = 0;
      for (int k = 0; k < 4; k++) s += a[i][k] * b[k][j];
      t[i][j] = s;
    }
  memcpy(r, t, sizeof t);
}

static void mat4_transpose(double r[4][4], double a[4][4]) {
  for (int i = 0; i < 4; i++)
    for (int j = 0; j < 4; j++) r[i][j] = a[j][i];
}

/* the augmented system on (e, dx): At = [1 CA; 0 A], Bt = [CB; B] */
static void augmented(const double A[3][3], const double B[3], const double C[3], double At[4][4],
                      double Bt[4]) {
  memset(At, 0, 16 * sizeof At[0][0]);
  At[0][0] = 1;
  for (int j = 0; j < 3; j++) {
    double s = 0;
    for (int k = 0; k < 3; k++) s += C[k] * A[k][j];
    At[0][j + 1] = s;
  }
  for (int i = 0; i < 3; i++)
    for (int j = 0; j < 3; j++) At[i + 1][j + 1] = A[i][j];
  Bt[0] = C[0] * B[0] + C[1] * B[1] + C[2] * B[2];
  for (int i = 0; i < 3; i++) Bt[i + 1] = B[i];
}

/* the Riccati iteration P <- Q + At'P At - At'P Bt (r + Bt'P Bt)^-1 Bt'P At
 * from P = Q = diag(qe, 0, 0, 0); the iterations it took (200000: none
 * converged) */
static int riccati(double At[4][4], const double Bt[4], double qe, double r, double P[4][4]) {
  double Q[4][4] = {{0}}, AtT[4][4];
  Q[0][0] = qe;
  memcpy(P, Q, sizeof Q);
  mat4_transpose(AtT, At);
  int it;
  for (it = 0; it < 200000; it++) {
    double PA[4][4], APA[4][4], PB[4], BPB = 0, BPA[4];
    mat4_mul(PA, P, At);
    mat4_mul(APA, AtT, PA);
    for (int i = 0; i < 4; i++) {
      PB[i] = 0;
      for (int k = 0; k < 4; k++) PB[i] += P[i][k] * Bt[k];
    }
    for (int i = 0; i < 4; i++) BPB += Bt[i] * PB[i];
    for (int j = 0; j < 4; j++) {
      BPA[j] = 0;
      for (int k = 0; k < 4; k++) BPA[j] += Bt[k] * PA[k][j];
    }
    double s = r + BPB, diff = 0, norm = 0;
    for (int i = 0; i < 4; i++)
      for (int j = 0; j < 4; j++) {
        double v = Q[i][j] + APA[i][j] - BPA[i] * BPA[j] / s;
        diff = fmax(diff, fabs(v - P[i][j]));
        norm = fmax(norm, fabs(v));
        P[i][j] = v;
      }
    if (diff <= 1e-13 * norm) break;
  }
  return it;
}

/* preview gains: Ac = At - Bt K, X1 = -Ac' P I1, gd(1) = -gi,
 * gd(j) = (r + Bt'P Bt)^-1 Bt' X(j-1), X(j) = Ac' X(j-1); s = r + Bt'P Bt */
static void preview_gains(sim_preview *p, double At[4][4], const double Bt[4], const double K[4],
                          double P[4][4], double s) {
  double Ac[4][4], AcT[4][4], X[4], Xn[4];
  for (int i = 0; i < 4; i++)
    for (int j = 0; j < 4; j++) Ac[i][j] = At[i][j] - Bt[i] * K[j];
  mat4_transpose(AcT, Ac);
  for (int i = 0; i < 4; i++) {
    X[i] = 0;
    for (int k = 0; k < 4; k++) X[i] -= AcT[i][k] * P[k][0];
  }
  p->gd[0] = -p->gi;
  for (int j = 1; j < p->n; j++) {
    double v = 0;
    for (int k = 0; k < 4; k++) v += Bt[k] * X[k];
    p->gd[j] = v / s;
    for (int i = 0; i < 4; i++) {
      Xn[i] = 0;
      for (int k = 0; k < 4; k++) Xn[i] += AcT[i][k] * X[k];
    }
    memcpy(X, Xn, sizeof X);
  }
}

int sim_preview_init(sim_preview *p, double T, double zc, double g, int n, double qe, double r) {
  if (n < 1 || n > SIM_PREVIEW_MAX || T <= 0 || zc <= 0) return -1;
  memset(p, 0, sizeof *p);
  p->T = T;
  p->zc = zc;
  p->n = n;
  double A[3][3] = {{1, T, T * T / 2}, {0, 1, T}, {0, 0, 1}};
  double B[3] = {T * T * T / 6, T * T / 2, T};
  double C[3] = {1, 0, -zc / g};
  memcpy(p->A, A, sizeof A);
  memcpy(p->B, B, sizeof B);
  memcpy(p->C, C, sizeof C);
  double At[4][4], Bt[4], P[4][4];
  augmented((const double(*)[3])A, B, C, At, Bt);
  int it = riccati(At, Bt, qe, r, P);
  p->riccati_iter = it;
  if (it >= 200000) return -1;

  /* K = (r + Bt'P Bt)^-1 Bt'P At */
  double PB[4], BPB = 0, K[4];
  for (int i = 0; i < 4; i++) {
    PB[i] = 0;
    for (int k = 0; k < 4; k++) PB[i] += P[i][k] * Bt[k];
    BPB += Bt[i] * PB[i];
  }
  double s = r + BPB;
  for (int j = 0; j < 4; j++) {
    double v = 0;
    for (int k = 0; k < 4; k++) v += PB[k] * At[k][j];
    K[j] = v / s;
  }
  p->gi = K[0];
  for (int j = 0; j < 3; j++) p->gx[j] = K[j + 1];
  preview_gains(p, At, Bt, K, P, s);
  return 0;
}

double sim_preview_zmp(const sim_preview *p, const sim_cart *c) {
  return p->C[0] * c->x[0] + p->C[1] * c->x[1] + p->C[2] * c->x[2];
}

double sim_preview_step(const sim_preview *p, sim_cart *c, const double *pref) {
  double zmp = sim_preview_zmp(p, c);
  c->esum += zmp - pref[0];
  double u = -p->gi * c->esum;
  for (int j = 0; j < 3; j++) u -= p->gx[j] * c->x[j];
  for (int j = 1; j <= p->n; j++) u -= p->gd[j - 1] * pref[j];
  double xn[3];
  for (int i = 0; i < 3; i++) {
    xn[i] = p->B[i] * u;
    for (int k = 0; k < 3; k++) xn[i] += p->A[i][k] * c->x[k];
  }
  memcpy(c->x, xn, sizeof xn);
  return zmp;
}
