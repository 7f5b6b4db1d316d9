#version 450 core
// lighting.frag - direct (PCSS-shadowed) + RSM one-bounce indirect +
// ambient * ao + emissive (SPEC s.3, docs/DESIGN.md).
#include "common.glsl"

@PARAMS_BLOCK@
@RSM_SWITCH@
@PCSS_SWITCH@
@RSM_SAMPLES@
@RSM_RADIUS@
@RSM_INTENSITY@
@RSM_MIN_DISTANCE@
@PCSS_SAMPLES@
@BLOCKER_SAMPLES@
@PCSS_BIAS_MIN@
@PCSS_BIAS_SLOPE@
@PCSS_PCF_RADIUS@
@LIGHTING_AMBIENT@
@RSM_POINTS@
@RSM_WEIGHTS@
@PCSS_POINTS@
@BLOCKER_POINTS@

@INPUTS@

@OUTPUTS@

#if RSM_ENABLED
// E_ind at world position x with normal n, light-space uv s.
vec3 rsm_gather(vec2 s, vec3 x, vec3 n)
{
    float R = frame.rsm_params.x;
    float dmin = RSM_MIN_DISTANCE * R;
    float dmin2 = dmin * dmin;
    ivec2 size = ivec2(frame.screen.z);
    vec3 sum = vec3(0.0);
    for (int i = 0; i < RSM_SAMPLES; ++i) {
        vec2 si = s + RSM_RADIUS * RSM_POINTS[i];
        if (!uv_inside(si))
            continue;
        ivec2 t = texel_of(si, size);
        vec3 xi = texelFetch(rsm_position, t, 0).xyz;
        vec3 ni = texelFetch(rsm_normal, t, 0).xyz;
        vec3 phi = texelFetch(rsm_flux, t, 0).rgb;
        vec3 r = x - xi;
        float d2 = max(dot(r, r), dmin2);
        sum += RSM_WEIGHTS[i] * phi * max(0.0, dot(ni, r)) * max(0.0, dot(n, -r)) / (d2 * d2);
    }
    return (R * R) * sum;
}
#endif

#if PCSS_USE_HARD || PCSS_USE_PCF || PCSS_USE_PCSS
// 1 = lit: receiver (depth already biased) in front of the stored depth.
float shadow_lookup(vec2 uv, float zr_biased)
{
    if (!uv_inside(uv))
        return 1.0;
    float d = texelFetch(rsm_depth, texel_of(uv, ivec2(frame.screen.z)), 0).r;
    return zr_biased <= d ? 1.0 : 0.0;
}
#endif

#if PCSS_USE_PCF || PCSS_USE_PCSS
float shadow_filter(vec2 uv, float zr_biased, float rf)
{
    float lit = 0.0;
    for (int i = 0; i < PCSS_SAMPLES; ++i)
        lit += shadow_lookup(uv + rf * PCSS_POINTS[i], zr_biased);
    return lit / float(PCSS_SAMPLES);
}
#endif

float shadow(vec3 lp, vec3 n, vec3 L)
{
    float texel = frame.rsm_params.z;
    float zr = lp.z;
    float bias = max(PCSS_BIAS_MIN, PCSS_BIAS_SLOPE * (1.0 - dot(n, L)));
    float zrb = zr - bias;
#if PCSS_USE_HARD
    if (PCSS_MODE == 2)
        return shadow_lookup(lp.xy, zrb);
#endif
#if PCSS_USE_PCF
    if (PCSS_MODE == 1)
        return shadow_filter(lp.xy, zrb, PCSS_PCF_RADIUS * texel);
#endif
#if PCSS_USE_PCSS
    if (PCSS_MODE == 0) {
        float k = frame.rsm_params.y;
        float rb = max(k * zr, texel);
        float zsum = 0.0;
        int blockers = 0;
        for (int i = 0; i < BLOCKER_SAMPLES; ++i) {
            vec2 uv = lp.xy + rb * BLOCKER_POINTS[i];
            if (!uv_inside(uv))
                continue;
            float d = texelFetch(rsm_depth, texel_of(uv, ivec2(frame.screen.z)), 0).r;
            if (d < zrb) {
                zsum += d;
                blockers += 1;
            }
        }
        if (blockers == 0)
            return 1.0;
        float zb = zsum / float(blockers);
        float rf = max(k * (zr - zb), texel);
        return shadow_filter(lp.xy, zrb, rf);
    }
#endif
    return 1.0;
}

void main()
{
    ivec2 px = ivec2(gl_FragCoord.xy);
    if (texelFetch(g_depth, px, 0).r == 1.0) {
        out_color = vec4(frame.background.rgb, 1.0);
        out_indirect = vec4(0.0);
        return;
    }
    vec3 x = texelFetch(g_position, px, 0).xyz;
    vec3 n = normalize(texelFetch(g_normal, px, 0).xyz);
    vec4 alb = texelFetch(g_albedo, px, 0);
    vec3 albedo = alb.rgb;
    float shininess = alb.a;
    vec4 lp = texelFetch(g_lightpos, px, 0);
    vec4 em = texelFetch(g_emissive, px, 0);
    float ks = em.a;
    float ao = texelFetch(blur_ao, px, 0).r;

    vec3 E_L = frame.light_color.rgb;
    vec3 L = -frame.light_dir.xyz;
    vec3 V = normalize(frame.eye.xyz - x);
    vec3 H = normalize(L + V);
    float ndl = dot(n, L);
    float spec = (ndl > 0.0 && shininess > 0.0) ? pow(max(dot(n, H), 0.0), shininess) : 0.0;

    float S = 1.0;
    vec3 E_ind = vec3(0.0);
    if (lp.w > 0.5) {
        S = shadow(lp.xyz, n, L);
#if RSM_ENABLED
        if (RSM_ON)
            E_ind = rsm_gather(lp.xy, x, n);
#endif
    }
    vec3 direct = S * (albedo * E_L * max(ndl, 0.0) + ks * E_L * spec);
    vec3 indirect = RSM_INTENSITY * albedo * E_ind;
    vec3 ambient = LIGHTING_AMBIENT * frame.rsm_params.w * albedo * ao;
    out_color = vec4(ambient + direct + indirect + em.rgb, 1.0);
    // E_ind as an attachment so that ref and truth can score the gather alone
    out_indirect = vec4(E_ind, lp.w > 0.5 ? 1.0 : 0.0);
}
