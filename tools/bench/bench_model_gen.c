/* bench_model_gen.c - the benchmark's models from the generated tables
 * (tools/gen, from tools/models/nao.xml). A build for the default library
 * capacities has nao and baseline (BENCH_DEFAULT_MODELS), a build for the
 * full-body capacities has nao_full (BENCH_FULL_MODELS). */
#include <string.h>

#include "bench_walk.h"

#ifdef BENCH_DEFAULT_MODELS
#include "qmb_model_nao.h"
#include "qmb_model_nao_baseline.h"
#endif
#ifdef BENCH_FULL_MODELS
#include "qmb_model_nao_full.h"
#endif

const qmb_model *bench_model(const char *name) {
#ifdef BENCH_DEFAULT_MODELS
  if (!strcmp(name, "nao")) return &qmb_model_nao;
  if (!strcmp(name, "baseline")) return &qmb_model_nao_baseline;
#endif
#ifdef BENCH_FULL_MODELS
  if (!strcmp(name, "nao_full")) return &qmb_model_nao_full;
#endif
  (void)name;
  return NULL;
}

const char *bench_model_source(void) { return "generated"; }
