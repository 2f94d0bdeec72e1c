"""State observer: steady-state discrete Kalman filter in current-estimator form.

With ``x[k+1] = Ad x[k] + Bd u[k] + Gd w[k]`` and ``y[k] = C x[k] + D u[k-1] + v[k]``::

    correct:  xh[k]    = xp[k] + M (y[k] - C xp[k] - D u[k-1])
    command:  u[k]     = sat(-K xh[k])
    predict:  xp[k+1]  = Ad xh[k] + Bd u[k]

``M = P C^T (C P C^T + Rn)^-1`` with ``P`` the a-priori covariance of the discrete Riccati
equation. python-control's ``dlqe`` returns the *predictor* gain ``L = Ad M`` (and P); the
filter gain is recovered from its P. Process noise ``w`` is a modal force (per unit mass)
held over the sample, with standard deviation ``sigma_w`` per mode.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .lqr import DesignError, modes_text, unreached_modes
from .statespace import LinearPlant, discretize


@dataclass
class KalmanDesign:
    """Current-estimator gain ``M`` (2n, p), predictor gain ``L`` = Ad M, covariance, poles."""

    M: np.ndarray
    L: np.ndarray
    P: np.ndarray
    poles: np.ndarray
    C: np.ndarray
    D: np.ndarray
    Qn: np.ndarray
    Rn: np.ndarray
    Gd: np.ndarray
    undetectable: list = field(default_factory=list)   # stable modes the sensors cannot see


def check_observable(plant: LinearPlant, rom, C: np.ndarray, sensors, tol: float = 1e-7) -> list[dict]:
    """Detectability (PBH): the modes the sensors cannot see are returned when they are stable
    at the plant's lambda and temperature; an unstable one raises :class:`DesignError` naming it
    and the sensors."""
    rows = unreached_modes(plant.A, C, rom, "output", tol)
    bad = [r for r in rows if not r["stable"]]
    if bad:
        where = ", ".join(f"{s.kind} {s.name}" + (f" at ({s.x:g}, {s.y:g}) m" if s.x is not None else "")
                          for s in sensors)
        raise DesignError("not detectable: the sensors (" + where + ") do not see the unstable mode(s) "
                          + modes_text(bad) + f" at lambda = {plant.lam:g}, dT = {plant.dT:g} K (a sensor on "
                          "the mode's nodal lines x = k a/m, y = k b/n); move a sensor off them or add one")
    return rows


def design(plant: LinearPlant, rom, Ts: float, C: np.ndarray, D: np.ndarray, sensors,
           sigma_w: float) -> KalmanDesign:
    """Steady-state Kalman current estimator for sensor noise ``sensors[i].sigma``."""
    unseen = check_observable(plant, rom, C, sensors)
    n = plant.n
    Ad, Gd = discretize(plant.A, np.vstack([np.zeros((n, n)), np.eye(n)]), Ts)
    return solve(Ad, Gd, C, D, sensors, sigma_w, unseen)


def solve(Ad: np.ndarray, Gd: np.ndarray, C: np.ndarray, D: np.ndarray, sensors, sigma_w: float,
          unseen=()) -> KalmanDesign:
    """The filter of :func:`design` on the ZOH model ``Ad`` and noise input ``Gd`` (the
    detectability check already done: the gain schedule solves one plant at several process
    noises ``sigma_w``, per unit mass, and checks it once)."""
    n = Ad.shape[0] // 2
    Qn = sigma_w**2 * np.eye(n)
    sig = np.array([s.sigma for s in sensors], float)
    if np.any(sig <= 0):
        raise DesignError("observer: every sensor needs a noise level > 0 (sensor.noise)")
    Rn = np.diag(sig**2)
    # solve with each sensor scaled by its noise (unit noise): sensors in C, m and m/s^2 differ
    # by many decades, which would make the Riccati solve ill-conditioned; M = M' diag(1/sigma)
    Cs = C / sig[:, None]
    import control          # here, not at import: python-control loads matplotlib and scipy.signal
    L, P, E = control.dlqe(Ad, Gd, Cs, Qn, np.eye(len(sig)))
    P = np.asarray(P)
    M = (P @ Cs.T @ np.linalg.inv(Cs @ P @ Cs.T + np.eye(len(sig)))) / sig[None, :]
    L = Ad @ M
    # estimator error dynamics of the current form: e[k+1] = (I - M C) Ad e[k]
    poles = np.linalg.eigvals((np.eye(2 * n) - M @ C) @ Ad)
    if np.max(np.abs(poles)) >= 1.0:
        raise DesignError("observer error dynamics are unstable")
    return KalmanDesign(M, L, P, poles, C, D, Qn, Rn, Gd, list(unseen))
