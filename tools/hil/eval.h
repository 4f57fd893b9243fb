/* eval.h - qmb-eval's parts: reading an LCM log of a host-in-the-loop run
 * (eval_log.c), the error maths and statistics (eval_metrics.c), and the
 * outputs (eval_output.c: errors.csv, report.json, the printed table).
 * qmb_eval.c holds the command line. */
#ifndef QMB_EVAL_H
#define QMB_EVAL_H

#include <stdint.h>
#include <stdio.h>

#include "qmb_lcm_check.h"

/* the filters of the estimate stream, in the order of every table */
enum { EVAL_QMB, EVAL_LEG, EVAL_UKF, EVAL_NFILT };
extern const char *const eval_filter_name[EVAL_NFILT];  /* "qmb", "leg_odometry", "ukf" */
extern const char *const eval_filter_label[EVAL_NFILT]; /* "QMB-UKF", ... */

/* the channels read, for the decode-failure counters */
enum { EVAL_CH_TRUTH, EVAL_CH_ESTIMATE, EVAL_CH_SENSOR, EVAL_CH_META, EVAL_NCH };
extern const char *const eval_channel_name[EVAL_NCH];

/* the four 3-D blocks of the root error state (dp, dtheta, dv, domega) */
enum { EVAL_BPOS, EVAL_BROT, EVAL_BVEL, EVAL_BANG, EVAL_NBLOCK };
extern const char *const eval_block_name[EVAL_NBLOCK]; /* "position", ... */
#define EVAL_CHI2_3_95 7.814727903251178               /* chi^2 quantile, 3 dof, 0.95 */

/* one body's state, world frame: CoM position, frame orientation (w x y z),
 * CoM velocity, angular velocity */
typedef struct eval_body_ {
  double pos[3], quat[4], vel[3], angvel[3];
} eval_body;

/* one truth sample (QMB_TRUTH) */
typedef struct eval_truth_ {
  int64_t seq, utime;
  long order; /* position in the log, first = 0 */
  double com[3], com_vel[3];
  int have_root[EVAL_NFILT]; /* the truth has the body the filter calls its root */
  eval_body root[EVAL_NFILT];
  int have_imu; /* the body carrying the gyro (the filters' root) */
  double imu_quat[4], imu_angvel[3];
  int standing; /* every foot of the truth in contact */
} eval_truth;

/* one estimate of one filter (QMB_ESTIMATE) */
typedef struct eval_est_ {
  int64_t seq;
  long order;
  int nonfinite; /* some value not finite, or no body at all */
  eval_body root;
  double com[3], com_vel[3];
  int has_cov;
  double cov[EVAL_NBLOCK][9]; /* diagonal 3x3 blocks of root_cov, row-major */
  int64_t compute_ns;
  int status, faults;
} eval_est;

/* the gyro of one sensor sample (QMB_SENSOR) */
typedef struct eval_gyro_ {
  int64_t seq, utime;
  long order;
  double w[3];  /* rad/s, IMU axes */
  int valid[3]; /* per axis */
} eval_gyro;

/* what reading the log counted */
typedef struct eval_counts_ {
  long events;        /* events read */
  long truth, sensor; /* messages decoded */
  long est[EVAL_NFILT];
  long meta;
  long other_channel, other_filter;
  long decode_errors; /* undecodable messages (checked decoders), dropped */
  long duplicates;    /* repeated seq of the same stream, later ones dropped */
  long unmatched_est; /* estimates without a truth sample of their seq */
  long truth_seq_gaps;
  long resyncs;          /* corrupt stretches skipped to the next event header */
  int64_t bytes_skipped; /* bytes in them */
  int64_t events_lost;   /* missing event numbers */
} eval_counts;

typedef struct eval_log_ {
  /* run metadata (the first QMB_META) */
  int have_meta;
  char scenario[64];
  int64_t seed;
  double dt, duration;
  int nbody;
  char **body_name;
  /* per filter: the name of its root body and that body's truth index */
  char root_name[EVAL_NFILT][64];
  int root_truth[EVAL_NFILT]; /* -1: not found (body 0 of the truth used) */
  int imu_truth;              /* truth index of the gyro's body (first filter's root) */
  /* records, sorted by (seq, order), duplicates removed */
  eval_truth *truth;
  long ntruth;
  eval_est *est[EVAL_NFILT];
  long nest[EVAL_NFILT];
  eval_gyro *gyro;
  long ngyro;
  eval_counts n;
  qmb_lcm_drops drops[EVAL_NCH]; /* undecodable messages by channel and kind */
} eval_log;

/* reads the whole log (two passes: first sizes, then records); 0 on
 * success, -1 when the file cannot be read (message printed). Damage in the
 * log (corrupt events, lost events) is counted in L->n, not fatal. */
int eval_log_read(const char *path, eval_log *L);
void eval_log_free(eval_log *L);
/* the filters with at least one estimate in the log, names on f (one a line) */
int eval_log_list_filters(const char *path, FILE *f);

/* ---- errors and statistics --------------------------------------------- */

/* the errors of one estimate against the truth of its sample */
typedef struct eval_err_ {
  double pos[3], pos_n;     /* CoM position, world */
  double rpy[3], rot;       /* torso rotation error: Z-Y-X angles of q_err, total angle */
  double tilt;              /* angle between estimated and true torso z axis */
  double vel[3], vel_n;     /* CoM velocity, world */
  double w[3], w_n;         /* torso angular velocity, world */
  double w_torso[3];        /* torso angular velocity in its own axes, estimate less truth */
  double nees[EVAL_NBLOCK]; /* NaN without a usable covariance */
} eval_err;

typedef struct eval_stats_ {
  int present; /* the log holds estimates of this filter */
  long steps, nan_steps, ok;
  double pos_final, pos_sq, pos_max;
  double rot_final, yaw_final, yaw_sq;
  double tilt_sq, vel_sq, w_sq, w_torso_sq[3];
  int64_t *ns; /* compute_ns of the matched steps */
  long nns;
  double ns_median, ns_max;
  long cov_steps; /* ok steps with has_cov */
  long cov_bad;   /* of them: a block not positive definite */
  double nees_sum[EVAL_NBLOCK];
  long nees_n[EVAL_NBLOCK], nees_in[EVAL_NBLOCK];
  /* the gyro comparison: this filter's torso-axis error where the gyro axis
   * was measured */
  double gcmp_sq[3];
  long gcmp_n[3];
} eval_stats;

/* the raw gyro against the truth, after its mean at rest */
typedef struct eval_gyro_ref_ {
  int axes[3];       /* measured in some sample */
  long rest_n[3];    /* samples in the rest window */
  double rest_end_s; /* the window ends here (relative time) */
  double rest_mean[3];
  double err_sq[3];
  long err_n[3];
  long samples; /* gyro samples matched to a truth sample */
} eval_gyro_ref;

#define EVAL_REST_MAX_S 0.4 /* the rest window: at most the first 0.4 s */
#define EVAL_REST_MIN_N 10  /* fewer rest samples: no gyro reference */

/* the whole evaluation, filled by eval_run */
typedef struct eval_result_ {
  const char *experiment;
  double duration, distance;
  long rows;
  eval_stats s[EVAL_NFILT];
  eval_gyro_ref g;
} eval_result;

struct eval_csv_;
/* the per-sample row callback: errors of every filter (NULL = no estimate) */
typedef void (*eval_row_fn)(void *ctx, const eval_truth *t, double t_rel,
                            const eval_est *const e[EVAL_NFILT],
                            const eval_err *const o[EVAL_NFILT], const eval_gyro *g,
                            const double gyro_err[3]);

/* computes every error and statistic; calls row for every truth sample in
 * seq order (errors.csv) */
void eval_run(const eval_log *L, eval_result *R, eval_row_fn row, void *ctx);
void eval_result_free(eval_result *R);

/* derived figures (NaN where nothing was measured) */
double eval_rms(double sq, long n);

/* ---- outputs ------------------------------------------------------------ */

/* errors.csv: header, then one row per truth sample (eval_csv_row as the
 * callback of eval_run) */
typedef struct eval_csv_ {
  FILE *f;
  const char *path;
  int col;
} eval_csv;
void eval_csv_open(eval_csv *c, const char *path);
void eval_csv_row(void *ctx, const eval_truth *t, double t_rel, const eval_est *const e[EVAL_NFILT],
                  const eval_err *const o[EVAL_NFILT], const eval_gyro *g,
                  const double gyro_err[3]);
void eval_csv_close(eval_csv *c);

void eval_write_report(const char *path, const eval_log *L, const eval_result *R);
void eval_print_table(FILE *f, const eval_log *L, const eval_result *R);

#endif /* QMB_EVAL_H */
