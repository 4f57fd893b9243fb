/* qmb_project_drop.c - slips in the projection (qmb_project.c): the slip
 * test of the contact blocks' multipliers, and a slipped contact's rows
 * taken out of the factored system (its anchor moved to the foot after the
 * projection).
 *
 * A slipped contact's foot moved against its anchor, so the anchor holds
 * no information in this step; removing its rows K needs no new
 * factorisation: with Z = A^-1,
 *   lambda_r' = lambda_r - Z_rK Z_KK^-1 lambda_K,   lambda_K' = 0
 * solves the reduced system A_rr lambda_r' = r_r whatever r_K is, and
 *   (A_rr)^-1 = Z_rr - Z_rK Z_KK^-1 Z_Kr.
 * V = Z_{:,K} (|K| solves with the factor) and W = Z_KK^-1 are kept while
 * the factor in A is the full system's (s->drop_fix): every solve with it
 * and its selected inverse are corrected. A later linearisation evaluates
 * the rows K as zero (drop_zero), and its factor is the reduced system's
 * own. Either way the rows K end as alpha lambda_K = 0 with alpha = 1 and
 * zero Jacobians: decoupled, no information, no gain. */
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

/* x -= V W x_K, x_K = 0: a solve with the full factor made the reduced
 * system's */
void qmb_prj_drop_correct(const qmb_scratch *s, qmb_real *x) {
  if (!s->drop_fix) return;
  qmb_real w[6];
  for (int a = 0; a < s->ndrop; a++) {
    qmb_real t = 0;
    for (int b = 0; b < s->ndrop; b++) t += s->W[a][b] * x[s->drop_row[b]];
    w[a] = t;
  }
  for (int i = 0; i < s->nrow_drop; i++) {
    qmb_real t = 0;
    for (int a = 0; a < s->ndrop; a++) t += s->V[i][a] * w[a];
    x[i] -= t;
  }
  for (int a = 0; a < s->ndrop; a++) x[s->drop_row[a]] = 0;
}

/* the selected inverse's columns j0..j1-1, just computed from the full
 * factor, made the reduced system's: Z_ij -= (V_i W) V_j^T on the
 * envelope; the rows and columns K become the identity's */
void qmb_prj_drop_inverse(qmb_scratch *s, int n, int j0, int j1) {
  if (!s->drop_fix) return;
  int in_k[QMB_MAX_ROWS] = {0};
  for (int a = 0; a < s->ndrop; a++) in_k[s->drop_row[a]] = 1;
  for (int i = j0; i < n; i++) {
    const int c0 = s->first[i] > j0 ? s->first[i] : j0, c1 = i < j1 - 1 ? i : j1 - 1;
    if (c0 > c1) continue;
    qmb_real *Zi = s->A + AT(i, 0);
    if (in_k[i]) {
      for (int j = c0; j <= c1; j++) Zi[j] = (j == i);
      continue;
    }
    qmb_real u[6];
    for (int b = 0; b < s->ndrop; b++) {
      qmb_real t = 0;
      for (int a = 0; a < s->ndrop; a++) t += s->V[i][a] * s->W[a][b];
      u[b] = t;
    }
    for (int j = c0; j <= c1; j++) {
      if (in_k[j]) {
        Zi[j] = 0;
        continue;
      }
      qmb_real t = 0;
      for (int b = 0; b < s->ndrop; b++) t += u[b] * s->V[j][b];
      Zi[j] -= t;
    }
  }
}

/* take contact mask's rows out of the factored, solved system: V, W from
 * the factor, then the solve again (corrected) for lambda and the
 * displacements; the linearisation's copies of their Jacobians (Jlin, Gc)
 * zeroed for the covariance updates. 0 on success. */
int qmb_prj_drop(const qmb_model *m, qmb_data *d, int nblk, int n, unsigned mask) {
  qmb_scratch *s = &d->scratch;
  s->ndrop = 0;
  s->nrow_drop = n;
  for (int k = 0; k < nblk; k++) {
    qmb_block *bk = &s->blk[k];
    if (bk->contact < 0 || !(mask & (1u << bk->contact))) continue;
    for (int i = 0; i < bk->nrow && s->ndrop < 6; i++) s->drop_row[s->ndrop++] = bk->row0 + i;
  }
  qmb_real v[QMB_MAX_ROWS], Vk[36];
  for (int a = 0; a < s->ndrop; a++) {
    const int r = s->drop_row[a];
    qmb_la_zero(v, n);
    v[r] = 1;
    qmb_la_fwd_subst_env(s->A, n, QMB_LA_PACKED, s->first, v, r);
    qmb_la_back_subst_env(s->A, n, QMB_LA_PACKED, s->first, v);
    for (int i = 0; i < n; i++) s->V[i][a] = v[i];
  }
  for (int a = 0; a < s->ndrop; a++) {
    for (int b = 0; b < s->ndrop; b++) Vk[a * 6 + b] = s->V[s->drop_row[a]][b];
  }
  if (qmb_la_chol(Vk, s->ndrop, 6, NULL) != 0) return -1;
  for (int b = 0; b < s->ndrop; b++) {
    qmb_real e[6] = {0};
    e[b] = 1;
    qmb_la_chol_solve(Vk, s->ndrop, 6, e);
    for (int a = 0; a < s->ndrop; a++) s->W[a][b] = e[a];
  }
  s->drop = mask;
  s->drop_fix = 1;
  for (int k = 0; k < nblk; k++) {
    qmb_block *bk = &s->blk[k];
    if (!qmb_prj_is_dropped(s, bk)) continue;
    memset(bk->Jlin, 0, sizeof bk->Jlin);
    for (int i = 0; i < bk->nrow; i++) bk->comp[i] = 1;
  }
  for (int k = 0; k < s->ncblk; k++) {
    qmb_cblock *cb = &s->cblk[k];
    if (!qmb_prj_is_dropped(s, &s->blk[cb->blk])) continue;
    qmb_la_zero(&cb->Gc[0][0], QMB_NC * 3);
  }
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
static qmb_real contact_chi2(qmb_data *d, const qmb_block *bk, int n, qmb_real gate) {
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
    qmb_la_fwd_subst_env(s->A, n, QMB_LA_PACKED, s->first, Y[j], r0);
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
    qmb_real t = contact_chi2(d, bk, n, m->opt.slip_gate);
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
    qmb_count(&d->count.slips);
  }
}
