/* variant.c — see variant.h. One table describes every parameter: its key,
 * type, default, limits and where it lives in rs_variant; parsing, range
 * checks, presets, JSON and the canonical text are all driven by it.
 *
 * Limits (a bracket includes the end, a parenthesis excludes it):
 *
 *   key                     type   default  range
 *   attachments.lightpos    enum   rgba32f  rgba32f|rgba16f  gbuffer.lightpos format
 *   attachments.position    enum   rgba32f  rgba32f|rgba16f  gbuffer/rsm position format
 *   attachments.rsm         enum   separate separate|packed  the RSM layout the gather reads
 *   blur.size               int    4        1..15
 *   lighting.ambient        float  0.3      [0, 1000]
 *   pcss.bias_min           float  0.0015   [0, 1]        light-depth units
 *   pcss.bias_slope         float  0.004    [0, 1]        light-depth units
 *   pcss.blocker_points     path   ""       CSV of points, "" = generate
 *   pcss.blocker_samples    int    33       1..1024
 *   pcss.light_angle        float  2.0      [0, 90)       degrees
 *   pcss.mode               enum   pcss     pcss|pcf|hard|off
 *   pcss.pcf_radius         float  2.0      [0.5, 64]     RSM texels
 *   pcss.points             path   ""
 *   pcss.samples            int    33       1..1024
 *   pcss.seed               seed   2        0..4294967295
 *   rsm.enabled             bool   true
 *   rsm.intensity           float  1.0      [0, 1000]
 *   rsm.min_distance        float  0.1      [0, 10]       fraction of R
 *   rsm.points              path   ""
 *   rsm.radius              float  0.09     (0, 1]        uv units
 *   rsm.samples             int    151      1..1024
 *   rsm.scale               float  1.0      0.25|0.5|1    indirect term resolution / screen
 *   rsm.seed                seed   1        0..4294967295
 *   rsm.size                int    1024     16..8192
 *   rsm.weighting           enum   paper    paper|uniform
 *   ssao.bias               float  0.025    [0, 1000]     view-space units
 *   ssao.enabled            bool   true
 *   ssao.kernel             int    48       1..256
 *   ssao.noise              int    4        1..16
 *   ssao.power              float  1.0      (0, 16]
 *   ssao.radius             float  0.5      (0, 1000]     view-space units
 *   ssao.scale              float  1.0      0.25|0.5|1    ssao pass resolution / screen
 *   ssao.seed               seed   3        0..4294967295
 *
 * Bools accept true/false, 1/0, yes/no, on/off (any letter case). Floats are
 * checked after rounding to float (so 1e-50 is 0, not "positive"). Paths are
 * at most RS_PATH_MAX-1 bytes without control characters; a relative path
 * read from an INI file is resolved against that file's folder.
 */
#include "variant.h"

#include <errno.h>
#include <ini.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "util.h"

typedef enum { T_BOOL, T_INT, T_FLOAT, T_ENUM, T_SEED, T_PATH } ptype;

typedef struct param {
    const char *key;
    ptype type;
    size_t off;
    double def;               /* bool/int/float/enum index/seed */
    double lo, hi;            /* int/float limits */
    int lo_open, hi_open;     /* float: exclusive ends */
    const char *const *names; /* enum: NULL-terminated */
    int optional;             /* added after 0.1.0: a JSON object without it reads the default */
} param;

static const char *const weighting_names[] = {"paper", "uniform", NULL};
static const char *const pcss_mode_names[] = {"pcss", "pcf", "hard", "off", NULL};
static const char *const att_format_names[] = {"rgba32f", "rgba16f", NULL};
static const char *const rsm_layout_names[] = {"separate", "packed", NULL};

_Static_assert(sizeof(rs_weighting) == sizeof(int), "enum size");
_Static_assert(sizeof(rs_pcss_mode) == sizeof(int), "enum size");
_Static_assert(sizeof(rs_att_format) == sizeof(int), "enum size");
_Static_assert(sizeof(rs_rsm_layout) == sizeof(int), "enum size");

#define OFF(f) offsetof(rs_variant, f)
#define SEED_MAX 4294967295.0

/* Sorted by key (strcmp): the JSON object and the canonical text follow
 * this order; tests check it stays sorted. */
static const param params[] = {
    {"attachments.lightpos", T_ENUM, OFF(att_lightpos), RS_ATT_RGBA32F, 0, 0, 0, 0, att_format_names, 1},
    {"attachments.position", T_ENUM, OFF(att_position), RS_ATT_RGBA32F, 0, 0, 0, 0, att_format_names, 1},
    {"attachments.rsm", T_ENUM, OFF(att_rsm), RS_RSM_SEPARATE, 0, 0, 0, 0, rsm_layout_names, 1},
    {"blur.size", T_INT, OFF(blur_size), 4, 1, 15, 0, 0, NULL},
    {"lighting.ambient", T_FLOAT, OFF(lighting_ambient), 0.3, 0, 1000, 0, 0, NULL},
    {"pcss.bias_min", T_FLOAT, OFF(pcss_bias_min), 0.0015, 0, 1, 0, 0, NULL},
    {"pcss.bias_slope", T_FLOAT, OFF(pcss_bias_slope), 0.004, 0, 1, 0, 0, NULL},
    {"pcss.blocker_points", T_PATH, OFF(pcss_blocker_points), 0, 0, 0, 0, 0, NULL},
    {"pcss.blocker_samples", T_INT, OFF(pcss_blocker_samples), 33, 1, 1024, 0, 0, NULL},
    {"pcss.light_angle", T_FLOAT, OFF(pcss_light_angle), 2.0, 0, 90, 0, 1, NULL},
    {"pcss.mode", T_ENUM, OFF(pcss_mode), RS_PCSS_PCSS, 0, 0, 0, 0, pcss_mode_names},
    {"pcss.pcf_radius", T_FLOAT, OFF(pcss_pcf_radius), 2.0, 0.5, 64, 0, 0, NULL},
    {"pcss.points", T_PATH, OFF(pcss_points), 0, 0, 0, 0, 0, NULL},
    {"pcss.samples", T_INT, OFF(pcss_samples), 33, 1, 1024, 0, 0, NULL},
    {"pcss.seed", T_SEED, OFF(pcss_seed), 2, 0, SEED_MAX, 0, 0, NULL},
    {"rsm.enabled", T_BOOL, OFF(rsm_enabled), 1, 0, 1, 0, 0, NULL},
    {"rsm.intensity", T_FLOAT, OFF(rsm_intensity), 1.0, 0, 1000, 0, 0, NULL},
    {"rsm.min_distance", T_FLOAT, OFF(rsm_min_distance), 0.1, 0, 10, 0, 0, NULL},
    {"rsm.points", T_PATH, OFF(rsm_points), 0, 0, 0, 0, 0, NULL},
    {"rsm.radius", T_FLOAT, OFF(rsm_radius), 0.09, 0, 1, 1, 0, NULL},
    {"rsm.samples", T_INT, OFF(rsm_samples), 151, 1, 1024, 0, 0, NULL},
    {"rsm.scale", T_FLOAT, OFF(rsm_scale), 1.0, 0.25, 1, 0, 0, NULL, 1},
    {"rsm.seed", T_SEED, OFF(rsm_seed), 1, 0, SEED_MAX, 0, 0, NULL},
    {"rsm.size", T_INT, OFF(rsm_size), 1024, 16, 8192, 0, 0, NULL},
    {"rsm.weighting", T_ENUM, OFF(rsm_weighting), RS_WEIGHT_PAPER, 0, 0, 0, 0, weighting_names},
    {"ssao.bias", T_FLOAT, OFF(ssao_bias), 0.025, 0, 1000, 0, 0, NULL},
    {"ssao.enabled", T_BOOL, OFF(ssao_enabled), 1, 0, 1, 0, 0, NULL},
    {"ssao.kernel", T_INT, OFF(ssao_kernel), 48, 1, 256, 0, 0, NULL},
    {"ssao.noise", T_INT, OFF(ssao_noise), 4, 1, 16, 0, 0, NULL},
    {"ssao.power", T_FLOAT, OFF(ssao_power), 1.0, 0, 16, 1, 0, NULL},
    {"ssao.radius", T_FLOAT, OFF(ssao_radius), 0.5, 0, 1000, 1, 0, NULL},
    {"ssao.scale", T_FLOAT, OFF(ssao_scale), 1.0, 0.25, 1, 0, 0, NULL, 1},
    {"ssao.seed", T_SEED, OFF(ssao_seed), 3, 0, SEED_MAX, 0, 0, NULL},
};
#define N_PARAMS ((int)RS_COUNT(params))

static const char *keys[N_PARAMS + 1];

/* The "seed" preset: SPEC §4's table, set explicitly (the source report's
 * configuration). Keys outside that table (points files, pcf_radius) keep
 * their current values. */
static const char *const preset_seed[] = {
    "rsm.enabled=true",
    "rsm.samples=151",
    "rsm.radius=0.09",
    "rsm.intensity=1.0",
    "rsm.weighting=paper",
    "rsm.min_distance=0.1",
    "rsm.size=1024",
    "rsm.seed=1",
    "rsm.scale=1",
    "pcss.mode=pcss",
    "pcss.samples=33",
    "pcss.blocker_samples=33",
    "pcss.light_angle=2.0",
    "pcss.bias_min=0.0015",
    "pcss.bias_slope=0.004",
    "pcss.seed=2",
    "ssao.enabled=true",
    "ssao.kernel=48",
    "ssao.radius=0.5",
    "ssao.bias=0.025",
    "ssao.power=1.0",
    "ssao.noise=4",
    "ssao.seed=3",
    "blur.size=4",
    "lighting.ambient=0.3",
    NULL,
};

/* The "fast" preset (SPEC §4): the seed preset's sample counts, with the
 * indirect term at quarter resolution and SSAO (and so the blur) at half
 * (docs/PERF.md §11, "Indirect light at reduced resolution", and §16 have
 * the measured quality and frame time), the gather reading one packed RSM
 * texel a sample (§12) and PCSS's blocker search on 16 of the 33 points
 * (§16: the quality floors hold on every bundled scene; 12 holds too, with
 * less margin). */
static const char *const preset_fast[] = {
    "rsm.scale=0.25",
    "ssao.scale=0.5",
    "attachments.rsm=packed",
    "pcss.blocker_samples=16",
    NULL,
};

/* ---- table access ---- */

static const param *find_param(const char *key)
{
    for (int i = 0; i < N_PARAMS; i++)
        if (strcmp(params[i].key, key) == 0)
            return &params[i];
    return NULL;
}

static void *field(rs_variant *v, const param *p)
{
    return (char *)v + p->off;
}
static const void *cfield(const rs_variant *v, const param *p)
{
    return (const char *)v + p->off;
}

static int get_int(const rs_variant *v, const param *p)
{
    int x;
    memcpy(&x, cfield(v, p), sizeof x);
    return x;
}

static void put_int(rs_variant *v, const param *p, int x)
{
    memcpy(field(v, p), &x, sizeof x);
}

/* Text of the allowed values, e.g. "1..1024", "(0, 1]", "paper|uniform". */
/* The pass-size keys (ssao.scale, rsm.scale) take one of a few values, not
 * a range: the pass table's size rules allow only those. */
static int is_choice_param(const param *p)
{
    return strcmp(p->key, "ssao.scale") == 0 || strcmp(p->key, "rsm.scale") == 0;
}

static void range_text(const param *p, char *buf, size_t cap)
{
    char a[32], b[32];
    switch (p->type) {
    case T_BOOL:
        snprintf(buf, cap, "true|false");
        break;
    case T_INT:
        snprintf(buf, cap, "%ld..%ld", (long)p->lo, (long)p->hi);
        break;
    case T_SEED:
        snprintf(buf, cap, "0..4294967295");
        break;
    case T_FLOAT:
        if (is_choice_param(p)) {
            snprintf(buf, cap, "0.25|0.5|1");
            break;
        }
        snprintf(a, sizeof a, "%g", p->lo);
        snprintf(b, sizeof b, "%g", p->hi);
        snprintf(buf, cap, "%c%s, %s%c", p->lo_open ? '(' : '[', a, b, p->hi_open ? ')' : ']');
        break;
    case T_ENUM: {
        size_t n = 0;
        buf[0] = 0;
        for (int i = 0; p->names[i]; i++)
            n += (size_t)snprintf(buf + n, n < cap ? cap - n : 0, "%s%s", i ? "|" : "", p->names[i]);
        break;
    }
    case T_PATH:
        snprintf(buf, cap, "a CSV file of at most %d bytes of path", RS_PATH_MAX - 1);
        break;
    }
}

/* Error text "ORIGIN: key=value: reason, want RANGE" into ERR. */
static int fail(char *err, size_t cap, const char *origin, const param *p, const char *value,
                const char *reason)
{
    char range[128];
    range_text(p, range, sizeof range);
    snprintf(err, cap, "%s: %s=%s: %s, want %s", origin, p->key, value, reason, range);
    return RS_ERR;
}

static int float_in_range(const param *p, float f)
{
    if (!isfinite(f))
        return 0;
    if (is_choice_param(p))
        return f == 0.25f || f == 0.5f || f == 1.0f;
    if (p->lo_open ? !(f > (float)p->lo) : !(f >= (float)p->lo))
        return 0;
    if (p->hi_open ? !(f < (float)p->hi) : !(f <= (float)p->hi))
        return 0;
    return 1;
}

static int parse_bool(const char *s, int *out)
{
    static const char *const t[] = {"true", "1", "yes", "on"};
    static const char *const f[] = {"false", "0", "no", "off"};
    for (size_t i = 0; i < RS_COUNT(t); i++) {
        if (strcasecmp(s, t[i]) == 0) {
            *out = 1;
            return 0;
        }
        if (strcasecmp(s, f[i]) == 0) {
            *out = 0;
            return 0;
        }
    }
    return -1;
}

/* Copies S without leading/trailing blanks into BUF (truncating at CAP). */
static void trim_copy(char *buf, size_t cap, const char *s)
{
    while (*s == ' ' || *s == '\t')
        s++;
    size_t n = strlen(s);
    while (n > 0 && (s[n - 1] == ' ' || s[n - 1] == '\t' || s[n - 1] == '\r' || s[n - 1] == '\n'))
        n--;
    if (n >= cap)
        n = cap - 1;
    memcpy(buf, s, n);
    buf[n] = 0;
}

static int check_path(const param *p, const char *path, const char *value, const char *origin, char *err,
                      size_t cap)
{
    if (strlen(path) >= RS_PATH_MAX)
        return fail(err, cap, origin, p, value, "path too long");
    for (const unsigned char *c = (const unsigned char *)path; *c; c++)
        if (*c < 0x20 || *c == 0x7f)
            return fail(err, cap, origin, p, value, "control character in path");
    return RS_OK;
}

/* Parses VALUE for P and stores it. BASE_DIR (or NULL) resolves relative
 * paths. On error writes the message into ERR and returns RS_ERR. */
static int set_param(rs_variant *v, const param *p, const char *value, const char *origin,
                     const char *base_dir, char *err, size_t cap)
{
    char tok[64];
    switch (p->type) {
    case T_BOOL: {
        int b;
        trim_copy(tok, sizeof tok, value);
        if (parse_bool(tok, &b) != 0)
            return fail(err, cap, origin, p, value, "not a boolean");
        put_int(v, p, b);
        return RS_OK;
    }
    case T_INT:
    case T_SEED: {
        long x;
        if (rs_parse_long(value, &x) != RS_OK) {
            trim_copy(tok, sizeof tok, value);
            char *end;
            strtol(tok, &end, 10);
            if (end != tok && *end == 0) /* digits only: strtol overflowed */
                return fail(err, cap, origin, p, value, "out of range");
            return fail(err, cap, origin, p, value, "not an integer");
        }
        if ((double)x < p->lo || (double)x > p->hi)
            return fail(err, cap, origin, p, value, "out of range");
        if (p->type == T_SEED) {
            uint32_t s = (uint32_t)x;
            memcpy(field(v, p), &s, sizeof s);
        } else {
            put_int(v, p, (int)x);
        }
        return RS_OK;
    }
    case T_FLOAT: {
        double d;
        if (rs_parse_double(value, &d) != RS_OK) {
            trim_copy(tok, sizeof tok, value);
            char *end;
            double t = strtod(tok, &end);
            if (end != tok && *end == 0) /* a number, but NaN, inf or overflowing */
                return fail(err, cap, origin, p, value, isnan(t) ? "not a number" : "not a finite number");
            return fail(err, cap, origin, p, value, "not a number");
        }
        float f = (float)d;
        if (!float_in_range(p, f))
            return fail(err, cap, origin, p, value, "out of range");
        memcpy(field(v, p), &f, sizeof f);
        return RS_OK;
    }
    case T_ENUM:
        trim_copy(tok, sizeof tok, value);
        for (int i = 0; p->names[i]; i++) {
            if (strcasecmp(tok, p->names[i]) == 0) {
                put_int(v, p, i);
                return RS_OK;
            }
        }
        return fail(err, cap, origin, p, value, "unknown value");
    case T_PATH: {
        char *buf = rs_malloc(strlen(value) + 1);
        trim_copy(buf, strlen(value) + 1, value);
        char *full = NULL;
        if (buf[0] && buf[0] != '/' && base_dir && strcmp(base_dir, ".") != 0)
            full = rs_path_join(base_dir, buf);
        const char *path = full ? full : buf;
        int rc = check_path(p, path, value, origin, err, cap);
        if (rc == RS_OK)
            memcpy(field(v, p), path, strlen(path) + 1);
        free(full);
        free(buf);
        return rc;
    }
    }
    return RS_ERR;
}

static int set_key(rs_variant *v, const char *key, const char *value, const char *origin,
                   const char *base_dir, char *err, size_t cap)
{
    const param *p = find_param(key);
    if (!p) {
        snprintf(err, cap, "%s: unknown key '%s'", origin, key);
        return RS_ERR;
    }
    return set_param(v, p, value, origin, base_dir, err, cap);
}

/* ---- public: defaults, presets, set ---- */

static void put_default(rs_variant *v, const param *p)
{
    switch (p->type) {
    case T_BOOL:
    case T_INT:
    case T_ENUM:
        put_int(v, p, (int)p->def);
        break;
    case T_SEED: {
        uint32_t s = (uint32_t)p->def;
        memcpy(field(v, p), &s, sizeof s);
        break;
    }
    case T_FLOAT: {
        float f = (float)p->def;
        memcpy(field(v, p), &f, sizeof f);
        break;
    }
    case T_PATH:
        ((char *)field(v, p))[0] = 0;
        break;
    }
}

void rs_variant_defaults(rs_variant *v)
{
    memset(v, 0, sizeof *v);
    for (int i = 0; i < N_PARAMS; i++)
        put_default(v, &params[i]);
}

static int apply_preset(rs_variant *v, const char *const *kv)
{
    for (int i = 0; kv[i]; i++)
        if (rs_variant_set_kv(v, kv[i], "--preset") != RS_OK)
            return RS_ERR; /* table bug; message already printed */
    return RS_OK;
}

/* seed sets SPEC §4's table; fast is seed plus its reduced resolutions, so
 * that the two differ in those keys only. */
int rs_variant_preset(rs_variant *v, const char *name)
{
    const int fast = name && strcmp(name, "fast") == 0;
    if (!name || (!fast && strcmp(name, "seed") != 0)) {
        rs_error("--preset: unknown preset '%s', want seed|fast", name ? name : "");
        return RS_ERR;
    }
    if (apply_preset(v, preset_seed) != RS_OK)
        return RS_ERR;
    return fast ? apply_preset(v, preset_fast) : RS_OK;
}

int rs_variant_set(rs_variant *v, const char *key, const char *value, const char *origin)
{
    char err[2048];
    if (set_key(v, key, value, origin ? origin : "--set", NULL, err, sizeof err) != RS_OK) {
        rs_error("%s", err);
        return RS_ERR;
    }
    return RS_OK;
}

int rs_variant_canonical_value(const char *key, const char *value, char *buf, size_t cap, char *err,
                               size_t err_cap)
{
    rs_variant v;
    rs_variant_defaults(&v);
    if (set_key(&v, key, value, "variant", NULL, err, err_cap) != RS_OK)
        return RS_ERR;
    return rs_variant_value_text(&v, key, buf, cap);
}

int rs_variant_set_kv(rs_variant *v, const char *kv, const char *origin)
{
    if (!origin)
        origin = "--set";
    const char *eq = strchr(kv, '=');
    if (!eq) {
        rs_error("%s: '%s': want key=value", origin, kv);
        return RS_ERR;
    }
    size_t n = (size_t)(eq - kv);
    char *key = rs_malloc(n + 1);
    memcpy(key, kv, n);
    key[n] = 0;
    char *k = rs_malloc(n + 1);
    trim_copy(k, n + 1, key);
    free(key);
    int rc = rs_variant_set(v, k, eq + 1, origin);
    free(k);
    return rc;
}

/* ---- INI ---- */

typedef struct ini_ctx {
    rs_variant *v;
    const char *path;
    char *dir;
    FILE *f;
    int line;      /* line the reader returned last (1-based) */
    int long_line; /* first line longer than inih's buffer, or 0 */
    int max_line;  /* longest line that fits (characters, without the newline) */
    int err_line;  /* line of the first handler error, or 0 */
    char err[2048];
} ini_ctx;

/* fgets-style reader that counts lines, so the handler knows its line
 * (Debian's inih is built without INI_HANDLER_LINENO). */
static char *ini_reader_fn(char *str, int num, void *stream)
{
    ini_ctx *c = stream;
    c->max_line = num - 2;
    if (!fgets(str, num, c->f))
        return NULL;
    c->line++;
    size_t n = strlen(str);
    if (n > 0 && str[n - 1] != '\n') {
        int ch = fgetc(c->f);
        if (ch != EOF && ch != '\n') {
            /* the line does not fit: skip the rest and report it */
            while ((ch = fgetc(c->f)) != EOF && ch != '\n') {
            }
            if (!c->long_line)
                c->long_line = c->line;
        }
    }
    return str;
}

static int ini_handler_fn(void *user, const char *section, const char *name, const char *value)
{
    ini_ctx *c = user;
    if (c->err_line)
        return 1; /* only the first error is reported */
    char origin[RS_PATH_MAX + 32];
    snprintf(origin, sizeof origin, "%s:%d", c->path, c->line);
    if (c->long_line == c->line) {
        snprintf(c->err, sizeof c->err, "%s: line too long, want at most %d characters", origin, c->max_line);
        c->err_line = c->line;
        return 1;
    }
    char *key = section && section[0] ? rs_sprintf("%s.%s", section, name) : rs_strdup(name);
    int rc = set_key(c->v, key, value ? value : "", origin, c->dir, c->err, sizeof c->err);
    free(key);
    if (rc != RS_OK)
        c->err_line = c->line;
    return 1;
}

/* Line LINE of PATH (1-based) for a message: at most CAP-1 bytes, line end
 * dropped, bytes outside printable ASCII shown as '?'. */
static void quote_line(const char *path, int line, char *buf, size_t cap)
{
    buf[0] = '\0';
    FILE *f = fopen(path, "rb");
    if (!f)
        return;
    size_t n = 0;
    int ln = 1, ch;
    while ((ch = fgetc(f)) != EOF && ln <= line) {
        if (ch == '\n') {
            ln++;
            continue;
        }
        if (ln == line && ch != '\r' && n + 1 < cap)
            buf[n++] = (ch >= 0x20 && ch < 0x7f) ? (char)ch : '?';
    }
    buf[n] = '\0';
    fclose(f);
}

int rs_variant_load_ini(rs_variant *v, const char *path)
{
    ini_ctx c;
    memset(&c, 0, sizeof c);
    c.v = v;
    c.path = path;
    if (rs_is_dir(path)) {
        rs_error("%s: cannot read: %s", path, strerror(EISDIR));
        return RS_ERR;
    }
    c.f = fopen(path, "rb");
    if (!c.f) {
        rs_error("%s: cannot read: %s", path, strerror(errno));
        return RS_ERR;
    }
    c.dir = rs_dirname(path);
    /* Work on a copy so a failing file leaves V untouched. */
    rs_variant tmp = *v;
    c.v = &tmp;
    int ret = ini_parse_stream(ini_reader_fn, &c, ini_handler_fn, &c);
    int read_err = ferror(c.f);
    fclose(c.f);
    free(c.dir);
    int syntax_line = ret > 0 ? ret : 0;
    if (read_err) {
        rs_error("%s: cannot read: I/O error", path);
        return RS_ERR;
    }
    if (c.long_line && (!c.err_line || c.long_line < c.err_line) &&
        (!syntax_line || c.long_line <= syntax_line)) {
        rs_error("%s:%d: line too long, want at most %d characters", path, c.long_line, c.max_line);
        return RS_ERR;
    }
    if (syntax_line && (!c.err_line || syntax_line < c.err_line)) {
        char text[64];
        quote_line(path, syntax_line, text, sizeof text);
        rs_error("%s:%d: malformed line '%s', want [section] or key = value", path, syntax_line, text);
        return RS_ERR;
    }
    if (c.err_line) {
        rs_error("%s", c.err);
        return RS_ERR;
    }
    if (ret != 0) {
        rs_error("%s: cannot parse (inih error %d)", path, ret);
        return RS_ERR;
    }
    *v = tmp;
    return RS_OK;
}

/* ---- checks ---- */

int rs_variant_validate(const rs_variant *v)
{
    char err[2048];
    /* Re-check every field (a struct filled by hand or from JSON must obey
     * the same limits); cross-field rules go below. */
    for (int i = 0; i < N_PARAMS; i++) {
        const param *p = &params[i];
        char val[64];
        switch (p->type) {
        case T_BOOL:
            if (get_int(v, p) != 0 && get_int(v, p) != 1) {
                snprintf(val, sizeof val, "%d", get_int(v, p));
                rs_error("%s", (fail(err, sizeof err, "variant", p, val, "not a boolean"), err));
                return RS_ERR;
            }
            break;
        case T_INT:
            if (get_int(v, p) < p->lo || get_int(v, p) > p->hi) {
                snprintf(val, sizeof val, "%d", get_int(v, p));
                rs_error("%s", (fail(err, sizeof err, "variant", p, val, "out of range"), err));
                return RS_ERR;
            }
            break;
        case T_ENUM: {
            int n = 0;
            while (p->names[n])
                n++;
            if (get_int(v, p) < 0 || get_int(v, p) >= n) {
                snprintf(val, sizeof val, "%d", get_int(v, p));
                rs_error("%s", (fail(err, sizeof err, "variant", p, val, "unknown value"), err));
                return RS_ERR;
            }
            break;
        }
        case T_FLOAT: {
            float f;
            memcpy(&f, cfield(v, p), sizeof f);
            if (!float_in_range(p, f)) {
                if (isfinite(f))
                    rs_fmt_float(val, f);
                else
                    snprintf(val, sizeof val, "%g", (double)f);
                rs_error("%s", (fail(err, sizeof err, "variant", p, val, "out of range"), err));
                return RS_ERR;
            }
            break;
        }
        case T_SEED:
            break;
        case T_PATH: {
            const char *s = cfield(v, p);
            if (!memchr(s, 0, RS_PATH_MAX)) {
                rs_error("variant: %s: path not terminated", p->key);
                return RS_ERR;
            }
            if (check_path(p, s, s, "variant", err, sizeof err) != RS_OK) {
                rs_error("%s", err);
                return RS_ERR;
            }
            break;
        }
        }
    }
    /* Cross-field rules: none so far (every combination of valid values is
     * a valid variant; e.g. pcss.mode = off simply ignores the pcss sets). */
    return RS_OK;
}

/* ---- JSON, canonical text, keys ---- */

static void value_text(const rs_variant *v, const param *p, char *buf, size_t cap)
{
    switch (p->type) {
    case T_BOOL:
        snprintf(buf, cap, "%s", get_int(v, p) ? "true" : "false");
        break;
    case T_INT:
        snprintf(buf, cap, "%d", get_int(v, p));
        break;
    case T_SEED: {
        uint32_t s;
        memcpy(&s, cfield(v, p), sizeof s);
        snprintf(buf, cap, "%u", (unsigned)s);
        break;
    }
    case T_FLOAT: {
        float f;
        char t[32];
        memcpy(&f, cfield(v, p), sizeof f);
        snprintf(buf, cap, "%s", rs_fmt_float(t, f));
        break;
    }
    case T_ENUM: {
        int i = get_int(v, p);
        int n = 0;
        while (p->names[n])
            n++;
        snprintf(buf, cap, "%s", i >= 0 && i < n ? p->names[i] : "?");
        break;
    }
    case T_PATH:
        snprintf(buf, cap, "%s", (const char *)cfield(v, p));
        break;
    }
}

/* Floats are written as raw JSON numbers in rs_fmt_float's shortest
 * round-trip text ("0.09", not 0.0900000035762787): deterministic, equal to
 * the baked GLSL literals, and read back exactly by rs_variant_from_json. */
cJSON *rs_variant_to_json(const rs_variant *v)
{
    cJSON *o = cJSON_CreateObject();
    char buf[RS_PATH_MAX + 64];
    for (int i = 0; i < N_PARAMS; i++) {
        const param *p = &params[i];
        cJSON *item = NULL;
        switch (p->type) {
        case T_BOOL:
            item = cJSON_CreateBool(get_int(v, p) != 0);
            break;
        case T_INT:
            item = cJSON_CreateNumber(get_int(v, p));
            break;
        case T_SEED: {
            uint32_t s;
            memcpy(&s, cfield(v, p), sizeof s);
            item = cJSON_CreateNumber((double)s);
            break;
        }
        case T_FLOAT:
            value_text(v, p, buf, sizeof buf);
            item = cJSON_CreateRaw(buf);
            break;
        case T_ENUM:
        case T_PATH:
            value_text(v, p, buf, sizeof buf);
            item = cJSON_CreateString(buf);
            break;
        }
        cJSON_AddItemToObject(o, p->key, item);
    }
    return o;
}

int rs_variant_from_json(rs_variant *v, const cJSON *obj, const char *origin)
{
    char err[2048];
    if (!origin)
        origin = "json";
    if (!cJSON_IsObject(obj)) {
        rs_error("%s: parameters: not a JSON object", origin);
        return RS_ERR;
    }
    for (const cJSON *it = obj->child; it; it = it->next) {
        if (!it->string || !find_param(it->string)) {
            rs_error("%s: unknown key '%s'", origin, it->string ? it->string : "");
            return RS_ERR;
        }
    }
    rs_variant tmp = *v;
    for (int i = 0; i < N_PARAMS; i++) {
        const param *p = &params[i];
        const cJSON *it = cJSON_GetObjectItemCaseSensitive(obj, p->key);
        if (!it && p->optional) { /* written before the key existed: its default */
            put_default(&tmp, p);
            continue;
        }
        if (!it) {
            rs_error("%s: missing key '%s'", origin, p->key);
            return RS_ERR;
        }
        char *shown = cJSON_IsRaw(it) ? rs_strdup(it->valuestring) : cJSON_PrintUnformatted(it);
        int rc = RS_OK;
        switch (p->type) {
        case T_BOOL:
            if (!cJSON_IsBool(it))
                rc = fail(err, sizeof err, origin, p, shown, "not a boolean");
            else
                put_int(&tmp, p, cJSON_IsTrue(it) ? 1 : 0);
            break;
        case T_INT:
        case T_SEED:
            if (!cJSON_IsNumber(it) || it->valuedouble != floor(it->valuedouble))
                rc = fail(err, sizeof err, origin, p, shown, "not an integer");
            else if (it->valuedouble < p->lo || it->valuedouble > p->hi)
                rc = fail(err, sizeof err, origin, p, shown, "out of range");
            else if (p->type == T_SEED) {
                uint32_t s = (uint32_t)it->valuedouble;
                memcpy(field(&tmp, p), &s, sizeof s);
            } else
                put_int(&tmp, p, (int)it->valuedouble);
            break;
        case T_FLOAT: {
            float f = 0;
            if (cJSON_IsRaw(it)) {
                double d;
                if (rs_parse_double(it->valuestring, &d) != RS_OK) {
                    rc = fail(err, sizeof err, origin, p, shown, "not a number");
                    break;
                }
                f = strtof(it->valuestring, NULL);
            } else if (cJSON_IsNumber(it)) {
                f = rs_float_from_text_double(it->valuedouble);
            } else {
                rc = fail(err, sizeof err, origin, p, shown, "not a number");
                break;
            }
            if (!float_in_range(p, f))
                rc = fail(err, sizeof err, origin, p, shown, "out of range");
            else
                memcpy(field(&tmp, p), &f, sizeof f);
            break;
        }
        case T_ENUM:
        case T_PATH:
            if (!cJSON_IsString(it))
                rc = fail(err, sizeof err, origin, p, shown, "not a string");
            else
                rc = set_param(&tmp, p, it->valuestring, origin, NULL, err, sizeof err);
            break;
        }
        free(shown);
        if (rc != RS_OK) {
            rs_error("%s", err);
            return RS_ERR;
        }
    }
    *v = tmp;
    return RS_OK;
}

char *rs_variant_canonical(const rs_variant *v)
{
    rs_buf b = {0};
    char buf[RS_PATH_MAX + 64];
    rs_buf_puts(&b, "");
    for (int i = 0; i < N_PARAMS; i++) {
        value_text(v, &params[i], buf, sizeof buf);
        rs_buf_printf(&b, "%s=%s\n", params[i].key, buf);
    }
    return b.data;
}

const char *const *rs_variant_keys(void)
{
    if (!keys[0])
        for (int i = 0; i < N_PARAMS; i++)
            keys[i] = params[i].key;
    return keys;
}

int rs_variant_value_text(const rs_variant *v, const char *key, char *buf, size_t cap)
{
    const param *p = find_param(key);
    if (!p)
        return RS_ERR;
    value_text(v, p, buf, cap);
    return RS_OK;
}
