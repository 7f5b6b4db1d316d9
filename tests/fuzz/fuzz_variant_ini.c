/* libFuzzer target: variant INI parser and validator (gen/variant.c). */
#include "fuzz_common.h"
#include "variant.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char *p = fuzz_write("variant.ini", data, size);
    rs_variant v;
    rs_variant_defaults(&v);
    if (rs_variant_load_ini(&v, p) == RS_OK && rs_variant_validate(&v) == RS_OK) {
        fuzz_accept();
        char *c = rs_variant_canonical(&v);
        free(c);
        cJSON *j = rs_variant_to_json(&v);
        rs_variant w;
        rs_variant_defaults(&w);
        if (rs_variant_from_json(&w, j, "fuzz") != RS_OK)
            abort(); /* what we wrote we must read back */
        cJSON_Delete(j);
    }
    rs_error_reset();
    free(p);
    return 0;
}
