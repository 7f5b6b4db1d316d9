/* test_mathx.c — matrices: column-major, right-handed, clip depth [0,1]. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>
#include <math.h>

#include "mathx.h"

#define EPS 1e-5f

static void xform(const float m[16], float x, float y, float z, float out[4])
{
    float v[4] = {x, y, z, 1.0f};
    rs_mat4_mul_vec4(m, v, out);
}

static void test_vec3(void **state)
{
    (void)state;
    float v[3] = {3, 0, 4};
    rs_vec3_normalize(v);
    assert_float_equal(v[0], 0.6f, EPS);
    assert_float_equal(v[2], 0.8f, EPS);
    float z[3] = {0, 0, 0};
    rs_vec3_normalize(z); /* stays zero, no NaN */
    assert_true(z[0] == 0.0f && z[1] == 0.0f && z[2] == 0.0f);
    float a[3] = {1, 0, 0}, b[3] = {0, 1, 0}, c[3];
    rs_vec3_cross(a, b, c);
    assert_float_equal(c[2], 1.0f, EPS); /* right-handed: x cross y = z */
    assert_float_equal(c[0], 0.0f, EPS);
    assert_float_equal(rs_vec3_dot(a, c), 0.0f, EPS);
    float d[3] = {1, 2, 3};
    assert_float_equal(rs_vec3_dot(d, d), 14.0f, EPS);
    rs_vec3_cross(a, b, a); /* aliasing allowed */
    assert_float_equal(a[2], 1.0f, EPS);
}

static void test_mul(void **state)
{
    (void)state;
    float id[16], t[16], s[16], ts[16], o[4];
    rs_mat4_identity(id);
    rs_mat4_identity(t);
    t[12] = 1;
    t[13] = 2;
    t[14] = 3; /* translation lives in column 3 */
    rs_mat4_identity(s);
    s[0] = 2;
    s[5] = 2;
    s[10] = 2;
    rs_mat4_mul(t, s, ts); /* scale first, then translate */
    xform(ts, 1, 1, 1, o);
    assert_float_equal(o[0], 3.0f, EPS);
    assert_float_equal(o[1], 4.0f, EPS);
    assert_float_equal(o[2], 5.0f, EPS);
    assert_float_equal(o[3], 1.0f, EPS);
    float st[16];
    rs_mat4_mul(s, t, st); /* translate first, then scale */
    xform(st, 1, 1, 1, o);
    assert_float_equal(o[0], 4.0f, EPS);
    assert_float_equal(o[2], 8.0f, EPS);
    float r[16];
    rs_mat4_mul(id, ts, r);
    for (int i = 0; i < 16; i++)
        assert_float_equal(r[i], ts[i], EPS);
}

static void test_look_at(void **state)
{
    (void)state;
    float eye[3] = {1, 2, 5}, target[3] = {1, 2, 0}, up[3] = {0, 1, 0}, v[16], o[4];
    rs_mat4_look_at(eye, target, up, v);
    xform(v, 1, 2, 5, o); /* eye -> origin */
    assert_float_equal(o[0], 0.0f, EPS);
    assert_float_equal(o[1], 0.0f, EPS);
    assert_float_equal(o[2], 0.0f, EPS);
    xform(v, 1, 2, 0, o); /* target straight ahead, down -z */
    assert_float_equal(o[0], 0.0f, EPS);
    assert_float_equal(o[1], 0.0f, EPS);
    assert_float_equal(o[2], -5.0f, EPS);
    xform(v, 2, 3, 5, o); /* +x right, +y up */
    assert_float_equal(o[0], 1.0f, EPS);
    assert_float_equal(o[1], 1.0f, EPS);
    /* looking along +x from the origin: right = f x up = +z */
    float e2[3] = {0, 0, 0}, t2[3] = {10, 0, 0};
    rs_mat4_look_at(e2, t2, up, v);
    xform(v, 0, 0, 1, o);
    assert_float_equal(o[0], 1.0f, EPS);
    assert_float_equal(o[2], 0.0f, EPS);
}

static void test_perspective(void **state)
{
    (void)state;
    float p[16], o[4];
    float n = 0.5f, f = 40.0f;
    rs_mat4_perspective(90.0f, 2.0f, n, f, p);
    xform(p, 0, 0, -n, o);
    assert_float_equal(o[2] / o[3], 0.0f, EPS); /* near -> 0 */
    xform(p, 0, 0, -f, o);
    assert_float_equal(o[2] / o[3], 1.0f, EPS); /* far -> 1 */
    xform(p, 0, 0, -3.0f, o);
    assert_float_equal(o[0] / o[3], 0.0f, EPS); /* centre -> ndc 0 */
    assert_float_equal(o[1] / o[3], 0.0f, EPS);
    assert_true(o[2] / o[3] > 0.0f && o[2] / o[3] < 1.0f);
    assert_true(o[3] > 0.0f);
    /* fov 90: a point at 45 degrees up is at the top edge, no y flip */
    xform(p, 0, 3.0f, -3.0f, o);
    assert_float_equal(o[1] / o[3], 1.0f, EPS);
    /* aspect 2: x = 2 * tan(45) * d is the right edge */
    xform(p, 6.0f, 0, -3.0f, o);
    assert_float_equal(o[0] / o[3], 1.0f, EPS);
    /* depth increases monotonically with distance */
    float prev = -1.0f;
    for (float d = n; d <= f; d *= 1.7f) {
        xform(p, 0, 0, -d, o);
        assert_true(o[2] / o[3] > prev);
        prev = o[2] / o[3];
    }
    rs_mat4_perspective(40.0f, 1.0f, n, f, p);
    float t = tanf(20.0f * 3.14159265f / 180.0f);
    xform(p, 0, -t * 10.0f, -10.0f, o);
    assert_float_equal(o[1] / o[3], -1.0f, 1e-4f);
}

static void test_ortho(void **state)
{
    (void)state;
    float m[16], o[4];
    rs_mat4_ortho(4.0f, 2.0f, 1.0f, 11.0f, m);
    xform(m, 0, 0, -1.0f, o);
    assert_float_equal(o[2], 0.0f, EPS);
    xform(m, 0, 0, -11.0f, o);
    assert_float_equal(o[2], 1.0f, EPS);
    xform(m, 0, 0, -6.0f, o); /* linear */
    assert_float_equal(o[2], 0.5f, EPS);
    assert_float_equal(o[3], 1.0f, EPS);
    xform(m, 2.0f, 1.0f, -3.0f, o);
    assert_float_equal(o[0], 1.0f, EPS);
    assert_float_equal(o[1], 1.0f, EPS);
    xform(m, -2.0f, -1.0f, -3.0f, o);
    assert_float_equal(o[0], -1.0f, EPS);
    assert_float_equal(o[1], -1.0f, EPS);
}

/* rs_mat4_invert_d: a light matrix (ortho * look_at) times its inverse is
 * the identity; a singular matrix gives -1 and the identity. */
static void test_invert(void **state)
{
    (void)state;
    float view[16], proj[16], m[16];
    const float eye[3] = {0.3f, 4.0f, -0.2f}, target[3] = {0.1f, 0.0f, 0.2f}, up[3] = {0, 0, -1};
    rs_mat4_look_at(eye, target, up, view);
    rs_mat4_ortho(3.0f, 3.0f, 0.0f, 8.0f, proj);
    rs_mat4_mul(proj, view, m);
    double inv[16];
    assert_int_equal(rs_mat4_invert_d(m, inv), 0);
    for (int c = 0; c < 4; c++)
        for (int r = 0; r < 4; r++) {
            double acc = 0;
            for (int k = 0; k < 4; k++)
                acc += (double)m[k * 4 + r] * inv[c * 4 + k];
            assert_float_equal(acc, r == c ? 1.0 : 0.0, 1e-12);
        }
    float z[16] = {0};
    z[0] = z[5] = z[10] = 1.0f; /* the w row and column zero: singular */
    assert_int_equal(rs_mat4_invert_d(z, inv), -1);
    for (int i = 0; i < 16; i++)
        assert_float_equal(inv[i], (i % 5 == 0 ? 1.0 : 0.0), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_vec3),        cmocka_unit_test(test_mul),   cmocka_unit_test(test_look_at),
        cmocka_unit_test(test_perspective), cmocka_unit_test(test_ortho), cmocka_unit_test(test_invert),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
