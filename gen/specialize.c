/* specialize.c — template expansion (see specialize.h). */
#include "specialize.h"

#include <ctype.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "util.h"

typedef struct spec_state {
    const gen_spec_desc *d;
    rs_buf out;
    gen_line_origin *lines;
    int n_lines, cap_lines;
    char **files;
    int n_files;
    char *used; /* one flag per subst */
    gen_subst *resolved; /* placeholders answered by d->resolve, owned */
    int n_resolved;
} spec_state;

static const char *display_dir(const gen_spec_desc *d)
{
    return d->display ? d->display : "templates";
}

static void push_origin(spec_state *s, int file, int line)
{
    if (s->n_lines == s->cap_lines) {
        s->cap_lines = s->cap_lines ? 2 * s->cap_lines : 256;
        s->lines = rs_realloc(s->lines, (size_t)s->cap_lines * sizeof *s->lines);
    }
    s->lines[s->n_lines].file = file;
    s->lines[s->n_lines].line = line;
    s->n_lines++;
}

/* Appends TEXT (which ends with '\n') and records ORIGIN for each line. */
static void emit(spec_state *s, const char *text, size_t n, int file, int line)
{
    rs_buf_append(&s->out, text, n);
    for (size_t i = 0; i < n; i++)
        if (text[i] == '\n')
            push_origin(s, file, line);
}

/* Loads template NAME (malloc'd copy), or NULL. */
static char *load_source(const gen_spec_desc *d, const char *name)
{
    if (d->sources) {
        for (int i = 0; i < d->n_sources; i++)
            if (!strcmp(d->sources[i].name, name))
                return rs_strdup(d->sources[i].text);
        return NULL;
    }
    if (!d->template_dir)
        return NULL;
    char *path = rs_path_join(d->template_dir, name);
    char *text = rs_read_file_quiet(path, NULL);
    free(path);
    return text;
}

static int is_ident(int c)
{
    return isalnum(c) || c == '_';
}

/* Parses `#include "NAME"`; returns 1 and NAME in buf when the line is one. */
static int parse_include(const char *line, size_t n, char *buf, size_t cap)
{
    size_t i = 0;
    while (i < n && (line[i] == ' ' || line[i] == '\t'))
        i++;
    if (n - i < 8 || strncmp(line + i, "#include", 8) != 0)
        return 0;
    i += 8;
    while (i < n && (line[i] == ' ' || line[i] == '\t'))
        i++;
    if (i >= n || line[i] != '"')
        return 0;
    size_t b = ++i;
    while (i < n && line[i] != '"')
        i++;
    if (i >= n || i - b + 1 > cap || i == b)
        return 0;
    memcpy(buf, line + b, i - b);
    buf[i - b] = 0;
    return 1;
}

static int is_version_line(const char *line, size_t n)
{
    size_t i = 0;
    while (i < n && (line[i] == ' ' || line[i] == '\t'))
        i++;
    return n - i >= 8 && !strncmp(line + i, "#version", 8);
}

static int process_file(spec_state *s, const char *name, char *text, int depth);

/* The resolver's text for the placeholder NAME (LEN bytes), asked once and
 * kept; NULL when there is no resolver or it does not know NAME. */
static const char *resolve(spec_state *s, const char *name, size_t len)
{
    for (int k = 0; k < s->n_resolved; k++)
        if (strlen(s->resolved[k].name) == len && !memcmp(s->resolved[k].name, name, len))
            return s->resolved[k].value;
    if (!s->d->resolve || len > 64)
        return NULL;
    char key[65];
    memcpy(key, name, len);
    key[len] = '\0';
    char *value = s->d->resolve(key, s->d->resolve_user);
    if (!value)
        return NULL;
    s->resolved = rs_realloc(s->resolved, (size_t)(s->n_resolved + 1) * sizeof *s->resolved);
    s->resolved[s->n_resolved].name = rs_strdup(key);
    s->resolved[s->n_resolved].value = value;
    return s->resolved[s->n_resolved++].value;
}

/* Index of the placeholder NAME (LEN bytes) in LIST, or -1. */
static int find_subst(const gen_subst *list, int n, const char *name, size_t len)
{
    for (int k = 0; k < n; k++)
        if (strlen(list[k].name) == len && !memcmp(list[k].name, name, len))
            return k;
    return -1;
}

/* Substitutes placeholders of one line (without its '\n') into DST. */
static int subst_line(spec_state *s, const char *line, size_t n, int file, int lineno, rs_buf *dst)
{
    const gen_spec_desc *d = s->d;
    size_t i = 0;
    while (i < n) {
        const char *at = memchr(line + i, '@', n - i);
        if (!at) {
            rs_buf_append(dst, line + i, n - i);
            break;
        }
        size_t a = (size_t)(at - line);
        rs_buf_append(dst, line + i, a - i);
        size_t e = a + 1;
        while (e < n && is_ident((unsigned char)line[e]))
            e++;
        size_t len = e - a - 1;
        const gen_subst *sub = NULL;
        if (e < n && line[e] == '@' && len > 0) {
            int k = find_subst(d->subst, d->n_subst, line + a + 1, len);
            if (k >= 0) {
                s->used[k] = 1;
                sub = &d->subst[k];
            } else if ((k = find_subst(d->shared, d->n_shared, line + a + 1, len)) >= 0) {
                sub = &d->shared[k];
            }
        }
        const char *value = sub ? sub->value : NULL;
        if (!sub && e < n && line[e] == '@' && len > 0)
            value = resolve(s, line + a + 1, len);
        if (!sub && !value) {
            int shown = (int)(len > 64 ? 64 : len);
            rs_error("%s:%d: unknown placeholder @%.*s%s", s->files[file], lineno, shown, line + a + 1,
                     (e < n && line[e] == '@') ? "@" : "");
            return RS_ERR;
        }
        rs_buf_puts(dst, value ? value : "");
        i = e + 1;
    }
    return RS_OK;
}

/* Processes NAME whose contents TEXT it takes ownership of. */
static int process_file(spec_state *s, const char *name, char *text, int depth)
{
    const gen_spec_desc *d = s->d;
    int file = s->n_files;
    s->files = rs_realloc(s->files, (size_t)(s->n_files + 1) * sizeof *s->files);
    s->files[s->n_files++] = rs_sprintf("%s/%s", display_dir(d), name);
    int rc = RS_OK;
    int lineno = 0;
    rs_buf tmp = {0};
    const char *p = text;
    while (*p && rc == RS_OK) {
        const char *nl = strchr(p, '\n');
        size_t n = nl ? (size_t)(nl - p) : strlen(p);
        lineno++;
        size_t content = n;
        if (content > 0 && p[content - 1] == '\r')
            content--;
        char inc[256];
        if (parse_include(p, content, inc, sizeof inc)) {
            if (depth >= 2) {
                rs_error("%s:%d: #include \"%s\" nested too deep", s->files[file], lineno, inc);
                rc = RS_ERR;
            } else {
                char *itext = load_source(d, inc);
                if (!itext) {
                    rs_error("%s:%d: cannot include \"%s\"", s->files[file], lineno, inc);
                    rc = RS_ERR;
                } else {
                    rc = process_file(s, inc, itext, depth + 1);
                }
            }
        } else if (is_version_line(p, content)) {
            char v[64];
            snprintf(v, sizeof v, "#version %d core\n", d->glsl_version ? d->glsl_version : 450);
            emit(s, v, strlen(v), file, lineno);
        } else {
            tmp.len = 0;
            rc = subst_line(s, p, content, file, lineno, &tmp);
            rs_buf_append(&tmp, "\n", 1);
            if (rc == RS_OK)
                emit(s, tmp.data, tmp.len, file, lineno);
        }
        p = nl ? nl + 1 : p + n;
    }
    rs_buf_free(&tmp);
    free(text);
    return rc;
}

int gen_specialize(const gen_spec_desc *d, gen_spec_out *out)
{
    memset(out, 0, sizeof *out);
    spec_state s = {.d = d};
    s.used = rs_calloc((size_t)d->n_subst + 1, 1);
    char *hdr = rs_sprintf("// generated by rsmc %s from %s/%s, variant %s; do not edit\n",
                           d->generator_version ? d->generator_version : RS_VERSION, display_dir(d),
                           d->template_name, d->variant_key ? d->variant_key : "");
    emit(&s, hdr, strlen(hdr), -1, 0);
    free(hdr);
    char *text = load_source(d, d->template_name);
    int rc;
    if (!text) {
        rs_error("%s/%s: cannot read template", display_dir(d), d->template_name);
        rc = RS_ERR;
    } else {
        rc = process_file(&s, d->template_name, text, 0);
    }
    for (int k = 0; rc == RS_OK && k < d->n_subst; k++)
        if (!s.used[k]) {
            rs_error("%s:1: placeholder @%s@ supplied but not used", s.files[0], d->subst[k].name);
            rc = RS_ERR;
        }
    free(s.used);
    for (int k = 0; k < s.n_resolved; k++) {
        free((char *)s.resolved[k].name);
        free((char *)s.resolved[k].value);
    }
    free(s.resolved);
    out->lines = s.lines;
    out->n_lines = s.n_lines;
    out->files = s.files;
    out->n_files = s.n_files;
    if (rc != RS_OK) {
        rs_buf_free(&s.out);
        gen_spec_out_free(out);
        return RS_ERR;
    }
    if (!s.out.data)
        rs_buf_append(&s.out, "", 0);
    out->text = s.out.data;
    out->len = s.out.len;
    if (d->glsl_version == 410) {
        gen_strip_bindings(out->text);
        out->len = strlen(out->text);
    }
    return RS_OK;
}

void gen_spec_out_free(gen_spec_out *o)
{
    free(o->text);
    free(o->lines);
    for (int i = 0; i < o->n_files; i++)
        free(o->files[i]);
    free(o->files);
    memset(o, 0, sizeof *o);
}

void gen_spec_origin(const gen_spec_out *o, int line, char *buf, size_t cap)
{
    const char *tmpl = o->n_files > 0 ? o->files[0] : "?";
    if (line >= 1 && line <= o->n_lines && o->lines[line - 1].file >= 0)
        snprintf(buf, cap, "%s:%d", o->files[o->lines[line - 1].file], o->lines[line - 1].line);
    else
        snprintf(buf, cap, "%s", tmpl);
}

/* ---- GLSL 4.10: drop binding/set layout items ------------------------- */

/* Removes items "binding = N" and "set = N" from the comma list in
 * [b, e) (the text between the parentheses), writing the rest to DST. */
static void filter_layout_items(const char *b, const char *e, rs_buf *dst)
{
    int first = 1;
    const char *p = b;
    while (p < e) {
        const char *c = p;
        while (c < e && *c != ',')
            c++;
        const char *ib = p, *ie = c;
        while (ib < ie && isspace((unsigned char)*ib))
            ib++;
        while (ie > ib && isspace((unsigned char)ie[-1]))
            ie--;
        size_t kn = 0;
        while (ib + kn < ie && is_ident((unsigned char)ib[kn]))
            kn++;
        int drop = (kn == 7 && !strncmp(ib, "binding", 7)) || (kn == 3 && !strncmp(ib, "set", 3));
        if (!drop && ie > ib) {
            /* ", " only where the input had a blank after its comma: the
             * result must never be longer than the input (it is written
             * back in place; "layout(a,b)" overflowed: tests/fuzz/crashes) */
            if (!first)
                rs_buf_puts(dst, ib > p ? ", " : ",");
            rs_buf_append(dst, ib, (size_t)(ie - ib));
            first = 0;
        }
        p = c < e ? c + 1 : e;
    }
}

void gen_strip_bindings(char *text)
{
    rs_buf out = {0};
    const char *p = text;
    for (;;) {
        const char *l = strstr(p, "layout");
        if (!l) {
            rs_buf_puts(&out, p);
            break;
        }
        int word_start = (l == text) || !is_ident((unsigned char)l[-1]);
        const char *q = l + 6;
        while (*q == ' ' || *q == '\t')
            q++;
        const char *close = *q == '(' ? strchr(q, ')') : NULL;
        if (!word_start || !close || memchr(q, '\n', (size_t)(close - q))) {
            rs_buf_append(&out, p, (size_t)(l - p) + 6);
            p = l + 6;
            continue;
        }
        rs_buf_append(&out, p, (size_t)(l - p));
        rs_buf items = {0};
        filter_layout_items(q + 1, close, &items);
        const char *after = close + 1;
        if (items.len > 0) {
            rs_buf_puts(&out, "layout(");
            rs_buf_append(&out, items.data, items.len);
            rs_buf_puts(&out, ")");
        } else {
            while (*after == ' ' || *after == '\t')
                after++;
        }
        rs_buf_free(&items);
        p = after;
    }
    /* the result is never longer than the input */
    memcpy(text, out.data, out.len + 1);
    rs_buf_free(&out);
}
