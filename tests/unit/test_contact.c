/* test_contact.c - stance detection, anchors as uncertain states, zero
 * tracking of the force sensors, stuck contacts, slip detection, double
 * support, force-sensor readings. */
#include "qmb_project.h"
#include "test_util.h"

static qmb_data d;

/* the standing biped's encoders with the left foot lifted by bending the
 * hip, knee and ankle by lift (rad); the sole stays level */
static void lift_left(qmb_real enc[12], qmb_real lift) {
  enc[2] -= lift;
  enc[3] += 2 * lift;
  enc[4] -= lift;
}

START_TEST(test_anchor_and_release) {
  qmb_model m;
  tm_biped(&m);
  ck_assert_int_eq(qmb_model_check(&m), QMB_OK);
  qmb_real enc[12];
  tm_biped_stand(&m, &d, enc);
  qmb_input in;
  /* no load: no contact */
  tm_biped_input(&in, enc, 0, 0);
  ck_assert_int_ge(qmb_step(&m, &d, &in), 0);
  ck_assert(!d.contact_active[0] && !d.contact_active[1]);
  /* left foot loaded: touchdown; anchor = the sole as estimated */
  qmb_real sole[3], sq[4];
  qmb_contact_sole(&m, &d, 0, sole, sq);
  tm_biped_input(&in, enc, 30, 0);
  ck_assert_int_ge(qmb_step(&m, &d, &in), 0);
  ck_assert(d.contact_active[0] && !d.contact_active[1]);
  ck_assert_uint_eq(d.count.touchdowns, 1);
  /* (the projection of the touchdown step moves it a little: it is a state) */
  ck_assert(fabs(d.anchor_pos[0][0] - sole[0]) < 1e-4 && fabs(d.anchor_pos[0][1] - sole[1]) < 1e-4);
  ck_assert(fabs(d.anchor_pos[0][2]) < 1e-6);
  ck_assert(fabs(d.anchor_quat[0][1]) < 1e-6 && fabs(d.anchor_quat[0][2]) < 1e-6);
  ck_assert(d.nrow_pos == 6 * 6); /* the new anchor constrains from the next step on */
  ck_assert_int_ge(qmb_step(&m, &d, &in), 0);
  ck_assert(d.nrow_pos == 6 * 6 + 6);
  ck_assert(d.nrow_vel == 6 * 6 + 6);
  /* the anchor is a state: its rows in the common mode are in use */
  const int a0 = QMB_CM_ANCHOR(0);
  ck_assert(d.Pc[a0 * QMB_NC + a0] > 0 && d.Pc[(a0 + 5) * QMB_NC + a0 + 5] > 0);
  ck_assert(d.Pc[QMB_CM_ANCHOR(1) * QMB_NC + QMB_CM_ANCHOR(1)] == 0);
  /* load between the thresholds: held (hysteresis) */
  tm_biped_input(&in, enc, 7, 7);
  ck_assert_int_ge(qmb_step(&m, &d, &in), 0);
  ck_assert(d.contact_active[0] && !d.contact_active[1]);
  /* below the lift-off threshold: released, its rows zero */
  tm_biped_input(&in, enc, 2, 7);
  ck_assert_int_ge(qmb_step(&m, &d, &in), 0);
  ck_assert(!d.contact_active[0] && !d.contact_active[1]);
  ck_assert_uint_eq(d.count.liftoffs, 1);
  ck_assert(d.nrow_pos == 6 * 6);
  for (int i = 0; i < QMB_NC; i++) ck_assert(d.Pc[a0 * QMB_NC + i] == 0);
  /* an invalid force sensor holds the state */
  tm_biped_input(&in, enc, 30, 30);
  in.fsr_valid[1] = 0;
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_WARN_INPUT);
  ck_assert(d.faults & QMB_FAULT_FSR);
  ck_assert(!d.contact_active[0] && d.contact_active[1]);
  /* thresholds are fractions of the weight: a robot twice as heavy needs
   * twice the load */
  for (int b = 0; b < m.nbody; b++) m.body[b].mass *= 2;
  tm_biped_stand(&m, &d, enc);
  tm_biped_input(&in, enc, 15, 15);
  ck_assert_int_ge(qmb_step(&m, &d, &in), 0);
  ck_assert(!d.contact_active[0] && !d.contact_active[1]);
  tm_biped_input(&in, enc, 25, 25);
  ck_assert_int_ge(qmb_step(&m, &d, &in), 0);
  ck_assert(d.contact_active[0] && d.contact_active[1]);
}
END_TEST

/* while a foot is anchored its estimate drifts no more than the anchor's
 * slip model allows (2 mm/sqrt(s): 2.8 mm in 2 s), even though the torso's
 * accelerometer reads a wrong acceleration (0.2 m/s^2: 0.4 m in 2 s) */
START_TEST(test_anchor_holds_foot) {
  TM_BIPED_STANDING(m, d, enc, in);
  tm_biped_input(&in, enc, 30, 30);
  ck_assert_int_ge(qmb_step(&m, &d, &in), 0);
  qmb_real a0[3];
  qmb_la_copy(a0, d.anchor_pos[0], 3);
  for (int k = 0; k < 400; k++) {
    tm_biped_input(&in, enc, 30, 30);
    in.imu[0].acc[0] = (qmb_real)0.2; /* biased accelerometer */
    qmb_status st = qmb_step(&m, &d, &in);
    ck_assert_int_ge(st, 0);
    ck_assert(!(d.faults & (QMB_FAULT_POS_PROJ | QMB_FAULT_VEL_PROJ | QMB_FAULT_SLIP)));
  }
  qmb_real sole[3], sq[4];
  qmb_contact_sole(&m, &d, 0, sole, sq);
  for (int i = 0; i < 3; i++)
    ck_assert_msg(fabs(sole[i] - a0[i]) < 5e-3, "sole drift %g", sole[i] - a0[i]);
  /* without constraints the same 2 s would move the torso by ~0.4 m */
  ck_assert_msg(fabs(d.x[0].p[0]) < 0.01, "torso moved %g", (double)d.x[0].p[0]);
}
END_TEST

/* per-cell zero offsets (+3 N a cell: 12 N, above the 10 N touchdown):
 * the foot lifts while its sensors read the offsets only; the kinematics
 * releases it (flagged), its zeros converge on the offsets while it is in
 * the air, it does not touch down in the air, and after it is back on the
 * floor the next lift is a clean one (by its load, no fault) */
static void lift_cycle(qmb_model *m, qmb_real *enc, qmb_input *in, int steps, int up, int down,
                       qmb_real offset, unsigned *faults) {
  for (int k = 0; k < steps; k++) {
    qmb_real e[12], h = 0;
    qmb_la_copy(e, enc, 12);
    if (up == 0)
      h = 0;
    else if (k < up)
      h = (qmb_real)k / (qmb_real)up;
    else if (k < steps - down)
      h = 1;
    else
      h = (qmb_real)(steps - k) / (qmb_real)down;
    lift_left(e, (qmb_real)0.4 * h);
    const int in_air = h > 0;
    tm_biped_input(in, e, in_air ? 0 : 30, 30);
    for (int c = 0; c < 4; c++) in->fsr[c] += offset;
    ck_assert_int_ge(qmb_step(m, &d, in), 0);
    *faults |= d.faults;
    if (k > up + 30 && k < steps - down)
      ck_assert_msg(!d.contact_active[0], "step %d: touchdown in the air", k);
  }
}

START_TEST(test_zero_tracking_converges) {
  TM_BIPED_STANDING(m, d, enc, in);
  unsigned f = 0;
  tm_biped_input(&in, enc, 30, 30);
  ck_assert_int_ge(qmb_step(&m, &d, &in), 0);
  /* first lift: 0.1 s up, 2 s in the air, 0.1 s down */
  lift_cycle(&m, enc, &in, 440, 20, 20, 3, &f);
  lift_cycle(&m, enc, &in, 10, 0, 0, 3, &f); /* standing */
  ck_assert(f & QMB_FAULT_CONTACT);          /* the stuck contact was released and flagged */
  for (int c = 0; c < 4; c++)
    ck_assert_msg(fabs(d.fsr_zero[c] - 3) < 0.05, "zero %g", d.fsr_zero[c]);
  for (int c = 4; c < 8; c++) ck_assert(d.fsr_zero[c] == 0); /* the loaded foot: untouched */
  ck_assert(d.contact_active[0]);                            /* back on the floor */
  /* second lift: the load says it, no fault */
  f = 0;
  lift_cycle(&m, enc, &in, 300, 20, 20, 3, &f);
  lift_cycle(&m, enc, &in, 10, 0, 0, 3, &f);
  ck_assert(!(f & QMB_FAULT_CONTACT));
  ck_assert(fabs(d.contact_force[0] - 30) < 0.2); /* loaded again, the offset removed */
}
END_TEST

/* a contact whose force sensors stay loaded while the kinematics lifts the
 * foot: released and flagged within 0.5 s, never held silently; and the
 * foot, still up, does not touch down again on its sensors alone */
START_TEST(test_stuck_contact_flagged) {
  TM_BIPED_STANDING(m, d, enc, in);
  tm_biped_input(&in, enc, 30, 30);
  ck_assert_int_ge(qmb_step(&m, &d, &in), 0);
  ck_assert(d.contact_active[0] && d.contact_active[1]);
  int flagged = -1, released = -1;
  for (int k = 0; k < 200; k++) {
    qmb_real e[12];
    qmb_la_copy(e, enc, 12);
    lift_left(e, (qmb_real)(0.4 * (k < 20 ? k / 20.0 : 1.0))); /* lifted over 0.1 s */
    tm_biped_input(&in, e, 30, 30);                            /* the left sensors stuck */
    ck_assert_int_ge(qmb_step(&m, &d, &in), 0);
    if (flagged < 0 && (d.faults & QMB_FAULT_CONTACT)) flagged = k;
    if (flagged >= 0 && released < 0 && !d.contact_active[0]) released = k;
    if (released >= 0) ck_assert_msg(!d.contact_active[0], "down again at step %d", k);
  }
  ck_assert_msg(flagged >= 0 && flagged * 0.005 < 0.5, "flagged at step %d", flagged);
  ck_assert_msg(released >= 0 && released < 150, "released at step %d", released);
  ck_assert(d.count.stuck > 0);
  ck_assert_uint_eq(d.count.touchdowns, 2); /* the two at the start only */
}
END_TEST

/* a loaded foot that slides (its kinematics moves it 2.4 cm sideways in
 * 0.05 s, 0.5 m/s, while the other foot and the IMU hold the torso) is
 * re-anchored and flagged; a foot that stands still is not */
START_TEST(test_slip_detected) {
  TM_BIPED_STANDING(m, d, enc, in);
  for (int k = 0; k < 400; k++) {
    tm_biped_input(&in, enc, 30, 30);
    ck_assert_int_ge(qmb_step(&m, &d, &in), 0);
    ck_assert_msg(!(d.faults & QMB_FAULT_SLIP), "slip on a still foot at step %d", k);
  }
  ck_assert(d.count.slips == 0);
  qmb_real q[4];
  const qmb_state torso0 = d.x[0];
  for (int k = 0; k < 40; k++) {
    /* right hip roll: the right foot swings out, flat on the floor */
    qmb_real e[12];
    qmb_la_copy(e, enc, 12);
    qmb_real r = (qmb_real)(0.08 * (k < 10 ? k / 10.0 : 1.0));
    e[6 + 1] -= r;
    e[6 + 5] += r;
    tm_biped_input(&in, e, 30, 30);
    ck_assert_int_ge(qmb_step(&m, &d, &in), 0);
  }
  ck_assert_msg(d.count.slips > 0, "no slip detected");
  /* the anchor followed the foot */
  qmb_real right[3];
  qmb_contact_sole(&m, &d, 1, right, q);
  ck_assert(fabs(d.anchor_pos[1][1] - right[1]) < 0.005);
  /* the torso stayed where the left foot holds it */
  for (int i = 0; i < 3; i++)
    ck_assert_msg(fabs(d.x[0].p[i] - torso0.p[i]) < 0.001, "torso moved %g",
                  (double)(d.x[0].p[i] - torso0.p[i]));
  ck_assert(fabs(d.anchor_pos[0][1] - 0.05) < 0.001);
}
END_TEST

/* the compliances of contact c's motion rows: linear, angular about the
 * horizontal axes and about the vertical */
static void motion_comp(const qmb_model *m, qmb_data *dd, int c, double comp[3]) {
  int nrow = 0;
  const int nblk = qmb_constraint_vel(m, dd, &nrow, 0);
  comp[0] = comp[1] = comp[2] = -1;
  for (int k = 0; k < nblk; k++) {
    const qmb_block *bk = &dd->scratch.blk[k];
    if (bk->contact != c) continue;
    if (bk->kind == QMB_KIND_CVEL) {
      for (int i = 1; i < 3; i++) ck_assert(bk->comp[i] == bk->comp[0]);
      comp[0] = (double)bk->comp[0];
    } else if (bk->kind == QMB_KIND_CANG) {
      ck_assert(bk->comp[1] == bk->comp[0]);
      comp[1] = (double)bk->comp[0];
      comp[2] = (double)bk->comp[2];
    }
  }
}

/* a foot that slipped has its motion rows opt.slip_soften_vel and
 * opt.slip_soften_angvel times softer for opt.slip_soften_time, then as
 * before; a lift-off ends it; the other foot is untouched; factors of 1 are
 * the old behaviour */
START_TEST(test_slip_softens_motion_rows) {
  TM_BIPED_STANDING(m, d, enc, in);
  if (_i == 1) m.opt.slip_soften_vel = m.opt.slip_soften_angvel = 1;
  ck_assert_int_eq(qmb_model_check(&m), QMB_OK);
  const double nominal[3] = {(double)m.opt.comp_contact_vel, (double)m.opt.comp_contact_angvel,
                             (double)m.opt.comp_contact_angvel_yaw};
  const double fv = (double)m.opt.slip_soften_vel, fa = (double)m.opt.slip_soften_angvel;
  const double f[3] = {fv, fa, fa};
  ck_assert(_i == 1 || (fv > 1 && fa > 1));
  for (int k = 0; k < 200; k++) {
    tm_biped_input(&in, enc, 30, 30);
    ck_assert_int_ge(qmb_step(&m, &d, &in), 0);
  }
  double comp[3];
  motion_comp(&m, &d, 1, comp);
  for (int i = 0; i < 3; i++) ck_assert(comp[i] == nominal[i]);
  /* the right foot slides out (as in test_slip_detected) until it slips */
  qmb_real e[12];
  qmb_la_copy(e, enc, 12);
  int k = 0;
  for (; k < 40 && d.count.slips == 0; k++) {
    qmb_real r = (qmb_real)(0.08 * (k < 10 ? k / 10.0 : 1.0));
    qmb_la_copy(e, enc, 12);
    e[6 + 1] -= r;
    e[6 + 5] += r;
    tm_biped_input(&in, e, 30, 30);
    ck_assert_int_ge(qmb_step(&m, &d, &in), 0);
  }
  ck_assert_msg(d.count.slips > 0, "no slip");
  ck_assert(d.faults & QMB_FAULT_SLIP);
  motion_comp(&m, &d, 1, comp);
  for (int i = 0; i < 3; i++)
    ck_assert_msg(fabs(comp[i] - f[i] * nominal[i]) <= TOL(1e-12, 1e-6) * f[i] * nominal[i],
                  "row %d: %.17g, not %.17g", i, comp[i], f[i] * nominal[i]);
  motion_comp(&m, &d, 0, comp);
  for (int i = 0; i < 3; i++) ck_assert(comp[i] == nominal[i]);
  /* it ends after slip_soften_time (the foot now still where it slid to) */
  const int n_soft = (int)(m.opt.slip_soften_time / (qmb_real)0.005 + 0.5);
  for (int j = 0; j < n_soft + 1; j++) {
    tm_biped_input(&in, e, 30, 30);
    ck_assert_int_ge(qmb_step(&m, &d, &in), 0);
    motion_comp(&m, &d, 1, comp);
    const int soft = comp[1] != nominal[1];
    if (d.faults & QMB_FAULT_SLIP) break; /* (a slip again: the test restarts nothing) */
    if (_i == 0 && j < n_soft - 2) ck_assert_msg(soft, "soft ended early at %d", j);
    if (j == n_soft) ck_assert_msg(!soft, "still soft after %d steps", j);
  }
  motion_comp(&m, &d, 1, comp);
  for (int i = 0; i < 3; i++) ck_assert(comp[i] == nominal[i]);
  /* a lift-off ends it at once */
  if (_i == 0) {
    d.slip_soft[1] = m.opt.slip_soften_time;
    tm_biped_input(&in, e, 30, 0);
    ck_assert_int_ge(qmb_step(&m, &d, &in), 0);
    ck_assert(!d.contact_active[1]);
    ck_assert(d.slip_soft[1] == 0);
  }
}
END_TEST

/* 50 steps standing on both loaded feet: both anchored */
static void stand_loaded(const qmb_model *m, const qmb_real enc[12], qmb_input *in) {
  for (int k = 0; k < 50; k++) {
    tm_biped_input(in, enc, 30, 30);
    ck_assert_int_ge(qmb_step(m, &d, in), 0);
  }
  ck_assert(d.contact_active[0] && d.contact_active[1]);
}

/* the slip gate's statistic from the factor: the one-pass bound is
 * |L_k^T lambda_k|^2 and at least the exact leave-one-out chi^2
 * lambda_k^T ((A^-1)_kk)^-1 lambda_k, which the gate gets when the bound
 * exceeds it; both against a dense inverse of L L^T, with the right anchor
 * 0, 2 and 6 mm off its foot */
START_TEST(test_slip_chi2_exact) {
  TM_BIPED_STANDING(m, d, enc, in);
  stand_loaded(&m, enc, &in);
  d.anchor_pos[1][1] += (qmb_real)(_i == 0 ? 0 : _i == 1 ? 0.002 : 0.006);
  int nrow = 0;
  const int nblk = qmb_constraint_pos(&m, &d, &nrow, 1);
  d.scratch.drop = 0;
  ck_assert_int_eq(qmb_prj_linearize(&m, &d, nblk, nrow), 0);
  const qmb_scratch *s = &d.scratch;
  static double L[QMB_MAX_ROWS][QMB_MAX_ROWS], Ai[QMB_MAX_ROWS][QMB_MAX_ROWS];
  for (int i = 0; i < nrow; i++) {
    for (int j = 0; j < nrow; j++) L[i][j] = (j >= s->first[i] && j <= i) ? s->A[AT(i, j)] : 0;
  }
  for (int c = 0; c < nrow; c++) {
    double y[QMB_MAX_ROWS];
    for (int i = 0; i < nrow; i++) {
      double t = i == c;
      for (int k = 0; k < i; k++) t -= L[i][k] * y[k];
      y[i] = t / L[i][i];
    }
    for (int i = nrow - 1; i >= 0; i--) {
      double t = y[i];
      for (int k = i + 1; k < nrow; k++) t -= L[k][i] * Ai[k][c];
      Ai[i][c] = t / L[i][i];
    }
  }
  int ncb = 0;
  double worst = 0;
  for (int k = 0; k < nblk; k++) {
    const qmb_block *bk = &s->blk[k];
    if (bk->contact < 0 || bk->kind != QMB_KIND_CPOS) continue;
    const int r0 = bk->row0, nr = bk->nrow;
    double bound = 0;
    for (int col = 0; col < nrow; col++) {
      double v = 0;
      for (int i = 0; i < nr; i++) v += L[r0 + i][col] * s->lam[r0 + i];
      bound += v * v;
    }
    /* (A^-1)_kk^-1 lambda_k by Gaussian elimination of the small block */
    double M[3][4];
    for (int i = 0; i < nr; i++) {
      for (int j = 0; j < nr; j++) M[i][j] = Ai[r0 + i][r0 + j];
      M[i][3] = s->lam[r0 + i];
    }
    for (int p = 0; p < nr; p++) {
      for (int i = p + 1; i < nr; i++) {
        const double f = M[i][p] / M[p][p];
        for (int j = p; j < 4; j++) M[i][j] -= f * M[p][j];
      }
    }
    double z[3], exact = 0;
    for (int i = nr - 1; i >= 0; i--) {
      double t = M[i][3];
      for (int j = i + 1; j < nr; j++) t -= M[i][j] * z[j];
      z[i] = t / M[i][i];
    }
    for (int i = 0; i < nr; i++) exact += s->lam[r0 + i] * z[i];
    const double tb = (double)qmb_prj_contact_chi2(&d, bk, nrow, (qmb_real)1e30);
    const double te = (double)qmb_prj_contact_chi2(&d, bk, nrow, 0);
    ck_assert_msg(fabs(tb - bound) <= TOL(1e-9, 1e-3) * bound + 1e-12, "block %d bound %g vs %g", k,
                  tb, bound);
    ck_assert_msg(fabs(te - exact) <= TOL(1e-7, 1e-2) * exact + 1e-12, "block %d chi2 %g vs %g", k,
                  te, exact);
    ck_assert(bound >= exact * (1 - TOL(1e-9, 1e-3)));
    if (bk->contact == 1 && exact > worst) worst = exact;
    ncb++;
  }
  ck_assert_int_ge(ncb, 2);
  /* the displaced anchor's statistic grows with its displacement (past the
   * gate at 6 mm) */
  if (_i == 2) ck_assert_msg(worst > m.opt.slip_gate, "chi2 %g", worst);
  if (_i == 0) ck_assert_msg(worst < m.opt.slip_gate, "chi2 %g", worst);
}
END_TEST

/* A slipped contact's rows leave the factored system without a new
 * factorisation (qmb_project_drop.c): the position and the motion
 * projections with them taken out equal those without that contact, mean
 * and covariances (all but the anchor's own common-mode states, which the
 * re-anchoring sets afterwards) */
static qmb_data d_ref;

static void expect_same_projection(const qmb_data *a, const qmb_data *b, int nbody, int anchor,
                                   double tol) {
  for (int k = 0; k < nbody; k++) {
    const qmb_state *x = &a->x[k], *y = &b->x[k];
    for (int i = 0; i < 3; i++) {
      ck_assert_msg(fabs(x->p[i] - y->p[i]) < tol, "body %d p %g", k, x->p[i] - y->p[i]);
      ck_assert_msg(fabs(x->v[i] - y->v[i]) < tol, "body %d v %g", k, x->v[i] - y->v[i]);
      ck_assert_msg(fabs(x->w[i] - y->w[i]) < tol, "body %d w %g", k, x->w[i] - y->w[i]);
    }
    for (int i = 0; i < 4; i++) ck_assert_msg(fabs(x->q[i] - y->q[i]) < tol, "body %d q", k);
    for (int i = 0; i < QMB_NX * QMB_NX; i++) {
      const double s = fabs(b->N[k][i]) + 1e-12;
      ck_assert_msg(fabs(a->N[k][i] - b->N[k][i]) < tol * s * 1e3 + tol * 1e-3,
                    "body %d N[%d] %g %g", k, i, a->N[k][i], b->N[k][i]);
    }
  }
  const int a0 = QMB_CM_ANCHOR(anchor);
  for (int i = 0; i < QMB_NC; i++) {
    for (int j = 0; j < QMB_NC; j++) {
      if ((i >= a0 && i < a0 + 6) || (j >= a0 && j < a0 + 6)) continue;
      const double u = a->Pc[i * QMB_NC + j], v = b->Pc[i * QMB_NC + j];
      ck_assert_msg(fabs(u - v) < tol * (fabs(v) * 1e3 + 1e-3), "Pc[%d][%d] %g %g", i, j, u, v);
    }
  }
}

START_TEST(test_slip_drop_exact) {
  TM_BIPED_STANDING(m, d, enc, in);
  stand_loaded(&m, enc, &in);
  qmb_model m0 = m;
  m0.opt.slip_gate = 0;
  const double tol = TOL(1e-9, 2e-4);
  static qmb_data d0;
  d0 = d;
  for (int t = 0; t < 3; t++) {
    /* position: the right anchor 3 cm off its foot; motion: the right leg
     * swinging about its hip at 2 rad/s (hip roll rate, bodies' angular and
     * linear velocities alike: the foot slides at ~0.6 m/s); position again
     * with the left anchor off (its rows sit before the right contact's
     * and the right leg's, which are factored again) */
    const int proj = t == 1, c = t == 2 ? 0 : 1;
    d = d0;
    if (proj == 0) {
      d.anchor_pos[c][1] += (qmb_real)0.03;
    } else {
      const qmb_real w[3] = {2, 0, 0};
      qmb_real hip[3];
      qmb_quat_rotate(hip, d.x[0].q, m.joint[3].pos_parent);
      for (int i = 0; i < 3; i++) hip[i] += d.x[0].p[i];
      d.enc_rate[6 + 1] = 2;
      for (int b = 4; b < 7; b++) {
        qmb_real r[3];
        for (int i = 0; i < 3; i++) r[i] = d.x[b].p[i] - hip[i];
        qmb_la_copy(d.x[b].w, w, 3);
        qmb_v3_cross(d.x[b].v, w, r);
      }
    }
    d_ref = d;
    const unsigned long s0 = d.count.slips;
    ck_assert_int_eq(proj == 0 ? qmb_project_pos(&m, &d) : qmb_project_vel(&m, &d), QMB_OK);
    ck_assert_uint_eq(d.count.slips, s0 + 1);
    ck_assert(d.faults & QMB_FAULT_SLIP);
    ck_assert_int_eq(proj == 0 ? d.nrow_pos : d.nrow_vel, 42);
    d_ref.contact_active[c] = 0;
    ck_assert_int_eq(proj == 0 ? qmb_project_pos(&m0, &d_ref) : qmb_project_vel(&m0, &d_ref),
                     QMB_OK);
    ck_assert_int_eq(proj == 0 ? d_ref.nrow_pos : d_ref.nrow_vel, 42);
    expect_same_projection(&d, &d_ref, m.nbody, c, tol);
    /* the anchor went to the foot */
    qmb_real sole[3], sq[4];
    qmb_contact_sole(&m, &d, c, sole, sq);
    for (int i = 0; i < 3; i++) ck_assert(fabs(d.anchor_pos[c][i] - sole[i]) < 1e-9);
  }
}
END_TEST

/* double support closes a loop through the floor: with compliance the
 * projection is solvable even when the anchors disagree with the kinematics
 * (the anchors move: they are states); without compliance the tiny pivot
 * is reported, and nothing is NaN */
START_TEST(test_double_support) {
  qmb_model m;
  tm_biped(&m);
  m.opt.slip_gate = 0; /* no re-anchoring: this is about the solve */
  qmb_real enc[12];
  tm_biped_stand(&m, &d, enc);
  qmb_input in;
  tm_biped_input(&in, enc, 30, 30);
  ck_assert_int_ge(qmb_step(&m, &d, &in), 0);
  ck_assert(d.contact_active[0] && d.contact_active[1]);
  /* move one anchor: the loop cannot close exactly */
  d.anchor_pos[1][0] += (qmb_real)0.01;
  tm_biped_input(&in, enc, 30, 30);
  qmb_status st = qmb_step(&m, &d, &in);
  ck_assert_int_ge(st, 0);
  ck_assert(!(d.faults & QMB_FAULT_POS_PROJ));
  ck_assert(d.nrow_pos == 48);
  ck_assert(d.res_pos_after < d.res_pos_before);
  ck_assert(d.res_pos_after < 0.01);

  /* hard constraints: 48 rows on 42 degrees of freedom (the anchors' own
   * uncertainty made tiny too) */
  m.opt.comp_joint_pos = m.opt.comp_joint_rot = m.opt.comp_contact_pos = m.opt.comp_contact_rot = 0;
  m.opt.comp_joint_vel = m.opt.comp_joint_angvel = m.opt.comp_contact_vel =
      m.opt.comp_contact_angvel = m.opt.comp_contact_angvel_yaw = 0;
  m.opt.slip_pos = m.opt.slip_z = m.opt.slip_tilt = m.opt.slip_yaw = 0;
  m.opt.enc_noise = 0;
  m.opt.anchor_pos_std0 = m.opt.anchor_rot_std0 = 0;
  for (int c = 0; c < 2; c++) {
    /* anchors known exactly: their rows zero (not in use) */
    const int a0 = QMB_CM_ANCHOR(c);
    for (int i = 0; i < 6; i++) {
      for (int j = 0; j < QMB_NC; j++) d.Pc[(a0 + i) * QMB_NC + j] = d.Pc[j * QMB_NC + a0 + i] = 0;
    }
  }
  tm_biped_input(&in, enc, 30, 30);
  st = qmb_step(&m, &d, &in);
  ck_assert(d.faults & (QMB_FAULT_POS_PROJ | QMB_FAULT_SMALL_PIVOT));
  for (int b = 0; b < m.nbody; b++) {
    ck_assert(qmb_la_finite(d.x[b].p, 3) && qmb_la_finite(d.x[b].q, 4));
    ck_assert(qmb_la_finite(d.x[b].v, 3) && qmb_la_finite(d.x[b].w, 3));
    ck_assert(qmb_la_finite(d.N[b], 144));
  }
  ck_assert(qmb_la_finite(d.Pc, QMB_NC * QMB_NC));
}
END_TEST

/* force-sensor readings: NaN rejected (fault, state held); slightly negative
 * = an offset, accepted; below -fsr_cell_max rejected; at or above
 * fsr_cell_max counted as saturated (fault bit, value clamped) */
START_TEST(test_fsr_readings) {
  qmb_model m;
  tm_biped(&m);
  m.opt.fsr_cell_max = 25;
  qmb_real enc[12];
  tm_biped_stand(&m, &d, enc);
  qmb_input in;
  tm_biped_input(&in, enc, 30, 30);
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_OK);
  ck_assert(d.contact_active[0] && d.contact_active[1]);
  /* NaN */
  tm_biped_input(&in, enc, 0, 30);
  in.fsr[2] = (qmb_real)NAN;
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_WARN_INPUT);
  ck_assert(d.faults & QMB_FAULT_FSR);
  ck_assert(d.contact_active[0]); /* held */
  ck_assert(qmb_finite(d.contact_force[0]));
  /* a small negative offset is data */
  tm_biped_input(&in, enc, 30, 30);
  in.fsr[4] = (qmb_real)-2;
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_OK);
  ck_assert(!(d.faults & QMB_FAULT_FSR));
  /* a reading no offset explains */
  tm_biped_input(&in, enc, 0, 0);
  in.fsr[5] = (qmb_real)-50;
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_WARN_INPUT);
  ck_assert(d.faults & QMB_FAULT_FSR);
  ck_assert(d.contact_active[1]); /* held: its foot's sensors were not all valid */
  /* saturation: flagged, counted as the range, not an input rejection */
  tm_biped_input(&in, enc, 30, 30);
  in.fsr[0] = 40;
  ck_assert_int_eq(qmb_step(&m, &d, &in), QMB_OK);
  ck_assert(d.faults & QMB_FAULT_FSR_SAT);
  ck_assert(fabs(d.contact_force[0] - (7.5 * 3 + 25)) < 1e-9);
}
END_TEST

/* the left foot 2 s in the air (0.1 s up), its cells reading offset each
 * and cell sat (>= 0) reading opt.fsr_cell_max; the faults seen */
static unsigned air_left(qmb_model *m, const qmb_real *enc, qmb_input *in, qmb_real offset,
                         int sat) {
  unsigned f = 0;
  for (int k = 0; k < 420; k++) {
    qmb_real e[12];
    qmb_la_copy(e, enc, 12);
    lift_left(e, (qmb_real)0.4 * (k < 20 ? (qmb_real)k / 20 : 1));
    tm_biped_input(in, e, 0, 30);
    for (int c = 0; c < 4; c++) in->fsr[c] += offset;
    if (sat >= 0) in->fsr[sat] = m->opt.fsr_cell_max;
    ck_assert_int_ge(qmb_step(m, &d, in), 0);
    f |= d.faults;
  }
  return f;
}

/* zero tracking in the air takes no saturated reading: its cell keeps its
 * zero, the others converge on their offsets */
START_TEST(test_zero_tracking_skips_saturated) {
  TM_BIPED_STANDING(m, d, enc, in);
  tm_biped_input(&in, enc, 30, 30);
  ck_assert_int_ge(qmb_step(&m, &d, &in), 0);
  const unsigned f = air_left(&m, enc, &in, 3, 1);
  ck_assert(f & QMB_FAULT_FSR_SAT);
  ck_assert(d.fsr_zero[1] == 0);
  for (int c = 0; c < 4; c++) {
    if (c != 1) ck_assert_msg(fabs(d.fsr_zero[c] - 3) < 0.05, "zero %g", d.fsr_zero[c]);
  }
}
END_TEST

/* a robot with one contact has no other sole to measure its height
 * against: no swing cue, so its sensors' zeros are not learnt in the air
 * and their offsets stay load */
START_TEST(test_single_contact_no_cue) {
  qmb_model m;
  tm_biped(&m);
  m.ncontact = 1;
  ck_assert_int_eq(qmb_model_check(&m), QMB_OK);
  qmb_real enc[12];
  tm_biped_stand(&m, &d, enc);
  qmb_input in;
  tm_biped_input(&in, enc, 30, 30);
  ck_assert_int_ge(qmb_step(&m, &d, &in), 0);
  air_left(&m, enc, &in, 3, -1);
  for (int c = 0; c < 4; c++) ck_assert(d.fsr_zero[c] == 0);
  ck_assert(fabs(d.contact_force[0] - 12) < 1e-4);
}
END_TEST

int main(void) {
  const check_test tests[] = {{test_anchor_and_release, 1},
                              {test_anchor_holds_foot, 1},
                              {test_zero_tracking_converges, 1},
                              {test_stuck_contact_flagged, 1},
                              {test_slip_detected, 1},
                              {test_slip_softens_motion_rows, 2},
                              {test_slip_chi2_exact, 3},
                              {test_slip_drop_exact, 1},
                              {test_double_support, 1},
                              {test_fsr_readings, 1},
                              {test_zero_tracking_skips_saturated, 1},
                              {test_single_contact_no_cue, 1}};
  return CHECK_RUN_TABLE("contact", "core", 30, tests);
}
