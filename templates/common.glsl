// common.glsl - uniform blocks shared by every pass; mirrors src/frame.h
// exactly (std140). Included by the specializer (#include "common.glsl").

layout(std140, binding = 0) uniform Frame {
    mat4 view;            //   0
    mat4 proj;            //  64
    mat4 view_proj;       // 128
    mat4 light_view_proj; // 192
    vec4 eye;             // 256
    vec4 light_dir;       // 272 the way light travels, unit
    vec4 light_color;     // 288 E_L
    vec4 background;      // 304
    vec4 rsm_params;      // 320 x = R, y = PCSS k, z = one RSM texel (uv), w = ambient scale
    ivec4 screen;         // 336 x = width, y = height, z = rsm size
} frame;

#ifndef USES_MATERIAL
#define USES_MATERIAL 0
#endif
#if USES_MATERIAL
// glslang defines VULKAN when it compiles for Vulkan: there the Material
// block is a push-constant block (same 48-byte layout; the runtime pushes it
// per draw instead of a new descriptor set, which costs lavapipe ~1 ms
// a draw). OpenGL (GLSL and GL SPIR-V) keeps the std140 uniform block.
#ifdef VULKAN
layout(push_constant, std430) uniform Material {
#else
layout(std140, binding = 1) uniform Material {
#endif
    vec4 kd; // rgb diffuse, a = 1 if albedo_tex is used
    vec4 ks; // rgb specular, a = shininess
    vec4 ke; // rgb emissive
} material;

layout(binding = 2) uniform sampler2D albedo_tex;

vec3 material_albedo(vec2 uv)
{
    return material.kd.rgb * (material.kd.a > 0.5 ? texture(albedo_tex, uv).rgb : vec3(1.0));
}
#endif

// Texel of a computed uv position: nearest, clamped to the image.
ivec2 texel_of(vec2 uv, ivec2 size)
{
    return clamp(ivec2(floor(uv * vec2(size))), ivec2(0), size - 1);
}

bool uv_inside(vec2 uv)
{
    return uv.x >= 0.0 && uv.x <= 1.0 && uv.y >= 0.0 && uv.y <= 1.0;
}
