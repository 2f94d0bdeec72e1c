"""The control-effort trade-off: the LQR weight ``r`` swept over three decades (``lqr_sweep``).

For each ``r`` (the weight on ``u = V/V_max``; the Kalman filter does not depend on it) the
discrete LQR is redesigned and measured with the reference law in the nonlinear plant, from
the same established limit cycle at ``t_on`` (the case's verification timing):

* ``settling_cycles``: cycles until the oscillation stays below 2 % of the uncontrolled one;
* ``peak_command_ratio``: max |u| / u_max (1.0: the actuator saturates);
* ``suppressed``: the last 10 cycles' oscillation below 1 % of the uncontrolled (the SIL
  ``complete`` criterion);
* ``estimator_error_peak_w_over_h``: max |w - w_est| / h at (0.75a, 0.5b) of the current
  estimate after the first limit-cycle period (the estimate starts from zero when the law
  is switched on; that first error is the same for every r, and in the linear model the
  error would not depend on r at all: what remains is the nonlinear plant's);
* ``lambda_cr_active`` and ``lambda_margin`` (= lambda_cr_active / lambda): the flow at
  which the linearised closed loop (plant, current estimator and gains fixed at the design
  point, linearised about the design's static equilibrium) first becomes unstable.

The default weight (when the case does not set ``[control] r``) is the smallest ``r`` of the
sweep whose peak command is at most ``PEAK_LIMIT`` u_max and that still suppresses the limit
cycle: authority left for a gust or a worse flight point at the lowest cost in settling time.
"""
from __future__ import annotations

import dataclasses

import numpy as np

from . import control_law, lqr, statespace
from . import sensors as sensors_mod
from .plant import INITIAL_W_OVER_H, ReducedPlant
from .simulate import lco_metrics
from .suppression import envelope, oscillation_amplitude, settle_index

R_SWEEP = tuple(float(r) for r in np.logspace(-1.0, 2.0, 13))
"""The swept weights on u (0.1 ... 100, four points per decade; includes the old default 1)."""
FALLBACK_R = 1.0
"""The weight kept when no swept r meets the peak-command limit (the paper's q = r = 1)."""
PEAK_LIMIT = 0.8
"""The default weight keeps the peak command at or below this fraction of u_max."""


def _plant(setup, sensors, dt, plant_factory=ReducedPlant):
    rom = setup.rom
    pts = [(s.x, s.y) for s in sensors if s.x is not None]
    return plant_factory(rom, setup.case.flow.lambda_, setup.case.flow.mu_over_mach, dT=setup.dT,
                        dt=dt, electrical="voltage", sensors=[(0.75 * rom.a, 0.5 * rom.b_width)] + pts)


def limit_cycle_state(setup, active, sc, plant_factory=ReducedPlant) -> tuple[dict, float, float]:
    """The uncontrolled plant at ``t_on``: (state, oscillation amplitude w/h, LCO period s)."""
    P = _plant(setup, active.sensors, sc.dt, plant_factory)
    n_on = round(sc.t_on / sc.dt)
    w = np.empty(n_on)
    for k in range(n_on):
        w[k] = P.step(np.zeros(setup.rom.n_patches)).w[0] / setup.rom.h
    f1 = setup.rom.omega[0] / (2 * np.pi)
    f = lco_metrics(np.arange(1, n_on + 1) * sc.dt, w).frequency_hz or f1
    tail = w[-round(10.0 / f / sc.dt):]
    return P.get_state(), oscillation_amplitude(tail), 1.0 / f


def _closed_loop_run(setup, active, law, state0, sc, period: float, plant_factory=ReducedPlant) -> dict:
    """The law switched on at the limit-cycle state ``state0``: settling, peak command, estimator error."""
    rom = setup.rom
    P = _plant(setup, active.sensors, sc.dt, plant_factory)
    P.set_state(state0)
    sub = max(round(active.Ts / sc.dt), 1)
    n = rom.n
    u = np.zeros(rom.n_patches)
    out = P.outputs()
    w, peak_u, err = [], 0.0, 0.0
    for k in range(round((sc.t_end - sc.t_on) / sc.dt)):
        if k % sub == 0:
            Qs = rom.mechanical_charge(P.state.x[:n], setup.dT)
            y = sensors_mod.measure(active.sensors, rom, out.w[1:], out.wd[1:], out.wdd[1:], Qs)
            u = law.step(y)
            peak_u = max(peak_u, float(np.max(np.abs(u))))
            q_err = P.state.x[:n] - active.q_eq - law.xh[:n]
            if k * sc.dt >= period:
                err = max(err, abs(float(rom.response_row @ q_err)) / rom.h)
        out = P.step(u * rom.V_max)
        w.append(out.w[0] / rom.h)
    return {"w": np.array(w), "peak_command_ratio": peak_u / active.u_max, "estimator_error_peak_w_over_h": err}


def closed_loop_radius(setup, active, K, lam: float) -> float:
    """Spectral radius of the sampled closed loop (plant at ``lam``, estimator and ``K`` fixed).

    The law may be of reduced order: its model (``active.lqr.Ad``, ``Bd``, ``kalman.C``) then has
    fewer states than the plant, whose sensor matrix is ``active.C_plant``."""
    rom = setup.rom
    pl = statespace.linearize(rom, lam, setup.case.flow.mu_over_mach, setup.dT, active.q_eq)
    Ad, Bd = statespace.discretize(pl.A, pl.B, active.Ts)
    Ad0, Bd0 = active.lqr.Ad, active.lqr.Bd
    Cp = active.kalman.C if active.C_plant is None else active.C_plant
    MC, MCr = active.kalman.M @ Cp, active.kalman.M @ active.kalman.C
    eye = np.eye(MCr.shape[0])
    # current estimate xh = M C x + (I - M C_law) xp (the feedthrough D u_prev cancels exactly)
    F = Ad0 - Bd0 @ K
    Acl = np.block([[Ad - Bd @ K @ MC, -Bd @ K @ (eye - MCr)], [F @ MC, F @ (eye - MCr)]])
    return float(np.max(np.abs(np.linalg.eigvals(Acl))))


def lambda_cr_active(setup, active, K, factor: float = 5.0, steps: int = 60,
                     lam_start: float | None = None) -> float | None:
    """The lowest lambda above ``lam_start`` (default the design's) at which the closed loop
    loses stability (None: stable up to ``factor`` times it)."""
    lam0 = setup.case.flow.lambda_ if lam_start is None else float(lam_start)
    grid = np.linspace(lam0, factor * lam0, steps + 1)
    if closed_loop_radius(setup, active, K, lam0) >= 1.0:
        return lam0
    lo = lam0
    for lam in grid[1:]:
        if closed_loop_radius(setup, active, K, lam) >= 1.0:
            hi = lam
            for _ in range(30):
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if closed_loop_radius(setup, active, K, mid) < 1.0 else (lo, mid)
            return float(0.5 * (lo + hi))
        lo = lam
    return None


def sweep(setup, active, sc, r_values=R_SWEEP, plant_factory=ReducedPlant) -> list[dict]:
    """One row per weight ``r``: the measures listed in the module docstring (``plant_factory``:
    the nonlinear plant class, as in :func:`design.suppression.verify_active`)."""
    state0, amp_u, period = limit_cycle_state(setup, active, sc, plant_factory)
    lam = setup.case.flow.lambda_
    rows = []
    for r in r_values:
        w8 = lqr.energy_weights(setup.rom, active.lqr.weights.q_weight, float(r))
        g = lqr.design(active.plant, setup.rom, active.Ts, w8)
        law = control_law.ActiveLaw(g.K, active.kalman.M, g.Ad, g.Bd, active.kalman.C, active.kalman.D,
                                    active.u_max, active.y_offset)
        run = _closed_loop_run(setup, active, law, state0, sc, period, plant_factory)
        wv = run.pop("w")
        t = sc.t_on + sc.dt * np.arange(1, len(wv) + 1)
        env = envelope(t, wv, sc.t_on, period)
        last = oscillation_amplitude(wv[-round(10 * period / sc.dt):])
        lcr = lambda_cr_active(setup, active, g.K)
        rows.append({"r": float(r), "settling_cycles": settle_index(env, 0.02 * amp_u), **run,
                     "controlled_amplitude_w_over_h": last, "uncontrolled_amplitude_w_over_h": amp_u,
                     "suppressed": bool(last < 0.01 * amp_u),
                     "lambda_cr_active": lcr, "lambda_margin": None if lcr is None else lcr / lam})
    return rows


def choose_weight(rows: list[dict], limit: float = PEAK_LIMIT) -> dict:
    """The default r: the smallest swept r with peak command <= ``limit`` that still suppresses.

    If no swept r meets the limit (a limit cycle so large that the switch-on transient
    saturates the actuator for every r), ``FALLBACK_R`` — the paper's q = r = 1 — and
    ``met`` False says so.
    """
    ok = [x for x in rows if x["suppressed"] and x["peak_command_ratio"] <= limit + 1e-12]
    rule = f"smallest swept r with peak |u| <= {limit:g} u_max that suppresses the limit cycle"
    if rows and all(x.get("uncontrolled_amplitude_w_over_h", 1.0) < 0.1 * INITIAL_W_OVER_H for x in rows):
        rule = (f"smallest swept r with peak |u| <= {limit:g} u_max (the uncontrolled panel has no limit cycle "
                "at the case's flow: nothing to suppress)")
    if ok:
        best = min(ok, key=lambda x: x["r"])
        return {"r": best["r"], "rule": rule, "met": True}
    return {"r": FALLBACK_R, "rule": rule + f" (none met it: r = {FALLBACK_R:g}, the paper's weight)", "met": False}


def with_weight(active, setup, r: float):
    """The active design redesigned with weight ``r`` on u (same observer and sensors)."""
    w8 = lqr.energy_weights(setup.rom, active.lqr.weights.q_weight, float(r))
    return dataclasses.replace(active, lqr=lqr.design(active.plant, setup.rom, active.Ts, w8))
