/* libFuzzer target: the model-loading path (our code around assimp). The
 * first byte picks the format: OBJ, PLY or glTF. */
#include "fuzz_common.h"
#include "scene.h"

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
