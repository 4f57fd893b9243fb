/* qmb_port.h - the platform layer: everything that needs the OS.
 * The estimator itself (src/) uses only the assertion hook, and only in
 * builds with QMB_ENABLE_ASSERT. */
#ifndef QMB_PORT_H
#define QMB_PORT_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* monotonic time in nanoseconds (arbitrary origin) */
uint64_t qmb_port_now_ns(void);

/* called when a debug assertion fails (programmer error, never bad data);
 * the POSIX port traps so a debugger or the test harness sees it */
void qmb_port_assert_failed(const char *file, int line, const char *expr);

#ifdef __cplusplus
}
#endif

#endif /* QMB_PORT_H */
