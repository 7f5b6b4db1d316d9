/* vk.c — the Vulkan backend (Mesa lavapipe, any Vulkan 1.1+ device).
 *
 * libvulkan is not linked: create() dlopen()s libvulkan.so.1 and loads every
 * entry point through vkGetInstanceProcAddr / vkGetDeviceProcAddr into the
 * table in rt_device (volk's model), so the binary runs on machines without
 * Vulkan as long as nobody asks for --backend vk.
 *
 * Everything (attachments, render passes, pipelines, descriptor sets, buffers,
 * textures, the command buffer, staging memory) is made in create(). render()
 * writes the Frame UBO, records the frame's command buffer once per distinct
 * first_pass, submits once and waits on one fence.
 *
 * This file: loading, instance/device, memory, scene resources, read/upload,
 * render, info. vk_pass.c: attachments, render passes, pipelines, descriptor
 * sets and the recorded command buffer. vk_internal.h: the shared struct.
 *
 * Layout discipline: between operations every colour attachment rests in
 * SHADER_READ_ONLY_OPTIMAL and every depth attachment in
 * DEPTH_STENCIL_READ_ONLY_OPTIMAL (the render passes' final layouts and the
 * layouts the descriptors name). read()/upload() move an image to a transfer
 * layout and back. The viewport is (0, 0, w, h) with no y flip, so image
 * row 0 holds NDC y = -1, the memory order of backend.h, same as GL.
 */
#define _GNU_SOURCE /* dl_iterate_phdr, RTLD_NODELETE */
#define VK_NO_PROTOTYPES
#include <vulkan/vulkan.h>

#include <dlfcn.h>
#include <link.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "backend.h"
#include "util.h"
#include "vk_internal.h"

/* ---- errors ---------------------------------------------------------------- */

// clang-format off
#define R(x) {x, #x},
static const struct {
    VkResult r;
    const char *name;
} vk_results[] = {
    R(VK_SUCCESS) R(VK_NOT_READY) R(VK_TIMEOUT) R(VK_INCOMPLETE) R(VK_ERROR_OUT_OF_HOST_MEMORY)
    R(VK_ERROR_OUT_OF_DEVICE_MEMORY) R(VK_ERROR_INITIALIZATION_FAILED) R(VK_ERROR_DEVICE_LOST)
    R(VK_ERROR_MEMORY_MAP_FAILED) R(VK_ERROR_LAYER_NOT_PRESENT) R(VK_ERROR_EXTENSION_NOT_PRESENT)
    R(VK_ERROR_FEATURE_NOT_PRESENT) R(VK_ERROR_INCOMPATIBLE_DRIVER) R(VK_ERROR_TOO_MANY_OBJECTS)
    R(VK_ERROR_FORMAT_NOT_SUPPORTED) R(VK_ERROR_FRAGMENTED_POOL) R(VK_ERROR_UNKNOWN)
    R(VK_ERROR_OUT_OF_POOL_MEMORY) R(VK_ERROR_INVALID_EXTERNAL_HANDLE) R(VK_ERROR_FRAGMENTATION)
};
#undef R
// clang-format on

static const char *vk_result_str(VkResult r)
{
    for (size_t i = 0; i < RS_COUNT(vk_results); i++)
        if (vk_results[i].r == r)
            return vk_results[i].name;
    return "VK_ERROR_(unknown)";
}

/* The first validation message fails the run: reported by rt_vk_check_valid(). */
int rt_vk_check_valid(rt_device *d)
{
    if (!d->vmsg_set)
        return RS_OK;
    rs_error("vk: validation: %s", d->vmsg);
    return RS_ERR;
}

/* One error line for a failed call; a pending validation message wins
 * (it usually says why the call failed). CTX is "" or "pass 'x': ". */
int rt_vk_fail(rt_device *d, const char *ctx, const char *fn, VkResult r)
{
    if (d && d->vmsg_set)
        return rt_vk_check_valid(d);
    rs_error("vk: %s%s: %s", ctx, fn, vk_result_str(r));
    return RS_ERR;
}

/* "d->vkCreateImage(d->dev, ...)" -> "vkCreateImage", for VK_TRY's error
 * line (a static buffer: the caller prints it at once; not thread-safe,
 * like the rest of a device). */
const char *rt_vk_call_name(const char *expr)
{
    static char buf[64];
    const char *p = strstr(expr, "vk");
    if (!p)
        return expr;
    size_t n = 0;
    while (p[n] && p[n] != '(' && n + 1 < sizeof buf)
        n++;
    memcpy(buf, p, n);
    buf[n] = '\0';
    return buf;
}

static VKAPI_ATTR VkBool32 VKAPI_CALL debug_cb(VkDebugUtilsMessageSeverityFlagBitsEXT sev,
                                               VkDebugUtilsMessageTypeFlagsEXT type,
                                               const VkDebugUtilsMessengerCallbackDataEXT *data, void *user)
{
    rt_device *d = user;
    if (!(sev &
          (VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT)))
        return VK_FALSE;
    rs_log("vk: validation message: %s", data && data->pMessage ? data->pMessage : "(null)");
    if (d->vmsg_set)
        return VK_FALSE;
    const char *msg = data && data->pMessage ? data->pMessage : "(no message)";
    snprintf(d->vmsg, sizeof d->vmsg, "%s", msg);
    for (char *c = d->vmsg; *c; c++)
        if (*c == '\n' || *c == '\r' || *c == '\t')
            *c = ' ';
    d->vmsg_set = 1;
    return VK_FALSE;
}

/* ---- loading ----------------------------------------------------------------- */

static int load_instance_fns(rt_device *d)
{
    int missing = 0;
#define X(name)                                                                                              \
    d->name = (PFN_##name)d->vkGetInstanceProcAddr(d->inst, #name);                                          \
    if (!d->name) {                                                                                          \
        if (!missing)                                                                                        \
            rs_error("vk: vkGetInstanceProcAddr: %s not found", #name);                                      \
        missing = 1;                                                                                         \
    }
    VK_INSTANCE_FNS(X)
#undef X
    return missing ? RS_ERR : RS_OK;
}

static int load_device_fns(rt_device *d)
{
    int missing = 0;
#define X(name)                                                                                              \
    d->name = (PFN_##name)d->vkGetDeviceProcAddr(d->dev, #name);                                             \
    if (!d->name) {                                                                                          \
        if (!missing)                                                                                        \
            rs_error("vk: vkGetDeviceProcAddr: %s not found", #name);                                        \
        missing = 1;                                                                                         \
    }
    VK_DEVICE_FNS(X)
#undef X
    return missing ? RS_ERR : RS_OK;
}

static int has_layer(rt_device *d, const char *name)
{
    uint32_t n = 0;
    if (d->vkEnumerateInstanceLayerProperties(&n, NULL) != VK_SUCCESS || n == 0)
        return 0;
    VkLayerProperties *lp = rs_calloc(n, sizeof *lp);
    int found = 0;
    if (d->vkEnumerateInstanceLayerProperties(&n, lp) == VK_SUCCESS)
        for (uint32_t i = 0; i < n; i++)
            if (!strcmp(lp[i].layerName, name))
                found = 1;
    free(lp);
    return found;
}

static int has_instance_ext(rt_device *d, const char *layer, const char *name)
{
    uint32_t n = 0;
    if (d->vkEnumerateInstanceExtensionProperties(layer, &n, NULL) != VK_SUCCESS || n == 0)
        return 0;
    VkExtensionProperties *ep = rs_calloc(n, sizeof *ep);
    int found = 0;
    if (d->vkEnumerateInstanceExtensionProperties(layer, &n, ep) == VK_SUCCESS)
        for (uint32_t i = 0; i < n; i++)
            if (!strcmp(ep[i].extensionName, name))
                found = 1;
    free(ep);
    return found;
}

static int has_device_ext(rt_device *d, VkPhysicalDevice pd, const char *name)
{
    uint32_t n = 0;
    if (d->vkEnumerateDeviceExtensionProperties(pd, NULL, &n, NULL) != VK_SUCCESS || n == 0)
        return 0;
    VkExtensionProperties *ep = rs_calloc(n, sizeof *ep);
    int found = 0;
    if (d->vkEnumerateDeviceExtensionProperties(pd, NULL, &n, ep) == VK_SUCCESS)
        for (uint32_t i = 0; i < n; i++)
            if (!strcmp(ep[i].extensionName, name))
                found = 1;
    free(ep);
    return found;
}

/* Marks every loaded shared object RTLD_NODELETE. The loader unloads the
 * driver and layers at vkDestroyInstance; a leak inside them is then
 * reported at exit from "<unknown module>", which no suppression in
 * tests/lsan.supp can name. Kept resident, their frames stay symbolized.
 * (Objects stay mapped until exit; a later create() reuses them.) */
static int pin_cb(struct dl_phdr_info *info, size_t size, void *data)
{
    (void)size;
    (void)data;
    if (info->dlpi_name && info->dlpi_name[0]) {
        void *h = dlopen(info->dlpi_name, RTLD_LAZY | RTLD_NOLOAD | RTLD_NODELETE);
        if (h)
            dlclose(h);
    }
    return 0;
}

static int open_instance(rt_device *d, int validate)
{
    d->lib = dlopen("libvulkan.so.1", RTLD_NOW | RTLD_LOCAL);
    if (!d->lib) {
        const char *e = dlerror();
        rs_error("vk: cannot load libvulkan.so.1: %s", e ? e : "unknown error");
        return RS_ERR;
    }
    void *sym = dlsym(d->lib, "vkGetInstanceProcAddr");
    if (!sym) {
        rs_error("vk: libvulkan.so.1: vkGetInstanceProcAddr not found");
        return RS_ERR;
    }
    memcpy(&d->vkGetInstanceProcAddr, &sym, sizeof sym);
#define X(name) d->name = (PFN_##name)d->vkGetInstanceProcAddr(VK_NULL_HANDLE, #name);
    VK_GLOBAL_FNS(X)
#undef X
    if (!d->vkCreateInstance || !d->vkEnumerateInstanceLayerProperties ||
        !d->vkEnumerateInstanceExtensionProperties) {
        rs_error("vk: libvulkan.so.1: global entry points missing");
        return RS_ERR;
    }
    uint32_t loader_version = VK_API_VERSION_1_0;
    PFN_vkEnumerateInstanceVersion eiv = (PFN_vkEnumerateInstanceVersion)d->vkGetInstanceProcAddr(
        VK_NULL_HANDLE, "vkEnumerateInstanceVersion");
    if (eiv && eiv(&loader_version) != VK_SUCCESS)
        loader_version = VK_API_VERSION_1_0;
    if (loader_version < VK_API_VERSION_1_1) {
        rs_error("vk: loader supports Vulkan %u.%u, want 1.1", VK_API_VERSION_MAJOR(loader_version),
                 VK_API_VERSION_MINOR(loader_version));
        return RS_ERR;
    }

    const char *layers[1], *exts[1];
    uint32_t n_layers = 0, n_exts = 0;
    VkDebugUtilsMessengerCreateInfoEXT mci = {
        .sType = VK_STRUCTURE_TYPE_DEBUG_UTILS_MESSENGER_CREATE_INFO_EXT,
        .messageSeverity =
            VK_DEBUG_UTILS_MESSAGE_SEVERITY_WARNING_BIT_EXT | VK_DEBUG_UTILS_MESSAGE_SEVERITY_ERROR_BIT_EXT,
        .messageType = VK_DEBUG_UTILS_MESSAGE_TYPE_GENERAL_BIT_EXT |
                       VK_DEBUG_UTILS_MESSAGE_TYPE_VALIDATION_BIT_EXT |
                       VK_DEBUG_UTILS_MESSAGE_TYPE_PERFORMANCE_BIT_EXT,
        .pfnUserCallback = debug_cb,
        .pUserData = d,
    };
    if (validate) {
        const char *vl = "VK_LAYER_KHRONOS_validation";
        if (!has_layer(d, vl)) {
            rs_error("vk: --validate: layer %s is not installed (Debian: vulkan-validationlayers)", vl);
            return RS_ERR;
        }
        if (!has_instance_ext(d, NULL, VK_EXT_DEBUG_UTILS_EXTENSION_NAME) &&
            !has_instance_ext(d, vl, VK_EXT_DEBUG_UTILS_EXTENSION_NAME)) {
            rs_error("vk: --validate: instance extension %s is not available",
                     VK_EXT_DEBUG_UTILS_EXTENSION_NAME);
            return RS_ERR;
        }
        layers[n_layers++] = vl;
        exts[n_exts++] = VK_EXT_DEBUG_UTILS_EXTENSION_NAME;
    }
    VkApplicationInfo app = {
        .sType = VK_STRUCTURE_TYPE_APPLICATION_INFO,
        .pApplicationName = "rsmc",
        .applicationVersion = VK_MAKE_API_VERSION(0, 0, 1, 0),
        .pEngineName = "rsmc",
        .engineVersion = VK_MAKE_API_VERSION(0, 0, 1, 0),
        .apiVersion = loader_version >= VK_API_VERSION_1_2 ? VK_API_VERSION_1_2 : VK_API_VERSION_1_1,
    };
    d->inst_api = app.apiVersion;
    VkInstanceCreateInfo ici = {
        .sType = VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO,
        .pNext = validate ? &mci : NULL,
        .pApplicationInfo = &app,
        .enabledLayerCount = n_layers,
        .ppEnabledLayerNames = layers,
        .enabledExtensionCount = n_exts,
        .ppEnabledExtensionNames = exts,
    };
    VkResult r = d->vkCreateInstance(&ici, NULL, &d->inst);
    if (r == VK_ERROR_INCOMPATIBLE_DRIVER) {
        d->inst = VK_NULL_HANDLE;
        rs_error("vk: no Vulkan device");
        return RS_ERR;
    }
    if (r != VK_SUCCESS) {
        d->inst = VK_NULL_HANDLE;
        return rt_vk_fail(d, "", "vkCreateInstance", r);
    }
    if (load_instance_fns(d))
        return RS_ERR;
    if (validate) {
        d->vkCreateDebugUtilsMessengerEXT = (PFN_vkCreateDebugUtilsMessengerEXT)d->vkGetInstanceProcAddr(
            d->inst, "vkCreateDebugUtilsMessengerEXT");
        d->vkDestroyDebugUtilsMessengerEXT = (PFN_vkDestroyDebugUtilsMessengerEXT)d->vkGetInstanceProcAddr(
            d->inst, "vkDestroyDebugUtilsMessengerEXT");
        if (!d->vkCreateDebugUtilsMessengerEXT || !d->vkDestroyDebugUtilsMessengerEXT) {
            rs_error("vk: --validate: vkCreateDebugUtilsMessengerEXT not found");
            return RS_ERR;
        }
        VK_TRY(d, "", d->vkCreateDebugUtilsMessengerEXT(d->inst, &mci, NULL, &d->messenger));
    }
    return rt_vk_check_valid(d);
}

static int pick_device(rt_device *d)
{
    uint32_t n = 0;
    VkResult r = d->vkEnumeratePhysicalDevices(d->inst, &n, NULL);
    if (r != VK_SUCCESS && r != VK_INCOMPLETE)
        return rt_vk_fail(d, "", "vkEnumeratePhysicalDevices", r);
    if (n == 0) {
        rs_error("vk: no Vulkan device");
        return RS_ERR;
    }
    VkPhysicalDevice *pds = rs_calloc(n, sizeof *pds);
    r = d->vkEnumeratePhysicalDevices(d->inst, &n, pds);
    if (r != VK_SUCCESS && r != VK_INCOMPLETE) {
        free(pds);
        return rt_vk_fail(d, "", "vkEnumeratePhysicalDevices", r);
    }
    /* The first usable CPU device (lavapipe) wins; else the first usable one. */
    int best = -1, best_cpu = 0;
    uint32_t best_q = 0;
    for (uint32_t i = 0; i < n; i++) {
        VkPhysicalDeviceProperties pp;
        d->vkGetPhysicalDeviceProperties(pds[i], &pp);
        if (pp.apiVersion < VK_API_VERSION_1_1)
            continue;
        uint32_t nq = 0;
        d->vkGetPhysicalDeviceQueueFamilyProperties(pds[i], &nq, NULL);
        VkQueueFamilyProperties *qp = rs_calloc(nq ? nq : 1, sizeof *qp);
        d->vkGetPhysicalDeviceQueueFamilyProperties(pds[i], &nq, qp);
        int q = -1;
        for (uint32_t k = 0; k < nq && q < 0; k++)
            if ((qp[k].queueFlags & VK_QUEUE_GRAPHICS_BIT) && qp[k].queueCount > 0)
                q = (int)k;
        uint32_t tsb = q >= 0 ? qp[q].timestampValidBits : 0;
        free(qp);
        if (q < 0)
            continue;
        int cpu = pp.deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU;
        if (best < 0 || (cpu && !best_cpu)) {
            best = (int)i;
            best_cpu = cpu;
            best_q = (uint32_t)q;
            d->ts_valid_bits = tsb;
        }
    }
    if (best < 0) {
        free(pds);
        rs_error("vk: no Vulkan device");
        return RS_ERR;
    }
    d->phys = pds[best];
    d->qfam = best_q;
    free(pds);
    d->vkGetPhysicalDeviceProperties(d->phys, &d->props);
    d->vkGetPhysicalDeviceMemoryProperties(d->phys, &d->memprops);

    /* Driver name/info: core in 1.2, VK_KHR_driver_properties before. */
    d->driver_name[0] = d->driver_info[0] = '\0';
    if (d->props.apiVersion >= VK_API_VERSION_1_2 || has_device_ext(d, d->phys, "VK_KHR_driver_properties")) {
        VkPhysicalDeviceDriverProperties dp = {.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_DRIVER_PROPERTIES};
        VkPhysicalDeviceProperties2 p2 = {.sType = VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2,
                                          .pNext = &dp};
        d->vkGetPhysicalDeviceProperties2(d->phys, &p2);
        snprintf(d->driver_name, sizeof d->driver_name, "%s", dp.driverName);
        snprintf(d->driver_info, sizeof d->driver_info, "%s", dp.driverInfo);
    }

    float prio = 1.0f;
    VkDeviceQueueCreateInfo qci = {
        .sType = VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO,
        .queueFamilyIndex = d->qfam,
        .queueCount = 1,
        .pQueuePriorities = &prio,
    };
    VkDeviceCreateInfo dci = {
        .sType = VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO,
        .queueCreateInfoCount = 1,
        .pQueueCreateInfos = &qci,
    };
    VK_TRY(d, "", d->vkCreateDevice(d->phys, &dci, NULL, &d->dev));
    if (load_device_fns(d)) {
        /* destroy() must not call a missing entry point: drop the device here */
        if (d->vkDestroyDevice)
            d->vkDestroyDevice(d->dev, NULL);
        d->dev = VK_NULL_HANDLE;
        return RS_ERR;
    }
    d->vkGetDeviceQueue(d->dev, d->qfam, 0, &d->queue);
    dl_iterate_phdr(pin_cb, NULL);
    return rt_vk_check_valid(d);
}

/* ---- memory, buffers, images ------------------------------------------------ */

static int find_memory(rt_device *d, uint32_t bits, VkMemoryPropertyFlags want, VkMemoryPropertyFlags prefer)
{
    for (int pass = 0; pass < 2; pass++) {
        VkMemoryPropertyFlags need = pass == 0 ? want | prefer : want;
        for (uint32_t i = 0; i < d->memprops.memoryTypeCount; i++)
            if ((bits & (1u << i)) && (d->memprops.memoryTypes[i].propertyFlags & need) == need)
                return (int)i;
    }
    return -1;
}

static int alloc_memory(rt_device *d, const char *ctx, VkMemoryRequirements req, VkMemoryPropertyFlags want,
                        VkMemoryPropertyFlags prefer, VkDeviceMemory *out)
{
    int type = find_memory(d, req.memoryTypeBits, want, prefer);
    if (type < 0) {
        rs_error("vk: %sno memory type with flags 0x%x for bits 0x%x", ctx, (unsigned)want,
                 (unsigned)req.memoryTypeBits);
        return RS_ERR;
    }
    VkMemoryAllocateInfo ai = {
        .sType = VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO,
        .allocationSize = req.size,
        .memoryTypeIndex = (uint32_t)type,
    };
    VK_TRY(d, ctx, d->vkAllocateMemory(d->dev, &ai, NULL, out));
    return RS_OK;
}

/* A host-visible, coherent, persistently mapped buffer. */
static int buffer_create(rt_device *d, const char *ctx, VkDeviceSize size, VkBufferUsageFlags usage,
                         VkMemoryPropertyFlags prefer, vk_buffer *b)
{
    VkBufferCreateInfo bi = {
        .sType = VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO,
        .size = size,
        .usage = usage,
        .sharingMode = VK_SHARING_MODE_EXCLUSIVE,
    };
    VK_TRY(d, ctx, d->vkCreateBuffer(d->dev, &bi, NULL, &b->buf));
    VkMemoryRequirements req;
    d->vkGetBufferMemoryRequirements(d->dev, b->buf, &req);
    if (alloc_memory(d, ctx, req, VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT,
                     prefer, &b->mem))
        return RS_ERR;
    VK_TRY(d, ctx, d->vkBindBufferMemory(d->dev, b->buf, b->mem, 0));
    VK_TRY(d, ctx, d->vkMapMemory(d->dev, b->mem, 0, VK_WHOLE_SIZE, 0, &b->map));
    b->size = size;
    return RS_OK;
}

static void buffer_destroy(rt_device *d, vk_buffer *b)
{
    if (b->map)
        d->vkUnmapMemory(d->dev, b->mem);
    if (b->buf)
        d->vkDestroyBuffer(d->dev, b->buf, NULL);
    if (b->mem)
        d->vkFreeMemory(d->dev, b->mem, NULL);
    memset(b, 0, sizeof *b);
}

static int image_create(rt_device *d, const char *ctx, uint32_t w, uint32_t h, uint32_t levels, VkFormat fmt,
                        VkImageUsageFlags usage, VkImageAspectFlags aspect, vk_image *im)
{
    VkImageCreateInfo ii = {
        .sType = VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO,
        .imageType = VK_IMAGE_TYPE_2D,
        .format = fmt,
        .extent = {w, h, 1},
        .mipLevels = levels,
        .arrayLayers = 1,
        .samples = VK_SAMPLE_COUNT_1_BIT,
        .tiling = VK_IMAGE_TILING_OPTIMAL,
        .usage = usage,
        .sharingMode = VK_SHARING_MODE_EXCLUSIVE,
        .initialLayout = VK_IMAGE_LAYOUT_UNDEFINED,
    };
    VK_TRY(d, ctx, d->vkCreateImage(d->dev, &ii, NULL, &im->img));
    VkMemoryRequirements req;
    d->vkGetImageMemoryRequirements(d->dev, im->img, &req);
    if (alloc_memory(d, ctx, req, 0, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT, &im->mem))
        return RS_ERR;
    VK_TRY(d, ctx, d->vkBindImageMemory(d->dev, im->img, im->mem, 0));
    VkImageViewCreateInfo vi = {
        .sType = VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO,
        .image = im->img,
        .viewType = VK_IMAGE_VIEW_TYPE_2D,
        .format = fmt,
        .subresourceRange = {aspect, 0, levels, 0, 1},
    };
    VK_TRY(d, ctx, d->vkCreateImageView(d->dev, &vi, NULL, &im->view));
    im->fmt = fmt;
    im->aspect = aspect;
    im->w = w;
    im->h = h;
    im->levels = levels;
    return RS_OK;
}

static void image_destroy(rt_device *d, vk_image *im)
{
    if (im->view)
        d->vkDestroyImageView(d->dev, im->view, NULL);
    if (im->img)
        d->vkDestroyImage(d->dev, im->img, NULL);
    if (im->mem)
        d->vkFreeMemory(d->dev, im->mem, NULL);
    memset(im, 0, sizeof *im);
}

void rt_vk_barrier(rt_device *d, VkCommandBuffer cb, const vk_image *im, VkImageLayout from, VkImageLayout to,
                   VkPipelineStageFlags ss, VkAccessFlags sa, VkPipelineStageFlags ds, VkAccessFlags da)
{
    VkImageMemoryBarrier b = {
        .sType = VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER,
        .srcAccessMask = sa,
        .dstAccessMask = da,
        .oldLayout = from,
        .newLayout = to,
        .srcQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED,
        .dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED,
        .image = im->img,
        .subresourceRange = {im->aspect, 0, im->levels, 0, 1},
    };
    d->vkCmdPipelineBarrier(cb, ss, ds, 0, 0, NULL, 0, NULL, 1, &b);
}

/* One-shot work on the transfer command buffer: begin, (caller records), end. */
int rt_vk_oneshot_begin(rt_device *d, const char *ctx)
{
    VK_TRY(d, ctx, d->vkResetCommandBuffer(d->xcmd, 0));
    VkCommandBufferBeginInfo bi = {
        .sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO,
        .flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT,
    };
    VK_TRY(d, ctx, d->vkBeginCommandBuffer(d->xcmd, &bi));
    return RS_OK;
}

int rt_vk_submit_wait(rt_device *d, VkCommandBuffer cb, const char *ctx)
{
    VkSubmitInfo si = {
        .sType = VK_STRUCTURE_TYPE_SUBMIT_INFO,
        .commandBufferCount = 1,
        .pCommandBuffers = &cb,
    };
    VK_TRY(d, ctx, d->vkQueueSubmit(d->queue, 1, &si, d->fence));
    VK_TRY(d, ctx, d->vkWaitForFences(d->dev, 1, &d->fence, VK_TRUE, UINT64_MAX));
    VK_TRY(d, ctx, d->vkResetFences(d->dev, 1, &d->fence));
    return rt_vk_check_valid(d);
}

int rt_vk_oneshot_end(rt_device *d, const char *ctx)
{
    VK_TRY(d, ctx, d->vkEndCommandBuffer(d->xcmd));
    return rt_vk_submit_wait(d, d->xcmd, ctx);
}

/* ---- formats ----------------------------------------------------------------- */

static VkFormat vk_format(rt_format f)
{
    switch (f) {
    case RT_FMT_RGBA32F:
        return VK_FORMAT_R32G32B32A32_SFLOAT;
    case RT_FMT_RGBA16F:
        return VK_FORMAT_R16G16B16A16_SFLOAT;
    case RT_FMT_R32F:
        return VK_FORMAT_R32_SFLOAT;
    case RT_FMT_R16F:
        return VK_FORMAT_R16_SFLOAT;
    case RT_FMT_D32F:
        return VK_FORMAT_D32_SFLOAT;
    case RT_FMT_RGBA8:
        return VK_FORMAT_R8G8B8A8_UNORM;
    default:
        return VK_FORMAT_UNDEFINED;
    }
}

/* Bytes per texel in the Vulkan image (and in the staging buffer). */
static size_t vk_texel_bytes(rt_format f)
{
    return (size_t)rt_format_bytes(f);
}

VkImageLayout rt_vk_rest_layout(rt_format f)
{
    return rt_format_is_depth(f) ? VK_IMAGE_LAYOUT_DEPTH_STENCIL_READ_ONLY_OPTIMAL
                                 : VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL;
}

static int check_format(rt_device *d, rt_format f)
{
    VkFormatProperties fp;
    d->vkGetPhysicalDeviceFormatProperties(d->phys, vk_format(f), &fp);
    VkFormatFeatureFlags need = VK_FORMAT_FEATURE_SAMPLED_IMAGE_BIT | VK_FORMAT_FEATURE_TRANSFER_SRC_BIT |
                                VK_FORMAT_FEATURE_TRANSFER_DST_BIT |
                                (rt_format_is_depth(f) ? VK_FORMAT_FEATURE_DEPTH_STENCIL_ATTACHMENT_BIT
                                                       : VK_FORMAT_FEATURE_COLOR_ATTACHMENT_BIT);
    if ((fp.optimalTilingFeatures & need) != need) {
        rs_error("vk: format %s: device lacks features 0x%x (has 0x%x)", rt_format_name(f), (unsigned)need,
                 (unsigned)fp.optimalTilingFeatures);
        return RS_ERR;
    }
    return RS_OK;
}

/* ---- scene resources ----------------------------------------------------------- */

static int upload_texture(rt_device *d, const rs_texture *tx, vk_image *im, const char *ctx)
{
    int levels = tx->levels < 1 ? 1 : tx->levels > 16 ? 16 : tx->levels;
    VkDeviceSize total = 0;
    for (int l = 0; l < levels; l++)
        total += (VkDeviceSize)tx->w[l] * (VkDeviceSize)tx->h[l] * 4u;
    if (image_create(d, ctx, (uint32_t)tx->w[0], (uint32_t)tx->h[0], (uint32_t)levels,
                     VK_FORMAT_R8G8B8A8_SRGB, VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT,
                     VK_IMAGE_ASPECT_COLOR_BIT, im))
        return RS_ERR;
    vk_buffer st = {0};
    int rc = buffer_create(d, ctx, total, VK_BUFFER_USAGE_TRANSFER_SRC_BIT, 0, &st);
    VkBufferImageCopy regions[16];
    VkDeviceSize off = 0;
    for (int l = 0; l < levels && rc == RS_OK; l++) {
        size_t n = (size_t)tx->w[l] * (size_t)tx->h[l] * 4u;
        memcpy((unsigned char *)st.map + off, tx->pixels[l], n);
        regions[l] = (VkBufferImageCopy){
            .bufferOffset = off,
            .imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, (uint32_t)l, 0, 1},
            .imageExtent = {(uint32_t)tx->w[l], (uint32_t)tx->h[l], 1},
        };
        off += n;
    }
    if (rc == RS_OK)
        rc = rt_vk_oneshot_begin(d, ctx);
    if (rc == RS_OK) {
        rt_vk_barrier(d, d->xcmd, im, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                      VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, 0, VK_PIPELINE_STAGE_TRANSFER_BIT,
                      VK_ACCESS_TRANSFER_WRITE_BIT);
        d->vkCmdCopyBufferToImage(d->xcmd, st.buf, im->img, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                                  (uint32_t)levels, regions);
        rt_vk_barrier(d, d->xcmd, im, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                      VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL, VK_PIPELINE_STAGE_TRANSFER_BIT,
                      VK_ACCESS_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_FRAGMENT_SHADER_BIT,
                      VK_ACCESS_SHADER_READ_BIT);
        rc = rt_vk_oneshot_end(d, ctx);
    }
    buffer_destroy(d, &st);
    return rc;
}

static int make_scene_resources(rt_device *d)
{
    const rs_scene *s = d->scene;
    const char *ctx = "scene: ";

    if (s->n_verts > 0 && s->n_indices > 0) {
        VkDeviceSize vb = (VkDeviceSize)s->n_verts * sizeof(rs_vertex);
        VkDeviceSize ib = (VkDeviceSize)s->n_indices * sizeof(uint32_t);
        if (buffer_create(d, ctx, vb, VK_BUFFER_USAGE_VERTEX_BUFFER_BIT, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT,
                          &d->vbo) ||
            buffer_create(d, ctx, ib, VK_BUFFER_USAGE_INDEX_BUFFER_BIT, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT,
                          &d->ibo))
            return RS_ERR;
        memcpy(d->vbo.map, s->verts, (size_t)vb);
        memcpy(d->ibo.map, s->indices, (size_t)ib);
    }

    /* Materials, plus GL's grey default slot for draws without a valid
     * material. On Vulkan the Material block is a push-constant block
     * (templates/common.glsl): each draw pushes its 48 bytes, because
     * lavapipe pays about 1 ms per vkCmdBindDescriptorSets at 512 x 512
     * (docs/PERF.md §5), so sets are only rebound when the texture changes. */
    d->n_mat_slots = s->n_mats + 1;
    d->mat_data = rs_calloc((size_t)d->n_mat_slots, sizeof *d->mat_data);
    for (int i = 0; i < d->n_mat_slots; i++)
        rt_material_ubo_fill(s, i, &d->mat_data[i]);

    if (buffer_create(d, ctx, sizeof(rs_frame_ubo), VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT,
                      VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT, &d->frame_ubo))
        return RS_ERR;
    memset(d->frame_ubo.map, 0, sizeof(rs_frame_ubo));
    if (d->m->params_blob && d->m->params_blob_size > 0) {
        if (buffer_create(d, ctx, d->m->params_blob_size, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT,
                          VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT, &d->params))
            return RS_ERR;
        memcpy(d->params.map, d->m->params_blob, d->m->params_blob_size);
    }

    d->n_tex = s->n_texs;
    d->tex = rs_calloc((size_t)(s->n_texs > 0 ? s->n_texs : 1), sizeof *d->tex);
    int max_levels = 1;
    for (int t = 0; t < s->n_texs; t++) {
        char c[160];
        snprintf(c, sizeof c, "texture '%s': ", rs_basename(s->texs[t].path));
        if (upload_texture(d, &s->texs[t], &d->tex[t], c))
            return RS_ERR;
        if (s->texs[t].levels > max_levels)
            max_levels = s->texs[t].levels;
    }
    static uint8_t white_px[4] = {255, 255, 255, 255};
    rs_texture white;
    memset(&white, 0, sizeof white);
    snprintf(white.path, sizeof white.path, "white");
    white.levels = 1;
    white.w[0] = white.h[0] = 1;
    white.pixels[0] = white_px;
    if (upload_texture(d, &white, &d->white, "white texture: "))
        return RS_ERR;

    VkSamplerCreateInfo si = {
        .sType = VK_STRUCTURE_TYPE_SAMPLER_CREATE_INFO,
        .magFilter = VK_FILTER_LINEAR,
        .minFilter = VK_FILTER_LINEAR,
        .mipmapMode = VK_SAMPLER_MIPMAP_MODE_LINEAR,
        .addressModeU = VK_SAMPLER_ADDRESS_MODE_REPEAT,
        .addressModeV = VK_SAMPLER_ADDRESS_MODE_REPEAT,
        .addressModeW = VK_SAMPLER_ADDRESS_MODE_REPEAT,
        .maxLod = (float)max_levels,
    };
    VK_TRY(d, "", d->vkCreateSampler(d->dev, &si, NULL, &d->smp_albedo));
    si.magFilter = si.minFilter = VK_FILTER_NEAREST;
    si.mipmapMode = VK_SAMPLER_MIPMAP_MODE_NEAREST;
    si.addressModeU = si.addressModeV = si.addressModeW = VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
    si.maxLod = 0.0f;
    VK_TRY(d, "", d->vkCreateSampler(d->dev, &si, NULL, &d->smp_input));
    return rt_vk_check_valid(d);
}

/* ---- create / destroy ----------------------------------------------------------- */

/* A validation message while tearing down (an object we forgot, a wrong
 * destroy order) cannot fail the run any more; it is printed as a warning,
 * which the CLI tests treat as a failure (stderr must stay empty). */
static void warn_teardown(rt_device *d)
{
    if (d->vmsg_set && rs_error_count() == 0) /* after an error line: stay at one line */
        rs_warn("vk: validation during destroy: %s", d->vmsg);
    d->vmsg_set = 0;
}

static void vk_destroy(rt_device *d)
{
    if (!d)
        return;
    d->vmsg_set = 0; /* anything earlier was reported by the call that saw it */
    if (d->dev) {
        d->vkDeviceWaitIdle(d->dev);
        for (int i = 0; i < RT_MAX_PASSES; i++)
            rt_vk_pass_deinit(d, &d->pass[i]);
        if (d->dpool)
            d->vkDestroyDescriptorPool(d->dev, d->dpool, NULL);
        if (d->smp_albedo)
            d->vkDestroySampler(d->dev, d->smp_albedo, NULL);
        if (d->smp_input)
            d->vkDestroySampler(d->dev, d->smp_input, NULL);
        for (int t = 0; t < d->n_tex; t++)
            image_destroy(d, &d->tex[t]);
        image_destroy(d, &d->white);
        buffer_destroy(d, &d->vbo);
        buffer_destroy(d, &d->ibo);
        free(d->mat_data);
        d->mat_data = NULL;
        buffer_destroy(d, &d->frame_ubo);
        buffer_destroy(d, &d->params);
        buffer_destroy(d, &d->staging);
        if (d->qpool)
            d->vkDestroyQueryPool(d->dev, d->qpool, NULL);
        if (d->fence)
            d->vkDestroyFence(d->dev, d->fence, NULL);
        if (d->cpool)
            d->vkDestroyCommandPool(d->dev, d->cpool, NULL);
        d->vkDestroyDevice(d->dev, NULL);
    }
    free(d->tex);
    free(d->set_store);
    warn_teardown(d);
    if (d->messenger && d->vkDestroyDebugUtilsMessengerEXT)
        d->vkDestroyDebugUtilsMessengerEXT(d->inst, d->messenger, NULL);
    if (d->inst && d->vkDestroyInstance)
        d->vkDestroyInstance(d->inst, NULL); /* the pNext messenger still reports here */
    warn_teardown(d);
    if (d->lib)
        dlclose(d->lib);
    free(d);
}

void rt_vk_image_destroy(rt_device *d, vk_image *im)
{
    image_destroy(d, im);
}

int rt_vk_image_create(rt_device *d, const char *ctx, uint32_t w, uint32_t h, rt_format f, vk_image *im)
{
    int depth = rt_format_is_depth(f);
    VkImageUsageFlags usage =
        VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT |
        (depth ? VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT : VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT);
    return image_create(d, ctx, w, h, 1, vk_format(f), usage,
                        depth ? VK_IMAGE_ASPECT_DEPTH_BIT : VK_IMAGE_ASPECT_COLOR_BIT, im);
}

VkFormat rt_vk_format(rt_format f)
{
    return vk_format(f);
}

static int vk_create(const rt_backend_desc *desc, rt_device **out)
{
    *out = NULL;
    const rt_manifest *m = desc->manifest;
    if (!m || !desc->scene || desc->width < 1 || desc->height < 1 || desc->rsm_size < 1 || m->n_passes < 1 ||
        m->n_passes > RT_MAX_PASSES) {
        rs_error("vk: bad backend description (size %dx%d, rsm %d, %d passes)", desc->width, desc->height,
                 desc->rsm_size, m ? m->n_passes : 0);
        return RS_ERR;
    }
    rt_device *d = rs_calloc(1, sizeof *d);
    d->m = m;
    d->scene = desc->scene;
    d->width = desc->width;
    d->height = desc->height;
    d->rsm_size = desc->rsm_size;
    /* RSMC_VK_VALIDATE=1 validates every device of the process (test suites
     * that do not pass --validate themselves). */
    const char *ev = getenv("RSMC_VK_VALIDATE");
    d->validate = desc->validate || (ev && *ev && strcmp(ev, "0") != 0);
    d->recorded_first = -1;

    if (open_instance(d, d->validate) || pick_device(d))
        goto fail;
    int maxdim = (int)d->props.limits.maxImageDimension2D;
    if (d->width > maxdim || d->height > maxdim) {
        int bad_w = d->width > maxdim;
        rs_error("%s: %s=%d: beyond the driver's limit %d (vk maxImageDimension2D)",
                 desc->origin ? desc->origin : "vk", bad_w ? "width" : "height", bad_w ? d->width : d->height,
                 maxdim);
        goto fail;
    }
    if (d->rsm_size > maxdim) {
        rs_error("%s/manifest.json: rsm.size=%d: beyond the driver's limit %d (vk maxImageDimension2D)",
                 m->dir, d->rsm_size, maxdim);
        goto fail;
    }
    for (int f = 0; f < RT_FMT_COUNT; f++)
        if (check_format(d, (rt_format)f))
            goto fail;
    VkFormatProperties srgb;
    d->vkGetPhysicalDeviceFormatProperties(d->phys, VK_FORMAT_R8G8B8A8_SRGB, &srgb);
    VkFormatFeatureFlags srgb_need = VK_FORMAT_FEATURE_SAMPLED_IMAGE_BIT |
                                     VK_FORMAT_FEATURE_SAMPLED_IMAGE_FILTER_LINEAR_BIT |
                                     VK_FORMAT_FEATURE_TRANSFER_DST_BIT;
    if ((srgb.optimalTilingFeatures & srgb_need) != srgb_need) {
        rs_error("vk: format R8G8B8A8_SRGB (albedo textures): device lacks features 0x%x (has 0x%x)",
                 (unsigned)srgb_need, (unsigned)srgb.optimalTilingFeatures);
        goto fail;
    }

    VkCommandPoolCreateInfo cpi = {
        .sType = VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO,
        .flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT,
        .queueFamilyIndex = d->qfam,
    };
    VkResult r = d->vkCreateCommandPool(d->dev, &cpi, NULL, &d->cpool);
    if (r != VK_SUCCESS) {
        rt_vk_fail(d, "", "vkCreateCommandPool", r);
        goto fail;
    }
    VkCommandBuffer cbs[2];
    VkCommandBufferAllocateInfo cai = {
        .sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO,
        .commandPool = d->cpool,
        .level = VK_COMMAND_BUFFER_LEVEL_PRIMARY,
        .commandBufferCount = 2,
    };
    r = d->vkAllocateCommandBuffers(d->dev, &cai, cbs);
    if (r != VK_SUCCESS) {
        rt_vk_fail(d, "", "vkAllocateCommandBuffers", r);
        goto fail;
    }
    d->cmd = cbs[0];
    d->xcmd = cbs[1];
    VkFenceCreateInfo fci = {.sType = VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
    r = d->vkCreateFence(d->dev, &fci, NULL, &d->fence);
    if (r != VK_SUCCESS) {
        rt_vk_fail(d, "", "vkCreateFence", r);
        goto fail;
    }
    if (d->ts_valid_bits > 0) {
        VkQueryPoolCreateInfo qi = {
            .sType = VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO,
            .queryType = VK_QUERY_TYPE_TIMESTAMP,
            .queryCount = 2u * (uint32_t)m->n_passes,
        };
        r = d->vkCreateQueryPool(d->dev, &qi, NULL, &d->qpool);
        if (r != VK_SUCCESS) {
            rt_vk_fail(d, "", "vkCreateQueryPool", r);
            goto fail;
        }
    } else {
        rs_log("vk: queue family %u has timestampValidBits = 0: pass times are reported as 0", d->qfam);
    }

    if (make_scene_resources(d) || rt_vk_make_passes(d))
        goto fail;

    /* Staging for read()/upload(): one buffer of the largest attachment. */
    VkDeviceSize stage = 0;
    for (int i = 0; i < m->n_passes; i++) {
        const rt_pass_desc *p = &m->passes[i];
        for (int a = 0; a < p->n_outputs; a++) {
            VkDeviceSize n = (VkDeviceSize)d->pass[i].w * (VkDeviceSize)d->pass[i].h *
                             (VkDeviceSize)vk_texel_bytes(p->outputs[a].format);
            if (n > stage)
                stage = n;
        }
    }
    if (buffer_create(d, "staging: ", stage > 0 ? stage : 16,
                      VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT,
                      VK_MEMORY_PROPERTY_HOST_CACHED_BIT, &d->staging))
        goto fail;
    if (rt_vk_check_valid(d))
        goto fail;
    *out = d;
    return RS_OK;
fail:
    vk_destroy(d);
    return RS_ERR;
}

/* ---- read / upload ------------------------------------------------------------- */

/* Which pass attachment, checked; sets *pass_out, *fmt. */
static int lookup_att(rt_device *d, int pass, int att, const char *what, rt_format *fmt, vk_image **im)
{
    if (pass < 0 || pass >= d->m->n_passes || att < 0 || att >= d->m->passes[pass].n_outputs) {
        rs_error("vk: %s: no attachment %d of pass %d", what, att, pass);
        return RS_ERR;
    }
    *fmt = d->m->passes[pass].outputs[att].format;
    *im = &d->pass[pass].att[att];
    return RS_OK;
}

#define ALL_WRITE_STAGES                                                                                     \
    (VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT | VK_PIPELINE_STAGE_EARLY_FRAGMENT_TESTS_BIT |            \
     VK_PIPELINE_STAGE_LATE_FRAGMENT_TESTS_BIT | VK_PIPELINE_STAGE_FRAGMENT_SHADER_BIT |                     \
     VK_PIPELINE_STAGE_TRANSFER_BIT)
#define ALL_WRITES                                                                                           \
    (VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT | VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT |                   \
     VK_ACCESS_TRANSFER_WRITE_BIT)

static int vk_read(rt_device *d, int pass, int att, float *dst)
{
    rt_format f;
    vk_image *im;
    if (lookup_att(d, pass, att, "read", &f, &im))
        return RS_ERR;
    char ctx[96];
    snprintf(ctx, sizeof ctx, "pass '%s': read '%s': ", d->m->passes[pass].name,
             d->m->passes[pass].outputs[att].name);
    VkImageLayout rest = rt_vk_rest_layout(f);
    if (rt_vk_oneshot_begin(d, ctx))
        return RS_ERR;
    rt_vk_barrier(d, d->xcmd, im, rest, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, ALL_WRITE_STAGES, ALL_WRITES,
                  VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_READ_BIT);
    VkBufferImageCopy reg = {
        .imageSubresource = {im->aspect, 0, 0, 1},
        .imageExtent = {im->w, im->h, 1},
    };
    d->vkCmdCopyImageToBuffer(d->xcmd, im->img, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, d->staging.buf, 1,
                              &reg);
    rt_vk_barrier(d, d->xcmd, im, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, rest, VK_PIPELINE_STAGE_TRANSFER_BIT,
                  0, VK_PIPELINE_STAGE_FRAGMENT_SHADER_BIT, 0);
    VkBufferMemoryBarrier bb = {
        .sType = VK_STRUCTURE_TYPE_BUFFER_MEMORY_BARRIER,
        .srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT,
        .dstAccessMask = VK_ACCESS_HOST_READ_BIT,
        .srcQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED,
        .dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED,
        .buffer = d->staging.buf,
        .size = VK_WHOLE_SIZE,
    };
    d->vkCmdPipelineBarrier(d->xcmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0, 0, NULL,
                            1, &bb, 0, NULL);
    if (rt_vk_oneshot_end(d, ctx))
        return RS_ERR;
    size_t n = (size_t)im->w * im->h * (size_t)rt_format_channels(f);
    if (rt_format_channel_bytes(f) == 2) {
        const uint16_t *h = d->staging.map;
        for (size_t i = 0; i < n; i++)
            dst[i] = rs_half_to_float(h[i]);
    } else if (rt_format_channel_bytes(f) == 1) {
        const uint8_t *u = d->staging.map; /* unorm: k / 255, as GL reads it back */
        for (size_t i = 0; i < n; i++)
            dst[i] = (float)u[i] / 255.0f;
    } else {
        memcpy(dst, d->staging.map, n * sizeof(float));
    }
    return RS_OK;
}

static int vk_upload(rt_device *d, int pass, int att, const float *data)
{
    rt_format f;
    vk_image *im;
    if (lookup_att(d, pass, att, "upload", &f, &im))
        return RS_ERR;
    char ctx[96];
    snprintf(ctx, sizeof ctx, "pass '%s': upload '%s': ", d->m->passes[pass].name,
             d->m->passes[pass].outputs[att].name);
    size_t n = (size_t)im->w * im->h * (size_t)rt_format_channels(f);
    if (rt_format_channel_bytes(f) == 2) {
        uint16_t *h = d->staging.map;
        for (size_t i = 0; i < n; i++)
            h[i] = rs_float_to_half(data[i]);
    } else if (rt_format_channel_bytes(f) == 1) {
        uint8_t *u = d->staging.map; /* round to nearest, clamped to [0, 1] */
        for (size_t i = 0; i < n; i++) {
            float x = data[i] != data[i] ? 0.0f : data[i] < 0 ? 0.0f : data[i] > 1 ? 1.0f : data[i];
            u[i] = (uint8_t)(x * 255.0f + 0.5f);
        }
    } else {
        memcpy(d->staging.map, data, n * sizeof(float));
    }
    VkImageLayout rest = rt_vk_rest_layout(f);
    if (rt_vk_oneshot_begin(d, ctx))
        return RS_ERR;
    rt_vk_barrier(d, d->xcmd, im, rest, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, ALL_WRITE_STAGES, ALL_WRITES,
                  VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT);
    VkBufferImageCopy reg = {
        .imageSubresource = {im->aspect, 0, 0, 1},
        .imageExtent = {im->w, im->h, 1},
    };
    d->vkCmdCopyBufferToImage(d->xcmd, d->staging.buf, im->img, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1,
                              &reg);
    rt_vk_barrier(d, d->xcmd, im, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, rest, VK_PIPELINE_STAGE_TRANSFER_BIT,
                  VK_ACCESS_TRANSFER_WRITE_BIT, VK_PIPELINE_STAGE_FRAGMENT_SHADER_BIT,
                  VK_ACCESS_SHADER_READ_BIT);
    return rt_vk_oneshot_end(d, ctx);
}

/* ---- render ------------------------------------------------------------------- */

static int vk_render(rt_device *d, const rs_frame_ubo *frame, int first_pass, double *pass_ms)
{
    const rt_manifest *m = d->m;
    if (first_pass < 0 || first_pass >= m->n_passes) {
        rs_error("vk: render: first pass %d, want 0..%d", first_pass, m->n_passes - 1);
        return RS_ERR;
    }
    memcpy(d->frame_ubo.map, frame, sizeof *frame);
    if (d->recorded_first != first_pass) {
        d->recorded_first = -1;
        if (rt_vk_record(d, first_pass))
            return RS_ERR;
        d->recorded_first = first_pass;
    }
    if (rt_vk_submit_wait(d, d->cmd, "render: "))
        return RS_ERR;
    if (!pass_ms)
        return RS_OK;
    for (int i = first_pass; i < m->n_passes; i++)
        pass_ms[i] = 0.0;
    if (!d->qpool)
        return RS_OK;
    uint64_t ts[2 * RT_MAX_PASSES];
    uint32_t q0 = 2u * (uint32_t)first_pass, nq = 2u * (uint32_t)(m->n_passes - first_pass);
    VK_TRY(d, "render: ",
           d->vkGetQueryPoolResults(d->dev, d->qpool, q0, nq, nq * sizeof(uint64_t), ts + q0,
                                    sizeof(uint64_t), VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT));
    uint64_t mask = d->ts_valid_bits >= 64 ? ~0ull : (1ull << d->ts_valid_bits) - 1;
    for (int i = first_pass; i < m->n_passes; i++) {
        uint64_t t0 = ts[2 * i] & mask, t1 = ts[2 * i + 1] & mask;
        uint64_t dt = (t1 - t0) & mask;
        pass_ms[i] = (double)dt * (double)d->props.limits.timestampPeriod / 1e6;
    }
    return rt_vk_check_valid(d);
}

static void vk_info(rt_device *d, rt_device_info *out)
{
    memset(out, 0, sizeof *out);
    snprintf(out->api, sizeof out->api, "Vulkan");
    snprintf(out->vendor, sizeof out->vendor, "0x%x", (unsigned)d->props.vendorID);
    snprintf(out->renderer, sizeof out->renderer, "%s", d->props.deviceName);
    uint32_t v = d->props.apiVersion;
    snprintf(out->version, sizeof out->version, "%u.%u.%u", VK_API_VERSION_MAJOR(v), VK_API_VERSION_MINOR(v),
             VK_API_VERSION_PATCH(v));
    snprintf(out->driver_name, sizeof out->driver_name, "%s", d->driver_name);
    snprintf(out->driver_info, sizeof out->driver_info, "%s", d->driver_info);
    out->max_texture_size = (int)d->props.limits.maxImageDimension2D;
}

const rt_backend rt_vk_backend = {
    .name = "vk",
    .create = vk_create,
    .render = vk_render,
    .upload = vk_upload,
    .read = vk_read,
    .info = vk_info,
    .destroy = vk_destroy,
};
