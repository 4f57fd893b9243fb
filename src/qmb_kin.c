/* qmb_kin.c - forward kinematics, kinematic links, centre of mass. */
#include "qmb_internal.h"
#include "qmb_la.h"
#include "qmb_quat.h"

static qmb_real hinge_scale(const qmb_hinge *h) { return h->scale != 0 ? h->scale : QMB_R(1); }

qmb_real qmb_hinge_angle(const qmb_hinge *h, const qmb_real *enc) {
  if (h->encoder < 0 || !enc) return 0;
  return hinge_scale(h) * (enc[h->encoder] + h->offset);
}

qmb_real qmb_hinge_rate(const qmb_hinge *h, const qmb_real *rate) {
  if (h->encoder < 0 || !rate) return 0;
  return hinge_scale(h) * rate[h->encoder];
}

void qmb_joint_rel(const qmb_joint *jt, const qmb_real *enc, const qmb_real *free_angle,
                   qmb_real qrel[4], qmb_real anchor[3]) {
  qmb_real q[4], hq[4], t[3];
  qmb_la_copy(q, jt->quat_parent, 4);
  if (anchor) qmb_la_copy(anchor, jt->pos_parent, 3);
  for (int k = 0; k < jt->nhinge && k < QMB_MAX_HINGES; k++) {
    const qmb_hinge *h = &jt->hinge[k];
    if (anchor) {
      /* the hinge's origin, in the frame before it turns */
      qmb_quat_rotate(t, q, h->pos);
      for (int i = 0; i < 3; i++) anchor[i] += t[i];
    }
    qmb_real th = h->encoder >= 0 ? qmb_hinge_angle(h, enc) : (free_angle ? *free_angle : 0);
    qmb_quat_axis_angle(hq, h->axis, th);
    qmb_quat_mul(q, q, hq);
  }
  qmb_quat_mul_conj(qrel, q, jt->quat_child);
}

/* centre of mass of every kinematic link relative to its host's centre of
 * mass, host axes: r[k] */
static void kin_local(const qmb_model *m, const qmb_real *enc, qmb_real (*r)[3]) {
  qmb_real o[QMB_MAX_KIN][3], q[QMB_MAX_KIN][4];
  for (int k = 0; k < m->nkin; k++) {
    const qmb_kin *l = &m->kin[k];
    qmb_real po[3] = {0, 0, 0}, pq[4] = {1, 0, 0, 0}, t[3];
    if (l->parent >= 0) {
      qmb_la_copy(po, o[l->parent], 3);
      qmb_la_copy(pq, q[l->parent], 4);
    }
    qmb_quat_rotate(t, pq, l->pos);
    for (int i = 0; i < 3; i++) o[k][i] = po[i] + t[i];
    qmb_quat_mul(q[k], pq, l->quat);
    if (l->hinge.axis[0] != 0 || l->hinge.axis[1] != 0 || l->hinge.axis[2] != 0) {
      qmb_real hq[4];
      qmb_quat_axis_angle(hq, l->hinge.axis, qmb_hinge_angle(&l->hinge, enc));
      qmb_quat_mul(q[k], q[k], hq);
    }
    qmb_quat_rotate(t, q[k], l->ipos);
    const qmb_real *hip = m->body[l->body].ipos;
    for (int i = 0; i < 3; i++) r[k][i] = o[k][i] + t[i] - hip[i];
  }
}

void qmb_kin_update(const qmb_model *m, qmb_data *d, const qmb_real *enc, qmb_real dt,
                    int have_prev) {
  qmb_real r[QMB_MAX_KIN][3];
  kin_local(m, enc, r);
  for (int k = 0; k < m->nkin; k++) {
    for (int i = 0; i < 3; i++) {
      d->kin_rdot[k][i] = (have_prev && dt > 0) ? (r[k][i] - d->kin_r[k][i]) / dt : 0;
      d->kin_r[k][i] = r[k][i];
    }
  }
}

void qmb_com_update(const qmb_model *m, qmb_data *d) {
  qmb_real c[3] = {0, 0, 0}, cv[3] = {0, 0, 0}, mass = 0;
  for (int i = 0; i < m->nbody; i++) {
    qmb_real mi = m->body[i].mass;
    for (int a = 0; a < 3; a++) {
      c[a] += mi * d->x[i].p[a];
      cv[a] += mi * d->x[i].v[a];
    }
    mass += mi;
  }
  for (int k = 0; k < m->nkin; k++) {
    const qmb_kin *l = &m->kin[k];
    const qmb_state *h = &d->x[l->body];
    qmb_real rw[3], rdw[3], wxr[3];
    qmb_quat_rotate(rw, h->q, d->kin_r[k]);
    qmb_quat_rotate(rdw, h->q, d->kin_rdot[k]);
    qmb_v3_cross(wxr, h->w, rw);
    for (int a = 0; a < 3; a++) {
      c[a] += l->mass * (h->p[a] + rw[a]);
      cv[a] += l->mass * (h->v[a] + wxr[a] + rdw[a]);
    }
    mass += l->mass;
  }
  for (int a = 0; a < 3; a++) {
    d->com[a] = c[a] / mass;
    d->com_vel[a] = cv[a] / mass;
  }
  d->mass = mass;
}

void qmb_fk(const qmb_model *m, const qmb_real root_pos[3], const qmb_real root_quat[4],
            const qmb_real *enc, qmb_real (*pos)[3], qmb_real (*quat)[4]) {
  qmb_la_copy(pos[0], root_pos, 3);
  qmb_la_copy(quat[0], root_quat, 4);
  for (int j = 0; j < m->njoint; j++) {
    const qmb_joint *jt = &m->joint[j];
    int p = jt->parent, c = jt->child;
    qmb_real qrel[4], anc[3], a[3], b[3];
    qmb_joint_rel(jt, enc, NULL, qrel, anc);
    qmb_quat_mul(quat[c], quat[p], qrel);
    qmb_quat_normalize(quat[c]);
    qmb_quat_rotate(a, quat[p], anc);
    qmb_quat_rotate(b, quat[c], jt->pos_child);
    for (int i = 0; i < 3; i++) pos[c][i] = pos[p][i] + a[i] - b[i];
  }
}

/* the arguments of the public kinematics: a checked model (every index in
 * range), a finite root pose, finite encoder angles */
static qmb_status kin_args(const qmb_model *m, const qmb_real root_pos[3],
                           const qmb_real root_quat[4], const qmb_real *enc, qmb_real q0[4]) {
  if (!m || !root_pos || !root_quat) return QMB_ERR_NULL;
  qmb_status st = qmb_model_check(m);
  if (st != QMB_OK) return st;
  qmb_la_copy(q0, root_quat, 4);
  if (!qmb_la_finite(root_pos, 3) || !qmb_quat_normalize(q0)) return QMB_ERR_STATE;
  if (enc && !qmb_la_finite(enc, m->nenc)) return QMB_ERR_STATE;
  return QMB_OK;
}

qmb_status qmb_forward_kinematics(const qmb_model *m, const qmb_real root_pos[3],
                                  const qmb_real root_quat[4], const qmb_real *enc,
                                  qmb_real (*pos)[3], qmb_real (*quat)[4]) {
  qmb_real q0[4];
  if (!pos || !quat) return QMB_ERR_NULL;
  qmb_status st = kin_args(m, root_pos, root_quat, enc, q0);
  if (st != QMB_OK) return st;
  qmb_fk(m, root_pos, q0, enc, pos, quat);
  return QMB_OK;
}

qmb_status qmb_kinematic_com(const qmb_model *m, const qmb_real root_pos[3],
                             const qmb_real root_quat[4], const qmb_real *enc, qmb_real com[3]) {
  qmb_real pos[QMB_MAX_BODIES][3], quat[QMB_MAX_BODIES][4], q0[4];
  if (!com) return QMB_ERR_NULL;
  qmb_status s = kin_args(m, root_pos, root_quat, enc, q0);
  if (s != QMB_OK) return s;
  qmb_fk(m, root_pos, q0, enc, pos, quat);
  qmb_real r[QMB_MAX_KIN][3];
  kin_local(m, enc, r);
  qmb_real c[3] = {0, 0, 0}, mass = 0, t[3];
  for (int i = 0; i < m->nbody; i++) {
    qmb_quat_rotate(t, quat[i], m->body[i].ipos);
    for (int a = 0; a < 3; a++) c[a] += m->body[i].mass * (pos[i][a] + t[a]);
    mass += m->body[i].mass;
  }
  for (int k = 0; k < m->nkin; k++) {
    int h = m->kin[k].body;
    /* host centre of mass + R_host r */
    qmb_real hc[3];
    qmb_quat_rotate(hc, quat[h], m->body[h].ipos);
    qmb_quat_rotate(t, quat[h], r[k]);
    for (int a = 0; a < 3; a++) c[a] += m->kin[k].mass * (pos[h][a] + hc[a] + t[a]);
    mass += m->kin[k].mass;
  }
  if (!(mass > 0)) return QMB_ERR_MODEL;
  for (int a = 0; a < 3; a++) com[a] = c[a] / mass;
  return QMB_OK;
}
