/* libFuzzer target: the model-loading path. The first byte picks the
 * format: OBJ, PLY or glTF. The strict pre-checks (src/obj_check.c,
 * src/ply_check.c, src/gltf_check.c) and the reading of the import child's
 * answer (src/scene_import.c) run here, instrumented; assimp, our
 * conversion and stb_image run in the warm import child (src/isolate.h),
 * whose crash, hang or runaway allocation is an error line, not a finding:
 * what this target hunts is a crash of the process that stays. (Coverage
 * inside the child does not reach libFuzzer; RSMC_IMPORT_INPROCESS=1 puts
 * the import back in this process, to fuzz our conversion code: then with
 * ASAN_OPTIONS=fast_unwind_on_malloc=0, as assimp and libstdc++ have no
 * frame pointers and tests/lsan.supp's assimp entry must see the whole
 * stack of what assimp leaks on a bad file. The child never runs the leak
 * check: it ends with _exit.) */
#include "fuzz_common.h"
#include "scene.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static int ready;
    if (!ready) {
        ready = 1;
        /* one child for all inputs (a fork per input would cost more than
         * most imports); a hang ends well inside libFuzzer's -timeout */
        rs_scene_import_keep_warm(1);
        setenv("RSMC_IMPORT_TIMEOUT_S", "10", 0);
        setenv("RSMC_IMPORT_MEMORY_MB", "2048", 0);
    }
    if (size < 1)
        return 0;
    static const char *names[] = {"model.obj", "model.ply", "model.gltf", "model.glb"};
    char *p = fuzz_write(names[data[0] % 4], data + 1, size - 1);
    rs_scene s;
    if (rs_scene_load(p, &s) == RS_OK) {
        fuzz_accept();
        rs_scene_free(&s);
    }
    rs_error_reset();
    free(p);
    return 0;
}
