/* qmb_quat.h - unit quaternions (w, x, y, z) and SO(3) maps (internal).
 * Convention: active rotations, q maps body-frame vectors to world;
 * perturbations are on the left (world frame): q = exp(dtheta) * q_hat. */
#ifndef QMB_QUAT_H
#define QMB_QUAT_H

#include "qmb/qmb_types.h"

void qmb_quat_mul(qmb_real r[4], const qmb_real a[4], const qmb_real b[4]);
/* r = a * conj(b) */
void qmb_quat_mul_conj(qmb_real r[4], const qmb_real a[4], const qmb_real b[4]);
void qmb_quat_conj(qmb_real r[4], const qmb_real q[4]);
/* r = R(q) v and r = R(q)^T v */
void qmb_quat_rotate(qmb_real r[3], const qmb_real q[4], const qmb_real v[3]);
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
