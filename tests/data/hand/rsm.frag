#version 450 core
// rsm.frag (hand baseline) - world position, normal (facing the light), flux.
#define USES_MATERIAL 1
#include "common.glsl"

layout(location = 0) in vec3 v_world;
layout(location = 1) in vec3 v_normal;
layout(location = 2) in vec2 v_uv;

@OUTPUTS@

void main()
{
    vec3 n = normalize(v_normal);
    n = dot(n, frame.light_dir.xyz) > 0.0 ? -n : n;
    out_position = vec4(v_world, 1.0);
    out_normal = vec4(n, 0.0);
    out_flux = vec4(frame.light_color.rgb * material_albedo(v_uv), 1.0);
}
