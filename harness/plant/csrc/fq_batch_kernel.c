/*
 * fq_batch_kernel.c -- the stepping kernels of fq_batch (see fq_batch.h), one lane tile at a time.
 *
 * Compiled once per instruction-set level with -DFQ_BATCH_SUFFIX=portable|v3|v4 (and that
 * level's -march); every loop over lanes is innermost with the fixed count FQ_BATCH_W, every
 * sum runs in one fixed order per lane (compile without -fassociative-math and with
 * -ffp-contract=off: the levels then give the same bits).  Mirrors fq_plant.c step by step.
 */
#include "fq_batch.h"

#include <math.h>
#include <string.h>

#ifndef FQ_BATCH_SUFFIX
#define FQ_BATCH_SUFFIX portable
#endif
#define FQ_CAT2(a, b) a##_##b
#define FQ_CAT(a, b) FQ_CAT2(a, b)
#define FQ_K(name) FQ_CAT(name, FQ_BATCH_SUFFIX)

#ifndef NAN
#define NAN (0.0 / 0.0)
#endif

#define W FQ_BATCH_W
#define LANES(j) for ((j) = 0; (j) < W; ++(j))

typedef double lanes_t[W];
/* one element of a tile: W lanes (GCC vector extension; lowered to SSE2, AVX2 or AVX-512
   registers by the level's -march, element-wise IEEE operations in every case) */
#if defined(__AVX512F__)
#define VW 8
#elif defined(__AVX__)
#define VW 4
#else
#define VW 2
#endif
typedef double vd __attribute__((vector_size(VW * sizeof(double)), aligned(8)));
/* element e of a tile array p, lanes h .. h + VW - 1 (h: the slice loop's variable) */
#define V(p, e) (*(vd *)((p) + (long)(e) * W + h))
#define VC(p, e) (*(const vd *)((p) + (long)(e) * W + h))
#define SLICES for (h = 0; h < W; h += VW)

/* --- per-tile dense kernels (every array [element][lane]) -------------------------------- */

#define NSL (W / VW)

/* out[r] = sum_k a[r][k] z[k] for r < rows (a: rows x len per lane), four rows and all W lanes
   at a time (4 W / VW independent accumulation chains) */
static void gemv(const double *restrict a, const double *restrict z, int len, int rows,
                 double *restrict out)
{
    int r, k, q, h;
    for (r = 0; r + 3 < rows; r += 4) {
        const double *a0 = a + (long)r * len * W, *a1 = a0 + (long)len * W;
        const double *a2 = a1 + (long)len * W, *a3 = a2 + (long)len * W;
        vd s0[NSL], s1[NSL], s2[NSL], s3[NSL];
        for (q = 0; q < NSL; ++q) {
            vd zero = {0.0};
            s0[q] = zero;
            s1[q] = zero;
            s2[q] = zero;
            s3[q] = zero;
        }
        for (k = 0; k < len; ++k) {
            long o = (long)k * W;
            for (q = 0; q < NSL; ++q) {
                long e = o + q * VW;
                vd zq = *(const vd *)(z + e);
                s0[q] += *(const vd *)(a0 + e) * zq;
                s1[q] += *(const vd *)(a1 + e) * zq;
                s2[q] += *(const vd *)(a2 + e) * zq;
                s3[q] += *(const vd *)(a3 + e) * zq;
            }
        }
        for (q = 0; q < NSL; ++q) {
            h = q * VW;
            V(out, r) = s0[q];
            V(out, r + 1) = s1[q];
            V(out, r + 2) = s2[q];
            V(out, r + 3) = s3[q];
        }
    }
    for (; r < rows; ++r) {
        const double *a0 = a + (long)r * len * W;
        SLICES {
            vd s0 = {0.0};
            for (k = 0; k < len; ++k) {
                s0 += VC(a0, k) * VC(z, k);
            }
            V(out, r) = s0;
        }
    }
}

/* out[r] = alpha sum_k c[r][k] z[k]: one coefficient set c (rows x len, not per lane) shared
   by the lanes, scaled per lane by alpha (W lanes); four rows and all W lanes at a time (eight
   independent accumulation chains on AVX2: one broadcast of c feeds W / VW vector products) */
static void gemv_shared(const double *restrict c, const double *restrict z, int len, int rows,
                        const double *restrict alpha, double *restrict out)
{
    int r, k, q, h = 0;
    for (r = 0; r + 3 < rows; r += 4) {
        const double *c0 = c + (long)r * len, *c1 = c0 + len, *c2 = c1 + len, *c3 = c2 + len;
        vd s0[NSL], s1[NSL], s2[NSL], s3[NSL];
        for (q = 0; q < NSL; ++q) {
            vd zero = {0.0};
            s0[q] = zero;
            s1[q] = zero;
            s2[q] = zero;
            s3[q] = zero;
        }
        for (k = 0; k < len; ++k) {
            const double *zk = z + (long)k * W;
            double b0 = c0[k], b1 = c1[k], b2 = c2[k], b3 = c3[k];
            for (q = 0; q < NSL; ++q) {
                vd zq = *(const vd *)(zk + q * VW);
                s0[q] += b0 * zq;
                s1[q] += b1 * zq;
                s2[q] += b2 * zq;
                s3[q] += b3 * zq;
            }
        }
        for (q = 0; q < NSL; ++q) {
            h = q * VW;
            V(out, r) = VC(alpha, 0) * s0[q];
            V(out, r + 1) = VC(alpha, 0) * s1[q];
            V(out, r + 2) = VC(alpha, 0) * s2[q];
            V(out, r + 3) = VC(alpha, 0) * s3[q];
        }
    }
    for (; r < rows; ++r) {
        const double *c0 = c + (long)r * len;
        SLICES {
            vd s0 = {0.0};
            for (k = 0; k < len; ++k) {
                s0 += c0[k] * VC(z, k);
            }
            V(out, r) = VC(alpha, 0) * s0;
        }
    }
}

/* LU with partial pivoting per lane of the (m, m) tile A in place; piv (m lanes); sing[j] set
   when lane j is singular */
static void lu_factor(double *restrict A, int *restrict piv, int m, int *sing)
{
    int i, j, k, c, h;
    for (k = 0; k < m; ++k) {
        lanes_t best;
        int pk[W];
        LANES(j) {
            best[j] = fabs(A[((long)k * m + k) * W + j]);
            pk[j] = k;
        }
        for (i = k + 1; i < m; ++i) {
            LANES(j) {
                double v = fabs(A[((long)i * m + k) * W + j]);
                if (v > best[j]) {
                    best[j] = v;
                    pk[j] = i;
                }
            }
        }
        LANES(j) {
            piv[k * W + j] = pk[j];
            if (!(best[j] > 0.0)) {
                sing[j] = 1;
            }
            if (pk[j] != k) {           /* rare: a row swap of this lane alone */
                for (c = 0; c < m; ++c) {
                    double t = A[((long)k * m + c) * W + j];
                    A[((long)k * m + c) * W + j] = A[((long)pk[j] * m + c) * W + j];
                    A[((long)pk[j] * m + c) * W + j] = t;
                }
            }
        }
        for (i = k + 1; i < m; ++i) {
            double *ri = A + (long)i * m * W, *rk = A + (long)k * m * W;
            SLICES {
                vd l = V(ri, k) / V(rk, k);
                V(ri, k) = l;
                for (c = k + 1; c < m; ++c) {
                    V(ri, c) -= l * V(rk, c);
                }
            }
        }
    }
}

/* solve (LU) x = b in place (b: m lanes) */
static void lu_solve(const double *restrict LU, const int *restrict piv, double *restrict b, int m)
{
    int i, j, c, h;
    for (i = 0; i < m; ++i) {
        LANES(j) {
            int p = piv[i * W + j];
            if (p != i) {
                double t = b[i * W + j];
                b[i * W + j] = b[p * W + j];
                b[p * W + j] = t;
            }
        }
    }
    for (i = 1; i < m; ++i) {
        const double *row = LU + (long)i * m * W;
        SLICES {
            vd s = {0.0};
            for (c = 0; c < i; ++c) {
                s += VC(row, c) * V(b, c);
            }
            V(b, i) -= s;
        }
    }
    for (i = m - 1; i >= 0; --i) {
        const double *row = LU + (long)i * m * W;
        SLICES {
            vd s = V(b, i);
            for (c = i + 1; c < m; ++c) {
                s -= VC(row, c) * V(b, c);
            }
            V(b, i) = s / VC(row, i);
        }
    }
}

/* --- one tile's view of the batch -------------------------------------------------------- */

typedef struct {
    const fq_batch *b;
    long t;            /* tile index */
    const double *c0, *c1, *c2t, *c3s, *c2f, *c3f, *Kgi, *bi, *Mdiag, *C, *isc, *rows, *Wq, *Cs, *Csinv, *Mc;
    double *u_held, *c0e, *c1e, *x, *v, *a, *Qh, *Ih, *LU;
    int *piv;
    double *w, *wd, *wdd, *V, *Q, *I, *Qm;
    const double *c3scale;     /* shared cubic: per-lane factor (NULL: per-lane cubic) */
} tile;

static tile tile_of(const fq_batch *b, long t)
{
    tile T;
    long n = b->n, np = b->np, ns = b->ns, N = b->N, m = b->m;
    long npair = b->npair, nqt = b->nqt, nqp = b->nqp, L = t * W;
    T.b = b;
    T.t = t;
    T.c0 = b->c0 + L * m;
    T.c1 = b->c1 + L * m * N;
    T.c2t = b->c2t + L * N * m * N;
    T.c3s = b->c3scale ? b->c3s : b->c3s + L * nqp * nqp;
    T.c3scale = b->c3scale ? b->c3scale + L : NULL;
    T.c2f = b->c2f + L * m * npair;
    T.c3f = b->c3scale ? b->c3f : b->c3f + L * n * nqt;
    T.Kgi = b->Kgi + L * np * n * n;
    T.bi = b->bi + L * np * n;
    T.Mdiag = b->Mdiag + L * m;
    T.C = b->C + L * m * m;
    T.isc = b->isc + L * m;
    T.rows = b->rows + L * ns * n;
    T.Wq = b->Wq + L * np * (1 + n + nqp);
    T.Cs = b->Cs + L * np * np;
    T.Csinv = b->Csinv + L * np * np;
    T.Mc = b->Mc + L * m * m;
    T.u_held = b->u_held + L * np;
    T.c0e = b->c0e + L * m;
    T.c1e = b->c1e + L * m * N;
    T.x = b->x + L * m;
    T.v = b->v + L * m;
    T.a = b->a + L * m;
    T.Qh = b->Qh + L * np;
    T.Ih = b->Ih + L * np;
    T.LU = b->LU + L * m * m;
    T.piv = b->piv + L * m;
    T.w = b->w + L * ns;
    T.wd = b->wd + L * ns;
    T.wdd = b->wdd + L * ns;
    T.V = b->V + L * np;
    T.Q = b->Q + L * np;
    T.I = b->I + L * np;
    T.Qm = b->Qm + L * np;
    return T;
}

/* y = [x, held charges], its pairs, the pairs of q and (when asked) the triples of q */
static void monomials(const tile *T, const double *restrict x, int triples)
{
    const fq_batch *b = T->b;
    int N = b->N, n = b->n, m = b->m, s, t, u, h;
    long k = 0, kt = 0;
    double *restrict y = b->y, *restrict zp = b->zp, *restrict zq2 = b->zq2, *restrict zt = b->zt;
    memcpy(y, x, (size_t)m * W * sizeof(double));
    if (N > m) {
        memcpy(y + (long)m * W, T->Qh, (size_t)(N - m) * W * sizeof(double));
    }
    for (t = 0; t < N; ++t) {
        for (u = t; u < N; ++u, ++k) {
            SLICES V(zp, k) = V(y, t) * V(y, u);
        }
    }
    k = 0;
    for (t = 0; t < n; ++t) {
        for (u = t; u < n; ++u, ++k) {
            SLICES V(zq2, k) = V(y, t) * V(y, u);
        }
    }
    if (!triples) {
        return;
    }
    k = 0;
    for (s = 0; s < n; ++s) {
        for (t = s; t < n; ++t, ++k) {
            long kt0 = kt;
            SLICES {
                vd q2 = V(zq2, k);
                for (u = t, kt = kt0; u < n; ++u, ++kt) {
                    V(zt, kt) = q2 * V(y, u);
                }
            }
        }
    }
}

/* f (m) and the effective tangent K = dF/dx + Mc (m, m) at x, every lane of the tile */
static void system_eval(const tile *T, const double *x)
{
    const fq_batch *b = T->b;
    int m = b->m, N = b->N, n = b->n, r, s, kk, h;
    long mN = (long)m * N, e;
    double *restrict A2 = b->A2, *restrict A3 = b->A3, *restrict y = b->y;
    monomials(T, x, 0);
    memset(A2, 0, (size_t)mN * W * sizeof(double));
    for (kk = 0; kk < N; ++kk) {
        const double *restrict c = T->c2t + (long)kk * mN * W;
        SLICES {
            vd yk = VC(y, kk);
            for (e = 0; e < mN; ++e) {
                V(A2, e) += VC(c, e) * yk;
            }
        }
    }
    if (T->c3scale) {
        gemv_shared(T->c3s, b->zq2, b->nqp, b->nqp, T->c3scale, A3);
    } else {
        gemv(T->c3s, b->zq2, b->nqp, b->nqp, A3);
    }
    for (r = 0; r < m; ++r) {
        const double *c1 = T->c1e + (long)r * N * W, *a2 = A2 + (long)r * N * W;
        const int *pi = b->pidx + r * n;
        SLICES {
            vd fr = VC(T->c0e, r), zero = {0.0};
            for (s = 0; s < N; ++s) {
                vd a3 = (r < n && s < n) ? V(A3, pi[s]) : zero;
                fr += (VC(c1, s) + VC(a2, s) + a3) * V(y, s);
                if (s < m) {
                    V(b->K, (long)r * m + s) = (VC(c1, s) + 2.0 * VC(a2, s) + 3.0 * a3)
                                               + VC(T->Mc, (long)r * m + s);
                }
            }
            V(b->f, r) = fr;
        }
    }
}

/* f (m) alone at x */
static void force_eval(const tile *T, const double *x)
{
    const fq_batch *b = T->b;
    int m = b->m, N = b->N, n = b->n, r, s, h;
    double *t2 = b->A2, *t3 = b->A2 + (long)m * W;
    monomials(T, x, 1);
    gemv(T->c2f, b->zp, b->npair, m, t2);
    if (T->c3scale) {
        gemv_shared(T->c3f, b->zt, b->nqt, n, T->c3scale, t3);
    } else {
        gemv(T->c3f, b->zt, b->nqt, n, t3);
    }
    for (r = 0; r < m; ++r) {
        const double *c1 = T->c1e + (long)r * N * W;
        SLICES {
            vd dl = {0.0}, zero = {0.0};
            for (s = 0; s < N; ++s) {
                dl += VC(c1, s) * V(b->y, s);
            }
            V(b->f, r) = VC(T->c0e, r) + dl + V(t2, r) + (r < n ? V(t3, r) : zero);
        }
    }
}

/* Q at zero voltage of q (the first n of x) -> Qm */
static void mechanical_charge(const tile *T, const double *x)
{
    const fq_batch *b = T->b;
    int n = b->n, np = b->np, t, u, jp, j;
    long k = 1 + n, L = 1 + n + b->nqp, l;
    double *zq = b->zq;
    LANES(j) {
        zq[j] = 1.0;
    }
    memcpy(zq + W, x, (size_t)n * W * sizeof(double));
    for (t = 0; t < n; ++t) {
        for (u = t; u < n; ++u, ++k) {
            LANES(j) {
                zq[k * W + j] = x[t * W + j] * x[u * W + j];
            }
        }
    }
    for (jp = 0; jp < np; ++jp) {
        lanes_t s;
        const double *row = T->Wq + (long)jp * L * W;
        LANES(j) {
            s[j] = 0.0;
        }
        for (l = 0; l < L; ++l) {
            LANES(j) {
                s[j] += row[l * W + j] * zq[l * W + j];
            }
        }
        LANES(j) {
            T->Qm[jp * W + j] = s[j];
        }
    }
}

/* the lane sum sum_k a[k] z[k] (a, z: len lanes) into s */
static void lane_dot(const double *restrict a, const double *restrict z, int len, double *restrict s)
{
    int k, h;
    SLICES {
        vd acc = {0.0};
        for (k = 0; k < len; ++k) {
            acc += VC(a, k) * VC(z, k);
        }
        V(s, 0) = acc;
    }
}

/* the outputs of the tile from its state (a pure function of the state: recomputing a lane
   whose state did not change gives the same bits) */
static void update_outputs(const tile *T)
{
    const fq_batch *b = T->b;
    int n = b->n, np = b->np, mode = b->mode, i, jp, j;
    lanes_t s;
    for (i = 0; i < b->ns; ++i) {
        const double *row = T->rows + (long)i * n * W;
        lane_dot(row, T->x, n, s);
        LANES(j) {
            T->w[i * W + j] = s[j];
        }
        lane_dot(row, T->v, n, s);
        LANES(j) {
            T->wd[i * W + j] = s[j];
        }
        lane_dot(row, T->a, n, s);
        LANES(j) {
            T->wdd[i * W + j] = s[j];
        }
    }
    if (np == 0) {
        return;
    }
    mechanical_charge(T, T->x);
    for (jp = 0; jp < np; ++jp) {
        switch (mode) {
        case FQ_PLANT_SHORT:
            lane_dot(T->bi + (long)jp * n * W, T->v, n, s);
            LANES(j) {
                T->V[jp * W + j] = 0.0;
                T->Q[jp * W + j] = T->Qm[jp * W + j];
                T->I[jp * W + j] = s[j];
            }
            break;
        case FQ_PLANT_VOLTAGE:
            lane_dot(T->Cs + (long)jp * np * W, T->u_held, np, s);
            LANES(j) {
                T->V[jp * W + j] = T->u_held[jp * W + j];
                T->Q[jp * W + j] = T->Qm[jp * W + j] + s[j];
                T->I[jp * W + j] = NAN;
            }
            break;
        case FQ_PLANT_SHUNT:
            LANES(j) {
                T->Q[jp * W + j] = T->x[(n + jp) * W + j];
                T->I[jp * W + j] = T->v[(n + jp) * W + j];
            }
            break;
        default:
            LANES(j) {
                T->Q[jp * W + j] = T->Qh[jp * W + j];
                T->I[jp * W + j] = T->Ih[jp * W + j];
            }
            break;
        }
    }
    if (mode != FQ_PLANT_SHORT && mode != FQ_PLANT_VOLTAGE) {
        double *dq = b->tmp;
        for (jp = 0; jp < np; ++jp) {
            LANES(j) {
                dq[jp * W + j] = T->Q[jp * W + j] - T->Qm[jp * W + j];
            }
        }
        for (jp = 0; jp < np; ++jp) {
            lane_dot(T->Csinv + (long)jp * np * W, dq, np, s);
            LANES(j) {
                T->V[jp * W + j] = s[j];
            }
        }
    }
}

/* voltage mode: the masked lanes hold u; the tile's c0e, c1e are recomputed from c0, c1 when
   any lane's voltage changed (from scratch: an unchanged lane gets the same bits) */
static void hold_voltage(const tile *T, const double *u, const unsigned char *mask)
{
    const fq_batch *b = T->b;
    int n = b->n, np = b->np, m = b->m, N = b->N, jp, j, i, h;
    long lane0 = T->t * W, e, nn = (long)n * n;
    int same = 1;
    LANES(j) {
        long lane = lane0 + j;
        if (lane >= b->B || (mask != NULL && !mask[lane])) {
            continue;
        }
        for (jp = 0; jp < np; ++jp) {
            double v = u ? u[lane * np + jp] : 0.0;
            if (v != T->u_held[jp * W + j]) {
                same = 0;
            }
            T->u_held[jp * W + j] = v;
        }
    }
    if (same) {
        return;
    }
    memcpy(T->c1e, T->c1, (size_t)m * N * W * sizeof(double));
    memcpy(T->c0e, T->c0, (size_t)m * W * sizeof(double));
    for (jp = 0; jp < np; ++jp) {
        const double *K = T->Kgi + (long)jp * nn * W, *Vh = T->u_held + jp * W;
        SLICES {
            vd Vj = VC(Vh, 0);
            for (e = 0; e < nn; ++e) {
                V(T->c1e, e) += Vj * VC(K, e);
            }
            for (i = 0; i < n; ++i) {
                V(T->c0e, i) -= Vj * VC(T->bi, (long)jp * n + i);
            }
        }
    }
}

/* --- reset and step ------------------------------------------------------------------------ */

static int lane_on(const fq_batch *b, long lane, const unsigned char *mask)
{
    return lane < b->B && (mask == NULL || mask[lane]);
}

void FQ_K(fq_batch_reset)(fq_batch *b, const unsigned char *mask, const double *x0, const double *v0,
                          const double *Q0)
{
    long t;
    int m = b->m, np = b->np, N = b->N, r, jp, j;
    for (t = 0; t < b->tiles; ++t) {
        tile T = tile_of(b, t);
        int on[W], any = 0;
        LANES(j) {
            on[j] = lane_on(b, t * W + j, mask);
            any |= on[j];
        }
        if (!any) {
            continue;
        }
        LANES(j) {
            long lane = t * W + j;
            if (!on[j]) {
                continue;
            }
            for (r = 0; r < m; ++r) {
                T.x[r * W + j] = x0 ? x0[lane * m + r] : 0.0;
                T.v[r * W + j] = v0 ? v0[lane * m + r] : 0.0;
            }
            for (jp = 0; jp < np; ++jp) {
                T.u_held[jp * W + j] = 0.0;
                T.Ih[jp * W + j] = 0.0;
            }
            for (r = 0; r < m; ++r) {
                T.c0e[r * W + j] = T.c0[r * W + j];
            }
            for (r = 0; r < m * N; ++r) {
                T.c1e[(long)r * W + j] = T.c1[(long)r * W + j];
            }
            b->k[lane] = 0;
            b->iterations[lane] = 0;
            b->tangents[lane] = 0;
            b->status[lane] = FQ_PLANT_OK;
            b->age[lane] = b->reuse_steps;
            b->hold[lane] = 0;
        }
        if (np) {
            mechanical_charge(&T, T.x);
            LANES(j) {
                long lane = t * W + j;
                if (!on[j]) {
                    continue;
                }
                for (jp = 0; jp < np; ++jp) {
                    T.Qh[jp * W + j] = Q0 ? Q0[lane * np + jp] : T.Qm[jp * W + j];
                }
            }
        }
        force_eval(&T, T.x);
        for (r = 0; r < m; ++r) {
            lanes_t cv;
            lane_dot(T.C + (long)r * m * W, T.v, m, cv);
            LANES(j) {
                if (on[j]) {
                    double rhs = -cv[j] - b->f[r * W + j];
                    double md = T.Mdiag[r * W + j];
                    T.a[r * W + j] = md != 0.0 ? rhs / md : 0.0;
                }
            }
        }
        update_outputs(&T);
    }
}

static double scaled(double d, double isc)
{
    return fabs(d * isc);
}

/* f at x for the lanes of live[], and for those of need[] also fresh LU factors of the
   effective tangent there (into the tile's factors; sing[] for a singular one).  A lane's f
   comes from the tangent evaluation when it refreshes and from the force alone otherwise,
   whatever the other lanes do (as fq_plant.c, lane by lane). */
static void evaluate(const tile *T, const double *x, const int *live, const int *need, int *sing)
{
    fq_batch *b = (fq_batch *)T->b;
    int m = b->m, i, j, any_need = 0, any_other = 0;
    long lane0 = T->t * W;
    LANES(j) {
        any_need |= need[j];
        any_other |= live[j] && !need[j];
        sing[j] = 0;
    }
    if (!any_need) {
        force_eval(T, x);
        return;
    }
    system_eval(T, x);
    lu_factor(b->K, b->kpiv, m, sing);
    if (any_other) {
        memcpy(b->dx, b->f, (size_t)m * W * sizeof(double));
        force_eval(T, x);
        LANES(j) {
            if (need[j]) {
                for (i = 0; i < m; ++i) {
                    b->f[i * W + j] = b->dx[i * W + j];
                }
            }
        }
    }
    LANES(j) {
        long lane = lane0 + j;
        if (!need[j]) {
            continue;
        }
        b->tangents[lane] += 1;
        b->age[lane] = 0;
        if (sing[j]) {
            b->age[lane] = b->reuse_steps;
            continue;
        }
        for (i = 0; i < m * m; ++i) {
            T->LU[(long)i * W + j] = b->K[(long)i * W + j];
        }
        for (i = 0; i < m; ++i) {
            T->piv[i * W + j] = b->kpiv[i * W + j];
        }
    }
}

/* Newton / modified Newton of the tile's lanes live[] from the predictor; st[], it[] per lane */
static void newton(const tile *T, const int *live_in, int *st, int *it, int *reused)
{
    fq_batch *b = (fq_batch *)T->b;
    int m = b->m, i, j, any;
    long lane0 = T->t * W;
    int live[W], need[W], fresh[W], ok[W], sing[W];
    lanes_t err, errp;
    LANES(j) {
        long lane = lane0 + j;
        live[j] = live_in[j];
        st[j] = FQ_PLANT_OK;
        it[j] = 0;
        ok[j] = 0;
        fresh[j] = 0;
        sing[j] = 0;
        need[j] = live[j] && !(b->age[lane] < b->reuse_steps && b->hold[lane] == 0);
        reused[j] = live[j] && !need[j];
        err[j] = 0.0;
    }
    /* first iteration at the predictor */
    evaluate(T, b->xp, live, need, sing);
    LANES(j) {
        if (need[j] && sing[j]) {
            st[j] = FQ_PLANT_SINGULAR;
            live[j] = 0;
        }
    }
    for (i = 0; i < m; ++i) {
        LANES(j) {
            b->d[i * W + j] = b->rc[i * W + j] - b->f[i * W + j];
        }
    }
    lu_solve(T->LU, T->piv, b->d, m);
    LANES(j) {
        if (!live[j]) {
            continue;
        }
        it[j] = 1;
        for (i = 0; i < m; ++i) {
            double di = b->d[i * W + j], e = scaled(di, T->isc[i * W + j]);
            b->xn[i * W + j] = b->xp[i * W + j] + di;
            if (!(e <= err[j])) {
                err[j] = e;
            }
        }
        ok[j] = err[j] < b->rtol;
    }
    for (;;) {
        int run[W];
        any = 0;
        LANES(j) {
            run[j] = live[j] && !ok[j] && it[j] < b->max_iter && isfinite(err[j]);
            any |= run[j];
        }
        if (!any) {
            break;
        }
        LANES(j) {
            if (run[j]) {
                it[j] += 1;
                errp[j] = err[j];
            }
            need[j] = run[j] && fresh[j];
        }
        evaluate(T, b->xn, run, need, sing);
        LANES(j) {
            if (need[j] && sing[j]) {
                st[j] = FQ_PLANT_SINGULAR;
                live[j] = 0;
                run[j] = 0;
            }
        }
        for (i = 0; i < m; ++i) {
            lanes_t md;
            lane_dot(T->Mc + (long)i * m * W, b->d, m, md);
            LANES(j) {
                b->dx[i * W + j] = b->rc[i * W + j] - md[j] - b->f[i * W + j];
            }
        }
        lu_solve(T->LU, T->piv, b->dx, m);
        LANES(j) {
            double theta;
            if (!run[j]) {
                continue;
            }
            err[j] = 0.0;
            for (i = 0; i < m; ++i) {
                double dxi = b->dx[i * W + j], e = scaled(dxi, T->isc[i * W + j]);
                b->d[i * W + j] += dxi;
                b->xn[i * W + j] = b->xp[i * W + j] + b->d[i * W + j];
                if (!(e <= err[j])) {
                    err[j] = e;
                }
            }
            theta = errp[j] != 0.0 ? err[j] / errp[j] : HUGE_VAL;
            ok[j] = err[j] < b->rtol || (theta < 1.0 && theta * err[j] < (1.0 - theta) * b->rtol);
            fresh[j] = theta > b->theta_refresh;
        }
    }
    LANES(j) {
        if (!live[j]) {
            continue;
        }
        b->last_err[lane0 + j] = err[j];
        if (!ok[j]) {
            st[j] = isfinite(err[j]) ? FQ_PLANT_NO_CONVERGENCE : FQ_PLANT_DIVERGED;
        }
    }
}

int FQ_K(fq_batch_step)(fq_batch *b, const double *u, const unsigned char *mask)
{
    long t;
    int m = b->m, np = b->np, i, jp, j, failed = 0;
    double dt = b->dt;
    double cxa = dt * dt * (0.5 - b->beta), cva = dt * (1.0 - b->gamma), cv = dt * b->gamma;
    double a0 = 1.0 / (b->beta * dt * dt);
    for (t = 0; t < b->tiles; ++t) {
        tile T = tile_of(b, t);
        int on[W], st[W], it[W], reused[W], any = 0;
        double *Qold = b->Qold;
        LANES(j) {
            on[j] = lane_on(b, t * W + j, mask);
            any |= on[j];
        }
        if (!any) {
            continue;
        }
        if (b->mode == FQ_PLANT_VOLTAGE) {
            hold_voltage(&T, u, mask);
        } else if (b->mode == FQ_PLANT_CURRENT) {
            LANES(j) {
                long lane = t * W + j;
                for (jp = 0; jp < np; ++jp) {
                    Qold[jp * W + j] = T.Qh[jp * W + j];
                    if (on[j]) {
                        T.Ih[jp * W + j] = u ? u[lane * np + jp] : 0.0;
                        T.Qh[jp * W + j] += dt * T.Ih[jp * W + j];
                    }
                }
            }
        }
        for (i = 0; i < m; ++i) {
            LANES(j) {
                b->xp[i * W + j] = T.x[i * W + j] + dt * T.v[i * W + j] + cxa * T.a[i * W + j];
                b->vp[i * W + j] = T.v[i * W + j] + cva * T.a[i * W + j];
            }
        }
        for (i = 0; i < m; ++i) {
            lanes_t cvp;
            lane_dot(T.C + (long)i * m * W, b->vp, m, cvp);
            LANES(j) {
                b->rc[i * W + j] = -cvp[j];
            }
        }
        newton(&T, on, st, it, reused);
        LANES(j) {
            long lane = t * W + j;
            if (!on[j]) {
                continue;
            }
            b->iterations[lane] += it[j];
            if (b->age[lane] < b->reuse_steps) {
                b->age[lane] += 1;
            }
            if (b->hold[lane] > 0) {
                b->hold[lane] -= 1;
            }
            if (reused[j] && it[j] > FQ_PLANT_REUSE_ITERS) {
                b->hold[lane] = b->reuse_steps;
            }
            if (st[j] == FQ_PLANT_OK) {
                for (i = 0; i < m; ++i) {
                    double ai = a0 * b->d[i * W + j];
                    double vi = b->vp[i * W + j] + cv * ai;
                    double xi = b->xn[i * W + j];
                    if (!isfinite(xi) || !isfinite(vi)
                        || (b->x_limit > 0.0 && fabs(xi * T.isc[i * W + j]) > b->x_limit)) {
                        st[j] = FQ_PLANT_DIVERGED;
                        break;
                    }
                }
            }
            b->status[lane] = st[j];
            if (st[j] != FQ_PLANT_OK) {
                failed += 1;
                if (b->mode == FQ_PLANT_CURRENT) {
                    for (jp = 0; jp < np; ++jp) {
                        T.Qh[jp * W + j] = Qold[jp * W + j];
                    }
                }
                continue;
            }
            for (i = 0; i < m; ++i) {
                double ai = a0 * b->d[i * W + j];
                T.a[i * W + j] = ai;
                T.v[i * W + j] = b->vp[i * W + j] + cv * ai;
                T.x[i * W + j] = b->xn[i * W + j];
            }
            b->k[lane] += 1;
        }
        update_outputs(&T);
    }
    return failed;
}
