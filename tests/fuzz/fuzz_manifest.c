/* libFuzzer target: the manifest reader (src/manifest.c). */
#include "fuzz_common.h"
#include "manifest.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char *p = fuzz_write("manifest.json", data, size);
    rt_manifest m;
    if (rt_manifest_load(fuzz_tmpdir(), &m) == RS_OK)
        rt_manifest_free(&m);
    rs_error_reset();
    free(p);
    return 0;
}
