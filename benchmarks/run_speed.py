"""The main command's cost: ``flutterquell run CASE --out DIR`` step by step from cold caches, then
what the former ``run`` also did (the firmware in every numeric type) as the baseline.

    python benchmarks/run_speed.py [CASE]           # default paper-single; several minutes

Both are measured in this process, with a fresh ``$FLUTTERQUELL_CACHE`` (no cffi module, kernel
object or firmware evaluation cached) and ``FLUTTERQUELL_FIRMWARE_CACHE=0``: a first-time user's
run. Per step: wall s and CPU s of this process and its children (compilers, valgrind, QEMU;
the machine is shared, so CPU s is the comparable number). The baseline row adds
``flutterquell firmware DIR`` (all three types, as ``run`` evaluated them before issue 24) to
the run's own steps; the ratio is baseline / run. Target (issue 24): <= 150 s of run time after
a fresh install.
"""
from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

STEPS = ("analyze_step", "design_step", "codegen_step", "sil_step", "firmware_step", "report_step")
TARGET_S = 150.0


def _cpu() -> float:
    t = os.times()
    return t.user + t.system + t.children_user + t.children_system


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("case", nargs="?", default="paper-single")
    args = ap.parse_args(argv)
    tmp = Path(tempfile.mkdtemp(prefix="fq-run-speed-"))
    os.environ["FLUTTERQUELL_CACHE"] = str(tmp / "cache")
    os.environ["FLUTTERQUELL_FIRMWARE_CACHE"] = "0"
    from flutterquell import workflow
    from flutterquell.cli import main as cli
    spent: dict = {}

    def wrap(name):
        f = getattr(workflow, name)

        def g(*a, **k):
            t, c = time.perf_counter(), _cpu()
            try:
                return f(*a, **k)
            finally:
                w0, c0 = spent.get(name, (0.0, 0.0))
                spent[name] = (w0 + time.perf_counter() - t, c0 + _cpu() - c)
        setattr(workflow, name, g)
    for n in STEPS:
        wrap(n)
    out = tmp / "run"
    t0, c0 = time.perf_counter(), _cpu()
    rc = cli(["run", args.case, "--out", str(out)])
    run_w, run_c = time.perf_counter() - t0, _cpu() - c0
    t1, c1 = time.perf_counter(), _cpu()
    ev = workflow.firmware_step(out, types=("double", "float", "fixed"))      # the former run's firmware step
    all_w, all_c = time.perf_counter() - t1, _cpu() - c1
    fw_w, fw_c = spent.pop("firmware_step")
    spent["firmware_step"] = fw_w - all_w, fw_c - all_c                     # the run's own (deployed type)
    print(f"\n`flutterquell run {args.case}` from cold caches (exit {rc}; load {os.getloadavg()[0]:.1f} on "
          f"{os.cpu_count()} cores)")
    print(f"{'step':<16} {'wall s':>8} {'CPU s':>8}")
    for n in STEPS:
        w, c = spent.get(n, (0.0, 0.0))
        print(f"{n.replace('_step', ''):<16} {w:>8.1f} {c:>8.1f}")
    print(f"{'run':<16} {run_w:>8.1f} {run_c:>8.1f}")
    print(f"{'every type':<16} {all_w:>8.1f} {all_c:>8.1f}   (flutterquell firmware DIR: "
          f"{', '.join(ev['types'])})")
    base_w, base_c = run_w + all_w - spent["firmware_step"][0], run_c + all_c - spent["firmware_step"][1]
    print(f"{'former run':<16} {base_w:>8.1f} {base_c:>8.1f}   ratio former / now: wall {base_w / run_w:.2f}, "
          f"CPU {base_c / run_c:.2f}")
    print(f"target: run <= {TARGET_S:.0f} s after a fresh install: {'met' if run_w <= TARGET_S else 'MISSED'} in wall "
          f"time here ({run_w:.0f} s; CPU {run_c:.0f} s, on an idle core about the wall time)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
