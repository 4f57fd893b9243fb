/* qmb_config.h - compile-time capacities of qmb.
 *
 * Every array in qmb_model and qmb_data is sized by these macros, so
 * sizeof(qmb_data) is a constant and nothing is ever allocated. Override any
 * of them on the compiler command line (-DQMB_MAX_BODIES=12) or by defining
 * QMB_CONFIG_FILE to a header of your own that is included first. The whole
 * program (library and every user) must see the same values.
 * qmb_model_check() compares a model's counts against them.
 */
#ifndef QMB_CONFIG_H
#define QMB_CONFIG_H

#ifdef QMB_CONFIG_FILE
#include QMB_CONFIG_FILE
#endif

/* estimated rigid bodies (each one owns a 12-D error-state UKF) */
#ifndef QMB_MAX_BODIES
#define QMB_MAX_BODIES 8
#endif

/* joints between estimated bodies (a tree: at most QMB_MAX_BODIES - 1) */
#ifndef QMB_MAX_JOINTS
#define QMB_MAX_JOINTS 7
#endif

/* hinges in one joint's chain (axes through one point); 3 = ball-like */
#ifndef QMB_MAX_HINGES
#define QMB_MAX_HINGES 3
#endif

/* kinematic links: massive links that are not estimated but ride on an
 * estimated body through encoder-measured hinges (merged arms, head, ...) */
#ifndef QMB_MAX_KIN
#define QMB_MAX_KIN 24
#endif

/* joint encoders in one input sample */
#ifndef QMB_MAX_ENCODERS
#define QMB_MAX_ENCODERS 32
#endif

/* inertial measurement units */
#ifndef QMB_MAX_IMUS
#define QMB_MAX_IMUS 2
#endif

/* ground contacts (feet) */
#ifndef QMB_MAX_CONTACTS
#define QMB_MAX_CONTACTS 2
#endif

/* force sensors in one input sample, and per contact */
#ifndef QMB_MAX_FSR
#define QMB_MAX_FSR 8
#endif
#ifndef QMB_MAX_FSR_PER_CONTACT
#define QMB_MAX_FSR_PER_CONTACT 4
#endif

/* position-measurement sensors (world-frame fixes of a body point) */
#ifndef QMB_MAX_POSFIX
#define QMB_MAX_POSFIX 2
#endif

/* constraint rows in one projection (position or motion); the dense
 * Cholesky factor is QMB_MAX_ROWS x QMB_MAX_ROWS */
#ifndef QMB_MAX_ROWS
#define QMB_MAX_ROWS 48
#endif

/* upper bound on position-projection iterations (model sets its own <= this) */
#ifndef QMB_MAX_ITER
#define QMB_MAX_ITER 8
#endif

#if QMB_MAX_BODIES < 1 || QMB_MAX_BODIES > 64
#error "QMB_MAX_BODIES must be in 1..64"
#endif
#if QMB_MAX_JOINTS < 1 || QMB_MAX_JOINTS > 64
#error "QMB_MAX_JOINTS must be in 1..64"
#endif
#if QMB_MAX_HINGES < 1 || QMB_MAX_HINGES > 3
#error "QMB_MAX_HINGES must be in 1..3"
#endif
#if QMB_MAX_KIN < 1 || QMB_MAX_KIN > 256
#error "QMB_MAX_KIN must be in 1..256"
#endif
#if QMB_MAX_ENCODERS < 1 || QMB_MAX_ENCODERS > 256
#error "QMB_MAX_ENCODERS must be in 1..256"
#endif
#if QMB_MAX_IMUS < 1 || QMB_MAX_IMUS > 8
#error "QMB_MAX_IMUS must be in 1..8"
#endif
#if QMB_MAX_CONTACTS < 1 || QMB_MAX_CONTACTS > 8
#error "QMB_MAX_CONTACTS must be in 1..8"
#endif
#if QMB_MAX_FSR < 1 || QMB_MAX_FSR > 64 || QMB_MAX_FSR_PER_CONTACT < 1 || \
    QMB_MAX_FSR_PER_CONTACT > QMB_MAX_FSR
#error "QMB_MAX_FSR must be in 1..64 and QMB_MAX_FSR_PER_CONTACT in 1..QMB_MAX_FSR"
#endif
#if QMB_MAX_POSFIX < 1 || QMB_MAX_POSFIX > 8
#error "QMB_MAX_POSFIX must be in 1..8"
#endif
#if QMB_MAX_ROWS < 6 || QMB_MAX_ROWS > 512
#error "QMB_MAX_ROWS must be in 6..512"
#endif
#if QMB_MAX_ITER < 1 || QMB_MAX_ITER > 100
#error "QMB_MAX_ITER must be in 1..100"
#endif

#endif /* QMB_CONFIG_H */
