"""Gain schedule of the active law over the case's ``[envelope]`` (lambda x temperature grid).

Every grid point is designed in the ONE modal basis of the design (the state ``[q, q']`` means
the same at every point, so the firmware can interpolate the tables): the static equilibrium
``q_s`` and its sensor readings ``y_offset``, the ZOH model ``(A, B, C, D)``, the discrete LQR
gain ``K`` and the Kalman current-estimator gain ``M`` -- each built by the single-point design
(:func:`design.suppression.design_active`) at the point's flow and temperature.

Robustness (see docs/explanation/robust-scheduling.md): a scenario (minimax) design over a
two-parameter family of LQG laws. The candidates are every LQR input weight ``r_design x``
:data:`R_FACTORS` with every Kalman process noise ``x`` :data:`NOISE_FACTORS`; each is judged on the
nominal plant (stable, peak command for the standard disturbance within ``u_max``: admissible) and
on the tolerance plants of :mod:`design.robustness` (the E x rho corners of the nominal model and of
ply-angle draws projected on the fixed basis, with 0 and 1 extra samples of delay). Kept:
admissible, then robust (worst spectral radius < 1), then the observer rule :data:`OBSERVER`, then
the smallest worst radius (:data:`CHOICE`); where the panel alone is stable and no candidate is
robust the law is off (do no harm). The search is best-first (:func:`design_point`).

Authority: a point is ``within_authority`` when at least one candidate (the most aggressive is
``r_design x min(R_FACTORS)``) stabilises the nominal plant with a peak command, for the standard
0.01 h mode-1 disturbance (:data:`design.plant.INITIAL_W_OVER_H`), within ``u_max``.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from . import footprint, linear, loads, lqr, modal, observer, robustness, statespace, suppression, thermal
from .case_sections import section
from .errors import DesignImpossibleError
from .lqr import DesignError
from .plant import INITIAL_W_OVER_H
from .sensors import output_matrices
from .simulate import ReducedSetup

R_FACTORS = (1.0, 0.3, 0.1, 0.03, 0.01)
"""LQR input weights tried at each grid point, as multiples of the design's r (most aggressive last)."""
NOISE_FACTORS = (1.0, 0.1, 0.01, 0.003, 0.001, 0.0003)
"""Kalman process-noise levels tried at each grid point, as multiples of the design's
``control.process_noise`` (a smaller one: a lower-bandwidth observer, less spillover of the
lightly damped high modes whose frequencies the tolerances move)."""
TOLERANCE_E = robustness.TOLERANCE_E
TOLERANCE_RHO = robustness.TOLERANCE_RHO
"""Relative half-widths of the modulus and density box (the campaign spec's defaults)."""
CHOICE = "min-worst"
"""When no candidate is robust over the tolerance corners: "design-weight" keeps the one closest to
the design's r, "min-worst" the smallest worst-case spectral radius anyway."""
OBSERVER = "design-first"
"""Among the admissible candidates of equal robustness: "design-first" keeps, among robust ones,
the observer closest to the design's (the largest process noise; where the design's own observer
is robust the law is the design's), and among non-robust ones the smallest worst radius;
"min-worst" always the smallest worst radius (measured on paper-single: 0 of 54 fresh samples
unstable; the tiny test case: 38 of 45 frozen points stable with either rule); "fastest" the largest process
noise always (frozen check 67 of 81 on paper-single; docs/explanation/robust-scheduling.md)."""
WEIGHT = "min-worst"
"""Among robust candidates of the same observer preference: "min-worst" keeps the smallest worst
radius (in practice the most aggressive robust weight), "design-first" the weight closest to the
design's (the largest robust r; then the smallest worst radius). Measured on paper-dual
(docs/explanation/robust-scheduling.md, session 8): the saturated loop switched on into the limit
cycle recovers with the less aggressive robust weights where the most aggressive ones hold it."""
COMMON_OBSERVER = False
"""True: one Kalman process noise for every grid point (the robust choice at the case's own lambda
and T; measured worse on the tiny test case, 34 of 45 frozen points stable); False: each point's."""
AUTO_START = (3, 3)
AUTO_MAX = (9, 5)
"""Grid sizes of ``grid = "auto"``: first, and largest (lambda, T) breakpoints."""
PEAK_STEPS = 4000
"""Samples of the linear disturbance response the peak command is read from (0.4 s at 10 kHz)."""


RAMP_RANGE = (0.6, 1.6)
"""The ramp scenarios (harness/ramp.py, issue 26): the operating point goes from 0.6 to 1.6 x the
design's lambda (ramp-lambda) or temperature amplitude (ramp-temperature; x the buckling
amplitude when unheated)."""
ENVELOPE_T_FACTOR = 1.5
"""Upper temperature of the box ``flutterquell envelope`` uses (harness/envelope.py), x the case's
amplitude (x the buckling amplitude when unheated)."""
BOX_T_FACTOR = max(ENVELOPE_T_FACTOR, RAMP_RANGE[1])
"""Upper temperature of the schedule's default box: it holds the envelope's box and the
product's own ramp-temperature (1.6 x); lambda's default, 0.5..2 x, already holds 0.6..1.6 x.
A law clipped at a grid edge the ramp passes is not the law of the ramp's point (measured on
paper-single: the 1.5 x edge's law at 1.6 x has frozen spectral radius 1.0014)."""


@dataclass
class Box:
    """The envelope: lambda and temperature ranges (K, amplitude of ``distribution``)."""

    lam: tuple
    temperature: tuple
    distribution: str
    T_buckling: float


@dataclass
class PointLaw:
    """The law of one grid point (discrete, at the firmware period)."""

    lam: float
    T: float
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    K: np.ndarray
    M: np.ndarray
    y_offset: np.ndarray
    q_s: np.ndarray
    r_weight: float
    within_authority: bool
    rho_nominal: float
    rho_worst: float
    peak_command_ratio: float
    process_noise_fraction: float = 0.1
    law: str = "lqg"
    rho_open: float = float("nan")
    switch_on: dict | None = None
    """The node's switch-on choice (:func:`_switch_on_choice`), None where it was not made."""


@dataclass
class Schedule:
    """Grid laws, lambda-major: ``points[i * n_T + j]`` is (lambdas[i], temps[j])."""

    lambdas: np.ndarray
    temps: np.ndarray
    distribution: str
    points: list
    robust_index: int
    verification: dict = field(default_factory=dict)

    def at(self, i: int, j: int) -> PointLaw:
        return self.points[i * len(self.temps) + j]


def thermal_setup(setup: ReducedSetup) -> ReducedSetup:
    """The setup with a temperature load case: its own, or the paper's sine field at zero
    amplitude when the case is unheated (same basis, so the same state coordinates)."""
    if setup.distribution != "none":
        return setup
    rom = modal.with_load_cases(setup.model, setup.rom, loads.load_cases(setup.model, "sine"))
    return dataclasses.replace(setup, rom=rom, distribution="sine", dT=0.0)


def box(setup: ReducedSetup) -> Box:
    """The ``[envelope]`` ranges. Defaults: lambda 0.5..2 x the case's (the box of ``flutterquell
    envelope``), T 0..:data:`BOX_T_FACTOR` (1.6) x the case's amplitude (x buckling when
    unheated): the envelope's 0..1.5 x and the ramp scenarios' 0.6..1.6 x (:data:`RAMP_RANGE`)."""
    env = section(setup.case, "envelope")
    dist = setup.distribution if setup.distribution != "none" else "sine"
    T_b = float(linear.critical_temperature(setup.model, thermal.prestress(setup.model, dist).KG))
    lam0 = float(setup.case.flow.lambda_)
    if lam0 <= 0 and env.lambda_ is None:
        raise DesignError("envelope.lambda: the case's lambda is 0, give the range [lo, hi]")
    lam = tuple(env.lambda_) if env.lambda_ is not None else (0.5 * lam0, 2.0 * lam0)
    T_hi = BOX_T_FACTOR * (setup.dT if setup.dT > 0 else T_b)
    T = tuple(env.temperature) if env.temperature is not None else (0.0, T_hi)
    return Box(lam, T, dist, T_b)


def at_point(setup: ReducedSetup, lam: float, T: float) -> ReducedSetup:
    """The same reduced model at flow ``lam`` and temperature amplitude ``T`` (K)."""
    case = setup.case
    flow = dataclasses.replace(case.flow, lambda_=float(lam))
    return dataclasses.replace(setup, case=dataclasses.replace(case, flow=flow), dT=float(T))


def tolerance_plants(rom, plant: statespace.LinearPlant, q_s, Ts: float) -> list:
    """ZOH plants of the E x rho tolerance box (4 corners) in the fixed coordinates, ``(Ad, Bd, C
    scale)``: the structural stiffness scales with E, the modal mass with rho; the air loads and
    the patch force per volt are unchanged."""
    n = rom.n
    ka, ca = rom.aero_coefficients(plant.lam, plant.mu_over_mach)
    Ks = rom.tangent(q_s, rom.params(plant.dT, np.zeros(rom.n_patches)))
    out = []
    for sE in (1 - TOLERANCE_E, 1 + TOLERANCE_E):
        for sr in (1 - TOLERANCE_RHO, 1 + TOLERANCE_RHO):
            K = (sE * Ks + ka * rom.A) / sr
            A = np.block([[np.zeros((n, n)), np.eye(n)], [-K, -ca * rom.G / sr]])
            B = np.vstack([plant.B[:n], plant.B[n:] / sr])
            Ad, Bd = statespace.discretize(A, B, Ts)
            out.append((Ad, Bd, statespace.LinearPlant(A, B, n, plant.lam, plant.mu_over_mach, plant.dT)))
    return out


def closed_loop(Ad_p, Bd_p, C_p, D_p, law) -> np.ndarray:
    """Transition matrix of plant ``(Ad_p, Bd_p, C_p, D_p)`` with the observer-based law ``law``
    (fields A, B, C, D, K, M of the firmware) in the loop; state ``[x, xp, u_prev]``."""
    nx, m = Ad_p.shape[0], Bd_p.shape[1]
    ne = law.A.shape[0]
    # xh = (I - M C) xp + M C_p x + M (D_p - D) u_prev;  u = -K xh
    Hx, Hp, Hu = law.M @ C_p, np.eye(ne) - law.M @ law.C, law.M @ (D_p - law.D)
    Ux, Up, Uu = -law.K @ Hx, -law.K @ Hp, -law.K @ Hu
    row_x = np.hstack([Ad_p + Bd_p @ Ux, Bd_p @ Up, Bd_p @ Uu])
    row_p = np.hstack([law.A @ Hx + law.B @ Ux, law.A @ Hp + law.B @ Up, law.A @ Hu + law.B @ Uu])
    row_u = np.hstack([Ux, Up, Uu])
    Phi = np.vstack([row_x, row_p, row_u])
    assert Phi.shape == (nx + ne + m, nx + ne + m)
    return Phi


def static_command(Ad_p, Bd_p, C_p, D_p, law, bias) -> np.ndarray:
    """Steady command (u / V_max) of the loop of :func:`closed_loop` when the readings carry the
    constant ``bias`` (reading minus the law's ``y_offset`` with the panel at its equilibrium;
    e.g. the interpolated static offset's error): ``u = [0 0 I] (I - Phi)^-1 G bias`` with ``G``
    the bias's way in through ``xh += M bias``. NaN where the loop is not stable (no steady state)."""
    Phi = closed_loop(Ad_p, Bd_p, C_p, D_p, law)
    m = Bd_p.shape[1]
    if spectral_radius(Phi) >= 1.0:
        return np.full(m, np.nan)
    Mb = law.M @ np.asarray(bias, float)
    Ub = -law.K @ Mb
    G = np.concatenate([Bd_p @ Ub, law.A @ Mb + law.B @ Ub, Ub])
    return np.linalg.solve(np.eye(Phi.shape[0]) - Phi, G)[-m:]    # a verdict, not a written number


def spectral_radius(Phi) -> float:
    """Largest |eigenvalue| (a verdict, not a written number: LAPACK is fine)."""
    return float(np.max(np.abs(np.linalg.eigvals(Phi))))


def peak_command(Phi, rom, nx: int, m: int, steps: int | None = None) -> float:
    """Peak |u| of the linear closed loop ``Phi`` from the standard disturbance: mode 1 displaced
    to a peak w of INITIAL_W_OVER_H h, estimate and command zero (:func:`peak_commands` of one)."""
    return float(peak_commands(np.asarray(Phi)[None], rom, m, steps)[0])


def peak_commands(Phis, rom, m: int, steps: int | None = None) -> np.ndarray:
    """:func:`peak_command` of a stack of closed loops ``Phis`` (k, N, N) at once: one batched
    product per step for every loop, the commands kept and their peak taken once at the end
    (inf where a loop's command passed 1e6 or overflowed)."""
    steps = PEAK_STEPS if steps is None else steps
    Phis = np.asarray(Phis, float)
    k, N = Phis.shape[0], Phis.shape[1]
    z = np.zeros((k, N, 1))
    z[:, 0, 0] = INITIAL_W_OVER_H * rom.h / rom.w_peak[0]
    u = np.empty((steps, k, m))
    for i in range(steps):
        z = Phis @ z
        u[i] = z[:, N - m:, 0]
    with np.errstate(invalid="ignore"):
        peak = np.max(np.abs(u), axis=(0, 2))
    return np.where(np.isfinite(peak) & (peak <= 1e6), peak, np.inf)


def _candidate(setup_pt, r: float):
    """The single-point design at ``setup_pt`` with input weight ``r`` (None if impossible there)."""
    try:
        return suppression.design_active(setup_pt, r_weight=r)
    except DesignImpossibleError:
        return None


def _law_view(act):
    """The firmware's tables of an :class:`design.suppression.ActiveDesign`."""
    return _Tables(act.lqr.Ad, act.lqr.Bd, act.kalman.C, act.kalman.D, act.lqr.K, act.kalman.M)


@dataclass
class _Tables:
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    K: np.ndarray
    M: np.ndarray


class _Candidates:
    """The candidate laws of one point, each designed when first asked for: the LQR of every
    input weight r0 x :data:`R_FACTORS` with the Kalman filter of every process noise x
    :data:`NOISE_FACTORS`, candidate (i, j) the i-th weight with the j-th filter.

    One plant, so each gain is one discrete Riccati solve on the design's own ZOH model (the
    design's own weight and noise are the design's gains, not solved again), and the
    controllability and detectability checks are the design's: the same gains as a full
    single-point design per candidate (tests/test_schedule_speed.py), without its continuous
    LQR (not part of the firmware's law)."""

    def __init__(self, sp, r0: float, noise_factors=None):
        self.act0 = _candidate(sp, r0)
        self.r0, self.rom = r0, sp.rom
        self.weights = [r0 * f for f in R_FACTORS]
        self.noises = [] if self.act0 is None else \
            [self.act0.process_noise * g for g in (NOISE_FACTORS if noise_factors is None else noise_factors)]
        self._lqr, self._kf, self._Gd = {}, {}, None

    def gain(self, i: int):
        """The LQR design of weight i (None where it cannot be designed)."""
        if i not in self._lqr:
            act0, r = self.act0, self.weights[i]
            if r == self.r0:
                self._lqr[i] = act0.lqr
            else:
                w = lqr.energy_weights(self.rom, act0.lqr.weights.q_weight, r)
                try:
                    K, poles = lqr.discrete_gain(act0.lqr.Ad, act0.lqr.Bd, w)
                    self._lqr[i] = dataclasses.replace(act0.lqr, K=K, poles=poles, weights=w, K_cont=None,
                                                       poles_cont=None)
                except DesignImpossibleError:
                    self._lqr[i] = None
        return self._lqr[i]

    def filter(self, j: int):
        """The Kalman design of process noise j (None where it cannot be designed)."""
        if j not in self._kf:
            act0, pn = self.act0, self.noises[j]
            if pn == act0.process_noise:
                self._kf[j] = act0.kalman
            else:
                if self._Gd is None:
                    n = act0.plant.n   # the filter's own ZOH model (observer.design)
                    self._Gd = statespace.discretize(act0.plant.A, np.vstack([np.zeros((n, n)), np.eye(n)]),
                                                     act0.Ts)
                rom = self.rom
                q_ref = rom.h / rom.w_peak[0]
                sigma_w = pn * rom.omega[0] ** 2 * q_ref     # as design_active's, operation for operation
                try:
                    self._kf[j] = observer.solve(*self._Gd, act0.kalman.C, act0.kalman.D, act0.sensors, sigma_w,
                                                 act0.kalman.undetectable)
                except DesignImpossibleError:
                    self._kf[j] = None
        return self._kf[j]

    def design(self, i: int, j: int):
        """Candidate (i, j) as an ActiveDesign (None where its gain or filter cannot be designed)."""
        lg = self.gain(i)
        kf = self.filter(j) if lg is not None else None
        if kf is None:
            return None
        return dataclasses.replace(self.act0, lqr=lg, kalman=kf, process_noise=self.noises[j])

    def all(self) -> list:
        """Every candidate that can be designed, [(ActiveDesign, r, process noise)], weight-major."""
        out = []
        for i, r in enumerate(self.weights):
            for j, pn in enumerate(self.noises):
                act = self.design(i, j)
                if act is not None:
                    out.append((act, r, pn))
        return out


def _choice_key(ok: bool, worst: float, pn: float, r: float, r0: float) -> tuple:
    """The order candidates are kept in (smallest first; see :func:`design_point`). For fixed
    ``pn`` and ``r`` it never decreases as ``worst`` grows, nor from ``ok`` to not ``ok``
    (every :data:`OBSERVER` and :data:`CHOICE`), so the key at ``ok`` and a partial worst radius
    bounds the key of the full evaluation from below."""
    robust = worst < 1.0 or CHOICE == "min-worst"
    # OBSERVER "fastest": the largest process noise first (the estimate recovers soonest)
    pref = {"fastest": -pn, "design-first": -pn if worst < 1.0 else 0.0}.get(OBSERVER, 0.0)
    if worst < 1.0 and WEIGHT == "design-first":
        return (not ok, False, False, pref, -r / r0, worst)
    return (not ok, not worst < 1.0, False, pref, worst if robust else -r / r0, 0.0)


@dataclass
class Basis:
    """The ONE reduced basis of a reduced-order schedule (``[control] order = N``): the design
    point's balanced truncation, ``x ~= V z`` and ``z = W x`` (``W V = I``), applied to every grid
    point's plant, so the reduced state ``z`` means the same at every point and the tables
    interpolate (:func:`design.reduced_order.project_active`)."""

    V: np.ndarray
    W: np.ndarray

    @property
    def order(self) -> int:
        return int(self.V.shape[1])


def _law_of(act, basis: Basis | None):
    """(the firmware's law, its ActiveDesign) of the full-order candidate ``act``: itself, or its
    LQR and Kalman filter redesigned on its plant projected on ``basis`` (None where that fails)."""
    if basis is None:
        return _law_view(act), act
    from .reduced_order import project_active
    try:
        red = project_active(act, basis.V, basis.W)
    except DesignImpossibleError:
        return None, None
    return _law_view(red), red


def _candidate_law(cs: _Candidates, i: int, j: int, basis: Basis | None):
    """``(design, law, nominal closed loop)`` of candidate (weight i, noise j) of a point, or
    None where it cannot be designed (or has no law on ``basis``)."""
    full = cs.design(i, j)
    if full is None:
        return None
    law, act = _law_of(full, basis)
    if law is None:
        return None
    return act, law, closed_loop(full.lqr.Ad, full.lqr.Bd, full.kalman.C, full.kalman.D, law)


def design_point(setup: ReducedSetup, lam: float, T: float, r0: float, u_max: float,
                 tset: robustness.ToleranceSet | None = None, noise_factors=None,
                 basis: Basis | None = None, switch_on=None) -> PointLaw:
    """The robust law of one grid point; raises :class:`DesignError` when no candidate can even
    be designed there (no equilibrium, unobservable, ...).

    Candidates (:class:`_Candidates`), and -- where the uncontrolled panel is stable -- the
    law switched off (K = 0, the estimator kept). Each is judged on the nominal plant (stable;
    peak command for the standard disturbance within ``u_max``: admissible) and on the tolerance
    plants ``tset`` at (lam, T) with :data:`robustness.DELAYS` (worst spectral radius < 1:
    robust). Kept: admissible first, then robust, then an active law before "off", then the
    fastest observer (:data:`OBSERVER`), then the smallest worst radius
    (:data:`CHOICE` "design-weight": the weight closest to the design's
    when none is robust); ties: the first candidate, weight-major. Do no harm: at a stable
    point an active law is only kept if it is robust, or less unstable over the tolerance
    plants than the uncontrolled panel.

    The kept candidate is the smallest :func:`_choice_key` (then the first), found best-first:
    candidates in the order of a lower bound of their key (admissible, worst radius 0), each
    designed and judged only when its bound does not already lose to the best held, its
    tolerance plants checked until its key passes the best (it cannot win then); the search
    ends at the first candidate whose bound loses (every later one's does).

    ``basis``: a reduced-order law (:class:`Basis`): each candidate's LQR and Kalman filter are
    redesigned on the point's plant projected on the basis, and judged in the loop with the
    FULL-order plants (nominal and tolerance), as the full-order candidates are.

    ``switch_on`` (a :class:`design.switch_on.SwitchOn`): where the uncontrolled panel flutters
    at (lam, T), the nonlinear criterion goes first among the admissible candidates
    (:func:`_switch_on_choice`)."""
    sp = at_point(setup, lam, T)
    cs = _Candidates(sp, r0, noise_factors)
    act0 = cs.act0
    if act0 is None:
        raise DesignError(f"schedule: no active law can be designed at lambda = {lam:g}, T = {T:g} K")
    rom, m = sp.rom, act0.lqr.Bd.shape[1]
    tp = robustness.plants(tset, lam, act0.plant.mu_over_mach, T, act0.Ts, act0.sensors) if tset else []
    rho_open = spectral_radius(act0.lqr.Ad)
    order = sorted((_choice_key(True, 0.0, pn, r, r0), (i, j))
                   for i, r in enumerate(cs.weights) for j, pn in enumerate(cs.noises))
    best, held, first = None, None, [None]
    record = None
    if switch_on is not None and switch_on.flutters(lam, T):
        held, record = _switch_on_choice(switch_on, lam, T, cs, tp, rom, m, r0, u_max, basis)
        order = []                     # the choice is made
    for low, (i, j) in order:
        if best is not None and (low, (i, j)) > best:
            break                      # this and every later candidate cannot beat the best
        cand = _candidate_law(cs, i, j, basis)
        if cand is None:
            continue
        act, law, Phi = cand
        r, pn = cs.weights[i], cs.noises[j]
        rho_n = spectral_radius(Phi)
        worst, peak, ok = float("inf"), float("inf"), False
        if rho_n < 1.0:
            # the tolerance plants first, as if admissible (a lower bound of the key); the peak
            # command only for a candidate that would then be the best
            def beaten(w, i=i, j=j, r=r, pn=pn, rho_n=rho_n):
                return best is not None and (_choice_key(True, max(rho_n, w), pn, r, r0), (i, j)) > best
            w = rho_n if beaten(0.0) else \
                max(rho_n, robustness.worst_radius(tp, law, robustness.DELAYS, beaten=beaten, first=first))
            if best is None or (_choice_key(True, w, pn, r, r0), (i, j)) < best:
                peak = float(peak_commands(Phi[None], rom, m)[0])
                ok = peak <= u_max
                worst = w if ok else float("inf")
        key = (_choice_key(ok, worst, pn, r, r0), (i, j))
        if best is None or key < best:
            best, held = key, (act, rho_n, worst, peak, ok, r, pn, "lqg")
    if held is None:
        raise DesignError(f"schedule: no active law can be designed at lambda = {lam:g}, T = {T:g} K")
    best = held
    robust_active = best[4] and best[2] < 1.0
    if rho_open < 1.0 and not robust_active:
        # do no harm: where the panel is stable and no active law is robust, the law is off
        # (K = 0, the estimator kept) unless the active one is less unstable over the tolerances
        base = act0 if basis is None else (_law_of(act0, basis)[1] or _projected_tables(act0, basis))
        off = dataclasses.replace(base, lqr=dataclasses.replace(base.lqr, K=np.zeros_like(base.lqr.K)))
        worst_off = max(rho_open, robustness.worst_radius(tp, _law_view(off), (0,)))
        if not best[4] or worst_off <= best[2]:
            best = (off, rho_open, worst_off, 0.0, True, float(best[5]), float(best[6]), "off")
    act, rho_n, worst, peak, ok, r, pn, kind = best
    if record is not None:
        record["law"] = kind
    return PointLaw(float(lam), float(T), act.lqr.Ad, act.lqr.Bd, act.kalman.C, act.kalman.D, act.lqr.K,
                    act.kalman.M, act.y_offset, act.q_eq, float(r), bool(ok), float(rho_n), worst, float(peak),
                    float(pn), kind, rho_open, record)


SWITCH_ON_CHUNK = 16
"""Candidates whose switch-on runs are asked for together, in the order of the linear rule: two
full tiles of the batched kernel (8 lanes each), so the runner can step them on two cores at
once (:func:`flutterquell.workflow.switch_on_runner`). The kept law does not depend on it (the
first candidate in that order whose runs decay at every phase, else the first that decays at
``t_on``; each run's verdict is its own, whatever it is batched with); the record's ``run``
and ``decaying`` counts do."""
SWITCH_ON_MAX = len(R_FACTORS) * len(NOISE_FACTORS)
"""Most admissible candidates run per fluttering node: the whole family (the design time's
bound: at most ``SWITCH_ON_MAX`` x len(switch_on.PHASES) saturated runs per node; the search
stops at the first chunk holding a candidate that decays at every phase)."""


def _switch_on_choice(so, lam: float, T: float, cs: _Candidates, tp: list, rom, m: int, r0: float, u_max: float,
                      basis: Basis | None):
    """``(held, record)``: the law of a node where the uncontrolled panel flutters. Every
    candidate is judged as in :func:`design_point` (nominal stability, peak command: admissible;
    the full worst radius over the tolerance plants), then the admissible ones, in the order of
    the linear rule (:func:`_choice_key`), are switched on saturated into the uncontrolled
    limit cycle (:class:`design.switch_on.SwitchOn`, :data:`SWITCH_ON_CHUNK` at a time, at most
    :data:`SWITCH_ON_MAX`): kept is the first whose runs decay at every switch-on phase (so: the
    decaying ones first, then robust, then the linear rule); where none does, the first that
    decays at the envelope's phase; where none does, the linear rule's choice."""
    from .switch_on import failures
    evals = []
    for i, r in enumerate(cs.weights):
        for j, pn in enumerate(cs.noises):
            cand = _candidate_law(cs, i, j, basis)
            if cand is None:
                continue
            act, law, Phi = cand
            rho_n = spectral_radius(Phi)
            worst, peak, ok = float("inf"), float("inf"), False
            if rho_n < 1.0:
                peak = float(peak_commands(Phi[None], rom, m)[0])
                ok = peak <= u_max
                if ok:
                    worst = max(rho_n, robustness.worst_radius(tp, law, robustness.DELAYS))
            evals.append(((_choice_key(ok, worst, pn, r, r0), (i, j)), (act, rho_n, worst, peak, ok, r, pn, "lqg")))
    if not evals:
        return None, None
    evals.sort(key=lambda e: e[0])
    linear = evals[0][1]
    adm = [e for e in evals if e[1][4]]
    n_adm, adm = len(adm), adm[:SWITCH_ON_MAX]
    n_ph = len(so.phases)
    tried, chosen = [], None
    for k in range(0, len(adm), SWITCH_ON_CHUNK):
        part = adm[k:k + SWITCH_ON_CHUNK]
        laws = [e[1][0].law() for e in part]
        for e, st in zip(part, so.verdicts(lam, T, laws)):
            tried.append((failures(st, n_ph), len(tried), e, st))
        if any(t[0] == 0 for t in tried):
            break
    if tried:
        best = min(tried, key=lambda t: (t[0], t[1]))
        chosen = best if best[0] < n_ph else None
    held = linear if chosen is None else chosen[2][1]

    def who(h):
        return {"r_weight": float(h[5]), "process_noise_fraction": float(h[6]),
                "robust": bool(h[4] and h[2] < 1.0)}
    lin_states = next((list(t[3]) for t in tried if t[2][1] is linear), None)
    return held, {"flutters": True, "uncontrolled_amplitude_w_over_h": so.uncontrolled([(lam, T)])[0].get(
                      "amplitude_w_over_h"),
                  "admissible": n_adm, "run": len(tried), "decaying": sum(t[0] < n_ph for t in tried),
                  "decaying_every_phase": sum(t[0] == 0 for t in tried),
                  "chosen": {**who(held), "states": list(chosen[3]) if chosen is not None else lin_states},
                  "linear_choice": {**who(linear), "states": lin_states},
                  "changed": held is not linear}


def _projected_tables(act, basis: Basis):
    """``act`` with its plant projected on ``basis`` and no estimator gain (M = 0): the tables of
    a law that is off where the projected point has no reduced Kalman filter."""
    lq, kf = act.lqr, act.kalman
    V, W = basis.V, basis.W
    return dataclasses.replace(act, lqr=dataclasses.replace(lq, Ad=W @ lq.Ad @ V, Bd=W @ lq.Bd, K=lq.K @ V),
                               kalman=dataclasses.replace(kf, C=kf.C @ V, M=np.zeros((V.shape[1], kf.C.shape[0]))))


def grid_laws(setup: ReducedSetup, lambdas, temps, r0: float, u_max: float, say=None,
              tset: robustness.ToleranceSet | None = None, done: dict | None = None, noise_factors=None,
              basis: Basis | None = None, switch_on=None) -> list:
    """The laws of every breakpoint pair, lambda-major (``done``: laws already designed, by
    (lam, T), reused when the auto grid is refined; ``switch_on``: the nonlinear criterion at
    fluttering nodes, :func:`design_point`, the uncontrolled runs of the new nodes batched first)."""
    out = []
    if switch_on is not None:
        switch_on.uncontrolled([(float(a), float(b)) for a in lambdas for b in temps
                                if done is None or (float(a), float(b)) not in done])
    for lam in lambdas:
        for T in temps:
            key = (float(lam), float(T))
            if done is not None and key in done:
                out.append(done[key])
                continue
            if say:
                say(f"schedule: lambda = {lam:.4g}, T = {T:.4g} K")
            out.append(design_point(setup, float(lam), float(T), r0, u_max, tset, noise_factors, basis, switch_on))
            if done is not None:
                done[key] = out[-1]
    return out


def most_robust(setup: ReducedSetup, pts: list, Ts: float) -> int:
    """Index of the gain set that stabilises the most grid points' nominal plants (ties: the
    smallest worst radius, then the first) -- the firmware's choice when a scheduling input is
    invalid. A gain set is dropped as soon as it has more unstable points than the best so
    far, or as many and a radius no smaller (the point that decided the last set first)."""
    best, hint = None, 0
    for k, law in enumerate(pts):
        order = [hint] + [i for i in range(len(pts)) if i != hint]
        unstable, worst, lost, arg = 0, 0.0, False, hint
        for i in order:
            p = pts[i]
            rho = spectral_radius(closed_loop(p.A, p.B, p.C, p.D, law))
            unstable += rho >= 1.0
            if rho > worst:
                worst, arg = rho, i
            if best is not None and (unstable > best[0] or (unstable >= best[0] and worst >= best[1])):
                lost = True
                break
        hint = arg
        if not lost:
            best = (unstable, worst, k)
    return best[2]


def cell(x: float, lo: float, hi: float, n: int) -> tuple[int, float, bool]:
    """(cell index, fraction in [0, 1], clipped) of ``x`` on ``n`` evenly spaced breakpoints
    from ``lo`` to ``hi``: outside the range it is clipped, never extrapolated (the firmware's rule)."""
    clipped = not (lo <= x <= hi)
    s = (min(max(x, lo), hi) - lo) / (hi - lo) * (n - 1)
    i = min(int(np.floor(s)), n - 2)
    return i, s - i, clipped


def _corners(sch: Schedule, lam: float, T: float) -> tuple:
    """((i, j, weight) of the four corners) of the bilinear interpolation at (lam, T), clipped."""
    i, fl, _ = cell(lam, sch.lambdas[0], sch.lambdas[-1], len(sch.lambdas))
    j, ft, _ = cell(T, sch.temps[0], sch.temps[-1], len(sch.temps))
    return ((i, j, (1 - fl) * (1 - ft)), (i + 1, j, fl * (1 - ft)), (i, j + 1, (1 - fl) * ft), (i + 1, j + 1, fl * ft))


def interpolate(sch: Schedule, lam: float, T: float) -> _Tables:
    """Bilinear interpolation of every table at (lam, T), clipped to the grid (what P_update does)."""
    w = _corners(sch, lam, T)
    names = ("A", "B", "C", "D", "K", "M")
    return _Tables(*(sum(c * getattr(sch.at(a, b), k) for a, b, c in w) for k in names))


def interpolated_offset(sch: Schedule, lam: float, T: float) -> np.ndarray:
    """The law's ``y_offset`` at (lam, T): the bilinear blend of the grid points' (clipped)."""
    return sum(c * sch.at(a, b).y_offset for a, b, c in _corners(sch, lam, T))


def nominal_plant(setup: ReducedSetup, act, lam: float, T: float):
    """ZOH plant ``(Ad, Bd, C, D)`` at (lam, T) about its static equilibrium (no design)."""
    return nominal_point(setup, act.Ts, act.sensors, lam, T)[0]


def nominal_point(setup: ReducedSetup, Ts: float, sensors, lam: float, T: float):
    """``((Ad, Bd, C, D), y_s)``: the ZOH plant at (lam, T) about its static equilibrium ``q_s``
    and the sensors' readings there, ``y_s = C [q_s, 0]`` (what a law's ``y_offset`` should be;
    the design's rule, :func:`design.suppression.design_active`)."""
    q = suppression.static_state(at_point(setup, lam, T))
    pl = statespace.linearize(setup.rom, lam, setup.case.flow.mu_over_mach, T, q)
    Ad, Bd = statespace.discretize(pl.A, pl.B, Ts)
    C, D = output_matrices(sensors, setup.rom, pl)
    return (Ad, Bd, C, D), C @ np.concatenate([q, np.zeros(setup.rom.n)])


def verify(setup: ReducedSetup, act, sch: Schedule, factor: int = 4, plants: dict | None = None) -> dict:
    """Frozen-point check on a grid ``factor`` times finer (cell midpoints and corners included):
    the nominal plant at each point (``plants``: by (lam, T), kept between calls) with the
    interpolated law in the loop. Counts the points
    stable, lists the unstable ones inside a cell whose four corners are all within authority,
    and those where the uncontrolled panel is stable (do no harm: the law made them unstable)."""
    nl, nt = len(sch.lambdas), len(sch.temps)
    lams = np.linspace(sch.lambdas[0], sch.lambdas[-1], factor * (nl - 1) + 1)
    temps = np.linspace(sch.temps[0], sch.temps[-1], factor * (nt - 1) + 1)
    stable, bad_in_authority, worst, harm = 0, [], 0.0, []
    worst_static, saturating = 0.0, []
    for lam in lams:
        for T in temps:
            key = (float(lam), float(T))
            if plants is None or key not in plants:
                try:
                    pl = nominal_point(setup, act.Ts, act.sensors, *key)
                except DesignImpossibleError:
                    pl = None
                if plants is not None:
                    plants[key] = pl       # the auto grid's next check shares its points
            else:
                pl = plants[key]
            if pl is None:
                continue
            (Ad, Bd, C, D), y_s = pl
            law = interpolate(sch, *key)
            rho = spectral_radius(closed_loop(Ad, Bd, C, D, law))
            worst = max(worst, rho)
            if rho < 1.0:
                stable += 1
                # the static command for the interpolated y_offset's error (a blend of the
                # corners' static readings, not the panel's own): saturated, it leaves no authority
                u_s = float(np.max(np.abs(static_command(Ad, Bd, C, D, law, y_s - interpolated_offset(sch, *key)))))
                worst_static = max(worst_static, u_s)
                if u_s >= act.u_max:
                    saturating.append([key[0], key[1], u_s])
                continue
            if spectral_radius(Ad) < 1.0:          # the panel alone is stable there: harm
                harm.append([float(lam), float(T)])
            i, _, _ = cell(float(lam), lams[0], lams[-1], nl)
            j, _, _ = cell(float(T), temps[0], temps[-1], nt)
            if all(sch.at(a, b).within_authority for a in (i, i + 1) for b in (j, j + 1)):
                bad_in_authority.append([float(lam), float(T)])
    return {"grid": [len(lams), len(temps)], "points": len(lams) * len(temps), "stable": stable,
            "unstable_within_authority": bad_in_authority, "worst_spectral_radius": worst,
            "unstable_where_uncontrolled_stable": harm,
            "worst_static_command": worst_static, "static_command_saturates": saturating}


def _sizes(env_grid) -> tuple:
    return AUTO_START if env_grid == "auto" else tuple(env_grid)


def design(setup: ReducedSetup, act, say=None, basis: Basis | None = None, switch_on_runner=None) -> Schedule:
    """The schedule of the case's ``[envelope]`` around the single-point design ``act`` (its
    weights, sensors and period). ``grid = "auto"``: from :data:`AUTO_START`, the breakpoints
    of both axes doubled (n -> 2n - 1, at most :data:`AUTO_MAX`) while the frozen-point check
    on the grid four times finer finds an unstable point in a cell within authority, or one
    where the uncontrolled panel is stable, and the grown grid's tables fit the case's
    ``[target] flash_bytes`` in every numeric type (:func:`refinement`; design.json
    ``schedule.verification.refinement`` and the printed line say why it stopped). Every point's
    law is robust over the tolerance set (:func:`design.robustness.tolerance_set`, built once:
    :data:`robustness.PLY_DRAWS` FE projections). ``basis``: a reduced-order schedule, every
    point's law designed on its plant projected on the one basis (:func:`design_point`).
    ``switch_on_runner``: the closed-loop runs of ``[envelope] switch_on``
    (:data:`design.switch_on.Runner`; the workflow passes
    :func:`flutterquell.workflow.switch_on_runner`); required when the criterion is on."""
    import time
    t0 = time.perf_counter()
    env = section(setup.case, "envelope")
    ts = thermal_setup(setup)
    bx = box(ts)
    r0, u_max = float(act.lqr.weights.r_weight), float(act.u_max)
    if say:
        say(f"schedule: tolerance set ({robustness.PLY_DRAWS} ply-angle projections)")
    tset = robustness.tolerance_set(ts, act.sensors)
    noise = None
    if COMMON_OBSERVER:
        # one observer bandwidth for the whole grid: the robust choice at the case's own point
        # (blending observers of different bandwidths between neighbours is not a stable law)
        own = design_point(ts, float(setup.case.flow.lambda_), float(setup.dT), r0, u_max, tset, basis=basis)
        noise = (own.process_noise_fraction / float(act.process_noise),)
    n = _sizes(env.grid)
    done, plants = {}, {}
    flash = section(setup.case, "target").flash()
    so = None
    if env.switch_on:
        if switch_on_runner is None:
            raise DesignError("[envelope] switch_on = true needs the saturated switch-on runs of the harness: design "
                              "with flutterquell design / run, pass switch_on_runner "
                              "(flutterquell.workflow.switch_on_runner), or set [envelope] switch_on = false")
        so = switch_on_runs(ts, act.Ts, act.sensors, u_max, switch_on_runner)
    while True:
        lams = np.linspace(bx.lam[0], bx.lam[1], n[0])
        temps = np.linspace(bx.temperature[0], bx.temperature[1], n[1])
        pts = grid_laws(ts, lams, temps, r0, u_max, say, tset, done, noise, basis, so)
        sch = Schedule(lams, temps, bx.distribution, pts, most_robust(ts, pts, act.Ts))
        sch.verification = verify(ts, act, sch, plants=plants)
        if so is not None:
            sch = _guard_switch_on(ts, act, sch, plants, done, (r0, u_max, tset, noise, basis), say)
        if so is not None:
            sch.verification["switch_on"] = verify_switch_on(ts, sch, so, r0)
        grow = grown(n, pts, flash)
        v = sch.verification
        v["flash"] = grid_footprint(pts, n, flash)
        stop = refinement(env.grid, n, grow, v, grid_footprint(pts, grow, flash) if grow != n else None)
        if stop is not None:
            v["auto"] = env.grid == "auto"
            v["refinement"] = stop
            v["tolerance_plants"] = len(tset)
            if say:
                say(f"schedule: {stop['text']} ({time.perf_counter() - t0:.0f} s)")
                if so is not None:
                    say(switch_on_line(sch, so))
                if v["static_command_saturates"]:
                    say(static_warning(v, u_max))
                if not v["flash"]["fits"]:
                    say(f"schedule: warning: the {n[0]} x {n[1]} grid's tables take "
                        f"{v['flash']['tables_bytes'][v['flash']['largest']]} B in {v['flash']['largest']} "
                        f"(+ {footprint.CODE_ALLOWANCE_BYTES} B of code), more than the [target] flash of {flash} B")
            return sch
        n = grow


def switch_on_runs(ts: ReducedSetup, Ts: float, sensors, u_max: float, runner):
    """The :class:`design.switch_on.SwitchOn` of a schedule's design on the thermal setup ``ts``
    (:func:`thermal_setup`): its points are :func:`at_point`, the uncontrolled linear radius that
    of :func:`nominal_point`'s discrete plant (None without a static equilibrium)."""
    from .switch_on import SwitchOn

    def radius(lam: float, T: float):
        try:
            (Ad, _, _, _), _ = nominal_point(ts, Ts, sensors, lam, T)
        except DesignImpossibleError:      # no equilibrium: the trend decides
            return None
        return spectral_radius(Ad)
    return SwitchOn(Ts, sensors, u_max, runner, lambda lam, T: at_point(ts, lam, T), radius)


def _frozen_failures(v: dict) -> set:
    """The frozen check's failing points: unstable within authority, or where the panel is calm."""
    return {tuple(x) for k in ("unstable_within_authority", "unstable_where_uncontrolled_stable") for x in v[k]}


def _guard_switch_on(ts: ReducedSetup, act, sch: Schedule, plants: dict, done: dict, args: tuple, say=None) -> Schedule:
    """The switch-on choice may not cost the frozen check: where a frozen point fails (unstable
    within authority, or where the panel is calm) that passes with the linear rule's laws at the
    nodes the criterion changed, the changed corners of its cell get the linear rule's law back
    (their ``switch_on`` record says so: ``changed`` false, ``reverted`` with the point), until no
    such point is left. ``args``: (r0, u_max, tolerance set, observer noise, basis)."""
    r0, u_max, tset, noise, basis = args
    nl, nt = len(sch.lambdas), len(sch.temps)
    while True:
        changed = [k for k, p in enumerate(sch.points) if p.switch_on and p.switch_on.get("changed")]
        if not changed:
            return sch
        linear = {k: design_point(ts, sch.points[k].lam, sch.points[k].T, r0, u_max, tset, noise, basis, None)
                  for k in changed}
        lin_pts = [linear.get(k, p) for k, p in enumerate(sch.points)]
        lin = Schedule(sch.lambdas, sch.temps, sch.distribution, lin_pts, most_robust(ts, lin_pts, act.Ts))
        cost = _frozen_failures(sch.verification) - _frozen_failures(verify(ts, act, lin, plants=plants))
        if not cost:
            return sch
        revert = {}
        for lam, T in sorted(cost):
            i, _, _ = cell(lam, sch.lambdas[0], sch.lambdas[-1], nl)
            j, _, _ = cell(T, sch.temps[0], sch.temps[-1], nt)
            for k in (a * nt + b for a in (i, i + 1) for b in (j, j + 1)):
                if k in linear:
                    revert.setdefault(k, [float(lam), float(T)])
        if not revert:                       # cannot happen (an unchanged cell blends the same laws)
            return sch
        pts = list(sch.points)
        for k, at in revert.items():
            rec = {**sch.points[k].switch_on, "changed": False, "reverted": {
                "frozen_point": at, "why": "the switch-on law's blend fails the frozen check there, the "
                                          "linear rule's passes"}}
            pts[k] = dataclasses.replace(linear[k], switch_on=rec)
            done[(float(pts[k].lam), float(pts[k].T))] = pts[k]
            if say:
                say(f"schedule: switch-on law at lambda = {pts[k].lam:.4g}, T = {pts[k].T:.4g} K reverted to the "
                    f"linear rule's: its blend fails the frozen check at ({at[0]:.4g}, {at[1]:.4g} K)")
        sch = Schedule(sch.lambdas, sch.temps, sch.distribution, pts, most_robust(ts, pts, act.Ts))
        sch.verification = verify(ts, act, sch, plants=plants)


def verify_switch_on(setup: ReducedSetup, sch: Schedule, so, r0: float) -> dict:
    """The blended law's saturated switch-on run (:mod:`design.switch_on`, the envelope's t_on)
    at every cell midpoint where the uncontrolled panel flutters. A failing midpoint is
    ``within_authority`` when a law of the family is shown to recover there, as the envelope's
    verdict (harness/envelope.py ``authority_verdict``): :func:`authority_law`'s linear peak
    command scaled to the limit cycle's amplitude is within u_max ("linear"), or that law,
    saturated, decays from the same limit cycle ("nonlinear-run"). ``failing_within_authority``
    lists (lam, T) of those: ``grid = "auto"`` refines on them (:func:`refinement`)."""
    from .control_law import ActiveLaw
    mids = [(0.5 * float(sch.lambdas[i] + sch.lambdas[i + 1]), 0.5 * float(sch.temps[j] + sch.temps[j + 1]))
            for i in range(len(sch.lambdas) - 1) for j in range(len(sch.temps) - 1)]
    unc = so.uncontrolled(mids)
    flut = [(p, u) for p, u in zip(mids, unc) if u["state"] != "decay"]
    cases = []
    for (lam, T), _ in flut:
        t = interpolate(sch, lam, T)
        cases.append((lam, T, ActiveLaw(t.K, t.M, t.A, t.B, t.C, t.D, so.u_max, interpolated_offset(sch, lam, T))))
    states = so.states(cases)
    rows, runs = [], []
    for ((lam, T), u), st in zip(flut, states):
        row = {"lambda": lam, "temperature": T, "uncontrolled": u["state"],
               "uncontrolled_amplitude_w_over_h": u.get("amplitude_w_over_h"), "blend": st,
               "within_authority": None, "authority_basis": None}
        if st != "decay":
            peak, a_act = authority_law(setup, lam, T, r0)
            A = max(float(u.get("amplitude_w_over_h") or 0.0), INITIAL_W_OVER_H)
            if a_act is not None and peak * A / INITIAL_W_OVER_H <= so.u_max:
                row.update(within_authority=True, authority_basis="linear")
            elif a_act is not None:
                runs.append((row, (lam, T, a_act.law())))
            else:
                row["within_authority"] = False
        rows.append(row)
    for (row, _), st in zip(runs, so.states([c for _, c in runs])):
        row.update(within_authority=st == "decay", authority_basis="nonlinear-run" if st == "decay" else None)
    return {"points": "cell midpoints", "midpoints": len(mids), "fluttering": len(flut),
            "blend_decays": sum(r["blend"] == "decay" for r in rows), "rows": rows,
            "failing_within_authority": [[r["lambda"], r["temperature"]] for r in rows
                                         if r["blend"] != "decay" and r["within_authority"]]}


def switch_on_line(sch: Schedule, so) -> str:
    """The design's line for the switch-on criterion (nodes changed, midpoints, runs and time)."""
    recs = [p.switch_on for p in sch.points if p.switch_on is not None]
    v = sch.verification.get("switch_on", {})
    decaying = sum(bool(r["chosen"]["states"]) and r["chosen"]["states"][0] == "decay" for r in recs)
    return (f"schedule: switch-on criterion: {len(recs)} fluttering node(s), {sum(r['changed'] for r in recs)} "
            f"law(s) changed by it, {decaying} decaying; midpoints: the blend decays at "
            f"{v.get('blend_decays', 0)} of {v.get('fluttering', 0)} fluttering, "
            f"{len(v.get('failing_within_authority', []))} failing within authority "
            f"({so.runs} saturated runs, {so.seconds:.0f} s)")


def static_warning(v: dict, u_max: float) -> str:
    """The design's line for frozen points whose static command (:func:`verify`) saturates."""
    pts = v["static_command_saturates"]
    lam, T, u = max(pts, key=lambda p: p[2])
    return (f"schedule: warning: at {len(pts)} of {v['points']} frozen points the law's static command for the "
            f"interpolated y_offset's error (the bilinear blend of the grid points' static readings against the "
            f"panel's own) reaches u_max = {u_max:g} (worst {u:.2f} at lambda {lam:.4g}, T {T:.4g} K): the "
            f"actuator is saturated by a static deflection there")


def grid_footprint(pts: list, n: tuple, flash: int | None) -> dict:
    """:func:`design.footprint.fits` of an ``n[0]`` x ``n[1]`` grid of laws shaped like ``pts``
    (their sizes, and the tables none of them needs left out)."""
    st = footprint.structure([p.C for p in pts], [p.D for p in pts], [p.y_offset for p in pts])
    nx, m, ny = pts[0].A.shape[0], pts[0].B.shape[1], pts[0].C.shape[0]
    return {"grid": [int(n[0]), int(n[1])], **footprint.fits(int(n[0] * n[1]), nx, ny, m, st, flash)}


def grown(n: tuple, pts: list, flash: int | None) -> tuple:
    """The auto grid's next size after ``n``: both axes refined (n -> 2n - 1, at most
    :data:`AUTO_MAX`) when its tables fit the flash in every numeric type; else lambda alone, else
    T alone, whichever fits first; else both (the refinement then stops on the flash). Lambda
    first: the static equilibrium, whose interpolated readings the law subtracts, bends most with
    lambda (paper-single: -0.099, -0.043, -0.035 h at lambda 145, 290, 362.5 and T 14.4 K; 3 x 3
    saturates the static command at 3 of 81 frozen points, 5 x 3 at none, and 5 x 5 does not fit)."""
    both = tuple(min(2 * k - 1, m) for k, m in zip(n, AUTO_MAX))
    if both == n or grid_footprint(pts, both, flash)["fits"]:
        return both
    for one in ((both[0], n[1]), (n[0], both[1])):
        if one != n and grid_footprint(pts, one, flash)["fits"]:
            return one
    return both


def refinement(grid, n: tuple, grow: tuple, v: dict, next_fp: dict | None) -> dict | None:
    """Why the grid is final (None: refine to ``grow``, :func:`grown`). ``grid`` "auto" refines
    while the frozen check ``v`` finds an unstable point within authority, a harmed one, or one
    whose static command saturates (``static_command_saturates``), or the switch-on check a
    cell midpoint within authority whose blended law does not decay
    (``switch_on.failing_within_authority``, :func:`verify_switch_on`), up to :data:`AUTO_MAX`, and
    only while the grown grid's tables fit the target's flash in every numeric type (design.json
    serves all three: the type is chosen at code generation).
    {stopped: "fixed" | "clean" | "grid-max" | "flash", grid, next_grid, next_flash, text}."""
    bad = len(v["unstable_within_authority"]) + len(v["unstable_where_uncontrolled_stable"]) + \
        len(v.get("static_command_saturates", [])) + len(v.get("switch_on", {}).get("failing_within_authority", []))
    size = f"{n[0]} x {n[1]}"
    out = {"grid": [int(n[0]), int(n[1])], "next_grid": None, "next_flash": None}
    if grid != "auto":
        return {**out, "stopped": "fixed", "text": f"grid {size} (envelope.grid)"}
    if not bad:
        so = "" if "switch_on" not in v else \
            f" and the switch-on check at the {v['switch_on']['midpoints']} cell midpoint(s)"
        return {**out, "stopped": "clean", "text": f"auto grid {size}: the frozen check on the {v['grid'][0]} x "
                f"{v['grid'][1]} grid{so} is clean"}
    if grow == n:
        return {**out, "stopped": "grid-max", "text": f"auto grid {size}: refinement stops at the largest grid "
                f"(schedule.AUTO_MAX) with {bad} frozen point(s) unstable within authority, harmed or "
                "statically saturated, or switch-on midpoint(s) failing within authority"}
    if not next_fp["fits"]:
        t = next_fp["largest"]
        return {**out, "stopped": "flash", "next_grid": [int(grow[0]), int(grow[1])], "next_flash": next_fp,
                "text": f"auto grid {size}: refinement stops before {grow[0]} x {grow[1]}: its tables would take "
                        f"{next_fp['tables_bytes'][t]} B in {t} (+ {footprint.CODE_ALLOWANCE_BYTES} B of code), "
                        f"more than the [target] flash of {next_fp['limit_bytes']} B; {bad} frozen point(s) "
                        "stay unstable within authority, harmed or statically saturated, or switch-on "
                        "midpoint(s) failing within authority"}
    return None


def to_json(sch: Schedule) -> dict:
    """design.json ``schedule`` (typed by :class:`design.files.ScheduleRecord`)."""
    def axis(v):
        return {"lo": float(v[0]), "hi": float(v[-1]), "n": len(v), "breakpoints": [float(x) for x in v]}
    pts = [{"lambda": p.lam, "temperature": p.T, "A": p.A, "B": p.B, "C": p.C, "D": p.D, "K": p.K,
            "M": p.M, "y_offset": p.y_offset, "q_s": p.q_s, "r_weight": p.r_weight,
            "within_authority": p.within_authority, "spectral_radius_nominal": p.rho_nominal,
            "spectral_radius_worst": p.rho_worst if np.isfinite(p.rho_worst) else None,
            "spectral_radius_open": p.rho_open, "process_noise_fraction": p.process_noise_fraction,
            "law": p.law, "switch_on": p.switch_on,
            "peak_command_ratio": p.peak_command_ratio if np.isfinite(p.peak_command_ratio) else None}
           for p in sch.points]
    return {"kind": "scheduled", "order": "lambda-major: points[i * n_temperature + j]",
            "lambda": axis(sch.lambdas), "temperature": axis(sch.temps), "distribution": sch.distribution,
            "robust_index": sch.robust_index, "points": pts, "verification": sch.verification,
            "robustness": {"method": "scenario choice of the LQR input weight and the Kalman process noise "
                                     "(observer bandwidth) over the tolerance plants: E x rho corners and "
                                     "ply-angle draws projected on the fixed basis, 0 and 1 extra sample of delay",
                           "r_factors": list(R_FACTORS), "noise_factors": list(NOISE_FACTORS),
                           "E": TOLERANCE_E, "rho": TOLERANCE_RHO, "ply_angle_deg": robustness.PLY_ANGLE_DEG,
                           "ply_draws": robustness.PLY_DRAWS, "delays": list(robustness.DELAYS),
                           "common_observer": COMMON_OBSERVER,
                           "choice": choice_rule(switch_on_used(sch)),
                           "do_no_harm": "where the uncontrolled panel is stable and no active law is robust, "
                                         "the point's law is off (K = 0)"}}


def switch_on_used(sch: Schedule) -> bool:
    """Whether the schedule was designed with the switch-on criterion (``[envelope] switch_on``)."""
    return "switch_on" in sch.verification


def choice_rule(switch_on: bool) -> dict:
    """design.json ``schedule.robustness.choice``: the rule a node's law was chosen by."""
    from .switch_on import PHASES
    order = ["admissible (nominal stable, peak command for the standard disturbance within u_max)"]
    if switch_on:
        order.append("at a node where the uncontrolled panel flutters: the saturated switch-on run from its "
                     "limit cycle decays at every phase, then at the envelope's phase (candidates run in the "
                     f"order below, at most {SWITCH_ON_MAX})")
    order += ["robust (worst spectral radius over the tolerance plants < 1)", f"observer: {OBSERVER}",
              f"weight: {WEIGHT}", f"choice when none is robust: {CHOICE}"]
    return {"observer": OBSERVER, "choice": CHOICE, "weight": WEIGHT, "switch_on": bool(switch_on),
            "switch_on_phases_mode1_periods": list(PHASES) if switch_on else None,
            "switch_on_max_candidates": SWITCH_ON_MAX if switch_on else None, "order": order}


def authority_law(setup: ReducedSetup, lam: float, T: float, r0: float):
    """``(peak, design)``: the candidate of :data:`R_FACTORS` (the case's process noise) that
    stabilises the nominal linear plant at (lam, T) with the smallest peak |u| for the standard
    disturbance, and that peak (``(inf, None)``: none stabilises). The loop is linear, so for a
    disturbance of amplitude A (w/h) the peak is this x A / INITIAL_W_OVER_H."""
    sp = at_point(setup, lam, T)
    best = (float("inf"), None)
    for f in R_FACTORS:
        act = _candidate(sp, r0 * f)
        if act is None:
            continue
        Phi = closed_loop(act.lqr.Ad, act.lqr.Bd, act.kalman.C, act.kalman.D, _law_view(act))
        if spectral_radius(Phi) < 1.0:
            peak = peak_command(Phi, sp.rom, Phi.shape[0], act.lqr.Bd.shape[1])
            if peak < best[0]:
                best = (peak, act)
    return best


def authority_peak(setup: ReducedSetup, lam: float, T: float, r0: float) -> float:
    """The smallest peak |u| over the candidates (:data:`R_FACTORS`) that stabilise the nominal
    linear plant at (lam, T), for the standard disturbance (inf: none stabilises); see
    :func:`authority_law`."""
    return authority_law(setup, lam, T, r0)[0]


def authority(setup: ReducedSetup, lam: float, T: float, r0: float, u_max: float,
              amplitude: float = INITIAL_W_OVER_H) -> bool:
    """Linear authority at (lam, T) for a disturbance of ``amplitude`` (w/h; the standard 0.01 h
    by default, the uncontrolled limit cycle's for the envelope): some candidate stabilises the
    nominal linear plant with a peak command, scaled to ``amplitude``, within ``u_max``. A
    sufficient condition; the envelope adds the nonlinear run (harness/envelope.py)."""
    return authority_peak(setup, lam, T, r0) * max(amplitude, INITIAL_W_OVER_H) / INITIAL_W_OVER_H <= u_max
