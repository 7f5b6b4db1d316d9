/* specialize.h — turns a GLSL template into the source of one shader
 * variant: expands `#include "NAME"` lines (one level deep, from the same
 * template folder), replaces every `@NAME@` placeholder (in the template
 * and in the files it includes) with the text the pass supplies or a
 * shared one, rewrites the `#version` line for the target GLSL version
 * and, for GLSL 4.10, strips `binding = N` / `set = N` layout qualifiers.
 * The output opens with a header comment (template, variant key,
 * generator version) and carries a line map back to the template lines, so
 * compiler messages can name `templates/X.frag:LINE`.
 *
 * Errors (one line through rs_error, RS_ERR returned):
 *   DISPLAY/X.frag:LINE: unknown placeholder @FOO@
 *   DISPLAY/X.frag:1: placeholder @FOO@ supplied but not used
 *   DISPLAY/X.frag:LINE: cannot include "NAME"
 */
#ifndef RSMC_SPECIALIZE_H
#define RSMC_SPECIALIZE_H

#include <stddef.h>

/* One placeholder: NAME without the @ signs, VALUE the replacement text
 * (may span several lines). */
typedef struct gen_subst {
    const char *name;
    const char *value;
} gen_subst;

/* An in-memory template file (tests; or preloaded files). */
typedef struct gen_source {
    const char *name; /* "ssao.frag", "common.glsl" */
    const char *text;
} gen_source;

/* Asked for a placeholder NAME that SUBST does not list: its text,
 * malloc'd (the specializer frees it), or NULL for a name nobody knows. */
typedef char *(*gen_subst_resolver)(const char *name, void *user);

/* Defaults (zero): glsl_version 450, display "templates". */
typedef struct gen_spec_desc {
    const char *template_name; /* "ssao.frag" */
    const char *template_dir;  /* folder to read from when sources is NULL */
    const char *display;       /* folder name used in messages and headers ("templates") */
    const gen_source *sources; /* if set: files are looked up here instead of on disk */
    int n_sources;
    const gen_subst *subst; /* the pass's: each must be used */
    int n_subst;
    gen_subst_resolver resolve; /* optional: placeholders not in SUBST (each asked once) */
    void *resolve_user;
    const gen_subst *shared; /* any file may use, none must (blocks of common.glsl) */
    int n_shared;
    int glsl_version;        /* 450 or 410 */
    const char *variant_key; /* for the header comment ("" if NULL) */
    const char *generator_version;
} gen_spec_desc;

/* Line map entry for one emitted line: file index into gen_spec_out.files
 * (-1 for generated header lines) and 1-based line within it. */
typedef struct gen_line_origin {
    int file;
    int line;
} gen_line_origin;

typedef struct gen_spec_out {
    char *text; /* NUL-terminated GLSL, malloc'd */
    size_t len;
    int n_lines;
    gen_line_origin *lines; /* n_lines entries, emitted line i+1 -> lines[i] */
    int n_files;
    char **files; /* display paths: "templates/ssao.frag", "templates/common.glsl" */
} gen_spec_out;

int gen_specialize(const gen_spec_desc *d, gen_spec_out *out);
void gen_spec_out_free(gen_spec_out *o);
/* Maps emitted LINE (1-based) to "file:line" into buf; falls back to the
 * template itself. */
void gen_spec_origin(const gen_spec_out *o, int line, char *buf, size_t cap);

/* Strips binding/set items from every layout(...) qualifier in TEXT in
 * place (an emptied layout() disappears). Line count is unchanged. */
void gen_strip_bindings(char *text);

#endif
