/* qmb_types.h - scalar type, status codes, fault bits. */
#ifndef QMB_TYPES_H
#define QMB_TYPES_H

#include "qmb_config.h"

/* qmb_real is double unless the library is built with QMB_USE_FLOAT
 * (CMake option QMB_FLOAT=ON); library and users must agree. */
#ifdef QMB_USE_FLOAT
typedef float qmb_real;
#else
typedef double qmb_real;
#endif

/* library version (qmb_version() returns the library's own at run time) */
#define QMB_VERSION_MAJOR 0
#define QMB_VERSION_MINOR 2
#define QMB_VERSION_PATCH 0

/* The configuration tag: a 32-bit hash of the version, the scalar type and
 * every capacity of qmb_config.h, as the including file sees them. A model
 * table carries the tag of its compilation (qmb_model.config_tag), and
 * qmb_model_check / qmb_reset receive the caller's (see qmb.h); the library
 * refuses a mismatch (QMB_ERR_CONFIG) instead of reading structs laid out
 * for other capacities. */
#define QMB_TAG_MIX_(h, v) ((((h)*1000003UL) ^ (unsigned long)(v)) & 0xffffffffUL)
#define QMB_TAG_1_ QMB_TAG_MIX_(0x716d62UL, QMB_VERSION_MAJOR * 256 + QMB_VERSION_MINOR)
#define QMB_TAG_2_ QMB_TAG_MIX_(QMB_TAG_1_, sizeof(qmb_real))
#define QMB_TAG_3_ QMB_TAG_MIX_(QMB_TAG_2_, QMB_MAX_BODIES * 256 + QMB_MAX_JOINTS)
#define QMB_TAG_4_ QMB_TAG_MIX_(QMB_TAG_3_, QMB_MAX_HINGES * 1024 + QMB_MAX_KIN)
#define QMB_TAG_5_ QMB_TAG_MIX_(QMB_TAG_4_, QMB_MAX_ENCODERS * 16 + QMB_MAX_IMUS)
#define QMB_TAG_6_ QMB_TAG_MIX_(QMB_TAG_5_, QMB_MAX_CONTACTS * 16 + QMB_MAX_POSFIX)
#define QMB_TAG_7_ QMB_TAG_MIX_(QMB_TAG_6_, QMB_MAX_FSR * 128 + QMB_MAX_FSR_PER_CONTACT)
#define QMB_CONFIG_TAG QMB_TAG_MIX_(QMB_TAG_7_, QMB_MAX_ROWS * 128 + QMB_MAX_ITER)

/* One status enum for every call: 0 = ok, > 0 = the step was done but
 * something was skipped or degraded (see qmb_data.faults for all of them),
 * < 0 = nothing was done and the data is unchanged. */
typedef enum qmb_status_ {
  QMB_OK = 0,
  QMB_WARN_INPUT = 1,         /* some sensor values were rejected and skipped */
  QMB_WARN_NOT_CONVERGED = 2, /* position projection stopped at max_iter */
  QMB_WARN_PROJECTION = 3,    /* a projection could not be solved (or diverged); skipped */
  QMB_WARN_NUMERIC = 4,       /* a body's filter step was refused (non-SPD or
                                  non-finite) and that body kept its old state */
  QMB_ERR_NULL = -1,          /* a required pointer was NULL */
  QMB_ERR_MODEL = -2,         /* the model is inconsistent */
  QMB_ERR_CAPACITY = -3,      /* the model exceeds a compile-time capacity */
  QMB_ERR_DT = -4,            /* dt not finite, <= 0 or > opt.dt_max */
  QMB_ERR_STATE = -5,         /* a given state is not finite / not normalisable */
  QMB_ERR_NOT_SPD = -6,       /* a given or computed matrix is not positive definite */
  QMB_ERR_RANGE = -7,         /* an index argument is out of range */
  QMB_ERR_NOT_INIT = -8,      /* qmb_reset() was not called on this data */
  QMB_ERR_CONFIG = -9         /* caller, model table and library were compiled with
                                 different capacities, scalar type or version */
} qmb_status;

/* fault bits, accumulated per step in qmb_data.faults */
enum {
  QMB_FAULT_ACC = 1u << 0,          /* accelerometer sample rejected (non-finite / saturated) */
  QMB_FAULT_GYRO = 1u << 1,         /* some gyro axis rejected */
  QMB_FAULT_ENC = 1u << 2,          /* some encoder rejected; its last value held */
  QMB_FAULT_ENC_RATE = 1u << 3,     /* some encoder rate rejected; differenced instead */
  QMB_FAULT_FSR = 1u << 4,          /* some force sensor rejected; contact state held */
  QMB_FAULT_POSFIX = 1u << 5,       /* a position fix rejected */
  QMB_FAULT_PREDICT = 1u << 6,      /* a body's prediction was refused */
  QMB_FAULT_UPDATE = 1u << 7,       /* a measurement update was refused */
  QMB_FAULT_POS_PROJ = 1u << 8,     /* position projection failed (factorisation) */
  QMB_FAULT_VEL_PROJ = 1u << 9,     /* motion projection failed (factorisation) */
  QMB_FAULT_NOT_CONV = 1u << 10,    /* position projection hit max_iter */
  QMB_FAULT_SMALL_PIVOT = 1u << 11, /* a Cholesky pivot fell below opt.pivot_warn */
  QMB_FAULT_COV_CLAMP = 1u << 12,   /* a variance was clamped to its bounds */
  QMB_FAULT_SLIP = 1u << 13,        /* a loaded foot moved against its anchor: re-anchored */
  QMB_FAULT_CONTACT = 1u << 14,     /* a contact the foot's kinematics contradicts for
                                       longer than opt.stuck_time (force sensors stuck?) */
  QMB_FAULT_FSR_SAT = 1u << 15,     /* a force sensor read at or above opt.fsr_cell_max */
  QMB_FAULT_REINIT = 1u << 16,      /* a body's state was absurd: re-initialised from the
                                       kinematics of its neighbours */
  QMB_FAULT_NO_SUPPORT = 1u << 17,  /* no foot on the ground for longer than opt.support_gap
                                       (lifted, fallen): the root's velocity is held near 0,
                                       its position drifts */
  QMB_FAULT_BIAS = 1u << 18         /* a gyro or accelerometer bias estimate is held at 10
                                       times its prior std (opt.*_bias_std0; within 5 %): the
                                       inputs contradict each other; a root gyro axis held
                                       there is rejected (QMB_FAULT_GYRO) until qmb_reset */
};

/* the fault bits that mean an input value was rejected (QMB_WARN_INPUT) */
#define QMB_FAULT_INPUT_MASK                                                             \
  (QMB_FAULT_ACC | QMB_FAULT_GYRO | QMB_FAULT_ENC | QMB_FAULT_ENC_RATE | QMB_FAULT_FSR | \
   QMB_FAULT_POSFIX)

#endif /* QMB_TYPES_H */
