/* qmb_bench_run.c - replay a walk through qmb_step for one model.
 *
 *   qmb-bench-run[-VARIANT] MODEL (--walk FILE | --synthetic SECONDS)
 *                 [--reps N] [--no-timing] [--forced] [--forced-slip] [--legodo]
 *                 [--max-iter N] [--max-lin N]
 *
 * Prints "key value" lines: the model, the walk, sizeof(qmb_data), the
 * deepest stack use of qmb_step (measured: the replay runs once on a painted
 * stack of its own), step statuses, and unless --no-timing the host
 * wall-clock per step (median, p99, max; each the best over N repetitions).
 * Every qmb_step of the first (painted) replay is bracketed by the marker
 * functions qmb_geode_step_begin / qmb_geode_step_end, where the Geode
 * instruction counter (tools/geode) splits its counts into steps.
 * --forced: the model's position-projection tolerance is set to the smallest
 * positive value (qmb_model_check refuses 0), so that every step with
 * constraints runs all opt.max_iter iterations (opt.max_lin of them
 * linearised): the iteration limit's worst case; iter_min and
 * steps_below_max_iter say whether some step still stopped early.
 * --forced-slip in addition sets the slip gate to its minimum: in every step
 * with a loaded foot the worst-fitting one reads as slipped, so both
 * projections take their slip path (the exact chi^2 of every contact block,
 * the contact's rows taken out, its anchor set again).
 * --max-iter / --max-lin override the model's opt.max_iter / opt.max_lin (to
 * price other iteration limits; what they do to the estimate is not measured
 * here).
 * --legodo (host build with the leg odometry, BENCH_HAVE_LEGODO): the timed
 * repetitions also replay the walk through legodo_step with the same model
 * and inputs (legodo_ns_*: the kinematic baseline's cost per step).
 * The same source builds for the host and, statically, for the Geode. */
#define _GNU_SOURCE
#include <qmb/qmb.h>
#include <qmb_port.h>
#include <float.h>
#include <getopt.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <ucontext.h>

#include "bench_walk.h"
#include "qmb_tool.h"
#ifdef BENCH_HAVE_LEGODO
#include "legodo.h"
#endif

void qmb_geode_step_begin(void);
void qmb_geode_step_end(void);
__attribute__((noinline, used)) void qmb_geode_step_begin(void) { __asm__ volatile(""); }
__attribute__((noinline, used)) void qmb_geode_step_end(void) { __asm__ volatile(""); }

static qmb_data data; /* the caller-owned storage, as on the robot */
static qmb_input input;

#define PAINT_BYTES (256 * 1024)
#define PAINT 0xA5u
static unsigned char paint_stack[PAINT_BYTES] __attribute__((aligned(64)));
static ucontext_t ctx_main, ctx_run;

static const qmb_model *g_model;
static const bench_walk *g_walk;
static uintptr_t g_sp_before;  /* stack address just above qmb_step's frame */
static int g_status_count[16]; /* statuses 0..4 and errors (index 5 + -s) */
static long g_iter_total, g_iter_max, g_iter_min = -1, g_below_max, g_nrow_pos_max, g_nrow_vel_max;
static qmb_model g_forced_model; /* --forced, --max-*: a copy with other options */
static qmb_status g_reset_status;

static void count_status(qmb_status s) {
  int i = s >= 0 ? (int)s : 5 - (int)s;
  if (i >= 0 && i < 16) g_status_count[i]++;
}

static void quat_rotate(const qmb_real q[4], const qmb_real v[3], qmb_real out[3]) {
  /* out = v + 2 w (u x v) + 2 u x (u x v), u = (x, y, z) */
  qmb_real u[3] = {q[1], q[2], q[3]}, t[3], c[3];
  t[0] = 2 * (u[1] * v[2] - u[2] * v[1]);
  t[1] = 2 * (u[2] * v[0] - u[0] * v[2]);
  t[2] = 2 * (u[0] * v[1] - u[1] * v[0]);
  c[0] = u[1] * t[2] - u[2] * t[1];
  c[1] = u[2] * t[0] - u[0] * t[2];
  c[2] = u[0] * t[1] - u[1] * t[0];
  for (int i = 0; i < 3; i++) out[i] = v[i] + q[0] * t[i] + c[i];
}

/* The start pose. A synthetic walk carries it; a recorded one does not:
 * then the root is tilted as the first accelerometer sample says (sensor
 * axes taken as the root's axes) and lifted so that the lowest sole touches
 * the floor (z = 0) by forward kinematics of the first encoder sample. */
static void start_pose(const qmb_model *m, const bench_sample *s, const qmb_real *enc,
                       qmb_real p[3], qmb_real q[4]) {
  if (s->has_root) {
    for (int i = 0; i < 3; i++) p[i] = (qmb_real)s->root_pos[i];
    for (int i = 0; i < 4; i++) q[i] = (qmb_real)s->root_quat[i];
    return;
  }
  p[0] = p[1] = 0;
  p[2] = (qmb_real)0.3;
  q[0] = 1;
  q[1] = q[2] = q[3] = 0;
  double an = sqrt(s->acc[0] * s->acc[0] + s->acc[1] * s->acc[1] + s->acc[2] * s->acc[2]);
  if (s->acc_valid && an > 1) {
    /* shortest rotation taking the measured "up" onto the world z axis */
    double ux = s->acc[0] / an, uy = s->acc[1] / an, uz = s->acc[2] / an;
    double w = 1 + uz, x = uy, y = -ux, n = sqrt(w * w + x * x + y * y);
    if (n > 1e-6) {
      q[0] = (qmb_real)(w / n);
      q[1] = (qmb_real)(x / n);
      q[2] = (qmb_real)(y / n);
      q[3] = 0;
    }
  }
  if (m->ncontact < 1) return;
  static qmb_real pos[QMB_MAX_BODIES][3], quat[QMB_MAX_BODIES][4];
  qmb_real zero[3] = {0, 0, 0};
  if (qmb_forward_kinematics(m, zero, q, enc, pos, quat) != QMB_OK) return;
  qmb_real minz = 0;
  for (int c = 0; c < m->ncontact; c++) {
    qmb_real r[3];
    quat_rotate(quat[m->contact[c].body], m->contact[c].pos, r);
    qmb_real z = pos[m->contact[c].body][2] + r[2];
    if (c == 0 || z < minz) minz = z;
  }
  p[2] = -minz;
}

/* the start pose and encoder angles of a replay (qmb's and legodo's) */
static void start_of(const qmb_model *m, const bench_walk *w, qmb_real p[3], qmb_real q[4],
                     qmb_real enc[QMB_MAX_ENCODERS]) {
  const bench_sample *s = &w->s[0];
  memset(enc, 0, QMB_MAX_ENCODERS * sizeof *enc);
  for (int i = 0; i < s->nenc && i < QMB_MAX_ENCODERS; i++) enc[i] = (qmb_real)s->enc[i];
  start_pose(m, s, enc, p, q);
}

static qmb_status reset(const qmb_model *m, const bench_walk *w) {
  qmb_real p[3], q[4], enc[QMB_MAX_ENCODERS];
  start_of(m, w, p, q, enc);
  return qmb_reset(m, &data, p, q, enc);
}

/* runs on the painted stack */
static void replay_painted(void) {
  volatile uintptr_t here = 0;
  g_sp_before = (uintptr_t)&here;
  if (g_reset_status >= 0) {
    for (int k = 1; k < g_walk->n; k++) {
      bench_walk_input(g_walk, k, g_model, &input);
      qmb_geode_step_begin();
      qmb_status s = qmb_step(g_model, &data, &input);
      qmb_geode_step_end();
      count_status(s);
      g_iter_total += data.iter;
      if (data.iter > g_iter_max) g_iter_max = data.iter;
      if (g_iter_min < 0 || data.iter < g_iter_min) g_iter_min = data.iter;
      if (data.nrow_pos > 0 && data.iter < g_model->opt.max_iter) g_below_max++;
      if (data.nrow_pos > g_nrow_pos_max) g_nrow_pos_max = data.nrow_pos;
      if (data.nrow_vel > g_nrow_vel_max) g_nrow_vel_max = data.nrow_vel;
    }
  }
}

/* replay once on the painted stack; the bytes of it qmb_step (and the
 * input filling) used below the replay loop's frame, or -1 */
static __attribute__((noinline)) long run_painted(void) {
  memset(paint_stack, PAINT, sizeof paint_stack);
  if (getcontext(&ctx_run)) return -1;
  ctx_run.uc_stack.ss_sp = paint_stack;
  ctx_run.uc_stack.ss_size = sizeof paint_stack;
  ctx_run.uc_link = &ctx_main;
  makecontext(&ctx_run, replay_painted, 0);
  if (swapcontext(&ctx_main, &ctx_run)) return -1;
  size_t low = 0;
  while (low < sizeof paint_stack && paint_stack[low] == PAINT) low++;
  uintptr_t lowest = (uintptr_t)&paint_stack[low];
  return g_sp_before > lowest ? (long)(g_sp_before - lowest) : 0;
}

/* Structure of the last factorised constraint matrix (the motion
 * projection's, n = nrow_vel; its envelope - the first non-zero column of
 * every row - is left in the scratch): the multiply-adds of a dense
 * factorisation against those of the envelope (skyline) factorisation the
 * library does. A hint for the solver, not a budget figure. */
static void factor_profile(const qmb_data *dd, long *dense, long *profile, int *n_out) {
  int n = dd->nrow_vel;
  const int *first = dd->scratch.first;
  *dense = *profile = 0;
  *n_out = n;
  if (n <= 0 || n > QMB_MAX_ROWS) return;
  for (int i = 0; i < n; i++)
    for (int j = 0; j <= i; j++) {
      *dense += j; /* l_ij needs sum over k < j */
      if (j >= first[i]) {
        int lo = first[i] > first[j] ? first[i] : first[j];
        *profile += j - lo;
      }
    }
}

static int cmp_u64(const void *a, const void *b) {
  uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
  return x < y ? -1 : x > y;
}

static void usage(const char *prog) {
  fprintf(stderr,
          "usage: %s MODEL (--walk FILE | --synthetic SECONDS) [--reps N] [--no-timing] "
          "[--forced] [--forced-slip] [--legodo] [--max-iter N] [--max-lin N]\n",
          prog);
}

/* best median, p99 and max over the repetitions (ns is sorted in place) */
typedef struct {
  uint64_t med, p99, max;
} bench_best;

static void best_update(bench_best *b, uint64_t *ns, int n) {
  qsort(ns, (size_t)n, sizeof *ns, cmp_u64);
  uint64_t med = ns[(n - 1) / 2], p99 = ns[(size_t)((n - 1) * 0.99)], mx = ns[n - 1];
  if (med < b->med) b->med = med;
  if (p99 < b->p99) b->p99 = p99;
  if (mx < b->max) b->max = mx;
}

/* the command line */
typedef struct {
  const char *model, *walk_path;
  double synth_s;
  int reps, timing, forced, with_legodo, max_iter, max_lin;
} bench_opts;

static void parse_args(int argc, char **argv, bench_opts *o) {
  enum {
    OPT_WALK = 256,
    OPT_SYNTH,
    OPT_REPS,
    OPT_NO_TIMING,
    OPT_FORCED,
    OPT_SLIP,
    OPT_LEGODO,
    OPT_MAX_ITER,
    OPT_MAX_LIN
  };
  static const struct option longopts[] = {{"walk", required_argument, NULL, OPT_WALK},
                                           {"synthetic", required_argument, NULL, OPT_SYNTH},
                                           {"reps", required_argument, NULL, OPT_REPS},
                                           {"no-timing", no_argument, NULL, OPT_NO_TIMING},
                                           {"forced", no_argument, NULL, OPT_FORCED},
                                           {"forced-slip", no_argument, NULL, OPT_SLIP},
                                           {"legodo", no_argument, NULL, OPT_LEGODO},
                                           {"max-iter", required_argument, NULL, OPT_MAX_ITER},
                                           {"max-lin", required_argument, NULL, OPT_MAX_LIN},
                                           {"help", no_argument, NULL, 'h'},
                                           {NULL, 0, NULL, 0}};
  *o = (bench_opts){.reps = 5, .timing = 1};
  for (int c; (c = getopt_long(argc, argv, "h", longopts, NULL)) != -1;) {
    switch (c) {
      case OPT_WALK: o->walk_path = optarg; break;
      case OPT_SYNTH: o->synth_s = qt_opt_double("--synthetic", optarg, 0.01, 3600); break;
      case OPT_REPS: o->reps = qt_opt_int("--reps", optarg, 1, 1000); break;
      case OPT_NO_TIMING: o->timing = 0; break;
      case OPT_FORCED: o->forced |= 1; break;
      case OPT_SLIP: o->forced |= 3; break;
      case OPT_LEGODO: o->with_legodo = 1; break;
      case OPT_MAX_ITER: o->max_iter = qt_opt_int("--max-iter", optarg, 1, QMB_MAX_ITER); break;
      case OPT_MAX_LIN: o->max_lin = qt_opt_int("--max-lin", optarg, 1, QMB_MAX_ITER); break;
      case 'h': usage(argv[0]); exit(0);
      default: usage(argv[0]); exit(2);
    }
  }
  if (optind < argc) o->model = argv[optind++];
  if (optind < argc) qt_usage_error("unexpected argument %s", argv[optind]);
  if (!o->model || (!o->walk_path && !(o->synth_s > 0)) || (o->walk_path && o->synth_s > 0))
    qt_usage_error("need a model and one walk (--walk FILE or --synthetic SECONDS)");
#ifndef BENCH_HAVE_LEGODO
  if (o->with_legodo) qt_usage_error("--legodo: this build has no leg odometry");
#endif
}

/* the model of this build named on the command line, with the options
 * --forced, --forced-slip, --max-iter and --max-lin applied, checked */
static const qmb_model *prepare_model(const bench_opts *o) {
  const qmb_model *m = bench_model(o->model);
  if (!m) qt_usage_error("model %s is not in this build", o->model);
  if (o->forced || o->max_iter || o->max_lin) {
    g_forced_model = *m;
    if (o->forced) g_forced_model.opt.tol = (qmb_real)FLT_MIN;
    if (o->forced) g_forced_model.opt.relin_rot = 0; /* every linearisation the limit allows */
    if (o->forced & 2) g_forced_model.opt.slip_gate = (qmb_real)FLT_MIN;
    if (o->max_iter) g_forced_model.opt.max_iter = o->max_iter;
    if (o->max_lin) g_forced_model.opt.max_lin = o->max_lin;
    m = &g_forced_model;
  }
  qmb_status ms = qmb_model_check(m);
  if (ms != QMB_OK) qt_die("model %s: %s", o->model, qmb_status_str(ms));
  return m;
}

static void load_walk(const bench_opts *o, bench_walk *w) {
  if (o->walk_path) {
    if (bench_walk_read(o->walk_path, w)) qt_die("cannot read walk %s", o->walk_path);
  } else {
    bench_walk_synthetic(w, o->synth_s);
  }
  if (w->n < 2) qt_die("walk too short");
}

/* the "key value" lines of the painted pass: sizes, stack, iterations,
 * the last factorisation's structure, contact counters, statuses */
static void print_pass(const bench_opts *o, const qmb_model *m, const bench_walk *w,
                       long stack_bytes) {
  printf("model %s\n", o->model);
  printf("model_source %s\n", bench_model_source());
  printf("nbody %d\n", m->nbody);
  printf("njoint %d\n", m->njoint);
  printf("ncontact %d\n", m->ncontact);
  printf("steps %d\n", w->n - 1);
  printf("walk_single_support %d\n", w->single_support);
  printf("walk_double_support %d\n", w->double_support);
  printf("data_bytes %lu\n", (unsigned long)sizeof(qmb_data));
  printf("model_bytes %lu\n", (unsigned long)sizeof(qmb_model));
  printf("stack_bytes %ld\n", stack_bytes);
  printf("pointer_bits %d\n", (int)(8 * sizeof(void *)));
  printf("iter_mean %.3f\n", (double)g_iter_total / (w->n - 1));
  printf("iter_max %ld\n", g_iter_max);
  printf("iter_min %ld\n", g_iter_min);
  printf("forced %d\n", o->forced);
  printf("opt_max_iter %d\n", m->opt.max_iter);
  printf("opt_max_lin %d\n", m->opt.max_lin);
  printf("steps_below_max_iter %ld\n", g_below_max);
  printf("nrow_pos_max %ld\n", g_nrow_pos_max);
  printf("nrow_vel_max %ld\n", g_nrow_vel_max);
  long dense, prof;
  int nf;
  factor_profile(&data, &dense, &prof, &nf);
  printf("factor_rows %d\n", nf);
  printf("factor_madds_dense %ld\n", dense);
  printf("factor_madds_profile %ld\n", prof);
  printf("touchdowns %lu\n", data.count.touchdowns);
  printf("slips %lu\n", data.count.slips);
  printf("liftoffs %lu\n", data.count.liftoffs);
  const char *sname[5] = {"ok", "warn_input", "warn_not_converged", "warn_projection",
                          "warn_numeric"};
  for (int i = 0; i < 5; i++) printf("status_%s %d\n", sname[i], g_status_count[i]);
  int nerr = 0;
  for (int i = 5; i < 16; i++) nerr += g_status_count[i];
  printf("status_error %d\n", nerr);
}

/* one timed replay of qmb_step: ns[k - 1] the wall-clock of step k */
static void time_qmb(const qmb_model *m, const bench_walk *w, uint64_t *ns) {
  if (reset(m, w) < 0) qt_die("qmb_reset failed");
  for (int k = 1; k < w->n; k++) {
    bench_walk_input(w, k, m, &input);
    uint64_t t0 = qmb_port_now_ns();
    (void)qmb_step(m, &data, &input);
    uint64_t t1 = qmb_port_now_ns();
    ns[k - 1] = t1 - t0;
  }
}

#ifdef BENCH_HAVE_LEGODO
/* the same for legodo_step */
static void time_legodo(legodo *lo, const qmb_model *m, const bench_walk *w, uint64_t *ns) {
  qmb_real p[3], qq[4], enc[QMB_MAX_ENCODERS];
  start_of(m, w, p, qq, enc);
  if (legodo_reset(lo, p, qq, enc) != QMB_OK) qt_die("legodo_reset failed");
  for (int k = 1; k < w->n; k++) {
    bench_walk_input(w, k, m, &input);
    uint64_t t0 = qmb_port_now_ns();
    (void)legodo_step(lo, &input);
    uint64_t t1 = qmb_port_now_ns();
    ns[k - 1] = t1 - t0;
  }
}
#endif

static void print_best(const char *prefix, const bench_best *b) {
  printf("%s_ns_median %llu\n", prefix, (unsigned long long)b->med);
  printf("%s_ns_p99 %llu\n", prefix, (unsigned long long)b->p99);
  printf("%s_ns_max %llu\n", prefix, (unsigned long long)b->max);
}

/* the timed repetitions: best median, p99 and max of qmb_step (and with
 * --legodo of legodo_step) over --reps replays */
static void timed_reps(const bench_opts *o, const qmb_model *m, const bench_walk *w) {
  int n = w->n - 1, with_legodo = o->with_legodo;
  uint64_t *ns = qt_calloc((size_t)n, sizeof *ns);
  bench_best q = {UINT64_MAX, UINT64_MAX, UINT64_MAX}, lo_best = q;
#ifdef BENCH_HAVE_LEGODO
  static legodo lo;
  if (with_legodo) {
    qmb_status ls = legodo_init(&lo, m, NULL);
    if (ls != QMB_OK) {
      printf("legodo_status %s\n", qmb_status_str(ls));
      with_legodo = 0;
    }
  }
#endif
  for (int r = 0; r < o->reps; r++) {
    time_qmb(m, w, ns);
    best_update(&q, ns, n);
#ifdef BENCH_HAVE_LEGODO
    if (with_legodo) {
      time_legodo(&lo, m, w, ns);
      best_update(&lo_best, ns, n);
    }
#endif
  }
  printf("reps %d\n", o->reps);
  print_best("host", &q);
  if (with_legodo) print_best("legodo", &lo_best);
  free(ns);
}

int main(int argc, char **argv) {
  bench_opts o;
  qt_set_prog(argv[0]);
  parse_args(argc, argv, &o);
  const qmb_model *m = prepare_model(&o);
  bench_walk w;
  load_walk(&o, &w);
  g_model = m;
  g_walk = &w;

  /* pass 1: qmb_step on the painted stack (stack depth; Geode markers) */
  g_reset_status = reset(m, &w);
  long stack_bytes = run_painted();
  if (stack_bytes < 0) qt_die("swapcontext failed");
  if (g_reset_status < 0) qt_die("qmb_reset: %s", qmb_status_str(g_reset_status));
  print_pass(&o, m, &w, stack_bytes);
  if (o.timing) timed_reps(&o, m, &w);
  bench_walk_free(&w);
  return 0;
}
