"""Passive suppression: series R–L shunts on the patches, tuned by pole placement.

Linear electromechanical model in charge form (one circuit per patch, ``V = Cs^-1 (Q - b^T q)``)::

    q'' + c G q' + (K_a + b Cs^-1 b^T) q - b Cs^-1 Q = 0
    L Q'' + R Q'  + Cs^-1 Q - Cs^-1 b^T q          = 0

with ``K_a = K + lambda' A + dT K_g,T`` the short-circuit aeroelastic stiffness. The tuning
maximises the smallest damping ratio of the eigenvalues in the flutter band (the modes that
coalesce and the electrical modes tuned into them): the paper's pole placement. On a
one-mode model this lands on the closed form (Hagood & von Flotow): with
``delta = omega_e / omega_E`` (``omega_e = 1/sqrt(L Cs)``) and ``r = R Cs omega_E`` the
characteristic polynomial is ``s^4 + r delta^2 s^3 + (1 + K^2 + delta^2) s^2
+ r delta^2 (1 + K^2) s + delta^2`` and the double-root optimum is ``delta = 1 + K^2``,
``r delta^2 = 2 K sqrt(1 + K^2)``, ``zeta = K / 2``. (The coefficient of ``s^3`` is
``R / (L omega_E) = r delta^2``; writing it as ``r`` alone, as some summaries do, puts the
optimal resistance off by the factor ``delta^2``.)
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass, replace

import numpy as np
import scipy.linalg as la
from scipy.optimize import minimize

from .lqr import DesignError, NoPassiveDampingError
from .modal import ReducedModel


@dataclass
class ShuntModel:
    """Linear electromechanical matrices (see the module docstring) at one flight condition."""

    Ka: np.ndarray          # (n, n) short-circuit aeroelastic stiffness
    Cq: np.ndarray          # (n, n) aerodynamic damping
    b: np.ndarray           # (n, m) modal force per volt of each patch
    Cs: np.ndarray          # (m, m) capacitance at fixed q
    n: int
    m: int
    Cp: np.ndarray | None = None   # (m,) clamped patch capacitance (the part a tolerance scales)

    def with_capacitance_factor(self, c: float) -> ShuntModel:
        """The same model with every clamped patch capacitance scaled by ``c`` (drift, tolerance)."""
        if c == 1.0:
            return self
        Cp = np.diag(self.Cs) if self.Cp is None else self.Cp
        return replace(self, Cs=self.Cs + (c - 1.0) * np.diag(Cp))

    @classmethod
    def from_rom(cls, rom: ReducedModel, lam: float, mu_over_mach: float, dT: float = 0.0,
                 q0: np.ndarray | None = None) -> "ShuntModel":
        """Linearisation at ``lam``, ``dT`` about the static state ``q0`` (default flat)."""
        ka, ca = rom.aero_coefficients(lam, mu_over_mach)
        q0 = np.zeros(rom.n) if q0 is None else np.asarray(q0, float)
        Ka = rom.tangent(q0, rom.params(dT, np.zeros(rom.n_patches))) + ka * rom.A
        b = -rom.dforce_dp(q0)[:, rom.patch_index]
        return cls(Ka, ca * rom.G, b, rom.Cs.copy(), rom.n, rom.n_patches, np.asarray(rom.Cp, float).copy())

    def eigenvalues(self, R, L) -> np.ndarray:
        """Finite eigenvalues (1/s) of the shunted system with resistances R, inductances L."""
        n, m = self.n, self.m
        R = np.broadcast_to(np.asarray(R, float), (m,)); L = np.broadcast_to(np.asarray(L, float), (m,))
        Ci = np.linalg.inv(self.Cs)
        K = np.block([[self.Ka + self.b @ Ci @ self.b.T, -self.b @ Ci], [-Ci @ self.b.T, Ci]])
        C = np.zeros((n + m, n + m)); C[:n, :n] = self.Cq; C[n:, n:] = np.diag(R)
        M = np.eye(n + m); M[n:, n:] = np.diag(L)
        N = n + m
        A = np.block([[np.zeros((N, N)), np.eye(N)], [-K, -C]])
        E = np.block([[np.eye(N), np.zeros((N, N))], [np.zeros((N, N)), M]])
        s = la.eig(A, E, right=False)
        return s[np.isfinite(s)]

    def short_circuit_eigenvalues(self) -> np.ndarray:
        n = self.n
        A = np.block([[np.zeros((n, n)), np.eye(n)], [-self.Ka, -self.Cq]])
        return np.linalg.eigvals(A)


def damping_ratio(s: np.ndarray) -> np.ndarray:
    """Damping ratios -Re(s)/|s| of the eigenvalues ``s`` (rad/s)."""
    return -s.real / np.maximum(np.abs(s), 1e-300)


def flutter_band(model: ShuntModel, targets, factor: float = 1.5) -> float:
    """Upper frequency (rad/s) of the eigenvalues the tuning acts on.

    ``factor`` times the larger of the least-damped short-circuit frequency (the flutter
    mode) and the targeted modes' own short-circuit frequencies.
    """
    s = model.short_circuit_eigenvalues()
    s = s[s.imag > 0]
    worst = s[np.argmin(damping_ratio(s))]
    w_targets = np.sqrt(np.maximum(np.diag(model.Ka)[list(targets)], 0.0))
    return factor * max(abs(worst.imag), float(np.max(w_targets)))


def objective(model: ShuntModel, R, L, band: float) -> float:
    """Smallest damping ratio among the oscillatory eigenvalues below ``band`` rad/s."""
    s = model.eigenvalues(R, L)
    s = s[(s.imag > 1e-9 * np.abs(s)) & (s.imag < band)]
    if len(s) == 0:
        return 1.0
    return float(damping_ratio(s).min())


def current_limit(R: float, L: float, Cs: float, V_max: float) -> float:
    """The synthetic inductor's current limit (A): the current the series R-L branch draws at
    the patch's full voltage ``V_max`` at its electrical resonance ``omega_e = 1/sqrt(L Cs)``,
    ``V_max / |R + j omega_e L|`` (design.json ``shunts[].current_limit_A``; the firmware
    saturates its current command there)."""
    return float(V_max / abs(R + 1j * L / np.sqrt(L * Cs)))


class LimitedShunts:
    """Series R-L circuits whose current is limited to ``+-i_max``, as the firmware's synthetic
    inductor: the inductor current is the state, each step's new current is clipped and the
    recursion continues from the clipped value (anti-windup, :class:`codegen.reference.ShuntLaw`).

    One step of ``h`` s: the exact response of ``L I' + R I = -V`` with ``V`` held at the
    mid-step value extrapolated from the last two voltages (second order), clipped; the plant
    is driven with the mean of the currents at both ends of the step (trapezoidal charge), so
    the driven current never exceeds the limit either."""

    def __init__(self, R, L, i_max, h: float, I0, V0):
        R, L = np.asarray(R, float), np.asarray(L, float)
        self.i_max = np.asarray(i_max, float)
        self.phi = np.exp(-R * h / L)
        safe = np.where(R > 0, R, 1.0)
        self.gain = np.where(R > 0, np.expm1(-R * h / L) / safe, -h / L)     # I response per volt
        self.I = np.clip(np.asarray(I0, float), -self.i_max, self.i_max)
        self.V, self.V_prev = np.asarray(V0, float).copy(), np.asarray(V0, float).copy()

    def drive(self) -> np.ndarray:
        """Advance the currents one step from the last voltage; the current to hold over it (A)."""
        V_mid = 1.5 * self.V - 0.5 * self.V_prev
        I_new = np.clip(self.phi * self.I + self.gain * V_mid, -self.i_max, self.i_max)
        held = 0.5 * (self.I + I_new)
        self.I = I_new
        return held

    def observe(self, V) -> None:
        """The patch voltages (V) at the end of the step."""
        self.V_prev, self.V = self.V, np.asarray(V, float).copy()


def hagood_guess(model: ShuntModel, target: int, patch: int):
    """Closed-form (R, L) of one patch for one mode, from its generalised coupling K^2."""
    wE = np.sqrt(model.Ka[target, target]) if model.Ka[target, target] > 0 else 1.0
    Cs = model.Cs[patch, patch]
    K2 = model.b[target, patch] ** 2 / (Cs * wE**2)
    delta = 1.0 + K2
    r = 2.0 * np.sqrt(K2) * np.sqrt(1.0 + K2) / delta**2      # r = R Cs omega_E
    return r / (Cs * wE), 1.0 / (Cs * (delta * wE) ** 2), K2


@dataclass(frozen=True)
class Tolerance:
    """Relative component tolerances (fractions): each R and L, and the patch capacitance C_p.

    R and L vary independently per shunt; C_p (a material property drifting with
    temperature) varies by one common factor for every patch.
    """

    R: float = 0.05
    L: float = 0.05
    Cp: float = 0.10

    def corners(self, m: int) -> list:
        """``(fR (m,), fL (m,), fC)`` factors: the centre of the box, then all its corners."""
        out = [(np.ones(m), np.ones(m), 1.0)]
        signs = [(-1.0, 1.0) if t > 0 else (0.0,) for t in (self.R,) * m + (self.L,) * m + (self.Cp,)]
        for sg in itertools.product(*signs):
            if not any(sg):
                continue
            sg = np.array(sg)
            out.append((1.0 + self.R * sg[:m], 1.0 + self.L * sg[m:2 * m], 1.0 + self.Cp * sg[-1]))
        return out

    def to_json(self) -> dict:
        return {"R": self.R, "L": self.L, "Cp": self.Cp}

    def describe(self) -> str:
        return f"R +-{100 * self.R:g} %, L +-{100 * self.L:g} %, C_p +-{100 * self.Cp:g} %"


def worst_case(model: ShuntModel, R, L, band: float, tol: Tolerance):
    """Smallest :func:`objective` over the tolerance box: ``(zeta_worst, (fR, fL, fC))``."""
    R = np.broadcast_to(np.asarray(R, float), (model.m,)); L = np.broadcast_to(np.asarray(L, float), (model.m,))
    models = {}
    worst, where = np.inf, None
    for fR, fL, fC in tol.corners(model.m):
        mc = models.setdefault(fC, model.with_capacitance_factor(fC))
        z = objective(mc, R * fR, L * fL, band)
        if z < worst:
            worst, where = z, (fR, fL, fC)
    return float(worst), where


@dataclass
class ShuntTuning:
    """Optimal series R–L values per patch, the damping reached and the initial guess."""

    R: np.ndarray
    L: np.ndarray
    zeta_min: float
    band_rad_s: float
    targets: list
    guess_R: np.ndarray
    guess_L: np.ndarray
    K2: np.ndarray
    zeta_short: float
    tolerance: Tolerance | None = None
    zeta_min_nominal: float | None = None    # the tuned R, L with exact components
    zeta_min_worst: float | None = None      # the worst corner of the tolerance box
    worst_corner: tuple | None = None        # (fR, fL, fC) factors of that corner
    nominal_R: np.ndarray | None = None      # the optimum for exact components
    nominal_L: np.ndarray | None = None
    zeta_nominal_optimum: float | None = None
    zeta_worst_of_nominal_optimum: float | None = None
    harm: dict | None = None                 # the do-no-harm record (design.shunt_harm.tune)


def tune(model: ShuntModel, targets, band: float | None = None) -> ShuntTuning:
    """Jointly tune one R–L shunt per patch, patch j aimed at basis mode ``targets[j]``.

    Nelder–Mead on log R, log L from the closed-form guesses (and detuned restarts),
    maximising :func:`objective`. Raises :class:`DesignError` for a non-positive optimum.
    """
    targets = list(targets)
    if len(targets) != model.m:
        raise DesignError(f"shunt: {model.m} patch(es) but {len(targets)} target mode(s)")
    band = flutter_band(model, targets) if band is None else band
    guess = [hagood_guess(model, t, j) for j, t in enumerate(targets)]
    R0 = np.array([g[0] for g in guess]); L0 = np.array([g[1] for g in guess])
    K2 = np.array([g[2] for g in guess])
    m = model.m

    def f(p):
        return -objective(model, np.exp(p[:m]), np.exp(p[m:]), band)

    best = None
    for sR, sL in ((1.0, 1.0), (1.0, 0.7), (1.0, 1.4), (3.0, 1.0), (0.3, 1.0)):
        x0 = np.concatenate([np.log(R0 * sR), np.log(L0 * sL)])
        res = minimize(f, x0, method="Nelder-Mead",
                       options={"xatol": 1e-7, "fatol": 1e-10, "maxiter": 4000 * m, "maxfev": 8000 * m})
        if best is None or res.fun < best.fun:
            best = res
    R, L = np.exp(best.x[:m]), np.exp(best.x[m:])
    if not (np.all(R > 0) and np.all(L > 0) and np.all(np.isfinite(R)) and np.all(np.isfinite(L))):
        raise DesignError("shunt: the tuning gave a non-positive R or L")
    runaway = (R < 1e-6 * R0) | (R > 1e6 * R0) | (L < 1e-3 * L0) | (L > 1e3 * L0)
    s0 = model.short_circuit_eigenvalues()
    s0 = s0[(s0.imag > 0) & (s0.imag < band)]
    # no gain: the panel still flutters with the best circuits and they add nothing (below 1e-3 of
    # the short-circuit damping ratio) to it (the optimum slid to a rail, possibly just inside the runaway limits)
    zeta_sc = float(damping_ratio(s0).min()) if len(s0) else 1.0
    if not np.any(runaway) and -best.fun < 0.0 and -best.fun - zeta_sc <= 1e-3 * abs(zeta_sc) + 1e-6:
        runaway = np.ones(m, bool)
    if np.any(runaway):
        j = int(np.flatnonzero(runaway)[0])
        raise NoPassiveDampingError(_runaway_text(j, R, L, R0, L0, K2, s0, targets))
    return ShuntTuning(R, L, -float(best.fun), band, targets, R0, L0, K2, float(damping_ratio(s0).min()))


def _runaway_text(j, R, L, R0, L0, K2, s0, targets=None) -> str:
    """Why no R-L value works, with the numbers: the short-circuit panel's least-damped mode
    against the most one shunt can add (about K/2, Hagood & von Flotow's optimum)."""
    zs = damping_ratio(s0) if len(s0) else np.array([1.0])
    k = int(np.argmin(zs))
    f = abs(s0[k].imag) / (2 * np.pi) if len(s0) else float("nan")
    gain = 0.5 * float(np.sqrt(max(K2[j], 0.0)))
    need = (f"the short-circuited panel's least-damped mode ({f:.1f} Hz) has a damping ratio of {zs[k]:.3g} "
            f"(growth rate {s0[k].real:.3g} 1/s)" if len(s0) and zs[k] < 0 else
            "the short-circuited panel is already damped in the flutter band")
    can = (f"one shunt adds at most about K/2 = {gain:.3g} (K^2 = {K2[j]:.3g})" if K2[j] < 1.0 else
           f"the targeted mode's short-circuit stiffness is nearly zero at this load (K^2 = {K2[j]:.3g}: the panel "
           "is at or past buckling), so no tuned circuit applies")
    del targets
    return (f"shunt: no R-L value for shunt {j + 1} adds damping to the flutter band: {need}, while "
            f"{can}; the tuning ran away to R = {R[j]:.3g} ohm, "
            f"L = {L[j]:.3g} H (closed form {R0[j]:.3g} ohm, {L0[j]:.3g} H). Bring the case nearer its flutter "
            "boundary (flutterquell analyze: [flow] lambda, [thermal]), enlarge the patch, or tune the shunts on the "
            "unheated panel ([shunt] tune_at = \"cold\")")


def sweep(model: ShuntModel, R, L, band: float, n_track: int | None = None):
    """Frequencies (Hz) and damping ratios of the band's eigenvalues along a path of (R, L).

    ``R`` and ``L`` are arrays (k, m) (one row per point). Rows are sorted by frequency and
    padded with NaN to ``n_track`` entries.
    """
    R = np.atleast_2d(R); L = np.atleast_2d(L)
    rows_f, rows_z = [], []
    for r, l in zip(R, L):
        s = model.eigenvalues(r, l)
        s = s[(s.imag > 0) & (s.imag < band)]
        s = s[np.argsort(s.imag)]
        rows_f.append(s.imag / (2 * np.pi)); rows_z.append(damping_ratio(s))
    k = n_track or max(len(x) for x in rows_f)
    F = np.full((len(rows_f), k), np.nan); Z = np.full_like(F, np.nan)
    for i, (fr, z) in enumerate(zip(rows_f, rows_z)):
        F[i, :min(k, len(fr))] = fr[:k]; Z[i, :min(k, len(z))] = z[:k]
    return F, Z


ADDED_DAMPING_MIN = 1e-4
"""Least rise of the worst-case smallest damping ratio over the short circuit that counts as
added damping."""


def tune_robust(model: ShuntModel, targets, tol: Tolerance, band: float | None = None,
                allow_fragile: bool = False) -> ShuntTuning:
    """Tune for the worst case over the tolerance box ``tol`` (max-min of :func:`objective`).

    Starts from the exact-component optimum of :func:`tune` (and detuned copies of it) and
    maximises the smallest damping ratio over the box's centre and corners
    (:func:`worst_case`), within a decade in R and a factor 3 in L of that optimum. Raises
    :class:`DesignError` when no R-L value adds damping over the box, or when the worst
    corner is unstable (``zeta_min_worst <= 0``) unless ``allow_fragile``; an allowed fragile
    design keeps the exact-component optimum (the max-min of an unstable box is no design).
    """
    nom = tune(model, targets, band)
    band, m = nom.band_rad_s, model.m
    zw_nom, _ = worst_case(model, nom.R, nom.L, band, tol)

    x_nom = np.concatenate([np.log(nom.R), np.log(nom.L)])
    # stay within a decade in R and a factor 3 in L of the exact-component optimum: beyond,
    # a shunt is in effect disconnected (the search would otherwise open a circuit)
    lim = np.concatenate([np.full(m, np.log(10.0)), np.full(m, np.log(3.0))])

    def clip(p):
        return np.clip(p, x_nom - lim, x_nom + lim)

    def f(p):
        return -worst_case(model, np.exp(clip(p)[:m]), np.exp(clip(p)[m:]), band, tol)[0]

    best = None
    for sR in (1.0, 2.0, 0.5):
        x0 = x_nom + np.concatenate([np.full(m, np.log(sR)), np.zeros(m)])
        res = minimize(f, x0, method="Nelder-Mead",
                       options={"xatol": 1e-3, "fatol": 1e-6, "maxiter": 400 * m, "maxfev": 400 * m})
        if best is None or res.fun < best.fun:
            best = res
    best.x = clip(best.x)
    R, L = np.exp(best.x[:m]), np.exp(best.x[m:])
    zw, corner = worst_case(model, R, L, band, tol)
    if zw < nom.zeta_short + ADDED_DAMPING_MIN:
        raise NoPassiveDampingError(
            f"shunt: with the tolerance {tol.describe()} ([shunt.tolerance]) no R-L value adds damping "
            f"to the flutter band (best worst-case smallest damping ratio {zw:.3g}, short circuit "
            f"{nom.zeta_short:.3g})")
    if zw <= 0.0 and not allow_fragile:
        fr, fl, fc = corner
        raise DesignError(f"shunt: fragile design: with the tolerance {tol.describe()} ([shunt.tolerance]) the worst "
                          f"corner (R x{', '.join(f'{x:g}' for x in fr)}, L x{', '.join(f'{x:g}' for x in fl)}, "
                          f"C_p x{fc:g}) is unstable (smallest damping ratio {zw:.3g}; "
                          f"exact components {nom.zeta_min:.3g}); "
                          "set [shunt] allow_fragile = true to accept it, or narrow the tolerance")
    if zw <= 0.0 or zw <= zw_nom:
        # allowed fragile (no R-L value is stable over the whole box) or no better than the
        # exact-component optimum: keep that optimum, the best damping with exact components
        R, L, zw = nom.R, nom.L, zw_nom
        corner = worst_case(model, R, L, band, tol)[1]
    return replace(nom, R=R, L=L, zeta_min=objective(model, R, L, band), tolerance=tol,
                   zeta_min_nominal=objective(model, R, L, band), zeta_min_worst=zw,
                   worst_corner=(corner[0].tolist(), corner[1].tolist(), float(corner[2])),
                   nominal_R=nom.R, nominal_L=nom.L, zeta_nominal_optimum=nom.zeta_min,
                   zeta_worst_of_nominal_optimum=zw_nom)
