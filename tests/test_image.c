/* test_image.c — EXR/PNG round trips, determinism, error paths, preview
 * mappings, heat map and the overview sheet. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "image.h"
#include "util.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static char g_dir[256];

static int setup_dir(void **state)
{
    (void)state;
    const char *t = getenv("TMPDIR");
    snprintf(g_dir, sizeof g_dir, "%s/rsmc-test-image-XXXXXX", t && *t ? t : "/tmp");
    return mkdtemp(g_dir) ? 0 : -1;
}

static int teardown_dir(void **state)
{
    (void)state;
    return rs_remove_tree(g_dir);
}

static char *tmp_path(const char *name)
{
    return rs_path_join(g_dir, name);
}

/* memmem is a GNU extension; this is enough for small files. */
static const char *find_bytes(const char *hay, size_t n, const char *needle, size_t m)
{
    for (size_t i = 0; m <= n && i + m <= n; i++)
        if (memcmp(hay + i, needle, m) == 0)
            return hay + i;
    return NULL;
}

/* A deterministic, awkward float: negatives, halfs, huge, tiny, inf, NaN. */
static float nasty(uint32_t i)
{
    uint32_t x = i * 2654435761u + 12345u;
    switch (i % 8) {
    case 0:
        return (float)(int)(x % 2001) - 1000.0f;
    case 1:
        return rs_half_to_float((uint16_t)((x >> 7) & 0x7bff)); /* finite half */
    case 2:
        return -1.0e30f * (float)(x % 7 + 1);
    case 3:
        return FLT_MAX * ((x & 1) ? 1.0f : -1.0f);
    case 4:
        return FLT_MIN / (float)(x % 5 + 2); /* denormal */
    case 5:
        return (float)x / 4294967296.0f - 0.5f;
    case 6:
        return (x & 3) == 0 ? INFINITY : (x & 3) == 1 ? -0.0f : 1.0f / 3.0f;
    default:
        return (x & 1) ? NAN : 0.1f;
    }
}

static void fill_layer(rs_layer *l, uint32_t seed)
{
    size_t n = (size_t)l->w * l->h * l->channels;
    for (size_t i = 0; i < n; i++)
        l->data[i] = nasty((uint32_t)i + seed);
}

enum { W = 37, H = 19 };

enum { NL = 6 };

static void make_layers(rs_layer ls[NL])
{
    rs_layer_init(&ls[0], "position", W, H, 4, 0);
    rs_layer_init(&ls[1], "normal", W, H, 4, 0);
    rs_layer_init(&ls[2], "depth", W, H, 1, 1);
    rs_layer_init(&ls[3], "ao", W, H, 1, 0);
    rs_layer_init(&ls[4], "albedo", W, H, 3, 0);
    rs_layer_init(&ls[5], "uv", W, H, 2, 0);
    for (int i = 0; i < NL; i++)
        fill_layer(&ls[i], (uint32_t)(i * 1000));
}

static void free_layers(rs_layer ls[NL])
{
    for (int i = 0; i < NL; i++)
        rs_layer_free(&ls[i]);
}

static void test_layer_init(void **state)
{
    (void)state;
    rs_layer l;
    rs_layer_init(&l, "depth", 3, 2, 1, 1);
    assert_string_equal(l.chan[0], "Z");
    assert_int_equal(l.w * l.h * l.channels, 6);
    assert_true(l.data[5] == 0.0f);
    rs_layer_free(&l);
    rs_layer_init(&l, "ao", 3, 2, 1, 0);
    assert_string_equal(l.chan[0], "Y");
    rs_layer_free(&l);
    rs_layer_init(&l, "color", 3, 2, 4, 0);
    assert_string_equal(l.chan[0], "R");
    assert_string_equal(l.chan[3], "A");
    rs_layer_free(&l);
}

static void test_exr_roundtrip(void **state)
{
    (void)state;
    rs_layer ls[NL];
    make_layers(ls);
    char *path = tmp_path("rt.exr");
    rs_error_reset();
    assert_int_equal(rs_exr_write(path, ls, NL), RS_OK);
    assert_int_equal(rs_error_count(), 0);
    rs_layer *in = NULL;
    int n = 0;
    assert_int_equal(rs_exr_read(path, &in, &n), RS_OK);
    assert_int_equal(n, NL);
    /* layers come back in sorted channel-list order */
    const char *order[NL] = {"albedo", "ao", "depth", "normal", "position", "uv"};
    for (int i = 0; i < NL; i++)
        assert_string_equal(in[i].name, order[i]);
    for (int i = 0; i < NL; i++) {
        int j = rs_layer_find(in, n, ls[i].name);
        assert_true(j >= 0);
        assert_int_equal(in[j].w, W);
        assert_int_equal(in[j].h, H);
        assert_int_equal(in[j].channels, ls[i].channels);
        for (int c = 0; c < ls[i].channels; c++)
            assert_string_equal(in[j].chan[c], ls[i].chan[c]);
        /* bit-exact, NaNs and -0 included */
        assert_memory_equal(in[j].data, ls[i].data, sizeof(float) * (size_t)W * H * ls[i].channels);
    }
    assert_int_equal(rs_layer_find(in, n, "nope"), -1);
    rs_layers_free(in, n);
    free_layers(ls);
    free(path);
}

static void test_exr_rows_and_1x1(void **state)
{
    (void)state;
    /* one column, many rows: more than one 16-line ZIP chunk */
    rs_layer l;
    rs_layer_init(&l, "color", 1, 40, 4, 0);
    for (int i = 0; i < 160; i++)
        l.data[i] = (float)i;
    char *path = tmp_path("tall.exr");
    assert_int_equal(rs_exr_write(path, &l, 1), RS_OK);
    rs_layer *in = NULL;
    int n = 0;
    assert_int_equal(rs_exr_read(path, &in, &n), RS_OK);
    assert_int_equal(n, 1);
    assert_int_equal(in[0].h, 40);
    assert_memory_equal(in[0].data, l.data, 160 * sizeof(float));
    rs_layers_free(in, n);
    rs_layer_free(&l);
    free(path);

    rs_layer one;
    rs_layer_init(&one, "ao", 1, 1, 1, 0);
    one.data[0] = -2.5f;
    path = tmp_path("one.exr");
    assert_int_equal(rs_exr_write(path, &one, 1), RS_OK);
    assert_int_equal(rs_exr_read(path, &in, &n), RS_OK);
    assert_int_equal(n, 1);
    assert_string_equal(in[0].chan[0], "Y");
    assert_true(in[0].data[0] == -2.5f);
    rs_layers_free(in, n);
    rs_layer_free(&one);
    free(path);

    /* a layer named "" is written as bare "R","G","B","A" and read back */
    rs_layer bare;
    rs_layer_init(&bare, "", 2, 2, 4, 0);
    for (int i = 0; i < 16; i++)
        bare.data[i] = (float)i - 3.0f;
    path = tmp_path("bare.exr");
    assert_int_equal(rs_exr_write(path, &bare, 1), RS_OK);
    size_t len;
    char *bytes = rs_read_file(path, &len);
    assert_non_null(find_bytes(bytes, len, "chlist", 6));
    assert_null(find_bytes(bytes, len, ".R", 3));
    free(bytes);
    assert_int_equal(rs_exr_read(path, &in, &n), RS_OK);
    assert_int_equal(n, 1);
    assert_string_equal(in[0].name, "");
    assert_memory_equal(in[0].data, bare.data, 16 * sizeof(float));
    rs_layers_free(in, n);
    rs_layer_free(&bare);
    free(path);
}

static void test_exr_deterministic(void **state)
{
    (void)state;
    rs_layer ls[NL];
    make_layers(ls);
    char *a = tmp_path("a.exr"), *b = tmp_path("b.exr");
    assert_int_equal(rs_exr_write(a, ls, NL), RS_OK);
    assert_int_equal(rs_exr_write(b, ls, NL), RS_OK);
    size_t la, lb;
    char *da = rs_read_file(a, &la), *db = rs_read_file(b, &lb);
    assert_non_null(da);
    assert_non_null(db);
    assert_int_equal(la, lb);
    assert_memory_equal(da, db, la);
    /* EXR magic, and the channel list sorted: ao.Y < depth.Z < normal.A < position.R */
    assert_int_equal((unsigned char)da[0], 0x76);
    const char *names[] = {"ao.Y", "depth.Z", "normal.A", "normal.R", "position.A", "position.R"};
    const char *prev = da;
    for (size_t i = 0; i < RS_COUNT(names); i++) {
        const char *p = find_bytes(da, la, names[i], strlen(names[i]) + 1);
        assert_non_null(p);
        assert_true(p > prev);
        prev = p;
    }
    /* no leftover temporary file */
    char *tmp = rs_sprintf("%s.tmp-%ld", a, (long)getpid());
    assert_false(rs_file_exists(tmp));
    free(tmp);
    free(da);
    free(db);
    free(a);
    free(b);
    free_layers(ls);
}

static void write_bytes(const char *path, const void *data, size_t len)
{
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(data, 1, len, f), len);
    fclose(f);
}

static void expect_read_fails(const char *path)
{
    rs_layer *in = (rs_layer *)1;
    int n = 7;
    rs_error_reset();
    assert_int_equal(rs_exr_read(path, &in, &n), RS_ERR);
    assert_int_equal(rs_error_count(), 1);
    assert_null(in);
    assert_int_equal(n, 0);
    rs_error_reset();
}

/* A 3x2 RGBA HALF file (channels "R","G","B","A", ZIP, stored raw since
 * it does not shrink) written by OpenEXR's C++ RgbaOutputFile; pixel i is
 * (i + 0.5, -i, 2i + 0.25, 1 - i/8). OpenEXR 3.1.5's own HALF -> FLOAT
 * interleaved unpacker swaps these channels, so this guards our unpacker. */
static const unsigned char HALF_RGBA_EXR[] = {
    0x76, 0x2f, 0x31, 0x01, 0x02, 0x00, 0x00, 0x00, 0x63, 0x68, 0x61, 0x6e, 0x6e, 0x65, 0x6c, 0x73, 0x00,
    0x63, 0x68, 0x6c, 0x69, 0x73, 0x74, 0x00, 0x49, 0x00, 0x00, 0x00, 0x41, 0x00, 0x01, 0x00, 0x00, 0x00,
    0x00, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x42, 0x00, 0x01, 0x00, 0x00,
    0x00, 0x00, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x47, 0x00, 0x01, 0x00,
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x52, 0x00, 0x01,
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x00, 0x63,
    0x6f, 0x6d, 0x70, 0x72, 0x65, 0x73, 0x73, 0x69, 0x6f, 0x6e, 0x00, 0x63, 0x6f, 0x6d, 0x70, 0x72, 0x65,
    0x73, 0x73, 0x69, 0x6f, 0x6e, 0x00, 0x01, 0x00, 0x00, 0x00, 0x03, 0x64, 0x61, 0x74, 0x61, 0x57, 0x69,
    0x6e, 0x64, 0x6f, 0x77, 0x00, 0x62, 0x6f, 0x78, 0x32, 0x69, 0x00, 0x10, 0x00, 0x00, 0x00, 0x00, 0x00,
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x02, 0x00, 0x00, 0x00, 0x01, 0x00, 0x00, 0x00, 0x64, 0x69, 0x73,
    0x70, 0x6c, 0x61, 0x79, 0x57, 0x69, 0x6e, 0x64, 0x6f, 0x77, 0x00, 0x62, 0x6f, 0x78, 0x32, 0x69, 0x00,
    0x10, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x02, 0x00, 0x00, 0x00, 0x01,
    0x00, 0x00, 0x00, 0x6c, 0x69, 0x6e, 0x65, 0x4f, 0x72, 0x64, 0x65, 0x72, 0x00, 0x6c, 0x69, 0x6e, 0x65,
    0x4f, 0x72, 0x64, 0x65, 0x72, 0x00, 0x01, 0x00, 0x00, 0x00, 0x00, 0x70, 0x69, 0x78, 0x65, 0x6c, 0x41,
    0x73, 0x70, 0x65, 0x63, 0x74, 0x52, 0x61, 0x74, 0x69, 0x6f, 0x00, 0x66, 0x6c, 0x6f, 0x61, 0x74, 0x00,
    0x04, 0x00, 0x00, 0x00, 0x00, 0x00, 0x80, 0x3f, 0x73, 0x63, 0x72, 0x65, 0x65, 0x6e, 0x57, 0x69, 0x6e,
    0x64, 0x6f, 0x77, 0x43, 0x65, 0x6e, 0x74, 0x65, 0x72, 0x00, 0x76, 0x32, 0x66, 0x00, 0x08, 0x00, 0x00,
    0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x73, 0x63, 0x72, 0x65, 0x65, 0x6e, 0x57, 0x69,
    0x6e, 0x64, 0x6f, 0x77, 0x57, 0x69, 0x64, 0x74, 0x68, 0x00, 0x66, 0x6c, 0x6f, 0x61, 0x74, 0x00, 0x04,
    0x00, 0x00, 0x00, 0x00, 0x00, 0x80, 0x3f, 0x00, 0x53, 0x01, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x00,
    0x00, 0x00, 0x00, 0x30, 0x00, 0x00, 0x00, 0x00, 0x3c, 0x00, 0x3b, 0x00, 0x3a, 0x00, 0x34, 0x80, 0x40,
    0x40, 0x44, 0x00, 0x80, 0x00, 0xbc, 0x00, 0xc0, 0x00, 0x38, 0x00, 0x3e, 0x00, 0x41, 0x00, 0x39, 0x00,
    0x38, 0x00, 0x36, 0x40, 0x46, 0x20, 0x48, 0x20, 0x49, 0x00, 0xc2, 0x00, 0xc4, 0x00, 0xc5, 0x00, 0x43,
    0x80, 0x44, 0x80, 0x45};

static void test_exr_read_half_foreign(void **state)
{
    (void)state;
    char *path = tmp_path("half.exr");
    write_bytes(path, HALF_RGBA_EXR, sizeof HALF_RGBA_EXR);
    rs_layer *in = NULL;
    int n = 0;
    assert_int_equal(rs_exr_read(path, &in, &n), RS_OK);
    assert_int_equal(n, 1);
    assert_string_equal(in[0].name, "");
    assert_int_equal(in[0].w, 3);
    assert_int_equal(in[0].h, 2);
    assert_int_equal(in[0].channels, 4);
    assert_string_equal(in[0].chan[0], "R");
    assert_string_equal(in[0].chan[1], "G");
    assert_string_equal(in[0].chan[2], "B");
    assert_string_equal(in[0].chan[3], "A");
    for (int i = 0; i < 6; i++) {
        const float *p = in[0].data + 4 * i;
        assert_true(p[0] == (float)i + 0.5f);
        assert_true(p[1] == -(float)i);
        assert_true(p[2] == 2.0f * (float)i + 0.25f);
        assert_true(p[3] == 1.0f - (float)i * 0.125f);
    }
    rs_layers_free(in, n);
    free(path);
}

static void test_exr_bad_files(void **state)
{
    (void)state;
    char *path = tmp_path("bad.exr");
    write_bytes(path, "this is not an image\n", 21);
    expect_read_fails(path);
    write_bytes(path, "", 0);
    expect_read_fails(path);
    char *missing = tmp_path("missing.exr");
    expect_read_fails(missing);
    free(missing);

    rs_layer ls[NL];
    make_layers(ls);
    char *good = tmp_path("good.exr");
    assert_int_equal(rs_exr_write(good, ls, NL), RS_OK);
    size_t len;
    char *data = rs_read_file(good, &len);
    assert_non_null(data);
    size_t cuts[] = {8, 30, 200, len / 2, len - 1};
    for (size_t i = 0; i < RS_COUNT(cuts); i++) {
        write_bytes(path, data, cuts[i]);
        expect_read_fails(path);
    }
    /* corrupt the compressed pixel data */
    memset(data + len - 64, 0xa5, 48);
    write_bytes(path, data, len);
    expect_read_fails(path);
    free(data);
    free(good);
    free(path);
    free_layers(ls);
}

static void test_exr_write_errors(void **state)
{
    (void)state;
    rs_layer ls[NL];
    make_layers(ls);
    rs_error_reset();
    assert_int_equal(rs_exr_write("/nonexistent-rsmc-dir/x.exr", ls, NL), RS_ERR);
    assert_int_equal(rs_error_count(), 1);
    /* duplicate channel */
    rs_error_reset();
    rs_layer two[2] = {ls[2], ls[2]};
    char *path = tmp_path("dup.exr");
    assert_int_equal(rs_exr_write(path, two, 2), RS_ERR);
    assert_int_equal(rs_error_count(), 1);
    assert_false(rs_file_exists(path));
    /* size mismatch */
    rs_layer small;
    rs_layer_init(&small, "flux", 4, 4, 4, 0);
    rs_layer mix[2] = {ls[0], small};
    rs_error_reset();
    assert_int_equal(rs_exr_write(path, mix, 2), RS_ERR);
    assert_int_equal(rs_error_count(), 1);
    rs_error_reset();
    rs_layer_free(&small);
    free(path);
    free_layers(ls);
}

static void test_png_roundtrip(void **state)
{
    (void)state;
    for (int comps = 3; comps <= 4; comps++) {
        size_t n = (size_t)W * H * comps;
        uint8_t *px = rs_malloc(n);
        for (size_t i = 0; i < n; i++)
            px[i] = (uint8_t)(i * 7 + i / 13);
        char *a = tmp_path("a.png"), *b = tmp_path("b.png");
        assert_int_equal(rs_png_write(a, W, H, comps, px), RS_OK);
        assert_int_equal(rs_png_write(b, W, H, comps, px), RS_OK);
        int w, h, c;
        uint8_t *in = NULL;
        assert_int_equal(rs_png_read(a, &w, &h, &c, &in), RS_OK);
        assert_int_equal(w, W);
        assert_int_equal(h, H);
        assert_int_equal(c, comps);
        assert_memory_equal(in, px, n);
        size_t la, lb;
        char *da = rs_read_file(a, &la), *db = rs_read_file(b, &lb);
        assert_int_equal(la, lb);
        assert_memory_equal(da, db, la);
        assert_null(find_bytes(da, la, "tIME", 4));
        free(da);
        free(db);
        free(in);
        free(px);
        free(a);
        free(b);
    }
}

static void test_png_errors(void **state)
{
    (void)state;
    char *path = tmp_path("bad.png");
    int w, h, c;
    uint8_t *px = NULL;
    write_bytes(path, "GIF89a....", 10);
    rs_error_reset();
    assert_int_equal(rs_png_read(path, &w, &h, &c, &px), RS_ERR);
    assert_int_equal(rs_error_count(), 1);
    assert_null(px);
    /* truncated PNG */
    uint8_t img[4 * 4 * 3] = {1, 2, 3};
    assert_int_equal(rs_png_write(path, 4, 4, 3, img), RS_OK);
    size_t len;
    char *data = rs_read_file(path, &len);
    write_bytes(path, data, len - 20);
    rs_error_reset();
    assert_int_equal(rs_png_read(path, &w, &h, &c, &px), RS_ERR);
    assert_int_equal(rs_error_count(), 1);
    assert_null(px);
    rs_error_reset();
    assert_int_equal(rs_png_write("/nonexistent-rsmc-dir/x.png", 4, 4, 3, img), RS_ERR);
    assert_int_equal(rs_error_count(), 1);
    rs_error_reset();
    free(data);
    free(path);
}

static void set_px(rs_layer *l, int i, float r, float g, float b, float a)
{
    float v[4] = {r, g, b, a};
    for (int c = 0; c < l->channels; c++)
        l->data[i * l->channels + c] = v[c];
}

static void assert_rgb(const uint8_t *o, int i, int r, int g, int b)
{
    assert_int_equal(o[3 * i], r);
    assert_int_equal(o[3 * i + 1], g);
    assert_int_equal(o[3 * i + 2], b);
}

static void test_preview_mappings(void **state)
{
    (void)state;
    uint8_t o[3 * 4];
    rs_layer l;

    rs_layer_init(&l, "normal", 4, 1, 4, 0);
    set_px(&l, 0, 0, 0, 1, 0);
    set_px(&l, 1, 0, 0, 0, 0); /* background */
    set_px(&l, 2, -1, 1, 0, 0);
    set_px(&l, 3, NAN, 0, 0, 0);
    rs_preview(&l, NULL, o);
    assert_rgb(o, 0, 128, 128, 255);
    assert_rgb(o, 1, 0, 0, 0);
    assert_rgb(o, 2, 0, 255, 128);
    assert_rgb(o, 3, 255, 0, 255);
    rs_layer_free(&l);

    rs_layer_init(&l, "depth", 4, 1, 1, 1);
    l.data[0] = 0.2f, l.data[1] = 0.5f, l.data[2] = 1.0f, l.data[3] = 0.35f;
    rs_preview(&l, NULL, o);
    assert_rgb(o, 0, 255, 255, 255); /* near: bright */
    assert_rgb(o, 1, 40, 40, 40);    /* far: dark */
    assert_rgb(o, 2, 0, 0, 0);       /* cleared: black */
    assert_true(o[9] > 40 && o[9] < 255);
    rs_layer_free(&l);

    rs_layer_init(&l, "color", 4, 1, 4, 0);
    set_px(&l, 0, 0, 0, 0, 1);
    set_px(&l, 1, 1e6f, 1e6f, INFINITY, 1);
    set_px(&l, 2, 1, -5, 0.001f, 1);
    set_px(&l, 3, 0.25f, 0.5f, 1.0f / 3.0f, 1);
    rs_preview(&l, NULL, o);
    assert_rgb(o, 0, 0, 0, 0);
    assert_rgb(o, 1, 255, 255, 255);
    /* Reinhard 1 -> 0.5 -> sRGB 0.7354 -> 188; 0.001 -> 0.000999 -> 12.92x -> 3 */
    assert_rgb(o, 2, 188, 0, 3);
    /* Reinhard 0.25 -> 0.2 -> 124, 0.5 -> 1/3 -> 156, 1/3 -> 0.25 -> 137 */
    assert_rgb(o, 3, 124, 156, 137);
    rs_layer_free(&l);

    rs_layer_init(&l, "flux", 2, 1, 4, 0);
    set_px(&l, 0, 1, 0.5f, 2, 1);
    set_px(&l, 1, 0.0031308f, 0.2158605f, -1, 1); /* sRGB 0.04045, 0.5 */
    rs_preview(&l, NULL, o);
    assert_rgb(o, 0, 255, 188, 255);
    assert_rgb(o, 1, 10, 128, 0);
    rs_layer_free(&l);

    rs_layer_init(&l, "position", 4, 1, 4, 0);
    set_px(&l, 0, 0, 0, 0, 0);
    set_px(&l, 1, 1, 2, 3, 1);
    set_px(&l, 2, 3, 2, 5, 1);
    set_px(&l, 3, 2, 2, 4, 1);
    rs_preview(&l, NULL, o);
    assert_rgb(o, 0, 0, 0, 0);
    assert_rgb(o, 1, 0, 128, 0);
    assert_rgb(o, 2, 255, 128, 255);
    assert_rgb(o, 3, 128, 128, 128);
    rs_layer_free(&l);

    rs_layer_init(&l, "ao", 4, 1, 1, 0);
    l.data[0] = 0, l.data[1] = 0.5f, l.data[2] = 1.5f, l.data[3] = -1;
    rs_preview(&l, NULL, o);
    assert_rgb(o, 0, 0, 0, 0);
    assert_rgb(o, 1, 128, 128, 128);
    assert_rgb(o, 2, 255, 255, 255);
    assert_rgb(o, 3, 0, 0, 0);
    /* explicit kind overrides the name */
    rs_preview(&l, "color", o);
    assert_rgb(o, 2, 203, 203, 203); /* 1.5/2.5 = 0.6 -> sRGB 0.7965 -> 203 */
    rs_layer_free(&l);

    rs_layer_init(&l, "lightpos", 1, 1, 4, 0);
    set_px(&l, 0, 0.5f, 2, -1, 1);
    rs_preview(&l, NULL, o);
    assert_rgb(o, 0, 128, 255, 0);
    rs_layer_free(&l);
}

static void test_heatmap(void **state)
{
    (void)state;
    float e[7] = {0, 0.5f, 1.0f, 2.0f, 4.0f, 100, NAN};
    uint8_t o[3 * 7];
    rs_heatmap(e, 7, 1, 2.0f, o);
    assert_rgb(o, 0, 0, 0, 0);
    assert_rgb(o, 1, 0, 0, 255);
    assert_rgb(o, 2, 255, 0, 0);
    assert_rgb(o, 3, 255, 255, 255);
    assert_rgb(o, 4, 255, 255, 255);
    assert_rgb(o, 6, 255, 0, 255);
    rs_heatmap(e, 7, 1, 0.0f, o);
    assert_rgb(o, 0, 0, 0, 0);
    assert_rgb(o, 1, 255, 255, 255);
    float f = 1.5f;
    rs_heatmap(&f, 1, 1, 2.0f, o);
    assert_rgb(o, 0, 255, 255, 0);
}

static void test_flip_rows(void **state)
{
    (void)state;
    rs_layer l;
    rs_layer_init(&l, "ao", 2, 3, 1, 0);
    for (int i = 0; i < 6; i++)
        l.data[i] = (float)i;
    rs_layer_flip_rows(&l);
    const float want[6] = {4, 5, 2, 3, 0, 1};
    assert_memory_equal(l.data, want, sizeof want);
    rs_layer_flip_rows(&l);
    assert_true(l.data[0] == 0 && l.data[5] == 5);
    rs_layer_free(&l);
}

static void test_overview(void **state)
{
    (void)state;
    enum { P = 64 };
    rs_layer d, pos, nrm, flux, col;
    rs_layer_init(&d, "depth", 32, 32, 1, 1);
    rs_layer_init(&pos, "position", 32, 32, 4, 0);
    rs_layer_init(&nrm, "normal", 32, 32, 4, 0);
    rs_layer_init(&flux, "flux", 32, 32, 4, 0);
    rs_layer_init(&col, "color", 40, 20, 4, 0); /* not square: letterboxed */
    for (int i = 0; i < 32 * 32; i++) {
        d.data[i] = (float)(i % 32) / 40.0f;
        set_px(&pos, i, (float)(i % 32), (float)(i / 32), 1, 1);
        set_px(&nrm, i, 0, 0, 1, 0);
        set_px(&flux, i, 1, 0, 0, 1);
    }
    for (int i = 0; i < 40 * 20; i++)
        set_px(&col, i, 0, 1, 0, 1);
    char *path = tmp_path("overview.png");
    const rs_overview_panel panels[5] = {
        {&d, "RSM DEPTH"}, {&pos, "RSM POSITION"}, {&nrm, "RSM NORMAL"}, {&flux, "RSM FLUX"}, {&col, "FINAL"}};
    assert_int_equal(rs_overview_write(path, panels, 5, P), RS_OK);
    int w, h, c, ew, eh;
    uint8_t *px = NULL;
    assert_int_equal(rs_png_read(path, &w, &h, &c, &px), RS_OK);
    rs_overview_size(5, P, &ew, &eh);
    assert_int_equal(w, 5 * P + 6 * RS_OVERVIEW_GUTTER);
    assert_int_equal(w, ew);
    assert_int_equal(h, eh);
    assert_true(h >= P + 2 * RS_OVERVIEW_GUTTER);
    assert_int_equal(c, 3);
    const int G = RS_OVERVIEW_GUTTER, mid = G + P / 2;
#define AT(x, y) (px + 3 * ((size_t)(y) * (size_t)w + (size_t)(x)))
    assert_rgb(AT(0, 0), 0, 32, 32, 32);                            /* gutter */
    assert_rgb(AT(G + 2 * (P + G) + P / 2, mid), 0, 128, 128, 255); /* normal */
    assert_rgb(AT(G + 3 * (P + G) + P / 2, mid), 0, 255, 0, 0);     /* flux */
    assert_rgb(AT(G + 4 * (P + G) + P / 2, mid), 0, 0, 188, 0);     /* colour 1 -> 188 */
    assert_rgb(AT(G + 4 * (P + G) + P / 2, G + 2), 0, 0, 0, 0);     /* letterbox */
    assert_rgb(AT(G + P + G / 2, mid), 0, 32, 32, 32);              /* between panels */
    /* depth: left (near) brighter than right (far) */
    assert_true(AT(G + 1, mid)[0] > AT(G + P - 2, mid)[0]);
    /* a label pixel exists under the first panel */
    int lit = 0;
    for (int y = P + 2 * G; y < h; y++)
        for (int x = G; x < G + P; x++)
            lit += AT(x, y)[0] == 220;
    assert_true(lit > 10);
#undef AT
    free(px);
    free(path);
    rs_layer_free(&d);
    rs_layer_free(&pos);
    rs_layer_free(&nrm);
    rs_layer_free(&flux);
    rs_layer_free(&col);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_layer_init),
        cmocka_unit_test(test_exr_roundtrip),
        cmocka_unit_test(test_exr_rows_and_1x1),
        cmocka_unit_test(test_exr_deterministic),
        cmocka_unit_test(test_exr_read_half_foreign),
        cmocka_unit_test(test_exr_bad_files),
        cmocka_unit_test(test_exr_write_errors),
        cmocka_unit_test(test_png_roundtrip),
        cmocka_unit_test(test_png_errors),
        cmocka_unit_test(test_preview_mappings),
        cmocka_unit_test(test_heatmap),
        cmocka_unit_test(test_flip_rows),
        cmocka_unit_test(test_overview),
    };
    return cmocka_run_group_tests(tests, setup_dir, teardown_dir);
}
