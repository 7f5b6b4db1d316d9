/* diff.c — `rsmc diff RUN_A RUN_B`: attachment-by-attachment comparison of two
 * run folders with typed tolerances (see diffcore.h for the metrics).
 *
 *   rsmc diff RUN_A RUN_B [-o DIR] [--tolerances FILE.ini] [--same]
 *
 * Compares every attachment of every pass image (PASS.exr) found in either
 * folder: the five passes in pipeline order, then any other *.exr by name.
 * A pass or attachment missing on one side, or differing in size or channel
 * count, is a failing row naming it. Prints one table row per attachment and
 * the last line "diff: N attachments, N within tolerance, N over".
 * --tolerances FILE.ini overrides the defaults below (tests/data/tolerances.ini).
 * --same is the determinism gate: every value must be bit-identical (two runs
 * of the same backend, variant and scene); any difference is reported as
 * nondeterminism and exits 1.
 * -o DIR (staged): heat/PASS.ATT.png (error / tolerance), img/{A,B}.PASS.ATT.png
 * previews, diff.json (every metric) and a self-contained report.html.
 * Exit: 0 all within tolerance, 1 some over (or missing), 2 bad input
 * (missing run folder, unreadable EXR, bad tolerance file). */
#include <assert.h>
#include <dirent.h>
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>
#include <ini.h>

#include "cli.h"
#include "diffcore.h"
#include "image.h"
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

/* Pipeline order; other EXR files in a run folder follow, sorted by name. */
static const char *const pipeline[] = {"rsm", "gbuffer", "ssao", "blur", "lighting"};
#define RT_LAYERS_CAP 16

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

/* ------------------------------------------------------------------ runs */

typedef struct pass_img {
    char name[32];
    int present; /* file exists */
    rs_layer *layers;
    int n;
} pass_img;

static const rs_layer *find_layer(const pass_img *p, const char *name)
{
    for (int i = 0; i < p->n; i++)
        if (!strcmp(p->layers[i].name, name))
            return &p->layers[i];
    return NULL;
}

static int name_in(char names[][32], int n, const char *s)
{
    for (int i = 0; i < n; i++)
        if (!strcmp(names[i], s))
            return 1;
    return 0;
}

static int cmp_str(const void *a, const void *b)
{
    return strcmp((const char *)a, (const char *)b);
}

/* Pass names of both runs: the pipeline passes present in either, then other
 * *.exr files, sorted. */
static int collect_passes(const char *dir_a, const char *dir_b, char names[][32], int cap)
{
    int n = 0;
    for (size_t i = 0; i < RS_COUNT(pipeline); i++) {
        char file[64];
        snprintf(file, sizeof(file), "%s.exr", pipeline[i]);
        char *pa = rs_path_join(dir_a, file), *pb = rs_path_join(dir_b, file);
        if (rs_file_exists(pa) || rs_file_exists(pb))
            snprintf(names[n++], 32, "%s", pipeline[i]);
        free(pa);
        free(pb);
    }
    int first_extra = n;
    const char *dirs[2] = {dir_a, dir_b};
    for (int d = 0; d < 2; d++) {
        DIR *dh = opendir(dirs[d]);
        if (!dh)
            continue;
        struct dirent *e;
        while ((e = readdir(dh)) && n < cap) {
            size_t l = strlen(e->d_name);
            if (l < 5 || l - 4 >= 32 || strcmp(e->d_name + l - 4, ".exr"))
                continue;
            char nm[32];
            memcpy(nm, e->d_name, l - 4);
            nm[l - 4] = 0;
            if (!name_in(names, n, nm))
                snprintf(names[n++], 32, "%s", nm);
        }
        closedir(dh);
    }
    qsort(names + first_extra, (size_t)(n - first_extra), 32, cmp_str);
    return n;
}

static int load_pass(const char *dir, const char *pass, pass_img *out)
{
    memset(out, 0, sizeof(*out));
    snprintf(out->name, sizeof(out->name), "%s", pass);
    char file[64];
    snprintf(file, sizeof(file), "%s.exr", pass);
    char *p = rs_path_join(dir, file);
    int rc = RS_OK;
    if (rs_file_exists(p)) {
        out->present = 1;
        rc = rs_exr_read(p, &out->layers, &out->n); /* prints its error */
        if (rc != RS_OK) {
            out->layers = NULL;
            out->n = 0;
        }
    }
    free(p);
    return rc;
}

static void free_pass(pass_img *p)
{
    if (p->layers)
        rs_layers_free(p->layers, p->n);
    p->layers = NULL;
    p->n = 0;
}

/* "gl, variant 0123..., 160x160" from run.json (missing fields left out). */
static void run_info(const char *dir, char *out, size_t cap)
{
    out[0] = 0;
    char *p = rs_path_join(dir, "run.json");
    char *text = rs_read_file_quiet(p, NULL);
    free(p);
    if (!text)
        return;
    cJSON *j = cJSON_Parse(text);
    free(text);
    if (!j)
        return;
    const cJSON *be = cJSON_GetObjectItemCaseSensitive(j, "backend");
    const cJSON *vk = cJSON_GetObjectItemCaseSensitive(j, "variant_key");
    const cJSON *w = cJSON_GetObjectItemCaseSensitive(j, "width");
    const cJSON *h = cJSON_GetObjectItemCaseSensitive(j, "height");
    size_t n = 0;
    if (cJSON_IsString(be))
        n += (size_t)snprintf(out + n, cap - n, "%s", be->valuestring);
    if (cJSON_IsString(vk) && n < cap)
        n += (size_t)snprintf(out + n, cap - n, "%svariant %s", n ? ", " : "", vk->valuestring);
    if (cJSON_IsNumber(w) && cJSON_IsNumber(h) && n < cap)
        snprintf(out + n, cap - n, "%s%dx%d", n ? ", " : "", w->valueint, h->valueint);
    cJSON_Delete(j);
}

/* ------------------------------------------------------------------ output */

static void fmt_sci(char *buf, size_t cap, double v)
{
    if (isinf(v))
        snprintf(buf, cap, "inf");
    else
        snprintf(buf, cap, "%.3g", v);
}

typedef struct chan_label {
    char s[4];
} chan_label;

static chan_label chan_name(int channels, rs_tol_kind kind, int c)
{
    chan_label n = {"?"};
    if (channels == 1)
        snprintf(n.s, sizeof(n.s), "%s", kind == RS_KIND_DEPTH ? "Z" : "Y");
    else if (c < 4)
        snprintf(n.s, sizeof(n.s), "%c", "RGBA"[c]);
    return n;
}

static const char *status_word(const rs_diff_row *r, int same)
{
    if (r->status == RS_ROW_WITHIN)
        return "PASS";
    return same && r->status == RS_ROW_OVER ? "FAIL(nondeterministic)" : "FAIL";
}

void rs_diff_print_table(FILE *f, const rs_diff_result *r)
{
    fprintf(f, "%-9s %-9s %10s %10s %8s %7s %-10s %-26s %s\n", "pass", "attach", "max abs", "rmse", "psnr",
            "fail%", "worst x,y", "worst ch: A / B", "result");
    for (int i = 0; i < r->n_rows; i++) {
        const rs_diff_row *row = &r->rows[i];
        if (row->status == RS_ROW_MISSING || row->status == RS_ROW_MISMATCH) {
            fprintf(f, "%-9s %-9s %s  FAIL\n", row->pass, row->att[0] ? row->att : "-", row->note);
            continue;
        }
        const rs_metrics *m = &row->m;
        char ma[32], rm[32], ps[32], worst[32];
        fmt_sci(ma, sizeof(ma), m->max_abs);
        fmt_sci(rm, sizeof(rm), m->rmse);
        if (m->identical)
            snprintf(ps, sizeof(ps), "inf");
        else
            snprintf(ps, sizeof(ps), "%.1f", m->psnr);
        snprintf(worst, sizeof(worst), "%d,%d", m->worst_x, m->worst_y);
        /* the channel that differs most at the worst pixel, both values */
        int wc = 0;
        for (int c = 1; c < m->channels && c < 4; c++)
            if (fabsf(m->worst_a[c] - m->worst_b[c]) > fabsf(m->worst_a[wc] - m->worst_b[wc]))
                wc = c;
        const chan_label cn = chan_name(m->channels, row->kind, wc);
        char vals[64];
        snprintf(vals, sizeof(vals), "%s: %.6g / %.6g", cn.s, m->worst_a[wc], m->worst_b[wc]);
        fprintf(f, "%-9s %-9s %10s %10s %8s %7.3f %-10s %-26s %s\n", row->pass, row->att, ma, rm, ps,
                100.0 * m->fail_frac, worst, vals, status_word(row, r->same));
    }
}

static cJSON *num_or_null(double v)
{
    return isfinite(v) ? cJSON_CreateNumber(v) : cJSON_CreateNull();
}

cJSON *rs_diff_row_json(const rs_diff_row *row, int same)
{
    static const char *const st[] = {"within", "over", "missing", "mismatch"};
    cJSON *o = cJSON_CreateObject();
    cJSON_AddStringToObject(o, "pass", row->pass);
    cJSON_AddStringToObject(o, "attachment", row->att);
    cJSON_AddStringToObject(o, "kind", rs_tol_kind_name(row->kind));
    cJSON_AddStringToObject(o, "status", st[row->status]);
    cJSON_AddBoolToObject(o, "pass_ok", row->status == RS_ROW_WITHIN);
    if (row->note[0])
        cJSON_AddStringToObject(o, "note", row->note);
    if (!same) {
        cJSON *t = cJSON_AddObjectToObject(o, "tolerance");
        cJSON_AddStringToObject(t, "unit", rs_tol_unit(row->kind));
        cJSON_AddNumberToObject(t, "value", row->tol.value);
        cJSON_AddNumberToObject(t, "fraction", row->tol.fraction);
    }
    if (row->status == RS_ROW_WITHIN || row->status == RS_ROW_OVER) {
        const rs_metrics *m = &row->m;
        cJSON_AddNumberToObject(o, "pixels", (double)m->n_pix);
        cJSON_AddItemToObject(o, "max_abs", num_or_null(m->max_abs));
        cJSON_AddItemToObject(o, "rmse", num_or_null(m->rmse));
        cJSON_AddItemToObject(o, "psnr", m->identical ? cJSON_CreateNull() : num_or_null(m->psnr));
        cJSON_AddNumberToObject(o, "psnr_peak", m->peak);
        cJSON_AddBoolToObject(o, "identical", m->identical);
        cJSON_AddItemToObject(o, "max_error", num_or_null(m->max_err));
        if (row->kind == RS_KIND_POSITION)
            cJSON_AddNumberToObject(o, "extent", m->extent);
        cJSON_AddNumberToObject(o, "failing_pixels", (double)m->n_fail);
        cJSON_AddNumberToObject(o, "failing_fraction", m->fail_frac);
        cJSON *w = cJSON_AddObjectToObject(o, "worst");
        cJSON_AddNumberToObject(w, "x", m->worst_x);
        cJSON_AddNumberToObject(w, "y", m->worst_y);
        cJSON *va = cJSON_AddArrayToObject(w, "a"), *vb = cJSON_AddArrayToObject(w, "b");
        for (int c = 0; c < m->channels && c < 4; c++) {
            cJSON_AddItemToArray(va, num_or_null(m->worst_a[c]));
            cJSON_AddItemToArray(vb, num_or_null(m->worst_b[c]));
        }
    }
    return o;
}

static int write_json(const char *path, cJSON *root)
{
    char *text = cJSON_Print(root);
    rs_buf b = {0};
    rs_buf_puts(&b, text);
    rs_buf_puts(&b, "\n");
    free(text);
    int rc = rs_write_file_atomic(path, b.data, b.len);
    rs_buf_free(&b);
    return rc;
}

static int write_preview(const char *path, const rs_layer *l)
{
    uint8_t *px = rs_malloc((size_t)l->w * l->h * 3);
    rs_preview(l, NULL, px);
    int rc = rs_png_write(path, l->w, l->h, 3, px);
    free(px);
    return rc;
}

static int write_heat(const char *path, const float *err, int w, int h)
{
    uint8_t *px = rs_malloc((size_t)w * h * 3);
    rs_diff_heat_rgb(err, w, h, px);
    int rc = rs_png_write(path, w, h, 3, px);
    free(px);
    return rc;
}

/* ------------------------------------------------------------------ command */

static void usage_err(const char *msg, const char *arg)
{
    rs_error("diff: %s%s%s (usage: rsmc diff RUN_A RUN_B [-o DIR] [--tolerances FILE.ini] [--same])", msg,
             arg ? " " : "", arg ? arg : "");
}

static void add_row(rs_diff_result *r, int *cap, const rs_diff_row *row)
{
    if (r->n_rows == *cap) {
        *cap = *cap ? *cap * 2 : 16;
        r->rows = rs_realloc(r->rows, sizeof(*r->rows) * (size_t)*cap);
    }
    r->rows[r->n_rows++] = *row;
}

/* Attachments in the order the passes declare them (SPEC §3, DESIGN), then
 * unknown names alphabetically (EXR files store channels sorted by name). */
static int att_rank(const char *n)
{
    static const char *const order[] = {"position", "normal", "flux", "albedo", "lightpos",
                                        "emissive", "depth",  "ao",   "color"};
    for (size_t i = 0; i < RS_COUNT(order); i++)
        if (!strcmp(order[i], n))
            return (int)i;
    return 100;
}

static int cmp_att(const void *a, const void *b)
{
    int ra = att_rank(a), rb = att_rank(b);
    return ra != rb ? ra - rb : strcmp(a, b);
}

/* Compares one pass of both runs; with STAGE_DIR writes heatmaps and previews. */
static int diff_pass(rs_diff_result *r, int *cap, const pass_img *pa, const pass_img *pb,
                     const rs_tol_table *tol, const char *stage_dir)
{
    rs_diff_row row;
    if (!pa->present || !pb->present) {
        memset(&row, 0, sizeof(row));
        snprintf(row.pass, sizeof(row.pass), "%s", pa->name);
        row.status = RS_ROW_MISSING;
        snprintf(row.note, sizeof(row.note), "pass %s missing in run %s (%s.exr)", pa->name,
                 pa->present ? r->label_b : r->label_a, pa->name);
        add_row(r, cap, &row);
        return RS_OK;
    }
    /* attachments: A's order, then those only in B */
    int n_names = 0;
    char names[2 * RT_LAYERS_CAP][64];
    for (int i = 0; i < pa->n && n_names < RT_LAYERS_CAP; i++)
        snprintf(names[n_names++], 64, "%s", pa->layers[i].name);
    for (int i = 0; i < pb->n && n_names < 2 * RT_LAYERS_CAP; i++) {
        if (!find_layer(pa, pb->layers[i].name))
            snprintf(names[n_names++], 64, "%s", pb->layers[i].name);
    }
    qsort(names, (size_t)n_names, sizeof(names[0]), cmp_att);
    for (int i = 0; i < n_names; i++) {
        char att[64];
        memcpy(att, names[i], sizeof(att));
        att[sizeof(att) - 1] = 0;
        const rs_layer *la = find_layer(pa, att), *lb = find_layer(pb, att);
        memset(&row, 0, sizeof(row));
        snprintf(row.pass, sizeof(row.pass), "%s", pa->name);
        snprintf(row.att, sizeof(row.att), "%s", att);
        row.kind = rs_tol_kind_of(att);
        row.tol = r->same ? (rs_tol){0, 0} : rs_tol_for(tol, pa->name, att);
        const rs_layer *ls[2] = {la, lb};
        for (int s = 0; s < 2 && stage_dir; s++) {
            if (!ls[s])
                continue;
            char rel[160];
            snprintf(rel, sizeof(rel), "img/%s.%s.%s.png", s ? "B" : "A", pa->name, att);
            char *p = rs_path_join(stage_dir, rel);
            int rc = write_preview(p, ls[s]);
            free(p);
            if (rc != RS_OK)
                return RS_ERR;
            snprintf(s ? row.img_b : row.img_a, sizeof(row.img_a), "%s", rel);
        }
        if (!la || !lb) {
            row.status = RS_ROW_MISSING;
            snprintf(row.note, sizeof(row.note), "attachment %s.%s missing in run %s", pa->name, att,
                     la ? r->label_b : r->label_a);
        } else if (la->w != lb->w || la->h != lb->h) {
            row.status = RS_ROW_MISMATCH;
            snprintf(row.note, sizeof(row.note), "attachment %s.%s: size %dx%d vs %dx%d", pa->name, att,
                     la->w, la->h, lb->w, lb->h);
        } else if (la->channels != lb->channels) {
            row.status = RS_ROW_MISMATCH;
            snprintf(row.note, sizeof(row.note), "attachment %s.%s: %d channels vs %d", pa->name, att,
                     la->channels, lb->channels);
        } else {
            float *err = rs_malloc(sizeof(float) * (size_t)la->w * la->h);
            rs_diff_layers(la, lb, row.kind, row.tol, 0, &row.m, err);
            if (r->same)
                row.m.within = row.m.identical;
            row.status = row.m.within ? RS_ROW_WITHIN : RS_ROW_OVER;
            int rc = RS_OK;
            if (stage_dir) {
                snprintf(row.heat, sizeof(row.heat), "heat/%s.%s.png", pa->name, att);
                char *p = rs_path_join(stage_dir, row.heat);
                rc = write_heat(p, err, la->w, la->h);
                free(p);
            }
            free(err);
            if (rc != RS_OK)
                return RS_ERR;
        }
        add_row(r, cap, &row);
    }
    return RS_OK;
}

void rs_diff_summarize(rs_diff_result *r)
{
    r->n_within = r->n_over = 0;
    r->first_diverging[0] = 0;
    int best = 1 << 30;
    for (int i = 0; i < r->n_rows; i++) {
        if (r->rows[i].status == RS_ROW_WITHIN) {
            r->n_within++;
            continue;
        }
        r->n_over++;
        int o = rs_pass_order(r->rows[i].pass);
        if (o < best) {
            best = o;
            snprintf(r->first_diverging, sizeof(r->first_diverging), "%s", r->rows[i].pass);
        }
    }
}

static int write_outputs(const rs_diff_result *r, const char *dir)
{
    cJSON *root = cJSON_CreateObject();
    cJSON_AddStringToObject(root, "run_a", r->run_a);
    cJSON_AddStringToObject(root, "run_b", r->run_b);
    cJSON_AddStringToObject(root, "info_a", r->info_a);
    cJSON_AddStringToObject(root, "info_b", r->info_b);
    cJSON_AddStringToObject(root, "mode", r->same ? "same" : "tolerance");
    cJSON_AddStringToObject(root, "psnr_peak", "max |A| (1 if A is all zero)");
    cJSON_AddNumberToObject(root, "attachments", r->n_rows);
    cJSON_AddNumberToObject(root, "within", r->n_within);
    cJSON_AddNumberToObject(root, "over", r->n_over);
    if (r->first_diverging[0])
        cJSON_AddStringToObject(root, "first_diverging_pass", r->first_diverging);
    else
        cJSON_AddNullToObject(root, "first_diverging_pass");
    cJSON *rows = cJSON_AddArrayToObject(root, "rows");
    for (int i = 0; i < r->n_rows; i++)
        cJSON_AddItemToArray(rows, rs_diff_row_json(&r->rows[i], r->same));
    char *p = rs_path_join(dir, "diff.json");
    int rc = write_json(p, root);
    free(p);
    cJSON_Delete(root);
    if (rc != RS_OK)
        return rc;
    p = rs_path_join(dir, "report.html");
    rc = rs_report_write_html(p, r);
    free(p);
    return rc;
}

static int mkdir_in(const char *dir, const char *sub)
{
    char *p = rs_path_join(dir, sub);
    int rc = rs_mkdir_p(p);
    free(p);
    return rc;
}

int diff_main(int argc, char **argv)
{
    const char *runs[2] = {NULL, NULL}, *out_dir = NULL, *tol_path = NULL;
    int same = 0, n_runs = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (!strcmp(a, "-o") || !strcmp(a, "--tolerances")) {
            if (i + 1 >= argc) {
                usage_err("missing value after", a);
                return RS_EXIT_BAD_INPUT;
            }
            if (!strcmp(a, "-o"))
                out_dir = argv[++i];
            else
                tol_path = argv[++i];
        } else if (!strcmp(a, "--same")) {
            same = 1;
        } else if (a[0] == '-' && a[1]) {
            usage_err("unknown option", a);
            return RS_EXIT_BAD_INPUT;
        } else if (n_runs < 2) {
            runs[n_runs++] = a;
        } else {
            usage_err("too many run folders:", a);
            return RS_EXIT_BAD_INPUT;
        }
    }
    if (n_runs != 2) {
        usage_err("want two run folders", NULL);
        return RS_EXIT_BAD_INPUT;
    }
    for (int i = 0; i < 2; i++) {
        if (!rs_is_dir(runs[i])) {
            rs_error("%s: run folder not found", runs[i]);
            return RS_EXIT_BAD_INPUT;
        }
    }
    rs_tol_table tol;
    rs_tol_defaults(&tol);
    if (tol_path && rs_tol_load_ini(&tol, tol_path) != RS_OK)
        return RS_EXIT_BAD_INPUT;

    char names[64][32];
    int n_pass = collect_passes(runs[0], runs[1], names, 64);
    if (n_pass == 0) {
        rs_error("%s: no pass images (*.exr) in either run folder (nor in %s)", runs[0], runs[1]);
        return RS_EXIT_BAD_INPUT;
    }

    rs_diff_result r = {.title = same ? "rsmc diff --same" : "rsmc diff",
                        .label_a = "A",
                        .label_b = "B",
                        .run_a = runs[0],
                        .run_b = runs[1],
                        .same = same};
    run_info(runs[0], r.info_a, sizeof(r.info_a));
    run_info(runs[1], r.info_b, sizeof(r.info_b));
    rs_stage st = {0};
    const char *sdir = NULL;
    int cap = 0, rc = RS_OK;
    if (out_dir) {
        if (rs_stage_begin(&st, out_dir) != RS_OK)
            return RS_EXIT_BAD_INPUT;
        sdir = st.tmp_dir;
        if (mkdir_in(sdir, "img") != RS_OK || mkdir_in(sdir, "heat") != RS_OK)
            rc = RS_ERR;
    }
    for (int i = 0; i < n_pass && rc == RS_OK; i++) {
        pass_img pa, pb;
        rc = load_pass(runs[0], names[i], &pa);
        if (rc == RS_OK)
            rc = load_pass(runs[1], names[i], &pb);
        else
            memset(&pb, 0, sizeof(pb));
        if (rc == RS_OK)
            rc = diff_pass(&r, &cap, &pa, &pb, &tol, sdir);
        free_pass(&pa);
        free_pass(&pb);
    }
    rs_diff_summarize(&r);
    if (rc == RS_OK && sdir)
        rc = write_outputs(&r, sdir);
    if (rc == RS_OK && out_dir)
        rc = rs_stage_commit(&st);
    else if (out_dir)
        rs_stage_abort(&st);
    if (rc != RS_OK) {
        free(r.rows);
        return RS_EXIT_BAD_INPUT;
    }
    rs_diff_print_table(stdout, &r);
    printf("(psnr peak = max |A| per attachment, 1 if A is all zero; x,y from the top-left)\n");
    if (r.first_diverging[0])
        printf("first diverging pass: %s\n", r.first_diverging);
    if (same)
        printf("diff --same: %d attachments, %d bit-identical, %d differ%s\n", r.n_rows, r.n_within, r.n_over,
               r.n_over ? " (nondeterminism)" : "");
    printf("diff: %d attachments, %d within tolerance, %d over\n", r.n_rows, r.n_within, r.n_over);
    free(r.rows);
    return r.n_over ? 1 : 0;
}
