/* test_step.c - the step pipeline: bad input, capacities, numerical faults,
 * the one-body baseline configuration. */
#include <stdio.h>

#include "test_util.h"

static qmb_data d, keep;

static int same_estimate(const qmb_data *a, const qmb_data *b) {
  return memcmp(a->x, b->x, sizeof a->x) == 0 && memcmp(a->N, b->N, sizeof a->N) == 0 &&
         memcmp(a->Pc, b->Pc, sizeof a->Pc) == 0 && memcmp(a->enc, b->enc, sizeof a->enc) == 0 &&
         memcmp(a->contact_active, b->contact_active, sizeof a->contact_active) == 0;
}

/* a refused call changed nothing but the status and the refusal counter */
static int only_refusal_changed(const qmb_data *now, const qmb_data *before) {
  static qmb_data a, b;
  a = *now;
  b = *before;
  a.status = b.status;
  a.count.rejected = b.count.rejected;
  memset(&a.scratch, 0, sizeof a.scratch);
  memset(&b.scratch, 0, sizeof b.scratch);
  return memcmp(&a, &b, sizeof a) == 0;
}

static int all_finite(const qmb_model *m, const qmb_data *x) {
  for (int b = 0; b < m->nbody; b++) {
    const qmb_state *s = &x->x[b];
    if (!qmb_la_finite(s->p, 3) || !qmb_la_finite(s->q, 4) || !qmb_la_finite(s->v, 3) ||
        !qmb_la_finite(s->w, 3) || !qmb_la_finite(x->N[b], 144))
      return 0;
    double n = s->q[0] * s->q[0] + s->q[1] * s->q[1] + s->q[2] * s->q[2] + s->q[3] * s->q[3];
    if (fabs(n - 1) > 1e-5) return 0;
  }
  return qmb_la_finite(x->com, 3) && qmb_la_finite(x->com_vel, 3) &&
         qmb_la_finite(x->Pc, QMB_NC * QMB_NC);
}

START_TEST(test_null_and_init) {
  qmb_model m;
  tm_biped(&m);
  qmb_input in;
  qmb_input_clear(&in, (qmb_real)0.005);
  memset(&d, 0, sizeof d);
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_ERR_NOT_INIT);
  ck_assert_int_eq(qmb_step(NULL, &d, &in), QMB_ERR_NULL);
  ck_assert_int_eq(qmb_step(&m, NULL, &in), QMB_ERR_NULL);
  ck_assert_int_eq(qmb_step(&m, &d, NULL), QMB_ERR_NULL);
  ck_assert_int_eq(qmb_model_check(NULL), QMB_ERR_NULL);
  ck_assert_str_eq(qmb_status_str(QMB_OK), "ok");
  ck_assert_str_eq(qmb_status_str((qmb_status)99), "unknown status");
  /* every status has its own text */
  const qmb_status all[] = {
      QMB_OK,           QMB_WARN_INPUT, QMB_WARN_NOT_CONVERGED, QMB_WARN_PROJECTION,
      QMB_WARN_NUMERIC, QMB_ERR_NULL,   QMB_ERR_MODEL,          QMB_ERR_CAPACITY,
      QMB_ERR_DT,       QMB_ERR_STATE,  QMB_ERR_NOT_SPD,        QMB_ERR_RANGE,
      QMB_ERR_NOT_INIT, QMB_ERR_CONFIG};
  const int nall = (int)(sizeof all / sizeof all[0]);
  for (int i = 0; i < nall; i++) {
    ck_assert_str_ne(qmb_status_str(all[i]), "unknown status");
    for (int j = 0; j < i; j++) ck_assert_str_ne(qmb_status_str(all[i]), qmb_status_str(all[j]));
  }
  /* every fault bit has its own name (QMB_FAULT_BIAS is bit 18, the last) */
  ck_assert_uint_eq(QMB_FAULT_BIAS, 1u << 18);
  for (unsigned i = 0; i < 19; i++) {
    ck_assert_str_ne(qmb_fault_str(1u << i), "unknown");
    for (unsigned j = 0; j < i; j++)
      ck_assert_str_ne(qmb_fault_str(1u << i), qmb_fault_str(1u << j));
  }
  ck_assert_str_eq(qmb_fault_str(3), "unknown");
  char v[32];
  snprintf(v, sizeof v, "%d.%d.%d", QMB_VERSION_MAJOR, QMB_VERSION_MINOR, QMB_VERSION_PATCH);
  ck_assert_str_eq(qmb_version(), v);
  ck_assert_uint_eq(qmb_config_tag(), QMB_CONFIG_TAG);
}
END_TEST

/* a table, a caller or data laid out for other capacities is refused */
START_TEST(test_configuration_mismatch) {
  TM_BIPED_STAND(m, d, enc);
  const qmb_real p[3] = {0, 0, 0.3}, q[4] = {1, 0, 0, 0};
  m.config_tag ^= 1;
  ck_assert_int_eq(qmb_model_check(&m), QMB_ERR_CONFIG);
  m.config_tag ^= 1;
  ck_assert_int_eq(qmb_model_check_(&m, QMB_CONFIG_TAG ^ 2, sizeof m), QMB_ERR_CONFIG);
  ck_assert_int_eq(qmb_model_check_(&m, QMB_CONFIG_TAG, sizeof m - 8), QMB_ERR_CONFIG);
  keep = d;
  ck_assert_int_eq(qmb_reset_(&m, &d, p, q, enc, QMB_CONFIG_TAG ^ 4, sizeof d), QMB_ERR_CONFIG);
  ck_assert_int_eq(qmb_reset_(&m, &d, p, q, enc, QMB_CONFIG_TAG, sizeof d + 8), QMB_ERR_CONFIG);
  ck_assert(memcmp(&d, &keep, sizeof d) == 0);
  /* data whose tag is not this library's */
  qmb_input in;
  tm_biped_input(&in, enc, 30, 30);
  d.config_tag ^= 8;
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_ERR_CONFIG);
}
END_TEST

/* qmb_step refuses another model than the one of qmb_reset (an identical
 * copy is the same model); the refusal changes nothing but status and
 * count.rejected */
START_TEST(test_model_remembered) {
  static qmb_model m, copy, other;
  tm_biped(&m);
  qmb_real enc[12];
  tm_biped_stand(&m, &d, enc);
  copy = m;
  other = m;
  other.body[2].mass *= 1.1;
  qmb_input in;
  tm_biped_input(&in, enc, 30, 30);
  ck_assert_int_eq(qmb_step(&copy, &d, &in), QMB_OK);
  keep = d;
  ck_assert_int_eq(qmb_step(&other, &d, &in), QMB_ERR_MODEL);
  ck_assert(only_refusal_changed(&d, &keep));
  ck_assert_int_eq(d.status, QMB_ERR_MODEL);
  ck_assert_uint_eq(d.count.rejected, keep.count.rejected + 1);
  qmb_state x = d.x[0];
  ck_assert_int_eq(qmb_set_body(&other, &d, 0, &x, NULL), QMB_ERR_MODEL);
  qmb_body_out o;
  ck_assert_int_eq(qmb_get_body(&other, &d, 0, &o), QMB_ERR_MODEL);
}
END_TEST

START_TEST(test_capacity_and_model_errors) {
  TM_BIPED_STAND(m, d, enc);
  keep = d;
  const qmb_real p[3] = {0, 0, 0.3}, q[4] = {1, 0, 0, 0};
  qmb_model bad = m;
  bad.nbody = QMB_MAX_BODIES + 1;
  ck_assert_int_eq(qmb_model_check(&bad), QMB_ERR_CAPACITY);
  ck_assert_int_eq(qmb_reset(&bad, &d, p, q, enc), QMB_ERR_CAPACITY);
  bad = m;
  bad.nkin = QMB_MAX_KIN + 1;
  ck_assert_int_eq(qmb_model_check(&bad), QMB_ERR_CAPACITY);
  bad = m;
  bad.contact[0].nfsr = QMB_MAX_FSR_PER_CONTACT + 1;
  ck_assert_int_eq(qmb_model_check(&bad), QMB_ERR_CAPACITY);
  bad = m;
  bad.joint[2].parent = 5; /* not earlier than its child */
  ck_assert_int_eq(qmb_model_check(&bad), QMB_ERR_MODEL);
  bad = m;
  bad.joint[0].hinge[0].encoder = -1;
  bad.joint[0].hinge[1].encoder = -1; /* two unmeasured hinges */
  ck_assert_int_eq(qmb_model_check(&bad), QMB_ERR_MODEL);
  bad = m;
  bad.body[3].mass = NAN;
  ck_assert_int_eq(qmb_model_check(&bad), QMB_ERR_MODEL);
  bad = m;
  bad.opt.max_iter = QMB_MAX_ITER + 1;
  ck_assert_int_eq(qmb_model_check(&bad), QMB_ERR_MODEL);
  bad = m;
  bad.opt.contact_off_frac = bad.opt.contact_on_frac; /* no hysteresis */
  ck_assert_int_eq(qmb_model_check(&bad), QMB_ERR_MODEL);
  /* every refusal left the data as it was */
  ck_assert(memcmp(&d, &keep, sizeof d) == 0);
  /* rows beyond the capacity */
  bad = m;
  bad.ncontact = QMB_MAX_CONTACTS;
  int rows = 6 * (bad.njoint + bad.ncontact);
  if (rows <= QMB_MAX_ROWS)
    ck_assert_int_eq(qmb_model_check(&bad), QMB_OK);
  else
    ck_assert_int_eq(qmb_model_check(&bad), QMB_ERR_CAPACITY);
}
END_TEST

START_TEST(test_bad_dt_leaves_state) {
  TM_BIPED_STANDING(m, d, enc, in);
  tm_biped_input(&in, enc, 30, 30);
  ck_assert_int_ge(qmb_step(&m, &d, &in), 0);
  /* below dt_min (1e-4 s), above dt_max (1 s), not a number */
  const qmb_real bad[] = {0, -0.005, NAN, INFINITY, 2.0, (qmb_real)1e-6, (qmb_real)1e-308};
  const unsigned nbad = sizeof bad / sizeof bad[0];
  for (unsigned i = 0; i < nbad; i++) {
    keep = d;
    tm_biped_input(&in, enc, 30, 30);
    in.dt = bad[i];
    ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_ERR_DT);
    ck_assert(only_refusal_changed(&d, &keep));
    ck_assert_int_eq(d.status, QMB_ERR_DT);
  }
  ck_assert_uint_eq(d.count.rejected, nbad);
}
END_TEST

START_TEST(test_bad_sensor_values_skipped) {
  TM_BIPED_STANDING(m, d, enc, in);
  /* a NaN accelerometer: skipped, the torso predicted without it */
  tm_biped_input(&in, enc, 30, 30);
  in.imu[0].acc[1] = NAN;
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_WARN_INPUT);
  ck_assert(d.faults & QMB_FAULT_ACC);
  ck_assert(all_finite(&m, &d));
  /* a saturated accelerometer (>= 2 g) is rejected too */
  tm_biped_input(&in, enc, 30, 30);
  in.imu[0].acc[2] = (qmb_real)19.6;
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_WARN_INPUT);
  ck_assert(d.faults & QMB_FAULT_ACC);
  /* a bad gyro axis */
  tm_biped_input(&in, enc, 30, 30);
  in.imu[0].gyro[0] = INFINITY;
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_WARN_INPUT);
  ck_assert(d.faults & QMB_FAULT_GYRO);
  /* a NaN or out-of-range encoder: its last value is held */
  qmb_real held = d.enc[3];
  tm_biped_input(&in, enc, 30, 30);
  in.enc[3] = NAN;
  in.enc[4] = 100;
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_WARN_INPUT);
  ck_assert(d.faults & QMB_FAULT_ENC);
  ck_assert(d.enc[3] == held);
  ck_assert(d.enc_rate[3] == 0); /* a held encoder does not move */
  /* missing encoders (enc_n too small) are held as well */
  tm_biped_input(&in, enc, 30, 30);
  in.enc_n = 5;
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_WARN_INPUT);
  /* a bad given encoder rate falls back to differencing */
  tm_biped_input(&in, enc, 30, 30);
  in.has_enc_rate = 1;
  in.enc_rate[2] = NAN;
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_WARN_INPUT);
  ck_assert(d.faults & QMB_FAULT_ENC_RATE);
  ck_assert(qmb_finite(d.enc_rate[2]));
  ck_assert(all_finite(&m, &d));
  /* a clean sample is clean again */
  tm_biped_input(&in, enc, 30, 30);
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_OK);
  ck_assert_uint_eq(d.faults, 0);
}
END_TEST

START_TEST(test_set_body_checks) {
  TM_BIPED_STAND(m, d, enc);
  keep = d;
  qmb_state x = d.x[2];
  qmb_real P[144];
  memset(P, 0, sizeof P);
  for (int i = 0; i < 12; i++) P[i * 12 + i] = 1e-4;
  P[0] = -1; /* not positive definite */
  ck_assert_int_eq(qmb_set_body(&m, &d, 2, &x, P), QMB_ERR_NOT_SPD);
  P[0] = NAN;
  ck_assert_int_eq(qmb_set_body(&m, &d, 2, &x, P), QMB_ERR_NOT_SPD);
  /* semidefinite: two states perfectly correlated (rank 11) is refused,
   * nearly so (correlation 1 - 1e-6; float builds 1 - 1e-2) is taken */
  for (int i = 0; i < 144; i++) P[i] = 0;
  for (int i = 0; i < 12; i++) P[i * 12 + i] = 1e-4;
  P[0 * 12 + 3] = P[3 * 12 + 0] = 1e-4;
  ck_assert_int_eq(qmb_set_body(&m, &d, 2, &x, P), QMB_ERR_NOT_SPD);
  ck_assert_int_eq(qmb_set_body(&m, &d, 0, &x, P), QMB_ERR_NOT_SPD);
  ck_assert(same_estimate(&d, &keep));
  const double rho = sizeof(qmb_real) == sizeof(double) ? 1 - 1e-6 : 1 - 1e-2;
  P[0 * 12 + 3] = P[3 * 12 + 0] = (qmb_real)(1e-4 * rho);
  ck_assert_int_eq(qmb_set_body(&m, &d, 2, &x, P), QMB_OK);
  d = keep;
  x = d.x[2];
  P[0] = NAN;
  x.p[1] = NAN;
  ck_assert_int_eq(qmb_set_body(&m, &d, 2, &x, NULL), QMB_ERR_STATE);
  x = d.x[2];
  x.q[0] = x.q[1] = x.q[2] = x.q[3] = 0;
  ck_assert_int_eq(qmb_set_body(&m, &d, 2, &x, NULL), QMB_ERR_STATE);
  ck_assert_int_eq(qmb_set_body(&m, &d, 9, &d.x[0], NULL), QMB_ERR_RANGE);
  ck_assert(same_estimate(&d, &keep));
  qmb_body_out o;
  ck_assert_int_eq(qmb_get_body(&m, &d, 7, &o), QMB_ERR_RANGE);
  ck_assert_int_eq(qmb_get_body(&m, &d, 0, &o), QMB_OK);
  ck_assert(fabs(o.std[0] - 0.01) < 1e-9);
}
END_TEST

/* a covariance that went non-positive-definite inside the filter: that body
 * is refused and reset, the rest goes on, nothing is NaN */
START_TEST(test_non_spd_inside) {
  TM_BIPED_STAND(m, d, enc);
  for (int i = 0; i < 144; i++) d.N[4][i] = 0;
  d.N[4][3 * 13] = -1;
  qmb_input in;
  tm_biped_input(&in, enc, 30, 30);
  qmb_status st = qmb_step(&m, &d, &in);
  ck_assert_int_eq(st, QMB_WARN_NUMERIC);
  ck_assert(d.body_faults[4] & QMB_FAULT_PREDICT);
  ck_assert(all_finite(&m, &d));
  ck_assert(d.N[4][3 * 13] > 0);
  tm_biped_input(&in, enc, 30, 30);
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_OK);
  /* the common mode broken: reset (and the anchors set again) */
  d.Pc[4 * QMB_NC + 4] = -1;
  tm_biped_input(&in, enc, 30, 30);
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_WARN_NUMERIC);
  ck_assert(d.body_faults[0] & QMB_FAULT_PREDICT);
  ck_assert(d.Pc[4 * QMB_NC + 4] > 0);
  ck_assert(d.Pc[QMB_CM_ANCHOR(0) * QMB_NC + QMB_CM_ANCHOR(0)] > 0);
  ck_assert(all_finite(&m, &d));
}
END_TEST

/* a gap in the data is predicted in sub-steps, not refused: a standing
 * robot after 0.5 s and after 1 s (dt_max) is where it was, with grown
 * uncertainty of what the contacts do not hold */
START_TEST(test_gap_predicted) {
  TM_BIPED_STANDING(m, d, enc, in);
  for (int k = 0; k < 20; k++) {
    tm_biped_input(&in, enc, 30, 30);
    ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_OK);
  }
  const qmb_state x0 = d.x[0];
  const qmb_real gaps[] = {0.5, 1.0};
  for (int g = 0; g < 2; g++) {
    tm_biped_input(&in, enc, 30, 30);
    in.dt = gaps[g];
    ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_OK);
    ck_assert(all_finite(&m, &d));
    /* (float: the 1 s gap's covariances grow ~1e4-fold before the
     * contacts pull them back; measured 2.4 mm in float, 0.08 mm in double) */
    for (int i = 0; i < 3; i++)
      ck_assert_msg(fabs(d.x[0].p[i] - x0.p[i]) < TOL(1e-3, 5e-3), "moved %g",
                    d.x[0].p[i] - x0.p[i]);
  }
  /* without contacts the same gap is a free fall of the prediction: the
   * accelerometer (gravity) holds it, the uncertainty grows with the gap */
  qmb_real P1[144], P2[144];
  m.ncontact = 0;
  tm_biped_stand(&m, &d, enc);
  tm_biped_input(&in, enc, 0, 0);
  in.dt = (qmb_real)0.005;
  ck_assert_int_ge(qmb_step(&m, &d, &in), 0);
  ck_assert_int_eq(qmb_get_cov(&m, &d, 0, P1), QMB_OK);
  in.dt = (qmb_real)0.5;
  ck_assert_int_ge(qmb_step(&m, &d, &in), 0);
  ck_assert_int_eq(qmb_get_cov(&m, &d, 0, P2), QMB_OK);
  ck_assert(P2[0] > 2 * P1[0]);
}
END_TEST

/* differenced encoder rates at tiny and irregular time steps: bounded
 * (a spike no joint can make is held, flagged) and weighted by their
 * variance (2 noise^2 / dt^2), so they do not throw the velocities */
START_TEST(test_rates_robust_to_time) {
  TM_BIPED_STANDING(m, d, enc, in);
  rng_t r = {99};
  const qmb_real lsb = (qmb_real)(2 * 3.14159265358979 / 4096);
  for (int k = 0; k < 400; k++) {
    tm_biped_input(&in, enc, 30, 30);
    /* jittered time stamps: 0.2x .. 5x of 5 ms */
    in.dt = (qmb_real)(0.005 * (rng_u(&r) < 0.5 ? 0.2 + 0.8 * rng_u(&r) : 1 + 4 * rng_u(&r)));
    for (int i = 0; i < 12; i++)
      in.enc[i] += lsb * (qmb_real)(rng_u(&r) - 0.5); /* quantisation: LSB/sqrt(12) */
    ck_assert_int_ge(qmb_step(&m, &d, &in), 0);
    for (int b = 0; b < m.nbody; b++) {
      ck_assert_msg(qmb_v3_norm(d.x[b].w) < 0.5, "step %d body %d: %g rad/s", k, b,
                    (double)qmb_v3_norm(d.x[b].w));
      ck_assert_msg(qmb_v3_norm(d.x[b].v) < 0.1, "step %d body %d: %g m/s", k, b,
                    (double)qmb_v3_norm(d.x[b].v));
    }
  }
  /* a glitch: 0.3 rad in 1 ms is 300 rad/s: held, flagged */
  tm_biped_input(&in, enc, 30, 30);
  in.dt = (qmb_real)0.001;
  in.enc[3] += (qmb_real)0.3;
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_WARN_INPUT);
  ck_assert(d.faults & QMB_FAULT_ENC_RATE);
  ck_assert(fabs(d.enc_rate[3]) <= m.opt.enc_rate_max);
}
END_TEST

/* a body whose state became absurd (not only its covariance) is placed
 * again by the kinematics of its neighbours and flagged; a broken root
 * goes back to its state of the step's start */
START_TEST(test_absurd_state_repaired) {
  TM_BIPED_STANDING(m, d, enc, in);
  tm_biped_input(&in, enc, 30, 30);
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_OK);
  qmb_state shin = d.x[5];
  d.x[5].w[1] = (qmb_real)1e6;
  /* the torso turning and moving: the placed shin moves with it rigidly */
  const qmb_real w0[3] = {0.3, -0.2, 0.5}, v0[3] = {0.1, 0.05, -0.02};
  qmb_la_copy(d.x[0].w, w0, 3);
  qmb_la_copy(d.x[0].v, v0, 3);
  m.opt.project_pos = m.opt.project_vel = 0; /* nothing would pull it back */
  tm_biped_input(&in, enc, 30, 30);
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_WARN_NUMERIC);
  ck_assert(d.faults & QMB_FAULT_REINIT);
  ck_assert(d.body_faults[5] & QMB_FAULT_REINIT);
  ck_assert_uint_eq(d.count.reinit, 1);
  ck_assert(all_finite(&m, &d));
  for (int i = 0; i < 3; i++) ck_assert(fabs(d.x[5].p[i] - shin.p[i]) < 1e-3);
  {
    qmb_real r[3], wr[3];
    for (int i = 0; i < 3; i++) r[i] = d.x[5].p[i] - d.x[0].p[i];
    qmb_v3_cross(wr, d.x[0].w, r);
    ck_assert(qmb_v3_norm(d.x[0].w) > 0.1);
    for (int i = 0; i < 3; i++) {
      ck_assert(fabs(d.x[5].w[i] - d.x[0].w[i]) < TOL(1e-12, 1e-6));
      ck_assert(fabs(d.x[5].v[i] - d.x[0].v[i] - wr[i]) < TOL(1e-12, 1e-6));
    }
  }
  /* the root */
  const qmb_state torso = d.x[0];
  d.x[0].p[2] = (qmb_real)NAN;
  tm_biped_input(&in, enc, 30, 30);
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_WARN_NUMERIC);
  ck_assert(d.body_faults[0] & QMB_FAULT_REINIT);
  ck_assert(all_finite(&m, &d));
  ck_assert(fabs(d.x[0].p[0] - torso.p[0]) < 1e-3);
}
END_TEST

/* random garbage in: the estimator never produces NaN, and its counters
 * count what each step reports (status, fault bits, contact changes) */
START_TEST(test_fuzz_never_nan) {
  TM_BIPED_STAND(m, d, enc);
  rng_t r = {(uint64_t)0xC0FFEE + (uint64_t)_i};
  const qmb_real junk[] = {NAN, INFINITY, -INFINITY, 1e30, -1e30, 0};
  qmb_input in;
  const unsigned long steps0 = d.count.steps;
  unsigned long nsteps = 0;
  for (int k = 0; k < 1500; k++) {
    tm_biped_input(&in, enc, (qmb_real)(40 * rng_u(&r)), (qmb_real)(40 * rng_u(&r)));
    for (int i = 0; i < 3; i++) {
      in.imu[0].acc[i] += (qmb_real)(3 * rng_n(&r));
      in.imu[0].gyro[i] = (qmb_real)(0.5 * rng_n(&r));
    }
    for (int i = 0; i < 12; i++) in.enc[i] += (qmb_real)(0.01 * rng_n(&r));
    int n = (int)(rng_u(&r) * 4);
    for (int t = 0; t < n; t++) {
      qmb_real v = junk[(int)(rng_u(&r) * 6)];
      switch ((int)(rng_u(&r) * 5)) {
        case 0: in.imu[0].acc[(int)(rng_u(&r) * 3)] = v; break;
        case 1: in.imu[0].gyro[(int)(rng_u(&r) * 3)] = v; break;
        case 2: in.enc[(int)(rng_u(&r) * 12)] = v; break;
        case 3: in.fsr[(int)(rng_u(&r) * 8)] = v; break;
        default: in.dt = v; break;
      }
    }
    qmb_counters c0 = d.count;
    int act0[QMB_MAX_CONTACTS];
    memcpy(act0, d.contact_active, sizeof act0);
    qmb_status st = qmb_step(&m, &d, &in);
    ck_assert(st == QMB_ERR_DT || st >= 0);
    ck_assert_msg(all_finite(&m, &d), "non-finite after step %d", k);
    /* the counters count what the step reports */
    const qmb_counters *c1 = &d.count;
    if (st < 0) {
      ck_assert(c1->rejected == c0.rejected + 1);
      c0.rejected++;
      ck_assert(memcmp(c1, &c0, sizeof c0) == 0);
      continue;
    }
    ck_assert(c1->steps == c0.steps + 1 && c1->rejected == c0.rejected);
    ck_assert(c1->iter_total == c0.iter_total + (unsigned long)d.iter);
    ck_assert(c1->input_faults - c0.input_faults == ((d.faults & QMB_FAULT_INPUT_MASK) != 0));
    ck_assert(c1->numeric_faults - c0.numeric_faults == (st == QMB_WARN_NUMERIC));
    ck_assert(c1->proj_fail - c0.proj_fail ==
              ((d.faults & (QMB_FAULT_POS_PROJ | QMB_FAULT_VEL_PROJ)) != 0));
    ck_assert(c1->not_converged - c0.not_converged == ((d.faults & QMB_FAULT_NOT_CONV) != 0));
    ck_assert((c1->slips > c0.slips) == ((d.faults & QMB_FAULT_SLIP) != 0));
    ck_assert((c1->stuck > c0.stuck) == ((d.faults & QMB_FAULT_CONTACT) != 0) ||
              !(d.faults & QMB_FAULT_CONTACT));
    ck_assert(c1->ba_frozen - c0.ba_frozen == (d.ba_hold > 0));
    unsigned long on = 0, off = 0, re = 0;
    for (int c = 0; c < m.ncontact; c++) {
      on += !act0[c] && d.contact_active[c];
      off += act0[c] && !d.contact_active[c];
    }
    for (int b = 0; b < m.nbody; b++) re += (d.body_faults[b] & QMB_FAULT_REINIT) != 0;
    ck_assert_msg(c1->touchdowns - c0.touchdowns >= on && c1->liftoffs - c0.liftoffs >= off,
                  "step %d: %lu touchdowns for %lu, %lu liftoffs for %lu", k,
                  c1->touchdowns - c0.touchdowns, on, c1->liftoffs - c0.liftoffs, off);
    ck_assert((c1->touchdowns - c0.touchdowns) - on == (c1->liftoffs - c0.liftoffs) - off);
    ck_assert(c1->reinit - c0.reinit == re);
    nsteps++;
  }
  ck_assert_uint_eq(d.count.steps, nsteps + steps0);
  /* the sequence exercised them */
  ck_assert(d.count.input_faults > 0 && d.count.rejected > 0 && d.count.iter_total > 0);
  ck_assert(d.count.touchdowns > 0 && d.count.liftoffs > 0);
  ck_assert(d.count.not_converged > 0 && d.count.slips > 0 && d.count.ba_frozen > 0);
}
END_TEST

/* the paper's "classic UKF": one body, IMU only, no constraints; the whole
 * robot's centre of mass comes from the torso pose and the encoders */
/* no support: a biped lifted off the floor (no foot loaded) is flagged after
 * opt.support_gap and its velocity held near 0 although the accelerometer
 * carries an offset that inertial integration alone would turn into metres;
 * support again releases the flag; a quasi-static accelerometer 90 degrees
 * from upright says fallen at once, loaded feet or not */
static qmb_real lifted_speed(qmb_model *m, int *flag_before_gap, int *flag_after) {
  qmb_real enc[12];
  tm_biped_stand(m, &d, enc);
  qmb_input in;
  *flag_before_gap = 0;
  for (int k = 0; k < 300; k++) { /* 1.5 s */
    tm_biped_input(&in, enc, 0, 0);
    in.imu[0].acc[0] = (qmb_real)0.8;
    (void)qmb_step(m, &d, &in);
    if (k < 80 && (d.faults & QMB_FAULT_NO_SUPPORT)) *flag_before_gap = 1;
  }
  *flag_after = (d.faults & QMB_FAULT_NO_SUPPORT) != 0;
  ck_assert(all_finite(m, &d));
  return qmb_v3_norm(d.x[0].v);
}

/* four steps of a loaded biped whose accelerometer says it lies on its
 * back: flagged as without support? */
static int lying_flagged(const qmb_model *m) {
  qmb_real enc[12];
  qmb_input in;
  tm_biped_stand(m, &d, enc);
  for (int k = 0; k < 4; k++) {
    tm_biped_input(&in, enc, 30, 30);
    in.imu[0].acc[0] = (qmb_real)9.81;
    in.imu[0].acc[2] = 0;
    (void)qmb_step(m, &d, &in);
  }
  return (d.faults & QMB_FAULT_NO_SUPPORT) != 0;
}

/* "upright" is the attitude at reset, not the root's z axis: a root frame
 * turned by 90 degrees about x (its y axis up) whose accelerometer reads
 * gravity along y stands; the same reading along z then means fallen */
static int turned_root_flagged(const qmb_model *m, int axis_of_g) {
  qmb_real enc[12];
  qmb_input in;
  tm_biped_stand(m, &d, enc);
  const qmb_real h = (qmb_real)0.70710678118654752, q[4] = {h, h, 0, 0};
  const qmb_real p[3] = {0, 0, 0};
  ck_assert_int_eq(qmb_reset(m, &d, p, q, enc), QMB_OK);
  for (int k = 0; k < 4; k++) {
    tm_biped_input(&in, enc, 30, 30);
    in.imu[0].acc[2] = 0;
    in.imu[0].acc[axis_of_g] = (qmb_real)9.81;
    (void)qmb_step(m, &d, &in);
  }
  return (d.faults & QMB_FAULT_NO_SUPPORT) != 0;
}

START_TEST(test_no_support) {
  qmb_model m;
  tm_biped(&m);
  int before, after;
  const qmb_real v_on = lifted_speed(&m, &before, &after);
  ck_assert(!before);
  ck_assert(after);
  ck_assert_msg(v_on < 0.3, "lifted: |v| %g", (double)v_on);
  /* the same without the rule runs away */
  m.opt.no_support_vel = m.opt.no_support_acc = 0;
  const qmb_real v_off = lifted_speed(&m, &before, &after);
  ck_assert_msg(v_off > 4 * v_on && v_off > 0.5, "off: |v| %g", (double)v_off);
  /* support again: released after support_gap of unbroken contact */
  tm_biped(&m);
  (void)lifted_speed(&m, &before, &after);
  qmb_real enc[12];
  tm_biped_stand(&m, &d, enc);
  qmb_input in;
  int released = 0;
  d.no_support = 1;
  for (int k = 0; k < 200 && !released; k++) {
    tm_biped_input(&in, enc, 30, 30);
    qmb_step(&m, &d, &in);
    if (k < 80) ck_assert(d.faults & QMB_FAULT_NO_SUPPORT);
    released = !(d.faults & QMB_FAULT_NO_SUPPORT);
  }
  ck_assert(released);
  /* lying: gravity along the torso's x axis */
  ck_assert(lying_flagged(&m));
  ck_assert(all_finite(&m, &d));
  ck_assert(!turned_root_flagged(&m, 1));
  ck_assert(turned_root_flagged(&m, 2));
  /* off */
  m.opt.fall_tilt = 0;
  ck_assert(!lying_flagged(&m));
}
END_TEST

START_TEST(test_baseline_com) {
  qmb_model full, m;
  tm_biped(&full);
  memset(&m, 0, sizeof m);
  m.config_tag = QMB_CONFIG_TAG;
  m.name = "baseline";
  m.nbody = 1;
  m.body[0] = full.body[0];
  m.nimu = 1;
  m.imu[0] = full.imu[0];
  m.nenc = full.nenc;
  m.gravity[2] = (qmb_real)-9.81;
  qmb_default_options(&m.opt);
  /* the legs as kinematic links: one link per hinge, masses on the last */
  int nk = 0;
  for (int j = 0; j < full.njoint; j++) {
    const qmb_joint *jt = &full.joint[j];
    int parent_link = (jt->parent == 0) ? -1 : -2;
    for (int l = 0; l < nk; l++) {
      /* the link that carries the parent body's mass */
      if (m.kin[l].mass == full.body[jt->parent].mass && jt->parent != 0) parent_link = l;
    }
    ck_assert(parent_link != -2);
    for (int h = 0; h < jt->nhinge; h++) {
      qmb_kin *k = &m.kin[nk];
      memset(k, 0, sizeof *k);
      k->body = 0;
      k->parent = h == 0 ? parent_link : nk - 1;
      k->quat[0] = 1;
      if (h == 0) {
        qmb_la_copy(k->pos, jt->pos_parent, 3);
        qmb_la_copy(k->quat, jt->quat_parent, 4);
      }
      k->hinge = jt->hinge[h];
      nk++;
    }
    /* child frame: joint frame * conj(quat_child), origin -pos_child (identity here) */
    m.kin[nk - 1].mass = full.body[jt->child].mass;
    qmb_la_copy(m.kin[nk - 1].ipos, full.body[jt->child].ipos, 3);
  }
  m.nkin = nk;
  ck_assert_int_eq(qmb_model_check(&m), QMB_OK);
  qmb_real enc[12];
  for (int i = 0; i < 12; i++) enc[i] = (qmb_real)(0.3 * sin(i + 1.0));
  const qmb_real p[3] = {0.1, 0.2, 0.3};
  qmb_real q[4] = {0.95, 0.05, -0.1, 0.2};
  qmb_quat_normalize(q);
  qmb_real c_full[3], c_base[3];
  ck_assert_int_eq(qmb_kinematic_com(&full, p, q, enc, c_full), QMB_OK);
  ck_assert_int_eq(qmb_kinematic_com(&m, p, q, enc, c_base), QMB_OK);
  for (int i = 0; i < 3; i++) ck_assert(fabs(c_full[i] - c_base[i]) < TOL(1e-12, 1e-5));
  /* and the filter's output after reset and a step */
  ck_assert_int_eq(qmb_reset(&m, &d, p, q, enc), QMB_OK);
  for (int i = 0; i < 3; i++) ck_assert(fabs(d.com[i] - c_full[i]) < TOL(1e-12, 1e-5));
  double mass = 0;
  for (int b = 0; b < full.nbody; b++) mass += full.body[b].mass;
  ck_assert(fabs(d.mass - mass) < TOL(1e-12, 1e-6) * mass);
  qmb_input in;
  tm_biped_input(&in, enc, 0, 0);
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_OK);
  ck_assert_int_eq(d.nrow_pos, 0);
  ck_assert(all_finite(&m, &d));
}
END_TEST

/* qmb_reset refuses what it cannot start from (missing arguments, encoder
 * angles that are not finite or beyond enc_max, a root pose that is not
 * finite or not a rotation) and leaves the data as it was; a model without
 * gravity still has an "up": the root frame's z at the start attitude */
START_TEST(test_reset_checks) {
  TM_BIPED_STAND(m, d, enc);
  keep = d;
  const qmb_real p[3] = {0, 0, 0.3}, q[4] = {1, 0, 0, 0}, zero[4] = {0, 0, 0, 0};
  const qmb_real pnan[3] = {0, (qmb_real)NAN, 0.3};
  ck_assert_int_eq(qmb_reset(NULL, &d, p, q, enc), QMB_ERR_NULL);
  ck_assert_int_eq(qmb_reset(&m, NULL, p, q, enc), QMB_ERR_NULL);
  ck_assert_int_eq(qmb_reset(&m, &d, NULL, q, enc), QMB_ERR_NULL);
  ck_assert_int_eq(qmb_reset(&m, &d, p, NULL, enc), QMB_ERR_NULL);
  ck_assert_int_eq(qmb_reset(&m, &d, pnan, q, enc), QMB_ERR_STATE);
  ck_assert_int_eq(qmb_reset(&m, &d, p, zero, enc), QMB_ERR_STATE);
  const qmb_real bad_enc[] = {(qmb_real)NAN, 2 * m.opt.enc_max, -2 * m.opt.enc_max};
  for (int k = 0; k < 3; k++) {
    qmb_real e[12];
    memcpy(e, enc, sizeof e);
    e[4] = bad_enc[k];
    ck_assert_int_eq(qmb_reset(&m, &d, p, q, e), QMB_ERR_STATE);
  }
  ck_assert(memcmp(&d, &keep, sizeof d) == 0);
  /* root frame turned by 90 degrees about x: the world's z is its y */
  const qmb_real h = (qmb_real)0.70710678118654752, qx[4] = {h, h, 0, 0};
  const qmb_real up[3] = {0, 1, 0};
  for (int g = 0; g < 2; g++) {
    m.gravity[2] = g ? 0 : (qmb_real)-9.81;
    ck_assert_int_eq(qmb_reset(&m, &d, p, qx, enc), QMB_OK);
    for (int i = 0; i < 3; i++) ck_assert(fabs(d.up_root[i] - up[i]) < TOL(1e-12, 1e-6));
  }
  /* without gravity and with an accelerometer reading 0 the robot is not
   * tilted: never flagged without support while its feet are loaded */
  qmb_input in;
  for (int k = 0; k < 5; k++) {
    tm_biped_input(&in, enc, 30, 30);
    in.imu[0].acc[2] = 0;
    ck_assert_int_ge(qmb_step(&m, &d, &in), 0);
    ck_assert(!(d.faults & QMB_FAULT_NO_SUPPORT));
  }
  ck_assert(all_finite(&m, &d));
}
END_TEST

/* the accessors' and qmb_set_body's refusals change nothing; a variance
 * that is not positive reads as a standard deviation of 0, never NaN */
START_TEST(test_accessor_checks) {
  TM_BIPED_STAND(m, d, enc);
  keep = d;
  qmb_state x = d.x[0];
  ck_assert_int_eq(qmb_set_body(NULL, &d, 0, &x, NULL), QMB_ERR_NULL);
  ck_assert_int_eq(qmb_set_body(&m, NULL, 0, &x, NULL), QMB_ERR_NULL);
  ck_assert_int_eq(qmb_set_body(&m, &d, 0, NULL, NULL), QMB_ERR_NULL);
  ck_assert_int_eq(qmb_set_body(&m, &d, -1, &x, NULL), QMB_ERR_RANGE);
  x.p[0] = (qmb_real)2e5; /* beyond 1e5 m */
  ck_assert_int_eq(qmb_set_body(&m, &d, 0, &x, NULL), QMB_ERR_STATE);
  x = d.x[0];
  x.v[2] = (qmb_real)-200; /* beyond 100 m/s */
  ck_assert_int_eq(qmb_set_body(&m, &d, 0, &x, NULL), QMB_ERR_STATE);
  ck_assert(memcmp(&d, &keep, sizeof d) == 0);
  qmb_body_out o, o0;
  qmb_real P[144], P0[144];
  memset(&o, 0x5a, sizeof o);
  o0 = o;
  for (int i = 0; i < 144; i++) P[i] = P0[i] = 7;
  ck_assert_int_eq(qmb_get_body(NULL, &d, 0, &o), QMB_ERR_NULL);
  ck_assert_int_eq(qmb_get_body(&m, NULL, 0, &o), QMB_ERR_NULL);
  ck_assert_int_eq(qmb_get_body(&m, &d, 0, NULL), QMB_ERR_NULL);
  ck_assert_int_eq(qmb_get_body(&m, &d, -1, &o), QMB_ERR_RANGE);
  ck_assert_int_eq(qmb_get_cov(NULL, &d, 0, P), QMB_ERR_NULL);
  ck_assert_int_eq(qmb_get_cov(&m, NULL, 0, P), QMB_ERR_NULL);
  ck_assert_int_eq(qmb_get_cov(&m, &d, 0, NULL), QMB_ERR_NULL);
  ck_assert_int_eq(qmb_get_cov(&m, &d, -1, P), QMB_ERR_RANGE);
  ck_assert_int_eq(qmb_get_cov(&m, &d, m.nbody, P), QMB_ERR_RANGE);
  static qmb_data fresh; /* never reset */
  ck_assert_int_eq(qmb_get_cov(&m, &fresh, 0, P), QMB_ERR_NOT_INIT);
  ck_assert(memcmp(&o, &o0, sizeof o) == 0);
  ck_assert(memcmp(P, P0, sizeof P) == 0);
  /* a broken own covariance: its negative variance reads as 0 */
  d.N[3][0] = -1;
  ck_assert_int_eq(qmb_get_body(&m, &d, 3, &o), QMB_OK);
  ck_assert(o.std[0] == 0);
  for (int i = 1; i < QMB_NX; i++) ck_assert(qmb_finite(o.std[i]) && o.std[i] > 0);
  qmb_input_clear(NULL, (qmb_real)0.005); /* no crash */
}
END_TEST

/* the root's state and covariance set while both feet stand: the root's
 * block of the common mode is cov, its correlations go, the anchors are set
 * again from it (the sole's error includes the root's) and stay active */
START_TEST(test_set_root_with_cov) {
  TM_BIPED_STANDING(m, d, enc, in);
  for (int k = 0; k < 3; k++) {
    tm_biped_input(&in, enc, 30, 30);
    ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_OK);
  }
  ck_assert(d.contact_active[0] && d.contact_active[1]);
  qmb_real C[144], P[144];
  memset(C, 0, sizeof C);
  for (int i = 0; i < 12; i++) C[i * 12 + i] = (qmb_real)(i < 6 ? 4e-4 : 1e-2);
  qmb_state x = d.x[0];
  x.p[0] += (qmb_real)0.01;
  ck_assert_int_eq(qmb_set_body(&m, &d, 0, &x, C), QMB_OK);
  ck_assert(d.x[0].p[0] == x.p[0]);
  ck_assert_int_eq(qmb_get_cov(&m, &d, 0, P), QMB_OK);
  for (int i = 0; i < 144; i++) ck_assert_msg(fabs(P[i] - C[i]) < TOL(1e-12, 1e-7), "%d", i);
  for (int j = QMB_NX; j < QMB_NC; j++) {
    if (j >= QMB_CM_ANCHOR(0)) continue; /* the anchors are set from the root */
    for (int i = 0; i < QMB_NX; i++) ck_assert(d.Pc[i * QMB_NC + j] == 0);
  }
  ck_assert(d.contact_active[0] && d.contact_active[1]);
  for (int c = 0; c < 2; c++) {
    const int a = QMB_CM_ANCHOR(c);
    ck_assert(d.Pc[a * QMB_NC + a] >= (qmb_real)0.99 * C[0]);
  }
  tm_biped_input(&in, enc, 30, 30);
  ck_assert_int_ge(qmb_step(&m, &d, &in), 0);
  ck_assert(all_finite(&m, &d));
}
END_TEST

/* encoder and force-sensor counts out of range (< 0, beyond the capacity)
 * read as nothing given: every value held, flagged; an encoder marked
 * invalid is held; a given rate is used as given, held when beyond
 * enc_rate_max or its encoder is invalid; a counter at its maximum stays */
START_TEST(test_input_counts) {
  TM_BIPED_STANDING(m, d, enc, in);
  tm_biped_input(&in, enc, 30, 30);
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_OK);
  const int bad_n[] = {-1, QMB_MAX_ENCODERS + 1};
  qmb_real held[12];
  for (int k = 0; k < 2; k++) {
    memcpy(held, d.enc, sizeof held);
    tm_biped_input(&in, enc, 30, 30);
    for (int i = 0; i < 12; i++) in.enc[i] += (qmb_real)0.01;
    in.enc_n = bad_n[k];
    ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_WARN_INPUT);
    ck_assert(d.faults & QMB_FAULT_ENC);
    for (int i = 0; i < 12; i++) ck_assert(d.enc[i] == held[i]);
  }
  tm_biped_input(&in, enc, 30, 30);
  in.enc[2] += (qmb_real)0.01;
  in.enc_valid[2] = 0;
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_WARN_INPUT);
  ck_assert(d.faults & QMB_FAULT_ENC);
  ck_assert(d.enc[2] == held[2]);
  ck_assert(d.enc[5] == enc[5]);
  /* given rates */
  tm_biped_input(&in, enc, 30, 30);
  in.has_enc_rate = 1;
  for (int i = 0; i < 12; i++) in.enc_rate[i] = (qmb_real)0.01;
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_OK);
  for (int i = 0; i < 12; i++) ck_assert(d.enc_rate[i] == (qmb_real)0.01);
  in.enc_rate[1] = in.enc_rate[2] = 2 * m.opt.enc_rate_max;
  in.enc_valid[2] = 0;
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_WARN_INPUT);
  ck_assert(d.faults & QMB_FAULT_ENC_RATE);
  ck_assert(d.enc_rate[1] == (qmb_real)0.01 && d.enc_rate[2] == (qmb_real)0.01);
  in.enc_rate[2] = (qmb_real)0.02; /* plausible, its encoder invalid */
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_WARN_INPUT);
  ck_assert(d.enc_rate[2] == (qmb_real)0.01 && d.enc_rate[3] == (qmb_real)0.01);
  d.count.steps = (unsigned long)-1;
  tm_biped_input(&in, enc, 30, 30);
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_OK);
  ck_assert_uint_eq(d.count.steps, (unsigned long)-1);
  ck_assert(all_finite(&m, &d));
}
END_TEST

/* force sensors not given (fsr_n < 0, beyond the capacity, too few) or
 * marked invalid: flagged, and their foot's contact state is held although
 * the given values (0) would lift it off */
START_TEST(test_fsr_counts) {
  TM_BIPED_STANDING(m, d, enc, in);
  for (int k = 0; k < 3; k++) {
    tm_biped_input(&in, enc, 30, 30);
    ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_OK);
  }
  ck_assert(d.contact_active[0] && d.contact_active[1]);
  const int bad_n[] = {-1, QMB_MAX_FSR + 1};
  for (int k = 0; k < 2; k++) {
    tm_biped_input(&in, enc, 0, 0);
    in.fsr_n = bad_n[k];
    ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_WARN_INPUT);
    ck_assert(d.faults & QMB_FAULT_FSR);
    ck_assert(d.contact_active[0] && d.contact_active[1]);
  }
  tm_biped_input(&in, enc, 0, 0);
  in.fsr_valid[6] = 0; /* the right foot's */
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_WARN_INPUT);
  ck_assert(d.faults & QMB_FAULT_FSR);
  ck_assert(!d.contact_active[0] && d.contact_active[1]);
  tm_biped_input(&in, enc, 0, 0);
  in.fsr_n = 4; /* the left foot's only */
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_WARN_INPUT);
  ck_assert(d.faults & QMB_FAULT_FSR);
  ck_assert(!d.contact_active[0] && d.contact_active[1]);
  ck_assert(all_finite(&m, &d));
}
END_TEST

/* on one foot (the other unloaded): a broken common mode is reset and the
 * standing foot's anchor set again, the lifted one stays released; a root
 * that leaves the bounds within the step (sane at its start) goes back to
 * its state of the step's start, at rest, every body placed from it */
START_TEST(test_one_foot_repairs) {
  TM_BIPED_STANDING(m, d, enc, in);
  for (int k = 0; k < 3; k++) {
    tm_biped_input(&in, enc, 40, 0);
    ck_assert_int_ge(qmb_step(&m, &d, &in), 0);
  }
  ck_assert(d.contact_active[0] && !d.contact_active[1]);
  const int a0 = QMB_CM_ANCHOR(0), a1 = QMB_CM_ANCHOR(1);
  d.Pc[4 * QMB_NC + 4] = -1;
  tm_biped_input(&in, enc, 40, 0);
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_WARN_NUMERIC);
  ck_assert(d.body_faults[0] & QMB_FAULT_PREDICT);
  ck_assert(d.Pc[4 * QMB_NC + 4] > 0);
  ck_assert(d.Pc[a0 * QMB_NC + a0] > 0);
  ck_assert(d.Pc[a1 * QMB_NC + a1] == 0);
  ck_assert(d.contact_active[0] && !d.contact_active[1]);
  ck_assert(all_finite(&m, &d));
  /* the root's covariance set: the standing foot's anchor set again only */
  qmb_real C[144];
  qmb_cm_marginal(&d, 0, C);
  ck_assert_int_eq(qmb_set_body(&m, &d, 0, &d.x[0], C), QMB_OK);
  ck_assert(d.Pc[a0 * QMB_NC + a0] > 0 && d.Pc[a1 * QMB_NC + a1] == 0);
  m.opt.project_pos = m.opt.project_vel = 0; /* nothing would pull it back */
  qmb_state x = d.x[0];
  x.p[0] = (qmb_real)99999.9;
  x.v[0] = 90; /* 0.45 m in the step: beyond 1e5 m */
  ck_assert_int_eq(qmb_set_body(&m, &d, 0, &x, NULL), QMB_OK);
  const qmb_state start = d.x[0];
  tm_biped_input(&in, enc, 40, 0);
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_WARN_NUMERIC);
  for (int b = 0; b < m.nbody; b++) ck_assert(d.body_faults[b] & QMB_FAULT_REINIT);
  for (int i = 0; i < 3; i++) {
    ck_assert(d.x[0].p[i] == start.p[i]);
    ck_assert(d.x[0].v[i] == 0 && d.x[0].w[i] == 0);
  }
  ck_assert(fabs(d.x[3].p[0] - start.p[0]) < 0.2);
  ck_assert(d.Pc[a0 * QMB_NC + a0] > 0 && d.Pc[a1 * QMB_NC + a1] == 0);
  ck_assert(all_finite(&m, &d));
}
END_TEST

/* position fixes: axes picks the rows (none: nothing measured), a fix not
 * marked valid is not used: both steps are the ones of the model without
 * fixes; a fix of x and z moves the torso along x and z */
START_TEST(test_posfix_axes) {
  static qmb_model m, m0;
  static qmb_data d0;
  tm_biped(&m0);
  m = m0;
  m.nposfix = 2;
  for (int i = 0; i < 2; i++) {
    m.posfix[i].body = 0;
    m.posfix[i].noise = (qmb_real)1e-3;
  }
  m.posfix[0].axes = 5; /* x and z */
  m.posfix[1].axes = 0;
  qmb_real enc[12];
  tm_biped_stand(&m, &d, enc);
  tm_biped_stand(&m0, &d0, enc);
  qmb_input in;
  qmb_body_out o;
  ck_assert_int_eq(qmb_get_body(&m, &d, 0, &o), QMB_OK);
  const unsigned valid[] = {0, 2};
  for (int k = 0; k < 2; k++) {
    tm_biped_input(&in, enc, 30, 30);
    for (int f = 0; f < 2; f++) {
      for (int i = 0; i < 3; i++) in.posfix[f][i] = o.frame_pos[i] + (qmb_real)0.02;
    }
    in.posfix_valid = valid[k];
    ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_OK);
    in.posfix_valid = 0;
    ck_assert_int_eq(qmb_step(&m0, &d0, &in), QMB_OK);
    ck_assert(same_estimate(&d, &d0));
  }
  tm_biped_input(&in, enc, 30, 30);
  for (int i = 0; i < 3; i++) in.posfix[0][i] = o.frame_pos[i] + (qmb_real)0.02;
  in.posfix_valid = 1;
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_OK);
  in.posfix_valid = 0;
  ck_assert_int_eq(qmb_step(&m0, &d0, &in), QMB_OK);
  const qmb_real dx = d.x[0].p[0] - d0.x[0].p[0], dy = d.x[0].p[1] - d0.x[0].p[1];
  const qmb_real dz = d.x[0].p[2] - d0.x[0].p[2];
  ck_assert_msg(dx > (qmb_real)1e-3 && dz > (qmb_real)1e-3, "dx %g dz %g", (double)dx, (double)dz);
  ck_assert_msg(QMB_FABS(dy) < (qmb_real)0.2 * dx, "dy %g dx %g", (double)dy, (double)dx);
  ck_assert(all_finite(&m, &d));
}
END_TEST

/* the no-support rule without a root accelerometer (no IMU on the root, an
 * IMU without one, a sample not valid): the lifted robot is flagged after
 * support_gap all the same and stays finite; a robot lying on its back is
 * not released after support_gap of loaded feet (it is tilted) */
START_TEST(test_no_support_without_acc) {
  qmb_model m;
  qmb_real enc[12];
  qmb_input in;
  for (int v = 0; v < 3; v++) {
    tm_biped(&m);
    if (v == 0) m.nimu = 0;
    if (v == 1) m.imu[0].has_acc = 0;
    tm_biped_stand(&m, &d, enc);
    for (int k = 0; k < 200; k++) { /* 1 s */
      tm_biped_input(&in, enc, 0, 0);
      in.imu[0].acc_valid = v == 2 ? 0 : 1;
      (void)qmb_step(&m, &d, &in);
      if (k < 80) ck_assert(!(d.faults & QMB_FAULT_NO_SUPPORT));
    }
    ck_assert_msg(d.faults & QMB_FAULT_NO_SUPPORT, "variant %d", v);
    ck_assert(all_finite(&m, &d));
    ck_assert(qmb_v3_norm(d.x[0].v) < 1);
  }
  tm_biped(&m);
  m.opt.support_gap = (qmb_real)0.02; /* 4 steps */
  tm_biped_stand(&m, &d, enc);
  for (int k = 0; k < 10; k++) {
    tm_biped_input(&in, enc, 30, 30);
    in.imu[0].acc[0] = (qmb_real)9.81;
    in.imu[0].acc[2] = 0;
    (void)qmb_step(&m, &d, &in);
    ck_assert(d.faults & QMB_FAULT_NO_SUPPORT);
  }
  ck_assert(d.supported > m.opt.support_gap);
  ck_assert(all_finite(&m, &d));
}
END_TEST

/* loaded feet under a robot whose accelerometer says it lies on its back
 * (gravity along the torso's x): the contradiction must not be learnt as an
 * accelerometer bias that hides the fall. The bias estimates stay within 10
 * times their prior std (QMB_FAULT_BIAS when held there), the no-support
 * rule stays latched for all of 2 s (the default support_gap is 0.5 s), and
 * everything stays finite. */
START_TEST(test_lying_bias_bound) {
  TM_BIPED_STANDING(m, d, enc, in);
  const double la = 10 * (double)m.opt.acc_bias_std0, lg = 10 * (double)m.opt.gyro_bias_std0;
  int bias_flag = 0;
  for (int k = 0; k < 400; k++) {
    tm_biped_input(&in, enc, 30, 30);
    in.imu[0].acc[0] = (qmb_real)9.81;
    in.imu[0].acc[2] = 0;
    (void)qmb_step(&m, &d, &in);
    ck_assert_msg(d.faults & QMB_FAULT_NO_SUPPORT, "step %d: released", k);
    bias_flag |= (d.faults & QMB_FAULT_BIAS) != 0;
    for (int i = 0; i < 3; i++) {
      ck_assert_msg(fabs((double)d.acc_bias[i]) <= la * (1 + 1e-6), "step %d acc bias %d: %g", k, i,
                    (double)d.acc_bias[i]);
      ck_assert(fabs((double)d.gyro_bias[i]) <= lg * (1 + 1e-6));
    }
    ck_assert(all_finite(&m, &d));
  }
  ck_assert(bias_flag);
  ck_assert(d.supported > m.opt.support_gap);
}
END_TEST

/* a gyro axis that reads 0.5 rad/s (2.5 times the bias bound, 10 times
 * gyro_bias_std0) while both feet are loaded and the joints still: its bias
 * estimate goes to the bound, the axis is then rejected (QMB_FAULT_GYRO and
 * QMB_FAULT_BIAS on every later step, QMB_WARN_INPUT), and the torso stays
 * upright within what the estimate took in before (measured 0.77 degrees;
 * 100 degrees and more when the axis still counted). The axis stays
 * rejected and flagged when it reads well again (nothing updates its bias)
 * until qmb_reset. */
START_TEST(test_gyro_beyond_bound_rejected) {
  TM_BIPED_STANDING(m, d, enc, in);
  const double lg = 10 * (double)m.opt.gyro_bias_std0;
  int first = -1;
  qmb_status st = QMB_OK;
  for (int k = 0; k < 1200; k++) {
    tm_biped_input(&in, enc, 30, 30);
    in.imu[0].gyro[0] = (qmb_real)(k < 1000 ? 0.5 : 0);
    st = qmb_step(&m, &d, &in);
    ck_assert_int_ge(st, 0);
    const int at = (d.faults & QMB_FAULT_BIAS) && (d.faults & QMB_FAULT_GYRO);
    if (first < 0 && at) first = k;
    if (first >= 0) {
      ck_assert_msg(at, "step %d: not flagged (first at %d)", k, first);
      ck_assert_int_eq(st, QMB_WARN_INPUT);
    }
    ck_assert(fabs((double)d.gyro_bias[0]) <= lg * (1 + 1e-6));
    ck_assert(all_finite(&m, &d));
  }
  ck_assert_msg(first >= 0 && first < 400, "first flagged at step %d", first);
  /* upright: the torso's z axis within 2 degrees of the vertical */
  qmb_real ez[3] = {0, 0, 1}, z[3];
  qmb_quat_rotate(z, d.x[0].q, ez);
  ck_assert_msg(z[2] > cos(2 * 3.14159265 / 180), "tilt %g deg",
                acos((double)z[2]) * 180 / 3.14159265);
  tm_biped_stand(&m, &d, enc);
  tm_biped_input(&in, enc, 30, 30);
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_OK);
  ck_assert(!(d.faults & (QMB_FAULT_BIAS | QMB_FAULT_GYRO)));
  /* an estimate within 5 % of the bound is held there: flagged and rejected
   * although it never crossed it (the gyro reads just that bias) */
  d.gyro_bias[1] = (qmb_real)(0.97 * lg);
  tm_biped_input(&in, enc, 30, 30);
  in.imu[0].gyro[1] = d.gyro_bias[1];
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_WARN_INPUT);
  ck_assert((d.faults & QMB_FAULT_BIAS) && (d.faults & QMB_FAULT_GYRO));
}
END_TEST

/* the biped with a 3-axis gyro standing still, its vertical axis reading a
 * bias b; steps n samples, returns the error of the vertical bias estimate */
static double still_bias_error(qmb_model *m, qmb_data *dd, double b, int n) {
  qmb_real enc[12];
  m->imu[0].gyro_axes = 7;
  tm_biped_stand(m, dd, enc);
  qmb_input in;
  for (int k = 0; k < n; k++) {
    tm_biped_input(&in, enc, 30, 30);
    in.imu[0].gyro_valid = 7;
    in.imu[0].gyro[2] = (qmb_real)b;
    ck_assert_int_ge(qmb_step(m, dd, &in), 0);
    ck_assert(all_finite(m, dd));
  }
  return (double)dd->gyro_bias[2] - b;
}

/* standing still, the root's vertical rate is 0 (opt.still_rate): a
 * vertical gyro learns its bias from it, within 2e-4 rad/s in 1 s (measured
 * 2.7e-5 off, std 1.1e-3); the contacts alone teach it more slowly
 * (measured 1.9e-4 off, std 2.9e-3) */
START_TEST(test_standstill_teaches_vertical_bias) {
  qmb_model m;
  tm_biped(&m);
  const double e = still_bias_error(&m, &d, 0.01, 200);
  ck_assert_msg(fabs(e) < 2e-4, "bias error %g", e);
  ck_assert_int_eq((int)d.count.still, 199); /* from the touchdown at the first step on */
  ck_assert_int_eq((int)d.count.bg_frozen, 0);
  const double sd = sqrt((double)d.Pc[(QMB_CM_BG + 2) * QMB_NC + QMB_CM_BG + 2]);
  ck_assert_msg(sd < 1.5e-3, "bias std %g", sd);
  tm_biped(&m);
  m.opt.still_rate = 0; /* off: the contacts alone */
  const double e0 = still_bias_error(&m, &d, 0.01, 200);
  const double sd0 = sqrt((double)d.Pc[(QMB_CM_BG + 2) * QMB_NC + QMB_CM_BG + 2]);
  ck_assert_msg(fabs(e0) > 4 * fabs(e) && sd0 > 2 * sd, "without: %g (std %g), with: %g (std %g)",
                e0, sd0, e, sd);
  ck_assert_int_eq((int)d.count.still, 0);
  /* a gyro reading a turn far beyond standing still (0.5 rad/s: 2.5 x the
   * bias bound) is not taught by it while it contradicts it by more than 5
   * sigma (the robot may be turned unseen, or the gyro is broken): of the 49
   * supported steps, measured 31 (27 in the float build) take the update,
   * all 49 without the gate */
  tm_biped(&m);
  (void)still_bias_error(&m, &d, 0.5, 50);
  ck_assert_msg(d.count.still < 45, "standstill updates %lu", d.count.still);
}
END_TEST

/* moving (here: a joint turned by 2 * still_enc, then a lift-off), the
 * vertical gyro bias is a consider state for gyro_bias_hold_time: its
 * estimate stays bit for bit while the gyro reads another bias and its
 * variance only grows by the bias walk; standing still again it is learnt */
START_TEST(test_vertical_bias_held_while_moving) {
  qmb_model m;
  tm_biped(&m);
  (void)still_bias_error(&m, &d, 0.01, 200);
  const qmb_real b0 = d.gyro_bias[2];
  qmb_real enc[12];
  tm_biped_stand(&m, &d, enc); /* (the encoders; d is reset below) */
  tm_biped(&m);
  (void)still_bias_error(&m, &d, 0.01, 200);
  ck_assert(d.gyro_bias[2] == b0);
  ck_assert(d.bg_axis == 2 && !(d.bg_hold > 0));
  const int gi = (QMB_CM_BG + 2) * QMB_NC + QMB_CM_BG + 2;
  qmb_input in;
  const int nhold = (int)(m.opt.gyro_bias_hold_time / (qmb_real)0.005);
  for (int k = 0; k < nhold + 200; k++) {
    tm_biped_input(&in, enc, k >= 50 && k < 60 ? 0 : 30, 30); /* a lift-off at 50 */
    in.imu[0].gyro_valid = 7;
    in.imu[0].gyro[2] = (qmb_real)0.02;
    if (k == 0) in.enc[0] += 2 * m.opt.still_enc; /* the left hip turns */
    const qmb_real v0 = d.Pc[gi];
    ck_assert_int_ge(qmb_step(&m, &d, &in), 0);
    ck_assert(all_finite(&m, &d));
    const int held = k < 50 + nhold; /* from the lift-off's step on */
    if (held) {
      ck_assert_msg(d.gyro_bias[2] == b0, "step %d: bias %g", k, (double)d.gyro_bias[2]);
      ck_assert_msg(d.Pc[gi] >= v0, "step %d: variance %g < %g", k, (double)d.Pc[gi], (double)v0);
      ck_assert(d.bg_hold > 0 || k == 50 + nhold - 1);
    }
  }
  ck_assert_int_ge((int)d.count.bg_frozen, 50 + nhold - 1);
  /* standing still again: learnt (towards the new reading, at the rate its
   * small variance allows) */
  ck_assert_msg(d.gyro_bias[2] > b0 + (qmb_real)3e-3, "bias %g", (double)d.gyro_bias[2]);
  /* an IMU mounted on its side (its x axis up) holds its x axis */
  tm_biped(&m);
  const qmb_real s = (qmb_real)0.70710678118654752;
  const qmb_real qy[4] = {s, 0, -s, 0}; /* -90 degrees about y: sensor x = body z */
  qmb_la_copy(m.imu[0].quat, qy, 4);
  (void)still_bias_error(&m, &d, 0, 2);
  ck_assert_int_eq(d.bg_axis, 0);
}
END_TEST

int main(void) {
  const check_test tests[] = {{test_null_and_init, 1},
                              {test_standstill_teaches_vertical_bias, 1},
                              {test_vertical_bias_held_while_moving, 1},
                              {test_lying_bias_bound, 1},
                              {test_gyro_beyond_bound_rejected, 1},
                              {test_configuration_mismatch, 1},
                              {test_model_remembered, 1},
                              {test_gap_predicted, 1},
                              {test_rates_robust_to_time, 1},
                              {test_absurd_state_repaired, 1},
                              {test_capacity_and_model_errors, 1},
                              {test_bad_dt_leaves_state, 1},
                              {test_bad_sensor_values_skipped, 1},
                              {test_set_body_checks, 1},
                              {test_non_spd_inside, 1},
                              {test_fuzz_never_nan, 2},
                              {test_no_support, 1},
                              {test_baseline_com, 1},
                              {test_reset_checks, 1},
                              {test_accessor_checks, 1},
                              {test_set_root_with_cov, 1},
                              {test_input_counts, 1},
                              {test_fsr_counts, 1},
                              {test_one_foot_repairs, 1},
                              {test_posfix_axes, 1},
                              {test_no_support_without_acc, 1}};
  return CHECK_RUN_TABLE("step", "core", 60, tests);
}
