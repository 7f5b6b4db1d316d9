/* isolate.h — runs a function in a child process (fork, no exec), so that a
 * crash, a hang or a runaway allocation of the code it calls — a
 * third-party parser fed an untrusted file — costs the caller one error
 * line instead of the whole process (browsers and thumbnailers do the same
 * with their image and font parsers).
 *
 * The child gets each request over a socket, runs the function, writes its
 * answer (any bytes) into a memory file the parent reads afterwards and
 * reports the function's return code; what it writes to stderr goes into a
 * second memory file, which the caller gets as text (it prints nothing of
 * the child's itself). The parent waits with a timeout and reads the child's
 * end from waitpid: a signal, an exit without an answer, a timeout (the
 * parent kills it) or running out of memory.
 *
 * The child: signal dispositions back to the default (a crash handler of
 * the parent's, libFuzzer's say, must not run there), no core file, stdout
 * on /dev/null, a death signal when the parent goes, and it ends with
 * _exit() (no atexit handler, no stdio flush, no LeakSanitizer check). Its
 * memory limit is RLIMIT_AS (the address space it had at the fork plus the
 * allowance); under ASan, TSan or MSan, whose shadow memory is terabytes of
 * address space, it is instead the sanitizers' malloc hook
 * (__sanitizer_malloc_hook, which runs before any hook installed at run
 * time, libFuzzer's "oom-" artifact writer included) that ends the child
 * once its live heap passes the allowance.
 *
 * A fork-per-call isolate forks for each call; a warm one keeps its child
 * for the next call (re-forked after it failed, and after every 1000 calls
 * so that what leaks in it stays bounded): a fuzzer's thousands of inputs
 * a second pay no fork each. One call at a time per isolate (a mutex). */
#ifndef RSMC_ISOLATE_H
#define RSMC_ISOLATE_H

#include <stddef.h>
#include <stdint.h>

#include "util.h"

/* What the child runs for each request: REQ (LEN bytes, a copy) and CTX as
 * they were at rs_isolate_create. It writes its answer to OUT_FD with
 * plain write() calls, prints through rs_error / rs_warn as anywhere, and
 * returns a code (0..255) that the parent's reply carries. */
typedef int (*rs_isolate_fn)(const void *req, size_t len, int out_fd, void *ctx);

/* Limits of one call; zero means the default named. */
typedef struct rs_isolate_limits {
    double timeout_s;      /* wall time of one call; default none */
    uint64_t memory_bytes; /* the child's allowance; default none */
} rs_isolate_limits;

#define RS_ISOLATE_STATUS_LIST(X)                                                                            \
    X(RS_ISOLATE_DONE, "done")         /* the function returned: rc and the answer are valid */              \
    X(RS_ISOLATE_CRASHED, "crashed")   /* killed by signal SIG */                                            \
    X(RS_ISOLATE_EXITED, "exited")     /* ended (EXIT_CODE) without an answer */                             \
    X(RS_ISOLATE_TIMEOUT, "timed out") /* ran past timeout_s and was killed */                               \
    X(RS_ISOLATE_NO_MEMORY, "out of memory")                                                                 \
    X(RS_ISOLATE_FAILED, "failed") /* could not be started or talked to (ERR: errno) */

#define RS_ISOLATE_ENUM_(id, name) id,
typedef enum rs_isolate_status { RS_ISOLATE_STATUS_LIST(RS_ISOLATE_ENUM_) } rs_isolate_status;
#undef RS_ISOLATE_ENUM_
const char *rs_isolate_status_name(rs_isolate_status s);

/* One call's outcome. The answer, LEN bytes in ANSWER_FD (read them with
 * pread: the offset is shared with the child), stays until the next call
 * on the same isolate or its destruction. */
typedef struct rs_isolate_reply {
    rs_isolate_status status;
    int rc;         /* DONE: the function's return code */
    int sig;        /* CRASHED: the signal */
    int exit_code;  /* EXITED: the exit status */
    int err;        /* FAILED: errno */
    uint64_t len;   /* DONE: bytes of the answer */
    char *messages; /* the child's stderr of this call, NUL-terminated, at most 64 KiB; malloc'd */
    int answer_fd;  /* DONE: where the answer lies; else -1 */
} rs_isolate_reply;

typedef struct rs_isolate rs_isolate;

/* An isolate running FN(…, CTX) in a child: WARM keeps the child between
 * calls. Starts nothing yet (the first call forks). */
rs_isolate *rs_isolate_create(rs_isolate_fn fn, void *ctx, int warm);
/* Ends the warm child (EOF on its socket, then SIGKILL and waitpid) and
 * frees ISO; NULL is fine. */
void rs_isolate_destroy(rs_isolate *iso);

/* Runs one request. Returns OUT->status; fills OUT (free it with
 * rs_isolate_reply_free whatever the status). Prints nothing. */
rs_isolate_status rs_isolate_call(rs_isolate *iso, const void *req, size_t len, const rs_isolate_limits *lim,
                                  rs_isolate_reply *out);

void rs_isolate_reply_free(rs_isolate_reply *r);

/* 1 in a build with ASan, TSan or MSan (the child's memory limit is then
 * the allocation hook), else 0. */
int rs_isolate_sanitized(void);

/* Writes all N bytes of DATA to FD (through EINTR): 0, or -1 with errno.
 * For the child's function, writing its answer. */
int rs_isolate_write(int fd, const void *data, size_t n);

#endif
