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
of h, far above it. A static (buckled) shape has no peak-to-peak: it is not an oscillation.

A failed ramp of a scheduled design says why, with numbers (:func:`diagnose`): where the panel
departed (:func:`departure`: time, lambda, T, and the command just before, its mean the static
part), whether and from when the operating point was outside the schedule's grid (clipped), and
at the departure and end points the frozen linear loop of the scheduled law (spectral radius),
its static command (:func:`design.schedule.static_command` for the error of the interpolated
``y_offset`` against the panel's static reading) and whether any law within ``u_max`` stabilises
the end point (:func:`design.schedule.authority_peak`, the standard 0.01 h disturbance).
"""
from __future__ import annotations

import numpy as np
from flutterquell.design import sensors as sensors_mod
from flutterquell.design.newmark import NewmarkError
from flutterquell.design.plant import INITIAL_W_OVER_H, ReducedPlant
from flutterquell.design.schedule import RAMP_RANGE

from . import operating_point

RAMP_S = 2.0
HOLD_S = 0.5
SEGMENT_S = 0.01
JUDGE_S = 0.2
PASS_W_OVER_H = INITIAL_W_OVER_H
SCENARIOS = ("ramp-lambda", "ramp-temperature")
LOOKBACK_S = 0.05
"""The window before the departure whose command is reported (its mean: the static command)."""


def schedule_of(name: str, lam0: float, T_ref: float, T_case: float):
    """(lambda(t), T(t)) of scenario ``name`` (t in s)."""
    lo, hi = RAMP_RANGE

    def frac(t):
        return lo + (hi - lo) * min(t, RAMP_S) / RAMP_S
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


def departure(t, w, u, Ts: float) -> dict | None:
    """Where the panel departs from a held state: the start of the first :data:`SEGMENT_S` window,
    once the start disturbance has decayed below :data:`PASS_W_OVER_H` (half peak-to-peak of one
    window), from which two windows in a row are at or above it again (a static shift, e.g. a
    snap to a buckled shape, spans one window only); with the mean and the half peak-to-peak of
    the command ``u`` over the :data:`LOOKBACK_S` before it. None: no departure."""
    w, u = np.asarray(w, float), np.asarray(u, float).reshape(len(w), -1)
    per = max(int(round(SEGMENT_S / Ts)), 1)
    starts = list(range(0, len(w) - per + 1, per))

    def amp(k):
        seg = w[k:k + per]
        return 0.5 * (np.max(seg) - np.min(seg)) if np.all(np.isfinite(seg)) else np.inf
    amps = [amp(k) for k in starts]
    held = False
    for n, k in enumerate(starts):
        if amps[n] < PASS_W_OVER_H:
            held = True
        elif held and (n + 1 == len(starts) or amps[n + 1] >= PASS_W_OVER_H):
            back = u[max(k - int(round(LOOKBACK_S / Ts)), 0):k] if k > 0 else u[:1]
            return {"t_s": float(t[k]), "command_mean": [float(x) for x in np.mean(back, axis=0)],
                    "command_half_pp": [float(x) for x in 0.5 * (np.max(back, axis=0) - np.min(back, axis=0))]}
    return None


def _frozen(nominal, law, lam: float, T: float) -> dict:
    """The scheduled law (Python reference of the firmware's blend) at (lam, T) on the nominal
    linear plant about the panel's static equilibrium: status, spectral radius, static command."""
    from flutterquell.design import schedule
    (Ad, Bd, C, D), y_s = schedule.nominal_point(nominal.setup, nominal.Ts, nominal.sensors, lam, T)
    st = law.set_operating_point(lam, T)
    rho = schedule.spectral_radius(schedule.closed_loop(Ad, Bd, C, D, law))
    u_s = schedule.static_command(Ad, Bd, C, D, law, y_s - law.y_offset)
    return {"lambda": float(lam), "temperature_K": float(T), "schedule_status": int(st),
            "spectral_radius": rho, "static_command": [None if not np.isfinite(x) else float(x) for x in u_s],
            "y_offset_error_over_h": [float(x) for x in (y_s - law.y_offset) / nominal.setup.rom.h]}


def diagnose(nominal, name: str, out: dict, t, w, u) -> dict:
    """The numbers behind a failed ramp of a scheduled design (see the module docstring):
    ``departure``, ``outside_grid`` (first time and point the input is clipped, or None),
    ``at_departure`` / ``at_end`` (:func:`_frozen`), ``end_authority_peak`` (smallest peak |u| / V_max
    of a law that stabilises the end point's linear plant for the standard disturbance; inf: none)
    and ``within_authority``; and a one-line ``text``."""
    from flutterquell.design import schedule
    from flutterquell.design.scheduled_law import ScheduledLaw
    d = nominal.design
    u_max = float(d["active"]["u_max"])
    T_ref = nominal.T_case if nominal.T_case > 0 else nominal.T_buckling
    lam_t, T_t = schedule_of(name, nominal.lam, T_ref, nominal.T_case)
    sch = d["schedule"]
    (l0, l1), (t0, t1) = ((float(sch[k]["lo"]), float(sch[k]["hi"])) for k in ("lambda", "temperature"))
    Ts = nominal.Ts
    t_end = float(t[-1]) if len(t) else 0.0
    outside = next((float(tk) for tk in np.arange(0.0, t_end + 0.5 * SEGMENT_S, SEGMENT_S)
                    if not (l0 <= lam_t(tk) <= l1 and t0 <= T_t(tk) <= t1)), None)
    dep = departure(t, w, u, Ts) if len(t) else None
    law = ScheduledLaw(sch, u_max)
    r = {"departure": None, "outside_grid": None, "at_departure": None}
    if outside is not None:
        r["outside_grid"] = {"t_s": outside, "lambda": lam_t(outside), "temperature_K": T_t(outside),
                             "grid_lambda": [l0, l1], "grid_temperature_K": [t0, t1]}
    if dep is not None:
        r["departure"] = {**dep, "lambda": lam_t(dep["t_s"]), "temperature_K": T_t(dep["t_s"])}
        r["at_departure"] = _frozen(nominal, law, lam_t(dep["t_s"]), T_t(dep["t_s"]))
    lam_e, T_e = lam_t(t_end), T_t(t_end)
    r["at_end"] = _frozen(nominal, law, lam_e, T_e)
    peak = schedule.authority_peak(nominal.setup, lam_e, T_e, float(d["active"]["lqr"]["r_weight"]))
    r["end_authority_peak"] = float(peak) if np.isfinite(peak) else None
    r["within_authority"] = bool(peak <= u_max)
    r["text"] = _text(r, T_ref, u_max)
    return r


def _text(r: dict, T_ref: float, u_max: float) -> str:
    def pt(p):
        T = p["temperature_K"]
        return f"lambda {p['lambda']:.4g}, T {T:.4g} K = {T / T_ref:.3g} x {T_ref:.4g} K"
    parts = []
    dep, ad, e = r["departure"], r["at_departure"], r["at_end"]
    if dep is not None:
        us = ad["static_command"][0]
        parts.append(f"departs at t = {dep['t_s']:.2f} s ({pt(dep)}"
                     f"{', outside the grid' if ad['schedule_status'] & 3 else ', inside the grid'}) with a command of "
                     f"mean {dep['command_mean'][0]:+.2f} and half peak-to-peak {dep['command_half_pp'][0]:.2f} of "
                     f"V_max just before; there the frozen loop has spectral radius {ad['spectral_radius']:.6f} and a "
                     f"static command of {'n/a (unstable)' if us is None else f'{us:+.2f}'} (its answer to the "
                     f"interpolated y_offset's error of {max(abs(x) for x in ad['y_offset_error_over_h']):.3g} h)")
    if r["outside_grid"] is not None:
        o = r["outside_grid"]
        parts.append(f"outside the schedule's grid (clipped) from t = {o['t_s']:.2f} s ({pt(o)}; grid T "
                     f"{o['grid_temperature_K'][0]:.4g}..{o['grid_temperature_K'][1]:.4g} K, lambda "
                     f"{o['grid_lambda'][0]:.4g}..{o['grid_lambda'][1]:.4g})")
    us = e["static_command"][0]
    pk = r["end_authority_peak"]
    parts.append(f"at the end point ({pt(e)}) the law in use has frozen spectral radius {e['spectral_radius']:.6f} "
                 f"({'stable' if e['spectral_radius'] < 1 else 'unstable'}), static command "
                 f"{'n/a' if us is None else f'{us:+.2f}'}; "
                 + (f"a law within u_max = {u_max:g} stabilises it (peak command {pk:.2f} for the 0.01 h disturbance): "
                    "within authority" if r["within_authority"] else
                    ("no law of the family stabilises it: beyond authority" if pk is None else
                     f"the least command that stabilises it peaks at {pk:.2f} > u_max = {u_max:g}: beyond authority")))
    return "; ".join(parts)


def run_nominal(nominal, law, name: str, keep: bool = False, explain: bool = True) -> dict:
    """:func:`run` on a design folder's nominal plant (:func:`harness.operating_point.load_nominal`);
    a failed run of a scheduled design carries ``diagnosis`` (:func:`diagnose`; ``explain``)."""
    T_ref = nominal.T_case if nominal.T_case > 0 else nominal.T_buckling
    s = operating_point.setup_at(nominal.setup, nominal.lam, nominal.T_case)
    out = run(s, nominal.sensors, law, nominal.Ts, name, T_ref, True)
    t, w, u = out["history"] if keep else out.pop("history")
    if explain and not out["passed"] and nominal.design.get("schedule") is not None:
        out["diagnosis"] = diagnose(nominal, name, out, t, w, u)
    return out
