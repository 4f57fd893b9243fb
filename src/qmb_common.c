/* qmb_common.c - the common mode: the error that all bodies share.
 *
 * The joint constraints pin the bodies to each other through the encoders
 * every step, so what the bodies do NOT know is shared: where the whole
 * robot is, how it is turned, how it moves. qmb keeps that part once, as the
 * root body's error-state filter, augmented with the root IMU's biases and
 * the contact anchors (layout QMB_CM_* in qmb_data.h, covariance d->Pc), and
 * every body b keeps only its own part N_b (its error relative to the rigid
 * motion of the whole robot). The error of body b is
 *     e_b = T_b e_root + n_b,   Cov(e_b) = T_b Pc_rr T_b^T + N_b,
 * with T_b the rigid transport of the root's error to body b (a rotation of
 * the whole robot about the root moves b on a lever arm, and turns its
 * velocities). Joint constraints are blind to the common mode (a rigid
 * motion keeps them satisfied), so they act on the N_b alone; contacts,
 * gyros and position fixes inform the common mode - without the bodies
 * counting the same information once each.
 *
 * This file: the transport, body covariances, the anchors' life cycle and
 * the floor rule, applying a displacement, covariance hygiene;
 * qmb_common_kf.c: the root's prediction (a partitioned quaternion UKF) and
 * the Kalman updates of body measurements on the common mode. */
#include "qmb_internal.h"
#include "qmb_la.h"
#include "qmb_quat.h"

#define NX QMB_NX
#define NC QMB_NC

/* -[v]x as a 3x3 row-major matrix */
static void neg_skew(qmb_real S[9], const qmb_real v[3]) {
  qmb_v3_skew(S, v);
  for (int i = 0; i < 9; i++) S[i] = -S[i];
}

void qmb_cm_transport(const qmb_data *d, int b, qmb_real T[NX * NX]) {
  qmb_cm_transport_x(d->x, b, T);
}

void qmb_cm_transport_x(const qmb_state *x, int b, qmb_real T[NX * NX]) {
  qmb_la_zero(T, NX * NX);
  for (int i = 0; i < NX; i++) T[i * NX + i] = 1;
  if (b == 0) return;
  const qmb_state *xr = &x[0], *xb = &x[b];
  qmb_real r[3], dw[3], wr_r[3], u[3], S[9], Sr[9], Sw[9];
  for (int i = 0; i < 3; i++) {
    r[i] = xb->p[i] - xr->p[i];
    dw[i] = xb->w[i] - xr->w[i];
  }
  /* u: the velocity of b relative to the rigidly moving root frame */
  qmb_v3_cross(wr_r, xr->w, r);
  for (int i = 0; i < 3; i++) u[i] = xb->v[i] - xr->v[i] - wr_r[i];
  neg_skew(Sr, r);
  for (int i = 0; i < 3; i++) {
    for (int j = 0; j < 3; j++) {
      T[i * NX + 3 + j] = Sr[i * 3 + j];       /* dp_b / dtheta */
      T[(6 + i) * NX + 9 + j] = Sr[i * 3 + j]; /* dv_b / domega */
    }
  }
  /* dv_b / dtheta = -[w_r]x [r]x - [u]x; domega_b / dtheta = -[w_b - w_r]x */
  qmb_real Wr[9], R[9];
  qmb_v3_skew(Wr, xr->w);
  qmb_v3_skew(R, r);
  neg_skew(S, u);
  neg_skew(Sw, dw);
  for (int i = 0; i < 3; i++) {
    for (int j = 0; j < 3; j++) {
      qmb_real t = 0;
      for (int k = 0; k < 3; k++) t += Wr[i * 3 + k] * R[k * 3 + j];
      T[(6 + i) * NX + 3 + j] = S[i * 3 + j] - t;
      T[(9 + i) * NX + 3 + j] = Sw[i * 3 + j];
    }
  }
}

/* C (n x NX) = A (n x NX) T^T, both row-major with leading dimension NX */
static void mul_bt(qmb_real *C, const qmb_real *A, const qmb_real *T, int n) {
  for (int i = 0; i < n; i++) {
    for (int j = 0; j < NX; j++) {
      qmb_real s = 0;
      for (int k = 0; k < NX; k++) s += A[i * NX + k] * T[j * NX + k];
      C[i * NX + j] = s;
    }
  }
}

/* --- the frame drift ------------------------------------------------------ */
/* Leg odometry's systematic errors (link lengths off their tables, feet that
 * twist on the floor) move the whole estimate, the robot and its footholds
 * together, against the world. Such a move is a symmetry of everything qmb
 * measures (the constraints are relative, gravity is vertical, a level floor
 * is level everywhere), so no sensor sees it; the per-step noises of the
 * anchors cannot stand for it either, as the feet's zero-velocity rows take
 * them back step by step. It is kept as the covariance Z of
 *   z = (dx, dy, dpsi, eps, kappa):
 * the estimate's horizontal offset and heading error at the root, the
 * relative scale error of the distance walked (a constant, drift_scale_std)
 * and the heading's error per distance walked (a constant, drift_yaw_rate_std:
 * feet that twist on the floor the same way step after step), and of
 * (dz, gamma): the height offset and the height error per distance
 * walked (a constant, drift_grade_std: footholds that each sink or rise a
 * little against the last). Once the root has moved by u (horizontal) and
 * turned by dyaw since the last counted point, with
 *   ds = |u| + drift_turn |dyaw| >= drift_stride
 * (so that the torso's sway and the estimate's step-to-step noise do not add
 * up to distance walked; a turn on the spot counts as the feet's arc):
 *   dx += eps ux - dpsi uy,   dy += eps uy + dpsi ux,   dpsi += kappa ds + w,
 *   dz += gamma ds,   Var(w) = drift_yaw_walk^2 ds.
 * z enters no measurement, so its mean stays 0: as states it would change no
 * estimate, and it is kept apart and added to the reported covariances (as a
 * rigid error of the root: qmb_cm_marginal). Growth stops at Var(dx), Var(dy)
 * of (1 km)^2 or Var(dpsi) of pi^2. */
#define DRIFT_VAR_POS QMB_R(1e6)
#define DRIFT_VAR_YAW QMB_R(9.8696)
#define ND QMB_NDRIFT

static qmb_real heading(const qmb_real q[4]) {
  return QMB_ATAN2(2 * (q[0] * q[3] + q[1] * q[2]), 1 - 2 * (q[2] * q[2] + q[3] * q[3]));
}

void qmb_drift_restart(qmb_data *d, int forget) {
  d->drift_prev[0] = d->x[0].p[0];
  d->drift_prev[1] = d->x[0].p[1];
  d->drift_prev[2] = heading(d->x[0].q);
  if (!forget) return;
  for (int i = 0; i < 3; i++) {
    for (int j = 0; j < ND; j++) d->drift_P[i * ND + j] = d->drift_P[j * ND + i] = 0;
  }
  d->drift_Pz[0] = d->drift_Pz[1] = d->drift_Pz[2] = 0;
  d->drift_tilt = 0;
  qmb_la_zero(d->drift_W, 9);
  qmb_la_zero(d->drift_V, 9);
}

/* the root gyro's scale error s, which the filter does not estimate: the
 * angular velocity it measures is off by s w_a on its axis a, and the
 * estimate follows the gyro there (its error is 0.7x the raw gyro's on the
 * realistic walk). Reported as Var = s^2 w_a^2 on the gyro's axes, turned
 * to the world's: a consider term, like the drift and the tilt bias. And
 * the gyro lead's own noise: the reported angular velocity adds lead x the
 * gyro's rate of change, a difference of two noisy readings (Var = lead^2
 * gyro_rate_var) */
static void drift_gyro(const qmb_model *m, qmb_data *d) {
  qmb_la_zero(d->drift_W, 9);
  const qmb_imu *u = qmb_root_imu(m);
  const qmb_real s2 = m->opt.gyro_scale_std * m->opt.gyro_scale_std;
  const qmb_real l2 = d->gyro_lead * d->gyro_lead;
  if (!u || !(s2 > 0 || l2 > 0)) return;
  qmb_real q[4], M[9];
  qmb_quat_mul(q, d->x[0].q, u->quat);
  qmb_quat_to_mat(M, q); /* column a: the gyro's axis a in the world */
  const qmb_real *w = d->x[0].w;
  for (int a = 0; a < 3; a++) {
    if (!(u->gyro_axes & (1u << a))) continue;
    const qmb_real wa = M[a] * w[0] + M[3 + a] * w[1] + M[6 + a] * w[2];
    const qmb_real v = s2 * wa * wa + l2 * d->gyro_rate_var[a];
    for (int i = 0; i < 3; i++) {
      for (int j = 0; j < 3; j++) d->drift_W[i * 3 + j] += M[i * 3 + a] * v * M[j * 3 + a];
    }
  }
  if (!qmb_la_finite(d->drift_W, 9)) qmb_la_zero(d->drift_W, 9);
}

void qmb_drift_reset(const qmb_model *m, qmb_data *d) {
  qmb_la_zero(d->drift_P, ND * ND);
  d->drift_P[3 * ND + 3] = m->opt.drift_scale_std * m->opt.drift_scale_std;
  d->drift_P[4 * ND + 4] = m->opt.drift_yaw_rate_std * m->opt.drift_yaw_rate_std;
  qmb_la_zero(d->drift_Pz, 4);
  d->drift_Pz[3] = m->opt.drift_grade_std * m->opt.drift_grade_std;
  d->drift_tilt = m->opt.tilt_bias_std * m->opt.tilt_bias_std;
  qmb_drift_restart(d, 0); /* drift_W: 0, at rest and without a reading */
  /* a turn moves the feet on a circle of half the stance width */
  d->drift_turn = 0;
  if (m->ncontact >= 2) {
    qmb_real s[2][3], q[4];
    for (int c = 0; c < 2; c++) qmb_contact_sole(m, d, c, s[c], q);
    const qmb_real ux = s[1][0] - s[0][0], uy = s[1][1] - s[0][1];
    d->drift_turn = QMB_R(0.5) * QMB_SQRT(ux * ux + uy * uy);
  }
}

void qmb_drift_step(const qmb_model *m, qmb_data *d) {
  d->drift_tilt = m->opt.tilt_bias_std * m->opt.tilt_bias_std;
  drift_gyro(m, d);
  if (m->ncontact == 0) { /* no odometry */
    qmb_drift_restart(d, 0);
    return;
  }
  const qmb_real h = heading(d->x[0].q);
  const qmb_real ux = d->x[0].p[0] - d->drift_prev[0], uy = d->x[0].p[1] - d->drift_prev[1];
  qmb_real dyaw = h - d->drift_prev[2];
  if (dyaw > QMB_R(3.14159265358979)) dyaw -= QMB_R(6.28318530717959);
  if (dyaw < QMB_R(-3.14159265358979)) dyaw += QMB_R(6.28318530717959);
  const qmb_real ds = QMB_SQRT(ux * ux + uy * uy) + d->drift_turn * QMB_FABS(dyaw);
  if (ds < m->opt.drift_stride) return; /* not a stride yet */
  qmb_drift_restart(d, 0);
  if (!qmb_finite(ds)) return;
  /* Z = F Z F^T + Q, F = I + E; E's non-zeros: rows dx, dy, columns dpsi,
   * eps; row dpsi, column kappa */
  const qmb_real *Z = d->drift_P;
  const qmb_real E[3][ND] = {{0, 0, -uy, ux, 0}, {0, 0, ux, uy, 0}, {0, 0, 0, 0, ds}};
  qmb_real FZ[ND * ND], Zn[ND * ND];
  for (int i = 0; i < ND; i++) {
    for (int j = 0; j < ND; j++) {
      qmb_real t = Z[i * ND + j];
      if (i < 3)
        for (int k = 2; k < ND; k++) t += E[i][k] * Z[k * ND + j];
      FZ[i * ND + j] = t;
    }
  }
  for (int i = 0; i < ND; i++) {
    for (int j = 0; j < ND; j++) {
      qmb_real t = FZ[i * ND + j];
      if (j < 3)
        for (int k = 2; k < ND; k++) t += FZ[i * ND + k] * E[j][k];
      Zn[i * ND + j] = t;
    }
  }
  Zn[2 * ND + 2] += m->opt.drift_yaw_walk * m->opt.drift_yaw_walk * ds;
  qmb_la_symmetrize(Zn, ND);
  if (qmb_la_finite(Zn, ND * ND) && Zn[0] <= DRIFT_VAR_POS && Zn[ND + 1] <= DRIFT_VAR_POS &&
      Zn[2 * ND + 2] <= DRIFT_VAR_YAW)
    qmb_la_copy(d->drift_P, Zn, ND * ND);
  /* (dz, gamma): F = [1 ds; 0 1] */
  qmb_real *Pz = d->drift_Pz;
  const qmb_real z01 = Pz[1] + ds * Pz[3], z00 = Pz[0] + ds * (Pz[1] + z01);
  if (qmb_finite(z00) && z00 <= DRIFT_VAR_POS) {
    Pz[0] = z00;
    Pz[1] = Pz[2] = z01;
  }
}

/* Prr += G Z G^T: z's (dx, dy, dpsi) as an error of the root (position,
 * the world-frame rotation about the vertical, and what that rotation does
 * to the root's velocities), and dz; and the tilt bias: a rotation (a, b)
 * about the horizontal axes, Var(a) = Var(b) = opt.tilt_bias_std^2, from
 * what no sensor resolves: the IMU's mount against the body's axes, the
 * encoders' offsets. The accelerometer sees gravity through the mount, and
 * the kinematics from the flat foot through the offsets; they disagree by a
 * constant, and the fused tilt carries some of it (measured on the
 * realistic profile, seeds 1-3: a nearly constant error of 0.47 deg RMS in
 * roll and 0.37 in pitch, against a filter std of 0.22 and 0.32). It is
 * the robot's, not the walk's, so it does not grow. qmb_set_body with a
 * covariance forgets it until the next step (what is reported then is
 * what was set; from then on the filter pulls the tilt back to its
 * sensors', conservatively counted in full). */
static void drift_add(const qmb_data *d, qmb_real Prr[NX * NX]) {
  Prr[2 * NX + 2] += d->drift_Pz[0];
  for (int i = 0; i < 3; i++) {
    for (int j = 0; j < 3; j++) Prr[(9 + i) * NX + 9 + j] += d->drift_W[i * 3 + j];
    for (int j = 0; j < 3; j++) Prr[(6 + i) * NX + 6 + j] += d->drift_V[i * 3 + j];
  }
  const qmb_state *x = &d->x[0];
  qmb_real G[NX][5] = {{0}}, Z[5][5] = {{0}};
  for (int i = 0; i < 3; i++) {
    for (int j = 0; j < 3; j++) Z[i][j] = d->drift_P[i * ND + j];
  }
  Z[3][3] = Z[4][4] = d->drift_tilt;
  G[0][0] = G[1][1] = G[5][2] = G[3][3] = G[4][4] = 1;
  /* a world rotation e turns the velocities: dv = e x v, dw = e x w */
  for (int k = 0; k < 2; k++) {
    const qmb_real *u = k ? x->w : x->v;
    const int r = k ? 9 : 6;
    G[r + 0][2] = -u[1]; /* e_z x u */
    G[r + 1][2] = u[0];
    G[r + 1][3] = -u[2]; /* e_x x u */
    G[r + 2][3] = u[1];
    G[r + 0][4] = u[2]; /* e_y x u */
    G[r + 2][4] = -u[0];
  }
  qmb_real GZ[NX][5];
  for (int i = 0; i < NX; i++) {
    for (int j = 0; j < 5; j++) {
      qmb_real t = 0;
      for (int k = 0; k < 5; k++) t += G[i][k] * Z[k][j];
      GZ[i][j] = t;
    }
  }
  for (int i = 0; i < NX; i++) {
    for (int j = 0; j < NX; j++) {
      qmb_real t = 0;
      for (int k = 0; k < 5; k++) t += GZ[i][k] * G[j][k];
      Prr[i * NX + j] += t;
    }
  }
}

void qmb_cm_marginal(const qmb_data *d, int b, qmb_real P[NX * NX]) {
  qmb_real T[NX * NX], Prr[NX * NX], M[NX * NX];
  for (int i = 0; i < NX; i++) {
    for (int j = 0; j < NX; j++) Prr[i * NX + j] = d->Pc[i * NC + j];
  }
  drift_add(d, Prr);
  qmb_cm_transport(d, b, T);
  /* M = T Prr, P = M T^T + N_b */
  for (int i = 0; i < NX; i++) {
    for (int j = 0; j < NX; j++) {
      qmb_real s = 0;
      for (int k = 0; k < NX; k++) s += T[i * NX + k] * Prr[k * NX + j];
      M[i * NX + j] = s;
    }
  }
  mul_bt(P, M, T, NX);
  for (int i = 0; i < NX * NX; i++) P[i] += d->N[b][i];
  qmb_la_symmetrize(P, NX);
}

const qmb_imu *qmb_root_imu(const qmb_model *m) {
  for (int i = 0; i < m->nimu; i++) {
    if (m->imu[i].body == 0) return &m->imu[i];
  }
  return NULL;
}

void qmb_cm_init(const qmb_model *m, qmb_data *d) {
  const qmb_body *b = &m->body[0];
  const qmb_options *o = &m->opt;
  qmb_la_zero(d->Pc, NC * NC);
  for (int i = 0; i < 6; i++) d->Pc[i * NC + i] = b->pos_std0 * b->pos_std0;
  for (int i = 6; i < 12; i++) d->Pc[i * NC + i] = b->vel_std0 * b->vel_std0;
  const qmb_imu *u = qmb_root_imu(m);
  if (u) {
    for (int a = 0; a < 3; a++) {
      if (u->gyro_axes & (1u << a)) {
        d->Pc[(QMB_CM_BG + a) * NC + QMB_CM_BG + a] = o->gyro_bias_std0 * o->gyro_bias_std0;
      }
      if (u->has_acc) {
        d->Pc[(QMB_CM_BA + a) * NC + QMB_CM_BA + a] = o->acc_bias_std0 * o->acc_bias_std0;
      }
    }
  }
  qmb_la_zero(d->gyro_bias, 3);
  qmb_la_zero(d->acc_bias, 3);
}

/* zero the rows and columns of the common-mode states i0 .. i0+n-1 */
static void cm_clear(qmb_data *d, int i0, int n) {
  for (int i = i0; i < i0 + n; i++) {
    for (int j = 0; j < NC; j++) {
      d->Pc[i * NC + j] = 0;
      d->Pc[j * NC + i] = 0;
    }
  }
}

void qmb_cm_anchor_clear(qmb_data *d, int c) { cm_clear(d, QMB_CM_ANCHOR(c), 6); }

void qmb_cm_anchor_set(const qmb_model *m, qmb_data *d, int c, int placed, const qmb_real *pos,
                       const qmb_real *quat) {
  const qmb_contact *ct = &m->contact[c];
  const int f = ct->body, a0 = QMB_CM_ANCHOR(c);
  const qmb_options *o = &m->opt;
  if (pos && quat) {
    qmb_la_copy(d->anchor_pos[c], pos, 3);
    qmb_la_copy(d->anchor_quat[c], quat, 4);
  } else {
    qmb_contact_sole(m, d, c, d->anchor_pos[c], d->anchor_quat[c]);
  }
  cm_clear(d, a0, 6);
  /* the anchor's error = the sole's error = S_f (T_f e_root + n_f), with
   * S_f: sole position dp - [s]x dtheta, sole rotation dtheta */
  qmb_real s[3], sr[3], Ssr[9], Ss[9];
  for (int i = 0; i < 3; i++) {
    s[i] = d->anchor_pos[c][i] - d->x[f].p[i];
    sr[i] = d->anchor_pos[c][i] - d->x[0].p[i];
  }
  neg_skew(Ssr, sr);
  neg_skew(Ss, s);
  /* ST = [I, Ssr, 0; 0, I, 0] (6 x 12) wrt the root error, Sf = [I, Ss,
   * 0; 0, I, 0] wrt the foot's own part: only their skew blocks multiply */
  /* cross covariances with everything: ST Pc[root, :] */
  qmb_real X[6][NC];
  for (int j = 0; j < NC; j++) {
    for (int i = 0; i < 3; i++) {
      X[i][j] = d->Pc[i * NC + j] + Ssr[i * 3] * d->Pc[3 * NC + j] +
                Ssr[i * 3 + 1] * d->Pc[4 * NC + j] + Ssr[i * 3 + 2] * d->Pc[5 * NC + j];
      X[3 + i][j] = d->Pc[(3 + i) * NC + j];
    }
  }
  for (int i = 0; i < 6; i++) {
    for (int j = 0; j < NC; j++) {
      d->Pc[(a0 + i) * NC + j] = X[i][j];
      d->Pc[j * NC + a0 + i] = X[i][j];
    }
  }
  /* own block: ST Prr ST^T (= X[:, root] ST^T) + Sf N_f Sf^T + placement;
   * Q = Sf N_f[0..5, 0..5] first */
  const qmb_real *N = d->N[f];
  qmb_real Q[6][6];
  for (int j = 0; j < 6; j++) {
    for (int i = 0; i < 3; i++) {
      Q[i][j] = N[i * NX + j] + Ss[i * 3] * N[3 * NX + j] + Ss[i * 3 + 1] * N[4 * NX + j] +
                Ss[i * 3 + 2] * N[5 * NX + j];
      Q[3 + i][j] = N[(3 + i) * NX + j];
    }
  }
  for (int i = 0; i < 6; i++) {
    for (int j = 0; j < 6; j++) {
      qmb_real t = X[i][j], u = Q[i][j];
      if (j < 3) {
        t += Ssr[j * 3] * X[i][3] + Ssr[j * 3 + 1] * X[i][4] + Ssr[j * 3 + 2] * X[i][5];
        u += Ss[j * 3] * Q[i][3] + Ss[j * 3 + 1] * Q[i][4] + Ss[j * 3 + 2] * Q[i][5];
      }
      d->Pc[(a0 + i) * NC + a0 + j] = t + u;
    }
  }
  for (int i = 0; i < 3 && placed; i++) {
    d->Pc[(a0 + i) * NC + a0 + i] += o->anchor_pos_std0 * o->anchor_pos_std0;
    d->Pc[(a0 + 3 + i) * NC + a0 + 3 + i] += o->anchor_rot_std0 * o->anchor_rot_std0;
  }
}

/* --- the floor under a new anchor -------------------------------------------
 *
 * A foot that touches down lands on the floor the other foot stands on.
 * When it is flat on it, its sole's normal is the floor's and its sole
 * point is at the floor's height, up to the floor's unevenness between two
 * footholds (opt.floor_tilt_std, floor_height_std); at the instant of
 * touchdown it is often not flat yet (heel strike, a landing on an edge),
 * so its estimated tilt and height then say little about where it will
 * stand. The new anchor's tilt and height are therefore those of the
 * loaded foot's anchor (ref) plus that unevenness, as states: its tilt
 * error rows become ref's tilt rows, its height row ref's height row, with
 * the unevenness' variance added; position and yaw stay the foot's. Nothing
 * is assumed about the floor itself (height, slope): it is carried from
 * anchor to anchor, and double support corrects it by the kinematics of
 * both legs (a slope is climbed, a step is seen). Tilt here means the
 * horizontal part of a world-frame rotation error (the anchors' normals are
 * near vertical on any floor a biped walks on). */
static void cm_copy_row(qmb_data *d, int dst, int src, qmb_real add) {
  for (int j = 0; j < NC; j++) {
    if (j == dst) continue;
    d->Pc[dst * NC + j] = d->Pc[src * NC + j];
    d->Pc[j * NC + dst] = d->Pc[j * NC + src];
  }
  d->Pc[dst * NC + dst] = d->Pc[src * NC + src] + add;
  /* the copies' cross term: Cov(ref + e, ref) */
  d->Pc[dst * NC + src] = d->Pc[src * NC + dst] = d->Pc[src * NC + src];
}

void qmb_cm_floor(const qmb_model *m, qmb_data *d, int c) {
  const qmb_options *o = &m->opt;
  int ref = -1;
  for (int k = 0; k < m->ncontact; k++) {
    if (k != c && d->contact_active[k] && (ref < 0 || d->contact_force[k] > d->contact_force[ref]))
      ref = k;
  }
  if (ref < 0) return;
  const int an = QMB_CM_ANCHOR(c), ar = QMB_CM_ANCHOR(ref);
  if (o->floor_tilt_std > 0) {
    /* turn the anchor so that its normal is ref's (yaw kept) */
    const qmb_real ez[3] = {0, 0, 1};
    qmb_real nn[3], nr[3], ax[3], q[4];
    qmb_quat_rotate(nn, d->anchor_quat[c], ez);
    qmb_quat_rotate(nr, d->anchor_quat[ref], ez);
    qmb_v3_cross(ax, nn, nr);
    q[0] = 1 + qmb_v3_dot(nn, nr);
    for (int i = 0; i < 3; i++) q[i + 1] = ax[i];
    if (qmb_quat_normalize(q)) {
      qmb_quat_mul(d->anchor_quat[c], q, d->anchor_quat[c]);
      qmb_quat_normalize(d->anchor_quat[c]);
    }
    /* the cross term of the two tilt rows first, then each row */
    const qmb_real v = o->floor_tilt_std * o->floor_tilt_std;
    cm_copy_row(d, an + 3, ar + 3, v);
    cm_copy_row(d, an + 4, ar + 4, v);
    d->Pc[(an + 3) * NC + an + 4] = d->Pc[(an + 4) * NC + an + 3] = d->Pc[(ar + 3) * NC + ar + 4];
    d->Pc[(an + 3) * NC + ar + 4] = d->Pc[(ar + 4) * NC + an + 3] = d->Pc[(ar + 3) * NC + ar + 4];
    d->Pc[(an + 4) * NC + ar + 3] = d->Pc[(ar + 3) * NC + an + 4] = d->Pc[(ar + 4) * NC + ar + 3];
  }
  if (o->floor_height_std > 0) {
    d->anchor_pos[c][2] = d->anchor_pos[ref][2];
    cm_copy_row(d, an + 2, ar + 2, o->floor_height_std * o->floor_height_std);
  }
}

/* --- applying a common-mode displacement ---------------------------------- */

void qmb_cm_rigid(int nbody, qmb_state *x, const qmb_real e[NX]) {
  /* the relative configuration stays fixed in the root's frame: positions
   * turn about the root's centre of mass, velocities relative to the
   * rigidly moving root frame turn with it (T linearises this) */
  const qmb_state r = x[0];
  qmb_real R[4], M[9], w2[3];
  qmb_quat_exp(R, e + 3);
  /* (the three vectors of every body turned by the matrix: 9 products
   * each, against 18 by the quaternion) */
  qmb_quat_to_mat(M, R);
  for (int i = 0; i < 3; i++) w2[i] = r.w[i] + e[9 + i];
  for (int b = 0; b < nbody; b++) {
    qmb_real rel[3], u[3], wrel[3], wr[3], rel2[3], u2[3], wrel2[3], t[3];
    for (int i = 0; i < 3; i++) rel[i] = x[b].p[i] - r.p[i];
    qmb_v3_cross(wr, r.w, rel);
    for (int i = 0; i < 3; i++) {
      u[i] = x[b].v[i] - r.v[i] - wr[i];
      wrel[i] = x[b].w[i] - r.w[i];
    }
    qmb_m3_mulv(rel2, M, rel);
    qmb_m3_mulv(u2, M, u);
    qmb_m3_mulv(wrel2, M, wrel);
    qmb_v3_cross(t, w2, rel2);
    for (int i = 0; i < 3; i++) {
      x[b].p[i] = r.p[i] + e[i] + rel2[i];
      x[b].v[i] = r.v[i] + e[6 + i] + t[i] + u2[i];
      x[b].w[i] = w2[i] + wrel2[i];
    }
    qmb_quat_mul(x[b].q, R, x[b].q);
    qmb_quat_normalize(x[b].q);
  }
}

void qmb_cm_apply(const qmb_model *m, qmb_data *d, const qmb_real dc[NC]) {
  qmb_cm_rigid(m->nbody, d->x, dc);
  for (int i = 0; i < 3; i++) {
    d->gyro_bias[i] += qmb_cm_bg_step(d, dc, i);
    if (!(d->ba_hold > 0)) d->acc_bias[i] += dc[QMB_CM_BA + i];
  }
  for (int c = 0; c < m->ncontact; c++) {
    if (!d->contact_active[c]) continue;
    const qmb_real *da = dc + QMB_CM_ANCHOR(c);
    for (int i = 0; i < 3; i++) d->anchor_pos[c][i] += da[i];
    qmb_quat_boxplus(d->anchor_quat[c], da + 3);
  }
}

void qmb_state_boxplus(qmb_state *x, const qmb_real e[NX]) {
  for (int i = 0; i < 3; i++) {
    x->p[i] += e[i];
    x->v[i] += e[6 + i];
    x->w[i] += e[9 + i];
  }
  qmb_quat_boxplus(x->q, e + 3);
}

/* --- covariance hygiene ------------------------------------------------------ */

/* symmetric (the upper triangle rules), every variance of a state in use within [var_min, ceiling]
 * (rows and columns scaled, which keeps the matrix positive semi-definite);
 * rows that are all zero (states not in use) stay zero. Returns 1 if
 * something was clamped. */
int qmb_cm_hygiene(const qmb_options *o, qmb_real *P, int n, const unsigned char *ceil_vel) {
  int clamped = 0;
  qmb_la_mirror(P, n);
  for (int i = 0; i < n; i++) {
    qmb_real v = P[i * n + i];
    if (v == 0) continue;
    qmb_real vmax = ceil_vel && ceil_vel[i] ? o->var_max_vel : o->var_max_pos;
    if (v < o->var_min) {
      P[i * n + i] = o->var_min;
      clamped = 1;
    } else if (v > vmax) {
      qmb_real f = QMB_SQRT(vmax / v);
      for (int k = 0; k < n; k++) {
        P[i * n + k] *= f;
        P[k * n + i] *= f;
      }
      clamped = 1;
    }
  }
  return clamped;
}

/* the velocity-like states of the common mode (for the ceilings) */
const unsigned char *qmb_cm_vel_mask(void) {
  static const unsigned char mask[NC] = {0, 0, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1};
  return mask;
}

int qmb_cm_active(const qmb_data *d, int *act) {
  int na = 0;
  for (int i = 0; i < NC; i++) {
    if (d->Pc[i * NC + i] > 0) act[na++] = i;
  }
  return na;
}

int qmb_cm_check(const qmb_model *m, qmb_data *d) {
  /* (the hygiene mirrors the upper triangle: the lower one does not count) */
  if (!qmb_la_finite_upper(d->Pc, NC)) return -1;
  for (int i = 0; i < NC; i++) {
    if (d->Pc[i * NC + i] < 0) return -1;
  }
  return qmb_cm_hygiene(&m->opt, d->Pc, NC, qmb_cm_vel_mask());
}
