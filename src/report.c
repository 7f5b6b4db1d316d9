/* report.c — a diff result (diffcore.h) as the text table, JSON rows and the
 * self-contained HTML page (inline CSS, no scripts, images by relative paths
 * beside the page) of `rsmc diff` / `rsmc ref`; see report.h. Passes appear
 * in the order of the result's rows, which is the runs' own pass order. */
#include "report.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "util.h"

/* ---- text and JSON ---- */

static void fmt_sci(char *buf, size_t cap, double v)
{
    if (isinf(v))
        snprintf(buf, cap, "inf");
    else
        snprintf(buf, cap, "%.3g", v);
}

typedef struct chan_label {
    char s[4];
} chan_label;

static chan_label chan_name(int channels, rs_tol_kind kind, int c)
{
    chan_label n = {"?"};
    if (channels == 1)
        snprintf(n.s, sizeof(n.s), "%s", kind == RS_KIND_DEPTH ? "Z" : "Y");
    else if (c < 4)
        snprintf(n.s, sizeof(n.s), "%c", "RGBA"[c]);
    return n;
}

static const char *status_word(const rs_diff_row *r, int same)
{
    if (r->status == RS_ROW_WITHIN)
        return "PASS";
    return same && r->status == RS_ROW_OVER ? "FAIL(nondeterministic)" : "FAIL";
}

void rs_diff_print_table(FILE *f, const rs_diff_result *r)
{
    fprintf(f, "%-9s %-9s %10s %10s %8s %7s %-10s %-26s %s\n", "pass", "attach", "max abs", "rmse", "psnr",
            "fail%", "worst x,y", "worst ch: A / B", "result");
    for (int i = 0; i < r->n_rows; i++) {
        const rs_diff_row *row = &r->rows[i];
        if (row->status == RS_ROW_MISSING || row->status == RS_ROW_MISMATCH) {
            fprintf(f, "%-9s %-9s %s  FAIL\n", row->pass, row->att[0] ? row->att : "-", row->note);
            continue;
        }
        const rs_metrics *m = &row->m;
        char ma[32], rm[32], ps[32], worst[32];
        fmt_sci(ma, sizeof(ma), m->max_abs);
        fmt_sci(rm, sizeof(rm), m->rmse);
        if (m->identical)
            snprintf(ps, sizeof(ps), "inf");
        else
            snprintf(ps, sizeof(ps), "%.1f", m->psnr);
        snprintf(worst, sizeof(worst), "%d,%d", m->worst_x, m->worst_y);
        /* the channel that differs most at the worst pixel, both values */
        int wc = 0;
        for (int c = 1; c < m->channels && c < 4; c++)
            if (fabsf(m->worst_a[c] - m->worst_b[c]) > fabsf(m->worst_a[wc] - m->worst_b[wc]))
                wc = c;
        const chan_label cn = chan_name(m->channels, row->kind, wc);
        char vals[64];
        snprintf(vals, sizeof(vals), "%s: %.6g / %.6g", cn.s, m->worst_a[wc], m->worst_b[wc]);
        fprintf(f, "%-9s %-9s %10s %10s %8s %7.3f %-10s %-26s %s\n", row->pass, row->att, ma, rm, ps,
                100.0 * m->fail_frac, worst, vals, status_word(row, r->same));
    }
}

static cJSON *num_or_null(double v)
{
    return isfinite(v) ? cJSON_CreateNumber(v) : cJSON_CreateNull();
}

cJSON *rs_diff_row_json(const rs_diff_row *row, int same)
{
    static const char *const st[] = {"within", "over", "missing", "mismatch"};
    cJSON *o = cJSON_CreateObject();
    cJSON_AddStringToObject(o, "pass", row->pass);
    cJSON_AddStringToObject(o, "attachment", row->att);
    cJSON_AddStringToObject(o, "kind", rs_tol_kind_name(row->kind));
    cJSON_AddStringToObject(o, "status", st[row->status]);
    cJSON_AddBoolToObject(o, "pass_ok", row->status == RS_ROW_WITHIN);
    if (row->note[0])
        cJSON_AddStringToObject(o, "note", row->note);
    if (!same) {
        cJSON *t = cJSON_AddObjectToObject(o, "tolerance");
        cJSON_AddStringToObject(t, "unit", rs_tol_unit(row->kind));
        cJSON_AddNumberToObject(t, "value", row->tol.value);
        cJSON_AddNumberToObject(t, "fraction", row->tol.fraction);
    }
    if (row->status == RS_ROW_WITHIN || row->status == RS_ROW_OVER) {
        const rs_metrics *m = &row->m;
        cJSON_AddNumberToObject(o, "pixels", (double)m->n_pix);
        cJSON_AddItemToObject(o, "max_abs", num_or_null(m->max_abs));
        cJSON_AddItemToObject(o, "rmse", num_or_null(m->rmse));
        cJSON_AddItemToObject(o, "psnr", m->identical ? cJSON_CreateNull() : num_or_null(m->psnr));
        cJSON_AddNumberToObject(o, "psnr_peak", m->peak);
        cJSON_AddBoolToObject(o, "identical", m->identical);
        cJSON_AddItemToObject(o, "max_error", num_or_null(m->max_err));
        if (row->kind == RS_KIND_POSITION)
            cJSON_AddNumberToObject(o, "extent", m->extent);
        cJSON_AddNumberToObject(o, "failing_pixels", (double)m->n_fail);
        cJSON_AddNumberToObject(o, "failing_fraction", m->fail_frac);
        cJSON *w = cJSON_AddObjectToObject(o, "worst");
        cJSON_AddNumberToObject(w, "x", m->worst_x);
        cJSON_AddNumberToObject(w, "y", m->worst_y);
        cJSON *va = cJSON_AddArrayToObject(w, "a"), *vb = cJSON_AddArrayToObject(w, "b");
        for (int c = 0; c < m->channels && c < 4; c++) {
            cJSON_AddItemToArray(va, num_or_null(m->worst_a[c]));
            cJSON_AddItemToArray(vb, num_or_null(m->worst_b[c]));
        }
    }
    return o;
}

/* ---- HTML ---- */

static void esc(rs_buf *b, const char *s)
{
    rs_buf_put_escaped(b, s, 0);
}

static void num(rs_buf *b, double v)
{
    if (isinf(v))
        rs_buf_puts(b, "inf");
    else if (isnan(v))
        rs_buf_puts(b, "nan");
    else
        rs_buf_printf(b, "%.4g", v);
}

static void vec(rs_buf *b, const float *v, int n)
{
    rs_buf_puts(b, "(");
    for (int c = 0; c < n; c++) {
        if (c)
            rs_buf_puts(b, ", ");
        num(b, v[c]);
    }
    rs_buf_puts(b, ")");
}

static const char *css =
    "body{font:14px/1.4 sans-serif;margin:20px;background:#fafafa;color:#222}"
    "h1{font-size:20px;margin:0 0 8px}h2{font-size:17px;margin:24px 0 6px;border-bottom:1px solid #ccc}"
    ".summary{padding:10px 14px;border-radius:6px;margin:10px 0}"
    ".ok{background:#dff3df;border:1px solid #7c7}.bad{background:#fbe0e0;border:1px solid #d77}"
    "table{border-collapse:collapse;margin:6px 0 12px}"
    "td,th{border:1px solid #ccc;padding:3px 7px;text-align:right;font-family:monospace;font-size:12px}"
    "th{background:#eee}td.l{text-align:left}"
    ".pass{color:#070;font-weight:bold}.fail{color:#b00;font-weight:bold}"
    ".row{display:flex;gap:10px;flex-wrap:wrap;margin:6px 0 14px}"
    "figure{margin:0}figcaption{font-size:12px;color:#555}"
    "img{width:240px;height:auto;image-rendering:pixelated;border:1px solid #999;background:#000}"
    ".missing{width:240px;height:80px;border:1px dashed #999;display:flex;align-items:center;"
    "justify-content:center;color:#888;font-size:12px}";

static void figure(rs_buf *b, const char *src, const char *caption)
{
    rs_buf_puts(b, "<figure>");
    if (src[0]) {
        rs_buf_puts(b, "<img src=\"");
        esc(b, src);
        rs_buf_puts(b, "\" alt=\"");
        esc(b, caption);
        rs_buf_puts(b, "\">");
    } else {
        rs_buf_puts(b, "<div class=\"missing\">none</div>");
    }
    rs_buf_puts(b, "<figcaption>");
    esc(b, caption);
    rs_buf_puts(b, "</figcaption></figure>");
}

static void metrics_table(rs_buf *b, const rs_diff_result *r, const char *pass)
{
    rs_buf_puts(b, "<table><tr><th>attachment</th><th>kind</th><th>tolerance</th><th>max abs</th>"
                   "<th>RMSE</th><th>PSNR dB (peak)</th><th>max error</th><th>fail %</th>"
                   "<th>worst x,y</th><th>");
    esc(b, r->label_a);
    rs_buf_puts(b, " value</th><th>");
    esc(b, r->label_b);
    rs_buf_puts(b, " value</th><th>result</th></tr>\n");
    for (int i = 0; i < r->n_rows; i++) {
        const rs_diff_row *row = &r->rows[i];
        if (strcmp(row->pass, pass))
            continue;
        int ok = row->status == RS_ROW_WITHIN;
        rs_buf_puts(b, "<tr><td class=\"l\">");
        esc(b, row->att[0] ? row->att : "(pass)");
        rs_buf_printf(b, "</td><td class=\"l\">%s</td><td>", rs_tol_kind_name(row->kind));
        if (r->same)
            rs_buf_puts(b, "bit-identical");
        else {
            num(b, row->tol.value);
            rs_buf_printf(b, " %s, %.3g%%", rs_tol_unit(row->kind), 100.0 * row->tol.fraction);
        }
        rs_buf_puts(b, "</td>");
        if (row->status == RS_ROW_MISSING || row->status == RS_ROW_MISMATCH) {
            rs_buf_puts(b, "<td class=\"l\" colspan=\"8\">");
            esc(b, row->note);
            rs_buf_puts(b, "</td>");
        } else {
            const rs_metrics *m = &row->m;
            rs_buf_puts(b, "<td>");
            num(b, m->max_abs);
            rs_buf_puts(b, "</td><td>");
            num(b, m->rmse);
            rs_buf_puts(b, "</td><td>");
            if (m->identical)
                rs_buf_puts(b, "inf");
            else
                num(b, m->psnr);
            rs_buf_puts(b, " (");
            num(b, m->peak);
            rs_buf_puts(b, ")</td><td>");
            num(b, m->max_err);
            rs_buf_printf(b, " %s</td><td>%.3f</td><td>%d,%d</td><td>", rs_tol_unit(row->kind),
                          100.0 * m->fail_frac, m->worst_x, m->worst_y);
            vec(b, m->worst_a, m->channels);
            rs_buf_puts(b, "</td><td>");
            vec(b, m->worst_b, m->channels);
            rs_buf_puts(b, "</td>");
        }
        rs_buf_printf(b, "<td class=\"%s\">%s</td></tr>\n", ok ? "pass" : "fail",
                      ok ? "&#10004; PASS" : "&#10008; FAIL");
    }
    rs_buf_puts(b, "</table>\n");
}

/* Whether row I is the first of its pass. */
static int first_row_of_pass(const rs_diff_result *r, int i)
{
    for (int j = 0; j < i; j++)
        if (!strcmp(r->rows[j].pass, r->rows[i].pass))
            return 0;
    return 1;
}

/* A pass's heading, its metrics table and its A / B / heatmap figures. */
static void pass_section(rs_buf *b, const rs_diff_result *r, const char *pass)
{
    int pass_bad = 0;
    for (int j = 0; j < r->n_rows; j++)
        if (!strcmp(r->rows[j].pass, pass) && r->rows[j].status != RS_ROW_WITHIN)
            pass_bad = 1;
    rs_buf_puts(b, "<h2>");
    esc(b, pass);
    rs_buf_printf(b, " <span class=\"%s\">%s</span></h2>\n", pass_bad ? "fail" : "pass",
                  pass_bad ? "FAIL" : "PASS");
    metrics_table(b, r, pass);
    for (int j = 0; j < r->n_rows; j++) {
        const rs_diff_row *a = &r->rows[j];
        if (strcmp(a->pass, pass) || !a->att[0])
            continue;
        char cap[256];
        rs_buf_puts(b, "<div class=\"row\">");
        snprintf(cap, sizeof(cap), "%s.%s %s", a->pass, a->att, r->label_a);
        figure(b, a->img_a, cap);
        snprintf(cap, sizeof(cap), "%s.%s %s", a->pass, a->att, r->label_b);
        figure(b, a->img_b, cap);
        snprintf(cap, sizeof(cap), "%s.%s error / tolerance (%s)", a->pass, a->att,
                 a->status == RS_ROW_WITHIN ? "PASS" : "FAIL");
        figure(b, a->heat, cap);
        rs_buf_puts(b, "</div>\n");
    }
}

int rs_report_write_html(const char *path, const rs_diff_result *r)
{
    rs_buf b = {0};
    rs_buf_puts(&b, "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>");
    esc(&b, r->title);
    rs_buf_printf(&b, "</title>\n<style>%s</style>\n</head><body>\n<h1>", css);
    esc(&b, r->title);
    rs_buf_puts(&b, "</h1>\n<p>");
    esc(&b, r->label_a);
    rs_buf_puts(&b, ": <code>");
    esc(&b, r->run_a);
    rs_buf_puts(&b, "</code> ");
    esc(&b, r->info_a);
    rs_buf_puts(&b, "<br>");
    esc(&b, r->label_b);
    rs_buf_puts(&b, ": <code>");
    esc(&b, r->run_b);
    rs_buf_puts(&b, "</code> ");
    esc(&b, r->info_b);
    rs_buf_puts(&b, "</p>\n");

    int bad = r->n_over > 0;
    rs_buf_printf(&b, "<div class=\"summary %s\"><b>%d attachments, %d %s, %d %s.</b> ", bad ? "bad" : "ok",
                  r->n_rows, r->n_within, r->same ? "bit-identical" : "within tolerance", r->n_over,
                  r->same ? "differ (nondeterminism)" : "over");
    if (r->first_diverging[0]) {
        rs_buf_puts(&b, "First diverging pass: <b>");
        esc(&b, r->first_diverging);
        rs_buf_puts(&b, "</b>.");
    } else {
        rs_buf_puts(&b, "No diverging pass.");
    }
    rs_buf_puts(&b, "<br>Heatmaps show per-pixel error / tolerance: black = equal, blue = within, "
                    "red..yellow = 1x..100x over, white = beyond. PSNR peak = max |A| (1 if A is all "
                    "zero). Coordinates: x right, y down from the top row.</div>\n");

    /* one section per pass, in the order the rows meet them */
    for (int i = 0; i < r->n_rows; i++)
        if (first_row_of_pass(r, i))
            pass_section(&b, r, r->rows[i].pass);
    rs_buf_puts(&b, "</body></html>\n");
    int rc = rs_write_file_atomic(path, b.data, b.len);
    rs_buf_free(&b);
    return rc;
}
