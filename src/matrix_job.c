/* matrix_job.c — one edge of the matrix graph:
 *
 *   rsmc matrix --job KIND RESULT.json DIR [--expect-fail PASS.ATT] -- rsmc ...
 *
 * runs the command (stdout into RESULT.log, stderr into RESULT.err) and
 * records what came of it in RESULT.json: for gen the manifest's variant
 * key, for run the driver strings and a hash of the images, for a
 * comparison pass/fail, the first diverging pass and the worst error (read
 * from DIR/diff.json or ref.json). The record holds no times, so an
 * unchanged input gives the same bytes and the file is left alone (ninja's
 * restat then skips what depends on it). A comparison that FAILS is a
 * result, not a broken edge: the job exits 0 so that ninja goes on; the
 * summary shows it. Interrupted (SIGINT/SIGTERM reach the whole process
 * group), it waits for the command to clean up its staged folder and exits
 * 128+signal without a record, so the next ninja runs it again.
 *
 *   rsmc matrix --store-golden RUN DEST
 *
 * copies a run folder to DEST (staged) with golden.json: the driver strings
 * and variant key it was made with. */
#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cjson/cJSON.h>

#include "matrix.h"
#include "util.h"

void mx_shell_quote(rs_buf *b, const char *s)
{
    if (*s &&
        strspn(s, "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789_./=+:,@%-") == strlen(s)) {
        rs_buf_puts(b, s);
        return;
    }
    rs_buf_puts(b, "'");
    for (; *s; s++)
        rs_buf_puts(b, *s == '\'' ? "'\\''" : (char[2]){*s, 0});
    rs_buf_puts(b, "'");
}

rs_result mx_write_if_changed(const char *path, const char *text)
{
    size_t len = 0;
    char *old = rs_read_file_quiet(path, &len);
    int same = old && len == strlen(text) && !memcmp(old, text, len);
    free(old);
    if (same)
        return RS_OK;
    char *dir = rs_dirname(path);
    rs_result rc = rs_mkdir_p(dir);
    free(dir);
    return rc == RS_OK ? rs_write_file_atomic(path, text, strlen(text)) : RS_ERR;
}

/* ---- running the command -------------------------------------------------------- */

static volatile sig_atomic_t got_signal;
static void on_signal(int sig)
{
    got_signal = sig;
}

static char *sibling(const char *result, const char *ext)
{
    size_t n = strlen(result);
    if (n > 5 && !strcmp(result + n - 5, ".json"))
        n -= 5;
    return rs_sprintf("%.*s%s", (int)n, result, ext);
}

/* the child's exit status, or -SIGNAL when it (or this process) was signalled */
static int run_child(char **cmd, const char *out_path, const char *err_path)
{
    struct sigaction sa = {0};
    sa.sa_handler = on_signal; /* not SIG_IGN: exec resets handlers, so the child gets the default */
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    sigaction(SIGHUP, &sa, NULL);
    pid_t pid = fork();
    if (pid < 0)
        return 127;
    if (pid == 0) {
        int o = open(out_path, O_WRONLY | O_CREAT | O_TRUNC, 0644),
            e = open(err_path, O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (o < 0 || e < 0 || dup2(o, 1) < 0 || dup2(e, 2) < 0)
            _exit(127);
        execv(cmd[0], cmd);
        fprintf(stderr, "rsmc: %s: cannot run: %s\n", cmd[0], strerror(errno));
        _exit(127);
    }
    int st = 0;
    while (waitpid(pid, &st, 0) < 0 && errno == EINTR)
        ;
    if (WIFSIGNALED(st))
        return -WTERMSIG(st);
    if (got_signal)
        return -got_signal;
    return WIFEXITED(st) ? WEXITSTATUS(st) : 127;
}

static char *first_line(const char *path)
{
    char *t = rs_read_file_quiet(path, NULL);
    if (!t)
        return rs_strdup("");
    t[strcspn(t, "\n")] = 0;
    if (strlen(t) > 400)
        t[400] = 0;
    return t;
}

static cJSON *load_json(const char *dir, const char *name)
{
    char *p = rs_path_join(dir, name);
    char *t = rs_read_file_quiet(p, NULL);
    free(p);
    cJSON *j = t ? cJSON_Parse(t) : NULL;
    free(t);
    return j;
}

static void copy_string(cJSON *dst, const cJSON *src, const char *key)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(src, key);
    if (cJSON_IsString(v))
        cJSON_AddStringToObject(dst, key, v->valuestring);
}

/* ---- what each kind records ------------------------------------------------------- */

static void record_gen(cJSON *r, const char *dir)
{
    cJSON *man = load_json(dir, "manifest.json");
    copy_string(r, man, "variant_key");
    cJSON_Delete(man);
}

static int by_name(const struct dirent **a, const struct dirent **b)
{
    return strcmp((*a)->d_name, (*b)->d_name);
}

/* a hash of the pass images: what a diff of this run reads */
static void hash_images(cJSON *r, const char *dir)
{
    struct dirent **names = NULL;
    int n = scandir(dir, &names, NULL, by_name);
    rs_hasher *h = rs_hasher_create();
    for (int i = 0; i < n; i++) {
        const char *nm = names[i]->d_name;
        size_t l = strlen(nm), len = 0;
        if (l > 4 && !strcmp(nm + l - 4, ".exr")) {
            char *p = rs_path_join(dir, nm), *data = rs_read_file_quiet(p, &len);
            rs_hasher_update(h, nm, l + 1);
            if (data)
                rs_hasher_update(h, data, len);
            free(p), free(data);
        }
        free(names[i]);
    }
    free(names);
    char hex[17];
    rs_hex64(rs_hasher_digest(h), hex);
    rs_hasher_destroy(h);
    cJSON_AddStringToObject(r, "images", hex);
}

static void record_run(cJSON *r, const char *dir)
{
    cJSON *run = load_json(dir, "run.json");
    static const char *const keys[] = {"backend", "api",         "vendor",      "renderer",
                                       "version", "driver_name", "driver_info", "variant_key"};
    for (size_t i = 0; i < RS_COUNT(keys); i++)
        copy_string(r, run, keys[i]);
    cJSON_Delete(run);
    hash_images(r, dir);
}

static double num(const cJSON *o, const char *key)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
    return cJSON_IsNumber(v) ? v->valuedouble : 0;
}

static const char *str(const cJSON *o, const char *key)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
    return cJSON_IsString(v) ? v->valuestring : "";
}

/* the first row over tolerance (pipeline order), the row of largest error,
 * and whether row PASS.ATT (or "*": any) is over */
static int record_rows(cJSON *r, const cJSON *rows, const char *want_over)
{
    const cJSON *row, *worst = NULL, *first = NULL;
    int over = 0;
    cJSON_ArrayForEach(row, rows)
    {
        int bad = strcmp(str(row, "status"), "within") != 0;
        if (bad && !first)
            first = row;
        if (!worst || num(row, "max_error") > num(worst, "max_error"))
            worst = row;
        char name[2 * MX_NAME + 2];
        snprintf(name, sizeof name, "%s.%s", str(row, "pass"), str(row, "attachment"));
        if (bad && want_over && (!strcmp(want_over, "*") || !strcmp(want_over, name)))
            over = 1;
    }
    if (first)
        cJSON_AddStringToObject(r, "first_diverging_pass", str(first, "pass"));
    else
        cJSON_AddNullToObject(r, "first_diverging_pass");
    if (worst) {
        cJSON *w = cJSON_AddObjectToObject(r, "worst");
        cJSON_AddStringToObject(w, "pass", str(worst, "pass"));
        cJSON_AddStringToObject(w, "attachment", str(worst, "attachment"));
        cJSON_AddNumberToObject(w, "max_error", num(worst, "max_error"));
        cJSON_AddNumberToObject(w, "failing_fraction", num(worst, "failing_fraction"));
    }
    return over;
}

/* diff/ref: exit 0 pass, 1 fail; --expect-fail turns it round */
static void record_cmp(cJSON *r, const char *kind, const char *dir, int rc, const char *expect_fail)
{
    cJSON *d = load_json(dir, !strcmp(kind, "ref") ? "ref.json" : "diff.json");
    int over = 0;
    if (d) {
        cJSON_AddNumberToObject(r, "within", num(d, "within"));
        cJSON_AddNumberToObject(r, "over", num(d, "over"));
        over = record_rows(r, cJSON_GetObjectItemCaseSensitive(d, "rows"), expect_fail);
    }
    cJSON_Delete(d);
    const char *st = rc == 0 ? "pass" : rc == 1 ? "fail" : "error";
    if (expect_fail && rc <= 1) {
        cJSON_AddStringToObject(r, "expect", "fail");
        cJSON_AddStringToObject(r, "expect_over", expect_fail);
        st = rc == 1 && over ? "pass" : "fail";
    }
    cJSON_ReplaceItemInObject(r, "status", cJSON_CreateString(st));
}

typedef struct job_args {
    const char *kind, *result, *dir, *expect_fail;
    char **cmd;
} job_args;

static int parse_job(int argc, char **argv, job_args *a)
{
    memset(a, 0, sizeof *a);
    int i = 1;
    if (argc < 5) {
        rs_error("matrix --job: want KIND RESULT.json DIR [--expect-fail PASS.ATT] -- COMMAND...");
        return RS_ERR;
    }
    a->kind = argv[i++], a->result = argv[i++], a->dir = argv[i++];
    if (i + 1 < argc && !strcmp(argv[i], "--expect-fail"))
        a->expect_fail = argv[i + 1], i += 2;
    if (i >= argc || strcmp(argv[i], "--") || i + 1 >= argc) {
        rs_error("matrix --job %s: want -- COMMAND... after DIR", a->kind);
        return RS_ERR;
    }
    a->cmd = argv + i + 1;
    return RS_OK;
}

int mx_job_main(int argc, char **argv)
{
    job_args a;
    if (parse_job(argc, argv, &a) != RS_OK)
        return RS_EXIT_BAD_INPUT;
    char *logp = sibling(a.result, ".log"), *errp = sibling(a.result, ".err"), *dir = rs_dirname(a.result);
    rs_mkdir_p(dir);
    free(dir);
    int rc = run_child(a.cmd, logp, errp);
    if (rc < 0) { /* interrupted: no record, ninja runs it again next time */
        free(logp), free(errp);
        return 128 - rc;
    }
    int is_gen = !strcmp(a.kind, "gen"), is_run = !strcmp(a.kind, "run");
    cJSON *r = cJSON_CreateObject();
    cJSON_AddStringToObject(r, "kind", a.kind);
    cJSON_AddStringToObject(r, "status", rc == 0 ? "ok" : "error");
    cJSON_AddNumberToObject(r, "exit", rc);
    if (rc != 0) {
        char *msg = first_line(errp);
        cJSON_AddStringToObject(r, "message", msg);
        free(msg);
    }
    if ((is_gen || is_run) && rc != 0)
        rs_remove_tree(a.dir); /* no stale folder for the next edge to read */
    else if (is_gen)
        record_gen(r, a.dir);
    else if (is_run)
        record_run(r, a.dir);
    else if (strcmp(a.kind, "store"))
        record_cmp(r, a.kind, a.dir, rc, a.expect_fail);
    char *text = rs_json_text(r);
    cJSON_Delete(r);
    rs_result w = mx_write_if_changed(a.result, text);
    free(text), free(logp), free(errp);
    return w == RS_OK ? 0 : RS_EXIT_BAD_INPUT;
}

/* ---- --store-golden ------------------------------------------------------------------ */

static rs_result copy_tree(const char *from, const char *to)
{
    struct dirent **names = NULL;
    int n = scandir(from, &names, NULL, by_name);
    if (n < 0) {
        rs_error("%s: cannot read folder: %s", from, strerror(errno));
        return RS_ERR;
    }
    rs_result rc = rs_mkdir_p(to);
    for (int i = 0; i < n; i++) {
        const char *nm = names[i]->d_name;
        char *s = rs_path_join(from, nm), *d = rs_path_join(to, nm);
        struct stat st;
        if (rc == RS_OK && nm[0] != '.' && stat(s, &st) == 0) {
            if (S_ISDIR(st.st_mode)) {
                rc = copy_tree(s, d);
            } else {
                size_t len = 0;
                char *data = rs_read_file(s, &len);
                rc = data ? rs_write_file_atomic(d, data, len) : RS_ERR;
                free(data);
            }
        }
        free(s), free(d), free(names[i]);
    }
    free(names);
    return rc;
}

int mx_store_golden_main(int argc, char **argv)
{
    if (argc != 3) {
        rs_error("matrix --store-golden: want RUN DEST");
        return RS_EXIT_BAD_INPUT;
    }
    cJSON *run = load_json(argv[1], "run.json");
    if (!run) {
        rs_error("%s/run.json: cannot read (want a run folder)", argv[1]);
        return RS_EXIT_BAD_INPUT;
    }
    cJSON *g = cJSON_CreateObject();
    cJSON_AddStringToObject(g, "source", argv[1]);
    record_run(g, argv[1]);
    cJSON_Delete(run);
    char *text = rs_json_text(g);
    cJSON_Delete(g);
    rs_stage st = {0};
    rs_result rc = rs_stage_begin(&st, argv[2]);
    if (rc == RS_OK) {
        char *gp = rs_path_join(st.tmp_dir, "golden.json");
        rc = copy_tree(argv[1], st.tmp_dir);
        if (rc == RS_OK)
            rc = rs_write_file_atomic(gp, text, strlen(text));
        free(gp);
        if (rc == RS_OK)
            rc = rs_stage_commit(&st);
        else
            rs_stage_abort(&st);
    }
    free(text);
    return rc == RS_OK ? 0 : RS_EXIT_BAD_INPUT;
}
