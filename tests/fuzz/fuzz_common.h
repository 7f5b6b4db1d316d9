/* fuzz_common.h — helpers for the libFuzzer targets: each target writes the
 * input to a file in a private temporary folder and calls the real parser. */
#ifndef RSMC_FUZZ_COMMON_H
#define RSMC_FUZZ_COMMON_H

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "util.h"

static char fuzz_dir[256];

/* A target calls fuzz_accept() when its input parsed (loaded) successfully.
 * The replay driver's seed mode fails a seed that was not accepted: a seed
 * the parser rejects explores nothing past its first check. Weak, so the
 * libFuzzer build (no driver.c) has it too. */
__attribute__((weak)) int fuzz_accepted;
static inline void fuzz_accept(void)
{
    fuzz_accepted = 1;
}

static inline void fuzz_cleanup(void)
{
    rs_remove_tree(fuzz_dir); /* FTW_PHYS: symlinks are removed, not followed */
}

static inline const char *fuzz_tmpdir(void)
{
    if (!fuzz_dir[0]) {
        snprintf(fuzz_dir, sizeof fuzz_dir, "/tmp/rsmc-fuzz-%ld", (long)getpid());
        rs_mkdir_p(fuzz_dir);
        atexit(fuzz_cleanup);
    }
    return fuzz_dir;
}

/* Writes DATA to NAME inside the temporary folder; returns the path (malloc'd). */
static inline char *fuzz_write(const char *name, const uint8_t *data, size_t size)
{
    char *p = rs_path_join(fuzz_tmpdir(), name);
    FILE *f = fopen(p, "wb");
    if (f) {
        fwrite(data, 1, size, f);
        fclose(f);
    }
    return p;
}

#endif
