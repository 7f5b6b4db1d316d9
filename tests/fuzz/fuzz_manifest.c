/* libFuzzer target: the manifest reader (src/manifest.c). The input is a
 * manifest.json; beside it lie the shader files (and params.bin) of the
 * generated seed of its mode, tests/fuzz/data/manifest/MODE/ (written by
 * `make fuzz-seeds`, scripts/fuzz_seeds.sh, with the seeds
 * tests/fuzz/corpus/fuzz_manifest/gen-MODE.json), so the fuzzer gets past
 * the version and hash checks into the pass descriptions. MODE is the
 * input's "mode" string (baked, dynamic or spec; anything else reads the
 * baked files). Run from the repository root (scripts/fuzz.sh and
 * tests/cli/fuzz_replay.sh do). */
#include <limits.h>

#include "fuzz_common.h"
#include "manifest.h"

static const char *const modes[] = {"baked", "dynamic", "spec"};
#define N_MODES (sizeof modes / sizeof modes[0])

/* Links tests/fuzz/data/manifest/MODE/NAME into the temporary folder MODE/. */
static void link_data(const char *mode, const char *name)
{
    char src[PATH_MAX], rel[128];
    snprintf(rel, sizeof rel, "tests/fuzz/data/manifest/%s/%s", mode, name);
    if (!realpath(rel, src))
        return;
    char *dir = rs_path_join(fuzz_tmpdir(), mode);
    char *dst = rs_path_join(dir, name);
    unlink(dst);
    if (symlink(src, dst) != 0)
        perror(dst);
    free(dst);
    free(dir);
}

/* The index in modes[] of the input's "mode" value (0 when there is none). */
static size_t input_mode(const char *text)
{
    const char *p = strstr(text, "\"mode\"");
    if (!p)
        return 0;
    p += strlen("\"mode\"");
    p += strspn(p, " \t\r\n:");
    for (size_t i = 0; i < N_MODES; i++) {
        size_t n = strlen(modes[i]);
        if (p[0] == '"' && !strncmp(p + 1, modes[i], n) && p[n + 1] == '"')
            return i;
    }
    return 0;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static int once;
    if (!once++) {
        static const char *const names[] = {"glsl", "glsl410", "spv", "params.bin"};
        for (size_t m = 0; m < N_MODES; m++) {
            char *dir = rs_path_join(fuzz_tmpdir(), modes[m]);
            rs_mkdir_p(dir);
            free(dir);
            for (size_t i = 0; i < sizeof names / sizeof names[0]; i++)
                link_data(modes[m], names[i]);
        }
    }
    char *text = malloc(size + 1);
    memcpy(text, data, size);
    text[size] = '\0';
    const char *mode = modes[input_mode(text)];
    free(text);
    char *dir = rs_path_join(fuzz_tmpdir(), mode);
    char *name = rs_path_join(mode, "manifest.json");
    char *p = fuzz_write(name, data, size);
    rt_manifest m;
    if (rt_manifest_load(dir, &m) == RS_OK) {
        fuzz_accept();
        rt_manifest_free(&m);
    }
    rs_error_reset();
    free(p);
    free(name);
    free(dir);
    return 0;
}
