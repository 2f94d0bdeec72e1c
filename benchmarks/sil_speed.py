"""SIL real-time factor: the compiled loop (harness.plant.cloop) against the numpy loop (harness.loop).

    python benchmarks/sil_speed.py [--suite] [--repeats N]

Per plant (paper-single: 19 modes, paper-dual: 14, and paper-single's plant on the paper's
6-mode basis with the same firmware), the generated double firmware runs the active law at
10 kHz and the synthetic inductors at 20 kHz (plant step = law period). For each: the
real-time factor (simulated s per CPU s) of the numpy loop (the plant in numpy, the firmware
through cffi) and of the C loop (plant, loop and firmware in one C call), their ratio, the
plant's FLOPs per step (from the model sizes, harness.plant.cplant.CPlant.flops_per_step), the
achieved GFLOP/s and its ratio to this core's scalar FMA peak (benchmarks/plant_speed.py
part d says how it is measured). ``--suite`` also times every SIL scenario of the four
paper cases (sil.run_scenarios, the sil_tests suite's work) with both engines (the reduced
setup built once beforehand: both engines share it).

CPU time of this process (time.process_time): the machine is shared. BLAS single-threaded.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "benchmarks"))

from flutterquell.design import simulate  # noqa: E402 (after the importorskip / path set-up above)
from flutterquell.harness import build, loop, sil  # noqa: E402 (after the importorskip / path set-up above)
from flutterquell.harness.plant import cloop, setup as plant_setup  # noqa: E402

GEN = ROOT / "firmware_c" / "generated"
TARGETS = {"paper-single": 10.0, "paper-dual": 20.0, "paper-single, 6 modes": 200.0}
T_ON, T_C, T_NP = 0.05, 1.05, 0.25          # C loop: 1 s simulated; numpy loop: 0.2 s


def cpu(fn, repeats: int = 1):
    best, out = float("inf"), None
    for _ in range(repeats):
        t0 = time.process_time()
        out = fn()
        best = min(best, time.process_time() - t0)
    return best, out


def plants():
    """(label, DesignPlant, firmware dir) of the three plants."""
    out = []
    for case in ("paper-single", "paper-dual"):
        d = json.loads((GEN / case / "design.json").read_text())
        out.append((case, plant_setup.load(d), GEN / case / "firmware"))
    d = json.loads((GEN / "paper-single" / "design.json").read_text())
    dp = plant_setup.load(d)
    six = simulate.reduced_setup(dp.case, spec="paper")
    plant_setup.add_sensor_rows(six.rom, six.model, [(s.x, s.y) for s in dp.sensors if s.x is not None])
    dp6 = plant_setup.DesignPlant(dp.case, six, dp.sensors, dp.Ts, dp.Ts_shunt, dp.shunts, dp.t_on, dp.t_end)
    out.append(("paper-single, 6 modes", dp6, GEN / "paper-single" / "firmware"))
    return out


def measure(label, dp, fw_dir, repeats, peak):
    from flutterquell.harness.plant.cplant import CPlant
    fw = build.build(fw_dir)
    mod = cloop.loop_module(fw)
    rows = []
    for kind, Ts in (("active", dp.Ts), ("shunt", dp.Ts_shunt)):
        def c_run(kind=kind, Ts=Ts):
            return cloop.run_scenario(dp, fw, cloop.ScenarioConfig(kind, Ts, T_ON, T_C), module=mod)

        def np_run(kind=kind, Ts=Ts):
            if kind == "active":
                return loop.run_active(dp.setup, dp.sensors, fw.controller(), Ts, T_ON, T_NP)
            return loop.run_shunt(dp.setup, fw.shunt(), Ts, T_ON, T_NP)
        tc, rc = cpu(c_run, repeats)
        tn, _ = cpu(np_run, 1)
        rom, case = dp.setup.rom, dp.setup.case
        el = "voltage" if kind == "active" else "current"
        P = CPlant(rom, case.flow.lambda_, case.flow.mu_over_mach, dp.setup.dT, Ts, el)
        P.run(2000)
        i0 = P.iterations
        P.run(2000)
        fl = P.flops_per_step((P.iterations - i0) / 2000)
        steps = T_C / Ts
        gf = fl * steps / tc / 1e9
        rows.append((label, rom.n, kind, 1 / Ts, (T_NP) / tn, T_C / tc, fl, gf, gf / peak, rc.state))
    return rows


def suite(repeats: int) -> None:
    print("\nSIL scenarios of the four paper cases (sil.run_scenarios, quick=False; CPU s)")
    hdr = f"{'case':<18} {'numpy loop s':>13} {'C loop s':>9} {'ratio':>7}  verdicts equal"
    print(hdr)
    print("-" * len(hdr))
    tot_n = tot_c = 0.0
    for case in ("paper-single", "paper-dual", "paper-thermal-20", "paper-thermal-30"):
        d = json.loads((GEN / case / "design.json").read_text())
        fw = build.build(GEN / case / "firmware")
        Tsh = sil.shunt_period(d)

        def run(engine, d=d, fw=fw):
            return sil.run_scenarios(d, fw.controller(), lambda ts, fw=fw: fw.shunt(), firmware=fw, engine=engine,
                                     plant="numpy")           # the numpy loop on the numpy plant
        cloop.loop_module(fw)                        # build outside the timing
        plant_setup.load(d)                          # the reduced setup, shared by both engines
        tc, sc = cpu(lambda: run("c"), repeats)
        tn, sn = cpu(lambda: run("python"), 1)
        same = [a.passed for a in sn] == [b.passed for b in sc]
        tot_n += tn
        tot_c += tc
        print(f"{case:<18} {tn:>13.1f} {tc:>9.2f} {tn / tc:>7.1f}  {same}  (shunt at {1 / Tsh:.0f} Hz)")
    print(f"{'all four':<18} {tot_n:>13.1f} {tot_c:>9.2f} {tot_n / tot_c:>7.1f}   target >= 5x")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--suite", action="store_true", help="also time the SIL scenarios of the four paper cases")
    ap.add_argument("--repeats", type=int, default=2, help="timing repeats of the C runs (best shown)")
    args = ap.parse_args(argv)
    from plant_speed import scalar_peak_gflops
    peak = scalar_peak_gflops()
    print(f"SIL speed: C loop ({T_C - T_ON:g} s after {T_ON:g} s uncontrolled) vs numpy loop ({T_NP - T_ON:g} s); "
          f"scalar FMA peak {peak:.2f} GFLOP/s")
    hdr = (f"{'plant':<22} {'modes':>5} {'loop':>6} {'rate Hz':>7} {'RTF numpy':>9} {'RTF C':>8} {'C/numpy':>8} "
           f"{'kFLOP/step':>10} {'GFLOP/s':>8} {'/peak':>6} {'target':>7}")
    print(hdr)
    print("-" * len(hdr))
    for label, dp, fw_dir in plants():
        for (lab, n, kind, rate, rn, rc, fl, gf, frac, state) in measure(label, dp, fw_dir, args.repeats, peak):
            tgt = TARGETS[lab]
            print(f"{lab:<22} {n:>5} {kind:>6} {rate:>7.0f} {rn:>9.2f} {rc:>8.1f} {rc / rn:>8.1f} {fl / 1e3:>10.1f} "
                  f"{gf:>8.2f} {frac:>6.2f} {tgt:>5.0f}x {'PASS' if rc >= tgt else 'MISS'}"
                  + ("" if state == "ok" else f" ({state})"))
    if args.suite:
        suite(1)


if __name__ == "__main__":
    main()
