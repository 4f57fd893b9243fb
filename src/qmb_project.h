/* qmb_project.h - what the files of the projection share (internal):
 * qmb_project.c (the position projection's iteration, the motion
 * projection), qmb_project_sys.c (the linear system), qmb_project_cov.c
 * (the covariance updates) and qmb_project_drop.c (slips). */
#ifndef QMB_PROJECT_H
#define QMB_PROJECT_H

#include "qmb_internal.h"
#include "qmb_la.h"

/* A (J Sigma J^T, its factor, its selected inverse) is the packed lower
 * triangle */
#define AT(i, j) (qmb_la_row((i), QMB_LA_PACKED) + (size_t)(j))

/* --- qmb_project_sys.c: the linear system ---------------------------------- */
/* lambda from the blocks' rhs, the bodies' own displacements delta and the
 * common mode's dc; 0 on success */
int qmb_prj_solve(const qmb_model *m, qmb_data *d, int nblk, int n, qmb_real (*delta)[QMB_NX],
                  qmb_real *dc);
/* the position system linearised at the iterate: U, Gc, G, A, its factor,
 * the solve; 0 on success */
int qmb_prj_linearize(const qmb_model *m, qmb_data *d, int nblk, int nrow);
/* A's rows from `from` (a block's first row) on assembled and factored
 * again, with the blocks as they are now (a dropped contact's rows
 * decoupled); the rows before are kept. 0 on success */
int qmb_prj_refactor(const qmb_model *m, qmb_data *d, int nblk, int n, int from);
/* the motion system of the current blocks, factored and solved; 0 on
 * success */
int qmb_prj_motion_solve(const qmb_model *m, qmb_data *d, int nblk, int nrow);

/* --- qmb_project_cov.c: the covariance updates ----------------------------- */
/* the block sides at each body, in block order: (head[b], hs[b]) the
 * first, (nx[k][side], ns[k][side]) the one after block k's side (-1:
 * none) */
typedef struct {
  signed char head[QMB_MAX_BODIES], hs[QMB_MAX_BODIES];
  signed char nx[QMB_MAX_BLOCKS][2], ns[QMB_MAX_BLOCKS][2];
} qmb_body_lists;
_Static_assert(QMB_MAX_BLOCKS <= 127, "block indices fit a signed char");
void qmb_prj_body_lists(const qmb_scratch *s, int nblk, qmb_body_lists *bl);

/* every body's own part: N_b -= G_b A^-1 G_b^T */
void qmb_prj_cov_update_bodies(const qmb_model *m, qmb_data *d, int nblk, int n);
/* the common mode: Pc -= Gc A^-1 Gc^T (the last use of A in a projection) */
void qmb_prj_cov_update_common(const qmb_model *m, qmb_data *d, int n);

/* --- qmb_project_drop.c: slips --------------------------------------------- */
/* whether block bk belongs to a contact whose rows are out */
static inline int qmb_prj_is_dropped(const qmb_scratch *s, const qmb_block *bk) {
  return bk->contact >= 0 && (s->drop & (1u << bk->contact)) != 0;
}
/* the dropped contact's rows after a constraint evaluation: nothing */
void qmb_prj_drop_zero(qmb_data *d, int nblk);
/* take the rows of the contacts in mask out of the factored, solved
 * system (the factor from their first row on made again), and solve
 * again; 0 on success */
int qmb_prj_drop(const qmb_model *m, qmb_data *d, int nblk, int n, unsigned mask);
/* block bk's leave-one-out chi^2 lambda_k^T (A^-1)_kk^-1 lambda_k from the
 * factor in s->A, or the one-pass bound |L_k^T lambda_k|^2 (>= it) when
 * that is at most gate */
qmb_real qmb_prj_contact_chi2(const qmb_data *d, const qmb_block *bk, int n, qmb_real gate);
/* the contact whose blocks of kind `kind` fail the slip gate worst, as a
 * bit mask (0: none) */
unsigned qmb_prj_slipped(const qmb_model *m, qmb_data *d, int nblk, int n, int kind);
/* the anchors of the contacts in mask moved to their feet (QMB_FAULT_SLIP) */
void qmb_prj_reanchor(const qmb_model *m, qmb_data *d, unsigned mask);

#endif /* QMB_PROJECT_H */
