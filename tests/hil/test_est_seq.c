/* test_est_seq.c - unit tests of the estimator node's sample checks
 * (tools/hil/est_seq.c): which samples are taken, lost, late or refused, and
 * when a restarted or renumbered source is recognised. */
#include <check.h>
#include <stdint.h>

#include "../check_main.h"
#include "est_seq.h"

#define US 5000 /* 5 ms */

/* feeds samples (seq k, utime k * US) from k0 to k1 - 1, all taken */
static void stream(est_seq *s, int64_t k0, int64_t k1) {
  for (int64_t k = k0; k < k1; k++) {
    ck_assert_int_eq(est_seq_judge(s, k, k * US, 0), EST_TAKE);
    est_seq_take(s, k, k * US);
  }
}

START_TEST(normal_gaps_and_jitter) {
  est_seq s;
  est_seq_init(&s, 0.005);
  stream(&s, 0, 100);
  /* 20 samples lost: a 105 ms burst */
  ck_assert_int_eq(est_seq_judge(&s, 120, 120 * US, 0), EST_TAKE);
  ck_assert_int_eq(est_seq_lost(&s, 120), 20);
  est_seq_take(&s, 120, 120 * US);
  /* a pause of 10 s with the counter running */
  ck_assert_int_eq(est_seq_judge(&s, 2120, 2120 * US, 0), EST_TAKE);
  est_seq_take(&s, 2120, 2120 * US);
  /* uneven time stamps */
  for (int k = 2121; k < 2200; k++) {
    int64_t ut = (int64_t)k * US + ((k % 3) - 1) * 2000;
    ck_assert_int_eq(est_seq_judge(&s, k, ut, 0), EST_TAKE);
    est_seq_take(&s, k, ut);
  }
  /* a time gap of 0.5 s with the next seq (no counter during the gap) */
  ck_assert_int_eq(est_seq_judge(&s, 2200, 2199 * US + 500000, 0), EST_TAKE);
}
END_TEST

START_TEST(out_of_range) {
  est_seq s;
  est_seq_init(&s, 0.005);
  ck_assert_int_eq(est_seq_judge(&s, -1, 0, 0), EST_OUT_OF_RANGE); /* before the start, too */
  stream(&s, 0, 50);
  ck_assert_int_eq(est_seq_judge(&s, INT64_MAX, 50 * US, 0), EST_OUT_OF_RANGE);
  ck_assert_int_eq(est_seq_judge(&s, INT64_MIN, 50 * US, 0), EST_OUT_OF_RANGE);
  ck_assert_int_eq(est_seq_judge(&s, 50, INT64_MIN, 0), EST_OUT_OF_RANGE);
  ck_assert_int_eq(est_seq_judge(&s, 50, INT64_MAX, 0), EST_OUT_OF_RANGE);
  ck_assert_int_eq(est_seq_judge(&s, EST_SEQ_MAX + 1, 50 * US, 0), EST_OUT_OF_RANGE);
  ck_assert_int_eq(est_seq_judge(&s, 50, -1, 0), EST_OUT_OF_RANGE);
  /* none of them moved the stream */
  stream(&s, 50, 100);
}
END_TEST

START_TEST(late_and_inconsistent) {
  est_seq s;
  est_seq_init(&s, 0.005);
  stream(&s, 0, 100);
  ck_assert_int_eq(est_seq_judge(&s, 99, 99 * US, 0), EST_LATE); /* duplicate */
  ck_assert_int_eq(est_seq_judge(&s, 60, 60 * US, 0), EST_LATE);
  /* seq far ahead of the time; time far ahead of the seq; time standing still */
  ck_assert_int_eq(est_seq_judge(&s, 1000000000, 100 * US, 0), EST_INCONSISTENT);
  ck_assert_int_eq(est_seq_judge(&s, 100, 100 * US + 3600000000LL, 0), EST_INCONSISTENT);
  ck_assert_int_eq(est_seq_judge(&s, 100, 99 * US, 0), EST_INCONSISTENT);
  stream(&s, 100, 200);
  /* isolated late samples never add up to a restart */
  for (int k = 0; k < 3 * EST_SEQ_CONFIRM; k++) {
    ck_assert_int_eq(est_seq_judge(&s, 150 - 3 * k, (150 - 3 * k) * US, 0), EST_LATE);
    stream(&s, 200 + k, 201 + k);
  }
}
END_TEST

START_TEST(restart_without_hint) {
  est_seq s;
  est_seq_init(&s, 0.005);
  stream(&s, 0, 1000);
  /* the source starts again at 0: confirmed by EST_SEQ_CONFIRM samples in a row */
  for (int k = 0; k < EST_SEQ_CONFIRM - 1; k++)
    ck_assert_int_eq(est_seq_judge(&s, k, (int64_t)k * US, 0), EST_LATE);
  ck_assert_int_eq(est_seq_judge(&s, EST_SEQ_CONFIRM - 1, (EST_SEQ_CONFIRM - 1) * US, 0),
                   EST_RESTART);
}
END_TEST

START_TEST(restart_with_hint) {
  est_seq s;
  est_seq_init(&s, 0.005);
  stream(&s, 0, 1000);
  ck_assert_int_eq(est_seq_judge(&s, 0, 0, 1), EST_RESTART);
  /* the hint alone does nothing to a sample ahead */
  est_seq_init(&s, 0.005);
  stream(&s, 0, 1000);
  ck_assert_int_eq(est_seq_judge(&s, 1000, 1000 * US, 1), EST_TAKE);
}
END_TEST

START_TEST(renumbered_source) {
  est_seq s;
  est_seq_init(&s, 0.005);
  stream(&s, 0, 100);
  /* the counter jumps by 10^9, the clock runs on: a resync, not a restart */
  int64_t base = 1000000000;
  for (int k = 0; k < EST_SEQ_CONFIRM - 1; k++)
    ck_assert_int_eq(est_seq_judge(&s, base + k, (100 + k) * US, 0), EST_INCONSISTENT);
  ck_assert_int_eq(est_seq_judge(&s, base + EST_SEQ_CONFIRM - 1, (99 + EST_SEQ_CONFIRM) * US, 0),
                   EST_RESYNC);
}
END_TEST

int main(void) {
  const check_test tests[] = {{normal_gaps_and_jitter, 1}, {out_of_range, 1},
                              {late_and_inconsistent, 1},  {restart_without_hint, 1},
                              {restart_with_hint, 1},      {renumbered_source, 1}};
  return CHECK_RUN_TABLE("est_seq", "est_seq", 0, tests);
}
