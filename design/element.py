"""The 4-node conforming Bogner–Fox–Schmit (BFS) rectangle, vectorised over elements.

Transverse displacement w is Hermite bicubic with ``[w, w,x, w,y, w,xy]`` at each node
(16 DOFs); in-plane u, v are bilinear (8 DOFs, ``[u, v]`` per node). Local nodes are
counter-clockwise from the lower-left corner: (0,0), (1,0), (1,1), (0,1).

Every element of the structured mesh has the same size ``dx x dy``, so shape functions and
their derivatives are tabulated once at the Gauss points (:class:`Reference`); element
matrices are then single ``einsum`` contractions over (element, Gauss point), with the
material (section resultants, prestress, temperature) allowed to vary per element and per
Gauss point. Units: lengths in m, matrices in the units of the integrand times m^2.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: local node corners (a, b): a is the x end, b the y end
CORNERS = ((0, 0), (1, 0), (1, 1), (0, 1))
#: per-node bending DOF -> (order of x Hermite function, order of y Hermite function)
_BENDING_KINDS = ((0, 0), (1, 0), (0, 1), (1, 1))


def _hermite(xi: np.ndarray, L: float):
    """Cubic Hermite functions on [0, 1] for an interval of length L (m) and their x-derivatives.

    Returns arrays (4, npts) for value, d/dx and d2/dx2, ordered
    [value at 0, slope at 0, value at 1, slope at 1].
    """
    x = np.asarray(xi, float)
    H = np.array([1 - 3 * x**2 + 2 * x**3, L * (x - 2 * x**2 + x**3), 3 * x**2 - 2 * x**3, L * (-x**2 + x**3)])
    dH = np.array([-6 * x + 6 * x**2, L * (1 - 4 * x + 3 * x**2), 6 * x - 6 * x**2, L * (-2 * x + 3 * x**2)]) / L
    d2H = np.array([-6 + 12 * x, L * (-4 + 6 * x), 6 - 12 * x, L * (-2 + 6 * x)]) / L**2
    return H, dH, d2H


def _lagrange(xi: np.ndarray, L: float):
    """Linear Lagrange functions on [0, 1] and their x-derivatives, arrays (2, npts)."""
    x = np.asarray(xi, float)
    return np.array([1 - x, x]), np.array([-np.ones_like(x), np.ones_like(x)]) / L


def bending_shapes(xi, eta, dx: float, dy: float):
    """BFS shape functions at points (xi, eta) in [0,1]^2.

    Returns a dict of arrays (npts, 16): ``N``, ``Nx``, ``Ny``, ``Nxx``, ``Nyy``, ``Nxy``.
    """
    Hx, dHx, d2Hx = _hermite(xi, dx)
    Hy, dHy, d2Hy = _hermite(eta, dy)
    out = {k: [] for k in ("N", "Nx", "Ny", "Nxx", "Nyy", "Nxy")}
    for a, b in CORNERS:
        for i, j in _BENDING_KINDS:
            ix, iy = 2 * a + i, 2 * b + j
            out["N"].append(Hx[ix] * Hy[iy])
            out["Nx"].append(dHx[ix] * Hy[iy])
            out["Ny"].append(Hx[ix] * dHy[iy])
            out["Nxx"].append(d2Hx[ix] * Hy[iy])
            out["Nyy"].append(Hx[ix] * d2Hy[iy])
            out["Nxy"].append(dHx[ix] * dHy[iy])
    return {k: np.array(v).T for k, v in out.items()}


def membrane_shapes(xi, eta, dx: float, dy: float):
    """Bilinear u, v shape functions: ``N`` (npts, 4) and the strain operator ``B`` (npts, 3, 8).

    ``B @ [u1, v1, u2, v2, ...] = [u,x, v,y, u,y + v,x]``.
    """
    Lx, dLx = _lagrange(xi, dx)
    Ly, dLy = _lagrange(eta, dy)
    npts = np.size(xi)
    N = np.zeros((npts, 4)); B = np.zeros((npts, 3, 8))
    for k, (a, b) in enumerate(CORNERS):
        N[:, k] = Lx[a] * Ly[b]
        nx, ny = dLx[a] * Ly[b], Lx[a] * dLy[b]
        B[:, 0, 2 * k] = nx
        B[:, 1, 2 * k + 1] = ny
        B[:, 2, 2 * k] = ny
        B[:, 2, 2 * k + 1] = nx
    return N, B


@dataclass(frozen=True)
class Reference:
    """Shape data of the BFS element tabulated at an ``order x order`` Gauss rule.

    Attributes (G = order**2 points): ``xi``, ``eta`` (G,) local coordinates in [0, 1];
    ``weight`` (G,) physical weights (m^2, sum = dx*dy); ``N``, ``Nx``, ``Ny`` (G, 16);
    ``Bk`` (G, 3, 16) curvature operator ``kappa = -[w,xx, w,yy, 2 w,xy]``;
    ``Bm`` (G, 3, 8) membrane strain operator; ``Nm`` (G, 4) bilinear functions.
    """

    dx: float
    dy: float
    order: int
    xi: np.ndarray
    eta: np.ndarray
    weight: np.ndarray
    N: np.ndarray
    Nx: np.ndarray
    Ny: np.ndarray
    Bk: np.ndarray
    Bm: np.ndarray
    Nm: np.ndarray

    @classmethod
    def build(cls, dx: float, dy: float, order: int = 4) -> "Reference":
        g, w = np.polynomial.legendre.leggauss(order)
        g = 0.5 * (g + 1.0); w = 0.5 * w
        xi, eta = np.meshgrid(g, g, indexing="ij")
        wt = np.outer(w, w).ravel() * dx * dy
        xi, eta = xi.ravel(), eta.ravel()
        s = bending_shapes(xi, eta, dx, dy)
        Bk = -np.stack([s["Nxx"], s["Nyy"], 2.0 * s["Nxy"]], axis=1)
        Nm, Bm = membrane_shapes(xi, eta, dx, dy)
        return cls(dx, dy, order, xi, eta, wt, s["N"], s["Nx"], s["Ny"], Bk, Bm, Nm)

    @property
    def G(self) -> np.ndarray:
        """Slope operator (G, 2, 16): ``G @ w_e = [w,x, w,y]``."""
        return np.stack([self.Nx, self.Ny], axis=1)


# --- element matrices ------------------------------------------------------------------
# Material arrays are per element (E, 3, 3) or per element and Gauss point (E, G, ...).

def stiffness(ref: Reference, A, B, D):
    """Linear stiffness blocks of each element: ``(K_bb (E,16,16), K_bm (E,16,8), K_mm (E,8,8))``.

    ``A``, ``B``, ``D`` are (E, 3, 3) section stiffnesses (N/m, N, N m).
    """
    w, Bk, Bm = ref.weight, ref.Bk, ref.Bm
    Kbb = np.einsum("g,gia,eij,gjb->eab", w, Bk, D, Bk, optimize=True)
    Kbm = np.einsum("g,gia,eij,gjb->eab", w, Bk, B, Bm, optimize=True)
    Kmm = np.einsum("g,gia,eij,gjb->eab", w, Bm, A, Bm, optimize=True)
    return Kbb, Kbm, Kmm


def mass(ref: Reference, rho_h):
    """Transverse consistent mass (E, 16, 16) for mass per area ``rho_h`` (E,) kg/m^2.

    In-plane and rotary inertia are neglected (Kirchhoff plate, as in the formulation).
    """
    base = np.einsum("g,ga,gb->ab", ref.weight, ref.N, ref.N)
    return np.asarray(rho_h)[:, None, None] * base[None]


def aero_stiffness(ref: Reference):
    """Piston-theory slope matrix ``int N^T N,x dA`` (16, 16), m; skew-dominated, unsymmetric."""
    return np.einsum("g,ga,gb->ab", ref.weight, ref.N, ref.Nx)


def aero_damping(ref: Reference):
    """Piston-theory velocity matrix ``int N^T N dA`` (16, 16), m^2."""
    return np.einsum("g,ga,gb->ab", ref.weight, ref.N, ref.N)


def geometric_stiffness(ref: Reference, Nres):
    """Geometric (initial-stress) stiffness for in-plane resultants ``Nres`` (E, G, 3) N/m.

    ``K_G = int [w,x w,y] [[Nx, Nxy], [Nxy, Ny]] [w,x w,y]^T dA``; compressive N < 0 softens.
    """
    G = ref.G
    S = np.empty(Nres.shape[:2] + (2, 2))
    S[..., 0, 0] = Nres[..., 0]; S[..., 1, 1] = Nres[..., 1]
    S[..., 0, 1] = S[..., 1, 0] = Nres[..., 2]
    return np.einsum("g,gia,egij,gjb->eab", ref.weight, G, S, G, optimize=True)


def resultant_load(ref: Reference, Nvec, Mvec):
    """Nodal loads of prescribed resultants: ``(P_b (E,16), P_m (E,8))``.

    ``Nvec`` and ``Mvec`` are (E, G, 3) in N/m and N (e.g. N_T dT or N_E V); the load is
    what appears on the right-hand side: ``P_m = int Bm^T N``, ``P_b = int Bk^T M``.
    """
    Pb = np.einsum("g,gia,egi->ea", ref.weight, ref.Bk, Mvec, optimize=True)
    Pm = np.einsum("g,gia,egi->ea", ref.weight, ref.Bm, Nvec, optimize=True)
    return Pb, Pm


def membrane_resultants(ref: Reference, A, B, wb_e, um_e):
    """Linear in-plane resultants ``N = A eps_m + B kappa`` (E, G, 3) from element DOFs.

    ``wb_e`` (E, 16) bending and ``um_e`` (E, 8) membrane element DOFs.
    """
    eps = np.einsum("gia,ea->egi", ref.Bm, um_e)
    kap = np.einsum("gia,ea->egi", ref.Bk, wb_e)
    return np.einsum("eij,egj->egi", A, eps) + np.einsum("eij,egj->egi", B, kap)
