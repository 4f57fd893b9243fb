/* robot_run.c - the estimator on a robot nobody here wrote, in MuJoCo.
 *
 * Loads the robot (an MJCF, or the URDF as qmb-gen prepared it, given a floor
 * and box soles here), holds it in a scripted motion with PD joint torques
 * (qfrc_applied; damping through dof_damping, which MuJoCo integrates
 * implicitly), synthesises every control step the sensors the generated
 * table expects (IMU specific force and angular rate at the IMU in its axes,
 * the encoders in the table's order, one normal force per sole from MuJoCo's
 * contacts), runs qmb_reset at the true start pose and qmb_step every step,
 * and compares the estimate with MuJoCo's truth: root frame position and
 * orientation, whole-body centre of mass.
 *
 * Compiled once per robot: ROBOT is the table's name (qmb_model_ROBOT),
 * ROBOT_HEADER its header; the motion script is the one named as the table.
 *
 * Prints one summary line; exit 0 all checks passed, 1 a check failed or the
 * simulation could not run, 2 a bad command line.
 */
#include <getopt.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include <mujoco/mujoco.h>

#include <qmb/qmb.h>
#include "qmb_tool.h"
#include ROBOT_HEADER

#define CAT2_(a, b) a##b
#define CAT_(a, b) CAT2_(a, b)
#define TABLE CAT_(qmb_model_, ROBOT)
#define BODY_NAME CAT_(CAT_(qmb_model_, ROBOT), _body_name)
#define ENC_NAME CAT_(CAT_(qmb_model_, ROBOT), _enc_name)

#define DT 0.005   /* control step (s) */
#define NSUB 5     /* physics steps per control step */
#define SETTLE 1.0 /* s in the first pose before t = 0 (not estimated) */
#define MAX_STEPS 20000
#define PI 3.14159265358979323846

/* --- the motion script ----------------------------------------------------
 * reference angle of a hinge = qpos0 + base + squat s(t) + (sway w(t) +
 * shift_gain h(t)) sway + arms a(t) + twist r(t) + lift l(t) (rad); the
 * profiles and phases are below (motion_profiles). Sway > 0 moves the
 * pelvis to the left (+y); lift bends the left leg only. */
typedef struct {
  const char *joint;
  double base, squat, sway, arms, twist, lift;
} script_joint;

typedef struct {
  const char *label;
  double kp, kd, armature; /* PD gains (N m/rad, N m s/rad) and added armature */
  int unlimit;             /* 1: the sim ignores the model's joint ranges */
  double shift_gain;       /* the weight shift onto the right foot, in sways */
  const script_joint *j;
  int nj;
} script;

/* MuJoCo's humanoid: knee bent by 2a with hip and ankle pitch -a each (foot
 * flat); sway: both legs lean as a parallelogram (hip_x against ankle_x; the
 * ankle_x axis is tilted (1, 0, .5), hip_z takes back its yaw to first
 * order); abdomen twist; arms swing. The weight shift of the step is
 * limited by the hips' 5 degree abduction range; the humanoid falls after
 * the lift (it rocks over its stance foot): its tests stop at 7 s. */
static const script_joint humanoid_joints[] = {
    {"right_hip_y", -0.15, -0.3, 0, 0, 0, 0},   {"right_knee", -0.3, -0.6, 0, 0, 0, 0},
    {"right_ankle_y", -0.15, -0.3, 0, 0, 0, 0}, {"left_hip_y", -0.15, -0.3, 0, 0, 0, -0.2},
    {"left_knee", -0.3, -0.6, 0, 0, 0, -0.4},   {"left_ankle_y", -0.15, -0.3, 0, 0, 0, -0.2},
    {"right_hip_x", 0, 0, -0.025, 0, 0, 0},     {"left_hip_x", 0, 0, 0.025, 0, 0, 0},
    {"right_ankle_x", 0, 0, 0.028, 0, 0, 0},    {"left_ankle_x", 0, 0, 0.028, 0, 0, 0},
    {"right_hip_z", 0, 0, -0.0125, 0, 0, 0},    {"left_hip_z", 0, 0, 0.0125, 0, 0, 0},
    {"abdomen_z", 0, 0, 0, 0, 0.3, 0},          {"right_shoulder1", 0, 0, 0, 0.3, 0, 0},
    {"left_shoulder1", 0, 0, 0, -0.3, 0, 0},    {"right_elbow", 0, 0, 0, 0.24, 0, 0},
    {"left_elbow", 0, 0, 0, 0.24, 0, 0},
};
static const script humanoid_script = {"humanoid",
                                       2000,
                                       60,
                                       0,
                                       0,
                                       3,
                                       humanoid_joints,
                                       (int)(sizeof humanoid_joints / sizeof humanoid_joints[0])};

/* the OP3-like URDF: pitch chain per leg (left axes +y, right -y: mirrored
 * signs), sway by hip roll = ankle roll (exact parallelogram: both roll
 * axes are x), head and arms swing. (At kp 40 N m/rad it falls after the
 * lift; at 100 it steps.) */
static const script_joint op3_joints[] = {
    {"l_hip_pitch", -0.3, -0.3, 0, 0, 0, -0.3},
    {"l_knee", 0.6, 0.6, 0, 0, 0, 0.6},
    {"l_ank_pitch", 0.3, 0.3, 0, 0, 0, 0.3},
    {"r_hip_pitch", 0.3, 0.3, 0, 0, 0, 0},
    {"r_knee", -0.6, -0.6, 0, 0, 0, 0},
    {"r_ank_pitch", -0.3, -0.3, 0, 0, 0, 0},
    {"l_hip_roll", 0, 0, 0.12, 0, 0, 0},
    {"r_hip_roll", 0, 0, 0.12, 0, 0, 0},
    {"l_ank_roll", 0, 0, 0.12, 0, 0, 0},
    {"r_ank_roll", 0, 0, 0.12, 0, 0, 0},
    {"head_pan", 0, 0, 0, 0, 0.6, 0},
    {"head_tilt", 0, 0, 0, 0.3, 0, 0},
    {"l_sho_pitch", 0, 0, 0, 0.6, 0, 0},
    {"r_sho_pitch", 0, 0, 0, 0.6, 0, 0},
    {"l_sho_roll", 0, 0, 0, 0.3, 0, 0},
    {"r_sho_roll", 0, 0, 0, -0.3, 0, 0},
    {"l_el", 0, 0, 0, 0.4, 0, 0},
    {"r_el", 0, 0, 0, -0.4, 0, 0},
};
static const script op3_script = {
    "op3", 100, 2, 0.002, 1, 2.6, op3_joints, (int)(sizeof op3_joints / sizeof op3_joints[0])};

/* the script of a table: by its name */
static const script *const scripts[] = {&humanoid_script, &op3_script};

/* the phases (s from the start of the estimate); "upper" moves the upper
 * body only and has its own bounds (--upper-factor) */
enum { PH_STAND, PH_SQUAT, PH_SWAY, PH_UPPER, PH_SHIFT, PH_LIFT, PH_BACK, PH_END, NPHASE };
static const struct {
  const char *name;
  double t0;
} phases[NPHASE] = {{"stand", 0}, {"squat", 1},  {"sway", 3},   {"upper", 5},
                    {"shift", 7}, {"lift", 8.5}, {"back", 9.5}, {"stand2", 11}};
static int phase_of(double t) {
  int p = 0;
  while (p + 1 < NPHASE && t >= phases[p + 1].t0) p++;
  return p;
}

/* profiles: squat down and up, sway left and right, arms (two swings) and
 * twist, shift onto the right foot, lift the left foot, shift back */
enum { PR_SQUAT, PR_SWAY, PR_ARMS, PR_TWIST, PR_LIFT, NPROF };
static double arm_scale = 1; /* --arm-scale */
static void motion_profiles(double t, double p[NPROF]) {
  int ph = phase_of(t);
  double len = ph + 1 < NPHASE ? phases[ph + 1].t0 - phases[ph].t0 : 1;
  double u = (t - phases[ph].t0) / len;
  for (int i = 0; i < NPROF; i++) p[i] = 0;
  switch (ph) {
    case PH_SQUAT: p[PR_SQUAT] = 0.5 * (1 - cos(2 * PI * u)); break;
    case PH_SWAY: p[PR_SWAY] = sin(2 * PI * u); break;
    case PH_UPPER:
      p[PR_ARMS] = arm_scale * sin(4 * PI * u);
      p[PR_TWIST] = sin(2 * PI * u);
      break;
    case PH_SHIFT: p[PR_SWAY] = -0.5 * (1 - cos(PI * u)); break;
    case PH_LIFT: /* the foot is off the floor in the middle two thirds */
      p[PR_SWAY] = -1;
      if (u > 1.0 / 6 && u < 5.0 / 6) p[PR_LIFT] = 0.5 * (1 - cos(2 * PI * (u - 1.0 / 6) * 1.5));
      break;
    case PH_BACK: p[PR_SWAY] = -0.5 * (1 + cos(PI * u)); break;
    default: break;
  }
}

/* --- the simulated robot --------------------------------------------------- */
typedef struct {
  mjModel *m;
  mjData *d;
  mjData *dn; /* scratch: the next physics step (realized_acc) */
  const script *sc;
  int root;                      /* MuJoCo body of the table's root */
  int enc_jnt[QMB_MAX_ENCODERS]; /* MuJoCo joint of each encoder */
  int foot[QMB_MAX_CONTACTS];    /* MuJoCo body of each contact */
  int sj_jnt[64];                /* joints of the script */
  double weight;
} sim;

static int warnings_total(const mjData *d) {
  int n = 0;
  for (int i = 0; i < mjNWARNING; i++) n += d->warning[i].number;
  return n;
}

static char *read_file(const char *path) {
  FILE *f = fopen(path, "rb");
  long n;
  char *s;
  if (!f) qt_die("cannot read %s", path);
  if (fseek(f, 0, SEEK_END) != 0 || (n = ftell(f)) < 0 || fseek(f, 0, SEEK_SET) != 0)
    qt_die("cannot read %s", path);
  s = qt_calloc((size_t)n + 1, 1);
  if (fread(s, 1, (size_t)n, f) != (size_t)n) qt_die("cannot read %s", path);
  fclose(f);
  return s;
}

/* s with ins inserted after the end of the first tag that starts with tag */
static char *insert_after_tag(char *s, const char *tag, const char *ins) {
  char *p = strstr(s, tag), *r;
  size_t at;
  if (!p || !(p = strchr(p, '>'))) qt_die("scene: no %s in the converted model", tag);
  if (p[-1] == '/') qt_die("scene: %s is an empty element", tag);
  at = (size_t)(p + 1 - s);
  r = qt_calloc(strlen(s) + strlen(ins) + 1, 1);
  memcpy(r, s, at);
  strcpy(r + at, ins);
  strcat(r, s + at);
  free(s);
  return r;
}

/* A URDF as qmb-gen prepared it has no geometry (the estimator needs
 * inertials only): MuJoCo converts it to MJCF, which gets a floor and, at
 * every contact of the table, a box sole whose bottom face is the table's
 * sole plane (massless: the bodies keep their URDF inertials). */
static mjModel *load_urdf_scene(const char *path) {
  char err[1000] = "", tmp[] = "/tmp/qmb_robot_XXXXXX.xml", geom[512];
  mjModel *m = mj_loadXML(path, NULL, err, (int)sizeof err);
  char *xml;
  int fd;
  if (!m) qt_die("cannot load %s: %s", path, err);
  fd = mkstemps(tmp, 4);
  if (fd < 0) qt_die("cannot create a temporary file");
  close(fd);
  if (!mj_saveLastXML(tmp, m, err, (int)sizeof err)) qt_die("cannot convert %s: %s", path, err);
  mj_deleteModel(m);
  xml = read_file(tmp);
  /* MuJoCo's lower bounds, as qmb-gen loaded it: massless URDF links
   * between two joints (the conversion drops the compiler setting) */
  xml = insert_after_tag(xml, "<mujoco", "<compiler boundmass=\"1e-12\" boundinertia=\"1e-14\"/>");
  xml = insert_after_tag(xml, "<worldbody",
                         "<geom name=\"floor\" type=\"plane\" size=\"0 0 1\" condim=\"3\"/>");
  for (int c = 0; c < TABLE.ncontact; c++) {
    const qmb_contact *ct = &TABLE.contact[c];
    char tag[128];
    double h[3] = {0.06, 0.035, 0.005}, off[3] = {0, 0, h[2]}, ctr[3];
    qt_quat_rotate(ctr, ct->quat, off);
    for (int k = 0; k < 3; k++) ctr[k] += ct->pos[k];
    qt_path(tag, sizeof tag, "tag", "<body name=\"%s\"", BODY_NAME[ct->body]);
    qt_path(geom, sizeof geom, "geom",
            "<geom name=\"sole%d\" type=\"box\" size=\"%.17g %.17g %.17g\" pos=\"%.17g %.17g "
            "%.17g\" quat=\"%.17g %.17g %.17g %.17g\" mass=\"0\" condim=\"3\"/>",
            c, h[0], h[1], h[2], ctr[0], ctr[1], ctr[2], ct->quat[0], ct->quat[1], ct->quat[2],
            ct->quat[3]);
    xml = insert_after_tag(xml, tag, geom);
  }
  {
    FILE *f = fopen(tmp, "wb");
    if (!f || fputs(xml, f) < 0 || fclose(f) != 0) qt_die("cannot write %s", tmp);
  }
  free(xml);
  m = mj_loadXML(tmp, NULL, err, (int)sizeof err);
  unlink(tmp);
  if (!m) qt_die("cannot load the scene made from %s: %s", path, err);
  return m;
}

static void sim_open(sim *S, const char *path, const script *sc) {
  char err[1000] = "";
  size_t n = strlen(path);
  memset(S, 0, sizeof *S);
  S->sc = sc;
  if (n > 5 && strcmp(path + n - 5, ".urdf") == 0)
    S->m = load_urdf_scene(path);
  else if (!(S->m = mj_loadXML(path, NULL, err, (int)sizeof err)))
    qt_die("cannot load %s: %s", path, err);
  S->d = mj_makeData(S->m);
  S->dn = mj_makeData(S->m);
  if (!S->d || !S->dn) qt_die("mj_makeData failed");
  S->m->opt.timestep = DT / NSUB;
  /* the servos' damping and rotor inertia: hinges only (on the free joint
   * they would be forces from the world) */
  for (int j = 0; j < S->m->njnt; j++)
    if (S->m->jnt_type[j] == mjJNT_HINGE) {
      S->m->dof_damping[S->m->jnt_dofadr[j]] += sc->kd;
      S->m->dof_armature[S->m->jnt_dofadr[j]] += sc->armature;
    }
  if (sc->unlimit)
    for (int j = 0; j < S->m->njnt; j++) S->m->jnt_limited[j] = 0;
  S->root = mj_name2id(S->m, mjOBJ_BODY, BODY_NAME[0]);
  if (S->root <= 0 || S->m->body_jntnum[S->root] != 1 ||
      S->m->jnt_type[S->m->body_jntadr[S->root]] != mjJNT_FREE)
    qt_die("%s: the root %s is not a free body", path, BODY_NAME[0]);
  for (int i = 0; i < TABLE.nenc; i++) {
    int j = mj_name2id(S->m, mjOBJ_JOINT, ENC_NAME[i]);
    if (j < 0 || S->m->jnt_type[j] != mjJNT_HINGE)
      qt_die("%s: encoder %d: no hinge %s", path, i, ENC_NAME[i]);
    S->enc_jnt[i] = j;
  }
  for (int c = 0; c < TABLE.ncontact; c++) {
    S->foot[c] = mj_name2id(S->m, mjOBJ_BODY, BODY_NAME[TABLE.contact[c].body]);
    if (S->foot[c] <= 0) qt_die("%s: no foot body %s", path, BODY_NAME[TABLE.contact[c].body]);
  }
  if (sc->nj > 64) qt_die("script too long");
  for (int k = 0; k < sc->nj; k++) {
    int j = mj_name2id(S->m, mjOBJ_JOINT, sc->j[k].joint);
    if (j < 0 || S->m->jnt_type[j] != mjJNT_HINGE) qt_die("script: no hinge %s", sc->j[k].joint);
    S->sj_jnt[k] = j;
  }
  /* the simulated robot is the table's robot */
  {
    double mt = 0, ms = 0;
    for (int b = 0; b < TABLE.nbody; b++) mt += TABLE.body[b].mass;
    for (int k = 0; k < TABLE.nkin; k++) mt += TABLE.kin[k].mass;
    for (int b = 1; b < S->m->nbody; b++)
      if (S->m->body_rootid[b] == S->root) ms += S->m->body_mass[b];
    if (fabs(mt - ms) > 1e-6 * mt) qt_die("sim mass %.9g kg, table %.9g kg", ms, mt);
    S->weight = ms * 9.81;
  }
}

/* the reference angle of every hinge at time t (relative to qpos0) */
static void reference(const sim *S, double t, double *ref) {
  const mjModel *m = S->m;
  double p[NPROF];
  for (int j = 0; j < m->njnt; j++)
    if (m->jnt_type[j] == mjJNT_HINGE) ref[j] = m->qpos0[m->jnt_qposadr[j]];
  motion_profiles(t, p);
  for (int k = 0; k < S->sc->nj; k++) {
    const script_joint *sj = &S->sc->j[k];
    ref[S->sj_jnt[k]] += sj->base + sj->squat * p[PR_SQUAT] + sj->arms * p[PR_ARMS] +
                         sj->twist * p[PR_TWIST] + sj->lift * p[PR_LIFT] +
                         sj->sway * p[PR_SWAY] * (phase_of(t) >= PH_SHIFT ? S->sc->shift_gain : 1);
  }
}

static void apply_pd(sim *S, const double *ref) {
  const mjModel *m = S->m;
  mju_zero(S->d->qfrc_applied, m->nv);
  for (int j = 0; j < m->njnt; j++)
    if (m->jnt_type[j] == mjJNT_HINGE)
      S->d->qfrc_applied[m->jnt_dofadr[j]] = S->sc->kp * (ref[j] - S->d->qpos[m->jnt_qposadr[j]]);
}

/* first pose: the reference at t = 0, the root upright with the lowest sole
 * 1 mm above the floor */
static void first_pose(sim *S, double *ref) {
  mjModel *m = S->m;
  mjData *d = S->d;
  int a = m->jnt_qposadr[m->body_jntadr[S->root]];
  double zmin = 1e9;
  reference(S, 0, ref);
  mju_copy(d->qpos, m->qpos0, m->nq);
  for (int j = 0; j < m->njnt; j++)
    if (m->jnt_type[j] == mjJNT_HINGE) d->qpos[m->jnt_qposadr[j]] = ref[j];
  d->qpos[a + 3] = 1;
  d->qpos[a + 4] = d->qpos[a + 5] = d->qpos[a + 6] = 0;
  mj_kinematics(m, d);
  for (int c = 0; c < TABLE.ncontact; c++) {
    double w[3];
    mju_rotVecMat(w, TABLE.contact[c].pos, d->xmat + 9 * S->foot[c]);
    if (d->xpos[3 * S->foot[c] + 2] + w[2] < zmin) zmin = d->xpos[3 * S->foot[c] + 2] + w[2];
  }
  d->qpos[a + 2] += 0.001 - zmin;
  mju_zero(d->qvel, m->nv);
}

/* the accelerations the integrator realises from the state mj_forward
 * evaluated (the next physics step, on a copy), and from them cacc
 * (mj_rnePostConstraint): what an accelerometer on the simulated robot
 * would feel. mj_forward's qacc is M^-1 f, but MuJoCo 2.2's Euler step
 * integrates the joints' damping implicitly, (M + h B)^-1 f: with the
 * damping of these servos (60 N m s/rad on the humanoid, h = 1 ms) the two
 * differ by up to 0.35 m/s^2 at the torso while the arms swing, an
 * accelerometer the motion does not match. */
static void realized_acc(sim *S) {
  const mjModel *m = S->m;
  mjData *d = S->d, *dn = S->dn;
  mj_copyData(dn, m, d);
  mj_step(m, dn);
  for (int i = 0; i < m->nv; i++) d->qacc[i] = (dn->qvel[i] - d->qvel[i]) / m->opt.timestep;
  mj_rnePostConstraint(m, d);
}

/* the sensors at the state mj_forward evaluated (+ realized_acc) */
static void sensors(const sim *S, qmb_input *in, const double fsr_scale[QMB_MAX_CONTACTS],
                    const double fsr_offset[QMB_MAX_CONTACTS], double force[QMB_MAX_CONTACTS]) {
  const mjModel *m = S->m;
  const mjData *d = S->d;
  const qmb_imu *imu = &TABLE.imu[0];
  int b = mj_name2id(m, mjOBJ_BODY, BODY_NAME[imu->body]);
  double acc[6], vel[6], r[3], a[3], t1[3], t2[3], bq[4], sq[4];
  /* world-frame spatial motion of the IMU's body at its frame origin */
  mj_objectAcceleration(m, d, mjOBJ_XBODY, b, acc, 0);
  mj_objectVelocity(m, d, mjOBJ_XBODY, b, vel, 0);
  mju_copy4(bq, d->xquat + 4 * b);
  qt_quat_rotate(r, bq, imu->pos);
  /* at the IMU: a + alpha x r + w x (w x r); acc already holds -g */
  mju_cross(t1, acc, r);
  mju_cross(t2, vel, r);
  mju_cross(a, vel, t2);
  for (int k = 0; k < 3; k++) a[k] += acc[3 + k] + t1[k];
  qt_quat_mul(sq, bq, imu->quat);
  in->imu[0].acc_valid = imu->has_acc;
  qt_quat_rotate_inv(in->imu[0].acc, sq, a);
  in->imu[0].gyro_valid = imu->gyro_axes;
  qt_quat_rotate_inv(in->imu[0].gyro, sq, vel);
  in->enc_n = TABLE.nenc;
  for (int i = 0; i < TABLE.nenc; i++) {
    in->enc[i] = d->qpos[m->jnt_qposadr[S->enc_jnt[i]]];
    in->enc_valid[i] = 1;
  }
  in->fsr_n = TABLE.nfsr;
  for (int c = 0; c < TABLE.ncontact; c++) {
    double f = 0, f6[6];
    for (int i = 0; i < d->ncon; i++) {
      int b1 = m->geom_bodyid[d->contact[i].geom1], b2 = m->geom_bodyid[d->contact[i].geom2];
      if (b1 != S->foot[c] && b2 != S->foot[c]) continue;
      mj_contactForce(m, d, i, f6);
      f += f6[0];
    }
    /* one normal force per foot (the table's contacts have one sensor) */
    force[c] = f;
    in->fsr[TABLE.contact[c].fsr[0]] = f * fsr_scale[c] + fsr_offset[c];
    in->fsr_valid[TABLE.contact[c].fsr[0]] = 1;
  }
}

static int finite_n(const qmb_real *v, int n) {
  for (int i = 0; i < n; i++)
    if (!isfinite(v[i])) return 0;
  return 1;
}

static int cmp_double(const void *a, const void *b) {
  double x = *(const double *)a, y = *(const double *)b;
  return (x > y) - (x < y);
}

static double now_s(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void usage(FILE *f) {
  fprintf(
      f,
      "usage: %s --model FILE [options]\n"
      "  --model FILE        the robot: MJCF, or the URDF qmb-gen prepared "
      "(qmb_model_*_prepared.urdf)\n"
      "  --duration S        seconds estimated (default 7: stand, squat, sway, upper body; 12: the "
      "whole script)\n"
      "  --max-pos-err M     bound on the root position error while both feet are loaded (m)\n"
      "  --max-tilt-err DEG  bound on the root tilt error (deg)\n"
      "  --max-yaw-err DEG   bound on the root yaw error (deg)\n"
      "  --max-com-err M     bound on the CoM error (m)\n"
      "  --upper-factor F    the bounds of the upper-body phase are F times these (default 1)\n"
      "  --single-pos-err M  bound on the root position error in single support (m, default 0.05)\n"
      "  --csv FILE          per-step truth and errors\n"
      "fault injection (for the tests that must fail):\n"
      "  --flip-encoder I    negate encoder I's reading\n"
      "  --enc-gain G        multiply every encoder reading by G\n"
      "  --acc-bias B        add B (m/s^2) to every accelerometer axis\n"
      "  --gyro-bias B       add B (rad/s) to every gyro axis\n"
      "  --fsr-scale C:S     scale contact C's force reading by S\n"
      "  --fsr-offset C:N    add N newtons to contact C's force reading\n"
      "  --bad-dt-step K     give step K dt = 0 (the library must refuse it)\n",
      qt_prog());
}

/* the command line */
typedef struct {
  const char *model, *csv_path;
  double duration, max_pos, max_tilt, max_yaw, max_com, upper_factor, max_single;
  double fsr_scale[QMB_MAX_CONTACTS], fsr_offset[QMB_MAX_CONTACTS];
  double enc_gain, acc_bias, gyro_bias;
  int flip, bad_dt;
} run_opts;

/* --fsr-scale / --fsr-offset C:V */
static void parse_fsr(run_opts *o, int c, char *arg) {
  const char *opt = c == 's' ? "--fsr-scale" : "--fsr-offset";
  char *colon = strchr(arg, ':');
  if (!colon) qt_usage_error("%s: expected C:V, got '%s'", opt, arg);
  *colon = 0;
  int ci = qt_opt_int(opt, arg, 0, TABLE.ncontact - 1);
  if (c == 's')
    o->fsr_scale[ci] = qt_opt_double(opt, colon + 1, 0, 100);
  else
    o->fsr_offset[ci] = qt_opt_double(opt, colon + 1, -1000, 1000);
}

static void parse_args(int argc, char **argv, run_opts *o) {
  static const struct option lo[] = {{"model", 1, 0, 'm'},
                                     {"duration", 1, 0, 'd'},
                                     {"max-pos-err", 1, 0, 'p'},
                                     {"max-tilt-err", 1, 0, 't'},
                                     {"max-yaw-err", 1, 0, 'y'},
                                     {"max-com-err", 1, 0, 'c'},
                                     {"csv", 1, 0, 'o'},
                                     {"flip-encoder", 1, 0, 'f'},
                                     {"fsr-scale", 1, 0, 's'},
                                     {"fsr-offset", 1, 0, 'F'},
                                     {"bad-dt-step", 1, 0, 'b'},
                                     {"arm-scale", 1, 0, 'a'},
                                     {"enc-gain", 1, 0, 'e'},
                                     {"acc-bias", 1, 0, 'A'},
                                     {"gyro-bias", 1, 0, 'G'},
                                     {"upper-factor", 1, 0, 'u'},
                                     {"single-pos-err", 1, 0, 'g'},
                                     {"help", 0, 0, 'h'},
                                     {0, 0, 0, 0}};
  *o = (run_opts){.duration = 12.5,
                  .max_pos = 0.01,
                  .max_tilt = 1,
                  .max_yaw = 1,
                  .max_com = 0.01,
                  .upper_factor = 1,
                  .max_single = 0.05,
                  .enc_gain = 1,
                  .flip = -1,
                  .bad_dt = -1};
  for (int c = 0; c < QMB_MAX_CONTACTS; c++) o->fsr_scale[c] = 1, o->fsr_offset[c] = 0;
  for (int c; (c = getopt_long(argc, argv, "", lo, NULL)) != -1;) {
    switch (c) {
      case 'm': o->model = optarg; break;
      case 'd': o->duration = qt_opt_double("--duration", optarg, 0.1, MAX_STEPS * DT); break;
      case 'p': o->max_pos = qt_opt_double("--max-pos-err", optarg, 0, 100); break;
      case 't': o->max_tilt = qt_opt_double("--max-tilt-err", optarg, 0, 180); break;
      case 'y': o->max_yaw = qt_opt_double("--max-yaw-err", optarg, 0, 180); break;
      case 'c': o->max_com = qt_opt_double("--max-com-err", optarg, 0, 100); break;
      case 'o': o->csv_path = optarg; break;
      case 'u': o->upper_factor = qt_opt_double("--upper-factor", optarg, 1, 1000); break;
      case 'g': o->max_single = qt_opt_double("--single-pos-err", optarg, 0, 100); break;
      case 'e': o->enc_gain = qt_opt_double("--enc-gain", optarg, 0.5, 2); break;
      case 'A': o->acc_bias = qt_opt_double("--acc-bias", optarg, -10, 10); break;
      case 'G': o->gyro_bias = qt_opt_double("--gyro-bias", optarg, -10, 10); break;
      case 'a': arm_scale = qt_opt_double("--arm-scale", optarg, 0, 10); break;
      case 'f': o->flip = qt_opt_int("--flip-encoder", optarg, 0, TABLE.nenc - 1); break;
      case 'b': o->bad_dt = qt_opt_int("--bad-dt-step", optarg, 0, MAX_STEPS - 1); break;
      case 's':
      case 'F': parse_fsr(o, c, optarg); break;
      case 'h': usage(stdout); exit(0);
      default: usage(stderr); exit(2);
    }
  }
  if (optind != argc) qt_usage_error("unexpected argument '%s'", argv[optind]);
  if (!o->model) qt_usage_error("--model is required");
}

/* the sensors of step k with the command line's faults: a flipped
 * encoder, an encoder gain, IMU biases */
static void perturb(const run_opts *o, qmb_input *in) {
  if (o->flip >= 0) in->enc[o->flip] = -in->enc[o->flip];
  for (int i = 0; i < TABLE.nenc; i++) in->enc[i] *= o->enc_gain;
  for (int i = 0; i < 3; i++) {
    in->imu[0].acc[i] += o->acc_bias;
    in->imu[0].gyro[i] += o->gyro_bias;
  }
}

/* what the run found, step by step */
typedef struct {
  int nstep, nbad_status, first_bad, nnonfinite, nboth, nsingle, nboth_noncontact, nair_contact;
  int nbias; /* steps with QMB_FAULT_BIAS: an IMU bias held at its bound */
  /* per phase: max root position error with both feet loaded, in single
   * support, tilt, yaw, CoM error */
  double e[NPHASE][5], zmin, zmax, ttilt, ba_max;
  double est_contact_frac[QMB_MAX_CONTACTS];
} tally;

/* one step's errors against MuJoCo's truth (root frame pose rp, rq, CoM) */
typedef struct {
  double ep, ec, etilt, eyaw;
  int finite;
} step_err;

static step_err step_errors(const qmb_data *est, const double rp[3], const double rq[4],
                            const double com_true[3]) {
  step_err r = {0, 0, 0, 0, 1};
  qmb_body_out root;
  qmb_real com[3], comv[3];
  for (int b = 0; b < TABLE.nbody; b++) {
    qmb_body_out o;
    qmb_get_body(&TABLE, est, b, &o);
    r.finite &= finite_n(o.x.p, 3) && finite_n(o.x.q, 4) && finite_n(o.x.v, 3) &&
                finite_n(o.x.w, 3) && finite_n(o.frame_pos, 3) && finite_n(o.std, QMB_NX);
  }
  qmb_get_body(&TABLE, est, 0, &root);
  qmb_get_com(est, com, comv);
  r.finite &= finite_n(com, 3) && finite_n(comv, 3);
  double eq[4];
  for (int i = 0; i < 3; i++) {
    r.ep += (root.frame_pos[i] - rp[i]) * (root.frame_pos[i] - rp[i]);
    r.ec += (com[i] - com_true[i]) * (com[i] - com_true[i]);
  }
  r.ep = sqrt(r.ep);
  r.ec = sqrt(r.ec);
  for (int i = 0; i < 4; i++) eq[i] = root.x.q[i];
  r.etilt = qt_tilt_between(eq, rq) * 180 / PI;
  r.eyaw = fabs(remainder(qt_quat_yaw(eq) - qt_quat_yaw(rq), 2 * PI)) * 180 / PI;
  return r;
}

/* one step into the tally: its errors by phase and support (MuJoCo's
 * truth: a sole carrying > 10 % of the weight is loaded), the contacts */
static void tally_step(tally *tl, const sim *S, const qmb_data *est, double t, const double *force,
                       const step_err *r, const double rp[3], const double rq[4]) {
  int both = 1;
  for (int cc = 0; cc < TABLE.ncontact; cc++) {
    both &= force[cc] > 0.1 * S->weight;
    tl->est_contact_frac[cc] += est->contact_active[cc] ? 1.0 / tl->nstep : 0;
  }
  int ph = phase_of(t), nloaded = 0;
  for (int cc = 0; cc < TABLE.ncontact; cc++) nloaded += force[cc] > 0.1 * S->weight;
  if (both) {
    tl->nboth++;
    if (r->ep > tl->e[ph][0]) tl->e[ph][0] = r->ep;
    for (int cc = 0; cc < TABLE.ncontact; cc++)
      if (!est->contact_active[cc]) {
        tl->nboth_noncontact++;
        break;
      }
  } else if (nloaded == 1) {
    tl->nsingle++;
    /* a foot in the air (MuJoCo: no contact force) is not a contact */
    for (int cc = 0; cc < TABLE.ncontact; cc++)
      tl->nair_contact += force[cc] == 0 && est->contact_active[cc];
    if (r->ep > tl->e[ph][1]) tl->e[ph][1] = r->ep;
  }
  if (r->etilt > tl->e[ph][2]) tl->e[ph][2] = r->etilt;
  if (r->eyaw > tl->e[ph][3]) tl->e[ph][3] = r->eyaw;
  if (r->ec > tl->e[ph][4]) tl->e[ph][4] = r->ec;
  static const double level[4] = {1, 0, 0, 0};
  double tt = qt_tilt_between(rq, level);
  if (tt > tl->ttilt) tl->ttilt = tt;
  for (int i = 0; i < 3; i++)
    if (fabs(est->acc_bias[i]) > tl->ba_max) tl->ba_max = fabs(est->acc_bias[i]);
  if (rp[2] < tl->zmin) tl->zmin = rp[2];
  if (rp[2] > tl->zmax) tl->zmax = rp[2];
}

/* the physics steps of one control step from t; the reference moves every
 * physics step: a reference held for a control step would jerk the joints
 * at every sample instant */
static void advance(sim *S, double t, double *ref) {
  for (int s = 0; s < NSUB; s++) {
    if (s) {
      reference(S, t + s * DT / NSUB, ref);
      apply_pd(S, ref);
    }
    mj_step(S->m, S->d);
  }
}

/* the estimate: qmb_reset at the true start, qmb_step every control step,
 * tallied (and written to csv, NULL: not); tstep the wall-clock per step */
static void run_estimate(sim *S, const run_opts *o, double *ref, FILE *csv, double *tstep,
                         tally *tl) {
  static qmb_data est;
  mjData *d = S->d;
  for (int k = 0; k < tl->nstep; k++) {
    double t = k * DT;
    qmb_input in;
    double force[QMB_MAX_CONTACTS] = {0};
    reference(S, t, ref);
    apply_pd(S, ref);
    mj_forward(S->m, d);
    realized_acc(S);
    qmb_input_clear(&in, k == o->bad_dt ? 0 : DT);
    sensors(S, &in, o->fsr_scale, o->fsr_offset, force);
    perturb(o, &in);
    double rp[3], rq[4], com_true[3];
    mju_copy3(rp, d->xpos + 3 * S->root);
    mju_copy4(rq, d->xquat + 4 * S->root);
    mju_copy3(com_true, d->subtree_com + 3 * S->root);
    if (k == 0) {
      qmb_real p[3], q[4], enc[QMB_MAX_ENCODERS];
      for (int i = 0; i < 3; i++) p[i] = rp[i];
      for (int i = 0; i < 4; i++) q[i] = rq[i];
      for (int i = 0; i < TABLE.nenc; i++) enc[i] = in.enc[i];
      if (qmb_reset(&TABLE, &est, p, q, enc) != QMB_OK) qt_die("qmb_reset refused the start pose");
    }
    double t0 = now_s();
    qmb_status st = qmb_step(&TABLE, &est, &in);
    tstep[k] = now_s() - t0;
    if (st < 0) {
      tl->nbad_status++;
      if (tl->first_bad < 0) tl->first_bad = k;
    }
    step_err r = step_errors(&est, rp, rq, com_true);
    if (!r.finite) tl->nnonfinite++;
    if (est.faults & QMB_FAULT_BIAS) tl->nbias++;
    tally_step(tl, S, &est, t, force, &r, rp, rq);
    if (csv)
      fprintf(csv, "%.3f,%d,%d,%d,%.4f,%.4f,%.6f,%.6f,%.6f,%.6e,%.6e,%.6e,%.6e,%.2f\n", t, (int)st,
              est.contact_active[0], TABLE.ncontact > 1 ? est.contact_active[1] : 0, force[0],
              force[1], rp[0], rp[1], rp[2], r.ep, r.etilt, r.eyaw, r.ec, tstep[k] * 1e6);
    advance(S, t, ref);
  }
}

/* the checks: every failed one appended to why (empty: all passed); all[i]
 * the largest error i over the phases */
static void checks(const run_opts *o, const tally *tl, const mjData *d, char *why, size_t cap,
                   double all[5]) {
  size_t wl = 0;
  why[0] = 0;
#define FAIL(...) wl += (size_t)snprintf(why + wl, wl < cap ? cap - wl : 0, __VA_ARGS__)
  if (warnings_total(d)) FAIL(" mujoco-warnings=%d", warnings_total(d));
  if (tl->nnonfinite) FAIL(" nonfinite-steps=%d", tl->nnonfinite);
  if (tl->nbad_status) FAIL(" refused-steps=%d(first %d)", tl->nbad_status, tl->first_bad);
  /* the robot did what the script says: no fall, both feet loaded most of
   * the time, a foot lifted when the script lifts one */
  if (tl->ttilt > 20 * PI / 180 || tl->zmin < 0.8 * tl->zmax)
    FAIL(" fell(tilt %.3g deg)", tl->ttilt * 180 / PI);
  if (tl->nboth < tl->nstep / 2) FAIL(" both-feet-loaded-only=%d/%d", tl->nboth, tl->nstep);
  if (o->duration > phases[PH_BACK].t0 && tl->nsingle < (int)(0.5 / DT))
    FAIL(" single-support-only=%d", tl->nsingle);
  for (int i = 0; i < 5; i++) all[i] = 0;
  for (int ph = 0; ph < NPHASE; ph++) {
    const double *e = tl->e[ph];
    double f = ph == PH_UPPER ? o->upper_factor : 1;
    const char *n = phases[ph].name;
    if (e[0] > f * o->max_pos) FAIL(" %s:pos-err=%.4g>%.4g", n, e[0], f * o->max_pos);
    if (e[1] > f * o->max_single) FAIL(" %s:single-pos-err=%.4g>%.4g", n, e[1], f * o->max_single);
    if (e[2] > f * o->max_tilt) FAIL(" %s:tilt-err=%.3g>%.3g", n, e[2], f * o->max_tilt);
    if (e[3] > f * o->max_yaw) FAIL(" %s:yaw-err=%.3g>%.3g", n, e[3], f * o->max_yaw);
    if (e[4] > f * o->max_com) FAIL(" %s:com-err=%.4g>%.4g", n, e[4], f * o->max_com);
    for (int i = 0; i < 5; i++)
      if (e[i] > all[i]) all[i] = e[i];
  }
  if (tl->nboth_noncontact) FAIL(" loaded-without-contact-steps=%d", tl->nboth_noncontact);
  if (tl->nair_contact) FAIL(" contact-in-the-air-steps=%d", tl->nair_contact);
  if (tl->nbias) FAIL(" bias-flagged-steps=%d", tl->nbias);
#undef FAIL
}

/* the summary line; tstep sorted */
static void print_summary(const script *sc, const run_opts *o, const tally *tl, const sim *S,
                          const double *tstep, const char *why, const double all[5]) {
  int nstep = tl->nstep;
  printf(
      "%s %s: %d steps (%d both feet loaded, %d single), max errors: root pos %.3g mm (both "
      "loaded) %.3g mm (single), tilt %.3g deg, yaw %.3g deg, CoM %.3g mm; per phase "
      "[pos mm/single mm/tilt deg/yaw deg/CoM mm]:",
      sc->label, why[0] ? "FAILED" : "ok", nstep, tl->nboth, tl->nsingle, all[0] * 1e3,
      all[1] * 1e3, all[2], all[3], all[4] * 1e3);
  for (int ph = 0; ph < NPHASE && phases[ph].t0 < o->duration; ph++)
    printf(" %s %.2g/%.2g/%.2g/%.2g/%.2g", phases[ph].name, tl->e[ph][0] * 1e3, tl->e[ph][1] * 1e3,
           tl->e[ph][2], tl->e[ph][3], tl->e[ph][4] * 1e3);
  printf(
      "; |acc bias est| max %.3g m/s^2, true tilt max %.3g deg, root z %.4f..%.4f m, contact "
      "%.2f/%.2f, qmb_step median %.1f us p99 %.1f us max %.1f us, mass %.3f kg%s%s\n",
      tl->ba_max, tl->ttilt * 180 / PI, tl->zmin, tl->zmax, tl->est_contact_frac[0],
      tl->est_contact_frac[1], tstep[nstep / 2] * 1e6, tstep[nstep * 99 / 100] * 1e6,
      tstep[nstep - 1] * 1e6, S->weight / 9.81, why[0] ? ":" : "", why);
}

int main(int argc, char **argv) {
  static double tstep[MAX_STEPS];
  const script *sc = NULL;
  run_opts o;
  qt_set_prog(argv[0]);
  for (size_t i = 0; i < sizeof scripts / sizeof scripts[0]; i++)
    if (strcmp(scripts[i]->label, TABLE.name) == 0) sc = scripts[i];
  if (!sc) qt_die("no motion script for the table %s", TABLE.name);
  parse_args(argc, argv, &o);
  if (qmb_model_check(&TABLE) != QMB_OK) qt_die("the table %s fails qmb_model_check", TABLE.name);

  sim S;
  double ref[256];
  sim_open(&S, o.model, sc);
  if (S.m->njnt > 256) qt_die("too many joints");
  FILE *csv = NULL;
  if (o.csv_path) {
    if (!(csv = fopen(o.csv_path, "w"))) qt_die("cannot write %s", o.csv_path);
    fprintf(
        csv,
        "t,status,contact_l,contact_r,force_0,force_1,root_x,root_y,root_z,pos_err,tilt_err_deg,"
        "yaw_err_deg,com_err,step_us\n");
  }

  /* settle in the first pose (not estimated) */
  first_pose(&S, ref);
  for (int k = 0; k < (int)lround(SETTLE / DT) * NSUB; k++) {
    apply_pd(&S, ref);
    mj_step(S.m, S.d);
  }
  if (warnings_total(S.d)) qt_die("MuJoCo warnings while settling: unstable");

  tally tl = {.nstep = (int)lround(o.duration / DT), .first_bad = -1, .zmin = 1e9, .zmax = -1e9};
  run_estimate(&S, &o, ref, csv, tstep, &tl);
  if (csv && fclose(csv) != 0) qt_die("cannot write %s", o.csv_path);
  qsort(tstep, (size_t)tl.nstep, sizeof tstep[0], cmp_double);

  char why[4096];
  double all[5];
  checks(&o, &tl, S.d, why, sizeof why, all);
  print_summary(sc, &o, &tl, &S, tstep, why, all);
  mj_deleteData(S.dn);
  mj_deleteData(S.d);
  mj_deleteModel(S.m);
  return why[0] ? 1 : 0;
}
