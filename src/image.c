/* image.c — layers, 8-bit previews, the overview sheet and heat maps.
 * EXR I/O lives in image_exr.c, PNG I/O in image_png.c. Every mapping here
 * is plain float arithmetic in a fixed order, so the bytes are the same on
 * every run. */
#include "image.h"
#include "util.h"

#include <assert.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- layers ----------------------------------------------------------- */

void rs_layer_init(rs_layer *l, const char *name, int w, int h, int channels, int is_depth)
{
    static const char *rgba[4] = {"R", "G", "B", "A"};
    assert(l && name && w > 0 && h > 0 && channels >= 1 && channels <= 4);
    assert(strlen(name) < sizeof l->name);
    memset(l, 0, sizeof *l);
    snprintf(l->name, sizeof l->name, "%s", name);
    l->channels = channels;
    l->w = w;
    l->h = h;
    for (int c = 0; c < channels; c++)
        snprintf(l->chan[c], sizeof l->chan[c], "%s", rgba[c]);
    if (channels == 1)
        snprintf(l->chan[0], sizeof l->chan[0], "%s", is_depth ? "Z" : "Y");
    l->data = rs_calloc((size_t)w * (size_t)h * (size_t)channels, sizeof(float));
}

void rs_layer_free(rs_layer *l)
{
    if (!l)
        return;
    free(l->data);
    l->data = NULL;
}

void rs_layers_free(rs_layer *l, int n)
{
    if (!l)
        return;
    for (int i = 0; i < n; i++)
        rs_layer_free(&l[i]);
    free(l);
}

int rs_layer_find(const rs_layer *layers, int n, const char *name)
{
    for (int i = 0; i < n; i++)
        if (strcmp(layers[i].name, name) == 0)
            return i;
    return -1;
}

void rs_layer_flip_rows(rs_layer *l)
{
    size_t row = (size_t)l->w * (size_t)l->channels;
    float *tmp = rs_malloc(row * sizeof(float));
    for (int y = 0; y < l->h / 2; y++) {
        float *a = l->data + (size_t)y * row, *b = l->data + (size_t)(l->h - 1 - y) * row;
        memcpy(tmp, a, row * sizeof(float));
        memcpy(a, b, row * sizeof(float));
        memcpy(b, tmp, row * sizeof(float));
    }
    free(tmp);
}

/* ---- previews --------------------------------------------------------- */

static uint8_t to8(float v) /* linear [0,1] -> 0..255, NaN -> 0 */
{
    if (!(v > 0.0f))
        return 0;
    if (v >= 1.0f)
        return 255;
    return (uint8_t)(v * 255.0f + 0.5f);
}

uint8_t rs_srgb8(float x)
{
    if (!(x > 0.0f))
        return 0;
    if (x >= 1.0f)
        return 255;
    double v = x <= 0.0031308f ? 12.92 * x : 1.055 * pow(x, 1.0 / 2.4) - 0.055;
    return to8((float)v);
}

typedef enum { PV_COLOR, PV_CLAMP_SRGB, PV_DISPLAY, PV_POSITION, PV_NORMAL, PV_DEPTH, PV_GREY, PV_LIGHTPOS } pv_kind;

static pv_kind kind_of(const char *s)
{
    static const struct {
        const char *key;
        pv_kind kind;
    } table[] = {
        {"lightpos", PV_LIGHTPOS},   {"position", PV_POSITION}, {"normal", PV_NORMAL},
        {"depth", PV_DEPTH},         {"albedo", PV_CLAMP_SRGB}, {"flux", PV_CLAMP_SRGB},
        {"emissive", PV_CLAMP_SRGB}, {"color", PV_COLOR},       {"ao", PV_GREY},
        {"display", PV_DISPLAY},
    };
    for (size_t i = 0; i < RS_COUNT(table); i++)
        if (strstr(s, table[i].key))
            return table[i].kind;
    return PV_COLOR;
}

/* rgb of pixel I: 1 channel repeats, 2 channels leave blue 0. */
static void pixel_rgb(const rs_layer *l, size_t i, float v[3])
{
    const float *p = l->data + i * (size_t)l->channels;
    v[0] = p[0];
    v[1] = l->channels >= 2 ? p[1] : p[0];
    v[2] = l->channels >= 3 ? p[2] : (l->channels == 1 ? p[0] : 0.0f);
}

static int any_nan(const float v[3])
{
    return isnan(v[0]) || isnan(v[1]) || isnan(v[2]);
}

static int all_zero(const float *p, int n)
{
    for (int c = 0; c < n; c++)
        if (p[c] != 0.0f)
            return 0;
    return 1;
}

static float reinhard(float x)
{
    if (!(x > 0.0f))
        return 0.0f;
    if (isinf(x))
        return 1.0f;
    return x / (1.0f + x);
}

static void preview_position(const rs_layer *l, uint8_t *out)
{
    size_t n = (size_t)l->w * (size_t)l->h;
    float lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
    float v[3];
    for (size_t i = 0; i < n; i++) {
        pixel_rgb(l, i, v);
        if (all_zero(l->data + i * (size_t)l->channels, l->channels))
            continue;
        for (int c = 0; c < 3; c++)
            if (isfinite(v[c])) {
                lo[c] = fminf(lo[c], v[c]);
                hi[c] = fmaxf(hi[c], v[c]);
            }
    }
    for (size_t i = 0; i < n; i++) {
        uint8_t *o = out + 3 * i;
        pixel_rgb(l, i, v);
        if (all_zero(l->data + i * (size_t)l->channels, l->channels)) {
            o[0] = o[1] = o[2] = 0;
            continue;
        }
        for (int c = 0; c < 3; c++) {
            float t = hi[c] > lo[c] ? (v[c] - lo[c]) / (hi[c] - lo[c]) : 0.5f;
            o[c] = to8(t);
        }
    }
}

static void preview_depth(const rs_layer *l, uint8_t *out)
{
    size_t n = (size_t)l->w * (size_t)l->h;
    size_t st = (size_t)l->channels;
    float lo = INFINITY, hi = -INFINITY;
    for (size_t i = 0; i < n; i++) {
        float d = l->data[i * st];
        if (d < 1.0f && isfinite(d)) {
            lo = fminf(lo, d);
            hi = fmaxf(hi, d);
        }
    }
    for (size_t i = 0; i < n; i++) {
        float d = l->data[i * st];
        uint8_t g;
        if (isnan(d)) {
            out[3 * i] = 255, out[3 * i + 1] = 0, out[3 * i + 2] = 255;
            continue;
        }
        if (!(d < 1.0f) || !isfinite(d)) {
            g = 0;
        } else {
            float t = hi > lo ? (d - lo) / (hi - lo) : 0.0f;
            g = to8((255.0f - t * 215.0f) / 255.0f); /* near 255, far 40 */
        }
        out[3 * i] = out[3 * i + 1] = out[3 * i + 2] = g;
    }
}

void rs_preview(const rs_layer *l, const char *kind, uint8_t *out)
{
    assert(l && l->data && out && l->channels >= 1);
    pv_kind k = kind_of(kind ? kind : l->name);
    if (k == PV_POSITION) {
        preview_position(l, out);
    } else if (k == PV_DEPTH) {
        preview_depth(l, out);
    }
    size_t n = (size_t)l->w * (size_t)l->h;
    for (size_t i = 0; i < n; i++) {
        uint8_t *o = out + 3 * i;
        float v[3];
        pixel_rgb(l, i, v);
        if (k != PV_DEPTH && any_nan(v)) {
            o[0] = 255, o[1] = 0, o[2] = 255;
            continue;
        }
        switch (k) {
        case PV_POSITION:
        case PV_DEPTH:
            break;
        case PV_COLOR:
            for (int c = 0; c < 3; c++)
                o[c] = rs_srgb8(reinhard(v[c]));
            break;
        case PV_CLAMP_SRGB:
            for (int c = 0; c < 3; c++)
                o[c] = rs_srgb8(v[c]);
            break;
        case PV_DISPLAY: /* already encoded for a display (a tonemap pass's rgba8) */
            for (int c = 0; c < 3; c++)
                o[c] = to8(v[c]);
            break;
        case PV_NORMAL:
            if (v[0] == 0.0f && v[1] == 0.0f && v[2] == 0.0f) {
                o[0] = o[1] = o[2] = 0;
                break;
            }
            for (int c = 0; c < 3; c++)
                o[c] = to8(v[c] * 0.5f + 0.5f);
            break;
        case PV_GREY:
            o[0] = o[1] = o[2] = to8(v[0]);
            break;
        case PV_LIGHTPOS:
            for (int c = 0; c < 3; c++)
                o[c] = to8(v[c]);
            break;
        }
    }
}

/* ---- heat map --------------------------------------------------------- */

void rs_heatmap(const float *err, int w, int h, float scale, uint8_t *rgb_out)
{
    static const uint8_t ramp[5][3] = {{0, 0, 0}, {0, 0, 255}, {255, 0, 0}, {255, 255, 0}, {255, 255, 255}};
    size_t n = (size_t)w * (size_t)h;
    for (size_t i = 0; i < n; i++) {
        uint8_t *o = rgb_out + 3 * i;
        float e = err[i];
        if (isnan(e)) {
            o[0] = 255, o[1] = 0, o[2] = 255;
            continue;
        }
        float t = scale > 0.0f ? e / scale : (e > 0.0f ? 1.0f : 0.0f);
        if (!(t > 0.0f))
            t = 0.0f;
        if (t > 1.0f)
            t = 1.0f;
        float s = t * 4.0f;
        int k = (int)s;
        if (k > 3)
            k = 3;
        float f = s - (float)k;
        for (int c = 0; c < 3; c++) {
            float a = ramp[k][c], b = ramp[k + 1][c];
            o[c] = (uint8_t)(a + (b - a) * f + 0.5f);
        }
    }
}

/* ---- overview sheet --------------------------------------------------- */

#define GUTTER RS_OVERVIEW_GUTTER

static const uint8_t GUTTER_RGB[3] = {32, 32, 32};
static const uint8_t TEXT_RGB[3] = {220, 220, 220};

/* 5x7 glyphs, one byte per row, bit 4 = leftmost column. */
static const struct {
    char c;
    uint8_t rows[7];
} FONT[] = {
    {'A', {0x0e, 0x11, 0x11, 0x1f, 0x11, 0x11, 0x11}}, {'D', {0x1e, 0x11, 0x11, 0x11, 0x11, 0x11, 0x1e}},
    {'E', {0x1f, 0x10, 0x10, 0x1e, 0x10, 0x10, 0x1f}}, {'F', {0x1f, 0x10, 0x10, 0x1e, 0x10, 0x10, 0x10}},
    {'H', {0x11, 0x11, 0x11, 0x1f, 0x11, 0x11, 0x11}}, {'I', {0x0e, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0e}},
    {'L', {0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1f}}, {'M', {0x11, 0x1b, 0x15, 0x15, 0x11, 0x11, 0x11}},
    {'N', {0x11, 0x19, 0x15, 0x13, 0x11, 0x11, 0x11}}, {'O', {0x0e, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0e}},
    {'P', {0x1e, 0x11, 0x11, 0x1e, 0x10, 0x10, 0x10}}, {'R', {0x1e, 0x11, 0x11, 0x1e, 0x14, 0x12, 0x11}},
    {'S', {0x0f, 0x10, 0x10, 0x0e, 0x01, 0x01, 0x1e}}, {'T', {0x1f, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04}},
    {'U', {0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0e}}, {'X', {0x11, 0x11, 0x0a, 0x04, 0x0a, 0x11, 0x11}},
    /* the rest of A-Z, 0-9 and - . _ for the pass table's panel labels */
    {'B', {0x1e, 0x11, 0x11, 0x1e, 0x11, 0x11, 0x1e}}, {'C', {0x0e, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0e}},
    {'G', {0x0e, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0f}}, {'J', {0x07, 0x02, 0x02, 0x02, 0x02, 0x12, 0x0c}},
    {'K', {0x11, 0x12, 0x14, 0x18, 0x14, 0x12, 0x11}}, {'Q', {0x0e, 0x11, 0x11, 0x11, 0x15, 0x12, 0x0d}},
    {'V', {0x11, 0x11, 0x11, 0x11, 0x11, 0x0a, 0x04}}, {'W', {0x11, 0x11, 0x11, 0x15, 0x15, 0x15, 0x0a}},
    {'Y', {0x11, 0x11, 0x0a, 0x04, 0x04, 0x04, 0x04}}, {'Z', {0x1f, 0x01, 0x02, 0x04, 0x08, 0x10, 0x1f}},
    {'0', {0x0e, 0x11, 0x13, 0x15, 0x19, 0x11, 0x0e}}, {'1', {0x04, 0x0c, 0x04, 0x04, 0x04, 0x04, 0x0e}},
    {'2', {0x0e, 0x11, 0x01, 0x02, 0x04, 0x08, 0x1f}}, {'3', {0x1f, 0x02, 0x04, 0x02, 0x01, 0x11, 0x0e}},
    {'4', {0x02, 0x06, 0x0a, 0x12, 0x1f, 0x02, 0x02}}, {'5', {0x1f, 0x10, 0x1e, 0x01, 0x01, 0x11, 0x0e}},
    {'6', {0x06, 0x08, 0x10, 0x1e, 0x11, 0x11, 0x0e}}, {'7', {0x1f, 0x01, 0x02, 0x04, 0x08, 0x08, 0x08}},
    {'8', {0x0e, 0x11, 0x11, 0x0e, 0x11, 0x11, 0x0e}}, {'9', {0x0e, 0x11, 0x11, 0x0f, 0x01, 0x02, 0x0c}},
    {'-', {0x00, 0x00, 0x00, 0x1f, 0x00, 0x00, 0x00}}, {'.', {0x00, 0x00, 0x00, 0x00, 0x00, 0x0c, 0x0c}},
    {'_', {0x00, 0x00, 0x00, 0x00, 0x00, 0x00, 0x1f}},
};

static int font_scale(int panel)
{
    return panel >= 160 ? 2 : 1;
}

void rs_overview_size(int n_panels, int panel, int *w, int *h)
{
    *w = n_panels * panel + (n_panels + 1) * GUTTER;
    *h = panel + 3 * GUTTER + 7 * font_scale(panel);
}

typedef struct sheet {
    uint8_t *px;
    int w, h;
} sheet;

static void put(sheet *s, int x, int y, const uint8_t rgb[3])
{
    if (x < 0 || y < 0 || x >= s->w || y >= s->h)
        return;
    memcpy(s->px + 3 * ((size_t)y * (size_t)s->w + (size_t)x), rgb, 3);
}

/* Draws TEXT centred in [x0, x0 + width) with its top at Y. */
static void draw_text(sheet *s, int x0, int width, int y, const char *text, int scale)
{
    int len = (int)strlen(text);
    int tw = len * 6 * scale - scale;
    int x = x0 + (width - tw) / 2;
    if (x < x0)
        x = x0;
    for (int i = 0; i < len; i++, x += 6 * scale) {
        const uint8_t *rows = NULL;
        for (size_t g = 0; g < RS_COUNT(FONT); g++)
            if (FONT[g].c == text[i])
                rows = FONT[g].rows;
        if (!rows)
            continue;
        for (int r = 0; r < 7; r++)
            for (int c = 0; c < 5; c++) {
                if (!(rows[r] & (0x10 >> c)) || x + c * scale >= x0 + width)
                    continue;
                for (int dy = 0; dy < scale; dy++)
                    for (int dx = 0; dx < scale; dx++)
                        put(s, x + c * scale + dx, y + r * scale + dy, TEXT_RGB);
            }
    }
}

/* Scales the preview of L to fit PANEL x PANEL, centred at (X0, Y0). */
static void draw_panel(sheet *s, int x0, int y0, int panel, const rs_layer *l, const char *kind)
{
    static const uint8_t black[3] = {0, 0, 0};
    for (int y = 0; y < panel; y++)
        for (int x = 0; x < panel; x++)
            put(s, x0 + x, y0 + y, black);
    if (!l || !l->data || l->w < 1 || l->h < 1)
        return;
    int sw = l->w, sh = l->h, dw, dh;
    if (sw >= sh) {
        dw = panel;
        dh = (int)(((int64_t)sh * panel + sw / 2) / sw);
    } else {
        dh = panel;
        dw = (int)(((int64_t)sw * panel + sh / 2) / sh);
    }
    if (dw < 1)
        dw = 1;
    if (dh < 1)
        dh = 1;
    uint8_t *src = rs_malloc((size_t)sw * (size_t)sh * 3);
    rs_preview(l, kind, src);
    int ox = x0 + (panel - dw) / 2, oy = y0 + (panel - dh) / 2;
    for (int y = 0; y < dh; y++) {
        int ya = (int)((int64_t)y * sh / dh), yb = (int)((int64_t)(y + 1) * sh / dh);
        if (yb <= ya)
            yb = ya + 1;
        for (int x = 0; x < dw; x++) {
            int xa = (int)((int64_t)x * sw / dw), xb = (int)((int64_t)(x + 1) * sw / dw);
            if (xb <= xa)
                xb = xa + 1;
            uint32_t sum[3] = {0, 0, 0}, cnt = 0;
            for (int yy = ya; yy < yb; yy++)
                for (int xx = xa; xx < xb; xx++, cnt++)
                    for (int c = 0; c < 3; c++)
                        sum[c] += src[3 * ((size_t)yy * (size_t)sw + (size_t)xx) + (size_t)c];
            uint8_t rgb[3];
            for (int c = 0; c < 3; c++)
                rgb[c] = (uint8_t)((sum[c] + cnt / 2) / cnt);
            put(s, ox + x, oy + y, rgb);
        }
    }
    free(src);
}

int rs_overview_write(const char *path, const rs_overview_panel *panels, int n_panels, int panel)
{
    if (panel < 8 || panel > 4096) {
        rs_error("%s: cannot write: overview panel=%d, want 8..4096", path, panel);
        return RS_ERR;
    }
    if (n_panels < 1 || n_panels > RS_OVERVIEW_MAX_PANELS) {
        rs_error("%s: cannot write: %d overview panels, want 1..%d", path, n_panels, RS_OVERVIEW_MAX_PANELS);
        return RS_ERR;
    }
    sheet s;
    rs_overview_size(n_panels, panel, &s.w, &s.h);
    s.px = rs_malloc((size_t)s.w * (size_t)s.h * 3);
    for (size_t i = 0; i < (size_t)s.w * (size_t)s.h; i++)
        memcpy(s.px + 3 * i, GUTTER_RGB, 3);
    int scale = font_scale(panel);
    for (int p = 0; p < n_panels; p++) {
        int x0 = GUTTER + p * (panel + GUTTER);
        draw_panel(&s, x0, GUTTER, panel, panels[p].layer, NULL);
        draw_text(&s, x0, panel, 2 * GUTTER + panel, panels[p].label ? panels[p].label : "", scale);
    }
    int rc = rs_png_write(path, s.w, s.h, 3, s.px);
    free(s.px);
    return rc;
}
