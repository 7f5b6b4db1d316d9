/* matrix.h — `rsmc matrix`: an equivalence matrix (variants x scenes x
 * backends x modes x sizes) as a Ninja build graph, its job wrapper and its
 * merged results. Internal to src/matrix*.c.
 *
 *   matrix.c          command line, the matrix file (parse, then validate)
 *   matrix_plan.c     the jobs (gen, run, comparisons), shards, plan.json,
 *                     build.ninja
 *   matrix_job.c      `--job`: runs one rsmc command for an edge and records
 *                     its result (content-keyed, so restat prunes), and
 *                     `--store-golden`
 *   matrix_summary.c  `--summarize` / `--merge`: summary.json, junit.xml,
 *                     summary.html
 */
#ifndef RSMC_MATRIX_H
#define RSMC_MATRIX_H

#include <stddef.h>

#include "util.h"

#define MX_NAME 64
#define MX_MAX_VARIANTS 256
#define MX_MAX_SCENES 64
#define MX_MAX_COMPARES 64
#define MX_MAX_BACKENDS 4
#define MX_MAX_SIZES 8
#define MX_MAX_PAIRS 16
#define MX_MAX_ONLY 32

/* the checks a matrix may ask for ([matrix] checks = ...) */
enum { MX_CHECK_PAIRS = 1, MX_CHECK_SAME = 2, MX_CHECK_REF = 4, MX_CHECK_MODES = 8, MX_CHECK_GOLDEN = 16 };

typedef struct mx_variant {
    char name[MX_NAME];
    char *sets;  /* blank-separated key=value words, malloc'd ("" for none) */
    int product; /* 0: only [compare] sections use it */
} mx_variant;

typedef struct mx_scene {
    char name[MX_NAME];
    char *path; /* absolute */
    int w[MX_MAX_SIZES], h[MX_MAX_SIZES], n_sizes;
    char *variants; /* word list, NULL: every product variant */
    int variants_line;
    int product;
} mx_scene;

/* one side of a [compare]: SCENE/VARIANT/MODE/BACKEND */
typedef struct mx_ref {
    int scene, variant, mode, backend;
} mx_ref;

typedef struct mx_compare {
    char name[MX_NAME], row[MX_NAME];
    char a_text[4 * MX_NAME], b_text[4 * MX_NAME];
    int a_line, b_line;
    mx_ref a, b;
    int expect_fail;
    char attachment[MX_NAME]; /* PASS.ATTACHMENT that must be over, "" any */
} mx_compare;

typedef struct mx_matrix {
    char *path;                /* the matrix file as given */
    char *abs_path;            /* absolute */
    char *base;                /* its folder: relative paths inside resolve here */
    char *preset;              /* NULL: none */
    char *sets;                /* for every variant, "" for none */
    char *validate;            /* backends run with --validate */
    char *tolerances, *golden; /* absolute or NULL */
    char backends[MX_MAX_BACKENDS][16];
    int n_backends;
    char modes[2][8];
    int n_modes;
    int w[MX_MAX_SIZES], h[MX_MAX_SIZES], n_sizes;
    int repeat, checks;
    int pairs[MX_MAX_PAIRS][2], n_pairs;
    char *pairs_text; /* validated once the backends are known */
    int pairs_line, validate_line;
    mx_variant variants[MX_MAX_VARIANTS];
    int n_variants;
    mx_scene scenes[MX_MAX_SCENES];
    int n_scenes;
    mx_compare compares[MX_MAX_COMPARES];
    int n_compares;
} mx_matrix;

/* what the command line adds to a matrix */
typedef struct mx_options {
    const char *out;               /* -o DIR */
    int shard, shards;             /* 1-based K of N; 0 0: all */
    const char *update_golden;     /* backends whose runs become the goldens, NULL none */
    const char *only[MX_MAX_ONLY]; /* fnmatch patterns on the job groups */
    int n_only;
    const char *rsmc; /* absolute path of this binary */
} mx_options;

/* matrix.c */
rs_result mx_load(const char *path, mx_matrix *m); /* RS_ERR: one line printed */
void mx_free(mx_matrix *m);
int mx_backend_index(const mx_matrix *m, const char *name); /* -1 if not listed */

/* matrix_plan.c: writes DIR/plan.json and DIR/build.ninja (each only when
 * its text changed, so an unchanged matrix reruns nothing). */
rs_result mx_write_graph(const mx_matrix *m, const mx_options *o);

/* matrix_job.c: `rsmc matrix --job ...` and `--store-golden RUN DEST`;
 * return the exit status. */
int mx_job_main(int argc, char **argv);
int mx_store_golden_main(int argc, char **argv);

/* matrix_summary.c: `--summarize DIR` (the merge edge) and
 * `--merge DIR... -o OUT`; return the exit status. */
int mx_summarize_main(int argc, char **argv);
int mx_merge_main(int argc, char **argv);

/* shared helpers (matrix_job.c) */
/* Writes TEXT to PATH unless PATH already holds exactly TEXT (ninja's restat
 * then sees an unchanged output and skips what depends on it). */
rs_result mx_write_if_changed(const char *path, const char *text);
/* "'s'" quoted for sh when it holds anything but [A-Za-z0-9_./=+:,@%-]. */
void mx_shell_quote(rs_buf *b, const char *s);

#endif
