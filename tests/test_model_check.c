/* test_model_check.c — the strict PLY and glTF pre-passes (src/ply_check.c,
 * src/gltf_check.c): files that must pass, and one case per refused form,
 * each one error line with its reason. Runs from the repo root. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "gltf_check.h"
#include "ply_check.h"
#include "util.h"

#define MODELS "tests/data/models"

static char g_tmp[256];

#include "capture.h"

typedef int (*check_fn)(const char *name, const unsigned char *data, size_t len);

/* Runs FN on LEN bytes of DATA as file NAME with stderr captured; returns
 * the rc and the text in *ERR (caller frees). */
static int run_check(check_fn fn, const char *name, const void *data, size_t len, char **err)
{
    capture_begin_in(g_tmp);
    int rc = fn(name, data, len);
    *err = capture_end();
    return rc;
}

static void expect_ok(check_fn fn, const char *name, const void *data, size_t len)
{
    char *err = NULL;
    int rc = run_check(fn, name, data, len, &err);
    if (rc != RS_OK)
        print_message("# %s: %s", name, err);
    assert_int_equal(rc, RS_OK);
    assert_string_equal(err, "");
    free(err);
}

static void expect_bad(check_fn fn, const char *name, const void *data, size_t len, const char *want)
{
    char *err = NULL;
    int rc = run_check(fn, name, data, len, &err);
    if (rc != RS_ERR || !strstr(err, want))
        print_message("# want '%s': rc %d, stderr: %s", want, rc, err);
    assert_int_equal(rc, RS_ERR);
    assert_non_null(strstr(err, want));
    assert_int_equal(strchr(err, '\n') - err + 1, (long)strlen(err)); /* one line */
    assert_int_equal(strncmp(err, "rsmc: ", 6), 0);
    assert_non_null(strstr(err, name));
    free(err);
}

static unsigned char *file_bytes(const char *path, size_t *len)
{
    unsigned char *d = (unsigned char *)rs_read_file(path, len);
    assert_non_null(d);
    return d;
}

/* FN passes each of the N files of tests/data/models. */
static void expect_files_ok(check_fn fn, const char *const *files, size_t n)
{
    for (size_t i = 0; i < n; i++) {
        char *p = rs_path_join(MODELS, files[i]);
        size_t len;
        unsigned char *d = file_bytes(p, &len);
        expect_ok(fn, p, d, len);
        free(d);
        free(p);
    }
}

/* ---- PLY ------------------------------------------------------------------ */

#define PLY_HEAD                                                                                             \
    "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"        \
    "element face 1\nproperty list uchar int vertex_indices\nend_header\n"
#define PLY_BODY "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"

static void ply_ok(const char *text)
{
    expect_ok(rs_ply_check_data, "m.ply", text, strlen(text));
}

static void ply_bad(const char *text, const char *want)
{
    expect_bad(rs_ply_check_data, "m.ply", text, strlen(text), want);
}

static void test_ply_good(void **state)
{
    (void)state;
    static const char *const files[] = {"tetra_le.ply", "tetra_be.ply", "tetra_ascii.ply"};
    expect_files_ok(rs_ply_check_data, files, RS_COUNT(files));
    ply_ok(PLY_HEAD PLY_BODY);
    ply_ok(PLY_HEAD "0 0 0\r\n1 0 0\r\n0 1 0\r\n3 0 1 2\r\n"); /* CR LF */
    ply_ok("ply\r\nformat ascii 1.0\r\ncomment x\r\nobj_info y\r\nelement vertex 1\r\nproperty double x\r\n"
           "end_header\r\n-1.5e3\r\n");
    ply_ok(PLY_HEAD "  0\t0 0  \n1 0 0\n0 1 0\n3 0 1 2\nanything after the last element\n");
    ply_ok("ply\nformat ascii 1.0\nelement nothing 0\nelement vertex 1\nproperty uint8 i\nend_header\n255\n");
    ply_ok("ply\nformat ascii 1.0\nelement vertex 0\nproperty float x\nend_header"); /* no final newline */
}

static void test_ply_header(void **state)
{
    (void)state;
    ply_bad("plY\nformat ascii 1.0\nend_header\n",
            "m.ply:1: cannot load: PLY header: first line 'plY', want 'ply'");
    ply_bad("ply\nformat ascii 1.0\n", "m.ply: cannot load: PLY header: no end_header line");
    ply_bad("ply\nformat ascii 1.0\nelement vertex 3\npro",
            "PLY header: no end_header line (the file ends inside line 4 of the header)");
    ply_bad("ply\nformat ascii 1.0\ncomment a\x01z\nend_header\n",
            "m.ply:3: cannot load: PLY header: control or non-ASCII byte 0x01");
    const char nul[] = "ply\nformat\0ascii 1.0\nend_header\n";
    expect_bad(rs_ply_check_data, "m.ply", nul, sizeof nul - 1, "m.ply:2: cannot load: PLY header: control");
    ply_bad("ply\nformat ascii 2.0\nend_header\n",
            "m.ply:2: cannot load: PLY header: 'format ascii 2.0': want");
    ply_bad("ply\nformat binary_little_endianXY 1.0\nend_header\n", "want format ascii");
    ply_bad("ply\nformat ascii 1.0\nformat ascii 1.0\nend_header\n", "a second format line");
    ply_bad("ply\nelement vertex 1\nformat ascii 1.0\nend_header\n", "element before the format line");
    ply_ok("ply\nformat ascii 1.0\nend_header\n0\n"); /* no element: nothing read */
    ply_bad("ply\nend_header\n", "m.ply: cannot load: PLY header: no format line");
    ply_bad("ply\nformat ascii 1.0\nelement vertex -1\nend_header\n",
            "'element vertex -1': count '-1' is not an integer 0..4294967295");
    ply_bad("ply\nformat ascii 1.0\nelement vertex 4294967296\nend_header\n",
            "is not an integer 0..4294967295");
    ply_bad("ply\nformat ascii 1.0\nelement vertex\nend_header\n", "want element NAME COUNT");
    ply_bad("ply\nformat ascii 1.0\nelement v 0\nelement v 0\nend_header\n", "a second element 'v'");
    ply_bad("ply\nformat ascii 1.0\nproperty float x\nend_header\n", "property before any element");
    ply_bad("ply\nformat ascii 1.0\nelement vertex 1\nproperty flot x\nend_header\n", "unknown type 'flot'");
    ply_bad("ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float x\nend_header\n",
            "a second property 'x' in element 'vertex'");
    ply_bad("ply\nformat ascii 1.0\nelement face 1\nproperty list float int vertex_indices\nend_header\n",
            "list count type 'float' is not an integer type");
    ply_bad("ply\nformat ascii 1.0\nelement face 1\nproperty list uchar float vertex_indices\nend_header\n",
            "vertex indices of type 'float', want an integer type");
    ply_bad("ply\nformat ascii 1.0\nelement face 1\nproperty list uchar int\nend_header\n",
            "want property list COUNT_TYPE TYPE NAME");
    ply_bad("ply\nformat ascii 1.0\n$clr.difloat y\nend_header\n", "m.ply:3: cannot load: PLY header: "
                                                                   "'$clr.difloat y': unknown line");
    ply_bad("ply\nformat ascii 1.0\n\nend_header\n", "m.ply:3: cannot load: PLY header: empty line");
    ply_bad("ply\nformat ascii 1.0\nend_header x\n", "want end_header alone");
    ply_bad("ply\nformat ascii 1.0\nelement vertex 3\nend_header\n",
            "element 'vertex' has 3 instances and no property");
}

static void test_ply_ascii_body(void **state)
{
    (void)state;
    ply_bad(PLY_HEAD "0 0 0\n1 0 0\n",
            "m.ply: cannot load: PLY: truncated: the file ends before vertex 2 of 3");
    ply_bad(PLY_HEAD "0 0 0\n1 0\n0 1 0\n3 0 1 2\n",
            "m.ply:11: cannot load: PLY: '1 0': vertex 1: too few values (property 'z')");
    ply_bad(PLY_HEAD "0 0 0 0\n", "m.ply:10: cannot load: PLY: '0 0 0 0': vertex 0: more values than its 3");
    ply_bad(PLY_HEAD "0 0 0\n1 0 zz\n", "vertex 1: property 'z': 'zz' is not a finite number");
    ply_bad(PLY_HEAD "0 0 nan\n", "'nan' is not a finite number");
    ply_bad(PLY_HEAD "0 0 1e999\n", "'1e999' is not a finite number");
    ply_bad(PLY_HEAD "0 0 0x1\n", "'0x1' is not a finite number");
    ply_bad(PLY_HEAD "\n", "m.ply:10: cannot load: PLY: '': vertex 0: too few values");
    ply_bad(PLY_HEAD "0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n",
            "m.ply:13: cannot load: PLY: face 0: vertex index 3, want 0..2");
    ply_bad(PLY_HEAD "0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n", "vertex index -1, want 0..2");
    ply_bad(PLY_HEAD "0 0 0\n1 0 0\n0 1 0\n3 0 1.5 2\n",
            "property 'vertex_indices': '1.5' is not an integer");
    ply_bad(PLY_HEAD "0 0 0\n1 0 0\n0 1 0\n256 0 1 2\n",
            "list 'vertex_indices' count '256' is not an integer");
    ply_bad(PLY_HEAD "0 0 0\n1 0 0\n0 1 0\n-1\n", "count '-1' is not an integer >= 0");
    ply_bad(PLY_HEAD "0 0 0\n1 0 0\n0 1 0\n4 0 1 2\n", "face 0: too few values (property 'vertex_indices')");
    ply_bad(PLY_HEAD "0 0 0\n1 0 0\n0 1 0\n\n", "face 0: too few values (no count of list 'vertex_indices')");
    ply_bad("ply\nformat ascii 1.0\nelement vertex 1\nproperty uchar r\nend_header\n256\n",
            "property 'r': '256' is not an integer of its type");
}

/* Binary bodies: the tetrahedron's own bytes, cut or changed. */
static void test_ply_binary_body(void **state)
{
    (void)state;
    size_t n;
    unsigned char *d = file_bytes(MODELS "/tetra_le.ply", &n);
    const char *body = strstr((const char *)d, "end_header\n") + 11;
    size_t head = (size_t)(body - (const char *)d);
    for (size_t cut = head; cut < n; cut++)
        expect_bad(rs_ply_check_data, "t.ply", d, cut, "cannot load: binary PLY: truncated");
    /* 4 vertices of 12 bytes, then the faces: count byte, 3 int indices */
    unsigned char *e = rs_malloc(n);
    memcpy(e, d, n);
    e[head + 48 + 1] = 9; /* face 0, first index */
    expect_bad(rs_ply_check_data, "t.ply", e, n, "binary PLY: face 0: vertex index 9, want 0..3");
    memcpy(e, d, n);
    e[head + 48 + 13 + 1] = 0xff; /* face 1, first index: 255 */
    expect_bad(rs_ply_check_data, "t.ply", e, n, "binary PLY: face 1: vertex index 255, want 0..3");
    memcpy(e, d, n);
    e[head + 48] = 200; /* face 0 claims 200 indices */
    expect_bad(rs_ply_check_data, "t.ply", e, n, "binary PLY: truncated: face 0 of 4 ends past the end");
    free(e);
    /* a count the file cannot hold: refused before any instance is walked */
    const char *big = "ply\nformat binary_little_endian 1.0\nelement vertex 4000000000\nproperty float x\n"
                      "end_header\n\1\2\3\4";
    expect_bad(rs_ply_check_data, "b.ply", big, strlen(big),
               "binary PLY: truncated: 4000000000 instances of element 'vertex' need at least 16000000000 "
               "bytes, 4 are left");
    /* a signed list count below zero */
    const char neg[] = "ply\nformat binary_big_endian 1.0\nelement face 1\nproperty list char int "
                       "vertex_indices\nend_header\n\xff";
    expect_bad(rs_ply_check_data, "n.ply", neg, sizeof neg - 1,
               "binary PLY: face 0: list 'vertex_indices' has -1");
    free(d);
}

/* ---- glTF -------------------------------------------------------------------- */

/* The quad of tests/data/models/quad.gltf, compact, so that each case is one
 * replacement of a unique piece of text. */
#define QUAD_B64 "AACAvwAAAAAAAIC/AACAPwAAAAAAAIC/AACAPwAAAAAAAIA/AACAvwAAAAAAAIA/AAADAAIAAAACAAEA"
static const char quad[] =
    "{\"asset\":{\"version\":\"2.0\"},\"scene\":0,\"scenes\":[{\"nodes\":[0]}],"
    "\"nodes\":[{\"name\":\"quadNode\",\"mesh\":0}],"
    "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0},\"indices\":1,\"material\":0}]}],"
    "\"materials\":[{\"name\":\"orange\",\"pbrMetallicRoughness\":{\"baseColorFactor\":[0.9,0.5,0.1,1]}}],"
    "\"buffers\":[{\"byteLength\":60,\"uri\":\"data:application/octet-stream;base64," QUAD_B64 "\"}],"
    "\"bufferViews\":[{\"buffer\":0,\"byteOffset\":0,\"byteLength\":48},"
    "{\"buffer\":0,\"byteOffset\":48,\"byteLength\":12}],"
    "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":4,\"type\":\"VEC3\"},"
    "{\"bufferView\":1,\"componentType\":5123,\"count\":6,\"type\":\"SCALAR\"}]}";

/* The end of QUAD, to append top-level arrays before. */
#define END "\"type\":\"SCALAR\"}]}"
#define END_WITH(x) "\"type\":\"SCALAR\"}]," x "}"

/* QUAD with FROM replaced by TO (FROM must occur exactly once). */
static char *quad_with(const char *from, const char *to)
{
    const char *at = strstr(quad, from);
    assert_non_null(at);
    assert_null(strstr(at + 1, from));
    return rs_sprintf("%.*s%s%s", (int)(at - quad), quad, to, at + strlen(from));
}

static void gltf_bad(const char *from, const char *to, const char *want)
{
    char *t = quad_with(from, to);
    expect_bad(rs_gltf_check_data, "q.gltf", t, strlen(t), want);
    free(t);
}

static void gltf_ok(const char *from, const char *to)
{
    char *t = quad_with(from, to);
    expect_ok(rs_gltf_check_data, "q.gltf", t, strlen(t));
    free(t);
}

static void test_gltf_good(void **state)
{
    (void)state;
    static const char *const files[] = {"quad.gltf", "quad_ext.gltf", "quad.glb"};
    expect_files_ok(rs_gltf_check_data, files, RS_COUNT(files));
    expect_ok(rs_gltf_check_data, "q.gltf", quad, strlen(quad));
    gltf_ok("\"version\":\"2.0\"", "\"version\":\"1.0\""); /* glTF 1: not ours to check */
    gltf_ok(END, END "  \n");                              /* blanks after the object */
    gltf_ok("\"nodes\":[{\"name\":\"quadNode\",\"mesh\":0}]",
            "\"nodes\":[{\"children\":[1,2]},{\"mesh\":0},{\"children\":[3]},{}]");
}

static void test_gltf_bad(void **state)
{
    (void)state;
    expect_bad(rs_gltf_check_data, "q.gltf", quad, 100, "q.gltf: cannot load: glTF: not valid JSON (at byte");
    gltf_bad(END, END " x", "not valid JSON (data after the object");
    gltf_bad("{\"asset\":{\"version\":\"2.0\"},", "[1],{", "not valid JSON");
    gltf_bad("\"version\":\"2.0\"", "\"version\":\"3.0\"", "asset.version=\"3.0\": want \"2.0\"");
    gltf_bad("\"asset\":{\"version\":\"2.0\"}", "\"asset\":{}", "asset.version: missing");
    gltf_bad("\"buffers\":[{", "\"buffers\":[7,{", "buffers[0]: want an object");
    gltf_bad("\"byteLength\":60", "\"byteLength\":61",
             "buffers[0].byteLength=61: the data URI holds 60 bytes");
    gltf_bad("\"byteLength\":60", "\"byteLength\":6.5",
             "buffers[0].byteLength=6.5: want an integer 1..4294967295");
    gltf_bad(";base64,AACAvw", ";base64,AAC*vw", "buffers[0].uri: the data URI is not valid base64");
    gltf_bad("octet-stream;base64,", "octet-stream,", "buffers[0].uri: a data URI without ';base64,'");
    gltf_bad("\"uri\":\"data:application", "\"uri\":\"nope.bin\",\"x\":\"data:application",
             "buffers[0].uri=\"nope.bin\": no such file beside the model");
    gltf_bad(
        "{\"buffer\":0,\"byteOffset\":0,\"byteLength\":48}",
        "{\"buffer\":0,\"byteOffset\":0,\"byteLength\":100}",
        "bufferViews[0].byteLength=100: from byteOffset 0 it runs past the end of buffers[0] (60 bytes)");
    gltf_bad("{\"buffer\":0,\"byteOffset\":0,", "{\"buffer\":1,\"byteOffset\":0,",
             "bufferViews[0].buffer=1: no buffers[1] (the file has 1)");
    gltf_bad("\"byteOffset\":48,", "\"byteOffset\":-4,", "bufferViews[1].byteOffset=-4: want an integer");
    gltf_bad("\"byteOffset\":0,\"byteLength\":48}", "\"byteOffset\":0,\"byteLength\":48,\"byteStride\":2}",
             "bufferViews[0].byteStride=2: want an integer 4..252");
    gltf_bad("\"byteOffset\":0,\"byteLength\":48}", "\"byteOffset\":0,\"byteLength\":48,\"byteStride\":8}",
             "accessors[0]: elements of 12 bytes, but bufferViews[0].byteStride is 8");
    gltf_bad("\"count\":4", "\"count\":5",
             "accessors[0].count=5: the last element ends at byte 60 of bufferViews[0], which has 48");
    gltf_bad("\"count\":4", "\"count\":0", "accessors[0].count=0: want an integer 1..4294967295");
    gltf_bad("\"componentType\":5126", "\"componentType\":5124",
             "accessors[0].componentType=5124: want 5120");
    gltf_bad("\"type\":\"VEC3\"", "\"type\":\"VEC5\"", "accessors[0].type=\"VEC5\": want SCALAR");
    gltf_bad("{\"bufferView\":1,", "{\"bufferView\":1,\"byteOffset\":2,",
             "accessors[1].count=6: the last element ends at byte 14 of bufferViews[1], which has 12");
    gltf_bad("\"POSITION\":0", "\"POSITION\":7",
             "meshes[0].primitives[0].attributes.POSITION=7: no accessors[7]");
    gltf_bad("\"POSITION\":0", "\"NORMAL\":0", "meshes[0].primitives[0].attributes: no POSITION");
    gltf_bad("\"POSITION\":0", "\"POSITION\":0,\"TEXCOORD_0\":1",
             "attributes.TEXCOORD_0=1: accessors[1] has 6 elements, POSITION has 4");
    gltf_bad("\"indices\":1", "\"indices\":0",
             "meshes[0].primitives[0].indices=0: accessors[0] is VEC3 of componentType 5126, want SCALAR");
    gltf_bad(
        "{\"bufferView\":1,\"componentType\":5123,\"count\":6",
        "{\"bufferView\":0,\"componentType\":5123,\"count\":6",
        "meshes[0].primitives[0].indices: index 49024 (element 1 of accessors[1]), want below POSITION's "
        "count 4");
    gltf_bad("\"material\":0", "\"material\":3", "meshes[0].primitives[0].material=3: no materials[3]");
    gltf_bad("\"material\":0", "\"material\":0,\"mode\":9",
             "meshes[0].primitives[0].mode=9: want an integer 0..6");
    gltf_bad("\"primitives\":[{\"attributes\":{\"POSITION\":0},\"indices\":1,\"material\":0}]",
             "\"primitives\":[]", "meshes[0]: want a non-empty array primitives");
    gltf_bad("\"baseColorFactor\"", "\"baseColorTexture\":{\"index\":5},\"baseColorFactor\"",
             "materials[0].pbrMetallicRoughness.baseColorTexture.index=5: no textures[5] (the file has 0)");
    gltf_bad("\"mesh\":0", "\"mesh\":2", "nodes[0].mesh=2: no meshes[2] (the file has 1)");
    gltf_bad("\"mesh\":0", "\"mesh\":0,\"children\":[0]", "nodes[0]: is its own ancestor");
    gltf_bad("\"nodes\":[{\"name\":\"quadNode\",\"mesh\":0}]",
             "\"nodes\":[{\"children\":[1]},{\"children\":[2]},{\"children\":[0]}]", "is its own ancestor");
    gltf_bad("\"nodes\":[{\"name\":\"quadNode\",\"mesh\":0}]",
             "\"nodes\":[{\"children\":[2]},{\"children\":[2]},{\"mesh\":0}]",
             "nodes[1].children: nodes[2] is a child of nodes[0] already");
    gltf_bad("\"nodes\":[{\"name\":\"quadNode\",\"mesh\":0}]", "\"nodes\":[{\"children\":[\"a\"]}]",
             "nodes[0].children[0]=\"a\": no nodes[\"a\"]");
    gltf_bad("\"scenes\":[{\"nodes\":[0]}]", "\"scenes\":[{\"nodes\":[1]}]",
             "scenes[0].nodes[0]=1: no nodes[1] (the file has 1)");
    gltf_bad("\"scene\":0", "\"scene\":1",
             "q.gltf: cannot load: glTF: scene=1: no scenes[1] (the file has 1)");
    gltf_bad(END, END_WITH("\"skins\":[{\"joints\":[0],\"inverseBindMatrices\":0}]"),
             "skins[0].inverseBindMatrices=0: want at least 1 MAT4 elements");
    gltf_bad(END,
             END_WITH("\"animations\":[{\"samplers\":[{\"input\":0,\"output\":1,\"interpolation\":"
                      "\"CUBICSPLINE\"}],\"channels\":[{\"sampler\":0,\"target\":{\"node\":0,\"path\":"
                      "\"scale\"}}]}]"),
             "animations[0].samplers[0].output=1: 6 elements for 4 keyframes");
    gltf_bad(END,
             END_WITH("\"animations\":[{\"samplers\":[{\"input\":0,\"output\":0}],"
                      "\"channels\":[{\"sampler\":1,\"target\":{\"path\":\"scale\"}}]}]"),
             "animations[0].channels[0].sampler=1: no samplers[1]");
    gltf_bad(
        "\"componentType\":5123,\"count\":6,\"type\":\"SCALAR\"}",
        "\"componentType\":5123,\"count\":6,\"type\":\"SCALAR\",\"sparse\":{\"count\":2,"
        "\"indices\":{\"bufferView\":1,\"componentType\":5123},\"values\":{\"bufferView\":1,\"byteOffset\":"
        "10}}}",
        "accessors[1].sparse.values.count=2: the last element ends at byte 14 of bufferViews[1], which has "
        "12");
}

static void test_gltf_external(void **state)
{
    (void)state;
    /* the .bin shorter than its byteLength */
    size_t n;
    unsigned char *d = file_bytes(MODELS "/quad_ext.gltf", &n);
    char *p = rs_path_join(g_tmp, "e.gltf");
    FILE *f = fopen(p, "wb");
    fwrite(d, 1, n, f);
    fclose(f);
    char *bin = rs_path_join(g_tmp, "quad_ext.bin");
    f = fopen(bin, "wb");
    fwrite("0123456789", 1, 10, f);
    fclose(f);
    expect_bad(rs_gltf_check_data, p, d, n, "buffers[0].byteLength=92: \"quad_ext.bin\" holds 10 bytes");
    free(bin);
    free(p);
    free(d);
}

static void test_glb(void **state)
{
    (void)state;
    size_t n;
    unsigned char *d = file_bytes(MODELS "/quad.glb", &n);
    unsigned char *e = rs_malloc(n);
    expect_bad(rs_gltf_check_data, "q.glb", d, 10,
               "q.glb: cannot load: glTF: .glb: truncated header (10 bytes)");
    expect_bad(rs_gltf_check_data, "q.glb", d, n - 1, ".glb: truncated: the header says");
    /* a length in the header below the 20 bytes of header and chunk head
     * (found by fuzz_model: the chunk arithmetic then underflowed) */
    memcpy(e, d, n);
    e[8] = 12;
    e[9] = e[10] = e[11] = 0;
    expect_bad(rs_gltf_check_data, "q.glb", e, n, ".glb: the header says 12 bytes, less than the header");
    memcpy(e, d, n);
    e[4] = 1;
    expect_bad(rs_gltf_check_data, "q.glb", e, n, ".glb: version 1, want 2");
    memcpy(e, d, n);
    e[16] = 'X';
    expect_bad(rs_gltf_check_data, "q.glb", e, n, ".glb: the first chunk is not JSON");
    /* the BIN chunk's length past the end */
    memcpy(e, d, n);
    uint32_t jlen;
    memcpy(&jlen, d + 12, 4);
    e[20 + jlen + 2] = 0x7f;
    expect_bad(rs_gltf_check_data, "q.glb", e, n, ".glb: truncated: the BIN chunk of");
    /* a BIN chunk shorter than the buffer: the last bytes left out */
    memcpy(e, d, n);
    uint32_t blen;
    memcpy(&blen, d + 20 + jlen, 4);
    blen -= 100;
    memcpy(e + 20 + jlen, &blen, 4);
    expect_bad(rs_gltf_check_data, "q.glb", e, n, "buffers[0].byteLength=");
    free(e);
    free(d);
}

static int setup(void **state)
{
    (void)state;
    snprintf(g_tmp, sizeof g_tmp, "/tmp/rsmc-test-model-check-XXXXXX");
    return mkdtemp(g_tmp) ? 0 : -1;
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
        cmocka_unit_test(test_ply_good),       cmocka_unit_test(test_ply_header),
        cmocka_unit_test(test_ply_ascii_body), cmocka_unit_test(test_ply_binary_body),
        cmocka_unit_test(test_gltf_good),      cmocka_unit_test(test_gltf_bad),
        cmocka_unit_test(test_gltf_external),  cmocka_unit_test(test_glb),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
