"""The assembled finite-element model of a laminated panel with PZT patches.

:func:`build` turns a validated :class:`~design.case.Case` into a :class:`PanelModel`:
global matrices on the free DOFs (boundary conditions eliminated), in SI units:

* ``K`` linear stiffness (bending, membrane and their coupling; PZT at short circuit),
* ``M`` transverse mass (in-plane and rotary inertia neglected),
* ``A_aero`` piston-theory slope matrix and ``G_aero`` velocity matrix (multiply by the
  coefficients of :mod:`design.piston_theory`),
* per patch the force per volt ``theta`` (N/V) and the capacitance ``Cp`` (F),
* the element data (sections per element, Gauss rule) that thermal prestress and the
  nonlinear terms need.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from . import assembly, element
from .laminate import Section, reference_bending_stiffness, section
from .mesh import Mesh


@dataclass
class PatchModel:
    """One electroded PZT patch: its elements, force per volt and capacitance."""

    name: str
    elements: np.ndarray          # element ids
    area: float                   # m^2
    thickness: float              # m
    Cp: float                     # F, eps33_S * area / thickness (clamped capacitance)
    theta: np.ndarray             # (n_free,) N/V: generalised force per volt across the patch
    V_max: float                  # V, E_max * thickness (full-scale command)
    material: object = None
    N_E: np.ndarray = None        # (3,) N/m/V piezoelectric membrane resultant of its section
    M_E: np.ndarray = None        # (3,) N/V piezoelectric moment resultant of its section


@dataclass
class PanelModel:
    """Assembled FE model on the free DOFs; see the module docstring."""

    case: object
    mesh: Mesh
    ref: element.Reference
    A_e: np.ndarray               # (E, 3, 3) N/m
    B_e: np.ndarray               # (E, 3, 3) N
    D_e: np.ndarray               # (E, 3, 3) N m
    NT_e: np.ndarray              # (E, 3) N/m/K
    MT_e: np.ndarray              # (E, 3) N/K
    rho_h_e: np.ndarray           # (E,) kg/m^2
    K: sp.csr_matrix
    M: sp.csr_matrix
    A_aero: sp.csr_matrix
    G_aero: sp.csr_matrix
    patches: list[PatchModel]
    D110: float                   # N m, host D11 with all plies at 0 deg
    rho_h: float                  # kg/m^2, host laminate (the reference of omega0, g_a)
    h: float                      # m, host thickness
    bending_mask: np.ndarray = field(repr=False, default=None)   # (n_free,) True on w DOFs

    @property
    def n_free(self) -> int:
        return len(self.mesh.free)

    @property
    def omega0(self) -> float:
        """Reference frequency sqrt(D110 / (rho h a^4)), rad/s (tau = omega0 t)."""
        return float(np.sqrt(self.D110 / (self.rho_h * self.mesh.a**4)))

    def to_free(self, full: sp.spmatrix) -> sp.csr_matrix:
        f = self.mesh.free
        return sp.csr_matrix(full)[f][:, f]

    def w_at(self, q_free: np.ndarray, x: float, y: float) -> np.ndarray:
        """Transverse displacement (m) at (x, y) for free-DOF vector(s) ``q_free`` (first axis)."""
        return self.w_operator(x, y) @ q_free

    def w_operator(self, x: float, y: float) -> np.ndarray:
        """Row vector (n_free,) giving w(x, y) from the free DOFs (exact BFS interpolation)."""
        mesh = self.mesh
        ix = min(int(x / mesh.dx), mesh.nx - 1); iy = min(int(y / mesh.dy), mesh.ny - 1)
        xi = np.array([x / mesh.dx - ix]); eta = np.array([y / mesh.dy - iy])
        N = element.bending_shapes(xi, eta, mesh.dx, mesh.dy)["N"][0]
        row = np.zeros(mesh.ndof)
        row[mesh.bending_dofs()[mesh.element_id(ix, iy)]] = N
        return row[mesh.free]


def _element_sections(case, mesh: Mesh):
    """Unique sections and the section index of every element (0 = bare host)."""
    lam = case.laminate
    secs: list[Section] = [section(lam.material, lam.angles_deg, lam.ply_thickness)]
    idx = np.zeros(mesh.n_elements, dtype=int)
    for k, p in enumerate(case.patches, start=1):
        secs.append(section(lam.material, lam.angles_deg, lam.ply_thickness,
                            p.material, p.thickness, p.side))
        ids = mesh.element_id(*np.array(p.elements).T)
        idx[ids] = k
    return secs, idx


def build(case, gauss_order: int = 4) -> PanelModel:
    """Assemble the linear finite-element model of ``case`` (a :class:`design.case.Case`)."""
    pan, lam = case.panel, case.laminate
    mesh = Mesh(pan.length, pan.width, case.mesh.nx, case.mesh.ny, pan.boundary, pan.inplane)
    ref = element.Reference.build(mesh.dx, mesh.dy, gauss_order)
    secs, idx = _element_sections(case, mesh)
    A_e = np.array([s.A for s in secs])[idx]
    B_e = np.array([s.B for s in secs])[idx]
    D_e = np.array([s.D for s in secs])[idx]
    NT_e = np.array([s.N_T for s in secs])[idx]
    MT_e = np.array([s.M_T for s in secs])[idx]
    rho_h_e = np.array([s.rho_h for s in secs])[idx]

    bd, md = mesh.bending_dofs(), mesh.membrane_dofs()
    n = mesh.ndof
    Kbb, Kbm, Kmm = element.stiffness(ref, A_e, B_e, D_e)
    K = (assembly.matrix(bd, bd, Kbb, (n, n)) + assembly.matrix(bd, md, Kbm, (n, n))
         + assembly.matrix(md, bd, Kbm.transpose(0, 2, 1), (n, n)) + assembly.matrix(md, md, Kmm, (n, n)))
    M = assembly.matrix(bd, bd, element.mass(ref, rho_h_e), (n, n))
    E = mesh.n_elements
    Aa = assembly.matrix(bd, bd, np.broadcast_to(element.aero_stiffness(ref), (E, 16, 16)), (n, n))
    Ga = assembly.matrix(bd, bd, np.broadcast_to(element.aero_damping(ref), (E, 16, 16)), (n, n))

    f = mesh.free
    restrict = lambda S: S[f][:, f].tocsr()  # noqa: E731
    bending_mask = np.zeros(n, bool); bending_mask[:mesh.n_bending] = True

    patches = []
    for k, p in enumerate(case.patches, start=1):
        ids = np.flatnonzero(idx == k)
        G = len(ref.weight)
        NE = np.zeros((E, G, 3)); ME = np.zeros((E, G, 3))
        NE[ids] = secs[k].N_E; ME[ids] = secs[k].M_E
        Pb, Pm = element.resultant_load(ref, NE, ME)
        theta = assembly.vector(bd, Pb, n) + assembly.vector(md, Pm, n)
        area = len(ids) * mesh.dx * mesh.dy
        patches.append(PatchModel(p.name, ids, area, p.thickness,
                                  p.material.eps33_S * area / p.thickness, theta[f],
                                  p.material.E_max * p.thickness, p.material,
                                  secs[k].N_E, secs[k].M_E))

    host = lam.material
    return PanelModel(
        case=case, mesh=mesh, ref=ref, A_e=A_e, B_e=B_e, D_e=D_e, NT_e=NT_e, MT_e=MT_e,
        rho_h_e=rho_h_e, K=restrict(K), M=restrict(M), A_aero=restrict(Aa), G_aero=restrict(Ga),
        patches=patches,
        D110=reference_bending_stiffness(host, len(lam.angles_deg), lam.ply_thickness),
        rho_h=host.rho * lam.thickness, h=lam.thickness, bending_mask=bending_mask[f],
    )
