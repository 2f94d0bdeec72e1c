"""Full-order nonlinear finite-element plant: every DOF, von Kármán forces, Newmark-β.

The independent check of the modal reduction: the same panel, flow and loads integrated
on all free DOFs (bending and in-plane; in-plane inertia neglected, so the in-plane DOFs
carry no mass and are solved with the structure at every Newton iteration). Patches are
short-circuited or driven by voltages. Costly — meant for coarse meshes and tests.
"""
from __future__ import annotations

import numpy as np

from . import loads as loads_mod
from .newmark import Newmark, State
from .vonkarman import FullOrderForces


class FullOrderPlant:
    """Nonlinear FE plant at ``lam``, ``mu_over_mach``, temperature amplitude ``dT`` (K).

    ``distribution`` names the temperature field shape ("none", "uniform", "sine").
    Inputs to :meth:`step` are patch voltages (V); zero means short circuit.
    """

    def __init__(self, model, lam: float, mu_over_mach: float = 0.01, dT: float = 0.0,
                 distribution: str = "none", dt: float = 1e-4):
        from .piston_theory import damping_coefficient, stiffness_coefficient
        self.model = model
        self.cases = loads_mod.load_cases(model, distribution)
        self.thermal = distribution != "none"
        self.forces = FullOrderForces(model, [(lc.N, lc.M) for lc in self.cases])
        ka = stiffness_coefficient(lam, model.D110, model.mesh.a)
        ca = damping_coefficient(lam, mu_over_mach, model.rho_h, model.omega0)
        self.Kaero = (ka * model.A_aero).tocsr()
        C = (ca * model.G_aero).tocsr()
        self.dT = dT
        # convergence scales: bending DOFs h, in-plane DOFs h^2/a (they are O(w^2 / a))
        scale = np.where(model.bending_mask, model.h, model.h**2 / model.mesh.a)
        self.integrator = Newmark(model.M, C, dt, scale)
        self.dt = dt
        self.t = 0.0
        self.V = np.zeros(len(model.patches))
        self.response = model.w_operator(0.75 * model.mesh.a, 0.5 * model.mesh.b)

    def params(self):
        return np.concatenate([[self.dT] if self.thermal else [], self.V])

    def _force(self, x):
        f, _ = self.forces.evaluate(x, self.params(), tangent=True)   # cached for _tangent
        return f + self.Kaero @ x

    def _tangent(self, x):
        _, K = self.forces.evaluate(x, self.params(), tangent=True)
        return (K + self.Kaero).tocsr()

    def reset(self, x0: np.ndarray) -> None:
        x0 = np.asarray(x0, float)
        v0 = np.zeros_like(x0)
        # consistent start: in-plane DOFs in static equilibrium with the initial w
        a0 = np.zeros_like(x0)
        self.state = State(x0.copy(), v0, a0)
        self.t = 0.0

    def step(self, V=None) -> float:
        """Advance one step; returns w (m) at the response point (0.75a, 0.5b)."""
        if V is not None:
            self.V = np.asarray(V, float)
        self.state, _ = self.integrator.step(self.state, self._force, self._tangent,
                                             np.zeros_like(self.state.x), self.t + self.dt)
        self.t += self.dt
        return float(self.response @ self.state.x)
