/* One qmb-sim run: its state, the set-up, the step loop and the outputs.
 *   sim_setup.c   models (nominal for the controller, perturbed for the physics), floor,
 *                 servos, sensors, the first pose and the settling before t = 0
 *   sim_loop.c    control steps, physics substeps, sample instants, impact, lock-step
 *   sim_sample.c  one sample: sensor readings (latency, loss) and the truth of its instant
 *   sim_output.c  LCM and its log, meta, dump, CSV, trace, summary, the drawn robot */
#ifndef QMB_SIM_RUN_H
#define QMB_SIM_RUN_H

#include <stdio.h>

#include <lcm/eventlog.h>
#include <lcm/lcm.h>
#include <mujoco/mujoco.h>

#include "qmb_sensor_t.h"
#include "qmb_truth_t.h"

#include "sim_csv.h"
#include "sim_floor.h"
#include "sim_options.h"
#include "sim_robot.h"
#include "sim_sensors.h"
#include "sim_servo.h"
#include "sim_slip.h"
#include "sim_timing.h"
#include "sim_walk.h"

typedef struct sim {
  sim_options o;
  mjModel *m;     /* the simulated robot and its floor (perturbed copy) */
  mjModel *m_nom; /* the nominal MJCF: what the walking controller knows */
  mjData *d;
  sim_robot r;           /* conventions on m: sensors, soles, FSRs */
  double acc_nominal[3]; /* the sample's accelerometer before its errors (sim_robot_acc) */
  sim_robot rc;          /* the controller's: IK and CoM on m_nom */
  sim_walk w;
  sim_sensors s;
  sim_servo sv;
  sim_floor fl;
  sim_timing tm;
  sim_slip slip;
  int nsub;              /* physics steps per control step */
  int flat_default;      /* the MJCF's floor unchanged (level, at z = 0) */
  double weight;         /* of the simulated robot (N) */
  double q_prev[SIM_NJ]; /* setpoint at the start of the control step (the last one applied) */
  double q_cmd[SIM_NJ];  /* the command for its end */
  sim_walk_out wo;       /* the walking output behind it */
  char options_str[4096];
  /* outputs */
  lcm_t *lcm;
  lcm_eventlog_t *log;
  FILE *dump, *trace, *csv;
  uint64_t dump_n;
  /* the sample being published */
  int64_t utime, seq;
  long prev_pub_at; /* physics step of the last published sample (-1: none) */
  int64_t prev_pub_utime;
  long prev_take_at; /* of the last sample taken */
  int est_count;     /* estimates for seq received */
  long est_total, est_rejected, lock_timeouts;
  /* message buffers */
  char **enc_name, **fsr_name, **body_name;
  int nbody; /* bodies in truth = m->nbody - 1 */
  double *t_pos, *t_quat, *t_vel, *t_angvel, *t_fpos;
  double **r_pos, **r_quat, **r_vel, **r_angvel, **r_fpos; /* row pointers for lcm */
  /* run status */
  long published, taken;
  double x0[2], min_z, max_tilt, t_fell, final_z;
  int stance_changes, last_stance;
  double track_sum2;
  long track_n;
  double wall0;
  int failed; /* MuJoCo warnings */
} sim;

/* set up everything from the command line; exits 2 on a bad command line or model */
void sim_setup(sim *S, int argc, char **argv);
/* the run; returns when every sample was taken or the physics failed */
void sim_loop(sim *S);
/* summary, files closed, everything freed; returns the exit code */
int sim_finish(sim *S);

/* one sample k at physics step `at` (the state of S->d is evaluated at its instant) */
void sim_take_sample(sim *S, long k, long at);

/* MuJoCo warnings reported through mju_user_warning */
extern int sim_mj_user_warnings;
/* sum of MuJoCo's warning counters */
int sim_warnings(const mjData *d);
/* wall-clock seconds (monotonic) */
double sim_wall_now(void);

/* outputs (sim_output.c) */
void sim_output_open(sim *S);
void sim_publish_meta(sim *S);
void sim_publish_sample(sim *S, const qmb_sensor_t *sm, const qmb_truth_t *tr,
                        const sim_csv_truth *ct);
void sim_trace_row(sim *S, double t, const qmb_truth_t *tr, const double force[2]);
void sim_lockstep_wait(sim *S);
void sim_drain(sim *S);
void sim_output_close(sim *S, const char *summary);
void sim_write_robot(const sim *S, const char *path);

#endif
