/* gen.h - qmb-gen's shared types: the command line, the model being built,
 * and the interfaces of its stages (one file each):
 *
 *   gen_args.c   command line and options files
 *   gen_load.c   reading the model: MJCF as it is, URDF prepared (meshes
 *                dropped, a free joint for the root, sensors read)
 *   gen_list.c   --list: the model tree
 *   gen_map.c    mapping MuJoCo's model onto qmb_model (bodies, folded
 *                frames, kinematic links, encoders, sites, IMU, contacts)
 *   gen_joint.c  one joint between estimated bodies (hinge axes, offsets)
 *   gen_check.c  the self-check against MuJoCo's kinematics
 *   gen_write.c  the table (.c), its header and the capacities header
 *   gen_util.c   small maths, names, notes
 */
#ifndef QMB_GEN_H
#define QMB_GEN_H

#include <stddef.h>
#include <stdio.h>

#include <mujoco/mujoco.h>

#include "qmb/qmb.h"
#include "qmb_tool.h"

#define GEN_MAX_CHAIN_HINGE 8
#define GEN_MAX_CONTACTS 8     /* the library's bound on QMB_MAX_CONTACTS */
#define GEN_EPS_POS 1e-12      /* a translation shorter than this is zero (m) */
#define GEN_EPS_AXIS 1e-12     /* hinge axes this close to one point meet there (m) */
#define GEN_BOUNDMASS 1e-12    /* MuJoCo's lower mass bound for prepared URDFs (kg) */
#define GEN_BOUNDINERTIA 1e-14 /* and inertia bound (kg m^2) */
#define GEN_CHECK_TOL 1e-9     /* self-check tolerance of exact mappings (m, rad) */

/* ------------------------------------------------------------------------- */
/* the command line                                                          */

/* a number option and whether the user gave it (else its default is noted) */
typedef struct gen_num_ {
  double v;
  int given;
} gen_num;

typedef struct gen_contact_opt_ {
  char *site;
  char *prefix; /* force-sensor sites PREFIX*; NULL: one normal force per foot */
} gen_contact_opt;

typedef struct gen_override_ {
  char *lhs;
  const char *rhs;
} gen_override;

/* a site defined on the command line (--site) or by a URDF <sensor> */
typedef struct gen_site_def_ {
  char *name;
  char *body; /* MuJoCo body (URDF link) name */
  double pos[3], quat[4];
  int acc, gyro;      /* sensors it carries (URDF sensors) */
  const char *origin; /* "--site" or "URDF sensor" */
} gen_site_def;

typedef struct gen_args_ {
  const char *model; /* MJCF or URDF file */
  const char *name;
  const char *out_dir, *out_c, *out_h, *out_config;
  const char *save_prepared; /* write the prepared URDF here */
  char *bodies_arg;
  char *encoders_arg;   /* NULL: jointpos sensors, or every hinge if none */
  const char *imu_site; /* NULL: default ("imu", or the only IMU-like site) */
  int gyro_axes;        /* -1: from the sensors, else a bit mask */
  int accelerometer;    /* -1: from the sensors, 0 / 1 */
  gen_num acc_noise, gyro_noise, acc_range, gyro_range;
  const char *fsr_prefix;
  int fsr_prefix_given;
  int ncontact_opt;
  gen_contact_opt *contact_opt;
  int no_contacts, no_check, list;
  gen_num axis_tol;
  gen_num acc_std, angacc_std, pos_std0, vel_std0;
  gen_num root_acc_std, root_angacc_std, root_pos_std0, root_vel_std0;
  int nbody_set;
  gen_override *body_set;
  int nopt_set;
  gen_override *opt_set;
  int nsite;
  gen_site_def *site;
  char command[8192];  /* the command line as given */
  char expanded[8192]; /* options read from options files */
} gen_args;

void gen_args_parse(gen_args *a, int argc, char **argv);

/* ------------------------------------------------------------------------- */
/* the model being built (plain doubles; written out as text at the end)     */

typedef struct g_hinge_ {
  double axis[3];
  double pos[3]; /* joints: origin offset from the previous hinge's origin */
  int encoder;
  double scale, offset;
  int jid; /* MuJoCo joint id, -1 = fixed */
} g_hinge;

typedef struct g_body_ {
  int bid; /* MuJoCo body id */
  double mass, ipos[3], inertia[9];
  int nfolded; /* rigidly attached bodies whose mass was merged in */
  double acc_std, angacc_std, vel_std0, pos_std0;
} g_body;

/* how a joint's hinge chain was written */
enum { G_JOINT_WELD, G_JOINT_POINT, G_JOINT_APPROX, G_JOINT_OFFSETS };

typedef struct g_joint_ {
  int parent, child;
  double pos_parent[3], quat_parent[4], pos_child[3], quat_child[4];
  int nhinge;
  g_hinge hinge[GEN_MAX_CHAIN_HINGE];
  int form;    /* G_JOINT_* */
  double miss; /* largest distance of a hinge axis from the common point (m) */
  /* the exact form (hinge origins on their axes), for the self-check of an
   * approximated joint */
  double ex_pos_parent[3], ex_hinge_pos[GEN_MAX_CHAIN_HINGE][3], ex_pos_child[3];
} g_joint;

typedef struct g_kin_ {
  int body, parent;
  double pos[3], quat[4];
  g_hinge hinge;
  double mass, ipos[3];
  char name[160];
} g_kin;

/* where a MuJoCo body's frame is: on an estimated body or a kinematic link,
 * at a fixed pose in that carrier's frame */
enum { G_OUTSIDE, G_EST, G_KIN };
typedef struct g_frame_ {
  int kind, idx;
  double pos[3], quat[4];
} g_frame;

/* a site used by the table (IMU, contact), resolved onto an estimated body */
enum { G_SITE_MODEL, G_SITE_DEF, G_SITE_BODY };
typedef struct g_site_ {
  const char *name;
  int kind, id;             /* model site id, --site index, or MuJoCo body id */
  int mjbody;               /* MuJoCo body it is fixed to */
  double lpos[3], lquat[4]; /* pose in that MuJoCo body */
  int body;                 /* estimated body */
  double pos[3], quat[4];   /* pose in the estimated body */
} g_site;

typedef struct g_imu_ {
  g_site site;
  int has_acc;
  unsigned gyro_axes;
  double acc_noise, gyro_noise, acc_range, gyro_range;
} g_imu;

typedef struct g_contact_ {
  g_site site;
  int nfsr;
  int fsr[64];
  int normal; /* 1: one normal force for the whole foot */
} g_contact;

/* the self-check's findings */
typedef struct g_check_ {
  int done, ntrial;
  double exact_pos, exact_rot, exact_com; /* exact form against MuJoCo */
  double pos, rot, com;                   /* the table as written */
  double imu, sole;                       /* the table's site position errors (m) */
} g_check;

typedef struct gen_ {
  const mjModel *m;
  int urdf;       /* the model was a URDF (prepared) */
  int root;       /* MuJoCo body id of the root */
  int *est;       /* MuJoCo body id -> estimated body index or -1 */
  int *in_tree;   /* 1: body in the root's subtree */
  g_frame *frame; /* MuJoCo body id -> carrier and pose */
  int nbody;
  g_body *body;
  int njoint;
  g_joint *joint;
  int nkin, cap_kin;
  g_kin *kin;
  int nfolded;
  int nimu;
  g_imu imu;
  int ncontact;
  g_contact contact[GEN_MAX_CONTACTS];
  int nenc;
  int *enc_jid; /* encoder -> MuJoCo joint id */
  int nfsr;
  int *fsr_site;       /* force sensor -> model site id, or -1 - contact (normal force) */
  const char **fsr_nm; /* names of the force-sensor inputs */
  qmb_options opt;
  g_check check;
  /* defaults applied and notes, for the summary */
  int nnote;
  char **note;
} gen;

/* gen_load.c: the model through MuJoCo; URDF files are prepared first and
 * their <sensor> elements become site definitions in a */
mjModel *gen_load(gen_args *a, int *is_urdf);

/* gen_list.c: print the body tree (--list) */
void gen_list(const mjModel *m, const gen_args *a, FILE *f);

/* gen_map.c */
void gen_build(gen *g, const gen_args *a);
/* the qmb_options fields by name (complete: gen_opt_fields_check) */
typedef struct gen_opt_field_ {
  const char *name;
  size_t off;
  int is_int;
} gen_opt_field;
extern const gen_opt_field gen_opt_fields[];
extern const int gen_nopt_fields;
void gen_opt_fields_check(void);
/* a --opt FIELD=VALUE: exit 2 for an unknown field or a bad value */
void gen_opt_validate(const char *lhs, const char *rhs);
double gen_opt_get(const qmb_options *o, const gen_opt_field *f);

/* gen_joint.c: the joint from estimated body c up to its estimated ancestor */
void gen_build_joint(gen *g, const gen_args *a, int c);
/* how the joint's hinges were written, in words */
const char *gen_joint_form(const g_joint *J, char *buf, size_t n);
/* encoder mapping of a MuJoCo hinge (gen_map.c) */
/* warn: print a note for a hinge that stays unmeasured */
void gen_hinge_encoder(const gen *g, int jid, g_hinge *h, int warn);
/* the hinges of a body: ids and positions; errors for other joint types */
int gen_body_hinges(const gen *g, int b, int jids[GEN_MAX_CHAIN_HINGE]);
/* the IMU and the contacts of the table (gen_sites.c) */
void gen_build_imu(gen *g, const gen_args *a);
void gen_build_contacts(gen *g, const gen_args *a);

/* gen_check.c: the table's kinematics against MuJoCo's at ntrial seeded
 * random configurations; exits on a mismatch of the exact mapping */
void gen_self_check(gen *g, int ntrial);

/* gen_write.c */
void gen_write_all(const gen *g, const gen_args *a, char *cpath, char *hpath, char *cfgpath,
                   size_t n);

/* gen_util.c: maths (double, quaternions w x y z, active) */
void q_ident(double r[4]);
void q_normalize(double q[4]); /* unit, w >= 0 */
void q_to_mat(double R[9], const double q[4]);
void q_rot(double r[3], const double q[4], const double v[3]); /* R(q) v, matrix form */
double q_angle_between(const double a[4], const double b[4]);
void q_from_rpy(double q[4], const double rpy[3]); /* URDF: Rz(yaw) Ry(pitch) Rx(roll) */
double v_norm(const double v[3]);
/* pose composition: (p, q) = (p, q) * (dp, dq); dq unit */
void pose_mul(double p[3], double q[4], const double dp[3], const double dq[4]);

/* names, lists, notes */
const char *bname(const mjModel *m, int b);
const char *jname(const mjModel *m, int j);
int split_list(char *s, char **out, int max);
int starts_with(const char *s, const char *p);
__attribute__((format(printf, 1, 2))) void gen_warn(const char *fmt, ...);
/* a default the generator applied: printed now and listed in the summary */
__attribute__((format(printf, 2, 3))) void gen_default(gen *g, const char *fmt, ...);

#endif /* QMB_GEN_H */
