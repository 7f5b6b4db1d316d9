#version 450 core
// blur.frag (hand baseline) - B x B box filter of the ao, offsets
// -floor(B/2) .. ceil(B/2)-1; the sampler's clamp to edge clamps the taps.
#include "common.glsl"

@BLUR_SIZE@

@INPUTS@

@OUTPUTS@

void main()
{
    ivec2 px = ivec2(gl_FragCoord.xy);
    if (texelFetch(g_position, px, 0).w == 0.0) {
        out_ao = 1.0;
        return;
    }
    vec2 texel = 1.0 / vec2(frame.screen.xy);
    vec2 uv0 = (vec2(px) + 0.5 - float(BLUR_SIZE / 2)) * texel;
    float sum = 0.0;
    for (int y = 0; y < BLUR_SIZE; ++y)
        for (int x = 0; x < BLUR_SIZE; ++x)
            sum += texture(ssao_ao, uv0 + vec2(x, y) * texel).r;
    out_ao = sum / float(BLUR_SIZE * BLUR_SIZE);
}
