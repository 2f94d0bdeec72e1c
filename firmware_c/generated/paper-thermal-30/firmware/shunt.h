/*
 * shunt.h - synthetic-inductor shunts: the admittance I = -V / (R + s L) per patch.
 *
 * case:              paper-thermal-30
 * design.json:       sha256 a085cbeea325910afd1c32693d63586e8048a54649bbe778a13e6741d3413d10
 * design generator:  flutterquell 0.1.0 (design.json generator.version)
 * code generator:    flutterquell codegen 0.1.0
 * numeric type:      double (fq_paper_thermal_30_real)
 * Generated file: do not edit; regenerate with `flutterquell codegen DIR --type double --prefix fq_paper_thermal_30`.
 *
 * Input: the patch voltage V (volts) sampled every 5e-05 s; output: the current
 * command I (amperes) into the patch (I = dQ/dt) for a voltage-controlled current source.
 * Discretisation: Tustin with pre-warping at each shunt's electrical frequency
 * (design.json shunts[j].electrical_frequency_hz), one biquad per shunt in transposed direct
 * form II (first-order admittance times a half-sample lead: a2 = 0). Each output is limited to
 * +-current_limit_A; anti-windup: the recursion is updated with the limited current, so the
 * state follows the current actually driven (a current-limited inductor).
 * A non-finite voltage gives zero current on every shunt, sets the fault flag (latched until
 * reset) and restarts every recursion from zero.
 *
 * All state is in fq_paper_thermal_30_shunt_state (no dynamic memory, no mutable globals, no recursion).
 */
#ifndef FQ_PAPER_THERMAL_30_SHUNT_H
#define FQ_PAPER_THERMAL_30_SHUNT_H

#include <stdint.h>
#include "controller.h" /* fq_paper_thermal_30_real */

#define FQ_PAPER_THERMAL_30_SHUNT_N (2u) /* shunts */

/* Sample period of the shunt law, seconds. */
#define FQ_PAPER_THERMAL_30_SHUNT_SAMPLE_PERIOD_S (5.0000000000000002e-05)

/* Index of each shunt in the v / i arrays. */
#define FQ_PAPER_THERMAL_30_SHUNT_P11 (0u) /* patch p11: R = 6703.64579 ohm, L = 5.97370505 H, f_e = 139.961668 Hz, limit 0.0293537 A */
#define FQ_PAPER_THERMAL_30_SHUNT_P21 (1u) /* patch p21: R = 608.655255 ohm, L = 12.9163564 H, f_e = 95.9985537 Hz, limit 0.0319915 A */

typedef struct {
    fq_paper_thermal_30_real v[FQ_PAPER_THERMAL_30_SHUNT_N]; /* patch voltages, volts */
} fq_paper_thermal_30_shunt_inputs;

typedef struct {
    fq_paper_thermal_30_real i[FQ_PAPER_THERMAL_30_SHUNT_N]; /* current commands into the patches, amperes, within +-limit */
    uint8_t fault;          /* 1 once a non-finite voltage was seen (latched until reset) */
    uint8_t input_fault;    /* 1 when this sample's voltages were not all finite */
} fq_paper_thermal_30_shunt_outputs;

typedef struct {
    fq_paper_thermal_30_real z1[FQ_PAPER_THERMAL_30_SHUNT_N]; /* TDF-II state 1 of each biquad */
    fq_paper_thermal_30_real z2[FQ_PAPER_THERMAL_30_SHUNT_N]; /* TDF-II state 2 of each biquad */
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
