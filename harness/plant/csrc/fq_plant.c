/*
 * fq_plant.c -- the reduced nonlinear panel plant: Newmark-beta with Newton (see fq_plant.h).
 *
 * Mirrors flutterquell.design.plant.ReducedPlant and flutterquell.design.newmark.Newmark
 * (dense path): predictor, a full Newton iteration at the predictor, then modified Newton
 * (force only, the same LU factors) while the scaled increment contracts by theta_refresh or
 * better, a fresh tangent otherwise; convergence when the scaled increment is below rtol or
 * the remaining error estimated from the contraction rate is.
 */
#include "fq_plant.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#ifndef NAN
#define NAN (0.0 / 0.0)
#endif

/* --- small dense kernels ---------------------------------------------------------------- */

/* out[0..len) += alpha * col[0..len) */
static void axpy(double *out, const double *col, double alpha, int len)
{
    int i;
    for (i = 0; i < len; ++i) {
        out[i] += alpha * col[i];
    }
}

/* sum_i a[i] b[i] (compiled with reassociation allowed, this loop vectorises) */
static double dot(const double *a, const double *b, int len)
{
    double acc = 0.0;
    int i;
    for (i = 0; i < len; ++i) {
        acc += a[i] * b[i];
    }
    return acc;
}

/* out[i] = sum_k a[i lda + k] b[k] for i < rows: four rows at a time (four independent
   accumulation chains sharing the loads of b) */
static void gemv(const double *a, long lda, const double *b, int len, int rows, double *out)
{
    int r = 0, i;
    for (; r + 3 < rows; r += 4) {
        const double *a0 = a + r * lda, *a1 = a0 + lda, *a2 = a1 + lda, *a3 = a2 + lda;
        double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
        for (i = 0; i < len; ++i) {
            double bi = b[i];
            s0 += a0[i] * bi;
            s1 += a1[i] * bi;
            s2 += a2[i] * bi;
            s3 += a3[i] * bi;
        }
        out[r] = s0;
        out[r + 1] = s1;
        out[r + 2] = s2;
        out[r + 3] = s3;
    }
    for (; r < rows; ++r) {
        out[r] = dot(a + r * lda, b, len);
    }
}

/* LU with partial pivoting of the (m, m) row-major A in place; 0 or FQ_PLANT_SINGULAR */
static int lu_factor(double *A, int *piv, int m)
{
    int i, j, k;
    for (k = 0; k < m; ++k) {
        int pk = k;
        double best = fabs(A[k * m + k]);
        for (i = k + 1; i < m; ++i) {
            double v = fabs(A[i * m + k]);
            if (v > best) {
                best = v;
                pk = i;
            }
        }
        piv[k] = pk;
        if (!(best > 0.0)) {
            return FQ_PLANT_SINGULAR;
        }
        if (pk != k) {
            for (j = 0; j < m; ++j) {
                double t = A[k * m + j];
                A[k * m + j] = A[pk * m + j];
                A[pk * m + j] = t;
            }
        }
        for (i = k + 1; i < m; ++i) {
            double l = A[i * m + k] / A[k * m + k];
            A[i * m + k] = l;
            if (l != 0.0) {
                for (j = k + 1; j < m; ++j) {
                    A[i * m + j] -= l * A[k * m + j];
                }
            }
        }
    }
    return FQ_PLANT_OK;
}

/* solve (LU) x = b in place */
static void lu_solve(const double *LU, const int *piv, double *b, int m)
{
    int i, j;
    for (i = 0; i < m; ++i) {
        if (piv[i] != i) {
            double t = b[i];
            b[i] = b[piv[i]];
            b[piv[i]] = t;
        }
    }
    for (i = 1; i < m; ++i) {
        b[i] -= dot(LU + i * m, b, i);
    }
    for (i = m - 1; i >= 0; --i) {
        double s = b[i];
        for (j = i + 1; j < m; ++j) {
            s -= LU[i * m + j] * b[j];
        }
        b[i] = s / LU[i * m + i];
    }
}

/* --- the polynomial force ----------------------------------------------------------------- */

/* y from the state x (charges held for current/open), its pairs (t <= u), the pairs of q
   and (when asked) the triples of q (s <= t <= u) */
static void monomials(fq_plant *p, const double *x, int triples)
{
    int N = p->N, n = p->n, s, t, u, k = 0, kt = 0;
    double *y = p->y;
    memcpy(y, x, (size_t)p->m * sizeof(double));
    if (N > p->m) {
        memcpy(y + p->m, p->Qh, (size_t)(N - p->m) * sizeof(double));
    }
    for (t = 0; t < N; ++t) {
        for (u = t; u < N; ++u) {
            p->zp[k++] = y[t] * y[u];
        }
    }
    k = 0;
    for (t = 0; t < n; ++t) {
        for (u = t; u < n; ++u) {
            p->zq2[k++] = y[t] * y[u];
        }
    }
    if (!triples) {
        return;
    }
    k = 0;
    for (s = 0; s < n; ++s) {
        for (t = s; t < n; ++t, ++k) {
            for (u = t; u < n; ++u) {
                p->zt[kt++] = p->zq2[k] * y[u];
            }
        }
    }
}

/* f (m) and the effective tangent Keff = dF/dx + Mc (m, m) at x */
static void system_eval(fq_plant *p, const double *x)
{
    int m = p->m, N = p->N, n = p->n, mN = p->m * p->N, r, s, k;
    double *A2 = p->A2, *A3 = p->A3;
    monomials(p, x, 0);
    memset(A2, 0, (size_t)mN * sizeof(double));
    for (k = 0; k < N; ++k) {
        axpy(A2, p->c2t + (long)k * mN, p->y[k], mN);
    }
    gemv(p->c3s, p->nqp, p->zq2, p->nqp, p->nqp, A3);
    for (r = 0; r < m; ++r) {
        double fr = p->c0e[r];
        const double *c1 = p->c1e + r * N, *a2 = A2 + r * N;
        const int *pi = p->pidx + r * n;
        for (s = 0; s < N; ++s) {
            double a3 = (r < n && s < n) ? A3[pi[s]] : 0.0;
            fr += (c1[s] + a2[s] + a3) * p->y[s];
            if (s < m) {
                p->Keff[r * m + s] = (c1[s] + 2.0 * a2[s] + 3.0 * a3) + p->Mc[r * m + s];
            }
        }
        p->f[r] = fr;
    }
}

/* f (m) alone at x, from the monomials [y, pairs of y, triples of q] */
static void force_eval(fq_plant *p, const double *x)
{
    int m = p->m, N = p->N, n = p->n, r;
    double *f = p->f;
    monomials(p, x, 1);
    double *t2 = p->A2, *t3 = p->A2 + m;       /* A2 is free between system evaluations */
    gemv(p->c2f, p->npair, p->zp, p->npair, m, t2);
    gemv(p->c3f, p->nqt, p->zt, p->nqt, n, t3);
    for (r = 0; r < m; ++r) {
        f[r] = p->c0e[r] + dot(p->c1e + r * N, p->y, N) + t2[r] + (r < n ? t3[r] : 0.0);
    }
}

/* voltage mode: fold the held voltages into the constant and linear terms */
static void hold_voltage(fq_plant *p, const double *u)
{
    int n = p->n, j, i;
    int same = 1;
    for (j = 0; j < p->np; ++j) {
        double v = u ? u[j] : 0.0;
        if (v != p->u_held[j]) {
            same = 0;
        }
        p->u_held[j] = v;
    }
    if (same) {
        return;
    }
    memcpy(p->c1e, p->c1, (size_t)p->m * (size_t)p->N * sizeof(double));
    memcpy(p->c0e, p->c0, (size_t)p->m * sizeof(double));
    for (j = 0; j < p->np; ++j) {
        double V = p->u_held[j];
        if (V != 0.0) {
            axpy(p->c1e, p->Kgi + (long)j * n * n, V, n * n);
            for (i = 0; i < n; ++i) {
                p->c0e[i] -= V * p->bi[j * n + i];
            }
        }
    }
}

/* --- life cycle --------------------------------------------------------------------------- */

/* the next count doubles of block B (from *off), filled from src when given */
static double *take(double *B, long *off, long count, const double *src)
{
    double *ptr = B + *off;
    if (src != NULL && count > 0) {
        memcpy(ptr, src, (size_t)count * sizeof(double));
    }
    *off += count;
    return ptr;
}

int fq_plant_init(fq_plant *p, const fq_plant_model *md)
{
    int n = md->n, np = md->n_patches, ns = md->n_sensors, N, m, npair, nqt, nqp, joint, r, s;
    long total, off = 0, sz_c2t, sz_c3s;
    double *B;
    memset(p, 0, sizeof(*p));
    if (md->mode < FQ_PLANT_SHORT || md->mode > FQ_PLANT_OPEN || n < 1 || np < 0 || ns < 0
        || !(md->dt > 0.0) || md->max_iter < 1 || !(md->rtol > 0.0)
        || (md->mode != FQ_PLANT_SHORT && np == 0)) {
        return FQ_PLANT_BAD_MODEL;
    }
    joint = md->mode == FQ_PLANT_SHUNT || md->mode == FQ_PLANT_CURRENT || md->mode == FQ_PLANT_OPEN;
    N = joint ? n + np : n;
    m = md->mode == FQ_PLANT_SHUNT ? N : n;
    npair = N * (N + 1) / 2;
    nqt = n * (n + 1) * (n + 2) / 6;
    nqp = n * (n + 1) / 2;
    p->mode = md->mode; p->n = n; p->np = np; p->ns = ns; p->N = N; p->m = m;
    p->npair = npair; p->nqt = nqt; p->nqp = nqp;
    p->dt = md->dt; p->beta = md->beta; p->gamma = md->gamma; p->rtol = md->rtol;
    p->theta_refresh = md->theta_refresh; p->max_iter = md->max_iter; p->x_limit = md->x_limit;
    sz_c2t = (long)N * (long)m * (long)N;
    sz_c3s = (long)nqp * (long)nqp;
    total = (long)m + (long)m * N + sz_c2t + sz_c3s + (long)m * npair + (long)n * nqt
            + (long)np * n * n + (long)np * n + (long)m + (long)m * m + (long)m
            + (long)ns * n + (long)np * (1 + n + nqp) + 2 * (long)np * np
            /* held inputs, state, workspace */
            + (long)np + (long)m + (long)m * N + 3 * (long)m + 2 * (long)np
            + (long)m + N + npair + nqp + nqt + (long)m * N + 2 * (long)m + nqp + m + 2 * (long)m * m + 6 * (long)m
            + (1 + n + nqp) + 2 * (long)np + (long)m
            + 3 * (long)ns + 3 * (long)np;
    B = (double *)calloc((size_t)total, sizeof(double));
    p->piv = (int *)calloc((size_t)(m + n * n), sizeof(int));
    if (B == NULL || p->piv == NULL) {
        free(B);
        free(p->piv);
        p->piv = NULL;
        return FQ_PLANT_NO_MEMORY;
    }
    p->block = B;
    p->c0 = take(B, &off, m, md->c0);
    p->c1 = take(B, &off, (long)m * N, md->c1);
    p->c2t = take(B, &off, sz_c2t, md->c2t);
    p->c3s = take(B, &off, sz_c3s, md->c3s);
    p->c2f = take(B, &off, (long)m * npair, md->c2f);
    p->c3f = take(B, &off, (long)n * nqt, md->c3f);
    p->Kgi = take(B, &off, (long)np * n * n, md->Kgi);
    p->bi = take(B, &off, (long)np * n, md->bi);
    p->Mdiag = take(B, &off, m, md->Mdiag);
    p->C = take(B, &off, (long)m * m, md->C);
    p->scale = take(B, &off, m, md->scale);
    p->rows = take(B, &off, (long)ns * n, md->rows);
    p->Wq = take(B, &off, (long)np * (1 + n + nqp), md->Wq);
    p->Cs = take(B, &off, (long)np * np, md->Cs);
    p->Csinv = take(B, &off, (long)np * np, md->Csinv);
    p->u_held = take(B, &off, np, NULL);
    p->c0e = take(B, &off, m, md->c0);
    p->c1e = take(B, &off, (long)m * N, md->c1);
    p->x = take(B, &off, m, NULL);
    p->v = take(B, &off, m, NULL);
    p->a = take(B, &off, m, NULL);
    p->Qh = take(B, &off, np, NULL);
    p->Ih = take(B, &off, np, NULL);
    p->isc = take(B, &off, m, NULL);
    p->y = take(B, &off, N, NULL);
    p->zp = take(B, &off, npair, NULL);
    p->zq2 = take(B, &off, nqp, NULL);
    p->zt = take(B, &off, nqt, NULL);
    p->A2 = take(B, &off, (long)m * N + 2 * (long)m, NULL);
    p->A3 = take(B, &off, nqp, NULL);
    p->f = take(B, &off, m, NULL);
    p->Keff = take(B, &off, (long)m * m, NULL);
    p->Mc = take(B, &off, (long)m * m, NULL);
    p->xp = take(B, &off, m, NULL);
    p->vp = take(B, &off, m, NULL);
    p->rc = take(B, &off, m, NULL);
    p->d = take(B, &off, m, NULL);
    p->dx = take(B, &off, m, NULL);
    p->xn = take(B, &off, m, NULL);
    p->zq = take(B, &off, 1 + n + nqp, NULL);
    p->Qm = take(B, &off, np, NULL);
    p->tmp = take(B, &off, np + m, NULL);
    p->out.w = take(B, &off, ns, NULL);
    p->out.wd = take(B, &off, ns, NULL);
    p->out.wdd = take(B, &off, ns, NULL);
    p->out.V = take(B, &off, np, NULL);
    p->out.Q = take(B, &off, np, NULL);
    p->out.I = take(B, &off, np, NULL);
    p->pidx = p->piv + m;
    for (r = 0; r < n; ++r) {
        for (s = 0; s < n; ++s) {
            int lo = r < s ? r : s, hi = r < s ? s : r;
            p->pidx[r * n + s] = lo * n - lo * (lo - 1) / 2 + (hi - lo);
        }
    }
    if (off > total) {              /* cannot happen: the count above lists every array */
        fq_plant_free(p);
        return FQ_PLANT_NO_MEMORY;
    }
    {
        double a0 = 1.0 / (p->beta * p->dt * p->dt), a1 = p->gamma / (p->beta * p->dt);
        for (r = 0; r < m; ++r) {
            if (!(p->scale[r] > 0.0)) {
                fq_plant_free(p);
                return FQ_PLANT_BAD_MODEL;
            }
            p->isc[r] = 1.0 / p->scale[r];
            for (s = 0; s < m; ++s) {
                p->Mc[r * m + s] = a1 * p->C[r * m + s] + (r == s ? a0 * p->Mdiag[r] : 0.0);
            }
        }
    }
    return fq_plant_reset(p, NULL, NULL, NULL);
}

void fq_plant_free(fq_plant *p)
{
    free(p->block);
    free(p->piv);
    p->block = NULL;
    p->piv = NULL;
}

/* Q at zero voltage of the modal coordinates q (n): Wq [1, q, pairs(q)] -> p->Qm */
static void mechanical_charge(fq_plant *p, const double *q)
{
    int n = p->n, t, u, k = 1 + n, j, L = 1 + p->n + p->nqp;
    p->zq[0] = 1.0;
    memcpy(p->zq + 1, q, (size_t)n * sizeof(double));
    for (t = 0; t < n; ++t) {
        for (u = t; u < n; ++u) {
            p->zq[k++] = q[t] * q[u];
        }
    }
    for (j = 0; j < p->np; ++j) {
        p->Qm[j] = dot(p->Wq + (long)j * L, p->zq, L);
    }
}

void fq_plant_update_outputs(fq_plant *p)
{
    int n = p->n, np = p->np, i, j;
    p->out.t = p->t;
    for (i = 0; i < p->ns; ++i) {
        const double *row = p->rows + i * n;
        p->out.w[i] = dot(row, p->x, n);
        p->out.wd[i] = dot(row, p->v, n);
        p->out.wdd[i] = dot(row, p->a, n);
    }
    if (np == 0) {
        return;
    }
    mechanical_charge(p, p->x);
    for (j = 0; j < np; ++j) {
        switch (p->mode) {
        case FQ_PLANT_SHORT:
            p->out.V[j] = 0.0;
            p->out.Q[j] = p->Qm[j];
            p->out.I[j] = dot(p->bi + j * n, p->v, n);
            break;
        case FQ_PLANT_VOLTAGE:
            p->out.V[j] = p->u_held[j];
            p->out.Q[j] = p->Qm[j] + dot(p->Cs + j * np, p->u_held, np);
            p->out.I[j] = NAN;
            break;
        case FQ_PLANT_SHUNT:
            p->out.Q[j] = p->x[n + j];
            p->out.I[j] = p->v[n + j];
            break;
        default:
            p->out.Q[j] = p->Qh[j];
            p->out.I[j] = p->Ih[j];
            break;
        }
    }
    if (p->mode != FQ_PLANT_SHORT && p->mode != FQ_PLANT_VOLTAGE) {
        for (j = 0; j < np; ++j) {
            p->tmp[j] = p->out.Q[j] - p->Qm[j];
        }
        for (j = 0; j < np; ++j) {
            p->out.V[j] = dot(p->Csinv + j * np, p->tmp, np);
        }
    }
}

int fq_plant_reset(fq_plant *p, const double *x0, const double *v0, const double *Q0)
{
    int m = p->m, r;
    for (r = 0; r < m; ++r) {
        p->x[r] = x0 ? x0[r] : 0.0;
        p->v[r] = v0 ? v0[r] : 0.0;
    }
    if (p->np) {
        mechanical_charge(p, p->x);
        memcpy(p->Qh, Q0 ? Q0 : p->Qm, (size_t)p->np * sizeof(double));
        memset(p->Ih, 0, (size_t)p->np * sizeof(double));
    }
    p->k = 0;
    p->t = 0.0;
    p->iterations = 0;
    p->status = FQ_PLANT_OK;
    memset(p->u_held, 0, (size_t)p->np * sizeof(double));
    memcpy(p->c1e, p->c1, (size_t)m * (size_t)p->N * sizeof(double));
    memcpy(p->c0e, p->c0, (size_t)m * sizeof(double));
    /* a(0) = M^-1 (-C v - f(x)); zero on a state without inertia */
    force_eval(p, p->x);
    for (r = 0; r < m; ++r) {
        double rhs = -dot(p->C + r * m, p->v, m) - p->f[r];
        p->a[r] = p->Mdiag[r] != 0.0 ? rhs / p->Mdiag[r] : 0.0;
    }
    fq_plant_update_outputs(p);
    return FQ_PLANT_OK;
}

void fq_plant_set_state(fq_plant *p, double t, long k, const double *x, const double *v,
                        const double *a, const double *Q, const double *I)
{
    size_t bm = (size_t)p->m * sizeof(double), bp = (size_t)p->np * sizeof(double);
    p->t = t;
    p->k = k;
    memcpy(p->x, x, bm);
    memcpy(p->v, v, bm);
    memcpy(p->a, a, bm);
    if (Q != NULL && p->np) {
        memcpy(p->Qh, Q, bp);
    }
    if (I != NULL && p->np) {
        memcpy(p->Ih, I, bp);
    }
    fq_plant_update_outputs(p);
}

/* --- stepping ----------------------------------------------------------------------------- */

static double scaled_max(const fq_plant *p, const double *d)
{
    double e = 0.0;
    int i;
    for (i = 0; i < p->m; ++i) {
        double v = fabs(d[i] * p->isc[i]);
        if (!(v <= e)) {          /* NaN propagates */
            e = v;
        }
    }
    return e;
}

/* Newton / modified Newton from the predictor; the converged d = x - xp in p->d */
static int newton(fq_plant *p, int *iters)
{
    int m = p->m, it = 1, fresh = 0, ok, i, st;
    double err, err_prev;
    system_eval(p, p->xp);
    st = lu_factor(p->Keff, p->piv, m);
    if (st != FQ_PLANT_OK) {
        return st;
    }
    for (i = 0; i < m; ++i) {
        p->d[i] = p->rc[i] - p->f[i];
    }
    lu_solve(p->Keff, p->piv, p->d, m);
    for (i = 0; i < m; ++i) {
        p->xn[i] = p->xp[i] + p->d[i];
    }
    err = scaled_max(p, p->d);
    ok = err < p->rtol;
    while (!ok && it < p->max_iter) {
        double theta;
        if (!isfinite(err)) {
            break;
        }
        ++it;
        err_prev = err;
        if (fresh) {
            system_eval(p, p->xn);
            st = lu_factor(p->Keff, p->piv, m);
            if (st != FQ_PLANT_OK) {
                return st;
            }
        } else {
            force_eval(p, p->xn);
        }
        for (i = 0; i < m; ++i) {
            p->dx[i] = p->rc[i] - dot(p->Mc + i * m, p->d, m) - p->f[i];
        }
        lu_solve(p->Keff, p->piv, p->dx, m);
        for (i = 0; i < m; ++i) {
            p->d[i] += p->dx[i];
            p->xn[i] = p->xp[i] + p->d[i];
        }
        err = scaled_max(p, p->dx);
        theta = err_prev != 0.0 ? err / err_prev : HUGE_VAL;
        ok = err < p->rtol || (theta < 1.0 && theta * err < (1.0 - theta) * p->rtol);
        fresh = theta > p->theta_refresh;
    }
    *iters = it;
    p->last_err = err;
    if (ok) {
        return FQ_PLANT_OK;
    }
    return isfinite(err) ? FQ_PLANT_NO_CONVERGENCE : FQ_PLANT_DIVERGED;
}

int fq_plant_step(fq_plant *p, const double *u)
{
    int m = p->m, np = p->np, i, j, st, iters = 0;
    double dt = p->dt;
    double cxa = dt * dt * (0.5 - p->beta), cva = dt * (1.0 - p->gamma), cv = dt * p->gamma;
    double a0 = 1.0 / (p->beta * dt * dt);
    double *Qold = p->tmp;          /* current mode: the charge before this step */
    if (p->mode == FQ_PLANT_VOLTAGE) {
        hold_voltage(p, u);
    } else if (p->mode == FQ_PLANT_CURRENT) {
        for (j = 0; j < np; ++j) {
            Qold[j] = p->Qh[j];
            p->Ih[j] = u ? u[j] : 0.0;
            p->Qh[j] += dt * p->Ih[j];
        }
    }
    for (i = 0; i < m; ++i) {
        p->xp[i] = p->x[i] + dt * p->v[i] + cxa * p->a[i];
        p->vp[i] = p->v[i] + cva * p->a[i];
    }
    for (i = 0; i < m; ++i) {
        p->rc[i] = -dot(p->C + i * m, p->vp, m);
    }
    st = newton(p, &iters);
    p->iterations += iters;
    if (st == FQ_PLANT_OK) {
        for (i = 0; i < m; ++i) {
            double ai = a0 * p->d[i];
            double vi = p->vp[i] + cv * ai;
            if (!isfinite(p->xn[i]) || !isfinite(vi)
                || (p->x_limit > 0.0 && fabs(p->xn[i] * p->isc[i]) > p->x_limit)) {
                st = FQ_PLANT_DIVERGED;
                break;
            }
        }
    }
    if (st != FQ_PLANT_OK) {
        if (p->mode == FQ_PLANT_CURRENT) {
            memcpy(p->Qh, Qold, (size_t)np * sizeof(double));
        }
        p->status = st;
        return st;
    }
    for (i = 0; i < m; ++i) {
        p->a[i] = a0 * p->d[i];
        p->v[i] = p->vp[i] + cv * p->a[i];
        p->x[i] = p->xn[i];
    }
    p->k += 1;
    p->t = (double)p->k * dt;
    p->status = FQ_PLANT_OK;
    fq_plant_update_outputs(p);
    return FQ_PLANT_OK;
}

int fq_plant_run(fq_plant *p, long nsteps, const double *u, double *w0)
{
    long k;
    for (k = 0; k < nsteps; ++k) {
        int st = fq_plant_step(p, u);
        if (st != FQ_PLANT_OK) {
            return st;
        }
        if (w0 != NULL && p->ns > 0) {
            w0[k] = p->out.w[0];
        }
    }
    return FQ_PLANT_OK;
}
