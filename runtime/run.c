/* run.c — `rsmc run`: executes the manifest's pass list on one backend,
 * headless, and writes the run folder of SPEC §5 (staged: an error or a
 * signal leaves nothing behind).
 *
 * Parse (arguments), then validate (manifest, scene, sizes, --inputs-from
 * images), then act (create the device, render N frames, read back every
 * attachment of every pass, write EXRs, previews, overview and run.json). */
#include <cjson/cJSON.h>
#include <malloc.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "backend.h"
#include "cli.h"
#include "help.h"
#include "image.h"
#include "manifest.h"
#include "mathx.h"
#include "paths.h"
#include "progress.h"
#include "scene.h"
#include "util.h"

/* Sanity bound only: the real limit is the driver's (GL_MAX_TEXTURE_SIZE,
 * maxImageDimension2D), checked by create and again after it. */
#define RUN_MAX_SIZE 1048576
#define RUN_MAX_FRAMES 100000
#define OVERVIEW_PANEL 256

typedef struct run_args {
    const char *shaders, *backend, *scene, *out, *inputs_from;
    int width, height; /* from the scene unless set */
    int width_set, height_set;
    int frames;
    int validate;
    int glsl;  /* --glsl 450|410 (gl only) */
    int quiet; /* --quiet: no progress line for --frames */
} run_args;

/* ---- parse ------------------------------------------------------------------ */

static int parse_int_arg(const char *flag, const char *v, long lo, long hi, int *out)
{
    long n;
    if (!v) {
        rs_error("run: %s needs a value", flag);
        return RS_ERR;
    }
    if (rs_parse_long(v, &n) != RS_OK || n < lo || n > hi) {
        rs_error("run: %s %s: want an integer %ld..%ld", flag, v, lo, hi);
        return RS_ERR;
    }
    *out = (int)n;
    return RS_OK;
}

static int parse_args(int argc, char **argv, run_args *a)
{
    memset(a, 0, sizeof *a);
    a->frames = 1;
    a->glsl = 450;
    for (int i = 1; i < argc; i++) {
        const char *s = argv[i];
        const char *v = i + 1 < argc ? argv[i + 1] : NULL;
        const char **strp = NULL;
        if (!strcmp(s, "--shaders"))
            strp = &a->shaders;
        else if (!strcmp(s, "--backend"))
            strp = &a->backend;
        else if (!strcmp(s, "-o"))
            strp = &a->out;
        else if (!strcmp(s, "--inputs-from"))
            strp = &a->inputs_from;
        if (strp) {
            if (!v) {
                rs_error("run: %s needs a value", s);
                return RS_ERR;
            }
            *strp = v;
            i++;
        } else if (!strcmp(s, "-W") || !strcmp(s, "-H") || !strcmp(s, "--frames")) {
            /* -W/-H: any integer here; the range is checked against the scene below */
            int *dst = !strcmp(s, "-W") ? &a->width : !strcmp(s, "-H") ? &a->height : &a->frames;
            int frames = dst == &a->frames;
            if (parse_int_arg(s, v, frames ? 1 : -2147483647L, frames ? RUN_MAX_FRAMES : 2147483647L, dst) !=
                RS_OK)
                return RS_ERR;
            if (dst == &a->width)
                a->width_set = 1;
            if (dst == &a->height)
                a->height_set = 1;
            i++;
        } else if (!strcmp(s, "--glsl")) {
            if (!v || (strcmp(v, "450") && strcmp(v, "410"))) {
                rs_error("run: --glsl %s: want 450 or 410", v ? v : "(missing)");
                return RS_ERR;
            }
            a->glsl = atoi(v);
            i++;
        } else if (!strcmp(s, "--validate")) {
            a->validate = 1;
        } else if (!strcmp(s, "--quiet")) {
            a->quiet = 1;
        } else if (s[0] == '-' && s[1]) {
            rs_error("run: unknown option '%s' (usage: %s)", s, rs_help_synopsis("run"));
            return RS_ERR;
        } else if (a->scene) {
            rs_error("run: more than one scene ('%s' and '%s')", a->scene, s);
            return RS_ERR;
        } else {
            a->scene = s;
        }
    }
    if (!a->shaders) {
        rs_error("run: missing --shaders DIR");
        return RS_ERR;
    }
    if (!a->backend) {
        rs_error("run: missing --backend gl|vk|gl-spirv|null");
        return RS_ERR;
    }
    if (!a->scene) {
        rs_error("run: missing SCENE.ini or MODEL");
        return RS_ERR;
    }
    if (!a->out) {
        rs_error("run: missing -o DIR");
        return RS_ERR;
    }
    if (a->glsl == 410 && strcmp(a->backend, "gl")) {
        rs_error("run: --glsl 410: only with --backend gl (gl-spirv and vk load SPIR-V)");
        return RS_ERR;
    }
    return RS_OK;
}

/* ---- helpers ---------------------------------------------------------------- */

static void pass_size(const rt_pass_desc *p, int w, int h, int rsm, int *pw, int *ph)
{
    rt_size_extent(p->size, w, h, rsm, pw, ph);
}

/* Swaps between memory order (row 0 = bottom) and file order (row 0 = top). */
static void flip_rows(const float *src, float *dst, int w, int h, int ch)
{
    size_t row = (size_t)w * (size_t)ch;
    for (int y = 0; y < h; y++)
        memcpy(dst + (size_t)(h - 1 - y) * row, src + (size_t)y * row, row * sizeof(float));
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static void mean_median(const double *v, int n, double *mean, double *median)
{
    double *s = rs_malloc((size_t)n * sizeof *s);
    double sum = 0;
    for (int i = 0; i < n; i++) {
        s[i] = v[i];
        sum += v[i];
    }
    qsort(s, (size_t)n, sizeof *s, cmp_double);
    *mean = sum / n;
    *median = n % 2 ? s[n / 2] : 0.5 * (s[n / 2 - 1] + s[n / 2]);
    free(s);
}

/* ---- --inputs-from ---------------------------------------------------------- */

/* Layers of RUN/PASS.exr, checked against the pass: one layer per
 * attachment with the right size and channel count. On success *layers
 * holds them in attachment order, flipped back to memory order. */
static int load_inputs(const char *run, const rt_pass_desc *p, int pw, int ph, rs_layer *out)
{
    char name[64];
    snprintf(name, sizeof name, "%s.exr", p->name);
    char *path = rs_path_join(run, name);
    rs_layer *ls = NULL;
    int n = 0, rc = RS_OK;
    if (rs_exr_read(path, &ls, &n) != RS_OK) {
        free(path);
        return RS_ERR;
    }
    int a = 0;
    for (; a < p->n_outputs; a++) {
        const rt_attachment_desc *ad = &p->outputs[a];
        int ch = rt_format_channels(ad->format);
        const rs_layer *l = NULL;
        for (int k = 0; k < n; k++)
            if (!strcmp(ls[k].name, ad->name))
                l = &ls[k];
        if (!l) {
            rs_error("%s: layer '%s' missing (pass '%s' needs it)", path, ad->name, p->name);
            rc = RS_ERR;
            break;
        } else if (l->w != pw || l->h != ph || l->channels != ch) {
            rs_error("%s: layer '%s' is %dx%d with %d channels, want %dx%d with %d (render at the same size)",
                     path, ad->name, l->w, l->h, l->channels, pw, ph, ch);
            rc = RS_ERR;
            break;
        } else {
            rs_layer_init(&out[a], ad->name, pw, ph, ch, rt_format_is_depth(ad->format));
            flip_rows(l->data, out[a].data, pw, ph, ch);
        }
    }
    if (rc != RS_OK)
        for (int k = 0; k < a; k++)
            rs_layer_free(&out[k]);
    rs_layers_free(ls, n);
    free(path);
    return rc;
}

/* The passes --inputs-from takes from a run: those that draw the scene, which
 * must all come before the first fullscreen pass (the screen-space passes
 * are what it bisects). *N = their count. */
static int scene_prefix(const rt_manifest *m, const char *shaders, int *n)
{
    *n = 0;
    while (*n < m->n_passes && m->passes[*n].draw != RT_DRAW_FULLSCREEN)
        (*n)++;
    if (*n == 0 || *n == m->n_passes) {
        rs_error("%s/manifest.json: passes: --inputs-from needs scene passes followed by fullscreen passes",
                 shaders);
        return RS_ERR;
    }
    for (int i = *n; i < m->n_passes; i++)
        if (m->passes[i].draw != RT_DRAW_FULLSCREEN) {
            rs_error("%s/manifest.json: pass '%s' draws the scene after a fullscreen pass: --inputs-from "
                     "needs the scene passes first",
                     shaders, m->passes[i].name);
            return RS_ERR;
        }
    return RS_OK;
}

/* ---- output ----------------------------------------------------------------- */

static int write_previews(const char *dir, const rt_pass_desc *p, const rs_layer *ls)
{
    for (int a = 0; a < p->n_outputs; a++) {
        const rs_layer *l = &ls[a];
        uint8_t *px = rs_malloc((size_t)l->w * (size_t)l->h * 3);
        rs_preview(l, NULL, px);
        char *name = rs_sprintf("png/%s.%s.png", p->name, l->name);
        char *path = rs_path_join(dir, name);
        int rc = rs_png_write(path, l->w, l->h, 3, px);
        free(path);
        free(name);
        free(px);
        if (rc != RS_OK)
            return RS_ERR;
    }
    return RS_OK;
}

/* The manifest's overview panels (the pass table's "overview" entries). */
static int write_overview(const char *dir, const rt_manifest *m, rs_layer *const *layers)
{
    if (m->n_panels == 0)
        return RS_OK; /* a pass table without panels has no overview */
    rs_overview_panel panels[RT_MAX_PANELS];
    for (int i = 0; i < m->n_panels; i++) {
        panels[i].layer = &layers[m->panels[i].pass][m->panels[i].attachment];
        panels[i].label = m->panels[i].label;
    }
    char *path = rs_path_join(dir, "overview.png");
    int rc = rs_overview_write(path, panels, m->n_panels, OVERVIEW_PANEL);
    free(path);
    return rc;
}

typedef struct run_stats {
    rt_device_info info;
    double *ms;           /* frames x passes */
    double *frame_ms;     /* per timed frame: wall clock of render(), first command to completion */
    double *frame_cpu_ms; /* per timed frame: CPU time of the process (every driver thread) */
    int frames;
    double wall_ms;
} run_stats;

/* NAME: the N per-frame values V, and NAME_median their median. */
static void add_frame_times(cJSON *j, const char *name, const double *v, int n)
{
    double mean, med;
    cJSON *arr = cJSON_AddArrayToObject(j, name);
    for (int f = 0; f < n; f++)
        cJSON_AddItemToArray(arr, cJSON_CreateNumber(v[f]));
    mean_median(v, n, &mean, &med);
    char key[64];
    snprintf(key, sizeof key, "%s_median", name);
    cJSON_AddNumberToObject(j, key, med);
}

static int write_json(const char *dir, const run_args *a, const rt_manifest *m, const rs_scene *sc, int w,
                      int h, int rsm, const run_stats *st, int first_pass)
{
    cJSON *j = cJSON_CreateObject();
    cJSON_AddStringToObject(j, "backend", a->backend);
    cJSON_AddStringToObject(j, "api", st->info.api);
    cJSON_AddStringToObject(j, "vendor", st->info.vendor);
    cJSON_AddStringToObject(j, "renderer", st->info.renderer);
    cJSON_AddStringToObject(j, "version", st->info.version);
    cJSON_AddStringToObject(j, "driver_name", st->info.driver_name);
    cJSON_AddStringToObject(j, "driver_info", st->info.driver_info);
    cJSON_AddStringToObject(j, "variant_key", m->variant_key);
    cJSON_AddStringToObject(j, "generator_version", m->generator_version);
    cJSON_AddStringToObject(j, "mode", m->spec ? "spec" : m->dynamic ? "dynamic" : "baked");
    cJSON_AddStringToObject(j, "shaders", a->shaders);
    cJSON_AddStringToObject(j, "scene", a->scene);
    cJSON_AddNumberToObject(j, "width", w);
    cJSON_AddNumberToObject(j, "height", h);
    cJSON_AddNumberToObject(j, "rsm_size", rsm);
    cJSON_AddNumberToObject(j, "frames", st->frames);
    cJSON_AddNumberToObject(j, "triangles", sc->n_indices / 3);
    cJSON_AddNumberToObject(j, "vertices", sc->n_verts);
    cJSON_AddNumberToObject(j, "materials", sc->n_mats);
    cJSON_AddNumberToObject(j, "textures", sc->n_texs);
    double att_bytes = 0;
    for (int i = 0; i < m->n_passes; i++) {
        int pw, ph;
        pass_size(&m->passes[i], w, h, rsm, &pw, &ph);
        for (int k = 0; k < m->passes[i].n_outputs; k++)
            att_bytes += (double)pw * ph * rt_format_bytes(m->passes[i].outputs[k].format);
    }
    cJSON_AddNumberToObject(j, "attachment_bytes", att_bytes);
    cJSON_AddNumberToObject(j, "warmup_frames", st->frames > 1 ? 1 : 0);
    cJSON *passes = cJSON_AddArrayToObject(j, "passes");
    double *col = rs_malloc((size_t)st->frames * sizeof(double));
    for (int i = 0; i < m->n_passes; i++) {
        const rt_pass_desc *p = &m->passes[i];
        cJSON *pj = cJSON_CreateObject();
        cJSON_AddStringToObject(pj, "name", p->name);
        if (i >= first_pass) {
            double mean, median;
            cJSON *frames = cJSON_CreateArray();
            for (int f = 0; f < st->frames; f++) {
                col[f] = st->ms[(size_t)f * (size_t)m->n_passes + (size_t)i];
                cJSON_AddItemToArray(frames, cJSON_CreateNumber(col[f]));
            }
            mean_median(col, st->frames, &mean, &median);
            cJSON_AddNumberToObject(pj, "gpu_ms_mean", mean);
            cJSON_AddNumberToObject(pj, "gpu_ms_median", median);
            cJSON_AddItemToObject(pj, "gpu_ms_frames", frames); /* the timed frames, in order */
        } else {
            /* uploaded from --inputs-from, not rendered */
            cJSON_AddNullToObject(pj, "gpu_ms_mean");
            cJSON_AddNullToObject(pj, "gpu_ms_median");
        }
        cJSON *atts = cJSON_AddArrayToObject(pj, "attachments");
        int pw, ph;
        pass_size(p, w, h, rsm, &pw, &ph);
        for (int k = 0; k < p->n_outputs; k++) {
            cJSON *aj = cJSON_CreateObject();
            cJSON_AddStringToObject(aj, "name", p->outputs[k].name);
            cJSON_AddStringToObject(aj, "format", rt_format_name(p->outputs[k].format));
            cJSON_AddNumberToObject(aj, "width", pw);
            cJSON_AddNumberToObject(aj, "height", ph);
            cJSON_AddItemToArray(atts, aj);
        }
        cJSON_AddItemToArray(passes, pj);
    }
    free(col);
    /* A frame's wall time: CPU clock from its first command to its completion
     * (the backend's glFinish / fence wait), as an application times a frame.
     * The process's CPU time per frame: on a software rasterizer (llvmpipe,
     * lavapipe) the frame's work, which other jobs on the machine do not
     * stretch as they stretch the wall clock. */
    add_frame_times(j, "frame_wall_ms", st->frame_ms, st->frames);
    add_frame_times(j, "frame_cpu_ms", st->frame_cpu_ms, st->frames);
    cJSON_AddNumberToObject(j, "wall_ms", st->wall_ms);
    if (a->inputs_from)
        cJSON_AddStringToObject(j, "inputs_from", a->inputs_from);
    else
        cJSON_AddNullToObject(j, "inputs_from");
    /* the GLSL version the gl backend compiled; SPIR-V backends: null */
    if (!strcmp(a->backend, "gl"))
        cJSON_AddNumberToObject(j, "glsl_version", a->glsl);
    else
        cJSON_AddNullToObject(j, "glsl_version");
    char *path = rs_path_join(dir, "run.json");
    int rc = rs_write_json(path, j);
    cJSON_Delete(j);
    free(path);
    return rc;
}

static void print_times(const rt_manifest *m, const run_stats *st, int first_pass)
{
    double *col = rs_malloc((size_t)st->frames * sizeof(double));
    printf("%-10s %10s %10s  (%d frames, GPU ms)\n", "pass", "mean", "median", st->frames);
    double tmean = 0, tmed = 0;
    for (int i = first_pass; i < m->n_passes; i++) {
        double mean, median;
        for (int f = 0; f < st->frames; f++)
            col[f] = st->ms[(size_t)f * (size_t)m->n_passes + (size_t)i];
        mean_median(col, st->frames, &mean, &median);
        tmean += mean;
        tmed += median;
        printf("%-10s %10.3f %10.3f\n", m->passes[i].name, mean, median);
    }
    printf("%-10s %10.3f %10.3f\n", "total", tmean, tmed);
    mean_median(st->frame_ms, st->frames, &tmean, &tmed);
    printf("%-10s %10.3f %10.3f  (wall clock per frame, to completion)\n", "frame wall", tmean, tmed);
    free(col);
}

/* ---- the command -------------------------------------------------------------- */

/* The memory a run needs, checked before anything is allocated: every
 * attachment on the device, plus on the host every pass's float layers and
 * the read-back buffer (all held until the EXRs are written). A size the
 * driver accepts but the machine cannot hold is one clear error instead of
 * the out-of-memory killer. */
static int check_memory(const run_args *a, const rt_manifest *m, int w, int h, int rsm)
{
    double dev = 0, host = 0, max_px = (double)(w > rsm ? w : rsm) * (h > rsm ? h : rsm);
    for (int i = 0; i < m->n_passes; i++) {
        int pw, ph;
        pass_size(&m->passes[i], w, h, rsm, &pw, &ph);
        for (int k = 0; k < m->passes[i].n_outputs; k++) {
            rt_format f = m->passes[i].outputs[k].format;
            dev += (double)pw * ph * rt_format_bytes(f);
            host += (double)pw * ph * rt_format_channels(f) * sizeof(float);
        }
    }
    host += max_px * 4 * sizeof(float);
    long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
    double avail = pages > 0 && page > 0 ? (double)pages * (double)page : 0;
    /* software drivers keep device memory in host memory: both count */
    if (avail > 0 && dev + host > avail) {
        const double gib = 1024.0 * 1024.0 * 1024.0;
        rs_error("%s: width=%d height=%d rsm.size=%d: needs %.1f GiB (attachments %.1f + read-back %.1f), "
                 "more than the %.1f GiB of memory",
                 a->scene, w, h, rsm, (dev + host) / gib, dev / gib, host / gib, avail / gib);
        return RS_ERR;
    }
    return RS_OK;
}

/* llvmpipe and lavapipe allocate their binning memory afresh every frame
 * and free it at the end; glibc then gives it back to the OS (trimming the
 * heap top, unmapping chunks above the mmap threshold, shrinking the
 * per-thread arenas), so the next frame page-faults every page in again.
 * On this machine's VM that doubled or tripled the scene passes of large
 * meshes (docs/PERF.md §7). So: no trimming, chunks up to 32 MiB from the
 * heap, one arena (the driver threads allocate little). Keeping freed
 * memory costs nothing here: the peak is the same frame's memory. Called
 * before any driver thread exists; not under ASan (its own allocator). */
#if defined(__SANITIZE_ADDRESS__)
#define RS_UNDER_ASAN 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define RS_UNDER_ASAN 1
#endif
#endif
static void keep_freed_heap(void)
{
#if !defined(RS_UNDER_ASAN) && defined(M_TRIM_THRESHOLD) && defined(M_MMAP_THRESHOLD) && defined(M_ARENA_MAX)
    mallopt(M_TRIM_THRESHOLD, 1 << 30);
    mallopt(M_MMAP_THRESHOLD, 32 << 20);
    mallopt(M_ARENA_MAX, 1);
#endif
}

/* CPU seconds the process has used, all its threads. */
static double cpu_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

/* The N timed frames, with a progress line on a terminal (run.json and
 * stdout are the same either way). */
static int render_frames(const run_args *a, const rt_backend *be, rt_device *dev, const rs_frame_ubo *fu,
                         int first_pass, run_stats *st, int n_passes)
{
    rs_progress prog;
    rs_progress_begin(&prog, "run", "frames", a->frames > 1 ? a->frames : 0, a->quiet);
    int rc = RS_OK;
    for (int f = 0; f < a->frames && rc == RS_OK; f++) {
        double t0 = rs_now(), c0 = cpu_now();
        rc = be->render(dev, fu, first_pass, st->ms + (size_t)f * (size_t)n_passes);
        st->frame_ms[f] = (rs_now() - t0) * 1000.0;
        st->frame_cpu_ms[f] = (cpu_now() - c0) * 1000.0;
        rs_progress_step(&prog);
    }
    rs_progress_end(&prog);
    return rc;
}

/* Everything one run holds; run_ctx_free releases all of it (one cleanup
 * path for every step below). */
typedef struct run_ctx {
    run_args a;
    const rt_backend *be;
    rt_manifest m;
    rs_scene sc;
    int have_m, have_sc;
    char *scene_path;
    int w, h, rsm;
    int first_pass; /* passes before it come from --inputs-from */
    rs_layer inputs[RT_MAX_PASSES][RT_MAX_ATTACHMENTS];
    int n_inputs_loaded;
    rs_stage stage;
    int staged;
    rt_device *dev;
    run_stats st;
    rs_layer *layers[RT_MAX_PASSES];
    double t0;
} run_ctx;

static void run_ctx_free(run_ctx *c)
{
    if (c->dev)
        c->be->destroy(c->dev);
    if (c->staged)
        rs_stage_abort(&c->stage);
    for (int i = 0; i < RT_MAX_PASSES; i++)
        if (c->layers[i])
            rs_layers_free(c->layers[i], c->m.passes[i].n_outputs);
    for (int i = 0; i < c->n_inputs_loaded; i++)
        for (int k = 0; k < c->m.passes[i].n_outputs; k++)
            rs_layer_free(&c->inputs[i][k]);
    free(c->scene_path);
    free(c->st.ms);
    free(c->st.frame_ms);
    free(c->st.frame_cpu_ms);
    if (c->have_sc)
        rs_scene_free(&c->sc);
    if (c->have_m)
        rt_manifest_free(&c->m);
}

/* ---- validate: backend, manifest, scene, sizes, memory, --inputs-from ---- */

static int load_manifest(run_ctx *c)
{
    c->be = rt_backend_find(c->a.backend);
    if (!c->be) {
        rs_error("run: --backend %s: unknown backend, want gl, vk, gl-spirv or null", c->a.backend);
        return RS_ERR;
    }
    if (rt_manifest_load(c->a.shaders, &c->m) != RS_OK)
        return RS_ERR;
    c->have_m = 1;
    if (c->m.n_passes < 1) {
        rs_error("%s/manifest.json: passes: empty pass list", c->a.shaders);
        return RS_ERR;
    }
    if (c->a.glsl == 410 && !c->m.passes[0].vert.glsl410) {
        rs_error("%s/manifest.json: glsl_versions: no GLSL 4.10 sources, want a folder from gen --glsl 410",
                 c->a.shaders);
        return RS_ERR;
    }
    return RS_OK;
}

static int check_range(const char *file, const char *key, int v)
{
    if (v >= 1 && v <= RUN_MAX_SIZE)
        return RS_OK;
    rs_error("%s: %s=%d: want 1..%d", file, key, v, RUN_MAX_SIZE);
    return RS_ERR;
}

static int load_scene_and_sizes(run_ctx *c)
{
    /* a bundled scene name ("cornell") becomes its path, which run.json
     * records, so that ref finds the scene again from any folder */
    if (rs_scene_find(c->a.scene, &c->scene_path) != RS_OK)
        return RS_ERR;
    c->a.scene = c->scene_path;
    if (rs_scene_load(c->a.scene, &c->sc) != RS_OK)
        return RS_ERR;
    c->have_sc = 1;
    c->w = c->a.width_set ? c->a.width : c->sc.width;
    c->h = c->a.height_set ? c->a.height : c->sc.height;
    c->rsm = c->m.params.rsm_size;
    char mpath[1100];
    snprintf(mpath, sizeof mpath, "%s/manifest.json", c->a.shaders);
    if (check_range(c->a.scene, "width", c->w) != RS_OK || check_range(c->a.scene, "height", c->h) != RS_OK ||
        check_range(mpath, "rsm.size", c->rsm) != RS_OK)
        return RS_ERR;
    return check_memory(&c->a, &c->m, c->w, c->h, c->rsm);
}

/* --inputs-from: the scene passes come from RUN; rendering resumes after them. */
static int load_inputs_from(run_ctx *c)
{
    if (!c->a.inputs_from)
        return RS_OK;
    if (scene_prefix(&c->m, c->a.shaders, &c->first_pass) != RS_OK)
        return RS_ERR;
    for (int i = 0; i < c->first_pass; i++) {
        int pw, ph;
        pass_size(&c->m.passes[i], c->w, c->h, c->rsm, &pw, &ph);
        if (load_inputs(c->a.inputs_from, &c->m.passes[i], pw, ph, c->inputs[i]) != RS_OK)
            return RS_ERR;
        c->n_inputs_loaded++;
    }
    return RS_OK;
}

/* ---- act: device, frames, read-back, files ------------------------------ */

static int check_driver_limits(const run_ctx *c)
{
    int mx = c->st.info.max_texture_size;
    if (mx <= 0)
        return RS_OK;
    if (c->w > mx || c->h > mx) {
        rs_error("%s: %s=%d: beyond the driver's limit %d", c->a.scene, c->w > mx ? "width" : "height",
                 c->w > mx ? c->w : c->h, mx);
        return RS_ERR;
    }
    if (c->rsm > mx) {
        rs_error("%s/manifest.json: rsm.size=%d: beyond the driver's limit %d", c->a.shaders, c->rsm, mx);
        return RS_ERR;
    }
    return RS_OK;
}

static int open_device(run_ctx *c)
{
    if (rs_stage_begin(&c->stage, c->a.out) != RS_OK)
        return RS_ERR;
    c->staged = 1;
    char *pngdir = rs_path_join(c->stage.tmp_dir, "png");
    int mk = rs_mkdir_p(pngdir);
    free(pngdir);
    if (mk != RS_OK)
        return RS_ERR;
    rt_backend_desc desc = {
        .manifest = &c->m,
        .scene = &c->sc,
        .width = c->w,
        .height = c->h,
        .rsm_size = c->rsm,
        .validate = c->a.validate,
        .origin = c->a.scene,
        .glsl410 = c->a.glsl == 410,
    };
    if (c->be->create(&desc, &c->dev) != RS_OK)
        return RS_ERR;
    c->be->info(c->dev, &c->st.info);
    if (check_driver_limits(c) != RS_OK)
        return RS_ERR;
    for (int i = 0; i < c->n_inputs_loaded; i++)
        for (int k = 0; k < c->m.passes[i].n_outputs; k++)
            if (c->be->upload(c->dev, i, k, c->inputs[i][k].data) != RS_OK)
                return RS_ERR;
    return RS_OK;
}

static int render_all(run_ctx *c)
{
    rs_frame_ubo fu;
    rs_frame_fill(&c->sc, &c->m.params, c->w, c->h, &fu);
    c->st.frames = c->a.frames;
    c->st.ms = rs_calloc((size_t)c->a.frames * (size_t)c->m.n_passes, sizeof(double));
    c->st.frame_ms = rs_calloc((size_t)c->a.frames, sizeof(double));
    c->st.frame_cpu_ms = rs_calloc((size_t)c->a.frames, sizeof(double));
    /* With --frames N > 1 one uncounted warm-up frame comes first: the
     * drivers compile shader variants and fault in memory on first use. */
    if (c->a.frames > 1 && c->be->render(c->dev, &fu, c->first_pass, c->st.ms) != RS_OK)
        return RS_ERR;
    return render_frames(&c->a, c->be, c->dev, &fu, c->first_pass, &c->st, c->m.n_passes);
}

/* Every attachment of every pass back into layers, in file order. */
static int read_back(run_ctx *c)
{
    size_t max_px = (size_t)(c->w > c->rsm ? c->w : c->rsm) * (size_t)(c->h > c->rsm ? c->h : c->rsm);
    float *buf = rs_malloc(max_px * 4 * sizeof(float));
    int rc = RS_OK;
    for (int i = 0; i < c->m.n_passes && rc == RS_OK; i++) {
        const rt_pass_desc *p = &c->m.passes[i];
        int pw, ph;
        pass_size(p, c->w, c->h, c->rsm, &pw, &ph);
        c->layers[i] = rs_calloc((size_t)p->n_outputs, sizeof(rs_layer));
        for (int k = 0; k < p->n_outputs && rc == RS_OK; k++) {
            int ch = rt_format_channels(p->outputs[k].format);
            rs_layer_init(&c->layers[i][k], p->outputs[k].name, pw, ph, ch,
                          rt_format_is_depth(p->outputs[k].format));
            rc = c->be->read(c->dev, i, k, buf);
            if (rc == RS_OK)
                flip_rows(buf, c->layers[i][k].data, pw, ph, ch);
        }
    }
    free(buf);
    c->be->destroy(c->dev);
    c->dev = NULL;
    return rc;
}

static int write_run_folder(run_ctx *c)
{
    const char *dir = c->stage.tmp_dir;
    for (int i = 0; i < c->m.n_passes; i++) {
        const rt_pass_desc *p = &c->m.passes[i];
        char *name = rs_sprintf("%s.exr", p->name);
        char *path = rs_path_join(dir, name);
        int r = rs_exr_write(path, c->layers[i], p->n_outputs);
        free(path);
        free(name);
        if (r != RS_OK || write_previews(dir, p, c->layers[i]) != RS_OK)
            return RS_ERR;
    }
    if (write_overview(dir, &c->m, c->layers) != RS_OK)
        return RS_ERR;
    c->st.wall_ms = (rs_now() - c->t0) * 1000.0;
    if (write_json(dir, &c->a, &c->m, &c->sc, c->w, c->h, c->rsm, &c->st, c->first_pass) != RS_OK)
        return RS_ERR;
    c->staged = 0;
    return rs_stage_commit(&c->stage);
}

int run_main(int argc, char **argv)
{
    run_ctx *c = rs_calloc(1, sizeof *c);
    c->t0 = rs_now();
    keep_freed_heap();
    int rc = parse_args(argc, argv, &c->a);
    if (rc == RS_OK)
        rc = load_manifest(c);
    if (rc == RS_OK)
        rc = load_scene_and_sizes(c);
    if (rc == RS_OK)
        rc = load_inputs_from(c);
    if (rc == RS_OK)
        rc = open_device(c);
    if (rc == RS_OK)
        rc = render_all(c);
    if (rc == RS_OK)
        rc = read_back(c);
    if (rc == RS_OK)
        rc = write_run_folder(c);
    if (rc == RS_OK && c->a.frames > 1)
        print_times(&c->m, &c->st, c->first_pass);
    run_ctx_free(c);
    free(c);
    return rc == RS_OK ? 0 : RS_EXIT_BAD_INPUT;
}
