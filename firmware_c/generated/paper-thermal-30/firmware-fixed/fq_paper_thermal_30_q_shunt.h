/*
 * fq_paper_thermal_30_q_shunt.h - synthetic-inductor shunts: the admittance I = -V / (R + s L) per patch.
 *
 * case:              paper-thermal-30
 * design.json:       sha256 41df2ac9d38a3263bca44a7d91487458933a5f38d13beb81ab01c1c4cbdaf54b
 * design generator:  flutterquell 0.1.0 (design.json generator.version)
 * code generator:    flutterquell codegen 0.1.0
 * numeric type:      fixed (32-bit Q-format data, 64-bit accumulators; fq_paper_thermal_30_q_q)
 * Generated file: do not edit; regenerate with `flutterquell codegen DIR --type fixed --prefix fq_paper_thermal_30_q` (formats from signal_ranges.json).
 *
 * Input: the patch voltage V (volts) sampled every 5e-05 s; output: the current
 * command I (amperes) into the patch (I = dQ/dt) for a voltage-controlled current source.
 * Discretisation: Tustin with pre-warping at each shunt's electrical frequency
 * (design.json shunts[j].electrical_frequency_hz), one biquad per shunt in transposed direct
 * form II (first-order admittance times a half-sample lead: a2 = 0). Each output is limited to
 * +-current_limit_A; anti-windup: the recursion is updated with the limited current, so the
 * state follows the current actually driven (a current-limited inductor).
 * Fixed point: voltage and current as raw = round(value * 2^f) with the per-shunt fraction bits
 * below (full scale +-2^(31 - f)); rounding half away from zero, saturation to +-(2^31 - 1).
 * Validity is out of band (in.valid); every code, INT32_MIN included, is an ordinary reading.
 * Each shunt is on its own: an invalid voltage (NaN, +-Inf, or beyond the shunt's range) gives
 * zero current on that shunt and restarts its recursion; FQ_PAPER_THERMAL_30_Q_FAULT_AFTER consecutive invalid
 * samples set its fault bit; a non-finite current or state does the same and sets
 * FQ_PAPER_THERMAL_30_Q_SHUNT_FAULT_NONFINITE.
 *
 * Fault status word (fq_paper_thermal_30_q_shunt_outputs.fault, uint_least16_t; 0 = nominal):
 *   bit j   FQ_PAPER_THERMAL_30_Q_SHUNT_FAULT_CHANNEL(j): shunt j invalid for FQ_PAPER_THERMAL_30_Q_FAULT_AFTER consecutive samples
 *   0x1000u FQ_PAPER_THERMAL_30_Q_SHUNT_FAULT_NONFINITE   0x2000u FQ_PAPER_THERMAL_30_Q_SHUNT_FAULT_STATE_SAT (fixed point)
 *   0x4000u FQ_PAPER_THERMAL_30_Q_SHUNT_STATUS_LIMIT: a current at its limit (status, not in the fault mask)
 *   0x8000u FQ_PAPER_THERMAL_30_Q_SHUNT_STATUS_OFF: the R-L law is scheduled off (status, not in the fault mask)
 *
 * Scheduled connection (design.json passive.schedule): fq_paper_thermal_30_q_shunt_set_schedule gives the
 * controller's scheduling inputs (dynamic pressure lambda, temperature amplitude K, validity
 * flags); the next step decides. On a 25 x 9 grid of the envelope box (lambda
 * 125..500, T 0..45 K) the R-L law is connected in the cells where the design shows it
 * harmless and useful. It connects when the four points (lambda +- h_lambda, T +- h_T) (clamped to
 * the box) all lie in such cells, and disconnects when none does (hysteresis); outside the box
 * or with an invalid input it is off. Disconnected, every shunt runs the off law
 * I/V = -(C_s/Ts) (2 - z^-1) / (1 - z^-1), which drains the charge the strain brings each sample
 * (the short-circuited, uncontrolled patch at structural frequencies); a change restarts
 * every recursion (the first current is b0 v, limited: no step beyond the limit).
 *
 * All state is in fq_paper_thermal_30_q_shunt_state (no dynamic memory, no mutable globals, no recursion).
 */
#ifndef FQ_PAPER_THERMAL_30_Q_SHUNT_H
#define FQ_PAPER_THERMAL_30_Q_SHUNT_H

#include <stdint.h>
#include "fq_paper_thermal_30_q_controller.h" /* fq_paper_thermal_30_q_q, FQ_PAPER_THERMAL_30_Q_FAULT_AFTER, section macros */

#ifdef __cplusplus
extern "C" {
#endif

#define FQ_PAPER_THERMAL_30_Q_SHUNT_N (2u) /* shunts */

/* Sample period of the shunt law, seconds. */
#define FQ_PAPER_THERMAL_30_Q_SHUNT_SAMPLE_PERIOD_S (5.0000000000000002e-05)

/* Index of each shunt in the v / i arrays. */
#define FQ_PAPER_THERMAL_30_Q_SHUNT_P11 (0u) /* patch p11: R = 12882.1697 ohm, L = 19.5784499 H, f_e = 77.3110984 Hz, limit 0.0156129 A */
#define FQ_PAPER_THERMAL_30_Q_SHUNT_P11_V_FRAC (18) /* voltage fraction bits: full scale +-8192 V */
#define FQ_PAPER_THERMAL_30_Q_SHUNT_P11_I_FRAC (37) /* current fraction bits: LSB 7.28e-12 A */
#define FQ_PAPER_THERMAL_30_Q_SHUNT_P21 (1u) /* patch p21: R = 510.227696 ohm, L = 11.9148374 H, f_e = 99.9518049 Hz, limit 0.033333 A */
#define FQ_PAPER_THERMAL_30_Q_SHUNT_P21_V_FRAC (18) /* voltage fraction bits: full scale +-8192 V */
#define FQ_PAPER_THERMAL_30_Q_SHUNT_P21_I_FRAC (35) /* current fraction bits: LSB 2.91e-11 A */

#define FQ_PAPER_THERMAL_30_Q_SHUNT_FAULT_CHANNEL(j) ((uint_least16_t)(1u << (j)))
#define FQ_PAPER_THERMAL_30_Q_SHUNT_FAULT_NONFINITE (0x1000u)
#define FQ_PAPER_THERMAL_30_Q_SHUNT_FAULT_STATE_SAT (0x2000u)
#define FQ_PAPER_THERMAL_30_Q_SHUNT_STATUS_LIMIT (0x4000u)
#define FQ_PAPER_THERMAL_30_Q_SHUNT_STATUS_OFF (0x8000u)
#define FQ_PAPER_THERMAL_30_Q_SHUNT_FAULT_MASK (0x3FFFu)

typedef struct {
    fq_paper_thermal_30_q_q v[FQ_PAPER_THERMAL_30_Q_SHUNT_N]; /* patch voltages, FQ_PAPER_THERMAL_30_Q_SHUNT_<name>_V_FRAC fraction bits */
    uint_least16_t valid;    /* bit j: v[j] is a valid conversion (any code, INT32_MIN included) */
} fq_paper_thermal_30_q_shunt_inputs;

typedef struct {
    fq_paper_thermal_30_q_q i[FQ_PAPER_THERMAL_30_Q_SHUNT_N]; /* current commands into the patches, FQ_PAPER_THERMAL_30_Q_SHUNT_<name>_I_FRAC fraction bits, within +-limit */
    uint_least16_t fault;    /* fault status word of this sample, 0 = nominal */
    uint_least16_t invalid;  /* bit j: voltage j invalid this sample */
    uint32_t n_invalid;      /* invalid voltages since reset (saturates) */
} fq_paper_thermal_30_q_shunt_outputs;

typedef struct {
    fq_paper_thermal_30_q_q z1[FQ_PAPER_THERMAL_30_Q_SHUNT_N]; /* TDF-II state 1 of each biquad */
    fq_paper_thermal_30_q_q z2[FQ_PAPER_THERMAL_30_Q_SHUNT_N]; /* TDF-II state 2 of each biquad */
    uint_least16_t run[FQ_PAPER_THERMAL_30_Q_SHUNT_N]; /* consecutive invalid samples per shunt (<= FAULT_AFTER) */
    uint_least16_t fault;    /* fault word of the last step */
    uint_least16_t latched;  /* OR of the fault bits since reset */
    uint32_t n_invalid;      /* invalid voltages since reset */
    fq_paper_thermal_30_q_q sched_in[2];     /* scheduling inputs: lambda, temperature (K) */
    uint_least16_t sched_valid;   /* bit 0: lambda valid, bit 1: temperature valid */
    uint_least16_t sched_pending; /* new scheduling inputs for the next step */
    uint_least16_t connected;     /* 1: the R-L law runs; 0: the off law (SHUNT_STATUS_OFF) */
    uint32_t n_switch;       /* connection changes since init (saturates) */
} fq_paper_thermal_30_q_shunt_state;

/* Start-up: zero recursions, faults cleared. Call once before the first step. */
void fq_paper_thermal_30_q_shunt_init(fq_paper_thermal_30_q_shunt_state *s);

/* Restart at run time (same effect as init). */
void fq_paper_thermal_30_q_shunt_reset(fq_paper_thermal_30_q_shunt_state *s);

/* The scheduling inputs (lambda, temperature K, each with a validity flag), as the controller's;
   the next step connects or disconnects the R-L law (see the header). */
void fq_paper_thermal_30_q_shunt_set_schedule(fq_paper_thermal_30_q_shunt_state *s, fq_paper_thermal_30_q_q lambda, unsigned int lambda_valid,
                                     fq_paper_thermal_30_q_q temperature_K, unsigned int temperature_valid);

/* One sample: patch voltages in, current commands out (all pointers valid and distinct). */
void fq_paper_thermal_30_q_shunt_step(fq_paper_thermal_30_q_shunt_state *s, const fq_paper_thermal_30_q_shunt_inputs *in,
                             fq_paper_thermal_30_q_shunt_outputs *out);

#ifdef __cplusplus
}
#endif

#endif /* FQ_PAPER_THERMAL_30_Q_SHUNT_H */
