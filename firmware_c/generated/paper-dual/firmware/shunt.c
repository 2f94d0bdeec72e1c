/*
 * shunt.c - synthetic-inductor shunts: the admittance I = -V / (R + s L) per patch.
 *
 * case:              paper-dual
 * design.json:       sha256 c4da97eca6f6b4e8803365ad59519d13b6818571d0f2511cf8d1ca116164b6d5
 * design generator:  flutterquell 0.1.0 (design.json generator.version)
 * code generator:    flutterquell codegen 0.1.0
 * numeric type:      double (fq_paper_dual_d_real)
 * Generated file: do not edit; regenerate with `flutterquell codegen DIR --type double --prefix fq_paper_dual_d`.
 *
 * Multiply-adds per step: 8 (a2 = 0: 4 per shunt). See fq_paper_dual_d_shunt.h for the law and the API.
 */
#include "fq_paper_dual_d_shunt.h"
#include "fq_util.h"

/*
 * sos: biquad coefficients per shunt, {b0, b1, b2, a1, a2} (a0 = 1), row-major, SHUNT_N x 5.
 * From design.json shunts[j] (R_ohm, L_henry, electrical_frequency_hz) and the sample period
 * T (design.json active.sample_period_s): Y(s) = -1 / (R + s L), s = c (1 - z^-1) / (1 + z^-1),
 * c = w0 / tan(w0 T / 2), w0 = 2 pi f_e (Tustin pre-warped at f_e), times the half-sample
 * lead (1.5 - 0.5 z^-1) that cancels the delay of the zero-order-hold current drive:
 * g = -1 / (R + L c), b0 = 1.5 g, b1 = g, b2 = -0.5 g, a1 = (R - L c) / (R + L c), a2 = 0.
 */
FQ_PAPER_DUAL_D_DATA_SECTION static const fq_paper_dual_d_real fq_paper_dual_d_shunt_sos[FQ_PAPER_DUAL_D_SHUNT_N][5] = {
    /* patch p11: R = 639.087504 ohm, L = 6.61637595 H, f_e = 133.352765 Hz, limit 0.0447993 A */
    { -5.6549269467651130e-06, -3.7699512978434087e-06, 1.8849756489217043e-06, -9.9518134247229129e-01, 0.0000000000000000e+00 },
    /* patch p21: R = 583.605225 ohm, L = 21.3474618 H, f_e = 74.4036556 Hz, limit 0.025008 A */
    { -1.7555292155956043e-06, -1.1703528103970695e-06, 5.8517640519853477e-07, -9.9863395196927740e-01, 0.0000000000000000e+00 }
};

/* i_max: current limit of each shunt, amperes (design.json shunts[j].current_limit_A). */
FQ_PAPER_DUAL_D_DATA_SECTION static const fq_paper_dual_d_real fq_paper_dual_d_shunt_i_max[FQ_PAPER_DUAL_D_SHUNT_N] = {
    4.4799288843736573e-02, 2.5007961545846301e-02
};

/* v_range: a voltage is valid when finite and within +-v_range (design.json shunts[j].range,
   else the largest finite value: finiteness only). */
FQ_PAPER_DUAL_D_DATA_SECTION static const fq_paper_dual_d_real fq_paper_dual_d_shunt_v_range[FQ_PAPER_DUAL_D_SHUNT_N] = {
    2.5000000000000000e+03, 2.5000000000000000e+03
};

FQ_PAPER_DUAL_D_CODE_SECTION void fq_paper_dual_d_shunt_init(fq_paper_dual_d_shunt_state *s)
{
    fq_paper_dual_d_shunt_reset(s);
}

FQ_PAPER_DUAL_D_CODE_SECTION void fq_paper_dual_d_shunt_reset(fq_paper_dual_d_shunt_state *s)
{
    uint32_t j;
    for (j = 0u; j < FQ_PAPER_DUAL_D_SHUNT_N; j++) {
        s->z1[j] = 0.0000000000000000e+00;
        s->z2[j] = 0.0000000000000000e+00;
        s->run[j] = 0u;
    }
    s->fault = 0u;
    s->latched = 0u;
    s->n_invalid = 0u;
}

FQ_PAPER_DUAL_D_RAMFUNC void fq_paper_dual_d_shunt_step(fq_paper_dual_d_shunt_state *s, const fq_paper_dual_d_shunt_inputs *in,
                             fq_paper_dual_d_shunt_outputs *out)
{
    unsigned int w = 0u;
    unsigned int invalid = 0u;
    uint32_t j;

    for (j = 0u; j < FQ_PAPER_DUAL_D_SHUNT_N; j++) {
        const fq_paper_dual_d_real *c = fq_paper_dual_d_shunt_sos[j];
        const fq_paper_dual_d_real x = in->v[j];
        fq_paper_dual_d_real i = 0.0000000000000000e+00;
        if (fq_inrange_d(x, fq_paper_dual_d_shunt_v_range[j]) == 0u) {
            /* invalid voltage: zero current on this shunt, its recursion restarted */
            invalid |= (1u << j);
            if (s->run[j] < FQ_PAPER_DUAL_D_FAULT_AFTER) {
                s->run[j]++;
            }
            if (s->n_invalid < UINT32_MAX) {
                s->n_invalid++;
            }
            s->z1[j] = 0.0000000000000000e+00;
            s->z2[j] = 0.0000000000000000e+00;
        } else {
            /* TDF-II; the limited output drives the recursion (anti-windup) */
            const fq_paper_dual_d_real y = (c[0] * x) + s->z1[j];
            s->run[j] = 0u;
            i = fq_sat_d(y, fq_paper_dual_d_shunt_i_max[j]);
            if (fq_inrange_d(y, fq_paper_dual_d_shunt_i_max[j]) == 0u) {
                w |= FQ_PAPER_DUAL_D_SHUNT_STATUS_LIMIT;
            }
            s->z1[j] = ((c[1] * x) - (c[3] * i)) + s->z2[j];
            s->z2[j] = c[2] * x;             /* a2 = 0 in every shunt: - a2 i skipped */
            if ((fq_isfinite_d(y) & fq_isfinite_d(s->z1[j]) & fq_isfinite_d(s->z2[j])) == 0u) {
                w |= FQ_PAPER_DUAL_D_SHUNT_FAULT_NONFINITE;
                i = 0.0000000000000000e+00;
                s->z1[j] = 0.0000000000000000e+00;
                s->z2[j] = 0.0000000000000000e+00;
            }
        }
        if (s->run[j] >= FQ_PAPER_DUAL_D_FAULT_AFTER) {
            w |= (1u << j);
        }
        out->i[j] = i;
    }
    s->fault = (uint_least16_t)w;
    s->latched = (uint_least16_t)(s->latched | (w & FQ_PAPER_DUAL_D_SHUNT_FAULT_MASK));
    out->fault = s->fault;
    out->invalid = (uint_least16_t)invalid;
    out->n_invalid = s->n_invalid;
}
