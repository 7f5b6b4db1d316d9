/* test_diff.c — metrics, typed tolerances, the tolerance INI and the diff
 * command on synthetic run folders. */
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

#include "cli.h"
#include "diffcore.h"
#include "image.h"
#include "util.h"

static void fill_ramp(rs_layer *l, float scale)
{
    for (int i = 0; i < l->w * l->h * l->channels; i++)
        l->data[i] = scale * (float)(i % 97) / 97.0f;
}

static void identical_is_zero(void **state)
{
    (void)state;
    rs_layer a, b;
    rs_layer_init(&a, "color", 16, 8, 4, 0);
    rs_layer_init(&b, "color", 16, 8, 4, 0);
    fill_ramp(&a, 2.0f);
    fill_ramp(&b, 2.0f);
    rs_metrics m;
    float err[16 * 8];
    rs_diff_layers(&a, &b, RS_KIND_COLOR, (rs_tol){0.02, 0.0}, 0, &m, err);
    assert_true(m.identical);
    assert_true(m.within);
    assert_true(m.max_abs == 0.0);
    assert_true(m.rmse == 0.0);
    assert_int_equal(m.n_fail, 0);
    assert_int_equal(m.n_pix, 16 * 8);
    for (int i = 0; i < 16 * 8; i++)
        assert_true(err[i] == 0.0f);
    rs_layer_free(&a);
    rs_layer_free(&b);
}

static void single_pixel_is_worst(void **state)
{
    (void)state;
    rs_layer a, b;
    rs_layer_init(&a, "color", 16, 8, 4, 0);
    rs_layer_init(&b, "color", 16, 8, 4, 0);
    fill_ramp(&a, 1.0f);
    fill_ramp(&b, 1.0f);
    /* small noise everywhere, one big change at (5, 3) */
    for (int i = 0; i < 16 * 8 * 4; i++)
        b.data[i] += 0.001f;
    b.data[(3 * 16 + 5) * 4 + 1] += 0.5f;
    rs_metrics m;
    float err[16 * 8];
    rs_diff_layers(&a, &b, RS_KIND_COLOR, (rs_tol){0.02, 0.0}, 0, &m, err);
    assert_false(m.identical);
    assert_int_equal(m.worst_x, 5);
    assert_int_equal(m.worst_y, 3);
    assert_int_equal(m.n_fail, 1);
    assert_false(m.within); /* fraction 0 allowed */
    assert_float_equal(m.max_abs, 0.501, 1e-5);
    assert_float_equal(m.worst_b[1] - m.worst_a[1], 0.501, 1e-5);
    assert_float_equal(m.fail_frac, 1.0 / 128.0, 1e-12);
    assert_float_equal(err[3 * 16 + 5], 0.501 / 0.02, 1e-3);
    /* PSNR against peak = max |A| */
    double sum2 = 0, peak = 0;
    for (int i = 0; i < 16 * 8 * 4; i++) {
        double d = (double)b.data[i] - a.data[i];
        sum2 += d * d;
        peak = fmax(peak, fabs(a.data[i]));
    }
    assert_float_equal(m.rmse, sqrt(sum2 / 512.0), 1e-9);
    assert_float_equal(m.peak, peak, 1e-12);
    assert_float_equal(m.psnr, 20 * log10(peak / m.rmse), 1e-9);
    /* allowed fraction 1 %: one pixel of 128 (0.78 %) is within */
    rs_diff_layers(&a, &b, RS_KIND_COLOR, (rs_tol){0.02, 0.01}, 0, &m, NULL);
    assert_true(m.within);
    rs_layer_free(&a);
    rs_layer_free(&b);
}

static void normal_angle_metric(void **state)
{
    (void)state;
    rs_layer a, b;
    rs_layer_init(&a, "normal", 4, 4, 4, 0);
    rs_layer_init(&b, "normal", 4, 4, 4, 0);
    for (int i = 0; i < 16; i++) {
        a.data[i * 4 + 2] = 1.0f;
        b.data[i * 4 + 2] = 1.0f;
    }
    /* pixel 6 rotated by 1 degree about x, pixel 9 by 0.3 degree */
    double t1 = 1.0 * M_PI / 180, t2 = 0.3 * M_PI / 180;
    b.data[6 * 4 + 1] = (float)sin(t1);
    b.data[6 * 4 + 2] = (float)cos(t1);
    b.data[9 * 4 + 1] = (float)sin(t2);
    b.data[9 * 4 + 2] = (float)cos(t2);
    rs_metrics m;
    float err[16];
    rs_diff_layers(&a, &b, RS_KIND_NORMAL, (rs_tol){0.5, 0.0}, 0, &m, err);
    assert_float_equal(m.max_err, 1.0, 1e-3);
    assert_int_equal(m.worst_x, 2);
    assert_int_equal(m.worst_y, 1);
    assert_int_equal(m.n_fail, 1); /* 0.3 deg is within 0.5 */
    assert_float_equal(err[9], 0.3 / 0.5, 1e-2);
    rs_diff_layers(&a, &b, RS_KIND_NORMAL, (rs_tol){2.0, 0.0}, 0, &m, NULL);
    assert_true(m.within);
    /* a zero normal against a unit one is 180 degrees */
    b.data[0] = b.data[1] = b.data[2] = 0;
    rs_diff_layers(&a, &b, RS_KIND_NORMAL, (rs_tol){2.0, 0.0}, 0, &m, NULL);
    assert_float_equal(m.max_err, 180.0, 1e-9);
    assert_false(m.within);
    rs_layer_free(&a);
    rs_layer_free(&b);
}

static void position_relative_to_extent(void **state)
{
    (void)state;
    rs_layer a, b;
    rs_layer_init(&a, "position", 4, 1, 4, 0);
    rs_layer_init(&b, "position", 4, 1, 4, 0);
    /* drawn pixels span a 3 x 4 x 0 box: diagonal 5; pixel 3 is background */
    const float pts[4][4] = {{0, 0, 0, 1}, {3, 4, 0, 1}, {1, 1, 0, 1}, {100, 100, 100, 0}};
    memcpy(a.data, pts, sizeof(pts));
    memcpy(b.data, pts, sizeof(pts));
    assert_float_equal(rs_position_extent(&a), 5.0, 1e-12);
    b.data[2 * 4 + 0] += 0.001f; /* 2e-4 relative */
    rs_metrics m;
    rs_diff_layers(&a, &b, RS_KIND_POSITION, (rs_tol){1e-4, 0.0}, 0, &m, NULL);
    assert_float_equal(m.extent, 5.0, 1e-12);
    assert_float_equal(m.max_err, 0.001 / 5.0, 1e-6);
    assert_false(m.within);
    rs_diff_layers(&a, &b, RS_KIND_POSITION, (rs_tol){1e-3, 0.0}, 0, &m, NULL);
    assert_true(m.within);
    /* coverage change fails whatever the tolerance */
    b.data[3 * 4 + 3] = 1;
    rs_diff_layers(&a, &b, RS_KIND_POSITION, (rs_tol){1.0, 0.0}, 0, &m, NULL);
    assert_false(m.within);
    assert_int_equal(m.worst_x, 3);
    rs_layer_free(&a);
    rs_layer_free(&b);
}

static char tmpdir[256];

static int setup_tmp(void **state)
{
    (void)state;
    snprintf(tmpdir, sizeof(tmpdir), "/tmp/test_diff.XXXXXX");
    return mkdtemp(tmpdir) ? 0 : -1;
}

static int teardown_tmp(void **state)
{
    (void)state;
    rs_remove_tree(tmpdir);
    return 0;
}

static char *write_tmp(const char *name, const char *text)
{
    char *p = rs_path_join(tmpdir, name);
    FILE *f = fopen(p, "w");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
    return p;
}

/* Runs rs_tol_load_ini on TEXT and returns the error line (stderr) or "". */
static int load_ini_text(const char *text, rs_tol_table *t, char *err, size_t cap)
{
    char *p = write_tmp("tol.ini", text);
    char *ep = rs_path_join(tmpdir, "stderr.txt");
    fflush(stderr);
    int saved = dup(2);
    assert_non_null(freopen(ep, "w", stderr));
    rs_error_reset();
    rs_tol_defaults(t);
    int rc = rs_tol_load_ini(t, p);
    fflush(stderr);
    dup2(saved, 2);
    close(saved);
    err[0] = 0;
    FILE *f = fopen(ep, "r");
    if (f) {
        if (!fgets(err, (int)cap, f))
            err[0] = 0;
        fclose(f);
    }
    free(ep);
    free(p);
    return rc;
}

static void tolerance_ini(void **state)
{
    (void)state;
    rs_tol_table t;
    char err[512];
    assert_int_equal(load_ini_text("[normal]\ndegrees = 1\n[color]\nabs = 0.05\nfraction = 0.01\n"
                                   "[lighting.color]\nfraction = 0.2\n",
                                   &t, err, sizeof(err)),
                     RS_OK);
    assert_float_equal(t.kind[RS_KIND_NORMAL].value, 1.0, 0);
    rs_tol c = rs_tol_for(&t, "lighting", "color");
    assert_float_equal(c.value, 0.05, 0);
    assert_float_equal(c.fraction, 0.2, 0);
    c = rs_tol_for(&t, "other", "color");
    assert_float_equal(c.fraction, 0.01, 0);
    /* defaults untouched elsewhere */
    rs_tol_table d;
    rs_tol_defaults(&d);
    assert_float_equal(rs_tol_for(&t, "rsm", "depth").value, d.kind[RS_KIND_DEPTH].value, 0);
    assert_int_equal(rs_tol_kind_of("lightpos"), RS_KIND_LIGHTPOS);
    assert_int_equal(rs_tol_kind_of("whatever"), RS_KIND_COLOR);

    assert_int_equal(load_ini_text("[color]\nabs = 0.1\n[bogus]\nabs = 1\n", &t, err, sizeof(err)), RS_ERR);
    assert_non_null(strstr(err, "tol.ini:4"));
    assert_non_null(strstr(err, "bogus"));
    assert_int_equal(load_ini_text("[normal]\nabs = 1\n", &t, err, sizeof(err)), RS_ERR);
    assert_non_null(strstr(err, "tol.ini:2"));
    assert_non_null(strstr(err, "abs=1"));
    assert_non_null(strstr(err, "degrees"));
    assert_int_equal(load_ini_text("[ao]\nabs = fast\n", &t, err, sizeof(err)), RS_ERR);
    assert_non_null(strstr(err, "abs=fast"));
    assert_int_equal(load_ini_text("[ao]\nfraction = 1.5\n", &t, err, sizeof(err)), RS_ERR);
    assert_non_null(strstr(err, "fraction=1.5"));
    assert_int_equal(load_ini_text("[depth]\nabs = -1\n", &t, err, sizeof(err)), RS_ERR);
    assert_int_equal(load_ini_text("abs = 1\n", &t, err, sizeof(err)), RS_ERR);
    assert_non_null(strstr(err, "tol.ini:1"));
    assert_int_equal(load_ini_text("[position]\nrel 3\n", &t, err, sizeof(err)), RS_ERR);
    assert_non_null(strstr(err, "tol.ini:2"));
    rs_error_reset();
}

/* ---- the command on synthetic run folders ---- */

static void make_run(const char *name, int w, int h, int drop_emissive, float bump)
{
    char *dir = rs_path_join(tmpdir, name);
    assert_int_equal(rs_mkdir_p(dir), RS_OK);
    rs_layer g[3];
    rs_layer_init(&g[0], "position", w, h, 4, 0);
    rs_layer_init(&g[1], "albedo", w, h, 4, 0);
    rs_layer_init(&g[2], "emissive", w, h, 4, 0);
    for (int i = 0; i < w * h; i++) {
        g[0].data[i * 4 + 0] = (float)(i % w);
        g[0].data[i * 4 + 1] = (float)(i / w);
        g[0].data[i * 4 + 3] = 1;
        g[1].data[i * 4 + 0] = 0.5f;
    }
    char *p = rs_path_join(dir, "gbuffer.exr");
    assert_int_equal(rs_exr_write(p, g, drop_emissive ? 2 : 3), RS_OK);
    free(p);
    rs_layer c;
    rs_layer_init(&c, "color", w, h, 4, 0);
    for (int i = 0; i < w * h * 4; i++)
        c.data[i] = 0.25f;
    c.data[(1 * w + 2) * 4] += bump;
    p = rs_path_join(dir, "lighting.exr");
    assert_int_equal(rs_exr_write(p, &c, 1), RS_OK);
    free(p);
    for (int i = 0; i < 3; i++)
        rs_layer_free(&g[i]);
    rs_layer_free(&c);
    free(dir);
}

static int run_diff(const char *a, const char *b, const char *extra1, const char *extra2)
{
    char *pa = rs_path_join(tmpdir, a), *pb = rs_path_join(tmpdir, b);
    char *argv[8] = {"diff", pa, pb, (char *)extra1, (char *)extra2, NULL};
    int argc = 3 + (extra1 != NULL) + (extra2 != NULL);
    fflush(stdout);
    int saved = dup(1), saved2 = dup(2);
    assert_non_null(freopen("/dev/null", "w", stdout));
    assert_non_null(freopen("/dev/null", "w", stderr));
    rs_error_reset();
    int rc = diff_main(argc, argv);
    fflush(stdout);
    fflush(stderr);
    dup2(saved, 1);
    dup2(saved2, 2);
    close(saved);
    close(saved2);
    free(pa);
    free(pb);
    return rc;
}

static void diff_command(void **state)
{
    (void)state;
    make_run("a", 8, 6, 0, 0);
    make_run("a2", 8, 6, 0, 0);
    make_run("tiny", 8, 6, 0, 1e-4f);
    make_run("big", 8, 6, 0, 1.0f);
    make_run("noem", 8, 6, 1, 0);
    make_run("small", 4, 6, 0, 0);
    assert_int_equal(run_diff("a", "a2", NULL, NULL), 0);
    assert_int_equal(run_diff("a", "tiny", NULL, NULL), 0);     /* within 0.02 */
    assert_int_equal(run_diff("a", "tiny", "--same", NULL), 1); /* not bit-identical */
    assert_int_equal(run_diff("a", "a2", "--same", NULL), 0);
    assert_int_equal(run_diff("a", "noem", NULL, NULL), 1);        /* missing attachment */
    assert_int_equal(run_diff("a", "small", NULL, NULL), 1);       /* size mismatch */
    assert_int_equal(run_diff("a", "nonexistent", NULL, NULL), 2); /* bad input */

    /* big: 1 pixel of 48 (2.1 %) over 0.02 -> over; a tolerance file lets it pass */
    char *ini = write_tmp("loose.ini", "[lighting.color]\nfraction = 0.05\n");
    assert_int_equal(run_diff("a", "big", NULL, NULL), 1);
    assert_int_equal(run_diff("a", "big", "--tolerances", ini), 0);
    free(ini);

    /* -o: diff.json names the first diverging pass, report is local-only */
    char *out = rs_path_join(tmpdir, "out");
    assert_int_equal(run_diff("a", "noem", "-o", out), 1);
    char *jp = rs_path_join(out, "diff.json");
    char *json = rs_read_file(jp, NULL);
    assert_non_null(json);
    assert_non_null(strstr(json, "\"first_diverging_pass\":\t\"gbuffer\""));
    assert_non_null(strstr(json, "attachment gbuffer.emissive missing in run B"));
    free(json);
    free(jp);
    char *hp = rs_path_join(out, "report.html");
    char *html = rs_read_file(hp, NULL);
    assert_non_null(html);
    assert_null(strstr(html, "http"));
    assert_non_null(strstr(html, "img/A.gbuffer.emissive.png"));
    assert_non_null(strstr(html, "heat/lighting.color.png"));
    assert_non_null(strstr(html, "First diverging pass: <b>gbuffer</b>"));
    free(html);
    free(hp);
    char *heat = rs_path_join(out, "heat/lighting.color.png");
    assert_true(rs_file_exists(heat));
    free(heat);
    /* worst pixel in saved coordinates */
    assert_int_equal(run_diff("a", "big", "-o", out), 1);
    jp = rs_path_join(out, "diff.json");
    json = rs_read_file(jp, NULL);
    assert_non_null(json);
    assert_non_null(strstr(json, "\"x\":\t2,\n\t\t\t\t\"y\":\t1"));
    free(json);
    free(jp);
    free(out);
}

/* A one-layer pass image NAME.exr with attachment ATT, all VALUE. */
static void write_pass(const char *run, const char *pass, const char *att, float value)
{
    char file[64];
    snprintf(file, sizeof(file), "%s/%s.exr", run, pass);
    char *p = rs_path_join(tmpdir, file);
    rs_layer l;
    rs_layer_init(&l, att, 4, 3, 4, 0);
    for (int i = 0; i < 4 * 3 * 4; i++)
        l.data[i] = value;
    assert_int_equal(rs_exr_write(p, &l, 1), RS_OK);
    rs_layer_free(&l);
    free(p);
}

/* A run whose run.json lists a pass the five of SPEC do not have (tonemap
 * writing display, after lighting) plus a pass image run.json does not list
 * (aaa_debug): tonemap is compared in the run's order, before the unlisted
 * image, although "aaa_debug" sorts first; the first diverging pass follows. */
static void make_tonemap_run(const char *name, float display, float debug)
{
    make_run(name, 8, 6, 0, 0);
    write_pass(name, "tonemap", "display", display);
    write_pass(name, "aaa_debug", "color", debug);
    char rel[64];
    snprintf(rel, sizeof(rel), "%s/run.json", name);
    char *p = write_tmp(rel, "{\"backend\": \"gl\", \"passes\": [{\"name\": \"gbuffer\"}, "
                             "{\"name\": \"lighting\"}, {\"name\": \"tonemap\"}]}\n");
    free(p);
}

static void diff_follows_run_pass_order(void **state)
{
    (void)state;
    make_tonemap_run("t1", 0.5f, 0.0f);
    make_tonemap_run("t2", 0.9f, 1.0f); /* tonemap and aaa_debug differ */
    char *out = rs_path_join(tmpdir, "tout");
    assert_int_equal(run_diff("t1", "t2", "-o", out), 1);
    char *jp = rs_path_join(out, "diff.json");
    char *json = rs_read_file(jp, NULL);
    assert_non_null(json);
    assert_non_null(strstr(json, "\"first_diverging_pass\":\t\"tonemap\""));
    const char *tm = strstr(json, "\"attachment\":\t\"display\"");
    const char *li = strstr(json, "\"pass\":\t\"lighting\"");
    const char *dbg = strstr(json, "\"pass\":\t\"aaa_debug\"");
    assert_true(li && tm && dbg && li < tm && tm < dbg);
    char *hp = rs_path_join(out, "report.html");
    char *html = rs_read_file(hp, NULL);
    assert_non_null(html);
    const char *h_li = strstr(html, "<h2>lighting"), *h_tm = strstr(html, "<h2>tonemap");
    const char *h_dbg = strstr(html, "<h2>aaa_debug");
    assert_true(h_li && h_tm && h_dbg && h_li < h_tm && h_tm < h_dbg);
    assert_non_null(strstr(html, "First diverging pass: <b>tonemap</b>"));
    free(html);
    free(hp);
    free(json);
    free(jp);
    free(out);
}

/* PSNR over covered pixels (bench's seed vs fast table): only the pixels
 * whose cover alpha is 1 count, only their rgb, and the peak is A's max
 * over them. */
static void covered_psnr(void **state)
{
    (void)state;
    rs_layer a, b, cover;
    rs_layer_init(&a, "indirect", 4, 2, 4, 0);
    rs_layer_init(&b, "indirect", 4, 2, 4, 0);
    rs_layer_init(&cover, "indirect", 4, 2, 4, 0);
    for (int i = 0; i < 8; i++) {
        for (int c = 0; c < 3; c++)
            a.data[i * 4 + c] = b.data[i * 4 + c] = 0.1f * (float)(c + 1);
        a.data[i * 4 + 3] = 1.0f;
        b.data[i * 4 + 3] = 0.0f;                 /* alpha differs: not compared */
        cover.data[i * 4 + 3] = i % 2 ? 1.0f : 0; /* pixels 1, 3, 5, 7 covered */
    }
    a.data[0 * 4 + 0] = 50.0f; /* the largest value, uncovered: not the peak */
    b.data[2 * 4 + 1] = 9.0f;  /* an uncovered difference: ignored */
    a.data[3 * 4 + 2] = 0.8f;  /* the peak over the covered pixels */
    b.data[3 * 4 + 2] = 0.5f;  /* differences 0.3 and 0.1 */
    b.data[5 * 4 + 0] = 0.2f;
    rs_metrics m;
    long n = rs_diff_covered(&a, &b, &cover, (rs_tol){0.01, 0}, &m);
    assert_int_equal(n, 4);
    assert_int_equal(m.n_pix, 4);
    double rmse = sqrt((0.3 * 0.3 + 0.1 * 0.1) / 12.0);
    assert_true(fabs(m.peak - 0.8) < 1e-6);
    assert_true(fabs(m.rmse - rmse) < 1e-6);
    assert_true(fabs(m.psnr - 20.0 * log10(0.8 / rmse)) < 1e-4);
    assert_false(m.identical);
    /* identical over the covered pixels (the differences lie outside them) */
    b.data[3 * 4 + 2] = 0.8f;
    b.data[5 * 4 + 0] = 0.1f;
    assert_int_equal(rs_diff_covered(&a, &b, &cover, (rs_tol){0.01, 0}, &m), 4);
    assert_true(m.identical && isinf(m.psnr));
    /* nothing covered: no pixel, PSNR NAN */
    memset(cover.data, 0, 8 * 4 * sizeof(float));
    assert_int_equal(rs_diff_covered(&a, &b, &cover, (rs_tol){0.01, 0}, &m), 0);
    assert_true(isnan(m.psnr));
    rs_layer_free(&a);
    rs_layer_free(&b);
    rs_layer_free(&cover);
}

/* The share of 8-bit pixels whose any channel differs by more than 8. */
static void share_8bit(void **state)
{
    (void)state;
    /* 4 RGB pixels: same; +8 on R (not over); +9 on G; -200 on B */
    const uint8_t a[12] = {10, 20, 30, 10, 20, 30, 10, 20, 30, 10, 20, 230};
    const uint8_t b[12] = {10, 20, 30, 18, 20, 30, 10, 29, 30, 10, 20, 30};
    assert_true(fabs(rs_diff_share8(a, b, 4, 1, 3, 8) - 0.5) < 1e-12);
    assert_true(fabs(rs_diff_share8(a, b, 2, 2, 3, 8) - 0.5) < 1e-12);
    assert_true(fabs(rs_diff_share8(a, b, 4, 1, 3, 7) - 0.75) < 1e-12);
    assert_true(rs_diff_share8(a, a, 4, 1, 3, 8) == 0.0);
    assert_true(rs_diff_share8(a, b, 3, 1, 4, 0) == 1.0); /* as RGBA: 3 pixels, each differs */
    assert_true(rs_diff_share8(a, b, 0, 0, 3, 8) == 0.0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(identical_is_zero),
        cmocka_unit_test(single_pixel_is_worst),
        cmocka_unit_test(normal_angle_metric),
        cmocka_unit_test(position_relative_to_extent),
        cmocka_unit_test(covered_psnr),
        cmocka_unit_test(share_8bit),
        cmocka_unit_test_setup_teardown(tolerance_ini, setup_tmp, teardown_tmp),
        cmocka_unit_test_setup_teardown(diff_command, setup_tmp, teardown_tmp),
        cmocka_unit_test_setup_teardown(diff_follows_run_pass_order, setup_tmp, teardown_tmp),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
