/* backend.c — backends by name (see backend.h). */
#include <string.h>

#include "backend.h"

const rt_backend *rt_backend_find(const char *name)
{
    static const rt_backend *const all[] = {&rt_gl_backend, &rt_glspirv_backend, &rt_vk_backend};
    if (!name)
        return NULL;
    for (size_t i = 0; i < sizeof all / sizeof all[0]; i++)
        if (!strcmp(all[i]->name, name))
            return all[i];
    return NULL;
}
