/* frame_layout.h — the one definition of the Frame and Material uniform
 * blocks. Each row X(CTYPE, NAME, N, GLSL, NOTE) is one block member:
 *   src/frame.h        the C member `CTYPE NAME[N]` of rs_frame_ubo / rs_material_ubo;
 *   gen/layout.c       the GLSL member `GLSL NAME;` with its std140 offset and
 *                      NOTE as comment (templates/common.glsl @FRAME_BLOCK@,
 *                      @MATERIAL_BLOCK@) and the manifest's uniforms.*.members.
 * The rows are in block order; tests/test_compile.c checks that the C
 * offsets equal the std140 ones glslang gives. Every member is 16-byte
 * aligned (vec4, ivec4, mat4), so C packs the struct as std140 does.
 * Matrices are column-major float[16] (OpenGL convention, m[col*4+row]).
 * Clip depth is [0,1] on both backends. */
#ifndef RSMC_FRAME_LAYOUT_H
#define RSMC_FRAME_LAYOUT_H

/* layout(std140, binding = 0) uniform Frame { ... } frame; 416 bytes. */
#define RS_FRAME_MEMBERS(X)                                                                                  \
    /* camera view (world -> view, looks down -z) */                                                         \
    X(float, view, 16, mat4, "")                                                                             \
    /* camera projection, depth [0,1] */                                                                     \
    X(float, proj, 16, mat4, "")                                                                             \
    /* proj * view */                                                                                        \
    X(float, view_proj, 16, mat4, "")                                                                        \
    /* light ortho projection * light view, depth [0,1] linear */                                            \
    X(float, light_view_proj, 16, mat4, "")                                                                  \
    /* camera position, w = 1 */                                                                             \
    X(float, eye, 4, vec4, "")                                                                               \
    /* d: the way light travels (unit), w = 0 */                                                             \
    X(float, light_dir, 4, vec4, "the way light travels, unit")                                              \
    /* E_L rgb, w = 0 */                                                                                     \
    X(float, light_color, 4, vec4, "E_L")                                                                    \
    /* background rgb, w = 1 */                                                                              \
    X(float, background, 4, vec4, "")                                                                        \
    /* x = R (RSM disk radius in world units = rsm.radius * W),                                              \
     * y = PCSS k = (D/W) tan(light_angle/2), z = 1 / rsm size (one RSM texel                                \
     * in uv), w = scene ambient scale (multiplies lighting.ambient) */                                      \
    X(float, rsm_params, 4, vec4, "x = R, y = PCSS k, z = one RSM texel (uv), w = ambient scale")            \
    /* x = width, y = height, z = rsm size, w = 0 */                                                         \
    X(int32_t, screen, 4, ivec4, "x = width, y = height, z = rsm size")                                      \
    /* RSM texel (tx, ty) at light depth z -> world: inverse(light_view_proj)                                \
     * * (ndc of the texel centre, z, 1), computed in double (attachments.rsm =                              \
     * packed: the gather's position from rsm.packed; docs/PERF.md s.12) */                                  \
    X(float, rsm_texel_to_world, 16, mat4, "world of (texel x, texel y, light z, 1)")

/* layout(std140, binding = 1) uniform Material { ... } material; 48 bytes,
 * one per draw. On Vulkan the same members form a push-constant block
 * (std430, which lays these vec4s out as std140 does). */
#define RS_MATERIAL_MEMBERS(X)                                                                               \
    /* rgb diffuse albedo (linear), a = 1 if albedo_tex is used (multiplies kd) */                           \
    X(float, kd, 4, vec4, "rgb diffuse, a = 1 if albedo_tex is used")                                        \
    /* rgb specular, a = shininess (Ns) */                                                                   \
    X(float, ks, 4, vec4, "rgb specular, a = shininess")                                                     \
    /* rgb emissive (linear), a = 0 */                                                                       \
    X(float, ke, 4, vec4, "rgb emissive")

#endif
