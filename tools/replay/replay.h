/* replay.h - qmb-replay's parts:
 *   qmb_replay.c   command line; runs qmb-estimator, qmb-eval and qmb_plot.py
 *   replay_csv.c   CSV sensor log (layout v1) -> LCM event log of
 *                  qmb.meta_t, qmb.sensor_t and (with ground truth) qmb.truth_t
 *   replay_lcm.c   a recorded LCM log checked and counted; the estimates of a
 *                  run as a CSV (estimates.csv) */
#ifndef REPLAY_H
#define REPLAY_H

#include <stdint.h>
#include <stdio.h>

#include "est_models.h"

#define REPLAY_MAX_NOTES 16

/* what the input held and what was done with it (replay.json) */
typedef struct replay_stats_ {
  const char *format;      /* "csv" or "lcm" */
  long lines;              /* CSV: lines read */
  long rows;               /* samples taken */
  long malformed;          /* CSV: malformed lines, skipped (reported with their numbers) */
  long not_increasing;     /* CSV: rows whose time is not after the previous row's, skipped */
  long bad_payloads;       /* LCM: payloads that do not decode, by the checked decoders */
  double dt;               /* nominal sample interval (s) */
  const char *dt_from;     /* "metadata", "--dt", "median" or "meta_t" */
  long uneven;             /* intervals more than 10 % off the nominal dt */
  long gaps;               /* intervals of 1.5 dt and more */
  long missing;            /* samples missing in them (interval / dt - 1, rounded) */
  long negative_fsr;       /* negative force readings (passed on: offsets are data) */
  long unmeasured;         /* empty or nan sensor fields */
  long truth_rows;         /* samples with ground truth */
  int com_from_kinematics; /* the true CoM computed from the true root pose and encoders */
  int comvel_differenced;  /* the true CoM velocity differenced */
  int rootvel_missing;     /* truth_v / truth_w absent: the start is at rest */
  double t0;               /* time of the first sample (s) */
  double imu_latency;      /* CSV: the IMU's latency (s, --imu-latency), in meta_t.options */
  int64_t first_truth_seq; /* -1 none */
  int nnotes;
  char notes[REPLAY_MAX_NOTES][160];
} replay_stats;

void replay_note(replay_stats *st, const char *fmt, ...) __attribute__((format(printf, 2, 3)));

/* replay_csv.c: reads path (layout v1), writes the LCM log out; dt_opt > 0
 * overrides the nominal dt. 0, or -1 with a message (nothing usable). */
int replay_csv_convert(const char *path, const char *out, const est_model_set *set, double dt_opt,
                       replay_stats *st);

/* replay_lcm.c: counts what a recorded LCM log holds (sensor_t, truth_t, meta_t).
 * 0, or -1 with a message (unreadable, no sample). */
int replay_lcm_scan(const char *path, replay_stats *st);

/* writes the estimates of the run log as CSV (one row per estimate); the
 * torso frame origin and its velocity from the torso's centre of mass with
 * the table's body 0. Returns the rows written, -1 on failure. */
long replay_write_estimates(const char *runlog, const char *csv, const est_model_set *set,
                            double t0);

/* 1 if path starts with the LCM event log magic */
int replay_is_lcm_log(const char *path);

#endif /* REPLAY_H */
