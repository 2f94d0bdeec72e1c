"""Linear stability of the fixed firmware at any flight condition: boundaries and margins.

One convention (:data:`CONVENTION`) for every boundary and margin: the reduced model linearised
about its static equilibrium, aerodynamic damping included. Open loop: short-circuited, stable
when every eigenvalue has a negative real part (the full model's undamped coalescence boundary
at the temperature amplitude ``T`` about its static state, flat below buckling and buckled
beyond, what ``analyze`` reports, is kept for reference as ``lambda_cr_open``). Active: the
discrete closed loop of the plant
linearised at (lambda, T) about its static equilibrium and sampled at the firmware rate
(ZOH), with the law the firmware runs there (Kalman current estimator + LQR,
:mod:`design.control_law`; a scheduled design's tables blended at (lambda, T), :meth:`Law.of_firmware`,
its single-point law kept as ``fixed_gain``), stable when every eigenvalue is inside the unit circle.
Passive: the designed series R–L circuits on the patches (:class:`design.shunt.ShuntModel`),
stable when every eigenvalue has a negative real part.

Loop broken at the actuator (for the margins): the command ``u`` of the firmware reaches the
plant as ``g e^{j phi} u`` delayed by ``d`` extra samples, on every patch at once.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from flutterquell.design import buckled, linear, statespace
from flutterquell.design.modal import add_sensor_rows
from flutterquell.design.reduced_order import first_crossing
from flutterquell.design.sensors import output_matrices
from flutterquell.design.shunt import ShuntModel

LAMBDA_MAX_FACTOR = 4.0
"""Boundaries are searched up to this multiple of the design lambda (None beyond)."""


@dataclass
class Law:
    """The firmware's discrete law (design.json active): K, M, Ad, Bd, C, D."""

    K: np.ndarray
    M: np.ndarray
    Ad: np.ndarray
    Bd: np.ndarray
    C: np.ndarray
    D: np.ndarray

    @classmethod
    def from_design(cls, design: dict) -> Law:
        a = design["active"]
        dm = a["discrete_model"]
        return cls(*(np.asarray(x, float) for x in (a["lqr"]["K"], a["observer"]["M"], dm["A"], dm["B"],
                                                     dm["C"], dm["D"])))

    @classmethod
    def of_firmware(cls, design: dict):
        """``f(lam, T) -> Law``: the active law the firmware runs at (lam, T): design.json's
        fixed gains, or its ``schedule`` interpolated there (:class:`design.scheduled_law.ScheduledLaw`:
        at a grid node that node's law, between nodes the bilinear blend of every table, outside the
        grid the clipped edge's, as the double and float firmware)."""
        sch = design.get("schedule")
        if not sch:
            fixed = cls.from_design(design)
            return lambda lam, T: fixed
        from flutterquell.design.scheduled_law import ScheduledLaw
        s = ScheduledLaw(sch, float(design["active"]["u_max"]))

        def at(lam: float, T: float) -> Law:
            s.set_operating_point(float(lam), float(T))
            return cls(*(np.asarray(x, float).copy() for x in (s.K, s.M, s.Ad, s.Bd, s.C, s.D)))
        return at

    def controller(self):
        """(Ac, Bc, Cc, Dc) from readings y to command u; state [x_pred, u_prev]."""
        n = self.Ad.shape[0]
        Fx = np.eye(n) - self.M @ self.C           # xh = Fx xp + Fu u_prev + M y
        Fu = -self.M @ self.D
        H = np.hstack([Fx, Fu])
        Cc, Dc = -self.K @ H, -self.K @ self.M
        G = self.Ad - self.Bd @ self.K             # xp+ = Ad xh + Bd u, u = -K xh
        Ac = np.vstack([G @ H, Cc])
        Bc = np.vstack([G @ self.M, Dc])
        return Ac, Bc, Cc, Dc


def plant_discrete(setup, sensors, Ts: float, lam: float, T: float):
    """(Ap, Bp, Cp) from the applied command to the readings; state [x, u_applied_prev]."""
    rom = setup.rom
    add_sensor_rows(rom, setup.model, [(s.x, s.y) for s in sensors if s.x is not None])
    q0 = statespace.equilibrium(rom, lam, T)
    lp = statespace.linearize(rom, lam, setup.case.flow.mu_over_mach, T, q0)
    Ad, Bd = statespace.discretize(lp.A, lp.B, Ts)
    C, D = output_matrices(sensors, rom, lp)
    nx, m = Ad.shape[0], Bd.shape[1]
    Ap = np.block([[Ad, np.zeros((nx, m))], [np.zeros((m, nx + m))]])
    Bp = np.vstack([Bd, np.eye(m)])
    Cp = np.hstack([C, D])
    return Ap, Bp, Cp


def closed_loop(plant, ctrl, gain: complex = 1.0, delay: int = 0) -> np.ndarray:
    """The closed-loop matrix with ``v = gain * u`` delayed ``delay`` samples at the actuator
    (:func:`design.reduced_order.loop_matrix`, the one construction)."""
    from flutterquell.design.reduced_order import loop_matrix
    return loop_matrix(plant, ctrl, gain, delay)


def spectral_radius(A) -> float:
    """Largest |eigenvalue| of ``A`` (a discrete loop is stable below 1)."""
    return float(np.max(np.abs(np.linalg.eigvals(A))))


SCAN_POINTS = 401
"""lambda samples of the scan on [0, LAMBDA_MAX_FACTOR x design lambda] (every sign change of the
stability margin between two samples is bisected: 0.01 x the design lambda apart, holes narrower
than that can be missed)."""
CONVENTION = ("every lambda boundary and margin (open loop, active, passive) is the reduced model's "
              "(the design's modal basis), linearised about the static equilibrium at (lambda, T), "
              "aerodynamic damping mu/M included; lambda_cr_open (the full model's undamped "
              "coalescence, analyze's value) is shown for reference only")
"""The one convention of the lambda margins, recorded in envelope.json."""
MARGINAL = 1e-9
"""Relative real part (of the largest |eigenvalue|) below which the open loop counts as stable:
with no flow the undamped panel is marginal, its rounding must not make it unstable."""


def stable_intervals(unstable, lo: float, hi: float, n: int = SCAN_POINTS, tol: float = 1e-4) -> list:
    """Every stable interval [lower, upper] of ``x`` on [lo, hi], ascending, edges bisected.

    Scans ``n`` points and bisects each sign change; ``lower`` is ``lo`` when stable from there,
    ``upper`` None when stable up to ``hi``; [] when nothing on the grid is stable. Several
    intervals: the gaps between them are holes (unstable bands).
    """
    xs = np.linspace(lo, hi, n)
    bad = [bool(unstable(x)) for x in xs]
    out, start = [], None
    for i in range(n):
        if not bad[i] and start is None:
            start = float(lo) if i == 0 else _bisect(unstable, xs[i], xs[i - 1], tol)
        if start is not None and (i == n - 1 or bad[i + 1]):
            out.append([start, None if i == n - 1 else _bisect(unstable, xs[i], xs[i + 1], tol)])
            start = None
    return out


def interval_near(intervals: list, x0: float) -> tuple:
    """(lower, upper) of the interval of ``intervals`` that holds ``x0``, else the nearest one;
    (None, None) when there is none."""
    if not intervals:
        return None, None
    return tuple(min(intervals, key=lambda iv: _distance(iv, x0)))


def _distance(iv, x0: float) -> float:
    lo, hi = iv
    return lo - x0 if x0 < lo else (x0 - hi if hi is not None and x0 > hi else 0.0)


def _bisect(unstable, good: float, bad: float, tol: float) -> float:
    while abs(bad - good) > tol * max(abs(bad), 1.0):
        c = 0.5 * (good + bad)
        good, bad = (good, c) if unstable(c) else (c, bad)
    return float(0.5 * (good + bad))


def lambda_cr_open(setup, T: float, T_buckling: float):
    """The full model's undamped boundary at amplitude ``T`` — ``analyze``'s: of the state the
    panel is in, the heated flat panel below buckling, the buckled panel about its static
    deflection beyond it (:mod:`design.buckled`; a snap-through before flutter is the boundary)."""
    model = setup.model
    if T == 0.0:
        basis = linear.modes(model, 40)
        return float(linear.flutter_boundary(linear.ModalAero.project(model, basis.phi)).lambda_cr)
    b = buckled.boundary(model, setup.distribution, T, T_buckling, setup.case.flow.mu_over_mach, 40)
    return float(b.lambda_cr if b.lambda_divergence is None else b.lambda_divergence)


def active_unstable(setup, sensors, law, Ts: float, T: float):
    """A test ``f(lambda) -> bool``: is the sampled loop (plant + Kalman estimator + LQR) unstable at
    temperature amplitude ``T`` and that lambda? ``law``: a fixed :class:`Law`, or ``g(lambda) -> Law``
    (a scheduled law, the one it runs at that lambda)."""
    ctrl = law.controller() if isinstance(law, Law) else None

    def f(lam: float) -> bool:
        c = ctrl if ctrl is not None else law(lam).controller()
        try:
            return spectral_radius(closed_loop(plant_discrete(setup, sensors, Ts, lam, T), c)) > 1.0 + 1e-9
        except statespace.EquilibriumError:
            return True
    return f


def open_unstable(setup, T: float):
    """The reduced model, short-circuited, linearised about its static equilibrium (what the
    nonlinear uncontrolled runs see; aerodynamic damping included)."""
    def f(lam: float) -> bool:
        try:
            q0 = statespace.equilibrium(setup.rom, lam, T)
        except statespace.EquilibriumError:
            return True
        ev = np.linalg.eigvals(statespace.linearize(setup.rom, lam, setup.case.flow.mu_over_mach, T, q0).A)
        return bool(np.max(ev.real) > MARGINAL * np.max(np.abs(ev)))   # lambda = 0: undamped, marginal
    return f


def passive_unstable(setup, shunts, T: float):
    """A test ``f(lambda) -> bool``: is the plant with the designed R-L circuits ``shunts``
    [(R ohm, L H)] unstable at temperature amplitude ``T`` and that lambda?"""
    R = np.array([r for r, _ in shunts]); L = np.array([x for _, x in shunts])

    def f(lam: float) -> bool:
        try:
            q0 = statespace.equilibrium(setup.rom, lam, T)
        except statespace.EquilibriumError:
            return True
        sm = ShuntModel.from_rom(setup.rom, lam, setup.case.flow.mu_over_mach, T, q0)
        return bool(np.max(sm.eigenvalues(R, L).real) > 0.0)
    return f


def boundaries(nominal, T: float) -> dict:
    """The stable lambda intervals of the three laws at amplitude ``T`` (K), and their edges.

    ``stable_lambda_{open,active,passive}``: every stable interval [lower, upper] on
    [0, :data:`LAMBDA_MAX_FACTOR` x the design lambda] (upper None: stable up to there; two or more
    intervals: holes between them), all in the one :data:`CONVENTION`. ``lambda_cr_*`` is the upper
    edge, ``lambda_stable_from_*`` the lower edge of the interval holding the design lambda (else
    the nearest; the open loop's: the one holding lambda = 0): a loop designed at lambda_d can be
    unstable with little flow, where the aerodynamic damping it relies on is gone.
    ``lambda_cr_open`` is the full model's undamped boundary (analyze's, for reference);
    ``lambda_cr_open_reduced`` the convention's open-loop edge.
    """
    s, hi = nominal.setup, LAMBDA_MAX_FACTOR * nominal.lam
    iv = {"open": stable_intervals(open_unstable(s, T), 0.0, hi), "active": None, "passive": None}
    scheduled = bool(nominal.design.get("schedule"))
    if nominal.design.get("active") is not None:     # a one-law design: no boundary of the missing law
        at = Law.of_firmware(nominal.design)
        iv["active"] = stable_intervals(active_unstable(s, nominal.sensors, lambda lam: at(lam, T), nominal.Ts, T),
                                        0.0, hi)
        if scheduled:                                # the single-point law it was designed around
            iv["fixed_gain"] = stable_intervals(active_unstable(s, nominal.sensors, Law.from_design(nominal.design),
                                                                nominal.Ts, T), 0.0, hi)
    if nominal.shunts:
        iv["passive"] = stable_intervals(passive_unstable(s, nominal.shunts, T), 0.0, hi)
    o_lo, o_hi = interval_near(iv["open"], 0.0)
    a_lo, a_hi = interval_near(iv["active"], nominal.lam) if iv["active"] is not None else (None, None)
    p_lo, p_hi = interval_near(iv["passive"], nominal.lam) if iv["passive"] is not None else (None, None)
    out = {"lambda_cr_open": lambda_cr_open(s, T, nominal.T_buckling), "lambda_cr_open_reduced": o_hi,
           "open_thermal_load": "case" if T < nominal.T_buckling else "case (buckled, as analyze)",
           "active_law": None if iv["active"] is None else ("scheduled" if scheduled else "fixed gains"),
           "lambda_cr_active": a_hi, "lambda_cr_passive": p_hi,
           "lambda_stable_from_open": o_lo,
           "lambda_stable_from_active": a_lo, "lambda_stable_from_passive": p_lo,
           **{f"stable_lambda_{k}": v for k, v in iv.items()}}
    if "fixed_gain" in iv:
        f_lo, f_hi = interval_near(iv["fixed_gain"], nominal.lam)
        out.update({"lambda_cr_fixed_gain": f_hi, "lambda_stable_from_fixed_gain": f_lo})
    return out


_UPPER = {"open": "lambda_cr_open_reduced", "active": "lambda_cr_active", "passive": "lambda_cr_passive"}


def margins(nominal, bounds: dict) -> dict:
    """λ margins, gain and phase margins at the actuator and the delay margin at the design point.

    ``lambda_margin_{open,active,passive}`` = upper edge / design lambda, ``lambda_margin_lower_*`` =
    lower edge / design lambda (below 1: stable down to there), both of the interval holding the
    design lambda, all in :data:`CONVENTION` (the open loop's is the damped reduced model's edge).
    """
    s, lam, T = nominal.setup, nominal.lam, nominal.T_case
    laws = {**_UPPER, **({"fixed_gain": "lambda_cr_fixed_gain"} if "lambda_cr_fixed_gain" in bounds else {})}
    out = {"lambda_design": lam, "temperature": T,
           "convention": CONVENTION, "active_law": bounds.get("active_law"),
           **{f"lambda_margin_{k}": _ratio(bounds[u], lam) for k, u in laws.items()},
           **{f"lambda_margin_lower_{k}": _ratio(bounds[f"lambda_stable_from_{k}"], lam) for k in laws},
           **{f"stable_lambda_{k}": bounds.get(f"stable_lambda_{k}") for k in laws}}
    if nominal.design.get("active") is None:       # passive-only: no loop at the actuator
        return {**out, "stable_at_design_point": None, "gain_margin_upper_db": None, "gain_margin_lower_db": None,
                "phase_margin_deg": None, "delay_margin_samples": None,
                "note": "passive-only design: no active law, no actuator margins"}
    plant = plant_discrete(s, nominal.sensors, nominal.Ts, lam, T)
    ctrl = Law.of_firmware(nominal.design)(lam, T).controller()     # the law the firmware runs there
    unstable = lambda g=1.0, d=0: spectral_radius(closed_loop(plant, ctrl, g, d)) > 1.0 + 1e-9
    out["stable_at_design_point"] = not unstable()
    if not out["stable_at_design_point"]:
        return {**out, "gain_margin_upper_db": None, "gain_margin_lower_db": None,
                "phase_margin_deg": None, "delay_margin_samples": 0}
    g_hi = first_crossing(lambda g: unstable(g), 1.0, 100.0, n=200)
    g_lo = first_crossing(lambda x: unstable(1.0 - x), 0.0, 1.0, n=100)
    ph = first_crossing(lambda p: unstable(np.exp(1j * np.radians(p))) or unstable(np.exp(-1j * np.radians(p))),
                         0.0, 180.0, n=181)
    d = next((k for k in range(1, 21) if unstable(1.0, k)), None)
    return {**out,
            "gain_margin_upper_db": None if g_hi is None else float(20 * np.log10(g_hi)),
            "gain_margin_lower_db": None if g_lo is None else float(20 * np.log10(1.0 - g_lo)),
            "phase_margin_deg": ph,
            "delay_margin_samples": None if d is None else d - 1,
            "note": "simultaneous on every patch; gain and phase scale the command at the actuator; "
                    "delay margin = extra whole samples tolerated (None: more than 19); "
                    "None for a gain margin: beyond 40 dB / down to zero gain"}


def _ratio(x, lam):
    return None if x is None else float(x / lam)
