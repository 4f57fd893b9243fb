/* qmb_internal.h - prototypes shared between the library's stages. */
#ifndef QMB_INTERNAL_H
#define QMB_INTERNAL_H

#include "qmb/qmb.h"

/* --- qmb_model.c ----------------------------------------------------------- */
/* checksum of a model table (qmb_reset remembers it, qmb_step compares) */
unsigned long qmb_model_sum(const qmb_model *m);

/* --- qmb_kin.c: kinematics ----------------------------------------------- */
/* angle of a hinge from the encoder array (unmeasured: 0) */
qmb_real qmb_hinge_angle(const qmb_hinge *h, const qmb_real *enc);
/* rate of a hinge from the encoder-rate array (unmeasured: 0) */
qmb_real qmb_hinge_rate(const qmb_hinge *h, const qmb_real *rate);
/* rotation of the child's frame in the parent's frame for joint j:
 * quat_parent * H1 * H2 * H3 * conj(quat_child), and (anchor != NULL) the
 * joint's end point in the parent's frame, pos_parent plus the hinge offsets
 * turned by the hinges before them; the angle of an unmeasured hinge from
 * *free_angle (NULL: 0) */
void qmb_joint_rel(const qmb_joint *jt, const qmb_real *enc, const qmb_real *free_angle,
                   qmb_real qrel[4], qmb_real anchor[3]);
/* forward kinematics of a checked model (qmb_forward_kinematics without the
 * checks): frame poses from a unit root quaternion and finite encoders */
void qmb_fk(const qmb_model *m, const qmb_real root_pos[3], const qmb_real root_quat[4],
            const qmb_real *enc, qmb_real (*pos)[3], qmb_real (*quat)[4]);
/* kinematic links relative to their hosts: d->kin_r (and kin_rdot when dt > 0
 * and prev is valid) from encoder angles */
void qmb_kin_update(const qmb_model *m, qmb_data *d, const qmb_real *enc, qmb_real dt,
                    int have_prev);
/* whole-body centre of mass and its velocity into d->com, d->com_vel */
void qmb_com_update(const qmb_model *m, qmb_data *d);

/* at most this many prediction sub-steps in one qmb_step (dt_max / dt_sub) */
#define QMB_MAX_SUBSTEPS 128

/* --- qmb_step.c ------------------------------------------------------------ */
/* ++*c, saturating */
void qmb_count(unsigned long *c);

/* --- qmb_ukf.c: per-body quaternion UKF ----------------------------------- */
/* predict body b (not the root) over dt (paper eq. 2): its mean and own
 * covariance N_b; acc = accelerometer sample in sensor axes of imu (NULL:
 * zero-mean Gaussian input of body acc_std) */
qmb_status qmb_ukf_predict(const qmb_model *m, qmb_data *d, int b, qmb_real dt, const qmb_imu *imu,
                           const qmb_real *acc);
/* the first-order prediction of body b (not the root) without an IMU of its
 * own: the same model as qmb_ukf_predict with the zero-mean input */
qmb_status qmb_ekf_predict(const qmb_model *m, qmb_data *d, int b, qmb_real dt);
/* sigma-point deviation k (0: the centre, 1..n: +column k-1 of L, n+1..2n:
 * -column) of the n x n factor L */
void qmb_sigma_column(const qmb_real *L, int n, int k, qmb_real *dz);
/* the rotational sigma points of a body propagated over dt (qmb_ukf.c) */
void qmb_ukf_rot_points(const qmb_model *m, const qmb_state *x, const qmb_real L[36], qmb_real dt,
                        qmb_real w0, qmb_real wi, const qmb_real *acc_b, const qmb_real r_imu[3],
                        qmb_real q0[4], qmb_real dz[13][6], qmb_real e[13][3], qmb_real a[13][3],
                        qmb_real em[3], qmb_real am[3]);
/* process noise of a body's inputs on the (p, theta, v, w) rows of the n x n
 * covariance P: [dt^2/2; dt] * input noise (eq. 2 with u = mean + Gaussian
 * noise): the accelerometer's noise density (has_acc) or the body's
 * acceleration spread, and its angular-acceleration spread */
void qmb_add_input_noise(const qmb_body *bd, const qmb_imu *imu, int has_acc, qmb_real dt,
                         qmb_real *P, int n);
/* the statistics of the 13 propagated points of qmb_ukf_rot_points (Lz: the
 * factor of lam * P_zz; has_acc: with the input a): their covariance S of
 * (z', a) (nf x nf, stride 9; nf = 9 with the input, else 6) and the gain
 * K = P_zz^-1 Cov(z, (z', a)) (6 x nf) */
void qmb_ukf_point_stats(const qmb_real Lz[36], const qmb_real dz[13][6], const qmb_real e[13][3],
                         const qmb_real a[13][3], const qmb_real em[3], const qmb_real am[3],
                         int has_acc, qmb_real w0, qmb_real wi, qmb_real S[81], qmb_real K[6][9]);
/* the propagated mean of a body's UKF from its points' means: p += dt v +
 * dt^2/2 am, v += dt am, q = q0 [+] em (qmb_ukf_rot_points) */
void qmb_ukf_mean(qmb_state *xn, const qmb_state *x, qmb_real dt, const qmb_real q0[4],
                  const qmb_real em[3], const qmb_real am[3]);
/* the mean acceleration input of eq. 2 at orientation q, angular velocity
 * w: a = R(q) acc_b + g - w x (w x R(q) r_imu) */
void qmb_acc_input(const qmb_model *m, const qmb_real q[4], const qmb_real w[3],
                   const qmb_real acc_b[3], const qmb_real r_imu[3], qmb_real a[3]);
/* keep a 12 x 12 covariance symmetric with variances in [var_min, var_max];
 * returns 1 if something was clamped */
int qmb_cov_hygiene(const qmb_options *o, qmb_real P[QMB_NX * QMB_NX]);
/* accept Nn as body b's own covariance if it is positive definite (else
 * keep the old one, flag QMB_FAULT_UPDATE); returns 1 if accepted */
int qmb_accept_cov(const qmb_model *m, qmb_data *d, int b, qmb_real *Nn);
/* the same for Nn = N_b - N6 M N6^T, an update of the pose's information
 * (N6: N_b's first six columns; the upper triangle counts): its leading
 * 6 x 6 block decides */
int qmb_accept_cov_pose(const qmb_model *m, qmb_data *d, int b, qmb_real *Nn);
int qmb_state_finite(const qmb_state *x);

/* --- qmb_common.c, qmb_common_kf.c: the common mode ------------------------ */
/* the root IMU (the first IMU on body 0; its biases are states) or NULL */
const qmb_imu *qmb_root_imu(const qmb_model *m);
/* rigid transport T (12 x 12) of the root's error to body b's, at the
 * states x[] (qmb_cm_transport: at d->x) */
void qmb_cm_transport_x(const qmb_state *x, int b, qmb_real T[QMB_NX * QMB_NX]);
void qmb_cm_transport(const qmb_data *d, int b, qmb_real T[QMB_NX * QMB_NX]);
/* body b's whole covariance T (Pc_rr + the frame drift) T^T + N_b (what
 * qmb_get_cov and qmb_get_body report) */
void qmb_cm_marginal(const qmb_data *d, int b, qmb_real P[QMB_NX * QMB_NX]);
/* the frame drift (d->drift_*): set up at qmb_reset; grown by the root's
 * motion at the end of every step */
void qmb_drift_reset(const qmb_model *m, qmb_data *d);
/* the root was set (qmb_set_body): its motion from here on; forget: its
 * covariance too, so the offset and heading drift start again at 0 */
void qmb_drift_restart(qmb_data *d, int forget);
void qmb_drift_step(const qmb_model *m, qmb_data *d);
/* initial common mode (root: pos_std0 / vel_std0; biases; no anchors) */
void qmb_cm_init(const qmb_model *m, qmb_data *d);
/* anchor c at the sole pose (pos, quat), or NULL: the sole of the current
 * estimate; with its covariance and correlations (the foot's). placed: a
 * new anchor (touchdown), with the placement uncertainty anchor_*_std0
 * added; 0: the anchor moved to where its foot is (slip, a reset of the
 * common mode) */
void qmb_cm_anchor_set(const qmb_model *m, qmb_data *d, int c, int placed, const qmb_real *pos,
                       const qmb_real *quat);
void qmb_cm_anchor_clear(qmb_data *d, int c);
/* the root's prediction with the common mode */
qmb_status qmb_cm_predict(const qmb_model *m, qmb_data *d, qmb_real dt, const qmb_imu *imu,
                          const qmb_real *acc);
/* Kalman update with nz <= 3 measurements of body b: H (nz x 12) wrt its
 * error, Hbg (nz x 3, or NULL) wrt the root IMU's gyro bias, innovation nu,
 * independent noise variances rvar */
qmb_status qmb_cm_update(const qmb_model *m, qmb_data *d, int b, int nz, const qmb_real H[][QMB_NX],
                         const qmb_real Hbg[][3], const qmb_real *nu, const qmb_real *rvar);
/* the same for nz <= 3 rows Hc (nz x QMB_NC) on the common mode alone */
qmb_status qmb_cm_update_common(const qmb_model *m, qmb_data *d, int nz,
                                const qmb_real Hc[][QMB_NC], const qmb_real *nu,
                                const qmb_real *rvar);
/* a new anchor c on the floor another active anchor stands on: its tilt
 * and height are those of the other's within opt.floor_tilt_std and
 * opt.floor_height_std (a pseudo-measurement; 0 = not used) */
void qmb_cm_floor(const qmb_model *m, qmb_data *d, int c);
/* move the whole robot x[0..nbody) rigidly by the root error e (its
 * relative configuration fixed in the root's frame) */
void qmb_cm_rigid(int nbody, qmb_state *x, const qmb_real e[QMB_NX]);
/* move every body (rigidly), the biases and the anchors by the common-mode
 * displacement dc */
void qmb_cm_apply(const qmb_model *m, qmb_data *d, const qmb_real dc[QMB_NC]);
/* x [+]= e */
void qmb_state_boxplus(qmb_state *x, const qmb_real e[QMB_NX]);
/* symmetric, variances in range (rows of zero variance untouched); n x n;
 * vel[i] selects the velocity ceiling for state i (NULL: position) */
/* the common-mode states in use (variance > 0; the others - released
 * anchors, biases not estimated - have zero rows and columns) into act;
 * returns their number */
int qmb_cm_active(const qmb_data *d, int *act);
/* while d->ba_hold > 0 the accelerometer bias is a consider state (Schmidt),
 * and while d->bg_hold > 0 the gyro bias on axis d->bg_axis: updates leave
 * its mean and its own covariance block as they are and update its cross
 * covariances as usual. An update saves the frozen blocks' entries of the
 * common mode's covariance P (NC x NC) before and puts them back after. */
typedef struct qmb_cm_keep_ {
  int n;
  int idx[10]; /* the accelerometer bias's 3 x 3, the gyro axis's variance */
  qmb_real v[10];
} qmb_cm_keep;
static inline void qmb_cm_keep_save(const qmb_data *d, const qmb_real *P, qmb_cm_keep *k) {
  k->n = 0;
  if (d->ba_hold > 0) {
    for (int i = 0; i < 3; i++) {
      for (int j = 0; j < 3; j++) k->idx[k->n++] = (QMB_CM_BA + i) * QMB_NC + QMB_CM_BA + j;
    }
  }
  if (d->bg_hold > 0) k->idx[k->n++] = (QMB_CM_BG + d->bg_axis) * (QMB_NC + 1);
  for (int i = 0; i < k->n; i++) k->v[i] = P[k->idx[i]];
}
static inline void qmb_cm_keep_restore(const qmb_cm_keep *k, qmb_real *P) {
  for (int i = 0; i < k->n; i++) P[k->idx[i]] = k->v[i];
}
/* the gyro bias's displacement on axis i that an update applies */
static inline qmb_real qmb_cm_bg_step(const qmb_data *d, const qmb_real *dc, int i) {
  return d->bg_hold > 0 && i == d->bg_axis ? 0 : dc[QMB_CM_BG + i];
}
int qmb_cm_hygiene(const qmb_options *o, qmb_real *P, int n, const unsigned char *vel);
/* hygiene of d->Pc: -1 if it is not finite or has a negative variance, 1
 * if something was clamped, 0 otherwise */
int qmb_cm_check(const qmb_model *m, qmb_data *d);
/* the common mode's velocity-like states (1: the ceiling var_max_vel) */
const unsigned char *qmb_cm_vel_mask(void);

/* --- qmb_constraint.c: constraint rows ------------------------------------ */
/* forms of a block's Jacobian rows (qmb_block.form), per body side:
 * LIN: row i = [+-e_i, any 3] (point rows: [I, -[r]x]); ROT: [0, any 3];
 * ANG: row i = [0, +-e_i] (angular-velocity rows); the projection uses them
 * to skip the structural zeros */
enum { QMB_FORM_LIN = 0, QMB_FORM_ROT = 1, QMB_FORM_ANG = 2, QMB_FORM_GEN = 3 /* all 6 */ };
/* block kinds (qmb_block.kind) */
enum {
  QMB_KIND_JPOS, /* joint position */
  QMB_KIND_JROT, /* joint orientation */
  QMB_KIND_CPOS, /* contact anchor position (J[1][.][3..5]: wrt the anchor) */
  QMB_KIND_CROT, /* contact anchor orientation (the same) */
  QMB_KIND_JVEL, /* joint linear velocity */
  QMB_KIND_JANG, /* joint angular velocity */
  QMB_KIND_CVEL, /* foot at rest: velocity */
  QMB_KIND_CANG  /* foot at rest: angular velocity */
};
/* forget the hinges' rotations kept from the last step (every qmb_step
 * and qmb_reset: the model may not be the last step's) */
void qmb_hinge_cache_clear(qmb_data *d);
/* position blocks (joint position, joint orientation, contact anchor pose)
 * at the current state; returns the number of blocks, rows in *nrow. With
 * jac = 0 only the rows' values c: the blocks' J keep what the last
 * evaluation with Jacobians (and its linearisation) left in them */
int qmb_constraint_pos(const qmb_model *m, qmb_data *d, int *nrow, int jac);
/* motion blocks (joint linear / angular velocity, foot at rest), the
 * contacts in skip (bit c) left out */
int qmb_constraint_vel(const qmb_model *m, qmb_data *d, int *nrow, unsigned skip);
/* the order of the blocks into d->order (from the body tree; at reset) */
void qmb_constraint_order(const qmb_model *m, qmb_data *d);
/* the common-mode column of a contact position block's anchor, or -1 */
int qmb_cblock_anchor_col(const qmb_block *bk);

/* --- qmb_project.c: covariance-weighted projection ------------------------ */
/* project onto the position constraints (iterated, paper eq. 29-31) */
qmb_status qmb_project_pos(const qmb_model *m, qmb_data *d);
/* project onto the motion constraints (one solve, eq. 35) */
qmb_status qmb_project_vel(const qmb_model *m, qmb_data *d);

/* --- qmb_contact.c: stance detection -------------------------------------- */
/* the start of a step: every foot's load from its force sensors (cell_ok[i]:
 * sensor i valid; a foot with an invalid one holds its state), lift-off by
 * the load */
void qmb_contact_loads(const qmb_model *m, qmb_data *d, const qmb_input *in,
                       const unsigned char *cell_ok);
/* the end of a step, on the constrained estimate: touchdown (anchor set),
 * zero tracking of feet in swing, contacts the kinematics contradicts */
void qmb_contact_decide(const qmb_model *m, qmb_data *d, const qmb_input *in, qmb_real dt,
                        const unsigned char *cell_ok);
/* world pose of contact c's sole frame from the current state */
void qmb_contact_sole(const qmb_model *m, const qmb_data *d, int c, qmb_real pos[3],
                      qmb_real quat[4]);

#endif /* QMB_INTERNAL_H */
