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
@RSM_DIV@
@SSAO_DIV@
@RSM_PACKED@

@INPUTS@

@OUTPUTS@

#include "rsm_gather.glsl"

#if RSM_ENABLED
// Upsampling the coarse E_ind (rsm.scale < 1). A coarse sample counts for the
// pixel when its surface is the pixel's: normals within ~26 degrees (a
// corner or a crease changes E_ind abruptly) and its G-buffer point within
// RSM_UP_PLANE * R of the pixel's tangent plane (a depth edge: another
// object). Where the similar samples' bilinear weights sum to less than
// RSM_UP_MIN_WEIGHT the pixel is mostly nearer dissimilar samples (edges,
// geometry smaller than a coarse texel) and gathers again at full resolution.
// At rsm.scale 0.25 a coarse sample lies up to 4 pixels away, where a curved
// surface's E_ind has changed more: normals within ~10 degrees and a quarter
// of the plane distance (docs/PERF.md s.16: the quality floors on nefertiti).
const float RSM_UP_NORMAL_MIN = RSM_DIV == 4 ? 0.985 : 0.9;
const float RSM_UP_PLANE = RSM_DIV == 4 ? 0.005 : 0.02;
const float RSM_UP_MIN_WEIGHT = 0.3;

// rgb = sum of weight * E_ind over the 2x2 coarse samples around pixel px,
// a = sum of the weights. Coarse sample c lies on the G-buffer texel
// RSM_DIV * c (indirect.frag), so the bilinear weights are in those units.
vec4 rsm_upsample(ivec2 px, vec3 x, vec3 n)
{
    float plane_max = RSM_UP_PLANE * frame.rsm_params.x;
    ivec2 csize = textureSize(coarse_e_ind, 0);
    ivec2 c0 = px / RSM_DIV;
    vec2 f = vec2(px - c0 * RSM_DIV) / float(RSM_DIV);
    vec4 acc = vec4(0.0);
    for (int j = 0; j < 2; ++j) {
        for (int i = 0; i < 2; ++i) {
            ivec2 c = c0 + ivec2(i, j);
            float wb = (i == 0 ? 1.0 - f.x : f.x) * (j == 0 ? 1.0 - f.y : f.y);
            if (wb == 0.0 || c.x >= csize.x || c.y >= csize.y)
                continue;
            vec4 e = texelFetch(coarse_e_ind, c, 0);
            if (e.a < 0.5)
                continue;
            ivec2 q = c * RSM_DIV;
            vec3 nq = normalize(texelFetch(g_normal, q, 0).xyz);
            vec3 xq = texelFetch(g_position, q, 0).xyz;
            if (dot(n, nq) < RSM_UP_NORMAL_MIN || abs(dot(n, xq - x)) > plane_max)
                continue;
            acc += wb * vec4(e.rgb, 1.0);
        }
    }
    return acc;
}

// E_ind of a pixel at rsm.scale < 1: interpolated, or gathered again
// (regathered = 1) where too few coarse samples are similar.
vec3 rsm_indirect(ivec2 px, vec2 s, vec3 x, vec3 n, out float regathered)
{
    vec4 up = rsm_upsample(px, x, n);
    regathered = up.a < RSM_UP_MIN_WEIGHT ? 1.0 : 0.0;
    return up.a < RSM_UP_MIN_WEIGHT ? rsm_gather(s, x, n) : up.rgb / up.a;
}
#endif

#if PCSS_USE_HARD || PCSS_USE_PCF || PCSS_USE_PCSS
// 1 = lit: receiver (depth already biased) in front of the stored depth.
float shadow_lookup(vec2 uv, float zr_biased)
{
    if (!uv_inside(uv))
        return 1.0;
    float d = texture(rsm_depth, uv).r;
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
            float d = texture(rsm_depth, uv).r;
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
        out_regather = 0.0;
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
    float ao = texelFetch(blur_ao, px / SSAO_DIV, 0).r; // blur runs at ssao's extent

    vec3 E_L = frame.light_color.rgb;
    vec3 L = -frame.light_dir.xyz;
    vec3 V = normalize(frame.eye.xyz - x);
    vec3 H = normalize(L + V);
    float ndl = dot(n, L);
    float spec = (ndl > 0.0 && shininess > 0.0) ? pow(max(dot(n, H), 0.0), shininess) : 0.0;

    float S = 1.0;
    vec3 E_ind = vec3(0.0);
    float regathered = 0.0;
    if (lp.w > 0.5) {
        S = shadow(lp.xyz, n, L);
#if RSM_ENABLED
        // RSM_DIV is baked in every mode: at rsm.scale 1 this is the
        // full-resolution gather alone, as before the coarse pass existed
        if (RSM_ON)
            E_ind = RSM_DIV == 1 ? rsm_gather(lp.xy, x, n) : rsm_indirect(px, lp.xy, x, n, regathered);
#endif
    }
    vec3 direct = S * (albedo * E_L * max(ndl, 0.0) + ks * E_L * spec);
    vec3 indirect = RSM_INTENSITY * albedo * E_ind;
    vec3 ambient = LIGHTING_AMBIENT * frame.rsm_params.w * albedo * ao;
    out_color = vec4(ambient + direct + indirect + em.rgb, 1.0);
    // E_ind as an attachment so that ref and truth can score the gather alone
    out_indirect = vec4(E_ind, lp.w > 0.5 ? 1.0 : 0.0);
    out_regather = regathered;
}
