/*
 * fq_paper_dual_q_controller.h - active flutter suppression: discrete LQR on the Kalman current estimate,
 * 32-bit fixed point (integer arithmetic only: for processors without a floating-point unit).
 *
 * case:              paper-dual
 * design.json:       sha256 be1ed172d710fb06189509d78ebb338f221adb8bf1bf06413c369ec46bc79271
 * design generator:  flutterquell 0.1.0 (design.json generator.version)
 * code generator:    flutterquell codegen 0.1.0
 * numeric type:      fixed (32-bit Q-format data, 64-bit accumulators; fq_paper_dual_q_q)
 * Generated file: do not edit; regenerate with `flutterquell codegen DIR --type fixed --prefix fq_paper_dual_q` (formats from signal_ranges.json).
 *
 * One call of fq_paper_dual_q_step per sample period (0.0001 s, 10000 Hz):
 *   1. read the sensors: reading i is valid when bit i of in.valid is set and |y[i]| is within
 *      its sensor's range (fq_paper_dual_q_y_range, design.json active.observer.sensors[i].range);
 *      subtract their linearisation values (y_offset),
 *   2. correct:  xh = xp + M r, r = y - C xp - D u_prev   (all readings valid; otherwise the
 *      sample is dropped: r = 0, xh = xp, a prediction-only step),
 *   3. command:  u = -K xh, each entry saturated to +-u_max (1),
 *   4. predict:  xp = A xh + B u;
 * outputs u (normalised, V / V_max per patch) and the patch voltages u * V_max (volts).
 * Basis: 14 modes (1,1), (2,1), (1,2), (2,2), (3,1), (1,3), (2,3), (3,2), (4,1), (1,4), (3,3), (2,4), (4,2), (5,1); state [q, dq/dt], 28 entries.
 *
 * Number format: every input, output and state entry is a fq_paper_dual_q_q holding
 * value = raw * 2^-f, with f the entry's fraction bits (the _FRAC macros below; full scale
 * +-2^(31 - f) in the signal's unit). Products are summed exactly in 64 bits; each result is
 * rounded half away from zero and saturated to +-(2^31 - 1) (the command to +-u_max).
 * Fraction bits were chosen from the signal ranges of the SIL scenarios and the test
 * vectors (signal_ranges.json) with headroom 4; the inputs' formats (readings,
 * shunt voltages) also reach at least 2 x their declared range, so a reading
 * beyond its range is representable and flagged invalid, never saturated into range.
 * Validity is out of band (in.valid): every code, INT32_MIN included, is an ordinary reading.
 * Fault policy: a sensor invalid for FQ_PAPER_DUAL_Q_FAULT_AFTER consecutive samples faults the law (zero
 * command, zero estimate while it lasts, so the estimate restarts from zero when valid data
 * returns); a saturated internal signal (d, r, volts; xh, xp, yp, up) sets FQ_PAPER_DUAL_Q_FAULT_STATE_SAT.
 *
 * Timing contract: fq_paper_dual_q_step = fq_paper_dual_q_output + fq_paper_dual_q_update (bit for bit).
 * fq_paper_dual_q_output does the minimum between the ADC sample and the DAC write: validity, the
 * innovation r = (y - y_offset) - yp, the command u = sat(up - KM r) = sat(-K xh) with KM = K M, and
 * volts (12 multiply-adds); the predicted reading yp = C xp + D u and command up = -K xp
 * were precomputed by the previous fq_paper_dual_q_update, which does the correction xh = xp + M r, the
 * prediction, yp and up (1040 multiply-adds) and must finish before the next fq_paper_dual_q_output.
 * Call them in pairs.
 * Memory sections: FQ_PAPER_DUAL_Q_CODE_SECTION (init/reset), FQ_PAPER_DUAL_Q_RAMFUNC (output/update/step),
 * FQ_PAPER_DUAL_Q_DATA_SECTION (tables); empty unless defined on the compiler line.
 *
 * All state is in fq_paper_dual_q_state (no dynamic memory, no mutable globals, no recursion).
 * Not re-entrant for one state object; independent state objects may be stepped concurrently.
 */
#ifndef FQ_PAPER_DUAL_Q_CONTROLLER_H
#define FQ_PAPER_DUAL_Q_CONTROLLER_H

#include <stdint.h>

/* 32-bit data and 64-bit accumulators: the exact-width types must exist (C99 makes them optional). */
#if !defined(INT32_MAX) || !defined(INT64_MAX) || !defined(UINT64_MAX)
#error "flutterquell firmware (fixed): this compiler has no int32_t / int64_t / uint64_t (the 32-bit data and 64-bit accumulators need them)"
#endif

#ifdef __cplusplus
extern "C" {
#endif

/* A fixed-point sample: value = raw * 2^-f (f: the signal's fraction bits). */
typedef int32_t fq_paper_dual_q_q;

/* Sizes. */
#define FQ_PAPER_DUAL_Q_NX (28u) /* estimator states (2 x 14 modes) */
#define FQ_PAPER_DUAL_Q_NY (2u) /* sensors */
#define FQ_PAPER_DUAL_Q_NU (2u) /* patches (commands) */

/* Sample period of the law, seconds (a compile-time constant; the law itself uses no floats). */
#define FQ_PAPER_DUAL_Q_SAMPLE_PERIOD_S (1.0000000000000000e-04)

/* Index of each sensor in fq_paper_dual_q_inputs.y, and its fraction bits. */
#define FQ_PAPER_DUAL_Q_Y_W_RESPONSE (0u) /* displacement [m] at x = 0.225 m, y = 0.15 m, range +-0.01 */
#define FQ_PAPER_DUAL_Q_Y_W_RESPONSE_FRAC (36) /* fraction bits: full scale +-0.03125 m, LSB 1.46e-11 m */
#define FQ_PAPER_DUAL_Q_Y_W_AUX (1u) /* displacement [m] at x = 0.09 m, y = 0.12 m, range +-0.01 */
#define FQ_PAPER_DUAL_Q_Y_W_AUX_FRAC (36) /* fraction bits: full scale +-0.03125 m, LSB 1.46e-11 m */

/* Index of each patch in fq_paper_dual_q_outputs.u and .volts, and their fraction bits. */
#define FQ_PAPER_DUAL_Q_U_P11 (0u) /* patch p11: V_max = 250 V */
#define FQ_PAPER_DUAL_Q_U_P11_FRAC (30) /* fraction bits of u: LSB 9.31e-10 */
#define FQ_PAPER_DUAL_Q_VOLTS_P11_FRAC (23) /* fraction bits of volts: LSB 1.19e-07 V */
#define FQ_PAPER_DUAL_Q_U_P21 (1u) /* patch p21: V_max = 250 V */
#define FQ_PAPER_DUAL_Q_U_P21_FRAC (30) /* fraction bits of u: LSB 9.31e-10 */
#define FQ_PAPER_DUAL_Q_VOLTS_P21_FRAC (23) /* fraction bits of volts: LSB 1.19e-07 V */

/*
 * Fault status word (fq_paper_dual_q_outputs.fault, uint_least16_t; 0 = nominal, no fault):
 *   bit i (i < FQ_PAPER_DUAL_Q_NY)   FQ_PAPER_DUAL_Q_FAULT_SENSOR(i): sensor i invalid for FQ_PAPER_DUAL_Q_FAULT_AFTER or more
 *                       consecutive samples: zero command, estimate held at zero
 *   bit 12 0x1000u      FQ_PAPER_DUAL_Q_FAULT_NONFINITE: the command or the state was not finite: zero
 *                       command, estimator reset
 *   bit 13 0x2000u      FQ_PAPER_DUAL_Q_FAULT_STATE_SAT: an internal signal was saturated (fixed point)
 *   bit 14 0x4000u      FQ_PAPER_DUAL_Q_STATUS_CMD_SAT: a command is at its limit +-u_max (status, the law
 *                       runs on; not in FQ_PAPER_DUAL_Q_FAULT_MASK)
 *   bit 15 0x8000u      FQ_PAPER_DUAL_Q_STATUS_SCHEDULE: a scheduling input is clipped to the grid or
 *                       invalid (out.schedule says which; status, not in FQ_PAPER_DUAL_Q_FAULT_MASK)
 * A single invalid reading (NaN, +-Inf or outside its range) only drops that sample (bit i of
 * .invalid, counted in .n_invalid); fq_paper_dual_q_state.latched keeps the OR of the fault bits
 * since reset.
 */
#define FQ_PAPER_DUAL_Q_FAULT_AFTER (10u)
#define FQ_PAPER_DUAL_Q_FAULT_SENSOR(i) ((uint_least16_t)(1u << (i)))
#define FQ_PAPER_DUAL_Q_FAULT_NONFINITE (0x1000u)
#define FQ_PAPER_DUAL_Q_FAULT_STATE_SAT (0x2000u)
#define FQ_PAPER_DUAL_Q_STATUS_CMD_SAT (0x4000u)
#define FQ_PAPER_DUAL_Q_STATUS_SCHEDULE (0x8000u)
#define FQ_PAPER_DUAL_Q_FAULT_MASK (0x3FFFu)
#define FQ_PAPER_DUAL_Q_FAULT_HALT (0x1FFFu) /* the bits that stop the law (sensor faults, non-finite) */

/* Memory-section hooks (empty by default; e.g. -DFQ_PAPER_DUAL_Q_RAMFUNC='__attribute__((section(".ramfunc")))'). */
#ifndef FQ_PAPER_DUAL_Q_CODE_SECTION
#define FQ_PAPER_DUAL_Q_CODE_SECTION FQ_CODE_SECTION
#endif
#ifndef FQ_PAPER_DUAL_Q_RAMFUNC
#define FQ_PAPER_DUAL_Q_RAMFUNC FQ_RAMFUNC
#endif
#ifndef FQ_PAPER_DUAL_Q_DATA_SECTION
#define FQ_PAPER_DUAL_Q_DATA_SECTION FQ_DATA_SECTION
#endif

/*
 * Scheduling inputs (gain-scheduled law, design.json schedule): call
 *   fq_paper_dual_q_set_schedule(s, lambda, lambda_valid, temperature_K, temperature_valid)
 * whenever the operating point is known (any rate up to once per sample). The inputs are
 *   lambda:        non-dimensional dynamic pressure of piston theory,
 *                  lambda = 2 q a^3 / (beta D110), q the dynamic pressure (Pa), beta = sqrt(M^2 - 1),
 *                  a = 0.3 m the panel length along the flow, D110 the laminate's
 *                  bending stiffness (N m); design.json holds neither the Mach number nor D110,
 *                  so this firmware takes lambda only (convert q on the caller's side);
 *   temperature_K: amplitude of the panel's sine temperature field, K above the
 *                  stress-free temperature (the case's [thermal] amplitude convention);
 * each with a validity flag (non-zero: valid). Range (the grid): lambda 200 .. 800,
 * temperature 0 .. 31.9312099 K (real value; the input is x * 2^FRAC).
 * Grid: 5 x 5 points, lambda = 200, 350, 500, 650, 800;
 * temperature_K = 0, 7.98280248, 15.965605, 23.9484074, 31.9312099.
 * The next update (or reset) blends the four surrounding grid points' tables bilinearly into
 * the law's working tables (in the state); the output half then runs on them with the same
 * multiply-adds as a fixed-gain law. Inputs given before the update of sample k are used from
 * the output of sample k+1. Outside the grid an input is clipped to the nearest edge (never
 * extrapolated: status FQ_PAPER_DUAL_Q_SCHED_LAMBDA_CLIPPED / FQ_PAPER_DUAL_Q_SCHED_T_CLIPPED); an invalid flag or a
 * non-finite input selects grid point FQ_PAPER_DUAL_Q_SCHED_ROBUST, the most robust gain set
 * (FQ_PAPER_DUAL_Q_SCHED_INPUT_INVALID). init selects it too (no operating point yet). The status is
 * out.schedule; bit FQ_PAPER_DUAL_Q_STATUS_SCHEDULE of the fault word is set while it is non-zero
 * (status only: the law runs on).
 */
#define FQ_PAPER_DUAL_Q_SCHED_LAMBDA_N (5u) /* lambda breakpoints */
#define FQ_PAPER_DUAL_Q_SCHED_T_N (5u) /* temperature breakpoints */
#define FQ_PAPER_DUAL_Q_SCHED_POINTS (25u) /* grid points */
#define FQ_PAPER_DUAL_Q_SCHED_ROBUST (12u) /* the gain set of an invalid input */
#define FQ_PAPER_DUAL_Q_SCHED_LAMBDA_MIN (200)
#define FQ_PAPER_DUAL_Q_SCHED_LAMBDA_MAX (800)
#define FQ_PAPER_DUAL_Q_SCHED_T_MIN_K (0)
#define FQ_PAPER_DUAL_Q_SCHED_T_MAX_K (31.9312099)
#define FQ_PAPER_DUAL_Q_SCHED_LAMBDA_CLIPPED (1u) /* out.schedule: lambda clipped */
#define FQ_PAPER_DUAL_Q_SCHED_T_CLIPPED (2u) /* out.schedule: temperature clipped to the grid */
#define FQ_PAPER_DUAL_Q_SCHED_INPUT_INVALID (4u) /* out.schedule: robust gain set in use */
#define FQ_PAPER_DUAL_Q_SCHED_LAMBDA_FRAC (20) /* lambda input: round(lambda * 2^FRAC) */
#define FQ_PAPER_DUAL_Q_SCHED_T_FRAC (25) /* temperature input: round(T_K * 2^FRAC) */

/* Sensor readings of one sample: y[i] = round(reading * 2^FQ_PAPER_DUAL_Q_Y_<NAME>_FRAC), raw (y_offset is subtracted inside). */
typedef struct {
    fq_paper_dual_q_q y[FQ_PAPER_DUAL_Q_NY];
    uint_least16_t valid;    /* bit i: y[i] is a valid conversion (the converter's flag) */
} fq_paper_dual_q_inputs;

/* Commands of one sample. */
typedef struct {
    fq_paper_dual_q_q u[FQ_PAPER_DUAL_Q_NU];     /* normalised command V / V_max, * 2^FQ_PAPER_DUAL_Q_U_<NAME>_FRAC, within +-u_max */
    fq_paper_dual_q_q volts[FQ_PAPER_DUAL_Q_NU]; /* patch voltage u * V_max, volts * 2^FQ_PAPER_DUAL_Q_VOLTS_<NAME>_FRAC */
    uint_least16_t fault;    /* fault status word of this sample (FQ_PAPER_DUAL_Q_FAULT_*), 0 = nominal */
    uint_least16_t invalid;  /* bit i: reading i invalid this sample (dropped) */
    uint32_t n_invalid;      /* invalid readings since reset (saturates at UINT32_MAX) */
    uint_least16_t schedule; /* scheduling status (FQ_PAPER_DUAL_Q_SCHED_*), 0 = inside the grid, inputs valid */
} fq_paper_dual_q_outputs;

/* Everything the law remembers between samples. */
typedef struct {
    fq_paper_dual_q_q xp[FQ_PAPER_DUAL_Q_NX];     /* predicted state for the next sample */
    fq_paper_dual_q_q u_prev[FQ_PAPER_DUAL_Q_NU]; /* command of the last sample (held, seen through D) */
    fq_paper_dual_q_q yp[FQ_PAPER_DUAL_Q_NY];     /* predicted readings C xp + D u_prev (less y_offset), for the next output */
    fq_paper_dual_q_q up[FQ_PAPER_DUAL_Q_NU];     /* predicted command -K xp (unsaturated), for the next output */
    fq_paper_dual_q_q r[FQ_PAPER_DUAL_Q_NY];      /* innovation of the last output (0 for a dropped sample), for the update */
    fq_paper_dual_q_q z[FQ_PAPER_DUAL_Q_NX + FQ_PAPER_DUAL_Q_NU]; /* [xh; u]: the command of the last output, then the update's estimate */
    uint_least16_t run[FQ_PAPER_DUAL_Q_NY];       /* consecutive invalid samples per sensor (<= FAULT_AFTER) */
    uint_least16_t fault;                 /* fault word of the last output */
    uint_least16_t latched;               /* OR of the fault bits (FAULT_MASK) since reset */
    uint32_t n_invalid;                   /* invalid readings since reset */
    /* gain schedule: the working tables (blended from the grid by the update) and the inputs */
    /* row-major in one array each (row j of a rows x cols table at j * cols) */
    fq_paper_dual_q_q M[(FQ_PAPER_DUAL_Q_NX) * (FQ_PAPER_DUAL_Q_NY)];    /* Kalman gain, row-scaled */
    fq_paper_dual_q_q NKM[(FQ_PAPER_DUAL_Q_NU) * (FQ_PAPER_DUAL_Q_NY)];  /* -K M, row-scaled */
    fq_paper_dual_q_q AB[(FQ_PAPER_DUAL_Q_NX) * (FQ_PAPER_DUAL_Q_NX + FQ_PAPER_DUAL_Q_NU)];  /* [Ad | Bd], row-scaled */
    fq_paper_dual_q_q YC[(FQ_PAPER_DUAL_Q_NY) * (FQ_PAPER_DUAL_Q_NX)];   /* C, row-scaled */
    fq_paper_dual_q_q YD[(FQ_PAPER_DUAL_Q_NY) * (FQ_PAPER_DUAL_Q_NU)];   /* D, row-scaled */
    fq_paper_dual_q_q NK[(FQ_PAPER_DUAL_Q_NU) * (FQ_PAPER_DUAL_Q_NX)];   /* -K, row-scaled */
    fq_paper_dual_q_q y_offset[FQ_PAPER_DUAL_Q_NY];         /* readings at the equilibrium, in the readings' formats */
    fq_paper_dual_q_q sched_in[2];                  /* lambda, temperature_K as given */
    uint_least16_t sched_valid;           /* bit 0: lambda valid, bit 1: temperature valid */
    uint_least16_t sched_pending;         /* inputs given since the last table load */
    uint_least16_t sched_status;          /* FQ_PAPER_DUAL_Q_SCHED_* of the tables in use */
} fq_paper_dual_q_state;

/* SHA-256 of the design.json this module was generated from, and the generator version. */
extern const char fq_paper_dual_q_design_sha256[65];
extern const char fq_paper_dual_q_generator_version[27];

/* Start-up: zero estimate, zero held command, faults cleared. Call once before the first step. */
void fq_paper_dual_q_init(fq_paper_dual_q_state *s);

/* Restart at run time (same effect as init). */
void fq_paper_dual_q_reset(fq_paper_dual_q_state *s);

/* Between sample and command: readings in, commands out (all pointers valid and distinct). */
void fq_paper_dual_q_output(fq_paper_dual_q_state *s, const fq_paper_dual_q_inputs *in, fq_paper_dual_q_outputs *out);

/* After the command is written, before the next sample: correct, predict, precompute yp and up. */
void fq_paper_dual_q_update(fq_paper_dual_q_state *s, const fq_paper_dual_q_inputs *in, fq_paper_dual_q_outputs *out);

/* One sample: fq_paper_dual_q_output then fq_paper_dual_q_update. */
void fq_paper_dual_q_step(fq_paper_dual_q_state *s, const fq_paper_dual_q_inputs *in, fq_paper_dual_q_outputs *out);

/* The operating point (see the scheduling inputs above): lambda (non-dimensional dynamic pressure)
   and the temperature amplitude (K), each with a validity flag (non-zero: valid). Cheap: stores
   them; the next fq_paper_dual_q_update (or fq_paper_dual_q_reset) loads the tables. */
void fq_paper_dual_q_set_schedule(fq_paper_dual_q_state *s, fq_paper_dual_q_q lambda, unsigned int lambda_valid,
                               fq_paper_dual_q_q temperature_K, unsigned int temperature_valid);

#ifdef __cplusplus
}
#endif

#endif /* FQ_PAPER_DUAL_Q_CONTROLLER_H */
