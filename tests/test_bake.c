/* test_bake.c — Poisson sets, CSV point sets, weights, SSAO kernel and noise. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "bake.h"
#include "util.h"
#include "variant.h"

static char tmpdir[256];
static char datadir[1024];

static int setup(void **state)
{
    (void)state;
    /* fixtures: $ROOT/tests/data, else next to this source file */
    const char *root = getenv("ROOT");
    if (root)
        snprintf(datadir, sizeof datadir, "%s/tests/data", root);
    else {
        char *d = rs_dirname(__FILE__);
        snprintf(datadir, sizeof datadir, "%s/data", d);
        free(d);
    }
    snprintf(tmpdir, sizeof tmpdir, "%s/rsmc-bake-XXXXXX", getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp");
    return mkdtemp(tmpdir) ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    rs_remove_tree(tmpdir);
    return 0;
}

static char *data_path(const char *name)
{
    return rs_path_join(datadir, name);
}

#include "capture.h"

static void capture_begin(void)
{
    capture_begin_in(tmpdir);
}

static void check_inside(const rs_pointset *ps)
{
    for (int i = 0; i < ps->n; i++) {
        double x = ps->xy[2 * i], y = ps->xy[2 * i + 1];
        assert_true(x * x + y * y <= 1.0);
    }
}

/* Recomputes the figures independently from the float values. */
static void check_figures(const rs_pointset *ps)
{
    double dmin = INFINITY, maxr = 0;
    for (int i = 0; i < ps->n; i++) {
        double x = ps->xy[2 * i], y = ps->xy[2 * i + 1];
        maxr = fmax(maxr, hypot(x, y));
        for (int j = 0; j < i; j++)
            dmin = fmin(dmin, hypot(x - ps->xy[2 * j], y - ps->xy[2 * j + 1]));
    }
    assert_true(fabs(ps->max_r - maxr) < 1e-12);
    if (ps->n >= 2) {
        assert_true(fabs(ps->d_min - dmin) < 1e-12);
        double c = sqrt(2 * M_PI / (sqrt(3.0) * ps->n));
        assert_true(fabs(ps->rho - dmin / (c / (1 - c / 2))) < 1e-12);
    }
}

/* ---- Poisson ---- */

static void test_dhex(void **state)
{
    (void)state;
    /* c = sqrt(2 pi / (sqrt 3 * 400)) = 0.0952381..., d_hex = c / (1 - c/2) = 0.1 */
    assert_true(fabs(rs_poisson_dhex(400) - 0.1) < 1e-3);
    double c = sqrt(2 * M_PI / (sqrt(3.0) * 151));
    assert_true(fabs(rs_poisson_dhex(151) - c / (1 - c / 2)) < 1e-15);
}

static void test_poisson_quality(void **state)
{
    (void)state;
    static const int ns[] = {8, 16, 33, 64, 151, 400};
    static const uint32_t seeds[] = {1, 2, 3, 1002, 12345};
    printf("# N     seed  rho     d_min     max_r   ms\n");
    for (size_t a = 0; a < RS_COUNT(ns); a++) {
        for (size_t b = 0; b < RS_COUNT(seeds); b++) {
            rs_pointset ps;
            double t0 = rs_now();
            assert_int_equal(rs_poisson_generate(ns[a], seeds[b], &ps), RS_OK);
            double ms = (rs_now() - t0) * 1000;
            printf("# %-5d %-5u %.4f  %.6f  %.4f  %.1f\n", ns[a], (unsigned)seeds[b], ps.rho, ps.d_min,
                   ps.max_r, ms);
            assert_int_equal(ps.n, ns[a]);
            assert_string_equal(ps.source, "generated");
            check_inside(&ps);
            check_figures(&ps);
            assert_true(ps.rho >= 0.70);
            assert_true(ps.max_r >= 0.9);
            assert_true(ps.max_r <= 1.0);
            rs_pointset_free(&ps);
        }
    }
}

static void test_poisson_sorted_by_radius(void **state)
{
    (void)state;
    rs_pointset ps;
    assert_int_equal(rs_poisson_generate(151, 1, &ps), RS_OK);
    for (int i = 1; i < ps.n; i++) {
        double r0 = hypot(ps.xy[2 * i - 2], ps.xy[2 * i - 1]);
        double r1 = hypot(ps.xy[2 * i], ps.xy[2 * i + 1]);
        assert_true(r0 <= r1 + 1e-15);
    }
    rs_pointset_free(&ps);
}

static void test_poisson_deterministic(void **state)
{
    (void)state;
    rs_pointset a, b, c;
    assert_int_equal(rs_poisson_generate(151, 1, &a), RS_OK);
    assert_int_equal(rs_poisson_generate(151, 1, &b), RS_OK);
    assert_int_equal(rs_poisson_generate(151, 2, &c), RS_OK);
    assert_memory_equal(a.xy, b.xy, sizeof(float) * 2 * 151);
    assert_memory_equal(a.w, b.w, sizeof(float) * 151);
    assert_true(a.rho == b.rho);
    assert_true(memcmp(a.xy, c.xy, sizeof(float) * 2 * 151) != 0);
    rs_pointset_free(&a);
    rs_pointset_free(&b);
    rs_pointset_free(&c);
    /* small sets too (8 points: seeds differ at least by rotation) */
    assert_int_equal(rs_poisson_generate(8, 5, &a), RS_OK);
    assert_int_equal(rs_poisson_generate(8, 6, &b), RS_OK);
    assert_true(memcmp(a.xy, b.xy, sizeof(float) * 16) != 0);
    rs_pointset_free(&a);
    rs_pointset_free(&b);
    /* the process-wide memo hands out what a fresh computation gives */
    assert_int_equal(rs_poisson_generate(151, 1, &a), RS_OK);
    assert_int_equal(rs_poisson_generate_fresh(151, 1, &b), RS_OK);
    assert_memory_equal(a.xy, b.xy, sizeof(float) * 2 * 151);
    assert_memory_equal(a.w, b.w, sizeof(float) * 151);
    assert_true(a.rho == b.rho && a.d_min == b.d_min && a.seed == b.seed);
    rs_pointset_free(&a);
    rs_pointset_free(&b);
}

/* Every count works (any quality), quickly. Sparse above 64 to keep the
 * suite short (the full 1..1024 sweep takes a few seconds). */
static void test_poisson_all_counts(void **state)
{
    (void)state;
    double t0 = rs_now(), worst = INFINITY;
    int worst_n = 0, sets = 0;
    for (int n = 1; n <= 1024; n += n < 64 ? 1 : 37) {
        int m = n > 1000 ? 1024 : n;
        rs_pointset ps;
        assert_int_equal(rs_poisson_generate(m, 7, &ps), RS_OK);
        assert_int_equal(ps.n, m);
        check_inside(&ps);
        if (m >= 8 && ps.rho < worst) {
            worst = ps.rho;
            worst_n = m;
        }
        if (m == 1) {
            assert_true(ps.xy[0] == 0 && ps.xy[1] == 0);
            assert_true(ps.rho == 0 && ps.d_min == 0);
        } else {
            assert_true(ps.d_min > 0);
        }
        rs_pointset_free(&ps);
        sets++;
        if (m == 1024)
            break;
    }
    printf("# %d sets in %.2f s, worst rho for N >= 8: %.4f (N = %d)\n", sets, rs_now() - t0, worst, worst_n);
    assert_true(worst >= 0.6);
    rs_pointset ps;
    capture_begin();
    int rc = rs_poisson_generate(0, 1, &ps);
    char *m = capture_end();
    assert_int_equal(rc, RS_ERR);
    assert_non_null(strstr(m, "n=0: out of range, want 1..1024"));
    free(m);
    rs_error_reset();
    capture_begin();
    rc = rs_poisson_generate(1025, 1, &ps);
    free(capture_end());
    assert_int_equal(rc, RS_ERR);
}

/* ---- weights ---- */

static void test_weights(void **state)
{
    (void)state;
    rs_pointset ps;
    assert_int_equal(rs_poisson_generate(151, 1, &ps), RS_OK);
    double sum = 0;
    for (int i = 0; i < ps.n; i++) {
        assert_true(ps.w[i] == 1.0f / 151.0f || fabs(ps.w[i] - 1.0 / 151) < 1e-9);
        sum += ps.w[i];
    }
    assert_true(fabs(sum - 1) < 1e-5);

    rs_pointset_weights(&ps, RS_WEIGHT_PAPER);
    sum = 0;
    double r2sum = 0;
    for (int i = 0; i < ps.n; i++) {
        sum += ps.w[i];
        r2sum += (double)ps.xy[2 * i] * ps.xy[2 * i] + (double)ps.xy[2 * i + 1] * ps.xy[2 * i + 1];
    }
    assert_true(fabs(sum - 1) < 1e-5);
    int saw_uneven = 0;
    for (int i = 0; i < ps.n; i++) {
        double r2 = (double)ps.xy[2 * i] * ps.xy[2 * i] + (double)ps.xy[2 * i + 1] * ps.xy[2 * i + 1];
        assert_true(fabs(ps.w[i] - r2 / r2sum) < 1e-7); /* |xi|^2, not xi.x^2 */
        if (fabs(ps.w[i] - 1.0 / ps.n) > 1e-3)
            saw_uneven = 1;
    }
    assert_true(saw_uneven);
    /* weights grow with radius (points are sorted by radius) */
    assert_true(ps.w[0] < ps.w[ps.n - 1]);
    rs_pointset_weights(&ps, RS_WEIGHT_UNIFORM);
    for (int i = 0; i < ps.n; i++)
        assert_true(fabs(ps.w[i] - 1.0 / 151) < 1e-9);
    rs_pointset_free(&ps);

    /* a single centre point: |xi|^2 sums to 0, paper falls back to 1/n */
    assert_int_equal(rs_poisson_generate(1, 1, &ps), RS_OK);
    rs_pointset_weights(&ps, RS_WEIGHT_PAPER);
    assert_true(ps.w[0] == 1.0f);
    rs_pointset_free(&ps);
}

/* ---- CSV ---- */

static void test_csv_good(void **state)
{
    (void)state;
    char *p = data_path("points_good.csv");
    rs_pointset ps;
    assert_int_equal(rs_pointset_load_csv(p, &ps), RS_OK);
    assert_int_equal(ps.n, 5);
    assert_true(ps.xy[0] == 0.0f && ps.xy[1] == 0.0f);
    assert_true(ps.xy[2] == 0.5f && ps.xy[3] == -0.25f);
    assert_true(ps.xy[4] == 1.0f && ps.xy[5] == 0.0f);
    assert_true(ps.xy[6] == -0.6f && ps.xy[7] == 0.8f);
    assert_true(ps.xy[8] == 0.0f && ps.xy[9] == -1.0f);
    assert_string_equal(ps.source, p);
    assert_true(fabs(ps.max_r - 1.0) < 1e-6);
    check_figures(&ps);
    assert_true(fabs(ps.w[0] - 0.2) < 1e-7);
    rs_pointset_free(&ps);
    free(p);
}

static void test_csv_print_round_trip(void **state)
{
    (void)state;
    rs_pointset a, b;
    assert_int_equal(rs_poisson_generate(33, 9, &a), RS_OK);
    char *path = rs_path_join(tmpdir, "p33.csv");
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    rs_pointset_print_csv(&a, f);
    fclose(f);
    size_t len;
    char *text = rs_read_file(path, &len);
    assert_true(strncmp(text, "# n=33 seed=9 generated\n# rho=", 30) == 0);
    free(text);
    assert_int_equal(rs_pointset_load_csv(path, &b), RS_OK);
    assert_int_equal(b.n, 33);
    assert_memory_equal(a.xy, b.xy, sizeof(float) * 66); /* exact */
    assert_true(a.rho == b.rho);
    rs_pointset_free(&a);
    rs_pointset_free(&b);
    free(path);
}

static void expect_csv_error(const char *name, const char *want_tail)
{
    char *p = data_path(name);
    rs_pointset ps;
    capture_begin();
    int rc = rs_pointset_load_csv(p, &ps);
    char *m = capture_end();
    char want[1400];
    snprintf(want, sizeof want, "%s%s", p, want_tail);
    if (rc != RS_ERR || !strstr(m, want))
        printf("# got [%s] want [%s]\n", m, want);
    assert_int_equal(rc, RS_ERR);
    assert_non_null(strstr(m, want));
    assert_ptr_equal(strchr(m, '\n'), m + strlen(m) - 1);
    assert_null(ps.xy);
    assert_int_equal(ps.n, 0);
    free(m);
    free(p);
}

static void test_csv_bad(void **state)
{
    (void)state;
    expect_csv_error("points_outside.csv", ":3: '1.01,0': outside the unit disk");
    expect_csv_error("points_nan.csv", ":2: 'nan,0.1': x is not a finite number");
    expect_csv_error("points_junk.csv", ":2: '0.1,0.2x': y is not a finite number");
    expect_csv_error("points_columns.csv", ":2: '0.1,0.2,0.3': want 2 columns x,y");
    expect_csv_error("points_empty.csv", ": no points, want 1..1024");
    expect_csv_error("points_toomany.csv", ":1026: too many points, want 1..1024");
    expect_csv_error("points_missing.csv", ": cannot read: No such file or directory");
}

/* ---- SSAO ---- */

static void test_kernel_and_noise(void **state)
{
    (void)state;
    rs_variant v;
    rs_variant_defaults(&v);
    rs_bake a, b;
    assert_int_equal(rs_bake_build(&v, &a), RS_OK);
    assert_int_equal(a.kernel_n, 48);
    double first = 0, last = 0;
    int q = a.kernel_n / 4;
    for (int i = 0; i < a.kernel_n; i++) {
        const float *k = &a.kernel[3 * i];
        double len = sqrt((double)k[0] * k[0] + (double)k[1] * k[1] + (double)k[2] * k[2]);
        assert_true(k[2] > 0);
        assert_true(len <= 1.0);
        /* the scale bounds of SPEC §3: |k_i| <= mix(0.1, 1, (i/K)^2) */
        double t = (double)i / a.kernel_n;
        assert_true(len <= (0.1 + 0.9 * t * t) * (1 + 1e-6));
        if (i < q)
            first += len;
        if (i >= a.kernel_n - q)
            last += len;
    }
    assert_true(last > first);
    assert_int_equal(a.noise_m, 4);
    for (int i = 0; i < 16; i++) {
        double len = hypot(a.noise[2 * i], a.noise[2 * i + 1]);
        assert_true(fabs(len - 1) < 1e-6);
    }
    assert_int_equal(rs_bake_build(&v, &b), RS_OK);
    assert_memory_equal(a.kernel, b.kernel, sizeof(float) * 3 * 48);
    assert_memory_equal(a.noise, b.noise, sizeof(float) * 2 * 16);
    rs_bake_free(&b);

    /* another seed, another kernel; another size keeps the noise */
    assert_int_equal(rs_variant_set_kv(&v, "ssao.kernel=256", NULL), RS_OK);
    assert_int_equal(rs_bake_build(&v, &b), RS_OK);
    assert_int_equal(b.kernel_n, 256);
    assert_memory_equal(a.noise, b.noise, sizeof(float) * 2 * 16);
    for (int i = 0; i < b.kernel_n; i++)
        assert_true(b.kernel[3 * i + 2] > 0);
    rs_bake_free(&b);
    assert_int_equal(rs_variant_set_kv(&v, "ssao.kernel=48", NULL), RS_OK);
    assert_int_equal(rs_variant_set_kv(&v, "ssao.seed=4", NULL), RS_OK);
    assert_int_equal(rs_variant_set_kv(&v, "ssao.noise=1", NULL), RS_OK);
    assert_int_equal(rs_bake_build(&v, &b), RS_OK);
    assert_true(memcmp(a.kernel, b.kernel, sizeof(float) * 3 * 48) != 0);
    assert_int_equal(b.noise_m, 1);
    assert_true(fabs(hypot(b.noise[0], b.noise[1]) - 1) < 1e-6);
    rs_bake_free(&b);
    rs_bake_free(&a);
}

/* ---- the whole bake ---- */

static void test_bake_build(void **state)
{
    (void)state;
    rs_variant v;
    rs_variant_defaults(&v);
    rs_bake b;
    assert_int_equal(rs_bake_build(&v, &b), RS_OK);
    assert_int_equal(b.rsm.n, 151);
    assert_int_equal(b.pcss.n, 33);
    assert_int_equal(b.blocker.n, 33);
    assert_true(b.rsm.rho >= 0.70 && b.pcss.rho >= 0.70 && b.blocker.rho >= 0.70);
    /* rsm: paper weights; pcss: uniform; blocker: its own seed (2 + 1000) */
    double r2sum = 0;
    for (int i = 0; i < 151; i++)
        r2sum +=
            (double)b.rsm.xy[2 * i] * b.rsm.xy[2 * i] + (double)b.rsm.xy[2 * i + 1] * b.rsm.xy[2 * i + 1];
    double r2 = (double)b.rsm.xy[300] * b.rsm.xy[300] + (double)b.rsm.xy[301] * b.rsm.xy[301];
    assert_true(fabs(b.rsm.w[150] - r2 / r2sum) < 1e-7);
    assert_true(fabs(b.pcss.w[0] - 1.0 / 33) < 1e-9);
    assert_true(memcmp(b.pcss.xy, b.blocker.xy, sizeof(float) * 66) != 0);
    rs_pointset g;
    assert_int_equal(rs_poisson_generate(33, 1002, &g), RS_OK);
    assert_memory_equal(g.xy, b.blocker.xy, sizeof(float) * 66);
    rs_pointset_free(&g);
    assert_int_equal(rs_poisson_generate(151, 1, &g), RS_OK);
    assert_memory_equal(g.xy, b.rsm.xy, sizeof(float) * 302);
    rs_pointset_free(&g);
    rs_bake_free(&b);

    /* a CSV file decides the count; uniform weighting applies to it */
    char *p = data_path("points_good.csv");
    assert_int_equal(rs_variant_set(&v, "rsm.points", p, NULL), RS_OK);
    assert_int_equal(rs_variant_set(&v, "rsm.weighting", "uniform", NULL), RS_OK);
    assert_int_equal(rs_variant_set(&v, "pcss.blocker_points", p, NULL), RS_OK);
    assert_int_equal(rs_bake_build(&v, &b), RS_OK);
    assert_int_equal(b.rsm.n, 5);
    assert_int_equal(b.blocker.n, 5);
    assert_int_equal(b.pcss.n, 33);
    assert_string_equal(b.rsm.source, p);
    assert_true(fabs(b.rsm.w[3] - 0.2) < 1e-7);
    rs_bake_free(&b);
    free(p);

    p = data_path("points_nan.csv");
    assert_int_equal(rs_variant_set(&v, "pcss.points", p, NULL), RS_OK);
    capture_begin();
    int rc = rs_bake_build(&v, &b);
    char *m = capture_end();
    assert_int_equal(rc, RS_ERR);
    assert_non_null(strstr(m, "points_nan.csv:2:"));
    assert_null(b.rsm.xy); /* freed on error */
    free(m);
    free(p);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_dhex),
        cmocka_unit_test(test_poisson_quality),
        cmocka_unit_test(test_poisson_sorted_by_radius),
        cmocka_unit_test(test_poisson_deterministic),
        cmocka_unit_test(test_poisson_all_counts),
        cmocka_unit_test(test_weights),
        cmocka_unit_test(test_csv_good),
        cmocka_unit_test(test_csv_print_round_trip),
        cmocka_unit_test(test_csv_bad),
        cmocka_unit_test(test_kernel_and_noise),
        cmocka_unit_test(test_bake_build),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
