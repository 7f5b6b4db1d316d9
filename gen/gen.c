/* gen.c — `rsmc gen`: resolve the variant(s), then specialize, compile and
 * write each into a staged output folder (single variant, or a --sweep of
 * variants compiled in parallel), with a content-addressed cache. */
#include <dirent.h>
#include <elf.h>
#include <errno.h>
#include <link.h>
#include <sys/auxv.h>
#include <pthread.h>
#include <stdatomic.h>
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

/* A cache entry CACHE/KEY-BUILD is a copy of one variant's output folder
 * plus ENTRY_LIST, the list of its files: "rsmc-cache-entry 1", "key
 * VARIANT_KEY", one "f HASH SIZE PATH" line per file (sorted), and "sum
 * HASH" of the lines before it. A hit copies exactly the listed files and
 * checks each against its size and XXH3 hash as it reads it: a damaged
 * entry (a file changed, cut short or gone, or the list itself) is
 * generated again with one warning, and the new output replaces it. */
#define ENTRY_LIST ".rsmc-entry"
#define ENTRY_MAGIC "rsmc-cache-entry 1"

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

/* Writes DIR/REL, making its folders (silent). */
static int put_file(const char *dir, const char *rel, const char *data, size_t len)
{
    char *path = rs_path_join(dir, rel);
    char *parent = rs_dirname(path);
    int rc = mkdir_quiet(parent);
    FILE *f = rc == RS_OK ? fopen(path, "wb") : NULL;
    rc = f && fwrite(data, 1, len, f) == len ? RS_OK : RS_ERR;
    if (f && fclose(f) != 0)
        rc = RS_ERR;
    free(parent);
    free(path);
    return rc;
}

/* A relative path inside the entry: no leading '/', no "." or ".." part. */
static int plain_rel(const char *rel)
{
    if (!rel[0] || rel[0] == '/')
        return 0;
    for (const char *p = rel; *p;) {
        size_t n = strcspn(p, "/");
        if (n == 0 || (n == 1 && p[0] == '.') || (n == 2 && p[0] == '.' && p[1] == '.'))
            return 0;
        p += n;
        if (*p)
            p++;
    }
    return 1;
}

typedef enum { CACHE_MISS, CACHE_HIT, CACHE_DAMAGED } cache_result;

/* Copies the files of entry ENTRY's list TEXT into DIR, checking each, and
 * the variant key into KEY. CACHE_DAMAGED with the reason in WHY. */
static cache_result copy_listed(const char *entry, char *text, const char *dir, char key[17], char *why,
                                size_t cap)
{
    char *sum = strstr(text, "\nsum ");
    unsigned long long want = 0;
    char tail = 0;
    if (strncmp(text, ENTRY_MAGIC "\n", sizeof ENTRY_MAGIC) || !sum ||
        sscanf(sum + 5, "%16llx%c", &want, &tail) != 2 || tail != '\n' || sum[22] ||
        rs_hash64(text, (size_t)(sum - text) + 1, 0) != want) {
        snprintf(why, cap, "its file list does not match its hash");
        return CACHE_DAMAGED;
    }
    sum[1] = 0;
    int n_files = 0;
    char *save = NULL;
    for (char *ln = strtok_r(text + sizeof ENTRY_MAGIC, "\n", &save); ln; ln = strtok_r(NULL, "\n", &save)) {
        unsigned long long h = 0, size = 0;
        int at = 0;
        if (!strncmp(ln, "key ", 4) && strlen(ln) == 20) {
            memcpy(key, ln + 4, 17);
            continue;
        }
        if (sscanf(ln, "f %16llx %llu %n", &h, &size, &at) != 2 || !at || !plain_rel(ln + at)) {
            snprintf(why, cap, "its file list has a bad line");
            return CACHE_DAMAGED;
        }
        const char *rel = ln + at;
        char *path = rs_path_join(entry, rel);
        size_t len = 0;
        char *data = rs_read_file_quiet(path, &len);
        free(path);
        if (!data || len != size || rs_hash64(data, len, 0) != h) {
            snprintf(why, cap, "%s %s", rel, !data ? "is missing" : "does not match its hash");
            free(data);
            return CACHE_DAMAGED;
        }
        int rc = put_file(dir, rel, data, len);
        free(data);
        if (rc != RS_OK)
            return CACHE_MISS; /* the output folder, not the cache: generating reports it */
        n_files++;
    }
    if (!key[0] || !n_files) {
        snprintf(why, cap, "its file list names no %s", key[0] ? "file" : "variant key");
        return CACHE_DAMAGED;
    }
    return CACHE_HIT;
}

/* Copies cache entry NAME into DIR and its variant key into KEY. A damaged
 * entry prints one warning line. */
static cache_result cache_fetch(const char *cache, const char *name, const char *dir, char key[17])
{
    if (!cache)
        return CACHE_MISS;
    char *entry = rs_path_join(cache, name);
    if (!rs_is_dir(entry)) {
        free(entry);
        return CACHE_MISS;
    }
    char *list = rs_path_join(entry, ENTRY_LIST);
    char *text = rs_read_file_quiet(list, NULL);
    free(list);
    char why[600];
    key[0] = 0;
    cache_result r = CACHE_DAMAGED;
    if (text)
        r = copy_listed(entry, text, dir, key, why, sizeof why);
    else
        snprintf(why, sizeof why, "its file list is missing");
    free(text);
    if (r == CACHE_HIT)
        rs_log("gen: variant %s from cache %s", key, entry);
    else if (r == CACHE_DAMAGED)
        rs_warn("gen: cache entry %s is damaged (%s): generating it again", entry, why);
    free(entry);
    return r;
}

static int cmp_str(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

/* The regular files under DIR/REL (REL "" for DIR itself) as paths
 * relative to DIR, sorted by name at each level, appended to *LIST; the
 * staging marker is not part of an output. */
static int list_tree(const char *dir, const char *rel, char ***list, int *n)
{
    char *here = rel[0] ? rs_path_join(dir, rel) : rs_strdup(dir);
    DIR *d = opendir(here);
    int rc = d ? RS_OK : RS_ERR;
    char **names = NULL;
    int nn = 0;
    for (struct dirent *e; d && (e = readdir(d));) {
        if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, "..") || !strcmp(e->d_name, RS_STAGE_MARKER))
            continue;
        names = rs_realloc(names, (size_t)(nn + 1) * sizeof *names);
        names[nn++] = rs_strdup(e->d_name);
    }
    if (d)
        closedir(d);
    if (nn)
        qsort(names, (size_t)nn, sizeof *names, cmp_str);
    for (int i = 0; i < nn; i++) {
        char *r = rel[0] ? rs_path_join(rel, names[i]) : rs_strdup(names[i]);
        char *p = rs_path_join(here, names[i]);
        struct stat st;
        if (rc == RS_OK && stat(p, &st) != 0)
            rc = RS_ERR;
        else if (rc == RS_OK && S_ISDIR(st.st_mode))
            rc = list_tree(dir, r, list, n);
        else if (rc == RS_OK && S_ISREG(st.st_mode)) {
            *list = rs_realloc(*list, (size_t)(*n + 1) * sizeof **list);
            (*list)[(*n)++] = r;
            r = NULL;
        }
        free(r);
        free(p);
        free(names[i]);
    }
    free(names);
    free(here);
    return rc;
}

/* Copies the files of DIR into the new entry folder TMP and writes its list
 * (silent). */
static int fill_entry(const char *dir, const char *tmp, const char *key)
{
    char **files = NULL;
    int n = 0;
    int rc = list_tree(dir, "", &files, &n);
    rs_buf b = {0};
    rs_buf_printf(&b, ENTRY_MAGIC "\nkey %s\n", key);
    for (int i = 0; i < n; i++) {
        size_t len = 0;
        char *path = rs_path_join(dir, files[i]);
        char *data = rc == RS_OK ? rs_read_file_quiet(path, &len) : NULL;
        if (!data || put_file(tmp, files[i], data, len) != RS_OK)
            rc = RS_ERR;
        else
            rs_buf_printf(&b, "f %016llx %zu %s\n", (unsigned long long)rs_hash64(data, len, 0), len,
                          files[i]);
        free(data);
        free(path);
        free(files[i]);
    }
    free(files);
    if (rc == RS_OK) {
        char hex[17];
        rs_hex64(rs_hash64(b.data, b.len, 0), hex);
        rs_buf_printf(&b, "sum %s\n", hex);
        rc = put_file(tmp, ENTRY_LIST, b.data, b.len);
    }
    rs_buf_free(&b);
    return rc;
}

static atomic_int g_entry_serial; /* several workers store entries at once */

/* Stores DIR as cache entry NAME for variant KEY (best effort, silent);
 * REPLACE: the entry there is damaged, put this one in its place. The new
 * entry is written under a marked NAME.tmp-PID-N (rs_stage_sweep removes
 * one a killed process left) and renamed into place. */
static void cache_store(const char *cache, const char *name, const char *dir, const char *key, int replace)
{
    if (!cache || mkdir_quiet(cache) != RS_OK)
        return;
    char *entry = rs_path_join(cache, name);
    int serial = atomic_fetch_add(&g_entry_serial, 1);
    char *tmp = rs_sprintf("%s.tmp-%ld-%d", entry, (long)getpid(), serial);
    char *old = rs_sprintf("%s.tmp-%ld-%d-old", entry, (long)getpid(), serial);
    int rc = mkdir(tmp, 0777) == 0 && rs_stage_mark(tmp) == RS_OK ? fill_entry(dir, tmp, key) : RS_ERR;
    if (rc == RS_OK && replace && rs_is_dir(entry)) {
        rs_stage_mark(entry); /* moved aside, then removed: a kill in between leaves it to the sweep */
        if (rename(entry, old) == 0)
            rs_remove_tree(old);
    }
    if (rc == RS_OK && !rs_is_dir(entry) && rename(tmp, entry) == 0) {
        char *m = rs_path_join(entry, RS_STAGE_MARKER);
        unlink(m);
        free(m);
    } else if (rc != RS_OK || !rs_is_dir(entry)) {
        rs_log("gen: cannot store %s in the cache", name);
    }
    rs_remove_tree(tmp);
    free(old);
    free(tmp);
    free(entry);
}

/* Cache entries are KEY-BUILD: the cache key names the inputs, BUILD the
 * generator binary, so a rebuilt rsmc never reuses another build's output.
 * BUILD is the hash of the executable's GNU build-id note (ld --build-id, a
 * digest of the linked code, which the Makefile asks for); reading it is
 * free, where hashing the 10 MB executable cost most of a cached run. An
 * executable without the note is hashed whole. */
/* The hash of the executable's NT_GNU_BUILD_ID note, through its program
 * headers (the auxiliary vector's AT_PHDR: the running image, no file
 * read). RS_ERR when it has none. */
static int build_id_note(uint64_t *id)
{
    const ElfW(Phdr) *ph = (const ElfW(Phdr) *)getauxval(AT_PHDR);
    size_t n = (size_t)getauxval(AT_PHNUM);
    uintptr_t bias = 0;
    for (size_t i = 0; ph && i < n; i++)
        if (ph[i].p_type == PT_PHDR)
            bias = (uintptr_t)ph - (uintptr_t)ph[i].p_vaddr;
    for (size_t i = 0; ph && i < n; i++) {
        if (ph[i].p_type != PT_NOTE)
            continue;
        const char *p = (const char *)(bias + ph[i].p_vaddr), *end = p + ph[i].p_memsz;
        while ((size_t)(end - p) >= sizeof(ElfW(Nhdr))) {
            const ElfW(Nhdr) *nh = (const ElfW(Nhdr) *)p;
            const char *name = p + sizeof *nh;
            const char *desc = name + ((nh->n_namesz + 3u) & ~3u);
            if (desc > end || (size_t)(end - desc) < nh->n_descsz)
                break;
            if (nh->n_type == NT_GNU_BUILD_ID && nh->n_namesz == 4 && !memcmp(name, "GNU", 4) &&
                nh->n_descsz) {
                *id = rs_hash64(desc, nh->n_descsz, 0);
                return RS_OK;
            }
            p = desc + ((nh->n_descsz + 3u) & ~3u);
        }
    }
    return RS_ERR;
}

static void build_id(char out[17])
{
    uint64_t id = 0;
    if (build_id_note(&id) != RS_OK) {
        size_t len = 0;
        char *exe = rs_read_file_quiet("/proc/self/exe", &len);
        id = exe ? rs_hash64(exe, len, 0) : 0;
        free(exe);
    }
    rs_hex64(id, out);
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

/* Empties DIR but for the staging marker (DIR may be the staged folder). */
static int clear_dir(const char *dir)
{
    DIR *d = opendir(dir);
    if (!d)
        return rs_mkdir_p(dir);
    char **names = NULL;
    size_t n = 0;
    for (struct dirent *e; (e = readdir(d));)
        if (strcmp(e->d_name, ".") && strcmp(e->d_name, "..") && strcmp(e->d_name, RS_STAGE_MARKER)) {
            names = rs_realloc(names, (n + 1) * sizeof *names);
            names[n++] = rs_strdup(e->d_name);
        }
    closedir(d);
    int rc = RS_OK;
    for (size_t i = 0; i < n; i++) {
        char *p = rs_path_join(dir, names[i]);
        if (rs_remove_tree(p) != RS_OK)
            rc = RS_ERR;
        free(p);
        free(names[i]);
    }
    free(names);
    if (rc != RS_OK)
        rs_error("%s: cannot empty the folder", dir);
    return rc;
}

static int run_job(const pool *p, job *j)
{
    char entry[64] = "", ckey[17];
    char *dir = j->dir[0] ? rs_path_join(p->root, j->dir) : rs_strdup(p->root);
    int rc = rs_mkdir_p(dir);
    /* the cache key needs no baked sets (they follow from the parameters
     * and the build): a hit bakes nothing */
    cache_result cr = CACHE_MISS;
    if (rc == RS_OK && p->cache && gen_cache_key(p->o, &j->v, ckey) == RS_OK) {
        snprintf(entry, sizeof entry, "%s-%s", ckey, p->build_id);
        cr = cache_fetch(p->cache, entry, dir, j->key);
    }
    if (rc == RS_OK && cr != CACHE_HIT) {
        rs_bake b;
        memset(&b, 0, sizeof b);
        rc = clear_dir(dir);
        if (rc == RS_OK)
            rc = rs_bake_build(&j->v, &b);
        if (rc == RS_OK)
            rc = gen_variant_key(p->o, &j->v, &b, j->key);
        if (rc == RS_OK)
            rc = gen_write_variant(p->o, &j->v, &b, j->key, dir);
        if (rc == RS_OK && entry[0])
            cache_store(p->cache, entry, dir, j->key, cr == CACHE_DAMAGED);
        rs_bake_free(&b);
    }
    free(dir);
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
    /* glslang is set up by the first compile (gen_compile_init, once): a
     * run served from the cache never pays for it */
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
    if (cache) /* entries a killed gen was writing */
        rs_stage_sweep(cache, NULL);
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
