"""Linearised modal state space of the panel (paper eqs. 52–53) and its sampled form.

State ``x = [q, q']`` (mass-normalised modal coordinates, physical time), input
``u = V / V_max`` per patch (the paper's normalised voltage ``V3/V3max``)::

    x' = A x + B u,   A = [[0, I], [-(K + lambda' A_aero + dT K_g,T), -c G]],
                      B = [[0], [b_V V_max]]

The nonlinear stiffness, the thermal load vector and the voltage-dependent geometric
stiffness are dropped (linearisation about the flat panel, as in the paper).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as la

from .modal import ReducedModel


@dataclass
class LinearPlant:
    """Continuous linear model: ``A`` (2n, 2n) 1/s, ``B`` (2n, n_patches) per unit u."""

    A: np.ndarray
    B: np.ndarray
    n: int
    lam: float
    mu_over_mach: float
    dT: float


def linearize(rom: ReducedModel, lam: float, mu_over_mach: float, dT: float = 0.0) -> LinearPlant:
    """The paper's linearised model at flow ``lam`` and temperature amplitude ``dT`` (K)."""
    n = rom.n
    ka, ca = rom.aero_coefficients(lam, mu_over_mach)
    K = rom.K + ka * rom.A
    if rom.thermal_index is not None and dT:
        K = K + dT * rom.Kg[rom.thermal_index]
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-K, -ca * rom.G]])
    B = np.vstack([np.zeros((n, rom.n_patches)), rom.b[rom.patch_index].T * rom.V_max[None, :]])
    return LinearPlant(A, B, n, lam, mu_over_mach, dT)


def discretize(A: np.ndarray, B: np.ndarray, Ts: float):
    """Zero-order-hold sampling with period ``Ts`` (s): ``(Ad, Bd)`` by the block exponential."""
    n, m = B.shape
    blk = np.zeros((n + m, n + m))
    blk[:n, :n] = A * Ts
    blk[:n, n:] = B * Ts
    E = la.expm(blk)
    return E[:n, :n], E[:n, n:]
