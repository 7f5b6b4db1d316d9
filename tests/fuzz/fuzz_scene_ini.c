/* libFuzzer target: scene INI parser and framing (src/scene.c), with a small
 * valid model beside it, written once, so the fuzzer reaches the framing
 * code. The model is an OFF file: assimp's OBJ importer clears two large
 * buffers on every load (about 1 ms for this tetrahedron, against 0.06 ms
 * for OFF, -O2 build), and the model readers have a target of their own
 * (fuzz_model). RSMC_IMPORT_INPROCESS=1 keeps the import in this process
 * where the model import runs in a child (a fork or a round trip per load
 * would cost more than this tetrahedron's import). The seeds are scenes/
 * with the model path set to m.off (gen-*, scripts/fuzz_seeds.sh). */
#include "fuzz_common.h"
#include "scene.h"

static const char model[] = "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n";

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static int once;
    if (!once++) {
        setenv("RSMC_IMPORT_INPROCESS", "1", 1);
        free(fuzz_write("m.off", (const uint8_t *)model, sizeof model - 1));
    }
    char *p = fuzz_write("scene.ini", data, size);
    rs_scene s;
    if (rs_scene_load(p, &s) == RS_OK) {
        fuzz_accept();
        rs_scene_free(&s);
    }
    rs_error_reset();
    free(p);
    return 0;
}
