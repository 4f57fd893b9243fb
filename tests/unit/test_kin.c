/* test_kin.c - forward kinematics (hinge offsets included) against an
 * independent construction, the whole-body centre of mass and its velocity,
 * and the public entry points' checks. */
#include "test_util.h"

static qmb_data d;

/* a planar two-link arm on a root: hinges about y; link lengths l1, l2,
 * the second joint with an offset between its two hinges (y then x) */
static void arm(qmb_model *m) {
  rng_t r = {3};
  tm_model(m, "arm", 3, 2, &r);
  for (int j = 0; j < 2; j++) {
    qmb_joint *jt = &m->joint[j];
    jt->parent = j;
    jt->child = j + 1;
    jt->quat_parent[0] = jt->quat_child[0] = 1;
    jt->hinge[0].axis[1] = 1;
    jt->hinge[0].encoder = j;
    jt->hinge[0].scale = 1;
  }
  m->joint[0].nhinge = 1;
  m->joint[0].pos_parent[2] = (qmb_real)-0.1; /* shoulder 10 cm below the root origin */
  m->joint[1].pos_parent[2] = (qmb_real)-0.3; /* elbow at the end of link 1 (l1 = 0.3) */
  m->joint[1].nhinge = 2;
  m->joint[1].hinge[1].axis[0] = 1;
  m->joint[1].hinge[1].encoder = 2;
  m->joint[1].hinge[1].pos[2] = (qmb_real)-0.05; /* 5 cm between the elbow's hinges */
  m->nenc = 3;
}

/* kinematic link 0 of m on body, no parent link: its origin z below the
 * body's, a hinge about y turned by encoder 0, mass mass */
static qmb_kin *y_link(qmb_model *m, int body, qmb_real z, qmb_real mass) {
  qmb_kin *k = &m->kin[0];
  k->body = body;
  k->parent = -1;
  k->quat[0] = 1;
  k->pos[2] = z;
  k->hinge.axis[1] = 1;
  k->hinge.encoder = 0;
  k->mass = mass;
  return k;
}

START_TEST(test_fk_analytic) {
  qmb_model m;
  arm(&m);
  ck_assert_int_eq(qmb_model_check(&m), QMB_OK);
  const double a = 0.4, b = -0.7, c = 0.3;
  const qmb_real enc[3] = {(qmb_real)a, (qmb_real)b, (qmb_real)c};
  const qmb_real p0[3] = {1, 2, 3}, q0[4] = {1, 0, 0, 0};
  qmb_real pos[QMB_MAX_BODIES][3], quat[QMB_MAX_BODIES][4];
  ck_assert_int_eq(qmb_forward_kinematics(&m, p0, q0, enc, pos, quat), QMB_OK);
  /* link 1 turned by a about y: its origin at the shoulder */
  ck_assert(fabs(pos[1][0] - 1) < TOL(1e-12, 1e-5) && fabs(pos[1][2] - 2.9) < TOL(1e-12, 1e-5));
  ck_assert(fabs(quat[1][0] - cos(a / 2)) < TOL(1e-12, 1e-5) &&
            fabs(quat[1][2] - sin(a / 2)) < TOL(1e-12, 1e-5));
  /* the elbow: 0.3 down link 1 (x = -0.3 sin a, z = -0.3 cos a), then the
   * offset of 5 cm after turning by a + b about y */
  const double ex = 1 - 0.3 * sin(a), ez = 2.9 - 0.3 * cos(a);
  const double ox = -0.05 * sin(a + b), oz = -0.05 * cos(a + b);
  ck_assert_msg(fabs(pos[2][0] - (ex + ox)) < TOL(1e-12, 1e-5), "x %g vs %g", pos[2][0], ex + ox);
  ck_assert(fabs(pos[2][1] - 2) < TOL(1e-12, 1e-5));
  ck_assert_msg(fabs(pos[2][2] - (ez + oz)) < TOL(1e-12, 1e-5), "z %g vs %g", pos[2][2], ez + oz);
  /* orientation: y(a) y(b) x(c) */
  qmb_real qy[4], qx[4], qe[4];
  const qmb_real ey[3] = {0, 1, 0}, exa[3] = {1, 0, 0};
  qmb_quat_axis_angle(qy, ey, (qmb_real)(a + b));
  qmb_quat_axis_angle(qx, exa, (qmb_real)c);
  qmb_quat_mul(qe, qy, qx);
  for (int i = 0; i < 4; i++) ck_assert(fabs(quat[2][i] - qe[i]) < TOL(1e-12, 1e-5));
}
END_TEST

/* the kinematic CoM is the mass-weighted body and link CoMs */
START_TEST(test_kinematic_com) {
  qmb_model m;
  arm(&m);
  m.nkin = 2;
  qmb_kin *k = y_link(&m, 2, (qmb_real)-0.2, (qmb_real)0.7);
  k->ipos[0] = (qmb_real)0.05;
  m.kin[1] = m.kin[0];
  m.kin[1].parent = 0;
  m.kin[1].hinge.axis[1] = 0;
  m.kin[1].hinge.encoder = -1; /* fixed */
  m.kin[1].mass = (qmb_real)0.2;
  ck_assert_int_eq(qmb_model_check(&m), QMB_OK);
  const qmb_real enc[3] = {0.3f, -0.2f, 0.1f}, p0[3] = {0, 0, 1}, q0[4] = {1, 0, 0, 0};
  qmb_real pos[QMB_MAX_BODIES][3], quat[QMB_MAX_BODIES][4], com[3];
  ck_assert_int_eq(qmb_forward_kinematics(&m, p0, q0, enc, pos, quat), QMB_OK);
  ck_assert_int_eq(qmb_kinematic_com(&m, p0, q0, enc, com), QMB_OK);
  double c[3] = {0}, mass = 0;
  for (int b = 0; b < 3; b++) {
    qmb_real t[3];
    qmb_quat_rotate(t, quat[b], m.body[b].ipos);
    for (int i = 0; i < 3; i++) c[i] += m.body[b].mass * (pos[b][i] + t[i]);
    mass += m.body[b].mass;
  }
  /* link 0: host frame * T(pos) * R_y(enc0); link 1 the same frame (fixed) */
  qmb_real ql[4], t[3], o[3];
  const qmb_real ey[3] = {0, 1, 0};
  qmb_quat_axis_angle(ql, ey, enc[0]);
  qmb_quat_mul(ql, quat[2], ql);
  qmb_quat_rotate(o, quat[2], m.kin[0].pos);
  qmb_quat_rotate(t, ql, m.kin[0].ipos);
  qmb_real o1[3];
  qmb_quat_rotate(o1, ql, m.kin[1].pos);
  for (int i = 0; i < 3; i++) {
    c[i] += 0.7 * (pos[2][i] + o[i] + t[i]);
    c[i] += 0.2 * (pos[2][i] + o[i] + o1[i] + t[i]);
  }
  mass += 0.9;
  for (int i = 0; i < 3; i++) ck_assert_msg(fabs(com[i] - c[i] / mass) < TOL(1e-12, 1e-5), "%d", i);
}
END_TEST

/* the filter's CoM velocity includes the links' own motion: moving a link
 * through its encoder at a known rate, com_vel is the derivative of the
 * kinematic CoM */
START_TEST(test_com_velocity_includes_links) {
  qmb_model m;
  arm(&m);
  m.nbody = 1;
  m.njoint = 0;
  m.nkin = 1;
  qmb_kin *k = y_link(&m, 0, (qmb_real)-0.1, 2);
  k->ipos[2] = (qmb_real)-0.2;
  m.opt.project_pos = m.opt.project_vel = 0;
  m.body[0].acc_std = 0;
  ck_assert_int_eq(qmb_model_check(&m), QMB_OK);
  const qmb_real p0[3] = {0, 0, 1}, q0[4] = {1, 0, 0, 0};
  qmb_real enc[3] = {0, 0, 0};
  ck_assert_int_eq(qmb_reset(&m, &d, p0, q0, enc), QMB_OK);
  const double rate = 1.5, dt = 0.005;
  qmb_real c0[3], c1[3], pr[3];
  qmb_real t[3];
  qmb_quat_rotate(t, d.x[0].q, m.body[0].ipos);
  for (int i = 0; i < 3; i++) pr[i] = d.x[0].p[i] - t[i];
  ck_assert_int_eq(qmb_kinematic_com(&m, pr, d.x[0].q, enc, c0), QMB_OK);
  qmb_input in;
  qmb_input_clear(&in, (qmb_real)dt);
  in.enc_n = 3;
  enc[0] = (qmb_real)(rate * dt);
  for (int i = 0; i < 3; i++) {
    in.enc[i] = enc[i];
    in.enc_valid[i] = 1;
  }
  ck_assert_int_ge(qmb_step(&m, &d, &in), 0);
  qmb_quat_rotate(t, d.x[0].q, m.body[0].ipos);
  for (int i = 0; i < 3; i++) pr[i] = d.x[0].p[i] - t[i];
  ck_assert_int_eq(qmb_kinematic_com(&m, pr, d.x[0].q, enc, c1), QMB_OK);
  for (int i = 0; i < 3; i++) {
    double ref = (c1[i] - c0[i]) / dt;
    ck_assert_msg(fabs(d.com_vel[i] - ref) < TOL(1e-6, 1e-3), "com_vel %d %g vs %g", i,
                  d.com_vel[i], ref);
  }
  ck_assert(fabs(d.com_vel[0]) > 0.1); /* the link's motion is there */
}
END_TEST

/* the public kinematics check what they index (no crash, no stack read) */
START_TEST(test_public_entry_checks) {
  qmb_model m;
  arm(&m);
  const qmb_real enc[3] = {0, 0, 0}, p0[3] = {0, 0, 0}, q0[4] = {1, 0, 0, 0};
  qmb_real pos[QMB_MAX_BODIES][3], quat[QMB_MAX_BODIES][4], com[3];
  qmb_model bad = m;
  bad.joint[1].parent = 40;
  ck_assert_int_eq(qmb_forward_kinematics(&bad, p0, q0, enc, pos, quat), QMB_ERR_MODEL);
  bad = m;
  bad.joint[0].hinge[0].encoder = 1000;
  ck_assert_int_eq(qmb_forward_kinematics(&bad, p0, q0, enc, pos, quat), QMB_ERR_MODEL);
  bad = m;
  bad.nkin = -3;
  ck_assert(qmb_kinematic_com(&bad, p0, q0, enc, com) < 0);
  bad = m;
  bad.nkin = 1;
  bad.kin[0].parent = 7;
  ck_assert_int_eq(qmb_kinematic_com(&bad, p0, q0, enc, com), QMB_ERR_MODEL);
  const qmb_real nan3[3] = {(qmb_real)NAN, 0, 0}, zq[4] = {0, 0, 0, 0};
  ck_assert_int_eq(qmb_forward_kinematics(&m, nan3, q0, enc, pos, quat), QMB_ERR_STATE);
  ck_assert_int_eq(qmb_forward_kinematics(&m, p0, zq, enc, pos, quat), QMB_ERR_STATE);
  ck_assert_int_eq(qmb_forward_kinematics(&m, p0, q0, nan3, pos, quat), QMB_ERR_STATE);
  ck_assert_int_eq(qmb_forward_kinematics(&m, p0, q0, enc, NULL, quat), QMB_ERR_NULL);
  ck_assert_int_eq(qmb_kinematic_com(&m, p0, q0, enc, NULL), QMB_ERR_NULL);
  /* an absurd root pose at reset */
  const qmb_real far[3] = {(qmb_real)1e300, 0, 0};
  ck_assert_int_eq(qmb_reset(&m, &d, far, q0, enc), QMB_ERR_STATE);
}
END_TEST

/* missing arguments are refused; no encoder array (NULL) is every angle 0;
 * a link's hinge without an encoder stays at angle 0 (the fixed link) */
START_TEST(test_entry_nulls_and_zero_angles) {
  qmb_model m;
  arm(&m);
  const qmb_real zero[3] = {0, 0, 0}, p0[3] = {0.1f, 0.2f, 1}, q0[4] = {1, 0, 0, 0};
  qmb_real pos[QMB_MAX_BODIES][3], quat[QMB_MAX_BODIES][4], com[3];
  ck_assert_int_eq(qmb_forward_kinematics(NULL, p0, q0, zero, pos, quat), QMB_ERR_NULL);
  ck_assert_int_eq(qmb_forward_kinematics(&m, NULL, q0, zero, pos, quat), QMB_ERR_NULL);
  ck_assert_int_eq(qmb_forward_kinematics(&m, p0, NULL, zero, pos, quat), QMB_ERR_NULL);
  ck_assert_int_eq(qmb_forward_kinematics(&m, p0, q0, zero, pos, NULL), QMB_ERR_NULL);
  ck_assert_int_eq(qmb_kinematic_com(NULL, p0, q0, zero, com), QMB_ERR_NULL);
  qmb_real pz[QMB_MAX_BODIES][3], qz[QMB_MAX_BODIES][4], cz[3];
  ck_assert_int_eq(qmb_forward_kinematics(&m, p0, q0, zero, pz, qz), QMB_OK);
  ck_assert_int_eq(qmb_forward_kinematics(&m, p0, q0, NULL, pos, quat), QMB_OK);
  for (int b = 0; b < m.nbody; b++) {
    for (int i = 0; i < 3; i++) ck_assert(pos[b][i] == pz[b][i]);
    for (int i = 0; i < 4; i++) ck_assert(quat[b][i] == qz[b][i]);
  }
  m.nkin = 1;
  qmb_kin *k = y_link(&m, 2, (qmb_real)-0.2, (qmb_real)0.7);
  k->ipos[0] = (qmb_real)0.05;
  k->hinge.encoder = -1; /* the hinge not measured: angle 0 */
  const qmb_real enc[3] = {0.3f, -0.2f, 0.1f};
  ck_assert_int_eq(qmb_kinematic_com(&m, p0, q0, enc, com), QMB_OK);
  k->hinge.axis[1] = 0; /* fixed */
  ck_assert_int_eq(qmb_kinematic_com(&m, p0, q0, enc, cz), QMB_OK);
  for (int i = 0; i < 3; i++) ck_assert(fabs(com[i] - cz[i]) < TOL(1e-15, 1e-7));
  ck_assert_int_eq(qmb_kinematic_com(&m, p0, q0, NULL, com), QMB_OK);
  ck_assert_int_eq(qmb_kinematic_com(&m, p0, q0, zero, cz), QMB_OK);
  for (int i = 0; i < 3; i++) ck_assert(com[i] == cz[i]);
}
END_TEST

/* the internal kinematics' documented defaults (qmb_internal.h): an
 * unmeasured hinge's angle and rate are 0, and so without an array; a scale
 * of 0 reads as 1; qmb_joint_rel takes an unmeasured hinge's angle from
 * *free_angle (NULL: 0) and computes the anchor only when asked; kin_rdot
 * only from a previous sample over dt > 0 */
START_TEST(test_internal_defaults) {
  qmb_hinge h;
  memset(&h, 0, sizeof h);
  h.axis[2] = 1;
  h.encoder = 1;
  h.scale = 2;
  h.offset = (qmb_real)0.125;
  const qmb_real enc[3] = {0.5, 0.25, 0.1f}, rate[2] = {1, 3};
  ck_assert(qmb_hinge_angle(&h, enc) == (qmb_real)0.75);
  ck_assert(qmb_hinge_rate(&h, rate) == 6);
  ck_assert(qmb_hinge_angle(&h, NULL) == 0 && qmb_hinge_rate(&h, NULL) == 0);
  h.scale = 0;
  ck_assert(qmb_hinge_angle(&h, enc) == (qmb_real)0.375 && qmb_hinge_rate(&h, rate) == 3);
  h.encoder = -1;
  ck_assert(qmb_hinge_angle(&h, enc) == 0 && qmb_hinge_rate(&h, rate) == 0);
  qmb_model m;
  arm(&m);
  qmb_real q_meas[4], a_meas[3], q[4], a[3], q0[4], a0[3];
  qmb_joint_rel(&m.joint[1], enc, NULL, q_meas, a_meas);
  qmb_joint jt = m.joint[1];
  jt.hinge[1].encoder = -1;
  const qmb_real free_angle = enc[2];
  qmb_joint_rel(&jt, enc, &free_angle, q, a);
  for (int i = 0; i < 4; i++) ck_assert(fabs(q[i] - q_meas[i]) < TOL(1e-15, 1e-7));
  for (int i = 0; i < 3; i++) ck_assert(fabs(a[i] - a_meas[i]) < TOL(1e-15, 1e-7));
  qmb_joint_rel(&jt, enc, &free_angle, q, NULL);
  for (int i = 0; i < 4; i++) ck_assert(fabs(q[i] - q_meas[i]) < TOL(1e-15, 1e-7));
  const qmb_real zero = 0;
  qmb_joint_rel(&jt, enc, NULL, q, a);
  qmb_joint_rel(&jt, enc, &zero, q0, a0);
  for (int i = 0; i < 4; i++) ck_assert(q[i] == q0[i]);
  for (int i = 0; i < 3; i++) ck_assert(a[i] == a0[i]);
  /* kin_rdot */
  m.nkin = 1;
  y_link(&m, 0, (qmb_real)-0.1, 2)->ipos[2] = (qmb_real)-0.2;
  const qmb_real e1[3] = {0.1f, 0, 0};
  qmb_kin_update(&m, &d, enc, 0, 0);
  qmb_kin_update(&m, &d, e1, (qmb_real)0.01, 1);
  ck_assert(fabs(d.kin_rdot[0][0]) > 1); /* 0.4 rad in 10 ms */
  qmb_kin_update(&m, &d, enc, 0, 1);
  for (int i = 0; i < 3; i++) ck_assert(d.kin_rdot[0][i] == 0);
}
END_TEST

int main(void) {
  const check_test tests[] = {{test_fk_analytic, 1},
                              {test_kinematic_com, 1},
                              {test_com_velocity_includes_links, 1},
                              {test_public_entry_checks, 1},
                              {test_entry_nulls_and_zero_angles, 1},
                              {test_internal_defaults, 1}};
  return CHECK_RUN_TABLE("kin", "core", 0, tests);
}
