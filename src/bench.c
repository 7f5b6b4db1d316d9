/* bench.c — `rsmc bench`: measured speed of gen and of every pass.
 *
 * The benchmark drives this same executable as child processes (gen, run),
 * exactly as a user would, and reads the figures each run records in its
 * run.json (GPU timer/timestamp queries, medians over --frames after a
 * warm-up frame). Figures: generator cold / cached / 16-variant sweep
 * against glslangValidator run once per stage; per-pass times per backend
 * over image sizes, sample counts and triangle counts, with least-squares
 * fits; baked vs --mode dynamic; peak RSS and attachment bytes.
 * Writes DIR/bench.json and DIR/bench.md and prints where they are.
 */
#define _GNU_SOURCE
#include <cjson/cJSON.h>
#include <fcntl.h>
#include <math.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include "cli.h"
#include "util.h"

extern char **environ;

typedef struct bench_ctx {
    char self[4096];
    char *dir;  /* output folder */
    char *work; /* scratch folder inside dir */
    int quick;
    int frames;
    cJSON *root;
    rs_buf md;
    long peak_rss_kb;
} bench_ctx;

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
    if (ru.ru_maxrss > b->peak_rss_kb)
        b->peak_rss_kb = ru.ru_maxrss;
    return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double median(double *v, int n)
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

static char *log_path(bench_ctx *b)
{
    return rs_path_join(b->work, "bench.log");
}

/* gen with extra args; returns seconds or -1. */
static double run_gen(bench_ctx *b, const char *out, const char *cache, const char *const *extra)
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
    char *log = log_path(b);
    double s = -1;
    int rc = spawn_wait(b, argv, log, &s);
    free(log);
    if (rc != 0) {
        rs_error("bench: rsmc gen failed (exit %d), see %s/bench.log", rc, b->work);
        return -1;
    }
    return s;
}

/* Compiles every emitted GLSL stage with glslangValidator, one process per
 * stage and target, as a Makefile would (the baseline). */
static double run_baseline(bench_ctx *b, const char *shaders)
{
    static const char *passes[] = {"rsm", "gbuffer", "ssao", "blur", "lighting"};
    static const char *stages[] = {"vert", "frag"};
    double total = 0;
    char *log = log_path(b);
    for (size_t p = 0; p < RS_COUNT(passes); p++)
        for (size_t s = 0; s < RS_COUNT(stages); s++) {
            char *src = rs_sprintf("%s/glsl/%s.%s", shaders, passes[p], stages[s]);
            char *vk = rs_sprintf("%s/base-%s.%s.vk.spv", b->work, passes[p], stages[s]);
            char *gl = rs_sprintf("%s/base-%s.%s.gl.spv", b->work, passes[p], stages[s]);
            /* the Vulkan flavour of the text, as a Makefile's sed step would
             * make it (gl_VertexID is gl_VertexIndex in Vulkan GLSL) */
            char *vsrc = rs_sprintf("%s/base-%s.%s", b->work, passes[p], stages[s]);
            double t_sed = rs_now();
            char *text = rs_read_file_quiet(src, NULL);
            if (text) {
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
                FILE *f = fopen(vsrc, "wb");
                if (f) {
                    fwrite(vt.data ? vt.data : "", 1, vt.len, f);
                    fclose(f);
                }
                rs_buf_free(&vt);
                free(text);
            }
            total += rs_now() - t_sed;
            char *a1[] = {"glslangValidator", "-V", "--target-env", "vulkan1.1", vsrc, "-o", vk, NULL};
            char *a2[] = {"glslangValidator", "-G", src, "-o", gl, NULL};
            char *a3[] = {"spirv-val", "--target-env", "vulkan1.1", vk, NULL};
            char *a4[] = {"spirv-val", "--target-env", "opengl4.5", gl, NULL};
            char *const *all[] = {a1, a2, a3, a4};
            for (int k = 0; k < 4; k++) {
                double t = 0;
                int rc = spawn_wait(b, all[k], log, &t);
                total += t;
                if (rc != 0) { /* a baseline that fails is no baseline */
                    rs_warn("bench: baseline %s failed on %s (exit %d), see %s/bench.log", all[k][0], src, rc,
                            b->work);
                    total = -1;
                    break;
                }
            }
            free(vsrc);
            free(src);
            free(vk);
            free(gl);
            if (total < 0)
                goto done;
        }
done:
    free(log);
    return total;
}

/* One `rsmc run`; returns the parsed run.json (caller deletes) or NULL. */
static cJSON *run_once(bench_ctx *b, const char *shaders, const char *backend, const char *scene, int size,
                       const char *tag)
{
    char *out = rs_sprintf("%s/run-%s", b->work, tag);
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
    char *log = log_path(b);
    int rc = spawn_wait(b, argv, log, NULL);
    free(log);
    cJSON *j = NULL;
    if (rc == 0) {
        char *p = rs_path_join(out, "run.json");
        char *txt = rs_read_file_quiet(p, NULL);
        j = txt ? cJSON_Parse(txt) : NULL;
        free(txt);
        free(p);
    } else {
        rs_warn("bench: run %s failed (exit %d), see %s/bench.log", tag, rc, b->work);
    }
    rs_remove_tree(out);
    free(out);
    return j;
}

static double pass_ms(const cJSON *run, const char *pass)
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

static double frame_ms(const cJSON *run)
{
    double t = 0;
    const cJSON *p;
    cJSON_ArrayForEach(p, cJSON_GetObjectItem(run, "passes")) t +=
        cJSON_GetNumberValue(cJSON_GetObjectItem(p, "gpu_ms_median"));
    return t;
}

static const char *PASSES[] = {"rsm", "gbuffer", "ssao", "blur", "lighting"};

/* Index of the run (of N, NULLs skipped) with the median time of PASS (the
 * whole frame for NULL); -1 if none. */
static int median_run(cJSON *const *runs, int n, const char *pass)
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

enum { AB_MAX_ROUNDS = 3 };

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

static void md_run_row(bench_ctx *b, const char *label, const cJSON *run)
{
    rs_buf_printf(&b->md, "| %s |", label);
    for (size_t i = 0; i < RS_COUNT(PASSES); i++)
        rs_buf_printf(&b->md, " %.2f |", run ? pass_ms(run, PASSES[i]) : NAN);
    rs_buf_printf(&b->md, " %.2f |\n", run ? frame_ms(run) : NAN);
}

static void md_run_header(bench_ctx *b, const char *first)
{
    rs_buf_printf(&b->md,
                  "| %s | rsm | gbuffer | ssao | blur | lighting | frame |\n"
                  "|---|---:|---:|---:|---:|---:|---:|\n",
                  first);
}

static cJSON *json_run_entry(const cJSON *run, const char *backend, const char *scene, int size,
                             const char *variant)
{
    cJSON *e = cJSON_CreateObject();
    cJSON_AddStringToObject(e, "backend", backend);
    cJSON_AddStringToObject(e, "scene", scene);
    cJSON_AddNumberToObject(e, "size", size);
    cJSON_AddStringToObject(e, "variant", variant);
    cJSON *p = cJSON_AddObjectToObject(e, "pass_ms_median");
    for (size_t i = 0; i < RS_COUNT(PASSES); i++)
        cJSON_AddNumberToObject(p, PASSES[i], run ? pass_ms(run, PASSES[i]) : -1);
    cJSON_AddNumberToObject(e, "frame_ms", run ? frame_ms(run) : -1);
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

static char *scene_path(const char *name)
{
    return rs_sprintf("scenes/%s", name);
}

static int bench_gen(bench_ctx *b, char **shaders_out)
{
    cJSON *g = cJSON_AddObjectToObject(b->root, "generator");
    int reps = b->quick ? 1 : 5;
    double cold[8], warm[8], base[8];
    char *out = rs_path_join(b->work, "gen-seed");
    char *cache = rs_path_join(b->work, "cache");
    for (int i = 0; i < reps; i++) {
        if ((cold[i] = run_gen(b, out, NULL, NULL)) < 0)
            goto fail;
    }
    if (run_gen(b, out, cache, NULL) < 0) /* fill the cache */
        goto fail;
    for (int i = 0; i < reps; i++)
        if ((warm[i] = run_gen(b, out, cache, NULL)) < 0)
            goto fail;
    int have_base = 1;
    for (int i = 0; i < reps && have_base; i++)
        if ((base[i] = run_baseline(b, out)) < 0)
            have_base = 0;
    double mc = median(cold, reps), mw = median(warm, reps), mb = have_base ? median(base, reps) : -1;
    cJSON_AddNumberToObject(g, "cold_s", mc);
    cJSON_AddNumberToObject(g, "cached_s", mw);
    cJSON_AddNumberToObject(g, "glslangValidator_per_stage_s", mb);
    rs_buf_printf(
        &b->md,
        "## Generator (seed variant: 5 passes x 2 stages, GLSL + Vulkan SPIR-V + GL SPIR-V, validated)\n\n"
        "| what | seconds (median of %d) |\n|---|---:|\n"
        "| rsmc gen, cold (--no-cache) | %.3f |\n| rsmc gen, cached | %.3f |\n"
        "| glslangValidator once per stage and target + spirv-val (baseline) | %.3f |\n",
        reps, mc, mw, mb);
    if (!b->quick) {
        const char *sw[] = {"--sweep", "rsm.samples=16,64,151,400", "--sweep", "ssao.kernel=8,16,48,128",
                            NULL};
        char *sout = rs_path_join(b->work, "sweep");
        double s = run_gen(b, sout, NULL, sw);
        /* baseline for the sweep: 16 variants x per-stage compiles, timed
         * on the seed variant and scaled (the same 10 stages per variant). */
        cJSON_AddNumberToObject(g, "sweep16_s", s);
        cJSON_AddNumberToObject(g, "sweep16_baseline_s", mb * 16);
        rs_buf_printf(&b->md,
                      "| rsmc gen --sweep, 16 variants (all cores) | %.3f |\n"
                      "| baseline for 16 variants (16 x the seed variant's per-stage time) | %.3f |\n",
                      s, mb * 16);
        rs_remove_tree(sout);
        free(sout);
    }
    rs_buf_puts(&b->md, "\n");
    free(cache);
    *shaders_out = out;
    return RS_OK;
fail:
    free(out);
    free(cache);
    return RS_ERR;
}

static char *gen_variant(bench_ctx *b, const char *tag, const char *const *extra)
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

int bench_main(int argc, char **argv)
{
    bench_ctx b = {0};
    rs_buf devmd = {0};
    int gen_only = 0;
    const char *dir = "build/bench";
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "--quick"))
            b.quick = 1;
        else if (!strcmp(argv[i], "--gen-only"))
            gen_only = 1;
        else if (!strcmp(argv[i], "-o") && i + 1 < argc)
            dir = argv[++i];
        else {
            rs_error("bench: unknown argument '%s' (want --quick, --gen-only, -o DIR)", argv[i]);
            return RS_EXIT_BAD_INPUT;
        }
    }
    ssize_t n = readlink("/proc/self/exe", b.self, sizeof b.self - 1);
    if (n <= 0) {
        rs_error("bench: cannot find own executable");
        return RS_EXIT_BAD_INPUT;
    }
    b.self[n] = 0;
    b.frames = b.quick ? 5 : 7;
    b.dir = rs_strdup(dir);
    if (rs_mkdir_p(b.dir) != RS_OK) {
        free(b.dir);
        return RS_EXIT_BAD_INPUT;
    }
    b.work = rs_path_join(b.dir, "work");
    rs_remove_tree(b.work);
    if (rs_mkdir_p(b.work) != RS_OK) {
        free(b.dir);
        free(b.work);
        return RS_EXIT_BAD_INPUT;
    }
    b.root = cJSON_CreateObject();
    cJSON_AddStringToObject(b.root, "rsmc_version", RS_VERSION);
    cJSON_AddNumberToObject(b.root, "cores", (double)sysconf(_SC_NPROCESSORS_ONLN));
    cJSON_AddBoolToObject(b.root, "quick", b.quick);
    cJSON_AddNumberToObject(b.root, "frames_per_run", b.frames);
    rs_buf_printf(&b.md,
                  "# rsmc bench%s\n\nMachine: %ld cores. Every per-pass figure is the median of %d frames "
                  "after one warm-up frame (GPU timer queries / timestamps), in milliseconds.\n\n",
                  b.quick ? " --quick" : "", sysconf(_SC_NPROCESSORS_ONLN), b.frames);

    int rc = RS_EXIT_BAD_INPUT;
    char *seed = NULL, *dyn = NULL, *half = NULL;
    if (bench_gen(&b, &seed) != RS_OK)
        goto out;
    if (gen_only)
        goto write;
    static const char *const dyn_args[] = {"--mode", "dynamic", NULL};
    if (!(dyn = gen_variant(&b, "dynamic", dyn_args)))
        goto out;
    static const char *const half_args[] = {"--set", "attachments.position=rgba16f", NULL};
    if (!(half = gen_variant(&b, "position-rgba16f", half_args)))
        goto out;

    cJSON *runs = cJSON_AddArrayToObject(b.root, "runs");
    static const char *backends[] = {"gl", "vk", "gl-spirv"};
    char *cornell = scene_path("cornell-box/cornell.ini");
    int sizes_full[] = {256, 512, 1024, 1536}, sizes_quick[] = {64};
    int *sizes = b.quick ? sizes_quick : sizes_full, nsizes = b.quick ? 1 : 4;
    int info_done = 0;

    /* 1. image size per backend */
    rs_buf_puts(&b.md, "## Per pass by backend and image size (Cornell box, seed variant)\n\n");
    md_run_header(&b, "backend, size");
    /* Sizes outer, backends inner, so that a change in the machine's load
     * falls on every backend alike; the table is then written per backend. */
    cJSON *size_runs[RS_COUNT(backends)][4];
    for (int s = 0; s < nsizes; s++)
        for (size_t be = 0; be < RS_COUNT(backends); be++) {
            char tag[64];
            snprintf(tag, sizeof tag, "%s-%d", backends[be], sizes[s]);
            size_runs[be][s] = run_once(&b, seed, backends[be], cornell, sizes[s], tag);
        }
    cJSON *fits = cJSON_AddArrayToObject(b.root, "fit_pixels");
    for (size_t be = 0; be < RS_COUNT(backends); be++) {
        double px[4], ms[4];
        int np = 0;
        for (int s = 0; s < nsizes; s++) {
            cJSON *r = size_runs[be][s];
            if (r && !(info_done & (1 << be))) {
                /* device strings per backend, as run.json records them */
                const char *keys[] = {"api", "renderer", "version", "driver_name", "driver_info"};
                cJSON *dj = cJSON_CreateObject();
                rs_buf_printf(&devmd, "Device (%s):", backends[be]);
                for (size_t k = 0; k < RS_COUNT(keys); k++) {
                    const cJSON *v = cJSON_GetObjectItem(r, keys[k]);
                    if (cJSON_IsString(v) && v->valuestring[0]) {
                        cJSON_AddStringToObject(dj, keys[k], v->valuestring);
                        rs_buf_printf(&devmd, " %s;", v->valuestring);
                    }
                }
                rs_buf_puts(&devmd, "\n\n");
                if (!cJSON_GetObjectItem(b.root, "devices"))
                    cJSON_AddObjectToObject(b.root, "devices");
                cJSON_AddItemToObject(cJSON_GetObjectItem(b.root, "devices"), backends[be], dj);
                info_done |= 1 << be;
            }
            char label[64];
            snprintf(label, sizeof label, "%s %dx%d", backends[be], sizes[s], sizes[s]);
            md_run_row(&b, label, r);
            cJSON_AddItemToArray(runs, json_run_entry(r, backends[be], "cornell-box", sizes[s], "seed"));
            if (r) {
                px[np] = (double)sizes[s] * sizes[s];
                ms[np++] = frame_ms(r);
            }
            cJSON_Delete(r);
        }
        if (np >= 2) {
            double a, k, res = fit_line(px, ms, np, &a, &k);
            cJSON *f = cJSON_CreateObject();
            cJSON_AddStringToObject(f, "backend", backends[be]);
            cJSON_AddStringToObject(f, "model", "frame_ms = a + b * pixels");
            cJSON_AddNumberToObject(f, "a", a);
            cJSON_AddNumberToObject(f, "b_per_megapixel", k * 1e6);
            cJSON_AddNumberToObject(f, "relative_rms_residual", res);
            cJSON_AddItemToArray(fits, f);
            rs_buf_printf(&b.md, "| fit %s: %.2f ms + %.2f ms/Mpixel (residual %.1f%%) | | | | | | |\n",
                          backends[be], a, k * 1e6, res * 100);
        }
    }
    rs_buf_puts(&b.md, "\n");

    /* 2. baked vs dynamic */
    int sz = b.quick ? 64 : 512;
    /* Alternating baked/dynamic runs per backend; each row is the
     * run with the median lighting time of its mode, so one load spike on
     * this shared machine cannot decide the ratio. */
    int rounds = b.quick ? 1 : AB_MAX_ROUNDS;
    rs_buf_printf(&b.md,
                  "## Baked vs --mode dynamic (%dx%d, Cornell box; %d alternating runs each, the run with "
                  "the median lighting time)\n\n",
                  sz, sz, rounds);
    md_run_header(&b, "backend, mode");
    cJSON *bvd = cJSON_AddArrayToObject(b.root, "baked_vs_dynamic");
    for (size_t be = 0; be < RS_COUNT(backends); be++) {
        cJSON *rb[AB_MAX_ROUNDS] = {0}, *rd[AB_MAX_ROUNDS] = {0};
        ab_runs(&b, seed, dyn, "baked", "dyn", backends[be], cornell, sz, rounds, rb, rd);
        int i1 = median_run(rb, rounds, "lighting"), i2 = median_run(rd, rounds, "lighting");
        cJSON *r1 = i1 >= 0 ? rb[i1] : NULL, *r2 = i2 >= 0 ? rd[i2] : NULL;
        char l1[64], l2[64];
        snprintf(l1, sizeof l1, "%s baked", backends[be]);
        snprintf(l2, sizeof l2, "%s dynamic", backends[be]);
        md_run_row(&b, l1, r1);
        md_run_row(&b, l2, r2);
        cJSON *e = cJSON_CreateObject();
        cJSON_AddStringToObject(e, "backend", backends[be]);
        cJSON *sp = cJSON_AddObjectToObject(e, "speedup_dynamic_over_baked");
        for (size_t i = 0; i < RS_COUNT(PASSES); i++)
            cJSON_AddNumberToObject(sp, PASSES[i],
                                    r1 && r2 ? pass_ms(r2, PASSES[i]) / pass_ms(r1, PASSES[i]) : -1);
        cJSON_AddItemToArray(bvd, e);
        if (r1 && r2)
            rs_buf_printf(&b.md, "| %s speed-up of baked lighting | | | | | %.2fx | |\n", backends[be],
                          pass_ms(r2, "lighting") / pass_ms(r1, "lighting"));
        for (int k = 0; k < rounds; k++) {
            cJSON_Delete(rb[k]);
            cJSON_Delete(rd[k]);
        }
    }
    rs_buf_puts(&b.md, "\n");

    /* 2b. attachment formats: position rgba32f (default) vs rgba16f */
    rs_buf_printf(&b.md,
                  "## attachments.position rgba32f vs rgba16f (%dx%d, Cornell box; %d alternating runs each, "
                  "the run with the median frame time; error: docs/PERF.md)\n\n",
                  sz, sz, rounds);
    md_run_header(&b, "backend, position format");
    cJSON *afj = cJSON_AddArrayToObject(b.root, "attachment_formats");
    for (size_t be = 0; half && be < 2; be++) { /* gl, vk */
        cJSON *r32[AB_MAX_ROUNDS] = {0}, *r16[AB_MAX_ROUNDS] = {0};
        ab_runs(&b, seed, half, "pos32", "pos16", backends[be], cornell, sz, rounds, r32, r16);
        int i1 = median_run(r32, rounds, NULL), i2 = median_run(r16, rounds, NULL);
        const cJSON *runs2[2] = {i1 >= 0 ? r32[i1] : NULL, i2 >= 0 ? r16[i2] : NULL};
        const char *fmt[2] = {"rgba32f", "rgba16f"};
        for (int f = 0; f < 2; f++) {
            char label[64];
            const cJSON *ab = runs2[f] ? cJSON_GetObjectItem(runs2[f], "attachment_bytes") : NULL;
            snprintf(label, sizeof label, "%s %s (%.1f MB of attachments)", backends[be], fmt[f],
                     ab ? cJSON_GetNumberValue(ab) / 1e6 : -1.0);
            md_run_row(&b, label, runs2[f]);
            char variant[64];
            snprintf(variant, sizeof variant, "seed, attachments.position=%s", fmt[f]);
            cJSON_AddItemToArray(afj, json_run_entry(runs2[f], backends[be], "cornell-box", sz, variant));
        }
        for (int k = 0; k < rounds; k++) {
            cJSON_Delete(r32[k]);
            cJSON_Delete(r16[k]);
        }
    }
    rs_buf_puts(&b.md, "\n");

    if (!b.quick) {
        /* 3. samples */
        rs_buf_puts(
            &b.md,
            "## Cost vs rsm.samples (lighting pass) and ssao.kernel (ssao pass), 512x512, gl and vk\n\n"
            "| parameter | value | gl ms | vk ms |\n|---|---:|---:|---:|\n");
        static const char *const rs_vals[] = {"16", "64", "151", "400"};
        static const char *const sk_vals[] = {"8", "16", "48", "128"};
        struct {
            const char *key, *pass;
            const char *const *vals;
        } sweeps[] = {{"rsm.samples", "lighting", rs_vals}, {"ssao.kernel", "ssao", sk_vals}};
        cJSON *sj = cJSON_AddArrayToObject(b.root, "samples");
        for (size_t sw = 0; sw < RS_COUNT(sweeps); sw++) {
            double xs[2][4], ys[2][4];
            for (int v = 0; v < 4; v++) {
                char set[64], tag[64];
                snprintf(set, sizeof set, "%s=%s", sweeps[sw].key, sweeps[sw].vals[v]);
                snprintf(tag, sizeof tag, "%s-%s", sweeps[sw].key, sweeps[sw].vals[v]);
                const char *extra[] = {"--set", set, NULL};
                char *sh = gen_variant(&b, tag, extra);
                double m[2] = {NAN, NAN};
                for (int be = 0; be < 2 && sh; be++) {
                    char t2[96];
                    snprintf(t2, sizeof t2, "%s-%s", tag, backends[be]);
                    cJSON *r = run_once(&b, sh, backends[be], cornell, 512, t2);
                    m[be] = r ? pass_ms(r, sweeps[sw].pass) : NAN;
                    xs[be][v] = atof(sweeps[sw].vals[v]);
                    ys[be][v] = m[be];
                    cJSON_Delete(r);
                }
                free(sh);
                rs_buf_printf(&b.md, "| %s | %s | %.2f | %.2f |\n", sweeps[sw].key, sweeps[sw].vals[v], m[0],
                              m[1]);
                cJSON *e = cJSON_CreateObject();
                cJSON_AddStringToObject(e, "key", sweeps[sw].key);
                cJSON_AddNumberToObject(e, "value", atof(sweeps[sw].vals[v]));
                cJSON_AddNumberToObject(e, "gl_ms", m[0]);
                cJSON_AddNumberToObject(e, "vk_ms", m[1]);
                cJSON_AddItemToArray(sj, e);
            }
            for (int be = 0; be < 2; be++) {
                double a, k, res = fit_line(xs[be], ys[be], 4, &a, &k);
                rs_buf_printf(&b.md, "| fit %s %s | %.3f ms + %.4f ms/sample | residual %.1f%% | |\n",
                              backends[be], sweeps[sw].key, a, k, res * 100);
            }
        }
        rs_buf_puts(&b.md, "\n");

        /* 4. triangles */
        rs_buf_puts(&b.md, "## Cost vs triangles (512x512, seed variant)\n\n");
        md_run_header(&b, "scene, backend");
        static const char *scenes[] = {"cornell-box/cornell.ini", "bunny.ini", "bunny-144k.ini",
                                       "conference.ini"};
        for (size_t be = 0; be < 2; be++) {
            double tx[4], ty[4];
            int nt = 0;
            for (size_t s = 0; s < RS_COUNT(scenes); s++) {
                char *sp = scene_path(scenes[s]);
                char tag[64];
                snprintf(tag, sizeof tag, "tri-%zu-%s", s, backends[be]);
                cJSON *r = run_once(&b, seed, backends[be], sp, 512, tag);
                char label[128];
                snprintf(label, sizeof label, "%s (%.0f tris) %s", scenes[s],
                         r ? cJSON_GetNumberValue(cJSON_GetObjectItem(r, "triangles")) : 0.0, backends[be]);
                md_run_row(&b, label, r);
                cJSON_AddItemToArray(runs, json_run_entry(r, backends[be], scenes[s], 512, "seed"));
                if (r) {
                    tx[nt] = cJSON_GetNumberValue(cJSON_GetObjectItem(r, "triangles"));
                    ty[nt++] = pass_ms(r, "rsm") + pass_ms(r, "gbuffer");
                }
                cJSON_Delete(r);
                free(sp);
            }
            if (nt >= 2) {
                double a, k, res = fit_line(tx, ty, nt, &a, &k);
                rs_buf_printf(
                    &b.md,
                    "| fit %s (rsm+gbuffer): %.2f ms + %.3f ms/100K tris (residual %.1f%%) | | | | | | |\n",
                    backends[be], a, k * 1e5, res * 100);
            }
        }
        rs_buf_puts(&b.md, "\n");
    }
    free(cornell);
    cJSON_AddNumberToObject(b.root, "peak_rss_kb", (double)b.peak_rss_kb);
write:
    if (devmd.data)
        rs_buf_puts(&b.md, devmd.data);
    rs_buf_printf(&b.md, "Peak RSS of any child process: %.1f MiB.\n", b.peak_rss_kb / 1024.0);

    char *jp = rs_path_join(b.dir, "bench.json"), *mp = rs_path_join(b.dir, "bench.md");
    char *txt = cJSON_Print(b.root);
    rc = rs_write_file_atomic(jp, txt, strlen(txt)) == RS_OK &&
                 rs_write_file_atomic(mp, b.md.data, b.md.len) == RS_OK
             ? 0
             : RS_EXIT_BAD_INPUT;
    free(txt);
    if (rc == 0)
        printf("bench: wrote %s and %s\n", jp, mp);
    free(jp);
    free(mp);
out:
    free(seed);
    free(dyn);
    free(half);
    cJSON_Delete(b.root);
    rs_buf_free(&b.md);
    rs_buf_free(&devmd);
    if (rc == 0)
        rs_remove_tree(b.work);
    free(b.work);
    free(b.dir);
    return rc;
}
