/* hil_hostile_log.c - adds hostile LCM messages to a simulator log, for the
 * test of every decoder against them: negative and huge array and string
 * lengths (the sizes whose byte counts overflow an int among them), strings
 * without their NUL, truncated messages, messages with trailing bytes, an
 * oversized payload, the wrong fingerprint, and seeded random payloads with
 * the right fingerprint. Every added payload is invalid by construction (a
 * random payload gets a length field that cannot fit its buffer), so a reader
 * must drop exactly the number printed. The events pass unchanged otherwise.
 *
 *   hil_hostile_log IN OUT [SEED]
 *
 * A bad meta_t goes before the first good one (the reader must start from the
 * next good one); the rest follows the 50th QMB_SENSOR sample. Prints
 * "hostile N sensor A truth B meta C". */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <lcm/eventlog.h>

#include "qmb_meta_t.h"
#include "qmb_sensor_t.h"
#include "qmb_truth_t.h"
#include "qmb_tool.h"

#define BUF (1 << 16)
#define NRANDOM 100 /* random payloads per message type and kind */

static lcm_eventlog_t *g_out;
static int64_t g_eventnum, g_ts;
static long g_n_sensor, g_n_truth, g_n_meta;
static uint64_t g_rng = 0x9e3779b97f4a7c15ull;

static uint64_t rnd(void) { /* xorshift64* */
  g_rng ^= g_rng >> 12;
  g_rng ^= g_rng << 25;
  g_rng ^= g_rng >> 27;
  return g_rng * 2685821657736338717ull;
}

static void put_event(lcm_eventlog_event_t *ev) {
  ev->eventnum = g_eventnum++;
  if (lcm_eventlog_write_event(g_out, ev) != 0) qt_die("write failed");
}

/* one hostile payload on a channel, counted */
static void hostile(const char *ch, const void *data, int len) {
  lcm_eventlog_event_t ev;
  memset(&ev, 0, sizeof ev);
  ev.timestamp = g_ts;
  ev.channellen = (int32_t)strlen(ch);
  ev.channel = (char *)ch;
  ev.datalen = len;
  ev.data = (void *)data;
  put_event(&ev);
  if (strcmp(ch, "QMB_SENSOR") == 0)
    g_n_sensor++;
  else if (strcmp(ch, "QMB_TRUTH") == 0)
    g_n_truth++;
  else
    g_n_meta++;
}

static void put_i32(uint8_t *b, int off, int32_t v) {
  uint32_t u = (uint32_t)v;
  b[off] = (uint8_t)(u >> 24);
  b[off + 1] = (uint8_t)(u >> 16);
  b[off + 2] = (uint8_t)(u >> 8);
  b[off + 3] = (uint8_t)u;
}

/* a copy of a valid message with the 32-bit field at off replaced */
static void with_i32(const char *ch, const uint8_t *msg, int len, int off, int32_t v) {
  static uint8_t b[BUF];
  memcpy(b, msg, (size_t)len);
  put_i32(b, off, v);
  hostile(ch, b, len);
}

/* copies of msg with the 32-bit field at off replaced by each value of the
 * array v */
#define WITH_EACH_I32(ch, msg, len, off, v) \
  for (size_t i_ = 0; i_ < sizeof v / sizeof v[0]; i_++) with_i32(ch, msg, len, off, v[i_])

/* the message's last array: its count (at 4 + elem x count bytes from the end)
 * replaced by neg, INT32_MAX, big and count + 1 */
static void bad_last_count(const char *ch, const uint8_t *msg, int len, int32_t count, int elem,
                           int32_t neg, int32_t big) {
  const int32_t v[] = {neg, INT32_MAX, big, count + 1};
  WITH_EACH_I32(ch, msg, len, len - 4 - elem * count, v);
}

/* the valid message cut short, and with bytes after its end */
static void cut_and_pad(const char *ch, const uint8_t *msg, int len) {
  const int cuts[] = {0, 1, 7, 8, 9, 12, len / 3, len / 2, len - 9, len - 1};
  for (size_t i = 0; i < sizeof cuts / sizeof cuts[0]; i++)
    if (cuts[i] >= 0 && cuts[i] < len) hostile(ch, msg, cuts[i]);
  static uint8_t b[BUF];
  memcpy(b, msg, (size_t)len);
  memset(b + len, 0x5a, 16);
  hostile(ch, b, len + 16);
}

/* random payloads with the right fingerprint: NRANDOM shorter than the
 * smallest valid message (min_len), NRANDOM longer ones whose length field at
 * len_off (a count of elements of at least elem bytes) cannot fit */
static void random_payloads(const char *ch, const uint8_t *msg, int min_len, int len_off,
                            int elem) {
  static uint8_t b[BUF];
  for (int k = 0; k < 2 * NRANDOM; k++) {
    int n;
    if (k < NRANDOM) {
      n = 9 + (int)(rnd() % (uint64_t)(min_len - 9));
    } else {
      n = len_off + 4 + (int)(rnd() % 4000u);
    }
    for (int i = 8; i < n; i++) b[i] = (uint8_t)rnd();
    memcpy(b, msg, 8); /* the fingerprint */
    if (k >= NRANDOM) {
      int32_t room = (int32_t)(n - len_off - 4);
      int32_t v = (rnd() & 1) ? -(int32_t)(1 + rnd() % 0x7ffffffful)
                              : room / elem + 1 + (int32_t)(rnd() % 0x3fffffffu);
      put_i32(b, len_off, v);
    }
    hostile(ch, b, n);
  }
}

static void sensor_set(const uint8_t *s, int len) {
  const char *ch = "QMB_SENSOR";
  /* hash utime seq dt acc_valid acc[3] gyro_valid[3] gyro[3] -> nenc */
  const int nenc_off = 8 + 8 + 8 + 8 + 1 + 24 + 3 + 24;
  const int32_t bad[] = {-1, INT32_MIN, INT32_MAX, 0x20000000, 0x10000000, 0x00ffffff};
  WITH_EACH_I32(ch, s, len, nenc_off, bad);
  /* nfsr is the last count: 8 bytes per FSR after it */
  int32_t nfsr = 0;
  qmb_sensor_t m;
  if (qmb_sensor_t_decode(s, 0, len, &m) >= 0) {
    nfsr = m.nfsr;
    qmb_sensor_t_decode_cleanup(&m);
  }
  bad_last_count(ch, s, len, nfsr, 8, -5, 0x10000000);
  cut_and_pad(ch, s, len);
  random_payloads(ch, s, nenc_off + 8, nenc_off, 9);
}

static void truth_set(const uint8_t *t, int len) {
  const char *ch = "QMB_TRUTH";
  const int nbody_off = 8 + 8 + 8;
  const int32_t bad[] = {-1, INT32_MIN, INT32_MAX, 0x10000000, 0x08000000, 0x01000000};
  WITH_EACH_I32(ch, t, len, nbody_off, bad);
  /* ncontact is the last count: 9 bytes per contact after it */
  int32_t nc = 0;
  qmb_truth_t m;
  if (qmb_truth_t_decode(t, 0, len, &m) >= 0) {
    nc = m.ncontact;
    qmb_truth_t_decode_cleanup(&m);
  }
  bad_last_count(ch, t, len, nc, 9, -3, 0x40000000);
  cut_and_pad(ch, t, len);
  /* the smallest truth_t: no bodies, no contacts */
  random_payloads(ch, t, nbody_off + 4 + 48 + 4, nbody_off, 16 * 8);
}

static void meta_set(const uint8_t *mt, int len) {
  const char *ch = "QMB_META";
  const int model_off = 8 + 8; /* hash utime -> length of the model string */
  const int32_t bad[] = {-1, INT32_MIN, INT32_MAX, 0, 0x7ffffff0};
  WITH_EACH_I32(ch, mt, len, model_off, bad);
  /* the model string without its NUL */
  static uint8_t b[BUF];
  memcpy(b, mt, (size_t)len);
  uint32_t slen = ((uint32_t)b[model_off] << 24) | ((uint32_t)b[model_off + 1] << 16) |
                  ((uint32_t)b[model_off + 2] << 8) | b[model_off + 3];
  if (slen >= 1 && slen < (uint32_t)len) {
    b[model_off + 4 + slen - 1] = 'x';
    hostile(ch, b, len);
  }
  /* the count of encoder names, found by decoding */
  qmb_meta_t m;
  if (qmb_meta_t_decode(mt, 0, len, &m) >= 0) {
    int off =
        model_off + 4 + (int)strlen(m.model) + 1 + 4 + (int)strlen(m.scenario) + 1 + 8 + 8 + 8;
    const int32_t badn[] = {-1, INT32_MAX, 0x40000000, 0x20000000, m.nenc + 100};
    WITH_EACH_I32(ch, mt, len, off, badn);
    qmb_meta_t_decode_cleanup(&m);
  }
  cut_and_pad(ch, mt, len);
  /* the smallest meta_t: empty strings, no names */
  random_payloads(ch, mt, 8 + 8 + 5 + 5 + 24 + 12 + 5, model_off, 1);
  /* a payload of 2 MB with the fingerprint */
  size_t big = 2u << 20;
  uint8_t *p = qt_calloc(big, 1);
  memcpy(p, mt, 8);
  hostile(ch, p, (int)big);
  free(p);
  /* another type's payload (wrong fingerprint) */
  hostile(ch, b + 8, len - 8);
}

int main(int argc, char **argv) {
  qt_set_prog("hil_hostile_log");
  if (argc != 3 && argc != 4) qt_usage_error("usage: hil_hostile_log IN OUT [SEED]");
  if (argc == 4)
    g_rng ^= (uint64_t)qt_opt_i64("SEED", argv[3], 0, INT64_MAX) * 0xbf58476d1ce4e5b9ull;
  lcm_eventlog_t *in = lcm_eventlog_create(argv[1], "r");
  g_out = lcm_eventlog_create(argv[2], "w");
  if (!in || !g_out) qt_die("cannot open the logs");
  static uint8_t sensor[BUF], truth[BUF], meta[BUF];
  int slen = 0, tlen = 0, mlen = 0, nsensor = 0, done = 0, first_meta = 1;
  lcm_eventlog_event_t *ev;
  while ((ev = lcm_eventlog_read_next_event(in)) != NULL) {
    g_ts = ev->timestamp;
    int sz = ev->datalen < BUF ? ev->datalen : 0;
    if (strcmp(ev->channel, "QMB_META") == 0 && first_meta && sz > 24) {
      /* a bad first meta_t: negative length of the model string */
      static uint8_t b[BUF];
      memcpy(b, ev->data, (size_t)sz);
      put_i32(b, 16, -1);
      hostile("QMB_META", b, sz);
      first_meta = 0;
    }
    if (strcmp(ev->channel, "QMB_META") == 0 && sz) memcpy(meta, ev->data, (size_t)(mlen = sz));
    if (strcmp(ev->channel, "QMB_TRUTH") == 0 && sz) memcpy(truth, ev->data, (size_t)(tlen = sz));
    int is_sensor = strcmp(ev->channel, "QMB_SENSOR") == 0;
    if (is_sensor && sz) memcpy(sensor, ev->data, (size_t)(slen = sz));
    put_event(ev);
    lcm_eventlog_free_event(ev);
    if (is_sensor && ++nsensor == 50 && !done) {
      if (!slen || !tlen || !mlen) qt_die("no sensor, truth and meta before sample 50");
      sensor_set(sensor, slen);
      truth_set(truth, tlen);
      meta_set(meta, mlen);
      done = 1;
    }
  }
  lcm_eventlog_destroy(in);
  lcm_eventlog_destroy(g_out);
  if (!done) qt_die("fewer than 50 samples in %s", argv[1]);
  printf("hostile %ld sensor %ld truth %ld meta %ld\n", g_n_sensor + g_n_truth + g_n_meta,
         g_n_sensor, g_n_truth, g_n_meta);
  return 0;
}
