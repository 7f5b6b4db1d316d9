/* spirv_check.c — see spirv_check.h. */
#include "spirv_check.h"

#include <spirv-tools/libspirv.h>

#include "util.h"

int rs_spirv_validate(rs_spv_env env, const uint32_t *words, size_t n_words, char **msg)
{
    spv_context ctx = spvContextCreate(env == RS_SPV_VULKAN_1_1 ? SPV_ENV_VULKAN_1_1 : SPV_ENV_OPENGL_4_5);
    spv_diagnostic diag = NULL;
    spv_result_t r = spvValidateBinary(ctx, words, n_words, &diag);
    if (msg) {
        *msg = NULL;
        if (r != SPV_SUCCESS) {
            *msg = rs_strdup(diag && diag->error ? diag->error : "invalid module");
            /* every caller puts it inside one rs_error() line */
            for (char *q = *msg; *q; q++)
                if (*q == '\n' || *q == '\r')
                    *q = ' ';
        }
    }
    spvDiagnosticDestroy(diag);
    spvContextDestroy(ctx);
    return r == SPV_SUCCESS ? RS_OK : RS_ERR;
}
