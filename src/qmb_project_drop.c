/* qmb_project_drop.c - slips in the projection (qmb_project.c): the slip
 * test of the contact blocks' multipliers, and a slipped contact's rows
 * taken out of the factored system (its anchor moved to the foot after the
 * projection).
 *
 * A slipped contact's foot moved against its anchor, so the anchor holds
 * no information in this step. Its rows K become decoupled rows of the
 * identity (zero Jacobians, compliance 1, zero right-hand side: lambda_K =
 * 0), which is the reduced system with K taken out. The factor's rows
 * before K do not depend on them, so only the rows from K's first on are
 * assembled and factored again (the contacts sit in the middle of the
 * block order: about half of the system). A later linearisation evaluates
 * the rows K as zero too (drop_zero). */
#include "qmb_project.h"

/* the dropped contact's rows after a constraint evaluation: nothing */
void qmb_prj_drop_zero(qmb_data *d, int nblk) {
  qmb_scratch *s = &d->scratch;
  if (!s->drop) return;
  for (int k = 0; k < nblk; k++) {
    qmb_block *bk = &s->blk[k];
    if (!qmb_prj_is_dropped(s, bk)) continue;
    memset(bk->J, 0, sizeof bk->J);
    for (int i = 0; i < bk->nrow; i++) {
      bk->c[i] = 0;
      bk->comp[i] = 1;
    }
  }
}

/* take contact mask's rows out of the factored, solved system: they
 * become decoupled rows of the identity with a zero right-hand side, the
 * factor is made again from their first row on (the rows before do not
 * depend on them), then the solve again for lambda and the displacements
 * (their multipliers are exactly 0, so their Jlin and Gc move nothing; the
 * assembly and the covariance updates leave their blocks out). 0 on
 * success. */
int qmb_prj_drop(const qmb_model *m, qmb_data *d, int nblk, int n, unsigned mask) {
  qmb_scratch *s = &d->scratch;
  int from = n;
  s->ndrop = 0;
  s->drop = mask;
  for (int k = 0; k < nblk; k++) {
    qmb_block *bk = &s->blk[k];
    if (!qmb_prj_is_dropped(s, bk)) continue;
    if (bk->row0 < from) from = bk->row0;
    s->ndrop += bk->nrow;
    for (int i = 0; i < bk->nrow; i++) {
      bk->comp[i] = 1;
      bk->rhs[i] = 0;
    }
  }
  if (qmb_prj_refactor(m, d, nblk, n, from) != 0) return -1;
  return qmb_prj_solve(m, d, nblk, n, s->delta, s->dc);
}

/* The slip test of a contact block k, after the solve: its Lagrange
 * multipliers lambda_k have the covariance (A^-1)_kk if the block's noise
 * model holds; t = lambda_k^T (A^-1)_kk^-1 lambda_k is its chi^2 given
 * every other row (a leave-one-out innovation test: a foot that moves
 * against its anchor, while the kinematics and the other constraints hold,
 * has a large multiplier). (A^-1)_kk^-1 is the Schur complement of the
 * other rows in A, so t <= lambda_k^T A_kk lambda_k = |L_k^T lambda_k|^2
 * (L_k: the factor's rows of k): a bound from one pass over those rows,
 * measured 1.05-2 times t on the realistic walk. Only a block whose bound
 * exceeds the gate (2-3 % of them) gets the exact figure, (A^-1)_kk = Y^T Y
 * with Y = L^-1 E_k (forward substitutions from the block's first row).
 * The factor stays, for the chord iterations and for taking the rows out
 * (drop). Returns t, or the bound when that is at most `gate`. */
qmb_real qmb_prj_contact_chi2(const qmb_data *d, const qmb_block *bk, int n, qmb_real gate) {
  const qmb_scratch *s = &d->scratch;
  qmb_real M[9], l[3], Y[3][QMB_MAX_ROWS];
  const int r0 = bk->row0, f0 = s->first[r0];
  for (int i = 0; i < bk->nrow; i++) l[i] = s->lam[r0 + i];
  qmb_real bound = 0;
  for (int k = f0; k < r0 + bk->nrow; k++) {
    qmb_real v = 0;
    for (int i = 0; i < bk->nrow; i++) {
      if (k >= s->first[r0 + i] && k <= r0 + i) v += s->A[AT(r0 + i, k)] * l[i];
    }
    bound += v * v;
  }
  if (bound <= gate) return bound;
  for (int j = 0; j < bk->nrow; j++) {
    qmb_la_zero(Y[j] + r0, n - r0);
    Y[j][r0 + j] = 1;
    qmb_la_fwd_subst_env(s->A, n, QMB_LA_PACKED, s->first, s->rdiag, Y[j], r0);
  }
  for (int i = 0; i < bk->nrow; i++) {
    for (int j = 0; j <= i; j++) {
      qmb_real t = 0;
      for (int r = r0 + i; r < n; r++) t += Y[i][r] * Y[j][r];
      M[i * 3 + j] = M[j * 3 + i] = t;
    }
  }
  if (qmb_la_chol(M, bk->nrow, 3, NULL) != 0) return 0;
  qmb_la_fwd_subst(M, bk->nrow, 3, l, 0);
  qmb_real t = 0;
  for (int i = 0; i < bk->nrow; i++) t += l[i] * l[i];
  return t;
}

/* the contact whose blocks of kind `kind` fail the slip gate worst, as a
 * bit mask (0: none) */
unsigned qmb_prj_slipped(const qmb_model *m, qmb_data *d, int nblk, int n, int kind) {
  if (!(m->opt.slip_gate > 0)) return 0;
  qmb_real worst = m->opt.slip_gate;
  int c = -1;
  for (int k = 0; k < nblk; k++) {
    const qmb_block *bk = &d->scratch.blk[k];
    if (bk->contact < 0 || bk->kind != kind) continue;
    qmb_real t = qmb_prj_contact_chi2(d, bk, n, m->opt.slip_gate);
    if (t > worst) {
      worst = t;
      c = bk->contact;
    }
  }
  return c < 0 ? 0 : 1u << c;
}

void qmb_prj_reanchor(const qmb_model *m, qmb_data *d, unsigned mask) {
  for (int c = 0; c < m->ncontact; c++) {
    if (!(mask & (1u << c))) continue;
    qmb_cm_anchor_set(m, d, c, 0, NULL, NULL);
    d->faults |= QMB_FAULT_SLIP;
    d->slip_soft[c] = m->opt.slip_soften_time; /* its motion rows softer (contact_vel) */
    qmb_count(&d->count.slips);
  }
}
