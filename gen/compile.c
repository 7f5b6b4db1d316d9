/* compile.c — glslang + SPIRV-Tools (see compile.h). */
#include "compile.h"

#include <assert.h>
#include <dirent.h>
#include <errno.h>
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

/* ---- shared modules (spec mode) ------------------------------------------- */

typedef struct shared_module {
    uint64_t key;
    char *text;      /* the source less its first line: compared, so a hash collision cannot mix modules */
    uint32_t *words; /* NULL while one thread compiles it */
    size_t n;
    int failed; /* that compile failed: the next caller compiles (and reports) itself */
} shared_module;

static pthread_mutex_t shared_lock = PTHREAD_MUTEX_INITIALIZER;
static pthread_cond_t shared_done = PTHREAD_COND_INITIALIZER;
static shared_module *shared_mods;
static size_t n_shared_mods;

/* The source without its first line (the header comment naming the variant). */
static const char *body_of(const char *src)
{
    const char *nl = strchr(src, '\n');
    return !strncmp(src, "//", 2) && nl ? nl + 1 : src;
}

static uint64_t module_key(const gen_compile_desc *d, const char *body)
{
    int tag[4] = {(int)d->stage, (int)d->target, d->glsl_version, d->optimize};
    return rs_hash64(body, strlen(body), rs_hash64(tag, sizeof tag, 0));
}

/* The entry for KEY/BODY, or -1. Caller holds the lock. */
static long shared_find(uint64_t key, const char *body)
{
    for (size_t i = 0; i < n_shared_mods; i++)
        if (shared_mods[i].key == key && !strcmp(shared_mods[i].text, body))
            return (long)i;
    return -1;
}

/* Waits while another thread compiles entry I; the lock is held. Returns
 * a copy of its module, or NULL when that compile failed (entry reset so
 * this caller compiles it). */
static uint32_t *shared_wait(long i, size_t *n)
{
    while (!shared_mods[i].words && !shared_mods[i].failed)
        pthread_cond_wait(&shared_done, &shared_lock);
    if (shared_mods[i].failed) {
        shared_mods[i].failed = 0;
        return NULL;
    }
    *n = shared_mods[i].n;
    uint32_t *w = rs_malloc(*n * sizeof *w);
    memcpy(w, shared_mods[i].words, *n * sizeof *w);
    return w;
}

/* The on-disk form of a module: "rsmc-module 2 BODYLEN NWORDS HASH\n" (HASH:
 * XXH3 of what follows the line), the body text, then the words. */
#define MODULE_MAGIC "rsmc-module 2"

static char *module_path(const gen_compile_desc *d, uint64_t key)
{
    char hex[17];
    rs_hex64(key, hex);
    char *name = rs_sprintf("%s-%s.mod", hex, d->build_id ? d->build_id : "0");
    char *p = rs_path_join(d->module_cache, name);
    free(name);
    return p;
}

/* The cached module of KEY/BODY, or NULL: silent when there is none, one
 * warning line when the file is there but damaged (it is compiled again
 * and the file replaced). The hash stands for spirv-val here: the words
 * were validated when they were stored. */
static uint32_t *module_load(const gen_compile_desc *d, uint64_t key, const char *body, size_t *n)
{
    char *path = module_path(d, key);
    size_t len = 0;
    char *data = rs_read_file_quiet(path, &len);
    uint32_t *w = NULL;
    size_t blen = 0, nw = 0;
    unsigned long long h = 0;
    /* the header is the first line (a "\n" in a scanf format would also eat
     * the body's leading white space) */
    const char *nl = data ? memchr(data, '\n', len < 96 ? len : 96) : NULL;
    size_t head = nl ? (size_t)(nl - data) + 1 : 0;
    char extra;
    if (nl && sscanf(data, MODULE_MAGIC " %zu %zu %16llx%c", &blen, &nw, &h, &extra) == 4 && extra == '\n' &&
        nw > 0 && nw < ((size_t)1 << 26) && blen < len && head + blen + 4 * nw == len &&
        rs_hash64(data + head, len - head, 0) == h) {
        /* whole and as stored: a different text under this key is a hash
         * collision, not damage (compiled, silently) */
        if (blen == strlen(body) && !memcmp(data + head, body, blen)) {
            w = rs_malloc(nw * sizeof *w);
            memcpy(w, data + head + blen, nw * sizeof *w);
        }
    } else if (data) {
        rs_warn("gen: module cache file %s is damaged: compiling it again", path);
    }
    free(data);
    free(path);
    *n = w ? nw : 0;
    return w;
}

/* Best effort and silent (a read-only cache only costs the compile). Only
 * the thread that claimed the module in the table writes it. */
static void module_store(const gen_compile_desc *d, uint64_t key, const char *body, const uint32_t *w, size_t n)
{
    rs_buf b = {0};
    rs_buf_puts(&b, body);
    rs_buf_append(&b, (const char *)w, n * sizeof *w);
    rs_buf f = {0};
    rs_buf_printf(&f, MODULE_MAGIC " %zu %zu %016llx\n", strlen(body), n,
                  (unsigned long long)rs_hash64(b.data, b.len, 0));
    rs_buf_append(&f, b.data, b.len);
    char *path = module_path(d, key);
    rs_write_file_atomic_quiet(path, f.data, f.len);
    free(path);
    rs_buf_free(&b);
    rs_buf_free(&f);
}

/* gen_compile, or the module cache's copy when it holds this text. */
static int compile_or_load(const gen_compile_desc *d, uint64_t key, const char *body, uint32_t **words,
                           size_t *n_words)
{
    if (d->module_cache && (*words = module_load(d, key, body, n_words)))
        return RS_OK;
    int rc = gen_compile(d, words, n_words);
    if (rc == RS_OK && d->module_cache)
        module_store(d, key, body, *words, *n_words);
    return rc;
}

int gen_compile_shared(const gen_compile_desc *d, uint32_t **words, size_t *n_words)
{
    assert(d->target != GEN_TARGET_GL_GLSL && words && n_words);
    const char *body = body_of(d->source);
    uint64_t key = module_key(d, body);
    pthread_mutex_lock(&shared_lock);
    long i = shared_find(key, body);
    *words = i >= 0 ? shared_wait(i, n_words) : NULL;
    if (*words) {
        pthread_mutex_unlock(&shared_lock);
        return RS_OK;
    }
    /* claim the entry, so the other workers wait for this compile instead
     * of repeating it (a sweep's threads all start on the same passes) */
    if (i < 0) {
        shared_mods = rs_realloc(shared_mods, (n_shared_mods + 1) * sizeof *shared_mods);
        i = (long)n_shared_mods++;
        shared_mods[i] = (shared_module){.key = key, .text = rs_strdup(body)};
    }
    pthread_mutex_unlock(&shared_lock);
    int rc = compile_or_load(d, key, body, words, n_words);
    pthread_mutex_lock(&shared_lock);
    shared_module *e = &shared_mods[i];
    if (rc == RS_OK) {
        e->n = *n_words;
        e->words = rs_malloc(e->n * sizeof *e->words);
        memcpy(e->words, *words, e->n * sizeof *e->words);
    } else {
        e->failed = 1;
    }
    pthread_cond_broadcast(&shared_done);
    pthread_mutex_unlock(&shared_lock);
    return rc;
}

/* ---- placeholder values --------------------------------------------------- */

#include "frame.h"
#include "gen_manifest.h"

static char *io_decl(const gen_pass_info *pi, const gen_options *o, const rs_variant *v, int inputs)
{
    rs_buf b = {0};
    if (inputs) {
        for (int i = 0; i < pi->n_inputs; i++)
            rs_buf_printf(&b, "%slayout(binding = %d) uniform sampler2D %s;", i ? "\n" : "",
                          RS_BINDING_FIRST_INPUT + i, pi->inputs[i].sampler);
    } else {
        int loc = 0;
        for (int i = 0; i < pi->n_outputs; i++) {
            rt_format f = pi->outputs[i].format;
            if (gen_output_format(o->passes, &pi->outputs[i], v, &f) != RS_OK) {
                rs_buf_free(&b);
                return NULL;
            }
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

char *gen_subst_value(const char *name, const gen_pass_info *pi, gen_target target, const gen_options *o,
                      const rs_variant *v, const rs_bake *b)
{
    gen_param_mode mode = o->spec ? GEN_PARAM_SPEC : o->dynamic ? GEN_PARAM_DYNAMIC : GEN_PARAM_BAKED;
    if (!strcmp(name, "SCENE_MATRIX"))
        return rs_strdup(pi->draw == RT_DRAW_SCENE_LIGHT ? "frame.light_view_proj" : "frame.view_proj");
    if (!strcmp(name, "VERTEX_ID"))
        return rs_strdup(target == GEN_TARGET_VK_SPV ? "gl_VertexIndex" : "gl_VertexID");
    if (!strcmp(name, "INPUTS"))
        return io_decl(pi, o, v, 1);
    if (!strcmp(name, "OUTPUTS"))
        return io_decl(pi, o, v, 0);
    if (!strcmp(name, "PARAMS_BLOCK"))
        return mode != GEN_PARAM_BAKED ? gen_params_glsl() : rs_strdup("// baked variant: no Params buffer");
    char *param = gen_params_subst(name, mode, target == GEN_TARGET_GL_GLSL, v, b);
    if (param)
        return param;
    if (!strcmp(name, "SSAO_DIV")) /* structural (the pass size), a constant in both modes */
        return v->ssao_scale == 0.5f    ? rs_strdup("const int SSAO_DIV = 2; // ssao.scale 0.5")
               : v->ssao_scale == 0.25f ? rs_strdup("const int SSAO_DIV = 4; // ssao.scale 0.25")
                                        : rs_strdup("const int SSAO_DIV = 1; // ssao.scale 1");
    if (!strcmp(name, "RSM_DIV")) /* structural too: the indirect pass size, and lighting's path */
        return v->rsm_scale == 0.5f    ? rs_strdup("const int RSM_DIV = 2; // rsm.scale 0.5")
               : v->rsm_scale == 0.25f ? rs_strdup("const int RSM_DIV = 4; // rsm.scale 0.25")
                                       : rs_strdup("const int RSM_DIV = 1; // rsm.scale 1");
    if (!strcmp(name, "RSM_PACKED")) /* structural: the RSM layout the gather reads (a #define for #if) */
        return rs_strdup(v->att_rsm == RS_RSM_PACKED ? "#define RSM_PACKED 1 // attachments.rsm packed"
                                                     : "#define RSM_PACKED 0 // attachments.rsm separate");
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

static int cmp_str(const void *a, const void *b)
{
    return strcmp(*(char *const *)a, *(char *const *)b);
}

/* Every regular file of the template folder, sorted by name: the pass
 * table, every template it names and whatever those include. */
static int hash_template_folder(rs_hasher *h, const gen_options *o)
{
    const char *disp = o->display ? o->display : "templates";
    DIR *dir = opendir(o->template_dir);
    if (!dir) {
        rs_error("%s: cannot read the template folder: %s", disp, strerror(errno));
        return RS_ERR;
    }
    char **names = NULL;
    size_t n = 0;
    for (struct dirent *e; (e = readdir(dir));) {
        if (e->d_name[0] == '.')
            continue;
        names = rs_realloc(names, (n + 1) * sizeof *names);
        names[n++] = rs_strdup(e->d_name);
    }
    closedir(dir);
    qsort(names, n, sizeof *names, cmp_str);
    int rc = RS_OK;
    for (size_t i = 0; i < n; i++) {
        char *path = rs_path_join(o->template_dir, names[i]);
        size_t len = 0;
        char *text = rs_is_dir(path) ? NULL : rs_read_file_quiet(path, &len);
        int is_dir = rs_is_dir(path);
        free(path);
        if (!text && !is_dir && rc == RS_OK) {
            rs_error("%s/%s: cannot read template", disp, names[i]);
            rc = RS_ERR;
        }
        if (text) {
            hash_str(h, names[i]);
            uint64_t len64 = len;
            rs_hasher_update(h, &len64, sizeof len64);
            rs_hasher_update(h, text, len);
            free(text);
        }
        free(names[i]);
    }
    free(names);
    return rc;
}

/* The version, the options, the parameters and the template folder,
 * after the tag TAG. */
static int hash_inputs(rs_hasher *h, const char *tag, const gen_options *o, const rs_variant *v)
{
    hash_str(h, tag);
    hash_str(h, RS_VERSION);
    char opts[64];
    snprintf(opts, sizeof opts, "mode=%s glsl410=%d O=%d",
             o->spec      ? "spec"
             : o->dynamic ? "dynamic"
                          : "baked",
             o->glsl410 ? 1 : 0, o->optimize ? 1 : 0);
    hash_str(h, opts);
    char *canon = rs_variant_canonical(v);
    hash_str(h, canon);
    free(canon);
    return hash_template_folder(h, o);
}

int gen_variant_key(const gen_options *o, const rs_variant *v, const rs_bake *b, char key[17])
{
    rs_hasher *h = rs_hasher_create();
    if (hash_inputs(h, "rsmc-gen", o, v) != RS_OK) {
        rs_hasher_destroy(h);
        return RS_ERR;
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

int gen_cache_key(const gen_options *o, const rs_variant *v, char key[17])
{
    rs_hasher *h = rs_hasher_create();
    int rc = hash_inputs(h, "rsmc-gen-cache", o, v);
    /* the folder's name as the headers write it (RSMC_TEMPLATES=DIR) */
    hash_str(h, o->display ? o->display : "templates");
    /* a point set read from a CSV file: the file's bytes, not its name */
    const char *csv[3] = {v->rsm_points, v->pcss_points, v->pcss_blocker_points};
    for (int i = 0; i < 3 && rc == RS_OK; i++) {
        if (!csv[i][0])
            continue;
        size_t len = 0;
        char *text = rs_read_file_quiet(csv[i], &len);
        if (!text)
            rc = RS_ERR; /* the bake reports it */
        else {
            uint64_t len64 = len;
            rs_hasher_update(h, &len64, sizeof len64);
            rs_hasher_update(h, text, len);
        }
        free(text);
    }
    if (rc == RS_OK)
        rs_hex64(rs_hasher_digest(h), key);
    rs_hasher_destroy(h);
    return rc;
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

typedef struct stage_ctx {
    const gen_options *o;
    const rs_variant *v;
    const rs_bake *b;
    const gen_pass_info *pi;
    gen_target target;
    rs_buf asked; /* the placeholders the template asked for, "NAME " each */
} stage_ctx;

static char *resolve_placeholder(const char *name, void *user)
{
    stage_ctx *c = user;
    char *value = gen_subst_value(name, c->pi, c->target, c->o, c->v, c->b);
    char *word = rs_sprintf(" %s ", name);
    if (value && c->target == GEN_TARGET_GL_GLSL && !(c->asked.data && strstr(c->asked.data, word)))
        rs_buf_printf(&c->asked, "%s%s ", c->asked.len ? "" : " ", name);
    free(word);
    return value;
}

/* Specializes one stage for TARGET into OUT; the template's placeholders
 * are asked for by name, so a template uses exactly those it needs. */
static int specialize_stage(stage_ctx *c, const char *key, int stage, int version, gen_spec_out *out)
{
    int n_shared = 0;
    gen_spec_desc d = {
        .template_name = stage == 0 ? c->pi->vert_template : c->pi->frag_template,
        .template_dir = c->o->template_dir,
        .display = c->o->display,
        .shared = gen_layout_shared_subst(&n_shared),
        .n_shared = n_shared,
        .resolve = resolve_placeholder,
        .resolve_user = c,
        .glsl_version = version,
        .variant_key = key,
        .generator_version = RS_VERSION,
    };
    return gen_specialize(&d, out);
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
        .module_cache = o->module_cache,
        .build_id = o->build_id,
    };
    if (o->spec && target != GEN_TARGET_GL_GLSL)
        return gen_compile_shared(&cd, w, n);
    return gen_compile(&cd, w, n);
}

static int write_stage(const gen_options *o, const rs_variant *v, const rs_bake *b, const char *key,
                       const gen_pass_info *pi, int stage, const char *dir, gen_stage_files *f)
{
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
    stage_ctx c = {.o = o, .v = v, .b = b, .pi = pi, .target = GEN_TARGET_GL_GLSL};
    int rc = specialize_stage(&c, key, stage, 450, &gl);
    c.target = GEN_TARGET_VK_SPV;
    if (rc == RS_OK)
        rc = specialize_stage(&c, key, stage, 450, &vk);
    c.target = GEN_TARGET_GL_SPV;
    if (rc == RS_OK)
        rc = specialize_stage(&c, key, stage, 450, &glspv);
    c.target = GEN_TARGET_GL_GLSL;
    if (rc == RS_OK && o->glsl410)
        rc = specialize_stage(&c, key, stage, 410, &g410);
    snprintf(f->placeholders, sizeof f->placeholders, "%s", c.asked.data ? c.asked.data : "");
    rs_buf_free(&c.asked);
    /* spec mode's text has constant_id qualifiers, which only SPIR-V takes */
    if (rc == RS_OK && !o->spec)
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

static int write_variant(const gen_options *o, const rs_variant *v, const rs_bake *b, const char *key,
                         const char *dir);

/* The variant's own rows of the pass table (conditions resolved), then its
 * files. */
int gen_write_variant(const gen_options *o, const rs_variant *v, const rs_bake *b, const char *key,
                      const char *dir)
{
    gen_pass_table *sel = rs_malloc(sizeof *sel);
    int rc = gen_pass_table_select(o->passes, v, sel);
    if (rc == RS_OK) {
        gen_options os = *o;
        os.passes = sel;
        rc = write_variant(&os, v, b, key, dir);
    }
    free(sel);
    return rc;
}

static int write_variant(const gen_options *o, const rs_variant *v, const rs_bake *b, const char *key,
                         const char *dir)
{
    if ((o->dynamic || o->spec) && o->glsl410) {
        rs_error("--glsl 410 with --mode %s: the Params storage buffer needs GLSL 4.30, want --mode baked",
                 o->spec ? "spec" : "dynamic");
        return RS_ERR;
    }
    gen_manifest_desc md = {
        .variant_key = key,
        .dynamic = o->dynamic,
        .spec = o->spec,
        .glsl410 = o->glsl410,
        .optimize = o->optimize,
        .variant = v,
        .bake = b,
        .table = o->passes,
    };
    if (gen_pass_table_check_variant(o->passes, v) != RS_OK)
        return RS_ERR;
    for (int p = 0; p < o->passes->n_passes; p++)
        for (int s = 0; s < 2; s++)
            if (write_stage(o, v, b, key, &o->passes->passes[p], s, dir, &md.stages[p][s]) != RS_OK)
                return RS_ERR;
    if (o->dynamic || o->spec) {
        uint8_t *blob = gen_params_blob(v, b);
        hex_of(blob, GEN_PARAMS_SIZE, md.params_hash);
        int rc = write_rel(dir, "params.bin", blob, GEN_PARAMS_SIZE);
        free(blob);
        if (rc != RS_OK)
            return RS_ERR;
    }
    char *text = gen_manifest_text(&md);
    if (!text)
        return RS_ERR;
    int rc = write_rel(dir, "manifest.json", text, strlen(text));
    free(text);
    return rc;
}
