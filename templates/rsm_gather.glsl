// rsm_gather.glsl - the RSM one-bounce gather (SPEC s.3), shared by the
// coarse indirect pass and the lighting pass (its full-resolution path and
// its fallback where the coarse samples do not fit the pixel). Included
// after the RSM_* constants and the rsm_position/normal/flux samplers.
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
