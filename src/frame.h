/* frame.h — the uniform data every pass sees, shared by the generator
 * (gen/layout.c writes the GLSL blocks from src/frame_layout.h, std140)
 * and the runtime (fills them).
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

#include "frame_layout.h"

#define RS_BINDING_FRAME 0
#define RS_BINDING_MATERIAL 1
#define RS_BINDING_ALBEDO 2
#define RS_BINDING_PARAMS 3
#define RS_BINDING_FIRST_INPUT 4

/* The C side of the blocks in src/frame_layout.h: one member per row. */
#define RS_FRAME_LAYOUT_C_MEMBER(ctype, name, n, glsl, note) ctype name[n];
typedef struct rs_frame_ubo {
    RS_FRAME_MEMBERS(RS_FRAME_LAYOUT_C_MEMBER)
} rs_frame_ubo;
typedef struct rs_material_ubo {
    RS_MATERIAL_MEMBERS(RS_FRAME_LAYOUT_C_MEMBER)
} rs_material_ubo;
#undef RS_FRAME_LAYOUT_C_MEMBER

_Static_assert(sizeof(rs_frame_ubo) == 416, "Frame block must match std140");
_Static_assert(sizeof(rs_material_ubo) == 48, "Material block must match std140");

typedef struct rs_scene rs_scene;
typedef struct rs_variant rs_variant;
/* The Frame block of a run: camera (aspect w/h) and light matrices, R =
 * rsm.radius * W, k = (D/W) tan(light_angle/2), one RSM texel, the scene's
 * ambient scale, sizes. Used by the runtime and by the CPU reference. */
void rs_frame_fill(const rs_scene *s, const rs_variant *v, int w, int h, rs_frame_ubo *f);

#endif
