/* scene.h — a scene: one model (assimp) plus camera, light and render
 * settings from a scene INI (SPEC §6), everything left out framed from the
 * bounding box. rs_scene_load() returns a scene that owns all its arrays;
 * rs_scene_free() releases all of it. */
#ifndef RSMC_SCENE_H
#define RSMC_SCENE_H

#include <stdint.h>

typedef struct rs_vertex {
    float pos[3];    /* world space, +y up (after up = z rotation and scale) */
    float normal[3]; /* unit; smooth normals generated where the model has none */
    float uv[2];     /* OpenGL convention: v = 0 at the bottom of the image */
} rs_vertex;

typedef struct rs_material {
    char name[128];
    float kd[3], ks[3], ke[3]; /* linear */
    float ns;                  /* shininess */
    int texture;               /* index into textures, -1 = none */
} rs_material;

/* A contiguous index range drawn with one material. */
typedef struct rs_draw {
    uint32_t first_index, index_count;
    int material;
} rs_draw;

/* RGBA8 sRGB-encoded texture with its full mip chain made on the CPU
 * (box filter in linear light), level 0 first. Rows bottom-up (row 0 is v = 0),
 * as glTexImage2D expects; Vulkan uploads the same bytes. */
typedef struct rs_texture {
    char path[1024];
    int levels;
    int w[16], h[16];
    uint8_t *pixels[16];
} rs_texture;

typedef struct rs_scene {
    char path[1024];       /* the INI or model path given */
    char model_path[1024]; /* the model file actually loaded */
    rs_vertex *verts;
    uint32_t n_verts;
    uint32_t *indices;
    uint32_t n_indices; /* triangles = n_indices / 3 */
    rs_draw *draws;     /* sorted by material */
    int n_draws;
    rs_material *mats;
    int n_mats;
    rs_texture *texs;
    int n_texs;

    float bmin[3], bmax[3];  /* bounding box of the drawn (not hidden) geometry */
    float center[3], radius; /* bounding sphere: box centre, half diagonal */

    /* [camera] */
    float eye[3], target[3], up[3];
    float fov, znear, zfar;
    /* [light] */
    float light_dir[3];    /* normalized: the way light travels */
    float light_color[3];  /* E_L */
    float ambient;         /* scale of lighting.ambient, default 1 */
    int light_has_extents; /* [light] width/depth given */
    float light_width;     /* W (world units); default 2 * radius */
    float light_depth;     /* D = far - near; default 2 * radius */
    float light_center[3]; /* c; default the sphere centre */
    /* [render] */
    float background[3];
    int width, height; /* default 512 x 512 */

    /* Load statistics (additive). */
    uint32_t n_degenerate;  /* zero-area or non-finite triangles dropped */
    uint32_t n_hidden_tris; /* triangles left out by [model] hide */
    double load_seconds;    /* wall time of rs_scene_load */
} rs_scene;

/* Loads a scene INI (.ini) or a bare model (.obj .ply .gltf .glb ...).
 * Errors (one line, "FILE:LINE: key=value: reason" or "MODEL: reason"):
 * missing file, unknown section/key, bad number, model without triangles. */
int rs_scene_load(const char *path, rs_scene *out);
void rs_scene_free(rs_scene *s);
/* What rs_scene_load checks before it reads the model, without reading it:
 * a scene INI parses (every key and value) and names a model file that is
 * there; any other path is a file that is there. RS_OK, or RS_ERR with one
 * line printed ("INI:LINE: model.path=...: FILE: cannot load: no such
 * file"). For planners (rsmc matrix) that must not load every model. */
int rs_scene_check(const char *path);

/* Light matrices (SPEC §2): eye at c - d * D/2, looking along d, width W,
 * depth range [0, D] -> [0,1]. Writes light view_proj. The light's up
 * vector is +y, or -z when |d.y| > 0.99 (light straight up or down). */
void rs_scene_light_matrix(const rs_scene *s, float out[16]);

/* ---- Internal to src/scene*.c (not a contract for other modules). ---- */
#include <stddef.h>
/* What [model] asks of the model loader (scene_model.c). */
typedef struct rs_model_opts {
    const char *path; /* model file */
    int up_z;         /* rotate +z up to +y up: (x, y, z) -> (x, z, -y) */
    float scale;      /* uniform scale of positions */
    char **hide;      /* names of meshes / nodes / materials to leave out */
    int n_hide;
} rs_model_opts;
/* Fills verts, indices, draws, mats, texs, bmin/bmax, center/radius,
 * n_degenerate, n_hidden_tris and model_path of S. On error prints one line
 * ("MODEL: reason") and returns RS_ERR; the caller frees what S holds.
 * rs_scene_load_model runs the strict pre-checks (OBJ, PLY, glTF) here,
 * then rs_scene_import. */
int rs_scene_load_model(rs_scene *s, const rs_model_opts *o);
/* rs_scene_read_model (the assimp import, our conversion and the texture
 * decoding: everything that reads the untrusted file with code we cannot
 * vouch for) in a child process (scene_import.c, src/isolate.h), the
 * scene's arrays sent back and checked here. A crash, a timeout or running
 * out of memory in the child is one line "MODEL: cannot load: the importer
 * crashed (signal 11)" (timed out after N s, ran out of memory). The
 * child's warnings are printed here, in their order, then its error line.
 * Environment: RSMC_IMPORT_TIMEOUT_S (default 120), RSMC_IMPORT_MEMORY_MB
 * (default three quarters of the memory; 0: no limit), RSMC_IMPORT_INPROCESS=1
 * (no child: for a debugger). */
int rs_scene_import(rs_scene *s, const rs_model_opts *o);
/* The same work in this process. */
int rs_scene_read_model(rs_scene *s, const rs_model_opts *o);
/* The import child's answer: S's model fields into FD (0, or -1 when a
 * write fails); and back from LEN bytes in FD into S, every size and index
 * checked: NULL, or what is wrong (the caller frees what S holds). */
int rs_scene_write_answer(int fd, const rs_scene *s);
const char *rs_scene_read_answer(int fd, uint64_t len, rs_scene *s);
/* ON: the import child stays for the next load (a fuzzer's thousands of
 * loads a second); off (the default): one child per load. */
void rs_scene_import_keep_warm(int on);
/* Textures (scene_texture.c). A failed load warns (rs_warn) and returns
 * RS_ERR leaving T empty. */
int rs_texture_load_file(rs_texture *t, const char *path);
int rs_texture_load_memory(rs_texture *t, const char *name, const void *data, size_t len);
/* Copies W x H RGBA8 (rows flipped when FLIP) and builds the mip chain. */
int rs_texture_from_rgba8(rs_texture *t, const char *name, const uint8_t *rgba, int w, int h, int flip);
void rs_texture_free(rs_texture *t);

#endif
