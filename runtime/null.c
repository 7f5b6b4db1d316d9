/* null.c — the null backend (`--backend null`): no driver at all, like
 * GLFW's null platform, sokol's dummy backend and Filament's NoopDriver.
 * It lets the core (run.c: staging, --inputs-from, read-back, EXR/PNG,
 * run.json) be tested in seconds on a machine without GL or Vulkan.
 *
 * Every attachment is a host array of floats in the interface's layout
 * (backend.h), sized by rt_size_extent and filled with the manifest's clear
 * value. render does what a pass that draws nothing does on a real
 * backend: it clears the passes it executes, and reports 0 ms for each
 * (exactly 0, so run.json is deterministic; no time is measured). upload
 * replaces an attachment's contents and read returns them. No GL or Vulkan
 * library is called, so it runs with LIBGL_DRIVERS_PATH and
 * VK_ICD_FILENAMES pointing nowhere. 16-bit formats keep full floats: an
 * uploaded value comes back bit for bit (clear values and values read from
 * a real run are already representable as halves).
 *
 * Environment (tests only): RSMC_NULL_DELAY_MS=N (0..60000) sleeps N ms in
 * each executed pass, so a signal can land inside the render loop
 * (tests/cli/null.sh). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "backend.h"
#include "util.h"

#define NULL_MAX_DELAY_MS 60000

typedef struct null_attachment {
    float *data;
    size_t n_floats; /* w * h * channels */
} null_attachment;

struct rt_device {
    const rt_manifest *manifest;
    int width, height, rsm_size;
    long delay_ms;
    null_attachment att[RT_MAX_PASSES][RT_MAX_ATTACHMENTS];
};

/* Reads RSMC_NULL_DELAY_MS; unset or empty means no delay. */
static int read_delay(long *out)
{
    const char *v = getenv("RSMC_NULL_DELAY_MS");
    long n = 0;
    *out = 0;
    if (!v || !*v)
        return RS_OK;
    if (rs_parse_long(v, &n) != 0 || n < 0 || n > NULL_MAX_DELAY_MS) {
        rs_error("null: RSMC_NULL_DELAY_MS=%s: want an integer 0..%d", v, NULL_MAX_DELAY_MS);
        return RS_ERR;
    }
    *out = n;
    return RS_OK;
}

static void fill_clear(null_attachment *a, const rt_attachment_desc *ad)
{
    int ch = rt_format_channels(ad->format);
    for (size_t i = 0; i < a->n_floats; i++)
        a->data[i] = ad->clear[i % (size_t)ch];
}

static void clear_pass(rt_device *dev, int pass)
{
    const rt_pass_desc *p = &dev->manifest->passes[pass];
    for (int k = 0; k < p->n_outputs; k++)
        fill_clear(&dev->att[pass][k], &p->outputs[k]);
}

static void null_destroy(rt_device *dev)
{
    if (!dev)
        return;
    for (int i = 0; i < RT_MAX_PASSES; i++)
        for (int k = 0; k < RT_MAX_ATTACHMENTS; k++)
            free(dev->att[i][k].data);
    free(dev);
}

/* Allocates pass I's attachments; a size the host cannot hold is an
 * error line, not the out-of-memory abort of rs_malloc. */
static int alloc_pass(rt_device *dev, int i)
{
    const rt_pass_desc *p = &dev->manifest->passes[i];
    int pw, ph;
    rt_size_extent(p->size, dev->width, dev->height, dev->rsm_size, &pw, &ph);
    for (int k = 0; k < p->n_outputs; k++) {
        null_attachment *a = &dev->att[i][k];
        a->n_floats = (size_t)pw * (size_t)ph * (size_t)rt_format_channels(p->outputs[k].format);
        a->data = malloc(a->n_floats * sizeof(float));
        if (!a->data) {
            rs_error("null: pass '%s': attachment '%s' %dx%d: out of memory", p->name, p->outputs[k].name, pw,
                     ph);
            return RS_ERR;
        }
    }
    clear_pass(dev, i);
    return RS_OK;
}

static int null_create(const rt_backend_desc *desc, rt_device **out)
{
    *out = NULL;
    rt_device *dev = rs_calloc(1, sizeof *dev);
    dev->manifest = desc->manifest;
    dev->width = desc->width;
    dev->height = desc->height;
    dev->rsm_size = desc->rsm_size;
    if (read_delay(&dev->delay_ms) != RS_OK) {
        null_destroy(dev);
        return RS_ERR;
    }
    for (int i = 0; i < desc->manifest->n_passes; i++) {
        if (alloc_pass(dev, i) != RS_OK) {
            null_destroy(dev);
            return RS_ERR;
        }
    }
    *out = dev;
    return RS_OK;
}

static void sleep_ms(long ms)
{
    struct timespec ts = {ms / 1000, (ms % 1000) * 1000000L};
    /* an interrupted sleep is not resumed: the stage's signal handler
     * ends the process anyway */
    nanosleep(&ts, NULL);
}

static int null_render(rt_device *dev, const rs_frame_ubo *frame, int first_pass, double *pass_ms)
{
    for (int i = first_pass; i < dev->manifest->n_passes; i++) {
        if (dev->delay_ms > 0)
            sleep_ms(dev->delay_ms);
        clear_pass(dev, i);
        pass_ms[i] = 0.0;
    }
    return RS_OK;
}

static int check_attachment(const rt_device *dev, int pass, int attachment, const char *what)
{
    if (pass < 0 || pass >= dev->manifest->n_passes || attachment < 0 ||
        attachment >= dev->manifest->passes[pass].n_outputs) {
        rs_error("null: %s: pass %d attachment %d: no such attachment", what, pass, attachment);
        return RS_ERR;
    }
    return RS_OK;
}

static int null_upload(rt_device *dev, int pass, int attachment, const float *data)
{
    if (check_attachment(dev, pass, attachment, "upload") != RS_OK)
        return RS_ERR;
    null_attachment *a = &dev->att[pass][attachment];
    memcpy(a->data, data, a->n_floats * sizeof(float));
    return RS_OK;
}

static int null_read(rt_device *dev, int pass, int attachment, float *dst)
{
    if (check_attachment(dev, pass, attachment, "read") != RS_OK)
        return RS_ERR;
    const null_attachment *a = &dev->att[pass][attachment];
    memcpy(dst, a->data, a->n_floats * sizeof(float));
    return RS_OK;
}

static void null_info(rt_device *dev, rt_device_info *out)
{
    memset(out, 0, sizeof *out);
    snprintf(out->api, sizeof out->api, "null");
    snprintf(out->vendor, sizeof out->vendor, "rsmc");
    snprintf(out->renderer, sizeof out->renderer, "null");
    snprintf(out->version, sizeof out->version, "%s", RS_VERSION);
    snprintf(out->driver_name, sizeof out->driver_name, "null");
    /* max_texture_size 0: no driver limit beyond run.c's own bounds */
}

const rt_backend rt_null_backend = {
    .name = "null",
    .create = null_create,
    .render = null_render,
    .upload = null_upload,
    .read = null_read,
    .info = null_info,
    .destroy = null_destroy,
};
