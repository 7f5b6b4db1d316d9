#version 450 core
// rsm.frag - reflective shadow map: world position, normal, flux; with
// attachments.rsm = packed also rsm.packed, what the gather reads instead.
#define USES_MATERIAL 1
#include "common.glsl"

@RSM_PACKED@

layout(location = 0) in vec3 v_world;
layout(location = 1) in vec3 v_normal;
layout(location = 2) in vec2 v_uv;

@OUTPUTS@

#if RSM_PACKED
// [0,1] to 12 bits (clamped; +0.5 and floor rather than round(), whose
// halfway cases GLSL leaves open)
uint rsm_q12(float v)
{
    return uint(floor(clamp(v, 0.0, 1.0) * 4095.0 + 0.5));
}

// Octahedral map of unit N to [-1,1]^2 (rsm_gather.glsl decodes it)
vec2 rsm_oct_encode(vec3 n)
{
    vec2 p = n.xy / (abs(n.x) + abs(n.y) + abs(n.z));
    return n.z >= 0.0 ? p : (1.0 - abs(p.yx)) * vec2(p.x >= 0.0 ? 1.0 : -1.0, p.y >= 0.0 ? 1.0 : -1.0);
}
#endif

void main()
{
    out_position = vec4(v_world, 1.0);
    // Culling is off and models are single-sided: a face the light reaches
    // from behind reflects from its lit side, so the normal faces the light.
    vec3 n = normalize(v_normal);
    n = dot(n, -frame.light_dir.xyz) < 0.0 ? -n : n;
    out_normal = vec4(n, 0.0);
    vec3 albedo = material_albedo(v_uv);
    out_flux = vec4(frame.light_color.rgb * albedo, 1.0);
#if RSM_PACKED
    // One rgba32f texel of exact floats (integers below 2^24): x = light
    // depth z (the position follows from the texel and z,
    // frame.rsm_texel_to_world), y = the normal's octahedral coordinates as
    // 2 x 12 bits, z = albedo r | g << 12, w = albedo b (flux = E_L * albedo)
    vec2 o = rsm_oct_encode(n) * 0.5 + 0.5;
    float z = (frame.light_view_proj * vec4(v_world, 1.0)).z;
    out_packed = vec4(z, float(rsm_q12(o.x) | (rsm_q12(o.y) << 12)),
                      float(rsm_q12(albedo.r) | (rsm_q12(albedo.g) << 12)), float(rsm_q12(albedo.b)));
#endif
}
