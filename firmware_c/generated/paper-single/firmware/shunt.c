/*
 * shunt.c - synthetic-inductor shunts: the admittance I = -V / (R + s L) per patch.
 *
 * case:              paper-single
 * design.json:       sha256 4b7f845ecee05e8223b0ee191007ae6b4f6969306b6aa7394a1128ceb5773515
 * design generator:  flutterquell 0.1.0 (design.json generator.version)
 * code generator:    flutterquell codegen 0.1.0
 * numeric type:      double (fq_paper_single_real)
 * Generated file: do not edit; regenerate with `flutterquell codegen DIR --type double --prefix fq_paper_single`.
 *
 * Multiply-adds per step: 5 (5 per shunt). See shunt.h for the law and the API.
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
static const fq_paper_single_real fq_paper_single_shunt_sos[FQ_PAPER_SINGLE_SHUNT_N][5] = {
    /* patch p1: R = 292.578559 ohm, L = 6.01670698 H, f_e = 141.8159 Hz, limit 0.0465619 A */
    { -6.2261061005778841e-06, -4.1507374003852561e-06, 2.0753687001926280e-06, -9.9757116646341126e-01, 0.0000000000000000e+00 }
};

/* i_max: current limit of each shunt, amperes (design.json shunts[j].current_limit_A). */
static const fq_paper_single_real fq_paper_single_shunt_i_max[FQ_PAPER_SINGLE_SHUNT_N] = {
    4.6561890039382062e-02
};

void fq_paper_single_shunt_init(fq_paper_single_shunt_state *s)
{
    fq_paper_single_shunt_reset(s);
}

void fq_paper_single_shunt_reset(fq_paper_single_shunt_state *s)
{
    uint32_t j;
    for (j = 0u; j < FQ_PAPER_SINGLE_SHUNT_N; j++) {
        s->z1[j] = 0.0000000000000000e+00;
        s->z2[j] = 0.0000000000000000e+00;
    }
    s->fault = 0u;
}

void fq_paper_single_shunt_step(fq_paper_single_shunt_state *s, const fq_paper_single_shunt_inputs *in,
                             fq_paper_single_shunt_outputs *out)
{
    uint8_t bad = 0u;
    uint32_t j;

    for (j = 0u; j < FQ_PAPER_SINGLE_SHUNT_N; j++) {
        if (fq_isfinite_d(in->v[j]) == 0u) {
            bad = 1u;
        }
    }
    out->input_fault = bad;
    if (bad != 0u) {
        /* non-finite voltage: zero current, latch the fault, restart every recursion */
        s->fault = 1u;
        for (j = 0u; j < FQ_PAPER_SINGLE_SHUNT_N; j++) {
            s->z1[j] = 0.0000000000000000e+00;
            s->z2[j] = 0.0000000000000000e+00;
            out->i[j] = 0.0000000000000000e+00;
        }
    } else {
        for (j = 0u; j < FQ_PAPER_SINGLE_SHUNT_N; j++) {
            const fq_paper_single_real *c = fq_paper_single_shunt_sos[j];
            const fq_paper_single_real x = in->v[j];
            /* TDF-II; the limited output drives the recursion (anti-windup) */
            const fq_paper_single_real y = fq_sat_d((c[0] * x) + s->z1[j], fq_paper_single_shunt_i_max[j]);
            s->z1[j] = ((c[1] * x) - (c[3] * y)) + s->z2[j];
            s->z2[j] = (c[2] * x) - (c[4] * y);
            out->i[j] = y;
        }
    }
    out->fault = s->fault;
}
