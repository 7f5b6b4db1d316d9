/* ini_file.c — line-numbered INI reading over inih (see ini_file.h). */
#include "ini_file.h"

#include <ini.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "util.h"

typedef struct ini_run {
    const char *path;
    const char *text;
    size_t len, pos;
    int line;          /* line the reader returned last (1-based) */
    int too_long;      /* first line longer than inih's buffer, or 0 */
    int max;           /* longest line that fits */
    int err_line;      /* line of the handler's first error, or 0 */
    char err[1024];
    rs_ini_handler handler;
    void *user;
} ini_run;

static int report(ini_run *r, int rc)
{
    if (rc != RS_OK && !r->err_line) {
        r->err_line = r->line;
        if (!r->err[0])
            snprintf(r->err, sizeof r->err, "%s:%d: rejected", r->path, r->line);
    }
    return 1;
}

/* A `[name]` line: tell the handler (inih only reports sections through
 * their keys, so an empty or repeated section would go unseen). */
static void section_line(ini_run *r, const char *s, size_t n)
{
    while (n > 0 && (s[n - 1] == ' ' || s[n - 1] == '\t' || s[n - 1] == '\r'))
        n--;
    const char *close = memchr(s, ']', n);
    if (!close || r->err_line)
        return;
    char name[256];
    if ((size_t)(close - s) > sizeof name)
        return;
    size_t k = (size_t)(close - s - 1);
    memcpy(name, s + 1, k);
    name[k] = '\0';
    char *t = name;
    while (*t == ' ' || *t == '\t')
        t++;
    size_t e = strlen(t);
    while (e > 0 && (t[e - 1] == ' ' || t[e - 1] == '\t'))
        t[--e] = '\0';
    report(r, r->handler(r->user, t, NULL, NULL, r->line, r->err, sizeof r->err));
}

static char *reader(char *str, int num, void *stream)
{
    ini_run *r = stream;
    if (r->pos >= r->len)
        return NULL;
    size_t start = r->pos, end = start;
    while (end < r->len && r->text[end] != '\n')
        end++;
    r->pos = end < r->len ? end + 1 : end;
    r->line++;
    r->max = num - 2;
    while (start < end && (r->text[start] == ' ' || r->text[start] == '\t'))
        start++;
    size_t n = end - start;
    if (n + 2 > (size_t)num) {
        if (!r->too_long)
            r->too_long = r->line;
        n = (size_t)num - 2;
    }
    if (n > 0 && r->text[start] == '[')
        section_line(r, r->text + start, n);
    memcpy(str, r->text + start, n);
    str[n] = '\n';
    str[n + 1] = '\0';
    return str;
}

static int on_key(void *user, const char *section, const char *name, const char *value)
{
    ini_run *r = user;
    if (r->err_line || r->too_long == r->line)
        return 1;
    return report(r, r->handler(r->user, section ? section : "", name, value ? value : "", r->line, r->err,
                                sizeof r->err));
}

/* Line LINE of TEXT for a message, at most CAP-1 printable characters. */
static void quote_line(const char *text, int line, char *buf, size_t cap)
{
    const char *p = text;
    for (int i = 1; i < line && p; i++) {
        p = strchr(p, '\n');
        if (p)
            p++;
    }
    size_t n = 0;
    for (; p && p[n] && p[n] != '\n' && p[n] != '\r' && n + 1 < cap; n++)
        buf[n] = (p[n] >= 0x20 && p[n] < 0x7f) ? p[n] : '?';
    buf[n] = '\0';
}

int rs_ini_load(const char *path, rs_ini_handler handler, void *user)
{
    size_t len = 0;
    char *text = rs_read_file(path, &len);
    if (!text)
        return RS_ERR;
    ini_run r = {.path = path, .text = text, .len = len, .handler = handler, .user = user};
    int syntax = ini_parse_stream(reader, &r, on_key, &r);
    int first = 0; /* 1 syntax, 2 too long, 3 handler: the earliest line wins */
    int at = 0;
    if (syntax > 0)
        first = 1, at = syntax;
    if (r.too_long && (!at || r.too_long <= at))
        first = 2, at = r.too_long;
    if (r.err_line && (!at || r.err_line < at))
        first = 3, at = r.err_line;
    int rc = RS_OK;
    if (first == 1) {
        char shown[80];
        quote_line(text, at, shown, sizeof shown);
        rs_error("%s:%d: '%s': cannot parse line (want [section] or key = value)", path, at, shown);
        rc = RS_ERR;
    } else if (first == 2) {
        rs_error("%s:%d: line longer than %d characters", path, at, r.max);
        rc = RS_ERR;
    } else if (first == 3) {
        rs_error("%s", r.err);
        rc = RS_ERR;
    } else if (syntax != 0) {
        rs_error("%s: cannot parse (inih error %d)", path, syntax);
        rc = RS_ERR;
    }
    free(text);
    return rc;
}
