/* progress.c — the in-place progress line (see progress.h). */
#include "progress.h"

#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "util.h"

/* m:ss, or h:mm:ss from an hour on. */
static void fmt_time(char *buf, size_t cap, double s)
{
    long t = s > 0 && s < 1e9 ? (long)(s + 0.5) : 0; /* NaN, absurd: 0:00 */
    if (t >= 3600)
        snprintf(buf, cap, "%ld:%02ld:%02ld", t / 3600, t / 60 % 60, t % 60);
    else
        snprintf(buf, cap, "%ld:%02ld", t / 60, t % 60);
}

/* Called with the lock held. The line ends with '\r' too, so that a message
 * printed meanwhile (a warning) starts at the left edge over it rather than
 * after it. */
static void draw(rs_progress *p, double now)
{
    char el[48], left[48], line[256];
    double spent = now - p->t0;
    fmt_time(el, sizeof el, spent);
    int n;
    if (p->done > 0 && p->done < p->total) {
        fmt_time(left, sizeof left, spent / p->done * (p->total - p->done));
        n = snprintf(line, sizeof line, "%s: %d/%d %s, %s elapsed, ~%s left", p->what, p->done, p->total,
                     p->unit, el, left);
    } else {
        n = snprintf(line, sizeof line, "%s: %d/%d %s, %s elapsed", p->what, p->done, p->total, p->unit, el);
    }
    if (n < 0)
        return;
    if (n >= (int)sizeof line)
        n = (int)sizeof line - 1;
    int pad = p->drawn > n ? p->drawn - n : 0;
    fprintf(stderr, "\r%s%*s\r", line, pad, "");
    fflush(stderr);
    p->drawn = n;
    p->last = now;
}

void rs_progress_begin(rs_progress *p, const char *what, const char *unit, int total, int quiet)
{
    memset(p, 0, sizeof *p);
    snprintf(p->what, sizeof p->what, "%s", what);
    snprintf(p->unit, sizeof p->unit, "%s", unit);
    p->total = total;
    p->on = !quiet && total > 0 && isatty(STDERR_FILENO);
    p->t0 = rs_now();
    pthread_mutex_init(&p->lock, NULL);
    p->live = 1;
    if (p->on)
        draw(p, p->t0);
}

void rs_progress_step(rs_progress *p)
{
    pthread_mutex_lock(&p->lock);
    p->done++;
    if (p->done > p->total)
        p->total = p->done;
    double now = rs_now();
    if (p->on && (p->done == p->total || now - p->last >= 0.1))
        draw(p, now);
    pthread_mutex_unlock(&p->lock);
}

void rs_progress_end(rs_progress *p)
{
    if (!p->live)
        return;
    p->live = 0;
    if (p->on && p->drawn) {
        fprintf(stderr, "\r%*s\r", p->drawn, "");
        fflush(stderr);
    }
    p->drawn = 0;
    pthread_mutex_destroy(&p->lock);
}
