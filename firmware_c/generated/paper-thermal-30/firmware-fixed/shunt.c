/*
 * shunt.c - synthetic-inductor shunts: the admittance I = -V / (R + s L) per patch,
 * 32-bit fixed point with 64-bit accumulators (integer arithmetic only).
 *
 * case:              paper-thermal-30
 * design.json:       sha256 a085cbeea325910afd1c32693d63586e8048a54649bbe778a13e6741d3413d10
 * design generator:  flutterquell 0.1.0 (design.json generator.version)
 * code generator:    flutterquell codegen 0.1.0
 * numeric type:      fixed (32-bit Q-format data, 64-bit accumulators; fq_paper_thermal_30_q)
 * Generated file: do not edit; regenerate with `flutterquell codegen DIR --type fixed --prefix fq_paper_thermal_30` (formats from signal_ranges.json).
 *
 * Multiply-adds per step: 14 (7 per shunt). See shunt.h for the law and the API.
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
static const int32_t fq_paper_thermal_30_shunt_q[FQ_PAPER_THERMAL_30_SHUNT_N][7] = {
    /* patch p11: R = 6703.64579 ohm, L = 5.97370505 H, f_e = 139.961668 Hz, limit 0.0293537 A */
    { -214876587, 1073741824, -286502117, 507564749, 134217728, 573004233, 0 },
    /* patch p21: R = 608.655255 ohm, L = 12.9163564 H, f_e = 95.9985537 Hz, limit 0.0319915 A */
    { -25509539, 1073741824, -34012719, 535607361, 16777216, 544203501, 0 }
};

/* shunt_shift: right shift (rounding) of each of the three sums to its output format. */
static const uint8_t fq_paper_thermal_30_shunt_shift[FQ_PAPER_THERMAL_30_SHUNT_N][3] = {
    { 28u, 31u, 29u },
    { 28u, 31u, 29u }
};

/* i_max: current limit of each shunt in its current format (design.json shunts[j].current_limit_A, rounded toward zero). */
static const int32_t fq_paper_thermal_30_shunt_i_max[FQ_PAPER_THERMAL_30_SHUNT_N] = {
    2017171201, 1099218334
};

void fq_paper_thermal_30_shunt_init(fq_paper_thermal_30_shunt_state *s)
{
    fq_paper_thermal_30_shunt_reset(s);
}

void fq_paper_thermal_30_shunt_reset(fq_paper_thermal_30_shunt_state *s)
{
    uint32_t j;
    for (j = 0u; j < FQ_PAPER_THERMAL_30_SHUNT_N; j++) {
        s->z1[j] = 0;
        s->z2[j] = 0;
    }
    s->fault = 0u;
}

void fq_paper_thermal_30_shunt_step(fq_paper_thermal_30_shunt_state *s, const fq_paper_thermal_30_shunt_inputs *in,
                             fq_paper_thermal_30_shunt_outputs *out)
{
    uint8_t bad = 0u;
    uint32_t j;

    for (j = 0u; j < FQ_PAPER_THERMAL_30_SHUNT_N; j++) {
        if (in->v[j] == FQ_PAPER_THERMAL_30_Q_INVALID) {
            bad = 1u;
        }
    }
    out->input_fault = bad;
    if (bad != 0u) {
        /* invalid voltage: zero current, latch the fault, restart every recursion */
        s->fault = 1u;
        for (j = 0u; j < FQ_PAPER_THERMAL_30_SHUNT_N; j++) {
            s->z1[j] = 0;
            s->z2[j] = 0;
            out->i[j] = 0;
        }
    } else {
        for (j = 0u; j < FQ_PAPER_THERMAL_30_SHUNT_N; j++) {
            const int32_t *c = fq_paper_thermal_30_shunt_q[j];
            const uint8_t *sh = fq_paper_thermal_30_shunt_shift[j];
            const int64_t x = (int64_t)in->v[j];
            /* TDF-II; the limited output drives the recursion (anti-windup) */
            const fq_paper_thermal_30_q y = fq_sat_q(fq_rshift_q(((int64_t)c[0] * x) + ((int64_t)c[1] * (int64_t)s->z1[j]),
                                                   sh[0]), fq_paper_thermal_30_shunt_i_max[j]);
            s->z1[j] = fq_sat_q(fq_rshift_q((((int64_t)c[2] * x) + ((int64_t)c[3] * (int64_t)y))
                                            + ((int64_t)c[4] * (int64_t)s->z2[j]), sh[1]), INT32_MAX);
            s->z2[j] = fq_sat_q(fq_rshift_q(((int64_t)c[5] * x) + ((int64_t)c[6] * (int64_t)y), sh[2]), INT32_MAX);
            out->i[j] = y;
        }
    }
    out->fault = s->fault;
}
