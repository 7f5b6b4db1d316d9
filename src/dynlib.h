/* dynlib.h — a shared library opened with dlopen on first use, not linked,
 * so that a command that never needs it does not pay for mapping and
 * relocating it (and its dependencies) when the process starts: a cached
 * `rsmc gen` is mostly dynamic loading (docs/PERF.md §14).
 *
 * A user keeps a table of typed function pointers, one member per function
 * named after it (`__typeof__(rtcNewDevice) *rtcNewDevice;`, the prototypes
 * come from the library's real header), lists the members with RS_DYNSYM,
 * and defines its loader with RS_DYNLIB_LOADER:
 *
 *   static struct embree_fns { __typeof__(rtcNewDevice) *rtcNewDevice; } E;
 *   static const rs_dynsym embree_syms[] = {RS_DYNSYM(struct embree_fns, rtcNewDevice)};
 *   RS_DYNLIB_LOADER(embree_load, "libembree3.so.3", "libembree3-3", "rsmc truth and tune", embree_syms, &E)
 *   ... if (embree_load() != RS_OK) return RS_ERR;  E.rtcNewDevice(...)
 *
 * The first call opens the library (RTLD_NOW | RTLD_LOCAL) and fills the
 * table by dlsym, once per process (pthread_once: any thread may call it,
 * each sees the filled table or the error). A missing library or symbol is
 * one error line through rs_error naming the library, what needs it and the
 * Debian package to install, and RS_ERR (main exits 2); every later call
 * returns RS_ERR again. The library stays open until the process exits. */
#ifndef RSMC_DYNLIB_H
#define RSMC_DYNLIB_H

#include <pthread.h>
#include <stddef.h>

#include "util.h"

/* One function: its symbol name and where its address goes in the table. */
typedef struct rs_dynsym {
    const char *name;
    size_t offset;
} rs_dynsym;
/* The entry for the member F of table struct TYPE (the symbol F). */
/* clang-format off */
#define RS_DYNSYM(type, f) {#f, offsetof(type, f)}
/* clang-format on */

typedef struct rs_dynlib {
    const char *soname;  /* what dlopen looks up: "libembree3.so.3" */
    const char *package; /* the Debian package that ships it: "libembree3-3" */
    const char *user;    /* what needs it, for the error line: "rsmc truth and tune" */
    const rs_dynsym *syms;
    size_t n_syms;
    void *table;         /* filled from SYMS: each member a function pointer */
    pthread_once_t once; /* PTHREAD_ONCE_INIT */
    /* set by rs_dynlib_open */
    rs_result status;
    void *handle;
    char err[384];
} rs_dynlib;

/* Opens LIB and fills its table, or sets LIB->status to RS_ERR and LIB->err
 * to the error line (nothing printed). Call only through a loader that
 * RS_DYNLIB_LOADER defines (pthread_once routines take no argument, hence
 * one small routine per library). */
void rs_dynlib_open(rs_dynlib *lib);
/* Runs OPEN (which calls rs_dynlib_open(LIB)) once per process; RS_OK when
 * the table is filled, else prints LIB's error line and returns RS_ERR. */
rs_result rs_dynlib_load(rs_dynlib *lib, void (*open)(void));

/* Defines `static rs_result FN(void)`, the loader of SONAME (from PACKAGE,
 * needed by USER) filling TABLE from the array SYMS, and its static
 * rs_dynlib FN_lib. */
#define RS_DYNLIB_LOADER(fn, soname, package, user, syms, table)                                             \
    static rs_dynlib fn##_lib = {soname, package, user, syms, RS_COUNT(syms), table, PTHREAD_ONCE_INIT};     \
    static void fn##_open(void)                                                                              \
    {                                                                                                        \
        rs_dynlib_open(&fn##_lib);                                                                           \
    }                                                                                                        \
    static rs_result fn(void)                                                                                \
    {                                                                                                        \
        return rs_dynlib_load(&fn##_lib, fn##_open);                                                         \
    }

#endif
