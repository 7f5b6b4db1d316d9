/* test_dynlib.c — dynlib's load on first use: a present library fills the
 * table (and only once, from several threads at once), a missing library
 * and a missing symbol each give one error line naming the library and
 * its Debian package, RS_ERR on every call, and no table pointer into a
 * closed library. `make tsan` runs this under ThreadSanitizer too. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "dynlib.h"
#include "util.h"

#include "capture.h"

/* libm: present wherever rsmc runs (rsmc links it too; dlopen shares it). */
static struct m_fns {
    __typeof__(cos) *cos;
    __typeof__(sqrt) *sqrt;
} M;
static const rs_dynsym m_syms[] = {RS_DYNSYM(struct m_fns, cos), RS_DYNSYM(struct m_fns, sqrt)};
RS_DYNLIB_LOADER(m_load, "libm.so.6", "libc6", "test_dynlib", m_syms, &M)

/* the same library, loaded by threads racing for the first call */
static struct m_fns M2;
RS_DYNLIB_LOADER(m2_load, "libm.so.6", "libc6", "test_dynlib", m_syms, &M2)

static struct absent_fns {
    void (*rsmc_absent_fn)(void);
} A;
static const rs_dynsym absent_syms[] = {RS_DYNSYM(struct absent_fns, rsmc_absent_fn)};
RS_DYNLIB_LOADER(absent_load, "librsmc-absent.so.0", "rsmc-absent-pkg", "test_dynlib", absent_syms, &A)

/* a present library without one of the functions (listed after one it has) */
static struct nosym_fns {
    __typeof__(cos) *cos;
    void (*rsmc_absent_fn)(void);
} N;
static const rs_dynsym nosym_syms[] = {RS_DYNSYM(struct nosym_fns, cos),
                                       RS_DYNSYM(struct nosym_fns, rsmc_absent_fn)};
RS_DYNLIB_LOADER(nosym_load, "libm.so.6", "libc6", "test_dynlib", nosym_syms, &N)

static void test_present(void **state)
{
    (void)state;
    assert_null(M.cos);
    assert_int_equal(m_load(), RS_OK);
    volatile double x = 0.25; /* not folded: the call goes through the table */
    assert_true(M.cos(x) == cos(x));
    assert_true(M.sqrt(x) == 0.5);
    __typeof__(cos) *first = M.cos;
    assert_int_equal(m_load(), RS_OK); /* a second call keeps the table */
    assert_ptr_equal(M.cos, first);
}

/* RS_ERR with one line matching both NEEDLES, on the first call and on a later one. */
static void expect_error(rs_result (*load)(void), const char *needle1, const char *needle2)
{
    for (int call = 0; call < 2; call++) {
        capture_begin_own();
        rs_result rc = load();
        char *err = capture_end();
        assert_int_equal(rc, RS_ERR);
        print_message("# %s", err);
        assert_non_null(strstr(err, needle1));
        assert_non_null(strstr(err, needle2));
        assert_non_null(strstr(err, "(needed by test_dynlib; "));
        assert_int_equal(strncmp(err, "rsmc: ", 6), 0);
        char *nl = strchr(err, '\n');
        assert_non_null(nl);
        assert_int_equal(nl[1], '\0'); /* one line */
        free(err);
    }
}

static void test_missing_library(void **state)
{
    (void)state;
    expect_error(absent_load, "librsmc-absent.so.0: cannot open shared object file",
                 "install the Debian package rsmc-absent-pkg");
    assert_null(A.rsmc_absent_fn);
}

static void test_missing_symbol(void **state)
{
    (void)state;
    expect_error(nosym_load, "libm.so.6: no function rsmc_absent_fn", "install the Debian package libc6");
    assert_null(N.cos); /* filled before the miss, cleared with the close */
    assert_null(N.rsmc_absent_fn);
}

enum { N_THREADS = 8 };
static pthread_barrier_t g_start;

static void *race(void *arg)
{
    (void)arg;
    pthread_barrier_wait(&g_start);
    int ok = m2_load() == RS_OK && M2.sqrt && M2.sqrt(9.0) == 3.0;
    return ok ? arg : NULL;
}

static void test_threads(void **state)
{
    (void)state;
    static int tag;
    pthread_t th[N_THREADS];
    assert_int_equal(pthread_barrier_init(&g_start, NULL, N_THREADS), 0);
    for (int i = 0; i < N_THREADS; i++)
        assert_int_equal(pthread_create(&th[i], NULL, race, &tag), 0);
    int n_ok = 0;
    for (int i = 0; i < N_THREADS; i++) {
        void *r = NULL;
        pthread_join(th[i], &r);
        n_ok += r == &tag;
    }
    pthread_barrier_destroy(&g_start);
    assert_int_equal(n_ok, N_THREADS);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_present),
        cmocka_unit_test(test_missing_library),
        cmocka_unit_test(test_missing_symbol),
        cmocka_unit_test(test_threads),
    };
    return cmocka_run_group_tests(tests, capture_setup, capture_teardown);
}
