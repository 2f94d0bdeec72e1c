/*
 * shunt.c - synthetic-inductor shunts: the admittance I = -V / (R + s L) per patch,
 * 32-bit fixed point with 64-bit accumulators (integer arithmetic only).
 *
 * case:              paper-thermal-20
 * design.json:       sha256 bf850155af172ac919f658d5c5dc5ee47748e27fbfbb72741beb8fa50e95291b
 * design generator:  flutterquell 0.1.0 (design.json generator.version)
 * code generator:    flutterquell codegen 0.1.0
 * numeric type:      fixed (32-bit Q-format data, 64-bit accumulators; fq_paper_thermal_20_q_q)
 * Generated file: do not edit; regenerate with `flutterquell codegen DIR --type fixed --prefix fq_paper_thermal_20_q` (formats from signal_ranges.json).
 *
 * Multiply-adds per step: 14 (7 per shunt). See fq_paper_thermal_20_q_shunt.h for the law and the API.
 */
#include "fq_paper_thermal_20_q_shunt.h"
#define FQ_INTEGER_ONLY
#include "fq_util.h"

/*
 * shunt_q: per shunt the row-scaled integers {b0, e1, b1, -a1, e2, b2, -a2} of the three
 * TDF-II sums  i = sat(b0 v + z1),  z1' = b1 v - a1 i + z2,  z2' = b2 v - a2 i,
 * where e1, e2 = 2^k are the unit coefficients of z1, z2 in their sums' scaling. The biquad
 * (b0, b1, b2, a1, a2) is the pre-warped Tustin admittance times the half-sample lead of
 * codegen/reference.py (shunt_coefficients), from design.json shunts[j] (R_ohm, L_henry,
 * electrical_frequency_hz) at the shunt sample period; each sum's scaling in shunt_shift.
 */
FQ_PAPER_THERMAL_20_Q_DATA_SECTION static const int32_t fq_paper_thermal_20_q_shunt_q[FQ_PAPER_THERMAL_20_Q_SHUNT_N][7] = {
    /* patch p11: R = 1408.10834 ohm, L = 6.1928997 H, f_e = 137.462416 Hz, limit 0.0451993 A */
    { -211881212, 1073741824, -282508282, 530800931, 67108864, 565016565, 0 },
    /* patch p21: R = 691.891591 ohm, L = 22.0880053 H, f_e = 73.4102075 Hz, limit 0.0244821 A */
    { -119380622, 1073741824, -159174163, 536030677, 33554432, 636696652, 0 }
};

/* shunt_shift: right shift (rounding) of each of the three sums to its output format. */
FQ_PAPER_THERMAL_20_Q_DATA_SECTION static const uint_least8_t fq_paper_thermal_20_q_shunt_shift[FQ_PAPER_THERMAL_20_Q_SHUNT_N][3] = {
    { 28u, 31u, 28u },
    { 28u, 31u, 28u }
};

/* i_max: current limit of each shunt in its current format (design.json shunts[j].current_limit_A, rounded toward zero). */
FQ_PAPER_THERMAL_20_Q_DATA_SECTION static const int32_t fq_paper_thermal_20_q_shunt_i_max[FQ_PAPER_THERMAL_20_Q_SHUNT_N] = {
    1553035690, 1682394541
};

/* v_range: a voltage is valid when flagged valid and |v| <= v_range (design.json shunts[j].range
   in the voltage format, at most 2^31: then every code is in range; the format reaches at least
   2 x v_range, so a voltage beyond it is flagged, not saturated). */
FQ_PAPER_THERMAL_20_Q_DATA_SECTION static const int64_t fq_paper_thermal_20_q_shunt_v_range[FQ_PAPER_THERMAL_20_Q_SHUNT_N] = {
    INT64_C(655360000), INT64_C(655360000)
};

FQ_PAPER_THERMAL_20_Q_CODE_SECTION void fq_paper_thermal_20_q_shunt_init(fq_paper_thermal_20_q_shunt_state *s)
{
    fq_paper_thermal_20_q_shunt_reset(s);
}

FQ_PAPER_THERMAL_20_Q_CODE_SECTION void fq_paper_thermal_20_q_shunt_reset(fq_paper_thermal_20_q_shunt_state *s)
{
    uint32_t j;
    for (j = 0u; j < FQ_PAPER_THERMAL_20_Q_SHUNT_N; j++) {
        s->z1[j] = 0;
        s->z2[j] = 0;
        s->run[j] = 0u;
    }
    s->fault = 0u;
    s->latched = 0u;
    s->n_invalid = 0u;
}

FQ_PAPER_THERMAL_20_Q_RAMFUNC void fq_paper_thermal_20_q_shunt_step(fq_paper_thermal_20_q_shunt_state *s, const fq_paper_thermal_20_q_shunt_inputs *in,
                             fq_paper_thermal_20_q_shunt_outputs *out)
{
    unsigned int w = 0u;
    unsigned int invalid = 0u;
    uint32_t j;

    for (j = 0u; j < FQ_PAPER_THERMAL_20_Q_SHUNT_N; j++) {
        const int64_t x = (int64_t)in->v[j];
        const unsigned int flagged = ((unsigned int)in->valid >> j) & 1u;
        fq_paper_thermal_20_q_q i = 0;
        if ((flagged == 0u) || (x > fq_paper_thermal_20_q_shunt_v_range[j]) || (x < -fq_paper_thermal_20_q_shunt_v_range[j])) {
            /* invalid voltage: zero current on this shunt, its recursion restarted */
            invalid |= (1u << j);
            if (s->run[j] < FQ_PAPER_THERMAL_20_Q_FAULT_AFTER) {
                s->run[j]++;
            }
            if (s->n_invalid < UINT32_MAX) {
                s->n_invalid++;
            }
            s->z1[j] = 0;
            s->z2[j] = 0;
        } else {
            const int32_t *c = fq_paper_thermal_20_q_shunt_q[j];
            const uint_least8_t *sh = fq_paper_thermal_20_q_shunt_shift[j];
            unsigned int at_limit = 0u;
            unsigned int clip = 0u;
            s->run[j] = 0u;
            /* TDF-II; the limited output drives the recursion (anti-windup) */
            i = fq_satf_q(fq_rshift_q(((int64_t)c[0] * x) + ((int64_t)c[1] * (int64_t)s->z1[j]), sh[0]),
                          fq_paper_thermal_20_q_shunt_i_max[j], &at_limit);
            s->z1[j] = fq_satf_q(fq_rshift_q((((int64_t)c[2] * x) + ((int64_t)c[3] * (int64_t)i))
                                             + ((int64_t)c[4] * (int64_t)s->z2[j]), sh[1]), INT32_MAX, &clip);
            s->z2[j] = fq_satf_q(fq_rshift_q(((int64_t)c[5] * x) + ((int64_t)c[6] * (int64_t)i), sh[2]), INT32_MAX, &clip);
            if (at_limit != 0u) {
                w |= FQ_PAPER_THERMAL_20_Q_SHUNT_STATUS_LIMIT;
            }
            if (clip != 0u) {
                w |= FQ_PAPER_THERMAL_20_Q_SHUNT_FAULT_STATE_SAT;
            }
        }
        if (s->run[j] >= FQ_PAPER_THERMAL_20_Q_FAULT_AFTER) {
            w |= (1u << j);
        }
        out->i[j] = i;
    }
    s->fault = (uint_least16_t)w;
    s->latched = (uint_least16_t)(s->latched | (w & FQ_PAPER_THERMAL_20_Q_SHUNT_FAULT_MASK));
    out->fault = s->fault;
    out->invalid = (uint_least16_t)invalid;
    out->n_invalid = s->n_invalid;
}
