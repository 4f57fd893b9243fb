/* ref_kin.h - the reference kinematics the qmb-gen tests check the
 * generated tables with (test code only). */
#ifndef QMB_GEN_REF_KIN_H
#define QMB_GEN_REF_KIN_H

#include "qmb/qmb.h"

/* r = R(q) v as q v q* */
void rq_rot(double r[3], const double q[4], const double v[3]);

/* every body's frame pose (pos, quat) and the whole-body centre of mass of
 * the table m at the root frame pose (p0, q0) and the encoder angles enc */
void ref_fk(const qmb_model *m, const double p0[3], const double q0[4], const double *enc,
            double (*pos)[3], double (*quat)[4], double com[3]);

#endif /* QMB_GEN_REF_KIN_H */
