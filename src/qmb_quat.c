/* qmb_quat.c - unit quaternions and SO(3) maps. */
#include "qmb_quat.h"
#include "qmb_la.h"

void qmb_quat_conj(qmb_real r[4], const qmb_real q[4]) {
  r[0] = q[0];
  r[1] = -q[1];
  r[2] = -q[2];
  r[3] = -q[3];
}

void qmb_quat_mul_conj(qmb_real r[4], const qmb_real a[4], const qmb_real b[4]) {
  qmb_real bc[4];
  qmb_quat_conj(bc, b);
  qmb_quat_mul(r, a, bc);
}

void qmb_quat_rotate_inv(qmb_real r[3], const qmb_real q[4], const qmb_real v[3]) {
  qmb_real c[4];
  qmb_quat_conj(c, q);
  qmb_quat_rotate(r, c, v);
}

void qmb_quat_to_mat(qmb_real R[9], const qmb_real q[4]) {
  qmb_real w = q[0], x = q[1], y = q[2], z = q[3];
  R[0] = 1 - 2 * (y * y + z * z);
  R[1] = 2 * (x * y - w * z);
  R[2] = 2 * (x * z + w * y);
  R[3] = 2 * (x * y + w * z);
  R[4] = 1 - 2 * (x * x + z * z);
  R[5] = 2 * (y * z - w * x);
  R[6] = 2 * (x * z - w * y);
  R[7] = 2 * (y * z + w * x);
  R[8] = 1 - 2 * (x * x + y * y);
}

void qmb_quat_exp(qmb_real q[4], const qmb_real w[3]) {
  qmb_real th2 = qmb_v3_dot(w, w);
  qmb_real c, s;
  if (th2 < QMB_R(2.5e-3)) {
    /* series to t^6 (the next terms are below 1e-17 for t < 0.05): the
     * propagation's dt * w is this small, and the x87 FSIN/FCOS cost ~150
     * cycles each on the Geode */
    c = 1 - th2 * (QMB_R(1) / 8 - th2 * (QMB_R(1) / 384 - th2 * (QMB_R(1) / 46080)));
    s = QMB_R(0.5) - th2 * (QMB_R(1) / 48 - th2 * (QMB_R(1) / 3840 - th2 * (QMB_R(1) / 645120)));
  } else {
    qmb_real th = QMB_SQRT(th2);
    c = QMB_COS(QMB_R(0.5) * th);
    s = QMB_SIN(QMB_R(0.5) * th) / th;
  }
  q[0] = c;
  q[1] = s * w[0];
  q[2] = s * w[1];
  q[3] = s * w[2];
}

void qmb_quat_log(qmb_real w[3], const qmb_real q[4]) {
  qmb_real qw = q[0], x = q[1], y = q[2], z = q[3];
  if (qw < 0) {
    qw = -qw;
    x = -x;
    y = -y;
    z = -z;
  }
  qmb_real sn2 = x * x + y * y + z * z;
  qmb_real k;
  if (sn2 < QMB_R(1e-12)) {
    /* theta = 2 atan(sn/qw) = 2 sn/qw (1 - sn^2/(3 qw^2)) */
    k = 2 / qw * (1 - sn2 / (3 * qw * qw));
  } else {
    qmb_real sn = QMB_SQRT(sn2);
    k = 2 * QMB_ATAN2(sn, qw) / sn;
  }
  w[0] = k * x;
  w[1] = k * y;
  w[2] = k * z;
}

int qmb_quat_normalize(qmb_real q[4]) {
  qmb_real n2 = q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3];
  if (!qmb_finite(n2) || n2 < QMB_R(1e-12)) return 0;
  qmb_real inv = QMB_R(1) / QMB_SQRT(n2);
  q[0] *= inv;
  q[1] *= inv;
  q[2] *= inv;
  q[3] *= inv;
  return 1;
}

void qmb_quat_boxplus_raw(qmb_real q[4], const qmb_real w[3]) {
  qmb_real e[4];
  qmb_quat_exp(e, w);
  qmb_quat_mul(q, e, q);
}

void qmb_quat_boxplus(qmb_real q[4], const qmb_real w[3]) {
  qmb_quat_boxplus_raw(q, w);
  qmb_quat_normalize(q);
}

void qmb_quat_axis_angle(qmb_real q[4], const qmb_real axis[3], qmb_real angle) {
  qmb_real s = QMB_SIN(QMB_R(0.5) * angle);
  q[0] = QMB_COS(QMB_R(0.5) * angle);
  q[1] = s * axis[0];
  q[2] = s * axis[1];
  q[3] = s * axis[2];
}

qmb_real qmb_quat_twist(const qmb_real q[4], const qmb_real axis[3]) {
  qmb_real p = q[1] * axis[0] + q[2] * axis[1] + q[3] * axis[2], w = q[0];
  /* q and -q are one rotation: with w >= 0, 2 atan2(p, w) is in [-pi, pi]
   * without a wrap (a comparison with a rounded pi is not reliable where
   * intermediates keep more precision, as x87 registers do: a half turn
   * came out as -pi on the Geode build) */
  if (w < 0) {
    w = -w;
    p = -p;
  }
  qmb_real a = 2 * QMB_ATAN2(p, w);
  /* -pi (w = 0, p < 0) is the half turn of the range (-pi, pi]: +pi */
  if (w == 0 && a < 0) a = -a;
  return a;
}

/* J = I + a [phi]x + b [phi]x^2, [phi]x^2 = phi phi^T - |phi|^2 I */
static void so3_series(qmb_real J[9], const qmb_real p[3], qmb_real a, qmb_real b) {
  qmb_real t2 = qmb_v3_dot(p, p);
  J[0] = 1 + b * (p[0] * p[0] - t2);
  J[1] = -a * p[2] + b * p[0] * p[1];
  J[2] = a * p[1] + b * p[0] * p[2];
  J[3] = a * p[2] + b * p[1] * p[0];
  J[4] = 1 + b * (p[1] * p[1] - t2);
  J[5] = -a * p[0] + b * p[1] * p[2];
  J[6] = -a * p[1] + b * p[2] * p[0];
  J[7] = a * p[0] + b * p[2] * p[1];
  J[8] = 1 + b * (p[2] * p[2] - t2);
}

void qmb_so3_jl(qmb_real J[9], const qmb_real phi[3]) {
  qmb_real t2 = qmb_v3_dot(phi, phi);
  qmb_real a, b;
  if (t2 < QMB_R(1e-6)) {
    a = QMB_R(0.5) - t2 / 24;
    b = QMB_R(1) / 6 - t2 / 120;
  } else {
    qmb_real t = QMB_SQRT(t2);
    a = (1 - QMB_COS(t)) / t2;
    b = (t - QMB_SIN(t)) / (t2 * t);
  }
  so3_series(J, phi, a, b);
}

void qmb_so3_jl_inv(qmb_real J[9], const qmb_real phi[3]) {
  qmb_real t2 = qmb_v3_dot(phi, phi);
  qmb_real b;
  if (t2 < QMB_R(1e-6)) {
    b = QMB_R(1) / 12 + t2 / 720;
  } else {
    qmb_real t = QMB_SQRT(t2);
    b = 1 / t2 - (1 + QMB_COS(t)) / (2 * t * QMB_SIN(t));
  }
  so3_series(J, phi, QMB_R(-0.5), b);
}
