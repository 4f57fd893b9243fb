#include <math.h>
#include <stdio.h>
#include <string.h>

#include "sim_run.h"

/* sensor readings of the state in S->d (before latency) */
static void read_sensors(sim *S, double interval, const double fsr_true[SIM_NFSR],
                         sim_reading *now) {
  const mjData *d = S->d;
  double q[SIM_NJ];
  /* the encoders sit on the motor side of the transmission */
  for (int i = 0; i < SIM_NJ; i++) q[i] = d->sensordata[S->r.enc_adr[i]] + S->sv.defl[i];
  memset(now, 0, sizeof *now);
  sim_sensor_enc(&S->s, q, now->enc);
  sim_robot_acc(&S->r, d, S->acc_nominal);
  sim_sensor_acc(&S->s, S->acc_nominal, now->acc);
  sim_sensor_gyro(&S->s, d->sensordata + S->r.gyro_adr, interval, now->gyro, now->gyro_valid);
  sim_sensor_fsr(&S->s, fsr_true, now->fsr);
}

/* truth of every body and of the root frame (CSV) */
static void read_truth(sim *S, qmb_truth_t *tr, sim_csv_truth *ct, const double foot_force[2],
                       const int ncont[2]) {
  const mjModel *m = S->m;
  mjData *d = S->d;
  mj_subtreeVel(m, d);
  for (int b = 1; b < m->nbody; b++) {
    int i = b - 1;
    mjtNum v[6];
    mj_objectVelocity(m, d, mjOBJ_BODY, b, v, 0);
    mju_copy3(S->t_pos + 3 * i, d->xipos + 3 * b);
    mju_copy4(S->t_quat + 4 * i, d->xquat + 4 * b);
    mju_copy3(S->t_angvel + 3 * i, v);
    mju_copy3(S->t_vel + 3 * i, v + 3);
    mju_copy3(S->t_fpos + 3 * i, d->xpos + 3 * b);
  }
  tr->utime = S->utime;
  tr->seq = S->seq;
  tr->nbody = S->nbody;
  int t = S->r.torso;
  mju_copy3(tr->com, d->subtree_com + 3 * t);
  mju_copy3(tr->com_vel, d->subtree_linvel + 3 * t);
  tr->ncontact = 2;
  for (int s = 0; s < 2; s++) {
    tr->contact[s] = ncont[s] > 0 && foot_force[s] > 0.5;
    tr->contact_force[s] = foot_force[s];
  }
  /* the root frame: origin velocity (mjOBJ_XBODY), angular velocity, world axes */
  mjtNum v[6];
  mj_objectVelocity(m, d, mjOBJ_XBODY, t, v, 0);
  mju_copy3(ct->pos, d->xpos + 3 * t);
  mju_copy4(ct->quat, d->xquat + 4 * t);
  mju_copy3(ct->vel, v + 3);
  mju_copy3(ct->angvel, v);
  mju_copy3(ct->com, tr->com);
  mju_copy3(ct->comvel, tr->com_vel);
}

/* fall, tilt, stance changes, slip */
static void robot_status(sim *S, double t, const qmb_truth_t *tr, const double foot_force[2]) {
  const mjData *d = S->d;
  int tb = S->r.torso;
  double floor_z = 0;
  if (!S->flat_default)
    floor_z = sim_floor_height(&S->fl, S->m, d, d->xpos[3 * tb], d->xpos[3 * tb + 1]);
  double tz = d->xpos[3 * tb + 2] - floor_z;
  const double *xm = d->xmat + 9 * tb;
  double tilt = acos(fmin(1.0, fmax(-1.0, xm[8])));
  S->final_z = tz;
  if (tz < S->min_z) S->min_z = tz;
  if (tilt > S->max_tilt) S->max_tilt = tilt;
  if (S->t_fell < 0 && tz < S->o.fall_height) {
    S->t_fell = t;
    if (!S->o.quiet) fprintf(stderr, "qmb-sim: the robot fell at t = %.3f s\n", t);
  }
  const int8_t *c = tr->contact;
  int stance = c[0] && !c[1] ? 0 : (c[1] && !c[0] ? 1 : -1);
  if (stance >= 0 && stance != S->last_stance) {
    if (S->last_stance >= 0) S->stance_changes++;
    S->last_stance = stance;
  }
  double pos[2][3], yaw[2];
  for (int s = 0; s < 2; s++) sim_robot_sole(&S->r, d, s, pos[s], &yaw[s]);
  sim_slip_update(&S->slip, foot_force, (const double(*)[3])pos, yaw);
}

void sim_take_sample(sim *S, long k, long at) {
  const sim_options *o = &S->o;
  const double pdt = S->m->opt.timestep;
  double fsr_true[SIM_NFSR], foot_force[2];
  int ncont[2];
  sim_robot_fsr(&S->r, S->d, fsr_true, foot_force, ncont);
  /* the interval since the sample before (nominal: exactly dt) */
  double interval = S->prev_take_at < 0 || at - S->prev_take_at == S->nsub
                        ? o->dt
                        : (double)(at - S->prev_take_at) * pdt;
  S->prev_take_at = at;
  sim_reading now, out;
  read_sensors(S, interval, fsr_true, &now);
  sim_timing_delay(&S->tm, k, &now, &out);
  int dropped = sim_timing_dropped(&S->tm, k);
  S->taken++;

  S->seq = k;
  S->utime = at == k * (long)S->nsub ? (int64_t)llround((double)k * o->dt * 1e6)
                                     : (int64_t)llround((double)at * pdt * 1e6);
  S->est_count = 0;
  qmb_sensor_t sm;
  qmb_truth_t tr;
  sim_csv_truth ct;
  int8_t enc_valid[SIM_NJ], contact[2], gyro_valid[3];
  double cforce[2];
  memset(&sm, 0, sizeof sm);
  memset(&tr, 0, sizeof tr);
  tr.pos = S->r_pos;
  tr.quat = S->r_quat;
  tr.vel = S->r_vel;
  tr.angvel = S->r_angvel;
  tr.frame_pos = S->r_fpos;
  tr.contact = contact;
  tr.contact_force = cforce;
  read_truth(S, &tr, &ct, foot_force, ncont);
  double t = (double)S->utime * 1e-6;
  if (k == 0) S->x0[0] = tr.com[0], S->x0[1] = tr.com[1];
  robot_status(S, t, &tr, foot_force);
  if (S->trace) sim_trace_row(S, t, &tr, foot_force);
  if (k % lround(1.0 / o->dt) == 0) sim_publish_meta(S);
  if (dropped) {
    sim_drain(S);
    return;
  }

  sm.utime = S->utime;
  sm.seq = k;
  sm.dt = S->prev_pub_at < 0
              ? 0
              : (at - S->prev_pub_at == S->nsub ? o->dt : (double)(at - S->prev_pub_at) * pdt);
  sm.acc_valid = 1;
  memcpy(sm.acc, out.acc, sizeof sm.acc);
  memcpy(sm.gyro, out.gyro, sizeof sm.gyro);
  for (int i = 0; i < 3; i++) gyro_valid[i] = (int8_t)out.gyro_valid[i];
  memcpy(sm.gyro_valid, gyro_valid, sizeof gyro_valid);
  sm.nenc = SIM_NJ;
  sm.enc = out.enc;
  for (int i = 0; i < SIM_NJ; i++) enc_valid[i] = 1;
  sm.enc_valid = enc_valid;
  sm.nfsr = SIM_NFSR;
  sm.fsr = out.fsr;
  S->prev_pub_at = at;
  S->prev_pub_utime = S->utime;
  S->published++;
  sim_publish_sample(S, &sm, &tr, &ct);
}
