"""Thermal prestress: the in-plane thermoelastic solve and its geometric stiffness.

For a temperature rise ``dT(x, y) = amplitude * shape(x, y)`` the in-plane thermoelastic
problem ``K_mm u = P_m,T`` is solved first with the panel held flat (w = 0) and the case's
in-plane edge condition, the membrane resultants ``N = A eps_m - N_T dT`` are evaluated at
the Gauss points, and the geometric stiffness ``K_G(N)`` is assembled. (On an unsymmetric
section — a bonded patch — the thermal moment also bends the panel; that static response
is the thermal *load* ``load``, carried by the nonlinear model, not part of the prestress.
The reduced model builds its thermal geometric stiffness the same way.) Everything is linear in the
amplitude, so one solve at unit amplitude serves every temperature.

Shapes: ``"uniform"`` (dT = amplitude) and ``"sine"``
(dT = T0 sin(pi x / a) sin(pi y / b), the paper's field).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from . import assembly, element

DISTRIBUTIONS = ("none", "uniform", "sine")


def shape_at_gauss(model, distribution: str) -> np.ndarray:
    """Unit-amplitude temperature field at the Gauss points, (E, G) in kelvin per kelvin."""
    xy = model.mesh.gauss_xy(model.ref.xi, model.ref.eta)
    if distribution == "uniform":
        return np.ones(xy.shape[:2])
    if distribution == "sine":
        a, b = model.mesh.a, model.mesh.b
        return np.sin(np.pi * xy[..., 0] / a) * np.sin(np.pi * xy[..., 1] / b)
    if distribution == "none":
        return np.zeros(xy.shape[:2])
    raise ValueError(f"thermal distribution must be one of {DISTRIBUTIONS}, got {distribution!r}")


@dataclass
class ThermalPrestress:
    """Unit-amplitude thermal state; scale ``KG``, ``load``, ``q_static`` by the amplitude.

    ``KG`` (n_free x n_free, N/m/K) geometric stiffness; ``load`` (n_free,) thermal load
    vector (N/K); ``q_static`` (n_free,) in-plane thermoelastic displacement (m/K, w = 0);
    ``N`` (E, G, 3) membrane resultants at the Gauss points (N/m/K).
    """

    distribution: str
    KG: sp.csr_matrix
    load: np.ndarray
    q_static: np.ndarray
    N: np.ndarray


def prestress(model, distribution: str) -> ThermalPrestress:
    """Solve the linear thermoelastic problem at unit amplitude and build K_G."""
    mesh, ref = model.mesh, model.ref
    dT = shape_at_gauss(model, distribution)                       # (E, G)
    NT = model.NT_e[:, None, :] * dT[..., None]                     # (E, G, 3)
    MT = model.MT_e[:, None, :] * dT[..., None]
    bd, md = mesh.bending_dofs(), mesh.membrane_dofs()
    Pb, Pm = element.resultant_load(ref, NT, MT)
    load = (assembly.vector(bd, Pb, mesh.ndof) + assembly.vector(md, Pm, mesh.ndof))[mesh.free]
    # in-plane problem with the panel held flat (w = 0): K_mm u = P_m
    q = np.zeros(model.n_free)
    mem = ~model.bending_mask
    if np.any(load[mem]):
        q[mem] = spla.spsolve(model.K[mem][:, mem].tocsc(), load[mem])
    full = mesh.expand(q)
    N = element.membrane_resultants(ref, model.A_e, model.B_e, full[bd], full[md]) - NT
    KG = assembly.matrix(bd, bd, element.geometric_stiffness(ref, N), (mesh.ndof, mesh.ndof))
    f = mesh.free
    return ThermalPrestress(distribution, KG[f][:, f].tocsr(), load, q, N)
