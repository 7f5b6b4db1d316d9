/* truth.h — ray-traced ground truth of the one-bounce diffuse irradiance
 * that the RSM gather estimates (docs/TRUTH.md), with Embree.
 *
 *   E_true(x) = (1/M) sum_j rho(y_j) E_L max(0, n_y . L') V_light(y_j)
 *
 * over M cosine-weighted directions w_j from x around n, y_j the first hit,
 * n_y its shading normal turned to the side the light reaches (as rsm.frag
 * does), counted only where that side faces x (the gather's max(0, n_i.r)).
 * --no-visibility counts every such surface along the ray instead of the
 * first: the integral the RSM gather converges to (no visibility between x
 * and y). Used by `rsmc truth` and `rsmc tune`. */
#ifndef RSMC_TRUTH_H
#define RSMC_TRUTH_H

#include <stdint.h>

#include "scene.h"

typedef struct rs_truth_scene rs_truth_scene; /* Embree BVH of a scene's drawn triangles */

typedef struct rs_truth_opts {
    int spp;           /* M, >= 1 */
    uint64_t seed;     /* with a pixel's stream, the only source of randomness */
    int no_visibility; /* every light-lit surface along a ray, not the first hit */
} rs_truth_opts;

/* Opens Embree (libembree3.so.3, loaded on first use rather than linked:
 * dynlib.h); every function below that traces needs it and calls this
 * itself, so calling it is only a way to fail early. RS_ERR (one line
 * naming the library and its Debian package) when it is missing. */
int rs_truth_init(void);

/* Builds the BVH of S's drawn triangles (the scene keeps owning S, which
 * must outlive the result). RS_ERR (printed) when Embree is missing or
 * fails. */
int rs_truth_build(const rs_scene *s, rs_truth_scene **out);
void rs_truth_free(rs_truth_scene *t);

/* E_true at world position X with unit normal N; STREAM (a pixel index)
 * picks the random sequence, so results do not depend on threads. */
void rs_truth_irradiance(const rs_truth_scene *t, const float x[3], const float n[3], const rs_truth_opts *o,
                         uint64_t stream, float out[3]);

/* Distance to the first hit along the unit DIR from ORG, or -1. */
float rs_truth_hit_distance(const rs_truth_scene *t, const float org[3], const float dir[3]);

/* An estimate against the truth over the pixels of MASK (3 floats a
 * pixel, rgb): relative L2 error, bias = sum(est) / sum(truth) (the mean
 * ratio), PSNR with the truth's maximum as peak. */
typedef struct rs_truth_score {
    double rel_l2, bias, psnr;
    long n; /* pixels scored */
} rs_truth_score;
void rs_truth_compare(const float *est, const float *truth, const unsigned char *mask, long npix,
                      rs_truth_score *out);

/* The truth of a run: its G-buffer's lit pixels (depth < 1, lightpos.w >
 * 0.5), rows top-first as saved. */
typedef struct rs_truth_image {
    int w, h;
    float *e;           /* w * h * 3 */
    unsigned char *lit; /* w * h */
    int spp;
} rs_truth_image;
/* Loads RUN (run.json, gbuffer.exr, the scene it names), checks that the
 * scene did not move since the run, and ray-traces E_true at every lit
 * pixel. Errors: one line, RS_ERR. */
int rs_truth_of_run(const char *run, const rs_truth_opts *o, rs_truth_image *img);
void rs_truth_image_free(rs_truth_image *img);
/* Scores RUN/lighting.exr's indirect attachment against IMG. */
int rs_truth_score_run(const char *run, const rs_truth_image *img, rs_truth_score *out);

#endif
