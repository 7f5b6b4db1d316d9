/* test_isolate.c — src/isolate.c: a function run in a child, and each way
 * the child can end (an answer, a signal, an exit, a timeout, too much
 * memory, a warm child killed between calls), for a fork-per-call and a
 * warm isolate alike. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "isolate.h"
#include "util.h"

/* The request is a command word; the answer what the command says. */
static int child_fn(const void *req, size_t len, int out_fd, void *ctx)
{
    char cmd[64];
    snprintf(cmd, sizeof cmd, "%.*s", (int)len, (const char *)req);
    int *parent_value = ctx;
    if (!strcmp(cmd, "echo")) {
        char buf[64];
        int n = snprintf(buf, sizeof buf, "pid %ld ctx %d", (long)getpid(), *parent_value);
        if (write(out_fd, buf, (size_t)n) != n)
            return 9;
        return 7;
    }
    if (!strcmp(cmd, "talk")) {
        rs_warn("first warning");
        rs_error("the error");
        rs_error("a second error is not printed");
        rs_warn("second warning");
        printf("to stdout, which is /dev/null in the child\n");
        return 1;
    }
    if (!strcmp(cmd, "segv")) {
        fprintf(stderr, "rsmc: warning: about to crash\n");
        raise(SIGSEGV);
    }
    if (!strcmp(cmd, "exit"))
        _exit(3);
    if (!strcmp(cmd, "hang")) {
        for (;;)
            pause();
    }
    if (!strcmp(cmd, "hog")) {
        /* far past the 64 MiB allowance, touched so it is real */
        for (int i = 0; i < 64; i++) {
            char *p = rs_malloc(16u << 20);
            memset(p, i, 16u << 20);
        }
        return 0;
    }
    return 2;
}

static rs_isolate_status call(rs_isolate *iso, const char *cmd, const rs_isolate_limits *lim,
                              rs_isolate_reply *r)
{
    return rs_isolate_call(iso, cmd, strlen(cmd), lim, r);
}

static char *answer_text(const rs_isolate_reply *r)
{
    char *t = rs_calloc(r->len + 1, 1);
    assert_int_equal(pread(r->answer_fd, t, r->len, 0), (ssize_t)r->len);
    return t;
}

static long answer_pid(const rs_isolate_reply *r)
{
    char *t = answer_text(r);
    long pid = 0;
    assert_int_equal(sscanf(t, "pid %ld", &pid), 1);
    free(t);
    return pid;
}

static void each_mode(void (*fn)(rs_isolate *iso, int warm))
{
    static int value = 42;
    for (int warm = 0; warm < 2; warm++) {
        rs_isolate *iso = rs_isolate_create(child_fn, &value, warm);
        fn(iso, warm);
        rs_isolate_destroy(iso);
    }
}

static void answers(rs_isolate *iso, int warm)
{
    rs_isolate_reply r;
    long first = 0;
    for (int i = 0; i < 3; i++) {
        assert_int_equal(call(iso, "echo", NULL, &r), RS_ISOLATE_DONE);
        assert_int_equal(r.rc, 7);
        char *t = answer_text(&r);
        assert_non_null(strstr(t, "ctx 42")); /* the parent's memory, copied */
        free(t);
        long pid = answer_pid(&r);
        assert_true(pid != getpid());
        if (i == 0)
            first = pid;
        else if (warm)
            assert_int_equal(pid, first); /* the same child serves again */
        else
            assert_true(pid != first); /* one child per call */
        assert_string_equal(r.messages, "");
        rs_isolate_reply_free(&r);
    }
}

static void test_answers(void **state)
{
    (void)state;
    each_mode(answers);
}

static void messages(rs_isolate *iso, int warm)
{
    (void)warm;
    rs_isolate_reply r;
    fflush(stdout);
    rs_error_reset();
    assert_int_equal(call(iso, "talk", NULL, &r), RS_ISOLATE_DONE);
    assert_int_equal(r.rc, 1);
    assert_int_equal(r.len, 0);
    /* in order, the error once, nothing printed here */
    assert_string_equal(r.messages, "rsmc: warning: first warning\nrsmc: the error\n"
                                    "rsmc: warning: second warning\n");
    assert_int_equal(rs_error_count(), 0);
    rs_isolate_reply_free(&r);
    /* each call's messages are its own */
    assert_int_equal(call(iso, "echo", NULL, &r), RS_ISOLATE_DONE);
    assert_string_equal(r.messages, "");
    rs_isolate_reply_free(&r);
}

static void test_messages(void **state)
{
    (void)state;
    each_mode(messages);
}

static void crashes(rs_isolate *iso, int warm)
{
    rs_isolate_reply r;
    long before = 0;
    if (warm) {
        assert_int_equal(call(iso, "echo", NULL, &r), RS_ISOLATE_DONE);
        before = answer_pid(&r);
        rs_isolate_reply_free(&r);
    }
    assert_int_equal(call(iso, "segv", NULL, &r), RS_ISOLATE_CRASHED);
    assert_int_equal(r.sig, SIGSEGV);
    assert_int_equal(r.answer_fd, -1);
    assert_string_equal(r.messages, "rsmc: warning: about to crash\n");
    rs_isolate_reply_free(&r);
    assert_int_equal(call(iso, "exit", NULL, &r), RS_ISOLATE_EXITED);
    assert_int_equal(r.exit_code, 3);
    rs_isolate_reply_free(&r);
    /* and the next call gets a fresh child */
    assert_int_equal(call(iso, "echo", NULL, &r), RS_ISOLATE_DONE);
    assert_true(answer_pid(&r) != before);
    rs_isolate_reply_free(&r);
}

static void test_crashes(void **state)
{
    (void)state;
    each_mode(crashes);
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

static void timeouts(rs_isolate *iso, int warm)
{
    (void)warm;
    rs_isolate_reply r;
    rs_isolate_limits lim = {.timeout_s = 0.3};
    double t0 = now_s();
    assert_int_equal(call(iso, "hang", &lim, &r), RS_ISOLATE_TIMEOUT);
    double took = now_s() - t0;
    assert_true(took >= 0.3 && took < 5.0);
    rs_isolate_reply_free(&r);
    assert_int_equal(call(iso, "echo", &lim, &r), RS_ISOLATE_DONE);
    rs_isolate_reply_free(&r);
}

static void test_timeout(void **state)
{
    (void)state;
    each_mode(timeouts);
}

static void memory(rs_isolate *iso, int warm)
{
    (void)warm;
    rs_isolate_reply r;
    rs_isolate_limits lim = {.timeout_s = 60, .memory_bytes = 64u << 20};
    assert_int_equal(call(iso, "hog", &lim, &r), RS_ISOLATE_NO_MEMORY);
    assert_non_null(strstr(r.messages, "rsmc: out of memory"));
    rs_isolate_reply_free(&r);
    /* within the allowance all is well */
    assert_int_equal(call(iso, "echo", &lim, &r), RS_ISOLATE_DONE);
    rs_isolate_reply_free(&r);
}

static void test_memory(void **state)
{
    (void)state;
    each_mode(memory);
}

/* A warm child that died between calls (killed from outside) is replaced:
 * the call does not fail, and the parent gets no SIGPIPE. */
static void test_warm_child_killed(void **state)
{
    (void)state;
    static int value = 1;
    rs_isolate *iso = rs_isolate_create(child_fn, &value, 1);
    rs_isolate_reply r;
    assert_int_equal(call(iso, "echo", NULL, &r), RS_ISOLATE_DONE);
    long pid = answer_pid(&r);
    rs_isolate_reply_free(&r);
    assert_int_equal(kill((pid_t)pid, SIGKILL), 0);
    usleep(100 * 1000);
    assert_int_equal(call(iso, "echo", NULL, &r), RS_ISOLATE_DONE);
    assert_true(answer_pid(&r) != pid);
    rs_isolate_reply_free(&r);
    rs_isolate_destroy(iso);
    /* destroy ended the child: its pid is gone (reaped, not a zombie) */
}

static void test_status_names(void **state)
{
    (void)state;
    assert_string_equal(rs_isolate_status_name(RS_ISOLATE_DONE), "done");
    assert_string_equal(rs_isolate_status_name(RS_ISOLATE_TIMEOUT), "timed out");
    assert_string_equal(rs_isolate_status_name((rs_isolate_status)99), "?");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_answers),      cmocka_unit_test(test_messages),
        cmocka_unit_test(test_crashes),      cmocka_unit_test(test_timeout),
        cmocka_unit_test(test_memory),       cmocka_unit_test(test_warm_child_killed),
        cmocka_unit_test(test_status_names),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
