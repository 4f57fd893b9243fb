/* ref_kin.c - the reference kinematics of a qmb_model, straight from
 * qmb_model.h (ref_kin.h): the library's own code is not used, the
 * quaternion product is the host tools' (qt_quat_mul). */
#include "ref_kin.h"

#include <math.h>
#include <string.h>

#include "qmb_tool.h"

void rq_rot(double r[3], const double q[4], const double v[3]) {
  /* v' = q v q* */
  double p[4] = {0, v[0], v[1], v[2]}, qc[4] = {q[0], -q[1], -q[2], -q[3]}, t[4];
  qt_quat_mul(t, q, p);
  qt_quat_mul(t, t, qc);
  r[0] = t[1];
  r[1] = t[2];
  r[2] = t[3];
}

static void rq_of_real(double r[4], const qmb_real q[4]) {
  int i;
  for (i = 0; i < 4; i++) r[i] = (double)q[i];
}

static double hinge_angle(const qmb_hinge *h, const double *enc) {
  double s = h->scale == 0 ? 1.0 : (double)h->scale;
  if (h->encoder < 0) return 0.0;
  return s * (enc[h->encoder] + (double)h->offset);
}

/* q = q * H(axis, angle) */
static void rq_hinge(double q[4], const qmb_hinge *h, const double *enc) {
  double n =
      sqrt((double)(h->axis[0] * h->axis[0] + h->axis[1] * h->axis[1] + h->axis[2] * h->axis[2]));
  double a, s, hq[4];
  if (n == 0) return;
  a = hinge_angle(h, enc);
  s = sin(0.5 * a) / n;
  hq[0] = cos(0.5 * a);
  hq[1] = s * (double)h->axis[0];
  hq[2] = s * (double)h->axis[1];
  hq[3] = s * (double)h->axis[2];
  qt_quat_mul(q, q, hq);
}

void ref_fk(const qmb_model *m, const double p0[3], const double q0[4], const double *enc,
            double (*pos)[3], double (*quat)[4], double com[3]) {
  static double kp[QMB_MAX_KIN][3], kq[QMB_MAX_KIN][4];
  int done[QMB_MAX_BODIES] = {0};
  int i, k, pass;
  double mass = 0;
  memcpy(pos[0], p0, 3 * sizeof(double));
  memcpy(quat[0], q0, 4 * sizeof(double));
  done[0] = 1;
  /* joints in any order: repeat until every child is placed */
  for (pass = 0; pass < m->nbody; pass++) {
    for (i = 0; i < m->njoint; i++) {
      const qmb_joint *J = &m->joint[i];
      double q[4], qp[4], qc[4], t[3], u[3];
      int a = J->parent, b = J->child, h;
      if (!done[a] || done[b]) continue;
      rq_of_real(qp, J->quat_parent);
      rq_of_real(qc, J->quat_child);
      qc[1] = -qc[1];
      qc[2] = -qc[2];
      qc[3] = -qc[3];
      qt_quat_mul(q, quat[a], qp);
      for (k = 0; k < 3; k++) u[k] = (double)J->pos_parent[k];
      rq_rot(t, quat[a], u);
      for (k = 0; k < 3; k++) pos[b][k] = pos[a][k] + t[k];
      /* hinge h's origin: hinge.pos from the previous one, in the frame
       * before hinge h turns */
      for (h = 0; h < J->nhinge; h++) {
        for (k = 0; k < 3; k++) u[k] = (double)J->hinge[h].pos[k];
        rq_rot(t, q, u);
        for (k = 0; k < 3; k++) pos[b][k] += t[k];
        rq_hinge(q, &J->hinge[h], enc);
      }
      qt_quat_mul(quat[b], q, qc);
      for (k = 0; k < 3; k++) u[k] = (double)J->pos_child[k];
      rq_rot(t, quat[b], u);
      for (k = 0; k < 3; k++) pos[b][k] -= t[k];
      done[b] = 1;
    }
  }
  for (k = 0; k < 3; k++) com[k] = 0;
  for (i = 0; i < m->nbody; i++) {
    double t[3], u[3];
    for (k = 0; k < 3; k++) u[k] = (double)m->body[i].ipos[k];
    rq_rot(t, quat[i], u);
    for (k = 0; k < 3; k++) com[k] += (double)m->body[i].mass * (pos[i][k] + t[k]);
    mass += (double)m->body[i].mass;
  }
  for (i = 0; i < m->nkin; i++) {
    const qmb_kin *K = &m->kin[i];
    const double *pp = K->parent < 0 ? pos[K->body] : kp[K->parent];
    const double *pq = K->parent < 0 ? quat[K->body] : kq[K->parent];
    double t[3], u[3], q[4];
    for (k = 0; k < 3; k++) u[k] = (double)K->pos[k];
    rq_rot(t, pq, u);
    for (k = 0; k < 3; k++) kp[i][k] = pp[k] + t[k];
    rq_of_real(q, K->quat);
    qt_quat_mul(kq[i], pq, q);
    rq_hinge(kq[i], &K->hinge, enc);
    for (k = 0; k < 3; k++) u[k] = (double)K->ipos[k];
    rq_rot(t, kq[i], u);
    for (k = 0; k < 3; k++) com[k] += (double)K->mass * (kp[i][k] + t[k]);
    mass += (double)K->mass;
  }
  for (k = 0; k < 3; k++) com[k] /= mass;
}
