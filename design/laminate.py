"""Classical laminated plate theory (CLPT) for the host laminate and a bonded PZT layer.

Conventions (those of the paper): ply angles in degrees from the flow axis x, plies listed
from z = -h/2 upwards, z measured from the mid-plane of the *host* laminate (the reference
plane of the finite element, also where a patch is bonded), strain at height z
``eps = eps_m + z * kappa`` with ``kappa = -[w,xx, w,yy, 2 w,xy]``.

Stress resultants of a section (per unit length)::

    N = A eps_m + B kappa - N_T dT - N_E V        (N/m)
    M = B eps_m + D kappa - M_T dT - M_E V        (N)

``N_T``, ``M_T`` are the thermal resultants per kelvin and ``N_E``, ``M_E`` those per volt
across a PZT layer (``E3 = V / h_p``, positive along the poling axis z).
A bottom patch makes the section unsymmetric (B != 0); that coupling is kept.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .materials import Piezo, Ply


def reduced_stiffness(ply: Ply) -> np.ndarray:
    """Plane-stress reduced stiffness Q (3x3, Pa) of an orthotropic ply in its axes."""
    nu21 = ply.nu12 * ply.E2 / ply.E1
    den = 1.0 - ply.nu12 * nu21
    return np.array([
        [ply.E1 / den, ply.nu12 * ply.E2 / den, 0.0],
        [ply.nu12 * ply.E2 / den, ply.E2 / den, 0.0],
        [0.0, 0.0, ply.G12],
    ])


def piezo_reduced_stiffness(p: Piezo) -> np.ndarray:
    """Plane-stress stiffness at constant field of an in-plane isotropic PZT (eq. 9, Pa)."""
    c = p.E / (1.0 - p.nu**2)
    return c * np.array([[1.0, p.nu, 0.0], [p.nu, 1.0, 0.0], [0.0, 0.0, (1.0 - p.nu) / 2.0]])


def rotate(Q: np.ndarray, angle_deg: float) -> np.ndarray:
    """Transformed reduced stiffness Q-bar (Pa) of a ply at ``angle_deg`` from x."""
    t = np.radians(angle_deg)
    c, s = np.cos(t), np.sin(t)
    # Engineering-strain transformation: eps_ply = Te @ eps_xy
    Te = np.array([
        [c * c, s * s, c * s],
        [s * s, c * c, -c * s],
        [-2 * c * s, 2 * c * s, c * c - s * s],
    ])
    return Te.T @ Q @ Te


def rotate_expansion(alpha1: float, alpha2: float, angle_deg: float) -> np.ndarray:
    """Thermal expansion vector [a_x, a_y, a_xy] (1/K, engineering shear) of a rotated ply."""
    t = np.radians(angle_deg)
    c, s = np.cos(t), np.sin(t)
    return np.array([alpha1 * c * c + alpha2 * s * s,
                     alpha1 * s * s + alpha2 * c * c,
                     2.0 * c * s * (alpha1 - alpha2)])


@dataclass(frozen=True)
class Section:
    """Resultant stiffnesses of one section (host plies + optional PZT layer).

    A (N/m), B (N), D (N m): 3x3. N_T (N/m/K), M_T (N/K): thermal resultants per kelvin.
    N_E (N/m/V), M_E (N/V): piezoelectric resultants per volt. ``rho_h``: mass per area
    (kg/m^2). ``z_p``: mid-height of the PZT layer (m) or ``None``.
    """

    A: np.ndarray
    B: np.ndarray
    D: np.ndarray
    N_T: np.ndarray
    M_T: np.ndarray
    N_E: np.ndarray
    M_E: np.ndarray
    rho_h: float
    z_p: float | None = None


def _layer_integrals(Qbar: np.ndarray, alpha: np.ndarray, z0: float, z1: float):
    """Contribution of one layer z0 < z < z1 to A, B, D, N_T, M_T."""
    dz1 = z1 - z0
    dz2 = (z1**2 - z0**2) / 2.0
    dz3 = (z1**3 - z0**3) / 3.0
    qa = Qbar @ alpha
    return Qbar * dz1, Qbar * dz2, Qbar * dz3, qa * dz1, qa * dz2


def section(ply: Ply, angles_deg, ply_thickness: float,
            piezo: Piezo | None = None, piezo_thickness: float = 0.0,
            side: str = "bottom") -> Section:
    """CLPT resultants of the host laminate, with a PZT layer bonded on ``side``.

    The reference plane stays the host mid-plane, so the PZT layer spans
    ``[-h/2 - h_p, -h/2]`` (bottom) or ``[h/2, h/2 + h_p]`` (top).
    """
    n = len(angles_deg)
    h = n * ply_thickness
    Q = reduced_stiffness(ply)
    A = np.zeros((3, 3)); B = np.zeros((3, 3)); D = np.zeros((3, 3))
    NT = np.zeros(3); MT = np.zeros(3)
    for k, ang in enumerate(angles_deg):
        z0 = -h / 2 + k * ply_thickness
        a, b, d, nt, mt = _layer_integrals(rotate(Q, ang), rotate_expansion(ply.alpha1, ply.alpha2, ang),
                                          z0, z0 + ply_thickness)
        A += a; B += b; D += d; NT += nt; MT += mt
    rho_h = ply.rho * h
    NE = np.zeros(3); ME = np.zeros(3); z_p = None
    if piezo is not None and piezo_thickness > 0.0:
        if side == "bottom":
            z0, z1 = -h / 2 - piezo_thickness, -h / 2
        elif side == "top":
            z0, z1 = h / 2, h / 2 + piezo_thickness
        else:
            raise ValueError(f"side must be 'bottom' or 'top', got {side!r}")
        Qp = piezo_reduced_stiffness(piezo)
        a, b, d, nt, mt = _layer_integrals(Qp, np.array([piezo.alpha, piezo.alpha, 0.0]), z0, z1)
        A += a; B += b; D += d; NT += nt; MT += mt
        # Field E3 = V/h_p is uniform in the layer; stress -e31 E3 [1, 1, 0].
        e = piezo.e31 * np.array([1.0, 1.0, 0.0])
        NE = e * (z1 - z0) / piezo_thickness
        ME = e * (z1**2 - z0**2) / 2.0 / piezo_thickness
        rho_h += piezo.rho * piezo_thickness
        z_p = 0.5 * (z0 + z1)
    return Section(A, B, D, NT, MT, NE, ME, rho_h, z_p)


def reference_bending_stiffness(ply: Ply, n_plies: int, ply_thickness: float) -> float:
    """D110 (N m): D11 of the host laminate with every ply at 0 deg (normalises lambda, tau)."""
    h = n_plies * ply_thickness
    return reduced_stiffness(ply)[0, 0] * h**3 / 12.0
