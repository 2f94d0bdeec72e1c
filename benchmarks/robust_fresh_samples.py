"""Linear closed loop of the fixed-gain and the scheduled active law on FRESH campaign samples (issue 26).

    PYTHONPATH=$PWD python benchmarks/robust_fresh_samples.py [DESIGN_DIR] --samples 30 --seed 1 --grid 3 3

The schedule is designed here (as ``[envelope] schedule = "scheduled"`` writes it) over its own
tolerance set (E x rho corners and ``design.robustness.PLY_DRAWS`` ply-angle draws of seed
``robustness.DESIGN_SEED``). The check samples are drawn like the campaign's
(``harness.campaign.sample.draw``, default spec, seed ``--seed``: another stream): each sample's
perturbed structure (E, rho, ply angles, C_p) is projected on the design's basis, linearised at
the sample's (lambda, T) about its own equilibrium, and closed with each law (the scheduled one
interpolated at the sample's operating point) with the sample's extra delay. Prints, per law,
the samples unstable (spectral radius >= 1) and the worst radius, and the ratio to the fixed law.
``--cache FILE`` keeps the projected samples (pickle) between runs.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import time
import pickle
import sys
from pathlib import Path
from flutterquell.workflow import switch_on_runner

import numpy as np

REPO = Path(__file__).resolve().parent.parent


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("design", nargs="?", default=str(REPO / "firmware_c/generated/paper-single"))
    ap.add_argument("--samples", type=int, default=30)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--grid", type=int, nargs=2, default=(3, 3))
    ap.add_argument("--cache", default=None, help="pickle of projected samples (read and extended)")
    ap.add_argument("--out", default="robust_fresh_samples.json")
    ap.add_argument("--schedule", default=None, help="JSON of a design.json schedule record: reuse, do not design")
    args = ap.parse_args(argv)
    from flutterquell.design import design_file, robustness, schedule, statespace, suppression
    from flutterquell.design.control_law import ActiveLaw
    from flutterquell.design.scheduled_law import ScheduledLaw
    from flutterquell.design.sensors import output_matrices
    from flutterquell.harness import operating_point
    from flutterquell.harness.campaign import sample as campaign_sample, spec as campaign_spec
    nominal = operating_point.load_nominal(Path(args.design))
    a = nominal.design["active"]
    fixed = ActiveLaw(a["lqr"]["K"], a["observer"]["M"], a["discrete_model"]["A"], a["discrete_model"]["B"],
                      a["discrete_model"]["C"], a["discrete_model"]["D"], a["u_max"], a["observer"]["y_offset"])
    act = suppression.design_active(nominal.setup, r_weight=float(a["lqr"]["r_weight"]))
    case = nominal.setup.case
    env = {"grid": list(args.grid), "schedule": "scheduled"}
    setup_env = dataclasses.replace(nominal.setup,
                                    case=dataclasses.replace(case, extra={**case.extra, "envelope": env}))
    t_design = None
    if args.schedule and Path(args.schedule).is_file():
        rec = json.loads(Path(args.schedule).read_text())
    else:
        t0 = time.perf_counter()
        sch = schedule.design(setup_env, act, say=lambda m: print(m, file=sys.stderr, flush=True),
                              switch_on_runner=switch_on_runner)
        rec = json.loads(design_file.dumps(schedule.to_json(sch)))
        t_design = time.perf_counter() - t0
        if args.schedule:
            Path(args.schedule).write_text(json.dumps(rec))
    sched = ScheduledLaw(rec, float(a["u_max"]))
    spec = campaign_spec.CampaignSpec().resolved()
    cache = {}
    if args.cache and Path(args.cache).is_file():
        cache = pickle.loads(Path(args.cache).read_bytes())
    rows = []
    mu = case.flow.mu_over_mach
    for i in range(args.samples):
        p = campaign_sample.draw(nominal, spec, args.seed, i)
        key = (args.seed, i)
        if key not in cache:
            try:
                cache[key] = campaign_sample.plant_of(nominal, p).rom
            except (ValueError, RuntimeError) as e:
                rows.append({"id": i, "error": str(e)})
                continue
            if args.cache:
                Path(args.cache).write_bytes(pickle.dumps(cache))
        rom = cache[key]
        lam, T, d = p["lambda"], p["temperature"], int(p["extra_delay_samples"])
        q = statespace.equilibrium(rom, lam, T)
        pl = statespace.linearize(rom, lam, mu, T, q)
        Ad, Bd = statespace.discretize(pl.A, pl.B, nominal.Ts)
        C, D = output_matrices(act.sensors, rom, pl)
        sched.set_operating_point(lam, T)
        row = {"id": i, "lambda": lam, "temperature": T, "delay": d, "E": p["E_scale"], "rho": p["rho_scale"],
               "open": robustness.spectral_radius(Ad)}
        for name, law in (("fixed", fixed), ("scheduled", sched)):
            tab = schedule._Tables(law.Ad, law.Bd, law.C, law.D, law.K, law.M)
            row[name] = robustness.spectral_radius(robustness.closed_loop(Ad, Bd, C, D, tab, d))
        rows.append(row)
        print(f"{i:4d} lambda {lam:6.1f} T {T:5.2f} delay {d} sqrt(E/rho) {np.sqrt(p['E_scale'] / p['rho_scale']):.4f} "
              f"open {row['open']:.5f} fixed {row['fixed']:.5f} scheduled {row['scheduled']:.5f}", flush=True)
    ok = [r for r in rows if "error" not in r]
    summary = {"samples": len(rows), "evaluated": len(ok), "seed": args.seed, "grid": list(args.grid),
               "design_seconds": t_design, "tolerance_plants": rec["verification"]["tolerance_plants"]}
    print(f"\n{'law':10s} {'unstable':>10s} {'worst radius':>13s} {'ratio of unstable vs fixed':>27s}")
    n_fixed = sum(r["fixed"] >= 1.0 for r in ok)
    for name in ("fixed", "scheduled"):
        bad = sum(r[name] >= 1.0 for r in ok)
        worst = max((r[name] for r in ok), default=float("nan"))
        summary[name] = {"unstable": bad, "worst_spectral_radius": worst}
        ratio = f"{bad / n_fixed:.2f}" if n_fixed else "-"
        print(f"{name:10s} {bad:>6d}/{len(ok):<3d} {worst:13.5f} {ratio:>27s}")
    Path(args.out).write_text(json.dumps({"summary": summary, "rows": rows}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
