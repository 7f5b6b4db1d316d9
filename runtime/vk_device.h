/* vk_device.h — the lower half of the Vulkan backend, private to it
 * (runtime/vk_device.c; used by runtime/vk_pass.c and runtime/vk.c, which
 * sit above it: nothing here calls up into them).
 * Include after "#define VK_NO_PROTOTYPES" and <vulkan/vulkan.h>.
 *
 * The entry-point table: every Vulkan function the backend calls is a member
 * of rt_device named after the function, loaded at create time (libvulkan is
 * dlopen'ed, never linked). */
#ifndef RSMC_VK_DEVICE_H
#define RSMC_VK_DEVICE_H

#include "backend.h"

// clang-format off
/* Loaded with vkGetInstanceProcAddr(NULL, ...). */
#define VK_GLOBAL_FNS(X) X(vkCreateInstance) X(vkEnumerateInstanceLayerProperties) \
    X(vkEnumerateInstanceExtensionProperties)

/* Loaded with vkGetInstanceProcAddr(instance, ...). */
#define VK_INSTANCE_FNS(X)                                                                    \
    X(vkDestroyInstance) X(vkEnumeratePhysicalDevices) X(vkGetPhysicalDeviceProperties)        \
    X(vkGetPhysicalDeviceProperties2) X(vkGetPhysicalDeviceQueueFamilyProperties)              \
    X(vkGetPhysicalDeviceMemoryProperties) X(vkGetPhysicalDeviceFormatProperties)              \
    X(vkEnumerateDeviceExtensionProperties) X(vkCreateDevice) X(vkGetDeviceProcAddr)

/* Loaded with vkGetDeviceProcAddr(device, ...). */
#define VK_DEVICE_FNS(X)                                                                      \
    X(vkDestroyDevice) X(vkGetDeviceQueue) X(vkDeviceWaitIdle)                                 \
    X(vkCreateBuffer) X(vkDestroyBuffer) X(vkGetBufferMemoryRequirements) X(vkBindBufferMemory) \
    X(vkAllocateMemory) X(vkFreeMemory) X(vkMapMemory) X(vkUnmapMemory)                        \
    X(vkCreateImage) X(vkDestroyImage) X(vkGetImageMemoryRequirements) X(vkBindImageMemory)     \
    X(vkCreateImageView) X(vkDestroyImageView) X(vkCreateSampler) X(vkDestroySampler)          \
    X(vkCreateRenderPass) X(vkDestroyRenderPass) X(vkCreateFramebuffer) X(vkDestroyFramebuffer) \
    X(vkCreateShaderModule) X(vkDestroyShaderModule)                                           \
    X(vkCreateDescriptorSetLayout) X(vkDestroyDescriptorSetLayout)                             \
    X(vkCreatePipelineLayout) X(vkDestroyPipelineLayout)                                       \
    X(vkCreateGraphicsPipelines) X(vkDestroyPipeline)                                          \
    X(vkCreateDescriptorPool) X(vkDestroyDescriptorPool) X(vkAllocateDescriptorSets)           \
    X(vkUpdateDescriptorSets)                                                                  \
    X(vkCreateCommandPool) X(vkDestroyCommandPool) X(vkAllocateCommandBuffers)                 \
    X(vkResetCommandBuffer) X(vkBeginCommandBuffer) X(vkEndCommandBuffer)                      \
    X(vkCreateFence) X(vkDestroyFence) X(vkResetFences) X(vkWaitForFences) X(vkQueueSubmit)    \
    X(vkCreateQueryPool) X(vkDestroyQueryPool) X(vkGetQueryPoolResults)                        \
    X(vkCmdResetQueryPool) X(vkCmdWriteTimestamp)                                              \
    X(vkCmdBeginRenderPass) X(vkCmdEndRenderPass) X(vkCmdBindPipeline)                         \
    X(vkCmdBindDescriptorSets) X(vkCmdBindVertexBuffers) X(vkCmdBindIndexBuffer)               \
    X(vkCmdDraw) X(vkCmdDrawIndexed) X(vkCmdPipelineBarrier) X(vkCmdPushConstants)            \
    X(vkCmdCopyImageToBuffer) X(vkCmdCopyBufferToImage)                                        \
    X(vkCmdClearColorImage) X(vkCmdClearDepthStencilImage)
// clang-format on

/* A host-visible, coherent buffer, mapped for its whole life. */
typedef struct vk_buffer {
    VkBuffer buf;
    VkDeviceMemory mem;
    void *map;
    VkDeviceSize size;
} vk_buffer;

typedef struct vk_image {
    VkImage img;
    VkDeviceMemory mem;
    VkImageView view; /* all levels; depth: aspect DEPTH */
    VkFormat fmt;
    VkImageAspectFlags aspect;
    uint32_t w, h, levels;
} vk_image;

/* One manifest pass, built by vk_pass.c; declared here only because the
 * device struct below holds the array of them. Scene passes have one descriptor set per albedo
 * texture plus one for the white stand-in (index n_tex); fullscreen passes one. */
typedef struct vk_pass {
    uint32_t w, h;
    int n_att;
    vk_image att[RT_MAX_ATTACHMENTS];
    int n_color, has_depth;
    VkRenderPass rp;
    VkFramebuffer fb;
    VkDescriptorSetLayout dsl;
    VkPipelineLayout layout;
    VkPipeline pipe;
    int n_sets;
    VkDescriptorSet *sets; /* n_sets, inside d->set_store */
} vk_pass;

/* The whole backend's state: one struct, so the layers above share it
 * without getters; vk_device.c fills the loading, instance, device and
 * command fields, vk.c the scene resources, vk_pass.c the passes. */
struct rt_device {
    void *lib; /* dlopen("libvulkan.so.1") */
    PFN_vkGetInstanceProcAddr vkGetInstanceProcAddr;
#define X(name) PFN_##name name;
    VK_GLOBAL_FNS(X)
    VK_INSTANCE_FNS(X)
    VK_DEVICE_FNS(X)
#undef X
    PFN_vkCreateDebugUtilsMessengerEXT vkCreateDebugUtilsMessengerEXT;
    PFN_vkDestroyDebugUtilsMessengerEXT vkDestroyDebugUtilsMessengerEXT;

    const rt_manifest *m;
    const rs_scene *scene;
    int width, height, rsm_size, validate;

    VkInstance inst;
    uint32_t inst_api;
    VkDebugUtilsMessengerEXT messenger;
    char vmsg[1024]; /* the first validation warning or error */
    int vmsg_set;

    VkPhysicalDevice phys;
    VkPhysicalDeviceProperties props;
    VkPhysicalDeviceMemoryProperties memprops;
    char driver_name[256], driver_info[256];
    uint32_t qfam, ts_valid_bits;
    VkDevice dev;
    VkQueue queue;

    VkCommandPool cpool;
    VkCommandBuffer cmd;  /* the frame; recorded once per distinct first_pass */
    VkCommandBuffer xcmd; /* one-shot transfers (create, read, upload) */
    VkFence fence;
    VkQueryPool qpool; /* 2 timestamps per pass, or null when timestampValidBits = 0 */
    int recorded_first;

    vk_buffer vbo, ibo, frame_ubo, params, staging;
    rs_material_ubo *mat_data; /* pushed per draw (push-constant Material block) */
    int n_mat_slots;           /* n_mats + 1 (grey default) */
    vk_image *tex;
    int n_tex;
    vk_image white;
    VkSampler smp_albedo, smp_input;
    VkDescriptorPool dpool;
    VkDescriptorSet *set_store; /* every pass's sets */
    vk_pass pass[RT_MAX_PASSES];
};

/* ---- errors ---- */
/* RS_ERR with the first validation message when one arrived, else RS_OK. */
int rt_vk_check_valid(rt_device *d);
/* One error line "vk: CTX FN: VK_RESULT" (a pending validation message
 * wins); returns RS_ERR. CTX is "" or "pass 'x': ". */
int rt_vk_fail(rt_device *d, const char *ctx, const char *fn, VkResult r);
/* "d->vkFoo(d->dev, ...)" -> "vkFoo" (a static buffer, for VK_TRY). */
const char *rt_vk_call_name(const char *expr);

/* ---- open / close ---- */
/* dlopen()s libvulkan, creates the instance (with the validation layer and
 * messenger when d->validate) and the device; fills d->props, d->memprops,
 * d->qfam, d->ts_valid_bits, d->queue. RS_OK or RS_ERR (one line). */
int rt_vk_device_open(rt_device *d);
/* Every rt_format as an optimal-tiling attachment, and the albedo sRGB format. */
int rt_vk_check_formats(rt_device *d);
/* d->cpool, d->cmd, d->xcmd, d->fence and (timestamps permitting) d->qpool
 * with two queries per pass. */
int rt_vk_commands_init(rt_device *d, int n_passes);
/* Destroys what the three calls above made (the caller has destroyed
 * everything else made on the device); a validation message on the way is
 * printed as a warning. Leaves *d to the caller to free. */
void rt_vk_device_close(rt_device *d);

/* ---- memory, buffers, images ---- */
/* A host-visible, coherent buffer, mapped for its whole life; PREFER are
 * memory flags taken when some type has them. */
int rt_vk_buffer_create(rt_device *d, const char *ctx, VkDeviceSize size, VkBufferUsageFlags usage,
                        VkMemoryPropertyFlags prefer, vk_buffer *b);
void rt_vk_buffer_destroy(rt_device *d, vk_buffer *b); /* zeroes *b; a zeroed *b is a no-op */
/* A W x H attachment of format F: sampled, transfer source and destination. */
int rt_vk_image_create(rt_device *d, const char *ctx, uint32_t w, uint32_t h, rt_format f, vk_image *im);
/* An RGBA8 sRGB image with TX's mip levels, uploaded and left in
 * SHADER_READ_ONLY_OPTIMAL. */
int rt_vk_texture_upload(rt_device *d, const rs_texture *tx, vk_image *im, const char *ctx);
void rt_vk_image_destroy(rt_device *d, vk_image *im); /* zeroes *im */
void rt_vk_barrier(rt_device *d, VkCommandBuffer cb, const vk_image *im, VkImageLayout from, VkImageLayout to,
                   VkPipelineStageFlags ss, VkAccessFlags sa, VkPipelineStageFlags ds, VkAccessFlags da);

/* ---- commands ---- */
/* One-shot work on d->xcmd: begin, (the caller records), end = submit and wait. */
int rt_vk_oneshot_begin(rt_device *d, const char *ctx);
int rt_vk_oneshot_end(rt_device *d, const char *ctx);
/* Submits CB, waits on d->fence, then checks for validation messages. */
int rt_vk_submit_wait(rt_device *d, VkCommandBuffer cb, const char *ctx);

/* ---- formats ---- */
VkFormat rt_vk_format(rt_format f);
size_t rt_vk_texel_bytes(rt_format f);        /* in the image and in the staging buffer */
VkImageLayout rt_vk_rest_layout(rt_format f); /* between operations (see vk.c) */

/* Returns the error line for a failed call, naming the function. */
#define VK_TRY(d, ctx, call)                                                                                 \
    do {                                                                                                     \
        VkResult vr_ = (call);                                                                               \
        if (vr_ != VK_SUCCESS)                                                                               \
            return rt_vk_fail((d), (ctx), rt_vk_call_name(#call), vr_);                                      \
    } while (0)

#endif
