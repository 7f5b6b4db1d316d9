/* scene_texture.c — albedo textures for the scene: stb_image decoding to
 * RGBA8, rows flipped so row 0 is v = 0, and the full mip chain made on the
 * CPU (2x2 box filter in linear light, sRGB re-encoded; odd sizes halve with
 * floor and clamp the reads). stb_image is compiled here, static, so no other
 * module's copy can clash with it. */
#include "scene.h"
#include "util.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#if defined(__GNUC__)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#pragma GCC diagnostic ignored "-Wsign-compare"
#pragma GCC diagnostic ignored "-Wshadow"
#pragma GCC diagnostic ignored "-Wmissing-field-initializers"
#pragma GCC diagnostic ignored "-Wimplicit-fallthrough"
#pragma GCC diagnostic ignored "-Wunused-parameter"
#pragma GCC diagnostic ignored "-Wunused-but-set-variable"
#pragma GCC diagnostic ignored "-Wpedantic"
#pragma GCC diagnostic ignored "-Wformat-nonliteral"
#endif
#define STB_IMAGE_STATIC
#define STB_IMAGE_IMPLEMENTATION
#define STBI_NO_HDR
#define STBI_NO_LINEAR
#define STBI_FAILURE_USERMSG
#include <stb_image.h>
#if defined(__GNUC__)
#pragma GCC diagnostic pop
/* static stb functions we do not call are reported at the end of the unit */
#pragma GCC diagnostic ignored "-Wunused-function"
#endif

/* sRGB byte -> linear, and the linear value at each midpoint between two
 * consecutive sRGB bytes, so encoding is a table search (exact and the same
 * on every machine that computes the tables the same). */
static float srgb_to_lin[256];
static float srgb_mid[256]; /* srgb_mid[k] = linear((k - 0.5) / 255), k >= 1 */
static int tables_ready;

static double decode_srgb(double c)
{
    return c <= 0.04045 ? c / 12.92 : pow((c + 0.055) / 1.055, 2.4);
}

static void init_tables(void)
{
    if (tables_ready)
        return;
    for (int i = 0; i < 256; i++) {
        srgb_to_lin[i] = (float)decode_srgb(i / 255.0);
        srgb_mid[i] = i == 0 ? 0.0f : (float)decode_srgb((i - 0.5) / 255.0);
    }
    tables_ready = 1;
}

static uint8_t encode_srgb(float v)
{
    /* largest k with srgb_mid[k] <= v */
    int lo = 0, hi = 255;
    while (lo < hi) {
        int mid = (lo + hi + 1) / 2;
        if (srgb_mid[mid] <= v)
            lo = mid;
        else
            hi = mid - 1;
    }
    return (uint8_t)lo;
}

static void build_mips(rs_texture *t)
{
    init_tables();
    while (t->levels < 16) {
        int l = t->levels - 1;
        int sw = t->w[l], sh = t->h[l];
        if (sw == 1 && sh == 1)
            break;
        int dw = sw > 1 ? sw / 2 : 1, dh = sh > 1 ? sh / 2 : 1;
        const uint8_t *src = t->pixels[l];
        uint8_t *dst = rs_malloc((size_t)dw * dh * 4);
        for (int y = 0; y < dh; y++) {
            int y0 = 2 * y < sh ? 2 * y : sh - 1;
            int y1 = 2 * y + 1 < sh ? 2 * y + 1 : sh - 1;
            for (int x = 0; x < dw; x++) {
                int x0 = 2 * x < sw ? 2 * x : sw - 1;
                int x1 = 2 * x + 1 < sw ? 2 * x + 1 : sw - 1;
                const uint8_t *p[4] = {
                    src + ((size_t)y0 * sw + x0) * 4,
                    src + ((size_t)y0 * sw + x1) * 4,
                    src + ((size_t)y1 * sw + x0) * 4,
                    src + ((size_t)y1 * sw + x1) * 4,
                };
                uint8_t *o = dst + ((size_t)y * dw + x) * 4;
                for (int c = 0; c < 3; c++) {
                    float s = srgb_to_lin[p[0][c]] + srgb_to_lin[p[1][c]] + srgb_to_lin[p[2][c]] +
                              srgb_to_lin[p[3][c]];
                    o[c] = encode_srgb(s * 0.25f);
                }
                o[3] = (uint8_t)((p[0][3] + p[1][3] + p[2][3] + p[3][3] + 2) / 4);
            }
        }
        t->w[l + 1] = dw;
        t->h[l + 1] = dh;
        t->pixels[l + 1] = dst;
        t->levels++;
    }
}

int rs_texture_from_rgba8(rs_texture *t, const char *name, const uint8_t *rgba, int w, int h, int flip)
{
    memset(t, 0, sizeof *t);
    snprintf(t->path, sizeof t->path, "%s", name);
    size_t row = (size_t)w * 4;
    uint8_t *p = rs_malloc(row * h);
    for (int y = 0; y < h; y++)
        memcpy(p + row * y, rgba + row * (flip ? h - 1 - y : y), row);
    t->levels = 1;
    t->w[0] = w;
    t->h[0] = h;
    t->pixels[0] = p;
    build_mips(t);
    return RS_OK;
}

static int from_stbi(rs_texture *t, const char *name, stbi_uc *img, int w, int h)
{
    if (!img) {
        rs_warn("%s: cannot decode texture: %s; material left untextured", name, stbi_failure_reason());
        return RS_ERR;
    }
    if (w <= 0 || h <= 0 || w > 65536 || h > 65536) {
        stbi_image_free(img);
        rs_warn("%s: texture size %dx%d out of range; material left untextured", name, w, h);
        return RS_ERR;
    }
    /* stb's first row is the top of the image; ours is v = 0 (bottom). */
    rs_texture_from_rgba8(t, name, img, w, h, 1);
    stbi_image_free(img);
    return RS_OK;
}

int rs_texture_load_file(rs_texture *t, const char *path)
{
    size_t len = 0;
    char *data = rs_read_file_quiet(path, &len);
    if (!data || len > 0x7fffffff) {
        free(data);
        rs_warn("%s: cannot read texture; material left untextured", path);
        return RS_ERR;
    }
    int w = 0, h = 0, n = 0;
    stbi_uc *img = stbi_load_from_memory((const stbi_uc *)data, (int)len, &w, &h, &n, 4);
    free(data);
    return from_stbi(t, path, img, w, h);
}

int rs_texture_load_memory(rs_texture *t, const char *name, const void *data, size_t len)
{
    if (len > 0x7fffffff) {
        rs_warn("%s: texture too large; material left untextured", name);
        return RS_ERR;
    }
    int w = 0, h = 0, n = 0;
    stbi_uc *img = stbi_load_from_memory((const stbi_uc *)data, (int)len, &w, &h, &n, 4);
    return from_stbi(t, name, img, w, h);
}

void rs_texture_free(rs_texture *t)
{
    for (int i = 0; i < t->levels && i < 16; i++)
        free(t->pixels[i]);
    memset(t, 0, sizeof *t);
}
