"""Ramp scenarios (issue 26): the operating point moves while the active law runs.

* ``ramp-lambda``: lambda goes from 0.6 to 1.6 x the design's over 2 s (temperature the case's),
  then holds for :data:`HOLD_S`;
* ``ramp-temperature``: the temperature amplitude goes from 0.6 to 1.6 x the case's (x the
  buckling amplitude when unheated) over 2 s at the design's lambda, then holds.

The law runs from t = 0 on the panel given the standard disturbance (mode 1 at 0.01 h). The
plant (the numpy reference) is held piecewise constant over segments of :data:`SEGMENT_S`,
its state carried across; a law with ``set_operating_point(lam, T)`` (the scheduled law) gets
the segment's operating point each segment: the scheduling input follows the ramp.

Pass: no divergence, and the oscillation (half peak-to-peak) over the last :data:`JUDGE_S` below
:data:`PASS_W_OVER_H` -- flutter that set in during the ramp grows to a limit cycle of tenths
of h, far above it.
"""
from __future__ import annotations

import numpy as np
from flutterquell.design import sensors as sensors_mod
from flutterquell.design.newmark import NewmarkError
from flutterquell.design.plant import INITIAL_W_OVER_H, ReducedPlant

from . import operating_point

RAMP_S = 2.0
HOLD_S = 0.5
SEGMENT_S = 0.01
JUDGE_S = 0.2
PASS_W_OVER_H = INITIAL_W_OVER_H
SCENARIOS = ("ramp-lambda", "ramp-temperature")


def schedule_of(name: str, lam0: float, T_ref: float, T_case: float):
    """(lambda(t), T(t)) of scenario ``name`` (t in s)."""
    def frac(t):
        return 0.6 + 1.0 * min(t, RAMP_S) / RAMP_S
    if name == "ramp-lambda":
        return (lambda t: lam0 * frac(t)), (lambda t: T_case)
    if name == "ramp-temperature":
        return (lambda t: lam0), (lambda t: T_ref * frac(t))
    raise ValueError(f"ramp scenario: one of {SCENARIOS}, got {name!r}")


def run(setup, sensors, law, Ts: float, name: str, T_ref: float, keep: bool = False) -> dict:
    """One ramp run of ``law`` (``reset()``, ``step(y)``); returns the outcome dict (``keep``:
    with ``history`` = (t, w/h, command) at the law's rate, for the SIL results)."""
    rom, mu = setup.rom, setup.case.flow.mu_over_mach
    lam_t, T_t = schedule_of(name, float(setup.case.flow.lambda_), T_ref, float(setup.dT))
    pts = [(s.x, s.y) for s in sensors if s.x is not None]
    resp = (0.75 * rom.a, 0.5 * rom.b_width)
    if hasattr(law, "set_operating_point"):       # the ramp's start point from the first sample
        law.set_operating_point(lam_t(0.0), T_t(0.0))
    law.reset()
    per_seg = max(int(round(SEGMENT_S / Ts)), 1)
    n = int(round((RAMP_S + HOLD_S) / Ts))
    t, w, state, P, u = [], [], None, None, np.zeros(rom.n_patches)
    cmd = []
    try:
        for k in range(n):
            if k % per_seg == 0:
                lam, T = lam_t(k * Ts), T_t(k * Ts)
                P = ReducedPlant(rom, lam, mu, dT=T, dt=Ts, electrical="voltage", sensors=[resp] + pts)
                if state is not None:
                    P.set_state(state)
                if hasattr(law, "set_operating_point"):
                    law.set_operating_point(lam, T)
                out = P.outputs()
            Qs = rom.mechanical_charge(P.state.x[:rom.n], T)
            u = np.array(law.step(sensors_mod.measure(sensors, rom, out.w[1:], out.wd[1:], out.wdd[1:], Qs)))
            cmd.append(u)
            out = P.step(u * rom.V_max)
            state = P.get_state()
            t.append(out.t); w.append(out.w[0] / rom.h)
            if not np.isfinite(w[-1]) or abs(w[-1]) > 20.0:
                raise FloatingPointError("divergent")
    except (NewmarkError, FloatingPointError, np.linalg.LinAlgError) as e:
        out = {"name": name, "state": "divergent", "passed": False, "note": str(e), "t_fail": len(t) * Ts}
        if keep:
            out["history"] = (np.array(t), np.array(w), np.array(cmd[:len(t)]).reshape(len(t), -1))
        return out
    t, w = np.array(t), np.array(w)
    last = w[t > t[-1] - JUDGE_S]
    amp = float(0.5 * (np.max(last) - np.min(last)))
    out = {"name": name, "state": "decay" if amp < PASS_W_OVER_H else "lco", "passed": bool(amp < PASS_W_OVER_H),
           "final_amplitude_w_over_h": amp, "peak_w_over_h": float(np.max(np.abs(w))),
           "max_command_ratio": float(np.max(np.abs(cmd))) if cmd else 0.0,
           "lambda_end": lam_t(t[-1]), "temperature_end": T_t(t[-1])}
    if keep:
        out["history"] = (t, w, np.array(cmd))
    return out


def run_nominal(nominal, law, name: str, keep: bool = False) -> dict:
    """:func:`run` on a design folder's nominal plant (:func:`harness.operating_point.load_nominal`)."""
    T_ref = nominal.T_case if nominal.T_case > 0 else nominal.T_buckling
    s = operating_point.setup_at(nominal.setup, nominal.lam, nominal.T_case)
    return run(s, nominal.sensors, law, nominal.Ts, name, T_ref, keep)
