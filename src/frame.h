/* frame.h — the uniform data every pass sees, shared by the generator
 * (templates mirror these blocks exactly, std140) and the runtime (fills them).
 *
 * Binding model (both backends; Vulkan: descriptor set 0):
 *   binding 0  uniform block Frame (std140)     all passes, vertex+fragment
 *   binding 1  uniform block Material (std140)  scene passes (rsm, gbuffer), per draw
 *   binding 2  sampler2D albedo_tex             scene passes: linear-mipmap-linear, repeat
 *   binding 3  readonly buffer Params (std430)  dynamic mode only (see manifest "params_blob")
 *   binding 4+ sampler2D inputs from earlier passes (manifest "inputs"), nearest, clamp-to-edge
 * Vertex layout (scene passes): location 0 vec3 position, 1 vec3 normal, 2 vec2 uv;
 * interleaved rs_vertex (32 bytes), uint32 indices. Fullscreen passes draw
 * 3 vertices with no vertex buffer (gl_VertexIndex / gl_VertexID).
 */
#ifndef RSMC_FRAME_H
#define RSMC_FRAME_H

#include <stdint.h>

#define RS_BINDING_FRAME 0
#define RS_BINDING_MATERIAL 1
#define RS_BINDING_ALBEDO 2
#define RS_BINDING_PARAMS 3
#define RS_BINDING_FIRST_INPUT 4

/* layout(std140, binding = 0) uniform Frame { ... };  352 bytes.
 * Matrices are column-major float[16] (OpenGL convention, m[col*4+row]).
 * Clip depth is [0,1] on both backends. */
typedef struct rs_frame_ubo {
    float view[16];            /*   0 camera view (world -> view, looks down -z) */
    float proj[16];            /*  64 camera projection, depth [0,1] */
    float view_proj[16];       /* 128 proj * view */
    float light_view_proj[16]; /* 192 light ortho projection * light view, depth [0,1] linear */
    float eye[4];              /* 256 camera position, w = 1 */
    float light_dir[4];        /* 272 d: the way light travels (unit), w = 0 */
    float light_color[4];      /* 288 E_L rgb, w = 0 */
    float background[4];       /* 304 background rgb, w = 1 */
    float rsm_params[4];       /* 320 x = R (RSM disk radius in world units = rsm.radius * W),
                                       y = PCSS k = (D/W) tan(light_angle/2),
                                       z = 1 / rsm size (one RSM texel in uv),
                                       w = scene ambient scale (multiplies lighting.ambient) */
    int32_t screen[4];         /* 336 x = width, y = height, z = rsm size, w = 0 */
} rs_frame_ubo;

/* layout(std140, binding = 1) uniform Material { vec4 kd; vec4 ks; vec4 ke; };  48 bytes. */
typedef struct rs_material_ubo {
    float kd[4]; /* rgb diffuse albedo (linear), a = 1 if albedo_tex is used (multiplies kd) */
    float ks[4]; /* rgb specular, a = shininess (Ns) */
    float ke[4]; /* rgb emissive (linear), a = 0 */
} rs_material_ubo;

_Static_assert(sizeof(rs_frame_ubo) == 352, "Frame block must match std140");
_Static_assert(sizeof(rs_material_ubo) == 48, "Material block must match std140");

typedef struct rs_scene rs_scene;
typedef struct rs_variant rs_variant;
/* The Frame block of a run: camera (aspect w/h) and light matrices, R =
 * rsm.radius * W, k = (D/W) tan(light_angle/2), one RSM texel, the scene's
 * ambient scale, sizes. Used by the runtime and by the CPU reference. */
void rs_frame_fill(const rs_scene *s, const rs_variant *v, int w, int h, rs_frame_ubo *f);

#endif
