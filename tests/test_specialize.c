/* test_specialize.c — placeholder substitution, includes, line map, errors
 * naming template:line, float literals that round-trip, GLSL 4.10 stripping. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "bake.h"
#include "compile.h"
#include "gen_manifest.h"
#include "specialize.h"
#include "util.h"
#include "variant.h"

/* Captures stderr (rs_error output) into a buffer. */
static char errbuf[4096];
static int saved_fd = -1;
static FILE *capture;

static void capture_begin(void)
{
    fflush(stderr);
    saved_fd = dup(2);
    capture = tmpfile();
    assert_non_null(capture);
    dup2(fileno(capture), 2);
    rs_error_reset();
}

static const char *capture_end(void)
{
    fflush(stderr);
    dup2(saved_fd, 2);
    close(saved_fd);
    rewind(capture);
    size_t n = fread(errbuf, 1, sizeof errbuf - 1, capture);
    errbuf[n] = 0;
    fclose(capture);
    rs_error_reset();
    return errbuf;
}

static const gen_source common = {"common.glsl", "// common\nfloat common_fn() { return @ONE@; }\n"};

static void test_substitution_and_line_map(void **state)
{
    (void)state;
    gen_source src[2] = {
        {"t.frag",
         "#version 450 core\n#include \"common.glsl\"\nconst int N = @COUNT@;\n@ARRAY@\nvoid main() {}\n"},
        common,
    };
    gen_subst subst[3] = {
        {"COUNT", "7"}, {"ARRAY", "const float A[2] = float[](\n    1.0,\n    2.0);"}, {"ONE", "1.0"}};
    gen_spec_desc d = {.template_name = "t.frag",
                       .sources = src,
                       .n_sources = 2,
                       .subst = subst,
                       .n_subst = 3,
                       .variant_key = "0123456789abcdef"};
    gen_spec_out o;
    assert_int_equal(gen_specialize(&d, &o), RS_OK);
    /* header comment names template, key and version, then #version */
    assert_non_null(strstr(o.text, "templates/t.frag"));
    assert_non_null(strstr(o.text, "0123456789abcdef"));
    assert_non_null(strstr(o.text, RS_VERSION));
    assert_true(strncmp(o.text, "//", 2) == 0);
    assert_non_null(strstr(o.text, "\n#version 450 core\n"));
    assert_non_null(strstr(o.text, "const int N = 7;"));
    assert_non_null(strstr(o.text, "return 1.0;"));
    assert_null(strchr(o.text, '@'));
    /* lines: header, version, common x2, N, array x3, main */
    assert_int_equal(o.n_lines, 9);
    char buf[128];
    gen_spec_origin(&o, 2, buf, sizeof buf);
    assert_string_equal(buf, "templates/t.frag:1");
    gen_spec_origin(&o, 4, buf, sizeof buf);
    assert_string_equal(buf, "templates/common.glsl:2");
    gen_spec_origin(&o, 5, buf, sizeof buf);
    assert_string_equal(buf, "templates/t.frag:3");
    gen_spec_origin(&o, 8, buf, sizeof buf); /* third line of the expanded array */
    assert_string_equal(buf, "templates/t.frag:4");
    gen_spec_origin(&o, 9, buf, sizeof buf);
    assert_string_equal(buf, "templates/t.frag:5");
    gen_spec_out_free(&o);
}

static void test_unknown_placeholder(void **state)
{
    (void)state;
    gen_source src[2] = {{"x.frag", "#version 450 core\n\nfloat a = @KNOWN@;\nfloat b = @FOO@;\n"}, common};
    gen_subst subst[1] = {{"KNOWN", "1.0"}};
    gen_spec_desc d = {
        .template_name = "x.frag", .sources = src, .n_sources = 2, .subst = subst, .n_subst = 1};
    gen_spec_out o;
    capture_begin();
    int rc = gen_specialize(&d, &o);
    const char *err = capture_end();
    assert_int_equal(rc, RS_ERR);
    assert_string_equal(err, "rsmc: templates/x.frag:4: unknown placeholder @FOO@\n");
    assert_null(o.text);

    /* inside an included file: that file's name and line */
    gen_source src2[2] = {{"y.frag", "#version 450 core\n#include \"common.glsl\"\n"}, common};
    d.template_name = "y.frag";
    d.sources = src2;
    d.n_subst = 0;
    capture_begin();
    rc = gen_specialize(&d, &o);
    err = capture_end();
    assert_int_equal(rc, RS_ERR);
    assert_string_equal(err, "rsmc: templates/common.glsl:2: unknown placeholder @ONE@\n");
}

static void test_unused_placeholder(void **state)
{
    (void)state;
    gen_source src[1] = {{"u.frag", "#version 450 core\nfloat a = @A@;\n"}};
    gen_subst subst[2] = {{"A", "1.0"}, {"B", "2.0"}};
    gen_spec_desc d = {.template_name = "u.frag",
                       .display = "tpl",
                       .sources = src,
                       .n_sources = 1,
                       .subst = subst,
                       .n_subst = 2};
    gen_spec_out o;
    capture_begin();
    int rc = gen_specialize(&d, &o);
    const char *err = capture_end();
    assert_int_equal(rc, RS_ERR);
    assert_non_null(strstr(err, "tpl/u.frag:1: placeholder @B@ supplied but not used"));
}

/* Shared placeholders (the Frame / Material blocks of common.glsl) are
 * substituted in the template and in the files it includes, and may go
 * unused; a pass's own placeholder inside an include is substituted too. */
static void test_shared_placeholders_in_includes(void **state)
{
    (void)state;
    gen_source src[2] = {
        {"s.frag", "#version 450 core\n#include \"common.glsl\"\nvoid main() {}\n"},
        {"common.glsl", "@BLOCK@\nfloat common_fn() { return @ONE@; }\n"},
    };
    gen_subst subst[1] = {{"ONE", "1.0"}};
    gen_subst shared[2] = {{"BLOCK", "uniform B {\n    vec4 x;\n} b;"}, {"UNUSED", "never"}};
    gen_spec_desc d = {.template_name = "s.frag",
                       .sources = src,
                       .n_sources = 2,
                       .subst = subst,
                       .n_subst = 1,
                       .shared = shared,
                       .n_shared = 2};
    gen_spec_out o;
    assert_int_equal(gen_specialize(&d, &o), RS_OK);
    assert_non_null(strstr(o.text, "\nuniform B {\n    vec4 x;\n} b;\nfloat common_fn() { return 1.0; }\n"));
    assert_null(strstr(o.text, "never"));
    assert_null(strchr(o.text, '@'));
    /* the block's lines map to the placeholder's line in common.glsl */
    char buf[128];
    gen_spec_origin(&o, 5, buf, sizeof buf);
    assert_string_equal(buf, "templates/common.glsl:1");
    gen_spec_out_free(&o);

    /* a pass placeholder of the same name wins over the shared one */
    gen_subst own[2] = {{"ONE", "1.0"}, {"BLOCK", "// own"}};
    d.subst = own;
    d.n_subst = 2;
    assert_int_equal(gen_specialize(&d, &o), RS_OK);
    assert_non_null(strstr(o.text, "\n// own\n"));
    gen_spec_out_free(&o);

    /* without the shared list the include's placeholder is unknown */
    d.n_shared = 0;
    d.subst = subst;
    d.n_subst = 1;
    capture_begin();
    int rc = gen_specialize(&d, &o);
    const char *err = capture_end();
    assert_int_equal(rc, RS_ERR);
    assert_string_equal(err, "rsmc: templates/common.glsl:1: unknown placeholder @BLOCK@\n");
}

/* The real templates: common.glsl gets the Frame block from the table and
 * the Material block (inside its #if USES_MATERIAL) with the Vulkan
 * push-constant variant. */
static void test_common_blocks_from_table(void **state)
{
    (void)state;
    const char *root = getenv("ROOT");
    char tdir[1024];
    snprintf(tdir, sizeof tdir, "%s/templates", root ? root : ".");
    int n_shared = 0;
    const gen_subst *shared = gen_layout_shared_subst(&n_shared);
    assert_int_equal(n_shared, 2);
    assert_string_equal(shared[0].name, "FRAME_BLOCK");
    assert_string_equal(shared[1].name, "MATERIAL_BLOCK");
    gen_subst subst[1] = {{"SCENE_MATRIX", "frame.view_proj"}};
    gen_spec_desc d = {.template_name = "scene.vert",
                       .template_dir = tdir,
                       .subst = subst,
                       .n_subst = 1,
                       .shared = shared,
                       .n_shared = n_shared};
    gen_spec_out o;
    assert_int_equal(gen_specialize(&d, &o), RS_OK);
    assert_non_null(
        strstr(o.text, "layout(std140, binding = 0) uniform Frame {\n    mat4 view;               //   0\n"));
    assert_non_null(
        strstr(o.text, "    ivec4 screen;            // 336 x = width, y = height, z = rsm size\n"
                       "    mat4 rsm_texel_to_world; // 352 world of (texel x, texel y, light z, 1)\n} frame;\n"));
    assert_non_null(strstr(o.text, "#ifdef VULKAN\nlayout(push_constant, std430) uniform Material {\n#else\n"
                                   "layout(std140, binding = 1) uniform Material {\n#endif\n    vec4 kd;"));
    assert_null(strchr(o.text, '@'));
    gen_spec_out_free(&o);
}

static void test_missing_include(void **state)
{
    (void)state;
    gen_source src[1] = {{"m.frag", "#version 450 core\n\n#include \"nope.glsl\"\n"}};
    gen_spec_desc d = {.template_name = "m.frag", .sources = src, .n_sources = 1};
    gen_spec_out o;
    capture_begin();
    int rc = gen_specialize(&d, &o);
    const char *err = capture_end();
    assert_int_equal(rc, RS_ERR);
    assert_string_equal(err, "rsmc: templates/m.frag:3: cannot include \"nope.glsl\"\n");
}

static void test_strip_bindings_410(void **state)
{
    (void)state;
    gen_source src[1] = {
        {"s.frag", "#version 450 core\n"
                   "layout(std140, binding = 0) uniform Frame { vec4 a; } frame;\n"
                   "layout(binding = 4) uniform sampler2D tex;\n"
                   "layout(set = 0, binding=5) uniform sampler2D tex2;\n"
                   "layout(location = 0) out vec4 color;\n"
                   "void main() { color = frame.a + texture(tex, vec2(0)) + texture(tex2, vec2(0)); }\n"}};
    gen_spec_desc d = {.template_name = "s.frag", .sources = src, .n_sources = 1, .glsl_version = 410};
    gen_spec_out o;
    assert_int_equal(gen_specialize(&d, &o), RS_OK);
    assert_non_null(strstr(o.text, "\n#version 410 core\n"));
    assert_null(strstr(o.text, "binding"));
    assert_null(strstr(o.text, "set ="));
    assert_non_null(strstr(o.text, "layout(std140) uniform Frame"));
    assert_non_null(strstr(o.text, "\nuniform sampler2D tex;"));
    assert_non_null(strstr(o.text, "\nuniform sampler2D tex2;"));
    assert_non_null(strstr(o.text, "layout(location = 0) out vec4 color;"));
    assert_int_equal(o.n_lines, 7);
    /* and glslang accepts it as GLSL 4.10 */
    gen_compile_desc cd = {.source = o.text,
                           .map = &o,
                           .stage = GEN_STAGE_FRAG,
                           .target = GEN_TARGET_GL_GLSL,
                           .glsl_version = 410,
                           .variant_key = "k"};
    assert_int_equal(gen_compile(&cd, NULL, NULL), RS_OK);
    gen_spec_out_free(&o);
}

/* Every literal of a baked array parses back (strtof) to the exact float. */
static void test_float_literals_round_trip(void **state)
{
    (void)state;
    rs_variant v;
    rs_variant_defaults(&v);
    rs_bake b;
    memset(&b, 0, sizeof b);
    assert_int_equal(rs_bake_build(&v, &b), RS_OK);
    gen_options o = {.template_dir = "templates"};
    char *text = gen_subst_value("RSM_POINTS", NULL, GEN_TARGET_GL_GLSL, &o, &v, &b);
    assert_non_null(text);
    assert_non_null(strstr(text, "const vec2 RSM_POINTS[151] = vec2[]("));
    const char *p = strstr(text, "vec2[](") + 7;
    int count = 0;
    while ((p = strstr(p, "vec2(")) != NULL) {
        p += 5;
        char *end;
        float x = strtof(p, &end);
        assert_true(*end == ',');
        float y = strtof(end + 1, &end);
        assert_true(*end == ')');
        assert_true(count < b.rsm.n);
        assert_memory_equal(&x, &b.rsm.xy[2 * count], sizeof x);
        assert_memory_equal(&y, &b.rsm.xy[2 * count + 1], sizeof y);
        count++;
        p = end;
    }
    assert_int_equal(count, 151);
    free(text);

    /* weights, and awkward values */
    text = gen_subst_value("RSM_WEIGHTS", NULL, GEN_TARGET_GL_GLSL, &o, &v, &b);
    p = strstr(text, "float[](") + 8;
    for (int i = 0; i < b.rsm.n; i++) {
        char *end;
        while (*p == ' ' || *p == '\n' || *p == ',')
            p++;
        float w = strtof(p, &end);
        assert_memory_equal(&w, &b.rsm.w[i], sizeof w);
        p = end;
    }
    free(text);
    v.ssao_radius = 1e-7f;
    text = gen_subst_value("SSAO_RADIUS", NULL, GEN_TARGET_GL_GLSL, &o, &v, &b);
    float r = strtof(strchr(text, '=') + 1, NULL);
    assert_memory_equal(&r, &v.ssao_radius, sizeof r);
    free(text);
    /* dynamic mode reads the value from the Params buffer instead */
    o.dynamic = 1;
    text = gen_subst_value("SSAO_RADIUS", NULL, GEN_TARGET_GL_GLSL, &o, &v, &b);
    assert_string_equal(text, "#define SSAO_RADIUS (params.ssao_radius)");
    free(text);
    rs_bake_free(&b);
}

static void test_vertex_id_per_target(void **state)
{
    (void)state;
    rs_variant v;
    rs_variant_defaults(&v);
    rs_bake b;
    memset(&b, 0, sizeof b);
    gen_options o = {0};
    char *vk = gen_subst_value("VERTEX_ID", NULL, GEN_TARGET_VK_SPV, &o, &v, &b);
    char *gl = gen_subst_value("VERTEX_ID", NULL, GEN_TARGET_GL_SPV, &o, &v, &b);
    assert_string_equal(vk, "gl_VertexIndex");
    assert_string_equal(gl, "gl_VertexID");
    free(vk);
    free(gl);
    assert_null(gen_subst_value("NOT_A_NAME", NULL, GEN_TARGET_GL_GLSL, &o, &v, &b));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_substitution_and_line_map),
        cmocka_unit_test(test_unknown_placeholder),
        cmocka_unit_test(test_unused_placeholder),
        cmocka_unit_test(test_missing_include),
        cmocka_unit_test(test_strip_bindings_410),
        cmocka_unit_test(test_float_literals_round_trip),
        cmocka_unit_test(test_vertex_id_per_target),
        cmocka_unit_test(test_shared_placeholders_in_includes),
        cmocka_unit_test(test_common_blocks_from_table),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
