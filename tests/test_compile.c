/* test_compile.c — every pass specializes, compiles and validates for the
 * three targets (GL GLSL, Vulkan SPIR-V, GL SPIR-V) over a variant matrix;
 * the manifest reads back (rt_manifest_load) with the right passes, formats,
 * inputs, sets and code; tampering and version mismatches are caught. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "bake.h"
#include "compile.h"
#include "frame.h"
#include "gen_manifest.h"
#include "manifest.h"
#include "spirv_check.h"
#include "util.h"
#include "variant.h"

static char tdir[1024];
static char tmp_root[256];
static gen_pass_table table; /* templates/passes.ini */

static int setup(void **state)
{
    (void)state;
    const char *root = getenv("ROOT");
    snprintf(tdir, sizeof tdir, "%s/templates", root ? root : ".");
    snprintf(tmp_root, sizeof tmp_root, "/tmp/rsmc-test-compile.XXXXXX");
    if (!mkdtemp(tmp_root))
        return -1;
    gen_compile_init();
    return gen_pass_table_load(tdir, "templates", &table) == RS_OK ? 0 : -1;
}

static int teardown(void **state)
{
    (void)state;
    rs_remove_tree(tmp_root);
    return 0;
}

/* Generates V into a fresh folder NAME under tmp_root; returns its path. */
static char *gen_into(const char *name, const rs_variant *v, const gen_options *o, char key[17])
{
    rs_bake b;
    memset(&b, 0, sizeof b);
    assert_int_equal(rs_bake_build(v, &b), RS_OK);
    assert_int_equal(gen_variant_key(o, v, &b, key), RS_OK);
    char *dir = rs_path_join(tmp_root, name);
    rs_remove_tree(dir);
    assert_int_equal(rs_mkdir_p(dir), RS_OK);
    int rc = gen_write_variant(o, v, &b, key, dir);
    rs_bake_free(&b);
    assert_int_equal(rc, RS_OK);
    return dir;
}

/* Does the SPIR-V module hold an OpConstant (float) with these bits? */
static int spv_has_float_constant(const uint32_t *w, size_t n, float f)
{
    uint32_t bits;
    memcpy(&bits, &f, sizeof bits);
    for (size_t i = 5; i < n;) {
        uint32_t op = w[i] & 0xffff, len = w[i] >> 16;
        if (len == 0)
            break;
        if (op == 43 /* OpConstant */ && len == 4 && w[i + 3] == bits)
            return 1;
        i += len;
    }
    return 0;
}

static void check_manifest(const char *dir, const rs_variant *v, const gen_options *o, const char *key)
{
    rt_manifest m;
    assert_int_equal(rt_manifest_load(dir, &m), RS_OK);
    assert_string_equal(m.variant_key, key);
    assert_string_equal(m.generator_version, RS_VERSION);
    assert_int_equal(m.dynamic, o->dynamic);
    /* the manifest carries the pass table's rows of its variant (row
     * conditions resolved), in its order */
    gen_pass_table *sel = rs_malloc(sizeof *sel);
    assert_int_equal(gen_pass_table_select(&table, v, sel), RS_OK);
    assert_int_equal(m.n_passes, sel->n_passes);
    for (int i = 0; i < m.n_passes; i++) {
        assert_string_equal(m.passes[i].name, sel->passes[i].name);
        assert_int_equal(rt_manifest_pass(&m, sel->passes[i].name), i);
        assert_int_equal(m.passes[i].draw, sel->passes[i].draw);
        assert_int_equal(m.passes[i].n_outputs, sel->passes[i].n_outputs);
        assert_int_equal(m.passes[i].n_inputs, sel->passes[i].n_inputs);
        assert_non_null(m.passes[i].vert.glsl);
        assert_non_null(m.passes[i].frag.glsl);
        assert_true(m.passes[i].vert.spv_vk_words > 5 && m.passes[i].frag.spv_gl_words > 5);
        assert_int_equal(m.passes[i].vert.spv_vk[0], 0x07230203);
        assert_int_equal(m.passes[i].frag.spv_gl[0], 0x07230203);
        assert_int_equal(
            rs_spirv_validate(RS_SPV_VULKAN_1_1, m.passes[i].frag.spv_vk, m.passes[i].frag.spv_vk_words, NULL),
            RS_OK);
        assert_int_equal(
            rs_spirv_validate(RS_SPV_OPENGL_4_5, m.passes[i].frag.spv_gl, m.passes[i].frag.spv_gl_words, NULL),
            RS_OK);
        assert_int_equal(m.passes[i].uses_params, o->dynamic && m.passes[i].draw == RT_DRAW_FULLSCREEN);
        assert_non_null(strstr(m.passes[i].frag.glsl, key));
        if (o->glsl410) {
            assert_non_null(m.passes[i].frag.glsl410);
            assert_non_null(strstr(m.passes[i].frag.glsl410, "#version 410 core"));
        } else {
            assert_null(m.passes[i].frag.glsl410);
        }
    }
    free(sel);
    /* the bundled table's passes: formats and inputs as docs/manifest.md */
    int irsm = rt_manifest_pass(&m, "rsm"), igb = rt_manifest_pass(&m, "gbuffer"),
        issao = rt_manifest_pass(&m, "ssao"), iblur = rt_manifest_pass(&m, "blur"),
        ili = rt_manifest_pass(&m, "lighting");
    assert_true(irsm >= 0 && igb >= 0 && issao >= 0 && iblur >= 0 && ili >= 0);
    /* fullscreen vertex shader: gl_VertexID for GL */
    assert_non_null(strstr(m.passes[issao].vert.glsl, "gl_VertexID"));
    const rt_pass_desc *rsm = &m.passes[irsm], *gb = &m.passes[igb], *li = &m.passes[ili];
    assert_int_equal(rsm->draw, RT_DRAW_SCENE_LIGHT);
    assert_int_equal(rsm->size, RT_SIZE_RSM);
    assert_int_equal(gb->draw, RT_DRAW_SCENE_CAMERA);
    assert_int_equal(rsm->n_outputs, 4);
    assert_int_equal(gb->n_outputs, 6);
    assert_int_equal(rsm->outputs[0].format, RT_FMT_RGBA32F);
    assert_int_equal(rsm->outputs[3].format, RT_FMT_D32F);
    assert_true(rsm->outputs[3].clear[0] == 1.0f);
    assert_int_equal(rt_manifest_attachment(gb, "emissive"), 4);
    assert_int_equal(gb->outputs[3].format, RT_FMT_RGBA32F);
    assert_int_equal(m.passes[issao].outputs[0].format, RT_FMT_R16F);
    assert_true(m.passes[issao].outputs[0].clear[0] == 1.0f);
    assert_int_equal(li->outputs[0].format, RT_FMT_RGBA16F);
    assert_int_equal(li->n_inputs, 12);
    assert_int_equal(li->inputs[0].binding, 4);
    assert_int_equal(li->inputs[10].binding, 14);
    assert_int_equal(li->inputs[10].pass, iblur);
    /* the coarse E_ind comes last (binding 15), from the indirect pass */
    assert_int_equal(li->inputs[11].binding, 15);
    assert_int_equal(li->inputs[11].pass, rt_manifest_pass(&m, "indirect"));
    assert_int_equal(li->inputs[9].pass, irsm);
    assert_int_equal(li->inputs[9].attachment, 3);
    assert_string_equal(li->inputs[6].sampler, "rsm_position");
    assert_int_equal(m.passes[iblur].inputs[0].pass, issao);
    /* sets and parameters came back exactly */
    rs_bake b;
    memset(&b, 0, sizeof b);
    assert_int_equal(rs_bake_build(v, &b), RS_OK);
    assert_int_equal(m.sets.rsm.n, b.rsm.n);
    assert_memory_equal(m.sets.rsm.xy, b.rsm.xy, 2 * sizeof(float) * (size_t)b.rsm.n);
    assert_memory_equal(m.sets.rsm.w, b.rsm.w, sizeof(float) * (size_t)b.rsm.n);
    assert_memory_equal(m.sets.blocker.xy, b.blocker.xy, 2 * sizeof(float) * (size_t)b.blocker.n);
    assert_int_equal(m.sets.kernel_n, b.kernel_n);
    assert_memory_equal(m.sets.kernel, b.kernel, 3 * sizeof(float) * (size_t)b.kernel_n);
    assert_memory_equal(m.sets.noise, b.noise, 2 * sizeof(float) * (size_t)(b.noise_m * b.noise_m));
    assert_int_equal(m.params.rsm_samples, v->rsm_samples);
    assert_true(m.params.rsm_radius == v->rsm_radius);
    assert_int_equal(m.params.pcss_mode, v->pcss_mode);
    if (o->dynamic) {
        assert_int_equal(m.params_blob_size, GEN_PARAMS_SIZE);
        uint8_t *want = gen_params_blob(v, &b);
        assert_memory_equal(m.params_blob, want, GEN_PARAMS_SIZE);
        free(want);
        int32_t n;
        memcpy(&n, (uint8_t *)m.params_blob + 4, 4);
        assert_int_equal(n, b.rsm.n);
        float x;
        memcpy(&x, (uint8_t *)m.params_blob + 6224, 4);
        assert_true(x == b.rsm.xy[0]);
    } else {
        assert_null(m.params_blob);
        /* baked literals reach the module bit for bit (unoptimized build) */
        if (!o->optimize && v->rsm_enabled) {
            for (int i = 0; i < 2 * b.rsm.n; i++)
                assert_true(spv_has_float_constant(li->frag.spv_vk, li->frag.spv_vk_words, b.rsm.xy[i]));
        }
    }
    rs_bake_free(&b);
    rt_manifest_free(&m);
}

typedef struct matrix_case {
    const char *name;
    const char *sets[8];
    int dynamic, glsl410, optimize;
} matrix_case;

static const matrix_case cases[] = {
    {"seed", {NULL}, 0, 0, 0},
    {"min",
     {"rsm.samples=1", "pcss.samples=1", "pcss.blocker_samples=1", "ssao.kernel=1", "ssao.noise=1",
      "blur.size=1"},
     0,
     0,
     0},
    {"max",
     {"rsm.samples=1024", "pcss.samples=1024", "pcss.blocker_samples=1024", "ssao.kernel=256",
      "ssao.noise=16", "blur.size=15"},
     0,
     0,
     0},
    {"rsm_off", {"rsm.enabled=false"}, 0, 0, 0},
    {"ssao_off", {"ssao.enabled=false"}, 0, 0, 0},
    {"pcf", {"pcss.mode=pcf"}, 0, 0, 0},
    {"hard", {"pcss.mode=hard"}, 0, 0, 0},
    {"off", {"pcss.mode=off"}, 0, 0, 0},
    {"uniform", {"rsm.weighting=uniform"}, 0, 0, 0},
    {"glsl410", {"rsm.samples=64"}, 0, 1, 0},
    {"optimized", {"rsm.samples=64", "pcss.mode=pcf"}, 0, 0, 1},
    {"dynamic", {NULL}, 1, 0, 0},
    {"dynamic_max", {"rsm.samples=1024", "ssao.kernel=256", "ssao.noise=16"}, 1, 0, 0},
};

static void test_matrix(void **state)
{
    (void)state;
    for (size_t c = 0; c < RS_COUNT(cases); c++) {
        rs_variant v;
        rs_variant_defaults(&v);
        for (int i = 0; cases[c].sets[i]; i++)
            assert_int_equal(rs_variant_set_kv(&v, cases[c].sets[i], "--set"), RS_OK);
        assert_int_equal(rs_variant_validate(&v), RS_OK);
        gen_options o = {.passes = &table,
                         .template_dir = tdir,
                         .display = "templates",
                         .dynamic = cases[c].dynamic,
                         .glsl410 = cases[c].glsl410,
                         .optimize = cases[c].optimize};
        char key[17];
        double t0 = rs_now();
        char *dir = gen_into(cases[c].name, &v, &o, key);
        printf("# %-12s %s %.2fs\n", cases[c].name, key, rs_now() - t0);
        check_manifest(dir, &v, &o, key);
        if (cases[c].glsl410) {
            char *p = rs_path_join(dir, "glsl410/lighting.frag");
            char *t = rs_read_file(p, NULL);
            assert_non_null(t);
            assert_non_null(strstr(t, "#version 410 core"));
            assert_null(strstr(t, "binding"));
            free(t);
            free(p);
        }
        free(dir);
    }
}

static void test_keys_and_determinism(void **state)
{
    (void)state;
    rs_variant v;
    rs_variant_defaults(&v);
    gen_options o = {.passes = &table,
                         .template_dir = tdir, .display = "templates"};
    char k1[17], k2[17], k3[17], k4[17];
    char *d1 = gen_into("det1", &v, &o, k1);
    char *d2 = gen_into("det2", &v, &o, k2);
    assert_string_equal(k1, k2);
    const char *files[] = {"manifest.json", "glsl/lighting.frag", "spv/vk/ssao.frag.spv",
                           "spv/gl/rsm.vert.spv"};
    for (size_t i = 0; i < RS_COUNT(files); i++) {
        char *p1 = rs_path_join(d1, files[i]), *p2 = rs_path_join(d2, files[i]);
        size_t n1, n2;
        char *a = rs_read_file(p1, &n1), *b = rs_read_file(p2, &n2);
        assert_non_null(a);
        assert_non_null(b);
        assert_int_equal(n1, n2);
        assert_memory_equal(a, b, n1);
        free(a);
        free(b);
        free(p1);
        free(p2);
    }
    /* mode and parameters change the key */
    rs_bake b;
    memset(&b, 0, sizeof b);
    assert_int_equal(rs_bake_build(&v, &b), RS_OK);
    o.dynamic = 1;
    assert_int_equal(gen_variant_key(&o, &v, &b, k3), RS_OK);
    assert_string_not_equal(k1, k3);
    o.dynamic = 0;
    v.ssao_bias = 0.03f;
    assert_int_equal(gen_variant_key(&o, &v, &b, k4), RS_OK);
    assert_string_not_equal(k1, k4);
    rs_bake_free(&b);
    free(d1);
    free(d2);
}

static void test_tamper_and_version(void **state)
{
    (void)state;
    rs_variant v;
    rs_variant_defaults(&v);
    gen_options o = {.passes = &table,
                         .template_dir = tdir, .display = "templates"};
    char key[17];
    char *dir = gen_into("tamper", &v, &o, key);
    rt_manifest m;
    /* flip one byte of a SPIR-V module */
    char *p = rs_path_join(dir, "spv/vk/ssao.frag.spv");
    size_t n;
    char *data = rs_read_file(p, &n);
    data[n - 1] ^= 1;
    assert_int_equal(rs_write_file_atomic(p, data, n), RS_OK);
    rs_error_reset();
    assert_int_equal(rt_manifest_load(dir, &m), RS_ERR);
    data[n - 1] ^= 1;
    assert_int_equal(rs_write_file_atomic(p, data, n), RS_OK);
    rs_error_reset();
    assert_int_equal(rt_manifest_load(dir, &m), RS_OK);
    rt_manifest_free(&m);
    free(data);
    free(p);
    /* another generator version */
    p = rs_path_join(dir, "manifest.json");
    char *text = rs_read_file(p, &n);
    char *at = strstr(text, "\"generator_version\":\t\"" RS_VERSION "\"");
    assert_non_null(at);
    at = strstr(at, RS_VERSION);
    at[0] = '9';
    assert_int_equal(rs_write_file_atomic(p, text, n), RS_OK);
    rs_error_reset();
    assert_int_equal(rt_manifest_load(dir, &m), RS_ERR);
    rs_error_reset();
    free(text);
    free(p);
    free(dir);
}

/* The SPIR-V form of a baked point set NAME (docs/PERF.md §8, "Which SPIR-V
 * form"): a Private OpVariable, written by exactly one OpStore, in the first
 * block of the entry point (before any branch, so the driver initializes it
 * once per invocation with full vector stores) or by its OpVariable
 * initializer (the same machine code), and no Function-storage
 * pointer to its array type anywhere (glslang's per-lookup copy of a `const`
 * array, or a copy made inside a called function, would need one).
 * Returns NULL when it holds, else what is wrong. */
static const char *spv_baked_array_form(const uint32_t *w, size_t n, const char *name)
{
    uint32_t id = 0, entry = 0, ptr_type = 0, arr_type = 0, has_init = 0;
    for (size_t i = 5; i < n && w[i] >> 16; i += w[i] >> 16) {
        uint32_t op = w[i] & 0xffff;
        if (op == 5 /* OpName */ && !strcmp((const char *)&w[i + 2], name))
            id = w[i + 1];
        if (op == 15 /* OpEntryPoint */)
            entry = w[i + 2];
    }
    if (!id)
        return "no variable of that name (a `const` array has none: glslang copies it per lookup)";
    for (size_t i = 5; i < n && w[i] >> 16; i += w[i] >> 16)
        if ((w[i] & 0xffff) == 59 /* OpVariable */ && w[i + 2] == id) {
            if (w[i + 3] != 6 /* Private */)
                return "not a Private OpVariable";
            ptr_type = w[i + 1];
            has_init = (w[i] >> 16) == 5;
        }
    if (!ptr_type)
        return "no OpVariable";
    for (size_t i = 5; i < n && w[i] >> 16; i += w[i] >> 16)
        if ((w[i] & 0xffff) == 32 /* OpTypePointer */ && w[i + 1] == ptr_type)
            arr_type = w[i + 3];
    int stores = 0, in_entry = 0, first_block = 0, branched = 0;
    for (size_t i = 5; i < n && w[i] >> 16; i += w[i] >> 16) {
        uint32_t op = w[i] & 0xffff;
        if (op == 32 && w[i + 2] == 7 /* Function */ && w[i + 3] == arr_type)
            return "a Function-storage pointer to its array type (a per-lookup or per-call copy)";
        if (op == 54 /* OpFunction */)
            in_entry = w[i + 2] == entry, branched = 0;
        /* merges, branches, returns, kill (246-255), not OpLabel (248) */
        if (in_entry && op >= 246 && op <= 255 && op != 248)
            branched = 1;
        if (op == 62 /* OpStore */ && w[i + 1] == id) {
            stores++;
            first_block += in_entry && !branched;
        }
    }
    if (has_init && stores == 0) /* the same code in lavapipe (§8) */
        return NULL;
    if (stores != 1)
        return "not written by exactly one OpStore";
    if (first_block != 1)
        return "its OpStore is not in the entry point's first block";
    return NULL;
}

/* Baked SPIR-V keeps the form measured fastest on lavapipe and GL SPIR-V
 * (docs/PERF.md §8); the GL GLSL keeps `const` arrays (Mesa moves those to
 * uniform storage). A regression to `const` (per-lookup copies, 10x slower)
 * or to a copy inside the using function fails here. */
static void test_baked_array_form(void **state)
{
    (void)state;
    rs_variant v;
    rs_variant_defaults(&v);
    gen_options o = {.passes = &table, .template_dir = tdir, .display = "templates"};
    char key[17];
    char *dir = gen_into("array_form", &v, &o, key);
    rt_manifest m;
    assert_int_equal(rt_manifest_load(dir, &m), RS_OK);
    static const struct {
        const char *pass, *names[4];
    } want[] = {{"lighting", {"RSM_POINTS", "RSM_WEIGHTS", "PCSS_POINTS", "BLOCKER_POINTS"}},
                {"ssao", {"SSAO_KERNEL", "SSAO_NOISE"}}};
    for (size_t p = 0; p < sizeof want / sizeof want[0]; p++) {
        int i = rt_manifest_pass(&m, want[p].pass);
        assert_true(i >= 0);
        for (int k = 0; k < 4 && want[p].names[k]; k++) {
            const char *name = want[p].names[k], *why;
            why = spv_baked_array_form(m.passes[i].frag.spv_vk, m.passes[i].frag.spv_vk_words, name);
            if (why)
                fail_msg("spv/vk %s: %s: %s", want[p].pass, name, why);
            why = spv_baked_array_form(m.passes[i].frag.spv_gl, m.passes[i].frag.spv_gl_words, name);
            if (why)
                fail_msg("spv/gl %s: %s: %s", want[p].pass, name, why);
            const char *type = "vec2";
            if (!strcmp(name, "SSAO_KERNEL"))
                type = "vec4";
            if (!strcmp(name, "RSM_WEIGHTS"))
                type = "float";
            char *decl = rs_sprintf("const %s %s[", type, name);
            if (!strstr(m.passes[i].frag.glsl, decl))
                fail_msg("glsl %s: no \"%s\"", want[p].pass, decl);
            free(decl);
        }
    }
    rt_manifest_free(&m);
    free(dir);
}

/* -O runs the optimizer: a different, smaller module that still validates. */
static void test_optimize(void **state)
{
    (void)state;
    rs_variant v;
    rs_variant_defaults(&v);
    gen_options o = {.passes = &table,
                         .template_dir = tdir, .display = "templates"};
    char k1[17], k2[17];
    char *d1 = gen_into("plain", &v, &o, k1);
    o.optimize = 1;
    char *d2 = gen_into("opt", &v, &o, k2);
    assert_string_not_equal(k1, k2);
    rt_manifest a, b;
    assert_int_equal(rt_manifest_load(d1, &a), RS_OK);
    assert_int_equal(rt_manifest_load(d2, &b), RS_OK);
    for (int i = 0; i < 5; i++) {
        assert_true(b.passes[i].frag.spv_vk_words < a.passes[i].frag.spv_vk_words);
        assert_true(b.passes[i].frag.spv_gl_words < a.passes[i].frag.spv_gl_words);
    }
    rt_manifest_free(&a);
    rt_manifest_free(&b);
    free(d1);
    free(d2);
}

static void test_formats(void **state)
{
    (void)state;
    rt_format f;
    for (int i = 0; i < RT_FMT_COUNT; i++) {
        assert_int_equal(rt_format_from_name(rt_format_name((rt_format)i), &f), RS_OK);
        assert_int_equal(f, i);
    }
    assert_int_equal(rt_format_from_name("rgb8", &f), RS_ERR);
    assert_int_equal(rt_format_bytes(RT_FMT_RGBA16F), 8);
    assert_int_equal(rt_format_channels(RT_FMT_R16F), 1);
    assert_true(rt_format_is_depth(RT_FMT_D32F));
    assert_false(rt_format_is_depth(RT_FMT_R32F));
}

/* ---- block tables (gen/layout.c, src/frame_layout.h) ---------------------- */

/* The C structs the runtime fills are the tables' std140 layouts, and the
 * Vulkan push-constant Material block (std430) lays out the same. */
static void test_block_tables_match_c(void **state)
{
    (void)state;
    const gen_block *blocks[2] = {&gen_frame_block, &gen_material_block};
    const size_t sizes[2] = {sizeof(rs_frame_ubo), sizeof(rs_material_ubo)};
    for (int k = 0; k < 2; k++) {
        const gen_block *b = blocks[k];
        assert_int_equal(gen_block_size(b), (int)sizes[k]);
        for (int i = 0; i < b->n_members; i++) {
            assert_int_equal(gen_block_offset(b, i), (int)b->members[i].c_offset);
            assert_int_equal(gen_block_member_size(b, i), (int)b->members[i].c_size);
        }
    }
    assert_int_equal(gen_frame_block.n_members, 11);
    assert_int_equal(gen_block_offset(&gen_frame_block, 9), 336);
    assert_int_equal(gen_block_offset(&gen_frame_block, 10), 352); /* rsm_texel_to_world, a mat4 */
    gen_block m430 = gen_material_block;
    m430.rule = GEN_STD430;
    for (int i = 0; i < m430.n_members; i++)
        assert_int_equal(gen_block_offset(&m430, i), gen_block_offset(&gen_material_block, i));
    assert_int_equal(gen_block_size(&gen_params_block), GEN_PARAMS_SIZE);
}

/* The std140 / std430 rules themselves, on a block made for them: std140
 * rounds arrays of scalars and vec2 up to a vec4 stride, std430 does not. */
static void test_layout_rules(void **state)
{
    (void)state;
    const gen_block_member m[4] = {
        {"a", "float", 1, ""}, {"v", "vec2", 3, ""}, {"f", "float", 2, ""}, {"s", "int", 1, ""}};
    gen_block b = {"T", "t", GEN_STD430, "uniform", 0, 0, m, 4};
    assert_int_equal(gen_block_offset(&b, 1), 8);
    assert_int_equal(gen_block_stride(&b, 1), 8);
    assert_int_equal(gen_block_offset(&b, 2), 32);
    assert_int_equal(gen_block_offset(&b, 3), 40);
    assert_int_equal(gen_block_size(&b), 48); /* end 44, rounded up to the vec2 alignment 8 */
    b.rule = GEN_STD140;
    assert_int_equal(gen_block_offset(&b, 1), 16);
    assert_int_equal(gen_block_stride(&b, 1), 16);
    assert_int_equal(gen_block_offset(&b, 2), 64);
    assert_int_equal(gen_block_stride(&b, 2), 16);
    assert_int_equal(gen_block_offset(&b, 3), 96);
    assert_int_equal(gen_block_size(&b), 112);
}

typedef struct spv_block {
    uint32_t id;         /* the struct type named NAME */
    uint32_t offset[32]; /* per member, from OpMemberDecorate Offset */
    uint32_t stride[32]; /* per member: its array type's ArrayStride, 0 if none */
    int n;
} spv_block;

/* Finds the block type NAME in a module and its members' Offset and
 * ArrayStride decorations, the layout glslang computed. */
static int spv_find_block(const uint32_t *w, size_t n, const char *name, spv_block *out)
{
    memset(out, 0, sizeof *out);
    for (size_t i = 5; i < n && w[i] >> 16;) {
        if ((w[i] & 0xffff) == 5 /* OpName */ && !strcmp((const char *)&w[i + 2], name))
            out->id = w[i + 1];
        i += w[i] >> 16;
    }
    uint32_t types[32] = {0};
    for (size_t i = 5; out->id && i < n && w[i] >> 16;) {
        uint32_t op = w[i] & 0xffff, len = w[i] >> 16;
        if (op == 72 /* OpMemberDecorate */ && w[i + 1] == out->id && w[i + 3] == 35 /* Offset */ &&
            w[i + 2] < 32) {
            out->offset[w[i + 2]] = w[i + 4];
            if ((int)w[i + 2] + 1 > out->n)
                out->n = (int)w[i + 2] + 1;
        }
        if (op == 30 /* OpTypeStruct */ && w[i + 1] == out->id)
            for (uint32_t k = 0; k + 2 < len && k < 32; k++)
                types[k] = w[i + 2 + k];
        i += len;
    }
    for (size_t i = 5; out->id && i < n && w[i] >> 16;) {
        if ((w[i] & 0xffff) == 71 /* OpDecorate */ && w[i + 2] == 6 /* ArrayStride */)
            for (int k = 0; k < out->n; k++)
                if (types[k] == w[i + 1])
                    out->stride[k] = w[i + 3];
        i += w[i] >> 16;
    }
    return out->id != 0;
}

static void check_block_spv(const uint32_t *w, size_t n, const gen_block *b)
{
    spv_block sb;
    assert_true(spv_find_block(w, n, b->name, &sb));
    assert_int_equal(sb.n, b->n_members);
    for (int i = 0; i < b->n_members; i++) {
        assert_int_equal(sb.offset[i], gen_block_offset(b, i));
        if (b->members[i].count > 1)
            assert_int_equal(sb.stride[i], gen_block_stride(b, i));
    }
}

/* The generated block texts compile, and glslang gives every member the
 * offset (and every array the stride) the tables computed: GL SPIR-V
 * (Material std140) and Vulkan SPIR-V (Material push constants). */
static void test_block_offsets_glslang(void **state)
{
    (void)state;
    char *frame = gen_block_glsl(&gen_frame_block);
    char *mat = gen_block_glsl(&gen_material_block);
    char *params = gen_params_glsl();
    char *src = rs_sprintf("#version 450 core\n%s\n%s\n%s\nlayout(location = 0) out vec4 o;\n"
                           "void main() { o = frame.eye + material.kd + vec4(params.rsm_radius); }\n",
                           frame, mat, params);
    gen_target targets[2] = {GEN_TARGET_GL_SPV, GEN_TARGET_VK_SPV};
    for (int t = 0; t < 2; t++) {
        uint32_t *w = NULL;
        size_t n = 0;
        gen_compile_desc cd = {.source = src, .stage = GEN_STAGE_FRAG, .target = targets[t]};
        assert_int_equal(gen_compile(&cd, &w, &n), RS_OK);
        check_block_spv(w, n, &gen_frame_block);
        check_block_spv(w, n, &gen_material_block);
        check_block_spv(w, n, &gen_params_block);
        free(w);
    }
    free(src);
    free(frame);
    free(mat);
    free(params);
}

/* Spec mode: the text keeps the default variant's values (one module for
 * every variant), the manifest's constants carry the variant's, and the
 * runtime passes a module only the ids it declares. */
static void test_spec_rows(void **state)
{
    (void)state;
    rs_variant v;
    rs_variant_defaults(&v);
    v.rsm_radius = 0.125f;
    v.rsm_enabled = 0;
    v.rsm_samples = 64;
    rs_bake b;
    memset(&b, 0, sizeof b);
    assert_int_equal(rs_bake_build(&v, &b), RS_OK);
    char *t = gen_params_subst("RSM_RADIUS", GEN_PARAM_SPEC, 0, &v, &b);
    assert_string_equal(t, "layout(constant_id = 9) const float RSM_RADIUS = 0.09;");
    free(t);
    t = gen_params_subst("RSM_SAMPLES", GEN_PARAM_SPEC, 0, &v, &b);
    assert_string_equal(t, "layout(constant_id = 1) const int RSM_SAMPLES = 151;");
    free(t);
    t = gen_params_subst("RSM_SWITCH", GEN_PARAM_SPEC, 0, &v, &b);
    assert_string_equal(t, "#define RSM_ENABLED 1\nlayout(constant_id = 0) const bool RSM_ON = true;");
    free(t);
    t = gen_params_subst("RSM_POINTS", GEN_PARAM_SPEC, 0, &v, &b);
    assert_string_equal(t, "#define RSM_POINTS params.rsm_points");
    free(t);

    cJSON *c = gen_params_constants_json(&v, &b);
    char *txt = cJSON_PrintUnformatted(c);
    assert_non_null(strstr(txt, "{\"id\":0,\"type\":\"bool\",\"name\":\"RSM_ON\",\"value\":false}"));
    assert_non_null(strstr(txt, "{\"id\":1,\"type\":\"int\",\"name\":\"RSM_SAMPLES\",\"value\":64}"));
    assert_non_null(strstr(txt, "{\"id\":9,\"type\":\"float\",\"name\":\"RSM_RADIUS\",\"value\":0.125}"));
    assert_null(strstr(txt, "RSM_POINTS")); /* arrays stay in the Params buffer */
    free(txt);
    cJSON_Delete(c);
    rs_bake_free(&b);

    /* a module declaring ids 1 and 9 gets exactly those two, with their bits */
    const char *src = "#version 450 core\nlayout(constant_id = 1) const int N = 3;\n"
                      "layout(constant_id = 9) const float R = 0.5;\nlayout(location = 0) out vec4 o;\n"
                      "void main() { float s = 0.0; for (int i = 0; i < N; ++i) s += R; o = vec4(s); }\n";
    gen_compile_desc cd = {.source = src, .stage = GEN_STAGE_FRAG, .target = GEN_TARGET_VK_SPV};
    uint32_t *w = NULL;
    size_t n = 0;
    assert_int_equal(gen_compile(&cd, &w, &n), RS_OK);
    rt_manifest *m = calloc(1, sizeof *m);
    float r = 0.125f;
    m->n_constants = 3;
    m->constants[0] = (rt_spec_constant){.id = 0, .type = RT_CONST_BOOL, .bits = 1};
    m->constants[1] = (rt_spec_constant){.id = 1, .type = RT_CONST_INT, .bits = 64};
    m->constants[2] = (rt_spec_constant){.id = 9, .type = RT_CONST_FLOAT};
    memcpy(&m->constants[2].bits, &r, 4);
    uint32_t ids[RT_MAX_CONSTANTS], vals[RT_MAX_CONSTANTS];
    assert_int_equal(rt_spec_for_module(m, w, n, ids, vals), 2);
    assert_int_equal(ids[0], 1);
    assert_int_equal(vals[0], 64);
    assert_int_equal(ids[1], 9);
    assert_memory_equal(&vals[1], &r, 4);
    free(m);
    free(w);
}

/* One row gives the baked constant, the dynamic read and the bytes. */
static void test_params_rows(void **state)
{
    (void)state;
    rs_variant v;
    rs_variant_defaults(&v);
    v.rsm_radius = 0.125f;
    v.blur_size = 6;
    v.rsm_enabled = 0;
    rs_bake b;
    memset(&b, 0, sizeof b);
    assert_int_equal(rs_bake_build(&v, &b), RS_OK);
    char *t = gen_params_subst("RSM_RADIUS", 0, 1, &v, &b);
    assert_string_equal(t, "const float RSM_RADIUS = 0.125;");
    free(t);
    t = gen_params_subst("RSM_RADIUS", 1, 1, &v, &b);
    assert_string_equal(t, "#define RSM_RADIUS (params.rsm_radius)");
    free(t);
    t = gen_params_subst("BLUR_SIZE", 0, 1, &v, &b);
    assert_string_equal(t, "const int BLUR_SIZE = 6;");
    free(t);
    t = gen_params_subst("RSM_SWITCH", 0, 1, &v, &b);
    assert_string_equal(t, "#define RSM_ENABLED 0\n#define RSM_ON true");
    free(t);
    t = gen_params_subst("SSAO_SWITCH", 1, 1, &v, &b);
    assert_string_equal(t, "#define SSAO_ENABLED 1\n#define SSAO_ON (params.ssao_enabled != 0)");
    free(t);
    t = gen_params_subst("SSAO_NOISE", 1, 0, &v, &b);
    assert_string_equal(t, "#define SSAO_NOISE params.ssao_noise_v");
    free(t);
    t = gen_params_subst("RSM_WEIGHTS", 0, 0, &v, &b); /* SPIR-V: a global, not const */
    assert_true(!strncmp(t, "float RSM_WEIGHTS[151] = float[](", 33));
    free(t);
    assert_null(gen_params_subst("SSAO_DIV", 0, 1, &v, &b));
    assert_null(gen_params_subst("NO_SUCH", 1, 1, &v, &b));

    /* the blob: each value at its table offset, the kernel's w and the
     * tails past the counts zero */
    const gen_block *pb = &gen_params_block;
    uint8_t *blob = gen_params_blob(&v, &b);
    int32_t i32;
    float f;
    for (int i = 0; i < pb->n_members; i++) {
        const char *nm = pb->members[i].name;
        int off = gen_block_offset(pb, i);
        if (!strcmp(nm, "rsm_radius")) {
            memcpy(&f, blob + off, 4);
            assert_true(f == 0.125f);
        } else if (!strcmp(nm, "blur_size")) {
            memcpy(&i32, blob + off, 4);
            assert_int_equal(i32, 6);
        } else if (!strcmp(nm, "ssao_kernel_v")) {
            memcpy(&f, blob + off + 16 + 8, 4); /* k_1.z */
            assert_true(f == b.kernel[3 + 2]);
            memcpy(&f, blob + off + 16 + 12, 4); /* k_1.w */
            assert_true(f == 0.0f);
        } else if (!strcmp(nm, "rsm_weights")) {
            memcpy(&f, blob + off + 4 * (b.rsm.n - 1), 4);
            assert_true(f == b.rsm.w[b.rsm.n - 1]);
            memcpy(&f, blob + off + 4 * b.rsm.n, 4);
            assert_true(f == 0.0f);
        }
    }
    free(blob);
    rs_bake_free(&b);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_block_tables_match_c),
        cmocka_unit_test(test_layout_rules),
        cmocka_unit_test(test_block_offsets_glslang),
        cmocka_unit_test(test_params_rows),
        cmocka_unit_test(test_spec_rows),
        cmocka_unit_test(test_formats),
        cmocka_unit_test(test_keys_and_determinism),
        cmocka_unit_test(test_tamper_and_version),
        cmocka_unit_test(test_optimize),
        cmocka_unit_test(test_baked_array_form),
        cmocka_unit_test(test_matrix),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
