"""Python reference of the generated firmware, the test-vector sequences and their tolerances.

* Controller: :class:`design.control_law.ActiveLaw` itself (read sensors minus ``y_offset``,
  correct, command, saturate, predict; a non-finite reading zeroes the command, raises the
  fault flag and restarts the estimate), built from the coefficients *as the firmware stores
  them* (:func:`controller_law`).
* Shunt: :class:`ShuntLaw`, the synthetic inductor ``I = -V / (R + s L)`` discretised by Tustin
  with pre-warping at the shunt's electrical frequency and advanced by half a sample against
  the zero-order hold of the current drive (:func:`shunt_coefficients`), one
  biquad per shunt in transposed direct form II, the output limited to ``current_limit_A``
  and the recursion fed with the *limited* output (anti-windup: the state follows the current
  that is actually driven, as the flux of a real current-limited inductor would).
* Test sequences (:func:`controller_inputs`, :func:`shunt_inputs`): deterministic (an integer
  pseudo-random generator, no numpy RNG, so they cannot change with the numpy version),
  realistic magnitudes, a burst that saturates, one NaN and one Inf step, quantised to a
  power-of-two ADC step so the values are exact in float and double.
* Rounding-error bounds (:func:`controller_error_bound`, :func:`shunt_error_bound`): the
  first-order worst-case bound of the recursion, used as the tolerance of the float firmware.

Error bound (derivation)
------------------------
With unit roundoff ``u`` (2^-24 for float, 2^-53 for double), every dot product of length L
evaluated in any order has ``|fl(a.x) - a.x| <= gamma_L |a|.|x|``, ``gamma_L = L u / (1 - L u)``
(Higham, *Accuracy and Stability of Numerical Algorithms*, 2nd ed., eq. 3.5). One controller
step computes, with ``w_k`` the local rounding errors of that step,

    r   = (y - y_off) - yp,  yp = C xp + D u_prev      |dr|  <= gamma_{2n+m+2} (|y|+|y_off|+|C||xp|+|D||u_prev|)
    xh  = xp + M r                                     |dxh| <= gamma_{p+1} (|xp| + |M||r|)
    v   = up - KM r,  up = -K xp,  u = sat(v)          |dv|  <= gamma_{2n+p+1} (|K||xp| + |KM||r|)
    xp' = A xh + B u                                   |dxp'| <= gamma_{2n+m+1} (|A||xh| + |B||u|)

(the firmware's output / update split: yp and up are computed in the previous update, right
after the prediction, so the output half between sample and command is r and v only; KM =
K M is a stored table). In exact arithmetic v = -K xh; the command error does not see the
correction's rounding of this step (xh only feeds the prediction), so the propagation below,
which lets it through, is an upper bound of the split law's.

The propagated error of the state E = [xp; u_prev] obeys, to first order,
``E_{k+1} = J_S E_k + G_S w_k`` and the command error is ``e_u,k = H_S E_k + F_S w_k`` with S
the diagonal 0/1 saturation pattern (saturation is 1-Lipschitz: a saturated channel passes no
error), ``Phi = [I - M C, -M D]``, ``T = [M, I, 0, 0]``, ``V = [0, 0, I, 0]``, ``W = [0, 0, 0, I]``::

    J_S = [(A - B S K) Phi; -S K Phi]       G_S = [(A - B S K) T + B S V + W; S (V - K T)]
    H_S = -S K Phi                          F_S = S (V - K T)

hence ``|e_u,k| <= (|F_S| + sum_{i>=0} |H_S J_S^i G_S|) w_max`` componentwise, w_max the
componentwise maximum of the local bounds over the sequence. The sum is the noise gain of the
recursion (its condition: how much a unit rounding error anywhere is amplified at the output);
it converges when the controller's own dynamics are stable (rho(J_S) < 1). An observer-based
controller of an unstable plant is often unstable on its own (only its closed loop with the
plant must be stable, :func:`closed_loop_radius`): then the sum is taken over the N steps of
the test sequence (i < N), which bounds the first-order error of any sequence of at most N
steps from reset and grows with rho^N (:func:`stability` records which was used). The
bound is taken as the maximum over all fixed saturation patterns S (first order in u; a
sequence that switches between patterns is not covered by the derivation itself, which is
why the check replays sequences that do switch). Volts add ``u |volts|`` for the final
product. The shunt biquad is the same computation with the 2-state TDF-II recursion.
"""
from __future__ import annotations

import dataclasses
import inspect
import itertools
import math
from dataclasses import dataclass

import numpy as np
from flutterquell.design.control_law import ActiveLaw

from flutterquell.design import exact
from . import fault_policy as fp
from flutterquell.design.exact import mm

UNIT_ROUNDOFF = {"double": 2.0 ** -53, "float": 2.0 ** -24}

N_STEPS = 400            # steps of each test sequence
BURST = (150, 250)       # steps [start, stop) of the saturating burst
NAN_STEP = 300           # a NaN on the first channel
NEG_INF_STEP = 310       # a -Inf on the first channel
HUGE_STEP = 320          # 2^100 (finite, beyond any range) on the last channel
INF_STEP = 350           # a +Inf on the last channel
NAN_RUN = (360, 375)     # NaN on the first channel in steps [start, stop): longer than fault_after
HUGE = 2.0 ** 100
SEED_CONTROLLER = 0x5EED_C0DE
SEED_SHUNT = 0x5EED_5A17


# --------------------------------------------------------------------------- numbers


def stored(x, numeric_type: str):
    """The value(s) the firmware holds for ``x``: double unchanged, float rounded to float32."""
    a = np.asarray(x, dtype=float)
    if numeric_type == "float":
        with np.errstate(over="ignore"):
            a = a.astype(np.float32).astype(float)
    elif numeric_type != "double":
        raise ValueError(f"numeric type must be 'double' or 'float', got {numeric_type!r}")
    return a


def stored_limit(x, numeric_type: str):
    """A limit as stored: like :func:`stored`, but a float is rounded toward zero, so the
    firmware never lets an output exceed the design's limit by the rounding."""
    a = stored(x, numeric_type)
    if numeric_type == "float":
        big = np.abs(a) > np.abs(np.asarray(x, float))
        a = np.where(big, np.nextafter(a.astype(np.float32), np.float32(0)).astype(float), a)
    return a


def gamma(n: int, u: float) -> float:
    """The rounding-error constant gamma_n = n u / (1 - n u) (Higham) of an n-term sum, unit roundoff ``u``."""
    return n * u / (1.0 - n * u)


class SplitMix64:
    """Deterministic 64-bit generator (Steele, Lea & Flood 2014); plain integers, no numpy RNG."""

    MASK = (1 << 64) - 1

    def __init__(self, seed: int):
        self.state = seed & self.MASK

    def next(self) -> int:
        self.state = (self.state + 0x9E3779B97F4A7C15) & self.MASK
        z = self.state
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & self.MASK
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & self.MASK
        return z ^ (z >> 31)

    def uniform(self) -> float:
        """Uniform in [-1, 1)."""
        return (self.next() >> 11) * 2.0 ** -52 - 1.0

    def noise(self) -> float:
        """Zero mean, unit variance: the sum of three uniforms on [-1, 1)."""
        return (self.uniform() + self.uniform() + self.uniform())


def _quantise(x: np.ndarray, lsb: np.ndarray) -> np.ndarray:
    """Round to a power-of-two ADC step (exact in float32 as long as |x / lsb| < 2^24)."""
    return np.round(x / lsb) * lsb


def _pow2_at_most(x: float) -> float:
    return 2.0 ** exact.floor_log2(x)


# --------------------------------------------------------------------------- controller


@dataclass
class ControllerCoefficients:
    """The active law's matrices as the firmware stores them (numpy, float64 holding the values)."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    K: np.ndarray
    M: np.ndarray
    y_offset: np.ndarray
    u_max: float
    V_max: np.ndarray
    sample_period_s: float
    y_range: np.ndarray = None        # (p,) full-scale range of each sensor (stored), |y| <= range valid
    fault_after: int = fp.FAULT_AFTER_DEFAULT
    KM: np.ndarray = None             # (m, p) K M as stored (the output half's table); default K @ M

    def __post_init__(self):
        if self.KM is None:
            self.KM = exact.table(self.K, self.M)

    @classmethod
    def from_design(cls, design: dict, numeric_type: str = "double") -> "ControllerCoefficients":
        act = design["active"]
        dm = act["discrete_model"]
        C = np.asarray(dm["C"], float)
        yoff = act["observer"].get("y_offset")
        yoff = np.zeros(C.shape[0]) if yoff is None else np.asarray(yoff, float)
        vals = dict(A=dm["A"], B=dm["B"], C=C, D=dm["D"], K=act["lqr"]["K"], M=act["observer"]["M"],
                    y_offset=yoff, V_max=act["V_max"])
        out = {k: stored(v, numeric_type) for k, v in vals.items()}
        out["KM"] = stored(exact.table(out["K"], out["M"]), numeric_type)
        return cls(u_max=float(stored_limit(act["u_max"], numeric_type)),
                   sample_period_s=float(dm.get("sample_period_s", act["sample_period_s"])),
                   y_range=stored_limit(sensor_ranges(act["observer"]["sensors"], numeric_type), numeric_type),
                   fault_after=fp.fault_after(design), **out)

    @property
    def sizes(self):
        """(2n, p, m): estimator states, sensors, patches."""
        return self.A.shape[0], self.C.shape[0], self.B.shape[1]

    def multiply_adds(self) -> int:
        """Multiply-adds of one step: KM r (output), correction, prediction, yp and up (update)."""
        nx, p, m = self.sizes
        return m * p + nx * p + nx * (nx + m) + p * (nx + m) + m * nx


RANGE_PER_SIGMA = 1.0e4      # default full scale: 1e4 noise sigmas (10 h for a 1e-3 h displacement noise)
V_RANGE_PER_VMAX = 10.0      # default shunt voltage range: 10 x the patch's V_max


def largest_finite(numeric_type: str) -> float:
    """The largest finite number of the firmware's real type (``double`` or ``float``)."""
    return float(np.finfo(np.float32 if numeric_type == "float" else np.float64).max)


def sensor_ranges(sensors, numeric_type: str = "double") -> np.ndarray:
    """Full-scale range of each sensor: ``sensors[i].range`` of design.json (set from the
    case's ``[[sensor]] range`` or derived from the panel by design.sensors), else
    RANGE_PER_SIGMA noise sigmas, else (no noise given) the largest finite value, which makes
    the range check a finiteness check."""
    out = []
    for i, q in enumerate(sensors):
        r = q.get("range")
        if r is None:
            sg = float(q.get("sigma") or 0.0)
            r = RANGE_PER_SIGMA * sg if sg > 0 else largest_finite(numeric_type)
        r = float(r)
        if not (math.isfinite(r) and r > 0):
            raise ValueError(f"active.observer.sensors[{i}].range: {r!r}, expected a positive number")
        out.append(min(r, largest_finite(numeric_type)))
    return np.array(out, float)


class FirmwareController(fp.ChannelStatus):
    """The generated controller step for step (double / float): :class:`ActiveLaw`'s
    equations on the stored coefficients plus the firmware's fault policy
    (:mod:`codegen.fault_policy`): an invalid reading (non-finite or beyond its range) drops
    the sample (prediction-only step), ``fault_after`` consecutive ones on a sensor fault the
    law (zero command, zero estimate), a non-finite command or state resets the estimate."""

    def __init__(self, coef: ControllerCoefficients):
        self.coef = coef
        nx, p, m = coef.sizes
        self.channels = fp.ChannelFaults(p, coef.fault_after)
        self.reset()

    def reset(self) -> None:
        nx, p, m = self.coef.sizes
        self._zero()
        self.channels.reset()
        self.xh, self.r, self.corrected = np.zeros(nx), np.zeros(p), False

    def _zero(self) -> None:
        """Zero estimate and held command; yp = C 0 + D 0 and up = -K 0 follow (zero)."""
        nx, p, m = self.coef.sizes
        self.xp, self.u = np.zeros(nx), np.zeros(m)
        self.yp, self.up = np.zeros(p), np.zeros(m)

    def _after_prediction(self) -> ControllerCoefficients:
        """The tables of the rest of the update, after the prediction (a gain-scheduled law
        loads new working tables here, :class:`codegen.scheduled.ScheduledReference`)."""
        return self.coef

    def step(self, y) -> np.ndarray:
        """One sample as the firmware's output (r, u = sat(up - KM r)) then update (xh, xp, yp, up)."""
        c = self.coef
        y = np.asarray(y, float)
        with np.errstate(invalid="ignore"):
            valid = np.isfinite(y) & (np.abs(y) <= c.y_range)
        w = self.channels.check(valid)
        self.corrected = w == 0 and bool(np.all(valid))
        r = (y - c.y_offset) - self.yp if self.corrected else np.zeros_like(self.yp)
        self.r = r
        with np.errstate(all="ignore"):
            v = self.up - mm(c.KM, r)
        if not np.all(np.isfinite(v)):
            w |= fp.FAULT_NONFINITE
        elif np.any(np.abs(v) > c.u_max):
            w |= fp.STATUS_CMD_SAT
        u = np.clip(v, -c.u_max, c.u_max)
        if w & fp.FAULT_HALT:                          # as the C: the bits that stop the law
            self.xh = np.zeros_like(self.xp)
            self._zero()
            self._after_prediction()
        else:
            with np.errstate(all="ignore"):
                self.xh = self.xp + mm(c.M, r)
                xp = mm(c.A, self.xh) + mm(c.B, u)
                c = self._after_prediction()
                yp, up = mm(c.C, xp) + mm(c.D, u), -mm(c.K, xp)
            if all(np.all(np.isfinite(a)) for a in (xp, yp, up)):
                self.xp, self.u, self.yp, self.up = xp, u, yp, up
            else:
                w |= fp.FAULT_NONFINITE
                self._zero()
        self.channels.finish(w)
        return np.zeros_like(u) if w & fp.FAULT_HALT else u


def controller_law(coef: ControllerCoefficients) -> ActiveLaw:
    """:class:`design.control_law.ActiveLaw` on the stored coefficients (y_offset included)."""
    args = (coef.K, coef.M, coef.A, coef.B, coef.C, coef.D, coef.u_max)
    if "y_offset" in inspect.signature(ActiveLaw).parameters:
        return ActiveLaw(*args, y_offset=coef.y_offset)
    return _OffsetLaw(coef.y_offset, *args)           # an ActiveLaw without the y_offset argument


class _OffsetLaw(ActiveLaw):
    def __init__(self, y_offset, *args):
        super().__init__(*args)
        self._y_off = np.asarray(y_offset, float)

    def step(self, y):
        return super().step(np.asarray(y, float) - self._y_off)


def modal_sensor_matrix(design: dict, coef: ControllerCoefficients) -> np.ndarray:
    """The sensors' matrix of the modal state [q, dq/dt]: the law's own C when it is full order,
    ``active.reduction.C_modal`` for a reduced law (whose states are not modal)."""
    red = (design.get("active") or {}).get("reduction") or {}
    if red.get("C_modal") is not None and red.get("order") != red.get("full_order"):
        return np.asarray(red["C_modal"], float)
    return coef.C


def controller_inputs(design: dict, coef: ControllerCoefficients, n_steps: int = N_STEPS) -> np.ndarray:
    """Sensor readings (n_steps x p) for the test vectors, in the sensors' units.

    Two-mode oscillation of the first two basis modes (the flutter pair of the paper's panel),
    seen through C, scaled so that the largest sensor reads 300 noise sigmas about its
    linearisation value (0.3 h for the default displacement sensors, sigma = 1e-3 h), plus
    unit-sigma noise; in steps BURST the oscillation is amplified until the unsaturated
    command would reach about 3 u_max; a NaN at NAN_STEP (first sensor) and +Inf at INF_STEP
    (last sensor); everything quantised to a power-of-two ADC step of about sigma / 4.
    """
    nx, p, m = coef.sizes
    C_modal = modal_sensor_matrix(design, coef)
    n = C_modal.shape[1] // 2
    Ts = coef.sample_period_s
    omega = np.asarray(design["model"]["omega_rad_s"], float)[:n]
    t = np.arange(n_steps) * Ts
    x = np.zeros((n_steps, 2 * n))
    amps, phases = (1.0, 0.5), (0.0, 1.0)
    for i in range(min(2, n)):
        x[:, i] = amps[i] * exact.sin(omega[i] * t + phases[i])
        x[:, n + i] = amps[i] * omega[i] * exact.cos(omega[i] * t + phases[i])
    s = mm(x, C_modal.T)                                   # (n_steps, p)
    sens = design["active"]["observer"]["sensors"]
    sigma = np.array([float(q.get("sigma") or 0.0) for q in sens])
    peak = np.max(np.abs(s), axis=0)
    if not np.any(peak > 0):
        raise ValueError("the sensors see neither of the first two modes: no test signal")
    sigma = np.where(sigma > 0, sigma, np.where(peak > 0, peak / 300.0, 1.0))
    s *= 300.0 / np.max(peak / sigma)
    rng = SplitMix64(SEED_CONTROLLER)
    noise = np.array([[rng.noise() for _ in range(p)] for _ in range(n_steps)]) * sigma
    # burst gain from the unsaturated law's response to the plain sequence (linear in the input)
    lin = FirmwareController(dataclasses.replace(coef, u_max=math.inf, y_range=np.full(p, math.inf)))
    u_lin = np.array([lin.step(coef.y_offset + row) for row in s + noise])
    g = max(4.0, 3.0 * coef.u_max / max(float(np.max(np.abs(u_lin))), 1e-300))
    s[BURST[0]:BURST[1]] *= g
    # keep the plain signal inside 0.9 of each sensor's range (only the events go beyond)
    rng_y = np.asarray(coef.y_range, float) if coef.y_range is not None else np.full(p, math.inf)
    lim = np.maximum(0.9 * rng_y - np.abs(coef.y_offset), 0.0)
    s = np.clip(s, -lim, lim)
    lsb = np.array([_pow2_at_most(sg / 4.0) for sg in sigma])
    y = _quantise(coef.y_offset + s + noise, lsb)
    add_events(y, rng_y)
    return y


def add_events(x: np.ndarray, full_scale) -> None:
    """The adversarial samples of a test sequence, in place: NaN, -Inf, a huge finite value
    (beyond every range), +Inf, and a NaN run longer than fault_after on the first channel."""
    n = x.shape[1] - 1
    x[NAN_STEP, 0] = math.nan
    x[NEG_INF_STEP, 0] = -math.inf
    x[HUGE_STEP, n] = HUGE
    x[INF_STEP, n] = math.inf
    x[NAN_RUN[0]:NAN_RUN[1], 0] = math.nan
    del full_scale                 # rails at full scale: tests/test_codegen.py (fixed point saturates there)


def run_controller(coef: ControllerCoefficients, y: np.ndarray) -> dict:
    """Replay ``y`` through the reference; commands, volts, flags and the local rounding terms."""
    law = FirmwareController(coef)
    nx, p, m = coef.sizes
    U, fault, bad, sat = [], [], [], []
    loc = []                                     # per corrected step: |.| terms of the local errors
    for row in y:
        xp, up = law.xp.copy(), law.u.copy()
        u = law.step(row)
        U.append(u)
        fault.append(law.word)
        bad.append(law.channels.invalid)
        sat.append(bool(np.any(np.abs(u) >= coef.u_max)))
        if law.corrected and not law.word & fp.FAULT_MASK:
            r, xh = law.r, law.xh
            loc.append(np.concatenate([
                np.abs(row) + np.abs(coef.y_offset) + mm(np.abs(coef.C), np.abs(xp)) + mm(np.abs(coef.D), np.abs(up)),
                np.abs(xp) + mm(np.abs(coef.M), np.abs(r)),
                mm(np.abs(coef.K), np.abs(xp)) + mm(np.abs(coef.KM), np.abs(r)),
                mm(np.abs(coef.A), np.abs(xh)) + mm(np.abs(coef.B), np.abs(u))]))
    U = np.array(U)
    return {"u": U, "volts": U * coef.V_max, "fault": np.array(fault), "input_fault": np.array(bad),
            "saturated": np.array(sat), "local_terms": np.max(np.array(loc), axis=0)}


def _noise_gain(J, G, H, F, max_steps: int = 400_000, rel: float = 1e-9, window: int | None = None) -> np.ndarray:
    """|F| + sum_i |H J^i G| (elementwise), summed until the terms stop mattering.

    Stops when the last term, times the geometric tail 1 / (1 - rho) of the slowest pole, is
    below ``rel`` of the running sum, and adds that tail so the result stays an upper bound
    of the infinite sum (to first order). A recursion that is not stable on its own (rho >= 1:
    an observer-based controller of an unstable plant often is) has no infinite sum; with
    ``window`` (steps) the sum runs over i < window, which bounds the error of any sequence of
    at most ``window`` steps from reset (the test vectors): a growth-aware finite-window bound.
    """
    rho = exact.spectral_radius(J)
    if not rho < 1.0:
        if window is None:
            raise ValueError(f"the recursion is not stable (spectral radius {rho:.6g} >= 1): no "
                             "infinite-horizon rounding-error bound")
        total = np.abs(F).astype(float)
        R = np.asarray(H, float)
        for _ in range(window):
            total += np.abs(mm(R, G))
            R = mm(R, J)
        return total
    total = np.abs(F).astype(float)
    R = np.asarray(H, float)                         # H J^i, advanced by rows (m x N: cheap and ordered)
    G = np.asarray(G, float)
    tail = 1.0 / tail_gap(rho)
    for i in range(max_steps):
        term = np.abs(mm(R, G))
        total += term
        if i > 16 and np.max(term) * tail <= rel * max(np.max(total), 1e-300):
            return total + term * tail
        R = mm(R, J)
    raise ValueError("rounding-error noise gain did not converge")


def tail_gap(rho: float) -> float:
    """1 - rho for the geometric tail, rounded down to a multiple of 2^-24 (so the tail, and
    the bound, do not move with LAPACK's last bit; never larger than the true gap)."""
    gap = 1.0 - float(rho)
    coarse = math.floor(gap * 2.0 ** 24) * 2.0 ** -24
    return coarse if coarse > 0.0 else gap


def controller_radius(coef: "ControllerCoefficients") -> float:
    """Spectral radius of the controller's own recursion (unsaturated: S = I), per sample."""
    nx, p, m = coef.sizes
    Phi = np.hstack([np.eye(nx) - coef.M @ coef.C, -coef.M @ coef.D])
    J = np.vstack([(coef.A - coef.B @ coef.K) @ Phi, -coef.K @ Phi])
    return exact.spectral_radius(J)


def closed_loop_radius(coef: "ControllerCoefficients") -> float:
    """Spectral radius (per sample) of the design model ``x+ = A x + B u, y = C x + D u_prev``
    in closed loop with the (unsaturated) controller: state [x, xp], with
    ``u = -K (xp + M C (x - xp))`` (the D terms cancel in the innovation)."""
    A, B, C, K, M = coef.A, coef.B, coef.C, coef.K, coef.M
    nx = A.shape[0]
    I = np.eye(nx)
    Kx, Kp = -K @ M @ C, -K @ (I - M @ C)
    top = np.hstack([A + B @ Kx, B @ Kp])
    bot = np.hstack([A @ M @ C + B @ Kx, A @ (I - M @ C) + B @ Kp])
    return exact.spectral_radius(np.vstack([top, bot]))


def stability(coef: "ControllerCoefficients", n_steps: int = N_STEPS) -> dict:
    """The controller's stability facts for the manifest: the closed loop with the design model
    (what must be stable) and the controller on its own (reported, not required), and how the
    rounding-error bound of the test vectors is taken. Radii rounded to 6 digits."""
    cl, own = closed_loop_radius(coef), controller_radius(coef)
    method = ("infinite-horizon noise gain (the controller is stable on its own)" if own < 1.0 else
              f"finite window of {n_steps} steps (the controller is unstable on its own: the noise gain "
              f"sum_i<{n_steps} |H J^i G| grows with rho^i and bounds any sequence of at most {n_steps} "
              "steps from reset, the test vectors)")
    return {"closed_loop_spectral_radius": float(f"{cl:.6g}"), "controller_spectral_radius": float(f"{own:.6g}"),
            "controller_stable": bool(own < 1.0), "closed_loop_stable": bool(cl < 1.0),
            "error_bound_method": method}


def _patterns(m: int):
    if m <= 4:
        return [np.diag(bits).astype(float) for bits in itertools.product((0.0, 1.0), repeat=m)]
    return [np.zeros((m, m)), np.eye(m)]


def controller_error_bound(coef: ControllerCoefficients, local_terms: np.ndarray, numeric_type: str) -> dict:
    """Worst-case first-order bound on |u_firmware - u_exact| (per patch) and on the volts.

    ``local_terms`` from :func:`run_controller` (the |.| sums of the module docstring, maxima
    over the sequence). Returns {"u": (m,), "volts": (m,), "noise_gain": max entry of the
    gain, "rho": spectral radius}.
    """
    u = UNIT_ROUNDOFF[numeric_type]
    nx, p, m = coef.sizes
    g = np.concatenate([np.full(p, gamma(nx + m + 2, u)), np.full(nx, gamma(p + 1, u)),
                        np.full(m, gamma(nx + p + 1, u)), np.full(nx, gamma(nx + m + 1, u))])
    out = propagate_controller_error(coef, g * local_terms)
    out["volts"] = np.abs(coef.V_max) * out["u"] + u * np.abs(coef.V_max) * coef.u_max
    return out


def propagate_controller_error(coef: ControllerCoefficients, w: np.ndarray, window: int = N_STEPS) -> dict:
    """``max_S (|F_S| + sum_i |H_S J_S^i G_S|) w``: the command error bound (m,) for local
    errors bounded by ``w`` = [innovation (p), correction (2n), command (m), prediction (2n)]
    per step (module docstring); also the largest noise-gain entry and spectral radius. A
    pattern whose recursion is unstable (rho >= 1) sums over the ``window`` steps of the test
    sequence instead (:func:`_noise_gain`)."""
    nx, p, m = coef.sizes
    A, B, C, D, K, M = coef.A, coef.B, coef.C, coef.D, coef.K, coef.M
    w = np.asarray(w, float)
    nw = len(w)
    Ix = np.eye(nx)
    Phi = np.hstack([Ix - mm(M, C), -mm(M, D)])
    T = np.zeros((nx, nw)); T[:, :p] = M; T[:, p:p + nx] = Ix
    Vs = np.zeros((m, nw)); Vs[:, p + nx:p + nx + m] = np.eye(m)
    Ws = np.zeros((nx, nw)); Ws[:, p + nx + m:] = Ix
    best = np.zeros(m)
    gain_max, rho_max = 0.0, 0.0
    for S in _patterns(m):
        SK = mm(S, K)
        ABK = A - mm(B, SK)
        J = np.vstack([mm(ABK, Phi), -mm(SK, Phi)])
        G = np.vstack([mm(ABK, T) + mm(mm(B, S), Vs) + Ws, mm(S, Vs - mm(K, T))])
        H = -mm(SK, Phi)
        F = mm(S, Vs - mm(K, T))
        ng = _noise_gain(J, G, H, F, window=window)
        best = np.maximum(best, mm(ng, w))
        gain_max = max(gain_max, float(np.max(ng)))
        rho_max = max(rho_max, exact.rounded(exact.spectral_radius(J)))
    return {"u": best, "noise_gain": gain_max, "rho": rho_max}


# --------------------------------------------------------------------------- shunt


def shunt_coefficients(R: float, L: float, f_hz: float, Ts: float) -> tuple:
    """Biquad (b0, b1, b2, a1, a2), a0 = 1, of Y(s) = I/V = -1 / (R + s L) for a ZOH current drive.

    Tustin with pre-warping at w0 = 2 pi f_hz: s = c (1 - z^-1) / (1 + z^-1), c = w0 / tan(w0 Ts / 2),
    so the discrete admittance equals the analogue one exactly at f_hz (the tuned electrical
    frequency): g = -1 / (R + L c), H(z) = g (1 + z^-1) / (1 + a1 z^-1), a1 = (R - L c) / (R + L c).

    The current is then held over the sample (the DAC and the voltage-controlled current
    source are a zero-order hold), which delays the charge it delivers by half a sample —
    a phase lag w T / 2 that detunes a resonant shunt (at 10 kHz the shunted limit cycle's
    envelope drifts ~8 % from the ideal R-L circuit's). The law is therefore advanced by
    half a sample with the linear extrapolation x(k + 1/2) ~ 1.5 x(k) - 0.5 x(k-1):
    ``H(z) (1.5 - 0.5 z^-1)``, which brings the drift to ~2 % and keeps the shunt working
    down to 2.5 kHz. Hence b0 = 1.5 g, b1 = g, b2 = -0.5 g, a2 = 0.
    """
    R, L, f_hz, Ts = float(R), float(L), float(f_hz), float(Ts)
    if not (R >= 0.0 and L > 0.0 and math.isfinite(R) and math.isfinite(L)):
        raise ValueError(f"R = {R!r} ohm, L = {L!r} H: need R >= 0 and L > 0")
    w0 = 2.0 * math.pi * f_hz
    half = w0 * Ts / 2.0
    if not (0.0 < half < math.pi / 2.0):
        raise ValueError(f"electrical frequency {f_hz!r} Hz is not between 0 and the Nyquist "
                         f"frequency {0.5 / Ts!r} Hz of the sample period {Ts!r} s")
    c = w0 / exact.tan(half)
    den = R + L * c
    g = -1.0 / den
    return (1.5 * g, 1.5 * g - 0.5 * g, -0.5 * g, (R - L * c) / den, 0.0)


@dataclass
class ShuntCoefficients:
    """The synthetic inductors' biquads, current limits, voltage ranges and fault policy as the firmware stores them."""

    sos: np.ndarray          # (ns, 5): b0 b1 b2 a1 a2 (stored values)
    i_max: np.ndarray        # (ns,)
    V_max: np.ndarray        # (ns,): patch voltage limit (for the test signal only)
    sample_period_s: float
    exact: np.ndarray        # (ns, 5) in double, before rounding to the numeric type
    v_range: np.ndarray = None   # (ns,) a voltage is valid when finite and |v| <= v_range
    fault_after: int = fp.FAULT_AFTER_DEFAULT
    sos_off: np.ndarray = None   # (ns, 5) the off law's biquads (design.shunt_schedule), None: not scheduled
    region: object = None        # design.shunt_schedule.Region in the firmware's type, None: always connected

    @classmethod
    def from_design(cls, design: dict, numeric_type: str = "double") -> "ShuntCoefficients":
        # the shunts' own period (design.json shunts[].sample_period_s), else the controller's
        T0 = float(design["active"]["sample_period_s"]) if design.get("active") is not None else None
        Ts = float(design["shunts"][0].get("sample_period_s", T0)) if design["shunts"] else T0
        vmax = {p["name"]: float(p["V_max"]) for p in design.get("patches", [])}
        sos, imax, vm = [], [], []
        for s in design["shunts"]:
            Tj = float(s.get("sample_period_s", T0))
            if Tj != Ts:
                raise ValueError("all shunts must share one sample period")
            sos.append(shunt_coefficients(s["R_ohm"], s["L_henry"], s["electrical_frequency_hz"], Ts))
            imax.append(float(s["current_limit_A"]))
            vm.append(vmax.get(s["patch"], 250.0))
        exact = np.array(sos, float).reshape(-1, 5)
        big = largest_finite(numeric_type)
        vr = np.array([min(float(s.get("range") or V_RANGE_PER_VMAX * v), big) for s, v in zip(design["shunts"], vm)],
                      float)
        off, region = shunt_schedule_of(design, Ts, numeric_type)
        return cls(stored(exact, numeric_type), stored_limit(imax, numeric_type), np.array(vm), Ts, exact,
                   stored_limit(vr, numeric_type), fp.fault_after(design), off, region)

    def law(self) -> "ShuntLaw":
        """The reference law of these coefficients (fresh state)."""
        return ShuntLaw(self.sos, self.i_max, self.v_range, self.fault_after, self.sos_off, self.region)

    @property
    def n(self) -> int:
        return self.sos.shape[0]

    def multiply_adds(self) -> int:
        return 5 * self.n


def shunt_schedule_of(design: dict, Ts: float, numeric_type: str) -> tuple:
    """(off biquads (ns, 5), :class:`design.shunt_schedule.Region` with its nodes and hysteresis as
    the firmware stores them) of a scheduled design (design.json ``passive.schedule``), else (None, None)."""
    sch = (design.get("passive") or {}).get("schedule")
    if not sch or not design.get("shunts"):
        return None, None
    from flutterquell.design import shunt_region as shunt_schedule
    off = np.array([shunt_schedule.off_coefficients(s["Cs_farad"], Ts) for s in design["shunts"]], float)
    reg = shunt_schedule.Region.from_json(sch)
    if numeric_type in ("double", "float"):
        dt = np.float32 if numeric_type == "float" else np.float64
        reg = shunt_schedule.Region(reg.lam.astype(dt), reg.T.astype(dt), reg.cell_on, dt(reg.h_lam), dt(reg.h_T))
        off = stored(off, numeric_type)
    return off, reg


SHUNT_STATUS_OFF = fp.SHUNT_STATUS_OFF
"""Shunt status bit: the R-L law is scheduled off (the off law drains the patch); not a fault."""


class ShuntLaw(fp.ChannelStatus):
    """The synthetic inductors, step for step as the C code: TDF-II, limited output fed back;
    each shunt on its own (an invalid voltage zeroes that shunt's current and restarts its
    recursion; ``fault_after`` consecutive ones set its fault bit, :mod:`codegen.fault_policy`).

    Scheduled (``region``, ``sos_off``): :meth:`set_schedule` stores the scheduling inputs; the
    next step decides the connection (:meth:`design.shunt_schedule.Region.next_connected`, with
    hysteresis), restarts every recursion when it changes (bumpless: the first current is b0 v,
    limited) and runs the R-L biquads when connected, the off biquads otherwise
    (:data:`SHUNT_STATUS_OFF` in the word). :meth:`reset` keeps the inputs and decides afresh."""

    def __init__(self, sos, i_max, v_range=None, fault_after: int = fp.FAULT_AFTER_DEFAULT, sos_off=None,
                 region=None):
        sos = np.asarray(sos, float)
        self.on_sos = sos.copy()
        self.off_sos = None if sos_off is None else np.asarray(sos_off, float)
        self.region = region
        self.i_max = np.asarray(i_max, float)
        self.v_range = np.full(len(sos), math.inf) if v_range is None else np.asarray(v_range, float)
        self.channels = fp.ChannelFaults(len(sos), fault_after)
        self.sched_in = (0.0, False, 0.0, False)
        self.connected = True
        self.switches = 0
        self._use(sos)
        self.reset()

    def _use(self, sos) -> None:
        self.b0, self.b1, self.b2, self.a1, self.a2 = (sos[:, k].copy() for k in range(5))

    def set_schedule(self, lam, lam_valid, T, T_valid) -> None:
        """The scheduling inputs (lambda, its validity, temperature K, its validity), applied at the next step."""
        if self.region is None:
            return
        dt = type(self.region.lam[0])
        self.sched_in = (dt(lam), bool(lam_valid), dt(T), bool(T_valid))
        self._pending = True

    def set_operating_point(self, lam: float, T: float, lam_valid: bool = True, T_valid: bool = True) -> None:
        """:meth:`set_schedule` under the controller laws' name (the harness gives both the same reading)."""
        self.set_schedule(lam, lam_valid and np.isfinite(lam), T, T_valid and np.isfinite(T))

    def _decide(self, connected: bool) -> bool:
        return self.region.next_connected(connected, *self.sched_in)

    def reset(self) -> None:
        self.z1 = np.zeros(len(self.on_sos))
        self.z2 = np.zeros(len(self.on_sos))
        self.channels.reset()
        self._pending = False
        if self.region is not None:
            self.connected = self._decide(False)
            self._use(self.on_sos if self.connected else self.off_sos)

    def step(self, v) -> np.ndarray:
        """Patch voltages ``v`` (V) -> current commands (A), each within +-current_limit_A."""
        if self.region is not None and self._pending:
            self._pending = False
            c = self._decide(self.connected)
            if c != self.connected:
                self.connected, self.switches = c, self.switches + 1
                self.z1 = np.zeros_like(self.z1); self.z2 = np.zeros_like(self.z2)
                self._use(self.on_sos if c else self.off_sos)
        v = np.asarray(v, float)
        with np.errstate(invalid="ignore"):
            valid = np.isfinite(v) & (np.abs(v) <= self.v_range)
        w = self.channels.check(valid)
        vv = np.where(valid, v, 0.0)
        with np.errstate(all="ignore"):
            y = self.b0 * vv + self.z1
            ys = np.clip(y, -self.i_max, self.i_max)
            z1 = (self.b1 * vv - self.a1 * ys) + self.z2
            z2 = self.b2 * vv - self.a2 * ys
        if np.any(valid & ~(np.abs(y) <= self.i_max)):
            w |= fp.STATUS_CMD_SAT
        bad = ~valid | ~(np.isfinite(y) & np.isfinite(z1) & np.isfinite(z2))
        if np.any(valid & bad):
            w |= fp.FAULT_NONFINITE
        self.z1, self.z2 = np.where(bad, 0.0, z1), np.where(bad, 0.0, z2)
        if not self.connected:
            w |= SHUNT_STATUS_OFF
        self.channels.finish(w)
        return np.where(bad, 0.0, ys)


def shunt_inputs(coef: ShuntCoefficients, design: dict, n_steps: int = N_STEPS) -> np.ndarray:
    """Patch voltages (n_steps x ns) for the test vectors, in volts.

    A sine at each shunt's electrical frequency, of 0.3 V_max or less so that the unlimited
    current stays at half of current_limit_A, plus noise (1e-3 of that amplitude); in steps
    BURST amplified until the unlimited current reaches about 3 x current_limit_A (the
    limiter and its anti-windup at work); NaN at NAN_STEP (first shunt), +Inf at INF_STEP
    (last shunt); quantised to a power-of-two step of about V_max / 2^15 (a 16-bit converter).
    """
    ns = coef.n
    Ts = coef.sample_period_s
    t = np.arange(n_steps) * Ts
    f = np.array([float(s["electrical_frequency_hz"]) for s in design["shunts"]])
    rng = SplitMix64(SEED_SHUNT)
    v = exact.sin(2 * np.pi * np.outer(t, f) + 0.7 * np.arange(ns))
    v += 1e-3 * np.array([[rng.noise() for _ in range(ns)] for _ in range(n_steps)])

    def peak_current(volts):
        lin = ShuntLaw(coef.sos, np.full(ns, math.inf))
        return np.max(np.abs(np.array([lin.step(row) for row in volts])), axis=0)

    v *= np.minimum(0.3 * coef.V_max, 0.5 * coef.i_max / np.maximum(peak_current(v), 1e-300))
    g = np.maximum(4.0, 3.0 * coef.i_max / np.maximum(peak_current(v), 1e-300))
    v[BURST[0]:BURST[1]] *= g
    lsb = np.array([_pow2_at_most(vm / 2.0 ** 15) for vm in coef.V_max])
    v = _quantise(v, lsb)
    add_events(v, coef.v_range)
    return v


def run_shunt(coef: ShuntCoefficients, v: np.ndarray) -> dict:
    """The reference shunt law over the voltage rows ``v`` (V): currents ``i`` (A), fault words, invalid
    flags, saturation flags and the local error terms (the test-vector expectations)."""
    law = coef.law()
    I, fault, bad, sat, loc = [], [], [], [], []
    events = dict(shunt_schedule_events(coef, len(v)))
    for k, row in enumerate(v):
        if k in events:
            law.set_schedule(*events[k])
        z1, z2 = law.z1.copy(), law.z2.copy()   # before a restart: an over-estimate of the terms
        i = law.step(row)
        b0, b1, b2, a1, a2 = law.b0, law.b1, law.b2, law.a1, law.a2   # the biquads this step ran
        finite = law.channels.invalid == 0 and not law.word & fp.FAULT_MASK and bool(np.all(np.abs(row) < 2.0 ** 64))
        I.append(i); fault.append(law.word); bad.append(law.channels.invalid)
        sat.append(bool(np.any(np.abs(i) >= coef.i_max)))
        if finite:
            loc.append(np.concatenate([np.abs(b0 * row) + np.abs(z1),
                                       np.abs(b1 * row) + np.abs(a1 * i) + np.abs(z2),
                                       np.abs(b2 * row) + np.abs(a2 * i)]))
    return {"i": np.array(I), "fault": np.array(fault), "input_fault": np.array(bad),
            "saturated": np.array(sat), "local_terms": np.max(np.array(loc), axis=0)}


def shunt_error_bound(coef: ShuntCoefficients, local_terms: np.ndarray, numeric_type: str) -> dict:
    """Worst-case first-order bound on |I_firmware - I_exact| per shunt (see the module docstring).

    Per shunt, state [z1, z2], local errors w = [d(b0 v + z1), d(z1'), d(z2')] bounded by
    gamma_2, gamma_3, gamma_2 times the |.| sums (see :func:`propagate_shunt_error`).
    """
    u = UNIT_ROUNDOFF[numeric_type]
    lt = np.asarray(local_terms).reshape(3, coef.n)
    g = np.array([gamma(2, u), gamma(3, u), gamma(2, u)])
    return propagate_shunt_error(coef, g[:, None] * lt)


def shunt_schedule_events(coef: ShuntCoefficients, n_steps: int) -> list:
    """The test vectors' scheduling inputs of a scheduled shunt: (step, (lambda, valid, T, valid)):
    at step 0 a connected point (the first whose four corners lie in on-cells), at SCHED_OFF_STEP
    an invalid reading (off unless every cell is on), at SCHED_ON_STEP the connected point again;
    none for an unscheduled one."""
    r = coef.region
    if r is None:
        return []
    on = None
    for j in range(len(r.T) - 1):
        for i in range(len(r.lam) - 1):
            if r.cell_on[j, i]:
                x, t = (r.lam[i] + r.lam[i + 1]) / 2, (r.T[j] + r.T[j + 1]) / 2
                on = (float(x), True, float(t), True)
                break
        if on:
            break
    on = on or (float(r.lam[0]), True, float(r.T[0]), True)
    return [(0, on), (min(SCHED_OFF_STEP, n_steps - 1), (0.0, False, 0.0, False)),
            (min(SCHED_ON_STEP, n_steps - 1), on)]


SCHED_OFF_STEP = 120
"""Test-vector step at which a scheduled shunt reads an invalid operating point (switch off)."""
SCHED_ON_STEP = 200
"""Test-vector step at which it reads the connected point again (switch on, inside the burst)."""


def propagate_shunt_error(coef: ShuntCoefficients, w: np.ndarray, w_off=None) -> dict:
    """Current error bound per shunt for local errors ``w`` (3, ns) of the three TDF-II sums.

    With S in {0, 1} (limited or not) J = [[-a1 S, 1], [-a2 S, 0]], G = [[-a1 S, 1, 0],
    [-a2 S, 0, 1]], H = [S, 0], F = [S, 0, 0]; a limited output (S = 0) is the constant limit
    and carries no propagated error (its own quantisation is part of w[0]).
    """
    ns = coef.n
    w = np.asarray(w, float).reshape(3, ns)
    w_off = w if w_off is None else np.asarray(w_off, float).reshape(3, ns)
    out, gains, rhos = np.zeros(ns), [], []
    sets = [(coef.sos, None, w)] + ([] if coef.sos_off is None else [(coef.sos_off, N_STEPS, w_off)])
    for j in range(ns):
        for sos, window, ww in sets:        # the off law's integrator (a1 = -1): a finite-window bound
            a1, a2 = sos[j, 3], sos[j, 4]
            J = np.array([[-a1, 1.0], [-a2, 0.0]])
            G = np.array([[-a1, 1.0, 0.0], [-a2, 0.0, 1.0]])
            H = np.array([[1.0, 0.0]])
            F = np.array([[1.0, 0.0, 0.0]])
            ng = _noise_gain(J, G, H, F, window=window)
            out[j] = max(out[j], float(mm(ng, ww[:, j])[0]))
            gains.append(float(np.max(ng)))
            if window is None:
                rhos.append(exact.rounded(exact.spectral_radius(J)))
    return {"i": out, "noise_gain": max(gains) if gains else 0.0, "rho": max(rhos) if rhos else 0.0}
