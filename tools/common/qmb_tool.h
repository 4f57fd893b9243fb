/* qmb_tool.h - helpers shared by the host tools (never linked into the
 * library): error exits, checked allocation, strict number parsing for
 * command lines, small double-precision quaternion maths.
 *
 * Exit codes used by every tool: 0 success, 1 a run-time failure (file,
 * model, simulation), 2 a bad command line (usage). */
#ifndef QMB_TOOL_H
#define QMB_TOOL_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#ifdef __cplusplus
extern "C" {
#endif

/* the program name used in messages ("qmb-sim"); set once in main */
void qt_set_prog(const char *name);
const char *qt_prog(void);

/* print "prog: message" on stderr and exit(1) / exit(2) */
__attribute__((noreturn, format(printf, 1, 2))) void qt_die(const char *fmt, ...);
__attribute__((noreturn, format(printf, 1, 2))) void qt_usage_error(const char *fmt, ...);
/* the usage error for what getopt_long (opterr = 0, optstring starting
 * with ':') returned as c = ':' (an option without its value) or any other
 * unhandled value (an unknown option): "option X needs a value" or
 * "unknown option X", exit 2 */
__attribute__((noreturn)) void qt_option_error(int c, char *const argv[]);
/* the next option of argv: getopt_long with the long options opts (<getopt.h>)
 * and the short option -h, opterr off; -1 after the last option. -h and a long
 * option whose value is 'h' (--help) print usage(stdout) and exit 0; an option
 * without its value or an unknown one is qt_option_error (exit 2). */
struct option;
int qt_getopt(int argc, char *const argv[], const struct option *opts, void (*usage)(FILE *));
/* "prog: message" on stderr, no exit */
__attribute__((format(printf, 1, 2))) void qt_warn(const char *fmt, ...);

/* allocation that never returns NULL (exit 1 on failure); n*s is checked
 * for overflow; n == 0 allocates one element */
void *qt_calloc(size_t n, size_t s);
char *qt_strdup(const char *s);

/* Strict parsing: the whole string must be the number, finite, inside
 * [lo, hi]. Return 0 on success, -1 otherwise (out untouched). Integers
 * accept decimal digits with an optional sign only (no "2.5", no "1e3"). */
int qt_parse_double(const char *s, double lo, double hi, double *out);
int qt_parse_long(const char *s, long lo, long hi, long *out);
int qt_parse_i64(const char *s, int64_t lo, int64_t hi, int64_t *out);

/* the same for a command-line option: on failure a usage error naming the
 * option, the value and the range (exit 2) */
double qt_opt_double(const char *opt, const char *s, double lo, double hi);
long qt_opt_long(const char *opt, const char *s, long lo, long hi);
int qt_opt_int(const char *opt, const char *s, int lo, int hi);
int64_t qt_opt_i64(const char *opt, const char *s, int64_t lo, int64_t hi);

/* a bounded copy of a string that may not be NUL-terminated within cap
 * bytes (decoded messages); always terminates dst */
void qt_strlcpy(char *dst, const char *src, size_t cap);
/* snprintf into dst that fails (exit 1, naming what) instead of truncating */
__attribute__((format(printf, 4, 5))) void qt_path(char *dst, size_t cap, const char *what,
                                                   const char *fmt, ...);

/* --- quaternions (w, x, y, z), unit, active; vectors of 3 doubles ------- */
void qt_quat_mul(double r[4], const double a[4], const double b[4]);
void qt_quat_conj(double r[4], const double q[4]);
/* r = R(q) v and r = R(q)^T v */
void qt_quat_rotate(double r[3], const double q[4], const double v[3]);
void qt_quat_rotate_inv(double r[3], const double q[4], const double v[3]);
/* normalise in place; returns 0 if q is not normalisable (then q = identity) */
int qt_quat_normalize(double q[4]);
/* rotation angle of q in [0, pi] */
double qt_quat_angle(const double q[4]);
/* q from the rotation vector v (angle |v| about v / |v|) and back */
void qt_quat_exp(double q[4], const double v[3]);
void qt_quat_log(double v[3], const double q[4]);
/* yaw (about world z) of the rotation's forward axis, rad in (-pi, pi] */
double qt_quat_yaw(const double q[4]);
/* q from Z-Y-X Euler angles and the Z-Y-X angles of q */
void qt_quat_from_rpy(double q[4], double roll, double pitch, double yaw);
void qt_quat_to_rpy(const double q[4], double *roll, double *pitch, double *yaw);
/* angle between the z axes of two orientations (tilt difference) */
double qt_tilt_between(const double qa[4], const double qb[4]);

#ifdef __cplusplus
}
#endif

#endif /* QMB_TOOL_H */
