/* test_run_null.c — `rsmc run --backend null` in process: the core of the
 * run command (run.json, EXR read-back, --inputs-from upload) with no
 * driver. The null backend leaves every attachment at its clear value, so
 * every saved value is known exactly; GL and Vulkan are pointed at
 * nonexistent drivers so that touching one would fail the run. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>
#include <cmocka.h>

#include "cli.h"
#include "image.h"
#include "manifest.h"
#include "util.h"

/* odd sizes, so half- and quarter-sized passes exercise the rounding up */
#define W 37
#define H 23
#define RSM 32

static char g_tmp[1024];
static char g_sh[1100];
static rt_manifest g_m;

static char *tmp_path(const char *name)
{
    static char buf[8][1200];
    static int k;
    char *p = buf[k++ % 8];
    snprintf(p, sizeof buf[0], "%s/%s", g_tmp, name);
    return p;
}

/* Calls SUB's entry point with a NULL-terminated argument list. */
static int call(int (*fn)(int, char **), const char *sub, ...)
{
    char *argv[32];
    int argc = 0;
    argv[argc++] = (char *)sub;
    va_list ap;
    va_start(ap, sub);
    const char *s;
    while ((s = va_arg(ap, const char *)) != NULL && argc < 31)
        argv[argc++] = (char *)s;
    va_end(ap);
    argv[argc] = NULL;
    rs_error_reset();
    return fn(argc, argv);
}

static int run_null(const char *out, const char *frames, const char *inputs_from)
{
    if (inputs_from)
        return call(run_main, "run", "--shaders", g_sh, "--backend", "null", "scenes/cornell-box/cornell.ini",
                    "-W", "37", "-H", "23", "--frames", frames, "--inputs-from", inputs_from, "-o", out,
                    (const char *)NULL);
    return call(run_main, "run", "--shaders", g_sh, "--backend", "null", "scenes/cornell-box/cornell.ini",
                "-W", "37", "-H", "23", "--frames", frames, "-o", out, (const char *)NULL);
}

static int setup(void **state)
{
    (void)state;
    /* a driver touched by mistake now fails instead of rendering */
    setenv("LIBGL_DRIVERS_PATH", "/nonexistent", 1);
    setenv("VK_ICD_FILENAMES", "/nonexistent", 1);
    unsetenv("RSMC_NULL_DELAY_MS");
    snprintf(g_tmp, sizeof g_tmp, "%s/rsmc-run-null.XXXXXX", getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp");
    if (!mkdtemp(g_tmp))
        return -1;
    snprintf(g_sh, sizeof g_sh, "%s/sh", g_tmp);
    if (call(gen_main, "gen", "--preset", "seed", "--set", "rsm.size=32", "-o", g_sh, (const char *)NULL))
        return -1;
    if (rt_manifest_load(g_sh, &g_m) != RS_OK)
        return -1;
    return run_null(tmp_path("base"), "1", NULL) ? -1 : 0;
}

static int teardown(void **state)
{
    (void)state;
    rt_manifest_free(&g_m);
    rs_remove_tree(g_tmp);
    return 0;
}

static cJSON *load_json(const char *run)
{
    char path[1300];
    snprintf(path, sizeof path, "%s/run.json", run);
    char *text = rs_read_file(path, NULL);
    assert_non_null(text);
    cJSON *j = cJSON_Parse(text);
    free(text);
    assert_non_null(j);
    return j;
}

static const char *jstr(const cJSON *o, const char *key)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
    assert_true(cJSON_IsString(v));
    return v->valuestring;
}

static double jnum(const cJSON *o, const char *key)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
    assert_true(cJSON_IsNumber(v));
    return v->valuedouble;
}

/* A recognisable value for --inputs-from that no clear value equals. */
static float pattern(int pass, int att, int x, int y, int c)
{
    return 0.125f + 0.5f * (float)x + 3.0f * (float)y + 0.25f * (float)c + 10.0f * (float)att +
           100.0f * (float)pass;
}

/* Every layer of RUN/PASS.exr against the manifest: names, size,
 * channels, and each value exactly its clear value (WANT_PATTERN = 0) or
 * pattern() (1). */
static void check_pass_exr(const char *run, int pass, int want_pattern)
{
    const rt_pass_desc *p = &g_m.passes[pass];
    char path[1300];
    snprintf(path, sizeof path, "%s/%s.exr", run, p->name);
    rs_layer *ls = NULL;
    int n = 0;
    assert_int_equal(rs_exr_read(path, &ls, &n), RS_OK);
    assert_int_equal(n, p->n_outputs);
    int pw, ph;
    rt_size_extent(p->size, W, H, RSM, &pw, &ph);
    for (int k = 0; k < n; k++) {
        /* EXR sorts channels by name: find each attachment's layer */
        int li = rs_layer_find(ls, n, p->outputs[k].name);
        if (li < 0)
            fail_msg("%s: no layer '%s'", path, p->outputs[k].name);
        const rs_layer *l = &ls[li];
        int ch = rt_format_channels(p->outputs[k].format);
        assert_int_equal(l->w, pw);
        assert_int_equal(l->h, ph);
        assert_int_equal(l->channels, ch);
        int bad = 0;
        for (int y = 0; y < ph; y++)
            for (int x = 0; x < pw; x++)
                for (int c = 0; c < ch; c++) {
                    float v = l->data[((size_t)y * (size_t)pw + (size_t)x) * (size_t)ch + (size_t)c];
                    float want = want_pattern ? pattern(pass, k, x, y, c) : p->outputs[k].clear[c];
                    bad += v != want;
                }
        if (bad)
            fail_msg("%s: layer '%s': %d values differ from the %s", path, l->name, bad,
                     want_pattern ? "uploaded pattern" : "clear value");
    }
    rs_layers_free(ls, n);
}

static void t_run_json(void **state)
{
    (void)state;
    cJSON *j = load_json(tmp_path("base"));
    assert_string_equal(jstr(j, "backend"), "null");
    assert_string_equal(jstr(j, "api"), "null");
    assert_string_equal(jstr(j, "renderer"), "null");
    assert_true(jnum(j, "width") == W && jnum(j, "height") == H && jnum(j, "rsm_size") == RSM);
    assert_true(jnum(j, "frames") == 1 && jnum(j, "warmup_frames") == 0);
    const cJSON *passes = cJSON_GetObjectItemCaseSensitive(j, "passes");
    assert_int_equal(cJSON_GetArraySize(passes), g_m.n_passes);
    for (int i = 0; i < g_m.n_passes; i++) {
        const rt_pass_desc *p = &g_m.passes[i];
        const cJSON *pj = cJSON_GetArrayItem(passes, i);
        assert_string_equal(jstr(pj, "name"), p->name);
        assert_true(jnum(pj, "gpu_ms_mean") == 0.0); /* null reports exactly 0 ms */
        const cJSON *atts = cJSON_GetObjectItemCaseSensitive(pj, "attachments");
        assert_int_equal(cJSON_GetArraySize(atts), p->n_outputs);
        int pw, ph;
        rt_size_extent(p->size, W, H, RSM, &pw, &ph);
        for (int k = 0; k < p->n_outputs; k++) {
            const cJSON *aj = cJSON_GetArrayItem(atts, k);
            assert_string_equal(jstr(aj, "name"), p->outputs[k].name);
            assert_string_equal(jstr(aj, "format"), rt_format_name(p->outputs[k].format));
            assert_true(jnum(aj, "width") == pw && jnum(aj, "height") == ph);
        }
    }
    cJSON_Delete(j);
}

/* The sizes rt_size_extent gives, spelled out for the passes of the seed
 * variant (ssao at full size: the light's pass is RSM-sized, every other
 * pass screen-sized). */
static void t_pass_sizes(void **state)
{
    (void)state;
    assert_true(g_m.n_passes >= 1);
    for (int i = 0; i < g_m.n_passes; i++) {
        int pw, ph, rsm = g_m.passes[i].draw == RT_DRAW_SCENE_LIGHT;
        rt_size_extent(g_m.passes[i].size, W, H, RSM, &pw, &ph);
        assert_int_equal(pw, rsm ? RSM : W);
        assert_int_equal(ph, rsm ? RSM : H);
    }
}

static void t_exrs_hold_clear_values(void **state)
{
    (void)state;
    for (int i = 0; i < g_m.n_passes; i++)
        check_pass_exr(tmp_path("base"), i, 0);
}

static void t_frames(void **state)
{
    (void)state;
    assert_int_equal(run_null(tmp_path("frames"), "3", NULL), 0);
    cJSON *j = load_json(tmp_path("frames"));
    assert_true(jnum(j, "frames") == 3 && jnum(j, "warmup_frames") == 1);
    const cJSON *pj;
    cJSON_ArrayForEach(pj, cJSON_GetObjectItemCaseSensitive(j, "passes"))
    {
        const cJSON *fr = cJSON_GetObjectItemCaseSensitive(pj, "gpu_ms_frames");
        assert_int_equal(cJSON_GetArraySize(fr), 3);
        const cJSON *v;
        cJSON_ArrayForEach(v, fr) assert_true(cJSON_IsNumber(v) && v->valuedouble == 0.0);
    }
    cJSON_Delete(j);
    for (int i = 0; i < g_m.n_passes; i++)
        check_pass_exr(tmp_path("frames"), i, 0);
}

/* Writes DIR/PASS.exr for pass I with pattern() values (file order). */
static void write_pattern_exr(const char *dir, int i)
{
    const rt_pass_desc *p = &g_m.passes[i];
    rs_layer ls[RT_MAX_ATTACHMENTS];
    int pw, ph;
    rt_size_extent(p->size, W, H, RSM, &pw, &ph);
    for (int k = 0; k < p->n_outputs; k++) {
        int ch = rt_format_channels(p->outputs[k].format);
        rs_layer_init(&ls[k], p->outputs[k].name, pw, ph, ch, rt_format_is_depth(p->outputs[k].format));
        for (int y = 0; y < ph; y++)
            for (int x = 0; x < pw; x++)
                for (int c = 0; c < ch; c++)
                    ls[k].data[((size_t)y * (size_t)pw + (size_t)x) * (size_t)ch + (size_t)c] =
                        pattern(i, k, x, y, c);
    }
    char path[1300];
    snprintf(path, sizeof path, "%s/%s.exr", dir, p->name);
    int rc = rs_exr_write(path, ls, p->n_outputs);
    for (int k = 0; k < p->n_outputs; k++)
        rs_layer_free(&ls[k]);
    assert_int_equal(rc, RS_OK);
}

/* The uploaded passes come back bit for bit (and unflipped: the core flips
 * on load and again on save); the rendered ones after them are cleared. */
static void t_inputs_from(void **state)
{
    (void)state;
    char in[1300]; /* a copy: tmp_path's buffers are reused */
    snprintf(in, sizeof in, "%s", tmp_path("in"));
    assert_int_equal(rs_mkdir_p(in), RS_OK);
    write_pattern_exr(in, 0);
    write_pattern_exr(in, 1);
    assert_int_equal(run_null(tmp_path("resumed"), "1", in), 0);
    check_pass_exr(tmp_path("resumed"), 0, 1);
    check_pass_exr(tmp_path("resumed"), 1, 1);
    for (int i = 2; i < g_m.n_passes; i++)
        check_pass_exr(tmp_path("resumed"), i, 0);
    cJSON *j = load_json(tmp_path("resumed"));
    assert_string_equal(jstr(j, "inputs_from"), in);
    const cJSON *passes = cJSON_GetObjectItemCaseSensitive(j, "passes");
    for (int i = 0; i < g_m.n_passes; i++) {
        const cJSON *mean = cJSON_GetObjectItemCaseSensitive(cJSON_GetArrayItem(passes, i), "gpu_ms_mean");
        assert_true(i < 2 ? cJSON_IsNull(mean) : cJSON_IsNumber(mean));
    }
    cJSON_Delete(j);
}

/* Same input, same bytes: two null runs give identical EXRs. */
static void t_deterministic(void **state)
{
    (void)state;
    assert_int_equal(run_null(tmp_path("again"), "1", NULL), 0);
    for (int i = 0; i < g_m.n_passes; i++) {
        char a[1300], b[1300];
        snprintf(a, sizeof a, "%s/%s.exr", tmp_path("base"), g_m.passes[i].name);
        snprintf(b, sizeof b, "%s/%s.exr", tmp_path("again"), g_m.passes[i].name);
        size_t la = 0, lb = 0;
        char *da = rs_read_file(a, &la), *db = rs_read_file(b, &lb);
        assert_non_null(da);
        assert_non_null(db);
        assert_true(la == lb && !memcmp(da, db, la));
        free(da);
        free(db);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(t_run_json),
        cmocka_unit_test(t_pass_sizes),
        cmocka_unit_test(t_exrs_hold_clear_values),
        cmocka_unit_test(t_frames),
        cmocka_unit_test(t_inputs_from),
        cmocka_unit_test(t_deterministic),
    };
    return cmocka_run_group_tests_name("run_null", tests, setup, teardown);
}
