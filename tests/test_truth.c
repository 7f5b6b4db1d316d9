/* test_truth.c — the ray-traced truth (src/truth.h) against closed forms:
 * a uniformly lit rectangle seen from a point facing it (parallel) and from
 * a point on a plane perpendicular to it. With cosine-weighted directions
 * a sample hits the rectangle with probability F (the point-to-rectangle
 * form factor), so each sample is rho E_L cos_L or 0, and
 *   E = rho E_L cos_L F,  var(one sample) = (rho E_L cos_L)^2 F (1 - F),
 * which gives the exact noise the estimate must show (the convergence
 * checks). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "scene.h"
#include "truth.h"
#include "util.h"

static const float RHO[3] = {0.5f, 0.25f, 0.75f}, EL[3] = {1.0f, 2.0f, 3.0f};

/* DIR/rect.obj (two triangles P0 P1 P2 P3 with material "m"), rect.mtl
 * and rect.ini with the light travelling along D. */
static void write_scene(const char *dir, const float p[4][3], const float d[3], char *ini, size_t cap)
{
    char path[512];
    snprintf(path, sizeof(path), "%s/rect.mtl", dir);
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fprintf(f, "newmtl m\nKd %g %g %g\n", RHO[0], RHO[1], RHO[2]);
    fclose(f);
    snprintf(path, sizeof(path), "%s/rect.obj", dir);
    f = fopen(path, "w");
    assert_non_null(f);
    fprintf(f, "mtllib rect.mtl\nusemtl m\n");
    for (int i = 0; i < 4; i++)
        fprintf(f, "v %.9g %.9g %.9g\n", p[i][0], p[i][1], p[i][2]);
    fprintf(f, "f 1 2 3\nf 1 3 4\n");
    fclose(f);
    snprintf(ini, cap, "%s/rect.ini", dir);
    f = fopen(ini, "w");
    assert_non_null(f);
    fprintf(f, "[model]\npath = rect.obj\n[light]\ndirection = %g %g %g\ncolor = %g %g %g\n", d[0], d[1], d[2],
            EL[0], EL[1], EL[2]);
    fclose(f);
}

typedef struct fixture {
    char dir[256];
    rs_scene s;
    rs_truth_scene *t;
    float cos_l; /* n_y . L' of the rectangle's lit side */
} fixture;

static void fixture_open(fixture *fx, const float p[4][3], const float d[3], const float lit_normal[3])
{
    snprintf(fx->dir, sizeof(fx->dir), "%s/rsmc-truth-XXXXXX", getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp");
    assert_non_null(mkdtemp(fx->dir));
    char ini[512];
    write_scene(fx->dir, p, d, ini, sizeof(ini));
    assert_int_equal(rs_scene_load(ini, &fx->s), RS_OK);
    assert_int_equal(rs_truth_build(&fx->s, &fx->t), RS_OK);
    const float *ld = fx->s.light_dir; /* normalized on load */
    fx->cos_l = -(lit_normal[0] * ld[0] + lit_normal[1] * ld[1] + lit_normal[2] * ld[2]);
    assert_true(fx->cos_l > 0.1f);
}

static void fixture_close(fixture *fx)
{
    rs_truth_free(fx->t);
    rs_scene_free(&fx->s);
    assert_int_equal(rs_remove_tree(fx->dir), RS_OK);
}

/* Point below the corner of an a x b rectangle at height c, both facing. */
static double ff_parallel(double a, double b, double c)
{
    const double A = a / c, B = b / c, sa = sqrt(1 + A * A), sb = sqrt(1 + B * B);
    return (A / sa * atan(B / sa) + B / sb * atan(A / sb)) / (2 * M_PI);
}

/* Point on a plane, in line with the edge of a rectangle w wide (along the
 * plane) and h high (perpendicular to it), standing at distance c. */
static double ff_perpendicular(double w, double h, double c)
{
    const double X = h / w, Y = c / w, r = sqrt(X * X + Y * Y);
    return (atan(1 / Y) - Y / r * atan(1 / r)) / (2 * M_PI);
}

/* The mean of K independent estimates (streams 0..K-1) at X, N with SPP
 * samples, and their rms relative error against WANT (channel 0). */
static void estimates(const fixture *fx, const float x[3], const float n[3], int spp, uint64_t seed, int k,
                      const double want[3], double mean[3], double *rms_rel)
{
    rs_truth_opts o = {.spp = spp, .seed = seed};
    double se = 0;
    mean[0] = mean[1] = mean[2] = 0;
    for (int i = 0; i < k; i++) {
        float e[3];
        rs_truth_irradiance(fx->t, x, n, &o, (uint64_t)i, e);
        for (int c = 0; c < 3; c++)
            mean[c] += e[c] / k;
        se += pow((e[0] - want[0]) / want[0], 2);
    }
    *rms_rel = sqrt(se / k);
}

/* The expected rms relative error of one estimate of SPP samples. */
static double bernoulli_rel(double F, int spp)
{
    return sqrt((1 - F) / (F * spp));
}

static void check_closed_form(const fixture *fx, const float x[3], const float n[3], double F)
{
    double want[3], mean[3], rms;
    for (int c = 0; c < 3; c++)
        want[c] = RHO[c] * EL[c] * fx->cos_l * F;
    /* one estimate of 2^16 samples: within 4 sigma of the closed form */
    estimates(fx, x, n, 1 << 16, 1, 1, want, mean, &rms);
    const double sigma = bernoulli_rel(F, 1 << 16);
    print_message("# F = %.6f: E = %.6f, closed form %.6f (rel %.2e, sigma %.2e)\n", F, mean[0], want[0],
                  mean[0] / want[0] - 1, sigma);
    for (int c = 0; c < 3; c++)
        assert_true(fabs(mean[c] / want[c] - 1) < 4 * sigma);
}

static const float N_UP[3] = {0, 0, 1}, ORIGIN[3] = {0, 0, 0};

static void parallel_fixture(fixture *fx)
{
    const float p[4][3] = {{0, 0, 0.9f}, {0.7f, 0, 0.9f}, {0.7f, 1.3f, 0.9f}, {0, 1.3f, 0.9f}};
    const float d[3] = {0.3f, 0.2f, 1.0f}, lit[3] = {0, 0, -1}; /* lit from below, facing the point */
    fixture_open(fx, p, d, lit);
}

static void test_parallel_rectangle(void **state)
{
    fixture fx;
    parallel_fixture(&fx);
    check_closed_form(&fx, ORIGIN, N_UP, ff_parallel(0.7, 1.3, 0.9));
    fixture_close(&fx);
}

static void test_perpendicular_rectangle(void **state)
{
    const float p[4][3] = {{0.8f, 0, 0}, {0.8f, 1.1f, 0}, {0.8f, 1.1f, 0.6f}, {0.8f, 0, 0.6f}};
    const float d[3] = {1.0f, 0.1f, 0.3f}, lit[3] = {-1, 0, 0}; /* the light hits the side facing the point */
    fixture fx;
    fixture_open(&fx, p, d, lit);
    check_closed_form(&fx, ORIGIN, N_UP, ff_perpendicular(1.1, 0.6, 0.8));
    fixture_close(&fx);
}

/* The error halves when spp goes up 4x, and is the Bernoulli noise: the
 * estimator is unbiased with exactly the variance it should have. */
static void test_convergence(void **state)
{
    fixture fx;
    parallel_fixture(&fx);
    const double F = ff_parallel(0.7, 1.3, 0.9);
    double want[3], mean[3], r64, r256;
    for (int c = 0; c < 3; c++)
        want[c] = RHO[c] * EL[c] * fx.cos_l * F;
    estimates(&fx, ORIGIN, N_UP, 64, 1, 400, want, mean, &r64);
    estimates(&fx, ORIGIN, N_UP, 256, 1, 400, want, mean, &r256);
    print_message("# rms rel error: 64 spp %.4f (expected %.4f), 256 spp %.4f (%.4f), ratio %.3f\n", r64,
                  bernoulli_rel(F, 64), r256, bernoulli_rel(F, 256), r64 / r256);
    assert_true(r64 / r256 > 1.7 && r64 / r256 < 2.3);
    assert_true(fabs(r256 / bernoulli_rel(F, 256) - 1) < 0.15);
    fixture_close(&fx);
}

/* Two seeds agree within their noise; one seed is deterministic. */
static void test_seeds(void **state)
{
    fixture fx;
    parallel_fixture(&fx);
    const double F = ff_parallel(0.7, 1.3, 0.9);
    double want[3], m1[3], m2[3], m1b[3], r;
    for (int c = 0; c < 3; c++)
        want[c] = RHO[c] * EL[c] * fx.cos_l * F;
    estimates(&fx, ORIGIN, N_UP, 256, 1, 200, want, m1, &r);
    estimates(&fx, ORIGIN, N_UP, 256, 2, 200, want, m2, &r);
    estimates(&fx, ORIGIN, N_UP, 256, 1, 200, want, m1b, &r);
    const double sigma_mean = bernoulli_rel(F, 256 * 200);
    print_message("# seed 1 %.6f, seed 2 %.6f: rel diff %.2e (sigma of a mean %.2e)\n", m1[0], m2[0],
                  m2[0] / m1[0] - 1, sigma_mean);
    assert_true(m1[0] != m2[0]);
    assert_true(fabs(m2[0] / m1[0] - 1) < 4 * sqrt(2.0) * sigma_mean);
    assert_memory_equal(m1, m1b, sizeof(m1));
    fixture_close(&fx);
}

/* A point facing away from the rectangle, and one with the rectangle's
 * unlit side towards it, get nothing. */
static void test_facing(void **state)
{
    fixture fx;
    parallel_fixture(&fx);
    rs_truth_opts o = {.spp = 256, .seed = 1};
    const float down[3] = {0, 0, -1}, above[3] = {0.3f, 0.5f, 2.0f};
    float e[3];
    rs_truth_irradiance(fx.t, ORIGIN, down, &o, 0, e);
    assert_true(e[0] == 0 && e[1] == 0 && e[2] == 0);
    rs_truth_irradiance(fx.t, above, down, &o, 0, e); /* sees the rectangle's dark top */
    assert_true(e[0] == 0 && e[1] == 0 && e[2] == 0);
    fixture_close(&fx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_parallel_rectangle), cmocka_unit_test(test_perpendicular_rectangle),
        cmocka_unit_test(test_convergence),        cmocka_unit_test(test_seeds),
        cmocka_unit_test(test_facing),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
