/* test_util.c — util's result list, strict number parsing, and rs_error /
 * rs_warn called from several threads at once (gen --sweep's workers do):
 * one error line, every call counted, warning lines whole. `make tsan` runs
 * this under ThreadSanitizer too. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "util.h"

#include "capture.h"

enum { N_THREADS = 8, N_CALLS = 200 };
/* long enough that a line torn by another thread's write shows */
#define WARN_TEXT "a warning text long enough to be torn by another thread"

static void test_result_names(void **state)
{
    (void)state;
    assert_int_equal(RS_OK, 0); /* callers test != RS_OK; zeroed structs start RS_OK */
    assert_string_equal(rs_result_name(RS_OK), "ok");
    assert_string_equal(rs_result_name(RS_ERR), "error");
    assert_string_equal(rs_result_name(RS_RESULT_COUNT), "?");
}

static void test_parse_double(void **state)
{
    (void)state;
    double d = 7;
    assert_int_equal(rs_parse_double(" 1.5 \r\n", &d), RS_OK);
    assert_true(d == 1.5);
    assert_int_equal(rs_parse_double("-2e-3", &d), RS_OK);
    assert_true(d == -2e-3);
    const char *bad[] = {"", "  ", "1.5x", "x", "inf", "nan", "1e999", "1 2"};
    for (size_t i = 0; i < RS_COUNT(bad); i++) {
        d = 7;
        assert_int_equal(rs_parse_double(bad[i], &d), RS_ERR);
        assert_true(d == 7); /* untouched on failure */
    }
    assert_int_equal(rs_parse_double(NULL, &d), RS_ERR);
}

static void test_parse_long(void **state)
{
    (void)state;
    long n = 7;
    assert_int_equal(rs_parse_long("\t42\n", &n), RS_OK);
    assert_int_equal(n, 42);
    assert_int_equal(rs_parse_long("-3", &n), RS_OK);
    assert_int_equal(n, -3);
    const char *bad[] = {"", "4.2", "42k", "0x10", "99999999999999999999999"};
    for (size_t i = 0; i < RS_COUNT(bad); i++) {
        n = 7;
        assert_int_equal(rs_parse_long(bad[i], &n), RS_ERR);
        assert_int_equal(n, 7);
    }
    assert_int_equal(rs_parse_long(NULL, &n), RS_ERR);
}

static void *error_worker(void *arg)
{
    int t = (int)(intptr_t)arg;
    for (int i = 0; i < N_CALLS; i++)
        rs_error("thread %d call %d", t, i);
    return NULL;
}

static void *warn_worker(void *arg)
{
    int t = (int)(intptr_t)arg;
    for (int i = 0; i < N_CALLS; i++)
        rs_warn("t%d %04d " WARN_TEXT " end", t, i);
    return NULL;
}

/* runs FN on N_THREADS threads at once and waits for them */
static void run_threads(void *(*fn)(void *))
{
    pthread_t th[N_THREADS];
    for (int t = 0; t < N_THREADS; t++)
        assert_int_equal(pthread_create(&th[t], NULL, fn, (void *)(intptr_t)t), 0);
    for (int t = 0; t < N_THREADS; t++)
        assert_int_equal(pthread_join(th[t], NULL), 0);
}

static int count_lines(const char *s)
{
    int n = 0;
    for (; *s; s++)
        n += *s == '\n';
    return n;
}

static void test_error_from_threads(void **state)
{
    (void)state;
    capture_begin_own();
    run_threads(error_worker);
    char *err = capture_end();
    assert_int_equal(rs_error_count(), N_THREADS * N_CALLS);
    assert_int_equal(count_lines(err), 1);
    assert_int_equal(strncmp(err, "rsmc: thread ", 13), 0);
    free(err);
    rs_error_reset();
    assert_int_equal(rs_error_count(), 0);
}

static void test_warn_from_threads(void **state)
{
    (void)state;
    capture_begin_own();
    run_threads(warn_worker);
    char *err = capture_end();
    assert_int_equal(count_lines(err), N_THREADS * N_CALLS);
    int whole = 0;
    for (char *line = strtok(err, "\n"); line; line = strtok(NULL, "\n")) {
        int t, i, end = 0;
        if (sscanf(line, "rsmc: warning: t%d %d " WARN_TEXT " end%n", &t, &i, &end) == 2 && end > 0 &&
            line[end] == 0)
            whole++;
    }
    assert_int_equal(whole, N_THREADS * N_CALLS);
    free(err);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_result_names),      cmocka_unit_test(test_parse_double),
        cmocka_unit_test(test_parse_long),        cmocka_unit_test(test_error_from_threads),
        cmocka_unit_test(test_warn_from_threads),
    };
    return cmocka_run_group_tests(tests, capture_setup, capture_teardown);
}
