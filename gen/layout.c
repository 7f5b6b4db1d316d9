/* layout.c — block tables, std140/std430 offsets, GLSL text, params.bin
 * and the parameter placeholders (see layout.h). */
#include "layout.h"

#include <assert.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "frame.h"
#include "util.h"

/* ---- GLSL types and the std140 / std430 rules ---------------------------- */

typedef struct glsl_type {
    const char *name;
    int size;  /* bytes */
    int align; /* base alignment */
    int comps; /* components written in a literal (vec4(...) has 4) */
} glsl_type;

static const glsl_type glsl_types[] = {
    {"int", 4, 4, 1},    {"float", 4, 4, 1},   {"vec2", 8, 8, 2},
    {"vec4", 16, 16, 4}, {"ivec4", 16, 16, 4}, {"mat4", 64, 16, 16},
};

static const glsl_type *type_of(const char *name)
{
    for (size_t i = 0; i < RS_COUNT(glsl_types); i++)
        if (!strcmp(glsl_types[i].name, name))
            return &glsl_types[i];
    assert(!"unknown GLSL type in a block table");
    return &glsl_types[0];
}

static int round_up(int x, int a)
{
    return (x + a - 1) / a * a;
}

/* std140 rounds the alignment of arrays up to a vec4's; std430 does not. */
static int member_align(const gen_block *b, int i)
{
    int a = type_of(b->members[i].type)->align;
    return b->rule == GEN_STD140 && b->members[i].count > 1 ? round_up(a, 16) : a;
}

int gen_block_stride(const gen_block *b, int i)
{
    return round_up(type_of(b->members[i].type)->size, member_align(b, i));
}

int gen_block_member_size(const gen_block *b, int i)
{
    const gen_block_member *m = &b->members[i];
    return m->count > 1 ? m->count * gen_block_stride(b, i) : type_of(m->type)->size;
}

int gen_block_offset(const gen_block *b, int i)
{
    int off = 0;
    for (int k = 0; k < i; k++)
        off = round_up(off, member_align(b, k)) + gen_block_member_size(b, k);
    return round_up(off, member_align(b, i));
}

int gen_block_size(const gen_block *b)
{
    int last = b->n_members - 1, align = b->rule == GEN_STD140 ? 16 : 1;
    for (int i = 0; i < b->n_members; i++)
        if (member_align(b, i) > align)
            align = member_align(b, i);
    return round_up(gen_block_offset(b, last) + gen_block_member_size(b, last), align);
}

/* ---- GLSL text and manifest entries ------------------------------------- */

static char *member_decl(const gen_block_member *m)
{
    return m->count > 1 ? rs_sprintf("%s %s[%d];", m->type, m->name, m->count)
                        : rs_sprintf("%s %s;", m->type, m->name);
}

static int digits(int x)
{
    int n = 1;
    for (; x >= 10; x /= 10)
        n++;
    return n;
}

/* The opening line(s): the Vulkan variant is chosen by glslang's own
 * VULKAN macro, so one text serves every target. */
static void block_head(rs_buf *o, const gen_block *b)
{
    const char *rule = b->rule == GEN_STD140 ? "std140" : "std430";
    if (b->vulkan_push_constant)
        rs_buf_printf(o, "#ifdef VULKAN\nlayout(push_constant, std430) uniform %s {\n#else\n", b->name);
    rs_buf_printf(o, "layout(%s, binding = %d) %s %s {\n", rule, b->binding, b->storage, b->name);
    if (b->vulkan_push_constant)
        rs_buf_puts(o, "#endif\n");
}

char *gen_block_glsl(const gen_block *b)
{
    int width = 0;
    for (int i = 0; i < b->n_members; i++) {
        char *d = member_decl(&b->members[i]);
        width = (int)strlen(d) > width ? (int)strlen(d) : width;
        free(d);
    }
    int w_off = digits(gen_block_offset(b, b->n_members - 1));
    rs_buf o = {0};
    block_head(&o, b);
    for (int i = 0; i < b->n_members; i++) {
        const gen_block_member *m = &b->members[i];
        char *d = member_decl(m);
        rs_buf_printf(&o, "    %-*s// %*d%s%s\n", width + 1, d, w_off, gen_block_offset(b, i),
                      m->note[0] ? " " : "", m->note);
        free(d);
    }
    rs_buf_printf(&o, "} %s;", b->instance);
    return o.data;
}

cJSON *gen_block_json(const gen_block *b)
{
    cJSON *o = cJSON_CreateObject();
    cJSON_AddStringToObject(o, "name", b->name);
    cJSON_AddStringToObject(o, "instance", b->instance);
    cJSON_AddStringToObject(o, "layout", b->rule == GEN_STD140 ? "std140" : "std430");
    cJSON_AddNumberToObject(o, "binding", b->binding);
    cJSON_AddNumberToObject(o, "size", gen_block_size(b));
    cJSON *arr = cJSON_AddArrayToObject(o, "members");
    for (int i = 0; i < b->n_members; i++) {
        cJSON *e = cJSON_CreateObject();
        cJSON_AddStringToObject(e, "name", b->members[i].name);
        cJSON_AddStringToObject(e, "type", b->members[i].type);
        cJSON_AddNumberToObject(e, "offset", gen_block_offset(b, i));
        cJSON_AddNumberToObject(e, "size", gen_block_member_size(b, i));
        cJSON_AddItemToArray(arr, e);
    }
    if (b->vulkan_push_constant)
        cJSON_AddStringToObject(o, "vulkan", "push_constant");
    return o;
}

/* ---- Frame and Material: the rows of src/frame_layout.h ------------------ */

#define FRAME_ROW(ctype, cname, n, glsl, note)                                                               \
    {#cname, #glsl, 1, note, offsetof(rs_frame_ubo, cname), sizeof(((rs_frame_ubo *)0)->cname)},
#define MATERIAL_ROW(ctype, cname, n, glsl, note)                                                            \
    {#cname, #glsl, 1, note, offsetof(rs_material_ubo, cname), sizeof(((rs_material_ubo *)0)->cname)},

static const gen_block_member frame_members[] = {RS_FRAME_MEMBERS(FRAME_ROW)};
static const gen_block_member material_members[] = {RS_MATERIAL_MEMBERS(MATERIAL_ROW)};

const gen_block gen_frame_block = {
    .name = "Frame",
    .instance = "frame",
    .rule = GEN_STD140,
    .storage = "uniform",
    .binding = RS_BINDING_FRAME,
    .members = frame_members,
    .n_members = (int)RS_COUNT(frame_members),
};
const gen_block gen_material_block = {
    .name = "Material",
    .instance = "material",
    .rule = GEN_STD140,
    .storage = "uniform",
    .binding = RS_BINDING_MATERIAL,
    .vulkan_push_constant = 1,
    .members = material_members,
    .n_members = (int)RS_COUNT(material_members),
};

static pthread_once_t shared_once = PTHREAD_ONCE_INIT;
static gen_subst shared[2];

/* The texts live as long as the process: every specialization reads them. */
static void shared_init(void)
{
    shared[0] = (gen_subst){"FRAME_BLOCK", gen_block_glsl(&gen_frame_block)};
    shared[1] = (gen_subst){"MATERIAL_BLOCK", gen_block_glsl(&gen_material_block)};
}

const gen_subst *gen_layout_shared_subst(int *n)
{
    pthread_once(&shared_once, shared_init);
    *n = (int)RS_COUNT(shared);
    return shared;
}

/* ---- Params: one row per field ------------------------------------------- */

/* The value of a row for a variant and its bake: an int, a float, or an
 * array of N elements of COMPS floats each (a vec4 element may take 3). */
typedef struct param_value {
    int i;
    float f;
    const float *a;
    int n, comps;
} param_value;

typedef struct param_row param_row;
/* Declares the row's placeholder NAME: a baked constant of VAL, a read of
 * params.FIELD (dynamic mode), or a specialization constant whose default
 * is VAL (spec mode; its constant_id is the row's index). */
typedef char *(*param_decl_fn)(const param_row *r, gen_param_mode mode, int const_arrays, param_value val);

struct param_row {
    const gen_block_member *m;
    const char *placeholder; /* in the templates */
    param_decl_fn decl;
    param_value (*get)(const rs_variant *v, const rs_bake *b);
    int id; /* its index: the constant_id in spec mode */
};

static void lit(rs_buf *b, float f)
{
    char t[32];
    rs_buf_puts(b, rs_fmt_float(t, f));
}

/* const vecN NAME[n] = vecN[](...); from n * comps floats (pad with 0 to width).
 * For the SPIR-V targets the array is a global with an initializer instead
 * of a const: glslang turns a const array indexed in a loop into a copy of
 * the whole array per lookup, which Mesa's SPIR-V paths do not remove
 * (lighting at 256 x 256 on lavapipe: 2321 ms const, 131 ms global). The
 * values, and so the images, are the same. The GL SPIR-V is compiled from
 * its own text (target GEN_TARGET_GL_SPV, IS_CONST 0), not from the GL GLSL
 * one, so it gets the globals too (docs/PERF.md: gl-spirv lighting 10x slower before).
 * glslang emits the global as a Private OpVariable written by one OpStore at
 * the top of main(); Mesa (22.3) has no SPIR-V form that becomes constant
 * data on llvmpipe, and this one is the cheapest measured: one unmasked
 * vector store per element and invocation, no per-lookup copy. A local copy
 * in the function that reads it is worse (initialized under the exec mask,
 * lane by lane). docs/PERF.md §8 "Which SPIR-V form"; tests/test_compile.c
 * test_baked_array_form keeps it. */
static char *const_array(int is_const, const char *type, int width, const char *name, const float *a, int n,
                         int comps)
{
    rs_buf b = {0};
    rs_buf_printf(&b, "%s%s %s[%d] = %s[](", is_const ? "const " : "", type, name, n, type);
    for (int i = 0; i < n; i++) {
        rs_buf_puts(&b, i % 4 == 0 ? "\n    " : " ");
        if (width > 1)
            rs_buf_printf(&b, "%s(", type);
        for (int c = 0; c < width; c++) {
            if (c)
                rs_buf_puts(&b, ", ");
            lit(&b, c < comps ? a[i * comps + c] : 0.0f);
        }
        if (width > 1)
            rs_buf_puts(&b, ")");
        if (i + 1 < n)
            rs_buf_puts(&b, ",");
    }
    rs_buf_puts(&b, ");");
    return b.data;
}

/* Spec mode: the row's constant_id is its index in the table, so ids are
 * stable as long as rows are only appended (docs/manifest.md). */
static int row_id(const param_row *r)
{
    return r->id;
}

/* "layout(constant_id = N) " in spec mode, "" otherwise (baked: the same
 * declaration without the qualifier). */
static const char *spec_prefix(const param_row *r, gen_param_mode mode, char buf[40])
{
    if (mode != GEN_PARAM_SPEC)
        return "";
    snprintf(buf, 40, "layout(constant_id = %d) ", row_id(r));
    return buf;
}

static char *decl_count(const param_row *r, gen_param_mode mode, int const_arrays, param_value val)
{
    char q[40];
    return mode == GEN_PARAM_DYNAMIC
               ? rs_sprintf("#define %s (params.%s)", r->placeholder, r->m->name)
               : rs_sprintf("%sconst int %s = %d;", spec_prefix(r, mode, q), r->placeholder, val.i);
}

static char *decl_float(const param_row *r, gen_param_mode mode, int const_arrays, param_value val)
{
    char s[32], q[40];
    return mode == GEN_PARAM_DYNAMIC ? rs_sprintf("#define %s (params.%s)", r->placeholder, r->m->name)
                                     : rs_sprintf("%sconst float %s = %s;", spec_prefix(r, mode, q),
                                                  r->placeholder, rs_fmt_float(s, val.f));
}

/* @X_SWITCH@: X_ENABLED says whether the code is there at all, X_ON
 * whether it runs (dynamic mode keeps the code and reads the switch; spec
 * mode keeps it and X_ON is a bool constant the driver folds). */
static char *decl_switch(const param_row *r, gen_param_mode mode, int const_arrays, param_value val)
{
    int n = (int)(strlen(r->placeholder) - strlen("_SWITCH"));
    const char *x = r->placeholder;
    if (mode == GEN_PARAM_SPEC)
        return rs_sprintf("#define %.*s_ENABLED 1\nlayout(constant_id = %d) const bool %.*s_ON = %s;", n, x,
                          row_id(r), n, x, val.i ? "true" : "false");
    return mode == GEN_PARAM_DYNAMIC
               ? rs_sprintf("#define %.*s_ENABLED 1\n#define %.*s_ON (params.%s != 0)", n, x, n, x,
                            r->m->name)
               : rs_sprintf("#define %.*s_ENABLED %d\n#define %.*s_ON true", n, x, val.i ? 1 : 0, n, x);
}

/* @PCSS_SWITCH@: baked keeps only the chosen filter's code, the other
 * modes keep all three and pick at run time (spec: a folded constant). */
static char *decl_pcss(const param_row *r, gen_param_mode mode, int const_arrays, param_value val)
{
    if (mode == GEN_PARAM_SPEC)
        return rs_sprintf(
            "#define PCSS_USE_PCSS 1\n#define PCSS_USE_PCF 1\n#define PCSS_USE_HARD 1\n"
            "layout(constant_id = %d) const int PCSS_MODE = %d; // 0 pcss, 1 pcf, 2 hard, 3 off",
            row_id(r), val.i);
    if (mode == GEN_PARAM_DYNAMIC)
        return rs_sprintf("#define PCSS_USE_PCSS 1\n#define PCSS_USE_PCF 1\n#define PCSS_USE_HARD 1\n"
                          "#define PCSS_MODE (params.%s)",
                          r->m->name);
    int m = val.i;
    return rs_sprintf("#define PCSS_USE_PCSS %d\n#define PCSS_USE_PCF %d\n#define PCSS_USE_HARD %d\n"
                      "const int PCSS_MODE = %d; // 0 pcss, 1 pcf, 2 hard, 3 off",
                      m == RS_PCSS_PCSS, m == RS_PCSS_PCF, m == RS_PCSS_HARD, m);
}

/* Spec mode reads the point sets from the Params buffer like dynamic mode
 * (docs/PERF.md, "Specialization constants": why not spec composites). */
static char *decl_array(const param_row *r, gen_param_mode mode, int const_arrays, param_value val)
{
    if (mode != GEN_PARAM_BAKED)
        return rs_sprintf("#define %s params.%s", r->placeholder, r->m->name);
    return const_array(const_arrays, r->m->type, type_of(r->m->type)->comps, r->placeholder, val.a, val.n,
                       val.comps);
}

#define PV_INT(e) ((param_value){.i = (e)})
#define PV_FLOAT(e) ((param_value){.f = (e)})
#define PV_ARRAY(p, count, c) ((param_value){.a = (p), .n = (count), .comps = (c)})

/* X(GLSL type, field, count, note, placeholder, decl, value from v / b),
 * in block order (offsets follow by std430). */
#define GEN_PARAMS_ROWS(X)                                                                                   \
    X(int, rsm_enabled, 1, "", "RSM_SWITCH", decl_switch, PV_INT(v->rsm_enabled ? 1 : 0))                    \
    X(int, rsm_samples, 1, "", "RSM_SAMPLES", decl_count, PV_INT(b->rsm.n))                                  \
    X(int, pcss_mode, 1, "pcss.mode: 0 pcss, 1 pcf, 2 hard, 3 off", "PCSS_SWITCH", decl_pcss,                \
      PV_INT((int)v->pcss_mode))                                                                             \
    X(int, pcss_samples, 1, "", "PCSS_SAMPLES", decl_count, PV_INT(b->pcss.n))                               \
    X(int, pcss_blocker_samples, 1, "", "BLOCKER_SAMPLES", decl_count, PV_INT(b->blocker.n))                 \
    X(int, ssao_enabled, 1, "", "SSAO_SWITCH", decl_switch, PV_INT(v->ssao_enabled ? 1 : 0))                 \
    X(int, ssao_kernel, 1, "", "SSAO_KERNEL_SIZE", decl_count, PV_INT(b->kernel_n))                          \
    X(int, ssao_noise, 1, "", "SSAO_NOISE_SIZE", decl_count, PV_INT(b->noise_m))                             \
    X(int, blur_size, 1, "", "BLUR_SIZE", decl_count, PV_INT(v->blur_size))                                  \
    X(float, rsm_radius, 1, "", "RSM_RADIUS", decl_float, PV_FLOAT(v->rsm_radius))                           \
    X(float, rsm_intensity, 1, "", "RSM_INTENSITY", decl_float, PV_FLOAT(v->rsm_intensity))                  \
    X(float, rsm_min_distance, 1, "", "RSM_MIN_DISTANCE", decl_float, PV_FLOAT(v->rsm_min_distance))         \
    X(float, pcss_bias_min, 1, "", "PCSS_BIAS_MIN", decl_float, PV_FLOAT(v->pcss_bias_min))                  \
    X(float, pcss_bias_slope, 1, "", "PCSS_BIAS_SLOPE", decl_float, PV_FLOAT(v->pcss_bias_slope))            \
    X(float, pcss_pcf_radius, 1, "", "PCSS_PCF_RADIUS", decl_float, PV_FLOAT(v->pcss_pcf_radius))            \
    X(float, ssao_radius, 1, "", "SSAO_RADIUS", decl_float, PV_FLOAT(v->ssao_radius))                        \
    X(float, ssao_bias, 1, "", "SSAO_BIAS", decl_float, PV_FLOAT(v->ssao_bias))                              \
    X(float, ssao_power, 1, "", "SSAO_POWER", decl_float, PV_FLOAT(v->ssao_power))                           \
    X(float, lighting_ambient, 1, "", "LIGHTING_AMBIENT", decl_float, PV_FLOAT(v->lighting_ambient))         \
    X(vec4, ssao_kernel_v, GEN_PARAMS_MAX_KERNEL, "xyz = k_i, w = 0", "SSAO_KERNEL", decl_array,             \
      PV_ARRAY(b->kernel, b->kernel_n, 3))                                                                   \
    X(vec2, ssao_noise_v, GEN_PARAMS_MAX_NOISE, "", "SSAO_NOISE", decl_array,                                \
      PV_ARRAY(b->noise, b->noise_m * b->noise_m, 2))                                                        \
    X(vec2, rsm_points, GEN_PARAMS_MAX_POINTS, "", "RSM_POINTS", decl_array,                                 \
      PV_ARRAY(b->rsm.xy, b->rsm.n, 2))                                                                      \
    X(vec2, pcss_points, GEN_PARAMS_MAX_POINTS, "", "PCSS_POINTS", decl_array,                               \
      PV_ARRAY(b->pcss.xy, b->pcss.n, 2))                                                                    \
    X(vec2, blocker_points, GEN_PARAMS_MAX_POINTS, "", "BLOCKER_POINTS", decl_array,                         \
      PV_ARRAY(b->blocker.xy, b->blocker.n, 2))                                                              \
    X(float, rsm_weights, GEN_PARAMS_MAX_POINTS, "", "RSM_WEIGHTS", decl_array,                              \
      PV_ARRAY(b->rsm.w, b->rsm.n, 1))

/* One value accessor per row, named after its field. */
#define PARAM_GET(type, field, count, note, ph, decl, value)                                                 \
    static param_value get_##field(const rs_variant *v, const rs_bake *b)                                    \
    {                                                                                                        \
        (void)v;                                                                                             \
        (void)b;                                                                                             \
        return value;                                                                                        \
    }
GEN_PARAMS_ROWS(PARAM_GET)

#define PARAM_MEMBER(type, field, count, note, ph, decl, value) {#field, #type, count, note, 0, 0},
static const gen_block_member params_members[] = {GEN_PARAMS_ROWS(PARAM_MEMBER)};

#define PARAM_INDEX(type, field, count, note, ph, decl, value) P_##field,
enum { GEN_PARAMS_ROWS(PARAM_INDEX) N_PARAMS };

#define PARAM_ROW(type, field, count, note, ph, decl, value)                                                 \
    {&params_members[P_##field], ph, decl, get_##field, P_##field},
static const param_row params_rows[] = {GEN_PARAMS_ROWS(PARAM_ROW)};

const gen_block gen_params_block = {
    .name = "Params",
    .instance = "params",
    .rule = GEN_STD430,
    .storage = "readonly buffer",
    .binding = RS_BINDING_PARAMS,
    .members = params_members,
    .n_members = N_PARAMS,
};

char *gen_params_glsl(void)
{
    return gen_block_glsl(&gen_params_block);
}

cJSON *gen_params_fields_json(void)
{
    cJSON *fields = cJSON_CreateArray();
    for (int i = 0; i < N_PARAMS; i++) {
        cJSON *f = cJSON_CreateObject();
        cJSON_AddStringToObject(f, "name", params_members[i].name);
        cJSON_AddStringToObject(f, "type", params_members[i].type);
        cJSON_AddNumberToObject(f, "offset", gen_block_offset(&gen_params_block, i));
        cJSON_AddNumberToObject(f, "count", params_members[i].count);
        cJSON_AddItemToArray(fields, f);
    }
    return fields;
}

static void put_u32(uint8_t *p, uint32_t x)
{
    p[0] = (uint8_t)x;
    p[1] = (uint8_t)(x >> 8);
    p[2] = (uint8_t)(x >> 16);
    p[3] = (uint8_t)(x >> 24);
}

static void put_f(uint8_t *p, float f)
{
    uint32_t u;
    memcpy(&u, &f, sizeof u);
    put_u32(p, u);
}

/* Array rows: element k's COMPS floats at the start of its stride; the
 * rest of each element and the elements past N stay zero. */
static void put_row(uint8_t *blob, int i, param_value val)
{
    const gen_block *pb = &gen_params_block;
    uint8_t *p = blob + gen_block_offset(pb, i);
    if (params_members[i].count == 1) {
        if (!strcmp(params_members[i].type, "int"))
            put_u32(p, (uint32_t)val.i);
        else
            put_f(p, val.f);
        return;
    }
    int stride = gen_block_stride(pb, i);
    for (int k = 0; k < val.n && k < params_members[i].count; k++)
        for (int c = 0; c < val.comps; c++)
            put_f(p + stride * k + 4 * c, val.a[k * val.comps + c]);
}

uint8_t *gen_params_blob(const rs_variant *v, const rs_bake *b)
{
    assert(gen_block_size(&gen_params_block) == GEN_PARAMS_SIZE);
    uint8_t *blob = rs_calloc(GEN_PARAMS_SIZE, 1);
    for (int i = 0; i < N_PARAMS; i++)
        put_row(blob, i, params_rows[i].get(v, b));
    return blob;
}

/* Spec mode: the module's defaults are those of the default variant, not
 * of the one being generated, so every variant of one shape shares its
 * SPIR-V bytes and only the constants differ. The counts come from the
 * variant, as rs_bake_build makes them (generated sets of N points). */
static param_value spec_default(const param_row *r)
{
    rs_variant dv;
    rs_variant_defaults(&dv);
    rs_bake db;
    memset(&db, 0, sizeof db);
    db.rsm.n = dv.rsm_samples;
    db.pcss.n = dv.pcss_samples;
    db.blocker.n = dv.pcss_blocker_samples;
    db.kernel_n = dv.ssao_kernel;
    db.noise_m = dv.ssao_noise;
    return r->get(&dv, &db);
}

char *gen_params_subst(const char *name, gen_param_mode mode, int const_arrays, const rs_variant *v,
                       const rs_bake *b)
{
    for (int i = 0; i < N_PARAMS; i++) {
        const param_row *r = &params_rows[i];
        if (strcmp(name, r->placeholder))
            continue;
        int scalar = params_members[i].count == 1;
        return r->decl(r, mode, const_arrays,
                       mode == GEN_PARAM_SPEC && scalar ? spec_default(r) : r->get(v, b));
    }
    return NULL;
}

/* The GLSL name a scalar row's constant gets (see the decl_* functions). */
static void spec_name(const param_row *r, char *buf, size_t cap)
{
    size_t n = strlen(r->placeholder);
    if (r->decl == decl_switch)
        snprintf(buf, cap, "%.*s_ON", (int)(n - strlen("_SWITCH")), r->placeholder);
    else if (r->decl == decl_pcss)
        snprintf(buf, cap, "PCSS_MODE");
    else
        snprintf(buf, cap, "%s", r->placeholder);
}

cJSON *gen_params_constants_json(const rs_variant *v, const rs_bake *b)
{
    cJSON *arr = cJSON_CreateArray();
    for (int i = 0; i < N_PARAMS; i++) {
        const param_row *r = &params_rows[i];
        if (params_members[i].count != 1)
            continue;
        param_value val = r->get(v, b);
        char name[64], t[32];
        spec_name(r, name, sizeof name);
        cJSON *e = cJSON_CreateObject();
        cJSON_AddNumberToObject(e, "id", i);
        int is_float = !strcmp(params_members[i].type, "float");
        const char *type = r->decl == decl_switch ? "bool" : is_float ? "float" : "int";
        cJSON_AddStringToObject(e, "type", type);
        cJSON_AddStringToObject(e, "name", name);
        if (r->decl == decl_switch)
            cJSON_AddBoolToObject(e, "value", val.i != 0);
        else if (is_float)
            cJSON_AddItemToObject(e, "value", cJSON_CreateRaw(rs_fmt_float(t, val.f)));
        else
            cJSON_AddNumberToObject(e, "value", val.i);
        cJSON_AddItemToArray(arr, e);
    }
    return arr;
}
