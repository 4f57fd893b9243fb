/* regress_csv.h - the estimate tables of the replay regression
 * (tests/regress/README.md), written the same way from an LCM estimate
 * (regress_dump.c) and from the library's data (regress_step.c). */
#ifndef REGRESS_CSV_H
#define REGRESS_CSV_H

#include <stdint.h>
#include <stdio.h>

#define REGRESS_MAX_CONTACTS 8

/* one filter's estimate of one step */
typedef struct regress_est_ {
  int64_t seq, utime;
  int nbody;
  const char *const *body_name; /* [nbody] */
  const double *const *pos;     /* [nbody][3]: centre of mass (m) */
  const double *const *quat;    /* [nbody][4]: w x y z */
  const double *vel, *angvel;   /* the root body's [3] */
  const double *var;            /* the root body's error-state variances [12] */
  double com[3], com_vel[3];
  int has_cov;
  int ncontact;
  int contact[REGRESS_MAX_CONTACTS];
  int status, faults, iter;
  double res[4]; /* res_pos_before, res_pos_after, res_vel_before, res_vel_after */
  double gyro_bias[3], acc_bias[3];
} regress_est;

/* the header lines of the every-N-th-step table and the every-step table */
void regress_csv_header(FILE *every, FILE *steps, const regress_est *e);
/* one row of each (the every-N-th-step table only when seq % n == 0);
 * returns 1 if a row went into `every` */
int regress_csv_row(FILE *every, FILE *steps, const regress_est *e, int n);

#endif /* REGRESS_CSV_H */
