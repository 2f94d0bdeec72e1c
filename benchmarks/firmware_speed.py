"""Instruction counts of the generated firmware: one controller step and one shunt step.

Exact and repeatable: valgrind's callgrind counts the instructions executed inside
``<prefix>_step`` / ``<prefix>_shunt_step`` (``--toggle-collect``), over the finite steps of
the firmware's own test vectors, and divides by the number of calls. The count is set against
the multiply-adds the algorithm needs (controller: p(2n+m) + 2n p + m 2n + 2n(2n+m); shunt:
5 per biquad) and the ratio printed; the target is <= 3 instructions per multiply-add at -O2
on x86-64.

    python benchmarks/firmware_speed.py                     # paper-single and paper-dual, both types
    python benchmarks/firmware_speed.py /tmp/fq/d1 --type float -O3
    python benchmarks/firmware_speed.py --case paper-dual --json
"""
from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

BENCH_MAIN = r"""
#include <stdio.h>
#include "controller.h"
#include "shunt.h"
#include "test_vectors.h"

volatile %(P)s_real fq_bench_sink;

int main(void)
{
    %(P)s_state cs;
    %(P)s_inputs ci;
    %(P)s_outputs co;
    %(P)s_shunt_state ss;
    %(P)s_shunt_inputs si;
    %(P)s_shunt_outputs so;
    uint32_t k;
    uint32_t j;
    uint32_t rep;
    unsigned long n_ctl = 0u;
    unsigned long n_sh = 0u;
    %(P)s_init(&cs);
    %(P)s_shunt_init(&ss);
    for (rep = 0u; rep < %(reps)du; rep++) {
        for (k = 0u; k < TV_STEPS; k++) {
            if (tv_input_fault[k] == 0u) {
                for (j = 0u; j < %(PU)s_NY; j++) {
                    ci.y[j] = tv_y[k][j];
                }
                %(P)s_step(&cs, &ci, &co);
                fq_bench_sink = co.u[0];
                n_ctl++;
            }
        }
        for (k = 0u; k < TV_SHUNT_STEPS; k++) {
            if (tv_shunt_input_fault[k] == 0u) {
                for (j = 0u; j < %(PU)s_SHUNT_N; j++) {
                    si.v[j] = tv_v[k][j];
                }
                %(P)s_shunt_step(&ss, &si, &so);
                fq_bench_sink = so.i[0];
                n_sh++;
            }
        }
    }
    printf("%%lu %%lu\n", n_ctl, n_sh);
    return 0;
}
"""


def _callgrind(exe: Path, func: str, workdir: Path) -> tuple:
    """(instructions executed inside ``func`` and its callees, calls of each step function)."""
    out = workdir / f"callgrind.{func}.out"
    run = subprocess.run(["valgrind", "--tool=callgrind", f"--toggle-collect={func}",
                          f"--callgrind-out-file={out}", str(exe)], check=True, capture_output=True, text=True)
    text = out.read_text()
    m = re.search(r"^(?:summary|totals):\s+(\d+)", text, re.M)
    if not m:
        raise RuntimeError(f"no instruction total in {out}")
    n_ctl, n_sh = (int(x) for x in run.stdout.split())
    return int(m.group(1)), n_ctl, n_sh


def measure(firmware_dir, opt: str = "-O2", cc: str = "cc", reps: int = 1) -> dict:
    """Instructions per call of the two step functions of a generated firmware folder."""
    fw = Path(firmware_dir)
    man = json.loads((fw / "manifest.json").read_text())
    P = man["prefix"]
    with tempfile.TemporaryDirectory(prefix="fq_bench_") as tmp:
        tmp = Path(tmp)
        for f in fw.iterdir():
            if f.is_file():
                shutil.copy(f, tmp / f.name)
        (tmp / "bench_main.c").write_text(BENCH_MAIN % {"P": P, "PU": P.upper(), "reps": reps})
        exe = tmp / "bench"
        subprocess.run([cc, "-std=c99", opt, "-o", str(exe), "bench_main.c", "controller.c", "shunt.c"],
                       cwd=tmp, check=True, capture_output=True, text=True)
        ir_ctl, n_ctl, _ = _callgrind(exe, f"{P}_step", tmp)
        ir_sh, _, n_sh = _callgrind(exe, f"{P}_shunt_step", tmp)
    mac_c, mac_s = man["multiply_adds"]["controller_step"], man["multiply_adds"]["shunt_step"]
    per_c, per_s = ir_ctl / n_ctl, ir_sh / n_sh
    return {"case": man["case"], "prefix": P, "numeric_type": man["numeric_type"], "opt": opt,
            "sizes": man["sizes"],
            "controller": {"instructions_per_step": per_c, "multiply_adds": mac_c, "ratio": per_c / mac_c},
            "shunt": {"instructions_per_step": per_s, "multiply_adds": mac_s, "ratio": per_s / mac_s}}


def _firmware_for(source: str, numeric_type: str, workdir: Path) -> Path:
    """A firmware folder for a design folder, a design.json, or a built-in case name."""
    from codegen.generate import generate
    p = Path(source)
    out = workdir / f"fw_{re.sub(r'[^A-Za-z0-9]+', '_', source)}_{numeric_type}"
    if p.exists():
        return generate(p, numeric_type, out_dir=out)
    from design import design_file
    from design.case import load_case
    from design.designer import design_case
    d, _ = design_case(load_case(source), verify=False)
    ddir = workdir / f"design_{re.sub(r'[^A-Za-z0-9]+', '_', source)}"
    design_file.write_folder(ddir, {"design.json": design_file.dumps(d)})
    return generate(ddir, numeric_type, out_dir=out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("designs", nargs="*", help="design folders (default: built-in paper-single and paper-dual)")
    ap.add_argument("--case", action="append", default=[], help="built-in case to design (verify off) and measure")
    ap.add_argument("--type", dest="types", action="append", choices=["double", "float"])
    ap.add_argument("-O", dest="opt", default="2", help="optimisation level (default 2)")
    ap.add_argument("--cc", default="cc")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    if shutil.which("valgrind") is None:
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
                fw = _firmware_for(src, t, Path(tmp))
                results.append(measure(fw, opt=f"-O{args.opt}", cc=args.cc))
    if args.json:
        print(json.dumps(results, indent=2))
        return 0
    print(f"{'case':<18} {'type':<6} {'opt':<4} {'module':<11} {'instr/step':>11} {'MACs':>6} {'instr/MAC':>10}  target <= 3")
    for r in results:
        for mod in ("controller", "shunt"):
            m = r[mod]
            flag = "ok" if m["ratio"] <= 3.0 else "above"
            print(f"{r['case']:<18} {r['numeric_type']:<6} {r['opt']:<4} {mod:<11} "
                  f"{m['instructions_per_step']:>11.1f} {m['multiply_adds']:>6d} {m['ratio']:>10.2f}  {flag}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
