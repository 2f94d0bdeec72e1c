/*
 * fq_loop.c -- the SIL scenario loop in C (see fq_loop.h); mirrors flutterquell.harness.loop.
 */
#define _POSIX_C_SOURCE 199309L
#include "fq_loop.h"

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

/* noise, then ADC quantisation with clipping (as harness.loop.SensorPath.sample) */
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

/* the law's step with the extra limit, timed; the new command into out */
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

/* the applied command after a new one: at once, or one sample later */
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

static int fail(fq_loop_result *res, const fq_plant *p, int st, long periods)
{
    res->status = st;
    res->periods_done = periods;
    res->fail_step = p->k + 1;
    res->fail_t = (double)(p->k + 1) * p->dt;
    return st;
}

static void record(const fq_plant *p, const fq_loop_config *c, long k, const double *cmd,
                   double *t, double *w, double *command)
{
    t[k] = p->out.t;
    w[k] = p->out.w[0] / c->h;
    memcpy(command + k * p->np, cmd, (size_t)p->np * sizeof(double));
}

static void run_active(fq_plant *p, const fq_law *law, const fq_loop_config *c, const double *x0,
                       double *work, double *t, double *w, double *command, fq_loop_result *res)
{
    int np = p->np, j, s, st;
    long k;
    double *y = work, *fresh = y + c->n_in, *u = fresh + np, *pending = u + np, *uV = pending + np;
    fq_plant_reset(p, x0, NULL, NULL);
    law->reset(law->ctx);
    memset(u, 0, (size_t)np * sizeof(double));
    memset(pending, 0, (size_t)np * sizeof(double));
    for (k = 0; k < c->n_periods; ++k) {
        if (k >= c->k_on) {
            for (j = 0; j < c->n_in; ++j) {
                int i = c->sense_index[j];
                switch (c->sense_kind[j]) {
                case FQ_SENSE_W: y[j] = p->out.w[i]; break;
                case FQ_SENSE_WD: y[j] = p->out.wd[i]; break;
                case FQ_SENSE_WDD: y[j] = p->out.wdd[i]; break;
                default: y[j] = p->Qm[i]; break;
                }
            }
            sample(c, k - c->k_on, y);
            if (k - c->k_on >= c->dropout_k0 && k - c->k_on < c->dropout_k1 && c->dropout_sensor >= 0
                && c->dropout_sensor < c->n_in) {
                y[c->dropout_sensor] = 0.0;   /* after noise and ADC: the wire reads exactly 0 */
            }
            law_step(law, c, y, fresh, np, res);
            apply(c, u, pending, fresh, np);
        }
        for (j = 0; j < np; ++j) {
            uV[j] = u[j] * c->V_max[j];
        }
        for (s = 0; s < c->substeps; ++s) {
            st = fq_plant_step(p, uV);
            if (st != FQ_PLANT_OK) {
                fail(res, p, st, k);
                return;
            }
        }
        record(p, c, k, u, t, w, command);
        for (j = 0; j < np; ++j) {
            double a = fabs(u[j]);
            if (a > res->max_command_ratio) {
                res->max_command_ratio = a;
            }
        }
    }
    res->periods_done = c->n_periods;
}

/* the post-t_on plant from the pre-t_on one: same q, q'; charges at zero voltage */
static void hand_over(const fq_plant *pre, fq_plant *post, int ideal, double *xs, double *vs)
{
    int n = pre->n, np = pre->np;
    memcpy(xs, pre->x, (size_t)n * sizeof(double));
    memcpy(vs, pre->v, (size_t)n * sizeof(double));
    if (ideal) {
        memcpy(xs + n, pre->Qm, (size_t)np * sizeof(double));   /* pre: short, outputs current */
        memset(vs + n, 0, (size_t)np * sizeof(double));        /* inductor current from zero */
    }
    fq_plant_reset(post, xs, vs, NULL);
    post->k = pre->k;
    post->t = pre->t;
    post->out.t = pre->t;
}

static void run_shunt(fq_plant *p0, fq_plant *p, const fq_law *law, const fq_loop_config *c,
                      const double *x0, double *work, double *t, double *w, double *command,
                      fq_loop_result *res)
{
    int np = p->np, n = p->n, ideal = c->kind == FQ_LOOP_IDEAL, j, s, st;
    long k;
    double *v = work, *fresh = v + np, *I = fresh + np, *pending = I + np;
    double *xs = pending + np, *vs = xs + n + np;            /* 2 (n + np) more */
    fq_plant_reset(p0, x0, NULL, NULL);
    memset(I, 0, (size_t)np * sizeof(double));
    memset(pending, 0, (size_t)np * sizeof(double));
    for (k = 0; k < c->k_on; ++k) {
        for (s = 0; s < c->substeps; ++s) {
            st = fq_plant_step(p0, NULL);
            if (st != FQ_PLANT_OK) {
                fail(res, p0, st, k);
                return;
            }
        }
        record(p0, c, k, I, t, w, command);
    }
    hand_over(p0, p, ideal, xs, vs);
    if (!ideal) {
        law->reset(law->ctx);
    }
    for (k = c->k_on; k < c->n_periods; ++k) {
        if (!ideal) {
            memcpy(v, p->out.V, (size_t)np * sizeof(double));
            sample(c, k - c->k_on, v);
            law_step(law, c, v, fresh, np, res);
            apply(c, I, pending, fresh, np);
        }
        for (s = 0; s < c->substeps; ++s) {
            st = fq_plant_step(p, ideal ? NULL : I);
            if (st != FQ_PLANT_OK) {
                fail(res, p, st, k);
                return;
            }
        }
        for (j = 0; j < np; ++j) {
            double r = fabs(p->out.V[j]) / c->V_max[j];
            if (r > res->max_command_ratio) {
                res->max_command_ratio = r;
            }
        }
        record(p, c, k, p->out.I, t, w, command);
    }
    res->periods_done = c->n_periods;
}

void fq_loop_run(fq_plant *pre, fq_plant *post, const fq_law *law, const fq_loop_config *cfg,
                 const double *x0, double *work, double *t, double *w_over_h, double *command,
                 fq_loop_result *res)
{
    memset(res, 0, sizeof(*res));
    if (cfg->kind == FQ_LOOP_ACTIVE) {
        run_active(pre, law, cfg, x0, work, t, w_over_h, command, res);
    } else {
        run_shunt(pre, post, law, cfg, x0, work, t, w_over_h, command, res);
    }
}
