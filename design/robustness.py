"""The tolerance plants an active law is designed and checked against, in the fixed modal coordinates.

The campaign spec (``harness/campaign/spec.py``) perturbs the structure (every ply modulus by one
factor E, the density rho, each ply angle) and the electrics (patch capacitance, shunt R and L),
and the sensor path (noise, one extra sample of delay, dropout). What of it reaches the linear
active loop, in the design's fixed basis ``[q, q']``:

* **E and rho** scale the structural stiffness and the modal mass: exact on the nominal basis
  (the mode shapes do not change), so these plants are cheap (:func:`scaled_plant`).
* **Ply angles** change the mode shapes: the perturbed panel is projected on the nominal shapes
  (:mod:`design.galerkin`, one FE assembly per draw, ``simulate.projected_setup``); the Ritz
  frequencies move by up to ~2.4 % per mode on paper-single, non-uniformly, on top of the
  E/rho scale (docs/explanation/robust-scheduling.md).
* **One extra sample of delay** on the command (:func:`closed_loop`, ``delay=1``).
* C_p, R and L do not enter the active loop: the patch is voltage-driven (force per volt
  independent of C_p) and the built-in sensors are displacements (a patch sensor reads the
  mechanical charge only). Noise does not change linear stability; dropout is a transient
  (the nonlinear campaign judges it).

A :class:`ToleranceSet` holds the structural variants once per design (their FE assemblies are the
cost); :func:`plants` gives their ZOH plants at any operating point.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from . import statespace
from .errors import DesignImpossibleError
from .modal import add_sensor_rows
from .sensors import output_matrices

TOLERANCE_E = 0.05
TOLERANCE_RHO = 0.05
"""Relative half-widths of the modulus and density box (the campaign spec's defaults)."""
PLY_ANGLE_DEG = 2.0
"""Half-width of the ply-angle error (the campaign spec's default), degrees."""
PLY_DRAWS = 2
"""Ply-angle draws projected on the fixed basis per design (each one FE assembly)."""
DESIGN_SEED = 26
"""Seed of the design's ply-angle draws (a fresh verification must use another stream)."""
DELAYS = (0, 1)
"""Extra command delays (samples) the robust check covers (the spec's delay_probability > 0)."""


@dataclass
class Variant:
    """One structural variant: its reduced model (fixed coordinates) and E, rho scales on top."""

    rom: object
    E_scale: float
    rho_scale: float
    ply_offsets_deg: tuple = ()


@dataclass
class ToleranceSet:
    """The structural variants of a design (the nominal reduced model first)."""

    variants: list

    def __len__(self) -> int:
        return len(self.variants)


def corners(rom, tol_E: float = TOLERANCE_E, tol_rho: float = TOLERANCE_RHO, ply=()) -> list:
    """The four E x rho corners of one reduced model, the frequency extremes (E+/rho-, E-/rho+) first."""
    return [Variant(rom, 1 + a * tol_E, 1 + b * tol_rho, tuple(ply)) for a, b in ((1, -1), (-1, 1), (1, 1), (-1, -1))]


def ply_variant_roms(setup, sensors, n: int = PLY_DRAWS, seed: int = DESIGN_SEED,
                     half_width: float = PLY_ANGLE_DEG) -> list:
    """``n`` reduced models of the case with each ply angle offset uniformly in +-``half_width``
    degrees, projected on the design's basis (``setup.rom.phi``); [(rom, offsets)]."""
    from .simulate import projected_setup
    case = setup.case
    th = case.thermal
    if th.distribution == "none":             # the schedule's thermal load case (sine, zero amplitude)
        th = dataclasses.replace(th, distribution="sine", T0=0.0, dT=None, ratio_to_critical=None)
    rng = np.random.default_rng(seed)
    out = []
    angles = case.laminate.angles_deg
    for _ in range(n):
        off = half_width * rng.uniform(-1.0, 1.0, len(angles))
        lam = dataclasses.replace(case.laminate, angles_deg=tuple(float(a + o) for a, o in zip(angles, off)))
        c = dataclasses.replace(case, laminate=lam, thermal=th)
        ps = projected_setup(c, setup.rom.phi, boundaries=False)
        rom = ps.rom
        pts = [(s.x, s.y) for s in sensors if s.x is not None]
        if pts:
            add_sensor_rows(rom, ps.model, pts)
        out.append((rom, tuple(float(o) for o in off)))
    return out


def tolerance_set(setup, sensors, ply_draws: int = PLY_DRAWS) -> ToleranceSet:
    """The design scenarios: the E x rho corners of the nominal model and of ``ply_draws``
    ply-angle draws (each at its two frequency-extreme corners, E+/rho- and E-/rho+)."""
    vs = corners(setup.rom)
    for rom, off in (ply_variant_roms(setup, sensors, ply_draws) if ply_draws else []):
        vs += [Variant(rom, 1 + TOLERANCE_E, 1 - TOLERANCE_RHO, off),
               Variant(rom, 1 - TOLERANCE_E, 1 + TOLERANCE_RHO, off)]
    return ToleranceSet(vs)


def equilibrium(rom, lam: float, T: float) -> np.ndarray:
    """The static equilibrium of ``rom`` at (lam, T) (DesignImpossibleError when there is none)."""
    try:
        return statespace.equilibrium(rom, lam, T)
    except statespace.EquilibriumError as e:
        raise DesignImpossibleError(str(e)) from None


def scaled_plant(rom, lam: float, mu_over_mach: float, T: float, E_scale: float, rho_scale: float,
                 Ts: float, sensors, q: np.ndarray | None = None):
    """ZOH plant ``(Ad, Bd, C, D)`` of ``rom`` with its structure scaled (stiffness x E, mass x
    rho; air loads and force per volt unchanged) about its own static equilibrium at (lam, T)
    (``q``, when the caller has it: :func:`equilibrium`)."""
    n = rom.n
    q = equilibrium(rom, lam, T) if q is None else q
    ka, ca = rom.aero_coefficients(lam, mu_over_mach)
    Ks = rom.tangent(q, rom.params(T, np.zeros(rom.n_patches)))
    Kt = (E_scale * Ks + ka * rom.A) / rho_scale
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Kt, -ca * rom.G / rho_scale]])
    pl0 = statespace.linearize(rom, lam, mu_over_mach, T, q)
    B = np.vstack([pl0.B[:n], pl0.B[n:] / rho_scale])
    pl = statespace.LinearPlant(A, B, n, lam, mu_over_mach, T)
    Ad, Bd = statespace.discretize(A, B, Ts)
    C, D = output_matrices(sensors, rom, pl)
    return Ad, Bd, C, D


def plants(tset: ToleranceSet, lam: float, mu_over_mach: float, T: float, Ts: float, sensors) -> list:
    """The ZOH plants of every variant at (lam, T) (a variant without a static equilibrium there
    is skipped: the structure has buckled away, no linear verdict)."""
    out, eq = [], {}
    for v in tset.variants:
        try:
            if id(v.rom) not in eq:      # the E x rho corners of one model share its equilibrium
                eq[id(v.rom)] = equilibrium(v.rom, lam, T)
            out.append(scaled_plant(v.rom, lam, mu_over_mach, T, v.E_scale, v.rho_scale, Ts, sensors, eq[id(v.rom)]))
        except DesignImpossibleError:
            eq.setdefault(id(v.rom), None)
            continue
    return out


def closed_loop(Ad_p, Bd_p, C_p, D_p, law, delay: int = 0) -> np.ndarray:
    """Transition matrix of plant ``(Ad_p, Bd_p, C_p, D_p)`` with the observer-based law ``law``
    (fields A, B, C, D, K, M of the firmware) and ``delay`` extra samples (0 or 1) between the
    command and the plant (harness.loop.SensorPath.delay). State ``[x, xp, u[k-1]]`` (delay 0) or
    ``[x, xp, u[k-1], u[k-2]]`` (delay 1: the plant gets u[k-1], its feedthrough reads u[k-2])."""
    nx, m = Ad_p.shape[0], Bd_p.shape[1]
    ne = law.A.shape[0]
    Hx, Hp = law.M @ C_p, np.eye(ne) - law.M @ law.C
    Ux, Up = -law.K @ Hx, -law.K @ Hp
    if delay == 0:
        # xh = (I - M C) xp + M C_p x + M (D_p - D) u_prev;  u = -K xh
        Hu = law.M @ (D_p - law.D)
        Uu = -law.K @ Hu
        return np.vstack([np.hstack([Ad_p + Bd_p @ Ux, Bd_p @ Up, Bd_p @ Uu]),
                          np.hstack([law.A @ Hx + law.B @ Ux, law.A @ Hp + law.B @ Up, law.A @ Hu + law.B @ Uu]),
                          np.hstack([Ux, Up, Uu])])
    if delay != 1:
        raise ValueError("delay must be 0 or 1 sample")
    H1, H2 = -law.M @ law.D, law.M @ D_p
    U1, U2 = -law.K @ H1, -law.K @ H2
    Z = np.zeros
    return np.vstack([np.hstack([Ad_p, Z((nx, ne)), Bd_p, Z((nx, m))]),
                      np.hstack([law.A @ Hx + law.B @ Ux, law.A @ Hp + law.B @ Up, law.A @ H1 + law.B @ U1,
                                 law.A @ H2 + law.B @ U2]),
                      np.hstack([Ux, Up, U1, U2]),
                      np.hstack([Z((m, nx)), Z((m, ne)), np.eye(m), Z((m, m))])])


def spectral_radius(Phi) -> float:
    """Largest |eigenvalue| (a verdict, not a written number: LAPACK is fine)."""
    return float(np.max(np.abs(np.linalg.eigvals(Phi))))


def worst_radius(plant_list, law, delays=(0,), stop: float = float("inf"), beaten=None, first=None) -> float:
    """The largest closed-loop spectral radius of ``law`` over ``plant_list`` and ``delays``
    (returned as soon as one exceeds ``stop``, or ``beaten(worst so far)`` is true: the
    caller's bound to beat; the value returned is then a lower bound of the full one).

    ``first``: a one-element list holding the (delay, plant) pair to try first (the one that
    decided the caller's last law), updated to the one that decides this law; the maximum does
    not depend on the order, only how soon a losing law is found out."""
    pairs = [(d, k) for d in delays for k in range(len(plant_list))]
    if first is not None and first[0] in pairs:
        pairs.remove(first[0])
        pairs.insert(0, first[0])
    worst, arg = 0.0, None
    for d, k in pairs:
        rho = spectral_radius(closed_loop(*plant_list[k], law, d))
        if rho > worst or arg is None:
            worst, arg = max(worst, rho), (d, k)
        if worst > stop or (beaten is not None and beaten(worst)):
            break
    if first is not None and arg is not None:
        first[0] = arg
    return worst
