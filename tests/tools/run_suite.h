/* run_suite.h — the `rsmc run` semantic test suite for any backend, in
 * process: generate small variants, render the Cornell box at 160x160 with
 * a 256^2 RSM, and check what the passes compute (run_checks.h). Measured
 * values are printed with each check. A backend's test file is:
 *
 *     #include "tools/run_suite.h"
 *     int main(void)
 *     {
 *         const struct CMUnitTest tests[] = {RC_SUITE("vk")};
 *         return cmocka_run_group_tests_name("run_vk", tests, rc_suite_setup, rc_suite_teardown);
 *     }
 *
 * Each test's state is the backend name. Header-only: include it once. */
#ifndef RSMC_RUN_SUITE_H
#define RSMC_RUN_SUITE_H

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <unistd.h>

#include <cmocka.h>

#include "run_checks.h"

static char g_tmp[1024];
static char g_scene[2048];
static char g_bleed[2][2048]; /* the box lit through the red (0) or green (1) wall's side */
static char g_sh[3][2048];    /* default, rsm off, pcss off */
static rt_manifest g_m; /* of g_sh[0]: the pass list the checks iterate */

static const char *scenes_dir(void)
{
    const char *s = getenv("RSMC_SCENES");
    return s && *s ? s : "../shared/scenes";
}

static char *tmp_path(const char *name)
{
    static char buf[8][2048];
    static int k;
    char *p = buf[k++ % 8];
    snprintf(p, 2048, "%s/%s", g_tmp, name);
    return p;
}

/* Renders SCENE with shaders SH on BACKEND into TMP/NAME once. */
static const char *render_scene(const char *backend, int sh, const char *scene, const char *name)
{
    char *out = tmp_path(name);
    if (rs_is_dir(out))
        return out;
    int rc = rc_call(run_main, "run", "--shaders", g_sh[sh], "--backend", backend, scene, "-W", "160", "-H",
                     "160", "-o", out, (const char *)NULL);
    if (rc != 0)
        fail_msg("rsmc run --backend %s --shaders %s %s: exit %d", backend, g_sh[sh], scene, rc);
    return out;
}

static const char *render(const char *backend, int sh, const char *name)
{
    return render_scene(backend, sh, g_scene, name);
}

/* The Cornell box with the light entering over one side wall so that it
 * lights the inside of the opposite coloured wall: light travelling -x
 * lights the red wall (x = -1), +x the green one. */
static int write_bleed_scene(const char *path, const char *model, float dir_x)
{
    FILE *f = fopen(path, "w");
    if (!f)
        return -1;
    fprintf(f,
            "[model]\npath = %s\nhide = ceiling light\n"
            "[camera]\neye = 0 1 3.9\ntarget = 0 1 0\nup = 0 1 0\nfov = 40\nnear = 0.1\nfar = 20\n"
            "[light]\ndirection = %g -1 0.15\ncolor = 3 3 3\n",
            model, dir_x);
    return fclose(f);
}

static int rc_suite_setup(void **state)
{
    snprintf(g_tmp, sizeof g_tmp, "%s/rsmc-run-suite.XXXXXX", getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp");
    if (!mkdtemp(g_tmp))
        return -1;
    /* The repo's Cornell box scene if it is there, else the same framing here. */
    char model[2048], cwd[1024];
    if (!getcwd(cwd, sizeof cwd))
        return -1;
    if (rs_file_exists("scenes/cornell-box/CornellBox-Original.obj"))
        snprintf(model, sizeof model, "%s/scenes/cornell-box/CornellBox-Original.obj", cwd);
    else
        snprintf(model, sizeof model, "%s/cornell-box-original/CornellBox-Original.obj", scenes_dir());
    if (rs_file_exists("scenes/cornell-box/cornell.ini")) {
        snprintf(g_scene, sizeof g_scene, "scenes/cornell-box/cornell.ini");
    } else {
        snprintf(g_scene, sizeof g_scene, "%s/cornell.ini", g_tmp);
        if (write_bleed_scene(g_scene, model, -0.4f))
            return -1;
    }
    for (int i = 0; i < 2; i++) {
        snprintf(g_bleed[i], sizeof g_bleed[i], "%s/bleed%d.ini", g_tmp, i);
        if (write_bleed_scene(g_bleed[i], model, i ? 0.4f : -0.4f))
            return -1;
    }
    const char *sets[3] = {"rsm.enabled=true", "rsm.enabled=false", "pcss.mode=off"};
    for (int i = 0; i < 3; i++) {
        snprintf(g_sh[i], sizeof g_sh[i], "%s/sh%d", g_tmp, i);
        /* bias_min doubled from 0.0015: the default is for a 1024^2 RSM; at 256^2 a light-space
         * texel spans more depth than 0.0015 on the floor and the lit floor would show acne */
        if (rc_call(gen_main, "gen", "--set", "rsm.size=256", "--set", "pcss.bias_min=0.003", "--set",
                    sets[i], "-o", g_sh[i], (const char *)NULL))
            return -1;
    }
    if (rt_manifest_load(g_sh[0], &g_m) != RS_OK)
        return -1;
    (void)state;
    return 0;
}

static int rc_suite_teardown(void **state)
{
    (void)state;
    rt_manifest_free(&g_m);
    if (!getenv("RSMC_KEEP"))
        rs_remove_tree(g_tmp);
    else
        fprintf(stderr, "# kept %s\n", g_tmp);
    return 0;
}

static const char *backend_of(void **state)
{
    return (const char *)*state;
}

static void t_normals_unit(void **state)
{
    const char *be = backend_of(state);
    char name[64];
    snprintf(name, sizeof name, "%s-base", be);
    int n = 0;
    double err = rc_normal_error(render(be, 0, name), &n);
    print_message("# %s: gbuffer normals: %d pixels, max | |n| - 1 | = %.5f\n", be, n, err);
    assert_true(n > 160 * 160 / 4);
    assert_true(err < 1e-2);
}

static void t_red_wall_albedo(void **state)
{
    const char *be = backend_of(state);
    char name[64];
    snprintf(name, sizeof name, "%s-base", be);
    const float kd[3] = {0.63f, 0.065f, 0.05f}; /* CornellBox-Original.mtl leftWall Kd */
    double mean[3];
    int n = 0;
    double err = rc_red_wall_albedo_error(render(be, 0, name), kd, mean, &n);
    print_message("# %s: red wall albedo: %d pixels, mean %.4f %.4f %.4f, max |albedo - Kd| = %.5f\n", be, n,
                  mean[0], mean[1], mean[2], err);
    assert_true(n > 100);
    assert_true(err < 2e-3);
}

static void t_rsm_bleeding(void **state)
{
    const char *be = backend_of(state);
    rc_bleed b[2];
    for (int i = 0; i < 2; i++) {
        char on[64], off[64];
        snprintf(on, sizeof on, "%s-bleed%d", be, i);
        snprintf(off, sizeof off, "%s-bleed%d-norsm", be, i);
        const char *ron = render_scene(be, 0, g_bleed[i], on), *roff = render_scene(be, 1, g_bleed[i], off);
        assert_int_equal(rc_color_bleed(ron, roff, &b[i]), RS_OK);
    }
    /* b[0]: red wall lit from inside; b[1]: green wall lit from inside */
    print_message(
        "# %s: RSM bleeding, white surfaces near the red wall (%d px, red wall lit): R-G %.4f -> %.4f "
        "(%+.4f); near the green wall (%d px, green wall lit): G-R %.4f -> %.4f (%+.4f)\n",
        be, b[0].n_red, b[0].red_off, b[0].red_on, b[0].red_on - b[0].red_off, b[1].n_green, b[1].green_off,
        b[1].green_on, b[1].green_on - b[1].green_off);
    assert_true(b[0].n_red > 100 && b[1].n_green > 100);
    assert_true(b[0].red_on - b[0].red_off > 0.01);
    assert_true(b[1].green_on - b[1].green_off > 0.01);
}

static void t_pcss_shadow(void **state)
{
    const char *be = backend_of(state);
    char on[64], off[64];
    snprintf(on, sizeof on, "%s-base", be);
    snprintf(off, sizeof off, "%s-nopcss", be);
    const char *ron = render(be, 0, on), *roff = render(be, 2, off);
    rc_shadow s;
    assert_int_equal(rc_shadow_behind_box(ron, roff, &s), RS_OK);
    print_message("# %s: PCSS: floor behind the boxes from the light (%d px, %d behind the tall box) "
                  "luminance %.4f (off) -> %.4f (on), ratio %.3f; "
                  "lit floor (%d px) %.4f -> %.4f, ratio %.3f\n",
                  be, s.n_shadow, s.n_tall, s.shadow_off, s.shadow_on, s.shadow_on / s.shadow_off, s.n_lit,
                  s.lit_off, s.lit_on, s.lit_on / s.lit_off);
    assert_true(s.n_shadow > 50 && s.n_lit > 50 && s.n_tall > 30);
    assert_true(s.shadow_on < 0.6 * s.shadow_off);
    assert_true(fabs(s.lit_on / s.lit_off - 1.0) < 0.02);
}

static void t_ssao_corner(void **state)
{
    const char *be = backend_of(state);
    char name[64];
    snprintf(name, sizeof name, "%s-base", be);
    const char *run = render(be, 0, name);
    rc_ao raw, blur;
    assert_int_equal(rc_ao_corner(run, "ssao", &raw), RS_OK);
    assert_int_equal(rc_ao_corner(run, "blur", &blur), RS_OK);
    print_message("# %s: SSAO: floor-wall corner (%d px) ao %.4f (blurred %.4f); open floor (%d px) ao %.4f "
                  "(blurred %.4f)\n",
                  be, raw.n_corner, raw.corner, blur.corner, raw.n_open, raw.open, blur.open);
    assert_true(raw.n_corner > 30 && raw.n_open > 30);
    assert_true(raw.corner < raw.open - 0.05);
    assert_true(blur.corner < blur.open - 0.05);
}

static void t_deterministic(void **state)
{
    const char *be = backend_of(state);
    char a[64], b[64];
    snprintf(a, sizeof a, "%s-base", be);
    snprintf(b, sizeof b, "%s-base-again", be);
    const char *ra = render(be, 0, a), *rb = render(be, 0, b);
    int diffs = rc_runs_identical(ra, rb, &g_m);
    print_message("# %s: two runs: %d differing files (EXRs, PNGs, run.json less times)\n", be, diffs);
    assert_int_equal(diffs, 0);
}

static void t_models(void **state)
{
    const char *be = backend_of(state);
    char model[2048];
    const char *models[2] = {model, "tests/data/models/quad.gltf"};
    snprintf(model, sizeof model, "%s/stanford-bunny/bun_zipper.ply", scenes_dir());
    for (int i = 0; i < 2; i++) {
        char name[64];
        snprintf(name, sizeof name, "%s-model%d", be, i);
        char *out = tmp_path(name);
        int rc = rc_call(run_main, "run", "--shaders", g_sh[0], "--backend", be, models[i], "-W", "96", "-H",
                         "96", "-o", out, (const char *)NULL);
        assert_int_equal(rc, 0);
        int n = rc_covered_pixels(out);
        print_message("# %s: %s: %d of %d pixels covered\n", be, models[i], n, 96 * 96);
        assert_true(n > 96 * 96 / 50);
    }
}

static void t_inputs_from(void **state)
{
    /* ssao/blur/lighting from another run's rsm/gbuffer reproduce that run */
    const char *be = backend_of(state);
    char name[64];
    snprintf(name, sizeof name, "%s-base", be);
    const char *base = render(be, 0, name);
    char *out = tmp_path("inputs-from");
    rs_remove_tree(out);
    int rc = rc_call(run_main, "run", "--shaders", g_sh[0], "--backend", be, g_scene, "-W", "160", "-H",
                     "160", "--inputs-from", base, "-o", out, (const char *)NULL);
    assert_int_equal(rc, 0);
    int diffs = 0;
    char pa[2048], pb[2048];
    for (int i = 0; i < g_m.n_passes; i++) {
        snprintf(pa, sizeof pa, "%s/%s.exr", base, g_m.passes[i].name);
        snprintf(pb, sizeof pb, "%s/%s.exr", out, g_m.passes[i].name);
        diffs += !rc_same_file(pa, pb);
    }
    print_message("# %s: --inputs-from: %d EXRs differ from the source run\n", be, diffs);
    assert_int_equal(diffs, 0);
    snprintf(pa, sizeof pa, "%s/run.json", out);
    char *j = rs_read_file_quiet(pa, NULL);
    assert_non_null(j);
    assert_non_null(strstr(j, "\"inputs_from\":"));
    free(j);
}

/* The suite's tests for backend BE (a string literal), named "BE: test". */
#define RC_SUITE(be)                                                                                         \
    {be ": normals unit", t_normals_unit, NULL, NULL, (void *)be},                                           \
        {be ": red wall albedo = Kd", t_red_wall_albedo, NULL, NULL, (void *)be},                            \
        {be ": RSM colour bleeding", t_rsm_bleeding, NULL, NULL, (void *)be},                                \
        {be ": PCSS shadow behind the boxes", t_pcss_shadow, NULL, NULL, (void *)be},                        \
        {be ": SSAO darker in corners", t_ssao_corner, NULL, NULL, (void *)be},                              \
        {be ": two runs byte-identical", t_deterministic, NULL, NULL, (void *)be},                           \
        {be ": PLY and glTF models", t_models, NULL, NULL, (void *)be},                                      \
    {                                                                                                        \
        be ": --inputs-from reproduces", t_inputs_from, NULL, NULL, (void *)be                               \
    }

#endif
