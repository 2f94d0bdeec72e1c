/*
 * fq_loop_batch.c -- B SIL scenarios stepped together: B firmware states, B plants (fq_batch).
 *
 * Per period, each lane's law (its own fq_law, config, noise, ADC, delay, dropout) runs as in
 * fq_loop.c, then the plants of all lanes take their substeps in one batched call.  The lanes
 * share the scenario kind and the plant step; each keeps its own switch-on period and length
 * (a lane past its end, or failed, is masked out).  Histories: (B, stride) for t and w/h,
 * (B, stride, n_patches) for the command.
 */
#define _POSIX_C_SOURCE 199309L
#include "fq_loop_batch.h"

#include <math.h>
#include <string.h>
#include <time.h>

static double now_s(void)
{
    struct timespec ts;
    if (clock_gettime(CLOCK_MONOTONIC, &ts) != 0) {
        return 0.0;
    }
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* noise, then ADC quantisation with clipping (as fq_loop.c) */
static void sample(const fq_loop_config *c, long i, double *y)
{
    int j;
    for (j = 0; j < c->n_in; ++j) {
        double v = y[j];
        if (c->noise != NULL) {
            v = v + c->noise[i * c->n_in + j];
        }
        if (c->adc_bits > 0) {
            double fs = c->full_scale[j];
            double lsb = 2.0 * fs / ldexp(1.0, c->adc_bits);
            v = nearbyint(v / lsb) * lsb;
            if (v > fs - lsb) {
                v = fs - lsb;
            }
            if (v < -fs) {
                v = -fs;
            }
        }
        y[j] = v;
    }
}

static void law_step(const fq_law *law, const fq_loop_config *c, const double *in, double *out,
                     int nout, fq_loop_result *res)
{
    int j;
    double t0 = now_s();
    law->step(law->ctx, in, out);
    res->law_seconds += now_s() - t0;
    if (c->u_limit > 0.0) {
        for (j = 0; j < nout; ++j) {
            if (out[j] > c->u_limit) {
                out[j] = c->u_limit;
            } else if (out[j] < -c->u_limit) {
                out[j] = -c->u_limit;
            }
        }
    }
}

static void apply(const fq_loop_config *c, double *u, double *pending, const double *fresh, int np)
{
    int j;
    for (j = 0; j < np; ++j) {
        if (c->delay) {
            u[j] = pending[j];
            pending[j] = fresh[j];
        } else {
            u[j] = fresh[j];
        }
    }
}

/* lane l's element e of a batch output array with count elements per lane */
static double at(const fq_batch *b, const double *arr, long count, long e, int l)
{
    (void)b;
    return arr[((long)(l / FQ_BATCH_W) * count + e) * FQ_BATCH_W + l % FQ_BATCH_W];
}

static void fail(fq_loop_result *res, const fq_batch *b, int l, long periods)
{
    res->status = b->status[l];
    res->periods_done = periods;
    res->fail_step = b->k[l] + 1;
    res->fail_t = (double)(b->k[l] + 1) * b->dt;
}

static void record(const fq_batch *b, int l, const fq_loop_config *c, long k, const double *cmd,
                   const fq_loop_batch_io *io)
{
    io->t[l * io->stride + k] = (double)b->k[l] * b->dt;
    io->w_over_h[l * io->stride + k] = at(b, b->w, b->ns, 0, l) / c->h;
    memcpy(io->command + ((long)l * io->stride + k) * b->np, cmd, (size_t)b->np * sizeof(double));
}

/* step the masked lanes `substeps` times; a failing lane is recorded and unmasked */
static void substeps(fq_batch *b, const double *u, unsigned char *mask, int n, long k,
                     fq_loop_result *res, unsigned char *alive)
{
    int s, l;
    for (s = 0; s < n; ++s) {
        if (fq_batch_step(b, u, mask) > 0) {
            for (l = 0; l < b->B; ++l) {
                if (mask[l] && b->status[l] != FQ_PLANT_OK) {
                    fail(res + l, b, l, k);
                    mask[l] = 0;
                    alive[l] = 0;
                }
            }
        }
    }
}

static void run_active(fq_batch *p, const fq_law *laws, const fq_loop_config *cf, const double *x0,
                       const fq_loop_batch_io *io, fq_loop_result *res)
{
    int B = p->B, np = p->np, l, j;
    long k, kmax = 0;
    double *y = io->work, *fresh = y + (long)B * io->n_in_max, *u = fresh + (long)B * np;
    double *pending = u + (long)B * np, *uV = pending + (long)B * np;
    unsigned char *alive = io->mask, *mask = io->mask + B;
    fq_batch_reset(p, NULL, x0, NULL, NULL);
    for (l = 0; l < B; ++l) {
        laws[l].reset(laws[l].ctx);
        alive[l] = 1;
        if (cf[l].n_periods > kmax) {
            kmax = cf[l].n_periods;
        }
    }
    memset(u, 0, (size_t)B * (size_t)np * sizeof(double));
    memset(pending, 0, (size_t)B * (size_t)np * sizeof(double));
    for (k = 0; k < kmax; ++k) {
        int any = 0;
        for (l = 0; l < B; ++l) {
            const fq_loop_config *c = cf + l;
            double *yl = y + (long)l * io->n_in_max, *ul = u + (long)l * np;
            mask[l] = alive[l] && k < c->n_periods;
            if (!mask[l]) {
                continue;
            }
            any = 1;
            if (k >= c->k_on) {
                for (j = 0; j < c->n_in; ++j) {
                    int i = c->sense_index[j];
                    switch (c->sense_kind[j]) {
                    case FQ_SENSE_W: yl[j] = at(p, p->w, p->ns, i, l); break;
                    case FQ_SENSE_WD: yl[j] = at(p, p->wd, p->ns, i, l); break;
                    case FQ_SENSE_WDD: yl[j] = at(p, p->wdd, p->ns, i, l); break;
                    default: yl[j] = at(p, p->Qm, np, i, l); break;
                    }
                }
                sample(c, k - c->k_on, yl);
                if (k - c->k_on >= c->dropout_k0 && k - c->k_on < c->dropout_k1 && c->dropout_sensor >= 0
                    && c->dropout_sensor < c->n_in) {
                    yl[c->dropout_sensor] = 0.0;
                }
                law_step(laws + l, c, yl, fresh + (long)l * np, np, res + l);
                apply(c, ul, pending + (long)l * np, fresh + (long)l * np, np);
            }
            for (j = 0; j < np; ++j) {
                uV[(long)l * np + j] = ul[j] * c->V_max[j];
            }
        }
        if (!any) {
            break;
        }
        substeps(p, uV, mask, cf[0].substeps, k, res, alive);
        for (l = 0; l < B; ++l) {
            if (!mask[l]) {
                continue;
            }
            record(p, l, cf + l, k, u + (long)l * np, io);
            for (j = 0; j < np; ++j) {
                double a = fabs(u[(long)l * np + j]);
                if (a > res[l].max_command_ratio) {
                    res[l].max_command_ratio = a;
                }
            }
            if (k + 1 == cf[l].n_periods) {
                res[l].periods_done = cf[l].n_periods;
            }
        }
    }
}

static void run_shunt(fq_batch *p0, fq_batch *p, const fq_law *laws, const fq_loop_config *cf,
                      const double *x0, const fq_loop_batch_io *io, fq_loop_result *res)
{
    const fq_batch *any = p0 != NULL ? p0 : p;
    int B = any->B, np = any->np, n = any->n, mp = p != NULL ? p->m : n, ideal = cf[0].kind == FQ_LOOP_IDEAL, l, j;
    const double *hin = io->handover_in;
    long k, kmax = 0, hw = 2L * n + np + 1;
    double *v = io->work, *fresh = v + (long)B * np, *I = fresh + (long)B * np;
    double *pending = I + (long)B * np, *xs = pending + (long)B * np, *vs = xs + (long)B * mp;
    double *zero = vs + (long)B * mp, *st = zero + np, *cmd = st + hw;   /* st: hw, cmd: np */
    unsigned char *alive = io->mask, *mpre = io->mask + B, *mpost = io->mask + 2 * B,
                  *mhand = io->mask + 3 * B;
    if (hin == NULL) {
        fq_batch_reset(p0, NULL, x0, NULL, NULL);
    }
    for (l = 0; l < B; ++l) {
        alive[l] = 1;
        if (cf[l].n_periods > kmax) {
            kmax = cf[l].n_periods;
        }
    }
    memset(I, 0, (size_t)B * (size_t)np * sizeof(double));
    memset(pending, 0, (size_t)B * (size_t)np * sizeof(double));
    memset(zero, 0, (size_t)np * sizeof(double));
    for (k = 0; k < kmax + (p == NULL); ++k) {     /* the pre phase alone: to its hand-over */
        int any_pre = 0, any_post = 0, any_hand = 0, waiting = 0;
        for (l = 0; l < B; ++l) {       /* hand over: the post plant from the pre plant's q, q' */
            double *row = st + 2 * n;   /* Qm (np), then k */
            mhand[l] = alive[l] && k == cf[l].k_on;
            if (!mhand[l]) {
                continue;
            }
            any_hand = 1;
            if (hin != NULL) {
                memcpy(st, hin + l * hw, (size_t)hw * sizeof(double));
            } else {
                fq_batch_get_state(p0, l, st, st + n, NULL, NULL, NULL);
                for (j = 0; j < np; ++j) {
                    row[j] = at(p0, p0->Qm, np, j, l);
                }
                row[np] = (double)p0->k[l];
            }
            if (io->handover_out != NULL) {
                memcpy(io->handover_out + l * hw, st, (size_t)hw * sizeof(double));
            }
            if (p == NULL) {
                continue;
            }
            memset(xs + (long)l * mp, 0, (size_t)mp * sizeof(double));
            memset(vs + (long)l * mp, 0, (size_t)mp * sizeof(double));
            memcpy(xs + (long)l * mp, st, (size_t)n * sizeof(double));
            memcpy(vs + (long)l * mp, st + n, (size_t)n * sizeof(double));
            if (ideal) {
                for (j = 0; j < np; ++j) {
                    xs[(long)l * mp + n + j] = row[j];
                }
            }
        }
        if (any_hand && p != NULL) {
            fq_batch_reset(p, mhand, xs, vs, NULL);
            for (l = 0; l < B; ++l) {
                if (mhand[l]) {
                    fq_batch_set_k(p, l, (long)(hin != NULL ? hin[l * hw + hw - 1] : (double)p0->k[l]));
                    if (!ideal) {
                        laws[l].reset(laws[l].ctx);
                    }
                }
            }
        }
        for (l = 0; l < B; ++l) {
            const fq_loop_config *c = cf + l;
            int live = alive[l] && k < c->n_periods;
            mpre[l] = live && k < c->k_on && hin == NULL;
            mpost[l] = live && k >= c->k_on && p != NULL;
            waiting |= live && k < c->k_on && hin != NULL;
            any_pre |= mpre[l];
            any_post |= mpost[l];
            if (mpost[l] && !ideal) {
                double *vl = v + (long)l * np;
                for (j = 0; j < np; ++j) {
                    vl[j] = at(p, p->V, np, j, l);
                }
                sample(c, k - c->k_on, vl);
                law_step(laws + l, c, vl, fresh + (long)l * np, np, res + l);
                apply(c, I + (long)l * np, pending + (long)l * np, fresh + (long)l * np, np);
            }
        }
        if (!any_pre && !any_post && !waiting) {
            break;
        }
        if (any_pre) {
            substeps(p0, NULL, mpre, cf[0].substeps, k, res, alive);
        }
        if (any_post) {
            substeps(p, ideal ? NULL : I, mpost, cf[0].substeps, k, res, alive);
        }
        for (l = 0; l < B; ++l) {
            if (mpre[l]) {
                record(p0, l, cf + l, k, zero, io);
            } else if (mpost[l]) {
                for (j = 0; j < np; ++j) {
                    double r = fabs(at(p, p->V, np, j, l)) / cf[l].V_max[j];
                    if (r > res[l].max_command_ratio) {
                        res[l].max_command_ratio = r;
                    }
                }
                for (j = 0; j < np; ++j) {
                    cmd[j] = at(p, p->I, np, j, l);
                }
                record(p, l, cf + l, k, cmd, io);
            } else {
                continue;
            }
            if (k + 1 == cf[l].n_periods) {
                res[l].periods_done = cf[l].n_periods;
            }
        }
    }
}

void fq_loop_batch_run(fq_batch *pre, fq_batch *post, const fq_law *laws, const fq_loop_config *cfgs,
                       const double *x0, const fq_loop_batch_io *io, fq_loop_result *res)
{
    int l;
    int B = (pre != NULL ? pre : post)->B;
    for (l = 0; l < B; ++l) {
        memset(res + l, 0, sizeof(res[l]));
    }
    if (cfgs[0].kind == FQ_LOOP_ACTIVE) {
        run_active(pre, laws, cfgs, x0, io, res);
    } else {
        run_shunt(pre, post, laws, cfgs, x0, io, res);
    }
}
