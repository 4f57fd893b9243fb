/* qmb.h - Quaternion MultiBody UKF (QMB-UKF): public API.
 *
 * One quaternion UKF per rigid body, then a covariance-weighted projection of
 * all bodies onto the joint (encoder) and ground-contact constraints
 * (Hauschildt et al., "Multi Body Kalman Filtering with Articulation
 * Constraints for Humanoid Robot Pose and Motion Estimation").
 *
 *   static qmb_data d;                      caller-owned, no heap
 *   qmb_model_check(&model);                once
 *   qmb_reset(&model, &d, p, q, enc);       pose of the root + encoder angles
 *   every control step: fill a qmb_input, qmb_step(&model, &d, &in)
 *
 * One qmb_step, in order (src/qmb_step.c):
 *   1. input: every value checked; a rejected one is skipped and flagged
 *      (d->faults, QMB_WARN_INPUT); encoder rates differenced if not given
 *   2. contacts: the feet's loads from the force sensors (zero offsets
 *      tracked), lift-off with hysteresis; a contact the foot's kinematics
 *      contradicts for long is flagged (QMB_FAULT_CONTACT)
 *   3. predict: the root with the common mode (root error, gyro and
 *      accelerometer bias, contact anchors), the accelerometer as its force
 *      input; every other body's UKF with an unknown-force input
 *   4. updates: the gyro on its axes; position fixes; without support
 *      (lifted, fallen) a zero-velocity / gravity pseudo measurement
 *   5. position projection: all bodies onto the joint (encoder) and contact
 *      constraints, weighted by their covariances (eq. 12, 24-31)
 *   6. motion projection: joint velocities from the encoder rates, loaded
 *      feet at rest (eq. 35); a contact that fails its chi^2 gate slipped
 *   7. absurd states repaired from the neighbours' kinematics; touchdowns
 *      anchor a foot where the step's estimate puts it (the floor rule)
 *   8. outputs: CoM and its velocity, covariances, counters, status
 *
 * Nothing here allocates, prints or exits; no global or static state is
 * written. Functions returning qmb_status leave their outputs unchanged on
 * an error (< 0); qmb_default_options, qmb_input_clear and qmb_get_com
 * cannot fail and return nothing.
 *
 * Threads: a qmb_model is read-only after set-up and may be shared by any
 * number of threads; a qmb_data belongs to one thread at a time (calls on
 * the same qmb_data must not overlap; different qmb_data objects are
 * independent).
 */
#ifndef QMB_H
#define QMB_H

#include "qmb_config.h"
#include "qmb_types.h"
#include "qmb_model.h"
#include "qmb_data.h"

#ifdef __cplusplus
extern "C" {
#endif

/* one IMU sample (sensor axes) */
typedef struct qmb_imu_sample_ {
  int acc_valid;       /* 1: acc holds a sample */
  qmb_real acc[3];     /* specific force (m/s^2): +g upwards at rest */
  unsigned gyro_valid; /* bit mask of valid axes: 1 x, 2 y, 4 z */
  qmb_real gyro[3];    /* rad/s */
} qmb_imu_sample;

/* everything measured in one control step */
typedef struct qmb_input_ {
  qmb_real dt; /* s since the previous step */
  qmb_imu_sample imu[QMB_MAX_IMUS];
  int enc_n;                                 /* number of encoder values given (>= model nenc) */
  qmb_real enc[QMB_MAX_ENCODERS];            /* rad */
  unsigned char enc_valid[QMB_MAX_ENCODERS]; /* 1: valid */
  int has_enc_rate;                          /* 1: enc_rate is given; 0: differenced */
  qmb_real enc_rate[QMB_MAX_ENCODERS];       /* rad/s */
  int fsr_n;                                 /* number of force-sensor values given */
  qmb_real fsr[QMB_MAX_FSR];                 /* N, >= 0 */
  unsigned char fsr_valid[QMB_MAX_FSR];
  unsigned posfix_valid;              /* bit per model posfix */
  qmb_real posfix[QMB_MAX_POSFIX][3]; /* world position (m) */
} qmb_input;

/* one body as an output: state, frame origin and covariance diagonal */
typedef struct qmb_body_out_ {
  qmb_state x;           /* centre-of-mass state */
  qmb_real frame_pos[3]; /* origin of the body frame (m) */
  qmb_real std[QMB_NX];  /* sqrt of the covariance diagonal */
} qmb_body_out;

/* short text for a status code */
const char *qmb_status_str(qmb_status s);

/* name of one QMB_FAULT_* bit ("acc", "fsr", ...); "unknown" for anything else */
const char *qmb_fault_str(unsigned bit);

/* the library's version ("0.2.0") and configuration tag (QMB_CONFIG_TAG as the
 * library was compiled) */
const char *qmb_version(void);
unsigned long qmb_config_tag(void);

/* fill opt with the library's default settings (documented in qmb_model.c) */
void qmb_default_options(qmb_options *opt);

/* check a model against itself and the compile-time capacities; also that
 * the model table, the caller and the library agree on the configuration
 * (QMB_ERR_CONFIG otherwise). Called through the macro, which passes the
 * caller's view of the configuration. */
qmb_status qmb_model_check_(const qmb_model *m, unsigned long caller_tag, unsigned long model_size);
#define qmb_model_check(m) qmb_model_check_((m), QMB_CONFIG_TAG, (unsigned long)sizeof(qmb_model))

/* start the filter: the root body at frame origin root_pos with orientation
 * root_quat, at rest, every other body placed by forward kinematics from the
 * encoder angles enc[nenc] (NULL = all zero); contacts released; covariances
 * from body pos_std0 / vel_std0. The data remembers the model (its address
 * and a checksum): qmb_step refuses another one (QMB_ERR_MODEL). Called
 * through the macro, which passes the caller's view of the configuration. */
qmb_status qmb_reset_(const qmb_model *m, qmb_data *d, const qmb_real root_pos[3],
                      const qmb_real root_quat[4], const qmb_real *enc, unsigned long caller_tag,
                      unsigned long data_size);
#define qmb_reset(m, d, root_pos, root_quat, enc)                      \
  qmb_reset_((m), (d), (root_pos), (root_quat), (enc), QMB_CONFIG_TAG, \
             (unsigned long)sizeof(qmb_data))

/* overwrite one body's state (e.g. from ground truth); cov = NULL keeps the
 * covariance, else a 12x12 SPD matrix in the error-state layout (on the
 * root: what qmb_get_cov reports until the next step; the frame drift's
 * offset and heading start again from 0). QMB_ERR_NOT_SPD when its symmetric
 * part is not positive definite with every Cholesky pivot at least sqrt(eps)
 * of its diagonal (a semidefinite matrix is refused, not taken as rounding
 * made it) */
qmb_status qmb_set_body(const qmb_model *m, qmb_data *d, int body, const qmb_state *x,
                        const qmb_real *cov);

/* one control step: the pipeline above */
qmb_status qmb_step(const qmb_model *m, qmb_data *d, const qmb_input *in);

/* set an input to "nothing measured" with the given dt */
void qmb_input_clear(qmb_input *in, qmb_real dt);

/* the root gyro's latency (s, 0..QMB_GYRO_LEAD_MAX; qmb_reset sets
 * opt.gyro_lead): the filter stays on its samples' time, the angular
 * velocities qmb_get_body reports lead it by this, on the gyro's axes, from
 * the gyro's rate of change (the joint rates unchanged: every body by the
 * same vector). For a robot whose IMU sample is older than its encoders'
 * time stamp says. QMB_ERR_RANGE for a value out of range (nothing changed). */
qmb_status qmb_set_gyro_lead(const qmb_model *m, qmb_data *d, qmb_real seconds);

/* outputs; x.w leads by the gyro lead (qmb_set_gyro_lead) */
qmb_status qmb_get_body(const qmb_model *m, const qmb_data *d, int body, qmb_body_out *out);
/* a body's whole 12 x 12 error covariance (dp, dtheta, dv, domega): the
 * common mode transported to the body plus its own part, and the frame
 * drift (opt.drift_*: the odometry's drift with the distance walked, which
 * no sensor observes), the tilt bias (opt.tilt_bias_std: the IMU mount's
 * and the encoders' offsets, which no sensor resolves), the root gyro's
 * scale error (opt.gyro_scale_std, not estimated) and its lead's noise (the
 * angular velocities qmb_get_body reports lead by the gyro lead; as of the
 * last step), and the velocity's lag (opt.vel_lag_std x the root's
 * acceleration from its accelerometer, as of the last step) and noise
 * (opt.vel_noise_std); qmb_get_body's std include them too */
qmb_status qmb_get_cov(const qmb_model *m, const qmb_data *d, int body,
                       qmb_real cov[QMB_NX * QMB_NX]);
/* whole-body centre of mass and its velocity, as of the last step or reset */
void qmb_get_com(const qmb_data *d, qmb_real com[3], qmb_real com_vel[3]);

/* forward kinematics only: the frame pose of every body from a root frame
 * pose and encoder angles (used by reset, tools and tests);
 * pos[nbody][3], quat[nbody][4] */
qmb_status qmb_forward_kinematics(const qmb_model *m, const qmb_real root_pos[3],
                                  const qmb_real root_quat[4], const qmb_real *enc,
                                  qmb_real (*pos)[3], qmb_real (*quat)[4]);

/* centre of mass of the whole robot (estimated bodies + kinematic links) for
 * a root frame pose and encoder angles, by forward kinematics */
qmb_status qmb_kinematic_com(const qmb_model *m, const qmb_real root_pos[3],
                             const qmb_real root_quat[4], const qmb_real *enc, qmb_real com[3]);

#ifdef __cplusplus
}
#endif

#endif /* QMB_H */
