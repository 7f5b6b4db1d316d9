#version 450 core
// tonemap.frag - a seventh pass added with no C change (tests/cli/passgraph.sh):
// the lit image through Reinhard per channel, c / (1 + c), then the sRGB
// transfer function (IEC 61966-2-1), into an rgba8 display attachment
// (alpha 1). The same operator as the lighting.color PNG preview, so the
// two images agree to one 8-bit step.
#include "common.glsl"

@INPUTS@

@OUTPUTS@

float srgb_encode(float x)
{
    return x <= 0.0031308 ? 12.92 * x : 1.055 * pow(x, 1.0 / 2.4) - 0.055;
}

void main()
{
    vec3 c = max(texelFetch(l_color, ivec2(gl_FragCoord.xy), 0).rgb, vec3(0.0));
    vec3 t = c / (1.0 + c);
    out_display = vec4(srgb_encode(t.r), srgb_encode(t.g), srgb_encode(t.b), 1.0);
}
