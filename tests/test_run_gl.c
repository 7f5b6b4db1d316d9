/* test_run_gl.c — `rsmc run` on the OpenGL backends (GLSL and GL SPIR-V),
 * in-process: generate small variants, render the Cornell box at 160x160
 * with a 256^2 RSM, and check what the passes compute (tests/tools/run_checks.h).
 * Measured values are printed with each check. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "tools/run_checks.h"

static char g_tmp[1024];
static char g_scene[2048];
static char g_sh[3][2048]; /* default, rsm off, pcss off */
static const char *const PASSES[] = {"rsm", "gbuffer", "ssao", "blur", "lighting"};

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

/* Renders the Cornell box with shaders SH on BACKEND into TMP/NAME once. */
static const char *render(const char *backend, int sh, const char *name)
{
    char *out = tmp_path(name);
    if (rs_is_dir(out))
        return out;
    int rc = rc_call(run_main, "run", "--shaders", g_sh[sh], "--backend", backend, g_scene, "-W", "160", "-H",
                     "160", "-o", out, (const char *)NULL);
    if (rc != 0)
        fail_msg("rsmc run --backend %s --shaders %s %s: exit %d", backend, g_sh[sh], g_scene, rc);
    return out;
}

static int setup(void **state)
{
    snprintf(g_tmp, sizeof g_tmp, "%s/rsmc-run-gl.XXXXXX", getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp");
    if (!mkdtemp(g_tmp))
        return -1;
    /* The repo's Cornell box scene if it is there, else the same framing here. */
    if (rs_file_exists("scenes/cornell-box/cornell.ini")) {
        snprintf(g_scene, sizeof g_scene, "scenes/cornell-box/cornell.ini");
    } else {
        snprintf(g_scene, sizeof g_scene, "%s/cornell.ini", g_tmp);
        FILE *f = fopen(g_scene, "w");
        if (!f)
            return -1;
        fprintf(f,
                "[model]\npath = %s/cornell-box-original/CornellBox-Original.obj\nhide = ceiling light\n"
                "[camera]\neye = 0 1 3.4\ntarget = 0 1 0\nup = 0 1 0\nfov = 40\nnear = 0.1\nfar = 20\n"
                "[light]\ndirection = -0.4 -0.5 -1\ncolor = 3 3 3\n",
                scenes_dir());
        fclose(f);
    }
    const char *sets[3] = {"rsm.enabled=true", "rsm.enabled=false", "pcss.mode=off"};
    for (int i = 0; i < 3; i++) {
        snprintf(g_sh[i], sizeof g_sh[i], "%s/sh%d", g_tmp, i);
        if (rc_call(gen_main, "gen", "--set", "rsm.size=256", "--set", sets[i], "-o", g_sh[i], (const char *)NULL))
            return -1;
    }
    (void)state;
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    if (!getenv("RSMC_KEEP"))
        rs_remove_tree(g_tmp);
    else
        fprintf(stderr, "# kept %s\n", g_tmp);
    return 0;
}

static const char *backend_of(void **state) { return (const char *)*state; }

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
    char on[64], off[64];
    snprintf(on, sizeof on, "%s-base", be);
    snprintf(off, sizeof off, "%s-norsm", be);
    const char *ron = render(be, 0, on), *roff = render(be, 1, off);
    rc_bleed b;
    assert_int_equal(rc_color_bleed(ron, roff, &b), RS_OK);
    print_message("# %s: RSM bleeding: near red wall (%d px) R-G %.4f -> %.4f (+%.4f); "
                  "near green wall (%d px) G-R %.4f -> %.4f (+%.4f)\n",
                  be, b.n_red, b.red_off, b.red_on, b.red_on - b.red_off, b.n_green, b.green_off, b.green_on,
                  b.green_on - b.green_off);
    assert_true(b.n_red > 100 && b.n_green > 100);
    assert_true(b.red_on - b.red_off > 0.01);
    assert_true(b.green_on - b.green_off > 0.01);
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
    print_message("# %s: PCSS: floor behind the boxes from the light (%d px, %d behind the tall box) luminance %.4f (off) -> %.4f (on), ratio %.3f; "
                  "lit floor (%d px) %.4f -> %.4f, ratio %.3f\n",
                  be, s.n_shadow, s.n_tall, s.shadow_off, s.shadow_on, s.shadow_on / s.shadow_off, s.n_lit, s.lit_off,
                  s.lit_on, s.lit_on / s.lit_off);
    assert_true(s.n_shadow > 50 && s.n_lit > 50);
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
    int diffs = rc_runs_identical(ra, rb, PASSES, 5);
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
        int rc = rc_call(run_main, "run", "--shaders", g_sh[0], "--backend", be, models[i], "-W", "96", "-H", "96",
                         "-o", out, (const char *)NULL);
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
    int rc = rc_call(run_main, "run", "--shaders", g_sh[0], "--backend", be, g_scene, "-W", "160", "-H", "160",
                     "--inputs-from", base, "-o", out, (const char *)NULL);
    assert_int_equal(rc, 0);
    int diffs = 0;
    char pa[2048], pb[2048];
    for (int i = 0; i < 5; i++) {
        snprintf(pa, sizeof pa, "%s/%s.exr", base, PASSES[i]);
        snprintf(pb, sizeof pb, "%s/%s.exr", out, PASSES[i]);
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

#define BOTH(fn)                                                                                           \
    {"gl: " #fn, fn, NULL, NULL, (void *)"gl"}, { "gl-spirv: " #fn, fn, NULL, NULL, (void *)"gl-spirv" }

int main(void)
{
    const struct CMUnitTest tests[] = {
        BOTH(t_normals_unit), BOTH(t_red_wall_albedo), BOTH(t_rsm_bleeding), BOTH(t_pcss_shadow),
        BOTH(t_ssao_corner),  BOTH(t_deterministic),   BOTH(t_models),       BOTH(t_inputs_from),
    };
    return cmocka_run_group_tests_name("run_gl", tests, setup, teardown);
}
