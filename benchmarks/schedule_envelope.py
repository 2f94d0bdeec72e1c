"""Envelope coverage of the fixed-gain and the gain-scheduled active law (issue 26), measured.

    PYTHONPATH=$PWD python benchmarks/schedule_envelope.py [DESIGN_DIR] --n 5 3 --grid 3 3

DESIGN_DIR (default the committed paper-single design) gives the single-point law; the schedule
is designed here on ``--grid`` breakpoints over the default ``[envelope]`` box with the same
weights (what ``[envelope] schedule = "scheduled"`` writes into design.json). At every point of
an ``--n`` envelope grid (the box ``flutterquell envelope`` uses) the panel runs uncontrolled
until t_on, then each law (its Python reference, the compiled plant) until t_end; the scheduled
law's operating point is set to the envelope point (the scheduling inputs follow it). Prints a
table and writes ``--out`` (JSON): per point the uncontrolled, fixed and scheduled states and
``within_authority``.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent


def _nonlinear_choice(nominal, sch, r0: float, u_max: float) -> None:
    """A prototype of a nonlinear choice rule (not the design's): at every grid node where the
    uncontrolled panel flutters, the candidate of the family whose run saturated at u_max from
    the uncontrolled limit cycle decays, then robust, then the smallest worst radius, replaces
    the node's law (admissible candidates only; the node keeps its law when none decays)."""
    import dataclasses

    from flutterquell.design import robustness, schedule, suppression
    from flutterquell.design.control_law import ActiveLaw
    from flutterquell.harness import engine, operating_point
    ts = schedule.thermal_setup(nominal.setup)
    tset = robustness.tolerance_set(ts, nominal.sensors)
    mu = float(ts.case.flow.mu_over_mach)
    for k, p in enumerate(sch.points):
        s = operating_point.setup_at(nominal.setup, p.lam, p.T)
        sc = suppression.scenario(s, nominal.Ts)
        off = ActiveLaw(0 * p.K, p.M, p.A, p.B, p.C, p.D, u_max, p.y_offset)
        unc, _ = engine.run_outcome("uncontrolled", s, nominal.Ts, sc.t_on, sc.t_end, firmware=off,
                                    sensors=nominal.sensors)
        if unc["state"] == "decay":
            continue
        cs = schedule._Candidates(schedule.at_point(ts, p.lam, p.T), r0)
        tp = robustness.plants(tset, p.lam, mu, p.T, nominal.Ts, nominal.sensors)
        best = None
        for act, r, pn in cs.all():
            law = schedule._law_view(act)
            Phi = schedule.closed_loop(act.lqr.Ad, act.lqr.Bd, act.kalman.C, act.kalman.D, law)
            rho = schedule.spectral_radius(Phi)
            if rho >= 1.0:
                continue
            peak = schedule.peak_command(Phi, cs.rom, Phi.shape[0], act.lqr.Bd.shape[1])
            if peak > u_max:
                continue
            worst = max(rho, robustness.worst_radius(tp, law, robustness.DELAYS))
            fw = ActiveLaw(act.lqr.K, act.kalman.M, act.lqr.Ad, act.lqr.Bd, act.kalman.C, act.kalman.D, u_max,
                           act.y_offset)
            o, _ = engine.run_outcome("active", s, nominal.Ts, sc.t_on, sc.t_end, firmware=fw,
                                      sensors=nominal.sensors)
            key = (o["state"] != "decay", not worst < 1.0, worst)
            if best is None or key < best[0]:
                best = (key, act, r, pn, rho, worst, peak)
        if best is None or best[0][0]:
            print(f"nonlinear choice: ({p.lam:g}, {p.T:.3g} K) no candidate recovers; kept", file=sys.stderr)
            continue
        _, act, r, pn, rho, worst, peak = best
        sch.points[k] = dataclasses.replace(p, A=act.lqr.Ad, B=act.lqr.Bd, C=act.kalman.C, D=act.kalman.D,
                                            K=act.lqr.K, M=act.kalman.M, y_offset=act.y_offset, q_s=act.q_eq,
                                            r_weight=float(r), rho_nominal=rho, rho_worst=worst,
                                            peak_command_ratio=peak, process_noise_fraction=float(pn))
        print(f"nonlinear choice: ({p.lam:g}, {p.T:.3g} K) r {p.r_weight:g} -> {r:g}, process noise "
              f"{p.process_noise_fraction:g} -> {pn:g}, worst {p.rho_worst:.5f} -> {worst:.5f}", file=sys.stderr,
              flush=True)


def _laws(nominal, grid, nonlinear: bool = False):
    from flutterquell.design import design_file, schedule, suppression
    from flutterquell.design.control_law import ActiveLaw
    from flutterquell.design.scheduled_law import ScheduledLaw
    from flutterquell.workflow import switch_on_runner
    a = nominal.design["active"]
    fixed = ActiveLaw(a["lqr"]["K"], a["observer"]["M"], a["discrete_model"]["A"], a["discrete_model"]["B"],
                      a["discrete_model"]["C"], a["discrete_model"]["D"], a["u_max"], a["observer"]["y_offset"])
    setup = nominal.setup
    act = suppression.design_active(setup, r_weight=float(a["lqr"]["r_weight"]))
    env = {"grid": list(grid), "schedule": "scheduled"}
    case = setup.case
    import dataclasses
    setup_env = dataclasses.replace(setup, case=dataclasses.replace(case, extra={**case.extra, "envelope": env}))
    sch = schedule.design(setup_env, act, say=lambda m: print(m, file=sys.stderr, flush=True),
                          switch_on_runner=switch_on_runner)
    if nonlinear:
        _nonlinear_choice(nominal, sch, float(a["lqr"]["r_weight"]), float(a["u_max"]))
    rec = json.loads(design_file.dumps(schedule.to_json(sch)))
    return fixed, ScheduledLaw(rec, float(a["u_max"])), rec


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("design", nargs="?", default=str(REPO / "firmware_c/generated/paper-single"))
    ap.add_argument("--n", type=int, nargs=2, default=(5, 3), help="envelope points (lambda, T)")
    ap.add_argument("--grid", type=int, nargs=2, default=(3, 3), help="schedule breakpoints (lambda, T)")
    ap.add_argument("--out", default="schedule_envelope.json")
    ap.add_argument("--choice", default="min-worst", choices=("design-weight", "min-worst"),
                    help="design.schedule.CHOICE: the candidate kept when none is robust")
    ap.add_argument("--ramps", action="store_true", help="also run ramp-lambda and ramp-temperature")
    ap.add_argument("--observer", default="design-first", choices=("design-first", "fastest", "min-worst"),
                    help="design.schedule.OBSERVER: the candidate kept among equally robust ones")
    ap.add_argument("--weight", default="min-worst", choices=("min-worst", "design-first"),
                    help="design.schedule.WEIGHT: the LQR weight kept among equally preferred robust candidates")
    ap.add_argument("--nonlinear-choice", action="store_true",
                    help="prototype: replace each fluttering node's law by a candidate that recovers the saturated "
                         "limit cycle (_nonlinear_choice)")
    ap.add_argument("--save-schedule", default=None, help="write the schedule record (JSON) here")
    args = ap.parse_args(argv)
    from flutterquell.design import schedule
    schedule.CHOICE = args.choice
    schedule.OBSERVER = args.observer
    schedule.WEIGHT = args.weight
    from flutterquell.design import suppression
    from flutterquell.harness import engine, envelope, operating_point
    t0 = time.time()
    nominal = operating_point.load_nominal(Path(args.design))
    fixed, sched, rec = _laws(nominal, args.grid, args.nonlinear_choice)
    if args.save_schedule:
        Path(args.save_schedule).write_text(json.dumps(rec))
    (l0, l1, nl), (T0, T1, nt) = envelope.default_grids(nominal, tuple(args.n))
    rows = []
    for lam in np.linspace(l0, l1, nl):
        for T in np.linspace(T0, T1, nt):
            s = operating_point.setup_at(nominal.setup, lam, T)
            sc = suppression.scenario(s, nominal.Ts)
            row = {"lambda": float(lam), "temperature": float(T)}
            for name, law in (("fixed", fixed), ("scheduled", sched)):
                if name == "scheduled":
                    row["schedule_status"] = sched.set_operating_point(lam, T)
                o, r = engine.run_outcome("active", s, nominal.Ts, sc.t_on, sc.t_end, firmware=law,
                                          sensors=nominal.sensors)
                row[name] = o
                if r is not None and "uncontrolled" not in row:
                    row["uncontrolled"] = envelope._uncontrolled(r)
            row.setdefault("uncontrolled", {"state": "divergent"})
            best = row["scheduled"] if row["scheduled"]["state"] == "decay" else row["fixed"]
            v = envelope.authority_verdict(nominal, s, lam, T, row["uncontrolled"], best, sc.t_on, sc.t_end)
            row.update(v)
            row["within_authority_standard"] = bool((v["authority_peak_command_ratio"] or float("inf"))
                                                    <= float(nominal.design["active"]["u_max"]))
            rows.append(row)
            print(f"{lam:7.1f} {T:6.2f} unc={row['uncontrolled']['state']:9s} fixed={row['fixed']['state']:9s} "
                  f"sched={row['scheduled']['state']:9s} auth={row['within_authority']} ({row['authority_basis']}) "
                  f"({time.time() - t0:.0f} s)", flush=True)
    flutter = [r for r in rows if r["uncontrolled"]["state"] != "decay"]
    calm = [r for r in rows if r["uncontrolled"]["state"] == "decay"]
    summary = {k: sum(r[k]["state"] == "decay" for r in flutter) for k in ("fixed", "scheduled")}

    def worse(r, k):
        a, a0 = r[k].get("amplitude_w_over_h"), r["uncontrolled"].get("amplitude_w_over_h")
        return r[k]["state"] == "divergent" or (a is not None and a0 is not None and a > a0)
    for k in ("fixed", "scheduled"):
        summary[f"{k}_within_authority"] = sum(r[k]["state"] == "decay" for r in flutter if r["within_authority"])
        summary[f"{k}_harm_calm"] = sum(r[k]["state"] != "decay" for r in calm)
        summary[f"{k}_worse_fluttering"] = sum(worse(r, k) for r in flutter)
    summary.update({"fluttering": len(flutter), "calm": len(calm),
                    "fluttering_within_authority": sum(r["within_authority"] for r in flutter),
                    "authority_basis": {b: sum(r["authority_basis"] == b for r in flutter)
                                        for b in ("linear", "firmware", "nonlinear-run", None)},
                    "fluttering_within_standard_authority": sum(r["within_authority_standard"] for r in flutter),
                    "grid": list(args.grid), "envelope_points": list(args.n),
                    "schedule_verification": rec["verification"],
                    "schedule_laws": [p.get("law") for p in rec["points"]],
                    "schedule_worst_radius": [p.get("spectral_radius_worst") for p in rec["points"]]})
    if args.ramps:
        from flutterquell.harness import ramp
        summary["ramps"] = {f"{name}/{lname}": ramp.run_nominal(nominal, law, name)
                            for name in ramp.SCENARIOS for lname, law in (("fixed", fixed), ("scheduled", sched))}
    print(json.dumps(summary, indent=1))
    Path(args.out).write_text(json.dumps({"summary": summary, "points": rows}, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
