/* gen_args.c - qmb-gen: the command line (getopt_long, strict numbers) and
 * options files (--opts-file: more command-line options, one or more per
 * line, '#' starts a comment), e.g. the sensors of a URDF robot. */
#define _POSIX_C_SOURCE 200809L
#include <getopt.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "gen.h"

static void usage(FILE *f) {
  fprintf(
      f,
      "usage: qmb-gen --name NAME [options] MODEL.{xml,urdf}\n"
      "Reads an MJCF or a URDF through MuJoCo and writes the qmb estimator model as C:\n"
      "  <dir>/qmb_model_<name>.c, <dir>/qmb_model_<name>.h and the capacities it needs,\n"
      "  <dir>/qmb_config_<name>.h (for QMB_CONFIG_FILE)\n"
      "\n"
      "model:\n"
      "  --name NAME            C name of the model (qmb_model_NAME) [required]\n"
      "  --bodies A,B,...       estimated bodies; the first is the root and must carry the\n"
      "                         free joint (default: the first free-joint body only); all\n"
      "                         other bodies below the root become kinematic links, or fold\n"
      "                         into their parent when they have no joint\n"
      "  --encoders all|J1,...  the encoders, in input order (default: the jointpos sensors,\n"
      "                         or every hinge in model order when there are none)\n"
      "  --axis-tol D           m: hinge axes of one joint that miss a common point by at most\n"
      "                         D are merged into that point (an approximation, its error is\n"
      "                         reported); larger misses are written exactly as offsets\n"
      "                         between the hinges (hinge.pos) (default 0)\n"
      "  --list                 print the model's body tree (after URDF preparation) and exit\n"
      "  --opts-file FILE       read more options from FILE (whitespace-separated, '#' comments)\n"
      "output:\n"
      "  --out-dir DIR          output directory (default .)\n"
      "  --out-c F, --out-h F, --out-config F   explicit output paths instead\n"
      "  --save-prepared F      write the prepared URDF (what MuJoCo loaded) to F\n"
      "sites and sensors:\n"
      "  --site NAME=BODY[:X,Y,Z[:ROT]]  define a site on a body (a URDF link): position in\n"
      "                         the body frame, ROT = R,P,Y (rad, URDF rpy) or W,X,Y,Z\n"
      "  --imu-site NAME        the IMU: a site, a --site, a URDF sensor or a body frame\n"
      "                         (default: 'imu', else the only site with an accelerometer or\n"
      "                         gyro); 'none' = no IMU\n"
      "  --gyro-axes AXES       gyro axes present, subset of xyz or none (default: xyz when a\n"
      "                         gyro sensor is on the IMU site, else none); restricts a 3-axis\n"
      "                         gyro (NAO V3/V4: xy) or declares one on a --site\n"
      "  --accelerometer yes|no (default: whether an accelerometer is on the IMU site)\n"
      "  --acc-noise D          accelerometer noise density m/s^2/sqrt(Hz) (default 0.012)\n"
      "  --gyro-noise D         gyro noise density rad/s/sqrt(Hz) (default 0.001)\n"
      "  --acc-range R          accelerometer saturation m/s^2 (default 19.6133 = 2 g; 0 none)\n"
      "  --gyro-range R         gyro saturation rad/s (default 8.72665 = 500 deg/s; 0 none)\n");
  fprintf(
      f,
      "contacts:\n"
      "  --contact SITE[:PREFIX]  a foot contact at SITE (a site, --site or body frame, z =\n"
      "                         sole normal); its force sensors are the sites named PREFIX*,\n"
      "                         or without PREFIX one normal force for the whole foot\n"
      "                         (repeatable; default sole_l:fsr_l_ and sole_r:fsr_r_)\n"
      "  --no-contacts          no contacts at all (else missing contact sites are an error)\n"
      "  --fsr-prefix P         force-sensor sites = all sites named P*, in site order\n"
      "                         (default fsr_)\n"
      "  --contact-on F         touchdown load, fraction of the robot's weight\n"
      "                         (opt.contact_on_frac; default qmb_default_options())\n"
      "  --contact-off F        lift-off load, fraction of the weight (opt.contact_off_frac)\n"
      "process noise (qmb_body):\n"
      "  --acc-std S            m/s^2, unknown linear-acceleration input of a body (default 5)\n"
      "  --angacc-std S         rad/s^2, unknown angular-acceleration input (default 50)\n"
      "  --pos-std0 S           initial position/orientation std (default 0.01)\n"
      "  --vel-std0 S           initial velocity std (default 0.1)\n"
      "  --root-acc-std S, --root-angacc-std S, --root-pos-std0 S, --root-vel-std0 S\n"
      "                         the same for the root (defaults 5, 20, 0.01, 0.1); the root's\n"
      "                         acc_std is unused when its IMU has an accelerometer\n"
      "  --set BODY.FIELD=V     one body's acc_std / angacc_std / pos_std0 / vel_std0\n"
      "solver (qmb_options; defaults from qmb_default_options()):\n"
      "  --opt FIELD=V          any qmb_options field, e.g. project_vel=0, max_iter=4,\n"
      "                         tol=1e-6, comp_joint_pos=1e-8\n"
      "checks:\n"
      "  --no-check             skip the self-check (the table's forward kinematics and CoM\n"
      "                         against MuJoCo at 200 random configurations, <= 1e-9)\n"
      "  -h, --help\n"
      "Exit status: 0 written, 1 the model cannot be mapped (nothing written), 2 bad usage.\n");
}

enum {
  O_NAME = 256,
  O_BODIES,
  O_ENCODERS,
  O_AXIS_TOL,
  O_LIST,
  O_OPTS_FILE,
  O_OUT_DIR,
  O_OUT_C,
  O_OUT_H,
  O_OUT_CONFIG,
  O_SAVE_PREPARED,
  O_SITE,
  O_IMU_SITE,
  O_GYRO_AXES,
  O_ACCELEROMETER,
  O_ACC_NOISE,
  O_GYRO_NOISE,
  O_ACC_RANGE,
  O_GYRO_RANGE,
  O_CONTACT,
  O_NO_CONTACTS,
  O_FSR_PREFIX,
  O_CONTACT_ON,
  O_CONTACT_OFF,
  O_ACC_STD,
  O_ANGACC_STD,
  O_POS_STD0,
  O_VEL_STD0,
  O_ROOT_ACC_STD,
  O_ROOT_ANGACC_STD,
  O_ROOT_POS_STD0,
  O_ROOT_VEL_STD0,
  O_SET,
  O_OPT,
  O_NO_CHECK
};

static const struct option long_opts[] = {
    {"name", required_argument, NULL, O_NAME},
    {"bodies", required_argument, NULL, O_BODIES},
    {"encoders", required_argument, NULL, O_ENCODERS},
    {"axis-tol", required_argument, NULL, O_AXIS_TOL},
    {"list", no_argument, NULL, O_LIST},
    {"opts-file", required_argument, NULL, O_OPTS_FILE},
    {"out-dir", required_argument, NULL, O_OUT_DIR},
    {"out-c", required_argument, NULL, O_OUT_C},
    {"out-h", required_argument, NULL, O_OUT_H},
    {"out-config", required_argument, NULL, O_OUT_CONFIG},
    {"save-prepared", required_argument, NULL, O_SAVE_PREPARED},
    {"site", required_argument, NULL, O_SITE},
    {"imu-site", required_argument, NULL, O_IMU_SITE},
    {"gyro-axes", required_argument, NULL, O_GYRO_AXES},
    {"accelerometer", required_argument, NULL, O_ACCELEROMETER},
    {"acc-noise", required_argument, NULL, O_ACC_NOISE},
    {"gyro-noise", required_argument, NULL, O_GYRO_NOISE},
    {"acc-range", required_argument, NULL, O_ACC_RANGE},
    {"gyro-range", required_argument, NULL, O_GYRO_RANGE},
    {"contact", required_argument, NULL, O_CONTACT},
    {"no-contacts", no_argument, NULL, O_NO_CONTACTS},
    {"fsr-prefix", required_argument, NULL, O_FSR_PREFIX},
    {"contact-on", required_argument, NULL, O_CONTACT_ON},
    {"contact-off", required_argument, NULL, O_CONTACT_OFF},
    {"acc-std", required_argument, NULL, O_ACC_STD},
    {"angacc-std", required_argument, NULL, O_ANGACC_STD},
    {"pos-std0", required_argument, NULL, O_POS_STD0},
    {"vel-std0", required_argument, NULL, O_VEL_STD0},
    {"root-acc-std", required_argument, NULL, O_ROOT_ACC_STD},
    {"root-angacc-std", required_argument, NULL, O_ROOT_ANGACC_STD},
    {"root-pos-std0", required_argument, NULL, O_ROOT_POS_STD0},
    {"root-vel-std0", required_argument, NULL, O_ROOT_VEL_STD0},
    {"set", required_argument, NULL, O_SET},
    {"opt", required_argument, NULL, O_OPT},
    {"no-check", no_argument, NULL, O_NO_CHECK},
    {"help", no_argument, NULL, 'h'},
    {NULL, 0, NULL, 0}};

static void num_default(gen_num *n, double v) {
  n->v = v;
  n->given = 0;
}

static void num_set(gen_num *n, const char *opt, const char *s, double lo, double hi) {
  n->v = qt_opt_double(opt, s, lo, hi);
  n->given = 1;
}

static void args_default(gen_args *a) {
  memset(a, 0, sizeof *a);
  a->out_dir = ".";
  a->gyro_axes = -1;
  a->accelerometer = -1;
  /* the default NAO sensor model of tools/sim at dt = 5 ms (the library
   * uses sigma_sample = density / sqrt(dt)): acc sigma 0.15 m/s^2 + LSB
   * 0.17 m/s^2 + bias 0.05 -> 0.165 m/s^2 -> 0.012; gyro sigma 0.0087 rad/s
   * + LSB + bias 0.01 -> 0.013 rad/s -> 0.001. The gyro's bias is a state
   * of the filter (opt.gyro_bias_*); its white noise and LSB alone would be
   * 0.00062. Measured with that: the realistic walk's gyro-axis error 1.01x
   * the raw gyro's instead of 1.03x, but the twin's CoM 6.0 mm instead of
   * 5.6 and the stock humanoid's twist yaw 1.4 deg instead of 0.9 (robots
   * tests): the larger value also covers the unmodelled scale (5 %) and
   * misalignment of a real gyro, so it stays. */
  num_default(&a->acc_noise, 0.012);
  num_default(&a->gyro_noise, 0.001);
  num_default(&a->acc_range, 2.0 * 9.80665);                           /* 2 g */
  num_default(&a->gyro_range, 500.0 * 3.14159265358979323846 / 180.0); /* 500 deg/s */
  a->fsr_prefix = "fsr_";
  num_default(&a->axis_tol, 0.0);
  num_default(&a->acc_std, 5.0);
  num_default(&a->angacc_std, 50.0);
  num_default(&a->pos_std0, 0.01);
  num_default(&a->vel_std0, 0.1);
  num_default(&a->root_acc_std, 5.0);
  num_default(&a->root_angacc_std, 20.0);
  num_default(&a->root_pos_std0, 0.01);
  num_default(&a->root_vel_std0, 0.1);
}

static int parse_axes(const char *opt, const char *s) {
  int m = 0;
  const char *p;
  if (strcmp(s, "none") == 0) return 0;
  if (!*s) qt_usage_error("%s: empty (give a subset of xyz, or none)", opt);
  for (p = s; *p; p++) {
    int bit = *p == 'x' ? 1 : *p == 'y' ? 2 : *p == 'z' ? 4 : 0;
    if (!bit || (m & bit)) qt_usage_error("%s: '%s' is not a subset of xyz", opt, s);
    m |= bit;
  }
  return m;
}

/* "a,b,c" -> exactly n (3 or 4) finite numbers, or the count found (lists of 3 or 4) */
static int parse_vec(const char *opt, const char *s, double *v, int nmax) {
  char *t = qt_strdup(s), *names[8];
  int n = split_list(t, names, 8), i;
  if (n < 1 || n > nmax) qt_usage_error("%s: '%s' is not a list of up to %d numbers", opt, s, nmax);
  for (i = 0; i < n; i++) v[i] = qt_opt_double(opt, names[i], -1e6, 1e6);
  free(t);
  return n;
}

/* NAME=BODY[:X,Y,Z[:R,P,Y | :W,X,Y,Z]] */
static void parse_site(gen_args *a, const char *s) {
  char *t = qt_strdup(s), *eq = strchr(t, '='), *c1, *c2;
  gen_site_def *d;
  if (!eq || eq == t || !eq[1])
    qt_usage_error("--site: expected NAME=BODY[:X,Y,Z[:ROT]], got '%s'", s);
  *eq = '\0';
  a->site = realloc(a->site, sizeof *a->site * (size_t)(a->nsite + 1));
  if (!a->site) qt_die("out of memory");
  d = &a->site[a->nsite++];
  memset(d, 0, sizeof *d);
  d->name = t;
  d->body = eq + 1;
  d->origin = "--site";
  q_ident(d->quat);
  c1 = strchr(d->body, ':');
  if (c1) {
    *c1 = '\0';
    c2 = strchr(c1 + 1, ':');
    if (c2) *c2 = '\0';
    if (parse_vec("--site", c1 + 1, d->pos, 3) != 3)
      qt_usage_error("--site %s: the position needs 3 numbers", d->name);
    if (c2) {
      double r[4];
      int n = parse_vec("--site", c2 + 1, r, 4);
      if (n == 3) {
        q_from_rpy(d->quat, r);
      } else if (n == 4) {
        memcpy(d->quat, r, sizeof r);
        if (!qt_quat_normalize(d->quat))
          qt_usage_error("--site %s: the quaternion is zero", d->name);
        q_normalize(d->quat);
      } else {
        qt_usage_error("--site %s: the rotation needs 3 (rpy) or 4 (quaternion) numbers", d->name);
      }
    }
  }
  if (!*d->body) qt_usage_error("--site %s: no body", d->name);
}

static void add_override(int *n, gen_override **list, const char *opt, const char *s) {
  const char *eq = strchr(s, '=');
  gen_override *o;
  if (!eq || eq == s || !eq[1]) qt_usage_error("%s: expected NAME=VALUE, got '%s'", opt, s);
  *list = realloc(*list, sizeof **list * (size_t)(*n + 1));
  if (!*list) qt_die("out of memory");
  o = &(*list)[(*n)++];
  o->lhs = qt_strdup(s);
  o->lhs[eq - s] = '\0';
  o->rhs = o->lhs + (eq - s) + 1;
}

static void add_opt(gen_args *a, const char *field, const char *value) {
  char buf[256];
  snprintf(buf, sizeof buf, "%s=%s", field, value);
  add_override(&a->nopt_set, &a->opt_set, "--opt", buf);
}

/* --- options files --------------------------------------------------------- */

typedef struct argvec_ {
  int n, cap;
  char **v;
} argvec;

/* the expanded argv of gen_args_parse: gen_args points into it, so it stays
 * reachable until exit (volatile: the store is not optimised away) */
static char **volatile args_kept;

static void av_push(argvec *v, char *s) {
  if (v->n + 1 >= v->cap) {
    v->cap = v->cap ? 2 * v->cap : 64;
    v->v = realloc(v->v, sizeof(char *) * (size_t)v->cap);
    if (!v->v) qt_die("out of memory");
  }
  v->v[v->n++] = s;
  v->v[v->n] = NULL;
}

static void append(char *dst, size_t cap, const char *s) {
  size_t n = strlen(dst);
  if (n + strlen(s) + 2 < cap) {
    if (n) dst[n++] = ' ';
    strcpy(dst + n, s);
  }
}

static void read_opts_file(gen_args *a, argvec *out, const char *path) {
  FILE *f = fopen(path, "r");
  char line[4096];
  if (!f) qt_usage_error("--opts-file: cannot read '%s'", path);
  {
    char head[4200];
    snprintf(head, sizeof head, "%s:", path);
    append(a->expanded, sizeof a->expanded, head);
  }
  while (fgets(line, sizeof line, f)) {
    char *hash = strchr(line, '#'), *tok, *save = NULL;
    if (hash) *hash = '\0';
    for (tok = strtok_r(line, " \t\r\n", &save); tok; tok = strtok_r(NULL, " \t\r\n", &save)) {
      if (strcmp(tok, "--opts-file") == 0 || starts_with(tok, "--opts-file="))
        qt_usage_error("%s: an options file cannot name another one", path);
      av_push(out, qt_strdup(tok));
      append(a->expanded, sizeof a->expanded, tok);
    }
  }
  if (ferror(f)) qt_usage_error("--opts-file: cannot read '%s'", path);
  fclose(f);
}

static void expand_opts_files(gen_args *a, int argc, char **argv, argvec *out) {
  int i;
  av_push(out, argv[0]);
  for (i = 1; i < argc; i++) {
    if (strcmp(argv[i], "--") == 0) {
      for (; i < argc; i++) av_push(out, argv[i]);
      break;
    }
    if (strcmp(argv[i], "--opts-file") == 0) {
      if (i + 1 >= argc) qt_usage_error("--opts-file needs a file");
      read_opts_file(a, out, argv[++i]);
    } else if (starts_with(argv[i], "--opts-file=")) {
      read_opts_file(a, out, argv[i] + strlen("--opts-file="));
    } else {
      av_push(out, argv[i]);
    }
  }
}

/* --contact SITE[:PREFIX] */
static void parse_contact(gen_args *a, const char *v) {
  char *s = qt_strdup(v), *colon = strchr(s, ':');
  gen_contact_opt *o;
  if (colon && (colon == s || !colon[1]))
    qt_usage_error("--contact: expected SITE or SITE:PREFIX, got '%s'", v);
  if (!*s) qt_usage_error("--contact: empty site name");
  if (a->ncontact_opt >= GEN_MAX_CONTACTS)
    qt_usage_error("--contact: at most %d contacts", GEN_MAX_CONTACTS);
  a->contact_opt = realloc(a->contact_opt, sizeof *o * (size_t)(a->ncontact_opt + 1));
  if (!a->contact_opt) qt_die("out of memory");
  o = &a->contact_opt[a->ncontact_opt++];
  o->site = s;
  o->prefix = NULL;
  if (colon) {
    *colon = '\0';
    o->prefix = colon + 1;
  }
}

/* the options on the model, its outputs and the estimated structure: 1 if
 * option c is one of them */
static int model_option(gen_args *a, int c, const char *v) {
  switch (c) {
    case O_NAME: a->name = v; break;
    case O_BODIES: a->bodies_arg = qt_strdup(v); break;
    case O_ENCODERS: a->encoders_arg = qt_strdup(v); break;
    case O_AXIS_TOL: num_set(&a->axis_tol, "--axis-tol", v, 0, 1); break;
    case O_LIST: a->list = 1; break;
    case O_OUT_DIR: a->out_dir = v; break;
    case O_OUT_C: a->out_c = v; break;
    case O_OUT_H: a->out_h = v; break;
    case O_OUT_CONFIG: a->out_config = v; break;
    case O_SAVE_PREPARED: a->save_prepared = v; break;
    case O_SET:
      add_override(&a->nbody_set, &a->body_set, "--set", v);
      qt_opt_double("--set", a->body_set[a->nbody_set - 1].rhs, 0, 1e6);
      break;
    case O_OPT: add_override(&a->nopt_set, &a->opt_set, "--opt", v); break;
    case O_NO_CHECK: a->no_check = 1; break;
    default: return 0;
  }
  return 1;
}

/* the sensor and contact options: 1 if option c is one of them */
static int sensor_option(gen_args *a, int c, const char *v) {
  switch (c) {
    case O_SITE: parse_site(a, v); break;
    case O_IMU_SITE: a->imu_site = v; break;
    case O_GYRO_AXES: a->gyro_axes = parse_axes("--gyro-axes", v); break;
    case O_ACCELEROMETER:
      if (strcmp(v, "yes") == 0)
        a->accelerometer = 1;
      else if (strcmp(v, "no") == 0)
        a->accelerometer = 0;
      else
        qt_usage_error("--accelerometer: '%s' is not yes or no", v);
      break;
    case O_ACC_NOISE: num_set(&a->acc_noise, "--acc-noise", v, 1e-12, 1e3); break;
    case O_GYRO_NOISE: num_set(&a->gyro_noise, "--gyro-noise", v, 1e-12, 1e3); break;
    case O_ACC_RANGE: num_set(&a->acc_range, "--acc-range", v, 0, 1e6); break;
    case O_GYRO_RANGE: num_set(&a->gyro_range, "--gyro-range", v, 0, 1e6); break;
    case O_CONTACT: parse_contact(a, v); break;
    case O_NO_CONTACTS: a->no_contacts = 1; break;
    case O_FSR_PREFIX:
      a->fsr_prefix = v;
      a->fsr_prefix_given = 1;
      break;
    case O_CONTACT_ON:
      qt_opt_double("--contact-on", v, 0, 1);
      add_opt(a, "contact_on_frac", v);
      break;
    case O_CONTACT_OFF:
      qt_opt_double("--contact-off", v, 0, 1);
      add_opt(a, "contact_off_frac", v);
      break;
    default: return 0;
  }
  return 1;
}

/* the process-noise options: 1 if option c is one of them */
static int noise_option(gen_args *a, int c, const char *v) {
  switch (c) {
    case O_ACC_STD: num_set(&a->acc_std, "--acc-std", v, 0, 1e6); break;
    case O_ANGACC_STD: num_set(&a->angacc_std, "--angacc-std", v, 0, 1e6); break;
    case O_POS_STD0: num_set(&a->pos_std0, "--pos-std0", v, 1e-12, 1e6); break;
    case O_VEL_STD0: num_set(&a->vel_std0, "--vel-std0", v, 1e-12, 1e6); break;
    case O_ROOT_ACC_STD: num_set(&a->root_acc_std, "--root-acc-std", v, 0, 1e6); break;
    case O_ROOT_ANGACC_STD: num_set(&a->root_angacc_std, "--root-angacc-std", v, 0, 1e6); break;
    case O_ROOT_POS_STD0: num_set(&a->root_pos_std0, "--root-pos-std0", v, 1e-12, 1e6); break;
    case O_ROOT_VEL_STD0: num_set(&a->root_vel_std0, "--root-vel-std0", v, 1e-12, 1e6); break;
    default: return 0;
  }
  return 1;
}

/* the model file, the table's name (a C identifier) and the options that
 * are checked together */
static void check_args(gen_args *a, const argvec *av) {
  for (int i = optind; i < av->n; i++) {
    if (a->model) qt_usage_error("more than one model file given ('%s', '%s')", a->model, av->v[i]);
    a->model = av->v[i];
  }
  if (!a->model) qt_usage_error("no model file given");
  if (!a->name) qt_usage_error("--name is required");
  for (const char *p = a->name; *p; p++) {
    int ok = (*p >= 'a' && *p <= 'z') || (*p >= 'A' && *p <= 'Z') || *p == '_' ||
             (p != a->name && *p >= '0' && *p <= '9');
    if (!ok) qt_usage_error("--name '%s' is not a C identifier", a->name);
  }
  if (!*a->name) qt_usage_error("--name is empty");
  for (int i = 0; i < a->nopt_set; i++) gen_opt_validate(a->opt_set[i].lhs, a->opt_set[i].rhs);
  if (a->no_contacts && a->ncontact_opt)
    qt_usage_error("--no-contacts and --contact contradict each other");
}

void gen_args_parse(gen_args *a, int argc, char **argv) {
  argvec av = {0, 0, NULL};
  int c;
  args_default(a);
  for (int i = 0; i < argc; i++)
    append(a->command, sizeof a->command, i == 0 ? "qmb-gen" : argv[i]);
  expand_opts_files(a, argc, argv, &av);
  optind = 1;
  while ((c = qt_getopt(av.n, av.v, long_opts, usage)) != -1) {
    const char *v = optarg;
    if (!model_option(a, c, v) && !sensor_option(a, c, v) && !noise_option(a, c, v))
      qt_option_error(c, av.v);
  }
  check_args(a, &av);
  args_kept = av.v; /* av.v and its strings stay alive: a points into them */
}
