#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "qmb_estimate_t.h"
#include "qmb_lcm_check.h"
#include "qmb_meta_t.h"
#include "qmb_sensor_dump.h"
#include "qmb_tool.h"
#include "sim_run.h"

#define MAX_ESTIMATE_BODIES 64

static void log_event(sim *S, const char *channel, const void *buf, int len) {
  if (!S->log) return;
  lcm_eventlog_event_t ev;
  memset(&ev, 0, sizeof ev);
  ev.timestamp = S->utime;
  ev.channellen = (int32_t)strlen(channel);
  ev.channel = (char *)channel;
  ev.datalen = len;
  ev.data = (void *)buf;
  if (lcm_eventlog_write_event(S->log, &ev) != 0) qt_die("writing the log failed");
}

/* publish and log one message of type T */
#define PUBLISH(S, T, chan, msg)                                                  \
  do {                                                                            \
    int len_ = T##_encoded_size(msg);                                             \
    void *buf_ = qt_calloc((size_t)len_, 1);                                      \
    if (T##_encode(buf_, 0, len_, msg) != len_) qt_die("encoding " #T " failed"); \
    if (S->lcm && lcm_publish(S->lcm, chan, buf_, (size_t)len_) != 0)             \
      qt_die("publishing on %s failed", chan);                                    \
    log_event(S, chan, buf_, len_);                                               \
    free(buf_);                                                                   \
  } while (0)

/* Estimates count for lock-step only when they answer the sample being waited for: the same
 * seq and utime. They are decoded by the checked decoder (bounds, size cap, fingerprint,
 * NUL-terminated strings: lcm_types/qmb_lcm_check.h) and trusted no further (strings unused);
 * messages that do not decode or look wrong are counted as rejected and not logged. */
static void on_estimate(const lcm_recv_buf_t *rbuf, const char *channel, void *user) {
  sim *S = user;
  S->est_total++;
  qmb_estimate_t e;
  if (qmb_estimate_t_decode_checked(rbuf->data, (long)rbuf->data_size, &e) < 0) {
    S->est_rejected++;
    return;
  }
  int sane = e.nbody >= 0 && e.nbody <= MAX_ESTIMATE_BODIES && e.ncontact >= 0 &&
             e.ncontact <= MAX_ESTIMATE_BODIES && e.seq >= 0 && e.seq <= S->seq;
  if (!sane) {
    S->est_rejected++;
  } else {
    if (e.seq == S->seq && e.utime == S->utime) S->est_count++;
    log_event(S, channel, rbuf->data, (int)rbuf->data_size);
  }
  qmb_estimate_t_decode_cleanup(&e);
}

/* handle everything already queued (memq keeps messages until handled) */
void sim_drain(sim *S) {
  if (!S->lcm) return;
  while (lcm_handle_timeout(S->lcm, 0) > 0)
    ;
}

void sim_publish_meta(sim *S) {
  qmb_meta_t mt;
  memset(&mt, 0, sizeof mt);
  mt.utime = S->utime;
  mt.model = (char *)S->o.model;
  mt.scenario = (char *)sim_scenario_name(S->o.scenario);
  mt.seed = (int64_t)S->o.seed;
  mt.dt = S->o.dt;
  mt.duration = S->o.duration;
  mt.nenc = SIM_NJ;
  mt.enc_name = S->enc_name;
  mt.nfsr = SIM_NFSR;
  mt.fsr_name = S->fsr_name;
  mt.nbody = S->nbody;
  mt.body_name = S->body_name;
  mt.options = S->options_str;
  PUBLISH(S, qmb_meta_t, "QMB_META", &mt);
}

static void dump_header(sim *S) {
  qmb_sensor_dump_header h;
  memset(&h, 0, sizeof h);
  memcpy(h.magic, QMB_SENSOR_DUMP_MAGIC, 8);
  h.version = QMB_SENSOR_DUMP_VERSION;
  h.header_size = sizeof h;
  h.record_size = sizeof(qmb_sensor_dump_record);
  h.nenc = SIM_NJ;
  h.nfsr = SIM_NFSR;
  h.dt = S->o.dt;
  h.nrecords = S->dump_n;
  h.seed = S->o.seed;
  h.scenario = (uint32_t)S->o.scenario;
  if (fseek(S->dump, 0, SEEK_SET) != 0 || fwrite(&h, sizeof h, 1, S->dump) != 1)
    qt_die("writing the dump header failed");
}

static void dump_record(sim *S, const qmb_sensor_t *sm) {
  qmb_sensor_dump_record r;
  memset(&r, 0, sizeof r);
  r.seq = sm->seq;
  r.t = (double)sm->utime * 1e-6;
  r.valid = (sm->acc_valid ? QMB_SENSOR_DUMP_ACC : 0) |
            (sm->gyro_valid[0] ? QMB_SENSOR_DUMP_GYRO_X : 0) |
            (sm->gyro_valid[1] ? QMB_SENSOR_DUMP_GYRO_Y : 0) |
            (sm->gyro_valid[2] ? QMB_SENSOR_DUMP_GYRO_Z : 0) | QMB_SENSOR_DUMP_ENC;
  memcpy(r.acc, sm->acc, sizeof r.acc);
  memcpy(r.gyro, sm->gyro, sizeof r.gyro);
  memcpy(r.enc, sm->enc, sizeof(double) * SIM_NJ);
  memcpy(r.fsr, sm->fsr, sizeof(double) * SIM_NFSR);
  if (fwrite(&r, sizeof r, 1, S->dump) != 1) qt_die("writing the dump failed");
  S->dump_n++;
}

void sim_output_open(sim *S) {
  const sim_options *o = &S->o;
  S->lcm = lcm_create(o->lcm_url);
  if (!S->lcm) qt_die("cannot create LCM (%s)", o->lcm_url ? o->lcm_url : "default");
  lcm_subscribe(S->lcm, "QMB_ESTIMATE", on_estimate, S);
  if (o->log && !(S->log = lcm_eventlog_create(o->log, "w"))) qt_die("cannot write %s", o->log);
  if (o->dump) {
    if (!(S->dump = fopen(o->dump, "wb"))) qt_die("cannot write %s", o->dump);
    dump_header(S);
  }
  if (o->csv) {
    char seed[64], prof[64], opt[4200];
    snprintf(seed, sizeof seed, "seed=%llu", (unsigned long long)o->seed);
    snprintf(prof, sizeof prof, "profile=%s", sim_profile_name(o->profile));
    snprintf(opt, sizeof opt, "options=%s", S->options_str);
    const char *meta[3] = {seed, prof, opt};
    S->csv = sim_csv_open(o->csv, o->dt, meta, 3, S->enc_name, SIM_NJ, S->fsr_name, SIM_NFSR);
    if (!S->csv) qt_die("cannot write %s", o->csv);
  }
  if (o->trace) {
    if (!(S->trace = fopen(o->trace, "w"))) qt_die("cannot write %s", o->trace);
    fprintf(S->trace,
            "t,com_ref_x,com_ref_y,com_x,com_y,com_z,zmp_ref_x,zmp_ref_y,"
            "lank_ref_x,lank_ref_z,rank_ref_x,rank_ref_z,lank_x,lank_y,lank_z,"
            "rank_x,rank_y,rank_z,torso_z,torso_roll,torso_pitch,torso_yaw,"
            "contact_l,contact_r,force_l,force_r,support,step,imu_x,imu_y,imu_z,"
            "acc_x,acc_y,acc_z,sole_l_x,sole_l_y,sole_l_z,sole_l_yaw,"
            "sole_r_x,sole_r_y,sole_r_z,sole_r_yaw\n");
  }
}

void sim_lockstep_wait(sim *S) {
  int ms = S->seq == 0 ? S->o.lockstep_start_ms : S->o.lockstep_timeout_ms;
  double t0 = sim_wall_now(), last_meta = t0;
  while (S->est_count < S->o.lockstep) {
    double left = ms * 1e-3 - (sim_wall_now() - t0);
    if (left <= 0) {
      S->lock_timeouts++;
      if (!S->o.quiet)
        fprintf(stderr, "qmb-sim: lock-step timeout at seq %lld (%d of %d estimates)\n",
                (long long)S->seq, S->est_count, S->o.lockstep);
      return;
    }
    int wait_ms = (int)ceil(left * 1e3);
    if (S->seq == 0 && wait_ms > 200) wait_ms = 200;
    lcm_handle_timeout(S->lcm, wait_ms);
    if (S->seq == 0 && sim_wall_now() - last_meta >= 0.2) {
      sim_publish_meta(S);
      last_meta = sim_wall_now();
    }
  }
}

void sim_publish_sample(sim *S, const qmb_sensor_t *sm, const qmb_truth_t *tr,
                        const sim_csv_truth *ct) {
  PUBLISH(S, qmb_sensor_t, "QMB_SENSOR", sm);
  PUBLISH(S, qmb_truth_t, "QMB_TRUTH", tr);
  if (S->dump) dump_record(S, sm);
  if (S->csv && sim_csv_row(S->csv, sm, ct) != 0) qt_die("writing %s failed", S->o.csv);
  if (S->o.lockstep > 0) sim_lockstep_wait(S);
  sim_drain(S);
}

void sim_trace_row(sim *S, double t, const qmb_truth_t *tr, const double force[2]) {
  const mjData *d = S->d;
  const sim_robot *r = &S->r;
  const sim_walk_out *wo = &S->wo; /* the command of the current control step */
  int tb = r->torso;
  const double *xm = d->xmat + 9 * tb;
  const double *la = d->xpos + 3 * r->foot_body[0], *ra = d->xpos + 3 * r->foot_body[1];
  double roll = atan2(xm[7], xm[8]), pitch = asin(fmax(-1.0, fmin(1.0, -xm[6])));
  double tyaw = atan2(xm[3], xm[0]);
  double sp[2][3], sy[2];
  for (int s = 0; s < 2; s++) sim_robot_sole(r, d, s, sp[s], &sy[s]);
  fprintf(S->trace,
          "%.6f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,"
          "%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%.5f,%d,%d,%.3f,%.3f,%d,%d,"
          "%.9f,%.9f,%.9f,%.5f,%.5f,%.5f,%.7f,%.7f,%.7f,%.7f,%.7f,%.7f,%.7f,%.7f\n",
          t, wo->com[0], wo->com[1], tr->com[0], tr->com[1], tr->com[2], wo->zmp_ref[0],
          wo->zmp_ref[1], wo->ankle[0][0], wo->ankle[0][2], wo->ankle[1][0], wo->ankle[1][2], la[0],
          la[1], la[2], ra[0], ra[1], ra[2], d->xpos[3 * tb + 2], roll, pitch, tyaw, tr->contact[0],
          tr->contact[1], force[0], force[1], wo->support, wo->step, d->site_xpos[3 * r->imu_site],
          d->site_xpos[3 * r->imu_site + 1], d->site_xpos[3 * r->imu_site + 2], S->acc_nominal[0],
          S->acc_nominal[1], S->acc_nominal[2], sp[0][0], sp[0][1], sp[0][2], sy[0], sp[1][0],
          sp[1][1], sp[1][2], sy[1]);
}

void sim_output_close(sim *S, const char *summary) {
  if (!S->o.quiet) fprintf(stderr, "qmb-sim: %s", summary);
  if (S->o.summary) {
    FILE *f = fopen(S->o.summary, "w");
    if (!f || fputs(summary, f) < 0 || fclose(f) != 0) qt_die("cannot write %s", S->o.summary);
  }
  if (S->o.robot_out) sim_write_robot(S, S->o.robot_out);
  if (S->dump) {
    dump_header(S);
    if (fclose(S->dump) != 0) qt_die("closing the dump failed");
  }
  if (S->csv && fclose(S->csv) != 0) qt_die("closing %s failed", S->o.csv);
  if (S->trace) fclose(S->trace);
  if (S->log) lcm_eventlog_destroy(S->log);
  lcm_destroy(S->lcm);
}

static void list(FILE *f, const char *key, const double *v, int n, double scale) {
  fprintf(f, "%s=", key);
  for (int i = 0; i < n; i++) fprintf(f, "%s%.9g", i ? "," : "", v[i] * scale);
  fputc('\n', f);
}

void sim_write_robot(const sim *S, const char *path) {
  FILE *f = fopen(path, "w");
  if (!f) qt_die("cannot write %s", path);
  const mjModel *m = S->m, *mn = S->m_nom;
  int nb = m->nbody - 1;
  fprintf(f, "profile=%s\nseed=%llu\n", sim_profile_name(S->o.profile),
          (unsigned long long)S->o.seed);
  fprintf(f, "mass_nominal=%.9g\nmass_sim=%.9g\n", mj_getTotalmass(mn), mj_getTotalmass(m));
  list(f, "body_mass_nominal", mn->body_mass + 1, nb, 1);
  list(f, "body_mass_sim", m->body_mass + 1, nb, 1);
  list(f, "body_com_nominal", mn->body_ipos + 3, 3 * nb, 1);
  list(f, "body_com_sim", m->body_ipos + 3, 3 * nb, 1);
  list(f, "body_pos_nominal", mn->body_pos + 3, 3 * nb, 1);
  list(f, "body_pos_sim", m->body_pos + 3, 3 * nb, 1);
  list(f, "enc_offset", S->s.enc_offset, SIM_NJ, 1);
  list(f, "fsr_offset", S->s.fsr_offset, SIM_NFSR, 1);
  list(f, "fsr_gain", S->s.fsr_gain, SIM_NFSR, 1);
  list(f, "acc_gain", S->s.acc_gain, 3, 1);
  list(f, "gyro_gain", S->s.gyro_gain, 3, 1);
  list(f, "imu_rotation", S->s.imu_rot, 9, 1);
  list(f, "acc_bias", S->s.acc_bias, 3, 1);
  list(f, "joint_play", S->sv.play, SIM_NJ, 1);
  fprintf(f, "turn_rad_per_m=%.9g\n", S->w.turn);
  if (fclose(f) != 0) qt_die("cannot write %s", path);
}
