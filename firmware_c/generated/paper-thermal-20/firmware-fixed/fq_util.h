/*
 * fq_util.h - portable helpers of the flutterquell generated firmware (hand-written).
 *
 * Source: firmware_c/include/fq_util.h of the flutterquell repository; the code generator
 * copies this file verbatim into every generated firmware folder, so that folder builds on
 * its own. C99, no dynamic memory, no mutable globals, no recursion. Everything here is
 * `static inline`, so several generated modules can be linked into one program.
 *
 * Both precisions are provided (suffix _d for double, _f for float); a generated module uses
 * the set that matches its `<prefix>_real`. The fixed-point helpers (suffix _q: 32-bit data,
 * 64-bit accumulators, integer arithmetic only) serve the fixed-point firmware; see
 * codegen/fixed_point.py for the number format and why the accumulators cannot overflow.
 * Define FQ_INTEGER_ONLY before the include (the fixed-point modules do) to leave out
 * <math.h> and the floating-point helpers.
 *
 * Portability: no exact-width 8-bit type is used (TI C2000 and SHARC have none); flags are
 * `unsigned int`. Every comparison that guards a limit is written so that NaN fails it
 * (`!(x <= hi)`), hence the floating-point build refuses -ffast-math / -ffinite-math-only,
 * which would let the compiler delete those guards.
 *
 * Memory sections: FQ_CODE_SECTION, FQ_DATA_SECTION and FQ_RAMFUNC are empty unless defined
 * on the compiler line; the generated modules use their own <PREFIX>_CODE_SECTION etc.,
 * which default to these.
 */
#ifndef FQ_UTIL_H
#define FQ_UTIL_H

#if defined(__FAST_MATH__) || (defined(__FINITE_MATH_ONLY__) && (__FINITE_MATH_ONLY__ != 0))
#error "flutterquell firmware: do not build with -ffast-math / -ffinite-math-only (the NaN guards would be removed)"
#endif

#include <stddef.h>  /* NULL */
#include <stdint.h>
#ifndef FQ_INTEGER_ONLY
#include <math.h>   /* isfinite (C99 macro) */
#endif

#ifdef __cplusplus
extern "C" {
#endif

#ifndef FQ_CODE_SECTION
#define FQ_CODE_SECTION
#endif
#ifndef FQ_DATA_SECTION
#define FQ_DATA_SECTION
#endif
#ifndef FQ_RAMFUNC
#define FQ_RAMFUNC
#endif

#ifndef FQ_INTEGER_ONLY
/* 1u when x is neither NaN nor +-Inf, else 0u. */
static inline unsigned int fq_isfinite_d(double x)
{
    unsigned int r = 0u;
    if (isfinite(x) != 0) {
        r = 1u;
    }
    return r;
}

static inline unsigned int fq_isfinite_f(float x)
{
    unsigned int r = 0u;
    if (isfinite(x) != 0) {
        r = 1u;
    }
    return r;
}

/* 1u when x is finite and -lim <= x <= lim (NaN fails both comparisons), else 0u. */
static inline unsigned int fq_inrange_d(double x, double lim)
{
    unsigned int r = 0u;
    if ((x <= lim) && (x >= -lim)) {
        r = fq_isfinite_d(x);
    }
    return r;
}

static inline unsigned int fq_inrange_f(float x, float lim)
{
    unsigned int r = 0u;
    if ((x <= lim) && (x >= -lim)) {
        r = fq_isfinite_f(x);
    }
    return r;
}

/*
 * x clamped to [-lim, lim] (lim >= 0). NaN-safe: every comparison fails for NaN, so NaN gives
 * +lim (never NaN): the result is always a number inside the band (a DAC code is defined).
 * The generated steps check finiteness before saturating, so NaN never reaches this in use.
 */
static inline double fq_sat_d(double x, double lim)
{
    double r = x;
    if (!(r <= lim)) {
        r = lim;
    } else if (!(r >= -lim)) {
        r = -lim;
    } else {
        /* inside the band: unchanged */
    }
    return r;
}

static inline float fq_sat_f(float x, float lim)
{
    float r = x;
    if (!(r <= lim)) {
        r = lim;
    } else if (!(r >= -lim)) {
        r = -lim;
    } else {
        /* inside the band: unchanged */
    }
    return r;
}

/*
 * Dot product sum_{l < n} a[l] * x[l] with four interleaved partial sums
 * (s_k accumulates the terms l = k mod 4, the n mod 4 trailing terms go to s_0, the result is
 * (s_0 + s_2) + (s_1 + s_3)). The fixed order keeps the result reproducible; the four
 * independent chains let a compiler use packed multiply/add without -ffast-math.
 * Rounding: |computed - exact| <= gamma_n * sum |a[l] x[l]|, gamma_n = n u / (1 - n u),
 * as for any summation order (this is the bound the test-vector tolerances use).
 * Both loops are counted down (the n / 4 passes, then the n mod 4 < 4 trailing terms), not
 * loops running l on to n, so gcc -O2 cannot derive an out-of-bounds iteration count from them
 * (-Waggressive-loop-optimizations); each is entered once by a test and closes with one branch
 * a pass (a Cortex-M pays the pipeline refill on every branch). The operations and their order
 * are those of the four-sum definition above, so the result has the same bits.
 */
static inline double fq_dot_d(const double *a, const double *x, uint32_t n)
{
    double s0 = 0.0;
    double s1 = 0.0;
    double s2 = 0.0;
    double s3 = 0.0;
    uint32_t l = 0u;
    uint32_t k = n / 4u;
    if (k > 0u) {
        do {
            s0 += a[l] * x[l];
            s1 += a[l + 1u] * x[l + 1u];
            s2 += a[l + 2u] * x[l + 2u];
            s3 += a[l + 3u] * x[l + 3u];
            l += 4u;
            k--;
        } while (k > 0u);
    }
    k = n % 4u;
    if (k > 0u) {
        do {
            s0 += a[l] * x[l];
            l++;
            k--;
        } while (k > 0u);
    }
    return (s0 + s2) + (s1 + s3);
}

static inline float fq_dot_f(const float *a, const float *x, uint32_t n)
{
    float s0 = 0.0f;
    float s1 = 0.0f;
    float s2 = 0.0f;
    float s3 = 0.0f;
    uint32_t l = 0u;
    uint32_t k = n / 4u;
    if (k > 0u) {
        do {
            s0 += a[l] * x[l];
            s1 += a[l + 1u] * x[l + 1u];
            s2 += a[l + 2u] * x[l + 2u];
            s3 += a[l + 3u] * x[l + 3u];
            l += 4u;
            k--;
        } while (k > 0u);
    }
    k = n % 4u;
    if (k > 0u) {
        do {
            s0 += a[l] * x[l];
            l++;
            k--;
        } while (k > 0u);
    }
    return (s0 + s2) + (s1 + s3);
}

/*
 * Two dot products with one x, each exactly as fq_dot_d: *ya = fq_dot_d(a, x, n) and
 * *yb = fq_dot_d(b, x, n), the same operations in the same order, so the same bits. The two rows
 * share the loads of x and the loop, which cost about as much as the products on a Cortex-M:
 * the prediction [A B] [xh; u] in row pairs takes paper-single's float controller step on the
 * Cortex-M4F from 19,809 to 15,751 cycles (harness/pil/cycle_model.py, QEMU trace; with the
 * correction summed in a register, 15,290).
 */
static inline void fq_dot2_d(const double *a, const double *b, const double *x, uint32_t n, double *ya, double *yb)
{
    double a0 = 0.0;
    double a1 = 0.0;
    double a2 = 0.0;
    double a3 = 0.0;
    double b0 = 0.0;
    double b1 = 0.0;
    double b2 = 0.0;
    double b3 = 0.0;
    uint32_t l = 0u;
    uint32_t k = n / 4u;
    if (k > 0u) {
        do {
            const double x0 = x[l];
            const double x1 = x[l + 1u];
            const double x2 = x[l + 2u];
            const double x3 = x[l + 3u];
            a0 += a[l] * x0;
            b0 += b[l] * x0;
            a1 += a[l + 1u] * x1;
            b1 += b[l + 1u] * x1;
            a2 += a[l + 2u] * x2;
            b2 += b[l + 2u] * x2;
            a3 += a[l + 3u] * x3;
            b3 += b[l + 3u] * x3;
            l += 4u;
            k--;
        } while (k > 0u);
    }
    k = n % 4u;
    if (k > 0u) {
        do {
            const double x0 = x[l];
            a0 += a[l] * x0;
            b0 += b[l] * x0;
            l++;
            k--;
        } while (k > 0u);
    }
    *ya = (a0 + a2) + (a1 + a3);
    *yb = (b0 + b2) + (b1 + b3);
}

/* fq_dot2_d in float: *ya = fq_dot_f(a, x, n), *yb = fq_dot_f(b, x, n), the same bits. */
static inline void fq_dot2_f(const float *a, const float *b, const float *x, uint32_t n, float *ya, float *yb)
{
    float a0 = 0.0f;
    float a1 = 0.0f;
    float a2 = 0.0f;
    float a3 = 0.0f;
    float b0 = 0.0f;
    float b1 = 0.0f;
    float b2 = 0.0f;
    float b3 = 0.0f;
    uint32_t l = 0u;
    uint32_t k = n / 4u;
    if (k > 0u) {
        do {
            const float x0 = x[l];
            const float x1 = x[l + 1u];
            const float x2 = x[l + 2u];
            const float x3 = x[l + 3u];
            a0 += a[l] * x0;
            b0 += b[l] * x0;
            a1 += a[l + 1u] * x1;
            b1 += b[l + 1u] * x1;
            a2 += a[l + 2u] * x2;
            b2 += b[l + 2u] * x2;
            a3 += a[l + 3u] * x3;
            b3 += b[l + 3u] * x3;
            l += 4u;
            k--;
        } while (k > 0u);
    }
    k = n % 4u;
    if (k > 0u) {
        do {
            const float x0 = x[l];
            a0 += a[l] * x0;
            b0 += b[l] * x0;
            l++;
            k--;
        } while (k > 0u);
    }
    *ya = (a0 + a2) + (a1 + a3);
    *yb = (b0 + b2) + (b1 + b3);
}

#endif /* FQ_INTEGER_ONLY */

/*
 * Exact sum_{l < n} a[l] * x[l] of 32 x 32-bit products in two 64-bit accumulators (even and
 * odd terms, four products per pass). The code generator bounds
 * |a[l]| <= 2^62 / (n_terms 2^31), so every partial sum and the total stay within +-2^62 for
 * any inputs: no overflow, and (integer addition being exact) the same bits in any order.
 * (The generated fixed-point step uses fq_rows_q below, which sums a whole table's rows in one
 * call; this single dot product is kept for hand-written code.)
 * Two accumulators, not four: four 64-bit sums and the two pointers do not fit the Cortex-M
 * registers at -Os, and the spills cost more than the interleaving saves (about 9.5 against
 * 6.75 cycles per product under harness/cycle_model.py).
 */
static inline int64_t fq_dot_q(const int32_t *a, const int32_t *x, uint32_t n)
{
    int64_t s0 = 0;
    int64_t s1 = 0;
    const int32_t *pa = a;
    const int32_t *px = x;
    uint32_t k;
    for (k = n / 4u; k > 0u; k--) {
        s0 += (int64_t)pa[0] * (int64_t)px[0];
        s1 += (int64_t)pa[1] * (int64_t)px[1];
        s0 += (int64_t)pa[2] * (int64_t)px[2];
        s1 += (int64_t)pa[3] * (int64_t)px[3];
        pa = &pa[4];                 /* array indexing, not pointer arithmetic (MISRA C:2012 18.4) */
        px = &px[4];
    }
    for (k = n % 4u; k > 0u; k--) {
        s0 += (int64_t)pa[0] * (int64_t)px[0];
        pa = &pa[1];
        px = &px[1];
    }
    return s0 + s1;
}

/*
 * v / 2^s rounded half away from zero (as fq_rshift_q) and clamped to [-lim, lim] (as
 * fq_satf_q), for |v| <= 2^62, s <= 62, 0 <= lim; *clipped |= 1u when |v / 2^s| rounded
 * exceeded lim. Without branches: the clamp acts on the magnitude, which the rounding computes
 * anyway (round(|v| / 2^s) = (((2 |v|) >> s) + 1) >> 1, one variable shift, s = 0 included),
 * the sign is taken off and put back with a mask.
 */
static inline int32_t fq_round_sat_q(int64_t v, uint32_t s, int32_t lim, unsigned int *clipped)
{
    unsigned int neg = 0u;
    unsigned int over = 0u;
    if (v < 0) {
        neg = 1u;
    }
    const uint64_t m = 0u - (uint64_t)neg;                 /* all ones for v < 0 */
    const uint64_t mag = ((((uint64_t)v ^ m) - m) << 1) >> s;
    const uint64_t q = (mag + 1u) >> 1;                    /* round(|v| / 2^s) */
    if (q > (uint64_t)lim) {
        over = 1u;
    }
    const int32_t r = (over != 0u) ? lim : (int32_t)q;
    *clipped |= over;
    return r * (1 - (2 * (int32_t)neg));                   /* the sign back: r or -r, no branch */
}

/*
 * A whole row-scaled table times a vector, in one call:
 * y[j] = fq_round_sat_q(sum_{l < n} t[j n + l] x[l] + sum_{l < n2} t2[j n2 + l] x2[j x2_step + l],
 *                       shift[j], lim[j lim_step], clipped)                            (j < rows)
 * t (rows x n) and t2 (rows x n2) row-major in one array each; the second block is a matrix
 * (x2_step = 0: the same x2 for every row, e.g. D u) or a diagonal (n2 = 1, x2_step = 1:
 * t2[j] x2[j]), or absent (n2 = 0; t2, x2 not read); limit of row j: lim[j lim_step] (lim_step
 * = 0: one limit for every row). Each row's sum is
 * exact, as fq_dot_q's (|t|, |t2| bounded by the code generator so every partial sum stays
 * within +-2^62; integer addition is exact in any order), so y[j] has the same bits as
 * fq_satf_q(fq_rshift_q(that sum, shift[j]), lim[j], clipped). One 64-bit accumulator; four
 * products a pass with one branch; the n mod 4 leading terms by two bit tests, not a loop.
 */
static inline void fq_rows_q(int32_t *y, uint32_t rows, const int32_t *t, const int32_t *x, uint32_t n,
                             const int32_t *t2, const int32_t *x2, uint32_t n2, uint32_t x2_step,
                             const uint_least8_t *shift, const int32_t *lim, uint32_t lim_step,
                             unsigned int *clipped)
{
    uint32_t j;
    unsigned int clip = 0u;
    const uint32_t n4 = n / 4u;
    const uint32_t lead = n % 4u;
    for (j = 0u; j < rows; j++) {
        const int32_t *a = &t[j * n];
        int64_t v = 0;
        uint32_t l = lead;
        uint32_t k;
        for (k = 0u; k < n2; k++) {
            v += (int64_t)t2[(j * n2) + k] * (int64_t)x2[(j * x2_step) + k];
        }
        if ((lead & 1u) != 0u) {
            v += (int64_t)a[0] * (int64_t)x[0];
        }
        if ((lead & 2u) != 0u) {
            const uint32_t o = lead & 1u;
            const int32_t a0 = a[o];
            const int32_t b0 = x[o];
            const int32_t a1 = a[o + 1u];
            const int32_t b1 = x[o + 1u];
            v += (int64_t)a0 * (int64_t)b0;
            v += (int64_t)a1 * (int64_t)b1;
        }
        k = n4;
        if (k > 0u) {
            do {
                const int32_t a0 = a[l];
                const int32_t b0 = x[l];
                const int32_t a1 = a[l + 1u];
                const int32_t b1 = x[l + 1u];
                const int32_t a2 = a[l + 2u];
                const int32_t b2 = x[l + 2u];
                const int32_t a3 = a[l + 3u];
                const int32_t b3 = x[l + 3u];
                v += (int64_t)a0 * (int64_t)b0;
                v += (int64_t)a1 * (int64_t)b1;
                v += (int64_t)a2 * (int64_t)b2;
                v += (int64_t)a3 * (int64_t)b3;
                l += 4u;
                k--;
            } while (k > 0u);
        }
        y[j] = fq_round_sat_q(v, (uint32_t)shift[j], lim[j * lim_step], &clip);
    }
    *clipped |= clip;
}

/*
 * acc / 2^s rounded half away from zero (symmetric, no bias), for |acc| <= 2^62, s <= 62.
 * The magnitude is shifted as an unsigned number (a right shift of a negative signed
 * integer is implementation-defined in C99, and MISRA C:2012 10.1 shifts unsigned only).
 */
static inline int64_t fq_rshift_q(int64_t acc, uint32_t s)
{
    int64_t r = acc;
    if (s > 0u) {
        const uint32_t k = s - 1u;
        const uint64_t half = ((uint64_t)1u) << k;
        uint64_t mag;
        if (acc >= 0) {
            mag = (uint64_t)acc;
        } else {
            mag = (uint64_t)(-acc);
        }
        mag = (mag + half) >> s;
        r = (int64_t)mag;
        if (acc < 0) {
            r = -r;
        }
    }
    return r;
}

/* x clamped to [-lim, lim] (0 <= lim <= INT32_MAX) and narrowed to 32 bits. */
static inline int32_t fq_sat_q(int64_t x, int32_t lim)
{
    int64_t r = x;
    if (r > (int64_t)lim) {
        r = (int64_t)lim;
    } else if (r < -(int64_t)lim) {
        r = -(int64_t)lim;
    } else {
        /* inside the band: unchanged */
    }
    return (int32_t)r;
}

/* As fq_sat_q; *clipped is set to 1u when x was outside [-lim, lim] (left unchanged otherwise). */
static inline int32_t fq_satf_q(int64_t x, int32_t lim, unsigned int *clipped)
{
    int64_t r = x;
    if (r > (int64_t)lim) {
        r = (int64_t)lim;
        *clipped = 1u;
    } else if (r < -(int64_t)lim) {
        r = -(int64_t)lim;
        *clipped = 1u;
    } else {
        /* inside the band: unchanged */
    }
    return (int32_t)r;
}

#ifdef __cplusplus
}
#endif

#endif /* FQ_UTIL_H */
