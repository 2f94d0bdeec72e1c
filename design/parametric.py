"""A perturbed panel's reduced model without a rebuild: exact in the host laminate's ABD.

Every element section is the host laminate plus, on patch elements, a PZT layer
(:func:`laminate.section`: the reference plane is the host mid-plane, so the two add).
Every finite-element quantity is linear in the section arrays, so the FE model of a
perturbed host is *exactly* affine in 25 numbers of the host laminate: ``A``, ``B``, ``D``
(6 each, symmetric 3x3), the thermal resultants ``N_T``, ``M_T`` (3 each, per kelvin) and
the mass per area ``rho h``. Moduli scale, density scale and ply-angle offsets enter only
through these numbers, computed by CLPT per sample (exact: no fit in the angles).

What is not affine is the static condensation of the in-plane field (``K_mm^-1``: the
modes' in-plane part, the response to mode pairs and to the load cases). It is solved by
Galerkin on a fixed in-plane basis ``V``: the nominal in-plane fields (the modes' static
in-plane part, the response to every mode pair and to every load case), orthonormalised.
At the nominal point ``V`` contains the exact responses, so the nominal reduced model is
reproduced to round-off; off nominal the condensed energies are Galerkin bounds with an
error quadratic in the part of the perturbed in-plane response outside ``V``.

The transverse shapes are the design's nominal ones (as :mod:`galerkin`): the reduced
matrices are built in the nominal modal coordinates ``q`` and the ``n x n`` Ritz problem
``K_r T = M_r T Omega^2`` gives the perturbed modes; every tensor is transformed by ``T``.
A sample then costs CLPT, a few ``n^2 .. n^4`` contractions and an ``m x m`` Cholesky
(``m`` about ``n (n+1)/2 + n``), no FE assembly and no eigensolve of the panel.
Accuracy against a full rebuild: ``docs/explanation/parametric-plant.md``.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import scipy.linalg as la
import scipy.sparse.linalg as spla

from . import linear, loads, modal, simulate, thermal
from .errors import AnalysisFailedError
from .laminate import reference_bending_stiffness, section

_SYM = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)]   # the 6 entries of a symmetric 3x3


class ParametricError(AnalysisFailedError):
    """The parametric model cannot represent this perturbed structure (names why)."""


def host_features(laminate) -> dict:
    """The host section's affine coordinates: ``A``, ``B``, ``D`` (6,) symmetric entries in
    :data:`_SYM` order (N/m, N, N m), ``NT`` (3,) N/m/K, ``MT`` (3,) N/K, ``rho_h`` kg/m^2."""
    s = section(laminate.material, laminate.angles_deg, laminate.ply_thickness)
    sym = lambda X: np.array([X[i, j] for i, j in _SYM])  # noqa: E731
    return {"A": sym(s.A), "B": sym(s.B), "D": sym(s.D), "NT": np.asarray(s.N_T, float),
            "MT": np.asarray(s.M_T, float), "rho_h": float(s.rho_h)}


def _pairs(n: int):
    """Index arrays of the pairs r <= s and the (n, n) -> pair map."""
    r, s = np.triu_indices(n)
    full = np.empty((n, n), dtype=int)
    full[r, s] = np.arange(len(r)); full[s, r] = np.arange(len(r))
    return r, s, full


def _sym_blocks(X: np.ndarray, Y: np.ndarray, w: np.ndarray) -> np.ndarray:
    """(6, a, b): ``int X^T S Y`` for the unit symmetric 3x3 ``S`` of each :data:`_SYM` entry.

    ``X`` (P, 3, a), ``Y`` (P, 3, b) fields at the P Gauss points, ``w`` (P,) weights."""
    Yw = Y * w[:, None, None]
    out = []
    for i, j in _SYM:
        blk = X[:, i, :].T @ Yw[:, j, :]
        if i != j:
            blk = blk + X[:, j, :].T @ Yw[:, i, :]
        out.append(blk)
    return np.array(out)


def _sym_of(M: np.ndarray) -> np.ndarray:
    return np.array([M[i, j] for i, j in _SYM])


def _embed(X: np.ndarray, idx: np.ndarray, n: int) -> np.ndarray:
    out = np.zeros((n, X.shape[1])); out[idx] = X
    return out


def _inplane_force(model, N: np.ndarray, mfree: np.ndarray) -> np.ndarray:
    """``int Bm^T N`` (len(mfree), k) on the free in-plane DOFs of resultant fields N (E, G, 3, k)."""
    mesh, ref = model.mesh, model.ref
    k = N.shape[-1]
    fe = np.einsum("g,gia,egik->eak", ref.weight, ref.Bm, N, optimize=True)
    full = np.zeros((mesh.ndof, k))
    np.add.at(full, mesh.membrane_dofs().ravel(), fe.reshape(-1, k))
    return full[mesh.free][mfree]


@dataclass
class _Affine:
    """A quantity ``host . blocks + const`` (blocks (k, ...), host coefficients (k,))."""

    blocks: np.ndarray
    const: np.ndarray

    def at(self, c: np.ndarray) -> np.ndarray:
        return np.tensordot(c, self.blocks, axes=1) + self.const


class ParametricPlant:
    """The reduced model of the nominal setup's panel with another host laminate
    (moduli, density, ply angles), on the nominal transverse shapes; see the module docstring."""

    def __init__(self, setup: simulate.ReducedSetup):
        model, rom = setup.model, setup.rom
        self.setup, self.model, self.rom0 = setup, model, rom
        mesh, ref = model.mesh, model.ref
        bm = model.bending_mask
        n = rom.n
        self.n = n
        pr, ps, self._pair_of = _pairs(n)
        self._pr, self._ps = pr, ps
        E, G = mesh.n_elements, len(ref.weight)
        w = np.broadcast_to(ref.weight, (E, G)).reshape(-1)
        lam = setup.case.laminate
        host = section(lam.material, lam.angles_deg, lam.ply_thickness)
        self._h0 = host_features(lam)

        # nominal in-plane fields: modes' static part, mode-pair and load-case responses (exact)
        phi = rom.phi
        mfree = np.flatnonzero(~bm)
        lu = spla.splu(model.K[mfree][:, mfree].tocsc())
        kap, s, _ = modal._gauss_fields(model, phi)
        e = modal._pair_strain(s)[..., pr, ps]                          # (E,G,3,np)
        rhs_e = -0.5 * np.einsum("g,gia,eij,egjp->eap", ref.weight, ref.Bm, model.A_e, e, optimize=True)
        full_rhs = np.zeros((mesh.ndof, len(pr)))
        np.add.at(full_rhs, mesh.membrane_dofs().ravel(), rhs_e.reshape(-1, len(pr)))
        self.load_cases = loads.load_cases(model, setup.distribution)
        Pm = np.array([lc.P[mfree] for lc in self.load_cases]).T.reshape(len(mfree), -1)
        uL, uk = phi[mfree], (lu.solve(Pm) if Pm.size else Pm)
        # first-order sensitivities of the linear in-plane fields (the modes' static part and
        # the load responses, which set the frequencies, the flutter boundary and the thermal
        # geometric stiffness) to the host A and B entries and to N_T: d u = K_mm^-1 (d f - d K_mm u)
        emL = modal._gauss_fields(model, _embed(uL, mfree, len(bm)))[2]
        emk = modal._gauss_fields(model, _embed(uk, mfree, len(bm)))[2]
        sens = []
        for i, j in _SYM:
            S = np.zeros((3, 3)); S[i, j] = S[j, i] = 1.0
            sens.append(-_inplane_force(model, np.einsum("ij,egjk->egik", S, emL), mfree))   # d A on u_L
            sens.append(-_inplane_force(model, np.einsum("ij,egjk->egik", S, kap), mfree))  # d B on u_L
            if uk.size:
                sens.append(-_inplane_force(model, np.einsum("ij,egjk->egik", S, emk), mfree))
        if setup.distribution != "none":
            shape = thermal.shape_at_gauss(model, setup.distribution)
            Nt = np.zeros(shape.shape + (3, 3))
            for i in range(3):
                Nt[..., i, i] = shape
            sens.append(_inplane_force(model, Nt, mfree))
        cols = np.hstack([uL, lu.solve(full_rhs[mesh.free][mfree]), uk, lu.solve(np.hstack(sens))])
        cols = cols[:, np.linalg.norm(cols, axis=0) > 0]
        Uc, sv, _ = la.svd(cols / np.linalg.norm(cols, axis=0), full_matrices=False)
        Vm = Uc[:, sv > 1e-10 * sv[0]]
        V = np.zeros((len(bm), Vm.shape[1])); V[mfree] = Vm
        self.V, self.m = Vm, Vm.shape[1]
        emV = modal._gauss_fields(model, V)[2]                          # (E,G,3,m)

        P_ = E * G
        kapf, ef, emf = (x.reshape(P_, 3, -1) for x in (kap, e, emV))
        fields = {"kap": kapf, "e": ef, "emV": emf}

        # per section: host (all elements) and the constant patch parts (patch elements)
        dA, dB, dD = model.A_e - host.A, model.B_e - host.B, model.D_e - host.D
        dNT, dMT = model.NT_e - host.N_T, model.MT_e - host.M_T
        rows = np.concatenate([dA.reshape(E, -1), dB.reshape(E, -1), dD.reshape(E, -1)], axis=1)
        uniq, inv = np.unique(rows, axis=0, return_inverse=True)
        dgroups = [np.flatnonzero(inv.ravel() == g) for g, u in enumerate(uniq) if np.abs(u).max() > 0]

        def affine(xa: str, yb: str, which: str) -> _Affine:
            X, Y = fields[xa], fields[yb]
            blocks = _sym_blocks(X, Y, w)
            const = np.zeros(blocks.shape[1:])
            arr = {"A": dA, "B": dB, "D": dD}[which]
            for ids in dgroups:
                p = (ids[:, None] * G + np.arange(G)[None]).ravel()
                const += np.tensordot(_sym_of(arr[ids[0]]), _sym_blocks(X[p], Y[p], w[p]), axes=1)
            return _Affine(blocks, const)

        self.Kww = affine("kap", "kap", "D")        # W^T K_bb W
        self.Kwy = affine("kap", "emV", "B")        # W^T K_bm V
        self.Kyy = affine("emV", "emV", "A")        # V^T K_mm V
        self.Hy = affine("emV", "e", "A")           # int (Bm V)^T A e_rs
        self.Ew = affine("e", "kap", "B")           # int e_rs^T B kappa_t
        self.Eq = affine("e", "e", "A")             # int e_rs^T A e_tu

        self._loads = self._load_operators(model, setup, w, dNT, dMT, emf, ef, kapf, E, G, P_, len(pr), n)

        self._mass_and_shapes(mesh, ref, model, host, phi, w, P_, G, bm)
        self._mfree = mfree

    def _load_operators(self, model, setup, w, dNT, dMT, emf, ef, kapf, E, G, P_, npair, n) -> list:
        """Per load case: its resultant fields' operators, host-affine (thermal, unit "K") or
        constant (patches, unit "V")."""
        out = []
        for lc in self.load_cases:
            if lc.unit == "K":
                shape = thermal.shape_at_gauss(model, setup.distribution).reshape(-1)
                ws = w * shape
                host_n = lambda X, ws=ws: np.einsum("p,pia->ia", ws, X)    # noqa: E731  (3, a)
                Nc = (dNT[:, None, :] * shape.reshape(E, G)[..., None]).reshape(P_, 3)
                Mc = (dMT[:, None, :] * shape.reshape(E, G)[..., None]).reshape(P_, 3)
                out.append(("K", _Affine(host_n(emf), np.einsum("p,pi,pia->a", w, Nc, emf)),
                                    _Affine(host_n(ef), np.einsum("p,pi,pia->a", w, Nc, ef)),
                                    _Affine(host_n(kapf), np.einsum("p,pi,pia->a", w, Mc, kapf))))
            else:
                N, M = lc.N.reshape(P_, 3), lc.M.reshape(P_, 3)
                z = lambda a: _Affine(np.zeros((3, a)), None)   # noqa: E731
                py, ne, pw = (np.einsum("p,pi,pia->a", w, N, emf), np.einsum("p,pi,pia->a", w, N, ef),
                              np.einsum("p,pi,pia->a", w, M, kapf))
                out.append(("V", _Affine(z(self.m).blocks, py), _Affine(z(npair).blocks, ne),
                                    _Affine(z(n).blocks, pw)))
        return out

    def _mass_and_shapes(self, mesh, ref, model, host, phi, w, P_, G, bm) -> None:
        """The mass operators (host part scaled by rho_h, the patches' constant) and the nominal
        shapes' sine content, w Gram matrix and nodal values."""
        # mass: host rho_h times int w_r w_s, plus the patches' layers
        wq = np.einsum("ga,eam->egm", ref.N, mesh.expand(phi)[mesh.bending_dofs()]).reshape(P_, -1)
        drho = np.repeat(model.rho_h_e - host.rho_h, G)
        self._Mw_host = wq.T @ (wq * w[:, None])
        self._Mw_const = wq.T @ (wq * (w * drho)[:, None])
        # sine content of the nominal shapes (linear in the shapes) and their w Gram matrix
        xy = mesh.gauss_xy(ref.xi, ref.eta)
        kk = np.arange(1, 11)
        sx = np.sin(np.pi * kk[:, None, None] * xy[None, ..., 0] / mesh.a).reshape(len(kk), -1)
        sy = np.sin(np.pi * kk[:, None, None] * xy[None, ..., 1] / mesh.b).reshape(len(kk), -1)
        area = mesh.a * mesh.b
        self._sine = np.einsum("p,mp,np,pj->jmn", w, sx, sy, wq, optimize=True) * 4.0 / area
        self._gram = self._Mw_host * 4.0 / area
        wdofs = np.flatnonzero(np.isin(mesh.free, 4 * np.arange(mesh.n_nodes)))
        self._phi_w, self._wdofs = phi[bm], wdofs
        self._phi_nodes = phi[wdofs]

    # ------------------------------------------------------------------------------------
    def reduced(self, laminate) -> tuple[modal.ReducedModel, np.ndarray]:
        """The reduced model with host ``laminate`` (a :class:`design.case.Laminate`, same
        plies count and thickness as the nominal) and the Ritz transform ``T`` (n, n) from
        the nominal modal coordinates."""
        lam0 = self.setup.case.laminate
        if len(laminate.angles_deg) != len(lam0.angles_deg) or laminate.ply_thickness != lam0.ply_thickness:
            raise ParametricError("laminate: the parametric plant keeps the nominal ply count and thickness "
                                  "(rebuild for another stacking)")
        f = host_features(laminate)
        n, m = self.n, self.m
        pr, pair = self._pr, self._pair_of
        Kww, Kwy, Kyy = self.Kww.at(f["D"]), self.Kwy.at(f["B"]), self.Kyy.at(f["A"])
        Hy, Ew, Eq = self.Hy.at(f["A"]), self.Ew.at(f["B"]), self.Eq.at(f["A"])
        Py, Ne, Pw = [], [], []
        for unit, py, ne, pw in self._loads:
            Py.append(py.at(f["NT"]) if unit == "K" else py.const)
            Ne.append(ne.at(f["NT"]) if unit == "K" else ne.const)
            Pw.append(pw.at(f["MT"]) if unit == "K" else pw.const)
        nl = len(Py)
        Py = np.array(Py).T.reshape(m, nl); Ne = np.array(Ne).reshape(nl, len(pr)); Pw = np.array(Pw).reshape(nl, n)
        try:
            cf = la.cho_factor(0.5 * (Kyy + Kyy.T))
        except la.LinAlgError:
            raise ParametricError("the perturbed membrane stiffness is not positive definite") from None
        Y = la.cho_solve(cf, np.hstack([-Kwy.T, -0.5 * Hy, Py]))
        yL, yU, yk = Y[:, :n], Y[:, n:n + len(pr)], Y[:, n + len(pr):]
        Kr = Kww + Kwy @ yL
        Mr = f["rho_h"] * self._Mw_host + self._Mw_const
        Q2a = (Kwy @ yU + 0.5 * Ew.T)[:, pair]                              # (r, s, t): kappa_r . M_Q,st
        Q2b = (Hy.T @ yL + Ew)[pair]                                        # (r, s, t): e_rs . N_L,t
        C3p = Hy.T @ yU + 0.5 * Eq                                          # pairs x pairs
        C3 = C3p[pair][:, :, pair]
        b = Pw - (Kwy @ yk).T
        Kg = (Hy.T @ yk).T - Ne
        S = Py.T @ yk

        try:
            vals, T = la.eigh(0.5 * (Kr + Kr.T), 0.5 * (Mr + Mr.T))
        except la.LinAlgError as e:
            raise ParametricError(f"the nominal shapes are not independent under the perturbed mass ({e})") from None
        if np.any(vals <= 0):
            raise ParametricError("the perturbed panel has no positive stiffness in some mode: "
                                  f"lowest omega^2 = {vals[0]:.4g} rad^2/s^2")
        # the sign convention of linear._finish: the largest |phi| entry positive
        phi = np.zeros((len(self.model.bending_mask), n))
        phi[self.model.bending_mask] = self._phi_w @ T
        phi[self._mfree] = self.V @ (yL @ T)
        big = np.argmax(np.abs(phi), axis=0)
        sgn = np.sign(phi[big, np.arange(n)])
        T = T * sgn; phi = phi * sgn
        c = np.einsum("jmn,ja->amn", self._sine, T) / np.sqrt(np.einsum("ia,ij,ja->a", T, self._gram, T))[:, None, None]

        Q2 = np.einsum("rst,ra,sb,tc->abc", Q2a + Q2b, T, T, T, optimize=True)
        C3 = np.einsum("rstu,ra,sb,tc,ud->abcd", C3, T, T, T, T, optimize=True)
        Kt = T.T @ Kr @ T
        Kg = np.einsum("krs,ra,sb->kab", Kg[:, pair], T, T)
        rom0 = self.rom0
        ply = laminate.material
        D110 = reference_bending_stiffness(ply, len(laminate.angles_deg), laminate.ply_thickness)
        rho_h = ply.rho * laminate.thickness
        rows = {k: v @ T for k, v in rom0.sensor_rows.items()}
        rom = dataclasses.replace(
            rom0, labels=linear.labels_from_projection(c), omega=np.sqrt(vals), phi=phi,
            K=0.5 * (Kt + Kt.T), A=T.T @ rom0.A @ T, G=T.T @ rom0.G @ T,
            Q2=modal._symmetrize(Q2, (1, 2)), C3=modal._symmetrize(C3, (1, 2, 3)),
            b=b @ T, Kg=0.5 * (Kg + Kg.transpose(0, 2, 1)), S=S, Cp=rom0.Cp.copy(),
            D110=D110, rho_h=rho_h, omega0=float(np.sqrt(D110 / (rho_h * self.model.mesh.a ** 4))),
            response_row=rom0.response_row @ T, w_peak=np.abs(self._phi_nodes @ T).max(axis=0),
            sensor_rows=rows)
        return rom, T

    def setup_of(self, case) -> simulate.ReducedSetup:
        """The perturbed reduced setup of ``case`` (the nominal case with another host
        laminate; :func:`harness.operating_point._thermal_case` already applied), no boundaries.
        ``model`` and ``modes`` are the nominal ones (mesh and operators; not the perturbed FE model)."""
        rom, _ = self.reduced(case.laminate)
        s = self.setup
        return simulate.ReducedSetup(case, s.model, None, rom, list(range(rom.n)), float("nan"), float("nan"),
                                     None, s.dT, s.distribution)
