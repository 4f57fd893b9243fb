/* hil_log_mangle.c - makes a simulator log lossy for the estimator-node test:
 * drops every DROP-th QMB_SENSOR sample (seq % DROP == DROP - 1) and delivers
 * every LATE-th sample (seq % LATE == LATE / 2) again after the next one
 * (a late duplicate). Other events pass unchanged.
 *
 *   hil_log_mangle IN OUT DROP LATE
 *
 * Prints "dropped N late M" for the test to compare with the node's counters. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <lcm/eventlog.h>

#include "qmb_sensor_t.h"

static void put(lcm_eventlog_t *out, lcm_eventlog_event_t *ev) {
  if (lcm_eventlog_write_event(out, ev) != 0) {
    fprintf(stderr, "hil_log_mangle: write failed\n");
    exit(1);
  }
}

int main(int argc, char **argv) {
  if (argc != 5) {
    fprintf(stderr, "usage: hil_log_mangle IN OUT DROP LATE\n");
    return 2;
  }
  lcm_eventlog_t *in = lcm_eventlog_create(argv[1], "r");
  lcm_eventlog_t *out = lcm_eventlog_create(argv[2], "w");
  if (!in || !out) {
    fprintf(stderr, "hil_log_mangle: cannot open the logs\n");
    return 1;
  }
  long drop = atol(argv[3]), late = atol(argv[4]);
  long ndrop = 0, nlate = 0;
  lcm_eventlog_event_t *ev, *held = NULL;
  while ((ev = lcm_eventlog_read_next_event(in)) != NULL) {
    int keep = 1, hold = 0;
    if (strcmp(ev->channel, "QMB_SENSOR") == 0) {
      qmb_sensor_t s;
      if (qmb_sensor_t_decode(ev->data, 0, ev->datalen, &s) >= 0) {
        if (drop > 0 && s.seq % drop == drop - 1) keep = 0;
        if (keep && late > 0 && s.seq > 0 && s.seq % late == late / 2) hold = 1;
        qmb_sensor_t_decode_cleanup(&s);
      }
    }
    if (!keep) {
      ndrop++;
      lcm_eventlog_free_event(ev);
      continue;
    }
    put(out, ev);
    if (strcmp(ev->channel, "QMB_SENSOR") == 0 && held) {
      /* the held sample again, now older than the one just sent */
      put(out, held);
      lcm_eventlog_free_event(held);
      held = NULL;
      nlate++;
    }
    if (hold)
      held = ev;
    else
      lcm_eventlog_free_event(ev);
  }
  if (held) lcm_eventlog_free_event(held);
  lcm_eventlog_destroy(in);
  lcm_eventlog_destroy(out);
  printf("dropped %ld late %ld\n", ndrop, nlate);
  return 0;
}
