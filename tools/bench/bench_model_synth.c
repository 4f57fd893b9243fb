/* bench_model_synth.c - hand-made NAO-like models for the benchmark, used
 * when the generated tables (tools/gen) are not available. Dimensions and
 * masses roughly those of the NAO H21 (tools/models/nao.xml is the reference):
 *   baseline: torso only (IMU), no joints, no contacts
 *   nao:      torso + 2 x (thigh, tibia, foot): 7 bodies, 6 joints, 2 contacts
 *   nao_full: nao + head + 2 x (upper arm, forearm): 12 bodies, 11 joints */
#include <string.h>

#include "bench_walk.h"

static void body(qmb_model *m, int i, double mass, double cz, double ixx) {
  qmb_body *b = &m->body[i];
  memset(b, 0, sizeof *b);
  b->mass = (qmb_real)mass;
  b->ipos[2] = (qmb_real)cz;
  b->inertia[0] = b->inertia[4] = (qmb_real)ixx;
  b->inertia[8] = (qmb_real)(ixx / 3);
  b->acc_std = 5;
  b->angacc_std = 20;
  b->vel_std0 = (qmb_real)0.05;
  b->pos_std0 = (qmb_real)0.01;
}

static void hinge(qmb_hinge *h, double x, double y, double z, int enc) {
  h->axis[0] = (qmb_real)x;
  h->axis[1] = (qmb_real)y;
  h->axis[2] = (qmb_real)z;
  h->encoder = enc;
  h->scale = 1;
  h->offset = 0;
}

static qmb_joint *joint(qmb_model *m, int child, int parent, double px, double py, double pz) {
  qmb_joint *j = &m->joint[child - 1];
  memset(j, 0, sizeof *j);
  j->parent = parent;
  j->child = child;
  j->pos_parent[0] = (qmb_real)px;
  j->pos_parent[1] = (qmb_real)py;
  j->pos_parent[2] = (qmb_real)pz;
  j->quat_parent[0] = 1;
  j->quat_child[0] = 1;
  return j;
}

/* the torso with the IMU: the baseline model */
static void torso(qmb_model *m) {
  body(m, 0, 1.05, 0.04, 0.005);
  m->nimu = 1;
  m->imu[0].body = 0;
  m->imu[0].pos[0] = (qmb_real)-0.008;
  m->imu[0].pos[2] = (qmb_real)-0.027;
  m->imu[0].quat[0] = 1;
  m->imu[0].has_acc = 1;
  m->imu[0].gyro_axes = 3;
  m->imu[0].acc_noise = (qmb_real)0.05;
  m->imu[0].gyro_noise = (qmb_real)0.005;
  m->imu[0].acc_range = 0;
  m->imu[0].gyro_range = 0;
  m->nbody = 1;
  m->njoint = 0;
}

/* thigh, tibia and foot of one leg (0 left, 1 right) with its sole */
static void leg(qmb_model *m, int side) {
  double sy = side ? -1 : 1;
  int e = side ? 15 : 10; /* e + 0 (R HipYawPitch) is coupled to 10 */
  int th = m->nbody, ti = th + 1, ft = th + 2;
  body(m, th, 0.39, -0.05, 0.0016);
  body(m, ti, 0.30, -0.05, 0.0012);
  body(m, ft, 0.17, -0.03, 0.0003);
  qmb_joint *j = joint(m, th, 0, 0, 0.05 * sy, -0.085);
  j->nhinge = 3;
  hinge(&j->hinge[0], 0, 0.70710678118654752, -0.70710678118654752 * sy, 10);
  hinge(&j->hinge[1], 1, 0, 0, e + 1);
  hinge(&j->hinge[2], 0, 1, 0, e + 2);
  j = joint(m, ti, th, 0, 0, -0.1);
  j->nhinge = 1;
  hinge(&j->hinge[0], 0, 1, 0, e + 3);
  j = joint(m, ft, ti, 0, 0, -0.1029);
  j->nhinge = 2;
  hinge(&j->hinge[0], 0, 1, 0, e + 4);
  hinge(&j->hinge[1], 1, 0, 0, e + 5);
  qmb_contact *c = &m->contact[side];
  memset(c, 0, sizeof *c);
  c->body = ft;
  c->pos[0] = (qmb_real)0.02;
  c->pos[2] = (qmb_real)-0.04519;
  c->quat[0] = 1;
  c->nfsr = 4;
  for (int k = 0; k < 4; k++) c->fsr[k] = 4 * side + k;
  m->nbody += 3;
  m->njoint += 3;
}

/* the head and both arms (upper arm, forearm) */
static void head_arms(qmb_model *m) {
  int hd = m->nbody;
  body(m, hd, 0.60, 0.05, 0.002);
  qmb_joint *j = joint(m, hd, 0, 0, 0, 0.1265);
  j->nhinge = 2;
  hinge(&j->hinge[0], 0, 0, 1, 0);
  hinge(&j->hinge[1], 0, 1, 0, 1);
  m->nbody++;
  m->njoint++;
  for (int arm = 0; arm < 2; arm++) {
    double sy = arm ? -1 : 1;
    int e = 2 + 4 * arm;
    int ua = m->nbody, fa = ua + 1;
    body(m, ua, 0.16, 0.0, 0.0002);
    m->body[ua].ipos[0] = (qmb_real)0.02;
    m->body[ua].ipos[2] = 0;
    body(m, fa, 0.08, 0.0, 0.0001);
    m->body[fa].ipos[0] = (qmb_real)0.03;
    m->body[fa].ipos[2] = 0;
    j = joint(m, ua, 0, 0, 0.098 * sy, 0.1);
    j->nhinge = 2;
    hinge(&j->hinge[0], 0, 1, 0, e + 0);
    hinge(&j->hinge[1], 0, 0, 1, e + 1);
    j = joint(m, fa, ua, 0.105, 0.015 * sy, 0);
    j->nhinge = 2;
    hinge(&j->hinge[0], 1, 0, 0, e + 2);
    hinge(&j->hinge[1], 0, 0, 1, e + 3);
    m->nbody += 2;
    m->njoint += 2;
  }
}

static void build(qmb_model *m, int kind) {
  memset(m, 0, sizeof *m);
  m->config_tag = QMB_CONFIG_TAG;
  m->name = kind == 0 ? "baseline" : kind == 1 ? "nao" : "nao_full";
  m->gravity[2] = (qmb_real)-9.81;
  qmb_default_options(&m->opt);
  m->nenc = 21; /* the simulator's order, see bench_walk.c */
  m->nfsr = 8;
  torso(m);
  if (kind == 0) return;
  for (int side = 0; side < 2; side++) leg(m, side);
  m->ncontact = 2;
  if (kind == 1) return;
  head_arms(m);
}

static qmb_model synth[3];
static int synth_built;

const qmb_model *bench_model(const char *name) {
  if (!synth_built) {
    for (int k = 0; k < 3; k++) build(&synth[k], k);
    synth_built = 1;
  }
  int k = !strcmp(name, "baseline")   ? 0
          : !strcmp(name, "nao")      ? 1
          : !strcmp(name, "nao_full") ? 2
                                      : -1;
  if (k < 0) return NULL;
  if (synth[k].nbody > QMB_MAX_BODIES || 6 * (synth[k].njoint + synth[k].ncontact) > QMB_MAX_ROWS)
    return NULL;
  return &synth[k];
}

const char *bench_model_source(void) { return "synthetic"; }
