/* truth_run.c — the truth of a run (truth.h) and `rsmc truth`:
 *
 *   rsmc truth RUN [-o DIR] [--spp N] [--seed S] [--no-visibility]
 *
 * Reads RUN/run.json (scene, passes), the G-buffer (the EXR of the pass
 * that writes lightpos: position, normal, depth, lightpos) and the scene
 * it names; checks that the scene still is where the run drew it;
 * ray-traces E_true at every lit G-buffer pixel (depth < 1, lightpos.w >
 * 0.5: where the gather runs) and scores the run's own E_ind (the
 * attachment named indirect, in the bundled table lighting.indirect)
 * against it over those pixels. Passes are found by what they write, never
 * by name. --no-visibility drops the visibility between x and y (what the
 * RSM gather converges to) and also scores the whole-map RSM sum (every
 * texel of the RSM, the pass that writes flux; uniform weights, no distance clamp: SPEC's formula
 * through the CPU reference's rs_ref_indirect). -o DIR (staged): truth.exr
 * (indirect.R/G/B, spp.Y), truth.json, error.png, truth.png.
 * Last line "truth: rel L2 X, bias Y, PSNR Z dB over N lit pixels". */
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include <cjson/cJSON.h>

#include "cli.h"
#include "image.h"
#include "mathx.h"
#include "ref.h"
#include "truth.h"
#include "util.h"

#define TRUTH_USAGE "usage: rsmc truth RUN [-o DIR] [--spp N] [--seed S] [--no-visibility]"

/* ---------------------------------------------------------------- run files */

/* RUN/run.json's "scene", resolved (malloc'd), or NULL after an error. */
static char *run_scene(const char *run)
{
    if (!rs_is_dir(run)) {
        rs_error("%s: run folder not found", run);
        return NULL;
    }
    char *jp = rs_path_join(run, "run.json");
    char *text = rs_read_file(jp, NULL);
    cJSON *j = text ? cJSON_Parse(text) : NULL;
    char *out = NULL;
    const cJSON *v = j ? cJSON_GetObjectItemCaseSensitive(j, "scene") : NULL;
    if (text && !j)
        rs_error("%s: not valid JSON", jp);
    else if (j && !cJSON_IsString(v))
        rs_error("%s: scene: missing or not a string", jp);
    else if (j)
        out = rs_ref_run_path(run, v->valuestring);
    cJSON_Delete(j);
    free(text);
    free(jp);
    return out;
}

/* The pass of RUN that writes attachment ATT (run.json "passes"), into
 * NAME: truth finds the G-buffer, the RSM and the indirect term by what
 * they write (lightpos, flux, indirect), never by a pass name. */
static int pass_writing(const char *run, const char *att, char *name, size_t cap)
{
    char *jp = rs_path_join(run, "run.json");
    char *text = rs_read_file_quiet(jp, NULL);
    cJSON *j = text ? cJSON_Parse(text) : NULL;
    const cJSON *p, *a;
    int found = 0;
    cJSON_ArrayForEach(p, cJSON_GetObjectItemCaseSensitive(j, "passes"))
    {
        cJSON_ArrayForEach(a, cJSON_GetObjectItemCaseSensitive(p, "attachments"))
        {
            const char *an = cJSON_GetStringValue(cJSON_GetObjectItemCaseSensitive(a, "name"));
            const char *pn = cJSON_GetStringValue(cJSON_GetObjectItemCaseSensitive(p, "name"));
            if (!found && an && pn && !strcmp(an, att)) {
                snprintf(name, cap, "%s", pn);
                found = 1;
            }
        }
    }
    if (!found)
        snprintf(name, cap, "(no pass writes '%s')", att);
    cJSON_Delete(j);
    free(text);
    free(jp);
    return found ? RS_OK : RS_ERR;
}

/* The layers NAMES (NC channels each, all one size) of the EXR of the pass
 * of RUN that writes NAMES[0], top row first; WHY says what needs the file
 * (for the message). */
static int read_pass(const char *run, const char *why, const char *const *names, const int *nc, int n,
                     rs_layer *out)
{
    char pass[64];
    if (pass_writing(run, names[0], pass, sizeof pass) != RS_OK) {
        rs_error("%s/run.json: passes: no pass writes '%s' (%s)", run, names[0], why);
        return RS_ERR;
    }
    char *p = rs_sprintf("%s/%s.exr", run, pass);
    rs_layer *ls = NULL;
    int nl = 0, rc = RS_OK;
    if (!rs_file_exists(p)) {
        rs_error("%s: missing (%s)", p, why);
        rc = RS_ERR;
    } else {
        rc = rs_exr_read(p, &ls, &nl);
    }
    for (int k = 0; k < n && rc == RS_OK; k++) {
        int i = rs_layer_find(ls, nl, names[k]);
        if (i < 0 || ls[i].channels != nc[k] || (k && (ls[i].w != out[0].w || ls[i].h != out[0].h))) {
            rs_error("%s: attachment %s %s (%s)", p, names[k], i < 0 ? "missing" : "has the wrong shape", why);
            rc = RS_ERR;
            break;
        }
        out[k] = ls[i];
        ls[i].data = NULL; /* moved */
    }
    rs_layers_free(ls, nl);
    free(p);
    return rc;
}

/* ---------------------------------------------------------------- the G-buffer */

typedef struct gbuf {
    rs_layer l[4]; /* position, normal, depth, lightpos */
} gbuf;
enum { G_POS, G_NRM, G_DEPTH, G_LP };

static void gbuf_free(gbuf *g)
{
    for (int k = 0; k < 4; k++)
        rs_layer_free(&g->l[k]);
}

static int gbuf_read(const char *run, gbuf *g)
{
    /* lightpos first: the pass that writes it is the G-buffer */
    static const char *const names[] = {"lightpos", "position", "normal", "depth"};
    static const int nc[] = {4, 4, 4, 1};
    memset(g, 0, sizeof(*g));
    rs_layer l[4];
    memset(l, 0, sizeof(l));
    if (read_pass(run, "truth reads the run's G-buffer", names, nc, 4, l) != RS_OK)
        return RS_ERR;
    g->l[G_LP] = l[0];
    g->l[G_POS] = l[1];
    g->l[G_NRM] = l[2];
    g->l[G_DEPTH] = l[3];
    return RS_OK;
}

static int is_lit(const gbuf *g, long i)
{
    return g->l[G_DEPTH].data[i] < 1.0f && g->l[G_LP].data[4 * i + 3] > 0.5f;
}

/* Whether the scene is where the run drew it: lightpos is the light matrix
 * applied to the position (the light and the bounds), and a ray from the
 * eye towards a G-buffer position ends there (the triangles). */
static int check_scene(const char *run, const rs_scene *s, const rs_truth_scene *t, const gbuf *g)
{
    float m[16];
    rs_scene_light_matrix(s, m);
    const long npix = (long)g->l[0].w * g->l[0].h, step = npix / 2048 + 1;
    long tested = 0, off = 0;
    double worst_lp = 0;
    for (long i = 0; i < npix; i += step) {
        if (g->l[G_DEPTH].data[i] >= 1.0f)
            continue;
        const float *p = g->l[G_POS].data + 4 * i, *lp = g->l[G_LP].data + 4 * i;
        float v4[4] = {p[0], p[1], p[2], 1}, c[4];
        rs_mat4_mul_vec4(m, v4, c);
        float want[3] = {c[0] / c[3] * 0.5f + 0.5f, c[1] / c[3] * 0.5f + 0.5f, c[2] / c[3]};
        for (int k = 0; k < 3; k++)
            worst_lp = fmax(worst_lp, fabs(want[k] - lp[k]));
        float dir[3] = {p[0] - s->eye[0], p[1] - s->eye[1], p[2] - s->eye[2]};
        float d = sqrtf(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
        for (int k = 0; k < 3; k++)
            dir[k] /= d;
        float th = rs_truth_hit_distance(t, s->eye, dir);
        tested++;
        off += th < 0 || fabsf(th - d) > 1e-3f * s->radius + 1e-4f * d;
    }
    if (worst_lp > 1e-3) {
        rs_error("%s: G-buffer: lightpos differs by %.3g from the light of %s: the scene moved since the run",
                 run, worst_lp, s->path);
        return RS_ERR;
    }
    if (off * 100 > tested) { /* a few grazing pixels may miss */
        rs_error("%s: G-buffer: position: %ld of %ld sampled pixels are not on the surfaces of %s seen from "
                 "its eye: the scene moved since the run",
                 run, off, tested, s->path);
        return RS_ERR;
    }
    return RS_OK;
}

/* ---------------------------------------------------------------- tracing */

typedef struct trace_job {
    const rs_truth_scene *t;
    const gbuf *g;
    const rs_truth_opts *o;
    rs_truth_image *img;
    int first, step; /* rows first, first + step, ... */
} trace_job;

static void *trace_rows(void *arg)
{
    trace_job *j = arg;
    const int w = j->img->w;
    for (int y = j->first; y < j->img->h; y += j->step)
        for (int x = 0; x < w; x++) {
            const long i = (long)y * w + x;
            if (!j->img->lit[i])
                continue;
            float n[3];
            memcpy(n, j->g->l[G_NRM].data + 4 * i, sizeof(n));
            float l = sqrtf(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
            for (int c = 0; c < 3; c++)
                n[c] /= l;
            rs_truth_irradiance(j->t, j->g->l[G_POS].data + 4 * i, n, j->o, (uint64_t)i, j->img->e + 3 * i);
        }
    return NULL;
}

/* Every lit pixel, on two threads (the streams are per pixel, so the
 * result does not depend on the split). */
static void trace_image(const rs_truth_scene *t, const gbuf *g, const rs_truth_opts *o, rs_truth_image *img)
{
    enum { NT = 2 };
    pthread_t th[NT];
    trace_job jobs[NT];
    int started[NT] = {0};
    for (int k = 0; k < NT; k++) {
        jobs[k] = (trace_job){t, g, o, img, k, NT};
        started[k] = pthread_create(&th[k], NULL, trace_rows, &jobs[k]) == 0;
        if (!started[k])
            trace_rows(&jobs[k]);
    }
    for (int k = 0; k < NT; k++)
        if (started[k])
            pthread_join(th[k], NULL);
}

void rs_truth_image_free(rs_truth_image *img)
{
    free(img->e);
    free(img->lit);
    memset(img, 0, sizeof(*img));
}

static int truth_of_gbuf(const char *run, const rs_scene *sc, const gbuf *g, const rs_truth_opts *o,
                         rs_truth_image *img)
{
    rs_truth_scene *t = NULL;
    if (rs_truth_build(sc, &t) != RS_OK)
        return RS_ERR;
    int rc = check_scene(run, sc, t, g);
    if (rc == RS_OK) {
        img->w = g->l[0].w;
        img->h = g->l[0].h;
        img->spp = o->spp;
        const long npix = (long)img->w * img->h;
        img->e = rs_calloc((size_t)npix * 3, sizeof(float));
        img->lit = rs_calloc((size_t)npix, 1);
        for (long i = 0; i < npix; i++)
            img->lit[i] = (unsigned char)is_lit(g, i);
        trace_image(t, g, o, img);
    }
    rs_truth_free(t);
    return rc;
}

int rs_truth_of_run(const char *run, const rs_truth_opts *o, rs_truth_image *img)
{
    memset(img, 0, sizeof(*img));
    if (rs_truth_init() != RS_OK)
        return RS_ERR;
    char *scene = run_scene(run);
    if (!scene)
        return RS_ERR;
    gbuf g;
    rs_scene sc;
    int rc = gbuf_read(run, &g);
    int have_sc = rc == RS_OK && rs_scene_load(scene, &sc) == RS_OK;
    if (rc == RS_OK && !have_sc)
        rc = RS_ERR;
    if (rc == RS_OK)
        rc = truth_of_gbuf(run, &sc, &g, o, img);
    if (have_sc)
        rs_scene_free(&sc);
    gbuf_free(&g);
    free(scene);
    return rc;
}

/* ---------------------------------------------------------------- scoring */

/* The rgb of a 4-channel layer. */
static float *rgb_of(const rs_layer *l)
{
    const long npix = (long)l->w * l->h;
    float *o = rs_malloc(sizeof(float) * 3 * (size_t)npix);
    for (long i = 0; i < npix; i++)
        memcpy(o + 3 * i, l->data + 4 * i, 3 * sizeof(float));
    return o;
}

/* The run's E_ind (the attachment named indirect) as rgb (malloc'd), or
 * NULL after an error. */
static float *run_indirect(const char *run, const rs_truth_image *img)
{
    static const char *const names[] = {"indirect"};
    static const int nc[] = {4};
    rs_layer l;
    memset(&l, 0, sizeof(l));
    if (read_pass(run, "the run's E_ind: shaders generated before the indirect attachment need regenerating",
                  names, nc, 1, &l) != RS_OK)
        return NULL;
    float *o = NULL;
    if (l.w != img->w || l.h != img->h)
        rs_error("%s: indirect: %dx%d, the G-buffer is %dx%d", run, l.w, l.h, img->w, img->h);
    else
        o = rgb_of(&l);
    rs_layer_free(&l);
    return o;
}

int rs_truth_score_run(const char *run, const rs_truth_image *img, rs_truth_score *out)
{
    float *est = run_indirect(run, img);
    if (!est)
        return RS_ERR;
    rs_truth_compare(est, img->e, img->lit, (long)img->w * img->h, out);
    free(est);
    return RS_OK;
}

/* ---------------------------------------------------------------- whole-map RSM */

/* The RSM gather over every texel of RUN/rsm.exr with uniform weights and
 * no distance clamp: rs_ref_indirect (SPEC's formula) with the texel
 * centres as the points, r_max = 1 so R = W, and w = 1/(pi N) so that
 * R^2 w = texel area / pi, the weight of a texel in the integral
 * (docs/TRUTH.md). OUT: 3 floats a pixel at G's lit pixels. */
static int rsm_whole(const char *run, const rs_scene *sc, const gbuf *g, const unsigned char *lit, float *out,
                     int *rsm_size)
{
    /* flux first: the pass that writes it is the RSM */
    static const char *const names[] = {"flux", "position", "normal"};
    static const int nc[] = {4, 4, 4};
    rs_layer got[3], r[3];
    memset(got, 0, sizeof(got));
    if (read_pass(run, "--no-visibility scores the whole-map RSM", names, nc, 3, got) != RS_OK)
        return RS_ERR;
    r[0] = got[1], r[1] = got[2], r[2] = got[0]; /* position, normal, flux */
    const int size = *rsm_size = r[0].w;
    for (int k = 0; k < 3; k++)
        rs_layer_flip_rows(&r[k]); /* the CPU reference works in memory order (v = 0 is row 0) */
    const long nt = (long)size * size;
    rs_ref_inputs in = {.rsm_size = size, .r_position = r[0].data, .r_normal = r[1].data, .r_flux = r[2].data};
    rs_variant v;
    memset(&v, 0, sizeof(v));
    v.rsm_enabled = 1;
    v.rsm_radius = 1.0f;
    rs_frame_ubo f;
    memset(&f, 0, sizeof(f));
    f.rsm_params[0] = sc->light_width > 0 ? sc->light_width : 2.0f * sc->radius; /* as rs_frame_fill */
    rs_bake b;
    memset(&b, 0, sizeof(b));
    b.rsm.n = (int)nt;
    b.rsm.xy = rs_malloc(sizeof(float) * 2 * (size_t)nt);
    b.rsm.w = rs_malloc(sizeof(float) * (size_t)nt);
    for (long k = 0; k < nt; k++)
        b.rsm.w[k] = (float)(1.0 / (M_PI * (double)nt));
    const long npix = (long)g->l[0].w * g->l[0].h;
    for (long i = 0; i < npix; i++) {
        if (!lit[i])
            continue;
        const float *lp = g->l[G_LP].data + 4 * i;
        for (long k = 0; k < nt; k++) {
            b.rsm.xy[2 * k] = ((float)(k % size) + 0.5f) / (float)size - lp[0];
            b.rsm.xy[2 * k + 1] = ((float)(k / size) + 0.5f) / (float)size - lp[1];
        }
        float n[3];
        memcpy(n, g->l[G_NRM].data + 4 * i, sizeof(n));
        float l = sqrtf(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
        for (int c = 0; c < 3; c++)
            n[c] /= l;
        rs_ref_indirect(&in, &f, &v, &b, g->l[G_POS].data + 4 * i, n, lp, out + 3 * i);
    }
    free(b.rsm.xy);
    free(b.rsm.w);
    for (int k = 0; k < 3; k++)
        rs_layer_free(&r[k]);
    return RS_OK;
}

/* ---------------------------------------------------------------- command */

typedef struct truth_args {
    const char *run, *out;
    rs_truth_opts o;
} truth_args;

static int parse_num(const char *opt, const char *v, long lo, long hi, long *out)
{
    if (rs_parse_long(v, out) != RS_OK || *out < lo || *out > hi) {
        rs_error("truth: %s %s: want an integer in %ld..%ld", opt, v, lo, hi);
        return RS_ERR;
    }
    return RS_OK;
}

static int parse_args(int argc, char **argv, truth_args *a)
{
    memset(a, 0, sizeof(*a));
    a->o.spp = 64;
    a->o.seed = 1;
    for (int i = 1; i < argc; i++) {
        const char *s = argv[i];
        long n;
        if (!strcmp(s, "-o") || !strcmp(s, "--spp") || !strcmp(s, "--seed")) {
            if (i + 1 >= argc) {
                rs_error("truth: %s: missing value (" TRUTH_USAGE ")", s);
                return RS_ERR;
            }
            const char *v = argv[++i];
            if (!strcmp(s, "-o"))
                a->out = v;
            else if (!strcmp(s, "--spp") && parse_num(s, v, 1, 1000000, &n) == RS_OK)
                a->o.spp = (int)n;
            else if (!strcmp(s, "--seed") && parse_num(s, v, 0, 1000000000L, &n) == RS_OK)
                a->o.seed = (uint64_t)n;
            else if (strcmp(s, "-o"))
                return RS_ERR;
        } else if (!strcmp(s, "--no-visibility")) {
            a->o.no_visibility = 1;
        } else if (s[0] == '-' && s[1]) {
            rs_error("truth: unknown option %s (" TRUTH_USAGE ")", s);
            return RS_ERR;
        } else if (!a->run) {
            a->run = s;
        } else {
            rs_error("truth: %s: only one run folder (" TRUTH_USAGE ")", s);
            return RS_ERR;
        }
    }
    if (!a->run) {
        rs_error("truth: want a run folder (" TRUTH_USAGE ")");
        return RS_ERR;
    }
    return RS_OK;
}

/* Everything the command computed. */
typedef struct truth_result {
    char *scene;
    rs_truth_image img;
    float *est;   /* the run's E_ind, rgb */
    float *whole; /* --no-visibility: the whole-map RSM, rgb; else NULL */
    int rsm_size;
    rs_truth_score vs_run, vs_whole;
    double secs;
} truth_result;

static void result_free(truth_result *r)
{
    free(r->scene);
    rs_truth_image_free(&r->img);
    free(r->est);
    free(r->whole);
}

static int compute(const truth_args *a, truth_result *r)
{
    memset(r, 0, sizeof(*r));
    r->scene = run_scene(a->run);
    if (!r->scene)
        return RS_ERR;
    gbuf g;
    rs_scene sc;
    double t0 = rs_now();
    int rc = gbuf_read(a->run, &g);
    const int have_sc = rc == RS_OK && rs_scene_load(r->scene, &sc) == RS_OK;
    rc = have_sc ? truth_of_gbuf(a->run, &sc, &g, &a->o, &r->img) : RS_ERR;
    r->secs = rs_now() - t0;
    if (rc == RS_OK)
        rc = (r->est = run_indirect(a->run, &r->img)) ? RS_OK : RS_ERR;
    const long npix = (long)r->img.w * r->img.h;
    if (rc == RS_OK)
        rs_truth_compare(r->est, r->img.e, r->img.lit, npix, &r->vs_run);
    if (rc == RS_OK && a->o.no_visibility) {
        r->whole = rs_calloc((size_t)npix * 3, sizeof(float));
        rc = rsm_whole(a->run, &sc, &g, r->img.lit, r->whole, &r->rsm_size);
        if (rc == RS_OK)
            rs_truth_compare(r->whole, r->img.e, r->img.lit, npix, &r->vs_whole);
    }
    if (have_sc)
        rs_scene_free(&sc);
    gbuf_free(&g);
    return rc;
}

static void add_finite(cJSON *o, const char *key, double v)
{
    if (isfinite(v))
        cJSON_AddNumberToObject(o, key, v);
    else
        cJSON_AddNullToObject(o, key);
}

static cJSON *score_json(const rs_truth_score *s)
{
    cJSON *o = cJSON_CreateObject();
    add_finite(o, "rel_l2", s->rel_l2);
    add_finite(o, "bias", s->bias);
    add_finite(o, "psnr_db", s->psnr);
    cJSON_AddNumberToObject(o, "pixels", (double)s->n);
    return o;
}

/* Mean of the truth over lit pixels: the scale of error.png. */
static double mean_truth(const rs_truth_image *img)
{
    double sum = 0;
    long n = 0;
    for (long i = 0; i < (long)img->w * img->h; i++)
        if (img->lit[i]) {
            sum += (img->e[3 * i] + img->e[3 * i + 1] + img->e[3 * i + 2]) / 3.0;
            n++;
        }
    return n ? sum / (double)n : 0;
}

static int write_json(const char *dir, const truth_args *a, const truth_result *r, double scale)
{
    cJSON *root = cJSON_CreateObject();
    cJSON_AddStringToObject(root, "run", a->run);
    cJSON_AddStringToObject(root, "scene", r->scene);
    cJSON_AddNumberToObject(root, "width", r->img.w);
    cJSON_AddNumberToObject(root, "height", r->img.h);
    cJSON_AddNumberToObject(root, "spp", a->o.spp);
    cJSON_AddNumberToObject(root, "seed", (double)a->o.seed);
    cJSON_AddBoolToObject(root, "visibility", !a->o.no_visibility);
    cJSON_AddStringToObject(root, "pixels", "lit: depth < 1 and lightpos.w > 0.5");
    cJSON_AddNumberToObject(root, "trace_seconds", r->secs);
    cJSON_AddNumberToObject(root, "mean_truth", mean_truth(&r->img));
    cJSON_AddItemToObject(root, "vs_run", score_json(&r->vs_run));
    if (r->whole) {
        cJSON_AddNumberToObject(root, "rsm_size", r->rsm_size);
        cJSON_AddItemToObject(root, "vs_rsm_whole", score_json(&r->vs_whole));
    }
    cJSON_AddNumberToObject(root, "error_png_scale", scale);
    char *p = rs_path_join(dir, "truth.json");
    int rc = rs_write_json(p, root);
    cJSON_Delete(root);
    free(p);
    return rc;
}

/* truth.exr: indirect.R/G/B and spp.Y. */
static int write_exr(const char *dir, const rs_truth_image *img, rs_layer ls[2])
{
    const long npix = (long)img->w * img->h;
    rs_layer_init(&ls[0], "indirect", img->w, img->h, 3, 0);
    rs_layer_init(&ls[1], "spp", img->w, img->h, 1, 0);
    memcpy(ls[0].data, img->e, sizeof(float) * 3 * (size_t)npix);
    for (long i = 0; i < npix; i++)
        ls[1].data[i] = img->lit[i] ? (float)img->spp : 0.0f;
    char *p = rs_path_join(dir, "truth.exr");
    int rc = rs_exr_write(p, ls, 2);
    free(p);
    return rc;
}

/* error.png (|E_ind - E_true|, mean of rgb, heat map to SCALE) and
 * truth.png (a preview of E_true). */
static int write_pngs(const char *dir, const truth_result *r, const rs_layer *ind, double scale)
{
    const long npix = (long)r->img.w * r->img.h;
    float *err = rs_calloc((size_t)npix, sizeof(float));
    for (long i = 0; i < npix; i++)
        for (int c = 0; c < 3 && r->img.lit[i]; c++)
            err[i] += fabsf(r->est[3 * i + c] - r->img.e[3 * i + c]) / 3.0f;
    uint8_t *px = rs_malloc((size_t)npix * 3);
    rs_heatmap(err, r->img.w, r->img.h, (float)scale, px);
    char *p = rs_path_join(dir, "error.png");
    int rc = rs_png_write(p, r->img.w, r->img.h, 3, px);
    free(p);
    if (rc == RS_OK) {
        rs_preview(ind, "color", px);
        p = rs_path_join(dir, "truth.png");
        rc = rs_png_write(p, r->img.w, r->img.h, 3, px);
        free(p);
    }
    free(px);
    free(err);
    return rc;
}

static int write_outputs(const truth_args *a, const truth_result *r)
{
    rs_stage st = {0};
    if (rs_stage_begin(&st, a->out) != RS_OK)
        return RS_ERR;
    const double scale = 0.5 * mean_truth(&r->img); /* errors of half the mean truth saturate */
    rs_layer ls[2];
    int rc = write_exr(st.tmp_dir, &r->img, ls);
    if (rc == RS_OK)
        rc = write_pngs(st.tmp_dir, r, &ls[0], scale);
    if (rc == RS_OK)
        rc = write_json(st.tmp_dir, a, r, scale);
    rs_layer_free(&ls[0]);
    rs_layer_free(&ls[1]);
    if (rc == RS_OK)
        return rs_stage_commit(&st);
    rs_stage_abort(&st);
    return rc;
}

static void print_score(const char *what, const rs_truth_score *s)
{
    printf("truth: %s: rel L2 %.4f, bias %.4f, PSNR %.2f dB over %ld lit pixels\n", what, s->rel_l2, s->bias,
           s->psnr, s->n);
}

int truth_main(int argc, char **argv)
{
    truth_args a;
    if (parse_args(argc, argv, &a) != RS_OK || rs_truth_init() != RS_OK)
        return RS_EXIT_BAD_INPUT;
    truth_result r;
    int rc = compute(&a, &r);
    if (rc == RS_OK && a.out)
        rc = write_outputs(&a, &r);
    if (rc == RS_OK) {
        printf("truth: %dx%d, %d spp, seed %llu%s, %.2fs\n", r.img.w, r.img.h, a.o.spp,
               (unsigned long long)a.o.seed, a.o.no_visibility ? ", no visibility" : "", r.secs);
        if (r.whole)
            print_score("whole-map RSM vs truth", &r.vs_whole);
        print_score("run E_ind vs truth", &r.vs_run);
    }
    result_free(&r);
    return rc == RS_OK ? 0 : RS_EXIT_BAD_INPUT;
}
