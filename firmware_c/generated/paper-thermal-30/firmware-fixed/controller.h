/*
 * controller.h - active flutter suppression: discrete LQR on the Kalman current estimate,
 * 32-bit fixed point (integer arithmetic only: for processors without a floating-point unit).
 *
 * case:              paper-thermal-30
 * design.json:       sha256 a085cbeea325910afd1c32693d63586e8048a54649bbe778a13e6741d3413d10
 * design generator:  flutterquell 0.1.0 (design.json generator.version)
 * code generator:    flutterquell codegen 0.1.0
 * numeric type:      fixed (32-bit Q-format data, 64-bit accumulators; fq_paper_thermal_30_q)
 * Generated file: do not edit; regenerate with `flutterquell codegen DIR --type fixed --prefix fq_paper_thermal_30` (formats from signal_ranges.json).
 *
 * One call of fq_paper_thermal_30_step per sample period (0.0001 s, 10000 Hz):
 *   1. read the sensors and subtract their linearisation values (y_offset),
 *   2. correct:  xh = xp + M (y - C xp - D u_prev),
 *   3. command:  u = -K xh, each entry saturated to +-u_max (1),
 *   4. predict:  xp = A xh + B u;
 * outputs u (normalised, V / V_max per patch) and the patch voltages u * V_max (volts).
 * Basis: 14 modes (1,1), (2,1), (1,2), (2,2), (3,1), (1,3), (2,3), (3,2), (1,4), (4,1), (3,3), (2,4), (4,2), (5,1); state [q, dq/dt], 28 entries.
 *
 * Number format: every input, output and state entry is a fq_paper_thermal_30_q holding
 * value = raw * 2^-f, with f the entry's fraction bits (the _FRAC macros below; full scale
 * +-2^(31 - f) in the signal's unit). Products are summed exactly in 64 bits; each result is
 * rounded half away from zero and saturated to +-(2^31 - 1) (the command to +-u_max).
 * Fraction bits were chosen from the signal ranges of the SIL scenarios and the test
 * vectors (signal_ranges.json) with headroom 4.
 * The reading FQ_PAPER_THERMAL_30_Q_INVALID (INT32_MIN: the converter's invalid / out-of-range code)
 * takes the place of a non-finite value: u = 0, the fault flag is set (latched until reset)
 * and the estimate restarts from zero, as design.control_law.ActiveLaw does for NaN.
 *
 * All state is in fq_paper_thermal_30_state (no dynamic memory, no mutable globals, no recursion).
 * Not re-entrant for one state object; independent state objects may be stepped concurrently.
 */
#ifndef FQ_PAPER_THERMAL_30_CONTROLLER_H
#define FQ_PAPER_THERMAL_30_CONTROLLER_H

#include <stdint.h>

/* A fixed-point sample: value = raw * 2^-f (f: the signal's fraction bits). */
typedef int32_t fq_paper_thermal_30_q;

/* The invalid-reading code (never produced by the law itself). */
#define FQ_PAPER_THERMAL_30_Q_INVALID (INT32_MIN)

/* Sizes. */
#define FQ_PAPER_THERMAL_30_NX (28u) /* estimator states (2 x 14 modes) */
#define FQ_PAPER_THERMAL_30_NY (2u) /* sensors */
#define FQ_PAPER_THERMAL_30_NU (2u) /* patches (commands) */

/* Sample period of the law, seconds (a compile-time constant; the law itself uses no floats). */
#define FQ_PAPER_THERMAL_30_SAMPLE_PERIOD_S (1.0000000000000000e-04)

/* Index of each sensor in fq_paper_thermal_30_inputs.y, and its fraction bits. */
#define FQ_PAPER_THERMAL_30_Y_W_RESPONSE (0u) /* displacement [m] at x = 0.225 m, y = 0.15 m */
#define FQ_PAPER_THERMAL_30_Y_W_RESPONSE_FRAC (38) /* fraction bits: full scale +-0.0078125 m, LSB 3.64e-12 m */
#define FQ_PAPER_THERMAL_30_Y_W_AUX (1u) /* displacement [m] at x = 0.09 m, y = 0.12 m */
#define FQ_PAPER_THERMAL_30_Y_W_AUX_FRAC (38) /* fraction bits: full scale +-0.0078125 m, LSB 3.64e-12 m */

/* Index of each patch in fq_paper_thermal_30_outputs.u and .volts, and their fraction bits. */
#define FQ_PAPER_THERMAL_30_U_P11 (0u) /* patch p11: V_max = 250 V */
#define FQ_PAPER_THERMAL_30_U_P11_FRAC (30) /* fraction bits of u: LSB 9.31e-10 */
#define FQ_PAPER_THERMAL_30_VOLTS_P11_FRAC (23) /* fraction bits of volts: LSB 1.19e-07 V */
#define FQ_PAPER_THERMAL_30_U_P21 (1u) /* patch p21: V_max = 250 V */
#define FQ_PAPER_THERMAL_30_U_P21_FRAC (30) /* fraction bits of u: LSB 9.31e-10 */
#define FQ_PAPER_THERMAL_30_VOLTS_P21_FRAC (23) /* fraction bits of volts: LSB 1.19e-07 V */

/* Sensor readings of one sample: y[i] = round(reading * 2^FQ_PAPER_THERMAL_30_Y_<NAME>_FRAC), raw (y_offset is subtracted inside). */
typedef struct {
    fq_paper_thermal_30_q y[FQ_PAPER_THERMAL_30_NY];
} fq_paper_thermal_30_inputs;

/* Commands of one sample. */
typedef struct {
    fq_paper_thermal_30_q u[FQ_PAPER_THERMAL_30_NU];     /* normalised command V / V_max, * 2^FQ_PAPER_THERMAL_30_U_<NAME>_FRAC, within +-u_max */
    fq_paper_thermal_30_q volts[FQ_PAPER_THERMAL_30_NU]; /* patch voltage u * V_max, volts * 2^FQ_PAPER_THERMAL_30_VOLTS_<NAME>_FRAC */
    uint8_t fault;          /* 1 once an invalid reading was seen (latched until reset) */
    uint8_t input_fault;    /* 1 when this sample's readings were not all valid */
} fq_paper_thermal_30_outputs;

/* Everything the law remembers between samples (fixed point, formats in signal_ranges.json / manifest.json). */
typedef struct {
    fq_paper_thermal_30_q xp[FQ_PAPER_THERMAL_30_NX];     /* predicted state for the next sample */
    fq_paper_thermal_30_q u_prev[FQ_PAPER_THERMAL_30_NU]; /* command of the last sample (held, seen through D) */
    uint8_t fault;          /* latched fault flag */
} fq_paper_thermal_30_state;

/* Start-up: zero estimate, zero held command, fault cleared. Call once before the first step. */
void fq_paper_thermal_30_init(fq_paper_thermal_30_state *s);

/* Restart at run time (same effect as init: estimate and held command zeroed, fault cleared). */
void fq_paper_thermal_30_reset(fq_paper_thermal_30_state *s);

/* One sample: readings in, commands out (all pointers valid and distinct). */
void fq_paper_thermal_30_step(fq_paper_thermal_30_state *s, const fq_paper_thermal_30_inputs *in, fq_paper_thermal_30_outputs *out);

#endif /* FQ_PAPER_THERMAL_30_CONTROLLER_H */
