/* bench.h — what the two halves of `rsmc bench` share: src/bench.c (the
 * command, its children, the generator, size, mode, format, fetch-probe,
 * sample and triangle tables) and src/bench_tab.c (the tables of issues 12
 * and 14: seed vs fast preset, baked vs spec vs dynamic, the gen sweep in
 * baked vs spec mode). Internal to the bench; no other file includes it. */
#ifndef RSMC_BENCH_H
#define RSMC_BENCH_H

#include <cjson/cJSON.h>

#include "manifest.h"
#include "progress.h"
#include "util.h"

enum { BENCH_N_MEASURES = 4, AB_MAX_ROUNDS = 3, TAB_MAX_SCENES = 8 };

/* The sections of the bench, in the order they run (--only names them). */
typedef enum {
    BS_GEN = 1 << 0,       /* gen cold / cached / glslangValidator baseline */
    BS_SWEEP = 1 << 1,     /* gen --sweep, 16 variants, baked vs spec */
    BS_SIZES = 1 << 2,     /* every pass per backend and image size */
    BS_BAKED = 1 << 3,     /* baked vs --mode dynamic on the gather pass */
    BS_FORMATS = 1 << 4,   /* attachments.position rgba32f vs rgba16f */
    BS_PROBES = 1 << 5,    /* fetch and maths in the gather pass */
    BS_SAMPLES = 1 << 6,   /* cost vs rsm.samples and ssao.kernel (not --quick) */
    BS_TRIANGLES = 1 << 7, /* cost vs triangles (not --quick) */
    BS_PRESETS = 1 << 8,   /* --preset seed vs fast, with image metrics */
    BS_MODES = 1 << 9,     /* baked vs spec vs dynamic per pass */
    BS_HAND = 1 << 10,     /* baked and fast vs the hand-written baseline, every scene */
    BS_ALL = (1 << 11) - 1
} bench_section;

typedef struct bench_ctx {
    char self[4096];
    char *dir;  /* output folder: created only when the bench is complete */
    char *work; /* scratch folder beside dir (DIR.work) */
    int failed; /* a child failed: one line printed, no more children run */
    int quick;
    int frames;
    unsigned sections; /* bench_section bits that run */
    cJSON *root;
    cJSON *runs; /* root's "runs" */
    rs_buf md;
    rs_buf devmd; /* device lines, appended to md last */
    long peak_rss_kb;
    double last_cpu_s;       /* user + sys of the last child (wait4) */
    double base_stage_s;     /* the seed variant's glslangValidator baseline, -1 unknown */
    rs_progress progress;    /* one step per rsmc child (gen or run) */
    char *seed, *dyn, *half; /* generated variants */
    int n_passes;            /* the seed variant's passes, in order */
    char passes[RT_MAX_PASSES][32];
    char lit[32]; /* the last pass writing both `color` and `indirect` (the lit image, E_ind); "" none */
    char mpass[BENCH_N_MEASURES][2][32]; /* the passes each measurement times ("" = none) */
} bench_ctx;

/* ---- src/bench.c ---- */
/* gen --preset seed EXTRA.. (--cache CACHE, or --no-cache for NULL) -o OUT;
 * wall seconds (b->last_cpu_s: its CPU seconds), or -1 when it failed. */
double run_gen(bench_ctx *b, const char *out, const char *cache, const char *const *extra);
/* gen into WORK/gen-TAG with the bench's cache; the folder (malloc'd) or NULL. */
char *gen_variant(bench_ctx *b, const char *tag, const char *const *extra);
/* One `rsmc run` into WORK/run-TAG; the parsed run.json or NULL (b->failed).
 * run_once removes the run folder, run_kept leaves it (run_dir names it). */
cJSON *run_once(bench_ctx *b, const char *shaders, const char *backend, const char *scene, int size,
                const char *tag);
cJSON *run_kept(bench_ctx *b, const char *shaders, const char *backend, const char *scene, int size,
                const char *tag);
char *run_dir(const bench_ctx *b, const char *tag);
double pass_ms(const cJSON *run, const char *pass); /* gpu_ms_median of PASS, NAN if none */
double frame_ms(const cJSON *run);                  /* the sum over the passes */
double wall_ms(const cJSON *run);                   /* frame_wall_ms_median, NAN if none */
double median(double *v, int n);                    /* sorts V */
/* Index of the run (of N, NULLs skipped) with the median time of PASS (the
 * whole frame for NULL); -1 if none. */
int median_run(cJSON *const *runs, int n, const char *pass);
void md_run_header(bench_ctx *b, const char *first);
void md_run_row(bench_ctx *b, const char *label, const cJSON *run);
cJSON *json_run_entry(const bench_ctx *b, const cJSON *run, const char *backend, const char *scene, int size,
                      const char *variant);
char *scene_path(const char *name); /* a bundled scene wherever rsmc runs from */

/* ---- src/bench_tab.c ---- */
void bench_gen_sweep(bench_ctx *b);                   /* BS_SWEEP */
void bench_presets(bench_ctx *b);                     /* BS_PRESETS */
void bench_modes(bench_ctx *b);                       /* BS_MODES */
int bench_tab_children(int quick, unsigned sections); /* the rsmc children of the three */
const char *mark(int met);                            /* "met" or "NOT met" */
/* The scenes of the per-scene tables into PATHS (malloc'd, the count
 * returned): cornell, then but for QUICK the INIs of the scenes folder whose
 * model is there and small enough; what was left out and why into WHY. */
int tab_scenes(int quick, char **paths, rs_buf *why);
void free_scenes(char **paths, int n);
void scene_label(const char *path, char *buf, size_t cap); /* the INI's name less ".ini" */
/* A table's JSON head: command, size, rsm_size, frames (3), rounds. */
void tab_json_head(cJSON *j, const char *cmd, int size, int rsm, int rounds);

/* ---- src/bench_hand.c ---- */
void bench_hand(bench_ctx *b);                         /* BS_HAND */
int bench_hand_children(int quick, unsigned sections); /* its rsmc children */

#endif
