#version 450 core
// gbuffer.frag - position, normal, albedo (a = shininess), light-space
// position, emissive (a = ks).
#define USES_MATERIAL 1
#include "common.glsl"

layout(location = 0) in vec3 v_world;
layout(location = 1) in vec3 v_normal;
layout(location = 2) in vec2 v_uv;

@OUTPUTS@

void main()
{
    out_position = vec4(v_world, 1.0);
    // Two-sided surfaces: the normal faces the camera (culling is off), so
    // coplanar faces of opposite winding give the same normal on every backend.
    vec3 n = normalize(v_normal);
    n = dot(n, frame.eye.xyz - v_world) < 0.0 ? -n : n;
    out_normal = vec4(n, 0.0);
    out_albedo = vec4(material_albedo(v_uv), material.ks.a);
    vec4 lc = frame.light_view_proj * vec4(v_world, 1.0);
    vec3 ndc = lc.xyz / lc.w;
    vec3 lp = vec3(ndc.xy * 0.5 + 0.5, ndc.z);
    bool inside = all(greaterThanEqual(lp, vec3(0.0))) && all(lessThanEqual(lp, vec3(1.0)));
    out_lightpos = vec4(lp, inside ? 1.0 : 0.0);
    float ks = (material.ks.r + material.ks.g + material.ks.b) / 3.0;
    out_emissive = vec4(material.ke.rgb, ks);
}
