/* test_project.c - the covariance-weighted projection onto the constraints:
 * optimality (the soft-constrained weighted nearest point of the structured
 * prior, checked by numerical differentiation) and the covariance update
 * (against a dense reference), with joints, unmeasured hinges in every
 * position, offsets between hinges, and a contact with its anchor. */
#include <stdio.h>
#include <stdlib.h>

#include "test_util.h"

static qmb_data d;

/* the prior of the projection, saved before it runs */
static qmb_state x0[QMB_MAX_BODIES];
static qmb_real N0[QMB_MAX_BODIES][144], Pc0[QMB_NC * QMB_NC];
static qmb_real apos0[QMB_MAX_CONTACTS][3], aquat0[QMB_MAX_CONTACTS][4];
static int act[QMB_NC], nact;

/* a random tree, perturbed off its constraints, with random own
 * covariances; unmeasured: the hinge (index) of the last joint without
 * encoder (-1: none); contact: a contact on the last body (2: on the root)
 * with an anchor off the sole */
static void setup(rng_t *r, qmb_model *m, int n, const int *parent, int unmeasured, int contact) {
  tm_tree(r, m, n, parent, 3);
  qmb_joint *jl = &m->joint[n - 2];
  if (unmeasured >= 0) {
    if (jl->nhinge < 3) jl->nhinge = 3;
    for (int k = 0; k < 3; k++) {
      rng_unit3(r, jl->hinge[k].axis);
      jl->hinge[k].encoder = k;
      jl->hinge[k].scale = 1;
    }
    jl->hinge[unmeasured].encoder = -1;
  }
  /* offsets between hinges where allowed (not after the unmeasured one) */
  for (int j = 0; j < m->njoint; j++) {
    for (int k = 1; k < m->joint[j].nhinge; k++) {
      if (j == n - 2 && unmeasured >= 0 && k > unmeasured) break;
      for (int i = 0; i < 3; i++) m->joint[j].hinge[k].pos[i] = (qmb_real)(0.03 * rng_s(r));
    }
  }
  if (contact) {
    m->ncontact = 1;
    m->contact[0].body = contact == 2 ? 0 : n - 1;
    for (int i = 0; i < 3; i++) m->contact[0].pos[i] = (qmb_real)(0.05 * rng_s(r));
    rng_quat(r, m->contact[0].quat, 0.5);
  }
  m->opt.tol = (qmb_real)TOL(1e-12, 2e-6);
  m->opt.max_iter = QMB_MAX_ITER;
  m->opt.slip_gate = 0; /* the random residuals are not slips */
  ck_assert_int_eq(qmb_model_check(m), QMB_OK);
  qmb_real enc[QMB_MAX_ENCODERS], rp[3], rq[4];
  for (int i = 0; i < m->nenc; i++) enc[i] = (qmb_real)(1.2 * rng_s(r));
  for (int i = 0; i < 3; i++) rp[i] = (qmb_real)(0.3 * rng_s(r));
  rng_quat(r, rq, 3.0);
  ck_assert_int_eq(qmb_reset(m, &d, rp, rq, enc), QMB_OK);
  /* the common mode: a random root covariance, moderate */
  qmb_real Pr[144];
  rng_spd(r, Pr, 12, 0.01, 1e-6);
  for (int i = 0; i < 12; i++) {
    for (int j = 0; j < 12; j++) d.Pc[i * QMB_NC + j] = Pr[i * 12 + j];
  }
  for (int b = 0; b < n; b++) {
    qmb_real dx[12];
    for (int i = 0; i < 3; i++) {
      dx[i] = (qmb_real)(0.005 * rng_n(r));
      dx[3 + i] = (qmb_real)(0.03 * rng_n(r));
      dx[6 + i] = (qmb_real)(0.05 * rng_n(r));
      dx[9 + i] = (qmb_real)(0.1 * rng_n(r));
    }
    qmb_state x;
    tm_boxplus(&x, &d.x[b], dx);
    d.x[b] = x;
    if (b > 0) rng_spd(r, d.N[b], 12, 0.01, 1e-6);
  }
  if (contact) {
    d.contact_active[0] = 1;
    qmb_cm_anchor_set(m, &d, 0, 1, NULL, NULL);
    qmb_real dp[3], dth[3];
    for (int i = 0; i < 3; i++) {
      dp[i] = (qmb_real)(0.003 * rng_n(r));
      dth[i] = (qmb_real)(0.02 * rng_n(r));
    }
    for (int i = 0; i < 3; i++) d.anchor_pos[0][i] += dp[i];
    qmb_quat_boxplus(d.anchor_quat[0], dth);
  }
  memcpy(x0, d.x, sizeof x0);
  memcpy(N0, d.N, sizeof N0);
  memcpy(Pc0, d.Pc, sizeof Pc0);
  memcpy(apos0, d.anchor_pos, sizeof apos0);
  memcpy(aquat0, d.anchor_quat, sizeof aquat0);
  nact = 0;
  for (int i = 0; i < QMB_NC; i++) {
    if (d.Pc[i * QMB_NC + i] > 0) act[nact++] = i;
  }
}

#ifndef QMB_USE_FLOAT
/* the coordinates xi of the projection: every non-root body's own part
 * (12 each), then the common mode's states in use */
static int ndim(const qmb_model *m) { return 12 * (m->nbody - 1) + nact; }

/* the states at xi into d: every body's own part on its start state, then
 * the whole robot moved rigidly by the root error e (qmb_cm_rigid, checked
 * against an independent construction in test_common); anchors
 * anchor0 [+] e_anchor */
static void place(const qmb_model *m, const double *xi) {
  qmb_real e[QMB_NC] = {0};
  for (int a = 0; a < nact; a++) e[act[a]] = (qmb_real)xi[12 * (m->nbody - 1) + a];
  for (int b = 0; b < m->nbody; b++) {
    qmb_real dx[12];
    for (int i = 0; i < 12; i++) dx[i] = b > 0 ? (qmb_real)xi[12 * (b - 1) + i] : 0;
    tm_boxplus(&d.x[b], &x0[b], dx);
  }
  qmb_cm_rigid(m->nbody, d.x, e);
  for (int cc = 0; cc < m->ncontact; cc++) {
    const int a0 = QMB_CM_ANCHOR(cc);
    for (int i = 0; i < 3; i++) d.anchor_pos[cc][i] = apos0[cc][i] + e[a0 + i];
    qmb_la_copy(d.anchor_quat[cc], aquat0[cc], 4);
    qmb_quat_boxplus(d.anchor_quat[cc], e + a0 + 3);
  }
}

/* the constraint vector and the compliances at xi */
static int eval(const qmb_model *m, const double *xi, double *c, double *alpha) {
  int nrow;
  place(m, xi);
  int nblk = qmb_constraint_pos(m, &d, &nrow, 1);
  for (int k = 0; k < nblk; k++) {
    const qmb_block *bk = &d.scratch.blk[k];
    for (int i = 0; i < bk->nrow; i++) {
      c[bk->row0 + i] = bk->c[i];
      if (alpha) alpha[bk->row0 + i] = bk->comp[i];
    }
  }
  return nrow;
}

/* the inverse of a prior block (dense, by Cholesky) applied to v */
static void prior_solve(const qmb_real *P, int n, int ld, const int *idx, const double *v,
                        double *out) {
  static qmb_real L[QMB_NC * QMB_NC];
  qmb_real y[QMB_NC];
  for (int i = 0; i < n; i++) {
    for (int j = 0; j < n; j++) L[i * n + j] = P[(idx ? idx[i] : i) * ld + (idx ? idx[j] : j)];
    y[i] = (qmb_real)v[i];
  }
  ck_assert_int_eq(qmb_la_chol(L, n, n, NULL), 0);
  qmb_la_chol_solve(L, n, n, y);
  for (int i = 0; i < n; i++) out[i] = y[i];
}

/* F(xi) = xi^T Sigma^-1 xi + c^T alpha^-1 c */
static double objective(const qmb_model *m, const double *xi) {
  double c[QMB_MAX_ROWS], alpha[QMB_MAX_ROWS], f = 0, y[QMB_NC];
  int nrow = eval(m, xi, c, alpha);
  for (int r = 0; r < nrow; r++) f += c[r] * c[r] / alpha[r];
  for (int b = 1; b < m->nbody; b++) {
    prior_solve(N0[b], 12, 12, NULL, xi + 12 * (b - 1), y);
    for (int i = 0; i < 12; i++) f += xi[12 * (b - 1) + i] * y[i];
  }
  const double *e = xi + 12 * (m->nbody - 1);
  prior_solve(Pc0, nact, QMB_NC, act, e, y);
  for (int a = 0; a < nact; a++) f += e[a] * y[a];
  return f;
}

/* the solver's own coordinates at its solution */
static void solution(const qmb_model *m, double *xi) {
  const qmb_real *dc = d.scratch.dc;
  for (int a = 0; a < nact; a++) xi[12 * (m->nbody - 1) + a] = dc[act[a]];
  for (int b = 1; b < m->nbody; b++) {
    for (int i = 0; i < 12; i++) xi[12 * (b - 1) + i] = d.scratch.delta[b][i];
  }
}
#endif

#ifndef QMB_USE_FLOAT
#define DMAX (12 * QMB_MAX_BODIES + QMB_NC) /* the dense reference's dimension */
static double Sig[DMAX][DMAX], SJ[DMAX][QMB_MAX_ROWS];
static qmb_real A[QMB_MAX_ROWS * QMB_MAX_ROWS];

/* the dense reference of one update with the rows J (nrow of them, D
 * columns) and compliances alpha: the structured prior Sig (every body's own
 * block N0, the active common mode Pc0), SJ = Sig J^T and A = J Sig J^T +
 * alpha, factorised */
static void prior_and_gain(int nbody, int D, int nrow, double J[][DMAX], const double *alpha) {
  memset(Sig, 0, sizeof Sig);
  for (int b = 1; b < nbody; b++) {
    for (int i = 0; i < 12; i++) {
      for (int j = 0; j < 12; j++) Sig[12 * (b - 1) + i][12 * (b - 1) + j] = N0[b][i * 12 + j];
    }
  }
  const int o = 12 * (nbody - 1);
  for (int a = 0; a < nact; a++) {
    for (int bb = 0; bb < nact; bb++) Sig[o + a][o + bb] = Pc0[act[a] * QMB_NC + act[bb]];
  }
  for (int k = 0; k < D; k++) {
    for (int r = 0; r < nrow; r++) {
      double s = 0;
      for (int l = 0; l < D; l++) s += Sig[k][l] * J[r][l];
      SJ[k][r] = s;
    }
  }
  for (int r = 0; r < nrow; r++) {
    for (int q = 0; q < nrow; q++) {
      double s = r == q ? alpha[r] : 0;
      for (int k = 0; k < D; k++) s += J[r][k] * SJ[k][q];
      A[r * nrow + q] = (qmb_real)s;
    }
  }
  ck_assert_int_eq(qmb_la_chol(A, nrow, nrow, NULL), 0);
}
/* optimality at the solution xi: the gradient of F vanishes (central
 * differences) to gtol of its scale, the prior term's gradient */
static void check_optimality(const qmb_model *m, double *xi, double gtol) {
  static double g[DMAX];
  const int D = ndim(m);
  double gmax = 0, scale = 0, y[QMB_NC];
  const double h = 1e-6;
  for (int k = 0; k < D; k++) {
    double keep = xi[k];
    xi[k] = keep + h;
    double fp = objective(m, xi);
    xi[k] = keep - h;
    double fm = objective(m, xi);
    xi[k] = keep;
    g[k] = (fp - fm) / (2 * h);
    if (fabs(g[k]) > gmax) gmax = fabs(g[k]);
  }
  for (int b = 1; b < m->nbody; b++) {
    prior_solve(N0[b], 12, 12, NULL, xi + 12 * (b - 1), y);
    for (int i = 0; i < 12; i++) scale = fabs(y[i]) > scale ? fabs(y[i]) : scale;
  }
  prior_solve(Pc0, nact, QMB_NC, act, xi + 12 * (m->nbody - 1), y);
  for (int a = 0; a < nact; a++) scale = fabs(y[a]) > scale ? fabs(y[a]) : scale;
  if (getenv("QMB_TEST_DEBUG")) {
    for (int k = 0; k < D; k++)
      if (fabs(g[k]) > 1e-3 * scale) printf("g[%d] = %g (xi %g)\n", k, g[k], xi[k]);
  }
  ck_assert_msg(gmax < gtol * scale, "gradient %g of prior scale %g", gmax, scale);
}

/* the library's kept covariance blocks (every body's own part Ns, the
 * common mode Pcs) against the dense posterior Sig - SJ A^-1 SJ^T of
 * prior_and_gain */
static void check_posterior(const qmb_model *m, int D, int nrow, qmb_real Ns[][144],
                            const qmb_real *Pcs, double gtol) {
  static double W[DMAX][QMB_MAX_ROWS];
  const int o = 12 * (m->nbody - 1);
  for (int k = 0; k < D; k++) {
    qmb_real v[QMB_MAX_ROWS];
    for (int r = 0; r < nrow; r++) v[r] = (qmb_real)SJ[k][r];
    qmb_la_chol_solve(A, nrow, nrow, v);
    for (int r = 0; r < nrow; r++) W[k][r] = v[r];
  }
  for (int k = 0; k < D; k++) {
    for (int l = 0; l < D; l++) {
      int bk = k < o ? k / 12 : -1, bl = l < o ? l / 12 : -1;
      if (bk != bl) continue; /* cross blocks are not kept */
      double post = Sig[k][l];
      for (int r = 0; r < nrow; r++) post -= SJ[k][r] * W[l][r];
      double lib =
          bk >= 0 ? Ns[bk + 1][(k % 12) * 12 + (l % 12)] : Pcs[act[k - o] * QMB_NC + act[l - o]];
      double sc = sqrt(Sig[k][k] * Sig[l][l]);
      /* (the library updates with the Jacobians of its last linearisation,
       * and an unmeasured hinge's rows turn with the estimate, which its
       * Jacobian leaves out: terms of the residual's order; in chord mode
       * also of the rotation since the linearisation, ~ the gradient's:
       * measured up to 2.6 % of the scale with one linearisation, gtol 0.1) */
      const double ptol = gtol > 2e-2 ? 4e-2 : gtol > 1e-4 ? 5e-3 : 1e-3;
      ck_assert_msg(fabs(post - lib) < ptol * sc + 1e-14, "posterior [%d][%d]: %g vs %g (sc %g)", k,
                    l, lib, post, sc);
    }
  }
}
#endif

/* not_conv: QMB_WARN_NOT_CONVERGED (with its fault bit) is accepted too;
 * the residual ends below shrink times the start's */
static void check_projection_keep(const qmb_model *m, double gtol, int not_conv, double shrink) {
  (void)gtol; /* (float builds skip the optimality checks) */
  qmb_status st = qmb_project_pos(m, &d);
  if (not_conv && st == QMB_WARN_NOT_CONVERGED) {
    ck_assert(d.faults & QMB_FAULT_NOT_CONV);
    ck_assert_int_eq(d.iter, m->opt.max_iter);
  } else {
    ck_assert_int_eq(st, QMB_OK);
  }
  ck_assert(d.res_pos_before > 1e-4);
  ck_assert(d.iter >= 1 && d.iter <= QMB_MAX_ITER);
  /* soft constraints: the residual is what the compliance allows */
  ck_assert_msg(d.res_pos_after < shrink * d.res_pos_before, "residual %g of %g",
                (double)d.res_pos_after, (double)d.res_pos_before);
#ifndef QMB_USE_FLOAT
  static qmb_state xs[QMB_MAX_BODIES];
  static qmb_real Ns[QMB_MAX_BODIES][144], Pcs[QMB_NC * QMB_NC];
  memcpy(xs, d.x, sizeof xs);
  memcpy(Ns, d.N, sizeof Ns);
  memcpy(Pcs, d.Pc, sizeof Pcs);
  const int D = ndim(m);
  static double xi[12 * QMB_MAX_BODIES + QMB_NC];
  solution(m, xi);
  /* the parametrisation reproduces the solver's states */
  double c[QMB_MAX_ROWS];
  eval(m, xi, c, NULL);
  for (int b = 0; b < m->nbody; b++) {
    qmb_real dx[12];
    tm_boxminus(dx, &d.x[b], &xs[b]);
    for (int i = 0; i < 12; i++) ck_assert_msg(fabs(dx[i]) < 1e-12, "body %d %d %g", b, i, dx[i]);
  }
  check_optimality(m, xi, gtol);

  /* covariance update: Sigma - Sigma J^T (J Sigma J^T + alpha)^-1 J Sigma with
   * J numerical at the solution; the library keeps the exact blocks of
   * every body's own part and of the common mode */
  static double J[QMB_MAX_ROWS][DMAX];
  double cp[QMB_MAX_ROWS], cm[QMB_MAX_ROWS], alpha[QMB_MAX_ROWS];
  const double h = 1e-6;
  int nrow = eval(m, xi, c, alpha);
  for (int k = 0; k < D; k++) {
    double keep = xi[k];
    xi[k] = keep + h;
    eval(m, xi, cp, NULL);
    xi[k] = keep - h;
    eval(m, xi, cm, NULL);
    xi[k] = keep;
    for (int r = 0; r < nrow; r++) J[r][k] = (cp[r] - cm[r]) / (2 * h);
  }
  prior_and_gain(m->nbody, D, nrow, J, alpha);
  check_posterior(m, D, nrow, Ns, Pcs, gtol);
#endif
}

static void check_projection_nc(const qmb_model *m, double gtol, int not_conv) {
  check_projection_keep(m, gtol, not_conv, 0.5);
}
static void check_projection(const qmb_model *m, double gtol) { check_projection_nc(m, gtol, 0); }

static const int two[] = {-1, 0};
static const int chain5[] = {-1, 0, 1, 2, 3};
static const int branched[] = {-1, 0, 1, 0, 3, 0};

/* setup(n, parent, unmeasured, contact) from the seed, projected with
 * Gauss-Newton steps only (max_lin = max_iter): the exact optimum */
static void check_exact(uint64_t seed, int n, const int *parent, int unmeasured, int contact) {
  rng_t r = {seed};
  qmb_model m;
  setup(&r, &m, n, parent, unmeasured, contact);
  m.opt.max_lin = m.opt.max_iter;
  check_projection(&m, 2e-5);
}

START_TEST(test_two_bodies) { check_exact(11 + (uint64_t)_i, 2, two, -1, 0); }
END_TEST

START_TEST(test_chain5) { check_exact(23 + (uint64_t)_i, 5, chain5, -1, _i & 1); }
END_TEST

/* the contact on the root: its rows have no own part, only the common mode */
START_TEST(test_root_contact) { check_exact(29 + (uint64_t)_i, 5, chain5, -1, 2); }
END_TEST

START_TEST(test_branched) { check_exact(37 + (uint64_t)_i, 6, branched, -1, _i & 1); }
END_TEST

/* the unmeasured hinge first, in the middle and last */
START_TEST(test_unmeasured_hinge) { check_exact(41 + (uint64_t)_i, 5, chain5, _i % 3, _i >= 3); }
END_TEST

/* The guard of qmb_project_pos: an iteration that ends much farther from the
 * constraints than it started (max residual over 4x the start's) is not taken.
 * A link on an unmeasured hinge whose joint point is 1 cm from its origin and whose foot point is
 * 0.5 m away, its own position known to 1e-5 m but its rotation not at all,
 * and a contact with no weight (compliance 1e4 m^2): a 1 mm joint residual is
 * corrected by turning the link, which swings the foot by ~5 cm. The soft
 * contact accepts that; the guard refuses it and keeps the prior. With the
 * link's position uncertain the same residual is corrected by a move and
 * taken. */
START_TEST(test_worse_refused) {
  rng_t r = {3};
  qmb_model m;
  tm_tree(&r, &m, 2, two, 1);
  qmb_joint *jt = &m.joint[0];
  const qmb_real one[4] = {1, 0, 0, 0};
  qmb_la_copy(jt->quat_parent, one, 4);
  qmb_la_copy(jt->quat_child, one, 4);
  qmb_la_zero(jt->pos_parent, 3);
  qmb_la_zero(jt->pos_child, 3);
  jt->pos_child[0] = (qmb_real)-0.01;
  jt->hinge[0].axis[0] = jt->hinge[0].axis[1] = 0;
  jt->hinge[0].axis[2] = 1;
  jt->hinge[0].encoder = -1; /* unmeasured: the link turns freely about z */
  m.nenc = 0;
  m.ncontact = 1;
  m.contact[0].body = 1;
  qmb_la_zero(m.contact[0].pos, 3);
  m.contact[0].pos[0] = (qmb_real)0.5;
  qmb_la_copy(m.contact[0].quat, one, 4);
  m.opt.comp_contact_pos = m.opt.comp_contact_rot = (qmb_real)1e4;
  m.opt.slip_gate = 0;
  ck_assert_int_eq(qmb_model_check(&m), QMB_OK);
  const qmb_real enc[1] = {0}, p0[3] = {0, 0, 0};
  ck_assert_int_eq(qmb_reset(&m, &d, p0, one, enc), QMB_OK);
  qmb_la_zero(d.Pc, QMB_NC * QMB_NC);
  for (int i = 0; i < 12; i++) d.Pc[i * QMB_NC + i] = (qmb_real)1e-10;
  qmb_la_zero(d.N[1], 144);
  for (int i = 0; i < 12; i++) d.N[1][i * 12 + i] = (qmb_real)(i >= 3 && i < 6 ? 1 : 1e-10);
  d.contact_active[0] = 1;
  qmb_cm_anchor_set(&m, &d, 0, 1, NULL, NULL);
  d.x[1].p[1] += (qmb_real)0.001; /* the joint 1 mm off, across the link */
  /* biases the projection must give back as well */
  for (int i = 0; i < 3; i++) {
    d.gyro_bias[i] = (qmb_real)(0.01 * (i + 1));
    d.acc_bias[i] = (qmb_real)(-0.02 * (i + 1));
  }
  static qmb_data before;
  before = d;
  const qmb_state prior = d.x[1];
  const qmb_status st = qmb_project_pos(&m, &d);
  ck_assert_int_eq(st, QMB_WARN_PROJECTION);
  ck_assert(d.faults & QMB_FAULT_POS_PROJ);
  ck_assert(memcmp(&d.x[1], &prior, sizeof prior) == 0);
  /* the whole estimate is the step's start: every pose, the biases, the
   * anchor */
  ck_assert(memcmp(d.x, before.x, sizeof(qmb_state) * (size_t)m.nbody) == 0);
  ck_assert(memcmp(d.gyro_bias, before.gyro_bias, sizeof d.gyro_bias) == 0);
  ck_assert(memcmp(d.acc_bias, before.acc_bias, sizeof d.acc_bias) == 0);
  ck_assert(memcmp(d.anchor_pos, before.anchor_pos, sizeof d.anchor_pos) == 0);
  ck_assert(memcmp(d.anchor_quat, before.anchor_quat, sizeof d.anchor_quat) == 0);
  ck_assert(d.res_pos_after == d.res_pos_before);
  /* the same with the link's position uncertain (1 cm) and its rotation
   * known (1 mrad): moved, not turned, and taken */
  for (int i = 0; i < 3; i++) {
    d.N[1][i * 12 + i] = (qmb_real)1e-4;
    d.N[1][(3 + i) * 12 + 3 + i] = (qmb_real)1e-6;
  }
  d.faults = 0;
  ck_assert_int_eq(qmb_project_pos(&m, &d), QMB_OK);
  ck_assert(!(d.faults & QMB_FAULT_POS_PROJ));
  ck_assert(d.res_pos_after < 0.5 * d.res_pos_before);
}
END_TEST

/* The defaults on large corrections: one linearisation (opt.max_lin = 1),
 * then chord steps, here with setup's QMB_MAX_ITER iterations. These cases'
 * corrections turn bodies by tenths of a radian (walking needs one
 * iteration, rarely two): the optimum is missed by the Jacobians' change
 * since the linearisation (measured: gradient up to 8 % of the prior's
 * scale) and one case is still not converged after 8 chord iterations
 * (flagged); with a second linearisation when the correction turns a body
 * by more than opt.relin_rot (max_lin = 2, test_chord_relin) 0.6 %. */
START_TEST(test_chord_default) {
  rng_t r = {41 + (uint64_t)_i};
  qmb_model m;
  setup(&r, &m, 5, chain5, _i % 3, _i >= 3);
  ck_assert_int_eq(m.opt.max_lin, 1);
  check_projection_nc(&m, 0.1, 1);
}
END_TEST

START_TEST(test_chord_relin) {
  rng_t r = {41 + (uint64_t)_i};
  qmb_model m;
  setup(&r, &m, 5, chain5, _i % 3, _i >= 3);
  m.opt.max_lin = 2;
  check_projection(&m, 1e-2);
}
END_TEST

/* the motion projection is one Kalman update with the linear motion rows:
 * it equals a dense Kalman update of the structured prior, mean and kept
 * covariance blocks */
START_TEST(test_motion_kalman) {
  rng_t r = {53 + (uint64_t)_i};
  qmb_model m;
  setup(&r, &m, 5, chain5, _i == 1 ? 1 : -1, 1);
  for (int i = 0; i < m.nenc; i++) d.enc_rate[i] = (qmb_real)rng_s(&r);
  d.enc_rate_var = (qmb_real)1e-3;
  ck_assert_int_eq(qmb_project_vel(&m, &d), QMB_OK);
  ck_assert(d.res_vel_before > 0.01);
  /* the residual after, as reported: the rows' linearised residual at the
   * result, C + J delta = -alpha lambda (checked against the reference's
   * lambda below) */
  const double res_after = (double)d.res_vel_after;
  (void)res_after; /* (the float build has no dense reference) */
#ifndef QMB_USE_FLOAT
  /* dense reference in xi: the same rows at x0 (linear in the velocities) */
  static qmb_state xs[QMB_MAX_BODIES];
  memcpy(xs, d.x, sizeof xs);
  const int D = ndim(&m), o = 12 * (m.nbody - 1);
  memcpy(d.x, x0, sizeof x0);
  memcpy(d.anchor_pos, apos0, sizeof apos0);
  memcpy(d.anchor_quat, aquat0, sizeof aquat0);
  int nrow, nblk = qmb_constraint_vel(&m, &d, &nrow, 0);
  static double J[QMB_MAX_ROWS][DMAX], c[QMB_MAX_ROWS], alpha[QMB_MAX_ROWS];
  memset(J, 0, sizeof J);
  for (int k = 0; k < nblk; k++) {
    const qmb_block *bk = &d.scratch.blk[k];
    for (int i = 0; i < bk->nrow; i++) {
      int row = bk->row0 + i;
      c[row] = bk->c[i];
      alpha[row] = bk->comp[i];
      for (int side = 0; side < 2; side++) {
        int b = bk->body[side];
        if (b < 0) continue;
        /* d/d(dv, dw) of body b through its own part; contact rows also
         * through the common mode (joint rows do not see a rigid motion) */
        qmb_real T[144];
        qmb_cm_transport_x(x0, b, T);
        for (int l = 0; l < 6; l++) {
          double jl = bk->J[side][i][l];
          if (b > 0) J[row][12 * (b - 1) + 6 + l] += jl;
          if (bk->contact < 0) continue;
          for (int q = 0; q < nact; q++) {
            int col = act[q];
            if (col < 12) J[row][o + q] += jl * T[(6 + l) * 12 + col];
          }
        }
      }
    }
  }
  prior_and_gain(m.nbody, D, nrow, J, alpha);
  qmb_real lam[QMB_MAX_ROWS];
  for (int a = 0; a < nrow; a++) lam[a] = (qmb_real)-c[a];
  qmb_la_chol_solve(A, nrow, nrow, lam);
  double xi[12 * QMB_MAX_BODIES + QMB_NC], rmax = 0;
  for (int k = 0; k < D; k++) {
    double s = 0;
    for (int a = 0; a < nrow; a++) s += SJ[k][a] * lam[a];
    xi[k] = s;
  }
  for (int a = 0; a < nrow; a++)
    rmax = fabs(alpha[a] * lam[a]) > rmax ? fabs(alpha[a] * lam[a]) : rmax;
  ck_assert_msg(fabs(res_after - rmax) < 1e-9 * (1 + rmax), "residual after %g, want %g", res_after,
                rmax);
  eval(&m, xi, c, NULL);
  for (int b = 0; b < m.nbody; b++) {
    qmb_real dx[12];
    tm_boxminus(dx, &xs[b], &d.x[b]);
    for (int i = 0; i < 12; i++)
      ck_assert_msg(fabs(dx[i]) < 1e-9, "body %d component %d: %g", b, i, dx[i]);
  }
#endif
}
END_TEST

/* a failed factorisation keeps the unconstrained estimate and says so */
START_TEST(test_factorisation_failure_keeps_estimate) {
  rng_t r = {61};
  qmb_model m;
  setup(&r, &m, 5, chain5, -1, 0);
  m.opt.comp_joint_pos = m.opt.comp_joint_rot = 0;
  for (int b = 1; b < m.nbody; b++) qmb_la_zero(d.N[b], 144); /* nothing can move */
  ck_assert_int_eq(qmb_project_pos(&m, &d), QMB_WARN_PROJECTION);
  ck_assert(d.faults & QMB_FAULT_POS_PROJ);
  ck_assert(memcmp(d.x, x0, sizeof(qmb_state) * (size_t)m.nbody) == 0);
}
END_TEST

/* the common mode without some of its states (their rows and columns of Pc
 * zero, as for states not in use): those stay exactly where they are and
 * the projection is still the optimum over the others. 0: the root's
 * rotation about x and the anchor's first position and rotation
 * components; 1: the first two of each (the remaining third is the only
 * one that moves) */
static void drop_common(const int *cols, int ncol) {
  for (int k = 0; k < ncol; k++) {
    for (int i = 0; i < QMB_NC; i++) d.Pc[cols[k] * QMB_NC + i] = d.Pc[i * QMB_NC + cols[k]] = 0;
  }
  memcpy(Pc0, d.Pc, sizeof Pc0);
  nact = 0;
  for (int i = 0; i < QMB_NC; i++) {
    if (d.Pc[i * QMB_NC + i] > 0) act[nact++] = i;
  }
}

START_TEST(test_common_mode_partial) {
  static const int c0[] = {3, QMB_CM_ANCHOR(0), QMB_CM_ANCHOR(0) + 3};
  static const int c1[] = {
      3, 4, QMB_CM_ANCHOR(0), QMB_CM_ANCHOR(0) + 1, QMB_CM_ANCHOR(0) + 3, QMB_CM_ANCHOR(0) + 4};
  const int *cols = _i == 0 ? c0 : c1;
  const int ncol = _i == 0 ? 3 : 6;
  rng_t r = {71 + (uint64_t)_i};
  qmb_model m;
  setup(&r, &m, 5, chain5, -1, 1);
  drop_common(cols, ncol);
  m.opt.max_lin = m.opt.max_iter;
  check_projection_keep(&m, 2e-5, 0, 1); /* (less freedom: a larger residual) */
  ck_assert(d.iter >= 2);
  for (int k = 0; k < ncol; k++) {
    ck_assert(d.scratch.dc[cols[k]] == 0);
    ck_assert(d.Pc[cols[k] * QMB_NC + cols[k]] == 0);
  }
  const int free_rot = _i == 0 ? 4 : 5; /* the root rotation still in use moved */
  ck_assert(d.scratch.dc[free_rot] != 0);
}
END_TEST

/* Bodies whose own parts leave out their first k states (N's rows and
 * columns zero, k = 1..5): those components of the displacements are
 * exactly zero (the next one is not), and the result is that of the same prior made regular
 * (variances 1e-20 instead of 0) */
START_TEST(test_own_part_partial) {
  static qmb_data d0;
  static qmb_state xs[QMB_MAX_BODIES];
  const int k = _i + 1;
  rng_t r = {83 + (uint64_t)_i};
  qmb_model m;
  setup(&r, &m, 5, chain5, -1, 0);
  m.opt.max_lin = m.opt.max_iter;
  for (int b = 1; b < m.nbody; b++) {
    for (int i = 0; i < k; i++) {
      for (int j = 0; j < 12; j++) d.N[b][i * 12 + j] = d.N[b][j * 12 + i] = 0;
    }
  }
  d0 = d;
  ck_assert_int_eq(qmb_project_pos(&m, &d), QMB_OK);
  ck_assert(d.iter >= 2);
  memcpy(xs, d.x, sizeof xs);
  for (int b = 1; b < m.nbody; b++) {
    for (int i = 0; i < k; i++) ck_assert(d.scratch.delta[b][i] == 0);
    ck_assert(d.scratch.delta[b][k] != 0);
  }
  d = d0;
  for (int b = 1; b < m.nbody; b++) {
    for (int i = 0; i < k; i++) d.N[b][i * 13] = (qmb_real)1e-20;
  }
  ck_assert_int_eq(qmb_project_pos(&m, &d), QMB_OK);
  for (int b = 0; b < m.nbody; b++) {
    qmb_real dx[12];
    tm_boxminus(dx, &d.x[b], &xs[b]);
    for (int i = 0; i < 12; i++)
      ck_assert_msg(fabs(dx[i]) < TOL(1e-9, 1e-4), "body %d %d %g", b, i, (double)dx[i]);
  }
}
END_TEST

/* a pivot below opt.pivot_warn only flags QMB_FAULT_SMALL_PIVOT: the
 * same estimate as without the warning (a threshold above every relative
 * pivot) */
START_TEST(test_small_pivot_flagged) {
  static qmb_data d0;
  static qmb_state xs[QMB_MAX_BODIES];
  rng_t r = {97};
  qmb_model m;
  setup(&r, &m, 5, chain5, -1, 1);
  d0 = d;
  ck_assert_int_eq(qmb_project_pos(&m, &d), QMB_OK);
  ck_assert(!(d.faults & QMB_FAULT_SMALL_PIVOT));
  memcpy(xs, d.x, sizeof xs);
  d = d0;
  m.opt.pivot_warn = 2;
  ck_assert_int_eq(qmb_project_pos(&m, &d), QMB_OK);
  ck_assert(d.faults & QMB_FAULT_SMALL_PIVOT);
  ck_assert(d.min_pivot < 1);
  ck_assert(memcmp(d.x, xs, sizeof(qmb_state) * (size_t)m.nbody) == 0);
}
END_TEST

/* multipliers that overflow (a joint 1e306 m apart, float 1e34 m, held by
 * compliances and variances of 1e-12): the solve fails and the
 * unconstrained estimate is kept, for the positions and for the motion */
START_TEST(test_overflow_keeps_estimate) {
  rng_t r = {67};
  qmb_model m;
  setup(&r, &m, 2, two, -1, 0);
  m.opt.comp_joint_pos = m.opt.comp_joint_rot = m.opt.comp_joint_vel = (qmb_real)1e-12;
  qmb_la_zero(d.N[1], 144);
  for (int i = 0; i < 12; i++) d.N[1][i * 13] = (qmb_real)1e-12;
  qmb_real *f = _i == 0 ? &d.x[1].p[0] : &d.x[1].v[0];
  *f += (qmb_real)TOL(1e306, 1e34);
  static qmb_state xs[QMB_MAX_BODIES];
  memcpy(xs, d.x, sizeof xs);
  if (_i == 0) {
    ck_assert_int_eq(qmb_project_pos(&m, &d), QMB_WARN_PROJECTION);
    ck_assert(d.faults & QMB_FAULT_POS_PROJ);
  } else {
    ck_assert_int_eq(qmb_project_vel(&m, &d), QMB_WARN_PROJECTION);
    ck_assert(d.faults & QMB_FAULT_VEL_PROJ);
  }
  ck_assert(d.min_pivot > 0); /* (the factorisation did not fail) */
  ck_assert(memcmp(d.x, xs, sizeof(qmb_state) * (size_t)m.nbody) == 0);
}
END_TEST

/* the common mode's floor after the projection: variances below
 * opt.var_min are raised to it, flagged QMB_FAULT_COV_CLAMP; everything
 * else as without the floor (a threshold between the posterior's
 * variances) */
START_TEST(test_common_floor) {
  static qmb_data d0;
  static qmb_real P1[QMB_NC * QMB_NC];
  rng_t r = {89};
  qmb_model m;
  setup(&r, &m, 5, chain5, -1, 1);
  m.opt.max_lin = m.opt.max_iter;
  d0 = d;
  ck_assert_int_eq(qmb_project_pos(&m, &d), QMB_OK);
  ck_assert(!(d.body_faults[0] & QMB_FAULT_COV_CLAMP));
  memcpy(P1, d.Pc, sizeof P1);
  qmb_real lo = 1e30, hi = 0;
  for (int a = 0; a < nact; a++) {
    const qmb_real v = P1[act[a] * (QMB_NC + 1)];
    lo = v < lo ? v : lo;
    hi = v > hi ? v : hi;
  }
  const qmb_real floor = (qmb_real)sqrt((double)lo * (double)hi);
  d = d0;
  m.opt.var_min = floor;
  ck_assert_int_eq(qmb_project_pos(&m, &d), QMB_OK);
  ck_assert(d.body_faults[0] & QMB_FAULT_COV_CLAMP);
  int raised = 0;
  for (int i = 0; i < QMB_NC; i++) {
    for (int j = 0; j < QMB_NC; j++) {
      const qmb_real v = P1[i * QMB_NC + j];
      if (i == j && v > 0 && v < floor) {
        ck_assert(d.Pc[i * QMB_NC + j] == floor);
        raised++;
      } else {
        ck_assert(d.Pc[i * QMB_NC + j] == v);
      }
    }
  }
  ck_assert(raised > 0);
}
END_TEST

/* a common mode that is broken before the projection (a negative variance
 * of a state not in use, which the update leaves as it is) is not kept:
 * re-initialised with the contact's anchor, flagged QMB_FAULT_UPDATE */
START_TEST(test_common_broken_reset) {
  static qmb_data dr;
  rng_t r = {91};
  qmb_model m;
  setup(&r, &m, 5, chain5, -1, 1);
  m.opt.max_lin = m.opt.max_iter;
  const int unused = QMB_NC - 1;
  ck_assert(d.Pc[unused * (QMB_NC + 1)] == 0);
  d.Pc[unused * (QMB_NC + 1)] = -1;
  ck_assert_int_eq(qmb_project_pos(&m, &d), QMB_OK);
  ck_assert(d.body_faults[0] & QMB_FAULT_UPDATE);
  dr = d;
  qmb_cm_init(&m, &dr);
  qmb_cm_anchor_set(&m, &dr, 0, 0, NULL, NULL);
  ck_assert(memcmp(d.Pc, dr.Pc, sizeof d.Pc) == 0);
  ck_assert(d.Pc[unused * (QMB_NC + 1)] == 0);
}
END_TEST

/* the same on the biped with one of its two contacts active: the reset
 * re-anchors that one only, the other's states stay out of use */
START_TEST(test_common_broken_reset_one_of_two) {
  static qmb_data dr;
  TM_BIPED_STAND(m, d, enc);
  (void)enc;
  d.contact_active[0] = 1;
  qmb_cm_anchor_set(&m, &d, 0, 1, NULL, NULL);
  const int unused = QMB_NC - 1;
  ck_assert(!d.contact_active[1] && d.Pc[unused * (QMB_NC + 1)] == 0);
  d.Pc[unused * (QMB_NC + 1)] = -1;
  ck_assert_int_ge(qmb_project_pos(&m, &d), 0);
  ck_assert(d.body_faults[0] & QMB_FAULT_UPDATE);
  dr = d;
  qmb_cm_init(&m, &dr);
  qmb_cm_anchor_set(&m, &dr, 0, 0, NULL, NULL);
  ck_assert(memcmp(d.Pc, dr.Pc, sizeof d.Pc) == 0);
  for (int i = QMB_CM_ANCHOR(1); i < QMB_NC; i++) ck_assert(d.Pc[i * (QMB_NC + 1)] == 0);
}
END_TEST

/* a relinearisation only when the correction turns a body by more than
 * opt.relin_rot: with a threshold above every turn, max_lin = max_iter
 * gives the very estimate of max_lin = 1 (chord steps after the start's
 * linearisation) */
START_TEST(test_relin_threshold) {
  static qmb_data d0;
  static qmb_state xs[QMB_MAX_BODIES];
  static qmb_real Ns[QMB_MAX_BODIES][144];
  rng_t r = {43};
  qmb_model m;
  setup(&r, &m, 5, chain5, 1, 1);
  d0 = d;
  m.opt.max_lin = 1;
  const qmb_status st = qmb_project_pos(&m, &d);
  const int iter = d.iter;
  ck_assert(iter >= 2);
  memcpy(xs, d.x, sizeof xs);
  memcpy(Ns, d.N, sizeof Ns);
  d = d0;
  m.opt.max_lin = m.opt.max_iter;
  m.opt.relin_rot = 1e3;
  ck_assert_int_eq(qmb_project_pos(&m, &d), st);
  ck_assert_int_eq(d.iter, iter);
  ck_assert(memcmp(d.x, xs, sizeof(qmb_state) * (size_t)m.nbody) == 0);
  ck_assert(memcmp(d.N, Ns, sizeof Ns) == 0);
}
END_TEST

/* a position that is not a number: the residual says so (NaN), and the
 * projection fails and keeps the unconstrained estimate */
START_TEST(test_nan_state_keeps_estimate) {
  rng_t r = {47};
  qmb_model m;
  setup(&r, &m, 5, chain5, -1, 1);
  d.x[2].p[1] = (qmb_real)NAN;
  static qmb_state xs[QMB_MAX_BODIES];
  memcpy(xs, d.x, sizeof xs);
  ck_assert_int_eq(qmb_project_pos(&m, &d), QMB_WARN_PROJECTION);
  ck_assert(d.faults & QMB_FAULT_POS_PROJ);
  ck_assert(isnan(d.res_pos_before));
  ck_assert(memcmp(d.x, xs, sizeof(qmb_state) * (size_t)m.nbody) == 0);
}
END_TEST

int main(void) {
  const check_test tests[] = {{test_two_bodies, 3},
                              {test_chain5, 4},
                              {test_branched, 4},
                              {test_unmeasured_hinge, 6},
                              {test_chord_default, 6},
                              {test_chord_relin, 6},
                              {test_worse_refused, 1},
                              {test_motion_kalman, 2},
                              {test_factorisation_failure_keeps_estimate, 1},
                              {test_root_contact, 2},
                              {test_common_mode_partial, 2},
                              {test_own_part_partial, 5},
                              {test_small_pivot_flagged, 1},
                              {test_overflow_keeps_estimate, 2},
                              {test_common_floor, 1},
                              {test_common_broken_reset, 1},
                              {test_common_broken_reset_one_of_two, 1},
                              {test_relin_threshold, 1},
                              {test_nan_state_keeps_estimate, 1}};
  return CHECK_RUN_TABLE("project", "core", 120, tests);
}
