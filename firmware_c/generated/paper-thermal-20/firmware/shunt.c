/*
 * shunt.c - synthetic-inductor shunts: the admittance I = -V / (R + s L) per patch.
 *
 * case:              paper-thermal-20
 * design.json:       sha256 bf850155af172ac919f658d5c5dc5ee47748e27fbfbb72741beb8fa50e95291b
 * design generator:  flutterquell 0.1.0 (design.json generator.version)
 * code generator:    flutterquell codegen 0.1.0
 * numeric type:      double (fq_paper_thermal_20_d_real)
 * Generated file: do not edit; regenerate with `flutterquell codegen DIR --type double --prefix fq_paper_thermal_20_d`.
 *
 * Multiply-adds per step: 8 (a2 = 0: 4 per shunt). See fq_paper_thermal_20_d_shunt.h for the law and the API.
 */
#include "fq_paper_thermal_20_d_shunt.h"
#include "fq_util.h"

/*
 * sos: biquad coefficients per shunt, {b0, b1, b2, a1, a2} (a0 = 1), row-major, SHUNT_N x 5.
 * From design.json shunts[j] (R_ohm, L_henry, electrical_frequency_hz) and the sample period
 * T (design.json active.sample_period_s): Y(s) = -1 / (R + s L), s = c (1 - z^-1) / (1 + z^-1),
 * c = w0 / tan(w0 T / 2), w0 = 2 pi f_e (Tustin pre-warped at f_e), times the half-sample
 * lead (1.5 - 0.5 z^-1) that cancels the delay of the zero-order-hold current drive:
 * g = -1 / (R + L c), b0 = 1.5 g, b1 = g, b2 = -0.5 g, a1 = (R - L c) / (R + L c), a2 = 0.
 */
FQ_PAPER_THERMAL_20_D_DATA_SECTION static const fq_paper_thermal_20_d_real fq_paper_thermal_20_d_shunt_sos[FQ_PAPER_THERMAL_20_D_SHUNT_N][5] = {
    /* patch p11: R = 1408.10834 ohm, L = 6.1928997 H, f_e = 137.462416 Hz, limit 0.0451993 A */
    { -6.0220262367340574e-06, -4.0146841578227044e-06, 2.0073420789113526e-06, -9.8869377948293202e-01, 0.0000000000000000e+00 },
    /* patch p21: R = 691.891591 ohm, L = 22.0880053 H, f_e = 73.4102075 Hz, limit 0.0244821 A */
    { -1.6965006782067486e-06, -1.1310004521378324e-06, 5.6550022606891619e-07, -9.9843494059624982e-01, 0.0000000000000000e+00 }
};

/* i_max: current limit of each shunt, amperes (design.json shunts[j].current_limit_A). */
FQ_PAPER_THERMAL_20_D_DATA_SECTION static const fq_paper_thermal_20_d_real fq_paper_thermal_20_d_shunt_i_max[FQ_PAPER_THERMAL_20_D_SHUNT_N] = {
    4.5199287426945407e-02, 2.4482062746993005e-02
};

/* v_range: a voltage is valid when finite and within +-v_range (design.json shunts[j].range,
   else the largest finite value: finiteness only). */
FQ_PAPER_THERMAL_20_D_DATA_SECTION static const fq_paper_thermal_20_d_real fq_paper_thermal_20_d_shunt_v_range[FQ_PAPER_THERMAL_20_D_SHUNT_N] = {
    2.5000000000000000e+03, 2.5000000000000000e+03
};

FQ_PAPER_THERMAL_20_D_CODE_SECTION void fq_paper_thermal_20_d_shunt_init(fq_paper_thermal_20_d_shunt_state *s)
{
    fq_paper_thermal_20_d_shunt_reset(s);
}

FQ_PAPER_THERMAL_20_D_CODE_SECTION void fq_paper_thermal_20_d_shunt_reset(fq_paper_thermal_20_d_shunt_state *s)
{
    uint32_t j;
    for (j = 0u; j < FQ_PAPER_THERMAL_20_D_SHUNT_N; j++) {
        s->z1[j] = 0.0000000000000000e+00;
        s->z2[j] = 0.0000000000000000e+00;
        s->run[j] = 0u;
    }
    s->fault = 0u;
    s->latched = 0u;
    s->n_invalid = 0u;
}

FQ_PAPER_THERMAL_20_D_RAMFUNC void fq_paper_thermal_20_d_shunt_step(fq_paper_thermal_20_d_shunt_state *s, const fq_paper_thermal_20_d_shunt_inputs *in,
                             fq_paper_thermal_20_d_shunt_outputs *out)
{
    unsigned int w = 0u;
    unsigned int invalid = 0u;
    uint32_t j;

    for (j = 0u; j < FQ_PAPER_THERMAL_20_D_SHUNT_N; j++) {
        const fq_paper_thermal_20_d_real *c = fq_paper_thermal_20_d_shunt_sos[j];
        const fq_paper_thermal_20_d_real x = in->v[j];
        fq_paper_thermal_20_d_real i = 0.0000000000000000e+00;
        if (fq_inrange_d(x, fq_paper_thermal_20_d_shunt_v_range[j]) == 0u) {
            /* invalid voltage: zero current on this shunt, its recursion restarted */
            invalid |= (1u << j);
            if (s->run[j] < FQ_PAPER_THERMAL_20_D_FAULT_AFTER) {
                s->run[j]++;
            }
            if (s->n_invalid < UINT32_MAX) {
                s->n_invalid++;
            }
            s->z1[j] = 0.0000000000000000e+00;
            s->z2[j] = 0.0000000000000000e+00;
        } else {
            /* TDF-II; the limited output drives the recursion (anti-windup) */
            const fq_paper_thermal_20_d_real y = (c[0] * x) + s->z1[j];
            s->run[j] = 0u;
            i = fq_sat_d(y, fq_paper_thermal_20_d_shunt_i_max[j]);
            if (fq_inrange_d(y, fq_paper_thermal_20_d_shunt_i_max[j]) == 0u) {
                w |= FQ_PAPER_THERMAL_20_D_SHUNT_STATUS_LIMIT;
            }
            s->z1[j] = ((c[1] * x) - (c[3] * i)) + s->z2[j];
            s->z2[j] = c[2] * x;             /* a2 = 0 in every shunt: - a2 i skipped */
            if ((fq_isfinite_d(y) & fq_isfinite_d(s->z1[j]) & fq_isfinite_d(s->z2[j])) == 0u) {
                w |= FQ_PAPER_THERMAL_20_D_SHUNT_FAULT_NONFINITE;
                i = 0.0000000000000000e+00;
                s->z1[j] = 0.0000000000000000e+00;
                s->z2[j] = 0.0000000000000000e+00;
            }
        }
        if (s->run[j] >= FQ_PAPER_THERMAL_20_D_FAULT_AFTER) {
            w |= (1u << j);
        }
        out->i[j] = i;
    }
    s->fault = (uint_least16_t)w;
    s->latched = (uint_least16_t)(s->latched | (w & FQ_PAPER_THERMAL_20_D_SHUNT_FAULT_MASK));
    out->fault = s->fault;
    out->invalid = (uint_least16_t)invalid;
    out->n_invalid = s->n_invalid;
}
