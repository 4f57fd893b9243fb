/* qmb_data.h - everything qmb changes: states, covariances, contacts,
 * diagnostics and all scratch memory. The caller owns it (a static object on
 * the robot); sizeof(qmb_data) is a compile-time constant. Read the output
 * fields directly or through the accessors of qmb.h; write only through the
 * API. */
#ifndef QMB_DATA_H
#define QMB_DATA_H

#include "qmb_types.h"
#include "qmb_model.h"

/* error-state layout of one body (12-D): dp, dtheta (world-frame rotation
 * vector, q = exp(dtheta) * q_hat), dv, domega */
#define QMB_NX 12
#define QMB_NDRIFT 5 /* the frame drift's (dx, dy, dpsi, eps, kappa) */
#define QMB_NSIGMA (2 * QMB_NX + 1)

/* The common-mode state (qmb_data.Pc): the error of the root body (12, as
 * above), the biases of the root's IMU (gyro 3, accelerometer 3, sensor
 * axes) and, per contact, its anchor (world position 3, world rotation
 * vector 3). Rows of states that are not in use (an absent gyro axis, a
 * released anchor) are zero. */
#define QMB_CM_ROOT 0
#define QMB_CM_BG 12
#define QMB_CM_BA 15
#define QMB_CM_ANCHOR(c) (18 + 6 * (c))
#define QMB_NC (18 + 6 * QMB_MAX_CONTACTS)

/* constraint blocks in one projection: two per joint, two per contact */
#define QMB_MAX_BLOCKS (2 * QMB_MAX_JOINTS + 2 * QMB_MAX_CONTACTS)

/* state of one rigid body, world frame */
typedef struct qmb_state_ {
  qmb_real p[3]; /* centre-of-mass position (m) */
  qmb_real q[4]; /* orientation of the body frame, unit (w, x, y, z) */
  qmb_real v[3]; /* centre-of-mass velocity (m/s) */
  qmb_real w[3]; /* angular velocity (rad/s) */
} qmb_state;

/* one block of up to 3 constraint rows touching at most two bodies
 * (internal scratch, exposed only for its size) */
typedef struct qmb_block_ {
  int nrow;               /* 2 or 3 */
  int row0;               /* first row in the stacked system */
  int kind;               /* internal kind code */
  int form;               /* sparsity of J rows (internal): see qmb_project_sys.c */
  int body[2];            /* body indices, -1 = none */
  int contact;            /* contact index of a contact block, else -1 */
  qmb_real J[2][3][6];    /* Jacobian wrt (dp, dtheta) or (dv, domega) of each body */
  qmb_real G[2][6][3];    /* N_body[:, sub..sub+5] J^T (the bodies' own parts; sub 0 in
                             the position projection, 6 in the motion one) */
  qmb_real Jlin[2][3][6]; /* J of the last linearisation (own coordinates) */
  qmb_real c[3];          /* residual (constraint value) */
  qmb_real rhs[3];        /* right-hand side of the solve */
  qmb_real comp[3];       /* compliance added on the diagonal */
} qmb_block;

/* a hinge's rotation by its encoder's angle (internal scratch) */
typedef struct qmb_hinge_q_ {
  qmb_real enc; /* the encoder reading q was made from */
  qmb_real q[4];
  int ok;
} qmb_hinge_q;

/* a joint's relative rotation quat_parent H_1 .. H_n quat_child^-1 by its
 * hinges' encoder readings (internal scratch) */
typedef struct qmb_joint_q_ {
  qmb_real enc[QMB_MAX_HINGES]; /* the readings q was made from */
  qmb_real q[4];
  int ok;
} qmb_joint_q;

/* the common-mode columns of a contact block: U = dC / d(common state)
 * (root columns and the anchor's own), Gc = Pc U^T (internal scratch) */
typedef struct qmb_cblock_ {
  int blk;                /* index of the block in qmb_scratch.blk */
  qmb_real Ur[3][QMB_NX]; /* wrt the root error */
  int uc0, uc1;           /* Ur's columns outside [uc0, uc1) are zero */
  qmb_real Ua[3][3];      /* wrt the anchor's position or rotation error */
  qmb_real Gc[QMB_NC][3];
} qmb_cblock;

/* scratch memory of one step (contents meaningless between calls) */
typedef struct qmb_scratch_ {
  qmb_state x0[QMB_MAX_BODIES]; /* unconstrained estimate of the step */
  qmb_real anchor_pos0[QMB_MAX_CONTACTS][3];
  qmb_real anchor_quat0[QMB_MAX_CONTACTS][4];
  qmb_real bias0[6];
  qmb_block blk[QMB_MAX_BLOCKS];
  qmb_cblock cblk[2 * QMB_MAX_CONTACTS];
  int ncblk;
  /* the projection's matrix and the common mode's scratch are never in use
   * at once */
  union {
    /* J Sigma J^T + compliance (lower triangle, packed), then its factor,
     * then (from inv_from on) its selected inverse */
    qmb_real A[QMB_MAX_ROWS * (QMB_MAX_ROWS + 1) / 2];
    /* common-mode prediction and updates */
    struct {
      qmb_real Pn[QMB_NC * QMB_NC]; /* the new covariance before acceptance */
      qmb_real WK[QMB_NC][9];       /* regressions on the root's rotational states */
    } cm;
  };
  int inv_from;                 /* A's rows and columns from here on hold the inverse (n: none) */
  qmb_real rdiag[QMB_MAX_ROWS]; /* 1 / the diagonal of A's factor */
  qmb_real lam[QMB_MAX_ROWS];
  int first[QMB_MAX_ROWS];                /* envelope of A: first non-zero column per row */
  qmb_real delta[QMB_MAX_BODIES][QMB_NX]; /* displacement from x0 */
  qmb_real delta_prev[QMB_MAX_BODIES][QMB_NX];
  qmb_real dc[QMB_NC]; /* common-mode displacement from the step's start */
  qmb_real dc_prev[QMB_NC];
  qmb_real Pn[QMB_NX * QMB_NX]; /* a body's updated covariance before acceptance */
  /* every hinge's rotation by its encoder's angle (qmb_constraint.c), kept
   * for the reading it was made from: the step's constraint evaluations
   * turn the hinges by the same angles, so sin and cos are taken once a
   * step; qmb_step and qmb_reset clear it (the model may differ) */
  qmb_hinge_q hinge_q[QMB_MAX_JOINTS][QMB_MAX_HINGES];
  qmb_joint_q joint_q[QMB_MAX_JOINTS]; /* the same for a plain joint's whole rotation */
  /* a slipped contact's rows taken out of the factored system
   * (qmb_project_drop.c) */
  unsigned drop; /* contact bit mask whose rows are out (0: none) */
  int ndrop;     /* how many rows */
} qmb_scratch;

/* counters since qmb_reset (saturate at their maximum) */
typedef struct qmb_counters_ {
  unsigned long steps;          /* qmb_step calls that did a step */
  unsigned long rejected;       /* qmb_step calls refused with an error status */
  unsigned long input_faults;   /* steps with some sensor value skipped */
  unsigned long numeric_faults; /* refused predictions / updates */
  unsigned long proj_fail;      /* failed factorisations */
  unsigned long not_converged;  /* position projections that hit max_iter */
  unsigned long iter_total;     /* position-projection solves */
  unsigned long touchdowns;     /* contact activations */
  unsigned long liftoffs;       /* contact releases */
  unsigned long slips;          /* anchors moved because their foot slipped */
  unsigned long stuck;          /* steps with a contact that its kinematics contradicts */
  unsigned long reinit;         /* bodies re-initialised from the kinematics */
  unsigned long ba_frozen;      /* steps the accelerometer bias was not learnt (shocks) */
  unsigned long bg_frozen;      /* steps the vertical gyro bias was not learnt (walking) */
  unsigned long still;          /* steps standing still (the root's rate 0: opt.still_rate) */
} qmb_counters;

typedef struct qmb_data_ {
  /* set by qmb_reset; these four come first so that their place does not
   * depend on the capacities */
  unsigned long config_tag; /* QMB_CONFIG_TAG of the library */
  const qmb_model *model;   /* the model given to qmb_reset, and its checksum */
  unsigned long model_sum;
  int initialised;
  qmb_real time; /* s, sum of accepted dt */

  /* order of the constraint blocks (set by qmb_reset from the body tree):
   * j >= 0 joint j, -1 - c contact c */
  int order[QMB_MAX_JOINTS + QMB_MAX_CONTACTS];
  int norder;

  /* per-body estimate: the mean, and the covariance of the body's own
   * part of the error (relative to the rigid motion of the whole robot;
   * N[0] = 0: the root's error is the common mode). A body's whole
   * covariance is T_b Pc T_b^T + N_b (qmb_get_cov). */
  qmb_state x[QMB_MAX_BODIES];
  qmb_real N[QMB_MAX_BODIES][QMB_NX * QMB_NX]; /* row-major */
  unsigned body_faults[QMB_MAX_BODIES];        /* QMB_FAULT_* of the last step */

  /* the common mode: covariance (layout QMB_CM_*), and the root IMU's bias
   * estimates (sensor axes): gyro (rad/s), accelerometer (m/s^2) */
  qmb_real Pc[QMB_NC * QMB_NC];
  qmb_real gyro_bias[3];
  qmb_real acc_bias[3];
  /* the root gyro's rate of change (sensor axes, rad/s^2: the difference of
   * its last two accepted readings, 0 on an axis without them) and the lead
   * of the reported angular velocities (qmb_set_gyro_lead) */
  qmb_real gyro_prev[3];
  qmb_real gyro_rate[3];
  qmb_real gyro_rate_var[3]; /* (rad/s^2)^2: its noise's variance (0 where it is 0) */
  unsigned gyro_prev_ok;     /* bit a: gyro_prev[a] is the last step's reading */
  qmb_real gyro_lead;        /* s */

  /* encoders: the angles and rates used in the last step */
  qmb_real enc[QMB_MAX_ENCODERS];      /* rad, last valid value held */
  qmb_real enc_rate[QMB_MAX_ENCODERS]; /* rad/s */
  int enc_seen;                        /* enc holds a full valid set */
  qmb_real enc_rate_var;               /* (rad/s)^2: variance of the rates of this step */

  /* contacts */
  int contact_active[QMB_MAX_CONTACTS];
  qmb_real contact_force[QMB_MAX_CONTACTS];  /* N, summed zero-corrected force sensors */
  qmb_real anchor_pos[QMB_MAX_CONTACTS][3];  /* world position of the sole point */
  qmb_real anchor_quat[QMB_MAX_CONTACTS][4]; /* world orientation of the sole frame */
  qmb_real swing_time[QMB_MAX_CONTACTS];     /* s the foot's kinematics has said "swing" */
  qmb_real slip_soft[QMB_MAX_CONTACTS];      /* s left of a slipped foot's softer motion rows */
  qmb_real fsr_zero[QMB_MAX_FSR];            /* N, tracked zero offset of every sensor */
  qmb_real ba_hold; /* s the accelerometer bias stays frozen (opt.acc_bias_learn_*) */
  qmb_real bg_hold; /* s the gyro bias on axis bg_axis stays frozen (opt.gyro_bias_hold_time) */
  int bg_axis;      /* the root gyro's axis nearest the vertical, 0..2 */
  unsigned long bg_events;              /* lift-offs + slips when last looked at */
  qmb_real still_ref[QMB_MAX_ENCODERS]; /* the encoders where the robot last stood still */
  int still_ref_valid;
  qmb_real unsupported;                   /* s since the last step with a contact */
  qmb_real supported;                     /* s of contact without a break */
  int no_support;                         /* latched: QMB_FAULT_NO_SUPPORT */
  qmb_real up_root[3];                    /* the world's up in root axes at qmb_reset ("upright") */
  qmb_real sole_rel[QMB_MAX_CONTACTS][3]; /* kinematic sole relative to the lowest other */
  int sole_rel_valid;
  /* the frame drift (opt.drift_*, qmb_common.c): the covariance of (dx, dy,
   * dpsi, eps, kappa), the whole estimate's horizontal offset and heading
   * against the world, the scale error of the distance walked and the
   * heading's error per distance walked, and of (dz, gamma), its height
   * offset and the height error per distance walked */
  qmb_real drift_P[QMB_NDRIFT * QMB_NDRIFT];
  qmb_real drift_Pz[4];
  qmb_real drift_prev[3]; /* the root's x, y and heading at the last step */
  qmb_real drift_turn;    /* m: the distance a turn counts as per rad (half the stance width) */
  qmb_real drift_tilt;    /* rad^2: the tilt bias's variance (opt.tilt_bias_std; 0 just after
                             qmb_set_body with a covariance) */
  qmb_real drift_W[9];    /* (rad/s)^2, world axes: the root gyro's scale error
                             (opt.gyro_scale_std) and its lead's noise on the root's reported
                             angular velocity (0 likewise) */
  qmb_real drift_V[9];    /* (m/s)^2, world axes: the velocity's lag (opt.vel_lag_std) times
                             the root's acceleration from its accelerometer (none without a
                             reading) and its noise (opt.vel_noise_std^2 on the diagonal); 0
                             likewise */

  /* kinematic links: centre of mass relative to the host's centre of mass,
   * host body axes (m); and its rate of change (m/s) */
  qmb_real kin_r[QMB_MAX_KIN][3];
  qmb_real kin_rdot[QMB_MAX_KIN][3];

  /* outputs of the last step */
  qmb_real com[3];         /* whole-body centre of mass (m) */
  qmb_real com_vel[3];     /* its velocity (m/s) */
  qmb_real mass;           /* total mass incl. kinematic links (kg) */
  qmb_real res_pos_before; /* max |position constraint| before projection (m, rad) */
  qmb_real res_pos_after;  /* ... after */
  qmb_real res_vel_before; /* max |motion constraint| before (m/s, rad/s) */
  qmb_real res_vel_after;  /* ... after (linearised at the prior: C + J delta) */
  int nrow_pos;            /* position rows of the last step */
  int nrow_vel;            /* motion rows of the last step */
  int iter;                /* position-projection solves of the last step */
  qmb_real min_pivot;      /* smallest relative Cholesky pivot of the last step */
  qmb_status status;       /* status of the last qmb_step */
  unsigned faults;         /* QMB_FAULT_* bits of the last step */
  qmb_counters count;

  qmb_scratch scratch;
} qmb_data;

#endif /* QMB_DATA_H */
