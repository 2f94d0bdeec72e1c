"""Where the C loop and the numpy reference plant part on paper-dual's robust scenario (noise,
12-bit ADC, delay): why ``--engine python`` steps the compiled plant.

Runs the scenario in the C loop and in the numpy loop on the numpy reference plant
(``plant="numpy"``) with a recording law that applies the ADC itself, so the readings before
quantisation are seen. Prints:

- the first sample whose ADC code differs between the engines;
- the growth rate of the engines' reading difference (1/s), fitted over samples 200 to 5200;
- the open-loop flutter growth rate (the largest real part of the linearised plant's eigenvalues).

See docs/explanation/sil-engine-agreement.md. About 10 min of wall time on a loaded machine.

    PYTHONPATH=$PWD python benchmarks/sil_engine_divergence.py [seconds after t_on, default: full]
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
from flutterquell.design import statespace
from flutterquell.harness import build, loop
from flutterquell.harness.plant import setup as plant_setup
from flutterquell.harness.engine import run_loop

GEN = Path(__file__).resolve().parents[1] / "firmware_c" / "generated" / "paper-dual"


class QuantisingRecorder:
    """The law behind the ADC: records the unquantised reading, quantises it, steps the law."""

    def __init__(self, law, fs, bits=12):
        self.law, self.fs, self.lsb, self.raw = law, fs, 2.0 * fs / 2 ** bits, []

    def reset(self):
        self.law.reset()
        self.raw = []

    def step(self, y):
        y = np.array(y, float)
        self.raw.append(y)
        return np.array(self.law.step(np.clip(np.round(y / self.lsb) * self.lsb, -self.fs, self.fs - self.lsb)))


def main(argv) -> int:
    """Run both engines and print the divergence figures."""
    dp = plant_setup.load(json.loads((GEN / "design.json").read_text()))
    fw = build.build(GEN / "firmware")
    window = float(argv[0]) if argv else dp.t_end - dp.t_on
    sig = np.array([s.sigma for s in dp.sensors])
    fs = np.full(len(sig), 2.0 * 0.2654 * dp.setup.rom.h)           # sil: 2 x the limit cycle
    raw = {}
    for engine in ("c", "python"):
        rec = QuantisingRecorder(fw.controller(), fs)
        run_loop("active", dp.setup, dp.Ts, dp.t_on, dp.t_on + window, firmware=rec, sensors=dp.sensors,
                 path=loop.SensorPath(noise=sig, delay=1, seed=1), engine=engine,
                 plant="c" if engine == "c" else "numpy")
        raw[engine] = np.array(rec.raw)
    a, b = raw["c"], raw["python"]
    lsb = 2.0 * fs / 2 ** 12
    flips = np.argwhere(np.round(a / lsb) != np.round(b / lsb))
    k = np.arange(len(a))
    d = np.max(np.abs(a - b), axis=1)
    first = int(flips[0][0]) if len(flips) else len(a)
    sel = (k > 200) & (k < min(5200, first)) & (d > 0)
    rate = np.polyfit(k[sel] * dp.Ts, np.log(d[sel]), 1)[0] if sel.sum() > 10 else float("nan")
    c = dp.setup.case
    A = statespace.linearize(dp.setup.rom, c.flow.lambda_, c.flow.mu_over_mach, dp.setup.dT).A
    print(f"samples: {len(a)}; first different ADC code: "
          f"{'none' if not len(flips) else f'sample {first} ({first * dp.Ts:.3f} s after t_on)'}")
    for s in (10, 1000, 3000, 5000):
        if s < len(a):
            print(f"  reading difference at sample {s}: {d[s]:.3g} m ({np.max(d[s] / lsb):.3g} LSB)")
    print(f"growth rate of the difference: {rate:.2f} 1/s; open-loop flutter rate: "
          f"{np.max(np.linalg.eigvals(A).real):.2f} 1/s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
