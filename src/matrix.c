/* matrix.c — `rsmc matrix`: the command line and the matrix file.
 *
 *   rsmc matrix MATRIX.ini -o DIR [--shard K/N] [--only GROUP]... [--update-golden BACKEND[,..]]
 *   rsmc matrix --summarize DIR          (the graph's last edge)
 *   rsmc matrix --merge DIR... -o OUT    (shards' results into one summary)
 *
 * The file format is in README.md ("Matrix"). Parse, then validate: the
 * handler stores keys with their line numbers, mx_validate() resolves the
 * names ([scene] variants, [compare] a/b) and reports the first bad one. */
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "cli.h"
#include "ini_file.h"
#include "matrix.h"
#include "scene.h"
#include "util.h"
#include "variant.h"

static const char *const known_backends[] = {"gl", "vk", "gl-spirv", "null"};

typedef struct parse_ctx {
    mx_matrix *m;
    const char *path;
    int sec_kind;                 /* 0 [matrix], 1 [variant], 2 [scene], 3 [compare] */
    int idx;                      /* the current variant/scene/compare */
    char want[RS_PATH_MAX + 400]; /* a message made for one value */
} parse_ctx;

int mx_backend_index(const mx_matrix *m, const char *name)
{
    for (int i = 0; i < m->n_backends; i++)
        if (!strcmp(m->backends[i], name))
            return i;
    return -1;
}

/* names become folder names and ninja paths: keep them plain */
static int good_name(const char *s)
{
    if (!*s || strlen(s) >= MX_NAME || *s == '.' || *s == '-')
        return 0;
    for (; *s; s++)
        if (!strchr("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789._=+-", *s))
            return 0;
    return 1;
}

/* relative to the matrix file; canonical when it exists (stable edge paths) */
static char *resolve(const mx_matrix *m, const char *p)
{
    char *r = p[0] == '/' ? rs_strdup(p) : rs_path_join(m->base, p), abs[PATH_MAX];
    if (realpath(r, abs))
        free(r), r = rs_strdup(abs);
    return r;
}

static void append_words(char **dst, const char *words)
{
    char *n = rs_sprintf("%s%s%s", *dst ? *dst : "", *dst && **dst ? " " : "", words);
    free(*dst);
    *dst = n;
}

/* "128x128 112x112" */
static rs_result parse_sizes(const char *v, int *w, int *h, int *n)
{
    *n = 0;
    char *t = rs_strdup(v), *save = NULL;
    rs_result rc = RS_OK;
    for (char *tok = strtok_r(t, " \t", &save); tok && rc == RS_OK; tok = strtok_r(NULL, " \t", &save)) {
        int a = 0, b = 0;
        char tail = 0;
        if (*n >= MX_MAX_SIZES || sscanf(tok, "%dx%d%c", &a, &b, &tail) != 2 || a < 1 || b < 1 || a > 8192 ||
            b > 8192)
            rc = RS_ERR;
        else
            w[*n] = a, h[*n] = b, (*n)++;
    }
    free(t);
    return *n ? rc : RS_ERR;
}

static int parse_yes_no(const char *v)
{
    if (!strcmp(v, "yes") || !strcmp(v, "true") || !strcmp(v, "1"))
        return 1;
    if (!strcmp(v, "no") || !strcmp(v, "false") || !strcmp(v, "0"))
        return 0;
    return -1;
}

static rs_result parse_backends(mx_matrix *m, const char *v)
{
    m->n_backends = 0;
    char *t = rs_strdup(v), *save = NULL;
    rs_result rc = RS_OK;
    for (char *tok = strtok_r(t, " \t", &save); tok; tok = strtok_r(NULL, " \t", &save)) {
        int known = 0;
        for (size_t i = 0; i < RS_COUNT(known_backends); i++)
            known |= !strcmp(tok, known_backends[i]);
        if (!known || m->n_backends >= MX_MAX_BACKENDS || mx_backend_index(m, tok) >= 0)
            rc = RS_ERR;
        else
            snprintf(m->backends[m->n_backends++], sizeof m->backends[0], "%s", tok);
    }
    free(t);
    return m->n_backends ? rc : RS_ERR;
}

static rs_result parse_modes(mx_matrix *m, const char *v)
{
    m->n_modes = 0;
    char *t = rs_strdup(v), *save = NULL;
    rs_result rc = RS_OK;
    for (char *tok = strtok_r(t, " \t", &save); tok; tok = strtok_r(NULL, " \t", &save)) {
        if ((strcmp(tok, "baked") && strcmp(tok, "dynamic")) || m->n_modes >= 2 ||
            (m->n_modes && !strcmp(m->modes[0], tok)))
            rc = RS_ERR;
        else
            snprintf(m->modes[m->n_modes++], sizeof m->modes[0], "%s", tok);
    }
    free(t);
    return m->n_modes ? rc : RS_ERR;
}

static rs_result parse_checks(mx_matrix *m, const char *v)
{
    static const char *const names[] = {"pairs", "same", "ref", "modes", "golden"};
    m->checks = 0;
    char *t = rs_strdup(v), *save = NULL;
    rs_result rc = RS_OK;
    for (char *tok = strtok_r(t, " \t", &save); tok; tok = strtok_r(NULL, " \t", &save)) {
        int bit = 0;
        for (size_t i = 0; i < RS_COUNT(names); i++)
            if (!strcmp(tok, names[i]))
                bit = 1 << i;
        if (!bit && strcmp(tok, "none"))
            rc = RS_ERR;
        m->checks |= bit;
    }
    free(t);
    return rc;
}

/* ---- the INI handler: one function per section kind; each returns NULL or
 * what the value should have been --------------------------------------- */

/* The words KEY=VALUE of a `set`, each checked as gen checks a --set (a
 * key gen knows, a value it takes), so that a matrix cannot plan a variant
 * that gen refuses. NULL, or the first bad word's message in WANT. */
static const char *check_sets(const char *words, char *want, size_t cap)
{
    char *t = rs_strdup(words), *save = NULL;
    const char *bad = NULL;
    for (char *tok = strtok_r(t, " \t", &save); tok && !bad; tok = strtok_r(NULL, " \t", &save)) {
        char *eq = strchr(tok, '=');
        char canon[RS_PATH_MAX + 64], err[RS_PATH_MAX + 256];
        if (!eq || eq == tok) {
            snprintf(want, cap, "'%s': want blank-separated KEY=VALUE words", tok);
            bad = want;
            break;
        }
        *eq = 0;
        if (rs_variant_canonical_value(tok, eq + 1, canon, sizeof canon, err, sizeof err) != RS_OK) {
            /* "variant: KEY=VALUE: reason, want RANGE" */
            const char *why = !strncmp(err, "variant: ", 9) ? err + 9 : err;
            snprintf(want, cap, "%s", why);
            bad = want;
        }
    }
    free(t);
    return bad;
}

static const char *matrix_key(parse_ctx *c, mx_matrix *m, const char *key, const char *v, int line)
{
    if (!strcmp(key, "preset")) {
        /* gen's presets (src/variant.c rs_variant_preset) */
        if (strcmp(v, "seed") && strcmp(v, "fast"))
            return "unknown preset, want seed or fast";
        free(m->preset);
        m->preset = rs_strdup(v);
    } else if (!strcmp(key, "set")) {
        const char *bad = check_sets(v, c->want, sizeof c->want);
        if (bad)
            return bad;
        append_words(&m->sets, v);
    } else if (!strcmp(key, "backends")) {
        if (parse_backends(m, v) != RS_OK)
            return "want 1..4 distinct words of gl vk gl-spirv null";
    } else if (!strcmp(key, "modes")) {
        if (parse_modes(m, v) != RS_OK)
            return "want baked, dynamic or both";
    } else if (!strcmp(key, "sizes")) {
        if (parse_sizes(v, m->w, m->h, &m->n_sizes) != RS_OK)
            return "want 1..8 sizes WxH, 1..8192 each";
    } else if (!strcmp(key, "repeat")) {
        long n = 0;
        if (rs_parse_long(v, &n) != RS_OK || n < 1 || n > 4)
            return "want 1..4";
        m->repeat = (int)n;
    } else if (!strcmp(key, "checks")) {
        if (parse_checks(m, v) != RS_OK)
            return "want words of pairs same ref modes golden, or none";
    } else if (!strcmp(key, "validate") || !strcmp(key, "pairs")) {
        char **dst = key[0] == 'v' ? &m->validate : &m->pairs_text;
        free(*dst);
        *dst = rs_strdup(v);
        *(key[0] == 'v' ? &m->validate_line : &m->pairs_line) = line;
    } else if (!strcmp(key, "tolerances") || !strcmp(key, "golden")) {
        char **dst = key[0] == 't' ? &m->tolerances : &m->golden;
        free(*dst);
        *dst = resolve(m, v);
        if (key[0] == 't' && !rs_file_exists(*dst))
            return "file not found";
    } else {
        return "unknown key (want preset set backends modes sizes repeat checks validate pairs tolerances "
               "golden)";
    }
    return NULL;
}

static const char *variant_key(parse_ctx *c, mx_variant *v, const char *key, const char *val)
{
    if (!strcmp(key, "set")) {
        const char *bad = check_sets(val, c->want, sizeof c->want);
        if (bad)
            return bad;
        append_words(&v->sets, val);
    } else if (!strcmp(key, "product")) {
        if ((v->product = parse_yes_no(val)) < 0)
            return "want yes or no";
    } else {
        return "unknown key (want set product)";
    }
    return NULL;
}

static const char *scene_key(mx_matrix *m, mx_scene *sc, const char *key, const char *val, int line)
{
    if (!strcmp(key, "path")) {
        free(sc->path);
        sc->path = resolve(m, val);
        if (!rs_file_exists(sc->path))
            return "file not found";
    } else if (!strcmp(key, "sizes")) {
        if (parse_sizes(val, sc->w, sc->h, &sc->n_sizes) != RS_OK)
            return "want 1..8 sizes WxH, 1..8192 each";
    } else if (!strcmp(key, "variants")) {
        free(sc->variants);
        sc->variants = rs_strdup(val);
        sc->variants_line = line;
    } else if (!strcmp(key, "product")) {
        if ((sc->product = parse_yes_no(val)) < 0)
            return "want yes or no";
    } else {
        return "unknown key (want path sizes variants product)";
    }
    return NULL;
}

static const char *compare_key(mx_compare *c, const char *key, const char *val, int line)
{
    if (!strcmp(key, "a") || !strcmp(key, "b")) {
        snprintf(key[0] == 'a' ? c->a_text : c->b_text, sizeof c->a_text, "%s", val);
        *(key[0] == 'a' ? &c->a_line : &c->b_line) = line;
    } else if (!strcmp(key, "row")) {
        if (!good_name(val))
            return "want a name of letters, digits and ._=+-";
        snprintf(c->row, sizeof c->row, "%s", val);
    } else if (!strcmp(key, "expect")) {
        if (strcmp(val, "pass") && strcmp(val, "fail"))
            return "want pass or fail";
        c->expect_fail = !strcmp(val, "fail");
    } else if (!strcmp(key, "attachment")) {
        if (strlen(val) >= MX_NAME || !strchr(val, '.'))
            return "want PASS.ATTACHMENT, e.g. lighting.color";
        snprintf(c->attachment, sizeof c->attachment, "%s", val);
    } else {
        return "unknown key (want a b row expect attachment)";
    }
    return NULL;
}

/* "[variant NAME]" and the like: a new entry */
static const char *open_section(parse_ctx *c, const char *sec)
{
    mx_matrix *m = c->m;
    char kind[16] = "", name[MX_NAME] = ""; /* a longer name fails the length check below */
    if (!strcmp(sec, "matrix")) {
        c->sec_kind = 0;
        return NULL;
    }
    if (sscanf(sec, "%15s %63s", kind, name) != 2 || !good_name(name) ||
        strlen(sec) != strlen(kind) + 1 + strlen(name))
        return "want [matrix], [variant NAME], [scene NAME] or [compare NAME] (NAME: letters, digits, ._=+-)";
    if (!strcmp(kind, "variant")) {
        if (m->n_variants >= MX_MAX_VARIANTS)
            return "too many variants (at most 256)";
        for (int i = 0; i < m->n_variants; i++)
            if (!strcmp(m->variants[i].name, name))
                return "variant defined twice";
        mx_variant *v = &m->variants[c->idx = m->n_variants++];
        snprintf(v->name, sizeof v->name, "%s", name);
        v->sets = rs_strdup("");
        v->product = 1;
        c->sec_kind = 1;
    } else if (!strcmp(kind, "scene")) {
        if (m->n_scenes >= MX_MAX_SCENES)
            return "too many scenes (at most 64)";
        for (int i = 0; i < m->n_scenes; i++)
            if (!strcmp(m->scenes[i].name, name))
                return "scene defined twice";
        mx_scene *s = &m->scenes[c->idx = m->n_scenes++];
        snprintf(s->name, sizeof s->name, "%s", name);
        s->product = 1;
        c->sec_kind = 2;
    } else if (!strcmp(kind, "compare")) {
        if (m->n_compares >= MX_MAX_COMPARES)
            return "too many compares (at most 64)";
        mx_compare *k = &m->compares[c->idx = m->n_compares++];
        snprintf(k->name, sizeof k->name, "%s", name);
        snprintf(k->row, sizeof k->row, "compare");
        c->sec_kind = 3;
    } else {
        return "want [matrix], [variant NAME], [scene NAME] or [compare NAME]";
    }
    return NULL;
}

static int on_key(void *user, const char *section, const char *key, const char *value, int line, char *err,
                  size_t cap)
{
    parse_ctx *c = user;
    mx_matrix *m = c->m;
    const char *want;
    if (!key) {
        want = open_section(c, section);
        if (want)
            snprintf(err, cap, "%s:%d: [%s]: %s", c->path, line, section, want);
        return want ? RS_ERR : RS_OK;
    }
    if (!*section)
        want = "key before any section (want [matrix] first)";
    else if (c->sec_kind == 0)
        want = matrix_key(c, m, key, value, line);
    else if (c->sec_kind == 1)
        want = variant_key(c, &m->variants[c->idx], key, value);
    else if (c->sec_kind == 2)
        want = scene_key(m, &m->scenes[c->idx], key, value, line);
    else
        want = compare_key(&m->compares[c->idx], key, value, line);
    if (want)
        snprintf(err, cap, "%s:%d: [%s] %s = %s: %s", c->path, line, section, key, value, want);
    return want ? RS_ERR : RS_OK;
}

/* ---- validate: names that refer to other sections ------------------------ */

static int variant_index(const mx_matrix *m, const char *name)
{
    for (int i = 0; i < m->n_variants; i++)
        if (!strcmp(m->variants[i].name, name))
            return i;
    return -1;
}

static int scene_index(const mx_matrix *m, const char *name)
{
    for (int i = 0; i < m->n_scenes; i++)
        if (!strcmp(m->scenes[i].name, name))
            return i;
    return -1;
}

static rs_result validate_pairs(mx_matrix *m)
{
    m->n_pairs = 0;
    if (!m->pairs_text) { /* every pair, in the order of backends */
        for (int a = 0; a < m->n_backends; a++)
            for (int b = a + 1; b < m->n_backends; b++)
                m->pairs[m->n_pairs][0] = a, m->pairs[m->n_pairs++][1] = b;
        return RS_OK;
    }
    char *t = rs_strdup(m->pairs_text), *save = NULL;
    rs_result rc = RS_OK;
    for (char *tok = strtok_r(t, " \t", &save); tok && rc == RS_OK; tok = strtok_r(NULL, " \t", &save)) {
        char *colon = strchr(tok, ':');
        int a = -1, b = -1;
        if (colon) {
            *colon = 0;
            a = mx_backend_index(m, tok), b = mx_backend_index(m, colon + 1);
        }
        if (a < 0 || b < 0 || a == b || m->n_pairs >= MX_MAX_PAIRS) {
            rs_error("%s:%d: [matrix] pairs = %s: want words A:B of two different listed backends", m->path,
                     m->pairs_line, m->pairs_text);
            rc = RS_ERR;
        } else {
            m->pairs[m->n_pairs][0] = a, m->pairs[m->n_pairs++][1] = b;
        }
    }
    free(t);
    return rc;
}

/* "SCENE/VARIANT/MODE/BACKEND" of a [compare] */
static rs_result parse_ref(const mx_matrix *m, const mx_compare *c, int which, mx_ref *r)
{
    const char *text = which ? c->b_text : c->a_text;
    char s[MX_NAME + 1], v[MX_NAME + 1], md[16], b[16], extra;
    r->scene = r->variant = r->mode = r->backend = -1;
    if (sscanf(text, "%64[^/]/%64[^/]/%15[^/]/%15[^/]%c", s, v, md, b, &extra) == 4) {
        r->scene = scene_index(m, s);
        r->variant = variant_index(m, v);
        r->mode = !strcmp(md, "baked") ? 0 : !strcmp(md, "dynamic") ? 1 : -1;
        for (size_t i = 0; i < RS_COUNT(known_backends); i++)
            if (!strcmp(b, known_backends[i]))
                r->backend = (int)i;
    }
    if (r->scene < 0 || r->variant < 0 || r->mode < 0 || r->backend < 0) {
        rs_error("%s:%d: [compare %s] %s = %s: want SCENE/VARIANT/baked|dynamic/BACKEND of defined names",
                 m->path, which ? c->b_line : c->a_line, c->name, which ? "b" : "a", text);
        return RS_ERR;
    }
    return RS_OK;
}

static rs_result validate_scene(mx_matrix *m, mx_scene *sc)
{
    if (!sc->path) {
        rs_error("%s: [scene %s]: path missing", m->path, sc->name);
        return RS_ERR;
    }
    /* the scene file as run reads it (keys, values, its model file), not
     * the model itself: "SCENE.ini:LINE: ..." */
    if (rs_scene_check(sc->path) != RS_OK)
        return RS_ERR;
    if (!sc->n_sizes) {
        memcpy(sc->w, m->w, sizeof sc->w), memcpy(sc->h, m->h, sizeof sc->h);
        sc->n_sizes = m->n_sizes;
    }
    if (!sc->variants)
        return RS_OK;
    char *t = rs_strdup(sc->variants), *save = NULL;
    rs_result rc = RS_OK;
    for (char *tok = strtok_r(t, " \t", &save); tok && rc == RS_OK; tok = strtok_r(NULL, " \t", &save)) {
        if (variant_index(m, tok) < 0) {
            rs_error("%s:%d: [scene %s] variants = %s: '%s' is no [variant]", m->path, sc->variants_line,
                     sc->name, sc->variants, tok);
            rc = RS_ERR;
        }
    }
    free(t);
    return rc;
}

static rs_result validate(mx_matrix *m)
{
    if (!m->n_scenes || !m->n_variants) {
        rs_error("%s: want at least one [scene NAME] and one [variant NAME]", m->path);
        return RS_ERR;
    }
    if (m->validate) {
        char *t = rs_strdup(m->validate), *save = NULL;
        for (char *tok = strtok_r(t, " \t", &save); tok; tok = strtok_r(NULL, " \t", &save)) {
            if (mx_backend_index(m, tok) < 0) {
                rs_error("%s:%d: [matrix] validate = %s: '%s' is not in backends", m->path, m->validate_line,
                         m->validate, tok);
                free(t);
                return RS_ERR;
            }
        }
        free(t);
    }
    if (validate_pairs(m) != RS_OK)
        return RS_ERR;
    for (int i = 0; i < m->n_scenes; i++)
        if (validate_scene(m, &m->scenes[i]) != RS_OK)
            return RS_ERR;
    for (int i = 0; i < m->n_compares; i++) {
        mx_compare *c = &m->compares[i];
        if (!c->a_text[0] || !c->b_text[0]) {
            rs_error("%s: [compare %s]: want both a and b", m->path, c->name);
            return RS_ERR;
        }
        if (parse_ref(m, c, 0, &c->a) != RS_OK || parse_ref(m, c, 1, &c->b) != RS_OK)
            return RS_ERR;
    }
    return RS_OK;
}

rs_result mx_load(const char *path, mx_matrix *m)
{
    memset(m, 0, sizeof *m);
    char abs[PATH_MAX];
    if (!realpath(path, abs)) {
        rs_error("%s: cannot read: no such file", path);
        return RS_ERR;
    }
    m->path = rs_strdup(path);
    m->abs_path = rs_strdup(abs);
    m->base = rs_dirname(abs);
    m->sets = rs_strdup("");
    m->validate = NULL;
    parse_backends(m, "gl vk");
    parse_modes(m, "baked");
    m->w[0] = m->h[0] = 128, m->n_sizes = 1;
    m->repeat = 1;
    m->checks = MX_CHECK_PAIRS | MX_CHECK_SAME | MX_CHECK_REF | MX_CHECK_MODES | MX_CHECK_GOLDEN;
    parse_ctx c = {.m = m, .path = path};
    if (rs_ini_load(path, on_key, &c) != RS_OK || validate(m) != RS_OK) {
        mx_free(m);
        return RS_ERR;
    }
    return RS_OK;
}

void mx_free(mx_matrix *m)
{
    for (int i = 0; i < m->n_variants; i++)
        free(m->variants[i].sets);
    for (int i = 0; i < m->n_scenes; i++)
        free(m->scenes[i].path), free(m->scenes[i].variants);
    free(m->path), free(m->abs_path), free(m->base), free(m->preset), free(m->sets);
    free(m->validate), free(m->tolerances), free(m->golden), free(m->pairs_text);
    memset(m, 0, sizeof *m);
}

/* ---- command line ---------------------------------------------------------- */

static int usage_err(const char *msg, const char *arg)
{
    rs_error("matrix: %s%s%s (usage: rsmc matrix MATRIX.ini -o DIR [--shard K/N] [--only GROUP]... "
             "[--update-golden BACKEND[,...]] | --summarize DIR | --merge DIR... -o OUT)",
             msg, arg ? " " : "", arg ? arg : "");
    return RS_EXIT_BAD_INPUT;
}

static rs_result parse_shard(const char *v, int *k, int *n)
{
    char tail;
    return sscanf(v, "%d/%d%c", k, n, &tail) == 2 && *n >= 1 && *n <= 1000 && *k >= 1 && *k <= *n ? RS_OK
                                                                                                  : RS_ERR;
}

/* TEST_TOTAL_SHARDS / TEST_SHARD_INDEX (Bazel: index from 0) when no --shard */
static rs_result shard_from_env(mx_options *o)
{
    const char *n = getenv("TEST_TOTAL_SHARDS"), *k = getenv("TEST_SHARD_INDEX");
    if (o->shards || !n || !*n)
        return RS_OK;
    long ln = 0, lk = -1;
    if (rs_parse_long(n, &ln) != RS_OK || ln < 1 || ln > 1000 || !k || rs_parse_long(k, &lk) != RS_OK ||
        lk < 0 || lk >= ln) {
        rs_error("TEST_TOTAL_SHARDS=%s TEST_SHARD_INDEX=%s: want 1..1000 shards and an index 0..N-1", n,
                 k ? k : "(unset)");
        return RS_ERR;
    }
    o->shards = (int)ln, o->shard = (int)lk + 1;
    return RS_OK;
}

static int parse_opts(int argc, char **argv, const char **matrix, mx_options *o)
{
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        int takes = !strcmp(a, "-o") || !strcmp(a, "--shard") || !strcmp(a, "--only") ||
                    !strcmp(a, "--update-golden");
        if (takes && i + 1 >= argc)
            return usage_err("missing value after", a);
        if (!strcmp(a, "-o"))
            o->out = argv[++i];
        else if (!strcmp(a, "--shard")) {
            if (parse_shard(argv[++i], &o->shard, &o->shards) != RS_OK)
                return usage_err("--shard wants K/N with 1 <= K <= N <= 1000, got", argv[i]);
        } else if (!strcmp(a, "--only")) {
            if (o->n_only >= MX_MAX_ONLY)
                return usage_err("too many --only (at most 32):", argv[i + 1]);
            o->only[o->n_only++] = argv[++i];
        } else if (!strcmp(a, "--update-golden"))
            o->update_golden = argv[++i];
        else if (a[0] == '-' && a[1])
            return usage_err("unknown option", a);
        else if (*matrix)
            return usage_err("one matrix file only, got another:", a);
        else
            *matrix = a;
    }
    if (!*matrix)
        return usage_err("want a matrix file", NULL);
    if (!o->out)
        return usage_err("want -o DIR", NULL);
    return shard_from_env(o) == RS_OK ? 0 : RS_EXIT_BAD_INPUT;
}

/* every --update-golden backend is one of the matrix's, and a golden folder is set */
static rs_result check_golden_opts(const mx_matrix *m, const mx_options *o)
{
    if (!o->update_golden)
        return RS_OK;
    if (!m->golden) {
        rs_error("--update-golden %s: %s has no [matrix] golden = FOLDER", o->update_golden, m->path);
        return RS_ERR;
    }
    char *t = rs_strdup(o->update_golden), *save = NULL;
    rs_result rc = RS_OK;
    for (char *tok = strtok_r(t, ",", &save); tok && rc == RS_OK; tok = strtok_r(NULL, ",", &save)) {
        if (mx_backend_index(m, tok) < 0) {
            rs_error("--update-golden %s: '%s' is not in the backends of %s", o->update_golden, tok, m->path);
            rc = RS_ERR;
        }
    }
    free(t);
    return rc;
}

static int generate_main(int argc, char **argv)
{
    const char *path = NULL;
    mx_options o = {0};
    int rc = parse_opts(argc, argv, &path, &o);
    if (rc)
        return rc;
    char self[PATH_MAX];
    ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1);
    if (n <= 0) {
        rs_error("matrix: cannot find this binary (/proc/self/exe)");
        return RS_EXIT_BAD_INPUT;
    }
    self[n] = 0;
    o.rsmc = self;
    mx_matrix *m = rs_calloc(1, sizeof *m);
    rc = RS_OK;
    if (mx_load(path, m) != RS_OK)
        rc = RS_ERR;
    else if (check_golden_opts(m, &o) != RS_OK || mx_write_graph(m, &o) != RS_OK)
        rc = RS_ERR, mx_free(m);
    else
        mx_free(m);
    free(m);
    return rc == RS_OK ? 0 : RS_EXIT_BAD_INPUT;
}

int matrix_main(int argc, char **argv)
{
    if (argc >= 2 && !strcmp(argv[1], "--job"))
        return mx_job_main(argc - 1, argv + 1);
    if (argc >= 2 && !strcmp(argv[1], "--store-golden"))
        return mx_store_golden_main(argc - 1, argv + 1);
    if (argc >= 2 && !strcmp(argv[1], "--summarize"))
        return mx_summarize_main(argc - 1, argv + 1);
    if (argc >= 2 && !strcmp(argv[1], "--merge"))
        return mx_merge_main(argc - 1, argv + 1);
    return generate_main(argc, argv);
}
