/* test_model_damage.c — damaged models, the held-out way (issue 23): the
 * bundled small models (the Cornell box OBJ and its MTL, the PLY
 * tetrahedra in both byte orders and ASCII, the glTF quad with its buffer
 * in a data URI, beside it in a .bin with a PNG texture, and in a .glb)
 * cut at many offsets and with single bytes changed, each copy loaded
 * through rs_scene_load (the pre-checks here, the import in the child).
 * Every load either works, with a scene the renderers can index, or fails
 * with exactly one error line naming the model; nothing kills this
 * process. Deterministic: the offsets and bytes are fixed. Runs from the
 * repo root. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "scene.h"
#include "util.h"

static char g_tmp[256];

#include "capture.h"

typedef struct source {
    const char *label, *dir, *main;
    const char *companions[2];
} source;

static const source sources[] = {
    {"Cornell box OBJ + MTL", "scenes/cornell-box", "CornellBox-Original.obj", {"CornellBox-Original.mtl"}},
    {"binary PLY, little endian", "tests/data/models", "tetra_le.ply", {NULL}},
    {"binary PLY, big endian", "tests/data/models", "tetra_be.ply", {NULL}},
    {"ASCII PLY", "tests/data/models", "tetra_ascii.ply", {NULL}},
    {"glTF, data URI buffer", "tests/data/models", "quad.gltf", {NULL}},
    {"glTF, .bin buffer and PNG", "tests/data/models", "quad_ext.gltf", {"quad_ext.bin", "quad_ext.png"}},
    {"glTF binary (.glb)", "tests/data/models", "quad.glb", {NULL}},
};

/* The bytes written over one byte of a copy, in turn: the ones that end a
 * token or a line, or turn a number into another. */
static const unsigned char values[] = {0x00, 0xff, '9', '\n', ' ', '-', '.', '"', '}', ',', 'e', '/', 0x80};

typedef struct tally {
    int loaded, refused, crashed;
} tally;

static void write_file(const char *path, const unsigned char *d, size_t n)
{
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(d, 1, n, f), n);
    assert_int_equal(fclose(f), 0);
}

static int count_lines(const char *s)
{
    int n = 0;
    for (; *s; s++)
        n += *s == '\n';
    return n;
}

/* Loads MAIN; checks the outcome (WHAT says which damage, for messages). */
static void load_checked(const char *main, const char *what, tally *t)
{
    rs_scene s;
    capture_begin_in(g_tmp);
    int rc = rs_scene_load(main, &s);
    char *err = capture_end();
    if (rc == RS_OK) {
        /* warnings only (a texture that no longer decodes), and a scene
         * that is safe to draw */
        for (const char *l = err; *l; l = strchr(l, '\n') + 1)
            if (strncmp(l, "rsmc: warning: ", 15) != 0)
                fail_msg("%s: loaded, but printed: %s", what, err);
        assert_true(s.n_indices > 0 && s.n_indices % 3 == 0);
        for (uint32_t i = 0; i < s.n_indices; i++)
            assert_true(s.indices[i] < s.n_verts);
        for (int d = 0; d < s.n_draws; d++)
            assert_true(s.draws[d].material >= 0 && s.draws[d].material < s.n_mats &&
                        (uint64_t)s.draws[d].first_index + s.draws[d].index_count <= s.n_indices);
        for (int m = 0; m < s.n_mats; m++)
            assert_true(s.mats[m].texture >= -1 && s.mats[m].texture < s.n_texs);
        assert_true(isfinite(s.radius) && s.radius > 0.0f);
        rs_scene_free(&s);
        t->loaded++;
    } else {
        if (count_lines(err) != 1 || strncmp(err, "rsmc: ", 6) != 0 || !strstr(err, rs_basename(main)) ||
            rs_error_count() != 1)
            fail_msg("%s: refused with %d lines (want 1 naming %s): %s", what, count_lines(err),
                     rs_basename(main), err);
        t->refused++;
        t->crashed += strstr(err, "the importer crashed") != NULL;
    }
    free(err);
}

/* Every damage of the file NAME (one of the source's files, copied into
 * DIR): N cuts spread over it, and N single-byte changes. */
static void damage_file(const char *dir, const char *main, const char *name, int n, tally *t)
{
    char *path = rs_path_join(dir, name);
    size_t len = 0;
    unsigned char *orig = (unsigned char *)rs_read_file(path, &len);
    assert_non_null(orig);
    assert_true(len > 0);
    unsigned char *copy = rs_malloc(len);
    char what[400];
    for (int k = 0; k < n; k++) {
        size_t cut = len * (size_t)k / (size_t)n;
        write_file(path, orig, cut);
        snprintf(what, sizeof what, "%s cut to %zu of %zu bytes", name, cut, len);
        load_checked(main, what, t);
    }
    for (int k = 0; k < n; k++) {
        size_t at = (len * (size_t)k / (size_t)n + (size_t)k * 7) % len;
        memcpy(copy, orig, len);
        unsigned char v = values[(size_t)k % RS_COUNT(values)];
        copy[at] = copy[at] == v ? (unsigned char)(v ^ 0x20) : v;
        write_file(path, copy, len);
        snprintf(what, sizeof what, "%s with byte %zu of %zu set to 0x%02x", name, at, len, copy[at]);
        load_checked(main, what, t);
    }
    write_file(path, orig, len);
    free(copy);
    free(orig);
    free(path);
}

static void test_damaged_models(void **state)
{
    (void)state;
    for (size_t i = 0; i < RS_COUNT(sources); i++) {
        const source *src = &sources[i];
        char *dir = rs_sprintf("%s/src%zu", g_tmp, i);
        assert_int_equal(rs_mkdir_p(dir), RS_OK);
        const char *files[3] = {src->main, src->companions[0], src->companions[1]};
        for (int f = 0; f < 3 && files[f]; f++) {
            char *from = rs_path_join(src->dir, files[f]), *to = rs_path_join(dir, files[f]);
            size_t n;
            unsigned char *d = (unsigned char *)rs_read_file(from, &n);
            assert_non_null(d);
            write_file(to, d, n);
            free(d);
            free(to);
            free(from);
        }
        char *main = rs_path_join(dir, src->main);
        tally t = {0, 0, 0};
        load_checked(main, "the intact copy", &t);
        assert_int_equal(t.loaded, 1);
        for (int f = 0; f < 3 && files[f]; f++)
            damage_file(dir, main, files[f], f == 0 ? 20 : 10, &t);
        print_message("# %-27s %3d damaged copies: %3d loaded, %3d refused (%d by an importer crash)\n",
                      src->label, t.loaded + t.refused - 1, t.loaded - 1, t.refused, t.crashed);
        free(main);
        free(dir);
    }
}

static int setup(void **state)
{
    (void)state;
    snprintf(g_tmp, sizeof g_tmp, "/tmp/rsmc-test-damage-XXXXXX");
    if (!mkdtemp(g_tmp))
        return -1;
    /* a hang costs seconds, not the 120 s default */
    setenv("RSMC_IMPORT_TIMEOUT_S", "20", 1);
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
        cmocka_unit_test(test_damaged_models),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
