"""Newmark-β time integration with Newton iterations (average acceleration by default).

Solves ``M a + C v + f(x) = r`` step by step with a fixed step ``dt`` (s). ``M`` may be
singular on DOFs without inertia (the condensed in-plane DOFs of the full-order model, or a
shunt without inductance) as long as the effective tangent ``K_T + M/(beta dt^2) +
gamma C/(beta dt)`` is not. Each step runs Newton to convergence on the scaled increment;
a step that does not converge raises :class:`NewmarkError` instead of returning garbage.
Dense (numpy) and sparse (scipy.sparse, SuperLU) systems are both handled.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla


DENSE_LIMIT = 1500
"""Below this many DOFs a sparse system is solved densely (faster than SuperLU there)."""


class NewmarkError(RuntimeError):
    """A Newmark step did not converge (the message says when, and by how much)."""


@dataclass
class State:
    """Displacement, velocity and acceleration (same units as the DOFs, per s, per s^2)."""

    x: np.ndarray
    v: np.ndarray
    a: np.ndarray

    def copy(self) -> "State":
        return State(self.x.copy(), self.v.copy(), self.a.copy())


class Newmark:
    """Fixed-step Newmark-β integrator for ``M a + C v + f(x) = r``.

    Parameters
    ----------
    M, C : (n, n) arrays or sparse matrices, constant over the run.
    dt : float, step (s).
    scale : (n,) reference magnitude of each DOF for the convergence test.
    beta, gamma : Newmark parameters (1/4, 1/2: average acceleration, unconditionally
        stable and energy-conserving for linear systems).
    rtol : convergence when ``max |dx_i| / scale_i < rtol``.
    max_iter : Newton iterations allowed per step.
    """

    def __init__(self, M, C, dt: float, scale: np.ndarray, beta: float = 0.25, gamma: float = 0.5,
                 rtol: float = 1e-10, max_iter: int = 30):
        self.M, self.C, self.dt = M, C, float(dt)
        self.beta, self.gamma = beta, gamma
        self.scale = np.asarray(scale, float)
        self.rtol, self.max_iter = rtol, max_iter
        self.sparse = sp.issparse(M)
        self.a0 = 1.0 / (beta * dt * dt)
        self.a1 = gamma / (beta * dt)
        self._Mc = (self.a0 * M + self.a1 * C) if self.sparse else None

    def initial_acceleration(self, x, v, force, r) -> np.ndarray:
        """a(0) from the equation of motion (least squares where M is singular)."""
        rhs = r - self.C @ v - force(x)
        if self.sparse:
            M = self.M.toarray()
        else:
            M = self.M
        return np.linalg.lstsq(M, rhs, rcond=None)[0]

    def step(self, s: State, force, tangent, r, t: float = 0.0) -> tuple[State, int]:
        """One step from state ``s``; ``force(x)``, ``tangent(x)`` at the new time, load ``r``.

        Returns the new state and the number of Newton iterations used.
        """
        dt, b, g = self.dt, self.beta, self.gamma
        x = s.x + dt * s.v + dt * dt * (0.5 - b) * s.a            # predictor (a_new = 0)
        xp_v = s.v + dt * (1.0 - g) * s.a
        xp_a = -(s.x + dt * s.v + dt * dt * (0.5 - b) * s.a)       # a_new = a0 (x + xp_a)
        for it in range(1, self.max_iter + 1):
            a = self.a0 * (x + xp_a)
            v = xp_v + dt * g * a
            res = r - self.M @ a - self.C @ v - force(x)
            KT = tangent(x)
            if self.sparse and len(res) > DENSE_LIMIT:
                Keff = (KT + self.a0 * self.M + self.a1 * self.C).tocsc()
                dx = spla.splu(Keff).solve(res)
            elif self.sparse:
                dx = np.linalg.solve((KT + self._Mc).toarray(), res)
            else:
                Keff = KT + self.a0 * self.M + self.a1 * self.C
                dx = np.linalg.solve(Keff, res)
            x = x + dx
            err = np.max(np.abs(dx) / self.scale)
            if not np.isfinite(err):
                break
            if err < self.rtol:
                a = self.a0 * (x + xp_a)
                v = xp_v + dt * g * a
                return State(x, v, a), it
        raise NewmarkError(f"Newmark step at t = {t:.6g} s did not converge in {self.max_iter} Newton "
                           f"iterations (last scaled increment {err:.3g}, tolerance {self.rtol:g}); "
                           "reduce the time step or check for divergence")
