"""A reduced-order gain-scheduled law against the full-order one (issues 26 and 27): the case
designed (no nonlinear verification) with ``[control] order = N`` added for each N, beside the
full-order law designed in the same process; the schedule's grid, authority, frozen check, grid
table bytes and design time, with ratios to the full-order law.

    nice python benchmarks/reduced_schedule.py                        # paper-single, 28 and 20 states
    nice python benchmarks/reduced_schedule.py --orders 28 --process-noise 0.001
    nice python benchmarks/reduced_schedule.py --orders 12 --basis envelope design-point --no-full
    nice python benchmarks/reduced_schedule.py --json

Minutes per order on paper-single (each is a whole schedule design; docs/explanation/reduced-order-laws.md).
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
import time
from importlib import resources
from pathlib import Path

from flutterquell.design.case import load_case
from flutterquell.design.designer import design_case
from flutterquell.workflow import switch_on_runner


def case_text(name: str, order, process_noise: float | None, basis: str = "envelope") -> str:
    """The built-in case's text with ``[control] order``, ``reduction_basis`` (and
    ``process_noise``) set."""
    text = resources.files("flutterquell.design").joinpath(f"cases/{name}.toml").read_text()
    keys = ([] if order == "full" else [f"order = {order}", f'reduction_basis = "{basis}"']) + \
        ([] if process_noise is None else [f"process_noise = {process_noise}"])
    if not keys:
        return text
    if "\n[control]\n" in text:
        return text.replace("\n[control]\n", "\n[control]\n" + "\n".join(keys) + "\n", 1)
    return text + "\n[control]\n" + "\n".join(keys) + "\n"


def measure(name: str, order, process_noise: float | None, tmp: Path, basis: str = "envelope",
            keep: Path | None = None) -> dict:
    """One design's row (``keep``: a folder the design is written to, for the firmware and SIL)."""
    src = tmp / f"{name}-{order}-{basis}.toml"
    src.write_text(case_text(name, order, process_noise, basis), encoding="utf-8")
    t0 = time.perf_counter()
    d, _ = design_case(load_case(str(src)), verify=False, switch_on_runner=switch_on_runner)
    dt = time.perf_counter() - t0
    if keep is not None:
        from flutterquell.design import design_file
        design_file.write_folder(keep / f"{name}-{order}-{basis}", {"design.json": design_file.dumps(d)})
    s, v = d["schedule"], d["schedule"]["verification"]
    nx = len(s["points"][0]["A"])
    return {"order": order, "basis": "full" if order == "full" else basis, "states": nx,
            "grid": [s["lambda"]["n"], s["temperature"]["n"]],
            "within_authority": sum(p["within_authority"] for p in s["points"]), "grid_points": len(s["points"]),
            "frozen_stable": v["stable"], "frozen_points": v["points"], "worst_radius": v["worst_spectral_radius"],
            "unstable_within_authority": len(v["unstable_within_authority"]),
            "harmed": len(v["unstable_where_uncontrolled_stable"]), "refinement": v["refinement"]["stopped"],
            "tables_bytes": v["flash"]["tables_bytes"],
            "point_bytes_double": v["flash"]["tables_bytes"]["double"] // len(s["points"]),
            "design_s": dt}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default="paper-single")
    ap.add_argument("--orders", nargs="+", type=int, default=[28, 20])
    ap.add_argument("--process-noise", type=float, default=None)
    ap.add_argument("--basis", nargs="+", choices=["envelope", "design-point"], default=["envelope", "design-point"],
                    help="the reduced orders' basis (each order is designed on each)")
    ap.add_argument("--no-full", action="store_true", help="leave out the full-order baseline row "
                    "(ratios are then to the first row)")
    ap.add_argument("--keep", type=Path, default=None, help="write each design.json under this folder")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        runs = ([] if args.no_full else [("full", "envelope")]) + [(o, b) for o in args.orders for b in args.basis]
        rows = [measure(args.case, o, args.process_noise, Path(tmp), b, args.keep) for o, b in runs]
    base = rows[0]
    for r in rows:
        r["point_bytes_vs_full"] = r["point_bytes_double"] / base["point_bytes_double"]
        r["tables_vs_full"] = r["tables_bytes"]["double"] / base["tables_bytes"]["double"]
        r["design_time_vs_full"] = r["design_s"] / base["design_s"]
    if args.json:
        print(json.dumps(rows, indent=1))
        return 0
    print(f"{args.case}, process_noise {args.process_noise or 'as built in'}")
    print(f"{'order':>6} {'basis':>12} {'grid':>6} {'auth':>6} {'frozen stable':>14} {'worst':>8} {'bad':>5} "
          f"{'tables B (double)':>18} {'/point':>7} {'x full':>7} {'design s':>9} {'x full':>7}")
    for r in rows:
        print(f"{r['states']:6d} {r['basis']:>12} {r['grid'][0]:>3}x{r['grid'][1]:<2} "
              f"{r['within_authority']:>3}/{r['grid_points']:<2} "
              f"{r['frozen_stable']:>6}/{r['frozen_points']:<7} {r['worst_radius']:8.5f} "
              f"{r['unstable_within_authority'] + r['harmed']:5d} {r['tables_bytes']['double']:18,d} "
              f"{r['point_bytes_double']:7,d} {r['point_bytes_vs_full']:7.3f} {r['design_s']:9.0f} "
              f"{r['design_time_vs_full']:7.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
