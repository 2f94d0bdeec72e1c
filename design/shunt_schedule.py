"""Where the shunts are connected: the R-L shunts scheduled off where they cannot help.

No fixed R-L both damps the design point and does no harm over the whole envelope box
(:mod:`design.shunt_harm`, docs/explanation/do-no-harm.md): the heated panel's mode 1 sweeps
down through every electrical frequency that damps the design point. The shunt firmware
therefore reads the controller's scheduling inputs (dynamic pressure lambda, temperature
amplitude T, each with a validity flag) and connects its R-L law only inside the *region*
where the linear rule shows it harmless and useful; elsewhere it drains the patch (the
uncontrolled reference, short circuit).

**Region.** On a lambda x T grid over the envelope's default box (:data:`GRID_N` nodes,
:func:`design.shunt_harm.box`) a node is *on* when

* the shunts add damping: ``a_shunt < a_open`` (largest real parts, 1/s, linear about the
  static equilibrium), and
* they do no harm (``a <= a_open + HARM_TOL |a_open|``) also with a current-limited admittance:
  a saturated current source acts, by its describing function, as the admittance scaled by
  N < 1 (R / N, L / N); at a node where the panel flutters the limit cycle drives the shunts
  into their limit, so the rule must hold for every N in :data:`DESCRIBING_GAINS`.

A cell is on when its four corner nodes are. The firmware connects when the operating point
is at least :data:`HYSTERESIS` of a cell inside the on-cells (the four points (lambda +-
h_lambda, T +- h_T) each in an on-cell) and disconnects when it is farther than that outside
them (none of the four in an on-cell): a hysteresis band of two h. Outside the box, or with an
invalid scheduling input, it is off unless every cell is on (the design then proves it
harmless over the whole box).

**Off.** The uncontrolled panel is short circuited (V = 0); the shunt firmware commands a
current I (held over the sample Ts) from the sampled voltage V, so "off" must drain the patch's
charge as the piezoelectric effect brings it. With u = Ts I / C_s (C_s the patch capacitance at
fixed strain, design.json ``shunts[j].Cs_farad``) the patch obeys V(k+1) = V(k) - u(k) + d(k),
d(k) the voltage the strain adds over the sample. A resistive drain I = -V / R_off with
R_off = Ts / C_s (u = V, deadbeat) leaves V(k+1) = d(k): the voltage of an RC shunt with
tau = Ts, which at a weakly fluttering node is not negligible (paper-dual, lambda 275, T 15 K:
growth +6.30 1/s against +3.95 short-circuited; the dissipation destabilises). The off law
therefore also cancels the charge it predicts, d(k) ~ d(k-1) = V(k) - V(k-1) + u(k-1)::

    u(k) = 2 V(k) - V(k-1) + u(k-1),     I(z) / V(z) = -(C_s / Ts) (2 - z^-1) / (1 - z^-1)

so V(k+1) = d(k) - d(k-1) ~ Ts dd/dt: |V / V_open| ~ (w Ts)^2 instead of w Ts (0.002 at 140 Hz
and 20 kHz). Without the strain both poles are at z = 0 (the drain is deadbeat in two
samples); in continuous terms it is a resistor Ts / C_s in parallel with an inductor
Ts^2 / C_s, an electrical resonance at 1 / (2 pi Ts), far above the structure. It is one more
TDF-II biquad (:func:`off_coefficients`), run by the same recursion with the limited current fed
back (anti-windup). Its linear growth is :func:`off_growth` (the sampled loop, exact ZOH).
"""
from __future__ import annotations

import numpy as np

from .shunt_harm import HARM_TOL, HarmGrid
from .shunt_region import HYSTERESIS, Region, off_coefficients  # noqa: F401  (light home, for codegen)

GRID_N = (25, 9)
"""Grid sizes (lambda, T) of the region: 1/16 of the design lambda and 1/8 of the box's T apart."""
DESCRIBING_GAINS = (1.0, 0.5, 0.25, 0.125)
"""Describing-function gains of a current-limited shunt checked at fluttering nodes (N = 1:
linear; N = 0.125: a current 8 x its limit)."""


def node_flags(harm: HarmGrid, R, L, off=None) -> dict:
    """Per node: the largest growth rates (1/s) with the shunts, short-circuited and (``off`` =
    (C_s per shunt, Ts)) with the off law, the worst describing-function excess and ``on``."""
    R = np.asarray(R, float); L = np.asarray(L, float)
    a_open = harm.open_growth
    a_sh = harm.growth(R, L)
    tol = a_open + HARM_TOL * np.abs(a_open)
    worst = np.full_like(a_open, -np.inf)
    for N in DESCRIBING_GAINS:
        e = harm.growth(R / N, L / N) - tol
        worst = np.maximum(worst, np.where((a_open > 0.0) | (N == 1.0), e, -np.inf))
    on = (a_sh < a_open) & (worst <= 0.0)
    out = {"shunt_growth": a_sh, "open_growth": a_open, "excess": worst, "on": on}
    if off is not None:
        out["off_growth"] = np.array([off_growth(sm, *off) for sm in harm.models])
    return out


def sampled_patch(sm, Ts: float) -> tuple:
    """(Ad, Bd, C): the electromechanical model of ``sm`` with a current drive held over ``Ts``
    (state [q, dq/dt, Q], input I (A) per patch, exact ZOH) and the patch voltages V = C x."""
    import scipy.linalg as sla
    n, m = sm.n, sm.m
    Ci = np.linalg.inv(sm.Cs)
    A = np.zeros((2 * n + m, 2 * n + m))
    A[:n, n:2 * n] = np.eye(n)
    A[n:2 * n, :n] = -(sm.Ka + sm.b @ Ci @ sm.b.T)
    A[n:2 * n, n:2 * n] = -sm.Cq
    A[n:2 * n, 2 * n:] = sm.b @ Ci
    B = np.zeros((2 * n + m, m)); B[2 * n:] = np.eye(m)
    E = sla.expm(np.block([[A, B], [np.zeros((m, 2 * n + 2 * m))]]) * Ts)
    return E[:2 * n + m, :2 * n + m], E[:2 * n + m, 2 * n + m:], np.hstack([-Ci @ sm.b.T, np.zeros((m, n)), Ci])


def off_growth(sm, Cs, Ts: float, coefficients=None) -> float:
    """Largest growth rate (1/s, ln of the spectral radius per sample / Ts) of the panel with
    every shunt running the off law (or ``coefficients``, one biquad (b0, b1, b2, a1, 0) per
    shunt) at ``Ts``: the sampled loop of :func:`sampled_patch` and the TDF-II recursion."""
    Ad, Bd, C = sampled_patch(sm, Ts)
    m = C.shape[0]
    cf = np.array([off_coefficients(c, Ts) for c in np.atleast_1d(Cs)] if coefficients is None else coefficients)
    b0, b1, b2, a1 = (np.diag(cf[:, k]) for k in range(4))
    # law state z1 (z2 = b2 v, a2 = 0): i = b0 v + z1, z1' = b1 v - a1 i + b2 v_prev; state [x, z1, v_prev]
    N = Ad.shape[0]
    Z = np.zeros((m, m))
    top = np.hstack([Ad + Bd @ b0 @ C, Bd, np.zeros((N, m))])
    mid = np.hstack([(b1 - a1 @ b0) @ C, -a1, b2])
    bot = np.hstack([C, Z, Z])
    ev = np.linalg.eigvals(np.vstack([top, mid, bot]))
    return float(np.log(np.max(np.abs(ev))) / Ts)


def design_region(harm: HarmGrid, R, L, Cs, Ts: float) -> dict:
    """design.json ``passive.schedule``: the region of the shunts (R, L) on ``harm`` (a
    :data:`GRID_N` grid, lambda fastest), with the off law's worst excess over the rule
    (``off_max_excess_1_s``: the reference the firmware reproduces when off) and the counts."""
    f = node_flags(harm, R, L, (np.asarray(Cs, float), float(Ts)))
    lam = np.unique(np.concatenate([harm.lam, [x for x, _ in harm.skipped]]))
    T = np.unique(np.concatenate([harm.T, [t for _, t in harm.skipped]]))
    on = np.zeros((len(T), len(lam)), bool)         # a node without a static equilibrium: off
    for x, t, o in zip(harm.lam, harm.T, f["on"]):
        on[np.searchsorted(T, t), np.searchsorted(lam, x)] = o
    reg = Region.from_nodes(lam, T, on)
    e_off = f["off_growth"] - harm.open_growth - HARM_TOL * np.abs(harm.open_growth)
    return {**reg.record(), "off_law": "I/V = -(Cs/Ts) (2 - z^-1) / (1 - z^-1)",
            "describing_gains": list(DESCRIBING_GAINS), "harm_tolerance": HARM_TOL,
            "nodes_on": int(np.sum(f["on"])), "nodes": int(len(f["on"])),
            "cells_on": int(np.sum(reg.cell_on)), "cells": int(reg.cell_on.size),
            "off_max_excess_1_s": float(np.max(e_off)),
            "rule": ("node on: a_shunt < a_open and a(R/N, L/N) <= a_open + "
                     "tol |a_open| for N in describing_gains where a_open > 0 (N = 1 elsewhere); cell on: its 4 "
                     "nodes on; connect when (lambda +- h_lambda, T +- h_T) are all in on-cells, "
                     "disconnect when none is")}
