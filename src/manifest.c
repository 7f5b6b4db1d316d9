/* manifest.c — reads the generator's manifest.json (docs/manifest.md). */
#include "manifest.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "frame.h"
#include "util.h"

/* ---- formats -------------------------------------------------------------- */

static const struct {
    const char *name;
    int channels, depth, bytes;
} formats[RT_FMT_COUNT] = {
    [RT_FMT_RGBA32F] = {"rgba32f", 4, 0, 16}, [RT_FMT_RGBA16F] = {"rgba16f", 4, 0, 8},
    [RT_FMT_R32F] = {"r32f", 1, 0, 4},        [RT_FMT_R16F] = {"r16f", 1, 0, 2},
    [RT_FMT_D32F] = {"d32f", 1, 1, 4},        [RT_FMT_RGBA8] = {"rgba8", 4, 0, 4},
};

const char *rt_format_names(void)
{
    return "rgba32f, rgba16f, r32f, r16f, d32f, rgba8";
}

int rt_format_channel_bytes(rt_format f)
{
    int ch = rt_format_channels(f);
    return ch ? rt_format_bytes(f) / ch : 0;
}

const char *rt_format_name(rt_format f)
{
    return (unsigned)f < RT_FMT_COUNT ? formats[f].name : "?";
}

int rt_format_from_name(const char *s, rt_format *out)
{
    for (int i = 0; i < RT_FMT_COUNT; i++)
        if (s && !strcmp(s, formats[i].name)) {
            *out = (rt_format)i;
            return RS_OK;
        }
    return RS_ERR;
}

int rt_format_channels(rt_format f)
{
    return (unsigned)f < RT_FMT_COUNT ? formats[f].channels : 0;
}

int rt_format_is_depth(rt_format f)
{
    return (unsigned)f < RT_FMT_COUNT ? formats[f].depth : 0;
}

int rt_format_bytes(rt_format f)
{
    return (unsigned)f < RT_FMT_COUNT ? formats[f].bytes : 0;
}

/* ---- lookups ----------------------------------------------------------------- */

int rt_pass_uses(const rt_pass_desc *p, const char *name)
{
    return rs_has_word(p->placeholders, name);
}

int rt_manifest_pass(const rt_manifest *m, const char *name)
{
    for (int i = 0; i < m->n_passes; i++)
        if (!strcmp(m->passes[i].name, name))
            return i;
    return -1;
}

int rt_manifest_attachment(const rt_pass_desc *p, const char *name)
{
    for (int i = 0; i < p->n_outputs; i++)
        if (!strcmp(p->outputs[i].name, name))
            return i;
    return -1;
}

/* ---- loading ------------------------------------------------------------------ */

typedef struct loader {
    const char *dir;
    char *mpath; /* DIR/manifest.json, for messages */
} loader;

static int bad(const loader *L, const char *what)
{
    rs_error("%s: %s", L->mpath, what);
    return RS_ERR;
}

static const char *get_str(const cJSON *o, const char *key)
{
    const cJSON *it = cJSON_GetObjectItemCaseSensitive(o, key);
    return cJSON_IsString(it) ? it->valuestring : NULL;
}

static int get_int(const cJSON *o, const char *key, int *out)
{
    const cJSON *it = cJSON_GetObjectItemCaseSensitive(o, key);
    if (!cJSON_IsNumber(it) || it->valuedouble != floor(it->valuedouble) ||
        fabs(it->valuedouble) > 2147483647.0)
        return RS_ERR;
    *out = (int)it->valuedouble;
    return RS_OK;
}

static int get_bool(const cJSON *o, const char *key, int *out)
{
    const cJSON *it = cJSON_GetObjectItemCaseSensitive(o, key);
    if (!cJSON_IsBool(it))
        return RS_ERR;
    *out = cJSON_IsTrue(it);
    return RS_OK;
}

/* Reads a numeric array of exactly N entries into a malloc'd float array. */
static int get_floats(const loader *L, const cJSON *o, const char *key, int n, float **out, const char *ctx)
{
    const cJSON *arr = cJSON_GetObjectItemCaseSensitive(o, key);
    if (!cJSON_IsArray(arr) || cJSON_GetArraySize(arr) != n) {
        rs_error("%s: %s.%s: want an array of %d numbers", L->mpath, ctx, key, n);
        return RS_ERR;
    }
    float *a = malloc((size_t)(n > 0 ? n : 1) * sizeof *a);
    if (!a)
        abort();
    int i = 0;
    const cJSON *it;
    cJSON_ArrayForEach(it, arr)
    {
        if (!cJSON_IsNumber(it)) {
            free(a);
            rs_error("%s: %s.%s[%d]: not a number", L->mpath, ctx, key, i);
            return RS_ERR;
        }
        a[i++] = rs_float_from_text_double(it->valuedouble);
    }
    *out = a;
    return RS_OK;
}

static int load_pointset(const loader *L, const cJSON *sets, const char *name, rs_pointset *ps)
{
    const cJSON *o = cJSON_GetObjectItemCaseSensitive(sets, name);
    char ctx[64];
    snprintf(ctx, sizeof ctx, "sets.%s", name);
    int n;
    if (!cJSON_IsObject(o) || get_int(o, "count", &n) != RS_OK || n < 0 || n > 1 << 20) {
        rs_error("%s: %s: want an object with a count", L->mpath, ctx);
        return RS_ERR;
    }
    ps->n = n;
    if (get_floats(L, o, "points", 2 * n, &ps->xy, ctx) != RS_OK)
        return RS_ERR;
    if (get_floats(L, o, "weights", n, &ps->w, ctx) != RS_OK)
        return RS_ERR;
    const cJSON *it;
    if (cJSON_IsNumber(it = cJSON_GetObjectItemCaseSensitive(o, "rho")))
        ps->rho = it->valuedouble;
    if (cJSON_IsNumber(it = cJSON_GetObjectItemCaseSensitive(o, "d_min")))
        ps->d_min = it->valuedouble;
    if (cJSON_IsNumber(it = cJSON_GetObjectItemCaseSensitive(o, "max_r")))
        ps->max_r = it->valuedouble;
    if (cJSON_IsNumber(it = cJSON_GetObjectItemCaseSensitive(o, "seed")) && it->valuedouble >= 0 &&
        it->valuedouble <= 4294967295.0)
        ps->seed = (uint32_t)it->valuedouble;
    const char *src = get_str(o, "source");
    snprintf(ps->source, sizeof ps->source, "%s", src ? src : "");
    return RS_OK;
}

static int load_sets(const loader *L, const cJSON *root, rs_bake *b)
{
    const cJSON *sets = cJSON_GetObjectItemCaseSensitive(root, "sets");
    if (!cJSON_IsObject(sets))
        return bad(L, "sets: missing");
    if (load_pointset(L, sets, "rsm", &b->rsm) != RS_OK ||
        load_pointset(L, sets, "pcss", &b->pcss) != RS_OK ||
        load_pointset(L, sets, "blocker", &b->blocker) != RS_OK)
        return RS_ERR;
    const cJSON *k = cJSON_GetObjectItemCaseSensitive(sets, "ssao_kernel");
    if (!cJSON_IsObject(k) || get_int(k, "count", &b->kernel_n) != RS_OK || b->kernel_n < 0 ||
        b->kernel_n > 65536)
        return bad(L, "sets.ssao_kernel: want an object with a count");
    if (get_floats(L, k, "points", 3 * b->kernel_n, &b->kernel, "sets.ssao_kernel") != RS_OK)
        return RS_ERR;
    const cJSON *nz = cJSON_GetObjectItemCaseSensitive(sets, "ssao_noise");
    if (!cJSON_IsObject(nz) || get_int(nz, "size", &b->noise_m) != RS_OK || b->noise_m < 0 ||
        b->noise_m > 256)
        return bad(L, "sets.ssao_noise: want an object with a size");
    return get_floats(L, nz, "vectors", 2 * b->noise_m * b->noise_m, &b->noise, "sets.ssao_noise");
}

/* Reads DIR/REL, checks its hash; returns malloc'd bytes (NUL-terminated). */
static void *load_checked(const loader *L, const char *rel, const char *want_hash, size_t *len)
{
    if (!rel || !want_hash) {
        rs_error("%s: shader entry without a file or hash", L->mpath);
        return NULL;
    }
    /* files live inside DIR: no absolute paths, no ".." components */
    if (rel[0] == '/' || !strcmp(rel, "..") || !strncmp(rel, "../", 3) || strstr(rel, "/../") ||
        (strlen(rel) >= 3 && !strcmp(rel + strlen(rel) - 3, "/.."))) {
        rs_error("%s: file=%s, want a path inside %s", L->mpath, rel, L->dir);
        return NULL;
    }
    char *path = rs_path_join(L->dir, rel);
    void *data = rs_read_file(path, len);
    if (!data) {
        free(path);
        return NULL;
    }
    char hex[17];
    rs_hex64(rs_hash64(data, *len, 0), hex);
    if (strcmp(hex, want_hash) != 0) {
        rs_error("%s: hash mismatch (tampered?)", path);
        free(path);
        free(data);
        return NULL;
    }
    free(path);
    return data;
}

static uint32_t *load_spv(const loader *L, const char *rel, const char *hash, size_t *words)
{
    size_t len = 0;
    char *data = load_checked(L, rel, hash, &len);
    if (!data)
        return NULL;
    if (len == 0 || len % 4 != 0) {
        free(data);
        rs_error("%s/%s: not a SPIR-V module (%zu bytes)", L->dir, rel, len);
        return NULL;
    }
    uint32_t *w = malloc(len);
    if (!w)
        abort();
    memcpy(w, data, len);
    free(data);
    *words = len / 4;
    return w;
}

static int load_stage(const loader *L, const cJSON *shaders, const char *stage, const char *pass,
                      rt_stage_code *code)
{
    const cJSON *o = cJSON_GetObjectItemCaseSensitive(shaders, stage);
    const cJSON *h = cJSON_GetObjectItemCaseSensitive(o, "hashes");
    if (!cJSON_IsObject(o) || !cJSON_IsObject(h)) {
        rs_error("%s: pass '%s': shaders.%s missing", L->mpath, pass, stage);
        return RS_ERR;
    }
    size_t len;
    code->glsl = load_checked(L, get_str(o, "glsl"), get_str(h, "glsl"), &len);
    if (!code->glsl)
        return RS_ERR;
    code->spv_vk = load_spv(L, get_str(o, "spv_vk"), get_str(h, "spv_vk"), &code->spv_vk_words);
    if (!code->spv_vk)
        return RS_ERR;
    code->spv_gl = load_spv(L, get_str(o, "spv_gl"), get_str(h, "spv_gl"), &code->spv_gl_words);
    if (!code->spv_gl)
        return RS_ERR;
    const char *g410 = get_str(o, "glsl410");
    if (g410) {
        code->glsl410 = load_checked(L, g410, get_str(h, "glsl410"), &len);
        if (!code->glsl410)
            return RS_ERR;
    }
    return RS_OK;
}

static int load_pass(const loader *L, rt_manifest *m, const cJSON *po, int index)
{
    rt_pass_desc *p = &m->passes[index];
    const char *name = get_str(po, "name");
    if (!name || strlen(name) >= sizeof p->name)
        return bad(L, "passes[]: missing name");
    snprintf(p->name, sizeof p->name, "%s", name);
    const char *draw = get_str(po, "draw"), *size = get_str(po, "size");
    if (draw && !strcmp(draw, "scene_light"))
        p->draw = RT_DRAW_SCENE_LIGHT;
    else if (draw && !strcmp(draw, "scene_camera"))
        p->draw = RT_DRAW_SCENE_CAMERA;
    else if (draw && !strcmp(draw, "fullscreen"))
        p->draw = RT_DRAW_FULLSCREEN;
    else {
        rs_error("%s: pass '%s': draw=%s, want scene_light, scene_camera or fullscreen", L->mpath, name,
                 draw ? draw : "(missing)");
        return RS_ERR;
    }
    if (rt_size_from_name(size, &p->size) != RS_OK) {
        rs_error("%s: pass '%s': size=%s, want screen, rsm, screen_half, screen_quarter, rsm_half or rsm_quarter",
                 L->mpath, name, size ? size : "(missing)");
        return RS_ERR;
    }
    if (get_bool(po, "uses_material", &p->uses_material) != RS_OK ||
        get_bool(po, "uses_params", &p->uses_params) != RS_OK) {
        rs_error("%s: pass '%s': uses_material/uses_params must be booleans", L->mpath, name);
        return RS_ERR;
    }
    const cJSON *ph = cJSON_GetObjectItemCaseSensitive(po, "placeholders"), *w;
    size_t used = 0;
    cJSON_ArrayForEach(w, ph)
    {
        if (!cJSON_IsString(w) || used + strlen(w->valuestring) + 2 > sizeof p->placeholders) {
            rs_error("%s: pass '%s': placeholders: want an array of names", L->mpath, name);
            return RS_ERR;
        }
        used += (size_t)snprintf(p->placeholders + used, sizeof p->placeholders - used, "%s%s", used ? " " : "",
                                 w->valuestring);
    }
    const cJSON *outs = cJSON_GetObjectItemCaseSensitive(po, "outputs");
    if (!cJSON_IsArray(outs) || cJSON_GetArraySize(outs) > RT_MAX_ATTACHMENTS) {
        rs_error("%s: pass '%s': outputs: want an array of at most %d", L->mpath, name, RT_MAX_ATTACHMENTS);
        return RS_ERR;
    }
    const cJSON *it;
    cJSON_ArrayForEach(it, outs)
    {
        rt_attachment_desc *a = &p->outputs[p->n_outputs];
        const char *an = get_str(it, "name"), *fmt = get_str(it, "format");
        if (!an || strlen(an) >= sizeof a->name || rt_format_from_name(fmt, &a->format) != RS_OK) {
            rs_error("%s: pass '%s': output %d: format=%s, want rgba32f, rgba16f, r32f, r16f or d32f",
                     L->mpath, name, p->n_outputs, fmt ? fmt : "(missing)");
            return RS_ERR;
        }
        snprintf(a->name, sizeof a->name, "%s", an);
        const cJSON *cl = cJSON_GetObjectItemCaseSensitive(it, "clear");
        if (!cJSON_IsArray(cl) || cJSON_GetArraySize(cl) != 4) {
            rs_error("%s: pass '%s': output '%s': clear: want 4 numbers", L->mpath, name, an);
            return RS_ERR;
        }
        for (int c = 0; c < 4; c++) {
            const cJSON *v = cJSON_GetArrayItem(cl, c);
            a->clear[c] = cJSON_IsNumber(v) ? rs_float_from_text_double(v->valuedouble) : 0.0f;
        }
        p->n_outputs++;
    }
    const cJSON *ins = cJSON_GetObjectItemCaseSensitive(po, "inputs");
    if (!cJSON_IsArray(ins) || cJSON_GetArraySize(ins) > RT_MAX_INPUTS) {
        rs_error("%s: pass '%s': inputs: want an array of at most %d", L->mpath, name, RT_MAX_INPUTS);
        return RS_ERR;
    }
    cJSON_ArrayForEach(it, ins)
    {
        rt_input_desc *in = &p->inputs[p->n_inputs];
        const char *src = get_str(it, "pass"), *att = get_str(it, "attachment"),
                   *smp = get_str(it, "sampler");
        int sp = -1;
        for (int i = 0; src && i < index; i++)
            if (!strcmp(m->passes[i].name, src))
                sp = i;
        int sa = sp >= 0 && att ? rt_manifest_attachment(&m->passes[sp], att) : -1;
        if (get_int(it, "binding", &in->binding) != RS_OK || in->binding < RS_BINDING_FIRST_INPUT || sp < 0 ||
            sa < 0 || !smp || strlen(smp) >= sizeof in->sampler) {
            rs_error("%s: pass '%s': input %d: %s.%s is not an output of an earlier pass", L->mpath, name,
                     p->n_inputs, src ? src : "?", att ? att : "?");
            return RS_ERR;
        }
        in->pass = sp;
        in->attachment = sa;
        snprintf(in->sampler, sizeof in->sampler, "%s", smp);
        p->n_inputs++;
    }
    const cJSON *sh = cJSON_GetObjectItemCaseSensitive(po, "shaders");
    if (load_stage(L, sh, "vert", name, &p->vert) != RS_OK ||
        load_stage(L, sh, "frag", name, &p->frag) != RS_OK)
        return RS_ERR;
    return RS_OK;
}

/* "overview": [{pass, attachment, label}...], the panels of overview.png. */
static int load_panels(const loader *L, rt_manifest *m, const cJSON *root)
{
    const cJSON *ov = cJSON_GetObjectItemCaseSensitive(root, "overview");
    if (!cJSON_IsArray(ov) || cJSON_GetArraySize(ov) > RT_MAX_PANELS) {
        rs_error("%s: overview: want an array of at most %d panels", L->mpath, RT_MAX_PANELS);
        return RS_ERR;
    }
    const cJSON *it;
    cJSON_ArrayForEach(it, ov)
    {
        rt_panel_desc *pd = &m->panels[m->n_panels];
        const char *pass = get_str(it, "pass"), *att = get_str(it, "attachment"), *label = get_str(it, "label");
        pd->pass = pass ? rt_manifest_pass(m, pass) : -1;
        pd->attachment = pd->pass >= 0 && att ? rt_manifest_attachment(&m->passes[pd->pass], att) : -1;
        if (pd->attachment < 0 || !label || strlen(label) >= sizeof pd->label) {
            rs_error("%s: overview %d: %s.%s is not an output of a pass", L->mpath, m->n_panels,
                     pass ? pass : "?", att ? att : "?");
            return RS_ERR;
        }
        snprintf(pd->label, sizeof pd->label, "%s", label);
        m->n_panels++;
    }
    return RS_OK;
}

/* ---- spec mode's constants ------------------------------------------------- */

static int const_type(const char *s, rt_const_type *t)
{
    static const char *const names[] = {"int", "float", "bool"};
    for (int i = 0; i < 3; i++)
        if (s && !strcmp(s, names[i])) {
            *t = (rt_const_type)i;
            return RS_OK;
        }
    return RS_ERR;
}

/* The value of entry E as its 32-bit pattern, checked against its type. */
static int const_bits(const loader *L, const cJSON *e, rt_spec_constant *c)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(e, "value");
    if (c->type == RT_CONST_BOOL && cJSON_IsBool(v)) {
        c->bits = cJSON_IsTrue(v) ? 1u : 0u;
        return RS_OK;
    }
    if (c->type == RT_CONST_INT && cJSON_IsNumber(v) && v->valuedouble == (double)(int32_t)v->valuedouble) {
        c->bits = (uint32_t)(int32_t)v->valuedouble;
        return RS_OK;
    }
    if (c->type == RT_CONST_FLOAT && cJSON_IsNumber(v)) {
        float f = rs_float_from_text_double(v->valuedouble);
        memcpy(&c->bits, &f, sizeof f);
        return RS_OK;
    }
    static const char *const want[] = {"an int", "a float", "a bool"};
    rs_error("%s: constants: %s: value is not %s", L->mpath, c->name, want[c->type]);
    return RS_ERR;
}

static int load_constant(const loader *L, rt_manifest *m, const cJSON *e)
{
    rt_spec_constant *c = &m->constants[m->n_constants];
    const char *name = get_str(e, "name");
    int id = -1;
    if (!name || strlen(name) >= sizeof c->name || get_int(e, "id", &id) != RS_OK || id < 0 ||
        const_type(get_str(e, "type"), &c->type) != RS_OK) {
        rs_error("%s: constants[%d]: want {id >= 0, type int|float|bool, name, value}", L->mpath,
                 m->n_constants);
        return RS_ERR;
    }
    snprintf(c->name, sizeof c->name, "%s", name);
    c->id = (uint32_t)id;
    for (int i = 0; i < m->n_constants; i++)
        if (m->constants[i].id == c->id) {
            rs_error("%s: constants: %s: id=%d, as for %s", L->mpath, name, id, m->constants[i].name);
            return RS_ERR;
        }
    if (const_bits(L, e, c) != RS_OK)
        return RS_ERR;
    m->n_constants++;
    return RS_OK;
}

static int load_constants(const loader *L, rt_manifest *m, const cJSON *root)
{
    const cJSON *arr = cJSON_GetObjectItemCaseSensitive(root, "constants"), *e;
    if (!cJSON_IsArray(arr) || cJSON_GetArraySize(arr) > RT_MAX_CONSTANTS) {
        rs_error("%s: constants: spec mode wants an array of at most %d", L->mpath, RT_MAX_CONSTANTS);
        return RS_ERR;
    }
    cJSON_ArrayForEach(e, arr)
    {
        if (load_constant(L, m, e) != RS_OK)
            return RS_ERR;
    }
    return RS_OK;
}

int rt_spec_for_module(const rt_manifest *m, const uint32_t *w, size_t n, uint32_t *ids, uint32_t *values)
{
    enum { OP_DECORATE = 71, DECORATION_SPEC_ID = 1 };
    int k = 0;
    for (int c = 0; c < m->n_constants; c++) {
        int found = 0;
        for (size_t i = 5; i < n && !found;) {
            uint32_t wc = w[i] >> 16;
            if (wc == 0 || i + wc > n)
                break;
            found = (w[i] & 0xffffu) == OP_DECORATE && wc >= 4 && w[i + 2] == DECORATION_SPEC_ID &&
                    w[i + 3] == m->constants[c].id;
            i += wc;
        }
        if (found) {
            ids[k] = m->constants[c].id;
            values[k++] = m->constants[c].bits;
        }
    }
    return k;
}

static int load_root(const loader *L, rt_manifest *m, const cJSON *root)
{
    if (!cJSON_IsObject(root))
        return bad(L, "not a JSON object");
    const char *ver = get_str(root, "generator_version");
    if (!ver || strcmp(ver, RS_VERSION) != 0) {
        rs_error("%s: generator_version=%s, want %s", L->mpath, ver ? ver : "(missing)", RS_VERSION);
        return RS_ERR;
    }
    snprintf(m->generator_version, sizeof m->generator_version, "%s", ver);
    const char *key = get_str(root, "variant_key");
    if (!key || strlen(key) >= sizeof m->variant_key)
        return bad(L, "variant_key: missing");
    snprintf(m->variant_key, sizeof m->variant_key, "%s", key);
    const char *mode = get_str(root, "mode");
    if (mode && !strcmp(mode, "baked"))
        m->dynamic = 0;
    else if (mode && !strcmp(mode, "dynamic"))
        m->dynamic = 1;
    else if (mode && !strcmp(mode, "spec"))
        m->spec = 1;
    else {
        rs_error("%s: mode=%s, want baked, dynamic or spec", L->mpath, mode ? mode : "(missing)");
        return RS_ERR;
    }
    if (m->spec && load_constants(L, m, root) != RS_OK)
        return RS_ERR;
    rs_variant_defaults(&m->params);
    const cJSON *params = cJSON_GetObjectItemCaseSensitive(root, "parameters");
    if (rs_variant_from_json(&m->params, params, L->mpath) != RS_OK)
        return RS_ERR;
    if (load_sets(L, root, &m->sets) != RS_OK)
        return RS_ERR;
    const cJSON *passes = cJSON_GetObjectItemCaseSensitive(root, "passes");
    if (!cJSON_IsArray(passes) || cJSON_GetArraySize(passes) < 1 ||
        cJSON_GetArraySize(passes) > RT_MAX_PASSES) {
        rs_error("%s: passes: want an array of 1..%d passes", L->mpath, RT_MAX_PASSES);
        return RS_ERR;
    }
    const cJSON *po;
    cJSON_ArrayForEach(po, passes)
    {
        int i = m->n_passes++;
        if (load_pass(L, m, po, i) != RS_OK)
            return RS_ERR;
    }
    if (load_panels(L, m, root) != RS_OK)
        return RS_ERR;
    const cJSON *pb = cJSON_GetObjectItemCaseSensitive(root, "params_blob");
    if (m->dynamic || m->spec) {
        const char *file = get_str(pb, "file");
        int size = 0;
        if (!cJSON_IsObject(pb) || !file || get_int(pb, "size", &size) != RS_OK)
            return bad(L, "params_blob: dynamic and spec mode want {file, size, hash}");
        size_t len = 0;
        m->params_blob = load_checked(L, file, get_str(pb, "hash"), &len);
        if (!m->params_blob)
            return RS_ERR;
        if (len != (size_t)size) {
            rs_error("%s/%s: %zu bytes, want %d", L->dir, file, len, size);
            return RS_ERR;
        }
        m->params_blob_size = len;
    }
    return RS_OK;
}

static const struct {
    const char *name;
    int rsm, div;
} sizes[RT_SIZE_COUNT] = {
    [RT_SIZE_SCREEN] = {"screen", 0, 1},         [RT_SIZE_RSM] = {"rsm", 1, 1},
    [RT_SIZE_SCREEN_HALF] = {"screen_half", 0, 2}, [RT_SIZE_SCREEN_QUARTER] = {"screen_quarter", 0, 4},
    [RT_SIZE_RSM_HALF] = {"rsm_half", 1, 2},       [RT_SIZE_RSM_QUARTER] = {"rsm_quarter", 1, 4},
};

const char *rt_size_name(rt_size_kind k)
{
    return (unsigned)k < RT_SIZE_COUNT ? sizes[k].name : "screen";
}

int rt_size_from_name(const char *s, rt_size_kind *out)
{
    for (int i = 0; i < RT_SIZE_COUNT; i++)
        if (s && !strcmp(s, sizes[i].name)) {
            *out = (rt_size_kind)i;
            return RS_OK;
        }
    return RS_ERR;
}

int rt_size_divisor(rt_size_kind k)
{
    return (unsigned)k < RT_SIZE_COUNT ? sizes[k].div : 1;
}

int rt_size_is_rsm(rt_size_kind k)
{
    return (unsigned)k < RT_SIZE_COUNT && sizes[k].rsm;
}

void rt_size_extent(rt_size_kind k, int w, int h, int rsm, int *pw, int *ph)
{
    int d = rt_size_divisor(k);
    int bw = rt_size_is_rsm(k) ? rsm : w, bh = rt_size_is_rsm(k) ? rsm : h;
    *pw = (bw + d - 1) / d;
    *ph = (bh + d - 1) / d;
}

int rt_manifest_load(const char *dir, rt_manifest *m)
{
    memset(m, 0, sizeof *m);
    snprintf(m->dir, sizeof m->dir, "%s", dir);
    loader L = {.dir = dir, .mpath = rs_path_join(dir, "manifest.json")};
    size_t len = 0;
    char *text = rs_read_file(L.mpath, &len);
    if (!text) {
        free(L.mpath);
        return RS_ERR;
    }
    cJSON *root = cJSON_ParseWithLength(text, len);
    free(text);
    int rc;
    if (!root) {
        rc = bad(&L, "not valid JSON");
    } else {
        rc = load_root(&L, m, root);
        cJSON_Delete(root);
    }
    free(L.mpath);
    if (rc != RS_OK)
        rt_manifest_free(m);
    return rc;
}

static void free_stage(rt_stage_code *c)
{
    free(c->glsl);
    free(c->spv_vk);
    free(c->spv_gl);
    free(c->glsl410);
    memset(c, 0, sizeof *c);
}

void rt_manifest_free(rt_manifest *m)
{
    for (int i = 0; i < RT_MAX_PASSES; i++) {
        free_stage(&m->passes[i].vert);
        free_stage(&m->passes[i].frag);
    }
    rs_bake_free(&m->sets);
    free(m->params_blob);
    m->params_blob = NULL;
    m->params_blob_size = 0;
    m->n_passes = 0;
}
