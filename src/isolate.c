/* isolate.c — see isolate.h. Linux: memfd_create, prctl(PR_SET_PDEATHSIG). */
#define _GNU_SOURCE
#include "isolate.h"

#include <errno.h>
#include <fcntl.h>
#include <malloc.h>
#include <poll.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/resource.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define RS_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
#define RS_SANITIZED 1
#endif
#endif

int rs_isolate_sanitized(void)
{
#ifdef RS_SANITIZED
    return 1;
#else
    return 0;
#endif
}

const char *rs_isolate_status_name(rs_isolate_status s)
{
#define RS_ISOLATE_NAME_(id, name) [id] = name,
    static const char *const names[] = {RS_ISOLATE_STATUS_LIST(RS_ISOLATE_NAME_)};
#undef RS_ISOLATE_NAME_
    return (unsigned)s < RS_COUNT(names) ? names[s] : "?";
}

/* A warm child is replaced after this many calls: what the code it runs
 * leaks (assimp does, on some bad files) stays bounded. */
#define WARM_CALLS 1000
#define MAX_REQUEST (64u << 20)
#define MAX_MESSAGES (64u << 10)
/* The child's exit status when its sanitizer allocation hook ended it. */
#define EXIT_NO_MEMORY 86

#define REQ_MAGIC 0x31515352u /* "RSQ1" */
#define ANS_MAGIC 0x31415352u /* "RSA1" */
typedef struct req_head {
    uint32_t magic, len;
} req_head;
typedef struct ans_head {
    uint32_t magic;
    int32_t rc;
    uint64_t len;
} ans_head;

struct rs_isolate {
    rs_isolate_fn fn;
    void *ctx;
    int warm;
    pthread_mutex_t lock;
    pid_t pid;             /* the child, 0 when none */
    int sock;              /* the parent's end of the child's socket */
    int answer_fd;         /* memory file: the answer of the last call */
    int messages_fd;       /* memory file: the child's stderr */
    unsigned calls;        /* calls the current child served */
    rs_isolate_limits lim; /* those the current child was started with */
};

/* ---- the sanitizers' allocation hook ---------------------------------- */

#ifdef RS_SANITIZED
/* Declared here rather than from <sanitizer/allocator_interface.h>, which
 * not every compiler installs; the sanitizer runtimes define them all. */
void __sanitizer_malloc_hook(const volatile void *ptr, size_t size);
size_t __sanitizer_get_current_allocated_bytes(void);
void __sanitizer_set_death_callback(void (*callback)(void));

static int g_child;         /* this process is an isolate's child */
static size_t g_heap_limit; /* live heap bytes the child may reach; 0: no limit */

/* Runs after each allocation, in every process; acts only in a child.
 *
 * The sanitizers map every large allocation afresh (and unmap it when it
 * is freed), so each one is page-faulted in 4 KiB at a time: assimp's OBJ
 * reader takes a 16 MiB buffer per file and fills it twice, 4096 faults
 * that made an ASan child spend 10 to 60 ms on an OBJ of 18 bytes
 * (fuzz_model). Huge pages (transparent huge pages are on request, madvise,
 * here) take 8.
 *
 * The limit: the allocator's statistics cost a lock, so they are read for
 * every large allocation and every 256th small one. */
void __sanitizer_malloc_hook(const volatile void *ptr, size_t size)
{
    static unsigned small;
    if (!g_child)
        return;
    if (size >= (2u << 20)) {
        uintptr_t page = (uintptr_t)sysconf(_SC_PAGESIZE), b = ((uintptr_t)ptr + page - 1) & ~(page - 1),
                  e = ((uintptr_t)ptr + size) & ~(page - 1);
        if (e > b)
            madvise((void *)b, e - b, MADV_HUGEPAGE);
    }
    if (!g_heap_limit || (size < (1u << 20) && (++small & 255u)))
        return;
    if (__sanitizer_get_current_allocated_bytes() > g_heap_limit) {
        static const char msg[] = "rsmc: out of memory (over the isolated child's allowance)\n";
        ssize_t w = write(2, msg, sizeof msg - 1);
        (void)w;
        _exit(EXIT_NO_MEMORY);
    }
}
#endif

/* ---- I/O helpers ----------------------------------------------------------- */

enum { IO_READ, IO_WRITE, IO_SEND };

/* All N bytes, through EINTR: 0, or -1 (EOF or an error). IO_SEND is
 * send() without SIGPIPE, for a socket whose child may be gone. */
static int io_full(int fd, void *buf, size_t n, int op)
{
    char *p = buf;
    while (n) {
        ssize_t r = op == IO_READ    ? read(fd, p, n)
                    : op == IO_WRITE ? write(fd, p, n)
                                     : send(fd, p, n, MSG_NOSIGNAL);
        if (r < 0 && errno == EINTR)
            continue;
        if (r <= 0)
            return -1;
        p += r;
        n -= (size_t)r;
    }
    return 0;
}

static int read_full(int fd, void *buf, size_t n)
{
    return io_full(fd, buf, n, IO_READ);
}

static int send_full(int fd, const void *buf, size_t n)
{
    return io_full(fd, (void *)buf, n, IO_SEND);
}

int rs_isolate_write(int fd, const void *data, size_t n)
{
    return io_full(fd, (void *)data, n, IO_WRITE);
}

static int memory_file(const char *name)
{
    int fd = memfd_create(name, MFD_CLOEXEC);
    if (fd < 0) /* no memfd (an old kernel): an unnamed file in /tmp */
        fd = open("/tmp", O_TMPFILE | O_RDWR | O_CLOEXEC, 0600);
    return fd;
}

#ifndef RS_SANITIZED
static uint64_t address_space_now(void)
{
    FILE *f = fopen("/proc/self/statm", "r");
    unsigned long long pages = 0;
    if (f) {
        if (fscanf(f, "%llu", &pages) != 1)
            pages = 0;
        fclose(f);
    }
    return (uint64_t)pages * (uint64_t)sysconf(_SC_PAGESIZE);
}
#endif

/* ---- the child ---------------------------------------------------------------- */

static void child_setup(rs_isolate *iso, pid_t parent)
{
    /* the default action for every signal a handler of the parent's may
     * catch (a crash handler must not run here: it would report the
     * parent's state, or save a fuzzer artifact), and none blocked */
    static const int sigs[] = {SIGSEGV, SIGBUS,  SIGILL,  SIGFPE,  SIGABRT, SIGTRAP, SIGSYS,
                               SIGINT,  SIGTERM, SIGHUP,  SIGQUIT, SIGALRM, SIGPROF, SIGVTALRM,
                               SIGUSR1, SIGUSR2, SIGPIPE, SIGXFSZ, SIGXCPU, SIGCHLD};
    for (size_t i = 0; i < RS_COUNT(sigs); i++)
        signal(sigs[i], SIG_DFL);
    sigset_t none;
    sigemptyset(&none);
    sigprocmask(SIG_SETMASK, &none, NULL);
    prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (getppid() != parent) /* the parent went before the line above */
        _exit(0);
    struct rlimit core = {0, 0};
    setrlimit(RLIMIT_CORE, &core);
    if (iso->lim.memory_bytes) {
#ifdef RS_SANITIZED
        g_heap_limit = __sanitizer_get_current_allocated_bytes() + iso->lim.memory_bytes;
#else
        uint64_t as = address_space_now() + iso->lim.memory_bytes;
        struct rlimit r = {(rlim_t)as, (rlim_t)as};
        setrlimit(RLIMIT_AS, &r);
#endif
    }
#ifdef RS_SANITIZED
    g_child = 1;
    /* a sanitizer report here ends the child, not the parent's run:
     * no callback of the parent's (libFuzzer saves a "crash-" artifact) */
    __sanitizer_set_death_callback(NULL);
#endif
#if !defined(RS_SANITIZED) && defined(M_TRIM_THRESHOLD) && defined(M_MMAP_THRESHOLD)
    /* a warm child keeps what it freed for the next call: glibc would hand
     * the heap top back and fault it in again each time (assimp's readers
     * take a fresh buffer per file, 1 MiB for a PLY, 16 MiB for an OBJ:
     * that made a small PLY's load 3.5 times as long, measured) */
    mallopt(M_TRIM_THRESHOLD, 256 << 20);
    mallopt(M_MMAP_THRESHOLD, 32 << 20);
#endif
    int null = open("/dev/null", O_WRONLY);
    if (null >= 0) {
        dup2(null, 1);
        close(null);
    }
    dup2(iso->messages_fd, 2);
}

static void child_main(rs_isolate *iso, int sock)
{
    for (;;) {
        req_head h;
        if (read_full(sock, &h, sizeof h) != 0 || h.magic != REQ_MAGIC || h.len > MAX_REQUEST)
            _exit(0); /* the parent closed the socket: done */
        char *req = malloc(h.len ? h.len : 1);
        if (!req || read_full(sock, req, h.len) != 0)
            _exit(0);
        if (ftruncate(iso->answer_fd, 0) != 0 || ftruncate(2, 0) != 0)
            _exit(1);
        lseek(iso->answer_fd, 0, SEEK_SET);
        lseek(2, 0, SEEK_SET);
        rs_error_reset();
        int rc = iso->fn(req, h.len, iso->answer_fd, iso->ctx);
        free(req);
        struct stat st;
        if (fstat(iso->answer_fd, &st) != 0)
            _exit(1);
        ans_head a = {ANS_MAGIC, rc, (uint64_t)st.st_size};
        if (rs_isolate_write(sock, &a, sizeof a) != 0 || !iso->warm)
            _exit(0);
    }
}

/* ---- the parent ------------------------------------------------------------------ */

rs_isolate *rs_isolate_create(rs_isolate_fn fn, void *ctx, int warm)
{
    rs_isolate *iso = rs_calloc(1, sizeof *iso);
    iso->fn = fn;
    iso->ctx = ctx;
    iso->warm = warm;
    iso->sock = iso->answer_fd = iso->messages_fd = -1;
    pthread_mutex_init(&iso->lock, NULL);
    return iso;
}

/* waitpid without EINTR; the raw status */
static int reap(pid_t pid)
{
    int st = 0;
    while (waitpid(pid, &st, 0) < 0) {
        if (errno != EINTR)
            return 0;
    }
    return st;
}

static void stop_child(rs_isolate *iso)
{
    if (iso->sock >= 0)
        close(iso->sock);
    iso->sock = -1;
    if (iso->pid > 0) {
        kill(iso->pid, SIGKILL);
        reap(iso->pid);
    }
    iso->pid = 0;
    iso->calls = 0;
}

static int start_child(rs_isolate *iso, const rs_isolate_limits *lim)
{
    if (iso->answer_fd < 0)
        iso->answer_fd = memory_file("rsmc-isolate-answer");
    if (iso->messages_fd < 0)
        iso->messages_fd = memory_file("rsmc-isolate-messages");
    if (iso->answer_fd < 0 || iso->messages_fd < 0)
        return -1;
    int sv[2];
    if (socketpair(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0, sv) != 0)
        return -1;
    iso->lim = *lim;
    /* nothing of ours buffered for the child to write out again */
    fflush(stdout);
    fflush(stderr);
    pid_t parent = getpid();
    pid_t pid = fork();
    if (pid < 0) {
        int e = errno;
        close(sv[0]);
        close(sv[1]);
        errno = e;
        return -1;
    }
    if (pid == 0) {
        close(sv[0]);
        child_setup(iso, parent);
        child_main(iso, sv[1]);
        _exit(0);
    }
    close(sv[1]);
    iso->sock = sv[0];
    iso->pid = pid;
    iso->calls = 0;
    return 0;
}

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + ts.tv_nsec * 1e-9;
}

/* Waits until END (CLOCK_MONOTONIC seconds; <= 0: no end) for the answer
 * head: 1 got it, 0 EOF (the child is gone), -1 timeout. EINTR (libFuzzer's
 * timer, say) just waits on. */
static int wait_answer(int sock, double end, ans_head *a)
{
    for (;;) {
        struct timespec ts, *tp = NULL;
        if (end > 0) {
            double left = end - now_s();
            if (left <= 0)
                return -1;
            ts.tv_sec = (time_t)left;
            ts.tv_nsec = (long)((left - (double)ts.tv_sec) * 1e9);
            tp = &ts;
        }
        struct pollfd p = {.fd = sock, .events = POLLIN};
        int n = ppoll(&p, 1, tp, NULL);
        if (n < 0 && errno == EINTR)
            continue;
        if (n < 0)
            return 0;
        if (n == 0)
            continue; /* the loop checks the time */
        return read_full(sock, a, sizeof *a) == 0 ? 1 : 0;
    }
}

static char *read_messages(int fd)
{
    struct stat st;
    size_t n = 0;
    if (fd >= 0 && fstat(fd, &st) == 0 && st.st_size > 0)
        n = (size_t)st.st_size < MAX_MESSAGES ? (size_t)st.st_size : MAX_MESSAGES;
    char *m = rs_malloc(n + 1);
    ssize_t r = n ? pread(fd, m, n, 0) : 0;
    m[r > 0 ? r : 0] = '\0';
    /* a NUL the child wrote would end the text early: keep the rest */
    for (ssize_t i = 0; i < r; i++)
        if (m[i] == '\0')
            m[i] = '?';
    return m;
}

/* The child's own words for "out of memory": rs_malloc's, libstdc++'s
 * uncaught std::bad_alloc, ASan's allocator reports. */
static int says_no_memory(const char *m)
{
    return strstr(m, "rsmc: out of memory") || strstr(m, "std::bad_alloc") ||
           strstr(m, "allocation-size-too-big") || strstr(m, "out-of-memory") ||
           strstr(m, "allocator is out of memory");
}

static int same_limits(const rs_isolate_limits *a, const rs_isolate_limits *b)
{
    return a->memory_bytes == b->memory_bytes; /* the timeout is the parent's */
}

rs_isolate_status rs_isolate_call(rs_isolate *iso, const void *req, size_t len, const rs_isolate_limits *lim,
                                  rs_isolate_reply *out)
{
    memset(out, 0, sizeof *out);
    out->answer_fd = -1;
    rs_isolate_limits none = {0};
    if (!lim)
        lim = &none;
    if (len > MAX_REQUEST) {
        out->status = RS_ISOLATE_FAILED;
        out->err = E2BIG;
        out->messages = rs_strdup("");
        return out->status;
    }
    /* the time runs from here: a fork and the request count */
    double end = lim->timeout_s > 0 ? now_s() + lim->timeout_s : 0;
    pthread_mutex_lock(&iso->lock);
    if (iso->pid && (!same_limits(&iso->lim, lim) || iso->calls >= WARM_CALLS))
        stop_child(iso);
    int sent = 0;
    /* twice: a warm child may have died since the last call */
    for (int attempt = 0; attempt < 2 && !sent; attempt++) {
        if (!iso->pid && start_child(iso, lim) != 0) {
            out->err = errno;
            break;
        }
        req_head h = {REQ_MAGIC, (uint32_t)len};
        if (send_full(iso->sock, &h, sizeof h) == 0 && send_full(iso->sock, req, len) == 0)
            sent = 1;
        else {
            out->err = errno;
            stop_child(iso);
        }
    }
    if (!sent) {
        out->status = RS_ISOLATE_FAILED;
        out->messages = rs_strdup("");
        pthread_mutex_unlock(&iso->lock);
        return out->status;
    }
    iso->calls++;
    ans_head a;
    int got = wait_answer(iso->sock, end, &a);
    struct stat st;
    if (got == 1) {
        if (a.magic != ANS_MAGIC || fstat(iso->answer_fd, &st) != 0 || a.len > (uint64_t)st.st_size) {
            out->status = RS_ISOLATE_FAILED;
            out->err = EPROTO;
        } else {
            out->status = RS_ISOLATE_DONE;
            out->rc = a.rc;
            out->len = a.len;
            out->answer_fd = iso->answer_fd;
        }
        if (!iso->warm || out->status != RS_ISOLATE_DONE)
            stop_child(iso); /* fork-per-call: it is ending anyway */
    } else {
        if (got < 0) {
            out->status = RS_ISOLATE_TIMEOUT;
            kill(iso->pid, SIGKILL);
        }
        /* EOF: the child is ending; SIGKILL does not change how it ended */
        close(iso->sock);
        iso->sock = -1;
        kill(iso->pid, SIGKILL);
        int ws = reap(iso->pid);
        iso->pid = 0;
        if (got == 0) {
            if (WIFSIGNALED(ws)) {
                out->status = RS_ISOLATE_CRASHED;
                out->sig = WTERMSIG(ws);
            } else {
                out->status = RS_ISOLATE_EXITED;
                out->exit_code = WIFEXITED(ws) ? WEXITSTATUS(ws) : -1;
            }
        }
    }
    out->messages = read_messages(iso->messages_fd);
    if ((out->status == RS_ISOLATE_CRASHED || out->status == RS_ISOLATE_EXITED) &&
        (out->exit_code == EXIT_NO_MEMORY || says_no_memory(out->messages)))
        out->status = RS_ISOLATE_NO_MEMORY;
    pthread_mutex_unlock(&iso->lock);
    return out->status;
}

void rs_isolate_reply_free(rs_isolate_reply *r)
{
    free(r->messages);
    memset(r, 0, sizeof *r);
    r->answer_fd = -1;
}

void rs_isolate_destroy(rs_isolate *iso)
{
    if (!iso)
        return;
    pthread_mutex_lock(&iso->lock);
    stop_child(iso);
    pthread_mutex_unlock(&iso->lock);
    if (iso->answer_fd >= 0)
        close(iso->answer_fd);
    if (iso->messages_fd >= 0)
        close(iso->messages_fd);
    pthread_mutex_destroy(&iso->lock);
    free(iso);
}
