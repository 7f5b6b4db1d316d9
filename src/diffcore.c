/* diffcore.c — tolerances, per-attachment metrics, heatmaps and the result's
 * summary, shared by `rsmc diff` (diff.c), `rsmc ref` (ref.c) and the report
 * (report.c); see diffcore.h. It renders nothing and calls none of them. */
#include <assert.h>
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <ini.h>

#include "diffcore.h"
#include "util.h"

/* Default tolerances per attachment kind, measured across gl / vk / gl-spirv
 * (Mesa llvmpipe / lavapipe, 2026-12-14; tables and commands in
 * docs/EQUIVALENCE.md): seed variant, Cornell box 512x512, bunny, sponza and
 * conference room 256x256, rsm.size 256, all three backend pairs, plus the
 * variant matrix of tests/cli/equivalence.sh. Every difference is either
 * bulk rounding (most pixels, tiny) or an outlier (a pixel where the two
 * rasterisers or a comparison pick differently: an SSAO sample or a shadow
 * lookup flipping at its threshold, coincident faces of different materials
 * in the conference room). The value bounds the bulk, about 5x its worst;
 * the fraction bounds the outliers, 3-10x their worst:
 *   position  worst 5.2e-5 rel (conference rsm; 2.3e-5 gbuffer)  -> 3e-4
 *   normal    worst 0.22 deg (conference gbuffer; 0.04 elsewhere) -> 1 deg;
 *             outliers 0.029 % (conference rsm, coincident faces)  -> 0.2 %
 *   depth     worst 1.36e-5 (conference rsm, D32F ortho)           -> 5e-5
 *   lightpos  worst 1.5e-5                                         -> 1e-4
 *   ao        bulk 1.5e-3 (half floats); outliers 0.021 = 1/48 (one
 *             SSAO sample) on 0.017 % (sponza)                     -> 0.01, 0.1 %
 *   color     bulk < 2e-3; outliers (shadow / SSAO flips, coincident
 *             faces) up to 0.74 on 0.017 % (conference)            -> 0.01, 0.1 %
 *   flux      bulk 9.8e-4; outliers 0.081 % (conference rsm)       -> 0.01, 0.5 %
 *   albedo, emissive  bulk 4.9e-4; one outlier pixel (0.0015 %)    -> 0.01, 0.1 %
 * Absolute colour bounds assume HDR values below 16 (one half-float ulp is
 * 0.0078 up to 16): for brighter scenes pass --tolerances. Negative checks
 * (docs/EQUIVALENCE.md, tests/cli/equivalence.sh): rsm.intensity 1.0 vs 1.1,
 * ssao.radius 0.5 vs 0.6, ssao.bias 0.025 vs 0.03, rsm.radius 0.09 vs 0.1
 * and a one-pixel camera shift all fail. */
static const rs_tol default_tol[RS_KIND_COUNT] = {
    [RS_KIND_POSITION] = {3e-4, 0.001}, /* relative to the scene extent */
    [RS_KIND_NORMAL] = {1.0, 0.002},    /* degrees */
    [RS_KIND_DEPTH] = {5e-5, 0.001},    /* absolute */
    [RS_KIND_AO] = {0.01, 0.001},       /* absolute */
    [RS_KIND_COLOR] = {0.01, 0.001},    /* absolute, linear HDR */
    [RS_KIND_FLUX] = {0.01, 0.005},     [RS_KIND_ALBEDO] = {0.01, 0.001},
    [RS_KIND_LIGHTPOS] = {1e-4, 0.001}, [RS_KIND_EMISSIVE] = {0.01, 0.001},
};

static const char *const kind_names[RS_KIND_COUNT] = {
    "position", "normal", "depth", "ao", "color", "flux", "albedo", "lightpos", "emissive",
};

/* ------------------------------------------------------------------ tolerances */

void rs_tol_defaults(rs_tol_table *t)
{
    memset(t, 0, sizeof(*t));
    memcpy(t->kind, default_tol, sizeof(default_tol));
}

const char *rs_tol_kind_name(rs_tol_kind k)
{
    assert(k >= 0 && k < RS_KIND_COUNT);
    return kind_names[k];
}

const char *rs_tol_unit(rs_tol_kind k)
{
    return k == RS_KIND_POSITION ? "rel" : k == RS_KIND_NORMAL ? "deg" : "abs";
}

rs_tol_kind rs_tol_kind_of(const char *attachment)
{
    for (int k = 0; k < RS_KIND_COUNT; k++)
        if (!strcmp(attachment, kind_names[k]))
            return (rs_tol_kind)k;
    return RS_KIND_COLOR;
}

rs_tol rs_tol_for(const rs_tol_table *t, const char *pass, const char *att)
{
    rs_tol tol = t->kind[rs_tol_kind_of(att)];
    char name[128];
    snprintf(name, sizeof(name), "%s.%s", pass, att);
    for (int i = 0; i < t->n_over; i++) {
        if (strcmp(t->over[i].name, name))
            continue;
        if (t->over[i].has_value)
            tol.value = t->over[i].tol.value;
        if (t->over[i].has_fraction)
            tol.fraction = t->over[i].tol.fraction;
    }
    return tol;
}

typedef struct ini_ctx {
    rs_tol_table *t;
    char why[256]; /* first error, without the PATH:LINE prefix */
} ini_ctx;

static int tol_ini_handler(void *user, const char *section, const char *name, const char *value)
{
    ini_ctx *c = user;
    if (c->why[0])
        return 0; /* report the first error only */
    if (!section[0]) {
        snprintf(c->why, sizeof(c->why), "%s=%s: key outside a section, want [KIND] or [PASS.ATTACHMENT]",
                 name, value);
        return 0;
    }
    rs_tol_kind kind;
    int is_kind = 0, k;
    for (k = 0; k < RS_KIND_COUNT; k++)
        if (!strcmp(section, kind_names[k]))
            break;
    if (k < RS_KIND_COUNT) {
        is_kind = 1;
        kind = (rs_tol_kind)k;
    } else {
        const char *dot = strchr(section, '.');
        if (!dot || dot == section || !dot[1] || strlen(section) >= sizeof(c->t->over[0].name)) {
            snprintf(c->why, sizeof(c->why),
                     "[%s]: unknown section, want a kind (position normal depth ao color flux "
                     "albedo lightpos emissive) or PASS.ATTACHMENT",
                     section);
            return 0;
        }
        kind = rs_tol_kind_of(dot + 1);
    }
    const char *want_key = kind == RS_KIND_POSITION ? "rel" : kind == RS_KIND_NORMAL ? "degrees" : "abs";
    int is_fraction = !strcmp(name, "fraction");
    if (!is_fraction && strcmp(name, want_key)) {
        snprintf(c->why, sizeof(c->why), "[%s] %s=%s: unknown key, want %s or fraction", section, name, value,
                 want_key);
        return 0;
    }
    double v;
    if (rs_parse_double(value, &v) != RS_OK || v < 0 || (is_fraction && v > 1)) {
        snprintf(c->why, sizeof(c->why), "[%s] %s=%s: bad value, want a number %s", section, name, value,
                 is_fraction ? "in 0..1" : ">= 0");
        return 0;
    }
    if (is_kind) {
        if (is_fraction)
            c->t->kind[kind].fraction = v;
        else
            c->t->kind[kind].value = v;
        return 1;
    }
    int i;
    for (i = 0; i < c->t->n_over; i++)
        if (!strcmp(c->t->over[i].name, section))
            break;
    if (i == c->t->n_over) {
        if (i == RS_TOL_MAX_OVERRIDES) {
            snprintf(c->why, sizeof(c->why), "[%s]: too many sections, want at most %d", section,
                     RS_TOL_MAX_OVERRIDES);
            return 0;
        }
        c->t->n_over++;
        memset(&c->t->over[i], 0, sizeof(c->t->over[i]));
        snprintf(c->t->over[i].name, sizeof(c->t->over[i].name), "%s", section);
    }
    if (is_fraction) {
        c->t->over[i].tol.fraction = v;
        c->t->over[i].has_fraction = 1;
    } else {
        c->t->over[i].tol.value = v;
        c->t->over[i].has_value = 1;
    }
    return 1;
}

int rs_tol_load_ini(rs_tol_table *t, const char *path)
{
    size_t len;
    char *text = rs_read_file(path, &len); /* prints the error */
    if (!text)
        return RS_ERR;
    ini_ctx c = {.t = t};
    int line = ini_parse_string(text, tol_ini_handler, &c);
    free(text);
    if (line == 0 && !c.why[0])
        return RS_OK;
    if (c.why[0])
        rs_error("%s:%d: %s", path, line, c.why);
    else
        rs_error("%s:%d: cannot parse line, want 'key = value' or [section]", path, line);
    return RS_ERR;
}

/* ------------------------------------------------------------------ metrics */

double rs_position_extent(const rs_layer *l)
{
    if (l->channels < 4)
        return 1.0;
    double lo[3] = {DBL_MAX, DBL_MAX, DBL_MAX}, hi[3] = {-DBL_MAX, -DBL_MAX, -DBL_MAX};
    long n = 0;
    for (long i = 0; i < (long)l->w * l->h; i++) {
        const float *p = l->data + i * 4;
        if (!(p[3] > 0.5f))
            continue;
        n++;
        for (int c = 0; c < 3; c++) {
            lo[c] = fmin(lo[c], p[c]);
            hi[c] = fmax(hi[c], p[c]);
        }
    }
    if (!n)
        return 1.0;
    double d = sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                    (hi[2] - lo[2]) * (hi[2] - lo[2]));
    return d > 0 ? d : 1.0;
}

/* Angle between a.xyz and b.xyz in degrees; atan2 of |a x b| and a . b
 * stays accurate for tiny angles (acos of a rounded cosine does not). */
static double angle_deg(const float *a, const float *b)
{
    double ax = a[0], ay = a[1], az = a[2], bx = b[0], by = b[1], bz = b[2];
    double la = sqrt(ax * ax + ay * ay + az * az), lb = sqrt(bx * bx + by * by + bz * bz);
    if (la == 0 && lb == 0)
        return 0;
    if (la == 0 || lb == 0)
        return 180;
    double cx = ay * bz - az * by, cy = az * bx - ax * bz, cz = ax * by - ay * bx;
    return atan2(sqrt(cx * cx + cy * cy + cz * cz), ax * bx + ay * by + az * bz) * (180.0 / M_PI);
}

void rs_diff_layers(const rs_layer *a, const rs_layer *b, rs_tol_kind kind, rs_tol tol, double extent,
                    rs_metrics *m, float *err)
{
    assert(a->w == b->w && a->h == b->h && a->channels == b->channels);
    memset(m, 0, sizeof(*m));
    const int nc = a->channels;
    const long npix = (long)a->w * a->h;
    m->n_pix = npix;
    m->channels = nc;
    if (kind == RS_KIND_POSITION)
        m->extent = extent > 0 ? extent : rs_position_extent(a);
    double sum2 = 0, peak = 0;
    long worst = -1;
    int identical = 1;
    for (long i = 0; i < npix; i++) {
        const float *pa = a->data + i * nc, *pb = b->data + i * nc;
        double e = 0;
        for (int c = 0; c < nc; c++) {
            if (memcmp(&pa[c], &pb[c], sizeof(float)))
                identical = 0;
            double d = fabs((double)pa[c] - (double)pb[c]);
            if (isnan(d))
                d = INFINITY;
            sum2 += d * d;
            if (d > m->max_abs)
                m->max_abs = d;
            if (fabs(pa[c]) > peak)
                peak = fabs(pa[c]);
            if (kind != RS_KIND_POSITION && kind != RS_KIND_NORMAL && d > e)
                e = d;
        }
        if (kind == RS_KIND_POSITION && nc >= 3) {
            double dx = pa[0] - pb[0], dy = pa[1] - pb[1], dz = pa[2] - pb[2];
            e = sqrt(dx * dx + dy * dy + dz * dz) / m->extent;
            if (nc >= 4 && (pa[3] > 0.5f) != (pb[3] > 0.5f))
                e = INFINITY; /* coverage differs */
            if (isnan(e))
                e = INFINITY;
        } else if (kind == RS_KIND_NORMAL && nc >= 3) {
            e = angle_deg(pa, pb);
            if (isnan(e))
                e = INFINITY;
        }
        if (e > tol.value)
            m->n_fail++;
        if (worst < 0 || e > m->max_err) {
            worst = i;
            m->max_err = e;
        }
        if (err) {
            double v = tol.value > 0 ? e / tol.value : (e > 0 ? 1e30 : 0);
            err[i] = (float)fmin(v, 1e30);
        }
    }
    if (worst < 0)
        worst = 0;
    m->identical = identical;
    m->rmse = npix ? sqrt(sum2 / ((double)npix * nc)) : 0;
    m->peak = peak > 0 ? peak : 1.0;
    m->psnr = m->rmse > 0 ? 20.0 * log10(m->peak / m->rmse) : INFINITY;
    m->fail_frac = npix ? (double)m->n_fail / (double)npix : 0;
    m->within = m->fail_frac <= tol.fraction;
    if (npix) {
        m->worst_x = (int)(worst % a->w);
        m->worst_y = (int)(worst / a->w);
        for (int c = 0; c < nc && c < 4; c++) {
            m->worst_a[c] = a->data[worst * nc + c];
            m->worst_b[c] = b->data[worst * nc + c];
        }
    }
}

long rs_diff_covered(const rs_layer *a, const rs_layer *b, const rs_layer *cover, rs_tol tol, rs_metrics *m)
{
    assert(a->w == b->w && a->h == b->h && a->w == cover->w && a->h == cover->h);
    assert(a->channels >= 3 && b->channels >= 3 && cover->channels == 4);
    const long npix = (long)a->w * a->h;
    long n = 0;
    for (long i = 0; i < npix; i++)
        n += cover->data[i * 4 + 3] > 0.5f;
    memset(m, 0, sizeof(*m));
    if (n == 0) {
        m->psnr = NAN;
        return 0;
    }
    /* the covered rgb values packed into n x 1 layers */
    rs_layer pa, pb;
    rs_layer_init(&pa, "color", (int)n, 1, 3, 0);
    rs_layer_init(&pb, "color", (int)n, 1, 3, 0);
    for (long i = 0, k = 0; i < npix; i++) {
        if (!(cover->data[i * 4 + 3] > 0.5f))
            continue;
        memcpy(pa.data + k * 3, a->data + i * a->channels, 3 * sizeof(float));
        memcpy(pb.data + k * 3, b->data + i * b->channels, 3 * sizeof(float));
        k++;
    }
    rs_diff_layers(&pa, &pb, RS_KIND_COLOR, tol, 0, m, NULL);
    rs_layer_free(&pa);
    rs_layer_free(&pb);
    return n;
}

double rs_diff_share8(const uint8_t *a, const uint8_t *b, int w, int h, int comps, int thresh)
{
    const long nv = (long)w * h * comps;
    if (nv <= 0)
        return 0;
    rs_layer la, lb;
    rs_layer_init(&la, "color", w, h, comps, 0);
    rs_layer_init(&lb, "color", w, h, comps, 0);
    for (long i = 0; i < nv; i++) {
        la.data[i] = a[i];
        lb.data[i] = b[i];
    }
    rs_metrics m; /* a pixel fails where its largest channel difference > THRESH */
    rs_diff_layers(&la, &lb, RS_KIND_COLOR, (rs_tol){(double)thresh, 0}, 0, &m, NULL);
    rs_layer_free(&la);
    rs_layer_free(&lb);
    return m.fail_frac;
}

void rs_diff_heat_rgb(const float *err, int w, int h, uint8_t *out)
{
    for (long i = 0; i < (long)w * h; i++) {
        double v = err[i];
        uint8_t *o = out + i * 3;
        if (!(v > 0)) {
            o[0] = o[1] = o[2] = 0;
        } else if (v <= 1) {
            /* within tolerance: dark to bright blue */
            double t = sqrt(v);
            o[0] = (uint8_t)(10 + 30 * t);
            o[1] = (uint8_t)(20 + 110 * t);
            o[2] = (uint8_t)(60 + 195 * t);
        } else if (v <= 100) {
            /* over: red (just over) to yellow (100x) */
            double t = log10(v) / 2.0;
            o[0] = 255;
            o[1] = (uint8_t)(40 + 215 * t);
            o[2] = (uint8_t)(20 * (1 - t));
        } else {
            o[0] = o[1] = o[2] = 255;
        }
    }
}

/* The first diverging pass is the first failing row's: rows come in the
 * runs' own pass order (diff.c) or the reference's (ref.c), so no pass list
 * is needed here. */
void rs_diff_summarize(rs_diff_result *r)
{
    r->n_within = r->n_over = 0;
    r->first_diverging[0] = 0;
    for (int i = 0; i < r->n_rows; i++) {
        if (r->rows[i].status == RS_ROW_WITHIN) {
            r->n_within++;
            continue;
        }
        if (r->n_over++ == 0)
            snprintf(r->first_diverging, sizeof(r->first_diverging), "%s", r->rows[i].pass);
    }
}
