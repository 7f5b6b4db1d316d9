/* gen_manifest.c — Params buffer layout, manifest writer. */
#include "gen_manifest.h"

#include <stdlib.h>
#include <string.h>

#include "frame.h"
#include "util.h"

/* ---- Params buffer (dynamic mode) --------------------------------------- */

const gen_params_field gen_params_fields[] = {
    {"rsm_enabled", "int", 0, 1},
    {"rsm_samples", "int", 4, 1},
    {"pcss_mode", "int", 8, 1},
    {"pcss_samples", "int", 12, 1},
    {"pcss_blocker_samples", "int", 16, 1},
    {"ssao_enabled", "int", 20, 1},
    {"ssao_kernel", "int", 24, 1},
    {"ssao_noise", "int", 28, 1},
    {"blur_size", "int", 32, 1},
    {"rsm_radius", "float", 36, 1},
    {"rsm_intensity", "float", 40, 1},
    {"rsm_min_distance", "float", 44, 1},
    {"pcss_bias_min", "float", 48, 1},
    {"pcss_bias_slope", "float", 52, 1},
    {"pcss_pcf_radius", "float", 56, 1},
    {"ssao_radius", "float", 60, 1},
    {"ssao_bias", "float", 64, 1},
    {"ssao_power", "float", 68, 1},
    {"lighting_ambient", "float", 72, 1},
    {"ssao_kernel_v", "vec4", 80, GEN_PARAMS_MAX_KERNEL},
    {"ssao_noise_v", "vec2", 4176, GEN_PARAMS_MAX_NOISE},
    {"rsm_points", "vec2", 6224, GEN_PARAMS_MAX_POINTS},
    {"pcss_points", "vec2", 14416, GEN_PARAMS_MAX_POINTS},
    {"blocker_points", "vec2", 22608, GEN_PARAMS_MAX_POINTS},
    {"rsm_weights", "float", 30800, GEN_PARAMS_MAX_POINTS},
};
const int gen_params_n_fields = (int)RS_COUNT(gen_params_fields);

static const char params_glsl[] = "layout(std430, binding = 3) readonly buffer Params {\n"
                                  "    int rsm_enabled;            // 0\n"
                                  "    int rsm_samples;            // 4\n"
                                  "    int pcss_mode;              // 8: 0 pcss, 1 pcf, 2 hard, 3 off\n"
                                  "    int pcss_samples;           // 12\n"
                                  "    int pcss_blocker_samples;   // 16\n"
                                  "    int ssao_enabled;           // 20\n"
                                  "    int ssao_kernel;            // 24\n"
                                  "    int ssao_noise;             // 28\n"
                                  "    int blur_size;              // 32\n"
                                  "    float rsm_radius;           // 36\n"
                                  "    float rsm_intensity;        // 40\n"
                                  "    float rsm_min_distance;     // 44\n"
                                  "    float pcss_bias_min;        // 48\n"
                                  "    float pcss_bias_slope;      // 52\n"
                                  "    float pcss_pcf_radius;      // 56\n"
                                  "    float ssao_radius;          // 60\n"
                                  "    float ssao_bias;            // 64\n"
                                  "    float ssao_power;           // 68\n"
                                  "    float lighting_ambient;     // 72\n"
                                  "    vec4 ssao_kernel_v[256];    // 80\n"
                                  "    vec2 ssao_noise_v[256];     // 4176\n"
                                  "    vec2 rsm_points[1024];      // 6224\n"
                                  "    vec2 pcss_points[1024];     // 14416\n"
                                  "    vec2 blocker_points[1024];  // 22608\n"
                                  "    float rsm_weights[1024];    // 30800, size 34896\n"
                                  "} params;";

const char *gen_params_glsl(void)
{
    return params_glsl;
}

static void put_u32(uint8_t *p, uint32_t x)
{
    p[0] = (uint8_t)x;
    p[1] = (uint8_t)(x >> 8);
    p[2] = (uint8_t)(x >> 16);
    p[3] = (uint8_t)(x >> 24);
}

static void put_i(uint8_t *blob, int off, int x)
{
    put_u32(blob + off, (uint32_t)x);
}

static void put_f(uint8_t *blob, int off, float f)
{
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    put_u32(blob + off, u);
}

uint8_t *gen_params_blob(const rs_variant *v, const rs_bake *b)
{
    uint8_t *blob = rs_calloc(GEN_PARAMS_SIZE, 1);
    put_i(blob, 0, v->rsm_enabled ? 1 : 0);
    put_i(blob, 4, b->rsm.n);
    put_i(blob, 8, (int)v->pcss_mode);
    put_i(blob, 12, b->pcss.n);
    put_i(blob, 16, b->blocker.n);
    put_i(blob, 20, v->ssao_enabled ? 1 : 0);
    put_i(blob, 24, b->kernel_n);
    put_i(blob, 28, b->noise_m);
    put_i(blob, 32, v->blur_size);
    put_f(blob, 36, v->rsm_radius);
    put_f(blob, 40, v->rsm_intensity);
    put_f(blob, 44, v->rsm_min_distance);
    put_f(blob, 48, v->pcss_bias_min);
    put_f(blob, 52, v->pcss_bias_slope);
    put_f(blob, 56, v->pcss_pcf_radius);
    put_f(blob, 60, v->ssao_radius);
    put_f(blob, 64, v->ssao_bias);
    put_f(blob, 68, v->ssao_power);
    put_f(blob, 72, v->lighting_ambient);
    for (int i = 0; i < b->kernel_n && i < GEN_PARAMS_MAX_KERNEL; i++)
        for (int c = 0; c < 3; c++)
            put_f(blob, 80 + 16 * i + 4 * c, b->kernel[3 * i + c]);
    for (int i = 0; i < b->noise_m * b->noise_m && i < GEN_PARAMS_MAX_NOISE; i++)
        for (int c = 0; c < 2; c++)
            put_f(blob, 4176 + 8 * i + 4 * c, b->noise[2 * i + c]);
    const rs_pointset *sets[3] = {&b->rsm, &b->pcss, &b->blocker};
    const int offs[3] = {6224, 14416, 22608};
    for (int s = 0; s < 3; s++)
        for (int i = 0; i < sets[s]->n && i < GEN_PARAMS_MAX_POINTS; i++)
            for (int c = 0; c < 2; c++)
                put_f(blob, offs[s] + 8 * i + 4 * c, sets[s]->xy[2 * i + c]);
    for (int i = 0; i < b->rsm.n && i < GEN_PARAMS_MAX_POINTS; i++)
        put_f(blob, 30800 + 4 * i, b->rsm.w[i]);
    return blob;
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

typedef struct member_info {
    const char *name, *type;
    int offset, size;
} member_info;

static const member_info frame_members[] = {
    {"view", "mat4", 0, 64},          {"proj", "mat4", 64, 64},
    {"view_proj", "mat4", 128, 64},   {"light_view_proj", "mat4", 192, 64},
    {"eye", "vec4", 256, 16},         {"light_dir", "vec4", 272, 16},
    {"light_color", "vec4", 288, 16}, {"background", "vec4", 304, 16},
    {"rsm_params", "vec4", 320, 16},  {"screen", "ivec4", 336, 16},
};
static const member_info material_members[] = {
    {"kd", "vec4", 0, 16},
    {"ks", "vec4", 16, 16},
    {"ke", "vec4", 32, 16},
};

static cJSON *block_json(const char *name, const char *instance, int binding, int size, const member_info *m,
                         int n)
{
    cJSON *o = cJSON_CreateObject();
    cJSON_AddStringToObject(o, "name", name);
    cJSON_AddStringToObject(o, "instance", instance);
    cJSON_AddStringToObject(o, "layout", "std140");
    cJSON_AddNumberToObject(o, "binding", binding);
    cJSON_AddNumberToObject(o, "size", size);
    cJSON *arr = cJSON_AddArrayToObject(o, "members");
    for (int i = 0; i < n; i++) {
        cJSON *e = cJSON_CreateObject();
        cJSON_AddStringToObject(e, "name", m[i].name);
        cJSON_AddStringToObject(e, "type", m[i].type);
        cJSON_AddNumberToObject(e, "offset", m[i].offset);
        cJSON_AddNumberToObject(e, "size", m[i].size);
        cJSON_AddItemToArray(arr, e);
    }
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
    cJSON_AddBoolToObject(o, "uses_params", d->dynamic && d->uses_params[p]);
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
        cJSON_AddNumberToObject(pb, "size", GEN_PARAMS_SIZE);
        cJSON_AddStringToObject(pb, "hash", d->params_hash);
        cJSON *fields = cJSON_AddArrayToObject(pb, "fields");
        for (int i = 0; i < gen_params_n_fields; i++) {
            cJSON *f = cJSON_CreateObject();
            cJSON_AddStringToObject(f, "name", gen_params_fields[i].name);
            cJSON_AddStringToObject(f, "type", gen_params_fields[i].type);
            cJSON_AddNumberToObject(f, "offset", gen_params_fields[i].offset);
            cJSON_AddNumberToObject(f, "count", gen_params_fields[i].count);
            cJSON_AddItemToArray(fields, f);
        }
    } else {
        cJSON_AddNullToObject(root, "params_blob");
    }

    cJSON *un = cJSON_AddObjectToObject(root, "uniforms");
    cJSON_AddItemToObject(
        un, "Frame",
        block_json("Frame", "frame", RS_BINDING_FRAME, 352, frame_members, (int)RS_COUNT(frame_members)));
    cJSON *mat = block_json("Material", "material", RS_BINDING_MATERIAL, 48, material_members,
                            (int)RS_COUNT(material_members));
    /* In the Vulkan SPIR-V the same block is push constants (templates/common.glsl). */
    cJSON_AddStringToObject(mat, "vulkan", "push_constant");
    cJSON_AddItemToObject(un, "Material", mat);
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
    char *txt = cJSON_Print(root);
    cJSON_Delete(root);
    char *out = rs_sprintf("%s\n", txt);
    cJSON_free(txt);
    return out;
}
