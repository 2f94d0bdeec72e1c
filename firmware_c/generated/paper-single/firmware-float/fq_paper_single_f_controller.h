/*
 * fq_paper_single_f_controller.h - active flutter suppression: discrete LQR on the Kalman current estimate.
 *
 * case:              paper-single
 * design.json:       sha256 546fca339a6521b9429fe260daa50c9768645925c52f4fb351b1d58c45bbd29a
 * design generator:  flutterquell 0.1.0 (design.json generator.version)
 * code generator:    flutterquell codegen 0.1.0
 * numeric type:      float (fq_paper_single_f_real)
 * Generated file: do not edit; regenerate with `flutterquell codegen DIR --type float --prefix fq_paper_single_f`.
 *
 * One call of fq_paper_single_f_step per sample period (0.0001 s, 10000 Hz):
 *   1. read the sensors; a reading is valid when finite and within +-FQ_PAPER_SINGLE_F_Y_RANGE of its sensor
 *      (design.json active.observer.sensors[i].range), and y_offset is subtracted,
 *   2. correct:  xh = xp + M r, r = y - C xp - D u_prev   (all readings valid; otherwise the
 *      sample is dropped: r = 0, xh = xp, a prediction-only step),
 *   3. command:  u = -K xh, each entry saturated to +-u_max (1),
 *   4. predict:  xp = A xh + B u;
 * outputs u (normalised, V / V_max per patch) and the patch voltages u * V_max (volts).
 * Fault policy: a sensor invalid for FQ_PAPER_SINGLE_F_FAULT_AFTER consecutive samples faults the law: zero
 * command and a zero estimate for as long as it lasts, so the estimate restarts from zero
 * when valid data returns. A non-finite command or state (which a finite, in-range reading
 * cannot produce in exact arithmetic) gives a zero command, a fault bit and an estimator reset.
 * Basis: 21 modes (1,1), (2,1), (1,2), (2,2), (3,1), (1,3), (3,2), (2,3), (4,1), (1,4), (3,3), (4,2), (2,4), (5,1), (4,3), (1,5), (3,4), (5,2), (2,5), (4,4), (6,1); state [q, dq/dt], 42 entries.
 *
 * Timing contract: fq_paper_single_f_step = fq_paper_single_f_output + fq_paper_single_f_update (bit for bit).
 * fq_paper_single_f_output does the minimum between the ADC sample and the DAC write: validity, the
 * innovation r = (y - y_offset) - yp and the command u = sat(up - KM r) = sat(-K xh) with
 * KM = K M, m x p (2 multiply-adds); the predicted reading yp = C xp + D u and command
 * up = -K xp were precomputed by the previous fq_paper_single_f_update, which does the correction
 * xh = xp + M r, the prediction, yp, up and the state checks (1974 multiply-adds) and must
 * finish before the next fq_paper_single_f_output. Call them in pairs, output first, with the same in / out.
 *
 * All state is in fq_paper_single_f_state (no dynamic memory, no mutable globals, no recursion).
 * Not re-entrant for one state object; independent state objects may be stepped concurrently.
 * Memory sections: FQ_PAPER_SINGLE_F_CODE_SECTION (init/reset), FQ_PAPER_SINGLE_F_RAMFUNC (output/update/step) and
 * FQ_PAPER_SINGLE_F_DATA_SECTION (coefficient tables) are empty unless defined on the compiler line
 * (they default to FQ_CODE_SECTION, FQ_RAMFUNC, FQ_DATA_SECTION).
 * Never build with -ffast-math / -ffinite-math-only (refused with #error): the NaN guards
 * rely on IEEE comparisons.
 */
#ifndef FQ_PAPER_SINGLE_F_CONTROLLER_H
#define FQ_PAPER_SINGLE_F_CONTROLLER_H

#include <stdint.h>
#include <float.h>

/* The coefficients, the NaN guards and the test tolerances are derived for IEEE single precision. */
#if !defined(FLT_MANT_DIG) || (FLT_MANT_DIG < 24)
#error "flutterquell firmware (float): float has fewer than 24 mantissa bits on this compiler (FLT_MANT_DIG < 24); generate --type fixed"
#endif

#ifdef __cplusplus
extern "C" {
#endif

/* Numeric type of every signal and coefficient of this module. */
typedef float fq_paper_single_f_real;

/* Sizes. */
#define FQ_PAPER_SINGLE_F_NX (42u) /* estimator states (2 x 21 modes) */
#define FQ_PAPER_SINGLE_F_NY (2u) /* sensors */
#define FQ_PAPER_SINGLE_F_NU (1u) /* patches (commands) */

/* Sample period of the law, seconds. */
#define FQ_PAPER_SINGLE_F_SAMPLE_PERIOD_S (9.99999975e-05f)

/* Index of each sensor in fq_paper_single_f_inputs.y. */
#define FQ_PAPER_SINGLE_F_Y_W_RESPONSE (0u) /* displacement [m] at x = 0.225 m, y = 0.15 m, range +-0.01 */
#define FQ_PAPER_SINGLE_F_Y_W_AUX (1u) /* displacement [m] at x = 0.09 m, y = 0.12 m, range +-0.01 */

/* Index of each patch in fq_paper_single_f_outputs.u and .volts. */
#define FQ_PAPER_SINGLE_F_U_P1 (0u) /* patch p1: V_max = 250 V */

/*
 * Fault status word (fq_paper_single_f_outputs.fault, uint_least16_t; 0 = nominal, no fault):
 *   bit i (i < FQ_PAPER_SINGLE_F_NY)   FQ_PAPER_SINGLE_F_FAULT_SENSOR(i): sensor i invalid for FQ_PAPER_SINGLE_F_FAULT_AFTER or more
 *                       consecutive samples: zero command, estimate held at zero
 *   bit 12 0x1000u      FQ_PAPER_SINGLE_F_FAULT_NONFINITE: the command or the state was not finite: zero
 *                       command, estimator reset
 *   bit 13 0x2000u      FQ_PAPER_SINGLE_F_FAULT_STATE_SAT: an internal signal was saturated (fixed point)
 *   bit 14 0x4000u      FQ_PAPER_SINGLE_F_STATUS_CMD_SAT: a command is at its limit +-u_max (status, the law
 *                       runs on; not in FQ_PAPER_SINGLE_F_FAULT_MASK)
 *   bit 15 0x8000u      FQ_PAPER_SINGLE_F_STATUS_SCHEDULE: a scheduling input is clipped to the grid or
 *                       invalid (out.schedule says which; status, not in FQ_PAPER_SINGLE_F_FAULT_MASK)
 * A single invalid reading (NaN, +-Inf or outside its range) only drops that sample (bit i of
 * .invalid, counted in .n_invalid); fq_paper_single_f_state.latched keeps the OR of the fault bits
 * since reset.
 */
#define FQ_PAPER_SINGLE_F_FAULT_AFTER (10u)
#define FQ_PAPER_SINGLE_F_FAULT_SENSOR(i) ((uint_least16_t)(1u << (i)))
#define FQ_PAPER_SINGLE_F_FAULT_NONFINITE (0x1000u)
#define FQ_PAPER_SINGLE_F_FAULT_STATE_SAT (0x2000u)
#define FQ_PAPER_SINGLE_F_STATUS_CMD_SAT (0x4000u)
#define FQ_PAPER_SINGLE_F_STATUS_SCHEDULE (0x8000u)
#define FQ_PAPER_SINGLE_F_FAULT_MASK (0x3FFFu)
#define FQ_PAPER_SINGLE_F_FAULT_HALT (0x1FFFu) /* the bits that stop the law (sensor faults, non-finite) */

/* Memory-section hooks (empty by default; e.g. -DFQ_PAPER_SINGLE_F_RAMFUNC='__attribute__((section(".ramfunc")))'). */
#ifndef FQ_PAPER_SINGLE_F_CODE_SECTION
#define FQ_PAPER_SINGLE_F_CODE_SECTION FQ_CODE_SECTION
#endif
#ifndef FQ_PAPER_SINGLE_F_RAMFUNC
#define FQ_PAPER_SINGLE_F_RAMFUNC FQ_RAMFUNC
#endif
#ifndef FQ_PAPER_SINGLE_F_DATA_SECTION
#define FQ_PAPER_SINGLE_F_DATA_SECTION FQ_DATA_SECTION
#endif

/*
 * Scheduling inputs (gain-scheduled law, design.json schedule): call
 *   fq_paper_single_f_set_schedule(s, lambda, lambda_valid, temperature_K, temperature_valid)
 * whenever the operating point is known (any rate up to once per sample). The inputs are
 *   lambda:        non-dimensional dynamic pressure of piston theory,
 *                  lambda = 2 q a^3 / (beta D110), q the dynamic pressure (Pa), beta = sqrt(M^2 - 1),
 *                  a = 0.3 m the panel length along the flow, D110 the laminate's
 *                  bending stiffness (N m); design.json holds neither the Mach number nor D110,
 *                  so this firmware takes lambda only (convert q on the caller's side);
 *   temperature_K: amplitude of the panel's sine temperature field, K above the
 *                  stress-free temperature (the case's [thermal] amplitude convention);
 * each with a validity flag (non-zero: valid). Range (the grid): lambda 145 .. 580,
 * temperature 0 .. 30.7197261 K.
 * Grid: 5 x 3 points, lambda = 145, 253.75, 362.5, 471.25, 580;
 * temperature_K = 0, 15.359863, 30.7197261.
 * The next update (or reset) blends the four surrounding grid points' tables bilinearly into
 * the law's working tables (in the state); the output half then runs on them with the same
 * multiply-adds as a fixed-gain law. Inputs given before the update of sample k are used from
 * the output of sample k+1. Outside the grid an input is clipped to the nearest edge (never
 * extrapolated: status FQ_PAPER_SINGLE_F_SCHED_LAMBDA_CLIPPED / FQ_PAPER_SINGLE_F_SCHED_T_CLIPPED); an invalid flag or a
 * non-finite input selects grid point FQ_PAPER_SINGLE_F_SCHED_ROBUST, the most robust gain set
 * (FQ_PAPER_SINGLE_F_SCHED_INPUT_INVALID). init selects it too (no operating point yet). The status is
 * out.schedule; bit FQ_PAPER_SINGLE_F_STATUS_SCHEDULE of the fault word is set while it is non-zero
 * (status only: the law runs on).
 */
#define FQ_PAPER_SINGLE_F_SCHED_LAMBDA_N (5u) /* lambda breakpoints */
#define FQ_PAPER_SINGLE_F_SCHED_T_N (3u) /* temperature breakpoints */
#define FQ_PAPER_SINGLE_F_SCHED_POINTS (15u) /* grid points */
#define FQ_PAPER_SINGLE_F_SCHED_ROBUST (12u) /* the gain set of an invalid input */
#define FQ_PAPER_SINGLE_F_SCHED_LAMBDA_MIN (1.45000000e+02f)
#define FQ_PAPER_SINGLE_F_SCHED_LAMBDA_MAX (5.80000000e+02f)
#define FQ_PAPER_SINGLE_F_SCHED_T_MIN_K (0.00000000e+00f)
#define FQ_PAPER_SINGLE_F_SCHED_T_MAX_K (3.07197266e+01f)
#define FQ_PAPER_SINGLE_F_SCHED_LAMBDA_CLIPPED (1u) /* out.schedule: lambda clipped */
#define FQ_PAPER_SINGLE_F_SCHED_T_CLIPPED (2u) /* out.schedule: temperature clipped to the grid */
#define FQ_PAPER_SINGLE_F_SCHED_INPUT_INVALID (4u) /* out.schedule: robust gain set in use */

/* Sensor readings of one sample, in the sensors' units (raw: y_offset is subtracted inside). */
typedef struct {
    fq_paper_single_f_real y[FQ_PAPER_SINGLE_F_NY];
} fq_paper_single_f_inputs;

/* Commands of one sample. */
typedef struct {
    fq_paper_single_f_real u[FQ_PAPER_SINGLE_F_NU];     /* normalised command V / V_max, within +-u_max */
    fq_paper_single_f_real volts[FQ_PAPER_SINGLE_F_NU]; /* patch voltage u * V_max, volts */
    uint_least16_t fault;    /* fault status word of this sample (FQ_PAPER_SINGLE_F_FAULT_*), 0 = nominal */
    uint_least16_t invalid;  /* bit i: reading i invalid this sample (dropped) */
    uint32_t n_invalid;      /* invalid readings since reset (saturates at UINT32_MAX) */
    uint_least16_t schedule; /* scheduling status (FQ_PAPER_SINGLE_F_SCHED_*), 0 = inside the grid, inputs valid */
} fq_paper_single_f_outputs;

/* Everything the law remembers between samples. */
typedef struct {
    fq_paper_single_f_real xp[FQ_PAPER_SINGLE_F_NX];     /* predicted state for the next sample */
    fq_paper_single_f_real u_prev[FQ_PAPER_SINGLE_F_NU]; /* command of the last sample (held, seen through D) */
    fq_paper_single_f_real yp[FQ_PAPER_SINGLE_F_NY];     /* predicted readings C xp + D u_prev (less y_offset), for the next output */
    fq_paper_single_f_real up[FQ_PAPER_SINGLE_F_NU];     /* predicted command -K xp (unsaturated), for the next output */
    fq_paper_single_f_real r[FQ_PAPER_SINGLE_F_NY];      /* innovation of the last output (0 for a dropped sample), for the update */
    fq_paper_single_f_real z[FQ_PAPER_SINGLE_F_NX + FQ_PAPER_SINGLE_F_NU]; /* [xh; u]: the command of the last output, then the update's estimate */
    uint_least16_t run[FQ_PAPER_SINGLE_F_NY];       /* consecutive invalid samples per sensor (<= FAULT_AFTER) */
    uint_least16_t fault;                 /* fault word of the last output */
    uint_least16_t latched;               /* OR of the fault bits (FAULT_MASK) since reset */
    uint32_t n_invalid;                   /* invalid readings since reset */
    /* gain schedule: the working tables (blended from the grid by the update) and the inputs */
    fq_paper_single_f_real AB[FQ_PAPER_SINGLE_F_NX][FQ_PAPER_SINGLE_F_NX + FQ_PAPER_SINGLE_F_NU];  /* [Ad | Bd] at the operating point */
    fq_paper_single_f_real C[FQ_PAPER_SINGLE_F_NY][21u];   /* C (the stored columns) */
    fq_paper_single_f_real K[FQ_PAPER_SINGLE_F_NU][FQ_PAPER_SINGLE_F_NX];    /* LQR gain */
    fq_paper_single_f_real MT[FQ_PAPER_SINGLE_F_NY][FQ_PAPER_SINGLE_F_NX];   /* Kalman gain, transposed */
    fq_paper_single_f_real KM[FQ_PAPER_SINGLE_F_NU][FQ_PAPER_SINGLE_F_NY];   /* K M */
    fq_paper_single_f_real y_offset[FQ_PAPER_SINGLE_F_NY];         /* readings at the equilibrium */
    fq_paper_single_f_real sched_in[2];                  /* lambda, temperature_K as given */
    uint_least16_t sched_valid;           /* bit 0: lambda valid, bit 1: temperature valid */
    uint_least16_t sched_pending;         /* inputs given since the last table load */
    uint_least16_t sched_status;          /* FQ_PAPER_SINGLE_F_SCHED_* of the tables in use */
} fq_paper_single_f_state;

/* SHA-256 of the design.json this module was generated from, and the generator version. */
extern const char fq_paper_single_f_design_sha256[65];
extern const char fq_paper_single_f_generator_version[27];

/* Start-up: zero estimate, zero held command, faults cleared. Call once before the first step. */
void fq_paper_single_f_init(fq_paper_single_f_state *s);

/* Restart at run time (same effect as init). */
void fq_paper_single_f_reset(fq_paper_single_f_state *s);

/* Between sample and command: readings in, commands out (all pointers valid and distinct). */
void fq_paper_single_f_output(fq_paper_single_f_state *s, const fq_paper_single_f_inputs *in, fq_paper_single_f_outputs *out);

/* After the command is written, before the next sample: correct, predict, precompute yp and up, check the state. */
void fq_paper_single_f_update(fq_paper_single_f_state *s, const fq_paper_single_f_inputs *in, fq_paper_single_f_outputs *out);

/* One sample: fq_paper_single_f_output then fq_paper_single_f_update. */
void fq_paper_single_f_step(fq_paper_single_f_state *s, const fq_paper_single_f_inputs *in, fq_paper_single_f_outputs *out);

/* The operating point (see the scheduling inputs above): lambda (non-dimensional dynamic pressure)
   and the temperature amplitude (K), each with a validity flag (non-zero: valid). Cheap: stores
   them; the next fq_paper_single_f_update (or fq_paper_single_f_reset) loads the tables. */
void fq_paper_single_f_set_schedule(fq_paper_single_f_state *s, fq_paper_single_f_real lambda, unsigned int lambda_valid,
                               fq_paper_single_f_real temperature_K, unsigned int temperature_valid);

#ifdef __cplusplus
}
#endif

#endif /* FQ_PAPER_SINGLE_F_CONTROLLER_H */
