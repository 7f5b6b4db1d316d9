/* backend.h — the one interface every rendering backend implements
 * (GLFW's platform-struct model). The core (run.c) never includes a GL or
 * Vulkan header; it talks to a backend only through rt_backend.
 *
 * Memory layout convention: attachment data crossing this interface is
 * float, interleaved (4 channels for RGBA formats, 1 for R and depth), in
 * MEMORY order: row 0 holds NDC y = -1 (the bottom of the view). The core
 * flips rows when saving (saved images have the top row first).
 */
#ifndef RSMC_BACKEND_H
#define RSMC_BACKEND_H

#include "frame.h"
#include "manifest.h"
#include "scene.h"

typedef struct rt_device rt_device; /* backend-private */

typedef struct rt_backend_desc {
    const rt_manifest *manifest; /* pass list, formats, bindings, shader code */
    const rs_scene *scene;       /* geometry, materials, textures (uploaded once) */
    int width, height;           /* screen-sized attachments */
    int rsm_size;                /* rsm-sized attachments (square) */
    int validate;                /* vk: enable VK_LAYER_KHRONOS_validation; any message fails */
    const char *origin;          /* optional: the scene path, to name it in size errors
                                    ("SCENE: width=N: beyond the driver's limit M") */
    int glsl410;                 /* gl: compile the manifest's GLSL 4.10 sources (gen --glsl 410)
                                    and bind blocks and samplers by name; 0 = GLSL 4.50 */
} rt_backend_desc;

typedef struct rt_device_info {
    char api[32];          /* "OpenGL" / "Vulkan" */
    char vendor[256];      /* GL_VENDOR / vendorID */
    char renderer[256];    /* GL_RENDERER / deviceName */
    char version[256];     /* GL_VERSION / apiVersion "1.3.230" */
    char driver_name[256]; /* Vulkan driverName ("" for GL) */
    char driver_info[256]; /* Vulkan driverInfo ("" for GL) */
    int max_texture_size;  /* GL_MAX_TEXTURE_SIZE / maxImageDimension2D */
} rt_device_info;

typedef struct rt_backend {
    const char *name; /* "gl", "gl-spirv", "vk", "null" */
    /* Opens the API headless, uploads geometry/materials/textures, creates
     * every attachment (the manifest's formats and clear values), every
     * pipeline/program and the uniform buffers. Nothing is allocated per frame
     * afterwards. Errors: one line "BACKEND: what: detail", RS_ERR. */
    int (*create)(const rt_backend_desc *desc, rt_device **out);
    /* Records/executes passes first_pass .. n_passes-1 of one frame with FRAME
     * uniforms, waits for completion, writes each executed pass's GPU time in
     * milliseconds to pass_ms[i] (timer/timestamp queries). */
    int (*render)(rt_device *dev, const rs_frame_ubo *frame, int first_pass, double *pass_ms);
    /* Replaces the contents of an attachment (for --inputs-from). DATA in the
     * format described above. */
    int (*upload)(rt_device *dev, int pass, int attachment, const float *data);
    /* Reads an attachment back into DST (w * h * channels floats). */
    int (*read)(rt_device *dev, int pass, int attachment, float *dst);
    void (*info)(rt_device *dev, rt_device_info *out);
    void (*destroy)(rt_device *dev);
} rt_backend;

extern const rt_backend rt_gl_backend;      /* runtime/gl.c: GLSL 4.50 sources */
extern const rt_backend rt_glspirv_backend; /* runtime/gl.c: GL SPIR-V via glSpecializeShader */
extern const rt_backend rt_vk_backend;      /* runtime/vk.c: lavapipe, libvulkan dlopen'ed */
extern const rt_backend rt_null_backend;    /* runtime/null.c: no driver; attachments hold clear values */

/* Backend by name, or NULL. */
const rt_backend *rt_backend_find(const char *name);

/* Fills the Material block of material slot SLOT: slots 0..n_mats-1 are the
 * scene's materials, slot n_mats the default grey (0.8) used by draws
 * without a valid material. Shared by every backend so all upload the same
 * bytes. */
void rt_material_ubo_fill(const rs_scene *s, int slot, rs_material_ubo *u);

#endif
