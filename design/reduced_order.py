"""Reduced-order active laws (``[control] order``): the plant is reduced before the design.

The sampled plant (``Ad``, ``Bd``, sensor matrix ``C``, ``D``; the sensors scaled by their noise
so every output is in units of its own noise sigma, the input ``u = V/V_max`` already
normalised) is balanced and truncated in discrete time (:mod:`design.balanced`), its unstable
(fluttering) modes kept whole. The LQR and the Kalman current estimator are then designed on the
reduced model, with the weights and the process noise projected onto it (``Q_r = V^T Q V``,
``G_r = W G``), so the firmware keeps the structure of the full-order law (current estimator,
saturated command fed back into the prediction) with ``nx = order`` states that are no longer
``[q, q']``. Why the plant and not the controller: docs/explanation/reduced-order-laws.md.

``order = "auto"`` takes the smallest order meeting every criterion of :func:`criteria` (the
cheap ones for each order in turn, the SIL scenarios on the candidate only: :func:`auto_order`).
"""
from __future__ import annotations

import dataclasses
import math

import control
import numpy as np
import scipy.linalg as la

from . import balanced, statespace
from .cycle_bound import cycles_per_mac
from .lqr import DesignError

LAMBDA_TOLERANCE = 0.05
"""lambda_cr,active of a reduced law within this fraction of the full-order law's."""
MARGIN_KEEP = 0.95
"""A reduced law keeps at least this fraction of each full-order margin: gain up and down (dB),
phase (deg) and delay (whole samples, rounded down)."""


def noise_scale(active) -> np.ndarray:
    """Each sensor's noise sigma (its unit in the balanced outputs)."""
    return np.array([s.sigma for s in active.sensors], float)


def balance_plant(active) -> balanced.Balanced:
    """The sampled plant of a full-order design, balanced (outputs in noise sigmas)."""
    sig = noise_scale(active)
    return balanced.balance(active.lqr.Ad, active.lqr.Bd, active.kalman.C / sig[:, None],
                            active.kalman.D / sig[:, None])


def reduce_active(active, order: int, bal: balanced.Balanced | None = None):
    """The active design redesigned on the plant truncated to ``order`` states.

    ``active`` is the full-order design (its plant, weights, sensors and noise); returns a copy
    whose ``lqr`` and ``kalman`` are the reduced ones, with ``reduction`` (the record of
    :func:`record`) and ``C_plant`` (the full sensor matrix, for the closed loop with the plant).
    """
    bal = bal or balance_plant(active)
    try:
        red = bal.truncate(int(order))
    except balanced.ReductionError as e:
        raise DesignError(f"control.order: {e}") from None
    sig = noise_scale(active)
    out = _redesign(active, red.A, red.B, red.C * sig[:, None], red.D * sig[:, None], red.V, red.W)
    rec = {"order": int(order), "full_order": int(active.lqr.Ad.shape[0]),
           "n_unstable_kept": red.n_unstable, "hsv_kept": red.hsv_kept, "hsv_discarded": red.hsv_discarded,
           "error_bound": red.error_bound, "V": red.V, "W": red.W, "C_modal": active.kalman.C}
    return dataclasses.replace(out, reduction_json=None, reduction=rec)


def project_active(active, V: np.ndarray, W: np.ndarray):
    """The full-order design ``active`` redesigned on its plant projected on a GIVEN basis
    (``x ~= V z``, ``z = W x``, ``W V = I``): ``A_r = W Ad V``, ``B_r = W Bd``, ``C_r = C V``,
    the LQR weight ``V^T Q V`` and the process noise ``W G``, as :func:`reduce_active` does with
    the plant's own balanced basis. The scheduled reduced law projects every grid point's plant
    on the design point's basis (one basis, one state: docs/explanation/reduced-order-laws.md)."""
    lq, kf = active.lqr, active.kalman
    return _redesign(active, W @ lq.Ad @ V, W @ lq.Bd, kf.C @ V, kf.D, V, W)


def _redesign(active, Ad, Bd, C, D, V, W):
    """LQR and Kalman current estimator of ``active`` redesigned on the reduced plant
    ``(Ad, Bd, C, D)`` (sensor units) with ``x ~= V z``, ``z = W x``."""
    order = Ad.shape[0]
    sig = noise_scale(active)
    w8 = active.lqr.weights
    Qr = V.T @ w8.Q @ V
    Qr = 0.5 * (Qr + Qr.T)
    try:
        Kd, _, pd = control.dlqr(Ad, Bd, Qr, w8.R)
    except Exception as e:              # python-control / slycot: no stabilising solution
        raise DesignError(f"control.order = {order}: no LQR gain for the reduced plant ({e})") from None
    if np.max(np.abs(pd)) >= 1.0:
        raise DesignError(f"control.order = {order}: the reduced LQR closed loop is unstable")
    gains = dataclasses.replace(active.lqr, K=np.asarray(Kd), Ad=Ad, Bd=Bd, poles=np.asarray(pd),
                                weights=dataclasses.replace(w8, Q=Qr))
    kf0 = active.kalman
    Gd = W @ kf0.Gd
    Cs = C / sig[:, None]
    Wn = Gd @ kf0.Qn @ Gd.T
    try:
        P = la.solve_discrete_are(Ad.T, Cs.T, 0.5 * (Wn + Wn.T), np.eye(len(sig)))   # a-priori covariance
    except (np.linalg.LinAlgError, ValueError) as e:
        raise DesignError(f"control.order = {order}: no Kalman filter for the reduced plant ({e})") from None
    M = (P @ Cs.T @ np.linalg.inv(Cs @ P @ Cs.T + np.eye(len(sig)))) / sig[None, :]
    poles = np.linalg.eigvals((np.eye(order) - M @ C) @ Ad)
    if np.max(np.abs(poles)) >= 1.0:
        raise DesignError(f"control.order = {order}: the reduced observer error dynamics are unstable")
    kf = dataclasses.replace(kf0, M=M, L=Ad @ M, P=P, poles=poles, C=C, D=D, Gd=Gd)
    return dataclasses.replace(active, lqr=gains, kalman=kf, C_plant=kf0.C)


def full_record(active, bal: balanced.Balanced) -> dict:
    """The reduction record of a full-order law (every Hankel singular value, nothing discarded)."""
    n = int(active.lqr.Ad.shape[0])
    return {"order": n, "full_order": n, "n_unstable_kept": bal.n_unstable, "hsv_kept": bal.hsv,
            "hsv_discarded": np.zeros(0), "error_bound": 0.0}


def to_json(rec: dict, chosen: str, checks: list | None = None) -> dict:
    """design.json ``active.reduction``."""
    return {"method": "discrete-time square-root balanced truncation of the sampled plant (outputs in sensor "
                      "noise sigmas, u = V/V_max), the unstable and marginal modes (|z| >= 1 - 1e-9) kept whole; "
                      "LQR and Kalman filter designed on the reduced plant",
            "order_setting": chosen, "order": rec["order"], "full_order": rec["full_order"],
            "n_unstable_kept": rec["n_unstable_kept"],
            "hankel_singular_values_kept": [float(x) for x in rec["hsv_kept"]],
            "hankel_singular_values_discarded": [float(x) for x in rec["hsv_discarded"]],
            "error_bound": rec["error_bound"],
            "error_bound_meaning": "2 x sum of the discarded Hankel singular values: bound on the H-inf norm of the "
                                   "plant error from u (V/V_max) to y (in noise sigmas) over the unit circle",
            "C_modal_meaning": "a reduced law's sensor matrix of the full modal state [q, dq/dt] (the test "
                               "vectors' sensor signal: codegen.reference.controller_inputs)",
            "state": ("[q, dq/dt]: mass-normalised modal coordinates" if rec["order"] == rec["full_order"] else
                      "balanced coordinates of the reduced plant (unstable modes first); x ~= V z"),
            "auto_checks": checks or [],
            **({"C_modal": rec["C_modal"]} if "C_modal" in rec else {})}


# --------------------------------------------------------------------------- criteria


def _controller(active):
    """(Ac, Bc, Cc, Dc) of the law from readings y to command u; state [x_pred, u_prev]
    (the firmware's current estimator, unsaturated)."""
    K, M, A, B = active.lqr.K, active.kalman.M, active.lqr.Ad, active.lqr.Bd
    C, D = active.kalman.C, active.kalman.D
    H = np.hstack([np.eye(A.shape[0]) - M @ C, -M @ D])      # xh = H [xp; u_prev] + M y
    Cc, Dc = -K @ H, -K @ M
    G = A - B @ K
    return np.vstack([G @ H, Cc]), np.vstack([G @ M, Dc]), Cc, Dc


def _plant(active):
    """(Ap, Bp, Cp) of the full-order sampled plant at the design point, from the applied command
    to the readings; state [x, u_applied_prev] (the feedthrough D acts on the previous command)."""
    Ad, Bd = statespace.discretize(active.plant.A, active.plant.B, active.Ts)
    C = active.kalman.C if active.C_plant is None else active.C_plant
    nx, m = Bd.shape
    Ap = np.block([[Ad, np.zeros((nx, m))], [np.zeros((m, nx + m))]])
    return Ap, np.vstack([Bd, np.eye(m)]), np.hstack([C, active.kalman.D])


def loop_matrix(plant, ctrl, gain: complex = 1.0, delay: int = 0) -> np.ndarray:
    """The closed-loop matrix of ``plant`` (Ap, Bp, Cp) and controller (Ac, Bc, Cc, Dc) with the
    command scaled by ``gain`` and delayed ``delay`` extra samples at the actuator (every patch
    at once; :func:`harness.stability.closed_loop` is this matrix)."""
    Ap, Bp, Cp = plant
    Ac, Bc, Cc, Dc = ctrl
    npl, nc, m = Ap.shape[0], Ac.shape[0], Bp.shape[1]
    N = npl + nc + delay * m
    A = np.zeros((N, N), dtype=complex if np.iscomplexobj(gain) else float)
    A[:npl, :npl] = Ap
    A[npl:npl + nc, :npl] = Bc @ Cp
    A[npl:npl + nc, npl:npl + nc] = Ac
    # u = Cc c + Dc Cp x ; the plant receives gain * u (delay 0) or the oldest delay state
    U = np.hstack([Dc @ Cp, Cc])
    if delay == 0:
        A[:npl, :npl + nc] += gain * Bp @ U
        return A
    o = npl + nc
    A[o:o + m, :npl + nc] = gain * U                 # newest delayed command
    for k in range(1, delay):
        A[o + k * m:o + (k + 1) * m, o + (k - 1) * m:o + k * m] = np.eye(m)
    A[:npl, o + (delay - 1) * m:o + delay * m] = Bp
    return A


def _loop_radius(plant, ctrl, gain: complex = 1.0, delay: int = 0) -> float:
    """Spectral radius of :func:`loop_matrix`."""
    return float(np.max(np.abs(np.linalg.eigvals(loop_matrix(plant, ctrl, gain, delay)))))


def first_crossing(unstable, lo: float, hi: float, n: int, tol: float = 1e-3):
    """Smallest x in [lo, hi] where ``unstable(x)`` turns true (scan, then bisect); None if never."""
    xs = np.linspace(lo, hi, n)
    if unstable(xs[0]):
        return float(xs[0])
    for a, b in zip(xs[:-1], xs[1:]):
        if unstable(b):
            while b - a > tol * max(abs(b), 1.0):
                c = 0.5 * (a + b)
                a, b = (a, c) if unstable(c) else (c, b)
            return float(0.5 * (a + b))
    return None


def margins(setup, active) -> dict:
    """Gain (dB, up and down), phase (deg) and delay (whole extra samples) margins at the
    actuator of the law of ``active`` with the full-order sampled plant at the design point
    (the convention of ``harness.stability.margins``: every patch at once; None beyond the
    search: 40 dB up, zero gain down, 19 samples)."""
    plant, ctrl = _plant(active), _controller(active)

    def unstable(g=1.0, d=0):
        return _loop_radius(plant, ctrl, g, d) > 1.0 + 1e-9
    if unstable():
        return {"stable": False, "gain_up_db": None, "gain_down_db": None, "phase_deg": None, "delay_samples": 0}
    g_hi = first_crossing(lambda g: unstable(g), 1.0, 100.0, n=200)
    g_lo = first_crossing(lambda x: unstable(1.0 - x), 0.0, 1.0, n=100)
    ph = first_crossing(lambda p: unstable(np.exp(1j * np.radians(p))), 0.0, 180.0, n=181)
    d = next((k for k in range(1, 21) if unstable(1.0, k)), None)
    return {"stable": True, "gain_up_db": None if g_hi is None else float(20 * np.log10(g_hi)),
            "gain_down_db": None if g_lo is None else float(-20 * np.log10(1.0 - g_lo)),
            "phase_deg": ph, "delay_samples": None if d is None else d - 1}


def margins_kept(full: dict, red: dict) -> tuple[bool, str]:
    """Whether ``red`` keeps the margins of ``full`` (:data:`MARGIN_KEEP`; None = beyond the search)."""
    if not red["stable"]:
        return False, "the closed loop with the full plant is unstable"
    bad = []
    for k in ("gain_up_db", "gain_down_db", "phase_deg"):
        f, r = full[k], red[k]
        if f is None:
            ok = r is None
        else:
            ok = r is None or r >= MARGIN_KEEP * f
        if not ok:
            bad.append(f"{k} {r} < {MARGIN_KEEP:g} x {f}")
    f, r = full["delay_samples"], red["delay_samples"]
    if not (r is None or (f is not None and r >= math.floor(MARGIN_KEEP * f))):
        bad.append(f"delay_samples {r} < floor({MARGIN_KEEP:g} x {f})")
    return (not bad), "; ".join(bad) or "kept"


def controller_multiply_adds(nx: int, p: int, m: int) -> int:
    """Multiply-adds of one controller step (as :meth:`codegen.reference.ControllerCoefficients.multiply_adds`)."""
    return m * p + nx * p + nx * (nx + m) + p * (nx + m) + m * nx


def budget_check(case, active, numeric_type: str = "fixed") -> dict:
    """The cycle lower bound of the law on the case's ``[target]`` (multiply-adds x
    :func:`design.cycle_bound.cycles_per_mac`) against its budget; ``met`` None on the host."""
    from .case_sections import section
    t = section(case, "target")
    nx, m = active.lqr.Bd.shape
    p = active.kalman.C.shape[0]
    macs = controller_multiply_adds(nx, p, m)
    per, clock = cycles_per_mac(t.core, numeric_type), t.clock()
    if per is None or not clock:
        return {"multiply_adds": macs, "cycles_lower_bound": None, "utilisation_lower_bound": None,
                "budget": t.budget, "met": None}
    u = macs * per / (clock * active.Ts)
    return {"multiply_adds": macs, "cycles_lower_bound": macs * per, "utilisation_lower_bound": u,
            "budget": t.budget, "met": bool(u <= t.budget), "numeric_type": numeric_type, "core": t.core}


def _check(setup, active, lam_full, m_full, case) -> dict:
    """The cheap criteria of one order, cheapest first: the budget, lambda_cr,active, the margins."""
    from .effort import lambda_cr_active
    row = {"order": int(active.lqr.Ad.shape[0]), "budget": budget_check(case, active)}
    if row["budget"]["met"] is False:
        return {**row, "passed": False, "stop": True, "why": "over the [target] budget (cycle lower bound)"}
    lam = lambda_cr_active(setup, active, active.lqr.K)
    row.update({"lambda_cr_active": lam,
                "lambda_ratio": None if (lam is None or lam_full is None) else lam / lam_full})
    row["lambda_ok"] = bool(lam is None) if lam_full is None else bool(
        lam is None or abs(lam / lam_full - 1.0) <= LAMBDA_TOLERANCE)
    if not row["lambda_ok"]:
        return {**row, "passed": False, "why": f"lambda_cr,active not within {100 * LAMBDA_TOLERANCE:g} %"}
    m = margins(setup, active)
    ok, why = margins_kept(m_full, m)
    row.update({"margins": m, "margins_ok": ok})
    if not ok:
        return {**row, "passed": False, "why": f"margins: {why}"}
    return {**row, "passed": True, "why": "budget, lambda_cr,active and margins met (SIL next)"}


def auto_candidates(setup, active, checks: list, say=lambda m: None, start: int | None = None):
    """Yield the reduced active design of each order, smallest first, that meets
    the cheap criteria (lambda_cr,active within 5 %, margins kept, budget); the caller runs the
    SIL scenarios on each candidate and stops at the first that passes. Orders step by 2 (the
    modes come in complex pairs) from the unstable states kept whole (at least 2) to full - 1.
    ``checks`` receives one row per order tried (the full-order law's first)."""
    from .effort import lambda_cr_active
    bal = balance_plant(active)
    n = int(active.lqr.Ad.shape[0])
    lam_full = lambda_cr_active(setup, active, active.lqr.K)
    say("order auto: margins of the full-order law")
    m_full = margins(setup, active)
    checks.append({"order": n, "lambda_cr_active": lam_full, "margins": m_full, "full_order": True})
    lo = max(bal.n_unstable, 2) if start is None else start
    for r in range(lo, min(bal.n, n - 1) + 1, 2):
        try:
            red = reduce_active(active, r, bal)
        except DesignError as e:
            checks.append({"order": r, "passed": False, "why": str(e)})
            continue
        row = _check(setup, red, lam_full, m_full, setup.case)
        say(f"order auto: {r} states: {row['why']}")
        checks.append(row)
        if row.get("stop"):              # the budget only grows with the order
            return
        if row["passed"]:
            yield red
    return
