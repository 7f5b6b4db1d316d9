/* ply_check.c — see ply_check.h. One pass over the header into a table of
 * elements, then one pass over the body against it. */
#include "ply_check.h"

#include "util.h"

#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define MAX_ELEMS 16
#define MAX_PROPS 256 /* in all elements together */
#define MAX_TOKENS 8
#define NAME_CAP 64

typedef enum ptype { T_NONE, T_I8, T_U8, T_I16, T_U16, T_I32, T_U32, T_F32, T_F64 } ptype;

static const struct {
    const char *name;
    ptype t;
} type_names[] = {
    {"char", T_I8},   {"uchar", T_U8},   {"short", T_I16},   {"ushort", T_U16},
    {"int", T_I32},   {"uint", T_U32},   {"float", T_F32},   {"double", T_F64},
    {"int8", T_I8},   {"uint8", T_U8},   {"int16", T_I16},   {"uint16", T_U16},
    {"int32", T_I32}, {"uint32", T_U32}, {"float32", T_F32}, {"float64", T_F64},
};

static ptype type_of(const char *s)
{
    for (size_t i = 0; i < RS_COUNT(type_names); i++)
        if (strcmp(type_names[i].name, s) == 0)
            return type_names[i].t;
    return T_NONE;
}

static int type_size(ptype t)
{
    static const int size[] = {[T_NONE] = 0, [T_I8] = 1,  [T_U8] = 1,  [T_I16] = 2, [T_U16] = 2,
                               [T_I32] = 4,  [T_U32] = 4, [T_F32] = 4, [T_F64] = 8};
    return size[t];
}

static int type_is_int(ptype t)
{
    return t != T_NONE && t != T_F32 && t != T_F64;
}

static int type_signed(ptype t)
{
    return t == T_I8 || t == T_I16 || t == T_I32;
}

typedef struct prop {
    char name[NAME_CAP];
    ptype t;       /* the value type (a list's items) */
    ptype count_t; /* a list's count type; T_NONE: a scalar */
    int index;     /* the vertex indices of a face */
} prop;

typedef struct elem {
    char name[NAME_CAP];
    uint64_t count;
    int n_props;
    prop *props; /* into ply.props */
} elem;

typedef enum format { F_NONE, F_ASCII, F_LE, F_BE } format;

typedef struct ply {
    const char *name;
    const unsigned char *d;
    size_t len;
    format fmt;
    elem el[MAX_ELEMS];
    int n_el;
    prop props[MAX_PROPS];
    int n_all_props;
    uint64_t n_verts; /* instances of the element "vertex" */
    size_t pos;       /* reading position */
    int line;         /* line number of the line at pos */
} ply;

static int fail(const ply *p, int line, const char *fmt, ...) RS_PRINTF(3, 4);
static int fail(const ply *p, int line, const char *fmt, ...)
{
    char msg[400];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    if (line > 0)
        rs_error("%s:%d: cannot load: %s", p->name, line, msg);
    else
        rs_error("%s: cannot load: %s", p->name, msg);
    return RS_ERR;
}

/* The line at P->pos (without its CR LF) in [*S, *E); moves past it.
 * 0 at the end of the data. */
static int next_line(ply *p, size_t *s, size_t *e)
{
    if (p->pos >= p->len)
        return 0;
    *s = p->pos;
    const unsigned char *nl = memchr(p->d + p->pos, '\n', p->len - p->pos);
    size_t end = nl ? (size_t)(nl - p->d) : p->len;
    p->pos = nl ? end + 1 : end;
    if (end > *s && p->d[end - 1] == '\r')
        end--;
    *e = end;
    p->line++;
    return 1;
}

/* A line as shown in a message: at most 60 bytes, anything unprintable
 * as '?'. */
static void shown(const ply *p, size_t s, size_t e, char out[64])
{
    size_t n = e - s < 60 ? e - s : 60, k = 0;
    for (size_t i = 0; i < n; i++) {
        unsigned char c = p->d[s + i];
        out[k++] = c >= 0x20 && c < 0x7f ? (char)c : '?';
    }
    if (e - s > 60) {
        memcpy(out + k, "...", 3);
        k += 3;
    }
    out[k] = '\0';
}

/* Splits [S, E) at blanks into at most MAX_TOKENS tokens of TOK; returns
 * the count, MAX_TOKENS + 1 when there are more; a token longer than
 * NAME_CAP - 1 bytes is cut (its element or property name then fails the
 * comparisons it meets). */
static int tokens(const ply *p, size_t s, size_t e, char tok[MAX_TOKENS][NAME_CAP])
{
    int n = 0;
    size_t i = s;
    for (;;) {
        while (i < e && (p->d[i] == ' ' || p->d[i] == '\t'))
            i++;
        if (i == e)
            return n;
        if (n == MAX_TOKENS)
            return n + 1;
        size_t k = 0;
        while (i < e && p->d[i] != ' ' && p->d[i] != '\t') {
            if (k < NAME_CAP - 1)
                tok[n][k++] = (char)p->d[i];
            i++;
        }
        tok[n++][k] = '\0';
    }
}

/* ---- header ------------------------------------------------------------ */

static int header_line(ply *p, int n, char tok[MAX_TOKENS][NAME_CAP], const char *text)
{
    const char *k = tok[0];
    if (!strcmp(k, "comment") || !strcmp(k, "obj_info"))
        return RS_OK;
    if (!strcmp(k, "format")) {
        format f = F_NONE;
        if (n == 3 && !strcmp(tok[2], "1.0"))
            f = !strcmp(tok[1], "ascii")                  ? F_ASCII
                : !strcmp(tok[1], "binary_little_endian") ? F_LE
                : !strcmp(tok[1], "binary_big_endian")    ? F_BE
                                                          : F_NONE;
        if (f == F_NONE)
            return fail(p, p->line,
                        "PLY header: '%s': want format ascii, binary_little_endian or "
                        "binary_big_endian, version 1.0",
                        text);
        if (p->fmt != F_NONE || p->n_el > 0)
            return fail(p, p->line, "PLY header: '%s': a second format line, or one after an element", text);
        p->fmt = f;
        return RS_OK;
    }
    if (!strcmp(k, "element")) {
        if (p->fmt == F_NONE)
            return fail(p, p->line, "PLY header: '%s': element before the format line", text);
        if (n != 3)
            return fail(p, p->line, "PLY header: '%s': want element NAME COUNT", text);
        if (p->n_el == MAX_ELEMS)
            return fail(p, p->line, "PLY header: '%s': more than %d elements", text, MAX_ELEMS);
        const char *c = tok[2];
        uint64_t count = 0;
        int ok = c[0] != '\0';
        for (; *c && ok; c++) {
            ok = *c >= '0' && *c <= '9';
            count = count * 10 + (uint64_t)(*c - '0');
            ok &= count <= UINT32_MAX;
        }
        if (!ok)
            return fail(p, p->line, "PLY header: '%s': count '%s' is not an integer 0..4294967295", text,
                        tok[2]);
        for (int i = 0; i < p->n_el; i++)
            if (!strcmp(p->el[i].name, tok[1]))
                return fail(p, p->line, "PLY header: '%s': a second element '%s'", text, tok[1]);
        elem *e = &p->el[p->n_el++];
        snprintf(e->name, sizeof e->name, "%s", tok[1]);
        e->count = count;
        e->n_props = 0;
        e->props = p->props + p->n_all_props;
        return RS_OK;
    }
    if (!strcmp(k, "property")) {
        if (p->n_el == 0)
            return fail(p, p->line, "PLY header: '%s': property before any element", text);
        elem *e = &p->el[p->n_el - 1];
        if (p->n_all_props == MAX_PROPS)
            return fail(p, p->line, "PLY header: '%s': more than %d properties", text, MAX_PROPS);
        prop q = {.t = T_NONE, .count_t = T_NONE};
        const char *name;
        if (n >= 2 && !strcmp(tok[1], "list")) {
            if (n != 5)
                return fail(p, p->line, "PLY header: '%s': want property list COUNT_TYPE TYPE NAME", text);
            q.count_t = type_of(tok[2]);
            q.t = type_of(tok[3]);
            if (!type_is_int(q.count_t))
                return fail(p, p->line, "PLY header: '%s': list count type '%s' is not an integer type", text,
                            tok[2]);
            if (q.t == T_NONE)
                return fail(p, p->line, "PLY header: '%s': unknown type '%s'", text, tok[3]);
            name = tok[4];
        } else {
            if (n != 3)
                return fail(p, p->line, "PLY header: '%s': want property TYPE NAME", text);
            q.t = type_of(tok[1]);
            if (q.t == T_NONE)
                return fail(p, p->line, "PLY header: '%s': unknown type '%s'", text, tok[1]);
            name = tok[2];
        }
        for (int i = 0; i < e->n_props; i++)
            if (!strcmp(e->props[i].name, name))
                return fail(p, p->line, "PLY header: '%s': a second property '%s' in element '%s'", text,
                            name, e->name);
        snprintf(q.name, sizeof q.name, "%s", name);
        q.index = q.count_t != T_NONE && !strcmp(e->name, "face") &&
                  (!strcmp(name, "vertex_indices") || !strcmp(name, "vertex_index"));
        if (q.index && !type_is_int(q.t))
            return fail(p, p->line, "PLY header: '%s': vertex indices of type '%s', want an integer type",
                        text, tok[3]);
        e->props[e->n_props++] = q;
        p->n_all_props++;
        return RS_OK;
    }
    return fail(p, p->line,
                "PLY header: '%s': unknown line (want format, comment, obj_info, element, "
                "property or end_header)",
                text);
}

static int read_header(ply *p)
{
    size_t s, e;
    int ended = 0;
    while (!ended && next_line(p, &s, &e)) {
        if (p->pos == p->len && (p->len == 0 || p->d[p->len - 1] != '\n') && p->line > 1 &&
            !(e - s == 10 && memcmp(p->d + s, "end_header", 10) == 0))
            return fail(p, 0, "PLY header: no end_header line (the file ends inside line %d of the header)",
                        p->line);
        for (size_t i = s; i < e; i++) {
            unsigned char c = p->d[i];
            if ((c < 0x20 && c != '\t') || c >= 0x7f)
                return fail(p, p->line, "PLY header: control or non-ASCII byte 0x%02x", c);
        }
        char text[64], tok[MAX_TOKENS][NAME_CAP];
        shown(p, s, e, text);
        int n = tokens(p, s, e, tok);
        if (p->line == 1) {
            if (n != 1 || strcmp(tok[0], "ply") != 0)
                return fail(p, 1, "PLY header: first line '%s', want 'ply'", text);
            continue;
        }
        if (n == 0)
            return fail(p, p->line, "PLY header: empty line");
        if (!strcmp(tok[0], "end_header")) {
            if (n != 1)
                return fail(p, p->line, "PLY header: '%s': want end_header alone", text);
            ended = 1;
        } else if (header_line(p, n, tok, text) != RS_OK) {
            return RS_ERR;
        }
    }
    if (!ended)
        return fail(p, 0, "PLY header: no end_header line");
    if (p->fmt == F_NONE)
        return fail(p, 0, "PLY header: no format line");
    for (int i = 0; i < p->n_el; i++) {
        if (p->el[i].count > 0 && p->el[i].n_props == 0)
            return fail(p, 0, "PLY header: element '%s' has %llu instances and no property", p->el[i].name,
                        (unsigned long long)p->el[i].count);
        if (!strcmp(p->el[i].name, "vertex"))
            p->n_verts = p->el[i].count;
    }
    return RS_OK;
}

/* ---- binary body ------------------------------------------------------------ */

static uint64_t read_uint(const unsigned char *b, int size, int big)
{
    uint64_t v = 0;
    for (int i = 0; i < size; i++)
        v |= (uint64_t)b[big ? size - 1 - i : i] << (8 * i);
    return v;
}

/* An integer of type T from its raw bytes (sign-extended). */
static int64_t int_value(uint64_t raw, ptype t)
{
    int bits = 8 * type_size(t);
    if (type_signed(t) && bits < 64 && (raw >> (bits - 1)) & 1)
        return (int64_t)(raw | ~((UINT64_C(1) << bits) - 1));
    return (int64_t)raw;
}

static int bad_index(const ply *p, int line, const elem *e, uint64_t k, int64_t v)
{
    return fail(p, line, "%sPLY: %s %llu: vertex index %lld, want 0..%lld",
                p->fmt == F_ASCII ? "" : "binary ", e->name, (unsigned long long)k, (long long)v,
                (long long)p->n_verts - 1);
}

static int binary_body(ply *p)
{
    int big = p->fmt == F_BE;
    for (int i = 0; i < p->n_el; i++) {
        const elem *e = &p->el[i];
        if (e->count == 0)
            continue;
        /* the fewest bytes an instance takes (one or more: an element with
         * instances has a property): no loop runs past the file */
        size_t least = 0;
        for (int j = 0; j < e->n_props; j++)
            least += (size_t)type_size(e->props[j].count_t != T_NONE ? e->props[j].count_t : e->props[j].t);
        if (e->count > (p->len - p->pos) / least)
            return fail(p, 0,
                        "binary PLY: truncated: %llu instances of element '%s' need at least %llu bytes, "
                        "%zu are left",
                        (unsigned long long)e->count, e->name, (unsigned long long)(e->count * least),
                        p->len - p->pos);
        for (uint64_t k = 0; k < e->count; k++) {
            for (int j = 0; j < e->n_props; j++) {
                const prop *q = &e->props[j];
                size_t vs = (size_t)type_size(q->t);
                if (q->count_t == T_NONE) {
                    if (p->len - p->pos < vs)
                        goto cut;
                    p->pos += vs;
                    continue;
                }
                size_t cs = (size_t)type_size(q->count_t);
                if (p->len - p->pos < cs)
                    goto cut;
                int64_t n = int_value(read_uint(p->d + p->pos, (int)cs, big), q->count_t);
                p->pos += cs;
                if (n < 0)
                    return fail(p, 0, "binary PLY: %s %llu: list '%s' has %lld items", e->name,
                                (unsigned long long)k, q->name, (long long)n);
                if ((uint64_t)n > (p->len - p->pos) / vs)
                    goto cut;
                for (int64_t m = 0; q->index && m < n; m++) {
                    int64_t v = int_value(read_uint(p->d + p->pos + (size_t)m * vs, (int)vs, big), q->t);
                    if (v < 0 || (uint64_t)v >= p->n_verts)
                        return bad_index(p, 0, e, k, v);
                }
                p->pos += (size_t)n * vs;
            }
            continue;
        cut:
            return fail(p, 0,
                        "binary PLY: truncated: %s %llu of %llu ends past the end of the file (%zu bytes)",
                        e->name, (unsigned long long)k, (unsigned long long)e->count, p->len);
        }
    }
    return RS_OK;
}

/* ---- ASCII body -------------------------------------------------------------- */

/* The next blank-separated token of [*I, E) into BUF (cut at CAP - 1);
 * 0 when there is none. */
static int next_token(const ply *p, size_t *i, size_t e, char *buf, size_t cap)
{
    while (*i < e && (p->d[*i] == ' ' || p->d[*i] == '\t'))
        (*i)++;
    if (*i == e)
        return 0;
    size_t k = 0;
    while (*i < e && p->d[*i] != ' ' && p->d[*i] != '\t') {
        if (k < cap - 1)
            buf[k] = (char)p->d[*i];
        k++;
        (*i)++;
    }
    buf[k < cap - 1 ? k : cap - 1] = '\0';
    return k < cap - 1 ? 1 : -1; /* -1: too long to be a number */
}

static int parse_int(const char *s, ptype t, int64_t *out)
{
    static const int64_t lo[] = {
        [T_I8] = -128, [T_U8] = 0, [T_I16] = -32768, [T_U16] = 0, [T_I32] = INT32_MIN, [T_U32] = 0};
    static const int64_t hi[] = {[T_I8] = 127,    [T_U8] = 255,        [T_I16] = 32767,
                                 [T_U16] = 65535, [T_I32] = INT32_MAX, [T_U32] = UINT32_MAX};
    const char *c = s;
    int neg = *c == '-';
    if (*c == '-' || *c == '+')
        c++;
    if (!*c)
        return 0;
    int64_t v = 0;
    for (; *c; c++) {
        if (*c < '0' || *c > '9' || v > INT64_C(1) << 40)
            return 0;
        v = v * 10 + (*c - '0');
    }
    v = neg ? -v : v;
    if (v < lo[t] || v > hi[t])
        return 0;
    *out = v;
    return 1;
}

/* A finite decimal number: [+-]digits[.digits][(e|E)[+-]digits], at least
 * one digit before the exponent (no hex, inf or nan, which assimp's reader
 * does not take either). */
static int parse_float(const char *s)
{
    const char *c = s;
    int digits = 0;
    if (*c == '-' || *c == '+')
        c++;
    for (; *c >= '0' && *c <= '9'; c++)
        digits++;
    if (*c == '.')
        for (c++; *c >= '0' && *c <= '9'; c++)
            digits++;
    if (!digits)
        return 0;
    if (*c == 'e' || *c == 'E') {
        c++;
        if (*c == '-' || *c == '+')
            c++;
        if (*c < '0' || *c > '9')
            return 0;
        while (*c >= '0' && *c <= '9')
            c++;
    }
    return *c == '\0' && isfinite(strtod(s, NULL));
}

static int ascii_instance(ply *p, const elem *e, uint64_t k, size_t s, size_t end)
{
    char text[64], tok[NAME_CAP];
    size_t i = s;
    for (int j = 0; j < e->n_props; j++) {
        const prop *q = &e->props[j];
        int64_t n = 1, v = 0;
        if (q->count_t != T_NONE) {
            int r = next_token(p, &i, end, tok, sizeof tok);
            shown(p, s, end, text);
            if (r == 0)
                return fail(p, p->line, "PLY: '%s': %s %llu: too few values (no count of list '%s')", text,
                            e->name, (unsigned long long)k, q->name);
            if (r < 0 || !parse_int(tok, q->count_t, &n) || n < 0)
                return fail(p, p->line, "PLY: '%s': %s %llu: list '%s' count '%s' is not an integer >= 0",
                            text, e->name, (unsigned long long)k, q->name, tok);
        }
        for (int64_t m = 0; m < n; m++) {
            int r = next_token(p, &i, end, tok, sizeof tok);
            if (r == 0) {
                shown(p, s, end, text);
                return fail(p, p->line, "PLY: '%s': %s %llu: too few values (property '%s')", text, e->name,
                            (unsigned long long)k, q->name);
            }
            int ok = r > 0 && (type_is_int(q->t) ? parse_int(tok, q->t, &v) : parse_float(tok));
            if (!ok) {
                shown(p, s, end, text);
                return fail(p, p->line, "PLY: '%s': %s %llu: property '%s': '%s' is not %s", text, e->name,
                            (unsigned long long)k, q->name, tok,
                            type_is_int(q->t) ? "an integer of its type" : "a finite number");
            }
            if (q->index && (v < 0 || (uint64_t)v >= p->n_verts))
                return bad_index(p, p->line, e, k, v);
        }
    }
    if (next_token(p, &i, end, tok, sizeof tok) != 0) {
        shown(p, s, end, text);
        return fail(p, p->line, "PLY: '%s': %s %llu: more values than its %d properties", text, e->name,
                    (unsigned long long)k, e->n_props);
    }
    return RS_OK;
}

static int ascii_body(ply *p)
{
    for (int i = 0; i < p->n_el; i++) {
        const elem *e = &p->el[i];
        for (uint64_t k = 0; k < e->count; k++) {
            size_t s, end;
            if (!next_line(p, &s, &end))
                return fail(p, 0, "PLY: truncated: the file ends before %s %llu of %llu", e->name,
                            (unsigned long long)k, (unsigned long long)e->count);
            if (ascii_instance(p, e, k, s, end) != RS_OK)
                return RS_ERR;
        }
    }
    return RS_OK;
}

int rs_ply_check_data(const char *name, const unsigned char *data, size_t len)
{
    ply *p = rs_calloc(1, sizeof *p);
    p->name = name;
    p->d = data;
    p->len = len;
    int rc = read_header(p);
    if (rc == RS_OK)
        rc = p->fmt == F_ASCII ? ascii_body(p) : binary_body(p);
    free(p);
    return rc;
}
