/* capture.h — stderr capture for cmocka tests, so the one-line error rule
 * is checked on the real text. Include after <cmocka.h>. DIR is a folder
 * the test owns (or capture_begin_own(), below); capture_end returns the
 * captured text (malloc'd). */
#ifndef RSMC_TEST_CAPTURE_H
#define RSMC_TEST_CAPTURE_H

#include <fcntl.h>
#include <stdio.h>
#include <unistd.h>

#include "util.h"

static int capture_saved_fd = -1;
static char capture_path[300];

static void capture_begin_in(const char *dir)
{
    fflush(stderr);
    snprintf(capture_path, sizeof capture_path, "%s/stderr.txt", dir);
    int fd = open(capture_path, O_WRONLY | O_CREAT | O_TRUNC, 0600);
    assert_true(fd >= 0);
    capture_saved_fd = dup(2);
    dup2(fd, 2);
    close(fd);
    rs_error_reset();
}

static char *capture_end(void)
{
    fflush(stderr);
    dup2(capture_saved_fd, 2);
    close(capture_saved_fd);
    capture_saved_fd = -1;
    char *s = rs_read_file(capture_path, NULL);
    assert_non_null(s);
    return s;
}

/* A temporary folder of the capture's own, for tests that need no other:
 * capture_setup / capture_teardown are cmocka group fixtures, and
 * capture_begin_own() captures into that folder. */
static char capture_dir[256];

static inline int capture_setup(void **state)
{
    (void)state;
    snprintf(capture_dir, sizeof capture_dir, "/tmp/rsmc-capture-XXXXXX");
    return mkdtemp(capture_dir) ? 0 : -1;
}

static inline int capture_teardown(void **state)
{
    (void)state;
    return rs_remove_tree(capture_dir) == RS_OK ? 0 : -1;
}

static inline void capture_begin_own(void)
{
    capture_begin_in(capture_dir);
}

#endif
