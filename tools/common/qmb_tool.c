/* qmb_tool.c - see qmb_tool.h */
#define _POSIX_C_SOURCE 200809L
#include "qmb_tool.h"

#include <errno.h>
#include <getopt.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static const char *g_prog = "qmb";

void qt_set_prog(const char *name) {
  if (name && *name) g_prog = name;
}

const char *qt_prog(void) { return g_prog; }

static void vmsg(const char *fmt, va_list ap) {
  fprintf(stderr, "%s: ", g_prog);
  vfprintf(stderr, fmt, ap);
  fputc('\n', stderr);
}

void qt_die(const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  vmsg(fmt, ap);
  va_end(ap);
  exit(1);
}

void qt_usage_error(const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  vmsg(fmt, ap);
  va_end(ap);
  fprintf(stderr, "%s: see --help\n", g_prog);
  exit(2);
}

void qt_option_error(int c, char *const argv[]) {
  const char *opt = optind > 0 ? argv[optind - 1] : "?";
  if (c == ':') qt_usage_error("option %s needs a value", opt);
  qt_usage_error("unknown option %s", opt);
}

int qt_getopt(int argc, char *const argv[], const struct option *opts, void (*usage)(FILE *)) {
  opterr = 0;
  int c = getopt_long(argc, argv, ":h", opts, NULL);
  if (c == 'h') {
    usage(stdout);
    exit(0);
  }
  if (c == ':' || c == '?') qt_option_error(c, argv);
  return c;
}

void qt_warn(const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  vmsg(fmt, ap);
  va_end(ap);
}

void *qt_calloc(size_t n, size_t s) {
  if (n == 0) n = 1;
  if (s == 0) s = 1;
  if (n > SIZE_MAX / s) qt_die("allocation of %zu x %zu bytes overflows", n, s);
  void *p = calloc(n, s);
  if (!p) qt_die("out of memory (%zu bytes)", n * s);
  return p;
}

char *qt_strdup(const char *s) {
  size_t n = strlen(s) + 1;
  char *p = qt_calloc(n, 1);
  memcpy(p, s, n);
  return p;
}

int qt_parse_double(const char *s, double lo, double hi, double *out) {
  if (!s || !*s) return -1;
  char *end;
  errno = 0;
  double v = strtod(s, &end);
  if (errno || end == s || *end || !isfinite(v) || !(v >= lo) || !(v <= hi)) return -1;
  *out = v;
  return 0;
}

/* decimal integer: optional sign, then digits only */
static int int_syntax(const char *s) {
  if (!s || !*s) return 0;
  if (*s == '+' || *s == '-') s++;
  if (!*s) return 0;
  for (; *s; s++) {
    if (*s < '0' || *s > '9') return 0;
  }
  return 1;
}

int qt_parse_i64(const char *s, int64_t lo, int64_t hi, int64_t *out) {
  if (!int_syntax(s)) return -1;
  char *end;
  errno = 0;
  long long v = strtoll(s, &end, 10);
  if (errno || *end || v < lo || v > hi) return -1;
  *out = (int64_t)v;
  return 0;
}

int qt_parse_long(const char *s, long lo, long hi, long *out) {
  int64_t v;
  if (qt_parse_i64(s, lo, hi, &v) != 0) return -1;
  *out = (long)v;
  return 0;
}

double qt_opt_double(const char *opt, const char *s, double lo, double hi) {
  double v;
  if (!s) qt_usage_error("%s needs a value", opt);
  if (qt_parse_double(s, lo, hi, &v) != 0)
    qt_usage_error("%s: '%s' is not a finite number in [%g, %g]", opt, s, lo, hi);
  return v;
}

int64_t qt_opt_i64(const char *opt, const char *s, int64_t lo, int64_t hi) {
  int64_t v;
  if (!s) qt_usage_error("%s needs a value", opt);
  if (qt_parse_i64(s, lo, hi, &v) != 0)
    qt_usage_error("%s: '%s' is not an integer in [%lld, %lld]", opt, s, (long long)lo,
                   (long long)hi);
  return v;
}

long qt_opt_long(const char *opt, const char *s, long lo, long hi) {
  return (long)qt_opt_i64(opt, s, lo, hi);
}

int qt_opt_int(const char *opt, const char *s, int lo, int hi) {
  return (int)qt_opt_i64(opt, s, lo, hi);
}

void qt_strlcpy(char *dst, const char *src, size_t cap) {
  if (cap == 0) return;
  size_t i = 0;
  if (src) {
    for (; i + 1 < cap && src[i]; i++) dst[i] = src[i];
  }
  dst[i] = 0;
}

void qt_path(char *dst, size_t cap, const char *what, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  int n = vsnprintf(dst, cap, fmt, ap);
  va_end(ap);
  if (n < 0 || (size_t)n >= cap)
    qt_die("%s: path too long (%d bytes, at most %zu)", what, n, cap - 1);
}

/* --- quaternions -------------------------------------------------------- */

void qt_quat_mul(double r[4], const double a[4], const double b[4]) {
  double t[4];
  t[0] = a[0] * b[0] - a[1] * b[1] - a[2] * b[2] - a[3] * b[3];
  t[1] = a[0] * b[1] + a[1] * b[0] + a[2] * b[3] - a[3] * b[2];
  t[2] = a[0] * b[2] - a[1] * b[3] + a[2] * b[0] + a[3] * b[1];
  t[3] = a[0] * b[3] + a[1] * b[2] - a[2] * b[1] + a[3] * b[0];
  memcpy(r, t, sizeof t);
}

void qt_quat_conj(double r[4], const double q[4]) {
  r[0] = q[0];
  r[1] = -q[1];
  r[2] = -q[2];
  r[3] = -q[3];
}

void qt_quat_rotate(double r[3], const double q[4], const double v[3]) {
  /* r = v + 2 w (u x v) + 2 u x (u x v), u = vec(q) */
  const double w = q[0], *u = q + 1;
  double c[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
  double cc[3] = {u[1] * c[2] - u[2] * c[1], u[2] * c[0] - u[0] * c[2], u[0] * c[1] - u[1] * c[0]};
  for (int i = 0; i < 3; i++) r[i] = v[i] + 2 * (w * c[i] + cc[i]);
}

void qt_quat_rotate_inv(double r[3], const double q[4], const double v[3]) {
  double c[4];
  qt_quat_conj(c, q);
  qt_quat_rotate(r, c, v);
}

int qt_quat_normalize(double q[4]) {
  double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (!(n > 1e-12) || !isfinite(n)) {
    q[0] = 1;
    q[1] = q[2] = q[3] = 0;
    return 0;
  }
  for (int i = 0; i < 4; i++) q[i] /= n;
  return 1;
}

double qt_quat_angle(const double q[4]) {
  double s = sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  return 2 * atan2(s, fabs(q[0]));
}

void qt_quat_exp(double q[4], const double v[3]) {
  double a = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
  double s = a > 1e-12 ? sin(0.5 * a) / a : 0.5;
  q[0] = cos(0.5 * a);
  for (int i = 0; i < 3; i++) q[1 + i] = s * v[i];
}

void qt_quat_log(double v[3], const double q[4]) {
  double w = q[0], sg = 1;
  if (w < 0) {
    w = -w;
    sg = -1;
  }
  double s = sqrt(q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  double a = 2 * atan2(s, w);
  double k = s > 1e-12 ? a / s : 2.0;
  for (int i = 0; i < 3; i++) v[i] = sg * k * q[1 + i];
}

double qt_quat_yaw(const double q[4]) {
  const double ex[3] = {1, 0, 0};
  double f[3];
  qt_quat_rotate(f, q, ex);
  return atan2(f[1], f[0]);
}

void qt_quat_from_rpy(double q[4], double roll, double pitch, double yaw) {
  double cr = cos(0.5 * roll), sr = sin(0.5 * roll);
  double cp = cos(0.5 * pitch), sp = sin(0.5 * pitch);
  double cy = cos(0.5 * yaw), sy = sin(0.5 * yaw);
  q[0] = cr * cp * cy + sr * sp * sy;
  q[1] = sr * cp * cy - cr * sp * sy;
  q[2] = cr * sp * cy + sr * cp * sy;
  q[3] = cr * cp * sy - sr * sp * cy;
}

void qt_quat_to_rpy(const double q[4], double *roll, double *pitch, double *yaw) {
  double w = q[0], x = q[1], y = q[2], z = q[3];
  double sp = 2 * (w * y - z * x);
  if (sp > 1) sp = 1;
  if (sp < -1) sp = -1;
  if (roll) *roll = atan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y));
  if (pitch) *pitch = asin(sp);
  if (yaw) *yaw = atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z));
}

double qt_tilt_between(const double qa[4], const double qb[4]) {
  const double ez[3] = {0, 0, 1};
  double a[3], b[3];
  qt_quat_rotate(a, qa, ez);
  qt_quat_rotate(b, qb, ez);
  double c = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  double cr[3] = {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
  double s = sqrt(cr[0] * cr[0] + cr[1] * cr[1] + cr[2] * cr[2]);
  return atan2(s, c);
}
