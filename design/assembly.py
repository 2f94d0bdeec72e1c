"""Scatter element arrays into global scipy.sparse matrices and vectors (vectorised)."""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp


def matrix(rows: np.ndarray, cols: np.ndarray, ke: np.ndarray, shape: tuple[int, int]) -> sp.csr_matrix:
    """Assemble element blocks ``ke`` (E, r, c) with global DOFs ``rows`` (E, r), ``cols`` (E, c).

    Duplicate entries are summed (COO -> CSR), which is the finite-element assembly.
    """
    r = np.broadcast_to(rows[:, :, None], ke.shape).ravel()
    c = np.broadcast_to(cols[:, None, :], ke.shape).ravel()
    return sp.coo_matrix((ke.ravel(), (r, c)), shape=shape).tocsr()


def vector(dofs: np.ndarray, fe: np.ndarray, n: int) -> np.ndarray:
    """Assemble element vectors ``fe`` (E, r) at global DOFs ``dofs`` (E, r) into a length-n array."""
    out = np.zeros(n)
    np.add.at(out, dofs.ravel(), fe.ravel())
    return out


def gather(q: np.ndarray, dofs: np.ndarray) -> np.ndarray:
    """Element DOF values (E, r) of a global vector ``q``."""
    return q[dofs]
