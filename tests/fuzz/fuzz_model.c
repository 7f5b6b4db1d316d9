/* libFuzzer target: the model-loading path (our code around assimp). The
 * first byte picks the format: OBJ, PLY or glTF. */
#include "fuzz_common.h"
#include "scene.h"

/* assimp and libstdc++ have no frame pointers: with ASan's fast unwinder a
 * leak inside assimp shows only malloc and operator new, and the narrow
 * suppression in tests/lsan.supp (Assimp::BaseImporter::ReadFile) cannot
 * match. The slow unwinder sees the whole stack. (Sanitizer builds only;
 * ASAN_OPTIONS from the environment still override it.) */
const char *__asan_default_options(void);
__attribute__((used)) const char *__asan_default_options(void)
{
    return "fast_unwind_on_malloc=0";
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    if (size < 1)
        return 0;
    static const char *names[] = {"model.obj", "model.ply", "model.gltf"};
    char *p = fuzz_write(names[data[0] % 3], data + 1, size - 1);
    rs_scene s;
    if (rs_scene_load(p, &s) == RS_OK)
        rs_scene_free(&s);
    rs_error_reset();
    free(p);
    return 0;
}
