"""Do no harm by construction: the shunts' linear growth rates over the envelope box.

Piston-theory aerodynamics make the panel non-self-adjoint, so a lightly damped electrical
resonance can coalesce with an aeroelastic branch it crosses and flutter with it: R-L shunts
tuned at the design point can destabilise the panel at a lower lambda, where mode 1's
frequency (rising with lambda towards the coalescence) passes their electrical frequency.

:class:`HarmGrid` holds the linear electromechanical model (:class:`design.shunt.ShuntModel`,
about the static equilibrium) at every node of a lambda x T grid over the envelope's default
box (:func:`box`: lambda 0.5..2 x the design's, T 0..1.5 x the case's amplitude, or of the
buckling amplitude when unheated). The shunts do no harm on it when, at every node, the
largest growth rate (1/s) with the shunts is at most the short-circuited (uncontrolled)
panel's plus :data:`HARM_TOL` of its magnitude::

    a_shunt <= a_open + HARM_TOL |a_open|

Where the panel is stable (a_open < 0) the shunted panel decays, at least (1 - HARM_TOL) as
fast; where it flutters it grows at most (1 + HARM_TOL) as fast; at the open-loop boundary
(a_open = 0) the shunts may not move it. Nodes without a static equilibrium are skipped.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .lqr import DesignError, ShuntHarmError
from .shunt import ShuntModel, Tolerance

HARM_TOL = 0.04
"""Relative excess of the shunted growth rate over the uncontrolled one that counts as harm.
Near a supercritical Hopf point the limit-cycle amplitude goes as the square root of the
growth rate, so 4 % in growth is 2 % in amplitude: the envelope's firmware-in-the-loop
``worse`` tolerance (:data:`harness.do_no_harm.WORSE_TOL`)."""
GRID_N = (13, 5)
"""Grid sizes (lambda, T) of the constraint: 0.125 x the design lambda apart, finer than the
envelope's default 9 x 5."""
LAMBDA_BOX = (0.5, 2.0)
"""lambda range of the box as multiples of the design lambda (the envelope's default grid)."""
T_BOX = 1.5
"""T range of the box: 0..T_BOX x the case's amplitude, or x the buckling amplitude when unheated."""


def box(lam: float, T_case: float, T_buckling: float, T_max: float | None = None) -> tuple[tuple, tuple]:
    """((lam_lo, lam_hi), (0, T_hi)) of the envelope's default box
    (:func:`harness.envelope.default_grids`); ``T_max`` (K) replaces its upper temperature
    (``[shunt] no_harm_temperature_max``)."""
    T_hi = T_BOX * (T_case if T_case > 0 else T_buckling) if T_max is None else T_max
    return (LAMBDA_BOX[0] * lam, LAMBDA_BOX[1] * lam), (0.0, float(T_hi))


@dataclass
class HarmGrid:
    """The shunted system's matrices at each grid node, stacked for one batched eigensolve."""

    lam: np.ndarray          # (G,) lambda of each node
    T: np.ndarray            # (G,) temperature amplitude (K)
    K: np.ndarray            # (G, N, N) stiffness of [q, Q] (N = n + m)
    Cq: np.ndarray           # (G, n, n) aerodynamic damping
    open_growth: np.ndarray  # (G,) largest real part of the short-circuited panel (1/s)
    n: int
    m: int
    box: tuple = ()
    distribution: str = ""
    skipped: tuple = ()      # (lam, T) nodes without a static equilibrium
    models: list = field(default_factory=list, repr=False)   # the ShuntModel of each node

    @classmethod
    def from_models(cls, nodes, models, box=(), distribution="", skipped=()) -> HarmGrid:
        n, m = models[0].n, models[0].m
        K = [_stiffness(sm) for sm in models]
        ao = np.array([float(np.max(sm.short_circuit_eigenvalues().real)) for sm in models])
        return cls(np.array([x for x, _ in nodes], float), np.array([t for _, t in nodes], float),
                   np.array(K), np.array([sm.Cq for sm in models]), ao, n, m, tuple(box), distribution,
                   tuple(skipped), list(models))

    def growth(self, R, L, fC: float = 1.0) -> np.ndarray:
        """Largest real part (1/s) of the shunted system at every node (one batched eigensolve)."""
        n, m, N = self.n, self.m, self.n + self.m
        R = np.broadcast_to(np.asarray(R, float), (m,)); L = np.broadcast_to(np.asarray(L, float), (m,))
        K = self.K if fC == 1.0 else self._with_capacitance(fC)
        minv = np.concatenate([np.ones(n), 1.0 / L])
        G = len(self.lam)
        A = np.zeros((G, 2 * N, 2 * N))
        A[:, :N, N:] = np.eye(N)
        A[:, N:, :N] = -minv[None, :, None] * K
        A[:, N:n + N, N:n + N] = -self.Cq
        A[:, N + n:, N + n:] = -np.diag(R / L)
        return np.linalg.eigvals(A).real.max(axis=1)

    def _with_capacitance(self, fC: float) -> np.ndarray:
        return np.array([_stiffness(sm.with_capacitance_factor(fC)) for sm in self.models])

    def excess(self, R, L, fC: float = 1.0) -> np.ndarray:
        """``a_shunt - a_open - HARM_TOL |a_open|`` (1/s) at every node: harm where positive."""
        return self.growth(R, L, fC) - self.open_growth - HARM_TOL * np.abs(self.open_growth)

    def check(self, R, L, tol: Tolerance | None = None) -> dict:
        """The record of ``R``, ``L`` on the grid (design.json ``passive.do_no_harm`` fields):
        harmed nodes, the worst one, and (with ``tol``) the worst over the tolerance box."""
        a = self.growth(R, L)
        e = a - self.open_growth - HARM_TOL * np.abs(self.open_growth)
        k = int(np.argmax(e))
        out = {"satisfied": bool(e[k] <= 0.0), "max_excess_1_s": float(e[k]),
               "harmed_nodes": int(np.sum(e > 0.0)),
               "destabilised_nodes": int(np.sum((self.open_growth < 0.0) & (a > 0.0))),
               "worst_node": {"lambda": float(self.lam[k]), "temperature": float(self.T[k]),
                              "open_growth_1_s": float(self.open_growth[k]), "shunt_growth_1_s": float(a[k])}}
        if tol is not None:
            worst = max(float(np.max(self.excess(R * fR, L * fL, fC))) for fR, fL, fC in tol.corners(self.m))
            out["max_excess_over_tolerance_1_s"] = worst
        return out

    def record(self) -> dict:
        """The grid as design.json states it."""
        (l0, l1), (t0, t1) = self.box
        return {"lambda": [l0, l1, int(len(np.unique(self.lam)))], "temperature": [t0, t1, int(len(np.unique(self.T)))],
                "distribution": self.distribution, "nodes": int(len(self.lam)), "tolerance": HARM_TOL,
                "rule": "a_shunt <= a_open + tolerance |a_open| at every node (largest real parts, 1/s)",
                "skipped_nodes": [list(x) for x in self.skipped]}


def _stiffness(sm: ShuntModel) -> np.ndarray:
    """Stiffness of the shunted system in [q, Q] (:meth:`ShuntModel.eigenvalues`)."""
    Ci = np.linalg.inv(sm.Cs)
    return np.block([[sm.Ka + sm.b @ Ci @ sm.b.T, -sm.b @ Ci], [-Ci @ sm.b.T, Ci]])


def grid(rom, mu_over_mach: float, lam: float, T_case: float, T_buckling: float, distribution: str,
         n=GRID_N, T_max: float | None = None) -> HarmGrid:
    """The :class:`HarmGrid` of ``rom`` (whose thermal load is ``distribution``) over :func:`box`."""
    from . import statespace
    (l0, l1), (t0, t1) = bx = box(lam, T_case, T_buckling, T_max)
    nodes, models, skipped = [], [], []
    for T in np.linspace(t0, t1, n[1]):
        for x in np.linspace(l0, l1, n[0]):
            try:
                q0 = statespace.equilibrium(rom, float(x), float(T))
            except statespace.EquilibriumError:
                skipped.append((float(x), float(T)))
                continue
            nodes.append((float(x), float(T)))
            models.append(ShuntModel.from_rom(rom, float(x), mu_over_mach, float(T), q0))
    if not models:
        raise DesignError(f"shunt: no node of the do-no-harm box (lambda {l0:g}..{l1:g}, T {t0:g}..{t1:g} K) "
                          "has a static equilibrium")
    return HarmGrid.from_models(nodes, models, bx, distribution, skipped)


def setup_grid(setup, n=GRID_N, T_max: float | None = None) -> HarmGrid:
    """The :class:`HarmGrid` of a design's reduced setup: its thermal distribution, or the
    paper's sine field when the case is unheated (as the envelope, :mod:`harness.operating_point`)."""
    from . import linear, loads, modal, thermal
    dist = setup.distribution if setup.distribution != "none" else "sine"
    rom = setup.rom if setup.distribution != "none" else modal.reduce(
        setup.model, setup.modes, setup.basis, loads.load_cases(setup.model, dist))
    T_b = float(linear.critical_temperature(setup.model, thermal.prestress(setup.model, dist).KG))
    return grid(rom, setup.case.flow.mu_over_mach, setup.case.flow.lambda_, float(setup.dT), T_b, dist, n, T_max)


SEARCH_LIMITS = (100.0, 3.0)
"""The constrained search stays within these factors of the tolerance-robust R and L."""


def tune(model: ShuntModel, targets, tol: Tolerance, harm: HarmGrid, band: float | None = None,
         allow_fragile: bool = False, allow_harm: bool = False):
    """The tolerance-robust tuning (:func:`design.shunt.tune_robust`) subject to doing no harm on
    ``harm``: the R-L values of the best worst-case design-point damping among those whose
    :meth:`HarmGrid.excess` is nowhere positive (exact components).

    When the robust optimum already does no harm it is kept. Otherwise Nelder-Mead on log R,
    log L from detuned copies of it, any harmful value ranked below every harmless one.
    Raises :class:`ShuntHarmError` when no harmless value adds damping, unless ``allow_harm``
    (then the robust optimum, flagged ``satisfied: false``)."""
    from dataclasses import replace

    from scipy.optimize import minimize

    from .shunt import ADDED_DAMPING_MIN, objective, tune_robust, worst_case
    rob = tune_robust(model, targets, tol, band, allow_fragile)
    band, m = rob.band_rad_s, model.m
    first = harm.check(rob.R, rob.L, tol)
    rec = {**harm.record(), "constrained": False,
           "unconstrained": {"R_ohm": rob.R.tolist(), "L_henry": rob.L.tolist(), "zeta_min_worst": rob.zeta_min_worst,
                             **{k: first[k] for k in ("max_excess_1_s", "harmed_nodes", "destabilised_nodes",
                                                      "worst_node")}}}
    if first["satisfied"]:
        return replace(rob, harm={**rec, **first})
    x_c = np.log(np.concatenate([rob.R, rob.L]))
    lim = np.log(np.concatenate([np.full(m, SEARCH_LIMITS[0]), np.full(m, SEARCH_LIMITS[1])]))

    def f(p):
        p = np.clip(p, x_c - lim, x_c + lim)
        R, L = np.exp(p[:m]), np.exp(p[m:])
        e = float(np.max(harm.excess(R, L)))
        return 1.0 + e if e > 0.0 else -worst_case(model, R, L, band, tol)[0]

    best = None
    for sR, sL in ((1.0, 1.0), (3.0, 1.0), (1.0, 1.5), (3.0, 1.5), (10.0, 1.0), (1.0, 0.7)):
        x0 = x_c + np.log(np.concatenate([np.full(m, sR), np.full(m, sL)]))
        res = minimize(f, x0, method="Nelder-Mead",
                       options={"xatol": 1e-2, "fatol": 1e-5, "maxiter": 200 * m, "maxfev": 200 * m})
        if best is None or res.fun < best.fun:
            best = res
    p = np.clip(best.x, x_c - lim, x_c + lim)
    R, L = np.exp(p[:m]), np.exp(p[m:])
    ok = best.fun < 1.0
    zw, corner = worst_case(model, R, L, band, tol)
    if not ok or zw < rob.zeta_short + ADDED_DAMPING_MIN:
        why = (f"at best {best.fun - 1.0:.3g} 1/s of harm" if not ok else
               f"the best harmless value's worst-case smallest damping ratio is {zw:.3g}, short circuit "
               f"{rob.zeta_short:.3g}")
        w = first["worst_node"]
        text = (f"shunt: no R-L value adds damping at the design point and does no harm over the envelope box "
                f"(lambda {harm.box[0][0]:g}..{harm.box[0][1]:g}, T {harm.box[1][0]:g}..{harm.box[1][1]:.3g} K: "
                f"{why}); the tolerance-robust tuning destabilises {first['destabilised_nodes']} node(s) where the "
                f"panel is stable and is worse at {first['harmed_nodes'] - first['destabilised_nodes']} fluttering "
                f"node(s) (worst: lambda {w['lambda']:.4g}, T {w['temperature']:.3g} K, growth "
                f"{w['shunt_growth_1_s']:+.3g} 1/s against {w['open_growth_1_s']:+.3g} uncontrolled); set "
                "[shunt] allow_harm = true to keep it, flagged")
        if not allow_harm:
            raise ShuntHarmError(text)
        return replace(rob, harm={**rec, **first, "note": text})
    if zw <= 0.0 and not allow_fragile:
        raise DesignError(f"shunt: fragile design: the harmless tuning's worst tolerance corner is unstable "
                          f"(smallest damping ratio {zw:.3g}); set [shunt] allow_fragile = true to accept it, "
                          "or narrow the tolerance")
    z = objective(model, R, L, band)
    return replace(rob, R=R, L=L, zeta_min=z, zeta_min_nominal=z, zeta_min_worst=zw,
                   worst_corner=(corner[0].tolist(), corner[1].tolist(), float(corner[2])),
                   harm={**rec, **harm.check(R, L, tol), "constrained": True})

