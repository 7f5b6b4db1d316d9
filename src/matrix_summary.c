/* matrix_summary.c — the merged result of a matrix:
 *
 *   rsmc matrix --summarize DIR        the graph's last edge: DIR/plan.json
 *                                      and every job's result file
 *   rsmc matrix --merge DIR... -o OUT  shards' (or machines') summaries
 *
 * write OUT/summary.json, OUT/junit.xml (one test case per comparison) and
 * OUT/summary.html (a grid: rows SCENE/VARIANT/MODE, columns the checks;
 * each cell links its comparison's report.html). Entries are sorted by id
 * and hold no times or machine paths beyond the report links, so the merge
 * of the shards of a matrix equals its unsharded summary but for those
 * links. --summarize exits 0 (a failing comparison is a result); --merge
 * exits 1 when a comparison did not pass or a job failed. */
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "matrix.h"
#include "util.h"

static cJSON *read_json(const char *path, int quiet)
{
    char *t = quiet ? rs_read_file_quiet(path, NULL) : rs_read_file(path, NULL);
    cJSON *j = t ? cJSON_Parse(t) : NULL;
    if (t && !j)
        rs_error("%s: not valid JSON", path);
    free(t);
    return j;
}

static const char *jstr(const cJSON *o, const char *key)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
    return cJSON_IsString(v) ? v->valuestring : "";
}

static int is_comparison(const char *kind)
{
    return strcmp(kind, "gen") && strcmp(kind, "run") && strcmp(kind, "store");
}

/* PREFIX/PATH when PATH exists under DIR, else NULL */
static void add_link(cJSON *e, const char *key, const char *dir, const char *prefix, const char *path)
{
    char *abs = rs_path_join(dir, path);
    if (rs_file_exists(abs)) {
        char *rel = *prefix ? rs_path_join(prefix, path) : rs_strdup(path);
        cJSON_AddStringToObject(e, key, rel);
        free(rel);
    }
    free(abs);
}

static char *sibling(const char *result, const char *ext)
{
    size_t n = strlen(result);
    return rs_sprintf("%.*s%s", (int)(n > 5 ? n - 5 : n), result, ext);
}

/* one plan entry and its result file -> a summary entry */
static cJSON *entry_of(const cJSON *pj, const char *dir)
{
    cJSON *e = cJSON_CreateObject();
    static const char *const keys[] = {"id", "kind", "row", "column"};
    for (size_t i = 0; i < RS_COUNT(keys); i++)
        cJSON_AddStringToObject(e, keys[i], jstr(pj, keys[i]));
    char *rp = rs_path_join(dir, jstr(pj, "result"));
    cJSON *r = read_json(rp, 1);
    free(rp);
    cJSON_AddStringToObject(e, "status", r ? jstr(r, "status") : "not run");
    const cJSON *item;
    cJSON_ArrayForEach(item, r)
    {
        if (strcmp(item->string, "kind") && strcmp(item->string, "status"))
            cJSON_AddItemToObject(e, item->string, cJSON_Duplicate(item, 1));
    }
    cJSON_Delete(r);
    char *err = sibling(jstr(pj, "result"), ".err"), *rep = rs_path_join(jstr(pj, "dir"), "report.html");
    if (is_comparison(jstr(pj, "kind")))
        add_link(e, "report", dir, "", rep);
    add_link(e, "log", dir, "", err);
    free(err), free(rep);
    return e;
}

static int by_id(const void *a, const void *b)
{
    return strcmp(jstr(*(cJSON *const *)a, "id"), jstr(*(cJSON *const *)b, "id"));
}

/* sorted by id, duplicates (a run two shards both needed) once */
static cJSON *sorted_unique(cJSON *arr)
{
    int n = cJSON_GetArraySize(arr), k = 0;
    cJSON **v = rs_calloc((size_t)n + 1, sizeof(cJSON *));
    while (cJSON_GetArraySize(arr))
        v[k++] = cJSON_DetachItemFromArray(arr, 0);
    qsort(v, (size_t)k, sizeof(cJSON *), by_id);
    const cJSON *last = NULL;
    for (int i = 0; i < k; i++) {
        if (last && !strcmp(jstr(v[i], "id"), jstr(last, "id"))) {
            cJSON_Delete(v[i]);
        } else {
            cJSON_AddItemToArray(arr, v[i]);
            last = v[i];
        }
    }
    free(v);
    return arr;
}

/* the distinct driver strings of the runs */
static cJSON *drivers_of(const cJSON *jobs)
{
    cJSON *out = cJSON_CreateArray();
    const cJSON *j;
    cJSON_ArrayForEach(j, jobs)
    {
        if (strcmp(jstr(j, "kind"), "run") || !*jstr(j, "renderer"))
            continue;
        char *line = rs_sprintf("%s: %s | %s | %s %s", jstr(j, "backend"), jstr(j, "renderer"),
                                jstr(j, "version"), jstr(j, "driver_name"), jstr(j, "driver_info"));
        const cJSON *d;
        int seen = 0;
        cJSON_ArrayForEach(d, out) seen |= !strcmp(d->valuestring, line);
        if (!seen)
            cJSON_AddItemToArray(out, cJSON_CreateString(line));
        free(line);
    }
    return out;
}

typedef struct counts {
    int cmp, pass, fail, error, jobs, job_errors;
} counts;

static counts count(const cJSON *s)
{
    counts c = {0};
    const cJSON *e;
    cJSON_ArrayForEach(e, cJSON_GetObjectItemCaseSensitive(s, "comparisons"))
    {
        const char *st = jstr(e, "status");
        c.cmp++;
        if (!strcmp(st, "pass"))
            c.pass++;
        else if (!strcmp(st, "fail"))
            c.fail++;
        else
            c.error++;
    }
    cJSON_ArrayForEach(e, cJSON_GetObjectItemCaseSensitive(s, "jobs"))
    {
        c.jobs++;
        c.job_errors += strcmp(jstr(e, "status"), "ok") != 0;
    }
    return c;
}

/* sorts, dedupes and counts a summary made of JOBS and COMPARISONS */
static cJSON *finish(cJSON *jobs, cJSON *cmps)
{
    cJSON *s = cJSON_CreateObject();
    cJSON_AddStringToObject(s, "rsmc", RS_VERSION);
    cJSON *cnt = cJSON_AddObjectToObject(s, "counts");
    cJSON_AddItemToObject(s, "drivers", drivers_of(sorted_unique(jobs)));
    cJSON_AddItemToObject(s, "comparisons", sorted_unique(cmps));
    cJSON_AddItemToObject(s, "jobs", jobs);
    counts c = count(s);
    cJSON_AddNumberToObject(cnt, "comparisons", c.cmp);
    cJSON_AddNumberToObject(cnt, "pass", c.pass);
    cJSON_AddNumberToObject(cnt, "fail", c.fail);
    cJSON_AddNumberToObject(cnt, "error", c.error);
    cJSON_AddNumberToObject(cnt, "jobs", c.jobs);
    cJSON_AddNumberToObject(cnt, "job_errors", c.job_errors);
    return s;
}

/* ---- JUnit XML -------------------------------------------------------------------- */

static void xml_esc(rs_buf *b, const char *s)
{
    rs_buf_put_escaped(b, s, 1);
}

/* "first diverging pass lighting; worst lighting.color 3.2 x tolerance" */
static void verdict(rs_buf *b, const cJSON *e)
{
    const cJSON *w = cJSON_GetObjectItemCaseSensitive(e, "worst");
    if (*jstr(e, "message"))
        rs_buf_printf(b, "%s; ", jstr(e, "message"));
    if (*jstr(e, "first_diverging_pass"))
        rs_buf_printf(b, "first diverging pass %s; ", jstr(e, "first_diverging_pass"));
    if (w)
        rs_buf_printf(b, "worst %s.%s %.4g", jstr(w, "pass"), jstr(w, "attachment"),
                      cJSON_GetObjectItemCaseSensitive(w, "max_error")->valuedouble);
    if (*jstr(e, "expect"))
        rs_buf_printf(b, " (expected to fail in %s)", jstr(e, "expect_over"));
}

static char *junit_text(const cJSON *s)
{
    counts c = count(s);
    rs_buf b = {0};
    rs_buf_printf(
        &b,
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<testsuites name=\"rsmc matrix\" tests=\"%d\" "
        "failures=\"%d\" errors=\"%d\">\n<testsuite name=\"rsmc matrix\" tests=\"%d\" failures=\"%d\" "
        "errors=\"%d\">\n",
        c.cmp, c.fail, c.error, c.cmp, c.fail, c.error);
    const cJSON *e;
    cJSON_ArrayForEach(e, cJSON_GetObjectItemCaseSensitive(s, "comparisons"))
    {
        const char *st = jstr(e, "status");
        rs_buf_puts(&b, "  <testcase classname=\"");
        xml_esc(&b, jstr(e, "row"));
        rs_buf_puts(&b, "\" name=\"");
        xml_esc(&b, jstr(e, "column"));
        rs_buf_puts(&b, "\"");
        if (!strcmp(st, "pass")) {
            rs_buf_puts(&b, "/>\n");
            continue;
        }
        rs_buf v = {0};
        verdict(&v, e);
        rs_buf_printf(&b, ">\n    <%s message=\"", strcmp(st, "fail") ? "error" : "failure");
        xml_esc(&b, v.data ? v.data : st);
        rs_buf_printf(&b, "\"/>\n    <system-out>report: ");
        xml_esc(&b, jstr(e, "report"));
        rs_buf_puts(&b, "</system-out>\n  </testcase>\n");
        rs_buf_free(&v);
    }
    rs_buf_puts(&b, "</testsuite>\n</testsuites>\n");
    return b.data;
}

/* ---- summary.html ------------------------------------------------------------------ */

static int index_of(char **list, int n, const char *s)
{
    for (int i = 0; i < n; i++)
        if (!strcmp(list[i], s))
            return i;
    return -1;
}

/* columns in the order a reader scans: pairs, goldens, determinism, ref, modes, the rest */
static int col_rank(const char *c)
{
    static const char *const order[] = {"diff ", "golden ", "determinism ", "ref ", "baked-vs-dynamic "};
    for (size_t i = 0; i < RS_COUNT(order); i++)
        if (!strncmp(c, order[i], strlen(order[i])))
            return (int)i;
    return (int)RS_COUNT(order);
}

static int by_col(const void *a, const void *b)
{
    const char *x = *(char *const *)a, *y = *(char *const *)b;
    int rx = col_rank(x), ry = col_rank(y);
    return rx != ry ? rx - ry : strcmp(x, y);
}

static void html_cell(rs_buf *b, const cJSON *e)
{
    const char *st = jstr(e, "status");
    const cJSON *w = cJSON_GetObjectItemCaseSensitive(e, "worst");
    rs_buf_printf(b, "<td class=\"%s\">",
                  !strcmp(st, "pass")   ? "pass"
                  : !strcmp(st, "fail") ? "fail"
                                        : "error");
    if (*jstr(e, "report")) {
        rs_buf_puts(b, "<a href=\"");
        xml_esc(b, jstr(e, "report"));
        rs_buf_puts(b, "\">");
    }
    rs_buf_printf(b, "<b>%s</b>", !strcmp(st, "pass") ? "PASS" : !strcmp(st, "fail") ? "FAIL" : "ERROR");
    if (*jstr(e, "report"))
        rs_buf_puts(b, "</a>");
    if (*jstr(e, "first_diverging_pass")) {
        rs_buf_puts(b, "<br>first: ");
        xml_esc(b, jstr(e, "first_diverging_pass"));
    }
    if (w) {
        rs_buf_puts(b, "<br>worst: ");
        xml_esc(b, jstr(w, "pass"));
        rs_buf_puts(b, ".");
        xml_esc(b, jstr(w, "attachment"));
        rs_buf_printf(b, " %.3g", cJSON_GetObjectItemCaseSensitive(w, "max_error")->valuedouble);
    }
    if (*jstr(e, "message")) {
        rs_buf_puts(b, "<br><small>");
        xml_esc(b, jstr(e, "message"));
        rs_buf_puts(b, "</small>");
    }
    rs_buf_puts(b, "</td>");
}

static void html_grid(rs_buf *b, const cJSON *cmps)
{
    int n = cJSON_GetArraySize(cmps), nr = 0, nc = 0;
    char **rows = rs_calloc((size_t)n + 1, sizeof(char *)), **cols = rs_calloc((size_t)n + 1, sizeof(char *));
    const cJSON *e;
    cJSON_ArrayForEach(e, cmps)
    {
        if (index_of(rows, nr, jstr(e, "row")) < 0)
            rows[nr++] = (char *)jstr(e, "row");
        if (index_of(cols, nc, jstr(e, "column")) < 0)
            cols[nc++] = (char *)jstr(e, "column");
    }
    qsort(cols, (size_t)nc, sizeof(char *), by_col);
    const cJSON **cell = rs_calloc((size_t)nr * nc + 1, sizeof(cJSON *));
    cJSON_ArrayForEach(e, cmps)
        cell[index_of(rows, nr, jstr(e, "row")) * nc + index_of(cols, nc, jstr(e, "column"))] = e;
    rs_buf_puts(b, "<table class=\"grid\">\n<tr><th>scene / variant / mode</th>");
    for (int c = 0; c < nc; c++) {
        rs_buf_puts(b, "<th>");
        xml_esc(b, cols[c]);
        rs_buf_puts(b, "</th>");
    }
    rs_buf_puts(b, "</tr>\n");
    for (int r = 0; r < nr; r++) {
        rs_buf_puts(b, "<tr><th class=\"row\">");
        xml_esc(b, rows[r]);
        rs_buf_puts(b, "</th>");
        for (int c = 0; c < nc; c++) {
            if (cell[r * nc + c])
                html_cell(b, cell[r * nc + c]);
            else
                rs_buf_puts(b, "<td class=\"none\"></td>");
        }
        rs_buf_puts(b, "</tr>\n");
    }
    rs_buf_puts(b, "</table>\n");
    free(rows), free(cols), free(cell);
}

static void html_jobs(rs_buf *b, const cJSON *s)
{
    rs_buf_puts(b, "<h2>Drivers</h2>\n<ul>\n");
    const cJSON *e;
    cJSON_ArrayForEach(e, cJSON_GetObjectItemCaseSensitive(s, "drivers"))
    {
        rs_buf_puts(b, "<li>");
        xml_esc(b, e->valuestring);
        rs_buf_puts(b, "</li>\n");
    }
    rs_buf_puts(b, "</ul>\n<h2>Failed jobs</h2>\n<ul>\n");
    cJSON_ArrayForEach(e, cJSON_GetObjectItemCaseSensitive(s, "jobs"))
    {
        if (!strcmp(jstr(e, "status"), "ok"))
            continue;
        rs_buf_puts(b, "<li>");
        xml_esc(b, jstr(e, "id"));
        rs_buf_puts(b, ": ");
        xml_esc(b, *jstr(e, "message") ? jstr(e, "message") : jstr(e, "status"));
        rs_buf_puts(b, "</li>\n");
    }
    rs_buf_puts(b, "</ul>\n");
}

static char *html_text(const cJSON *s)
{
    counts c = count(s);
    rs_buf b = {0};
    rs_buf_puts(&b,
                "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>rsmc matrix</title>\n<style>\n"
                "body{font:13px sans-serif;margin:16px;background:#fafafa}\n"
                "table.grid{border-collapse:collapse}\n"
                ".grid td,.grid th{border:1px solid #999;padding:4px 6px;vertical-align:top}\n"
                ".grid th{background:#dde}\n th.row{text-align:left;white-space:nowrap}\n"
                "td.pass{background:#b7e4b0} td.fail{background:#f4a3a3} td.error{background:#f7d26a}\n"
                "td.none{background:#eee} a{color:#000}\n</style></head><body>\n");
    rs_buf_printf(
        &b, "<h1>rsmc matrix</h1>\n<p>%d comparisons: %d pass, %d fail, %d error; %d jobs, %d failed</p>\n",
        c.cmp, c.pass, c.fail, c.error, c.jobs, c.job_errors);
    html_grid(&b, cJSON_GetObjectItemCaseSensitive(s, "comparisons"));
    html_jobs(&b, s);
    rs_buf_puts(&b, "</body></html>\n");
    return b.data;
}

/* ---- writing and the two commands ---------------------------------------------------- */

static rs_result write_all(const char *dir, const cJSON *s)
{
    char *json = rs_json_text(s), *xml = junit_text(s), *html = html_text(s);
    const char *names[] = {"summary.json", "junit.xml", "summary.html"};
    const char *texts[] = {json, xml, html};
    rs_result rc = rs_mkdir_p(dir);
    for (int i = 0; i < 3 && rc == RS_OK; i++) {
        char *p = rs_path_join(dir, names[i]);
        rc = rs_write_file_atomic(p, texts[i], strlen(texts[i]));
        free(p);
    }
    free(json), free(xml), free(html);
    return rc;
}

static void print_counts(const cJSON *s, const char *dir)
{
    counts c = count(s);
    printf("matrix: %d comparisons: %d pass, %d fail, %d error; %d jobs, %d failed (%s/summary.html)\n",
           c.cmp, c.pass, c.fail, c.error, c.jobs, c.job_errors, dir);
}

int mx_summarize_main(int argc, char **argv)
{
    if (argc != 2) {
        rs_error("matrix --summarize: want DIR (a folder rsmc matrix wrote)");
        return RS_EXIT_BAD_INPUT;
    }
    char *pp = rs_path_join(argv[1], "plan.json");
    cJSON *plan = read_json(pp, 0);
    free(pp);
    if (!plan)
        return RS_EXIT_BAD_INPUT;
    cJSON *jobs = cJSON_CreateArray(), *cmps = cJSON_CreateArray();
    const cJSON *pj;
    cJSON_ArrayForEach(pj, cJSON_GetObjectItemCaseSensitive(plan, "jobs"))
        cJSON_AddItemToArray(is_comparison(jstr(pj, "kind")) ? cmps : jobs, entry_of(pj, argv[1]));
    cJSON_Delete(plan);
    cJSON *s = finish(jobs, cmps);
    rs_result rc = write_all(argv[1], s);
    if (rc == RS_OK)
        print_counts(s, argv[1]);
    cJSON_Delete(s);
    return rc == RS_OK ? 0 : RS_EXIT_BAD_INPUT;
}

/* FROM relative to the folder TO (both exist): "../shard-1" */
static char *relative_to(const char *to, const char *from)
{
    char a[PATH_MAX], b[PATH_MAX];
    if (!realpath(to, a) || !realpath(from, b))
        return rs_strdup(from);
    strcat(a, "/"), strcat(b, "/"); /* compare whole components */
    size_t common = 0;
    for (size_t i = 0; a[i] && a[i] == b[i]; i++)
        if (a[i] == '/')
            common = i + 1;
    rs_buf r = {0};
    for (const char *s = a + common; *s; s++)
        if (*s == '/')
            rs_buf_puts(&r, "../");
    rs_buf_puts(&r, b + common);
    if (r.len)
        r.data[--r.len] = 0; /* the trailing '/' */
    if (!r.len)
        rs_buf_puts(&r, ".");
    return r.data;
}

static void relink(cJSON *e, const char *key, const char *prefix)
{
    const cJSON *v = cJSON_GetObjectItemCaseSensitive(e, key);
    if (!cJSON_IsString(v))
        return;
    char *p = rs_path_join(prefix, v->valuestring);
    cJSON_ReplaceItemInObject(e, key, cJSON_CreateString(p));
    free(p);
}

/* the entries of one summary, their links made relative to OUT */
static rs_result merge_one(const char *dir, const char *out, cJSON *jobs, cJSON *cmps)
{
    char *sp = rs_path_join(dir, "summary.json");
    cJSON *s = read_json(sp, 0);
    free(sp);
    if (!s)
        return RS_ERR;
    char *prefix = relative_to(out, dir);
    const char *lists[] = {"jobs", "comparisons"};
    for (int l = 0; l < 2; l++) {
        cJSON *arr = cJSON_GetObjectItemCaseSensitive(s, lists[l]);
        while (cJSON_GetArraySize(arr)) {
            cJSON *e = cJSON_DetachItemFromArray(arr, 0);
            relink(e, "report", prefix), relink(e, "log", prefix);
            cJSON_AddItemToArray(l ? cmps : jobs, e);
        }
    }
    free(prefix);
    cJSON_Delete(s);
    return RS_OK;
}

int mx_merge_main(int argc, char **argv)
{
    const char *out = NULL;
    int n_dirs = 0;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "-o") && i + 1 < argc)
            out = argv[++i];
        else if (argv[i][0] == '-') {
            rs_error("matrix --merge: unknown option %s (want DIR... -o OUT)", argv[i]);
            return RS_EXIT_BAD_INPUT;
        } else
            n_dirs++;
    }
    if (!out || !n_dirs) {
        rs_error("matrix --merge: want DIR... -o OUT");
        return RS_EXIT_BAD_INPUT;
    }
    if (rs_mkdir_p(out) != RS_OK)
        return RS_EXIT_BAD_INPUT;
    cJSON *jobs = cJSON_CreateArray(), *cmps = cJSON_CreateArray();
    rs_result rc = RS_OK;
    for (int i = 1; i < argc && rc == RS_OK; i++) {
        if (!strcmp(argv[i], "-o"))
            i++;
        else
            rc = merge_one(argv[i], out, jobs, cmps);
    }
    cJSON *s = finish(jobs, cmps);
    if (rc == RS_OK)
        rc = write_all(out, s);
    counts c = count(s);
    if (rc == RS_OK)
        print_counts(s, out);
    cJSON_Delete(s);
    if (rc != RS_OK)
        return RS_EXIT_BAD_INPUT;
    return c.pass == c.cmp && !c.job_errors ? 0 : 1;
}
