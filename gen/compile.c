/* compile.c — glslang + SPIRV-Tools (see compile.h). */
#include "compile.h"

#include <assert.h>
#include <glslang/Include/glslang_c_interface.h>
#include <glslang/Public/resource_limits_c.h>
#include <pthread.h>
#include <stdio.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#include "spirv_check.h"
#include "util.h"

static pthread_once_t g_once = PTHREAD_ONCE_INIT;

static void init_once(void)
{
    glslang_initialize_process();
}

void gen_compile_init(void)
{
    pthread_once(&g_once, init_once);
}

static const char *target_name(gen_target t)
{
    switch (t) {
    case GEN_TARGET_GL_GLSL:
        return "gl";
    case GEN_TARGET_VK_SPV:
        return "vk";
    default:
        return "gl-spirv";
    }
}

/* Reports the first error of a glslang log, its line mapped to the template. */
static void report_log(const gen_compile_desc *d, const char *log, const char *what)
{
    const char *e = log ? strstr(log, "ERROR: ") : NULL;
    const char *key = d->variant_key ? d->variant_key : "";
    if (!e) {
        char origin[512] = "shader";
        if (d->map)
            gen_spec_origin(d->map, 0, origin, sizeof origin);
        rs_error("%s: %s failed for %s (variant %s)", origin, what, target_name(d->target), key);
        return;
    }
    e += 7;
    const char *eol = strchr(e, '\n');
    int len = (int)(eol ? (size_t)(eol - e) : strlen(e));
    /* "0:LINE: message" */
    int src = -1, line = -1, used = 0;
    char origin[512] = "shader";
    if (sscanf(e, "%d:%d:%n", &src, &line, &used) == 2 && used > 0) {
        if (d->map)
            gen_spec_origin(d->map, line, origin, sizeof origin);
        else
            snprintf(origin, sizeof origin, "shader:%d", line);
        e += used;
        len -= used;
        while (len > 0 && *e == ' ') {
            e++;
            len--;
        }
    } else if (d->map) {
        gen_spec_origin(d->map, 0, origin, sizeof origin);
    }
    while (len > 0 && (e[len - 1] == ' ' || e[len - 1] == '\r'))
        len--;
    rs_error("%s: %.*s (variant %s)", origin, len, e, key);
}

/* The validator's environment for a SPIR-V target. */
static rs_spv_env spv_env(gen_target t)
{
    return t == GEN_TARGET_VK_SPV ? RS_SPV_VULKAN_1_1 : RS_SPV_OPENGL_4_5;
}

int gen_compile(const gen_compile_desc *d, uint32_t **words, size_t *n_words)
{
    gen_compile_init();
    if (words)
        *words = NULL;
    if (n_words)
        *n_words = 0;
    glslang_input_t in = {
        .language = GLSLANG_SOURCE_GLSL,
        .stage = d->stage == GEN_STAGE_VERT ? GLSLANG_STAGE_VERTEX : GLSLANG_STAGE_FRAGMENT,
        .code = d->source,
        .default_version = d->glsl_version ? d->glsl_version : 450,
        .default_profile = GLSLANG_CORE_PROFILE,
        .force_default_version_and_profile = 0,
        .forward_compatible = 0,
        .resource = glslang_default_resource(),
    };
    int msgs = GLSLANG_MSG_DEFAULT_BIT;
    switch (d->target) {
    case GEN_TARGET_GL_GLSL:
        in.client = GLSLANG_CLIENT_NONE;
        in.target_language = GLSLANG_TARGET_NONE;
        break;
    case GEN_TARGET_VK_SPV:
        in.client = GLSLANG_CLIENT_VULKAN;
        in.client_version = GLSLANG_TARGET_VULKAN_1_1;
        in.target_language = GLSLANG_TARGET_SPV;
        in.target_language_version = GLSLANG_TARGET_SPV_1_3;
        msgs |= GLSLANG_MSG_SPV_RULES_BIT | GLSLANG_MSG_VULKAN_RULES_BIT;
        break;
    case GEN_TARGET_GL_SPV:
        in.client = GLSLANG_CLIENT_OPENGL;
        in.client_version = GLSLANG_TARGET_OPENGL_450;
        in.target_language = GLSLANG_TARGET_SPV;
        in.target_language_version = GLSLANG_TARGET_SPV_1_0;
        msgs |= GLSLANG_MSG_SPV_RULES_BIT;
        break;
    }
    in.messages = (glslang_messages_t)msgs;

    int rc = RS_ERR;
    glslang_program_t *prog = NULL;
    glslang_shader_t *sh = glslang_shader_create(&in);
    if (!sh) {
        rs_error("glslang: cannot create shader (variant %s)", d->variant_key ? d->variant_key : "");
        return RS_ERR;
    }
    if (!glslang_shader_preprocess(sh, &in)) {
        report_log(d, glslang_shader_get_info_log(sh), "preprocessing");
        goto done;
    }
    if (!glslang_shader_parse(sh, &in)) {
        report_log(d, glslang_shader_get_info_log(sh), "parsing");
        goto done;
    }
    prog = glslang_program_create();
    glslang_program_add_shader(prog, sh);
    if (!glslang_program_link(prog, msgs)) {
        report_log(d, glslang_program_get_info_log(prog), "linking");
        goto done;
    }
    if (d->target == GEN_TARGET_GL_GLSL) {
        rc = RS_OK;
        goto done;
    }
    /* glslang 12 runs its SPIRV-Tools pipeline (dead-branch and dead-code
     * elimination, local load/store, scalar replacement, redundancy
     * elimination) only when optimize_size is set. */
    glslang_spv_options_t opt = {
        .disable_optimizer = d->optimize ? false : true,
        .optimize_size = d->optimize ? true : false,
        .validate = false,
    };
    glslang_program_SPIRV_generate_with_options(prog, in.stage, &opt);
    size_t n = glslang_program_SPIRV_get_size(prog);
    if (n == 0) {
        report_log(d, glslang_program_SPIRV_get_messages(prog), "SPIR-V generation");
        goto done;
    }
    uint32_t *w = rs_malloc(n * sizeof *w);
    glslang_program_SPIRV_get(prog, w);
    char *msg = NULL;
    if (rs_spirv_validate(spv_env(d->target), w, n, &msg) != RS_OK) {
        char origin[512] = "shader";
        if (d->map)
            gen_spec_origin(d->map, 0, origin, sizeof origin);
        rs_error("%s: spirv-val (%s): %s (variant %s)", origin, target_name(d->target), msg,
                 d->variant_key ? d->variant_key : "");
        free(msg);
        free(w);
        goto done;
    }
    if (words)
        *words = w;
    else
        free(w);
    if (n_words)
        *n_words = n;
    rc = RS_OK;
done:
    if (prog)
        glslang_program_delete(prog);
    glslang_shader_delete(sh);
    return rc;
}

/* ---- placeholder values --------------------------------------------------- */

#include "frame.h"
#include "gen_manifest.h"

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
 * its own text (target GEN_TARGET_GL_SPV), not from the GL GLSL one, so it
 * gets the globals too (docs/PERF.md: gl-spirv lighting 10x slower before). */
static char *const_array(gen_target target, const char *type, int width, const char *name, const float *a,
                         int n, int comps)
{
    rs_buf b = {0};
    rs_buf_printf(&b, "%s%s %s[%d] = %s[](", target == GEN_TARGET_GL_GLSL ? "const " : "", type, name, n,
                  type);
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

static char *count_decl(int dynamic, const char *name, const char *field, int n)
{
    return dynamic ? rs_sprintf("#define %s (params.%s)", name, field)
                   : rs_sprintf("const int %s = %d;", name, n);
}

static char *float_decl(int dynamic, const char *name, const char *field, float f)
{
    char t[32];
    return dynamic ? rs_sprintf("#define %s (params.%s)", name, field)
                   : rs_sprintf("const float %s = %s;", name, rs_fmt_float(t, f));
}

static char *switch_decl(int dynamic, const char *name, const char *field, int on)
{
    return dynamic ? rs_sprintf("#define %s_ENABLED 1\n#define %s_ON (params.%s != 0)", name, name, field)
                   : rs_sprintf("#define %s_ENABLED %d\n#define %s_ON true", name, on ? 1 : 0, name);
}

static char *io_decl(int pass, int inputs)
{
    const gen_pass_info *pi = &gen_passes[pass];
    rs_buf b = {0};
    if (inputs) {
        for (int i = 0; i < pi->n_inputs; i++)
            rs_buf_printf(&b, "%slayout(binding = %d) uniform sampler2D %s;", i ? "\n" : "",
                          RS_BINDING_FIRST_INPUT + i, pi->inputs[i].sampler);
    } else {
        int loc = 0;
        for (int i = 0; i < pi->n_outputs; i++) {
            rt_format f = pi->outputs[i].format;
            if (rt_format_is_depth(f))
                continue;
            rs_buf_printf(&b, "%slayout(location = %d) out %s out_%s;", loc ? "\n" : "", loc,
                          rt_format_channels(f) == 1 ? "float" : "vec4", pi->outputs[i].name);
            loc++;
        }
    }
    if (!b.data)
        return rs_strdup("");
    return b.data;
}

char *gen_subst_value(const char *name, int pass, gen_target target, const gen_options *o,
                      const rs_variant *v, const rs_bake *b)
{
    int dyn = o->dynamic;
    const gen_pass_info *pi = &gen_passes[pass];
    if (!strcmp(name, "SCENE_MATRIX"))
        return rs_strdup(pi->draw == RT_DRAW_SCENE_LIGHT ? "frame.light_view_proj" : "frame.view_proj");
    if (!strcmp(name, "VERTEX_ID"))
        return rs_strdup(target == GEN_TARGET_VK_SPV ? "gl_VertexIndex" : "gl_VertexID");
    if (!strcmp(name, "INPUTS"))
        return io_decl(pass, 1);
    if (!strcmp(name, "OUTPUTS"))
        return io_decl(pass, 0);
    if (!strcmp(name, "PARAMS_BLOCK"))
        return rs_strdup(dyn ? gen_params_glsl() : "// baked variant: no Params buffer");
    if (!strcmp(name, "SSAO_SWITCH"))
        return switch_decl(dyn, "SSAO", "ssao_enabled", v->ssao_enabled);
    if (!strcmp(name, "RSM_SWITCH"))
        return switch_decl(dyn, "RSM", "rsm_enabled", v->rsm_enabled);
    if (!strcmp(name, "PCSS_SWITCH")) {
        if (dyn)
            return rs_strdup("#define PCSS_USE_PCSS 1\n#define PCSS_USE_PCF 1\n#define PCSS_USE_HARD 1\n"
                             "#define PCSS_MODE (params.pcss_mode)");
        int m = (int)v->pcss_mode;
        return rs_sprintf("#define PCSS_USE_PCSS %d\n#define PCSS_USE_PCF %d\n#define PCSS_USE_HARD %d\n"
                          "const int PCSS_MODE = %d; // 0 pcss, 1 pcf, 2 hard, 3 off",
                          m == RS_PCSS_PCSS, m == RS_PCSS_PCF, m == RS_PCSS_HARD, m);
    }
    if (!strcmp(name, "SSAO_KERNEL_SIZE"))
        return count_decl(dyn, name, "ssao_kernel", b->kernel_n);
    if (!strcmp(name, "SSAO_NOISE_SIZE"))
        return count_decl(dyn, name, "ssao_noise", b->noise_m);
    if (!strcmp(name, "BLUR_SIZE"))
        return count_decl(dyn, name, "blur_size", v->blur_size);
    if (!strcmp(name, "SSAO_DIV")) /* structural (the pass size), a constant in both modes */
        return v->ssao_scale == 0.5f    ? rs_strdup("const int SSAO_DIV = 2; // ssao.scale 0.5")
               : v->ssao_scale == 0.25f ? rs_strdup("const int SSAO_DIV = 4; // ssao.scale 0.25")
                                        : rs_strdup("const int SSAO_DIV = 1; // ssao.scale 1");
    if (!strcmp(name, "RSM_SAMPLES"))
        return count_decl(dyn, name, "rsm_samples", b->rsm.n);
    if (!strcmp(name, "PCSS_SAMPLES"))
        return count_decl(dyn, name, "pcss_samples", b->pcss.n);
    if (!strcmp(name, "BLOCKER_SAMPLES"))
        return count_decl(dyn, name, "pcss_blocker_samples", b->blocker.n);
    static const struct {
        const char *name, *field;
        size_t off;
    } floats[] = {
        {"SSAO_RADIUS", "ssao_radius", offsetof(rs_variant, ssao_radius)},
        {"SSAO_BIAS", "ssao_bias", offsetof(rs_variant, ssao_bias)},
        {"SSAO_POWER", "ssao_power", offsetof(rs_variant, ssao_power)},
        {"RSM_RADIUS", "rsm_radius", offsetof(rs_variant, rsm_radius)},
        {"RSM_INTENSITY", "rsm_intensity", offsetof(rs_variant, rsm_intensity)},
        {"RSM_MIN_DISTANCE", "rsm_min_distance", offsetof(rs_variant, rsm_min_distance)},
        {"PCSS_BIAS_MIN", "pcss_bias_min", offsetof(rs_variant, pcss_bias_min)},
        {"PCSS_BIAS_SLOPE", "pcss_bias_slope", offsetof(rs_variant, pcss_bias_slope)},
        {"PCSS_PCF_RADIUS", "pcss_pcf_radius", offsetof(rs_variant, pcss_pcf_radius)},
        {"LIGHTING_AMBIENT", "lighting_ambient", offsetof(rs_variant, lighting_ambient)},
    };
    for (size_t i = 0; i < RS_COUNT(floats); i++)
        if (!strcmp(name, floats[i].name)) {
            float f;
            memcpy(&f, (const char *)v + floats[i].off, sizeof f);
            return float_decl(dyn, name, floats[i].field, f);
        }
    if (!strcmp(name, "SSAO_KERNEL"))
        return dyn ? rs_strdup("#define SSAO_KERNEL params.ssao_kernel_v")
                   : const_array(target, "vec4", 4, "SSAO_KERNEL", b->kernel, b->kernel_n, 3);
    if (!strcmp(name, "SSAO_NOISE"))
        return dyn ? rs_strdup("#define SSAO_NOISE params.ssao_noise_v")
                   : const_array(target, "vec2", 2, "SSAO_NOISE", b->noise, b->noise_m * b->noise_m, 2);
    if (!strcmp(name, "RSM_POINTS"))
        return dyn ? rs_strdup("#define RSM_POINTS params.rsm_points")
                   : const_array(target, "vec2", 2, "RSM_POINTS", b->rsm.xy, b->rsm.n, 2);
    if (!strcmp(name, "RSM_WEIGHTS"))
        return dyn ? rs_strdup("#define RSM_WEIGHTS params.rsm_weights")
                   : const_array(target, "float", 1, "RSM_WEIGHTS", b->rsm.w, b->rsm.n, 1);
    if (!strcmp(name, "PCSS_POINTS"))
        return dyn ? rs_strdup("#define PCSS_POINTS params.pcss_points")
                   : const_array(target, "vec2", 2, "PCSS_POINTS", b->pcss.xy, b->pcss.n, 2);
    if (!strcmp(name, "BLOCKER_POINTS"))
        return dyn ? rs_strdup("#define BLOCKER_POINTS params.blocker_points")
                   : const_array(target, "vec2", 2, "BLOCKER_POINTS", b->blocker.xy, b->blocker.n, 2);
    return NULL;
}

/* ---- variant key ------------------------------------------------------------ */

static void hash_str(rs_hasher *h, const char *s)
{
    uint64_t n = strlen(s);
    rs_hasher_update(h, &n, sizeof n);
    rs_hasher_update(h, s, (size_t)n);
}

static void hash_floats(rs_hasher *h, const float *a, int n)
{
    uint64_t cnt = (uint64_t)(n > 0 ? n : 0);
    rs_hasher_update(h, &cnt, sizeof cnt);
    if (n > 0)
        rs_hasher_update(h, a, (size_t)n * sizeof *a);
}

int gen_variant_key(const gen_options *o, const rs_variant *v, const rs_bake *b, char key[17])
{
    rs_hasher *h = rs_hasher_create();
    hash_str(h, "rsmc-gen");
    hash_str(h, RS_VERSION);
    char opts[64];
    snprintf(opts, sizeof opts, "mode=%s glsl410=%d O=%d", o->dynamic ? "dynamic" : "baked",
             o->glsl410 ? 1 : 0, o->optimize ? 1 : 0);
    hash_str(h, opts);
    char *canon = rs_variant_canonical(v);
    hash_str(h, canon);
    free(canon);
    for (int i = 0; gen_template_files[i]; i++) {
        char *path = rs_path_join(o->template_dir, gen_template_files[i]);
        size_t len = 0;
        char *text = rs_read_file_quiet(path, &len);
        free(path);
        if (!text) {
            rs_error("%s/%s: cannot read template", o->display ? o->display : "templates",
                     gen_template_files[i]);
            rs_hasher_destroy(h);
            return RS_ERR;
        }
        hash_str(h, gen_template_files[i]);
        uint64_t n = len;
        rs_hasher_update(h, &n, sizeof n);
        rs_hasher_update(h, text, len);
        free(text);
    }
    const rs_pointset *sets[3] = {&b->rsm, &b->pcss, &b->blocker};
    for (int s = 0; s < 3; s++) {
        hash_floats(h, sets[s]->xy, 2 * sets[s]->n);
        hash_floats(h, sets[s]->w, sets[s]->n);
    }
    hash_floats(h, b->kernel, 3 * b->kernel_n);
    hash_floats(h, b->noise, 2 * b->noise_m * b->noise_m);
    rs_hex64(rs_hasher_digest(h), key);
    rs_hasher_destroy(h);
    return RS_OK;
}

/* ---- writing a variant ------------------------------------------------------- */

static void hex_of(const void *data, size_t len, char out[17])
{
    rs_hex64(rs_hash64(data, len, 0), out);
}

static int write_rel(const char *dir, const char *rel, const void *data, size_t len)
{
    char *path = rs_path_join(dir, rel);
    char *parent = rs_dirname(path);
    int rc = rs_mkdir_p(parent);
    if (rc == RS_OK)
        rc = rs_write_file_atomic(path, data, len);
    free(parent);
    free(path);
    return rc;
}

/* Specializes one stage for TARGET into OUT. */
static int specialize_stage(const gen_options *o, const rs_variant *v, const rs_bake *b, const char *key,
                            int pass, int stage, gen_target target, int version, gen_spec_out *out)
{
    const gen_pass_info *pi = &gen_passes[pass];
    const char *const *names = stage == 0 ? pi->vert_subst : pi->frag_subst;
    gen_subst subst[GEN_MAX_SUBST];
    int n = 0;
    for (; n < GEN_MAX_SUBST && names[n]; n++) {
        subst[n].name = names[n];
        subst[n].value = gen_subst_value(names[n], pass, target, o, v, b);
        assert(subst[n].value);
    }
    gen_spec_desc d = {
        .template_name = stage == 0 ? pi->vert_template : pi->frag_template,
        .template_dir = o->template_dir,
        .display = o->display,
        .subst = subst,
        .n_subst = n,
        .glsl_version = version,
        .variant_key = key,
        .generator_version = RS_VERSION,
    };
    int rc = gen_specialize(&d, out);
    for (int i = 0; i < n; i++)
        free((char *)subst[i].value);
    return rc;
}

static int compile_one(const gen_spec_out *so, int stage, gen_target target, int version,
                       const gen_options *o, const char *key, uint32_t **w, size_t *n)
{
    gen_compile_desc cd = {
        .source = so->text,
        .map = so,
        .stage = stage == 0 ? GEN_STAGE_VERT : GEN_STAGE_FRAG,
        .target = target,
        .glsl_version = version,
        .optimize = o->optimize,
        .variant_key = key,
    };
    return gen_compile(&cd, w, n);
}

static int write_stage(const gen_options *o, const rs_variant *v, const rs_bake *b, const char *key, int pass,
                       int stage, const char *dir, gen_stage_files *f)
{
    const gen_pass_info *pi = &gen_passes[pass];
    const char *ext = stage == 0 ? "vert" : "frag";
    f->template_name = stage == 0 ? pi->vert_template : pi->frag_template;
    snprintf(f->glsl, sizeof f->glsl, "glsl/%s.%s", pi->name, ext);
    snprintf(f->spv_vk, sizeof f->spv_vk, "spv/vk/%s.%s.spv", pi->name, ext);
    snprintf(f->spv_gl, sizeof f->spv_gl, "spv/gl/%s.%s.spv", pi->name, ext);
    if (o->glsl410)
        snprintf(f->glsl410, sizeof f->glsl410, "glsl410/%s.%s", pi->name, ext);

    gen_spec_out gl = {0}, vk = {0}, g410 = {0}, glspv = {0};
    uint32_t *wvk = NULL, *wgl = NULL;
    size_t nvk = 0, ngl = 0;
    int rc = specialize_stage(o, v, b, key, pass, stage, GEN_TARGET_GL_GLSL, 450, &gl);
    if (rc == RS_OK)
        rc = specialize_stage(o, v, b, key, pass, stage, GEN_TARGET_VK_SPV, 450, &vk);
    if (rc == RS_OK)
        rc = specialize_stage(o, v, b, key, pass, stage, GEN_TARGET_GL_SPV, 450, &glspv);
    if (rc == RS_OK && o->glsl410)
        rc = specialize_stage(o, v, b, key, pass, stage, GEN_TARGET_GL_GLSL, 410, &g410);
    if (rc == RS_OK)
        rc = compile_one(&gl, stage, GEN_TARGET_GL_GLSL, 450, o, key, NULL, NULL);
    if (rc == RS_OK && o->glsl410)
        rc = compile_one(&g410, stage, GEN_TARGET_GL_GLSL, 410, o, key, NULL, NULL);
    if (rc == RS_OK)
        rc = compile_one(&vk, stage, GEN_TARGET_VK_SPV, 450, o, key, &wvk, &nvk);
    if (rc == RS_OK)
        rc = compile_one(&glspv, stage, GEN_TARGET_GL_SPV, 450, o, key, &wgl, &ngl);
    if (rc == RS_OK) {
        hex_of(gl.text, gl.len, f->hash_glsl);
        hex_of(wvk, nvk * 4, f->hash_spv_vk);
        hex_of(wgl, ngl * 4, f->hash_spv_gl);
        rc = write_rel(dir, f->glsl, gl.text, gl.len);
    }
    if (rc == RS_OK)
        rc = write_rel(dir, f->spv_vk, wvk, nvk * 4);
    if (rc == RS_OK)
        rc = write_rel(dir, f->spv_gl, wgl, ngl * 4);
    if (rc == RS_OK && o->glsl410) {
        hex_of(g410.text, g410.len, f->hash_glsl410);
        rc = write_rel(dir, f->glsl410, g410.text, g410.len);
    }
    free(wvk);
    free(wgl);
    gen_spec_out_free(&gl);
    gen_spec_out_free(&vk);
    gen_spec_out_free(&g410);
    gen_spec_out_free(&glspv);
    return rc;
}

int gen_write_variant(const gen_options *o, const rs_variant *v, const rs_bake *b, const char *key,
                      const char *dir)
{
    if (o->dynamic && o->glsl410) {
        rs_error(
            "--glsl 410 with --mode dynamic: the Params storage buffer needs GLSL 4.30, want --mode baked");
        return RS_ERR;
    }
    gen_manifest_desc md = {
        .variant_key = key,
        .dynamic = o->dynamic,
        .glsl410 = o->glsl410,
        .optimize = o->optimize,
        .variant = v,
        .bake = b,
    };
    for (int p = 0; p < GEN_N_PASSES; p++)
        for (int s = 0; s < 2; s++)
            if (write_stage(o, v, b, key, p, s, dir, &md.stages[p][s]) != RS_OK)
                return RS_ERR;
    if (o->dynamic) {
        uint8_t *blob = gen_params_blob(v, b);
        hex_of(blob, GEN_PARAMS_SIZE, md.params_hash);
        int rc = write_rel(dir, "params.bin", blob, GEN_PARAMS_SIZE);
        free(blob);
        if (rc != RS_OK)
            return RS_ERR;
    }
    char *text = gen_manifest_text(&md);
    int rc = write_rel(dir, "manifest.json", text, strlen(text));
    free(text);
    return rc;
}
