/* qmb_model.h - the constant description of a robot for qmb.
 *
 * A qmb_model is filled once (by hand, or by the generated table of
 * tools/gen from an MJCF file), checked with qmb_model_check(), and then only
 * read. Units: metres, kilograms, seconds, radians, newtons. Quaternions are
 * (w, x, y, z), unit, active (rotate a vector from the child frame into the
 * parent frame). Every "pos" below is relative to the origin of the named
 * body's frame and expressed in its axes; a body's estimated position is its
 * centre of mass, body_ipos away from that origin.
 */
#ifndef QMB_MODEL_H
#define QMB_MODEL_H

#include "qmb_types.h"

/* one revolute degree of freedom measured (or not) by an encoder */
typedef struct qmb_hinge_ {
  qmb_real axis[3]; /* unit axis in the frame it rotates (joint frame) */
  qmb_real pos[3];  /* joints only: origin of this hinge relative to the previous
                       hinge's (the first: to the joint origin), in the frame
                       before this hinge turns (m); all 0: axes through one point */
  int encoder;      /* index into qmb_input.enc, or -1: unmeasured */
  qmb_real scale;   /* angle = scale * (enc + offset); 0 is read as 1 */
  qmb_real offset;  /* encoder calibration offset (rad) */
} qmb_hinge;

/* an estimated rigid body; body 0 is the root (the torso) */
typedef struct qmb_body_ {
  qmb_real mass;       /* kg, > 0 */
  qmb_real ipos[3];    /* centre of mass in the body frame (m) */
  qmb_real inertia[9]; /* about the centre of mass, body axes (kg m^2), row-major */
  qmb_real acc_std;    /* std of the unknown linear-acceleration input, per axis
                           (m/s^2); used when no accelerometer drives the body
                           (paper eq. 9-11: input = zero-mean Gaussian) */
  qmb_real angacc_std; /* std of the unknown angular-acceleration input (rad/s^2) */
  qmb_real vel_std0;   /* initial velocity std at qmb_reset (m/s, rad/s) */
  qmb_real pos_std0;   /* initial position std at qmb_reset (m, rad) */
} qmb_body;

/* a joint between two estimated bodies: the joint frame J is fixed in the
 * parent at (pos_parent, quat_parent) and in the child at (pos_child,
 * quat_child) after the hinge chain turned it:
 *   R_parent * R(quat_parent) * H1(t1) * H2(t2) * H3(t3) = R_child * R(quat_child)
 *   p_parent + R_parent * pos_parent = p_child + R_child * pos_child
 * (all hinge axes meet at the joint origin). nhinge = 0 welds the bodies. */
typedef struct qmb_joint_ {
  int parent;              /* body index, < child */
  int child;               /* body index, each body > 0 is a child exactly once */
  qmb_real pos_parent[3];  /* m, parent body frame */
  qmb_real quat_parent[4]; /* joint frame in the parent body frame (rest rotation) */
  qmb_real pos_child[3];   /* m, child body frame */
  qmb_real quat_child[4];  /* joint frame in the child body frame */
  int nhinge;              /* 0..QMB_MAX_HINGES; at most one may be unmeasured */
  qmb_hinge hinge[QMB_MAX_HINGES];
} qmb_joint;

/* a kinematic link: a massive link that is not estimated (merged into an
 * estimated body) and whose pose follows its host through encoder angles.
 * Its frame is parent_frame * T(pos) * R(quat) * H(theta). Links come in
 * topological order: parent < own index. They count for the centre of mass. */
typedef struct qmb_kin_ {
  int body;         /* estimated host body */
  int parent;       /* kinematic link index, or -1: the host body frame */
  qmb_real pos[3];  /* m, in the parent frame */
  qmb_real quat[4]; /* in the parent frame */
  qmb_hinge hinge;  /* axis (0,0,0) = fixed */
  qmb_real mass;    /* kg, >= 0 */
  qmb_real ipos[3]; /* centre of mass in the link frame (m) */
} qmb_kin;

/* an inertial measurement unit mounted on a body */
typedef struct qmb_imu_ {
  int body;
  qmb_real pos[3];     /* sensor origin in the body frame (m) */
  qmb_real quat[4];    /* sensor axes in the body frame */
  int has_acc;         /* 1: the accelerometer is the body's force input (a = R ã + g) */
  unsigned gyro_axes;  /* bit mask of present gyro axes: 1 x, 2 y, 4 z (NAO V3: 3) */
  qmb_real acc_noise;  /* accelerometer noise density (m/s^2/sqrt(Hz)) */
  qmb_real gyro_noise; /* gyro noise density (rad/s/sqrt(Hz)) */
  qmb_real acc_range;  /* |component| >= range reads as saturated: rejected; 0 = none */
  qmb_real gyro_range; /* rad/s, same rule */
} qmb_imu;

/* a world-frame position measurement of a body point (motion capture,
 * odometry, a floor-height sensor ...); axes select which world components */
typedef struct qmb_posfix_ {
  int body;
  qmb_real pos[3]; /* measured point in the body frame (m) */
  unsigned axes;   /* bit mask: 1 x, 2 y, 4 z */
  qmb_real noise;  /* measurement std (m) */
} qmb_posfix;

/* a ground contact: a foot that can stand flat on the floor */
typedef struct qmb_contact_ {
  int body;
  qmb_real pos[3];  /* sole reference point in the body frame (m) */
  qmb_real quat[4]; /* sole frame in the body frame (z = sole normal, out of the foot) */
  int nfsr;         /* force sensors of this foot, 0..QMB_MAX_FSR_PER_CONTACT */
  int fsr[QMB_MAX_FSR_PER_CONTACT]; /* indices into qmb_input.fsr */
} qmb_contact;

/* solver settings and numerical hygiene */
typedef struct qmb_options_ {
  /* time */
  qmb_real dt_min;   /* s: a smaller dt is rejected (QMB_ERR_DT) */
  qmb_real dt_max;   /* s: a larger dt is rejected; gaps up to it are predicted in sub-steps */
  qmb_real dt_sub;   /* s: longest prediction sub-step */
  qmb_real imu_hold; /* s: an accelerometer sample drives the prediction of this
                        much of a step; earlier parts of a gap have the body's
                        unknown input (acc_std) instead */
  /* projection */
  qmb_real tol;       /* position projection: stop when the update changes by less (m, rad) */
  int max_iter;       /* 1..QMB_MAX_ITER position-projection iterations (bounded worst case; 2) */
  int max_lin;        /* 1..max_iter of them linearise and factor (the others: chord steps; 1) */
  qmb_real relin_rot; /* rad: a linearisation after the first only when the correction so
                         far turns a body (or the whole robot) by more (0: always) */
  int project_pos;    /* 1: project onto position constraints (paper sec. 6) */
  int project_vel;    /* 1: project onto motion constraints (eq. 32-35) */
  /* compliances: the variances of the constraint "measurements" */
  qmb_real comp_joint_pos;          /* joint position rows (m^2) */
  qmb_real comp_joint_rot;          /* joint orientation rows (rad^2): encoder noise, play */
  qmb_real comp_contact_pos;        /* contact anchor position rows (m^2) */
  qmb_real comp_contact_rot;        /* contact anchor orientation rows (rad^2) */
  qmb_real comp_joint_vel;          /* joint linear-velocity rows ((m/s)^2) */
  qmb_real comp_joint_angvel;       /* joint angular-velocity rows ((rad/s)^2), added to the
                                   variance of the encoder rates (enc_noise) */
  qmb_real comp_contact_vel;        /* foot zero-velocity rows ((m/s)^2) */
  qmb_real comp_contact_angvel;     /* foot zero-angular-velocity rows about the horizontal axes
                                   (the sole rolls: heel strike, toe-off) ((rad/s)^2) */
  qmb_real comp_contact_angvel_yaw; /* the row about the vertical (the sole pivots) ((rad/s)^2) */
  /* numerical hygiene */
  qmb_real pivot_warn;  /* Cholesky pivot below this (relative to the diagonal) flags SMALL_PIVOT */
  qmb_real var_min;     /* every state variance is kept >= this */
  qmb_real var_max_pos; /* position / orientation variance ceiling (m^2, rad^2) */
  qmb_real var_max_vel; /* velocity / angular-velocity variance ceiling */
  qmb_real ukf_kappa;   /* sigma-point spread: n + kappa (kappa >= 0; 0 = no centre weight) */
  /* input ranges */
  qmb_real enc_max;      /* |encoder| above this (rad) is rejected */
  qmb_real enc_rate_max; /* |encoder rate|, given or differenced, above this (rad/s) is rejected */
  qmb_real enc_noise;    /* encoder noise std (rad): the variance of differenced rates */
  qmb_real fsr_max;      /* |force-sensor reading| above this (N) is rejected */
  /* the root IMU's biases (random walks) */
  qmb_real gyro_bias_std0; /* rad/s at qmb_reset */
  qmb_real gyro_bias_walk; /* rad/s/sqrt(s) */
  qmb_real gyro_scale_std; /* relative: the root gyro's scale error (1 sigma), not estimated:
                              added to the reported angular velocities' covariance on its axes */
  qmb_real acc_bias_std0;  /* m/s^2 at qmb_reset */
  qmb_real acc_bias_walk;  /* m/s^2/sqrt(s) */
  /* contacts */
  qmb_real contact_on_frac;  /* touchdown: load above this fraction of the robot's weight */
  qmb_real contact_off_frac; /* lift-off: load below this fraction (< contact_on_frac) */
  qmb_real fsr_cell_max;     /* N: a cell at or above reads "saturated" (QMB_FAULT_FSR_SAT) */
  qmb_real fsr_zero_tau;     /* s: time constant of the zero tracking of an unloaded foot */
  qmb_real swing_height;     /* m: a sole this much above the other one is in swing */
  qmb_real swing_speed;      /* m/s: a sole moving faster relative to the other cannot touch down */
  qmb_real stuck_time;       /* s: contact against the kinematics this long -> QMB_FAULT_CONTACT */
  qmb_real anchor_pos_std0;  /* m: placement uncertainty of a new anchor (per axis) */
  qmb_real anchor_rot_std0;  /* rad */
  qmb_real slip_pos;         /* m/sqrt(s): horizontal random walk of a loaded anchor */
  qmb_real slip_z;           /* m/sqrt(s): vertical */
  qmb_real slip_tilt;        /* rad/sqrt(s): about the horizontal axes */
  qmb_real slip_yaw;         /* rad/sqrt(s): about the vertical */
  qmb_real acc_bias_learn_acc;  /* m/s^2: | |acc| - g | above which the acc bias is frozen */
  qmb_real acc_bias_learn_time; /* s it stays frozen after that */
  qmb_real gyro_bias_hold_time; /* s the root gyro's bias about its axis nearest the vertical
                                   stays frozen after the robot moved: a lift-off, a slip, or
                                   an encoder turned by more than still_enc (the kinematics'
                                   heading then errs like a bias; standing it is right; 0: off) */
  qmb_real still_enc;           /* rad: a joint turned this much from where it stood moves */
  qmb_real still_rate;          /* rad/s: standing still on its feet (no motion for
                                   gyro_bias_hold_time) the root turns within this (0: off) */
  qmb_real support_gap;         /* s without any contact after which the robot is not walking */
  qmb_real no_support_vel;      /* m/s: then its root velocity is 0 within this (0: off) */
  qmb_real no_support_acc;      /* m/s^2: and its specific force is gravity within this (0: off) */
  qmb_real fall_tilt;           /* rad: a quasi-static root tilted more has fallen (0: off) */
  qmb_real floor_tilt_std;      /* rad: a new foothold's tilt against the other foot's (0: free) */
  qmb_real floor_height_std;    /* m: its height against the other foot's (0: free) */
  qmb_real slip_gate;           /* chi^2 (3 dof) of a contact block above which it slipped */
  qmb_real slip_soften_vel;     /* a foot that slipped: its zero-velocity rows' compliance times
                                   this (>= 1; 1: off), as its sole may go on sliding */
  qmb_real slip_soften_angvel;  /* and its zero-angular-velocity rows' (>= 1): pivoting */
  qmb_real slip_soften_time;    /* s that lasts after the slip (ended by lift-off; 0: off) */
  /* the frame drift, added to the reported covariances (qmb_get_cov, qmb_get_body; README
   * "Consistency"): what the odometry's systematic errors (link lengths, heading creep) do to
   * the whole estimate, which no constraint sees; it changes no estimate (0: off) */
  qmb_real drift_scale_std;    /* relative scale error of the distance walked (1 sigma) */
  qmb_real drift_yaw_walk;     /* rad/sqrt(m): heading random walk over the distance walked */
  qmb_real drift_yaw_rate_std; /* rad/m: heading error per distance walked (a constant, 1 sigma) */
  qmb_real drift_grade_std;    /* m/m: height error per distance walked (a constant, 1 sigma) */
  qmb_real drift_stride;       /* m (> 0): the root's motion that counts as walked, from the
                                  last counted point (the torso's sway and the estimate's
                                  noise do not add up; a turn counts as the feet's arc) */
  qmb_real tilt_bias_std;      /* rad: the tilt's bias no sensor resolves (the IMU's mount, the
                                  encoders' offsets), a constant of the robot (1 sigma) */
  qmb_real vel_lag_std;        /* s: the reported velocities' lag behind the motion (the
                                  sensors' latencies the filter does not model), reported as a
                                  velocity error of lag x the root's acceleration (1 sigma,
                                  <= 1 s; 0: off) */
  qmb_real vel_noise_std;      /* m/s: the reported velocities' noise that no constraint sees
                                  (the joints' play, the links' flex), per axis (1 sigma,
                                  <= 10 m/s; 0: off) */
  qmb_real gyro_lead; /* s, 0..QMB_GYRO_LEAD_MAX: the root gyro's latency, by which the reported
                         angular velocities lead the estimate (qmb_set_gyro_lead, qmb_get_body;
                         the lead's noise is in the reported covariance) */
} qmb_options;

/* the largest gyro lead (s) */
#define QMB_GYRO_LEAD_MAX ((qmb_real)0.1)

/* the whole model */
typedef struct qmb_model_ {
  unsigned long config_tag; /* QMB_CONFIG_TAG of the headers the table was compiled
                               with; must equal the library's (the first field, so
                               its place never depends on the capacities) */
  const char *name;
  int nbody, njoint, nkin, nimu, nposfix, ncontact, nenc, nfsr;
  qmb_body body[QMB_MAX_BODIES];
  qmb_joint joint[QMB_MAX_JOINTS];
  qmb_kin kin[QMB_MAX_KIN];
  qmb_imu imu[QMB_MAX_IMUS];
  qmb_posfix posfix[QMB_MAX_POSFIX];
  qmb_contact contact[QMB_MAX_CONTACTS];
  qmb_real gravity[3]; /* m/s^2 in the world frame, e.g. (0, 0, -9.81) */
  qmb_options opt;
} qmb_model;

#endif /* QMB_MODEL_H */
