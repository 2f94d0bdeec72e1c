/*
 * fq_loop.h -- the whole SIL scenario loop in C: the plant (fq_plant) at its own step, one
 * firmware law at its period (zero-order hold), the sensor path (pre-drawn seeded noise,
 * ADC quantisation with clipping, a one-sample delay) and an extra command limit.
 *
 * Scenario (as flutterquell.harness.loop): the panel runs uncontrolled until period k_on so
 * the limit cycle is established, then the law is switched on until period n_periods.
 *   active:  one voltage-mode plant; u = law(y) in V/V_max, the plant sees u V_max;
 *   shunt:   a short-circuit plant until k_on, then a current-mode plant started from its
 *            state (charges at zero voltage); i = law(V) in A;
 *   ideal:   as shunt, the second plant in shunt mode (ideal R-L circuits), no law.
 * Histories are written per period into caller arrays: t, w/h at the response point and the
 * command (u for active, the patch currents I for shunt and ideal).
 */
#ifndef FQ_LOOP_H
#define FQ_LOOP_H

#include "fq_plant.h"

#ifdef __cplusplus
extern "C" {
#endif

#define FQ_LOOP_ACTIVE 0
#define FQ_LOOP_SHUNT 1
#define FQ_LOOP_IDEAL 2

/* sensor reading kinds (law inputs of the active loop) */
#define FQ_SENSE_W 0
#define FQ_SENSE_WD 1
#define FQ_SENSE_WDD 2
#define FQ_SENSE_PATCH 3  /* the charge a short-circuited patch collects (C) */

/* A control law behind a C function pair: physical units in and out. */
typedef struct {
    void *ctx;
    void (*reset)(void *ctx);
    void (*step)(void *ctx, const double *in, double *out);
} fq_law;

typedef struct {
    int kind;                 /* FQ_LOOP_ACTIVE / _SHUNT / _IDEAL */
    int substeps;             /* plant steps per law period */
    long k_on, n_periods;     /* law on from period k_on; periods in all */
    double h;                 /* panel thickness (m): w/h */
    double u_limit;           /* extra |command| limit of the law's output (<= 0: none) */
    int n_in;                 /* law inputs: active: sensors; shunt: patches */
    const int *sense_kind;    /* (n_in) active: FQ_SENSE_* */
    const int *sense_index;   /* (n_in) sensor point (1 + k) or patch index */
    const double *noise;      /* (n_periods - k_on, n_in) noise to add per sample, or NULL */
    int adc_bits;             /* 0: no quantisation */
    const double *full_scale; /* (n_in) ADC full scale (sensor units) */
    int delay;                /* 0 or 1 sample */
    const double *V_max;      /* (n_patches) V */
    int dropout_sensor;       /* active: input that reads 0 (a disconnected sensor) ... */
    long dropout_k0, dropout_k1; /* ... for samples [k0, k1) after k_on (k1 <= k0: none) */
} fq_loop_config;

typedef struct {
    int status;               /* FQ_PLANT_OK or the plant's failure */
    long periods_done;        /* histories valid up to here */
    long fail_step;           /* plant step of the failure (0 if none) */
    double fail_t;            /* s */
    double max_command_ratio; /* active: max |u|; shunt/ideal: max |V| / V_max after t_on */
    double law_seconds;       /* time spent in the law (0 if no clock) */
} fq_loop_result;

/*
 * Run one scenario.  pre: the plant before t_on (voltage mode for active, short for the
 * shunts); post: the plant after t_on (current or shunt mode; NULL for active).  Both are
 * reset here.  law: NULL for FQ_LOOP_IDEAL.  work: n_in + 6 n_patches + 2 n doubles
 * (n: modes).
 * Histories: t (n_periods), w_over_h (n_periods), command (n_periods, n_patches).
 */
void fq_loop_run(fq_plant *pre, fq_plant *post, const fq_law *law, const fq_loop_config *cfg,
                 const double *x0, double *work, double *t, double *w_over_h, double *command,
                 fq_loop_result *res);

#ifdef __cplusplus
}
#endif

#endif /* FQ_LOOP_H */
