"""Instructions per controller / shunt step on the Cortex-M4F (QEMU mps2-an386, -Os) and the
implied time at 168 MHz, for the float and fixed firmware of paper-single and paper-dual.

Counted from QEMU's one-instruction-per-block execution trace (:mod:`harness.target_instructions`;
Debian's QEMU has no instruction-count plugin). Ratio: instructions per multiply-add of the
algorithm (manifest.json), against the float build of the same case as the baseline (run in
this process).

    python benchmarks/target_speed.py                 # ~1 min
    python benchmarks/target_speed.py --json
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

from flutterquell.codegen.generate import generate
from flutterquell.harness.target_instructions import measure_target

REPO = Path(__file__).resolve().parent.parent


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for case in ("paper-single", "paper-dual"):
            base = REPO / "firmware_c" / "generated" / case
            fws = {"float": generate(base, "float", out_dir=Path(tmp) / case),
                   "fixed": base / "firmware-fixed"}
            ref = None
            for t, fw in fws.items():
                r = measure_target(fw)
                mac = json.loads((Path(fw) / "manifest.json").read_text())["multiply_adds"]
                c, s = r["controller"], r["shunt"]
                ref = ref or c["instructions_per_step"]
                rows.append({"case": case, "type": t, "ctl_instr": c["instructions_per_step"],
                             "ctl_us": c["us_at_clock"],
                             "ctl_per_mac": c["instructions_per_step"] / mac["controller_step"],
                             "ratio_to_float": c["instructions_per_step"] / ref,
                             "shunt_instr": s["instructions_per_step"], "shunt_us": s["us_at_clock"]})
    if args.json:
        print(json.dumps(rows, indent=1))
        return 0
    print(f"{'case':14} {'type':6} {'ctl instr':>10} {'us@168MHz':>10} {'instr/MAC':>10} {'vs float':>9} "
          f"{'shunt instr':>12} {'us@168MHz':>10}")
    for r in rows:
        print(f"{r['case']:14} {r['type']:6} {r['ctl_instr']:10.0f} {r['ctl_us']:10.1f} {r['ctl_per_mac']:10.2f} "
              f"{r['ratio_to_float']:9.2f} {r['shunt_instr']:12.0f} {r['shunt_us']:10.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
