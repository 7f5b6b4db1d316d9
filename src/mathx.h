/* mathx.h — small vector/matrix helpers. Matrices are column-major float[16]
 * (m[col*4 + row]); right-handed; clip depth [0,1]; no y flip (SPEC §1). */
#ifndef RSMC_MATHX_H
#define RSMC_MATHX_H

void rs_vec3_normalize(float v[3]);
float rs_vec3_dot(const float a[3], const float b[3]);
void rs_vec3_cross(const float a[3], const float b[3], float out[3]);
void rs_mat4_identity(float m[16]);
/* out = a * b (out may alias neither). */
void rs_mat4_mul(const float a[16], const float b[16], float out[16]);
/* out = m * (x y z w). */
void rs_mat4_mul_vec4(const float m[16], const float v[4], float out[4]);
void rs_mat4_look_at(const float eye[3], const float target[3], const float up[3], float out[16]);
/* Perspective, vertical fov in degrees, view looks down -z, depth [0,1]
 * (near -> 0, far -> 1). */
void rs_mat4_perspective(float fov_deg, float aspect, float znear, float zfar, float out[16]);
/* Orthographic, x in [-w/2, w/2], y in [-h/2, h/2], distance in [znear, zfar]
 * mapped linearly to depth [0,1]. */
void rs_mat4_ortho(float w, float h, float znear, float zfar, float out[16]);
/* out = inverse(m) in double (Gauss-Jordan, partial pivoting); -1 when m is
 * singular (out is then the identity), else 0. */
int rs_mat4_invert_d(const float m[16], double out[16]);

#endif
