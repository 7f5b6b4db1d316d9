/* truth.c — the Embree ray tracer behind truth.h: a BVH of the scene's drawn
 * triangles, cosine-weighted gathering of one bounce from the directional
 * light, and the error metrics. The run-level part and the command are in
 * truth_run.c. */
#include <assert.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <embree3/rtcore.h>

#include "dynlib.h"
#include "truth.h"
#include "util.h"

/* Embree is opened on first use (dynlib.h), not linked: most commands never
 * trace a ray, and mapping libembree3 with libtbb cost every process 3-4 ms
 * of start-up (docs/PERF.md §14). The prototypes are the header's. */
#define EMBREE_FUNCS(X)                                                                                      \
    X(rtcNewDevice)                                                                                          \
    X(rtcReleaseDevice)                                                                                      \
    X(rtcGetDeviceError)                                                                                     \
    X(rtcNewScene)                                                                                           \
    X(rtcReleaseScene)                                                                                       \
    X(rtcSetSceneBuildQuality)                                                                               \
    X(rtcCommitScene)                                                                                        \
    X(rtcNewGeometry)                                                                                        \
    X(rtcReleaseGeometry)                                                                                    \
    X(rtcSetNewGeometryBuffer)                                                                               \
    X(rtcCommitGeometry)                                                                                     \
    X(rtcAttachGeometry)                                                                                     \
    X(rtcIntersect1)                                                                                         \
    X(rtcOccluded1)
static struct embree_fns {
#define EMBREE_MEMBER(f) __typeof__(f) *f;
    EMBREE_FUNCS(EMBREE_MEMBER)
#undef EMBREE_MEMBER
} E;
static const rs_dynsym embree_syms[] = {
#define EMBREE_SYM(f) RS_DYNSYM(struct embree_fns, f),
    EMBREE_FUNCS(EMBREE_SYM)
#undef EMBREE_SYM
};
RS_DYNLIB_LOADER(embree_load, "libembree3.so.3", "libembree3-3", "rsmc truth and tune", embree_syms, &E)

int rs_truth_init(void)
{
    return embree_load();
}

struct rs_truth_scene {
    const rs_scene *s;
    RTCDevice dev;
    RTCScene scn;
    uint32_t *tri; /* 3 vertex indices per BVH triangle (the drawn ones) */
    int *mat;      /* material slot per BVH triangle */
    uint32_t n_tri;
    float eps;  /* ray offset: a small fraction of the scene's size */
    float L[3]; /* towards the light */
};

/* ---------------------------------------------------------------- BVH */

/* The triangles of the draws (hidden ones are in no draw), with their
 * materials. */
static void gather_triangles(rs_truth_scene *t)
{
    const rs_scene *s = t->s;
    uint32_t n = 0;
    for (int d = 0; d < s->n_draws; d++)
        n += s->draws[d].index_count / 3;
    t->tri = rs_malloc(sizeof(uint32_t) * 3 * (n ? n : 1));
    t->mat = rs_malloc(sizeof(int) * (n ? n : 1));
    uint32_t k = 0;
    for (int d = 0; d < s->n_draws; d++) {
        const rs_draw *dr = &s->draws[d];
        for (uint32_t i = 0; i + 2 < dr->index_count; i += 3, k++) {
            memcpy(t->tri + 3 * k, s->indices + dr->first_index + i, 3 * sizeof(uint32_t));
            t->mat[k] = dr->material;
        }
    }
    t->n_tri = k;
}

static int commit_geometry(rs_truth_scene *t)
{
    RTCGeometry g = E.rtcNewGeometry(t->dev, RTC_GEOMETRY_TYPE_TRIANGLE);
    float *vb = E.rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                          t->s->n_verts);
    uint32_t *ib = E.rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                             3 * sizeof(uint32_t), t->n_tri);
    if (!vb || !ib) {
        E.rtcReleaseGeometry(g);
        return RS_ERR;
    }
    for (uint32_t v = 0; v < t->s->n_verts; v++)
        memcpy(vb + 3 * v, t->s->verts[v].pos, 3 * sizeof(float));
    memcpy(ib, t->tri, sizeof(uint32_t) * 3 * t->n_tri);
    E.rtcCommitGeometry(g);
    E.rtcAttachGeometry(t->scn, g);
    E.rtcReleaseGeometry(g);
    E.rtcCommitScene(t->scn);
    return E.rtcGetDeviceError(t->dev) == RTC_ERROR_NONE ? RS_OK : RS_ERR;
}

int rs_truth_build(const rs_scene *s, rs_truth_scene **out)
{
    *out = NULL;
    if (embree_load() != RS_OK)
        return RS_ERR;
    rs_truth_scene *t = rs_calloc(1, sizeof(*t));
    t->s = s;
    for (int c = 0; c < 3; c++)
        t->L[c] = -s->light_dir[c];
    t->eps = 1e-4f * (s->radius > 0 ? s->radius : 1.0f);
    gather_triangles(t);
    /* two build threads: the machines this runs on are shared */
    t->dev = E.rtcNewDevice("threads=2");
    if (!t->dev) {
        rs_error("%s: Embree: cannot create a device (error %d)", s->path, (int)E.rtcGetDeviceError(NULL));
        rs_truth_free(t);
        return RS_ERR;
    }
    t->scn = E.rtcNewScene(t->dev);
    E.rtcSetSceneBuildQuality(t->scn, RTC_BUILD_QUALITY_HIGH);
    if (t->n_tri == 0 || commit_geometry(t) != RS_OK) {
        rs_error("%s: Embree: cannot build the BVH of %u triangles (error %d)", s->path, t->n_tri,
                 (int)E.rtcGetDeviceError(t->dev));
        rs_truth_free(t);
        return RS_ERR;
    }
    *out = t;
    return RS_OK;
}

void rs_truth_free(rs_truth_scene *t)
{
    if (!t)
        return;
    if (t->scn)
        E.rtcReleaseScene(t->scn);
    if (t->dev)
        E.rtcReleaseDevice(t->dev);
    free(t->tri);
    free(t->mat);
    free(t);
}

/* ---------------------------------------------------------------- rays */

static float dot3(const float a[3], const float b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static void normalize3(float v[3])
{
    float l = sqrtf(dot3(v, v));
    if (l > 0)
        for (int c = 0; c < 3; c++)
            v[c] /= l;
}

static void ray_init(struct RTCRayHit *rh, const float org[3], const float dir[3], float tnear)
{
    memset(rh, 0, sizeof(*rh));
    rh->ray.org_x = org[0], rh->ray.org_y = org[1], rh->ray.org_z = org[2];
    rh->ray.dir_x = dir[0], rh->ray.dir_y = dir[1], rh->ray.dir_z = dir[2];
    rh->ray.tnear = tnear;
    rh->ray.tfar = INFINITY;
    rh->ray.mask = 0xffffffffu;
    rh->hit.geomID = RTC_INVALID_GEOMETRY_ID;
}

static int intersect(const rs_truth_scene *t, struct RTCRayHit *rh)
{
    struct RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    E.rtcIntersect1(t->scn, &ctx, rh);
    return rh->hit.geomID != RTC_INVALID_GEOMETRY_ID;
}

float rs_truth_hit_distance(const rs_truth_scene *t, const float org[3], const float dir[3])
{
    struct RTCRayHit rh;
    ray_init(&rh, org, dir, 0.0f);
    return intersect(t, &rh) ? rh.ray.tfar : -1.0f;
}

/* Whether the light reaches P (offset along the lit side's normal NG). */
static int sees_light(const rs_truth_scene *t, const float p[3], const float ng[3])
{
    struct RTCRayHit rh;
    float o[3];
    for (int c = 0; c < 3; c++)
        o[c] = p[c] + t->eps * ng[c];
    ray_init(&rh, o, t->L, 0.0f);
    struct RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    E.rtcOccluded1(t->scn, &ctx, &rh.ray);
    return rh.ray.tfar >= 0.0f; /* Embree sets tfar = -inf on a hit */
}

/* sRGB-encoded byte to linear (the GPU's sRGB texture decode). */
static float srgb_to_linear(uint8_t b)
{
    float c = (float)b / 255.0f;
    return c <= 0.04045f ? c / 12.92f : powf((c + 0.055f) / 1.055f, 2.4f);
}

/* Bilinear, repeat-wrapped lookup of level 0 (rows bottom-up: v = 0 is row
 * 0), decoded before filtering as the GPU does. */
static void texture_rgb(const rs_texture *tx, float u, float v, float out[3])
{
    const int w = tx->w[0], h = tx->h[0];
    float fx = u * (float)w - 0.5f, fy = v * (float)h - 0.5f;
    float x0 = floorf(fx), y0 = floorf(fy), ax = fx - x0, ay = fy - y0;
    out[0] = out[1] = out[2] = 0.0f;
    for (int k = 0; k < 4; k++) {
        int dx = k & 1, dy = k >> 1;
        long xi = ((long)x0 + dx) % w, yi = ((long)y0 + dy) % h;
        xi += xi < 0 ? w : 0;
        yi += yi < 0 ? h : 0;
        const uint8_t *p = tx->pixels[0] + 4 * ((size_t)yi * w + xi);
        float wt = (dx ? ax : 1 - ax) * (dy ? ay : 1 - ay);
        for (int c = 0; c < 3; c++)
            out[c] += wt * srgb_to_linear(p[c]);
    }
}

/* Albedo of material slot M at UV: kd times its texture (0.8 grey for a
 * slot the scene lacks, as the runtime's material block). */
static void albedo_at(const rs_scene *s, int m, const float uv[2], float out[3])
{
    if (m < 0 || m >= s->n_mats) {
        out[0] = out[1] = out[2] = 0.8f;
        return;
    }
    const rs_material *mt = &s->mats[m];
    float tex[3] = {1, 1, 1};
    if (mt->texture >= 0 && mt->texture < s->n_texs && s->texs[mt->texture].pixels[0])
        texture_rgb(&s->texs[mt->texture], uv[0], uv[1], tex);
    for (int c = 0; c < 3; c++)
        out[c] = mt->kd[c] * tex[c];
}

/* Radiance times pi leaving hit RH towards the ray's origin: rho E_L
 * max(0, n_y.L') V_light, with n_y on the side the light reaches; 0 when
 * that side faces away from the origin (max(0, n_i.r) of the gather). */
static void bounce(const rs_truth_scene *t, const struct RTCRayHit *rh, const float dir[3], float out[3])
{
    out[0] = out[1] = out[2] = 0.0f;
    const uint32_t *tri = t->tri + 3 * rh->hit.primID;
    const rs_vertex *v0 = &t->s->verts[tri[0]], *v1 = &t->s->verts[tri[1]], *v2 = &t->s->verts[tri[2]];
    const float b1 = rh->hit.u, b2 = rh->hit.v, b0 = 1.0f - b1 - b2;
    float n[3], ng[3] = {rh->hit.Ng_x, rh->hit.Ng_y, rh->hit.Ng_z}, uv[2], p[3];
    for (int c = 0; c < 3; c++) {
        n[c] = b0 * v0->normal[c] + b1 * v1->normal[c] + b2 * v2->normal[c];
        p[c] = b0 * v0->pos[c] + b1 * v1->pos[c] + b2 * v2->pos[c];
    }
    for (int c = 0; c < 2; c++)
        uv[c] = b0 * v0->uv[c] + b1 * v1->uv[c] + b2 * v2->uv[c];
    normalize3(n);
    normalize3(ng);
    if (dot3(n, t->L) < 0) /* rsm.frag: the normal faces the light */
        for (int c = 0; c < 3; c++)
            n[c] = -n[c];
    if (dot3(ng, t->L) < 0)
        for (int c = 0; c < 3; c++)
            ng[c] = -ng[c];
    const float cos_l = dot3(n, t->L);
    if (cos_l <= 0 || dot3(n, dir) >= 0 || !sees_light(t, p, ng))
        return;
    float rho[3];
    albedo_at(t->s, t->mat[rh->hit.primID], uv, rho);
    for (int c = 0; c < 3; c++)
        out[c] = rho[c] * t->s->light_color[c] * cos_l;
}

/* ---------------------------------------------------------------- gather */

static uint64_t splitmix64(uint64_t *s)
{
    uint64_t z = (*s += 0x9e3779b97f4a7c15ull);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}

static float uniform01(uint64_t *s)
{
    return (float)((double)(splitmix64(s) >> 11) * (1.0 / 9007199254740992.0));
}

/* A cosine-weighted direction around unit N (Malley: a uniform disk point
 * lifted onto the hemisphere), in a frame built from N alone. */
static void cosine_dir(const float n[3], uint64_t *rng, float out[3])
{
    float a[3] = {0, 0, 0};
    a[fabsf(n[0]) < 0.6f ? 0 : fabsf(n[1]) < 0.6f ? 1 : 2] = 1.0f;
    float t[3] = {a[1] * n[2] - a[2] * n[1], a[2] * n[0] - a[0] * n[2], a[0] * n[1] - a[1] * n[0]};
    normalize3(t);
    float b[3] = {n[1] * t[2] - n[2] * t[1], n[2] * t[0] - n[0] * t[2], n[0] * t[1] - n[1] * t[0]};
    const float u1 = uniform01(rng), u2 = uniform01(rng);
    const float r = sqrtf(u1), phi = 6.2831853f * u2;
    const float lx = r * cosf(phi), ly = r * sinf(phi), lz = sqrtf(fmaxf(0.0f, 1.0f - u1));
    for (int c = 0; c < 3; c++)
        out[c] = lx * t[c] + ly * b[c] + lz * n[c];
    normalize3(out);
}

/* The bounce along one direction: the first hit, or (no visibility) every
 * surface along the ray, at most MAX_LAYERS of them. */
enum { MAX_LAYERS = 64 };
static void trace_dir(const rs_truth_scene *t, const float o[3], const float dir[3], int no_vis, float acc[3])
{
    struct RTCRayHit rh;
    float tnear = 0.0f, e[3];
    for (int layer = 0; layer < MAX_LAYERS; layer++) {
        ray_init(&rh, o, dir, tnear);
        if (!intersect(t, &rh))
            return;
        bounce(t, &rh, dir, e);
        for (int c = 0; c < 3; c++)
            acc[c] += e[c];
        if (!no_vis)
            return;
        tnear = rh.ray.tfar + t->eps;
    }
}

void rs_truth_irradiance(const rs_truth_scene *t, const float x[3], const float n[3], const rs_truth_opts *o,
                         uint64_t stream, float out[3])
{
    assert(o->spp >= 1);
    uint64_t rng = o->seed * 0xd1342543de82ef95ull + stream;
    splitmix64(&rng);
    float org[3], acc[3] = {0, 0, 0}, dir[3];
    for (int c = 0; c < 3; c++)
        org[c] = x[c] + t->eps * n[c];
    for (int j = 0; j < o->spp; j++) {
        cosine_dir(n, &rng, dir);
        trace_dir(t, org, dir, o->no_visibility, acc);
    }
    for (int c = 0; c < 3; c++)
        out[c] = acc[c] / (float)o->spp;
}

/* ---------------------------------------------------------------- metrics */

void rs_truth_compare(const float *est, const float *truth, const unsigned char *mask, long npix,
                      rs_truth_score *out)
{
    double se = 0, st2 = 0, sum_e = 0, sum_t = 0, peak = 0;
    long n = 0;
    for (long i = 0; i < npix; i++) {
        if (!mask[i])
            continue;
        n++;
        for (int c = 0; c < 3; c++) {
            double e = est[3 * i + c], tr = truth[3 * i + c];
            se += (e - tr) * (e - tr);
            st2 += tr * tr;
            sum_e += e;
            sum_t += tr;
            peak = fmax(peak, fabs(tr));
        }
    }
    out->n = n;
    out->rel_l2 = st2 > 0 ? sqrt(se / st2) : (se > 0 ? INFINITY : 0);
    out->bias = sum_t > 0 ? sum_e / sum_t : (sum_e > 0 ? INFINITY : 1);
    double mse = n ? se / (3.0 * (double)n) : 0;
    if (peak <= 0)
        peak = 1;
    out->psnr = mse > 0 ? 10.0 * log10(peak * peak / mse) : INFINITY;
}
