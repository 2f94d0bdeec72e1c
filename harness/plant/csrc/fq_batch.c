/*
 * fq_batch.c -- life cycle, lane access and kernel dispatch of fq_batch (see fq_batch.h).
 *
 * The stepping kernels live in fq_batch_kernel.c, compiled once per instruction-set level;
 * this file (portable flags) copies the models into the tile layout and picks the level at
 * init: the highest one within the caller's cap that __builtin_cpu_supports reports.
 */
#include "fq_batch.h"

#include <stddef.h>
#include <stdlib.h>
#include <string.h>

#define W FQ_BATCH_W

int fq_batch_cpu_level(void)
{
#if defined(__x86_64__) && defined(__GNUC__) && !defined(FQ_BATCH_NO_DISPATCH)
    __builtin_cpu_init();
    if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512vl")
        && __builtin_cpu_supports("avx512bw") && __builtin_cpu_supports("avx512dq")
        && __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) {
        return FQ_BATCH_V4;
    }
    if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")
        && __builtin_cpu_supports("bmi2")) {
        return FQ_BATCH_V3;
    }
#endif
    return FQ_BATCH_PORTABLE;
}

/* the next count * lanes doubles of the block (from *off) */
static double *take(double *B, long *off, long count)
{
    double *p = B + *off;
    *off += count;
    return p;
}

/* dst [tile][e][lane] from the lanes' src arrays (count elements each; padding lanes: lane 0) */
static void to_tiles(double *dst, const fq_plant_model *models, int B, int tiles, long count,
                     size_t field)
{
    long t, e;
    int j;
    if (count == 0) {
        return;
    }
    for (t = 0; t < tiles; ++t) {
        for (j = 0; j < W; ++j) {
            long lane = t * W + j;
            const fq_plant_model *md = models + (lane < B ? lane : 0);
            const double *src = *(const double *const *)((const char *)md + field);
            for (e = 0; e < count; ++e) {
                dst[(t * count + e) * W + j] = src ? src[e] : 0.0;
            }
        }
    }
}

int fq_batch_init(fq_batch *b, const fq_plant_model *models, int B, int level_cap)
{
    return fq_batch_init_shared(b, models, B, level_cap, NULL, NULL);
}

int fq_batch_init_shared(fq_batch *b, const fq_plant_model *models, int B, int level_cap,
                         const fq_plant_model *cubic, const double *cubic_scale)
{
    int shared = cubic != NULL && cubic_scale != NULL;
    const fq_plant_model *md = models;
    int n, np, ns, N, m, npair, nqt, nqp, joint, i, r, s, tiles;
    long L, total, off = 0, lane;
    double *blk;
    memset(b, 0, sizeof(*b));
    if (B < 1 || models == NULL) {
        return FQ_PLANT_BAD_MODEL;
    }
    n = md->n;
    np = md->n_patches;
    ns = md->n_sensors;
    if (md->mode < FQ_PLANT_SHORT || md->mode > FQ_PLANT_OPEN || n < 1 || np < 0 || ns < 0
        || !(md->dt > 0.0) || md->max_iter < 1 || !(md->rtol > 0.0)
        || (md->mode != FQ_PLANT_SHORT && np == 0)) {
        return FQ_PLANT_BAD_MODEL;
    }
    if (shared && (cubic->n != n || cubic->c3s == NULL || cubic->c3f == NULL)) {
        return FQ_PLANT_BAD_MODEL;
    }
    for (i = 1; i < B; ++i) {
        const fq_plant_model *o = models + i;
        if (o->mode != md->mode || o->n != n || o->n_patches != np || o->n_sensors != ns
            || o->dt != md->dt || o->beta != md->beta || o->gamma != md->gamma || o->rtol != md->rtol
            || o->theta_refresh != md->theta_refresh || o->max_iter != md->max_iter
            || o->x_limit != md->x_limit) {
            return FQ_PLANT_BAD_MODEL;
        }
    }
    joint = md->mode == FQ_PLANT_SHUNT || md->mode == FQ_PLANT_CURRENT || md->mode == FQ_PLANT_OPEN;
    N = joint ? n + np : n;
    m = md->mode == FQ_PLANT_SHUNT ? N : n;
    npair = N * (N + 1) / 2;
    nqt = n * (n + 1) * (n + 2) / 6;
    nqp = n * (n + 1) / 2;
    tiles = (B + W - 1) / W;
    b->mode = md->mode; b->n = n; b->np = np; b->ns = ns; b->N = N; b->m = m;
    b->npair = npair; b->nqt = nqt; b->nqp = nqp; b->B = B; b->tiles = tiles;
    b->dt = md->dt; b->beta = md->beta; b->gamma = md->gamma; b->rtol = md->rtol;
    b->theta_refresh = md->theta_refresh; b->x_limit = md->x_limit; b->max_iter = md->max_iter;
    b->reuse_steps = md->reuse_steps > 0 ? md->reuse_steps : 0;
    L = (long)tiles * W;
    /* per lane: the model, held inputs, state, factors, outputs */
    total = L * ((long)m + (long)m * N + (long)N * m * N + (shared ? 1L : (long)nqp * nqp + (long)n * nqt)
                 + (long)m * npair + (long)np * n * n + (long)np * n + m + (long)m * m + m
                 + (long)ns * n + (long)np * (1 + n + nqp) + 2L * np * np + (long)m * m
                 + np + m + (long)m * N + 3L * m + 2L * np + (long)m * m
                 + 3L * ns + 4L * np + 1L);
    /* one tile's workspace */
    if (shared) {
        total += (long)nqp * nqp + (long)n * nqt;
    }
    total += (long)W * (N + npair + nqp + nqt + ((long)m * N + 2L * m) + nqp + m + (long)m * m
                        + 6L * m + (1 + n + nqp) + (np + m) + np + 1L);
    blk = (double *)calloc((size_t)total, sizeof(double));
    b->k = (long *)calloc((size_t)L * 3, sizeof(long));
    b->status = (int *)calloc((size_t)L * 3 + (size_t)L * m + (size_t)n * n + (size_t)W * m, sizeof(int));
    b->last_err = (double *)calloc((size_t)L, sizeof(double));
    if (blk == NULL || b->k == NULL || b->status == NULL || b->last_err == NULL) {
        free(blk);
        fq_batch_free(b);
        return FQ_PLANT_NO_MEMORY;
    }
    b->block = blk;
    b->iterations = b->k + L;
    b->tangents = b->k + 2 * L;
    b->age = b->status + L;
    b->hold = b->status + 2 * L;
    b->piv = b->status + 3 * L;
    b->pidx = b->piv + L * m;
    b->kpiv = b->pidx + n * n;
#define FIELD(name, count)                                                                  \
    do {                                                                                    \
        b->name = take(blk, &off, L * (long)(count));                                       \
        to_tiles(b->name, models, B, tiles, (long)(count), offsetof(fq_plant_model, name)); \
    } while (0)
    FIELD(c0, m);
    FIELD(c1, (long)m * N);
    FIELD(c2t, (long)N * m * N);
    if (shared) {
        long e;
        b->c3s = take(blk, &off, (long)nqp * nqp);
        b->c3f = take(blk, &off, (long)n * nqt);
        memcpy(b->c3s, cubic->c3s, (size_t)nqp * (size_t)nqp * sizeof(double));
        memcpy(b->c3f, cubic->c3f, (size_t)n * (size_t)nqt * sizeof(double));
        b->c3scale = take(blk, &off, L);
        for (e = 0; e < L; ++e) {
            b->c3scale[e] = cubic_scale[e < B ? e : 0];
        }
    } else {
        FIELD(c3s, (long)nqp * nqp);
        FIELD(c3f, (long)n * nqt);
    }
    FIELD(c2f, (long)m * npair);
    FIELD(Kgi, (long)np * n * n);
    FIELD(bi, (long)np * n);
    FIELD(Mdiag, m);
    FIELD(C, (long)m * m);
    b->isc = take(blk, &off, L * m);
    to_tiles(b->isc, models, B, tiles, m, offsetof(fq_plant_model, scale));   /* inverted below */
    FIELD(rows, (long)ns * n);
    FIELD(Wq, (long)np * (1 + n + nqp));
    FIELD(Cs, (long)np * np);
    FIELD(Csinv, (long)np * np);
#undef FIELD
    b->Mc = take(blk, &off, L * m * m);
    b->u_held = take(blk, &off, L * np);
    b->c0e = take(blk, &off, L * m);
    b->c1e = take(blk, &off, L * m * N);
    b->x = take(blk, &off, L * m);
    b->v = take(blk, &off, L * m);
    b->a = take(blk, &off, L * m);
    b->Qh = take(blk, &off, L * np);
    b->Ih = take(blk, &off, L * np);
    b->LU = take(blk, &off, L * m * m);
    b->w = take(blk, &off, L * ns);
    b->wd = take(blk, &off, L * ns);
    b->wdd = take(blk, &off, L * ns);
    b->V = take(blk, &off, L * np);
    b->Q = take(blk, &off, L * np);
    b->I = take(blk, &off, L * np);
    b->Qm = take(blk, &off, L * np);
    b->y = take(blk, &off, (long)W * N);
    b->zp = take(blk, &off, (long)W * npair);
    b->zq2 = take(blk, &off, (long)W * nqp);
    b->zt = take(blk, &off, (long)W * nqt);
    b->A2 = take(blk, &off, (long)W * ((long)m * N + 2L * m));
    b->A3 = take(blk, &off, (long)W * nqp);
    b->f = take(blk, &off, (long)W * m);
    b->K = take(blk, &off, (long)W * m * m);
    b->xp = take(blk, &off, (long)W * m);
    b->vp = take(blk, &off, (long)W * m);
    b->rc = take(blk, &off, (long)W * m);
    b->d = take(blk, &off, (long)W * m);
    b->dx = take(blk, &off, (long)W * m);
    b->xn = take(blk, &off, (long)W * m);
    b->zq = take(blk, &off, (long)W * (1 + n + nqp));
    b->tmp = take(blk, &off, (long)W * (np + m));
    b->Qold = take(blk, &off, (long)W * np);
    if (off > total) {              /* cannot happen: the count above lists every array */
        fq_batch_free(b);
        return FQ_PLANT_NO_MEMORY;
    }
    for (r = 0; r < n; ++r) {
        for (s = 0; s < n; ++s) {
            int lo = r < s ? r : s, hi = r < s ? s : r;
            b->pidx[r * n + s] = lo * n - lo * (lo - 1) / 2 + (hi - lo);
        }
    }
    {
        double a0 = 1.0 / (b->beta * b->dt * b->dt), a1 = b->gamma / (b->beta * b->dt);
        long t;
        int j;
        for (t = 0; t < tiles; ++t) {
            for (j = 0; j < W; ++j) {
                for (r = 0; r < m; ++r) {
                    double *sc = b->isc + (t * m + r) * W + j;
                    if (!(*sc > 0.0)) {
                        fq_batch_free(b);
                        return FQ_PLANT_BAD_MODEL;
                    }
                    *sc = 1.0 / *sc;
                    b->piv[(t * m + r) * W + j] = r;
                    b->LU[((t * m + r) * m + r) * W + j] = 1.0;
                    for (s = 0; s < m; ++s) {
                        long e = ((t * m + r) * m + s) * W + j;
                        b->Mc[e] = a1 * b->C[e] + (r == s ? a0 * b->Mdiag[(t * m + r) * W + j] : 0.0);
                    }
                }
            }
        }
    }
    b->level = fq_batch_cpu_level();
    if (b->level > level_cap) {
        b->level = level_cap < FQ_BATCH_PORTABLE ? FQ_BATCH_PORTABLE : level_cap;
    }
    for (lane = 0; lane < L; ++lane) {
        b->age[lane] = b->reuse_steps;
    }
    fq_batch_reset(b, NULL, NULL, NULL, NULL);
    return FQ_PLANT_OK;
}

void fq_batch_free(fq_batch *b)
{
    free(b->block);
    free(b->k);
    free(b->status);
    free(b->last_err);
    b->block = NULL;
    b->k = NULL;
    b->status = NULL;
    b->last_err = NULL;
}

void fq_batch_reset(fq_batch *b, const unsigned char *mask, const double *x0, const double *v0,
                    const double *Q0)
{
    switch (b->level) {
    case FQ_BATCH_V4: fq_batch_reset_v4(b, mask, x0, v0, Q0); break;
    case FQ_BATCH_V3: fq_batch_reset_v3(b, mask, x0, v0, Q0); break;
    default: fq_batch_reset_portable(b, mask, x0, v0, Q0); break;
    }
}

int fq_batch_step(fq_batch *b, const double *u, const unsigned char *mask)
{
    switch (b->level) {
    case FQ_BATCH_V4: return fq_batch_step_v4(b, u, mask);
    case FQ_BATCH_V3: return fq_batch_step_v3(b, u, mask);
    default: return fq_batch_step_portable(b, u, mask);
    }
}

int fq_batch_run(fq_batch *b, long nsteps, const double *u, const unsigned char *mask)
{
    long k;
    int failed = 0;
    for (k = 0; k < nsteps && failed == 0; ++k) {
        failed = fq_batch_step(b, u, mask);
    }
    return failed;
}

/* the (tile, element, lane) address of lane's element e of an array of count per lane */
static long at(int lane, long count, long e)
{
    return ((long)(lane / W) * count + e) * W + lane % W;
}

void fq_batch_set_k(fq_batch *b, int lane, long k)
{
    b->k[lane] = k;
}

static void lane_copy(const double *src, long count, int lane, double *dst)
{
    long e;
    if (dst == NULL) {
        return;
    }
    for (e = 0; e < count; ++e) {
        dst[e] = src[at(lane, count, e)];
    }
}

void fq_batch_get_state(const fq_batch *b, int lane, double *x, double *v, double *a, double *Q,
                        double *I)
{
    lane_copy(b->x, b->m, lane, x);
    lane_copy(b->v, b->m, lane, v);
    lane_copy(b->a, b->m, lane, a);
    lane_copy(b->Qh, b->np, lane, Q);
    lane_copy(b->Ih, b->np, lane, I);
}

void fq_batch_get_outputs(const fq_batch *b, int lane, double *w, double *wd, double *wdd, double *V,
                          double *Q, double *I, double *Qm)
{
    lane_copy(b->w, b->ns, lane, w);
    lane_copy(b->wd, b->ns, lane, wd);
    lane_copy(b->wdd, b->ns, lane, wdd);
    lane_copy(b->V, b->np, lane, V);
    lane_copy(b->Q, b->np, lane, Q);
    lane_copy(b->I, b->np, lane, I);
    lane_copy(b->Qm, b->np, lane, Qm);
}

double fq_batch_at(const fq_batch *b, const double *array, int e, int lane)
{
    long count = (array == b->w || array == b->wd || array == b->wdd) ? b->ns : b->np;
    return array[at(lane, count, e)];
}
