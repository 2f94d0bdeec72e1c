/*
 * shunt.c - synthetic-inductor shunts: the admittance I = -V / (R + s L) per patch.
 *
 * case:              paper-thermal-20
 * design.json:       sha256 6470bbf01ab2999557ef618d487e318fea72ce247be08cddad1b5d75901c6886
 * design generator:  flutterquell 0.1.0 (design.json generator.version)
 * code generator:    flutterquell codegen 0.1.0
 * numeric type:      double (fq_paper_thermal_20_real)
 * Generated file: do not edit; regenerate with `flutterquell codegen DIR --type double --prefix fq_paper_thermal_20`.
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
static const fq_paper_thermal_20_real fq_paper_thermal_20_shunt_sos[FQ_PAPER_THERMAL_20_SHUNT_N][5] = {
    /* patch p11: R = 1718.82164 ohm, L = 5.39580317 H, f_e = 147.266154 Hz, limit 0.0473456 A */
    { -6.8961570123360362e-06, -4.5974380082240242e-06, 2.2987190041120121e-06, -9.8419564813995208e-01, 0.0000000000000000e+00 },
    /* patch p21: R = 465.796764 ohm, L = 22.7013834 H, f_e = 72.411666 Hz, limit 0.0241801 A */
    { -1.6511059635381809e-06, -1.1007373090254538e-06, 5.5036865451272700e-07, -9.9897456024703379e-01, 0.0000000000000000e+00 }
};

/* i_max: current limit of each shunt, amperes (design.json shunts[j].current_limit_A). */
static const fq_paper_thermal_20_real fq_paper_thermal_20_shunt_i_max[FQ_PAPER_THERMAL_20_SHUNT_N] = {
    4.7345600962022234e-02, 2.4180099804654062e-02
};

void fq_paper_thermal_20_shunt_init(fq_paper_thermal_20_shunt_state *s)
{
    fq_paper_thermal_20_shunt_reset(s);
}

void fq_paper_thermal_20_shunt_reset(fq_paper_thermal_20_shunt_state *s)
{
    uint32_t j;
    for (j = 0u; j < FQ_PAPER_THERMAL_20_SHUNT_N; j++) {
        s->z1[j] = 0.0000000000000000e+00;
        s->z2[j] = 0.0000000000000000e+00;
    }
    s->fault = 0u;
}

void fq_paper_thermal_20_shunt_step(fq_paper_thermal_20_shunt_state *s, const fq_paper_thermal_20_shunt_inputs *in,
                             fq_paper_thermal_20_shunt_outputs *out)
{
    uint8_t bad = 0u;
    uint32_t j;

    for (j = 0u; j < FQ_PAPER_THERMAL_20_SHUNT_N; j++) {
        if (fq_isfinite_d(in->v[j]) == 0u) {
            bad = 1u;
        }
    }
    out->input_fault = bad;
    if (bad != 0u) {
        /* non-finite voltage: zero current, latch the fault, restart every recursion */
        s->fault = 1u;
        for (j = 0u; j < FQ_PAPER_THERMAL_20_SHUNT_N; j++) {
            s->z1[j] = 0.0000000000000000e+00;
            s->z2[j] = 0.0000000000000000e+00;
            out->i[j] = 0.0000000000000000e+00;
        }
    } else {
        for (j = 0u; j < FQ_PAPER_THERMAL_20_SHUNT_N; j++) {
            const fq_paper_thermal_20_real *c = fq_paper_thermal_20_shunt_sos[j];
            const fq_paper_thermal_20_real x = in->v[j];
            /* TDF-II; the limited output drives the recursion (anti-windup) */
            const fq_paper_thermal_20_real y = fq_sat_d((c[0] * x) + s->z1[j], fq_paper_thermal_20_shunt_i_max[j]);
            s->z1[j] = ((c[1] * x) - (c[3] * y)) + s->z2[j];
            s->z2[j] = (c[2] * x) - (c[4] * y);
            out->i[j] = y;
        }
    }
    out->fault = s->fault;
}
