"""Python reference of the discrete active law the firmware implements, step for step.

One call per sample: read sensors (minus their value at the linearisation point), correct,
compute the command, saturate, predict (see :mod:`design.observer`). A non-finite reading gives a zero command and
raises the fault
flag, the estimate is then restarted from zero — the behaviour the C code must match.
"""
from __future__ import annotations

import numpy as np


class ActiveLaw:
    """Discrete LQR on the Kalman current estimate; commands ``u = V/V_max`` in [-1, 1]."""

    def __init__(self, K, M, Ad, Bd, C, D, u_max: float = 1.0, y_offset=None):
        self.K, self.M, self.Ad, self.Bd = (np.asarray(a, float) for a in (K, M, Ad, Bd))
        self.C, self.D = np.asarray(C, float), np.asarray(D, float)
        self.u_max = float(u_max)
        # sensor readings at the linearisation point (the static deflection of a heated panel)
        self.y_offset = np.zeros(self.C.shape[0]) if y_offset is None else np.asarray(y_offset, float)
        self.reset()

    def reset(self) -> None:
        self.xp = np.zeros(self.Ad.shape[0])
        self.u = np.zeros(self.Bd.shape[1])
        self.fault = False

    def step(self, y: np.ndarray) -> np.ndarray:
        """One sample: sensor readings ``y`` -> saturated command ``u`` (held until the next)."""
        y = np.asarray(y, float)
        if not np.all(np.isfinite(y)):
            self.fault = True
            self.xp[:] = 0.0
            self.u = np.zeros_like(self.u)
            return self.u.copy()
        xh = self.xp + self.M @ (y - self.y_offset - self.C @ self.xp - self.D @ self.u)
        u = np.clip(-self.K @ xh, -self.u_max, self.u_max)
        self.xh = xh                                   # the current estimate (for diagnostics)
        self.xp = self.Ad @ xh + self.Bd @ u
        self.u = u
        return u.copy()
