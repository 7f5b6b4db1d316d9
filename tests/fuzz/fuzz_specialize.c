/* libFuzzer target: the template specializer (gen/specialize.c), in memory.
 * Input layout: byte 0 picks the GLSL version (even 450, odd 410); the rest
 * is split at NUL bytes into the template "main.frag", the include files
 * "common.glsl" and "rsm_gather.glsl" (the bundled templates' includes),
 * then placeholder NAME=VALUE pairs (at most 37). The seeds are the bundled
 * templates in this layout (gen-*, scripts/fuzz_seeds.sh). The output line
 * map is walked and gen_strip_bindings runs over the raw template too. */
#include "fuzz_common.h"
#include "specialize.h"

#define MAX_PARTS 40

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1)
        return 0;
    char *buf = malloc(size); /* data[1..] plus a final NUL */
    memcpy(buf, data + 1, size - 1);
    buf[size - 1] = '\0';
    const char *parts[MAX_PARTS];
    int n = 0;
    parts[n++] = buf;
    for (size_t i = 0; i + 1 < size && n < MAX_PARTS; i++)
        if (buf[i] == '\0')
            parts[n++] = buf + i + 1;
    gen_source src[3] = {{"main.frag", parts[0]},
                         {"common.glsl", n > 1 ? parts[1] : ""},
                         {"rsm_gather.glsl", n > 2 ? parts[2] : ""}};
    gen_subst subst[MAX_PARTS];
    int ns = 0;
    for (int i = 3; i < n; i++) {
        char *eq = strchr(parts[i], '=');
        if (!eq)
            continue;
        *eq = '\0';
        subst[ns].name = parts[i];
        subst[ns].value = eq + 1;
        ns++;
    }
    gen_spec_desc d = {0};
    d.template_name = "main.frag";
    d.sources = src;
    d.n_sources = 3;
    d.subst = subst;
    d.n_subst = ns;
    d.glsl_version = (data[0] & 1) ? 410 : 450;
    d.variant_key = "0123456789abcdef";
    d.generator_version = "fuzz";
    gen_spec_out o;
    memset(&o, 0, sizeof o);
    if (gen_specialize(&d, &o) == 0) {
        fuzz_accept();
        char where[512];
        for (int l = 0; l <= o.n_lines + 1; l++)
            gen_spec_origin(&o, l, where, sizeof where);
        if (strlen(o.text) != o.len)
            abort(); /* the text holds no NUL of its own */
        gen_spec_out_free(&o);
    }
    rs_error_reset();
    char *copy = rs_strdup(parts[0]);
    size_t before = 0, after = 0;
    for (const char *c = copy; *c; c++)
        before += *c == '\n';
    gen_strip_bindings(copy);
    for (const char *c = copy; *c; c++)
        after += *c == '\n';
    if (before != after)
        abort(); /* the line count is unchanged (specialize.h) */
    free(copy);
    free(buf);
    return 0;
}
