/* gen_manifest.c — pass table, Params buffer layout, manifest writer. */
#include "gen_manifest.h"

#include <stdlib.h>
#include <string.h>

#include "frame.h"
#include "util.h"

const char *const gen_template_files[] = {"common.glsl", "scene.vert",    "fullscreen.vert",
                                          "rsm.frag",    "gbuffer.frag",  "ssao.frag",
                                          "blur.frag",   "lighting.frag", NULL};

const gen_pass_info gen_passes[GEN_N_PASSES] = {
    {
        .name = "rsm",
        .draw = RT_DRAW_SCENE_LIGHT,
        .size = RT_SIZE_RSM,
        .uses_material = 1,
        .vert_template = "scene.vert",
        .frag_template = "rsm.frag",
        .vert_subst = {"SCENE_MATRIX"},
        .frag_subst = {"OUTPUTS"},
        .n_outputs = 4,
        .outputs = {{"position", RT_FMT_RGBA32F, {0, 0, 0, 0}},
                    {"normal", RT_FMT_RGBA16F, {0, 0, 0, 0}},
                    {"flux", RT_FMT_RGBA16F, {0, 0, 0, 0}},
                    {"depth", RT_FMT_D32F, {1, 0, 0, 0}}},
    },
    {
        .name = "gbuffer",
        .draw = RT_DRAW_SCENE_CAMERA,
        .size = RT_SIZE_SCREEN,
        .uses_material = 1,
        .vert_template = "scene.vert",
        .frag_template = "gbuffer.frag",
        .vert_subst = {"SCENE_MATRIX"},
        .frag_subst = {"OUTPUTS"},
        .n_outputs = 6,
        .outputs = {{"position", RT_FMT_RGBA32F, {0, 0, 0, 0}},
                    {"normal", RT_FMT_RGBA16F, {0, 0, 0, 0}},
                    {"albedo", RT_FMT_RGBA16F, {0, 0, 0, 0}},
                    {"lightpos", RT_FMT_RGBA32F, {0, 0, 0, 0}},
                    {"emissive", RT_FMT_RGBA16F, {0, 0, 0, 0}},
                    {"depth", RT_FMT_D32F, {1, 0, 0, 0}}},
    },
    {
        .name = "ssao",
        .draw = RT_DRAW_FULLSCREEN,
        .size = RT_SIZE_SCREEN,
        .has_params = 1,
        .vert_template = "fullscreen.vert",
        .frag_template = "ssao.frag",
        .vert_subst = {"VERTEX_ID"},
        .frag_subst = {"PARAMS_BLOCK", "SSAO_SWITCH", "SSAO_KERNEL_SIZE", "SSAO_NOISE_SIZE", "SSAO_RADIUS",
                       "SSAO_BIAS", "SSAO_POWER", "SSAO_KERNEL", "SSAO_NOISE", "SSAO_DIV", "INPUTS",
                       "OUTPUTS"},
        .n_outputs = 1,
        .outputs = {{"ao", RT_FMT_R16F, {1, 0, 0, 0}}},
        .n_inputs = 3,
        .inputs = {{"gbuffer", "position", "g_position"},
                   {"gbuffer", "normal", "g_normal"},
                   {"gbuffer", "depth", "g_depth"}},
    },
    {
        .name = "blur",
        .draw = RT_DRAW_FULLSCREEN,
        .size = RT_SIZE_SCREEN,
        .has_params = 1,
        .vert_template = "fullscreen.vert",
        .frag_template = "blur.frag",
        .vert_subst = {"VERTEX_ID"},
        .frag_subst = {"PARAMS_BLOCK", "BLUR_SIZE", "SSAO_DIV", "INPUTS", "OUTPUTS"},
        .n_outputs = 1,
        .outputs = {{"ao", RT_FMT_R16F, {1, 0, 0, 0}}},
        .n_inputs = 2,
        .inputs = {{"ssao", "ao", "ssao_ao"}, {"gbuffer", "depth", "g_depth"}},
    },
    {
        .name = "lighting",
        .draw = RT_DRAW_FULLSCREEN,
        .size = RT_SIZE_SCREEN,
        .has_params = 1,
        .vert_template = "fullscreen.vert",
        .frag_template = "lighting.frag",
        .vert_subst = {"VERTEX_ID"},
        .frag_subst = {"PARAMS_BLOCK", "RSM_SWITCH", "PCSS_SWITCH", "RSM_SAMPLES", "RSM_RADIUS",
                       "RSM_INTENSITY", "RSM_MIN_DISTANCE", "PCSS_SAMPLES", "BLOCKER_SAMPLES",
                       "PCSS_BIAS_MIN", "PCSS_BIAS_SLOPE", "PCSS_PCF_RADIUS", "LIGHTING_AMBIENT",
                       "RSM_POINTS", "RSM_WEIGHTS", "PCSS_POINTS", "BLOCKER_POINTS", "INPUTS", "OUTPUTS"},
        .n_outputs = 1,
        .outputs = {{"color", RT_FMT_RGBA16F, {0, 0, 0, 0}}},
        .n_inputs = 11,
        .inputs = {{"gbuffer", "position", "g_position"},
                   {"gbuffer", "normal", "g_normal"},
                   {"gbuffer", "albedo", "g_albedo"},
                   {"gbuffer", "lightpos", "g_lightpos"},
                   {"gbuffer", "emissive", "g_emissive"},
                   {"gbuffer", "depth", "g_depth"},
                   {"rsm", "position", "rsm_position"},
                   {"rsm", "normal", "rsm_normal"},
                   {"rsm", "flux", "rsm_flux"},
                   {"rsm", "depth", "rsm_depth"},
                   {"blur", "ao", "blur_ao"}},
    },
};

rt_size_kind gen_pass_size(int pass, const rs_variant *v)
{
    if (!strcmp(gen_passes[pass].name, "ssao")) {
        if (v->ssao_scale == 0.5f)
            return RT_SIZE_SCREEN_HALF;
        if (v->ssao_scale == 0.25f)
            return RT_SIZE_SCREEN_QUARTER;
    }
    return gen_passes[pass].size;
}

rt_format gen_output_format(int pass, int output, const rs_variant *v)
{
    const gen_pass_info *pi = &gen_passes[pass];
    const char *name = pi->outputs[output].name;
    int is_scene = pi->draw != RT_DRAW_FULLSCREEN;
    if (is_scene && !strcmp(name, "position"))
        return v->att_position == RS_ATT_RGBA16F ? RT_FMT_RGBA16F : RT_FMT_RGBA32F;
    if (is_scene && !strcmp(name, "lightpos"))
        return v->att_lightpos == RS_ATT_RGBA16F ? RT_FMT_RGBA16F : RT_FMT_RGBA32F;
    return pi->outputs[output].format;
}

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

char *gen_manifest_text(const gen_manifest_desc *d)
{
    const rs_bake *b = d->bake;
    cJSON *root = cJSON_CreateObject();
    cJSON_AddStringToObject(root, "generator", "rsmc");
    cJSON_AddStringToObject(root, "generator_version", RS_VERSION);
    cJSON_AddStringToObject(root, "variant_key", d->variant_key);
    cJSON_AddStringToObject(root, "mode", d->dynamic ? "dynamic" : "baked");
    cJSON *gv = cJSON_AddArrayToObject(root, "glsl_versions");
    cJSON_AddItemToArray(gv, cJSON_CreateNumber(450));
    if (d->glsl410)
        cJSON_AddItemToArray(gv, cJSON_CreateNumber(410));
    cJSON_AddBoolToObject(root, "optimized", d->optimize != 0);
    cJSON_AddItemToObject(root, "parameters", rs_variant_to_json(d->variant));

    if (d->dynamic) {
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
    for (int p = 0; p < GEN_N_PASSES; p++) {
        const gen_pass_info *pi = &gen_passes[p];
        cJSON *o = cJSON_CreateObject();
        cJSON_AddStringToObject(o, "name", pi->name);
        cJSON_AddStringToObject(o, "draw", draw_name(pi->draw));
        cJSON_AddStringToObject(o, "size", rt_size_name(gen_pass_size(p, d->variant)));
        cJSON_AddBoolToObject(o, "uses_material", pi->uses_material != 0);
        cJSON_AddBoolToObject(o, "uses_params", d->dynamic && pi->has_params);
        cJSON *outs = cJSON_AddArrayToObject(o, "outputs");
        for (int i = 0; i < pi->n_outputs; i++) {
            cJSON *e = cJSON_CreateObject();
            cJSON_AddStringToObject(e, "name", pi->outputs[i].name);
            cJSON_AddStringToObject(e, "format", rt_format_name(gen_output_format(p, i, d->variant)));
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
        cJSON_AddItemToArray(passes, o);
    }
    char *txt = cJSON_Print(root);
    cJSON_Delete(root);
    char *out = rs_sprintf("%s\n", txt);
    cJSON_free(txt);
    return out;
}
