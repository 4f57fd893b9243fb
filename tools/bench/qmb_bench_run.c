/* qmb_bench_run.c - replay a walk through qmb_step for one model.
 *
 *   qmb-bench-run[-VARIANT] MODEL (--walk FILE | --synthetic SECONDS)
 *                 [--reps N] [--no-timing]
 *
 * Prints "key value" lines: the model, the walk, sizeof(qmb_data), the
 * deepest stack use of qmb_step (measured: the replay runs once on a painted
 * stack of its own), step statuses, and unless --no-timing the host
 * wall-clock per step (median, p99, max; each the best over N repetitions).
 * Every qmb_step of the first (painted) replay is bracketed by the marker
 * functions qmb_geode_step_begin / qmb_geode_step_end, where the Geode
 * instruction counter (tools/geode) splits its counts into steps.
 * The same source builds for the host and, statically, for the Geode. */
#define _GNU_SOURCE
#include <qmb/qmb.h>
#include <qmb_port.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <ucontext.h>

#include "bench_walk.h"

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
static long g_iter_total, g_iter_max, g_nrow_pos_max, g_nrow_vel_max;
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

static qmb_status reset(const qmb_model *m, const bench_walk *w) {
  qmb_real p[3], q[4], enc[QMB_MAX_ENCODERS];
  const bench_sample *s = &w->s[0];
  memset(enc, 0, sizeof enc);
  for (int i = 0; i < s->nenc && i < QMB_MAX_ENCODERS; i++) enc[i] = (qmb_real)s->enc[i];
  start_pose(m, s, enc, p, q);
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

int main(int argc, char **argv) {
  const char *model = NULL, *walk_path = NULL;
  double synth_s = 0;
  int reps = 5, timing = 1;
  for (int i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "--walk") && i + 1 < argc)
      walk_path = argv[++i];
    else if (!strcmp(argv[i], "--synthetic") && i + 1 < argc)
      synth_s = atof(argv[++i]);
    else if (!strcmp(argv[i], "--reps") && i + 1 < argc)
      reps = atoi(argv[++i]);
    else if (!strcmp(argv[i], "--no-timing"))
      timing = 0;
    else if (argv[i][0] != '-' && !model)
      model = argv[i];
    else {
      fprintf(stderr,
              "usage: %s MODEL (--walk FILE | --synthetic SECONDS) [--reps N] [--no-timing]\n",
              argv[0]);
      return 2;
    }
  }
  if (!model || (!walk_path && !(synth_s > 0))) {
    fprintf(stderr, "%s: need a model and a walk\n", argv[0]);
    return 2;
  }
  const qmb_model *m = bench_model(model);
  if (!m) {
    fprintf(stderr, "%s: model %s is not in this build\n", argv[0], model);
    return 2;
  }
  qmb_status ms = qmb_model_check(m);
  if (ms != QMB_OK) {
    fprintf(stderr, "%s: model %s: %s\n", argv[0], model, qmb_status_str(ms));
    return 1;
  }
  bench_walk w;
  if (walk_path) {
    if (bench_walk_read(walk_path, &w)) {
      fprintf(stderr, "%s: cannot read walk %s\n", argv[0], walk_path);
      return 1;
    }
  } else {
    bench_walk_synthetic(&w, synth_s);
  }
  if (w.n < 2) {
    fprintf(stderr, "%s: walk too short\n", argv[0]);
    return 1;
  }
  g_model = m;
  g_walk = &w;

  /* pass 1: qmb_step on the painted stack (stack depth; Geode markers) */
  g_reset_status = reset(m, &w);
  long stack_bytes = run_painted();
  if (stack_bytes < 0) {
    fprintf(stderr, "%s: swapcontext failed\n", argv[0]);
    return 1;
  }
  if (g_reset_status < 0) {
    fprintf(stderr, "%s: qmb_reset: %s\n", argv[0], qmb_status_str(g_reset_status));
    return 1;
  }

  printf("model %s\n", model);
  printf("model_source %s\n", bench_model_source());
  printf("nbody %d\n", m->nbody);
  printf("njoint %d\n", m->njoint);
  printf("ncontact %d\n", m->ncontact);
  printf("steps %d\n", w.n - 1);
  printf("walk_single_support %d\n", w.single_support);
  printf("walk_double_support %d\n", w.double_support);
  printf("data_bytes %lu\n", (unsigned long)sizeof(qmb_data));
  printf("model_bytes %lu\n", (unsigned long)sizeof(qmb_model));
  printf("stack_bytes %ld\n", stack_bytes);
  printf("pointer_bits %d\n", (int)(8 * sizeof(void *)));
  printf("iter_mean %.3f\n", (double)g_iter_total / (w.n - 1));
  printf("iter_max %ld\n", g_iter_max);
  printf("nrow_pos_max %ld\n", g_nrow_pos_max);
  printf("nrow_vel_max %ld\n", g_nrow_vel_max);
  {
    long dense, prof;
    int nf;
    factor_profile(&data, &dense, &prof, &nf);
    printf("factor_rows %d\n", nf);
    printf("factor_madds_dense %ld\n", dense);
    printf("factor_madds_profile %ld\n", prof);
  }
  printf("touchdowns %lu\n", data.count.touchdowns);
  printf("liftoffs %lu\n", data.count.liftoffs);
  const char *sname[5] = {"ok", "warn_input", "warn_not_converged", "warn_projection",
                          "warn_numeric"};
  for (int i = 0; i < 5; i++) printf("status_%s %d\n", sname[i], g_status_count[i]);
  int nerr = 0;
  for (int i = 5; i < 16; i++) nerr += g_status_count[i];
  printf("status_error %d\n", nerr);

  if (timing) {
    int n = w.n - 1;
    uint64_t *ns = malloc((size_t)n * sizeof *ns);
    uint64_t best_med = UINT64_MAX, best_p99 = UINT64_MAX, best_max = UINT64_MAX;
    if (!ns) return 1;
    if (reps < 1) reps = 1;
    for (int r = 0; r < reps; r++) {
      if (reset(m, &w) < 0) return 1;
      for (int k = 1; k < w.n; k++) {
        bench_walk_input(&w, k, m, &input);
        uint64_t t0 = qmb_port_now_ns();
        (void)qmb_step(m, &data, &input);
        uint64_t t1 = qmb_port_now_ns();
        ns[k - 1] = t1 - t0;
      }
      qsort(ns, (size_t)n, sizeof *ns, cmp_u64);
      uint64_t med = ns[(n - 1) / 2], p99 = ns[(size_t)((n - 1) * 0.99)], mx = ns[n - 1];
      if (med < best_med) best_med = med;
      if (p99 < best_p99) best_p99 = p99;
      if (mx < best_max) best_max = mx;
    }
    printf("reps %d\n", reps);
    printf("host_ns_median %llu\n", (unsigned long long)best_med);
    printf("host_ns_p99 %llu\n", (unsigned long long)best_p99);
    printf("host_ns_max %llu\n", (unsigned long long)best_max);
    free(ns);
  }
  bench_walk_free(&w);
  return 0;
}
