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
 * Three layers, each including only those below it (docs/DESIGN.md):
 *   vk.c        this file: the rt_backend glue — create/destroy, scene
 *               resources, read/upload, render, info
 *   vk_pass.c   attachments, render passes, pipelines, descriptor sets and
 *               the recorded command buffer (vk_pass.h)
 *   vk_device.c loading, instance/device, memory, buffers, images, barriers,
 *               one-shot commands, formats, errors; vk_device.h holds the
 *               shared struct
 *
 * Layout discipline: between operations every colour attachment rests in
 * SHADER_READ_ONLY_OPTIMAL and every depth attachment in
 * DEPTH_STENCIL_READ_ONLY_OPTIMAL (the render passes' final layouts and the
 * layouts the descriptors name). read()/upload() move an image to a transfer
 * layout and back. The viewport is (0, 0, w, h) with no y flip, so image
 * row 0 holds NDC y = -1, the memory order of backend.h, same as GL.
 */
#define VK_NO_PROTOTYPES
#include <vulkan/vulkan.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "backend.h"
#include "util.h"
#include "vk_device.h"
#include "vk_pass.h"

/* ---- scene resources ----------------------------------------------------------- */

static int make_scene_resources(rt_device *d)
{
    const rs_scene *s = d->scene;
    const char *ctx = "scene: ";

    if (s->n_verts > 0 && s->n_indices > 0) {
        VkDeviceSize vb = (VkDeviceSize)s->n_verts * sizeof(rs_vertex);
        VkDeviceSize ib = (VkDeviceSize)s->n_indices * sizeof(uint32_t);
        if (rt_vk_buffer_create(d, ctx, vb, VK_BUFFER_USAGE_VERTEX_BUFFER_BIT,
                                VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT, &d->vbo) ||
            rt_vk_buffer_create(d, ctx, ib, VK_BUFFER_USAGE_INDEX_BUFFER_BIT,
                                VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT, &d->ibo))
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

    if (rt_vk_buffer_create(d, ctx, sizeof(rs_frame_ubo), VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT,
                            VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT, &d->frame_ubo))
        return RS_ERR;
    memset(d->frame_ubo.map, 0, sizeof(rs_frame_ubo));
    if (d->m->params_blob && d->m->params_blob_size > 0) {
        if (rt_vk_buffer_create(d, ctx, d->m->params_blob_size, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT,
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
        if (rt_vk_texture_upload(d, &s->texs[t], &d->tex[t], c))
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
    if (rt_vk_texture_upload(d, &white, &d->white, "white texture: "))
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
            rt_vk_image_destroy(d, &d->tex[t]);
        rt_vk_image_destroy(d, &d->white);
        rt_vk_buffer_destroy(d, &d->vbo);
        rt_vk_buffer_destroy(d, &d->ibo);
        free(d->mat_data);
        d->mat_data = NULL;
        rt_vk_buffer_destroy(d, &d->frame_ubo);
        rt_vk_buffer_destroy(d, &d->params);
        rt_vk_buffer_destroy(d, &d->staging);
    }
    free(d->tex);
    free(d->set_store);
    rt_vk_device_close(d);
    free(d);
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

    if (rt_vk_device_open(d))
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
    if (rt_vk_check_formats(d) || rt_vk_commands_init(d, m->n_passes))
        goto fail;

    if (make_scene_resources(d) || rt_vk_make_passes(d))
        goto fail;

    /* Staging for read()/upload(): one buffer of the largest attachment. */
    VkDeviceSize stage = 0;
    for (int i = 0; i < m->n_passes; i++) {
        const rt_pass_desc *p = &m->passes[i];
        for (int a = 0; a < p->n_outputs; a++) {
            VkDeviceSize n = (VkDeviceSize)d->pass[i].w * (VkDeviceSize)d->pass[i].h *
                             (VkDeviceSize)rt_vk_texel_bytes(p->outputs[a].format);
            if (n > stage)
                stage = n;
        }
    }
    if (rt_vk_buffer_create(d, "staging: ", stage > 0 ? stage : 16,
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
