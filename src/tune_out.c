/* tune_out.c — what `rsmc tune` writes (tune.h): tune.json, tune.md,
 * pareto.svg (frame time against relative error, the front highlighted
 * and labelled, so it reads without the table) and best.ini. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cjson/cJSON.h>

#include "tune.h"
#include "util.h"

static int write_text(const char *dir, const char *name, const char *text)
{
    char *p = rs_path_join(dir, name);
    int rc = rs_write_file_atomic(p, text, strlen(text));
    free(p);
    return rc;
}

static void add_finite(cJSON *o, const char *key, double v)
{
    if (isfinite(v))
        cJSON_AddNumberToObject(o, key, v);
    else
        cJSON_AddNullToObject(o, key);
}

static char *tune_json(const tune_args *a, const tune_variant *v, int n, int best, int seed, double budget,
                       int spp)
{
    cJSON *root = cJSON_CreateObject();
    cJSON_AddStringToObject(root, "scene", a->scene);
    cJSON_AddStringToObject(root, "backend", a->backend);
    cJSON_AddNumberToObject(root, "size", a->size);
    cJSON_AddNumberToObject(root, "rounds", a->rounds);
    cJSON_AddNumberToObject(root, "truth_spp", spp);
    cJSON_AddStringToObject(root, "goal", a->target_db > 0 ? "target_db" : "budget_ms");
    cJSON_AddNumberToObject(root, a->target_db > 0 ? "target_db" : "budget_ms",
                            a->target_db > 0 ? a->target_db : budget);
    cJSON_AddStringToObject(root, "best", v[best].name);
    cJSON_AddStringToObject(root, "seed_preset", v[seed].name);
    cJSON *arr = cJSON_AddArrayToObject(root, "variants");
    for (int i = 0; i < n; i++) {
        cJSON *o = cJSON_CreateObject();
        cJSON_AddStringToObject(o, "name", v[i].name);
        cJSON_AddNumberToObject(o, "rsm.samples", v[i].samples);
        cJSON_AddNumberToObject(o, "rsm.radius", v[i].radius);
        cJSON_AddStringToObject(o, "rsm.weighting", v[i].weighting);
        cJSON_AddNumberToObject(o, "frame_ms", v[i].ms);
        add_finite(o, "rel_l2", v[i].rel_l2);
        add_finite(o, "bias", v[i].bias);
        add_finite(o, "psnr_db", v[i].psnr);
        cJSON_AddBoolToObject(o, "pareto", v[i].on_front);
        cJSON_AddItemToArray(arr, o);
    }
    char *out = rs_json_text(root);
    cJSON_Delete(root);
    return out;
}

static char *tune_md(const tune_args *a, const tune_variant *v, int n, int best, int seed, double budget)
{
    rs_buf b = {0};
    rs_buf_printf(&b, "# rsmc tune: %s\n\n%s, %d x %d, %d rounds; error against the ray-traced truth "
                      "(`rsmc truth`) over the lit pixels.\n\n",
                  a->scene, a->backend, a->size, a->size, a->rounds);
    if (a->target_db > 0)
        rs_buf_printf(&b, "Target %.2f dB: best **%s**.\n\n", a->target_db, v[best].name);
    else
        rs_buf_printf(&b, "Budget %.2f ms%s: best **%s**.\n\n", budget,
                      a->budget_ms > 0 ? "" : " (the seed preset's time)", v[best].name);
    rs_buf_puts(&b, "| variant | rsm.samples | rsm.radius | rsm.weighting | frame ms | rel L2 | bias | PSNR dB | "
                    "front |\n|---|---:|---:|---|---:|---:|---:|---:|---|\n");
    for (int i = 0; i < n; i++)
        rs_buf_printf(&b, "| %s%s%s | %d | %g | %s | %.2f | %.4f | %.4f | %.2f | %s |\n", v[i].name,
                      i == best ? " (best)" : "", i == seed ? " (seed)" : "", v[i].samples, (double)v[i].radius,
                      v[i].weighting, v[i].ms, v[i].rel_l2, v[i].bias, v[i].psnr, v[i].on_front ? "yes" : "");
    return b.data;
}

/* ---------------------------------------------------------------- the plot */

typedef struct plot {
    double x0, x1, y0, y1; /* data ranges */
    double L, R, T, B;     /* pixel box */
} plot;

static double px(const plot *p, double x)
{
    return p->L + (x - p->x0) / (p->x1 - p->x0) * (p->R - p->L);
}

static double py(const plot *p, double y)
{
    return p->B - (y - p->y0) / (p->y1 - p->y0) * (p->B - p->T);
}

static void plot_axes(rs_buf *b, const plot *p)
{
    rs_buf_printf(b, "<rect x='%.1f' y='%.1f' width='%.1f' height='%.1f' fill='none' stroke='#444'/>\n", p->L, p->T,
                  p->R - p->L, p->B - p->T);
    for (int k = 0; k <= 5; k++) {
        double x = p->x0 + (p->x1 - p->x0) * k / 5, y = p->y0 + (p->y1 - p->y0) * k / 5;
        rs_buf_printf(b, "<text x='%.1f' y='%.1f' text-anchor='middle'>%.0f</text>\n", px(p, x), p->B + 16, x);
        rs_buf_printf(b, "<text x='%.1f' y='%.1f' text-anchor='end'>%.2f</text>\n", p->L - 6, py(p, y) + 4, y);
        rs_buf_printf(b, "<line x1='%.1f' y1='%.1f' x2='%.1f' y2='%.1f' stroke='#ddd'/>\n", p->L, py(p, y), p->R,
                      py(p, y));
    }
    rs_buf_printf(b, "<text x='%.1f' y='%.1f' text-anchor='middle'>frame time, ms (median)</text>\n",
                  (p->L + p->R) / 2, p->B + 36);
    rs_buf_printf(b,
                  "<text x='16' y='%.1f' text-anchor='middle' transform='rotate(-90 16 %.1f)'>relative L2 error "
                  "of E_ind against the truth</text>\n",
                  (p->T + p->B) / 2, (p->T + p->B) / 2);
}

/* The front as a staircase through its points, in time order. */
static void plot_front(rs_buf *b, const plot *p, const tune_variant *v, int n)
{
    int idx[64], m = 0;
    for (int i = 0; i < n && m < 64; i++)
        if (v[i].on_front)
            idx[m++] = i;
    for (int i = 1; i < m; i++) /* insertion sort by time */
        for (int j = i; j > 0 && v[idx[j]].ms < v[idx[j - 1]].ms; j--) {
            int t = idx[j];
            idx[j] = idx[j - 1];
            idx[j - 1] = t;
        }
    rs_buf_puts(b, "<polyline fill='none' stroke='#d95f02' stroke-width='2' points='");
    for (int k = 0; k < m; k++) {
        const tune_variant *t = &v[idx[k]];
        if (k)
            rs_buf_printf(b, "%.1f,%.1f ", px(p, t->ms), py(p, v[idx[k - 1]].rel_l2));
        rs_buf_printf(b, "%.1f,%.1f ", px(p, t->ms), py(p, t->rel_l2));
    }
    rs_buf_puts(b, "'/>\n");
}

static void plot_points(rs_buf *b, const plot *p, const tune_variant *v, int n, int best, int seed)
{
    for (int i = 0; i < n; i++) {
        const double x = px(p, v[i].ms), y = py(p, v[i].rel_l2);
        const char *fill = v[i].on_front ? "#d95f02" : !strcmp(v[i].weighting, "paper") ? "#7aa6c2" : "#b8b8b8";
        rs_buf_printf(b, "<circle cx='%.1f' cy='%.1f' r='%d' fill='%s'><title>%s: %.2f ms, rel L2 %.4f, %.2f "
                         "dB</title></circle>\n",
                      x, y, v[i].on_front ? 5 : 4, fill, v[i].name, v[i].ms, v[i].rel_l2, v[i].psnr);
        if (v[i].on_front)
            rs_buf_printf(b, "<text x='%.1f' y='%.1f' font-size='10'>%s</text>\n", x + 7, y - 5, v[i].name);
        if (i == best)
            rs_buf_printf(b, "<circle cx='%.1f' cy='%.1f' r='10' fill='none' stroke='#1b9e77' stroke-width='2'/>"
                             "<text x='%.1f' y='%.1f' fill='#1b9e77'>best</text>\n",
                          x, y, x + 7, y + 16);
        if (i == seed)
            rs_buf_printf(b, "<rect x='%.1f' y='%.1f' width='14' height='14' fill='none' stroke='#000'/>"
                             "<text x='%.1f' y='%.1f'>seed preset</text>\n",
                          x - 7, y - 7, x + 9, y + 28);
    }
}

static char *tune_svg(const tune_args *a, const tune_variant *v, int n, int best, int seed)
{
    plot p = {0, 0, 0, 0, 70, 690, 50, 400};
    for (int i = 0; i < n; i++) {
        p.x1 = fmax(p.x1, v[i].ms);
        p.y1 = fmax(p.y1, isfinite(v[i].rel_l2) ? v[i].rel_l2 : 0);
    }
    p.x1 = p.x1 > 0 ? p.x1 * 1.08 : 1;
    p.y1 = p.y1 > 0 ? p.y1 * 1.08 : 1;
    rs_buf b = {0};
    rs_buf_puts(&b, "<svg xmlns='http://www.w3.org/2000/svg' width='720' height='460' font-family='sans-serif' "
                    "font-size='12'>\n<rect width='720' height='460' fill='white'/>\n");
    rs_buf_printf(&b, "<text x='360' y='24' text-anchor='middle' font-size='15'>rsmc tune: %s (%s, %dx%d): "
                      "time against error</text>\n",
                  rs_basename(a->scene), a->backend, a->size, a->size);
    plot_axes(&b, &p);
    plot_front(&b, &p, v, n);
    plot_points(&b, &p, v, n, best, seed);
    rs_buf_puts(&b, "<circle cx='480' cy='66' r='5' fill='#d95f02'/><text x='490' y='70'>Pareto front</text>\n"
                    "<circle cx='480' cy='84' r='4' fill='#7aa6c2'/><text x='490' y='88'>paper weights</text>\n"
                    "<circle cx='480' cy='102' r='4' fill='#b8b8b8'/><text x='490' y='106'>uniform "
                    "weights</text>\n</svg>\n");
    return b.data;
}

/* ---------------------------------------------------------------- all */

int rs_tune_write(const char *dir, const tune_args *a, const tune_variant *v, int n, int best, int seed,
                  double budget, int spp)
{
    char *js = tune_json(a, v, n, best, seed, budget, spp), *md = tune_md(a, v, n, best, seed, budget);
    char *svg = tune_svg(a, v, n, best, seed);
    char *why = a->target_db > 0
                    ? rs_sprintf("rsmc tune %s: fastest variant at >= %g dB PSNR of E_ind", a->scene, a->target_db)
                    : rs_sprintf("rsmc tune %s: lowest-error variant within %.2f ms (%s, %dx%d)", a->scene, budget,
                                 a->backend, a->size, a->size);
    char *ini = rs_tune_variant_ini(&v[best], why);
    int rc = write_text(dir, "tune.json", js);
    if (rc == RS_OK)
        rc = write_text(dir, "tune.md", md);
    if (rc == RS_OK)
        rc = write_text(dir, "pareto.svg", svg);
    if (rc == RS_OK)
        rc = write_text(dir, "best.ini", ini);
    free(js);
    free(md);
    free(svg);
    free(why);
    free(ini);
    return rc;
}

void rs_tune_print(FILE *f, const tune_variant *v, int n, int best, int seed, double budget, const tune_args *a)
{
    fprintf(f, "%-22s %9s %8s %8s %8s  %s\n", "variant", "frame ms", "rel L2", "bias", "PSNR dB", "front");
    for (int i = 0; i < n; i++)
        fprintf(f, "%-22s %9.2f %8.4f %8.4f %8.2f  %s%s%s\n", v[i].name, v[i].ms, v[i].rel_l2, v[i].bias,
                v[i].psnr, v[i].on_front ? "*" : "", i == seed ? " seed" : "", i == best ? " best" : "");
    fprintf(f, "tune: seed preset %s: %.2f ms, rel L2 %.4f, bias %.4f, %.2f dB\n", v[seed].name, v[seed].ms,
            v[seed].rel_l2, v[seed].bias, v[seed].psnr);
    if (a->target_db > 0)
        fprintf(f, "tune: best at >= %g dB: %s: %.2f ms, rel L2 %.4f, %.2f dB\n", a->target_db, v[best].name,
                v[best].ms, v[best].rel_l2, v[best].psnr);
    else
        fprintf(f, "tune: best within %.2f ms: %s: %.2f ms, rel L2 %.4f, %.2f dB\n", budget, v[best].name,
                v[best].ms, v[best].rel_l2, v[best].psnr);
}
