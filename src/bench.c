/* bench.c — `rsmc bench`: measured speed of gen and of every pass.
 *
 * The benchmark drives this same executable as child processes (gen, run),
 * exactly as a user would, and reads the figures each run records in its
 * run.json (GPU timer/timestamp queries, medians over --frames after a
 * warm-up frame). Figures: generator cold / cached / 16-variant sweep
 * against glslangValidator run once per stage; per-pass times per backend
 * over image sizes, sample counts and triangle counts, with least-squares
 * fits; baked vs --mode dynamic; peak RSS and attachment bytes.
 * The per-pass tables have one column per pass of the manifest the bench
 * generated (a pass added to the templates shows up with no change here);
 * the figures about particular passes are named in `measures` below.
 * The tables that issues 12 and 14 ask for (seed vs fast preset, baked vs
 * spec vs dynamic, the gen sweep in baked vs spec mode) are in
 * src/bench_tab.c; what the two files share is in src/bench.h. --only
 * LIST runs some sections (bench_section) of the bench.
 * Writes DIR/bench.json and DIR/bench.md and prints where they are.
 */
#define _GNU_SOURCE
#include <cjson/cJSON.h>
#include <dirent.h>
#include <fcntl.h>
#include <math.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "bench.h"
#include "cli.h"
#include "help.h"
#include "manifest.h"
#include "paths.h"
#include "progress.h"
#include "util.h"

extern char **environ;

/* ---------------------------------------------------------- measurements */

typedef enum { M_BAKED_VS_DYNAMIC, M_SWEEP, M_TRIANGLES } measure_kind;

/* The figures that time particular passes rather than every pass: what is
 * varied (a parameter of SPEC §4, the mode, or the scene) and which passes
 * are timed (their times summed): those whose templates use the placeholder
 * USES (the manifest's "placeholders"), or with USES NULL those that draw
 * the scene. No pass is named here: the manifest says which passes these
 * are. A measurement no pass of the manifest matches is skipped with a note
 * in bench.md. */
typedef struct bench_measure {
    measure_kind kind;
    const char *param;
    const char *uses;
    const char *vals[4]; /* M_SWEEP: the values, also swept by gen --sweep */
} bench_measure;

static const bench_measure measures[] = {
    {M_BAKED_VS_DYNAMIC, "--mode dynamic", "RSM_POINTS", {0}},
    {M_SWEEP, "rsm.samples", "RSM_SAMPLES", {"16", "64", "151", "400"}},
    {M_SWEEP, "ssao.kernel", "SSAO_KERNEL_SIZE", {"8", "16", "48", "128"}},
    {M_TRIANGLES, "triangles", NULL, {0}},
};
enum { SWEEP_VALS = 4, N_MEASURES = (int)RS_COUNT(measures) };
_Static_assert((int)N_MEASURES == (int)BENCH_N_MEASURES,
               "bench.h: BENCH_N_MEASURES is the count of measures");

/* ---------------------------------------------------------------- children */

/* Runs ARGV (NULL-terminated) with stdout/stderr to LOG; returns exit status
 * (-1 on spawn failure) and the wall time in *secs. */
static int spawn_wait(bench_ctx *b, char *const argv[], const char *log, double *secs)
{
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, 1, log, O_WRONLY | O_CREAT | O_APPEND, 0644);
    posix_spawn_file_actions_adddup2(&fa, 1, 2);
    pid_t pid;
    double t0 = rs_now();
    int rc = posix_spawnp(&pid, argv[0], &fa, NULL, argv, environ);
    posix_spawn_file_actions_destroy(&fa);
    if (rc != 0)
        return -1;
    int st = 0;
    struct rusage ru;
    if (wait4(pid, &st, 0, &ru) < 0)
        return -1;
    if (secs)
        *secs = rs_now() - t0;
    b->last_cpu_s = (double)ru.ru_utime.tv_sec + 1e-6 * (double)ru.ru_utime.tv_usec +
                    (double)ru.ru_stime.tv_sec + 1e-6 * (double)ru.ru_stime.tv_usec;
    if (ru.ru_maxrss > b->peak_rss_kb)
        b->peak_rss_kb = ru.ru_maxrss;
    if (!strcmp(argv[0], b->self))
        rs_progress_step(&b->progress);
    return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

static char *log_path(bench_ctx *b)
{
    return rs_path_join(b->work, "bench.log");
}

/* The line of a child's output that says why it failed: its first error
 * line ("rsmc: ..." but not a warning), else its first non-blank line, with
 * the "rsmc: " prefix dropped. Malloc'd. */
static char *first_error_line(const char *text)
{
    const char *pick = NULL;
    int pick_len = 0;
    for (const char *q = text; *q;) {
        const char *e = strchr(q, '\n');
        int n = e ? (int)(e - q) : (int)strlen(q);
        int len = n;
        while (len && (q[len - 1] == '\r' || q[len - 1] == ' '))
            len--;
        int is_err = len > 6 && !strncmp(q, "rsmc: ", 6) && strncmp(q, "rsmc: warning: ", 15);
        if (len && (is_err || !pick)) {
            pick = q;
            pick_len = len;
        }
        if (is_err || !e)
            break;
        q = e + 1;
    }
    if (!pick)
        return rs_strdup("(no output)");
    if (pick_len > 6 && !strncmp(pick, "rsmc: ", 6)) {
        pick += 6;
        pick_len -= 6;
    }
    return rs_sprintf("%.*s", pick_len > 400 ? 400 : pick_len, pick);
}

/* Ends the bench after a failed child: ONE line with the command, its exit
 * status, WHY (or the first error line of what it wrote to the log from
 * offset FROM on) and the log, which stays (bench_free keeps it). */
static void child_failed(bench_ctx *b, char *const argv[], int rc, long from, const char *why)
{
    rs_buf cmd = {0};
    for (int i = 0; argv[i]; i++)
        rs_buf_printf(&cmd, "%s%s", i ? " " : "", argv[i]);
    char *log = log_path(b);
    char *reason = NULL;
    if (!why) {
        char *text = rs_read_file_quiet(log, NULL);
        size_t len = text ? strlen(text) : 0;
        reason = first_error_line(text && (size_t)from <= len ? text + from : "");
        free(text);
    }
    if (why)
        rs_error("bench: '%s': %s; log: %s", cmd.data, why, log);
    else if (rc < 0)
        rs_error("bench: cannot start '%s'; log: %s", cmd.data, log);
    else
        rs_error("bench: '%s' failed (exit %d): %s; log: %s", cmd.data, rc, reason, log);
    b->failed = 1;
    free(reason);
    free(log);
    rs_buf_free(&cmd);
}

/* Runs ARGV with its output appended to the bench log; any failure ends the
 * bench (child_failed), as a table of a failed run would be a lie. Returns
 * the exit status (-1: not started, or an earlier child failed). */
static int run_child(bench_ctx *b, char *const argv[], double *secs)
{
    if (b->failed)
        return -1;
    char *log = log_path(b);
    struct stat st;
    long from = stat(log, &st) == 0 ? (long)st.st_size : 0;
    int rc = spawn_wait(b, argv, log, secs);
    free(log);
    if (rc != 0)
        child_failed(b, argv, rc, from, NULL);
    return rc;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

double median(double *v, int n)
{
    if (n <= 0)
        return 0;
    qsort(v, (size_t)n, sizeof *v, cmp_double);
    return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* Least squares y = a + b x; returns relative RMS residual. */
static double fit_line(const double *x, const double *y, int n, double *a, double *bb)
{
    double sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (int i = 0; i < n; i++) {
        sx += x[i];
        sy += y[i];
        sxx += x[i] * x[i];
        sxy += x[i] * y[i];
    }
    double den = n * sxx - sx * sx;
    *bb = den != 0 ? (n * sxy - sx * sy) / den : 0;
    *a = (sy - *bb * sx) / (n ? n : 1);
    double ss = 0, my = sy / (n ? n : 1);
    for (int i = 0; i < n; i++) {
        double r = y[i] - (*a + *bb * x[i]);
        ss += r * r;
    }
    return n && my != 0 ? sqrt(ss / n) / fabs(my) : 0;
}

double run_gen(bench_ctx *b, const char *out, const char *cache, const char *const *extra)
{
    char *argv[64];
    int n = 0;
    argv[n++] = b->self;
    argv[n++] = "gen";
    argv[n++] = "--preset";
    argv[n++] = "seed";
    for (; extra && *extra && n < 56; extra++)
        argv[n++] = (char *)*extra;
    if (cache) {
        argv[n++] = "--cache";
        argv[n++] = (char *)cache;
    } else {
        argv[n++] = "--no-cache";
    }
    argv[n++] = "-o";
    argv[n++] = (char *)out;
    argv[n] = NULL;
    double s = -1;
    return run_child(b, argv, &s) == 0 ? s : -1;
}

/* The Vulkan flavour of a GLSL file, as a Makefile's sed step would make it
 * (gl_VertexID is gl_VertexIndex in Vulkan GLSL), written to DST. */
static void write_vk_flavour(const char *src, const char *dst)
{
    char *text = rs_read_file_quiet(src, NULL);
    if (!text)
        return;
    rs_buf vt = {0};
    for (const char *q = text; *q;) {
        const char *hit = strstr(q, "gl_VertexID");
        if (!hit) {
            rs_buf_puts(&vt, q);
            break;
        }
        rs_buf_append(&vt, q, (size_t)(hit - q));
        rs_buf_puts(&vt, "gl_VertexIndex");
        q = hit + strlen("gl_VertexID");
    }
    FILE *f = fopen(dst, "wb");
    if (f) {
        fwrite(vt.data ? vt.data : "", 1, vt.len, f);
        fclose(f);
    }
    rs_buf_free(&vt);
    free(text);
}

/* One stage of the baseline: sed, both compiles, both validations; returns
 * seconds or -1 when a tool fails. */
static double baseline_stage(bench_ctx *b, const char *shaders, const char *pass, const char *stage)
{
    char *src = rs_sprintf("%s/glsl/%s.%s", shaders, pass, stage);
    char *vk = rs_sprintf("%s/base-%s.%s.vk.spv", b->work, pass, stage);
    char *gl = rs_sprintf("%s/base-%s.%s.gl.spv", b->work, pass, stage);
    char *vsrc = rs_sprintf("%s/base-%s.%s", b->work, pass, stage);
    double total = rs_now();
    write_vk_flavour(src, vsrc);
    total = rs_now() - total;
    char *a1[] = {"glslangValidator", "-V", "--target-env", "vulkan1.1", vsrc, "-o", vk, NULL};
    char *a2[] = {"glslangValidator", "-G", src, "-o", gl, NULL};
    char *a3[] = {"spirv-val", "--target-env", "vulkan1.1", vk, NULL};
    char *a4[] = {"spirv-val", "--target-env", "opengl4.5", gl, NULL};
    char *const *all[] = {a1, a2, a3, a4};
    for (int k = 0; k < 4; k++) {
        double t = 0;
        if (run_child(b, all[k], &t) != 0) { /* a baseline that fails is no baseline */
            total = -1;
            break;
        }
        total += t;
    }
    free(vsrc);
    free(src);
    free(vk);
    free(gl);
    return total;
}

/* Compiles every emitted GLSL stage with glslangValidator, one process per
 * stage and target, as a Makefile would (the baseline). */
static double run_baseline(bench_ctx *b, const char *shaders)
{
    static const char *stages[] = {"vert", "frag"};
    double total = 0;
    for (int p = 0; p < b->n_passes && total >= 0; p++)
        for (size_t s = 0; s < RS_COUNT(stages) && total >= 0; s++) {
            double t = baseline_stage(b, shaders, b->passes[p], stages[s]);
            total = t < 0 ? -1 : total + t;
        }
    return total;
}

char *run_dir(const bench_ctx *b, const char *tag)
{
    return rs_sprintf("%s/run-%s", b->work, tag);
}

/* One `rsmc run` into run_dir(TAG), which stays; returns the parsed
 * run.json (caller deletes), or NULL when it failed (the bench then ends:
 * b->failed). */
cJSON *run_kept(bench_ctx *b, const char *shaders, const char *backend, const char *scene, int size,
                const char *tag)
{
    char *out = run_dir(b, tag);
    char ws[16], fr[16];
    snprintf(ws, sizeof ws, "%d", size);
    snprintf(fr, sizeof fr, "%d", b->frames);
    char *argv[] = {b->self,
                    "run",
                    "--shaders",
                    (char *)shaders,
                    "--backend",
                    (char *)backend,
                    (char *)scene,
                    "-W",
                    ws,
                    "-H",
                    ws,
                    "--frames",
                    fr,
                    "-o",
                    out,
                    NULL};
    cJSON *j = NULL;
    if (run_child(b, argv, NULL) == 0) {
        char *p = rs_path_join(out, "run.json");
        char *txt = rs_read_file_quiet(p, NULL);
        j = txt ? cJSON_Parse(txt) : NULL;
        if (!j)
            child_failed(b, argv, 0, 0, "its run.json is missing or not JSON");
        free(txt);
        free(p);
    }
    free(out);
    return j;
}

/* run_kept without the run folder. */
cJSON *run_once(bench_ctx *b, const char *shaders, const char *backend, const char *scene, int size,
                const char *tag)
{
    cJSON *j = run_kept(b, shaders, backend, scene, size, tag);
    char *out = run_dir(b, tag);
    rs_remove_tree(out);
    free(out);
    return j;
}

double pass_ms(const cJSON *run, const char *pass)
{
    const cJSON *p;
    cJSON_ArrayForEach(p, cJSON_GetObjectItem(run, "passes"))
    {
        const cJSON *n = cJSON_GetObjectItem(p, "name");
        if (cJSON_IsString(n) && !strcmp(n->valuestring, pass))
            return cJSON_GetNumberValue(cJSON_GetObjectItem(p, "gpu_ms_median"));
    }
    return NAN;
}

double frame_ms(const cJSON *run)
{
    double t = 0;
    const cJSON *p;
    cJSON_ArrayForEach(p, cJSON_GetObjectItem(run, "passes")) t +=
        cJSON_GetNumberValue(cJSON_GetObjectItem(p, "gpu_ms_median"));
    return t;
}

double wall_ms(const cJSON *run)
{
    const cJSON *w = cJSON_GetObjectItem(run, "frame_wall_ms_median");
    return cJSON_IsNumber(w) ? w->valuedouble : NAN;
}

/* The pass list of the variant in SHADERS (its manifest), for the columns of
 * every per-pass table. */
static int load_passes(bench_ctx *b, const char *shaders)
{
    rt_manifest m;
    if (rt_manifest_load(shaders, &m) != RS_OK)
        return RS_ERR;
    b->n_passes = m.n_passes;
    b->lit[0] = '\0';
    for (int i = 0; i < m.n_passes; i++) {
        snprintf(b->passes[i], sizeof b->passes[i], "%s", m.passes[i].name);
        int has = 0;
        for (int o = 0; o < m.passes[i].n_outputs; o++)
            has |= (!strcmp(m.passes[i].outputs[o].name, "color") ? 1 : 0) |
                   (!strcmp(m.passes[i].outputs[o].name, "indirect") ? 2 : 0);
        if (has == 3)
            snprintf(b->lit, sizeof b->lit, "%s", m.passes[i].name);
    }
    for (int k = 0; k < N_MEASURES; k++) {
        int n = 0;
        for (int i = 0; i < m.n_passes && n < 2; i++) {
            const rt_pass_desc *p = &m.passes[i];
            if (measures[k].uses ? rt_pass_uses(p, measures[k].uses) : p->draw != RT_DRAW_FULLSCREEN)
                snprintf(b->mpass[k][n++], sizeof b->mpass[k][0], "%s", p->name);
        }
    }
    rt_manifest_free(&m);
    return RS_OK;
}

/* Pass I (0 or 1) that measurement M times, or NULL. */
static const char *mpass(const bench_ctx *b, const bench_measure *m, int i)
{
    const char *p = b->mpass[m - measures][i];
    return p[0] ? p : NULL;
}

/* What M would time, for a note: "the passes using @X@" or "the scene passes". */
static void measure_what(const bench_measure *m, char *buf, size_t cap)
{
    if (m->uses)
        snprintf(buf, cap, "a pass whose templates use @%s@", m->uses);
    else
        snprintf(buf, cap, "a pass that draws the scene");
}

/* Whether M has no pass to time, with a note in bench.md then. */
static int measure_missing(bench_ctx *b, const bench_measure *m)
{
    if (mpass(b, m, 0))
        return 0;
    char what[96];
    measure_what(m, what, sizeof what);
    rs_buf_printf(&b->md, "(%s skipped: the manifest of %s has no %s)\n\n", m->param, b->seed, what);
    return 1;
}

static const bench_measure *measure_of(measure_kind k)
{
    for (size_t i = 0; i < RS_COUNT(measures); i++)
        if (measures[i].kind == k)
            return &measures[i];
    return NULL;
}

/* The summed time of M's passes in RUN. */
static double measure_ms(const bench_ctx *b, const bench_measure *m, const cJSON *run)
{
    double t = pass_ms(run, mpass(b, m, 0));
    return mpass(b, m, 1) ? t + pass_ms(run, mpass(b, m, 1)) : t;
}

int median_run(cJSON *const *runs, int n, const char *pass)
{
    int idx[8], m = 0;
    double t[8];
    for (int i = 0; i < n && m < 8; i++)
        if (runs[i]) {
            t[m] = pass ? pass_ms(runs[i], pass) : frame_ms(runs[i]);
            idx[m++] = i;
        }
    for (int i = 1; i < m; i++) /* insertion sort by the time */
        for (int j = i; j > 0 && t[j] < t[j - 1]; j--) {
            double tt = t[j];
            t[j] = t[j - 1];
            t[j - 1] = tt;
            int k = idx[j];
            idx[j] = idx[j - 1];
            idx[j - 1] = k;
        }
    return m ? idx[(m - 1) / 2] : -1;
}

/* ROUNDS alternating runs of variants A and B on one backend (so that a
 * change in load falls on both), into ra[] and rb[]. */
static void ab_runs(bench_ctx *b, const char *sh_a, const char *sh_b, const char *tag_a, const char *tag_b,
                    const char *backend, const char *scene, int size, int rounds, cJSON **ra, cJSON **rb)
{
    for (int k = 0; k < rounds; k++) {
        char t1[96], t2[96];
        snprintf(t1, sizeof t1, "%s-%s-%d", backend, tag_a, k);
        snprintf(t2, sizeof t2, "%s-%s-%d", backend, tag_b, k);
        ra[k] = run_once(b, sh_a, backend, scene, size, t1);
        rb[k] = run_once(b, sh_b, backend, scene, size, t2);
    }
}

static void ab_free(cJSON **ra, cJSON **rb, int rounds)
{
    for (int k = 0; k < rounds; k++) {
        cJSON_Delete(ra[k]);
        cJSON_Delete(rb[k]);
    }
}

/* ------------------------------------------------------------ table rows */

void md_run_row(bench_ctx *b, const char *label, const cJSON *run)
{
    rs_buf_printf(&b->md, "| %s |", label);
    for (int i = 0; i < b->n_passes; i++)
        rs_buf_printf(&b->md, " %.2f |", run ? pass_ms(run, b->passes[i]) : NAN);
    rs_buf_printf(&b->md, " %.2f | %.2f |\n", run ? frame_ms(run) : NAN, run ? wall_ms(run) : NAN);
}

void md_run_header(bench_ctx *b, const char *first)
{
    rs_buf_printf(&b->md, "| %s |", first);
    for (int i = 0; i < b->n_passes; i++)
        rs_buf_printf(&b->md, " %s |", b->passes[i]);
    rs_buf_puts(&b->md, " frame | wall |\n|---|");
    for (int i = 0; i <= b->n_passes + 1; i++)
        rs_buf_puts(&b->md, "---:|");
    rs_buf_puts(&b->md, "\n");
}

/* A row of a per-pass table with TEXT in the first cell and VALUE (already
 * formatted) in the column of pass AT (NULL: none); the other cells empty. */
static void md_note_row(bench_ctx *b, const char *text, const char *at, const char *value)
{
    rs_buf_printf(&b->md, "| %s |", text);
    for (int i = 0; i < b->n_passes; i++) {
        if (at && !strcmp(b->passes[i], at))
            rs_buf_printf(&b->md, " %s |", value);
        else
            rs_buf_puts(&b->md, " |");
    }
    rs_buf_puts(&b->md, " | |\n");
}

cJSON *json_run_entry(const bench_ctx *b, const cJSON *run, const char *backend, const char *scene, int size,
                      const char *variant)
{
    cJSON *e = cJSON_CreateObject();
    cJSON_AddStringToObject(e, "backend", backend);
    cJSON_AddStringToObject(e, "scene", scene);
    cJSON_AddNumberToObject(e, "size", size);
    cJSON_AddStringToObject(e, "variant", variant);
    cJSON *p = cJSON_AddObjectToObject(e, "pass_ms_median");
    for (int i = 0; i < b->n_passes; i++)
        cJSON_AddNumberToObject(p, b->passes[i], run ? pass_ms(run, b->passes[i]) : -1);
    cJSON_AddNumberToObject(e, "frame_ms", run ? frame_ms(run) : -1);
    double w = run ? wall_ms(run) : NAN;
    cJSON_AddNumberToObject(e, "frame_wall_ms", isnan(w) ? -1 : w);
    if (run) {
        const cJSON *tri = cJSON_GetObjectItem(run, "triangles");
        cJSON_AddNumberToObject(e, "triangles", cJSON_GetNumberValue(tri));
        const cJSON *r = cJSON_GetObjectItem(run, "renderer");
        if (cJSON_IsString(r))
            cJSON_AddStringToObject(e, "renderer", r->valuestring);
        const cJSON *ab = cJSON_GetObjectItem(run, "attachment_bytes");
        if (ab)
            cJSON_AddNumberToObject(e, "attachment_bytes", cJSON_GetNumberValue(ab));
    }
    return e;
}

/* The bundled scene NAME (a path inside the scenes folder) wherever rsmc is
 * run from or installed (src/paths.h). */
char *scene_path(const char *name)
{
    char *p = NULL;
    return rs_scene_find(name, &p) == RS_OK ? p : rs_strdup(name);
}

/* ------------------------------------------------------------ generator */

/* The seed variant only, when the generator is not timed (--only). */
static int bench_gen_seed(bench_ctx *b)
{
    char *out = rs_path_join(b->work, "gen-seed");
    if (run_gen(b, out, NULL, NULL) < 0 || load_passes(b, out) != RS_OK) {
        free(out);
        return RS_ERR;
    }
    b->seed = out;
    return RS_OK;
}

/* Cold, cached and baseline timings of gen on the seed variant, which stays
 * in b->seed for the runs (b->base_stage_s: the baseline, for the sweep). */
static int bench_gen(bench_ctx *b)
{
    b->base_stage_s = -1;
    if (!(b->sections & BS_GEN))
        return bench_gen_seed(b);
    cJSON *g = cJSON_AddObjectToObject(b->root, "generator");
    int reps = b->quick ? 1 : 5;
    double cold[8], warm[8], base[8];
    char *out = rs_path_join(b->work, "gen-seed");
    char *cache = rs_path_join(b->work, "cache");
    int rc = RS_ERR;
    for (int i = 0; i < reps; i++)
        if ((cold[i] = run_gen(b, out, NULL, NULL)) < 0)
            goto done;
    if (load_passes(b, out) != RS_OK || run_gen(b, out, cache, NULL) < 0) /* fill the cache */
        goto done;
    for (int i = 0; i < reps; i++)
        if ((warm[i] = run_gen(b, out, cache, NULL)) < 0)
            goto done;
    int have_base = 1;
    for (int i = 0; i < reps && have_base; i++)
        if ((base[i] = run_baseline(b, out)) < 0)
            have_base = 0;
    double mc = median(cold, reps), mw = median(warm, reps), mb = have_base ? median(base, reps) : -1;
    cJSON_AddNumberToObject(g, "cold_s", mc);
    cJSON_AddNumberToObject(g, "cached_s", mw);
    cJSON_AddNumberToObject(g, "glslangValidator_per_stage_s", mb);
    b->base_stage_s = mb;
    rs_buf_printf(
        &b->md,
        "## Generator (seed variant: %d passes x 2 stages, GLSL + Vulkan SPIR-V + GL SPIR-V, validated)\n\n"
        "| what | seconds (median of %d) |\n|---|---:|\n"
        "| rsmc gen, cold (--no-cache) | %.3f |\n| rsmc gen, cached | %.3f |\n"
        "| glslangValidator once per stage and target + spirv-val (baseline) | %.3f |\n\n",
        b->n_passes, reps, mc, mw, mb);
    if (b->failed)
        goto done;
    b->seed = out;
    out = NULL;
    rc = RS_OK;
done:
    free(out);
    free(cache);
    return rc;
}

char *gen_variant(bench_ctx *b, const char *tag, const char *const *extra)
{
    char *out = rs_sprintf("%s/gen-%s", b->work, tag);
    char *cache = rs_path_join(b->work, "cache");
    double s = run_gen(b, out, cache, extra);
    free(cache);
    if (s < 0) {
        free(out);
        return NULL;
    }
    return out;
}

/* ------------------------------------------------------------ tables */

static const char *const backends[] = {"gl", "vk", "gl-spirv"};
enum { N_BACKENDS = (int)RS_COUNT(backends), MAX_SIZES = 4 };

/* The device strings of backend BE, as its first run's run.json records them. */
static void note_device(bench_ctx *b, int be, const cJSON *r)
{
    static const char *keys[] = {"api", "renderer", "version", "driver_name", "driver_info"};
    cJSON *dj = cJSON_CreateObject();
    rs_buf_printf(&b->devmd, "Device (%s):", backends[be]);
    for (size_t k = 0; k < RS_COUNT(keys); k++) {
        const cJSON *v = cJSON_GetObjectItem(r, keys[k]);
        if (cJSON_IsString(v) && v->valuestring[0]) {
            cJSON_AddStringToObject(dj, keys[k], v->valuestring);
            rs_buf_printf(&b->devmd, " %s;", v->valuestring);
        }
    }
    rs_buf_puts(&b->devmd, "\n\n");
    if (!cJSON_GetObjectItem(b->root, "devices"))
        cJSON_AddObjectToObject(b->root, "devices");
    cJSON_AddItemToObject(cJSON_GetObjectItem(b->root, "devices"), backends[be], dj);
}

/* frame_ms = a + b * pixels over the sizes of one backend. */
static void size_fit(bench_ctx *b, cJSON *fits, int be, const double *px, const double *ms, int np)
{
    if (np < 2)
        return;
    double a, k, res = fit_line(px, ms, np, &a, &k);
    cJSON *f = cJSON_CreateObject();
    cJSON_AddStringToObject(f, "backend", backends[be]);
    cJSON_AddStringToObject(f, "model", "frame_ms = a + b * pixels");
    cJSON_AddNumberToObject(f, "a", a);
    cJSON_AddNumberToObject(f, "b_per_megapixel", k * 1e6);
    cJSON_AddNumberToObject(f, "relative_rms_residual", res);
    cJSON_AddItemToArray(fits, f);
    char text[160];
    snprintf(text, sizeof text, "fit %s: %.2f ms + %.2f ms/Mpixel (residual %.1f%%)", backends[be], a,
             k * 1e6, res * 100);
    md_note_row(b, text, NULL, NULL);
}

/* 1. Every pass per backend and image size. */
static void bench_sizes(bench_ctx *b, const char *cornell)
{
    static const int sizes_full[] = {256, 512, 1024, 1536}, sizes_quick[] = {64};
    const int *sizes = b->quick ? sizes_quick : sizes_full, nsizes = b->quick ? 1 : MAX_SIZES;
    rs_buf_puts(&b->md, "## Per pass by backend and image size (Cornell box, seed variant)\n\n");
    md_run_header(b, "backend, size");
    /* Sizes outer, backends inner, so that a change in the machine's load
     * falls on every backend alike; the table is then written per backend. */
    cJSON *size_runs[N_BACKENDS][MAX_SIZES];
    for (int s = 0; s < nsizes; s++)
        for (int be = 0; be < N_BACKENDS; be++) {
            char tag[64];
            snprintf(tag, sizeof tag, "%s-%d", backends[be], sizes[s]);
            size_runs[be][s] = run_once(b, b->seed, backends[be], cornell, sizes[s], tag);
        }
    cJSON *fits = cJSON_AddArrayToObject(b->root, "fit_pixels");
    for (int be = 0; be < N_BACKENDS; be++) {
        double px[MAX_SIZES], ms[MAX_SIZES];
        int np = 0, noted = 0;
        for (int s = 0; s < nsizes; s++) {
            cJSON *r = size_runs[be][s];
            if (r && !noted++)
                note_device(b, be, r);
            char label[64];
            snprintf(label, sizeof label, "%s %dx%d", backends[be], sizes[s], sizes[s]);
            md_run_row(b, label, r);
            cJSON_AddItemToArray(b->runs,
                                 json_run_entry(b, r, backends[be], "cornell-box", sizes[s], "seed"));
            if (r) {
                px[np] = (double)sizes[s] * sizes[s];
                ms[np++] = frame_ms(r);
            }
            cJSON_Delete(r);
        }
        size_fit(b, fits, be, px, ms, np);
    }
    rs_buf_puts(&b->md, "\n");
}

/* 2. Baked vs --mode dynamic, on the pass the measurement names. */
static void bench_baked(bench_ctx *b, const char *cornell, int sz, int rounds)
{
    const bench_measure *m = measure_of(M_BAKED_VS_DYNAMIC);
    const char *pass = mpass(b, m, 0) ? mpass(b, m, 0) : "-";
    /* Alternating baked/dynamic runs per backend; each row is the run with
     * the median time of the pass of its mode, so one load spike on this
     * shared machine cannot decide the ratio. */
    rs_buf_printf(&b->md,
                  "## Baked vs --mode dynamic (%dx%d, Cornell box; %d alternating runs each, the run with "
                  "the median %s time)\n\n",
                  sz, sz, rounds, pass);
    cJSON *bvd = cJSON_AddArrayToObject(b->root, "baked_vs_dynamic");
    if (measure_missing(b, m))
        return;
    md_run_header(b, "backend, mode");
    for (int be = 0; be < N_BACKENDS; be++) {
        cJSON *rb[AB_MAX_ROUNDS] = {0}, *rd[AB_MAX_ROUNDS] = {0};
        ab_runs(b, b->seed, b->dyn, "baked", "dyn", backends[be], cornell, sz, rounds, rb, rd);
        int i1 = median_run(rb, rounds, pass), i2 = median_run(rd, rounds, pass);
        cJSON *r1 = i1 >= 0 ? rb[i1] : NULL, *r2 = i2 >= 0 ? rd[i2] : NULL;
        char l1[64], l2[64];
        snprintf(l1, sizeof l1, "%s baked", backends[be]);
        snprintf(l2, sizeof l2, "%s dynamic", backends[be]);
        md_run_row(b, l1, r1);
        md_run_row(b, l2, r2);
        cJSON *e = cJSON_CreateObject();
        cJSON_AddStringToObject(e, "backend", backends[be]);
        cJSON *sp = cJSON_AddObjectToObject(e, "speedup_dynamic_over_baked");
        for (int i = 0; i < b->n_passes; i++)
            cJSON_AddNumberToObject(sp, b->passes[i],
                                    r1 && r2 ? pass_ms(r2, b->passes[i]) / pass_ms(r1, b->passes[i]) : -1);
        cJSON_AddItemToArray(bvd, e);
        if (r1 && r2) {
            char text[320], val[32];
            snprintf(text, sizeof text, "%s speed-up of baked %s", backends[be], pass);
            snprintf(val, sizeof val, "%.2fx", pass_ms(r2, pass) / pass_ms(r1, pass));
            md_note_row(b, text, pass, val);
        }
        ab_free(rb, rd, rounds);
    }
    rs_buf_puts(&b->md, "\n");
}

/* 2b. Attachment formats: position rgba32f (default) vs rgba16f, whole frame. */
static void bench_formats(bench_ctx *b, const char *cornell, int sz, int rounds)
{
    rs_buf_printf(&b->md,
                  "## attachments.position rgba32f vs rgba16f (%dx%d, Cornell box; %d alternating runs each, "
                  "the run with the median frame time; error: docs/PERF.md)\n\n",
                  sz, sz, rounds);
    md_run_header(b, "backend, position format");
    cJSON *afj = cJSON_AddArrayToObject(b->root, "attachment_formats");
    for (int be = 0; b->half && be < 2; be++) { /* gl, vk */
        cJSON *r32[AB_MAX_ROUNDS] = {0}, *r16[AB_MAX_ROUNDS] = {0};
        ab_runs(b, b->seed, b->half, "pos32", "pos16", backends[be], cornell, sz, rounds, r32, r16);
        int i1 = median_run(r32, rounds, NULL), i2 = median_run(r16, rounds, NULL);
        const cJSON *runs2[2] = {i1 >= 0 ? r32[i1] : NULL, i2 >= 0 ? r16[i2] : NULL};
        const char *fmt[2] = {"rgba32f", "rgba16f"};
        for (int f = 0; f < 2; f++) {
            char label[64];
            const cJSON *ab = runs2[f] ? cJSON_GetObjectItem(runs2[f], "attachment_bytes") : NULL;
            snprintf(label, sizeof label, "%s %s (%.1f MB of attachments)", backends[be], fmt[f],
                     ab ? cJSON_GetNumberValue(ab) / 1e6 : -1.0);
            md_run_row(b, label, runs2[f]);
            char variant[64];
            snprintf(variant, sizeof variant, "seed, attachments.position=%s", fmt[f]);
            cJSON_AddItemToArray(afj, json_run_entry(b, runs2[f], backends[be], "cornell-box", sz, variant));
        }
        ab_free(r32, r16, rounds);
    }
    rs_buf_puts(&b->md, "\n");
}

/* One value V of sweep M: its own variant, one run on gl and vk; the times
 * of M's pass into ms[2]. */
static void sweep_value(bench_ctx *b, const bench_measure *m, int v, const char *cornell, double ms[2])
{
    char set[64], tag[64];
    snprintf(set, sizeof set, "%s=%s", m->param, m->vals[v]);
    snprintf(tag, sizeof tag, "%s-%s", m->param, m->vals[v]);
    const char *extra[] = {"--set", set, NULL};
    char *sh = gen_variant(b, tag, extra);
    ms[0] = ms[1] = NAN;
    for (int be = 0; be < 2 && sh; be++) {
        char t2[96];
        snprintf(t2, sizeof t2, "%s-%s", tag, backends[be]);
        cJSON *r = run_once(b, sh, backends[be], cornell, 512, t2);
        ms[be] = r ? measure_ms(b, m, r) : NAN;
        cJSON_Delete(r);
    }
    free(sh);
}

static void bench_sweep(bench_ctx *b, const bench_measure *m, const char *cornell, cJSON *sj)
{
    double xs[SWEEP_VALS], ys[2][SWEEP_VALS];
    for (int v = 0; v < SWEEP_VALS; v++) {
        double ms[2];
        sweep_value(b, m, v, cornell, ms);
        xs[v] = atof(m->vals[v]);
        ys[0][v] = ms[0];
        ys[1][v] = ms[1];
        rs_buf_printf(&b->md, "| %s | %s | %.2f | %.2f |\n", m->param, m->vals[v], ms[0], ms[1]);
        cJSON *e = cJSON_CreateObject();
        cJSON_AddStringToObject(e, "key", m->param);
        cJSON_AddNumberToObject(e, "value", xs[v]);
        cJSON_AddNumberToObject(e, "gl_ms", ms[0]);
        cJSON_AddNumberToObject(e, "vk_ms", ms[1]);
        cJSON_AddItemToArray(sj, e);
    }
    for (int be = 0; be < 2; be++) {
        double a, k, res = fit_line(xs, ys[be], SWEEP_VALS, &a, &k);
        rs_buf_printf(&b->md, "| fit %s %s | %.3f ms + %.4f ms/sample | residual %.1f%% | |\n", backends[be],
                      m->param, a, k, res * 100);
    }
}

/* 3. The cost of each swept parameter on its pass, gl and vk. */
static void bench_samples(bench_ctx *b, const char *cornell)
{
    rs_buf_puts(&b->md, "## Cost vs");
    int first = 1;
    for (size_t i = 0; i < RS_COUNT(measures); i++)
        if (measures[i].kind == M_SWEEP) {
            rs_buf_printf(&b->md, "%s %s (%s pass)", first ? "" : " and", measures[i].param,
                          mpass(b, &measures[i], 0) ? mpass(b, &measures[i], 0) : "no");
            first = 0;
        }
    rs_buf_puts(&b->md,
                ", 512x512, gl and vk\n\n| parameter | value | gl ms | vk ms |\n|---|---:|---:|---:|\n");
    cJSON *sj = cJSON_AddArrayToObject(b->root, "samples");
    for (size_t i = 0; i < RS_COUNT(measures); i++) {
        const bench_measure *m = &measures[i];
        if (m->kind != M_SWEEP)
            continue;
        if (!mpass(b, m, 0)) { /* a table row, as the note would break the table */
            char what[96];
            measure_what(m, what, sizeof what);
            rs_buf_printf(&b->md, "| %s | skipped: the manifest has no %s | | |\n", m->param, what);
            continue;
        }
        bench_sweep(b, m, cornell, sj);
    }
    rs_buf_puts(&b->md, "\n");
}

/* 4. The scene passes' cost against the triangle count. */
static void bench_triangles(bench_ctx *b)
{
    static const char *scenes[] = {"cornell-box/cornell.ini", "bunny.ini", "bunny-144k.ini",
                                   "conference.ini"};
    const bench_measure *m = measure_of(M_TRIANGLES);
    rs_buf_puts(&b->md, "## Cost vs triangles (512x512, seed variant)\n\n");
    const int fit = !measure_missing(b, m);
    md_run_header(b, "scene, backend");
    for (int be = 0; be < 2; be++) {
        double tx[RS_COUNT(scenes)], ty[RS_COUNT(scenes)];
        int nt = 0;
        for (size_t s = 0; s < RS_COUNT(scenes); s++) {
            char *sp = scene_path(scenes[s]);
            char tag[64];
            snprintf(tag, sizeof tag, "tri-%zu-%s", s, backends[be]);
            cJSON *r = run_once(b, b->seed, backends[be], sp, 512, tag);
            char label[128];
            snprintf(label, sizeof label, "%s (%.0f tris) %s", scenes[s],
                     r ? cJSON_GetNumberValue(cJSON_GetObjectItem(r, "triangles")) : 0.0, backends[be]);
            md_run_row(b, label, r);
            cJSON_AddItemToArray(b->runs, json_run_entry(b, r, backends[be], scenes[s], 512, "seed"));
            if (r && fit) {
                tx[nt] = cJSON_GetNumberValue(cJSON_GetObjectItem(r, "triangles"));
                ty[nt++] = measure_ms(b, m, r);
            }
            cJSON_Delete(r);
            free(sp);
        }
        if (nt >= 2) {
            double a, k, res = fit_line(tx, ty, nt, &a, &k);
            char text[160];
            snprintf(text, sizeof text, "fit %s (%s%s%s): %.2f ms + %.3f ms/100K tris (residual %.1f%%)",
                     backends[be], mpass(b, m, 0), mpass(b, m, 1) ? "+" : "",
                     mpass(b, m, 1) ? mpass(b, m, 1) : "", a, k * 1e5, res * 100);
            md_note_row(b, text, NULL, NULL);
        }
    }
    rs_buf_puts(&b->md, "\n");
}

/* 5. Fetch and maths in the pass that gathers the RSM. Probe variants of
 * the templates, each with the gather loop body rewritten (the same loop,
 * addresses and everything around it), timed alternating with the real
 * variant: real - fetch_only is the shading maths, fetch_only - no_fetch
 * the RSM fetches, no_fetch the rest of the pass. The probes are copies of
 * the template folder made here: the templates themselves stay untouched. */

/* The gather loop body as the templates have it today, matched exactly: a
 * template that no longer has it fails the bench (probe_rewrite) rather
 * than time a probe that measures something else. */
static const char gather_body[] =
    "        vec3 xi = texture(rsm_position, si).xyz;\n"
    "        vec3 ni = texture(rsm_normal, si).xyz;\n"
    "        vec3 phi = texture(rsm_flux, si).rgb;\n"
    "        vec3 r = x - xi;\n"
    "        float d2 = max(dot(r, r), dmin2);\n"
    "        sum += RSM_WEIGHTS[i] * phi * max(0.0, dot(ni, r)) * max(0.0, dot(n, "
    "-r)) / (d2 * d2);\n";

#define PROBE_MARK "// rsmc bench fetch probe: "

typedef struct fetch_probe {
    const char *tag, *label;
    const char *body; /* NULL: the real variant (gather_body) */
} fetch_probe;

/* Each probe keeps what it fetches live (summed into the result) so that
 * the compiler cannot drop the fetches the probe is meant to time. */
static const fetch_probe fetch_probes[] = {
    {"real", "as the templates have it: position + normal + flux, shading maths", NULL},
    {"fetch_only", "the same three fetches, maths removed",
     "        " PROBE_MARK "fetch_only\n"
     "        vec3 xi = texture(rsm_position, si).xyz;\n"
     "        vec3 ni = texture(rsm_normal, si).xyz;\n"
     "        vec3 phi = texture(rsm_flux, si).rgb;\n"
     "        sum += xi + ni + phi;\n"},
    {"flux_only", "flux only (one fetch)",
     "        " PROBE_MARK "flux_only\n"
     "        sum += texture(rsm_flux, si).rgb;\n"},
    {"no_fetch", "no RSM fetch (loop, addresses, shadow and G-buffer fetches remain)",
     "        " PROBE_MARK "no_fetch\n"
     "        sum += vec3(si.xyy);\n"},
};
enum { N_PROBES = (int)RS_COUNT(fetch_probes) };

/* The template folder gen uses: RSMC_TEMPLATES, else the bundled one. */
static char *templates_dir(void)
{
    const char *env = getenv("RSMC_TEMPLATES");
    return env && *env ? rs_strdup(env) : rs_data_dir("templates", "common.glsl");
}

/* TEXT with every occurrence of FROM replaced by TO, into OUT; returns the
 * number of occurrences. */
static int replace_all(const char *text, const char *from, const char *to, rs_buf *out)
{
    int n = 0;
    size_t fl = strlen(from);
    for (const char *q = text;;) {
        const char *hit = strstr(q, from);
        if (!hit) {
            rs_buf_puts(out, q);
            return n;
        }
        rs_buf_append(out, q, (size_t)(hit - q));
        rs_buf_puts(out, to);
        q = hit + fl;
        n++;
    }
}

/* Copies the plain files of folder SRC into DST (created) with the gather
 * loop body replaced by BODY; returns how many times it was replaced (-1:
 * a file could not be read or written). */
static int probe_copy(const char *src, const char *dst, const char *body)
{
    DIR *d = opendir(src);
    if (!d || rs_mkdir_p(dst) != RS_OK) {
        if (d)
            closedir(d);
        return -1;
    }
    int hits = 0;
    struct dirent *de;
    while (hits >= 0 && (de = readdir(d)) != NULL) {
        char *sp = rs_path_join(src, de->d_name), *dp = rs_path_join(dst, de->d_name);
        size_t len = 0;
        char *text = de->d_name[0] != '.' && !rs_is_dir(sp) ? rs_read_file_quiet(sp, &len) : NULL;
        if (text) {
            rs_buf out = {0};
            hits += replace_all(text, gather_body, body, &out);
            if (rs_write_file_atomic(dp, out.data ? out.data : "", out.len) != RS_OK)
                hits = -1;
            rs_buf_free(&out);
        }
        free(text);
        free(sp);
        free(dp);
    }
    closedir(d);
    return hits;
}

/* gen --preset seed of the probe P from the templates in TDIR (the variant
 * folder, malloc'd), or NULL with the bench failed. */
static char *probe_gen(bench_ctx *b, const fetch_probe *p, const char *tdir)
{
    char *tpl = rs_sprintf("%s/probe-%s", b->work, p->tag);
    char *sh = NULL;
    int hits = probe_copy(tdir, tpl, p->body);
    if (hits != 1) {
        rs_error("bench: fetch probe %s: the RSM gather loop body (gather_body in src/bench.c) occurs %d "
                 "times in the templates of %s, not once: the templates changed; update the probes",
                 p->tag, hits, tdir);
        b->failed = 1;
    } else {
        char *old = getenv("RSMC_TEMPLATES") ? rs_strdup(getenv("RSMC_TEMPLATES")) : NULL;
        setenv("RSMC_TEMPLATES", tpl, 1);
        char tag[64];
        snprintf(tag, sizeof tag, "probe-%s", p->tag);
        sh = gen_variant(b, tag, NULL);
        if (old)
            setenv("RSMC_TEMPLATES", old, 1);
        else
            unsetenv("RSMC_TEMPLATES");
        free(old);
    }
    free(tpl);
    return sh;
}

/* The bytes of one texel of every input of pass P that BODY fetches
 * (texture(SAMPLER, ...) or texelFetch(SAMPLER, ...), SAMPLER an input of
 * P), summed. */
static double probe_fetch_bytes(const rt_manifest *m, const rt_pass_desc *p, const char *body)
{
    static const char *const calls[] = {"texture(", "texelFetch("};
    double sum = 0;
    for (size_t c = 0; c < RS_COUNT(calls); c++)
        for (const char *q = strstr(body, calls[c]); q; q = strstr(q + 1, calls[c])) {
            const char *name = q + strlen(calls[c]), *end = strchr(name, ',');
            for (int i = 0; end && i < p->n_inputs; i++) {
                const rt_input_desc *in = &p->inputs[i];
                if (strlen(in->sampler) == (size_t)(end - name) &&
                    !strncmp(in->sampler, name, (size_t)(end - name)))
                    sum += rt_format_bytes(m->passes[in->pass].outputs[in->attachment].format);
            }
        }
    return sum;
}

/* The passes of the manifest in SH whose fragment shaders hold the probe
 * marker of P (those the rewrite reached, by what they hold, not by name:
 * with the gather in an included file every pass that includes it) into
 * PASSES, joined by '+'; the RSM bytes fetched per pixel (rsm.samples x the
 * bytes of every input BODY fetches, the first such pass) into *BYTES.
 * RS_ERR with the bench failed when no pass has the marker. */
static int probe_pass(bench_ctx *b, const char *sh, const fetch_probe *p, const char *body, char *passes,
                      size_t cap, double *bytes)
{
    rt_manifest m;
    if (rt_manifest_load(sh, &m) != RS_OK) {
        b->failed = 1;
        return RS_ERR;
    }
    char mark[96], samples[32] = "0";
    snprintf(mark, sizeof mark, PROBE_MARK "%s\n", p->tag);
    rs_variant_value_text(&m.params, "rsm.samples", samples, sizeof samples);
    int found = -1;
    size_t len = 0;
    passes[0] = '\0';
    for (int i = 0; i < m.n_passes; i++)
        if (m.passes[i].frag.glsl && strstr(m.passes[i].frag.glsl, p->body ? mark : gather_body)) {
            if (found < 0)
                found = i;
            len += (size_t)snprintf(passes + len, len < cap ? cap - len : 0, "%s%s", len ? "+" : "",
                                    m.passes[i].name);
        }
    if (found >= 0) {
        *bytes = atof(samples) * probe_fetch_bytes(&m, &m.passes[found], body);
    } else {
        rs_error("bench: fetch probe %s: no pass of %s has the %s (gather_body in src/bench.c): the "
                 "templates changed; update the probes",
                 p->tag, sh, p->body ? "rewritten gather loop" : "RSM gather loop body the probes rewrite");
        b->failed = 1;
    }
    rt_manifest_free(&m);
    return found >= 0 ? RS_OK : RS_ERR;
}

/* The summed time in RUN of the '+'-joined PASSES. */
static double passes_ms(const cJSON *run, const char *passes)
{
    char buf[128], *w[8];
    snprintf(buf, sizeof buf, "%s", passes);
    int n = rs_split_words(buf, "+", w, 8);
    double t = 0;
    for (int i = 0; i < n && i < 8; i++)
        t += pass_ms(run, w[i]);
    return t;
}

typedef struct probe_set {
    char *sh[N_PROBES]; /* the variants; [0] is b->seed (not owned) */
    char pass[128];     /* the passes the gather loop is in, '+'-joined */
    double bytes[N_PROBES];
} probe_set;

/* Generates every probe and checks that each rewrite reached one pass, the
 * same one. RS_ERR with the bench failed otherwise. */
static int probe_setup(bench_ctx *b, probe_set *ps)
{
    char *tdir = templates_dir();
    int rc = tdir ? RS_OK : RS_ERR;
    for (int i = 0; i < N_PROBES && rc == RS_OK; i++) {
        const fetch_probe *p = &fetch_probes[i];
        char pass[128] = "";
        ps->sh[i] = p->body ? probe_gen(b, p, tdir) : b->seed;
        if (!ps->sh[i] || probe_pass(b, ps->sh[i], p, p->body ? p->body : gather_body, pass, sizeof pass,
                                     &ps->bytes[i]) != RS_OK)
            rc = RS_ERR;
        else if (i && strcmp(pass, ps->pass)) {
            rs_error("bench: fetch probe %s rewrote pass %s, the real gather is in %s", p->tag, pass,
                     ps->pass);
            rc = RS_ERR;
        }
        if (rc == RS_OK && !i)
            snprintf(ps->pass, sizeof ps->pass, "%s", pass);
    }
    if (!tdir)
        rs_error("bench: fetch probes: no template folder (set RSMC_TEMPLATES)");
    if (rc != RS_OK)
        b->failed = 1;
    free(tdir);
    return rc;
}

static void probe_free(probe_set *ps)
{
    for (int i = 1; i < N_PROBES; i++)
        free(ps->sh[i]);
}

/* ROUNDS rounds of one run of every probe in turn (so that a change in the
 * load falls on all of them); the median time of the gather pass of each
 * into MS. */
static void probe_time(bench_ctx *b, const probe_set *ps, const char *backend, const char *scene, int size,
                       int rounds, double ms[N_PROBES])
{
    double t[N_PROBES][AB_MAX_ROUNDS];
    for (int k = 0; k < rounds; k++)
        for (int i = 0; i < N_PROBES; i++) {
            char tag[96];
            snprintf(tag, sizeof tag, "%s-probe-%s-%d", backend, fetch_probes[i].tag, k);
            cJSON *r = run_once(b, ps->sh[i], backend, scene, size, tag);
            t[i][k] = r ? passes_ms(r, ps->pass) : NAN;
            cJSON_Delete(r);
        }
    for (int i = 0; i < N_PROBES; i++)
        ms[i] = median(t[i], rounds);
}

/* The rows and the split of one backend: maths = real - fetch_only, fetch =
 * fetch_only - no_fetch, rest = no_fetch (the probes' order). */
static void probe_report(bench_ctx *b, const probe_set *ps, const char *backend, const double ms[N_PROBES],
                         cJSON *bj)
{
    cJSON *e = cJSON_AddObjectToObject(bj, backend);
    cJSON *rows = cJSON_AddArrayToObject(e, "probes");
    for (int i = 0; i < N_PROBES; i++) {
        rs_buf_printf(&b->md, "| %s | %s | %.2f | %.0f |\n", backend, fetch_probes[i].label, ms[i],
                      ps->bytes[i]);
        cJSON *r = cJSON_CreateObject();
        cJSON_AddStringToObject(r, "probe", fetch_probes[i].tag);
        cJSON_AddNumberToObject(r, "ms", ms[i]);
        cJSON_AddNumberToObject(r, "rsm_bytes_per_pixel", ps->bytes[i]);
        cJSON_AddItemToArray(rows, r);
    }
    double maths = ms[0] - ms[1], fetch = ms[1] - ms[N_PROBES - 1], rest = ms[N_PROBES - 1];
    cJSON_AddNumberToObject(e, "maths_ms", maths);
    cJSON_AddNumberToObject(e, "fetch_ms", fetch);
    cJSON_AddNumberToObject(e, "rest_ms", rest);
    rs_buf_printf(&b->md, "| %s split | maths %.2f ms, RSM fetch %.2f ms, rest %.2f ms (of %.2f) | | |\n",
                  backend, maths, fetch, rest, ms[0]);
}

static void bench_fetch_probes(bench_ctx *b, const char *cornell, int sz, int rounds)
{
    probe_set ps;
    memset(&ps, 0, sizeof ps);
    if (probe_setup(b, &ps) != RS_OK) {
        probe_free(&ps);
        return;
    }
    rs_buf_printf(
        &b->md,
        "## Fetch and maths in the %s pass (%dx%d, Cornell box; the RSM gather loop body "
        "rewritten; %d alternating rounds, medians)\n\n"
        "| backend | gather loop body | %s ms | RSM bytes fetched per pixel |\n|---|---|---:|---:|\n",
        ps.pass, sz, sz, rounds, ps.pass);
    cJSON *fj = cJSON_AddObjectToObject(b->root, "fetch_probes");
    cJSON_AddStringToObject(fj, "pass", ps.pass);
    cJSON_AddStringToObject(fj, "scene", "cornell-box");
    cJSON_AddNumberToObject(fj, "size", sz);
    cJSON_AddNumberToObject(fj, "rounds", rounds);
    cJSON *bj = cJSON_AddObjectToObject(fj, "backends");
    for (int be = 0; be < 2 && !b->failed; be++) { /* gl, vk */
        double ms[N_PROBES];
        probe_time(b, &ps, backends[be], cornell, sz, rounds, ms);
        if (!b->failed)
            probe_report(b, &ps, backends[be], ms, bj);
    }
    rs_buf_puts(&b->md,
                "\nRSM bytes per pixel: rsm.samples x the texel bytes of the attachments the loop body "
                "fetches (manifest formats), every sample inside the RSM.\n\n");
    probe_free(&ps);
}

/* The rsmc children bench_fetch_probes starts: a gen per probe, then every
 * variant on gl and vk per round (for the progress line). */
static int fetch_probe_children(int rounds)
{
    return (N_PROBES - 1) + 2 * N_PROBES * rounds;
}

/* ------------------------------------------------------------ command */

typedef struct bench_args {
    int quick, quiet, gen_only;
    unsigned sections; /* bench_section bits */
    const char *only;  /* --only LIST, checked after the other arguments */
    const char *dir;
} bench_args;

/* The --only names of the sections, in bench_section bit order. */
static const char *const section_names[] = {"gen",     "sweep",     "sizes",   "baked", "formats", "probes",
                                            "samples", "triangles", "presets", "modes", "hand"};
_Static_assert(RS_COUNT(section_names) == 11 && (BS_ALL >> 10) == 1, "one name per bench_section bit");

/* --only LIST: comma-separated section names into *bits; an unknown or
 * empty name is one line naming it and the known names. */
static int parse_only(const char *list, unsigned *bits)
{
    *bits = 0;
    for (const char *q = list;;) {
        size_t n = strcspn(q, ",");
        size_t k = 0;
        while (k < RS_COUNT(section_names) &&
               !(strlen(section_names[k]) == n && !strncmp(q, section_names[k], n)))
            k++;
        if (k == RS_COUNT(section_names)) {
            rs_buf known = {0};
            for (size_t i = 0; i < RS_COUNT(section_names); i++)
                rs_buf_printf(&known, "%s%s", i ? ", " : "", section_names[i]);
            rs_error("bench: --only: unknown section '%.*s' (known: %s)", (int)n, q, known.data);
            rs_buf_free(&known);
            return RS_ERR;
        }
        *bits |= 1u << k;
        if (!q[n])
            return RS_OK;
        q += n + 1;
    }
}

static int parse_args(int argc, char **argv, bench_args *a)
{
    a->quick = a->quiet = a->gen_only = 0;
    a->sections = BS_ALL;
    a->only = NULL;
    a->dir = "build/bench";
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--quick"))
            a->quick = 1;
        else if (!strcmp(argv[i], "--gen-only")) {
            a->gen_only = 1; /* the later of --gen-only and --only wins */
            a->only = NULL;
        } else if (!strcmp(argv[i], "--only") && i + 1 < argc) {
            a->only = argv[++i];
            a->gen_only = 0;
        } else if (!strcmp(argv[i], "--quiet"))
            a->quiet = 1;
        else if (!strcmp(argv[i], "-o") && i + 1 < argc)
            a->dir = argv[++i];
        else {
            rs_error("bench: unknown argument '%s' (usage: %s)", argv[i], rs_help_synopsis("bench"));
            return RS_ERR;
        }
    }
    if (a->only && parse_only(a->only, &a->sections) != RS_OK)
        return RS_ERR;
    if (a->gen_only) /* as before --only: the generator, and but for --quick its sweep */
        a->sections = a->quick ? BS_GEN : BS_GEN | BS_SWEEP;
    if (a->quick) /* no quick form: the sample and triangle sweeps */
        a->sections &= ~(unsigned)(BS_SAMPLES | BS_TRIANGLES);
    return RS_OK;
}

/* How many rsmc children the bench will start, for the progress line's
 * "n/N": the counts of bench_gen and bench_runs. An estimate only (a skipped
 * measurement starts fewer; the line raises N if it runs over). */
static int planned_children(const bench_args *a)
{
    const unsigned s = a->sections;
    int reps = a->quick ? 1 : 5, rounds = a->quick ? 1 : AB_MAX_ROUNDS, sizes = a->quick ? 1 : MAX_SIZES;
    int n = s & BS_GEN ? reps + 1 + reps : 1; /* cold, fill, cached; or the seed variant alone */
    n += s & BS_SIZES ? sizes * N_BACKENDS : 0;
    n += s & BS_BAKED ? 1 + N_BACKENDS * 2 * rounds : 0; /* the dynamic variant, its runs */
    n += s & BS_FORMATS ? 1 + 2 * 2 * rounds : 0;        /* the rgba16f variant, gl and vk */
    n += s & BS_PROBES ? fetch_probe_children(rounds) : 0;
    if (s & BS_SAMPLES) {
        int sweeps = 0;
        for (int i = 0; i < N_MEASURES; i++)
            sweeps += measures[i].kind == M_SWEEP;
        n += sweeps * SWEEP_VALS * 3; /* gen + gl + vk per value */
    }
    n += s & BS_TRIANGLES ? 2 * 4 : 0;
    return n + bench_tab_children(a->quick, s) + bench_hand_children(a->quick, s);
}

/* Own executable, output and scratch folders, the JSON root and the
 * bench.md preamble. */
static int bench_init(bench_ctx *b, const bench_args *a)
{
    ssize_t n = readlink("/proc/self/exe", b->self, sizeof b->self - 1);
    if (n <= 0) {
        rs_error("bench: cannot find own executable");
        return RS_ERR;
    }
    b->self[n] = 0;
    b->quick = a->quick;
    b->sections = a->sections;
    b->frames = b->quick ? 5 : 7;
    b->dir = rs_strdup(a->dir);
    size_t n_dir = strlen(b->dir);
    while (n_dir > 1 && b->dir[n_dir - 1] == '/')
        b->dir[--n_dir] = '\0';
    /* beside DIR, not in it: a failed bench leaves DIR as it was */
    b->work = rs_sprintf("%s.work", b->dir);
    rs_remove_tree(b->work);
    if (rs_mkdir_p(b->work) != RS_OK)
        return RS_ERR;
    b->root = cJSON_CreateObject();
    cJSON_AddStringToObject(b->root, "rsmc_version", RS_VERSION);
    cJSON_AddNumberToObject(b->root, "cores", (double)sysconf(_SC_NPROCESSORS_ONLN));
    cJSON_AddBoolToObject(b->root, "quick", b->quick);
    cJSON_AddNumberToObject(b->root, "frames_per_run", b->frames);
    rs_buf_printf(&b->md,
                  "# rsmc bench%s\n\nMachine: %ld cores. Every per-pass figure is the median of %d frames "
                  "after one warm-up frame (GPU timer queries / timestamps), in milliseconds.\n\n",
                  b->quick ? " --quick" : "", sysconf(_SC_NPROCESSORS_ONLN), b->frames);
    return RS_OK;
}

/* The wall time of section BIT, started at T0, into bench.json's
 * "section_seconds" (bench_write lists them in bench.md). */
static void section_done(bench_ctx *b, unsigned bit, double t0)
{
    cJSON *sj = cJSON_GetObjectItem(b->root, "section_seconds");
    if (!sj)
        sj = cJSON_AddObjectToObject(b->root, "section_seconds");
    for (size_t k = 0; k < RS_COUNT(section_names); k++)
        if (bit == 1u << k)
            cJSON_AddNumberToObject(sj, section_names[k], rs_now() - t0);
}

/* CALL, when b->sections has BIT, timed by section_done. */
#define RUN_SECTION(b, bit, call)                                                                            \
    do {                                                                                                     \
        if ((b)->sections & (bit)) {                                                                         \
            double t0_ = rs_now();                                                                           \
            call;                                                                                            \
            section_done(b, bit, t0_);                                                                       \
        }                                                                                                    \
    } while (0)

/* The runs: the dynamic and rgba16f-position variants where a section
 * needs them, then every table of b->sections. */
static int bench_runs(bench_ctx *b)
{
    static const char *const dyn_args[] = {"--mode", "dynamic", NULL};
    static const char *const half_args[] = {"--set", "attachments.position=rgba16f", NULL};
    const unsigned s = b->sections;
    if (((s & BS_BAKED) && !(b->dyn = gen_variant(b, "dynamic", dyn_args))) ||
        ((s & BS_FORMATS) && !(b->half = gen_variant(b, "position-rgba16f", half_args))))
        return RS_ERR;
    b->runs = cJSON_AddArrayToObject(b->root, "runs");
    char *cornell = scene_path("cornell-box/cornell.ini");
    const int sz = b->quick ? 64 : 512, rounds = b->quick ? 1 : AB_MAX_ROUNDS;
    RUN_SECTION(b, BS_SIZES, bench_sizes(b, cornell));
    RUN_SECTION(b, BS_BAKED, bench_baked(b, cornell, sz, rounds));
    RUN_SECTION(b, BS_FORMATS, bench_formats(b, cornell, sz, rounds));
    RUN_SECTION(b, BS_PROBES, bench_fetch_probes(b, cornell, sz, rounds));
    RUN_SECTION(b, BS_SAMPLES, bench_samples(b, cornell));
    RUN_SECTION(b, BS_TRIANGLES, bench_triangles(b));
    free(cornell);
    RUN_SECTION(b, BS_PRESETS, bench_presets(b));
    RUN_SECTION(b, BS_MODES, bench_modes(b));
    RUN_SECTION(b, BS_HAND, bench_hand(b));
    cJSON_AddNumberToObject(b->root, "peak_rss_kb", (double)b->peak_rss_kb);
    return b->failed ? RS_ERR : RS_OK;
}

static int bench_write(bench_ctx *b)
{
    if (b->devmd.data)
        rs_buf_puts(&b->md, b->devmd.data);
    rs_buf_printf(&b->md, "Peak RSS of any child process: %.1f MiB.\n", b->peak_rss_kb / 1024.0);
    const cJSON *secs = cJSON_GetObjectItem(b->root, "section_seconds"), *sec;
    if (secs) {
        rs_buf_puts(&b->md, "Wall time per section:");
        cJSON_ArrayForEach(sec, secs)
        {
            rs_buf_printf(&b->md, "%s %s %.0f s", sec == secs->child ? "" : ",", sec->string,
                          sec->valuedouble);
        }
        rs_buf_puts(&b->md, ".\n");
    }
    if (rs_mkdir_p(b->dir) != RS_OK)
        return RS_ERR;
    char *jp = rs_path_join(b->dir, "bench.json"), *mp = rs_path_join(b->dir, "bench.md");
    char *txt = cJSON_Print(b->root);
    int rc = rs_write_file_atomic(jp, txt, strlen(txt)) == RS_OK &&
                     rs_write_file_atomic(mp, b->md.data, b->md.len) == RS_OK
                 ? RS_OK
                 : RS_ERR;
    free(txt);
    if (rc == RS_OK)
        printf("bench: wrote %s and %s\n", jp, mp);
    free(jp);
    free(mp);
    return rc;
}

/* Everything in the scratch folder but bench.log, which the error line of
 * a failed bench names. */
static void keep_only_log(const char *work)
{
    DIR *d = opendir(work);
    if (!d)
        return;
    struct dirent *de;
    while ((de = readdir(d)) != NULL) {
        if (!strcmp(de->d_name, ".") || !strcmp(de->d_name, "..") || !strcmp(de->d_name, "bench.log"))
            continue;
        char *p = rs_path_join(work, de->d_name);
        rs_remove_tree(p);
        free(p);
    }
    closedir(d);
}

/* The scratch folder goes after a complete bench; after a failed one only
 * its bench.log stays (the error line names it). */
static void bench_free(bench_ctx *b, int ok)
{
    free(b->seed);
    free(b->dyn);
    free(b->half);
    cJSON_Delete(b->root);
    rs_buf_free(&b->md);
    rs_buf_free(&b->devmd);
    if (ok && b->work)
        rs_remove_tree(b->work);
    else if (b->work)
        keep_only_log(b->work);
    free(b->work);
    free(b->dir);
}

int bench_main(int argc, char **argv)
{
    bench_args a;
    if (parse_args(argc, argv, &a) != RS_OK)
        return RS_EXIT_BAD_INPUT;
    bench_ctx b;
    memset(&b, 0, sizeof b);
    rs_progress_begin(&b.progress, "bench", "runs", planned_children(&a), a.quiet);
    int rc = RS_EXIT_BAD_INPUT;
    double t0 = rs_now();
    if (bench_init(&b, &a) != RS_OK || bench_gen(&b) != RS_OK)
        goto done;
    if (b.sections & BS_GEN)
        section_done(&b, BS_GEN, t0);
    RUN_SECTION(&b, BS_SWEEP, bench_gen_sweep(&b));
    if (b.failed || bench_runs(&b) != RS_OK)
        goto done;
    rs_progress_end(&b.progress);
    rc = bench_write(&b) == RS_OK ? 0 : RS_EXIT_BAD_INPUT;
done:
    rs_progress_end(&b.progress);
    bench_free(&b, rc == 0);
    return rc;
}
