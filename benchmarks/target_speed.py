"""The timing targets of issue 27: utilisation of the controller period on the target cores, from
the cycle model (harness/pil/cycle_model.py: ARM's documented cycle counts, worst-case branches)
beside the one-cycle-per-instruction figure, for paper-single (fixed and float on the Cortex-M4F
at 168 MHz, fixed on the Cortex-M3 at 72 MHz) and paper-dual.

Counted from QEMU's one-instruction-per-block execution trace (:mod:`harness.pil.target_instructions`)
of the committed firmware (the float build generated from the committed design.json).

    python benchmarks/target_speed.py                 # a few minutes (three to six QEMU traces)
    python benchmarks/target_speed.py --json
    python benchmarks/target_speed.py --cases paper-single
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
NOT_HERE = ("with the reduced law, every SIL scenario passes: no reduced-order law yet ([control] order)",
            "lambda_cr,active within 5 % of the full-order law: no reduced-order law yet",
            "active-only and passive-only paper-dual through `flutterquell run`: "
            "examples/paper-dual-active.toml, examples/paper-dual-passive.toml (docs/howto/active-only.md)")


def measure(cases) -> list:
    """One row per target of :data:`TARGETS` whose case is in ``cases``."""
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        fws = {}
        for case, t, board, goal in TARGETS:
            if case not in cases:
                continue
            base = REPO / "firmware_c" / "generated" / case
            if (case, t) not in fws:
                fws[case, t] = (base / "firmware-fixed" if t == "fixed"
                                else generate(base, "float", out_dir=Path(tmp) / case))
            fw = fws[case, t]
            r = measure_target(fw, machine=board, clock_hz=CLOCK[board])
            period = json.loads((Path(fw) / "manifest.json").read_text())["sample_period_s"]
            c = r["controller"]
            rows.append({"case": case, "type": t, "board": board, "core": r["core"], "clock_hz": CLOCK[board],
                         "target": goal, "instructions": c["instructions_per_step"],
                         "cycles": c["cycles_per_step"],
                         "utilisation_1cpi": c["instructions_per_step"] / (CLOCK[board] * period),
                         "utilisation": c["cycles_per_step"] / (CLOCK[board] * period)})
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--cases", nargs="+", default=["paper-single", "paper-dual"])
    args = ap.parse_args(argv)
    rows = measure(args.cases)
    if args.json:
        print(json.dumps(rows, indent=1))
        return 0
    print(f"{'target':46} {'instr':>7} {'1 CPI':>7} {'cycles':>7} {'cycle model':>12}  met")
    for r in rows:
        what = f"{r['case']} {r['type']} on {r['core']} @ {r['clock_hz'] / 1e6:g} MHz <= {100 * r['target']:.0f} %"
        print(f"{what:46} {r['instructions']:7.0f} {100 * r['utilisation_1cpi']:6.1f}% {r['cycles']:7.0f} "
              f"{100 * r['utilisation']:11.1f}%  {'yes' if r['utilisation'] <= r['target'] else 'no'}")
    for line in NOT_HERE:
        print(f"not measured here: {line}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
