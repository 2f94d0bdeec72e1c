/*
 * shunt.c - synthetic-inductor shunts: the admittance I = -V / (R + s L) per patch,
 * 32-bit fixed point with 64-bit accumulators (integer arithmetic only).
 *
 * case:              paper-single
 * design.json:       sha256 4b7f845ecee05e8223b0ee191007ae6b4f6969306b6aa7394a1128ceb5773515
 * design generator:  flutterquell 0.1.0 (design.json generator.version)
 * code generator:    flutterquell codegen 0.1.0
 * numeric type:      fixed (32-bit Q-format data, 64-bit accumulators; fq_paper_single_q)
 * Generated file: do not edit; regenerate with `flutterquell codegen DIR --type fixed --prefix fq_paper_single` (formats from signal_ranges.json).
 *
 * Multiply-adds per step: 7 (7 per shunt). See shunt.h for the law and the API.
 */
#include "shunt.h"
#include "fq_util.h"

/*
 * shunt_q: per shunt the row-scaled integers {b0, e1, b1, -a1, e2, b2, -a2} of the three
 * TDF-II sums  i = sat(b0 v + z1),  z1' = b1 v - a1 i + z2,  z2' = b2 v - a2 i,
 * where e1, e2 = 2^k are the unit coefficients of z1, z2 in their sums' scaling. The biquad
 * (b0, b1, b2, a1, a2) is the pre-warped Tustin admittance times the half-sample lead of
 * codegen/reference.py (shunt_coefficients), from design.json shunts[j] (R_ohm, L_henry,
 * electrical_frequency_hz) at the shunt sample period; each sum's scaling in shunt_shift.
 */
static const int32_t fq_paper_single_shunt_q[FQ_PAPER_SINGLE_SHUNT_N][7] = {
    /* patch p1: R = 292.578559 ohm, L = 6.01670698 H, f_e = 141.8159 Hz, limit 0.0465619 A */
    { -54765408, 1073741824, -73020545, 535566942, 33554432, 584164357, 0 }
};

/* shunt_shift: right shift (rounding) of each of the three sums to its output format. */
static const uint8_t fq_paper_single_shunt_shift[FQ_PAPER_SINGLE_SHUNT_N][3] = {
    { 28u, 31u, 29u }
};

/* i_max: current limit of each shunt in its current format (design.json shunts[j].current_limit_A, rounded toward zero). */
static const int32_t fq_paper_single_shunt_i_max[FQ_PAPER_SINGLE_SHUNT_N] = {
    1599854359
};

void fq_paper_single_shunt_init(fq_paper_single_shunt_state *s)
{
    fq_paper_single_shunt_reset(s);
}

void fq_paper_single_shunt_reset(fq_paper_single_shunt_state *s)
{
    uint32_t j;
    for (j = 0u; j < FQ_PAPER_SINGLE_SHUNT_N; j++) {
        s->z1[j] = 0;
        s->z2[j] = 0;
    }
    s->fault = 0u;
}

void fq_paper_single_shunt_step(fq_paper_single_shunt_state *s, const fq_paper_single_shunt_inputs *in,
                             fq_paper_single_shunt_outputs *out)
{
    uint8_t bad = 0u;
    uint32_t j;

    for (j = 0u; j < FQ_PAPER_SINGLE_SHUNT_N; j++) {
        if (in->v[j] == FQ_PAPER_SINGLE_Q_INVALID) {
            bad = 1u;
        }
    }
    out->input_fault = bad;
    if (bad != 0u) {
        /* invalid voltage: zero current, latch the fault, restart every recursion */
        s->fault = 1u;
        for (j = 0u; j < FQ_PAPER_SINGLE_SHUNT_N; j++) {
            s->z1[j] = 0;
            s->z2[j] = 0;
            out->i[j] = 0;
        }
    } else {
        for (j = 0u; j < FQ_PAPER_SINGLE_SHUNT_N; j++) {
            const int32_t *c = fq_paper_single_shunt_q[j];
            const uint8_t *sh = fq_paper_single_shunt_shift[j];
            const int64_t x = (int64_t)in->v[j];
            /* TDF-II; the limited output drives the recursion (anti-windup) */
            const fq_paper_single_q y = fq_sat_q(fq_rshift_q(((int64_t)c[0] * x) + ((int64_t)c[1] * (int64_t)s->z1[j]),
                                                   sh[0]), fq_paper_single_shunt_i_max[j]);
            s->z1[j] = fq_sat_q(fq_rshift_q((((int64_t)c[2] * x) + ((int64_t)c[3] * (int64_t)y))
                                            + ((int64_t)c[4] * (int64_t)s->z2[j]), sh[1]), INT32_MAX);
            s->z2[j] = fq_sat_q(fq_rshift_q(((int64_t)c[5] * x) + ((int64_t)c[6] * (int64_t)y), sh[2]), INT32_MAX);
            out->i[j] = y;
        }
    }
    out->fault = s->fault;
}
