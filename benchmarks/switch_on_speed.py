"""The design's saturated switch-on runs: the Python law against the C law, one process against
the cores (``harness.local_runs``), on one batch of ``schedule.SWITCH_ON_CHUNK`` candidate
laws at a fluttering paper-single point. Prints a table with the ratios against the first row,
all rows measured in this process, and checks that every row gives the same verdicts.

    PYTHONPATH=$PWD python benchmarks/switch_on_speed.py [--lam 470] [--temperature 15]
"""
from __future__ import annotations

import argparse
import os
import time


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default="paper-single")
    ap.add_argument("--lam", type=float, default=470.0)
    ap.add_argument("--temperature", type=float, default=15.0)
    a = ap.parse_args(argv)

    from flutterquell.design import schedule, simulate, suppression
    from flutterquell.design.case import load_case
    from flutterquell.harness import cluster, engine, local_runs
    setup = simulate.reduced_setup(load_case(a.case))
    act = suppression.design_active(setup)
    ts = schedule.thermal_setup(setup)
    sp = schedule.at_point(ts, a.lam, a.temperature)
    sc = suppression.scenario(sp, act.Ts)
    n = schedule.SWITCH_ON_CHUNK
    runs = [{"setup": sp, "Ts": act.Ts, "t_on": sc.t_on, "t_end": sc.t_end}] * n
    r0 = float(act.lqr.weights.r_weight)

    def laws():
        out = []
        for k in range(n):
            lw = suppression.design_active(ts, r_weight=r0 * 10.0 ** (k / 4.0 - 2.0)).law()
            lw.u_max = float(act.u_max)
            out.append(lw)
        return out

    def python_one():
        with cluster.single_thread():
            return [o for o, _ in engine.run_outcomes("active", runs, laws=laws(), sensors=act.sensors)]

    def c_in(workers: int):
        def run():
            os.environ[local_runs.WORKERS_ENV] = str(workers)
            return local_runs.run_outcomes("active", runs, laws(), act.sensors)
        return run

    rows = [("Python law, one process", python_one), ("C law, one process", c_in(1)),
            (f"C law, {local_runs.workers()} worker processes", c_in(local_runs.workers()))]
    c_in(local_runs.workers())()                      # the pool started and the modules built
    lane_steps = n * round(sc.t_end / act.Ts)
    print(f"{a.case} at lambda {a.lam:g}, T {a.temperature:g} K: {n} saturated switch-on runs of "
          f"{sc.t_end:.3f} s at {1 / act.Ts:.0f} Hz ({lane_steps} lane-steps)")
    print(f"{'runner':36s} {'wall s':>8s} {'ratio':>7s} {'us / lane-step':>15s}  states")
    base, states = None, None
    for name, f in rows:
        t0 = time.perf_counter()
        out = f()
        wall = time.perf_counter() - t0
        base = base or wall
        st = [o["state"] for o in out]
        states = states or st
        print(f"{name:36s} {wall:8.2f} {base / wall:7.2f} {1e6 * wall / lane_steps:15.1f}  "
              f"{sum(s == 'decay' for s in st)} decay / {len(st)}" + ("" if st == states else "  DIFFERENT VERDICTS"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
