/* test_constraint.c - constraint rows: feasibility at forward kinematics,
 * velocity rows against finite differences of the kinematics, Jacobians
 * against numerical derivatives; joints with offsets between their hinges. */
#include "test_util.h"

static qmb_data d;

/* a random tree; with offsets, every hinge after the first gets an origin
 * offset (the chain no longer meets in one point) */
static void setup(rng_t *r, qmb_model *m, int n, const int *parent, int offsets, int unmeasured) {
  tm_tree(r, m, n, parent, 3);
  for (int j = 0; j < m->njoint && offsets; j++) {
    for (int k = 1; k < m->joint[j].nhinge; k++) {
      for (int i = 0; i < 3; i++) m->joint[j].hinge[k].pos[i] = (qmb_real)(0.04 * rng_s(r));
    }
  }
  if (unmeasured) {
    /* the last hinge of the last joint: nothing downstream of it */
    qmb_joint *jt = &m->joint[m->njoint - 1];
    jt->hinge[jt->nhinge - 1].encoder = -1;
  }
  ck_assert_int_eq(qmb_model_check(m), QMB_OK);
}

static void random_enc(rng_t *r, const qmb_model *m, qmb_real *enc) {
  for (int i = 0; i < m->nenc; i++) enc[i] = (qmb_real)(1.2 * rng_s(r));
}

static qmb_real max_c(const qmb_data *dd, int nblk) {
  qmb_real mx = 0;
  for (int k = 0; k < nblk; k++) {
    for (int i = 0; i < dd->scratch.blk[k].nrow; i++) {
      qmb_real t = QMB_FABS(dd->scratch.blk[k].c[i]);
      if (t > mx) mx = t;
    }
  }
  return mx;
}

static const int chain5[] = {-1, 0, 1, 2, 3};
static const int branched[] = {-1, 0, 1, 0, 3, 0};

/* forward kinematics places the bodies on the constraint manifold */
START_TEST(test_fk_feasible) {
  rng_t r = {101 + (uint64_t)_i};
  qmb_model m;
  const int *par = (_i % 2) ? branched : chain5;
  int n = (_i % 2) ? 6 : 5;
  setup(&r, &m, n, par, _i >= 2, 0);
  qmb_real enc[QMB_MAX_ENCODERS], p0[3] = {0.1, -0.2, 0.3}, q0[4];
  random_enc(&r, &m, enc);
  rng_quat(&r, q0, 3.0);
  ck_assert_int_eq(qmb_reset(&m, &d, p0, q0, enc), QMB_OK);
  int nrow, nblk = qmb_constraint_pos(&m, &d, &nrow, 1);
  ck_assert_int_eq(nrow, 6 * m.njoint);
  ck_assert(max_c(&d, nblk) < TOL(1e-12, 2e-5));
}
END_TEST

/* moving the encoders at rates w: the bodies' velocities from finite
 * differences of the kinematics satisfy the motion rows */
START_TEST(test_velocity_rows_match_kinematics) {
  rng_t r = {202 + (uint64_t)_i};
  qmb_model m;
  const int *par = (_i % 2) ? branched : chain5;
  int n = (_i % 2) ? 6 : 5;
  setup(&r, &m, n, par, 1, 0);
  qmb_real enc[QMB_MAX_ENCODERS], rate[QMB_MAX_ENCODERS], e1[QMB_MAX_ENCODERS],
      e0[QMB_MAX_ENCODERS];
  random_enc(&r, &m, enc);
  for (int i = 0; i < m.nenc; i++) rate[i] = (qmb_real)(2 * rng_s(&r));
  /* root moving too */
  qmb_real p0[3] = {0, 0, 0.3}, q0[4] = {1, 0, 0, 0}, v0[3], w0[3];
  for (int i = 0; i < 3; i++) {
    v0[i] = (qmb_real)(0.3 * rng_s(&r));
    w0[i] = (qmb_real)(1.0 * rng_s(&r));
  }
  const double h = TOL(1e-6, 1e-3);
  qmb_real pa[QMB_MAX_BODIES][3], qa[QMB_MAX_BODIES][4], pb[QMB_MAX_BODIES][3],
      qb[QMB_MAX_BODIES][4];
  qmb_real p1[3], q1[4], dq[4], wv[3];
  for (int i = 0; i < m.nenc; i++) {
    e0[i] = enc[i] - (qmb_real)(0.5 * h) * rate[i];
    e1[i] = enc[i] + (qmb_real)(0.5 * h) * rate[i];
  }
  qmb_real pm[3], qm[4];
  for (int i = 0; i < 3; i++) {
    pm[i] = p0[i] - (qmb_real)(0.5 * h) * v0[i];
    p1[i] = p0[i] + (qmb_real)(0.5 * h) * v0[i];
    wv[i] = (qmb_real)(0.5 * h) * w0[i];
  }
  qmb_quat_exp(dq, wv);
  qmb_quat_mul(q1, dq, q0);
  qmb_quat_conj(dq, dq);
  qmb_quat_mul(qm, dq, q0);
  ck_assert_int_eq(qmb_forward_kinematics(&m, pm, qm, e0, pa, qa), QMB_OK);
  ck_assert_int_eq(qmb_forward_kinematics(&m, p1, q1, e1, pb, qb), QMB_OK);
  ck_assert_int_eq(qmb_reset(&m, &d, p0, q0, enc), QMB_OK);
  for (int b = 0; b < n; b++) {
    qmb_real ca[3], cb[3], dqq[4], lg[3];
    qmb_quat_rotate(ca, qa[b], m.body[b].ipos);
    qmb_quat_rotate(cb, qb[b], m.body[b].ipos);
    for (int i = 0; i < 3; i++)
      d.x[b].v[i] = (qmb_real)(((pb[b][i] + cb[i]) - (pa[b][i] + ca[i])) / h);
    qmb_quat_mul_conj(dqq, qb[b], qa[b]);
    qmb_quat_log(lg, dqq);
    for (int i = 0; i < 3; i++) d.x[b].w[i] = (qmb_real)(lg[i] / h);
  }
  qmb_la_copy(d.enc_rate, rate, m.nenc);
  int nrow, nblk = qmb_constraint_vel(&m, &d, &nrow, 0);
  ck_assert_int_eq(nrow, 6 * m.njoint);
  ck_assert_msg(max_c(&d, nblk) < TOL(1e-6, 5e-3), "motion residual %g", (double)max_c(&d, nblk));
  /* a wrong rate shows */
  d.enc_rate[m.joint[0].hinge[0].encoder] += 1;
  nblk = qmb_constraint_vel(&m, &d, &nrow, 0);
  ck_assert(max_c(&d, nblk) > 0.01);
}
END_TEST

#ifndef QMB_USE_FLOAT
/* the position rows' Jacobians are the derivatives of the residuals with
 * respect to every body's error state (off the manifold, offsets on) */
START_TEST(test_pos_jacobian_numeric) {
  rng_t r = {303 + (uint64_t)_i};
  qmb_model m;
  setup(&r, &m, 5, chain5, 1, _i == 1);
  qmb_real enc[QMB_MAX_ENCODERS], p0[3] = {0, 0, 0}, q0[4];
  random_enc(&r, &m, enc);
  rng_quat(&r, q0, 3.0);
  ck_assert_int_eq(qmb_reset(&m, &d, p0, q0, enc), QMB_OK);
  for (int b = 0; b < m.nbody; b++) {
    qmb_real dx[12] = {0};
    /* the rows of an unmeasured hinge turn with the estimate, which the
     * Jacobian leaves out (a term proportional to the residual): near the
     * manifold there */
    for (int i = 0; i < 6; i++) dx[i] = (qmb_real)((_i == 1 ? 2e-5 : 0.02) * rng_n(&r));
    qmb_state x;
    tm_boxplus(&x, &d.x[b], dx);
    d.x[b] = x;
  }
  int nrow, nblk = qmb_constraint_pos(&m, &d, &nrow, 1);
  static qmb_block blk[QMB_MAX_BLOCKS];
  memcpy(blk, d.scratch.blk, sizeof blk);
  qmb_state keep[QMB_MAX_BODIES];
  memcpy(keep, d.x, sizeof keep);
  const double h = 1e-7;
  for (int b = 0; b < m.nbody; b++) {
    for (int c = 0; c < 6; c++) {
      qmb_real dx[12] = {0};
      dx[c] = (qmb_real)h;
      memcpy(d.x, keep, sizeof keep);
      tm_boxplus(&d.x[b], &keep[b], dx);
      /* (the values alone, as the chord steps evaluate them) */
      qmb_constraint_pos(&m, &d, &nrow, 0);
      for (int k = 0; k < nblk; k++) {
        for (int i = 0; i < blk[k].nrow; i++) {
          double num = ((double)d.scratch.blk[k].c[i] - (double)blk[k].c[i]) / h, an = 0;
          for (int side = 0; side < 2; side++) {
            if (blk[k].body[side] == b) an += (double)blk[k].J[side][i][c];
          }
          ck_assert_msg(fabs(num - an) < 1e-5, "block %d row %d body %d col %d: %g vs %g", k, i, b,
                        c, num, an);
        }
      }
    }
  }
  /* the values alone at the start: the same rows (to the rounding: x87
   * registers may keep a different set of intermediates on each path) and
   * the Jacobians left as they were */
  memcpy(d.x, keep, sizeof keep);
  ck_assert_int_eq(qmb_constraint_pos(&m, &d, &nrow, 1), nblk);
  for (int k = 0; k < nblk; k++) {
    for (int s = 0; s < 2; s++) {
      for (int i = 0; i < 3; i++) {
        for (int c = 0; c < 6; c++) d.scratch.blk[k].J[s][i][c] = (qmb_real)(k + s + i + c);
      }
    }
  }
  ck_assert_int_eq(qmb_constraint_pos(&m, &d, &nrow, 0), nblk);
  for (int k = 0; k < nblk; k++) {
    const qmb_block *bk = &d.scratch.blk[k];
    ck_assert_int_eq(bk->nrow, blk[k].nrow);
    ck_assert_int_eq(bk->row0, blk[k].row0);
    for (int i = 0; i < bk->nrow; i++) {
      const double c0 = (double)blk[k].c[i];
      ck_assert_msg(fabs((double)bk->c[i] - c0) <= 1e-12 * (1 + fabs(c0)), "block %d row %d", k, i);
    }
    for (int s = 0; s < 2; s++) {
      for (int i = 0; i < 3; i++) {
        for (int c = 0; c < 6; c++) ck_assert(bk->J[s][i][c] == (qmb_real)(k + s + i + c));
      }
    }
  }
}
END_TEST
#endif

/* offsets after an unmeasured hinge are refused */
START_TEST(test_offset_after_unmeasured_refused) {
  rng_t r = {404};
  qmb_model m;
  tm_tree(&r, &m, 3, chain5, 3);
  m.joint[0].nhinge = 2;
  m.joint[0].hinge[0].encoder = -1;
  m.joint[0].hinge[1].pos[0] = (qmb_real)0.01;
  ck_assert_int_eq(qmb_model_check(&m), QMB_ERR_MODEL);
  m.joint[0].hinge[0].encoder = 0;
  m.joint[0].hinge[1].encoder = -1;
  ck_assert_int_eq(qmb_model_check(&m), QMB_OK); /* before it: fine */
  m.kin[0].hinge.pos[1] = (qmb_real)0.01;        /* links carry offsets in pos */
  m.nkin = 1;
  m.kin[0].body = 0;
  m.kin[0].parent = -1;
  m.kin[0].quat[0] = 1;
  ck_assert_int_eq(qmb_model_check(&m), QMB_ERR_MODEL);
}
END_TEST

/* the motion rows with a contact skipped: the rows of the contact made
 * inactive, block for block (the biped standing, both feet active) */
START_TEST(test_vel_skip_contact) {
  static qmb_block ref[QMB_MAX_BLOCKS];
  TM_BIPED_STAND(m, d, enc);
  (void)enc;
  for (int c = 0; c < 2; c++) {
    d.contact_active[c] = 1;
    qmb_cm_anchor_set(&m, &d, c, 1, NULL, NULL);
  }
  d.x[3].v[0] = (qmb_real)0.1; /* (some motion to show) */
  int nrow_all, nrow_ref, nrow;
  const int nall = qmb_constraint_vel(&m, &d, &nrow_all, 0);
  d.contact_active[_i] = 0;
  const int nref = qmb_constraint_vel(&m, &d, &nrow_ref, 0);
  memcpy(ref, d.scratch.blk, sizeof ref);
  d.contact_active[_i] = 1;
  const int nblk = qmb_constraint_vel(&m, &d, &nrow, 1u << _i);
  ck_assert_int_eq(nblk, nref);
  ck_assert_int_eq(nrow, nrow_ref);
  ck_assert_int_eq(nrow, nrow_all - 6);
  ck_assert_int_eq(nblk, nall - 2);
  for (int k = 0; k < nblk; k++) {
    const qmb_block *a = &d.scratch.blk[k], *b = &ref[k];
    ck_assert_int_eq(a->kind, b->kind);
    ck_assert_int_eq(a->contact, b->contact);
    ck_assert_int_eq(a->row0, b->row0);
    ck_assert(memcmp(a->c, b->c, sizeof a->c) == 0);
    ck_assert(memcmp(a->J, b->J, sizeof a->J) == 0);
  }
}
END_TEST

/* the blocks' order (qmb_constraint_order): the first contact subtree from
 * the root down ending with its contact, then the last one from its
 * contact up to the root (A block-tridiagonal for the legs); a subtree
 * without a contact first (1: the right foot's contact taken away). Joint
 * j is j, contact c is -1 - c. */
START_TEST(test_block_order) {
  qmb_model m;
  tm_biped(&m);
  if (_i == 1) m.ncontact = 1;
  ck_assert_int_eq(qmb_model_check(&m), QMB_OK);
  const qmb_real p0[3] = {0, 0, 0.3}, q0[4] = {1, 0, 0, 0};
  ck_assert_int_eq(qmb_reset(&m, &d, p0, q0, NULL), QMB_OK);
  static const int both[8] = {0, 1, 2, -1, -2, 5, 4, 3}, left[7] = {3, 4, 5, 0, 1, 2, -1};
  const int *want = _i == 0 ? both : left;
  ck_assert_int_eq(d.norder, _i == 0 ? 8 : 7);
  for (int i = 0; i < d.norder; i++) ck_assert_int_eq(d.order[i], want[i]);
}
END_TEST

/* the hinges' and the plain joints' rotations kept between evaluations
 * (qmb_scratch.hinge_q, joint_q) follow the encoders: rows evaluated after
 * new readings are the rows of a cleared cache (bit for bit: the same
 * code on the same numbers); _i: offsets (no plain joint) or none */
START_TEST(test_rotation_cache_follows_encoders) {
  static qmb_data d2;
  rng_t r = {505 + (uint64_t)_i};
  qmb_model m;
  setup(&r, &m, 5, chain5, _i, 0);
  qmb_real enc[QMB_MAX_ENCODERS], p0[3] = {0, 0, 0}, q0[4] = {1, 0, 0, 0};
  random_enc(&r, &m, enc);
  ck_assert_int_eq(qmb_reset(&m, &d, p0, q0, enc), QMB_OK);
  int nrow;
  const int nblk = qmb_constraint_pos(&m, &d, &nrow, 1);
  const qmb_real c0 = d.scratch.blk[1].c[0];
  for (int i = 0; i < m.nenc; i++) d.enc[i] += (qmb_real)(0.3 * rng_s(&r));
  d2 = d;
  qmb_hinge_cache_clear(&d2);
  ck_assert_int_eq(qmb_constraint_pos(&m, &d, &nrow, 1), nblk);
  ck_assert_int_eq(qmb_constraint_pos(&m, &d2, &nrow, 1), nblk);
  for (int k = 0; k < nblk; k++) {
    ck_assert(memcmp(d.scratch.blk[k].c, d2.scratch.blk[k].c, sizeof d.scratch.blk[k].c) == 0);
  }
  ck_assert(d.scratch.blk[1].c[0] != c0); /* the rows moved */
}
END_TEST

/* qmb_step forgets the kept rotations: a model changed in place between
 * steps (a hinge's offset recalibrated) is used at once, as by a data whose
 * cache was cleared */
START_TEST(test_rotation_cache_cleared_by_step) {
  static qmb_data d2;
  TM_BIPED_STANDING(m, d, enc, in);
  tm_biped_input(&in, enc, 20, 20);
  ck_assert_int_ge(qmb_step(&m, &d, &in), 0);
  m.joint[1].hinge[0].offset += (qmb_real)0.05;
  d2 = d;
  qmb_hinge_cache_clear(&d2);
  ck_assert_int_ge(qmb_step(&m, &d, &in), 0);
  ck_assert_int_ge(qmb_step(&m, &d2, &in), 0);
  ck_assert(memcmp(d.x, d2.x, sizeof d.x) == 0);
  ck_assert(memcmp(d.N, d2.N, sizeof d.N) == 0);
}
END_TEST

int main(void) {
  const check_test tests[] = {
      {test_fk_feasible, 4},
      {test_velocity_rows_match_kinematics, 4},
#ifndef QMB_USE_FLOAT
      {test_pos_jacobian_numeric, 2},
#endif
      {test_offset_after_unmeasured_refused, 1},
      {test_vel_skip_contact, 2},
      {test_block_order, 2},
      {test_rotation_cache_follows_encoders, 2},
      {test_rotation_cache_cleared_by_step, 1},
  };
  return CHECK_RUN_TABLE("constraint", "core", 0, tests);
}
