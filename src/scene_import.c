/* scene_import.c — the model import in an isolated child (scene.h,
 * rs_scene_import; the process side is src/isolate.c).
 *
 * The request is the model options (path, up, scale, hide) and the
 * working folder (a warm child forked earlier may stand elsewhere). The
 * child runs rs_scene_read_model and writes the scene's model fields into
 * the answer, in this order:
 *   wire_head (counts, bounds, model path), verts, indices, draws, mats,
 *   then per texture a wire_tex (path, levels, sizes) and its levels'
 *   RGBA8 bytes.
 * The parent reads each array straight into its own allocation and trusts
 * none of it: every count is held against the bytes left before anything
 * is allocated, and what the renderers index with (indices, draw ranges,
 * material and texture numbers, mip sizes) is checked before the scene is
 * handed on. The bytes are the child's own structs (the same build on both
 * sides), so the scene is bit for bit the in-process one. */
#include "scene.h"

#include "isolate.h"
#include "util.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#define DEFAULT_TIMEOUT_S 120.0

static const char wire_magic[8] = {'r', 's', 'm', 'c', 's', 'c', 'n', '1'};

typedef struct wire_head {
    char magic[8];
    uint32_t n_verts, n_indices, n_draws, n_mats, n_texs, n_degenerate, n_hidden_tris, reserved;
    float bmin[3], bmax[3], center[3], radius;
    char model_path[1024];
} wire_head;

typedef struct wire_tex {
    char path[1024];
    int32_t levels, w[16], h[16];
} wire_tex;

/* ---- the request ---------------------------------------------------------- */

static void put_u32(rs_buf *b, uint32_t v)
{
    rs_buf_append(b, (const char *)&v, sizeof v);
}

static void put_str(rs_buf *b, const char *s)
{
    size_t n = strlen(s);
    put_u32(b, (uint32_t)n);
    rs_buf_append(b, s, n);
}

typedef struct reader {
    const char *p;
    size_t left;
} reader;

static int get_u32(reader *r, uint32_t *v)
{
    if (r->left < sizeof *v)
        return 0;
    memcpy(v, r->p, sizeof *v);
    r->p += sizeof *v;
    r->left -= sizeof *v;
    return 1;
}

/* A string of the request, copied (malloc'd); NULL when cut off. */
static char *get_str(reader *r)
{
    uint32_t n;
    if (!get_u32(r, &n) || n > r->left)
        return NULL;
    char *s = rs_malloc((size_t)n + 1);
    memcpy(s, r->p, n);
    s[n] = '\0';
    r->p += n;
    r->left -= n;
    return s;
}

static void encode_request(rs_buf *b, const rs_model_opts *o)
{
    char cwd[4096];
    if (!getcwd(cwd, sizeof cwd))
        cwd[0] = '\0';
    uint32_t scale;
    memcpy(&scale, &o->scale, sizeof scale);
    put_u32(b, (uint32_t)o->up_z);
    put_u32(b, scale);
    put_str(b, o->path);
    put_str(b, cwd);
    put_u32(b, (uint32_t)o->n_hide);
    for (int i = 0; i < o->n_hide; i++)
        put_str(b, o->hide[i]);
}

/* ---- the child -------------------------------------------------------------- */

int rs_scene_write_answer(int fd, const rs_scene *s)
{
    wire_head h;
    memset(&h, 0, sizeof h);
    memcpy(h.magic, wire_magic, sizeof h.magic);
    h.n_verts = s->n_verts;
    h.n_indices = s->n_indices;
    h.n_draws = (uint32_t)s->n_draws;
    h.n_mats = (uint32_t)s->n_mats;
    h.n_texs = (uint32_t)s->n_texs;
    h.n_degenerate = s->n_degenerate;
    h.n_hidden_tris = s->n_hidden_tris;
    memcpy(h.bmin, s->bmin, sizeof h.bmin);
    memcpy(h.bmax, s->bmax, sizeof h.bmax);
    memcpy(h.center, s->center, sizeof h.center);
    h.radius = s->radius;
    memcpy(h.model_path, s->model_path, sizeof h.model_path);
    if (rs_isolate_write(fd, &h, sizeof h) || rs_isolate_write(fd, s->verts, sizeof *s->verts * s->n_verts) ||
        rs_isolate_write(fd, s->indices, sizeof *s->indices * s->n_indices) ||
        rs_isolate_write(fd, s->draws, sizeof *s->draws * (size_t)s->n_draws) ||
        rs_isolate_write(fd, s->mats, sizeof *s->mats * (size_t)s->n_mats))
        return -1;
    for (int i = 0; i < s->n_texs; i++) {
        const rs_texture *t = &s->texs[i];
        wire_tex wt;
        memset(&wt, 0, sizeof wt);
        memcpy(wt.path, t->path, sizeof wt.path);
        wt.levels = t->levels;
        for (int l = 0; l < t->levels; l++) {
            wt.w[l] = t->w[l];
            wt.h[l] = t->h[l];
        }
        if (rs_isolate_write(fd, &wt, sizeof wt))
            return -1;
        for (int l = 0; l < t->levels; l++)
            if (rs_isolate_write(fd, t->pixels[l], (size_t)t->w[l] * (size_t)t->h[l] * 4))
                return -1;
    }
    return 0;
}

/* The child's side of one load (an rs_isolate_fn). */
static int child_load(const void *req, size_t len, int out_fd, void *ctx)
{
    (void)ctx;
    /* an rs_log line ("rsmc: ...") would read as the child's error line */
    unsetenv("RSMC_VERBOSE");
    reader r = {req, len};
    uint32_t up_z = 0, scale_bits = 0, n_hide = 0;
    char *path = NULL, *cwd = NULL, **hide = NULL;
    int rc = RS_ERR, got = 0;
    if (get_u32(&r, &up_z) && get_u32(&r, &scale_bits) && (path = get_str(&r)) && (cwd = get_str(&r)) &&
        get_u32(&r, &n_hide) && n_hide <= r.left / 4) {
        hide = rs_calloc(n_hide ? n_hide : 1, sizeof *hide);
        for (got = 0; got < (int)n_hide && (hide[got] = get_str(&r)); got++)
            ;
    }
    if (!hide || got != (int)n_hide) {
        rs_error("%s: cannot load: the importer got a malformed request", path ? path : "?");
    } else if (cwd[0] && chdir(cwd) != 0) {
        rs_error("%s: cannot load: the importer cannot enter %s: %s", path, cwd, strerror(errno));
    } else {
        rs_model_opts o = {.path = path, .up_z = (int)up_z, .hide = hide, .n_hide = (int)n_hide};
        memcpy(&o.scale, &scale_bits, sizeof o.scale);
        rs_scene s;
        memset(&s, 0, sizeof s);
        rc = rs_scene_read_model(&s, &o);
        if (rc == RS_OK && rs_scene_write_answer(out_fd, &s) != 0) {
            rs_error("%s: cannot load: the importer cannot write its answer: %s", path, strerror(errno));
            rc = RS_ERR;
        }
        rs_scene_free(&s); /* a warm child goes on */
    }
    for (int i = 0; i < got; i++)
        free(hide[i]);
    free(hide);
    free(cwd);
    free(path);
    return rc;
}

/* ---- the parent: reading the answer ------------------------------------------- */

/* The answer: LEN bytes in FD, read with pread. */
typedef struct answer {
    int fd;
    uint64_t len;
} answer;

/* N bytes at OFF into BUF: 0 when they are not all there. */
static int answer_read(const answer *a, uint64_t off, void *buf, size_t n)
{
    if (off > a->len || n > a->len - off)
        return 0;
    char *p = buf;
    while (n) {
        ssize_t got = pread(a->fd, p, n, (off_t)off);
        if (got < 0 && errno == EINTR)
            continue;
        if (got <= 0)
            return 0;
        p += got;
        off += (uint64_t)got;
        n -= (size_t)got;
    }
    return 1;
}

/* N items of SIZE bytes at *OFF into a new allocation *OUT (NULL for none);
 * a reason when they are not all there. */
static const char *read_array(const answer *a, uint64_t *off, uint64_t n, size_t size, void **out)
{
    *out = NULL;
    if (n > (a->len - *off) / size)
        return "an array runs past the end";
    if (n == 0)
        return NULL;
    *out = rs_malloc((size_t)n * size);
    if (!answer_read(a, *off, *out, (size_t)n * size))
        return "a read failed";
    *off += n * size;
    return NULL;
}

static int finite3(const float v[3])
{
    return isfinite(v[0]) && isfinite(v[1]) && isfinite(v[2]);
}

/* The mip chain the loader makes (scene_texture.c): halving with floor
 * down to 1 x 1, at most 16 levels. */
static const char *check_mips(const wire_tex *t)
{
    if (memchr(t->path, '\0', sizeof t->path) == NULL)
        return "a texture path is not terminated";
    if (t->levels < 1 || t->levels > 16 || t->w[0] < 1 || t->h[0] < 1 || t->w[0] > 65536 || t->h[0] > 65536)
        return "a texture size is out of range";
    for (int l = 1; l < t->levels; l++)
        if (t->w[l] != (t->w[l - 1] > 1 ? t->w[l - 1] / 2 : 1) ||
            t->h[l] != (t->h[l - 1] > 1 ? t->h[l - 1] / 2 : 1))
            return "a mip level has the wrong size";
    int last = t->levels - 1;
    if (t->levels < 16 && (t->w[last] != 1 || t->h[last] != 1))
        return "a mip chain stops early";
    return NULL;
}

static const char *read_textures(const answer *a, uint64_t *off, rs_scene *s, uint32_t n)
{
    if (n > (a->len - *off) / sizeof(wire_tex))
        return "the textures run past the end";
    s->texs = rs_calloc(n ? n : 1, sizeof *s->texs);
    for (uint32_t i = 0; i < n; i++) {
        wire_tex wt;
        if (!answer_read(a, *off, &wt, sizeof wt))
            return "a texture runs past the end";
        *off += sizeof wt;
        const char *why = check_mips(&wt);
        if (why)
            return why;
        rs_texture *t = &s->texs[s->n_texs++]; /* counted now: rs_scene_free frees its levels */
        memcpy(t->path, wt.path, sizeof t->path);
        for (int l = 0; l < wt.levels; l++) {
            void *px;
            if ((why = read_array(a, off, (uint64_t)wt.w[l] * (uint64_t)wt.h[l], 4, &px)) != NULL)
                return why;
            t->w[l] = wt.w[l];
            t->h[l] = wt.h[l];
            t->pixels[l] = px;
            t->levels = l + 1;
        }
    }
    return NULL;
}

/* What the renderers index with, and what framing divides by. */
static const char *check_scene(const rs_scene *s)
{
    if (s->n_indices == 0 || s->n_indices % 3)
        return "the index count is not a positive multiple of 3";
    for (uint32_t i = 0; i < s->n_indices; i++)
        if (s->indices[i] >= s->n_verts)
            return "an index is out of range";
    for (int i = 0; i < s->n_draws; i++) {
        const rs_draw *d = &s->draws[i];
        if ((uint64_t)d->first_index + d->index_count > s->n_indices || d->material < 0 ||
            d->material >= s->n_mats)
            return "a draw is out of range";
    }
    for (int i = 0; i < s->n_mats; i++) {
        const rs_material *m = &s->mats[i];
        if (memchr(m->name, '\0', sizeof m->name) == NULL)
            return "a material name is not terminated";
        if (m->texture < -1 || m->texture >= s->n_texs)
            return "a material's texture is out of range";
    }
    if (!finite3(s->bmin) || !finite3(s->bmax) || !finite3(s->center) || !isfinite(s->radius) ||
        !(s->radius > 0.0f))
        return "the bounds are not finite";
    return NULL;
}

const char *rs_scene_read_answer(int fd, uint64_t len, rs_scene *s)
{
    answer a_ = {fd, len}, *a = &a_;
    wire_head h;
    if (!answer_read(a, 0, &h, sizeof h))
        return "no header";
    if (memcmp(h.magic, wire_magic, sizeof h.magic) != 0)
        return "a bad header";
    if (memchr(h.model_path, '\0', sizeof h.model_path) == NULL)
        return "the model path is not terminated";
    if (h.n_draws > INT_MAX || h.n_mats > INT_MAX || h.n_texs > INT_MAX)
        return "a count is out of range";
    uint64_t off = sizeof h;
    void *p;
    const char *why;
    if ((why = read_array(a, &off, h.n_verts, sizeof *s->verts, &p)) != NULL)
        return why;
    s->verts = p;
    s->n_verts = h.n_verts;
    if ((why = read_array(a, &off, h.n_indices, sizeof *s->indices, &p)) != NULL)
        return why;
    s->indices = p;
    s->n_indices = h.n_indices;
    if ((why = read_array(a, &off, h.n_draws, sizeof *s->draws, &p)) != NULL)
        return why;
    s->draws = p;
    s->n_draws = (int)h.n_draws;
    if ((why = read_array(a, &off, h.n_mats, sizeof *s->mats, &p)) != NULL)
        return why;
    s->mats = p;
    s->n_mats = (int)h.n_mats;
    if ((why = read_textures(a, &off, s, h.n_texs)) != NULL)
        return why;
    if (off != a->len)
        return "bytes after the last texture";
    memcpy(s->model_path, h.model_path, sizeof s->model_path);
    memcpy(s->bmin, h.bmin, sizeof s->bmin);
    memcpy(s->bmax, h.bmax, sizeof s->bmax);
    memcpy(s->center, h.center, sizeof s->center);
    s->radius = h.radius;
    s->n_degenerate = h.n_degenerate;
    s->n_hidden_tris = h.n_hidden_tris;
    return check_scene(s);
}

/* ---- the parent: messages ----------------------------------------------------------- */

/* The child's stderr: its warnings printed here in order; its error line
 * returned (malloc'd, without "rsmc: "; NULL if none); anything else (a
 * sanitizer report, libstdc++'s last words) printed as it is in sanitizer
 * builds, where a report must not go unseen, else logged (RSMC_VERBOSE). */
static char *relay_messages(const char *m, const char *path)
{
    static const char err_tag[] = "rsmc: ", warn_tag[] = "rsmc: warning: ";
    char *error = NULL;
    while (*m) {
        size_t n = strcspn(m, "\n");
        char *line = rs_malloc(n + 1);
        memcpy(line, m, n);
        line[n] = '\0';
        m += n + (m[n] == '\n');
        if (strncmp(line, warn_tag, sizeof warn_tag - 1) == 0) {
            rs_warn("%s", line + sizeof warn_tag - 1);
        } else if (strncmp(line, err_tag, sizeof err_tag - 1) == 0) {
            if (!error)
                error = rs_strdup(line + sizeof err_tag - 1);
        } else if (line[0] && rs_isolate_sanitized()) {
            fprintf(stderr, "%s\n", line);
        } else if (line[0]) {
            rs_log("%s: importer: %s", path, line);
        }
        free(line);
    }
    return error;
}

/* ---- the parent: settings ------------------------------------------------------------- */

static int env_timeout(double *out)
{
    const char *e = getenv("RSMC_IMPORT_TIMEOUT_S");
    *out = DEFAULT_TIMEOUT_S;
    if (!e || !e[0])
        return RS_OK;
    double d;
    if (rs_parse_double(e, &d) != RS_OK || !(d > 0.0) || d > 1e6) {
        rs_error("RSMC_IMPORT_TIMEOUT_S=%s: want seconds in (0, 1000000]", e);
        return RS_ERR;
    }
    *out = d;
    return RS_OK;
}

/* The child's allowance in bytes (0: none): RSMC_IMPORT_MEMORY_MB, or three
 * quarters of the machine's memory. */
static int env_memory(uint64_t *out)
{
    const char *e = getenv("RSMC_IMPORT_MEMORY_MB");
    if (!e || !e[0]) {
        long pages = sysconf(_SC_PHYS_PAGES), size = sysconf(_SC_PAGESIZE);
        *out = pages > 0 && size > 0 ? (uint64_t)pages * (uint64_t)size / 4 * 3 : 0;
        return RS_OK;
    }
    long mb;
    if (rs_parse_long(e, &mb) != RS_OK || mb < 0 || mb > (1L << 30)) {
        rs_error("RSMC_IMPORT_MEMORY_MB=%s: want an integer 0..1073741824 (0: no limit)", e);
        return RS_ERR;
    }
    *out = (uint64_t)mb << 20;
    return RS_OK;
}

static int env_inprocess(void)
{
    const char *e = getenv("RSMC_IMPORT_INPROCESS");
    return e && e[0] && strcmp(e, "0") != 0;
}

/* ---- the parent ----------------------------------------------------------------------- */

static pthread_mutex_t g_lock = PTHREAD_MUTEX_INITIALIZER;
static rs_isolate *g_iso;
static int g_warm;

void rs_scene_import_keep_warm(int on)
{
    pthread_mutex_lock(&g_lock);
    if (g_iso && g_warm != !!on) {
        rs_isolate_destroy(g_iso);
        g_iso = NULL;
    }
    g_warm = !!on;
    pthread_mutex_unlock(&g_lock);
}

static rs_isolate *the_isolate(void)
{
    pthread_mutex_lock(&g_lock);
    if (!g_iso)
        g_iso = rs_isolate_create(child_load, NULL, g_warm);
    rs_isolate *iso = g_iso;
    pthread_mutex_unlock(&g_lock);
    return iso;
}

/* The one error line of a load that did not come back whole. */
static void report(const rs_isolate_reply *r, const char *path, const char *child_error,
                   const rs_isolate_limits *lim)
{
    rs_isolate_status st = r->status;
    /* assimp caught its std::bad_alloc (scene_model.c words it so): the
     * same line as a child that died of it */
    if (st == RS_ISOLATE_DONE && child_error &&
        strstr(child_error, ": cannot load: the importer ran out of memory"))
        st = RS_ISOLATE_NO_MEMORY;
    switch (st) {
    case RS_ISOLATE_DONE:
        if (child_error)
            rs_error("%s", child_error);
        else
            rs_error("%s: cannot load: the importer failed without a message", path);
        break;
    case RS_ISOLATE_CRASHED:
        rs_error("%s: cannot load: the importer crashed (signal %d)", path, r->sig);
        break;
    case RS_ISOLATE_EXITED:
        rs_error("%s: cannot load: the importer exited with status %d", path, r->exit_code);
        break;
    case RS_ISOLATE_TIMEOUT:
        rs_error("%s: cannot load: the importer timed out after %g s (RSMC_IMPORT_TIMEOUT_S)", path,
                 lim->timeout_s);
        break;
    case RS_ISOLATE_NO_MEMORY:
        rs_error("%s: cannot load: the importer ran out of memory (limit %llu MiB, RSMC_IMPORT_MEMORY_MB)",
                 path, (unsigned long long)(lim->memory_bytes >> 20));
        break;
    case RS_ISOLATE_FAILED:
        rs_error("%s: cannot load: cannot run the importer: %s", path, strerror(r->err));
        break;
    }
}

int rs_scene_import(rs_scene *s, const rs_model_opts *o)
{
    snprintf(s->model_path, sizeof s->model_path, "%s", o->path);
    if (env_inprocess())
        return rs_scene_read_model(s, o);
    rs_isolate_limits lim = {0};
    if (env_timeout(&lim.timeout_s) != RS_OK || env_memory(&lim.memory_bytes) != RS_OK)
        return RS_ERR;
    rs_buf req = {0};
    encode_request(&req, o);
    rs_isolate_reply r;
    rs_isolate_call(the_isolate(), req.data, req.len, &lim, &r);
    rs_buf_free(&req);
    char *child_error = relay_messages(r.messages, o->path);
    int rc = RS_ERR;
    if (r.status == RS_ISOLATE_DONE && r.rc == RS_OK) {
        const char *why = rs_scene_read_answer(r.answer_fd, r.len, s);
        if (!why)
            rc = RS_OK;
        else
            rs_error("%s: cannot load: the importer's answer is malformed (%s)", o->path, why);
    } else {
        report(&r, o->path, child_error, &lim);
    }
    free(child_error);
    rs_isolate_reply_free(&r);
    return rc;
}
