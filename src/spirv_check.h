/* spirv_check.h — SPIR-V validation with SPIRV-Tools, shared by the
 * generator (gen/compile.c checks what it emits) and the backends
 * (runtime/gl.c, runtime/vk_pass.c check what a manifest hands them: drivers
 * treat invalid modules as undefined behaviour). A base-layer module so the
 * runtime needs nothing from gen/ (docs/DESIGN.md, "Layers").
 * Thread-safe: each call makes its own SPIRV-Tools context. */
#ifndef RSMC_SPIRV_CHECK_H
#define RSMC_SPIRV_CHECK_H

#include <stddef.h>
#include <stdint.h>

/* The client environment a module is validated for. */
typedef enum {
    RS_SPV_VULKAN_1_1 = 0, /* SPV_ENV_VULKAN_1_1: the Vulkan modules (SPIR-V 1.3) */
    RS_SPV_OPENGL_4_5      /* SPV_ENV_OPENGL_4_5: GL_ARB_gl_spirv modules (SPIR-V 1.0) */
} rs_spv_env;

/* Validates N_WORDS words of SPIR-V for ENV. RS_OK or RS_ERR. When MSG is
 * not NULL it receives NULL on success, else the validator's message as one
 * line (newlines turned into spaces), malloc'd; the caller frees it. */
int rs_spirv_validate(rs_spv_env env, const uint32_t *words, size_t n_words, char **msg);

#endif
