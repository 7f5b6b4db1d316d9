#version 450 core
// ssao.frag (hand baseline) - view-space SSAO (SPEC s.3): K kernel samples
// around the pixel's point, each projected to the screen and compared with
// the G-buffer point there (one texture() of the position a sample: its w
// says background, which does not occlude, nor does a sample off screen).
#include "common.glsl"

@SSAO_SWITCH@
@SSAO_KERNEL_SIZE@
@SSAO_NOISE_SIZE@
@SSAO_RADIUS@
@SSAO_BIAS@
@SSAO_POWER@
@SSAO_KERNEL@
@SSAO_NOISE@

#if !SSAO_ENABLED
#error the hand baseline computes SSAO (ssao.enabled = true)
#endif

@INPUTS@

@OUTPUTS@

void main()
{
    ivec2 px = ivec2(gl_FragCoord.xy);
    vec4 pos = texelFetch(g_position, px, 0);
    if (pos.w == 0.0) {
        out_ao = 1.0;
        return;
    }
    vec3 P = (frame.view * vec4(pos.xyz, 1.0)).xyz;
    vec3 n = normalize(mat3(frame.view) * texelFetch(g_normal, px, 0).xyz);
    vec3 r = vec3(SSAO_NOISE[(px.x % SSAO_NOISE_SIZE) + SSAO_NOISE_SIZE * (px.y % SSAO_NOISE_SIZE)], 0.0);
    vec3 t = normalize(r - n * dot(r, n));
    mat3 tbn = mat3(t, cross(n, t), n);
    float occlusion = 0.0;
    for (int i = 0; i < SSAO_KERNEL_SIZE; ++i) {
        vec3 s = P + SSAO_RADIUS * (tbn * SSAO_KERNEL[i].xyz);
        vec4 c = frame.proj * vec4(s, 1.0);
        vec2 uv = (c.xy / c.w) * 0.5 + 0.5;
        vec4 q = texture(g_position, uv);
        if (!inside01(uv) || q.w == 0.0)
            continue;
        float qz = (frame.view * vec4(q.xyz, 1.0)).z;
        if (qz >= s.z + SSAO_BIAS)
            occlusion += smoothstep(0.0, 1.0, SSAO_RADIUS / abs(P.z - qz));
    }
    float ao = 1.0 - occlusion / float(SSAO_KERNEL_SIZE);
    out_ao = SSAO_POWER == 1.0 ? ao : pow(ao, SSAO_POWER);
}
