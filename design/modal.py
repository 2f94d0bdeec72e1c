"""Reduced nonlinear modal equations (paper eq. 48) with exact quadratic and cubic stiffness.

The transverse displacement is a sum of linear modes, ``w = Phi_b q`` (mass-normalised,
``Phi^T M Phi = I``, q in sqrt(kg) m). In-plane inertia is neglected, so the in-plane
displacement is condensed *exactly* from membrane equilibrium::

    u = u_L q + sum_rs U_rs q_r q_s + sum_k u_k p_k

(``u_L`` the static in-plane part of the modes, ``U_rs`` the response to the von Kármán
strain of a mode pair, ``u_k`` that of a load case: unit heating or 1 V on a patch). The
virtual work ``int d kappa . M + d eps_theta . N`` with these fields gives the modal force

    F_r(q, p) = K_rs q_s + Q2_rst q_s q_t + C3_rstu q_s q_t q_u - b_kr p_k + Kg_krs p_k q_s

with the modal stiffnesses integrated at the element Gauss points (computed, not fitted).
The patch charge follows from the same electric enthalpy (Maxwell reciprocity)::

    Q_j = b_j . q - 1/2 q^T Kg_j q + Cs_jl V_l + S_jT dT,   Cs = diag(Cp) + S_VV

where ``S_kl = P_m,k^T K_mm^-1 P_m,l`` is the in-plane (quasi-static) interaction of load
cases. Units: SI, physical time; ``Q2`` in N/(kg^1.5 m^2) etc. so that ``F`` is in N/sqrt(kg).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse.linalg as spla

from . import linear, piston_theory
from .errors import BadInputError


class ReductionError(BadInputError):
    """A modal basis request cannot be met (names the request and the reason)."""


@dataclass
class ReducedModel:
    """Nonlinear modal model; see the module docstring for the equations."""

    labels: list                 # [m, n] of each basis mode
    omega: np.ndarray            # (n,) rad/s, short-circuit in-vacuo frequencies
    phi: np.ndarray              # (n_free, n) basis (bending + condensed in-plane part)
    K: np.ndarray                # (n, n) rad^2/s^2
    A: np.ndarray                # (n, n) slope matrix, multiply by lambda D110/a^3
    G: np.ndarray                # (n, n) velocity matrix, multiply by g_a rho h omega0
    Q2: np.ndarray               # (n, n, n), symmetric in the last two indices
    C3: np.ndarray               # (n, n, n, n), symmetric in the last three indices
    load_names: list             # names of the load parameters p ("thermal", patch names)
    b: np.ndarray                # (n_loads, n) modal load per unit p_k
    Kg: np.ndarray               # (n_loads, n, n) modal geometric stiffness per unit p_k
    S: np.ndarray                # (n_loads, n_loads) in-plane interaction of load cases
    Cp: np.ndarray               # (n_patches,) F, clamped capacitance of each patch
    patch_index: np.ndarray      # indices into the loads of the patches (voltages)
    thermal_index: int | None    # index of the thermal load, if any
    V_max: np.ndarray            # (n_patches,) V, full-scale voltage of each patch
    D110: float
    a: float
    h: float
    rho_h: float
    omega0: float
    response_row: np.ndarray = field(repr=False, default=None)   # (n,) w at (0.75a, 0.5b) per q
    w_peak: np.ndarray = field(repr=False, default=None)         # (n,) max |w| of each mode at the nodes, m
    b_width: float = 0.0                                         # panel width b, m
    sensor_rows: dict = field(repr=False, default_factory=dict)  # (x, y) -> (n,) w per q

    def w_row(self, x: float, y: float) -> np.ndarray:
        """(n,) transverse displacement at (x, y) per modal coordinate (registered points)."""
        return self.sensor_rows[(float(x), float(y))]

    @property
    def n(self) -> int:
        return len(self.omega)

    @property
    def n_patches(self) -> int:
        return len(self.patch_index)

    @property
    def patch_names(self) -> list:
        return [self.load_names[i] for i in self.patch_index]

    # --- forces -----------------------------------------------------------------------
    def _flat(self):
        """Flattened tensors for fast evaluation (built on first use, again if one is replaced)."""
        key = getattr(self, "_flat_key", None)
        if (getattr(self, "_flat_cache", None) is None or key is None or key[0] is not self.Q2
                or key[1] is not self.C3 or key[2] is not self.Kg):
            n = self.n
            self._flat_cache = (self.Q2.reshape(n, n * n), self.C3.reshape(n, n ** 3),
                                self.Q2.reshape(n * n, n), self.C3.reshape(n * n, n * n),
                                self.Kg.reshape(len(self.load_names), n * n))
            self._flat_key = (self.Q2, self.C3, self.Kg)
        return self._flat_cache

    def force(self, q: np.ndarray, p: np.ndarray) -> np.ndarray:
        """Structural modal force F(q, p) (N/sqrt(kg)), without aerodynamics."""
        _, _, Q2t, C3t, Kgf = self._flat()
        n = self.n
        # F_r = (K_rs + Q2_rst q_t + C3_rstu q_t q_u + Kg_krs p_k) q_s - b_kr p_k
        A = Q2t @ q + C3t @ np.multiply.outer(q, q).ravel()
        if len(p):
            A = A + p @ Kgf
        f = self.K @ q + A.reshape(n, n) @ q
        if len(p):
            f = f - p @ self.b
        return f

    def tangent(self, q: np.ndarray, p: np.ndarray) -> np.ndarray:
        """dF/dq (n, n)."""
        n = self.n
        _, _, Q2t, C3t, Kgf = self._flat()
        A = 2.0 * (Q2t @ q) + 3.0 * (C3t @ np.multiply.outer(q, q).ravel())
        if len(p):
            A = A + p @ Kgf
        return self.K + A.reshape(n, n)

    def dforce_dp(self, q: np.ndarray) -> np.ndarray:
        """dF/dp (n, n_loads)."""
        return (self.Kg @ q - self.b).T

    # --- electrical -------------------------------------------------------------------
    @property
    def Cs(self) -> np.ndarray:
        """Capacitance matrix at fixed modal coordinates (F): diag(Cp) + S_VV."""
        i = self.patch_index
        return np.diag(self.Cp) + self.S[np.ix_(i, i)]

    def mechanical_charge(self, q: np.ndarray, dT: float = 0.0) -> np.ndarray:
        """Charge (C) on each patch at zero voltage: b_j.q - 1/2 q^T Kg_j q + S_jT dT."""
        i = self.patch_index
        Qm = (self.b[i] - 0.5 * (self.Kg[i] @ q)) @ q
        if self.thermal_index is not None and dT:
            Qm = Qm + self.S[i, self.thermal_index] * dT
        return Qm

    def voltage(self, q: np.ndarray, Q: np.ndarray, dT: float = 0.0) -> np.ndarray:
        """Patch voltages (V) for charges Q (C): Cs^-1 (Q - Q_mech(q))."""
        return np.linalg.solve(self.Cs, Q - self.mechanical_charge(q, dT))

    def dvoltage_dq(self, q: np.ndarray) -> np.ndarray:
        """dV/dq (n_patches, n)."""
        i = self.patch_index
        dQm = self.b[i] - self.Kg[i] @ q
        return -np.linalg.solve(self.Cs, dQm)

    def params(self, dT: float, V: np.ndarray) -> np.ndarray:
        """Load-parameter vector p from a temperature amplitude and the patch voltages."""
        p = np.zeros(len(self.load_names))
        if self.thermal_index is not None:
            p[self.thermal_index] = dT
        p[self.patch_index] = V
        return p

    # --- aeroelastic linear part ------------------------------------------------------
    def aero(self, dT: float = 0.0) -> linear.ModalAero:
        """Linear aeroelastic matrices of this basis (short circuit) at temperature dT."""
        K = self.K.copy()
        if self.thermal_index is not None and dT:
            K = K + dT * self.Kg[self.thermal_index]
        return linear.ModalAero(K, self.A, self.G, self.D110, self.a, self.rho_h, self.omega0)

    def aero_coefficients(self, lam: float, mu_over_mach: float):
        """(stiffness multiplier of A, damping multiplier of G) at lambda, mu/M."""
        return (piston_theory.stiffness_coefficient(lam, self.D110, self.a),
                piston_theory.damping_coefficient(lam, mu_over_mach, self.rho_h, self.omega0))


# --- construction ------------------------------------------------------------------------

def _gauss_fields(model, X):
    """kappa, slopes, membrane strain (E, G, 3|2|3, k) of free-DOF vectors X (n_free, k)."""
    mesh, ref = model.mesh, model.ref
    full = mesh.expand(X)
    we, ue = full[mesh.bending_dofs()], full[mesh.membrane_dofs()]
    kap = np.einsum("gia,eak->egik", ref.Bk, we)
    s = np.einsum("gia,eak->egik", ref.G, we)
    em = np.einsum("gia,eak->egik", ref.Bm, ue)
    return kap, s, em


def _pair_strain(s: np.ndarray) -> np.ndarray:
    """e_rs (E, G, 3, n, n): eps_theta = 1/2 sum_rs q_r q_s e_rs."""
    sx, sy = s[:, :, 0], s[:, :, 1]
    e = np.empty(s.shape[:2] + (3, s.shape[-1], s.shape[-1]))
    e[:, :, 0] = sx[..., :, None] * sx[..., None, :]
    e[:, :, 1] = sy[..., :, None] * sy[..., None, :]
    e[:, :, 2] = sx[..., :, None] * sy[..., None, :] + sy[..., :, None] * sx[..., None, :]
    return e


def _symmetrize(T: np.ndarray, axes: tuple) -> np.ndarray:
    """Average of T over all permutations of the given trailing axes."""
    from itertools import permutations
    base = list(range(T.ndim))
    acc = np.zeros_like(T)
    perms = list(permutations(axes))
    for p in perms:
        order = base.copy()
        for src, dst in zip(axes, p):
            order[src] = dst
        acc += np.transpose(T, order)
    return acc / len(perms)


def _load_terms(model, lu, mfree, kap, e, load_cases: list) -> tuple:
    """``(b, Kg, S)`` of the load cases (modal load, geometric stiffness per unit load, in-plane
    interaction) on the basis whose curvatures ``kap`` and pair strains ``e`` are given;
    ``lu`` factors the in-plane stiffness on the free in-plane DOFs ``mfree``."""
    mesh, A_e, B_e, w = model.mesh, model.A_e, model.B_e, model.ref.weight
    n = kap.shape[-1]
    nl = len(load_cases)
    b = np.zeros((nl, n)); Kg = np.zeros((nl, n, n)); Pm = np.zeros((len(mfree), nl))
    for k, lc in enumerate(load_cases):
        Pm[:, k] = lc.P[mfree]
    Uk = np.zeros((len(mesh.free), nl))
    Uk[mfree] = lu.solve(Pm) if nl else Uk[mfree]
    S = Pm.T @ Uk[mfree] if nl else np.zeros((0, 0))
    if nl:
        emk = _gauss_fields(model, Uk)[2]                                  # (E,G,3,nl)
        for k, lc in enumerate(load_cases):
            N0 = np.einsum("eij,egj->egi", A_e, emk[..., k]) - lc.N
            M0 = np.einsum("eji,egj->egi", B_e, emk[..., k]) - lc.M
            b[k] = -np.einsum("g,egir,egi->r", w, kap, M0)
            Kg[k] = np.einsum("g,egirs,egi->rs", w, e, N0)

    return b, Kg, S


def with_load_cases(model, rom: ReducedModel, load_cases: list) -> ReducedModel:
    """``rom`` with the load cases ``load_cases`` instead of its own: the load terms of
    :func:`reduce` on the same basis, its modal, aerodynamic, quadratic and cubic terms kept
    (they do not depend on the loads), so the result is :func:`reduce`'s."""
    import dataclasses
    Phi = rom.phi
    mfree = np.flatnonzero(~model.bending_mask)
    lu = spla.splu(model.K[mfree][:, mfree].tocsc())
    kap, s, _ = _gauss_fields(model, Phi)
    b, Kg, S = _load_terms(model, lu, mfree, kap, _pair_strain(s), load_cases)
    patch_index = np.array([k for k, lc in enumerate(load_cases) if lc.unit == "V"], dtype=int)
    cp = {p.name: p for p in model.patches}
    return dataclasses.replace(
        rom, load_names=[lc.name for lc in load_cases], b=b, Kg=0.5 * (Kg + Kg.transpose(0, 2, 1)), S=S,
        Cp=np.array([cp[load_cases[k].name].Cp for k in patch_index]), patch_index=patch_index,
        thermal_index=next((k for k, lc in enumerate(load_cases) if lc.unit == "K"), None),
        V_max=np.array([cp[load_cases[k].name].V_max for k in patch_index]), sensor_rows=dict(rom.sensor_rows))


def reduce(model, modes: linear.Modes, select, load_cases: list) -> ReducedModel:
    """Build the reduced model on the modes ``select`` (indices into ``modes``)."""
    mesh, ref = model.mesh, model.ref
    select = list(select)
    Phi = modes.phi[:, select]
    n = Phi.shape[1]
    bm = model.bending_mask
    mfree = np.flatnonzero(~bm)
    Kmm = model.K[mfree][:, mfree].tocsc()
    lu = spla.splu(Kmm)
    A_e, B_e = model.A_e, model.B_e
    w = ref.weight

    kap, s, em = _gauss_fields(model, Phi)
    NL = np.einsum("eij,egjk->egik", A_e, em) + np.einsum("eij,egjk->egik", B_e, kap)
    e = _pair_strain(s)                                                    # (E,G,3,n,n)

    # in-plane response to each mode pair: Kmm U_rs = -1/2 int Bm^T A e_rs
    rhs_e = -0.5 * np.einsum("g,gia,eij,egjrs->ears", w, ref.Bm, A_e, e, optimize=True)
    md = mesh.membrane_dofs()
    full_rhs = np.zeros((mesh.ndof, n * n))
    np.add.at(full_rhs, md.ravel(), rhs_e.reshape(-1, n * n))
    rhs = full_rhs[mesh.free][mfree]
    U = np.zeros((len(mesh.free), n * n))
    U[mfree] = lu.solve(rhs)
    emU = _gauss_fields(model, U)[2].reshape(e.shape)                     # (E,G,3,n,n)
    ehalf = emU + 0.5 * e
    NQ = np.einsum("eij,egjrs->egirs", A_e, ehalf, optimize=True)
    MQ = np.einsum("eji,egjrs->egirs", B_e, ehalf, optimize=True)

    Q2 = (np.einsum("g,egir,egist->rst", w, kap, MQ, optimize=True)
          + np.einsum("g,egirs,egit->rst", w, e, NL, optimize=True))
    P = e.shape[0] * e.shape[1]
    ew = (e * w[None, :, None, None, None]).transpose(3, 4, 0, 1, 2).reshape(n * n, P * 3)
    C3 = (ew @ NQ.reshape(P * 3, n * n)).reshape(n, n, n, n)         # int e_rs . N_Q,tu

    b, Kg, S = _load_terms(model, lu, mfree, kap, e, load_cases)
    patch_index = np.array([k for k, lc in enumerate(load_cases) if lc.unit == "V"], dtype=int)
    thermal_index = next((k for k, lc in enumerate(load_cases) if lc.unit == "K"), None)
    Kr = Phi.T @ (model.K @ Phi)
    row = model.w_operator(0.75 * mesh.a, 0.5 * mesh.b) @ Phi
    wdofs = np.flatnonzero(np.isin(mesh.free, 4 * np.arange(mesh.n_nodes)))
    w_peak = np.abs(Phi[wdofs]).max(axis=0)
    cp = {p.name: p for p in model.patches}
    return ReducedModel(
        labels=[modes.labels[i] for i in select], omega=modes.omega[select], phi=Phi,
        K=0.5 * (Kr + Kr.T), A=Phi.T @ (model.A_aero @ Phi), G=Phi.T @ (model.G_aero @ Phi),
        Q2=_symmetrize(Q2, (1, 2)), C3=_symmetrize(C3, (1, 2, 3)),
        load_names=[lc.name for lc in load_cases], b=b, Kg=0.5 * (Kg + Kg.transpose(0, 2, 1)), S=S,
        Cp=np.array([cp[load_cases[k].name].Cp for k in patch_index]),
        patch_index=patch_index, thermal_index=thermal_index,
        V_max=np.array([cp[load_cases[k].name].V_max for k in patch_index]),
        D110=model.D110, a=mesh.a, h=model.h, rho_h=model.rho_h, omega0=model.omega0,
        response_row=row, w_peak=w_peak, b_width=mesh.b,
        sensor_rows={(0.75 * mesh.a, 0.5 * mesh.b): row},
    )


def add_sensor_rows(rom: ReducedModel, model, points) -> None:
    """Register w(x, y) rows of the basis for sensor points (x, y) in metres."""
    for x, y in points:
        rom.sensor_rows[(float(x), float(y))] = model.w_operator(x, y) @ rom.phi


# --- basis selection -----------------------------------------------------------------------

def paper_basis(modes: linear.Modes, n_flow: int = 6, cluster_rtol: float = 0.05,
                cluster_projection: float = 0.2) -> list:
    """The paper's basis: for m = 1..n_flow, the mode most like sin(m pi x/a) sin(pi y/b).

    On an anisotropic or patched panel the modes mix several sine pairs, so a mode is chosen
    by its largest projection on the target pair (each mode used once), not by its label.
    On a square isotropic or specially orthotropic panel (m, 1) and (1, m) are degenerate or
    nearly so and the eigensolver returns an arbitrary mix of each pair: then the whole
    cluster is taken (every mode within ``cluster_rtol`` in frequency of the chosen one that
    still projects on the target by at least ``cluster_projection``), so the basis spans the
    pure sine shape whatever mix the solver returned. The indices are in ascending order.
    """
    c = np.abs(modes.projection)
    if n_flow > c.shape[1]:
        raise ReductionError(f"reduction.modes: at most {c.shape[1]} flow-direction modes can be identified")
    idx = []
    for m in range(n_flow):
        score = c[:, m, 0].copy()
        score[idx] = -1.0
        best = int(np.argmax(score))
        if score[best] < 0.3:
            raise ReductionError(f"reduction.modes: no computed mode resembles ({m + 1}, 1) "
                                 f"(best projection {score[best]:.2f}); compute more modes or list the basis")
        idx.append(best)
        near = np.abs(modes.omega - modes.omega[best]) <= cluster_rtol * modes.omega[best]
        idx.extend(int(i) for i in np.flatnonzero(near & (c[:, m, 0] >= cluster_projection)) if i not in idx)
    return sorted(idx)


def _converged(aero, tol: float, full_lambda: float, full_lambda_damped: float | None, mu_over_mach: float) -> bool:
    """Whether a candidate basis places the undamped flutter boundary (and, given
    ``full_lambda_damped``, the damped one) within ``tol`` of the full model's."""
    try:
        lam = linear.flutter_boundary(aero).lambda_cr
    except linear.AnalysisError:
        return False
    if abs(lam - full_lambda) > tol * full_lambda:
        return False
    if not full_lambda_damped:
        return True
    lam_d = linear.flutter_boundary(aero, mu_over_mach).lambda_cr_damped
    return lam_d is not None and abs(lam_d - full_lambda_damped) <= tol * full_lambda_damped


def select_basis(model, modes: linear.Modes, spec="auto", KG=None, tol: float = 0.01, full_lambda: float | None = None,
                 min_modes: int = 2, full_lambda_damped: float | None = None, mu_over_mach: float = 0.0):
    """Resolve a basis request: ``"auto"`` (``None`` too), ``"paper"``, an integer N (the N lowest modes),
    or a list of [m, n] labels / mode indices.

    ``"auto"`` takes modes in ascending frequency (at least ``min_modes``) until the reduced
    model's undamped flutter boundary is within ``tol`` of ``full_lambda`` (the 40-mode one)
    and, given ``full_lambda_damped`` (the full model's boundary with ``mu_over_mach``), its
    boundary with aerodynamic damping too (the one the nonlinear plant sees).
    """
    if spec == "paper":
        return paper_basis(modes)
    if isinstance(spec, int) and not isinstance(spec, bool):
        if not 1 <= spec <= len(modes.omega):
            raise ReductionError(f"reduction.modes: {spec} modes requested, 1..{len(modes.omega)} available "
                                 "(raise reduction.n_modes)")
        return list(range(spec))
    if spec in (None, "auto"):
        if full_lambda is None:
            raise ReductionError("reduction.modes = 'auto' needs the full model's flutter boundary")
        for k in range(max(2, min_modes), len(modes.omega) + 1):
            if _converged(linear.ModalAero.project(model, modes.phi[:, :k], KG), tol, full_lambda,
                          full_lambda_damped, mu_over_mach):
                return list(range(k))
        what = f"lambda_cr within {tol:.0%} of {full_lambda:.4g}"
        if full_lambda_damped:
            what += f" (and {full_lambda_damped:.4g} with aerodynamic damping)"
        raise ReductionError(f"reduction.modes = 'auto': no basis of up to {len(modes.omega)} modes reaches {what}")
    idx = []
    for item in spec:
        if isinstance(item, int):
            if not 0 <= item < len(modes.omega):
                raise ReductionError(f"reduction.modes: index {item} outside 0..{len(modes.omega) - 1}")
            idx.append(item)
        else:
            lab = [int(v) for v in item]
            hit = [i for i, l in enumerate(modes.labels) if l == lab]
            if not hit:
                raise ReductionError(f"reduction.modes: no mode labelled {lab} among the "
                                     f"{len(modes.labels)} lowest modes")
            idx.append(hit[0])
    if len(set(idx)) != len(idx):
        raise ReductionError("reduction.modes: a mode is listed twice")
    return idx
