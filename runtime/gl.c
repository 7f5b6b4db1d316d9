/* gl.c — OpenGL 4.5 core backends, headless through EGL's surfaceless
 * platform (Mesa llvmpipe): rt_gl_backend compiles the manifest's GLSL 4.50
 * sources, rt_glspirv_backend loads its GL SPIR-V (GL_ARB_gl_spirv).
 *
 * Everything (attachments, FBOs, programs, buffers, textures, queries) is
 * made in create(); render() only updates the Frame UBO and draws. GL's
 * native texture row order already has row 0 = NDC y -1 (memory order). */
#define GL_GLEXT_PROTOTYPES 1
#include <EGL/egl.h>
#include <EGL/eglext.h>
#include <GL/gl.h>
#include <GL/glext.h>

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "backend.h"
#include "spirv_check.h"
#include "util.h"

typedef struct gl_pass {
    GLuint fbo, prog;
    GLuint tex[RT_MAX_ATTACHMENTS];
    int w, h;
    GLuint query[2]; /* GL_TIMESTAMP before and after the pass */
} gl_pass;

struct rt_device {
    const char *bname; /* "gl" / "gl-spirv" */
    int spirv;
    int glsl410; /* sources without binding qualifiers: bind by name */
    EGLDisplay dpy;
    EGLContext ctx;
    const rt_manifest *m;
    const rs_scene *scene;
    int width, height, rsm_size;

    GLuint vao_scene, vao_empty, vbo, ibo;
    GLuint frame_ubo, mat_ubo, params_ssbo;
    GLsizeiptr mat_stride;
    int n_mat_slots; /* scene materials + one default */
    GLuint *albedo;  /* one per scene texture */
    int n_albedo;
    GLuint white;
    GLuint smp_albedo, smp_input;
    gl_pass pass[RT_MAX_PASSES];

    int debug_on;   /* the callback records messages */
    char err[1024]; /* first GL error message since the last check */
};

/* ---- errors ---------------------------------------------------------------- */

/* Turns a driver log into one line: newlines to spaces, no trailing blanks. */
static void one_line(char *s)
{
    for (char *q = s; *q; q++)
        if (*q == '\n' || *q == '\r' || *q == '\t')
            *q = ' ';
    size_t n = strlen(s);
    while (n > 0 && s[n - 1] == ' ')
        s[--n] = 0;
}

static void GLAPIENTRY debug_cb(GLenum source, GLenum type, GLuint id, GLenum severity, GLsizei length,
                                const GLchar *message, const void *user)
{
    rt_device *dev = (rt_device *)user;
    if (!dev->debug_on || dev->err[0])
        return;
    if (type != GL_DEBUG_TYPE_ERROR && severity != GL_DEBUG_SEVERITY_HIGH)
        return;
    snprintf(dev->err, sizeof dev->err, "%s", message);
    one_line(dev->err);
}

/* Checks the debug log and glGetError; WHAT names the pass or step. */
static int check_gl(rt_device *dev, const char *what)
{
    GLenum e = glGetError();
    if (dev->err[0]) {
        rs_error("%s: %s: GL error: %s", dev->bname, what, dev->err);
        dev->err[0] = 0;
        return RS_ERR;
    }
    if (e != GL_NO_ERROR) {
        rs_error("%s: %s: GL error: glGetError 0x%04x", dev->bname, what, e);
        return RS_ERR;
    }
    return RS_OK;
}

/* ---- formats --------------------------------------------------------------- */

static GLenum fmt_internal(rt_format f)
{
    switch (f) {
    case RT_FMT_RGBA32F:
        return GL_RGBA32F;
    case RT_FMT_RGBA16F:
        return GL_RGBA16F;
    case RT_FMT_R32F:
        return GL_R32F;
    case RT_FMT_R16F:
        return GL_R16F;
    case RT_FMT_D32F:
        return GL_DEPTH_COMPONENT32F;
    case RT_FMT_RGBA8:
        return GL_RGBA8;
    default:
        return 0;
    }
}

static GLenum fmt_client(rt_format f)
{
    if (rt_format_is_depth(f))
        return GL_DEPTH_COMPONENT;
    return rt_format_channels(f) == 1 ? GL_RED : GL_RGBA;
}

/* ---- programs -------------------------------------------------------------- */

static PFNGLSPECIALIZESHADERARBPROC p_specialize;

static GLuint compile_stage(rt_device *dev, const rt_pass_desc *p, GLenum type, const rt_stage_code *c,
                            const char *sname)
{
    GLuint sh = glCreateShader(type);
    if (dev->spirv) {
        if (!c->spv_gl || c->spv_gl_words == 0) {
            rs_error("%s: pass '%s': no GL SPIR-V for the %s shader in the manifest", dev->bname, p->name,
                     sname);
            glDeleteShader(sh);
            return 0;
        }
        /* Mesa does not validate GL SPIR-V (invalid modules are undefined
         * behaviour and can crash the linker), so validate first. */
        char *msg = NULL;
        if (rs_spirv_validate(RS_SPV_OPENGL_4_5, c->spv_gl, c->spv_gl_words, &msg) != RS_OK) {
            char line[512];
            snprintf(line, sizeof line, "%s", msg ? msg : "validation failed");
            one_line(line);
            rs_error("%s: pass '%s': %s shader: invalid SPIR-V: %s", dev->bname, p->name, sname, line);
            free(msg);
            glDeleteShader(sh);
            return 0;
        }
        free(msg);
        glShaderBinary(1, &sh, GL_SHADER_BINARY_FORMAT_SPIR_V_ARB, c->spv_gl,
                       (GLsizei)(c->spv_gl_words * sizeof(uint32_t)));
        /* spec-mode manifests: the constants this module declares (GL
         * fails the specialization for ids the module lacks) */
        GLuint ids[RT_MAX_CONSTANTS], values[RT_MAX_CONSTANTS];
        int n = rt_spec_for_module(dev->m, c->spv_gl, c->spv_gl_words, ids, values);
        p_specialize(sh, "main", (GLuint)n, n ? ids : NULL, n ? values : NULL);
    } else {
        const char *text = dev->glsl410 ? c->glsl410 : c->glsl;
        if (!text) {
            rs_error("%s: pass '%s': no GLSL %s for the %s shader in the manifest%s", dev->bname, p->name,
                     dev->glsl410 ? "4.10" : "4.50", sname, dev->glsl410 ? " (gen --glsl 410)" : "");
            glDeleteShader(sh);
            return 0;
        }
        const GLchar *src = text;
        glShaderSource(sh, 1, &src, NULL);
        glCompileShader(sh);
    }
    GLint okc = 0;
    glGetShaderiv(sh, GL_COMPILE_STATUS, &okc);
    if (!okc) {
        char log[1024] = "";
        glGetShaderInfoLog(sh, sizeof log, NULL, log);
        one_line(log);
        rs_error("%s: pass '%s': %s shader: %s", dev->bname, p->name, sname,
                 log[0] ? log : "compile failed (no log)");
        glDeleteShader(sh);
        dev->err[0] = 0;
        return 0;
    }
    return sh;
}

static GLuint make_program(rt_device *dev, const rt_pass_desc *p)
{
    GLuint vs = compile_stage(dev, p, GL_VERTEX_SHADER, &p->vert, "vertex");
    if (!vs)
        return 0;
    GLuint fs = compile_stage(dev, p, GL_FRAGMENT_SHADER, &p->frag, "fragment");
    if (!fs) {
        glDeleteShader(vs);
        return 0;
    }
    GLuint prog = glCreateProgram();
    glAttachShader(prog, vs);
    glAttachShader(prog, fs);
    glLinkProgram(prog);
    glDetachShader(prog, vs);
    glDetachShader(prog, fs);
    glDeleteShader(vs);
    glDeleteShader(fs);
    GLint okl = 0;
    glGetProgramiv(prog, GL_LINK_STATUS, &okl);
    if (!okl) {
        char log[1024] = "";
        glGetProgramInfoLog(prog, sizeof log, NULL, log);
        one_line(log);
        rs_error("%s: pass '%s': link: %s", dev->bname, p->name, log[0] ? log : "failed (no log)");
        glDeleteProgram(prog);
        dev->err[0] = 0;
        return 0;
    }
    if (dev->glsl410) {
        /* GLSL 4.10 has no binding qualifiers: the frame.h binding model by name. */
        static const struct {
            const char *name;
            GLuint binding;
        } blocks[] = {{"Frame", RS_BINDING_FRAME}, {"Material", RS_BINDING_MATERIAL}};
        for (size_t k = 0; k < RS_COUNT(blocks); k++) {
            GLuint bi = glGetUniformBlockIndex(prog, blocks[k].name);
            if (bi != GL_INVALID_INDEX)
                glUniformBlockBinding(prog, bi, blocks[k].binding);
        }
        GLint loc = glGetUniformLocation(prog, "albedo_tex");
        if (loc >= 0)
            glProgramUniform1i(prog, loc, RS_BINDING_ALBEDO);
    }
    if (!dev->spirv) {
        /* For sources without binding qualifiers: units by sampler name. */
        for (int i = 0; i < p->n_inputs; i++) {
            if (!p->inputs[i].sampler[0])
                continue;
            GLint loc = glGetUniformLocation(prog, p->inputs[i].sampler);
            if (loc >= 0)
                glProgramUniform1i(prog, loc, p->inputs[i].binding);
        }
    }
    return prog;
}

/* ---- create / destroy ------------------------------------------------------ */

static void gl_destroy(rt_device *dev)
{
    if (!dev)
        return;
    if (dev->ctx != EGL_NO_CONTEXT) {
        dev->debug_on = 0;
        for (int i = 0; i < RT_MAX_PASSES; i++) {
            gl_pass *gp = &dev->pass[i];
            if (gp->fbo)
                glDeleteFramebuffers(1, &gp->fbo);
            if (gp->prog)
                glDeleteProgram(gp->prog);
            for (int a = 0; a < RT_MAX_ATTACHMENTS; a++)
                if (gp->tex[a])
                    glDeleteTextures(1, &gp->tex[a]);
            if (gp->query[0])
                glDeleteQueries(2, gp->query);
        }
        if (dev->albedo) {
            glDeleteTextures(dev->n_albedo, dev->albedo);
        }
        GLuint bufs[] = {dev->vbo, dev->ibo, dev->frame_ubo, dev->mat_ubo, dev->params_ssbo};
        for (size_t i = 0; i < RS_COUNT(bufs); i++)
            if (bufs[i])
                glDeleteBuffers(1, &bufs[i]);
        if (dev->white)
            glDeleteTextures(1, &dev->white);
        if (dev->smp_albedo)
            glDeleteSamplers(1, &dev->smp_albedo);
        if (dev->smp_input)
            glDeleteSamplers(1, &dev->smp_input);
        if (dev->vao_scene)
            glDeleteVertexArrays(1, &dev->vao_scene);
        if (dev->vao_empty)
            glDeleteVertexArrays(1, &dev->vao_empty);
        glFinish();
        eglMakeCurrent(dev->dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
        eglDestroyContext(dev->dpy, dev->ctx);
    }
    /* The display is not terminated: EGL hands every caller the same
     * process-wide surfaceless display, and eglTerminate unloads the Mesa
     * driver with its never-freed globals, which LeakSanitizer then cannot
     * attribute (and suppress) any more. The context and its objects are gone. */
    if (dev->dpy != EGL_NO_DISPLAY)
        eglReleaseThread();
    free(dev->albedo);
    free(dev);
}

static int open_context(rt_device *dev)
{
    PFNEGLGETPLATFORMDISPLAYEXTPROC get_display =
        (PFNEGLGETPLATFORMDISPLAYEXTPROC)eglGetProcAddress("eglGetPlatformDisplayEXT");
    if (get_display)
        dev->dpy = get_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, NULL);
    EGLint major = 0, minor = 0;
    if (dev->dpy == EGL_NO_DISPLAY || !eglInitialize(dev->dpy, &major, &minor)) {
        rs_error("%s: no EGL display (surfaceless platform): EGL error 0x%04x", dev->bname,
                 (unsigned)eglGetError());
        if (dev->dpy != EGL_NO_DISPLAY) {
            eglTerminate(dev->dpy);
            dev->dpy = EGL_NO_DISPLAY;
        }
        return RS_ERR;
    }
    const char *exts = eglQueryString(dev->dpy, EGL_EXTENSIONS);
    if (!exts || !strstr(exts, "EGL_KHR_surfaceless_context")) {
        rs_error("%s: EGL display lacks EGL_KHR_surfaceless_context", dev->bname);
        return RS_ERR;
    }
    if (!eglBindAPI(EGL_OPENGL_API)) {
        rs_error("%s: eglBindAPI(EGL_OPENGL_API): EGL error 0x%04x", dev->bname, (unsigned)eglGetError());
        return RS_ERR;
    }
    const EGLint attrs[] = {EGL_CONTEXT_MAJOR_VERSION,
                            4,
                            EGL_CONTEXT_MINOR_VERSION,
                            5,
                            EGL_CONTEXT_OPENGL_PROFILE_MASK,
                            EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT,
                            EGL_CONTEXT_OPENGL_DEBUG,
                            EGL_TRUE,
                            EGL_NONE};
    dev->ctx = eglCreateContext(dev->dpy, EGL_NO_CONFIG_KHR, EGL_NO_CONTEXT, attrs);
    if (dev->ctx == EGL_NO_CONTEXT) {
        rs_error("%s: no OpenGL 4.5 core context: EGL error 0x%04x", dev->bname, (unsigned)eglGetError());
        return RS_ERR;
    }
    if (!eglMakeCurrent(dev->dpy, EGL_NO_SURFACE, EGL_NO_SURFACE, dev->ctx)) {
        rs_error("%s: eglMakeCurrent (surfaceless): EGL error 0x%04x", dev->bname, (unsigned)eglGetError());
        return RS_ERR;
    }
    glEnable(GL_DEBUG_OUTPUT);
    glEnable(GL_DEBUG_OUTPUT_SYNCHRONOUS);
    glDebugMessageCallback(debug_cb, dev);
    glDebugMessageControl(GL_DONT_CARE, GL_DONT_CARE, GL_DONT_CARE, 0, NULL, GL_TRUE);
    dev->debug_on = 1;
    if (dev->spirv) {
        GLint n = 0, found = 0;
        glGetIntegerv(GL_NUM_EXTENSIONS, &n);
        for (GLint i = 0; i < n; i++)
            if (!strcmp((const char *)glGetStringi(GL_EXTENSIONS, (GLuint)i), "GL_ARB_gl_spirv"))
                found = 1;
        p_specialize = (PFNGLSPECIALIZESHADERARBPROC)eglGetProcAddress("glSpecializeShaderARB");
        if (!found || !p_specialize) {
            rs_error("%s: driver lacks GL_ARB_gl_spirv (%s)", dev->bname,
                     (const char *)glGetString(GL_RENDERER));
            return RS_ERR;
        }
    }
    return check_gl(dev, "context");
}

static int upload_scene(rt_device *dev)
{
    const rs_scene *s = dev->scene;
    glCreateBuffers(1, &dev->vbo);
    glNamedBufferStorage(dev->vbo, (GLsizeiptr)s->n_verts * (GLsizeiptr)sizeof(rs_vertex), s->verts, 0);
    glCreateBuffers(1, &dev->ibo);
    glNamedBufferStorage(dev->ibo, (GLsizeiptr)s->n_indices * 4, s->indices, 0);
    glCreateVertexArrays(1, &dev->vao_scene);
    glVertexArrayVertexBuffer(dev->vao_scene, 0, dev->vbo, 0, sizeof(rs_vertex));
    glVertexArrayElementBuffer(dev->vao_scene, dev->ibo);
    const GLuint offs[3] = {offsetof(rs_vertex, pos), offsetof(rs_vertex, normal), offsetof(rs_vertex, uv)};
    const GLint comps[3] = {3, 3, 2};
    for (GLuint a = 0; a < 3; a++) {
        glEnableVertexArrayAttrib(dev->vao_scene, a);
        glVertexArrayAttribFormat(dev->vao_scene, a, comps[a], GL_FLOAT, GL_FALSE, offs[a]);
        glVertexArrayAttribBinding(dev->vao_scene, a, 0);
    }
    glCreateVertexArrays(1, &dev->vao_empty);

    /* Materials: one UBO, one slot per material at the driver's alignment,
     * plus a default grey slot for draws without a material. */
    GLint align = 16;
    glGetIntegerv(GL_UNIFORM_BUFFER_OFFSET_ALIGNMENT, &align);
    if (align < 1)
        align = 16;
    dev->mat_stride = ((GLsizeiptr)sizeof(rs_material_ubo) + align - 1) / align * align;
    dev->n_mat_slots = s->n_mats + 1;
    unsigned char *mb = rs_calloc((size_t)dev->n_mat_slots, (size_t)dev->mat_stride);
    for (int i = 0; i < dev->n_mat_slots; i++) {
        rs_material_ubo u;
        rt_material_ubo_fill(s, i, &u);
        memcpy(mb + (size_t)i * (size_t)dev->mat_stride, &u, sizeof u);
    }
    glCreateBuffers(1, &dev->mat_ubo);
    glNamedBufferStorage(dev->mat_ubo, dev->n_mat_slots * dev->mat_stride, mb, 0);
    free(mb);

    glCreateBuffers(1, &dev->frame_ubo);
    glNamedBufferStorage(dev->frame_ubo, sizeof(rs_frame_ubo), NULL, GL_DYNAMIC_STORAGE_BIT);
    if (dev->m->params_blob && dev->m->params_blob_size > 0) {
        glCreateBuffers(1, &dev->params_ssbo);
        glNamedBufferStorage(dev->params_ssbo, (GLsizeiptr)dev->m->params_blob_size, dev->m->params_blob, 0);
    }

    /* Albedo textures (sRGB, CPU-made mips) and the 1x1 white stand-in. */
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    dev->n_albedo = s->n_texs;
    dev->albedo = rs_calloc((size_t)(s->n_texs > 0 ? s->n_texs : 1), sizeof(GLuint));
    for (int t = 0; t < s->n_texs; t++) {
        const rs_texture *tx = &s->texs[t];
        glCreateTextures(GL_TEXTURE_2D, 1, &dev->albedo[t]);
        glTextureStorage2D(dev->albedo[t], tx->levels, GL_SRGB8_ALPHA8, tx->w[0], tx->h[0]);
        for (int l = 0; l < tx->levels; l++)
            glTextureSubImage2D(dev->albedo[t], l, 0, 0, tx->w[l], tx->h[l], GL_RGBA, GL_UNSIGNED_BYTE,
                                tx->pixels[l]);
    }
    static const uint8_t white_px[4] = {255, 255, 255, 255};
    glCreateTextures(GL_TEXTURE_2D, 1, &dev->white);
    glTextureStorage2D(dev->white, 1, GL_SRGB8_ALPHA8, 1, 1);
    glTextureSubImage2D(dev->white, 0, 0, 0, 1, 1, GL_RGBA, GL_UNSIGNED_BYTE, white_px);

    glCreateSamplers(1, &dev->smp_albedo);
    glSamplerParameteri(dev->smp_albedo, GL_TEXTURE_MIN_FILTER, GL_LINEAR_MIPMAP_LINEAR);
    glSamplerParameteri(dev->smp_albedo, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glSamplerParameteri(dev->smp_albedo, GL_TEXTURE_WRAP_S, GL_REPEAT);
    glSamplerParameteri(dev->smp_albedo, GL_TEXTURE_WRAP_T, GL_REPEAT);
    glCreateSamplers(1, &dev->smp_input);
    glSamplerParameteri(dev->smp_input, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glSamplerParameteri(dev->smp_input, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glSamplerParameteri(dev->smp_input, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glSamplerParameteri(dev->smp_input, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glSamplerParameteri(dev->smp_input, GL_TEXTURE_COMPARE_MODE, GL_NONE);
    return check_gl(dev, "upload");
}

static int make_pass(rt_device *dev, int i)
{
    const rt_pass_desc *p = &dev->m->passes[i];
    gl_pass *gp = &dev->pass[i];
    rt_size_extent(p->size, dev->width, dev->height, dev->rsm_size, &gp->w, &gp->h);
    glCreateFramebuffers(1, &gp->fbo);
    GLenum bufs[RT_MAX_ATTACHMENTS];
    int n_color = 0;
    for (int a = 0; a < p->n_outputs; a++) {
        rt_format f = p->outputs[a].format;
        GLenum ifmt = fmt_internal(f);
        if (!ifmt) {
            rs_error("%s: pass '%s': attachment '%s': unsupported format %d", dev->bname, p->name,
                     p->outputs[a].name, (int)f);
            return RS_ERR;
        }
        glCreateTextures(GL_TEXTURE_2D, 1, &gp->tex[a]);
        glTextureStorage2D(gp->tex[a], 1, ifmt, gp->w, gp->h);
        glTextureParameteri(gp->tex[a], GL_TEXTURE_MIN_FILTER, GL_NEAREST);
        glTextureParameteri(gp->tex[a], GL_TEXTURE_MAG_FILTER, GL_NEAREST);
        if (rt_format_is_depth(f)) {
            glNamedFramebufferTexture(gp->fbo, GL_DEPTH_ATTACHMENT, gp->tex[a], 0);
        } else {
            glNamedFramebufferTexture(gp->fbo, GL_COLOR_ATTACHMENT0 + (GLenum)n_color, gp->tex[a], 0);
            bufs[n_color] = GL_COLOR_ATTACHMENT0 + (GLenum)n_color;
            n_color++;
        }
    }
    glNamedFramebufferDrawBuffers(gp->fbo, n_color, bufs);
    GLenum st = glCheckNamedFramebufferStatus(gp->fbo, GL_FRAMEBUFFER);
    if (st != GL_FRAMEBUFFER_COMPLETE) {
        rs_error("%s: pass '%s': framebuffer incomplete: 0x%04x", dev->bname, p->name, st);
        return RS_ERR;
    }
    for (int k = 0; k < p->n_inputs; k++) {
        const rt_input_desc *in = &p->inputs[k];
        if (in->pass < 0 || in->pass >= i || in->attachment < 0 ||
            in->attachment >= dev->m->passes[in->pass].n_outputs) {
            rs_error("%s: pass '%s': input at binding %d: pass %d attachment %d does not exist before it",
                     dev->bname, p->name, in->binding, in->pass, in->attachment);
            return RS_ERR;
        }
    }
    gp->prog = make_program(dev, p);
    if (!gp->prog)
        return RS_ERR;
    glCreateQueries(GL_TIMESTAMP, 2, gp->query);
    char what[64];
    snprintf(what, sizeof what, "pass '%s'", p->name);
    return check_gl(dev, what);
}

static int create_common(const rt_backend_desc *desc, rt_device **out, int spirv)
{
    *out = NULL;
    rt_device *dev = rs_calloc(1, sizeof *dev);
    dev->bname = spirv ? "gl-spirv" : "gl";
    dev->spirv = spirv;
    dev->glsl410 = !spirv && desc->glsl410;
    dev->dpy = EGL_NO_DISPLAY;
    dev->ctx = EGL_NO_CONTEXT;
    dev->m = desc->manifest;
    dev->scene = desc->scene;
    dev->width = desc->width;
    dev->height = desc->height;
    dev->rsm_size = desc->rsm_size;
    if (!spirv && dev->m->spec) {
        rs_error(
            "gl: %s/manifest.json: mode=spec: specialization constants need SPIR-V, want --backend vk or "
            "gl-spirv",
            dev->m->dir);
        goto fail;
    }
    if (open_context(dev) != RS_OK)
        goto fail;
    GLint max_tex = 0;
    glGetIntegerv(GL_MAX_TEXTURE_SIZE, &max_tex);
    const char *origin = desc->origin ? desc->origin : dev->bname;
    if (dev->width > max_tex || dev->height > max_tex) {
        int bad_w = dev->width > max_tex;
        rs_error("%s: %s=%d: beyond the driver's limit %d", origin, bad_w ? "width" : "height",
                 bad_w ? dev->width : dev->height, max_tex);
        goto fail;
    }
    if (dev->rsm_size > max_tex) {
        rs_error("%s/manifest.json: rsm.size=%d: beyond the driver's limit %d", dev->m->dir, dev->rsm_size,
                 max_tex);
        goto fail;
    }
    glClipControl(GL_LOWER_LEFT, GL_ZERO_TO_ONE);
    glDisable(GL_CULL_FACE);
    glDepthFunc(GL_LESS);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    if (upload_scene(dev) != RS_OK)
        goto fail;
    for (int i = 0; i < dev->m->n_passes; i++)
        if (make_pass(dev, i) != RS_OK)
            goto fail;
    *out = dev;
    return RS_OK;
fail:
    gl_destroy(dev);
    return RS_ERR;
}

static int gl_create(const rt_backend_desc *desc, rt_device **out)
{
    return create_common(desc, out, 0);
}
static int glspirv_create(const rt_backend_desc *desc, rt_device **out)
{
    return create_common(desc, out, 1);
}

/* ---- render ---------------------------------------------------------------- */

static void draw_scene(rt_device *dev)
{
    const rs_scene *s = dev->scene;
    glBindVertexArray(dev->vao_scene);
    glBindSampler(RS_BINDING_ALBEDO, dev->smp_albedo);
    for (int d = 0; d < s->n_draws; d++) {
        const rs_draw *dr = &s->draws[d];
        int mi = dr->material >= 0 && dr->material < s->n_mats ? dr->material : s->n_mats;
        glBindBufferRange(GL_UNIFORM_BUFFER, RS_BINDING_MATERIAL, dev->mat_ubo,
                          (GLintptr)mi * dev->mat_stride, sizeof(rs_material_ubo));
        int t = mi < s->n_mats ? s->mats[mi].texture : -1;
        glBindTextureUnit(RS_BINDING_ALBEDO, t >= 0 && t < dev->n_albedo ? dev->albedo[t] : dev->white);
        glDrawElements(GL_TRIANGLES, (GLsizei)dr->index_count, GL_UNSIGNED_INT,
                       (const void *)((uintptr_t)dr->first_index * sizeof(uint32_t)));
    }
}

static int gl_render(rt_device *dev, const rs_frame_ubo *frame, int first_pass, double *pass_ms)
{
    const rt_manifest *m = dev->m;
    char what[64];
    glNamedBufferSubData(dev->frame_ubo, 0, sizeof *frame, frame);
    glBindBufferBase(GL_UNIFORM_BUFFER, RS_BINDING_FRAME, dev->frame_ubo);
    for (int i = first_pass; i < m->n_passes; i++) {
        const rt_pass_desc *p = &m->passes[i];
        gl_pass *gp = &dev->pass[i];
        snprintf(what, sizeof what, "pass '%s'", p->name);
        /* Timestamp pairs rather than GL_TIME_ELAPSED: llvmpipe (Mesa 22.3)
         * reports the first TIME_ELAPSED query of a context from time 0. */
        glQueryCounter(gp->query[0], GL_TIMESTAMP);
        glBindFramebuffer(GL_FRAMEBUFFER, gp->fbo);
        glViewport(0, 0, gp->w, gp->h);
        glColorMask(GL_TRUE, GL_TRUE, GL_TRUE, GL_TRUE);
        glDepthMask(GL_TRUE);
        int n_color = 0;
        int has_depth = 0;
        for (int a = 0; a < p->n_outputs; a++) {
            if (rt_format_is_depth(p->outputs[a].format)) {
                glClearNamedFramebufferfv(gp->fbo, GL_DEPTH, 0, p->outputs[a].clear);
                has_depth = 1;
            } else {
                glClearNamedFramebufferfv(gp->fbo, GL_COLOR, n_color++, p->outputs[a].clear);
            }
        }
        if (has_depth && p->draw != RT_DRAW_FULLSCREEN)
            glEnable(GL_DEPTH_TEST);
        else
            glDisable(GL_DEPTH_TEST);
        glUseProgram(gp->prog);
        if (p->uses_params && dev->params_ssbo)
            glBindBufferBase(GL_SHADER_STORAGE_BUFFER, RS_BINDING_PARAMS, dev->params_ssbo);
        for (int k = 0; k < p->n_inputs; k++) {
            const rt_input_desc *in = &p->inputs[k];
            glBindTextureUnit((GLuint)in->binding, dev->pass[in->pass].tex[in->attachment]);
            glBindSampler((GLuint)in->binding, dev->smp_input);
        }
        if (p->draw == RT_DRAW_FULLSCREEN) {
            glBindVertexArray(dev->vao_empty);
            glDrawArrays(GL_TRIANGLES, 0, 3);
        } else {
            draw_scene(dev);
        }
        /* unbind inputs so the next pass may render into them */
        for (int k = 0; k < p->n_inputs; k++) {
            glBindTextureUnit((GLuint)p->inputs[k].binding, 0);
            glBindSampler((GLuint)p->inputs[k].binding, 0);
        }
        glQueryCounter(gp->query[1], GL_TIMESTAMP);
        if (check_gl(dev, what) != RS_OK)
            return RS_ERR;
    }
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glFinish();
    for (int i = first_pass; i < m->n_passes; i++) {
        GLuint64 t0 = 0, t1 = 0;
        glGetQueryObjectui64v(dev->pass[i].query[0], GL_QUERY_RESULT, &t0);
        glGetQueryObjectui64v(dev->pass[i].query[1], GL_QUERY_RESULT, &t1);
        if (pass_ms)
            pass_ms[i] = t1 > t0 ? (double)(t1 - t0) / 1e6 : 0.0;
    }
    return check_gl(dev, "timer queries");
}

/* ---- transfers / info ------------------------------------------------------ */

static int check_attachment(rt_device *dev, int pass, int attachment, const char *op)
{
    if (pass < 0 || pass >= dev->m->n_passes || attachment < 0 ||
        attachment >= dev->m->passes[pass].n_outputs) {
        rs_error("%s: %s: no attachment %d of pass %d", dev->bname, op, attachment, pass);
        return RS_ERR;
    }
    return RS_OK;
}

static int gl_upload(rt_device *dev, int pass, int attachment, const float *data)
{
    if (check_attachment(dev, pass, attachment, "upload") != RS_OK)
        return RS_ERR;
    const rt_pass_desc *p = &dev->m->passes[pass];
    const gl_pass *gp = &dev->pass[pass];
    glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
    glTextureSubImage2D(gp->tex[attachment], 0, 0, 0, gp->w, gp->h, fmt_client(p->outputs[attachment].format),
                        GL_FLOAT, data);
    char what[96];
    snprintf(what, sizeof what, "pass '%s': upload '%s'", p->name, p->outputs[attachment].name);
    return check_gl(dev, what);
}

static int gl_read(rt_device *dev, int pass, int attachment, float *dst)
{
    if (check_attachment(dev, pass, attachment, "read") != RS_OK)
        return RS_ERR;
    const rt_pass_desc *p = &dev->m->passes[pass];
    const gl_pass *gp = &dev->pass[pass];
    rt_format f = p->outputs[attachment].format;
    /* In bands of rows: a whole 16384^2 RGBA32F image overflows GLsizei. */
    size_t row = (size_t)gp->w * (size_t)rt_format_channels(f);
    int band = (int)((256u << 20) / (row * sizeof(float)));
    if (band < 1)
        band = 1;
    glPixelStorei(GL_PACK_ALIGNMENT, 4);
    for (int y = 0; y < gp->h; y += band) {
        int rows = gp->h - y < band ? gp->h - y : band;
        glGetTextureSubImage(gp->tex[attachment], 0, 0, y, 0, gp->w, rows, 1, fmt_client(f), GL_FLOAT,
                             (GLsizei)(row * (size_t)rows * sizeof(float)), dst + row * (size_t)y);
    }
    char what[96];
    snprintf(what, sizeof what, "pass '%s': read '%s'", p->name, p->outputs[attachment].name);
    return check_gl(dev, what);
}

static void copy_str(char *dst, size_t cap, const GLubyte *s)
{
    snprintf(dst, cap, "%s", s ? (const char *)s : "");
}

static void gl_info(rt_device *dev, rt_device_info *out)
{
    memset(out, 0, sizeof *out);
    snprintf(out->api, sizeof out->api, "OpenGL");
    copy_str(out->vendor, sizeof out->vendor, glGetString(GL_VENDOR));
    copy_str(out->renderer, sizeof out->renderer, glGetString(GL_RENDERER));
    copy_str(out->version, sizeof out->version, glGetString(GL_VERSION));
    GLint mx = 0;
    glGetIntegerv(GL_MAX_TEXTURE_SIZE, &mx);
    out->max_texture_size = mx;
}

const rt_backend rt_gl_backend = {
    .name = "gl",
    .create = gl_create,
    .render = gl_render,
    .upload = gl_upload,
    .read = gl_read,
    .info = gl_info,
    .destroy = gl_destroy,
};

const rt_backend rt_glspirv_backend = {
    .name = "gl-spirv",
    .create = glspirv_create,
    .render = gl_render,
    .upload = gl_upload,
    .read = gl_read,
    .info = gl_info,
    .destroy = gl_destroy,
};
