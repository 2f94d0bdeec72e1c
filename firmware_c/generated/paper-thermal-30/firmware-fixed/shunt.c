/*
 * shunt.c - synthetic-inductor shunts: the admittance I = -V / (R + s L) per patch,
 * 32-bit fixed point with 64-bit accumulators (integer arithmetic only).
 *
 * case:              paper-thermal-30
 * design.json:       sha256 41df2ac9d38a3263bca44a7d91487458933a5f38d13beb81ab01c1c4cbdaf54b
 * design generator:  flutterquell 0.1.0 (design.json generator.version)
 * code generator:    flutterquell codegen 0.1.0
 * numeric type:      fixed (32-bit Q-format data, 64-bit accumulators; fq_paper_thermal_30_q_q)
 * Generated file: do not edit; regenerate with `flutterquell codegen DIR --type fixed --prefix fq_paper_thermal_30_q` (formats from signal_ranges.json).
 *
 * Multiply-adds per step: 14 (7 per shunt). See fq_paper_thermal_30_q_shunt.h for the law and the API.
 */
#include "fq_paper_thermal_30_q_shunt.h"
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
FQ_PAPER_THERMAL_30_Q_DATA_SECTION static const int32_t fq_paper_thermal_30_q_shunt_q[FQ_PAPER_THERMAL_30_Q_SHUNT_N][7] = {
    /* patch p11: R = 12882.1697 ohm, L = 19.5784499 H, f_e = 77.3110984 Hz, limit 0.0156129 A */
    { -265214943, 1073741824, -353619924, 519493471, 67108864, 707239848, 0 },
    /* patch p21: R = 510.227696 ohm, L = 11.9148374 H, f_e = 99.9518049 Hz, limit 0.033333 A */
    { -110627706, 1073741824, -147503608, 535722529, 16777216, 590014431, 0 }
};

/* shunt_shift: right shift (rounding) of each of the three sums to its output format. */
FQ_PAPER_THERMAL_30_Q_DATA_SECTION static const uint_least8_t fq_paper_thermal_30_q_shunt_shift[FQ_PAPER_THERMAL_30_Q_SHUNT_N][3] = {
    { 28u, 31u, 28u },
    { 28u, 31u, 27u }
};

/* i_max: current limit of each shunt in its current format (design.json shunts[j].current_limit_A, rounded toward zero). */
FQ_PAPER_THERMAL_30_Q_DATA_SECTION static const int32_t fq_paper_thermal_30_q_shunt_i_max[FQ_PAPER_THERMAL_30_Q_SHUNT_N] = {
    2145814089, 1145312315
};

/* v_range: a voltage is valid when flagged valid and |v| <= v_range (design.json shunts[j].range
   in the voltage format, at most 2^31: then every code is in range; the format reaches at least
   2 x v_range, so a voltage beyond it is flagged, not saturated). */
FQ_PAPER_THERMAL_30_Q_DATA_SECTION static const int64_t fq_paper_thermal_30_q_shunt_v_range[FQ_PAPER_THERMAL_30_Q_SHUNT_N] = {
    INT64_C(655360000), INT64_C(655360000)
};

/* the off law per shunt (shunt_q_off, shunt_shift_off, in shunt_step), I/V = -g (2 - z^-1) / (1 - z^-1),
   g = Cs_farad / T (design/shunt_schedule.py off_coefficients), in the rows of shunt_q (its z1
   in its own format, manifest fixed_point.frac_bits.shunt.z1_off; z2 = 0). */

/* the connected region (design.json passive.schedule) as codes of the scheduling inputs'
   formats (manifest shunt_schedule.input_frac_bits): nodes, cell flags [temperature cell][lambda
   cell] (in shunt_cell), hysteresis half-widths (in shunt_decide) */
#define FQ_PAPER_THERMAL_30_Q_SHUNT_SCHED_NL (25u)
#define FQ_PAPER_THERMAL_30_Q_SHUNT_SCHED_NT (9u)
FQ_PAPER_THERMAL_30_Q_DATA_SECTION static const int32_t fq_paper_thermal_30_q_shunt_sched_lam[FQ_PAPER_THERMAL_30_Q_SHUNT_SCHED_NL] = {
    262144000, 294912000, 327680000, 360448000, 393216000, 425984000, 458752000, 491520000,
    524288000, 557056000, 589824000, 622592000, 655360000, 688128000, 720896000, 753664000,
    786432000, 819200000, 851968000, 884736000, 917504000, 950272000, 983040000, 1015808000,
    1048576000
};
FQ_PAPER_THERMAL_30_Q_DATA_SECTION static const int32_t fq_paper_thermal_30_q_shunt_sched_t[FQ_PAPER_THERMAL_30_Q_SHUNT_SCHED_NT] = {
    0, 94371840, 188743680, 283115520, 377487360, 471859200, 566231040, 660602880,
    754974720
};

/* x clamped to [lo, hi] (64-bit: x +- h cannot overflow) */
static int64_t fq_paper_thermal_30_q_shunt_clamp(int64_t x, int64_t lo, int64_t hi)
{
    int64_t y = x;
    if (y < lo) {
        y = lo;
    }
    if (y > hi) {
        y = hi;
    }
    return y;
}

/* the cell flag at (lam, tk), both within the box: the largest node at or below, the last cell at the top */
static unsigned int fq_paper_thermal_30_q_shunt_cell(int64_t lam, int64_t tk)
{
    FQ_PAPER_THERMAL_30_Q_DATA_SECTION static const uint_least16_t fq_paper_thermal_30_q_shunt_sched_on[FQ_PAPER_THERMAL_30_Q_SHUNT_SCHED_NT - 1u][FQ_PAPER_THERMAL_30_Q_SHUNT_SCHED_NL - 1u] = {
        { 1u, 1u, 1u, 1u, 1u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u },
        { 1u, 1u, 1u, 1u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u },
        { 1u, 1u, 1u, 1u, 0u, 0u, 0u, 0u, 0u, 0u, 0u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u },
        { 1u, 1u, 1u, 1u, 0u, 0u, 0u, 0u, 0u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u },
        { 1u, 1u, 1u, 1u, 0u, 0u, 0u, 0u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u },
        { 1u, 1u, 1u, 1u, 1u, 0u, 0u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u },
        { 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u },
        { 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u, 1u }
    };
    uint32_t i = 0u;
    uint32_t j = 0u;
    while (((i + 2u) < FQ_PAPER_THERMAL_30_Q_SHUNT_SCHED_NL) && (lam >= (int64_t)fq_paper_thermal_30_q_shunt_sched_lam[i + 1u])) {
        i++;
    }
    while (((j + 2u) < FQ_PAPER_THERMAL_30_Q_SHUNT_SCHED_NT) && (tk >= (int64_t)fq_paper_thermal_30_q_shunt_sched_t[j + 1u])) {
        j++;
    }
    return (unsigned int)fq_paper_thermal_30_q_shunt_sched_on[j][i];
}

/* the connection after the stored scheduling inputs, from `connected` (hysteresis) */
static uint_least16_t fq_paper_thermal_30_q_shunt_decide(const fq_paper_thermal_30_q_shunt_state *s, unsigned int connected)
{
    FQ_PAPER_THERMAL_30_Q_DATA_SECTION static const int32_t fq_paper_thermal_30_q_shunt_sched_h[2] = { 3276800, 9437184 };
    const int64_t lam = (int64_t)s->sched_in[0];
    const int64_t tk = (int64_t)s->sched_in[1];
    const int64_t lo_l = (int64_t)fq_paper_thermal_30_q_shunt_sched_lam[0];
    const int64_t hi_l = (int64_t)fq_paper_thermal_30_q_shunt_sched_lam[FQ_PAPER_THERMAL_30_Q_SHUNT_SCHED_NL - 1u];
    const int64_t lo_t = (int64_t)fq_paper_thermal_30_q_shunt_sched_t[0];
    const int64_t hi_t = (int64_t)fq_paper_thermal_30_q_shunt_sched_t[FQ_PAPER_THERMAL_30_Q_SHUNT_SCHED_NT - 1u];
    const int64_t hl = (int64_t)fq_paper_thermal_30_q_shunt_sched_h[0];
    const int64_t ht = (int64_t)fq_paper_thermal_30_q_shunt_sched_h[1];
    uint_least16_t c;
    if ((s->sched_valid == 3u) && (lam >= lo_l) && (lam <= hi_l) && (tk >= lo_t) && (tk <= hi_t)) {
        const int64_t l0 = fq_paper_thermal_30_q_shunt_clamp(lam - hl, lo_l, hi_l);
        const int64_t l1 = fq_paper_thermal_30_q_shunt_clamp(lam + hl, lo_l, hi_l);
        const int64_t t0 = fq_paper_thermal_30_q_shunt_clamp(tk - ht, lo_t, hi_t);
        const int64_t t1 = fq_paper_thermal_30_q_shunt_clamp(tk + ht, lo_t, hi_t);
        const unsigned int n = fq_paper_thermal_30_q_shunt_cell(l0, t0) + fq_paper_thermal_30_q_shunt_cell(l0, t1)
            + fq_paper_thermal_30_q_shunt_cell(l1, t0) + fq_paper_thermal_30_q_shunt_cell(l1, t1);
        c = (uint_least16_t)((connected != 0u) ? (n > 0u) : (n == 4u));
    } else if (s->sched_valid == 3u) {
        c = 0u;                                   /* outside the box: off */
    } else {
        c = 0u;         /* an input invalid: the invalid-input connection */
    }
    return c;
}

FQ_PAPER_THERMAL_30_Q_RAMFUNC void fq_paper_thermal_30_q_shunt_set_schedule(fq_paper_thermal_30_q_shunt_state *s, fq_paper_thermal_30_q_q lambda, unsigned int lambda_valid,
                                     fq_paper_thermal_30_q_q temperature_K, unsigned int temperature_valid)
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

FQ_PAPER_THERMAL_30_Q_CODE_SECTION void fq_paper_thermal_30_q_shunt_init(fq_paper_thermal_30_q_shunt_state *s)
{
    fq_paper_thermal_30_q_shunt_set_schedule(s, 0, 0u, 0, 0u);   /* no operating point yet */
    s->n_switch = 0u;
    fq_paper_thermal_30_q_shunt_reset(s);
}

FQ_PAPER_THERMAL_30_Q_CODE_SECTION void fq_paper_thermal_30_q_shunt_reset(fq_paper_thermal_30_q_shunt_state *s)
{
    uint32_t j;
    for (j = 0u; j < FQ_PAPER_THERMAL_30_Q_SHUNT_N; j++) {
        s->z1[j] = 0;
        s->z2[j] = 0;
        s->run[j] = 0u;
    }
    s->fault = 0u;
    s->latched = 0u;
    s->n_invalid = 0u;
    s->connected = fq_paper_thermal_30_q_shunt_decide(s, 0u);   /* the stored inputs, decided afresh */
    s->sched_pending = 0u;
}

FQ_PAPER_THERMAL_30_Q_RAMFUNC void fq_paper_thermal_30_q_shunt_step(fq_paper_thermal_30_q_shunt_state *s, const fq_paper_thermal_30_q_shunt_inputs *in,
                             fq_paper_thermal_30_q_shunt_outputs *out)
{
    FQ_PAPER_THERMAL_30_Q_DATA_SECTION static const int32_t fq_paper_thermal_30_q_shunt_q_off[FQ_PAPER_THERMAL_30_Q_SHUNT_N][7] = {
        { -595001563, 536870912, 595001563, 262144, 32768, 0, 0 },
        { -584939160, 536870912, 584939160, 1048576, 32768, 0, 0 }
    };
    FQ_PAPER_THERMAL_30_Q_DATA_SECTION static const uint_least8_t fq_paper_thermal_30_q_shunt_shift_off[FQ_PAPER_THERMAL_30_Q_SHUNT_N][3] = {
        { 17u, 30u, 0u },
        { 19u, 30u, 0u }
    };
    unsigned int w = 0u;
    unsigned int invalid = 0u;
    uint32_t j;

    if (s->sched_pending != 0u) {
        const uint_least16_t c = fq_paper_thermal_30_q_shunt_decide(s, (unsigned int)s->connected);
        s->sched_pending = 0u;
        if (c != s->connected) {
            /* connection change: every recursion restarts (bumpless: the first current is b0 v, limited) */
            for (j = 0u; j < FQ_PAPER_THERMAL_30_Q_SHUNT_N; j++) {
                s->z1[j] = 0;
                s->z2[j] = 0;
            }
            s->connected = c;
            if (s->n_switch < UINT32_MAX) {
                s->n_switch++;
            }
        }
    }
    if (s->connected == 0u) {
        w |= FQ_PAPER_THERMAL_30_Q_SHUNT_STATUS_OFF;   /* scheduled off: status only */
    }

    for (j = 0u; j < FQ_PAPER_THERMAL_30_Q_SHUNT_N; j++) {
        const int64_t x = (int64_t)in->v[j];
        const unsigned int flagged = ((unsigned int)in->valid >> j) & 1u;
        fq_paper_thermal_30_q_q i = 0;
        if ((flagged == 0u) || (x > fq_paper_thermal_30_q_shunt_v_range[j]) || (x < -fq_paper_thermal_30_q_shunt_v_range[j])) {
            /* invalid voltage: zero current on this shunt, its recursion restarted */
            invalid |= (1u << j);
            if (s->run[j] < FQ_PAPER_THERMAL_30_Q_FAULT_AFTER) {
                s->run[j]++;
            }
            if (s->n_invalid < UINT32_MAX) {
                s->n_invalid++;
            }
            s->z1[j] = 0;
            s->z2[j] = 0;
        } else {
            const int32_t *c = (s->connected != 0u) ? fq_paper_thermal_30_q_shunt_q[j] : fq_paper_thermal_30_q_shunt_q_off[j];
            const uint_least8_t *sh = (s->connected != 0u) ? fq_paper_thermal_30_q_shunt_shift[j] : fq_paper_thermal_30_q_shunt_shift_off[j];
            unsigned int at_limit = 0u;
            unsigned int clip = 0u;
            s->run[j] = 0u;
            /* TDF-II; the limited output drives the recursion (anti-windup) */
            i = fq_satf_q(fq_rshift_q(((int64_t)c[0] * x) + ((int64_t)c[1] * (int64_t)s->z1[j]), sh[0]),
                          fq_paper_thermal_30_q_shunt_i_max[j], &at_limit);
            s->z1[j] = fq_satf_q(fq_rshift_q((((int64_t)c[2] * x) + ((int64_t)c[3] * (int64_t)i))
                                             + ((int64_t)c[4] * (int64_t)s->z2[j]), sh[1]), INT32_MAX, &clip);
            s->z2[j] = fq_satf_q(fq_rshift_q(((int64_t)c[5] * x) + ((int64_t)c[6] * (int64_t)i), sh[2]), INT32_MAX, &clip);
            if (at_limit != 0u) {
                w |= FQ_PAPER_THERMAL_30_Q_SHUNT_STATUS_LIMIT;
            }
            if (clip != 0u) {
                w |= FQ_PAPER_THERMAL_30_Q_SHUNT_FAULT_STATE_SAT;
            }
        }
        if (s->run[j] >= FQ_PAPER_THERMAL_30_Q_FAULT_AFTER) {
            w |= (1u << j);
        }
        out->i[j] = i;
    }
    s->fault = (uint_least16_t)w;
    s->latched = (uint_least16_t)(s->latched | (w & FQ_PAPER_THERMAL_30_Q_SHUNT_FAULT_MASK));
    out->fault = s->fault;
    out->invalid = (uint_least16_t)invalid;
    out->n_invalid = s->n_invalid;
}
