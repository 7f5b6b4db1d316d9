/* libFuzzer target: the manifest reader (src/manifest.c). The shader files
 * of the seed manifest (tests/fuzz/data/manifest/{glsl,spv}, generated with
 * `rsmc gen --preset seed --set rsm.size=128`) are linked beside the input
 * so the fuzzer gets past the hash checks into the pass descriptions. Run
 * from the repository root (scripts/fuzz.sh and tests/cli/fuzz_replay.sh do). */
#include <limits.h>

#include "fuzz_common.h"
#include "manifest.h"

static void link_data(const char *name)
{
    char src[PATH_MAX], rel[64];
    snprintf(rel, sizeof rel, "tests/fuzz/data/manifest/%s", name);
    if (!realpath(rel, src))
        return;
    char *dst = rs_path_join(fuzz_tmpdir(), name);
    unlink(dst);
    if (symlink(src, dst) != 0)
        perror(dst);
    free(dst);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static int once;
    if (!once++) {
        link_data("glsl");
        link_data("spv");
    }
    char *p = fuzz_write("manifest.json", data, size);
    rt_manifest m;
    if (rt_manifest_load(fuzz_tmpdir(), &m) == RS_OK)
        rt_manifest_free(&m);
    rs_error_reset();
    free(p);
    return 0;
}
