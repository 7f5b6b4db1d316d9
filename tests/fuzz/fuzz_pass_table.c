/* libFuzzer target: the pass table reader and validator (gen/pass_table.c),
 * then every size rule and format resolved for the default variant. The
 * template folder holds empty files named as the files of templates/ and
 * tests/data/tonemap/ (read once, from the repository root), so tables that
 * name them get past the template check. */
#include <dirent.h>

#include "fuzz_common.h"
#include "pass_table.h"

/* An empty file in the temporary folder for every file of DIR. */
static void touch_names(const char *dir)
{
    DIR *d = opendir(dir);
    if (!d)
        return;
    struct dirent *e;
    while ((e = readdir(d)))
        if (e->d_name[0] != '.' && strcmp(e->d_name, GEN_PASS_TABLE_FILE) != 0)
            free(fuzz_write(e->d_name, (const uint8_t *)"", 0));
    closedir(d);
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    static int once;
    if (!once++) {
        touch_names("templates");
        touch_names("tests/data/tonemap");
    }
    const char *dir = fuzz_tmpdir();
    char *p = fuzz_write(GEN_PASS_TABLE_FILE, data, size);
    gen_pass_table *t = rs_calloc(1, sizeof *t);
    if (gen_pass_table_load(dir, "fuzz", t) == RS_OK) {
        fuzz_accept();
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
