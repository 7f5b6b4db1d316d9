#version 450 core
// indirect.frag - the RSM one-bounce term E_ind on a coarse grid, at
// rsm.scale of the screen (docs/PERF.md, "Indirect light at reduced
// resolution"); lighting interpolates it and gathers again where it fails.
#include "common.glsl"

@PARAMS_BLOCK@
@RSM_SWITCH@
@RSM_SAMPLES@
@RSM_RADIUS@
@RSM_MIN_DISTANCE@
@RSM_POINTS@
@RSM_WEIGHTS@
@RSM_DIV@
@RSM_PACKED@

@INPUTS@

@OUTPUTS@

#include "rsm_gather.glsl"

void main()
{
    out_e_ind = vec4(0.0);
    // At rsm.scale 1 lighting gathers at every pixel itself (its code path of
    // the single-pass graph, so default images stay bit-identical): nothing
    // to do here.
    if (RSM_DIV == 1)
        return;
    // Coarse pixel c stands for the G-buffer texel RSM_DIV * c (the lower-left
    // texel of its block, always inside the screen): lighting knows where each
    // coarse sample lies and can compare it with the pixel it shades.
    ivec2 px = ivec2(gl_FragCoord.xy) * RSM_DIV;
    if (texelFetch(g_depth, px, 0).r == 1.0)
        return;
    vec4 lp = texelFetch(g_lightpos, px, 0);
    if (lp.w <= 0.5)
        return;
#if RSM_ENABLED
    if (RSM_ON) {
        vec3 x = texelFetch(g_position, px, 0).xyz;
        vec3 n = normalize(texelFetch(g_normal, px, 0).xyz);
        out_e_ind = vec4(rsm_gather(lp.xy, x, n), 1.0);
    }
#endif
}
