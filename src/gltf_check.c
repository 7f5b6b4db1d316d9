/* gltf_check.c — see gltf_check.h. The file is parsed once with cJSON;
 * each top-level array is then checked in the order its references point
 * (buffers before bufferViews before accessors before meshes), keeping the
 * few numbers the later checks need. */
#include "gltf_check.h"

#include "util.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#define U32_MAX 4294967295.0
/* external buffers up to this size are read, so that index values are
 * checked too; larger ones only by their size */
#define READ_MAX (256u << 20)

typedef struct view {
    int buffer;
    uint64_t offset, length, stride;
} view;

typedef struct accessor {
    int view; /* -1: none (zeros) */
    uint64_t offset, count, elem, stride;
    int comp_type, sparse;
    const char *type;
} accessor;

typedef struct gl {
    const char *name;
    char *dir;
    const cJSON *root;
    const unsigned char *bin; /* the .glb BIN chunk */
    size_t bin_len;
    int have_bin;
    int n_buffers, n_views, n_accessors, n_meshes, n_materials, n_textures, n_images, n_samplers, n_nodes,
        n_scenes, n_skins, n_cameras;
    uint64_t *buf_len;     /* byteLength */
    unsigned char **data;  /* the bytes, when at hand (NULL: not) */
    unsigned char **owned; /* what to free */
    view *views;
    accessor *acc;
} gl;

static int fail(const gl *g, const char *fmt, ...) RS_PRINTF(2, 3);
static int fail(const gl *g, const char *fmt, ...)
{
    char msg[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    rs_error("%s: cannot load: glTF: %s", g->name, msg);
    return RS_ERR;
}

/* A JSON value as shown in a message: compact, at most 40 characters. */
static void shown(const cJSON *v, char out[48])
{
    char *t = cJSON_PrintUnformatted(v);
    snprintf(out, 48, "%.40s%s", t ? t : "?", t && strlen(t) > 40 ? "..." : "");
    free(t);
}

static uint32_t u32le(const unsigned char *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

/* ---- member access ------------------------------------------------------- */

/* "WHERE.KEY", or KEY alone for the root (WHERE ""). */
static const char *key_path(const char *where, const char *key, char out[160])
{
    snprintf(out, 160, "%s%s%s", where, where[0] ? "." : "", key);
    return out;
}

/* Integer member KEY of OBJ (WHERE names OBJ) in LO..HI into *OUT; DEF
 * when absent and not REQUIRED. */
static int get_int(const gl *g, const cJSON *obj, const char *where, const char *key, int required, double lo,
                   double hi, uint64_t def, uint64_t *out)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(obj, key);
    if (!v) {
        if (required)
            return fail(g, "%s: no %s", where, key);
        *out = def;
        return RS_OK;
    }
    double d = cJSON_IsNumber(v) ? v->valuedouble : NAN;
    if (!(d >= lo && d <= hi) || d != floor(d)) {
        char s[48], k[160];
        shown(v, s);
        return fail(g, "%s=%s: want an integer %.0f..%.0f", key_path(where, key, k), s, lo, hi);
    }
    *out = (uint64_t)d;
    return RS_OK;
}

/* Member KEY of OBJ as an index into the top-level array WHAT of N items:
 * *OUT = -1 when absent and not REQUIRED. */
static int get_ref(const gl *g, const cJSON *obj, const char *where, const char *key, int required,
                   const char *what, int n, int *out)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(obj, key);
    *out = -1;
    if (!v && !required)
        return RS_OK;
    if (!v)
        return fail(g, "%s: no %s", where, key);
    double d = cJSON_IsNumber(v) ? v->valuedouble : NAN;
    if (!(d >= 0 && d < n) || d != floor(d)) {
        char s[48], k[160];
        shown(v, s);
        return fail(g, "%s=%s: no %s[%s] (the file has %d)", key_path(where, key, k), s, what, s, n);
    }
    *out = (int)d;
    return RS_OK;
}

/* Every item of the array member KEY of OBJ is an index into WHAT (N). */
static int get_ref_array(const gl *g, const cJSON *obj, const char *where, const char *key, const char *what,
                         int n, int required)
{
    const cJSON *a = cJSON_GetObjectItemCaseSensitive(obj, key);
    if (!a && !required)
        return RS_OK;
    if (!cJSON_IsArray(a))
        return fail(g, "%s.%s: want an array of indices", where, key);
    int i = 0;
    for (const cJSON *v = a->child; v; v = v->next, i++) {
        double d = cJSON_IsNumber(v) ? v->valuedouble : NAN;
        if (!(d >= 0 && d < n) || d != floor(d)) {
            char s[48];
            shown(v, s);
            return fail(g, "%s.%s[%d]=%s: no %s[%s] (the file has %d)", where, key, i, s, what, s, n);
        }
    }
    return RS_OK;
}

/* The top-level array KEY: its item count, 0 when absent; -1 after an
 * error when it is not an array of objects. */
static int top_array(const gl *g, const char *key)
{
    const cJSON *a = cJSON_GetObjectItemCaseSensitive(g->root, key);
    if (!a)
        return 0;
    if (!cJSON_IsArray(a))
        return fail(g, "%s: want an array", key), -1;
    int n = 0;
    for (const cJSON *v = a->child; v; v = v->next, n++)
        if (!cJSON_IsObject(v))
            return fail(g, "%s[%d]: want an object", key, n), -1;
    return n;
}

static const cJSON *item(const gl *g, const char *key, int i)
{
    return cJSON_GetArrayItem(cJSON_GetObjectItemCaseSensitive(g->root, key), i);
}

/* ---- buffers ----------------------------------------------------------------- */

static int b64_value(unsigned char c)
{
    if (c >= 'A' && c <= 'Z')
        return c - 'A';
    if (c >= 'a' && c <= 'z')
        return c - 'a' + 26;
    if (c >= '0' && c <= '9')
        return c - '0' + 52;
    return c == '+' ? 62 : c == '/' ? 63 : -1;
}

/* Decodes base64 text S (padding optional): NULL when it is not base64. */
static unsigned char *b64_decode(const char *s, size_t *n)
{
    size_t len = strlen(s);
    while (len && s[len - 1] == '=')
        len--;
    if (strlen(s) - len > 2 || len % 4 == 1)
        return NULL;
    unsigned char *out = rs_malloc(len / 4 * 3 + 3);
    size_t k = 0;
    uint32_t acc = 0;
    for (size_t i = 0; i < len; i++) {
        int v = b64_value((unsigned char)s[i]);
        if (v < 0) {
            free(out);
            return NULL;
        }
        acc = acc << 6 | (uint32_t)v;
        if (i % 4 == 3) {
            out[k++] = (unsigned char)(acc >> 16);
            out[k++] = (unsigned char)(acc >> 8);
            out[k++] = (unsigned char)acc;
        }
    }
    if (len % 4 == 2)
        out[k++] = (unsigned char)(acc >> 4);
    else if (len % 4 == 3) {
        out[k++] = (unsigned char)(acc >> 10);
        out[k++] = (unsigned char)(acc >> 2);
    }
    *n = k;
    return out;
}

static int hex_value(char c)
{
    return c >= '0' && c <= '9'   ? c - '0'
           : c >= 'a' && c <= 'f' ? c - 'a' + 10
           : c >= 'A' && c <= 'F' ? c - 'A' + 10
                                  : -1;
}

/* URI with %XX escapes decoded (malloc'd). */
static char *uri_decode(const char *u)
{
    char *o = rs_malloc(strlen(u) + 1), *p = o;
    for (; *u; u++) {
        if (u[0] == '%' && hex_value(u[1]) >= 0 && hex_value(u[2]) >= 0) {
            *p++ = (char)(hex_value(u[1]) * 16 + hex_value(u[2]));
            u += 2;
        } else {
            *p++ = *u;
        }
    }
    *p = '\0';
    return o;
}

static int check_buffer(gl *g, int i)
{
    const cJSON *b = item(g, "buffers", i);
    char where[48];
    snprintf(where, sizeof where, "buffers[%d]", i);
    if (get_int(g, b, where, "byteLength", 1, 1, U32_MAX, 0, &g->buf_len[i]) != RS_OK)
        return RS_ERR;
    unsigned long long want = g->buf_len[i];
    const cJSON *uri = cJSON_GetObjectItemCaseSensitive(b, "uri");
    if (!uri) {
        if (i != 0 || !g->have_bin)
            return fail(g, "%s: no uri (only a .glb's first buffer may have none)", where);
        if (g->bin_len < want)
            return fail(g, "%s.byteLength=%llu: the .glb BIN chunk holds %zu bytes", where, want, g->bin_len);
        g->data[i] = (unsigned char *)g->bin;
        return RS_OK;
    }
    if (!cJSON_IsString(uri))
        return fail(g, "%s.uri: want a string", where);
    const char *u = uri->valuestring;
    if (strncmp(u, "data:", 5) == 0) {
        const char *comma = strchr(u, ',');
        if (!comma || comma - u < 12 || strncmp(comma - 7, ";base64", 7) != 0)
            return fail(g, "%s.uri: a data URI without ';base64,'", where);
        size_t n = 0;
        unsigned char *d = b64_decode(comma + 1, &n);
        if (!d)
            return fail(g, "%s.uri: the data URI is not valid base64", where);
        g->data[i] = g->owned[i] = d;
        if (n < want)
            return fail(g, "%s.byteLength=%llu: the data URI holds %zu bytes", where, want, n);
        return RS_OK;
    }
    char *rel = uri_decode(u);
    char *path = rel[0] == '/' ? rs_strdup(rel) : rs_path_join(g->dir, rel);
    struct stat st;
    int rc = RS_OK;
    char shown_uri[48];
    shown(uri, shown_uri);
    if (stat(path, &st) != 0 || !S_ISREG(st.st_mode))
        rc = fail(g, "%s.uri=%s: no such file beside the model", where, shown_uri);
    else if ((unsigned long long)st.st_size < want)
        rc =
            fail(g, "%s.byteLength=%llu: %s holds %lld bytes", where, want, shown_uri, (long long)st.st_size);
    else if (st.st_size <= (off_t)READ_MAX) {
        size_t got = 0;
        g->owned[i] = (unsigned char *)rs_read_file_quiet(path, &got);
        if (g->owned[i] && got >= want) /* the size read, not the size seen */
            g->data[i] = g->owned[i];
    }
    free(path);
    free(rel);
    return rc;
}

static int check_view(gl *g, int i)
{
    const cJSON *b = item(g, "bufferViews", i);
    char where[48];
    snprintf(where, sizeof where, "bufferViews[%d]", i);
    view *v = &g->views[i];
    if (get_ref(g, b, where, "buffer", 1, "buffers", g->n_buffers, &v->buffer) != RS_OK ||
        get_int(g, b, where, "byteOffset", 0, 0, U32_MAX, 0, &v->offset) != RS_OK ||
        get_int(g, b, where, "byteLength", 1, 1, U32_MAX, 0, &v->length) != RS_OK ||
        get_int(g, b, where, "byteStride", 0, 4, 252, 0, &v->stride) != RS_OK)
        return RS_ERR;
    if (v->stride % 4)
        return fail(g, "%s.byteStride=%llu: want a multiple of 4", where, (unsigned long long)v->stride);
    if (v->offset + v->length > g->buf_len[v->buffer])
        return fail(
            g, "%s.byteLength=%llu: from byteOffset %llu it runs past the end of buffers[%d] (%llu bytes)",
            where, (unsigned long long)v->length, (unsigned long long)v->offset, v->buffer,
            (unsigned long long)g->buf_len[v->buffer]);
    return RS_OK;
}

/* ---- accessors ------------------------------------------------------------------ */

static int comp_size(int ct)
{
    switch (ct) {
    case 5120:
    case 5121:
        return 1;
    case 5122:
    case 5123:
        return 2;
    case 5125:
    case 5126:
        return 4;
    default:
        return 0;
    }
}

static int type_comps(const char *t)
{
    static const struct {
        const char *name;
        int n;
    } types[] = {{"SCALAR", 1}, {"VEC2", 2}, {"VEC3", 3}, {"VEC4", 4},
                 {"MAT2", 4},   {"MAT3", 9}, {"MAT4", 16}};
    for (size_t i = 0; i < RS_COUNT(types); i++)
        if (strcmp(types[i].name, t) == 0)
            return types[i].n;
    return 0;
}

/* COUNT items of SIZE bytes STRIDE apart from OFFSET must lie inside
 * bufferViews[V]. */
static int in_view(const gl *g, const char *where, const char *key, uint64_t count, uint64_t offset,
                   uint64_t stride, uint64_t size, int v)
{
    uint64_t end = offset + stride * (count - 1) + size;
    if (end > g->views[v].length)
        return fail(g, "%s.%s=%llu: the last element ends at byte %llu of bufferViews[%d], which has %llu",
                    where, key, (unsigned long long)count, (unsigned long long)end, v,
                    (unsigned long long)g->views[v].length);
    return RS_OK;
}

static int check_sparse(gl *g, const cJSON *sp, const char *where, accessor *a)
{
    char w[80];
    uint64_t count, off, ct;
    int v;
    snprintf(w, sizeof w, "%s.sparse", where);
    if (!cJSON_IsObject(sp))
        return fail(g, "%s: want an object", w);
    if (get_int(g, sp, w, "count", 1, 1, (double)a->count, 0, &count) != RS_OK)
        return RS_ERR;
    const cJSON *ix = cJSON_GetObjectItemCaseSensitive(sp, "indices"),
                *vals = cJSON_GetObjectItemCaseSensitive(sp, "values");
    if (!cJSON_IsObject(ix) || !cJSON_IsObject(vals))
        return fail(g, "%s: want objects indices and values", w);
    snprintf(w, sizeof w, "%s.sparse.indices", where);
    if (get_ref(g, ix, w, "bufferView", 1, "bufferViews", g->n_views, &v) != RS_OK ||
        get_int(g, ix, w, "byteOffset", 0, 0, U32_MAX, 0, &off) != RS_OK ||
        get_int(g, ix, w, "componentType", 1, 5121, 5125, 0, &ct) != RS_OK)
        return RS_ERR;
    if (ct != 5121 && ct != 5123 && ct != 5125)
        return fail(g, "%s.componentType=%llu: want 5121, 5123 or 5125", w, (unsigned long long)ct);
    if (in_view(g, w, "count", count, off, (uint64_t)comp_size((int)ct), (uint64_t)comp_size((int)ct), v) !=
        RS_OK)
        return RS_ERR;
    snprintf(w, sizeof w, "%s.sparse.values", where);
    if (get_ref(g, vals, w, "bufferView", 1, "bufferViews", g->n_views, &v) != RS_OK ||
        get_int(g, vals, w, "byteOffset", 0, 0, U32_MAX, 0, &off) != RS_OK)
        return RS_ERR;
    a->sparse = 1;
    return in_view(g, w, "count", count, off, a->elem, a->elem, v);
}

static int check_accessor(gl *g, int i)
{
    const cJSON *o = item(g, "accessors", i);
    char where[48];
    snprintf(where, sizeof where, "accessors[%d]", i);
    accessor *a = &g->acc[i];
    uint64_t ct;
    if (get_ref(g, o, where, "bufferView", 0, "bufferViews", g->n_views, &a->view) != RS_OK ||
        get_int(g, o, where, "byteOffset", 0, 0, U32_MAX, 0, &a->offset) != RS_OK ||
        get_int(g, o, where, "componentType", 1, 5120, 5126, 0, &ct) != RS_OK ||
        get_int(g, o, where, "count", 1, 1, U32_MAX, 0, &a->count) != RS_OK)
        return RS_ERR;
    a->comp_type = (int)ct;
    if (!comp_size(a->comp_type))
        return fail(g, "%s.componentType=%d: want 5120, 5121, 5122, 5123, 5125 or 5126", where, a->comp_type);
    const cJSON *t = cJSON_GetObjectItemCaseSensitive(o, "type");
    if (!cJSON_IsString(t) || !type_comps(t->valuestring)) {
        char s[48];
        shown(t, s);
        return fail(g, "%s.type=%s: want SCALAR, VEC2, VEC3, VEC4, MAT2, MAT3 or MAT4", where, t ? s : "");
    }
    a->type = t->valuestring;
    a->elem = (uint64_t)comp_size(a->comp_type) * (uint64_t)type_comps(a->type);
    if (a->view >= 0) {
        a->stride = g->views[a->view].stride ? g->views[a->view].stride : a->elem;
        if (a->stride < a->elem)
            return fail(g, "%s: elements of %llu bytes, but bufferViews[%d].byteStride is %llu", where,
                        (unsigned long long)a->elem, a->view, (unsigned long long)a->stride);
        if (in_view(g, where, "count", a->count, a->offset, a->stride, a->elem, a->view) != RS_OK)
            return RS_ERR;
    }
    const cJSON *sp = cJSON_GetObjectItemCaseSensitive(o, "sparse");
    return sp ? check_sparse(g, sp, where, a) : RS_OK;
}

/* ---- meshes --------------------------------------------------------------------- */

/* The index values of accessor A, when its bytes are at hand: each below
 * N_VERTS. */
static int check_index_values(const gl *g, const char *where, int ai, uint64_t n_verts)
{
    const accessor *a = &g->acc[ai];
    if (a->view < 0 || a->sparse)
        return RS_OK;
    const view *v = &g->views[a->view];
    const unsigned char *d = g->data[v->buffer];
    if (!d)
        return RS_OK;
    int cs = comp_size(a->comp_type);
    for (uint64_t k = 0; k < a->count; k++) {
        const unsigned char *p = d + v->offset + a->offset + a->stride * k;
        uint64_t x = cs == 1 ? p[0] : cs == 2 ? (uint64_t)(p[0] | p[1] << 8) : u32le(p);
        if (x >= n_verts)
            return fail(g,
                        "%s.indices: index %llu (element %llu of accessors[%d]), want below POSITION's "
                        "count %llu",
                        where, (unsigned long long)x, (unsigned long long)k, ai, (unsigned long long)n_verts);
    }
    return RS_OK;
}

/* Every member of OBJ (attributes, a morph target) names an accessor with
 * N_VERTS elements. */
static int check_attributes(const gl *g, const cJSON *obj, const char *where, uint64_t n_verts)
{
    for (const cJSON *m = obj->child; m; m = m->next) {
        int ai;
        if (get_ref(g, obj, where, m->string, 1, "accessors", g->n_accessors, &ai) != RS_OK)
            return RS_ERR;
        if (g->acc[ai].count != n_verts)
            return fail(g, "%s.%s=%d: accessors[%d] has %llu elements, POSITION has %llu", where, m->string,
                        ai, ai, (unsigned long long)g->acc[ai].count, (unsigned long long)n_verts);
    }
    return RS_OK;
}

static int check_primitive(const gl *g, const cJSON *p, const char *where)
{
    if (!cJSON_IsObject(p))
        return fail(g, "%s: want an object", where);
    const cJSON *attr = cJSON_GetObjectItemCaseSensitive(p, "attributes");
    if (!cJSON_IsObject(attr))
        return fail(g, "%s: no attributes object", where);
    char w[96];
    snprintf(w, sizeof w, "%s.attributes", where);
    int pos, ix, mat;
    uint64_t mode;
    if (get_ref(g, attr, w, "POSITION", 1, "accessors", g->n_accessors, &pos) != RS_OK)
        return RS_ERR;
    uint64_t n_verts = g->acc[pos].count;
    if (check_attributes(g, attr, w, n_verts) != RS_OK ||
        get_ref(g, p, where, "indices", 0, "accessors", g->n_accessors, &ix) != RS_OK ||
        get_ref(g, p, where, "material", 0, "materials", g->n_materials, &mat) != RS_OK ||
        get_int(g, p, where, "mode", 0, 0, 6, 4, &mode) != RS_OK)
        return RS_ERR;
    if (ix >= 0) {
        const accessor *a = &g->acc[ix];
        if (strcmp(a->type, "SCALAR") != 0 ||
            (a->comp_type != 5121 && a->comp_type != 5123 && a->comp_type != 5125))
            return fail(g,
                        "%s.indices=%d: accessors[%d] is %s of componentType %d, want SCALAR of 5121, 5123 "
                        "or 5125",
                        where, ix, ix, a->type, a->comp_type);
        if (check_index_values(g, where, ix, n_verts) != RS_OK)
            return RS_ERR;
    }
    const cJSON *targets = cJSON_GetObjectItemCaseSensitive(p, "targets");
    if (targets) {
        if (!cJSON_IsArray(targets))
            return fail(g, "%s.targets: want an array", where);
        int k = 0;
        for (const cJSON *t = targets->child; t; t = t->next, k++) {
            snprintf(w, sizeof w, "%s.targets[%d]", where, k);
            if (!cJSON_IsObject(t))
                return fail(g, "%s: want an object", w);
            if (check_attributes(g, t, w, n_verts) != RS_OK)
                return RS_ERR;
        }
    }
    return RS_OK;
}

static int check_mesh(const gl *g, int i)
{
    const cJSON *m = item(g, "meshes", i);
    const cJSON *prims = cJSON_GetObjectItemCaseSensitive(m, "primitives");
    if (!cJSON_IsArray(prims) || !prims->child)
        return fail(g, "meshes[%d]: want a non-empty array primitives", i);
    int k = 0;
    for (const cJSON *p = prims->child; p; p = p->next, k++) {
        char where[64];
        snprintf(where, sizeof where, "meshes[%d].primitives[%d]", i, k);
        if (check_primitive(g, p, where) != RS_OK)
            return RS_ERR;
    }
    return RS_OK;
}

/* ---- materials, textures, images ------------------------------------------------- */

/* Every object member of OBJ whose name ends in "Texture" (baseColorTexture,
 * normalTexture, the extensions' diffuseTexture...) names a valid texture;
 * nested objects (pbrMetallicRoughness, extensions) are searched too. */
static int check_texture_refs(const gl *g, const cJSON *obj, const char *where, int depth)
{
    for (const cJSON *m = obj->child; m; m = m->next) {
        if (!cJSON_IsObject(m) || !m->string || depth > 8)
            continue;
        char w[160];
        snprintf(w, sizeof w, "%s.%s", where, m->string);
        size_t n = strlen(m->string);
        int t;
        if (n >= 7 && strcmp(m->string + n - 7, "Texture") == 0 &&
            get_ref(g, m, w, "index", 1, "textures", g->n_textures, &t) != RS_OK)
            return RS_ERR;
        if (check_texture_refs(g, m, w, depth + 1) != RS_OK)
            return RS_ERR;
    }
    return RS_OK;
}

static int check_materials(const gl *g)
{
    int ref;
    for (int i = 0; i < g->n_materials; i++) {
        char where[48];
        snprintf(where, sizeof where, "materials[%d]", i);
        if (check_texture_refs(g, item(g, "materials", i), where, 0) != RS_OK)
            return RS_ERR;
    }
    for (int i = 0; i < g->n_textures; i++) {
        char where[48];
        snprintf(where, sizeof where, "textures[%d]", i);
        const cJSON *t = item(g, "textures", i);
        if (get_ref(g, t, where, "source", 0, "images", g->n_images, &ref) != RS_OK ||
            get_ref(g, t, where, "sampler", 0, "samplers", g->n_samplers, &ref) != RS_OK)
            return RS_ERR;
    }
    for (int i = 0; i < g->n_images; i++) {
        char where[48];
        snprintf(where, sizeof where, "images[%d]", i);
        const cJSON *im = item(g, "images", i), *uri = cJSON_GetObjectItemCaseSensitive(im, "uri");
        if (get_ref(g, im, where, "bufferView", 0, "bufferViews", g->n_views, &ref) != RS_OK)
            return RS_ERR;
        if (uri && !cJSON_IsString(uri))
            return fail(g, "%s.uri: want a string", where);
    }
    return RS_OK;
}

/* ---- nodes, scenes, skins, animations ---------------------------------------------- */

static int check_nodes(const gl *g)
{
    int *parent = rs_malloc(sizeof *parent * (size_t)(g->n_nodes ? g->n_nodes : 1));
    for (int i = 0; i < g->n_nodes; i++)
        parent[i] = -1;
    int rc = RS_OK;
    for (int i = 0; i < g->n_nodes && rc == RS_OK; i++) {
        char where[48];
        snprintf(where, sizeof where, "nodes[%d]", i);
        const cJSON *n = item(g, "nodes", i);
        int ref;
        if (get_ref(g, n, where, "mesh", 0, "meshes", g->n_meshes, &ref) != RS_OK ||
            get_ref(g, n, where, "skin", 0, "skins", g->n_skins, &ref) != RS_OK ||
            get_ref(g, n, where, "camera", 0, "cameras", g->n_cameras, &ref) != RS_OK ||
            get_ref_array(g, n, where, "children", "nodes", g->n_nodes, 0) != RS_OK) {
            rc = RS_ERR;
            break;
        }
        const cJSON *ch = cJSON_GetObjectItemCaseSensitive(n, "children");
        for (const cJSON *c = ch ? ch->child : NULL; c; c = c->next) {
            int k = (int)c->valuedouble;
            if (parent[k] >= 0) {
                rc = fail(g, "%s.children: nodes[%d] is a child of nodes[%d] already", where, k, parent[k]);
                break;
            }
            parent[k] = i;
        }
    }
    /* with one parent each, a cycle is a walk up that comes back */
    for (int i = 0; i < g->n_nodes && rc == RS_OK; i++) {
        int k = parent[i];
        for (int steps = 0; k >= 0 && steps <= g->n_nodes; steps++, k = parent[k]) {
            if (k == i) {
                rc = fail(g, "nodes[%d]: is its own ancestor (the children form a cycle)", i);
                break;
            }
        }
    }
    free(parent);
    return rc;
}

static int check_skins_animations(const gl *g)
{
    int ref;
    for (int i = 0; i < g->n_skins; i++) {
        char where[48];
        snprintf(where, sizeof where, "skins[%d]", i);
        const cJSON *s = item(g, "skins", i);
        if (get_ref_array(g, s, where, "joints", "nodes", g->n_nodes, 1) != RS_OK ||
            get_ref(g, s, where, "skeleton", 0, "nodes", g->n_nodes, &ref) != RS_OK ||
            get_ref(g, s, where, "inverseBindMatrices", 0, "accessors", g->n_accessors, &ref) != RS_OK)
            return RS_ERR;
        int joints = cJSON_GetArraySize(cJSON_GetObjectItemCaseSensitive(s, "joints"));
        if (ref >= 0 && (g->acc[ref].count < (uint64_t)joints || strcmp(g->acc[ref].type, "MAT4") != 0))
            return fail(g, "%s.inverseBindMatrices=%d: want at least %d MAT4 elements", where, ref, joints);
    }
    int n_anim = top_array(g, "animations");
    if (n_anim < 0)
        return RS_ERR;
    for (int i = 0; i < n_anim; i++) {
        const cJSON *an = item(g, "animations", i);
        const cJSON *samplers = cJSON_GetObjectItemCaseSensitive(an, "samplers"),
                    *channels = cJSON_GetObjectItemCaseSensitive(an, "channels");
        if (!cJSON_IsArray(samplers) || !cJSON_IsArray(channels))
            return fail(g, "animations[%d]: want arrays samplers and channels", i);
        int n_s = cJSON_GetArraySize(samplers), k = 0;
        for (const cJSON *s = samplers->child; s; s = s->next, k++) {
            char where[64];
            snprintf(where, sizeof where, "animations[%d].samplers[%d]", i, k);
            int in, out;
            if (!cJSON_IsObject(s))
                return fail(g, "%s: want an object", where);
            if (get_ref(g, s, where, "input", 1, "accessors", g->n_accessors, &in) != RS_OK ||
                get_ref(g, s, where, "output", 1, "accessors", g->n_accessors, &out) != RS_OK)
                return RS_ERR;
            const cJSON *interp = cJSON_GetObjectItemCaseSensitive(s, "interpolation");
            uint64_t per = cJSON_IsString(interp) && !strcmp(interp->valuestring, "CUBICSPLINE") ? 3 : 1;
            if (g->acc[out].count < per * g->acc[in].count)
                return fail(g, "%s.output=%d: %llu elements for %llu keyframes", where, out,
                            (unsigned long long)g->acc[out].count, (unsigned long long)g->acc[in].count);
        }
        k = 0;
        for (const cJSON *c = channels->child; c; c = c->next, k++) {
            char where[64];
            snprintf(where, sizeof where, "animations[%d].channels[%d]", i, k);
            const cJSON *t = cJSON_GetObjectItemCaseSensitive(c, "target");
            if (!cJSON_IsObject(c) || !cJSON_IsObject(t))
                return fail(g, "%s: want an object with a target object", where);
            if (get_ref(g, c, where, "sampler", 1, "samplers", n_s, &ref) != RS_OK)
                return RS_ERR;
            char w[80];
            snprintf(w, sizeof w, "%s.target", where);
            if (get_ref(g, t, w, "node", 0, "nodes", g->n_nodes, &ref) != RS_OK)
                return RS_ERR;
        }
    }
    return RS_OK;
}

static int check_scenes(const gl *g)
{
    for (int i = 0; i < g->n_scenes; i++) {
        char where[48];
        snprintf(where, sizeof where, "scenes[%d]", i);
        if (get_ref_array(g, item(g, "scenes", i), where, "nodes", "nodes", g->n_nodes, 0) != RS_OK)
            return RS_ERR;
    }
    int ref;
    return get_ref(g, g->root, "", "scene", 0, "scenes", g->n_scenes, &ref);
}

/* ---- the whole file ------------------------------------------------------------------ */

static int check_root(gl *g)
{
    if (!cJSON_IsObject(g->root))
        return fail(g, "the JSON is not an object");
    const cJSON *asset = cJSON_GetObjectItemCaseSensitive(g->root, "asset");
    const cJSON *ver = cJSON_GetObjectItemCaseSensitive(asset, "version");
    if (!cJSON_IsString(ver))
        return fail(g, "asset.version: missing (want \"2.0\")");
    if (ver->valuestring[0] == '1' && ver->valuestring[1] == '.')
        return RS_OK; /* glTF 1: assimp's other reader, unchecked */
    if (ver->valuestring[0] != '2' || ver->valuestring[1] != '.')
        return fail(g, "asset.version=\"%.20s\": want \"2.0\"", ver->valuestring);
    struct {
        const char *key;
        int *n;
    } arrays[] = {
        {"buffers", &g->n_buffers}, {"bufferViews", &g->n_views},   {"accessors", &g->n_accessors},
        {"meshes", &g->n_meshes},   {"materials", &g->n_materials}, {"textures", &g->n_textures},
        {"images", &g->n_images},   {"samplers", &g->n_samplers},   {"nodes", &g->n_nodes},
        {"scenes", &g->n_scenes},   {"skins", &g->n_skins},         {"cameras", &g->n_cameras},
    };
    for (size_t i = 0; i < RS_COUNT(arrays); i++)
        if ((*arrays[i].n = top_array(g, arrays[i].key)) < 0)
            return RS_ERR;
    int nb = g->n_buffers ? g->n_buffers : 1;
    g->buf_len = rs_calloc((size_t)nb, sizeof *g->buf_len);
    g->data = rs_calloc((size_t)nb, sizeof *g->data);
    g->owned = rs_calloc((size_t)nb, sizeof *g->owned);
    g->views = rs_calloc((size_t)(g->n_views ? g->n_views : 1), sizeof *g->views);
    g->acc = rs_calloc((size_t)(g->n_accessors ? g->n_accessors : 1), sizeof *g->acc);
    for (int i = 0; i < g->n_buffers; i++)
        if (check_buffer(g, i) != RS_OK)
            return RS_ERR;
    for (int i = 0; i < g->n_views; i++)
        if (check_view(g, i) != RS_OK)
            return RS_ERR;
    for (int i = 0; i < g->n_accessors; i++)
        if (check_accessor(g, i) != RS_OK)
            return RS_ERR;
    for (int i = 0; i < g->n_meshes; i++)
        if (check_mesh(g, i) != RS_OK)
            return RS_ERR;
    if (check_materials(g) != RS_OK || check_nodes(g) != RS_OK || check_skins_animations(g) != RS_OK)
        return RS_ERR;
    return check_scenes(g);
}

/* The JSON text of a .glb (and its BIN chunk into G), or of a .gltf. */
static int split_glb(gl *g, const unsigned char *d, size_t len, const unsigned char **json, size_t *json_len)
{
    if (len < 4 || memcmp(d, "glTF", 4) != 0) {
        *json = d;
        *json_len = len;
        return RS_OK;
    }
    if (len < 20)
        return fail(g, ".glb: truncated header (%zu bytes)", len);
    uint32_t version = u32le(d + 4), total = u32le(d + 8), jlen = u32le(d + 12), jtype = u32le(d + 16);
    if (version != 2)
        return fail(g, ".glb: version %u, want 2", version);
    if (total > len)
        return fail(g, ".glb: truncated: the header says %u bytes, the file has %zu", total, len);
    if (total < 20)
        return fail(g, ".glb: the header says %u bytes, less than the header and a chunk head", total);
    if (jtype != 0x4E4F534Au || jlen > total - 20)
        return fail(g, ".glb: the first chunk is not JSON inside the file (type 0x%08x, %u bytes)", jtype,
                    jlen);
    *json = d + 20;
    *json_len = jlen;
    size_t pos = 20 + (size_t)jlen;
    if (total - pos >= 8 && u32le(d + pos + 4) == 0x004E4942u) {
        uint32_t blen = u32le(d + pos);
        if (blen > total - pos - 8)
            return fail(g, ".glb: truncated: the BIN chunk of %u bytes runs past the end", blen);
        g->bin = d + pos + 8;
        g->bin_len = blen;
        g->have_bin = 1;
    }
    return RS_OK;
}

int rs_gltf_check_data(const char *name, const unsigned char *data, size_t len)
{
    gl g = {.name = name};
    const unsigned char *json = NULL;
    size_t jlen = 0;
    if (split_glb(&g, data, len, &json, &jlen) != RS_OK)
        return RS_ERR;
    const char *end = NULL;
    cJSON *root = cJSON_ParseWithLengthOpts((const char *)json, jlen, &end, 0);
    if (!root) {
        const char *at = cJSON_GetErrorPtr();
        long off = at && at >= (const char *)json && at <= (const char *)json + jlen
                       ? (long)(at - (const char *)json)
                       : -1;
        return fail(&g, "not valid JSON (at byte %ld of %zu)", off, jlen);
    }
    for (const char *p = end; p && p < (const char *)json + jlen; p++) {
        if (*p != ' ' && *p != '\t' && *p != '\r' && *p != '\n' && *p != '\0') {
            cJSON_Delete(root);
            return fail(&g, "not valid JSON (data after the object, at byte %ld of %zu)",
                        (long)(p - (const char *)json), jlen);
        }
    }
    g.root = root;
    g.dir = rs_dirname(name);
    int rc = check_root(&g);
    for (int i = 0; i < g.n_buffers && g.owned; i++)
        free(g.owned[i]);
    free(g.owned);
    free(g.data);
    free(g.buf_len);
    free(g.views);
    free(g.acc);
    free(g.dir);
    cJSON_Delete(root);
    return rc;
}
