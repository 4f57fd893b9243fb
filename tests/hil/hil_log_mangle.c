/* hil_log_mangle.c - makes a simulator log imperfect for the estimator-node
 * tests. QMB_SENSOR samples are changed as asked; every other event passes
 * unchanged (the truth stays complete, so the evaluator scores what is left).
 *
 *   hil_log_mangle IN OUT DROP LATE [options]
 *
 * DROP: drop every DROP-th sample (seq % DROP == DROP - 1; 0 = none); LATE:
 * deliver every LATE-th sample (seq % LATE == LATE / 2) again after the next
 * one, a late duplicate (0 = none). Options:
 *   --burst PERIOD:LEN   drop LEN samples in a row every PERIOD samples
 *                        (seq % PERIOD >= PERIOD - LEN)
 *   --fsr-offset S       add a constant zero offset to every force-sensor cell,
 *                        normal with std S newtons (seeded), readings may go < 0
 *   --seq-max K          a copy of the sample of seq K with seq = INT64_MAX, before it
 *   --seq-negative K     a copy of the sample of seq K with seq = -K - 1, before it
 *   --utime-min K        a copy of the sample of seq K with utime = INT64_MIN, before it
 *   --restart K          after the sample of seq K the whole log starts again
 *                        from its first event (a restarted simulator)
 *   --seed N             seed of the offsets (default 1)
 *   --meta-options STR   every meta_t's options text replaced by STR
 *
 * Prints "dropped N late M" and what else it did, for the test to compare
 * with the node's counters. Encoded with the generated codecs. */
#define _POSIX_C_SOURCE 200809L
#include <getopt.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <lcm/eventlog.h>

#include "qmb_lcm_check.h"
#include "qmb_meta_t.h"
#include "qmb_tool.h"

#define MAX_FSR 64

static lcm_eventlog_t *g_out;
static long g_written;

static void put(lcm_eventlog_event_t *ev) {
  ev->eventnum = g_written;
  if (lcm_eventlog_write_event(g_out, ev) != 0) qt_die("write failed");
  g_written++;
}

/* a sample re-encoded into a copy of its event */
static void put_sensor(const lcm_eventlog_event_t *ev, const qmb_sensor_t *s) {
  static uint8_t buf[1 << 16];
  int len = qmb_sensor_t_encode(buf, 0, (int)sizeof buf, s);
  if (len < 0) qt_die("encoding a sample failed");
  lcm_eventlog_event_t e = *ev;
  e.data = buf;
  e.datalen = len;
  put(&e);
}

/* a meta_t with its options text replaced (one that does not decode passes
 * unchanged) */
static void put_meta(lcm_eventlog_event_t *ev, const char *options) {
  static uint8_t buf[1 << 16];
  qmb_meta_t m;
  if (qmb_meta_t_decode(ev->data, 0, (int)ev->datalen, &m) < 0) {
    put(ev);
    return;
  }
  char *keep = m.options;
  m.options = (char *)options;
  int len = qmb_meta_t_encode(buf, 0, (int)sizeof buf, &m);
  m.options = keep;
  qmb_meta_t_decode_cleanup(&m);
  if (len < 0) qt_die("encoding a meta_t failed");
  lcm_eventlog_event_t e = *ev;
  e.data = buf;
  e.datalen = len;
  put(&e);
}

static uint64_t g_rng = 0x2545f4914f6cdd1dull;
static double gauss(void) { /* Box-Muller on xorshift64* */
  double u[2];
  for (int i = 0; i < 2; i++) {
    g_rng ^= g_rng >> 12;
    g_rng ^= g_rng << 25;
    g_rng ^= g_rng >> 27;
    u[i] = ((double)((g_rng * 2685821657736338717ull) >> 11) + 0.5) / 9007199254740992.0;
  }
  return sqrt(-2 * log(u[0])) * cos(6.283185307179586 * u[1]);
}

typedef struct opts_ {
  long drop, late, burst_period, burst_len;
  double fsr_offset;
  long seq_max, seq_neg, utime_min, restart;
  const char *meta_options;
} opts;

static void parse(int argc, char **argv, opts *o) {
  static const struct option lo[] = {{"burst", required_argument, 0, 'b'},
                                     {"fsr-offset", required_argument, 0, 'f'},
                                     {"seq-max", required_argument, 0, 'm'},
                                     {"seq-negative", required_argument, 0, 'n'},
                                     {"utime-min", required_argument, 0, 'u'},
                                     {"restart", required_argument, 0, 'r'},
                                     {"seed", required_argument, 0, 's'},
                                     {"meta-options", required_argument, 0, 'o'},
                                     {0, 0, 0, 0}};
  memset(o, 0, sizeof *o);
  o->seq_max = o->seq_neg = o->utime_min = o->restart = -1;
  opterr = 0;
  int c;
  while ((c = getopt_long(argc, argv, ":", lo, NULL)) != -1) {
    switch (c) {
      case 'b': {
        const char *colon = strchr(optarg, ':');
        char head[32];
        if (!colon || (size_t)(colon - optarg) >= sizeof head)
          qt_usage_error("--burst wants PERIOD:LEN: %s", optarg);
        memcpy(head, optarg, (size_t)(colon - optarg));
        head[colon - optarg] = 0;
        o->burst_period = qt_opt_long("--burst PERIOD", head, 1, 1000000);
        o->burst_len = qt_opt_long("--burst LEN", colon + 1, 0, o->burst_period);
        break;
      }
      case 'f': o->fsr_offset = qt_opt_double("--fsr-offset", optarg, 0, 1000); break;
      case 'm': o->seq_max = qt_opt_long("--seq-max", optarg, 0, 100000000); break;
      case 'n': o->seq_neg = qt_opt_long("--seq-negative", optarg, 0, 100000000); break;
      case 'u': o->utime_min = qt_opt_long("--utime-min", optarg, 0, 100000000); break;
      case 'r': o->restart = qt_opt_long("--restart", optarg, 0, 100000000); break;
      case 's':
        g_rng ^= (uint64_t)qt_opt_long("--seed", optarg, 0, 1000000000) * 0x9e3779b97f4a7c15ull;
        break;
      case 'o': o->meta_options = optarg; break;
      default: qt_option_error(c, argv);
    }
  }
  if (argc - optind != 4) qt_usage_error("usage: hil_log_mangle IN OUT DROP LATE [options]");
  o->drop = qt_opt_long("DROP", argv[optind + 2], 0, 1000000);
  o->late = qt_opt_long("LATE", argv[optind + 3], 0, 1000000);
}

/* what was done, for the summary line */
typedef struct counts_ {
  long drop, late, burst, offset, extra;
} counts;

/* whether sample s is kept (not dropped alone or in a burst) and held back
 * to come late; its force readings offset */
static void judge(const opts *o, qmb_sensor_t *s, const double *offset, counts *n, int *keep,
                  int *hold) {
  long q = (long)s->seq;
  *keep = 1;
  *hold = 0;
  if (o->drop > 0 && q % o->drop == o->drop - 1) {
    *keep = 0;
    n->drop++;
  } else if (o->burst_period > 0 && q % o->burst_period >= o->burst_period - o->burst_len) {
    *keep = 0;
    n->burst++;
  }
  if (*keep && o->late > 0 && q > 0 && q % o->late == o->late / 2) *hold = 1;
  if (o->fsr_offset > 0) {
    for (int i = 0; i < s->nfsr && i < MAX_FSR; i++) s->fsr[i] += offset[i];
    n->offset++;
  }
}

/* the corrupt copies of sample s asked for, right before the good one */
static void put_corrupt_copies(const opts *o, const lcm_eventlog_event_t *ev, const qmb_sensor_t *s,
                               counts *n) {
  qmb_sensor_t c = *s;
  if (s->seq == o->seq_max) {
    c.seq = INT64_MAX;
    put_sensor(ev, &c);
    n->extra++;
  }
  c = *s;
  if (s->seq == o->seq_neg) {
    c.seq = -s->seq - 1;
    put_sensor(ev, &c);
    n->extra++;
  }
  c = *s;
  if (s->seq == o->utime_min) {
    c.utime = INT64_MIN;
    put_sensor(ev, &c);
    n->extra++;
  }
}

/* one pass over the input log; 1 if it stopped at --restart's sample (pass 0) */
static int mangle_pass(const opts *o, const char *inpath, int pass, const double *offset,
                       counts *n) {
  lcm_eventlog_t *in = lcm_eventlog_create(inpath, "r");
  if (!in) qt_die("cannot read %s", inpath);
  lcm_eventlog_event_t *ev, *held = NULL;
  int stop = 0;
  while (!stop && (ev = lcm_eventlog_read_next_event(in)) != NULL) {
    int is_sensor = strcmp(ev->channel, "QMB_SENSOR") == 0;
    qmb_sensor_t s;
    int ok = is_sensor && qmb_sensor_t_decode_checked(ev->data, ev->datalen, &s) == 0;
    int keep = 1, hold = 0;
    if (ok) judge(o, &s, offset, n, &keep, &hold);
    if (ok && keep) put_corrupt_copies(o, ev, &s, n);
    if (keep && o->meta_options && strcmp(ev->channel, "QMB_META") == 0) {
      put_meta(ev, o->meta_options);
      keep = 0;
    }
    if (keep) {
      if (ok && o->fsr_offset > 0)
        put_sensor(ev, &s);
      else
        put(ev);
    }
    if (ok && keep) {
      if (held) {
        put(held); /* the held sample again, now older than the one just sent */
        lcm_eventlog_free_event(held);
        held = NULL;
        n->late++;
      }
      if (pass == 0 && s.seq == o->restart) stop = 1;
    }
    if (ok) qmb_sensor_t_decode_cleanup(&s);
    if (hold)
      held = ev;
    else
      lcm_eventlog_free_event(ev);
  }
  if (held) lcm_eventlog_free_event(held);
  lcm_eventlog_destroy(in);
  return stop;
}

int main(int argc, char **argv) {
  qt_set_prog("hil_log_mangle");
  opts o;
  parse(argc, argv, &o);
  const char *inpath = argv[optind], *outpath = argv[optind + 1];
  g_out = lcm_eventlog_create(outpath, "w");
  if (!g_out) qt_die("cannot write %s", outpath);
  double offset[MAX_FSR];
  for (int i = 0; i < MAX_FSR; i++) offset[i] = o.fsr_offset * gauss();
  if (o.fsr_offset > 0) {
    printf("fsr offsets (N):");
    for (int i = 0; i < 8; i++) printf(" %.3f", offset[i]);
    printf(" ...\n");
  }
  counts n = {0, 0, 0, 0, 0};
  int restarted = 0;
  for (int pass = 0; pass < 2; pass++) {
    if (!mangle_pass(&o, inpath, pass, offset, &n)) break;
    restarted = 1;
  }
  lcm_eventlog_destroy(g_out);
  printf("dropped %ld late %ld burst-dropped %ld offset %ld corrupt %ld restarted %d\n", n.drop,
         n.late, n.burst, n.offset, n.extra, restarted);
  return 0;
}
