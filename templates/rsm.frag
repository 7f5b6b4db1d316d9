#version 450 core
// rsm.frag - reflective shadow map: world position, normal, flux.
#define USES_MATERIAL 1
#include "common.glsl"

layout(location = 0) in vec3 v_world;
layout(location = 1) in vec3 v_normal;
layout(location = 2) in vec2 v_uv;

@OUTPUTS@

void main()
{
    out_position = vec4(v_world, 1.0);
    out_normal = vec4(normalize(v_normal), 0.0);
    out_flux = vec4(frame.light_color.rgb * material_albedo(v_uv), 1.0);
}
