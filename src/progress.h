/* progress.h — one progress line on stderr for long work (bench, gen
 * --sweep, run --frames N): "WHAT: n/N UNIT, m:ss elapsed, ~m:ss left",
 * redrawn in place with '\r'.
 *
 * Only when stderr is a terminal: in a pipe, a log or CI nothing extra is
 * written, so outputs and the one-line error rule stay as they are.
 * Thread-safe (gen --sweep's workers step it). */
#ifndef RSMC_PROGRESS_H
#define RSMC_PROGRESS_H

#include <pthread.h>

typedef struct rs_progress {
    char what[64], unit[24];
    int total, done;
    int on;          /* drawing at all (a terminal, not quiet, total > 0) */
    int drawn;       /* width of the line on screen now (0: none) */
    int live;        /* between begin and the first end */
    double t0, last; /* start, last redraw (rs_now seconds) */
    pthread_mutex_t lock;
} rs_progress;

/* Starts a line for TOTAL steps of UNIT ("variants", "frames") described by
 * WHAT ("gen --sweep"); QUIET (--quiet) or TOTAL < 1 turn it off. Draws
 * "0/N" at once. Pair with rs_progress_end. */
void rs_progress_begin(rs_progress *p, const char *what, const char *unit, int total, int quiet);
/* One more step done. Redraws at most ten times a second, and always on
 * the last step. A count beyond TOTAL raises TOTAL (an estimate ran short). */
void rs_progress_step(rs_progress *p);
/* Erases the line (so the next message starts on a clean line) and frees
 * the lock. A second call does nothing (error paths may end it again). */
void rs_progress_end(rs_progress *p);

#endif
