#version 450 core
// lighting.frag (hand baseline) - direct light with PCSS shadows, the RSM
// one-bounce gather, ambient * ao and emissive (SPEC s.3), written plainly:
// texture() at every computed position, the light-space position recomputed
// from the world position, the rsm weights from the points (|xi|^2 over
// their sum: rsm.weighting = paper).
#include "common.glsl"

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
@LIGHTING_AMBIENT@
@RSM_POINTS@
@PCSS_POINTS@
@BLOCKER_POINTS@

#if !RSM_ENABLED || !PCSS_USE_PCSS
#error the hand baseline computes the RSM gather and PCSS (rsm.enabled = true, pcss.mode = pcss)
#endif

@INPUTS@

@OUTPUTS@

// E_ind at x (normal n), light-space uv s
vec3 gather(vec2 s, vec3 x, vec3 n)
{
    float R = frame.rsm_params.x;
    float dmin = RSM_MIN_DISTANCE * R;
    vec3 sum = vec3(0.0);
    float wsum = 0.0;
    for (int i = 0; i < RSM_SAMPLES; ++i) {
        vec2 xi = RSM_POINTS[i];
        float w = dot(xi, xi);
        wsum += w;
        vec2 si = s + RSM_RADIUS * xi;
        if (!inside01(si))
            continue;
        vec3 xp = texture(rsm_position, si).xyz;
        vec3 np = texture(rsm_normal, si).xyz;
        vec3 phi = texture(rsm_flux, si).rgb;
        vec3 r = x - xp;
        float d2 = max(dot(r, r), dmin * dmin);
        sum += w * phi * max(0.0, dot(np, r)) * max(0.0, dot(n, -r)) / (d2 * d2);
    }
    return (R * R / wsum) * sum;
}

// 1 = lit: an RSM lookup off the map counts as lit
float lit_at(vec2 uv, float zrb)
{
    return !inside01(uv) || zrb <= texture(rsm_depth, uv).r ? 1.0 : 0.0;
}

float pcss(vec3 lp, vec3 n, vec3 L)
{
    float texel = frame.rsm_params.z, k = frame.rsm_params.y;
    float zrb = lp.z - max(PCSS_BIAS_MIN, PCSS_BIAS_SLOPE * (1.0 - dot(n, L)));
    float rb = max(k * lp.z, texel);
    float zsum = 0.0;
    int blockers = 0;
    for (int i = 0; i < BLOCKER_SAMPLES; ++i) {
        vec2 uv = lp.xy + rb * BLOCKER_POINTS[i];
        if (!inside01(uv))
            continue;
        float d = texture(rsm_depth, uv).r;
        if (d < zrb) {
            zsum += d;
            blockers++;
        }
    }
    if (blockers == 0)
        return 1.0;
    float rf = max(k * (lp.z - zsum / float(blockers)), texel);
    float lit = 0.0;
    for (int i = 0; i < PCSS_SAMPLES; ++i)
        lit += lit_at(lp.xy + rf * PCSS_POINTS[i], zrb);
    return lit / float(PCSS_SAMPLES);
}

void main()
{
    ivec2 px = ivec2(gl_FragCoord.xy);
    vec4 pos = texelFetch(g_position, px, 0);
    if (pos.w == 0.0) {
        out_color = vec4(frame.background.rgb, 1.0);
        return;
    }
    vec3 x = pos.xyz;
    vec3 n = normalize(texelFetch(g_normal, px, 0).xyz);
    vec4 alb = texelFetch(g_albedo, px, 0);
    vec4 em = texelFetch(g_emissive, px, 0);
    float ao = texelFetch(blur_ao, px, 0).r;

    vec3 E_L = frame.light_color.rgb;
    vec3 L = -frame.light_dir.xyz;
    vec3 H = normalize(L + normalize(frame.eye.xyz - x));
    float ndl = dot(n, L);
    float spec = ndl > 0.0 && alb.a > 0.0 ? pow(max(dot(n, H), 0.0), alb.a) : 0.0;

    vec4 lc = frame.light_view_proj * vec4(x, 1.0);
    vec3 lp = vec3((lc.xy / lc.w) * 0.5 + 0.5, lc.z / lc.w);
    float S = 1.0;
    vec3 E_ind = vec3(0.0);
    if (all(greaterThanEqual(lp, vec3(0.0))) && all(lessThanEqual(lp, vec3(1.0)))) {
        S = pcss(lp, n, L);
        E_ind = gather(lp.xy, x, n);
    }
    vec3 direct = S * (alb.rgb * E_L * max(ndl, 0.0) + em.a * E_L * spec);
    vec3 ambient = LIGHTING_AMBIENT * frame.rsm_params.w * alb.rgb * ao;
    out_color = vec4(ambient + direct + RSM_INTENSITY * alb.rgb * E_ind + em.rgb, 1.0);
}
