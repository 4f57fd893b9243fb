/* est_pose.c - parsing of --start-pose and the help text of it (est_pose.h). */
#include "est_pose.h"

#include <math.h>
#include <string.h>

#include "est_models.h"
#include "qmb_tool.h"

void est_parse_pose(const char *opt, const char *s, double pos[3], double quat[4]) {
  double v[7];
  int n = 0;
  const char *p = s;
  for (;;) {
    const char *e = strchr(p, ',');
    size_t len = e ? (size_t)(e - p) : strlen(p);
    char tok[64];
    if (n == 7 || len >= sizeof tok) n = 8; /* too many, or a field too long */
    if (n < 7) {
      memcpy(tok, p, len);
      tok[len] = 0;
      if (qt_parse_double(tok, -1e6, 1e6, &v[n]) != 0) n = 8;
    }
    if (n == 8) break;
    n++;
    if (!e) break;
    p = e + 1;
  }
  if (n != 7) qt_usage_error("%s wants X,Y,Z,QW,QX,QY,QZ (7 finite numbers): '%s'", opt, s);
  double qn = sqrt(v[3] * v[3] + v[4] * v[4] + v[5] * v[5] + v[6] * v[6]);
  if (!(qn > 0.9 && qn < 1.1))
    qt_usage_error("%s: (%g %g %g %g) is not a unit quaternion", opt, v[3], v[4], v[5], v[6]);
  for (int k = 0; k < 3; k++) pos[k] = v[k];
  for (int k = 0; k < 4; k++) quat[k] = v[3 + k] / qn;
}

void est_usage_model_pose(FILE *fp, const char *note) {
  fputs("  --model NAME         model set (default nao):\n", fp);
  est_model_list(fp, "                         ");
  fprintf(fp,
          "  --start-pose X,Y,Z,QW,QX,QY,QZ\n"
          "                       start from this torso frame pose (world, m; unit\n"
          "                       quaternion w x y z) and the first sample's encoders\n"
          "                       %s\n",
          note);
}
