/* est_models.c - the registry of model tables (see est_models.h). The node is
 * built with the full-body capacities (qmb_full), so every table below is
 * compiled with them (tools/hil/CMakeLists.txt). */
#include "est_models.h"

#include <stdlib.h>
#include <string.h>

#include "qmb_tool.h"

#include "qmb_model_nao.h"
#include "qmb_model_nao_baseline.h"
#include "qmb_model_nao_full.h"
#include "qmb_model_nao_v5.h"

#define TABLE(n)                                                             \
  {                                                                          \
#n, &qmb_model_##n, qmb_model_##n##_body_name, qmb_model_##n##_enc_name, \
        qmb_model_##n##_fsr_name                                             \
  }

static const est_model_set g_sets[] = {
    {"nao", "NAO, torso + legs (7 bodies; the default)", TABLE(nao), TABLE(nao_baseline)},
    {"nao_full", "NAO, torso, head, arms, legs (12 bodies)", TABLE(nao_full), TABLE(nao_baseline)},
    {"nao_v5", "NAO V5/V6 (3-axis gyro), torso + legs (7 bodies)", TABLE(nao_v5),
     TABLE(nao_baseline)},
};

const est_model_set *est_model_find(const char *name) {
  for (size_t i = 0; i < sizeof g_sets / sizeof g_sets[0]; i++)
    if (strcmp(g_sets[i].name, name) == 0) return &g_sets[i];
  return NULL;
}

const est_model_set *est_model_default(void) { return &g_sets[0]; }

void est_model_list(FILE *fp, const char *indent) {
  for (size_t i = 0; i < sizeof g_sets / sizeof g_sets[0]; i++)
    fprintf(fp, "%s%-10s %s (tables %s, %s)\n", indent, g_sets[i].name, g_sets[i].about,
            g_sets[i].qmb.name, g_sets[i].ukf.name);
}

const est_model_set *est_model_require(const char *name) {
  const est_model_set *s = est_model_find(name);
  if (s) return s;
  fprintf(stderr, "%s: --model %s: no such model set; the build provides:\n", qt_prog(), name);
  est_model_list(stderr, "  ");
  exit(2);
}
