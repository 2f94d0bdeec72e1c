"""The envelope basis of a reduced scheduled law (``[control] reduction_basis = "envelope"``).

One state basis for every grid point (the tables interpolate only in one basis), balanced for
the whole envelope rather than for the design point: the mean of the grid points' discrete
Gramians, each point's sampled plant (:func:`design.schedule.nominal_point`, ZOH at the
controller period, outputs in each sensor's noise sigmas, ``u = V/V_max``) in the shared modal
coordinates ``[q, q']``, is balanced by the square-root method and truncated to ``N``:

* each point's Gramians are the frequency-domain (L2) Gramians of Zhou, Salomon & Wu (1999),
  ``P = 1/2pi int (e^jw I - A)^-1 B B^T (.)^* dw``, which exist for an unstable plant without
  poles on the unit circle: the plant split into its stable and anti-stable parts (ordered real
  Schur form, Sylvester decoupling: :func:`design.balanced.split_unstable`), the stable part's
  Gramian from ``P_s = A_s P_s A_s^T + B_s B_s^T`` and the anti-stable part's, with
  ``F = A_u^-1``, from ``P_u = F P_u F^T + F B_u B_u^T F^T`` (the anti-causal impulse response);
  the cross terms vanish (causal against anti-causal). A fluttering mode near the unit circle has
  a large Gramian and is kept first;
* ``P = mean_i P_i``, ``Q = mean_i Q_i``; ``P = Lc Lc^T``, ``Q = Lo Lo^T``, ``Lo^T Lc = U S V^T``,
  ``V_N = Lc V_r S_r^-1/2``, ``W_N = S_r^-1/2 U_r^T Lo^T`` (``W_N V_N = I``); the sign of each
  state is fixed (the largest entry of each column of ``V`` positive) so the basis is the same
  whatever signs LAPACK returns.

Error bound: none a priori for any one point. For a single plant the discarded singular values
bound the L-inf error of the truncation (2 x their sum; Zhou et al. 1999 for the L2 Gramians),
because the Gramians solve that plant's Lyapunov equations; the mean of several plants' Gramians
solves none of them (it is not a common generalised Gramian), so ``2 sum S_discarded`` is a
figure of what the mean keeps, not a bound. Every law is judged with the full-order plants.
"""
from __future__ import annotations

import numpy as np
import scipy.linalg as la

from .balanced import ReductionError, _sqrt_factor, split_unstable
from .errors import DesignImpossibleError

BASIS_GRID = (9, 5)
"""(lambda, T) breakpoints of the box whose plants the basis is balanced for: the largest grid
of ``grid = "auto"`` (:data:`design.schedule.AUTO_MAX`), so every grid the schedule can have."""
WEIGHTING = "mean"
"""How the points' Gramians are summed: "mean" (equal weights), or "normalised" (each point's
``P_i`` and ``Q_i`` divided by its largest Hankel-like value, so every point's largest is 1)."""
MARGINAL = 1e-9
"""A plant with a mode within this of the unit circle has no L2 Gramian: left out of the mean."""


def frequency_gramians(A, B, C) -> tuple[np.ndarray, np.ndarray]:
    """The L2 (frequency-domain) controllability and observability Gramians ``(P, Q)`` of the
    discrete plant ``(A, B, C)``, stable or not (no mode on the unit circle)."""
    A, B, C = (np.asarray(x, float) for x in (A, B, C))
    rho = np.abs(np.linalg.eigvals(A))
    if np.any(np.abs(rho - 1.0) < MARGINAL):
        raise ReductionError("a mode on the unit circle: the plant has no L2 Gramian")
    S, S_inv, n_u = split_unstable(A, 1.0)
    At, Bt, Ct = S_inv @ A @ S, S_inv @ B, C @ S
    n = A.shape[0]
    Pt, Qt = np.zeros((n, n)), np.zeros((n, n))
    u, s = slice(0, n_u), slice(n_u, n)
    if n_u < n:
        As, Bs, Cs = At[s, s], Bt[s], Ct[:, s]
        Pt[s, s] = la.solve_discrete_lyapunov(As, Bs @ Bs.T)
        Qt[s, s] = la.solve_discrete_lyapunov(As.T, Cs.T @ Cs)
    if n_u:
        F = np.linalg.inv(At[u, u])
        FB, CF = F @ Bt[u], Ct[:, u] @ F
        Pt[u, u] = la.solve_discrete_lyapunov(F, FB @ FB.T)
        Qt[u, u] = la.solve_discrete_lyapunov(F.T, CF.T @ CF)
    P, Q = S @ Pt @ S.T, S_inv.T @ Qt @ S_inv
    return 0.5 * (P + P.T), 0.5 * (Q + Q.T)


def balance_gramians(P, Q, order: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(V, W, S)``: the square-root balanced truncation of the Gramian pair ``(P, Q)`` to
    ``order`` states (``x ~= V z``, ``z = W x``, ``W V = I``) and every singular value ``S``
    (descending), each state's sign fixed (largest entry of each column of ``V`` positive)."""
    Lc, Lo = _sqrt_factor(P), _sqrt_factor(Q)
    U, S, Vt = la.svd(Lo.T @ Lc)
    k = int(np.count_nonzero(S > S[0] * 1e-14)) if S[0] > 0 else 0
    if not 1 <= order <= k:
        raise ReductionError(f"order {order}: the envelope's Gramians have {k} states with a nonzero singular value")
    si = 1.0 / np.sqrt(S[:order])
    V = Lc @ Vt[:order].T * si[None, :]
    W = (si[:, None] * U[:, :order].T) @ Lo.T
    big = np.argmax(np.abs(V), axis=0)
    sign = np.where(V[big, np.arange(order)] < 0, -1.0, 1.0)
    return V * sign[None, :], W * sign[:, None], S


def envelope_gramians(setup, act, grid: tuple = BASIS_GRID) -> dict:
    """The mean L2 Gramians of the sampled plants at the ``grid`` breakpoints of the schedule's
    box (:func:`design.schedule.box`) about their static equilibria, outputs in noise sigmas:
    ``{P, Q, points, left_out}`` (``left_out``: (lambda, T) with no equilibrium or a marginal mode).
    ``act``: the design (full order or reduced: its period, sensors and noise are used)."""
    from . import schedule
    from .reduced_order import noise_scale
    ts = schedule.thermal_setup(setup)
    bx = schedule.box(ts)
    sig = noise_scale(act)
    P, Q, used, left = 0.0, 0.0, 0, []
    for lam in np.linspace(bx.lam[0], bx.lam[1], grid[0]):
        for T in np.linspace(bx.temperature[0], bx.temperature[1], grid[1]):
            try:
                (Ad, Bd, C, _), _ = schedule.nominal_point(ts, act.Ts, act.sensors, float(lam), float(T))
                Pi, Qi = frequency_gramians(Ad, Bd, C / sig[:, None])
            except DesignImpossibleError:
                left.append([float(lam), float(T)])
                continue
            if WEIGHTING == "normalised":
                s1 = float(np.sqrt(np.max(np.abs(np.linalg.eigvals(Pi @ Qi)))))
                Pi, Qi = Pi / s1, Qi / s1
            P = P + Pi
            Q = Q + Qi
            used += 1
    if not used:
        raise ReductionError("control.reduction_basis = \"envelope\": no grid point of the box has a plant "
                             "with L2 Gramians")
    return {"P": P / used, "Q": Q / used, "points": used, "left_out": left, "grid": list(grid),
            "lambda": [float(bx.lam[0]), float(bx.lam[1])],
            "temperature": [float(bx.temperature[0]), float(bx.temperature[1])]}


def envelope_basis(setup, act, order: int, grid: tuple = BASIS_GRID):
    """``(V, W, record)``: the envelope basis of ``order`` states for the full-order design
    ``act`` (or its reduced law: the same period and sensors) and the record of ``design.json``
    ``schedule.reduction`` (:func:`to_json`)."""
    g = envelope_gramians(setup, act, grid)
    V, W, S = balance_gramians(g["P"], g["Q"], int(order))
    return V, W, {**{k: g[k] for k in ("points", "left_out", "grid", "lambda", "temperature")},
                  "singular_values": S, "order": int(order), "full_order": int(V.shape[0])}


def to_json(rec: dict) -> dict:
    """design.json ``schedule.reduction`` of an envelope basis."""
    S, r = rec["singular_values"], rec["order"]
    return {"basis_kind": "envelope", "order": r, "full_order": rec["full_order"],
            "basis": "square-root balanced truncation of the mean of the L2 (frequency-domain) Gramians of the "
                     "sampled plants at the basis grid's points (outputs in noise sigmas, u = V/V_max; x ~= V z, "
                     "z = W x); every grid point's plant is projected on it (A_r = W A V, B_r = W B, C_r = C V) and "
                     "its LQR (Q_r = V^T Q V) and Kalman filter (G_r = W G) designed there",
            "basis_grid": rec["grid"], "basis_lambda": rec["lambda"], "basis_temperature": rec["temperature"],
            "basis_points": rec["points"], "basis_points_left_out": rec["left_out"],
            "singular_values_kept": [float(x) for x in S[:r]],
            "singular_values_discarded": [float(x) for x in S[r:]],
            "discarded_sum_x2": float(2.0 * np.sum(S[r:])),
            "error_bound": None,
            "error_bound_meaning": "none: the mean Gramians solve no single point's Lyapunov equations, so "
                                   "2 x the sum of the discarded singular values (discarded_sum_x2) bounds no "
                                   "point's plant error; every law is judged with the full-order plants"}
