/* util.c — see util.h. */
#include "util.h"

#include <assert.h>
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <ftw.h>
#include <math.h>
#include <signal.h>
#include <stdarg.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/syscall.h>
#include <time.h>
#include <unistd.h>
#include <cjson/cJSON.h>
#include <xxhash.h>

const char *rs_result_name(rs_result r)
{
#define RS_RESULT_NAME_(id, name) [id] = name,
    static const char *const names[] = {RS_RESULT_LIST(RS_RESULT_NAME_)};
#undef RS_RESULT_NAME_
    return (unsigned)r < RS_COUNT(names) ? names[r] : "?";
}

/* gen --sweep's workers fail at the same time: the fetch-and-add picks the
 * one caller that prints, so a race can neither print two lines nor lose a
 * count. */
static atomic_int g_errors;

/* One line, written under stderr's lock: the three writes of a line from
 * one thread are not interleaved with another thread's. */
static void print_line(const char *prefix, const char *fmt, va_list ap) RS_PRINTF(2, 0);
static void print_line(const char *prefix, const char *fmt, va_list ap)
{
    flockfile(stderr);
    fputs(prefix, stderr);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    funlockfile(stderr);
}

void rs_error(const char *fmt, ...)
{
    if (atomic_fetch_add(&g_errors, 1) > 0)
        return;
    va_list ap;
    va_start(ap, fmt);
    print_line("rsmc: ", fmt, ap);
    va_end(ap);
}

void rs_error_reset(void)
{
    atomic_store(&g_errors, 0);
}
int rs_error_count(void)
{
    return atomic_load(&g_errors);
}

void rs_warn(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    print_line("rsmc: warning: ", fmt, ap);
    va_end(ap);
}

void rs_log(const char *fmt, ...)
{
    if (!getenv("RSMC_VERBOSE"))
        return;
    va_list ap;
    va_start(ap, fmt);
    print_line("rsmc: ", fmt, ap);
    va_end(ap);
}

static void *oom(size_t n)
{
    fprintf(stderr, "rsmc: out of memory (%zu bytes)\n", n);
    abort();
}

void *rs_malloc(size_t n)
{
    void *p = malloc(n ? n : 1);
    return p ? p : oom(n);
}

void *rs_calloc(size_t n, size_t size)
{
    void *p = calloc(n ? n : 1, size ? size : 1);
    return p ? p : oom(n * size);
}

void *rs_realloc(void *p, size_t n)
{
    void *q = realloc(p, n ? n : 1);
    return q ? q : oom(n);
}

char *rs_strdup(const char *s)
{
    size_t n = strlen(s) + 1;
    char *d = rs_malloc(n);
    memcpy(d, s, n);
    return d;
}

char *rs_sprintf(const char *fmt, ...)
{
    va_list ap, ap2;
    va_start(ap, fmt);
    va_copy(ap2, ap);
    int n = vsnprintf(NULL, 0, fmt, ap);
    va_end(ap);
    char *s = rs_malloc((size_t)n + 1);
    vsnprintf(s, (size_t)n + 1, fmt, ap2);
    va_end(ap2);
    return s;
}

char *rs_read_file_quiet(const char *path, size_t *len)
{
    FILE *f = fopen(path, "rb");
    if (!f)
        return NULL;
    struct stat st;
    if (fstat(fileno(f), &st) != 0 || S_ISDIR(st.st_mode)) {
        fclose(f);
        errno = EISDIR;
        return NULL;
    }
    size_t cap = st.st_size > 0 ? (size_t)st.st_size + 1 : 4096, n = 0;
    char *buf = rs_malloc(cap);
    for (;;) {
        if (n + 1 >= cap) {
            cap *= 2;
            buf = rs_realloc(buf, cap);
        }
        size_t got = fread(buf + n, 1, cap - n - 1, f);
        n += got;
        if (got == 0)
            break;
    }
    int bad = ferror(f);
    fclose(f);
    if (bad) {
        free(buf);
        errno = EIO;
        return NULL;
    }
    buf[n] = 0;
    if (len)
        *len = n;
    return buf;
}

char *rs_read_file(const char *path, size_t *len)
{
    char *s = rs_read_file_quiet(path, len);
    if (!s)
        rs_error("%s: cannot read: %s", path, strerror(errno));
    return s;
}

rs_result rs_write_file_atomic_quiet(const char *path, const void *data, size_t len)
{
    char *tmp = rs_sprintf("%s.tmp-%ld", path, (long)getpid());
    FILE *f = fopen(tmp, "wb");
    if (!f) {
        free(tmp);
        return RS_ERR;
    }
    int ok = fwrite(data, 1, len, f) == len;
    ok &= fflush(f) == 0;
    ok &= fclose(f) == 0;
    if (!ok || rename(tmp, path) != 0) {
        int e = errno;
        unlink(tmp);
        free(tmp);
        errno = e;
        return RS_ERR;
    }
    free(tmp);
    return RS_OK;
}

rs_result rs_write_file_atomic(const char *path, const void *data, size_t len)
{
    if (rs_write_file_atomic_quiet(path, data, len) == RS_OK)
        return RS_OK;
    rs_error("%s: cannot write: %s", path, strerror(errno));
    return RS_ERR;
}

/* set by the interrupt handler while it removes the staged folder; read by
 * gen's worker threads, so an atomic (lock-free, hence signal-safe) rather
 * than a sig_atomic_t, which is only safe within one thread */
static atomic_int g_stage_dying;

rs_result rs_mkdir_p(const char *path)
{
    /* interrupted: other threads (gen's compile pool) must not re-create
     * folders inside the staged folder that the handler is removing */
    if (atomic_load(&g_stage_dying))
        return RS_ERR;
    char *p = rs_strdup(path);
    for (char *s = p + 1; *s; s++) {
        if (*s != '/')
            continue;
        *s = 0;
        if (mkdir(p, 0777) != 0 && errno != EEXIST) {
            rs_error("%s: cannot create folder: %s", p, strerror(errno));
            free(p);
            return RS_ERR;
        }
        *s = '/';
    }
    if (mkdir(p, 0777) != 0 && errno != EEXIST) {
        rs_error("%s: cannot create folder: %s", p, strerror(errno));
        free(p);
        return RS_ERR;
    }
    free(p);
    if (!rs_is_dir(path)) {
        rs_error("%s: cannot create folder: not a directory", path);
        return RS_ERR;
    }
    return RS_OK;
}

static int rm_cb(const char *p, const struct stat *sb, int flag, struct FTW *ftw)
{
    (void)sb;
    (void)flag;
    (void)ftw;
    return remove(p);
}

rs_result rs_remove_tree(const char *path)
{
    struct stat st;
    if (lstat(path, &st) != 0)
        return RS_OK;
    nftw(path, rm_cb, 16, FTW_DEPTH | FTW_PHYS);
    return lstat(path, &st) == 0 ? RS_ERR : RS_OK;
}

int rs_file_exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0;
}

int rs_is_dir(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 && S_ISDIR(st.st_mode);
}

char *rs_path_join(const char *a, const char *b)
{
    if (!a || !*a || b[0] == '/')
        return rs_strdup(b);
    size_t n = strlen(a);
    return rs_sprintf("%s%s%s", a, a[n - 1] == '/' ? "" : "/", b);
}

char *rs_dirname(const char *path)
{
    const char *s = strrchr(path, '/');
    if (!s)
        return rs_strdup(".");
    if (s == path)
        return rs_strdup("/");
    char *d = rs_malloc((size_t)(s - path) + 1);
    memcpy(d, path, (size_t)(s - path));
    d[s - path] = 0;
    return d;
}

const char *rs_basename(const char *path)
{
    const char *s = strrchr(path, '/');
    return s ? s + 1 : path;
}

void rs_extension(const char *path, char *buf, size_t cap)
{
    const char *b = rs_basename(path), *d = strrchr(b, '.');
    size_t i = 0;
    if (d)
        for (d++; *d && i + 1 < cap; d++)
            buf[i++] = (char)((*d >= 'A' && *d <= 'Z') ? *d + 32 : *d);
    buf[i] = 0;
}

/* ---- staged output folders ---------------------------------------------- */

/* atomic for the same reason as g_stage_dying: the handler may run on any
 * thread; the store of 1 also publishes g_stage_tmp to it */
static atomic_int g_stage_active;
static char g_stage_tmp[4096];

/* rm -rf for the signal handler: only async-signal-safe system calls (no
 * malloc, no stdio, no nftw/opendir). The handler used rs_remove_tree, and
 * a SIGINT that landed inside malloc() deadlocked on malloc's lock
 * (tests/cli/interrupt.sh). Entries are read with getdents64 into a stack
 * buffer; passes repeat because removing entries while reading a folder
 * may skip some. */
struct sig_dirent {
    uint64_t d_ino;
    int64_t d_off;
    unsigned short d_reclen;
    unsigned char d_type;
    char d_name[];
};

static void sig_rm_entries(int dfd, int depth)
{
    union {
        char c[2048];
        uint64_t align;
    } buf;
    for (int pass = 0; pass < 64; pass++) {
        int seen = 0, removed = 0;
        long n;
        lseek(dfd, 0, SEEK_SET);
        while ((n = syscall(SYS_getdents64, dfd, buf.c, sizeof buf.c)) > 0) {
            for (long off = 0; off < n;) {
                const struct sig_dirent *e = (const struct sig_dirent *)(buf.c + off);
                off += e->d_reclen;
                const char *name = e->d_name;
                if (name[0] == '.' && (name[1] == '\0' || (name[1] == '.' && name[2] == '\0')))
                    continue;
                seen++;
                if (unlinkat(dfd, name, 0) == 0) {
                    removed++;
                    continue;
                }
                if (depth < 16) {
                    int sub = openat(dfd, name, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
                    if (sub >= 0) {
                        sig_rm_entries(sub, depth + 1);
                        close(sub);
                    }
                }
                if (unlinkat(dfd, name, AT_REMOVEDIR) == 0)
                    removed++;
            }
        }
        if (!seen || !removed)
            break;
    }
}

static void sig_rm_tree(const char *path)
{
    int fd = open(path, O_RDONLY | O_DIRECTORY | O_NOFOLLOW | O_CLOEXEC);
    if (fd >= 0) {
        sig_rm_entries(fd, 0);
        close(fd);
    }
    rmdir(path);
}

static void stage_signal(int sig)
{
    if (atomic_load(&g_stage_active)) {
        /* other threads may still be writing into the folder (gen compiles
         * variants in a pool): remove until it stays gone for 1 ms */
        atomic_store(&g_stage_dying, 1);
        const struct timespec ms = {0, 1000000};
        for (int i = 0, gone = 0; i < 200 && gone < 2; i++) {
            sig_rm_tree(g_stage_tmp);
            gone = access(g_stage_tmp, F_OK) != 0 ? gone + 1 : 0;
            nanosleep(&ms, NULL);
        }
    }
    signal(sig, SIG_DFL);
    raise(sig); /* delivered when the handler returns: the default action */
}

/* Blocks (BLOCK=1) or restores SIGINT and SIGTERM around the renames of a
 * commit, so an interrupt cannot fall between them. */
static void stage_block_signals(int block, sigset_t *old)
{
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGTERM);
    if (block)
        pthread_sigmask(SIG_BLOCK, &set, old);
    else
        pthread_sigmask(SIG_SETMASK, old, NULL);
}

/* The dispositions before rs_stage_begin: restored on release; a signal
 * ignored on entry (nohup, `cmd &` in a script) stays ignored. */
static struct sigaction g_old_int, g_old_term;

static void stage_catch(int sig, struct sigaction *old)
{
    sigaction(sig, NULL, old);
    if (old->sa_handler != SIG_IGN)
        signal(sig, stage_signal);
}

static void stage_release(rs_stage *st)
{
    atomic_store(&g_stage_active, 0);
    sigaction(SIGINT, &g_old_int, NULL);
    sigaction(SIGTERM, &g_old_term, NULL);
    free(st->final_dir);
    free(st->tmp_dir);
    st->final_dir = st->tmp_dir = NULL;
}

/* ---- staging markers ----------------------------------------------------- */

static void host_name(char *buf, size_t cap)
{
    if (gethostname(buf, cap) != 0 || !buf[0])
        snprintf(buf, cap, "?");
    buf[cap - 1] = 0;
    for (char *c = buf; *c; c++)
        if (*c == ' ' || *c == '\t' || *c == '\n')
            *c = '_';
}

rs_result rs_stage_mark(const char *dir)
{
    char host[256], line[320];
    host_name(host, sizeof host);
    int n = snprintf(line, sizeof line, "rsmc-staging %ld %s\n", (long)getpid(), host);
    char *path = rs_path_join(dir, RS_STAGE_MARKER);
    int fd = open(path, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
    free(path);
    if (fd < 0)
        return RS_ERR;
    int ok = write(fd, line, (size_t)n) == (ssize_t)n;
    ok &= close(fd) == 0;
    return ok ? RS_OK : RS_ERR;
}

/* Whether DIR carries the marker of a process of this host that is gone. */
static int stage_is_stale(const char *dir)
{
    char *path = rs_path_join(dir, RS_STAGE_MARKER);
    char *text = rs_read_file_quiet(path, NULL);
    free(path);
    long pid = 0;
    char who[256] = "", host[256], nl = 0;
    int ok = text && sscanf(text, "rsmc-staging %ld %255s%c", &pid, who, &nl) == 3 && nl == '\n';
    free(text);
    if (!ok || pid <= 0 || pid > 0x7fffffffL || pid == (long)getpid())
        return 0;
    host_name(host, sizeof host);
    if (strcmp(who, host) != 0) /* another machine's PID means nothing here */
        return 0;
    return kill((pid_t)pid, 0) != 0 && errno == ESRCH;
}

/* NAME is BASE.tmp-* or BASE.old-* (BASE NULL: any NAME.tmp-*). */
static int stage_name(const char *name, const char *base)
{
    if (!base)
        return strstr(name, ".tmp-") != NULL;
    size_t n = strlen(base);
    return !strncmp(name, base, n) && (!strncmp(name + n, ".tmp-", 5) || !strncmp(name + n, ".old-", 5));
}

int rs_stage_sweep(const char *parent, const char *base)
{
    DIR *d = opendir(parent);
    if (!d)
        return 0;
    char **names = NULL;
    size_t n = 0;
    for (struct dirent *e; (e = readdir(d));)
        if (stage_name(e->d_name, base)) {
            names = rs_realloc(names, (n + 1) * sizeof *names);
            names[n++] = rs_strdup(e->d_name);
        }
    closedir(d);
    int removed = 0;
    for (size_t i = 0; i < n; i++) {
        char *path = rs_path_join(parent, names[i]);
        struct stat st;
        if (lstat(path, &st) == 0 && S_ISDIR(st.st_mode) && stage_is_stale(path) &&
            rs_remove_tree(path) == RS_OK)
            removed++;
        free(path);
        free(names[i]);
    }
    free(names);
    return removed;
}

rs_result rs_stage_begin(rs_stage *st, const char *final_dir)
{
    st->final_dir = rs_strdup(final_dir);
    size_t n = strlen(st->final_dir);
    while (n > 1 && st->final_dir[n - 1] == '/')
        st->final_dir[--n] = 0;
    st->tmp_dir = rs_sprintf("%s.tmp-%ld", st->final_dir, (long)getpid());
    char *parent = rs_dirname(st->final_dir);
    if (rs_mkdir_p(parent) != RS_OK) {
        free(parent);
        free(st->final_dir);
        free(st->tmp_dir);
        st->final_dir = st->tmp_dir = NULL;
        return RS_ERR;
    }
    int swept = rs_stage_sweep(parent, rs_basename(st->final_dir));
    if (swept)
        rs_log("%s: removed %d staging folder(s) of processes that are gone", st->final_dir, swept);
    free(parent);
    rs_remove_tree(st->tmp_dir);
    /* the handler is in place before the folder exists: no window where an
     * interrupt leaves it behind */
    snprintf(g_stage_tmp, sizeof g_stage_tmp, "%s", st->tmp_dir);
    atomic_store(&g_stage_active, 1);
    stage_catch(SIGINT, &g_old_int);
    stage_catch(SIGTERM, &g_old_term);
    if (rs_mkdir_p(st->tmp_dir) != RS_OK) {
        stage_release(st);
        return RS_ERR;
    }
    if (rs_stage_mark(st->tmp_dir) != RS_OK) {
        rs_error("%s: cannot write: %s", st->tmp_dir, strerror(errno));
        rs_stage_abort(st);
        return RS_ERR;
    }
    return RS_OK;
}

rs_result rs_stage_commit(rs_stage *st)
{
    char *old = NULL;
    rs_result rc = RS_OK;
    sigset_t mask;
    stage_block_signals(1, &mask);
    /* the marker goes first: the output never holds it (a SIGKILL right
     * here leaves the one folder no later sweep removes) */
    char *marker = rs_path_join(st->tmp_dir, RS_STAGE_MARKER);
    unlink(marker);
    free(marker);
    if (rs_file_exists(st->final_dir)) {
        old = rs_sprintf("%s.old-%ld", st->final_dir, (long)getpid());
        rs_remove_tree(old);
        if (rename(st->final_dir, old) != 0) {
            rs_error("%s: cannot replace: %s", st->final_dir, strerror(errno));
            rc = RS_ERR;
        } else {
            rs_stage_mark(old); /* killed while it is removed: the next sweep does it */
        }
    }
    if (rc == RS_OK && rename(st->tmp_dir, st->final_dir) != 0) {
        rs_error("%s: cannot write: %s", st->final_dir, strerror(errno));
        if (old && rename(old, st->final_dir) == 0) {
            char *m = rs_path_join(st->final_dir, RS_STAGE_MARKER);
            unlink(m);
            free(m);
        }
        rc = RS_ERR;
    }
    if (rc != RS_OK)
        rs_remove_tree(st->tmp_dir);
    if (old) {
        rs_remove_tree(old);
        free(old);
    }
    stage_release(st);
    stage_block_signals(0, &mask); /* a pending interrupt acts now: SIG_DFL */
    return rc;
}

void rs_stage_abort(rs_stage *st)
{
    if (st->tmp_dir)
        rs_remove_tree(st->tmp_dir);
    stage_release(st);
}

/* ---- hashing ------------------------------------------------------------- */

uint64_t rs_hash64(const void *data, size_t len, uint64_t seed)
{
    return XXH3_64bits_withSeed(data, len, seed);
}

void rs_hex64(uint64_t h, char out[17])
{
    snprintf(out, 17, "%016llx", (unsigned long long)h);
}

struct rs_hasher {
    XXH3_state_t *st;
};

rs_hasher *rs_hasher_create(void)
{
    rs_hasher *h = rs_malloc(sizeof *h);
    h->st = XXH3_createState();
    if (!h->st)
        oom(64);
    XXH3_64bits_reset(h->st);
    return h;
}

void rs_hasher_update(rs_hasher *h, const void *data, size_t len)
{
    XXH3_64bits_update(h->st, data, len);
}
uint64_t rs_hasher_digest(const rs_hasher *h)
{
    return XXH3_64bits_digest(h->st);
}

void rs_hasher_destroy(rs_hasher *h)
{
    if (!h)
        return;
    XXH3_freeState(h->st);
    free(h);
}

double rs_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

/* ---- half floats ----------------------------------------------------------- */

float rs_half_to_float(uint16_t h)
{
    uint32_t sign = (uint32_t)(h >> 15) << 31, exp = (h >> 10) & 31, man = h & 1023, bits;
    if (exp == 0) {
        if (man == 0) {
            bits = sign;
        } else {
            float f = ldexpf((float)man, -24);
            return sign ? -f : f;
        }
    } else if (exp == 31) {
        bits = sign | 0x7f800000u | (man << 13);
    } else {
        bits = sign | ((exp + 112) << 23) | (man << 13);
    }
    float f;
    memcpy(&f, &bits, 4);
    return f;
}

uint16_t rs_float_to_half(float f)
{
    uint32_t x;
    memcpy(&x, &f, 4);
    uint32_t sign = (x >> 16) & 0x8000u;
    uint32_t ax = x & 0x7fffffffu;
    if (ax >= 0x7f800000u)
        return (uint16_t)(sign | 0x7c00u | (ax > 0x7f800000u ? 0x200u : 0));
    if (ax >= 0x477ff000u) /* rounds to >= 65520: overflow */
        return (uint16_t)(sign | 0x7c00u);
    if (ax < 0x38800000u) { /* subnormal half or zero */
        float a;
        memcpy(&a, &ax, 4);
        float v = a * 16777216.0f; /* 2^24 */
        uint32_t m = (uint32_t)lrintf(v);
        return (uint16_t)(sign | m);
    }
    uint32_t e = ((ax >> 23) - 112) << 10, m = (ax >> 13) & 1023u;
    uint32_t h = e | m, rest = ax & 0x1fffu;
    if (rest > 0x1000u || (rest == 0x1000u && (h & 1u)))
        h++;
    return (uint16_t)(sign | h);
}

char *rs_fmt_float(char buf[32], float f)
{
    assert(isfinite(f));
    for (int prec = 1; prec <= 9; prec++) {
        snprintf(buf, 32, "%.*g", prec, (double)f);
        if (strtof(buf, NULL) == f)
            break;
    }
    if (!strpbrk(buf, ".eEn"))
        strcat(buf, ".0");
    return buf;
}

float rs_float_from_text_double(double d)
{
    if (!(fabs(d) <= 3.4028234663852886e38))
        return d > 0 ? INFINITY : -INFINITY;
    float f0 = (float)d;
    float cand[3] = {f0, nextafterf(f0, -INFINITY), nextafterf(f0, INFINITY)};
    for (int i = 0; i < 3; i++) {
        char t[32];
        if (isfinite(cand[i]) && strtod(rs_fmt_float(t, cand[i]), NULL) == d)
            return cand[i];
    }
    return f0;
}

rs_result rs_parse_double(const char *s, double *out)
{
    if (!s)
        return RS_ERR;
    while (*s == ' ' || *s == '\t')
        s++;
    if (!*s)
        return RS_ERR;
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (end == s || errno == ERANGE || !isfinite(v))
        return RS_ERR;
    while (*end == ' ' || *end == '\t' || *end == '\r' || *end == '\n')
        end++;
    if (*end)
        return RS_ERR;
    *out = v;
    return RS_OK;
}

rs_result rs_parse_long(const char *s, long *out)
{
    if (!s)
        return RS_ERR;
    while (*s == ' ' || *s == '\t')
        s++;
    if (!*s)
        return RS_ERR;
    char *end;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (end == s || errno == ERANGE)
        return RS_ERR;
    while (*end == ' ' || *end == '\t' || *end == '\r' || *end == '\n')
        end++;
    if (*end)
        return RS_ERR;
    *out = v;
    return RS_OK;
}

void rs_buf_append(rs_buf *b, const char *s, size_t n)
{
    if (b->len + n + 1 > b->cap) {
        b->cap = (b->len + n + 1) * 2;
        b->data = rs_realloc(b->data, b->cap);
    }
    memcpy(b->data + b->len, s, n);
    b->len += n;
    b->data[b->len] = 0;
}

void rs_buf_puts(rs_buf *b, const char *s)
{
    rs_buf_append(b, s, strlen(s));
}

void rs_buf_printf(rs_buf *b, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    int n = vsnprintf(NULL, 0, fmt, ap);
    va_end(ap);
    if (b->len + (size_t)n + 1 > b->cap) {
        b->cap = (b->len + (size_t)n + 1) * 2;
        b->data = rs_realloc(b->data, b->cap);
    }
    va_start(ap, fmt);
    vsnprintf(b->data + b->len, (size_t)n + 1, fmt, ap);
    va_end(ap);
    b->len += (size_t)n;
}

void rs_buf_free(rs_buf *b)
{
    free(b->data);
    b->data = NULL;
    b->len = b->cap = 0;
}

int rs_has_word(const char *list, const char *w)
{
    size_t n = strlen(w);
    for (const char *p = list; n && (p = strstr(p, w)); p += n)
        if ((p == list || p[-1] == ' ' || p[-1] == '\t') && (p[n] == ' ' || p[n] == '\t' || !p[n]))
            return 1;
    return 0;
}

int rs_split_words(char *buf, const char *sep, char **words, int max)
{
    int n = 0;
    char *save = NULL;
    for (char *tok = strtok_r(buf, sep, &save); tok; tok = strtok_r(NULL, sep, &save)) {
        if (n == max)
            return max + 1;
        words[n++] = tok;
    }
    return n;
}

void rs_buf_put_escaped(rs_buf *b, const char *s, int drop_controls)
{
    for (; *s; s++) {
        switch (*s) {
        case '<':
            rs_buf_puts(b, "&lt;");
            break;
        case '>':
            rs_buf_puts(b, "&gt;");
            break;
        case '&':
            rs_buf_puts(b, "&amp;");
            break;
        case '"':
            rs_buf_puts(b, "&quot;");
            break;
        default:
            if (!drop_controls || (unsigned char)*s >= 0x20 || *s == '\t')
                rs_buf_append(b, s, 1);
        }
    }
}

char *rs_json_text(const cJSON *j)
{
    char *txt = cJSON_Print(j);
    char *out = rs_sprintf("%s\n", txt ? txt : "null");
    cJSON_free(txt);
    return out;
}

rs_result rs_write_json(const char *path, const cJSON *j)
{
    char *text = rs_json_text(j);
    rs_result rc = rs_write_file_atomic(path, text, strlen(text));
    free(text);
    return rc;
}
