"""Prestress load cases: the unit thermal field and 1 V across each patch.

Each load case k is a field of resultants ``(N_k, M_k)`` at the Gauss points (E, G, 3),
entering the constitutive law as ``N = ... - p_k N_k``, ``M = ... - p_k M_k``, with its
nodal load vector ``P_k = int Bk^T M_k + Bm^T N_k`` on the free DOFs. The parameters
``p`` are ``[dT amplitude (K)]`` (if the case is heated) followed by the patch voltages (V).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import assembly, element, thermal


@dataclass
class LoadCase:
    """One load parameter: ``name`` ("thermal" or a patch name), ``unit`` ("K" or "V")."""

    name: str
    unit: str
    N: np.ndarray       # (E, G, 3) N/m per unit
    M: np.ndarray       # (E, G, 3) N per unit
    P: np.ndarray       # (n_free,) nodal load per unit (N or N m per unit)


def _nodal(model, N, M):
    mesh = model.mesh
    Pb, Pm = element.resultant_load(model.ref, N, M)
    P = assembly.vector(mesh.bending_dofs(), Pb, mesh.ndof) + assembly.vector(mesh.membrane_dofs(), Pm, mesh.ndof)
    return P[mesh.free]


def thermal_case(model, distribution: str) -> LoadCase:
    """Unit-amplitude temperature field of the given shape."""
    dT = thermal.shape_at_gauss(model, distribution)
    N = model.NT_e[:, None, :] * dT[..., None]
    M = model.MT_e[:, None, :] * dT[..., None]
    return LoadCase("thermal", "K", N, M, _nodal(model, N, M))


def patch_cases(model) -> list[LoadCase]:
    """1 V across each patch (E3 = V / h_p): the piezoelectric resultants on its elements."""
    out = []
    E, G = model.mesh.n_elements, len(model.ref.weight)
    for p in model.patches:
        N = np.zeros((E, G, 3)); M = np.zeros((E, G, 3))
        N[p.elements] = p.N_E; M[p.elements] = p.M_E
        out.append(LoadCase(p.name, "V", N, M, _nodal(model, N, M)))
    return out


def load_cases(model, distribution: str = "none") -> list[LoadCase]:
    """The thermal case (unless ``distribution == "none"``) followed by one case per patch."""
    cases = [] if distribution == "none" else [thermal_case(model, distribution)]
    return cases + patch_cases(model)
