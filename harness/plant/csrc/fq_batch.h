/*
 * fq_batch.h -- B reduced nonlinear plants stepped together (flutterquell), C99.
 *
 * The plants of fq_plant.h (the same equations, Newmark-beta and (modified) Newton rule, per
 * plant), each with its own model (perturbed plants: every coefficient may differ), sharing
 * the electrical mode, the sizes, dt and the Newton settings.  Storage is structure of arrays
 * in tiles of FQ_BATCH_W lanes: every array of a plant becomes [tile][element][lane], and every
 * loop of the kernel runs over the FQ_BATCH_W lanes innermost, so the polynomial force, its
 * tangent, the LU factorisation (partial pivoting per lane) and the solves vectorise across
 * plants.  A lane's arithmetic never mixes with another lane's and keeps one fixed order of
 * operations (no reassociation, no contraction into FMA): a lane's numbers do not depend on the
 * batch size, on its position in the batch or on the instruction set of the kernel chosen at
 * run time (fq_batch_init's level: the same source compiled for x86-64, x86-64-v3 and
 * x86-64-v4, chosen with __builtin_cpu_supports).  They equal fq_plant's to round-off (fq_plant
 * reassociates its dot products).
 *
 * Lanes are addressed 0 .. B-1; per-lane arrays handed in or out are lane-major ((B, k) row
 * major).  A mask (B bytes, NULL = all) selects the lanes a call acts on; the others keep their
 * state bit for bit.  Units as fq_plant.h.
 */
#ifndef FQ_BATCH_H
#define FQ_BATCH_H

#include "fq_plant.h"

#ifdef __cplusplus
extern "C" {
#endif

#define FQ_BATCH_W 8          /* lanes per tile (one AVX-512 vector, two AVX2 vectors) */

/* kernel instruction-set levels (fq_batch_init's level cap, fq_batch.level) */
#define FQ_BATCH_PORTABLE 0   /* x86-64 baseline (SSE2), or the host's default elsewhere */
#define FQ_BATCH_V3 1         /* x86-64-v3: AVX2 */
#define FQ_BATCH_V4 2         /* x86-64-v4: AVX-512 */

typedef struct {
    int mode, n, np, ns, N, m, npair, nqt, nqp;
    int B, tiles, level;
    double dt, beta, gamma, rtol, theta_refresh, x_limit;
    int max_iter, reuse_steps;
    /* per lane (tiles * FQ_BATCH_W entries) */
    long *k, *iterations, *tangents;
    int *status, *age, *hold;
    double *last_err;
    /* the models, tile-major [tile][element][lane] */
    double *c0, *c1, *c2t, *c3s, *c2f, *c3f, *Kgi, *bi, *Mdiag, *C, *isc, *rows, *Wq, *Cs, *Csinv, *Mc;
    double *c3scale;     /* shared cubic: c3s, c3f hold one copy, lane l's is c3scale[l] times it */
    /* held inputs, their effect, state, factors */
    double *u_held, *c0e, *c1e, *x, *v, *a, *Qh, *Ih, *LU;
    int *piv;
    /* outputs of the last step, tile-major */
    double *w, *wd, *wdd, *V, *Q, *I, *Qm;
    /* one tile's workspace */
    double *y, *zp, *zq2, *zt, *A2, *A3, *f, *K, *xp, *vp, *rc, *d, *dx, *xn, *zq, *tmp, *Qold;
    int *pidx, *kpiv;
    void *block;
} fq_batch;

/*
 * Copy B models (all of one mode, sizes, dt, beta, gamma, rtol, theta_refresh, max_iter and
 * x_limit; reuse_steps of models[0]), allocate everything once, reset every lane.  level_cap:
 * the highest kernel level allowed (FQ_BATCH_PORTABLE ... FQ_BATCH_V4); the level used is the
 * highest the CPU supports within the cap (b->level).  FQ_PLANT_OK or an error code.
 */
int fq_batch_init(fq_batch *b, const fq_plant_model *models, int B, int level_cap);
/*
 * As fq_batch_init, the lanes sharing one cubic operator: lane l's cubic terms (c3s, c3f) are
 * cubic_scale[l] times those of `cubic` (a model of the same sizes; the lanes' own c3s, c3f are
 * not read).  The cubic then streams once per tile instead of once per lane.
 */
int fq_batch_init_shared(fq_batch *b, const fq_plant_model *models, int B, int level_cap,
                         const fq_plant_model *cubic, const double *cubic_scale);
void fq_batch_free(fq_batch *b);
/* The highest kernel level this CPU runs (FQ_BATCH_PORTABLE ... FQ_BATCH_V4). */
int fq_batch_cpu_level(void);
/* As fq_plant_reset for the masked lanes; x0, v0 (B, m), Q0 (B, n_patches), each may be NULL. */
void fq_batch_reset(fq_batch *b, const unsigned char *mask, const double *x0, const double *v0,
                    const double *Q0);
/*
 * One step of the masked lanes with u (B, n_patches) held (as fq_plant_step; NULL = zero).
 * b->status[lane]: FQ_PLANT_OK or the failure (the lane's state is then its previous one).
 * Returns the number of masked lanes that failed.
 */
int fq_batch_step(fq_batch *b, const double *u, const unsigned char *mask);
/* nsteps steps with u held; stops after the first step in which a lane failed (its count). */
int fq_batch_run(fq_batch *b, long nsteps, const double *u, const unsigned char *mask);
/* Steps done by a lane (t = k dt) */
void fq_batch_set_k(fq_batch *b, int lane, long k);
/* Copies of a lane's state (x, v, a: m; Q, I: n_patches; any may be NULL). */
void fq_batch_get_state(const fq_batch *b, int lane, double *x, double *v, double *a, double *Q,
                        double *I);
/* Copies of a lane's outputs (w, wd, wdd: n_sensors; V, Q, I, Qm: n_patches; any may be NULL). */
void fq_batch_get_outputs(const fq_batch *b, int lane, double *w, double *wd, double *wdd, double *V,
                          double *Q, double *I, double *Qm);
/* One output element of a lane (array: b->w, b->wd, ... ; e: its index) */
double fq_batch_at(const fq_batch *b, const double *array, int e, int lane);

/* The kernels of one level (fq_batch_kernel.c compiled once per level; used by fq_batch.c). */
void fq_batch_reset_portable(fq_batch *b, const unsigned char *mask, const double *x0, const double *v0,
                             const double *Q0);
int fq_batch_step_portable(fq_batch *b, const double *u, const unsigned char *mask);
void fq_batch_reset_v3(fq_batch *b, const unsigned char *mask, const double *x0, const double *v0,
                       const double *Q0);
int fq_batch_step_v3(fq_batch *b, const double *u, const unsigned char *mask);
void fq_batch_reset_v4(fq_batch *b, const unsigned char *mask, const double *x0, const double *v0,
                       const double *Q0);
int fq_batch_step_v4(fq_batch *b, const double *u, const unsigned char *mask);

#ifdef __cplusplus
}
#endif

#endif /* FQ_BATCH_H */
