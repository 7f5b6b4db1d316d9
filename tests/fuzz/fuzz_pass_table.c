/* libFuzzer target: the pass table reader and validator (gen/pass_table.c),
 * then every size rule and format resolved for the default variant. The
 * template folder holds empty files with the bundled templates' names, so
 * tables that name them get past the template check. */
#include "fuzz_common.h"
#include "pass_table.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static const char *const templates[] = {"scene.vert", "fullscreen.vert", "rsm.frag", "gbuffer.frag",
                                            "ssao.frag",  "blur.frag",       "lighting.frag"};
    const char *dir = fuzz_tmpdir();
    for (size_t i = 0; i < sizeof templates / sizeof templates[0]; i++)
        free(fuzz_write(templates[i], (const uint8_t *)"", 0));
    char *p = fuzz_write(GEN_PASS_TABLE_FILE, data, size);
    gen_pass_table *t = rs_calloc(1, sizeof *t);
    if (gen_pass_table_load(dir, "fuzz", t) == RS_OK) {
        rs_variant v;
        rs_variant_defaults(&v);
        (void)gen_pass_table_check_variant(t, &v);
        if (gen_pass_table_validate(t) != RS_OK)
            abort(); /* a table that loaded validates again */
    }
    rs_error_reset();
    free(t);
    free(p);
    return 0;
}
