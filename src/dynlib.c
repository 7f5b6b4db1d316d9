/* dynlib.c — dlopen on first use (dynlib.h). */
#include <dlfcn.h>
#include <stdio.h>
#include <string.h>

#include "dynlib.h"

void rs_dynlib_open(rs_dynlib *lib)
{
    lib->status = RS_ERR;
    lib->handle = dlopen(lib->soname, RTLD_NOW | RTLD_LOCAL);
    if (!lib->handle) {
        /* dlerror names the file: "libembree3.so.3: cannot open shared object file: ..." */
        const char *why = dlerror();
        snprintf(lib->err, sizeof(lib->err), "%s (needed by %s; install the Debian package %s)",
                 why ? why : lib->soname, lib->user, lib->package);
        return;
    }
    for (size_t i = 0; i < lib->n_syms; i++) {
        dlerror();
        void *f = dlsym(lib->handle, lib->syms[i].name);
        if (!f || dlerror()) {
            snprintf(lib->err, sizeof(lib->err),
                     "%s: no function %s (needed by %s; install the Debian package %s that rsmc was built "
                     "against)",
                     lib->soname, lib->syms[i].name, lib->user, lib->package);
            dlclose(lib->handle);
            lib->handle = NULL;
            for (size_t k = 0; k < i; k++) /* no pointers into the closed library */
                memset((char *)lib->table + lib->syms[k].offset, 0, sizeof(f));
            return;
        }
        /* POSIX gives function and object pointers one representation (dlsym
         * relies on it); the copy avoids ISO C's object-to-function cast */
        memcpy((char *)lib->table + lib->syms[i].offset, &f, sizeof(f));
    }
    lib->status = RS_OK;
}

rs_result rs_dynlib_load(rs_dynlib *lib, void (*open)(void))
{
    if (pthread_once(&lib->once, open) != 0) {
        rs_error("%s: cannot open (pthread_once failed; needed by %s)", lib->soname, lib->user);
        return RS_ERR;
    }
    if (lib->status != RS_OK)
        rs_error("%s", lib->err);
    return lib->status;
}
