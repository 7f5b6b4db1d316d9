/* gen_manifest.h — the manifest writer (docs/manifest.md): the pass table
 * (pass_table.h) resolved for one variant, with its shader files. The reader
 * is src/manifest.c (src/manifest.h). */
#ifndef RSMC_GEN_MANIFEST_H
#define RSMC_GEN_MANIFEST_H

#include <cjson/cJSON.h>
#include <stddef.h>
#include <stdint.h>

#include "bake.h"
#include "layout.h"
#include "manifest.h"
#include "pass_table.h"
#include "variant.h"

#define GEN_MAX_SUBST 24


/* One written shader stage (paths relative to the output folder). */
typedef struct gen_stage_files {
    const char *template_name;
    char glsl[64], glsl410[64], spv_vk[64], spv_gl[64];
    char hash_glsl[17], hash_glsl410[17], hash_spv_vk[17], hash_spv_gl[17];
    char placeholders[1024]; /* those its template asked for, space-separated */
} gen_stage_files;

typedef struct gen_manifest_desc {
    const char *variant_key;
    int dynamic;
    int spec; /* --mode spec: a `constants` list, and the Params buffer for the sets */
    int glsl410;
    int optimize;
    const rs_variant *variant;
    const rs_bake *bake;
    const gen_pass_table *table;
    gen_stage_files stages[RT_MAX_PASSES][2]; /* [pass][0 vert, 1 frag] */
    char params_hash[17];
} gen_manifest_desc;

/* Builds the manifest text (cJSON_Print, trailing newline), malloc'd; NULL
 * after one message when a size rule or format does not resolve for the
 * variant. */
char *gen_manifest_text(const gen_manifest_desc *d);

#endif
