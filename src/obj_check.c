/* obj_check.c — the strict OBJ pre-pass (obj_check.h). One walk over the
 * bytes, no allocation per line: each statement is split into tokens by
 * pointer, and only its number or index tokens are copied (to a small
 * buffer, for strtod/strtol). */
#include "obj_check.h"
#include "util.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum { MAX_TOKENS = 16, TOKEN_MAX = 64, STMT_SHOWN = 80 };

/* One statement: its line, its tokens (token 0 the keyword) and its text. */
typedef struct obj_line {
    const char *name;
    long line;
    const char *start, *end; /* the statement, without the line end */
    int n;                   /* tokens, at most MAX_TOKENS kept */
    int more;                /* tokens beyond MAX_TOKENS (faces may have many) */
    const char *tok[MAX_TOKENS];
    int len[MAX_TOKENS];
} obj_line;

/* Counts of v, vt, vn, f so far; statements of no OBJ keyword (skipped
 * with one warning: the first one's line and word). */
typedef struct obj_counts {
    long v, vt, vn, f;
    long unknown, unknown_line;
    char unknown_word[32];
} obj_counts;

static int is_blank(char c)
{
    return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v';
}

static int fail(const obj_line *l, const char *fmt, ...) RS_PRINTF(2, 3);
static int fail(const obj_line *l, const char *fmt, ...)
{
    int shown = (int)(l->end - l->start);
    char why[160];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(why, sizeof why, fmt, ap);
    va_end(ap);
    rs_error("%s:%ld: cannot load: %.*s%s: %s", l->name, l->line, shown > STMT_SHOWN ? STMT_SHOWN : shown,
             l->start, shown > STMT_SHOWN ? "..." : "", why);
    return RS_ERR;
}

/* Splits [p, end) into tokens; a '#' token starts a comment. */
static void split(obj_line *l, const char *p, const char *end)
{
    while (end > p && is_blank(end[-1]))
        end--;
    l->start = p;
    l->end = end;
    l->n = l->more = 0;
    while (p < end) {
        while (p < end && is_blank(*p))
            p++;
        if (p == end || *p == '#')
            break;
        const char *t = p;
        while (p < end && !is_blank(*p))
            p++;
        if (l->n < MAX_TOKENS) {
            l->tok[l->n] = t;
            l->len[l->n++] = (int)(p - t);
        } else {
            l->more++;
        }
    }
}

static int token_is(const obj_line *l, int i, const char *word)
{
    return l->len[i] == (int)strlen(word) && memcmp(l->tok[i], word, (size_t)l->len[i]) == 0;
}

static int is_digit(char c)
{
    return c >= '0' && c <= '9';
}

/* A finite decimal number: [+-] digits [. digits] [e [+-] digits], with a
 * digit before or after the point. Checked by hand, as strtod would also
 * take nan, inf and hex, and is the slow part on a 27 MB OBJ; strtod runs
 * only for an exponent, which may overflow to inf. */
static int is_number(const char *t, int len)
{
    int i = 0, digits = 0;
    if (i < len && (t[i] == '+' || t[i] == '-'))
        i++;
    for (; i < len && is_digit(t[i]); i++)
        digits++;
    if (i < len && t[i] == '.')
        for (i++; i < len && is_digit(t[i]); i++)
            digits++;
    if (!digits)
        return 0;
    if (i == len)
        return 1;
    if (t[i] != 'e' && t[i] != 'E')
        return 0;
    i++;
    if (i < len && (t[i] == '+' || t[i] == '-'))
        i++;
    if (i == len || len >= TOKEN_MAX)
        return 0;
    for (; i < len; i++)
        if (!is_digit(t[i]))
            return 0;
    char buf[TOKEN_MAX];
    memcpy(buf, t, (size_t)len);
    buf[len] = '\0';
    return isfinite(strtod(buf, NULL));
}

/* A whole-token integer with an optional sign, into *K (no overflow: at
 * most 18 digits). */
static int parse_index(const char *t, int len, long *k)
{
    int i = 0, neg = 0;
    if (i < len && (t[i] == '+' || t[i] == '-'))
        neg = t[i++] == '-';
    if (i == len || len - i > 18)
        return 0;
    long v = 0;
    for (; i < len; i++) {
        if (!is_digit(t[i]))
            return 0;
        v = v * 10 + (t[i] - '0');
    }
    *k = neg ? -v : v;
    return 1;
}

/* v, vt, vn: between LO and HI numbers. */
static int check_numbers(const obj_line *l, int lo, int hi, const char *want)
{
    int got = l->n - 1 + l->more;
    if (got < lo || got > hi)
        return fail(l, "want %s, got %d", want, got);
    for (int i = 1; i < l->n; i++) {
        if (!is_number(l->tok[i], l->len[i])) {
            char t[TOKEN_MAX];
            snprintf(t, sizeof t, "%.*s", l->len[i] < TOKEN_MAX - 1 ? l->len[i] : TOKEN_MAX - 1, l->tok[i]);
            return fail(l, "'%s' is not a finite number", t);
        }
    }
    return RS_OK;
}

/* One index of kind WHAT ("vertex", "texture coordinate", "normal") with
 * COUNT of them so far, in [t, t + len). */
static int check_index(const obj_line *l, const char *t, int len, const char *what, long count)
{
    if (len <= 0)
        return fail(l, "%s index missing", what);
    long k = 0;
    if (!parse_index(t, len, &k))
        return fail(l, "%s index '%.*s' is not an integer", what, len < TOKEN_MAX ? len : TOKEN_MAX, t);
    if (k == 0)
        return fail(l, "%s index 0 (OBJ counts from 1)", what);
    if (k > count || -k > count)
        return fail(l, "%s index %ld, only %ld so far", what, k, count);
    return RS_OK;
}

/* One vertex of f, l or p, the token [t, end): v, v/vt, v//vn or v/vt/vn. */
static int check_ref(const obj_line *l, const char *t, const char *end, const obj_counts *c)
{
    const char *s1 = memchr(t, '/', (size_t)(end - t));
    const char *s2 = s1 ? memchr(s1 + 1, '/', (size_t)(end - s1 - 1)) : NULL;
    if (s2 && memchr(s2 + 1, '/', (size_t)(end - s2 - 1)))
        return fail(l, "vertex reference '%.*s' has more than 3 parts", (int)(end - t), t);
    const char *v_end = s1 ? s1 : end;
    if (check_index(l, t, (int)(v_end - t), "vertex", c->v) != RS_OK)
        return RS_ERR;
    if (s1) {
        const char *vt_end = s2 ? s2 : end;
        if ((vt_end > s1 + 1 || !s2) &&
            check_index(l, s1 + 1, (int)(vt_end - s1 - 1), "texture coordinate", c->vt) != RS_OK)
            return RS_ERR;
    }
    if (s2 && check_index(l, s2 + 1, (int)(end - s2 - 1), "normal", c->vn) != RS_OK)
        return RS_ERR;
    return RS_OK;
}

/* f, l, p: at least MIN vertices, each a valid reference. The statement's
 * text is walked again, as a polygon may have more than MAX_TOKENS. */
static int check_element(const obj_line *l, long min, const char *kind, const obj_counts *c)
{
    long got = l->n - 1 + l->more;
    if (got < min)
        return fail(l, "%s with %ld vertices, want %ld or more", kind, got, min);
    const char *p = l->tok[0] + l->len[0];
    for (long i = 0; i < got; i++) {
        while (is_blank(*p))
            p++;
        const char *t = p;
        while (p < l->end && !is_blank(*p))
            p++;
        if (check_ref(l, t, p, c) != RS_OK)
            return RS_ERR;
    }
    return RS_OK;
}

/* The statements of the OBJ format besides those checked one by one
 * (grouping, smoothing, the free-form geometry assimp skips): they pass
 * unread. Any other word is not OBJ, but exporters write such lines and
 * assimp skips them (it runs in a child process, rs_isolate): they are
 * skipped with one warning per file, not refused. */
static const char *const other_keywords[] = {
    "o",        "g",          "s",         "mg",    "vp",     "cstype", "deg",   "bmat",
    "step",     "curv",       "curv2",     "surf",  "parm",   "trim",   "hole",  "scrv",
    "sp",       "end",        "con",       "lod",   "usemap", "maplib", "bevel", "c_interp",
    "d_interp", "shadow_obj", "trace_obj", "ctech", "stech",  "call",   "csh",
};

/* The first byte of [P, END) that no text holds (a C0 control but tab, the
 * line ends, form feed and vertical tab; DEL), or NULL. */
static const char *control_byte(const char *p, const char *end)
{
    for (; p < end; p++) {
        unsigned char c = (unsigned char)*p;
        if ((c < 0x20 && c != '\t' && c != '\n' && c != '\r' && c != '\f' && c != '\v') || c == 0x7f)
            return p;
    }
    return NULL;
}

/* One statement; counts the vertex data it adds. */
static int check_statement(const obj_line *l, obj_counts *c)
{
    if (l->n == 0)
        return RS_OK;
    if (token_is(l, 0, "v")) {
        c->v++;
        return check_numbers(l, 3, 7, "3 to 7 numbers (x y z [w], or x y z r g b)");
    }
    if (token_is(l, 0, "vt")) {
        c->vt++;
        return check_numbers(l, 1, 3, "1 to 3 numbers (u [v [w]])");
    }
    if (token_is(l, 0, "vn")) {
        c->vn++;
        return check_numbers(l, 3, 3, "3 numbers (x y z)");
    }
    if (token_is(l, 0, "f")) {
        c->f++;
        return check_element(l, 3, "face", c);
    }
    if (token_is(l, 0, "l"))
        return check_element(l, 2, "line", c);
    if (token_is(l, 0, "p"))
        return check_element(l, 1, "point", c);
    if (token_is(l, 0, "usemtl") || token_is(l, 0, "mtllib")) {
        if (l->n < 2)
            return fail(l, "no name");
        return RS_OK;
    }
    for (size_t i = 0; i < RS_COUNT(other_keywords); i++)
        if (token_is(l, 0, other_keywords[i]))
            return RS_OK;
    if (c->unknown++ == 0) {
        int n = l->len[0] < (int)sizeof c->unknown_word - 1 ? l->len[0] : (int)sizeof c->unknown_word - 1;
        memcpy(c->unknown_word, l->tok[0], (size_t)n);
        c->unknown_word[n] = '\0';
        c->unknown_line = l->line;
    }
    return RS_OK;
}

static int check_text(const char *name, const char *text, size_t len, obj_counts *c)
{
    obj_line l = {.name = name};
    const char *p = text, *end = text + len;
    const char *bad = control_byte(p, end);
    if (bad) {
        long line = 1;
        for (const char *q = text; q < bad; q++)
            line += *q == '\n';
        rs_error("%s:%ld: cannot load: control byte 0x%02x (an OBJ file is text)", name, line,
                 (unsigned char)*bad);
        return RS_ERR;
    }
    while (p < end) {
        const char *nl = memchr(p, '\n', (size_t)(end - p));
        const char *le = nl ? nl : end;
        l.line++;
        split(&l, p, le);
        if (check_statement(&l, c) != RS_OK)
            return RS_ERR;
        p = nl ? nl + 1 : end;
    }
    if (c->unknown)
        rs_warn("%s:%ld: %ld statement%s of no OBJ keyword skipped (the first: '%s')", name, c->unknown_line,
                c->unknown, c->unknown == 1 ? "" : "s", c->unknown_word);
    return RS_OK;
}

int rs_obj_check_text(const char *name, const char *text, size_t len)
{
    obj_counts c = {0};
    return check_text(name, text, len, &c);
}

int rs_obj_check_model(const char *name, const char *text, size_t len)
{
    obj_counts c = {0};
    if (check_text(name, text, len, &c) != RS_OK)
        return RS_ERR;
    if (c.f == 0) {
        rs_error("%s: no triangles (the file has no f statement)", name);
        return RS_ERR;
    }
    return RS_OK;
}
