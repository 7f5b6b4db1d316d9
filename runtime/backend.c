/* backend.c — backends by name (see backend.h). */
#include <string.h>

#include "backend.h"

const rt_backend *rt_backend_find(const char *name)
{
    static const rt_backend *const all[] = {&rt_gl_backend, &rt_glspirv_backend, &rt_vk_backend,
                                            &rt_null_backend};
    if (!name)
        return NULL;
    for (size_t i = 0; i < sizeof all / sizeof all[0]; i++)
        if (!strcmp(all[i]->name, name))
            return all[i];
    return NULL;
}

void rt_material_ubo_fill(const rs_scene *s, int slot, rs_material_ubo *u)
{
    memset(u, 0, sizeof *u);
    if (slot >= 0 && slot < s->n_mats) {
        const rs_material *mt = &s->mats[slot];
        memcpy(u->kd, mt->kd, sizeof mt->kd);
        u->kd[3] = mt->texture >= 0 ? 1.0f : 0.0f;
        memcpy(u->ks, mt->ks, sizeof mt->ks);
        u->ks[3] = mt->ns;
        memcpy(u->ke, mt->ke, sizeof mt->ke);
    } else {
        u->kd[0] = u->kd[1] = u->kd[2] = 0.8f;
    }
}
