/* image_png.c — 8-bit PNG files through libpng, in memory.
 *
 * libpng reports errors by longjmp; each setjmp lives in a small function
 * whose changing state sits in the caller's struct, so nothing the caller
 * reads after a longjmp is an indeterminate local. The writer encodes into
 * memory and stores the bytes with rs_write_file_atomic(). */
#include "image.h"
#include "util.h"

#include <png.h>

#include <setjmp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct png_job {
    /* memory stream */
    uint8_t *data;
    size_t len, cap, pos;
    char msg[200];
    /* image */
    int w, h, comps;
    const uint8_t *in;
    uint8_t *out;
    png_bytep *rows;
} png_job;

static void job_error(png_structp png, png_const_charp msg)
{
    png_job *job = png_get_error_ptr(png);
    if (job && !job->msg[0])
        snprintf(job->msg, sizeof job->msg, "%s", msg ? msg : "libpng error");
    png_longjmp(png, 1);
}

static void job_warning(png_structp png, png_const_charp msg)
{
    (void)png;
    (void)msg; /* warnings (e.g. unknown chunks) are not errors here */
}

static void job_write(png_structp png, png_bytep buf, png_size_t n)
{
    png_job *job = png_get_io_ptr(png);
    if (job->len + n > job->cap) {
        size_t cap = job->cap ? job->cap : 4096;
        while (cap < job->len + n)
            cap *= 2;
        job->data = rs_realloc(job->data, cap);
        job->cap = cap;
    }
    memcpy(job->data + job->len, buf, n);
    job->len += n;
}

static void job_flush(png_structp png)
{
    (void)png;
}

static void job_read(png_structp png, png_bytep buf, png_size_t n)
{
    png_job *job = png_get_io_ptr(png);
    if (n > job->len - job->pos)
        png_error(png, "file is truncated");
    memcpy(buf, job->data + job->pos, n);
    job->pos += n;
}

/* Returns 0 on success; on failure job->msg says why. */
static int encode_png(png_job *job)
{
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, job, job_error, job_warning);
    if (!png) {
        snprintf(job->msg, sizeof job->msg, "out of memory");
        return 1;
    }
    png_infop info = png_create_info_struct(png);
    if (!info || setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        if (!job->msg[0])
            snprintf(job->msg, sizeof job->msg, "libpng error");
        return 1;
    }
    png_set_write_fn(png, job, job_write, job_flush);
    png_set_IHDR(png, info, (png_uint_32)job->w, (png_uint_32)job->h, 8,
                 job->comps == 4 ? PNG_COLOR_TYPE_RGB_ALPHA : PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
                 PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_set_sRGB(png, info, PNG_sRGB_INTENT_PERCEPTUAL);
    png_write_info(png, info);
    size_t stride = (size_t)job->w * (size_t)job->comps;
    for (int y = 0; y < job->h; y++)
        png_write_row(png, (png_const_bytep)(job->in + (size_t)y * stride));
    png_write_end(png, info);
    png_destroy_write_struct(&png, &info);
    return 0;
}

int rs_png_write(const char *path, int w, int h, int comps, const uint8_t *pixels)
{
    if (w < 1 || h < 1 || w > 65535 || h > 65535 || (comps != 3 && comps != 4) || !pixels) {
        rs_error("%s: cannot write: PNG size %dx%d comps=%d, want 1..65535 and 3 or 4", path, w, h, comps);
        return RS_ERR;
    }
    png_job job = {0};
    job.w = w;
    job.h = h;
    job.comps = comps;
    job.in = pixels;
    int ret;
    if (encode_png(&job) != 0) {
        rs_error("%s: cannot write: %s", path, job.msg);
        ret = RS_ERR;
    } else {
        ret = rs_write_file_atomic(path, job.data, job.len);
    }
    free(job.data);
    return ret;
}

/* Returns 0 on success (job->out owned by the job until taken). */
static int decode_png(png_job *job)
{
    png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, job, job_error, job_warning);
    if (!png) {
        snprintf(job->msg, sizeof job->msg, "out of memory");
        return 1;
    }
    png_infop info = png_create_info_struct(png);
    if (!info || setjmp(png_jmpbuf(png))) {
        png_destroy_read_struct(&png, &info, NULL);
        if (!job->msg[0])
            snprintf(job->msg, sizeof job->msg, "libpng error");
        return 1;
    }
    png_set_read_fn(png, job, job_read);
    png_set_user_limits(png, 65535, 65535);
    png_read_info(png, info);
    png_uint_32 w = png_get_image_width(png, info), h = png_get_image_height(png, info);
    int type = png_get_color_type(png, info);
    png_set_expand(png); /* palette -> RGB, grey < 8 bit -> 8, tRNS -> alpha */
    png_set_strip_16(png);
    if (type == PNG_COLOR_TYPE_GRAY || type == PNG_COLOR_TYPE_GRAY_ALPHA)
        png_set_gray_to_rgb(png);
    png_set_interlace_handling(png);
    png_read_update_info(png, info);
    int comps = png_get_channels(png, info);
    if (comps != 3 && comps != 4)
        png_error(png, "unsupported channel layout");
    if ((uint64_t)w * h > ((uint64_t)1 << 28))
        png_error(png, "image too large");
    size_t stride = (size_t)w * (size_t)comps;
    if (png_get_rowbytes(png, info) != stride)
        png_error(png, "unexpected row size");
    job->w = (int)w;
    job->h = (int)h;
    job->comps = comps;
    job->out = rs_malloc(stride * h);
    job->rows = rs_malloc(sizeof *job->rows * h);
    for (png_uint_32 y = 0; y < h; y++)
        job->rows[y] = job->out + (size_t)y * stride;
    png_read_image(png, job->rows);
    png_read_end(png, NULL);
    png_destroy_read_struct(&png, &info, NULL);
    return 0;
}

int rs_png_read(const char *path, int *w, int *h, int *comps, uint8_t **pixels)
{
    *pixels = NULL;
    *w = *h = *comps = 0;
    png_job job = {0};
    char *file = rs_read_file(path, &job.len);
    if (!file)
        return RS_ERR;
    job.data = (uint8_t *)file;
    if (job.len < 8 || png_sig_cmp((png_const_bytep)job.data, 0, 8) != 0) {
        rs_error("%s: not a PNG file", path);
        free(file);
        return RS_ERR;
    }
    int rc = decode_png(&job);
    free(file);
    free(job.rows);
    if (rc != 0) {
        rs_error("%s: %s", path, job.msg);
        free(job.out);
        return RS_ERR;
    }
    *w = job.w;
    *h = job.h;
    *comps = job.comps;
    *pixels = job.out;
    return RS_OK;
}
