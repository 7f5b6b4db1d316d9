/* layout.h — the shader blocks, each from one table: Frame and Material
 * (rows in src/frame_layout.h, which also give the C structs of
 * src/frame.h) and Params (dynamic mode's std430 storage buffer, rows in
 * gen/layout.c). From each table come the GLSL block text, its std140 /
 * std430 offsets, the manifest entries and, for Params, the bytes of
 * params.bin and every parameter placeholder of the templates (the baked
 * constant and the dynamic `params.FIELD` of one row).
 *
 * Adding a baked parameter: one row in GEN_PARAMS_ROWS (gen/layout.c),
 * its placeholder in the pass's list (gen/gen_manifest.c) and its use in a
 * template. */
#ifndef RSMC_LAYOUT_H
#define RSMC_LAYOUT_H

#include <cjson/cJSON.h>
#include <stddef.h>
#include <stdint.h>

#include "bake.h"
#include "specialize.h"
#include "variant.h"

typedef enum gen_layout_rule { GEN_STD140 = 0, GEN_STD430 } gen_layout_rule;

/* One member of a block. */
typedef struct gen_block_member {
    const char *name; /* GLSL member */
    const char *type; /* "int" "float" "vec2" "vec4" "ivec4" "mat4" */
    int count;        /* 1, or the array length */
    const char *note; /* its comment in the GLSL ("" for none) */
    size_t c_offset;  /* Frame, Material: offsetof in the C struct (tests); Params: 0 */
    size_t c_size;    /* Frame, Material: sizeof the C member; Params: 0 */
} gen_block_member;

/* One block: `layout(RULE, binding = BINDING) STORAGE NAME { ... } INSTANCE;`.
 * vulkan_push_constant: in the Vulkan SPIR-V (glslang defines VULKAN) the
 * block is `layout(push_constant, std430) uniform NAME` instead; the
 * offsets are the same for the tables that set it (tests check). */
typedef struct gen_block {
    const char *name;     /* "Frame" */
    const char *instance; /* "frame" */
    gen_layout_rule rule;
    const char *storage; /* "uniform", "readonly buffer" */
    int binding;
    int vulkan_push_constant;
    const gen_block_member *members;
    int n_members;
} gen_block;

extern const gen_block gen_frame_block;    /* std140, binding 0, 416 bytes */
extern const gen_block gen_material_block; /* std140, binding 1, 48 bytes; Vulkan: push constants */
extern const gen_block gen_params_block;   /* std430, binding 3, GEN_PARAMS_SIZE bytes */

/* Byte offset of member I by the block's rule. */
int gen_block_offset(const gen_block *b, int i);
/* Bytes member I covers (count * array stride for arrays). */
int gen_block_member_size(const gen_block *b, int i);
/* Array stride of member I by the block's rule (its size when not an array). */
int gen_block_stride(const gen_block *b, int i);
/* The block's size: its end rounded up to its alignment. */
int gen_block_size(const gen_block *b);
/* The GLSL declaration of the block, one member a line with its offset
 * as a comment, ending in "} INSTANCE;" (no newline); malloc'd. */
char *gen_block_glsl(const gen_block *b);
/* The manifest's uniforms entry {name, instance, layout, binding, size,
 * members: [{name, type, offset, size}]} (+ vulkan: "push_constant"). */
cJSON *gen_block_json(const gen_block *b);

/* Placeholders every template and the files it includes may use, none
 * must (not every template includes common.glsl): @FRAME_BLOCK@ and
 * @MATERIAL_BLOCK@. Built once; *N receives their number. */
const gen_subst *gen_layout_shared_subst(int *n);

/* ---- Params (dynamic mode) ---------------------------------------------- */

#define GEN_PARAMS_MAX_POINTS 1024
#define GEN_PARAMS_MAX_KERNEL 256
#define GEN_PARAMS_MAX_NOISE 256 /* 16 x 16 */
/* gen_block_size(&gen_params_block); a constant for buffers (tests check). */
#define GEN_PARAMS_SIZE 34896

/* The GLSL declaration of the Params block (gen_block_glsl), malloc'd. */
char *gen_params_glsl(void);
/* The manifest's params_blob.fields: [{name, type, offset, count}]. */
cJSON *gen_params_fields_json(void);
/* The exact bytes of the Params buffer for V and B (little-endian),
 * GEN_PARAMS_SIZE bytes, malloc'd; unused array tails are zero. */
uint8_t *gen_params_blob(const rs_variant *v, const rs_bake *b);
/* How a Params row is declared: a constant of the variant (baked), a read
 * of `params.FIELD` (dynamic), or, for scalars, a specialization constant
 * `layout(constant_id = ROW) const T NAME = DEFAULT;` whose default is the
 * default variant's value and whose value the runtime supplies from the
 * manifest's `constants` (spec; arrays are read from Params as in dynamic). */
typedef enum gen_param_mode { GEN_PARAM_BAKED = 0, GEN_PARAM_DYNAMIC = 1, GEN_PARAM_SPEC = 2 } gen_param_mode;

/* The text of placeholder NAME if a Params row declares it, by MODE,
 * malloc'd; NULL otherwise. CONST_ARRAYS: baked arrays are `const` (the GL
 * GLSL text) or, for the SPIR-V targets, globals with an initializer (see
 * const_array). */
char *gen_params_subst(const char *name, gen_param_mode mode, int const_arrays, const rs_variant *v,
                       const rs_bake *b);
/* Spec mode's manifest `constants`: [{id, type ("int" "float" "bool"),
 * name (the GLSL constant), value}] for every scalar row, by id; the values
 * are V's and B's. */
cJSON *gen_params_constants_json(const rs_variant *v, const rs_bake *b);

#endif
