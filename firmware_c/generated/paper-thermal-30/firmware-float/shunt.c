/*
 * shunt.c - synthetic-inductor shunts: the admittance I = -V / (R + s L) per patch.
 *
 * case:              paper-thermal-30
 * design.json:       sha256 41df2ac9d38a3263bca44a7d91487458933a5f38d13beb81ab01c1c4cbdaf54b
 * design generator:  flutterquell 0.1.0 (design.json generator.version)
 * code generator:    flutterquell codegen 0.1.0
 * numeric type:      float (fq_paper_thermal_30_f_real)
 * Generated file: do not edit; regenerate with `flutterquell codegen DIR --type float --prefix fq_paper_thermal_30_f`.
 *
 * Multiply-adds per step: 8 (a2 = 0: 4 per shunt). See fq_paper_thermal_30_f_shunt.h for the law and the API.
 */
#include "fq_paper_thermal_30_f_shunt.h"
#include "fq_util.h"

/*
 * sos: biquad coefficients per shunt, {b0, b1, b2, a1, a2} (a0 = 1), row-major, SHUNT_N x 5.
 * From design.json shunts[j] (R_ohm, L_henry, electrical_frequency_hz) and the sample period
 * T (design.json active.sample_period_s): Y(s) = -1 / (R + s L), s = c (1 - z^-1) / (1 + z^-1),
 * c = w0 / tan(w0 T / 2), w0 = 2 pi f_e (Tustin pre-warped at f_e), times the half-sample
 * lead (1.5 - 0.5 z^-1) that cancels the delay of the zero-order-hold current drive:
 * g = -1 / (R + L c), b0 = 1.5 g, b1 = g, b2 = -0.5 g, a1 = (R - L c) / (R + L c), a2 = 0.
 */
FQ_PAPER_THERMAL_30_F_DATA_SECTION static const fq_paper_thermal_30_f_real fq_paper_thermal_30_f_shunt_sos[FQ_PAPER_THERMAL_30_F_SHUNT_N][5] = {
    /* patch p11: R = 12882.1697 ohm, L = 19.5784499 H, f_e = 77.3110984 Hz, limit 0.0156129 A */
    { -1.88446552e-06f, -1.25631038e-06f, 6.28155192e-07f, -9.67631996e-01f, 0.00000000e+00f },
    /* patch p21: R = 510.227696 ohm, L = 11.9148374 H, f_e = 99.9518049 Hz, limit 0.033333 A */
    { -3.14422846e-06f, -2.09615223e-06f, 1.04807611e-06f, -9.97860968e-01f, 0.00000000e+00f }
};

/* i_max: current limit of each shunt, amperes (design.json shunts[j].current_limit_A). */
FQ_PAPER_THERMAL_30_F_DATA_SECTION static const fq_paper_thermal_30_f_real fq_paper_thermal_30_f_shunt_i_max[FQ_PAPER_THERMAL_30_F_SHUNT_N] = {
    1.56128518e-02f, 3.33329737e-02f
};

/* v_range: a voltage is valid when finite and within +-v_range (design.json shunts[j].range,
   else the largest finite value: finiteness only). */
FQ_PAPER_THERMAL_30_F_DATA_SECTION static const fq_paper_thermal_30_f_real fq_paper_thermal_30_f_shunt_v_range[FQ_PAPER_THERMAL_30_F_SHUNT_N] = {
    2.50000000e+03f, 2.50000000e+03f
};

/* sos_off: the off law per shunt, I/V = -g (2 - z^-1) / (1 - z^-1), g = Cs_farad / T:
   b0 = -2 g, b1 = g, b2 = 0, a1 = -1, a2 = 0 (design/shunt_schedule.py off_coefficients). */
FQ_PAPER_THERMAL_30_F_DATA_SECTION static const fq_paper_thermal_30_f_real fq_paper_thermal_30_f_shunt_sos_off[FQ_PAPER_THERMAL_30_F_SHUNT_N][5] = {
    { -8.65841191e-03f, 4.32920596e-03f, 0.00000000e+00f, -1.00000000e+00f, 0.00000000e+00f },
    { -8.51198472e-03f, 4.25599236e-03f, 0.00000000e+00f, -1.00000000e+00f, 0.00000000e+00f }
};

/* the connected region (design.json passive.schedule): lambda and temperature nodes, cell flags
   [temperature cell][lambda cell], hysteresis half-widths */
#define FQ_PAPER_THERMAL_30_F_SHUNT_SCHED_NL (25u)
#define FQ_PAPER_THERMAL_30_F_SHUNT_SCHED_NT (9u)
FQ_PAPER_THERMAL_30_F_DATA_SECTION static const fq_paper_thermal_30_f_real fq_paper_thermal_30_f_shunt_sched_lam[FQ_PAPER_THERMAL_30_F_SHUNT_SCHED_NL] = {
    1.25000000e+02f, 1.40625000e+02f, 1.56250000e+02f, 1.71875000e+02f, 1.87500000e+02f, 2.03125000e+02f,
    2.18750000e+02f, 2.34375000e+02f, 2.50000000e+02f, 2.65625000e+02f, 2.81250000e+02f, 2.96875000e+02f,
    3.12500000e+02f, 3.28125000e+02f, 3.43750000e+02f, 3.59375000e+02f, 3.75000000e+02f, 3.90625000e+02f,
    4.06250000e+02f, 4.21875000e+02f, 4.37500000e+02f, 4.53125000e+02f, 4.68750000e+02f, 4.84375000e+02f,
    5.00000000e+02f
};
FQ_PAPER_THERMAL_30_F_DATA_SECTION static const fq_paper_thermal_30_f_real fq_paper_thermal_30_f_shunt_sched_t[FQ_PAPER_THERMAL_30_F_SHUNT_SCHED_NT] = {
    0.00000000e+00f, 5.62500000e+00f, 1.12500000e+01f, 1.68750000e+01f, 2.25000000e+01f, 2.81250000e+01f,
    3.37500000e+01f, 3.93750000e+01f, 4.50000000e+01f
};
FQ_PAPER_THERMAL_30_F_DATA_SECTION static const uint_least16_t fq_paper_thermal_30_f_shunt_sched_on[FQ_PAPER_THERMAL_30_F_SHUNT_SCHED_NT - 1u][FQ_PAPER_THERMAL_30_F_SHUNT_SCHED_NL - 1u] = {
    { 1u, 1u, 1u, 1u, 1u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u },
    { 1u, 1u, 1u, 1u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u },
    { 1u, 1u, 1u, 1u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u },
    { 1u, 1u, 1u, 1u, 0u, 0u, 0u, 0u, 0u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u },
    { 1u, 1u, 1u, 1u, 0u, 0u, 0u, 0u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u },
    { 1u, 1u, 1u, 1u, 1u, 0u, 0u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u },
    { 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u },
    { 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u }
};
FQ_PAPER_THERMAL_30_F_DATA_SECTION static const fq_paper_thermal_30_f_real fq_paper_thermal_30_f_shunt_sched_h[2] = { 1.56250000e+00f, 5.62500000e-01f };

/* x clamped to [lo, hi] */
static fq_paper_thermal_30_f_real fq_paper_thermal_30_f_shunt_clamp(fq_paper_thermal_30_f_real x, fq_paper_thermal_30_f_real lo, fq_paper_thermal_30_f_real hi)
{
    fq_paper_thermal_30_f_real y = x;
    if (y < lo) {
        y = lo;
    }
    if (y > hi) {
        y = hi;
    }
    return y;
}

/* the cell flag at (lam, tk), both within the box: the largest node at or below, the last cell at the top */
static unsigned int fq_paper_thermal_30_f_shunt_cell(fq_paper_thermal_30_f_real lam, fq_paper_thermal_30_f_real tk)
{
    uint32_t i = 0u;
    uint32_t j = 0u;
    while (((i + 2u) < FQ_PAPER_THERMAL_30_F_SHUNT_SCHED_NL) && (lam >= fq_paper_thermal_30_f_shunt_sched_lam[i + 1u])) {
        i++;
    }
    while (((j + 2u) < FQ_PAPER_THERMAL_30_F_SHUNT_SCHED_NT) && (tk >= fq_paper_thermal_30_f_shunt_sched_t[j + 1u])) {
        j++;
    }
    return (unsigned int)fq_paper_thermal_30_f_shunt_sched_on[j][i];
}

/* the connection after the stored scheduling inputs, from `connected` (hysteresis) */
static uint_least16_t fq_paper_thermal_30_f_shunt_decide(const fq_paper_thermal_30_f_shunt_state *s, unsigned int connected)
{
    const fq_paper_thermal_30_f_real *ln = fq_paper_thermal_30_f_shunt_sched_lam;
    const fq_paper_thermal_30_f_real *tn = fq_paper_thermal_30_f_shunt_sched_t;
    const fq_paper_thermal_30_f_real lam = s->sched_in[0];
    const fq_paper_thermal_30_f_real tk = s->sched_in[1];
    const fq_paper_thermal_30_f_real lo_l = ln[0];
    const fq_paper_thermal_30_f_real hi_l = ln[FQ_PAPER_THERMAL_30_F_SHUNT_SCHED_NL - 1u];
    const fq_paper_thermal_30_f_real lo_t = tn[0];
    const fq_paper_thermal_30_f_real hi_t = tn[FQ_PAPER_THERMAL_30_F_SHUNT_SCHED_NT - 1u];
    unsigned int n = 0u;
    if ((s->sched_valid != 3u) || (fq_isfinite_f(lam) == 0u) || (fq_isfinite_f(tk) == 0u)) {
        return 0u;
    }
    if ((lam >= lo_l) && (lam <= hi_l) && (tk >= lo_t) && (tk <= hi_t)) {
        const fq_paper_thermal_30_f_real l0 = fq_paper_thermal_30_f_shunt_clamp(lam - fq_paper_thermal_30_f_shunt_sched_h[0], lo_l, hi_l);
        const fq_paper_thermal_30_f_real l1 = fq_paper_thermal_30_f_shunt_clamp(lam + fq_paper_thermal_30_f_shunt_sched_h[0], lo_l, hi_l);
        const fq_paper_thermal_30_f_real t0 = fq_paper_thermal_30_f_shunt_clamp(tk - fq_paper_thermal_30_f_shunt_sched_h[1], lo_t, hi_t);
        const fq_paper_thermal_30_f_real t1 = fq_paper_thermal_30_f_shunt_clamp(tk + fq_paper_thermal_30_f_shunt_sched_h[1], lo_t, hi_t);
        n = fq_paper_thermal_30_f_shunt_cell(l0, t0) + fq_paper_thermal_30_f_shunt_cell(l0, t1)
            + fq_paper_thermal_30_f_shunt_cell(l1, t0) + fq_paper_thermal_30_f_shunt_cell(l1, t1);
    }
    return (uint_least16_t)((connected != 0u) ? (n > 0u) : (n == 4u));
}

FQ_PAPER_THERMAL_30_F_RAMFUNC void fq_paper_thermal_30_f_shunt_set_schedule(fq_paper_thermal_30_f_shunt_state *s, fq_paper_thermal_30_f_real lambda, unsigned int lambda_valid,
                                     fq_paper_thermal_30_f_real temperature_K, unsigned int temperature_valid)
{
    unsigned int valid = 0u;
    s->sched_in[0] = lambda;
    s->sched_in[1] = temperature_K;
    if (lambda_valid != 0u) {
        valid |= 1u;
    }
    if (temperature_valid != 0u) {
        valid |= 2u;
    }
    s->sched_valid = (uint_least16_t)valid;
    s->sched_pending = 1u;
}

FQ_PAPER_THERMAL_30_F_CODE_SECTION void fq_paper_thermal_30_f_shunt_init(fq_paper_thermal_30_f_shunt_state *s)
{
    fq_paper_thermal_30_f_shunt_set_schedule(s, 0.00000000e+00f, 0u, 0.00000000e+00f, 0u);   /* no operating point yet */
    s->n_switch = 0u;
    fq_paper_thermal_30_f_shunt_reset(s);
}

FQ_PAPER_THERMAL_30_F_CODE_SECTION void fq_paper_thermal_30_f_shunt_reset(fq_paper_thermal_30_f_shunt_state *s)
{
    uint32_t j;
    for (j = 0u; j < FQ_PAPER_THERMAL_30_F_SHUNT_N; j++) {
        s->z1[j] = 0.00000000e+00f;
        s->z2[j] = 0.00000000e+00f;
        s->run[j] = 0u;
    }
    s->fault = 0u;
    s->latched = 0u;
    s->n_invalid = 0u;
    s->connected = fq_paper_thermal_30_f_shunt_decide(s, 0u);   /* the stored inputs, decided afresh */
    s->sched_pending = 0u;
}

FQ_PAPER_THERMAL_30_F_RAMFUNC void fq_paper_thermal_30_f_shunt_step(fq_paper_thermal_30_f_shunt_state *s, const fq_paper_thermal_30_f_shunt_inputs *in,
                             fq_paper_thermal_30_f_shunt_outputs *out)
{
    unsigned int w = 0u;
    unsigned int invalid = 0u;
    uint32_t j;

    if (s->sched_pending != 0u) {
        const uint_least16_t c = fq_paper_thermal_30_f_shunt_decide(s, (unsigned int)s->connected);
        s->sched_pending = 0u;
        if (c != s->connected) {
            /* connection change: every recursion restarts (bumpless: the first current is b0 v, limited) */
            for (j = 0u; j < FQ_PAPER_THERMAL_30_F_SHUNT_N; j++) {
                s->z1[j] = 0.00000000e+00f;
                s->z2[j] = 0.00000000e+00f;
            }
            s->connected = c;
            if (s->n_switch < UINT32_MAX) {
                s->n_switch++;
            }
        }
    }
    if (s->connected == 0u) {
        w |= FQ_PAPER_THERMAL_30_F_SHUNT_STATUS_OFF;   /* scheduled off: status only */
    }

    for (j = 0u; j < FQ_PAPER_THERMAL_30_F_SHUNT_N; j++) {
        const fq_paper_thermal_30_f_real *c = (s->connected != 0u) ? fq_paper_thermal_30_f_shunt_sos[j] : fq_paper_thermal_30_f_shunt_sos_off[j];
        const fq_paper_thermal_30_f_real x = in->v[j];
        fq_paper_thermal_30_f_real i = 0.00000000e+00f;
        if (fq_inrange_f(x, fq_paper_thermal_30_f_shunt_v_range[j]) == 0u) {
            /* invalid voltage: zero current on this shunt, its recursion restarted */
            invalid |= (1u << j);
            if (s->run[j] < FQ_PAPER_THERMAL_30_F_FAULT_AFTER) {
                s->run[j]++;
            }
            if (s->n_invalid < UINT32_MAX) {
                s->n_invalid++;
            }
            s->z1[j] = 0.00000000e+00f;
            s->z2[j] = 0.00000000e+00f;
        } else {
            /* TDF-II; the limited output drives the recursion (anti-windup) */
            const fq_paper_thermal_30_f_real y = (c[0] * x) + s->z1[j];
            s->run[j] = 0u;
            i = fq_sat_f(y, fq_paper_thermal_30_f_shunt_i_max[j]);
            if (fq_inrange_f(y, fq_paper_thermal_30_f_shunt_i_max[j]) == 0u) {
                w |= FQ_PAPER_THERMAL_30_F_SHUNT_STATUS_LIMIT;
            }
            s->z1[j] = ((c[1] * x) - (c[3] * i)) + s->z2[j];
            s->z2[j] = c[2] * x;             /* a2 = 0 in every shunt: - a2 i skipped */
            if ((fq_isfinite_f(y) & fq_isfinite_f(s->z1[j]) & fq_isfinite_f(s->z2[j])) == 0u) {
                w |= FQ_PAPER_THERMAL_30_F_SHUNT_FAULT_NONFINITE;
                i = 0.00000000e+00f;
                s->z1[j] = 0.00000000e+00f;
                s->z2[j] = 0.00000000e+00f;
            }
        }
        if (s->run[j] >= FQ_PAPER_THERMAL_30_F_FAULT_AFTER) {
            w |= (1u << j);
        }
        out->i[j] = i;
    }
    s->fault = (uint_least16_t)w;
    s->latched = (uint_least16_t)(s->latched | (w & FQ_PAPER_THERMAL_30_F_SHUNT_FAULT_MASK));
    out->fault = s->fault;
    out->invalid = (uint_least16_t)invalid;
    out->n_invalid = s->n_invalid;
}
