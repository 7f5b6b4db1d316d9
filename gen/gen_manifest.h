/* gen_manifest.h — the pass table of the generator and the manifest writer
 * (docs/manifest.md). The reader is src/manifest.c (src/manifest.h). */
#ifndef RSMC_GEN_MANIFEST_H
#define RSMC_GEN_MANIFEST_H

#include <cjson/cJSON.h>
#include <stddef.h>
#include <stdint.h>

#include "bake.h"
#include "layout.h"
#include "manifest.h"
#include "variant.h"

#define GEN_N_PASSES 5
#define GEN_MAX_SUBST 24

typedef struct gen_output_info {
    const char *name;
    rt_format format;
    float clear[4];
} gen_output_info;

typedef struct gen_input_info {
    const char *pass;       /* earlier pass */
    const char *attachment; /* its output */
    const char *sampler;    /* GLSL sampler name */
} gen_input_info;

/* One pass: its templates, targets, inputs and the placeholders its
 * templates must use (each list NULL-terminated). */
typedef struct gen_pass_info {
    const char *name;
    rt_draw_kind draw;
    rt_size_kind size;
    int uses_material;
    int has_params;            /* reads the Params buffer in dynamic mode */
    const char *vert_template; /* "scene.vert" / "fullscreen.vert" */
    const char *frag_template; /* "ssao.frag" */
    const char *vert_subst[GEN_MAX_SUBST];
    const char *frag_subst[GEN_MAX_SUBST];
    int n_outputs;
    gen_output_info outputs[RT_MAX_ATTACHMENTS];
    int n_inputs;
    gen_input_info inputs[RT_MAX_INPUTS];
} gen_pass_info;

extern const gen_pass_info gen_passes[GEN_N_PASSES];
/* Size kind of pass P for variant V: gen_passes[P].size, except the ssao
 * pass at ssao.scale 0.5 / 0.25 (screen_half / screen_quarter). */
rt_size_kind gen_pass_size(int pass, const rs_variant *v);
/* Format of output OUTPUT of pass P for variant V: the table's, except the
 * scene passes' position (attachments.position) and lightpos
 * (attachments.lightpos), which may be rgba16f. */
rt_format gen_output_format(int pass, int output, const rs_variant *v);
/* Every template file, in hashing order (NULL-terminated). */
extern const char *const gen_template_files[];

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
    gen_stage_files stages[GEN_N_PASSES][2]; /* [pass][0 vert, 1 frag] */
    char params_hash[17];
} gen_manifest_desc;

/* Builds the manifest text (cJSON_Print, trailing newline), malloc'd. */
char *gen_manifest_text(const gen_manifest_desc *d);

#endif
