/* The simulated NAO in MuJoCo: names and indices of the model conventions
 * (see tools/models/nao.xml), whole-body pose from the walking output
 * (leg IK + CoM correction on a scratch mjData), FSR readings from the
 * contact forces, and ground-truth extraction. */
#ifndef QMB_SIM_ROBOT_H
#define QMB_SIM_ROBOT_H

#include <mujoco/mujoco.h>
#include "sim_sensors.h"
#include "sim_walk.h"

#define SIM_NJ 21 /* actuated joints = encoders = actuators, encoder order */

typedef struct sim_robot {
  const mjModel *m;
  mjData *dk;       /* scratch data for kinematics */
  mjData *dn;       /* scratch data for the next physics step (sim_robot_acc) */
  double *qacc;     /* nv: the accelerations that step realises */
  int torso;        /* body ids */
  int foot_body[2]; /* l_ankle, r_ankle */
  int foot_geom[2]; /* foot_l, foot_r */
  int imu_site;
  int fsr_site[SIM_NFSR];
  int sole_site[2];
  int act_qadr[SIM_NJ]; /* qpos address of actuator i's joint */
  int act_vadr[SIM_NJ];
  int rhyp_qadr;       /* RHipYawPitch (mimic joint) */
  int enc_adr[SIM_NJ]; /* sensordata address of jointpos sensor i */
  int acc_adr, gyro_adr;
  int leg_act[2][6];         /* actuator index of HipYawPitch..AnkleRoll per leg */
  double hip[2][3];          /* HipRoll/Pitch point, torso frame */
  double thigh[2], tibia[2]; /* link lengths per leg (m) */
  double fsr_pos[2][4][2];   /* FSR (x, y) in the foot frame */
  double fsr_zero[2];        /* z of the sole plane in the foot frame */
  double arm_pose[SIM_NJ];   /* default angles for head and arms */
  double torso_pitch;        /* commanded torso pitch (rad) */
  double torso_yaw;          /* commanded torso yaw (rad), set by sim_robot_pose */
  double q_cmd[SIM_NJ];      /* last command */
  double torso_cmd[3];       /* last commanded torso position */
  double leg_q[2][6];        /* last two-leg IK solution (warm start) */
  int leg_q_valid;
  char err[256];
} sim_robot;

/* 0 on success; otherwise r->err says which convention is missing */
int sim_robot_init(sim_robot *r, const mjModel *m);
void sim_robot_free(sim_robot *r);

/* joint angles (actuator order) and torso position realising the walking
 * output: feet at out->ankle (flat, yaws out->foot_yaw), torso upright (torso_pitch) with
 * yaw out->torso_yaw, whole-body CoM at out->com. Feet turned against the torso use the
 * two-leg IK with the shared HipYawPitch (sim_legs_ik), otherwise the analytic IK.
 * Returns the number of legs whose IK was clamped. */
int sim_robot_pose(sim_robot *r, const sim_walk_out *out, double q[SIM_NJ], double torso[3]);

/* put the robot in d at a pose (qpos of the joints, torso position, orientation from
 * torso_yaw and torso_pitch, zero velocity) */
void sim_robot_set_state(const sim_robot *r, mjData *d, const double q[SIM_NJ],
                         const double torso[3]);

/* The accelerometer's nominal reading f (the specific force at the IMU site,
 * site axes) at the state mj_forward evaluated in d, from the accelerations
 * the next physics step realises (the step run on a copy; its controls are
 * d's). MuJoCo's accelerometer sensor takes mj_forward's qacc = M^-1 f, but
 * its Euler step integrates the joints' damping implicitly, (M + h B)^-1 f:
 * that sensor reads an acceleration the simulated motion does not have. */
void sim_robot_acc(const sim_robot *r, const mjData *d, double f[3]);

/* FSR forces (N, message order fsr_l_fl .. fsr_r_rr) from the contact forces:
 * each contact's normal force is split bilinearly onto the four FSR points of
 * its foot, the contact point clamped into the FSR rectangle (so the sum is
 * kept and no reading is negative). foot_force = total normal force per foot,
 * ncont = contacts per foot. */
void sim_robot_fsr(const sim_robot *r, const mjData *d, double fsr[SIM_NFSR], double foot_force[2],
                   int ncont[2]);

/* sole frame of foot s (site sole_l / sole_r): position and yaw (rad) in the world */
void sim_robot_sole(const sim_robot *r, const mjData *d, int s, double pos[3], double *yaw);

#endif
