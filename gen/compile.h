/* compile.h — in-process GLSL -> SPIR-V with glslang's C API, validated
 * with SPIRV-Tools. Thread-safe: gen_compile_init() once (any thread, it
 * uses pthread_once), then gen_compile() from any number of threads, each
 * with its own shader objects.
 *
 * Targets:
 *   GEN_TARGET_GL_GLSL  the GLSL is checked as desktop OpenGL GLSL (no SPIR-V kept)
 *   GEN_TARGET_VK_SPV   SPIR-V 1.3 for Vulkan 1.1, validated as SPV_ENV_VULKAN_1_1
 *   GEN_TARGET_GL_SPV   SPIR-V 1.0 for OpenGL 4.5 (GL_ARB_gl_spirv), SPV_ENV_OPENGL_4_5
 * -O (optimize): glslang runs its SPIRV-Tools optimizer pipeline while it
 * generates the module (SPIRV-Tools 2023.1 has no C optimizer API, and
 * glslang 12 runs the pipeline only with optimize_size); the result is
 * validated again by us (rs_spirv_validate, src/spirv_check.h).
 *
 * Errors: one line "TEMPLATE:LINE: <glslang message> (variant KEY)" where
 * TEMPLATE:LINE is mapped back through the specializer's line map.
 */
#ifndef RSMC_COMPILE_H
#define RSMC_COMPILE_H

#include <stddef.h>
#include <stdint.h>

#include "specialize.h"

typedef enum { GEN_STAGE_VERT = 0, GEN_STAGE_FRAG = 1 } gen_stage;
typedef enum { GEN_TARGET_GL_GLSL = 0, GEN_TARGET_VK_SPV, GEN_TARGET_GL_SPV } gen_target;

typedef struct gen_compile_desc {
    const char *source;      /* GLSL text */
    const gen_spec_out *map; /* line map for messages (may be NULL) */
    gen_stage stage;
    gen_target target;
    int glsl_version;        /* 450 or 410 (410 only for GEN_TARGET_GL_GLSL) */
    int optimize;            /* -O */
    const char *variant_key; /* for messages */
    /* gen_compile_shared only: a folder of modules kept across runs (NULL:
     * none) and the generator build they came from (part of each name) */
    const char *module_cache;
    const char *build_id;
} gen_compile_desc;

void gen_compile_init(void);
/* Compiles; for SPIR-V targets *words and *n_words receive a malloc'd module
 * (NULL and 0 for GEN_TARGET_GL_GLSL). RS_OK or RS_ERR (message printed). */
int gen_compile(const gen_compile_desc *d, uint32_t **words, size_t *n_words);
/* gen_compile through a process-wide table of validated modules keyed by
 * the source (less its first line, the header comment that names the
 * variant), stage, target, version and -O: a text compiled before is not
 * compiled again. Thread-safe. For spec mode, whose sweeps repeat the same
 * few texts; baked sweeps would only grow the table. With d->module_cache
 * the table persists across runs: a module is read from
 * MODULE_CACHE/KEY-BUILD.mod (its source text and its words under an XXH3
 * hash; a file whose text differs is compiled again, and one that fails its
 * hash is compiled again with one warning line) and stored there after a
 * compile (best effort, silent, atomic: a damaged file is replaced). */
int gen_compile_shared(const gen_compile_desc *d, uint32_t **words, size_t *n_words);

#endif

/* ---- a whole variant ------------------------------------------------------ */
#include "bake.h"
#include "pass_table.h"
#include "variant.h"

typedef struct gen_options {
    const gen_pass_table *passes; /* the template folder's pass table, loaded */
    const char *template_dir;     /* folder holding the templates */
    const char *display;      /* its name in messages ("templates") */
    int dynamic;              /* --mode dynamic */
    int spec;                 /* --mode spec */
    int glsl410;              /* --glsl 410: also write glsl410/ */
    int optimize;             /* -O */
    const char *module_cache; /* spec mode: modules kept across runs (gen_compile_shared), or NULL */
    const char *build_id;     /* the generator build (cache entry names) */
} gen_options;

/* The text a placeholder NAME expands to for pass PI of o->passes and
 * TARGET (GL targets and GLSL 4.10 share GEN_TARGET_GL_*), malloc'd; NULL
 * for a name the generator does not know. */
char *gen_subst_value(const char *name, const gen_pass_info *pi, gen_target target, const gen_options *o,
                      const rs_variant *v, const rs_bake *b);
/* Variant key: rs_hash64 over the generator version, the options, the
 * canonical parameters, the bytes of every file of the template folder
 * (the pass table, the templates and what they include; sorted by name)
 * and the baked sets. */
int gen_variant_key(const gen_options *o, const rs_variant *v, const rs_bake *b, char key[17]);
/* Cache key (gen's output cache): the same inputs but for the baked sets,
 * which follow from the parameters, the generator build (part of each
 * entry's name) and, for sets read from CSV files, those files' bytes
 * (hashed here instead). Needs no bake, so a cache hit bakes nothing.
 * RS_ERR, silent, when a CSV file cannot be read. */
int gen_cache_key(const gen_options *o, const rs_variant *v, char key[17]);
/* Specializes, compiles and validates every pass and writes glsl/, spv/vk,
 * spv/gl, (glsl410/, params.bin) and manifest.json into DIR (which exists).
 * Spec mode: glsl/ holds the text the SPIR-V came from (constant_id
 * qualifiers, not a GL GLSL shader), each module is compiled once per
 * process (gen_compile_shared) and the manifest lists the constants.
 * RS_OK or RS_ERR (one message printed). */
int gen_write_variant(const gen_options *o, const rs_variant *v, const rs_bake *b, const char *key,
                      const char *dir);
