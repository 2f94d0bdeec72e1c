/* fq_lqg.c -- see fq_lqg.h */
#include <math.h>
#include <string.h>

#include "fq_lqg.h"

static void lqg_reset(void *ctx)
{
    fq_lqg *g = (fq_lqg *)ctx;
    memset(g->xp, 0, (size_t)g->n * sizeof(double));
    memset(g->xh, 0, (size_t)g->n * sizeof(double));
    memset(g->u, 0, (size_t)g->m * sizeof(double));
    g->fault = 0;
}

static void lqg_step(void *ctx, const double *y, double *out)
{
    fq_lqg *g = (fq_lqg *)ctx;
    int n = g->n, p = g->p, m = g->m, i, j;
    for (i = 0; i < p; ++i) {
        if (!isfinite(y[i])) {
            g->fault = 1;
            memset(g->xp, 0, (size_t)n * sizeof(double));
            memset(g->u, 0, (size_t)m * sizeof(double));
            memset(out, 0, (size_t)m * sizeof(double));
            return;
        }
    }
    for (i = 0; i < p; ++i) {
        double cx = 0.0, du = 0.0;
        for (j = 0; j < n; ++j) {
            cx += g->C[(long)i * n + j] * g->xp[j];
        }
        for (j = 0; j < m; ++j) {
            du += g->D[(long)i * m + j] * g->u[j];
        }
        g->r[i] = ((y[i] - g->y0[i]) - cx) - du;
    }
    for (i = 0; i < n; ++i) {
        double s = 0.0;
        for (j = 0; j < p; ++j) {
            s += g->M[(long)i * p + j] * g->r[j];
        }
        g->xh[i] = g->xp[i] + s;
    }
    for (i = 0; i < m; ++i) {
        double s = 0.0;
        for (j = 0; j < n; ++j) {
            s += g->K[(long)i * n + j] * g->xh[j];
        }
        s = -s;
        if (s > g->u_max) {          /* NaN passes both tests, as np.clip */
            s = g->u_max;
        } else if (s < -g->u_max) {
            s = -g->u_max;
        }
        g->u[i] = s;
        out[i] = s;
    }
    for (i = 0; i < n; ++i) {
        double s = 0.0, t = 0.0;
        for (j = 0; j < n; ++j) {
            s += g->A[(long)i * n + j] * g->xh[j];
        }
        for (j = 0; j < m; ++j) {
            t += g->B[(long)i * m + j] * g->u[j];
        }
        g->xp[i] = s + t;
    }
}

void fq_lqg_bind(fq_law *law, fq_lqg *g)
{
    law->ctx = g;
    law->reset = lqg_reset;
    law->step = lqg_step;
}
