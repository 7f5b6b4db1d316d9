#version 450 core
// gbuffer.frag (hand baseline) - position (w = 1 marks geometry), normal
// facing the camera, albedo (a = shininess), emissive (a = ks).
#define USES_MATERIAL 1
#include "common.glsl"

layout(location = 0) in vec3 v_world;
layout(location = 1) in vec3 v_normal;
layout(location = 2) in vec2 v_uv;

@OUTPUTS@

void main()
{
    vec3 n = normalize(v_normal);
    n = dot(n, frame.eye.xyz - v_world) < 0.0 ? -n : n;
    out_position = vec4(v_world, 1.0);
    out_normal = vec4(n, 0.0);
    out_albedo = vec4(material_albedo(v_uv), material.ks.a);
    out_emissive = vec4(material.ke.rgb, (material.ks.r + material.ks.g + material.ks.b) / 3.0);
}
