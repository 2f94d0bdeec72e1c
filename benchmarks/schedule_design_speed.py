"""Time of the gain-schedule design (design.schedule.design) against the straightforward
evaluation it replaced (tests/schedule_reference.py), in the same process, and whether both
keep the same law at every grid point.

    PYTHONPATH=$PWD python benchmarks/schedule_design_speed.py [--case paper-single] [--grid 3 3]

Prints, per stage, the seconds before and after and their ratio, then per grid point the law
each kept (weight, process noise, kind) and whether the tables are identical. The single-point
design both start from (FE model, basis, the design's own law) is built once and not timed.
"""
from __future__ import annotations

import argparse
import copy
import time

import numpy as np


def _timed(module, names, log, cpu):
    """Wrap ``module.name`` for each name so its wall time adds to ``log[name]``, its CPU time
    (the process's, every thread) to ``cpu[name]``."""
    saved = {}
    for name in names:
        f = getattr(module, name)
        saved[name] = f

        def wrap(*a, _f=f, _n=name, **k):
            t, c = time.perf_counter(), time.process_time()
            try:
                return _f(*a, **k)
            finally:
                log[_n] = log.get(_n, 0.0) + time.perf_counter() - t
                cpu[_n] = cpu.get(_n, 0.0) + time.process_time() - c
        setattr(module, name, wrap)
    return saved


def main(argv=None) -> int:
    from flutterquell.design import robustness, schedule, simulate, suppression
    from flutterquell.design.case import case_from_dict
    from tests import schedule_reference as reference
    from flutterquell.workflow import switch_on_runner
    from tests.helpers import builtin_dict
    ap = argparse.ArgumentParser()
    ap.add_argument("--case", default="paper-single")
    ap.add_argument("--grid", nargs=2, type=int, default=[3, 3])
    ap.add_argument("--no-before", action="store_true", help="time the fast design only")
    a = ap.parse_args(argv)
    d = copy.deepcopy(builtin_dict(a.case))
    d["envelope"] = {"grid": list(a.grid), "schedule": "scheduled"}
    case = case_from_dict(d, source=f"{a.case}.toml")
    setup = simulate.reduced_setup(case)
    act = suppression.design_active(setup)

    log, cpu = {}, {}
    saved = _timed(schedule, ["thermal_setup", "box", "grid_laws", "most_robust", "verify"], log, cpu)
    saved_r = _timed(robustness, ["tolerance_set"], log, cpu)
    t, c = time.perf_counter(), time.process_time()
    sch = schedule.design(setup, act, switch_on_runner=switch_on_runner)
    after_total, after_cpu = time.perf_counter() - t, time.process_time() - c
    for k, f in saved.items():
        setattr(schedule, k, f)
    for k, f in saved_r.items():
        setattr(robustness, k, f)
    def stages(x):
        return {"thermal load case and box": x["thermal_setup"] + x["box"], "tolerance set": x["tolerance_set"],
                "grid points": x["grid_laws"], "most robust set": x["most_robust"], "frozen check": x["verify"]}
    after, after_c = stages(log), stages(cpu)
    rows = []
    if not a.no_before:
        t, c = time.perf_counter(), time.process_time()
        ref, before, before_c = reference.design(setup, act)
        before_total, before_cpu = time.perf_counter() - t, time.process_time() - c
    else:
        ref, before, before_c, before_total, before_cpu = None, {}, {}, float("nan"), float("nan")
    print(f"{a.case}, grid {a.grid[0]} x {a.grid[1]}: schedule design, seconds (wall; CPU of the process)")
    print(f"{'stage':28s} {'before':>9s} {'after':>9s} {'ratio':>7s} {'CPU before':>11s} {'CPU after':>10s} "
          f"{'ratio':>7s}")
    nan = float("nan")
    for k in after:
        b, bc = before.get(k, nan), before_c.get(k, nan)
        rows.append((k, b, after[k]))
        print(f"{k:28s} {b:9.2f} {after[k]:9.2f} {b / after[k]:7.1f} {bc:11.2f} {after_c[k]:10.2f} "
              f"{bc / after_c[k]:7.1f}")
    print(f"{'total':28s} {before_total:9.2f} {after_total:9.2f} {before_total / after_total:7.1f} "
          f"{before_cpu:11.2f} {after_cpu:10.2f} {before_cpu / after_cpu:7.1f}")
    if ref is not None:
        print("\npoint (lambda, T)        before (r, noise, law)       after                        tables")
        same_all = True
        for p, q in zip(ref.points, sch.points):
            same = all(np.array_equal(getattr(p, k), getattr(q, k)) for k in ("A", "B", "C", "D", "K", "M"))
            same_all &= same and (p.r_weight, p.process_noise_fraction, p.law) == (q.r_weight, q.process_noise_fraction,
                                                                                  q.law)
            print(f"({p.lam:7.4g}, {p.T:6.4g})  ({p.r_weight:<5g} {p.process_noise_fraction:<8.3g} {p.law:4s})"
                  f"        ({q.r_weight:<5g} {q.process_noise_fraction:<8.3g} {q.law:4s})"
                  f"        {'identical' if same else 'DIFFER'}")
        vr, vs = ref.verification, sch.verification
        print(f"robust set {ref.robust_index} / {sch.robust_index}; frozen check stable {vr['stable']} / {vs['stable']}"
              f" of {vs['points']}, worst {vr['worst_spectral_radius']:.6f} / {vs['worst_spectral_radius']:.6f}")
        print("every point's law identical" if same_all and ref.robust_index == sch.robust_index else "LAWS DIFFER")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
