/* make_seeds.c - writes the seed corpora of the harnesses (tests/fuzz/corpus/):
 *
 *   fuzz_make_seeds tests/fuzz/corpus
 *
 * step/reset/model: byte strings in the layout of the harnesses' readers
 * (fuzz_util.c); lcm: one valid message of every type, encoded by the
 * lcm-gen code, at the sizes the tools send (the NAO: 21 encoders, 8 force
 * sensors, 7 bodies, 2 contacts) and with empty arrays. Deterministic: the
 * same files every run. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "qmb_lcm_check.h"

static const char *out;

static void put(const char *dir, const char *name, const void *p, size_t n) {
  char path[1024];
  snprintf(path, sizeof path, "%s/%s/%s", out, dir, name);
  FILE *f = fopen(path, "wb");
  if (!f || fwrite(p, 1, n, f) != n || fclose(f) != 0) {
    perror(path);
    exit(1);
  }
}

/* --- the library harnesses: bytes -------------------------------------- */
static unsigned char b[4096];

static void lib_seeds(void) {
  /* step: 48 nominal steps (zero bytes); one fully fuzzed step with values
   * near nominal (every group; a real's byte k < 96 is nominal + k/96 of its
   * scale, 96..191 below nominal), repeated 8 times; a gap (57 ms) and a
   * step with NaN readings */
  memset(b, 0, 48);
  put("step", "nominal", b, 48);
  size_t n = 0;
  b[n++] = 8 | 7; /* fuzzed, repeat 8 */
  b[n++] = 0xff;  /* every group */
  for (int i = 0; i < 400; i++) b[n++] = (unsigned char)(i * 7 % 24);
  put("step", "all_groups", b, n);
  n = 0;
  b[n++] = 8 | 16 | 3; /* fuzzed, 4 times, then 4 nominal steps */
  b[n++] = 1;          /* dt only */
  b[n++] = 1;          /* gaps */
  b[n++] = 5;          /* 0.005 + 5/96 s */
  b[n++] = 8;
  b[n++] = 2 | 32;                              /* accelerometer and force sensors */
  for (int i = 0; i < 2 * 4; i++) b[n++] = 194; /* NaN */
  for (int i = 0; i < 16; i++) b[n++] = (unsigned char)(i & 1 ? 194 : 0);
  put("step", "gap_nan", b, n);

  /* reset: a reset at the nominal pose with encoders, a set_body with a
   * diagonal covariance, steps */
  n = 0;
  b[n++] = 0;
  for (int i = 0; i < 7; i++) b[n++] = (unsigned char)(3 * i);
  b[n++] = 1;
  for (int i = 0; i < 32; i++) b[n++] = (unsigned char)(i * 5 % 30);
  b[n++] = 1;
  b[n++] = 2; /* body 2 */
  for (int i = 0; i < 13; i++) b[n++] = (unsigned char)(i * 11 % 20);
  b[n++] = 1; /* with a covariance: diagonal */
  b[n++] = 0;
  for (int i = 0; i < 12; i++) b[n++] = (unsigned char)(i * 13 % 50);
  b[n++] = 3 | 0x40;
  put("reset", "reset_set_body", b, n);
  n = 0;
  b[n++] = 1; /* set_body, B B^T covariance */
  b[n++] = 0;
  for (int i = 0; i < 13; i++) b[n++] = (unsigned char)(100 + i);
  b[n++] = 1;
  b[n++] = 1;
  for (int i = 0; i < 1 + 144; i++) b[n++] = (unsigned char)(i * 37 % 191);
  put("reset", "set_body_spd", b, n);

  /* model: no mutation and 24 nominal steps; one mutation of each kind */
  memset(b, 0, 32);
  put("model", "unmutated", b, 32);
  const unsigned char one[] = {1, 0, 10, 1, 150, 0, 0, 0, 0};
  put("model", "one_real", one, sizeof one);
  const unsigned char two[] = {2, 0, 2, 0, 1, 0, 40, 2, 0, 0};
  put("model", "two_ints", two, sizeof two);
}

/* --- LCM: one message of each type -------------------------------------- */
#define ENCODE(T, msg, name)                                 \
  do {                                                       \
    int sz = T##_encoded_size(&msg);                         \
    void *buf = malloc((size_t)sz);                          \
    if (!buf || T##_encode(buf, 0, sz, &msg) != sz) exit(1); \
    put("lcm", name, buf, (size_t)sz);                       \
    free(buf);                                               \
  } while (0)

static double rows[12][12];
static double *rowp[5][12];
static char *names[21] = {"a", "b", "c", "d", "e", "f", "g", "h", "i", "j", "k",
                          "l", "m", "n", "o", "p", "q", "r", "s", "t", "u"};

static void lcm_seeds(void) {
  double enc[21] = {0}, fsr[8] = {6.4, 6.4, 6.4, 6.4, 6.4, 6.4, 6.4, 6.4};
  int8_t enc_valid[21], contact[2] = {1, 1};
  memset(enc_valid, 1, sizeof enc_valid);
  for (int k = 0; k < 5; k++) {
    for (int i = 0; i < 12; i++) rowp[k][i] = rows[i];
  }

  qmb_sensor_t s = {.utime = 5000,
                    .seq = 1,
                    .dt = 0.005,
                    .acc_valid = 1,
                    .acc = {0, 0, 9.81},
                    .gyro_valid = {1, 1},
                    .nenc = 21,
                    .enc = enc,
                    .enc_valid = enc_valid,
                    .nfsr = 8,
                    .fsr = fsr};
  ENCODE(qmb_sensor_t, s, "sensor_nao");
  s.nenc = s.nfsr = 0;
  ENCODE(qmb_sensor_t, s, "sensor_empty");

  qmb_truth_t t = {.utime = 5000,
                   .seq = 1,
                   .nbody = 7,
                   .pos = rowp[0],
                   .quat = rowp[1],
                   .vel = rowp[2],
                   .angvel = rowp[3],
                   .frame_pos = rowp[4],
                   .ncontact = 2,
                   .contact = contact,
                   .contact_force = fsr};
  ENCODE(qmb_truth_t, t, "truth_nao");
  t.nbody = t.ncontact = 0;
  ENCODE(qmb_truth_t, t, "truth_empty");

  qmb_meta_t m = {.utime = 0,
                  .model = "nao.xml",
                  .scenario = "walk",
                  .seed = 1,
                  .dt = 0.005,
                  .duration = 20,
                  .nenc = 21,
                  .enc_name = names,
                  .nfsr = 8,
                  .fsr_name = names,
                  .nbody = 7,
                  .body_name = names,
                  .options = "noise=1"};
  ENCODE(qmb_meta_t, m, "meta_nao");
  m.nenc = m.nfsr = m.nbody = 0;
  m.options = "";
  ENCODE(qmb_meta_t, m, "meta_empty");

  qmb_estimate_t e = {.utime = 5000,
                      .seq = 1,
                      .filter = "qmb",
                      .nbody = 7,
                      .body_name = names,
                      .pos = rowp[0],
                      .quat = rowp[1],
                      .vel = rowp[2],
                      .angvel = rowp[3],
                      .cov_diag = rowp[4],
                      .has_cov = 1,
                      .ncontact = 2,
                      .contact = contact};
  ENCODE(qmb_estimate_t, e, "estimate_nao");
  e.nbody = e.ncontact = 0;
  ENCODE(qmb_estimate_t, e, "estimate_empty");
}

int main(int argc, char **argv) {
  if (argc != 2) {
    fprintf(stderr, "usage: %s CORPUS_DIR (with step/ reset/ model/ lcm/ in it)\n", argv[0]);
    return 2;
  }
  out = argv[1];
  lib_seeds();
  lcm_seeds();
  return 0;
}
