/* gen_manifest.c — the manifest writer: the pass table resolved for one
 * variant, its shader files, the layouts (gen/layout.c) and the sets. */
#include "gen_manifest.h"

#include <stdlib.h>
#include <string.h>

#include "frame.h"
#include "util.h"

/* ---- manifest ------------------------------------------------------------ */

static cJSON *num_f(float f)
{
    char t[32];
    return cJSON_CreateRaw(rs_fmt_float(t, f));
}

static cJSON *float_array(const float *a, int n)
{
    cJSON *arr = cJSON_CreateArray();
    for (int i = 0; i < n; i++)
        cJSON_AddItemToArray(arr, num_f(a[i]));
    return arr;
}

static cJSON *pointset_json(const rs_pointset *ps)
{
    cJSON *o = cJSON_CreateObject();
    cJSON_AddNumberToObject(o, "count", ps->n);
    cJSON_AddItemToObject(o, "points", float_array(ps->xy, 2 * ps->n));
    cJSON_AddItemToObject(o, "weights", float_array(ps->w, ps->n));
    cJSON_AddNumberToObject(o, "rho", ps->rho);
    cJSON_AddNumberToObject(o, "d_min", ps->d_min);
    cJSON_AddNumberToObject(o, "max_r", ps->max_r);
    cJSON_AddStringToObject(o, "source", ps->source);
    cJSON_AddNumberToObject(o, "seed", (double)ps->seed);
    return o;
}

static cJSON *binding_json(int binding, const char *name, const char *kind)
{
    cJSON *o = cJSON_CreateObject();
    cJSON_AddNumberToObject(o, "binding", binding);
    cJSON_AddStringToObject(o, "name", name);
    cJSON_AddStringToObject(o, "kind", kind);
    return o;
}

static cJSON *stage_json(const gen_stage_files *f, int glsl410)
{
    cJSON *o = cJSON_CreateObject();
    cJSON_AddStringToObject(o, "template", f->template_name);
    cJSON_AddStringToObject(o, "glsl", f->glsl);
    if (glsl410)
        cJSON_AddStringToObject(o, "glsl410", f->glsl410);
    cJSON_AddStringToObject(o, "spv_vk", f->spv_vk);
    cJSON_AddStringToObject(o, "spv_gl", f->spv_gl);
    cJSON *h = cJSON_AddObjectToObject(o, "hashes");
    cJSON_AddStringToObject(h, "glsl", f->hash_glsl);
    if (glsl410)
        cJSON_AddStringToObject(h, "glsl410", f->hash_glsl410);
    cJSON_AddStringToObject(h, "spv_vk", f->hash_spv_vk);
    cJSON_AddStringToObject(h, "spv_gl", f->hash_spv_gl);
    return o;
}

static const char *draw_name(rt_draw_kind k)
{
    return k == RT_DRAW_SCENE_LIGHT    ? "scene_light"
           : k == RT_DRAW_SCENE_CAMERA ? "scene_camera"
                                       : "fullscreen";
}

static int cmp_word(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

/* The words of A and B, sorted (so the manifest's bytes are stable), once each. */
static void add_words(cJSON *arr, const char *a, const char *b)
{
    char *all = rs_sprintf("%s %s", a, b), *words[512];
    int n = rs_split_words(all, " ", words, 512);
    if (n > 512)
        n = 512;
    qsort(words, (size_t)n, sizeof *words, cmp_word);
    for (int i = 0; i < n; i++)
        if (!i || strcmp(words[i], words[i - 1]))
            cJSON_AddItemToArray(arr, cJSON_CreateString(words[i]));
    free(all);
}

/* Pass P of the table, resolved for the variant, as its manifest entry. */
static cJSON *pass_json(const gen_manifest_desc *d, int p)
{
    const gen_pass_table *t = d->table;
    const gen_pass_info *pi = &t->passes[p];
    rt_size_kind size;
    if (gen_pass_size(t, pi, d->variant, &size) != RS_OK)
        return NULL;
    cJSON *o = cJSON_CreateObject();
    cJSON_AddStringToObject(o, "name", pi->name);
    cJSON_AddStringToObject(o, "draw", draw_name(pi->draw));
    cJSON_AddStringToObject(o, "size", rt_size_name(size));
    cJSON_AddBoolToObject(o, "uses_material", pi->draw != RT_DRAW_FULLSCREEN);
    /* the Params buffer is read by a pass whose fragment template declares it */
    const char *frag_ph = d->stages[p][1].placeholders;
    cJSON_AddBoolToObject(o, "uses_params", (d->dynamic || d->spec) && rs_has_word(frag_ph, "PARAMS_BLOCK"));
    cJSON *ph = cJSON_AddArrayToObject(o, "placeholders");
    add_words(ph, d->stages[p][0].placeholders, d->stages[p][1].placeholders);
    cJSON *outs = cJSON_AddArrayToObject(o, "outputs");
    for (int i = 0; i < pi->n_outputs; i++) {
        rt_format f;
        if (gen_output_format(t, &pi->outputs[i], d->variant, &f) != RS_OK) {
            cJSON_Delete(o);
            return NULL;
        }
        cJSON *e = cJSON_CreateObject();
        cJSON_AddStringToObject(e, "name", pi->outputs[i].name);
        cJSON_AddStringToObject(e, "format", rt_format_name(f));
        cJSON_AddItemToObject(e, "clear", float_array(pi->outputs[i].clear, 4));
        cJSON_AddItemToArray(outs, e);
    }
    cJSON *ins = cJSON_AddArrayToObject(o, "inputs");
    for (int i = 0; i < pi->n_inputs; i++) {
        cJSON *e = cJSON_CreateObject();
        cJSON_AddNumberToObject(e, "binding", RS_BINDING_FIRST_INPUT + i);
        cJSON_AddStringToObject(e, "pass", pi->inputs[i].pass);
        cJSON_AddStringToObject(e, "attachment", pi->inputs[i].attachment);
        cJSON_AddStringToObject(e, "sampler", pi->inputs[i].sampler);
        cJSON_AddItemToArray(ins, e);
    }
    cJSON *sh = cJSON_AddObjectToObject(o, "shaders");
    cJSON_AddItemToObject(sh, "vert", stage_json(&d->stages[p][0], d->glsl410));
    cJSON_AddItemToObject(sh, "frag", stage_json(&d->stages[p][1], d->glsl410));
    return o;
}

char *gen_manifest_text(const gen_manifest_desc *d)
{
    const rs_bake *b = d->bake;
    cJSON *root = cJSON_CreateObject();
    cJSON_AddStringToObject(root, "generator", "rsmc");
    cJSON_AddStringToObject(root, "generator_version", RS_VERSION);
    cJSON_AddStringToObject(root, "variant_key", d->variant_key);
    cJSON_AddStringToObject(root, "mode", d->spec ? "spec" : d->dynamic ? "dynamic" : "baked");
    cJSON *gv = cJSON_AddArrayToObject(root, "glsl_versions");
    cJSON_AddItemToArray(gv, cJSON_CreateNumber(450));
    if (d->glsl410)
        cJSON_AddItemToArray(gv, cJSON_CreateNumber(410));
    cJSON_AddBoolToObject(root, "optimized", d->optimize != 0);
    cJSON_AddItemToObject(root, "parameters", rs_variant_to_json(d->variant));

    if (d->dynamic || d->spec) {
        cJSON *pb = cJSON_AddObjectToObject(root, "params_blob");
        cJSON_AddStringToObject(pb, "file", "params.bin");
        cJSON_AddNumberToObject(pb, "binding", RS_BINDING_PARAMS);
        cJSON_AddStringToObject(pb, "layout", "std430");
        cJSON_AddNumberToObject(pb, "size", gen_block_size(&gen_params_block));
        cJSON_AddStringToObject(pb, "hash", d->params_hash);
        cJSON_AddItemToObject(pb, "fields", gen_params_fields_json());
    } else {
        cJSON_AddNullToObject(root, "params_blob");
    }

    /* only in spec mode, so baked and dynamic manifests keep their bytes */
    if (d->spec)
        cJSON_AddItemToObject(root, "constants", gen_params_constants_json(d->variant, b));

    cJSON *un = cJSON_AddObjectToObject(root, "uniforms");
    cJSON_AddItemToObject(un, "Frame", gen_block_json(&gen_frame_block));
    cJSON_AddItemToObject(un, "Material", gen_block_json(&gen_material_block));
    cJSON *bind = cJSON_AddArrayToObject(root, "bindings");
    cJSON_AddItemToArray(bind, binding_json(RS_BINDING_FRAME, "Frame", "uniform_block"));
    cJSON_AddItemToArray(bind, binding_json(RS_BINDING_MATERIAL, "Material", "uniform_block"));
    cJSON_AddItemToArray(bind, binding_json(RS_BINDING_ALBEDO, "albedo_tex", "sampler2D"));
    cJSON_AddItemToArray(bind, binding_json(RS_BINDING_PARAMS, "Params", "storage_buffer"));

    cJSON *sets = cJSON_AddObjectToObject(root, "sets");
    cJSON_AddItemToObject(sets, "rsm", pointset_json(&b->rsm));
    cJSON_AddItemToObject(sets, "pcss", pointset_json(&b->pcss));
    cJSON_AddItemToObject(sets, "blocker", pointset_json(&b->blocker));
    cJSON *k = cJSON_AddObjectToObject(sets, "ssao_kernel");
    cJSON_AddNumberToObject(k, "count", b->kernel_n);
    cJSON_AddItemToObject(k, "points", float_array(b->kernel, 3 * b->kernel_n));
    cJSON *nz = cJSON_AddObjectToObject(sets, "ssao_noise");
    cJSON_AddNumberToObject(nz, "size", b->noise_m);
    cJSON_AddItemToObject(nz, "vectors", float_array(b->noise, 2 * b->noise_m * b->noise_m));

    cJSON *passes = cJSON_AddArrayToObject(root, "passes");
    const gen_pass_table *t = d->table;
    for (int p = 0; p < t->n_passes; p++) {
        cJSON *o = pass_json(d, p);
        if (!o) {
            cJSON_Delete(root);
            return NULL;
        }
        cJSON_AddItemToArray(passes, o);
    }
    cJSON *ov = cJSON_AddArrayToObject(root, "overview");
    for (int p = 0; p < t->n_passes; p++)
        for (int i = 0; i < t->passes[p].n_panels; i++) {
            cJSON *e = cJSON_CreateObject();
            cJSON_AddStringToObject(e, "pass", t->passes[p].name);
            cJSON_AddStringToObject(e, "attachment", t->passes[p].panels[i].attachment);
            cJSON_AddStringToObject(e, "label", t->passes[p].panels[i].label);
            cJSON_AddItemToArray(ov, e);
        }
    char *out = rs_json_text(root);
    cJSON_Delete(root);
    return out;
}
