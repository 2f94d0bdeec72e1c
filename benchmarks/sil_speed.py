"""SIL real-time factor: simulated seconds per wall second, split into plant and firmware time.

    python benchmarks/sil_speed.py [DESIGN_DIR ...]     (default: the committed paper-dual)

The C firmware (cffi build of DIR/firmware) runs the active law at its rate (10 kHz) and the
synthetic inductors at theirs (20 kHz) against the nonlinear reduced plant; the baseline is
the same loop with the Python reference law, in the same process.
"""
from __future__ import annotations

import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from flutterquell.harness import build, loop, sil  # noqa: E402
from flutterquell.design import suppression  # noqa: E402


def measure(design_dir: Path):
    d = json.loads((design_dir / "design.json").read_text())
    case, setup = sil.load_setup(d)
    act = suppression.design_active(setup)
    Ts = float(d["active"]["sample_period_s"]); Tsh = sil.shunt_period(d)
    fw = build.build(design_dir / "firmware")
    ref_active, ref_shunt = sil.reference_firmware(d)
    t_on, t_end = 0.1, 0.6
    rows = []
    for label, runner in (
        ("active, C", lambda: loop.run_active(setup, act.sensors, fw.controller(), Ts, t_on, t_end)),
        ("active, Python reference", lambda: loop.run_active(setup, act.sensors, ref_active, Ts, t_on, t_end)),
        ("shunt, C", lambda: loop.run_shunt(setup, fw.shunt(), Tsh, t_on, t_end)),
        ("shunt, Python reference", lambda: loop.run_shunt(setup, ref_shunt(Tsh), Tsh, t_on, t_end)),
    ):
        w0 = time.perf_counter()
        r = runner()
        wall = time.perf_counter() - w0
        rows.append((label, t_end, wall, r.plant_time_s, r.firmware_time_s))
    return case.name, rows


def main(argv=None):
    dirs = [Path(a) for a in (argv or sys.argv[1:])] or [ROOT / "firmware_c" / "generated" / "paper-dual"]
    for d in dirs:
        name, rows = measure(d)
        print(f"\nSIL speed, {name} (simulated {rows[0][1]:.2f} s each; firmware call time measured around step())")
        print(f"{'loop':<26} {'wall s':>8} {'RT factor':>10} {'plant s':>8} {'firmware s':>11} {'fw share':>9}")
        base = {r[0].split(',')[0]: r for r in rows if 'reference' in r[0]}
        for label, sim, wall, tp, tf in rows:
            print(f"{label:<26} {wall:8.3f} {sim / wall:10.2f} {tp:8.3f} {tf:11.4f} {tf / wall:9.1%}")
        for kind in ("active", "shunt"):
            c = next(r for r in rows if r[0] == f"{kind}, C")
            print(f"  {kind}: firmware time C / Python reference = {c[4] / base[kind][4]:.3f}")
        print("target: RT factor > 1 (faster than real time) at the default rates")


if __name__ == "__main__":
    main()
