/* paths.c — the data folders of an installed or in-tree rsmc, and the
 * bundled-scene lookup (see paths.h for the rules). */
#include "paths.h"

#include <dirent.h>
#include <limits.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* The executable's folder, malloc'd, or NULL. /proc/self/exe rather than
 * argv[0]: it is the real file even when rsmc is run through $PATH or a
 * symlink. */
static char *exe_dir(void)
{
    char exe[4096];
    ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (n <= 0)
        return NULL;
    exe[n] = 0;
    return rs_dirname(exe);
}

/* DIR made absolute and free of "..", if DIR/PROBE exists, else NULL;
 * frees DIR. Canonical, so that messages and run.json name the folder
 * plainly ("/usr/local/share/rsmc/scenes", not ".../bin/../share/..."). */
static char *keep_if_holds(char *dir, const char *probe)
{
    char *p = rs_path_join(dir, probe);
    int ok = rs_file_exists(p);
    free(p);
    char *real = ok ? realpath(dir, NULL) : NULL;
    free(dir);
    return real;
}

char *rs_data_dir(const char *name, const char *probe)
{
    char *bin = exe_dir();
    char *found = NULL;
    if (bin) {
        char *installed = rs_sprintf("%s/../share/rsmc/%s", bin, name);
        found = keep_if_holds(installed, probe);
        if (!found)
            found = keep_if_holds(rs_sprintf("%s/../%s", bin, name), probe);
        free(bin);
    }
    if (!found)
        found = keep_if_holds(rs_strdup(name), probe);
    return found;
}

/* The scenes folder: the one that holds the bundled Cornell box. */
static char *scenes_dir(void)
{
    return rs_data_dir("scenes", "cornell-box/cornell.ini");
}

static int cmp_str(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

static int is_ini(const char *name)
{
    size_t n = strlen(name);
    return n > 4 && !strcmp(name + n - 4, ".ini");
}

/* The entries of DIR, sorted (readdir order is the file system's), without
 * "." and ".."; *N their count. Caller frees each and the array. */
static char **sorted_entries(const char *dir, int *n)
{
    *n = 0;
    DIR *d = opendir(dir);
    if (!d)
        return NULL;
    char **v = NULL;
    int cap = 0;
    struct dirent *e;
    while ((e = readdir(d))) {
        if (!strcmp(e->d_name, ".") || !strcmp(e->d_name, ".."))
            continue;
        if (*n == cap) {
            cap = cap ? cap * 2 : 16;
            v = rs_realloc(v, (size_t)cap * sizeof *v);
        }
        v[(*n)++] = rs_strdup(e->d_name);
    }
    closedir(d);
    if (*n)
        qsort(v, (size_t)*n, sizeof *v, cmp_str);
    return v;
}

static void free_entries(char **v, int n)
{
    for (int i = 0; i < n; i++)
        free(v[i]);
    free(v);
}

/* Calls FN(path, stem, ctx) for every bundled INI: the top folder's first,
 * then each subfolder's, all in byte order; stops when FN returns nonzero
 * and returns that. */
typedef int (*ini_fn)(const char *path, const char *stem, void *ctx);

static int each_in(const char *dir, ini_fn fn, void *ctx, int depth)
{
    int n, rc = 0;
    char **v = sorted_entries(dir, &n);
    for (int pass = 0; pass < 2 && !rc; pass++) /* files first, then folders */
        for (int i = 0; i < n && !rc; i++) {
            char *p = rs_path_join(dir, v[i]);
            int sub = rs_is_dir(p);
            if (pass == 0 && !sub && is_ini(v[i])) {
                char *stem = rs_strdup(v[i]);
                stem[strlen(stem) - 4] = 0;
                rc = fn(p, stem, ctx);
                free(stem);
            } else if (pass == 1 && sub && depth == 0) {
                rc = each_in(p, fn, ctx, 1);
            }
            free(p);
        }
    free_entries(v, n);
    return rc;
}

static int each_ini(const char *dir, ini_fn fn, void *ctx)
{
    return each_in(dir, fn, ctx, 0);
}

typedef struct find_ctx {
    const char *name;
    char *path;
} find_ctx;

static int match_name(const char *path, const char *stem, void *ctx)
{
    find_ctx *f = ctx;
    if (strcmp(stem, f->name))
        return 0;
    f->path = rs_strdup(path);
    return 1;
}

char *rs_scene_model_path(const char *ini_path, const char *p)
{
    char *dir = rs_dirname(ini_path);
    char *out;
    static const char prefix[] = "$RSMC_SCENES/";
    if (strncmp(p, prefix, sizeof prefix - 1) == 0) {
        const char *env = getenv("RSMC_SCENES");
        char *root;
        if (env && env[0]) {
            root = rs_strdup(env);
        } else {
            static const char *const tries[] = {"/../shared/scenes", "/../../shared/scenes",
                                                "/../../../shared/scenes"};
            root = NULL;
            for (size_t i = 0; i < RS_COUNT(tries) && !root; i++) {
                char *c = rs_sprintf("%s%s", dir, tries[i]);
                if (rs_is_dir(c))
                    root = c;
                else
                    free(c);
            }
            if (!root)
                root = rs_sprintf("%s%s", dir, tries[1]);
        }
        out = rs_path_join(root, p + sizeof prefix - 1);
        free(root);
    } else if (p[0] == '/') {
        out = rs_strdup(p);
    } else {
        out = rs_path_join(dir, p);
    }
    free(dir);
    return out;
}

/* S without blanks at either end, in place. */
static char *trim(char *s)
{
    s += strspn(s, " \t");
    size_t n = strlen(s);
    while (n && (s[n - 1] == ' ' || s[n - 1] == '\t' || s[n - 1] == '\r'))
        s[--n] = 0;
    return s;
}

char *rs_scene_ini_model(const char *ini)
{
    char *text = rs_read_file_quiet(ini, NULL), *save = NULL, *written = NULL;
    int in_model = 0;
    for (char *ln = text ? strtok_r(text, "\n", &save) : NULL; ln; ln = strtok_r(NULL, "\n", &save)) {
        ln = trim(ln);
        if (*ln == ';' || *ln == '#' || !*ln)
            continue;
        if (*ln == '[') {
            char *close = strchr(ln, ']');
            in_model = close && close - ln == 6 && !strncmp(ln, "[model", 6);
            continue;
        }
        char *sep = strpbrk(ln, "=:");
        if (!in_model || !sep)
            continue;
        *sep = 0;
        if (strcmp(trim(ln), "path"))
            continue;
        char *v = sep + 1;
        for (char *c = v; (c = strchr(c, ';')); c++) /* " ;" starts a comment */
            if (c > v && (c[-1] == ' ' || c[-1] == '\t')) {
                *c = 0;
                break;
            }
        written = trim(v); /* the loader refuses a second one: the first is it */
        break;
    }
    char *out = written && *written ? rs_scene_model_path(ini, written) : NULL;
    free(text);
    return out;
}

typedef struct name_list {
    char **v;
    int n, cap;
    int which; /* RS_SCENES_LOADABLE or RS_SCENES_MISSING */
} name_list;

static int add_name(const char *path, const char *stem, void *ctx)
{
    name_list *l = ctx;
    char *model = rs_scene_ini_model(path);
    int there = model && rs_file_exists(model) && !rs_is_dir(model);
    free(model);
    if (there != (l->which == RS_SCENES_LOADABLE))
        return 0;
    if (l->n == l->cap) {
        l->cap = l->cap ? l->cap * 2 : 16;
        l->v = rs_realloc(l->v, (size_t)l->cap * sizeof *l->v);
    }
    l->v[l->n++] = rs_strdup(stem);
    return 0;
}

char *rs_scene_names(int which)
{
    char *dir = scenes_dir();
    name_list l = {.which = which};
    if (dir)
        each_ini(dir, add_name, &l);
    free(dir);
    if (l.n)
        qsort(l.v, (size_t)l.n, sizeof *l.v, cmp_str);
    rs_buf b = {0};
    for (int i = 0; i < l.n; i++)
        rs_buf_printf(&b, "%s%s", i ? ", " : "", l.v[i]);
    free_entries(l.v, l.n);
    return b.data ? b.data : rs_strdup("");
}

static int looks_like_path(const char *s)
{
    return strchr(s, '/') || strchr(s, '.');
}

rs_result rs_scene_find(const char *arg, char **path)
{
    *path = NULL;
    if (rs_file_exists(arg) && !rs_is_dir(arg)) {
        *path = rs_strdup(arg);
        return RS_OK;
    }
    char *dir = scenes_dir();
    if (dir && arg[0] != '/') {
        char *rel = rs_path_join(dir, arg);
        if (rs_file_exists(rel) && !rs_is_dir(rel)) {
            free(dir);
            *path = rel;
            return RS_OK;
        }
        free(rel);
        find_ctx f = {.name = arg};
        if (!looks_like_path(arg) && each_ini(dir, match_name, &f)) {
            free(dir);
            *path = f.path;
            return RS_OK;
        }
    }
    if (looks_like_path(arg)) {
        free(dir);
        *path = rs_strdup(arg);
        return RS_OK;
    }
    char *names = rs_scene_names(RS_SCENES_LOADABLE);
    if (dir)
        rs_error("scene %s: not a file and not a bundled scene (bundled in %s: %s)", arg, dir, names);
    else
        rs_error("scene %s: not a file, and no bundled scenes folder was found", arg);
    free(names);
    free(dir);
    return RS_ERR;
}
