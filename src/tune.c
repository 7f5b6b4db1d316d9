/* tune.c — `rsmc tune`: the cheapest RSM variant for a time budget or a
 * quality target, scored against one ray-traced truth (truth.h).
 *
 *   rsmc tune SCENE [--backend gl|vk] [--size N] [--budget-ms T | --target-db Q]
 *             [--spp N] [--rounds R] [--quick] -o DIR
 *
 * Sweeps rsm.samples x rsm.radius x rsm.weighting (the grid below; every
 * other key at its default, which is the seed preset), generates and runs
 * each variant at N x N (default 256) R times (default 3) in alternating
 * order (forward, backward, ...), two frames a run (run times the second:
 * the first compiles llvmpipe's shaders), takes the median frame time (the
 * sum of the passes' GPU medians of run.json), and scores each variant's E_ind
 * (lighting.indirect) against the truth of the first run's G-buffer (the
 * G-buffer does not depend on these keys). Writes (staged) tune.json,
 * tune.md, pareto.svg (time against error, the front highlighted) and
 * best.ini: the lowest-error variant within --budget-ms (default: the seed
 * preset's measured time), or with --target-db the fastest whose PSNR
 * reaches Q. A budget or target no variant meets is an error (exit 2)
 * naming the fastest (the most accurate) variant. Progress on stderr when
 * it is a terminal. */
#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cjson/cJSON.h>

#include "cli.h"
#include "truth.h"
#include "tune.h"
#include "util.h"

extern char **environ;

#define TUNE_USAGE                                                                                           \
    "usage: rsmc tune SCENE [--backend gl|vk] [--size N] [--budget-ms T | --target-db Q] [--spp N] "        \
    "[--rounds R] [--quick] -o DIR"

/* The grid: the seed preset's values (151, 0.09, paper) are in it. */
static const int GRID_SAMPLES[] = {16, 64, 151, 256};
static const float GRID_RADIUS[] = {0.05f, 0.09f, 0.2f};
static const char *const GRID_WEIGHTING[] = {"paper", "uniform"};
enum {
    N_S = (int)RS_COUNT(GRID_SAMPLES),
    N_R = (int)RS_COUNT(GRID_RADIUS),
    N_WT = (int)RS_COUNT(GRID_WEIGHTING),
    MAX_VARIANTS = N_S * N_R * N_WT,
    MAX_ROUNDS = 15
};

/* ---------------------------------------------------------------- arguments */

static int bad(const char *opt, const char *v, const char *want)
{
    rs_error("tune: %s %s: %s (" TUNE_USAGE ")", opt, v, want);
    return RS_ERR;
}

static int parse_value(tune_args *a, const char *s, const char *v)
{
    long n;
    double d;
    if (!strcmp(s, "-o"))
        a->out = v;
    else if (!strcmp(s, "--backend")) {
        if (strcmp(v, "gl") && strcmp(v, "vk"))
            return bad(s, v, "want gl or vk");
        a->backend = v;
    } else if (!strcmp(s, "--size")) {
        if (rs_parse_long(v, &n) != RS_OK || n < 16 || n > 4096)
            return bad(s, v, "want an integer in 16..4096");
        a->size = (int)n;
    } else if (!strcmp(s, "--spp")) {
        if (rs_parse_long(v, &n) != RS_OK || n < 1 || n > 65536)
            return bad(s, v, "want an integer in 1..65536");
        a->spp = (int)n;
    } else if (!strcmp(s, "--rounds")) {
        if (rs_parse_long(v, &n) != RS_OK || n < 1 || n > MAX_ROUNDS)
            return bad(s, v, "want an integer in 1..15");
        a->rounds = (int)n;
    } else if (rs_parse_double(v, &d) != RS_OK || d <= 0) {
        return bad(s, v, "want a number > 0");
    } else if (!strcmp(s, "--budget-ms")) {
        a->budget_ms = d;
    } else {
        a->target_db = d;
    }
    return RS_OK;
}

int rs_tune_parse_args(int argc, char **argv, tune_args *a)
{
    static const char *const with_value[] = {"-o",    "--backend",   "--size",     "--spp",
                                             "--rounds", "--budget-ms", "--target-db"};
    memset(a, 0, sizeof(*a));
    a->backend = "gl";
    a->size = 256;
    a->spp = 128;
    a->rounds = 3;
    for (int i = 1; i < argc; i++) {
        const char *s = argv[i];
        int known = 0;
        for (size_t k = 0; k < RS_COUNT(with_value); k++)
            known |= !strcmp(s, with_value[k]);
        if (known) {
            if (i + 1 >= argc)
                return bad(s, "", "missing value");
            if (parse_value(a, s, argv[++i]) != RS_OK)
                return RS_ERR;
        } else if (!strcmp(s, "--quick")) {
            a->quick = 1;
        } else if (s[0] == '-' && s[1]) {
            return bad(s, "", "unknown option");
        } else if (!a->scene) {
            a->scene = s;
        } else {
            return bad(s, "", "only one scene");
        }
    }
    if (!a->scene || !a->out) {
        rs_error("tune: want a scene and -o DIR (" TUNE_USAGE ")");
        return RS_ERR;
    }
    if (a->budget_ms > 0 && a->target_db > 0) {
        rs_error("tune: --budget-ms and --target-db: give one (" TUNE_USAGE ")");
        return RS_ERR;
    }
    if (!rs_file_exists(a->scene)) {
        rs_error("%s: scene not found", a->scene);
        return RS_ERR;
    }
    return RS_OK;
}

/* ---------------------------------------------------------------- variants */

/* --quick keeps two sample counts and one radius (the tests' sweep). */
static int in_quick(int s, int r)
{
    return (GRID_SAMPLES[s] == 16 || GRID_SAMPLES[s] == 151) && GRID_RADIUS[r] == 0.09f;
}

void rs_tune_grid(tune_variant *v, int *n, int quick)
{
    *n = 0;
    for (int w = 0; w < N_WT; w++)
        for (int r = 0; r < N_R; r++)
            for (int s = 0; s < N_S; s++) {
                if (quick && !in_quick(s, r))
                    continue;
                tune_variant *t = &v[(*n)++];
                memset(t, 0, sizeof(*t));
                t->samples = GRID_SAMPLES[s];
                t->radius = GRID_RADIUS[r];
                t->weighting = GRID_WEIGHTING[w];
                t->is_seed = t->samples == 151 && t->radius == 0.09f && !strcmp(t->weighting, "paper");
                snprintf(t->name, sizeof(t->name), "n%d-r%g-%s", t->samples, (double)t->radius, t->weighting);
            }
}

/* The variant file: what gen takes, and what best.ini is. */
char *rs_tune_variant_ini(const tune_variant *v, const char *comment)
{
    return rs_sprintf("; %s\n; every other key at its default (the seed preset)\nrsm.samples = %d\n"
                      "rsm.radius = %g\nrsm.weighting = %s\n",
                      comment, v->samples, (double)v->radius, v->weighting);
}

/* ---------------------------------------------------------------- running */

typedef struct tune_ctx {
    const tune_args *a;
    char self[4096]; /* this binary */
    char *work;      /* scratch folder inside the stage (removed before commit) */
    char *log;       /* WORK/log.txt: the children's output */
    tune_variant v[MAX_VARIANTS];
    int n;
    double ms[MAX_VARIANTS][MAX_ROUNDS];
    int progress; /* stderr is a terminal */
    int step, steps;
} tune_ctx;

/* Runs ARGV with its output appended to the log; its exit status, or -1. */
static int spawn_wait(const tune_ctx *c, char *const argv[])
{
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, c->log, O_WRONLY | O_CREAT | O_APPEND, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    pid_t pid;
    int rc = posix_spawn(&pid, argv[0], &fa, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0)
        return -1;
    int st = 0;
    while (waitpid(pid, &st, 0) < 0)
        if (errno != EINTR)
            return -1;
    return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

static void progress(tune_ctx *c, const char *what, const char *name)
{
    c->step++;
    if (c->progress)
        fprintf(stderr, "\rtune: [%3d/%3d] %-5s %-26s", c->step, c->steps, what, name);
}

/* The last lines of the children's log, for a failure message. */
static void log_tail(const tune_ctx *c, char *out, size_t cap)
{
    size_t len = 0;
    char *text = rs_read_file_quiet(c->log, &len);
    out[0] = 0;
    if (!text)
        return;
    while (len > 0 && (text[len - 1] == '\n' || text[len - 1] == '\r'))
        text[--len] = 0;
    const char *nl = strrchr(text, '\n');
    snprintf(out, cap, "%s", nl ? nl + 1 : text);
    free(text);
}

static int child_failed(const tune_ctx *c, const char *what, const tune_variant *v, int rc)
{
    char tail[512];
    log_tail(c, tail, sizeof(tail));
    rs_error("tune: %s of variant %s failed (exit %d): %s", what, v->name, rc, tail);
    return RS_ERR;
}

static char *variant_dir(const tune_ctx *c, int i, const char *leaf)
{
    return rs_sprintf("%s/v%02d/%s", c->work, i, leaf);
}

static int gen_variant(tune_ctx *c, int i)
{
    char *dir = rs_sprintf("%s/v%02d", c->work, i);
    char *ini = variant_dir(c, i, "variant.ini"), *sh = variant_dir(c, i, "shaders");
    char *text = rs_tune_variant_ini(&c->v[i], c->v[i].name);
    int rc = rs_mkdir_p(dir);
    if (rc == RS_OK)
        rc = rs_write_file_atomic(ini, text, strlen(text));
    progress(c, "gen", c->v[i].name);
    if (rc == RS_OK) {
        char *argv[] = {c->self, "gen", ini, "-o", sh, NULL};
        int st = spawn_wait(c, argv);
        rc = st == 0 ? RS_OK : child_failed(c, "gen", &c->v[i], st);
    }
    free(text);
    free(ini);
    free(sh);
    free(dir);
    return rc;
}

/* Sum of the passes' gpu_ms_median in RUN/run.json, or -1. */
static double frame_ms(const char *run)
{
    char *p = rs_path_join(run, "run.json");
    char *text = rs_read_file(p, NULL);
    free(p);
    cJSON *j = text ? cJSON_Parse(text) : NULL;
    free(text);
    const cJSON *passes = j ? cJSON_GetObjectItemCaseSensitive(j, "passes") : NULL, *ps;
    double sum = cJSON_IsArray(passes) ? 0 : -1;
    cJSON_ArrayForEach(ps, passes)
    {
        const cJSON *m = cJSON_GetObjectItemCaseSensitive(ps, "gpu_ms_median");
        sum = cJSON_IsNumber(m) && sum >= 0 ? sum + m->valuedouble : -1;
    }
    cJSON_Delete(j);
    return sum;
}

static int run_variant(tune_ctx *c, int i, int round)
{
    char *sh = variant_dir(c, i, "shaders"), *run = variant_dir(c, i, "run");
    char size[16];
    snprintf(size, sizeof(size), "%d", c->a->size);
    char *argv[] = {c->self, "run", "--shaders", sh, "--backend", (char *)c->a->backend, (char *)c->a->scene,
                    "-W", size, "-H", size, "--frames", "2", "-o", run, NULL}; /* frame 1 warms up (run.json) */
    progress(c, "run", c->v[i].name);
    int st = spawn_wait(c, argv), rc = RS_OK;
    if (st != 0) {
        rc = child_failed(c, "run", &c->v[i], st);
    } else if ((c->ms[i][round] = frame_ms(run)) < 0) {
        rs_error("%s/run.json: passes: no gpu_ms_median to time variant %s", run, c->v[i].name);
        rc = RS_ERR;
    }
    free(sh);
    free(run);
    return rc;
}

static int cmp_double(const void *x, const void *y)
{
    double a = *(const double *)x, b = *(const double *)y;
    return (a > b) - (a < b);
}

static double median(const double *v, int n)
{
    double t[MAX_ROUNDS];
    memcpy(t, v, sizeof(double) * (size_t)n);
    qsort(t, (size_t)n, sizeof(double), cmp_double);
    return n % 2 ? t[n / 2] : 0.5 * (t[n / 2 - 1] + t[n / 2]);
}

/* Every variant once per round, forward then backward (drift in the
 * machine's speed then biases no variant), then medians. */
static int measure(tune_ctx *c)
{
    for (int r = 0; r < c->a->rounds; r++)
        for (int k = 0; k < c->n; k++) {
            const int i = r % 2 ? c->n - 1 - k : k;
            if (run_variant(c, i, r) != RS_OK)
                return RS_ERR;
        }
    for (int i = 0; i < c->n; i++)
        c->v[i].ms = median(c->ms[i], c->a->rounds);
    return RS_OK;
}

static int score(tune_ctx *c, rs_truth_image *truth)
{
    rs_truth_opts o = {.spp = c->a->spp, .seed = 1};
    char *run0 = variant_dir(c, 0, "run");
    progress(c, "truth", "");
    int rc = rs_truth_of_run(run0, &o, truth);
    free(run0);
    for (int i = 0; i < c->n && rc == RS_OK; i++) {
        char *run = variant_dir(c, i, "run");
        rs_truth_score s;
        rc = rs_truth_score_run(run, truth, &s);
        c->v[i].rel_l2 = s.rel_l2;
        c->v[i].bias = s.bias;
        c->v[i].psnr = s.psnr;
        free(run);
    }
    return rc;
}

/* ---------------------------------------------------------------- choice */

void rs_tune_front(tune_variant *v, int n)
{
    for (int i = 0; i < n; i++) {
        v[i].on_front = 1;
        for (int j = 0; j < n && v[i].on_front; j++)
            if (j != i && v[j].ms <= v[i].ms && v[j].rel_l2 <= v[i].rel_l2 &&
                (v[j].ms < v[i].ms || v[j].rel_l2 < v[i].rel_l2))
                v[i].on_front = 0; /* dominated */
    }
}

int rs_tune_pick(const tune_variant *v, int n, double budget_ms, double target_db)
{
    int best = -1;
    for (int i = 0; i < n; i++) {
        if (target_db > 0) {
            if (v[i].psnr >= target_db && (best < 0 || v[i].ms < v[best].ms))
                best = i;
        } else if (v[i].ms <= budget_ms && (best < 0 || v[i].rel_l2 < v[best].rel_l2)) {
            best = i;
        }
    }
    return best;
}

static int extreme(const tune_variant *v, int n, int by_psnr)
{
    int k = 0;
    for (int i = 1; i < n; i++)
        if (by_psnr ? v[i].psnr > v[k].psnr : v[i].ms < v[k].ms)
            k = i;
    return k;
}

static int seed_index(const tune_variant *v, int n)
{
    for (int i = 0; i < n; i++)
        if (v[i].is_seed)
            return i;
    return 0;
}

/* The chosen variant, or an error naming the closest miss. */
static int choose(const tune_ctx *c, double *budget, int *best)
{
    const tune_args *a = c->a;
    *budget = a->budget_ms > 0 ? a->budget_ms : c->v[seed_index(c->v, c->n)].ms;
    *best = rs_tune_pick(c->v, c->n, a->target_db > 0 ? 0 : *budget, a->target_db);
    if (*best >= 0)
        return RS_OK;
    if (a->target_db > 0) {
        const tune_variant *m = &c->v[extreme(c->v, c->n, 1)];
        rs_error("tune: --target-db %g: no variant reaches it; the most accurate, %s, has %.2f dB", a->target_db,
                 m->name, m->psnr);
    } else {
        const tune_variant *f = &c->v[extreme(c->v, c->n, 0)];
        rs_error("tune: --budget-ms %g: no variant meets it; the fastest, %s, takes %.2f ms", *budget, f->name,
                 f->ms);
    }
    return RS_ERR;
}

/* ---------------------------------------------------------------- main */

static int setup(tune_ctx *c, const tune_args *a, const char *tmp)
{
    memset(c, 0, sizeof(*c));
    c->a = a;
    ssize_t len = readlink("/proc/self/exe", c->self, sizeof(c->self) - 1);
    if (len <= 0) {
        rs_error("tune: /proc/self/exe: cannot find this binary (%s)", strerror(errno));
        return RS_ERR;
    }
    c->self[len] = 0;
    c->work = rs_path_join(tmp, "work");
    c->log = rs_path_join(c->work, "log.txt");
    rs_tune_grid(c->v, &c->n, a->quick);
    c->progress = isatty(2);
    c->steps = c->n * (1 + a->rounds) + 1;
    return rs_mkdir_p(c->work);
}

static int tune_in(tune_ctx *c, const char *tmp)
{
    for (int i = 0; i < c->n; i++)
        if (gen_variant(c, i) != RS_OK)
            return RS_ERR;
    if (measure(c) != RS_OK)
        return RS_ERR;
    rs_truth_image truth;
    int rc = score(c, &truth);
    if (c->progress)
        fprintf(stderr, "\r%-60s\r", "");
    double budget = 0;
    int best = -1;
    if (rc == RS_OK) {
        rs_tune_front(c->v, c->n);
        rc = choose(c, &budget, &best);
    }
    if (rc == RS_OK)
        rc = rs_tune_write(tmp, c->a, c->v, c->n, best, seed_index(c->v, c->n), budget, truth.spp);
    if (rc == RS_OK)
        rs_tune_print(stdout, c->v, c->n, best, seed_index(c->v, c->n), budget, c->a);
    rs_truth_image_free(&truth);
    return rc;
}

int tune_main(int argc, char **argv)
{
    tune_args a;
    if (rs_tune_parse_args(argc, argv, &a) != RS_OK)
        return RS_EXIT_BAD_INPUT;
    if (rs_truth_init() != RS_OK) /* before minutes of sweeping, not after */
        return RS_EXIT_BAD_INPUT;
    rs_stage st = {0};
    if (rs_stage_begin(&st, a.out) != RS_OK)
        return RS_EXIT_BAD_INPUT;
    tune_ctx *c = rs_calloc(1, sizeof(*c));
    int rc = setup(c, &a, st.tmp_dir);
    if (rc == RS_OK)
        rc = tune_in(c, st.tmp_dir);
    if (c->work)
        rs_remove_tree(c->work); /* the variants' shaders and runs: scratch */
    free(c->work);
    free(c->log);
    free(c);
    if (rc == RS_OK && rs_stage_commit(&st) == RS_OK)
        return 0;
    if (rc != RS_OK)
        rs_stage_abort(&st);
    return RS_EXIT_BAD_INPUT;
}
