/* gen_sites.c - qmb-gen: the IMU and the contacts - model sites, --site
 * definitions (URDF sensor places) and body frames, mapped onto the carriers
 * gen_map.c built (g->frame), their sensors and force-sensor prefixes. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "gen.h"

/* ------------------------------------------------------------------------- */
/* sites: model sites, --site / URDF sensor definitions, body frames          */

static int find_def(const gen_args *a, const char *name) {
  int i;
  for (i = 0; i < a->nsite; i++)
    if (strcmp(a->site[i].name, name) == 0) return i;
  return -1;
}

/* find a site by name and place it on its estimated body; 0: no such name;
 * -1: it moves relative to every estimated body (why says how) */
static int resolve_site(const gen *g, const gen_args *a, const char *name, g_site *s,
                        const char **why) {
  const mjModel *m = g->m;
  int id, k;
  const g_frame *f;
  memset(s, 0, sizeof *s);
  s->name = name;
  if ((id = mj_name2id(m, mjOBJ_SITE, name)) >= 0) {
    s->kind = G_SITE_MODEL;
    s->id = id;
    s->mjbody = m->site_bodyid[id];
    for (k = 0; k < 3; k++) s->lpos[k] = (double)m->site_pos[3 * id + k];
    for (k = 0; k < 4; k++) s->lquat[k] = (double)m->site_quat[4 * id + k];
    q_normalize(s->lquat);
  } else if ((id = find_def(a, name)) >= 0) {
    s->kind = G_SITE_DEF;
    s->id = id;
    s->mjbody = mj_name2id(m, mjOBJ_BODY, a->site[id].body);
    if (s->mjbody < 0)
      qt_die("%s '%s': no body (link) named '%s'", a->site[id].origin, name, a->site[id].body);
    memcpy(s->lpos, a->site[id].pos, sizeof s->lpos);
    memcpy(s->lquat, a->site[id].quat, sizeof s->lquat);
  } else if ((id = mj_name2id(m, mjOBJ_BODY, name)) >= 0) {
    s->kind = G_SITE_BODY;
    s->id = id;
    s->mjbody = id;
    q_ident(s->lquat);
  } else {
    return 0;
  }
  f = &g->frame[s->mjbody];
  if (!g->in_tree[s->mjbody]) {
    *why = "is not below the root";
    return -1;
  }
  if (f->kind != G_EST) {
    *why = "rides on a kinematic link that moves through joints (make its body estimated)";
    return -1;
  }
  s->body = f->idx;
  memcpy(s->pos, f->pos, sizeof s->pos);
  memcpy(s->quat, f->quat, sizeof s->quat);
  pose_mul(s->pos, s->quat, s->lpos, s->lquat);
  return 1;
}

/* the same place: same MuJoCo body and pose */
static int same_place(const double p1[3], const double q1[4], int b1, const double p2[3],
                      const double q2[4], int b2) {
  double d[3] = {p1[0] - p2[0], p1[1] - p2[1], p1[2] - p2[2]};
  return b1 == b2 && v_norm(d) <= 1e-9 && q_angle_between(q1, q2) <= 1e-9;
}

/* sensors of type t on a model site */
static int model_site_sensor(const mjModel *m, int type, int sid) {
  int i;
  for (i = 0; i < m->nsensor; i++)
    if (m->sensor_type[i] == type && m->sensor_objtype[i] == mjOBJ_SITE &&
        m->sensor_objid[i] == sid)
      return 1;
  return 0;
}

/* accelerometer / gyro at the site's place (on it, or on a site or URDF
 * sensor at the same place of the same body) */
static void sensors_at(const gen *g, const gen_args *a, const g_site *s, int *acc, int *gyro) {
  const mjModel *m = g->m;
  int i, k;
  *acc = *gyro = 0;
  for (i = 0; i < m->nsite; i++) {
    double p[3], q[4];
    for (k = 0; k < 3; k++) p[k] = (double)m->site_pos[3 * i + k];
    for (k = 0; k < 4; k++) q[k] = (double)m->site_quat[4 * i + k];
    q_normalize(q);
    if (!same_place(p, q, m->site_bodyid[i], s->lpos, s->lquat, s->mjbody)) continue;
    *acc |= model_site_sensor(m, mjSENS_ACCELEROMETER, i);
    *gyro |= model_site_sensor(m, mjSENS_GYRO, i);
  }
  for (i = 0; i < a->nsite; i++) {
    int b = mj_name2id(m, mjOBJ_BODY, a->site[i].body);
    if (!same_place(a->site[i].pos, a->site[i].quat, b, s->lpos, s->lquat, s->mjbody)) continue;
    *acc |= a->site[i].acc;
    *gyro |= a->site[i].gyro;
  }
}

/* the default IMU: a site named imu, else the one place with IMU sensors */
static const char *default_imu(const gen *g, const gen_args *a) {
  const mjModel *m = g->m;
  const char *found = NULL;
  int i, n = 0;
  if (mj_name2id(m, mjOBJ_SITE, "imu") >= 0 || find_def(a, "imu") >= 0) return "imu";
  for (i = 0; i < m->nsite; i++)
    if (model_site_sensor(m, mjSENS_ACCELEROMETER, i) || model_site_sensor(m, mjSENS_GYRO, i)) {
      if (!found ||
          strcmp(found, mj_id2name(m, mjOBJ_SITE, i) ? mj_id2name(m, mjOBJ_SITE, i) : "") != 0)
        n++;
      found = mj_id2name(m, mjOBJ_SITE, i);
    }
  for (i = 0; i < a->nsite; i++)
    if (a->site[i].acc || a->site[i].gyro) {
      n++;
      found = a->site[i].name;
    }
  if (n == 1 && found) return found;
  if (n > 1)
    qt_die(
        "no IMU site named 'imu' and %d sites with accelerometer or gyro sensors: name the "
        "IMU with --imu-site NAME",
        n);
  return NULL;
}

void gen_build_imu(gen *g, const gen_args *a) {
  const char *name = a->imu_site, *why = "";
  g_imu *I = &g->imu;
  int acc, gyro, r;
  g->nimu = 0;
  if (name && strcmp(name, "none") == 0) return;
  if (!name) {
    name = default_imu(g, a);
    if (!name)
      qt_die(
          "no IMU: the model has no site 'imu' and no accelerometer or gyro sensor; name "
          "one with --imu-site NAME (a site, a --site NAME=BODY:POS:ROT, or a body frame) "
          "or give --imu-site none");
    gen_default(g, "IMU site '%s' (--imu-site)", name);
  }
  r = resolve_site(g, a, name, &I->site, &why);
  if (r == 0) qt_die("IMU site '%s': no site, --site, URDF sensor or body of that name", name);
  if (r < 0) qt_die("IMU site '%s' %s", name, why);
  sensors_at(g, a, &I->site, &acc, &gyro);
  if (a->gyro_axes >= 0) {
    I->gyro_axes = (unsigned)a->gyro_axes;
    if (!gyro && a->gyro_axes)
      printf("%s: IMU '%s': gyro declared on the command line (no gyro sensor in the model)\n",
             qt_prog(), name);
  } else {
    I->gyro_axes = gyro ? 7u : 0u;
    gen_default(g, "gyro axes %s: %s on the IMU site '%s' (--gyro-axes)", gyro ? "xyz" : "none",
                gyro ? "a gyro sensor" : "no gyro sensor", name);
  }
  if (a->accelerometer >= 0) {
    I->has_acc = a->accelerometer;
    if (!acc && a->accelerometer)
      printf("%s: IMU '%s': accelerometer declared on the command line (none in the model)\n",
             qt_prog(), name);
  } else {
    I->has_acc = acc;
    gen_default(g, "accelerometer %s: %s on the IMU site '%s' (--accelerometer)",
                acc ? "yes" : "no", acc ? "an accelerometer sensor" : "no accelerometer sensor",
                name);
  }
  if (!I->has_acc && !I->gyro_axes)
    qt_die(
        "IMU site '%s' has neither accelerometer nor gyro: declare them with --accelerometer "
        "yes / --gyro-axes AXES, or give --imu-site none",
        name);
  I->acc_noise = a->acc_noise.v;
  I->gyro_noise = a->gyro_noise.v;
  I->acc_range = a->acc_range.v;
  I->gyro_range = a->gyro_range.v;
  if (!a->acc_noise.given || !a->gyro_noise.given)
    gen_default(g,
                "IMU noise densities: acc %g m/s^2/sqrt(Hz), gyro %g rad/s/sqrt(Hz) (the NAO "
                "sensor model of tools/sim; --acc-noise, --gyro-noise)",
                I->acc_noise, I->gyro_noise);
  if (!a->acc_range.given || !a->gyro_range.given)
    gen_default(g,
                "IMU ranges: acc %g m/s^2 (2 g), gyro %g rad/s (500 deg/s) (the NAO's; "
                "--acc-range, --gyro-range)",
                I->acc_range, I->gyro_range);
  g->nimu = 1;
}

void gen_build_contacts(gen *g, const gen_args *a) {
  const mjModel *m = g->m;
  static const gen_contact_opt defaults[2] = {{"sole_l", "fsr_l_"}, {"sole_r", "fsr_r_"}};
  const gen_contact_opt *list = a->ncontact_opt ? a->contact_opt : defaults;
  int n = a->ncontact_opt ? a->ncontact_opt : 2, i, s;
  g->fsr_site = qt_calloc((size_t)m->nsite + GEN_MAX_CONTACTS + 1, sizeof(int));
  g->fsr_nm = qt_calloc((size_t)m->nsite + GEN_MAX_CONTACTS + 1, sizeof(char *));
  g->nfsr = 0;
  g->ncontact = 0;
  /* force-sensor sites, in site order (listed without contacts as well) */
  for (s = 0; s < m->nsite; s++) {
    const char *nm = mj_id2name(m, mjOBJ_SITE, s);
    if (!starts_with(nm, a->fsr_prefix)) continue;
    g->fsr_site[g->nfsr] = s;
    g->fsr_nm[g->nfsr++] = nm;
  }
  if (a->no_contacts) return;
  if (!a->ncontact_opt)
    gen_default(g, "contacts sole_l:fsr_l_ and sole_r:fsr_r_ (--contact, --no-contacts)");
  if (!a->fsr_prefix_given && g->nfsr)
    gen_default(g, "force-sensor sites = the sites named 'fsr_*' (--fsr-prefix)");
  for (i = 0; i < n; i++) {
    g_contact *C = &g->contact[g->ncontact];
    const char *why = "";
    int r = resolve_site(g, a, list[i].site, &C->site, &why);
    if (r == 0)
      qt_die(
          "contact site '%s': no site, --site, URDF sensor or body of that name; define the "
          "soles with --contact SITE[:PREFIX] (e.g. --site %s=FOOT:X,Y,Z), or give "
          "--no-contacts",
          list[i].site, list[i].site);
    if (r < 0)
      qt_die("contact site '%s' %s: its foot must be an estimated body", list[i].site, why);
    C->nfsr = 0;
    if (list[i].prefix) {
      for (s = 0; s < g->nfsr; s++) {
        if (g->fsr_site[s] < 0 || !starts_with(g->fsr_nm[s], list[i].prefix)) continue;
        if (C->nfsr >= 64) qt_die("too many force sensors on contact '%s'", list[i].site);
        C->fsr[C->nfsr++] = s;
      }
      if (C->nfsr == 0)
        qt_die(
            "contact '%s': no force-sensor sites named '%s*' among the '%s*' sites; give "
            "--contact %s for one normal force per foot",
            list[i].site, list[i].prefix, a->fsr_prefix, list[i].site);
    } else {
      C->normal = 1;
      C->fsr[C->nfsr++] = g->nfsr;
      g->fsr_site[g->nfsr] = -1 - g->ncontact;
      g->fsr_nm[g->nfsr++] = C->site.name;
    }
    g->ncontact++;
  }
}
