"""The straightforward evaluation of one grid point's law (the schedule design before its speed-up,
design/schedule.py at 4d11d5b), kept as the reference the fast design is checked against
(tests/test_schedule_speed.py) and timed against (benchmarks/schedule_design_speed.py).

Every candidate is a full single-point design (:func:`design.suppression.design_active`, then
the LQR and the Kalman filter of each weight and process noise, continuous LQR and checks
included), judged in turn: nominal closed loop, a 4000-step Python loop for the peak command,
and the worst spectral radius over every tolerance plant and delay (stopping only at 1 once a
robust candidate is held). Slow by construction: nothing is shared or skipped.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from flutterquell.design import lqr, observer, robustness, schedule, suppression
from flutterquell.design.errors import DesignImpossibleError
from flutterquell.design.lqr import DesignError
from flutterquell.design.plant import INITIAL_W_OVER_H


def peak_command(Phi, rom, m: int, steps: int | None = None) -> float:
    """Peak |u| of ``Phi`` from the standard disturbance, one step at a time (``steps``:
    schedule.PEAK_STEPS when the call is made)."""
    steps = schedule.PEAK_STEPS if steps is None else steps
    z = np.zeros(Phi.shape[0])
    z[0] = INITIAL_W_OVER_H * rom.h / rom.w_peak[0]
    peak = 0.0
    for _ in range(steps):
        z = Phi @ z
        peak = max(peak, float(np.max(np.abs(z[-m:]))))
        if not np.isfinite(peak) or peak > 1e6:
            return float("inf")
    return peak


def worst_radius(plant_list, law, delays=(0,), stop: float = float("inf")) -> float:
    """Largest closed-loop spectral radius over the plants and delays, one after the other."""
    worst = 0.0
    for d in delays:
        for p in plant_list:
            worst = max(worst, schedule.spectral_radius(robustness.closed_loop(*p, law, d)))
            if worst > stop:
                return worst
    return worst


def candidates(sp, r0: float):
    """(the design at r0, [(ActiveDesign, r, process noise)]): every weight x every noise level."""
    try:
        act0 = suppression.design_active(sp, r_weight=r0)
    except DesignImpossibleError:
        return None, []
    rom, Ts = sp.rom, act0.Ts
    q_ref = rom.h / rom.w_peak[0]
    gains = []
    for f in schedule.R_FACTORS:
        try:
            gains.append((lqr.design(act0.plant, rom, Ts, lqr.energy_weights(rom, act0.lqr.weights.q_weight,
                                                                             r0 * f)), r0 * f))
        except DesignImpossibleError:
            continue
    filters = []
    for g in schedule.NOISE_FACTORS:
        pn = act0.process_noise * g
        try:
            filters.append((observer.design(act0.plant, rom, Ts, act0.kalman.C, act0.kalman.D, act0.sensors,
                                            pn * rom.omega[0] ** 2 * q_ref), pn))
        except DesignImpossibleError:
            continue
    return act0, [(dataclasses.replace(act0, lqr=lg, kalman=kf, process_noise=pn), r, pn)
                  for lg, r in gains for kf, pn in filters]


def design_point(setup, lam: float, T: float, r0: float, u_max: float, tset=None) -> schedule.PointLaw:
    """The law of one grid point, every candidate judged in full (the rules of
    :func:`design.schedule.design_point`)."""
    sp = schedule.at_point(setup, lam, T)
    act0, cands = candidates(sp, r0)
    if not cands:
        raise DesignError(f"schedule: no active law can be designed at lambda = {lam:g}, T = {T:g} K")
    tp = robustness.plants(tset, lam, act0.plant.mu_over_mach, T, act0.Ts, act0.sensors) if tset else []
    rho_open = schedule.spectral_radius(act0.lqr.Ad)
    best = None
    for act, r, pn in cands:
        law = schedule._law_view(act)
        Phi = schedule.closed_loop(act.lqr.Ad, act.lqr.Bd, act.kalman.C, act.kalman.D, law)
        rho_n = schedule.spectral_radius(Phi)
        peak = peak_command(Phi, sp.rom, act.lqr.Bd.shape[1]) if rho_n < 1 else float("inf")
        ok = rho_n < 1.0 and peak <= u_max
        bound = 1.0 if best is not None and best[5] and best[3] < 1.0 else float("inf")
        worst = max(rho_n, worst_radius(tp, law, robustness.DELAYS, bound)) if ok else float("inf")
        robust = worst < 1.0 or schedule.CHOICE == "min-worst"
        pref = {"fastest": -pn, "design-first": -pn if worst < 1.0 else 0.0}.get(schedule.OBSERVER, 0.0)
        if worst < 1.0 and schedule.WEIGHT == "design-first":
            key = (not ok, False, False, pref, -r / r0, worst)
        else:
            key = (not ok, not worst < 1.0, False, pref, worst if robust else -r / r0, 0.0)
        if best is None or key < best[0]:
            best = (key, act, rho_n, worst, peak, ok, r, pn, "lqg")
    if rho_open < 1.0 and not (best[5] and best[3] < 1.0):
        off = dataclasses.replace(act0, lqr=dataclasses.replace(act0.lqr, K=np.zeros_like(act0.lqr.K)))
        worst_off = max(rho_open, worst_radius(tp, schedule._law_view(off), (0,)))
        if not best[5] or worst_off <= best[3]:
            best = (None, off, rho_open, worst_off, 0.0, True, float(best[6]), float(best[7]), "off")
    _, act, rho_n, worst, peak, ok, r, pn, kind = best
    return schedule.PointLaw(float(lam), float(T), act.lqr.Ad, act.lqr.Bd, act.kalman.C, act.kalman.D, act.lqr.K,
                             act.kalman.M, act.y_offset, act.q_eq, float(r), bool(ok), rho_n, worst, float(peak),
                             float(pn), kind, rho_open)


def most_robust(pts: list) -> int:
    """The gain set stabilising the most grid points' nominal plants (ties: the smallest worst
    radius, then the first), every set judged on every point."""
    best = None
    for k, law in enumerate(pts):
        radii = [schedule.spectral_radius(schedule.closed_loop(p.A, p.B, p.C, p.D, law)) for p in pts]
        key = (-sum(r < 1.0 for r in radii), max(radii))
        if best is None or key < best[0]:
            best = (key, k)
    return best[1]


def design(setup, act, say=None):
    """The schedule of a fixed ``[envelope] grid`` the way design.schedule.design made it before
    its speed-up: the thermal load case by a second full reduction, every point by
    :func:`design_point`, the robust set by :func:`most_robust`, the frozen check without shared
    plants. (grid, wall seconds per stage, CPU seconds per stage)."""
    import time

    from flutterquell.design import loads, modal
    from flutterquell.design.case_sections import section
    t, c = {"start": time.perf_counter()}, {"start": time.process_time()}
    ts = setup
    if setup.distribution == "none":
        rom = modal.reduce(setup.model, setup.modes, setup.basis, loads.load_cases(setup.model, "sine"))
        rom.sensor_rows.update(setup.rom.sensor_rows)
        ts = dataclasses.replace(setup, rom=rom, distribution="sine", dT=0.0)
    bx = schedule.box(ts)
    t["thermal load case and box"], c["thermal load case and box"] = time.perf_counter(), time.process_time()
    tset = robustness.tolerance_set(ts, act.sensors)
    t["tolerance set"], c["tolerance set"] = time.perf_counter(), time.process_time()
    n = tuple(section(setup.case, "envelope").grid)
    lams = np.linspace(bx.lam[0], bx.lam[1], n[0])
    temps = np.linspace(bx.temperature[0], bx.temperature[1], n[1])
    r0, u_max = float(act.lqr.weights.r_weight), float(act.u_max)
    pts = []
    for lam in lams:
        for T in temps:
            if say:
                say(f"reference: lambda = {lam:.4g}, T = {T:.4g} K")
            pts.append(design_point(ts, float(lam), float(T), r0, u_max, tset))
    t["grid points"], c["grid points"] = time.perf_counter(), time.process_time()
    sch = schedule.Schedule(lams, temps, bx.distribution, pts, most_robust(pts))
    t["most robust set"], c["most robust set"] = time.perf_counter(), time.process_time()
    sch.verification = schedule.verify(ts, act, sch)
    t["frozen check"], c["frozen check"] = time.perf_counter(), time.process_time()
    keys = list(t)
    return sch, {k: t[k] - t[p] for p, k in zip(keys, keys[1:])}, {k: c[k] - c[p] for p, k in zip(keys, keys[1:])}
