/* libFuzzer target: scene INI parser (src/scene.c), with a small valid model
 * beside it so the fuzzer can reach the framing code. */
#include "fuzz_common.h"
#include "scene.h"

static const char model[] = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 3 4\n";

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static int once;
    if (!once++) {
        char *m = fuzz_write("m.obj", (const uint8_t *)model, sizeof model - 1);
        free(m);
    }
    char *p = fuzz_write("scene.ini", data, size);
    rs_scene s;
    if (rs_scene_load(p, &s) == RS_OK)
        rs_scene_free(&s);
    rs_error_reset();
    free(p);
    return 0;
}
