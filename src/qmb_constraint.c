/* qmb_constraint.c - constraint rows in maximal coordinates.
 *
 * Each block holds up to three rows touching at most two bodies, with the
 * Jacobian with respect to each body's (dp, dtheta) (position blocks) or
 * (dv, dw) (motion blocks), dtheta a left (world-frame) rotation.
 *
 * Joint j, parent a, child b, anchors r_a = R_a (pos_parent - ipos_a),
 * r_b = R_b (pos_child - ipos_b):
 *   position     p_a + r_a - p_b - r_b = 0          J_a = [I, -[r_a]x], J_b = [-I, [r_b]x]
 *   orientation  log(q_b * (q_a * q_rel(theta))^-1) = 0
 *                                                   J_a = [0, -Jr^-1(e)], J_b = [0, Jl^-1(e)]
 *   velocity     v_a + w_a x r_a - v_b - w_b x r_b = 0
 *   angular      w_b - w_a - sum_k rate_k u_k = 0   (u_k: hinge axis in the world)
 * A hinge without an encoder takes its angle from the current estimate and
 * the orientation / angular rows are reduced to the two directions normal to
 * its axis. Contact c on foot f with sole offset s = R_f (pos - ipos_f) and
 * anchor (p*, q*):
 *   p_f + s - p* = 0, log(q_f q_sole (q*)^-1) = 0, v_f + w_f x s = 0, w_f = 0.
 */
#include "qmb_internal.h"
#include "qmb_la.h"
#include "qmb_quat.h"

/* two unit vectors normal to the unit vector u */
static void normal_basis(const qmb_real u[3], qmb_real b1[3], qmb_real b2[3]) {
  qmb_real t[3] = {0, 0, 0};
  qmb_real ax = QMB_FABS(u[0]), ay = QMB_FABS(u[1]), az = QMB_FABS(u[2]);
  if (ax <= ay && ax <= az)
    t[0] = 1;
  else if (ay <= az)
    t[1] = 1;
  else
    t[2] = 1;
  qmb_v3_cross(b1, u, t);
  qmb_real n = qmb_v3_norm(b1);
  for (int i = 0; i < 3; i++) b1[i] /= n;
  qmb_v3_cross(b2, u, b1);
}

static qmb_block *new_block(qmb_data *d, int *nblk, int *nrow, int kind, int a, int b, int rows,
                            qmb_real comp, int jac) {
  /* qmb_model_check bounds both: 2 blocks and 6 rows per joint and contact */
  QMB_ASSERT(*nblk < QMB_MAX_BLOCKS);
  QMB_ASSERT(*nrow + rows <= QMB_MAX_ROWS);
  qmb_block *k = &d->scratch.blk[(*nblk)++];
  k->kind = kind;
  k->form = (kind == QMB_KIND_JROT || kind == QMB_KIND_CROT)   ? QMB_FORM_ROT
            : (kind == QMB_KIND_JANG || kind == QMB_KIND_CANG) ? QMB_FORM_ANG
                                                               : QMB_FORM_LIN;
  k->nrow = rows;
  k->row0 = *nrow;
  k->body[0] = a;
  k->body[1] = b;
  k->contact = -1;
  if (jac) qmb_la_zero(&k->J[0][0][0], 2 * 3 * 6);
  for (int i = 0; i < 3; i++) {
    k->c[i] = 0;
    k->comp[i] = comp;
  }
  *nrow += rows;
  return k;
}

/* J = [I, -[r]x] scaled by sign on rows 0..2 */
static void set_point_jac(qmb_real J[3][6], const qmb_real r[3], qmb_real sign) {
  for (int i = 0; i < 3; i++) {
    for (int c = 0; c < 6; c++) J[i][c] = 0;
    J[i][i] = sign;
  }
  /* -[r]x */
  J[0][4] = sign * r[2];
  J[0][5] = -sign * r[1];
  J[1][3] = -sign * r[2];
  J[1][5] = sign * r[0];
  J[2][3] = sign * r[1];
  J[2][4] = -sign * r[0];
}

/* reduce a 3-row block to the 2 rows normal to u */
static void reduce_rows(qmb_block *k, const qmb_real u[3], int jac) {
  qmb_real b1[3], b2[3], J[2][3][6], c[3];
  normal_basis(u, b1, b2);
  const qmb_real *B[2] = {b1, b2};
  for (int s = 0; s < 2 && jac; s++) {
    for (int r = 0; r < 2; r++) {
      for (int col = 0; col < 6; col++) {
        J[s][r][col] =
            B[r][0] * k->J[s][0][col] + B[r][1] * k->J[s][1][col] + B[r][2] * k->J[s][2][col];
      }
    }
  }
  for (int r = 0; r < 2; r++) c[r] = qmb_v3_dot(B[r], k->c);
  if (jac) qmb_la_zero(&k->J[0][0][0], 2 * 3 * 6);
  for (int s = 0; s < 2 && jac; s++) {
    for (int r = 0; r < 2; r++) {
      for (int col = 0; col < 6; col++) k->J[s][r][col] = J[s][r][col];
    }
  }
  k->c[0] = c[0];
  k->c[1] = c[1];
  k->c[2] = 0;
  k->nrow = 2;
  k->form = QMB_FORM_ROT; /* the rows are general on the angular part now */
}

/* world-frame anchor offset of a body point */
static void anchor(const qmb_model *m, const qmb_data *d, int b, const qmb_real pos[3],
                   qmb_real r[3]) {
  qmb_real t[3];
  for (int i = 0; i < 3; i++) t[i] = pos[i] - m->body[b].ipos[i];
  qmb_quat_rotate(r, d->x[b].q, t);
}

void qmb_hinge_cache_clear(qmb_data *d) {
  for (int j = 0; j < QMB_MAX_JOINTS; j++) {
    for (int k = 0; k < QMB_MAX_HINGES; k++) d->scratch.hinge_q[j][k].ok = 0;
    d->scratch.joint_q[j].ok = 0;
  }
}

/* hinge k of joint j, measured (qmb_model_check: at most one hinge of a
 * joint is not), turned by its encoder's angle: made again only when the
 * encoder reads differently (bit for bit: the same reading gives the same
 * rotation) */
static const qmb_real *hinge_quat(qmb_data *d, const qmb_joint *jt, int j, int k) {
  const qmb_hinge *h = &jt->hinge[k];
  qmb_hinge_q *c = &d->scratch.hinge_q[j][k];
  if (!c->ok || memcmp(&c->enc, &d->enc[h->encoder], sizeof c->enc) != 0) {
    qmb_quat_axis_angle(c->q, h->axis, qmb_hinge_angle(h, d->enc));
    c->enc = d->enc[h->encoder];
    c->ok = 1;
  }
  return c->q;
}

/* a plain joint: every hinge measured and at the joint's origin (the NAO's
 * all are), so its position rows need only its relative rotation */
static int joint_plain(const qmb_joint *jt) {
  for (int k = 0; k < jt->nhinge && k < QMB_MAX_HINGES; k++) {
    const qmb_hinge *h = &jt->hinge[k];
    if (h->encoder < 0 || h->pos[0] != 0 || h->pos[1] != 0 || h->pos[2] != 0) return 0;
  }
  return 1;
}

/* quat_parent H_1 .. H_n quat_child^-1 of plain joint j, made again only
 * when one of its encoders reads differently */
static const qmb_real *joint_rel(qmb_data *d, const qmb_joint *jt, int j) {
  qmb_joint_q *c = &d->scratch.joint_q[j];
  int same = c->ok;
  for (int k = 0; k < jt->nhinge && k < QMB_MAX_HINGES && same; k++) {
    same = memcmp(&c->enc[k], &d->enc[jt->hinge[k].encoder], sizeof c->enc[k]) == 0;
  }
  if (!same) {
    qmb_real q[4];
    qmb_la_copy(q, jt->quat_parent, 4);
    for (int k = 0; k < jt->nhinge && k < QMB_MAX_HINGES; k++) {
      qmb_quat_mul(q, q, hinge_quat(d, jt, j, k));
      c->enc[k] = d->enc[jt->hinge[k].encoder];
    }
    qmb_quat_mul_conj(c->q, q, jt->quat_child);
    c->ok = 1;
  }
  return c->q;
}

/* hinge chain of joint jt at the current state: the world orientation of
 * the joint frame before hinge k, for every k (qpre[k]), the free angle of
 * an unmeasured hinge (index *ufree, -1 if none) */
static void joint_chain(const qmb_model *m, const qmb_joint *jt, qmb_data *d,
                        qmb_real qpre[QMB_MAX_HINGES + 1][4], int *ufree, qmb_real *free_angle) {
  const int jj = (int)(jt - m->joint);
  *ufree = -1;
  *free_angle = 0;
  for (int k = 0; k < jt->nhinge; k++) {
    if (jt->hinge[k].encoder < 0) *ufree = k;
  }
  if (*ufree >= 0) {
    /* twist of the hinge that explains the current relative rotation:
     * M = (q_a q_p H_1..H_{k-1})^-1 q_b q_c (H_{k+1}..H_n)^-1 */
    int f = *ufree;
    qmb_real ql[4], qr[4] = {1, 0, 0, 0}, M[4], t[4];
    qmb_quat_mul(ql, d->x[jt->parent].q, jt->quat_parent);
    for (int k = 0; k < f && k < QMB_MAX_HINGES; k++)
      qmb_quat_mul(ql, ql, hinge_quat(d, jt, jj, k));
    for (int k = f + 1; k < jt->nhinge && k < QMB_MAX_HINGES; k++) {
      qmb_quat_mul(qr, qr, hinge_quat(d, jt, jj, k));
    }
    qmb_quat_mul(t, d->x[jt->child].q, jt->quat_child);
    qmb_quat_mul_conj(t, t, qr);
    qmb_quat_conj(M, ql);
    qmb_quat_mul(M, M, t);
    *free_angle = qmb_quat_twist(M, jt->hinge[f].axis);
  }
  qmb_quat_mul(qpre[0], d->x[jt->parent].q, jt->quat_parent);
  /* nhinge <= QMB_MAX_HINGES (qmb_model_check); the bound is repeated so
   * the compiler can see the array stays in range */
  for (int k = 0; k < jt->nhinge && k < QMB_MAX_HINGES; k++) {
    if (jt->hinge[k].encoder >= 0) {
      qmb_quat_mul(qpre[k + 1], qpre[k], hinge_quat(d, jt, jj, k));
    } else {
      qmb_real hq[4];
      qmb_quat_axis_angle(hq, jt->hinge[k].axis, *free_angle);
      qmb_quat_mul(qpre[k + 1], qpre[k], hq);
    }
  }
}

/* world-frame offset of joint jt's end point from the parent's centre of
 * mass: R_a (pos_parent - ipos_a) plus every hinge offset turned by the
 * hinges before it (qpre from joint_chain); down[j] (optional) = the part of
 * it downstream of hinge j, which hinge j's rate moves */
static void joint_anchor(const qmb_model *m, const qmb_data *d, const qmb_joint *jt,
                         qmb_real qpre[QMB_MAX_HINGES + 1][4], qmb_real ra[3],
                         qmb_real down[QMB_MAX_HINGES][3]) {
  qmb_real off[QMB_MAX_HINGES][3];
  anchor(m, d, jt->parent, jt->pos_parent, ra);
  for (int k = 0; k < jt->nhinge && k < QMB_MAX_HINGES; k++) {
    const qmb_real *hp = jt->hinge[k].pos;
    if (hp[0] == 0 && hp[1] == 0 && hp[2] == 0) {
      /* a hinge at the joint's origin (most are): no offset to turn */
      qmb_la_zero(off[k], 3);
      continue;
    }
    qmb_quat_rotate(off[k], qpre[k], hp);
    for (int i = 0; i < 3; i++) ra[i] += off[k][i];
  }
  if (!down) return;
  for (int j = 0; j < jt->nhinge && j < QMB_MAX_HINGES; j++) {
    qmb_la_zero(down[j], 3);
    for (int k = j + 1; k < jt->nhinge && k < QMB_MAX_HINGES; k++) {
      for (int i = 0; i < 3; i++) down[j][i] += off[k][i];
    }
  }
}

static void joint_pos(const qmb_model *m, qmb_data *d, int j, int *nb, int *nrow, int jac) {
  const qmb_options *o = &m->opt;
  int nblk = *nb;
  {
    const qmb_joint *jt = &m->joint[j];
    int a = jt->parent, b = jt->child;
    qmb_real qpre[QMB_MAX_HINGES + 1][4], fa, ra[3], rb[3], qt[4];
    int uf = -1;
    /* the target orientation q_t = q_a q_rel (q_rel: quat_parent, the
     * hinges, quat_child^-1) */
    if (joint_plain(jt)) {
      anchor(m, d, a, jt->pos_parent, ra);
      qmb_quat_mul(qt, d->x[a].q, joint_rel(d, jt, j));
    } else {
      joint_chain(m, jt, d, qpre, &uf, &fa);
      joint_anchor(m, d, jt, qpre, ra, NULL);
      qmb_quat_mul_conj(qt, qpre[jt->nhinge], jt->quat_child);
    }
    anchor(m, d, b, jt->pos_child, rb);

    qmb_block *k = new_block(d, &nblk, nrow, QMB_KIND_JPOS, a, b, 3, o->comp_joint_pos, jac);
    for (int i = 0; i < 3; i++) k->c[i] = d->x[a].p[i] + ra[i] - d->x[b].p[i] - rb[i];
    if (jac) {
      set_point_jac(k->J[0], ra, 1);
      set_point_jac(k->J[1], rb, -1);
    }

    /* orientation: e = log(q_b q_t^-1) */
    qmb_real dq[4], e[3], Jli[9];
    qmb_quat_mul_conj(dq, d->x[b].q, qt);
    qmb_quat_log(e, dq);
    k = new_block(d, &nblk, nrow, QMB_KIND_JROT, a, b, 3, o->comp_joint_rot, jac);
    for (int i = 0; i < 3; i++) k->c[i] = e[i];
    if (jac) {
      qmb_so3_jl_inv(Jli, e);
      for (int i = 0; i < 3; i++) {
        for (int c = 0; c < 3; c++) {
          k->J[1][i][3 + c] = Jli[i * 3 + c];
          k->J[0][i][3 + c] = -Jli[c * 3 + i]; /* -Jr^-1 = -(Jl^-1)^T */
        }
      }
    }
    if (uf >= 0) {
      qmb_real u[3];
      qmb_quat_rotate(u, qpre[uf], jt->hinge[uf].axis);
      *nrow -= 1;
      reduce_rows(k, u, jac);
    }
  }
  *nb = nblk;
}

static void contact_pos(const qmb_model *m, qmb_data *d, int c, int *nb, int *nrow, int jac) {
  const qmb_options *o = &m->opt;
  int nblk = *nb;
  {
    const qmb_contact *ct = &m->contact[c];
    int f = ct->body;
    qmb_real s[3];
    anchor(m, d, f, ct->pos, s);
    qmb_block *k = new_block(d, &nblk, nrow, QMB_KIND_CPOS, f, -1, 3, o->comp_contact_pos, jac);
    k->contact = c;
    for (int i = 0; i < 3; i++) {
      k->c[i] = d->x[f].p[i] + s[i] - d->anchor_pos[c][i];
      if (jac) k->J[1][i][3 + i] = -1; /* wrt the anchor's position */
    }
    if (jac) set_point_jac(k->J[0], s, 1);

    qmb_real qs[4], dq[4], e[3], Jli[9];
    qmb_quat_mul(qs, d->x[f].q, ct->quat);
    qmb_quat_mul_conj(dq, qs, d->anchor_quat[c]);
    qmb_quat_log(e, dq);
    k = new_block(d, &nblk, nrow, QMB_KIND_CROT, f, -1, 3, o->comp_contact_rot, jac);
    k->contact = c;
    for (int i = 0; i < 3; i++) k->c[i] = e[i];
    if (jac) qmb_so3_jl_inv(Jli, e);
    for (int i = 0; i < 3 && jac; i++) {
      for (int cc = 0; cc < 3; cc++) {
        k->J[0][i][3 + cc] = Jli[i * 3 + cc];
        k->J[1][i][3 + cc] = -Jli[cc * 3 + i]; /* wrt the anchor's rotation: -Jr^-1 */
      }
    }
  }
  *nb = nblk;
}

/* Blocks in the order of d->order (qmb_constraint_order): a block couples
 * with another only through a shared body, and the order keeps those
 * couplings close to the diagonal, so the envelope of J Sigma J^T stays
 * narrow (qmb_la_chol_env). */
int qmb_cblock_anchor_col(const qmb_block *bk) {
  if (bk->contact < 0) return -1;
  if (bk->kind == QMB_KIND_CPOS) return QMB_CM_ANCHOR(bk->contact);
  if (bk->kind == QMB_KIND_CROT) return QMB_CM_ANCHOR(bk->contact) + 3;
  return -1;
}

int qmb_constraint_pos(const qmb_model *m, qmb_data *d, int *nrow, int jac) {
  int nblk = 0;
  *nrow = 0;
  for (int i = 0; i < d->norder; i++) {
    int o = d->order[i];
    if (o >= 0)
      joint_pos(m, d, o, &nblk, nrow, jac);
    else if (d->contact_active[-1 - o])
      contact_pos(m, d, -1 - o, &nblk, nrow, jac);
  }
  return nblk;
}

static void joint_vel(const qmb_model *m, qmb_data *d, int j, int *nb, int *nrow) {
  const qmb_options *o = &m->opt;
  int nblk = *nb;
  {
    const qmb_joint *jt = &m->joint[j];
    int a = jt->parent, b = jt->child;
    const qmb_state *xa = &d->x[a], *xb = &d->x[b];
    qmb_real qpre[QMB_MAX_HINGES + 1][4], fa, ra[3], rb[3], wa[3], wb[3], down[QMB_MAX_HINGES][3];
    int uf;
    joint_chain(m, jt, d, qpre, &uf, &fa);
    joint_anchor(m, d, jt, qpre, ra, down);
    anchor(m, d, b, jt->pos_child, rb);
    qmb_v3_cross(wa, xa->w, ra);
    qmb_v3_cross(wb, xb->w, rb);
    qmb_real lever = 0; /* rates moving offsets: their variance on the lever arms */
    for (int h = 0; h < jt->nhinge && h < QMB_MAX_HINGES; h++) {
      if (h != uf) lever += qmb_v3_dot(down[h], down[h]);
    }
    qmb_block *k = new_block(d, &nblk, nrow, QMB_KIND_JVEL, a, b, 3,
                             o->comp_joint_vel + lever * d->enc_rate_var, 1);
    for (int i = 0; i < 3; i++) k->c[i] = xa->v[i] + wa[i] - xb->v[i] - wb[i];
    /* the hinges' rates move the offsets downstream of them (an unmeasured
     * hinge has none downstream: qmb_model_check); uh: the measured hinges'
     * axes in the world (for the angular rows too) */
    qmb_real uh[QMB_MAX_HINGES][3];
    for (int h = 0; h < jt->nhinge && h < QMB_MAX_HINGES; h++) {
      if (h == uf) continue;
      qmb_quat_rotate(uh[h], qpre[h], jt->hinge[h].axis);
      if (down[h][0] == 0 && down[h][1] == 0 && down[h][2] == 0) continue; /* (no offset) */
      qmb_real us[3];
      qmb_v3_cross(us, uh[h], down[h]);
      qmb_real rate = qmb_hinge_rate(&jt->hinge[h], d->enc_rate);
      for (int i = 0; i < 3; i++) k->c[i] += rate * us[i];
    }
    set_point_jac(k->J[0], ra, 1);
    set_point_jac(k->J[1], rb, -1);

    /* the encoder rates' own variance (differenced rates: 2 noise^2 / dt^2)
     * adds to the rows' compliance, once per measured hinge */
    int nmeas = 0;
    for (int h = 0; h < jt->nhinge && h < QMB_MAX_HINGES; h++) nmeas += h != uf;
    k = new_block(d, &nblk, nrow, QMB_KIND_JANG, a, b, 3,
                  o->comp_joint_angvel + (qmb_real)nmeas * d->enc_rate_var, 1);
    for (int i = 0; i < 3; i++) {
      k->c[i] = xb->w[i] - xa->w[i];
      k->J[0][i][3 + i] = -1;
      k->J[1][i][3 + i] = 1;
    }
    for (int h = 0; h < jt->nhinge && h < QMB_MAX_HINGES; h++) {
      if (h == uf) continue;
      qmb_real rate = qmb_hinge_rate(&jt->hinge[h], d->enc_rate);
      for (int i = 0; i < 3; i++) k->c[i] -= rate * uh[h][i];
    }
    if (uf >= 0) {
      qmb_real u[3];
      qmb_quat_rotate(u, qpre[uf], jt->hinge[uf].axis);
      *nrow -= 1;
      reduce_rows(k, u, 1);
    }
  }
  *nb = nblk;
}

static void contact_vel(const qmb_model *m, qmb_data *d, int c, int *nb, int *nrow) {
  const qmb_options *o = &m->opt;
  int nblk = *nb;
  {
    const qmb_contact *ct = &m->contact[c];
    int f = ct->body;
    const qmb_state *xf = &d->x[f];
    qmb_real s[3], ws[3];
    anchor(m, d, f, ct->pos, s);
    qmb_v3_cross(ws, xf->w, s);
    /* softer for a while after a slip (opt.slip_soften_*) */
    const int soft = d->slip_soft[c] > 0;
    qmb_block *k = new_block(d, &nblk, nrow, QMB_KIND_CVEL, f, -1, 3,
                             (soft ? o->slip_soften_vel : QMB_R(1)) * o->comp_contact_vel, 1);
    k->contact = c;
    for (int i = 0; i < 3; i++) k->c[i] = xf->v[i] + ws[i];
    set_point_jac(k->J[0], s, 1);
    const qmb_real sa = soft ? o->slip_soften_angvel : QMB_R(1);
    k = new_block(d, &nblk, nrow, QMB_KIND_CANG, f, -1, 3, sa * o->comp_contact_angvel, 1);
    k->contact = c;
    k->comp[2] = sa * o->comp_contact_angvel_yaw; /* world z: rows 0, 1 span the horizontal */
    for (int i = 0; i < 3; i++) {
      k->c[i] = xf->w[i];
      k->J[0][i][3 + i] = 1;
    }
  }
  *nb = nblk;
}

/* motion blocks in the same order as the position blocks; contacts in
 * skip (bit c) left out */
int qmb_constraint_vel(const qmb_model *m, qmb_data *d, int *nrow, unsigned skip) {
  int nblk = 0;
  *nrow = 0;
  for (int i = 0; i < d->norder; i++) {
    int o = d->order[i];
    if (o >= 0)
      joint_vel(m, d, o, &nblk, nrow);
    else if (d->contact_active[-1 - o] && !(skip & (1u << (-1 - o))))
      contact_vel(m, d, -1 - o, &nblk, nrow);
  }
  return nblk;
}

static void emit_contacts(const qmb_model *m, qmb_data *d, int b) {
  for (int c = 0; c < m->ncontact; c++) {
    if (m->contact[c].body == b) d->order[d->norder++] = -1 - c;
  }
}

/* joints of the root's child subtree `top` from the root down (up = 0) or
 * from the leaves up (up = 1), with its contacts after (before) them */
static void emit_subtree(const qmb_model *m, qmb_data *d, const int *top, int kid, int up) {
  if (up) {
    for (int b = m->nbody - 1; b >= 1; b--) {
      if (top[b] == kid) emit_contacts(m, d, b);
    }
    for (int b = m->nbody - 1; b >= 1; b--) {
      if (top[b] == kid) d->order[d->norder++] = b - 1;
    }
  } else {
    for (int b = 1; b < m->nbody; b++) {
      if (top[b] == kid) d->order[d->norder++] = b - 1;
    }
    for (int b = 1; b < m->nbody; b++) {
      if (top[b] == kid) emit_contacts(m, d, b);
    }
  }
}

/* The order of the constraint blocks, from the body tree. The root has no
 * own covariance (qmb_common.c), so the root's child subtrees couple only
 * through their contacts, which couple with each other through the common
 * mode. Subtrees without contacts come first; then the subtrees with
 * contacts, the first from the root down ending with its contacts, the
 * root's own contacts, the last one starting with its contacts and going
 * up to the root. For the NAO legs: hip, knee, ankle, left sole, right sole,
 * ankle, knee, hip - J Sigma J^T is block-tridiagonal. */
void qmb_constraint_order(const qmb_model *m, qmb_data *d) {
  int top[QMB_MAX_BODIES], has_contact[QMB_MAX_BODIES], kids[QMB_MAX_BODIES], nk = 0;
  d->norder = 0;
  top[0] = 0;
  for (int b = 0; b < m->nbody; b++) has_contact[b] = 0;
  for (int b = 1; b < m->nbody; b++) {
    int p = m->joint[b - 1].parent;
    top[b] = (p == 0) ? b : top[p];
    if (p == 0) kids[nk++] = b;
  }
  for (int c = 0; c < m->ncontact; c++) {
    int b = m->contact[c].body;
    if (b > 0) has_contact[top[b]] = 1;
  }
  int last = -1;
  for (int i = 0; i < nk; i++) {
    if (has_contact[kids[i]]) last = kids[i];
  }
  for (int i = 0; i < nk; i++) {
    if (!has_contact[kids[i]]) emit_subtree(m, d, top, kids[i], 0);
  }
  int ncs = 0;
  for (int i = 0; i < nk; i++) ncs += has_contact[kids[i]];
  for (int i = 0; i < nk; i++) {
    if (has_contact[kids[i]] && (kids[i] != last || ncs == 1)) emit_subtree(m, d, top, kids[i], 0);
  }
  emit_contacts(m, d, 0);
  if (ncs > 1) emit_subtree(m, d, top, last, 1);
}
