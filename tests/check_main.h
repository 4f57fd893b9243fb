/* check_main.h - how every Check suite of the tests runs (header only, test
 * code): a suite from a table of its tests, all tests with Check's normal
 * output; the process exit status is 0 when every test passed, 1 otherwise. */
#ifndef QMB_CHECK_MAIN_H
#define QMB_CHECK_MAIN_H

#include <check.h>
#include <stdlib.h>

/* run suite s (the runner frees it); the exit status */
static inline int check_run(Suite *s) {
  SRunner *sr = srunner_create(s);
  srunner_run_all(sr, CK_NORMAL);
  int nf = srunner_ntests_failed(sr);
  srunner_free(sr);
  return nf == 0 ? EXIT_SUCCESS : EXIT_FAILURE;
}

/* one entry of a suite's table: a test (START_TEST's name) run for
 * _i = 0 .. runs - 1 (1: once, as tcase_add_test does) */
typedef struct check_test {
  const TTest *test;
  int runs;
} check_test;

/* the suite name of one test case tcase with the n tests of t, a test's
 * timeout s seconds (0: Check's default) */
static inline Suite *check_suite(const char *name, const char *tcase, double timeout,
                                 const check_test *t, int n) {
  Suite *s = suite_create(name);
  TCase *tc = tcase_create(tcase);
  if (timeout > 0) tcase_set_timeout(tc, timeout);
  for (int i = 0; i < n; i++) tcase_add_loop_test(tc, t[i].test, 0, t[i].runs);
  suite_add_tcase(s, tc);
  return s;
}

/* run the suite of the table t (an array of check_test): the exit status */
#define CHECK_RUN_TABLE(name, tcase, timeout, t) \
  check_run(check_suite(name, tcase, timeout, t, (int)(sizeof t / sizeof t[0])))

#endif /* QMB_CHECK_MAIN_H */
