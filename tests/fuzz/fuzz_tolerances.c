/* libFuzzer target: the tolerance INI of `rsmc diff --tolerances`
 * (rs_tol_load_ini in src/diff.c); every accepted table must hold finite,
 * non-negative values with fractions in [0, 1]. */
#include <math.h>

#include "diffcore.h"
#include "fuzz_common.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    char *p = fuzz_write("tolerances.ini", data, size);
    rs_tol_table t;
    rs_tol_defaults(&t);
    if (rs_tol_load_ini(&t, p) == RS_OK) {
        fuzz_accept();
        if (t.n_over < 0 || t.n_over > RS_TOL_MAX_OVERRIDES)
            abort();
        for (int i = 0; i < t.n_over; i++) {
            char pass[80];
            snprintf(pass, sizeof pass, "%s", t.over[i].name);
            char *dot = strchr(pass, '.');
            if (!dot)
                abort(); /* overrides are PASS.ATTACHMENT */
            *dot = '\0';
            rs_tol tol = rs_tol_for(&t, pass, dot + 1);
            if (!isfinite(tol.value) || tol.value < 0 || !(tol.fraction >= 0 && tol.fraction <= 1))
                abort();
        }
        for (int k = 0; k < RS_KIND_COUNT; k++)
            if (!isfinite(t.kind[k].value) || t.kind[k].value < 0 ||
                !(t.kind[k].fraction >= 0 && t.kind[k].fraction <= 1))
                abort();
    }
    rs_error_reset();
    free(p);
    return 0;
}
