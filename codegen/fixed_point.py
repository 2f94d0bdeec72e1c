"""Fixed-point (Q-format) firmware arithmetic: signal formats, coefficient tables, the
bit-exact integer model and the bound on its error against the floating-point reference.

Number format
-------------
Every signal is a 32-bit two's-complement integer ``x_q`` standing for ``x = x_q 2^-f``
(``f`` fraction bits, chosen per signal entry). ``f`` is the largest integer with
``headroom * range * 2^f <= 2^31 - 1``, ``range`` the signal's largest magnitude in the SIL
scenarios and the test vectors (:mod:`harness.scaling`) and ``headroom`` 4 (12 dB) by
default; the command ``u`` and the patch voltage use their hard limits (``u_max``,
``u_max V_max``) with no headroom, the shunt current its ``current_limit_A``. An input (sensor
reading, shunt voltage) with a declared ``range`` also gets a full scale of at least
``INPUT_RANGE_HEADROOM`` (2, 6 dB) times that range: every reading up to twice the range is
represented exactly, so one beyond the range is flagged invalid by the range check (a reading
beyond the full scale saturates to a code beyond the range: flagged as well), never silently
saturated into range. Every result
saturates to ``+-(2^31 - 1)``. Validity travels out of band: bit i of ``in.valid`` says
that reading i is a valid conversion (any code, ``INT32_MIN`` included, is an ordinary
reading); a reading is also invalid when beyond its sensor's range (the range in the
reading's format, rounded to the nearest code). An invalid reading is dropped as in the
floating-point firmware (:mod:`codegen.fault_policy`); a saturated internal signal sets
the STATE_SAT bit of the fault word.

Row-scaled products
-------------------
A linear combination ``y_j = sum_l a_jl x_l`` is evaluated as an exact 64-bit sum of
32 x 32-bit products: the coefficient ``a_jl`` is stored as the integer
``q_jl = round(a_jl 2^(F_j - f_l))``, so every product ``q_jl x_l,q`` carries the same
``F_j`` fraction bits and the sum needs no shifts. ``F_j`` is the largest value that keeps
every ``|q_jl| <= floor(2^62 / (n 2^31))`` (``n`` terms in the sum), so the accumulator
never exceeds 2^62 for *any* 32-bit inputs: no overflow by construction, and every term's
coefficient has the same absolute precision ``2^-(F_j + 1)`` relative to its input's full
scale. The sum is then rounded to ``y_j``'s format with one shift by ``F_j - f_yj`` bits,
rounding half away from zero (symmetric: no bias in either sign), and saturated to the
signal's limit. Integer addition is exact and associative, so the C code and the numpy
model below produce identical bits in any summation order.

Error bound against the reference
---------------------------------
The reference is :class:`design.control_law.ActiveLaw` on the design's double coefficients.
The fixed-point law differs from it by (a) the coefficient quantisation ``a_eff - a`` with
``a_eff = q 2^-(F - f)``, (b) one rounding of every stored signal (at most half its LSB),
(c) the quantisation of the inputs, of ``y_offset`` and of the limits. The firmware's split
precomputes the predicted reading ``yp = C xp + D u`` and command ``up = -K xp`` in the
update (their formats from the measured xp and u ranges, :meth:`FixedController.derived_ranges`)
and the output forms ``r = d - yp`` and ``u = sat(up - KM r)``; the errors of yp and up join
the innovation and command stages. Per step these are
local errors ``w`` of the same four stages as the float bound of :mod:`codegen.reference`
(innovation, correction, command, prediction), ``|w| <= |a_eff - a| |x|_max + lsb / 2 (+ ...)``,
and propagate through the same recursion, so the same noise gain bounds the command error
(first order; the maxima of ``|x|`` are those of the reference on the same sequence).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from flutterquell.design.errors import BadInputError

from flutterquell.design import exact
from . import fault_policy as fp
from flutterquell.design.exact import mm

WORD_BITS = 32
ACC_BITS = 64
Q_MAX = 2 ** 31 - 1
ACC_BUDGET = 2 ** 62
HEADROOM = 4.0
INPUT_RANGE_HEADROOM = 2.0
"""Full scale of an input's format over its declared range (:func:`input_frac_bits`)."""
MAX_FRAC = 60
MAX_SHIFT = 62
ROUNDING = "round half away from zero (symmetric) at every narrowing shift; saturation to +-(2^31 - 1)"


class FixedPointError(BadInputError):
    """The design cannot be represented in the 32-bit fixed-point format."""


def frac_bits(peak: float, headroom: float = HEADROOM, cap: int = MAX_FRAC) -> int:
    """Largest f with ``headroom * peak * 2^f <= 2^31 - 1`` (``cap`` for a zero signal)."""
    peak = float(peak)
    if not math.isfinite(peak) or peak < 0:
        raise FixedPointError(f"signal range {peak!r} is not a finite non-negative number")
    if peak == 0.0:
        return cap
    f = exact.floor_log2(Q_MAX / (headroom * peak))
    while headroom * peak * 2.0 ** f > Q_MAX:
        f -= 1
    while headroom * peak * 2.0 ** (f + 1) <= Q_MAX:
        f += 1
    if f < -MAX_FRAC:
        raise FixedPointError(f"signal range {peak:.6g} is too large for 32-bit fixed point")
    return min(f, cap)


def input_frac_bits(peak: float, declared, headroom: float = HEADROOM) -> int:
    """Fraction bits of an input: its measured ``peak`` with ``headroom``, and its ``declared``
    range (None / inf: none) with :data:`INPUT_RANGE_HEADROOM`, whichever is coarser."""
    f = frac_bits(peak, headroom)
    if declared is not None and math.isfinite(float(declared)):
        f = min(f, frac_bits(float(declared), INPUT_RANGE_HEADROOM))
    return f


def full_scale(f) -> np.ndarray:
    """Largest magnitude a format with ``f`` fraction bits represents: (2^31 - 1) 2^-f."""
    return np.ldexp(float(Q_MAX), -np.asarray(f, int))


def coefficient_limit(n_terms: int) -> int:
    """Largest |coefficient integer| that keeps a sum of ``n_terms`` 32-bit products within 2^62."""
    return min(Q_MAX, ACC_BUDGET // (max(int(n_terms), 1) * 2 ** 31))


def to_fixed(x, f) -> np.ndarray:
    """``round(x 2^f)`` saturated to +-(2^31 - 1); non-finite -> 0 (flag it with :func:`valid_mask`)."""
    x = np.asarray(x, float)
    f = np.broadcast_to(np.asarray(f, int), x.shape)
    out = np.zeros(x.shape, dtype=np.int64)
    ok = np.isfinite(x)
    v = np.rint(np.ldexp(np.where(ok, x, 0.0), f))
    out[ok] = np.clip(v, -Q_MAX, Q_MAX)[ok].astype(np.int64)
    return out


def valid_mask(x, full_scale=None) -> int:
    """``in.valid`` of one sample: bit i set when x[i] is finite (and within +-full_scale[i])."""
    x = np.asarray(x, float)
    with np.errstate(invalid="ignore"):
        ok = np.isfinite(x) if full_scale is None else np.isfinite(x) & (np.abs(x) <= np.asarray(full_scale, float))
    return int(sum(1 << i for i in np.flatnonzero(ok)))


def range_code(full_scale, f) -> np.ndarray:
    """A sensor range in a reading's format: the nearest code, at most 2^31 (a range beyond
    the format's full scale accepts every code, INT32_MIN included); stored as int64."""
    r = np.ldexp(np.minimum(np.asarray(full_scale, float), 2.0 ** 62), np.asarray(f, int))
    return np.minimum(np.rint(r), 2.0 ** 31).astype(np.int64)


def mask_bits(mask: int, n: int) -> np.ndarray:
    """The ``n`` low bits of a validity mask as booleans (bit i: input i valid)."""
    return np.array([(int(mask) >> i) & 1 == 1 for i in range(n)], bool)


def from_fixed(q, f) -> np.ndarray:
    """Real values of Q-format integers ``q`` with ``f`` fraction bits: q 2^-f."""
    return np.ldexp(np.asarray(q, np.int64).astype(float), -np.asarray(f, int))


def rshift_round(acc, shift) -> np.ndarray:
    """``acc / 2^shift`` rounded half away from zero (int64, elementwise; as fq_rshift_q)."""
    acc = np.asarray(acc, np.int64)
    s = np.asarray(shift, np.int64)
    half = np.where(s > 0, np.left_shift(np.int64(1), np.maximum(s - 1, 0)), 0)
    pos = np.right_shift(acc + half, s)
    neg = -np.right_shift(half - acc, s)
    return np.where(acc >= 0, pos, neg)


def saturate(x, lim=Q_MAX) -> np.ndarray:
    """``x`` clipped to +-``lim`` (the 32-bit saturation of every stored result)."""
    return np.clip(np.asarray(x, np.int64), -np.asarray(lim, np.int64), np.asarray(lim, np.int64))


@dataclass
class Rows:
    """Row-scaled coefficient matrix: ``y_j = sat(rshift(sum_l q_jl x_l, shift_j))``."""

    q: np.ndarray            # (rows, n) int64 coefficient integers, |q| <= limit
    F: np.ndarray            # (rows,) accumulator fraction bits
    f_out: np.ndarray        # (rows,) output fraction bits (<= F)
    shift: np.ndarray        # (rows,) F - f_out, in [0, 62]
    effective: np.ndarray    # (rows, n) the coefficients actually applied, q 2^-(F - f_in)
    exact: np.ndarray        # (rows, n) the intended coefficients
    limit: int

    @property
    def error(self) -> np.ndarray:
        return self.effective - self.exact

    def apply(self, x, lim=Q_MAX) -> np.ndarray:
        acc = self.q @ np.asarray(x, np.int64)
        return saturate(rshift_round(acc, self.shift), lim)


def scale_rows(a, f_in, f_out, n_terms: int | None = None) -> Rows:
    """Quantise ``a`` (rows x n) for inputs with fraction bits ``f_in`` (n,) and outputs
    wanting ``f_out`` (rows,); an output format finer than its accumulator is coarsened."""
    a = np.atleast_2d(np.asarray(a, float))
    rows, n = a.shape
    f_in = np.asarray(f_in, int).reshape(n)
    f_out = np.asarray(f_out, int).reshape(rows).copy()
    if not np.all(np.isfinite(a)):
        raise FixedPointError("non-finite coefficient")
    nt = n if n_terms is None else int(n_terms)
    lim = coefficient_limit(nt)
    F = np.empty(rows, int)
    q = np.zeros((rows, n), np.int64)
    for j in range(rows):
        nz = a[j] != 0.0
        if not np.any(nz):
            F[j] = f_out[j]
            continue
        Fj = int(np.min(f_in[nz] + exact.floor_log2_array(lim / np.abs(a[j, nz]))))
        Fj = min(Fj, f_out[j] + MAX_SHIFT)
        while True:
            v = np.rint(np.ldexp(a[j], Fj - f_in))
            if np.max(np.abs(v)) <= lim:
                break
            Fj -= 1
        if Fj < f_out[j]:
            f_out[j] = Fj
        F[j] = Fj
        q[j] = v.astype(np.int64)
    eff = np.ldexp(q.astype(float), -(F[:, None] - f_in[None, :]))
    shift = F - f_out
    if np.any(shift < 0) or np.any(shift > MAX_SHIFT):
        raise FixedPointError("internal: shift out of range")          # pragma: no cover
    return Rows(q, F, f_out, shift, eff, a.copy(), lim)


# --------------------------------------------------------------------------- controller


@dataclass
class FixedController(fp.ChannelStatus):
    """The active law in 32-bit fixed point: tables, formats and the bit-exact step.

    Build with :meth:`from_coefficients` (``coef`` the double
    :class:`codegen.reference.ControllerCoefficients`, ``ranges`` from
    :mod:`harness.scaling`). State ``xp`` and ``u_prev`` are integers; :meth:`step` takes
    raw readings (``to_fixed(y, f_y)``) and returns raw commands.
    """

    coef: object
    f_y: np.ndarray
    f_r: np.ndarray
    f_xh: np.ndarray
    f_u: np.ndarray
    f_volts: np.ndarray
    f_xp: np.ndarray
    f_yp: np.ndarray
    f_up: np.ndarray
    R: Rows                  # innovation [I | -I] on [d; yp]
    Z: Rows                  # correction [I | M] on [xp; r]
    U: Rows                  # command [I | -KM] on [up; r] (KM = K M)
    V: Rows                  # volts diag(V_max) on u
    AB: Rows                 # prediction [A | B] on [xh; u]
    Y: Rows                  # predicted reading [C | D] on [xp; u]
    Kp: Rows                 # predicted command -K on xp
    yoff_q: np.ndarray
    umax_q: np.ndarray
    headroom: float
    xp: np.ndarray = field(default=None)
    u_prev: np.ndarray = field(default=None)
    yp: np.ndarray = field(default=None)
    up: np.ndarray = field(default=None)
    clipped: dict = field(default_factory=dict)
    yrange_q: np.ndarray = field(default=None)
    channels: object = field(default=None)

    @staticmethod
    def derived_ranges(coef, rng: dict) -> tuple:
        """(yp, up) ranges from the measured ones: |yp| <= |C| |xp| + |D| |u| (a reading less
        its offset), |up| <= |K| |xp| (the unsaturated command), componentwise upper bounds."""
        xp, u = np.asarray(rng["xp"], float), np.asarray(rng["u"], float)
        return mm(np.abs(coef.C), xp) + mm(np.abs(coef.D), u), mm(np.abs(coef.K), xp)

    @classmethod
    def from_coefficients(cls, coef, ranges: dict, headroom: float = HEADROOM) -> "FixedController":
        nx, p, m = coef.sizes
        rng = {k: np.asarray(ranges[k], float) for k in ("y", "r", "xh", "xp", "u")}
        yr = coef.y_range if coef.y_range is not None else np.full(p, np.inf)
        f_y = np.array([input_frac_bits(max(rng["y"][i], abs(coef.y_offset[i])), yr[i], headroom)
                        for i in range(p)])
        f_r = np.array([frac_bits(v, headroom) for v in rng["r"]])
        f_xh = np.array([frac_bits(v, headroom) for v in rng["xh"]])
        f_xp = np.array([frac_bits(v, headroom) for v in rng["xp"]])
        r_yp, r_up = cls.derived_ranges(coef, rng)
        f_yp = np.array([frac_bits(v, headroom) for v in r_yp])
        f_up = np.array([frac_bits(v, headroom) for v in r_up])
        f_u = np.full(m, frac_bits(coef.u_max, 1.0))
        f_volts = np.array([frac_bits(coef.u_max * abs(v), 1.0) for v in coef.V_max])
        Rm = np.hstack([np.eye(p), -np.eye(p)])
        Zm = np.hstack([np.eye(nx), coef.M])
        Um = np.hstack([np.eye(m), -coef.KM])
        ABm = np.hstack([coef.A, coef.B])
        Ym = np.hstack([coef.C, coef.D])
        for _ in range(64):                    # formats only get coarser: terminates
            R = scale_rows(Rm, np.concatenate([f_y, f_yp]), f_r, 2)
            Z = scale_rows(Zm, np.concatenate([f_xp, f_r]), f_xh, p + 1)
            U = scale_rows(Um, np.concatenate([f_up, f_r]), f_u, p + 1)
            V = scale_rows(np.diag(coef.V_max), f_u, f_volts, 1)
            AB = scale_rows(ABm, np.concatenate([f_xh, f_u]), f_xp, nx + m)
            Y = scale_rows(Ym, np.concatenate([f_xp, f_u]), f_yp, nx + m)
            Kp = scale_rows(-coef.K, f_xp, f_up, nx)
            new = (R.f_out, Z.f_out, U.f_out, V.f_out, AB.f_out, Y.f_out, Kp.f_out)
            old = (f_r, f_xh, f_u, f_volts, f_xp, f_yp, f_up)
            if all(np.array_equal(a, b) for a, b in zip(new, old)):
                break
            f_r, f_xh, f_u, f_volts, f_xp, f_yp, f_up = (np.minimum(a, b) for a, b in zip(new, old))
        else:                                   # pragma: no cover
            raise FixedPointError("fixed-point formats did not settle")
        yoff_q = to_fixed(coef.y_offset, f_y)
        # the limit rounded toward zero: |u| never exceeds the design's u_max
        umax_q = np.floor(np.ldexp(coef.u_max, f_u)).astype(np.int64)
        umax_q = np.minimum(umax_q, Q_MAX)
        obj = cls(coef, f_y, f_r, f_xh, f_u, f_volts, f_xp, f_yp, f_up, R, Z, U, V, AB, Y, Kp, yoff_q, umax_q,
                  float(headroom))
        obj.yrange_q = range_code(yr, f_y)
        obj.channels = fp.ChannelFaults(p, coef.fault_after)
        obj.reset()
        return obj

    @property
    def sizes(self):
        return self.coef.sizes

    def reset(self) -> None:
        self._zero()
        self.channels.reset()
        self.corrected = False
        self.clipped = {k: 0 for k in ("d", "r", "xh", "volts", "xp", "yp", "up")}

    def _zero(self) -> None:
        """Zero estimate and held command (so yp = 0 and up = 0 too), as the C zero_estimate."""
        nx, p, m = self.coef.sizes
        self.xp = np.zeros(nx, np.int64)
        self.u_prev = np.zeros(m, np.int64)
        self.yp = np.zeros(p, np.int64)
        self.up = np.zeros(m, np.int64)

    def _sat(self, name, x, lim=Q_MAX):
        s = saturate(x, lim)
        n = int(np.count_nonzero(s != x))
        if name is not None:
            self.clipped[name] += n
        self._clip_now |= n > 0
        return s

    def step_raw(self, y_q, valid: int | None = None, load=None, status_bits: int = 0) -> tuple:
        """Raw readings and the ``in.valid`` mask (default: all valid) -> (raw u, raw volts);
        as the generated C (output, then update), bit for bit (fault word in :attr:`word`).
        A gain-scheduled firmware (:class:`codegen.scheduled.ScheduledFixedModel`): ``load()``
        is called where its update loads new tables (after the prediction, before yp and up;
        or instead of the update when faulted), ``status_bits`` OR-ed into the word."""
        nx, p, m = self.coef.sizes
        y_q = np.asarray(y_q, np.int64)
        ok = mask_bits((1 << p) - 1 if valid is None else valid, p) & (np.abs(y_q) <= self.yrange_q)
        w = self.channels.check(ok)
        self._clip_now = False
        self.corrected = w == 0 and bool(np.all(ok))
        # output: r = (y - y_offset) - yp, u = sat(up - KM r) (r = 0 for a dropped sample)
        r = np.zeros(p, np.int64)
        if self.corrected:
            d = self._sat("d", y_q - self.yoff_q)
            r = self._sat("r", rshift_round(self.R.q @ np.concatenate([d, self.yp]), self.R.shift))
        v = rshift_round(self.U.q @ np.concatenate([self.up, r]), self.U.shift)
        u = saturate(v, self.umax_q)
        if np.any(u != v):
            w |= fp.STATUS_CMD_SAT
        w |= status_bits
        if w & fp.FAULT_HALT:                          # as the C: the bits that stop the law
            self._zero()
            if load is not None:
                load()
            self.channels.finish(w)
            return np.zeros(m, np.int64), np.zeros(m, np.int64)
        volts = self._sat("volts", rshift_round(self.V.q @ u, self.V.shift))
        if self._clip_now:
            w |= fp.FAULT_STATE_SAT
        # update: xh = xp + M r, xp = A xh + B u, yp = C xp + D u, up = -K xp
        xh = self._sat("xh", rshift_round(self.Z.q @ np.concatenate([self.xp, r]), self.Z.shift))
        self.xp = self._sat("xp", rshift_round(self.AB.q @ np.concatenate([xh, u]), self.AB.shift))
        if load is not None:
            load()
        self.yp = self._sat("yp", rshift_round(self.Y.q @ np.concatenate([self.xp, u]), self.Y.shift))
        self.up = self._sat("up", rshift_round(self.Kp.q @ self.xp, self.Kp.shift))
        if self._clip_now:
            w |= fp.FAULT_STATE_SAT
        self.u_prev = u
        self.channels.finish(w)
        return u.copy(), volts

    def inputs(self, y) -> tuple:
        """(raw readings, in.valid) of readings in sensor units, as a converter gives them."""
        return to_fixed(y, self.f_y), valid_mask(y, self.coef.y_range)

    def step(self, y) -> np.ndarray:
        """Readings in sensor units -> command u (float), through the integer law."""
        u, _ = self.step_raw(*self.inputs(y))
        return from_fixed(u, self.f_u)

    def formats(self) -> dict:
        return {"y": self.f_y.tolist(), "r": self.f_r.tolist(), "xh": self.f_xh.tolist(),
                "u": self.f_u.tolist(), "volts": self.f_volts.tolist(), "xp": self.f_xp.tolist(),
                "yp": self.f_yp.tolist(), "up": self.f_up.tolist()}

    def local_errors(self, xmax: dict) -> np.ndarray:
        """Per-step local error bound w (p + nx + m + nx) for :func:`reference.propagate_controller_error`.

        ``xmax``: componentwise maxima of the reference's signals on the sequence
        (keys ``y``, ``d``, ``r``, ``xh``, ``u``, ``xp``; yp and up bounded from xp and u).
        The innovation carries the error of yp (coefficients and rounding), the command that
        of up and of the command row [I | -KM]."""
        lsb = lambda f: np.ldexp(1.0, -np.asarray(f, int))          # noqa: E731
        yp_max, up_max = self.derived_ranges(self.coef, xmax)
        w_yp = mm(np.abs(self.Y.error), np.concatenate([xmax["xp"], xmax["u"]])) + 0.5 * lsb(self.f_yp)
        w_r = (w_yp + mm(np.abs(self.R.error), np.concatenate([xmax["d"], yp_max]))
               + np.abs(from_fixed(self.yoff_q, self.f_y) - self.coef.y_offset)
               + 0.5 * lsb(self.f_y) + 0.5 * lsb(self.f_r))
        w_z = mm(np.abs(self.Z.error), np.concatenate([xmax["xp"], xmax["r"]])) + 0.5 * lsb(self.f_xh)
        umax_err = np.abs(self.coef.u_max - from_fixed(self.umax_q, self.f_u))
        w_up = mm(np.abs(self.Kp.error), xmax["xp"]) + 0.5 * lsb(self.f_up)
        w_u = (np.abs(np.diag(self.U.effective[:, :len(w_up)])) * w_up
               + mm(np.abs(self.U.error), np.concatenate([up_max, xmax["r"]])) + 0.5 * lsb(self.f_u) + umax_err)
        w_x = mm(np.abs(self.AB.error), np.concatenate([xmax["xh"], xmax["u"]])) + 0.5 * lsb(self.f_xp)
        return np.concatenate([w_r, w_z, w_u, w_x])

    def volts_error(self, bound_u: np.ndarray) -> np.ndarray:
        """Bound on the volts from the command bound: V_max e_u + coefficient and rounding terms."""
        vmax = np.abs(self.coef.V_max)
        return (vmax * bound_u + np.abs(np.diag(self.V.error)) * self.coef.u_max
                + 0.5 * np.ldexp(1.0, -self.f_volts))


# --------------------------------------------------------------------------- shunt


@dataclass
class FixedShunt(fp.ChannelStatus):
    """The synthetic inductors in 32-bit fixed point (one TDF-II biquad per shunt).

    Per shunt j three row-scaled sums: ``i = sat(b0 v + z1, i_max)``,
    ``z1' = b1 v - a1 i + z2``, ``z2' = b2 v - a2 i``.
    """

    coef: object
    f_v: np.ndarray
    f_i: np.ndarray
    f_z1: np.ndarray
    f_z2: np.ndarray
    rows: list                # per shunt: (Rows 0 on [v, z1], Rows 1 on [v, i, z2], Rows 2 on [v, i])
    imax_q: np.ndarray
    headroom: float
    z1: np.ndarray = field(default=None)
    z2: np.ndarray = field(default=None)
    clipped: dict = field(default_factory=dict)
    vrange_q: np.ndarray = field(default=None)
    channels: object = field(default=None)
    off_rows: list = None     # a scheduled shunt: the off law's rows (its z1 in f_z1_off), else None
    f_z1_off: np.ndarray = None
    region: object = None     # design.shunt_schedule.Region on integer codes (f_sched fraction bits)
    f_sched: tuple = None     # fraction bits of the scheduling inputs (lambda, temperature)
    connected: bool = True
    switches: int = 0

    @classmethod
    def from_coefficients(cls, coef, ranges: dict, headroom: float = HEADROOM) -> "FixedShunt":
        ns = coef.n
        vr = coef.v_range if coef.v_range is not None else np.full(ns, np.inf)
        f_v = np.array([input_frac_bits(v, vr[j], headroom) for j, v in enumerate(np.asarray(ranges["v"], float))])
        f_i = np.array([frac_bits(v, 1.0) for v in coef.i_max])
        f_z1 = np.array([frac_bits(v, headroom) for v in np.asarray(ranges["z1"], float)])
        f_z2 = np.array([frac_bits(v, headroom) for v in np.asarray(ranges["z2"], float)])
        for _ in range(64):
            rows = []
            for j in range(ns):
                b0, b1, b2, a1, a2 = coef.sos[j]
                r0 = scale_rows([[b0, 1.0]], [f_v[j], f_z1[j]], [f_i[j]], 2)
                r1 = scale_rows([[b1, -a1, 1.0]], [f_v[j], f_i[j], f_z2[j]], [f_z1[j]], 3)
                r2 = scale_rows([[b2, -a2]], [f_v[j], f_i[j]], [f_z2[j]], 2)
                rows.append((r0, r1, r2))
            new_i = np.array([r[0].f_out[0] for r in rows])
            new_z1 = np.array([r[1].f_out[0] for r in rows])
            new_z2 = np.array([r[2].f_out[0] for r in rows])
            if (np.array_equal(new_i, f_i) and np.array_equal(new_z1, f_z1) and np.array_equal(new_z2, f_z2)):
                break
            f_i, f_z1, f_z2 = np.minimum(new_i, f_i), np.minimum(new_z1, f_z1), np.minimum(new_z2, f_z2)
        else:                                   # pragma: no cover
            raise FixedPointError("fixed-point formats of the shunts did not settle")
        imax_q = np.minimum(np.floor(np.ldexp(coef.i_max, f_i)), Q_MAX).astype(np.int64)
        obj = cls(coef, f_v, f_i, f_z1, f_z2, rows, imax_q, float(headroom))
        obj.vrange_q = range_code(vr, f_v)
        obj.channels = fp.ChannelFaults(ns, coef.fault_after)
        if coef.region is not None:
            obj._schedule(coef)
        obj.reset()
        return obj

    def _schedule(self, coef) -> None:
        """The off law's rows (z1 = g v + i: its format from the voltage format's full scale) and
        the region's nodes and hysteresis as integer codes of the scheduling inputs' formats
        (:data:`INPUT_RANGE_HEADROOM` over the largest node)."""
        from flutterquell.design.shunt_region import Region
        ns = coef.n
        fs_v = full_scale(self.f_v)
        self.f_z1_off = np.array([frac_bits(abs(coef.sos_off[j, 1]) * fs_v[j] + coef.i_max[j], 1.0)
                                  for j in range(ns)])
        rows = []
        for j in range(ns):
            b0, b1, b2, a1, a2 = coef.sos_off[j]
            r0 = scale_rows([[b0, 1.0]], [self.f_v[j], self.f_z1_off[j]], [self.f_i[j]], 2)
            r1 = scale_rows([[b1, -a1, 1.0]], [self.f_v[j], self.f_i[j], self.f_z2[j]], [self.f_z1_off[j]], 3)
            r2 = scale_rows([[b2, -a2]], [self.f_v[j], self.f_i[j]], [self.f_z2[j]], 2)
            if r0.f_out[0] != self.f_i[j] or r1.f_out[0] != self.f_z1_off[j]:
                raise FixedPointError(f"shunt {j}: the off law does not fit the current and state formats")
            rows.append((r0, r1, r2))
        self.off_rows = rows
        r = coef.region
        f_l = frac_bits(float(np.max(np.abs(r.lam))), INPUT_RANGE_HEADROOM)
        f_t = frac_bits(float(max(np.max(np.abs(r.T)), 1e-300)), INPUT_RANGE_HEADROOM)
        code = lambda x, f: int(np.asarray(to_fixed(np.asarray([float(x)]), f))[0])   # noqa: E731
        self.f_sched = (f_l, f_t)
        self.region = Region(np.array([code(x, f_l) for x in r.lam], np.int64),
                             np.array([code(x, f_t) for x in r.T], np.int64), r.cell_on,
                             np.int64(code(r.h_lam, f_l)), np.int64(code(r.h_T, f_t)))
        self.sched_in = (0, False, 0, False)

    def set_schedule_raw(self, lam_q: int, lam_valid, T_q: int, T_valid) -> None:
        """The scheduling inputs as codes of :attr:`f_sched` (the C ``set_schedule``)."""
        if self.region is not None:
            self.sched_in = (int(lam_q), bool(lam_valid), int(T_q), bool(T_valid))
            self._pending = True

    def set_operating_point(self, lam: float, T: float, lam_valid: bool = True, T_valid: bool = True) -> None:
        """The scheduling inputs in physical units, rounded to their formats (a non-finite one: invalid)."""
        if self.region is None:
            return
        ok_l, ok_t = bool(lam_valid) and np.isfinite(lam), bool(T_valid) and np.isfinite(T)
        lq = int(to_fixed(np.array([lam]), self.f_sched[0])[0]) if ok_l else 0
        tq = int(to_fixed(np.array([T]), self.f_sched[1])[0]) if ok_t else 0
        self.set_schedule_raw(lq, ok_l, tq, ok_t)

    def reset(self) -> None:
        self.z1 = np.zeros(self.coef.n, np.int64)
        self.z2 = np.zeros(self.coef.n, np.int64)
        self.channels.reset()
        self.clipped = {"z1": 0, "z2": 0}
        self._pending = False
        if self.region is not None:
            self.connected = self.region.next_connected(False, *self.sched_in)

    def step_raw(self, v_q, valid: int | None = None) -> np.ndarray:
        """Raw voltages and ``in.valid`` (default: all valid) -> raw currents, as the C code."""
        v_q = np.asarray(v_q, np.int64)
        ns = self.coef.n
        ok = mask_bits((1 << ns) - 1 if valid is None else valid, ns) & (np.abs(v_q) <= self.vrange_q)
        if self.region is not None and self._pending:
            self._pending = False
            c = self.region.next_connected(self.connected, *self.sched_in)
            if c != self.connected:
                self.connected, self.switches = c, self.switches + 1
                self.z1[:] = 0; self.z2[:] = 0
        w = self.channels.check(ok)
        if not self.connected:
            w |= fp.SHUNT_STATUS_OFF
        out = np.zeros(ns, np.int64)
        for j, (r0, r1, r2) in enumerate(self.rows if self.connected else self.off_rows):
            if not ok[j]:
                self.z1[j] = self.z2[j] = 0
                continue
            a0 = int(rshift_round(r0.q @ np.array([v_q[j], self.z1[j]], np.int64), r0.shift)[0])
            i = int(saturate(a0, self.imax_q[j]))
            a1 = int(rshift_round(r1.q @ np.array([v_q[j], i, self.z2[j]], np.int64), r1.shift)[0])
            a2 = int(rshift_round(r2.q @ np.array([v_q[j], i], np.int64), r2.shift)[0])
            z1, z2 = int(saturate(a1)), int(saturate(a2))
            w |= fp.STATUS_CMD_SAT if i != a0 else 0
            w |= fp.FAULT_STATE_SAT if (z1 != a1 or z2 != a2) else 0
            self.clipped["z1"] += int(z1 != a1)
            self.clipped["z2"] += int(z2 != a2)
            self.z1[j], self.z2[j] = z1, z2
            out[j] = i
        self.channels.finish(w)
        return out

    def inputs(self, v) -> tuple:
        return to_fixed(v, self.f_v), valid_mask(v, self.coef.v_range)

    def step(self, v) -> np.ndarray:
        return from_fixed(self.step_raw(*self.inputs(v)), self.f_i)

    def formats(self) -> dict:
        out = {"v": self.f_v.tolist(), "i": self.f_i.tolist(), "z1": self.f_z1.tolist(), "z2": self.f_z2.tolist()}
        if self.region is not None:
            out["z1_off"] = self.f_z1_off.tolist()
        return out

    def table(self, off: bool = False) -> tuple:
        """(coefficients (ns, 7): b0, e1, b1, -a1, e2, b2, -a2; shifts (ns, 3)); ``off``: the off law's."""
        rows = self.off_rows if off else self.rows
        q = np.array([[r0.q[0, 0], r0.q[0, 1], r1.q[0, 0], r1.q[0, 1], r1.q[0, 2], r2.q[0, 0], r2.q[0, 1]]
                      for r0, r1, r2 in rows], np.int64)
        s = np.array([[r0.shift[0], r1.shift[0], r2.shift[0]] for r0, r1, r2 in rows], np.int64)
        return q, s

    def local_errors_off(self, v_peak) -> np.ndarray:
        """(3, ns) local error bounds of the off law's sums, for voltages up to ``v_peak`` (its z1 is
        at most g v + i_max, its z2 zero)."""
        g = np.abs(self.coef.sos_off[:, 1])
        vp = np.asarray(v_peak, float)
        xmax = {"v": vp, "z1": g * vp + self.coef.i_max, "z2": np.zeros(self.coef.n), "i": self.coef.i_max}
        return self.local_errors(xmax, off=True)

    def local_errors(self, xmax: dict, off: bool = False) -> np.ndarray:
        """(3, ns) local error bounds of the three sums (coefficients, rounding, input, limit)."""
        w = np.zeros((3, self.coef.n))
        lsb = lambda f: math.ldexp(1.0, -int(f))                   # noqa: E731
        sos = self.coef.sos_off if off else self.coef.sos
        f_z1 = self.f_z1_off if off else self.f_z1
        for j, (r0, r1, r2) in enumerate(self.off_rows if off else self.rows):
            vin = 0.5 * lsb(self.f_v[j])                              # input quantisation
            b0, b1, b2 = sos[j, 0], sos[j, 1], sos[j, 2]
            vm, zm1, zm2, im = xmax["v"][j], xmax["z1"][j], xmax["z2"][j], xmax["i"][j]
            imax_err = abs(self.coef.i_max[j] - math.ldexp(float(self.imax_q[j]), -int(self.f_i[j])))
            w[0, j] = (abs(r0.error[0, 0]) * vm + abs(r0.error[0, 1]) * zm1 + abs(b0) * vin
                       + 0.5 * lsb(self.f_i[j]) + imax_err)
            w[1, j] = (abs(r1.error[0, 0]) * vm + abs(r1.error[0, 1]) * im + abs(r1.error[0, 2]) * zm2
                       + abs(b1) * vin + 0.5 * lsb(f_z1[j]))
            w[2, j] = (abs(r2.error[0, 0]) * vm + abs(r2.error[0, 1]) * im + abs(b2) * vin
                       + 0.5 * lsb(self.f_z2[j]))
        return w
