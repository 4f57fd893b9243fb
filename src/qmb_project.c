/* qmb_project.c - covariance-weighted projection onto the constraints
 * (paper sec. 6).
 *
 * Position constraints C(x) = 0 are solved for the weighted nearest point
 * min (x - x0)^T Sigma^-1 (x - x0) (W = Sigma^-1, eq. 24) by Gauss-Newton on
 * its KKT conditions: at iterate x_j = x0 [+] delta_j,
 *   (J Sigma_pp J^T + alpha) lambda = -C(x_j) + J delta_j          (eq. 29)
 *   delta_{j+1} = Sigma[:, pose] J^T lambda, x_{j+1} = x0 [+] delta_{j+1}  (eq. 31)
 * with J the Jacobian at x_j with respect to the error coordinates of x0
 * (world-frame Jacobian times the left Jacobian of SO(3) at delta_j's
 * rotation). Unlike re-linearising around x_j alone, the J delta_j term
 * makes the fixed point the exact weighted nearest feasible point; alpha (the
 * compliance) keeps J Sigma J^T factorisable when constraints are redundant
 * (double support) and makes the constraints soft by that variance.
 * The Sigma[:, pose] factor moves velocities with the poses through the
 * pose-velocity cross covariance (eq. 31).
 * Motion constraints are linear in (v, w): one solve with Sigma_vv (eq. 35).
 * Option cov_project applies Simon & Chia's covariance projection
 * Sigma -= Sigma J^T A^-1 J Sigma to each body's block (the block-diagonal
 * part, as eq. 11 keeps bodies uncorrelated). */
#include "qmb_internal.h"
#include "qmb_la.h"
#include "qmb_quat.h"

#define NX QMB_NX

/* row i of a block side's Jacobian times the 6-vector v (stride st),
 * skipping the structural zeros of its form */
static inline qmb_real jdot(const qmb_block *bk, int side, int i, const qmb_real *v, int st) {
  const qmb_real *Ji = bk->J[side][i];
  if (bk->form == QMB_FORM_ANG) return Ji[3 + i] * v[(3 + i) * st];
  qmb_real t = Ji[3] * v[3 * st] + Ji[4] * v[4 * st] + Ji[5] * v[5 * st];
  return bk->form == QMB_FORM_LIN ? t + Ji[i] * v[i * st] : t;
}

/* G = Sigma_body[:, sub..sub+5] J^T for every block side; rows r0..11 */
static void compute_G(qmb_data *d, int nblk, int sub, int r0) {
  qmb_scratch *s = &d->scratch;
  for (int k = 0; k < nblk; k++) {
    qmb_block *bk = &s->blk[k];
    for (int side = 0; side < 2; side++) {
      int b = bk->body[side];
      if (b < 0) continue;
      const qmb_real *P = d->P[b];
      for (int r = r0; r < NX; r++) {
        const qmb_real *Pr = P + r * NX + sub;
        for (int j = 0; j < bk->nrow; j++) bk->G[side][r][j] = jdot(bk, side, j, Pr, 1);
      }
    }
  }
}

/* A = J Sigma J^T + diag(comp) (lower triangle), n = nrow, lda = n. Blocks
 * couple only through a shared body, so row i of A is zero left of first[i]
 * (the first block sharing a body); the factorisation skips those zeros. */
static void assemble(qmb_data *d, int nblk, int n, int sub) {
  qmb_scratch *s = &d->scratch;
  qmb_real *A = s->A;
  for (int k = 0; k < nblk; k++) {
    const qmb_block *bk = &s->blk[k];
    int f = bk->row0;
    for (int l = 0; l < k && f == bk->row0; l++) {
      const qmb_block *bl = &s->blk[l];
      for (int sk = 0; sk < 2; sk++) {
        for (int sl = 0; sl < 2; sl++) {
          if (bk->body[sk] >= 0 && bk->body[sk] == bl->body[sl]) f = bl->row0;
        }
      }
    }
    for (int i = 0; i < bk->nrow; i++) {
      int r = bk->row0 + i;
      s->first[r] = f;
      for (int c = f; c <= r; c++) A[r * n + c] = 0;
    }
  }
  for (int k = 0; k < nblk; k++) {
    const qmb_block *bk = &s->blk[k];
    for (int l = 0; l <= k; l++) {
      const qmb_block *bl = &s->blk[l];
      for (int sk = 0; sk < 2; sk++) {
        int b = bk->body[sk];
        if (b < 0) continue;
        for (int sl = 0; sl < 2; sl++) {
          if (bl->body[sl] != b) continue;
          /* rows of k times columns of l: J_k G_l[sub..sub+5] */
          for (int i = 0; i < bk->nrow; i++) {
            qmb_real *Arow = A + (bk->row0 + i) * n + bl->row0;
            int jmax = (l == k) ? i + 1 : bl->nrow; /* lower triangle only */
            for (int j = 0; j < jmax; j++) Arow[j] += jdot(bk, sk, i, &bl->G[sl][sub][j], 3);
          }
        }
      }
    }
    for (int i = 0; i < bk->nrow; i++) A[(bk->row0 + i) * n + bk->row0 + i] += bk->comp[i];
  }
}

/* factor A and solve for lambda from the blocks' rhs; then delta = G lambda
 * (rows r0..11) for every body; G is computed for rows g0..11 (g0 <= r0).
 * Returns 0 on success. */
static int solve(const qmb_model *m, qmb_data *d, int nblk, int n, int sub, int g0, int r0,
                 qmb_real (*delta)[NX]) {
  qmb_scratch *s = &d->scratch;
  compute_G(d, nblk, sub, g0);
  assemble(d, nblk, n, sub);
  qmb_real mr = 1;
  if (qmb_la_chol_env(s->A, n, n, s->first, &mr) != 0) {
    d->min_pivot = 0;
    return -1;
  }
  if (mr < d->min_pivot) d->min_pivot = mr;
  if (mr < m->opt.pivot_warn) d->faults |= QMB_FAULT_SMALL_PIVOT;
  for (int k = 0; k < nblk; k++) {
    for (int i = 0; i < s->blk[k].nrow; i++) s->lam[s->blk[k].row0 + i] = s->blk[k].rhs[i];
  }
  qmb_la_chol_solve_env(s->A, n, n, s->first, s->lam);
  if (!qmb_la_finite(s->lam, n)) return -1;
  for (int b = 0; b < m->nbody; b++) qmb_la_zero(delta[b], NX);
  for (int k = 0; k < nblk; k++) {
    const qmb_block *bk = &s->blk[k];
    const qmb_real *lam = s->lam + bk->row0;
    for (int side = 0; side < 2; side++) {
      int b = bk->body[side];
      if (b < 0) continue;
      for (int r = r0; r < NX; r++) {
        qmb_real t = 0;
        for (int j = 0; j < bk->nrow; j++) t += bk->G[side][r][j] * lam[j];
        delta[b][r] += t;
      }
    }
  }
  return 0;
}

/* Simon & Chia: Sigma_b -= G_b A^-1 G_b^T with the full 12 rows of G (so the
 * pose-velocity cross covariance shrinks with its blocks and the result stays
 * positive semi-definite), A factored in s->A. A body whose result does not
 * factor keeps its covariance (flagged). */
static void cov_project(const qmb_model *m, qmb_data *d, int nblk, int n) {
  qmb_scratch *s = &d->scratch;
  const int r0 = 0;
  for (int b = 0; b < m->nbody; b++) {
    int first = n;
    for (int r = r0; r < NX; r++) {
      for (int i = 0; i < n; i++) s->Y[r][i] = 0;
    }
    for (int k = 0; k < nblk; k++) {
      const qmb_block *bk = &s->blk[k];
      for (int side = 0; side < 2; side++) {
        if (bk->body[side] != b) continue;
        if (bk->row0 < first) first = bk->row0;
        for (int r = r0; r < NX; r++) {
          for (int j = 0; j < bk->nrow; j++) s->Y[r][bk->row0 + j] += bk->G[side][r][j];
        }
      }
    }
    if (first == n) continue; /* body not constrained */
    for (int r = r0; r < NX; r++) qmb_la_fwd_subst_env(s->A, n, n, s->first, s->Y[r], first);
    qmb_real *Pn = s->Pn;
    for (int r = 0; r < NX; r++) {
      for (int c = r; c < NX; c++) {
        qmb_real t = 0;
        for (int i = first; i < n; i++) t += s->Y[r][i] * s->Y[c][i];
        Pn[r * NX + c] = Pn[c * NX + r] = d->P[b][r * NX + c] - t;
      }
    }
    /* variances near zero (hard constraints) get the floor, then the result
     * must factor to be accepted */
    for (int r = 0; r < NX; r++) {
      if (!(Pn[r * NX + r] > m->opt.var_min)) Pn[r * NX + r] = m->opt.var_min;
    }
    if (qmb_cov_hygiene(&m->opt, Pn)) d->body_faults[b] |= QMB_FAULT_COV_CLAMP;
    qmb_la_copy(s->L, Pn, NX * NX);
    if (qmb_la_chol(s->L, NX, NX, NULL) != 0 || !qmb_la_finite(Pn, NX * NX)) {
      d->body_faults[b] |= QMB_FAULT_UPDATE;
      continue;
    }
    qmb_la_copy(d->P[b], Pn, NX * NX);
  }
}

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

static void apply_pose_delta(const qmb_model *m, qmb_data *d, qmb_real (*delta)[NX]) {
  qmb_scratch *s = &d->scratch;
  for (int b = 0; b < m->nbody; b++) {
    qmb_state *x = &d->x[b];
    *x = s->x0[b];
    for (int i = 0; i < 3; i++) {
      x->p[i] += delta[b][i];
      x->v[i] += delta[b][6 + i];
      x->w[i] += delta[b][9 + i];
    }
    qmb_quat_boxplus(x->q, delta[b] + 3);
  }
}

qmb_status qmb_project_pos(const qmb_model *m, qmb_data *d) {
  qmb_scratch *s = &d->scratch;
  const qmb_real tol = m->opt.tol;
  int nrow = 0, nblk = 0, done = 0, factored = 0;
  d->iter = 0;
  for (int b = 0; b < m->nbody; b++) {
    s->x0[b] = d->x[b];
    qmb_la_zero(s->delta_prev[b], NX);
  }
  for (int it = 0;; it++) {
    nblk = qmb_constraint_pos(m, d, &nrow);
    qmb_real res = max_residual(d, nblk);
    if (it == 0) d->res_pos_before = res;
    d->res_pos_after = res;
    d->nrow_pos = nrow;
    /* with cov_project, one factorisation is always done: the constraints
     * carry information even when they already hold */
    if (nblk == 0 || done || (res <= tol && (factored || !m->opt.cov_project)) ||
        (factored && max_mismatch(d, nblk) <= tol)) {
      done = 1;
      break;
    }
    if (it == m->opt.max_iter) break;
    /* Jacobian wrt the error coordinates of x0, rhs = -C + J delta_j */
    for (int k = 0; k < nblk; k++) {
      qmb_block *bk = &s->blk[k];
      for (int i = 0; i < bk->nrow; i++) bk->rhs[i] = -bk->c[i];
      for (int side = 0; side < 2; side++) {
        int b = bk->body[side];
        if (b < 0) continue;
        const qmb_real *dp = s->delta_prev[b];
        qmb_real Jl[9];
        qmb_so3_jl(Jl, dp + 3);
        for (int i = 0; i < bk->nrow; i++) {
          qmb_real *Ji = bk->J[side][i];
          qmb_real t0 = Ji[3], t1 = Ji[4], t2 = Ji[5];
          Ji[3] = t0 * Jl[0] + t1 * Jl[3] + t2 * Jl[6];
          Ji[4] = t0 * Jl[1] + t1 * Jl[4] + t2 * Jl[7];
          Ji[5] = t0 * Jl[2] + t1 * Jl[5] + t2 * Jl[8];
          for (int c = 0; c < 6; c++) bk->rhs[i] += Ji[c] * dp[c];
        }
      }
    }
    if (solve(m, d, nblk, nrow, 0, 0, 0, s->delta) != 0) {
      /* keep the unconstrained estimate */
      for (int b = 0; b < m->nbody; b++) d->x[b] = s->x0[b];
      d->res_pos_after = d->res_pos_before;
      d->faults |= QMB_FAULT_POS_PROJ;
      return QMB_WARN_PROJECTION;
    }
    factored = 1;
    d->iter++;
    qmb_real change = 0;
    for (int b = 0; b < m->nbody; b++) {
      for (int i = 0; i < NX; i++) {
        qmb_real t = QMB_FABS(s->delta[b][i] - s->delta_prev[b][i]);
        if (i < 6 && t > change) change = t;
        s->delta_prev[b][i] = s->delta[b][i];
      }
    }
    apply_pose_delta(m, d, s->delta);
    if (change <= tol) done = 1;
  }
  /* a Gauss-Newton step may overshoot far from the solution: an iteration
   * that ends with much larger violations than it started with (soft
   * constraints may trade a little between rows) is not taken */
  if (factored && !(d->res_pos_after <= 4 * d->res_pos_before + 10 * tol)) {
    for (int b = 0; b < m->nbody; b++) d->x[b] = s->x0[b];
    d->res_pos_after = d->res_pos_before;
    d->faults |= QMB_FAULT_POS_PROJ;
    return QMB_WARN_PROJECTION;
  }
  if (factored && m->opt.cov_project) {
    /* the factor of the last solve is still in s->A, its blocks were
     * overwritten by the final residual evaluation only in c */
    cov_project(m, d, nblk, nrow);
  }
  if (!done) {
    d->faults |= QMB_FAULT_NOT_CONV;
    return QMB_WARN_NOT_CONVERGED;
  }
  return QMB_OK;
}

qmb_status qmb_project_vel(const qmb_model *m, qmb_data *d) {
  qmb_scratch *s = &d->scratch;
  int nrow = 0;
  int nblk = qmb_constraint_vel(m, d, &nrow);
  d->nrow_vel = nrow;
  d->res_vel_before = d->res_vel_after = max_residual(d, nblk);
  if (nblk == 0) return QMB_OK;
  for (int k = 0; k < nblk; k++) {
    for (int i = 0; i < s->blk[k].nrow; i++) s->blk[k].rhs[i] = -s->blk[k].c[i];
  }
  /* the mean moves only in (v, w) (eq. 33); the covariance projection needs
   * the pose rows of G too */
  if (solve(m, d, nblk, nrow, 6, m->opt.cov_project ? 0 : 6, 6, s->delta) != 0) {
    d->faults |= QMB_FAULT_VEL_PROJ;
    return QMB_WARN_PROJECTION;
  }
  for (int b = 0; b < m->nbody; b++) {
    for (int i = 0; i < 3; i++) {
      d->x[b].v[i] += s->delta[b][6 + i];
      d->x[b].w[i] += s->delta[b][9 + i];
    }
  }
  if (m->opt.cov_project) cov_project(m, d, nblk, nrow);
  /* residual after the solve: the rows are linear in (v, w), so
   * C + J delta = C + J Sigma J^T lambda = -alpha lambda exactly (no second
   * evaluation of the constraints) */
  qmb_real r = 0;
  for (int k = 0; k < nblk; k++) {
    const qmb_block *bk = &s->blk[k];
    for (int i = 0; i < bk->nrow; i++) {
      qmb_real t = QMB_FABS(bk->comp[i] * s->lam[bk->row0 + i]);
      if (t > r) r = t;
    }
  }
  d->res_vel_after = r;
  return QMB_OK;
}
