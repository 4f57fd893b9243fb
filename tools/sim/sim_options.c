#define _GNU_SOURCE
#include "sim_options.h"

#include <getopt.h>
#include <stdarg.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "qmb_tool.h"

#ifndef QMB_SIM_DEFAULT_MODEL
#define QMB_SIM_DEFAULT_MODEL "tools/models/nao.xml"
#endif

#define DEG (M_PI / 180.0)

const char *sim_scenario_name(int s) {
  return s == SC_STAND ? "stand" : (s == SC_COLLISION ? "collision" : "walk");
}

const char *sim_profile_name(int p) { return p == SIM_IDEAL ? "ideal" : "realistic"; }

/* the gait variation at scale 1 */
static void gait_variation(sim_walk_params *w, double k) {
  w->var_length = 0.1 * k;
  w->var_time = 0.05 * k;
  w->var_lateral = 0.003 * k;
  w->var_yaw = 1.0 * DEG * k;
  w->var_turn = 0.1 * k;
}

static void usage_run(FILE *f) {
  fprintf(
      f,
      "usage: qmb-sim [options]\n"
      "MuJoCo simulator of the NAO: publishes qmb.sensor_t (QMB_SENSOR) and qmb.truth_t\n"
      "(QMB_TRUTH) every control step, qmb.meta_t (QMB_META) at start and every second.\n"
      "\n"
      "run:\n"
      "  --profile P             realistic (default: the NAO as it is, see README.md) |\n"
      "                          ideal (the estimator's twin: nominal robot, rigid level floor,\n"
      "                          friction 1 with torsional friction, exact force sensors);\n"
      "                          every other option applies on top of the profile\n"
      "  --model FILE            MJCF model (default %s)\n"
      "  --scenario S            walk | stand | collision (default walk)\n"
      "  --duration S            simulated seconds (default 20)\n"
      "  --seed N                seed of every random draw (default 1)\n"
      "  --dt S                  control / publish step (default 0.005)\n"
      "  --physics-dt S          physics step, divides dt (default: the model's, 0.001)\n"
      "  --lcm-url URL           LCM provider (default: LCM's default; tests: memq://)\n"
      "  --lockstep N            after publishing sample k wait for N qmb.estimate_t with seq k\n"
      "                          on QMB_ESTIMATE (counted messages, any filter)\n"
      "  --lockstep-timeout MS   per sample (default 1000); a timeout is counted, the run goes on\n"
      "  --lockstep-start MS     wait at sample 0 (default 10000), meta republished every 200 ms\n"
      "  --realtime              pace at real time (default: as fast as possible)\n"
      "  --rt-factor F           with --realtime: F times real time (default 1)\n"
      "  --log FILE              write an LCM log (sim messages and received estimates;\n"
      "                          event timestamps = simulated time, so logs are reproducible)\n"
      "  --csv FILE              the published samples and the truth as a CSV sensor log\n"
      "  --dump-sensors FILE     binary sensor dump, format in tools/sim/qmb_sensor_dump.h\n"
      "  --summary FILE          key=value summary of the run (also printed on stderr)\n"
      "  --robot-out FILE        the drawn robot (masses, offsets, gains) as key=value lines\n"
      "  --trace FILE            CSV trace of the walk (plan vs. truth, contacts, soles) per "
      "sample\n"
      "  --quiet                 no progress on stderr\n"
      "  --fall-height M         torso this far above the floor or less = fallen (default 0.2)\n"
      "  --settle S              unpublished settling in the first pose before t = 0 (default "
      "0.5)\n"
      "  --fail-on-fall          exit code 4 when the robot fell\n",
      QMB_SIM_DEFAULT_MODEL);
}

static void usage_walk_floor(FILE *f) {
  fputs(
      "walking:\n"
      "  --speed V               m/s (default 0.07)\n"
      "  --step-duration S       one step (default 0.5)\n"
      "  --stand-time S          standing still before the first step (default 0.5)\n"
      "  --step-length M         per step; overrides --speed (speed = length / duration)\n"
      "  --step-height M         swing-foot lift (default 0.02)\n"
      "  --max-steps N           stop after N steps (default: walk to the end)\n"
      "  --com-height M          CoM height of the gait (default 0.26)\n"
      "  --ds-ratio F            double-support fraction (default 0.2)\n"
      "  --torso-pitch RAD       forward lean of the torso (default 0)\n"
      "  --leg-kp KP             leg servo gain (N m/rad; default: the model's)\n"
      "  --gait-var K            seed-drawn variation of step length, timing, placement and a\n"
      "                          small turn, x K (realistic 1, ideal 0 = the same gait every "
      "seed)\n"
      "collision (scenario collision):\n"
      "  --impact-time S         start of the impact (default 8.0)\n"
      "  --impact-duration S     length (default 0.1)\n"
      "  --impact-force N        horizontal force on the torso (default 25)\n"
      "  --impact-dir DEG        direction of the force, 0 = +x (pushes forward), 90 = +y\n"
      "                          (default 135: from the front right, backward and to the left)\n"
      "  --impact-height M       height of the point of attack above the torso origin (default "
      "0.1)\n"
      "  --impact-torque NM      extra yaw torque (default 0)\n",
      f);
  fputs(
      "floor:\n"
      "  --friction MU           sliding friction of soles and floor (realistic 0.6; ideal: the\n"
      "                          model's 1 with torsional friction)\n"
      "  --contact-timeconst S   soft-contact time constant (MuJoCo solref; realistic 0.05)\n"
      "  --floor-slope DEG       floor tilted so that the walk goes uphill (default 0)\n"
      "  --floor-slope-azimuth DEG  uphill direction, 0 = +x (walking), 90 = +y (default 0)\n"
      "  --floor-height Z        floor height at the start (realistic 0.015, ideal 0)\n"
      "  --floor-rough M         unevenness: tiles at heights in +- M (default 0)\n"
      "  --floor-rough-len M     side of a tile (default 0.2)\n",
      f);
}

static void usage_sensors(FILE *f) {
  fputs(
      "sensors (NAO V3/V4-like, see README.md):\n"
      "  --acc-noise S  --acc-bias S  --acc-quant LSB  --acc-range A     (m/s^2)\n"
      "  --gyro-noise S --gyro-bias S --gyro-bias-walk S --gyro-quant LSB --gyro-range W (rad/s)\n"
      "  --gyro-axes 2|3         2: x, y only (NAO V3/V4, default); 3: all\n"
      "  --imu-scale F           scale error of both, per axis in 1 +- F (sets the two below)\n"
      "  --acc-scale F  --gyro-scale F  (realistic 0.01, 0.05)\n"
      "  --imu-misalign DEG      mounting misalignment angle (realistic 1)\n"
      "  --enc-noise S  --enc-quant LSB (default 2pi/4096)\n"
      "  --fsr-noise S  --fsr-quant LSB  --fsr-max N (saturation; realistic 25, ideal 0 = off)\n"
      "  --fsr-offset N          std of the per-cell zero offset (realistic 1.5; readings may be\n"
      "                          negative then, ideal readings are clipped at 0)\n"
      "  --fsr-gain F            per-cell gain error in +- F (realistic 0.25)\n"
      "  --delay-imu N  --delay-enc N  --delay-fsr N   latency in control steps (realistic 1 2 2)\n"
      "  --sensor-delay N        all three (sample k carries the values of sample k-N)\n"
      "  --time-jitter F         sample instants late by F dt Exp(1) (default 0)\n"
      "  --drop P                probability that a sample (a burst) is lost (default 0)\n"
      "  --drop-burst N          samples lost per drop (default 1; 21 = 105 ms)\n"
      "  --ideal-sensors         no noise, bias, quantisation, saturation, offsets, gain, scale,\n"
      "                          misalignment, latency; 3-axis gyro (later options still apply)\n",
      f);
}

static void usage_joints(FILE *f) {
  fputs(
      "joints (realistic: the NAO servo model of README.md; ideal: MuJoCo position servos):\n"
      "  --hip-play DEG          unmeasured play of the hip joints, +- (realistic 0.25)\n"
      "  --joint-play DEG        of every other joint (realistic 0.1)\n"
      "  --joint-stiffness K     transmission stiffness, N m/rad (realistic 3000; 0 = rigid)\n"
      "  --motor-limits 0|1      the NAO motors' torque-speed line (realistic 1)\n"
      "  --play-torque N         torque at which the play is taken up (N m, default 0.1)\n"
      "  --joint-friction N      dry friction of the gears (N m, MuJoCo frictionloss)\n"
      "model mismatch (the simulated robot differs from the nominal MJCF the estimator uses):\n"
      "  --mismatch-mass F       every body's mass and inertia x (1 + U(-F, F)) (realistic 0.1)\n"
      "  --mismatch-length F     every body offset x (1 + U(-F, F)) (realistic 0.015)\n"
      "  --mismatch-com M        every body's CoM moved by U(-M, M) per axis (realistic 0.003)\n"
      "  --enc-offset S          std of the encoders' calibration offsets (realistic 0.005)\n"
      "  --mismatch-scale K      multiplies the four above (default 1)\n"
      "  --help\n",
      f);
}

static void usage(FILE *f) {
  usage_run(f);
  usage_walk_floor(f);
  usage_sensors(f);
  usage_joints(f);
}

/* ---- the option table ------------------------------------------------------ */
enum {
  O_PROFILE = 256,
  O_MODEL,
  O_SCEN,
  O_SEED,
  O_URL,
  O_RT,
  O_LOG,
  O_DUMP,
  O_SUM,
  O_TRACE,
  O_CSV,
  O_ROBOT,
  O_QUIET,
  O_FAILFALL,
  O_IDEAL,
  O_SDELAY,
  O_IMUSCALE,
  O_HELP,
  O_NUM /* numeric options: O_NUM + index into the numeric table */
};

typedef struct num_opt {
  const char *name;
  double *d; /* a double option ... */
  int *i;    /* ... or an integer one */
  double lo, hi;
  double unit; /* value x unit is stored (degrees -> rad) */
} num_opt;

static int numeric_table(sim_options *o, num_opt *t) {
  num_opt v[] = {
      {"duration", &o->duration, 0, 0, 86400, 1},
      {"dt", &o->dt, 0, 0.002, 0.05, 1},
      {"physics-dt", &o->physics_dt, 0, 1e-5, 0.05, 1},
      {"lockstep", 0, &o->lockstep, 0, 64, 1},
      {"lockstep-timeout", 0, &o->lockstep_timeout_ms, 1, 3600000, 1},
      {"lockstep-start", 0, &o->lockstep_start_ms, 0, 3600000, 1},
      {"rt-factor", &o->rt_factor, 0, 0.01, 1000, 1},
      {"fall-height", &o->fall_height, 0, 0, 1, 1},
      {"settle", &o->settle, 0, 0, 10, 1},
      {"speed", &o->walk.speed, 0, 0, 0.5, 1},
      {"step-duration", &o->walk.step_duration, 0, 0.2, 2, 1},
      {"stand-time", &o->walk.t_start, 0, 0, 3600, 1},
      {"step-length", &o->walk.step_length, 0, 0, 0.2, 1},
      {"step-height", &o->walk.step_height, 0, 0, 0.06, 1},
      {"max-steps", 0, &o->walk.max_steps, 0, SIM_WALK_MAX_STEPS - 1, 1},
      {"com-height", &o->walk.com_height, 0, 0.2, 0.3, 1},
      {"ds-ratio", &o->walk.ds_ratio, 0, 0.05, 0.5, 1},
      {"torso-pitch", &o->torso_pitch, 0, -0.3, 0.3, 1},
      {"leg-kp", &o->leg_kp, 0, 0, 1e9, 1},
      {"gait-var", &o->gait_var, 0, 0, 4, 1},
      {"impact-time", &o->impact_time, 0, 0, 86400, 1},
      {"impact-duration", &o->impact_duration, 0, 0, 10, 1},
      {"impact-force", &o->impact_force, 0, 0, 1000, 1},
      {"impact-dir", &o->impact_dir, 0, -360, 360, 1},
      {"impact-height", &o->impact_height, 0, -0.5, 0.5, 1},
      {"impact-torque", &o->impact_torque, 0, -100, 100, 1},
      {"friction", &o->floor.friction, 0, 0.01, 5, 1},
      {"contact-timeconst", &o->floor.timeconst, 0, 0.002, 1, 1},
      {"floor-slope", &o->floor.slope, 0, -20, 20, DEG},
      {"floor-slope-azimuth", &o->floor.azimuth, 0, -360, 360, DEG},
      {"floor-height", &o->floor.height, 0, -10, 10, 1},
      {"floor-rough", &o->floor.rough, 0, 0, 0.05, 1},
      {"floor-rough-len", &o->floor.rough_len, 0, 0.05, 5, 1},
      {"acc-noise", &o->sens.acc_noise, 0, 0, 10, 1},
      {"acc-bias", &o->sens.acc_bias, 0, 0, 10, 1},
      {"acc-quant", &o->sens.acc_quant, 0, 0, 10, 1},
      {"acc-range", &o->sens.acc_range, 0, 0, 1000, 1},
      {"acc-scale", &o->sens.acc_scale, 0, 0, 0.5, 1},
      {"gyro-noise", &o->sens.gyro_noise, 0, 0, 10, 1},
      {"gyro-bias", &o->sens.gyro_bias, 0, 0, 10, 1},
      {"gyro-bias-walk", &o->sens.gyro_bias_walk, 0, 0, 10, 1},
      {"gyro-quant", &o->sens.gyro_quant, 0, 0, 1, 1},
      {"gyro-range", &o->sens.gyro_range, 0, 0, 100, 1},
      {"gyro-scale", &o->sens.gyro_scale, 0, 0, 0.5, 1},
      {"gyro-axes", 0, &o->sens.gyro_axes, 2, 3, 1},
      {"imu-misalign", &o->sens.imu_misalign, 0, 0, 45, DEG},
      {"enc-noise", &o->sens.enc_noise, 0, 0, 0.1, 1},
      {"enc-quant", &o->sens.enc_quant, 0, 0, 0.1, 1},
      {"enc-offset", &o->sens.enc_offset, 0, 0, 0.1, 1},
      {"fsr-noise", &o->sens.fsr_noise, 0, 0, 50, 1},
      {"fsr-quant", &o->sens.fsr_quant, 0, 0, 10, 1},
      {"fsr-max", &o->sens.fsr_max, 0, 0, 1000, 1},
      {"fsr-offset", &o->sens.fsr_offset, 0, 0, 50, 1},
      {"fsr-gain", &o->sens.fsr_gain, 0, 0, 0.9, 1},
      {"delay-imu", 0, &o->timing.delay_imu, 0, SIM_MAX_DELAY, 1},
      {"delay-enc", 0, &o->timing.delay_enc, 0, SIM_MAX_DELAY, 1},
      {"delay-fsr", 0, &o->timing.delay_fsr, 0, SIM_MAX_DELAY, 1},
      {"time-jitter", &o->timing.jitter, 0, 0, 1, 1},
      {"drop", &o->timing.drop, 0, 0, 0.5, 1},
      {"drop-burst", 0, &o->timing.burst, 1, 1000, 1},
      {"hip-play", &o->servo.hip_play, 0, 0, 10, DEG},
      {"joint-play", &o->servo.joint_play, 0, 0, 10, DEG},
      {"joint-stiffness", &o->servo.stiffness, 0, 0, 1e6, 1},
      {"motor-limits", 0, &o->servo.motor_limits, 0, 1, 1},
      {"play-torque", &o->servo.play_torque, 0, 0.001, 10, 1},
      {"joint-friction", &o->servo.friction, 0, 0, 10, 1},
      {"mismatch-mass", &o->mismatch.mass, 0, 0, 0.5, 1},
      {"mismatch-length", &o->mismatch.length, 0, 0, 0.2, 1},
      {"mismatch-com", &o->mismatch.com, 0, 0, 0.05, 1},
      {"mismatch-scale", &o->mismatch_scale, 0, 0, 10, 1},
  };
  int n = (int)(sizeof v / sizeof v[0]);
  if (t) memcpy(t, v, sizeof v);
  return n;
}

#define MAX_NUM 96
#define MAX_LONG (MAX_NUM + 32)

static int build_long_options(const num_opt *t, int n, struct option *lo) {
  static const struct option fixed[] = {{"profile", 1, 0, O_PROFILE},
                                        {"model", 1, 0, O_MODEL},
                                        {"scenario", 1, 0, O_SCEN},
                                        {"seed", 1, 0, O_SEED},
                                        {"lcm-url", 1, 0, O_URL},
                                        {"realtime", 0, 0, O_RT},
                                        {"log", 1, 0, O_LOG},
                                        {"dump-sensors", 1, 0, O_DUMP},
                                        {"summary", 1, 0, O_SUM},
                                        {"trace", 1, 0, O_TRACE},
                                        {"csv", 1, 0, O_CSV},
                                        {"robot-out", 1, 0, O_ROBOT},
                                        {"quiet", 0, 0, O_QUIET},
                                        {"fail-on-fall", 0, 0, O_FAILFALL},
                                        {"ideal-sensors", 0, 0, O_IDEAL},
                                        {"sensor-delay", 1, 0, O_SDELAY},
                                        {"imu-scale", 1, 0, O_IMUSCALE},
                                        {"help", 0, 0, O_HELP}};
  int k = 0;
  for (size_t i = 0; i < sizeof fixed / sizeof fixed[0]; i++) lo[k++] = fixed[i];
  for (int i = 0; i < n; i++) {
    struct option x = {t[i].name, 1, 0, O_NUM + i};
    lo[k++] = x;
  }
  struct option end = {0, 0, 0, 0};
  lo[k] = end;
  return k;
}

static int parse_profile(const char *s) {
  if (!strcmp(s, "ideal")) return SIM_IDEAL;
  if (!strcmp(s, "realistic")) return SIM_REALISTIC;
  qt_usage_error("--profile: '%s' is neither ideal nor realistic", s);
}

static void set_numeric(const num_opt *t, const char *arg) {
  char name[64];
  snprintf(name, sizeof name, "--%s", t->name);
  if (t->i)
    *t->i = qt_opt_int(name, arg, (int)t->lo, (int)t->hi);
  else
    *t->d = qt_opt_double(name, arg, t->lo, t->hi) * t->unit;
}

/* the defaults of every option: the ideal profile */
static void run_defaults(sim_options *o) {
  *o = (sim_options){.model = QMB_SIM_DEFAULT_MODEL,
                     .scenario = SC_WALK,
                     .duration = 20,
                     .seed = 1,
                     .dt = 0.005,
                     .lockstep_timeout_ms = 1000,
                     .lockstep_start_ms = 10000,
                     .rt_factor = 1,
                     .impact_time = 8.0,
                     .impact_duration = 0.1,
                     .impact_force = 25,
                     .impact_dir = 135,
                     .impact_height = 0.1,
                     .fall_height = 0.2,
                     .settle = 0.5,
                     .mismatch_scale = 1,
                     .floor = {.rough_len = 0.2, .dampratio = 1},
                     .servo = {.play_torque = 0.1},
                     .timing = {.burst = 1}};
  sim_walk_default_params(&o->walk);
  sim_sensor_default_cfg(&o->sens);
}

/* ---- profiles ------------------------------------------------------------ */
/* The realistic profile: the ideal one with these options (values as on the command
 * line, angles in degrees) and the three settings in profile_defaults that are no
 * options. Every number, its source, and where it was chosen: README.md */
typedef struct preset {
  const char *opt;
  double value;
} preset;
static const preset realistic[] = {
    /* ground: NAO soles on carpet */
    {"friction", 0.6},
    {"contact-timeconst", 0.05},
    {"floor-height", 0.015},
    /* force sensors */
    {"fsr-offset", 1.5},
    {"fsr-gain", 0.25},
    {"fsr-max", 25},
    /* IMU: Aldebaran's "1 % / 5 % precision", a degree of mounting error */
    {"acc-scale", 0.01},
    {"gyro-scale", 0.05},
    {"imu-misalign", 1.0},
    /* latency (control steps of 5 ms) */
    {"delay-imu", 1},
    {"delay-enc", 2},
    {"delay-fsr", 2},
    /* joints */
    {"hip-play", 0.25},
    {"joint-play", 0.1},
    {"joint-stiffness", 3000},
    {"motor-limits", 1},
    /* the robot is not the nominal one */
    {"mismatch-mass", 0.10},
    {"mismatch-length", 0.015},
    {"mismatch-com", 0.003},
    {"enc-offset", 0.005},
    /* seeds vary the gait */
    {"gait-var", 1}};

/* the numeric option name of the table t[0..n-1] set to value (x its unit) */
static void set_preset(const num_opt *t, int n, const preset *p) {
  for (int i = 0; i < n; i++) {
    if (strcmp(t[i].name, p->opt) != 0) continue;
    if (t[i].i)
      *t[i].i = (int)p->value;
    else
      *t[i].d = p->value * t[i].unit;
    return;
  }
  qt_die("internal: the realistic profile sets --%s, no numeric option", p->opt);
}

/* the profile on top of run_defaults (the ideal one); t[0..n-1]: the numeric options */
static void profile_defaults(sim_options *o, int profile, const num_opt *t, int n) {
  o->profile = profile;
  if (profile == SIM_IDEAL) return;
  for (size_t i = 0; i < sizeof realistic / sizeof realistic[0]; i++)
    set_preset(t, n, &realistic[i]);
  o->floor.contact = 1; /* sliding friction only, the soft contact */
  o->sens.fsr_clip = 0; /* offsets make readings negative; they stay */
  o->servo.model = 1;   /* the NAO servo model */
}

static int parse_scenario(const char *arg) {
  if (!strcmp(arg, "walk")) return SC_WALK;
  if (!strcmp(arg, "stand")) return SC_STAND;
  if (!strcmp(arg, "collision")) return SC_COLLISION;
  qt_usage_error("--scenario: unknown scenario '%s' (walk, stand, collision)", arg);
}

/* one option that is not in the numeric table */
static void other_option(sim_options *o, int c) {
  switch (c) {
    case O_PROFILE: break;
    case O_MODEL: o->model = optarg; break;
    case O_SCEN: o->scenario = parse_scenario(optarg); break;
    case O_SEED: o->seed = (uint64_t)qt_opt_i64("--seed", optarg, 0, INT64_MAX); break;
    case O_URL: o->lcm_url = optarg; break;
    case O_RT: o->realtime = 1; break;
    case O_LOG: o->log = optarg; break;
    case O_DUMP: o->dump = optarg; break;
    case O_SUM: o->summary = optarg; break;
    case O_TRACE: o->trace = optarg; break;
    case O_CSV: o->csv = optarg; break;
    case O_ROBOT: o->robot_out = optarg; break;
    case O_QUIET: o->quiet = 1; break;
    case O_FAILFALL: o->fail_on_fall = 1; break;
    case O_IDEAL:
      sim_sensor_ideal_cfg(&o->sens);
      o->timing.delay_imu = o->timing.delay_enc = o->timing.delay_fsr = 0;
      break;
    case O_SDELAY:
      o->timing.delay_imu = o->timing.delay_enc = o->timing.delay_fsr =
          qt_opt_int("--sensor-delay", optarg, 0, SIM_MAX_DELAY);
      break;
    case O_IMUSCALE:
      o->sens.acc_scale = o->sens.gyro_scale = qt_opt_double("--imu-scale", optarg, 0, 0.5);
      break;
    case O_HELP:
    case 'h': usage(stdout); exit(0);
    default: usage(stderr); exit(2);
  }
}

/* the options checked together and the values derived from them: the
 * walk's speed and seed, the gait variation, the mismatch at its scale */
static void finish_options(sim_options *o, int argc, char **argv) {
  if (optind < argc) qt_usage_error("unexpected argument '%s' (see --help)", argv[optind]);
  if (lround(o->duration / o->dt) < 1)
    qt_usage_error("--duration %g is shorter than one control step (%g s)", o->duration, o->dt);
  if (o->physics_dt > o->dt)
    qt_usage_error("--physics-dt %g is longer than the control step %g", o->physics_dt, o->dt);
  if (o->walk.step_length > 0) o->walk.speed = o->walk.step_length / o->walk.step_duration;
  o->walk.walk = o->scenario != SC_STAND;
  o->walk.dt = o->dt;
  o->walk.seed = o->seed;
  gait_variation(&o->walk, o->gait_var);
  /* the mismatch magnitudes at the given scale */
  o->mismatch.mass *= o->mismatch_scale;
  o->mismatch.length *= o->mismatch_scale;
  o->mismatch.com *= o->mismatch_scale;
  o->sens.enc_offset *= o->mismatch_scale;
  if (o->mismatch.mass > 0.9) qt_usage_error("--mismatch-mass x --mismatch-scale exceeds 0.9");
  if (o->mismatch.length > 0.5) qt_usage_error("--mismatch-length x --mismatch-scale exceeds 0.5");
}

void sim_options_parse(sim_options *o, int argc, char **argv) {
  memset(o, 0, sizeof *o);
  num_opt tab[MAX_NUM];
  struct option lo[MAX_LONG];
  int nnum = numeric_table(o, NULL);
  if (nnum > MAX_NUM) qt_die("internal: too many options");
  numeric_table(o, tab);
  build_long_options(tab, nnum, lo);

  /* pass 1: the profile sets the defaults every other option applies on top of */
  int profile = SIM_REALISTIC, c;
  opterr = 0;
  optind = 0;
  while ((c = getopt_long(argc, argv, "h", lo, NULL)) != -1)
    if (c == O_PROFILE) profile = parse_profile(optarg);
  opterr = 1;
  optind = 0;
  run_defaults(o);
  profile_defaults(o, profile, tab, nnum);

  while ((c = getopt_long(argc, argv, "h", lo, NULL)) != -1) {
    if (c >= O_NUM && c < O_NUM + nnum)
      set_numeric(&tab[c - O_NUM], optarg);
    else
      other_option(o, c);
  }
  finish_options(o, argc, argv);
}

/* ---- meta_t.options ---------------------------------------------------------- */
typedef struct kv {
  char *buf;
  int cap, len;
} kv;

__attribute__((format(printf, 2, 3))) static void put(kv *k, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  int n = vsnprintf(k->buf + k->len, (size_t)(k->cap - k->len), fmt, ap);
  va_end(ap);
  if (n < 0 || k->len + n + 1 >= k->cap) qt_die("internal: options text too long");
  k->len += n;
  k->buf[k->len++] = ' ';
  k->buf[k->len] = 0;
}

void sim_options_string(const sim_options *o, double physics_dt, char *buf, int cap) {
  kv k = {buf, cap, 0};
  buf[0] = 0;
  const sim_walk_params *w = &o->walk;
  const sim_sensor_cfg *s = &o->sens;
  put(&k, "profile=%s scenario=%s seed=%llu dt=%g physics_dt=%g duration=%g",
      sim_profile_name(o->profile), sim_scenario_name(o->scenario), (unsigned long long)o->seed,
      o->dt, physics_dt, o->duration);
  put(&k, "speed=%g step_duration=%g step_length=%g step_height=%g com_height=%g ds_ratio=%g",
      w->speed, w->step_duration, w->step_length > 0 ? w->step_length : w->speed * w->step_duration,
      w->step_height, w->com_height, w->ds_ratio);
  put(&k, "torso_pitch=%g max_steps=%d gait_var=%g stand_time=%g", o->torso_pitch, w->max_steps,
      o->gait_var, w->t_start);
  put(&k, "acc_noise=%g acc_bias=%g acc_quant=%g acc_range=%g acc_scale=%g", s->acc_noise,
      s->acc_bias, s->acc_quant, s->acc_range, s->acc_scale);
  put(&k,
      "gyro_axes=%d gyro_noise=%g gyro_bias=%g gyro_bias_walk=%g gyro_quant=%g gyro_range=%g "
      "gyro_scale=%g imu_misalign_deg=%g",
      s->gyro_axes, s->gyro_noise, s->gyro_bias, s->gyro_bias_walk, s->gyro_quant, s->gyro_range,
      s->gyro_scale, s->imu_misalign / DEG);
  put(&k, "enc_noise=%g enc_quant=%g enc_offset=%g", s->enc_noise, s->enc_quant, s->enc_offset);
  put(&k, "fsr_noise=%g fsr_quant=%g fsr_max=%g fsr_offset=%g fsr_gain=%g fsr_clip=%d",
      s->fsr_noise, s->fsr_quant, s->fsr_max, s->fsr_offset, s->fsr_gain, s->fsr_clip);
  put(&k, "delay_imu=%d delay_enc=%d delay_fsr=%d time_jitter=%g drop=%g drop_burst=%d",
      o->timing.delay_imu, o->timing.delay_enc, o->timing.delay_fsr, o->timing.jitter,
      o->timing.drop, o->timing.burst);
  /* the one key an estimator reads (qmb-estimator: the filters' gyro lead):
   * how old an IMU sample is at its time stamp, in seconds */
  put(&k, "imu_latency=%g", o->timing.delay_imu * o->dt);
  put(&k, "friction=%g contact=%s contact_timeconst=%g", o->floor.friction,
      o->floor.contact ? "soft_sliding" : "model", o->floor.timeconst);
  put(&k,
      "floor_slope_deg=%g floor_slope_azimuth_deg=%g floor_height=%g floor_rough=%g "
      "floor_rough_len=%g",
      o->floor.slope / DEG, o->floor.azimuth / DEG, o->floor.height, o->floor.rough,
      o->floor.rough_len);
  put(&k,
      "servo=%s hip_play_deg=%g joint_play_deg=%g play_torque=%g joint_stiffness=%g "
      "joint_friction=%g motor_limits=%d",
      o->servo.model ? "nao" : "mujoco", o->servo.hip_play / DEG, o->servo.joint_play / DEG,
      o->servo.play_torque, o->servo.stiffness, o->servo.friction, o->servo.motor_limits);
  put(&k, "mismatch_mass=%g mismatch_length=%g mismatch_com=%g mismatch_scale=%g leg_kp=%g",
      o->mismatch.mass, o->mismatch.length, o->mismatch.com, o->mismatch_scale, o->leg_kp);
  put(&k,
      "impact_time=%g impact_duration=%g impact_force=%g impact_dir=%g impact_height=%g "
      "impact_torque=%g",
      o->scenario == SC_COLLISION ? o->impact_time : -1.0, o->impact_duration, o->impact_force,
      o->impact_dir, o->impact_height, o->impact_torque);
  if (k.len > 0) buf[--k.len] = 0; /* no trailing space */
}
