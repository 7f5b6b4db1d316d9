/* diffcore.h — attachment metrics, typed tolerances and the result of one
 * diff (src/diffcore.c), shared by `rsmc diff` (src/diff.c), `rsmc ref`
 * (src/ref.c) and the report that renders a result (src/report.h).
 *
 * Images handed to these functions are rs_layer (src/image.h), compared as
 * stored: the diff works in saved (top-row-first) coordinates, so worst-pixel
 * coordinates are those of the EXR/PNG files.
 *
 * Per-pixel error by attachment kind (what a tolerance bounds):
 *   position  |A.xyz - B.xyz| / extent   (extent = bounding-box diagonal of A's
 *             non-background positions, position.a > 0.5; 1 if none);
 *             a pixel whose coverage (a) differs counts as failing
 *   normal    angle between A.xyz and B.xyz in degrees (0 if both are zero,
 *             180 if exactly one is)
 *   others    max over channels of |A - B| (absolute)
 * A pixel fails when its error exceeds the tolerance value; an attachment is
 * within tolerance when its fraction of failing pixels <= tol.fraction.
 * Whole-layer figures over every channel value: max abs, RMSE, and
 * PSNR = 20 log10(peak / RMSE) with peak = max |A value| (1 if A is all zero).
 */
#ifndef RSMC_DIFFCORE_H
#define RSMC_DIFFCORE_H

#include <stdint.h>

#include "image.h"

typedef enum {
    RS_KIND_POSITION = 0,
    RS_KIND_NORMAL,
    RS_KIND_DEPTH,
    RS_KIND_AO,
    RS_KIND_COLOR,
    RS_KIND_FLUX,
    RS_KIND_ALBEDO,
    RS_KIND_LIGHTPOS,
    RS_KIND_EMISSIVE,
    RS_KIND_COUNT
} rs_tol_kind;

/* value: relative (position), degrees (normal) or absolute (the rest). */
typedef struct rs_tol {
    double value;
    double fraction; /* allowed fraction of failing pixels, 0..1 */
} rs_tol;

#define RS_TOL_MAX_OVERRIDES 64

/* Kind defaults plus per-attachment overrides ("PASS.ATTACHMENT" sections). */
typedef struct rs_tol_table {
    rs_tol kind[RS_KIND_COUNT];
    int n_over;
    struct {
        char name[72]; /* "lighting.color" */
        rs_tol tol;
        int has_value, has_fraction;
    } over[RS_TOL_MAX_OVERRIDES];
} rs_tol_table;

/* The default tolerances of `rsmc diff`, measured (docs/EQUIVALENCE.md; table at the top of diffcore.c). */
void rs_tol_defaults(rs_tol_table *t);
/* Applies an INI file: sections are kind names ([normal], [color], ...) or
 * PASS.ATTACHMENT ([lighting.color]); keys "abs" (absolute kinds), "rel"
 * (position), "degrees" (normal), "fraction" (all; 0..1). Errors (one line,
 * "PATH:LINE: key=value: reason", RS_ERR): unreadable file, unknown section
 * or key, bad or negative number, fraction above 1. */
int rs_tol_load_ini(rs_tol_table *t, const char *path);
/* The tolerance for attachment ATT of pass PASS: kind default, then the
 * PASS.ATT section where one was given. */
rs_tol rs_tol_for(const rs_tol_table *t, const char *pass, const char *att);
rs_tol_kind rs_tol_kind_of(const char *attachment); /* unknown names: COLOR */
const char *rs_tol_kind_name(rs_tol_kind k);        /* "position" ... */
const char *rs_tol_unit(rs_tol_kind k);             /* "rel" "deg" "abs" */

typedef struct rs_metrics {
    long n_pix;           /* pixels compared */
    double max_abs;       /* over every channel value */
    double rmse;          /* over every channel value */
    double peak;          /* PSNR peak: max |A|, or 1 where A is all zero */
    double psnr;          /* dB; only meaningful when !identical */
    int identical;        /* every value equal (PSNR infinite) */
    double max_err;       /* largest typed per-pixel error */
    double extent;        /* position: the scene extent used; else 0 */
    long n_fail;          /* pixels with error > tol.value */
    double fail_frac;     /* n_fail / n_pix */
    int worst_x, worst_y; /* pixel with the largest typed error (first in scan order) */
    int channels;
    float worst_a[4], worst_b[4];
    int within; /* fail_frac <= tol.fraction */
} rs_metrics;

/* Compares two layers of equal size and channel count (asserted). ERR, when
 * not NULL, receives w*h per-pixel values error / tol.value (tol.value 0:
 * 0 for equal pixels, 1e30 otherwise). EXTENT > 0 overrides the position
 * extent (ref passes the GPU run's); 0 computes it from A. */
void rs_diff_layers(const rs_layer *a, const rs_layer *b, rs_tol_kind kind, rs_tol tol, double extent,
                    rs_metrics *m, float *err);

/* PSNR over covered pixels: A and B (>= 3 channels) compared on channels
 * 0..2 at the pixels where COVER's alpha (channel 3 of a 4-channel layer,
 * e.g. lighting.indirect, a = 1 where the gather ran) is > 0.5, through
 * rs_diff_layers (kind COLOR, TOL): peak = A's max |rgb| over those pixels,
 * RMSE over their rgb. All three of one size. Returns the covered pixel
 * count; with none, *m is zeroed and m->psnr NAN. */
long rs_diff_covered(const rs_layer *a, const rs_layer *b, const rs_layer *cover, rs_tol tol, rs_metrics *m);

/* The share (0..1) of the pixels of two 8-bit images (W x H x COMPS bytes,
 * e.g. the PNG previews of lighting.color) whose any channel differs by
 * more than THRESH; 0 for an empty image. */
double rs_diff_share8(const uint8_t *a, const uint8_t *b, int w, int h, int comps, int thresh);

/* Position extent: diagonal of the bounding box of the pixels whose alpha
 * (channel 3) > 0.5; 1 when there are none or the layer has < 3 channels. */
double rs_position_extent(const rs_layer *l);

/* Error map to 8-bit RGB (w*h*3): 0 black, up to 1 (= the tolerance) a
 * dark-to-bright blue ramp, above 1 red to yellow (log scale up to 100x),
 * white beyond. */
void rs_diff_heat_rgb(const float *err, int w, int h, uint8_t *out);

/* ---- one diff, as the report sees it ---- */
typedef enum {
    RS_ROW_WITHIN = 0,
    RS_ROW_OVER,    /* over tolerance / not bit-identical (--same) */
    RS_ROW_MISSING, /* pass or attachment missing in one run */
    RS_ROW_MISMATCH /* size or channel count differ */
} rs_row_status;

typedef struct rs_diff_row {
    char pass[32];
    char att[64];
    rs_tol_kind kind;
    rs_tol tol;
    rs_row_status status;
    char note[192];                         /* why it failed, for MISSING/MISMATCH */
    rs_metrics m;                           /* valid for WITHIN/OVER */
    char img_a[160], img_b[160], heat[160]; /* paths relative to the report, "" if none */
} rs_diff_row;

typedef struct rs_diff_result {
    const char *title;             /* "rsmc diff" / "rsmc ref" */
    const char *label_a, *label_b; /* "A", "B" or "GPU", "CPU" */
    const char *run_a, *run_b;
    char info_a[256], info_b[256]; /* backend, variant key, size */
    int same;                      /* --same: bit-identity gate */
    int n_rows;
    rs_diff_row *rows;
    int n_within, n_over;
    char first_diverging[32]; /* pass of the first failing row, "" if none */
} rs_diff_result;

/* Recounts n_within / n_over; first_diverging is the pass of the first
 * failing row (rows are filled in pipeline order). The renderings of a
 * result are in report.h. */
void rs_diff_summarize(rs_diff_result *r);

#endif
