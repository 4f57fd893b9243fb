/* legodo.h - leg odometry: the kinematic baseline NAO teams run.
 *
 * Per step: the support foot from the force sensors (the more loaded foot,
 * switched when the other one carries more by a margin of the robot's weight;
 * each cell's zero tracked while its foot is clearly unloaded); the torso's
 * roll and pitch from a complementary filter of the IMU (gyro integration
 * pulled towards the accelerometer's gravity direction; the gyro bias learnt
 * while the torso stands still on its support foot); its yaw and its position from the forward
 * kinematics of the encoders with the support foot held where it was when it
 * became the support (recorded from the estimate of that step, height and tilt
 * put on the floor); velocities by differencing the kinematic positions,
 * low-passed; the angular velocity from the gyro on its axes and from the
 * kinematics on the others; the centre of mass from the model's masses
 * (qmb_kinematic_com). No covariance.
 *
 *   legodo lo;                                    caller-owned, no heap
 *   legodo_init(&lo, &qmb_model_nao, NULL);        NULL: default parameters
 *   legodo_reset(&lo, root_pos, root_quat, enc);   start pose
 *   every step: legodo_step(&lo, &in);             the same qmb_input as qmb_step
 *   legodo_get(&lo, &out);
 *
 * Uses only the model table and the kinematics of libqmb; no LCM, no MuJoCo,
 * nothing allocated, printed or exited. */
#ifndef LEGODO_H
#define LEGODO_H

#include "qmb/qmb.h"

#ifdef __cplusplus
extern "C" {
#endif

/* tuning (README.md: how each default was chosen) */
typedef struct legodo_params_ {
  double switch_margin;   /* support switches when the other foot's load exceeds the
                            support's by this fraction of the weight */
  double unloaded_frac;   /* a foot is clearly unloaded while its load is below this
                            fraction of the weight and the support carries the rest */
  double zero_tau;        /* s, time constant of a cell's zero while its foot is unloaded */
  double zero_max;        /* N, |zero| is kept below this (a stuck or broken cell) */
  double acc_gain;        /* 1/s, pull of the tilt towards the accelerometer's gravity */
  double acc_gate;        /* m/s^2: no pull while | |acc| - g | exceeds this */
  double acc_bias_gain;   /* 1/s^2, integral part of the pull: the gyro bias (0 = off) */
  double acc_comp;        /* 0..1: share of the torso's kinematic acceleration taken off the
                             accelerometer before its gravity direction is used */
  double acc_comp_cutoff; /* Hz, low-pass of that acceleration */
  double bias_tau;        /* s, time constant of the gyro bias while standing still */
  double bias_prior;      /* s of stillness the bias estimate so far counts as */
  double still_time;      /* s of stillness before the bias is learnt */
  double still_gyro;      /* rad/s: still while |gyro - bias| stays below this ... */
  double still_kin_rate;  /* rad/s ... the torso's kinematic rate (on its support foot)
                            below this (low-passed at still_cutoff) ... */
  double still_cutoff;    /* Hz */
  double still_acc;       /* m/s^2 ... and | |acc| - g | below this */
  double vel_cutoff;      /* Hz, low-pass of the differenced linear velocities */
  double angvel_cutoff;   /* Hz, low-pass of the differenced kinematic angular velocities */
  int level_anchor;       /* 1: a new support foot's anchor is put on the floor (the first
                            support's height) and levelled, heading kept */
  double gyro_lead;       /* s, 0..0.1: the gyro's latency; every body's angular velocity
                             leads by it on the gyro's axes (as qmb_set_gyro_lead) */
} legodo_params;

void legodo_default_params(legodo_params *p);

/* one body of the output (the model's estimated bodies, FK from the torso) */
typedef struct legodo_body_ {
  double pos[3];  /* centre of mass (m) */
  double quat[4]; /* body frame (w, x, y, z) */
  double vel[3];  /* centre-of-mass velocity (m/s), differenced and low-passed */
  double w[3];    /* angular velocity (rad/s) */
} legodo_body;

typedef struct legodo_ {
  const qmb_model *m;
  legodo_params p;
  int initialised;
  double weight; /* N */
  int imu_body;  /* -1: no IMU */

  /* inputs held */
  double enc[QMB_MAX_ENCODERS];
  double enc_prev[QMB_MAX_ENCODERS];
  double zero[QMB_MAX_FSR]; /* each cell's zero (N) */
  double load[QMB_MAX_CONTACTS];
  int load_valid[QMB_MAX_CONTACTS];

  /* support */
  int support;                          /* contact index, -1 before the first step */
  double anchor_pos[3], anchor_quat[4]; /* world pose of the support's sole */
  double gyro_prev[3]; /* the gyro's last accepted reading per axis (gyro_prev_ok) */
  unsigned gyro_prev_ok;
  double w_lead[3]; /* world, rad/s: the gyro lead of every body's angular velocity */
  double floor_z;
  int have_floor;

  /* kinematics relative to the torso frame (root at the origin, identity) */
  double sole_pos[QMB_MAX_CONTACTS][3], sole_quat[QMB_MAX_CONTACTS][4];
  double sole_quat_prev[QMB_MAX_CONTACTS][4];

  /* torso frame: position and orientation (the complementary filter) */
  double pos[3], quat[4];
  double gyro_bias[3]; /* IMU axes */
  double still_for;    /* s of stillness so far */
  double w_kin[3];     /* kinematic torso angular velocity, body axes, low-passed */
  double w_still[3];   /* the same for the stillness test */
  double acc_kin[3];   /* kinematic torso acceleration, world, low-passed */
  double vel_prev[3];

  /* outputs */
  legodo_body body[QMB_MAX_BODIES];
  double com[3], com_vel[3];
  double time;

  /* counters since reset */
  long steps, switches, refused, acc_gated, bias_updates, zero_updates;
  unsigned faults; /* QMB_FAULT_* bits of the last step (ACC, GYRO, ENC, FSR) */
} legodo;

/* the model needs one contact at least, and encoders for the legs; p NULL:
 * defaults. QMB_ERR_MODEL if the model is unusable, QMB_ERR_RANGE for a bad
 * parameter. */
qmb_status legodo_init(legodo *lo, const qmb_model *m, const legodo_params *p);

/* start at a torso frame pose with encoder angles (model order, NULL = 0);
 * the support is chosen at the first step */
qmb_status legodo_reset(legodo *lo, const qmb_real root_pos[3], const qmb_real root_quat[4],
                        const qmb_real *enc);

/* one step (in->dt > 0, finite; any gap length). QMB_ERR_DT or QMB_ERR_NOT_INIT
 * leave the state unchanged; QMB_WARN_INPUT when some value was skipped */
qmb_status legodo_step(legodo *lo, const qmb_input *in);

/* outputs of the last step: body 0 is the torso */
typedef struct legodo_out_ {
  double frame_pos[3]; /* torso frame origin (m) */
  int nbody;
  const legodo_body *body;
  double com[3], com_vel[3];
  int support; /* contact index of the support foot, -1 none */
  double load[QMB_MAX_CONTACTS];
  double gyro_bias[3];
  double w_lead[3]; /* add to every body's w: the gyro lead (p.gyro_lead; world, rad/s) */
} legodo_out;
void legodo_get(const legodo *lo, legodo_out *out);

#ifdef __cplusplus
}
#endif

#endif /* LEGODO_H */
