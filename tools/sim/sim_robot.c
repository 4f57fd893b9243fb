#include "sim_robot.h"
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *const enc_names[SIM_NJ] = {
    "HeadYaw",      "HeadPitch",      "LShoulderPitch", "LShoulderRoll", "LElbowYaw",
    "LElbowRoll",   "RShoulderPitch", "RShoulderRoll",  "RElbowYaw",     "RElbowRoll",
    "LHipYawPitch", "LHipRoll",       "LHipPitch",      "LKneePitch",    "LAnklePitch",
    "LAnkleRoll",   "RHipRoll",       "RHipPitch",      "RKneePitch",    "RAnklePitch",
    "RAnkleRoll"};

static const char *const fsr_names[SIM_NFSR] = {"fsr_l_fl", "fsr_l_fr", "fsr_l_rl", "fsr_l_rr",
                                                "fsr_r_fl", "fsr_r_fr", "fsr_r_rl", "fsr_r_rr"};

static int need(sim_robot *r, int id, const char *what) {
  if (id < 0) snprintf(r->err, sizeof r->err, "model has no %s", what);
  return id < 0;
}

/* the named bodies, geoms and sites: 0, or -1 with the first missing in r->err */
static int find_named(sim_robot *r, const mjModel *m) {
  int bad = 0;
  bad |= need(r, r->torso = mj_name2id(m, mjOBJ_BODY, "torso"), "body torso");
  bad |= need(r, r->foot_body[0] = mj_name2id(m, mjOBJ_BODY, "l_ankle"), "body l_ankle");
  bad |= need(r, r->foot_body[1] = mj_name2id(m, mjOBJ_BODY, "r_ankle"), "body r_ankle");
  bad |= need(r, r->foot_geom[0] = mj_name2id(m, mjOBJ_GEOM, "foot_l"), "geom foot_l");
  bad |= need(r, r->foot_geom[1] = mj_name2id(m, mjOBJ_GEOM, "foot_r"), "geom foot_r");
  bad |= need(r, r->imu_site = mj_name2id(m, mjOBJ_SITE, "imu"), "site imu");
  bad |= need(r, r->sole_site[0] = mj_name2id(m, mjOBJ_SITE, "sole_l"), "site sole_l");
  bad |= need(r, r->sole_site[1] = mj_name2id(m, mjOBJ_SITE, "sole_r"), "site sole_r");
  for (int i = 0; i < SIM_NFSR; i++)
    bad |= need(r, r->fsr_site[i] = mj_name2id(m, mjOBJ_SITE, fsr_names[i]), fsr_names[i]);
  return bad ? -1 : 0;
}

/* actuator i drives joint i, jointpos sensor i measures it; the IMU's
 * accelerometer and gyro: 0, or -1 with the reason in r->err */
static int find_actuators_sensors(sim_robot *r, const mjModel *m) {
  if (m->nu != SIM_NJ) {
    snprintf(r->err, sizeof r->err, "model has %d actuators, want %d", m->nu, SIM_NJ);
    return -1;
  }
  for (int i = 0; i < SIM_NJ; i++) {
    int j = mj_name2id(m, mjOBJ_JOINT, enc_names[i]);
    if (need(r, j, enc_names[i])) return -1;
    if (m->actuator_trnid[2 * i] != j) {
      snprintf(r->err, sizeof r->err, "actuator %d does not drive %s", i, enc_names[i]);
      return -1;
    }
    r->act_qadr[i] = m->jnt_qposadr[j];
    r->act_vadr[i] = m->jnt_dofadr[j];
    /* jointpos sensor i must measure joint i */
    if (i >= m->nsensor || m->sensor_type[i] != mjSENS_JOINTPOS || m->sensor_objid[i] != j) {
      snprintf(r->err, sizeof r->err, "sensor %d is not jointpos of %s", i, enc_names[i]);
      return -1;
    }
    r->enc_adr[i] = m->sensor_adr[i];
  }
  int rj = mj_name2id(m, mjOBJ_JOINT, "RHipYawPitch");
  if (need(r, rj, "joint RHipYawPitch")) return -1;
  r->rhyp_qadr = m->jnt_qposadr[rj];
  r->acc_adr = r->gyro_adr = -1;
  for (int i = 0; i < m->nsensor; i++) {
    if (m->sensor_type[i] == mjSENS_ACCELEROMETER && m->sensor_objid[i] == r->imu_site)
      r->acc_adr = m->sensor_adr[i];
    if (m->sensor_type[i] == mjSENS_GYRO && m->sensor_objid[i] == r->imu_site)
      r->gyro_adr = m->sensor_adr[i];
  }
  if (r->acc_adr < 0 || r->gyro_adr < 0) {
    snprintf(r->err, sizeof r->err, "no accelerometer/gyro on site imu");
    return -1;
  }
  return 0;
}

/* the legs' actuators, hip positions and segment lengths, the feet's FSR
 * rectangles: 0, or -1 with the missing body in r->err */
static int leg_geometry(sim_robot *r, const mjModel *m) {
  /* legs: actuator indices 10..15 left (HipYawPitch first), right has no HipYawPitch */
  for (int k = 0; k < 6; k++) r->leg_act[0][k] = 10 + k;
  r->leg_act[1][0] = 10;
  for (int k = 1; k < 6; k++) r->leg_act[1][k] = 15 + k;
  const char *pelvis[2] = {"LPelvis", "RPelvis"};
  for (int s = 0; s < 2; s++) {
    int b = mj_name2id(m, mjOBJ_BODY, pelvis[s]);
    if (need(r, b, pelvis[s])) return -1;
    for (int i = 0; i < 3; i++) r->hip[s][i] = m->body_pos[3 * b + i];
  }
  const char *tibn[2] = {"LTibia", "RTibia"}, *ankn[2] = {"LAnklePitch", "RAnklePitch"};
  for (int s = 0; s < 2; s++) {
    int tib = mj_name2id(m, mjOBJ_BODY, tibn[s]), ank = mj_name2id(m, mjOBJ_BODY, ankn[s]);
    if (need(r, tib, tibn[s]) || need(r, ank, ankn[s])) return -1;
    r->thigh[s] = -m->body_pos[3 * tib + 2];
    r->tibia[s] = -m->body_pos[3 * ank + 2];
  }
  /* FSR rectangle per foot, in the foot frame (site positions) */
  for (int s = 0; s < 2; s++) {
    for (int k = 0; k < 4; k++) {
      int id = r->fsr_site[4 * s + k];
      r->fsr_pos[s][k][0] = m->site_pos[3 * id];
      r->fsr_pos[s][k][1] = m->site_pos[3 * id + 1];
    }
    r->fsr_zero[s] = m->site_pos[3 * r->sole_site[s] + 2];
  }
  return 0;
}

int sim_robot_init(sim_robot *r, const mjModel *m) {
  memset(r, 0, sizeof *r);
  r->m = m;
  if (find_named(r, m) || find_actuators_sensors(r, m) || leg_geometry(r, m)) return -1;
  /* arms hanging at the sides, slightly bent; head straight */
  double arms[SIM_NJ] = {0, 0, 1.45, 0.2, -1.2, -0.45, 1.45, -0.2, 1.2, 0.45};
  memcpy(r->arm_pose, arms, sizeof arms);
  r->dk = mj_makeData(m);
  r->dn = mj_makeData(m);
  r->qacc = calloc((size_t)m->nv, sizeof *r->qacc);
  if (!r->dk || !r->dn || !r->qacc) {
    snprintf(r->err, sizeof r->err, "out of memory");
    sim_robot_free(r);
    return -1;
  }
  return 0;
}

void sim_robot_free(sim_robot *r) {
  if (r->dk) mj_deleteData(r->dk);
  if (r->dn) mj_deleteData(r->dn);
  free(r->qacc);
  r->dk = r->dn = NULL;
  r->qacc = NULL;
}

void sim_robot_acc(const sim_robot *r, const mjData *d, double f[3]) {
  const mjModel *m = r->m;
  mjData *dn = r->dn;
  mj_copyData(dn, m, d);
  mj_step(m, dn);
  for (int i = 0; i < m->nv; i++) r->qacc[i] = (dn->qvel[i] - d->qvel[i]) / m->opt.timestep;
  mj_copyData(dn, m, d);
  mju_copy(dn->qacc, r->qacc, m->nv);
  mj_rnePostConstraint(m, dn);
  double a[6];
  mj_objectAcceleration(m, dn, mjOBJ_SITE, r->imu_site, a, 1);
  mju_copy3(f, a + 3);
}

void sim_robot_set_state(const sim_robot *r, mjData *d, const double q[SIM_NJ],
                         const double torso[3]) {
  const mjModel *m = r->m;
  mju_copy(d->qpos, m->qpos0, m->nq);
  mju_zero(d->qvel, m->nv);
  /* free joint of the torso is joint 0: pos, quat */
  int fq = m->jnt_qposadr[m->body_jntadr[r->torso]];
  for (int i = 0; i < 3; i++) d->qpos[fq + i] = torso[i];
  double c = cos(0.5 * r->torso_pitch), s = sin(0.5 * r->torso_pitch);
  if (r->torso_yaw == 0) {
    d->qpos[fq + 3] = c;
    d->qpos[fq + 4] = 0;
    d->qpos[fq + 5] = s;
    d->qpos[fq + 6] = 0;
  } else { /* Rz(yaw) Ry(pitch) */
    double cy = cos(0.5 * r->torso_yaw), sy = sin(0.5 * r->torso_yaw);
    d->qpos[fq + 3] = cy * c;
    d->qpos[fq + 4] = -sy * s;
    d->qpos[fq + 5] = cy * s;
    d->qpos[fq + 6] = sy * c;
  }
  for (int i = 0; i < SIM_NJ; i++) d->qpos[r->act_qadr[i]] = q[i];
  d->qpos[r->rhyp_qadr] = q[10];
}

/* legs for the torso at p: feet flat with their yaws, torso Rz(yaw) Ry(pitch) */
static int legs_for_torso(sim_robot *r, const sim_walk_out *out, const double p[3],
                          double q[SIM_NJ]) {
  double cp = cos(r->torso_pitch), sp = sin(r->torso_pitch);
  int clamped = 0;
  double dyaw[2] = {out->foot_yaw[0] - r->torso_yaw, out->foot_yaw[1] - r->torso_yaw};
  if (dyaw[0] == 0 && dyaw[1] == 0 && r->torso_yaw == 0) {
    double rfoot[9] = {cp, 0, -sp, 0, 1, 0, sp, 0, cp}; /* Ry(pitch)' */
    for (int s = 0; s < 2; s++) {
      double d[3] = {out->ankle[s][0] - p[0], out->ankle[s][1] - p[1], out->ankle[s][2] - p[2]};
      double a[3];
      /* world -> torso: R' d with R = Ry(pitch) */
      a[0] = cp * d[0] - sp * d[2];
      a[1] = d[1];
      a[2] = sp * d[0] + cp * d[2];
      double ql[6];
      clamped += sim_leg_ik(r->hip[s], a, rfoot, r->thigh[s], r->tibia[s], ql);
      for (int k = (s == 0 ? 0 : 1); k < 6; k++) q[r->leg_act[s][k]] = ql[k];
    }
    return clamped;
  }
  /* world -> torso: Ry(pitch)' Rz(yaw)'; foot in the torso frame: Ry(pitch)' Rz(dyaw) */
  double cy = cos(r->torso_yaw), sy = sin(r->torso_yaw);
  double a[2][3], rf[2][9], ql[2][6];
  for (int s = 0; s < 2; s++) {
    double d[3] = {out->ankle[s][0] - p[0], out->ankle[s][1] - p[1], out->ankle[s][2] - p[2]};
    double e[3] = {cy * d[0] + sy * d[1], -sy * d[0] + cy * d[1], d[2]};
    a[s][0] = cp * e[0] - sp * e[2];
    a[s][1] = e[1];
    a[s][2] = sp * e[0] + cp * e[2];
    double c = cos(dyaw[s]), n = sin(dyaw[s]);
    double m[9] = {cp * c, -cp * n, -sp, n, c, 0, sp * c, -sp * n, cp};
    memcpy(rf[s], m, sizeof m);
  }
  clamped = sim_legs_ik((const double(*)[3])r->hip, (const double(*)[3])a, (const double(*)[9])rf,
                        r->thigh, r->tibia, r->leg_q_valid ? (const double(*)[6])r->leg_q : NULL,
                        ql, NULL);
  memcpy(r->leg_q, ql, sizeof r->leg_q);
  r->leg_q_valid = 1;
  q[r->leg_act[0][0]] = ql[0][0];
  for (int s = 0; s < 2; s++)
    for (int k = 1; k < 6; k++) q[r->leg_act[s][k]] = ql[s][k];
  return clamped;
}

int sim_robot_pose(sim_robot *r, const sim_walk_out *out, double q[SIM_NJ], double torso[3]) {
  const mjModel *m = r->m;
  mjData *dk = r->dk;
  int clamped = 0;
  for (int i = 0; i < SIM_NJ; i++) q[i] = r->arm_pose[i];
  r->torso_yaw = out->torso_yaw;
  /* start from the last torso position (or above the CoM reference) */
  double p[3];
  if (r->torso_cmd[2] > 0)
    mju_copy3(p, r->torso_cmd);
  else
    p[0] = out->com[0] - 0.01, p[1] = out->com[1], p[2] = out->com[2] + 0.03;
  /* fixed point: legs for the torso guess, CoM of that pose, move the torso;
     * the last pass only solves the legs for the final torso position */
  int done = 0;
  for (int it = 0; it < 16; it++) {
    clamped = legs_for_torso(r, out, p, q);
    if (done) break;
    sim_robot_set_state(r, dk, q, p);
    mj_kinematics(m, dk);
    mj_comPos(m, dk);
    /* moving the torso moves the CoM by ~0.8 of it (the feet stay) */
    const double *com = dk->subtree_com + 3 * r->torso;
    double e2 = 0;
    for (int i = 0; i < 3; i++) {
      double e = out->com[i] - com[i];
      p[i] += 1.2 * e;
      e2 += e * e;
    }
    done = e2 < 1e-16 || it == 14;
  }
  mju_copy3(torso, p);
  mju_copy3(r->torso_cmd, p);
  memcpy(r->q_cmd, q, sizeof r->q_cmd);
  return clamped;
}

void sim_robot_fsr(const sim_robot *r, const mjData *d, double fsr[SIM_NFSR], double foot_force[2],
                   int ncont[2]) {
  const mjModel *m = r->m;
  for (int i = 0; i < SIM_NFSR; i++) fsr[i] = 0;
  foot_force[0] = foot_force[1] = 0;
  ncont[0] = ncont[1] = 0;
  for (int c = 0; c < d->ncon; c++) {
    const mjContact *con = d->contact + c;
    int s = -1;
    if (con->geom1 == r->foot_geom[0] || con->geom2 == r->foot_geom[0])
      s = 0;
    else if (con->geom1 == r->foot_geom[1] || con->geom2 == r->foot_geom[1])
      s = 1;
    if (s < 0) continue;
    mjtNum f[6];
    mj_contactForce(m, d, c, f);
    double fn = f[0];
    if (fn <= 0) continue;
    ncont[s]++;
    foot_force[s] += fn;
    /* contact point in the foot frame */
    int b = r->foot_body[s];
    double rel[3], loc[3];
    mju_sub3(rel, con->pos, d->xpos + 3 * b);
    mju_mulMatTVec(loc, d->xmat + 9 * b, rel, 3, 3);
    /* FSR order per foot: fl, fr, rl, rr */
    const double(*P)[2] = r->fsr_pos[s];
    double xf = 0.5 * (P[0][0] + P[1][0]), xr = 0.5 * (P[2][0] + P[3][0]);
    double yl = 0.5 * (P[0][1] + P[2][1]), yr = 0.5 * (P[1][1] + P[3][1]);
    double u = (loc[0] - xr) / (xf - xr), v = (loc[1] - yr) / (yl - yr);
    u = u < 0 ? 0 : (u > 1 ? 1 : u);
    v = v < 0 ? 0 : (v > 1 ? 1 : v);
    fsr[4 * s + 0] += fn * u * v;
    fsr[4 * s + 1] += fn * u * (1 - v);
    fsr[4 * s + 2] += fn * (1 - u) * v;
    fsr[4 * s + 3] += fn * (1 - u) * (1 - v);
  }
}

void sim_robot_sole(const sim_robot *r, const mjData *d, int s, double pos[3], double *yaw) {
  int id = r->sole_site[s];
  const double *R = d->site_xmat + 9 * id;
  mju_copy3(pos, d->site_xpos + 3 * id);
  *yaw = atan2(R[3], R[0]);
}
