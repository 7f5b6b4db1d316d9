/* test_vk.c — the Vulkan backend (runtime/vk.c, runtime/vk_pass.c).
 *
 * Part 1, the backend interface directly: create with validation on,
 * info(), every attachment reads back its clear value before any frame,
 * upload() -> read() round-trips exactly (half-exact values), render() of
 * a suffix writes only that suffix's times, bad indices fail, and a missing
 * driver / layer / too large a size fail create() with one line.
 * Part 2, the semantic suite every backend runs (tests/tools/run_suite.h:
 * `rsmc run` on the Cornell box at 160x160, RSM 256^2), here with every vk
 * device validated (RSMC_VK_VALIDATE=1: any validation message fails the
 * run), plus run.json and the EXRs compared with GL's: the same attachments,
 * formats and sizes, within `rsmc diff` tolerances (max |gl - vk| per
 * attachment is printed), also with GL's rsm/gbuffer as --inputs-from. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "backend.h"
#include "manifest.h"
#include "scene.h"
#include "tools/run_suite.h"

/* ---- part 1: the backend interface --------------------------------------------- */

typedef struct fixture {
    rt_manifest m;
    rs_scene sc;
    int w, h, rsm;
} fixture;

static void fixture_load(fixture *f)
{
    memset(f, 0, sizeof *f);
    assert_int_equal(rt_manifest_load(g_sh[0], &f->m), RS_OK);
    assert_int_equal(rs_scene_load(g_scene, &f->sc), RS_OK);
    f->w = 40;
    f->h = 24; /* not square: catches w/h swaps */
    f->rsm = 32;
}

static void fixture_free(fixture *f)
{
    rt_manifest_free(&f->m);
    rs_scene_free(&f->sc);
}

static void att_size(const fixture *f, int pass, int *w, int *h)
{
    int rsm = f->m.passes[pass].size == RT_SIZE_RSM;
    *w = rsm ? f->rsm : f->w;
    *h = rsm ? f->rsm : f->h;
}

static void t_api(void **state)
{
    (void)state;
    fixture f;
    fixture_load(&f);
    rt_device *dev = NULL;
    rt_backend_desc d = {
        .manifest = &f.m, .scene = &f.sc, .width = f.w, .height = f.h, .rsm_size = f.rsm, .validate = 1};
    assert_int_equal(rt_vk_backend.create(&d, &dev), RS_OK);
    assert_non_null(dev);
    assert_string_equal(rt_vk_backend.name, "vk");
    assert_ptr_equal(rt_backend_find("vk"), &rt_vk_backend);

    rt_device_info info;
    rt_vk_backend.info(dev, &info);
    print_message("# info: %s | %s | %s | %s | %s | %s | max %d\n", info.api, info.vendor, info.renderer,
                  info.version, info.driver_name, info.driver_info, info.max_texture_size);
    assert_string_equal(info.api, "Vulkan");
    assert_true(info.renderer[0] != '\0');
    assert_true(!strncmp(info.vendor, "0x", 2));
    unsigned maj = 0, min = 0, pat = 0;
    assert_int_equal(sscanf(info.version, "%u.%u.%u", &maj, &min, &pat), 3);
    assert_true(maj == 1 && min >= 1);
    assert_true(info.max_texture_size >= 4096);

    /* Before any frame every attachment holds its clear value. */
    int n_att = 0;
    for (int p = 0; p < f.m.n_passes; p++) {
        const rt_pass_desc *pd = &f.m.passes[p];
        int w, h;
        att_size(&f, p, &w, &h);
        for (int a = 0; a < pd->n_outputs; a++) {
            int ch = rt_format_channels(pd->outputs[a].format);
            size_t n = (size_t)w * (size_t)h * (size_t)ch;
            float *buf = rs_malloc(n * sizeof(float));
            assert_int_equal(rt_vk_backend.read(dev, p, a, buf), RS_OK);
            size_t bad = 0;
            for (size_t i = 0; i < n; i++)
                bad += buf[i] != pd->outputs[a].clear[i % (size_t)ch];
            if (bad)
                print_message("# %s.%s: %zu of %zu values differ from the clear value\n", pd->name,
                              pd->outputs[a].name, bad, n);
            assert_int_equal(bad, 0);
            free(buf);
            n_att++;
        }
    }
    print_message("# %d attachments read back their clear values\n", n_att);

    /* upload -> read is exact for half-exact values; depth in [0, 1]; rows
     * keep their order (the value encodes x, y and channel). */
    for (int p = 0; p < f.m.n_passes; p++) {
        const rt_pass_desc *pd = &f.m.passes[p];
        int w, h;
        att_size(&f, p, &w, &h);
        for (int a = 0; a < pd->n_outputs; a++) {
            int ch = rt_format_channels(pd->outputs[a].format);
            int depth = rt_format_is_depth(pd->outputs[a].format);
            size_t n = (size_t)w * (size_t)h * (size_t)ch;
            float *in = rs_malloc(n * sizeof(float)), *out = rs_malloc(n * sizeof(float));
            for (size_t i = 0; i < n; i++) {
                size_t px = i / (size_t)ch;
                int x = (int)(px % (size_t)w), y = (int)(px / (size_t)w);
                float v = (float)((x * 7 + y * 13 + (int)(i % (size_t)ch) * 3 + p + a) % 64) / 64.0f;
                in[i] = depth ? v : v * 4.0f - 2.0f;
            }
            assert_int_equal(rt_vk_backend.upload(dev, p, a, in), RS_OK);
            assert_int_equal(rt_vk_backend.read(dev, p, a, out), RS_OK);
            assert_memory_equal(in, out, n * sizeof(float));
            free(in);
            free(out);
        }
    }

    /* A frame from the last pass on writes only the times it measured. */
    rs_frame_ubo fu;
    memset(&fu, 0, sizeof fu);
    fu.screen[0] = f.w;
    fu.screen[1] = f.h;
    fu.screen[2] = f.rsm;
    double ms[RT_MAX_PASSES];
    for (int i = 0; i < RT_MAX_PASSES; i++)
        ms[i] = -1.0;
    int last = f.m.n_passes - 1;
    assert_int_equal(rt_vk_backend.render(dev, &fu, last, ms), RS_OK);
    for (int i = 0; i < last; i++)
        assert_true(ms[i] == -1.0);
    assert_true(ms[last] >= 0.0);
    assert_int_equal(rt_vk_backend.render(dev, &fu, 0, ms), RS_OK); /* re-recorded for first_pass 0 */
    for (int i = 0; i <= last; i++)
        assert_true(ms[i] >= 0.0);
    assert_int_equal(rt_vk_backend.render(dev, &fu, 0, NULL), RS_OK);

    /* Bad indices: one line each, RS_ERR. */
    float dummy[4];
    rs_error_reset();
    assert_int_equal(rt_vk_backend.read(dev, f.m.n_passes, 0, dummy), RS_ERR);
    rs_error_reset();
    assert_int_equal(rt_vk_backend.read(dev, 0, RT_MAX_ATTACHMENTS, dummy), RS_ERR);
    rs_error_reset();
    assert_int_equal(rt_vk_backend.upload(dev, -1, 0, dummy), RS_ERR);
    rs_error_reset();
    assert_int_equal(rt_vk_backend.render(dev, &fu, f.m.n_passes, ms), RS_ERR);
    rs_error_reset();
    rt_vk_backend.destroy(dev);
    rt_vk_backend.destroy(NULL);
    fixture_free(&f);
}

/* create() fails cleanly (RS_ERR, nothing to destroy) without a driver or
 * without the validation layer. The loader reads these variables on every
 * vkCreateInstance. */
static void t_create_errors(void **state)
{
    (void)state;
    fixture f;
    fixture_load(&f);
    rt_backend_desc d = {.manifest = &f.m, .scene = &f.sc, .width = f.w, .height = f.h, .rsm_size = f.rsm};
    rt_device *dev = (rt_device *)&d;

    setenv("VK_ICD_FILENAMES", "/nonexistent", 1);
    setenv("VK_DRIVER_FILES", "/nonexistent", 1);
    rs_error_reset();
    assert_int_equal(rt_vk_backend.create(&d, &dev), RS_ERR);
    assert_null(dev);
    assert_int_equal(rs_error_count(), 1);
    unsetenv("VK_ICD_FILENAMES");
    unsetenv("VK_DRIVER_FILES");

    setenv("VK_LAYER_PATH", "/nonexistent", 1);
    d.validate = 1;
    dev = (rt_device *)&d;
    rs_error_reset();
    assert_int_equal(rt_vk_backend.create(&d, &dev), RS_ERR);
    assert_null(dev);
    assert_int_equal(rs_error_count(), 1);
    unsetenv("VK_LAYER_PATH");

    /* a truncated or foreign SPIR-V module is refused before the driver sees it */
    d.validate = 1;
    int last = f.m.n_passes - 1;
    size_t words = f.m.passes[last].frag.spv_vk_words;
    f.m.passes[last].frag.spv_vk_words = words / 2;
    rs_error_reset();
    assert_int_equal(rt_vk_backend.create(&d, &dev), RS_ERR);
    assert_null(dev);
    assert_int_equal(rs_error_count(), 1);
    f.m.passes[last].frag.spv_vk_words = words;
    uint32_t magic = f.m.passes[0].vert.spv_vk[0];
    f.m.passes[0].vert.spv_vk[0] = 0x12345678u;
    rs_error_reset();
    assert_int_equal(rt_vk_backend.create(&d, &dev), RS_ERR);
    assert_null(dev);
    f.m.passes[0].vert.spv_vk[0] = magic;

    /* a size above the device limit */
    d.validate = 0;
    d.width = 1 << 20;
    rs_error_reset();
    assert_int_equal(rt_vk_backend.create(&d, &dev), RS_ERR);
    assert_null(dev);
    rs_error_reset();
    fixture_free(&f);
}

/* ---- part 2: rsmc run --backend vk (validated), compared with gl ------------------ */

/* Same passes, attachments, formats and sizes in run.json as GL. */
static void t_run_json_like_gl(void **state)
{
    (void)state;
    const char *rg = render("gl", 0, "gl-base"), *rv = render("vk", 0, "vk-base");
    char pa[2048], pb[2048];
    snprintf(pa, sizeof pa, "%s/run.json", rg);
    snprintf(pb, sizeof pb, "%s/run.json", rv);
    char *ja = rs_read_file_quiet(pa, NULL), *jb = rs_read_file_quiet(pb, NULL);
    assert_non_null(ja);
    assert_non_null(jb);
    cJSON *a = cJSON_Parse(ja), *b = cJSON_Parse(jb);
    assert_non_null(a);
    assert_non_null(b);
    assert_string_equal(cJSON_GetObjectItem(b, "backend")->valuestring, "vk");
    assert_string_equal(cJSON_GetObjectItem(b, "api")->valuestring, "Vulkan");
    cJSON *pa_ = cJSON_GetObjectItem(a, "passes"), *pb_ = cJSON_GetObjectItem(b, "passes");
    assert_int_equal(cJSON_GetArraySize(pa_), cJSON_GetArraySize(pb_));
    int n_att = 0;
    for (int i = 0; i < cJSON_GetArraySize(pa_); i++) {
        cJSON *x = cJSON_GetArrayItem(pa_, i), *y = cJSON_GetArrayItem(pb_, i);
        assert_true(cJSON_Compare(cJSON_GetObjectItem(x, "name"), cJSON_GetObjectItem(y, "name"), 1));
        assert_true(
            cJSON_Compare(cJSON_GetObjectItem(x, "attachments"), cJSON_GetObjectItem(y, "attachments"), 1));
        n_att += cJSON_GetArraySize(cJSON_GetObjectItem(x, "attachments"));
        double ms = cJSON_GetObjectItem(y, "gpu_ms_mean")->valuedouble;
        assert_true(ms >= 0.0);
    }
    print_message("# vk: run.json: %d passes, %d attachments with GL's names, formats and sizes\n",
                  cJSON_GetArraySize(pb_), n_att);
    cJSON_Delete(a);
    cJSON_Delete(b);
    free(ja);
    free(jb);
}

/* Every layer of every EXR: same name, size and channels as GL; max |gl - vk|
 * printed; the runs agree within `rsmc diff`'s default tolerances. */
static void t_vs_gl(void **state)
{
    (void)state;
    const char *rg = render("gl", 0, "gl-base"), *rv = render("vk", 0, "vk-base");
    for (int i = 0; i < g_m.n_passes; i++) {
        rc_pass a, b;
        assert_int_equal(rc_load(rg, g_m.passes[i].name, &a), RS_OK);
        assert_int_equal(rc_load(rv, g_m.passes[i].name, &b), RS_OK);
        assert_int_equal(a.n, b.n);
        for (int k = 0; k < a.n; k++) {
            const rs_layer *la = &a.l[k], *lb = rc_layer(&b, la->name);
            assert_non_null(lb);
            assert_int_equal(la->w, lb->w);
            assert_int_equal(la->h, lb->h);
            assert_int_equal(la->channels, lb->channels);
            double mx = 0;
            size_t n = (size_t)la->w * (size_t)la->h * (size_t)la->channels;
            for (size_t j = 0; j < n; j++)
                if (fabs((double)la->data[j] - lb->data[j]) > mx)
                    mx = fabs((double)la->data[j] - lb->data[j]);
            print_message("# gl vs vk: %s.%s %dx%dx%d max |diff| = %.3g\n", g_m.passes[i].name, la->name, la->w, la->h,
                          la->channels, mx);
        }
        rc_free(&a);
        rc_free(&b);
    }
    assert_int_equal(rc_call(diff_main, "diff", rg, rv, (const char *)NULL), 0);
    /* With GL's rsm and gbuffer as inputs, vk's screen-space passes agree with GL's. */
    char *out = tmp_path("vk-from-gl");
    rs_remove_tree(out);
    assert_int_equal(rc_call(run_main, "run", "--shaders", g_sh[0], "--backend", "vk", "--validate", g_scene,
                             "-W", "160", "-H", "160", "--inputs-from", rg, "-o", out, (const char *)NULL),
                     0);
    assert_int_equal(rc_call(diff_main, "diff", rg, out, (const char *)NULL), 0);
}

int main(void)
{
    /* every vk device in this process validated, also those the shared suite makes */
    setenv("RSMC_VK_VALIDATE", "1", 1);
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(t_api),
        cmocka_unit_test(t_create_errors),
        RC_SUITE("vk"),
        cmocka_unit_test(t_run_json_like_gl),
        cmocka_unit_test(t_vs_gl),
    };
    return cmocka_run_group_tests_name("vk", tests, rc_suite_setup, rc_suite_teardown);
}
