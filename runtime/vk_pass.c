/* vk_pass.c — the Vulkan backend's passes: attachments, render passes,
 * pipelines, descriptor sets, and the frame's command buffer. Everything a
 * pass needs comes from the manifest (rt_pass_desc); nothing here knows the
 * five passes by name.
 *
 * Synchronisation: each render pass has two external dependencies. The one
 * into subpass 0 waits for earlier attachment writes, transfers and
 * fragment-shader reads of the same images (the previous frame, read(),
 * upload()); the one out of it makes the attachment writes visible to later
 * passes' fragment shaders and to transfers (the readback copy). The final
 * layouts are the resting layouts (rt_vk_rest_layout) the descriptors name. */
#define VK_NO_PROTOTYPES
#include <vulkan/vulkan.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "spirv_check.h"
#include "util.h"
#include "vk_pass.h"

/* Locations of the vertex shader's Input variables (bit i = location i),
 * from the SPIR-V: only those attributes are declared, so the validation
 * layer sees no unconsumed vertex attribute. */
static unsigned spv_input_locations(const uint32_t *w, size_t n)
{
    if (!w || n < 5 || w[0] != 0x07230203u)
        return 0x7u;
    uint32_t bound = w[3];
    if (bound == 0 || bound > (1u << 22))
        return 0x7u;
    int32_t *loc = rs_malloc(bound * sizeof *loc);
    uint8_t *input = rs_calloc(bound, 1);
    for (uint32_t i = 0; i < bound; i++)
        loc[i] = -1;
    for (size_t i = 5; i < n;) {
        uint32_t op = w[i] & 0xffffu, wc = w[i] >> 16;
        if (wc == 0 || i + wc > n)
            break;
        if (op == 71 /* OpDecorate */ && wc >= 4 && w[i + 2] == 30 /* Location */ && w[i + 1] < bound)
            loc[w[i + 1]] = (int32_t)w[i + 3];
        if (op == 59 /* OpVariable */ && wc >= 4 && w[i + 3] == 1 /* Input */ && w[i + 2] < bound)
            input[w[i + 2]] = 1;
        i += wc;
    }
    unsigned mask = 0;
    for (uint32_t i = 0; i < bound; i++)
        if (input[i] && loc[i] >= 0 && loc[i] < 32)
            mask |= 1u << loc[i];
    free(loc);
    free(input);
    return mask;
}

/* Word offset of the first instruction that overruns the module, 0 if the
 * module is well formed at the instruction level. Drivers and the
 * validation layer may read past the end of a truncated module. */
static size_t spv_overrun(const uint32_t *w, size_t n)
{
    size_t i = 5;
    while (i < n) {
        uint32_t wc = w[i] >> 16;
        if (wc == 0 || i + wc > n)
            return i;
        i += wc;
    }
    return 0;
}

static int make_module(rt_device *d, const char *ctx, const char *stage, const rt_stage_code *c,
                       VkShaderModule *out)
{
    if (!c->spv_vk || c->spv_vk_words < 5) {
        rs_error("vk: %s%s shader: the manifest has no Vulkan SPIR-V", ctx, stage);
        return RS_ERR;
    }
    size_t bad = c->spv_vk[0] == 0x07230203u ? spv_overrun(c->spv_vk, c->spv_vk_words) : 0;
    if (c->spv_vk[0] != 0x07230203u || bad) {
        rs_error("vk: %s%s shader: malformed SPIR-V (%s %zu of %zu words)", ctx, stage,
                 bad ? "instruction overruns the module at word" : "bad magic number, word", bad,
                 c->spv_vk_words);
        return RS_ERR;
    }
    /* invalid SPIR-V is undefined behaviour for vkCreateShaderModule (lavapipe
     * can fail the pipeline with VK_ERROR_UNKNOWN or crash): validate first */
    char *msg = NULL;
    if (rs_spirv_validate(RS_SPV_VULKAN_1_1, c->spv_vk, c->spv_vk_words, &msg) != RS_OK) {
        rs_error("vk: %s%s shader: invalid SPIR-V: %.400s", ctx, stage, msg ? msg : "validation failed");
        free(msg);
        return RS_ERR;
    }
    free(msg);
    VkShaderModuleCreateInfo ci = {
        .sType = VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO,
        .codeSize = c->spv_vk_words * sizeof(uint32_t),
        .pCode = c->spv_vk,
    };
    VK_TRY(d, ctx, d->vkCreateShaderModule(d->dev, &ci, NULL, out));
    return RS_OK;
}

void rt_vk_pass_deinit(rt_device *d, vk_pass *p)
{
    if (p->pipe)
        d->vkDestroyPipeline(d->dev, p->pipe, NULL);
    if (p->layout)
        d->vkDestroyPipelineLayout(d->dev, p->layout, NULL);
    if (p->dsl)
        d->vkDestroyDescriptorSetLayout(d->dev, p->dsl, NULL);
    if (p->fb)
        d->vkDestroyFramebuffer(d->dev, p->fb, NULL);
    if (p->rp)
        d->vkDestroyRenderPass(d->dev, p->rp, NULL);
    for (int a = 0; a < RT_MAX_ATTACHMENTS; a++)
        rt_vk_image_destroy(d, &p->att[a]);
    memset(p, 0, sizeof *p);
}

static int is_scene(const rt_pass_desc *p)
{
    return p->draw != RT_DRAW_FULLSCREEN;
}
static int uses_material(const rt_pass_desc *p)
{
    return is_scene(p) && p->uses_material;
}

static int make_render_pass(rt_device *d, const char *ctx, int pi)
{
    const rt_pass_desc *p = &d->m->passes[pi];
    vk_pass *vp = &d->pass[pi];
    VkAttachmentDescription ad[RT_MAX_ATTACHMENTS];
    VkAttachmentReference color[RT_MAX_ATTACHMENTS], depth = {0};
    VkImageView views[RT_MAX_ATTACHMENTS];
    uint32_t n_color = 0;
    int has_depth = 0;
    for (int a = 0; a < p->n_outputs; a++) {
        rt_format f = p->outputs[a].format;
        int dep = rt_format_is_depth(f);
        ad[a] = (VkAttachmentDescription){
            .format = rt_vk_format(f),
            .samples = VK_SAMPLE_COUNT_1_BIT,
            .loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR,
            .storeOp = VK_ATTACHMENT_STORE_OP_STORE,
            .stencilLoadOp = VK_ATTACHMENT_LOAD_OP_DONT_CARE,
            .stencilStoreOp = VK_ATTACHMENT_STORE_OP_DONT_CARE,
            .initialLayout = VK_IMAGE_LAYOUT_UNDEFINED,
            .finalLayout = rt_vk_rest_layout(f),
        };
        views[a] = vp->att[a].view;
        if (dep) {
            if (has_depth) {
                rs_error("vk: %stwo depth attachments", ctx);
                return RS_ERR;
            }
            has_depth = 1;
            depth = (VkAttachmentReference){(uint32_t)a, VK_IMAGE_LAYOUT_DEPTH_STENCIL_ATTACHMENT_OPTIMAL};
        } else {
            color[n_color++] = (VkAttachmentReference){(uint32_t)a, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL};
        }
    }
    vp->n_color = (int)n_color;
    vp->has_depth = has_depth;
    VkSubpassDescription sub = {
        .pipelineBindPoint = VK_PIPELINE_BIND_POINT_GRAPHICS,
        .colorAttachmentCount = n_color,
        .pColorAttachments = n_color ? color : NULL,
        .pDepthStencilAttachment = has_depth ? &depth : NULL,
    };
    const VkPipelineStageFlags att_stages = VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT |
                                            VK_PIPELINE_STAGE_EARLY_FRAGMENT_TESTS_BIT |
                                            VK_PIPELINE_STAGE_LATE_FRAGMENT_TESTS_BIT;
    const VkAccessFlags att_writes =
        VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT | VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_WRITE_BIT;
    VkSubpassDependency dep[2] = {
        {
            .srcSubpass = VK_SUBPASS_EXTERNAL,
            .dstSubpass = 0,
            .srcStageMask =
                att_stages | VK_PIPELINE_STAGE_FRAGMENT_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT,
            .srcAccessMask = att_writes | VK_ACCESS_TRANSFER_WRITE_BIT,
            .dstStageMask = att_stages | VK_PIPELINE_STAGE_FRAGMENT_SHADER_BIT,
            .dstAccessMask = att_writes | VK_ACCESS_COLOR_ATTACHMENT_READ_BIT |
                             VK_ACCESS_DEPTH_STENCIL_ATTACHMENT_READ_BIT | VK_ACCESS_SHADER_READ_BIT,
        },
        {
            .srcSubpass = 0,
            .dstSubpass = VK_SUBPASS_EXTERNAL,
            .srcStageMask = att_stages,
            .srcAccessMask = att_writes,
            .dstStageMask = VK_PIPELINE_STAGE_FRAGMENT_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT,
            .dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_TRANSFER_READ_BIT,
        },
    };
    VkRenderPassCreateInfo rci = {
        .sType = VK_STRUCTURE_TYPE_RENDER_PASS_CREATE_INFO,
        .attachmentCount = (uint32_t)p->n_outputs,
        .pAttachments = ad,
        .subpassCount = 1,
        .pSubpasses = &sub,
        .dependencyCount = 2,
        .pDependencies = dep,
    };
    VK_TRY(d, ctx, d->vkCreateRenderPass(d->dev, &rci, NULL, &vp->rp));
    VkFramebufferCreateInfo fci = {
        .sType = VK_STRUCTURE_TYPE_FRAMEBUFFER_CREATE_INFO,
        .renderPass = vp->rp,
        .attachmentCount = (uint32_t)p->n_outputs,
        .pAttachments = views,
        .width = vp->w,
        .height = vp->h,
        .layers = 1,
    };
    VK_TRY(d, ctx, d->vkCreateFramebuffer(d->dev, &fci, NULL, &vp->fb));
    return RS_OK;
}

/* The Material block of the scene passes: a push-constant block on Vulkan. */
static const VkPushConstantRange material_range = {VK_SHADER_STAGE_FRAGMENT_BIT, 0, sizeof(rs_material_ubo)};

static int make_layout(rt_device *d, const char *ctx, int pi)
{
    const rt_pass_desc *p = &d->m->passes[pi];
    vk_pass *vp = &d->pass[pi];
    VkDescriptorSetLayoutBinding b[4 + RT_MAX_INPUTS];
    uint32_t n = 0;
    const VkShaderStageFlags st = VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT;
    b[n++] = (VkDescriptorSetLayoutBinding){RS_BINDING_FRAME, VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, 1, st, NULL};
    if (uses_material(p)) {
        b[n++] = (VkDescriptorSetLayoutBinding){RS_BINDING_ALBEDO, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER,
                                                1, VK_SHADER_STAGE_FRAGMENT_BIT, NULL};
    }
    if (p->uses_params)
        b[n++] =
            (VkDescriptorSetLayoutBinding){RS_BINDING_PARAMS, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, st, NULL};
    for (int k = 0; k < p->n_inputs; k++)
        b[n++] = (VkDescriptorSetLayoutBinding){(uint32_t)p->inputs[k].binding,
                                                VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1,
                                                VK_SHADER_STAGE_FRAGMENT_BIT, NULL};
    VkDescriptorSetLayoutCreateInfo li = {
        .sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO,
        .bindingCount = n,
        .pBindings = b,
    };
    VK_TRY(d, ctx, d->vkCreateDescriptorSetLayout(d->dev, &li, NULL, &vp->dsl));
    VkPipelineLayoutCreateInfo pli = {
        .sType = VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO,
        .setLayoutCount = 1,
        .pSetLayouts = &vp->dsl,
        .pushConstantRangeCount = uses_material(p) ? 1u : 0u,
        .pPushConstantRanges = &material_range,
    };
    VK_TRY(d, ctx, d->vkCreatePipelineLayout(d->dev, &pli, NULL, &vp->layout));
    return RS_OK;
}

/* A stage's specialization (spec-mode manifests): the manifest's constants
 * that its module declares, 4 bytes each (VkBool32 for bools). Lives in
 * the caller's frame until vkCreateGraphicsPipelines. */
typedef struct stage_spec {
    VkSpecializationMapEntry map[RT_MAX_CONSTANTS];
    uint32_t ids[RT_MAX_CONSTANTS], values[RT_MAX_CONSTANTS];
    VkSpecializationInfo info;
} stage_spec;

/* NULL when the module declares none of the constants (baked, dynamic). */
static const VkSpecializationInfo *stage_spec_info(const rt_manifest *m, const rt_stage_code *c,
                                                   stage_spec *s)
{
    int n = rt_spec_for_module(m, c->spv_vk, c->spv_vk_words, s->ids, s->values);
    if (n == 0)
        return NULL;
    for (int i = 0; i < n; i++)
        s->map[i] = (VkSpecializationMapEntry){s->ids[i], (uint32_t)(i * sizeof(uint32_t)), sizeof(uint32_t)};
    s->info = (VkSpecializationInfo){(uint32_t)n, s->map, (size_t)n * sizeof(uint32_t), s->values};
    return &s->info;
}

static int make_pipeline(rt_device *d, const char *ctx, int pi)
{
    const rt_pass_desc *p = &d->m->passes[pi];
    vk_pass *vp = &d->pass[pi];
    VkShaderModule vs = VK_NULL_HANDLE, fs = VK_NULL_HANDLE;
    if (make_module(d, ctx, "vertex", &p->vert, &vs) || make_module(d, ctx, "fragment", &p->frag, &fs)) {
        if (vs)
            d->vkDestroyShaderModule(d->dev, vs, NULL);
        return RS_ERR;
    }
    stage_spec spec[2];
    VkPipelineShaderStageCreateInfo stages[2] = {
        {.sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO,
         .stage = VK_SHADER_STAGE_VERTEX_BIT,
         .module = vs,
         .pName = "main",
         .pSpecializationInfo = stage_spec_info(d->m, &p->vert, &spec[0])},
        {.sType = VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO,
         .stage = VK_SHADER_STAGE_FRAGMENT_BIT,
         .module = fs,
         .pName = "main",
         .pSpecializationInfo = stage_spec_info(d->m, &p->frag, &spec[1])},
    };
    VkVertexInputBindingDescription vb = {0, sizeof(rs_vertex), VK_VERTEX_INPUT_RATE_VERTEX};
    const VkVertexInputAttributeDescription all_attrs[3] = {
        {0, 0, VK_FORMAT_R32G32B32_SFLOAT, offsetof(rs_vertex, pos)},
        {1, 0, VK_FORMAT_R32G32B32_SFLOAT, offsetof(rs_vertex, normal)},
        {2, 0, VK_FORMAT_R32G32_SFLOAT, offsetof(rs_vertex, uv)},
    };
    VkVertexInputAttributeDescription attrs[3];
    uint32_t n_attrs = 0;
    if (is_scene(p)) {
        unsigned used = spv_input_locations(p->vert.spv_vk, p->vert.spv_vk_words);
        for (int a = 0; a < 3; a++)
            if (used & (1u << a))
                attrs[n_attrs++] = all_attrs[a];
    }
    VkPipelineVertexInputStateCreateInfo vi = {
        .sType = VK_STRUCTURE_TYPE_PIPELINE_VERTEX_INPUT_STATE_CREATE_INFO,
        .vertexBindingDescriptionCount = is_scene(p) ? 1 : 0,
        .pVertexBindingDescriptions = is_scene(p) ? &vb : NULL,
        .vertexAttributeDescriptionCount = n_attrs,
        .pVertexAttributeDescriptions = n_attrs ? attrs : NULL,
    };
    VkPipelineInputAssemblyStateCreateInfo ia = {
        .sType = VK_STRUCTURE_TYPE_PIPELINE_INPUT_ASSEMBLY_STATE_CREATE_INFO,
        .topology = VK_PRIMITIVE_TOPOLOGY_TRIANGLE_LIST,
    };
    /* No y flip (SPEC §1): NDC y = -1 lands on row 0, as on GL. */
    VkViewport vpt = {0.0f, 0.0f, (float)vp->w, (float)vp->h, 0.0f, 1.0f};
    VkRect2D sc = {{0, 0}, {vp->w, vp->h}};
    VkPipelineViewportStateCreateInfo vps = {
        .sType = VK_STRUCTURE_TYPE_PIPELINE_VIEWPORT_STATE_CREATE_INFO,
        .viewportCount = 1,
        .pViewports = &vpt,
        .scissorCount = 1,
        .pScissors = &sc,
    };
    /* Culling is off (DESIGN.md). Were it on: GL's CCW is Vulkan's CW here,
     * because window y runs the other way without a viewport flip. */
    VkPipelineRasterizationStateCreateInfo rs = {
        .sType = VK_STRUCTURE_TYPE_PIPELINE_RASTERIZATION_STATE_CREATE_INFO,
        .polygonMode = VK_POLYGON_MODE_FILL,
        .cullMode = VK_CULL_MODE_NONE,
        .frontFace = VK_FRONT_FACE_CLOCKWISE,
        .lineWidth = 1.0f,
    };
    VkPipelineMultisampleStateCreateInfo ms = {
        .sType = VK_STRUCTURE_TYPE_PIPELINE_MULTISAMPLE_STATE_CREATE_INFO,
        .rasterizationSamples = VK_SAMPLE_COUNT_1_BIT,
    };
    int depth_on = vp->has_depth && is_scene(p);
    VkPipelineDepthStencilStateCreateInfo ds = {
        .sType = VK_STRUCTURE_TYPE_PIPELINE_DEPTH_STENCIL_STATE_CREATE_INFO,
        .depthTestEnable = depth_on ? VK_TRUE : VK_FALSE,
        .depthWriteEnable = depth_on ? VK_TRUE : VK_FALSE,
        .depthCompareOp = VK_COMPARE_OP_LESS,
        .minDepthBounds = 0.0f,
        .maxDepthBounds = 1.0f,
    };
    VkPipelineColorBlendAttachmentState cba[RT_MAX_ATTACHMENTS];
    for (int a = 0; a < vp->n_color; a++)
        cba[a] = (VkPipelineColorBlendAttachmentState){
            .blendEnable = VK_FALSE,
            .colorWriteMask = VK_COLOR_COMPONENT_R_BIT | VK_COLOR_COMPONENT_G_BIT | VK_COLOR_COMPONENT_B_BIT |
                              VK_COLOR_COMPONENT_A_BIT,
        };
    VkPipelineColorBlendStateCreateInfo cb = {
        .sType = VK_STRUCTURE_TYPE_PIPELINE_COLOR_BLEND_STATE_CREATE_INFO,
        .attachmentCount = (uint32_t)vp->n_color,
        .pAttachments = vp->n_color ? cba : NULL,
    };
    VkGraphicsPipelineCreateInfo gci = {
        .sType = VK_STRUCTURE_TYPE_GRAPHICS_PIPELINE_CREATE_INFO,
        .stageCount = 2,
        .pStages = stages,
        .pVertexInputState = &vi,
        .pInputAssemblyState = &ia,
        .pViewportState = &vps,
        .pRasterizationState = &rs,
        .pMultisampleState = &ms,
        .pDepthStencilState = vp->has_depth ? &ds : NULL,
        .pColorBlendState = &cb,
        .layout = vp->layout,
        .renderPass = vp->rp,
        .subpass = 0,
    };
    VkResult r = d->vkCreateGraphicsPipelines(d->dev, VK_NULL_HANDLE, 1, &gci, NULL, &vp->pipe);
    d->vkDestroyShaderModule(d->dev, vs, NULL);
    d->vkDestroyShaderModule(d->dev, fs, NULL);
    if (r != VK_SUCCESS) {
        vp->pipe = VK_NULL_HANDLE;
        return rt_vk_fail(d, ctx, "vkCreateGraphicsPipelines", r);
    }
    return RS_OK;
}

/* Every attachment starts out holding its clear value, in its resting
 * layout, so a pass that reads one before it was rendered (render with
 * first_pass > 0 and no upload) reads defined data. */
static int clear_attachments(rt_device *d)
{
    if (rt_vk_oneshot_begin(d, "clear: "))
        return RS_ERR;
    for (int i = 0; i < d->m->n_passes; i++) {
        const rt_pass_desc *p = &d->m->passes[i];
        for (int a = 0; a < p->n_outputs; a++) {
            vk_image *im = &d->pass[i].att[a];
            rt_format f = p->outputs[a].format;
            rt_vk_barrier(d, d->xcmd, im, VK_IMAGE_LAYOUT_UNDEFINED, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL,
                          VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, 0, VK_PIPELINE_STAGE_TRANSFER_BIT,
                          VK_ACCESS_TRANSFER_WRITE_BIT);
            VkImageSubresourceRange range = {im->aspect, 0, 1, 0, 1};
            if (rt_format_is_depth(f)) {
                VkClearDepthStencilValue v = {p->outputs[a].clear[0], 0};
                d->vkCmdClearDepthStencilImage(d->xcmd, im->img, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, &v, 1,
                                               &range);
            } else {
                VkClearColorValue v;
                memcpy(v.float32, p->outputs[a].clear, sizeof v.float32);
                d->vkCmdClearColorImage(d->xcmd, im->img, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, &v, 1,
                                        &range);
            }
            rt_vk_barrier(d, d->xcmd, im, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, rt_vk_rest_layout(f),
                          VK_PIPELINE_STAGE_TRANSFER_BIT, VK_ACCESS_TRANSFER_WRITE_BIT,
                          VK_PIPELINE_STAGE_FRAGMENT_SHADER_BIT, VK_ACCESS_SHADER_READ_BIT);
        }
    }
    return rt_vk_oneshot_end(d, "clear: ");
}

static int make_sets(rt_device *d)
{
    const rt_manifest *m = d->m;
    uint32_t n_sets = 0, n_ubo = 0, n_img = 0, n_ssbo = 0;
    for (int i = 0; i < m->n_passes; i++) {
        const rt_pass_desc *p = &m->passes[i];
        uint32_t k = uses_material(p) ? (uint32_t)d->n_tex + 1u : 1u;
        d->pass[i].n_sets = (int)k;
        n_sets += k;
        n_ubo += k;
        n_img += k * ((uses_material(p) ? 1u : 0u) + (uint32_t)p->n_inputs);
        n_ssbo += p->uses_params ? k : 0;
    }
    VkDescriptorPoolSize sizes[4];
    uint32_t ns = 0;
    sizes[ns++] = (VkDescriptorPoolSize){VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, n_ubo};
    if (n_img)
        sizes[ns++] = (VkDescriptorPoolSize){VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, n_img};
    if (n_ssbo)
        sizes[ns++] = (VkDescriptorPoolSize){VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, n_ssbo};
    VkDescriptorPoolCreateInfo pci = {
        .sType = VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO,
        .maxSets = n_sets,
        .poolSizeCount = ns,
        .pPoolSizes = sizes,
    };
    VK_TRY(d, "", d->vkCreateDescriptorPool(d->dev, &pci, NULL, &d->dpool));
    d->set_store = rs_calloc(n_sets, sizeof *d->set_store);
    VkDescriptorSetLayout *layouts = rs_calloc(n_sets, sizeof *layouts);
    uint32_t at = 0;
    for (int i = 0; i < m->n_passes; i++) {
        d->pass[i].sets = d->set_store + at;
        for (int k = 0; k < d->pass[i].n_sets; k++)
            layouts[at++] = d->pass[i].dsl;
    }
    VkDescriptorSetAllocateInfo ai = {
        .sType = VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO,
        .descriptorPool = d->dpool,
        .descriptorSetCount = n_sets,
        .pSetLayouts = layouts,
    };
    VkResult r = d->vkAllocateDescriptorSets(d->dev, &ai, d->set_store);
    free(layouts);
    if (r != VK_SUCCESS)
        return rt_vk_fail(d, "", "vkAllocateDescriptorSets", r);

    for (int i = 0; i < m->n_passes; i++) {
        const rt_pass_desc *p = &m->passes[i];
        vk_pass *vp = &d->pass[i];
        for (int k = 0; k < vp->n_sets; k++) {
            VkWriteDescriptorSet w[4 + RT_MAX_INPUTS];
            VkDescriptorBufferInfo bi[3];
            VkDescriptorImageInfo ii[1 + RT_MAX_INPUTS];
            uint32_t nw = 0, nb = 0, nimg = 0;
            VkDescriptorSet set = vp->sets[k];
            bi[nb] = (VkDescriptorBufferInfo){d->frame_ubo.buf, 0, sizeof(rs_frame_ubo)};
            w[nw++] = (VkWriteDescriptorSet){.sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET,
                                             .dstSet = set,
                                             .dstBinding = RS_BINDING_FRAME,
                                             .descriptorCount = 1,
                                             .descriptorType = VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER,
                                             .pBufferInfo = &bi[nb++]};
            if (uses_material(p)) {
                const vk_image *t = k < d->n_tex ? &d->tex[k] : &d->white;
                ii[nimg] =
                    (VkDescriptorImageInfo){d->smp_albedo, t->view, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL};
                w[nw++] = (VkWriteDescriptorSet){.sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET,
                                                 .dstSet = set,
                                                 .dstBinding = RS_BINDING_ALBEDO,
                                                 .descriptorCount = 1,
                                                 .descriptorType = VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER,
                                                 .pImageInfo = &ii[nimg++]};
            }
            if (p->uses_params) {
                bi[nb] = (VkDescriptorBufferInfo){d->params.buf, 0, VK_WHOLE_SIZE};
                w[nw++] = (VkWriteDescriptorSet){.sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET,
                                                 .dstSet = set,
                                                 .dstBinding = RS_BINDING_PARAMS,
                                                 .descriptorCount = 1,
                                                 .descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER,
                                                 .pBufferInfo = &bi[nb++]};
            }
            for (int q = 0; q < p->n_inputs; q++) {
                const rt_input_desc *in = &p->inputs[q];
                rt_format f = m->passes[in->pass].outputs[in->attachment].format;
                ii[nimg] = (VkDescriptorImageInfo){d->smp_input, d->pass[in->pass].att[in->attachment].view,
                                                   rt_vk_rest_layout(f)};
                w[nw++] = (VkWriteDescriptorSet){.sType = VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET,
                                                 .dstSet = set,
                                                 .dstBinding = (uint32_t)in->binding,
                                                 .descriptorCount = 1,
                                                 .descriptorType = VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER,
                                                 .pImageInfo = &ii[nimg++]};
            }
            d->vkUpdateDescriptorSets(d->dev, nw, w, 0, NULL);
        }
    }
    return rt_vk_check_valid(d);
}

int rt_vk_make_passes(rt_device *d)
{
    const rt_manifest *m = d->m;
    char ctx[64];
    for (int i = 0; i < m->n_passes; i++) {
        const rt_pass_desc *p = &m->passes[i];
        vk_pass *vp = &d->pass[i];
        snprintf(ctx, sizeof ctx, "pass '%s': ", p->name);
        int pw, ph;
        rt_size_extent(p->size, d->width, d->height, d->rsm_size, &pw, &ph);
        vp->w = (uint32_t)pw;
        vp->h = (uint32_t)ph;
        if (p->n_outputs < 1 || p->n_outputs > RT_MAX_ATTACHMENTS || p->n_inputs < 0 ||
            p->n_inputs > RT_MAX_INPUTS) {
            rs_error("vk: %s%d outputs, %d inputs, want 1..%d, 0..%d", ctx, p->n_outputs, p->n_inputs,
                     RT_MAX_ATTACHMENTS, RT_MAX_INPUTS);
            return RS_ERR;
        }
        for (int k = 0; k < p->n_inputs; k++) {
            const rt_input_desc *in = &p->inputs[k];
            if (in->pass < 0 || in->pass >= i || in->attachment < 0 ||
                in->attachment >= m->passes[in->pass].n_outputs || in->binding < RS_BINDING_FIRST_INPUT) {
                rs_error("vk: %sinput '%s': pass %d attachment %d binding %d is not an earlier pass's output",
                         ctx, in->sampler, in->pass, in->attachment, in->binding);
                return RS_ERR;
            }
        }
        if (p->uses_params && !d->params.buf) {
            rs_error("vk: %suses_params, but the manifest has no params blob", ctx);
            return RS_ERR;
        }
        for (int a = 0; a < p->n_outputs; a++) {
            char c[128];
            snprintf(c, sizeof c, "pass '%s': attachment '%s': ", p->name, p->outputs[a].name);
            if (rt_vk_image_create(d, c, vp->w, vp->h, p->outputs[a].format, &vp->att[a]))
                return RS_ERR;
        }
        vp->n_att = p->n_outputs;
        if (make_render_pass(d, ctx, i) || make_layout(d, ctx, i) || make_pipeline(d, ctx, i))
            return RS_ERR;
        if (rt_vk_check_valid(d))
            return RS_ERR;
    }
    if (clear_attachments(d))
        return RS_ERR;
    return make_sets(d);
}

int rt_vk_record(rt_device *d, int first_pass)
{
    const rt_manifest *m = d->m;
    const rs_scene *s = d->scene;
    VkCommandBuffer cb = d->cmd;
    VK_TRY(d, "render: ", d->vkResetCommandBuffer(cb, 0));
    VkCommandBufferBeginInfo bi = {.sType = VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
    VK_TRY(d, "render: ", d->vkBeginCommandBuffer(cb, &bi));
    if (d->qpool)
        d->vkCmdResetQueryPool(cb, d->qpool, 2u * (uint32_t)first_pass,
                               2u * (uint32_t)(m->n_passes - first_pass));
    for (int i = first_pass; i < m->n_passes; i++) {
        const rt_pass_desc *p = &m->passes[i];
        vk_pass *vp = &d->pass[i];
        VkClearValue cv[RT_MAX_ATTACHMENTS];
        for (int a = 0; a < p->n_outputs; a++) {
            memset(&cv[a], 0, sizeof cv[a]);
            if (rt_format_is_depth(p->outputs[a].format))
                cv[a].depthStencil = (VkClearDepthStencilValue){p->outputs[a].clear[0], 0};
            else
                memcpy(cv[a].color.float32, p->outputs[a].clear, sizeof cv[a].color.float32);
        }
        if (d->qpool)
            d->vkCmdWriteTimestamp(cb, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, d->qpool, 2u * (uint32_t)i);
        VkRenderPassBeginInfo rbi = {
            .sType = VK_STRUCTURE_TYPE_RENDER_PASS_BEGIN_INFO,
            .renderPass = vp->rp,
            .framebuffer = vp->fb,
            .renderArea = {{0, 0}, {vp->w, vp->h}},
            .clearValueCount = (uint32_t)p->n_outputs,
            .pClearValues = cv,
        };
        d->vkCmdBeginRenderPass(cb, &rbi, VK_SUBPASS_CONTENTS_INLINE);
        d->vkCmdBindPipeline(cb, VK_PIPELINE_BIND_POINT_GRAPHICS, vp->pipe);
        if (!is_scene(p)) {
            d->vkCmdBindDescriptorSets(cb, VK_PIPELINE_BIND_POINT_GRAPHICS, vp->layout, 0, 1, &vp->sets[0], 0,
                                       NULL);
            d->vkCmdDraw(cb, 3, 1, 0, 0);
        } else if (d->vbo.buf && d->ibo.buf) {
            VkDeviceSize zero = 0;
            d->vkCmdBindVertexBuffers(cb, 0, 1, &d->vbo.buf, &zero);
            d->vkCmdBindIndexBuffer(cb, d->ibo.buf, 0, VK_INDEX_TYPE_UINT32);
            if (!uses_material(p))
                d->vkCmdBindDescriptorSets(cb, VK_PIPELINE_BIND_POINT_GRAPHICS, vp->layout, 0, 1,
                                           &vp->sets[0], 0, NULL);
            int bound = -1; /* the set bound now: rebinding costs lavapipe ~1 ms a draw */
            for (int k = 0; k < s->n_draws; k++) {
                const rs_draw *dr = &s->draws[k];
                if (dr->index_count == 0 || (uint64_t)dr->first_index + dr->index_count > s->n_indices)
                    continue;
                if (uses_material(p)) {
                    int mi = dr->material >= 0 && dr->material < s->n_mats ? dr->material : s->n_mats;
                    int t = mi < s->n_mats ? s->mats[mi].texture : -1;
                    int set = t >= 0 && t < d->n_tex ? t : d->n_tex;
                    if (set != bound) {
                        d->vkCmdBindDescriptorSets(cb, VK_PIPELINE_BIND_POINT_GRAPHICS, vp->layout, 0, 1,
                                                   &vp->sets[set], 0, NULL);
                        bound = set;
                    }
                    d->vkCmdPushConstants(cb, vp->layout, material_range.stageFlags, 0, material_range.size,
                                          &d->mat_data[mi]);
                }
                d->vkCmdDrawIndexed(cb, dr->index_count, 1, dr->first_index, 0, 0);
            }
        }
        d->vkCmdEndRenderPass(cb);
        if (d->qpool)
            d->vkCmdWriteTimestamp(cb, VK_PIPELINE_STAGE_BOTTOM_OF_PIPE_BIT, d->qpool, 2u * (uint32_t)i + 1u);
    }
    VK_TRY(d, "render: ", d->vkEndCommandBuffer(cb));
    return rt_vk_check_valid(d);
}
