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
 * This file: the transport, body covariances, the root's prediction (a
 * partitioned quaternion UKF), Kalman updates of body measurements on the
 * common mode, and the anchors' life cycle. */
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

void qmb_cm_marginal(const qmb_data *d, int b, qmb_real P[NX * NX]) {
  qmb_real T[NX * NX], Prr[NX * NX], M[NX * NX];
  for (int i = 0; i < NX; i++) {
    for (int j = 0; j < NX; j++) Prr[i * NX + j] = d->Pc[i * NC + j];
  }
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
  qmb_real R[4], w2[3];
  qmb_quat_exp(R, e + 3);
  for (int i = 0; i < 3; i++) w2[i] = r.w[i] + e[9 + i];
  for (int b = 0; b < nbody; b++) {
    qmb_real rel[3], u[3], wrel[3], wr[3], rel2[3], u2[3], wrel2[3], t[3];
    for (int i = 0; i < 3; i++) rel[i] = x[b].p[i] - r.p[i];
    qmb_v3_cross(wr, r.w, rel);
    for (int i = 0; i < 3; i++) {
      u[i] = x[b].v[i] - r.v[i] - wr[i];
      wrel[i] = x[b].w[i] - r.w[i];
    }
    qmb_quat_rotate(rel2, R, rel);
    qmb_quat_rotate(u2, R, u);
    qmb_quat_rotate(wrel2, R, wrel);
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
    d->gyro_bias[i] += dc[QMB_CM_BG + i];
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
static const unsigned char *cm_vel_mask(void) {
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
  return qmb_cm_hygiene(&m->opt, d->Pc, NC, cm_vel_mask());
}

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
  qmb_real qc[4], Rc[9];
  qmb_quat_mul(qc, d->x[0].q, imu->quat);
  qmb_quat_to_mat(Rc, qc);
  qmb_la_copy(C, Rc, 9);
}

/* the sigma points' deviations of (z', a) from their means, their
 * covariance S (nf x nf, stride 9) and the gain K = P_zz^-1 Cov(z, (z', a))
 * = Lz^-T E / 2, E[c] = f(+c) - f(-c) */
static void cm_point_cov(const qmb_real Lz[36], const qmb_real dz[13][6], const qmb_real e[13][3],
                         const qmb_real a[13][3], const qmb_real em[3], const qmb_real am[3],
                         int nf, qmb_real w0, qmb_real wi, qmb_real S[81], qmb_real K[6][9]) {
  qmb_real Z[13][9];
  for (int k = 0; k < 13; k++) {
    for (int i = 0; i < 3; i++) {
      Z[k][i] = e[k][i] - em[i];
      Z[k][3 + i] = dz[k][3 + i];
      Z[k][6 + i] = nf > 6 ? a[k][i] - am[i] : 0;
    }
  }
  for (int i = 0; i < nf; i++) {
    for (int j = i; j < nf; j++) {
      qmb_real t = 0;
      for (int k = 1; k < 13; k++) t += Z[k][i] * Z[k][j];
      S[i * 9 + j] = S[j * 9 + i] = wi * t + w0 * Z[0][i] * Z[0][j];
    }
  }
  for (int j = 0; j < nf; j++) {
    qmb_real col[6];
    for (int c = 0; c < 6; c++) col[c] = QMB_R(0.5) * (Z[1 + c][j] - Z[7 + c][j]);
    qmb_la_back_subst_env(Lz, 6, 6, NULL, col);
    for (int i = 0; i < 6; i++) K[i][j] = col[i];
  }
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
  const qmb_real h2 = QMB_R(0.5) * dt * dt;
  qmb_real va = bd->acc_std * bd->acc_std;
  if (has_acc) va = imu->acc_noise * imu->acc_noise / dt;
  const qmb_real vw = bd->angacc_std * bd->angacc_std;
  const qmb_real q11 = h2 * h2, q12 = h2 * dt, q22 = dt * dt;
  for (int i = 0; i < 3; i++) {
    Pn[i * NC + i] += q11 * va;
    Pn[i * NC + 6 + i] += q12 * va;
    Pn[(6 + i) * NC + i] += q12 * va;
    Pn[(6 + i) * NC + 6 + i] += q22 * va;
    Pn[(3 + i) * NC + 3 + i] += q11 * vw;
    Pn[(3 + i) * NC + 9 + i] += q12 * vw;
    Pn[(9 + i) * NC + 3 + i] += q12 * vw;
    Pn[(9 + i) * NC + 9 + i] += q22 * vw;
  }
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
  const qmb_real h2 = QMB_R(0.5) * dt * dt;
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
  cm_point_cov(Lz, (const qmb_real(*)[6])dz, (const qmb_real(*)[3])e, (const qmb_real(*)[3])a, em,
               am, nf, w0, wi, S, K);
  cm_propagate_cov(d, (const qmb_real(*)[9])K, S, nf, dt, C, acc != NULL);
  cm_process_noise(m, d, imu, acc != NULL, dt);
  /* the mean */
  qmb_state xn = *x;
  for (int i = 0; i < 3; i++) {
    xn.p[i] += dt * x->v[i] + h2 * am[i];
    xn.v[i] += dt * am[i];
  }
  qmb_la_copy(xn.q, q0, 4);
  qmb_quat_boxplus(xn.q, em);
  /* (the hygiene below mirrors Pn's upper triangle: the lower one does not count) */
  if (!qmb_state_finite(&xn) || !qmb_la_finite_upper(Pn, NC)) {
    d->body_faults[0] |= QMB_FAULT_PREDICT;
    return QMB_WARN_NUMERIC;
  }
  qmb_la_copy(P, Pn, NC * NC);
  /* (finite: checked above) */
  if (qmb_cm_hygiene(&m->opt, d->Pc, NC, cm_vel_mask())) d->body_faults[0] |= QMB_FAULT_COV_CLAMP;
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
  for (int a = 0; a < na; a++) {
    const int i = act[a];
    for (int b2 = a; b2 < na; b2++) {
      const int j = act[b2];
      if (qmb_cm_ba_frozen(d, i, j)) continue;
      qmb_real t = 0;
      for (int r = 0; r < nz; r++) t += Kc[i][r] * PHt[j][r];
      Pn[i * NC + j] -= t;
    }
  }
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
  if (qmb_cm_hygiene(&m->opt, d->Pc, NC, cm_vel_mask())) d->body_faults[0] |= QMB_FAULT_COV_CLAMP;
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
