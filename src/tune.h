/* tune.h — `rsmc tune` (src/tune.c): the sweep, the Pareto front and the
 * choice; its outputs (src/tune_out.c). */
#ifndef RSMC_TUNE_H
#define RSMC_TUNE_H

#include <stdio.h>

typedef struct tune_args {
    const char *scene, *out, *backend;
    int size, spp, rounds;
    int quick; /* a 4-variant sweep (tests) */
    double budget_ms, target_db; /* 0 = not given */
} tune_args;

typedef struct tune_variant {
    char name[64]; /* "n64-r0.09-paper" */
    int samples;
    float radius;
    const char *weighting;
    int is_seed;  /* the seed preset's values */
    double ms;    /* median frame time (sum of the passes' GPU medians) */
    double rel_l2, bias, psnr;
    int on_front; /* no other variant is as fast and as accurate, and better in one */
} tune_variant;

int rs_tune_parse_args(int argc, char **argv, tune_args *a);
/* The sweep's variants (at most 64; QUICK: 4). */
void rs_tune_grid(tune_variant *v, int *n, int quick);
/* The variant file gen takes (malloc'd). */
char *rs_tune_variant_ini(const tune_variant *v, const char *comment);
/* Marks the Pareto front of (ms, rel_l2). */
void rs_tune_front(tune_variant *v, int n);
/* The lowest-error variant within BUDGET_MS, or (TARGET_DB > 0) the
 * fastest with PSNR >= TARGET_DB; -1 when none. */
int rs_tune_pick(const tune_variant *v, int n, double budget_ms, double target_db);

/* tune.json, tune.md, pareto.svg and best.ini into DIR. */
int rs_tune_write(const char *dir, const tune_args *a, const tune_variant *v, int n, int best, int seed,
                  double budget, int spp);
/* The table and the choice, on F. */
void rs_tune_print(FILE *f, const tune_variant *v, int n, int best, int seed, double budget,
                   const tune_args *a);

#endif
