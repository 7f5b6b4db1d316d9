/* ref.c — CPU reference of ssao, blur and lighting (ref.h), and
 * `rsmc ref RUN`: recompute those passes from RUN's own read-back inputs and
 * compare with RUN's GPU outputs.
 *
 * The maths follows SPEC §3 and docs/DESIGN.md, and the order of operations
 * of templates/ssao.frag, blur.frag and lighting.frag (float maths, same
 * summation order) so that the remaining differences are the GPU's rounding
 * and half-float outputs.
 *
 *   rsmc ref RUN [-o DIR] [--full | --samples N] [--seed S] [--tolerances FILE.ini]
 *
 * Reads RUN/run.json ("shaders", "scene"), the manifest (baked parameters and
 * sets) and RUN's own rsm/gbuffer/ssao/blur/lighting EXRs; recomputes ssao
 * from the G-buffer, blur from RUN's ssao and lighting from RUN's blur,
 * G-buffer and RSM (so errors do not compound), and compares each with
 * RUN's GPU output by diff's metrics. Every pixel when w*h <= 256*256 or
 * --full, else N pixels (default 4096) drawn with seed S (default 1).
 * Last line "ref: ssao PASS|FAIL (max abs X) blur ... lighting ...".
 * -o DIR (staged): ssao.exr blur.exr lighting.exr (the CPU values; sampled
 * mode: sampled pixels only, others 0), img/ previews, heat/ maps (full
 * mode), ref.json and report.html. Exit 0 / 1 / 2 as diff. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "cli.h"
#include "diffcore.h"
#include "image.h"
#include "manifest.h"
#include "mathx.h"
#include "ref.h"
#include "report.h"
#include "util.h"

/* ------------------------------------------------------------------ maths */

static void mat_point(const float m[16], const float p[3], float out[4])
{
    float v[4] = {p[0], p[1], p[2], 1.0f};
    rs_mat4_mul_vec4(m, v, out);
}

/* mat3(m) * v */
static void mat3_vec(const float m[16], const float v[3], float out[3])
{
    for (int r = 0; r < 3; r++)
        out[r] = m[r] * v[0] + m[4 + r] * v[1] + m[8 + r] * v[2];
}

static void normalize3(float v[3])
{
    float l = sqrtf(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    v[0] /= l;
    v[1] /= l;
    v[2] /= l;
}

static float dot3(const float a[3], const float b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static int clampi(int v, int lo, int hi)
{
    return v < lo ? lo : v > hi ? hi : v;
}

static int uv_inside(float u, float v)
{
    return u >= 0.0f && u <= 1.0f && v >= 0.0f && v <= 1.0f;
}

/* texel_of(): nearest, clamped (DESIGN "Lookups at computed positions"). */
static long texel_of(float u, float v, int w, int h)
{
    int x = clampi((int)floorf(u * (float)w), 0, w - 1);
    int y = clampi((int)floorf(v * (float)h), 0, h - 1);
    return (long)y * w + x;
}

static float smoothstep01(float x)
{
    float t = x < 0.0f ? 0.0f : x > 1.0f ? 1.0f : x;
    return t * t * (3.0f - 2.0f * t);
}

void rs_ref_frame_fill(const rs_scene *s, const rs_variant *v, int w, int h, rs_frame_ubo *f)
{
    rs_frame_fill(s, v, w, h, f); /* the runtime's own uniforms */
}

/* ssao pixel (x, y) of a pass at 1/DIV of the screen (ssao.scale): it
 * reads the G-buffer texel (DIV x, DIV y) (the lower-left texel of its
 * DIV x DIV block; always inside the screen since the pass is
 * ceil(w/DIV) wide) and indexes the noise by its own pixel (x, y). */
static float ssao_pixel_div(const rs_ref_inputs *in, const rs_frame_ubo *f, const rs_variant *v,
                            const rs_bake *b, int x, int y, int div)
{
    const int w = in->w, h = in->h;
    const long i = (long)(y * div) * w + x * div;
    if (in->g_depth[i] == 1.0f || !v->ssao_enabled)
        return 1.0f;
    float P4[4], n[3];
    mat_point(f->view, in->g_position + i * 4, P4);
    mat3_vec(f->view, in->g_normal + i * 4, n);
    normalize3(n);
    const int m = b->noise_m;
    const int ni = (x % m) + m * (y % m);
    float r[3] = {b->noise[2 * ni], b->noise[2 * ni + 1], 0.0f};
    float rn = dot3(r, n);
    float t[3] = {r[0] - n[0] * rn, r[1] - n[1] * rn, r[2] - n[2] * rn};
    normalize3(t);
    float bt[3];
    rs_vec3_cross(n, t, bt);
    const float radius = v->ssao_radius, bias = v->ssao_bias;
    float occlusion = 0.0f;
    for (int k = 0; k < b->kernel_n; k++) {
        const float *kk = b->kernel + 3 * k;
        float s[3];
        for (int c = 0; c < 3; c++)
            s[c] = P4[c] + radius * (t[c] * kk[0] + bt[c] * kk[1] + n[c] * kk[2]);
        float cl[4];
        mat_point(f->proj, s, cl);
        float u = (cl[0] / cl[3]) * 0.5f + 0.5f, vv = (cl[1] / cl[3]) * 0.5f + 0.5f;
        if (!uv_inside(u, vv))
            continue;
        long q_i = texel_of(u, vv, w, h);
        if (in->g_depth[q_i] == 1.0f)
            continue;
        float q4[4];
        mat_point(f->view, in->g_position + q_i * 4, q4);
        float q = q4[2];
        if (q >= s[2] + bias)
            occlusion += smoothstep01(radius / fabsf(P4[2] - q));
    }
    return powf(1.0f - occlusion / (float)b->kernel_n, v->ssao_power);
}

float rs_ref_ssao_pixel(const rs_ref_inputs *in, const rs_frame_ubo *f, const rs_variant *v, const rs_bake *b,
                        int x, int y)
{
    return ssao_pixel_div(in, f, v, b, x, y, 1);
}

void rs_ref_blur_offsets(int size, int *lo, int *hi)
{
    *lo = -(size / 2);
    *hi = *lo + size - 1; /* = ceil(B/2) - 1 */
}

/* Blur of screen pixel (x, y) (W x H, DEPTH screen-sized) from AO of
 * AW x AH = ceil(W/DIV) x ceil(H/DIV): the B x B taps lie in AO's texel
 * space around (x / DIV, y / DIV) (integer division), clamped to AO. */
static float blur_pixel_div(const float *ao, int aw, int ah, const float *depth, int w, int size, int x,
                            int y, int div)
{
    if (depth && depth[(long)y * w + x] == 1.0f)
        return 1.0f;
    int lo, hi;
    rs_ref_blur_offsets(size, &lo, &hi);
    const int cx = x / div, cy = y / div;
    float sum = 0.0f;
    for (int dy = lo; dy <= hi; dy++) /* rows outer, columns inner, as blur.frag */
        for (int dx = lo; dx <= hi; dx++)
            sum += ao[(long)clampi(cy + dy, 0, ah - 1) * aw + clampi(cx + dx, 0, aw - 1)];
    return sum / (float)(size * size);
}

float rs_ref_blur_pixel(const float *ao, const float *depth, int w, int h, int size, int x, int y)
{
    return blur_pixel_div(ao, w, h, depth, w, size, x, y, 1);
}

static float shadow_lookup(const rs_ref_inputs *in, float u, float v, float zrb)
{
    if (!uv_inside(u, v))
        return 1.0f;
    float d = in->r_depth[texel_of(u, v, in->rsm_size, in->rsm_size)];
    return zrb <= d ? 1.0f : 0.0f;
}

static float shadow_filter(const rs_ref_inputs *in, const rs_pointset *ps, const float lp[4], float zrb,
                           float rf)
{
    float lit = 0.0f;
    for (int i = 0; i < ps->n; i++)
        lit += shadow_lookup(in, lp[0] + rf * ps->xy[2 * i], lp[1] + rf * ps->xy[2 * i + 1], zrb);
    return lit / (float)ps->n;
}

float rs_ref_shadow(const rs_ref_inputs *in, const rs_frame_ubo *f, const rs_variant *v, const rs_bake *b,
                    const float lp[4], const float n[3])
{
    const float L[3] = {-f->light_dir[0], -f->light_dir[1], -f->light_dir[2]};
    const float texel = f->rsm_params[2];
    const float zr = lp[2];
    const float bias = fmaxf(v->pcss_bias_min, v->pcss_bias_slope * (1.0f - dot3(n, L)));
    const float zrb = zr - bias;
    switch (v->pcss_mode) {
    case RS_PCSS_HARD:
        return shadow_lookup(in, lp[0], lp[1], zrb);
    case RS_PCSS_PCF:
        return shadow_filter(in, &b->pcss, lp, zrb, v->pcss_pcf_radius * texel);
    case RS_PCSS_PCSS: {
        const float k = f->rsm_params[1];
        const float rb = fmaxf(k * zr, texel);
        float zsum = 0.0f;
        int blockers = 0;
        for (int i = 0; i < b->blocker.n; i++) {
            float u = lp[0] + rb * b->blocker.xy[2 * i], vv = lp[1] + rb * b->blocker.xy[2 * i + 1];
            if (!uv_inside(u, vv))
                continue;
            float d = in->r_depth[texel_of(u, vv, in->rsm_size, in->rsm_size)];
            if (d < zrb) {
                zsum += d;
                blockers++;
            }
        }
        if (blockers == 0)
            return 1.0f;
        float zb = zsum / (float)blockers;
        float rf = fmaxf(k * (zr - zb), texel);
        return shadow_filter(in, &b->pcss, lp, zrb, rf);
    }
    case RS_PCSS_OFF:
    default:
        return 1.0f;
    }
}

void rs_ref_indirect(const rs_ref_inputs *in, const rs_frame_ubo *f, const rs_variant *v, const rs_bake *b,
                     const float x[3], const float n[3], const float uv[2], float out[3])
{
    out[0] = out[1] = out[2] = 0.0f;
    if (!v->rsm_enabled)
        return;
    const float R = f->rsm_params[0];
    const float dmin = v->rsm_min_distance * R;
    const float dmin2 = dmin * dmin;
    const int size = in->rsm_size;
    float sum[3] = {0, 0, 0};
    for (int i = 0; i < b->rsm.n; i++) {
        float su = uv[0] + v->rsm_radius * b->rsm.xy[2 * i];
        float sv = uv[1] + v->rsm_radius * b->rsm.xy[2 * i + 1];
        if (!uv_inside(su, sv))
            continue;
        long t = texel_of(su, sv, size, size);
        const float *xi = in->r_position + t * 4, *ni = in->r_normal + t * 4, *phi = in->r_flux + t * 4;
        float r[3] = {x[0] - xi[0], x[1] - xi[1], x[2] - xi[2]};
        float d2 = fmaxf(dot3(r, r), dmin2);
        float mr[3] = {-r[0], -r[1], -r[2]};
        float g = fmaxf(0.0f, dot3(ni, r)) * fmaxf(0.0f, dot3(n, mr)) / (d2 * d2);
        for (int c = 0; c < 3; c++)
            sum[c] += b->rsm.w[i] * phi[c] * g;
    }
    for (int c = 0; c < 3; c++)
        out[c] = (R * R) * sum[c];
}

void rs_ref_lighting_pixel(const rs_ref_inputs *in, const rs_frame_ubo *f, const rs_variant *v,
                           const rs_bake *b, int x, int y, float out[4])
{
    const long i = (long)y * in->w + x;
    out[3] = 1.0f;
    if (in->g_depth[i] == 1.0f) {
        memcpy(out, f->background, 3 * sizeof(float));
        return;
    }
    const float *X = in->g_position + i * 4;
    float n[3] = {in->g_normal[i * 4], in->g_normal[i * 4 + 1], in->g_normal[i * 4 + 2]};
    normalize3(n);
    const float *alb = in->g_albedo + i * 4;
    const float shininess = alb[3];
    const float *lp = in->g_lightpos + i * 4;
    static const float zero4[4] = {0, 0, 0, 0};
    const float *em = in->g_emissive ? in->g_emissive + i * 4 : zero4;
    const float ks = em[3];
    const float ao = in->ao ? in->ao[i] : 1.0f;

    const float *E_L = f->light_color;
    const float L[3] = {-f->light_dir[0], -f->light_dir[1], -f->light_dir[2]};
    float V[3] = {f->eye[0] - X[0], f->eye[1] - X[1], f->eye[2] - X[2]};
    normalize3(V);
    float H[3] = {L[0] + V[0], L[1] + V[1], L[2] + V[2]};
    normalize3(H);
    const float ndl = dot3(n, L);
    const float spec = (ndl > 0.0f && shininess > 0.0f) ? powf(fmaxf(dot3(n, H), 0.0f), shininess) : 0.0f;

    float S = 1.0f, E_ind[3] = {0, 0, 0};
    if (lp[3] > 0.5f) {
        S = rs_ref_shadow(in, f, v, b, lp, n);
        rs_ref_indirect(in, f, v, b, X, n, lp, E_ind);
    }
    const float amb = v->lighting_ambient * f->rsm_params[3];
    for (int c = 0; c < 3; c++) {
        float direct = S * (alb[c] * E_L[c] * fmaxf(ndl, 0.0f) + ks * E_L[c] * spec);
        float indirect = v->rsm_intensity * alb[c] * E_ind[c];
        float ambient = amb * alb[c] * ao;
        out[c] = ambient + direct + indirect + em[c];
    }
}

/* ------------------------------------------------------------------ command */

/* Tolerances of `rsmc ref` (CPU vs GPU), measured 2026-12-14 (tables and
 * commands in docs/EQUIVALENCE.md) with the seed variant on Cornell box
 * 512x512, bunny, sponza and conference room 256x256, and the whole variant
 * matrix of tests/cli/equivalence.sh (1-sample counts, features off,
 * pcf/hard, paper/uniform weights, baked and dynamic) at 112-128 px, on gl,
 * vk and gl-spirv (llvmpipe / lavapipe):
 *   ssao max abs 4.9e-4, blur 4.8e-4, lighting 1.95e-3 everywhere, with no
 *   failing pixel: the half-float rounding of the R16F / RGBA16F outputs
 *   (half ulp at 1 and at 4..8). An earlier template revision also showed
 *   one SSAO sample flipping at q == s.z + bias on 0.003 % of sponza's
 *   pixels on vk (max abs 0.0208 = 1/K, K = 48).
 * Hence: ao 0.005 absolute (10x the worst, 10 half-ulps at 1) with 0.1 % of
 * pixels allowed to exceed it (sample flips); blur is a plain average of the
 * same inputs, 0.002 (4x) and no failing pixel; colour 0.02 absolute (10x,
 * and half rounding up to values of 32) with 0.1 % allowed (shadow-lookup
 * flips at z_r - bias == depth). --tolerances overrides, sections [ao]
 * [color] [ssao.ao] [blur.ao] [lighting.color]. */
static void ref_tol_defaults(rs_tol_table *t)
{
    rs_tol_defaults(t);
    t->kind[RS_KIND_AO] = (rs_tol){0.005, 0.001};
    t->kind[RS_KIND_COLOR] = (rs_tol){0.02, 0.001};
    t->n_over = 1;
    snprintf(t->over[0].name, sizeof(t->over[0].name), "blur.ao");
    t->over[0].tol = (rs_tol){0.002, 0.0};
    t->over[0].has_value = t->over[0].has_fraction = 1;
}

typedef struct run_pass {
    rs_layer *layers;
    int n;
} run_pass;

static void flip_rows(float *dst, const float *src, int w, int h, int nc)
{
    size_t row = (size_t)w * nc;
    for (int y = 0; y < h; y++)
        memcpy(dst + (size_t)(h - 1 - y) * row, src + (size_t)y * row, row * sizeof(float));
}

/* Finds layer NAME of PASS with NC channels and size W x H (W = 0: any);
 * returns a memory-order copy (malloc'd) or NULL after an error. */
static float *take_layer(const char *run, const char *pass, const run_pass *p, const char *name, int nc,
                         int *w, int *h)
{
    for (int i = 0; i < p->n; i++) {
        const rs_layer *l = &p->layers[i];
        if (strcmp(l->name, name))
            continue;
        if (l->channels != nc) {
            rs_error("%s/%s.exr: %s: %d channels, want %d", run, pass, name, l->channels, nc);
            return NULL;
        }
        if (*w && (l->w != *w || l->h != *h)) {
            rs_error("%s/%s.exr: %s: size %dx%d, want %dx%d", run, pass, name, l->w, l->h, *w, *h);
            return NULL;
        }
        *w = l->w;
        *h = l->h;
        float *d = rs_malloc(sizeof(float) * (size_t)l->w * l->h * nc);
        flip_rows(d, l->data, l->w, l->h, nc);
        return d;
    }
    rs_error("%s/%s.exr: attachment %s missing", run, pass, name);
    return NULL;
}

static int load_run_pass(const char *run, const char *pass, run_pass *out)
{
    char file[64];
    snprintf(file, sizeof(file), "%s.exr", pass);
    char *p = rs_path_join(run, file);
    out->layers = NULL;
    out->n = 0;
    int rc;
    if (!rs_file_exists(p)) {
        rs_error("%s: missing (pass %s)", p, pass);
        rc = RS_ERR;
    } else {
        rc = rs_exr_read(p, &out->layers, &out->n);
        if (rc != RS_OK) {
            out->layers = NULL;
            out->n = 0;
        }
    }
    free(p);
    return rc;
}

/* A path from run.json: as written (relative to where run was started);
 * when that does not exist, relative to the run folder's parent. */
static char *resolve_path(const char *run, const char *p)
{
    if (p[0] == '/' || rs_file_exists(p))
        return rs_strdup(p);
    char *parent = rs_path_join(run, "..");
    char *q = rs_path_join(parent, p);
    free(parent);
    if (rs_file_exists(q))
        return q;
    free(q);
    return rs_strdup(p);
}

static uint64_t splitmix64(uint64_t *s)
{
    uint64_t z = (*s += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

typedef struct ref_args {
    const char *run, *out, *tol;
    int full, samples;
    uint64_t seed;
} ref_args;

static int parse_args(int argc, char **argv, ref_args *a)
{
    memset(a, 0, sizeof(*a));
    a->samples = 4096;
    a->seed = 1;
    for (int i = 1; i < argc; i++) {
        const char *s = argv[i];
        int has_v = i + 1 < argc;
        if (!strcmp(s, "-o") || !strcmp(s, "--tolerances") || !strcmp(s, "--samples") ||
            !strcmp(s, "--seed")) {
            if (!has_v) {
                rs_error("ref: %s: missing value (usage: rsmc ref RUN [-o DIR] [--full | --samples N] "
                         "[--seed S] [--tolerances FILE.ini])",
                         s);
                return RS_ERR;
            }
            const char *v = argv[++i];
            long n;
            if (!strcmp(s, "-o"))
                a->out = v;
            else if (!strcmp(s, "--tolerances"))
                a->tol = v;
            else if (rs_parse_long(v, &n) != RS_OK || n < (strcmp(s, "--seed") ? 1 : 0) || n > 100000000L) {
                rs_error("ref: %s %s: want an integer in %s..100000000", s, v,
                         strcmp(s, "--seed") ? "1" : "0");
                return RS_ERR;
            } else if (!strcmp(s, "--samples"))
                a->samples = (int)n;
            else
                a->seed = (uint64_t)n;
        } else if (!strcmp(s, "--full")) {
            a->full = 1;
        } else if (s[0] == '-' && s[1]) {
            rs_error(
                "ref: unknown option %s (usage: rsmc ref RUN [-o DIR] [--full | --samples N] [--seed S])", s);
            return RS_ERR;
        } else if (!a->run) {
            a->run = s;
        } else {
            rs_error("ref: %s: only one run folder, want rsmc ref RUN", s);
            return RS_ERR;
        }
    }
    if (!a->run) {
        rs_error("ref: want a run folder (usage: rsmc ref RUN [-o DIR] [--full | --samples N] [--seed S])");
        return RS_ERR;
    }
    return RS_OK;
}

typedef struct ref_state {
    char *shaders, *scene;
    rt_manifest m;
    int have_m;
    rs_scene sc;
    int have_sc;
    run_pass passes[5];
    float *g_pos, *g_nrm, *g_alb, *g_lp, *g_em, *g_depth;
    float *r_pos, *r_nrm, *r_flux, *r_depth;
    float *ssao, *blur, *color; /* GPU outputs, memory order */
    int w, h, rsm;
    int sw, sh, sdiv; /* ssao pass size and screen divisor (ssao.scale) */
} ref_state;

static void state_free(ref_state *s)
{
    free(s->shaders);
    free(s->scene);
    if (s->have_m)
        rt_manifest_free(&s->m);
    if (s->have_sc)
        rs_scene_free(&s->sc);
    for (int i = 0; i < 5; i++)
        if (s->passes[i].layers)
            rs_layers_free(s->passes[i].layers, s->passes[i].n);
    float *bufs[] = {s->g_pos, s->g_nrm,  s->g_alb,   s->g_lp, s->g_em, s->g_depth, s->r_pos,
                     s->r_nrm, s->r_flux, s->r_depth, s->ssao, s->blur, s->color};
    for (size_t i = 0; i < RS_COUNT(bufs); i++)
        free(bufs[i]);
}

static const char *json_str(const cJSON *j, const char *key)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(j, key);
    return cJSON_IsString(v) ? v->valuestring : NULL;
}

static int load_state(const char *run, ref_state *s)
{
    if (!rs_is_dir(run)) {
        rs_error("%s: run folder not found", run);
        return RS_ERR;
    }
    char *jp = rs_path_join(run, "run.json");
    char *text = rs_read_file(jp, NULL);
    if (!text) {
        free(jp);
        return RS_ERR;
    }
    cJSON *j = cJSON_Parse(text);
    free(text);
    int rc = RS_OK;
    if (!j) {
        rs_error("%s: not valid JSON", jp);
        rc = RS_ERR;
    } else {
        const char *sh = json_str(j, "shaders"), *scn = json_str(j, "scene");
        if (!sh || !scn) {
            rs_error("%s: %s: missing or not a string", jp, !sh ? "shaders" : "scene");
            rc = RS_ERR;
        } else {
            s->shaders = resolve_path(run, sh);
            s->scene = resolve_path(run, scn);
        }
        cJSON_Delete(j);
    }
    free(jp);
    if (rc != RS_OK)
        return rc;
    if (rt_manifest_load(s->shaders, &s->m) != RS_OK)
        return RS_ERR;
    s->have_m = 1;
    if (rs_scene_load(s->scene, &s->sc) != RS_OK)
        return RS_ERR;
    s->have_sc = 1;
    static const char *const names[5] = {"rsm", "gbuffer", "ssao", "blur", "lighting"};
    for (int i = 0; i < 5; i++)
        if (load_run_pass(run, names[i], &s->passes[i]) != RS_OK)
            return RS_ERR;
    int rw = 0, rh = 0, w = 0, h = 0;
    if (!(s->r_pos = take_layer(run, "rsm", &s->passes[0], "position", 4, &rw, &rh)) ||
        !(s->r_nrm = take_layer(run, "rsm", &s->passes[0], "normal", 4, &rw, &rh)) ||
        !(s->r_flux = take_layer(run, "rsm", &s->passes[0], "flux", 4, &rw, &rh)) ||
        !(s->r_depth = take_layer(run, "rsm", &s->passes[0], "depth", 1, &rw, &rh)) ||
        !(s->g_pos = take_layer(run, "gbuffer", &s->passes[1], "position", 4, &w, &h)) ||
        !(s->g_nrm = take_layer(run, "gbuffer", &s->passes[1], "normal", 4, &w, &h)) ||
        !(s->g_alb = take_layer(run, "gbuffer", &s->passes[1], "albedo", 4, &w, &h)) ||
        !(s->g_lp = take_layer(run, "gbuffer", &s->passes[1], "lightpos", 4, &w, &h)) ||
        !(s->g_em = take_layer(run, "gbuffer", &s->passes[1], "emissive", 4, &w, &h)) ||
        !(s->g_depth = take_layer(run, "gbuffer", &s->passes[1], "depth", 1, &w, &h)) ||
        !(s->ssao = take_layer(run, "ssao", &s->passes[2], "ao", 1, &s->sw, &s->sh)) ||
        !(s->blur = take_layer(run, "blur", &s->passes[3], "ao", 1, &w, &h)) ||
        !(s->color = take_layer(run, "lighting", &s->passes[4], "color", 4, &w, &h)))
        return RS_ERR;
    int si = rt_manifest_pass(&s->m, "ssao");
    rt_size_kind sk = si >= 0 ? s->m.passes[si].size : RT_SIZE_SCREEN;
    s->sdiv = rt_size_divisor(sk);
    int want_w, want_h;
    rt_size_extent(sk, w, h, rw, &want_w, &want_h);
    if (s->sdiv < 1 || s->sw != want_w || s->sh != want_h) {
        rs_error("%s/ssao.exr: size %dx%d, want %dx%d (pass size %s of %s/manifest.json)", run, s->sw, s->sh,
                 want_w, want_h, rt_size_name(sk), s->shaders);
        return RS_ERR;
    }
    if (rw != rh || rw != s->m.params.rsm_size) {
        rs_error("%s/rsm.exr: size %dx%d, want rsm.size=%d of %s/manifest.json", run, rw, rh,
                 s->m.params.rsm_size, s->shaders);
        return RS_ERR;
    }
    if (s->m.sets.kernel_n < 1 || s->m.sets.noise_m < 1 || !s->m.sets.kernel || !s->m.sets.noise) {
        rs_error("%s/manifest.json: ssao kernel/noise: missing baked sets", s->shaders);
        return RS_ERR;
    }
    s->w = w;
    s->h = h;
    s->rsm = rw;
    return RS_OK;
}

/* The uniforms are recomputed from the scene file; if it (or the scene
 * loader) changed since the run, R, k and the camera may no longer match.
 * The G-buffer's lightpos is the light matrix applied to the position, so
 * recomputing it checks the light matrix (and so the scene) cheaply. */
static double lightpos_mismatch(const ref_state *s, const rs_frame_ubo *f)
{
    double worst = 0;
    long npix = (long)s->w * s->h, step = npix / 4096 + 1;
    for (long i = 0; i < npix; i += step) {
        if (s->g_depth[i] == 1.0f || s->g_lp[i * 4 + 3] < 0.5f)
            continue;
        float c[4];
        mat_point(f->light_view_proj, s->g_pos + i * 4, c);
        float want[3] = {(c[0] / c[3]) * 0.5f + 0.5f, (c[1] / c[3]) * 0.5f + 0.5f, c[2] / c[3]};
        for (int k = 0; k < 3; k++)
            worst = fmax(worst, fabs((double)want[k] - s->g_lp[i * 4 + k]));
    }
    return worst;
}

enum { P_SSAO = 0, P_BLUR, P_LIGHT, P_COUNT };
static const char *const ref_pass[P_COUNT] = {"ssao", "blur", "lighting"};
static const char *const ref_att[P_COUNT] = {"ao", "ao", "color"};

/* Saved (top-row-first) layer from a memory-order buffer. */
static void saved_layer(rs_layer *l, const char *name, const float *mem, int w, int h, int nc)
{
    rs_layer_init(l, name, w, h, nc, 0);
    flip_rows(l->data, mem, w, h, nc);
}

static int write_png_layer(const char *dir, const char *rel, const rs_layer *l)
{
    uint8_t *px = rs_malloc((size_t)l->w * l->h * 3);
    rs_preview(l, NULL, px);
    char *p = rs_path_join(dir, rel);
    int rc = rs_png_write(p, l->w, l->h, 3, px);
    free(p);
    free(px);
    return rc;
}

int ref_main(int argc, char **argv)
{
    ref_args a;
    if (parse_args(argc, argv, &a) != RS_OK)
        return RS_EXIT_BAD_INPUT;
    rs_tol_table tol;
    ref_tol_defaults(&tol);
    if (a.tol && rs_tol_load_ini(&tol, a.tol) != RS_OK)
        return RS_EXIT_BAD_INPUT;
    ref_state s;
    memset(&s, 0, sizeof(s));
    if (load_state(a.run, &s) != RS_OK) {
        state_free(&s);
        return RS_EXIT_BAD_INPUT;
    }
    const int w = s.w, h = s.h;
    const long npix = (long)w * h;
    rs_frame_ubo f;
    rs_ref_frame_fill(&s.sc, &s.m.params, w, h, &f);
    double lp_err = lightpos_mismatch(&s, &f);
    if (lp_err > 1e-3)
        rs_warn("%s: gbuffer lightpos differs by %.3g from the light matrix of %s: the scene or the "
                "scene loader changed since the run, the recomputed uniforms may not match",
                a.run, lp_err, s.scene);
    rs_ref_inputs in = {.w = w,
                        .h = h,
                        .g_position = s.g_pos,
                        .g_normal = s.g_nrm,
                        .g_albedo = s.g_alb,
                        .g_lightpos = s.g_lp,
                        .g_emissive = s.g_em,
                        .g_depth = s.g_depth,
                        .rsm_size = s.rsm,
                        .r_position = s.r_pos,
                        .r_normal = s.r_nrm,
                        .r_flux = s.r_flux,
                        .r_depth = s.r_depth,
                        .ssao = s.ssao,
                        .ao = s.blur};
    const rs_variant *v = &s.m.params;
    const rs_bake *bk = &s.m.sets;

    /* pixels: all (memory order) or a seeded sample */
    int full = a.full || npix <= 256L * 256L;
    long n = full ? npix : a.samples;
    long *idx = rs_malloc(sizeof(long) * (size_t)n);
    uint64_t st = a.seed;
    for (long i = 0; i < n; i++)
        idx[i] = full ? i : (long)(splitmix64(&st) % (uint64_t)npix);
    /* the ssao pass may be smaller (ssao.scale): its own pixels, picked the same way */
    const long snpix = (long)s.sw * s.sh;
    long sn = full ? snpix : a.samples;
    long *sidx = rs_malloc(sizeof(long) * (size_t)sn);
    st = a.seed;
    for (long i = 0; i < sn; i++)
        sidx[i] = full ? i : (long)(splitmix64(&st) % (uint64_t)snpix);
    const int pw[P_COUNT] = {s.sw, w, w}, ph[P_COUNT] = {s.sh, h, h};
    const long pn[P_COUNT] = {sn, n, n};
    long *const pidx[P_COUNT] = {sidx, idx, idx};

    /* CPU values and GPU values at those pixels, per pass */
    static const int nc[P_COUNT] = {1, 1, 4};
    const float *gpu_mem[P_COUNT] = {s.ssao, s.blur, s.color};
    float *cpu[P_COUNT], *gpu[P_COUNT];
    double t0 = rs_now(), secs[P_COUNT];
    for (int p = 0; p < P_COUNT; p++) {
        cpu[p] = rs_calloc((size_t)pn[p] * nc[p], sizeof(float));
        gpu[p] = rs_malloc(sizeof(float) * (size_t)pn[p] * nc[p]);
        for (long i = 0; i < pn[p]; i++) {
            int x = (int)(pidx[p][i] % pw[p]), y = (int)(pidx[p][i] / pw[p]);
            float *o = cpu[p] + i * nc[p];
            if (p == P_SSAO)
                o[0] = ssao_pixel_div(&in, &f, v, bk, x, y, s.sdiv);
            else if (p == P_BLUR)
                o[0] = blur_pixel_div(s.ssao, s.sw, s.sh, s.g_depth, w, v->blur_size, x, y, s.sdiv);
            else
                rs_ref_lighting_pixel(&in, &f, v, bk, x, y, o);
            memcpy(gpu[p] + i * nc[p], gpu_mem[p] + pidx[p][i] * nc[p], sizeof(float) * (size_t)nc[p]);
        }
        secs[p] = rs_now() - t0;
        t0 = rs_now();
    }

    rs_diff_row rows[P_COUNT];
    rs_diff_result r = {.title = "rsmc ref",
                        .label_a = "GPU",
                        .label_b = "CPU",
                        .run_a = a.run,
                        .run_b = "CPU reference",
                        .n_rows = P_COUNT,
                        .rows = rows};
    snprintf(r.info_a, sizeof(r.info_a), "%dx%d, rsm %d, %s", w, h, s.rsm, s.shaders);
    snprintf(r.info_b, sizeof(r.info_b), full ? "all %ld pixels" : "%ld sampled pixels, seed %llu", n,
             (unsigned long long)a.seed);
    rs_stage stage = {0};
    int rc = RS_OK;
    if (a.out) {
        if (rs_stage_begin(&stage, a.out) != RS_OK)
            rc = RS_ERR;
        else {
            char *d = rs_path_join(stage.tmp_dir, "img");
            rc = rs_mkdir_p(d);
            free(d);
            d = rs_path_join(stage.tmp_dir, "heat");
            if (rc == RS_OK)
                rc = rs_mkdir_p(d);
            free(d);
        }
    }
    rs_layer out_layers[P_COUNT];
    memset(out_layers, 0, sizeof(out_layers));
    for (int p = 0; p < P_COUNT; p++) {
        rs_diff_row *row = &rows[p];
        memset(row, 0, sizeof(*row));
        snprintf(row->pass, sizeof(row->pass), "%s", ref_pass[p]);
        snprintf(row->att, sizeof(row->att), "%s", ref_att[p]);
        row->kind = rs_tol_kind_of(ref_att[p]);
        row->tol = rs_tol_for(&tol, ref_pass[p], ref_att[p]);
        rs_layer lg, lc;
        const int W = pw[p], H = ph[p];
        const long N = pn[p];
        const long *ix = pidx[p];
        if (full) {
            saved_layer(&lg, ref_att[p], gpu[p], W, H, nc[p]);
            saved_layer(&lc, ref_att[p], cpu[p], W, H, nc[p]);
        } else {
            rs_layer_init(&lg, ref_att[p], (int)N, 1, nc[p], 0);
            rs_layer_init(&lc, ref_att[p], (int)N, 1, nc[p], 0);
            memcpy(lg.data, gpu[p], sizeof(float) * (size_t)N * nc[p]);
            memcpy(lc.data, cpu[p], sizeof(float) * (size_t)N * nc[p]);
        }
        float *err = rs_malloc(sizeof(float) * (size_t)lg.w * lg.h);
        rs_diff_layers(&lg, &lc, row->kind, row->tol, 0, &row->m, err);
        row->status = row->m.within ? RS_ROW_WITHIN : RS_ROW_OVER;
        if (!full) { /* sample index -> saved coordinates */
            long wi = ix[row->m.worst_x];
            row->m.worst_x = (int)(wi % W);
            row->m.worst_y = H - 1 - (int)(wi / W);
        }
        if (rc == RS_OK && a.out) {
            /* ref image: full, or the sampled pixels over zero */
            rs_layer *ol = &out_layers[p];
            if (full) {
                *ol = lc;
                lc.data = NULL;
            } else {
                float *mem = rs_calloc((size_t)W * H * nc[p], sizeof(float));
                for (long i = 0; i < N; i++)
                    memcpy(mem + ix[i] * nc[p], cpu[p] + i * nc[p], sizeof(float) * (size_t)nc[p]);
                saved_layer(ol, ref_att[p], mem, W, H, nc[p]);
                free(mem);
            }
            char rel[128];
            snprintf(row->img_a, sizeof(row->img_a), "img/GPU.%s.%s.png", ref_pass[p], ref_att[p]);
            snprintf(row->img_b, sizeof(row->img_b), "img/CPU.%s.%s.png", ref_pass[p], ref_att[p]);
            rs_layer gl_full;
            saved_layer(&gl_full, ref_att[p], gpu_mem[p], W, H, nc[p]);
            rc = write_png_layer(stage.tmp_dir, row->img_a, &gl_full);
            rs_layer_free(&gl_full);
            if (rc == RS_OK)
                rc = write_png_layer(stage.tmp_dir, row->img_b, ol);
            if (rc == RS_OK && full) {
                uint8_t *px = rs_malloc((size_t)W * H * 3);
                rs_diff_heat_rgb(err, W, H, px);
                snprintf(rel, sizeof(rel), "heat/%s.%s.png", ref_pass[p], ref_att[p]);
                snprintf(row->heat, sizeof(row->heat), "%s", rel);
                char *hp = rs_path_join(stage.tmp_dir, rel);
                rc = rs_png_write(hp, W, H, 3, px);
                free(hp);
                free(px);
            }
            if (rc == RS_OK) {
                snprintf(rel, sizeof(rel), "%s.exr", ref_pass[p]);
                char *ep = rs_path_join(stage.tmp_dir, rel);
                rc = rs_exr_write(ep, ol, 1);
                free(ep);
            }
        }
        free(err);
        rs_layer_free(&lg);
        if (lc.data)
            rs_layer_free(&lc);
    }
    rs_diff_summarize(&r);
    if (rc == RS_OK && a.out) {
        cJSON *root = cJSON_CreateObject();
        cJSON_AddStringToObject(root, "run", a.run);
        cJSON_AddStringToObject(root, "shaders", s.shaders);
        cJSON_AddStringToObject(root, "scene", s.scene);
        cJSON_AddNumberToObject(root, "width", w);
        cJSON_AddNumberToObject(root, "height", h);
        cJSON_AddStringToObject(root, "pixels", full ? "full" : "sampled");
        cJSON_AddNumberToObject(root, "samples", (double)n);
        cJSON_AddNumberToObject(root, "seed", (double)a.seed);
        cJSON_AddNumberToObject(root, "within", r.n_within);
        cJSON_AddNumberToObject(root, "over", r.n_over);
        cJSON *arr = cJSON_AddArrayToObject(root, "rows");
        for (int p = 0; p < P_COUNT; p++)
            cJSON_AddItemToArray(arr, rs_diff_row_json(&rows[p], 0));
        char *txt = cJSON_Print(root);
        cJSON_Delete(root);
        rs_buf b = {0};
        rs_buf_puts(&b, txt);
        rs_buf_puts(&b, "\n");
        free(txt);
        char *jp = rs_path_join(stage.tmp_dir, "ref.json");
        rc = rs_write_file_atomic(jp, b.data, b.len);
        free(jp);
        rs_buf_free(&b);
        if (rc == RS_OK) {
            char *hp = rs_path_join(stage.tmp_dir, "report.html");
            rc = rs_report_write_html(hp, &r);
            free(hp);
        }
    }
    if (a.out && stage.tmp_dir) {
        if (rc == RS_OK)
            rc = rs_stage_commit(&stage);
        else
            rs_stage_abort(&stage);
    }
    for (int p = 0; p < P_COUNT; p++) {
        free(cpu[p]);
        free(gpu[p]);
        if (out_layers[p].data)
            rs_layer_free(&out_layers[p]);
    }
    free(idx);
    free(sidx);
    state_free(&s);
    if (rc != RS_OK)
        return RS_EXIT_BAD_INPUT;
    rs_diff_print_table(stdout, &r);
    printf("ref: %s (%.2fs CPU)\n", full ? "all pixels" : "sampled pixels", secs[0] + secs[1] + secs[2]);
    printf("ref: ssao %s (max abs %.3g) blur %s (max abs %.3g) lighting %s (max abs %.3g)\n",
           rows[0].status == RS_ROW_WITHIN ? "PASS" : "FAIL", rows[0].m.max_abs,
           rows[1].status == RS_ROW_WITHIN ? "PASS" : "FAIL", rows[1].m.max_abs,
           rows[2].status == RS_ROW_WITHIN ? "PASS" : "FAIL", rows[2].m.max_abs);
    return r.n_over ? 1 : 0;
}
