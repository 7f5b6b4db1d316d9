/* pass_table.c — reads and validates templates/passes.ini (pass_table.h).
 * Parse (one handler call per line, into the table), then validate (the
 * graph as a whole), then the generator acts on it. */
#include "pass_table.h"

#include <ctype.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "ini_file.h"
#include "util.h"

typedef struct parse_ctx {
    gen_pass_table *t;
    const char *dir;
    int cur; /* index of the pass being read, -1 before the first section */
} parse_ctx;

#define FAIL(...)                                                                                            \
    do {                                                                                                     \
        snprintf(err, cap, __VA_ARGS__);                                                                     \
        return RS_ERR;                                                                                       \
    } while (0)

static int is_name(const char *s, size_t max)
{
    size_t n = strlen(s);
    if (n == 0 || n >= max)
        return 0;
    for (size_t i = 0; i < n; i++) {
        char c = s[i];
        if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_'))
            return 0;
    }
    return !(s[0] >= '0' && s[0] <= '9');
}

/* Splits S (copied into BUF) at blanks into at most MAX words. */
static int split_words(const char *s, char *buf, size_t cap, char **w, int max)
{
    snprintf(buf, cap, "%s", s);
    return rs_split_words(buf, " \t", w, max);
}

static int parse_float_word(const char *s, float *out)
{
    double d;
    if (rs_parse_double(s, &d) != 0)
        return RS_ERR;
    *out = (float)d;
    return RS_OK;
}

static int is_file(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 && S_ISREG(st.st_mode);
}

static int variant_default_text(const char *key, char *buf, size_t cap)
{
    rs_variant v;
    rs_variant_defaults(&v);
    return rs_variant_value_text(&v, key, buf, cap);
}

/* ---- one key ---------------------------------------------------------------- */

/* Splits a trailing "if KEY = VALUE" off row V of KEY (input or output):
 * ROW gets the rest, C the condition (key "" without one). */
static int parse_cond(const char *key, const char *v, char *row, size_t rcap, gen_cond *c, const char *where,
                      char *err, size_t cap)
{
    memset(c, 0, sizeof *c);
    snprintf(row, rcap, "%s", v);
    char *at = NULL;
    for (char *q = strstr(row, "if"); q; q = strstr(q + 1, "if"))
        if ((q == row || q[-1] == ' ' || q[-1] == '\t') && (q[2] == ' ' || q[2] == '\t' || !q[2])) {
            at = q;
            break;
        }
    if (!at)
        return RS_OK;
    const char *want = "want 'if KEY = VALUE' (KEY a variant key)";
    char kbuf[256], vbuf[256], *w[3];
    snprintf(kbuf, sizeof kbuf, "%s", at + 2);
    char *eq = strchr(kbuf, '=');
    if (!eq)
        FAIL("%s: %s = %s: condition '%s': %s", where, key, v, at, want);
    *eq = '\0';
    snprintf(vbuf, sizeof vbuf, "%s", eq + 1);
    if (rs_split_words(kbuf, " \t", &w[0], 2) != 1 || rs_split_words(vbuf, " \t", &w[1], 2) != 1)
        FAIL("%s: %s = %s: condition '%s': %s", where, key, v, at, want);
    if (strlen(w[0]) >= sizeof c->key)
        FAIL("%s: %s = %s: condition key '%s': unknown variant key, %s", where, key, v, w[0], want);
    char why[512];
    if (rs_variant_canonical_value(w[0], w[1], c->value, sizeof c->value, why, sizeof why) != RS_OK)
        FAIL("%s: %s = %s: condition %s = %s: %s", where, key, v, w[0], w[1],
             strncmp(why, "variant: unknown key", 20) ? why : "unknown variant key");
    snprintf(c->key, sizeof c->key, "%s", w[0]);
    while (at > row && (at[-1] == ' ' || at[-1] == '\t'))
        at--;
    *at = '\0';
    return RS_OK;
}

/* Whether variant V meets condition C. */
static int cond_met(const gen_cond *c, const rs_variant *v)
{
    char txt[64] = "";
    return !c->key[0] ||
           (rs_variant_value_text(v, c->key, txt, sizeof txt) == RS_OK && !strcmp(txt, c->value));
}

static int parse_draw(gen_pass_info *p, const char *v, const char *where, char *err, size_t cap)
{
    if (!strcmp(v, "scene_light"))
        p->draw = RT_DRAW_SCENE_LIGHT;
    else if (!strcmp(v, "scene_camera"))
        p->draw = RT_DRAW_SCENE_CAMERA;
    else if (!strcmp(v, "fullscreen"))
        p->draw = RT_DRAW_FULLSCREEN;
    else
        FAIL("%s: draw = %s: unknown draw kind, want scene_light, scene_camera or fullscreen", where, v);
    return RS_OK;
}

static int scale_ok(float s)
{
    return s == 1.0f || s == 0.5f || s == 0.25f;
}

static int parse_size(gen_pass_info *p, const char *v, const char *where, char *err, size_t cap)
{
    char buf[256], *w[4];
    int n = split_words(v, buf, sizeof buf, w, 3);
    const char *want = "want screen or rsm, optionally '* SCALE' (1, 0.5, 0.25 or a variant key)";
    if (n != 1 && !(n == 3 && !strcmp(w[1], "*")))
        FAIL("%s: size = %s: unknown size rule, %s", where, v, want);
    if (!strcmp(w[0], "screen"))
        p->size = RT_SIZE_SCREEN;
    else if (!strcmp(w[0], "rsm"))
        p->size = RT_SIZE_RSM;
    else
        FAIL("%s: size = %s: unknown size '%s', %s", where, v, w[0], want);
    p->scale = 1.0f;
    p->scale_key[0] = '\0';
    if (n == 1)
        return RS_OK;
    if (parse_float_word(w[2], &p->scale) == RS_OK) {
        if (!scale_ok(p->scale))
            FAIL("%s: size = %s: scale %s, want 1, 0.5 or 0.25", where, v, w[2]);
        return RS_OK;
    }
    char dv[64];
    float f;
    if (strlen(w[2]) >= sizeof p->scale_key || variant_default_text(w[2], dv, sizeof dv) != RS_OK)
        FAIL("%s: size = %s: '%s' is neither a number nor a variant key, %s", where, v, w[2], want);
    if (parse_float_word(dv, &f) != RS_OK)
        FAIL("%s: size = %s: variant key %s is not a number (%s)", where, v, w[2], dv);
    snprintf(p->scale_key, sizeof p->scale_key, "%s", w[2]);
    return RS_OK;
}

static int parse_template(char *dst, size_t dcap, const parse_ctx *c, const char *key, const char *v,
                          const char *where, char *err, size_t cap)
{
    if (!v[0] || strchr(v, '/') || strlen(v) >= dcap)
        FAIL("%s: %s = %s: want a template file name in the same folder", where, key, v);
    char *path = rs_path_join(c->dir, v);
    int ok = is_file(path);
    free(path);
    if (!ok)
        FAIL("%s: %s = %s: no such template in %s", where, key, v, c->dir);
    snprintf(dst, dcap, "%s", v);
    return RS_OK;
}

static int parse_input(gen_pass_info *p, const char *v, int line, const char *where, char *err, size_t cap)
{
    char buf[256], *w[3], row[256];
    gen_cond cond;
    if (parse_cond("input", v, row, sizeof row, &cond, where, err, cap) != RS_OK)
        return RS_ERR;
    const char *want = "want SAMPLER PASS.ATTACHMENT [if KEY = VALUE]";
    if (split_words(row, buf, sizeof buf, w, 2) != 2)
        FAIL("%s: input = %s: %s", where, v, want);
    char *dot = strchr(w[1], '.');
    if (!dot)
        FAIL("%s: input = %s: '%s' names no attachment, %s", where, v, w[1], want);
    *dot = '\0';
    if (!is_name(w[0], sizeof p->inputs[0].sampler) || !is_name(w[1], sizeof p->inputs[0].pass) ||
        !is_name(dot + 1, sizeof p->inputs[0].attachment))
        FAIL("%s: input = %s: names must be identifiers, %s", where, v, want);
    if (p->n_inputs == RT_MAX_INPUTS)
        FAIL("%s: input = %s: more than %d inputs", where, v, RT_MAX_INPUTS);
    for (int i = 0; i < p->n_inputs; i++)
        if (!strcmp(p->inputs[i].sampler, w[0]))
            FAIL("%s: input = %s: duplicate sampler '%s' (line %d)", where, v, w[0], p->inputs[i].line);
    gen_input_info *in = &p->inputs[p->n_inputs++];
    snprintf(in->sampler, sizeof in->sampler, "%s", w[0]);
    snprintf(in->pass, sizeof in->pass, "%s", w[1]);
    snprintf(in->attachment, sizeof in->attachment, "%s", dot + 1);
    in->cond = cond;
    in->line = line;
    return RS_OK;
}

static int parse_output(gen_pass_info *p, const char *v, int line, const char *where, char *err, size_t cap)
{
    char buf[256], *w[8], row[256];
    gen_cond cond;
    if (parse_cond("output", v, row, sizeof row, &cond, where, err, cap) != RS_OK)
        return RS_ERR;
    int n = split_words(row, buf, sizeof buf, w, 6);
    const char *want = "want NAME FORMAT [CLEAR or 4 CLEAR values] [if KEY = VALUE]";
    if (n != 2 && n != 3 && n != 6)
        FAIL("%s: output = %s: %s", where, v, want);
    if (!is_name(w[0], sizeof p->outputs[0].name))
        FAIL("%s: output = %s: '%s' is not a name, %s", where, v, w[0], want);
    if (p->n_outputs == RT_MAX_ATTACHMENTS)
        FAIL("%s: output = %s: more than %d outputs", where, v, RT_MAX_ATTACHMENTS);
    for (int i = 0; i < p->n_outputs; i++)
        if (!strcmp(p->outputs[i].name, w[0]))
            FAIL("%s: output = %s: duplicate output '%s' (line %d)", where, v, w[0], p->outputs[i].line);
    gen_output_info o = {.line = line, .cond = cond};
    snprintf(o.name, sizeof o.name, "%s", w[0]);
    char dv[64];
    if (rt_format_from_name(w[1], &o.format) != RS_OK) {
        if (strlen(w[1]) >= sizeof o.format_key || variant_default_text(w[1], dv, sizeof dv) != RS_OK)
            FAIL("%s: output = %s: unknown format '%s', want %s or a variant key", where, v, w[1],
                 rt_format_names());
        if (rt_format_from_name(dv, &o.format) != RS_OK)
            FAIL("%s: output = %s: variant key %s is not a format (%s)", where, v, w[1], dv);
        snprintf(o.format_key, sizeof o.format_key, "%s", w[1]);
    }
    o.clear[0] = rt_format_is_depth(o.format) ? 1.0f : 0.0f;
    for (int c = 0; c + 2 < n; c++)
        if (parse_float_word(w[2 + c], &o.clear[c]) != RS_OK)
            FAIL("%s: output = %s: clear value '%s' is not a number", where, v, w[2 + c]);
    /* one value fills the format's channels (the rest stay 0, as the
     * manifest has always written a 1-channel clear) */
    for (int c = 1; n == 3 && c < rt_format_channels(o.format); c++)
        o.clear[c] = o.clear[0];
    for (int c = rt_format_channels(o.format); n == 3 && c < 4; c++)
        o.clear[c] = 0.0f;
    p->outputs[p->n_outputs++] = o;
    return RS_OK;
}

static int parse_panel(gen_pass_info *p, const char *v, const char *where, char *err, size_t cap)
{
    char buf[256], *w[2];
    if (split_words(v, buf, sizeof buf, w, 1) < 1)
        FAIL("%s: overview = %s: want ATTACHMENT LABEL", where, v);
    const char *label = v + strlen(w[0]);
    while (*label == ' ' || *label == '\t')
        label++;
    if (p->n_panels == GEN_MAX_PANELS)
        FAIL("%s: overview = %s: more than %d panels", where, v, GEN_MAX_PANELS);
    gen_panel_info *pn = &p->panels[p->n_panels];
    if (!is_name(w[0], sizeof pn->attachment) || !label[0] || strlen(label) >= sizeof pn->label)
        FAIL("%s: overview = %s: want ATTACHMENT LABEL (label at most %d characters)", where, v,
             (int)sizeof pn->label - 1);
    for (const char *c = label; *c; c++)
        if (!isalnum((unsigned char)*c) && !strchr(" -._", *c))
            FAIL("%s: overview = %s: label character '%c', want letters, digits, space, '-', '.' or '_'", where,
                 v, *c);
    snprintf(pn->attachment, sizeof pn->attachment, "%s", w[0]);
    for (size_t i = 0; label[i] && i + 1 < sizeof pn->label; i++) /* the sheet's font is upper case */
        pn->label[i] = (char)toupper((unsigned char)label[i]);
    p->n_panels++;
    return RS_OK;
}

static int on_section(parse_ctx *c, const char *name, int line, const char *where, char *err, size_t cap)
{
    gen_pass_table *t = c->t;
    if (!is_name(name, sizeof t->passes[0].name))
        FAIL("%s: [%s]: a pass name is an identifier of at most %d characters", where, name,
             (int)sizeof t->passes[0].name - 1);
    for (int i = 0; i < t->n_passes; i++)
        if (!strcmp(t->passes[i].name, name))
            FAIL("%s: [%s]: duplicate pass name (first at line %d)", where, name, t->passes[i].line);
    if (t->n_passes == RT_MAX_PASSES)
        FAIL("%s: [%s]: more than %d passes", where, name, RT_MAX_PASSES);
    gen_pass_info *p = &t->passes[t->n_passes];
    memset(p, 0, sizeof *p);
    snprintf(p->name, sizeof p->name, "%s", name);
    p->line = line;
    p->draw = (rt_draw_kind)-1;
    p->scale = 1.0f;
    c->cur = t->n_passes++;
    return RS_OK;
}

static int on_line(void *user, const char *section, const char *key, const char *value, int line, char *err,
                   size_t cap)
{
    parse_ctx *c = user;
    char where[1100];
    snprintf(where, sizeof where, "%s:%d", c->t->path, line);
    if (!key)
        return on_section(c, section, line, where, err, cap);
    if (c->cur < 0)
        FAIL("%s: %s = %s: outside a [pass] section", where, key, value);
    gen_pass_info *p = &c->t->passes[c->cur];
    if (!strcmp(key, "draw"))
        return parse_draw(p, value, where, err, cap);
    if (!strcmp(key, "size")) {
        p->size_line = line;
        return parse_size(p, value, where, err, cap);
    }
    if (!strcmp(key, "vert"))
        return parse_template(p->vert_template, sizeof p->vert_template, c, key, value, where, err, cap);
    if (!strcmp(key, "frag"))
        return parse_template(p->frag_template, sizeof p->frag_template, c, key, value, where, err, cap);
    if (!strcmp(key, "input"))
        return parse_input(p, value, line, where, err, cap);
    if (!strcmp(key, "output"))
        return parse_output(p, value, line, where, err, cap);
    if (!strcmp(key, "overview"))
        return parse_panel(p, value, where, err, cap);
    FAIL("%s: %s = %s: unknown key, want draw, size, vert, frag, input, output or overview", where, key, value);
}

#undef FAIL

/* ---- the graph -------------------------------------------------------------- */

static int find_pass(const gen_pass_table *t, const char *name)
{
    for (int i = 0; i < t->n_passes; i++)
        if (!strcmp(t->passes[i].name, name))
            return i;
    return -1;
}

static int find_output(const gen_pass_info *p, const char *name)
{
    for (int i = 0; i < p->n_outputs; i++)
        if (!strcmp(p->outputs[i].name, name))
            return i;
    return -1;
}

static int check_outputs(const gen_pass_table *t, const gen_pass_info *p)
{
    int scene = p->draw != RT_DRAW_FULLSCREEN;
    for (int i = 0; i < p->n_outputs; i++) {
        const gen_output_info *o = &p->outputs[i];
        int depth = rt_format_is_depth(o->format), last = i == p->n_outputs - 1;
        if (depth && (!scene || !last)) {
            rs_error("%s:%d: output = %s %s: a depth output is the last output of a scene pass", t->path,
                     o->line, o->name, rt_format_name(o->format));
            return RS_ERR;
        }
        if (!depth && scene && last) {
            rs_error("%s:%d: output = %s %s: a scene pass ends with its depth output (d32f)", t->path,
                     o->line, o->name, rt_format_name(o->format));
            return RS_ERR;
        }
    }
    return RS_OK;
}

static int check_inputs(const gen_pass_table *t, int pi)
{
    const gen_pass_info *p = &t->passes[pi];
    for (int i = 0; i < p->n_inputs; i++) {
        const gen_input_info *in = &p->inputs[i];
        int src = find_pass(t, in->pass);
        const char *what = NULL;
        char why[160];
        if (src < 0) {
            what = "unknown pass";
            snprintf(why, sizeof why, "no pass '%s' in the table", in->pass);
        } else if (src >= pi) {
            what = src == pi ? "reads its own output" : "read before it is written";
            snprintf(why, sizeof why, "pass '%s' (line %d) runs %s pass '%s'; want an earlier pass", in->pass,
                     t->passes[src].line, src == pi ? "as" : "after", p->name);
        } else if (find_output(&t->passes[src], in->attachment) < 0) {
            what = "unknown attachment";
            snprintf(why, sizeof why, "pass '%s' writes no '%s'", in->pass, in->attachment);
        }
        if (what) {
            rs_error("%s:%d: input = %s %s.%s: %s: %s", t->path, in->line, in->sampler, in->pass, in->attachment,
                     what, why);
            return RS_ERR;
        }
    }
    return RS_OK;
}

int gen_pass_table_validate(const gen_pass_table *t)
{
    if (t->n_passes == 0) {
        rs_error("%s: no [pass] sections, want at least one", t->path);
        return RS_ERR;
    }
    int panels = 0;
    for (int i = 0; i < t->n_passes; i++) {
        const gen_pass_info *p = &t->passes[i];
        const char *missing = (int)p->draw < 0      ? "draw"
                              : !p->vert_template[0] ? "vert"
                              : !p->frag_template[0] ? "frag"
                              : !p->n_outputs        ? "output"
                                                     : NULL;
        if (missing) {
            rs_error("%s:%d: [%s]: %s = (missing): every pass names draw, vert, frag and an output", t->path,
                     p->line, p->name, missing);
            return RS_ERR;
        }
        if (check_outputs(t, p) != RS_OK || check_inputs(t, i) != RS_OK)
            return RS_ERR;
        for (int k = 0; k < p->n_panels; k++)
            if (find_output(p, p->panels[k].attachment) < 0) {
                rs_error("%s:%d: [%s]: overview = %s: pass '%s' writes no '%s'", t->path, p->line, p->name,
                         p->panels[k].attachment, p->name, p->panels[k].attachment);
                return RS_ERR;
            }
        panels += p->n_panels;
    }
    if (panels > GEN_MAX_PANELS) {
        rs_error("%s: overview: %d panels, want at most %d", t->path, panels, GEN_MAX_PANELS);
        return RS_ERR;
    }
    return RS_OK;
}

int gen_pass_table_load(const char *dir, const char *display, gen_pass_table *t)
{
    memset(t, 0, sizeof *t);
    snprintf(t->path, sizeof t->path, "%s/%s", display ? display : dir, GEN_PASS_TABLE_FILE);
    char *path = rs_path_join(dir, GEN_PASS_TABLE_FILE);
    if (!is_file(path)) {
        rs_error("%s: cannot read: no pass table in the template folder", t->path);
        free(path);
        return RS_ERR;
    }
    parse_ctx c = {.t = t, .dir = dir, .cur = -1};
    int rc = rs_ini_load(path, on_line, &c);
    free(path);
    if (rc != RS_OK)
        return RS_ERR;
    return gen_pass_table_validate(t);
}

/* ---- resolved for a variant ----------------------------------------------- */

int gen_pass_size(const gen_pass_table *t, const gen_pass_info *pi, const rs_variant *v, rt_size_kind *out)
{
    float s = pi->scale;
    if (pi->scale_key[0]) {
        char txt[64] = "";
        if (rs_variant_value_text(v, pi->scale_key, txt, sizeof txt) != RS_OK ||
            parse_float_word(txt, &s) != RS_OK || !scale_ok(s)) {
            rs_error("%s:%d: [%s]: size scale %s=%s, want 1, 0.5 or 0.25", t->path, pi->size_line, pi->name,
                     pi->scale_key, txt);
            return RS_ERR;
        }
    }
    int rsm = pi->size == RT_SIZE_RSM;
    *out = s == 0.5f    ? (rsm ? RT_SIZE_RSM_HALF : RT_SIZE_SCREEN_HALF)
           : s == 0.25f ? (rsm ? RT_SIZE_RSM_QUARTER : RT_SIZE_SCREEN_QUARTER)
                        : (rsm ? RT_SIZE_RSM : RT_SIZE_SCREEN);
    return RS_OK;
}

int gen_output_format(const gen_pass_table *t, const gen_output_info *o, const rs_variant *v, rt_format *out)
{
    if (!o->format_key[0]) {
        *out = o->format;
        return RS_OK;
    }
    char txt[64] = "";
    rt_format f;
    if (rs_variant_value_text(v, o->format_key, txt, sizeof txt) != RS_OK || rt_format_from_name(txt, &f) != RS_OK ||
        rt_format_is_depth(f) != rt_format_is_depth(o->format)) {
        rs_error("%s:%d: output %s: %s=%s, want one of %s", t->path, o->line, o->name, o->format_key, txt,
                 rt_format_names());
        return RS_ERR;
    }
    *out = f;
    return RS_OK;
}

int gen_pass_table_select(const gen_pass_table *t, const rs_variant *v, gen_pass_table *out)
{
    if (out != t)
        memcpy(out, t, sizeof *out);
    for (int i = 0; i < out->n_passes; i++) {
        gen_pass_info *p = &out->passes[i];
        int n = 0;
        for (int k = 0; k < p->n_inputs; k++)
            if (cond_met(&p->inputs[k].cond, v))
                p->inputs[n++] = p->inputs[k];
        p->n_inputs = n;
        n = 0;
        for (int k = 0; k < p->n_outputs; k++)
            if (cond_met(&p->outputs[k].cond, v))
                p->outputs[n++] = p->outputs[k];
        p->n_outputs = n;
    }
    return gen_pass_table_validate(out);
}

int gen_pass_table_check_variant(const gen_pass_table *t0, const rs_variant *v)
{
    gen_pass_table *t = rs_malloc(sizeof *t);
    int rc = gen_pass_table_select(t0, v, t);
    for (int i = 0; rc == RS_OK && i < t->n_passes; i++) {
        const gen_pass_info *p = &t->passes[i];
        rt_size_kind k;
        rt_format f;
        rc = gen_pass_size(t, p, v, &k);
        for (int o = 0; rc == RS_OK && o < p->n_outputs; o++)
            rc = gen_output_format(t, &p->outputs[o], v, &f);
    }
    free(t);
    return rc;
}
