"""Finite-element speed benchmark for the built-in ``paper-single`` case.

For each mesh (8x8 ... 32x32; ``--quick``: 8x8, 12x12, 16x16) the case TOML is loaded with
``tomllib``, its ``[mesh]`` table replaced, and the case validated again with
``design.case.case_from_dict`` (the patch, given as an x/y rectangle, snaps to the new
mesh).  Per mesh it prints

* DOFs       free degrees of freedom after the boundary conditions,
* assembly   ``design.model.build(case)``, best of 3, s,
* eigen      ``design.linear.modes(model, 12)``, best of 3, s,
* buckling   ``thermal.prestress(model, "uniform")`` + ``linear.critical_temperature``
             (the uniform-dT_cr solve), best of 3, s,
* peak MB    ``tracemalloc`` peak during one build + modes (traced separately from the
             timings; counts Python/NumPy allocations, not those made inside SuperLU/ARPACK),
* ratio      assembly time / the 8x8 assembly time of the same run.

Then it times one full ``design.analysis.analyze(load_case(name))`` for every built-in case
and checks the targets: 24x24 assembly < 0.5 s and analyze of a built-in case < 5 s.

Usage: ``python benchmarks/fe_speed.py [--quick] [--repeats N]``
"""
from __future__ import annotations

import argparse
import copy
import gc
import platform
import sys
import time
import tomllib
import tracemalloc
from pathlib import Path

import numpy as np
import scipy

from flutterquell.design import linear, thermal
from flutterquell.design.analysis import analyze
from flutterquell.design.case import builtin_cases, case_from_dict, load_case
from flutterquell.design.model import build

CASE_TOML = Path(__file__).resolve().parents[1] / "design" / "cases" / "paper-single.toml"
MESHES = (8, 12, 16, 24, 32)
QUICK_MESHES = (8, 12, 16)
REPEATS = 3
TARGET_ASSEMBLY_24 = 0.5   # s
TARGET_ANALYZE = 5.0       # s


def case_with_mesh(base: dict, n: int):
    d = copy.deepcopy(base)
    d["mesh"] = {"nx": n, "ny": n}
    return case_from_dict(d, source=f"paper-single@{n}x{n}")


def best_of(fn, repeats: int = REPEATS) -> tuple[float, object]:
    """Smallest wall time of ``repeats`` calls of ``fn`` (time.perf_counter) and the last result."""
    best, out = float("inf"), None
    for _ in range(repeats):
        out = None
        gc.collect()
        gc.disable()           # as timeit does: keep collector pauses out of the timings
        try:
            t0 = time.perf_counter()
            out = fn()
            best = min(best, time.perf_counter() - t0)
        finally:
            gc.enable()
    return best, out


def buckling(model) -> float:
    return linear.critical_temperature(model, thermal.prestress(model, "uniform").KG)


def peak_memory_mb(case) -> float:
    tracemalloc.start()
    tracemalloc.reset_peak()
    try:
        m = build(case)
        linear.modes(m, 12)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    return peak / 2**20


def verdict(ok: bool | None) -> str:
    return "SKIP" if ok is None else ("PASS" if ok else "MISS")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="only the 8x8, 12x12, 16x16 meshes")
    ap.add_argument("--repeats", type=int, default=REPEATS,
                    help=f"timing repeats, the best is shown (default {REPEATS})")
    args = ap.parse_args(argv)
    if args.repeats < 1:
        ap.error("--repeats must be >= 1")
    rep = args.repeats
    meshes = QUICK_MESHES if args.quick else MESHES

    with open(CASE_TOML, "rb") as fh:
        base = tomllib.load(fh)

    print(f"flutterquell FE speed benchmark: paper-single, best of {rep} "
          f"(Python {platform.python_version()}, NumPy {np.__version__}, SciPy {scipy.__version__}, "
          f"{platform.machine()})")
    build(case_with_mesh(base, 8))  # warm-up (imports, first-call caches), not timed

    hdr = (f"{'mesh':>7} {'DOFs':>6} {'assembly s':>11} {'eigen s':>9} {'buckling s':>11} "
           f"{'peak MB':>8} {'asm ratio':>10}")
    print(hdr)
    print("-" * len(hdr))
    t_asm: dict[int, float] = {}
    for n in meshes:
        case = case_with_mesh(base, n)
        ta, model = best_of(lambda: build(case), rep)
        te, _ = best_of(lambda: linear.modes(model, 12), rep)
        tb, _ = best_of(lambda: buckling(model), rep)
        mem = peak_memory_mb(case)
        t_asm[n] = ta
        ratio = ta / t_asm[meshes[0]]
        print(f"{f'{n}x{n}':>7} {model.n_free:>6} {ta:>11.4f} {te:>9.4f} {tb:>11.4f} "
              f"{mem:>8.1f} {ratio:>10.2f}")
    print(f"(asm ratio = assembly time / {meshes[0]}x{meshes[0]} assembly time of this run; "
          f"buckling = uniform prestress + critical_temperature)")

    print()
    t_analyze: dict[str, float] = {}
    parts = []
    for name in builtin_cases():
        case = load_case(name)
        t0 = time.perf_counter()
        analyze(case)
        t_analyze[name] = time.perf_counter() - t0
        parts.append(f"{name} {t_analyze[name]:.2f} s")
    print("analyze(load_case(name)), one run each: " + ", ".join(parts))

    print()
    print("targets:")
    a24 = t_asm.get(24)
    ok24 = None if a24 is None else a24 < TARGET_ASSEMBLY_24
    shown = "not measured (--quick)" if a24 is None else f"{a24:.4f} s"
    print(f"  24x24 assembly < {TARGET_ASSEMBLY_24} s: {shown:>24}  {verdict(ok24)}")
    worst = max(t_analyze, key=t_analyze.get)
    okan = t_analyze[worst] < TARGET_ANALYZE
    print(f"  analyze of a built-in case < {TARGET_ANALYZE} s: slowest {worst} "
          f"{t_analyze[worst]:.2f} s  {verdict(okan)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
