/* qmb_quat.h - unit quaternions (w, x, y, z) and SO(3) maps (internal).
 * Convention: active rotations, q maps body-frame vectors to world;
 * perturbations are on the left (world frame): q = exp(dtheta) * q_hat. */
#ifndef QMB_QUAT_H
#define QMB_QUAT_H

#include "qmb/qmb_types.h"
#include "qmb_la.h"

/* (inline: called in every constraint and kinematics loop) */
static inline void qmb_quat_mul(qmb_real r[4], const qmb_real a[4], const qmb_real b[4]) {
  qmb_real w = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
  qmb_real x = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
  qmb_real y = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
  qmb_real z = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
  r[0] = w;
  r[1] = x;
  r[2] = y;
  r[3] = z;
}
/* r = a * conj(b) */
void qmb_quat_mul_conj(qmb_real r[4], const qmb_real a[4], const qmb_real b[4]);
void qmb_quat_conj(qmb_real r[4], const qmb_real q[4]);
/* r = R(q) v and r = R(q)^T v */
static inline void qmb_quat_rotate(qmb_real r[3], const qmb_real q[4], const qmb_real v[3]) {
  /* v + 2 w (u x v) + 2 u x (u x v), u = vector part */
  const qmb_real *u = q + 1;
  qmb_real t[3], s[3];
  qmb_v3_cross(t, u, v);
  t[0] *= 2;
  t[1] *= 2;
  t[2] *= 2;
  qmb_v3_cross(s, u, t);
  r[0] = v[0] + q[0] * t[0] + s[0];
  r[1] = v[1] + q[0] * t[1] + s[1];
  r[2] = v[2] + q[0] * t[2] + s[2];
}
void qmb_quat_rotate_inv(qmb_real r[3], const qmb_real q[4], const qmb_real v[3]);
void qmb_quat_to_mat(qmb_real R[9], const qmb_real q[4]);
/* rotation vector -> unit quaternion */
void qmb_quat_exp(qmb_real q[4], const qmb_real w[3]);
/* unit quaternion -> rotation vector of angle in [0, pi] */
void qmb_quat_log(qmb_real w[3], const qmb_real q[4]);
/* q = exp(w) * q (in place, renormalised) */
void qmb_quat_boxplus(qmb_real q[4], const qmb_real w[3]);
/* the same without renormalising (a product of unit quaternions is unit to
 * rounding; for short-lived sigma points) */
void qmb_quat_boxplus_raw(qmb_real q[4], const qmb_real w[3]);
/* rotation of angle about the unit axis */
void qmb_quat_axis_angle(qmb_real q[4], const qmb_real axis[3], qmb_real angle);
/* normalise; returns 0 if q is not finite or too short to normalise */
int qmb_quat_normalize(qmb_real q[4]);
/* angle of the twist of q about the unit axis, in (-pi, pi] */
qmb_real qmb_quat_twist(const qmb_real q[4], const qmb_real axis[3]);

/* left Jacobian of SO(3) and its inverse at the rotation vector phi */
void qmb_so3_jl(qmb_real J[9], const qmb_real phi[3]);
void qmb_so3_jl_inv(qmb_real J[9], const qmb_real phi[3]);

#endif /* QMB_QUAT_H */
