// rsm_gather.glsl - the RSM one-bounce gather (SPEC s.3), shared by the
// coarse indirect pass and the lighting pass (its full-resolution path and
// its fallback where the coarse samples do not fit the pixel). Included
// after the RSM_* constants and the rsm_position/normal/flux samplers, or
// with RSM_PACKED (attachments.rsm = packed) the rsm_packed sampler.
#if RSM_ENABLED
#if RSM_PACKED
// The octahedral map of rsm.frag, inverted: E in [-1,1]^2 to a unit normal.
vec3 rsm_oct_decode(vec2 e)
{
    vec3 n = vec3(e, 1.0 - abs(e.x) - abs(e.y));
    float t = max(-n.z, 0.0);
    n.xy += vec2(n.x >= 0.0 ? -t : t, n.y >= 0.0 ? -t : t);
    return normalize(n);
}

// RSM texel T (the one uv SI falls in) from its one rsm.packed fetch
// (rsm.frag writes it): world position XI (from the texel centre and the
// light depth: TW = frame.rsm_texel_to_world), normal NI, flux PHI (EL =
// E_L / 4095). The caller reads TW and EL once, before its loop.
void rsm_unpack(vec2 si, ivec2 t, mat4 tw, vec3 el, out vec3 xi, out vec3 ni, out vec3 phi)
{
    vec4 pk = texture(rsm_packed, si);
    xi = (tw * vec4(vec2(t), pk.x, 1.0)).xyz;
    uint nb = uint(pk.y), ab = uint(pk.z);
    ni = rsm_oct_decode(vec2(uvec2(nb & 4095u, nb >> 12)) * (2.0 / 4095.0) - 1.0);
    phi = el * vec3(uvec3(ab & 4095u, ab >> 12, uint(pk.w)));
}
#endif

// E_ind at world position x with normal n, light-space uv s.
vec3 rsm_gather(vec2 s, vec3 x, vec3 n)
{
    float R = frame.rsm_params.x;
    float dmin = RSM_MIN_DISTANCE * R;
    float dmin2 = dmin * dmin;
    vec3 sum = vec3(0.0);
#if RSM_PACKED
    ivec2 size = ivec2(frame.screen.z);
    mat4 tw = frame.rsm_texel_to_world;
    vec3 el = frame.light_color.rgb * (1.0 / 4095.0);
#endif
    for (int i = 0; i < RSM_SAMPLES; ++i) {
        vec2 si = s + RSM_RADIUS * RSM_POINTS[i];
        if (!uv_inside(si))
            continue;
#if RSM_PACKED
        vec3 xi, ni, phi;
        rsm_unpack(si, texel_of(si, size), tw, el, xi, ni, phi);
        vec3 r = x - xi;
        float d2 = max(dot(r, r), dmin2);
        sum += RSM_WEIGHTS[i] * phi * max(0.0, dot(ni, r)) * max(0.0, dot(n, -r)) / (d2 * d2);
#else
        vec3 xi = texture(rsm_position, si).xyz;
        vec3 ni = texture(rsm_normal, si).xyz;
        vec3 phi = texture(rsm_flux, si).rgb;
        vec3 r = x - xi;
        float d2 = max(dot(r, r), dmin2);
        sum += RSM_WEIGHTS[i] * phi * max(0.0, dot(ni, r)) * max(0.0, dot(n, -r)) / (d2 * d2);
#endif
    }
    return (R * R) * sum;
}
#endif
