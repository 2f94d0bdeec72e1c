/*
 * shunt.h - synthetic-inductor shunts: the admittance I = -V / (R + s L) per patch,
 * 32-bit fixed point with 64-bit accumulators (integer arithmetic only).
 *
 * case:              paper-single
 * design.json:       sha256 4b7f845ecee05e8223b0ee191007ae6b4f6969306b6aa7394a1128ceb5773515
 * design generator:  flutterquell 0.1.0 (design.json generator.version)
 * code generator:    flutterquell codegen 0.1.0
 * numeric type:      fixed (32-bit Q-format data, 64-bit accumulators; fq_paper_single_q)
 * Generated file: do not edit; regenerate with `flutterquell codegen DIR --type fixed --prefix fq_paper_single` (formats from signal_ranges.json).
 *
 * Input: the patch voltage V sampled every 5e-05 s; output: the current
 * command I into the patch (I = dQ/dt) for a voltage-controlled current source; both as
 * raw = round(value * 2^f) with the per-shunt fraction bits below (full scale +-2^(31 - f)).
 * Discretisation: Tustin with pre-warping at each shunt's electrical frequency, one biquad
 * per shunt in transposed direct form II (first-order admittance times a half-sample lead:
 * a2 = 0). Each output is limited to +-current_limit_A; anti-windup: the recursion is updated
 * with the limited current. Rounding half away from zero, saturation to +-(2^31 - 1).
 * The input FQ_PAPER_SINGLE_Q_INVALID (INT32_MIN) takes the place of a non-finite voltage: zero current
 * on every shunt, fault flag set (latched until reset), every recursion restarted.
 *
 * All state is in fq_paper_single_shunt_state (no dynamic memory, no mutable globals, no recursion).
 */
#ifndef FQ_PAPER_SINGLE_SHUNT_H
#define FQ_PAPER_SINGLE_SHUNT_H

#include <stdint.h>
#include "controller.h" /* fq_paper_single_q, FQ_PAPER_SINGLE_Q_INVALID */

#define FQ_PAPER_SINGLE_SHUNT_N (1u) /* shunts */

/* Sample period of the shunt law, seconds (compile-time constant). */
#define FQ_PAPER_SINGLE_SHUNT_SAMPLE_PERIOD_S (5.0000000000000002e-05)

/* Index of each shunt in the v / i arrays, and the fraction bits of its voltage and current. */
#define FQ_PAPER_SINGLE_SHUNT_P1 (0u) /* patch p1: R = 292.578559 ohm, L = 6.01670698 H, f_e = 141.8159 Hz, limit 0.0465619 A */
#define FQ_PAPER_SINGLE_SHUNT_P1_V_FRAC (20) /* voltage fraction bits: full scale +-2048 V */
#define FQ_PAPER_SINGLE_SHUNT_P1_I_FRAC (35) /* current fraction bits: LSB 2.91e-11 A */

typedef struct {
    fq_paper_single_q v[FQ_PAPER_SINGLE_SHUNT_N]; /* patch voltages, volts * 2^FQ_PAPER_SINGLE_SHUNT_<NAME>_V_FRAC */
} fq_paper_single_shunt_inputs;

typedef struct {
    fq_paper_single_q i[FQ_PAPER_SINGLE_SHUNT_N]; /* current commands, amperes * 2^FQ_PAPER_SINGLE_SHUNT_<NAME>_I_FRAC, within +-limit */
    uint8_t fault;          /* 1 once an invalid voltage was seen (latched until reset) */
    uint8_t input_fault;    /* 1 when this sample's voltages were not all valid */
} fq_paper_single_shunt_outputs;

typedef struct {
    fq_paper_single_q z1[FQ_PAPER_SINGLE_SHUNT_N]; /* TDF-II state 1 of each biquad */
    fq_paper_single_q z2[FQ_PAPER_SINGLE_SHUNT_N]; /* TDF-II state 2 of each biquad */
    uint8_t fault;          /* latched fault flag */
} fq_paper_single_shunt_state;

/* Start-up: zero recursions, fault cleared. Call once before the first step. */
void fq_paper_single_shunt_init(fq_paper_single_shunt_state *s);

/* Restart at run time (same effect as init). */
void fq_paper_single_shunt_reset(fq_paper_single_shunt_state *s);

/* One sample: patch voltages in, current commands out (all pointers valid and distinct). */
void fq_paper_single_shunt_step(fq_paper_single_shunt_state *s, const fq_paper_single_shunt_inputs *in,
                             fq_paper_single_shunt_outputs *out);

#endif /* FQ_PAPER_SINGLE_SHUNT_H */
