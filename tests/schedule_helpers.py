"""A small hand-made gain-scheduled design (no FE model: seconds, not minutes) for the firmware tests.

The hand-made design of tests/test_codegen.py (3 modes, two displacement sensors and an
accelerometer that sees D u_prev, a non-zero y_offset, 3 patches, 3 shunts) on a 3 x 3 grid
over lambda 100..400 and T 0..30 K: at each grid point the modal frequencies are scaled by
``1 - 0.15 (lambda - 250) / 150 - 0.1 T / 30`` (the flow and the heat soften the panel, as the
piston-theory and thermal stiffness do) and the point's own LQR gain and Kalman gain are
designed (DARE), the y_offset grows with T (the thermal deflection). The robust set is the
centre point.
"""
from __future__ import annotations

import copy

import numpy as np
import scipy.linalg as sla

LAMBDAS = (100.0, 250.0, 400.0)
TEMPS = (0.0, 15.0, 30.0)
ROBUST = 4


def point_law(om_scale: float, T: float, Ts: float = 1e-4) -> dict:
    """The tables of one grid point (the hand-made design's construction at scaled frequencies)."""
    om = np.array([420.0, 980.0, 1650.0]) * om_scale
    zeta = np.array([0.01, 0.015, 0.02])
    n, m = 3, 3
    bq = np.array([[1.0, 0.4, -0.2], [-0.6, 0.9, 0.5], [0.3, -0.5, 0.8]]) * 30.0
    Ac = np.block([[np.zeros((n, n)), np.eye(n)], [-np.diag(om ** 2), -np.diag(2 * zeta * om)]])
    Bc = np.vstack([np.zeros((n, m)), bq])
    E = sla.expm(np.block([[Ac, Bc], [np.zeros((m, 2 * n + m))]]) * Ts)
    A, B = E[:2 * n, :2 * n], E[:2 * n, 2 * n:]
    phi = np.array([[0.9, 0.5, -0.3], [0.4, -0.8, 0.6]]) * 1e-3
    C = np.vstack([np.hstack([phi, np.zeros((2, n))]), phi[0] @ Ac[n:, :]])
    D = np.vstack([np.zeros((2, m)), phi[0] @ bq])
    X = sla.solve_discrete_are(A, B, np.eye(2 * n), np.eye(m))
    K = np.linalg.solve(np.eye(m) + B.T @ X @ B, B.T @ X @ A)
    sig = np.array([1e-6, 1e-6, 1e-3])
    P = sla.solve_discrete_are(A.T, C.T, np.eye(2 * n) * 1e-8, np.diag(sig ** 2))
    M = P @ C.T @ np.linalg.inv(C @ P @ C.T + np.diag(sig ** 2))
    y_off = [2.0e-5 * (1.0 + T / 30.0), -1.5e-5 * (1.0 + T / 30.0), 0.0]
    return {"A": A.tolist(), "B": B.tolist(), "C": C.tolist(), "D": D.tolist(), "K": K.tolist(), "M": M.tolist(),
            "y_offset": y_off}


def scheduled_design(base: dict) -> dict:
    """``base`` (the hand-made design dict) with a 3 x 3 ``schedule`` block."""
    d = copy.deepcopy(base)
    pts = []
    for lam in LAMBDAS:
        for T in TEMPS:
            t = point_law(1.0 - 0.15 * (lam - 250.0) / 150.0 - 0.1 * T / 30.0, T)
            pts.append({"lambda": lam, "temperature": T, **t, "q_s": [0.0] * 6, "within_authority": True,
                        "r_weight": 1.0})
    centre = pts[ROBUST]
    act = d["active"]
    act["discrete_model"].update({k: centre[k] for k in ("A", "B", "C", "D")})
    act["lqr"]["K"], act["observer"]["M"], act["observer"]["y_offset"] = centre["K"], centre["M"], centre["y_offset"]

    def axis(v):
        return {"lo": v[0], "hi": v[-1], "n": len(v), "breakpoints": list(v)}
    d["schedule"] = {"kind": "scheduled", "lambda": axis(LAMBDAS), "temperature": axis(TEMPS), "distribution": "sine",
                     "robust_index": ROBUST, "points": pts}
    return d


def check_reference_follows_moving_point(design: dict, fw, ntype: str, point_at) -> None:
    """codegen.scheduled.ScheduledReference against the built firmware ``fw`` over 300 samples of
    the design's controller inputs, a new operating point ``point_at(k) -> (lam, T)`` every 7
    samples (the robust set before the first), with invalid flags (k % 63 == 21, k % 91 == 49)
    and a NaN lambda (k % 77 == 35): the same status bits at every sample, every status seen, and
    the command within the generator's back-to-back bound (fixed: the quantisation bound;
    double, float: the test-vector bound)."""
    import math

    from flutterquell.codegen import reference as ref
    from flutterquell.codegen import scheduled as sch
    from flutterquell.design import scheduled_law as sl
    ctl = fw.controller()
    law = sch.ScheduledReference(design, ntype)
    assert law.schedule_status == ctl.schedule_status == sl.STATUS_INPUT_INVALID   # the robust set first
    if ntype == "fixed":
        bound = np.asarray(fw.manifest["fixed_point"]["back_to_back"]["u_bound"], float)
    else:
        tv = fw.manifest["test_vectors"]
        bound = np.maximum(np.asarray(tv["bound_u"], float), np.asarray(tv["tolerance_u"], float))
    y = ref.controller_inputs(design, ref.ControllerCoefficients.from_design(design, "double"))[:300]
    seen = set()
    for k, row in enumerate(y):
        if k % 7 == 0:
            lam, T = point_at(k)
            lam_ok, T_ok = k % 63 != 21, k % 91 != 49
            lam = math.nan if k % 77 == 35 else lam
            ctl.set_operating_point(lam, T, lam_ok, T_ok)
            law.set_operating_point(lam, T, lam_ok, T_ok)
        du = np.abs(np.asarray(ctl.step(row), float) - law.step(row))
        assert np.all(du <= bound), (k, du, bound)
        assert ctl.schedule_status == law.schedule_status, k
        seen.add(law.schedule_status)
    assert seen >= {0, sl.STATUS_INPUT_INVALID, sl.STATUS_LAMBDA_CLIPPED, sl.STATUS_T_CLIPPED}
