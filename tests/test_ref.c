/* test_ref.c — the CPU reference (src/ref.h) on synthetic G-buffers and RSMs. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "bake.h"
#include "mathx.h"
#include "ref.h"
#include "variant.h"

#define W 64
#define H 64
#define RSM 32

typedef struct synth {
    float pos[W * H * 4], nrm[W * H * 4], alb[W * H * 4], lp[W * H * 4], em[W * H * 4], depth[W * H];
    float ao[W * H];
    float r_pos[RSM * RSM * 4], r_nrm[RSM * RSM * 4], r_flux[RSM * RSM * 4], r_depth[RSM * RSM];
    rs_ref_inputs in;
    rs_frame_ubo f;
    rs_variant v;
    rs_bake b;
    float kernel[3 * 32], noise[2 * 16];
    float pts[2 * 16], wts[16];
} synth;

/* Camera at the origin looking down -z, fov 60, square. Hand-made baked sets:
 * a 32-sample hemisphere kernel, a 4 x 4 noise table, 16 disk points. */
static synth *synth_create(void)
{
    synth *s = calloc(1, sizeof(*s));
    assert_non_null(s);
    rs_variant_defaults(&s->v);
    s->v.rsm_size = RSM;
    float eye[3] = {0, 0, 0}, target[3] = {0, 0, -1}, up[3] = {0, 1, 0};
    rs_mat4_look_at(eye, target, up, s->f.view);
    rs_mat4_perspective(60.0f, 1.0f, 0.1f, 100.0f, s->f.proj);
    rs_mat4_mul(s->f.proj, s->f.view, s->f.view_proj);
    s->f.eye[3] = 1;
    s->f.rsm_params[0] = 0.2f;  /* R */
    s->f.rsm_params[1] = 0.02f; /* k */
    s->f.rsm_params[2] = 1.0f / RSM;
    s->f.rsm_params[3] = 1.0f;
    s->f.screen[0] = W;
    s->f.screen[1] = H;
    s->f.screen[2] = RSM;
    uint32_t st = 12345;
    for (int i = 0; i < 32; i++) {
        float k[3];
        do {
            for (int c = 0; c < 3; c++) {
                st = st * 1664525u + 1013904223u;
                k[c] = (float)(st >> 8) / 16777216.0f;
            }
            k[0] = 2 * k[0] - 1;
            k[1] = 2 * k[1] - 1;
        } while (k[0] * k[0] + k[1] * k[1] + k[2] * k[2] > 1 || k[2] < 0.05f);
        float sc = 0.1f + 0.9f * (float)(i * i) / (32.0f * 32.0f);
        for (int c = 0; c < 3; c++)
            s->kernel[3 * i + c] = k[c] * sc;
    }
    for (int i = 0; i < 16; i++) {
        float a = 0.3f + 2.0f * (float)M_PI * (float)i / 16.0f;
        s->noise[2 * i] = cosf(a);
        s->noise[2 * i + 1] = sinf(a);
        /* spiral disk points */
        float r = sqrtf(((float)i + 0.5f) / 16.0f);
        s->pts[2 * i] = r * cosf(2.4f * (float)i);
        s->pts[2 * i + 1] = r * sinf(2.4f * (float)i);
    }
    s->b.kernel_n = 32;
    s->b.kernel = s->kernel;
    s->b.noise_m = 4;
    s->b.noise = s->noise;
    s->v.ssao_kernel = 32;
    s->v.ssao_noise = 4;
    rs_pointset *sets[3] = {&s->b.rsm, &s->b.pcss, &s->b.blocker};
    for (int i = 0; i < 3; i++) {
        sets[i]->n = 16;
        sets[i]->xy = s->pts;
        sets[i]->w = s->wts;
    }
    /* uniform weights from the generator's own function (it allocates w) */
    s->b.rsm.w = NULL;
    rs_pointset_weights(&s->b.rsm, RS_WEIGHT_UNIFORM);
    memcpy(s->wts, s->b.rsm.w, sizeof(s->wts));
    free(s->b.rsm.w);
    s->b.rsm.w = s->wts;
    for (int i = 0; i < W * H; i++)
        s->depth[i] = 1.0f;
    for (int i = 0; i < RSM * RSM; i++)
        s->r_depth[i] = 1.0f;
    s->in = (rs_ref_inputs){.w = W,
                            .h = H,
                            .g_position = s->pos,
                            .g_normal = s->nrm,
                            .g_albedo = s->alb,
                            .g_lightpos = s->lp,
                            .g_emissive = s->em,
                            .g_depth = s->depth,
                            .rsm_size = RSM,
                            .r_position = s->r_pos,
                            .r_normal = s->r_nrm,
                            .r_flux = s->r_flux,
                            .r_depth = s->r_depth,
                            .ssao = s->ao,
                            .ao = s->ao};
    return s;
}

/* View ray of pixel (x, y), memory order (row 0 = bottom). */
static void pixel_ray(int x, int y, float d[3])
{
    float t = tanf(30.0f * (float)M_PI / 180.0f);
    d[0] = (((float)x + 0.5f) / W * 2 - 1) * t;
    d[1] = (((float)y + 0.5f) / H * 2 - 1) * t;
    d[2] = -1;
}

static void set_pixel(synth *s, int i, const float p[3], const float n[3])
{
    memcpy(s->pos + i * 4, p, 3 * sizeof(float));
    s->pos[i * 4 + 3] = 1;
    memcpy(s->nrm + i * 4, n, 3 * sizeof(float));
    float c[4];
    rs_mat4_mul_vec4(s->f.view_proj, (float[4]){p[0], p[1], p[2], 1}, c);
    s->depth[i] = c[2] / c[3];
}

/* A wall z = -5 facing the camera, everywhere. */
static void make_wall(synth *s)
{
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            float d[3];
            pixel_ray(x, y, d);
            float p[3] = {d[0] * 5, d[1] * 5, -5}, n[3] = {0, 0, 1};
            set_pixel(s, y * W + x, p, n);
        }
}

/* The wall z = -5 plus a floor y = -1 in front of it (a concave corner). */
static void make_corner(synth *s)
{
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            float d[3];
            pixel_ray(x, y, d);
            float tw = 5.0f, tf = d[1] < 0 ? -1.0f / d[1] : 1e30f;
            if (tf < tw) {
                float p[3] = {d[0] * tf, -1, -tf}, n[3] = {0, 1, 0};
                set_pixel(s, y * W + x, p, n);
            } else {
                float p[3] = {d[0] * tw, d[1] * tw, -5}, n[3] = {0, 0, 1};
                set_pixel(s, y * W + x, p, n);
            }
        }
}

static void flat_plane_no_occlusion(void **state)
{
    (void)state;
    synth *s = synth_create();
    make_wall(s);
    for (int y = 4; y < H - 4; y += 7)
        for (int x = 4; x < W - 4; x += 5)
            assert_float_equal(rs_ref_ssao_pixel(&s->in, &s->f, &s->v, &s->b, x, y), 1.0f, 0);
    /* background and ssao off write 1 */
    s->depth[0] = 1.0f;
    assert_float_equal(rs_ref_ssao_pixel(&s->in, &s->f, &s->v, &s->b, 0, 0), 1.0f, 0);
    free(s);
}

static void corner_is_occluded(void **state)
{
    (void)state;
    synth *s = synth_create();
    make_corner(s);
    /* find the floor pixel in the middle column nearest to the corner */
    int best = -1;
    for (int y = 0; y < H; y++) {
        int i = y * W + W / 2;
        if (s->nrm[i * 4 + 1] > 0.5f)
            best = y; /* floor rows are the lower ones */
    }
    assert_true(best > 0);
    float ao_corner = rs_ref_ssao_pixel(&s->in, &s->f, &s->v, &s->b, W / 2, best);
    float ao_far = rs_ref_ssao_pixel(&s->in, &s->f, &s->v, &s->b, W / 2, 0);
    float ao_wall = rs_ref_ssao_pixel(&s->in, &s->f, &s->v, &s->b, W / 2, H - 2);
    assert_true(ao_corner < 0.9f);
    assert_true(ao_corner < ao_far);
    assert_float_equal(ao_wall, 1.0f, 0);
    s->v.ssao_enabled = 0;
    assert_float_equal(rs_ref_ssao_pixel(&s->in, &s->f, &s->v, &s->b, W / 2, best), 1.0f, 0);
    free(s);
}

static void blur_constant_and_offsets(void **state)
{
    (void)state;
    int lo, hi;
    rs_ref_blur_offsets(4, &lo, &hi);
    assert_int_equal(lo, -2);
    assert_int_equal(hi, 1);
    rs_ref_blur_offsets(5, &lo, &hi);
    assert_int_equal(lo, -2);
    assert_int_equal(hi, 2);
    rs_ref_blur_offsets(1, &lo, &hi);
    assert_int_equal(lo, 0);
    assert_int_equal(hi, 0);
    static float ao[32 * 32], depth[32 * 32];
    for (int i = 0; i < 32 * 32; i++)
        ao[i] = 0.625f;
    for (int y = 0; y < 32; y += 3)
        for (int x = 0; x < 32; x += 3)
            assert_float_equal(rs_ref_blur_pixel(ao, depth, 32, 32, 4, x, y), 0.625f, 1e-7);
    /* a spike at (10, 20) reaches outputs x, y in 10-1 .. 10+2 (taps -2..1) */
    memset(ao, 0, sizeof(ao));
    ao[20 * 32 + 10] = 1.0f;
    for (int y = 15; y < 26; y++)
        for (int x = 5; x < 16; x++) {
            float want = (x >= 9 && x <= 12 && y >= 19 && y <= 22) ? 1.0f / 16 : 0.0f;
            assert_float_equal(rs_ref_blur_pixel(ao, depth, 32, 32, 4, x, y), want, 1e-7);
        }
    /* clamped at the border: (0, 0) sees the corner texel 3 x 3 times with taps -2..1 */
    memset(ao, 0, sizeof(ao));
    ao[0] = 1.0f;
    assert_float_equal(rs_ref_blur_pixel(ao, depth, 32, 32, 4, 0, 0), 9.0f / 16, 1e-7);
    /* background pixel writes 1 */
    depth[5] = 1.0f;
    assert_float_equal(rs_ref_blur_pixel(ao, depth, 32, 32, 4, 5, 0), 1.0f, 0);
}

/* A plane z = -5 lit head-on-ish, white, shininess 16, ks 0.5, ao 0.5. */
static void lit_white_plane(void **state)
{
    (void)state;
    synth *s = synth_create();
    make_wall(s);
    float d[3] = {0.3f, -0.2f, -1.0f};
    rs_vec3_normalize(d);
    memcpy(s->f.light_dir, d, sizeof(d));
    s->f.light_color[0] = 2;
    s->f.light_color[1] = 3;
    s->f.light_color[2] = 4;
    s->v.rsm_enabled = 0;
    s->v.lighting_ambient = 0.3f;
    s->f.rsm_params[3] = 0.5f; /* scene ambient scale */
    for (int i = 0; i < W * H; i++) {
        float *a = s->alb + i * 4, *l = s->lp + i * 4, *e = s->em + i * 4;
        a[0] = a[1] = a[2] = 1;
        a[3] = 16;
        e[3] = 0.5f;
        l[0] = 0.5f;
        l[1] = 0.5f;
        l[2] = 0.5f;
        l[3] = 1;
        s->ao[i] = 0.5f;
    }
    int x = 20, y = 40, i = y * W + x;
    float out[4];
    rs_ref_lighting_pixel(&s->in, &s->f, &s->v, &s->b, x, y, out);
    float L[3] = {-d[0], -d[1], -d[2]}, n[3] = {0, 0, 1};
    float V[3] = {-s->pos[i * 4], -s->pos[i * 4 + 1], -s->pos[i * 4 + 2]};
    rs_vec3_normalize(V);
    float Hv[3] = {L[0] + V[0], L[1] + V[1], L[2] + V[2]};
    rs_vec3_normalize(Hv);
    float cosl = rs_vec3_dot(n, L), spec = powf(rs_vec3_dot(n, Hv), 16);
    for (int c = 0; c < 3; c++) {
        float want = 0.3f * 0.5f * 0.5f + s->f.light_color[c] * cosl + 0.5f * s->f.light_color[c] * spec;
        assert_float_equal(out[c], want, 1e-5);
    }
    assert_float_equal(out[3], 1.0f, 0);
    /* emissive adds */
    s->em[i * 4 + 1] = 0.25f;
    float out2[4];
    rs_ref_lighting_pixel(&s->in, &s->f, &s->v, &s->b, x, y, out2);
    assert_float_equal(out2[1] - out[1], 0.25f, 1e-6);
    /* background gets the background colour */
    s->f.background[0] = 0.1f;
    s->depth[0] = 1.0f;
    rs_ref_lighting_pixel(&s->in, &s->f, &s->v, &s->b, 0, 0, out);
    assert_float_equal(out[0], 0.1f, 0);
    assert_float_equal(out[3], 1.0f, 0);
    free(s);
}

static void pcss_lit_and_blocked(void **state)
{
    (void)state;
    synth *s = synth_create();
    float n[3] = {0, 0, 1};
    s->f.light_dir[2] = -1; /* L = n: bias = bias_min */
    float lp[4] = {0.5f, 0.5f, 0.6f, 1};
    /* nothing in the RSM (depth 1 everywhere): lit in every mode */
    rs_pcss_mode modes[4] = {RS_PCSS_PCSS, RS_PCSS_PCF, RS_PCSS_HARD, RS_PCSS_OFF};
    for (int m = 0; m < 4; m++) {
        s->v.pcss_mode = modes[m];
        assert_float_equal(rs_ref_shadow(&s->in, &s->f, &s->v, &s->b, lp, n), 1.0f, 0);
    }
    /* a blocker at depth 0.2 over the whole RSM */
    for (int i = 0; i < RSM * RSM; i++)
        s->r_depth[i] = 0.2f;
    s->v.pcss_mode = RS_PCSS_HARD;
    assert_float_equal(rs_ref_shadow(&s->in, &s->f, &s->v, &s->b, lp, n), 0.0f, 0);
    s->v.pcss_mode = RS_PCSS_PCSS;
    assert_float_equal(rs_ref_shadow(&s->in, &s->f, &s->v, &s->b, lp, n), 0.0f, 0);
    s->v.pcss_mode = RS_PCSS_OFF;
    assert_float_equal(rs_ref_shadow(&s->in, &s->f, &s->v, &s->b, lp, n), 1.0f, 0);
    /* the receiver itself at 0.6 in the RSM is not its own blocker (bias) */
    for (int i = 0; i < RSM * RSM; i++)
        s->r_depth[i] = 0.6f;
    s->v.pcss_mode = RS_PCSS_PCSS;
    assert_float_equal(rs_ref_shadow(&s->in, &s->f, &s->v, &s->b, lp, n), 1.0f, 0);
    /* half the RSM (u < 0.5) blocked: hard depends on the side, pcss is penumbral */
    for (int y = 0; y < RSM; y++)
        for (int x = 0; x < RSM; x++)
            s->r_depth[y * RSM + x] = x < RSM / 2 ? 0.2f : 1.0f;
    s->v.pcss_mode = RS_PCSS_HARD;
    float left[4] = {0.25f, 0.5f, 0.6f, 1}, right[4] = {0.75f, 0.5f, 0.6f, 1};
    assert_float_equal(rs_ref_shadow(&s->in, &s->f, &s->v, &s->b, left, n), 0.0f, 0);
    assert_float_equal(rs_ref_shadow(&s->in, &s->f, &s->v, &s->b, right, n), 1.0f, 0);
    s->v.pcss_mode = RS_PCSS_PCSS;
    s->f.rsm_params[1] = 0.5f; /* wide light: penumbra across the edge */
    float S = rs_ref_shadow(&s->in, &s->f, &s->v, &s->b, lp, n);
    assert_true(S > 0.0f && S < 1.0f);
    /* outside the RSM counts as lit */
    float out_lp[4] = {1.5f, 0.5f, 0.6f, 1};
    s->v.pcss_mode = RS_PCSS_HARD;
    assert_float_equal(rs_ref_shadow(&s->in, &s->f, &s->v, &s->b, out_lp, n), 1.0f, 0);
    free(s);
}

static void rsm_gather(void **state)
{
    (void)state;
    synth *s = synth_create();
    /* uniform weights sum to 1 */
    float sum = 0;
    for (int i = 0; i < s->b.rsm.n; i++)
        sum += s->b.rsm.w[i];
    assert_float_equal(sum, 1.0f, 1e-6);
    /* every RSM texel: a sender at (0,0,1) facing -z with flux (1,2,3); the
     * receiver at the origin facing +z, 1 unit away: E = R^2 * sum w * Phi */
    for (int i = 0; i < RSM * RSM; i++) {
        float *p = s->r_pos + i * 4, *nn = s->r_nrm + i * 4, *fl = s->r_flux + i * 4;
        p[2] = 1;
        nn[2] = -1;
        fl[0] = 1;
        fl[1] = 2;
        fl[2] = 3;
    }
    s->v.rsm_enabled = 1;
    s->v.rsm_radius = 0.09f;
    s->v.rsm_min_distance = 0.1f;
    float x[3] = {0, 0, 0}, n[3] = {0, 0, 1}, uv[2] = {0.5f, 0.5f}, e[3];
    rs_ref_indirect(&s->in, &s->f, &s->v, &s->b, x, n, uv, e);
    float R2 = s->f.rsm_params[0] * s->f.rsm_params[0];
    assert_float_equal(e[0], R2 * 1, 1e-6);
    assert_float_equal(e[1], R2 * 2, 1e-6);
    assert_float_equal(e[2], R2 * 3, 1e-6);
    /* receiver facing away gets nothing */
    float nb[3] = {0, 0, -1};
    rs_ref_indirect(&s->in, &s->f, &s->v, &s->b, x, nb, uv, e);
    assert_float_equal(e[0] + e[1] + e[2], 0.0f, 0);
    /* samples leaving [0,1]^2 contribute nothing but keep their weight */
    float uv_edge[2] = {1.0f, 0.5f};
    rs_ref_indirect(&s->in, &s->f, &s->v, &s->b, x, n, uv_edge, e);
    assert_true(e[0] > 0 && e[0] < R2 * 0.9f);
    /* rsm.enabled = false: zero */
    s->v.rsm_enabled = 0;
    rs_ref_indirect(&s->in, &s->f, &s->v, &s->b, x, n, uv, e);
    assert_float_equal(e[0] + e[1] + e[2], 0.0f, 0);
    free(s);
}

static void frame_uniforms(void **state)
{
    (void)state;
    rs_scene sc;
    memset(&sc, 0, sizeof(sc));
    float eye[3] = {0, 1, 3.4f}, tgt[3] = {0, 1, 0}, up[3] = {0, 1, 0};
    memcpy(sc.eye, eye, sizeof(eye));
    memcpy(sc.target, tgt, sizeof(tgt));
    memcpy(sc.up, up, sizeof(up));
    sc.fov = 40;
    sc.znear = 0.1f;
    sc.zfar = 20;
    sc.light_dir[2] = -1;
    sc.radius = 2;
    sc.light_width = 4;
    sc.light_depth = 6;
    sc.ambient = 0.5f;
    rs_variant v;
    rs_variant_defaults(&v);
    rs_frame_ubo f;
    rs_ref_frame_fill(&sc, &v, 160, 80, &f);
    assert_float_equal(f.rsm_params[0], 0.09f * 4, 1e-7);
    assert_float_equal(f.rsm_params[1], 1.5 * tan(1.0 * M_PI / 180), 1e-7);
    assert_float_equal(f.rsm_params[2], 1.0f / 1024, 0);
    assert_float_equal(f.rsm_params[3], 0.5f, 0);
    assert_int_equal(f.screen[0], 160);
    assert_int_equal(f.screen[1], 80);
    assert_int_equal(f.screen[2], 1024);
    /* aspect 2: x scale of the projection is half the y scale */
    assert_float_equal(f.proj[0] * 2, f.proj[5], 1e-6);
    /* the target lands at the screen centre */
    float c[4];
    rs_mat4_mul_vec4(f.view_proj, (float[4]){0, 1, 0, 1}, c);
    assert_float_equal(c[0] / c[3], 0, 1e-6);
    assert_float_equal(c[1] / c[3], 0, 1e-6);
}

/* attachments.rsm = packed: rsm.frag's packing (rs_ref_rsm_pack) and the
 * gather's unpacking (rs_ref_rsm_unpack) round-trip; the position comes
 * back at the texel's centre (the light matrix maps it to that texel, at
 * the stored depth). */
static void rsm_pack_roundtrip(void **state)
{
    (void)state;
    rs_scene sc;
    memset(&sc, 0, sizeof(sc));
    float eye[3] = {0, 1, 3.4f}, tgt[3] = {0, 1, 0}, up[3] = {0, 1, 0}, d[3] = {0.3f, -1.0f, 0.2f};
    memcpy(sc.eye, eye, sizeof(eye));
    memcpy(sc.target, tgt, sizeof(tgt));
    memcpy(sc.up, up, sizeof(up));
    rs_vec3_normalize(d);
    memcpy(sc.light_dir, d, sizeof(d));
    sc.light_center[1] = 1.0f;
    sc.light_color[0] = 2.0f;
    sc.light_color[1] = 3.0f;
    sc.light_color[2] = 4.0f;
    sc.fov = 40;
    sc.znear = 0.1f;
    sc.zfar = 20;
    sc.radius = 2;
    sc.light_width = 4;
    sc.light_depth = 6;
    rs_variant v;
    rs_variant_defaults(&v);
    v.rsm_size = 96;
    rs_frame_ubo f;
    rs_ref_frame_fill(&sc, &v, 64, 64, &f);
    const int n = v.rsm_size;
    float *pk = calloc((size_t)n * n * 4, sizeof(float));
    assert_non_null(pk);
    uint32_t st = 12345;
    double worst_n = 0, worst_a = 0;
    for (long t = 0; t < (long)n * n; t++) {
        float nn[3], alb[3];
        for (int k = 0; k < 3; k++) {
            st = st * 1664525u + 1013904223u;
            nn[k] = (float)(st >> 8) / 16777216.0f * 2.0f - 1.0f;
            st = st * 1664525u + 1013904223u;
            alb[k] = (float)(st >> 8) / 16777216.0f;
        }
        if (t % 7 == 0)
            nn[0] = nn[1] = 0.0f; /* the poles */
        rs_vec3_normalize(nn);
        pk[t * 4] = 0.05f + 0.9f * (float)(t % 11) / 10.0f;
        rs_ref_rsm_pack(nn, alb, pk + t * 4 + 1);
        float pos[4], nrm[4], flux[4];
        rs_ref_rsm_unpack(pk, n, t, &f, pos, nrm, flux);
        for (int k = 0; k < 3; k++) {
            worst_n = fmax(worst_n, fabs(nrm[k] - nn[k]));
            worst_a = fmax(worst_a, fabs(flux[k] / sc.light_color[k] - alb[k]));
        }
        assert_float_equal(pos[3], 1.0f, 0);
        assert_float_equal(flux[3], 1.0f, 0);
        float c[4];
        rs_mat4_mul_vec4(f.light_view_proj, pos, c);
        const float u = (c[0] / c[3] * 0.5f + 0.5f) * (float)n, w = (c[1] / c[3] * 0.5f + 0.5f) * (float)n;
        assert_float_equal(u, (float)(t % n) + 0.5f, 1e-3);
        assert_float_equal(w, (float)(t / n) + 0.5f, 1e-3);
        assert_float_equal(c[2] / c[3], pk[t * 4], 1e-6);
    }
    free(pk);
    assert_true(worst_n < 1.5e-3);             /* 12-bit octahedral: ~7e-4 measured */
    assert_true(worst_a <= 0.5 / 4095 + 1e-6); /* 12-bit albedo: half a step */
}

/* `rsmc ref` recomputes the screen-space passes and leaves the others (the
 * scene passes, a post pass such as tonemap) to the GPU as "no CPU
 * implementation" instead of failing on them. */
static void cpu_pass_table(void **state)
{
    (void)state;
    assert_string_equal(rs_ref_cpu_attachment("ssao"), "ao");
    assert_string_equal(rs_ref_cpu_attachment("blur"), "ao");
    assert_string_equal(rs_ref_cpu_attachment("lighting"), "color");
    assert_null(rs_ref_cpu_attachment("rsm"));
    assert_null(rs_ref_cpu_attachment("gbuffer"));
    assert_null(rs_ref_cpu_attachment("tonemap"));
    assert_null(rs_ref_cpu_attachment(""));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(flat_plane_no_occlusion),
        cmocka_unit_test(corner_is_occluded),
        cmocka_unit_test(blur_constant_and_offsets),
        cmocka_unit_test(lit_white_plane),
        cmocka_unit_test(pcss_lit_and_blocked),
        cmocka_unit_test(rsm_gather),
        cmocka_unit_test(frame_uniforms),
        cmocka_unit_test(rsm_pack_roundtrip),
        cmocka_unit_test(cpu_pass_table),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
