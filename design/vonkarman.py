"""Von Kármán plate kinematics at the Gauss points: nonlinear forces and tangent stiffness.

Strains ``eps = Bm u + eps_theta(w)`` with ``eps_theta = 1/2 [w,x^2, w,y^2, 2 w,x w,y]`` and
curvature ``kappa = Bk w``. Resultants (a prestress ``N0, M0`` such as ``N_T dT + N_E V``
is subtracted)::

    N = A eps + B kappa - N0,   M = B eps + D kappa - M0

Internal forces from the virtual work ``int (d eps)^T N + (d kappa)^T M dA``:
``f_m = int Bm^T N`` and ``f_b = int Bk^T M + L_w^T N`` with ``L_w = d eps_theta / d w``.
The exact tangent follows. This is the full-order model's nonlinear core
(the paper's K1, K2, N1, N2 matrices, eqs. 38-43, evaluated without expansion).
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sp



def slope_operator(s: np.ndarray) -> np.ndarray:
    """``Theta(s)`` (..., 3, 2) with ``d eps_theta = Theta(s) d[w,x, w,y]``."""
    T = np.zeros(s.shape[:-1] + (3, 2))
    T[..., 0, 0] = s[..., 0]
    T[..., 1, 1] = s[..., 1]
    T[..., 2, 0] = s[..., 1]
    T[..., 2, 1] = s[..., 0]
    return T


def membrane_strain_theta(s: np.ndarray) -> np.ndarray:
    """``eps_theta`` (..., 3) from slopes ``s = [w,x, w,y]`` (..., 2)."""
    return np.stack([0.5 * s[..., 0] ** 2, 0.5 * s[..., 1] ** 2, s[..., 0] * s[..., 1]], axis=-1)


class FullOrderForces:
    """Internal force and tangent of the whole FE model, vectorised over elements.

    ``N0``/``M0`` (E, G, 3) are the prestress resultants per unit of each load parameter,
    passed in as ``loads = [(N0_k, M0_k), ...]``; :meth:`evaluate` takes the parameter
    values ``p`` (e.g. [dT amplitude, V_1, V_2]).
    """

    def __init__(self, model, loads):
        self.model = model
        mesh = model.mesh
        self.bd, self.md = mesh.bending_dofs(), mesh.membrane_dofs()
        self.loads = loads
        ref = model.ref
        self.w = ref.weight
        self.Bk, self.Bm, self.Gs = ref.Bk, ref.Bm, ref.G
        self.A, self.B, self.D = model.A_e, model.B_e, model.D_e
        n = mesh.ndof
        self.shape = (n, n)
        self.free = mesh.free
        # scatter maps onto the free DOFs, built once (the values change at every call)
        E = mesh.n_elements
        edofs = np.concatenate([self.bd, self.md], axis=1)            # (E, 24)
        gidx = np.full(n, -1); gidx[self.free] = np.arange(len(self.free))
        loc = gidx[edofs]                                             # (E, 24) free index or -1
        self._vec_ok = loc.ravel() >= 0
        self._vec_pos = loc.ravel()[self._vec_ok]
        r = np.broadcast_to(loc[:, :, None], (E, 24, 24)).ravel()
        c = np.broadcast_to(loc[:, None, :], (E, 24, 24)).ravel()
        self._mat_ok = (r >= 0) & (c >= 0)
        nf = len(self.free)
        key = r[self._mat_ok] * nf + c[self._mat_ok]
        ukey, self._mat_pos = np.unique(key, return_inverse=True)
        rows, cols = np.divmod(ukey, nf)
        self._indptr = np.searchsorted(rows, np.arange(nf + 1))
        self._indices = cols
        self._nf = nf
        self._cache = (None, None, None)
        # flattened Gauss-point operators: (G*3, 16), (G*2, 16), (G*3, 8)
        self._Bk2 = ref.Bk.reshape(-1, 16)
        self._Gs2 = ref.G.reshape(-1, 16)
        self._Bm2 = ref.Bm.reshape(-1, 8)

    def prestress(self, p):
        N0 = sum(pk * Nk for pk, (Nk, _) in zip(p, self.loads)) if len(self.loads) else 0.0
        M0 = sum(pk * Mk for pk, (_, Mk) in zip(p, self.loads)) if len(self.loads) else 0.0
        return N0, M0

    def evaluate(self, q_free: np.ndarray, p=(), tangent: bool = True):
        """Internal force (n_free,) and, if asked, the tangent (n_free x n_free, CSR).

        The last evaluation is cached, so a Newton loop asking for the force and then the
        tangent at the same point computes the Gauss-point fields once.
        """
        key = (q_free.tobytes(), np.asarray(p, float).tobytes())
        if self._cache[0] == key and (self._cache[2] is not None or not tangent):
            return self._cache[1], self._cache[2]
        full = self.model.mesh.expand(q_free)
        we, ue = full[self.bd], full[self.md]
        G = len(self.w)
        kap = (self._Bk2 @ we.T).T.reshape(-1, G, 3)                  # (E, G, 3)
        s = (self._Gs2 @ we.T).T.reshape(-1, G, 2)
        eps = (self._Bm2 @ ue.T).T.reshape(-1, G, 3) + membrane_strain_theta(s)
        N0, M0 = self.prestress(p)
        A, B, D = self.A[:, None], self.B[:, None], self.D[:, None]  # (E, 1, 3, 3)
        N = (A @ eps[..., None] + B @ kap[..., None])[..., 0] - N0
        M = (B @ eps[..., None] + D @ kap[..., None])[..., 0] - M0
        T = slope_operator(s)                                        # (E, G, 3, 2)
        Lw = T @ self.Gs[None]                                       # (E, G, 3, 16)
        w = self.w
        Nw, Mw = N * w[None, :, None], M * w[None, :, None]
        fb = Mw.reshape(len(N), -1) @ self._Bk2 + np.einsum("egia,egi->ea", Lw, Nw)
        fm = Nw.reshape(len(N), -1) @ self._Bm2
        fe = np.concatenate([fb, fm], axis=1).ravel()
        f = np.bincount(self._vec_pos, weights=fe[self._vec_ok], minlength=self._nf)
        if not tangent:
            self._cache = (key, f, None)
            return f, None
        # d eps/d[w_e, u_e] and d kappa/d[w_e, u_e] as (E, G, 3, 24)
        E = kap.shape[0]
        de = np.concatenate([Lw, np.broadcast_to(self.Bm, (E, G, 3, 8))], axis=-1)
        dk = np.concatenate([np.broadcast_to(self.Bk, (E, G, 3, 16)), np.zeros((E, G, 3, 8))], axis=-1)
        dN = A @ de + B @ dk
        dM = B @ de + D @ dk
        wde = (de * w[None, :, None, None]).reshape(E, G * 3, 24)
        wdk = (dk * w[None, :, None, None]).reshape(E, G * 3, 24)
        Ke = (wde.transpose(0, 2, 1) @ dN.reshape(E, G * 3, 24)
              + wdk.transpose(0, 2, 1) @ dM.reshape(E, G * 3, 24))
        # initial-stress part: L_w^T N varies with w through Theta(s)
        S = np.zeros((E, G, 2, 2))
        S[..., 0, 0] = N[..., 0]; S[..., 1, 1] = N[..., 1]; S[..., 0, 1] = S[..., 1, 0] = N[..., 2]
        SG = (S * w[None, :, None, None]) @ self.Gs[None]             # (E, G, 2, 16)
        Ke[:, :16, :16] += np.broadcast_to(self.Gs[None], SG.shape).reshape(E, G * 2, 16).transpose(0, 2, 1) \
            @ SG.reshape(E, G * 2, 16)
        data = np.bincount(self._mat_pos, weights=Ke.ravel()[self._mat_ok], minlength=len(self._indices))
        Kt = sp.csr_matrix((data, self._indices, self._indptr), shape=(self._nf, self._nf))
        self._cache = (key, f, Kt)
        return f, Kt
