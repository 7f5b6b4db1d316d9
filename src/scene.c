/* scene.c — scene INI (SPEC §6) parsing and validation, framing defaults,
 * the light matrix. The model itself is read by scene_model.c.
 *
 * Model paths in a scene INI are resolved by rs_scene_model_path
 * (src/paths.h): relative to the INI's folder, or "$RSMC_SCENES/..." in
 * RSMC_SCENES (unset: the project's ../shared/scenes found upwards). */
#include "scene.h"

#include "mathx.h"
#include "paths.h"
#include "util.h"

#include <ini.h>
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- INI state --------------------------------------------------------- */

enum {
    K_MODEL_PATH,
    K_MODEL_UP,
    K_MODEL_SCALE,
    K_MODEL_HIDE,
    K_CAM_EYE,
    K_CAM_TARGET,
    K_CAM_UP,
    K_CAM_FOV,
    K_CAM_NEAR,
    K_CAM_FAR,
    K_LIGHT_DIRECTION,
    K_LIGHT_COLOR,
    K_LIGHT_AMBIENT,
    K_LIGHT_WIDTH,
    K_LIGHT_DEPTH,
    K_LIGHT_CENTER,
    K_RENDER_BACKGROUND,
    K_RENDER_WIDTH,
    K_RENDER_HEIGHT,
    K_COUNT
};

static const struct {
    const char *section, *name;
} keys[K_COUNT] = {
    [K_MODEL_PATH] = {"model", "path"},
    [K_MODEL_UP] = {"model", "up"},
    [K_MODEL_SCALE] = {"model", "scale"},
    [K_MODEL_HIDE] = {"model", "hide"},
    [K_CAM_EYE] = {"camera", "eye"},
    [K_CAM_TARGET] = {"camera", "target"},
    [K_CAM_UP] = {"camera", "up"},
    [K_CAM_FOV] = {"camera", "fov"},
    [K_CAM_NEAR] = {"camera", "near"},
    [K_CAM_FAR] = {"camera", "far"},
    [K_LIGHT_DIRECTION] = {"light", "direction"},
    [K_LIGHT_COLOR] = {"light", "color"},
    [K_LIGHT_AMBIENT] = {"light", "ambient"},
    [K_LIGHT_WIDTH] = {"light", "width"},
    [K_LIGHT_DEPTH] = {"light", "depth"},
    [K_LIGHT_CENTER] = {"light", "center"},
    [K_RENDER_BACKGROUND] = {"render", "background"},
    [K_RENDER_WIDTH] = {"render", "width"},
    [K_RENDER_HEIGHT] = {"render", "height"},
};

typedef struct ini_state {
    const char *file;
    const char *text; /* whole file, NUL-terminated */
    size_t pos, len;
    int line;   /* lines handed to inih so far = current line */
    int failed; /* an error was printed */
    int line_too_long;

    int given[K_COUNT];    /* line where the key was given, 0 = not */
    char *raw[K_COUNT];    /* the value as written */
    float vec[K_COUNT][3]; /* parsed vectors / scalars (vec[k][0]) */
    long ival[K_COUNT];
    char *model_path; /* as written */
    int up_z;
    char **hide;
    int n_hide;
} ini_state;

static void ini_state_free(ini_state *st)
{
    for (int k = 0; k < K_COUNT; k++)
        free(st->raw[k]);
    free(st->model_path);
    for (int i = 0; i < st->n_hide; i++)
        free(st->hide[i]);
    free(st->hide);
}

/* Line reader for inih over the file text. Counting lines here gives the
 * handler its line number (Debian's inih is built without
 * INI_HANDLER_LINENO). Leading blanks are dropped so that an indented key is
 * a key, never inih's multi-line continuation of the previous value. */
static char *ini_reader_fn(char *str, int num, void *stream)
{
    ini_state *st = stream;
    if (st->pos >= st->len)
        return NULL;
    size_t start = st->pos, end = start;
    while (end < st->len && st->text[end] != '\n')
        end++;
    st->pos = end < st->len ? end + 1 : end;
    st->line++;
    while (start < end && (st->text[start] == ' ' || st->text[start] == '\t'))
        start++;
    size_t n = end - start;
    if (n + 2 > (size_t)num) {
        if (!st->line_too_long)
            st->line_too_long = st->line;
        n = (size_t)num - 2;
    }
    memcpy(str, st->text + start, n);
    str[n] = '\n';
    str[n + 1] = '\0';
    return str;
}

#define INI_FAIL(st, key, value, ...)                                                                        \
    do {                                                                                                     \
        char msg_[256];                                                                                      \
        snprintf(msg_, sizeof msg_, __VA_ARGS__);                                                            \
        rs_error("%s:%d: %s=%s: %s", (st)->file, (st)->line, (key), (value), msg_);                          \
        (st)->failed = 1;                                                                                    \
        return 0;                                                                                            \
    } while (0)

/* Parses "a b c" (blanks or commas between) into three finite floats. */
static int parse_vec3(const char *v, float out[3])
{
    char buf[256];
    size_t n = strlen(v);
    if (n >= sizeof buf)
        return -1;
    memcpy(buf, v, n + 1);
    int count = 0;
    char *save = NULL;
    for (char *tok = strtok_r(buf, " \t,\r\n", &save); tok; tok = strtok_r(NULL, " \t,\r\n", &save)) {
        double d;
        if (count == 3 || rs_parse_double(tok, &d) != RS_OK || fabs(d) > FLT_MAX)
            return -1;
        out[count++] = (float)d;
    }
    return count == 3 ? 0 : -1;
}

static int parse_float(const char *v, float *out)
{
    double d;
    if (rs_parse_double(v, &d) != RS_OK || fabs(d) > FLT_MAX)
        return -1;
    *out = (float)d;
    return 0;
}

static int ini_handler_fn(void *user, const char *section, const char *name, const char *value)
{
    ini_state *st = user;
    if (st->failed)
        return 1; /* one error line only; inih keeps reading */
    char key[160];
    snprintf(key, sizeof key, "%s.%s", section, name);
    if (st->line_too_long) {
        rs_error("%s:%d: line longer than %d characters", st->file, st->line_too_long, INI_MAX_LINE - 2);
        st->failed = 1;
        return 0;
    }
    int known_section = 0, k = -1;
    for (int i = 0; i < K_COUNT; i++) {
        if (strcmp(keys[i].section, section) == 0) {
            known_section = 1;
            if (strcmp(keys[i].name, name) == 0)
                k = i;
        }
    }
    if (!known_section)
        INI_FAIL(st, key, value, "unknown section [%s] (want model, camera, light, render)", section);
    if (k < 0)
        INI_FAIL(st, key, value, "unknown key in [%s]", section);
    if (st->given[k])
        INI_FAIL(st, key, value, "duplicate key (first given on line %d)", st->given[k]);
    st->given[k] = st->line;
    st->raw[k] = rs_strdup(value);
    float *v = st->vec[k];

    switch (k) {
    case K_MODEL_PATH:
        if (!value[0])
            INI_FAIL(st, key, value, "empty path");
        st->model_path = rs_strdup(value);
        break;
    case K_MODEL_UP:
        if (strcmp(value, "y") == 0 || strcmp(value, "Y") == 0)
            st->up_z = 0;
        else if (strcmp(value, "z") == 0 || strcmp(value, "Z") == 0)
            st->up_z = 1;
        else
            INI_FAIL(st, key, value, "want y or z");
        break;
    case K_MODEL_SCALE:
        if (parse_float(value, v) != 0 || !(v[0] > 0.0f))
            INI_FAIL(st, key, value, "want a finite number > 0");
        break;
    case K_MODEL_HIDE: {
        char *buf = rs_strdup(value), *save = NULL;
        for (char *tok = strtok_r(buf, " \t,", &save); tok; tok = strtok_r(NULL, " \t,", &save)) {
            st->hide = rs_realloc(st->hide, sizeof *st->hide * (st->n_hide + 1));
            st->hide[st->n_hide++] = rs_strdup(tok);
        }
        free(buf);
        break;
    }
    case K_CAM_EYE:
    case K_CAM_TARGET:
    case K_LIGHT_CENTER:
    case K_RENDER_BACKGROUND:
        if (parse_vec3(value, v) != 0)
            INI_FAIL(st, key, value, "want 3 finite numbers");
        if (k == K_RENDER_BACKGROUND && (v[0] < 0.0f || v[1] < 0.0f || v[2] < 0.0f))
            INI_FAIL(st, key, value, "want 3 numbers >= 0");
        break;
    case K_LIGHT_COLOR:
        if (parse_vec3(value, v) != 0 || v[0] < 0.0f || v[1] < 0.0f || v[2] < 0.0f)
            INI_FAIL(st, key, value, "want 3 finite numbers >= 0");
        break;
    case K_CAM_UP:
    case K_LIGHT_DIRECTION:
        if (parse_vec3(value, v) != 0)
            INI_FAIL(st, key, value, "want 3 finite numbers");
        if (!(rs_vec3_dot(v, v) > 0.0f) || !isfinite(rs_vec3_dot(v, v)))
            INI_FAIL(st, key, value, "want a nonzero vector");
        rs_vec3_normalize(v);
        break;
    case K_CAM_FOV:
        if (parse_float(value, v) != 0 || !(v[0] > 0.0f && v[0] < 180.0f))
            INI_FAIL(st, key, value, "want degrees in (0, 180)");
        break;
    case K_CAM_NEAR:
        if (parse_float(value, v) != 0 || !(v[0] > 0.0f))
            INI_FAIL(st, key, value, "want a finite number > 0");
        break;
    case K_CAM_FAR:
        if (parse_float(value, v) != 0 || !(v[0] > 0.0f))
            INI_FAIL(st, key, value, "want a finite number > 0");
        if (st->given[K_CAM_NEAR] && !(v[0] > st->vec[K_CAM_NEAR][0]))
            INI_FAIL(st, key, value, "want far > near (%s)", st->raw[K_CAM_NEAR]);
        break;
    case K_LIGHT_AMBIENT:
        if (parse_float(value, v) != 0 || !(v[0] >= 0.0f))
            INI_FAIL(st, key, value, "want a finite number >= 0");
        break;
    case K_LIGHT_WIDTH:
    case K_LIGHT_DEPTH:
        if (parse_float(value, v) != 0 || !(v[0] > 0.0f))
            INI_FAIL(st, key, value, "want a finite number > 0");
        break;
    case K_RENDER_WIDTH:
    case K_RENDER_HEIGHT:
        if (rs_parse_long(value, &st->ival[k]) != RS_OK || st->ival[k] < 1 || st->ival[k] > 16384)
            INI_FAIL(st, key, value, "want an integer in 1..16384");
        break;
    default:
        break;
    }
    /* near given after far */
    if (k == K_CAM_NEAR && st->given[K_CAM_FAR] && !(st->vec[K_CAM_FAR][0] > v[0]))
        INI_FAIL(st, key, value, "want near < far (%s)", st->raw[K_CAM_FAR]);
    return 1;
}

/* ---- framing ------------------------------------------------------------------ */

static void frame_defaults(rs_scene *s)
{
    float r = s->radius;
    /* From the front (+z), a little right and above, just far enough that
     * the whole bounding sphere fits the default 40 degree view:
     * distance r / sin(20 deg) = 2.92 r. */
    float dir[3] = {0.35f, 0.35f, 1.0f};
    rs_vec3_normalize(dir);
    float dist = r / (float)sin(20.0 * 3.14159265358979323846 / 180.0);
    for (int k = 0; k < 3; k++) {
        s->target[k] = s->center[k];
        s->eye[k] = s->center[k] + dist * dir[k];
        s->light_center[k] = s->center[k];
        s->background[k] = 0.0f;
        s->light_color[k] = 3.0f;
    }
    s->up[0] = 0.0f;
    s->up[1] = 1.0f;
    s->up[2] = 0.0f;
    s->fov = 40.0f;
    s->znear = r * 0.05f;
    s->zfar = r * 6.0f;
    float ld[3] = {-0.4f, -1.0f, -0.6f};
    rs_vec3_normalize(ld);
    memcpy(s->light_dir, ld, sizeof ld);
    s->ambient = 1.0f;
    s->light_has_extents = 0;
    s->light_width = 2.0f * r;
    s->light_depth = 2.0f * r;
    s->width = 512;
    s->height = 512;
}

void rs_scene_free(rs_scene *s)
{
    if (!s)
        return;
    free(s->verts);
    free(s->indices);
    free(s->draws);
    free(s->mats);
    for (int i = 0; i < s->n_texs; i++)
        rs_texture_free(&s->texs[i]);
    free(s->texs);
    memset(s, 0, sizeof *s);
}

static void copy_path(char *dst, size_t cap, const char *src)
{
    size_t n = strlen(src);
    if (n >= cap)
        n = cap - 1;
    memcpy(dst, src, n);
    dst[n] = '\0';
}

static int apply_ini(rs_scene *s, const ini_state *st, const char *file)
{
#define GIVEN(k) (st->given[k])
    if (GIVEN(K_CAM_EYE))
        memcpy(s->eye, st->vec[K_CAM_EYE], sizeof s->eye);
    if (GIVEN(K_CAM_TARGET))
        memcpy(s->target, st->vec[K_CAM_TARGET], sizeof s->target);
    if (GIVEN(K_CAM_UP))
        memcpy(s->up, st->vec[K_CAM_UP], sizeof s->up);
    if (GIVEN(K_CAM_FOV))
        s->fov = st->vec[K_CAM_FOV][0];
    if (GIVEN(K_CAM_NEAR))
        s->znear = st->vec[K_CAM_NEAR][0];
    if (GIVEN(K_CAM_FAR))
        s->zfar = st->vec[K_CAM_FAR][0];
    if (GIVEN(K_LIGHT_DIRECTION))
        memcpy(s->light_dir, st->vec[K_LIGHT_DIRECTION], sizeof s->light_dir);
    if (GIVEN(K_LIGHT_COLOR))
        memcpy(s->light_color, st->vec[K_LIGHT_COLOR], sizeof s->light_color);
    if (GIVEN(K_LIGHT_AMBIENT))
        s->ambient = st->vec[K_LIGHT_AMBIENT][0];
    if (GIVEN(K_LIGHT_WIDTH) || GIVEN(K_LIGHT_DEPTH) || GIVEN(K_LIGHT_CENTER))
        s->light_has_extents = 1;
    if (GIVEN(K_LIGHT_WIDTH))
        s->light_width = st->vec[K_LIGHT_WIDTH][0];
    if (GIVEN(K_LIGHT_DEPTH))
        s->light_depth = st->vec[K_LIGHT_DEPTH][0];
    if (GIVEN(K_LIGHT_CENTER))
        memcpy(s->light_center, st->vec[K_LIGHT_CENTER], sizeof s->light_center);
    if (GIVEN(K_RENDER_BACKGROUND))
        memcpy(s->background, st->vec[K_RENDER_BACKGROUND], sizeof s->background);
    if (GIVEN(K_RENDER_WIDTH))
        s->width = (int)st->ival[K_RENDER_WIDTH];
    if (GIVEN(K_RENDER_HEIGHT))
        s->height = (int)st->ival[K_RENDER_HEIGHT];

    /* Checks that mix given values with framed defaults. */
    if (!(s->zfar > s->znear)) {
        int k = GIVEN(K_CAM_NEAR) ? K_CAM_NEAR : K_CAM_FAR;
        rs_error("%s:%d: camera.%s=%s: want near < far (near %g, far %g)", file, st->given[k], keys[k].name,
                 st->raw[k], (double)s->znear, (double)s->zfar);
        return RS_ERR;
    }
    float view[3] = {s->target[0] - s->eye[0], s->target[1] - s->eye[1], s->target[2] - s->eye[2]};
    int k = GIVEN(K_CAM_TARGET) >= GIVEN(K_CAM_EYE) ? K_CAM_TARGET : K_CAM_EYE;
    if (!(rs_vec3_dot(view, view) > 0.0f)) {
        rs_error("%s:%d: camera.%s=%s: eye and target coincide", file, st->given[k], keys[k].name,
                 st->raw[k]);
        return RS_ERR;
    }
    float c[3];
    rs_vec3_normalize(view);
    rs_vec3_cross(view, s->up, c);
    if (!(rs_vec3_dot(c, c) > 1e-10f)) {
        if (GIVEN(K_CAM_UP) || !GIVEN(k))
            k = K_CAM_UP;
        rs_error("%s:%d: camera.%s=%s: up is parallel to the view direction", file, st->given[k],
                 keys[k].name, st->raw[k] ? st->raw[k] : "0 1 0");
        return RS_ERR;
    }
#undef GIVEN
    return RS_OK;
}

/* Parses scene INI PATH into ST and resolves its model file into *MODEL
 * (malloc'd), which must exist. RS_ERR: one line printed, ST freed. */
static int parse_scene_ini(const char *path, ini_state *st, char **model)
{
    *model = NULL;
    size_t len = 0;
    char *text = rs_read_file(path, &len);
    if (!text)
        return RS_ERR;
    *st = (ini_state){.file = path, .text = text, .len = len};
    int rc = ini_parse_stream(ini_reader_fn, st, ini_handler_fn, st);
    if (!st->failed && rc != 0) {
        /* a line inih could not parse (no '=' or ']') */
        int line = rc > 0 ? rc : st->line;
        const char *p = text;
        for (int i = 1; i < line && p; i++) {
            p = strchr(p, '\n');
            if (p)
                p++;
        }
        char shown[80] = "";
        if (p) {
            size_t n = strcspn(p, "\r\n");
            if (n >= sizeof shown)
                n = sizeof shown - 1;
            memcpy(shown, p, n);
            shown[n] = '\0';
        }
        rs_error("%s:%d: '%s': cannot parse line (want [section] or key = value)", path, line, shown);
        st->failed = 1;
    }
    if (!st->failed && st->line_too_long) {
        rs_error("%s:%d: line longer than %d characters", path, st->line_too_long, INI_MAX_LINE - 2);
        st->failed = 1;
    }
    if (!st->failed && !st->model_path) {
        rs_error("%s: model.path=: missing (a scene names its model in [model] path)", path);
        st->failed = 1;
    }
    free(text);
    st->text = NULL;
    if (!st->failed) {
        *model = rs_scene_model_path(path, st->model_path);
        if (!rs_file_exists(*model) || rs_is_dir(*model)) {
            int shared = !strncmp(st->model_path, "$RSMC_SCENES/", 13);
            rs_error("%s:%d: model.path=%s: %s: cannot load: no such file%s", path, st->given[K_MODEL_PATH],
                     st->model_path, *model,
                     shared ? " (set RSMC_SCENES=DIR, the folder that holds the shared scene models)" : "");
            st->failed = 1;
            free(*model);
            *model = NULL;
        }
    }
    if (st->failed) {
        ini_state_free(st);
        return RS_ERR;
    }
    return RS_OK;
}

int rs_scene_check(const char *path)
{
    char ext[16];
    rs_extension(path, ext, sizeof ext);
    if (strcmp(ext, "ini") != 0) {
        if (rs_file_exists(path) && !rs_is_dir(path))
            return RS_OK;
        rs_error("%s: cannot load: no such file", path);
        return RS_ERR;
    }
    ini_state st;
    char *model = NULL;
    if (parse_scene_ini(path, &st, &model) != RS_OK)
        return RS_ERR;
    free(model);
    ini_state_free(&st);
    return RS_OK;
}

int rs_scene_load(const char *path, rs_scene *out)
{
    double t0 = rs_now();
    memset(out, 0, sizeof *out);
    copy_path(out->path, sizeof out->path, path);
    char ext[16];
    rs_extension(path, ext, sizeof ext);

    rs_model_opts mo = {.path = path, .up_z = 0, .scale = 1.0f};
    if (strcmp(ext, "ini") != 0) {
        if (rs_scene_load_model(out, &mo) != RS_OK) {
            rs_scene_free(out);
            return RS_ERR;
        }
        frame_defaults(out);
        out->load_seconds = rs_now() - t0;
        return RS_OK;
    }

    ini_state st;
    char *model = NULL;
    if (parse_scene_ini(path, &st, &model) != RS_OK)
        return RS_ERR;
    mo.path = model;
    mo.up_z = st.up_z;
    mo.scale = st.given[K_MODEL_SCALE] ? st.vec[K_MODEL_SCALE][0] : 1.0f;
    mo.hide = st.hide;
    mo.n_hide = st.n_hide;
    int rc = rs_scene_load_model(out, &mo);
    free(model);
    if (rc == RS_OK) {
        frame_defaults(out);
        rc = apply_ini(out, &st, path);
    }
    ini_state_free(&st);
    if (rc != RS_OK) {
        rs_scene_free(out);
        return RS_ERR;
    }
    out->load_seconds = rs_now() - t0;
    return RS_OK;
}

/* ---- light ---------------------------------------------------------------------- */

void rs_scene_light_matrix(const rs_scene *s, float out[16])
{
    const float *d = s->light_dir;
    float depth = s->light_depth, w = s->light_width;
    float eye[3], target[3];
    for (int k = 0; k < 3; k++) {
        eye[k] = s->light_center[k] - d[k] * depth * 0.5f;
        target[k] = eye[k] + d[k];
    }
    /* +y up unless the light travels (almost) vertically; then -z, so the
     * light's image v axis points away from a default camera. */
    float up[3] = {0.0f, 1.0f, 0.0f};
    if (fabsf(d[1]) > 0.99f) {
        up[1] = 0.0f;
        up[2] = -1.0f;
    }
    float view[16], proj[16];
    rs_mat4_look_at(eye, target, up, view);
    rs_mat4_ortho(w, w, 0.0f, depth, proj);
    rs_mat4_mul(proj, view, out);
}
