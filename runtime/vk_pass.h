/* vk_pass.h — the Vulkan backend's passes (runtime/vk_pass.c), on top of
 * vk_device.h; used by runtime/vk.c only.
 * Include after "#define VK_NO_PROTOTYPES" and <vulkan/vulkan.h>. */
#ifndef RSMC_VK_PASS_H
#define RSMC_VK_PASS_H

#include "vk_device.h"

/* For every manifest pass: its attachments (cleared), render pass,
 * framebuffer, pipeline and descriptor sets, in d->pass[]. RS_OK or RS_ERR. */
int rt_vk_make_passes(rt_device *d);
/* Destroys what rt_vk_make_passes made for P; a zeroed *p is a no-op. */
void rt_vk_pass_deinit(rt_device *d, vk_pass *p);
/* Records d->cmd: passes FIRST_PASS .. last, with their timestamps. */
int rt_vk_record(rt_device *d, int first_pass);

#endif
