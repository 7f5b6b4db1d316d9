/* pass_table.h — the pass graph as data: templates/passes.ini, read and
 * validated before anything is compiled (docs/manifest.md, "The pass table").
 *
 * One section per pass, in execution order:
 *
 *   [ssao]
 *   draw     = fullscreen                  ; scene_light | scene_camera | fullscreen
 *   size     = screen * ssao.scale         ; screen | rsm [* SCALE]; SCALE 1, 0.5, 0.25
 *                                          ; or a variant key whose value is one of them
 *   vert     = fullscreen.vert             ; the templates of the two stages
 *   frag     = ssao.frag
 *   input    = g_position gbuffer.position ; SAMPLER PASS.ATTACHMENT, binding order
 *   output   = ao r16f 1                   ; NAME FORMAT [CLEAR...]; FORMAT a format name
 *                                          ; or a variant key (attachments.position)
 *   overview = depth RSM DEPTH             ; ATTACHMENT LABEL: a panel of overview.png
 *
 * An input or output row may end in a condition, "if KEY = VALUE" (KEY a
 * variant key, VALUE one it takes): the row exists only in variants where
 * KEY has that value (attachments.rsm = packed adds rsm.packed and the
 * gather's one input of it). The table is validated with every row; each
 * variant's selection of it (gen_pass_table_select) is validated again, so a
 * row that reads an output its variant drops fails there.
 *
 * Clear values: 1 number (all channels) or 4; default 0 (colour), 1 (depth).
 * A depth output (d32f) is listed last. Scene passes (scene_*) read the
 * Material block and the albedo texture; a pass whose template uses
 * @PARAMS_BLOCK@ reads the Params buffer in dynamic mode.
 *
 * Validation (one line "FILE:LINE: KEY = VALUE: reason, want ...", RS_ERR):
 * unknown section key, draw kind, size rule, format or variant key; duplicate
 * pass, output or sampler; an input naming an unknown pass, a pass not yet
 * run (read before written, which includes a cycle) or an attachment that
 * pass does not write; a pass without outputs or templates; more passes,
 * inputs or outputs than the runtime holds. */
#ifndef RSMC_PASS_TABLE_H
#define RSMC_PASS_TABLE_H

#include "manifest.h"
#include "variant.h"

#define GEN_PASS_TABLE_FILE "passes.ini"
#define GEN_MAX_PANELS 8

/* "if KEY = VALUE" at the end of a row; key "" = always. VALUE is kept as
 * the variant's canonical text of it (rs_variant_canonical_value). */
typedef struct gen_cond {
    char key[64];
    char value[64];
} gen_cond;

typedef struct gen_output_info {
    char name[32];
    rt_format format;     /* when format_key is "" */
    char format_key[64];  /* a variant key naming the format, e.g. "attachments.position" */
    float clear[4];
    gen_cond cond;
    int line;
} gen_output_info;

typedef struct gen_input_info {
    char pass[32];        /* an earlier pass */
    char attachment[32];  /* one of its outputs */
    char sampler[64];     /* GLSL sampler name */
    gen_cond cond;
    int line;
} gen_input_info;

typedef struct gen_panel_info {
    char attachment[32]; /* an output of this pass */
    char label[32];      /* under the panel (the sheet's 5x7 font: A-Z, 0-9, space) */
} gen_panel_info;

typedef struct gen_pass_info {
    char name[32];
    int line; /* of its [section] header */
    rt_draw_kind draw;
    rt_size_kind size; /* RT_SIZE_SCREEN or RT_SIZE_RSM, then scaled */
    float scale;       /* when scale_key is "" */
    char scale_key[64];
    int size_line;
    char vert_template[64], frag_template[64];
    int n_outputs;
    gen_output_info outputs[RT_MAX_ATTACHMENTS];
    int n_inputs;
    gen_input_info inputs[RT_MAX_INPUTS];
    int n_panels;
    gen_panel_info panels[GEN_MAX_PANELS];
} gen_pass_info;

typedef struct gen_pass_table {
    char path[1024]; /* as named in messages ("templates/passes.ini") */
    int n_passes;
    gen_pass_info passes[RT_MAX_PASSES];
} gen_pass_table;

/* Reads and validates DIR/passes.ini; DISPLAY names DIR in messages.
 * RS_OK, or RS_ERR with one message printed. */
int gen_pass_table_load(const char *dir, const char *display, gen_pass_table *t);
/* Checks a loaded table (gen_pass_table_load calls it; tests may fill a
 * table by hand). */
int gen_pass_table_validate(const gen_pass_table *t);

/* OUT = the rows of T whose condition variant V meets, validated as a
 * table (RS_ERR with one message naming the line otherwise). */
int gen_pass_table_select(const gen_pass_table *t, const rs_variant *v, gen_pass_table *out);

/* The size kind of pass PI for variant V (its rule resolved), or RS_ERR
 * with one message naming the table line when a variant key gives a scale
 * other than 1, 0.5 or 0.25. */
int gen_pass_size(const gen_pass_table *t, const gen_pass_info *pi, const rs_variant *v, rt_size_kind *out);
/* The format of output O for variant V, or RS_ERR (a variant key whose
 * value is not a format name). */
int gen_output_format(const gen_pass_table *t, const gen_output_info *o, const rs_variant *v, rt_format *out);
/* Resolves every rule of the table for V, its selection included (so a bad
 * one fails before anything is compiled). */
int gen_pass_table_check_variant(const gen_pass_table *t, const rs_variant *v);

#endif
