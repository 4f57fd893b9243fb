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
 * foot after the projection (QMB_FAULT_SLIP). */
#include "qmb_internal.h"
#include "qmb_la.h"
#include "qmb_quat.h"

#define NX QMB_NX
#define NC QMB_NC
/* A (J Sigma J^T, its factor, its selected inverse) is the packed lower
 * triangle */
#define AT(i, j) (qmb_la_row((i), QMB_LA_PACKED) + (size_t)(j))

/* row i of a block side's Jacobian times the 6-vector v (stride st),
 * skipping the structural zeros of its form */
static inline qmb_real jdot(const qmb_block *bk, int side, int i, const qmb_real *v, int st) {
  const qmb_real *Ji = bk->J[side][i];
  if (bk->form == QMB_FORM_ANG) return Ji[3 + i] * v[(3 + i) * st];
  if (bk->form == QMB_FORM_GEN) {
    return Ji[0] * v[0] + Ji[1] * v[st] + Ji[2] * v[2 * st] + Ji[3] * v[3 * st] +
           Ji[4] * v[4 * st] + Ji[5] * v[5 * st];
  }
  qmb_real t = Ji[3] * v[3 * st] + Ji[4] * v[4 * st] + Ji[5] * v[5 * st];
  return bk->form == QMB_FORM_LIN ? t + Ji[i] * v[i * st] : t;
}

/* J's rotation columns from the iterate's error coordinates to x0's: times
 * the left Jacobian of the accumulated rotation */
static void to_x0_coords(qmb_real Ji[6], const qmb_real Jl[9]) {
  qmb_real t0 = Ji[3], t1 = Ji[4], t2 = Ji[5];
  Ji[3] = t0 * Jl[0] + t1 * Jl[3] + t2 * Jl[6];
  Ji[4] = t0 * Jl[1] + t1 * Jl[4] + t2 * Jl[7];
  Ji[5] = t0 * Jl[2] + t1 * Jl[5] + t2 * Jl[8];
}

/* a block side that carries an own covariance (the root's own part is 0) */
static inline int own(const qmb_block *bk, int side) { return bk->body[side] > 0; }

/* G = N_b[:, sub..sub+5] J^T for every block side, its rows sub..sub+5
 * from r0 on (what J Sigma J^T needs: solve takes N_b (J^T lambda)), and
 * the J of the solve in Jlin */
static void compute_G(qmb_data *d, int nblk, int sub, int r0) {
  qmb_scratch *s = &d->scratch;
  for (int k = 0; k < nblk; k++) {
    qmb_block *bk = &s->blk[k];
    memcpy(bk->Jlin, bk->J, sizeof bk->J);
    for (int side = 0; side < 2; side++) {
      if (!own(bk, side)) continue;
      const qmb_real *N = d->N[bk->body[side]];
      for (int r = r0 > sub ? r0 : sub; r < sub + 6; r++) {
        const qmb_real *Nr = N + r * NX + sub;
        for (int j = 0; j < bk->nrow; j++) bk->G[side][r][j] = jdot(bk, side, j, Nr, 1);
      }
    }
  }
}

/* the common-mode columns of the contact blocks, from the foot side's
 * Jacobian at the iterate (before it is turned into the own part's
 * coordinates): U = J_foot T_foot on the root's error (T at the iterate; the
 * root's rotation columns times Jl of the accumulated rotation e_theta, the
 * rigid motion's own parametrisation) and dC/d(anchor); then Gc = Pc U^T
 * (sub = 0: position blocks, 6: motion blocks, which do not depend on the
 * anchor) */
static void compute_U(qmb_data *d, int nblk, int sub, const qmb_real *dc) {
  qmb_scratch *s = &d->scratch;
  qmb_real T[NX * NX], Jl[9];
  /* Jl = I exactly when the rotation is 0 (to_x0_coords would change nothing) */
  const int turned = dc[3] != 0 || dc[4] != 0 || dc[5] != 0;
  if (turned) qmb_so3_jl(Jl, dc + 3);
  s->ncblk = 0;
  for (int k = 0; k < nblk; k++) {
    qmb_block *bk = &s->blk[k];
    if (bk->contact < 0) continue;
    qmb_cblock *cb = &s->cblk[s->ncblk++];
    cb->blk = k;
    qmb_cm_transport(d, bk->body[0], T);
    /* J T on the rows sub..sub+5 of T, its structure (qmb_cm_transport_x):
     * rows 0-2 [I, -[r]x, 0, 0], 3-5 [0, I, 0, 0], 6-8 [0, Dv, I, -[r]x],
     * 9-11 [0, -[dw]x, 0, I]; the products with its zeros and ones left out
     * (the sums keep their order) */
    for (int i = 0; i < bk->nrow; i++) {
      const qmb_real *Ji = bk->J[0][i];
      qmb_real *u = cb->Ur[i];
      if (sub == 0) {
        for (int c = 0; c < 3; c++) {
          u[c] = Ji[c];
          u[3 + c] =
              Ji[0] * T[3 + c] + Ji[1] * T[NX + 3 + c] + Ji[2] * T[2 * NX + 3 + c] + Ji[3 + c];
          u[6 + c] = 0;
          u[9 + c] = 0;
        }
      } else {
        const qmb_real *T6 = T + 6 * NX, *T9 = T + 9 * NX;
        for (int c = 0; c < 3; c++) {
          u[c] = 0;
          u[3 + c] = Ji[0] * T6[3 + c] + Ji[1] * T6[NX + 3 + c] + Ji[2] * T6[2 * NX + 3 + c] +
                     Ji[3] * T9[3 + c] + Ji[4] * T9[NX + 3 + c] + Ji[5] * T9[2 * NX + 3 + c];
          u[6 + c] = Ji[c];
          u[9 + c] =
              Ji[0] * T6[9 + c] + Ji[1] * T6[NX + 9 + c] + Ji[2] * T6[2 * NX + 9 + c] + Ji[3 + c];
        }
      }
      if (turned) to_x0_coords(u, Jl);
    }
    /* the root columns the rows depend on (position rows: the root's pose,
     * motion rows: its rotation and velocities) */
    cb->uc0 = NX;
    cb->uc1 = 0;
    for (int c = 0; c < NX; c++) {
      for (int i = 0; i < bk->nrow; i++) {
        if (cb->Ur[i][c] != 0) {
          if (c < cb->uc0) cb->uc0 = c;
          cb->uc1 = c + 1;
        }
      }
    }
  }
}

/* the non-zero entries of a contact block's common-mode rows: per row the
 * root columns of Ur, then the anchor's columns (J[1][.][3..5]); a product
 * with a structural zero changes no sum, so the sums over these keep
 * their value */
typedef struct {
  signed char n[3], na[3]; /* root columns, anchor columns per row */
  signed char c[3][NX], a[3][3];
} qmb_unz;

static void u_nonzeros(const qmb_block *bk, const qmb_cblock *cb, qmb_unz *z) {
  const int a0 = qmb_cblock_anchor_col(bk);
  for (int j = 0; j < bk->nrow; j++) {
    int n = 0, na = 0;
    for (int c = cb->uc0; c < cb->uc1; c++) {
      if (cb->Ur[j][c] != 0) z->c[j][n++] = (signed char)c;
    }
    for (int c = 0; c < 3 && a0 >= 0; c++) {
      if (bk->J[1][j][3 + c] != 0) z->a[j][na++] = (signed char)c;
    }
    z->n[j] = (signed char)n;
    z->na[j] = (signed char)na;
  }
}

/* Gc = Pc U^T for every contact block (after the anchor columns in J[1] are
 * in their final coordinates) */
static void compute_Gc(qmb_data *d) {
  qmb_scratch *s = &d->scratch;
  int act[NC];
  const int na = qmb_cm_active(d, act);
  for (int k = 0; k < s->ncblk; k++) {
    qmb_cblock *cb = &s->cblk[k];
    const qmb_block *bk = &s->blk[cb->blk];
    const int a0 = qmb_cblock_anchor_col(bk);
    qmb_unz z;
    u_nonzeros(bk, cb, &z);
    qmb_la_zero(&cb->Gc[0][0], NC * 3); /* the rows of states not in use */
    for (int j = 0; j < bk->nrow; j++) {
      const qmb_real *u = cb->Ur[j], *ja = &bk->J[1][j][3];
      const signed char *zc = z.c[j], *za = z.a[j];
      const int n = z.n[j], nz = z.na[j];
      for (int a = 0; a < na; a++) {
        const qmb_real *P = d->Pc + act[a] * NC;
        qmb_real t = 0;
        for (int c = 0; c < n; c++) t += P[zc[c]] * u[zc[c]];
        if (nz > 0) {
          const qmb_real *Pa = P + a0;
          qmb_real ta = Pa[za[0]] * ja[za[0]];
          for (int c = 1; c < nz; c++) ta += Pa[za[c]] * ja[za[c]];
          t += ta;
        }
        cb->Gc[act[a]][j] = t;
      }
    }
  }
}

/* (U_k Pc U_l^T)[i][j] (z: the non-zeros of block k) */
static qmb_real upu(const qmb_block *bk, const qmb_cblock *ck, const qmb_unz *z,
                    const qmb_cblock *cl, int i, int j) {
  qmb_real t = 0;
  for (int c = 0; c < z->n[i]; c++) t += ck->Ur[i][z->c[i][c]] * cl->Gc[z->c[i][c]][j];
  const int a0 = qmb_cblock_anchor_col(bk);
  for (int c = 0; c < z->na[i]; c++) t += bk->J[1][i][3 + z->a[i][c]] * cl->Gc[a0 + z->a[i][c]][j];
  return t;
}

/* A = J Sigma J^T + diag(comp) (lower triangle), n = nrow, lda = n. Blocks
 * couple through a shared body with an own covariance, and contact blocks
 * with each other: row i of A is zero left of first[i]; the factorisation
 * skips those zeros. */
static void assemble(qmb_data *d, int nblk, int n, int sub) {
  qmb_scratch *s = &d->scratch;
  qmb_real *A = s->A;
  int first_contact = n;
  for (int k = 0; k < s->ncblk; k++) {
    const int r = s->blk[s->cblk[k].blk].row0;
    if (r < first_contact) first_contact = r;
  }
  for (int k = 0; k < nblk; k++) {
    const qmb_block *bk = &s->blk[k];
    int f = bk->row0;
    for (int l = 0; l < k && f == bk->row0; l++) {
      const qmb_block *bl = &s->blk[l];
      for (int sk = 0; sk < 2; sk++) {
        for (int sl = 0; sl < 2; sl++) {
          if (own(bk, sk) && bk->body[sk] == bl->body[sl]) f = bl->row0;
        }
      }
    }
    if (bk->contact >= 0 && first_contact < f) f = first_contact;
    for (int i = 0; i < bk->nrow; i++) {
      int r = bk->row0 + i;
      s->first[r] = f;
      qmb_la_zero(A + AT(r, f), r - f + 1);
    }
  }
  for (int k = 0; k < nblk; k++) {
    const qmb_block *bk = &s->blk[k];
    for (int l = 0; l <= k; l++) {
      const qmb_block *bl = &s->blk[l];
      for (int sk = 0; sk < 2; sk++) {
        int b = bk->body[sk];
        if (!own(bk, sk)) continue;
        for (int sl = 0; sl < 2; sl++) {
          if (bl->body[sl] != b) continue;
          /* rows of k times columns of l: J_k G_l[sub..sub+5] */
          for (int i = 0; i < bk->nrow; i++) {
            qmb_real *Arow = A + AT(bk->row0 + i, bl->row0);
            int jmax = (l == k) ? i + 1 : bl->nrow; /* lower triangle only */
            for (int j = 0; j < jmax; j++) Arow[j] += jdot(bk, sk, i, &bl->G[sl][sub][j], 3);
          }
        }
      }
    }
    for (int i = 0; i < bk->nrow; i++) A[AT(bk->row0 + i, bk->row0 + i)] += bk->comp[i];
  }
  /* the common mode between contact blocks */
  for (int k = 0; k < s->ncblk; k++) {
    const qmb_cblock *ck = &s->cblk[k];
    const qmb_block *bk = &s->blk[ck->blk];
    qmb_unz z;
    u_nonzeros(bk, ck, &z);
    for (int l = 0; l < s->ncblk; l++) {
      const qmb_cblock *cl = &s->cblk[l];
      const qmb_block *bl = &s->blk[cl->blk];
      if (bl->row0 > bk->row0) continue;
      for (int i = 0; i < bk->nrow; i++) {
        qmb_real *Arow = A + AT(bk->row0 + i, bl->row0);
        int jmax = (bl == bk) ? i + 1 : bl->nrow;
        for (int j = 0; j < jmax; j++) Arow[j] += upu(bk, ck, &z, cl, i, j);
      }
    }
  }
}

/* A slipped contact's rows taken out of the factored system. Its foot
 * moved against its anchor, so the anchor holds no information in this
 * step; removing the rows K needs no new factorisation: with Z = A^-1,
 *   lambda_r' = lambda_r - Z_rK Z_KK^-1 lambda_K,   lambda_K' = 0
 * solves the reduced system A_rr lambda_r' = r_r whatever r_K is, and
 *   (A_rr)^-1 = Z_rr - Z_rK Z_KK^-1 Z_Kr.
 * V = Z_{:,K} (|K| solves with the factor) and W = Z_KK^-1 are kept while
 * the factor in A is the full system's (s->drop_fix): every solve with it
 * and its selected inverse are corrected. A later linearisation evaluates
 * the rows K as zero (drop_zero), and its factor is the reduced system's
 * own. Either way the rows K end as alpha lambda_K = 0 with alpha = 1 and
 * zero Jacobians: decoupled, no information, no gain. */
static int is_dropped(const qmb_scratch *s, const qmb_block *bk) {
  return bk->contact >= 0 && (s->drop & (1u << bk->contact)) != 0;
}

/* the dropped contact's rows after a constraint evaluation: nothing */
static void drop_zero(qmb_data *d, int nblk) {
  qmb_scratch *s = &d->scratch;
  if (!s->drop) return;
  for (int k = 0; k < nblk; k++) {
    qmb_block *bk = &s->blk[k];
    if (!is_dropped(s, bk)) continue;
    memset(bk->J, 0, sizeof bk->J);
    for (int i = 0; i < bk->nrow; i++) {
      bk->c[i] = 0;
      bk->comp[i] = 1;
    }
  }
}

/* x -= V W x_K, x_K = 0: a solve with the full factor made the reduced
 * system's */
static void drop_correct(const qmb_scratch *s, qmb_real *x) {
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
static void drop_inverse(qmb_scratch *s, int n, int j0, int j1) {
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

/* factor A; returns 0 on success */
static int factor(const qmb_model *m, qmb_data *d, int n) {
  qmb_scratch *s = &d->scratch;
  qmb_real mr = 1;
  s->inv_from = n;
  if (qmb_la_chol_env(s->A, n, QMB_LA_PACKED, s->first, &mr) != 0) {
    d->min_pivot = 0;
    return -1;
  }
  if (mr < d->min_pivot) d->min_pivot = mr;
  if (mr < m->opt.pivot_warn) d->faults |= QMB_FAULT_SMALL_PIVOT;
  return 0;
}

/* lambda from the blocks' rhs, then the displacements from the step's
 * start: every body's own part n_b = N_b[:, sub..sub+5] sum_k J_k^T
 * lambda_k (= G_b lambda; J of compute_G, sub 6 for motion blocks) and the
 * common mode dc = sum Gc lambda. Returns 0 on success. */
static int solve(const qmb_model *m, qmb_data *d, int nblk, int n, qmb_real (*delta)[NX],
                 qmb_real *dc) {
  qmb_scratch *s = &d->scratch;
  for (int k = 0; k < nblk; k++) {
    for (int i = 0; i < s->blk[k].nrow; i++) s->lam[s->blk[k].row0 + i] = s->blk[k].rhs[i];
  }
  qmb_la_chol_solve_env(s->A, n, QMB_LA_PACKED, s->first, s->lam);
  drop_correct(s, s->lam);
  if (!qmb_la_finite(s->lam, n)) return -1;
  qmb_la_zero(dc, NC);
  for (int k = 0; k < s->ncblk; k++) {
    const qmb_cblock *cb = &s->cblk[k];
    const qmb_block *bk = &s->blk[cb->blk];
    const qmb_real *lam = s->lam + bk->row0;
    for (int i = 0; i < NC; i++) {
      for (int j = 0; j < bk->nrow; j++) dc[i] += cb->Gc[i][j] * lam[j];
    }
  }
  qmb_real g[QMB_MAX_BODIES][6];
  int hit[QMB_MAX_BODIES];
  for (int b = 0; b < m->nbody; b++) {
    qmb_la_zero(delta[b], NX);
    qmb_la_zero(g[b], 6);
    hit[b] = 0;
  }
  const int sub = nblk > 0 && s->blk[0].kind >= QMB_KIND_JVEL ? 6 : 0;
  for (int k = 0; k < nblk; k++) {
    const qmb_block *bk = &s->blk[k];
    const qmb_real *lam = s->lam + bk->row0;
    for (int side = 0; side < 2; side++) {
      if (!own(bk, side)) continue;
      const int b = bk->body[side];
      hit[b] = 1;
      for (int l = 0; l < 6; l++) {
        qmb_real t = g[b][l];
        for (int j = 0; j < bk->nrow; j++) t += bk->Jlin[side][j][l] * lam[j];
        g[b][l] = t;
      }
    }
  }
  for (int b = 1; b < m->nbody; b++) {
    if (!hit[b]) continue;
    const qmb_real *N = d->N[b];
    for (int r = 0; r < NX; r++) {
      const qmb_real *Nr = N + r * NX + sub;
      delta[b][r] = Nr[0] * g[b][0] + Nr[1] * g[b][1] + Nr[2] * g[b][2] + Nr[3] * g[b][3] +
                    Nr[4] * g[b][4] + Nr[5] * g[b][5];
    }
  }
  return 0;
}

/* the entries of A^-1 that the covariance updates and the slip test need,
 * from row and column j0 on, in place of the factor (the solve is done):
 * each call goes on from where the last one stopped (s->inv_from; n: the
 * factor is whole) */
static void inverse(qmb_data *d, int n, int j0) {
  qmb_scratch *s = &d->scratch;
  QMB_ASSERT(s->inv_from >= 0); /* not after cov_update_common */
  if (j0 >= s->inv_from) return;
  qmb_la_chol_inv_env(s->A, n, QMB_LA_PACKED, s->first, j0, s->inv_from);
  drop_inverse(s, n, j0, s->inv_from);
  s->inv_from = j0;
}

/* (A^-1)_ij, i and j in the envelope (blocks that couple) */
static inline qmb_real zinv(const qmb_scratch *s, int n, int i, int j) {
  (void)n;
  return i >= j ? s->A[AT(i, j)] : s->A[AT(j, i)];
}

/* Simon & Chia on every body's own part: N_b -= G_b A^-1 G_b^T, G_b =
 * N6 J_b^T with N6 = N_b's columns of the position and rotation error (the
 * rows of a position block depend on nothing else; J of the last
 * linearisation, as G and A). Over the blocks that
 * touch b (they couple through b, so their entries of A^-1 are in the
 * envelope):
 *   M = sum_k J_k^T (sum_l Z_kl J_l)   (6 x 6),   N_b -= (N6 M) N6^T,
 * a quarter fewer products than G Z G^T and no limit on the number of
 * blocks at a body. A body whose result is not positive definite keeps its
 * covariance (flagged). */
enum { QMB_PC_ZERO, QMB_PC_DIAG, QMB_PC_GEN };

static void cov_update_bodies(const qmb_model *m, qmb_data *d, int nblk, int n) {
  qmb_scratch *s = &d->scratch;
  inverse(d, n, 0);
  for (int b = 1; b < m->nbody; b++) {
    int kb[QMB_MAX_BLOCKS], sb[QMB_MAX_BLOCKS], nk = 0;
    for (int k = 0; k < nblk; k++) {
      for (int side = 0; side < 2; side++) {
        if (s->blk[k].body[side] == b) kb[nk] = k, sb[nk++] = side;
      }
    }
    if (nk == 0) continue; /* body not constrained */
    /* the structure of each block's position columns: zero (rotation rows),
     * diagonal (point rows [+-I, -[r]x] not turned) or general; a product
     * with a structural zero changes no sum, so the sums that leave them
     * out keep their value */
    unsigned char pc[QMB_MAX_BLOCKS];
    for (int a = 0; a < nk; a++) {
      const qmb_block *bk = &s->blk[kb[a]];
      const qmb_real(*J)[6] = bk->Jlin[sb[a]];
      int off = 0, dg = 0;
      for (int i = 0; i < bk->nrow; i++) {
        for (int p = 0; p < 3; p++) {
          if (J[i][p] == 0) continue;
          if (i == p)
            dg = 1;
          else
            off = 1;
        }
      }
      pc[a] = off || (dg && bk->nrow != 3) ? QMB_PC_GEN : dg ? QMB_PC_DIAG : QMB_PC_ZERO;
    }
    qmb_real M[6][6] = {{0}};
    for (int a = 0; a < nk; a++) {
      const qmb_block *bk = &s->blk[kb[a]];
      const qmb_real(*Jk)[6] = bk->Jlin[sb[a]];
      /* Y = sum_l Z_kl J_l (rows of k; M needs no position column of Y
       * when k has none) */
      const int pm = pc[a] == QMB_PC_ZERO ? 3 : 0;
      qmb_real Y[3][6] = {{0}};
      for (int c = 0; c < nk; c++) {
        const qmb_block *bl = &s->blk[kb[c]];
        const qmb_real(*Jl)[6] = bl->Jlin[sb[c]];
        const int p1 = pc[c] == QMB_PC_GEN ? 0 : 3; /* dense from p1 on */
        for (int i = 0; i < bk->nrow; i++) {
          qmb_real z[3];
          for (int j = 0; j < bl->nrow; j++) z[j] = zinv(s, n, bk->row0 + i, bl->row0 + j);
          if (pc[c] == QMB_PC_DIAG && pm == 0) {
            for (int p = 0; p < 3; p++) Y[i][p] += z[p] * Jl[p][p];
          }
          for (int p = p1 > pm ? p1 : pm; p < 6; p++) {
            qmb_real t = Y[i][p];
            for (int j = 0; j < bl->nrow; j++) t += z[j] * Jl[j][p];
            Y[i][p] = t;
          }
        }
      }
      /* M += J_k^T Y (upper triangle) */
      for (int p = pm; p < 6; p++) {
        if (p < 3 && pc[a] == QMB_PC_DIAG) {
          for (int q = p; q < 6; q++) M[p][q] += Jk[p][p] * Y[p][q];
          continue;
        }
        for (int q = p; q < 6; q++) {
          qmb_real t = M[p][q];
          for (int i = 0; i < bk->nrow; i++) t += Jk[i][p] * Y[i][q];
          M[p][q] = t;
        }
      }
    }
    for (int p = 0; p < 6; p++) {
      for (int q = 0; q < p; q++) M[p][q] = M[q][p];
    }
    /* X = N6 M, then N_b - X N6^T (upper triangle, mirrored) */
    const qmb_real *N = d->N[b];
    qmb_real X[NX][6];
    for (int r = 0; r < NX; r++) {
      for (int q = 0; q < 6; q++) {
        qmb_real t = 0;
        for (int p = 0; p < 6; p++) t += N[r * NX + p] * M[p][q];
        X[r][q] = t;
      }
    }
    qmb_real *Pn = s->Pn;
    for (int r = 0; r < NX; r++) {
      for (int c = r; c < NX; c++) {
        qmb_real t = 0;
        for (int q = 0; q < 6; q++) t += X[r][q] * N[c * NX + q];
        Pn[r * NX + c] = N[r * NX + c] - t;
      }
    }
    qmb_la_mirror(Pn, NX);
    qmb_accept_cov(m, d, b, Pn);
  }
}

/* the same for the common mode: Pc -= Gc A^-1 Gc^T over the contact rows
 * (states not in use have zero rows in Gc and stay untouched), as Y Y^T
 * with Y = Gc L_Z, Z = (A^-1)_cc = L_Z L_Z^T (a third fewer products than
 * Gc Z Gc^T). Z is positive definite for a consistent factor; if its own
 * factorisation fails the common mode is left as it was (flagged). */
static void cov_update_common(const qmb_model *m, qmb_data *d, int n) {
  qmb_scratch *s = &d->scratch;
  if (s->ncblk == 0) return;
  enum { NR = 2 * QMB_MAX_CONTACTS * 3 };
  int act[NC], rows[NR], nr = 0, r0 = n;
  const int na = qmb_cm_active(d, act);
  const qmb_real *gc[NR]; /* Gc column of each contact row (stride 3) */
  for (int k = 0; k < s->ncblk; k++) {
    const qmb_cblock *cb = &s->cblk[k];
    const qmb_block *bk = &s->blk[cb->blk];
    if (bk->row0 < r0) r0 = bk->row0;
    for (int j = 0; j < bk->nrow; j++) {
      rows[nr] = bk->row0 + j;
      gc[nr++] = &cb->Gc[0][j];
    }
  }
  inverse(d, n, r0);
  qmb_real Z[NR * NR];
  for (int i = 0; i < nr; i++) {
    for (int j = 0; j <= i; j++) Z[i * NR + j] = zinv(s, n, rows[i], rows[j]);
  }
  if (qmb_la_chol(Z, nr, NR, NULL) != 0) {
    d->body_faults[0] |= QMB_FAULT_UPDATE;
    return;
  }
  /* Y = Gc L_Z over the active states, in the common mode's scratch (it
   * shares A's storage, done with: the last use of the inverse in a
   * projection; NC x NR fits in NC x NC), then Pc -= Y Y^T */
  _Static_assert(NR <= NC, "Y fits in the scratch");
  s->inv_from = -1; /* A is gone */
  qmb_real(*Y)[NR] = (qmb_real(*)[NR])s->cm.Pn;
  for (int a = 0; a < na; a++) {
    const int ia = 3 * act[a];
    for (int j = 0; j < nr; j++) {
      qmb_real t = 0;
      for (int i = j; i < nr; i++) t += gc[i][ia] * Z[i * NR + j];
      Y[a][j] = t;
    }
  }
  for (int a = 0; a < na; a++) {
    qmb_real *pa = &d->Pc[act[a] * NC];
    for (int b = a; b < na; b++) {
      if (qmb_cm_ba_frozen(d, act[a], act[b])) continue;
      qmb_real t = 0;
      for (int j = 0; j < nr; j++) t += Y[a][j] * Y[b][j];
      pa[act[b]] -= t;
      if (b != a) d->Pc[act[b] * NC + act[a]] = pa[act[b]];
    }
  }
  int st = qmb_cm_check(m, d);
  if (st < 0) {
    /* cannot happen for a consistent factor; never keep a broken matrix */
    qmb_cm_init(m, d);
    for (int c = 0; c < m->ncontact; c++) {
      if (d->contact_active[c]) qmb_cm_anchor_set(m, d, c, 0, NULL, NULL);
    }
    d->body_faults[0] |= QMB_FAULT_UPDATE;
  } else if (st > 0) {
    d->body_faults[0] |= QMB_FAULT_COV_CLAMP;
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
    d->gyro_bias[i] = s->bias0[i] + dc[QMB_CM_BG + i];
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

/* take contact mask's rows out of the factored, solved system: V, W from
 * the factor, then the solve again (corrected) for lambda and the
 * displacements; the linearisation's copies of their Jacobians (Jlin, Gc)
 * zeroed for the covariance updates. 0 on success. */
static int drop(const qmb_model *m, qmb_data *d, int nblk, int n, unsigned mask) {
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
    if (!is_dropped(s, bk)) continue;
    memset(bk->Jlin, 0, sizeof bk->Jlin);
    for (int i = 0; i < bk->nrow; i++) bk->comp[i] = 1;
  }
  for (int k = 0; k < s->ncblk; k++) {
    qmb_cblock *cb = &s->cblk[k];
    if (!is_dropped(s, &s->blk[cb->blk])) continue;
    qmb_la_zero(&cb->Gc[0][0], QMB_NC * 3);
  }
  return solve(m, d, nblk, n, s->delta, s->dc);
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
static unsigned slipped(const qmb_model *m, qmb_data *d, int nblk, int n, int kind) {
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

static void reanchor(const qmb_model *m, qmb_data *d, unsigned mask) {
  for (int c = 0; c < m->ncontact; c++) {
    if (!(mask & (1u << c))) continue;
    qmb_cm_anchor_set(m, d, c, 0, NULL, NULL);
    d->faults |= QMB_FAULT_SLIP;
    qmb_count(&d->count.slips);
  }
}

/* The position system linearised at the iterate (x0 plus the displacements
 * delta_prev, dc_prev): the common mode's columns first (from the
 * Jacobians at the iterate), then every own side's Jacobian in its
 * coordinates: the own part is applied before the rigid motion, which turns
 * it by R(e_theta): J_own = J [R, 0; 0, R Jl(n_theta)];
 * rhs = -C + J_own n_j + U e_j. Then Gc, G, A, its factor, the solve. */
static int linearize(const qmb_model *m, qmb_data *d, int nblk, int nrow) {
  qmb_scratch *s = &d->scratch;
  compute_U(d, nblk, 0, s->dc_prev);
  qmb_real Re[9];
  {
    qmb_real qe[4];
    qmb_quat_exp(qe, s->dc_prev + 3);
    qmb_quat_to_mat(Re, qe);
  }
  const int turned = s->dc_prev[3] != 0 || s->dc_prev[4] != 0 || s->dc_prev[5] != 0;
  for (int k = 0; k < s->ncblk; k++) {
    const qmb_cblock *cb = &s->cblk[k];
    qmb_block *bk = &s->blk[cb->blk];
    for (int i = 0; i < bk->nrow; i++) bk->rhs[i] = qmb_la_dot(cb->Ur[i], s->dc_prev, NX);
  }
  for (int k = 0; k < nblk; k++) {
    qmb_block *bk = &s->blk[k];
    if (bk->contact < 0) {
      for (int i = 0; i < bk->nrow; i++) bk->rhs[i] = 0;
    }
    for (int i = 0; i < bk->nrow; i++) bk->rhs[i] -= bk->c[i];
    /* turned rows are general: no structural zeros left to skip */
    if (turned && (own(bk, 0) || own(bk, 1))) bk->form = QMB_FORM_GEN;
    for (int side = 0; side < 2; side++) {
      if (!own(bk, side)) continue;
      const qmb_real *dp = s->delta_prev[bk->body[side]];
      /* at the step's start (no displacement, no turn: Re = Jl = I exactly)
       * J and rhs stay as they are */
      if (!turned && dp[0] == 0 && dp[1] == 0 && dp[2] == 0 && dp[3] == 0 && dp[4] == 0 &&
          dp[5] == 0)
        continue;
      qmb_real Jl[9], M[9];
      qmb_so3_jl(Jl, dp + 3);
      qmb_la_mul(M, Re, Jl, 3, 3, 3);
      for (int i = 0; i < bk->nrow; i++) {
        qmb_real *Ji = bk->J[side][i];
        qmb_real jp[3], jt[3];
        qmb_m3_mulvt(jp, Re, Ji);
        qmb_m3_mulvt(jt, M, Ji + 3);
        for (int c = 0; c < 3; c++) {
          Ji[c] = jp[c];
          Ji[3 + c] = jt[c];
        }
        for (int c = 0; c < 6; c++) bk->rhs[i] += Ji[c] * dp[c];
      }
    }
    /* a contact block's anchor (its Jacobian in J[1][.][3..5]) */
    const int a0 = qmb_cblock_anchor_col(bk);
    if (a0 >= 0 && (s->dc_prev[a0] != 0 || s->dc_prev[a0 + 1] != 0 || s->dc_prev[a0 + 2] != 0)) {
      const qmb_real *da = s->dc_prev + a0; /* (0: Jl = I, nothing to add) */
      qmb_real Jl[9];
      qmb_so3_jl(Jl, da);
      for (int i = 0; i < bk->nrow; i++) {
        qmb_real *Ji = bk->J[1][i];
        if (bk->kind == QMB_KIND_CROT) to_x0_coords(Ji, Jl);
        for (int c = 0; c < 3; c++) bk->rhs[i] += Ji[3 + c] * da[c];
      }
    }
  }
  compute_Gc(d);
  compute_G(d, nblk, 0, 0); /* (and Jlin) */
  assemble(d, nblk, nrow, 0);
  return factor(m, d, nrow) != 0 || solve(m, d, nblk, nrow, s->delta, s->dc) != 0 ? -1 : 0;
}

/* A0 lambda - alpha lambda with A0 = L L^T (the factor in s->A): the
 * J0 Sigma J0^T lambda of the chord iterations */
static void jsj_times(qmb_data *d, int nblk, int n, const qmb_real *lam, qmb_real *out) {
  qmb_scratch *s = &d->scratch;
  qmb_real t[QMB_MAX_ROWS];
  /* t = L^T lam, then out = L t (row by row of L, on the envelope) */
  qmb_la_zero(t, n);
  for (int i = 0; i < n; i++) {
    const qmb_real *ri = s->A + AT(i, 0);
    for (int k = s->first[i]; k <= i; k++) t[k] += ri[k] * lam[i];
  }
  for (int i = 0; i < n; i++) {
    const qmb_real *ri = s->A + AT(i, 0);
    qmb_real u = 0;
    for (int k = s->first[i]; k <= i; k++) u += ri[k] * t[k];
    out[i] = u;
  }
  for (int k = 0; k < nblk; k++) {
    const qmb_block *bk = &s->blk[k];
    for (int i = 0; i < bk->nrow; i++) out[bk->row0 + i] -= bk->comp[i] * lam[bk->row0 + i];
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

qmb_status qmb_project_pos(const qmb_model *m, qmb_data *d) {
  qmb_scratch *s = &d->scratch;
  const qmb_real tol = m->opt.tol;
  int nrow = 0, nblk = 0, done = 0, factored = 0, gated = 0, nlin = 0;
  d->iter = 0;
  s->drop = 0;
  s->drop_fix = 0;
  save_start(m, d);
  for (int it = 0;; it++) {
    nblk = qmb_constraint_pos(m, d, &nrow);
    drop_zero(d, nblk);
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
    /* linearise at the start, and at the next max_lin - 1 iterates if the
     * correction so far turns a body by more than relin_rot: the Jacobians'
     * change since then is of that order (a chord step with a smaller one
     * converges about as fast and costs a third); and whenever the factor
     * has made way for its inverse */
    const int relin = factored && ((nlin < m->opt.max_lin && turned(m, d) > m->opt.relin_rot) ||
                                   s->inv_from < nrow);
    if (!factored || relin) {
      s->drop_fix = 0; /* the dropped rows are zero in the new factor */
      if (linearize(m, d, nblk, nrow) != 0) return pos_failed(m, d);
      nlin++;
      if (!gated) {
        /* a foot that slipped: its rows leave the system (its anchor goes
         * to the foot after the projection) */
        unsigned sl = slipped(m, d, nblk, nrow, QMB_KIND_CPOS);
        gated = 1;
        if (sl && drop(m, d, nblk, nrow, sl) != 0) return pos_failed(m, d);
      }
      factored = 1;
    } else {
      /* chord: rhs = -C(x_j) + J Sigma J^T lambda_{j-1} */
      qmb_real jl[QMB_MAX_ROWS];
      jsj_times(d, nblk, nrow, s->lam, jl);
      for (int k = 0; k < nblk; k++) {
        qmb_block *bk = &s->blk[k];
        for (int i = 0; i < bk->nrow; i++) bk->rhs[i] = jl[bk->row0 + i] - bk->c[i];
      }
      if (solve(m, d, nblk, nrow, s->delta, s->dc) != 0) return pos_failed(m, d);
    }
    d->iter++;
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
    if (change <= tol) done = 1;
  }
  /* an iteration that ends with much larger violations than it started with
   * (soft constraints may trade a little between rows) is not taken */
  if (factored && !(d->res_pos_after <= 4 * d->res_pos_before + 10 * tol)) return pos_failed(m, d);
  if (factored) {
    /* the factor is still in s->A, G and Gc are the start's: the last
     * constraint evaluation rewrote only J and c of the blocks */
    cov_update_bodies(m, d, nblk, nrow);
    cov_update_common(m, d, nrow);
  }
  d->nrow_pos = nrow - (s->drop ? s->ndrop : 0);
  reanchor(m, d, s->drop);
  if (!done) {
    d->faults |= QMB_FAULT_NOT_CONV;
    return QMB_WARN_NOT_CONVERGED;
  }
  return QMB_OK;
}

/* the motion system of the current blocks, factored and solved; 0 on
 * success */
static int motion_solve(const qmb_model *m, qmb_data *d, int nblk, int nrow) {
  qmb_scratch *s = &d->scratch;
  for (int k = 0; k < nblk; k++) {
    for (int i = 0; i < s->blk[k].nrow; i++) s->blk[k].rhs[i] = -s->blk[k].c[i];
  }
  compute_G(d, nblk, 6, 0);
  compute_U(d, nblk, 6, s->dc_prev);
  compute_Gc(d);
  assemble(d, nblk, nrow, 6);
  return factor(m, d, nrow) != 0 || solve(m, d, nblk, nrow, s->delta, s->dc) != 0 ? -1 : 0;
}

qmb_status qmb_project_vel(const qmb_model *m, qmb_data *d) {
  qmb_scratch *s = &d->scratch;
  int nrow = 0;
  s->drop = 0;
  s->drop_fix = 0;
  save_start(m, d);
  int nblk = qmb_constraint_vel(m, d, &nrow, 0);
  d->res_vel_before = d->res_vel_after = max_residual(d, nblk);
  d->nrow_vel = nrow;
  if (nblk == 0) return QMB_OK;
  int ok = motion_solve(m, d, nblk, nrow) == 0;
  if (ok) {
    /* a loaded foot that moves is slipping: its zero-velocity rows leave
     * the system, and its anchor goes to the foot */
    unsigned sl = slipped(m, d, nblk, nrow, QMB_KIND_CVEL);
    if (sl) {
      ok = drop(m, d, nblk, nrow, sl) == 0;
      d->nrow_vel = nrow - s->ndrop;
    }
  }
  if (!ok) {
    d->faults |= QMB_FAULT_VEL_PROJ;
    return QMB_WARN_PROJECTION;
  }
  apply_delta(m, d, s->delta, s->dc);
  cov_update_common(m, d, nrow);
  reanchor(m, d, s->drop);
  /* residual after the solve: the rows are linear in (v, w), so
   * C + J delta = C + J Sigma J^T lambda = -alpha lambda exactly (no second
   * evaluation of the constraints); the dropped rows are out */
  qmb_real r = 0;
  for (int k = 0; k < nblk; k++) {
    const qmb_block *bk = &s->blk[k];
    if (is_dropped(s, bk)) continue;
    for (int i = 0; i < bk->nrow; i++) {
      qmb_real t = QMB_FABS(bk->comp[i] * s->lam[bk->row0 + i]);
      if (t > r) r = t;
    }
  }
  d->res_vel_after = r;
  return QMB_OK;
}
