/* scene_model.c — one model file into the scene's flat arrays, via assimp's
 * C API. rs_scene_load_model runs the strict pre-checks here, then
 * rs_scene_import (scene_import.c) runs rs_scene_read_model, the rest of
 * this file, in the import child. Post-processing: triangulate, join
 * identical vertices, smooth normals where the file has none, pre-transform
 * (flattens the node tree into world space; each mesh keeps its name and
 * gets one node of that name), sort by primitive type and validate
 * (out-of-range indices become an error instead of a crash). Only
 * triangles are kept. Output order is fixed by the file: materials in
 * ascending assimp index, meshes in ascending index within a material, so
 * the same file always gives the same bytes. */
#include "mathx.h"
#include "gltf_check.h"
#include "obj_check.h"
#include "ply_check.h"
#include "scene.h"
#include "util.h"

#include <assimp/cimport.h>
#include <assimp/config.h>
#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

/* ---- texture file lookup ------------------------------------------------ */

/* The entry of DIR whose name equals NAME ignoring case; the smallest such
 * name in byte order when several do, so the choice is deterministic. */
static char *find_ci(const char *dir, const char *name)
{
    DIR *dp = opendir(dir);
    if (!dp)
        return NULL;
    char *best = NULL;
    struct dirent *de;
    while ((de = readdir(dp)) != NULL) {
        if (strcasecmp(de->d_name, name) == 0 && (!best || strcmp(de->d_name, best) < 0)) {
            free(best);
            best = rs_strdup(de->d_name);
        }
    }
    closedir(dp);
    return best;
}

/* Resolves REL (relative to BASE, '\\' taken as '/') component by component,
 * each first exactly and then ignoring letter case. NULL if not found. */
static char *resolve_texture(const char *base, const char *rel)
{
    char *r = rs_strdup(rel);
    for (char *p = r; *p; p++)
        if (*p == '\\')
            *p = '/';
    char *cur = r[0] == '/' ? rs_strdup("/") : rs_strdup(base);
    char *save = NULL;
    for (char *comp = strtok_r(r, "/", &save); comp; comp = strtok_r(NULL, "/", &save)) {
        if (strcmp(comp, ".") == 0)
            continue;
        char *next = rs_path_join(cur, comp);
        if (!rs_file_exists(next) && strcmp(comp, "..") != 0) {
            char *ci = find_ci(cur, comp);
            free(next);
            if (!ci) {
                free(cur);
                free(r);
                return NULL;
            }
            next = rs_path_join(cur, ci);
            free(ci);
        }
        free(cur);
        cur = next;
    }
    free(r);
    if (!rs_file_exists(cur) || rs_is_dir(cur)) {
        free(cur);
        return NULL;
    }
    return cur;
}

static void copy_str(char *dst, size_t cap, const char *src)
{
    size_t n = strlen(src);
    if (n >= cap)
        n = cap - 1;
    memcpy(dst, src, n);
    dst[n] = '\0';
}

/* ---- materials ------------------------------------------------------------ */

static int get_color(const struct aiMaterial *m, const char *key, unsigned type, unsigned idx, float out[3])
{
    struct aiColor4D c;
    if (aiGetMaterialColor(m, key, type, idx, &c) != aiReturn_SUCCESS)
        return 0;
    if (!isfinite(c.r) || !isfinite(c.g) || !isfinite(c.b))
        return 0;
    out[0] = c.r;
    out[1] = c.g;
    out[2] = c.b;
    return 1;
}

/* Index of the texture for material M in S->texs (loaded on first use),
 * or -1 (none, or a warning was printed). */
static int material_texture(rs_scene *s, const struct aiScene *ai, const struct aiMaterial *m,
                            const char *model_dir, const char *mat_name)
{
    struct aiString str;
    if (aiGetMaterialTexture(m, aiTextureType_DIFFUSE, 0, &str, NULL, NULL, NULL, NULL, NULL, NULL) !=
            aiReturn_SUCCESS &&
        aiGetMaterialTexture(m, aiTextureType_BASE_COLOR, 0, &str, NULL, NULL, NULL, NULL, NULL, NULL) !=
            aiReturn_SUCCESS)
        return -1;
    if (str.length == 0)
        return -1;
    char *key = NULL;
    const struct aiTexture *emb = NULL;
    if (str.data[0] == '*') {
        char *ep = NULL;
        long k = strtol(str.data + 1, &ep, 10);
        if (*ep != '\0' || k < 0 || (unsigned long)k >= ai->mNumTextures) {
            rs_warn("%s: material '%s': embedded texture %s missing; left untextured", s->model_path,
                    mat_name, str.data);
            return -1;
        }
        emb = ai->mTextures[k];
        key = rs_sprintf("%s%s", s->model_path, str.data);
    } else {
        key = resolve_texture(model_dir, str.data);
        if (!key) {
            rs_warn("%s: material '%s': texture '%s' not found (also ignoring case); left "
                    "untextured",
                    s->model_path, mat_name, str.data);
            return -1;
        }
    }
    for (int i = 0; i < s->n_texs; i++) {
        if (strcmp(s->texs[i].path, key) == 0) {
            free(key);
            return i;
        }
    }
    rs_texture t;
    int rc;
    if (emb && emb->mHeight == 0) {
        rc = rs_texture_load_memory(&t, key, emb->pcData, emb->mWidth);
    } else if (emb) {
        /* uncompressed aiTexel (b g r a), first row the top of the image */
        size_t n = (size_t)emb->mWidth * emb->mHeight;
        uint8_t *rgba = rs_malloc(n * 4);
        for (size_t i = 0; i < n; i++) {
            rgba[i * 4 + 0] = emb->pcData[i].r;
            rgba[i * 4 + 1] = emb->pcData[i].g;
            rgba[i * 4 + 2] = emb->pcData[i].b;
            rgba[i * 4 + 3] = emb->pcData[i].a;
        }
        rc = rs_texture_from_rgba8(&t, key, rgba, (int)emb->mWidth, (int)emb->mHeight, 1);
        free(rgba);
    } else {
        rc = rs_texture_load_file(&t, key);
    }
    free(key);
    if (rc != RS_OK)
        return -1;
    s->texs = rs_realloc(s->texs, sizeof *s->texs * (s->n_texs + 1));
    s->texs[s->n_texs] = t;
    return s->n_texs++;
}

static void fill_material(rs_scene *s, const struct aiScene *ai, const struct aiMaterial *m,
                          const char *model_dir, rs_material *out)
{
    memset(out, 0, sizeof *out);
    struct aiString name;
    if (aiGetMaterialString(m, AI_MATKEY_NAME, &name) == aiReturn_SUCCESS)
        copy_str(out->name, sizeof out->name, name.data);
    out->texture = -1;
    /* glTF's base colour first (what a glTF file names); the formats
     * without one give the diffuse colour. */
    int has_base = get_color(m, AI_MATKEY_BASE_COLOR, out->kd);
    /* assimp's stand-in when the file names no material (an OBJ without
     * MTL, a PLY). glTF materials need no name: one with a base colour is
     * no stand-in, its colour must not be lost. */
    if (strcmp(out->name, AI_DEFAULT_MATERIAL_NAME) == 0 || (out->name[0] == '\0' && !has_base)) {
        out->kd[0] = out->kd[1] = out->kd[2] = 0.8f;
        return;
    }
    if (!has_base && !get_color(m, AI_MATKEY_COLOR_DIFFUSE, out->kd))
        out->kd[0] = out->kd[1] = out->kd[2] = 0.8f;
    int has_ks = get_color(m, AI_MATKEY_COLOR_SPECULAR, out->ks);
    get_color(m, AI_MATKEY_COLOR_EMISSIVE, out->ke);
    /* Shininess only with a specular colour: assimp makes one up from
     * glTF's roughness, which we ignore (docs/DESIGN.md, glTF materials). */
    float ns = 0.0f;
    if (has_ks && aiGetMaterialFloatArray(m, AI_MATKEY_SHININESS, &ns, NULL) == aiReturn_SUCCESS &&
        isfinite(ns) && ns > 0.0f)
        out->ns = ns;
    out->texture = material_texture(s, ai, m, model_dir, out->name);
}

/* ---- hiding ----------------------------------------------------------------- */

static int name_hidden(const rs_model_opts *o, const char *name, int *used)
{
    int hit = 0;
    for (int i = 0; i < o->n_hide; i++) {
        if (name[0] && strcasecmp(o->hide[i], name) == 0) {
            used[i] = 1;
            hit = 1;
        }
    }
    return hit;
}

static void mark_nodes(const struct aiNode *n, const rs_model_opts *o, int *hidden, int *used)
{
    if (name_hidden(o, n->mName.data, used))
        for (unsigned i = 0; i < n->mNumMeshes; i++)
            hidden[n->mMeshes[i]] = 1;
    for (unsigned i = 0; i < n->mNumChildren; i++)
        mark_nodes(n->mChildren[i], o, hidden, used);
}

/* ---- the loader ----------------------------------------------------------- */

static void to_world(const rs_model_opts *o, const struct aiVector3D *v, float scale, float out[3])
{
    float x = v->x, y = v->y, z = v->z;
    if (o->up_z) {
        out[0] = x * scale;
        out[1] = z * scale;
        out[2] = -y * scale;
    } else {
        out[0] = x * scale;
        out[1] = y * scale;
        out[2] = z * scale;
    }
}

static int vec_ok(const float v[3])
{
    return isfinite(v[0]) && isfinite(v[1]) && isfinite(v[2]);
}

/* Two steps: read and validate, check the faces, then post-process.
 * assimp's triangulation asserts (abort()) on a face without indices, which
 * its PLY reader accepts ("0" as a face's list count, found by
 * tests/fuzz/fuzz_model), so such files are refused before it runs. */
static int faces_have_indices(const struct aiScene *ai, const char *path)
{
    for (unsigned i = 0; i < ai->mNumMeshes; i++) {
        const struct aiMesh *m = ai->mMeshes[i];
        for (unsigned f = 0; m && f < m->mNumFaces; f++) {
            if (m->mFaces[f].mNumIndices == 0 || !m->mFaces[f].mIndices) {
                rs_error("%s: cannot load: mesh %u face %u has no vertex indices", path, i, f);
                return 0;
            }
        }
    }
    return 1;
}

/* assimp's error as our line; its std::bad_alloc (it catches the
 * exception) in the words the parent uses for a child out of memory */
static void import_error(const char *path)
{
    const char *e = aiGetErrorString();
    if (strstr(e, "bad_alloc"))
        rs_error("%s: cannot load: the importer ran out of memory", path);
    else
        rs_error("%s: cannot load: %s", path, e);
}

/* The post-processed assimp scene of PATH (aiReleaseImport), or NULL after
 * one error line. */
static const struct aiScene *import_model(const char *path)
{
    unsigned flags = aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_GenSmoothNormals |
                     aiProcess_PreTransformVertices | aiProcess_SortByPType | aiProcess_ValidateDataStructure;
    /* Generated normals smooth only across edges under 60 degrees, so the
     * boxes of the Cornell box and the furniture of the conference room keep
     * their hard edges (assimp's default, 175, rounds a cube into a ball). */
    struct aiPropertyStore *props = aiCreatePropertyStore();
    aiSetImportPropertyFloat(props, AI_CONFIG_PP_GSN_MAX_SMOOTHING_ANGLE, 60.0f);
    const struct aiScene *ai =
        aiImportFileExWithProperties(path, aiProcess_ValidateDataStructure, NULL, props);
    aiReleasePropertyStore(props);
    if (!ai) {
        import_error(path);
        return NULL;
    }
    if (!faces_have_indices(ai, path)) {
        aiReleaseImport(ai);
        return NULL;
    }
    ai = aiApplyPostProcessing(ai, flags); /* frees the scene when it fails */
    if (!ai) {
        import_error(path);
        return NULL;
    }
    if (!ai->mRootNode) {
        aiReleaseImport(ai);
        rs_error("%s: no triangles", path);
        return NULL;
    }
    return ai;
}

/* What one load owns until it is done (model_free). */
typedef struct model_load {
    const struct aiScene *ai;
    int *hidden;          /* per assimp mesh: left out by hide */
    unsigned char *bad_n; /* per emitted vertex: no usable normal in the file */
    char *model_dir;
} model_load;

static void model_free(model_load *ml)
{
    if (ml->ai)
        aiReleaseImport(ml->ai);
    free(ml->hidden);
    free(ml->bad_n);
    free(ml->model_dir);
}

/* The meshes [model] hide leaves out, by node, mesh or material name; a hide
 * name that matches nothing is worth a warning. */
static int *hidden_meshes(const struct aiScene *ai, const rs_model_opts *o)
{
    unsigned nm = ai->mNumMeshes;
    int *hidden = rs_calloc(nm ? nm : 1, sizeof *hidden);
    int *used = rs_calloc(o->n_hide ? o->n_hide : 1, sizeof *used);
    mark_nodes(ai->mRootNode, o, hidden, used);
    for (unsigned i = 0; i < nm; i++) {
        const struct aiMesh *m = ai->mMeshes[i];
        struct aiString mn = {0};
        if (m->mMaterialIndex < ai->mNumMaterials)
            aiGetMaterialString(ai->mMaterials[m->mMaterialIndex], AI_MATKEY_NAME, &mn);
        if (name_hidden(o, m->mName.data, used) | name_hidden(o, mn.data, used))
            hidden[i] = 1;
    }
    for (int i = 0; i < o->n_hide; i++)
        if (!used[i])
            rs_warn("%s: hide = %s matches no mesh, node or material", o->path, o->hide[i]);
    free(used);
    return hidden;
}

/* Counts what we may emit and sizes the arrays once; counts the hidden
 * triangles. Error when nothing (or too much) is left. */
static int size_arrays(rs_scene *s, model_load *ml, const char *path)
{
    const struct aiScene *ai = ml->ai;
    size_t max_v = 0, max_i = 0;
    for (unsigned i = 0; i < ai->mNumMeshes; i++) {
        const struct aiMesh *m = ai->mMeshes[i];
        if (!(m->mPrimitiveTypes & aiPrimitiveType_TRIANGLE) || m->mMaterialIndex >= ai->mNumMaterials)
            continue;
        size_t tris = 0;
        for (unsigned f = 0; f < m->mNumFaces; f++)
            tris += m->mFaces[f].mNumIndices == 3;
        if (ml->hidden[i]) {
            s->n_hidden_tris += (uint32_t)tris;
            continue;
        }
        max_v += m->mNumVertices;
        max_i += tris * 3;
    }
    if (max_i == 0 || max_v > UINT32_MAX || max_i > UINT32_MAX) {
        rs_error("%s: no triangles%s", path,
                 max_i              ? " (too many)"
                 : s->n_hidden_tris ? " left after hide"
                                    : "");
        return RS_ERR;
    }
    s->verts = rs_malloc(max_v * sizeof *s->verts);
    s->indices = rs_malloc(max_i * sizeof *s->indices);
    ml->bad_n = rs_calloc(max_v, 1);
    return RS_OK;
}

/* Vertex V of mesh M in world space; a normal that cannot be normalized is
 * zeroed and marked in BAD_N for the face-normal fallback. */
static void emit_vertex(const rs_model_opts *o, const struct aiMesh *m, unsigned v, rs_vertex *out,
                        unsigned char *bad_n)
{
    to_world(o, &m->mVertices[v], o->scale, out->pos);
    int nok = 0;
    if (m->mNormals) {
        to_world(o, &m->mNormals[v], 1.0f, out->normal);
        double l = sqrt((double)out->normal[0] * out->normal[0] + (double)out->normal[1] * out->normal[1] +
                        (double)out->normal[2] * out->normal[2]);
        if (isfinite(l) && l > 1e-20) {
            for (int k = 0; k < 3; k++)
                out->normal[k] = (float)(out->normal[k] / l);
            nok = 1;
        }
    }
    if (!nok) {
        *bad_n = 1;
        out->normal[0] = out->normal[1] = out->normal[2] = 0.0f;
    }
    out->uv[0] = out->uv[1] = 0.0f;
    if (m->mTextureCoords[0]) {
        out->uv[0] = m->mTextureCoords[0][v].x;
        out->uv[1] = m->mTextureCoords[0][v].y;
        if (!isfinite(out->uv[0]) || !isfinite(out->uv[1]))
            out->uv[0] = out->uv[1] = 0.0f;
    }
}

/* Face FC of a mesh whose vertices start at BASE: kept unless its indices
 * are out of range or it is degenerate; adds its area-weighted normal to
 * its vertices without a usable normal. */
static void emit_face(rs_scene *s, const struct aiFace *fc, unsigned n_verts, uint32_t base,
                      const unsigned char *bad_n)
{
    uint32_t t[3];
    int ok = 1;
    for (int k = 0; k < 3; k++) {
        ok &= fc->mIndices[k] < n_verts;
        t[k] = base + fc->mIndices[k];
    }
    const float *p0 = ok ? s->verts[t[0]].pos : NULL, *p1 = ok ? s->verts[t[1]].pos : NULL,
                *p2 = ok ? s->verts[t[2]].pos : NULL;
    if (!ok || !vec_ok(p0) || !vec_ok(p1) || !vec_ok(p2)) {
        s->n_degenerate++;
        return;
    }
    double e1[3], e2[3], c[3];
    for (int k = 0; k < 3; k++) {
        e1[k] = (double)p1[k] - p0[k];
        e2[k] = (double)p2[k] - p0[k];
    }
    c[0] = e1[1] * e2[2] - e1[2] * e2[1];
    c[1] = e1[2] * e2[0] - e1[0] * e2[2];
    c[2] = e1[0] * e2[1] - e1[1] * e2[0];
    if (c[0] == 0.0 && c[1] == 0.0 && c[2] == 0.0) {
        s->n_degenerate++;
        return;
    }
    for (int k = 0; k < 3; k++)
        if (bad_n[t[k]])
            for (int j = 0; j < 3; j++)
                s->verts[t[k]].normal[j] += (float)c[j];
    memcpy(&s->indices[s->n_indices], t, sizeof t);
    s->n_indices += 3;
}

static void emit_mesh(rs_scene *s, const rs_model_opts *o, const struct aiMesh *m, unsigned char *bad_n)
{
    uint32_t base = s->n_verts;
    for (unsigned v = 0; v < m->mNumVertices; v++)
        emit_vertex(o, m, v, &s->verts[base + v], &bad_n[base + v]);
    s->n_verts += m->mNumVertices;
    for (unsigned f = 0; f < m->mNumFaces; f++)
        if (m->mFaces[f].mNumIndices == 3)
            emit_face(s, &m->mFaces[f], m->mNumVertices, base, bad_n);
}

/* Materials in ascending assimp index, each one draw of its visible
 * triangle meshes (in ascending index); a material without triangles is
 * left out. */
static void emit_materials(rs_scene *s, const rs_model_opts *o, model_load *ml)
{
    const struct aiScene *ai = ml->ai;
    for (unsigned mat = 0; mat < ai->mNumMaterials; mat++) {
        uint32_t first = s->n_indices;
        for (unsigned i = 0; i < ai->mNumMeshes; i++) {
            const struct aiMesh *m = ai->mMeshes[i];
            if (!ml->hidden[i] && m->mMaterialIndex == mat && (m->mPrimitiveTypes & aiPrimitiveType_TRIANGLE))
                emit_mesh(s, o, m, ml->bad_n);
        }
        if (s->n_indices > first) {
            s->draws = rs_realloc(s->draws, sizeof *s->draws * (s->n_draws + 1));
            s->mats = rs_realloc(s->mats, sizeof *s->mats * (s->n_mats + 1));
            fill_material(s, ai, ai->mMaterials[mat], ml->model_dir, &s->mats[s->n_mats]);
            s->draws[s->n_draws] = (rs_draw){first, s->n_indices - first, s->n_mats};
            s->n_draws++;
            s->n_mats++;
        }
    }
}

/* Vertices without a normal in the file now hold the sum of their faces'
 * normals; normalized, or up (+y) where that sum is zero. */
static void fix_normals(rs_scene *s, const unsigned char *bad_n)
{
    for (uint32_t v = 0; v < s->n_verts; v++) {
        if (!bad_n[v])
            continue;
        float *n = s->verts[v].normal;
        rs_vec3_normalize(n);
        if (!vec_ok(n) || (n[0] == 0.0f && n[1] == 0.0f && n[2] == 0.0f)) {
            n[0] = 0.0f;
            n[1] = 1.0f;
            n[2] = 0.0f;
        }
    }
}

/* Bounding box, centre and radius of the kept triangles; error when no
 * triangle is left or the box is empty. */
static int scene_bounds(rs_scene *s, const char *path)
{
    if (s->n_indices == 0) {
        rs_error("%s: no triangles (all %u degenerate)", path, s->n_degenerate);
        return RS_ERR;
    }
    for (int k = 0; k < 3; k++) {
        s->bmin[k] = INFINITY;
        s->bmax[k] = -INFINITY;
    }
    for (uint32_t i = 0; i < s->n_indices; i++) {
        const float *p = s->verts[s->indices[i]].pos;
        for (int k = 0; k < 3; k++) {
            if (p[k] < s->bmin[k])
                s->bmin[k] = p[k];
            if (p[k] > s->bmax[k])
                s->bmax[k] = p[k];
        }
    }
    double d2 = 0.0;
    for (int k = 0; k < 3; k++) {
        s->center[k] = 0.5f * (s->bmin[k] + s->bmax[k]);
        double e = (double)s->bmax[k] - s->bmin[k];
        d2 += e * e;
    }
    s->radius = (float)(0.5 * sqrt(d2));
    if (!(s->radius > 0.0f) || !isfinite(s->radius)) {
        rs_error("%s: no triangles (bounding box is empty)", path);
        return RS_ERR;
    }
    return RS_OK;
}

/* Parse (assimp), select (hide), size, emit, then validate (normals and
 * bounds). On error the caller frees what S holds. */
int rs_scene_read_model(rs_scene *s, const rs_model_opts *o)
{
    copy_str(s->model_path, sizeof s->model_path, o->path);
    model_load ml = {0};
    int rc = RS_ERR;
    if (!(ml.ai = import_model(o->path)))
        goto done;
    ml.hidden = hidden_meshes(ml.ai, o);
    if (size_arrays(s, &ml, o->path) != RS_OK)
        goto done;
    ml.model_dir = rs_dirname(o->path);
    emit_materials(s, o, &ml);
    fix_normals(s, ml.bad_n);
    rc = scene_bounds(s, o->path);
done:
    model_free(&ml);
    return rc;
}

/* The strict pre-checks of the formats assimp mishandles most (OBJ, PLY,
 * glTF), here in the calling process (the fuzzer sees them), then the
 * import itself, isolated (scene_import.c). The format is the extension's,
 * as assimp picks its reader by extension first; a file whose extension
 * names no reader goes to the reader whose signature it matches, checked
 * by nothing but the isolation. */
int rs_scene_load_model(rs_scene *s, const rs_model_opts *o)
{
    char ext[16];
    rs_extension(o->path, ext, sizeof ext);
    int obj = strcmp(ext, "obj") == 0, ply = strcmp(ext, "ply") == 0,
        gltf = strcmp(ext, "gltf") == 0 || strcmp(ext, "glb") == 0;
    size_t len = 0;
    /* an unreadable file is the importer's to name */
    char *d = obj || ply || gltf ? rs_read_file_quiet(o->path, &len) : NULL;
    int rc = RS_OK;
    if (d && obj)
        rc = rs_obj_check_model(o->path, d, len);
    else if (d && ply)
        rc = rs_ply_check_data(o->path, (const unsigned char *)d, len);
    else if (d && gltf)
        rc = rs_gltf_check_data(o->path, (const unsigned char *)d, len);
    free(d);
    if (rc != RS_OK) {
        copy_str(s->model_path, sizeof s->model_path, o->path);
        return RS_ERR;
    }
    return rs_scene_import(s, o);
}
