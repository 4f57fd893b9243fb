#define _DEFAULT_SOURCE
#include "sim_test_util.h"

#include <check.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>

#include "../check_main.h"

#include <lcm/eventlog.h>

#include "qmb_meta_t.h"
#include "qmb_sensor_t.h"
#include "qmb_truth_t.h"

const char *st_sim_exe(int argc, char **argv, const char *prog) {
  if (argc < 2) {
    fprintf(stderr, "usage: %s QMB_SIM_EXE\n", prog);
    exit(2);
  }
  return argv[1];
}

int st_run_suite(const char *name, double timeout, const TTest *const *tests, int n) {
  Suite *s = suite_create(name);
  TCase *tc = tcase_create(name);
  tcase_set_timeout(tc, timeout);
  for (int i = 0; i < n; i++) tcase_add_test(tc, tests[i]);
  suite_add_tcase(s, tc);
  return check_run(s);
}

int st_run(const char *exe, const char *args) {
  char cmd[8192];
  snprintf(cmd, sizeof cmd, "%s --lcm-url memq:// --quiet %s", exe, args);
  int rc = system(cmd);
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

double st_summary(const char *file, const char *key) {
  FILE *f = fopen(file, "r");
  ck_assert_msg(f != NULL, "no summary %s", file);
  char buf[4096];
  ck_assert_ptr_nonnull(fgets(buf, sizeof buf, f));
  fclose(f);
  char pat[96];
  snprintf(pat, sizeof pat, " %s=", key);
  char *p = strstr(buf, pat);
  if (!p && !strncmp(buf, pat + 1, strlen(pat + 1))) p = buf - 1;
  ck_assert_msg(p != NULL, "no %s in summary %s", key, file);
  return atof(p + strlen(pat));
}

int st_list(const char *file, const char *key, double *v, int n) {
  FILE *f = fopen(file, "r");
  ck_assert_msg(f != NULL, "no file %s", file);
  static char line[65536];
  size_t kl = strlen(key);
  int got = -1;
  while (fgets(line, sizeof line, f)) {
    if (strncmp(line, key, kl) || line[kl] != '=') continue;
    got = 0;
    char *p = line + kl + 1, *end;
    while (got < n) {
      double x = strtod(p, &end);
      if (end == p) break;
      v[got++] = x;
      p = end;
      if (*p == ',') p++;
    }
    break;
  }
  fclose(f);
  ck_assert_msg(got >= 0, "no %s in %s", key, file);
  return got;
}

/* split a line at commas in place (at most max fields) */
static int split(char *line, char **field, int max) {
  int n = 0;
  char *p = line;
  for (;;) {
    if (n < max) field[n++] = p;
    char *c = strchr(p, ',');
    if (!c) break;
    *c = 0;
    p = c + 1;
  }
  char *nl = strchr(field[n - 1], '\n');
  if (nl) *nl = 0;
  return n;
}

st_csv *st_csv_read(const char *file) {
  FILE *f = fopen(file, "r");
  ck_assert_msg(f != NULL, "no CSV %s", file);
  st_csv *c = calloc(1, sizeof *c);
  static char line[1 << 16];
  char *field[512];
  int cap = 0;
  while (fgets(line, sizeof line, f)) {
    if (line[0] == '#' && c->ncol == 0) {
      c->comment = realloc(c->comment, sizeof(char *) * (size_t)(c->ncomment + 1));
      c->comment[c->ncomment++] = strdup(line);
      continue;
    }
    int n = split(line, field, 512);
    if (c->ncol == 0) {
      c->ncol = n;
      c->name = calloc((size_t)n, sizeof(char *));
      for (int i = 0; i < n; i++) c->name[i] = strdup(field[i]);
      continue;
    }
    ck_assert_int_eq(n, c->ncol);
    if (c->nrow == cap) {
      cap = cap ? 2 * cap : 1024;
      c->v = realloc(c->v, sizeof(double) * (size_t)cap * (size_t)c->ncol);
    }
    for (int i = 0; i < n; i++) {
      char *end;
      double x = strtod(field[i], &end);
      c->v[(size_t)c->nrow * c->ncol + i] = (end == field[i] || *end) ? (double)NAN : x;
    }
    c->nrow++;
  }
  fclose(f);
  return c;
}

void st_csv_free(st_csv *c) {
  for (int i = 0; i < c->ncol; i++) free(c->name[i]);
  for (int i = 0; i < c->ncomment; i++) free(c->comment[i]);
  free(c->name);
  free(c->comment);
  free(c->v);
  free(c);
}

int st_csv_col(const st_csv *c, const char *name) {
  for (int i = 0; i < c->ncol; i++)
    if (!strcmp(c->name[i], name)) return i;
  return -1;
}

double st_csv_get(const st_csv *c, int r, const char *name) {
  int i = st_csv_col(c, name);
  ck_assert_msg(i >= 0, "no column %s", name);
  return c->v[(size_t)r * c->ncol + i];
}

st_log *st_log_read(const char *file) {
  lcm_eventlog_t *log = lcm_eventlog_create(file, "r");
  ck_assert_msg(log != NULL, "cannot read %s", file);
  st_log *l = calloc(1, sizeof *l);
  int cs = 0, ct = 0;
  lcm_eventlog_event_t *ev;
  while ((ev = lcm_eventlog_read_next_event(log)) != NULL) {
    if (!strcmp(ev->channel, "QMB_SENSOR")) {
      qmb_sensor_t m;
      ck_assert_int_ge(qmb_sensor_t_decode(ev->data, 0, ev->datalen, &m), 0);
      ck_assert_int_eq(m.utime, ev->timestamp);
      if (l->nsensor == cs) l->s = realloc(l->s, sizeof *l->s * (size_t)(cs = cs ? 2 * cs : 1024));
      st_sample *s = &l->s[l->nsensor++];
      s->seq = m.seq;
      s->utime = m.utime;
      s->dt = m.dt;
      for (int i = 0; i < 3; i++) {
        s->acc[i] = m.acc[i];
        s->gyro[i] = m.gyro[i];
        s->gyro_valid[i] = m.gyro_valid[i];
      }
      ck_assert_int_le(m.nenc, 32);
      ck_assert_int_le(m.nfsr, 8);
      s->nenc = m.nenc;
      s->nfsr = m.nfsr;
      memcpy(s->enc, m.enc, sizeof(double) * (size_t)m.nenc);
      memcpy(s->fsr, m.fsr, sizeof(double) * (size_t)m.nfsr);
      qmb_sensor_t_decode_cleanup(&m);
    } else if (!strcmp(ev->channel, "QMB_TRUTH")) {
      qmb_truth_t m;
      ck_assert_int_ge(qmb_truth_t_decode(ev->data, 0, ev->datalen, &m), 0);
      if (l->ntruth == ct) l->t = realloc(l->t, sizeof *l->t * (size_t)(ct = ct ? 2 * ct : 1024));
      st_truth *t = &l->t[l->ntruth++];
      t->seq = m.seq;
      t->utime = m.utime;
      for (int i = 0; i < 3; i++) {
        t->frame_pos[i] = m.frame_pos[0][i];
        t->angvel[i] = m.angvel[0][i];
        t->com[i] = m.com[i];
        t->com_vel[i] = m.com_vel[i];
      }
      for (int i = 0; i < 4; i++) t->quat[i] = m.quat[0][i];
      ck_assert_int_eq(m.ncontact, 2);
      t->contact_force[0] = m.contact_force[0];
      t->contact_force[1] = m.contact_force[1];
      qmb_truth_t_decode_cleanup(&m);
    } else if (!strcmp(ev->channel, "QMB_META")) {
      qmb_meta_t m;
      ck_assert_int_ge(qmb_meta_t_decode(ev->data, 0, ev->datalen, &m), 0);
      snprintf(l->options, sizeof l->options, "%s", m.options);
      l->nenc = m.nenc < 32 ? m.nenc : 32;
      l->nfsr = m.nfsr < 8 ? m.nfsr : 8;
      for (int i = 0; i < l->nenc; i++) snprintf(l->enc_name[i], 32, "%s", m.enc_name[i]);
      for (int i = 0; i < l->nfsr; i++) snprintf(l->fsr_name[i], 32, "%s", m.fsr_name[i]);
      l->nmeta++;
      qmb_meta_t_decode_cleanup(&m);
    }
    lcm_eventlog_free_event(ev);
  }
  lcm_eventlog_destroy(log);
  return l;
}

void st_log_free(st_log *l) {
  free(l->s);
  free(l->t);
  free(l);
}
