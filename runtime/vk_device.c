/* vk_device.c — the lower half of the Vulkan backend (see vk_device.h):
 * loading libvulkan and its entry points, instance and device, memory,
 * buffers, images, barriers, one-shot commands, formats and the error line.
 * It knows nothing of passes or of the backend interface: vk_pass.c builds
 * on it, and vk.c (the rt_backend) on both.
 */
#define _GNU_SOURCE /* dl_iterate_phdr, RTLD_NODELETE */
#define VK_NO_PROTOTYPES
#include <vulkan/vulkan.h>

#include <dlfcn.h>
#include <link.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "util.h"
#include "vk_device.h"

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
int rt_vk_buffer_create(rt_device *d, const char *ctx, VkDeviceSize size, VkBufferUsageFlags usage,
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

void rt_vk_buffer_destroy(rt_device *d, vk_buffer *b)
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

void rt_vk_image_destroy(rt_device *d, vk_image *im)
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

VkFormat rt_vk_format(rt_format f)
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
size_t rt_vk_texel_bytes(rt_format f)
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
    d->vkGetPhysicalDeviceFormatProperties(d->phys, rt_vk_format(f), &fp);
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

/* Every attachment format, plus the albedo textures' sRGB format. */
int rt_vk_check_formats(rt_device *d)
{
    for (int f = 0; f < RT_FMT_COUNT; f++)
        if (check_format(d, (rt_format)f))
            return RS_ERR;
    VkFormatProperties srgb;
    d->vkGetPhysicalDeviceFormatProperties(d->phys, VK_FORMAT_R8G8B8A8_SRGB, &srgb);
    VkFormatFeatureFlags srgb_need = VK_FORMAT_FEATURE_SAMPLED_IMAGE_BIT |
                                     VK_FORMAT_FEATURE_SAMPLED_IMAGE_FILTER_LINEAR_BIT |
                                     VK_FORMAT_FEATURE_TRANSFER_DST_BIT;
    if ((srgb.optimalTilingFeatures & srgb_need) != srgb_need) {
        rs_error("vk: format R8G8B8A8_SRGB (albedo textures): device lacks features 0x%x (has 0x%x)",
                 (unsigned)srgb_need, (unsigned)srgb.optimalTilingFeatures);
        return RS_ERR;
    }
    return RS_OK;
}

/* ---- attachments and textures ---- */

int rt_vk_image_create(rt_device *d, const char *ctx, uint32_t w, uint32_t h, rt_format f, vk_image *im)
{
    int depth = rt_format_is_depth(f);
    VkImageUsageFlags usage =
        VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT |
        (depth ? VK_IMAGE_USAGE_DEPTH_STENCIL_ATTACHMENT_BIT : VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT);
    return image_create(d, ctx, w, h, 1, rt_vk_format(f), usage,
                        depth ? VK_IMAGE_ASPECT_DEPTH_BIT : VK_IMAGE_ASPECT_COLOR_BIT, im);
}

int rt_vk_texture_upload(rt_device *d, const rs_texture *tx, vk_image *im, const char *ctx)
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
    int rc = rt_vk_buffer_create(d, ctx, total, VK_BUFFER_USAGE_TRANSFER_SRC_BIT, 0, &st);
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
    rt_vk_buffer_destroy(d, &st);
    return rc;
}

/* ---- open / close ------------------------------------------------------------- */

int rt_vk_device_open(rt_device *d)
{
    if (open_instance(d, d->validate) || pick_device(d))
        return RS_ERR;
    return RS_OK;
}

/* The command pool with the frame's and the transfer command buffer, the
 * fence, and the timestamp pool (two queries per pass). */
int rt_vk_commands_init(rt_device *d, int n_passes)
{
    VkCommandPoolCreateInfo cpi = {
        .sType = VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO,
        .flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT,
        .queueFamilyIndex = d->qfam,
    };
    VK_TRY(d, "", d->vkCreateCommandPool(d->dev, &cpi, NULL, &d->cpool));
    VkCommandBuffer cbs[2];
    VkCommandBufferAllocateInfo cai = {
        .sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO,
        .commandPool = d->cpool,
        .level = VK_COMMAND_BUFFER_LEVEL_PRIMARY,
        .commandBufferCount = 2,
    };
    VK_TRY(d, "", d->vkAllocateCommandBuffers(d->dev, &cai, cbs));
    d->cmd = cbs[0];
    d->xcmd = cbs[1];
    VkFenceCreateInfo fci = {.sType = VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
    VK_TRY(d, "", d->vkCreateFence(d->dev, &fci, NULL, &d->fence));
    if (d->ts_valid_bits == 0) {
        rs_log("vk: queue family %u has timestampValidBits = 0: pass times are reported as 0", d->qfam);
        return RS_OK;
    }
    VkQueryPoolCreateInfo qi = {
        .sType = VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO,
        .queryType = VK_QUERY_TYPE_TIMESTAMP,
        .queryCount = 2u * (uint32_t)n_passes,
    };
    VK_TRY(d, "", d->vkCreateQueryPool(d->dev, &qi, NULL, &d->qpool));
    return RS_OK;
}

/* A validation message while tearing down (an object we forgot, a wrong
 * destroy order) cannot fail the run any more; it is printed as a warning,
 * which the CLI tests treat as a failure (stderr must stay empty). */
static void warn_teardown(rt_device *d)
{
    if (d->vmsg_set && rs_error_count() == 0) /* after an error line: stay at one line */
        rs_warn("vk: validation during destroy: %s", d->vmsg);
    d->vmsg_set = 0;
}

void rt_vk_device_close(rt_device *d)
{
    if (d->dev) {
        if (d->qpool)
            d->vkDestroyQueryPool(d->dev, d->qpool, NULL);
        if (d->fence)
            d->vkDestroyFence(d->dev, d->fence, NULL);
        if (d->cpool)
            d->vkDestroyCommandPool(d->dev, d->cpool, NULL);
        d->vkDestroyDevice(d->dev, NULL);
        d->dev = VK_NULL_HANDLE;
    }
    warn_teardown(d);
    if (d->messenger && d->vkDestroyDebugUtilsMessengerEXT)
        d->vkDestroyDebugUtilsMessengerEXT(d->inst, d->messenger, NULL);
    if (d->inst && d->vkDestroyInstance)
        d->vkDestroyInstance(d->inst, NULL); /* the pNext messenger still reports here */
    warn_teardown(d);
    if (d->lib)
        dlclose(d->lib);
    d->lib = NULL;
}
