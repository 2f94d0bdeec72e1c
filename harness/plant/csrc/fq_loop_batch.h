/*
 * fq_loop_batch.h -- B SIL scenario loops in one call (flutterquell): the laws of fq_loop.h per
 * lane, the plants batched (fq_batch.h).  Each lane has its own fq_law and fq_loop_config
 * (noise, ADC, delay, dropout, switch-on, length); the lanes share the kind and substeps.
 */
#ifndef FQ_LOOP_BATCH_H
#define FQ_LOOP_BATCH_H

#include "fq_batch.h"
#include "fq_loop.h"

#ifdef __cplusplus
extern "C" {
#endif

typedef struct {
    double *t;           /* (B, stride) s */
    double *w_over_h;    /* (B, stride) */
    double *command;     /* (B, stride, n_patches) */
    long stride;         /* >= every lane's n_periods */
    int n_in_max;        /* >= every lane's n_in */
    double *work;        /* B (n_in_max + 4 n_patches + 2 m_post) + 2 n + 3 n_patches + 1 doubles */
    unsigned char *mask; /* 4 B bytes */
    /* The shunt kinds' hand-over at k_on, per lane (B, 2 n + n_patches + 1): x, v (n), the
     * measured charge Qm (n_patches) and the step count k of the pre plant.  handover_out
     * (NULL: none): written at the hand-over.  handover_in (NULL: none): the pre phase is not
     * run (pre may be NULL, no history before k_on is written) and every lane starts its post
     * plant from these rows at its k_on -- the rows of an earlier run's handover_out give the
     * same post phase, bit for bit, as one run. */
    double *handover_out;
    const double *handover_in;
} fq_loop_batch_io;

/*
 * Run B scenarios: pre = the plants before t_on (voltage mode for active, short for the
 * shunts), post = those after (current or shunt mode; NULL for active); both B lanes, reset
 * here.  laws: B laws (ignored for FQ_LOOP_IDEAL); x0: (B, n) initial modal coordinates.
 * The shunt kinds: post may be NULL (the pre phase only, to k_on: see handover_out), pre may be
 * NULL with io->handover_in.
 */
void fq_loop_batch_run(fq_batch *pre, fq_batch *post, const fq_law *laws, const fq_loop_config *cfgs,
                       const double *x0, const fq_loop_batch_io *io, fq_loop_result *res);

#ifdef __cplusplus
}
#endif

#endif /* FQ_LOOP_BATCH_H */
