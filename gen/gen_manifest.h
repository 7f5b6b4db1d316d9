/* gen_manifest.h — the manifest writer (docs/manifest.md): the pass table
 * (pass_table.h) resolved for one variant, with its shader files. The reader
 * is src/manifest.c (src/manifest.h). */
#ifndef RSMC_GEN_MANIFEST_H
#define RSMC_GEN_MANIFEST_H

#include <cjson/cJSON.h>
#include <stddef.h>
#include <stdint.h>

#include "bake.h"
#include "manifest.h"
#include "pass_table.h"
#include "variant.h"

#define GEN_MAX_SUBST 24

/* Dynamic mode: layout of the Params buffer (std430, binding 3). */
#define GEN_PARAMS_MAX_POINTS 1024
#define GEN_PARAMS_MAX_KERNEL 256
#define GEN_PARAMS_MAX_NOISE 256 /* 16 x 16 */
typedef struct gen_params_field {
    const char *name; /* GLSL member */
    const char *type; /* "int" "float" "vec2" "vec4" */
    int offset;       /* bytes */
    int count;        /* 1, or array length */
} gen_params_field;
extern const gen_params_field gen_params_fields[];
extern const int gen_params_n_fields;
#define GEN_PARAMS_SIZE 34896
/* The GLSL declaration of the Params block. */
const char *gen_params_glsl(void);
/* The exact bytes of the Params buffer for V and B (little-endian),
 * GEN_PARAMS_SIZE bytes, malloc'd. */
uint8_t *gen_params_blob(const rs_variant *v, const rs_bake *b);

/* One written shader stage (paths relative to the output folder). */
typedef struct gen_stage_files {
    const char *template_name;
    char glsl[64], glsl410[64], spv_vk[64], spv_gl[64];
    char hash_glsl[17], hash_glsl410[17], hash_spv_vk[17], hash_spv_gl[17];
} gen_stage_files;

typedef struct gen_manifest_desc {
    const char *variant_key;
    int dynamic;
    int glsl410;
    int optimize;
    const rs_variant *variant;
    const rs_bake *bake;
    const gen_pass_table *table;
    gen_stage_files stages[RT_MAX_PASSES][2]; /* [pass][0 vert, 1 frag] */
    int uses_params[RT_MAX_PASSES];           /* its fragment template uses @PARAMS_BLOCK@ */
    char params_hash[17];
} gen_manifest_desc;

/* Builds the manifest text (cJSON_Print, trailing newline), malloc'd; NULL
 * after one message when a size rule or format does not resolve for the
 * variant. */
char *gen_manifest_text(const gen_manifest_desc *d);

#endif
