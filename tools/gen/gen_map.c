/* gen_map.c - qmb-gen: MuJoCo's model -> the qmb_model being built.
 *
 * Every MuJoCo body below the root becomes one of
 *   - an estimated body (named in --bodies), joined to its nearest estimated
 *     ancestor by one qmb_joint (gen_joint.c);
 *   - a folded frame: a body without joints that is not estimated rides
 *     rigidly on its parent's carrier; its mass, centre of mass (and, on an
 *     estimated body, inertia) merge into that carrier;
 *   - kinematic links: a body with n hinges becomes n links (the first n - 1
 *     massless), hinges off the body origin fold into the link transforms.
 * g->frame[] remembers for every MuJoCo body its carrier and its pose there,
 * so that sites, IMUs and soles on any frame land on the right body
 * (gen_sites.c places the IMU and the contacts).
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "gen.h"

/* ------------------------------------------------------------------------- */
/* qmb_options fields (name -> member), for --opt and for writing them out    */

#define OPT_R(f) \
  { #f, offsetof(qmb_options, f), 0 }
#define OPT_I(f) \
  { #f, offsetof(qmb_options, f), 1 }
const gen_opt_field gen_opt_fields[] = {
    OPT_R(dt_min),
    OPT_R(dt_max),
    OPT_R(dt_sub),
    OPT_R(imu_hold),
    OPT_R(tol),
    OPT_I(max_iter),
    OPT_I(max_lin),
    OPT_R(relin_rot),
    OPT_I(project_pos),
    OPT_I(project_vel),
    OPT_R(comp_joint_pos),
    OPT_R(comp_joint_rot),
    OPT_R(comp_contact_pos),
    OPT_R(comp_contact_rot),
    OPT_R(comp_joint_vel),
    OPT_R(comp_joint_angvel),
    OPT_R(comp_contact_vel),
    OPT_R(comp_contact_angvel),
    OPT_R(comp_contact_angvel_yaw),
    OPT_R(pivot_warn),
    OPT_R(var_min),
    OPT_R(var_max_pos),
    OPT_R(var_max_vel),
    OPT_R(ukf_kappa),
    OPT_R(enc_max),
    OPT_R(enc_rate_max),
    OPT_R(enc_noise),
    OPT_R(fsr_max),
    OPT_R(gyro_bias_std0),
    OPT_R(gyro_bias_walk),
    OPT_R(gyro_scale_std),
    OPT_R(acc_bias_std0),
    OPT_R(acc_bias_walk),
    OPT_R(contact_on_frac),
    OPT_R(contact_off_frac),
    OPT_R(fsr_cell_max),
    OPT_R(fsr_zero_tau),
    OPT_R(swing_height),
    OPT_R(swing_speed),
    OPT_R(stuck_time),
    OPT_R(anchor_pos_std0),
    OPT_R(anchor_rot_std0),
    OPT_R(slip_pos),
    OPT_R(slip_z),
    OPT_R(slip_tilt),
    OPT_R(slip_yaw),
    OPT_R(slip_gate),
    OPT_R(slip_soften_vel),
    OPT_R(slip_soften_angvel),
    OPT_R(slip_soften_time),
    OPT_R(drift_scale_std),
    OPT_R(drift_yaw_walk),
    OPT_R(drift_yaw_rate_std),
    OPT_R(drift_grade_std),
    OPT_R(tilt_bias_std),
    OPT_R(drift_stride),
    OPT_R(acc_bias_learn_acc),
    OPT_R(acc_bias_learn_time),
    OPT_R(gyro_bias_hold_time),
    OPT_R(still_enc),
    OPT_R(still_rate),
    OPT_R(support_gap),
    OPT_R(no_support_vel),
    OPT_R(no_support_acc),
    OPT_R(fall_tilt),
    OPT_R(gyro_lead),
    OPT_R(vel_lag_std),
    OPT_R(vel_noise_std),
    OPT_R(floor_tilt_std),
    OPT_R(floor_height_std),
};
const int gen_nopt_fields = (int)(sizeof gen_opt_fields / sizeof gen_opt_fields[0]);

/* the table must cover qmb_options completely, else a new field would be
 * written as 0 silently. Every byte qmb_default_options() writes (it sets
 * every field: the bytes it leaves alone are padding) must belong to a
 * field of the table. */
void gen_opt_fields_check(void) {
  qmb_options lo, hi;
  unsigned char covered[sizeof(qmb_options)];
  size_t i;
  int k;
  memset(&lo, 0x00, sizeof lo);
  memset(&hi, 0xff, sizeof hi);
  qmb_default_options(&lo);
  qmb_default_options(&hi);
  memset(covered, 0, sizeof covered);
  for (k = 0; k < gen_nopt_fields; k++) {
    size_t n = gen_opt_fields[k].is_int ? sizeof(int) : sizeof(qmb_real);
    memset(covered + gen_opt_fields[k].off, 1, n);
  }
  for (i = 0; i < sizeof(qmb_options); i++) {
    int written = ((const unsigned char *)&lo)[i] == ((const unsigned char *)&hi)[i];
    if (written && !covered[i])
      qt_die(
          "qmb_options has a field this qmb-gen does not know (byte %zu of %zu):"
          " add it to gen_opt_fields[] in tools/gen/gen_map.c",
          i, sizeof(qmb_options));
  }
}

double gen_opt_get(const qmb_options *o, const gen_opt_field *f) {
  const char *p = (const char *)o + f->off;
  if (f->is_int) return (double)*(const int *)(const void *)p;
  return (double)*(const qmb_real *)(const void *)p;
}

static void opt_set(qmb_options *o, const gen_opt_field *f, const char *s) {
  char *p = (char *)o + f->off;
  char what[128];
  snprintf(what, sizeof what, "--opt %s", f->name);
  if (f->is_int)
    *(int *)(void *)p = qt_opt_int(what, s, -1000000, 1000000);
  else
    *(qmb_real *)(void *)p = (qmb_real)qt_opt_double(what, s, -1e300, 1e300);
}

/* ------------------------------------------------------------------------- */
/* encoders                                                                   */

/* joint1 of an active linear equality to another joint (it follows joint2) */
static int tied_joint(const mjModel *m, int j) {
  int k;
  for (k = 0; k < m->neq; k++)
    if (m->eq_type[k] == mjEQ_JOINT && m->eq_active[k] && m->eq_obj1id[k] == j) return 1;
  return 0;
}

static void build_encoders(gen *g, const gen_args *a) {
  const mjModel *m = g->m;
  int s, j, nsens = 0;
  g->enc_jid = qt_calloc((size_t)m->njnt + 1, sizeof(int));
  g->nenc = 0;
  for (s = 0; s < m->nsensor; s++) nsens += m->sensor_type[s] == mjSENS_JOINTPOS;
  if (a->encoders_arg && strcmp(a->encoders_arg, "all") != 0) {
    char *list = qt_strdup(a->encoders_arg),
         **names = qt_calloc((size_t)m->njnt + 1, sizeof(char *));
    int n = split_list(list, names, m->njnt + 1), i, e;
    for (i = 0; i < n; i++) {
      j = mj_name2id(m, mjOBJ_JOINT, names[i]);
      if (j < 0) qt_die("--encoders: no joint named '%s'", names[i]);
      if (m->jnt_type[j] != mjJNT_HINGE) qt_die("--encoders: joint '%s' is not a hinge", names[i]);
      for (e = 0; e < g->nenc; e++)
        if (g->enc_jid[e] == j) qt_die("--encoders: joint '%s' named twice", names[i]);
      g->enc_jid[g->nenc++] = j;
    }
    free(names);
    free(list);
    return;
  }
  if (!a->encoders_arg && nsens > 0) {
    for (s = 0; s < m->nsensor; s++) {
      j = m->sensor_objid[s];
      if (m->sensor_type[s] != mjSENS_JOINTPOS) continue;
      if (m->jnt_type[j] != mjJNT_HINGE)
        qt_die("jointpos sensor on joint '%s', which is not a hinge", jname(m, j));
      g->enc_jid[g->nenc++] = j;
    }
    gen_default(g, "encoders = the %d jointpos sensors, in sensor order (--encoders)", g->nenc);
    return;
  }
  /* every hinge below the root that does not follow another through an equality */
  for (j = 0; j < m->njnt; j++)
    if (m->jnt_type[j] == mjJNT_HINGE && g->in_tree[m->jnt_bodyid[j]] && !tied_joint(m, j))
      g->enc_jid[g->nenc++] = j;
  if (!a->encoders_arg)
    gen_default(g,
                "encoders = every hinge below the root (%d), in model order: the model has no "
                "jointpos sensors (--encoders)",
                g->nenc);
}

/* encoder mapping of one MuJoCo hinge joint:
 * rotation angle = qpos - qpos0 (MuJoCo measures hinges from the reference
 * qpos0 = the joint's ref); jointpos reads qpos. */
void gen_hinge_encoder(const gen *g, int jid, g_hinge *h, int warn) {
  const mjModel *m = g->m;
  int e, k;
  h->jid = jid;
  h->encoder = -1;
  h->scale = 1.0;
  h->offset = 0.0;
  for (e = 0; e < g->nenc; e++) {
    if (g->enc_jid[e] == jid) {
      h->encoder = e;
      h->offset = -m->qpos0[m->jnt_qposadr[jid]];
      return;
    }
  }
  /* tied by an equality to a measured joint: joint1 - ref1 = poly(joint2 - ref2) */
  for (k = 0; k < m->neq; k++) {
    const mjtNum *c = m->eq_data + (size_t)k * mjNEQDATA;
    int j2 = m->eq_obj2id[k];
    if (m->eq_type[k] != mjEQ_JOINT || !m->eq_active[k] || m->eq_obj1id[k] != jid) continue;
    if (j2 < 0) {
      if (warn)
        gen_warn("joint '%s' is held at %g by an equality: treated as unmeasured", jname(m, jid),
                 (double)c[0]);
      return;
    }
    if (c[2] != 0 || c[3] != 0 || c[4] != 0 || c[1] == 0) {
      if (warn)
        gen_warn("joint '%s' is tied to '%s' by a non-linear polynomial: treated as unmeasured",
                 jname(m, jid), jname(m, j2));
      return;
    }
    for (e = 0; e < g->nenc; e++) {
      if (g->enc_jid[e] == j2) {
        /* angle1 = c0 + c1 (enc - ref2) = c1 (enc + (c0 / c1 - ref2)) */
        h->encoder = e;
        h->scale = (double)c[1];
        h->offset = (double)c[0] / (double)c[1] - (double)m->qpos0[m->jnt_qposadr[j2]];
        return;
      }
    }
    if (warn)
      gen_warn("joint '%s' is tied to '%s', which has no encoder: unmeasured", jname(m, jid),
               jname(m, j2));
    return;
  }
}

/* the hinges of one body in order; errors for other joint types */
int gen_body_hinges(const gen *g, int b, int jids[GEN_MAX_CHAIN_HINGE]) {
  const mjModel *m = g->m;
  int n = m->body_jntnum[b], i;
  static const char *const type[] = {"a free joint", "a ball joint", "a slide joint", "a hinge"};
  if (n > GEN_MAX_CHAIN_HINGE)
    qt_die("body '%s' has %d joints (max %d)", bname(m, b), n, GEN_MAX_CHAIN_HINGE);
  for (i = 0; i < n; i++) {
    int j = m->body_jntadr[b] + i;
    if (m->jnt_type[j] != mjJNT_HINGE)
      qt_die("body '%s': joint '%s' is %s; below the root only hinges are supported", bname(m, b),
             jname(m, j), type[m->jnt_type[j]]);
    jids[i] = j;
  }
  return n;
}

/* ------------------------------------------------------------------------- */
/* estimated bodies                                                           */

/* a body's mass; in a prepared URDF the lower bound MuJoCo was given for
 * massless links reads as 0 again */
static double body_mass(const gen *g, int b) {
  double mass = (double)g->m->body_mass[b];
  return g->urdf && mass <= GEN_BOUNDMASS * (1 + 1e-9) ? 0.0 : mass;
}

static void body_posquat(const mjModel *m, int b, double p[3], double q[4]) {
  int i;
  for (i = 0; i < 3; i++) p[i] = (double)m->body_pos[3 * b + i];
  for (i = 0; i < 4; i++) q[i] = (double)m->body_quat[4 * b + i];
  q_normalize(q);
}

/* inertia about the centre of mass in the frame R(q_frame): R diag(d) R^T,
 * R = R(q_frame) R(body_iquat) */
static void body_inertia(const mjModel *m, int b, const double q_frame[4], double I[9]) {
  double R[9], D[9], T[9], q[4];
  int r, c, k;
  for (k = 0; k < 4; k++) q[k] = (double)m->body_iquat[4 * b + k];
  q_normalize(q);
  if (q_frame) {
    qt_quat_mul(q, q_frame, q);
    q_normalize(q);
  }
  q_to_mat(R, q);
  memset(D, 0, sizeof D);
  for (k = 0; k < 3; k++) D[4 * k] = (double)m->body_inertia[3 * b + k];
  for (r = 0; r < 3; r++)
    for (c = 0; c < 3; c++) {
      T[3 * r + c] = 0;
      for (k = 0; k < 3; k++) T[3 * r + c] += R[3 * r + k] * D[3 * k + c];
    }
  for (r = 0; r < 3; r++)
    for (c = 0; c < 3; c++) {
      I[3 * r + c] = 0;
      for (k = 0; k < 3; k++) I[3 * r + c] += T[3 * r + k] * R[3 * c + k];
    }
  for (r = 0; r < 3; r++) /* exactly symmetric */
    for (c = r + 1; c < 3; c++) {
      double s = 0.5 * (I[3 * r + c] + I[3 * c + r]);
      I[3 * r + c] = I[3 * c + r] = s;
    }
}

/* the root: the first name of --bodies, else the first body with a free
 * joint; it must have exactly one joint, a free one */
static void find_root(gen *g, char **names, int nnames) {
  const mjModel *m = g->m;
  if (nnames > 0) {
    g->root = mj_name2id(m, mjOBJ_BODY, names[0]);
    if (g->root < 0) qt_die("--bodies: no body named '%s' in the model", names[0]);
  } else {
    g->root = -1;
    for (int b = 1; b < m->nbody && g->root < 0; b++)
      if (m->body_jntnum[b] >= 1 && m->jnt_type[m->body_jntadr[b]] == mjJNT_FREE) g->root = b;
    if (g->root < 0)
      qt_die(
          "the model has no body with a free joint (a fixed-base model?): a floating robot "
          "needs one on its root body (URDFs get it from qmb-gen)");
    gen_default(g,
                "estimated bodies = the root '%s' alone (the first body with a free joint); "
                "name more with --bodies",
                bname(m, g->root));
  }
  if (m->body_jntnum[g->root] != 1 || m->jnt_type[m->body_jntadr[g->root]] != mjJNT_FREE)
    qt_die("root body '%s' (first of --bodies) must have exactly one joint, a free joint",
           bname(m, g->root));
}

/* the root's subtree marked (body ids are depth-first, parents first), the
 * root and the other bodies named by --bodies marked as estimated */
static void mark_estimated(gen *g, char **names, int nnames) {
  const mjModel *m = g->m;
  g->in_tree[g->root] = 1;
  for (int b = g->root + 1; b < m->nbody; b++)
    if (g->in_tree[m->body_parentid[b]]) g->in_tree[b] = 1;
  g->est[g->root] = 0;
  for (int i = 1; i < nnames; i++) {
    int id = mj_name2id(m, mjOBJ_BODY, names[i]);
    if (id < 0) qt_die("--bodies: no body named '%s' in the model", names[i]);
    if (!g->in_tree[id])
      qt_die("--bodies: body '%s' is not below the root '%s'", names[i], bname(m, g->root));
    if (g->est[id] >= 0) qt_die("--bodies: body '%s' named twice", names[i]);
    g->est[id] = 1; /* marked; numbered below */
  }
}

/* the estimated bodies numbered in model (depth-first) order, parents
 * first, with their inertia and process noise */
static void number_bodies(gen *g, const gen_args *a, int nnames) {
  const mjModel *m = g->m;
  g->body = qt_calloc((size_t)nnames + 1, sizeof(g_body));
  g->joint = qt_calloc((size_t)nnames + 1, sizeof(g_joint));
  g->nbody = 0;
  for (int b = g->root; b < m->nbody; b++) {
    if (g->est[b] < 0) continue;
    g->est[b] = g->nbody;
    g_body *B = &g->body[g->nbody++];
    B->bid = b;
    B->mass = body_mass(g, b);
    for (int k = 0; k < 3; k++) B->ipos[k] = (double)m->body_ipos[3 * b + k];
    body_inertia(m, b, NULL, B->inertia);
    if (b == g->root) {
      B->acc_std = a->root_acc_std.v;
      B->angacc_std = a->root_angacc_std.v;
      B->pos_std0 = a->root_pos_std0.v;
      B->vel_std0 = a->root_vel_std0.v;
    } else {
      B->acc_std = a->acc_std.v;
      B->angacc_std = a->angacc_std.v;
      B->pos_std0 = a->pos_std0.v;
      B->vel_std0 = a->vel_std0.v;
    }
    g->frame[b].kind = G_EST;
    g->frame[b].idx = g->est[b];
    q_ident(g->frame[b].quat);
  }
  if (!a->root_acc_std.given || !a->root_angacc_std.given || !a->root_pos_std0.given ||
      !a->root_vel_std0.given)
    gen_default(g,
                "root process noise: acc_std %g m/s^2, angacc_std %g rad/s^2, pos_std0 %g, "
                "vel_std0 %g (--root-*-std*)",
                a->root_acc_std.v, a->root_angacc_std.v, a->root_pos_std0.v, a->root_vel_std0.v);
  if (g->nbody > 1 &&
      (!a->acc_std.given || !a->angacc_std.given || !a->pos_std0.given || !a->vel_std0.given))
    gen_default(g,
                "body process noise: acc_std %g m/s^2, angacc_std %g rad/s^2, pos_std0 %g, "
                "vel_std0 %g (--acc-std, --angacc-std, --pos-std0, --vel-std0)",
                a->acc_std.v, a->angacc_std.v, a->pos_std0.v, a->vel_std0.v);
}

/* the per-body overrides --set BODY.FIELD=V */
static void apply_body_sets(gen *g, const gen_args *a) {
  const mjModel *m = g->m;
  for (int i = 0; i < a->nbody_set; i++) {
    char *lhs = qt_strdup(a->body_set[i].lhs);
    char *dot = strrchr(lhs, '.');
    double v = qt_opt_double("--set", a->body_set[i].rhs, 0, 1e6);
    if (!dot) qt_usage_error("--set '%s': expected BODY.FIELD=VALUE", a->body_set[i].lhs);
    *dot = '\0';
    int id = mj_name2id(m, mjOBJ_BODY, lhs);
    if (id < 0 || g->est[id] < 0) qt_die("--set: '%s' is not an estimated body", lhs);
    g_body *B = &g->body[g->est[id]];
    if (strcmp(dot + 1, "acc_std") == 0)
      B->acc_std = v;
    else if (strcmp(dot + 1, "angacc_std") == 0)
      B->angacc_std = v;
    else if (strcmp(dot + 1, "pos_std0") == 0 && v > 0)
      B->pos_std0 = v;
    else if (strcmp(dot + 1, "vel_std0") == 0 && v > 0)
      B->vel_std0 = v;
    else
      qt_usage_error(
          "--set: bad body field '%s=%s' (acc_std, angacc_std >= 0; pos_std0, "
          "vel_std0 > 0)",
          dot + 1, a->body_set[i].rhs);
    free(lhs);
  }
}

static void build_bodies(gen *g, const gen_args *a) {
  const mjModel *m = g->m;
  char **names = qt_calloc((size_t)m->nbody + 1, sizeof(char *));
  char *list = a->bodies_arg ? qt_strdup(a->bodies_arg) : NULL;
  int nnames = 0;
  g->est = qt_calloc((size_t)m->nbody, sizeof(int));
  g->in_tree = qt_calloc((size_t)m->nbody, sizeof(int));
  g->frame = qt_calloc((size_t)m->nbody, sizeof(g_frame));
  for (int b = 0; b < m->nbody; b++) g->est[b] = -1;
  if (list) nnames = split_list(list, names, m->nbody + 1);
  find_root(g, names, nnames);
  mark_estimated(g, names, nnames);
  number_bodies(g, a, nnames);
  apply_body_sets(g, a);
  free(names);
  free(list);
}

/* ------------------------------------------------------------------------- */
/* folded frames and kinematic links                                          */

/* merge mass m2 with centre of mass c2 and inertia I2 (about c2, same axes)
 * into (m1, c1, I1) */
static void merge_inertia(double *m1, double c1[3], double I1[9], double m2, const double c2[3],
                          const double I2[9]) {
  double M = *m1 + m2, c[3], d1[3], d2[3];
  int r, k;
  if (!(m2 > 0)) return;
  for (k = 0; k < 3; k++) c[k] = (*m1 * c1[k] + m2 * c2[k]) / M;
  for (k = 0; k < 3; k++) {
    d1[k] = c1[k] - c[k];
    d2[k] = c2[k] - c[k];
  }
  if (I1) {
    double n1 = d1[0] * d1[0] + d1[1] * d1[1] + d1[2] * d1[2];
    double n2 = d2[0] * d2[0] + d2[1] * d2[1] + d2[2] * d2[2];
    for (r = 0; r < 3; r++)
      for (k = 0; k < 3; k++)
        I1[3 * r + k] += I2[3 * r + k] + *m1 * ((r == k) * n1 - d1[r] * d1[k]) +
                         m2 * ((r == k) * n2 - d2[r] * d2[k]);
  }
  memcpy(c1, c, sizeof c);
  *m1 = M;
}

static g_kin *new_kin(gen *g) {
  g_kin *k;
  if (g->nkin >= g->cap_kin) {
    g->cap_kin = g->cap_kin ? 2 * g->cap_kin : 64;
    g->kin = realloc(g->kin, sizeof *g->kin * (size_t)g->cap_kin);
    if (!g->kin) qt_die("out of memory");
  }
  k = &g->kin[g->nkin++];
  memset(k, 0, sizeof *k);
  q_ident(k->quat);
  k->hinge.jid = -1;
  k->hinge.encoder = -1;
  k->hinge.scale = 1.0;
  return k;
}

static int host_of(const gen *g, const g_frame *f) {
  return f->kind == G_EST ? f->idx : g->kin[f->idx].body;
}

/* a body without joints that is not estimated: rides on its parent's carrier */
static void fold_body(gen *g, int b) {
  const mjModel *m = g->m;
  const g_frame *pf = &g->frame[m->body_parentid[b]];
  g_frame *f = &g->frame[b];
  double p[3], q[4], c[3];
  double mass = body_mass(g, b);
  int k;
  *f = *pf;
  body_posquat(m, b, p, q);
  pose_mul(f->pos, f->quat, p, q);
  g->nfolded++;
  if (!(mass > 0)) return;
  for (k = 0; k < 3; k++) c[k] = (double)m->body_ipos[3 * b + k];
  q_rot(c, f->quat, c);
  for (k = 0; k < 3; k++) c[k] += f->pos[k];
  if (f->kind == G_EST) {
    g_body *B = &g->body[f->idx];
    double I[9];
    body_inertia(m, b, f->quat, I);
    merge_inertia(&B->mass, B->ipos, B->inertia, mass, c, I);
    B->nfolded++;
  } else {
    g_kin *K = &g->kin[f->idx];
    merge_inertia(&K->mass, K->ipos, NULL, mass, c, NULL);
  }
}

/* a body with n hinges -> n kinematic links (the first n - 1 massless);
 * hinge j turns about the point jnt_pos_j of the body frame */
static void build_kin_body(gen *g, int b) {
  const mjModel *m = g->m;
  int jids[GEN_MAX_CHAIN_HINGE];
  int nh = gen_body_hinges(g, b, jids), i, k;
  const g_frame *pf = &g->frame[m->body_parentid[b]];
  int host = host_of(g, pf), parent = pf->kind == G_EST ? -1 : pf->idx;
  double prev[3] = {0, 0, 0};
  g_frame *f = &g->frame[b];
  for (i = 0; i < nh; i++) {
    g_kin *K = new_kin(g);
    const double *jp = m->jnt_pos + 3 * jids[i];
    double d[3], id[4];
    q_ident(id);
    for (k = 0; k < 3; k++) d[k] = (double)jp[k] - prev[k];
    K->body = host;
    K->parent = parent;
    if (i == 0) {
      double p[3], q[4];
      memcpy(K->pos, pf->pos, sizeof K->pos);
      memcpy(K->quat, pf->quat, sizeof K->quat);
      body_posquat(m, b, p, q);
      pose_mul(K->pos, K->quat, p, q);
    }
    if (v_norm(d) > GEN_EPS_POS) pose_mul(K->pos, K->quat, d, id);
    for (k = 0; k < 3; k++) prev[k] = (double)jp[k];
    {
      double u[3], n;
      for (k = 0; k < 3; k++) u[k] = (double)m->jnt_axis[3 * jids[i] + k];
      n = v_norm(u);
      for (k = 0; k < 3; k++) K->hinge.axis[k] = u[k] / n;
    }
    gen_hinge_encoder(g, jids[i], &K->hinge, 1);
    if (i == nh - 1) {
      K->mass = body_mass(g, b);
      for (k = 0; k < 3; k++) K->ipos[k] = (double)m->body_ipos[3 * b + k] - prev[k];
    }
    if (nh > 1)
      snprintf(K->name, sizeof K->name, "%s#%d", bname(m, b), i);
    else
      snprintf(K->name, sizeof K->name, "%s", bname(m, b));
    parent = g->nkin - 1;
  }
  f->kind = G_KIN;
  f->idx = g->nkin - 1;
  for (k = 0; k < 3; k++) f->pos[k] = -prev[k];
  q_ident(f->quat);
}

void gen_opt_validate(const char *lhs, const char *rhs) {
  qmb_options o;
  int f;
  qmb_default_options(&o);
  for (f = 0; f < gen_nopt_fields; f++)
    if (strcmp(gen_opt_fields[f].name, lhs) == 0) {
      opt_set(&o, &gen_opt_fields[f], rhs);
      return;
    }
  qt_usage_error("--opt: qmb_options has no field '%s'", lhs);
}

static void build_options(gen *g, const gen_args *a) {
  int i, f, on = 0, off = 0;
  qmb_default_options(&g->opt);
  for (i = 0; i < a->nopt_set; i++) {
    int found = 0;
    for (f = 0; f < gen_nopt_fields; f++) {
      if (strcmp(gen_opt_fields[f].name, a->opt_set[i].lhs) == 0) {
        opt_set(&g->opt, &gen_opt_fields[f], a->opt_set[i].rhs);
        found = 1;
      }
    }
    if (!found) qt_usage_error("--opt: qmb_options has no field '%s'", a->opt_set[i].lhs);
    on |= strcmp(a->opt_set[i].lhs, "contact_on_frac") == 0;
    off |= strcmp(a->opt_set[i].lhs, "contact_off_frac") == 0;
  }
  if (g->ncontact && (!on || !off))
    gen_default(g,
                "contact thresholds: touchdown %g, lift-off %g of the robot's weight "
                "(qmb_default_options(); --contact-on, --contact-off)",
                (double)g->opt.contact_on_frac, (double)g->opt.contact_off_frac);
  if (!a->nopt_set) gen_default(g, "solver options = qmb_default_options() (--opt FIELD=V)");
  if (g->opt.max_iter < 1 || g->opt.max_iter > 100)
    qt_usage_error("--opt max_iter=%d: must be in 1..100", g->opt.max_iter);
}

void gen_build(gen *g, const gen_args *a) {
  const mjModel *m = g->m;
  int b;
  build_bodies(g, a);
  build_encoders(g, a);
  /* in body order, which is topological */
  for (b = g->root + 1; b < m->nbody; b++) {
    if (!g->in_tree[b]) continue;
    if (g->est[b] >= 0)
      gen_build_joint(g, a, b);
    else if (m->body_jntnum[b] == 0)
      fold_body(g, b);
    else
      build_kin_body(g, b);
  }
  for (b = 0; b < g->nbody; b++)
    if (!(g->body[b].mass > 1e3 * GEN_BOUNDMASS))
      qt_die("estimated body '%s' has no mass", bname(m, g->body[b].bid));
  gen_build_imu(g, a);
  gen_build_contacts(g, a);
  build_options(g, a);
}
