/* regress_csv.c - the estimate tables of the replay regression (regress_csv.h) */
#include "regress_csv.h"

void regress_csv_header(FILE *every, FILE *steps, const regress_est *e) {
  static const char ax[] = "xyz", qa[] = "wxyz";
  static const char *const var[4] = {"dp", "dth", "dv", "dw"};
  fputs("seq,utime", every);
  for (int b = 0; b < e->nbody; b++) {
    const char *nm = e->body_name[b];
    for (int k = 0; k < 3; k++) fprintf(every, ",%s.pos_%c", nm, ax[k]);
    for (int k = 0; k < 4; k++) fprintf(every, ",%s.quat_%c", nm, qa[k]);
    if (b == 0) {
      for (int k = 0; k < 3; k++) fprintf(every, ",%s.vel_%c", nm, ax[k]);
      for (int k = 0; k < 3; k++) fprintf(every, ",%s.angvel_%c", nm, ax[k]);
      for (int g = 0; g < 4; g++)
        for (int k = 0; k < 3; k++) fprintf(every, ",%s.var_%s_%c", nm, var[g], ax[k]);
    }
  }
  fputs(",com_x,com_y,com_z,com_vel_x,com_vel_y,com_vel_z,has_cov", every);
  for (int c = 0; c < e->ncontact; c++) fprintf(every, ",contact_%d", c);
  fputs(",status,faults,iter,res_pos_before,res_pos_after,res_vel_before,res_vel_after", every);
  fputs(",gyro_bias_x,gyro_bias_y,gyro_bias_z,acc_bias_x,acc_bias_y,acc_bias_z\n", every);
  fputs("seq", steps);
  for (int c = 0; c < e->ncontact; c++) fprintf(steps, ",contact_%d", c);
  fputs(",status,faults,iter\n", steps);
}

static void put(FILE *fp, const double *v, int n) {
  for (int k = 0; k < n; k++) fprintf(fp, ",%.17g", v[k]);
}

int regress_csv_row(FILE *every, FILE *steps, const regress_est *e, int n) {
  int wrote = 0;
  if (e->seq % n == 0) {
    fprintf(every, "%lld,%lld", (long long)e->seq, (long long)e->utime);
    for (int b = 0; b < e->nbody; b++) {
      put(every, e->pos[b], 3);
      put(every, e->quat[b], 4);
      if (b == 0) {
        put(every, e->vel, 3);
        put(every, e->angvel, 3);
        put(every, e->var, 12);
      }
    }
    put(every, e->com, 3);
    put(every, e->com_vel, 3);
    fprintf(every, ",%d", e->has_cov);
    for (int c = 0; c < e->ncontact; c++) fprintf(every, ",%d", e->contact[c]);
    fprintf(every, ",%d,%d,%d", e->status, e->faults, e->iter);
    put(every, e->res, 4);
    put(every, e->gyro_bias, 3);
    put(every, e->acc_bias, 3);
    fputc('\n', every);
    wrote = 1;
  }
  fprintf(steps, "%lld", (long long)e->seq);
  for (int c = 0; c < e->ncontact; c++) fprintf(steps, ",%d", e->contact[c]);
  fprintf(steps, ",%d,%d,%d\n", e->status, e->faults, e->iter);
  return wrote;
}
