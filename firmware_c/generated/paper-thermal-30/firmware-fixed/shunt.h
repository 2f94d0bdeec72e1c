/*
 * shunt.h - synthetic-inductor shunts: the admittance I = -V / (R + s L) per patch,
 * 32-bit fixed point with 64-bit accumulators (integer arithmetic only).
 *
 * case:              paper-thermal-30
 * design.json:       sha256 a085cbeea325910afd1c32693d63586e8048a54649bbe778a13e6741d3413d10
 * design generator:  flutterquell 0.1.0 (design.json generator.version)
 * code generator:    flutterquell codegen 0.1.0
 * numeric type:      fixed (32-bit Q-format data, 64-bit accumulators; fq_paper_thermal_30_q)
 * Generated file: do not edit; regenerate with `flutterquell codegen DIR --type fixed --prefix fq_paper_thermal_30` (formats from signal_ranges.json).
 *
 * Input: the patch voltage V sampled every 5e-05 s; output: the current
 * command I into the patch (I = dQ/dt) for a voltage-controlled current source; both as
 * raw = round(value * 2^f) with the per-shunt fraction bits below (full scale +-2^(31 - f)).
 * Discretisation: Tustin with pre-warping at each shunt's electrical frequency, one biquad
 * per shunt in transposed direct form II (first-order admittance times a half-sample lead:
 * a2 = 0). Each output is limited to +-current_limit_A; anti-windup: the recursion is updated
 * with the limited current. Rounding half away from zero, saturation to +-(2^31 - 1).
 * The input FQ_PAPER_THERMAL_30_Q_INVALID (INT32_MIN) takes the place of a non-finite voltage: zero current
 * on every shunt, fault flag set (latched until reset), every recursion restarted.
 *
 * All state is in fq_paper_thermal_30_shunt_state (no dynamic memory, no mutable globals, no recursion).
 */
#ifndef FQ_PAPER_THERMAL_30_SHUNT_H
#define FQ_PAPER_THERMAL_30_SHUNT_H

#include <stdint.h>
#include "controller.h" /* fq_paper_thermal_30_q, FQ_PAPER_THERMAL_30_Q_INVALID */

#define FQ_PAPER_THERMAL_30_SHUNT_N (2u) /* shunts */

/* Sample period of the shunt law, seconds (compile-time constant). */
#define FQ_PAPER_THERMAL_30_SHUNT_SAMPLE_PERIOD_S (5.0000000000000002e-05)

/* Index of each shunt in the v / i arrays, and the fraction bits of its voltage and current. */
#define FQ_PAPER_THERMAL_30_SHUNT_P11 (0u) /* patch p11: R = 6703.64579 ohm, L = 5.97370505 H, f_e = 139.961668 Hz, limit 0.0293537 A */
#define FQ_PAPER_THERMAL_30_SHUNT_P11_V_FRAC (19) /* voltage fraction bits: full scale +-4096 V */
#define FQ_PAPER_THERMAL_30_SHUNT_P11_I_FRAC (36) /* current fraction bits: LSB 1.46e-11 A */
#define FQ_PAPER_THERMAL_30_SHUNT_P21 (1u) /* patch p21: R = 608.655255 ohm, L = 12.9163564 H, f_e = 95.9985537 Hz, limit 0.0319915 A */
#define FQ_PAPER_THERMAL_30_SHUNT_P21_V_FRAC (20) /* voltage fraction bits: full scale +-2048 V */
#define FQ_PAPER_THERMAL_30_SHUNT_P21_I_FRAC (35) /* current fraction bits: LSB 2.91e-11 A */

typedef struct {
    fq_paper_thermal_30_q v[FQ_PAPER_THERMAL_30_SHUNT_N]; /* patch voltages, volts * 2^FQ_PAPER_THERMAL_30_SHUNT_<NAME>_V_FRAC */
} fq_paper_thermal_30_shunt_inputs;

typedef struct {
    fq_paper_thermal_30_q i[FQ_PAPER_THERMAL_30_SHUNT_N]; /* current commands, amperes * 2^FQ_PAPER_THERMAL_30_SHUNT_<NAME>_I_FRAC, within +-limit */
    uint8_t fault;          /* 1 once an invalid voltage was seen (latched until reset) */
    uint8_t input_fault;    /* 1 when this sample's voltages were not all valid */
} fq_paper_thermal_30_shunt_outputs;

typedef struct {
    fq_paper_thermal_30_q z1[FQ_PAPER_THERMAL_30_SHUNT_N]; /* TDF-II state 1 of each biquad */
    fq_paper_thermal_30_q z2[FQ_PAPER_THERMAL_30_SHUNT_N]; /* TDF-II state 2 of each biquad */
    uint8_t fault;          /* latched fault flag */
} fq_paper_thermal_30_shunt_state;

/* Start-up: zero recursions, fault cleared. Call once before the first step. */
void fq_paper_thermal_30_shunt_init(fq_paper_thermal_30_shunt_state *s);

/* Restart at run time (same effect as init). */
void fq_paper_thermal_30_shunt_reset(fq_paper_thermal_30_shunt_state *s);

/* One sample: patch voltages in, current commands out (all pointers valid and distinct). */
void fq_paper_thermal_30_shunt_step(fq_paper_thermal_30_shunt_state *s, const fq_paper_thermal_30_shunt_inputs *in,
                             fq_paper_thermal_30_shunt_outputs *out);

#endif /* FQ_PAPER_THERMAL_30_SHUNT_H */
