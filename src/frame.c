/* frame.c — the Frame uniforms of a run, computed once on the CPU (SPEC §1,
 * §2). The runtime uploads them; the CPU reference uses the very same
 * function, so both see identical matrices and constants. */
#include "frame.h"

#include <math.h>
#include <string.h>

#include "mathx.h"
#include "scene.h"
#include "variant.h"

void rs_frame_fill(const rs_scene *s, const rs_variant *v, int w, int h, rs_frame_ubo *f)
{
    memset(f, 0, sizeof *f);
    rs_mat4_look_at(s->eye, s->target, s->up, f->view);
    rs_mat4_perspective(s->fov, (float)w / (float)h, s->znear, s->zfar, f->proj);
    rs_mat4_mul(f->proj, f->view, f->view_proj);
    rs_scene_light_matrix(s, f->light_view_proj);
    memcpy(f->eye, s->eye, sizeof s->eye);
    f->eye[3] = 1.0f;
    memcpy(f->light_dir, s->light_dir, sizeof s->light_dir);
    memcpy(f->light_color, s->light_color, sizeof s->light_color);
    memcpy(f->background, s->background, sizeof s->background);
    f->background[3] = 1.0f;
    float W = s->light_width > 0 ? s->light_width : 2.0f * s->radius;
    float D = s->light_depth > 0 ? s->light_depth : 2.0f * s->radius;
    const double deg = 3.14159265358979323846 / 180.0;
    f->rsm_params[0] = v->rsm_radius * W;
    f->rsm_params[1] = (float)((double)(D / W) * tan(0.5 * (double)v->pcss_light_angle * deg));
    f->rsm_params[2] = 1.0f / (float)v->rsm_size;
    f->rsm_params[3] = s->ambient;
    f->screen[0] = w;
    f->screen[1] = h;
    f->screen[2] = v->rsm_size;
    f->screen[3] = 0;
    /* texel (tx, ty) of the rsm.size square RSM has its centre at NDC
     * (tx + 0.5) * 2 / size - 1 (row 0 = NDC y = -1, both backends): world =
     * inverse(light_view_proj) * T * (tx, ty, z, 1), T that affine map */
    double inv[16], sz = (double)v->rsm_size;
    rs_mat4_invert_d(f->light_view_proj, inv);
    const double scale = 2.0 / sz, shift = 1.0 / sz - 1.0;
    const double T[16] = {scale, 0, 0, 0, 0, scale, 0, 0, 0, 0, 1, 0, shift, shift, 0, 1}; /* column-major */
    for (int c = 0; c < 4; c++)
        for (int r = 0; r < 4; r++) {
            double acc = 0.0;
            for (int k = 0; k < 4; k++)
                acc += inv[k * 4 + r] * T[c * 4 + k];
            f->rsm_texel_to_world[c * 4 + r] = (float)acc;
        }
}
