/*
 * controller.h - active flutter suppression: discrete LQR on the Kalman current estimate.
 *
 * case:              paper-thermal-30
 * design.json:       sha256 a085cbeea325910afd1c32693d63586e8048a54649bbe778a13e6741d3413d10
 * design generator:  flutterquell 0.1.0 (design.json generator.version)
 * code generator:    flutterquell codegen 0.1.0
 * numeric type:      double (fq_paper_thermal_30_real)
 * Generated file: do not edit; regenerate with `flutterquell codegen DIR --type double --prefix fq_paper_thermal_30`.
 *
 * One call of fq_paper_thermal_30_step per sample period (0.0001 s, 10000 Hz):
 *   1. read the sensors and subtract their linearisation values (y_offset),
 *   2. correct:  xh = xp + M (y - C xp - D u_prev),
 *   3. command:  u = -K xh, each entry saturated to +-u_max (1),
 *   4. predict:  xp = A xh + B u;
 * outputs u (normalised, V / V_max per patch) and the patch voltages u * V_max (volts).
 * A non-finite reading gives u = 0, sets the fault flag (latched until reset) and restarts
 * the estimate from zero, as design.control_law.ActiveLaw does.
 * Basis: 14 modes (1,1), (2,1), (1,2), (2,2), (3,1), (1,3), (2,3), (3,2), (1,4), (4,1), (3,3), (2,4), (4,2), (5,1); state [q, dq/dt], 28 entries.
 *
 * All state is in fq_paper_thermal_30_state (no dynamic memory, no mutable globals, no recursion).
 * Not re-entrant for one state object; independent state objects may be stepped concurrently.
 */
#ifndef FQ_PAPER_THERMAL_30_CONTROLLER_H
#define FQ_PAPER_THERMAL_30_CONTROLLER_H

#include <stdint.h>

/* Numeric type of every signal and coefficient of this module. */
typedef double fq_paper_thermal_30_real;

/* Sizes. */
#define FQ_PAPER_THERMAL_30_NX (28u) /* estimator states (2 x 14 modes) */
#define FQ_PAPER_THERMAL_30_NY (2u) /* sensors */
#define FQ_PAPER_THERMAL_30_NU (2u) /* patches (commands) */

/* Sample period of the law, seconds. */
#define FQ_PAPER_THERMAL_30_SAMPLE_PERIOD_S (1.0000000000000000e-04)

/* Index of each sensor in fq_paper_thermal_30_inputs.y. */
#define FQ_PAPER_THERMAL_30_Y_W_RESPONSE (0u) /* displacement [m] at x = 0.225 m, y = 0.15 m */
#define FQ_PAPER_THERMAL_30_Y_W_AUX (1u) /* displacement [m] at x = 0.09 m, y = 0.12 m */

/* Index of each patch in fq_paper_thermal_30_outputs.u and .volts. */
#define FQ_PAPER_THERMAL_30_U_P11 (0u) /* patch p11: V_max = 250 V */
#define FQ_PAPER_THERMAL_30_U_P21 (1u) /* patch p21: V_max = 250 V */

/* Sensor readings of one sample, in the sensors' units (raw: y_offset is subtracted inside). */
typedef struct {
    fq_paper_thermal_30_real y[FQ_PAPER_THERMAL_30_NY];
} fq_paper_thermal_30_inputs;

/* Commands of one sample. */
typedef struct {
    fq_paper_thermal_30_real u[FQ_PAPER_THERMAL_30_NU];     /* normalised command V / V_max, within +-u_max */
    fq_paper_thermal_30_real volts[FQ_PAPER_THERMAL_30_NU]; /* patch voltage u * V_max, volts */
    uint8_t fault;          /* 1 once a non-finite reading was seen (latched until reset) */
    uint8_t input_fault;    /* 1 when this sample's readings were not all finite */
} fq_paper_thermal_30_outputs;

/* Everything the law remembers between samples. */
typedef struct {
    fq_paper_thermal_30_real xp[FQ_PAPER_THERMAL_30_NX];     /* predicted state for the next sample */
    fq_paper_thermal_30_real u_prev[FQ_PAPER_THERMAL_30_NU]; /* command of the last sample (held, seen through D) */
    uint8_t fault;          /* latched fault flag */
} fq_paper_thermal_30_state;

/* Start-up: zero estimate, zero held command, fault cleared. Call once before the first step. */
void fq_paper_thermal_30_init(fq_paper_thermal_30_state *s);

/* Restart at run time (same effect as init: estimate and held command zeroed, fault cleared). */
void fq_paper_thermal_30_reset(fq_paper_thermal_30_state *s);

/* One sample: readings in, commands out (all pointers valid and distinct). */
void fq_paper_thermal_30_step(fq_paper_thermal_30_state *s, const fq_paper_thermal_30_inputs *in, fq_paper_thermal_30_outputs *out);

#endif /* FQ_PAPER_THERMAL_30_CONTROLLER_H */
