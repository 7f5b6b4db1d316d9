/* report.c — the self-contained HTML report of `rsmc diff` / `rsmc ref`:
 * inline CSS, no scripts, images by relative paths beside the page. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "diffcore.h"
#include "util.h"

static const char *const order[] = {"rsm", "gbuffer", "ssao", "blur", "lighting"};

int rs_pass_order(const char *name)
{
    for (int i = 0; i < (int)RS_COUNT(order); i++)
        if (!strcmp(order[i], name))
            return i;
    return 100;
}

static void esc(rs_buf *b, const char *s)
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
            rs_buf_append(b, s, 1);
        }
    }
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

    /* passes in pipeline order, then the others in the order met */
    char seen[64][32];
    int n_seen = 0;
    for (int pass_o = 0; pass_o <= 100; pass_o++) {
        for (int i = 0; i < r->n_rows; i++) {
            const rs_diff_row *row = &r->rows[i];
            if (rs_pass_order(row->pass) != pass_o)
                continue;
            int dup = 0;
            for (int s = 0; s < n_seen; s++)
                dup |= !strcmp(seen[s], row->pass);
            if (dup || n_seen == 64)
                continue;
            snprintf(seen[n_seen++], 32, "%s", row->pass);
            int pass_bad = 0;
            for (int j = 0; j < r->n_rows; j++)
                if (!strcmp(r->rows[j].pass, row->pass) && r->rows[j].status != RS_ROW_WITHIN)
                    pass_bad = 1;
            rs_buf_puts(&b, "<h2>");
            esc(&b, row->pass);
            rs_buf_printf(&b, " <span class=\"%s\">%s</span></h2>\n", pass_bad ? "fail" : "pass",
                          pass_bad ? "FAIL" : "PASS");
            metrics_table(&b, r, row->pass);
            for (int j = 0; j < r->n_rows; j++) {
                const rs_diff_row *a = &r->rows[j];
                if (strcmp(a->pass, row->pass) || !a->att[0])
                    continue;
                char cap[256];
                rs_buf_puts(&b, "<div class=\"row\">");
                snprintf(cap, sizeof(cap), "%s.%s %s", a->pass, a->att, r->label_a);
                figure(&b, a->img_a, cap);
                snprintf(cap, sizeof(cap), "%s.%s %s", a->pass, a->att, r->label_b);
                figure(&b, a->img_b, cap);
                snprintf(cap, sizeof(cap), "%s.%s error / tolerance (%s)", a->pass, a->att,
                         a->status == RS_ROW_WITHIN ? "PASS" : "FAIL");
                figure(&b, a->heat, cap);
                rs_buf_puts(&b, "</div>\n");
            }
        }
    }
    rs_buf_puts(&b, "</body></html>\n");
    int rc = rs_write_file_atomic(path, b.data, b.len);
    rs_buf_free(&b);
    return rc;
}
