"""Structured rectangular mesh, global DOF numbering and boundary conditions.

Nodes ``(i, j)``, ``i = 0..nx`` along x (flow), ``j = 0..ny``; node id ``j*(nx+1) + i``.
Element ``(ix, iy)`` has id ``iy*nx + ix``. The global DOF vector is
``[bending (4 per node: w, w,x, w,y, w,xy) | membrane (2 per node: u, v)]``.
Boundary conditions are imposed by eliminating DOFs (:attr:`Mesh.free`).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .element import CORNERS

BOUNDARIES = ("simply-supported", "clamped")
INPLANE = ("immovable", "normal-only")


@dataclass
class Mesh:
    """Uniform ``nx x ny`` mesh of an ``a x b`` panel (m) with its DOF maps."""

    a: float
    b: float
    nx: int
    ny: int
    boundary: str = "simply-supported"
    inplane: str = "immovable"
    free: np.ndarray = field(init=False, repr=False)

    def __post_init__(self):
        if self.boundary not in BOUNDARIES:
            raise ValueError(f"boundary must be one of {BOUNDARIES}, got {self.boundary!r}")
        if self.inplane not in INPLANE:
            raise ValueError(f"inplane must be one of {INPLANE}, got {self.inplane!r}")
        self.free = np.setdiff1d(np.arange(self.ndof), self.fixed_dofs())

    # sizes -------------------------------------------------------------------------------
    @property
    def dx(self) -> float:
        return self.a / self.nx

    @property
    def dy(self) -> float:
        return self.b / self.ny

    @property
    def n_nodes(self) -> int:
        return (self.nx + 1) * (self.ny + 1)

    @property
    def n_elements(self) -> int:
        return self.nx * self.ny

    @property
    def n_bending(self) -> int:
        return 4 * self.n_nodes

    @property
    def ndof(self) -> int:
        return 6 * self.n_nodes

    # geometry ----------------------------------------------------------------------------
    def node_xy(self) -> np.ndarray:
        """Node coordinates (n_nodes, 2), m."""
        i, j = np.meshgrid(np.arange(self.nx + 1), np.arange(self.ny + 1), indexing="xy")
        return np.column_stack([i.ravel() * self.dx, j.ravel() * self.dy])

    def element_ij(self) -> np.ndarray:
        """Element indices (E, 2) as ``(ix, iy)``, ordered by element id."""
        ix, iy = np.meshgrid(np.arange(self.nx), np.arange(self.ny), indexing="xy")
        return np.column_stack([ix.ravel(), iy.ravel()])

    def element_id(self, ix, iy):
        return np.asarray(iy) * self.nx + np.asarray(ix)

    def element_nodes(self) -> np.ndarray:
        """Node ids (E, 4) of each element, counter-clockwise from the lower-left corner."""
        ij = self.element_ij()
        cols = [(ij[:, 1] + b) * (self.nx + 1) + ij[:, 0] + a for a, b in CORNERS]
        return np.column_stack(cols)

    def gauss_xy(self, xi: np.ndarray, eta: np.ndarray) -> np.ndarray:
        """Physical coordinates (E, G, 2) of local points (xi, eta) in every element."""
        ij = self.element_ij().astype(float)
        x = (ij[:, 0:1] + xi[None, :]) * self.dx
        y = (ij[:, 1:2] + eta[None, :]) * self.dy
        return np.stack([x, y], axis=-1)

    # DOF maps ----------------------------------------------------------------------------
    def bending_dofs(self) -> np.ndarray:
        """Global bending DOFs (E, 16) of each element."""
        n = self.element_nodes()
        return (4 * n[:, :, None] + np.arange(4)[None, None, :]).reshape(len(n), 16)

    def membrane_dofs(self) -> np.ndarray:
        """Global membrane DOFs (E, 8) of each element."""
        n = self.element_nodes()
        return (self.n_bending + 2 * n[:, :, None] + np.arange(2)[None, None, :]).reshape(len(n), 8)

    def fixed_dofs(self) -> np.ndarray:
        """DOFs removed by the boundary conditions.

        Simply supported: w = 0 on every edge, hence w,y = 0 on x = 0, a and w,x = 0 on
        y = 0, b (tangential slopes). Clamped: w, w,x, w,y, w,xy = 0 on every edge.
        In-plane ``immovable``: u = v = 0 on every edge; ``normal-only``: u = 0 on
        x = 0, a and v = 0 on y = 0, b (edges slide tangentially, stay straight in plan).
        """
        xy = self.node_xy()
        tol = 1e-9 * max(self.a, self.b)
        on_x = (np.abs(xy[:, 0]) < tol) | (np.abs(xy[:, 0] - self.a) < tol)   # x = 0 or a
        on_y = (np.abs(xy[:, 1]) < tol) | (np.abs(xy[:, 1] - self.b) < tol)   # y = 0 or b
        edge = on_x | on_y
        nodes = np.arange(self.n_nodes)
        fixed = [4 * nodes[edge]]
        if self.boundary == "clamped":
            fixed += [4 * nodes[edge] + 1, 4 * nodes[edge] + 2, 4 * nodes[edge] + 3]
        else:
            fixed += [4 * nodes[on_x] + 2, 4 * nodes[on_y] + 1]
        m0 = self.n_bending
        if self.inplane == "immovable":
            fixed += [m0 + 2 * nodes[edge], m0 + 2 * nodes[edge] + 1]
        else:
            fixed += [m0 + 2 * nodes[on_x], m0 + 2 * nodes[on_y] + 1]
        return np.unique(np.concatenate(fixed))

    def expand(self, q_free: np.ndarray) -> np.ndarray:
        """Full DOF vector(s) from free-DOF vector(s) (first axis), zeros at fixed DOFs."""
        q_free = np.asarray(q_free)
        out = np.zeros((self.ndof,) + q_free.shape[1:], dtype=q_free.dtype)
        out[self.free] = q_free
        return out
