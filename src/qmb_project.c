/* qmb_project.c - covariance-weighted projection onto the constraints
 * (paper sec. 6).
 *
 * The prior of the projection is the filters' estimate with the covariance
 * structure of qmb_common.c: body b's error is n_b + T_b e_root, its own
 * part n_b ~ N(0, N_b) independent of the others, and the common mode
 * e_c = (e_root, biases, anchors) ~ N(0, Pc). The weighted nearest feasible
 * point (W = Sigma^-1, eq. 24) of that prior is found by Gauss-Newton on the
 * KKT conditions: at the iterate (n_j, e_j),
 *   (J Sigma J^T + alpha) lambda = -C(x_j) + J delta_j              (eq. 29)
 *   n_{j+1} = N J^T lambda,  e_{j+1} = Pc U^T lambda                 (eq. 31)
 * with J the constraints' Jacobian with respect to the bodies' error
 * coordinates at the step's start x0 and U = J T the common-mode columns.
 * A rigid motion of the whole robot keeps every joint satisfied (J T = 0 on
 * joint rows), so
 *   J Sigma J^T = J N J^T + U Pc U^T
 * where U is non-zero on contact rows only: joint rows couple through the
 * bodies they share, contact rows also with each other. With the blocks in
 * the order of qmb_constraint_order the matrix stays narrow-banded (the
 * envelope Cholesky skips the zeros). The J delta_j term makes the fixed
 * point the exact weighted nearest feasible point; alpha (the compliance)
 * keeps the system factorisable when constraints are redundant (double
 * support) and makes the constraints soft by that variance.
 * The covariances follow (Simon & Chia): N_b -= G_b A^-1 G_b^T for every
 * body's own part (G_b = N_b J_b^T), Pc -= Gc A^-1 Gc^T for the common
 * mode (Gc = Pc U^T); the cross covariances the update creates between the
 * bodies' own parts are not kept (eq. 11).
 * Motion constraints are linear in (v, w): one solve (eq. 35); its gains
 * move every state through its covariance with (v, w) (the velocities'
 * information reaches the pose, the biases and the anchors). Its
 * covariance update is applied to the common mode only: the bodies' own
 * parts keep what the position projection left (conservative - those
 * covariances stay larger than the optimal posterior's). Measured on the
 * ideal 20 s walk (seed 1): 5.5 mm CoM error at the end against 8.6 mm
 * with the own parts updated too (the dropped cross-body terms make the
 * second update over-confident), and one covariance update fewer a step.
 * A contact block whose multipliers are improbable given every other row
 * (chi^2 above opt.slip_gate, after the first solve) means its foot
 * slipped: the contact's rows leave the factored system by a rank-|K|
 * correction (drop: no second factorisation) and its anchor goes to the
 * foot after the projection (QMB_FAULT_SLIP).
 * Here: the position projection's iteration and the motion projection;
 * the linear system is in qmb_project_sys.c, the covariance updates in
 * qmb_project_cov.c, the slip test and the dropped rows in
 * qmb_project_drop.c. */
#include "qmb_project.h"
#include "qmb_quat.h"

#define NX QMB_NX
#define NC QMB_NC

/* how far the constraints are from what the last linear solve predicted
 * (C + J d = -alpha lambda): the linearisation error. Small means another
 * Gauss-Newton iteration would change nothing that matters. */
static qmb_real max_mismatch(const qmb_data *d, int nblk) {
  qmb_real r = 0;
  for (int k = 0; k < nblk; k++) {
    const qmb_block *bk = &d->scratch.blk[k];
    for (int i = 0; i < bk->nrow; i++) {
      qmb_real t = QMB_FABS(bk->c[i] + bk->comp[i] * d->scratch.lam[bk->row0 + i]);
      if (t > r || !qmb_finite(t)) r = t;
    }
  }
  return r;
}

static qmb_real max_residual(const qmb_data *d, int nblk) {
  qmb_real r = 0;
  for (int k = 0; k < nblk; k++) {
    qmb_real t = qmb_la_maxabs(d->scratch.blk[k].c, d->scratch.blk[k].nrow);
    if (t > r || !qmb_finite(t)) r = t;
  }
  return r;
}

/* the state at the step's start plus the displacements: every body's own
 * part, then the whole robot moved rigidly by the common mode's root part;
 * biases and anchors */
static void apply_delta(const qmb_model *m, qmb_data *d, qmb_real (*delta)[NX],
                        const qmb_real *dc) {
  qmb_scratch *s = &d->scratch;
  for (int b = 0; b < m->nbody; b++) {
    d->x[b] = s->x0[b];
    if (b > 0) qmb_state_boxplus(&d->x[b], delta[b]);
  }
  qmb_cm_rigid(m->nbody, d->x, dc);
  for (int i = 0; i < 3; i++) {
    d->gyro_bias[i] = s->bias0[i] + qmb_cm_bg_step(d, dc, i);
    d->acc_bias[i] = s->bias0[3 + i] + (d->ba_hold > 0 ? 0 : dc[QMB_CM_BA + i]);
  }
  for (int c = 0; c < m->ncontact; c++) {
    if (!d->contact_active[c]) continue;
    const qmb_real *da = dc + QMB_CM_ANCHOR(c);
    for (int i = 0; i < 3; i++) d->anchor_pos[c][i] = s->anchor_pos0[c][i] + da[i];
    qmb_la_copy(d->anchor_quat[c], s->anchor_quat0[c], 4);
    qmb_quat_boxplus(d->anchor_quat[c], da + 3);
  }
}

static void save_start(const qmb_model *m, qmb_data *d) {
  qmb_scratch *s = &d->scratch;
  for (int b = 0; b < m->nbody; b++) {
    s->x0[b] = d->x[b];
    qmb_la_zero(s->delta_prev[b], NX);
  }
  for (int c = 0; c < m->ncontact; c++) {
    qmb_la_copy(s->anchor_pos0[c], d->anchor_pos[c], 3);
    qmb_la_copy(s->anchor_quat0[c], d->anchor_quat[c], 4);
  }
  qmb_la_copy(s->bias0, d->gyro_bias, 3);
  qmb_la_copy(s->bias0 + 3, d->acc_bias, 3);
  qmb_la_zero(s->dc_prev, NC);
}

static void restore_start(const qmb_model *m, qmb_data *d) {
  qmb_scratch *s = &d->scratch;
  for (int b = 0; b < m->nbody; b++) {
    d->x[b] = s->x0[b];
    qmb_la_zero(s->delta[b], NX);
  }
  qmb_la_zero(s->dc, NC);
  qmb_la_copy(d->gyro_bias, s->bias0, 3);
  qmb_la_copy(d->acc_bias, s->bias0 + 3, 3);
  for (int c = 0; c < m->ncontact; c++) {
    qmb_la_copy(d->anchor_pos[c], s->anchor_pos0[c], 3);
    qmb_la_copy(d->anchor_quat[c], s->anchor_quat0[c], 4);
  }
}

/* Gauss-Newton on the KKT conditions, then a chord method: the first
 * iteration linearises at the step's start, factors and solves; up to
 * opt.max_lin - 1 later ones linearise anew at the iterate when the
 * correction so far turns a body by more than opt.relin_rot; any other
 * re-evaluates only the constraints at the iterate x_j and solves with the
 * last factor,
 *   A lambda_j = -C(x_j) + J Sigma J^T lambda_{j-1}
 * (J n_j + U e_j = J Sigma J^T lambda_{j-1}: the displacements are the
 * previous multipliers' own). Its fixed point has alpha lambda = -C(x*), the
 * soft constraints hold, and the displacement Sigma J^T lambda with the
 * Jacobians of the last linearisation point, which differ from the
 * solution's by the rotation in between: nothing in a step that converges
 * in one iteration (nearly every step), a small loss of optimality in one
 * with a large correction (test_project: gradient 0.6 % of the prior's
 * with tenths of a radian; 5 % without the second linearisation). A chord
 * iteration costs one constraint evaluation and one triangular solve (a
 * third of a linearisation on the Geode estimate): max_iter and max_lin
 * bound the worst case. */

/* the largest rotation of the correction so far: every body's own part
 * and the whole robot's (the common mode's root rotation) */
static qmb_real turned(const qmb_model *m, const qmb_data *d) {
  const qmb_scratch *s = &d->scratch;
  qmb_real r = qmb_la_maxabs(s->dc_prev + 3, 3);
  for (int b = 1; b < m->nbody; b++) {
    qmb_real t = qmb_la_maxabs(s->delta_prev[b] + 3, 3);
    if (t > r) r = t;
  }
  return r;
}

/* the projection failed: keep the unconstrained estimate */
static qmb_status pos_failed(const qmb_model *m, qmb_data *d) {
  restore_start(m, d);
  d->res_pos_after = d->res_pos_before;
  d->faults |= QMB_FAULT_POS_PROJ;
  return QMB_WARN_PROJECTION;
}

/* a linearisation at the iterate, factored and solved; with gate, the slip
 * test after it: a foot that slipped has its rows leave the system (its
 * anchor goes to the foot after the projection). 0 on success */
static int relinearize(const qmb_model *m, qmb_data *d, int nblk, int nrow, int gate) {
  if (qmb_prj_linearize(m, d, nblk, nrow) != 0) return -1;
  if (gate) {
    unsigned sl = qmb_prj_slipped(m, d, nblk, nrow, QMB_KIND_CPOS);
    if (sl && qmb_prj_drop(m, d, nblk, nrow, sl) != 0) return -1;
  }
  return 0;
}

/* a chord iteration, rhs = -C(x_j) + J Sigma J^T lambda_{j-1}, solved with
 * the last factor; 0 on success. The last solve had (J Sigma J^T +
 * diag(comp)) lambda = rhs, so J Sigma J^T lambda = rhs - comp lambda
 * (to the solve's rounding: no product with the factor). The blocks still
 * hold that solve's rhs and comp: a constraint evaluation writes no rhs,
 * and a position row's compliance is its option's (a dropped row's 1) */
static int chord(const qmb_model *m, qmb_data *d, int nblk, int nrow) {
  qmb_scratch *s = &d->scratch;
  for (int k = 0; k < nblk; k++) {
    qmb_block *bk = &s->blk[k];
    const qmb_real *lam = s->lam + bk->row0;
    for (int i = 0; i < bk->nrow; i++) bk->rhs[i] = (bk->rhs[i] - bk->comp[i] * lam[i]) - bk->c[i];
  }
  return qmb_prj_solve(m, d, nblk, nrow, s->delta, s->dc);
}

/* the iterate moved to the new displacements; returns how far they moved
 * (the largest change of a pose or an anchor) */
static qmb_real take_step(const qmb_model *m, qmb_data *d) {
  qmb_scratch *s = &d->scratch;
  qmb_real change = 0;
  for (int b = 0; b < m->nbody; b++) {
    for (int i = 0; i < NX; i++) {
      qmb_real t = QMB_FABS(s->delta[b][i] - s->delta_prev[b][i]);
      if (i < 6 && t > change) change = t;
      s->delta_prev[b][i] = s->delta[b][i];
    }
  }
  for (int i = 0; i < NC; i++) {
    qmb_real t = QMB_FABS(s->dc[i] - s->dc_prev[i]);
    if (i >= QMB_CM_ANCHOR(0) && t > change) change = t;
    s->dc_prev[i] = s->dc[i];
  }
  apply_delta(m, d, s->delta, s->dc);
  return change;
}

qmb_status qmb_project_pos(const qmb_model *m, qmb_data *d) {
  qmb_scratch *s = &d->scratch;
  const qmb_real tol = m->opt.tol;
  int nrow = 0, nblk = 0, done = 0, factored = 0, gated = 0, nlin = 0;
  d->iter = 0;
  s->drop = 0;
  save_start(m, d);
  for (int it = 0;; it++) {
    /* linearise at the start, and at the next max_lin - 1 iterates if the
     * correction so far turns a body by more than relin_rot: the Jacobians'
     * change since then is of that order (a chord step with a smaller one
     * converges about as fast and costs a third); and whenever the factor
     * has made way for its inverse. (Decided before the evaluation, which
     * changes none of it: the Jacobians are evaluated only for a
     * linearisation; a chord step and the last evaluation need the rows'
     * values alone) */
    const int relin = factored && ((nlin < m->opt.max_lin && turned(m, d) > m->opt.relin_rot) ||
                                   s->inv_from < nrow);
    const int jac = !done && it < m->opt.max_iter && (!factored || relin);
    nblk = qmb_constraint_pos(m, d, &nrow, jac);
    qmb_prj_drop_zero(d, nblk);
    qmb_real res = max_residual(d, nblk);
    if (it == 0) d->res_pos_before = res;
    d->res_pos_after = res;
    d->nrow_pos = nrow;
    /* one factorisation is always done: the constraints carry information
     * even when they already hold */
    if (nblk == 0 || done || (factored && max_mismatch(d, nblk) <= tol)) {
      done = 1;
      break;
    }
    if (it == m->opt.max_iter) break;
    if (!factored || relin) {
      if (relinearize(m, d, nblk, nrow, !gated) != 0) return pos_failed(m, d);
      nlin++;
      gated = 1;
      factored = 1;
    } else if (chord(m, d, nblk, nrow) != 0) {
      return pos_failed(m, d);
    }
    d->iter++;
    if (take_step(m, d) <= tol) done = 1;
  }
  /* an iteration that ends with much larger violations than it started with
   * (soft constraints may trade a little between rows) is not taken */
  if (factored && !(d->res_pos_after <= 4 * d->res_pos_before + 10 * tol)) return pos_failed(m, d);
  if (factored) {
    /* the factor is still in s->A, G and Gc are the start's: the last
     * constraint evaluation rewrote only J and c of the blocks */
    qmb_prj_cov_update_bodies(m, d, nblk, nrow);
    qmb_prj_cov_update_common(m, d, nrow);
  }
  d->nrow_pos = nrow - (s->drop ? s->ndrop : 0);
  qmb_prj_reanchor(m, d, s->drop);
  if (!done) {
    d->faults |= QMB_FAULT_NOT_CONV;
    return QMB_WARN_NOT_CONVERGED;
  }
  return QMB_OK;
}

qmb_status qmb_project_vel(const qmb_model *m, qmb_data *d) {
  qmb_scratch *s = &d->scratch;
  int nrow = 0;
  s->drop = 0;
  save_start(m, d);
  int nblk = qmb_constraint_vel(m, d, &nrow, 0);
  d->res_vel_before = d->res_vel_after = max_residual(d, nblk);
  d->nrow_vel = nrow;
  if (nblk == 0) return QMB_OK;
  int ok = qmb_prj_motion_solve(m, d, nblk, nrow) == 0;
  if (ok) {
    /* a loaded foot that moves is slipping: its zero-velocity rows leave
     * the system, and its anchor goes to the foot */
    unsigned sl = qmb_prj_slipped(m, d, nblk, nrow, QMB_KIND_CVEL);
    if (sl) {
      ok = qmb_prj_drop(m, d, nblk, nrow, sl) == 0;
      d->nrow_vel = nrow - s->ndrop;
    }
  }
  if (!ok) {
    d->faults |= QMB_FAULT_VEL_PROJ;
    return QMB_WARN_PROJECTION;
  }
  apply_delta(m, d, s->delta, s->dc);
  qmb_prj_cov_update_common(m, d, nrow);
  qmb_prj_reanchor(m, d, s->drop);
  /* residual after the solve: the rows are linear in (v, w) at the prior's
   * poses, so C + J delta = C + J Sigma J^T lambda = -alpha lambda exactly
   * (no second evaluation of the constraints; the poses the update moves
   * through their correlations with the velocities change the rows' lever
   * arms, which this figure leaves out); the dropped rows are out */
  qmb_real r = 0;
  for (int k = 0; k < nblk; k++) {
    const qmb_block *bk = &s->blk[k];
    if (qmb_prj_is_dropped(s, bk)) continue;
    for (int i = 0; i < bk->nrow; i++) {
      qmb_real t = QMB_FABS(bk->comp[i] * s->lam[bk->row0 + i]);
      if (t > r) r = t;
    }
  }
  d->res_vel_after = r;
  return QMB_OK;
}
