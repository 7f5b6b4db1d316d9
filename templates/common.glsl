// common.glsl - uniform blocks shared by every pass and helpers. Included
// by the specializer (#include "common.glsl"). The blocks are written by
// the generator from src/frame_layout.h, the same rows as the C structs of
// src/frame.h (std140): the FRAME_BLOCK and MATERIAL_BLOCK placeholders.

@FRAME_BLOCK@

#ifndef USES_MATERIAL
#define USES_MATERIAL 0
#endif
#if USES_MATERIAL
// glslang defines VULKAN when it compiles for Vulkan: there the Material
// block is a push-constant block (same 48-byte layout; the runtime pushes it
// per draw instead of a new descriptor set, which costs lavapipe ~1 ms
// a draw). OpenGL (GLSL and GL SPIR-V) keeps the std140 uniform block.
// The block's text carries the #ifdef VULKAN (gen/layout.c).
@MATERIAL_BLOCK@

layout(binding = 2) uniform sampler2D albedo_tex;

vec3 material_albedo(vec2 uv)
{
    return material.kd.rgb * (material.kd.a > 0.5 ? texture(albedo_tex, uv).rgb : vec3(1.0));
}
#endif

// Lookups at a computed uv position use texture(): the runtime binds every
// pass input with a nearest, clamp-to-edge sampler (SPEC s.1), so the texel
// read is floor(uv * size) clamped to the image, texel_of's, and on
// llvmpipe / lavapipe texture() is the faster path (texelFetch pays a bounds
// test per lane; docs/PERF.md s.15). A pass's own pixel stays a texelFetch.
//
// Texel of a computed uv position: nearest, clamped to the image (where the
// integer texel itself is needed: the packed RSM's position).
ivec2 texel_of(vec2 uv, ivec2 size)
{
    return clamp(ivec2(floor(uv * vec2(size))), ivec2(0), size - 1);
}

bool uv_inside(vec2 uv)
{
    return uv.x >= 0.0 && uv.x <= 1.0 && uv.y >= 0.0 && uv.y <= 1.0;
}
