"""Discrete-time balanced truncation of a plant that may be unstable (square-root method).

``x[k+1] = A x[k] + B u[k]``, ``y[k] = C x[k] + D u``. The modes with ``|z| >= rho_keep`` (the
unstable and marginal ones: a fluttering panel has a pair outside the unit circle) are split off
exactly (ordered real Schur form, then a Sylvester equation decouples the two blocks) and kept
whole; the stable part is balanced and truncated:

* Gramians ``P = A P A^T + B B^T``, ``Q = A^T Q A + C^T C`` (:func:`scipy.linalg.solve_discrete_lyapunov`);
* square-root factors ``P = Lc Lc^T``, ``Q = Lo Lo^T`` (eigen-factors: robust when a Gramian is
  only semidefinite), ``Lo^T Lc = U S V^T`` (SVD): ``S`` are the Hankel singular values;
* ``T_r = Lc V_r S_r^-1/2``, ``T_l = S_r^-1/2 U_r^T Lo^T`` (``T_l T_r = I``): ``A_r = T_l A T_r``, ...

The stable part of the reduced model is balanced and stable, and the frequency response error
obeys the discrete-time bound (Al-Saggaf & Franklin 1987; Enns 1984 in continuous time)
``max_w |G(e^jw) - G_r(e^jw)| <= 2 sum of the discarded Hankel singular values``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as la

from .errors import DesignImpossibleError

RHO_KEEP = 1.0 - 1e-9
"""Modes with |z| at or above this are kept whole (unstable or marginal: no finite Gramian)."""


class ReductionError(DesignImpossibleError):
    """A plant that cannot be reduced to the order asked (names the order and why)."""


@dataclass
class Balanced:
    """The plant split into its kept (unstable) part and its balanced stable part.

    ``x ≈ V z``, ``z = W x`` with ``z = [x_unstable, x_balanced]``; ``hsv``: the Hankel singular
    values of the stable part, descending; ``n_unstable``: states kept whole.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    V: np.ndarray
    W: np.ndarray
    hsv: np.ndarray
    n_unstable: int

    @property
    def n(self) -> int:
        return self.A.shape[0]

    def truncate(self, order: int) -> "Reduced":
        """The first ``order`` states: all the unstable ones and the ``order - n_unstable``
        largest Hankel singular values of the stable part."""
        if not self.n_unstable <= order <= self.n:
            raise ReductionError(f"order {order}: must be between {self.n_unstable} (the unstable and marginal "
                                 f"states, kept whole) and {self.n} (full order)")
        r = order
        return Reduced(self.A[:r, :r], self.B[:r], self.C[:, :r], self.D, self.V[:, :r], self.W[:r],
                       self.hsv[:r - self.n_unstable], self.hsv[r - self.n_unstable:], self.n_unstable)


@dataclass
class Reduced:
    """A truncated model ``(A, B, C, D)`` with its projections (``x ≈ V z``, ``z = W x``),
    the kept and discarded Hankel singular values and the error bound."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    V: np.ndarray
    W: np.ndarray
    hsv_kept: np.ndarray
    hsv_discarded: np.ndarray
    n_unstable: int

    @property
    def error_bound(self) -> float:
        """2 x the sum of the discarded Hankel singular values (bound on the H-inf error)."""
        return float(2.0 * np.sum(self.hsv_discarded))


def _sqrt_factor(P: np.ndarray) -> np.ndarray:
    """``L`` with ``L L^T = P`` for a symmetric positive semidefinite ``P`` (eigen-factor)."""
    w, U = la.eigh(0.5 * (P + P.T))
    return U * np.sqrt(np.clip(w, 0.0, None))[None, :]


def split_unstable(A: np.ndarray, rho_keep: float = RHO_KEEP):
    """``(S, S_inv, n_u)``: ``S_inv A S = blkdiag(A_u, A_s)`` with the ``n_u`` eigenvalues of
    modulus ``>= rho_keep`` in ``A_u`` (real Schur form ordered, Sylvester decoupling)."""
    T, Z, n_u = la.schur(A, output="real", sort=lambda re, im: np.hypot(re, im) >= rho_keep)
    n = A.shape[0]
    X = np.zeros((n_u, n - n_u))
    if 0 < n_u < n:
        # [[I, X], [0, I]]^-1 T [[I, X], [0, I]] is block diagonal when T11 X - X T22 = -T12
        X = la.solve_sylvester(T[:n_u, :n_u], -T[n_u:, n_u:], -T[:n_u, n_u:])
    Sb = np.eye(n)
    Sb[:n_u, n_u:] = X
    Sb_inv = np.eye(n)
    Sb_inv[:n_u, n_u:] = -X
    return Z @ Sb, Sb_inv @ Z.T, int(n_u)


def hankel_singular_values(A, B, C) -> np.ndarray:
    """The Hankel singular values of a stable discrete system, descending (sqrt eig(P Q))."""
    P = la.solve_discrete_lyapunov(A, B @ B.T)
    Q = la.solve_discrete_lyapunov(A.T, C.T @ C)
    return la.svdvals(_sqrt_factor(Q).T @ _sqrt_factor(P))


def balance(A, B, C, D, rho_keep: float = RHO_KEEP) -> Balanced:
    """The plant ``(A, B, C, D)`` with its unstable part first and its stable part balanced."""
    A, B, C, D = (np.asarray(x, float) for x in (A, B, C, D))
    S, S_inv, n_u = split_unstable(A, rho_keep)
    At, Bt, Ct = S_inv @ A @ S, S_inv @ B, C @ S
    As, Bs, Cs = At[n_u:, n_u:], Bt[n_u:], Ct[:, n_u:]
    n = A.shape[0]
    if n - n_u == 0:
        return Balanced(At, Bt, Ct, D, S, S_inv, np.zeros(0), n_u)
    P = la.solve_discrete_lyapunov(As, Bs @ Bs.T)
    Q = la.solve_discrete_lyapunov(As.T, Cs.T @ Cs)
    Lc, Lo = _sqrt_factor(P), _sqrt_factor(Q)
    U, s, Vt = la.svd(Lo.T @ Lc)
    ok = s > s[0] * 1e-14 if s[0] > 0 else np.zeros_like(s, bool)
    k = int(np.count_nonzero(ok))            # states with a nonzero HSV (the rest is invisible)
    si = 1.0 / np.sqrt(s[:k])
    Tr = Lc @ Vt[:k].T * si[None, :]          # (ns, k)
    Tl = (si[:, None] * U[:, :k].T) @ Lo.T    # (k, ns)
    Ab = np.zeros((n_u + k, n_u + k))
    Ab[:n_u, :n_u] = At[:n_u, :n_u]
    Ab[n_u:, n_u:] = Tl @ As @ Tr
    Bb = np.vstack([Bt[:n_u], Tl @ Bs])
    Cb = np.hstack([Ct[:, :n_u], Cs @ Tr])
    V = S @ la.block_diag(np.eye(n_u), Tr)
    W = la.block_diag(np.eye(n_u), Tl) @ S_inv
    hsv = np.concatenate([s[:k], np.zeros(n - n_u - k)])
    return Balanced(Ab, Bb, Cb, D, V, W, hsv[:k], n_u)


def hinf_norm(A, B, C, D, points: int = 4096) -> float:
    """max over the unit circle of the largest singular value of ``C (zI - A)^-1 B + D``
    (a dense frequency grid, refined near each peak; for tests and bounds)."""
    n = A.shape[0]
    I = np.eye(n)

    def sv(w):
        return la.svdvals(C @ np.linalg.solve(np.exp(1j * w) * I - A, B) + D)[0]
    ws = np.linspace(0.0, np.pi, points)
    vals = np.array([sv(w) for w in ws])
    best = float(vals.max())
    for i in np.argsort(vals)[-5:]:
        lo, hi = ws[max(i - 1, 0)], ws[min(i + 1, points - 1)]
        for w in np.linspace(lo, hi, 201):
            best = max(best, float(sv(w)))
    return best
