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
    char name[64];       /* attachment name, e.g. "position" */
    int channels;        /* 1..4 */
    char chan[4][4];     /* channel suffixes: "R","G","B","A" or "Z" or "Y" */
    int w, h;
    float *data;         /* w * h * channels, owned */
} rs_layer;

/* Allocates data (zeroed) and names channels by count/kind:
 * kind "depth" -> Z, channels 1 otherwise -> Y, 4 -> RGBA. */
void rs_layer_init(rs_layer *l, const char *name, int w, int h, int channels, int is_depth);
void rs_layer_free(rs_layer *l);
void rs_layers_free(rs_layer *l, int n);

/* Writes one EXR holding all layers (ZIP compression, deterministic bytes).
 * Writes PATH.tmp-PID and renames. */
int rs_exr_write(const char *path, const rs_layer *layers, int n);
/* Reads every layer back, grouping "NAME.CH" channels into layers in file
 * order of first appearance; channels ordered R,G,B,A. *layers malloc'd. */
int rs_exr_read(const char *path, rs_layer **layers, int *n);

/* 8-bit RGB or RGBA PNG, first row = top. Atomic. */
int rs_png_write(const char *path, int w, int h, int comps, const uint8_t *pixels);
int rs_png_read(const char *path, int *w, int *h, int *comps, uint8_t **pixels);

/* Preview mapping of a layer to 8-bit RGB (w*h*3 into out):
 *   "position": bounding box of non-background pixels to [0,1]
 *   "normal":   n * 0.5 + 0.5
 *   "depth":    min..max of values < 1 to dark..bright; 1.0 black
 *   "ao":       grey
 *   "color"/"flux"/"albedo"/other: Reinhard tone map for HDR, sRGB encode
 * KIND chooses; NULL picks by layer name. */
void rs_preview(const rs_layer *l, const char *kind, uint8_t *out);

/* The five-panel sheet (source figure 1): RSM depth, RSM position, RSM
 * normal, RSM flux, final image, each scaled to PANEL x PANEL, side by side. */
int rs_overview_write(const char *path, const rs_layer *rsm_depth, const rs_layer *rsm_pos,
                      const rs_layer *rsm_normal, const rs_layer *rsm_flux,
                      const rs_layer *final_color, int panel);

#endif
