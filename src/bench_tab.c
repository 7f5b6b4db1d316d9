/* bench_tab.c — the bench tables that two issues ask for, each with the
 * command that reproduces it (the children are the same `rsmc gen` and
 * `rsmc run` a user would start; src/bench.h):
 *   presets (issue 12 item 6)  --preset seed vs --preset fast per scene on
 *       gl and vk: per-pass times, the fast/seed frame ratio and what fast
 *       costs in the image (PSNR over the covered pixels, the share of
 *       8-bit pixels that change by more than 8, the re-gathered share);
 *   modes (issue 14 item 5)    --mode baked vs spec vs dynamic per pass on
 *       vk and gl-spirv (the gl backend takes no spec manifest);
 *   sweep (issue 14 item 3)    the 16-variant gen --sweep, baked vs spec:
 *       wall and CPU time of the gen process.
 * Every goal the issues set is marked met / not met in bench.md and is a
 * boolean in bench.json. Times alternate between the variants compared, in
 * rounds, so that a change in the load of the machine falls on all. */
#define _GNU_SOURCE
#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "bench.h"
#include "diffcore.h"
#include "image.h"
#include "paths.h"

/* The issues' goals. */
#define GOAL_FAST_RATIO 0.45 /* fast/seed frame time, at most */
#define GOAL_PSNR_IND 38.0   /* dB, lighting.indirect over covered pixels, at least */
#define GOAL_PSNR_COLOR 45.0 /* dB, lighting.color over the same pixels, at least */
#define GOAL_SHARE8 0.001    /* share of 8-bit pixels changed by > 8, at most */
#define GOAL_DYN_RATIO 1.3   /* dynamic/baked on the final pass, at least */
#define GOAL_SPEC_RATIO 1.05 /* spec/baked on the final pass, at most */
#define GOAL_SWEEP_RATIO 5.0 /* baked/spec sweep time, at least */
#define SHARE8_THRESH 8      /* an 8-bit channel differing by more than this */
#define TAB_FRAMES 3         /* --frames of every run of these tables */
/* A scene INI of the scenes folder takes part when its model file is at most this big: the
 * larger models (bunny-144k 14 MB, conference 27 MB) would take the presets
 * table past ~10 minutes on a loaded 2-core machine. */
#define TAB_MODEL_MAX_BYTES (8L << 20)

/* The sweep's three ways: baked and spec cold (--no-cache), and spec with
 * the module cache warm from a run of other values (gen keeps spec modules
 * in CACHE/modules) while every variant of the sweep is new to the cache. */
enum { SW_BAKED, SW_SPEC, SW_SPEC_WARM, N_SW };
static const char *const sweep_modes[N_SW] = {"baked", "spec", "spec_warm_modules"};

const char *mark(int met)
{
    return met ? "met" : "NOT met";
}

/* ------------------------------------------------------------ scenes */

/* The model path of a scene INI ([model] path = ...), "$RSMC_SCENES/"
 * expanded; malloc'd, or NULL (none, or RSMC_SCENES unset for it). */
static char *ini_model_path(const char *ini)
{
    char *text = rs_read_file_quiet(ini, NULL), *out = NULL;
    int in_model = 0;
    for (char *line = text ? strtok(text, "\n") : NULL; line && !out; line = strtok(NULL, "\n")) {
        line += strspn(line, " \t");
        if (line[0] == '[')
            in_model = !strncmp(line, "[model]", 7);
        else if (in_model && !strncmp(line, "path", 4) && strchr(line, '=')) {
            char *v = strchr(line, '=') + 1;
            v += strspn(v, " \t");
            v[strcspn(v, " \t\r;")] = 0;
            const char *env = getenv("RSMC_SCENES");
            if (!strncmp(v, "$RSMC_SCENES/", 13))
                out = env && env[0] ? rs_path_join(env, v + 13) : NULL;
            else if (v[0] == '/')
                out = rs_strdup(v);
            else {
                char *dir = rs_dirname(ini);
                out = rs_path_join(dir, v);
                free(dir);
            }
            break;
        }
    }
    free(text);
    return out;
}

static int cmp_str(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

/* The scene INIs of the bundled scenes folder, sorted by name (malloc'd names, *n of them). */
static char **scene_inis(int *n)
{
    *n = 0;
    char *dir = rs_data_dir("scenes", "cornell-box/cornell.ini");
    DIR *d = dir ? opendir(dir) : NULL;
    char **names = rs_calloc(TAB_MAX_SCENES * 2, sizeof *names);
    for (struct dirent *de; d && (de = readdir(d)) != NULL && *n < TAB_MAX_SCENES * 2;) {
        size_t len = strlen(de->d_name);
        if (len > 4 && !strcmp(de->d_name + len - 4, ".ini"))
            names[(*n)++] = rs_path_join(dir, de->d_name);
    }
    if (d)
        closedir(d);
    free(dir);
    qsort(names, (size_t)*n, sizeof *names, cmp_str);
    return names;
}

/* The scenes of the presets and modes tables into PATHS (malloc'd, the
 * count returned): cornell; then, but for --quick, each INI of the scenes folder whose
 * model file exists and is at most TAB_MODEL_MAX_BYTES. What was left out
 * and why goes to WHY (when not NULL). */
int tab_scenes(int quick, char **paths, rs_buf *why)
{
    int n = 0, ni = 0;
    paths[n++] = scene_path("cornell-box/cornell.ini");
    char **inis = quick ? NULL : scene_inis(&ni);
    for (int i = 0; i < ni; i++) {
        char *model = ini_model_path(inis[i]);
        struct stat st;
        const char *base = rs_basename(inis[i]);
        if (!model || stat(model, &st) != 0) {
            if (why)
                rs_buf_printf(why, "%s%s (its model is not there: RSMC_SCENES=%s)", why->len ? "; " : "",
                              base, getenv("RSMC_SCENES") ? getenv("RSMC_SCENES") : "(unset)");
        } else if (n == TAB_MAX_SCENES) {
            if (why)
                rs_buf_printf(why, "%s%s (more than %d scenes)", why->len ? "; " : "", base, TAB_MAX_SCENES);
        } else if (st.st_size > TAB_MODEL_MAX_BYTES) {
            if (why)
                rs_buf_printf(why, "%s%s (model %.1f MB > %ld MB: time)", why->len ? "; " : "", base,
                              st.st_size / 1048576.0, TAB_MODEL_MAX_BYTES >> 20);
        } else {
            paths[n++] = rs_strdup(inis[i]);
        }
        free(model);
        free(inis[i]);
    }
    free(inis);
    return n;
}

/* A scene's short name for the tables: the INI's name without ".ini". */
void scene_label(const char *path, char *buf, size_t cap)
{
    const char *base = rs_basename(path);
    size_t n = strcspn(base, ".");
    snprintf(buf, cap, "%.*s", (int)n, base);
}

void free_scenes(char **paths, int n)
{
    for (int i = 0; i < n; i++)
        free(paths[i]);
}

int bench_tab_children(int quick, unsigned sections)
{
    const int rounds = quick ? 1 : AB_MAX_ROUNDS;
    char *sc[TAB_MAX_SCENES];
    int n = 0, ns = sections & (BS_PRESETS | BS_MODES) ? tab_scenes(quick, sc, NULL) : 0;
    free_scenes(sc, ns);
    n += sections & BS_SWEEP ? 1 + N_SW * rounds : 0;
    n += sections & BS_PRESETS ? 2 + ns * 2 * 2 * rounds : 0; /* 2 variants; gl, vk x seed, fast */
    n += sections & BS_MODES ? 3 + ns * 2 * 3 * rounds : 0;   /* 3 variants; vk, gl-spirv x 3 modes */
    return n;
}

/* ------------------------------------------------------------ sweep */

/* Empties cache folder CACHE but for its modules/ (the variant entries of
 * the last round would make the next one a copy). */
static void drop_variant_entries(const char *cache)
{
    DIR *d = opendir(cache);
    struct dirent *e;
    while (d && (e = readdir(d))) {
        if (e->d_name[0] == '.' || !strcmp(e->d_name, "modules"))
            continue;
        char *p = rs_path_join(cache, e->d_name);
        rs_remove_tree(p);
        free(p);
    }
    if (d)
        closedir(d);
}

/* One gen --sweep the way W; wall and CPU seconds into *wall, *cpu. */
static void sweep_once(bench_ctx *b, int w, const char *const sw[2], const char *cache, double *wall,
                       double *cpu)
{
    char *out = rs_sprintf("%s/sweep-%s", b->work, sweep_modes[w]);
    const char *extra[] = {"--mode", w == SW_BAKED ? "baked" : "spec", "--sweep", sw[0], "--sweep", sw[1],
                           NULL};
    if (w == SW_SPEC_WARM)
        drop_variant_entries(cache);
    *wall = run_gen(b, out, w == SW_SPEC_WARM ? cache : NULL, extra);
    *cpu = b->last_cpu_s;
    rs_remove_tree(out);
    free(out);
}

/* A module cache made by one spec run of a value the sweep does not take. */
static char *warm_module_cache(bench_ctx *b)
{
    char *cache = rs_sprintf("%s/sweep-cache", b->work), *out = rs_sprintf("%s/sweep-warm", b->work);
    const char *extra[] = {"--mode", "spec", "--set", "rsm.samples=50", NULL};
    if (run_gen(b, out, cache, extra) < 0) {
        free(cache);
        cache = NULL;
    }
    rs_remove_tree(out);
    free(out);
    return cache;
}

static void sweep_json(bench_ctx *b, const char *const sw[2], int variants, int rounds, double med[N_SW][2])
{
    cJSON *j = cJSON_AddObjectToObject(b->root, "gen_sweep");
    char cmd[256];
    snprintf(cmd, sizeof cmd,
             "rsmc gen --preset seed --no-cache --sweep %s --sweep %s --mode baked|spec -o X", sw[0], sw[1]);
    cJSON_AddStringToObject(j, "command", cmd);
    cJSON_AddNumberToObject(j, "variants", variants);
    cJSON_AddNumberToObject(j, "rounds", rounds);
    for (int m = 0; m < N_SW; m++) {
        cJSON *e = cJSON_AddObjectToObject(j, sweep_modes[m]);
        cJSON_AddNumberToObject(e, "wall_s", med[m][0]);
        cJSON_AddNumberToObject(e, "cpu_s", med[m][1]);
    }
    cJSON_AddNumberToObject(j, "baked_over_spec_wall", med[0][0] / med[1][0]);
    cJSON_AddNumberToObject(j, "baked_over_spec_cpu", med[0][1] / med[1][1]);
    cJSON_AddNumberToObject(j, "baked_over_spec_warm_modules_wall", med[0][0] / med[SW_SPEC_WARM][0]);
    cJSON_AddNumberToObject(j, "baked_over_spec_warm_modules_cpu", med[0][1] / med[SW_SPEC_WARM][1]);
    cJSON_AddNumberToObject(j, "goal_min", GOAL_SWEEP_RATIO);
    cJSON_AddBoolToObject(j, "goal_met_wall", med[0][0] / med[1][0] >= GOAL_SWEEP_RATIO);
    cJSON_AddBoolToObject(j, "goal_met_cpu", med[0][1] / med[1][1] >= GOAL_SWEEP_RATIO);
    cJSON_AddNumberToObject(j, "baseline_s", b->base_stage_s >= 0 ? b->base_stage_s * variants : -1);
    cJSON *g = cJSON_GetObjectItem(b->root, "generator");
    if (g && variants == 16) { /* the generator table's figures of before */
        cJSON_AddNumberToObject(g, "sweep16_s", med[0][0]);
        cJSON_AddNumberToObject(g, "sweep16_baseline_s", b->base_stage_s >= 0 ? b->base_stage_s * 16 : -1);
    }
}

/* gen --sweep of 16 variants (2 x 2 with --quick), --mode baked vs spec,
 * alternating rounds; medians of the wall time and of the gen process's CPU
 * time (user + sys, wait4), against the glslangValidator baseline when the
 * generator section measured it. */
void bench_gen_sweep(bench_ctx *b)
{
    static const char *const full[2] = {"rsm.samples=64,100,151,200", "ssao.kernel=16,32,48,64"};
    static const char *const quick[2] = {"rsm.samples=64,100", "ssao.kernel=16,32"};
    const char *const *sw = b->quick ? quick : full;
    const int rounds = b->quick ? 1 : AB_MAX_ROUNDS, variants = b->quick ? 4 : 16;
    double t[N_SW][2][AB_MAX_ROUNDS], med[N_SW][2]; /* [way][wall, cpu][round] */
    char *cache = warm_module_cache(b);
    for (int k = 0; k < rounds && cache && !b->failed; k++)
        for (int m = 0; m < N_SW; m++)
            sweep_once(b, m, sw, cache, &t[m][0][k], &t[m][1][k]);
    if (cache)
        rs_remove_tree(cache);
    free(cache);
    if (b->failed)
        return;
    for (int m = 0; m < N_SW; m++)
        for (int c = 0; c < 2; c++)
            med[m][c] = median(t[m][c], rounds);
    rs_buf_printf(
        &b->md,
        "## gen --sweep, %d variants, --mode baked vs spec (issue 14 item 3)\n\n"
        "`rsmc gen --preset seed --no-cache --sweep %s --sweep %s --mode baked|spec -o X`; "
        "%d alternating round(s), medians; CPU = user + sys of the gen process (wait4)\n\n"
        "| mode | wall s | CPU s |\n|---|---:|---:|\n| baked | %.3f | %.3f |\n| spec | %.3f | %.3f |\n"
        "| spec, module cache warm (`--cache C` after one `--mode spec --set rsm.samples=50` into C; "
        "every variant new) | %.3f | %.3f |\n",
        variants, sw[0], sw[1], rounds, med[0][0], med[0][1], med[1][0], med[1][1], med[2][0], med[2][1]);
    double rw = med[0][0] / med[1][0], rc = med[0][1] / med[1][1];
    rs_buf_printf(&b->md, "| baked/spec (goal >= %.0fx) | %.2fx (%s) | %.2fx (%s) |\n", GOAL_SWEEP_RATIO, rw,
                  mark(rw >= GOAL_SWEEP_RATIO), rc, mark(rc >= GOAL_SWEEP_RATIO));
    rw = med[0][0] / med[2][0], rc = med[0][1] / med[2][1];
    /* not the goal's condition (the same sweep, cold): no mark */
    rs_buf_printf(&b->md, "| baked (cold) / spec with the modules warm | %.2fx | %.2fx |\n", rw, rc);
    if (b->base_stage_s >= 0)
        rs_buf_printf(
            &b->md, "| baseline for %d variants (%d x the seed variant's glslangValidator time) | %.3f | |\n",
            variants, variants, b->base_stage_s * variants);
    rs_buf_puts(&b->md, "\n");
    sweep_json(b, sw, variants, rounds, med);
}

/* ------------------------------------------------------------ presets */

typedef struct preset_metrics {
    long covered;      /* pixels where the seed's lighting.indirect a > 0.5 */
    double psnr_ind;   /* dB over those pixels */
    double psnr_color; /* dB over those pixels */
    double share8;     /* of the 8-bit lighting.color previews, > SHARE8_THRESH */
    double regathered; /* mean of the fast run's lighting.regather */
} preset_metrics;

/* The lit pass's EXR (b->lit) of run folder DIR, its layers into *ls; RS_ERR with
 * one line (b->failed) when it cannot be read or lacks one of NEED. */
static int read_final(bench_ctx *b, const char *dir, const char *const *need, rs_layer **ls, int *n)
{
    const char *pass = b->lit;
    char *p = rs_sprintf("%s/%s.exr", dir, pass);
    int rc = rs_exr_read(p, ls, n);
    for (; rc == RS_OK && *need; need++)
        if (rs_layer_find(*ls, *n, *need) < 0) {
            rs_error("bench: %s: no layer '%s' (the presets table needs %s.%s)", p, *need, pass, *need);
            rs_layers_free(*ls, *n);
            *ls = NULL;
            *n = 0;
            rc = RS_ERR;
        }
    b->failed |= rc != RS_OK;
    free(p);
    return rc;
}

/* The share of the 8-bit previews of the lit pass's color (the PNG each
 * run writes: png/PASS.color.png) that differ by more than SHARE8_THRESH. */
static double preview_share8(bench_ctx *b, const char *dir_a, const char *dir_b)
{
    const char *pass = b->lit;
    char *pa = rs_sprintf("%s/png/%s.color.png", dir_a, pass),
         *pb = rs_sprintf("%s/png/%s.color.png", dir_b, pass);
    int wa, ha, ca, wb, hb, cb;
    uint8_t *a = NULL, *bb = NULL;
    double share = NAN;
    if (rs_png_read(pa, &wa, &ha, &ca, &a) == RS_OK && rs_png_read(pb, &wb, &hb, &cb, &bb) == RS_OK) {
        if (wa == wb && ha == hb && ca == cb)
            share = rs_diff_share8(a, bb, wa, ha, ca, SHARE8_THRESH);
        else
            rs_error("bench: %s and %s differ in size", pa, pb);
    }
    b->failed |= isnan(share);
    free(a);
    free(bb);
    free(pa);
    free(pb);
    return share;
}

/* The image metrics of the fast run in DIR_F against the seed run in DIR_S. */
static void preset_metrics_of(bench_ctx *b, const char *dir_s, const char *dir_f, preset_metrics *pm)
{
    static const char *const need_s[] = {"color", "indirect", NULL};
    static const char *const need_f[] = {"color", "indirect", "regather", NULL};
    rs_layer *ls = NULL, *lf = NULL;
    int ns = 0, nf = 0;
    memset(pm, 0, sizeof *pm);
    pm->psnr_ind = pm->psnr_color = pm->share8 = pm->regathered = NAN;
    if (read_final(b, dir_s, need_s, &ls, &ns) != RS_OK || read_final(b, dir_f, need_f, &lf, &nf) != RS_OK) {
        rs_layers_free(ls, ns);
        return;
    }
    const rs_layer *si = &ls[rs_layer_find(ls, ns, "indirect")], *sc = &ls[rs_layer_find(ls, ns, "color")];
    const rs_layer *fi = &lf[rs_layer_find(lf, nf, "indirect")], *fc = &lf[rs_layer_find(lf, nf, "color")];
    const rs_layer *rg = &lf[rs_layer_find(lf, nf, "regather")];
    rs_metrics m;
    rs_tol tol = {0.01, 0.001}; /* unused: only the PSNR is reported */
    if (si->w == fi->w && si->h == fi->h && sc->w == si->w && sc->h == si->h) {
        pm->covered = rs_diff_covered(si, fi, si, tol, &m);
        pm->psnr_ind = m.identical ? INFINITY : m.psnr;
        rs_diff_covered(sc, fc, si, tol, &m);
        pm->psnr_color = m.identical ? INFINITY : m.psnr;
    }
    double sum = 0;
    for (long i = 0; i < (long)rg->w * rg->h; i++)
        sum += rg->data[i * rg->channels];
    pm->regathered = sum / ((double)rg->w * rg->h);
    pm->share8 = preview_share8(b, dir_s, dir_f);
    rs_layers_free(ls, ns);
    rs_layers_free(lf, nf);
}

static void md_preset_header(bench_ctx *b)
{
    rs_buf_puts(&b->md, "| scene, backend, preset |");
    for (int i = 0; i < b->n_passes; i++)
        rs_buf_printf(&b->md, " %s |", b->passes[i]);
    rs_buf_printf(
        &b->md,
        " frame | wall | fast/seed (<= %.2f) | PSNR indirect, covered (>= %.0f dB) | PSNR color, covered "
        "(>= %.0f dB) | 8-bit pixels > %d (<= %.1f %%) | re-gathered |\n|---|",
        GOAL_FAST_RATIO, GOAL_PSNR_IND, GOAL_PSNR_COLOR, SHARE8_THRESH, GOAL_SHARE8 * 100);
    for (int i = 0; i < b->n_passes + 7; i++)
        rs_buf_puts(&b->md, "---:|");
    rs_buf_puts(&b->md, "\n");
}

/* A per-pass row (md_run_row) with the metric cells TAIL after it. */
static void md_row_with(bench_ctx *b, const char *label, const cJSON *run, const char *tail)
{
    md_run_row(b, label, run);
    if (b->md.len && b->md.data[b->md.len - 1] == '\n')
        b->md.data[--b->md.len] = 0;
    rs_buf_printf(&b->md, "%s\n", tail);
}

/* JSON numbers cannot be infinite: an identical image has PSNR null. */
static void add_db(cJSON *e, const char *key, double db)
{
    if (isfinite(db))
        cJSON_AddNumberToObject(e, key, db);
    else
        cJSON_AddNullToObject(e, key);
}

static cJSON *preset_json(const bench_ctx *b, const cJSON *rs, const cJSON *rf, const char *scene,
                          const char *be, int size, const preset_metrics *pm)
{
    cJSON *e = cJSON_CreateObject();
    cJSON_AddStringToObject(e, "scene", scene);
    cJSON_AddStringToObject(e, "backend", be);
    cJSON_AddItemToObject(e, "seed", json_run_entry(b, rs, be, scene, size, "seed"));
    cJSON_AddItemToObject(e, "fast", json_run_entry(b, rf, be, scene, size, "fast"));
    double ratio = frame_ms(rf) / frame_ms(rs);
    cJSON_AddNumberToObject(e, "fast_over_seed", ratio);
    add_db(e, "psnr_indirect_db", pm->psnr_ind);
    add_db(e, "psnr_color_db", pm->psnr_color);
    cJSON_AddNumberToObject(e, "covered_pixels", (double)pm->covered);
    cJSON_AddNumberToObject(e, "share_8bit_over", pm->share8);
    cJSON_AddNumberToObject(e, "regathered", pm->regathered);
    cJSON *g = cJSON_AddObjectToObject(e, "goals_met");
    cJSON_AddBoolToObject(g, "fast_over_seed", ratio <= GOAL_FAST_RATIO);
    cJSON_AddBoolToObject(g, "psnr_indirect", pm->psnr_ind >= GOAL_PSNR_IND);
    cJSON_AddBoolToObject(g, "psnr_color", pm->psnr_color >= GOAL_PSNR_COLOR);
    cJSON_AddBoolToObject(g, "share_8bit", pm->share8 <= GOAL_SHARE8);
    return e;
}

static void md_preset_rows(bench_ctx *b, const char *label, const char *be, const cJSON *rs, const cJSON *rf,
                           const preset_metrics *pm)
{
    char l1[128], l2[128], tail[512];
    snprintf(l1, sizeof l1, "%s, %s, seed", label, be);
    snprintf(l2, sizeof l2, "%s, %s, fast", label, be);
    md_row_with(b, l1, rs, " | | | | |");
    double r = frame_ms(rf) / frame_ms(rs);
    snprintf(tail, sizeof tail, " %.3f (%s) | %.2f (%s) | %.2f (%s) | %.3f %% (%s) | %.3f %% |", r,
             mark(r <= GOAL_FAST_RATIO), pm->psnr_ind, mark(pm->psnr_ind >= GOAL_PSNR_IND), pm->psnr_color,
             mark(pm->psnr_color >= GOAL_PSNR_COLOR), pm->share8 * 100, mark(pm->share8 <= GOAL_SHARE8),
             pm->regathered * 100);
    md_row_with(b, l2, rf, tail);
}

/* ROUNDS alternating seed / fast runs of one scene on backend BE (folders
 * kept), the metrics of the two runs with the median frame, one table row
 * each and a JSON entry into ARR. */
static void preset_pair(bench_ctx *b, char *const sh[2], const char *scene, const char *be, int size,
                        int rounds, cJSON *arr)
{
    cJSON *runs[2][AB_MAX_ROUNDS] = {{0}};
    char label[64], tags[2][AB_MAX_ROUNDS][128];
    scene_label(scene, label, sizeof label);
    for (int k = 0; k < rounds; k++)
        for (int v = 0; v < 2; v++) {
            snprintf(tags[v][k], sizeof tags[v][k], "presets-%s-%s-%s-%d", label, be, v ? "fast" : "seed", k);
            runs[v][k] = run_kept(b, sh[v], be, scene, size, tags[v][k]);
        }
    int is = median_run(runs[0], rounds, NULL), iff = median_run(runs[1], rounds, NULL);
    if (!b->failed && is >= 0 && iff >= 0) {
        char *ds = run_dir(b, tags[0][is]), *df = run_dir(b, tags[1][iff]);
        preset_metrics pm;
        preset_metrics_of(b, ds, df, &pm);
        if (!b->failed) {
            md_preset_rows(b, label, be, runs[0][is], runs[1][iff], &pm);
            cJSON_AddItemToArray(arr, preset_json(b, runs[0][is], runs[1][iff], label, be, size, &pm));
        }
        free(ds);
        free(df);
    }
    for (int k = 0; k < rounds; k++)
        for (int v = 0; v < 2; v++) {
            char *d = run_dir(b, tags[v][k]);
            rs_remove_tree(d);
            free(d);
            cJSON_Delete(runs[v][k]);
        }
}

/* The members the presets and modes tables share: the command, sizes, frames, rounds. */
void tab_json_head(cJSON *j, const char *cmd, int size, int rsm, int rounds)
{
    cJSON_AddStringToObject(j, "command", cmd);
    cJSON_AddNumberToObject(j, "size", size);
    cJSON_AddNumberToObject(j, "rsm_size", rsm);
    cJSON_AddNumberToObject(j, "frames", TAB_FRAMES);
    cJSON_AddNumberToObject(j, "rounds", rounds);
}

static void presets_json_head(bench_ctx *b, cJSON *j, int size, int rsm, int rounds, const char *skipped)
{
    char cmd[256];
    snprintf(cmd, sizeof cmd,
             "rsmc gen --preset seed|fast --set rsm.size=%d -o X; rsmc run --shaders X --backend gl|vk SCENE "
             "-W %d -H %d --frames %d -o RUN",
             rsm, size, size, TAB_FRAMES);
    tab_json_head(j, cmd, size, rsm, rounds);
    cJSON_AddStringToObject(j, "scenes_left_out", skipped);
    cJSON *g = cJSON_AddObjectToObject(j, "goals");
    cJSON_AddNumberToObject(g, "fast_over_seed_max", GOAL_FAST_RATIO);
    cJSON_AddNumberToObject(g, "psnr_indirect_min_db", GOAL_PSNR_IND);
    cJSON_AddNumberToObject(g, "psnr_color_min_db", GOAL_PSNR_COLOR);
    cJSON_AddNumberToObject(g, "share_8bit_max", GOAL_SHARE8);
    cJSON_AddNumberToObject(g, "share_8bit_threshold", SHARE8_THRESH);
}

/* Issue 12 item 6: --preset seed vs fast per scene on gl and vk. */
/* The tables compare the lit pass (b->lit): without one, one line and the
 * bench fails. */
static int need_lit(bench_ctx *b, const char *section)
{
    if (b->lit[0])
        return 1;
    rs_error("bench: %s: no pass of the manifest writes both 'color' and 'indirect' (the lit image)",
             section);
    b->failed = 1;
    return 0;
}

void bench_presets(bench_ctx *b)
{
    if (!need_lit(b, "presets"))
        return;
    const int size = b->quick ? 64 : 768, rsm = b->quick ? 128 : 768, rounds = b->quick ? 1 : AB_MAX_ROUNDS;
    char set[32];
    snprintf(set, sizeof set, "rsm.size=%d", rsm);
    const char *const xs[] = {"--set", set, NULL}, *const xf[] = {"--preset", "fast", "--set", set, NULL};
    char *sh[2] = {gen_variant(b, "presets-seed", xs), gen_variant(b, "presets-fast", xf)};
    char *scenes[TAB_MAX_SCENES];
    rs_buf why = {0};
    int ns = tab_scenes(b->quick, scenes, &why);
    const char *skipped = why.data ? why.data : "none";
    cJSON *j = cJSON_AddObjectToObject(b->root, "seed_vs_fast");
    presets_json_head(b, j, size, rsm, rounds, b->quick ? "all but cornell (--quick)" : skipped);
    rs_buf_printf(&b->md,
                  "## --preset seed vs --preset fast (issue 12 item 6)\n\n"
                  "`rsmc gen --preset seed|fast --set rsm.size=%d -o X; rsmc run --shaders X --backend gl|vk "
                  "SCENE -W %d -H %d --frames %d`; %d alternating round(s), the run with the median frame. "
                  "Covered = the pixels where the seed's %s.indirect a = 1 (PSNR peak: the seed's max rgb "
                  "there); 8-bit = the PNG previews %s.color.png; re-gathered = mean of the fast run's "
                  "%s.regather. Scenes left out: %s.\n\n",
                  rsm, size, size, TAB_FRAMES, rounds, b->lit, b->lit, b->lit,
                  b->quick ? "all but cornell (--quick)" : skipped);
    md_preset_header(b);
    cJSON *arr = cJSON_AddArrayToObject(j, "rows");
    const int frames = b->frames;
    b->frames = TAB_FRAMES;
    static const char *const bes[] = {"gl", "vk"};
    for (int s = 0; s < ns && sh[0] && sh[1]; s++)
        for (int be = 0; be < 2 && !b->failed; be++)
            preset_pair(b, sh, scenes[s], bes[be], size, rounds, arr);
    b->frames = frames;
    rs_buf_puts(&b->md, "\n");
    free_scenes(scenes, ns);
    rs_buf_free(&why);
    free(sh[0]);
    free(sh[1]);
}

/* ------------------------------------------------------------ modes */

static const char *const mode_names[3] = {"baked", "spec", "dynamic"};

/* A run.json-like object whose passes' gpu_ms_median are the medians, per
 * pass, of the N runs (for md_run_row and json_run_entry). */
static cJSON *median_of_runs(const bench_ctx *b, cJSON *const *runs, int n)
{
    cJSON *out = cJSON_CreateObject(), *ps = cJSON_AddArrayToObject(out, "passes");
    for (int i = 0; i < b->n_passes; i++) {
        double v[AB_MAX_ROUNDS];
        int m = 0;
        for (int k = 0; k < n; k++)
            if (runs[k])
                v[m++] = pass_ms(runs[k], b->passes[i]);
        cJSON *p = cJSON_CreateObject();
        cJSON_AddStringToObject(p, "name", b->passes[i]);
        cJSON_AddNumberToObject(p, "gpu_ms_median", m ? median(v, m) : NAN);
        cJSON_AddItemToArray(ps, p);
    }
    double w[AB_MAX_ROUNDS];
    int m = 0;
    for (int k = 0; k < n; k++)
        if (runs[k])
            w[m++] = wall_ms(runs[k]);
    cJSON_AddNumberToObject(out, "frame_wall_ms_median", m ? median(w, m) : NAN);
    if (n && runs[0])
        cJSON_AddItemToObject(out, "triangles",
                              cJSON_Duplicate(cJSON_GetObjectItem(runs[0], "triangles"), 1));
    return out;
}

/* dynamic/baked and spec/baked on the lit pass (lighting), as a row of RATIOS (md)
 * and an entry of ARR. */
static void mode_ratios(const bench_ctx *b, cJSON *const med[3], const char *label, const char *be,
                        rs_buf *ratios, cJSON *arr)
{
    const char *pass = b->lit;
    double base = pass_ms(med[0], pass), rs = pass_ms(med[1], pass) / base, rd = pass_ms(med[2], pass) / base;
    rs_buf_printf(ratios, "| %s, %s | %s | %.3f | %.3f | %.2fx (%s) | %.3f | %.2fx (%s) |\n", label, be, pass,
                  base, pass_ms(med[2], pass), rd, mark(rd >= GOAL_DYN_RATIO), pass_ms(med[1], pass), rs,
                  mark(rs <= GOAL_SPEC_RATIO));
    cJSON *e = cJSON_CreateObject();
    cJSON_AddStringToObject(e, "scene", label);
    cJSON_AddStringToObject(e, "backend", be);
    cJSON_AddStringToObject(e, "pass", pass);
    for (int m = 0; m < 3; m++) {
        char key[32];
        snprintf(key, sizeof key, "%s_ms", mode_names[m]);
        cJSON_AddNumberToObject(e, key, pass_ms(med[m], pass));
    }
    cJSON_AddNumberToObject(e, "dynamic_over_baked", rd);
    cJSON_AddNumberToObject(e, "spec_over_baked", rs);
    cJSON_AddBoolToObject(e, "goal_dynamic_met", rd >= GOAL_DYN_RATIO);
    cJSON_AddBoolToObject(e, "goal_spec_met", rs <= GOAL_SPEC_RATIO);
    cJSON_AddItemToArray(arr, e);
}

/* ROUNDS rounds of the three modes alternating on one scene and backend;
 * per-pass medians as rows, the ratios into RATIOS and J. */
static void mode_scene(bench_ctx *b, char *const sh[3], const char *scene, const char *be, int size,
                       int rounds, rs_buf *ratios, cJSON *j)
{
    cJSON *runs[3][AB_MAX_ROUNDS] = {{0}}, *med[3];
    char label[64];
    scene_label(scene, label, sizeof label);
    for (int k = 0; k < rounds; k++)
        for (int m = 0; m < 3; m++) {
            char tag[128];
            snprintf(tag, sizeof tag, "modes-%s-%s-%s-%d", label, be, mode_names[m], k);
            runs[m][k] = run_once(b, sh[m], be, scene, size, tag);
        }
    for (int m = 0; m < 3; m++) {
        med[m] = median_of_runs(b, runs[m], rounds);
        if (!b->failed) {
            char row[128];
            snprintf(row, sizeof row, "%s, %s, %s", label, be, mode_names[m]);
            md_run_row(b, row, med[m]);
            cJSON_AddItemToArray(cJSON_GetObjectItem(j, "rows"),
                                 json_run_entry(b, med[m], be, label, size, mode_names[m]));
        }
    }
    if (!b->failed)
        mode_ratios(b, med, label, be, ratios, cJSON_GetObjectItem(j, "ratios"));
    for (int m = 0; m < 3; m++) {
        cJSON_Delete(med[m]);
        for (int k = 0; k < rounds; k++)
            cJSON_Delete(runs[m][k]);
    }
}

static cJSON *modes_json_head(bench_ctx *b, int size, int rsm, int rounds)
{
    cJSON *j = cJSON_AddObjectToObject(b->root, "modes");
    char cmd[256];
    snprintf(cmd, sizeof cmd,
             "rsmc gen --preset seed --set rsm.size=%d --mode baked|spec|dynamic -o X; rsmc run --shaders X "
             "--backend vk|gl-spirv SCENE -W %d -H %d --frames %d -o RUN",
             rsm, size, size, TAB_FRAMES);
    tab_json_head(j, cmd, size, rsm, rounds);
    cJSON_AddNumberToObject(j, "goal_dynamic_over_baked_min", GOAL_DYN_RATIO);
    cJSON_AddNumberToObject(j, "goal_spec_over_baked_max", GOAL_SPEC_RATIO);
    cJSON_AddArrayToObject(j, "rows");
    cJSON_AddArrayToObject(j, "ratios");
    return j;
}

/* Issue 14 item 5: --mode baked vs spec vs dynamic per pass, vk and gl-spirv. */
void bench_modes(bench_ctx *b)
{
    if (!need_lit(b, "modes"))
        return;
    const int size = b->quick ? 64 : 256, rsm = b->quick ? 128 : 512, rounds = b->quick ? 1 : AB_MAX_ROUNDS;
    char set[32], *sh[3];
    snprintf(set, sizeof set, "rsm.size=%d", rsm);
    for (int m = 0; m < 3; m++) {
        const char *const x[] = {"--set", set, "--mode", mode_names[m], NULL};
        char tag[32];
        snprintf(tag, sizeof tag, "modes-%s", mode_names[m]);
        sh[m] = gen_variant(b, tag, x);
    }
    char *scenes[TAB_MAX_SCENES];
    rs_buf why = {0}, ratios = {0};
    int ns = tab_scenes(b->quick, scenes, &why);
    cJSON *j = modes_json_head(b, size, rsm, rounds);
    rs_buf_printf(
        &b->md,
        "## --mode baked vs spec vs dynamic, per pass (issue 14 item 5)\n\n"
        "`rsmc gen --preset seed --set rsm.size=%d --mode baked|spec|dynamic -o X; rsmc run --shaders X "
        "--backend vk|gl-spirv SCENE -W %d -H %d --frames %d`; %d round(s) with the three modes "
        "alternating, the median per pass (frame = their sum). No gl: it takes no spec manifest. "
        "Scenes left out: %s.\n\n",
        rsm, size, size, TAB_FRAMES, rounds,
        b->quick   ? "all but cornell (--quick)"
        : why.data ? why.data
                   : "none");
    md_run_header(b, "scene, backend, mode");
    const int frames = b->frames;
    b->frames = TAB_FRAMES;
    static const char *const bes[] = {"vk", "gl-spirv"};
    for (int s = 0; s < ns && sh[0] && sh[1] && sh[2]; s++)
        for (int be = 0; be < 2 && !b->failed; be++)
            mode_scene(b, sh, scenes[s], bes[be], size, rounds, &ratios, j);
    b->frames = frames;
    rs_buf_printf(
        &b->md,
        "\n| scene, backend | pass | baked ms | dynamic ms | dynamic/baked (goal >= %.1fx) | spec ms | "
        "spec/baked (goal <= %.2fx) |\n|---|---|---:|---:|---:|---:|---:|\n%s\n",
        GOAL_DYN_RATIO, GOAL_SPEC_RATIO, ratios.data ? ratios.data : "");
    free_scenes(scenes, ns);
    rs_buf_free(&why);
    rs_buf_free(&ratios);
    for (int m = 0; m < 3; m++)
        free(sh[m]);
}
