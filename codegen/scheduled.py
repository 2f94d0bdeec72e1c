"""Gain-scheduled firmware: the grid tables and the firmware's interpolation, replayed exactly.

A scheduled design (design.json ``schedule``, :mod:`design.schedule`) has one law per point of
a lambda x temperature grid (lambda-major, ``points[i * n_T + j]``), all in the same state
coordinates. The firmware stores every point's tables ``const`` (in the numeric type) and
``<prefix>_update`` blends them bilinearly into the law's working tables (in the state) when
``<prefix>_set_schedule`` gave new scheduling inputs; ``<prefix>_output`` is the fixed-gain
output on those working tables, so its multiply-adds do not change.

The rule (that of :mod:`design.scheduled_law`): each input is clipped to its grid range (never
extrapolated) with a status bit; an invalid or non-finite input selects the most robust gain
set (``schedule.robust_index``) with a status bit. Floating point, per axis::

    x_c = min(max(x, lo), hi);   s = (x_c - lo) * scale,  scale = (n - 1) / (hi - lo) (stored)
    i   = min(floor(s), n - 2);  f = min(s - i, 1)

and the weights ``(1 - f_l)(1 - f_T)``, ``f_l (1 - f_T)``, ``(1 - f_l) f_T``, ``f_l f_T`` of the
points (i, j), (i + 1, j), (i, j + 1), (i + 1, j + 1); every entry
``t = ((w0 t0 + w1 t1) + w2 t2) + w3 t3``; then ``KM = K M`` (fq_dot order). Every operation is
one IEEE operation of the numeric type, replayed here in numpy of the same width
(:class:`ScheduledCoefficients`), so the reference holds the firmware's working tables bit for
bit and the fixed-gain error bound of :mod:`codegen.reference` applies to a held operating point.

Fixed point: the inputs are 32-bit integers with ``<P>_LAMBDA_FRAC`` / ``<P>_TEMPERATURE_FRAC``
fraction bits; the weights are Q(:data:`WEIGHT_FRAC`) integers (:func:`fixed_weights`) and the
blend is exact in 64 bits, rounded once (:mod:`codegen.fixed_point`).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flutterquell.design import exact, footprint

from . import reference as ref

STATUS_LAMBDA_CLIPPED = 1 << 0
STATUS_T_CLIPPED = 1 << 1
STATUS_INPUT_INVALID = 1 << 2
"""Scheduling status bits (``out.schedule``), the values of :mod:`design.scheduled_law`."""
STATUS_SCHEDULE = 0x8000
"""Bit 15 of the fault word: some scheduling status bit is set (status: the law runs on)."""
NAMES = ("A", "B", "C", "D", "K", "M", "y_offset")
TEST_POINT = (0.37, 0.61)
"""Where the test vectors hold the operating point: these fractions of the lambda and T ranges
(inside a cell, all four weights non-zero on a 3 x 3 grid, a 3 x 2 grid too)."""
WEIGHT_FRAC = 15
"""Fraction bits of the fixed-point cell fractions (Q15, 0 .. 2^15); the four weights are Q30."""


def status_cases(lo_l, hi_l, lo_t, hi_t) -> list:
    """(lambda, lambda_valid, T, T_valid, label) cases of the test runner's schedule check."""
    mid_l, mid_t = lo_l + TEST_POINT[0] * (hi_l - lo_l), lo_t + TEST_POINT[1] * (hi_t - lo_t)
    return [(mid_l, 1, mid_t, 1, "inside"), (lo_l, 1, lo_t, 1, "lower corner"), (hi_l, 1, hi_t, 1, "upper corner"),
            (lo_l - 0.5 * (hi_l - lo_l), 1, mid_t, 1, "lambda below"), (hi_l * 2.0, 1, mid_t, 1, "lambda above"),
            (mid_l, 1, hi_t + 0.5 * (hi_t - lo_t) + 1.0, 1, "T above"),
            (hi_l * 2.0, 1, lo_t - 1.0, 1, "both clipped"), (mid_l, 0, mid_t, 1, "lambda invalid"),
            (mid_l, 1, mid_t, 0, "T invalid"), (math.nan, 1, mid_t, 1, "lambda NaN"),
            (mid_l, 1, math.inf, 1, "T infinite")]


@dataclass
class Axis:
    """One scheduling input's grid as the firmware stores it (values in the numeric type)."""

    lo: float
    hi: float
    n: int
    scale: float            # (n - 1) / (hi - lo), stored


@dataclass
class ScheduledCoefficients:
    """The grid tables as stored (``tables[name]``: (points, ...) arrays), the axes, the robust
    index, and the firmware's blend (:meth:`at`) in the numeric type."""

    numeric_type: str
    lam: Axis
    temp: Axis
    tables: dict
    robust: int
    base: ref.ControllerCoefficients      # the single-point law's limits, ranges, period

    @classmethod
    def from_design(cls, design: dict, numeric_type: str, base: ref.ControllerCoefficients):
        s = design["schedule"]
        pts = s["points"]
        tables = {k: np.array([ref.stored(np.asarray(p[k], float), numeric_type) for p in pts]) for k in NAMES}
        axes = []
        for key in ("lambda", "temperature"):
            lo, hi, n = float(s[key]["lo"]), float(s[key]["hi"]), int(s[key]["n"])
            axes.append(Axis(float(ref.stored(lo, numeric_type)), float(ref.stored(hi, numeric_type)), n,
                             float(ref.stored((n - 1) / (hi - lo), numeric_type))))
        return cls(numeric_type, axes[0], axes[1], tables, int(s["robust_index"]), base)

    @property
    def n_points(self) -> int:
        return self.lam.n * self.temp.n

    def _t(self, x):
        """A number as the firmware's type (numpy scalar)."""
        return np.float32(x) if self.numeric_type == "float" else np.float64(x)

    def _axis(self, x, ax: Axis) -> tuple:
        """(cell, fraction, clipped) as the C code computes them, in the numeric type."""
        t = self._t
        x = t(x)
        lo, hi = t(ax.lo), t(ax.hi)
        clipped = 0
        if x < lo:
            x, clipped = lo, 1
        elif x > hi:
            x, clipped = hi, 1
        s = (x - lo) * t(ax.scale)
        i = min(int(s), ax.n - 2)
        f = s - t(i)
        if f > t(1.0):
            f = t(1.0)
        return i, f, clipped

    def weights(self, lam, lam_valid, T, T_valid) -> tuple:
        """(four point indices, four weights in the numeric type, status bits)."""
        t = self._t
        ok = bool(lam_valid) and bool(T_valid) and math.isfinite(float(lam)) and math.isfinite(float(T))
        if not ok:
            r = self.robust
            return (r, r, r, r), (t(1.0), t(0.0), t(0.0), t(0.0)), STATUS_INPUT_INVALID
        i, fl, cl = self._axis(lam, self.lam)
        j, ft, ct = self._axis(T, self.temp)
        nt = self.temp.n
        one = t(1.0)
        gl, gt = one - fl, one - ft
        idx = (i * nt + j, (i + 1) * nt + j, i * nt + j + 1, (i + 1) * nt + j + 1)
        w = (gl * gt, fl * gt, gl * ft, fl * ft)
        return idx, w, (STATUS_LAMBDA_CLIPPED if cl else 0) | (STATUS_T_CLIPPED if ct else 0)

    def blend(self, name: str, idx, w) -> np.ndarray:
        """``((w0 t0 + w1 t1) + w2 t2) + w3 t3`` entrywise, in the numeric type."""
        dt = np.float32 if self.numeric_type == "float" else np.float64
        T = self.tables[name].astype(dt)
        acc = np.asarray(w[0], dt) * T[idx[0]]
        for k in (1, 2, 3):
            acc = acc + np.asarray(w[k], dt) * T[idx[k]]
        return acc.astype(float)

    def km(self, K, M) -> np.ndarray:
        """K M as the firmware computes it: fq_dot of each row of K with each column of M."""
        m, nx = K.shape
        p = M.shape[1]
        out = np.zeros((m, p))
        for i in range(m):
            for k in range(p):
                out[i, k] = float(fq_dot(K[i], M[:, k], self.numeric_type))
        return out

    def at(self, lam, lam_valid, T, T_valid) -> tuple:
        """(the working tables as :class:`codegen.reference.ControllerCoefficients`, status bits)
        after ``set_schedule(lam, lam_valid, T, T_valid)`` and the next update (or reset)."""
        idx, w, st = self.weights(lam, lam_valid, T, T_valid)
        t = {k: self.blend(k, idx, w) for k in NAMES}
        km = self.km(t["K"], t["M"])
        import dataclasses
        cc = dataclasses.replace(self.base, A=t["A"], B=t["B"], C=t["C"], D=t["D"], K=t["K"], M=t["M"],
                                 y_offset=t["y_offset"], KM=km)
        return cc, st

    def point(self, k: int) -> ref.ControllerCoefficients:
        """Grid point ``k``'s own law (its stored tables, KM in double as the fixed-gain law)."""
        import dataclasses
        t = {n: self.tables[n][k] for n in NAMES}
        return dataclasses.replace(self.base, KM=ref.stored(exact.table(t["K"], t["M"]), self.numeric_type), **t)

    def test_point(self) -> tuple:
        """(lambda, T) of the test vectors (:data:`TEST_POINT`), rounded to the numeric type."""
        lam = self.lam.lo + TEST_POINT[0] * (self.lam.hi - self.lam.lo)
        T = self.temp.lo + TEST_POINT[1] * (self.temp.hi - self.temp.lo)
        return float(self._t(lam)), float(self._t(T))

    def union_structure(self) -> dict:
        """The structural zeros of every grid point (what no point needs is not stored)."""
        return footprint.structure(*(self.tables[k] for k in ("C", "D", "y_offset")))


def fq_dot(a, x, numeric_type: str):
    """fq_util.h's fq_dot_d / fq_dot_f: four interleaved partial sums, (s0 + s2) + (s1 + s3)."""
    dt = np.float32 if numeric_type == "float" else np.float64
    a, x = np.asarray(a, dt), np.asarray(x, dt)
    n = len(a)
    s = [dt(0.0)] * 4
    n4 = n // 4
    for k in range(n4):
        for c in range(4):
            s[c] = dt(s[c] + dt(a[4 * k + c] * x[4 * k + c]))
    for k in range(4 * n4, n):
        s[0] = dt(s[0] + dt(a[k] * x[k]))
    return dt(dt(s[0] + s[2]) + dt(s[1] + s[3]))


def multiply_adds(nx: int, p: int, m: int, st: dict) -> int:
    """Multiply-adds of one table load: 4 per stored working-table entry, and K M."""
    return 4 * footprint.point_entries(nx, p, m, "float", st) + m * p * nx


def grid_json(design: dict) -> dict:
    """The manifest's ``schedule`` entry: the grid, the robust index, the status bits."""
    s = design["schedule"]
    return {"lambda": {k: s["lambda"][k] for k in ("lo", "hi", "n", "breakpoints")},
            "temperature_K": {k: s["temperature"][k] for k in ("lo", "hi", "n", "breakpoints")},
            "distribution": s["distribution"], "order": "lambda-major: points[i * n_temperature + j]",
            "robust_index": int(s["robust_index"]),
            "within_authority": [bool(p["within_authority"]) for p in s["points"]],
            "status_bits": {"lambda_clipped": STATUS_LAMBDA_CLIPPED, "temperature_clipped": STATUS_T_CLIPPED,
                            "input_invalid_robust_set": STATUS_INPUT_INVALID},
            "fault_word_bit": STATUS_SCHEDULE, "interpolation": "bilinear, clipped to the grid, in <prefix>_update",
            "latency": "inputs given before <prefix>_update of sample k are used from <prefix>_output of sample k+1"}


# --------------------------------------------------------------------------- fixed point

FIXED_TABLES = ("M", "NKM", "AB", "YC", "YD", "NK", "y_offset")
"""The fixed-point working tables (names of the C state members and of the ``<prefix>_G_*`` grids)."""
INPUT_HEADROOM = 2.0
"""Full scale of a fixed-point scheduling input over the largest grid magnitude: an input up to
twice the grid's top is represented (anything beyond is clipped to the grid anyway)."""


@dataclass
class FixedAxis:
    """One scheduling input in fixed point: fraction bits, grid ends as codes, and the reciprocal
    ``inv = ceil(2^shift (n - 1) / (hi_q - lo_q)) < 2^32`` that turns the offset into the cell
    coordinate ``s = (x - lo) inv / 2^shift`` (no division in the firmware: a 32 x 32-bit product)."""

    frac: int
    lo_q: int
    hi_q: int
    n: int
    inv: int
    shift: int

    @classmethod
    def of(cls, ax: Axis) -> "FixedAxis":
        from . import fixed_point as fx
        f = fx.frac_bits(max(abs(ax.lo), abs(ax.hi)), INPUT_HEADROOM)
        lo_q, hi_q = int(fx.to_fixed(ax.lo, f)), int(fx.to_fixed(ax.hi, f))
        span = hi_q - lo_q
        if span <= 0:
            raise ValueError(f"the grid range {ax.lo:g} .. {ax.hi:g} is empty in its fixed-point format")
        shift = 63
        while shift > WEIGHT_FRAC and -(-((ax.n - 1) << shift) // span) >= 2 ** 32:
            shift -= 1
        inv = -(-((ax.n - 1) << shift) // span)
        return cls(f, lo_q, hi_q, ax.n, inv, shift)

    def cell(self, x_q: int) -> tuple:
        """(cell, Q15 fraction, clipped) of the input code ``x_q``, as the C code (integers)."""
        clipped = 0
        x = int(x_q)
        if x < self.lo_q:
            x, clipped = self.lo_q, 1
        elif x > self.hi_q:
            x, clipped = self.hi_q, 1
        prod = (x - self.lo_q) * self.inv              # < 2^31 * 2^32: a uint64 product
        i = prod >> self.shift
        if i >= self.n - 1:
            return self.n - 2, 1 << WEIGHT_FRAC, clipped
        return i, (prod >> (self.shift - WEIGHT_FRAC)) & ((1 << WEIGHT_FRAC) - 1), clipped


def fixed_weights(lam: FixedAxis, temp: FixedAxis, robust: int, lam_q: int, lam_valid, T_q: int, T_valid) -> tuple:
    """(four point indices, four Q30 weights summing to exactly 2^30, status bits)."""
    if not (lam_valid and T_valid):
        return (robust,) * 4, (1 << (2 * WEIGHT_FRAC), 0, 0, 0), STATUS_INPUT_INVALID
    one = 1 << WEIGHT_FRAC
    i, fl, cl = lam.cell(lam_q)
    j, ft, ct = temp.cell(T_q)
    nt = temp.n
    idx = (i * nt + j, (i + 1) * nt + j, i * nt + j + 1, (i + 1) * nt + j + 1)
    w = ((one - fl) * (one - ft), fl * (one - ft), (one - fl) * ft, fl * ft)
    return idx, w, (STATUS_LAMBDA_CLIPPED if cl else 0) | (STATUS_T_CLIPPED if ct else 0)


def fixed_blend(grid: np.ndarray, idx, w) -> np.ndarray:
    """``rshift_round(sum_k w_k q_k, 30)`` entrywise (exact in 64 bits: |sum| <= 2^30 max|q|)."""
    from . import fixed_point as fx
    acc = sum(np.int64(wk) * grid[k].astype(np.int64) for k, wk in zip(idx, w))
    return fx.rshift_round(acc, 2 * WEIGHT_FRAC)


def _requantised(rows, a, f_in) -> np.ndarray:
    """The integers of ``a`` in the scaling of ``rows`` (its accumulator formats F_j, inputs f_in)."""
    e = rows.F[:, None] - np.asarray(f_in, int)[None, :]
    q = np.rint(np.ldexp(np.atleast_2d(np.asarray(a, float)), e)).astype(np.int64)
    if np.any(np.abs(q) > rows.limit):
        raise ValueError("internal: a grid point exceeds its row scaling")      # pragma: no cover
    return q


def fixed_law_reals(S: "ScheduledCoefficients", pts: list, idx, w) -> ref.ControllerCoefficients:
    """The law a fixed-point scheduled firmware approximates at weights ``w`` (Q30) of points
    ``idx``: every stored table blended as reals, K M included (the fixed firmware blends the
    points' K M tables; double and float compute K M of the blended K and M)."""
    import dataclasses
    wr = [float(x) * 2.0 ** (-2 * WEIGHT_FRAC) for x in w]
    real = {k: sum(wk * getattr(pts[i], k) for i, wk in zip(idx, wr))
            for k in ("A", "B", "C", "D", "K", "M", "y_offset", "KM")}
    return dataclasses.replace(S.base, **real)


def fixed_law_at(S: "ScheduledCoefficients", lam: float, T: float) -> ref.ControllerCoefficients:
    """:func:`fixed_law_reals` at physical inputs (lambda, T K), both valid, as the firmware codes them."""
    from . import fixed_point as fx
    la, ta = FixedAxis.of(S.lam), FixedAxis.of(S.temp)
    lq, tq = int(fx.to_fixed(lam, la.frac)), int(fx.to_fixed(T, ta.frac))
    idx, w, _ = fixed_weights(la, ta, S.robust, lq, 1, tq, 1)
    return fixed_law_reals(S, [S.point(k) for k in range(S.n_points)], idx, w)


class FixedSchedule:
    """The fixed-point gain schedule: one row scaling for every grid point (chosen from the
    entrywise largest |coefficient| over the grid, so every point's integers fit), each point's
    integer tables, the axes, and :meth:`controller_at` -- the bit-exact
    :class:`codegen.fixed_point.FixedController` on the blended tables at an operating point."""

    def __init__(self, design: dict, base, ranges: dict, headroom: float):
        import dataclasses

        from . import fixed_point as fx
        S = ScheduledCoefficients.from_design(design, "double", base)
        self.S = S
        pts = [S.point(k) for k in range(S.n_points)]
        env = {k: np.max(np.array([np.abs(getattr(p, k)) for p in pts]), axis=0)
               for k in ("A", "B", "C", "D", "K", "M", "y_offset", "KM")}
        self.envelope = dataclasses.replace(base, **env)
        F = fx.FixedController.from_coefficients(self.envelope, ranges, headroom)
        self.F = F
        nx, p, m = base.sizes
        f_z, f_u_in = np.concatenate([F.f_xp, F.f_r]), np.concatenate([F.f_up, F.f_r])
        f_ab, f_y = np.concatenate([F.f_xh, F.f_u]), np.concatenate([F.f_xp, F.f_u])
        self.grid = {k: [] for k in FIXED_TABLES}
        for c in pts:
            self.grid["M"].append(_requantised(F.Z, np.hstack([np.eye(nx), c.M]), f_z)[:, nx:])
            self.grid["NKM"].append(_requantised(F.U, np.hstack([np.eye(m), -c.KM]), f_u_in)[:, m:])
            ab = _requantised(F.AB, np.hstack([c.A, c.B]), f_ab)
            self.grid["AB"].append(ab)
            yy = _requantised(F.Y, np.hstack([c.C, c.D]), f_y)
            self.grid["YC"].append(yy[:, :nx])
            self.grid["YD"].append(yy[:, nx:])
            self.grid["NK"].append(_requantised(F.Kp, -c.K, F.f_xp))
            self.grid["y_offset"].append(fx.to_fixed(c.y_offset, F.f_y))
        self.grid = {k: np.array(v, np.int64) for k, v in self.grid.items()}
        self.pts = pts
        self.lam, self.temp = FixedAxis.of(S.lam), FixedAxis.of(S.temp)

    def inputs(self, lam: float, T: float) -> tuple:
        """(lambda code, temperature code) of physical inputs (round, saturate)."""
        from . import fixed_point as fx
        return int(fx.to_fixed(lam, self.lam.frac)), int(fx.to_fixed(T, self.temp.frac))

    def weights(self, lam_q, lam_valid, T_q, T_valid) -> tuple:
        return fixed_weights(self.lam, self.temp, self.S.robust, lam_q, lam_valid, T_q, T_valid)

    def controller_at(self, lam_q: int, lam_valid, T_q: int, T_valid) -> tuple:
        """(bit-exact FixedController on the blended integer tables, the double reference
        coefficients it approximates: every table, K M included, blended with the same weights
        as reals, status bits)."""
        import copy
        import dataclasses

        idx, w, st = self.weights(lam_q, lam_valid, T_q, T_valid)
        q = {k: fixed_blend(self.grid[k], idx, w) for k in FIXED_TABLES}
        cc = fixed_law_reals(self.S, self.pts, idx, w)
        F = copy.deepcopy(self.F)
        F.coef = cc
        nx, p, m = cc.sizes

        def rows(r, qn, exact_m, f_in):
            eff = np.ldexp(qn.astype(float), -(r.F[:, None] - np.asarray(f_in, int)[None, :]))
            return dataclasses.replace(r, q=qn, effective=eff, exact=np.atleast_2d(exact_m))
        F.Z = rows(F.Z, np.hstack([F.Z.q[:, :nx], q["M"]]), np.hstack([np.eye(nx), cc.M]),
                   np.concatenate([F.f_xp, F.f_r]))
        F.U = rows(F.U, np.hstack([F.U.q[:, :m], q["NKM"]]), np.hstack([np.eye(m), -cc.KM]),
                   np.concatenate([F.f_up, F.f_r]))
        F.AB = rows(F.AB, q["AB"], np.hstack([cc.A, cc.B]), np.concatenate([F.f_xh, F.f_u]))
        F.Y = rows(F.Y, np.hstack([q["YC"], q["YD"]]), np.hstack([cc.C, cc.D]), np.concatenate([F.f_xp, F.f_u]))
        F.Kp = rows(F.Kp, q["NK"], -cc.K, F.f_xp)
        F.yoff_q = q["y_offset"]
        F.reset()
        return F, cc, st, q

    def test_point(self) -> tuple:
        """The test vectors' operating point as codes (:data:`TEST_POINT` of the ranges)."""
        lam, T = self.S.test_point()
        return self.inputs(lam, T)


class ScheduledFixedModel:
    """The scheduled fixed-point controller step for step, bit for bit: the integer model of
    :class:`codegen.fixed_point.FixedController` whose tables :meth:`set_operating_point` changes
    where the firmware does (the next update, after the prediction; init and reset: the tables
    of the stored inputs, the robust set before any)."""

    def __init__(self, FS: FixedSchedule):
        self.FS = FS
        self.inputs = (0, 0, 0, 0)
        self.pending = True
        self.F, _, self.status, _ = FS.controller_at(*self.inputs)
        self.pending = False

    def set_operating_point(self, lam: float, T: float, lam_valid: bool = True, T_valid: bool = True) -> None:
        """As the cffi wrapper: a non-finite value clears its flag; codes rounded and saturated."""
        ok_l, ok_t = bool(lam_valid) and math.isfinite(lam), bool(T_valid) and math.isfinite(T)
        lq = self.FS.inputs(lam if ok_l else 0.0, 0.0)[0]
        tq = self.FS.inputs(0.0, T if ok_t else 0.0)[1]
        self.inputs = (lq if ok_l else 0, int(ok_l), tq if ok_t else 0, int(ok_t))
        self.pending = True

    def _load(self) -> None:
        if not self.pending:
            return
        new, _, self.status, _ = self.FS.controller_at(*self.inputs)
        for k in ("Z", "U", "AB", "Y", "Kp", "yoff_q", "coef"):
            setattr(self.F, k, getattr(new, k))
        self.pending = False

    def reset(self) -> None:
        self.F.reset()
        self.pending = True
        self._load()

    @property
    def word(self) -> int:
        return self.F.word

    def step(self, y) -> np.ndarray:
        """Readings in sensor units -> raw command (the firmware's out.u)."""
        yq, valid = self.F.inputs(y)
        u, _ = self.F.step_raw(yq, valid, load=self._load,
                               status_bits=STATUS_SCHEDULE if self.status else 0)
        return u


class ScheduledReference(ref.FirmwareController):
    """The double reference of a scheduled firmware in the loop: :class:`codegen.reference.FirmwareController`
    whose working tables follow :meth:`set_operating_point` where the firmware's do (stored
    inputs; the tables load at reset and in the next update, after the prediction; the robust
    set before any operating point). ``numeric_type`` picks the blend the firmware approximates:
    double and float blend every table and compute K M of the blended K and M (:meth:`ScheduledCoefficients.at`,
    in double here), fixed point blends the points' K M tables with its Q30 weights of the input
    codes (:func:`fixed_law_reals`). ``schedule_status`` holds the status bits of the loaded tables."""

    scheduled = True

    def __init__(self, design: dict, numeric_type: str = "double"):
        base = ref.ControllerCoefficients.from_design(design, "double")
        self.S = ScheduledCoefficients.from_design(design, "double", base)
        self.fixed = numeric_type == "fixed"
        if self.fixed:
            self._axes = (FixedAxis.of(self.S.lam), FixedAxis.of(self.S.temp))
            self._pts = [self.S.point(k) for k in range(self.S.n_points)]
        self.inputs = (0.0, False, 0.0, False)
        self.pending = False
        self.schedule_status = STATUS_INPUT_INVALID
        super().__init__(self._tables(*self.inputs)[0])

    def _tables(self, lam, lam_valid, T, T_valid) -> tuple:
        """(the blended tables, status bits) of scheduling inputs, as the firmware blends them."""
        if not self.fixed:
            return self.S.at(lam, lam_valid, T, T_valid)
        from . import fixed_point as fx
        la, ta = self._axes
        lq = int(fx.to_fixed(lam, la.frac)) if lam_valid else 0
        tq = int(fx.to_fixed(T, ta.frac)) if T_valid else 0
        idx, w, st = fixed_weights(la, ta, self.S.robust, lq, lam_valid, tq, T_valid)
        return fixed_law_reals(self.S, self._pts, idx, w), st

    def set_operating_point(self, lam: float, T: float, lam_valid: bool = True, T_valid: bool = True) -> None:
        """As ``<prefix>_set_schedule`` through the cffi wrapper: a non-finite value clears its flag."""
        ok_l = bool(lam_valid) and math.isfinite(float(lam))
        ok_t = bool(T_valid) and math.isfinite(float(T))
        self.inputs = (float(lam) if ok_l else 0.0, ok_l, float(T) if ok_t else 0.0, ok_t)
        self.pending = True

    def _load(self) -> None:
        self.coef, self.schedule_status = self._tables(*self.inputs)
        self.pending = False

    def reset(self) -> None:
        self._load()
        super().reset()

    def _after_prediction(self) -> ref.ControllerCoefficients:
        if self.pending:
            self._load()
        return self.coef
