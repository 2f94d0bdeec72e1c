/*
 * shunt.c - synthetic-inductor shunts: the admittance I = -V / (R + s L) per patch.
 *
 * case:              paper-thermal-30
 * design.json:       sha256 a085cbeea325910afd1c32693d63586e8048a54649bbe778a13e6741d3413d10
 * design generator:  flutterquell 0.1.0 (design.json generator.version)
 * code generator:    flutterquell codegen 0.1.0
 * numeric type:      double (fq_paper_thermal_30_real)
 * Generated file: do not edit; regenerate with `flutterquell codegen DIR --type double --prefix fq_paper_thermal_30`.
 *
 * Multiply-adds per step: 10 (5 per shunt). See shunt.h for the law and the API.
 */
#include "shunt.h"
#include "fq_util.h"

/*
 * sos: biquad coefficients per shunt, {b0, b1, b2, a1, a2} (a0 = 1), row-major, SHUNT_N x 5.
 * From design.json shunts[j] (R_ohm, L_henry, electrical_frequency_hz) and the sample period
 * T (design.json active.sample_period_s): Y(s) = -1 / (R + s L), s = c (1 - z^-1) / (1 + z^-1),
 * c = w0 / tan(w0 T / 2), w0 = 2 pi f_e (Tustin pre-warped at f_e), times the half-sample
 * lead (1.5 - 0.5 z^-1) that cancels the delay of the zero-order-hold current drive:
 * g = -1 / (R + L c), b0 = 1.5 g, b1 = g, b2 = -0.5 g, a1 = (R - L c) / (R + L c), a2 = 0.
 */
static const fq_paper_thermal_30_real fq_paper_thermal_30_shunt_sos[FQ_PAPER_THERMAL_30_SHUNT_N][5] = {
    /* patch p11: R = 6703.64579 ohm, L = 5.97370505 H, f_e = 139.961668 Hz, limit 0.0293537 A */
    { -6.1071599321112007e-06, -4.0714399547408010e-06, 2.0357199773704001e-06, -9.4541301740784900e-01, 0.0000000000000000e+00 },
    /* patch p21: R = 608.655255 ohm, L = 12.9163564 H, f_e = 95.9985537 Hz, limit 0.0319915 A */
    { -2.9000988357184763e-06, -1.9333992238123175e-06, 9.6669961190615877e-07, -9.9764645280624076e-01, 0.0000000000000000e+00 }
};

/* i_max: current limit of each shunt, amperes (design.json shunts[j].current_limit_A). */
static const fq_paper_thermal_30_real fq_paper_thermal_30_shunt_i_max[FQ_PAPER_THERMAL_30_SHUNT_N] = {
    2.9353704322736398e-02, 3.1991464027797192e-02
};

void fq_paper_thermal_30_shunt_init(fq_paper_thermal_30_shunt_state *s)
{
    fq_paper_thermal_30_shunt_reset(s);
}

void fq_paper_thermal_30_shunt_reset(fq_paper_thermal_30_shunt_state *s)
{
    uint32_t j;
    for (j = 0u; j < FQ_PAPER_THERMAL_30_SHUNT_N; j++) {
        s->z1[j] = 0.0000000000000000e+00;
        s->z2[j] = 0.0000000000000000e+00;
    }
    s->fault = 0u;
}

void fq_paper_thermal_30_shunt_step(fq_paper_thermal_30_shunt_state *s, const fq_paper_thermal_30_shunt_inputs *in,
                             fq_paper_thermal_30_shunt_outputs *out)
{
    uint8_t bad = 0u;
    uint32_t j;

    for (j = 0u; j < FQ_PAPER_THERMAL_30_SHUNT_N; j++) {
        if (fq_isfinite_d(in->v[j]) == 0u) {
            bad = 1u;
        }
    }
    out->input_fault = bad;
    if (bad != 0u) {
        /* non-finite voltage: zero current, latch the fault, restart every recursion */
        s->fault = 1u;
        for (j = 0u; j < FQ_PAPER_THERMAL_30_SHUNT_N; j++) {
            s->z1[j] = 0.0000000000000000e+00;
            s->z2[j] = 0.0000000000000000e+00;
            out->i[j] = 0.0000000000000000e+00;
        }
    } else {
        for (j = 0u; j < FQ_PAPER_THERMAL_30_SHUNT_N; j++) {
            const fq_paper_thermal_30_real *c = fq_paper_thermal_30_shunt_sos[j];
            const fq_paper_thermal_30_real x = in->v[j];
            /* TDF-II; the limited output drives the recursion (anti-windup) */
            const fq_paper_thermal_30_real y = fq_sat_d((c[0] * x) + s->z1[j], fq_paper_thermal_30_shunt_i_max[j]);
            s->z1[j] = ((c[1] * x) - (c[3] * y)) + s->z2[j];
            s->z2[j] = (c[2] * x) - (c[4] * y);
            out->i[j] = y;
        }
    }
    out->fault = s->fault;
}
