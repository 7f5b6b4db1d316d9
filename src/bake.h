/* bake.h — the constant sets a variant bakes into its shaders:
 * Poisson disk sets (RSM gather, PCSS filter, PCSS blocker search),
 * the SSAO kernel and the SSAO noise table. Deterministic for a seed
 * (own PCG32 generator; never libc rand). Values are rounded to float
 * once, so baked literals, the manifest and the CPU reference agree bit for bit.
 */
#ifndef RSMC_BAKE_H
#define RSMC_BAKE_H

#include <stdint.h>
#include <stdio.h>

#include "variant.h"

/* N points in the unit disk with weights and quality figures (SPEC §4). */
typedef struct rs_pointset {
    int n;
    float *xy;                /* 2n: x0 y0 x1 y1 ... , |xi| <= 1 */
    float *w;                 /* n weights (rsm: per rsm.weighting; pcss sets: 1/n) */
    double rho;               /* d_min / d_hex, boundary-corrected relative radius */
    double d_min;             /* smallest pairwise distance */
    double max_r;             /* max |xi| */
    char source[RS_PATH_MAX]; /* "generated" or the CSV path */
    uint32_t seed;            /* generator seed (generated sets; 0 for CSV sets) */
} rs_pointset;

/* Generates exactly N points (1..1024) in the unit disk, seeded; target
 * rho >= 0.70 with max |xi| >= 0.9 for N >= 8. Returns RS_OK.
 * (Points may lie on the rim; sorted by radius, then angle; N = 1 is the
 * centre; weights 1/n; source "generated". N outside 1..1024: RS_ERR.) */
int rs_poisson_generate(int n, uint32_t seed, rs_pointset *out);
/* The same set, always computed: rs_poisson_generate remembers the sets a
 * process made (a sweep asks for the same few once per variant) and hands
 * out copies; this one skips that memo (tests compare the two). */
int rs_poisson_generate_fresh(int n, uint32_t seed, rs_pointset *out);
/* Loads a CSV of "x,y" rows (a header row and '#' comments allowed);
 * checks every point is inside the unit disk. Errors name PATH:LINE. */
int rs_pointset_load_csv(const char *path, rs_pointset *out);
/* Computes rho, d_min, max_r from xy (n < 2: d_min = rho = 0). */
void rs_pointset_figures(rs_pointset *ps);
/* Sets w: RS_WEIGHT_UNIFORM 1/n; RS_WEIGHT_PAPER |xi|^2 / sum |xj|^2. */
void rs_pointset_weights(rs_pointset *ps, rs_weighting weighting);
void rs_pointset_free(rs_pointset *ps);
/* Prints PS as CSV that rs_pointset_load_csv reads back: two '#' comment
 * lines (n, seed or source, rho, d_min, max_r, d_hex), then one "x,y" row
 * per point (rs_fmt_float, exact). Generated sets are sorted by radius,
 * then angle (atan2), then x, then y. */
void rs_pointset_print_csv(const rs_pointset *ps, FILE *f);

/* Everything a variant bakes. */
typedef struct rs_bake {
    rs_pointset rsm;     /* rsm.samples points, weights per rsm.weighting */
    rs_pointset pcss;    /* pcss.samples points */
    rs_pointset blocker; /* pcss.blocker_samples points */
    int kernel_n;        /* ssao.kernel */
    float *kernel;       /* 3 * kernel_n: k_i (SPEC §3), z >= 0, |k_i| <= 1 */
    int noise_m;         /* ssao.noise */
    float *noise;        /* 2 * m * m: unit xy vectors, index (x mod M) + M * (y mod M) */
} rs_bake;

/* Builds all sets for V (CSV files where the variant names them). */
int rs_bake_build(const rs_variant *v, rs_bake *out);
void rs_bake_free(rs_bake *b);
/* Relative radius of N points: c = sqrt(2 pi / (sqrt 3 N)), d_hex = c / (1 - c/2). */
double rs_poisson_dhex(int n);

#endif
