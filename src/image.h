/* image.h — float images: multi-layer EXR files (OpenEXR core C API),
 * PNG previews (libpng), the overview sheet.
 *
 * Layer/channel naming (SPEC §5): a layer is one attachment; its channels
 * are saved as "ATTACHMENT.CHANNEL" with CHANNEL one of R G B A (colour
 * formats), Z (depth), Y (single-channel such as ao). All channels are
 * written as 32-bit FLOAT (half values convert exactly). Pixel data is
 * interleaved, first row = top of the view. */
#ifndef RSMC_IMAGE_H
#define RSMC_IMAGE_H

#include <stdint.h>

typedef struct rs_layer {
    char name[64];   /* attachment name, e.g. "position" */
    int channels;    /* 1..4 */
    char chan[4][4]; /* channel suffixes: "R","G","B","A" or "Z" or "Y" */
    int w, h;
    float *data; /* w * h * channels, owned */
} rs_layer;

/* Allocates data (zeroed) and names channels by count/kind:
 * kind "depth" -> Z, channels 1 otherwise -> Y, 4 -> RGBA. */
void rs_layer_init(rs_layer *l, const char *name, int w, int h, int channels, int is_depth);
void rs_layer_free(rs_layer *l);
/* Frees the data of N layers and then the array L itself (as returned by
 * rs_exr_read). NULL is allowed. */
void rs_layers_free(rs_layer *l, int n);
/* Index of the layer named NAME in LAYERS[0..N), or -1. */
int rs_layer_find(const rs_layer *layers, int n, const char *name);
/* Flips the rows of L in place (top-first <-> bottom-first). */
void rs_layer_flip_rows(rs_layer *l);

/* Writes one EXR holding all layers (ZIP compression, deterministic bytes).
 * Writes PATH.tmp-PID and renames. One scanline part, INCREASING_Y (the
 * first row of each layer's data is the top scanline), every channel FLOAT.
 * The header's channel list is sorted by name (as EXR requires), so in the
 * file the layers appear in alphabetical order: depth.Z, flux.A, flux.B, ...
 * All layers must share one size; layer + channel names must be unique.
 * A layer named "" is written with bare channel names ("R", "G", ...).
 * Errors: "PATH: cannot write: ...", "PATH: <OpenEXR message>". */
int rs_exr_write(const char *path, const rs_layer *layers, int n);
/* Reads every layer back, grouping "NAME.CH" channels into layers in file
 * order of first appearance; channels ordered R,G,B,A. *layers malloc'd
 * (free with rs_layers_free). A channel without a '.' belongs to the layer
 * named "". HALF and FLOAT channels are read as float; part 0 only; rows
 * top-first. Errors: "PATH: cannot read: ...", "PATH: not an OpenEXR file",
 * "PATH: <OpenEXR message>"; nothing is allocated on error. */
int rs_exr_read(const char *path, rs_layer **layers, int *n);

/* 8-bit RGB or RGBA PNG, first row = top. Atomic. No tIME chunk (the bytes
 * depend only on the pixels); an sRGB chunk is written. */
int rs_png_write(const char *path, int w, int h, int comps, const uint8_t *pixels);
/* Reads any PNG as 8-bit RGB (comps 3) or RGBA (comps 4, when the file has
 * alpha); *pixels malloc'd (free()). Errors: "PATH: cannot read: ...",
 * "PATH: not a PNG file", "PATH: <libpng message>". */
int rs_png_read(const char *path, int *w, int *h, int *comps, uint8_t **pixels);

/* Preview mapping of a layer to 8-bit RGB (w*h*3 into out), same row order
 * as the layer:
 *   "position": per-channel min..max over non-background pixels (all
 *               channels 0) to 0..255; background black
 *   "normal":   n * 0.5 + 0.5 (clamped); background (xyz = 0) black
 *   "depth":    min..max of values < 1 to bright..dark (near = 255,
 *               far = 40); values >= 1 black
 *   "ao":       grey, clamp [0,1]
 *   "lightpos": rgb = u, v, z clamped to [0,1] (no sRGB)
 *   "albedo"/"flux"/"emissive": clamp [0,1], sRGB encode
 *   "color"/other: Reinhard x/(1+x) per channel, sRGB encode
 * 1-channel layers repeat the value on r, g, b. NaN pixels are magenta.
 * KIND chooses; NULL picks by layer name (substring, in the order
 * lightpos, position, normal, depth, albedo, flux, emissive, color, ao,
 * display; "display" is already display-encoded and is written as is). */
void rs_preview(const rs_layer *l, const char *kind, uint8_t *out);

/* The overview sheet: N panels (the pass table's "overview" entries; by
 * default the source's figure 1: RSM depth, position, normal, flux and the
 * final image), each scaled to fit PANEL x PANEL (aspect kept, box filter
 * when shrinking, nearest when enlarging), side by side with
 * RS_OVERVIEW_GUTTER-pixel dark gutters around and between them and a
 * label strip (built-in 5x7 font) under them. Each panel is previewed by
 * its layer's name (rs_preview with KIND NULL); a NULL layer leaves its
 * panel empty. Image size: rs_overview_size(). RGB PNG. */
#define RS_OVERVIEW_GUTTER 4
#define RS_OVERVIEW_MAX_PANELS 16
typedef struct rs_overview_panel {
    const rs_layer *layer;
    const char *label;
} rs_overview_panel;
void rs_overview_size(int n_panels, int panel, int *w, int *h);
int rs_overview_write(const char *path, const rs_overview_panel *panels, int n_panels, int panel);

/* Heat map of per-pixel errors (w*h floats, row order kept) to 8-bit RGB:
 * t = err / scale clamped to [0,1] along black -> blue -> red -> yellow ->
 * white; NaN -> magenta (255,0,255). scale <= 0: any err > 0 is white. */
void rs_heatmap(const float *err, int w, int h, float scale, uint8_t *rgb_out);

/* sRGB transfer function of a linear value (clamped to [0,1]) to 0..255. */
uint8_t rs_srgb8(float linear);

#endif
