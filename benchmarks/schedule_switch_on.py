"""The schedule's switch-on criterion (``[envelope] switch_on``): design time and what it changes.

    PYTHONPATH=$PWD nice python benchmarks/schedule_switch_on.py DESIGN_DIR OUT_DIR [--only-on]

DESIGN_DIR is a design folder (e.g. a copy of ``firmware_c/generated/paper-dual``). Its schedule
is designed again around the same single-point law (``design.suppression.design_active`` at the
design's r; the case's own ``[envelope]``, so the same box and auto grid), first with the linear
rule alone (``switch_on = false``, the baseline), then with the switch-on criterion, in this
process. OUT_DIR/design.json is DESIGN_DIR's with the switch-on schedule, and its double firmware
OUT_DIR/firmware/: give it to ``flutterquell envelope OUT_DIR``. Prints the design times (and their
ratio to the baseline), the grid, and per fluttering node the law the criterion kept against the
linear rule's.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path


def _design(nominal, act, on: bool):
    from flutterquell.design import schedule
    from flutterquell.workflow import switch_on_runner
    case = nominal.setup.case
    env = dict(case.extra.get("envelope") or {})
    env["switch_on"] = on
    setup = dataclasses.replace(nominal.setup, case=dataclasses.replace(case, extra={**case.extra, "envelope": env}))
    t0 = time.perf_counter()
    sch = schedule.design(setup, act, say=lambda m: print(m, flush=True), switch_on_runner=switch_on_runner)
    return sch, time.perf_counter() - t0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("design")
    ap.add_argument("out")
    ap.add_argument("--only-on", action="store_true", help="skip the linear-rule baseline")
    args = ap.parse_args(argv)
    from flutterquell.codegen.generate import main_codegen
    from flutterquell.design import design_file, schedule, suppression
    from flutterquell.harness import operating_point
    nominal = operating_point.load_nominal(Path(args.design))
    a = nominal.design["active"]
    act = suppression.design_active(nominal.setup, r_weight=float(a["lqr"]["r_weight"]))
    rows = []
    if not args.only_on:
        sch0, t_off = _design(nominal, act, False)
        rows.append(("linear rule (switch_on = false)", sch0, t_off))
    sch, t_on = _design(nominal, act, True)
    rows.append(("switch-on criterion", sch, t_on))
    base = rows[0][2]
    print(f"\n{'rule':34s} {'grid':>7s} {'design s':>9s} {'x baseline':>10s}")
    for name, s, t in rows:
        print(f"{name:34s} {len(s.lambdas):>3d} x {len(s.temps):<2d} {t:9.1f} {t / base:10.2f}")
    print(f"\n{'node (lambda, T K)':22s} {'linear rule: r, pn, robust, switch-on':42s} "
          f"{'kept: r, pn, robust, switch-on':40s}")
    for p in sch.points:
        rec = p.switch_on
        if rec is None:
            continue

        def fmt(c):
            return f"{c['r_weight']:.4g}, {c['process_noise_fraction']:.3g}, {c['robust']}, {c['states']}"
        print(f"({p.lam:7.1f}, {p.T:5.1f})      {fmt(rec['linear_choice']):42s} {fmt(rec['chosen']):40s}"
              f"{' (changed)' if rec['changed'] else ''}")
    v = sch.verification.get("switch_on", {})
    print(f"\nmidpoints: {v.get('midpoints')}, fluttering {v.get('fluttering')}, the blend decays at "
          f"{v.get('blend_decays')}, failing within authority {v.get('failing_within_authority')}")
    print(f"refinement: {sch.verification['refinement']['text']}")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    d = json.loads(design_file.dumps(nominal.design))
    d["schedule"] = json.loads(design_file.dumps(schedule.to_json(sch)))
    (out / "design.json").write_text(design_file.dumps(d))
    main_codegen(out, "double", None)
    print(f"written {out}/design.json and {out}/firmware/")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
