/* check_main.h - how every Check suite of the tests runs (header only, test
 * code): all tests with Check's normal output; the process exit status is 0
 * when every test passed, 1 otherwise. */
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

/* main() of a test program whose suite fn() builds */
#define CHECK_MAIN(fn) \
  int main(void) { return check_run(fn()); }

#endif /* QMB_CHECK_MAIN_H */
