/* test_variant.c — parameters: defaults, INI, --set, errors, JSON, canonical text. */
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

#include "util.h"
#include "variant.h"

/* ---- helpers ---- */

static char tmpdir[256];

static int setup_dir(void **state)
{
    (void)state;
    snprintf(tmpdir, sizeof tmpdir, "%s/rsmc-variant-XXXXXX", getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp");
    return mkdtemp(tmpdir) ? 0 : -1;
}

static int teardown_dir(void **state)
{
    (void)state;
    rs_remove_tree(tmpdir);
    return 0;
}

/* Writes TEXT to tmpdir/NAME; returns the malloc'd path. */
static char *write_tmp(const char *name, const char *text)
{
    char *path = rs_path_join(tmpdir, name);
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
    return path;
}

/* Captures what stderr receives while the error state is reset. */
#include "capture.h"

static void capture_begin(void)
{
    capture_begin_in(tmpdir);
}

/* Asserts RC is RS_ERR, exactly one line went to stderr and it contains WANT. */
static void expect_error(int rc, char *msg, const char *want)
{
    if (rc != RS_ERR || !strstr(msg, want) || strchr(msg, '\n') != msg + strlen(msg) - 1)
        fprintf(stdout, "# got rc=%d msg=[%s] want [%s]\n", rc, msg, want);
    assert_int_equal(rc, RS_ERR);
    assert_non_null(strstr(msg, want));
    assert_ptr_equal(strchr(msg, '\n'), msg + strlen(msg) - 1); /* one line */
    assert_int_equal(rs_error_count(), 1);
    free(msg);
}

static void expect_set_error(const char *kv, const char *want)
{
    rs_variant v, before;
    rs_variant_defaults(&v);
    before = v;
    capture_begin();
    int rc = rs_variant_set_kv(&v, kv, "--set");
    expect_error(rc, capture_end(), want);
    assert_memory_equal(&v, &before, sizeof v); /* untouched */
}

static void expect_ini_error(const char *text, const char *want_fmt)
{
    char *path = write_tmp("bad.ini", text);
    /* WANT_FMT names the file as "%s" */
    char want[1024];
    const char *at = strstr(want_fmt, "%s");
    assert_non_null(at);
    snprintf(want, sizeof want, "%.*s%s%s", (int)(at - want_fmt), want_fmt, path, at + 2);
    rs_variant v, before;
    rs_variant_defaults(&v);
    before = v;
    capture_begin();
    int rc = rs_variant_load_ini(&v, path);
    expect_error(rc, capture_end(), want);
    assert_memory_equal(&v, &before, sizeof v);
    free(path);
}

/* ---- tests ---- */

static void test_defaults_match_spec(void **state)
{
    (void)state;
    rs_variant v;
    rs_variant_defaults(&v);
    assert_int_equal(v.rsm_enabled, 1);
    assert_int_equal(v.rsm_samples, 151);
    assert_true(v.rsm_radius == 0.09f);
    assert_true(v.rsm_intensity == 1.0f);
    assert_int_equal(v.rsm_weighting, RS_WEIGHT_PAPER);
    assert_true(v.rsm_min_distance == 0.1f);
    assert_int_equal(v.rsm_size, 1024);
    assert_int_equal(v.rsm_seed, 1);
    assert_string_equal(v.rsm_points, "");
    assert_int_equal(v.pcss_mode, RS_PCSS_PCSS);
    assert_int_equal(v.pcss_samples, 33);
    assert_int_equal(v.pcss_blocker_samples, 33);
    assert_true(v.pcss_light_angle == 2.0f);
    assert_true(v.pcss_bias_min == 0.0015f);
    assert_true(v.pcss_bias_slope == 0.004f);
    assert_true(v.pcss_pcf_radius == 2.0f);
    assert_int_equal(v.pcss_seed, 2);
    assert_string_equal(v.pcss_points, "");
    assert_string_equal(v.pcss_blocker_points, "");
    assert_int_equal(v.ssao_enabled, 1);
    assert_int_equal(v.ssao_kernel, 48);
    assert_true(v.ssao_radius == 0.5f);
    assert_true(v.ssao_bias == 0.025f);
    assert_true(v.ssao_power == 1.0f);
    assert_int_equal(v.ssao_noise, 4);
    assert_int_equal(v.ssao_seed, 3);
    assert_int_equal(v.blur_size, 4);
    assert_true(v.lighting_ambient == 0.3f);
    assert_int_equal(rs_variant_validate(&v), RS_OK);
}

static void test_keys_sorted_and_complete(void **state)
{
    (void)state;
    static const char *const want[] = {"rsm.enabled",
                                       "rsm.samples",
                                       "rsm.radius",
                                       "rsm.intensity",
                                       "rsm.weighting",
                                       "rsm.min_distance",
                                       "rsm.size",
                                       "rsm.seed",
                                       "rsm.points",
                                       "pcss.mode",
                                       "pcss.samples",
                                       "pcss.blocker_samples",
                                       "pcss.light_angle",
                                       "pcss.bias_min",
                                       "pcss.bias_slope",
                                       "pcss.pcf_radius",
                                       "pcss.seed",
                                       "pcss.points",
                                       "pcss.blocker_points",
                                       "ssao.enabled",
                                       "ssao.kernel",
                                       "ssao.radius",
                                       "ssao.bias",
                                       "ssao.power",
                                       "ssao.noise",
                                       "ssao.seed",
                                       "ssao.scale",
                                       "rsm.scale",
                                       "blur.size",
                                       "lighting.ambient",
                                       "attachments.position",
                                       "attachments.lightpos",
                                       "attachments.rsm"};
    const char *const *k = rs_variant_keys();
    int n = 0;
    for (; k[n]; n++)
        if (n > 0)
            assert_true(strcmp(k[n - 1], k[n]) < 0);
    assert_int_equal(n, (int)RS_COUNT(want));
    for (size_t i = 0; i < RS_COUNT(want); i++) {
        int found = 0;
        for (int j = 0; j < n; j++)
            found |= strcmp(k[j], want[i]) == 0;
        assert_true(found);
    }
}

static void test_preset_seed(void **state)
{
    (void)state;
    rs_variant v, d;
    rs_variant_defaults(&d);
    rs_variant_defaults(&v);
    assert_int_equal(rs_variant_set_kv(&v, "rsm.samples=7", NULL), RS_OK);
    assert_int_equal(rs_variant_set_kv(&v, "ssao.power=2", NULL), RS_OK);
    assert_int_equal(rs_variant_set_kv(&v, "pcss.mode=off", NULL), RS_OK);
    assert_int_equal(rs_variant_preset(&v, "seed"), RS_OK);
    char *a = rs_variant_canonical(&v), *b = rs_variant_canonical(&d);
    assert_string_equal(a, b);
    free(a);
    free(b);
    /* fast is seed with the indirect term at quarter and SSAO at half
     * resolution, the packed RSM gather and 16 PCSS blocker samples */
    assert_int_equal(rs_variant_preset(&v, "fast"), RS_OK);
    assert_true(v.rsm_scale == 0.25f && v.ssao_scale == 0.5f);
    assert_int_equal(v.att_rsm, RS_RSM_PACKED);
    assert_int_equal(v.pcss_blocker_samples, 16);
    v.rsm_scale = v.ssao_scale = 1.0f;
    v.att_rsm = RS_RSM_SEPARATE;
    v.pcss_blocker_samples = 33;
    a = rs_variant_canonical(&v);
    b = rs_variant_canonical(&d);
    assert_string_equal(a, b);
    free(a);
    free(b);
    capture_begin();
    int rc = rs_variant_preset(&v, "turbo");
    expect_error(rc, capture_end(), "unknown preset 'turbo', want seed|fast");
}

static void test_set_values(void **state)
{
    (void)state;
    rs_variant v;
    rs_variant_defaults(&v);
    assert_int_equal(rs_variant_set_kv(&v, "rsm.samples=64", "--set"), RS_OK);
    assert_int_equal(v.rsm_samples, 64);
    assert_int_equal(rs_variant_set(&v, "rsm.radius", " 0.125 ", "--set"), RS_OK);
    assert_true(v.rsm_radius == 0.125f);
    assert_int_equal(rs_variant_set_kv(&v, " pcss.mode = hard", "--set"), RS_OK);
    assert_int_equal(v.pcss_mode, RS_PCSS_HARD);
    assert_int_equal(rs_variant_set_kv(&v, "rsm.weighting=uniform", "--set"), RS_OK);
    assert_int_equal(v.rsm_weighting, RS_WEIGHT_UNIFORM);
    assert_int_equal(rs_variant_set_kv(&v, "ssao.seed=4294967295", "--set"), RS_OK);
    assert_true(v.ssao_seed == 4294967295u);
    assert_int_equal(rs_variant_set_kv(&v, "rsm.points=a/b.csv", "--set"), RS_OK);
    assert_string_equal(v.rsm_points, "a/b.csv"); /* --set: relative to cwd, as given */
    assert_int_equal(rs_variant_set_kv(&v, "rsm.size=16", "--set"), RS_OK);
    assert_int_equal(rs_variant_set_kv(&v, "rsm.size=8192", "--set"), RS_OK);
    assert_int_equal(rs_variant_set_kv(&v, "ssao.kernel=256", "--set"), RS_OK);
    assert_int_equal(rs_variant_set_kv(&v, "pcss.light_angle=0", "--set"), RS_OK);
    assert_int_equal(rs_variant_set_kv(&v, "pcss.light_angle=89.99", "--set"), RS_OK);
    assert_int_equal(rs_variant_set_kv(&v, "rsm.samples=1024", "--set"), RS_OK);
    assert_int_equal(rs_variant_validate(&v), RS_OK);
}

static void test_bools(void **state)
{
    (void)state;
    static const char *const t[] = {"true", "1", "yes", "on", "TRUE", "On"};
    static const char *const f[] = {"false", "0", "no", "off", "False", "OFF"};
    rs_variant v;
    rs_variant_defaults(&v);
    for (size_t i = 0; i < RS_COUNT(t); i++) {
        assert_int_equal(rs_variant_set(&v, "ssao.enabled", f[i], "--set"), RS_OK);
        assert_int_equal(v.ssao_enabled, 0);
        assert_int_equal(rs_variant_set(&v, "ssao.enabled", t[i], "--set"), RS_OK);
        assert_int_equal(v.ssao_enabled, 1);
    }
}

static void test_set_errors(void **state)
{
    (void)state;
    expect_set_error("rsm.sample=5", "rsmc: --set: unknown key 'rsm.sample'");
    expect_set_error("rsm.enabled=maybe", "--set: rsm.enabled=maybe: not a boolean, want true|false");
    expect_set_error("rsm.radius=nan", "--set: rsm.radius=nan: not a number, want (0, 1]");
    expect_set_error("rsm.radius=inf", "--set: rsm.radius=inf: not a finite number, want (0, 1]");
    expect_set_error("rsm.radius=-inf", "--set: rsm.radius=-inf: not a finite number");
    expect_set_error("rsm.radius=1e999", "--set: rsm.radius=1e999: not a finite number");
    expect_set_error("rsm.radius=0", "--set: rsm.radius=0: out of range, want (0, 1]");
    expect_set_error("rsm.radius=1e-50", "--set: rsm.radius=1e-50: out of range"); /* 0 as float */
    expect_set_error("rsm.radius=0.1abc", "--set: rsm.radius=0.1abc: not a number");
    expect_set_error("rsm.radius=", "--set: rsm.radius=: not a number");
    expect_set_error("rsm.samples=-1", "--set: rsm.samples=-1: out of range, want 1..1024");
    expect_set_error("rsm.samples=0", "--set: rsm.samples=0: out of range, want 1..1024");
    expect_set_error("rsm.samples=1025", "--set: rsm.samples=1025: out of range, want 1..1024");
    expect_set_error("rsm.samples=5x", "--set: rsm.samples=5x: not an integer, want 1..1024");
    expect_set_error("rsm.samples=1.5", "--set: rsm.samples=1.5: not an integer");
    expect_set_error("rsm.samples=1e999", "--set: rsm.samples=1e999: not an integer");
    expect_set_error("rsm.samples=99999999999999999999999",
                     "--set: rsm.samples=99999999999999999999999: out of range, want 1..1024");
    expect_set_error("pcss.blocker_samples=0", "pcss.blocker_samples=0: out of range, want 1..1024");
    expect_set_error("ssao.kernel=257", "--set: ssao.kernel=257: out of range, want 1..256");
    expect_set_error("ssao.noise=17", "--set: ssao.noise=17: out of range, want 1..16");
    expect_set_error("blur.size=16", "--set: blur.size=16: out of range, want 1..15");
    expect_set_error("rsm.size=8", "--set: rsm.size=8: out of range, want 16..8192");
    expect_set_error("pcss.light_angle=90", "--set: pcss.light_angle=90: out of range, want [0, 90)");
    expect_set_error("rsm.intensity=1001", "rsm.intensity=1001: out of range, want [0, 1000]");
    expect_set_error("pcss.pcf_radius=0.25", "pcss.pcf_radius=0.25: out of range, want [0.5, 64]");
    expect_set_error("ssao.radius=-1", "ssao.radius=-1: out of range, want (0, 1000]");
    expect_set_error("ssao.seed=4294967296", "ssao.seed=4294967296: out of range, want 0..4294967295");
    expect_set_error("ssao.seed=-1", "ssao.seed=-1: out of range");
    expect_set_error("rsm.weighting=none", "--set: rsm.weighting=none: unknown value, want paper|uniform");
    expect_set_error("pcss.mode=soft", "pcss.mode=soft: unknown value, want pcss|pcf|hard|off");
    expect_set_error("rsm.samples", "--set: 'rsm.samples': want key=value");
    expect_set_error("rsm.points=a\tb", "control character in path");
}

static void test_ini_sections_and_dotted(void **state)
{
    (void)state;
    char *path = write_tmp("good.ini", "; a variant\n"
                                       "rsm.samples = 64\n"
                                       "ssao.kernel = 32   ; inline comment\n"
                                       "\n"
                                       "[rsm]\n"
                                       "radius = 0.05\n"
                                       "weighting = uniform\n"
                                       "points = pts/a.csv\n"
                                       "[pcss]\n"
                                       "mode = pcf\n"
                                       "pcf_radius = 3.5\n"
                                       "blocker_points = /abs/b.csv\n"
                                       "[ssao]\r\n"
                                       "enabled = off\r\n"
                                       "noise = 8\n"
                                       "[blur]\n"
                                       "size = 5\n"
                                       "[lighting]\n"
                                       "ambient = 0.25\n");
    rs_variant v;
    rs_variant_defaults(&v);
    assert_int_equal(rs_variant_load_ini(&v, path), RS_OK);
    assert_int_equal(v.rsm_samples, 64);
    assert_int_equal(v.ssao_kernel, 32);
    assert_true(v.rsm_radius == 0.05f);
    assert_int_equal(v.rsm_weighting, RS_WEIGHT_UNIFORM);
    char want[600];
    snprintf(want, sizeof want, "%s/pts/a.csv", tmpdir);
    assert_string_equal(v.rsm_points, want); /* relative to the INI's folder */
    assert_string_equal(v.pcss_blocker_points, "/abs/b.csv");
    assert_string_equal(v.pcss_points, "");
    assert_int_equal(v.pcss_mode, RS_PCSS_PCF);
    assert_true(v.pcss_pcf_radius == 3.5f);
    assert_int_equal(v.ssao_enabled, 0);
    assert_int_equal(v.ssao_noise, 8);
    assert_int_equal(v.blur_size, 5);
    assert_true(v.lighting_ambient == 0.25f);
    assert_int_equal(v.rsm_size, 1024); /* untouched */
    free(path);
}

static void test_ini_errors(void **state)
{
    (void)state;
    expect_ini_error("rsm.samples = 5\n[rsm]\nsample = 3\n", "rsmc: %s:3: unknown key 'rsm.sample'");
    expect_ini_error("rsm.sample = 5\n", "%s:1: unknown key 'rsm.sample'");
    expect_ini_error("[foo]\nbar = 1\n", "%s:2: unknown key 'foo.bar'");
    expect_ini_error("[rsm]\nsamples = 0\n", "%s:2: rsm.samples=0: out of range, want 1..1024");
    expect_ini_error("[rsm]\n\nenabled = perhaps\n", "%s:3: rsm.enabled=perhaps: not a boolean");
    expect_ini_error("[rsm]\nradius = nan\n", "%s:2: rsm.radius=nan: not a number");
    expect_ini_error("[rsm]\nradius = inf\n", "%s:2: rsm.radius=inf: not a finite number");
    expect_ini_error("[rsm]\nradius = 1e999\n", "%s:2: rsm.radius=1e999: not a finite number");
    expect_ini_error("[rsm]\nsamples = -3\n", "%s:2: rsm.samples=-3: out of range, want 1..1024");
    expect_ini_error("[rsm]\nsamples = 1025\n", "%s:2: rsm.samples=1025: out of range");
    expect_ini_error("[rsm]\nsamples = 12abc\n", "%s:2: rsm.samples=12abc: not an integer");
    expect_ini_error("; ok\nrsm.samples = 5\nthis line is not ini\n", "%s:3: malformed line");
    expect_ini_error("[rsm\nsamples = 5\n", "%s:1: malformed line");
    /* the first problem wins, whichever kind it is */
    expect_ini_error("rsm.samples = 0\nnot ini\n", "%s:1: rsm.samples=0: out of range");
    expect_ini_error("not ini\nrsm.samples = 0\n", "%s:1: malformed line");
    char longl[600];
    memset(longl, 'a', sizeof longl);
    memcpy(longl, "rsm.points = ", 13);
    memcpy(longl + sizeof longl - 2, "\n", 2);
    expect_ini_error(longl, "%s:1: line too long");

    char *missing = rs_path_join(tmpdir, "nope.ini");
    rs_variant v;
    rs_variant_defaults(&v);
    capture_begin();
    int rc = rs_variant_load_ini(&v, missing);
    char want[600];
    snprintf(want, sizeof want, "%s: cannot read: No such file or directory", missing);
    expect_error(rc, capture_end(), want);
    capture_begin();
    rc = rs_variant_load_ini(&v, tmpdir);
    snprintf(want, sizeof want, "%s: cannot read: Is a directory", tmpdir);
    expect_error(rc, capture_end(), want);
    free(missing);
}

static void test_json_round_trip(void **state)
{
    (void)state;
    rs_variant v, w;
    rs_variant_defaults(&v);
    assert_int_equal(rs_variant_set_kv(&v, "rsm.samples=77", NULL), RS_OK);
    assert_int_equal(rs_variant_set_kv(&v, "rsm.radius=0.0734", NULL), RS_OK);
    assert_int_equal(rs_variant_set_kv(&v, "rsm.weighting=uniform", NULL), RS_OK);
    assert_int_equal(rs_variant_set_kv(&v, "pcss.mode=off", NULL), RS_OK);
    assert_int_equal(rs_variant_set_kv(&v, "ssao.enabled=no", NULL), RS_OK);
    assert_int_equal(rs_variant_set_kv(&v, "ssao.seed=4000000000", NULL), RS_OK);
    assert_int_equal(rs_variant_set_kv(&v, "pcss.bias_min=1e-7", NULL), RS_OK);
    assert_int_equal(rs_variant_set_kv(&v, "pcss.points=dir/p \"q\".csv", NULL), RS_OK);

    cJSON *j = rs_variant_to_json(&v);
    char *text = cJSON_PrintUnformatted(j);
    cJSON *j2 = rs_variant_to_json(&v);
    char *text2 = cJSON_PrintUnformatted(j2);
    assert_string_equal(text, text2); /* deterministic */
    assert_non_null(strstr(text, "\"rsm.radius\":0.0734,"));
    assert_non_null(strstr(text, "\"rsm.samples\":77,"));
    assert_non_null(strstr(text, "\"rsm.enabled\":true,"));
    assert_non_null(strstr(text, "\"ssao.enabled\":false,"));
    assert_non_null(strstr(text, "\"pcss.mode\":\"off\","));
    assert_non_null(strstr(text, "\"ssao.seed\":4000000000}"));
    /* sorted */
    assert_true(strncmp(text,
                        "{\"attachments.lightpos\":\"rgba32f\",\"attachments.position\":\"rgba32f\","
                        "\"attachments.rsm\":\"separate\",\"blur.size\":4,",
                        110) == 0);

    /* printed and parsed back */
    cJSON *parsed = cJSON_Parse(text);
    assert_non_null(parsed);
    rs_variant_defaults(&w);
    assert_int_equal(rs_variant_from_json(&w, parsed, "manifest.json"), RS_OK);
    char *ca = rs_variant_canonical(&v), *cb = rs_variant_canonical(&w);
    assert_string_equal(ca, cb);
    assert_true(memcmp(&v.rsm_radius, &w.rsm_radius, sizeof(float)) == 0);
    assert_true(memcmp(&v.pcss_bias_min, &w.pcss_bias_min, sizeof(float)) == 0);
    assert_string_equal(w.pcss_points, "dir/p \"q\".csv");
    /* straight from the unprinted object (raw float items) */
    rs_variant_defaults(&w);
    assert_int_equal(rs_variant_from_json(&w, j, "mem"), RS_OK);
    char *cc = rs_variant_canonical(&w);
    assert_string_equal(ca, cc);
    free(ca);
    free(cb);
    free(cc);
    cJSON_Delete(parsed);
    cJSON_Delete(j);
    cJSON_Delete(j2);
    free(text);
    free(text2);
}

/* Every float reaches the JSON and comes back bit for bit. */
static void test_json_float_exact(void **state)
{
    (void)state;
    uint32_t x = 12345;
    rs_variant v, w;
    rs_variant_defaults(&v);
    for (int i = 0; i < 3000; i++) {
        x = x * 1664525u + 1013904223u;
        float f = (float)((x >> 8) * (1.0 / 16777216.0)) * 1000.0f; /* [0, 1000) */
        if (i % 3 == 1)
            f = ldexpf(f, -(int)(x % 40)); /* small magnitudes */
        v.rsm_intensity = f;
        cJSON *j = rs_variant_to_json(&v);
        char *t = cJSON_PrintUnformatted(j);
        cJSON *p = cJSON_Parse(t);
        rs_variant_defaults(&w);
        assert_int_equal(rs_variant_from_json(&w, p, "t"), RS_OK);
        assert_true(memcmp(&w.rsm_intensity, &f, sizeof f) == 0);
        cJSON_Delete(j);
        cJSON_Delete(p);
        free(t);
    }
}

static void test_json_errors(void **state)
{
    (void)state;
    rs_variant v, w;
    rs_variant_defaults(&v);
    cJSON *j = rs_variant_to_json(&v);

    cJSON_ReplaceItemInObject(j, "rsm.samples", cJSON_CreateString("151"));
    rs_variant_defaults(&w);
    capture_begin();
    int rc = rs_variant_from_json(&w, j, "m.json");
    expect_error(rc, capture_end(), "m.json: rsm.samples=\"151\": not an integer, want 1..1024");

    cJSON_ReplaceItemInObject(j, "rsm.samples", cJSON_CreateNumber(2000));
    capture_begin();
    rc = rs_variant_from_json(&w, j, "m.json");
    expect_error(rc, capture_end(), "m.json: rsm.samples=2000: out of range, want 1..1024");

    cJSON_ReplaceItemInObject(j, "rsm.samples", cJSON_CreateNumber(151));
    cJSON_ReplaceItemInObject(j, "rsm.enabled", cJSON_CreateNumber(1));
    capture_begin();
    rc = rs_variant_from_json(&w, j, "m.json");
    expect_error(rc, capture_end(), "m.json: rsm.enabled=1: not a boolean");

    cJSON_ReplaceItemInObject(j, "rsm.enabled", cJSON_CreateTrue());
    cJSON_ReplaceItemInObject(j, "pcss.mode", cJSON_CreateString("soft"));
    capture_begin();
    rc = rs_variant_from_json(&w, j, "m.json");
    expect_error(rc, capture_end(), "m.json: pcss.mode=soft: unknown value");

    cJSON_ReplaceItemInObject(j, "pcss.mode", cJSON_CreateString("pcf"));
    cJSON_AddNumberToObject(j, "rsm.extra", 1);
    capture_begin();
    rc = rs_variant_from_json(&w, j, "m.json");
    expect_error(rc, capture_end(), "m.json: unknown key 'rsm.extra'");

    cJSON_DeleteItemFromObject(j, "rsm.extra");
    cJSON_DeleteItemFromObject(j, "ssao.noise");
    capture_begin();
    rc = rs_variant_from_json(&w, j, "m.json");
    expect_error(rc, capture_end(), "m.json: missing key 'ssao.noise'");
    cJSON_Delete(j);

    /* keys added after 0.1.0 (ssao.scale, attachments.*) read their default when missing */
    rs_variant_set_kv(&v, "ssao.scale=0.5", NULL);
    rs_variant_set_kv(&v, "attachments.position=rgba16f", NULL);
    rs_variant_set_kv(&v, "attachments.lightpos=rgba16f", NULL);
    rs_variant_set_kv(&v, "attachments.rsm=packed", NULL);
    assert_int_equal(v.att_rsm, RS_RSM_PACKED);
    j = rs_variant_to_json(&v);
    cJSON_DeleteItemFromObject(j, "attachments.rsm");
    cJSON_DeleteItemFromObject(j, "ssao.scale");
    cJSON_DeleteItemFromObject(j, "attachments.position");
    cJSON_DeleteItemFromObject(j, "attachments.lightpos");
    w = v;
    assert_int_equal(rs_variant_from_json(&w, j, "m.json"), RS_OK);
    assert_true(w.ssao_scale == 1.0f);
    assert_int_equal(w.att_position, RS_ATT_RGBA32F);
    assert_int_equal(w.att_lightpos, RS_ATT_RGBA32F);
    assert_int_equal(w.att_rsm, RS_RSM_SEPARATE);
    cJSON_Delete(j);

    /* the pass table's conditions: a value's canonical text, quietly */
    char txt[64], err[256];
    assert_int_equal(
        rs_variant_canonical_value("attachments.rsm", "packed", txt, sizeof txt, err, sizeof err), RS_OK);
    assert_string_equal(txt, "packed");
    assert_int_equal(rs_variant_canonical_value("rsm.enabled", "on", txt, sizeof txt, err, sizeof err),
                     RS_OK);
    assert_string_equal(txt, "true");
    assert_int_equal(rs_variant_canonical_value("attachments.rsm", "pack", txt, sizeof txt, err, sizeof err),
                     RS_ERR);
    assert_non_null(strstr(err, "attachments.rsm=pack: unknown value, want separate|packed"));
    assert_int_equal(
        rs_variant_canonical_value("attachments.rms", "packed", txt, sizeof txt, err, sizeof err), RS_ERR);
    assert_non_null(strstr(err, "unknown key 'attachments.rms'"));
}

static void test_canonical(void **state)
{
    (void)state;
    rs_variant v;
    rs_variant_defaults(&v);
    char *a = rs_variant_canonical(&v);
    char *b = rs_variant_canonical(&v);
    assert_string_equal(a, b);
    const char *head =
        "attachments.lightpos=rgba32f\nattachments.position=rgba32f\nattachments.rsm=separate\nblur.size=4\n"
        "lighting.ambient=0.3\n";
    assert_true(strncmp(a, head, strlen(head)) == 0);
    assert_non_null(strstr(a, "\nrsm.samples=151\n"));
    assert_non_null(strstr(a, "\nrsm.radius=0.09\n"));
    assert_non_null(strstr(a, "\nrsm.weighting=paper\n"));
    assert_non_null(strstr(a, "\nrsm.points=\n"));
    assert_non_null(strstr(a, "\nssao.seed=3\n"));
    int lines = 0;
    for (const char *c = a; *c; c++)
        lines += *c == '\n';
    assert_int_equal(lines, 33);
    assert_int_equal(rs_variant_set_kv(&v, "rsm.samples=150", NULL), RS_OK);
    char *c = rs_variant_canonical(&v);
    assert_string_not_equal(a, c);
    free(a);
    free(b);
    free(c);
}

static void test_validate(void **state)
{
    (void)state;
    rs_variant v;
    rs_variant_defaults(&v);
    assert_int_equal(rs_variant_validate(&v), RS_OK);
    v.rsm_samples = 0;
    capture_begin();
    int rc = rs_variant_validate(&v);
    expect_error(rc, capture_end(), "rsm.samples=0: out of range, want 1..1024");
    rs_variant_defaults(&v);
    v.ssao_radius = NAN;
    capture_begin();
    rc = rs_variant_validate(&v);
    expect_error(rc, capture_end(), "ssao.radius=nan: out of range");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_defaults_match_spec),
        cmocka_unit_test(test_keys_sorted_and_complete),
        cmocka_unit_test(test_preset_seed),
        cmocka_unit_test(test_set_values),
        cmocka_unit_test(test_bools),
        cmocka_unit_test(test_set_errors),
        cmocka_unit_test(test_ini_sections_and_dotted),
        cmocka_unit_test(test_ini_errors),
        cmocka_unit_test(test_json_round_trip),
        cmocka_unit_test(test_json_float_exact),
        cmocka_unit_test(test_json_errors),
        cmocka_unit_test(test_canonical),
        cmocka_unit_test(test_validate),
    };
    return cmocka_run_group_tests(tests, setup_dir, teardown_dir);
}
