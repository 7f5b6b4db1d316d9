/* bake.c — see bake.h.
 *
 * Poisson disk sets: uniform random start from PCG32(seed, stream
 * "poisson"), then soft-disk relaxation (every pair closer than a target
 * spacing R is pushed apart; points leaving the disk are projected back onto
 * its rim, so rim points are allowed), keeping the configuration with the
 * largest minimum distance. Neighbours come from a uniform grid, so one
 * iteration costs O(N). The result is rounded to float once, sorted by
 * radius (then angle, then x, y), and the figures are computed from the
 * floats. Everything is deterministic for (N, seed).
 */
#include "bake.h"

#include <ctype.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "util.h"

#define PI 3.14159265358979323846
#define MAX_POINTS 1024

/* ---- PCG32 (O'Neill, pcg32_random_r: XSH RR 64/32) ---- */

typedef struct pcg32 {
    uint64_t state, inc;
} pcg32;

static uint32_t pcg32_next(pcg32 *g)
{
    uint64_t old = g->state;
    g->state = old * 6364136223846793005ULL + g->inc;
    uint32_t xs = (uint32_t)(((old >> 18) ^ old) >> 27);
    uint32_t rot = (uint32_t)(old >> 59);
    return (xs >> rot) | (xs << ((32u - rot) & 31u));
}

static void pcg32_seed(pcg32 *g, uint64_t seed, uint64_t stream)
{
    g->state = 0;
    g->inc = (stream << 1) | 1u;
    pcg32_next(g);
    g->state += seed;
    pcg32_next(g);
}

/* [0, 1) with 32 bits */
static double u01(pcg32 *g)
{
    return pcg32_next(g) * (1.0 / 4294967296.0);
}
/* (0, 1] with 24 bits (exact in float) */
static double u01_open0(pcg32 *g)
{
    return ((pcg32_next(g) >> 8) + 1) * (1.0 / 16777216.0);
}

enum { STREAM_POISSON = 0x504f4953, STREAM_KERNEL = 0x4b45524e, STREAM_NOISE = 0x4e4f4953 };

/* ---- figures ---- */

double rs_poisson_dhex(int n)
{
    if (n < 1)
        return 0;
    double c = sqrt(2.0 * PI / (sqrt(3.0) * n));
    return c / (1.0 - c / 2.0);
}

void rs_pointset_figures(rs_pointset *ps)
{
    double dmin2 = INFINITY, maxr2 = 0;
    for (int i = 0; i < ps->n; i++) {
        double xi = ps->xy[2 * i], yi = ps->xy[2 * i + 1];
        double r2 = xi * xi + yi * yi;
        if (r2 > maxr2)
            maxr2 = r2;
        for (int j = i + 1; j < ps->n; j++) {
            double dx = xi - ps->xy[2 * j], dy = yi - ps->xy[2 * j + 1];
            double d2 = dx * dx + dy * dy;
            if (d2 < dmin2)
                dmin2 = d2;
        }
    }
    ps->max_r = sqrt(maxr2);
    if (ps->n < 2) {
        ps->d_min = 0; /* undefined for one point */
        ps->rho = 0;
    } else {
        ps->d_min = sqrt(dmin2);
        ps->rho = ps->d_min / rs_poisson_dhex(ps->n);
    }
}

void rs_pointset_weights(rs_pointset *ps, rs_weighting weighting)
{
    free(ps->w);
    ps->w = rs_malloc(sizeof(float) * (size_t)(ps->n > 0 ? ps->n : 1));
    double sum = 0;
    if (weighting == RS_WEIGHT_PAPER)
        for (int i = 0; i < ps->n; i++) {
            double x = ps->xy[2 * i], y = ps->xy[2 * i + 1];
            sum += x * x + y * y;
        }
    for (int i = 0; i < ps->n; i++) {
        double x = ps->xy[2 * i], y = ps->xy[2 * i + 1];
        /* all points at the centre: |xi|^2 weights are undefined, use 1/n */
        ps->w[i] =
            weighting == RS_WEIGHT_PAPER && sum > 0 ? (float)((x * x + y * y) / sum) : (float)(1.0 / ps->n);
    }
}

void rs_pointset_free(rs_pointset *ps)
{
    free(ps->xy);
    free(ps->w);
    memset(ps, 0, sizeof *ps);
}

/* ---- Poisson generation ---- */

typedef struct grid {
    int g; /* g x g cells over [-1, 1]^2 */
    double cell;
    int *head, *next; /* linked lists of point indices per cell */
} grid;

static int cell_of(const grid *gr, double x)
{
    int c = (int)floor((x + 1.0) / gr->cell);
    return c < 0 ? 0 : c >= gr->g ? gr->g - 1 : c;
}

static void grid_build(grid *gr, const double *p, int n)
{
    for (int i = 0; i < gr->g * gr->g; i++)
        gr->head[i] = -1;
    for (int i = 0; i < n; i++) {
        int c = cell_of(gr, p[2 * i]) + gr->g * cell_of(gr, p[2 * i + 1]);
        gr->next[i] = gr->head[c];
        gr->head[c] = i;
    }
}

static void project_disk(double *x, double *y)
{
    double r2 = *x * *x + *y * *y;
    if (r2 > 1.0) {
        double r = sqrt(r2);
        *x /= r;
        *y /= r;
    }
}

typedef struct step_acc {
    const double *p;
    double *disp;
    double R, dmin2;
    pcg32 *rng;
} step_acc;

/* Pushes I and J apart by half their overlap each (soft disks of diameter R). */
static void push_pair(step_acc *s, int i, int j)
{
    double dx = s->p[2 * i] - s->p[2 * j], dy = s->p[2 * i + 1] - s->p[2 * j + 1];
    double d2 = dx * dx + dy * dy;
    if (d2 >= s->R * s->R)
        return;
    if (d2 < s->dmin2)
        s->dmin2 = d2;
    double d = sqrt(d2), push;
    if (d < 1e-12) { /* coincident: random direction */
        double a = 2 * PI * u01(s->rng);
        dx = cos(a);
        dy = sin(a);
        push = 0.5 * s->R;
    } else {
        push = 0.5 * (s->R - d) / d;
    }
    s->disp[2 * i] += dx * push;
    s->disp[2 * i + 1] += dy * push;
    s->disp[2 * j] -= dx * push;
    s->disp[2 * j + 1] -= dy * push;
}

/* One relaxation step with target spacing R; returns the smallest pairwise
 * distance of P before the step (or R if no pair is closer than R). Each
 * pair of neighbouring cells is visited once (half stencil). */
static double relax_step(double *p, double *disp, int n, double R, double step, grid *gr, pcg32 *rng)
{
    static const int nb[4][2] = {{1, 0}, {-1, 1}, {0, 1}, {1, 1}};
    grid_build(gr, p, n);
    memset(disp, 0, sizeof(double) * 2 * (size_t)n);
    step_acc s = {p, disp, R, R * R, rng};
    int g = gr->g;
    for (int cy = 0; cy < g; cy++) {
        for (int cx = 0; cx < g; cx++) {
            int h = gr->head[cx + g * cy];
            for (int i = h; i >= 0; i = gr->next[i])
                for (int j = gr->next[i]; j >= 0; j = gr->next[j])
                    push_pair(&s, i, j);
            for (int k = 0; k < 4; k++) {
                int ox = cx + nb[k][0], oy = cy + nb[k][1];
                if (ox < 0 || ox >= g || oy >= g)
                    continue;
                int h2 = gr->head[ox + g * oy];
                for (int i = h; i >= 0; i = gr->next[i])
                    for (int j = h2; j >= 0; j = gr->next[j])
                        push_pair(&s, i, j);
            }
        }
    }
    for (int i = 0; i < n; i++) {
        p[2 * i] += step * disp[2 * i];
        p[2 * i + 1] += step * disp[2 * i + 1];
        project_disk(&p[2 * i], &p[2 * i + 1]);
    }
    return sqrt(s.dmin2);
}

static int cmp_point(const void *a, const void *b)
{
    const float *p = a, *q = b;
    double rp = (double)p[0] * p[0] + (double)p[1] * p[1];
    double rq = (double)q[0] * q[0] + (double)q[1] * q[1];
    if (rp != rq)
        return rp < rq ? -1 : 1;
    double ap = atan2(p[1], p[0]), aq = atan2(q[1], q[0]);
    if (ap != aq)
        return ap < aq ? -1 : 1;
    if (p[0] != q[0])
        return p[0] < q[0] ? -1 : 1;
    if (p[1] != q[1])
        return p[1] < q[1] ? -1 : 1;
    return 0;
}

/* Tuning (figures in tests/test_bake.c and the helper's report):
 * ITERS relaxation steps for N <= 256, fewer above (ITERS * 256 / N, at
 * least MIN_ITERS); a run stops early after PATIENCE steps without a better
 * minimum distance; small sets get several random starts (RESTART_BUDGET / N,
 * at most MAX_RESTARTS) because they jam in poor local optima. */
#define ITERS 300
#define MIN_ITERS 100
#define PATIENCE 60
#define RESTART_BUDGET 400
#define MAX_RESTARTS 8

typedef struct relax_ctx {
    int n;
    double R;
    double *p, *prev, *disp, *best;
    double best_d;
    grid gr;
} relax_ctx;

/* One random start plus relaxation; updates c->best / c->best_d. */
static void relax_run(relax_ctx *c, pcg32 *rng, int iters)
{
    int n = c->n;
    size_t bytes = sizeof(double) * 2 * (size_t)n;
    for (int i = 0; i < n; i++) { /* uniform in the disk by rejection: no libm trig */
        double x, y;
        do {
            x = 2 * u01(rng) - 1;
            y = 2 * u01(rng) - 1;
        } while (x * x + y * y > 1.0);
        c->p[2 * i] = x;
        c->p[2 * i + 1] = y;
    }
    double run_best = -1;
    int since = 0;
    for (int it = 0; it <= iters && since < PATIENCE; it++) {
        double step = it < iters ? 0.8 - 0.6 * it / iters : 0.0; /* last: measure only */
        memcpy(c->prev, c->p, bytes);
        double d = relax_step(c->p, c->disp, n, c->R, step, &c->gr, rng);
        /* d is the spacing of PREV, the state before the step */
        if (d > run_best) {
            run_best = d;
            since = 0;
        } else {
            since++;
        }
        if (d > c->best_d) {
            c->best_d = d;
            memcpy(c->best, c->prev, bytes);
        }
    }
}

/* The relaxed set of N points for SEED, rounded to float, into XY (2n). */
static void poisson_compute(int n, uint32_t seed, float *xy)
{
    pcg32 rng;
    pcg32_seed(&rng, seed, STREAM_POISSON);
    size_t bytes = sizeof(double) * 2 * (size_t)n;
    relax_ctx c;
    memset(&c, 0, sizeof c);
    c.n = n;
    c.p = rs_malloc(bytes);
    c.prev = rs_malloc(bytes);
    c.disp = rs_malloc(bytes);
    c.best = rs_calloc(2 * (size_t)n, sizeof(double));
    if (n > 1) { /* one point stays at the centre */
        c.R = rs_poisson_dhex(n);
        if (c.R > 2.0)
            c.R = 2.0;
        c.gr.g = (int)floor(2.0 / c.R); /* cells at least R wide */
        if (c.gr.g < 1)
            c.gr.g = 1;
        c.gr.cell = 2.0 / c.gr.g;
        c.gr.head = rs_malloc(sizeof(int) * (size_t)(c.gr.g * c.gr.g));
        c.gr.next = rs_malloc(sizeof(int) * (size_t)n);
        c.best_d = -1;
        int iters = n <= 256 ? ITERS : ITERS * 256 / n;
        if (iters < MIN_ITERS)
            iters = MIN_ITERS;
        int restarts = RESTART_BUDGET / n;
        restarts = restarts < 1 ? 1 : restarts > MAX_RESTARTS ? MAX_RESTARTS : restarts;
        for (int r = 0; r < restarts; r++)
            relax_run(&c, &rng, iters);
        free(c.gr.head);
        free(c.gr.next);
    }
    for (int i = 0; i < 2 * n; i++)
        xy[i] = (float)c.best[i];
    /* rounding may push a rim point out by an ulp: pull it back in */
    for (int i = 0; i < n; i++) {
        float *q = &xy[2 * i];
        while ((double)q[0] * q[0] + (double)q[1] * q[1] > 1.0) {
            q[0] = nextafterf(q[0], 0.0f);
            q[1] = nextafterf(q[1], 0.0f);
        }
    }
    qsort(xy, (size_t)n, sizeof(float) * 2, cmp_point);
    free(c.p);
    free(c.prev);
    free(c.disp);
    free(c.best);
}

/* Generated sets are pure functions of (n, seed), and a sweep or a tune asks
 * for the same few sets once per variant (16 variants of a 4 x 4 sweep share
 * 4 RSM sets and one of each PCSS set): the process keeps the first
 * MEMO_CAP of them. Two workers that miss at once both compute the set
 * (the same bytes); the first to come back stores it. */
#define MEMO_CAP 64
static struct {
    int n;
    uint32_t seed;
    float *xy;
} memo[MEMO_CAP];
static int memo_len;
static pthread_mutex_t memo_lock = PTHREAD_MUTEX_INITIALIZER;

/* Copies the remembered set (n, seed) into XY; 0 if there is none. */
static int memo_get(int n, uint32_t seed, float *xy)
{
    int found = 0;
    pthread_mutex_lock(&memo_lock);
    for (int i = 0; i < memo_len && !found; i++) {
        if (memo[i].n == n && memo[i].seed == seed) {
            memcpy(xy, memo[i].xy, sizeof(float) * 2 * (size_t)n);
            found = 1;
        }
    }
    pthread_mutex_unlock(&memo_lock);
    return found;
}

static void memo_put(int n, uint32_t seed, const float *xy)
{
    pthread_mutex_lock(&memo_lock);
    int have = 0;
    for (int i = 0; i < memo_len && !have; i++)
        have = memo[i].n == n && memo[i].seed == seed;
    if (!have && memo_len < MEMO_CAP) {
        memo[memo_len].xy = rs_malloc(sizeof(float) * 2 * (size_t)n);
        memcpy(memo[memo_len].xy, xy, sizeof(float) * 2 * (size_t)n);
        memo[memo_len].n = n;
        memo[memo_len].seed = seed;
        memo_len++;
    }
    pthread_mutex_unlock(&memo_lock);
}

static int poisson_set(int n, uint32_t seed, rs_pointset *out, int use_memo)
{
    memset(out, 0, sizeof *out);
    if (n < 1 || n > MAX_POINTS) {
        rs_error("poisson: n=%d: out of range, want 1..%d", n, MAX_POINTS);
        return RS_ERR;
    }
    out->n = n;
    out->xy = rs_malloc(sizeof(float) * 2 * (size_t)n);
    if (!use_memo) {
        poisson_compute(n, seed, out->xy);
    } else if (!memo_get(n, seed, out->xy)) {
        poisson_compute(n, seed, out->xy);
        memo_put(n, seed, out->xy);
    }
    rs_pointset_figures(out);
    rs_pointset_weights(out, RS_WEIGHT_UNIFORM);
    out->seed = seed;
    snprintf(out->source, sizeof out->source, "generated");
    return RS_OK;
}

int rs_poisson_generate(int n, uint32_t seed, rs_pointset *out)
{
    return poisson_set(n, seed, out, 1);
}

int rs_poisson_generate_fresh(int n, uint32_t seed, rs_pointset *out)
{
    return poisson_set(n, seed, out, 0);
}

/* ---- CSV ---- */

void rs_pointset_print_csv(const rs_pointset *ps, FILE *f)
{
    if (strcmp(ps->source, "generated") == 0)
        fprintf(f, "# n=%d seed=%u generated\n", ps->n, (unsigned)ps->seed);
    else
        fprintf(f, "# n=%d source=%s\n", ps->n, ps->source);
    fprintf(f, "# rho=%.6f d_min=%.6f max_r=%.6f d_hex=%.6f\n", ps->rho, ps->d_min, ps->max_r,
            rs_poisson_dhex(ps->n));
    for (int i = 0; i < ps->n; i++) {
        char a[32], b[32];
        fprintf(f, "%s,%s\n", rs_fmt_float(a, ps->xy[2 * i]), rs_fmt_float(b, ps->xy[2 * i + 1]));
    }
}

static char *trim(char *s)
{
    while (*s == ' ' || *s == '\t')
        s++;
    size_t n = strlen(s);
    while (n > 0 && (s[n - 1] == ' ' || s[n - 1] == '\t' || s[n - 1] == '\r'))
        s[--n] = 0;
    return s;
}

int rs_pointset_load_csv(const char *path, rs_pointset *out)
{
    memset(out, 0, sizeof *out);
    size_t len;
    char *text = rs_read_file(path, &len); /* prints "PATH: cannot read: ..." */
    if (!text)
        return RS_ERR;
    if (strlen(text) != len) {
        rs_error("%s: binary data (NUL byte), want CSV rows x,y", path);
        free(text);
        return RS_ERR;
    }
    if (strlen(path) >= RS_PATH_MAX) {
        rs_error("%s: path too long", path);
        free(text);
        return RS_ERR;
    }
    float *xy = rs_malloc(sizeof(float) * 2 * MAX_POINTS);
    int n = 0, lineno = 0, seen_row = 0;
    char *line = text;
    int rc = RS_OK;
    while (line && rc == RS_OK) {
        char *nl = strchr(line, '\n');
        if (nl)
            *nl = 0;
        lineno++;
        char *hash = strchr(line, '#');
        if (hash)
            *hash = 0;
        char *s = trim(line);
        line = nl ? nl + 1 : NULL;
        if (!*s)
            continue;
        char shown[96]; /* the row as written, for messages */
        snprintf(shown, sizeof shown, "%s", s);
        int first = !seen_row;
        seen_row = 1;
        char *comma = strchr(s, ',');
        if (comma)
            *comma = 0;
        double x, y;
        int bad_x = rs_parse_double(s, &x) != RS_OK;
        if (first && bad_x)
            continue; /* a header row ("x,y") before the first point */
        if (!comma || strchr(comma + 1, ',')) {
            rs_error("%s:%d: '%s': want 2 columns x,y", path, lineno, shown);
            rc = RS_ERR;
            break;
        }
        int bad_y = rs_parse_double(comma + 1, &y) != RS_OK;
        if (bad_x || bad_y) {
            rs_error("%s:%d: '%s': %s is not a finite number, want x,y", path, lineno, shown,
                     bad_x ? "x" : "y");
            rc = RS_ERR;
            break;
        }
        float fxv = (float)x, fyv = (float)y;
        double r = sqrt((double)fxv * fxv + (double)fyv * fyv);
        if (!(r <= 1.0 + 1e-6)) {
            rs_error("%s:%d: '%s': outside the unit disk (|xi| = %.9g), want |xi| <= 1", path, lineno, shown,
                     r);
            rc = RS_ERR;
            break;
        }
        if (n == MAX_POINTS) {
            rs_error("%s:%d: too many points, want 1..%d", path, lineno, MAX_POINTS);
            rc = RS_ERR;
            break;
        }
        xy[2 * n] = fxv;
        xy[2 * n + 1] = fyv;
        n++;
    }
    free(text);
    if (rc == RS_OK && n == 0) {
        rs_error("%s: no points, want 1..%d rows x,y", path, MAX_POINTS);
        rc = RS_ERR;
    }
    if (rc != RS_OK) {
        free(xy);
        return RS_ERR;
    }
    out->n = n;
    out->xy = rs_realloc(xy, sizeof(float) * 2 * (size_t)n);
    snprintf(out->source, sizeof out->source, "%s", path);
    rs_pointset_figures(out);
    rs_pointset_weights(out, RS_WEIGHT_UNIFORM);
    return RS_OK;
}

/* ---- SSAO kernel and noise ---- */

static float *ssao_kernel(int k, uint32_t seed)
{
    pcg32 g;
    pcg32_seed(&g, seed, STREAM_KERNEL);
    float *out = rs_malloc(sizeof(float) * 3 * (size_t)k);
    for (int i = 0; i < k; i++) {
        double x = 2 * u01(&g) - 1, y = 2 * u01(&g) - 1;
        double z = u01_open0(&g); /* (0, 1]: strictly above the surface */
        double len = sqrt(x * x + y * y + z * z);
        double t = (double)i / k;
        double scale = u01_open0(&g) * (0.1 + 0.9 * t * t); /* mix(0.1, 1, (i/K)^2) */
        out[3 * i] = (float)(x / len * scale);
        out[3 * i + 1] = (float)(y / len * scale);
        out[3 * i + 2] = (float)(z / len * scale);
    }
    return out;
}

static float *ssao_noise(int m, uint32_t seed)
{
    pcg32 g;
    pcg32_seed(&g, seed, STREAM_NOISE);
    float *out = rs_malloc(sizeof(float) * 2 * (size_t)(m * m));
    for (int i = 0; i < m * m; i++) {
        double a = 2 * PI * u01(&g);
        out[2 * i] = (float)cos(a);
        out[2 * i + 1] = (float)sin(a);
    }
    return out;
}

/* ---- everything a variant bakes ---- */

static int build_set(const char *csv, int n, uint32_t seed, rs_pointset *out)
{
    if (csv && csv[0])
        return rs_pointset_load_csv(csv, out);
    return rs_poisson_generate(n, seed, out);
}

int rs_bake_build(const rs_variant *v, rs_bake *out)
{
    memset(out, 0, sizeof *out);
    if (build_set(v->rsm_points, v->rsm_samples, v->rsm_seed, &out->rsm) != RS_OK ||
        build_set(v->pcss_points, v->pcss_samples, v->pcss_seed, &out->pcss) != RS_OK ||
        build_set(v->pcss_blocker_points, v->pcss_blocker_samples, v->pcss_seed + 1000u, &out->blocker) !=
            RS_OK) {
        rs_bake_free(out);
        return RS_ERR;
    }
    if (v->ssao_kernel < 1 || v->ssao_kernel > 256 || v->ssao_noise < 1 || v->ssao_noise > 16) {
        rs_error("bake: ssao.kernel=%d ssao.noise=%d: out of range, want 1..256 and 1..16", v->ssao_kernel,
                 v->ssao_noise);
        rs_bake_free(out);
        return RS_ERR;
    }
    rs_pointset_weights(&out->rsm, v->rsm_weighting);
    out->kernel_n = v->ssao_kernel;
    out->kernel = ssao_kernel(v->ssao_kernel, v->ssao_seed);
    out->noise_m = v->ssao_noise;
    out->noise = ssao_noise(v->ssao_noise, v->ssao_seed);
    return RS_OK;
}

void rs_bake_free(rs_bake *b)
{
    rs_pointset_free(&b->rsm);
    rs_pointset_free(&b->pcss);
    rs_pointset_free(&b->blocker);
    free(b->kernel);
    free(b->noise);
    memset(b, 0, sizeof *b);
}
