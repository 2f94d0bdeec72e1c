"""Active flutter suppression: LQR state feedback on the linearised modal model.

Cost ``J = int x^T Q x + u^T R u dt`` with ``u = V/V_max``; by default
``Q = q_weight * E / E_ref`` where ``x^T E x = 2 x`` mechanical energy (``q^T K q + q'^T q'``)
and ``E_ref`` the energy of mode 1 with peak |w| = h, so ``x^T Q x ~ q_weight`` at a
limit cycle of one thickness; ``R = r_weight * I``. The continuous gain is the paper's
(eq. 55); the firmware uses the discrete LQR of the zero-order-hold model at its rate.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .statespace import LinearPlant, discretize
from .errors import DesignImpossibleError


class DesignError(DesignImpossibleError):
    """A design that cannot work (names what and why): uncontrollable, unstable, ..."""


class NoPassiveDampingError(DesignError):
    """No R-L value of the shunts adds damping to the flutter band (the designer then falls back
    to the active-only design when the case allows active control)."""


class ShuntHarmError(NoPassiveDampingError):
    """No R-L value adds damping at the design point without harm somewhere in the envelope box
    (:mod:`design.shunt_harm`): the same fallback as :class:`NoPassiveDampingError`."""


@dataclass
class Weights:
    """LQR weights: ``Q`` (2n, 2n), ``R`` (m, m)."""

    Q: np.ndarray
    R: np.ndarray
    q_weight: float
    r_weight: float


def energy_weights(rom, q_weight: float = 1.0, r_weight: float = 1.0) -> Weights:
    """The default weights described in the module docstring."""
    if not (q_weight > 0 and r_weight > 0):
        raise DesignError(f"control.q and control.r must be > 0 (got {q_weight}, {r_weight})")
    n = rom.n
    Kp = 0.5 * (rom.K + rom.K.T)
    E = np.block([[Kp, np.zeros((n, n))], [np.zeros((n, n)), np.eye(n)]])
    q_ref = rom.h / rom.w_peak[0]
    E_ref = rom.omega[0] ** 2 * q_ref**2
    return Weights(q_weight * E / E_ref, r_weight * np.eye(rom.n_patches), q_weight, r_weight)


def modal_names(rom, vecs: np.ndarray) -> list:
    """[m, n] label of the basis mode dominating each (right) eigenvector's displacement part."""
    n = rom.n
    return [rom.labels[int(np.argmax(np.abs(v[:n]) * rom.w_peak))] for v in vecs.T]


STABLE_MARGIN = 1e-9
"""An eigenvalue s of the continuous plant is stable when Re s < -STABLE_MARGIN |s| (1/s)."""


def unreached_modes(A: np.ndarray, M: np.ndarray, rom, side: str = "input", tol: float = 1e-7) -> list[dict]:
    """The eigenvalues of ``A`` that ``M`` does not touch (PBH): ``side="input"``, ``M = B``
    (left eigenvectors: the patches cannot move the mode); ``side="output"``, ``M = C`` (right
    eigenvectors: the sensors cannot see it).

    One row per mode label: ``{"mode": [m, n], "eigenvalue": [re, im] (1/s, the least stable
    of that label), "stable": bool}``.
    """
    lam, V = np.linalg.eig(A)
    if side == "input":
        W = np.linalg.inv(V).conj().T                  # left eigenvectors (columns)
        Mn = M / max(np.linalg.norm(M), 1e-300)
        score = np.abs(W.conj().T @ Mn).max(axis=1) / np.linalg.norm(W, axis=0)
    else:
        Mn = M / np.maximum(np.linalg.norm(M, axis=1, keepdims=True), 1e-300)
        score = np.abs(Mn @ V).max(axis=0) / np.linalg.norm(V, axis=0)
    rows: dict = {}
    for i in np.flatnonzero(score < tol):
        label = tuple(modal_names(rom, V[:, [i]])[0])
        s_i = complex(lam[i])
        if label not in rows or s_i.real > rows[label].real:
            rows[label] = s_i
    return [{"mode": list(k), "eigenvalue": [v.real, abs(v.imag)],
             "stable": bool(v.real < -STABLE_MARGIN * abs(v))} for k, v in sorted(rows.items())]


def modes_text(rows) -> str:
    """``(m, n) (Re s = ... 1/s)`` of each row of :func:`unreached_modes`, comma-separated."""
    return ", ".join(f"({r['mode'][0]}, {r['mode'][1]}) (Re s = {r['eigenvalue'][0]:.4g} 1/s)" for r in rows)


def check_controllable(plant: LinearPlant, rom, tol: float = 1e-7) -> list[dict]:
    """Stabilisability (PBH): the modes the patches cannot move are returned when they are
    stable at the plant's lambda and temperature; an unstable one raises :class:`DesignError`
    naming it and where a patch would reach it."""
    rows = unreached_modes(plant.A, plant.B, rom, "input", tol)
    bad = [r for r in rows if not r["stable"]]
    if bad:
        raise DesignError(
            "not stabilisable: the patches exert no force on the unstable mode(s) " + modes_text(bad)
            + f" at lambda = {plant.lam:g}, dT = {plant.dT:g} K; a patch reaches an (m, n) mode where its "
            "shape is not antisymmetric about the patch: move a patch off the mode's nodal lines "
            "(x = k a/m, y = k b/n) or add one there")
    return rows


@dataclass
class LQRDesign:
    """Gains: ``K_cont`` (m, 2n) continuous, ``K`` (m, 2n) discrete at ``Ts``; poles."""

    K_cont: np.ndarray
    K: np.ndarray
    Ad: np.ndarray
    Bd: np.ndarray
    Ts: float
    poles_cont: np.ndarray
    poles: np.ndarray
    weights: Weights
    uncontrollable: list = field(default_factory=list)   # stable modes the patches cannot move


def discrete_gain(Ad: np.ndarray, Bd: np.ndarray, weights: Weights) -> tuple:
    """``(K, poles)``: the discrete LQR gain of the ZOH model ``(Ad, Bd)`` (the gain schedule
    solves one plant at several input weights with this alone; :func:`design` adds the
    paper's continuous gain and the controllability check)."""
    import control
    # the discrete cost sums x^T Q x Ts: scaling Q and R alike leaves the gain unchanged
    Kd, _, pd = control.dlqr(Ad, Bd, weights.Q, weights.R)
    if np.max(np.abs(pd)) >= 1.0:
        raise DesignError(f"discrete LQR closed loop is unstable (|z| max = {np.max(np.abs(pd)):.6f})")
    return np.asarray(Kd), np.asarray(pd)


def design(plant: LinearPlant, rom, Ts: float, weights: Weights) -> LQRDesign:
    """Continuous LQR (paper) and discrete LQR of the ZOH model at period ``Ts`` (s)."""
    import control          # here, not at import: python-control loads matplotlib and scipy.signal
    unreached = check_controllable(plant, rom)
    Kc, _, pc = control.lqr(plant.A, plant.B, weights.Q, weights.R)
    Ad, Bd = discretize(plant.A, plant.B, Ts)
    Kd, pd = discrete_gain(Ad, Bd, weights)
    if np.max(np.real(pc)) >= 0:
        raise DesignError("continuous LQR closed loop is unstable")
    return LQRDesign(np.asarray(Kc), np.asarray(Kd), Ad, Bd, Ts, np.asarray(pc), np.asarray(pd), weights,
                     unreached)
