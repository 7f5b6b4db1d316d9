/* image_exr.c — multi-layer EXR files through the OpenEXR core C API.
 *
 * Both directions go through memory: the writer encodes into a growing
 * buffer (custom write_fn) that rs_write_file_atomic() then stores as
 * PATH.tmp-PID + rename; the reader loads the whole file first and serves
 * the library from it (custom read_fn). The library's own error handler
 * would print to stderr, so ours keeps the first message and we report it
 * once through rs_error(). */
#include "image.h"
#include "util.h"

#include <openexr.h>

#include <assert.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define EXR_MAX_DIM 32768

typedef struct exr_io {
    uint8_t *data;
    size_t len, cap;
    char msg[256]; /* first library error message */
} exr_io;

static void io_error_handler(exr_const_context_t ctxt, exr_result_t code, const char *msg)
{
    void *ud = NULL;
    if (exr_get_user_data(ctxt, &ud) != EXR_ERR_SUCCESS || !ud)
        return;
    exr_io *io = ud;
    if (io->msg[0])
        return;
    snprintf(io->msg, sizeof io->msg, "%s", msg && msg[0] ? msg : exr_get_default_error_message(code));
}

/* The message for a failed call RV: the handler's text, else the code's. */
static const char *io_message(const exr_io *io, exr_result_t rv)
{
    return io->msg[0] ? io->msg : exr_get_default_error_message(rv);
}

static int64_t io_write(exr_const_context_t ctxt, void *ud, const void *buf, uint64_t sz, uint64_t offset,
                        exr_stream_error_func_ptr_t error_cb)
{
    exr_io *io = ud;
    if (offset + sz > (uint64_t)1 << 40)
        return -1;
    size_t end = (size_t)(offset + sz);
    if (end > io->cap) {
        size_t cap = io->cap ? io->cap : 65536;
        while (cap < end)
            cap *= 2;
        io->data = rs_realloc(io->data, cap);
        io->cap = cap;
    }
    if (offset > io->len) /* a gap: keep the bytes deterministic */
        memset(io->data + io->len, 0, (size_t)offset - io->len);
    memcpy(io->data + offset, buf, (size_t)sz);
    if (end > io->len)
        io->len = end;
    return (int64_t)sz;
}

static int64_t io_read(exr_const_context_t ctxt, void *ud, void *buf, uint64_t sz, uint64_t offset,
                       exr_stream_error_func_ptr_t error_cb)
{
    exr_io *io = ud;
    if (offset >= io->len)
        return 0;
    uint64_t n = io->len - offset;
    if (n > sz)
        n = sz;
    memcpy(buf, io->data + offset, (size_t)n);
    return (int64_t)n;
}

static int64_t io_size(exr_const_context_t ctxt, void *ud)
{
    const exr_io *io = ud;
    return (int64_t)io->len;
}

/* ---- writing ---------------------------------------------------------- */

typedef struct out_chan {
    char name[72];
    int layer, comp;
} out_chan;

static int out_chan_cmp(const void *a, const void *b)
{
    return strcmp(((const out_chan *)a)->name, ((const out_chan *)b)->name);
}

static const out_chan *find_chan(const out_chan *ch, int n, const char *name)
{
    out_chan key;
    snprintf(key.name, sizeof key.name, "%s", name);
    return bsearch(&key, ch, (size_t)n, sizeof *ch, out_chan_cmp);
}

static int check_layers(const char *path, const rs_layer *layers, int n)
{
    if (n < 1) {
        rs_error("%s: cannot write: no layers", path);
        return RS_ERR;
    }
    for (int i = 0; i < n; i++) {
        const rs_layer *l = &layers[i];
        if (l->w < 1 || l->h < 1 || l->w > EXR_MAX_DIM || l->h > EXR_MAX_DIM || !l->data) {
            rs_error("%s: cannot write: layer '%s': size %dx%d, want 1..%d", path, l->name, l->w, l->h,
                     EXR_MAX_DIM);
            return RS_ERR;
        }
        if (l->w != layers[0].w || l->h != layers[0].h) {
            rs_error("%s: cannot write: layer '%s': size %dx%d differs from '%s' %dx%d", path, l->name, l->w,
                     l->h, layers[0].name, layers[0].w, layers[0].h);
            return RS_ERR;
        }
        if (l->channels < 1 || l->channels > 4) {
            rs_error("%s: cannot write: layer '%s': channels=%d, want 1..4", path, l->name, l->channels);
            return RS_ERR;
        }
        for (int c = 0; c < l->channels; c++)
            if (!l->chan[c][0] || memchr(l->chan[c], 0, sizeof l->chan[c]) == NULL) {
                rs_error("%s: cannot write: layer '%s': channel %d has no name", path, l->name, c);
                return RS_ERR;
            }
        if (!memchr(l->name, 0, sizeof l->name)) {
            rs_error("%s: cannot write: layer name not terminated", path);
            return RS_ERR;
        }
    }
    return RS_OK;
}

/* Fills the channel pointers of ENC for the chunk starting at row Y0. */
static int bind_encode(exr_encode_pipeline_t *enc, const rs_layer *layers, const out_chan *ch, int nch,
                       int y0)
{
    for (int i = 0; i < enc->channel_count; i++) {
        exr_coding_channel_info_t *ci = &enc->channels[i];
        const out_chan *oc = find_chan(ch, nch, ci->channel_name);
        if (!oc)
            return RS_ERR;
        const rs_layer *l = &layers[oc->layer];
        size_t off = ((size_t)y0 * (size_t)l->w) * (size_t)l->channels + (size_t)oc->comp;
        ci->user_bytes_per_element = 4;
        ci->user_data_type = EXR_PIXEL_FLOAT;
        ci->user_pixel_stride = 4 * l->channels;
        ci->user_line_stride = 4 * l->channels * l->w;
        ci->encode_from_ptr = (const uint8_t *)(l->data + off);
    }
    return RS_OK;
}

static exr_result_t encode_all(exr_context_t ctxt, int part, const rs_layer *layers, const out_chan *ch,
                               int nch, int *bind_failed)
{
    int h = layers[0].h, lines = 0;
    exr_result_t rv = exr_get_scanlines_per_chunk(ctxt, part, &lines);
    if (rv != EXR_ERR_SUCCESS)
        return rv;
    exr_encode_pipeline_t enc = EXR_ENCODE_PIPELINE_INITIALIZER;
    int started = 0;
    for (int y = 0; y < h && rv == EXR_ERR_SUCCESS; y += lines) {
        exr_chunk_info_t cinfo;
        rv = exr_write_scanline_chunk_info(ctxt, part, y, &cinfo);
        if (rv != EXR_ERR_SUCCESS)
            break;
        rv = started ? exr_encoding_update(ctxt, part, &cinfo, &enc)
                     : exr_encoding_initialize(ctxt, part, &cinfo, &enc);
        if (rv != EXR_ERR_SUCCESS)
            break;
        if (bind_encode(&enc, layers, ch, nch, cinfo.start_y) != RS_OK) {
            *bind_failed = 1;
            rv = EXR_ERR_INVALID_ARGUMENT;
            break;
        }
        if (!started) {
            rv = exr_encoding_choose_default_routines(ctxt, part, &enc);
            started = 1;
            if (rv != EXR_ERR_SUCCESS)
                break;
        }
        rv = exr_encoding_run(ctxt, part, &enc);
    }
    if (started || enc.channels)
        exr_encoding_destroy(ctxt, &enc);
    return rv;
}

int rs_exr_write(const char *path, const rs_layer *layers, int n)
{
    if (check_layers(path, layers, n) != RS_OK)
        return RS_ERR;
    int nch = 0;
    for (int i = 0; i < n; i++)
        nch += layers[i].channels;
    out_chan *ch = rs_calloc((size_t)nch, sizeof *ch);
    int k = 0, longnames = 0;
    for (int i = 0; i < n; i++)
        for (int c = 0; c < layers[i].channels; c++, k++) {
            /* a layer named "" gets bare channel names ("R"), which is how
             * plain RGBA files name theirs and how the reader groups them */
            snprintf(ch[k].name, sizeof ch[k].name, "%s%s%s", layers[i].name, layers[i].name[0] ? "." : "",
                     layers[i].chan[c]);
            ch[k].layer = i;
            ch[k].comp = c;
            if (strlen(ch[k].name) > 31)
                longnames = 1;
        }
    /* EXR keeps the channel list sorted by name; add them in that order. */
    qsort(ch, (size_t)nch, sizeof *ch, out_chan_cmp);
    for (k = 1; k < nch; k++)
        if (strcmp(ch[k - 1].name, ch[k].name) == 0) {
            rs_error("%s: cannot write: channel '%s' appears twice", path, ch[k].name);
            free(ch);
            return RS_ERR;
        }

    exr_io io = {0};
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = io_error_handler;
    init.user_data = &io;
    init.write_fn = io_write;
    exr_context_t ctxt = NULL;
    int part = 0, bind_failed = 0;
    exr_result_t rv = exr_start_write(&ctxt, path, EXR_WRITE_FILE_DIRECTLY, &init);
    if (rv == EXR_ERR_SUCCESS && longnames)
        rv = exr_set_longname_support(ctxt, 1);
    if (rv == EXR_ERR_SUCCESS)
        rv = exr_add_part(ctxt, NULL, EXR_STORAGE_SCANLINE, &part);
    if (rv == EXR_ERR_SUCCESS)
        rv = exr_initialize_required_attr_simple(ctxt, part, layers[0].w, layers[0].h, EXR_COMPRESSION_ZIP);
    if (rv == EXR_ERR_SUCCESS)
        rv = exr_set_lineorder(ctxt, part, EXR_LINEORDER_INCREASING_Y);
    for (k = 0; k < nch && rv == EXR_ERR_SUCCESS; k++)
        rv = exr_add_channel(ctxt, part, ch[k].name, EXR_PIXEL_FLOAT, EXR_PERCEPTUALLY_LOGARITHMIC, 1, 1);
    if (rv == EXR_ERR_SUCCESS)
        rv = exr_write_header(ctxt);
    if (rv == EXR_ERR_SUCCESS)
        rv = encode_all(ctxt, part, layers, ch, nch, &bind_failed);
    if (ctxt) {
        exr_result_t frv = exr_finish(&ctxt);
        if (rv == EXR_ERR_SUCCESS)
            rv = frv;
    }
    free(ch);
    int ret = RS_OK;
    if (bind_failed) {
        rs_error("%s: cannot write: channel list changed by the library", path);
        ret = RS_ERR;
    } else if (rv != EXR_ERR_SUCCESS) {
        rs_error("%s: cannot write: %s", path, io_message(&io, rv));
        ret = RS_ERR;
    } else {
        ret = rs_write_file_atomic(path, io.data, io.len);
    }
    free(io.data);
    return ret;
}

/* ---- reading ---------------------------------------------------------- */

/* R, G, B, A first (in that order), then anything else by name. */
static int chan_rank(const char *s)
{
    static const char *order[] = {"R", "G", "B", "A"};
    for (int i = 0; i < 4; i++)
        if (strcmp(s, order[i]) == 0)
            return i;
    return 4;
}

typedef struct in_chan {
    int src; /* index in the file's channel list */
    int layer, comp;
} in_chan;

/* Groups the file's channels into layers. Returns RS_OK or prints. */
static int group_channels(const char *path, const exr_attr_chlist_t *cl, int w, int h, rs_layer **out_layers,
                          int *out_n, in_chan *map)
{
    int nl = 0;
    rs_layer *ls = rs_calloc((size_t)cl->num_channels, sizeof *ls);
    for (int i = 0; i < cl->num_channels; i++) {
        const exr_attr_chlist_entry_t *e = &cl->entries[i];
        const char *full = e->name.str;
        const char *dot = strrchr(full, '.');
        size_t nlen = dot ? (size_t)(dot - full) : 0;
        const char *suffix = dot ? dot + 1 : full;
        const char *why = NULL;
        if (e->pixel_type != EXR_PIXEL_FLOAT && e->pixel_type != EXR_PIXEL_HALF &&
            e->pixel_type != EXR_PIXEL_UINT)
            why = "unknown pixel type";
        else if (e->x_sampling != 1 || e->y_sampling != 1)
            why = "subsampled channels are not supported";
        else if (nlen >= sizeof ls[0].name)
            why = "layer name longer than 63 characters";
        else if (strlen(suffix) >= sizeof ls[0].chan[0] || !suffix[0])
            why = "channel suffix empty or longer than 3 characters";
        int li = -1;
        for (int j = 0; !why && j < nl; j++)
            if (strlen(ls[j].name) == nlen && memcmp(ls[j].name, full, nlen) == 0)
                li = j;
        if (!why && li < 0) {
            li = nl++;
            memcpy(ls[li].name, full, nlen);
            ls[li].name[nlen] = 0;
        }
        if (!why && ls[li].channels == 4)
            why = "more than 4 channels in one layer";
        if (why) {
            rs_error("%s: channel '%s': %s", path, full, why);
            free(ls);
            return RS_ERR;
        }
        rs_layer *l = &ls[li];
        /* insertion by rank; names within one rank already come sorted */
        int pos = l->channels;
        while (pos > 0 && chan_rank(l->chan[pos - 1]) > chan_rank(suffix)) {
            memcpy(l->chan[pos], l->chan[pos - 1], sizeof l->chan[0]);
            pos--;
        }
        snprintf(l->chan[pos], sizeof l->chan[pos], "%s", suffix);
        l->channels++;
        map[i].src = i;
        map[i].layer = li;
    }
    /* final component index of each file channel */
    for (int i = 0; i < cl->num_channels; i++) {
        const char *full = cl->entries[i].name.str;
        const char *dot = strrchr(full, '.');
        const char *suffix = dot ? dot + 1 : full;
        rs_layer *l = &ls[map[i].layer];
        for (int c = 0; c < l->channels; c++)
            if (strcmp(l->chan[c], suffix) == 0)
                map[i].comp = c;
    }
    for (int j = 0; j < nl; j++) {
        ls[j].w = w;
        ls[j].h = h;
        ls[j].data = rs_calloc((size_t)w * (size_t)h * (size_t)ls[j].channels, sizeof(float));
    }
    *out_layers = ls;
    *out_n = nl;
    return RS_OK;
}

static void bind_decode(exr_decode_pipeline_t *dec, rs_layer *ls, const in_chan *map, int nmap,
                        const exr_attr_chlist_t *cl, int row0)
{
    for (int i = 0; i < dec->channel_count; i++) {
        exr_coding_channel_info_t *ci = &dec->channels[i];
        int src = -1;
        if (i < nmap && strcmp(cl->entries[i].name.str, ci->channel_name) == 0)
            src = i;
        for (int j = 0; src < 0 && j < nmap; j++)
            if (strcmp(cl->entries[j].name.str, ci->channel_name) == 0)
                src = j;
        if (src < 0) {
            ci->decode_to_ptr = NULL; /* skipped */
            continue;
        }
        rs_layer *l = &ls[map[src].layer];
        size_t off = (size_t)row0 * (size_t)l->w * (size_t)l->channels + (size_t)map[src].comp;
        ci->user_bytes_per_element = 4;
        ci->user_data_type = EXR_PIXEL_FLOAT;
        ci->user_pixel_stride = 4 * l->channels;
        ci->user_line_stride = 4 * l->channels * l->w;
        ci->decode_to_ptr = (uint8_t *)(l->data + off);
    }
}

/* Our own unpack step. OpenEXR 3.1.5's built-in fast paths for HALF ->
 * FLOAT into interleaved RGBA ("interleave_rev") put the channels in the
 * wrong slots (A,B,G,R), so we convert the decompressed chunk ourselves.
 * Its layout is fixed by the format: for each scanline, for each channel in
 * header order, WIDTH little-endian values (no subsampling: rejected). */
static exr_result_t unpack_chunk(exr_decode_pipeline_t *dec)
{
    const uint8_t *src = dec->unpacked_buffer;
    if (!src && dec->chunk.unpacked_size > 0)
        return EXR_ERR_CORRUPT_CHUNK;
    uint64_t need = 0;
    for (int c = 0; c < dec->channel_count; c++)
        need += (uint64_t)dec->channels[c].bytes_per_element * (uint64_t)dec->channels[c].width *
                (uint64_t)dec->channels[c].height;
    if (need > dec->chunk.unpacked_size)
        return EXR_ERR_CORRUPT_CHUNK;
    for (int y = 0; y < dec->chunk.height; y++) {
        for (int c = 0; c < dec->channel_count; c++) {
            const exr_coding_channel_info_t *ci = &dec->channels[c];
            int bpe = ci->bytes_per_element, w = ci->width;
            uint8_t *dst = ci->decode_to_ptr;
            if (dst) {
                dst += (size_t)y * (size_t)ci->user_line_stride;
                for (int x = 0; x < w; x++, src += bpe, dst += ci->user_pixel_stride) {
                    float v;
                    if (bpe == 2) {
                        v = rs_half_to_float((uint16_t)(src[0] | src[1] << 8));
                    } else {
                        uint32_t u = (uint32_t)src[0] | (uint32_t)src[1] << 8 | (uint32_t)src[2] << 16 |
                                     (uint32_t)src[3] << 24;
                        if (ci->data_type == EXR_PIXEL_UINT)
                            v = (float)u;
                        else
                            memcpy(&v, &u, 4);
                    }
                    memcpy(dst, &v, 4);
                }
            } else {
                src += (size_t)bpe * (size_t)w;
            }
        }
    }
    return EXR_ERR_SUCCESS;
}

static exr_result_t decode_all(exr_context_t ctxt, const exr_attr_box2i_t *dw, rs_layer *ls,
                               const in_chan *map, const exr_attr_chlist_t *cl)
{
    int lines = 0;
    exr_result_t rv = exr_get_scanlines_per_chunk(ctxt, 0, &lines);
    if (rv != EXR_ERR_SUCCESS)
        return rv;
    if (lines < 1)
        return EXR_ERR_CORRUPT_CHUNK;
    exr_decode_pipeline_t dec = EXR_DECODE_PIPELINE_INITIALIZER;
    int started = 0;
    for (int64_t y = dw->min.y; y <= dw->max.y && rv == EXR_ERR_SUCCESS; y += lines) {
        exr_chunk_info_t cinfo;
        rv = exr_read_scanline_chunk_info(ctxt, 0, (int)y, &cinfo);
        if (rv != EXR_ERR_SUCCESS)
            break;
        rv = started ? exr_decoding_update(ctxt, 0, &cinfo, &dec)
                     : exr_decoding_initialize(ctxt, 0, &cinfo, &dec);
        if (rv != EXR_ERR_SUCCESS)
            break;
        started = 1;
        if (cinfo.start_y < dw->min.y || cinfo.start_y + cinfo.height - 1 > dw->max.y) {
            rv = EXR_ERR_CORRUPT_CHUNK;
            break;
        }
        bind_decode(&dec, ls, map, cl->num_channels, cl, cinfo.start_y - dw->min.y);
        /* routines depend on the output layout, which is the same for every
         * chunk; choosing again per chunk is cheap and always valid */
        rv = exr_decoding_choose_default_routines(ctxt, 0, &dec);
        /* NULL means the library reads uncompressed planar data straight
         * into our buffer (one channel per layer); keep that */
        if (rv == EXR_ERR_SUCCESS && dec.unpack_and_convert_fn)
            dec.unpack_and_convert_fn = unpack_chunk;
        if (rv == EXR_ERR_SUCCESS)
            rv = exr_decoding_run(ctxt, 0, &dec);
    }
    if (started)
        exr_decoding_destroy(ctxt, &dec);
    return rv;
}

int rs_exr_read(const char *path, rs_layer **layers, int *n)
{
    *layers = NULL;
    *n = 0;
    exr_io io = {0};
    char *file = rs_read_file(path, &io.len);
    if (!file)
        return RS_ERR;
    io.data = (uint8_t *)file;
    static const uint8_t magic[4] = {0x76, 0x2f, 0x31, 0x01};
    if (io.len < 8 || memcmp(io.data, magic, 4) != 0) {
        rs_error("%s: not an OpenEXR file", path);
        free(file);
        return RS_ERR;
    }
    exr_context_initializer_t init = EXR_DEFAULT_CONTEXT_INITIALIZER;
    init.error_handler_fn = io_error_handler;
    init.user_data = &io;
    init.read_fn = io_read;
    init.size_fn = io_size;
    init.max_image_width = EXR_MAX_DIM;
    init.max_image_height = EXR_MAX_DIM;
    exr_context_t ctxt = NULL;
    exr_result_t rv = exr_start_read(&ctxt, path, &init);
    int ret = RS_ERR, count = 0, nl = 0;
    rs_layer *ls = NULL;
    in_chan *map = NULL;
    const char *why = NULL;
    exr_storage_t storage = EXR_STORAGE_SCANLINE;
    exr_attr_box2i_t dw;
    memset(&dw, 0, sizeof dw);
    const exr_attr_chlist_t *cl = NULL;
    if (rv == EXR_ERR_SUCCESS)
        rv = exr_get_count(ctxt, &count);
    if (rv == EXR_ERR_SUCCESS && count < 1)
        why = "no parts";
    if (rv == EXR_ERR_SUCCESS && !why)
        rv = exr_get_storage(ctxt, 0, &storage);
    if (rv == EXR_ERR_SUCCESS && !why && storage != EXR_STORAGE_SCANLINE)
        why = "not a flat scanline image (tiled or deep parts are not supported)";
    if (rv == EXR_ERR_SUCCESS && !why)
        rv = exr_get_data_window(ctxt, 0, &dw);
    int64_t w = (int64_t)dw.max.x - dw.min.x + 1, h = (int64_t)dw.max.y - dw.min.y + 1;
    if (rv == EXR_ERR_SUCCESS && !why && (w < 1 || h < 1 || w > EXR_MAX_DIM || h > EXR_MAX_DIM))
        why = "data window size out of range";
    if (rv == EXR_ERR_SUCCESS && !why)
        rv = exr_get_channels(ctxt, 0, &cl);
    if (rv == EXR_ERR_SUCCESS && !why && (!cl || cl->num_channels < 1))
        why = "no channels";
    if (rv == EXR_ERR_SUCCESS && !why) {
        map = rs_calloc((size_t)cl->num_channels, sizeof *map);
        if (group_channels(path, cl, (int)w, (int)h, &ls, &nl, map) != RS_OK) {
            free(map);
            if (ctxt)
                exr_finish(&ctxt);
            free(file);
            return RS_ERR;
        }
        rv = decode_all(ctxt, &dw, ls, map, cl);
        if (rv == EXR_ERR_SUCCESS)
            ret = RS_OK;
    }
    free(map);
    if (ctxt)
        exr_finish(&ctxt);
    if (why)
        rs_error("%s: %s", path, why);
    else if (rv != EXR_ERR_SUCCESS)
        rs_error("%s: %s", path, io_message(&io, rv));
    free(file);
    if (ret != RS_OK) {
        for (int j = 0; j < nl; j++)
            free(ls[j].data);
        free(ls);
        return RS_ERR;
    }
    *layers = ls;
    *n = nl;
    return RS_OK;
}
