/* matrix_plan.c — the jobs of a matrix, the shard a machine owns, and the
 * two files `rsmc matrix` writes: DIR/plan.json (what the summary reads)
 * and DIR/build.ninja.
 *
 * Every edge has ONE output, its result file (RESULT.json), written by
 * `rsmc matrix --job` only when its text changed; the rule sets restat, so
 * a gen whose manifest key did not change (or a run whose images did not)
 * stops the rebuild there. Paths under DIR are relative (the folder can be
 * moved, e.g. as a CI artifact); inputs outside it are absolute. */
#include <dirent.h>
#include <fnmatch.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <cjson/cJSON.h>

#include "matrix.h"
#include "paths.h"
#include "util.h"

enum { J_GEN, J_RUN, J_DIFF, J_SAME, J_REF, J_MODES, J_GOLDEN, J_COMPARE, J_STORE };
static const char *const kind_names[] = {"gen",   "run",    "diff",    "same", "ref",
                                         "modes", "golden", "compare", "store"};

typedef struct job {
    int kind;
    char id[320], row[200], col[120], group[200];
    char dir[320];    /* the folder it writes (relative to DIR, or absolute for goldens) */
    char result[340]; /* its one ninja output, relative to DIR */
    int dep[2], n_dep;
    int variant, mode, scene, size, backend, rep;
    char golden[1024]; /* golden diff: the golden run folder */
    int expect_fail;
    char attachment[MX_NAME];
    double cost;
    int keep;
} job;

typedef struct plan {
    const mx_matrix *m;
    const mx_options *o;
    job *j;
    int n, cap;
} plan;

static job *add_job(plan *p, int kind)
{
    if (p->n == p->cap) {
        p->cap = p->cap ? 2 * p->cap : 256;
        p->j = rs_realloc(p->j, sizeof(job) * (size_t)p->cap);
    }
    job *j = &p->j[p->n++];
    memset(j, 0, sizeof *j);
    j->kind = kind;
    j->variant = j->mode = j->scene = j->size = j->backend = -1;
    return j;
}

/* "cornell", or "cornell@128x128" when the scene has several sizes */
static void scene_label(const mx_matrix *m, int s, int z, char *out, size_t cap)
{
    const mx_scene *sc = &m->scenes[s];
    if (sc->n_sizes > 1)
        snprintf(out, cap, "%s@%dx%d", sc->name, sc->w[z], sc->h[z]);
    else
        snprintf(out, cap, "%s", sc->name);
}

static void cell_label(const mx_matrix *m, int s, int z, int v, int md, char *out, size_t cap)
{
    char sl[MX_NAME + 24];
    scene_label(m, s, z, sl, sizeof sl);
    snprintf(out, cap, "%s/%s/%s", sl, m->variants[v].name, m->modes[md]);
}

static int find_gen(plan *p, int v, int md)
{
    for (int i = 0; i < p->n; i++)
        if (p->j[i].kind == J_GEN && p->j[i].variant == v && p->j[i].mode == md)
            return i;
    job *j = add_job(p, J_GEN);
    const char *vn = p->m->variants[v].name, *mn = p->m->modes[md];
    j->variant = v, j->mode = md;
    snprintf(j->id, sizeof j->id, "gen %s/%s", vn, mn);
    snprintf(j->row, sizeof j->row, "gen");
    snprintf(j->col, sizeof j->col, "%s/%s", vn, mn);
    snprintf(j->dir, sizeof j->dir, "gen/%s/%s", vn, mn);
    snprintf(j->result, sizeof j->result, "gen/%s/%s.json", vn, mn);
    j->cost = 1e5;
    return p->n - 1;
}

/* the run of one backend (repetition REP, from 1); made on first use, in GROUP */
static int find_run(plan *p, int s, int z, int v, int md, int b, int rep, const char *group)
{
    for (int i = 0; i < p->n; i++) {
        const job *j = &p->j[i];
        if (j->kind == J_RUN && j->scene == s && j->size == z && j->variant == v && j->mode == md &&
            j->backend == b && j->rep == rep)
            return i;
    }
    int g = find_gen(p, v, md);
    job *j = add_job(p, J_RUN);
    const mx_matrix *m = p->m;
    j->scene = s, j->size = z, j->variant = v, j->mode = md, j->backend = b, j->rep = rep;
    cell_label(m, s, z, v, md, j->row, sizeof j->row);
    snprintf(j->col, sizeof j->col, "run %s.%d", m->backends[b], rep);
    snprintf(j->id, sizeof j->id, "%s %s", j->row, j->col);
    snprintf(j->group, sizeof j->group, "%s", group);
    snprintf(j->dir, sizeof j->dir, "run/%s/%s.%d", j->row, m->backends[b], rep);
    snprintf(j->result, sizeof j->result, "%s.json", j->dir);
    j->dep[0] = g, j->n_dep = 1;
    j->cost = (double)m->scenes[s].w[z] * m->scenes[s].h[z] * 4.0 + 2e5;
    return p->n - 1;
}

/* a comparison of runs A and B (B < 0: ref of A) in ROW, column COL */
static job *add_cmp(plan *p, int kind, int a, int b, const char *row, const char *col, const char *group)
{
    int pa = a, pb = b;
    job *j = add_job(p, kind);
    const job *ra = &p->j[pa];
    j->scene = ra->scene, j->size = ra->size, j->variant = ra->variant, j->backend = ra->backend;
    snprintf(j->row, sizeof j->row, "%s", row);
    snprintf(j->col, sizeof j->col, "%s", col);
    snprintf(j->id, sizeof j->id, "%s %s", row, col);
    snprintf(j->group, sizeof j->group, "%s", group);
    snprintf(j->dir, sizeof j->dir, "cmp/%s/", row);
    for (char *c = j->dir + strlen(j->dir), *s = j->col; *s; s++, c++)
        *c = *s == ' ' ? '-' : *s;
    snprintf(j->result, sizeof j->result, "%s.json", j->dir);
    j->dep[0] = pa, j->n_dep = 1;
    if (pb >= 0)
        j->dep[1] = pb, j->n_dep = 2;
    j->cost = (double)p->m->scenes[ra->scene].w[ra->size] * p->m->scenes[ra->scene].h[ra->size];
    return j;
}

static char *golden_run_dir(const mx_matrix *m, const char *cell, int b)
{
    char *c = rs_path_join(m->golden, cell), *d = rs_path_join(c, m->backends[b]);
    free(c);
    return d;
}

/* gens, runs and the checks of one cell SCENE/VARIANT/MODE */
static void plan_cell(plan *p, int s, int z, int v, int md, const char *group)
{
    const mx_matrix *m = p->m;
    char cell[200], col[120];
    cell_label(m, s, z, v, md, cell, sizeof cell);
    for (int b = 0; b < m->n_backends; b++) {
        const char *bn = m->backends[b];
        int r1 = find_run(p, s, z, v, md, b, 1, group);
        for (int r = 2; r <= m->repeat; r++) {
            int rr = find_run(p, s, z, v, md, b, r, group);
            if ((m->checks & MX_CHECK_SAME) && r == 2)
                snprintf(col, sizeof col, "determinism %s", bn), add_cmp(p, J_SAME, r1, rr, cell, col, group);
        }
        if (m->checks & MX_CHECK_REF)
            snprintf(col, sizeof col, "ref %s", bn), add_cmp(p, J_REF, r1, -1, cell, col, group);
        int store = p->o->update_golden && rs_has_word(p->o->update_golden, bn);
        char *gd = m->golden ? golden_run_dir(m, cell, b) : NULL;
        char *gj = gd ? rs_path_join(gd, "run.json") : NULL;
        if (store) {
            snprintf(col, sizeof col, "store-golden %s", bn);
            job *j = add_cmp(p, J_STORE, r1, -1, cell, col, group);
            snprintf(j->golden, sizeof j->golden, "%s", gd);
        } else if (gj && (m->checks & MX_CHECK_GOLDEN) && rs_file_exists(gj)) {
            snprintf(col, sizeof col, "golden %s", bn);
            job *j = add_cmp(p, J_GOLDEN, r1, -1, cell, col, group);
            snprintf(j->golden, sizeof j->golden, "%s", gd);
        }
        free(gd), free(gj);
    }
    for (int i = 0; i < m->n_pairs && (m->checks & MX_CHECK_PAIRS); i++) {
        int a = m->pairs[i][0], b = m->pairs[i][1];
        snprintf(col, sizeof col, "diff %s-%s", m->backends[a], m->backends[b]);
        add_cmp(p, J_DIFF, find_run(p, s, z, v, md, a, 1, group), find_run(p, s, z, v, md, b, 1, group), cell,
                col, group);
    }
}

static int scene_has_variant(const mx_matrix *m, const mx_scene *sc, int v)
{
    return sc->variants ? rs_has_word(sc->variants, m->variants[v].name) : m->variants[v].product;
}

static void plan_product(plan *p)
{
    const mx_matrix *m = p->m;
    for (int s = 0; s < m->n_scenes; s++) {
        if (!m->scenes[s].product)
            continue;
        for (int z = 0; z < m->scenes[s].n_sizes; z++)
            for (int v = 0; v < m->n_variants; v++) {
                if (!scene_has_variant(m, &m->scenes[s], v))
                    continue;
                char sl[MX_NAME + 24], group[200], col[120];
                scene_label(m, s, z, sl, sizeof sl);
                snprintf(group, sizeof group, "%s/%s", sl, m->variants[v].name);
                for (int md = 0; md < m->n_modes; md++)
                    plan_cell(p, s, z, v, md, group);
                for (int b = 0; m->n_modes == 2 && (m->checks & MX_CHECK_MODES) && b < m->n_backends; b++) {
                    snprintf(col, sizeof col, "baked-vs-dynamic %s", m->backends[b]);
                    add_cmp(p, J_MODES, find_run(p, s, z, v, 0, b, 1, group),
                            find_run(p, s, z, v, 1, b, 1, group), group, col, group);
                }
            }
    }
}

/* the [compare] sections: a backend outside the matrix's list cannot run */
static rs_result plan_compares(plan *p)
{
    const mx_matrix *m = p->m;
    static const char *const kb[] = {"gl", "vk", "gl-spirv", "null"};
    for (int i = 0; i < m->n_compares; i++) {
        const mx_compare *c = &m->compares[i];
        char group[200];
        snprintf(group, sizeof group, "%s %s", c->row, c->name);
        int ends[2];
        for (int e = 0; e < 2; e++) {
            const mx_ref *r = e ? &c->b : &c->a;
            int b = mx_backend_index(m, kb[r->backend]);
            if (b < 0 || r->mode >= m->n_modes) {
                rs_error("%s: [compare %s] %s = %s: backend and mode must be in [matrix] backends and modes",
                         m->path, c->name, e ? "b" : "a", e ? c->b_text : c->a_text);
                return RS_ERR;
            }
            ends[e] = find_run(p, r->scene, 0, r->variant, r->mode, b, 1, group);
        }
        job *j = add_cmp(p, J_COMPARE, ends[0], ends[1], c->row, c->name, group);
        j->expect_fail = c->expect_fail;
        snprintf(j->attachment, sizeof j->attachment, "%s", c->attachment);
    }
    return RS_OK;
}

/* ---- which jobs this machine runs ---------------------------------------- */

static int only_match(const mx_options *o, const char *group)
{
    if (!o->n_only)
        return 1;
    for (int i = 0; i < o->n_only; i++)
        if (!fnmatch(o->only[i], group, 0))
            return 1;
    return 0;
}

typedef struct group_cost {
    const char *name;
    double cost;
} group_cost;

static int by_cost(const void *a, const void *b)
{
    const group_cost *x = a, *y = b;
    if (x->cost != y->cost)
        return x->cost > y->cost ? -1 : 1;
    return strcmp(x->name, y->name);
}

/* whole groups (SCENE/VARIANT, or one [compare]) go to shards, the costliest
 * first onto the least loaded (ties: lowest shard): deterministic and even */
static void select_shard(plan *p, group_cost *g, int ng)
{
    qsort(g, (size_t)ng, sizeof *g, by_cost);
    double *load = rs_calloc((size_t)p->o->shards, sizeof(double));
    for (int i = 0; i < ng; i++) {
        int best = 0;
        for (int k = 1; k < p->o->shards; k++)
            if (load[k] < load[best])
                best = k;
        load[best] += g[i].cost;
        for (int k = 0; k < p->n; k++)
            if (!strcmp(p->j[k].group, g[i].name) && p->j[k].kind != J_GEN)
                p->j[k].keep = best + 1 == p->o->shard;
    }
    free(load);
}

static void select_jobs(plan *p)
{
    group_cost *g = rs_calloc((size_t)p->n, sizeof *g);
    int ng = 0;
    for (int i = 0; i < p->n; i++) {
        job *j = &p->j[i];
        if (j->kind == J_GEN || !only_match(p->o, j->group))
            continue;
        j->keep = 1;
        int k = 0;
        while (k < ng && strcmp(g[k].name, j->group))
            k++;
        if (k == ng)
            g[ng++].name = j->group;
        g[k].cost += j->cost;
    }
    if (p->o->shards > 1)
        select_shard(p, g, ng);
    free(g);
    /* what the kept jobs need: deps always come earlier, so walk backwards */
    for (int i = p->n - 1; i >= 0; i--)
        for (int d = 0; p->j[i].keep && d < p->j[i].n_dep; d++)
            p->j[p->j[i].dep[d]].keep = 1;
}

/* ---- inputs outside DIR ------------------------------------------------------ */

static int cmp_str(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

/* the regular files of DIR (recursive when DEEP), sorted, appended to LIST */
static void list_files(const char *dir, int deep, char ***list, int *n)
{
    DIR *d = opendir(dir);
    if (!d)
        return;
    char **names = NULL;
    int nn = 0;
    for (struct dirent *e; (e = readdir(d));) {
        if (e->d_name[0] == '.')
            continue;
        names = rs_realloc(names, sizeof(char *) * (size_t)(nn + 1));
        names[nn++] = rs_path_join(dir, e->d_name);
    }
    closedir(d);
    qsort(names, (size_t)nn, sizeof(char *), cmp_str);
    for (int i = 0; i < nn; i++) {
        struct stat st;
        if (stat(names[i], &st) == 0 && S_ISDIR(st.st_mode)) {
            if (deep)
                list_files(names[i], deep, list, n);
            free(names[i]);
        } else if (stat(names[i], &st) == 0 && S_ISREG(st.st_mode)) {
            *list = rs_realloc(*list, sizeof(char *) * (size_t)(*n + 1));
            (*list)[(*n)++] = names[i];
        } else {
            free(names[i]);
        }
    }
    free(names);
}

/* the scene file, its model and the model's folder (materials, textures) */
static rs_result scene_inputs(const mx_scene *sc, char ***list, int *n)
{
    *list = rs_realloc(*list, sizeof(char *) * (size_t)(*n + 1));
    (*list)[(*n)++] = rs_strdup(sc->path);
    char ext[8];
    rs_extension(sc->path, ext, sizeof ext);
    /* there: mx_load checked the scene (rs_scene_check) */
    char *mp = !strcmp(ext, "ini") ? rs_scene_ini_model(sc->path) : NULL;
    if (!mp)
        return RS_OK; /* a model file itself */
    char *dir = rs_dirname(mp);
    list_files(dir, 0, list, n);
    free(dir), free(mp);
    return RS_OK;
}

static char *templates_dir(const char *rsmc)
{
    const char *env = getenv("RSMC_TEMPLATES");
    if (env && *env)
        return rs_strdup(env);
    char *bin = rs_dirname(rsmc), *t = rs_path_join(bin, "../templates"), abs[PATH_MAX];
    free(bin);
    if (realpath(t, abs)) /* "/x/templates", not "/x/build/../templates" */
        free(t), t = rs_strdup(abs);
    return t;
}

/* ---- build.ninja ---------------------------------------------------------------- */

/* a path in a build line: ninja escapes blank, colon and dollar with '$' */
static void ninja_path(rs_buf *b, const char *s)
{
    rs_buf_puts(b, " ");
    for (; *s; s++) {
        if (*s == ' ' || *s == ':' || *s == '$')
            rs_buf_puts(b, "$");
        rs_buf_append(b, s, 1);
    }
}

/* a shell word inside a ninja variable: quoted for sh, '$' doubled */
static void cmd_word(rs_buf *b, const char *s)
{
    rs_buf q = {0};
    mx_shell_quote(&q, s);
    rs_buf_puts(b, " ");
    for (size_t i = 0; i < q.len; i++)
        rs_buf_puts(b, q.data[i] == '$' ? "$$" : (char[2]){q.data[i], 0});
    rs_buf_free(&q);
}

static void cmd_words(rs_buf *b, const char *words, const char *flag)
{
    char *t = rs_strdup(words), *save = NULL;
    for (char *tok = strtok_r(t, " \t", &save); tok; tok = strtok_r(NULL, " \t", &save)) {
        if (flag)
            cmd_word(b, flag);
        cmd_word(b, tok);
    }
    free(t);
}

static void gen_command(rs_buf *b, const plan *p, const job *j)
{
    const mx_matrix *m = p->m;
    cmd_word(b, p->o->rsmc), rs_buf_puts(b, " gen");
    if (m->preset)
        cmd_word(b, "--preset"), cmd_word(b, m->preset);
    cmd_words(b, m->sets, "--set");
    cmd_words(b, m->variants[j->variant].sets, "--set");
    cmd_word(b, "--mode"), cmd_word(b, m->modes[j->mode]);
    cmd_word(b, "--cache"), cmd_word(b, "cache");
    cmd_word(b, "-o"), cmd_word(b, j->dir);
}

static void run_command(rs_buf *b, const plan *p, const job *j)
{
    const mx_matrix *m = p->m;
    const mx_scene *sc = &m->scenes[j->scene];
    char num[16];
    cmd_word(b, p->o->rsmc), rs_buf_puts(b, " run --shaders");
    cmd_word(b, p->j[j->dep[0]].dir);
    cmd_word(b, "--backend"), cmd_word(b, m->backends[j->backend]);
    if (m->validate && rs_has_word(m->validate, m->backends[j->backend]))
        cmd_word(b, "--validate");
    cmd_word(b, sc->path);
    snprintf(num, sizeof num, "%d", sc->w[j->size]), cmd_word(b, "-W"), cmd_word(b, num);
    snprintf(num, sizeof num, "%d", sc->h[j->size]), cmd_word(b, "-H"), cmd_word(b, num);
    cmd_word(b, "-o"), cmd_word(b, j->dir);
}

static void cmp_command(rs_buf *b, const plan *p, const job *j)
{
    const mx_matrix *m = p->m;
    cmd_word(b, p->o->rsmc);
    if (j->kind == J_STORE) {
        rs_buf_puts(b, " matrix --store-golden");
        cmd_word(b, p->j[j->dep[0]].dir), cmd_word(b, j->golden);
        return;
    }
    rs_buf_puts(b, j->kind == J_REF ? " ref" : " diff");
    if (j->kind == J_GOLDEN)
        cmd_word(b, j->golden);
    for (int d = 0; d < j->n_dep; d++)
        cmd_word(b, p->j[j->dep[d]].dir);
    if (j->kind == J_SAME)
        cmd_word(b, "--same");
    if (m->tolerances)
        cmd_word(b, "--tolerances"), cmd_word(b, m->tolerances);
    cmd_word(b, "-o"), cmd_word(b, j->dir);
}

static void edge_inputs(rs_buf *b, const plan *p, const job *j, char **tmpl, int n_tmpl, char ***scene_in,
                        const int *n_scene_in)
{
    for (int d = 0; d < j->n_dep; d++)
        ninja_path(b, p->j[j->dep[d]].result);
    rs_buf_puts(b, " |");
    ninja_path(b, p->o->rsmc);
    if (j->kind == J_GEN)
        for (int i = 0; i < n_tmpl; i++)
            ninja_path(b, tmpl[i]);
    if (j->kind == J_RUN)
        for (int i = 0; i < n_scene_in[j->scene]; i++)
            ninja_path(b, scene_in[j->scene][i]);
    if (j->kind == J_GOLDEN) { /* the golden's images and run.json: a replaced golden reruns its diff */
        char **files = NULL;
        int n = 0;
        list_files(j->golden, 0, &files, &n);
        for (int i = 0; i < n; i++)
            ninja_path(b, files[i]), free(files[i]);
        free(files);
    }
    if (p->m->tolerances && j->kind != J_GEN && j->kind != J_RUN && j->kind != J_STORE)
        ninja_path(b, p->m->tolerances);
}

static void write_edge(rs_buf *b, const plan *p, const job *j, char **tmpl, int n_tmpl, char ***scene_in,
                       const int *n_scene_in)
{
    rs_buf_puts(b, "build");
    ninja_path(b, j->result);
    rs_buf_puts(b, ": job");
    edge_inputs(b, p, j, tmpl, n_tmpl, scene_in, n_scene_in);
    rs_buf_puts(b, "\n  cmd =");
    cmd_word(b, p->o->rsmc);
    rs_buf_puts(b, " matrix --job");
    cmd_word(b, kind_names[j->kind]);
    cmd_word(b, j->result);
    cmd_word(b, j->kind == J_STORE ? j->golden : j->dir);
    if (j->expect_fail)
        cmd_word(b, "--expect-fail"), cmd_word(b, j->attachment[0] ? j->attachment : "*");
    rs_buf_puts(b, " --");
    if (j->kind == J_GEN)
        gen_command(b, p, j);
    else if (j->kind == J_RUN)
        run_command(b, p, j);
    else
        cmp_command(b, p, j);
    rs_buf_puts(b, "\n  desc = ");
    for (const char *s = j->id; *s; s++)
        rs_buf_puts(b, *s == '$' ? "$$" : (char[2]){*s, 0});
    rs_buf_puts(b, "\n");
}

static void regen_command(rs_buf *b, const plan *p)
{
    const mx_options *o = p->o;
    cmd_word(b, o->rsmc), rs_buf_puts(b, " matrix");
    cmd_word(b, p->m->abs_path);
    rs_buf_puts(b, " -o .");
    if (o->shards) {
        char s[32];
        snprintf(s, sizeof s, "%d/%d", o->shard, o->shards);
        cmd_word(b, "--shard"), cmd_word(b, s);
    }
    for (int i = 0; i < o->n_only; i++)
        cmd_word(b, "--only"), cmd_word(b, o->only[i]);
    if (o->update_golden)
        cmd_word(b, "--update-golden"), cmd_word(b, o->update_golden);
}

static char *ninja_text(const plan *p, char **tmpl, int n_tmpl, char ***scene_in, const int *n_scene_in)
{
    rs_buf b = {0};
    rs_buf_puts(&b, "# build.ninja written by `rsmc matrix` from ");
    rs_buf_puts(&b, p->m->abs_path);
    rs_buf_puts(&b, " (rsmc " RS_VERSION "): run `ninja -C DIR`.\n"
                    "ninja_required_version = 1.7\n\n"
                    "# one output per edge, its result file, rewritten only when it changed\n"
                    "rule job\n  command = $cmd\n  description = $desc\n  restat = 1\n\n"
                    "rule summarize\n  command =");
    cmd_word(&b, p->o->rsmc);
    rs_buf_puts(&b, " matrix --summarize .\n  description = summary.json junit.xml summary.html\n\n"
                    "rule regen\n  command =");
    regen_command(&b, p);
    rs_buf_puts(&b,
                "\n  description = rsmc matrix (the matrix file changed)\n  generator = 1\n  restat = 1\n\n"
                "build build.ninja: regen");
    ninja_path(&b, p->m->abs_path);
    rs_buf_puts(&b, " |");
    ninja_path(&b, p->o->rsmc);
    rs_buf_puts(&b, "\n\n");
    for (int i = 0; i < p->n; i++)
        if (p->j[i].keep)
            write_edge(&b, p, &p->j[i], tmpl, n_tmpl, scene_in, n_scene_in);
    rs_buf_puts(&b, "\nbuild summary.json junit.xml summary.html: summarize plan.json");
    for (int i = 0; i < p->n; i++)
        if (p->j[i].keep)
            ninja_path(&b, p->j[i].result);
    rs_buf_puts(&b, "\n\ndefault summary.json\n");
    return b.data;
}

/* ---- plan.json ---------------------------------------------------------------- */

static char *plan_text(const plan *p)
{
    cJSON *root = cJSON_CreateObject();
    cJSON_AddStringToObject(root, "matrix", p->m->abs_path);
    if (p->o->shards) {
        char s[32];
        snprintf(s, sizeof s, "%d/%d", p->o->shard, p->o->shards);
        cJSON_AddStringToObject(root, "shard", s);
    } else {
        cJSON_AddNullToObject(root, "shard");
    }
    cJSON *arr = cJSON_AddArrayToObject(root, "jobs");
    for (int i = 0; i < p->n; i++) {
        const job *j = &p->j[i];
        if (!j->keep)
            continue;
        cJSON *o = cJSON_CreateObject();
        cJSON_AddStringToObject(o, "id", j->id);
        cJSON_AddStringToObject(o, "kind", kind_names[j->kind]);
        cJSON_AddStringToObject(o, "row", j->row);
        cJSON_AddStringToObject(o, "column", j->col);
        cJSON_AddStringToObject(o, "result", j->result);
        cJSON_AddStringToObject(o, "dir", j->kind == J_STORE ? j->golden : j->dir);
        if (j->kind == J_COMPARE)
            cJSON_AddStringToObject(o, "expect", j->expect_fail ? "fail" : "pass");
        cJSON_AddItemToArray(arr, o);
    }
    char *out = rs_json_text(root);
    cJSON_Delete(root);
    return out;
}

static rs_result write_files(const plan *p, char **tmpl, int n_tmpl, char ***scene_in, const int *n_scene_in)
{
    if (rs_mkdir_p(p->o->out) != RS_OK)
        return RS_ERR;
    char *pt = plan_text(p), *nt = ninja_text(p, tmpl, n_tmpl, scene_in, n_scene_in);
    char *pp = rs_path_join(p->o->out, "plan.json"), *np = rs_path_join(p->o->out, "build.ninja");
    /* plan.json only when it changed (the summary edge reads it); then
     * build.ninja always, so it is newer than the matrix file and the binary
     * and `ninja -n` finds no work; plan.json first, so build.ninja appears
     * only when everything it names is there */
    rs_result rc = mx_write_if_changed(pp, pt);
    if (rc == RS_OK)
        rc = rs_write_file_atomic(np, nt, strlen(nt));
    free(pt), free(nt), free(pp), free(np);
    return rc;
}

rs_result mx_write_graph(const mx_matrix *m, const mx_options *o)
{
    plan p = {.m = m, .o = o};
    rs_result rc = RS_OK;
    plan_product(&p);
    if (plan_compares(&p) != RS_OK)
        rc = RS_ERR;
    char ***scene_in = rs_calloc((size_t)m->n_scenes, sizeof(char **));
    int *n_scene_in = rs_calloc((size_t)m->n_scenes, sizeof(int));
    for (int s = 0; s < m->n_scenes && rc == RS_OK; s++)
        rc = scene_inputs(&m->scenes[s], &scene_in[s], &n_scene_in[s]);
    char **tmpl = NULL, *td = templates_dir(o->rsmc);
    int n_tmpl = 0;
    list_files(td, 1, &tmpl, &n_tmpl);
    free(td);
    if (rc == RS_OK) {
        select_jobs(&p);
        rc = write_files(&p, tmpl, n_tmpl, scene_in, n_scene_in);
    }
    for (int s = 0; s < m->n_scenes; s++) {
        for (int i = 0; i < n_scene_in[s]; i++)
            free(scene_in[s][i]);
        free(scene_in[s]);
    }
    for (int i = 0; i < n_tmpl; i++)
        free(tmpl[i]);
    free(tmpl), free(scene_in), free(n_scene_in), free(p.j);
    return rc;
}
