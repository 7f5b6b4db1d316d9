/* test_scene.c — scene INI parsing, model loading (assimp), framing, the
 * light matrix, textures. Runs from the repo root (tests/run_tests.sh).
 * Shared models come from $RSMC_SCENES (default ../shared/scenes); tests
 * that need them are skipped when their folder is absent (and fail when the
 * folder is there without the model). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>
#include <fcntl.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "mathx.h"
#include "scene.h"
#include "util.h"

#define CORNELL_INI "scenes/cornell-box/cornell.ini"
#define CORNELL_OBJ "scenes/cornell-box/CornellBox-Original.obj"
#define MODELS "tests/data/models"

static char g_tmp[256]; /* per-run temporary folder */
static char g_root[1024];

/* ---- helpers -------------------------------------------------------------- */

static const char *scenes_dir(void)
{
    const char *e = getenv("RSMC_SCENES");
    return e && e[0] ? e : "../shared/scenes";
}

/* Shared model path, or NULL when it is not there. Caller frees. */
static char *shared(const char *rel)
{
    char *p = rs_path_join(scenes_dir(), rel);
    if (!rs_file_exists(p)) {
        free(p);
        return NULL;
    }
    return p;
}

/* The folder of shared model REL ("stanford-bunny" for
 * "stanford-bunny/bun_zipper.ply") is there: then a test needing the model
 * must run, and a missing model is a failure, not a skip. */
static int shared_folder_present(const char *rel)
{
    char *p = rs_path_join(scenes_dir(), rel);
    char *d = rs_dirname(p);
    int present = rs_is_dir(d);
    free(d);
    free(p);
    return present;
}

static char *tmp_file(const char *name, const char *text)
{
    char *p = rs_path_join(g_tmp, name);
    FILE *f = fopen(p, "wb");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
    return p;
}

/* stderr capture, so the one-line error rule is checked on the real text */
#include "capture.h"

static void capture_begin(void)
{
    capture_begin_in(g_tmp);
}

static int count_lines(const char *s)
{
    int n = 0;
    for (; *s; s++)
        n += *s == '\n';
    return n;
}

static const rs_material *find_mat(const rs_scene *s, const char *name)
{
    for (int i = 0; i < s->n_mats; i++)
        if (strcmp(s->mats[i].name, name) == 0)
            return &s->mats[i];
    return NULL;
}

static int find_mat_index(const rs_scene *s, const char *name)
{
    for (int i = 0; i < s->n_mats; i++)
        if (strcmp(s->mats[i].name, name) == 0)
            return i;
    return -1;
}

static void check_invariants(const rs_scene *s)
{
    assert_true(s->n_indices > 0 && s->n_indices % 3 == 0);
    for (uint32_t i = 0; i < s->n_indices; i++)
        assert_true(s->indices[i] < s->n_verts);
    for (uint32_t v = 0; v < s->n_verts; v++) {
        const float *n = s->verts[v].normal;
        float l = sqrtf(rs_vec3_dot(n, n));
        assert_float_equal(l, 1.0f, 1e-4f);
    }
    /* draws: sorted by material, contiguous, covering all indices */
    uint32_t next = 0;
    for (int d = 0; d < s->n_draws; d++) {
        assert_int_equal(s->draws[d].first_index, next);
        assert_true(s->draws[d].index_count > 0 && s->draws[d].index_count % 3 == 0);
        assert_true(s->draws[d].material >= 0 && s->draws[d].material < s->n_mats);
        if (d > 0)
            assert_true(s->draws[d].material > s->draws[d - 1].material);
        next += s->draws[d].index_count;
    }
    assert_int_equal(next, s->n_indices);
    float l = sqrtf(rs_vec3_dot(s->light_dir, s->light_dir));
    assert_float_equal(l, 1.0f, 1e-5f);
    for (int k = 0; k < 3; k++)
        assert_true(s->bmin[k] <= s->bmax[k]);
    assert_true(s->radius > 0.0f);
}

/* What the renderers index with: indices, draw ranges, materials and
 * their textures, mip sizes. */
static void check_invariants_model(const rs_scene *s)
{
    assert_true(s->n_indices > 0 && s->n_indices % 3 == 0);
    for (uint32_t i = 0; i < s->n_indices; i++)
        assert_true(s->indices[i] < s->n_verts);
    for (int d = 0; d < s->n_draws; d++) {
        assert_true((uint64_t)s->draws[d].first_index + s->draws[d].index_count <= s->n_indices);
        assert_true(s->draws[d].material >= 0 && s->draws[d].material < s->n_mats);
    }
    for (int m = 0; m < s->n_mats; m++)
        assert_true(s->mats[m].texture >= -1 && s->mats[m].texture < s->n_texs);
    for (int t = 0; t < s->n_texs; t++) {
        assert_true(s->texs[t].levels >= 1 && s->texs[t].levels <= 16);
        for (int l = 0; l < s->texs[t].levels; l++)
            assert_non_null(s->texs[t].pixels[l]);
    }
    assert_true(s->radius > 0.0f && isfinite(s->radius));
}

/* Möller–Trumbore; t > 1e-4 hit distance along dir, or -1. */
static float ray_tri(const float o[3], const float dir[3], const float *a, const float *b, const float *c)
{
    float e1[3], e2[3], p[3], t[3], q[3];
    for (int k = 0; k < 3; k++) {
        e1[k] = b[k] - a[k];
        e2[k] = c[k] - a[k];
    }
    rs_vec3_cross(dir, e2, p);
    float det = rs_vec3_dot(e1, p);
    if (fabsf(det) < 1e-9f)
        return -1.0f;
    for (int k = 0; k < 3; k++)
        t[k] = o[k] - a[k];
    float u = rs_vec3_dot(t, p) / det;
    if (u < 0.0f || u > 1.0f)
        return -1.0f;
    rs_vec3_cross(t, e1, q);
    float v = rs_vec3_dot(dir, q) / det;
    if (v < 0.0f || u + v > 1.0f)
        return -1.0f;
    float tt = rs_vec3_dot(e2, q) / det;
    return tt > 1e-4f ? tt : -1.0f;
}

/* Does the ray from O along DIR hit any triangle of material MAT (-1: any)? */
static int ray_hits(const rs_scene *s, const float o[3], const float dir[3], int mat)
{
    for (int d = 0; d < s->n_draws; d++) {
        if (mat >= 0 && s->draws[d].material != mat)
            continue;
        for (uint32_t i = s->draws[d].first_index; i < s->draws[d].first_index + s->draws[d].index_count;
             i += 3) {
            if (ray_tri(o, dir, s->verts[s->indices[i]].pos, s->verts[s->indices[i + 1]].pos,
                        s->verts[s->indices[i + 2]].pos) > 0.0f)
                return 1;
        }
    }
    return 0;
}

/* ---- Cornell box ------------------------------------------------------------ */

static void test_cornell_bare(void **state)
{
    (void)state;
    rs_scene s;
    assert_int_equal(rs_scene_load(CORNELL_OBJ, &s), RS_OK);
    check_invariants(&s);
    assert_int_equal(s.n_indices / 3, 36);
    assert_int_equal(s.n_hidden_tris, 0);
    assert_int_equal(s.n_degenerate, 0);
    assert_int_equal(s.n_mats, 8);
    const rs_material *light = find_mat(&s, "light");
    assert_non_null(light);
    assert_float_equal(light->ke[0], 17.0f, 1e-6f);
    assert_float_equal(light->ke[1], 12.0f, 1e-6f);
    assert_float_equal(light->ke[2], 4.0f, 1e-6f);
    assert_float_equal(s.bmax[1], 1.99f, 1e-6f);
    assert_float_equal(s.bmin[1], 0.0f, 1e-6f);
    rs_scene_free(&s);
}

static void test_cornell_ini(void **state)
{
    (void)state;
    rs_scene s;
    assert_int_equal(rs_scene_load(CORNELL_INI, &s), RS_OK);
    check_invariants(&s);
    assert_int_equal(s.n_indices / 3, 32); /* 36 minus ceiling and light quads */
    assert_int_equal(s.n_hidden_tris, 4);
    assert_int_equal(s.n_mats, 6);
    assert_null(find_mat(&s, "ceiling"));
    assert_null(find_mat(&s, "light"));
    assert_non_null(find_mat(&s, "tallBox"));
    assert_non_null(find_mat(&s, "shortBox"));
    /* no horizontal triangle is left up at the ceiling (1.99) / light (1.98) */
    for (uint32_t i = 0; i < s.n_indices; i += 3) {
        int high = 0;
        for (int k = 0; k < 3; k++)
            high += s.verts[s.indices[i + k]].pos[1] > 1.97f;
        assert_true(high < 3);
    }
    /* generated normals keep the boxes' hard edges: every corner's normal is
     * its flat face's normal (not smoothed across the 90 degree edges) */
    for (uint32_t i = 0; i < s.n_indices; i += 3) {
        const float *a = s.verts[s.indices[i]].pos, *b = s.verts[s.indices[i + 1]].pos,
                    *c = s.verts[s.indices[i + 2]].pos;
        float e1[3], e2[3], fn[3];
        for (int k = 0; k < 3; k++) {
            e1[k] = b[k] - a[k];
            e2[k] = c[k] - a[k];
        }
        rs_vec3_cross(e1, e2, fn);
        rs_vec3_normalize(fn);
        for (int k = 0; k < 3; k++)
            assert_true(rs_vec3_dot(fn, s.verts[s.indices[i + k]].normal) > 0.999f);
    }
    const rs_material *red = find_mat(&s, "leftWall");
    assert_non_null(red);
    assert_float_equal(red->kd[0], 0.63f, 1e-6f);
    assert_float_equal(red->kd[1], 0.065f, 1e-6f);
    assert_float_equal(red->kd[2], 0.05f, 1e-6f);
    assert_float_equal(red->ns, 10.0f, 1e-6f);
    assert_int_equal(red->texture, -1);
    const rs_material *green = find_mat(&s, "rightWall");
    assert_non_null(green);
    assert_float_equal(green->kd[1], 0.45f, 1e-6f);

    float d[3] = {-0.4f, -1.0f, 0.15f};
    rs_vec3_normalize(d);
    for (int k = 0; k < 3; k++)
        assert_float_equal(s.light_dir[k], d[k], 1e-6f);
    assert_float_equal(s.eye[2], 3.9f, 1e-6f);
    assert_float_equal(s.fov, 40.0f, 0.0f);
    assert_int_equal(s.width, 512);
    assert_float_equal(s.ambient, 1.0f, 0.0f);
    assert_int_equal(s.light_has_extents, 0);
    assert_float_equal(s.light_width, 2.0f * s.radius, 1e-6f);

    /* The lighting the scene was chosen for (see cornell.ini): the red wall
     * and the floor face the light, the green and back walls do not; the
     * tall box throws a shadow onto floor that the camera sees; over 30 % of
     * the floor is lit. */
    float L[3] = {-d[0], -d[1], -d[2]};
    int floor = find_mat_index(&s, "floor"), tall = find_mat_index(&s, "tallBox");
    int rightw = find_mat_index(&s, "rightWall"), leftw = find_mat_index(&s, "leftWall");
    int backw = find_mat_index(&s, "backWall");
    for (int dd = 0; dd < s.n_draws; dd++) {
        const rs_draw *dr = &s.draws[dd];
        const float *n = s.verts[s.indices[dr->first_index]].normal;
        float c = rs_vec3_dot(n, L);
        if (dr->material == floor)
            assert_true(c > 0.8f);
        /* the walls face into the box: red +x, green -x, back +z */
        if (dr->material == leftw)
            assert_true(c > 0.2f); /* the red wall is lit */
        if (dr->material == rightw || dr->material == backw)
            assert_true(c < 0.0f); /* green and back walls get bounce only */
    }
    int lit = 0, tall_shadow = 0, seen_shadow = 0, total = 0;
    for (float x = -0.95f; x <= 0.95f; x += 0.05f) {
        for (float z = -1.0f; z <= 0.95f; z += 0.05f) {
            float p[3] = {x, 0.001f, z};
            /* skip points under a box */
            float up[3] = {0, 1, 0};
            if (ray_hits(&s, p, up, tall) || ray_hits(&s, p, up, find_mat_index(&s, "shortBox")))
                continue;
            total++;
            int blocked = ray_hits(&s, p, L, -1);
            lit += !blocked;
            if (blocked && ray_hits(&s, p, L, tall)) {
                tall_shadow++;
                float to_eye[3] = {s.eye[0] - p[0], s.eye[1] - p[1], s.eye[2] - p[2]};
                float t = sqrtf(rs_vec3_dot(to_eye, to_eye));
                for (int k = 0; k < 3; k++)
                    to_eye[k] /= t;
                seen_shadow += !ray_hits(&s, p, to_eye, -1);
            }
        }
    }
    print_message("# cornell floor: %d samples, %d lit, %d in the tall box's shadow, %d of "
                  "those visible from the camera\n",
                  total, lit, tall_shadow, seen_shadow);
    assert_true(lit * 10 > total * 3); /* the walls shade strips along two sides */
    assert_true(tall_shadow > total / 20);
    assert_true(seen_shadow > 10);
    rs_scene_free(&s);
}

/* What hide matches in the Cornell box (assimp 5.2, after pre-transform):
 * mesh names floor ceiling backWall rightWall leftWall shortBox shortBox
 * light (the tall box's faces follow "usemtl tallBox" without a "g" line, so
 * its mesh keeps the name shortBox), node names = mesh names, materials
 * leftWall rightWall floor ceiling backWall shortBox tallBox light. */
static void test_cornell_hide(void **state)
{
    (void)state;
    static const struct {
        const char *hide;
        uint32_t tris;
        const char *gone;
    } cases[] = {
        {"tallBox", 24, "tallBox"},    /* material only */
        {"leftWall", 34, "leftWall"},  /* not the short box after it */
        {"shortBox", 12, "tallBox"},   /* mesh name: both boxes */
        {"CEILING", 34, "ceiling"},    /* letter case ignored */
        {"floor, light", 32, "floor"}, /* commas separate too */
    };
    for (size_t i = 0; i < RS_COUNT(cases); i++) {
        char *ini = rs_sprintf("[model]\npath = %s/%s\nhide = %s\n", g_root, CORNELL_OBJ, cases[i].hide);
        char *p = tmp_file("hide.ini", ini);
        rs_scene s;
        assert_int_equal(rs_scene_load(p, &s), RS_OK);
        check_invariants(&s);
        assert_int_equal(s.n_indices / 3, cases[i].tris);
        assert_int_equal(s.n_hidden_tris, 36 - cases[i].tris);
        assert_null(find_mat(&s, cases[i].gone));
        rs_scene_free(&s);
        free(p);
        free(ini);
    }
    /* a name that matches nothing is a warning, not an error */
    char *ini = rs_sprintf("[model]\npath = %s/%s\nhide = nosuchgroup\n", g_root, CORNELL_OBJ);
    char *p = tmp_file("hide.ini", ini);
    rs_scene s;
    capture_begin();
    int rc = rs_scene_load(p, &s);
    char *err = capture_end();
    assert_int_equal(rc, RS_OK);
    assert_non_null(strstr(err, "warning"));
    assert_non_null(strstr(err, "nosuchgroup"));
    assert_int_equal(s.n_indices / 3, 36);
    rs_scene_free(&s);
    free(err);
    free(p);
    free(ini);
}

/* ---- framing, light matrix ---------------------------------------------------- */

static void test_bare_framing(void **state)
{
    (void)state;
    rs_scene s;
    assert_int_equal(rs_scene_load(MODELS "/tetra_le.ply", &s), RS_OK);
    check_invariants(&s);
    for (int k = 0; k < 3; k++) {
        assert_float_equal(s.center[k], 0.5f, 1e-6f);
        assert_float_equal(s.target[k], s.center[k], 1e-6f);
        assert_float_equal(s.light_center[k], s.center[k], 1e-6f);
    }
    assert_float_equal(s.radius, sqrtf(3.0f) * 0.5f, 1e-6f);
    float v[3] = {s.eye[0] - s.center[0], s.eye[1] - s.center[1], s.eye[2] - s.center[2]};
    float dist = sqrtf(rs_vec3_dot(v, v));
    assert_true(dist > s.radius * 2.0f); /* outside the bounding sphere */
    rs_vec3_normalize(v);
    assert_true(v[2] > 0.8f && v[1] > 0.1f && v[0] > 0.1f); /* front, above, right */
    assert_float_equal(s.up[1], 1.0f, 0.0f);
    assert_float_equal(s.fov, 40.0f, 0.0f);
    assert_true(s.znear > 0.0f && s.znear < dist - s.radius);
    assert_true(s.zfar > dist + s.radius);
    float d[3] = {-0.4f, -1.0f, -0.6f};
    rs_vec3_normalize(d);
    for (int k = 0; k < 3; k++) {
        assert_float_equal(s.light_dir[k], d[k], 1e-6f);
        assert_float_equal(s.light_color[k], 3.0f, 0.0f);
        assert_float_equal(s.background[k], 0.0f, 0.0f);
    }
    assert_int_equal(s.width, 512);
    assert_int_equal(s.height, 512);
    assert_float_equal(s.light_width, 2.0f * s.radius, 1e-6f);
    assert_float_equal(s.light_depth, 2.0f * s.radius, 1e-6f);

    /* Every vertex projects inside the camera's view and depth range. */
    float view[16], proj[16], vp[16];
    rs_mat4_look_at(s.eye, s.target, s.up, view);
    rs_mat4_perspective(s.fov, (float)s.width / s.height, s.znear, s.zfar, proj);
    rs_mat4_mul(proj, view, vp);
    for (uint32_t i = 0; i < s.n_verts; i++) {
        float p[4] = {s.verts[i].pos[0], s.verts[i].pos[1], s.verts[i].pos[2], 1}, o[4];
        rs_mat4_mul_vec4(vp, p, o);
        for (int k = 0; k < 3; k++)
            assert_true(fabsf(o[k] / o[3]) < 1.0f || (k == 2 && o[2] / o[3] >= 0.0f));
    }
    float c4[4] = {s.center[0], s.center[1], s.center[2], 1}, o[4];
    rs_mat4_mul_vec4(vp, c4, o);
    assert_float_equal(o[0] / o[3], 0.0f, 1e-5f);
    assert_float_equal(o[1] / o[3], 0.0f, 1e-5f);

    /* Light matrix (SPEC §2): the sphere centre at the middle of the light
     * frustum; the bounding sphere's points along d at depth 0 and 1. */
    float lm[16];
    rs_scene_light_matrix(&s, lm);
    rs_mat4_mul_vec4(lm, c4, o);
    assert_float_equal(o[0], 0.0f, 1e-5f);
    assert_float_equal(o[1], 0.0f, 1e-5f);
    assert_float_equal(o[2], 0.5f, 1e-5f);
    assert_float_equal(o[3], 1.0f, 1e-6f);
    float r = s.radius;
    float near4[4] = {s.center[0] - d[0] * r, s.center[1] - d[1] * r, s.center[2] - d[2] * r, 1};
    float far4[4] = {s.center[0] + d[0] * r, s.center[1] + d[1] * r, s.center[2] + d[2] * r, 1};
    rs_mat4_mul_vec4(lm, near4, o);
    assert_float_equal(o[2], 0.0f, 1e-5f);
    rs_mat4_mul_vec4(lm, far4, o);
    assert_float_equal(o[2], 1.0f, 1e-5f);
    for (uint32_t i = 0; i < s.n_verts; i++) {
        float p[4] = {s.verts[i].pos[0], s.verts[i].pos[1], s.verts[i].pos[2], 1};
        rs_mat4_mul_vec4(lm, p, o);
        for (int k = 0; k < 2; k++)
            assert_true(fabsf(o[k]) <= 1.0f);
        assert_true(o[2] >= 0.0f && o[2] <= 1.0f);
    }
    /* a light straight down still gives a valid matrix */
    s.light_dir[0] = 0.0f;
    s.light_dir[1] = -1.0f;
    s.light_dir[2] = 0.0f;
    rs_scene_light_matrix(&s, lm);
    for (int i = 0; i < 16; i++)
        assert_true(isfinite(lm[i]));
    rs_mat4_mul_vec4(lm, c4, o);
    assert_float_equal(o[2], 0.5f, 1e-5f);
    float top4[4] = {s.center[0], s.center[1] + r, s.center[2], 1};
    rs_mat4_mul_vec4(lm, top4, o);
    assert_float_equal(o[2], 0.0f, 1e-5f);
    rs_scene_free(&s);
}

static void test_light_extents(void **state)
{
    (void)state;
    char *ini = rs_sprintf("[model]\npath = %s/%s\n[light]\ndirection = 0 0 -2\nwidth = 4\n"
                           "depth = 10\ncenter = 1 2 3\nambient = 0.5\ncolor = 1 2 3\n"
                           "[render]\nwidth = 64\nheight = 32\nbackground = 0.1 0.2 0.3\n",
                           g_root, MODELS "/quad.gltf");
    char *p = tmp_file("extents.ini", ini);
    rs_scene s;
    assert_int_equal(rs_scene_load(p, &s), RS_OK);
    assert_int_equal(s.light_has_extents, 1);
    assert_float_equal(s.light_width, 4.0f, 0.0f);
    assert_float_equal(s.light_depth, 10.0f, 0.0f);
    assert_float_equal(s.light_dir[2], -1.0f, 0.0f);
    assert_float_equal(s.ambient, 0.5f, 0.0f);
    assert_float_equal(s.light_color[2], 3.0f, 0.0f);
    assert_int_equal(s.width, 64);
    assert_int_equal(s.height, 32);
    assert_float_equal(s.background[1], 0.2f, 0.0f);
    float lm[16], o[4];
    rs_scene_light_matrix(&s, lm);
    float c[4] = {1, 2, 3, 1}, e[4] = {1, 2, 8, 1}, x[4] = {3, 2, 3, 1};
    rs_mat4_mul_vec4(lm, c, o);
    assert_float_equal(o[2], 0.5f, 1e-6f);
    rs_mat4_mul_vec4(lm, e, o); /* the light's eye: c - d * D/2 */
    assert_float_equal(o[2], 0.0f, 1e-6f);
    rs_mat4_mul_vec4(lm, x, o); /* W/2 to the side of c: the frustum's edge */
    assert_float_equal(fabsf(o[0]) + fabsf(o[1]), 1.0f, 1e-6f);
    rs_scene_free(&s);
    free(p);
    free(ini);
}

/* ---- up = z, scale, PLY, glTF ------------------------------------------------ */

static void test_up_z_scale(void **state)
{
    (void)state;
    rs_scene a, b;
    assert_int_equal(rs_scene_load(MODELS "/tetra_le.ply", &a), RS_OK);
    char *ini = rs_sprintf("[model]\npath = %s/%s\nup = z\nscale = 2\n", g_root, MODELS "/tetra_le.ply");
    char *p = tmp_file("upz.ini", ini);
    assert_int_equal(rs_scene_load(p, &b), RS_OK);
    check_invariants(&b);
    assert_int_equal(a.n_verts, b.n_verts);
    assert_int_equal(a.n_indices, b.n_indices);
    for (uint32_t i = 0; i < a.n_verts; i++) {
        const float *pa = a.verts[i].pos, *pb = b.verts[i].pos;
        assert_float_equal(pb[0], 2.0f * pa[0], 1e-6f);
        assert_float_equal(pb[1], 2.0f * pa[2], 1e-6f);
        assert_float_equal(pb[2], -2.0f * pa[1], 1e-6f);
        const float *na = a.verts[i].normal, *nb = b.verts[i].normal;
        assert_float_equal(nb[0], na[0], 1e-6f);
        assert_float_equal(nb[1], na[2], 1e-6f);
        assert_float_equal(nb[2], -na[1], 1e-6f);
    }
    /* the apex (0,0,1) is now the top: +z up became +y up */
    assert_float_equal(b.bmax[1], 2.0f, 1e-6f);
    assert_float_equal(b.bmin[2], -2.0f, 1e-6f);
    assert_float_equal(b.radius, 2.0f * a.radius, 1e-5f);
    rs_scene_free(&a);
    rs_scene_free(&b);
    free(p);
    free(ini);
}

static void test_ply_binary(void **state)
{
    (void)state;
    rs_scene le, be;
    assert_int_equal(rs_scene_load(MODELS "/tetra_le.ply", &le), RS_OK);
    assert_int_equal(rs_scene_load(MODELS "/tetra_be.ply", &be), RS_OK);
    check_invariants(&le);
    assert_int_equal(le.n_indices, 12);
    assert_int_equal(be.n_indices, 12);
    assert_int_equal(le.n_verts, be.n_verts);
    assert_memory_equal(le.verts, be.verts, le.n_verts * sizeof *le.verts);
    assert_memory_equal(le.indices, be.indices, le.n_indices * sizeof *le.indices);
    assert_float_equal(le.bmax[2], 1.0f, 0.0f);
    /* no material in a PLY: the default kd 0.8 */
    assert_int_equal(le.n_mats, 1);
    assert_float_equal(le.mats[0].kd[0], 0.8f, 0.0f);
    rs_scene_free(&le);
    rs_scene_free(&be);
}

static void test_gltf(void **state)
{
    (void)state;
    rs_scene s;
    assert_int_equal(rs_scene_load(MODELS "/quad.gltf", &s), RS_OK);
    check_invariants(&s);
    assert_int_equal(s.n_indices / 3, 2);
    assert_int_equal(s.n_mats, 1);
    assert_string_equal(s.mats[0].name, "orange");
    assert_float_equal(s.mats[0].kd[0], 0.9f, 1e-6f);
    assert_float_equal(s.mats[0].kd[1], 0.5f, 1e-6f);
    assert_float_equal(s.mats[0].kd[2], 0.1f, 1e-6f);
    for (uint32_t i = 0; i < s.n_verts; i++) /* generated normals face +y */
        assert_float_equal(s.verts[i].normal[1], 1.0f, 1e-6f);
    assert_float_equal(s.bmin[0], -1.0f, 0.0f);
    assert_float_equal(s.bmax[2], 1.0f, 0.0f);
    rs_scene_free(&s);
    /* hide by node name ("quadNode") leaves nothing: an error */
    char *ini = rs_sprintf("[model]\npath = %s/%s\nhide = quadNode\n", g_root, MODELS "/quad.gltf");
    char *p = tmp_file("hide_all.ini", ini);
    capture_begin();
    int rc = rs_scene_load(p, &s);
    char *err = capture_end();
    assert_int_equal(rc, RS_ERR);
    assert_non_null(strstr(err, "no triangles"));
    free(err);
    free(p);
    free(ini);
}

static void test_degenerate(void **state)
{
    (void)state;
    rs_scene s;
    assert_int_equal(rs_scene_load(MODELS "/degenerate.obj", &s), RS_OK);
    check_invariants(&s);
    assert_int_equal(s.n_indices / 3, 1);
    assert_int_equal(s.n_degenerate, 1);
    /* the bounding box covers only the kept triangle, not the lone vertex */
    assert_float_equal(s.bmax[0], 1.0f, 0.0f);
    assert_float_equal(s.mats[0].kd[1], 0.8f, 0.0f); /* no MTL: default */
    rs_scene_free(&s);
}

static void test_deterministic(void **state)
{
    (void)state;
    rs_scene a, b;
    assert_int_equal(rs_scene_load(CORNELL_INI, &a), RS_OK);
    assert_int_equal(rs_scene_load(CORNELL_INI, &b), RS_OK);
    assert_int_equal(a.n_verts, b.n_verts);
    assert_memory_equal(a.verts, b.verts, a.n_verts * sizeof *a.verts);
    assert_memory_equal(a.indices, b.indices, a.n_indices * sizeof *a.indices);
    assert_memory_equal(a.draws, b.draws, a.n_draws * sizeof *a.draws);
    assert_memory_equal(a.mats, b.mats, a.n_mats * sizeof *a.mats);
    rs_scene_free(&a);
    rs_scene_free(&b);
}

/* ---- textures ------------------------------------------------------------------ */

static void test_texture_mips(void **state)
{
    (void)state;
    /* 3 x 2, rows given top first: top row white/black/white, bottom red */
    uint8_t px[3 * 2 * 4] = {
        255, 255, 255, 255, 0, 0, 0, 255, 255, 255, 255, 255, 255, 0, 0, 255, 255, 0, 0, 255, 255, 0, 0, 0,
    };
    rs_texture t;
    assert_int_equal(rs_texture_from_rgba8(&t, "mem", px, 3, 2, 1), RS_OK);
    assert_int_equal(t.levels, 2); /* 3x2 -> 1x1 */
    assert_int_equal(t.w[1], 1);
    assert_int_equal(t.h[1], 1);
    /* row 0 is the bottom (v = 0): red */
    assert_int_equal(t.pixels[0][0], 255);
    assert_int_equal(t.pixels[0][1], 0);
    assert_int_equal(t.pixels[0][4 * 3 + 1], 255); /* row 1 = top: white */
    /* 1x1 averages texels (0,0),(1,0),(0,1),(1,1): red, red, white, black,
     * in linear light: r = (1+1+1+0)/4, g = b = 1/4; alpha 255 */
    assert_int_equal(t.pixels[1][0], 225); /* sRGB(0.75) = 0.8808 -> 225 */
    assert_int_equal(t.pixels[1][1], 137); /* sRGB(0.25) = 0.5371 -> 137 */
    assert_int_equal(t.pixels[1][3], 255);
    rs_texture_free(&t);

    /* 2x2 grey 50 % in linear light: sRGB 188, not 128 */
    uint8_t bw[16] = {255, 255, 255, 255, 0, 0, 0, 255, 0, 0, 0, 255, 255, 255, 255, 255};
    assert_int_equal(rs_texture_from_rgba8(&t, "bw", bw, 2, 2, 0), RS_OK);
    assert_int_equal(t.levels, 2);
    assert_int_equal(t.pixels[1][0], 188);
    rs_texture_free(&t);

    /* 1024 x 1 -> 11 levels, each floor-halved */
    uint8_t *wide = calloc(1024 * 4, 1);
    assert_int_equal(rs_texture_from_rgba8(&t, "wide", wide, 1024, 1, 0), RS_OK);
    assert_int_equal(t.levels, 11);
    assert_int_equal(t.w[10], 1);
    assert_int_equal(t.h[10], 1);
    rs_texture_free(&t);
    free(wide);
}

static void test_texture_case_and_missing(void **state)
{
    (void)state;
    /* a 2x2 P6 texture named in another letter case than in the MTL */
    char *tex = rs_path_join(g_tmp, "Wall_Tex.PPM");
    FILE *f = fopen(tex, "wb");
    assert_non_null(f);
    fputs("P6\n2 2\n255\n", f);
    const uint8_t rgb[12] = {255, 0, 0, 255, 0, 0, 0, 0, 255, 0, 0, 255}; /* red top */
    fwrite(rgb, 1, sizeof rgb, f);
    fclose(f);
    free(tex);
    char *mtl = tmp_file("t.mtl", "newmtl tex\nKd 1 1 1\nmap_Kd wall_tex.ppm\n"
                                  "newmtl gone\nKd 0.5 0.5 0.5\nmap_Kd no_such.png\n");
    char *obj = tmp_file("t.obj", "mtllib t.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
                                  "vt 0 0\nvt 1 0\nvt 0 1\n"
                                  "usemtl tex\nf 1/1 2/2 3/3\nusemtl gone\nf 1 2 4\n");
    rs_scene s;
    capture_begin();
    int rc = rs_scene_load(obj, &s);
    char *err = capture_end();
    assert_int_equal(rc, RS_OK);
    assert_non_null(strstr(err, "warning"));
    assert_non_null(strstr(err, "no_such.png"));
    assert_int_equal(count_lines(err), 1);
    free(err);
    assert_int_equal(s.n_texs, 1);
    const rs_material *t = find_mat(&s, "tex"), *g = find_mat(&s, "gone");
    assert_non_null(t);
    assert_non_null(g);
    assert_int_equal(t->texture, 0);
    assert_int_equal(g->texture, -1);
    assert_float_equal(g->kd[0], 0.5f, 0.0f);
    assert_non_null(strstr(s.texs[0].path, "Wall_Tex.PPM"));
    assert_int_equal(s.texs[0].levels, 2);
    assert_int_equal(s.texs[0].pixels[0][2], 255); /* row 0 = bottom = blue */
    assert_int_equal(s.texs[0].pixels[0][0], 0);
    assert_int_equal(s.texs[0].pixels[0][8], 255); /* row 1 = top = red */
    /* uv kept as in the file (v = 0 at the bottom) */
    int found = 0;
    for (uint32_t i = 0; i < s.n_verts; i++)
        found += s.verts[i].uv[1] == 1.0f && s.verts[i].pos[1] == 1.0f;
    assert_true(found >= 1);
    rs_scene_free(&s);
    free(mtl);
    free(obj);
}

/* ---- errors -------------------------------------------------------------------- */

typedef struct bad_case {
    const char *body; /* appended after "[model]\npath = <cornell>\n" (2 lines) */
    int line;         /* expected line, 0 = do not check */
    const char *want; /* substring of the one message line */
} bad_case;

/* rs_scene_import alone: no pre-check (frees what it made on error, as
 * rs_scene_load does). */
static int import_only(const char *path, rs_scene *s)
{
    memset(s, 0, sizeof *s);
    rs_model_opts o = {.path = path, .scale = 1.0f};
    int rc = rs_scene_import(s, &o);
    if (rc != RS_OK)
        rs_scene_free(s);
    return rc;
}

/* Loads PATH with LOAD, wants RS_ERR and exactly one error line containing
 * WANT and NAME (the file the message is about; NULL: PATH itself). */
static void expect_error_by(int (*load)(const char *, rs_scene *), const char *path, const char *name,
                            int line, const char *want)
{
    rs_scene s;
    memset(&s, 0x5a, sizeof s);
    capture_begin();
    int rc = load(path, &s);
    char *err = capture_end();
    if (rc != RS_ERR || count_lines(err) != 1 || !strstr(err, want))
        print_message("# %s: rc %d, stderr: %s", path, rc, err);
    assert_int_equal(rc, RS_ERR);
    assert_int_equal(count_lines(err), 1);
    assert_int_equal(rs_error_count(), 1);
    assert_non_null(strstr(err, want));
    assert_non_null(strstr(err, rs_basename(name ? name : path)));
    if (line) {
        char tag[64];
        snprintf(tag, sizeof tag, ":%d: ", line);
        assert_non_null(strstr(err, tag));
    }
    assert_null(s.verts); /* freed and cleared */
    assert_null(s.indices);
    free(err);
}

static void expect_error_in(const char *path, const char *name, int line, const char *want)
{
    expect_error_by(rs_scene_load, path, name, line, want);
}

static void expect_error(const char *path, int line, const char *want)
{
    expect_error_in(path, NULL, line, want);
}

#define LONG_LINE                                                                                            \
    "0123456789012345678901234567890123456789012345678901234567890123456789012345678901234"                  \
    "5678901234567890123456789012345678901234567890123456789012345678901234567890123456789"                  \
    "0123456789012345678901234567890123456789"

static void test_bad_ini(void **state)
{
    (void)state;
    static const bad_case cases[] = {
        {"[camera]\nfoo = 1\n", 4, "camera.foo=1: unknown key"},
        {"[bogus]\nx = 1\n", 4, "bogus.x=1: unknown section"},
        {"[camera]\nfov = abc\n", 4, "camera.fov=abc:"},
        {"[camera]\nfov = 180\n", 4, "camera.fov=180:"},
        {"[camera]\nfov = 0\n", 4, "camera.fov=0:"},
        {"[camera]\neye = 1 2\n", 4, "camera.eye=1 2: want 3"},
        {"[camera]\neye = 1 2 3 4\n", 4, "camera.eye=1 2 3 4:"},
        {"[camera]\neye = 0 nan 1\n", 4, "camera.eye=0 nan 1:"},
        {"[camera]\nnear = inf\n", 4, "camera.near=inf:"},
        {"[camera]\nnear = 0\n", 4, "camera.near=0:"},
        {"[camera]\nnear = 2\nfar = 1\n", 5, "camera.far=1: want far > near"},
        {"[camera]\nfar = 1\nnear = 1\n", 5, "camera.near=1: want near < far"},
        {"[camera]\nnear = 500\n", 4, "camera.near=500: want near < far"},
        {"[camera]\neye = 0 1 0\ntarget = 0 1 0\n", 5, "eye and target coincide"},
        {"[camera]\neye = 0 5 0\ntarget = 0 1 0\n", 0, "parallel"},
        {"[camera]\nup = 0 0 0\n", 4, "camera.up=0 0 0: want a nonzero"},
        {"[light]\ndirection = 0 0 0\n", 4, "light.direction=0 0 0: want a nonzero"},
        {"[light]\ncolor = 1 -1 1\n", 4, "light.color=1 -1 1:"},
        {"[light]\nwidth = -1\n", 4, "light.width=-1:"},
        {"[render]\nwidth = 0\n", 4, "render.width=0: want an integer in 1..16384"},
        {"[render]\nheight = 16385\n", 4, "render.height=16385:"},
        {"[render]\nwidth = 1.5\n", 4, "render.width=1.5:"},
        {"[render]\nbackground = 1e40 0 0\n", 4, "render.background=1e40 0 0:"},
        {"[model]\nup = x\n", 4, "model.up=x: want y or z"},
        {"scale = 0\n", 3, "model.scale=0:"},
        {"path = other.obj\n", 3, "duplicate key (first given on line 2)"},
        {"\n\n[camera]\nthis line has no equals sign\n", 6, "cannot parse line"},
        {"[camera]\n  fov = 1e3\n", 4, "camera.fov=1e3:"}, /* indented: still a key */
        {"; " LONG_LINE "\n[camera]\nfov = 30\n", 3, "line longer than 198"},
        {"[camera]\nfov = 30\n; " LONG_LINE "\n", 5, "line longer than 198"},
    };
    for (size_t i = 0; i < RS_COUNT(cases); i++) {
        char *ini = rs_sprintf("[model]\npath = %s/%s\n%s", g_root, CORNELL_OBJ, cases[i].body);
        char name[32];
        snprintf(name, sizeof name, "bad%zu.ini", i);
        char *p = tmp_file(name, ini);
        expect_error(p, cases[i].line, cases[i].want);
        free(p);
        free(ini);
    }
    /* CRLF line endings parse, and errors still name the right line */
    char *ini = rs_sprintf("[model]\r\npath = %s/%s\r\n[camera]\r\nfov = 45\r\n", g_root, CORNELL_OBJ);
    char *p = tmp_file("crlf.ini", ini);
    rs_scene s;
    assert_int_equal(rs_scene_load(p, &s), RS_OK);
    assert_float_equal(s.fov, 45.0f, 0.0f);
    rs_scene_free(&s);
    free(p);
    free(ini);
    ini = rs_sprintf("[model]\r\npath = %s/%s\r\n[camera]\r\nfov = 450\r\n", g_root, CORNELL_OBJ);
    p = tmp_file("crlf_bad.ini", ini);
    expect_error(p, 4, "camera.fov=450:");
    free(p);
    free(ini);
}

static void test_bad_models(void **state)
{
    (void)state;
    static const struct {
        const char *model, *want;
    } cases[] = {
        {"no_such_model.obj", "cannot load"},
        {MODELS "/lines.obj", "no triangles"},
        {MODELS "/empty.obj", "no triangles (the file has no f statement)"},
        {MODELS "/truncated.obj", "truncated.obj:4: cannot load: f 1 2 3: vertex index 3, only 2 so far"},
        {MODELS "/truncated.ply", "cannot load: binary PLY: truncated"},
    };
    for (size_t i = 0; i < RS_COUNT(cases); i++) {
        /* bare model path */
        expect_error(cases[i].model, 0, cases[i].want);
        /* and through a scene INI */
        char *ini = rs_sprintf("; a comment\n[model]\npath = %s/%s\n", g_root, cases[i].model);
        char name[32];
        snprintf(name, sizeof name, "model%zu.ini", i);
        char *p = tmp_file(name, ini);
        expect_error_in(p, cases[i].model, 0, cases[i].want);
        free(p);
        free(ini);
    }
    /* an OBJ cut inside its last vertex line (assimp kept the made-up
     * third coordinate): the strict pre-pass names the line */
    char *p = tmp_file("cut.obj", "v 0 0 0\nv 1 0 0\nv 0 1");
    expect_error(p, 3, "cannot load: v 0 1: want 3 to 7 numbers");
    free(p);
    p = tmp_file("nomodel.ini", "[camera]\nfov = 30\n");
    expect_error(p, 0, "model.path");
    free(p);
    p = tmp_file("empty.ini", "");
    expect_error(p, 0, "model.path");
    free(p);
    expect_error("tests/data/models/no_such.ini", 0, "cannot read");
}

static void test_rsmc_scenes_env(void **state)
{
    (void)state;
    /* $RSMC_SCENES/ expands the environment variable */
    char *ini = tmp_file("env.ini", "[model]\npath = $RSMC_SCENES/tetra_be.ply\n");
    const char *old = getenv("RSMC_SCENES");
    char *saved = old ? rs_strdup(old) : NULL;
    char *dir = rs_path_join(g_root, MODELS);
    setenv("RSMC_SCENES", dir, 1);
    rs_scene s;
    assert_int_equal(rs_scene_load(ini, &s), RS_OK);
    assert_int_equal(s.n_indices, 12);
    assert_non_null(strstr(s.model_path, "tests/data/models/tetra_be.ply"));
    rs_scene_free(&s);
    if (saved)
        setenv("RSMC_SCENES", saved, 1);
    else
        unsetenv("RSMC_SCENES");
    free(saved);
    free(dir);
    free(ini);
}

/* ---- the import child (src/scene_import.c) -------------------------------------- */

/* Every model field of A and B byte for byte (and the framing made from
 * them). */
static void assert_same_scene(const rs_scene *a, const rs_scene *b)
{
    assert_string_equal(a->model_path, b->model_path);
    assert_int_equal(a->n_verts, b->n_verts);
    assert_int_equal(a->n_indices, b->n_indices);
    assert_int_equal(a->n_draws, b->n_draws);
    assert_int_equal(a->n_mats, b->n_mats);
    assert_int_equal(a->n_texs, b->n_texs);
    assert_int_equal(a->n_degenerate, b->n_degenerate);
    assert_int_equal(a->n_hidden_tris, b->n_hidden_tris);
    assert_memory_equal(a->verts, b->verts, a->n_verts * sizeof *a->verts);
    assert_memory_equal(a->indices, b->indices, a->n_indices * sizeof *a->indices);
    assert_memory_equal(a->draws, b->draws, (size_t)a->n_draws * sizeof *a->draws);
    assert_memory_equal(a->mats, b->mats, (size_t)a->n_mats * sizeof *a->mats);
    for (int i = 0; i < a->n_texs; i++) {
        const rs_texture *x = &a->texs[i], *y = &b->texs[i];
        assert_string_equal(x->path, y->path);
        assert_int_equal(x->levels, y->levels);
        for (int l = 0; l < x->levels; l++) {
            assert_int_equal(x->w[l], y->w[l]);
            assert_int_equal(x->h[l], y->h[l]);
            assert_memory_equal(x->pixels[l], y->pixels[l], (size_t)x->w[l] * x->h[l] * 4);
        }
    }
    assert_memory_equal(a->bmin, b->bmin, sizeof a->bmin);
    assert_memory_equal(a->bmax, b->bmax, sizeof a->bmax);
    assert_memory_equal(a->center, b->center, sizeof a->center);
    assert_memory_equal(&a->radius, &b->radius, sizeof a->radius);
    assert_memory_equal(a->eye, b->eye, sizeof a->eye); /* framed from the bounds */
    assert_memory_equal(a->target, b->target, sizeof a->target);
}

/* A 2 x 2 textured OBJ in the temporary folder (a PPM texture, so stb and
 * the mip chain run in the child too). */
static char *textured_obj(void)
{
    char *tex = rs_path_join(g_tmp, "checker.ppm");
    FILE *f = fopen(tex, "wb");
    assert_non_null(f);
    fputs("P6\n2 2\n255\n", f);
    const uint8_t rgb[12] = {255, 0, 0, 0, 255, 0, 0, 0, 255, 255, 255, 255};
    fwrite(rgb, 1, sizeof rgb, f);
    fclose(f);
    free(tex);
    free(tmp_file("checker.mtl", "newmtl checker\nKd 1 1 1\nmap_Kd checker.ppm\n"));
    return tmp_file("checker.obj", "mtllib checker.mtl\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n"
                                   "usemtl checker\nf 1/1 2/2 3/3\n");
}

/* The scene through the child is the scene loaded in this process, bit
 * for bit: OBJ with and without MTL and textures, PLY of both byte orders
 * and ASCII, glTF with its buffer in a data URI, a file and a .glb, and
 * Sponza (12 JPEG textures) where the shared scenes are. */
static void test_import_same_as_in_process(void **state)
{
    (void)state;
    char *obj = textured_obj();
    char *sponza = shared("dabrovic-sponza/sponza.obj");
    const char *models[] = {CORNELL_INI,
                            MODELS "/degenerate.obj",
                            obj,
                            MODELS "/tetra_le.ply",
                            MODELS "/tetra_be.ply",
                            MODELS "/tetra_ascii.ply",
                            MODELS "/quad.gltf",
                            MODELS "/quad_ext.gltf",
                            MODELS "/quad.glb",
                            sponza ? "scenes/sponza.ini" : NULL};
    int textured = 0;
    for (size_t i = 0; i < RS_COUNT(models) && models[i]; i++) {
        rs_scene child, here;
        assert_int_equal(rs_scene_load(models[i], &child), RS_OK);
        setenv("RSMC_IMPORT_INPROCESS", "1", 1);
        int rc = rs_scene_load(models[i], &here);
        unsetenv("RSMC_IMPORT_INPROCESS");
        assert_int_equal(rc, RS_OK);
        assert_same_scene(&child, &here);
        textured += child.n_texs > 0;
        rs_scene_free(&child);
        rs_scene_free(&here);
    }
    assert_true(textured >= 3);
    if (!sponza)
        print_message("# sponza not found under %s: compared the small models only\n", scenes_dir());
    free(sponza);
    free(obj);
}

/* The PLY that crashed assimp (issue 23): the pre-check refuses its header;
 * past the pre-check, assimp crashes in the child and the load is one
 * line. Then the same through a warm child, which is replaced. */
static void test_import_crash(void **state)
{
    (void)state;
    expect_error(MODELS "/assimp-crash.ply", 1, "cannot load: PLY header: first line 'plY', want 'ply'");
    expect_error_by(import_only, MODELS "/assimp-crash.ply", NULL, 0,
                    "assimp-crash.ply: cannot load: the importer crashed (signal 11)");
    rs_scene_import_keep_warm(1);
    rs_scene a, b;
    assert_int_equal(rs_scene_load(MODELS "/tetra_le.ply", &a), RS_OK);
    expect_error_by(import_only, MODELS "/assimp-crash.ply", NULL, 0, "the importer crashed (signal 11)");
    assert_int_equal(rs_scene_load(MODELS "/tetra_le.ply", &b), RS_OK);
    assert_same_scene(&a, &b);
    rs_scene_free(&a);
    rs_scene_free(&b);
    rs_scene_import_keep_warm(0);
}

static void with_env(const char *key, const char *value, const char *path, const char *want)
{
    setenv(key, value, 1);
    expect_error(path, 0, want);
    unsetenv(key);
}

static void test_import_limits(void **state)
{
    (void)state;
    with_env(
        "RSMC_IMPORT_TIMEOUT_S", "0.000001", CORNELL_OBJ,
        "CornellBox-Original.obj: cannot load: the importer timed out after 1e-06 s (RSMC_IMPORT_TIMEOUT_S)");
    /* The memory limit (RLIMIT_AS: the address space at the fork plus the
     * allowance) is checked in a fresh process, tests/cli/models.sh: here
     * the child inherits this test process's freed heap, where assimp's
     * 16 MiB OBJ buffer may fit without new address space, so whether 1 MiB
     * is exceeded depends on what the earlier tests allocated (it passed in
     * one clone and failed in another). */
    setenv("RSMC_IMPORT_TIMEOUT_S", "abc", 1);
    expect_error_in(CORNELL_OBJ, "RSMC_IMPORT_TIMEOUT_S", 0, "RSMC_IMPORT_TIMEOUT_S=abc: want seconds in");
    unsetenv("RSMC_IMPORT_TIMEOUT_S");
    setenv("RSMC_IMPORT_MEMORY_MB", "-5", 1);
    expect_error_in(CORNELL_OBJ, "RSMC_IMPORT_MEMORY_MB", 0, "RSMC_IMPORT_MEMORY_MB=-5: want an integer");
    unsetenv("RSMC_IMPORT_MEMORY_MB");
    /* 0: no limit */
    setenv("RSMC_IMPORT_MEMORY_MB", "0", 1);
    rs_scene s;
    assert_int_equal(rs_scene_load(CORNELL_OBJ, &s), RS_OK);
    rs_scene_free(&s);
    unsetenv("RSMC_IMPORT_MEMORY_MB");
}

/* The answer the child writes, read back: whole it is the scene; cut at
 * any byte, or with any byte changed, it is refused with a reason or (a
 * changed coordinate, say) taken, and never read out of bounds. */
static void test_import_answer_checked(void **state)
{
    (void)state;
    const char *models[] = {MODELS "/tetra_le.ply", MODELS "/quad_ext.gltf"};
    for (size_t m = 0; m < RS_COUNT(models); m++) {
        rs_scene s;
        memset(&s, 0, sizeof s);
        rs_model_opts o = {.path = models[m], .scale = 1.0f};
        assert_int_equal(rs_scene_read_model(&s, &o), RS_OK);
        char *path = rs_path_join(g_tmp, "answer.bin");
        int fd = open(path, O_RDWR | O_CREAT | O_TRUNC, 0600);
        assert_true(fd >= 0);
        assert_int_equal(rs_scene_write_answer(fd, &s), 0);
        off_t len = lseek(fd, 0, SEEK_END);
        unsigned char *bytes = rs_malloc((size_t)len);
        assert_int_equal(pread(fd, bytes, (size_t)len, 0), len);
        rs_scene back;
        memset(&back, 0, sizeof back);
        assert_null(rs_scene_read_answer(fd, (uint64_t)len, &back));
        assert_same_scene(&back, &s);
        rs_scene_free(&back);
        for (off_t cut = 0; cut < len; cut++) {
            memset(&back, 0, sizeof back);
            assert_non_null(rs_scene_read_answer(fd, (uint64_t)cut, &back));
            rs_scene_free(&back);
        }
        int refused = 0, taken = 0;
        for (off_t at = 0; at < len; at++) {
            static const unsigned char values[] = {0x00, 0xff, 0x7f, 0x80};
            for (size_t v = 0; v < RS_COUNT(values); v++) {
                if (bytes[at] == values[v])
                    continue;
                assert_int_equal(pwrite(fd, &values[v], 1, at), 1);
                memset(&back, 0, sizeof back);
                const char *why = rs_scene_read_answer(fd, (uint64_t)len, &back);
                refused += why != NULL;
                taken += why == NULL;
                if (!why) /* what was taken is safe to index with */
                    check_invariants_model(&back);
                rs_scene_free(&back);
                assert_int_equal(pwrite(fd, &bytes[at], 1, at), 1);
            }
        }
        assert_true(refused > 0 && taken > 0);
        close(fd);
        free(bytes);
        free(path);
        rs_scene_free(&s);
    }
}

/* ---- shared models ---------------------------------------------------------------- */

static void test_bundled_scenes(void **state)
{
    (void)state;
    static const struct {
        const char *ini, *model;
        uint32_t min_tris;
    } scenes[] = {
        {"scenes/bunny.ini", "stanford-bunny/bun_zipper.ply", 69000},
        {"scenes/bunny-144k.ini", "stanford-bunny-mcguire-144k/bunny.obj", 144000},
        {"scenes/nefertiti.ini", "nefertiti/nefertiti.obj", 99000},
        {"scenes/conference.ini", "conference-room/conference.obj", 330000},
        {"scenes/sponza.ini", "dabrovic-sponza/sponza.obj", 66000},
    };
    int ran = 0;
    for (size_t i = 0; i < RS_COUNT(scenes); i++) {
        char *m = shared(scenes[i].model);
        if (!m) {
            if (shared_folder_present(scenes[i].model))
                fail_msg("%s: %s missing from its folder under %s", scenes[i].ini, scenes[i].model,
                         scenes_dir());
            print_message("# %s: %s not found, skipped\n", scenes[i].ini, scenes[i].model);
            continue;
        }
        free(m);
        /* the INIs use $RSMC_SCENES; point it where this test found them */
        rs_scene s;
        assert_int_equal(rs_scene_load(scenes[i].ini, &s), RS_OK);
        check_invariants(&s);
        assert_true(s.n_indices / 3 >= scenes[i].min_tris);
        /* the camera sees the scene's centre in front of it */
        float view[16], c4[4] = {s.center[0], s.center[1], s.center[2], 1}, o[4];
        rs_mat4_look_at(s.eye, s.target, s.up, view);
        rs_mat4_mul_vec4(view, c4, o);
        assert_true(o[2] < 0.0f);
        print_message("# %-22s %7u triangles %3d materials %2d textures %4u degenerate "
                      "%6u hidden  load %.3f s\n",
                      scenes[i].ini, s.n_indices / 3, s.n_mats, s.n_texs, s.n_degenerate, s.n_hidden_tris,
                      s.load_seconds);
        if (strstr(scenes[i].ini, "nefertiti")) /* up = z: her height is now y */
            assert_true(s.bmax[1] - s.bmin[1] > s.bmax[2] - s.bmin[2]);
        if (strstr(scenes[i].ini, "conference")) {
            assert_true(s.bmax[0] - s.bmin[0] < 10.0f); /* metres */
            assert_int_equal(s.n_hidden_tris, 2);       /* the ceiling */
        }
        if (strstr(scenes[i].ini, "sponza")) {
            /* every map_Kd of the MTL was found despite letter case */
            int textured = 0;
            for (int k = 0; k < s.n_mats; k++)
                textured += s.mats[k].texture >= 0;
            assert_int_equal(textured, 19);
            assert_int_equal(s.n_texs, 12);
            const rs_material *luk = find_mat(&s, "sp_00_luk_mali"); /* SP_LUK.JPG */
            assert_non_null(luk);
            assert_true(luk->texture >= 0);
            assert_non_null(strstr(s.texs[luk->texture].path, "sp_luk.JPG"));
            for (int k = 0; k < s.n_texs; k++) {
                const rs_texture *t = &s.texs[k];
                assert_true(t->levels >= 2 && t->levels <= 16);
                assert_int_equal(t->w[t->levels - 1], 1);
                assert_int_equal(t->h[t->levels - 1], 1);
            }
            float u_max = 0.0f;
            for (uint32_t v = 0; v < s.n_verts; v++)
                u_max = fmaxf(u_max, fabsf(s.verts[v].uv[0]));
            assert_true(u_max > 1.0f); /* repeat wrapping needed, as SPEC says */
        }
        rs_scene_free(&s);
        ran++;
    }
    if (!ran)
        skip();
}

static int setup(void **state)
{
    (void)state;
    snprintf(g_tmp, sizeof g_tmp, "/tmp/rsmc-test-scene-XXXXXX");
    if (!mkdtemp(g_tmp))
        return -1;
    if (!getcwd(g_root, sizeof g_root))
        return -1;
    return 0;
}

static int teardown(void **state)
{
    (void)state;
    rs_remove_tree(g_tmp);
    return 0;
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_cornell_bare),
        cmocka_unit_test(test_cornell_ini),
        cmocka_unit_test(test_cornell_hide),
        cmocka_unit_test(test_bare_framing),
        cmocka_unit_test(test_light_extents),
        cmocka_unit_test(test_up_z_scale),
        cmocka_unit_test(test_ply_binary),
        cmocka_unit_test(test_gltf),
        cmocka_unit_test(test_degenerate),
        cmocka_unit_test(test_deterministic),
        cmocka_unit_test(test_texture_mips),
        cmocka_unit_test(test_texture_case_and_missing),
        cmocka_unit_test(test_bad_ini),
        cmocka_unit_test(test_bad_models),
        /* before the shared scenes: assimp's crash on its file writes
         * through the heap the child inherits until it runs off its end,
         * a heap the large scenes would have grown */
        cmocka_unit_test(test_import_crash),
        cmocka_unit_test(test_rsmc_scenes_env),
        cmocka_unit_test(test_bundled_scenes),
        cmocka_unit_test(test_import_same_as_in_process),
        cmocka_unit_test(test_import_limits),
        cmocka_unit_test(test_import_answer_checked),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
