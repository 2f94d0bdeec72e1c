"""Why the gain-scheduled active law fails at an envelope point: per-point diagnosis, measured.

    PYTHONPATH=$PWD python benchmarks/schedule_envelope_diagnosis.py DIR [--points LAM:T ...]

DIR is a design folder with ``envelope/envelope.json`` (``flutterquell envelope DIR``). Without
``--points`` it takes every point where the scheduled law (mode ``active``) fails: a
fluttering point within authority it does not suppress, or a do-no-harm failure. At each point
it measures, against the nominal plant of the envelope (the design's reduced model at the point):

* ``rho_blend``     spectral radius of the frozen linear closed loop of the blended law (the
                    firmware's bilinear tables at the point, :func:`design.schedule.interpolate`)
* ``rho_blend_tol`` its worst radius over the tolerance set (E x rho corners, ply draws, 0 and
                    1 extra sample of delay: :mod:`design.robustness`, the design's own set)
* ``rho_exact``, ``rho_exact_tol``: the same for a law designed at that exact point
                    (:func:`design.schedule.design_point`, the schedule's rule): interpolation
* runs in the nonlinear loop (compiled plant) from the uncontrolled limit cycle, as the envelope:
  ``fw``     the committed firmware (the envelope's run, reproduced);
  ``ref``    the blended law's Python reference (:class:`design.scheduled_law.ScheduledLaw`);
  ``nosat``  the same with u_max = 1e6 (no saturation: does the rail decide it?);
  ``small``  the blended law switched on at t = 5 Ts from the standard 0.01 h disturbance
             (amplitude dependence: linear region vs limit cycle);
  ``exact``  the exact-point law (u_max the design's) from the limit cycle.
The envelope gives the firmware the exact operating point as its scheduling inputs (no sensor
error: :mod:`harness.schedule_inputs`), so the scheduling readings play no part here.
Prints one line per point and writes ``--out`` (JSON).
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np


def _points(env: dict) -> list[tuple[float, float, str]]:
    unc = {(r["lambda"], r["temperature"]): r for r in env["points"] if r["mode"] == "uncontrolled"}
    out = []
    for r in env["points"]:
        if r["mode"] != "active":
            continue
        u = unc[(r["lambda"], r["temperature"])]
        why = []
        if u["state"] != "decay" and r.get("within_authority") and r["state"] != "decay":
            why.append("not suppressed within authority")
        if r.get("do_no_harm") not in (None, "ok"):
            why.append(f"do no harm: {r['do_no_harm']}")
        if why:
            out.append((r["lambda"], r["temperature"], "; ".join(why)))
    return out


def _short(o: dict) -> dict:
    return {k: o.get(k) for k in ("state", "amplitude_w_over_h", "max_command_ratio", "growth_per_cycle")}


def _candidates(ts, lam, T, r0, u_max, tp, Ad, Bd, C, D, s, sc, nominal) -> list:
    """Every candidate law of :class:`design.schedule._Candidates` at (lam, T): its nominal and
    worst tolerance radius, peak command for the standard disturbance, and its saturated run
    from the uncontrolled limit cycle."""
    from flutterquell.design import robustness, schedule
    from flutterquell.design.control_law import ActiveLaw
    from flutterquell.harness import engine
    cs = schedule._Candidates(schedule.at_point(ts, lam, T), r0)
    out = []
    for act, r, pn in cs.all():
        law = schedule._law_view(act)
        Phi = schedule.closed_loop(act.lqr.Ad, act.lqr.Bd, act.kalman.C, act.kalman.D, law)
        rho = schedule.spectral_radius(Phi)
        worst = max(rho, robustness.worst_radius(tp, law, robustness.DELAYS))
        peak = schedule.peak_command(Phi, cs.rom, Phi.shape[0], act.lqr.Bd.shape[1])
        fw = ActiveLaw(act.lqr.K, act.kalman.M, act.lqr.Ad, act.lqr.Bd, act.kalman.C, act.kalman.D, u_max,
                       act.y_offset)
        o, _ = engine.run_outcome("active", s, nominal.Ts, sc.t_on, sc.t_end, firmware=fw, sensors=nominal.sensors)
        out.append({"r_factor": r / r0, "noise_factor": pn / cs.act0.process_noise, "rho": rho, "rho_tol": worst,
                    "peak_command_ratio": peak, "run": _short(o)})
        print(f"   cand r x{r / r0:g} pn x{pn / cs.act0.process_noise:g}: rho {rho:.5f} tol {worst:.5f} "
              f"peak {peak:.3g} -> {o['state']} {o.get('amplitude_w_over_h') or 0:.3g}", flush=True)
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("design")
    ap.add_argument("--points", nargs="*", default=None, help="LAM:T points (default: the failing ones)")
    ap.add_argument("--out", default="schedule_envelope_diagnosis.json")
    ap.add_argument("--no-exact", action="store_true", help="skip the exact-point design")
    ap.add_argument("--candidates", action="store_true",
                    help="also run every candidate of the schedule's family (R_FACTORS x NOISE_FACTORS, "
                         "designed at the point) from the limit cycle, with its worst tolerance radius")
    args = ap.parse_args(argv)
    from flutterquell.design import robustness, schedule, suppression
    from flutterquell.design.control_law import ActiveLaw
    from flutterquell.design.scheduled_law import ScheduledLaw
    from flutterquell.harness import cluster, engine, operating_point
    folder = Path(args.design)
    env = json.loads((folder / "envelope" / "envelope.json").read_text())
    unc = {(r["lambda"], r["temperature"]): r for r in env["points"] if r["mode"] == "uncontrolled"}
    act_rows = {(r["lambda"], r["temperature"]): r for r in env["points"] if r["mode"] == "active"}
    if args.points:
        pts = []
        for s in args.points:
            lam, T = (float(x) for x in s.split(":"))
            key = min(unc, key=lambda k: abs(k[0] - lam) / lam + abs(k[1] - T) / 30.0)
            pts.append((key[0], key[1], "asked"))
    else:
        pts = _points(env)
    t0 = time.time()
    nominal, fw = cluster.materialise(cluster.payload(folder))
    d = nominal.design
    u_max, r0 = float(d["active"]["u_max"]), float(d["active"]["lqr"]["r_weight"])
    rec = d["schedule"]
    ts = schedule.thermal_setup(nominal.setup)
    tset = robustness.tolerance_set(ts, nominal.sensors)
    mu = float(ts.case.flow.mu_over_mach)
    ctx = SimpleNamespace(Ts=nominal.Ts, sensors=nominal.sensors)
    sch = schedule.Schedule(np.array(rec["lambda"]["breakpoints"]), np.array(rec["temperature"]["breakpoints"]),
                            rec["distribution"], [SimpleNamespace(**{k: np.asarray(p[k], float) for k in
                                                                    ("A", "B", "C", "D", "K", "M")})
                                                  for p in rec["points"]], int(rec["robust_index"]))
    print(f"# {folder}: {len(pts)} point(s); setup {time.time() - t0:.0f} s", file=sys.stderr, flush=True)
    rows = []
    for lam, T, why in pts:
        s = operating_point.setup_at(nominal.setup, lam, T)
        sc = suppression.scenario(s, nominal.Ts)
        row = {"lambda": lam, "temperature": T, "why": why, "uncontrolled": _short(unc[(lam, T)]),
               "envelope_active": _short(act_rows[(lam, T)]),
               "within_authority": act_rows[(lam, T)].get("within_authority"),
               "authority_basis": act_rows[(lam, T)].get("authority_basis"),
               "do_no_harm": act_rows[(lam, T)].get("do_no_harm")}
        Ad, Bd, C, D = schedule.nominal_plant(ts, ctx, lam, T)
        blend = schedule.interpolate(sch, lam, T)
        row["rho_open"] = schedule.spectral_radius(Ad)
        row["rho_blend"] = schedule.spectral_radius(schedule.closed_loop(Ad, Bd, C, D, blend))
        tp = robustness.plants(tset, lam, mu, T, nominal.Ts, nominal.sensors)
        row["rho_blend_tol"] = max(row["rho_blend"], robustness.worst_radius(tp, blend, robustness.DELAYS))
        runs = {}
        runs["fw"], _ = engine.run_outcome("active", s, nominal.Ts, sc.t_on, sc.t_end, firmware=fw,
                                           sensors=nominal.sensors, schedule=(lam, T))
        ref = ScheduledLaw(rec, u_max)
        ref.set_operating_point(lam, T)
        runs["ref"], _ = engine.run_outcome("active", s, nominal.Ts, sc.t_on, sc.t_end, firmware=ref,
                                            sensors=nominal.sensors)
        big = ScheduledLaw(rec, 1e6)
        big.set_operating_point(lam, T)
        runs["nosat"], _ = engine.run_outcome("active", s, nominal.Ts, sc.t_on, sc.t_end, firmware=big,
                                              sensors=nominal.sensors)
        small = ScheduledLaw(rec, u_max)
        small.set_operating_point(lam, T)
        t1 = 5 * nominal.Ts
        runs["small"], _ = engine.run_outcome("active", s, nominal.Ts, t1, t1 + (sc.t_end - sc.t_on), firmware=small,
                                              sensors=nominal.sensors)
        if not args.no_exact:
            try:
                pl = schedule.design_point(ts, lam, T, r0, u_max, tset)
                ex = SimpleNamespace(A=pl.A, B=pl.B, C=pl.C, D=pl.D, K=pl.K, M=pl.M)
                row["exact"] = {"law": pl.law, "r_weight": pl.r_weight,
                                "process_noise_fraction": pl.process_noise_fraction,
                                "admissible": pl.within_authority, "rho_design_worst": pl.rho_worst,
                                "peak_command_ratio": pl.peak_command_ratio}
                row["rho_exact"] = schedule.spectral_radius(schedule.closed_loop(Ad, Bd, C, D, ex))
                row["rho_exact_tol"] = max(row["rho_exact"], robustness.worst_radius(tp, ex, robustness.DELAYS))
                law = ActiveLaw(pl.K, pl.M, pl.A, pl.B, pl.C, pl.D, u_max, pl.y_offset)
                runs["exact"], _ = engine.run_outcome("active", s, nominal.Ts, sc.t_on, sc.t_end, firmware=law,
                                                      sensors=nominal.sensors)
            except Exception as e:        # a diagnosis: record why the exact design failed
                row["exact"] = {"error": f"{type(e).__name__}: {e}"}
        if args.candidates:
            row["candidates"] = _candidates(ts, lam, T, r0, u_max, tp, Ad, Bd, C, D, s, sc, nominal)
        row["runs"] = {k: _short(v) for k, v in runs.items()}
        rows.append(row)
        rs = " ".join(f"{k}={v['state']}/{(v['amplitude_w_over_h'] or 0):.3g}/{(v['max_command_ratio'] or 0):.2g}"
                      for k, v in row["runs"].items())
        print(f"{lam:7.1f} {T:6.2f} unc={row['uncontrolled']['state']}/{row['uncontrolled']['amplitude_w_over_h']:.3g} "
              f"auth={row['within_authority']}({row['authority_basis']}) rho_open={row['rho_open']:.5f} "
              f"blend={row['rho_blend']:.5f}/{row['rho_blend_tol']:.5f} "
              f"exact={row.get('rho_exact', float('nan')):.5f}/{row.get('rho_exact_tol', float('nan')):.5f} {rs} "
              f"[{why}] ({time.time() - t0:.0f} s)", flush=True)
    Path(args.out).write_text(json.dumps({"design": str(folder), "points": rows}, indent=1, default=float))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
