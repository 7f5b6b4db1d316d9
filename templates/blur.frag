#version 450 core
// blur.frag - B x B box filter of the ao, offsets -floor(B/2) .. ceil(B/2)-1,
// clamped to the image (the sampler's clamp to edge: each tap is a texture()
// at its texel's centre); rows (y) outer, columns (x) inner. The pass runs at
// ssao's extent (ceil(w / SSAO_DIV) x ceil(h / SSAO_DIV)): its taps lie around
// its own pixel. With ssao.scale < 1 it has no background test (a coarse
// texel may cover both; lighting does not read the ao of its background and
// reads this one at px / SSAO_DIV, so the lit image is that of a blur at the
// screen's size; docs/PERF.md s.16).
#include "common.glsl"

@PARAMS_BLOCK@
@BLUR_SIZE@
@SSAO_DIV@

@INPUTS@

@OUTPUTS@

void main()
{
    ivec2 px = ivec2(gl_FragCoord.xy);
    if (SSAO_DIV == 1 && texelFetch(g_depth, px, 0).r == 1.0) {
        out_ao = 1.0;
        return;
    }
    ivec2 size = (frame.screen.xy + (SSAO_DIV - 1)) / SSAO_DIV;
    ivec2 c = px;
    int lo = -(BLUR_SIZE / 2);
    float sum = 0.0;
    for (int y = 0; y < BLUR_SIZE; ++y) {
        for (int x = 0; x < BLUR_SIZE; ++x) {
            sum += texture(ssao_ao, (vec2(c + ivec2(x + lo, y + lo)) + 0.5) / vec2(size)).r;
        }
    }
    out_ao = sum / float(BLUR_SIZE * BLUR_SIZE);
}
