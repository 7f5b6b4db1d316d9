/* manifest.h — the generator's manifest.json, read back (by run, diff, ref).
 * The writer lives in gen/ (gen_manifest.c) and the reader here; both follow
 * docs/manifest.md. rt_manifest_load() parses, checks generator version and
 * every shader file's hash, and loads the shader code the runtime needs. */
#ifndef RSMC_MANIFEST_H
#define RSMC_MANIFEST_H

#include <stddef.h>
#include <stdint.h>

#include "bake.h"
#include "variant.h"

#define RT_MAX_PASSES 16
#define RT_MAX_PANELS 8
#define RT_MAX_ATTACHMENTS 8
#define RT_MAX_INPUTS 16

typedef enum {
    RT_FMT_RGBA32F = 0,
    RT_FMT_RGBA16F,
    RT_FMT_R32F,
    RT_FMT_R16F,
    RT_FMT_D32F,
    RT_FMT_RGBA8, /* unorm: values in [0, 1], read back as floats k/255 */
    RT_FMT_COUNT
} rt_format;

/* "rgba32f" "rgba16f" "r32f" "r16f" "d32f" "rgba8" */
const char *rt_format_name(rt_format f);
/* Every name, comma-separated, for messages. */
const char *rt_format_names(void);
int rt_format_from_name(const char *s, rt_format *out);
int rt_format_channels(rt_format f); /* 4 or 1 */
int rt_format_is_depth(rt_format f);
int rt_format_bytes(rt_format f); /* bytes per texel */
int rt_format_channel_bytes(rt_format f); /* 4 (32-bit float), 2 (half) or 1 (unorm8) */

typedef enum { RT_DRAW_SCENE_LIGHT = 0, RT_DRAW_SCENE_CAMERA, RT_DRAW_FULLSCREEN } rt_draw_kind;
/* "screen", "rsm", "screen_half" (ceil(w/2) x ceil(h/2)), "screen_quarter"
 * (ceil(w/4) x ceil(h/4)), "rsm_half", "rsm_quarter": a size rule of the
 * pass table resolved for a variant (the ssao pass at ssao.scale 0.5 / 0.25). */
typedef enum {
    RT_SIZE_SCREEN = 0,
    RT_SIZE_RSM,
    RT_SIZE_SCREEN_HALF,
    RT_SIZE_SCREEN_QUARTER,
    RT_SIZE_RSM_HALF,
    RT_SIZE_RSM_QUARTER,
    RT_SIZE_COUNT
} rt_size_kind;

typedef struct rt_attachment_desc {
    char name[32]; /* "position" ... ; depth attachments are named "depth" */
    rt_format format;
    float clear[4]; /* colour clear value, or clear[0] = depth clear */
} rt_attachment_desc;

typedef struct rt_input_desc {
    int binding;      /* >= RS_BINDING_FIRST_INPUT */
    int pass;         /* index of an earlier pass */
    int attachment;   /* index into that pass's outputs */
    char sampler[64]; /* GLSL sampler name (for GLSL 4.10 without binding qualifiers) */
} rt_input_desc;

typedef struct rt_stage_code {
    char *glsl;       /* GLSL 4.50 core source, NUL-terminated */
    uint32_t *spv_vk; /* SPIR-V for Vulkan 1.1 */
    size_t spv_vk_words;
    uint32_t *spv_gl; /* SPIR-V for OpenGL (GL_ARB_gl_spirv) */
    size_t spv_gl_words;
    char *glsl410; /* GLSL 4.10 core without binding qualifiers (gen --glsl 410), else NULL */
} rt_stage_code;

typedef struct rt_pass_desc {
    char name[32]; /* as the pass table names it */
    rt_draw_kind draw;
    rt_size_kind size;
    int uses_material; /* bindings 1 and 2 (scene passes) */
    int uses_params;   /* binding 3 (dynamic mode) */
    char placeholders[1024]; /* the generator placeholders its templates use, sorted,
                                space-separated ("INPUTS OUTPUTS RSM_SAMPLES ...") */
    int n_outputs;
    rt_attachment_desc outputs[RT_MAX_ATTACHMENTS]; /* colour first, depth (if any) last */
    int n_inputs;
    rt_input_desc inputs[RT_MAX_INPUTS];
    rt_stage_code vert, frag;
} rt_pass_desc;

/* A specialization constant of a spec-mode manifest (`constants`). */
#define RT_MAX_CONSTANTS 64
typedef enum { RT_CONST_INT = 0, RT_CONST_FLOAT, RT_CONST_BOOL } rt_const_type;
typedef struct rt_spec_constant {
    uint32_t id; /* the constant_id of the SPIR-V (OpDecorate SpecId) */
    rt_const_type type;
    char name[32]; /* its GLSL name, for messages */
    uint32_t bits; /* the 32-bit value as the SPIR-V constant holds it (bool: 0 or 1) */
} rt_spec_constant;

/* One panel of overview.png (manifest "overview"), in sheet order. */
typedef struct rt_panel_desc {
    int pass, attachment; /* indices */
    char label[32];
} rt_panel_desc;

typedef struct rt_manifest {
    char dir[1024];
    char generator_version[32];
    char variant_key[32]; /* 16 hex digits */
    int dynamic;          /* --mode dynamic */
    int spec;             /* --mode spec: SPIR-V only, with the constants below */
    rs_variant params;    /* every resolved parameter */
    rs_bake sets;         /* the baked constants (for the CPU reference) */
    int n_passes;
    rt_pass_desc passes[RT_MAX_PASSES];
    int n_panels;
    rt_panel_desc panels[RT_MAX_PANELS];
    void *params_blob; /* dynamic and spec mode: bytes of the Params buffer (binding 3); else NULL */
    size_t params_blob_size;
    /* spec mode: the constants, ids unique */
    int n_constants;
    rt_spec_constant constants[RT_MAX_CONSTANTS];
} rt_manifest;

/* Loads DIR/manifest.json. Errors: missing/unparsable manifest, other
 * generator version, shader file missing or its hash differs ("tampered"). */
int rt_manifest_load(const char *dir, rt_manifest *m);
void rt_manifest_free(rt_manifest *m);
/* The constants of M that the SPIR-V module WORDS declares (its SpecId
 * decorations), in the manifest's order, into IDS and VALUES (room for
 * RT_MAX_CONSTANTS): what VkSpecializationInfo and glSpecializeShader take
 * for that module (GL refuses ids a module lacks). Returns their number. */
int rt_spec_for_module(const rt_manifest *m, const uint32_t *words, size_t n_words, uint32_t *ids,
                       uint32_t *values);
/* Whether pass P's templates use the placeholder NAME (e.g. "RSM_SAMPLES"). */
int rt_pass_uses(const rt_pass_desc *p, const char *name);
/* Index of the pass named NAME, or -1; index of its attachment, or -1. */
int rt_manifest_pass(const rt_manifest *m, const char *name);
int rt_manifest_attachment(const rt_pass_desc *p, const char *name);
/* Manifest name of a size kind ("screen" ...); its kind by name (RS_ERR if none). */
const char *rt_size_name(rt_size_kind k);
int rt_size_from_name(const char *s, rt_size_kind *out);
/* Divisor of a size kind: 1 full, 2 half, 4 quarter; whether it scales the RSM. */
int rt_size_divisor(rt_size_kind k);
int rt_size_is_rsm(rt_size_kind k);
/* Width and height of a pass of kind K for a W x H screen and an RSM of RSM texels. */
void rt_size_extent(rt_size_kind k, int w, int h, int rsm, int *pw, int *ph);

#endif
