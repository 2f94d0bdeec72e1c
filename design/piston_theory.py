"""First-order quasi-steady piston theory (paper eqs. 13-17).

``p_a = -(lambda D110 / a^3) w,x - (g_a D110 / (omega0 a^4)) w,t`` with
``lambda = 2 q a^3 / (beta D110)``, ``g_a = sqrt(lambda mu / M)`` and
``D110 / (omega0 a^4) = rho h omega0``. The pressure acts on the transverse DOFs only.
"""
from __future__ import annotations

import numpy as np


def stiffness_coefficient(lam: float, D110: float, a: float) -> float:
    """Physical multiplier (N/m^3) of the slope matrix: ``lambda D110 / a^3``."""
    return lam * D110 / a**3


def damping_coefficient(lam: float, mu_over_mach: float, rho_h: float, omega0: float) -> float:
    """Physical multiplier (N s/m^3) of the velocity matrix: ``g_a rho h omega0``."""
    return np.sqrt(max(lam, 0.0) * mu_over_mach) * rho_h * omega0


def lambda_from_flow(q: float, mach: float, D110: float, a: float) -> float:
    """Non-dimensional dynamic pressure from dynamic pressure q (Pa) and Mach number."""
    beta = np.sqrt(mach**2 - 1.0)
    return 2.0 * q * a**3 / (beta * D110)
