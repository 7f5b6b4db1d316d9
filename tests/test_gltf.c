/* test_gltf.c — glTF 2.0 materials through rs_scene_load: base colour
 * factor and texture to albedo, emissive factor to emissive, in the three
 * ways a glTF file holds its data (base64 data URIs, a separate .bin and
 * image file, one .glb). The files are written here, so what they hold is in
 * plain sight: one quad (2 triangles, y = 0, x and z in -1..1) with one
 * material. One render (--backend gl, 16x16) checks that the base colour
 * reaches the G-buffer's albedo. Runs from the repo root. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "image.h"
#include "scene.h"
#include "cli.h"
#include "util.h"

static char g_tmp[256];

/* ---- writing glTF files ------------------------------------------------- */

typedef enum { FORM_EMBEDDED, FORM_SEPARATE, FORM_GLB } gltf_form;

/* The quad: positions, uvs (glTF's: v = 0 at the top of the image), indices. */
static const float quad_pos[12] = {-1, 0, -1, 1, 0, -1, 1, 0, 1, -1, 0, 1};
static const float quad_uv[8] = {0, 0, 1, 0, 1, 1, 0, 1};
static const uint16_t quad_idx[6] = {0, 3, 2, 0, 2, 1};
enum { GEOM_BYTES = sizeof quad_pos + sizeof quad_uv + sizeof quad_idx }; /* 92, a multiple of 4 */

static char *base64(const uint8_t *d, size_t n)
{
    static const char tab[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    char *out = rs_malloc(4 * ((n + 2) / 3) + 1), *o = out;
    for (size_t i = 0; i < n; i += 3) {
        uint32_t v =
            (uint32_t)d[i] << 16 | (i + 1 < n ? (uint32_t)d[i + 1] << 8 : 0) | (i + 2 < n ? d[i + 2] : 0);
        *o++ = tab[v >> 18 & 63];
        *o++ = tab[v >> 12 & 63];
        *o++ = i + 1 < n ? tab[v >> 6 & 63] : '=';
        *o++ = i + 2 < n ? tab[v & 63] : '=';
    }
    *o = '\0';
    return out;
}

static void write_bytes(const char *path, const void *d, size_t n)
{
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    assert_int_equal(fwrite(d, 1, n, f), n);
    assert_int_equal(fclose(f), 0);
}

/* A W x H RGBA8 PNG (first row the top) as bytes in memory. */
static uint8_t *png_bytes(int w, int h, const uint8_t *rgba, size_t *len)
{
    char *p = rs_path_join(g_tmp, "png.tmp");
    assert_int_equal(rs_png_write(p, w, h, 4, rgba), RS_OK);
    uint8_t *d = (uint8_t *)rs_read_file(p, len);
    assert_non_null(d);
    free(p);
    return d;
}

/* DIR/NAME.gltf (or .glb): the quad with MATERIAL (JSON of materials[0];
 * NULL: the primitive has none); PNG (LEN bytes, or NULL) is image 0 and
 * texture 0, which MATERIAL may name. Returns the path (caller frees). */
static char *write_quad(gltf_form form, const char *name, const char *material, const uint8_t *png,
                        size_t png_len)
{
    size_t img_off = GEOM_BYTES, bin_len = GEOM_BYTES + (form == FORM_GLB ? (png_len + 3) / 4 * 4 : 0);
    uint8_t *bin = rs_calloc(bin_len, 1);
    memcpy(bin, quad_pos, sizeof quad_pos);
    memcpy(bin + sizeof quad_pos, quad_uv, sizeof quad_uv);
    memcpy(bin + sizeof quad_pos + sizeof quad_uv, quad_idx, sizeof quad_idx);
    if (png && form == FORM_GLB)
        memcpy(bin + img_off, png, png_len);

    char *buffer_uri = NULL, *image = NULL;
    if (form == FORM_EMBEDDED) {
        char *b = base64(bin, GEOM_BYTES);
        buffer_uri = rs_sprintf(",\"uri\":\"data:application/octet-stream;base64,%s\"", b);
        free(b);
    } else if (form == FORM_SEPARATE) {
        char *bp = rs_sprintf("%s/%s.bin", g_tmp, name);
        write_bytes(bp, bin, GEOM_BYTES);
        free(bp);
        buffer_uri = rs_sprintf(",\"uri\":\"%s.bin\"", name);
    } else {
        buffer_uri = rs_strdup("");
    }
    if (png && form == FORM_EMBEDDED) {
        char *b = base64(png, png_len);
        image = rs_sprintf("{\"uri\":\"data:image/png;base64,%s\"}", b);
        free(b);
    } else if (png && form == FORM_SEPARATE) {
        char *ip = rs_sprintf("%s/%s.png", g_tmp, name);
        write_bytes(ip, png, png_len);
        free(ip);
        image = rs_sprintf("{\"uri\":\"%s.png\"}", name);
    } else if (png) {
        image = rs_strdup("{\"bufferView\":3,\"mimeType\":\"image/png\"}");
    }

    rs_buf j = {0};
    rs_buf_printf(&j,
                  "{\"asset\":{\"version\":\"2.0\"},\"scene\":0,\"scenes\":[{\"nodes\":[0]}],"
                  "\"nodes\":[{\"mesh\":0}],\"meshes\":[{\"primitives\":[{\"attributes\":"
                  "{\"POSITION\":0,\"TEXCOORD_0\":1},\"indices\":2%s}]}],",
                  material ? ",\"material\":0" : "");
    if (material)
        rs_buf_printf(&j, "\"materials\":[%s],", material);
    if (image)
        rs_buf_printf(&j, "\"images\":[%s],\"textures\":[{\"source\":0}],", image);
    rs_buf_printf(&j,
                  "\"buffers\":[{\"byteLength\":%zu%s}],\"bufferViews\":["
                  "{\"buffer\":0,\"byteOffset\":0,\"byteLength\":48},"
                  "{\"buffer\":0,\"byteOffset\":48,\"byteLength\":32},"
                  "{\"buffer\":0,\"byteOffset\":80,\"byteLength\":12}",
                  form == FORM_GLB ? bin_len : (size_t)GEOM_BYTES, buffer_uri);
    if (png && form == FORM_GLB)
        rs_buf_printf(&j, ",{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu}", img_off, png_len);
    rs_buf_puts(&j, "],\"accessors\":["
                    "{\"bufferView\":0,\"componentType\":5126,\"count\":4,\"type\":\"VEC3\","
                    "\"min\":[-1,0,-1],\"max\":[1,0,1]},"
                    "{\"bufferView\":1,\"componentType\":5126,\"count\":4,\"type\":\"VEC2\"},"
                    "{\"bufferView\":2,\"componentType\":5123,\"count\":6,\"type\":\"SCALAR\"}]}");

    char *path = rs_sprintf("%s/%s.%s", g_tmp, name, form == FORM_GLB ? "glb" : "gltf");
    if (form != FORM_GLB) {
        write_bytes(path, j.data, j.len);
    } else { /* header, JSON chunk (space-padded), BIN chunk (zero-padded) */
        while (j.len % 4)
            rs_buf_puts(&j, " ");
        uint32_t head[5] = {0x46546C67u, 2, (uint32_t)(12 + 8 + j.len + 8 + bin_len), (uint32_t)j.len,
                            0x4E4F534Au};
        uint32_t bin_head[2] = {(uint32_t)bin_len, 0x004E4942u};
        rs_buf g = {0};
        rs_buf_append(&g, (const char *)head, sizeof head);
        rs_buf_append(&g, j.data, j.len);
        rs_buf_append(&g, (const char *)bin_head, sizeof bin_head);
        rs_buf_append(&g, (const char *)bin, bin_len);
        write_bytes(path, g.data, g.len);
        rs_buf_free(&g);
    }
    rs_buf_free(&j);
    free(image);
    free(buffer_uri);
    free(bin);
    return path;
}

/* ---- loading ---------------------------------------------------------------- */

#define RED_MATERIAL                                                                                         \
    "{\"pbrMetallicRoughness\":{\"baseColorFactor\":[0.8,0.2,0.2,1.0],\"metallicFactor\":1.0,"               \
    "\"roughnessFactor\":0.3},\"emissiveFactor\":[0.5,0.25,0.0]}"

static void assert_rgb(const float *v, float r, float g, float b)
{
    assert_float_equal(v[0], r, 1e-6f);
    assert_float_equal(v[1], g, 1e-6f);
    assert_float_equal(v[2], b, 1e-6f);
}

/* An unnamed material's base colour and emissive factor, however the file
 * holds its buffer; metallic-roughness is ignored (docs/DESIGN.md): no
 * specular term. */
static void test_factors(void **state)
{
    (void)state;
    const gltf_form forms[] = {FORM_EMBEDDED, FORM_SEPARATE, FORM_GLB};
    for (size_t i = 0; i < RS_COUNT(forms); i++) {
        char name[32];
        snprintf(name, sizeof name, "red%zu", i);
        char *p = write_quad(forms[i], name, RED_MATERIAL, NULL, 0);
        rs_scene s;
        assert_int_equal(rs_scene_load(p, &s), RS_OK);
        assert_int_equal(s.n_indices / 3, 2);
        assert_int_equal(s.n_mats, 1);
        assert_rgb(s.mats[0].kd, 0.8f, 0.2f, 0.2f);
        assert_rgb(s.mats[0].ke, 0.5f, 0.25f, 0.0f);
        assert_rgb(s.mats[0].ks, 0.0f, 0.0f, 0.0f);
        assert_float_equal(s.mats[0].ns, 0.0f, 0.0f);
        assert_int_equal(s.mats[0].texture, -1);
        rs_scene_free(&s);
        free(p);
    }
}

/* No material at all: glTF's default material, white. */
static void test_no_material(void **state)
{
    (void)state;
    char *p = write_quad(FORM_EMBEDDED, "nomat", NULL, NULL, 0);
    rs_scene s;
    assert_int_equal(rs_scene_load(p, &s), RS_OK);
    assert_int_equal(s.n_mats, 1);
    assert_rgb(s.mats[0].kd, 1.0f, 1.0f, 1.0f);
    assert_int_equal(s.mats[0].texture, -1);
    rs_scene_free(&s);
    free(p);
}

/* 2x2, first row the top: red green / blue white. */
static const uint8_t tex_rgba[16] = {255, 0, 0, 255, 0, 255, 0, 255, 0, 0, 255, 255, 255, 255, 255, 255};

static void assert_texel(const uint8_t *px, uint8_t r, uint8_t g, uint8_t b)
{
    assert_int_equal(px[0], r);
    assert_int_equal(px[1], g);
    assert_int_equal(px[2], b);
}

/* The base colour texture, in a data URI, a separate PNG and the .glb's
 * buffer: the material keeps its factor (the shader multiplies, as glTF
 * says), the texture is stored bottom row first, and glTF's uv (0, 0) (the
 * top left of the image) becomes (0, 1). */
static void test_texture(void **state)
{
    (void)state;
    size_t png_len = 0;
    uint8_t *png = png_bytes(2, 2, tex_rgba, &png_len);
    const char *mat = "{\"name\":\"tex\",\"pbrMetallicRoughness\":{\"baseColorFactor\":[1.0,0.5,0.25,1.0],"
                      "\"baseColorTexture\":{\"index\":0}}}";
    const gltf_form forms[] = {FORM_EMBEDDED, FORM_SEPARATE, FORM_GLB};
    for (size_t i = 0; i < RS_COUNT(forms); i++) {
        char name[32];
        snprintf(name, sizeof name, "tex%zu", i);
        char *p = write_quad(forms[i], name, mat, png, png_len);
        rs_scene s;
        assert_int_equal(rs_scene_load(p, &s), RS_OK);
        assert_int_equal(s.n_mats, 1);
        assert_string_equal(s.mats[0].name, "tex");
        assert_rgb(s.mats[0].kd, 1.0f, 0.5f, 0.25f);
        assert_int_equal(s.n_texs, 1);
        assert_int_equal(s.mats[0].texture, 0);
        const rs_texture *t = &s.texs[0];
        assert_int_equal(t->w[0], 2);
        assert_int_equal(t->h[0], 2);
        assert_texel(t->pixels[0] + 0, 0, 0, 255); /* v = 0: the bottom row */
        assert_texel(t->pixels[0] + 4, 255, 255, 255);
        assert_texel(t->pixels[0] + 8, 255, 0, 0); /* the top row */
        assert_texel(t->pixels[0] + 12, 0, 255, 0);
        int seen = 0;
        for (uint32_t v = 0; v < s.n_verts; v++)
            if (s.verts[v].pos[0] == -1.0f && s.verts[v].pos[2] == -1.0f) {
                assert_float_equal(s.verts[v].uv[0], 0.0f, 1e-6f);
                assert_float_equal(s.verts[v].uv[1], 1.0f, 1e-6f);
                seen++;
            }
        assert_true(seen > 0);
        rs_scene_free(&s);
        free(p);
    }
    free(png);
}

/* ---- one render ----------------------------------------------------------- */

/* Renders MODEL with --backend gl at 16x16 and returns the largest |albedo -
 * WANT| over the G-buffer pixels the quad covers (their count in *N). */
static double render_albedo_error(const char *sh, const char *model, const float want[3], int *n)
{
    char *out = rs_sprintf("%s/run-%s", g_tmp, rs_basename(model));
    char *argv[] = {"run", "--shaders", (char *)sh, "--backend", "gl", (char *)model, "-W", "16",
                    "-H",  "16",        "--frames", "1",         "-o", out,           NULL};
    rs_error_reset();
    assert_int_equal(run_main((int)RS_COUNT(argv) - 1, argv), 0);
    char *exr = rs_path_join(out, "gbuffer.exr");
    rs_layer *l = NULL;
    int nl = 0;
    assert_int_equal(rs_exr_read(exr, &l, &nl), RS_OK);
    const rs_layer *alb = NULL, *dep = NULL;
    for (int i = 0; i < nl; i++) {
        if (!strcmp(l[i].name, "albedo"))
            alb = &l[i];
        if (!strcmp(l[i].name, "depth"))
            dep = &l[i];
    }
    assert_non_null(alb);
    assert_non_null(dep);
    double worst = 0;
    *n = 0;
    for (int i = 0; i < dep->w * dep->h; i++) {
        if (!(dep->data[i] < 1.0f))
            continue; /* background */
        for (int k = 0; k < 3; k++)
            worst = fmax(worst, fabs((double)alb->data[(size_t)i * alb->channels + k] - want[k]));
        (*n)++;
    }
    rs_layers_free(l, nl);
    free(exr);
    free(out);
    return worst;
}

/* The base colour factor, and factor x texture, reach the G-buffer's albedo
 * (rgba16f: half precision; the texture is sRGB, decoded by the sampler). */
static void test_render_albedo(void **state)
{
    (void)state;
    char *sh = rs_path_join(g_tmp, "sh");
    char *gen_argv[] = {"gen", "--preset", "seed", "--set", "rsm.size=64", "-o", sh, NULL};
    rs_error_reset();
    assert_int_equal(gen_main((int)RS_COUNT(gen_argv) - 1, gen_argv), 0);

    char *red = write_quad(FORM_GLB, "render-red", RED_MATERIAL, NULL, 0);
    int n = 0;
    double err = render_albedo_error(sh, red, (const float[3]){0.8f, 0.2f, 0.2f}, &n);
    print_message("# red quad: %d pixels, largest albedo error %.4f\n", n, err);
    assert_true(n > 16);
    assert_true(err < 2e-3);

    uint8_t orange[16];
    for (int i = 0; i < 4; i++)
        memcpy(orange + 4 * i, (const uint8_t[4]){255, 128, 0, 255}, 4);
    size_t png_len = 0;
    uint8_t *png = png_bytes(2, 2, orange, &png_len);
    char *tex = write_quad(FORM_GLB, "render-tex",
                           "{\"pbrMetallicRoughness\":{\"baseColorFactor\":[1.0,0.5,0.25,1.0],"
                           "\"baseColorTexture\":{\"index\":0}}}",
                           png, png_len);
    /* sRGB 128 is 0.2158605 linear */
    err = render_albedo_error(sh, tex, (const float[3]){1.0f, 0.5f * 0.2158605f, 0.0f}, &n);
    print_message("# textured quad: %d pixels, largest albedo error %.4f\n", n, err);
    assert_true(n > 16);
    assert_true(err < 2e-3);
    free(png);
    free(tex);
    free(red);
    free(sh);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_factors),
        cmocka_unit_test(test_no_material),
        cmocka_unit_test(test_texture),
        cmocka_unit_test(test_render_albedo),
    };
    snprintf(g_tmp, sizeof g_tmp, "/tmp/rsmc-test-gltf-XXXXXX");
    if (!mkdtemp(g_tmp))
        return 1;
    int rc = cmocka_run_group_tests(tests, NULL, NULL);
    rs_remove_tree(g_tmp);
    return rc;
}
