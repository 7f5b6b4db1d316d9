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
 * Reads RUN/run.json ("shaders", "scene"), the manifest (baked parameters,
 * sets and the pass list) and RUN's own EXRs; recomputes each pass of the
 * manifest that has a CPU implementation (the pass table below) from the
 * run's outputs its manifest inputs name: ssao from the G-buffer, blur from
 * RUN's ssao and lighting from RUN's blur, G-buffer and RSM (so errors do not
 * compound), and compares each with RUN's GPU output by diff's metrics. The
 * other passes are listed as having no CPU implementation. Every pixel when
 * w*h <= 256*256 or --full, else N pixels (default 4096) drawn with seed S
 * (default 1). Last line "ref: ssao PASS|FAIL (max abs X) blur ... lighting
 * ...", one entry per recomputed pass in pipeline order.
 * -o DIR (staged): PASS.exr per recomputed pass (the CPU values; sampled
 * mode: sampled pixels only, others 0), img/ previews, heat/ maps (full
 * mode), ref.json and report.html. Exit 0 / 1 / 2 as diff. */
#include <assert.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "cli.h"
#include "diffcore.h"
#include "help.h"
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

/* rsm.frag's rsm_q12: [0,1] to 12 bits */
static unsigned q12(float v)
{
    v = v < 0.0f ? 0.0f : v > 1.0f ? 1.0f : v;
    return (unsigned)floorf(v * 4095.0f + 0.5f);
}

void rs_ref_rsm_pack(const float n[3], const float albedo[3], float out[3])
{
    float l = fabsf(n[0]) + fabsf(n[1]) + fabsf(n[2]);
    float px = n[0] / l, py = n[1] / l;
    if (n[2] < 0.0f) {
        float ox = (1.0f - fabsf(py)) * (px >= 0.0f ? 1.0f : -1.0f);
        float oy = (1.0f - fabsf(px)) * (py >= 0.0f ? 1.0f : -1.0f);
        px = ox;
        py = oy;
    }
    out[0] = (float)(q12(px * 0.5f + 0.5f) | (q12(py * 0.5f + 0.5f) << 12));
    out[1] = (float)(q12(albedo[0]) | (q12(albedo[1]) << 12));
    out[2] = (float)q12(albedo[2]);
}

void rs_ref_rsm_unpack(const float *packed, int rsm_size, long t, const rs_frame_ubo *f, float pos[4],
                       float nrm[4], float flux[4])
{
    const float *pk = packed + t * 4;
    const float *M = f->rsm_texel_to_world;
    const float tx = (float)(t % rsm_size), ty = (float)(t / rsm_size);
    for (int r = 0; r < 3; r++)
        pos[r] = M[r] * tx + M[4 + r] * ty + M[8 + r] * pk[0] + M[12 + r];
    pos[3] = 1.0f;
    const unsigned nb = (unsigned)pk[1], ab = (unsigned)pk[2];
    float e[2] = {(float)(nb & 4095u) * (2.0f / 4095.0f) - 1.0f, (float)(nb >> 12) * (2.0f / 4095.0f) - 1.0f};
    float n[3] = {e[0], e[1], 1.0f - fabsf(e[0]) - fabsf(e[1])};
    float tt = fmaxf(-n[2], 0.0f);
    n[0] += n[0] >= 0.0f ? -tt : tt;
    n[1] += n[1] >= 0.0f ? -tt : tt;
    normalize3(n);
    memcpy(nrm, n, sizeof n);
    nrm[3] = 0.0f;
    const float a[3] = {(float)(ab & 4095u), (float)(ab >> 12), (float)(unsigned)pk[3]};
    for (int c = 0; c < 3; c++) /* rsm_gather's el = E_L / 4095, times the 12-bit albedo */
        flux[c] = (f->light_color[c] * (1.0f / 4095.0f)) * a[c];
    flux[3] = 1.0f;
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

void rs_ref_coarse_indirect(const rs_ref_inputs *in, const rs_frame_ubo *f, const rs_variant *v,
                            const rs_bake *b, int x, int y, int div, float out[4])
{
    out[0] = out[1] = out[2] = out[3] = 0.0f;
    const long i = (long)(y * div) * in->w + x * div; /* the lower-left texel of its block */
    const float *lp = in->g_lightpos + i * 4;
    if (div == 1 || in->g_depth[i] == 1.0f || lp[3] <= 0.5f || !v->rsm_enabled)
        return;
    float n[3] = {in->g_normal[i * 4], in->g_normal[i * 4 + 1], in->g_normal[i * 4 + 2]};
    normalize3(n);
    rs_ref_indirect(in, f, v, b, in->g_position + i * 4, n, lp, out);
    out[3] = 1.0f;
}

/* lighting.frag's thresholds (its comment says why these; tighter at
 * rsm.scale 0.25) */
#define UP_NORMAL_MIN(div) ((div) == 4 ? 0.985f : 0.9f)
#define UP_PLANE(div) ((div) == 4 ? 0.005f : 0.02f)
#define UP_MIN_WEIGHT 0.3f

/* Whether coarse sample (cx, cy) counts for the pixel at X with normal N:
 * gathered, same orientation, on the pixel's tangent plane. */
static int coarse_similar(const rs_ref_inputs *in, const rs_frame_ubo *f, int cx, int cy, const float X[3],
                          const float n[3])
{
    if (in->e_ind[((long)cy * in->e_w + cx) * 4 + 3] < 0.5f)
        return 0;
    const long q = (long)(cy * in->e_div) * in->w + cx * in->e_div;
    float nq[3] = {in->g_normal[q * 4], in->g_normal[q * 4 + 1], in->g_normal[q * 4 + 2]};
    normalize3(nq);
    const float *xq = in->g_position + q * 4;
    const float d[3] = {xq[0] - X[0], xq[1] - X[1], xq[2] - X[2]};
    return dot3(n, nq) >= UP_NORMAL_MIN(in->e_div) &&
           fabsf(dot3(n, d)) <= UP_PLANE(in->e_div) * f->rsm_params[0];
}

/* Bilinear weights over the 2x2 coarse samples around (x, y), similar ones
 * only: acc rgb = sum w * E, acc[3] = sum w. */
static void coarse_upsample(const rs_ref_inputs *in, const rs_frame_ubo *f, int x, int y, const float X[3],
                            const float n[3], float acc[4])
{
    const int D = in->e_div, cx0 = x / D, cy0 = y / D;
    const float fx = (float)(x - cx0 * D) / (float)D, fy = (float)(y - cy0 * D) / (float)D;
    acc[0] = acc[1] = acc[2] = acc[3] = 0.0f;
    for (int j = 0; j < 2; j++)
        for (int i = 0; i < 2; i++) {
            const int cx = cx0 + i, cy = cy0 + j;
            const float wb = (i == 0 ? 1.0f - fx : fx) * (j == 0 ? 1.0f - fy : fy);
            if (wb == 0.0f || cx >= in->e_w || cy >= in->e_h || !coarse_similar(in, f, cx, cy, X, n))
                continue;
            const float *e = in->e_ind + ((long)cy * in->e_w + cx) * 4;
            for (int c = 0; c < 3; c++)
                acc[c] += wb * e[c];
            acc[3] += wb;
        }
}

void rs_ref_lighting_indirect(const rs_ref_inputs *in, const rs_frame_ubo *f, const rs_variant *v,
                              const rs_bake *b, int x, int y, const float X[3], const float n[3],
                              const float uv[2], float out[3], float *regathered)
{
    *regathered = 0.0f;
    if (!in->e_ind || in->e_div == 1 || !v->rsm_enabled) {
        rs_ref_indirect(in, f, v, b, X, n, uv, out);
        return;
    }
    float acc[4];
    coarse_upsample(in, f, x, y, X, n, acc);
    if (acc[3] < UP_MIN_WEIGHT) {
        *regathered = 1.0f;
        rs_ref_indirect(in, f, v, b, X, n, uv, out);
        return;
    }
    for (int c = 0; c < 3; c++)
        out[c] = acc[c] / acc[3];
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
    const int ad = in->ao_div > 1 ? in->ao_div : 1;
    const float ao = !in->ao ? 1.0f : ad == 1 ? in->ao[i] : in->ao[(long)(y / ad) * in->ao_w + x / ad];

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
        float regathered;
        S = rs_ref_shadow(in, f, v, b, lp, n);
        rs_ref_lighting_indirect(in, f, v, b, x, y, X, n, lp, E_ind, &regathered);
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
 * [color] [ssao.ao] [blur.ao] [lighting.color]. The per-pass defaults (blur's)
 * are in the pass table below. */

/* ------------------------------------------------------------ pass table */

/* What the CPU passes see: the run's layers, the recomputed uniforms, and the
 * extent of blur's ao input (ssao.scale makes it smaller than the screen). */
typedef struct ref_ctx {
    rs_ref_inputs in;
    rs_frame_ubo f;
    const rs_variant *v;
    const rs_bake *b;
    int ao_w, ao_h, ao_div;
    float *unpacked; /* rsm.packed as position, normal, flux (owned), or NULL */
} ref_ctx;

/* One output value of a CPU pass at pixel (x, y) of its own extent, which is
 * the screen divided by DIV. */
typedef void (*ref_pixel_fn)(const ref_ctx *c, int div, int x, int y, float *out);

static void ssao_px(const ref_ctx *c, int div, int x, int y, float *out)
{
    out[0] = ssao_pixel_div(&c->in, &c->f, c->v, c->b, x, y, div);
}

static void blur_px(const ref_ctx *c, int div, int x, int y, float *out)
{
    /* at the screen (div 1): taps around (x, y) / ao_div and the background
     * test; at ssao's extent (div = ao_div): taps around (x, y), no test
     * (lighting does not read the ao of its background) */
    const int d = c->ao_div / div > 1 ? c->ao_div / div : 1;
    out[0] = blur_pixel_div(c->in.ssao, c->ao_w, c->ao_h, div == 1 ? c->in.g_depth : NULL, c->in.w,
                            c->v->blur_size, x, y, d);
}

static void lighting_px(const ref_ctx *c, int div, int x, int y, float *out)
{
    rs_ref_lighting_pixel(&c->in, &c->f, c->v, c->b, x, y, out);
}

/* lighting's E_ind at (x, y) (a = 1 where the gather ran, 0 elsewhere, as
 * lighting.frag writes it) and whether it was gathered again there. */
static void lighting_e_ind(const ref_ctx *c, int x, int y, float out[4], float *regathered)
{
    const long i = (long)y * c->in.w + x;
    out[0] = out[1] = out[2] = out[3] = 0.0f;
    *regathered = 0.0f;
    const float *lp = c->in.g_lightpos + i * 4;
    if (c->in.g_depth[i] == 1.0f || lp[3] <= 0.5f)
        return;
    float n[3] = {c->in.g_normal[i * 4], c->in.g_normal[i * 4 + 1], c->in.g_normal[i * 4 + 2]};
    normalize3(n);
    rs_ref_lighting_indirect(&c->in, &c->f, c->v, c->b, x, y, c->in.g_position + i * 4, n, lp, out,
                             regathered);
    out[3] = 1.0f;
}

static void indirect_px(const ref_ctx *c, int div, int x, int y, float *out)
{
    float regathered;
    (void)div;
    lighting_e_ind(c, x, y, out, &regathered);
}

static void regather_px(const ref_ctx *c, int div, int x, int y, float *out)
{
    float e[4];
    (void)div;
    lighting_e_ind(c, x, y, e, out);
}

/* the indirect pass: the coarse E_ind */
static void coarse_px(const ref_ctx *c, int div, int x, int y, float *out)
{
    rs_ref_coarse_indirect(&c->in, &c->f, c->v, c->b, x, y, div, out);
}

/* SSAO needs its baked kernel and noise: a manifest without them cannot be
 * recomputed (NULL: fine). */
static const char *ssao_check(const rt_manifest *m)
{
    const rs_bake *b = &m->sets;
    if (b->kernel_n < 1 || b->noise_m < 1 || !b->kernel || !b->noise)
        return "ssao kernel/noise: missing baked sets";
    return NULL;
}

/* The passes with a CPU implementation, by manifest pass name. This is the
 * one place outside the generator that names passes: any other pass of a
 * manifest (the scene passes, a post pass) is reported as having none.
 *   att:      the output compared with the GPU's, CHANNELS floats a texel
 *   samplers: the inputs it reads, by the sampler names of its template,
 *             found in that pass's inputs in the manifest (so the producing
 *             pass comes from the manifest, not from here)
 *   tol:      a default tolerance of PASS.ATT when has_tol (see above)
 *   optional: a second attachment of a pass that older manifests lack
 *             (skipped there rather than failing the run) */
typedef struct ref_impl {
    const char *pass, *att;
    int channels;
    const char *const *samplers; /* NULL-terminated */
    ref_pixel_fn pixel;
    const char *(*check)(const rt_manifest *m);
    int has_tol;
    rs_tol tol;
    int optional;
} ref_impl;

static const ref_impl ref_impls[] = {
    {"indirect", "e_ind", 4,
     (const char *const[]){"g_position", "g_normal", "g_lightpos", "g_depth", "?rsm_position", "?rsm_normal",
                           "?rsm_flux", "?rsm_packed", NULL},
     coarse_px, NULL},
    {"ssao", "ao", 1, (const char *const[]){"g_position", "g_normal", "g_depth", NULL}, ssao_px, ssao_check},
    {"blur", "ao", 1, (const char *const[]){"ssao_ao", "g_depth", NULL}, blur_px, NULL, 1, {0.002, 0.0}},
    {"lighting", "color", 4,
     (const char *const[]){"g_position", "g_normal", "g_albedo", "g_lightpos", "g_emissive", "g_depth",
                           "?rsm_position", "?rsm_normal", "?rsm_flux", "?rsm_packed", "rsm_depth", "blur_ao",
                           "?coarse_e_ind", NULL},
     lighting_px, NULL},
    {"lighting", "indirect", 4,
     (const char *const[]){"g_position", "g_normal", "g_lightpos", "g_depth", "?rsm_position", "?rsm_normal",
                           "?rsm_flux", "?rsm_packed", "?coarse_e_ind", NULL},
     indirect_px, NULL, 0, {0, 0}, 1},
    {"lighting", "regather", 1,
     (const char *const[]){"g_position", "g_normal", "g_lightpos", "g_depth", "?rsm_position", "?rsm_normal",
                           "?rsm_flux", "?rsm_packed", "?coarse_e_ind", NULL},
     regather_px, NULL, 0, {0, 0}, 1},
};
enum { N_IMPLS = (int)RS_COUNT(ref_impls) };

/* Where each sampler a CPU pass reads lands in rs_ref_inputs, and its
 * channel count there. */
typedef struct ref_sampler {
    const char *name;
    int channels;
    size_t field;
} ref_sampler;

#define IN_FIELD(f) offsetof(rs_ref_inputs, f)
static const ref_sampler ref_samplers[] = {
    {"g_position", 4, IN_FIELD(g_position)},
    {"g_normal", 4, IN_FIELD(g_normal)},
    {"g_albedo", 4, IN_FIELD(g_albedo)},
    {"g_lightpos", 4, IN_FIELD(g_lightpos)},
    {"g_emissive", 4, IN_FIELD(g_emissive)},
    {"g_depth", 1, IN_FIELD(g_depth)},
    {"rsm_position", 4, IN_FIELD(r_position)},
    {"rsm_normal", 4, IN_FIELD(r_normal)},
    {"rsm_flux", 4, IN_FIELD(r_flux)},
    {"rsm_packed", 4, IN_FIELD(r_packed)},
    {"rsm_depth", 1, IN_FIELD(r_depth)},
    {"ssao_ao", 1, IN_FIELD(ssao)},
    {"blur_ao", 1, IN_FIELD(ao)},
    {"coarse_e_ind", 4, IN_FIELD(e_ind)},
};
enum { N_SAMPLERS = (int)RS_COUNT(ref_samplers), N_SIZE_KINDS = RT_SIZE_SCREEN_QUARTER + 1 };

static const ref_impl *impl_named(const char *pass)
{
    for (size_t i = 0; i < RS_COUNT(ref_impls); i++)
        if (!strcmp(ref_impls[i].pass, pass))
            return &ref_impls[i];
    return NULL;
}

static int sampler_index(const char *name)
{
    name += name[0] == '?';
    for (int i = 0; i < N_SAMPLERS; i++)
        if (!strcmp(ref_samplers[i].name, name))
            return i;
    return -1;
}

const char *rs_ref_cpu_attachment(const char *pass)
{
    const ref_impl *im = impl_named(pass);
    return im ? im->att : NULL;
}

static void ref_tol_defaults(rs_tol_table *t)
{
    rs_tol_defaults(t);
    t->kind[RS_KIND_AO] = (rs_tol){0.005, 0.001};
    t->kind[RS_KIND_COLOR] = (rs_tol){0.02, 0.001};
    t->n_over = 0;
    for (size_t i = 0; i < RS_COUNT(ref_impls); i++) {
        if (!ref_impls[i].has_tol)
            continue;
        int k = t->n_over++;
        snprintf(t->over[k].name, sizeof(t->over[k].name), "%s.%s", ref_impls[i].pass, ref_impls[i].att);
        t->over[k].tol = ref_impls[i].tol;
        t->over[k].has_value = t->over[k].has_fraction = 1;
    }
}

/* ------------------------------------------------------------ run inputs */

static void flip_rows(float *dst, const float *src, int w, int h, int nc)
{
    size_t row = (size_t)w * nc;
    for (int y = 0; y < h; y++)
        memcpy(dst + (size_t)(h - 1 - y) * row, src + (size_t)y * row, row * sizeof(float));
}

/* Finds layer NAME among the N LAYERS of RUN/PASS.exr with NC channels and
 * size W x H (W = 0: any, then set); returns a memory-order copy (malloc'd)
 * or NULL after an error. */
static float *take_layer(const char *run, const char *pass, const rs_layer *layers, int n, const char *name,
                         int nc, int *w, int *h)
{
    int i = rs_layer_find(layers, n, name);
    if (i < 0) {
        rs_error("%s/%s.exr: attachment %s missing", run, pass, name);
        return NULL;
    }
    const rs_layer *l = &layers[i];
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

static int load_run_pass(const char *run, const char *pass, rs_layer **layers, int *n)
{
    char file[64];
    snprintf(file, sizeof(file), "%s.exr", pass);
    char *p = rs_path_join(run, file);
    *layers = NULL;
    *n = 0;
    int rc;
    if (!rs_file_exists(p)) {
        rs_error("%s: missing (pass %s)", p, pass);
        rc = RS_ERR;
    } else {
        rc = rs_exr_read(p, layers, n);
        if (rc != RS_OK) {
            *layers = NULL;
            *n = 0;
        }
    }
    free(p);
    return rc;
}

char *rs_ref_run_path(const char *run, const char *p)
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

/* ------------------------------------------------------------ arguments */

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
                rs_error("ref: %s: missing value (usage: %s)", s, rs_help_synopsis("ref"));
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
            rs_error("ref: unknown option %s (usage: %s)", s, rs_help_synopsis("ref"));
            return RS_ERR;
        } else if (!a->run) {
            a->run = s;
        } else {
            rs_error("ref: %s: only one run folder, want rsmc ref RUN", s);
            return RS_ERR;
        }
    }
    if (!a->run) {
        rs_error("ref: want a run folder (usage: %s)", rs_help_synopsis("ref"));
        return RS_ERR;
    }
    return RS_OK;
}

/* ------------------------------------------------------------ run state */

/* Everything read from a run folder, owned here (state_free). */
typedef struct ref_state {
    const char *run;
    char *shaders, *scene;
    rt_manifest m;
    int have_m;
    rs_scene sc;
    int have_sc;
    const ref_impl *impl[RT_MAX_PASSES];             /* per manifest pass; NULL: no CPU implementation */
    unsigned char use[RT_MAX_PASSES][N_IMPLS];       /* which ref_impls entries run for each pass */
    unsigned need[RT_MAX_PASSES];                    /* per pass, a bit per output the CPU reference reads */
    float *layer[RT_MAX_PASSES][RT_MAX_ATTACHMENTS]; /* memory-order copies of those outputs */
    int bound[N_SAMPLERS][2];                        /* (pass, output) of each sampler, or -1 */
    int size_w[N_SIZE_KINDS], size_h[N_SIZE_KINDS];  /* the run's extent of each pass size kind */
    int unpack_src[3][2]; /* packed: (pass, output) of rsm.position/normal/flux to check against, or -1 */
} ref_state;

static void state_free(ref_state *s)
{
    free(s->shaders);
    free(s->scene);
    if (s->have_m)
        rt_manifest_free(&s->m);
    if (s->have_sc)
        rs_scene_free(&s->sc);
    for (int p = 0; p < RT_MAX_PASSES; p++)
        for (int a = 0; a < RT_MAX_ATTACHMENTS; a++)
            free(s->layer[p][a]);
}

static const char *json_str(const cJSON *j, const char *key)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(j, key);
    return cJSON_IsString(v) ? v->valuestring : NULL;
}

/* RUN/run.json: the shaders folder and the scene file of the run. */
static int read_run_json(const char *run, ref_state *s)
{
    if (!rs_is_dir(run)) {
        rs_error("%s: run folder not found", run);
        return RS_ERR;
    }
    char *jp = rs_path_join(run, "run.json");
    char *text = rs_read_file(jp, NULL);
    cJSON *j = text ? cJSON_Parse(text) : NULL;
    free(text);
    int rc = text ? RS_OK : RS_ERR;
    if (text && !j) {
        rs_error("%s: not valid JSON", jp);
        rc = RS_ERR;
    } else if (j) {
        const char *sh = json_str(j, "shaders"), *scn = json_str(j, "scene");
        if (!sh || !scn) {
            rs_error("%s: %s: missing or not a string", jp, !sh ? "shaders" : "scene");
            rc = RS_ERR;
        } else {
            s->shaders = rs_ref_run_path(run, sh);
            s->scene = rs_ref_run_path(run, scn);
        }
    }
    cJSON_Delete(j);
    free(jp);
    return rc;
}

/* Binds sampler NAME of CPU pass P to the output it reads, as the manifest's
 * inputs of P say, and marks that output as needed. */
static int bind_sampler(ref_state *s, int p, const char *name)
{
    const rt_pass_desc *pd = &s->m.passes[p];
    const int k = sampler_index(name);
    /* "?NAME": read when the manifest has it (coarse_e_ind: older manifests
     * have no indirect pass, and lighting gathers everywhere there) */
    const int optional = name[0] == '?';
    name += optional;
    assert(k >= 0); /* every sampler of ref_impls is in ref_samplers */
    for (int i = 0; i < pd->n_inputs; i++) {
        const rt_input_desc *in = &pd->inputs[i];
        if (strcmp(in->sampler, name))
            continue;
        const rt_attachment_desc *ad = &s->m.passes[in->pass].outputs[in->attachment];
        if (rt_format_channels(ad->format) != ref_samplers[k].channels) {
            rs_error("%s/manifest.json: pass '%s': input %s: %s, the CPU reference wants %d channels",
                     s->shaders, pd->name, name, rt_format_name(ad->format), ref_samplers[k].channels);
            return RS_ERR;
        }
        s->bound[k][0] = in->pass;
        s->bound[k][1] = in->attachment;
        s->need[in->pass] |= 1u << in->attachment;
        return RS_OK;
    }
    if (optional)
        return RS_OK;
    rs_error("%s/manifest.json: pass '%s': no input %s, which its CPU reference reads", s->shaders, pd->name,
             name);
    return RS_ERR;
}

static int pass_input(const rt_pass_desc *pd, const char *sampler)
{
    for (int i = 0; i < pd->n_inputs; i++)
        if (!strcmp(pd->inputs[i].sampler, sampler))
            return i;
    return -1;
}

/* A gathering CPU pass P reads the RSM as the separate rsm_position/normal/
 * flux or as rsm_packed (attachments.rsm); with packed, the producing pass's
 * position/normal/flux (saved as ever) are read too, to check the unpacking. */
static int plan_rsm(ref_state *s, int p, const ref_impl *im)
{
    int gathers = 0;
    for (const char *const *n = im->samplers; *n; n++)
        gathers |= !strcmp(*n, "?rsm_packed");
    const rt_pass_desc *pd = &s->m.passes[p];
    const int pk = pass_input(pd, "rsm_packed");
    if (!gathers || pk >= 0) {
        static const char *const names[3] = {"position", "normal", "flux"};
        for (int k = 0; gathers && k < 3; k++) {
            const int src = pd->inputs[pk].pass, a = rt_manifest_attachment(&s->m.passes[src], names[k]);
            if (a >= 0 && rt_format_channels(s->m.passes[src].outputs[a].format) == 4) {
                s->unpack_src[k][0] = src;
                s->unpack_src[k][1] = a;
                s->need[src] |= 1u << a;
            }
        }
        return RS_OK;
    }
    static const char *const sep[3] = {"rsm_position", "rsm_normal", "rsm_flux"};
    for (int k = 0; k < 3; k++)
        if (pass_input(pd, sep[k]) < 0) {
            rs_error(
                "%s/manifest.json: pass '%s': no input %s (or rsm_packed), which its CPU reference reads",
                s->shaders, pd->name, sep[k]);
            return RS_ERR;
        }
    return RS_OK;
}

/* Plans ref_impls[K] for pass P: the output it compares and the inputs it
 * reads. */
static int plan_impl(ref_state *s, int p, int k)
{
    const ref_impl *im = &ref_impls[k];
    int a = rt_manifest_attachment(&s->m.passes[p], im->att);
    if (a < 0 && im->optional)
        return RS_OK;
    if (a < 0 || rt_format_channels(s->m.passes[p].outputs[a].format) != im->channels) {
        rs_error("%s/manifest.json: pass '%s': no %d-channel output %s to compare", s->shaders, im->pass,
                 im->channels, im->att);
        return RS_ERR;
    }
    s->need[p] |= 1u << a;
    s->use[p][k] = 1;
    for (const char *const *n = im->samplers; *n; n++)
        if (bind_sampler(s, p, *n) != RS_OK)
            return RS_ERR;
    return plan_rsm(s, p, im);
}

/* Which passes of the manifest have a CPU implementation, and which of the
 * run's layers those read and compare. */
static int plan_passes(ref_state *s)
{
    for (int k = 0; k < N_SAMPLERS; k++)
        s->bound[k][0] = s->bound[k][1] = -1;
    for (int k = 0; k < 3; k++)
        s->unpack_src[k][0] = s->unpack_src[k][1] = -1;
    for (int p = 0; p < s->m.n_passes; p++) {
        const ref_impl *im = s->impl[p] = impl_named(s->m.passes[p].name);
        if (!im)
            continue;
        const char *why = im->check ? im->check(&s->m) : NULL;
        if (why) {
            rs_error("%s/manifest.json: %s", s->shaders, why);
            return RS_ERR;
        }
        for (int k = 0; k < N_IMPLS; k++)
            if (!strcmp(ref_impls[k].pass, im->pass) && plan_impl(s, p, k) != RS_OK)
                return RS_ERR;
    }
    return RS_OK;
}

/* Reads every needed PASS.exr of the run (in pipeline order, so the first
 * broken file is the one named) and keeps the needed layers; layers of one
 * pass size kind must agree in size. */
static int load_layers(ref_state *s)
{
    rs_layer *exr[RT_MAX_PASSES] = {0};
    int n_exr[RT_MAX_PASSES] = {0}, rc = RS_OK;
    for (int p = 0; p < s->m.n_passes && rc == RS_OK; p++)
        if (s->need[p])
            rc = load_run_pass(s->run, s->m.passes[p].name, &exr[p], &n_exr[p]);
    for (int p = 0; p < s->m.n_passes && rc == RS_OK; p++) {
        const rt_pass_desc *pd = &s->m.passes[p];
        for (int a = 0; a < pd->n_outputs && rc == RS_OK; a++) {
            if (!(s->need[p] & (1u << a)))
                continue;
            const rt_attachment_desc *ad = &pd->outputs[a];
            s->layer[p][a] =
                take_layer(s->run, pd->name, exr[p], n_exr[p], ad->name, rt_format_channels(ad->format),
                           &s->size_w[pd->size], &s->size_h[pd->size]);
            rc = s->layer[p][a] ? RS_OK : RS_ERR;
        }
    }
    for (int p = 0; p < s->m.n_passes; p++)
        rs_layers_free(exr[p], n_exr[p]);
    return rc;
}

/* Index of the first needed pass of size kind K (for messages), or -1. */
static int pass_of_size(const ref_state *s, rt_size_kind k)
{
    for (int p = 0; p < s->m.n_passes; p++)
        if (s->need[p] && s->m.passes[p].size == k)
            return p;
    return -1;
}

/* The run's extents against the manifest: the RSM is rsm.size square, the
 * scaled passes (ssao.scale) are their size kind of the screen. */
static int check_sizes(const ref_state *s)
{
    const int w = s->size_w[RT_SIZE_SCREEN], h = s->size_h[RT_SIZE_SCREEN], rw = s->size_w[RT_SIZE_RSM];
    if (!w) {
        rs_error("%s/manifest.json: no screen-sized pass for the CPU reference to read", s->shaders);
        return RS_ERR;
    }
    for (int k = RT_SIZE_SCREEN_HALF; k < N_SIZE_KINDS; k++) {
        int p = pass_of_size(s, (rt_size_kind)k), want_w, want_h;
        rt_size_extent((rt_size_kind)k, w, h, rw, &want_w, &want_h);
        if (p >= 0 && (s->size_w[k] != want_w || s->size_h[k] != want_h)) {
            rs_error("%s/%s.exr: size %dx%d, want %dx%d (pass size %s of %s/manifest.json)", s->run,
                     s->m.passes[p].name, s->size_w[k], s->size_h[k], want_w, want_h,
                     rt_size_name((rt_size_kind)k), s->shaders);
            return RS_ERR;
        }
    }
    int rp = pass_of_size(s, RT_SIZE_RSM);
    if (rp >= 0 && (rw != s->size_h[RT_SIZE_RSM] || rw != s->m.params.rsm_size)) {
        rs_error("%s/%s.exr: size %dx%d, want rsm.size=%d of %s/manifest.json", s->run, s->m.passes[rp].name,
                 rw, s->size_h[RT_SIZE_RSM], s->m.params.rsm_size, s->shaders);
        return RS_ERR;
    }
    return RS_OK;
}

/* Parse (run.json, manifest, scene), plan (which passes, which layers), read
 * (the EXRs) and validate (their sizes). */
static int load_state(const char *run, ref_state *s)
{
    s->run = run;
    if (read_run_json(run, s) != RS_OK)
        return RS_ERR;
    if (rt_manifest_load(s->shaders, &s->m) != RS_OK)
        return RS_ERR;
    s->have_m = 1;
    if (rs_scene_load(s->scene, &s->sc) != RS_OK)
        return RS_ERR;
    s->have_sc = 1;
    if (plan_passes(s) != RS_OK || load_layers(s) != RS_OK)
        return RS_ERR;
    return check_sizes(s);
}

/* The uniforms are recomputed from the scene file; if it (or the scene
 * loader) changed since the run, R, k and the camera may no longer match.
 * The G-buffer's lightpos is the light matrix applied to the position, so
 * recomputing it checks the light matrix (and so the scene) cheaply. */
static double lightpos_mismatch(const rs_ref_inputs *in, const rs_frame_ubo *f)
{
    if (!in->g_depth || !in->g_lightpos || !in->g_position)
        return 0;
    double worst = 0;
    long npix = (long)in->w * in->h, step = npix / 4096 + 1;
    for (long i = 0; i < npix; i += step) {
        if (in->g_depth[i] == 1.0f || in->g_lightpos[i * 4 + 3] < 0.5f)
            continue;
        float c[4];
        mat_point(f->light_view_proj, in->g_position + i * 4, c);
        float want[3] = {(c[0] / c[3]) * 0.5f + 0.5f, (c[1] / c[3]) * 0.5f + 0.5f, c[2] / c[3]};
        for (int k = 0; k < 3; k++)
            worst = fmax(worst, fabs((double)want[k] - in->g_lightpos[i * 4 + k]));
    }
    return worst;
}

/* Points the CPU passes' inputs at the run's layers and recomputes the
 * uniforms. */
static void ctx_init(const ref_state *s, ref_ctx *c)
{
    memset(c, 0, sizeof(*c));
    c->v = &s->m.params;
    c->b = &s->m.sets;
    c->in.w = s->size_w[RT_SIZE_SCREEN];
    c->in.h = s->size_h[RT_SIZE_SCREEN];
    c->in.rsm_size = s->size_w[RT_SIZE_RSM];
    for (int k = 0; k < N_SAMPLERS; k++) {
        const int p = s->bound[k][0], a = s->bound[k][1];
        if (p < 0)
            continue;
        *(const float **)((char *)&c->in + ref_samplers[k].field) = s->layer[p][a];
        if (ref_samplers[k].field == IN_FIELD(ssao)) {
            const rt_size_kind sk = s->m.passes[p].size;
            c->ao_w = s->size_w[sk];
            c->ao_h = s->size_h[sk];
            c->ao_div = rt_size_divisor(sk);
        }
        if (ref_samplers[k].field == IN_FIELD(e_ind)) {
            const rt_size_kind sk = s->m.passes[p].size;
            c->in.e_w = s->size_w[sk];
            c->in.e_h = s->size_h[sk];
            c->in.e_div = rt_size_divisor(sk);
        }
        if (ref_samplers[k].field == IN_FIELD(ao)) {
            const rt_size_kind sk = s->m.passes[p].size;
            c->in.ao_w = s->size_w[sk];
            c->in.ao_div = rt_size_divisor(sk);
        }
    }
    rs_ref_frame_fill(&s->sc, c->v, c->in.w, c->in.h, &c->f);
    if (c->in.r_packed) { /* the gather's reading of rsm.packed, once */
        const long n = (long)c->in.rsm_size * c->in.rsm_size;
        c->unpacked = rs_malloc(sizeof(float) * (size_t)n * 12);
        float *pos = c->unpacked, *nrm = pos + n * 4, *flux = nrm + n * 4;
        for (long t = 0; t < n; t++)
            rs_ref_rsm_unpack(c->in.r_packed, c->in.rsm_size, t, &c->f, pos + t * 4, nrm + t * 4,
                              flux + t * 4);
        c->in.r_position = pos;
        c->in.r_normal = nrm;
        c->in.r_flux = flux;
    }
}

/* The packed RSM unpacked against the rsm pass's own position, normal and
 * flux where the run has them (texels the rsm pass drew, a of flux = 1):
 * the largest position error over the largest |position| (relative), of a
 * normal component, and of a flux channel over the largest flux. */
static int unpack_check(const ref_state *s, const ref_ctx *c, double err[3])
{
    const float *ref[3];
    for (int k = 0; k < 3; k++) {
        if (!c->unpacked || s->unpack_src[k][0] < 0)
            return 0;
        ref[k] = s->layer[s->unpack_src[k][0]][s->unpack_src[k][1]];
    }
    const long n = (long)c->in.rsm_size * c->in.rsm_size;
    double pmax = 0, fmax_ = 0;
    err[0] = err[1] = err[2] = 0;
    for (long t = 0; t < n; t++) {
        if (ref[2][t * 4 + 3] != 1.0f)
            continue;
        for (int ch = 0; ch < 3; ch++) {
            const long i = t * 4 + ch;
            pmax = fmax(pmax, fabs(ref[0][i]));
            fmax_ = fmax(fmax_, fabs(ref[2][i]));
            err[0] = fmax(err[0], fabs((double)c->in.r_position[i] - ref[0][i]));
            err[1] = fmax(err[1], fabs((double)c->in.r_normal[i] - ref[1][i]));
            err[2] = fmax(err[2], fabs((double)c->in.r_flux[i] - ref[2][i]));
        }
    }
    err[0] /= pmax > 0 ? pmax : 1;
    err[2] /= fmax_ > 0 ? fmax_ : 1;
    return 1;
}

/* ------------------------------------------------------------ recompute */

/* One CPU pass: its pixels (memory-order indices into its own extent), the
 * CPU and GPU values there, and the per-pixel errors of the comparison. */
typedef struct ref_job {
    const ref_impl *impl;
    int pass, w, h, div, nc;
    long n;
    long *idx;
    float *cpu, *gpu;     /* n * nc */
    const float *gpu_mem; /* the run's output, w * h * nc, owned by the state */
    float *err;           /* per compared pixel */
    double secs;
} ref_job;

typedef struct ref_work {
    ref_job job[RT_MAX_PASSES * 2];
    int n_jobs;
    int full;
    long n; /* screen pixels compared */
    rs_diff_row rows[RT_MAX_PASSES * 2];
    rs_diff_result r;
    int unpacked;         /* the unpack check ran (attachments.rsm = packed) */
    double unpack_err[3]; /* its position (relative), normal, flux (relative) errors */
    int unpack_over;      /* one of them over UNPACK_TOL */
} ref_work;

/* The unpack check's limits: float rounding of the position (light z and
 * the texel matrix), a 12-bit octahedral normal against rgba16f, a 12-bit
 * albedo against the rgba16f flux */
static const double UNPACK_TOL[3] = {1e-5, 2e-3, 2e-3};

static void work_free(ref_work *w)
{
    for (int i = 0; i < w->n_jobs; i++) {
        free(w->job[i].idx);
        free(w->job[i].cpu);
        free(w->job[i].gpu);
        free(w->job[i].err);
    }
}

/* Every pixel of N (FULL) or SAMPLES drawn with SEED; the same draw for every
 * pass of the same extent. */
static long *pick_pixels(long npix, int full, long samples, uint64_t seed, long *n)
{
    *n = full ? npix : samples;
    long *idx = rs_malloc(sizeof(long) * (size_t)*n);
    uint64_t st = seed;
    for (long i = 0; i < *n; i++)
        idx[i] = full ? i : (long)(splitmix64(&st) % (uint64_t)npix);
    return idx;
}

static void job_init(const ref_state *s, const ref_args *a, int full, int p, int k, ref_job *j)
{
    const rt_pass_desc *pd = &s->m.passes[p];
    j->impl = &ref_impls[k];
    j->pass = p;
    j->nc = j->impl->channels;
    j->w = s->size_w[pd->size];
    j->h = s->size_h[pd->size];
    j->div = rt_size_divisor(pd->size);
    j->gpu_mem = s->layer[p][rt_manifest_attachment(pd, j->impl->att)];
    j->idx = pick_pixels((long)j->w * j->h, full, a->samples, a->seed, &j->n);
}

static void job_compute(const ref_ctx *c, ref_job *j)
{
    double t0 = rs_now();
    const int nc = j->nc;
    j->cpu = rs_calloc((size_t)j->n * nc, sizeof(float));
    j->gpu = rs_malloc(sizeof(float) * (size_t)j->n * nc);
    for (long i = 0; i < j->n; i++) {
        const int x = (int)(j->idx[i] % j->w), y = (int)(j->idx[i] / j->w);
        j->impl->pixel(c, j->div, x, y, j->cpu + i * nc);
        memcpy(j->gpu + i * nc, j->gpu_mem + j->idx[i] * nc, sizeof(float) * (size_t)nc);
    }
    j->secs = rs_now() - t0;
}

/* Saved (top-row-first) layer from a memory-order buffer. */
static void saved_layer(rs_layer *l, const char *name, const float *mem, int w, int h, int nc)
{
    rs_layer_init(l, name, w, h, nc, 0);
    flip_rows(l->data, mem, w, h, nc);
}

/* VALS (one per compared pixel) as a layer: the pass's image when FULL,
 * else one row of samples. */
static void job_layer(const ref_job *j, int full, const float *vals, rs_layer *l)
{
    if (full) {
        saved_layer(l, j->impl->att, vals, j->w, j->h, j->nc);
        return;
    }
    rs_layer_init(l, j->impl->att, (int)j->n, 1, j->nc, 0);
    memcpy(l->data, vals, sizeof(float) * (size_t)j->n * j->nc);
}

static void job_compare(ref_job *j, const rs_tol_table *tol, int full, rs_diff_row *row)
{
    memset(row, 0, sizeof(*row));
    snprintf(row->pass, sizeof(row->pass), "%s", j->impl->pass);
    snprintf(row->att, sizeof(row->att), "%s", j->impl->att);
    row->kind = rs_tol_kind_of(j->impl->att);
    row->tol = rs_tol_for(tol, j->impl->pass, j->impl->att);
    rs_layer lg, lc;
    job_layer(j, full, j->gpu, &lg);
    job_layer(j, full, j->cpu, &lc);
    j->err = rs_malloc(sizeof(float) * (size_t)lg.w * lg.h);
    rs_diff_layers(&lg, &lc, row->kind, row->tol, 0, &row->m, j->err);
    row->status = row->m.within ? RS_ROW_WITHIN : RS_ROW_OVER;
    if (!full) { /* sample index -> saved coordinates */
        long wi = j->idx[row->m.worst_x];
        row->m.worst_x = (int)(wi % j->w);
        row->m.worst_y = j->h - 1 - (int)(wi / j->w);
    }
    rs_layer_free(&lg);
    rs_layer_free(&lc);
}

/* Recomputes every CPU pass of the manifest, in its order, and compares. */
static void work_run(const ref_state *s, const ref_args *a, const rs_tol_table *tol, ref_work *w)
{
    const long npix = (long)s->size_w[RT_SIZE_SCREEN] * s->size_h[RT_SIZE_SCREEN];
    w->full = a->full || npix <= 256L * 256L;
    w->n = w->full ? npix : a->samples;
    ref_ctx c;
    ctx_init(s, &c);
    double lp_err = lightpos_mismatch(&c.in, &c.f);
    if (lp_err > 1e-3)
        rs_warn("%s: gbuffer lightpos differs by %.3g from the light matrix of %s: the scene or the "
                "scene loader changed since the run, the recomputed uniforms may not match",
                a->run, lp_err, s->scene);
    w->unpacked = unpack_check(s, &c, w->unpack_err);
    for (int k = 0; w->unpacked && k < 3; k++)
        w->unpack_over |= w->unpack_err[k] > UNPACK_TOL[k];
    for (int p = 0; p < s->m.n_passes; p++)
        for (int k = 0; k < N_IMPLS; k++) {
            if (!s->use[p][k])
                continue;
            ref_job *j = &w->job[w->n_jobs];
            job_init(s, a, w->full, p, k, j);
            job_compute(&c, j);
            job_compare(j, tol, w->full, &w->rows[w->n_jobs]);
            w->n_jobs++;
        }
    w->r = (rs_diff_result){.title = "rsmc ref",
                            .label_a = "GPU",
                            .label_b = "CPU",
                            .run_a = a->run,
                            .run_b = "CPU reference",
                            .n_rows = w->n_jobs,
                            .rows = w->rows};
    snprintf(w->r.info_a, sizeof(w->r.info_a), "%dx%d, rsm %d, %s", c.in.w, c.in.h, c.in.rsm_size,
             s->shaders);
    snprintf(w->r.info_b, sizeof(w->r.info_b), w->full ? "all %ld pixels" : "%ld sampled pixels, seed %llu",
             w->n, (unsigned long long)a->seed);
    rs_diff_summarize(&w->r);
    free(c.unpacked);
}

/* ------------------------------------------------------------ outputs */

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

/* The CPU image of a job: full, or the sampled pixels over zero. */
static void job_cpu_image(const ref_job *j, int full, rs_layer *ol)
{
    if (full) {
        saved_layer(ol, j->impl->att, j->cpu, j->w, j->h, j->nc);
        return;
    }
    float *mem = rs_calloc((size_t)j->w * j->h * j->nc, sizeof(float));
    for (long i = 0; i < j->n; i++)
        memcpy(mem + j->idx[i] * j->nc, j->cpu + i * j->nc, sizeof(float) * (size_t)j->nc);
    saved_layer(ol, j->impl->att, mem, j->w, j->h, j->nc);
    free(mem);
}

/* img/GPU.PASS.ATT.png, img/CPU.PASS.ATT.png and heat/PASS.ATT.png (full
 * mode) into DIR; the row learns the relative paths; OL gets the CPU layer
 * (the caller writes it into PASS.exr and frees it). */
static int write_job_files(const char *dir, const ref_job *j, int full, rs_diff_row *row, rs_layer *ol_out)
{
    const char *pass = j->impl->pass, *att = j->impl->att;
    rs_layer gl_full;
    rs_layer *ol = ol_out;
    job_cpu_image(j, full, ol);
    snprintf(row->img_a, sizeof(row->img_a), "img/GPU.%s.%s.png", pass, att);
    snprintf(row->img_b, sizeof(row->img_b), "img/CPU.%s.%s.png", pass, att);
    saved_layer(&gl_full, att, j->gpu_mem, j->w, j->h, j->nc);
    int rc = write_png_layer(dir, row->img_a, &gl_full);
    rs_layer_free(&gl_full);
    if (rc == RS_OK)
        rc = write_png_layer(dir, row->img_b, ol);
    char rel[128];
    if (rc == RS_OK && full) {
        uint8_t *px = rs_malloc((size_t)j->w * j->h * 3);
        rs_diff_heat_rgb(j->err, j->w, j->h, px);
        snprintf(rel, sizeof(rel), "heat/%s.%s.png", pass, att);
        snprintf(row->heat, sizeof(row->heat), "%s", rel);
        char *hp = rs_path_join(dir, rel);
        rc = rs_png_write(hp, j->w, j->h, 3, px);
        free(hp);
        free(px);
    }
    return rc;
}

/* Jobs I.. of one pass (consecutive in W): their files, and their CPU
 * layers together in PASS.exr, the run's layout. Returns the next job. */
static int write_pass_files(const char *dir, ref_work *w, int i, int *rc)
{
    rs_layer ls[RT_MAX_ATTACHMENTS];
    int n = 0;
    const char *pass = w->job[i].impl->pass;
    for (; i < w->n_jobs && !strcmp(w->job[i].impl->pass, pass) && n < RT_MAX_ATTACHMENTS; i++, n++)
        if (*rc == RS_OK)
            *rc = write_job_files(dir, &w->job[i], w->full, &w->rows[i], &ls[n]);
        else
            memset(&ls[n], 0, sizeof(ls[n]));
    if (*rc == RS_OK) {
        char rel[128];
        snprintf(rel, sizeof(rel), "%s.exr", pass);
        char *ep = rs_path_join(dir, rel);
        *rc = rs_exr_write(ep, ls, n);
        free(ep);
    }
    for (int k = 0; k < n; k++)
        rs_layer_free(&ls[k]);
    return i;
}

static int make_subdirs(const char *dir)
{
    static const char *const subs[] = {"img", "heat"};
    int rc = RS_OK;
    for (size_t i = 0; i < RS_COUNT(subs) && rc == RS_OK; i++) {
        char *d = rs_path_join(dir, subs[i]);
        rc = rs_mkdir_p(d);
        free(d);
    }
    return rc;
}

/* The manifest's passes without a CPU implementation, for ref.json. */
static cJSON *no_cpu_json(const ref_state *s)
{
    cJSON *arr = cJSON_CreateArray();
    for (int p = 0; p < s->m.n_passes; p++) {
        if (s->impl[p])
            continue;
        cJSON *o = cJSON_CreateObject();
        cJSON_AddStringToObject(o, "pass", s->m.passes[p].name);
        cJSON_AddStringToObject(o, "note", "no CPU implementation");
        cJSON_AddBoolToObject(o, "read_as_input", s->need[p] != 0);
        cJSON_AddItemToArray(arr, o);
    }
    return arr;
}

static int write_ref_json(const char *dir, const ref_state *s, const ref_args *a, const ref_work *w)
{
    cJSON *root = cJSON_CreateObject();
    cJSON_AddStringToObject(root, "run", a->run);
    cJSON_AddStringToObject(root, "shaders", s->shaders);
    cJSON_AddStringToObject(root, "scene", s->scene);
    cJSON_AddNumberToObject(root, "width", s->size_w[RT_SIZE_SCREEN]);
    cJSON_AddNumberToObject(root, "height", s->size_h[RT_SIZE_SCREEN]);
    cJSON_AddStringToObject(root, "pixels", w->full ? "full" : "sampled");
    cJSON_AddNumberToObject(root, "samples", (double)w->n);
    cJSON_AddNumberToObject(root, "seed", (double)a->seed);
    cJSON_AddNumberToObject(root, "within", w->r.n_within);
    cJSON_AddNumberToObject(root, "over", w->r.n_over);
    cJSON *arr = cJSON_AddArrayToObject(root, "rows");
    for (int i = 0; i < w->r.n_rows; i++)
        cJSON_AddItemToArray(arr, rs_diff_row_json(&w->rows[i], 0));
    cJSON_AddItemToObject(root, "no_cpu_implementation", no_cpu_json(s));
    char *jp = rs_path_join(dir, "ref.json");
    int rc = rs_write_json(jp, root);
    cJSON_Delete(root);
    free(jp);
    return rc;
}

/* -o DIR: everything into a staging folder that replaces DIR only when all
 * of it was written. */
static int write_outputs(const ref_state *s, const ref_args *a, ref_work *w)
{
    rs_stage stage = {0};
    if (rs_stage_begin(&stage, a->out) != RS_OK)
        return RS_ERR;
    int rc = make_subdirs(stage.tmp_dir);
    for (int i = 0; i < w->n_jobs && rc == RS_OK;)
        i = write_pass_files(stage.tmp_dir, w, i, &rc);
    if (rc == RS_OK)
        rc = write_ref_json(stage.tmp_dir, s, a, w);
    if (rc == RS_OK) {
        char *hp = rs_path_join(stage.tmp_dir, "report.html");
        rc = rs_report_write_html(hp, &w->r);
        free(hp);
    }
    if (rc == RS_OK)
        return rs_stage_commit(&stage);
    rs_stage_abort(&stage);
    return rc;
}

/* The table, the passes left to the GPU, and the summary line last. */
static void print_summary(const ref_state *s, const ref_work *w)
{
    rs_diff_print_table(stdout, &w->r);
    for (int p = 0; p < s->m.n_passes; p++)
        if (!s->impl[p])
            printf("%-9s %-9s no CPU implementation%s\n", s->m.passes[p].name, "-",
                   s->need[p] ? " (read as input)" : "");
    double secs = 0;
    for (int i = 0; i < w->n_jobs; i++)
        secs += w->job[i].secs;
    if (w->unpacked)
        printf(
            "ref: rsm.packed unpacked against rsm.position/normal/flux: position %.3g (relative, limit %g), "
            "normal %.3g (limit %g), flux %.3g (relative, limit %g): %s\n",
            w->unpack_err[0], UNPACK_TOL[0], w->unpack_err[1], UNPACK_TOL[1], w->unpack_err[2], UNPACK_TOL[2],
            w->unpack_over ? "FAIL" : "PASS");
    printf("ref: %s (%.2fs CPU)\n", w->full ? "all pixels" : "sampled pixels", secs);
    printf("ref:");
    for (int i = 0; i < w->n_jobs; i++) {
        /* a pass's second attachment is named PASS.ATT */
        const int again = i > 0 && !strcmp(w->rows[i - 1].pass, w->rows[i].pass);
        printf(" %s%s%s %s (max abs %.3g)", w->rows[i].pass, again ? "." : "", again ? w->rows[i].att : "",
               w->rows[i].status == RS_ROW_WITHIN ? "PASS" : "FAIL", w->rows[i].m.max_abs);
    }
    printf("\n");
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
    ref_work w;
    memset(&s, 0, sizeof(s));
    memset(&w, 0, sizeof(w));
    int rc = RS_EXIT_BAD_INPUT;
    if (load_state(a.run, &s) != RS_OK)
        goto done;
    work_run(&s, &a, &tol, &w);
    if (a.out && write_outputs(&s, &a, &w) != RS_OK)
        goto done;
    print_summary(&s, &w);
    rc = w.r.n_over || w.unpack_over ? 1 : 0;
done:
    work_free(&w);
    state_free(&s);
    return rc;
}
