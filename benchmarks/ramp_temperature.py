"""Why a ramp scenario fails on a scheduled design (issue 26), measured on the Python side.

    PYTHONPATH=$PWD python benchmarks/ramp_temperature.py [DESIGN_DIR] [--scenario ramp-temperature]
                                                          [--tau 0.05] [--verify]

DESIGN_DIR (default the committed paper-single design). One process, the numpy reference plant
of :mod:`harness.ramp`, the ramp's laws (Python references; the firmware's blend is replayed
bit for bit by codegen.scheduled):

* the uncontrolled panel (the baseline of the ratio column);
* the scheduled law as designed (its ``y_offset`` the bilinear blend of the grid points');
* what-if: the same law with ``y_offset`` the panel's own static reading at the ramp's point
  (the interpolated static offset's error removed; clipped at the grid edge with ``--clip``);
* what-if: the same law with a slow reading-bias estimate on the innovation (time constant
  ``--tau`` s), the offset-free estimator the firmware does not have.

Then the frozen linear loop of the scheduled law along the ramp (status, spectral radius, the
static command for the interpolated y_offset's error) and the end point's authority;
``--verify`` adds the design's 4x-finer frozen check (static command included) of the schedule.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent


class Zero:
    """No control (the baseline)."""

    def reset(self):
        pass

    def step(self, y):
        return np.zeros(1)


def _laws(nominal, tau: float, clip: bool):
    from flutterquell.design import schedule
    from flutterquell.design.scheduled_law import ScheduledLaw
    d = nominal.design
    sch, u_max = d["schedule"], d["active"]["u_max"]
    T_hi = float(sch["temperature"]["hi"])
    lam_lo, lam_hi = float(sch["lambda"]["lo"]), float(sch["lambda"]["hi"])

    class ExactOffset(ScheduledLaw):
        def set_operating_point(self, lam, T, *a):
            st = super().set_operating_point(lam, T, *a)
            if clip:
                lam, T = min(max(lam, lam_lo), lam_hi), min(T, T_hi)
            self.y_offset = schedule.nominal_point(nominal.setup, nominal.Ts, nominal.sensors, lam, T)[1]
            return st

    alpha = nominal.Ts / tau

    class BiasEstimate(ScheduledLaw):
        def reset(self):
            super().reset()
            self.b = np.zeros(self.C.shape[0])

        def step(self, y):
            y = np.asarray(y, float)
            self.b = self.b + alpha * (y - self.y_offset - self.b - self.C @ self.xp - self.D @ self.u)
            yo = self.y_offset
            self.y_offset = yo + self.b
            u = super().step(y)
            self.y_offset = yo
            return u

    return [("uncontrolled", Zero()), ("scheduled (design)", ScheduledLaw(sch, u_max)),
            (f"what-if: exact static offset{' (clipped)' if clip else ''}", ExactOffset(sch, u_max)),
            (f"what-if: bias estimate, tau {tau * 1e3:g} ms", BiasEstimate(sch, u_max))]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("design_dir", nargs="?", default=str(REPO / "firmware_c" / "generated" / "paper-single"))
    ap.add_argument("--scenario", default="ramp-temperature")
    ap.add_argument("--tau", type=float, default=0.05)
    ap.add_argument("--clip", action="store_true", help="the exact-offset law clips its point to the grid")
    ap.add_argument("--verify", action="store_true", help="also the design's frozen check with the static command")
    a = ap.parse_args(argv)
    from flutterquell.design import schedule
    from flutterquell.design.scheduled_law import ScheduledLaw
    from flutterquell.harness import operating_point, ramp
    nominal = operating_point.load_nominal(a.design_dir)
    d = nominal.design
    if d.get("schedule") is None:
        print(f"{a.design_dir}: a fixed-gain design (no schedule)", file=sys.stderr)
        return 2
    T_ref = nominal.T_case if nominal.T_case > 0 else nominal.T_buckling
    lam_t, T_t = ramp.schedule_of(a.scenario, nominal.lam, T_ref, nominal.T_case)
    print(f"{a.scenario} on {a.design_dir}: lambda {lam_t(0):.4g} -> {lam_t(ramp.RAMP_S):.4g}, "
          f"T {T_t(0):.4g} -> {T_t(ramp.RAMP_S):.4g} K over {ramp.RAMP_S} s, then held {ramp.HOLD_S} s; grid lambda "
          f"{d['schedule']['lambda']['lo']:.4g}..{d['schedule']['lambda']['hi']:.4g}, T "
          f"{d['schedule']['temperature']['lo']:.4g}..{d['schedule']['temperature']['hi']:.4g} K\n")
    rows, base = [], None
    for name, law in _laws(nominal, a.tau, a.clip):
        t0 = time.perf_counter()
        o = ramp.run_nominal(nominal, law, a.scenario, keep=True, explain=False)
        t, w, u = o.pop("history")
        dep = ramp.departure(t, w, u, nominal.Ts)
        fin = o.get("final_amplitude_w_over_h", float("inf"))
        base = fin if base is None else base
        rows.append((name, o["state"], fin, fin / base, o.get("peak_w_over_h", float("nan")),
                     o.get("max_command_ratio", float("nan")), dep, time.perf_counter() - t0))
    print(f"{'law':<36} {'state':<10} {'final, h':>9} {'ratio':>7} {'peak, h':>8} {'max cmd':>8}  "
          f"{'departs (t, T, mean cmd before)':<34} {'wall, s':>7}")
    for name, st, fin, ratio, pk, cmd, dep, wall in rows:
        dtxt = "--" if dep is None else \
            f"{dep['t_s']:.2f} s, {T_t(dep['t_s']) / T_ref:.3f} x, {dep['command_mean'][0]:+.2f}"
        print(f"{name:<36} {st:<10} {fin:>9.3g} {ratio:>7.3g} {pk:>8.3g} {cmd:>8.3f}  {dtxt:<34} {wall:>7.1f}")

    print("\nfrozen linear loop of the scheduled law along the ramp (nominal plant about its static equilibrium)")
    print(f"{'t, s':>5} {'lambda':>7} {'T, K':>7} {'T/ref':>6} {'status':>6} {'radius':>9} {'open':>9} "
          f"{'static cmd':>10}  y_offset error / h")
    law = ScheduledLaw(d["schedule"], d["active"]["u_max"])
    for tk in np.linspace(0.0, ramp.RAMP_S, 11):
        lam, T = lam_t(tk), T_t(tk)
        (Ad, Bd, C, D), y_s = schedule.nominal_point(nominal.setup, nominal.Ts, nominal.sensors, lam, T)
        st = law.set_operating_point(lam, T)
        rho = schedule.spectral_radius(schedule.closed_loop(Ad, Bd, C, D, law))
        us = schedule.static_command(Ad, Bd, C, D, law, y_s - law.y_offset)[0]
        err = (y_s - law.y_offset) / nominal.setup.rom.h
        print(f"{tk:>5.1f} {lam:>7.4g} {T:>7.4g} {T / T_ref:>6.3f} {st:>6d} {rho:>9.6f} "
              f"{schedule.spectral_radius(Ad):>9.6f} {us:>+10.3f}  {np.array2string(err, precision=4)}")
    lam_e, T_e = lam_t(ramp.RAMP_S + ramp.HOLD_S), T_t(ramp.RAMP_S + ramp.HOLD_S)
    pk = schedule.authority_peak(nominal.setup, lam_e, T_e, float(d["active"]["lqr"]["r_weight"]))
    print(f"\nend point (lambda {lam_e:.4g}, T {T_e:.4g} K): the least peak command of a stabilising law for the "
          f"0.01 h disturbance {pk:.3f} of V_max (u_max {d['active']['u_max']:g}): "
          f"{'within' if pk <= d['active']['u_max'] else 'beyond'} authority")

    if a.verify:
        from types import SimpleNamespace
        s = d["schedule"]
        pts = [schedule.PointLaw(p["lambda"], p["temperature"], *(np.asarray(p[k], float) for k in
                                 ("A", "B", "C", "D", "K", "M", "y_offset", "q_s")), p["r_weight"],
                                 p["within_authority"], 0.0, 0.0, 0.0) for p in s["points"]]
        sch = schedule.Schedule(np.asarray(s["lambda"]["breakpoints"]), np.asarray(s["temperature"]["breakpoints"]),
                                s["distribution"], pts, int(s["robust_index"]))
        act = SimpleNamespace(Ts=nominal.Ts, sensors=nominal.sensors, u_max=float(d["active"]["u_max"]))
        t0 = time.perf_counter()
        v = schedule.verify(nominal.setup, act, sch)
        print(f"\nfrozen check {v['grid'][0]} x {v['grid'][1]} ({time.perf_counter() - t0:.0f} s): stable "
              f"{v['stable']} of {v['points']}, worst radius {v['worst_spectral_radius']:.6f}, worst static command "
              f"{v['worst_static_command']:.3f}, saturating at {len(v['static_command_saturates'])} points")
        for lam, T, us in v["static_command_saturates"]:
            print(f"  lambda {lam:.4g}, T {T:.4g} K: static command {us:.3f}")
        if v["static_command_saturates"]:
            print(schedule.static_warning(v, float(d["active"]["u_max"])))
    return 0


if __name__ == "__main__":
    sys.exit(main())
