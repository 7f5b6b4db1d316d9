/* diff.c — `rsmc diff RUN_A RUN_B`: attachment-by-attachment comparison of two
 * run folders with typed tolerances (see diffcore.h for the metrics).
 *
 *   rsmc diff RUN_A RUN_B [-o DIR] [--tolerances FILE.ini] [--same]
 *
 * Compares every attachment of every pass image (PASS.exr) found in either
 * folder, in the runs' own pass order (run.json "passes": A's, then any only
 * B lists), then any other *.exr by name; "first diverging pass" follows
 * that order, so a pass added to the pass table is compared and reported
 * with no change here.
 * A pass or attachment missing on one side, or differing in size or channel
 * count, is a failing row naming it. Prints one table row per attachment and
 * the last line "diff: N attachments, N within tolerance, N over".
 * --tolerances FILE.ini overrides the defaults below (tests/data/tolerances.ini).
 * --same is the determinism gate: every value must be bit-identical (two runs
 * of the same backend, variant and scene); any difference is reported as
 * nondeterminism and exits 1.
 * -o DIR (staged): heat/PASS.ATT.png (error / tolerance), img/{A,B}.PASS.ATT.png
 * previews, diff.json (every metric) and a self-contained report.html.
 * Exit: 0 all within tolerance, 1 some over (or missing), 2 bad input
 * (missing run folder, unreadable EXR, bad tolerance file). */
#include <assert.h>
#include <dirent.h>
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>
#include <ini.h>

#include "cli.h"
#include "help.h"
#include "diffcore.h"
#include "image.h"
#include "report.h"
#include "util.h"

#define RT_LAYERS_CAP 16

/* ------------------------------------------------------------------ runs */

typedef struct pass_img {
    char name[32];
    int present; /* file exists */
    rs_layer *layers;
    int n;
} pass_img;

static const rs_layer *find_layer(const pass_img *p, const char *name)
{
    for (int i = 0; i < p->n; i++)
        if (!strcmp(p->layers[i].name, name))
            return &p->layers[i];
    return NULL;
}

static int name_in(char names[][32], int n, const char *s)
{
    for (int i = 0; i < n; i++)
        if (!strcmp(names[i], s))
            return 1;
    return 0;
}

static int cmp_str(const void *a, const void *b)
{
    return strcmp((const char *)a, (const char *)b);
}

/* Adds NAME to NAMES (cap CAP) unless it is there already. */
static void add_name(char names[][32], int *n, int cap, const char *name)
{
    if (*n < cap && strlen(name) < 32 && !name_in(names, *n, name))
        snprintf(names[(*n)++], 32, "%s", name);
}

/* Appends the pass names of DIR/run.json ("passes": [{"name": ...}], the
 * order the run executed them) whose PASS.exr exists in DIR_A or DIR_B. A
 * folder without run.json adds nothing. */
static void add_run_passes(const char *dir, const char *dir_a, const char *dir_b, char names[][32], int *n,
                           int cap)
{
    char *p = rs_path_join(dir, "run.json");
    char *text = rs_read_file_quiet(p, NULL);
    free(p);
    cJSON *j = text ? cJSON_Parse(text) : NULL;
    free(text);
    const cJSON *passes = cJSON_GetObjectItemCaseSensitive(j, "passes"), *e;
    cJSON_ArrayForEach(e, passes)
    {
        const cJSON *nm = cJSON_GetObjectItemCaseSensitive(e, "name");
        if (!cJSON_IsString(nm) || strlen(nm->valuestring) >= 32)
            continue;
        char file[64];
        snprintf(file, sizeof(file), "%s.exr", nm->valuestring);
        char *pa = rs_path_join(dir_a, file), *pb = rs_path_join(dir_b, file);
        if (rs_file_exists(pa) || rs_file_exists(pb))
            add_name(names, n, cap, nm->valuestring);
        free(pa);
        free(pb);
    }
    cJSON_Delete(j);
}

/* Pass names of both runs: the runs' own passes in order, then other *.exr
 * files, sorted. */
static int collect_passes(const char *dir_a, const char *dir_b, char names[][32], int cap)
{
    int n = 0;
    add_run_passes(dir_a, dir_a, dir_b, names, &n, cap);
    add_run_passes(dir_b, dir_a, dir_b, names, &n, cap);
    int first_extra = n;
    const char *dirs[2] = {dir_a, dir_b};
    for (int d = 0; d < 2; d++) {
        DIR *dh = opendir(dirs[d]);
        if (!dh)
            continue;
        struct dirent *e;
        while ((e = readdir(dh)) && n < cap) {
            size_t l = strlen(e->d_name);
            if (l < 5 || l - 4 >= 32 || strcmp(e->d_name + l - 4, ".exr"))
                continue;
            char nm[32];
            memcpy(nm, e->d_name, l - 4);
            nm[l - 4] = 0;
            add_name(names, &n, cap, nm);
        }
        closedir(dh);
    }
    qsort(names + first_extra, (size_t)(n - first_extra), 32, cmp_str);
    return n;
}

static int load_pass(const char *dir, const char *pass, pass_img *out)
{
    memset(out, 0, sizeof(*out));
    snprintf(out->name, sizeof(out->name), "%s", pass);
    char file[64];
    snprintf(file, sizeof(file), "%s.exr", pass);
    char *p = rs_path_join(dir, file);
    int rc = RS_OK;
    if (rs_file_exists(p)) {
        out->present = 1;
        rc = rs_exr_read(p, &out->layers, &out->n); /* prints its error */
        if (rc != RS_OK) {
            out->layers = NULL;
            out->n = 0;
        }
    }
    free(p);
    return rc;
}

static void free_pass(pass_img *p)
{
    if (p->layers)
        rs_layers_free(p->layers, p->n);
    p->layers = NULL;
    p->n = 0;
}

/* "gl, variant 0123..., 160x160" from run.json (missing fields left out). */
static void run_info(const char *dir, char *out, size_t cap)
{
    out[0] = 0;
    char *p = rs_path_join(dir, "run.json");
    char *text = rs_read_file_quiet(p, NULL);
    free(p);
    if (!text)
        return;
    cJSON *j = cJSON_Parse(text);
    free(text);
    if (!j)
        return;
    const cJSON *be = cJSON_GetObjectItemCaseSensitive(j, "backend");
    const cJSON *vk = cJSON_GetObjectItemCaseSensitive(j, "variant_key");
    const cJSON *w = cJSON_GetObjectItemCaseSensitive(j, "width");
    const cJSON *h = cJSON_GetObjectItemCaseSensitive(j, "height");
    size_t n = 0;
    if (cJSON_IsString(be))
        n += (size_t)snprintf(out + n, cap - n, "%s", be->valuestring);
    if (cJSON_IsString(vk) && n < cap)
        n += (size_t)snprintf(out + n, cap - n, "%svariant %s", n ? ", " : "", vk->valuestring);
    if (cJSON_IsNumber(w) && cJSON_IsNumber(h) && n < cap)
        snprintf(out + n, cap - n, "%s%dx%d", n ? ", " : "", w->valueint, h->valueint);
    cJSON_Delete(j);
}

/* ------------------------------------------------------------------ output */

static int write_json(const char *path, cJSON *root)
{
    return rs_write_json(path, root);
}

static int write_preview(const char *path, const rs_layer *l)
{
    uint8_t *px = rs_malloc((size_t)l->w * l->h * 3);
    rs_preview(l, NULL, px);
    int rc = rs_png_write(path, l->w, l->h, 3, px);
    free(px);
    return rc;
}

static int write_heat(const char *path, const float *err, int w, int h)
{
    uint8_t *px = rs_malloc((size_t)w * h * 3);
    rs_diff_heat_rgb(err, w, h, px);
    int rc = rs_png_write(path, w, h, 3, px);
    free(px);
    return rc;
}

/* ------------------------------------------------------------------ command */

static void usage_err(const char *msg, const char *arg)
{
    rs_error("diff: %s%s%s (usage: %s)", msg, arg ? " " : "", arg ? arg : "", rs_help_synopsis("diff"));
}

static void add_row(rs_diff_result *r, int *cap, const rs_diff_row *row)
{
    if (r->n_rows == *cap) {
        *cap = *cap ? *cap * 2 : 16;
        r->rows = rs_realloc(r->rows, sizeof(*r->rows) * (size_t)*cap);
    }
    r->rows[r->n_rows++] = *row;
}

/* Attachments in the order the passes declare them (SPEC §3, DESIGN), then
 * unknown names alphabetically (EXR files store channels sorted by name). */
static int att_rank(const char *n)
{
    static const char *const order[] = {"position", "normal", "flux", "albedo", "lightpos",
                                        "emissive", "depth",  "ao",   "color"};
    for (size_t i = 0; i < RS_COUNT(order); i++)
        if (!strcmp(order[i], n))
            return (int)i;
    return 100;
}

static int cmp_att(const void *a, const void *b)
{
    int ra = att_rank(a), rb = att_rank(b);
    return ra != rb ? ra - rb : strcmp(a, b);
}

/* Compares one pass of both runs; with STAGE_DIR writes heatmaps and previews. */
static int diff_pass(rs_diff_result *r, int *cap, const pass_img *pa, const pass_img *pb,
                     const rs_tol_table *tol, const char *stage_dir)
{
    rs_diff_row row;
    if (!pa->present || !pb->present) {
        memset(&row, 0, sizeof(row));
        snprintf(row.pass, sizeof(row.pass), "%s", pa->name);
        row.status = RS_ROW_MISSING;
        snprintf(row.note, sizeof(row.note), "pass %s missing in run %s (%s.exr)", pa->name,
                 pa->present ? r->label_b : r->label_a, pa->name);
        add_row(r, cap, &row);
        return RS_OK;
    }
    /* attachments: A's order, then those only in B */
    int n_names = 0;
    char names[2 * RT_LAYERS_CAP][64];
    for (int i = 0; i < pa->n && n_names < RT_LAYERS_CAP; i++)
        snprintf(names[n_names++], 64, "%s", pa->layers[i].name);
    for (int i = 0; i < pb->n && n_names < 2 * RT_LAYERS_CAP; i++) {
        if (!find_layer(pa, pb->layers[i].name))
            snprintf(names[n_names++], 64, "%s", pb->layers[i].name);
    }
    qsort(names, (size_t)n_names, sizeof(names[0]), cmp_att);
    for (int i = 0; i < n_names; i++) {
        char att[64];
        memcpy(att, names[i], sizeof(att));
        att[sizeof(att) - 1] = 0;
        const rs_layer *la = find_layer(pa, att), *lb = find_layer(pb, att);
        memset(&row, 0, sizeof(row));
        snprintf(row.pass, sizeof(row.pass), "%s", pa->name);
        snprintf(row.att, sizeof(row.att), "%s", att);
        row.kind = rs_tol_kind_of(att);
        row.tol = r->same ? (rs_tol){0, 0} : rs_tol_for(tol, pa->name, att);
        const rs_layer *ls[2] = {la, lb};
        for (int s = 0; s < 2 && stage_dir; s++) {
            if (!ls[s])
                continue;
            char rel[160];
            snprintf(rel, sizeof(rel), "img/%s.%s.%s.png", s ? "B" : "A", pa->name, att);
            char *p = rs_path_join(stage_dir, rel);
            int rc = write_preview(p, ls[s]);
            free(p);
            if (rc != RS_OK)
                return RS_ERR;
            snprintf(s ? row.img_b : row.img_a, sizeof(row.img_a), "%s", rel);
        }
        if (!la || !lb) {
            row.status = RS_ROW_MISSING;
            snprintf(row.note, sizeof(row.note), "attachment %s.%s missing in run %s", pa->name, att,
                     la ? r->label_b : r->label_a);
        } else if (la->w != lb->w || la->h != lb->h) {
            row.status = RS_ROW_MISMATCH;
            snprintf(row.note, sizeof(row.note), "attachment %s.%s: size %dx%d vs %dx%d", pa->name, att,
                     la->w, la->h, lb->w, lb->h);
        } else if (la->channels != lb->channels) {
            row.status = RS_ROW_MISMATCH;
            snprintf(row.note, sizeof(row.note), "attachment %s.%s: %d channels vs %d", pa->name, att,
                     la->channels, lb->channels);
        } else {
            float *err = rs_malloc(sizeof(float) * (size_t)la->w * la->h);
            rs_diff_layers(la, lb, row.kind, row.tol, 0, &row.m, err);
            if (r->same)
                row.m.within = row.m.identical;
            row.status = row.m.within ? RS_ROW_WITHIN : RS_ROW_OVER;
            int rc = RS_OK;
            if (stage_dir) {
                snprintf(row.heat, sizeof(row.heat), "heat/%s.%s.png", pa->name, att);
                char *p = rs_path_join(stage_dir, row.heat);
                rc = write_heat(p, err, la->w, la->h);
                free(p);
            }
            free(err);
            if (rc != RS_OK)
                return RS_ERR;
        }
        add_row(r, cap, &row);
    }
    return RS_OK;
}

static int write_outputs(const rs_diff_result *r, const char *dir)
{
    cJSON *root = cJSON_CreateObject();
    cJSON_AddStringToObject(root, "run_a", r->run_a);
    cJSON_AddStringToObject(root, "run_b", r->run_b);
    cJSON_AddStringToObject(root, "info_a", r->info_a);
    cJSON_AddStringToObject(root, "info_b", r->info_b);
    cJSON_AddStringToObject(root, "mode", r->same ? "same" : "tolerance");
    cJSON_AddStringToObject(root, "psnr_peak", "max |A| (1 if A is all zero)");
    cJSON_AddNumberToObject(root, "attachments", r->n_rows);
    cJSON_AddNumberToObject(root, "within", r->n_within);
    cJSON_AddNumberToObject(root, "over", r->n_over);
    if (r->first_diverging[0])
        cJSON_AddStringToObject(root, "first_diverging_pass", r->first_diverging);
    else
        cJSON_AddNullToObject(root, "first_diverging_pass");
    cJSON *rows = cJSON_AddArrayToObject(root, "rows");
    for (int i = 0; i < r->n_rows; i++)
        cJSON_AddItemToArray(rows, rs_diff_row_json(&r->rows[i], r->same));
    char *p = rs_path_join(dir, "diff.json");
    int rc = write_json(p, root);
    free(p);
    cJSON_Delete(root);
    if (rc != RS_OK)
        return rc;
    p = rs_path_join(dir, "report.html");
    rc = rs_report_write_html(p, r);
    free(p);
    return rc;
}

static int mkdir_in(const char *dir, const char *sub)
{
    char *p = rs_path_join(dir, sub);
    int rc = rs_mkdir_p(p);
    free(p);
    return rc;
}

int diff_main(int argc, char **argv)
{
    const char *runs[2] = {NULL, NULL}, *out_dir = NULL, *tol_path = NULL;
    int same = 0, n_runs = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (!strcmp(a, "-o") || !strcmp(a, "--tolerances")) {
            if (i + 1 >= argc) {
                usage_err("missing value after", a);
                return RS_EXIT_BAD_INPUT;
            }
            if (!strcmp(a, "-o"))
                out_dir = argv[++i];
            else
                tol_path = argv[++i];
        } else if (!strcmp(a, "--same")) {
            same = 1;
        } else if (a[0] == '-' && a[1]) {
            usage_err("unknown option", a);
            return RS_EXIT_BAD_INPUT;
        } else if (n_runs < 2) {
            runs[n_runs++] = a;
        } else {
            usage_err("too many run folders:", a);
            return RS_EXIT_BAD_INPUT;
        }
    }
    if (n_runs != 2) {
        usage_err("want two run folders", NULL);
        return RS_EXIT_BAD_INPUT;
    }
    for (int i = 0; i < 2; i++) {
        if (!rs_is_dir(runs[i])) {
            rs_error("%s: run folder not found", runs[i]);
            return RS_EXIT_BAD_INPUT;
        }
    }
    rs_tol_table tol;
    rs_tol_defaults(&tol);
    if (tol_path && rs_tol_load_ini(&tol, tol_path) != RS_OK)
        return RS_EXIT_BAD_INPUT;

    char names[64][32];
    int n_pass = collect_passes(runs[0], runs[1], names, 64);
    if (n_pass == 0) {
        rs_error("%s: no pass images (*.exr) in either run folder (nor in %s)", runs[0], runs[1]);
        return RS_EXIT_BAD_INPUT;
    }

    rs_diff_result r = {.title = same ? "rsmc diff --same" : "rsmc diff",
                        .label_a = "A",
                        .label_b = "B",
                        .run_a = runs[0],
                        .run_b = runs[1],
                        .same = same};
    run_info(runs[0], r.info_a, sizeof(r.info_a));
    run_info(runs[1], r.info_b, sizeof(r.info_b));
    rs_stage st = {0};
    const char *sdir = NULL;
    int cap = 0, rc = RS_OK;
    if (out_dir) {
        if (rs_stage_begin(&st, out_dir) != RS_OK)
            return RS_EXIT_BAD_INPUT;
        sdir = st.tmp_dir;
        if (mkdir_in(sdir, "img") != RS_OK || mkdir_in(sdir, "heat") != RS_OK)
            rc = RS_ERR;
    }
    for (int i = 0; i < n_pass && rc == RS_OK; i++) {
        pass_img pa, pb;
        rc = load_pass(runs[0], names[i], &pa);
        if (rc == RS_OK)
            rc = load_pass(runs[1], names[i], &pb);
        else
            memset(&pb, 0, sizeof(pb));
        if (rc == RS_OK)
            rc = diff_pass(&r, &cap, &pa, &pb, &tol, sdir);
        free_pass(&pa);
        free_pass(&pb);
    }
    rs_diff_summarize(&r);
    if (rc == RS_OK && sdir)
        rc = write_outputs(&r, sdir);
    if (rc == RS_OK && out_dir)
        rc = rs_stage_commit(&st);
    else if (out_dir)
        rs_stage_abort(&st);
    if (rc != RS_OK) {
        free(r.rows);
        return RS_EXIT_BAD_INPUT;
    }
    rs_diff_print_table(stdout, &r);
    printf("(psnr peak = max |A| per attachment, 1 if A is all zero; x,y from the top-left)\n");
    if (r.first_diverging[0])
        printf("first diverging pass: %s\n", r.first_diverging);
    if (same)
        printf("diff --same: %d attachments, %d bit-identical, %d differ%s\n", r.n_rows, r.n_within, r.n_over,
               r.n_over ? " (nondeterminism)" : "");
    printf("diff: %d attachments, %d within tolerance, %d over\n", r.n_rows, r.n_within, r.n_over);
    free(r.rows);
    return r.n_over ? 1 : 0;
}
