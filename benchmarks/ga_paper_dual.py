"""GA patch placement of paper-dual (the paper's Fig. 11 method) against the hand-placed stand-in.

Runs the genetic algorithm with the paper's settings (six elements per mode, population
600, crossover 0.6, mutation 0.03; seed 0) on the bare panel's modal forces, checks that it
reproduces the layout committed in ``design/cases/paper-dual.toml``, then designs both
layouts (active LQR + Kalman, passive shunts, verification in the nonlinear plant) and
prints a table with the ratios GA / stand-in. Writes ``docs/ga_paper_dual.json`` (the GA
convergence, both layouts, lambda_cr, suppression and shunt values) for the report.

Usage: ``python benchmarks/ga_paper_dual.py [--output docs/ga_paper_dual.json] [--no-verify]``
(a few minutes on a 2-core machine).
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import time
from pathlib import Path

from flutterquell.design.case import load_case
from flutterquell.design.designer import design_case
from flutterquell.design.patch_layout import apply_placement
from flutterquell.workflow import switch_on_runner

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_OUT = ROOT / "docs" / "ga_paper_dual.json"
GA_SETTINGS = {"method": "ga", "elements_per_patch": 6, "targets": [[1, 1], [2, 1]], "scheme": "passive",
               "population": 600, "crossover": 0.6, "mutation": 0.03, "generations": 200, "seed": 0}
"""The paper's GA (Fig. 11) and the seed the committed layout came from."""
STAND_IN = {"p11": [[3, 3], [4, 3], [5, 3], [3, 4], [4, 4], [5, 4]],
            "p21": [[0, 3], [1, 3], [2, 3], [0, 4], [1, 4], [2, 4]]}
"""The hand-placed stand-in paper-dual used before the GA layout (element (ix, iy), 8 x 8 mesh)."""


def with_layout(case, layout: dict):
    """The case with its patches moved to ``layout`` ({patch name: [[ix, iy], ...]})."""
    dA = case.dx * case.dy
    new = [dataclasses.replace(p, elements=tuple(tuple(e) for e in layout[p.name]), x=None, y=None,
                               area=len(layout[p.name]) * dA) for p in case.patches]
    extra = {k: v for k, v in case.extra.items() if k != "placement"}
    return dataclasses.replace(case, patches=tuple(new), extra=extra)


def summarise(design: dict) -> dict:
    """lambda_cr, suppression and shunt values of one design (from its design.json content)."""
    v = design.get("verification", {})
    keys = ("uncontrolled_peak_w_over_h", "controlled_amplitude_w_over_h", "amplitude_reduction_percent",
            "reduction_percent", "settling_cycles", "max_command_ratio")
    return {"flutter": design["flutter"],
            "frequencies_hz": [w / 6.283185307179586 for w in design["model"]["omega_rad_s"][:4]],
            "shunts": [{k: s[k] for k in ("patch", "mode", "R_ohm", "L_henry", "Cp_farad", "area_m2",
                                          "electrical_frequency_hz", "K2")} for s in design["shunts"]],
            "zeta_min": design["passive"]["zeta_min"],
            "active": {k: v["active"].get(k) for k in keys} if v else None,
            "passive": {k: v["passive"].get(k) for k in keys} if v else None}


def run(verify: bool = True) -> dict:
    """The GA, the check against the committed layout and both designs."""
    case = load_case("paper-dual")
    t0 = time.perf_counter()
    _, ga = apply_placement(dataclasses.replace(case, extra={**case.extra, "placement": dict(GA_SETTINGS)}))
    t_ga = time.perf_counter() - t0
    committed = {p.name: [list(e) for e in p.elements] for p in case.patches}
    same = all(sorted(committed[n]) == sorted(ga["patches"][n]) for n in committed)
    out = {"ga": {**ga, "settings": GA_SETTINGS, "time_s": t_ga, "matches_committed_case": same},
           "layouts": {"ga": ga["patches"], "stand_in": STAND_IN}, "designs": {}}
    for name, layout in (("ga", ga["patches"]), ("stand_in", STAND_IN)):
        t0 = time.perf_counter()
        d, _ = design_case(with_layout(case, layout), verify=verify, switch_on_runner=switch_on_runner)
        out["designs"][name] = {**summarise(d), "time_s": time.perf_counter() - t0}
    return out


def table(res: dict) -> str:
    """Markdown table GA vs stand-in with ratios (GA / stand-in)."""
    g, s = res["designs"]["ga"], res["designs"]["stand_in"]
    rows = [("lambda_cr full", g["flutter"]["lambda_cr_full"], s["flutter"]["lambda_cr_full"]),
            ("lambda_cr reduced", g["flutter"]["lambda_cr_reduced"], s["flutter"]["lambda_cr_reduced"]),
            ("shunt zeta_min", g["zeta_min"], s["zeta_min"])]
    for j in range(len(g["shunts"])):
        for k, unit in (("R_ohm", "ohm"), ("L_henry", "H"), ("K2", "")):
            rows.append((f"shunt {g['shunts'][j]['patch']} {k}", g["shunts"][j][k], s["shunts"][j][k]))
    for mode in ("active", "passive"):
        if g[mode]:
            for k in ("amplitude_reduction_percent", "settling_cycles", "max_command_ratio"):
                rows.append((f"{mode} {k}", g[mode][k], s[mode][k]))
    lines = ["| quantity | GA | stand-in | GA / stand-in |", "|---|---|---|---|"]
    for name, a, b in rows:
        fa = "-" if a is None else f"{a:.4g}"
        fb = "-" if b is None else f"{b:.4g}"
        ratio = f"{a / b:.3f}" if a is not None and b not in (None, 0) else "-"
        lines.append(f"| {name} | {fa} | {fb} | {ratio} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--output", type=Path, default=DEFAULT_OUT)
    ap.add_argument("--no-verify", action="store_true", help="skip the nonlinear verification runs")
    a = ap.parse_args(argv)
    res = run(verify=not a.no_verify)
    print(f"GA: fitness {res['ga']['fitness']:.4f} after {res['ga']['generations']} generations "
          f"({res['ga']['evaluations']} evaluations, {res['ga']['time_s']:.1f} s); "
          f"committed layout reproduced: {res['ga']['matches_committed_case']}")
    print(table(res))
    a.output.parent.mkdir(parents=True, exist_ok=True)
    a.output.write_text(json.dumps(res, indent=1, default=float) + "\n", encoding="utf-8")
    print(f"wrote {a.output}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
