/* ref.h — the CPU reference of the screen-space passes (SPEC §3 and
 * docs/DESIGN.md): ssao, blur and lighting, one pixel at a time, in plain C
 * float maths. Used by `rsmc ref` (src/ref.c) and tested on synthetic inputs
 * (tests/test_ref.c).
 *
 * All buffers are in MEMORY order (row 0 = NDC y = -1, the bottom of the
 * view) and interleaved: 4 floats per texel for the RGBA attachments, 1 for
 * depth and ao. Nothing here allocates or owns anything. */
#ifndef RSMC_REF_H
#define RSMC_REF_H

#include "bake.h"
#include "frame.h"
#include "scene.h"
#include "variant.h"

typedef struct rs_ref_inputs {
    int w, h; /* screen size */
    /* G-buffer (screen-sized) */
    const float *g_position; /* rgba: world xyz, a = 1 where drawn */
    const float *g_normal;   /* rgba: world normal */
    const float *g_albedo;   /* rgba: albedo rgb, a = shininess */
    const float *g_lightpos; /* rgba: u, v, z, inside */
    const float *g_emissive; /* rgba: Ke rgb, a = ks; NULL = none */
    const float *g_depth;    /* 1 float; 1.0 = background */
    /* RSM (rsm_size x rsm_size) */
    int rsm_size;
    const float *r_position, *r_normal, *r_flux, *r_depth;
    /* attachments.rsm = packed: rsm.packed (light z, octahedral normal
     * 2 x 12 bits, albedo 3 x 12 bits; templates/rsm.frag), which
     * rs_ref_rsm_unpack turns into r_position/r_normal/r_flux; else NULL */
    const float *r_packed;
    /* ao inputs */
    const float *ssao; /* the ssao pass output (input of blur) */
    const float *ao;   /* the blur pass output (input of lighting) */
    /* ao is ao_w wide, the screen / ao_div (blur runs at ssao's extent,
     * docs/PERF.md s.16); ao_div 0 = 1, the screen */
    int ao_w, ao_div;
    /* the coarse E_ind of the indirect pass (rgba, a = 1 where gathered),
     * e_w x e_h = the screen / e_div; NULL (a manifest without the pass):
     * lighting gathers at every pixel */
    const float *e_ind;
    int e_w, e_h, e_div;
} rs_ref_inputs;

/* The Frame uniforms exactly as the runtime computes them for scene S at
 * W x H with variant V: view = look_at(eye, target, up), proj =
 * perspective(fov, W/H, near, far), view_proj = proj * view, light matrix
 * rs_scene_light_matrix, rsm_params = (rsm.radius * light_width,
 * (light_depth / light_width) * tan(light_angle / 2), 1 / rsm.size,
 * scene ambient), screen = (W, H, rsm.size, 0). */
void rs_ref_frame_fill(const rs_scene *s, const rs_variant *v, int w, int h, rs_frame_ubo *out);

/* SSAO ao of pixel (x, y) (SPEC §3 ssao): 1 for background pixels and when
 * ssao.enabled is false. */
float rs_ref_ssao_pixel(const rs_ref_inputs *in, const rs_frame_ubo *f, const rs_variant *v, const rs_bake *b,
                        int x, int y);

/* Box blur tap offsets for size B: lo = -floor(B/2), hi = ceil(B/2) - 1. */
void rs_ref_blur_offsets(int size, int *lo, int *hi);
/* Blurred ao of pixel (x, y) of AO (w x h), B x B taps, coordinates clamped;
 * 1 where DEPTH (may be NULL) says background. */
float rs_ref_blur_pixel(const float *ao, const float *depth, int w, int h, int size, int x, int y);

/* PCSS shadow factor S (1 = lit) for a receiver with light-space position LP
 * (u, v, z, inside) and unit normal N, per pcss.mode. */
float rs_ref_shadow(const rs_ref_inputs *in, const rs_frame_ubo *f, const rs_variant *v, const rs_bake *b,
                    const float lp[4], const float n[3]);
/* The gather's view of RSM texel T of PACKED (rsm_size square, 4 floats a
 * texel), as templates/rsm_gather.glsl rsm_unpack decodes it: world position
 * rsm_texel_to_world * (tx, ty, z, 1), unit normal, flux E_L * albedo; rgba
 * each, a = 1 / 0 / 1 as rsm.frag writes position, normal and flux. */
void rs_ref_rsm_unpack(const float *packed, int rsm_size, long t, const rs_frame_ubo *f, float pos[4],
                       float nrm[4], float flux[4]);
/* rsm.frag's packing of normal N (unit) and ALBEDO into the y, z, w of a
 * packed texel (x, the light depth, is the caller's). */
void rs_ref_rsm_pack(const float n[3], const float albedo[3], float out[3]);

/* RSM one-bounce irradiance E_ind (before rsm.intensity and albedo) at world
 * position X with unit normal N, light uv UV. Zero when rsm.enabled is false. */
void rs_ref_indirect(const rs_ref_inputs *in, const rs_frame_ubo *f, const rs_variant *v, const rs_bake *b,
                     const float x[3], const float n[3], const float uv[2], float out[3]);
/* Coarse E_ind of pixel (x, y) of the indirect pass at 1/DIV of the screen
 * (templates/indirect.frag): rgb E_ind, a = 1 where gathered; all 0 at DIV 1
 * (lighting gathers itself there). */
void rs_ref_coarse_indirect(const rs_ref_inputs *in, const rs_frame_ubo *f, const rs_variant *v,
                            const rs_bake *b, int x, int y, int div, float out[4]);
/* E_ind the lighting pass uses at screen pixel (x, y) with position X, unit
 * normal N, light uv UV: the full-resolution gather when there is no coarse
 * E_ind or e_div is 1, else interpolated from it, or gathered again (then
 * *REGATHERED = 1) where too few coarse samples are similar (lighting.frag,
 * rsm_upsample). */
void rs_ref_lighting_indirect(const rs_ref_inputs *in, const rs_frame_ubo *f, const rs_variant *v,
                              const rs_bake *b, int x, int y, const float X[3], const float n[3],
                              const float uv[2], float out[3], float *regathered);
/* Final colour of pixel (x, y) (SPEC §3 lighting, DESIGN ambient term), a = 1. */
void rs_ref_lighting_pixel(const rs_ref_inputs *in, const rs_frame_ubo *f, const rs_variant *v,
                           const rs_bake *b, int x, int y, float out[4]);

/* The attachment `rsmc ref` recomputes and compares for manifest pass PASS,
 * or NULL when that pass has no CPU implementation (the scene passes, or a
 * pass added to the templates since). */
const char *rs_ref_cpu_attachment(const char *pass);

/* A path that RUN/run.json names (shaders, scene): as written (relative to
 * where the run was started); when that does not exist, relative to the
 * run folder's parent. Malloc'd. */
char *rs_ref_run_path(const char *run, const char *p);

#endif
