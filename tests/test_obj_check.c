/* test_obj_check.c — the strict OBJ pre-pass (src/obj_check.c): files that
 * must pass (the forms the bundled and shared scenes use) and one case per
 * malformed statement, each with its line and reason. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "obj_check.h"
#include "util.h"

#define QUAD "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"

/* Runs the check on TEXT with stderr captured; returns the rc, the text in
 * *ERR (caller frees). */
static void capture_stderr_begin(void);
static char *capture_stderr_end(void);

static int check_captured(const char *text, char **err)
{
    capture_stderr_begin();
    rs_error_reset();
    int rc = rs_obj_check_text("m.obj", text, strlen(text));
    *err = capture_stderr_end();
    return rc;
}

static FILE *capture_tmp;
static int capture_saved = -1;

static void capture_stderr_begin(void)
{
    fflush(stderr);
    capture_tmp = tmpfile();
    assert_non_null(capture_tmp);
    capture_saved = dup(2);
    dup2(fileno(capture_tmp), 2);
}

static char *capture_stderr_end(void)
{
    fflush(stderr);
    dup2(capture_saved, 2);
    close(capture_saved);
    long n = ftell(capture_tmp);
    rewind(capture_tmp);
    char *s = rs_calloc((size_t)n + 1, 1);
    assert_int_equal(fread(s, 1, (size_t)n, capture_tmp), (size_t)n);
    fclose(capture_tmp);
    return s;
}

static void test_good(void **state)
{
    (void)state;
    static const char *const good[] = {
        QUAD "f 1 2 3 4\n",                                    /* a quad */
        QUAD "f -4 -3 -2 -1\n",                                /* relative indices, as the Cornell box */
        "v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nf 1 2 3\r\n",        /* CR LF, as the conference room */
        "v 0 0 0 1\nv 1 0 0 0.5 0.5 0.5\nv 0 1e-3 0 1 1 1 1\n" /* w, colours */
        "vt 0.5\nvt 0 1\nvt 0 1 0\nvn 0 0 1\nf 1/1/1 2/2/1 3/3/1\nf 1//1 2//1 3//1\nf 1/1 2/2 3/3\n",
        "# comment\n\n  \t\nmtllib m.mtl\no box\ng a b\ns off\nusemtl red\nv +1 -2. .5 # a comment\n",
        QUAD "l 1 2\np 3\nf 1 2 3 # trailing comment\n",
        "v 1E+3 -2e-2 0", /* no final line end */
        "",
    };
    for (size_t i = 0; i < RS_COUNT(good); i++) {
        char *err = NULL;
        int rc = check_captured(good[i], &err);
        if (rc != RS_OK)
            print_message("# case %zu: %s", i, err);
        assert_int_equal(rc, RS_OK);
        assert_string_equal(err, "");
        free(err);
    }
}

static void test_bad(void **state)
{
    (void)state;
    static const struct {
        const char *text, *want;
    } bad[] = {
        {"v 0 0 0\nv 1 0 0\nv 0 1", "m.obj:3: cannot load: v 0 1: want 3 to 7 numbers"}, /* cut file */
        {"v 0 0 0\nv 1 0\n",
         "m.obj:2: cannot load: v 1 0: want 3 to 7 numbers (x y z [w], or x y z r g b), got 2"},
        {"v 0 0 0 1 2 3 4 5\n", "m.obj:1: cannot load: v 0 0 0 1 2 3 4 5: want 3 to 7 numbers"},
        {"v 0 zero 0\n", "m.obj:1: cannot load: v 0 zero 0: 'zero' is not a finite number"},
        {"v 0 nan 0\n", "'nan' is not a finite number"},
        {"v 0 1e999 0\n", "'1e999' is not a finite number"},
        {"v 0 0x10 0\n", "'0x10' is not a finite number"},
        {"v 0 1.0.0 0\n", "'1.0.0' is not a finite number"},
        {"vn 0 1\n", "m.obj:1: cannot load: vn 0 1: want 3 numbers (x y z), got 2"},
        {"vn 0 1 0 0\n", "want 3 numbers (x y z), got 4"},
        {"vt\n", "m.obj:1: cannot load: vt: want 1 to 3 numbers (u [v [w]]), got 0"},
        {"vt 0 a\n", "'a' is not a finite number"},
        {QUAD "f 1 2\n", "m.obj:5: cannot load: f 1 2: face with 2 vertices, want 3 or more"},
        {QUAD "f 1 2 0\n", "m.obj:5: cannot load: f 1 2 0: vertex index 0 (OBJ counts from 1)"},
        {QUAD "f 1 2 5\n", "m.obj:5: cannot load: f 1 2 5: vertex index 5, only 4 so far"},
        {QUAD "f -1 -2 -5\n", "vertex index -5, only 4 so far"},
        {"v 0 0 0\nf 1 2 3\nv 1 0 0\nv 0 1 0\n",
         "m.obj:2: cannot load: f 1 2 3: vertex index 2, only 1 so far"},
        {QUAD "f 1 2 x\n", "vertex index 'x' is not an integer"},
        {QUAD "f 1 2 3.5\n", "vertex index '3.5' is not an integer"},
        {QUAD "vt 0 0\nf 1/1 2/2 3/3\n",
         "m.obj:6: cannot load: f 1/1 2/2 3/3: texture coordinate index 2, only 1"},
        {QUAD "f 1// 2 3\n", "normal index missing"},
        {QUAD "f 1/ 2 3\n", "texture coordinate index missing"},
        {QUAD "vn 0 0 1\nf 1//2 2//1 3//1\n", "normal index 2, only 1 so far"},
        {QUAD "f 1/1/1/1 2 3\n", "vertex reference '1/1/1/1' has more than 3 parts"},
        {QUAD "f /1 2 3\n", "vertex index missing"},
        {QUAD "l 1\n", "m.obj:5: cannot load: l 1: line with 1 vertices, want 2 or more"},
        {QUAD "p\n", "point with 0 vertices, want 1 or more"},
        {"v 0 0 0\r\nv 1 0\r\n", "m.obj:2: cannot load: v 1 0: want"}, /* CR LF: no CR in the message */
        {QUAD "usemtl\n", "m.obj:5: cannot load: usemtl: no name"},
        {QUAD "mtllib   # only a comment\n", "m.obj:5: cannot load: mtllib   # only a comment: no name"},
        {"v 0 0 0\nv 1 0\x1b 0\n", "m.obj:2: cannot load: control byte 0x1b (an OBJ file is text)"},
    };
    for (size_t i = 0; i < RS_COUNT(bad); i++) {
        char *err = NULL;
        int rc = check_captured(bad[i].text, &err);
        if (rc != RS_ERR || !strstr(err, bad[i].want))
            print_message("# case %zu: rc %d, stderr: %s", i, rc, err);
        assert_int_equal(rc, RS_ERR);
        assert_non_null(strstr(err, bad[i].want));
        assert_int_equal(strchr(err, '\n') - err + 1, (long)strlen(err)); /* one line */
        assert_null(strchr(err, '\r'));
        free(err);
    }
}

/* A statement of no OBJ keyword (an exporter's own line, an MTL line) is
 * skipped as assimp skips it, with one warning naming the first one. */
static void test_unknown_statement(void **state)
{
    (void)state;
    char *err = NULL;
    assert_int_equal(check_captured("v 0 0 0\nvv 1 2 3\nKd 1 1 1\nv 1 0 0\n", &err), RS_OK);
    assert_non_null(strstr(err, "m.obj:2: 2 statements of no OBJ keyword skipped (the first: 'vv')"));
    assert_int_equal(strchr(err, '\n') - err + 1, (long)strlen(err)); /* one line */
    free(err);
    assert_int_equal(check_captured("v 0 0 0\n#MRGB ff\n", &err), RS_OK);
    assert_string_equal(err, ""); /* a comment is no statement */
    free(err);
}

/* A NUL byte (strlen would stop at it) and a file without faces, which the
 * model loader's check refuses. */
static void test_nul_and_no_face(void **state)
{
    (void)state;
    static const char nul[] = "v 0 0 0\n# a NUL \0 in a comment\nf 1 1 1\n";
    fflush(stderr);
    capture_stderr_begin();
    rs_error_reset();
    assert_int_equal(rs_obj_check_text("m.obj", nul, sizeof nul - 1), RS_ERR);
    char *err = capture_stderr_end();
    assert_non_null(strstr(err, "m.obj:2: cannot load: control byte 0x00 (an OBJ file is text)"));
    free(err);
    static const char *const faceless[] = {"", "# only a comment\n", QUAD "l 1 2\np 3\n"};
    for (size_t i = 0; i < RS_COUNT(faceless); i++) {
        capture_stderr_begin();
        rs_error_reset();
        assert_int_equal(rs_obj_check_model("m.obj", faceless[i], strlen(faceless[i])), RS_ERR);
        err = capture_stderr_end();
        assert_string_equal(err, "rsmc: m.obj: no triangles (the file has no f statement)\n");
        free(err);
        /* the text itself is fine */
        assert_int_equal(rs_obj_check_text("m.obj", faceless[i], strlen(faceless[i])), RS_OK);
    }
    assert_int_equal(rs_obj_check_model("m.obj", QUAD "f 1 2 3\n", strlen(QUAD "f 1 2 3\n")), RS_OK);
}

/* A long statement is cut in the message, which stays one short line. */
static void test_long_statement(void **state)
{
    (void)state;
    rs_buf b = {0};
    rs_buf_puts(&b, "v 0 0 0\nf");
    for (int i = 0; i < 40; i++)
        rs_buf_puts(&b, " 1");
    rs_buf_puts(&b, " 2\n");
    char *err = NULL;
    assert_int_equal(check_captured(b.data, &err), RS_ERR);
    assert_non_null(strstr(err, "...: vertex index 2, only 1 so far"));
    assert_true(strlen(err) < 200);
    free(err);
    rs_buf_free(&b);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_good),
        cmocka_unit_test(test_bad),
        cmocka_unit_test(test_unknown_statement),
        cmocka_unit_test(test_long_statement),
        cmocka_unit_test(test_nul_and_no_face),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
