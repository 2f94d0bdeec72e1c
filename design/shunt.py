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

from dataclasses import dataclass

import numpy as np
import scipy.linalg as la
from scipy.optimize import minimize

from .lqr import DesignError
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

    @classmethod
    def from_rom(cls, rom: ReducedModel, lam: float, mu_over_mach: float, dT: float = 0.0,
                 q0: np.ndarray | None = None) -> "ShuntModel":
        """Linearisation at ``lam``, ``dT`` about the static state ``q0`` (default flat)."""
        ka, ca = rom.aero_coefficients(lam, mu_over_mach)
        q0 = np.zeros(rom.n) if q0 is None else np.asarray(q0, float)
        Ka = rom.tangent(q0, rom.params(dT, np.zeros(rom.n_patches))) + ka * rom.A
        b = -rom.dforce_dp(q0)[:, rom.patch_index]
        return cls(Ka, ca * rom.G, b, rom.Cs.copy(), rom.n, rom.n_patches)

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


def hagood_guess(model: ShuntModel, target: int, patch: int):
    """Closed-form (R, L) of one patch for one mode, from its generalised coupling K^2."""
    wE = np.sqrt(model.Ka[target, target]) if model.Ka[target, target] > 0 else 1.0
    Cs = model.Cs[patch, patch]
    K2 = model.b[target, patch] ** 2 / (Cs * wE**2)
    delta = 1.0 + K2
    r = 2.0 * np.sqrt(K2) * np.sqrt(1.0 + K2) / delta**2      # r = R Cs omega_E
    return r / (Cs * wE), 1.0 / (Cs * (delta * wE) ** 2), K2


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
    if np.any(runaway):
        j = int(np.flatnonzero(runaway)[0])
        raise DesignError(f"shunt: the tuning of shunt {j + 1} ran away (R = {R[j]:.3g} ohm, L = {L[j]:.3g} H "
                          f"against the closed-form {R0[j]:.3g} ohm, {L0[j]:.3g} H): no R-L value adds damping "
                          f"to the flutter band of this model (best smallest damping ratio {-best.fun:.3g})")
    s0 = model.short_circuit_eigenvalues()
    s0 = s0[(s0.imag > 0) & (s0.imag < band)]
    return ShuntTuning(R, L, -float(best.fun), band, targets, R0, L0, K2, float(damping_ratio(s0).min()))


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
