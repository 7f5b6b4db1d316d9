#version 450 core
// ssao.frag - screen-space ambient occlusion in view space (SPEC s.3).
#include "common.glsl"

@PARAMS_BLOCK@
@SSAO_SWITCH@
@SSAO_KERNEL_SIZE@
@SSAO_NOISE_SIZE@
@SSAO_RADIUS@
@SSAO_BIAS@
@SSAO_POWER@
@SSAO_KERNEL@
@SSAO_NOISE@
@SSAO_DIV@

@INPUTS@

@OUTPUTS@

void main()
{
    // At ssao.scale < 1 this pass is ceil(w / SSAO_DIV) x ceil(h / SSAO_DIV):
    // pixel spx reads the G-buffer texel SSAO_DIV * spx (the lower-left
    // texel of its block, always inside the screen) and indexes the noise
    // by its own pixel spx.
    ivec2 spx = ivec2(gl_FragCoord.xy);
    ivec2 px = spx * SSAO_DIV;
    if (texelFetch(g_depth, px, 0).r == 1.0) {
        out_ao = 1.0;
        return;
    }
#if SSAO_ENABLED
    if (SSAO_ON) {
        vec3 P = (frame.view * vec4(texelFetch(g_position, px, 0).xyz, 1.0)).xyz;
        vec3 n = normalize(mat3(frame.view) * texelFetch(g_normal, px, 0).xyz);
        int m = SSAO_NOISE_SIZE;
        vec3 r = vec3(SSAO_NOISE[(spx.x % m) + m * (spx.y % m)], 0.0);
        vec3 t = normalize(r - n * dot(r, n));
        vec3 b = cross(n, t);
        mat3 tbn = mat3(t, b, n);
        float occlusion = 0.0;
        for (int i = 0; i < SSAO_KERNEL_SIZE; ++i) {
            vec3 s = P + SSAO_RADIUS * (tbn * SSAO_KERNEL[i].xyz);
            vec4 c = frame.proj * vec4(s, 1.0);
            vec2 uv = (c.xy / c.w) * 0.5 + 0.5;
            if (!uv_inside(uv))
                continue;
            if (texture(g_depth, uv).r == 1.0)
                continue;
            float q = (frame.view * vec4(texture(g_position, uv).xyz, 1.0)).z;
            if (q >= s.z + SSAO_BIAS)
                occlusion += smoothstep(0.0, 1.0, SSAO_RADIUS / abs(P.z - q));
        }
        float ao = 1.0 - occlusion / float(SSAO_KERNEL_SIZE);
        // pow(x, 1.0) is folded to x when baked but not at run time: keep
        // baked and dynamic bit-identical
        out_ao = SSAO_POWER == 1.0 ? ao : pow(ao, SSAO_POWER);
        return;
    }
#endif
    out_ao = 1.0;
}
