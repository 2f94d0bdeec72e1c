"""The ``flutterquell`` command line.

Every command takes a case file (TOML) or a built-in case name. Errors in the input are
reported as one line ``error: <what>: <why>`` with exit status 2; an analysis that cannot
produce a trustworthy answer exits with status 3. No traceback reaches the user.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from flutterquell.cli_campaign import add_parsers
from flutterquell.design.case import CaseError, builtin_cases, load_case
from flutterquell.design.errors import EXIT_CHECK_FAILED, FlutterquellError, exit_code_of, message_of


def _cmd_cases(args) -> int:
    cases = builtin_cases()
    width = max(len(n) for n in cases)
    for name, desc in sorted(cases.items()):
        print(f"{name:<{width}}  {desc}")
    return 0


def _format_analysis(r) -> str:
    lines = [f"case {r.case}: mesh {r.mesh[0]} x {r.mesh[1]}, {r.dofs} free DOFs, "
             f"modal basis {r.n_basis} modes"]
    for p in r.patches:
        lines.append(f"  patch {p['name']}: {p['elements']} elements, area {p['area_m2']:.5g} m^2, "
                     f"Cp {p['Cp_farad']:.4g} F, V_max {p['V_max']:.4g} V")
    lines.append("")
    lines.append("  mode  [m, n]   f short (Hz)   f open (Hz)")
    for i, (f, fo, lab) in enumerate(zip(r.frequencies_hz, r.open_circuit_frequencies_hz, r.mode_labels), 1):
        lines.append(f"  {i:>4}  [{lab[0]}, {lab[1]}]   {f:12.3f}   {fo:11.3f}")
    lines.append("")
    lines.append(f"  thermal buckling: uniform dT_cr = {r.dT_cr_uniform:.4g} K, "
                 f"sine T0_cr = {r.T0_cr_sine:.4g} K")
    th = r.thermal
    if th["distribution"] != "none":
        lines.append(f"  case temperature: {th['distribution']} amplitude {th['amplitude']:.4g} K "
                     f"({th['ratio_to_critical']:.3g} x critical)")
    if th["distribution"] != "none":
        lines.append(f"  static state: {r.equilibrium}, w/h = {r.static_w_over_h:.4g} at (0.75a, 0.5b), "
                     f"largest {r.static_w_max_over_h:.4g}")
    lines.append(f"  flutter (thermal load: {r.flutter_thermal_load}):")
    if r.lambda_divergence is not None:
        lines.append(f"    lambda_cr = {r.lambda_cr:.2f}: {r.instability} of the static state, before any flutter")
    else:
        lines.append(f"    lambda_cr = {r.lambda_cr:.2f} (undamped coalescence of modes "
                     f"{r.flutter_pair[0]} and {r.flutter_pair[1]}), f = {r.flutter_frequency_hz:.2f} Hz")
    if r.lambda_cr_unheated is not None and r.thermal["distribution"] != "none":
        lines.append(f"    unheated panel: lambda_cr = {r.lambda_cr_unheated:.2f}")
    lines.append(f"    lambda / lambda_cr = {r.lambda_over_lambda_cr:.3f}")
    if r.lambda_cr_damped is not None:
        f_d = "" if r.flutter_frequency_damped_hz is None else f", f = {r.flutter_frequency_damped_hz:.2f} Hz"
        lines.append(f"    lambda_cr_damped = {r.lambda_cr_damped:.2f} (mu/M = {r.mu_over_mach:g}){f_d}")
        q = r.lambda_over_lambda_cr_damped
        lines.append(f"    lambda / lambda_cr_damped = {q:.3f} "
                     + ("(> 1: the panel flutters)" if q > 1 else "(< 1: below the boundary, no flutter)"))
    return "\n".join(lines)


def _cmd_analyze(args) -> int:
    from flutterquell.design.analysis import analyze
    from flutterquell.design.case_sections import BASIS_MAX
    case = load_case(args.case)
    if not 2 <= args.basis <= BASIS_MAX:
        raise _option_error("--basis", f"the modal basis must have 2..{BASIS_MAX} modes (got {args.basis})")
    if args.out is not None:
        from flutterquell.design.run_folder import check_output_path
        check_output_path(args.out)            # before the analysis, not after
    result = analyze(case, n_basis=args.basis, sweep_points=61 if args.out else 0, shapes=bool(args.out))
    if args.out:
        from flutterquell.design import design_file
        from flutterquell.design.run_folder import check_output_path
        from flutterquell.workflow import analysis_record
        out = design_file.write_folder(check_output_path(args.out),
                                       {"analysis.json": design_file.dumps(analysis_record(case, result))})
        if not args.json:
            print(f"analysis written to {out / 'analysis.json'}")
    if args.json:
        d = result.to_json()
        for k in ("sweep", "mode_shapes", "geometry"):
            d.pop(k, None)
        print(json.dumps(d, indent=2))
    else:
        print(_format_analysis(result))
    return 0


def _write_history(path: str, hist) -> None:
    """Time history to CSV (header row) or .npz; the file is written whole or not at all."""
    import os
    import tempfile

    import numpy as np
    cols = {"t_s": hist.t, "tau": hist.tau, "w_over_h": hist.w_over_h[:, 0]}
    for j in range(hist.V.shape[1] if hist.V.ndim == 2 else 0):
        cols[f"V{j + 1}_volt"] = hist.V[:, j]
        cols[f"Q{j + 1}_coulomb"] = hist.Q[:, j]
    d = os.path.dirname(os.path.abspath(path))
    if path.endswith(".npz"):
        fd, tmp = tempfile.mkstemp(dir=d, suffix=".npz"); os.close(fd)
        np.savez(tmp, **cols)
    elif path.endswith(".csv"):
        fd, tmp = tempfile.mkstemp(dir=d, suffix=".csv"); os.close(fd)
        np.savetxt(tmp, np.column_stack(list(cols.values())), delimiter=",",
                   header=",".join(cols), comments="", fmt="%.10g")
    else:
        raise CaseError("--out", [("", f"{path}: the time history must be a .csv or .npz file")])
    os.replace(tmp, path)


def _option_error(option: str, reason: str) -> CaseError:
    return CaseError(option, [("", reason)])


def _check_simulate_options(args) -> None:
    """``--dt``, ``--tend``, ``--lambda``: finite and inside the bounds of a case's [simulation]."""
    from flutterquell.design.case_sections import DT_MAX_S, DT_MIN_S, T_MAX_S
    import math
    if not (math.isfinite(args.dt) and DT_MIN_S <= args.dt <= DT_MAX_S):
        raise _option_error("--dt", f"the plant step must be in [{DT_MIN_S:g}, {DT_MAX_S:g}] s (got {args.dt:g})")
    if args.tend is not None and not (math.isfinite(args.tend) and 0 < args.tend <= T_MAX_S):
        raise _option_error("--tend", f"the simulated time must be in (0, {T_MAX_S:g}] s (got {args.tend:g})")
    if args.lam is not None and not (math.isfinite(args.lam) and args.lam >= 0):
        raise _option_error("--lambda", f"must be a finite number >= 0 (got {args.lam:g})")


def _check_steps(t_end: float, dt: float) -> None:
    from flutterquell.design.case_sections import MAX_STEPS
    if t_end / dt > MAX_STEPS:
        raise _option_error("--tend", f"{t_end:g} s at dt = {dt:g} s is {t_end / dt:.3g} steps "
                                      f"(at most {MAX_STEPS:g}): shorten --tend or raise --dt")


def _engine_option(s, help_text="plant engine: c = the compiled plant (default), python = the numpy reference") -> None:
    s.add_argument("--engine", choices=("c", "python"), default="c", help=help_text)


def _cmd_simulate(args) -> int:
    from flutterquell.design import plant as plant_mod
    from flutterquell.design import simulate
    from flutterquell.workflow import plant_class as workflow_plant_class
    case = load_case(args.case)
    if args.out and not (args.out.endswith(".csv") or args.out.endswith(".npz")):
        raise CaseError("--out", [("", f"{args.out}: the time history must be a .csv or .npz file")])
    _check_simulate_options(args)
    setup = simulate.reduced_setup(case)
    if setup.basis_warning:
        print(f"warning: {case.name}: {setup.basis_warning}", file=sys.stderr)
    lam = case.flow.lambda_ if args.lam is None else args.lam
    plant_cls = plant_mod.ReducedPlant if args.engine == "python" else workflow_plant_class("c")
    p = plant_cls(setup.rom, lam, case.flow.mu_over_mach, dT=setup.dT, dt=args.dt)
    t_end = args.tend if args.tend is not None else simulate.default_t_end(setup)
    _check_steps(t_end, args.dt)
    hist = simulate.run(p, t_end)
    m = simulate.lco_metrics(hist.t, hist.w_over_h[:, 0], diverged=hist.diverged)
    result = {
        "case": case.name, "lambda": lam, "peak_w_over_h": m.peak_w_over_h,
        "lco_frequency_hz": m.frequency_hz, "state": m.state,
        "lambda_cr_reduced": setup.lambda_cr_reduced, "lambda_cr_reduced_damped": setup.lambda_cr_reduced_damped,
        "lambda_cr_full": setup.lambda_cr_full, "lambda_cr_full_damped": setup.lambda_cr_full_damped,
        "modes": setup.rom.labels,
        "mean_w_over_h": m.mean_w_over_h, "growth_per_cycle": m.growth_per_cycle,
        "cycles_measured": m.cycles, "t_end_s": float(hist.t[-1]), "dt_s": args.dt,
        "tau_end": float(hist.tau[-1]), "thermal_amplitude": setup.dT, "notes": m.notes,
        "basis_warning": setup.basis_warning,
        "engine": args.engine,
    }
    if args.out:
        _write_history(args.out, hist)
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        f = f"{m.frequency_hz:.2f} Hz" if m.frequency_hz else "-"
        print(f"case {case.name}: lambda = {lam:g}, short circuit, {len(setup.rom.labels)} modes "
              f"{setup.rom.labels}")
        print(f"  flutter boundary: full model {setup.lambda_cr_full:.2f}, reduced model "
              f"{setup.lambda_cr_reduced:.2f}")
        print(f"  response at (0.75a, 0.5b) after {hist.t[-1]:.3f} s (tau = {hist.tau[-1]:.1f}): "
              f"{m.state}, peak w/h = {m.peak_w_over_h:.4f}, frequency {f}")
        if args.out:
            print(f"  time history written to {args.out}")
    return 0


def harm_line(harm: dict) -> str:
    """One line on design.json ``passive.do_no_harm`` (:mod:`design.shunt_harm`)."""
    (l0, l1, nl), (t0, t1, nt) = harm["lambda"], harm["temperature"]
    where = f"lambda {l0:g}..{l1:g} x T {t0:g}..{t1:.3g} K ({nl} x {nt} nodes, linear)"
    if harm.get("scheduled"):
        n = harm["harmed_nodes"]
        return (f"passive: scheduled shunts over {where}: connected only where harmless (passive.schedule); "
                + (f"always connected they would harm {n} node(s)" if n else "always connected they harm none"))
    if not harm["satisfied"]:
        w = harm["worst_node"]
        return (f"passive: HARM: the shunts harm {harm['harmed_nodes']} node(s) of {where} (worst lambda "
                f"{w['lambda']:.4g}, T {w['temperature']:.3g} K: growth {w['shunt_growth_1_s']:+.3g} 1/s against "
                f"{w['open_growth_1_s']:+.3g} uncontrolled)")
    moved = ""
    if harm["constrained"]:
        u = harm["unconstrained"]
        moved = (f"; the tolerance-robust optimum (R {', '.join(f'{x:.4g}' for x in u['R_ohm'])} ohm, L "
                 f"{', '.join(f'{x:.4g}' for x in u['L_henry'])} H, worst-case zeta {u['zeta_min_worst']:.3g}) "
                 f"harmed {u['harmed_nodes']} node(s) and was moved")
    return f"passive: do no harm over {where}: satisfied{moved}"


def _cmd_design(args) -> int:
    from flutterquell import workflow
    from flutterquell.design import design_file
    from flutterquell.design.run_folder import check_output_path, folder_lock
    case = load_case(args.case)
    out = check_output_path(args.out)
    say = (lambda msg: print(f"  ... {msg}", file=sys.stderr)) if not args.json else None
    with folder_lock(out):
        d = workflow.design_step(case, out, progress=say, verify=not args.no_verify, engine=args.engine,
                                 with_analysis=True)
    if d.get("basis_warning"):
        print(f"warning: {case.name}: {d['basis_warning']}", file=sys.stderr)
    if args.json:
        print(json.dumps({"design": str(out / "design.json"), "shunts": d["shunts"],
                          "verification": d["verification"], "flutter": d["flutter"]}, indent=2))
        return 0
    print(f"case {case.name}: design written to {out / 'design.json'}")
    print(f"  reduced basis {len(d['model']['modes'])} modes; lambda_cr full {d['flutter']['lambda_cr_full']:.1f}, "
          f"reduced {d['flutter']['lambda_cr_reduced']:.1f}; design lambda {d['model']['lambda']:g}")
    a = d["active"]
    if a:
        print(f"  active: {len(a['observer']['sensors'])} sensor(s), {a['rate_hz']:.0f} Hz, "
              f"max |closed-loop z| {max(abs(complex(*p)) for p in design_file._plain(a['lqr']['poles'])):.5f}")
        stab = a.get("stabilisability") or {}
        for key, what in (("uncontrollable_stable_modes", "the patches cannot move"),
                          ("undetectable_stable_modes", "the sensors cannot see")):
            if stab.get(key):
                print(f"  modes {what} (stable at the case's lambda and temperature, accepted): "
                      + ", ".join(f"({r['mode'][0]}, {r['mode'][1]}) Re s = {r['eigenvalue'][0]:.3g} 1/s"
                                  for r in stab[key]))
    else:
        print("  active: none ([control] enabled = false): passive-only design")
    if (d.get("parts") or {}).get("schedule_note"):
        print(f"  schedule: {d['parts']['schedule_note']}")
    note = (d.get("parts") or {}).get("passive_note")
    if note:
        print(f"  passive: {note}")
    elif not d["shunts"]:
        print("  passive: none ([shunt] enabled = false): active-only design")
    dflt = (d.get("lqr_sweep") or {}).get("default")
    if dflt:
        print(f"  LQR weight r = {dflt['r']:.4g} ({dflt['rule']})")
    for s in d["shunts"]:
        print(f"  shunt {s['patch']} -> mode {s['mode']}: R = {s['R_ohm']:.4g} ohm, L = {s['L_henry']:.4g} H "
              f"(area {s['area_m2']:.4g} m^2, Cp {s['Cp_farad']:.4g} F, Cs {s['Cs_farad']:.4g} F, "
              f"tuned {s['electrical_frequency_hz']:.1f} Hz)")
    harm = (d.get("passive") or {}).get("do_no_harm")
    if harm:
        print(f"  {harm_line(harm)}")
        if not harm["satisfied"]:
            print(f"warning: {case.name}: the shunts harm the panel in the envelope box ([shunt] allow_harm = true): "
                  f"{harm.get('note', '')}", file=sys.stderr)
    v = d["verification"]
    for mode in ("active", "passive"):
        if mode in v:
            m = v[mode]
            st = "-" if m["settling_cycles"] is None else f"{m['settling_cycles']:.0f}"
            cur = "" if "max_current_ratio" not in m else (
                f", max |I/I_limit| {m['max_current_ratio']:.3f}" + (" (limited)" if m.get("current_limited") else ""))
            print(f"  {mode:7s}: w/h peak {m['uncontrolled_peak_w_over_h']:.4f} -> {m['controlled_peak_w_over_h']:.4f} "
                  f"(oscillation {m['uncontrolled_amplitude_w_over_h']:.4f} -> "
                  f"{m['controlled_amplitude_w_over_h']:.4f}, "
                  f"{-m['amplitude_reduction_percent']:+.1f} %), settling {st} cycles, "
                  f"max |V/Vmax| {m['max_command_ratio']:.3f}{cur}")
    return 0


def _run_dir(path) -> Path:
    """A run folder argument: it exists and holds design.json (exit 2 otherwise)."""
    out = Path(path)
    if not (out / "design.json").is_file():
        raise CaseError(str(out), [("", "no design.json here (run flutterquell design CASE --out DIR)")])
    return out


def _cmd_codegen(args) -> int:
    from flutterquell import workflow
    from flutterquell.design.run_folder import folder_lock
    with folder_lock(_run_dir(args.dir)) as run:
        numeric_type = args.type or workflow.target_numeric_type(run)
        say = None
        if numeric_type == "fixed" and args.ranges is None:
            say = (lambda msg: print(f"  ... signal ranges: {msg}", file=sys.stderr))
        out = workflow.codegen_step(run, numeric_type, args.prefix, ranges=args.ranges, progress=say)
    why = "" if args.type else ", the [target] core's type"
    print(f"firmware ({numeric_type}{why}) written to {out}")
    for line in workflow.codegen_estimate(run, out):
        print(line)
    return 0


def _cmd_sil(args) -> int:

    from flutterquell import workflow
    from flutterquell.design.run_folder import folder_lock
    out = _run_dir(args.dir)
    say = None if args.json else (lambda msg: print(f"  ... {msg}", file=sys.stderr))
    with folder_lock(out):
        res = workflow.sil_step(out, quick=args.quick, progress=say, engine=args.engine)
    if args.json:
        print(json.dumps(res, indent=2))
    else:
        print(workflow.verdict_table(res))
        print(f"results written to {out / 'sil' / 'results.json'}")
    return 0 if all(s["passed"] for s in res["scenarios"]) else 1


def _cmd_pil(args) -> int:
    from flutterquell.harness import consistency
    from flutterquell.harness.pil.qemu import main_pil
    base = Path(args.dir)
    if (base / "design.json").is_file() and (base / "firmware").is_dir():
        consistency.check_firmware(base / "firmware", base)     # a run folder: its firmware is its design's
    elif (base / "manifest.json").is_file():
        consistency.read_manifest(base)                          # a firmware folder: a valid manifest
    return main_pil(args.dir, args.machine)


def _cmd_firmware(args) -> int:

    from flutterquell import workflow
    from flutterquell.harness import firmware_eval
    from flutterquell.design.run_folder import folder_lock
    out = _run_dir(args.dir)
    say = None if args.json else (lambda msg: print(f"  ... {msg}", file=sys.stderr))
    with folder_lock(out):
        res = workflow.firmware_step(out, progress=say, types=args.types, ranges=args.ranges)
    bad = firmware_eval.failures(res) + firmware_eval.timing_failures(res, firmware_eval.deployed_types(out))
    if args.json:
        print(json.dumps(res, indent=2))
    else:
        print(firmware_eval.format_table(res))
        print(firmware_eval.format_timing(res))
        for b in bad:
            print(f"not passed: {b.splitlines()[0]}")
        if any(b.startswith("timing:") for b in bad):
            print(f"  {firmware_eval.timing_advice(res, out)}")
        print(f"results written to {out / firmware_eval.FILENAME} (firmware in {out / firmware_eval.TYPES_DIRNAME})")
    return 1 if bad else 0


def _cmd_report(args) -> int:
    from flutterquell.design.run_folder import folder_lock
    from flutterquell.harness.consistency import check_run_folder
    from flutterquell.report import main_report
    out = _run_dir(args.dir)
    if args.check:
        from flutterquell.report.freshness import describe, stale
        items = stale(out)
        if items is None:
            print(f"{out}: no report with a record of its inputs (report/inputs.json); "
                  f"`flutterquell report {out}` writes one")
            return 1
        print(f"{out}: report stale: {describe(items)}" if items else f"{out}: report up to date")
        return 1 if items else 0
    with folder_lock(out):
        check_run_folder(out)                 # refuse results that are not this design's
        return main_report(out) if args.time is None else main_report(out, time=args.time)


def _run_steps(case, out: Path, args) -> tuple[dict, dict | None]:
    """The six steps in ``out`` (each one's stale outputs, and those after it, removed first)."""
    from flutterquell import workflow
    steps = [s for s in workflow.STEPS if (s != "campaign" or getattr(args, "campaign", 0))
             and (s != "envelope" or getattr(args, "envelope", False))]
    try:
        from tqdm import tqdm
        bar = tqdm(steps, desc=case.name, unit="step", file=sys.stderr)
    except ImportError:                                   # progress display is optional
        bar = steps
    results, fw_eval = {}, None
    for step in bar:
        if hasattr(bar, "set_postfix_str"):
            bar.set_postfix_str(step)
        try:
            workflow.clear_from(out, step)
            if step == "analyze":
                workflow.analyze_step(case, out)
            elif step == "design":
                workflow.design_step(case, out)
            elif step == "codegen":
                workflow.codegen_step(out, args.type)
            elif step == "sil":
                results = workflow.sil_step(out, quick=args.quick)
            elif step == "firmware":               # the deployed type only: `flutterquell firmware` does all
                fw_eval = workflow.firmware_step(out, types=(args.type,))
            elif step in ("envelope", "campaign"):
                summary = workflow.robustness_step(step, out, args.campaign)
                if step == "campaign" and isinstance(summary, dict):
                    results = {**results, "campaign_errors": int(summary.get("errors") or 0)}
                if step == "envelope" and isinstance(summary, dict):
                    from flutterquell.harness.envelope import failed as envelope_failed
                    results = {**results, "envelope_failed": envelope_failed(summary)}
            else:
                workflow.report_step(out)
        except (FlutterquellError, ValueError, RuntimeError, OSError) as e:
            print(f"completed steps are kept in {out}", file=sys.stderr)
            err = workflow.StepError(step, message_of(e), exit_code=exit_code_of(e))
            err.args = (f"{step} failed: {message_of(e)}",)
            raise err from None
    return results, fw_eval


def _cmd_run(args) -> int:
    from flutterquell import workflow
    from flutterquell.design.case_sections import section
    from flutterquell.design.run_folder import check_output_path, folder_lock
    case = load_case(args.case)
    if args.type is None:                                 # the target core's type (float on the Cortex-M4F)
        args.type = section(case, "target").numeric_type()
    out = check_output_path(args.out or f"runs/{case.name}")
    with folder_lock(out):
        results, fw_eval = _run_steps(case, out, args)
    print(workflow.verdict_table(results))
    failed = [s["name"] for s in results.get("scenarios", []) if not s["passed"]]
    if failed:
        print(f"{len(failed)} SIL scenario(s) did not meet their criterion: {', '.join(failed)} "
              "(see the report)")
    bad = []
    if fw_eval is not None:
        from flutterquell.harness.firmware_eval import (NUMERIC_TYPES, deployed_types, failures, format_timing,
                                                        timing_failures)
        print(format_timing(fw_eval))
        bad = failures(fw_eval) + timing_failures(fw_eval, deployed_types(out))
        if bad:
            print(f"firmware per numeric type: {len(bad)} check(s) did not pass: "
                  + "; ".join(b.splitlines()[0] for b in bad) + " (see the report)")
            if any(b.startswith("timing:") for b in bad):
                from flutterquell.harness.firmware_eval import timing_advice
                print(f"  {timing_advice(fw_eval, out)}")
        else:
            print(f"firmware ({', '.join(fw_eval['types'])}): host test, PIL runs and timing budget passed")
        rest = [t for t in NUMERIC_TYPES if t not in fw_eval["types"]]
        if rest:
            print(f"not run: the firmware in {', '.join(rest)} (`flutterquell firmware {out}` evaluates "
                  "every numeric type)")
    for b in results.get("envelope_failed") or []:
        print(f"envelope ({out / 'envelope'}): {b} (see the report)")
    print(f"report:   {out / 'report' / 'report.html'} (and report.pdf)")
    print(f"firmware: {out / 'firmware'}")
    for line in workflow.next_steps(out, envelope=getattr(args, "envelope", False),
                                    campaign=bool(getattr(args, "campaign", 0))):
        print(line)
    if results.get("campaign_errors"):          # as `flutterquell campaign`: unevaluable samples are exit 3
        print(f"error: campaign: {results['campaign_errors']} sample(s) could not be evaluated (their 'error' is "
              f"in {out / 'campaign' / 'samples.jsonl'}; not counted as failures)", file=sys.stderr)
        return 3
    return EXIT_CHECK_FAILED if failed or bad or results.get("envelope_failed") else 0


def build_parser() -> argparse.ArgumentParser:
    """The argument parser: one subcommand per step (others add theirs here)."""
    p = argparse.ArgumentParser(prog="flutterquell", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)
    s = sub.add_parser("cases", help="list the built-in cases")
    s.set_defaults(func=_cmd_cases)
    s = sub.add_parser("analyze", help="modes, thermal buckling and flutter boundary of a case")
    s.add_argument("case", help="case file (TOML) or built-in case name")
    s.add_argument("--json", action="store_true", help="print one JSON object")
    s.add_argument("--basis", type=int, default=40, help="modal basis size for flutter (default 40)")
    s.add_argument("--out", default=None, help="also write DIR/analysis.json (with sweeps, mode shapes)")
    s.set_defaults(func=_cmd_analyze)
    s = sub.add_parser("simulate", help="uncontrolled (short-circuit) nonlinear response of a case")
    s.add_argument("case", help="case file (TOML) or built-in case name")
    s.add_argument("--tend", type=float, default=None, help="simulated time, s (default: 120 cycles of mode 1)")
    s.add_argument("--dt", type=float, default=1e-4, help="Newmark step, s (default 1e-4)")
    s.add_argument("--lambda", dest="lam", type=float, default=None, help="override the case's lambda")
    s.add_argument("--json", action="store_true", help="print one JSON object")
    s.add_argument("--out", default=None, help="write the time history to FILE (.csv or .npz)")
    _engine_option(s)
    s.set_defaults(func=_cmd_simulate)
    s = sub.add_parser("design", help="active (LQR + observer) and passive (R-L shunt) suppression design")
    s.add_argument("case", help="case file (TOML) or built-in case name")
    s.add_argument("--out", required=True, help="output folder (DIR/design.json)")
    s.add_argument("--no-verify", action="store_true", help="skip the nonlinear-plant check")
    _engine_option(s)
    s.add_argument("--json", action="store_true", help="print a JSON summary")
    s.set_defaults(func=_cmd_design)
    s = sub.add_parser("codegen", help="generate the C firmware of a design folder into DIR/firmware/")
    s.add_argument("dir", help="design folder (with design.json)")
    s.add_argument("--type", choices=("double", "float", "fixed"), default=None,
                   help="numeric type (default: the [target] core's: float on the cortex-m4f, fixed on the "
                        "cortex-m3, double on the host; fixed: 32-bit Q-format, integer only)")
    s.add_argument("--prefix", default=None, help="C symbol prefix (default from the case name)")
    s.add_argument("--ranges", default=None, metavar="FILE",
                   help="fixed: signal ranges to scale from (a signal_ranges.json, or a firmware folder); "
                        "default: measured now by the SIL scenarios with the reference law")
    s.set_defaults(func=_cmd_codegen)
    s = sub.add_parser("sil", help="software-in-the-loop scenarios of DIR (design.json + firmware/)")
    s.add_argument("dir", help="design folder")
    s.add_argument("--json", action="store_true", help="print the results as JSON")
    s.add_argument("--quick", action="store_true", help="only the nominal scenarios")
    _engine_option(s, "loop engine: c = the compiled loop with the firmware linked in (default), python = the "
                      "numpy loop calling the firmware's cffi build; both step the compiled plant, so they agree "
                      "bit for bit (docs/explanation/sil-engine-agreement.md)")
    s.set_defaults(func=_cmd_sil)
    s = sub.add_parser("pil", help="processor-in-the-loop: DIR/firmware on an emulated Cortex-M (QEMU)")
    s.add_argument("dir", help="design folder (with firmware/) or a firmware folder")
    s.add_argument("--machine", action="append", choices=("mps2-an386", "mps2-an385"), default=None,
                   help="QEMU board (repeatable): mps2-an386 = Cortex-M4F, mps2-an385 = Cortex-M3 without FPU "
                        "(default: both for fixed-point firmware, mps2-an386 otherwise)")
    s.set_defaults(func=_cmd_pil)
    s = sub.add_parser("firmware", help="the firmware of DIR in every numeric type: host test, back-to-back "
                                        "error, instruction counts, PIL (DIR/firmware_eval.json)")
    s.add_argument("dir", help="run folder (with design.json)")
    s.add_argument("--type", dest="types", action="append", choices=("double", "float", "fixed"), default=None,
                   help="numeric type (repeatable; default all three)")
    s.add_argument("--ranges", default=None, metavar="FILE",
                   help="fixed: signal ranges to scale from (default: DIR/firmware/signal_ranges.json when "
                        "firmware/ is fixed point, else measured by the SIL scenarios)")
    s.add_argument("--json", action="store_true", help="print the results as JSON")
    s.set_defaults(func=_cmd_firmware)
    s = sub.add_parser("report", help="write DIR/report/report.html and report.pdf from the results in DIR")
    s.add_argument("dir", help="run folder")
    s.add_argument("--time", choices=("s", "tau"), default=None,
                   help="time axis of the time histories: seconds or the paper's tau = omega0 t "
                        "(default: the case's [report] time, else s)")
    s.add_argument("--check", action="store_true",
                   help="write nothing: say whether an input changed since the report (exit 1 if stale)")
    s.set_defaults(func=_cmd_report)
    s = sub.add_parser("run", help="analyze -> design -> codegen -> sil -> firmware (the --type built) -> report "
                                   "in one folder")
    s.add_argument("case", nargs="?", default="paper-single", help="case file or built-in name (default paper-single)")
    s.add_argument("--out", default=None, help="run folder (default runs/<case>)")
    s.add_argument("--type", choices=("double", "float", "fixed"), default=None,
                   help="firmware numeric type (default: the [target] core's: float on the cortex-m4f, fixed on "
                        "the cortex-m3, double on the host)")
    s.add_argument("--quick", action="store_true", help="only the nominal SIL scenarios")
    s.add_argument("--campaign", type=int, default=0, metavar="N", help="also a Monte-Carlo campaign of N samples")
    s.add_argument("--envelope", action="store_true", help="also a small flight envelope (5 x 2 points, Dask)")
    s.set_defaults(func=_cmd_run)
    add_parsers(sub)                                      # envelope, campaign
    from flutterquell.cli_map import add_parser as add_map_parser
    add_map_parser(sub)
    from flutterquell.harness.fmu.units import add_parser as add_fmu_parser
    add_fmu_parser(sub)
    return p


INTERRUPTED = 130
"""Exit status after Ctrl-C (128 + SIGINT, the shells' convention)."""


def main(argv=None) -> int:
    """Run one command; every error becomes one ``error:`` line and its exit status.

    The exit statuses are those of :mod:`flutterquell.design.errors` (0 ok, 1 a check failed,
    2 bad input, 3 analysis failed, 4 design impossible); this is the only place they are mapped.
    """
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (FlutterquellError, ValueError, RuntimeError, OSError) as e:
        print(f"error: {message_of(e)}", file=sys.stderr)
        return exit_code_of(e)
    except KeyboardInterrupt:
        print("interrupted (Ctrl-C)", file=sys.stderr)
        return INTERRUPTED

if __name__ == "__main__":
    sys.exit(main())
