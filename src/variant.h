/* variant.h — the baked parameters of a shader variant (SPEC §4).
 *
 * Resolution order: defaults, then the INI file, then --preset, then each
 * --set in command-line order (gen.c applies them in that order).
 * Every setter validates: an unknown key, a wrong type or an out-of-range
 * value prints ONE line "ORIGIN: key=value: reason, want RANGE" (ORIGIN is
 * "file.ini:LINE" or "--set" or "--preset") through rs_error and returns RS_ERR.
 *
 * Limits (documented in README):
 *   rsm.samples, pcss.samples, pcss.blocker_samples: 1..1024
 *   ssao.kernel: 1..256; ssao.noise: 1..16; blur.size: 1..15
 *   rsm.size: 16..8192 (also checked against GL_MAX_TEXTURE_SIZE at run time)
 *   (the float ranges, bool spellings and path rules: table at the top of variant.c)
 *
 * JSON: floats are cJSON raw numbers in rs_fmt_float text ("0.09"); after
 * cJSON_Parse they are numbers, and rs_variant_from_json gets the exact float
 * back either way. rs_variant_from_json requires every key and rejects
 * unknown ones. A failing load/set/from_json leaves V unchanged.
 */
#ifndef RSMC_VARIANT_H
#define RSMC_VARIANT_H

#include <cjson/cJSON.h>
#include <stddef.h>
#include <stdint.h>

#define RS_PATH_MAX 1024

typedef enum { RS_WEIGHT_PAPER = 0, RS_WEIGHT_UNIFORM = 1 } rs_weighting;
typedef enum { RS_PCSS_PCSS = 0, RS_PCSS_PCF = 1, RS_PCSS_HARD = 2, RS_PCSS_OFF = 3 } rs_pcss_mode;
/* attachments.*: the format of a 4-channel attachment (docs/PERF.md §6). */
typedef enum { RS_ATT_RGBA32F = 0, RS_ATT_RGBA16F = 1 } rs_att_format;
/* attachments.rsm: what the RSM gather fetches (docs/PERF.md §12): the
 * separate position/normal/flux attachments, or one rgba32f rsm.packed
 * texel (light depth, octahedral normal, albedo) per sample. */
typedef enum { RS_RSM_SEPARATE = 0, RS_RSM_PACKED = 1 } rs_rsm_layout;

typedef struct rs_variant {
    /* rsm.* */
    int rsm_enabled;              /* rsm.enabled, bool, true */
    int rsm_samples;              /* rsm.samples, 151 */
    float rsm_scale;              /* rsm.scale, 1.0: the indirect pass at ceil(w*scale) x ceil(h*scale),
                                     interpolated by lighting; 0.25, 0.5 or 1 (JSON: missing = 1) */
    float rsm_radius;             /* rsm.radius, 0.09 (uv units), (0, 1] */
    float rsm_intensity;          /* rsm.intensity, 1.0, [0, 1000] */
    rs_weighting rsm_weighting;   /* rsm.weighting, paper */
    float rsm_min_distance;       /* rsm.min_distance, 0.1, [0, 10] */
    int rsm_size;                 /* rsm.size, 1024 */
    uint32_t rsm_seed;            /* rsm.seed, 1 */
    char rsm_points[RS_PATH_MAX]; /* rsm.points, "" = generate; a CSV path (resolved
                                     relative to the INI file that named it) */
    /* pcss.* */
    rs_pcss_mode pcss_mode;                /* pcss.mode, pcss */
    int pcss_samples;                      /* pcss.samples, 33 */
    int pcss_blocker_samples;              /* pcss.blocker_samples, 33 */
    float pcss_light_angle;                /* pcss.light_angle, 2.0 degrees, [0, 90) */
    float pcss_bias_min;                   /* pcss.bias_min, 0.0015 */
    float pcss_bias_slope;                 /* pcss.bias_slope, 0.004 */
    float pcss_pcf_radius;                 /* pcss.pcf_radius, 2.0 texels (pcf mode) */
    uint32_t pcss_seed;                    /* pcss.seed, 2 (blocker set uses seed + 1000) */
    char pcss_points[RS_PATH_MAX];         /* pcss.points */
    char pcss_blocker_points[RS_PATH_MAX]; /* pcss.blocker_points */
    /* ssao.* */
    int ssao_enabled;   /* ssao.enabled, true */
    int ssao_kernel;    /* ssao.kernel, 48 */
    float ssao_radius;  /* ssao.radius, 0.5 */
    float ssao_bias;    /* ssao.bias, 0.025 */
    float ssao_power;   /* ssao.power, 1.0 */
    int ssao_noise;     /* ssao.noise, 4 */
    uint32_t ssao_seed; /* ssao.seed, 3 */
    float ssao_scale;   /* ssao.scale, 1.0: ssao pass at ceil(w*scale) x ceil(h*scale);
                           0.25, 0.5 or 1 (rs_variant_from_json: missing = 1) */
    /* attachments.* (structural, both modes; rs_variant_from_json: missing = default) */
    rs_att_format att_position; /* attachments.position: gbuffer.position and rsm.position, rgba32f */
    rs_att_format att_lightpos; /* attachments.lightpos: gbuffer.lightpos, rgba32f */
    rs_rsm_layout att_rsm;      /* attachments.rsm: separate (the gather's layout, a pass-table condition) */
    /* blur.* / lighting.* */
    int blur_size;          /* blur.size, 4 */
    float lighting_ambient; /* lighting.ambient, 0.3 */
} rs_variant;

void rs_variant_defaults(rs_variant *v);
/* Applies a named preset ("seed", "fast"). Unknown name: error, RS_ERR. */
int rs_variant_preset(rs_variant *v, const char *name);
/* Parses PATH (INI, sections rsm/pcss/ssao/blur/lighting, or dotted keys in
 * no section) and applies every key. Errors name PATH:LINE. */
int rs_variant_load_ini(rs_variant *v, const char *path);
/* Applies one "key" = "value"; ORIGIN names where it came from. */
int rs_variant_set(rs_variant *v, const char *key, const char *value, const char *origin);
/* The canonical text (rs_variant_value_text) of VALUE for KEY ("on" ->
 * "true"), printing nothing: RS_ERR with "variant: KEY=VALUE: reason, want
 * RANGE" in ERR for an unknown key or a value KEY does not take. */
int rs_variant_canonical_value(const char *key, const char *value, char *buf, size_t cap, char *err,
                               size_t err_cap);
/* Applies "key=value" (the --set form). */
int rs_variant_set_kv(rs_variant *v, const char *kv, const char *origin);
/* Cross-field checks after everything is applied. */
int rs_variant_validate(const rs_variant *v);
/* Every resolved parameter as a JSON object, keys sorted ("rsm.samples": 151, ...). */
cJSON *rs_variant_to_json(const rs_variant *v);
/* Reads the object written by rs_variant_to_json (manifest "parameters"). */
int rs_variant_from_json(rs_variant *v, const cJSON *obj, const char *origin);
/* Canonical text of the resolved parameters (for hashing), malloc'd. */
char *rs_variant_canonical(const rs_variant *v);
/* List of all keys, NULL-terminated (for docs, sweeps and tests). */
const char *const *rs_variant_keys(void);
/* The value of KEY as the text rs_variant_canonical writes ("0.5",
 * "rgba16f", "true"); RS_ERR for an unknown key. */
int rs_variant_value_text(const rs_variant *v, const char *key, char *buf, size_t cap);

#endif
