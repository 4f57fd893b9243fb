/* qmb_project_cov.c - the projection's covariance updates (Simon & Chia,
 * qmb_project.c): every body's own part and the common mode, from the
 * entries of A^-1 on the envelope. */
#include "qmb_project.h"

#define NX QMB_NX
#define NC QMB_NC

/* the entries of A^-1 that the covariance updates and the slip test need,
 * from row and column j0 on, in place of the factor (the solve is done):
 * each call goes on from where the last one stopped (s->inv_from; n: the
 * factor is whole) */
static void inverse(qmb_data *d, int n, int j0) {
  qmb_scratch *s = &d->scratch;
  QMB_ASSERT(s->inv_from >= 0); /* not after qmb_prj_cov_update_common */
  if (j0 >= s->inv_from) return;
  qmb_la_chol_inv_env(s->A, n, QMB_LA_PACKED, s->first, j0, s->inv_from);
  s->inv_from = j0;
}

/* (A^-1)_ij, i and j in the envelope (blocks that couple) */
static inline qmb_real zinv(const qmb_scratch *s, int n, int i, int j) {
  (void)n;
  return i >= j ? s->A[AT(i, j)] : s->A[AT(j, i)];
}

/* the forms of a block's position columns (position_forms) */
enum { QMB_PC_ZERO, QMB_PC_DIAG, QMB_PC_GEN };

/* the structure of each block's position columns: zero (rotation rows),
 * diagonal (point rows [+-I, -[r]x] not turned) or general; a product
 * with a structural zero changes no sum, so the sums that leave them
 * out keep their value (kb, sb: the nk blocks at a body and its side) */
static void position_forms(const qmb_scratch *s, const int *kb, const int *sb, int nk,
                           unsigned char *pc) {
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
}

/* M += sum_k J_k^T (sum_l Z_kl J_l) over the blocks at a body (6 x 6,
 * symmetric) */
static void body_information(const qmb_scratch *s, int n, const int *kb, const int *sb, int nk,
                             const unsigned char *pc, qmb_real M[6][6]) {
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
}

/* N_b -= (N6 M) N6^T, accepted if positive definite (its pose block
 * decides: qmb_accept_cov_pose) */
static void body_update(const qmb_model *m, qmb_data *d, int b, qmb_real M[6][6]) {
  qmb_scratch *s = &d->scratch;
  /* X = N6 M, then N_b - X N6^T (upper triangle) */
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
  qmb_accept_cov_pose(m, d, b, Pn); /* (its upper triangle) */
}

/* the blocks of kb, sb that are not a slipped contact's (theirs are zero
 * rows of the identity); returns how many */
static int kept(const qmb_scratch *s, int *kb, int *sb, int nk) {
  int j = 0;
  for (int a = 0; a < nk; a++) {
    if (!qmb_prj_is_dropped(s, &s->blk[kb[a]])) kb[j] = kb[a], sb[j++] = sb[a];
  }
  return j;
}

/* Simon & Chia on every body's own part: N_b -= G_b A^-1 G_b^T, G_b =
 * N6 J_b^T with N6 = N_b's columns of the position and rotation error (the
 * rows of a position block depend on nothing else; J of the last
 * linearisation, as G and A). Over the blocks that
 * touch b (they couple through b, so their entries of A^-1 are in the
 * envelope; a slipped contact's are out, zero rows of the identity):
 *   M = sum_k J_k^T (sum_l Z_kl J_l)   (6 x 6),   N_b -= (N6 M) N6^T,
 * a quarter fewer products than G Z G^T and no limit on the number of
 * blocks at a body. A body whose result is not positive definite keeps its
 * covariance (flagged). */
void qmb_prj_cov_update_bodies(const qmb_model *m, qmb_data *d, int nblk, int n) {
  qmb_scratch *s = &d->scratch;
  inverse(d, n, 0);
  qmb_body_lists L;
  qmb_prj_body_lists(s, nblk, &L);
  for (int b = 1; b < m->nbody; b++) {
    int kb[QMB_MAX_BLOCKS], sb[QMB_MAX_BLOCKS], nk = 0;
    for (int k = L.head[b], sk = L.hs[b]; k >= 0;) {
      kb[nk] = k, sb[nk++] = sk;
      const int k2 = L.nx[k][sk];
      sk = L.ns[k][sk];
      k = k2;
    }
    if (s->drop) nk = kept(s, kb, sb, nk);
    if (nk == 0) continue; /* body not constrained */
    unsigned char pc[QMB_MAX_BLOCKS];
    position_forms(s, kb, sb, nk, pc);
    qmb_real M[6][6] = {{0}};
    body_information(s, n, kb, sb, nk, pc, M);
    body_update(m, d, b, M);
  }
}

/* the same for the common mode: Pc -= Gc A^-1 Gc^T over the contact rows
 * (states not in use have zero rows in Gc and stay untouched), as Y Y^T
 * with Y = Gc L_Z, Z = (A^-1)_cc = L_Z L_Z^T (a third fewer products than
 * Gc Z Gc^T). Z is positive definite for a consistent factor; if its own
 * factorisation fails the common mode is left as it was (flagged). */
void qmb_prj_cov_update_common(const qmb_model *m, qmb_data *d, int n) {
  qmb_scratch *s = &d->scratch;
  if (s->ncblk == 0) return;
  enum { NR = 2 * QMB_MAX_CONTACTS * 3 };
  int act[NC], rows[NR], nr = 0, r0 = n;
  const int na = qmb_cm_active(d, act);
  const qmb_real *gc[NR]; /* Gc column of each contact row (stride 3) */
  for (int k = 0; k < s->ncblk; k++) {
    const qmb_cblock *cb = &s->cblk[k];
    const qmb_block *bk = &s->blk[cb->blk];
    if (qmb_prj_is_dropped(s, bk)) continue; /* decoupled rows */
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
  qmb_cm_keep keep;
  qmb_cm_keep_save(d, d->Pc, &keep);
  for (int a = 0; a < na; a++) {
    qmb_real *pa = &d->Pc[act[a] * NC];
    for (int b = a; b < na; b++) {
      qmb_real t = 0;
      for (int j = 0; j < nr; j++) t += Y[a][j] * Y[b][j];
      pa[act[b]] -= t;
      if (b != a) d->Pc[act[b] * NC + act[a]] = pa[act[b]];
    }
  }
  qmb_cm_keep_restore(&keep, d->Pc);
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
