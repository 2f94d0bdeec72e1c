"""The ``flutterquell`` command line.

Every command takes a case file (TOML) or a built-in case name. Errors in the input are
reported as one line ``error: <what>: <why>`` with exit status 2; an analysis that cannot
produce a trustworthy answer exits with status 3. No traceback reaches the user.
"""
from __future__ import annotations

import argparse
import json
import sys

from design.case import CaseError, builtin_cases, load_case
from design.linear import AnalysisError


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
    lines.append(f"  flutter (thermal load: {r.flutter_thermal_load}):")
    lines.append(f"    lambda_cr = {r.lambda_cr:.2f} (undamped coalescence of modes "
                 f"{r.flutter_pair[0]} and {r.flutter_pair[1]}), f = {r.flutter_frequency_hz:.2f} Hz")
    if r.lambda_cr_damped is not None:
        lines.append(f"    lambda_cr_damped = {r.lambda_cr_damped:.2f} (mu/M = {r.mu_over_mach:g}), "
                     f"f = {r.flutter_frequency_damped_hz:.2f} Hz")
    return "\n".join(lines)


def _cmd_analyze(args) -> int:
    from design.analysis import analyze
    case = load_case(args.case)
    result = analyze(case, n_basis=args.basis)
    if args.json:
        d = result.to_json()
        d.pop("sweep", None)
        print(json.dumps(d, indent=2))
    else:
        print(_format_analysis(result))
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="flutterquell", description=__doc__.splitlines()[0])
    sub = p.add_subparsers(dest="command", required=True)
    s = sub.add_parser("cases", help="list the built-in cases")
    s.set_defaults(func=_cmd_cases)
    s = sub.add_parser("analyze", help="modes, thermal buckling and flutter boundary of a case")
    s.add_argument("case", help="case file (TOML) or built-in case name")
    s.add_argument("--json", action="store_true", help="print one JSON object")
    s.add_argument("--basis", type=int, default=40, help="modal basis size for flutter (default 40)")
    s.set_defaults(func=_cmd_analyze)
    return p


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except CaseError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except AnalysisError as e:
        print(f"error: analysis failed: {e}", file=sys.stderr)
        return 3
    except OSError as e:
        print(f"error: {e.filename or ''}: {e.strerror}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
