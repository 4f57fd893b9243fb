/* est_node.h - the estimator node's state, shared by its parts:
 *   qmb_estimator.c  command line, main loop, exit
 *   est_core.c       the sample pipeline: queue, seq checks, start, restart
 *   est_lcm.c        LCM: subscriptions, checked decoding, bounded copies, --log
 *   est_filters.c    the three filters: start, step, publish qmb.estimate_t
 *   est_diag.c       progress lines, diagnostics against the truth, exit report
 *   est_seq.c        which samples are taken (sequence numbers, time stamps)
 *   est_models.c     the model tables by name */
#ifndef EST_NODE_H
#define EST_NODE_H

#include <stdint.h>
#include <stdio.h>

#include <lcm/eventlog.h>
#include <lcm/lcm.h>

#include "est_models.h"
#include "est_seq.h"
#include "legodo.h"
#include "qmb/qmb.h"
#include "qmb_lcm_check.h"

#define EST_NFILT 3     /* qmb, ukf, leg_odometry */
#define EST_MAX_ENC 64  /* encoders in one sensor_t we keep */
#define EST_MAX_FSR 16  /* force sensors */
#define EST_MAX_BODY 64 /* truth bodies */
#define EST_NAME_LEN 64 /* longest name in a meta_t, NUL included */
#define EST_QUEUE 256   /* samples waiting (1.28 s at 5 ms) */
#define EST_RING 64     /* truths and estimates kept, by seq */
#define EST_NFAULT 32   /* fault bits counted */

/* ---- copies of the messages (bounded, nothing to free) ---------------------- */

typedef struct est_sample_ {
  int64_t utime, seq;
  double dt;
  int acc_valid;
  double acc[3];
  int gyro_valid[3];
  double gyro[3];
  int nenc;
  double enc[EST_MAX_ENC];
  int enc_valid[EST_MAX_ENC];
  int nfsr;
  double fsr[EST_MAX_FSR];
} est_sample;

typedef struct est_truth_ {
  int valid;
  int64_t utime, seq;
  int nbody;
  double pos[EST_MAX_BODY][3], quat[EST_MAX_BODY][4], vel[EST_MAX_BODY][3];
  double angvel[EST_MAX_BODY][3], frame_pos[EST_MAX_BODY][3];
  double com[3];
  int ncontact;
  int contact[2];
} est_truth;

/* the names of the sample and truth arrays (meta_t) */
typedef struct est_names_ {
  int nenc, nfsr, nbody;
  char enc[EST_MAX_ENC][EST_NAME_LEN];
  char fsr[EST_MAX_FSR][EST_NAME_LEN];
  char body[EST_MAX_BODY][EST_NAME_LEN];
} est_names;

/* ---- one filter --------------------------------------------------------------- */

typedef enum est_kind_ { EST_KIND_QMB, EST_KIND_LEGODO } est_kind;

typedef struct est_filter_ {
  const char *name; /* "qmb", "ukf", "leg_odometry" */
  est_kind kind;
  const est_table *t;
  qmb_data *d;                   /* EST_KIND_QMB */
  legodo *lo;                    /* EST_KIND_LEGODO */
  int enc_map[QMB_MAX_ENCODERS]; /* model encoder -> sample index, -1 */
  int fsr_map[QMB_MAX_FSR];
  int body_map[QMB_MAX_BODIES]; /* model body -> truth body index, -1 */
  long steps, errors, warnings, long_gaps;
  long body_fault_steps[QMB_MAX_BODIES]; /* steps with some fault bit on the body */
  unsigned body_fault_bits[QMB_MAX_BODIES];
  long fault_steps[EST_NFAULT]; /* steps with fault bit k */
  uint64_t ns_max;
  double ns_sum;
} est_filter;

/* ---- the node ------------------------------------------------------------------ */

enum { EST_CH_SENSOR, EST_CH_TRUTH, EST_CH_META, EST_NCH };

typedef struct est_node_ {
  lcm_t *lcm;
  lcm_subscription_t *sub[EST_NCH + 1]; /* + the raw recorder */
  lcm_eventlog_t *log;
  int64_t log_events;
  int publish;
  int progress;
  const est_model_set *models;

  /* start: from the truth of the first sample, or from a given root pose */
  int start_from_pose;
  double start_pos[3], start_quat[4];

  /* meta */
  int have_meta;
  double duration, dt;
  est_names names;
  est_names names_next; /* of a later meta_t with other names, for a restart */
  int names_pending;
  double next_duration, next_dt;
  int64_t last_meta_utime;
  double imu_latency; /* s: the first meta_t's "imu_latency=" (the filters' gyro lead) */
  int restart_hint;   /* a meta_t from before the last sample taken */
  long metas, meta_refused;

  /* samples not yet processed; truths by seq */
  est_sample q[EST_QUEUE];
  int qhead, qlen;
  est_truth tr[EST_RING];

  est_filter f[EST_NFILT];
  int initialised;
  est_seq seq;
  int64_t first_utime;
  int ended; /* a sample at the planned end was processed */

  /* progress */
  double next_progress; /* s */
  int64_t progress_seq; /* a progress line waits for the truth of this seq, -1 none */
  double progress_t;

  /* diagnostics against the truth (never fed to the filters), by seq */
  double est_com[EST_RING][EST_NFILT][3];
  int64_t est_seq[EST_RING];
  double est_pos[EST_RING][QMB_MAX_BODIES][3]; /* qmb's bodies */
  int est_contact[EST_RING][QMB_MAX_CONTACTS];
  int compared[EST_RING];
  int contact_side[QMB_MAX_CONTACTS]; /* truth contact index (0 left, 1 right), -1 */
  long diag_n;
  double body_sq[QMB_MAX_BODIES], body_last[QMB_MAX_BODIES], body_max[QMB_MAX_BODIES];
  long contact_agree[QMB_MAX_CONTACTS], contact_est_only[QMB_MAX_CONTACTS],
      contact_truth_only[QMB_MAX_CONTACTS];
  long com_n[EST_NFILT];
  double com_sq[EST_NFILT], com_last[EST_NFILT];

  /* counters */
  long received, processed, lost, gap_events, late, out_of_range, inconsistent;
  long restarts, resyncs, dropped_before_start, queue_overflow, publish_errors;
  long truth_refused;
  qmb_lcm_drops drops[EST_NCH];
  uint64_t last_msg_ns;
  long msgs;
} est_node;

/* index into the rings for a seq >= 0 */
static inline int est_ring(int64_t seq) { return (int)(seq % EST_RING); }

/* est_lcm.c */
int est_lcm_open(est_node *n, const char *url, const char *logpath, int replay);
void est_lcm_close(est_node *n);
void est_log_write(est_node *n, const char *channel, const void *data, int len, int64_t ts);
const char *est_channel_name(int c); /* EST_CH_* -> "QMB_SENSOR" ... */

/* est_filters.c */
int est_filters_setup(est_node *n, const est_model_set *set);
void est_filters_map(est_node *n);
int est_filters_start(est_node *n, const est_sample *s, const est_truth *t);
void est_filters_step(est_node *n, const est_sample *s, double dt);

/* est_core.c */
void est_core_queue(est_node *n, const est_sample *s);
void est_core_process(est_node *n);
void est_core_meta(est_node *n, int64_t utime);

/* est_diag.c */
void est_diag_note(est_node *n, const est_sample *s);
void est_diag_truth(est_node *n, int64_t seq);
void est_diag_progress(est_node *n, int force);
void est_diag_report(const est_node *n);

#endif /* EST_NODE_H */
