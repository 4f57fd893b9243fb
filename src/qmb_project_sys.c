/* qmb_project_sys.c - the projection's linear system (qmb_project.c):
 * A = J Sigma J^T + alpha with Sigma's structure (the bodies' own parts
 * G = N J^T, the common mode's columns U and Gc = Pc U^T), assembled on
 * its envelope, factored and solved for the multipliers and the
 * displacements; the position system linearised at an iterate, the chord
 * iterations' J Sigma J^T lambda, the motion system. */
#include "qmb_project.h"
#include "qmb_quat.h"

#define NX QMB_NX
#define NC QMB_NC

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
        for (int j = 0; j < bk->nrow; j++) bk->G[side][r - sub][j] = jdot(bk, side, j, Nr, 1);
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

void qmb_prj_body_lists(const qmb_scratch *s, int nblk, qmb_body_lists *bl) {
  signed char tl[QMB_MAX_BODIES], ts[QMB_MAX_BODIES];
  for (int b = 0; b < QMB_MAX_BODIES; b++) bl->head[b] = -1;
  for (int k = 0; k < nblk; k++) {
    const qmb_block *bk = &s->blk[k];
    for (int sk = 0; sk < 2; sk++) {
      bl->nx[k][sk] = bl->ns[k][sk] = -1;
      if (!own(bk, sk)) continue;
      const int b = bk->body[sk];
      if (bl->head[b] < 0) {
        bl->head[b] = (signed char)k, bl->hs[b] = (signed char)sk;
      } else {
        bl->nx[(int)tl[b]][(int)ts[b]] = (signed char)k;
        bl->ns[(int)tl[b]][(int)ts[b]] = (signed char)sk;
      }
      tl[b] = (signed char)k, ts[b] = (signed char)sk;
    }
  }
}

/* A = J Sigma J^T + diag(comp) (lower triangle), n = nrow, lda = n. Blocks
 * couple through a shared body with an own covariance, and contact blocks
 * with each other: row i of A is zero left of first[i]; the factorisation
 * skips those zeros. Only the rows from the block starting at row `from`
 * on (the rows before stay as they are); a dropped contact's blocks are
 * decoupled rows of the identity. */
static void assemble(qmb_data *d, int nblk, int n, int from) {
  qmb_scratch *s = &d->scratch;
  qmb_real *A = s->A;
  qmb_body_lists L;
  qmb_prj_body_lists(s, nblk, &L);
  int first_contact = n;
  for (int k = 0; k < s->ncblk; k++) {
    const int r = s->blk[s->cblk[k].blk].row0;
    if (r < first_contact) first_contact = r;
  }
  for (int k = 0; k < nblk; k++) {
    const qmb_block *bk = &s->blk[k];
    if (bk->row0 < from) continue;
    /* from the first block that shares a body with k (blocks are in row
     * order) */
    int f = bk->row0;
    for (int sk = 0; sk < 2; sk++) {
      if (!own(bk, sk)) continue;
      const int r = s->blk[(int)L.head[bk->body[sk]]].row0;
      if (r < f) f = r;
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
    if (bk->row0 < from) continue;
    if (!qmb_prj_is_dropped(s, bk)) {
      /* rows of k times columns of every block l <= k at k's bodies: J_k
       * G_l (per entry the sides in the same order as before: side 0 of k
       * first) */
      for (int sk = 0; sk < 2; sk++) {
        if (!own(bk, sk)) continue;
        const int b = bk->body[sk];
        for (int l = L.head[b], sl = L.hs[b]; l >= 0 && l <= k;) {
          const qmb_block *bl = &s->blk[l];
          if (!qmb_prj_is_dropped(s, bl)) {
            for (int i = 0; i < bk->nrow; i++) {
              qmb_real *Arow = A + AT(bk->row0 + i, bl->row0);
              int jmax = (l == k) ? i + 1 : bl->nrow; /* lower triangle only */
              for (int j = 0; j < jmax; j++) Arow[j] += jdot(bk, sk, i, &bl->G[sl][0][j], 3);
            }
          }
          const int l2 = L.nx[l][sl];
          sl = L.ns[l][sl];
          l = l2;
        }
      }
    }
    for (int i = 0; i < bk->nrow; i++) A[AT(bk->row0 + i, bk->row0 + i)] += bk->comp[i];
  }
  /* the common mode between contact blocks */
  for (int k = 0; k < s->ncblk; k++) {
    const qmb_cblock *ck = &s->cblk[k];
    const qmb_block *bk = &s->blk[ck->blk];
    if (bk->row0 < from || qmb_prj_is_dropped(s, bk)) continue;
    qmb_unz z;
    u_nonzeros(bk, ck, &z);
    for (int l = 0; l < s->ncblk; l++) {
      const qmb_cblock *cl = &s->cblk[l];
      const qmb_block *bl = &s->blk[cl->blk];
      if (bl->row0 > bk->row0 || qmb_prj_is_dropped(s, bl)) continue;
      for (int i = 0; i < bk->nrow; i++) {
        qmb_real *Arow = A + AT(bk->row0 + i, bl->row0);
        int jmax = (bl == bk) ? i + 1 : bl->nrow;
        for (int j = 0; j < jmax; j++) Arow[j] += upu(bk, ck, &z, cl, i, j);
      }
    }
  }
}

/* factor A (its rows from `from` on: the rows before are factored);
 * returns 0 on success */
static int factor(const qmb_model *m, qmb_data *d, int n, int from) {
  qmb_scratch *s = &d->scratch;
  qmb_real mr = 1;
  s->inv_from = n;
  if (qmb_la_chol_env_r(s->A, n, QMB_LA_PACKED, s->first, &mr, s->rdiag, from) != 0) {
    d->min_pivot = 0;
    return -1;
  }
  if (mr < d->min_pivot) d->min_pivot = mr;
  if (mr < m->opt.pivot_warn) d->faults |= QMB_FAULT_SMALL_PIVOT;
  return 0;
}

int qmb_prj_refactor(const qmb_model *m, qmb_data *d, int nblk, int n, int from) {
  assemble(d, nblk, n, from);
  return factor(m, d, n, from);
}

/* lambda from the blocks' rhs, then the displacements from the step's
 * start: every body's own part n_b = N_b[:, sub..sub+5] sum_k J_k^T
 * lambda_k (= G_b lambda; J of compute_G, sub 6 for motion blocks) and the
 * common mode dc = sum Gc lambda. Returns 0 on success. */
int qmb_prj_solve(const qmb_model *m, qmb_data *d, int nblk, int n, qmb_real (*delta)[NX],
                  qmb_real *dc) {
  qmb_scratch *s = &d->scratch;
  for (int k = 0; k < nblk; k++) {
    for (int i = 0; i < s->blk[k].nrow; i++) s->lam[s->blk[k].row0 + i] = s->blk[k].rhs[i];
  }
  qmb_la_chol_solve_env(s->A, n, QMB_LA_PACKED, s->first, s->rdiag, s->lam);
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

/* The position system linearised at the iterate (x0 plus the displacements
 * delta_prev, dc_prev): the common mode's columns first (from the
 * Jacobians at the iterate), then every own side's Jacobian in its
 * coordinates: the own part is applied before the rigid motion, which turns
 * it by R(e_theta): J_own = J [R, 0; 0, R Jl(n_theta)];
 * rhs = -C + J_own n_j + U e_j. Then Gc, G, A, its factor, the solve. */
int qmb_prj_linearize(const qmb_model *m, qmb_data *d, int nblk, int nrow) {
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
  return factor(m, d, nrow, 0) != 0 || qmb_prj_solve(m, d, nblk, nrow, s->delta, s->dc) != 0 ? -1
                                                                                             : 0;
}

/* the motion system of the current blocks, factored and solved; 0 on
 * success */
int qmb_prj_motion_solve(const qmb_model *m, qmb_data *d, int nblk, int nrow) {
  qmb_scratch *s = &d->scratch;
  for (int k = 0; k < nblk; k++) {
    for (int i = 0; i < s->blk[k].nrow; i++) s->blk[k].rhs[i] = -s->blk[k].c[i];
  }
  compute_G(d, nblk, 6, 0);
  compute_U(d, nblk, 6, s->dc_prev);
  compute_Gc(d);
  assemble(d, nblk, nrow, 0);
  return factor(m, d, nrow, 0) != 0 || qmb_prj_solve(m, d, nblk, nrow, s->delta, s->dc) != 0 ? -1
                                                                                             : 0;
}
