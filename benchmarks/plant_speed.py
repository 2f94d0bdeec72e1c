"""Speed benchmark of the steppable nonlinear plants (reduced modal + Newmark-β, full-order FE).

(a) Reduced plant of ``paper-single`` on the paper's 6-mode basis (``spec="paper"``; if
    the case file selects another basis, that one is timed too, without ``--quick``),
    lambda = 290, mu/M = 0.01,
    dt = 1e-4 s, 0.5 s simulated (``--quick``: 0.2 s), for the electrical modes
    ``short``, ``shunt`` (R = 2800 ohm, L = 25 H) and ``current`` (zero input current):
    steps per second of a bare ``plant.step()`` loop and of ``design.simulate.run``, the
    real-time factor at 10 kHz (simulated s per wall s of ``run``) and Newton iterations
    per step.

(b) Accuracy-matched comparison with ``scipy.integrate.solve_ivp`` on the same modal ODE
    (short circuit, ``q'' + C q' + F(q) + K_aero q = 0``, the same initial condition):
    a reference LCO peak ``w/h`` from DOP853 at rtol 1e-11; the relative peak error of
    Newmark at dt = 1e-4; per method (DOP853, Radau with the analytic Jacobian) the
    loosest rtol in 1e-3 ... 1e-10 from which on every tighter rtol is at least as
    accurate as Newmark (``atol = rtol * scale`` with the Newmark DOF scales, velocities
    scaled by omega_i).  Both are timed over the same interval and produce the response
    on the same 1e-4 s grid (``t_eval`` for solve_ivp).  Target: Newmark >= 10x faster.

(c) Full-order FE plant (6x6 mesh, bare panel, as in the tests) vs the reduced plant of
    the same mesh on the paper's 6-mode basis: steps per second and their ratio.

(d) The compiled plant (``harness/plant/csrc/fq_plant.c``, :class:`harness.plant.cplant.CPlant`) against
    the numpy plant on the paper cases' own bases (19 and 14 modes) and the 6-mode basis:
    steps per second of each (the C plant stepping in one C call, ``CPlant.run``), their
    ratio, FLOPs per step counted from the model sizes (``CPlant.flops_per_step``), the
    achieved GFLOP/s and its ratio to this core's measured scalar peak: a C loop of eight
    independent scalar FMA chains (``-O2 -fno-tree-vectorize -march=native``: 16 flops per
    iteration, no vector instructions), the best of five 0.2 s runs.

Every ratio is between timings of this run (same process, same machine state).  Timings
are the best of ``--repeats`` runs with the garbage collector disabled while timing, in CPU
time of this process (``time.process_time``: the machine is shared, and wall time would
count other users' work); BLAS runs single-threaded (``OPENBLAS_NUM_THREADS=1``).

Usage: ``python benchmarks/plant_speed.py [--quick] [--repeats N]``
"""
from __future__ import annotations

import argparse
import copy
import gc
import os
import platform
import sys
import time
import tomllib
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import numpy as np  # noqa: E402
import scipy
from scipy.integrate import solve_ivp

from flutterquell.design import fullorder, linear, modal, plant, simulate
from flutterquell.design.case import case_from_dict, load_case
from flutterquell.design.model import build

CASE_TOML = Path(__file__).resolve().parents[1] / "design" / "cases" / "paper-single.toml"
LAM, MU, DT = 290.0, 0.01, 1e-4
T_END, T_END_QUICK = 0.5, 0.2
REPEATS = 3
RTOLS = [10.0 ** -k for k in range(3, 11)]
REF_RTOL = 1e-11
TARGET_IVP_RATIO = 10.0
FULL_STEPS, FULL_STEPS_QUICK = 300, 100
MODES = (("short", {}),
         ("shunt", {"electrical": "shunt", "shunts": [(2800.0, 25.0)]}),
         ("current", {"electrical": "current"}))


def best_of(fn, repeats: int) -> tuple[float, object]:
    """Smallest wall time of ``repeats`` calls of ``fn`` and the last result."""
    best, out = float("inf"), None
    for _ in range(repeats):
        out = None
        gc.collect()
        gc.disable()
        try:
            t0 = time.process_time()
            out = fn()
            best = min(best, time.process_time() - t0)
        finally:
            gc.enable()
    return best, out


def verdict(ok: bool) -> str:
    return "PASS" if ok else "MISS"


def step_loop(P, n: int):
    P.reset()
    it0 = P.iterations
    for _ in range(n):
        P.step()
    return P.iterations - it0


def run_plant(P, t_end: float):
    P.reset()
    return simulate.run(P, t_end)


# --- (a) ----------------------------------------------------------------------------------
def part_a(rom, t_end: float, rep: int, label: str = "paper basis", modes=MODES) -> dict:
    n = int(round(t_end / DT))
    print(f"(a) reduced plant, paper-single, {label}: {rom.n} modes, lambda = {LAM:g}, dt = {DT:g} s, "
          f"{t_end:g} s simulated ({n} steps)")
    hdr = (f"{'electrical':>10} {'step() /s':>11} {'run() /s':>10} {'RTF @10kHz':>11} "
           f"{'Newton it/step':>15} {'peak w/h':>9}")
    print(hdr)
    print("-" * len(hdr))
    res = {}
    for name, kw in modes:
        P = plant.ReducedPlant(rom, LAM, MU, dt=DT, **kw)
        step_loop(P, 50)                                   # warm-up
        ts, its = best_of(lambda: step_loop(P, n), rep)
        tr, hist = best_of(lambda: run_plant(P, t_end), rep)
        peak = simulate.lco_metrics(hist.t, hist.w_over_h[:, 0]).peak_w_over_h
        res[name] = (n / ts, n / tr)
        print(f"{name:>10} {n / ts:>11.0f} {n / tr:>10.0f} {n * DT / tr:>11.2f} "
              f"{its / n:>15.2f} {peak:>9.4f}")
    print("(RTF = simulated s per wall s of simulate.run at dt = 1e-4 s, i.e. 10 kHz)")
    return res


# --- (b) ----------------------------------------------------------------------------------
class ModalODE:
    """First-order form of the short-circuit modal ODE for solve_ivp.

    The right-hand side uses the fastest force evaluation of this code version: the plant's
    own kernel (``ReducedPlant._force_only`` / ``_system``) where it exists, else
    ``ReducedModel.force`` / ``tangent`` plus the aerodynamic stiffness.
    """

    def __init__(self, P):
        rom = P.rom
        self.rom, self.n = rom, rom.n
        self.C, self.Ka = P.ca * rom.G, P.Kaero
        self.p0 = np.zeros(len(rom.load_names))
        self.z0 = np.concatenate([P.initial_condition(), np.zeros(rom.n)])
        qs = rom.h / rom.w_peak
        self.scale = np.concatenate([qs, qs * rom.omega])
        self.kernel = hasattr(P, "_force_only")
        if self.kernel:
            self.force, self.system = P._force_only, P._system
        else:
            self.force = lambda q: rom.force(q, self.p0) + self.Ka @ q                  # noqa: E731
            self.system = lambda q: (None, rom.tangent(q, self.p0) + self.Ka)          # noqa: E731

    def rhs(self, t, z):
        n = self.n
        v = z[n:]
        return np.concatenate([v, -(self.C @ v + self.force(z[:n]))])

    def jac(self, t, z):
        n = self.n
        J = np.zeros((2 * n, 2 * n))
        J[:n, n:] = np.eye(n)
        J[n:, :n] = -self.system(z[:n])[1]
        J[n:, n:] = -self.C
        return J

    def solve(self, method: str, rtol: float, tt: np.ndarray):
        kw = {"jac": self.jac} if method == "Radau" else {}
        sol = solve_ivp(self.rhs, (0.0, tt[-1]), self.z0, method=method, t_eval=tt,
                        rtol=rtol, atol=rtol * self.scale, **kw)
        if not sol.success:
            raise RuntimeError(f"solve_ivp {method} rtol {rtol:g}: {sol.message}")
        return sol

    def peak(self, sol, tt):
        y = self.rom.response_row @ sol.y[:self.n] / self.rom.h
        return simulate.lco_metrics(tt, y).peak_w_over_h


def part_b(rom, t_end: float, rep: int) -> float:
    n = int(round(t_end / DT))
    tt = np.arange(1, n + 1) * DT
    P = plant.ReducedPlant(rom, LAM, MU, dt=DT)
    ode = ModalODE(P)
    print(f"(b) accuracy-matched solve_ivp comparison, short circuit, {t_end:g} s, response on "
          f"the {DT:g} s grid; solve_ivp right-hand side: "
          f"{'the plant kernel' if ode.kernel else 'ReducedModel.force/tangent'}")
    ref = ode.peak(ode.solve("DOP853", REF_RTOL, tt), tt)
    tnm, hist = best_of(lambda: run_plant(P, t_end), rep)
    peak_nm = simulate.lco_metrics(hist.t, hist.w_over_h[:, 0]).peak_w_over_h
    err_nm = abs(peak_nm / ref - 1.0)
    print(f"  reference peak w/h (DOP853 rtol {REF_RTOL:g}): {ref:.8f}")
    print(f"  Newmark dt = {DT:g}: peak {peak_nm:.8f}, relative error {err_nm:.3e}, "
          f"wall {tnm:.4f} s")
    from flutterquell.harness.plant.cplant import CPlant
    Pc = CPlant(rom, LAM, MU, dt=DT)

    def c_run():
        Pc.reset()
        return Pc.run(n)
    tc, wc = best_of(c_run, rep)
    peak_c = simulate.lco_metrics(tt, wc / rom.h).peak_w_over_h
    print(f"  C Newmark dt = {DT:g}: peak {peak_c:.8f}, relative error {abs(peak_c / ref - 1.0):.3e}, "
          f"wall {tc:.4f} s (numpy Newmark / C = {tnm / tc:.1f}x)")
    hdr = f"  {'method':>7} {'rtol':>7} {'rel. error':>11} {'<= Newmark':>11} {'nfev':>7} {'wall s':>8}"
    print(hdr)
    print("  " + "-" * (len(hdr) - 2))
    worst_ratio = float("inf")
    summary = []
    for method in ("DOP853", "Radau"):
        rows = []
        for rtol in RTOLS:
            t0 = time.process_time()
            sol = ode.solve(method, rtol, tt)
            wall = time.process_time() - t0
            err = abs(ode.peak(sol, tt) / ref - 1.0)
            rows.append((rtol, err, sol.nfev, wall))
        # loosest rtol from which on every tighter rtol is at least as accurate as Newmark
        ok = [r[1] <= err_nm for r in rows]
        pick = None
        for k in range(len(rows)):
            if all(ok[k:]):
                pick = k
                break
        for k, (rtol, err, nfev, wall) in enumerate(rows):
            mark = " <- chosen" if k == pick else ""
            print(f"  {method:>7} {rtol:>7.0e} {err:>11.3e} {'yes' if ok[k] else 'no':>11} "
                  f"{nfev:>7d} {wall:>8.4f}{mark}")
        if pick is None:
            summary.append(f"  {method}: no rtol down to {RTOLS[-1]:g} is as accurate as Newmark "
                           f"(Newmark wins on accuracy)")
            continue
        rtol = rows[pick][0]
        tivp, _ = best_of(lambda: ode.solve(method, rtol, tt), rep)
        ratio = tivp / tc
        worst_ratio = min(worst_ratio, ratio)
        summary.append(f"  {method} rtol {rtol:g}: {tivp:.4f} s vs numpy Newmark {tnm:.4f} s "
                       f"({tivp / tnm:.2f}x) and C Newmark {tc:.4f} s -> solve_ivp/C Newmark = {ratio:.1f}x  "
                       f"(target >= {TARGET_IVP_RATIO:g}x: {verdict(ratio >= TARGET_IVP_RATIO)})")
    print("\n".join(summary))
    return worst_ratio


# --- (c) ----------------------------------------------------------------------------------
def bare_panel(nx: int):
    with open(CASE_TOML, "rb") as fh:
        d = tomllib.load(fh)
    d = copy.deepcopy(d)
    d["mesh"] = {"nx": nx, "ny": nx}
    d.pop("patch", None)
    return case_from_dict(d, source=f"paper-single-bare@{nx}x{nx}")


def part_c(nsteps_full: int, rep: int) -> float:
    m = build(bare_panel(6))
    md = linear.modes(m, 40)
    rom = modal.reduce(m, md, modal.paper_basis(md), [])
    P = plant.ReducedPlant(rom, LAM, MU, dt=DT)
    nred = 5000
    step_loop(P, 50)
    tr, _ = best_of(lambda: step_loop(P, nred), rep)
    F = fullorder.FullOrderPlant(m, LAM, MU, dt=DT)
    x0 = md.phi[:, 0] * (0.01 * m.h / rom.w_peak[0])

    def full_run():
        F.reset(x0)
        for _ in range(nsteps_full):
            F.step()

    F.reset(x0); F.step()                                  # warm-up
    tf, _ = best_of(full_run, max(1, min(rep, 2)))
    red, full = nred / tr, nsteps_full / tf
    print(f"(c) 6x6 bare panel, lambda = {LAM:g}, dt = {DT:g} s: full-order FE ({m.n_free} DOFs, "
          f"{nsteps_full} steps) vs reduced ({rom.n} modes, {nred} steps)")
    print(f"  full-order {full:10.1f} steps/s   reduced {red:10.0f} steps/s   "
          f"reduced/full = {red / full:.0f}x")
    return red / full


# --- (d) ----------------------------------------------------------------------------------
PEAK_SRC = """
double fq_scalar_fma(long n)
{
    double a0 = 1.0, a1 = 1.1, a2 = 1.2, a3 = 1.3, a4 = 1.4, a5 = 1.5, a6 = 1.6, a7 = 1.7;
    const double m = 0.9999999, c = 1e-9;
    long i;
    for (i = 0; i < n; ++i) {
        a0 = a0 * m + c; a1 = a1 * m + c; a2 = a2 * m + c; a3 = a3 * m + c;
        a4 = a4 * m + c; a5 = a5 * m + c; a6 = a6 * m + c; a7 = a7 * m + c;
    }
    return a0 + a1 + a2 + a3 + a4 + a5 + a6 + a7;
}
"""


def scalar_peak_gflops() -> float:
    """This core's scalar FMA peak (GFLOP/s): eight independent chains, best of five runs."""
    import tempfile

    from flutterquell.harness.plant.cplant import compile_module
    with tempfile.TemporaryDirectory() as d:
        src = Path(d) / "fq_peak.c"
        src.write_text(PEAK_SRC)
        mod = compile_module("_fqpeak", "double fq_scalar_fma(long n);", "double fq_scalar_fma(long n);", [],
                             [d], ["-O2"], [], [src], ["-O2", "-fno-tree-vectorize", "-march=native",
                                                       "-ffp-contract=fast"])
    n = 20_000_000
    best = min(_timed(lambda: mod.lib.fq_scalar_fma(n)) for _ in range(5))
    return 16.0 * n / best / 1e9


def _timed(fn) -> float:
    t0 = time.process_time()
    fn()
    return time.process_time() - t0


def part_d(t_end: float, rep: int) -> None:
    from flutterquell.harness.plant.cplant import CPlant
    peak = scalar_peak_gflops()
    n = int(round(t_end / DT))
    print(f"(d) compiled plant vs numpy, short circuit, dt = {DT:g} s, {n} steps; scalar FMA peak of this "
          f"core (8 chains, no SIMD): {peak:.2f} GFLOP/s")
    hdr = (f"{'case, basis':<28} {'modes':>5} {'numpy /s':>9} {'C /s':>9} {'C/numpy':>8} {'it/step':>7} "
           f"{'kFLOP/step':>10} {'GFLOP/s':>8} {'/peak':>6} {'RTF@10kHz':>9}")
    print(hdr)
    print("-" * len(hdr))
    for name, spec in (("paper-single", None), ("paper-dual", None), ("paper-single", "paper")):
        setup = simulate.reduced_setup(load_case(name), spec=spec)
        rom, case = setup.rom, setup.case
        kw = {"dT": setup.dT, "dt": DT}
        P = plant.ReducedPlant(rom, case.flow.lambda_, case.flow.mu_over_mach, **kw)
        C = CPlant(rom, case.flow.lambda_, case.flow.mu_over_mach, **kw)
        n_np = max(n // 5, 200)
        step_loop(P, 50)
        tp, _ = best_of(lambda: step_loop(P, n_np), rep)

        def c_run():
            C.reset()
            i0 = C.iterations
            C.run(n)
            return C.iterations - i0
        tc, its = best_of(c_run, rep)
        fl = C.flops_per_step(its / n)
        gf = fl * n / tc / 1e9
        label = f"{name}, {'paper 6-mode' if spec else 'own'}"
        print(f"{label:<28} {rom.n:>5} {n_np / tp:>9.0f} {n / tc:>9.0f} {(n / tc) / (n_np / tp):>8.1f} "
              f"{its / n:>7.2f} {fl / 1e3:>10.1f} {gf:>8.2f} {gf / peak:>6.2f} {n * DT / tc:>9.1f}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true",
                    help=f"{T_END_QUICK:g} s instead of {T_END:g} s, {FULL_STEPS_QUICK} full-order steps, 1 repeat")
    ap.add_argument("--repeats", type=int, default=None,
                    help=f"timing repeats, the best is shown (default {REPEATS}, --quick 1)")
    args = ap.parse_args(argv)
    rep = args.repeats if args.repeats is not None else (1 if args.quick else REPEATS)
    if rep < 1:
        ap.error("--repeats must be >= 1")
    t_end = T_END_QUICK if args.quick else T_END
    print(f"flutterquell plant speed benchmark, best of {rep} (Python {platform.python_version()}, "
          f"NumPy {np.__version__}, SciPy {scipy.__version__}, {platform.machine()})")
    # the paper's six-mode basis, whatever the case file's [reduction] asks for
    setup = simulate.reduced_setup(load_case("paper-single"), spec="paper")
    print()
    part_a(setup.rom, t_end, rep)
    if not args.quick:
        # for reference: the basis the case file itself selects, if it is another one
        own = simulate.reduced_setup(load_case("paper-single"))
        if own.basis != setup.basis:
            print()
            part_a(own.rom, t_end, rep, label="the case's own [reduction] basis", modes=MODES[:2])
    print()
    part_b(setup.rom, t_end, rep)
    print()
    part_c(FULL_STEPS_QUICK if args.quick else FULL_STEPS, rep)
    print()
    part_d(t_end, rep)
    return 0


if __name__ == "__main__":
    sys.exit(main())
