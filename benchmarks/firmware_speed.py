"""Instruction counts of the generated firmware: one controller step and one shunt step.

Exact and repeatable: valgrind's callgrind counts the instructions executed inside
``<prefix>_step`` / ``<prefix>_shunt_step`` (``--toggle-collect``), over the finite steps of
the firmware's own test vectors, and divides by the number of calls. The count is set against
the multiply-adds the algorithm needs (controller: p(2n+m) + 2n p + m 2n + 2n(2n+m); shunt:
5 per biquad) and the ratio printed; the target is <= 3 instructions per multiply-add at -O2
on x86-64.

    python benchmarks/firmware_speed.py                     # paper-single and paper-dual, double and float
    python benchmarks/firmware_speed.py /tmp/fq/d1 --type float -O3
    python benchmarks/firmware_speed.py /tmp/fq/d1 --type fixed --ranges /tmp/fq/d1/firmware/signal_ranges.json
    python benchmarks/firmware_speed.py --case paper-dual --json

The measuring itself lives in :mod:`harness.pil.instructions` (also used by ``flutterquell firmware``).
"""
from __future__ import annotations

import argparse
import json
import re
import sys
import tempfile
from pathlib import Path

from flutterquell.harness.pil.instructions import BENCH_MAIN, InstructionCountError, available  # noqa: F401  (re-exported)
from flutterquell.harness.pil.instructions import measure as _measure
from flutterquell.workflow import switch_on_runner


def measure(firmware_dir, opt: str = "-O2", cc: str = "cc", reps: int = 1) -> dict:
    """Instructions per call of the two step functions of a generated firmware folder
    (:func:`harness.pil.instructions.measure`; double, float and fixed)."""
    return _measure(firmware_dir, opt=opt, cc=cc, reps=reps)


def _firmware_for(source: str, numeric_type: str, workdir: Path, ranges=None) -> Path:
    """A firmware folder for a design folder, a design.json, or a built-in case name
    (fixed: scaled from ``ranges``, else from signal ranges measured now by the SIL scenarios)."""
    from flutterquell.codegen.generate import generate
    p = Path(source)
    out = workdir / f"fw_{re.sub(r'[^A-Za-z0-9]+', '_', source)}_{numeric_type}"
    if p.exists():
        return generate(p, numeric_type, out_dir=out, ranges=ranges)
    from flutterquell.design import design_file
    from flutterquell.design.case import load_case
    from flutterquell.design.designer import design_case
    d, _ = design_case(load_case(source), verify=False, switch_on_runner=switch_on_runner)
    ddir = workdir / f"design_{re.sub(r'[^A-Za-z0-9]+', '_', source)}"
    design_file.write_folder(ddir, {"design.json": design_file.dumps(d)})
    return generate(ddir, numeric_type, out_dir=out, ranges=ranges)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("designs", nargs="*", help="design folders (default: built-in paper-single and paper-dual)")
    ap.add_argument("--case", action="append", default=[], help="built-in case to design (verify off) and measure")
    ap.add_argument("--type", dest="types", action="append", choices=["double", "float", "fixed"])
    ap.add_argument("--ranges", default=None, metavar="FILE",
                    help="fixed: signal ranges to scale from (default: measured by the SIL scenarios)")
    ap.add_argument("-O", dest="opt", default="2", help="optimisation level (default 2)")
    ap.add_argument("--cc", default="cc")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    if available() is not None:
        print("valgrind is not installed: nothing to measure", file=sys.stderr)
        return 2
    sources = list(args.designs) + list(args.case)
    if not sources:
        sources = ["paper-single", "paper-dual"]
    types = args.types or ["double", "float"]
    results = []
    with tempfile.TemporaryDirectory(prefix="fq_speed_") as tmp:
        for src in sources:
            for t in types:
                fw = _firmware_for(src, t, Path(tmp), ranges=args.ranges if t == "fixed" else None)
                results.append(measure(fw, opt=f"-O{args.opt}", cc=args.cc))
    if args.json:
        print(json.dumps(results, indent=2))
        return 0
    print(f"{'case':<18} {'type':<6} {'opt':<4} {'module':<11} {'instr/step':>11} {'MACs':>6} "
          f"{'instr/MAC':>10}  target <= 3")
    for r in results:
        for mod in ("controller", "shunt"):
            m = r[mod]
            flag = "ok" if m["ratio"] <= 3.0 else "above"
            print(f"{r['case']:<18} {r['numeric_type']:<6} {r['opt']:<4} {mod:<11} "
                  f"{m['instructions_per_step']:>11.1f} {m['multiply_adds']:>6d} {m['ratio']:>10.2f}  {flag}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
