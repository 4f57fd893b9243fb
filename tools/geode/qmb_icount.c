/* qmb_icount.c - a QEMU TCG plugin that counts every executed guest
 * instruction by address, split into steps by two marker functions.
 *
 *   qemu-i386 -cpu pentium2 \
 *     -plugin ./libqmb_icount.so,map=MAP,begin=0xADDR,end=0xADDR,out=FILE \
 *     ./workload args...
 *
 * MAP (written by geode_estimate.py from objdump -d of the static workload):
 *     class <index> <cost> <name>     one line per instruction class
 *     <hexaddr> <class index>         one line per instruction
 * Instructions not in the map go to an extra class "unknown" (cost 1).
 *
 * Counting is always on (one inline 64-bit add per executed instruction);
 * executing the first instruction of the begin marker zeroes the counters,
 * executing the end marker closes a step: the plugin writes one line
 *     step <k> insn <n> cycles <c> <class>:<count> ...
 * and keeps the per-address counts summed over all steps and those of the
 * costliest step. At exit it writes
 *     addr <hex> <class> <total over steps> <in the worst step>
 * for every executed address.
 *
 * Regions (optional, repeatable): region=NAME@ENTRY@RET1@RET2... opens region
 * NAME when the instruction at ENTRY executes (a function's first
 * instruction) and closes it when one of the return sites RET (the
 * instruction after each call to it) executes; regions nest, and closing one
 * closes those opened inside it. Each step line then carries
 *     R<index>:<cycles>:<instructions>:<calls>
 * for every region entered in the step: inclusive figures, from running
 * totals of cycles and instructions (two more inline adds per instruction).
 *
 * Cache lines (optional, lines=1): each step line then also carries
 *     LI:<n> LD:<n>
 * the number of distinct 32-byte lines of code (instruction bytes executed)
 * and of data (every load and store, from a memory callback on each guest
 * instruction) the step touched. The per-step line sets are kept in one
 * hash set with a step stamp, so nothing is cleared between steps.
 *
 * Branch prediction (optional, bpred=1): each step line also carries
 *     BM:<n>
 * the conditional branches a bimodal predictor would have mispredicted: one
 * 2-bit saturating counter per branch address (no size limit, no aliasing,
 * kept across steps, starting at "weakly not taken"). The outcome of a
 * conditional branch, which always ends a QEMU translation block, is read
 * from the start address of the next block executed.
 * Deterministic: the guest runs single-threaded
 * and the counts do not depend on how QEMU chains or retranslates blocks
 * (every translation of one address shares one counter).
 *
 * The declarations below are the subset of QEMU's public plugin API
 * (include/qemu/qemu-plugin.h, QEMU_PLUGIN_VERSION 1, QEMU 7.2) this plugin
 * uses; Debian ships no development header for it.
 */
#define _POSIX_C_SOURCE 200809L
#include <inttypes.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- QEMU plugin API (version 1) ----------------------------------------- */
#define QEMU_PLUGIN_EXPORT __attribute__((visibility("default")))
typedef uint64_t qemu_plugin_id_t;
struct qemu_info_t; /* only passed through */
struct qemu_plugin_tb;
struct qemu_plugin_insn;
enum qemu_plugin_cb_flags { QEMU_PLUGIN_CB_NO_REGS, QEMU_PLUGIN_CB_R_REGS, QEMU_PLUGIN_CB_RW_REGS };
enum qemu_plugin_op { QEMU_PLUGIN_INLINE_ADD_U64 };
typedef void (*qemu_plugin_udata_cb_t)(qemu_plugin_id_t id, void *userdata);
typedef void (*qemu_plugin_vcpu_udata_cb_t)(unsigned int vcpu_index, void *userdata);
typedef void (*qemu_plugin_vcpu_tb_trans_cb_t)(qemu_plugin_id_t id, struct qemu_plugin_tb *tb);
typedef uint32_t qemu_plugin_meminfo_t;
enum qemu_plugin_mem_rw { QEMU_PLUGIN_MEM_R = 1, QEMU_PLUGIN_MEM_W, QEMU_PLUGIN_MEM_RW };
typedef void (*qemu_plugin_vcpu_mem_cb_t)(unsigned int vcpu_index, qemu_plugin_meminfo_t info,
                                          uint64_t vaddr, void *userdata);

QEMU_PLUGIN_EXPORT extern int qemu_plugin_version;
QEMU_PLUGIN_EXPORT int qemu_plugin_install(qemu_plugin_id_t id, const struct qemu_info_t *info,
                                           int argc, char **argv);
void qemu_plugin_register_vcpu_tb_trans_cb(qemu_plugin_id_t id, qemu_plugin_vcpu_tb_trans_cb_t cb);
void qemu_plugin_register_vcpu_insn_exec_cb(struct qemu_plugin_insn *insn,
                                            qemu_plugin_vcpu_udata_cb_t cb,
                                            enum qemu_plugin_cb_flags flags, void *userdata);
void qemu_plugin_register_vcpu_insn_exec_inline(struct qemu_plugin_insn *insn,
                                                enum qemu_plugin_op op, void *ptr, uint64_t imm);
size_t qemu_plugin_tb_n_insns(const struct qemu_plugin_tb *tb);
struct qemu_plugin_insn *qemu_plugin_tb_get_insn(const struct qemu_plugin_tb *tb, size_t idx);
uint64_t qemu_plugin_insn_vaddr(const struct qemu_plugin_insn *insn);
size_t qemu_plugin_insn_size(const struct qemu_plugin_insn *insn);
uint64_t qemu_plugin_tb_vaddr(const struct qemu_plugin_tb *tb);
void qemu_plugin_register_vcpu_tb_exec_cb(struct qemu_plugin_tb *tb, qemu_plugin_vcpu_udata_cb_t cb,
                                          enum qemu_plugin_cb_flags flags, void *userdata);
void qemu_plugin_register_vcpu_mem_cb(struct qemu_plugin_insn *insn, qemu_plugin_vcpu_mem_cb_t cb,
                                      enum qemu_plugin_cb_flags flags, enum qemu_plugin_mem_rw rw,
                                      void *userdata);
unsigned int qemu_plugin_mem_size_shift(qemu_plugin_meminfo_t info);
void qemu_plugin_register_atexit_cb(qemu_plugin_id_t id, qemu_plugin_udata_cb_t cb, void *userdata);
void qemu_plugin_outs(const char *string);
/* -------------------------------------------------------------------------- */

QEMU_PLUGIN_EXPORT int qemu_plugin_version = 1;

typedef struct slot_ {
  uint64_t addr;
  uint64_t count; /* since the last begin marker (inline counter) */
  uint64_t total; /* summed over closed steps */
  uint64_t worst; /* in the costliest step */
  int cls;
  int size; /* bytes of the instruction */
  int ctr;  /* bpred: 2-bit counter of a conditional branch (>= 2: taken) */
} slot;

#define CHUNK 4096
typedef struct chunk_ {
  slot s[CHUNK];
  struct chunk_ *next;
  int n;
} chunk;

static chunk *chunks; /* newest first; slots never move (inline pointers) */
static slot **table;  /* open addressing on addr */
static size_t table_cap, nslot;

typedef struct mapent_ {
  uint64_t addr;
  int cls;
} mapent;
static mapent *map;
static size_t nmap;

static int nclass;         /* last index = unknown */
static uint64_t *cls_cost; /* cycles per instruction of each class */
static char **cls_name;
static uint64_t *cls_count; /* scratch for one step */
static uint64_t begin_addr, end_addr;
static int have_begin, have_end;
static FILE *out;
static long nstep;
static uint64_t worst_cycles;
static long worst_step = -1;
static int in_step;

/* running totals (inline adds) for the regions */
static uint64_t g_cycles, g_insn;
#define MAX_REGIONS 32
#define MAX_RETS 64
typedef struct region_ {
  char name[64];
  uint64_t entry;
  uint64_t ret[MAX_RETS];
  int nret;
  uint64_t cyc, insn, calls; /* this step */
} region;
static region regions[MAX_REGIONS];
static int nregion;
static struct {
  int r;
  uint64_t cyc0, insn0;
} rstack[MAX_REGIONS * 4];
static int rdepth;

/* cache lines touched per step (lines=1) */
#define LINE_SHIFT 5 /* 32-byte lines (Geode LX L1 and L2) */
#define ILINE_TAG (1ull << 63)
static int want_lines;
static uint64_t step_stamp = 1; /* the step whose lines are being collected */
static uint64_t nline_i, nline_d;
typedef struct {
  uint64_t key; /* line number, ILINE_TAG for code; 0 = empty */
  uint64_t stamp;
} lineent;
static lineent *lines;
static size_t lines_cap, lines_used;

/* branch prediction (bpred=1) */
static int want_bpred;
static int *cls_cond;       /* class is a conditional branch */
static slot *bp_pending;    /* the conditional branch that ended the last block */
static uint64_t bp_mispred; /* this step */
typedef struct {
  uint64_t start;
  slot *cond; /* the block's last instruction if a conditional branch, else NULL */
} tbinfo;

static void die(const char *msg) {
  char buf[512];
  snprintf(buf, sizeof buf, "qmb_icount: %s\n", msg);
  qemu_plugin_outs(buf);
  exit(2);
}

static size_t hash(uint64_t a) { return (size_t)((a * 0x9E3779B97F4A7C15ull) >> 20); }

static void table_grow(void) {
  size_t cap = table_cap ? table_cap * 2 : 65536;
  slot **t = calloc(cap, sizeof *t);
  if (!t) die("out of memory");
  for (size_t i = 0; i < table_cap; i++) {
    slot *s = table[i];
    if (!s) continue;
    size_t h = hash(s->addr) & (cap - 1);
    while (t[h]) h = (h + 1) & (cap - 1);
    t[h] = s;
  }
  free(table);
  table = t;
  table_cap = cap;
}

static void lines_grow(void);

/* count line key once per step */
static void line_touch(uint64_t key) {
  if (2 * (lines_used + 1) > lines_cap) lines_grow();
  size_t h = hash(key) & (lines_cap - 1);
  while (lines[h].key && lines[h].key != key) h = (h + 1) & (lines_cap - 1);
  if (!lines[h].key) {
    lines[h].key = key;
    lines_used++;
  } else if (lines[h].stamp == step_stamp) {
    return;
  }
  lines[h].stamp = step_stamp;
  if (key & ILINE_TAG)
    nline_i++;
  else
    nline_d++;
}

static void lines_grow(void) {
  size_t cap = lines_cap ? lines_cap * 2 : 1u << 16;
  lineent *t = calloc(cap, sizeof *t);
  if (!t) die("out of memory");
  for (size_t i = 0; i < lines_cap; i++) {
    if (!lines[i].key) continue;
    size_t h = hash(lines[i].key) & (cap - 1);
    while (t[h].key) h = (h + 1) & (cap - 1);
    t[h] = lines[i];
  }
  free(lines);
  lines = t;
  lines_cap = cap;
}

static void on_mem(unsigned int vcpu, qemu_plugin_meminfo_t info, uint64_t vaddr, void *ud) {
  (void)vcpu;
  (void)ud;
  if (!in_step) return;
  uint64_t last = vaddr + (1u << qemu_plugin_mem_size_shift(info)) - 1;
  /* +1: line 0 would read as an empty entry */
  for (uint64_t l = vaddr >> LINE_SHIFT; l <= last >> LINE_SHIFT; l++) line_touch(l + 1);
}

static void on_tb(unsigned int vcpu, void *ud) {
  (void)vcpu;
  const tbinfo *t = ud;
  slot *b = bp_pending;
  if (b) {
    int taken = t->start != b->addr + (uint64_t)b->size;
    if (in_step && taken != (b->ctr >= 2)) bp_mispred++;
    if (taken && b->ctr < 3) b->ctr++;
    if (!taken && b->ctr > 0) b->ctr--;
  }
  bp_pending = t->cond;
}

/* j<cc> (not jmp), jcxz/jecxz, loop<cc> */
static int cond_branch_name(const char *n) {
  if (n[0] == 'j') return strncmp(n, "jmp", 3) != 0;
  return !strncmp(n, "loop", 4);
}

static int map_lookup(uint64_t addr) {
  size_t lo = 0, hi = nmap;
  while (lo < hi) {
    size_t mid = lo + (hi - lo) / 2;
    if (map[mid].addr < addr)
      lo = mid + 1;
    else
      hi = mid;
  }
  if (lo < nmap && map[lo].addr == addr) return map[lo].cls;
  return nclass - 1;
}

static slot *get_slot(uint64_t addr) {
  if (2 * (nslot + 1) > table_cap) table_grow();
  size_t h = hash(addr) & (table_cap - 1);
  while (table[h]) {
    if (table[h]->addr == addr) return table[h];
    h = (h + 1) & (table_cap - 1);
  }
  if (!chunks || chunks->n == CHUNK) {
    chunk *c = calloc(1, sizeof *c);
    if (!c) die("out of memory");
    c->next = chunks;
    chunks = c;
  }
  slot *s = &chunks->s[chunks->n++];
  s->addr = addr;
  s->cls = map_lookup(addr);
  s->ctr = 1; /* a branch starts "weakly not taken" */
  table[h] = s;
  nslot++;
  return s;
}

static void on_begin(unsigned int vcpu, void *ud) {
  (void)vcpu;
  (void)ud;
  for (chunk *c = chunks; c; c = c->next)
    for (int i = 0; i < c->n; i++) c->s[i].count = 0;
  for (int r = 0; r < nregion; r++) regions[r].cyc = regions[r].insn = regions[r].calls = 0;
  rdepth = 0;
  step_stamp++;
  nline_i = nline_d = 0;
  bp_mispred = 0;
  in_step = 1;
}

static void on_enter(unsigned int vcpu, void *ud) {
  (void)vcpu;
  int r = (int)(intptr_t)ud;
  if (!in_step || rdepth >= (int)(sizeof rstack / sizeof rstack[0])) return;
  rstack[rdepth].r = r;
  rstack[rdepth].cyc0 = g_cycles;
  rstack[rdepth].insn0 = g_insn;
  rdepth++;
  regions[r].calls++;
}

static void on_leave(unsigned int vcpu, void *ud) {
  (void)vcpu;
  int r = (int)(intptr_t)ud, k;
  if (!in_step) return;
  for (k = rdepth - 1; k >= 0 && rstack[k].r != r; k--) {
  }
  if (k < 0) return; /* not open: the return site ran for another reason */
  while (rdepth > k) {
    rdepth--;
    region *g = &regions[rstack[rdepth].r];
    g->cyc += g_cycles - rstack[rdepth].cyc0;
    g->insn += g_insn - rstack[rdepth].insn0;
  }
}

static void on_end(unsigned int vcpu, void *ud) {
  (void)vcpu;
  (void)ud;
  if (!in_step) return;
  in_step = 0;
  memset(cls_count, 0, (size_t)nclass * sizeof *cls_count);
  uint64_t insn = 0, cycles = 0;
  for (chunk *c = chunks; c; c = c->next)
    for (int i = 0; i < c->n; i++) {
      slot *s = &c->s[i];
      if (!s->count) continue;
      cls_count[s->cls] += s->count;
      s->total += s->count;
      insn += s->count;
      if (want_lines) {
        uint64_t last = s->addr + (uint64_t)(s->size > 0 ? s->size : 1) - 1;
        for (uint64_t l = s->addr >> LINE_SHIFT; l <= last >> LINE_SHIFT; l++)
          line_touch((l + 1) | ILINE_TAG);
      }
    }
  for (int k = 0; k < nclass; k++) cycles += cls_count[k] * cls_cost[k];
  fprintf(out, "step %ld insn %" PRIu64 " cycles %" PRIu64, nstep, insn, cycles);
  for (int k = 0; k < nclass; k++)
    if (cls_count[k]) fprintf(out, " %d:%" PRIu64, k, cls_count[k]);
  for (int r = 0; r < nregion; r++)
    if (regions[r].calls)
      fprintf(out, " R%d:%" PRIu64 ":%" PRIu64 ":%" PRIu64, r, regions[r].cyc, regions[r].insn,
              regions[r].calls);
  if (want_lines) fprintf(out, " LI:%" PRIu64 " LD:%" PRIu64, nline_i, nline_d);
  if (want_bpred) fprintf(out, " BM:%" PRIu64, bp_mispred);
  fputc('\n', out);
  if (worst_step < 0 || cycles > worst_cycles) {
    worst_cycles = cycles;
    worst_step = nstep;
    for (chunk *c = chunks; c; c = c->next)
      for (int i = 0; i < c->n; i++) c->s[i].worst = c->s[i].count;
  }
  nstep++;
}

static void on_trans(qemu_plugin_id_t id, struct qemu_plugin_tb *tb) {
  (void)id;
  size_t n = qemu_plugin_tb_n_insns(tb);
  if (want_bpred && n > 0) {
    tbinfo *t = calloc(1, sizeof *t); /* one per translation, kept */
    if (!t) die("out of memory");
    t->start = qemu_plugin_tb_vaddr(tb);
    struct qemu_plugin_insn *last = qemu_plugin_tb_get_insn(tb, n - 1);
    slot *ls = get_slot(qemu_plugin_insn_vaddr(last));
    ls->size = (int)qemu_plugin_insn_size(last);
    if (cls_cond[ls->cls]) t->cond = ls;
    qemu_plugin_register_vcpu_tb_exec_cb(tb, on_tb, QEMU_PLUGIN_CB_NO_REGS, t);
  }
  for (size_t i = 0; i < n; i++) {
    struct qemu_plugin_insn *insn = qemu_plugin_tb_get_insn(tb, i);
    uint64_t a = qemu_plugin_insn_vaddr(insn);
    slot *s = get_slot(a);
    s->size = (int)qemu_plugin_insn_size(insn);
    qemu_plugin_register_vcpu_insn_exec_inline(insn, QEMU_PLUGIN_INLINE_ADD_U64, &s->count, 1);
    if (want_lines)
      qemu_plugin_register_vcpu_mem_cb(insn, on_mem, QEMU_PLUGIN_CB_NO_REGS, QEMU_PLUGIN_MEM_RW,
                                       NULL);
    if (nregion) {
      qemu_plugin_register_vcpu_insn_exec_inline(insn, QEMU_PLUGIN_INLINE_ADD_U64, &g_cycles,
                                                 cls_cost[s->cls]);
      qemu_plugin_register_vcpu_insn_exec_inline(insn, QEMU_PLUGIN_INLINE_ADD_U64, &g_insn, 1);
      for (int r = 0; r < nregion; r++) {
        if (a == regions[r].entry)
          qemu_plugin_register_vcpu_insn_exec_cb(insn, on_enter, QEMU_PLUGIN_CB_NO_REGS,
                                                 (void *)(intptr_t)r);
        for (int k = 0; k < regions[r].nret; k++)
          if (a == regions[r].ret[k])
            qemu_plugin_register_vcpu_insn_exec_cb(insn, on_leave, QEMU_PLUGIN_CB_NO_REGS,
                                                   (void *)(intptr_t)r);
      }
    }
    if (have_begin && a == begin_addr)
      qemu_plugin_register_vcpu_insn_exec_cb(insn, on_begin, QEMU_PLUGIN_CB_NO_REGS, NULL);
    if (have_end && a == end_addr)
      qemu_plugin_register_vcpu_insn_exec_cb(insn, on_end, QEMU_PLUGIN_CB_NO_REGS, NULL);
  }
}

static void on_exit_cb(qemu_plugin_id_t id, void *ud) {
  (void)id;
  (void)ud;
  fprintf(out, "steps %ld worst_step %ld\n", nstep, worst_step);
  for (int k = 0; k < nclass; k++)
    fprintf(out, "class %d %" PRIu64 " %s\n", k, cls_cost[k], cls_name[k]);
  for (int r = 0; r < nregion; r++) fprintf(out, "region %d %s\n", r, regions[r].name);
  for (chunk *c = chunks; c; c = c->next)
    for (int i = 0; i < c->n; i++) {
      slot *s = &c->s[i];
      if (s->total)
        fprintf(out, "addr %" PRIx64 " %d %" PRIu64 " %" PRIu64 "\n", s->addr, s->cls, s->total,
                s->worst);
    }
  fprintf(out, "end\n");
  fclose(out);
  out = NULL;
}

static int cmp_map(const void *a, const void *b) {
  const mapent *x = a, *y = b;
  return x->addr < y->addr ? -1 : x->addr > y->addr;
}

static void load_map(const char *path) {
  FILE *f = fopen(path, "r");
  if (!f) die("cannot open the map file");
  char line[512];
  size_t cap = 0;
  int ncls_file = 0, cap_cls = 0;
  while (fgets(line, sizeof line, f)) {
    if (!strncmp(line, "class ", 6)) {
      int idx;
      unsigned long long cost;
      char name[256];
      if (sscanf(line + 6, "%d %llu %255s", &idx, &cost, name) != 3 || idx != ncls_file)
        die("bad class line in the map");
      if (ncls_file + 2 > cap_cls) {
        cap_cls = cap_cls ? 2 * cap_cls : 64;
        cls_cost = realloc(cls_cost, (size_t)cap_cls * sizeof *cls_cost);
        cls_name = realloc(cls_name, (size_t)cap_cls * sizeof *cls_name);
        if (!cls_cost || !cls_name) die("out of memory");
      }
      cls_cost[ncls_file] = cost;
      cls_name[ncls_file] = strdup(name);
      ncls_file++;
      continue;
    }
    unsigned long long a;
    int c;
    if (sscanf(line, "%llx %d", &a, &c) != 2) continue;
    if (c < 0 || c >= ncls_file) die("map entry with an undeclared class");
    if (nmap == cap) {
      cap = cap ? 2 * cap : 65536;
      map = realloc(map, cap * sizeof *map);
      if (!map) die("out of memory");
    }
    map[nmap].addr = a;
    map[nmap].cls = c;
    nmap++;
  }
  fclose(f);
  if (ncls_file + 1 > cap_cls) {
    cls_cost = realloc(cls_cost, (size_t)(ncls_file + 1) * sizeof *cls_cost);
    cls_name = realloc(cls_name, (size_t)(ncls_file + 1) * sizeof *cls_name);
    if (!cls_cost || !cls_name) die("out of memory");
  }
  cls_cost[ncls_file] = 1;
  cls_name[ncls_file] = strdup("unknown");
  nclass = ncls_file + 1;
  qsort(map, nmap, sizeof *map, cmp_map);
}

QEMU_PLUGIN_EXPORT int qemu_plugin_install(qemu_plugin_id_t id, const struct qemu_info_t *info,
                                           int argc, char **argv) {
  (void)info;
  const char *map_path = NULL, *out_path = NULL;
  for (int i = 0; i < argc; i++) {
    const char *a = argv[i];
    if (!strncmp(a, "map=", 4))
      map_path = a + 4;
    else if (!strncmp(a, "out=", 4))
      out_path = a + 4;
    else if (!strncmp(a, "begin=", 6)) {
      begin_addr = strtoull(a + 6, NULL, 0);
      have_begin = 1;
    } else if (!strncmp(a, "end=", 4)) {
      end_addr = strtoull(a + 4, NULL, 0);
      have_end = 1;
    } else if (!strcmp(a, "lines=1")) {
      want_lines = 1;
    } else if (!strcmp(a, "lines=0")) {
      want_lines = 0;
    } else if (!strcmp(a, "bpred=1")) {
      want_bpred = 1;
    } else if (!strcmp(a, "bpred=0")) {
      want_bpred = 0;
    } else if (!strncmp(a, "region=", 7)) {
      if (nregion == MAX_REGIONS) die("too many regions");
      region *g = &regions[nregion];
      const char *p = a + 7, *at = strchr(p, '@');
      if (!at || at == p || (size_t)(at - p) >= sizeof g->name) die("bad region=NAME@ENTRY@RET...");
      memcpy(g->name, p, (size_t)(at - p));
      g->name[at - p] = 0;
      p = at + 1;
      char *end;
      g->entry = strtoull(p, &end, 16);
      while (*end == '@' && g->nret < MAX_RETS) {
        g->ret[g->nret++] = strtoull(end + 1, &end, 16);
      }
      if (*end) die("bad region=NAME@ENTRY@RET...");
      nregion++;
    } else {
      die("unknown argument (map=, out=, begin=, end=, region=, lines=, bpred=)");
    }
  }
  if (!out_path || !have_begin || !have_end) die("need out=FILE begin=ADDR end=ADDR");
  if (map_path) {
    load_map(map_path);
  } else {
    nclass = 1;
    cls_cost = calloc(1, sizeof *cls_cost);
    cls_name = calloc(1, sizeof *cls_name);
    if (!cls_cost || !cls_name) die("out of memory");
    cls_cost[0] = 1;
    cls_name[0] = strdup("unknown");
  }
  cls_count = calloc((size_t)nclass, sizeof *cls_count);
  cls_cond = calloc((size_t)nclass, sizeof *cls_cond);
  if (!cls_cond) die("out of memory");
  for (int k = 0; k < nclass; k++) cls_cond[k] = cond_branch_name(cls_name[k]);
  out = fopen(out_path, "w");
  if (!cls_count || !out) die("cannot open the output file");
  qemu_plugin_register_vcpu_tb_trans_cb(id, on_trans);
  qemu_plugin_register_atexit_cb(id, on_exit_cb, NULL);
  return 0;
}
