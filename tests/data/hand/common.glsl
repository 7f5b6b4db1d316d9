// common.glsl (hand baseline) - the runtime's uniform blocks (the Frame and
// Material blocks every pass of the runtime reads) and the material albedo.

@FRAME_BLOCK@

#ifndef USES_MATERIAL
#define USES_MATERIAL 0
#endif
#if USES_MATERIAL
@MATERIAL_BLOCK@

layout(binding = 2) uniform sampler2D albedo_tex;

vec3 material_albedo(vec2 uv)
{
    return material.kd.rgb * (material.kd.a > 0.5 ? texture(albedo_tex, uv).rgb : vec3(1.0));
}
#endif

bool inside01(vec2 uv)
{
    return uv.x >= 0.0 && uv.x <= 1.0 && uv.y >= 0.0 && uv.y <= 1.0;
}
