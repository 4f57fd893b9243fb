/* gen_write.c - qmb-gen: writing the table (qmb_model_<name>.c), its header
 * (qmb_model_<name>.h: counts, capacity guards, names) and the capacities it
 * needs (qmb_config_<name>.h, for QMB_CONFIG_FILE). Every file is written to
 * path.tmp and renamed, so a failed run never leaves a half file. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "gen.h"

/* a number that reads back exactly; integers without exponent noise */
static void pnum(FILE *f, double v) {
  char buf[64];
  if (v == 0) v = 0; /* no -0 */
  if (v == floor(v) && fabs(v) < 1e15) {
    snprintf(buf, sizeof buf, "%.1f", v);
    fputs(buf, f);
    return;
  }
  snprintf(buf, sizeof buf, "%.17g", v);
  /* prefer the shortest representation that round-trips */
  {
    int p;
    for (p = 1; p <= 17; p++) {
      char t[64];
      snprintf(t, sizeof t, "%.*g", p, v);
      if (strtod(t, NULL) == v) {
        strcpy(buf, t);
        break;
      }
    }
  }
  /* keep it a floating constant */
  if (!strpbrk(buf, ".eEn")) strcat(buf, ".0");
  fputs(buf, f);
}

static void pvec(FILE *f, const double *v, int n) {
  int i;
  fputs("{ ", f);
  for (i = 0; i < n; i++) {
    if (i) fputs(", ", f);
    pnum(f, v[i]);
  }
  fputs(" }", f);
}

/* the text before a field, then its value */
static void pnum_at(FILE *f, const char *before, double v) {
  fputs(before, f);
  pnum(f, v);
}

static void pvec_at(FILE *f, const char *before, const double *v, int n) {
  fputs(before, f);
  pvec(f, v, n);
}

static void phinge(FILE *f, const g_hinge *h) {
  pvec_at(f, "{ .axis = ", h->axis, 3);
  pvec_at(f, ", .pos = ", h->pos, 3);
  fprintf(f, ", .encoder = %d, .scale = ", h->encoder);
  pnum(f, h->scale);
  pnum_at(f, ", .offset = ", h->offset);
  fputs(" }", f);
}

static void upper_ident(char *dst, const char *src, size_t n) {
  size_t i;
  for (i = 0; src[i] && i + 1 < n; i++) {
    char ch = src[i];
    if (ch >= 'a' && ch <= 'z')
      ch = (char)(ch - 'a' + 'A');
    else if (!((ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9')))
      ch = '_';
    dst[i] = ch;
  }
  dst[i] = '\0';
}

/* C string literal of a name */
static void pstr(FILE *f, const char *s) {
  fputc('"', f);
  for (; s && *s; s++) {
    if (*s == '"' || *s == '\\') fputc('\\', f);
    if ((unsigned char)*s < 32)
      fprintf(f, "\\%03o", (unsigned)(unsigned char)*s);
    else
      fputc(*s, f);
  }
  fputc('"', f);
}

static const char *axes_str(unsigned m, char buf[8]) {
  int n = 0;
  if (m & 1u) buf[n++] = 'x';
  if (m & 2u) buf[n++] = 'y';
  if (m & 4u) buf[n++] = 'z';
  if (!n) {
    strcpy(buf, "none");
    return buf;
  }
  buf[n] = '\0';
  return buf;
}

static const char *enc_str(const gen *g, const g_hinge *h, char *buf, size_t n) {
  if (h->jid < 0)
    snprintf(buf, n, "fixed");
  else if (h->encoder < 0)
    snprintf(buf, n, "%s: unmeasured", jname(g->m, h->jid));
  else if (g->enc_jid[h->encoder] == h->jid)
    snprintf(buf, n, "%s: encoder %d", jname(g->m, h->jid), h->encoder);
  else
    snprintf(buf, n, "%s: %g x encoder %d (%s)", jname(g->m, h->jid), h->scale, h->encoder,
             jname(g->m, g->enc_jid[h->encoder]));
  return buf;
}
/* the capacities the table needs (the library's lower bounds applied) */
typedef struct caps_ {
  int bodies, joints, hinges, kin, encoders, imus, contacts, fsr, fsr_per_contact, posfix, rows,
      iter;
} caps;

static int at_least(int n, int lo) { return n > lo ? n : lo; }

static caps needed(const gen *g) {
  caps c;
  int i;
  memset(&c, 0, sizeof c);
  for (i = 0; i < g->ncontact; i++)
    if (g->contact[i].nfsr > c.fsr_per_contact) c.fsr_per_contact = g->contact[i].nfsr;
  for (i = 0; i < g->njoint; i++)
    if (g->joint[i].nhinge > c.hinges) c.hinges = g->joint[i].nhinge;
  c.bodies = at_least(g->nbody, 1);
  c.joints = at_least(g->njoint, 1);
  c.hinges = at_least(c.hinges, 1);
  c.kin = at_least(g->nkin, 1);
  c.encoders = at_least(g->nenc, 1);
  c.imus = at_least(g->nimu, 1);
  c.contacts = at_least(g->ncontact, 1);
  c.fsr = at_least(g->nfsr, 1);
  c.fsr_per_contact = at_least(c.fsr_per_contact, 1);
  c.posfix = 1;
  /* at most 6 constraint rows per joint and per contact (qmb_model_check) */
  c.rows = at_least(6 * (g->njoint + g->ncontact), 6);
  c.iter = at_least(g->opt.max_iter, 1);
  return c;
}

/* the banner's title and source */
static void banner_head(FILE *f, const gen *g, const gen_args *a, const char *file) {
  fprintf(f,
          "/* %s\n"
          " *\n"
          " * ******************************************************************\n"
          " * *  GENERATED FILE - DO NOT EDIT.                                 *\n"
          " * *  Written by qmb-gen (tools/gen) from a model; every build      *\n"
          " * *  writes it anew, so changes made here are lost. Change the     *\n"
          " * *  model or the qmb-gen options instead.                         *\n"
          " * ******************************************************************\n"
          " *\n",
          file);
  fprintf(
      f, " * source model: %s (%s, MuJoCo %d)\n", a->model,
      g->urdf ? "URDF, prepared: geometry dropped, root floating, jointless links folded" : "MJCF",
      mj_version());
  fprintf(f, " * command:     %s\n", a->command);
  if (a->expanded[0]) fprintf(f, " * options file %s\n", a->expanded);
}

/* the banner's bodies, joints, kinematic links and folded frames */
static void banner_tree(FILE *f, const gen *g) {
  const mjModel *m = g->m;
  char buf[512];
  fprintf(f, " *\n * estimated bodies (%d):\n", g->nbody);
  for (int i = 0; i < g->nbody; i++) {
    const g_body *B = &g->body[i];
    fprintf(f,
            " *   %2d %-12s mass %.6g kg, acc_std %g m/s^2, angacc_std %g rad/s^2, "
            "pos_std0 %g, vel_std0 %g",
            i, bname(m, B->bid), B->mass, B->acc_std, B->angacc_std, B->pos_std0, B->vel_std0);
    if (B->nfolded) fprintf(f, " (with %d rigidly attached bodies)", B->nfolded);
    fputc('\n', f);
  }
  fprintf(f, " * joints (%d):\n", g->njoint);
  for (int i = 0; i < g->njoint; i++) {
    const g_joint *J = &g->joint[i];
    fprintf(f, " *   %2d %s -> %s:", i, bname(m, g->body[J->parent].bid),
            bname(m, g->body[J->child].bid));
    for (int h = 0; h < J->nhinge; h++)
      fprintf(f, " [%s]", enc_str(g, &J->hinge[h], buf, sizeof buf));
    fprintf(f, " (%s)\n", gen_joint_form(J, buf, sizeof buf));
  }
  fprintf(f, " * kinematic links (%d):\n", g->nkin);
  for (int i = 0; i < g->nkin; i++) {
    const g_kin *K = &g->kin[i];
    fprintf(f, " *   %2d %-14s on %s, parent %d, mass %.6g kg, [%s]\n", i, K->name,
            bname(m, g->body[K->body].bid), K->parent, K->mass,
            enc_str(g, &K->hinge, buf, sizeof buf));
  }
  if (g->nfolded)
    fprintf(f, " * folded frames: %d bodies without joints ride on their parents (mass merged)\n",
            g->nfolded);
}

/* the banner's IMU, contacts, encoders and force sensors, mass */
static void banner_sensors(FILE *f, const gen *g, const gen_args *a) {
  const mjModel *m = g->m;
  if (g->nimu) {
    char ax[8];
    fprintf(
        f,
        " * IMU: site '%s' on %s, accelerometer %s, gyro axes %s, acc_noise %g m/s^2/sqrt(Hz),\n"
        " *      gyro_noise %g rad/s/sqrt(Hz), acc_range %g m/s^2, gyro_range %g rad/s\n",
        g->imu.site.name, bname(m, g->body[g->imu.site.body].bid), g->imu.has_acc ? "yes" : "no",
        axes_str(g->imu.gyro_axes, ax), g->imu.acc_noise, g->imu.gyro_noise, g->imu.acc_range,
        g->imu.gyro_range);
  } else {
    fprintf(f, " * IMU: none\n");
  }
  fprintf(f, " * contacts (%d):", g->ncontact);
  for (int i = 0; i < g->ncontact; i++) {
    if (g->contact[i].normal)
      fprintf(f, " '%s' on %s (one normal force);", g->contact[i].site.name,
              bname(m, g->body[g->contact[i].site.body].bid));
    else
      fprintf(f, " '%s' on %s (%d force sensors);", g->contact[i].site.name,
              bname(m, g->body[g->contact[i].site.body].bid), g->contact[i].nfsr);
  }
  if (g->ncontact)
    fprintf(f, "\n *   touchdown at %g, lift-off at %g of the weight (%g N)",
            (double)g->opt.contact_on_frac, (double)g->opt.contact_off_frac,
            (double)m->body_subtreemass[g->root] * 9.81);
  fprintf(f, "\n * encoders (%d), force sensors (%d): see qmb_model_%s_enc_name / _fsr_name\n",
          g->nenc, g->nfsr, a->name);
  fprintf(f, " * total mass %.6g kg\n", (double)m->body_subtreemass[g->root]);
}

/* the banner's self-check, capacities and defaults applied */
static void banner_check(FILE *f, const gen *g, const gen_args *a) {
  caps c = needed(g);
  if (g->check.done) {
    const g_check *k = &g->check;
    fprintf(f,
            " * self-check (%d random configurations, against MuJoCo): exact mapping %.2g m, "
            "%.2g rad, CoM %.2g m\n",
            k->ntrial, k->exact_pos, k->exact_rot, k->exact_com);
    fprintf(f,
            " *   as written: bodies and sites %.3g m, %.3g rad; IMU %.3g m; soles %.3g m; CoM "
            "%.3g m\n",
            k->pos, k->rot, k->imu, k->sole, k->com);
  } else {
    fprintf(f, " * self-check: skipped (--no-check)\n");
  }
  fprintf(f,
          " * capacities needed (qmb_config_%s.h): bodies %d, joints %d, hinges %d, kin %d, "
          "encoders %d,\n *   imus %d, contacts %d, fsr %d (%d per contact), posfix %d, rows %d, "
          "iter %d\n",
          a->name, c.bodies, c.joints, c.hinges, c.kin, c.encoders, c.imus, c.contacts, c.fsr,
          c.fsr_per_contact, c.posfix, c.rows, c.iter);
  fprintf(f, " * defaults applied (%d):\n", g->nnote);
  for (int i = 0; i < g->nnote; i++) fprintf(f, " *   - %s\n", g->note[i]);
  fprintf(f, " */\n");
}

static void banner(FILE *f, const gen *g, const gen_args *a, const char *file) {
  banner_head(f, g, a, file);
  banner_tree(f, g);
  banner_sensors(f, g, a);
  banner_check(f, g, a);
}

static void write_header(FILE *f, const gen *g, const gen_args *a, const char *file) {
  char up[256], guard[300];
  caps c = needed(g);
  upper_ident(up, a->name, sizeof up);
  snprintf(guard, sizeof guard, "QMB_MODEL_%s_H", up);
  banner(f, g, a, file);
  fprintf(f, "#ifndef %s\n#define %s\n\n#include \"qmb/qmb.h\"\n\n", guard, guard);
  fprintf(f, "/* counts of this model */\n");
  fprintf(f, "#define QMB_MODEL_%s_NBODY %d\n", up, g->nbody);
  fprintf(f, "#define QMB_MODEL_%s_NJOINT %d\n", up, g->njoint);
  fprintf(f, "#define QMB_MODEL_%s_NKIN %d\n", up, g->nkin);
  fprintf(f, "#define QMB_MODEL_%s_NIMU %d\n", up, g->nimu);
  fprintf(f, "#define QMB_MODEL_%s_NCONTACT %d\n", up, g->ncontact);
  fprintf(f, "#define QMB_MODEL_%s_NENC %d\n", up, g->nenc);
  fprintf(f, "#define QMB_MODEL_%s_NFSR %d\n", up, g->nfsr);
  fprintf(f,
          "/* largest position error of the table's kinematics against the model's that the\n"
          " * self-check found (m; approximated joints, --axis-tol; -1: not checked) */\n");
  fprintf(f, "#define QMB_MODEL_%s_KIN_ERR %.3g\n\n", up, g->check.done ? g->check.pos : -1.0);
  fprintf(f,
          "/* the table protects itself: it must be compiled (and used) with capacities\n"
          " * at least as large as its counts (see include/qmb/qmb_config.h; qmb_config_%s.h\n"
          " * has exactly these) */\n",
          a->name);
#define CAP(macro, n)                                                                             \
  if ((n) > 1)                                                                                    \
  fprintf(f,                                                                                      \
          "#if %s < %d\n#error \"qmb_model_%s needs %s >= %d: build it against the matching qmb " \
          "library\"\n#endif\n",                                                                  \
          macro, (n), a->name, macro, (n))
  CAP("QMB_MAX_BODIES", g->nbody);
  CAP("QMB_MAX_JOINTS", g->njoint);
  CAP("QMB_MAX_HINGES", c.hinges);
  CAP("QMB_MAX_KIN", g->nkin);
  CAP("QMB_MAX_IMUS", g->nimu);
  CAP("QMB_MAX_CONTACTS", g->ncontact);
  CAP("QMB_MAX_ENCODERS", g->nenc);
  CAP("QMB_MAX_FSR", g->nfsr);
  CAP("QMB_MAX_FSR_PER_CONTACT", c.fsr_per_contact);
  CAP("QMB_MAX_ITER", g->opt.max_iter);
  CAP("QMB_MAX_ROWS", 6 * (g->njoint + g->ncontact));
#undef CAP
  fprintf(f, "\n#ifdef __cplusplus\nextern \"C\" {\n#endif\n\n");
  fprintf(f, "/* the model; check it once with qmb_model_check() */\n");
  fprintf(f, "extern const qmb_model qmb_model_%s;\n", a->name);
  fprintf(f,
          "/* model names: estimated bodies [NBODY], encoders (joints) [NENC],\n"
          " * force-sensor inputs [NFSR] (sites; a contact site's name: that foot's normal\n"
          " * force), kinematic links [NKIN] */\n");
  fprintf(f, "extern const char *const qmb_model_%s_body_name[];\n", a->name);
  fprintf(f, "extern const char *const qmb_model_%s_enc_name[];\n", a->name);
  fprintf(f, "extern const char *const qmb_model_%s_fsr_name[];\n", a->name);
  fprintf(f, "extern const char *const qmb_model_%s_kin_name[];\n", a->name);
  fprintf(f, "\n#ifdef __cplusplus\n}\n#endif\n\n#endif /* %s */\n", guard);
}

static void write_config(FILE *f, const gen *g, const gen_args *a, const char *file) {
  char up[256];
  caps c = needed(g);
  upper_ident(up, a->name, sizeof up);
  fprintf(f,
          "/* %s - GENERATED by qmb-gen, do not edit: the capacities of the qmb\n"
          " * library that qmb_model_%s needs (include/qmb/qmb_config.h). Build the library\n"
          " * and every user of it with -DQMB_CONFIG_FILE='\"%s\"' (the CMake function\n"
          " * qmb_add_library_sized does). */\n",
          file, a->name, file);
  fprintf(f, "#ifndef QMB_CONFIG_%s_H\n#define QMB_CONFIG_%s_H\n\n", up, up);
  const struct {
    const char *name;
    int n;
  } cap[] = {
      {"BODIES", c.bodies},     {"JOINTS", c.joints},     {"HINGES", c.hinges},
      {"KIN", c.kin},           {"ENCODERS", c.encoders}, {"IMUS", c.imus},
      {"CONTACTS", c.contacts}, {"FSR", c.fsr},           {"FSR_PER_CONTACT", c.fsr_per_contact},
      {"POSFIX", c.posfix},     {"ROWS", c.rows},         {"ITER", c.iter}};
  for (size_t i = 0; i < sizeof cap / sizeof cap[0]; i++)
    fprintf(f, "#define QMB_MAX_%s %d\n", cap[i].name, cap[i].n);
  fprintf(f, "\n#endif /* QMB_CONFIG_%s_H */\n", up);
}

static void write_names(FILE *f, const char *model, const char *what, const char **names, int n) {
  int i;
  fprintf(f, "const char *const qmb_model_%s_%s[] = {", model, what);
  for (i = 0; i < n; i++) {
    fputs(i ? ",\n  " : "\n  ", f);
    pstr(f, names[i]);
  }
  fprintf(f, "%sNULL\n};\n", n ? ",\n  " : "\n  ");
}

static void write_bodies(FILE *f, const gen *g) {
  fprintf(f, "  .body = {\n");
  for (int i = 0; i < g->nbody; i++) {
    const g_body *B = &g->body[i];
    fprintf(f, "    [%d] = { /* %s */\n      .mass = ", i, bname(g->m, B->bid));
    pnum(f, B->mass);
    pvec_at(f, ", .ipos = ", B->ipos, 3);
    pvec_at(f, ",\n      .inertia = ", B->inertia, 9);
    pnum_at(f, ",\n      .acc_std = ", B->acc_std);
    pnum_at(f, ", .angacc_std = ", B->angacc_std);
    pnum_at(f, ", .vel_std0 = ", B->vel_std0);
    pnum_at(f, ", .pos_std0 = ", B->pos_std0);
    fputs(" },\n", f);
  }
  fprintf(f, "  },\n");
}

static void write_joints(FILE *f, const gen *g) {
  const mjModel *m = g->m;
  if (g->njoint) fprintf(f, "  .joint = {\n");
  for (int i = 0; i < g->njoint; i++) {
    const g_joint *J = &g->joint[i];
    fprintf(
        f, "    [%d] = { /* %s -> %s */\n      .parent = %d, .child = %d,\n      .pos_parent = ", i,
        bname(m, g->body[J->parent].bid), bname(m, g->body[J->child].bid), J->parent, J->child);
    pvec(f, J->pos_parent, 3);
    pvec_at(f, ", .quat_parent = ", J->quat_parent, 4);
    pvec_at(f, ",\n      .pos_child = ", J->pos_child, 3);
    pvec_at(f, ", .quat_child = ", J->quat_child, 4);
    fprintf(f, ",\n      .nhinge = %d", J->nhinge);
    if (J->nhinge) {
      fputs(", .hinge = {", f);
      for (int h = 0; h < J->nhinge; h++) {
        fprintf(f, "\n        ");
        phinge(f, &J->hinge[h]);
        fprintf(f, ", /* %s */", jname(m, J->hinge[h].jid));
      }
      fputs("\n      }", f);
    }
    fputs(" },\n", f);
  }
  if (g->njoint) fprintf(f, "  },\n");
}

static void write_kins(FILE *f, const gen *g) {
  if (g->nkin) fprintf(f, "  .kin = {\n");
  for (int i = 0; i < g->nkin; i++) {
    const g_kin *K = &g->kin[i];
    fprintf(f, "    [%d] = { /* %s */\n      .body = %d, .parent = %d, .pos = ", i, K->name,
            K->body, K->parent);
    pvec(f, K->pos, 3);
    pvec_at(f, ", .quat = ", K->quat, 4);
    fputs(",\n      .hinge = ", f);
    phinge(f, &K->hinge);
    pnum_at(f, ",\n      .mass = ", K->mass);
    pvec_at(f, ", .ipos = ", K->ipos, 3);
    fputs(" },\n", f);
  }
  if (g->nkin) fprintf(f, "  },\n");
}

static void write_imu_contacts(FILE *f, const gen *g) {
  if (g->nimu) {
    const g_imu *I = &g->imu;
    fprintf(f, "  .imu = {\n    [0] = { /* site %s */\n      .body = %d, .pos = ", I->site.name,
            I->site.body);
    pvec(f, I->site.pos, 3);
    pvec_at(f, ", .quat = ", I->site.quat, 4);
    fprintf(f, ",\n      .has_acc = %d, .gyro_axes = %uu,\n      .acc_noise = ", I->has_acc,
            I->gyro_axes);
    pnum(f, I->acc_noise);
    pnum_at(f, ", .gyro_noise = ", I->gyro_noise);
    pnum_at(f, ", .acc_range = ", I->acc_range);
    pnum_at(f, ", .gyro_range = ", I->gyro_range);
    fputs(" },\n  },\n", f);
  }
  if (g->ncontact) fprintf(f, "  .contact = {\n");
  for (int i = 0; i < g->ncontact; i++) {
    const g_contact *C = &g->contact[i];
    fprintf(f, "    [%d] = { /* site %s */\n      .body = %d, .pos = ", i, C->site.name,
            C->site.body);
    pvec(f, C->site.pos, 3);
    pvec_at(f, ", .quat = ", C->site.quat, 4);
    fprintf(f, ",\n      .nfsr = %d, .fsr = {", C->nfsr);
    for (int k = 0; k < C->nfsr; k++) fprintf(f, "%s%d", k ? ", " : " ", C->fsr[k]);
    fputs(" } },\n", f);
  }
  if (g->ncontact) fprintf(f, "  },\n");
}

static void write_options(FILE *f, const gen *g) {
  double gr[3];
  for (int k = 0; k < 3; k++) gr[k] = (double)g->m->opt.gravity[k];
  pvec_at(f, "  .gravity = ", gr, 3);
  fputs(",\n", f);
  fprintf(f, "  .opt = {\n");
  for (int k = 0; k < gen_nopt_fields; k++) {
    double v = gen_opt_get(&g->opt, &gen_opt_fields[k]);
    fprintf(f, "    .%s = ", gen_opt_fields[k].name);
    if (gen_opt_fields[k].is_int)
      fprintf(f, "%d", (int)v);
    else
      pnum(f, v);
    fputs(",\n", f);
  }
  fprintf(f, "  },\n};\n\n");
}

/* the name tables of bodies, encoders, force sensors and kinematic links */
static void write_all_names(FILE *f, const gen *g, const gen_args *a) {
  const mjModel *m = g->m;
  int i;
  const char **names = (const char **)qt_calloc(
      (size_t)(g->nbody + g->nenc + g->nfsr + g->nkin + 1), sizeof(char *));
  for (i = 0; i < g->nbody; i++) names[i] = bname(m, g->body[i].bid);
  write_names(f, a->name, "body_name", names, g->nbody);
  for (i = 0; i < g->nenc; i++) names[i] = jname(m, g->enc_jid[i]);
  write_names(f, a->name, "enc_name", names, g->nenc);
  for (i = 0; i < g->nfsr; i++) names[i] = g->fsr_nm[i] ? g->fsr_nm[i] : "";
  write_names(f, a->name, "fsr_name", names, g->nfsr);
  for (i = 0; i < g->nkin; i++) names[i] = g->kin[i].name;
  write_names(f, a->name, "kin_name", names, g->nkin);
  free(names);
}

static void write_source(FILE *f, const gen *g, const gen_args *a, const char *file,
                         const char *hname) {
  banner(f, g, a, file);
  fprintf(f, "#include <stddef.h>\n\n#include \"%s\"\n\n", hname);
  fprintf(f, "const qmb_model qmb_model_%s = {\n", a->name);
  fprintf(f, "  .config_tag = QMB_CONFIG_TAG,\n");
  fprintf(f, "  .name = ");
  pstr(f, a->name);
  fprintf(f, ",\n");
  fprintf(f,
          "  .nbody = %d, .njoint = %d, .nkin = %d, .nimu = %d, .nposfix = 0, .ncontact = %d,\n"
          "  .nenc = %d, .nfsr = %d,\n",
          g->nbody, g->njoint, g->nkin, g->nimu, g->ncontact, g->nenc, g->nfsr);
  write_bodies(f, g);
  write_joints(f, g);
  write_kins(f, g);
  write_imu_contacts(f, g);
  write_options(f, g);
  write_all_names(f, g, a);
}

static const char *base_name(const char *p) {
  const char *s = strrchr(p, '/');
  return s ? s + 1 : p;
}

enum { W_SOURCE, W_HEADER, W_CONFIG };

/* write to path.tmp, then rename: a failed run never leaves a half file */
static void write_file(const char *path, const gen *g, const gen_args *a, int what,
                       const char *hname) {
  char tmp[4200];
  FILE *f;
  qt_path(tmp, sizeof tmp, "output", "%s.tmp", path);
  f = fopen(tmp, "w");
  if (!f) qt_die("cannot write %s", tmp);
  if (what == W_HEADER)
    write_header(f, g, a, base_name(path));
  else if (what == W_CONFIG)
    write_config(f, g, a, base_name(path));
  else
    write_source(f, g, a, base_name(path), hname);
  if (fclose(f) != 0) qt_die("cannot write %s", tmp);
  if (rename(tmp, path) != 0) qt_die("cannot rename %s to %s", tmp, path);
}

void gen_write_all(const gen *g, const gen_args *a, char *cpath, char *hpath, char *cfgpath,
                   size_t n) {
  if (a->out_c)
    qt_path(cpath, n, "--out-c", "%s", a->out_c);
  else
    qt_path(cpath, n, "output", "%s/qmb_model_%s.c", a->out_dir, a->name);
  if (a->out_h)
    qt_path(hpath, n, "--out-h", "%s", a->out_h);
  else
    qt_path(hpath, n, "output", "%s/qmb_model_%s.h", a->out_dir, a->name);
  if (a->out_config)
    qt_path(cfgpath, n, "--out-config", "%s", a->out_config);
  else
    qt_path(cfgpath, n, "output", "%s/qmb_config_%s.h", a->out_dir, a->name);
  write_file(cfgpath, g, a, W_CONFIG, NULL);
  write_file(hpath, g, a, W_HEADER, NULL);
  write_file(cpath, g, a, W_SOURCE, base_name(hpath));
}
