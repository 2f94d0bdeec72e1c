"""The timing targets of issue 27: utilisation of the controller period on the target cores, from
the cycle model (harness/pil/cycle_model.py: ARM's documented cycle counts, worst-case branches)
beside the one-cycle-per-instruction figure, and (a scheduled law) the step whose update blends
new tables (new scheduling inputs before every step), for paper-single (fixed and float on the Cortex-M4F
at 168 MHz, fixed on the Cortex-M3 at 72 MHz) and paper-dual.

Counted from QEMU's one-instruction-per-block execution trace (:mod:`harness.pil.target_instructions`)
of the committed firmware (the float build generated from the committed design.json).

    python benchmarks/target_speed.py                 # a few minutes (three to six QEMU traces)
    python benchmarks/target_speed.py --json
    python benchmarks/target_speed.py --cases paper-single
    python benchmarks/target_speed.py --cases paper-single --design DIR   # also a (reduced-order) design
                                                                          # folder, measured beside the
                                                                          # committed full-order law

``--design DIR``: a ``flutterquell design`` folder of paper-single with ``[control] order``; its
fixed and float firmware (``DIR/firmware`` when it is of that type, else generated here) are
measured on the same boards; the rows name the law's order, and the ratio column gives its
cycles over the committed full-order law's (same process, same boards).
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

from flutterquell.codegen.generate import generate
from flutterquell.harness.pil.target_instructions import measure_target

REPO = Path(__file__).resolve().parent.parent
CLOCK = {"mps2-an386": 168.0e6, "mps2-an385": 72.0e6}
# (case, type, board, target utilisation of the controller period): the table
TARGETS = (("paper-single", "fixed", "mps2-an386", 0.30), ("paper-single", "float", "mps2-an386", 0.20),
           ("paper-single", "fixed", "mps2-an385", 0.70), ("paper-dual", "fixed", "mps2-an386", 0.30),
           ("paper-dual", "float", "mps2-an386", 0.20))
NOT_HERE = ("with the reduced law, every SIL scenario passes; lambda_cr,active within 5 % of the full-order law: "
            "recorded by the design in design.json active.reduction.auto_checks ([control] order = \"auto\"; "
            "docs/explanation/reduced-order-laws.md)",
            "active-only and passive-only paper-dual through `flutterquell run`: "
            "examples/paper-dual-active.toml, examples/paper-dual-passive.toml (docs/howto/active-only.md)")


def _order(base: Path) -> str:
    """The order of the active law of a design folder ("42 (full)" or "12 of 42")."""
    d = json.loads((Path(base) / "design.json").read_text())
    nx = len(d["active"]["discrete_model"]["A"])
    red = d["active"].get("reduction") or {}
    full = red.get("full_order", nx)
    return f"{nx} (full)" if nx == full else f"{nx} of {full}"


def measure(cases, design_dir=None) -> list:
    """One row per target of :data:`TARGETS` whose case is in ``cases`` (and, with ``design_dir``,
    one more per paper-single target for that design folder's law)."""
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        fws = {}
        todo = [(case, t, board, goal, REPO / "firmware_c" / "generated" / case, True)
                for case, t, board, goal in TARGETS if case in cases]
        if design_dir is not None:
            todo += [(case, t, board, goal, Path(design_dir), False)
                     for case, t, board, goal in TARGETS if case == "paper-single"]
        for case, t, board, goal, base, committed in todo:
            key = (str(base), t)
            if key not in fws:
                out = Path(tmp) / f"{case}-{len(fws)}"
                own = base / "firmware"                               # a design folder's own firmware
                own_type = (json.loads((own / "manifest.json").read_text())["numeric_type"]
                            if (own / "manifest.json").is_file() else None)
                if t == "fixed" and committed:
                    fws[key] = base / "firmware-fixed"
                elif own_type == t and not committed:
                    fws[key] = own
                else:
                    fws[key] = generate(base, t, out_dir=out)
            fw = fws[key]
            r = measure_target(fw, machine=board, clock_hz=CLOCK[board])
            period = json.loads((Path(fw) / "manifest.json").read_text())["sample_period_s"]
            c = r["controller"]
            man = json.loads((Path(fw) / "manifest.json").read_text())
            load = (measure_target(fw, machine=board, clock_hz=CLOCK[board], load_every_step=True)["controller"]
                    ["cycles_per_step"] if man.get("schedule") else None)
            rows.append({"cycles_with_load": load,
                         "utilisation_with_load": None if load is None else load / (CLOCK[board] * period),
                         "case": case, "order": _order(base), "type": t, "board": board, "core": r["core"],
                         "clock_hz": CLOCK[board],
                         "target": goal, "instructions": c["instructions_per_step"],
                         "cycles": c["cycles_per_step"],
                         "utilisation_1cpi": c["instructions_per_step"] / (CLOCK[board] * period),
                         "utilisation": c["cycles_per_step"] / (CLOCK[board] * period)})
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--cases", nargs="+", default=["paper-single", "paper-dual"])
    ap.add_argument("--design", default=None, metavar="DIR",
                    help="also measure the law of this paper-single design folder (e.g. a reduced order)")
    args = ap.parse_args(argv)
    rows = measure(args.cases, args.design)
    base = {(r["case"], r["type"], r["board"]): r["cycles"] for r in rows if r["order"].endswith("(full)")}
    for r in rows:
        b = base.get((r["case"], r["type"], r["board"]))
        r["cycles_vs_full_order"] = None if not b else r["cycles"] / b
    if args.json:
        print(json.dumps(rows, indent=1))
        return 0
    print(f"{'target':46} {'order':>9} {'instr':>7} {'1 CPI':>7} {'cycles':>7} {'cycle model':>12} "
          f"{'vs full':>8}  met  {'with a table load':>18}")
    for r in rows:
        what = f"{r['case']} {r['type']} on {r['core']} @ {r['clock_hz'] / 1e6:g} MHz <= {100 * r['target']:.0f} %"
        ratio = "" if r["cycles_vs_full_order"] is None else f"{r['cycles_vs_full_order']:.3f}"
        print(f"{what:46} {r['order']:>9} {r['instructions']:7.0f} {100 * r['utilisation_1cpi']:6.1f}% "
              f"{r['cycles']:7.0f} {100 * r['utilisation']:11.1f}% {ratio:>8}  "
              f"{'yes' if r['utilisation'] <= r['target'] else 'no':>3}  "
              + ("-" if r["cycles_with_load"] is None else
                 f"{r['cycles_with_load']:7.0f} {100 * r['utilisation_with_load']:8.1f}%"))
    for line in NOT_HERE:
        print(f"not measured here: {line}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
