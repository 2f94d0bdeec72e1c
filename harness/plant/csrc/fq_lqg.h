/*
 * fq_lqg.h -- a linear LQG law behind an fq_law, for the design's candidate laws in the loop
 * (harness.plant.lqg_law): the arithmetic of design.control_law.ActiveLaw in C, each sum taken
 * in index order.
 *
 *   r  = (y - y0) - C xp - D u          (p)
 *   xh = xp + M r                       (n)
 *   u  = clip(-K xh, -u_max, u_max)     (m)
 *   xp = A xh + B u                     (n)
 *
 * A reading that is not finite zeroes the state and the command (ActiveLaw's fault).
 * Matrices row-major: K (m, n), M (n, p), A (n, n), B (n, m), C (p, n), D (p, m).
 */
#ifndef FQ_LQG_H
#define FQ_LQG_H

#include "fq_loop.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    int n, p, m;
    const double *K, *M, *A, *B, *C, *D, *y0;
    double u_max;
    double *xp, *xh, *u, *r;   /* work the caller owns: n, n, m, p */
    int fault;
} fq_lqg;

void fq_lqg_bind(fq_law *law, fq_lqg *g);

#ifdef __cplusplus
}
#endif

#endif /* FQ_LQG_H */
