"""What bit-for-bit SIL engines cost: the options of issue 29, measured on paper-dual.

With a 12-bit ADC the two engines agree to 1e-9 only if they do the same floating-point
operations (docs/explanation/sil-engine-agreement.md). Two ways:

(a) a numpy plant doing the C kernel's operations in the C kernel's order. The kernel is built
    with -fassociative-math (GCC reorders its sums into vector lanes), so the C side would lose
    that flag, and the numpy side would replace BLAS/LAPACK by left-to-right loops;
(b) the numpy loop stepping the compiled plant (what ``--engine python`` does).

Part 1, one plant step (voltage mode, 14 modes): the C kernel as built (baseline), the C kernel
without -fassociative-math, the numpy reference plant, and a lower bound of (a)'s numpy step
(one ordered LU and two ordered triangular solves, the C kernel's algorithm in numpy, without
the force and tangent evaluations). Part 2, the robust scenario (noise, 12-bit ADC, delay) over
a short window: CPU time of each engine and its largest |w/h| difference from the C loop.

CPU time of this process (time.process_time, best of 3 for part 1): the machine is shared.

    PYTHONPATH=$PWD python benchmarks/sil_engine_options.py
"""
from __future__ import annotations

import json
import os
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402 (after the thread setting)
from flutterquell.design.plant import ReducedPlant  # noqa: E402
from flutterquell.harness import build, loop  # noqa: E402
from flutterquell.harness.plant import cplant, setup as plant_setup  # noqa: E402
from flutterquell.harness.engine import run_loop  # noqa: E402

GEN = Path(__file__).resolve().parents[1] / "firmware_c" / "generated" / "paper-dual"
STEPS = 5000


def best_cpu(fn, repeats=3):
    best = float("inf")
    for _ in range(repeats):
        t0 = time.process_time()
        fn()
        best = min(best, time.process_time() - t0)
    return best


def ordered_lu(A):
    """fq_plant.c's lu_factor (partial pivoting, row operations) in numpy."""
    A, m = A.copy(), len(A)
    piv = np.zeros(m, int)
    for k in range(m):
        pk = k + int(np.argmax(np.abs(A[k:, k])))
        piv[k] = pk
        if pk != k:
            A[[k, pk]] = A[[pk, k]]
        lk = A[k + 1:, k] / A[k, k]
        A[k + 1:, k] = lk
        A[k + 1:, k + 1:] -= lk[:, None] * A[k, k + 1:]
    return A, piv


def ordered_solve(LU, piv, b):
    """fq_plant.c's lu_solve, every dot product summed left to right (np.add.accumulate)."""
    b, m = b.copy(), len(b)
    for i in range(m):
        if piv[i] != i:
            b[[i, piv[i]]] = b[[piv[i], i]]
    for i in range(1, m):
        b[i] -= np.add.accumulate(LU[i, :i] * b[:i])[-1]
    for i in range(m - 1, -1, -1):
        if i < m - 1:
            b[i] -= np.add.accumulate(LU[i, i + 1:] * b[i + 1:])[-1]
        b[i] /= LU[i, i]
    return b


def part1(dp) -> None:
    s = dp.setup
    rom, case = s.rom, s.case
    args = (rom, case.flow.lambda_, case.flow.mu_over_mach)
    kw = dict(dT=s.dT, dt=dp.Ts, electrical="voltage", sensors=[(0.75 * rom.a, 0.5 * rom.b_width)])
    u = np.full(rom.n_patches, 10.0)
    fl = cplant.kernel_flags()
    ordered = cplant.compile_module("_fqplant_ordered", cplant.PLANT_CDEF, '#include "fq_plant.h"\n', [], [cplant.CSRC],
                                    build.BASE_FLAGS, [], [cplant.CSRC / "fq_plant.c"],
                                    [f for f in fl if f != "-fassociative-math"])
    rows = []
    for label, mod in (("C kernel as built (baseline)", None), ("C kernel without -fassociative-math", ordered)):
        P = cplant.CPlant(*args, **kw, module=mod)
        rows.append((label, best_cpu(lambda P=P: P.run(STEPS, u)) / STEPS))
    R = ReducedPlant(*args, **kw)
    n_np = STEPS // 5
    rows.append(("numpy reference plant (BLAS, LAPACK)", best_cpu(lambda: [R.step(u) for _ in range(n_np)]) / n_np))
    it = R.iterations / R._k if R._k else 2.0
    m = rom.n
    A = np.random.default_rng(0).standard_normal((m, m)) + m * np.eye(m)
    b = np.random.default_rng(1).standard_normal(m)
    t_lu = best_cpu(lambda: [ordered_lu(A) for _ in range(500)]) / 500
    LU, piv = ordered_lu(A)
    t_sv = best_cpu(lambda: [ordered_solve(LU, piv, b) for _ in range(500)]) / 500
    rows.append((f"(a) numpy, ordered: 1 LU + {it:.0f} solves only", t_lu + it * t_sv))
    base = rows[0][1]
    print(f"Part 1: one plant step, paper-dual ({m} modes, voltage mode, {it:.1f} Newton iterations per step)")
    print("| plant step | us per step | ratio to the C kernel |")
    print("|---|---|---|")
    for label, t in rows:
        print(f"| {label} | {t * 1e6:.1f} | {t / base:.2f} |")


def part2(dp) -> None:
    fw = build.build(GEN / "firmware")
    t_on, t_end = 0.05, 0.25
    sig = np.array([x.sigma for x in dp.sensors])
    fs = np.full(len(sig), 2.0 * 0.2654 * dp.setup.rom.h)
    path = lambda: loop.SensorPath(noise=sig, adc_bits=12, full_scale=fs, delay=1, seed=1)     # noqa: E731
    runs = {}
    for label, engine, plant in (("c: compiled loop (baseline)", "c", "c"),
                                 ("python: numpy loop, compiled plant (b)", "python", "c"),
                                 ("python, plant=\"numpy\": the reference plant", "python", "numpy")):
        t0 = time.process_time()
        r = run_loop("active", dp.setup, dp.Ts, t_on, t_end, firmware=fw, sensors=dp.sensors, path=path(),
                     engine=engine, plant=plant)
        runs[label] = (time.process_time() - t0, r.w_over_h)
    base_t, base_w = next(iter(runs.values()))
    print(f"\nPart 2: the robust scenario (noise, 12-bit ADC, delay), {t_end - t_on:g} s after {t_on:g} s uncontrolled")
    print("| engine | CPU s | ratio to c | max abs difference of w/h from c |")
    print("|---|---|---|---|")
    for label, (t, w) in runs.items():
        print(f"| {label} | {t:.2f} | {t / base_t:.1f} | {np.max(np.abs(w - base_w)):.1e} |")


def main() -> int:
    dp = plant_setup.load(json.loads((GEN / "design.json").read_text()))
    part1(dp)
    part2(dp)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
