/* gen.c — `rsmc gen`: resolve the variant(s), then specialize, compile and
 * write each into a staged output folder (single variant, or a --sweep of
 * variants compiled in parallel), with a content-addressed cache. */
#include <dirent.h>
#include <errno.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "bake.h"
#include "cli.h"
#include "compile.h"
#include "help.h"
#include "paths.h"
#include "progress.h"
#include "util.h"
#include "variant.h"

#define MAX_SETS 256
#define MAX_SWEEPS 8
#define MAX_SWEEP_VALUES 64
#define MAX_VARIANTS 4096

typedef struct sweep_axis {
    char key[128];
    int n;
    char *values[MAX_SWEEP_VALUES];
} sweep_axis;

typedef struct gen_args {
    const char *ini;
    const char *preset;
    const char *sets[MAX_SETS];
    int n_sets;
    int dynamic, spec, glsl410, optimize;
    const char *cache;
    int no_cache;
    sweep_axis sweeps[MAX_SWEEPS];
    int n_sweeps;
    const char *out;
    long poisson;
    long seed;
    int have_poisson;
    int quiet; /* --quiet: no progress line */
} gen_args;

static void usage_error(const char *what, const char *value)
{
    rs_error("gen: %s%s%s (usage: %s)", what, value ? ": " : "", value ? value : "", rs_help_synopsis("gen"));
}

static void free_args(gen_args *a)
{
    for (int i = 0; i < a->n_sweeps; i++)
        for (int j = 0; j < a->sweeps[i].n; j++)
            free(a->sweeps[i].values[j]);
}

static int parse_sweep(gen_args *a, const char *arg)
{
    if (a->n_sweeps >= MAX_SWEEPS) {
        usage_error("too many --sweep options, want at most 8", arg);
        return RS_ERR;
    }
    const char *eq = strchr(arg, '=');
    if (!eq || eq == arg || !eq[1] || (size_t)(eq - arg) >= sizeof a->sweeps[0].key) {
        rs_error("--sweep %s: want key=v1,v2,...", arg);
        return RS_ERR;
    }
    sweep_axis *s = &a->sweeps[a->n_sweeps++];
    memcpy(s->key, arg, (size_t)(eq - arg));
    s->key[eq - arg] = 0;
    const char *p = eq + 1;
    for (;;) {
        const char *c = strchr(p, ',');
        size_t n = c ? (size_t)(c - p) : strlen(p);
        if (n == 0 || s->n >= MAX_SWEEP_VALUES) {
            rs_error("--sweep %s: want 1..%d non-empty values", arg, MAX_SWEEP_VALUES);
            return RS_ERR;
        }
        char *v = rs_malloc(n + 1);
        memcpy(v, p, n);
        v[n] = 0;
        s->values[s->n++] = v;
        if (!c)
            break;
        p = c + 1;
    }
    return RS_OK;
}

static int parse_args(int argc, char **argv, gen_args *a)
{
    memset(a, 0, sizeof *a);
    a->seed = 1;
    for (int i = 1; i < argc; i++) {
        const char *s = argv[i];
        const char *next = i + 1 < argc ? argv[i + 1] : NULL;
#define NEED_VALUE()                                                                                         \
    do {                                                                                                     \
        if (!next) {                                                                                         \
            usage_error("missing value after", s);                                                           \
            return RS_ERR;                                                                                   \
        }                                                                                                    \
        i++;                                                                                                 \
    } while (0)
        if (!strcmp(s, "--preset")) {
            NEED_VALUE();
            a->preset = next;
        } else if (!strcmp(s, "--set")) {
            NEED_VALUE();
            if (a->n_sets >= MAX_SETS) {
                usage_error("too many --set options", next);
                return RS_ERR;
            }
            a->sets[a->n_sets++] = next;
        } else if (!strcmp(s, "--mode")) {
            NEED_VALUE();
            a->dynamic = !strcmp(next, "dynamic");
            a->spec = !strcmp(next, "spec");
            if (strcmp(next, "baked") && !a->dynamic && !a->spec) {
                rs_error("--mode %s: want baked, dynamic or spec", next);
                return RS_ERR;
            }
        } else if (!strcmp(s, "--glsl")) {
            NEED_VALUE();
            if (!strcmp(next, "450"))
                a->glsl410 = 0;
            else if (!strcmp(next, "410"))
                a->glsl410 = 1;
            else {
                rs_error("--glsl %s: want 450 or 410", next);
                return RS_ERR;
            }
        } else if (!strcmp(s, "-O")) {
            a->optimize = 1;
        } else if (!strcmp(s, "--cache")) {
            NEED_VALUE();
            a->cache = next;
        } else if (!strcmp(s, "--no-cache")) {
            a->no_cache = 1;
        } else if (!strcmp(s, "--quiet")) {
            a->quiet = 1;
        } else if (!strcmp(s, "--sweep")) {
            NEED_VALUE();
            if (parse_sweep(a, next) != RS_OK)
                return RS_ERR;
        } else if (!strcmp(s, "-o")) {
            NEED_VALUE();
            a->out = next;
        } else if (!strcmp(s, "--poisson")) {
            NEED_VALUE();
            if (rs_parse_long(next, &a->poisson) != RS_OK || a->poisson < 1 || a->poisson > 1024) {
                rs_error("--poisson %s: want 1..1024", next);
                return RS_ERR;
            }
            a->have_poisson = 1;
        } else if (!strcmp(s, "--seed")) {
            NEED_VALUE();
            if (rs_parse_long(next, &a->seed) != RS_OK || a->seed < 0 || a->seed > 4294967295L) {
                rs_error("--seed %s: want 0..4294967295", next);
                return RS_ERR;
            }
        } else if (s[0] == '-' && s[1]) {
            usage_error("unknown option", s);
            return RS_ERR;
        } else if (!a->ini) {
            a->ini = s;
        } else {
            usage_error("more than one variant file", s);
            return RS_ERR;
        }
#undef NEED_VALUE
    }
    return RS_OK;
}

/* ---- templates folder ------------------------------------------------------ */

/* RSMC_TEMPLATES, else the data folder "templates" of src/paths.h (an
 * installed rsmc's share/rsmc/templates, the build tree's templates/, or
 * ./templates). The display name is "templates" whichever is found, so the
 * emitted files are the same bytes from an installed and an in-tree rsmc. */
static int find_templates(char **dir, char **display)
{
    const char *env = getenv("RSMC_TEMPLATES");
    if (env && *env) {
        if (!rs_is_dir(env)) {
            rs_error("RSMC_TEMPLATES=%s: not a folder", env);
            return RS_ERR;
        }
        *dir = rs_strdup(env);
        *display = rs_strdup(env);
        return RS_OK;
    }
    *dir = rs_data_dir("templates", "common.glsl");
    if (!*dir) {
        rs_error("templates: folder not found (../share/rsmc/templates or ../templates next to the "
                 "executable, ./templates); set RSMC_TEMPLATES=DIR");
        return RS_ERR;
    }
    *display = rs_strdup("templates");
    return RS_OK;
}

/* ---- cache -------------------------------------------------------------------- */

static int copy_file(const char *src, const char *dst)
{
    size_t len = 0;
    char *data = rs_read_file_quiet(src, &len);
    if (!data)
        return RS_ERR;
    FILE *f = fopen(dst, "wb");
    int rc = RS_ERR;
    if (f) {
        rc = fwrite(data, 1, len, f) == len ? RS_OK : RS_ERR;
        if (fclose(f) != 0)
            rc = RS_ERR;
    }
    free(data);
    return rc;
}

/* Copies the tree SRC into DST (created); files and folders only. Silent. */
static int copy_tree(const char *src, const char *dst)
{
    if (mkdir(dst, 0777) != 0 && errno != EEXIST)
        return RS_ERR;
    DIR *d = opendir(src);
    if (!d)
        return RS_ERR;
    int rc = RS_OK;
    struct dirent *e;
    while (rc == RS_OK && (e = readdir(d))) {
        if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, ".."))
            continue;
        char *s = rs_path_join(src, e->d_name), *t = rs_path_join(dst, e->d_name);
        struct stat st;
        if (stat(s, &st) != 0)
            rc = RS_ERR;
        else if (S_ISDIR(st.st_mode))
            rc = copy_tree(s, t);
        else if (S_ISREG(st.st_mode))
            rc = copy_file(s, t);
        free(s);
        free(t);
    }
    closedir(d);
    return rc;
}

static char *default_cache_dir(void)
{
    const char *x = getenv("XDG_CACHE_HOME");
    if (x && *x)
        return rs_path_join(x, "rsmc");
    const char *home = getenv("HOME");
    if (home && *home)
        return rs_path_join(home, ".cache/rsmc");
    return NULL;
}

/* Copies cache entry KEY into DIR; RS_OK on a hit. */
static int cache_fetch(const char *cache, const char *key, const char *dir)
{
    if (!cache)
        return RS_ERR;
    char *entry = rs_path_join(cache, key);
    char *probe = rs_path_join(entry, "manifest.json");
    int hit = rs_file_exists(probe);
    int rc = RS_ERR;
    if (hit) {
        rc = copy_tree(entry, dir);
        if (rc == RS_OK)
            rs_log("gen: variant %s from cache %s", key, entry);
    }
    free(probe);
    free(entry);
    return rc;
}

/* mkdir -p without messages. */
static int mkdir_quiet(const char *path)
{
    char *p = rs_strdup(path);
    for (char *c = p + 1; *c; c++)
        if (*c == '/') {
            *c = 0;
            mkdir(p, 0777);
            *c = '/';
        }
    int ok = mkdir(p, 0777) == 0 || errno == EEXIST;
    free(p);
    return ok && rs_is_dir(path) ? RS_OK : RS_ERR;
}

/* Stores DIR as cache entry KEY (best effort, silent). */
static void cache_store(const char *cache, const char *key, const char *dir)
{
    if (!cache || mkdir_quiet(cache) != RS_OK)
        return;
    char *entry = rs_path_join(cache, key);
    char *tmp = rs_sprintf("%s.tmp-%ld-%p", entry, (long)getpid(), (void *)&entry);
    if (copy_tree(dir, tmp) != RS_OK || (!rs_file_exists(entry) && rename(tmp, entry) != 0))
        rs_log("gen: cannot store %s in the cache", key);
    rs_remove_tree(tmp);
    free(tmp);
    free(entry);
}

/* Cache entries are KEY-BUILD: the variant key names the inputs, BUILD the
 * generator binary, so a rebuilt rsmc never reuses another build's output. */
static void build_id(char out[17])
{
    size_t len = 0;
    char *exe = rs_read_file_quiet("/proc/self/exe", &len);
    rs_hex64(exe ? rs_hash64(exe, len, 0) : 0, out);
    free(exe);
}

/* ---- one variant ---------------------------------------------------------------- */

typedef struct job {
    rs_variant v;
    char dir[64]; /* sweep: "v000"; single: "" */
    char key[17];
    int rc;
} job;

typedef struct pool {
    const gen_options *o;
    const char *cache;
    const char *build_id; /* hash of this executable: a rebuilt generator misses the cache */
    const char *root;     /* staged output folder */
    job *jobs;
    int n_jobs;
    int next;
    pthread_mutex_t lock;
    rs_progress *progress; /* stepped once per finished variant */
} pool;

static int run_job(const pool *p, job *j)
{
    char entry[64];
    rs_bake b;
    memset(&b, 0, sizeof b);
    if (rs_bake_build(&j->v, &b) != RS_OK)
        return RS_ERR;
    int rc = gen_variant_key(p->o, &j->v, &b, j->key);
    char *dir = j->dir[0] ? rs_path_join(p->root, j->dir) : rs_strdup(p->root);
    if (rc == RS_OK)
        rc = rs_mkdir_p(dir);
    snprintf(entry, sizeof entry, "%s-%s", j->key, p->build_id);
    if (rc == RS_OK && cache_fetch(p->cache, entry, dir) != RS_OK) {
        rs_remove_tree(dir);
        rc = rs_mkdir_p(dir);
        if (rc == RS_OK)
            rc = gen_write_variant(p->o, &j->v, &b, j->key, dir);
        if (rc == RS_OK)
            cache_store(p->cache, entry, dir);
    }
    free(dir);
    rs_bake_free(&b);
    return rc;
}

static void *worker(void *arg)
{
    pool *p = arg;
    for (;;) {
        pthread_mutex_lock(&p->lock);
        int i = p->next < p->n_jobs ? p->next++ : -1;
        pthread_mutex_unlock(&p->lock);
        if (i < 0)
            break;
        p->jobs[i].rc = run_job(p, &p->jobs[i]);
        rs_progress_step(p->progress);
    }
    return NULL;
}

static int run_pool(pool *p)
{
    long cores = sysconf(_SC_NPROCESSORS_ONLN);
    int n = (int)(cores > 0 ? cores : 1);
    if (n > p->n_jobs)
        n = p->n_jobs;
    if (n > 64)
        n = 64;
    gen_compile_init();
    pthread_mutex_init(&p->lock, NULL);
    pthread_t th[64];
    int started = 0;
    for (int i = 1; i < n; i++)
        if (pthread_create(&th[started], NULL, worker, p) == 0)
            started++;
    worker(p);
    for (int i = 0; i < started; i++)
        pthread_join(th[i], NULL);
    pthread_mutex_destroy(&p->lock);
    for (int i = 0; i < p->n_jobs; i++)
        if (p->jobs[i].rc != RS_OK)
            return RS_ERR;
    return RS_OK;
}

/* ---- sweep index -------------------------------------------------------------------- */

static int write_index(const gen_args *a, const job *jobs, const int *combo_idx, int n_jobs, const char *root)
{
    cJSON *o = cJSON_CreateObject();
    cJSON_AddStringToObject(o, "generator", "rsmc");
    cJSON_AddStringToObject(o, "generator_version", RS_VERSION);
    cJSON *axes = cJSON_AddArrayToObject(o, "sweep");
    for (int s = 0; s < a->n_sweeps; s++) {
        cJSON *ax = cJSON_CreateObject();
        cJSON_AddStringToObject(ax, "key", a->sweeps[s].key);
        cJSON *vals = cJSON_AddArrayToObject(ax, "values");
        for (int k = 0; k < a->sweeps[s].n; k++)
            cJSON_AddItemToArray(vals, cJSON_CreateString(a->sweeps[s].values[k]));
        cJSON_AddItemToArray(axes, ax);
    }
    cJSON *vs = cJSON_AddArrayToObject(o, "variants");
    for (int i = 0; i < n_jobs; i++) {
        cJSON *e = cJSON_CreateObject();
        cJSON_AddStringToObject(e, "dir", jobs[i].dir);
        cJSON_AddStringToObject(e, "variant_key", jobs[i].key);
        cJSON *set = cJSON_AddObjectToObject(e, "set");
        for (int s = 0; s < a->n_sweeps; s++)
            cJSON_AddStringToObject(set, a->sweeps[s].key,
                                    a->sweeps[s].values[combo_idx[i * MAX_SWEEPS + s]]);
        cJSON_AddItemToArray(vs, e);
    }
    char *path = rs_path_join(root, "index.json");
    int rc = rs_write_json(path, o);
    cJSON_Delete(o);
    free(path);
    return rc;
}

/* ---- --poisson ------------------------------------------------------------------------ */

static int print_poisson(long n, long seed)
{
    rs_pointset ps;
    memset(&ps, 0, sizeof ps);
    if (rs_poisson_generate((int)n, (uint32_t)seed, &ps) != RS_OK)
        return RS_EXIT_BAD_INPUT;
    rs_pointset_print_csv(&ps, stdout);
    rs_pointset_free(&ps);
    return fflush(stdout) == 0 ? 0 : RS_EXIT_BAD_INPUT;
}

/* ---- main ------------------------------------------------------------------------------- */

static int resolve_base(const gen_args *a, rs_variant *v)
{
    rs_variant_defaults(v);
    if (a->ini && rs_variant_load_ini(v, a->ini) != RS_OK)
        return RS_ERR;
    if (a->preset && rs_variant_preset(v, a->preset) != RS_OK)
        return RS_ERR;
    for (int i = 0; i < a->n_sets; i++)
        if (rs_variant_set_kv(v, a->sets[i], "--set") != RS_OK)
            return RS_ERR;
    return RS_OK;
}

static int gen_run(const gen_args *a)
{
    rs_variant base;
    if (resolve_base(a, &base) != RS_OK)
        return RS_ERR;
    int n_jobs = 1;
    for (int s = 0; s < a->n_sweeps; s++) {
        n_jobs *= a->sweeps[s].n;
        if (n_jobs > MAX_VARIANTS) {
            rs_error("--sweep: more than %d variants", MAX_VARIANTS);
            return RS_ERR;
        }
    }
    job *jobs = rs_calloc((size_t)n_jobs, sizeof *jobs);
    int *combo = rs_calloc((size_t)n_jobs * MAX_SWEEPS, sizeof *combo);
    int rc = RS_OK;
    for (int i = 0; i < n_jobs && rc == RS_OK; i++) {
        jobs[i].v = base;
        /* first --sweep is the outermost loop */
        int rest = i;
        for (int s = a->n_sweeps - 1; s >= 0; s--) {
            combo[i * MAX_SWEEPS + s] = rest % a->sweeps[s].n;
            rest /= a->sweeps[s].n;
        }
        for (int s = 0; s < a->n_sweeps && rc == RS_OK; s++)
            rc = rs_variant_set(&jobs[i].v, a->sweeps[s].key, a->sweeps[s].values[combo[i * MAX_SWEEPS + s]],
                                "--sweep");
        if (rc == RS_OK)
            rc = rs_variant_validate(&jobs[i].v);
        if (a->n_sweeps)
            snprintf(jobs[i].dir, sizeof jobs[i].dir, "v%03d", i);
    }
    char *tdir = NULL, *tdisp = NULL, *cache = NULL;
    gen_pass_table *table = rs_calloc(1, sizeof *table);
    if (rc == RS_OK)
        rc = find_templates(&tdir, &tdisp);
    /* the pass table, then every variant against it, before anything is compiled */
    if (rc == RS_OK)
        rc = gen_pass_table_load(tdir, tdisp, table);
    for (int i = 0; rc == RS_OK && i < n_jobs; i++)
        rc = gen_pass_table_check_variant(table, &jobs[i].v);
    if (rc == RS_OK && (a->dynamic || a->spec) && a->glsl410) {
        rs_error("--glsl 410 with --mode %s: the Params storage buffer needs GLSL 4.30, want --mode baked",
                 a->spec ? "spec" : "dynamic");
        rc = RS_ERR;
    }
    if (rc == RS_OK && !a->no_cache)
        cache = a->cache ? rs_strdup(a->cache) : default_cache_dir();
    rs_stage st = {0};
    if (rc == RS_OK)
        rc = rs_stage_begin(&st, a->out);
    if (rc == RS_OK) {
        char bid[17];
        build_id(bid);
        /* spec mode: its modules serve every variant of a shape, in this run
         * and in later ones (values change, the module does not) */
        char *modules = cache && a->spec ? rs_path_join(cache, "modules") : NULL;
        if (modules && mkdir_quiet(modules) != RS_OK) {
            free(modules);
            modules = NULL;
        }
        gen_options o = {.passes = table,
                         .template_dir = tdir,
                         .display = tdisp,
                         .dynamic = a->dynamic,
                         .spec = a->spec,
                         .glsl410 = a->glsl410,
                         .optimize = a->optimize,
                         .module_cache = modules,
                         .build_id = bid};
        rs_progress prog;
        /* a single variant takes a second: a line only for a sweep */
        rs_progress_begin(&prog, "gen --sweep", "variants", a->n_sweeps ? n_jobs : 0, a->quiet);
        pool p = {.o = &o,
                  .cache = cache,
                  .build_id = bid,
                  .root = st.tmp_dir,
                  .jobs = jobs,
                  .n_jobs = n_jobs,
                  .progress = &prog};
        rc = run_pool(&p);
        rs_progress_end(&prog);
        if (rc == RS_OK && a->n_sweeps)
            rc = write_index(a, jobs, combo, n_jobs, st.tmp_dir);
        if (rc == RS_OK)
            rc = rs_stage_commit(&st);
        else
            rs_stage_abort(&st);
        free(modules);
    }
    free(table);
    free(tdir);
    free(tdisp);
    free(cache);
    free(jobs);
    free(combo);
    return rc;
}

int gen_main(int argc, char **argv)
{
    gen_args a;
    int rc = parse_args(argc, argv, &a);
    if (rc == RS_OK && a.have_poisson) {
        free_args(&a);
        return print_poisson(a.poisson, a.seed);
    }
    if (rc == RS_OK && !a.out) {
        usage_error("missing -o DIR", NULL);
        rc = RS_ERR;
    }
    if (rc == RS_OK)
        rc = gen_run(&a);
    free_args(&a);
    return rc == RS_OK ? 0 : RS_EXIT_BAD_INPUT;
}
