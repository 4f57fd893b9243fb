/* sim_mujoco_test.h - what the simulator's unit suites that use MuJoCo share
 * (header only: sim_test_util does not link MuJoCo). */
#ifndef QMB_SIM_MUJOCO_TEST_H
#define QMB_SIM_MUJOCO_TEST_H

#include <check.h>

#include <mujoco/mujoco.h>

#include "sim_robot.h"

/* the NAO model the tests are built with (QMB_TEST_NAO_XML); aborts the
 * test if MuJoCo cannot load it */
static inline mjModel *st_load_nao(void) {
  char err[512];
  mjModel *m = mj_loadXML(QMB_TEST_NAO_XML, NULL, err, sizeof err);
  ck_assert_msg(m != NULL, "%s", err);
  return m;
}

/* the NAO model (st_load_nao), its data *d and the robot r on it; aborts
 * the test if the robot does not fit the model */
static inline mjModel *st_load_nao_robot(sim_robot *r, mjData **d) {
  mjModel *m = st_load_nao();
  *d = mj_makeData(m);
  ck_assert_msg(sim_robot_init(r, m) == 0, "%s", r->err);
  return m;
}

static inline void st_warning_fails(const char *msg) { ck_abort_msg("MuJoCo warning: %s", msg); }

/* from here on every MuJoCo warning fails the running test */
static inline void st_fail_on_mujoco_warnings(void) { mju_user_warning = st_warning_fails; }

#endif /* QMB_SIM_MUJOCO_TEST_H */
