"""The steppable nonlinear plant the SIL harness drives: reduced modal model + Newmark-β.

Electrical modes (``electrical``):

* ``"short"`` — every patch short-circuited (V = 0); the uncontrolled panel.
* ``"voltage"`` — active control: the input is the patch voltages (V).
* ``"shunt"`` — passive: ideal series R–L circuits inside the plant,
  ``L Q'' + R Q' + V(q, Q) = 0`` per patch, integrated together with the structure.
* ``"current"`` — synthetic shunt: the input is the current (A) driven into each patch
  (zero-order hold over the step), the charge is its integral, the voltage the output.
* ``"open"`` — open circuit (Q = 0), the same as ``"current"`` with zero current.

Time is physical (s); ``tau = omega0 t`` is the paper's nondimensional time.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .modal import ReducedModel
from .newmark import Newmark, State

ELECTRICAL = ("short", "voltage", "shunt", "current", "open")


@dataclass
class Outputs:
    """Plant outputs after a step: at each sensor point w (m), w' (m/s), w'' (m/s^2);
    per patch voltage V (V), charge Q (C) and current I (A)."""

    t: float
    w: np.ndarray
    wd: np.ndarray
    wdd: np.ndarray
    V: np.ndarray
    Q: np.ndarray
    I: np.ndarray


class ReducedPlant:
    """Nonlinear reduced plant at flow ``lam``, ``mu_over_mach`` and temperature ``dT`` (K).

    Parameters
    ----------
    rom : ReducedModel
    lam, mu_over_mach : aerodynamic parameters (nondimensional)
    dT : amplitude of the case's temperature field (K)
    dt : integration step (s)
    electrical : one of :data:`ELECTRICAL`
    shunts : for ``"shunt"``, a list of ``(R_ohm, L_henry)`` per patch
    sensors : list of (x, y) points (m) registered in ``rom``; default the response point
    """

    def __init__(self, rom: ReducedModel, lam: float, mu_over_mach: float = 0.01, dT: float = 0.0,
                 dt: float = 1e-4, electrical: str = "short", shunts=None, sensors=None):
        if electrical not in ELECTRICAL:
            raise ValueError(f"electrical must be one of {ELECTRICAL}, got {electrical!r}")
        if electrical != "short" and rom.n_patches == 0:
            raise ValueError(f"electrical = {electrical!r} needs at least one patch")
        self.rom, self.lam, self.mu, self.dT, self.dt = rom, lam, mu_over_mach, dT, dt
        self.electrical = electrical
        self.ka, self.ca = rom.aero_coefficients(lam, mu_over_mach)
        self.sensors = list(sensors) if sensors else [(0.75 * rom.a, 0.5 * rom.b_width)]
        self.rows = np.array([rom.w_row(x, y) for x, y in self.sensors])
        n, npch = rom.n, rom.n_patches
        self.Kaero = self.ka * rom.A
        Cq = self.ca * rom.G
        qscale = rom.h / rom.w_peak
        Qscale = np.abs(np.diag(rom.Cs)) * rom.V_max if npch else np.zeros(0)
        if electrical == "shunt":
            if shunts is None or len(shunts) != npch:
                raise ValueError(f"electrical = 'shunt' needs one (R, L) per patch ({npch})")
            R = np.array([float(r) for r, _ in shunts]); L = np.array([float(l) for _, l in shunts])
            if np.any(R < 0) or np.any(L < 0) or np.any(R + L <= 0):
                raise ValueError("shunt R and L must be >= 0 and not both zero")
            self.R, self.L = R, L
            M = np.zeros((n + npch, n + npch)); M[:n, :n] = np.eye(n); M[n:, n:] = np.diag(L)
            C = np.zeros_like(M); C[:n, :n] = Cq; C[n:, n:] = np.diag(R)
            scale = np.concatenate([qscale, Qscale])
        else:
            M, C, scale = np.eye(n), Cq, qscale
        self.integrator = Newmark(M, C, dt, scale)
        self.Q = np.zeros(npch)          # patch charges for "current"/"open" (C)
        self.I = np.zeros(npch)
        self.t = 0.0
        self.iterations = 0
        self.reset()

    # --- state ------------------------------------------------------------------------
    def initial_condition(self, w_over_h: float = 0.01) -> np.ndarray:
        """Modal coordinates of a mode-1 disturbance with peak |w| = w_over_h * h (default start)."""
        x = np.zeros(self.rom.n)
        x[0] = w_over_h * self.rom.h / self.rom.w_peak[0]
        return x

    def reset(self, x0: np.ndarray | None = None, v0: np.ndarray | None = None) -> None:
        """Start again at t = 0 from x0 (default: the mode-1 disturbance), at rest."""
        x = self.initial_condition() if x0 is None else np.asarray(x0, float).copy()
        v = np.zeros_like(x) if v0 is None else np.asarray(v0, float).copy()
        n = self.rom.n
        # patches start discharged through their circuit: V = 0, Q = Q_mech(q0)
        Q0 = self.rom.mechanical_charge(x[:n], self.dT) if self.rom.n_patches else np.zeros(0)
        if self.electrical == "shunt" and (x0 is None or len(x0) == n):
            x = np.concatenate([x[:n], Q0])
            v = np.concatenate([v[:n], np.zeros(self.rom.n_patches)])
        self.Q = Q0.copy(); self.I[:] = 0.0
        self.t = 0.0
        self._k = 0
        self._u = np.zeros(self.rom.n_patches)
        a = self.integrator.initial_acceleration(x, v, self._force, np.zeros_like(x))
        self.state = State(x, v, a)

    def get_state(self) -> dict:
        return {"t": self.t, "x": self.state.x.copy(), "v": self.state.v.copy(), "a": self.state.a.copy(),
                "Q": self.Q.copy(), "I": self.I.copy()}

    def set_state(self, s: dict) -> None:
        self.t = float(s["t"])
        self._k = int(round(self.t / self.dt))
        self.state = State(np.array(s["x"], float), np.array(s["v"], float), np.array(s["a"], float))
        self.Q = np.array(s["Q"], float); self.I = np.array(s["I"], float)

    # --- equations ----------------------------------------------------------------------
    def _voltages(self, q, Qc):
        return self.rom.voltage(q, Qc, self.dT)

    def _force(self, x):
        rom, n = self.rom, self.rom.n
        q = x[:n]
        if self.electrical == "short":
            V = np.zeros(rom.n_patches)
        elif self.electrical == "voltage":
            V = self._u
        elif self.electrical == "shunt":
            V = self._voltages(q, x[n:])
        else:
            V = self._voltages(q, self.Q)
        p = rom.params(self.dT, V)
        f = rom.force(q, p) + self.Kaero @ q
        return np.concatenate([f, V]) if self.electrical == "shunt" else f

    def _tangent(self, x):
        rom, n = self.rom, self.rom.n
        q = x[:n]
        if self.electrical in ("short", "voltage"):
            V = np.zeros(rom.n_patches) if self.electrical == "short" else self._u
            return rom.tangent(q, rom.params(self.dT, V)) + self.Kaero
        Qc = x[n:] if self.electrical == "shunt" else self.Q
        V = self._voltages(q, Qc)
        p = rom.params(self.dT, V)
        dFdp = rom.dforce_dp(q)[:, rom.patch_index]                # (n, np)
        dVdq = rom.dvoltage_dq(q)                                 # (np, n)
        Kqq = rom.tangent(q, p) + self.Kaero + dFdp @ dVdq
        if self.electrical != "shunt":
            return Kqq
        dVdQ = np.linalg.inv(rom.Cs)
        return np.block([[Kqq, dFdp @ dVdQ], [dVdq, dVdQ]])

    # --- stepping -----------------------------------------------------------------------
    def step(self, u=None) -> Outputs:
        """Advance one step ``dt`` with input ``u`` held (voltages or currents), return outputs."""
        npch = self.rom.n_patches
        u = np.zeros(npch) if u is None else np.asarray(u, float).reshape(npch)
        if self.electrical == "voltage":
            self._u = u
        elif self.electrical == "current":
            self.I = u
            self.Q = self.Q + self.dt * u
        self.state, it = self.integrator.step(self.state, self._force, self._tangent,
                                              np.zeros_like(self.state.x), self.t + self.dt)
        self.iterations += it
        self._k += 1
        self.t = self._k * self.dt
        return self.outputs()

    def outputs(self) -> Outputs:
        n = self.rom.n
        s = self.state
        q = s.x[:n]
        if self.electrical == "short":
            V = np.zeros(self.rom.n_patches)
            Qc = self.rom.mechanical_charge(q, self.dT)
            I = self.rom.b[self.rom.patch_index] @ s.v[:n] if self.rom.n_patches else np.zeros(0)
        elif self.electrical == "voltage":
            V = self._u
            Qc = self.rom.mechanical_charge(q, self.dT) + self.rom.Cs @ V
            I = np.full(self.rom.n_patches, np.nan)
        elif self.electrical == "shunt":
            Qc = s.x[n:]; V = self._voltages(q, Qc); I = s.v[n:]
        else:
            Qc = self.Q; V = self._voltages(q, Qc); I = self.I
        return Outputs(self.t, self.rows @ q, self.rows @ s.v[:n], self.rows @ s.a[:n], V, Qc, I)
