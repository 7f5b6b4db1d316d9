/* mathx.c — vector and matrix helpers (see mathx.h). Column-major storage,
 * m[col*4 + row]; right-handed; clip depth [0,1] as SPEC §1 asks. */
#include "mathx.h"

#include <math.h>
#include <string.h>

void rs_vec3_normalize(float v[3])
{
    float l = sqrtf(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    if (l > 0.0f) {
        v[0] /= l;
        v[1] /= l;
        v[2] /= l;
    }
}

float rs_vec3_dot(const float a[3], const float b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

void rs_vec3_cross(const float a[3], const float b[3], float out[3])
{
    float r[3] = {
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    };
    memcpy(out, r, sizeof r); /* safe even if out aliases a or b */
}

void rs_mat4_identity(float m[16])
{
    memset(m, 0, 16 * sizeof(float));
    m[0] = m[5] = m[10] = m[15] = 1.0f;
}

void rs_mat4_mul(const float a[16], const float b[16], float out[16])
{
    for (int c = 0; c < 4; c++) {
        for (int r = 0; r < 4; r++) {
            float s = 0.0f;
            for (int k = 0; k < 4; k++)
                s += a[k * 4 + r] * b[c * 4 + k];
            out[c * 4 + r] = s;
        }
    }
}

void rs_mat4_mul_vec4(const float m[16], const float v[4], float out[4])
{
    float r[4];
    for (int i = 0; i < 4; i++)
        r[i] = m[i] * v[0] + m[4 + i] * v[1] + m[8 + i] * v[2] + m[12 + i] * v[3];
    memcpy(out, r, sizeof r);
}

void rs_mat4_look_at(const float eye[3], const float target[3], const float up[3], float out[16])
{
    float f[3] = {target[0] - eye[0], target[1] - eye[1], target[2] - eye[2]};
    rs_vec3_normalize(f);
    float s[3];
    rs_vec3_cross(f, up, s);
    rs_vec3_normalize(s);
    float u[3];
    rs_vec3_cross(s, f, u);
    rs_mat4_identity(out);
    out[0] = s[0];
    out[4] = s[1];
    out[8] = s[2];
    out[1] = u[0];
    out[5] = u[1];
    out[9] = u[2];
    out[2] = -f[0];
    out[6] = -f[1];
    out[10] = -f[2];
    out[12] = -rs_vec3_dot(s, eye);
    out[13] = -rs_vec3_dot(u, eye);
    out[14] = rs_vec3_dot(f, eye);
}

void rs_mat4_perspective(float fov_deg, float aspect, float znear, float zfar, float out[16])
{
    /* z_clip = (zfar * -z - zfar * znear) / (zfar - znear), w_clip = -z:
     * z = -znear -> 0, z = -zfar -> 1. No y flip. */
    double t = tan((double)fov_deg * 3.14159265358979323846 / 360.0);
    float f = (float)(1.0 / t);
    memset(out, 0, 16 * sizeof(float));
    out[0] = f / aspect;
    out[5] = f;
    out[10] = zfar / (znear - zfar);
    out[11] = -1.0f;
    out[14] = (float)((double)znear * zfar / ((double)znear - zfar));
}

void rs_mat4_ortho(float w, float h, float znear, float zfar, float out[16])
{
    /* distance along -z in [znear, zfar] -> depth [0,1], linear. */
    rs_mat4_identity(out);
    out[0] = 2.0f / w;
    out[5] = 2.0f / h;
    out[10] = -1.0f / (zfar - znear);
    out[14] = -znear / (zfar - znear);
}

int rs_mat4_invert_d(const float m[16], double out[16])
{
    double a[4][8]; /* [row][col]: m | identity */
    for (int r = 0; r < 4; r++)
        for (int c = 0; c < 4; c++) {
            a[r][c] = m[c * 4 + r];
            a[r][c + 4] = r == c ? 1.0 : 0.0;
        }
    int ok = 1;
    for (int c = 0; c < 4 && ok; c++) {
        int piv = c;
        for (int r = c + 1; r < 4; r++)
            if (fabs(a[r][c]) > fabs(a[piv][c]))
                piv = r;
        if (a[piv][c] == 0.0) {
            ok = 0;
            break;
        }
        for (int k = 0; k < 8; k++) {
            double t = a[c][k];
            a[c][k] = a[piv][k];
            a[piv][k] = t;
        }
        double d = a[c][c];
        for (int k = 0; k < 8; k++)
            a[c][k] /= d;
        for (int r = 0; r < 4; r++) {
            if (r == c || a[r][c] == 0.0)
                continue;
            double f = a[r][c];
            for (int k = 0; k < 8; k++)
                a[r][k] -= f * a[c][k];
        }
    }
    for (int r = 0; r < 4; r++)
        for (int c = 0; c < 4; c++)
            out[c * 4 + r] = ok ? a[r][c + 4] : (r == c ? 1.0 : 0.0);
    return ok ? 0 : -1;
}
