/*
 * controller.h - active flutter suppression: discrete LQR on the Kalman current estimate,
 * 32-bit fixed point (integer arithmetic only: for processors without a floating-point unit).
 *
 * case:              paper-single
 * design.json:       sha256 4b7f845ecee05e8223b0ee191007ae6b4f6969306b6aa7394a1128ceb5773515
 * design generator:  flutterquell 0.1.0 (design.json generator.version)
 * code generator:    flutterquell codegen 0.1.0
 * numeric type:      fixed (32-bit Q-format data, 64-bit accumulators; fq_paper_single_q)
 * Generated file: do not edit; regenerate with `flutterquell codegen DIR --type fixed --prefix fq_paper_single` (formats from signal_ranges.json).
 *
 * One call of fq_paper_single_step per sample period (0.0001 s, 10000 Hz):
 *   1. read the sensors and subtract their linearisation values (y_offset),
 *   2. correct:  xh = xp + M (y - C xp - D u_prev),
 *   3. command:  u = -K xh, each entry saturated to +-u_max (1),
 *   4. predict:  xp = A xh + B u;
 * outputs u (normalised, V / V_max per patch) and the patch voltages u * V_max (volts).
 * Basis: 19 modes (1,1), (2,1), (1,2), (2,2), (3,1), (1,3), (3,2), (3,2), (4,1), (1,4), (3,3), (4,2), (2,4), (5,1), (4,3), (1,5), (3,4), (5,2), (2,5); state [q, dq/dt], 38 entries.
 *
 * Number format: every input, output and state entry is a fq_paper_single_q holding
 * value = raw * 2^-f, with f the entry's fraction bits (the _FRAC macros below; full scale
 * +-2^(31 - f) in the signal's unit). Products are summed exactly in 64 bits; each result is
 * rounded half away from zero and saturated to +-(2^31 - 1) (the command to +-u_max).
 * Fraction bits were chosen from the signal ranges of the SIL scenarios and the test
 * vectors (signal_ranges.json) with headroom 4.
 * The reading FQ_PAPER_SINGLE_Q_INVALID (INT32_MIN: the converter's invalid / out-of-range code)
 * takes the place of a non-finite value: u = 0, the fault flag is set (latched until reset)
 * and the estimate restarts from zero, as design.control_law.ActiveLaw does for NaN.
 *
 * All state is in fq_paper_single_state (no dynamic memory, no mutable globals, no recursion).
 * Not re-entrant for one state object; independent state objects may be stepped concurrently.
 */
#ifndef FQ_PAPER_SINGLE_CONTROLLER_H
#define FQ_PAPER_SINGLE_CONTROLLER_H

#include <stdint.h>

/* A fixed-point sample: value = raw * 2^-f (f: the signal's fraction bits). */
typedef int32_t fq_paper_single_q;

/* The invalid-reading code (never produced by the law itself). */
#define FQ_PAPER_SINGLE_Q_INVALID (INT32_MIN)

/* Sizes. */
#define FQ_PAPER_SINGLE_NX (38u) /* estimator states (2 x 19 modes) */
#define FQ_PAPER_SINGLE_NY (2u) /* sensors */
#define FQ_PAPER_SINGLE_NU (1u) /* patches (commands) */

/* Sample period of the law, seconds (a compile-time constant; the law itself uses no floats). */
#define FQ_PAPER_SINGLE_SAMPLE_PERIOD_S (1.0000000000000000e-04)

/* Index of each sensor in fq_paper_single_inputs.y, and its fraction bits. */
#define FQ_PAPER_SINGLE_Y_W_RESPONSE (0u) /* displacement [m] at x = 0.225 m, y = 0.15 m */
#define FQ_PAPER_SINGLE_Y_W_RESPONSE_FRAC (38) /* fraction bits: full scale +-0.0078125 m, LSB 3.64e-12 m */
#define FQ_PAPER_SINGLE_Y_W_AUX (1u) /* displacement [m] at x = 0.09 m, y = 0.12 m */
#define FQ_PAPER_SINGLE_Y_W_AUX_FRAC (39) /* fraction bits: full scale +-0.00390625 m, LSB 1.82e-12 m */

/* Index of each patch in fq_paper_single_outputs.u and .volts, and their fraction bits. */
#define FQ_PAPER_SINGLE_U_P1 (0u) /* patch p1: V_max = 250 V */
#define FQ_PAPER_SINGLE_U_P1_FRAC (30) /* fraction bits of u: LSB 9.31e-10 */
#define FQ_PAPER_SINGLE_VOLTS_P1_FRAC (23) /* fraction bits of volts: LSB 1.19e-07 V */

/* Sensor readings of one sample: y[i] = round(reading * 2^FQ_PAPER_SINGLE_Y_<NAME>_FRAC), raw (y_offset is subtracted inside). */
typedef struct {
    fq_paper_single_q y[FQ_PAPER_SINGLE_NY];
} fq_paper_single_inputs;

/* Commands of one sample. */
typedef struct {
    fq_paper_single_q u[FQ_PAPER_SINGLE_NU];     /* normalised command V / V_max, * 2^FQ_PAPER_SINGLE_U_<NAME>_FRAC, within +-u_max */
    fq_paper_single_q volts[FQ_PAPER_SINGLE_NU]; /* patch voltage u * V_max, volts * 2^FQ_PAPER_SINGLE_VOLTS_<NAME>_FRAC */
    uint8_t fault;          /* 1 once an invalid reading was seen (latched until reset) */
    uint8_t input_fault;    /* 1 when this sample's readings were not all valid */
} fq_paper_single_outputs;

/* Everything the law remembers between samples (fixed point, formats in signal_ranges.json / manifest.json). */
typedef struct {
    fq_paper_single_q xp[FQ_PAPER_SINGLE_NX];     /* predicted state for the next sample */
    fq_paper_single_q u_prev[FQ_PAPER_SINGLE_NU]; /* command of the last sample (held, seen through D) */
    uint8_t fault;          /* latched fault flag */
} fq_paper_single_state;

/* Start-up: zero estimate, zero held command, fault cleared. Call once before the first step. */
void fq_paper_single_init(fq_paper_single_state *s);

/* Restart at run time (same effect as init: estimate and held command zeroed, fault cleared). */
void fq_paper_single_reset(fq_paper_single_state *s);

/* One sample: readings in, commands out (all pointers valid and distinct). */
void fq_paper_single_step(fq_paper_single_state *s, const fq_paper_single_inputs *in, fq_paper_single_outputs *out);

#endif /* FQ_PAPER_SINGLE_CONTROLLER_H */
