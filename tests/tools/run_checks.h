/* run_checks.h — semantic checks on a run folder (SPEC §3), shared by the
 * backend tests (tests/test_run_gl.c; a Vulkan test includes this file and
 * calls the same functions with "vk").
 *
 * Everything here reads the saved EXRs with rs_exr_read (first row = top;
 * the checks are per pixel, so no flip is needed except for RSM lookups at
 * light-space uv, which are in memory order and flipped here) and selects
 * regions by WORLD position and normal from gbuffer.exr, so the checks do
 * not depend on the camera. Regions are for the Cornell box
 * (CornellBox-Original.obj: walls at x = -1.02 (red) / 1.0 (green),
 * back wall z = -1.04, floor y = 0, tall box x -0.71..0.04, z -0.67..0.09).
 *
 * Header-only (static functions): include it in one test file.
 * Helpers for in-process runs: rc_gen() and rc_run() call gen_main/run_main. */
#ifndef RSMC_RUN_CHECKS_H
#define RSMC_RUN_CHECKS_H

#include <cjson/cJSON.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cli.h"
#include "image.h"
#include "manifest.h"
#include "util.h"

/* ---- running the tool in-process ------------------------------------------ */

/* Calls rsmc SUB with a NULL-terminated list of arguments; returns the exit status. */
static int rc_call(int (*fn)(int, char **), const char *sub, ...)
{
    char *argv[64];
    int argc = 0;
    argv[argc++] = (char *)sub;
    va_list ap;
    va_start(ap, sub);
    const char *s;
    while ((s = va_arg(ap, const char *)) != NULL && argc < 63)
        argv[argc++] = (char *)s;
    va_end(ap);
    argv[argc] = NULL;
    rs_error_reset();
    return fn(argc, argv);
}

/* ---- loading ---------------------------------------------------------------- */

typedef struct rc_pass {
    rs_layer *l;
    int n;
} rc_pass;

static int rc_load(const char *run, const char *pass, rc_pass *out)
{
    char path[2048];
    snprintf(path, sizeof path, "%s/%s.exr", run, pass);
    out->l = NULL;
    out->n = 0;
    return rs_exr_read(path, &out->l, &out->n);
}

static void rc_free(rc_pass *p)
{
    rs_layers_free(p->l, p->n);
    p->l = NULL;
    p->n = 0;
}

static const rs_layer *rc_layer(const rc_pass *p, const char *name)
{
    for (int i = 0; i < p->n; i++)
        if (!strcmp(p->l[i].name, name))
            return &p->l[i];
    return NULL;
}

static const float *rc_px(const rs_layer *l, int x, int y) /* file order (y = 0 top) */
{
    return l->data + ((size_t)y * (size_t)l->w + (size_t)x) * (size_t)l->channels;
}

/* ---- regions ------------------------------------------------------------------ */

/* A region of G-buffer pixels: world position inside [pmin, pmax] and
 * normal with |n . axis| >= ndot (ndot 0: any normal); optional albedo
 * test (white: all of r, g, b >= 0.5). */
typedef struct rc_region {
    float pmin[3], pmax[3];
    float axis[3];
    float ndot;
    int white;
} rc_region;

static int rc_in_region(const rc_pass *g, const rc_region *r, int x, int y)
{
    const rs_layer *pos = rc_layer(g, "position"), *nrm = rc_layer(g, "normal"), *alb = rc_layer(g, "albedo"),
                   *dep = rc_layer(g, "depth");
    if (rc_px(dep, x, y)[0] >= 1.0f)
        return 0;
    const float *p = rc_px(pos, x, y), *n = rc_px(nrm, x, y);
    for (int k = 0; k < 3; k++)
        if (p[k] < r->pmin[k] || p[k] > r->pmax[k])
            return 0;
    if (r->ndot > 0 && fabsf(n[0] * r->axis[0] + n[1] * r->axis[1] + n[2] * r->axis[2]) < r->ndot)
        return 0;
    if (r->white) {
        const float *a = rc_px(alb, x, y);
        if (a[0] < 0.5f || a[1] < 0.5f || a[2] < 0.5f)
            return 0;
    }
    return 1;
}

/* Mean of channel CH of layer L (same size as the G-buffer) over region R;
 * returns the pixel count. CH = -1: mean of (c0 - c1); -2: mean of (c1 - c0);
 * -3: mean luminance (c0 + c1 + c2) / 3. */
static int rc_region_mean(const rc_pass *g, const rc_region *r, const rs_layer *l, int ch, double *mean)
{
    double sum = 0;
    int n = 0;
    const rs_layer *dep = rc_layer(g, "depth");
    for (int y = 0; y < dep->h; y++)
        for (int x = 0; x < dep->w; x++) {
            if (!rc_in_region(g, r, x, y))
                continue;
            const float *v = rc_px(l, x, y);
            double s = ch >= 0    ? v[ch]
                       : ch == -1 ? v[0] - v[1]
                       : ch == -2 ? v[1] - v[0]
                                  : (v[0] + v[1] + v[2]) / 3.0;
            sum += s;
            n++;
        }
    *mean = n ? sum / n : 0.0;
    return n;
}

/* ---- the checks ------------------------------------------------------------------ */

/* Largest | |n| - 1 | over non-background G-buffer pixels; *count = pixels seen. */
static double rc_normal_error(const char *run, int *count)
{
    rc_pass g;
    *count = 0;
    if (rc_load(run, "gbuffer", &g) != RS_OK)
        return 1e9;
    const rs_layer *nrm = rc_layer(&g, "normal"), *dep = rc_layer(&g, "depth");
    double worst = 0;
    for (int y = 0; y < dep->h; y++)
        for (int x = 0; x < dep->w; x++) {
            if (rc_px(dep, x, y)[0] >= 1.0f)
                continue;
            const float *n = rc_px(nrm, x, y);
            double len = sqrt((double)n[0] * n[0] + (double)n[1] * n[1] + (double)n[2] * n[2]);
            if (fabs(len - 1.0) > worst)
                worst = fabs(len - 1.0);
            (*count)++;
        }
    rc_free(&g);
    return worst;
}

/* Largest |albedo - kd| over G-buffer pixels on the left (red) wall. */
static double rc_red_wall_albedo_error(const char *run, const float kd[3], double mean_out[3], int *count)
{
    rc_pass g;
    *count = 0;
    if (rc_load(run, "gbuffer", &g) != RS_OK)
        return 1e9;
    const rc_region wall = {{-1.1f, 0.02f, -1.0f}, {-0.97f, 1.97f, 0.95f}, {1, 0, 0}, 0.9f, 0};
    const rs_layer *alb = rc_layer(&g, "albedo"), *dep = rc_layer(&g, "depth");
    double worst = 0, sum[3] = {0, 0, 0};
    for (int y = 0; y < dep->h; y++)
        for (int x = 0; x < dep->w; x++) {
            if (!rc_in_region(&g, &wall, x, y))
                continue;
            const float *a = rc_px(alb, x, y);
            for (int k = 0; k < 3; k++) {
                sum[k] += a[k];
                if (fabs((double)a[k] - kd[k]) > worst)
                    worst = fabs((double)a[k] - kd[k]);
            }
            (*count)++;
        }
    for (int k = 0; k < 3; k++)
        mean_out[k] = *count ? sum[k] / *count : 0;
    rc_free(&g);
    return worst;
}

/* Colour bleeding: change (ON - OFF) of mean (R - G) of the lighting on
 * white surfaces near the red wall, and of mean (G - R) near the green wall. */
typedef struct rc_bleed {
    double red_on, red_off, green_on, green_off; /* mean R-G (red side), G-R (green side) */
    int n_red, n_green;
} rc_bleed;

static int rc_color_bleed(const char *run_on, const char *run_off, rc_bleed *b)
{
    rc_pass g, lon, loff;
    memset(b, 0, sizeof *b);
    if (rc_load(run_on, "gbuffer", &g) != RS_OK)
        return RS_ERR;
    if (rc_load(run_on, "lighting", &lon) != RS_OK) {
        rc_free(&g);
        return RS_ERR;
    }
    if (rc_load(run_off, "lighting", &loff) != RS_OK) {
        rc_free(&g);
        rc_free(&lon);
        return RS_ERR;
    }
    const rc_region red = {{-0.97f, -0.1f, -1.1f}, {-0.6f, 1.9f, 1.0f}, {0, 0, 0}, 0, 1};
    const rc_region green = {{0.6f, -0.1f, -1.1f}, {0.97f, 1.9f, 1.0f}, {0, 0, 0}, 0, 1};
    const rs_layer *con = rc_layer(&lon, "color"), *coff = rc_layer(&loff, "color");
    b->n_red = rc_region_mean(&g, &red, con, -1, &b->red_on);
    rc_region_mean(&g, &red, coff, -1, &b->red_off);
    b->n_green = rc_region_mean(&g, &green, con, -2, &b->green_on);
    rc_region_mean(&g, &green, coff, -2, &b->green_off);
    rc_free(&g);
    rc_free(&lon);
    rc_free(&loff);
    return RS_OK;
}

/* Shadows: floor pixels whose light-space texel in the RSM sees one of the
 * boxes well above the floor (so they lie behind it from the light, whatever
 * the light direction) versus floor pixels whose texel sees the floor itself
 * away from any shadow edge (lit). Mean luminance of the lighting with
 * shadows ON and OFF in both; n_tall counts shadow pixels behind the tall box. */
typedef struct rc_shadow {
    double shadow_on, shadow_off, lit_on, lit_off;
    int n_shadow, n_lit, n_tall;
} rc_shadow;

static int rc_shadow_behind_box(const char *run_on, const char *run_off, rc_shadow *s)
{
    rc_pass g, r, lon, loff;
    memset(s, 0, sizeof *s);
    if (rc_load(run_on, "gbuffer", &g) != RS_OK)
        return RS_ERR;
    if (rc_load(run_on, "rsm", &r) != RS_OK) {
        rc_free(&g);
        return RS_ERR;
    }
    if (rc_load(run_on, "lighting", &lon) != RS_OK || rc_load(run_off, "lighting", &loff) != RS_OK) {
        rc_free(&g);
        rc_free(&r);
        return RS_ERR;
    }
    const rc_region floor = {{-0.97f, -0.05f, -1.0f}, {0.97f, 0.05f, 0.95f}, {0, 1, 0}, 0.9f, 0};
    const rs_layer *lp = rc_layer(&g, "lightpos"), *rpos = rc_layer(&r, "position"),
                   *rdep = rc_layer(&r, "depth"), *con = rc_layer(&lon, "color"),
                   *coff = rc_layer(&loff, "color"), *dep = rc_layer(&g, "depth");
    double son = 0, soff = 0, lon_ = 0, loff_ = 0;
    for (int y = 0; y < dep->h; y++)
        for (int x = 0; x < dep->w; x++) {
            if (!rc_in_region(&g, &floor, x, y))
                continue;
            const float *l = rc_px(lp, x, y);
            if (l[3] < 0.5f)
                continue;
            int tx = (int)floorf(l[0] * (float)rdep->w), ty = (int)floorf(l[1] * (float)rdep->h);
            if (tx < 0 || ty < 0 || tx >= rdep->w || ty >= rdep->h)
                continue;
            int fy = rdep->h - 1 - ty; /* memory row -> file row */
            const float *rp = rc_px(rpos, tx, fy);
            float rd = rc_px(rdep, tx, fy)[0];
            const float *a = rc_px(con, x, y), *b = rc_px(coff, x, y);
            double lum_on = (a[0] + a[1] + a[2]) / 3.0, lum_off = (b[0] + b[1] + b[2]) / 3.0;
            int on_tall = rp[1] > 0.2f && rp[0] > -0.75f && rp[0] < 0.08f && rp[2] > -0.7f && rp[2] < 0.12f;
            int on_short = rp[1] > 0.2f && rp[0] > -0.09f && rp[0] < 0.74f && rp[2] > -0.04f && rp[2] < 0.79f;
            if ((on_tall || on_short) && rd < l[2] - 0.02f) {
                s->n_tall += on_tall;
                son += lum_on;
                soff += lum_off;
                s->n_shadow++;
            } else if (rp[1] < 0.01f && fabsf(rd - l[2]) < 0.01f) {
                /* the texel sees this floor: lit, away from any edge of the box's shadow */
                int near_edge = 0;
                for (int dy = -3; dy <= 3 && !near_edge; dy++)
                    for (int dx = -3; dx <= 3 && !near_edge; dx++) {
                        int qx = tx + dx, qy = fy + dy;
                        if (qx >= 0 && qy >= 0 && qx < rdep->w && qy < rdep->h &&
                            rc_px(rpos, qx, qy)[1] > 0.01f)
                            near_edge = 1;
                    }
                if (!near_edge) {
                    lon_ += lum_on;
                    loff_ += lum_off;
                    s->n_lit++;
                }
            }
        }
    if (s->n_shadow) {
        s->shadow_on = son / s->n_shadow;
        s->shadow_off = soff / s->n_shadow;
    }
    if (s->n_lit) {
        s->lit_on = lon_ / s->n_lit;
        s->lit_off = loff_ / s->n_lit;
    }
    rc_free(&g);
    rc_free(&r);
    rc_free(&lon);
    rc_free(&loff);
    return RS_OK;
}

/* SSAO: mean ao (PASS = "ssao" or "blur") on the floor along the walls
 * (floor-wall corners: within 0.08 of the left, right or back wall) and on
 * open floor (front left, >= 0.3 from the left wall and the tall box). */
typedef struct rc_ao {
    double corner, open;
    int n_corner, n_open;
} rc_ao;

static int rc_ao_corner(const char *run, const char *pass, rc_ao *o)
{
    rc_pass g, a;
    memset(o, 0, sizeof *o);
    if (rc_load(run, "gbuffer", &g) != RS_OK)
        return RS_ERR;
    if (rc_load(run, pass, &a) != RS_OK) {
        rc_free(&g);
        return RS_ERR;
    }
    const rc_region corners[3] = {
        {{-1.1f, -0.05f, -0.9f}, {-0.94f, 0.05f, 0.95f}, {0, 1, 0}, 0.9f, 0}, /* left wall */
        {{0.92f, -0.05f, -0.9f}, {1.1f, 0.05f, 0.95f}, {0, 1, 0}, 0.9f, 0},   /* right wall */
        {{-1.1f, -0.05f, -1.1f}, {1.1f, 0.05f, -0.96f}, {0, 1, 0}, 0.9f, 0},  /* back wall */
    };
    const rc_region open = {{-0.72f, -0.05f, 0.4f}, {-0.3f, 0.05f, 0.95f}, {0, 1, 0}, 0.9f, 0};
    const rs_layer *ao = rc_layer(&a, "ao");
    double sum = 0;
    for (int i = 0; i < 3; i++) {
        double m;
        int n = rc_region_mean(&g, &corners[i], ao, 0, &m);
        sum += m * n;
        o->n_corner += n;
    }
    o->corner = o->n_corner ? sum / o->n_corner : 0;
    o->n_open = rc_region_mean(&g, &open, ao, 0, &o->open);
    rc_free(&g);
    rc_free(&a);
    return RS_OK;
}

/* Non-empty render: G-buffer pixels with geometry. */
static int rc_covered_pixels(const char *run)
{
    rc_pass g;
    if (rc_load(run, "gbuffer", &g) != RS_OK)
        return -1;
    const rs_layer *dep = rc_layer(&g, "depth");
    int n = 0;
    for (int i = 0; i < dep->w * dep->h; i++)
        n += dep->data[i] < 1.0f;
    rc_free(&g);
    return n;
}

/* 1 when the files are byte-identical. */
static int rc_same_file(const char *a, const char *b)
{
    size_t na = 0, nb = 0;
    char *da = rs_read_file_quiet(a, &na), *db = rs_read_file_quiet(b, &nb);
    int same = da && db && na == nb && !memcmp(da, db, na);
    free(da);
    free(db);
    return same;
}

/* Every EXR and PNG of RUN_A identical to RUN_B's; run.json identical
 * once the time fields are removed. Returns the number of differing files. */
/* Files that differ between two runs of the passes of M: every EXR, every
 * PNG preview, the overview, and run.json but for its times. */
static int rc_runs_identical(const char *run_a, const char *run_b, const rt_manifest *m)
{
    char pa[2048], pb[2048];
    int diffs = 0;
    for (int i = 0; i < m->n_passes; i++) {
        const rt_pass_desc *p = &m->passes[i];
        snprintf(pa, sizeof pa, "%s/%s.exr", run_a, p->name);
        snprintf(pb, sizeof pb, "%s/%s.exr", run_b, p->name);
        diffs += !rc_same_file(pa, pb);
        for (int k = 0; k < p->n_outputs; k++) {
            snprintf(pa, sizeof pa, "%s/png/%s.%s.png", run_a, p->name, p->outputs[k].name);
            snprintf(pb, sizeof pb, "%s/png/%s.%s.png", run_b, p->name, p->outputs[k].name);
            diffs += !rc_same_file(pa, pb);
        }
    }
    snprintf(pa, sizeof pa, "%s/overview.png", run_a);
    snprintf(pb, sizeof pb, "%s/overview.png", run_b);
    diffs += !rc_same_file(pa, pb);
    /* run.json: equal but for times */
    char *ja, *jb;
    snprintf(pa, sizeof pa, "%s/run.json", run_a);
    snprintf(pb, sizeof pb, "%s/run.json", run_b);
    ja = rs_read_file_quiet(pa, NULL);
    jb = rs_read_file_quiet(pb, NULL);
    cJSON *a = ja ? cJSON_Parse(ja) : NULL, *b = jb ? cJSON_Parse(jb) : NULL;
    if (!a || !b) {
        diffs++;
    } else {
        cJSON *both[2] = {a, b};
        for (int k = 0; k < 2; k++) {
            cJSON_DeleteItemFromObject(both[k], "wall_ms");
            cJSON_DeleteItemFromObject(both[k], "frame_wall_ms");
            cJSON_DeleteItemFromObject(both[k], "frame_wall_ms_median");
            cJSON_DeleteItemFromObject(both[k], "frame_cpu_ms");
            cJSON_DeleteItemFromObject(both[k], "frame_cpu_ms_median");
            cJSON *p;
            cJSON_ArrayForEach(p, cJSON_GetObjectItem(both[k], "passes"))
            {
                cJSON_DeleteItemFromObject(p, "gpu_ms_mean");
                cJSON_DeleteItemFromObject(p, "gpu_ms_median");
                cJSON_DeleteItemFromObject(p, "gpu_ms_frames");
            }
        }
        diffs += !cJSON_Compare(a, b, 1);
    }
    cJSON_Delete(a);
    cJSON_Delete(b);
    free(ja);
    free(jb);
    return diffs;
}

#endif
