"""One sensor-noise stream for both SIL engines (harness.loop.SensorPath.noise_rows).

The numpy loop reads the stream row by row, and the C loop gets it whole. With the same seed, both
engines hand the law the same readings. paper-dual's robust scenario (noise, 12-bit ADC,
one-sample delay) gives the law identical ADC codes in both engines. Its metrics then agree to
1e-9 (the noise-free tolerance of test_cloop). Both engines step the compiled plant, so this
holds over the full window too (tests/test_sil_engines.py); the numpy reference plant would
flip a code after about 0.5 s (docs/explanation/sil-engine-agreement.md).
"""
from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np
import pytest
from flutterquell.harness import build, loop
from flutterquell.harness.plant import setup as plant_setup
from flutterquell.harness.engine import run_loop

GEN = Path(__file__).resolve().parents[1] / "firmware_c" / "generated" / "paper-dual"
REL = 1e-9


def test_stream_is_the_per_sample_draws_and_prefix_stable():
    """noise_rows(n) is a prefix of noise_rows(m > n). It equals the per-sample draws
    rng.standard_normal(n_in) * sigma that the numpy loop made before the stream existed, and
    restart() returns to row 0."""
    sig = np.array([1e-6, 3e-6, 2e-5])
    p = loop.SensorPath(noise=sig, seed=7)
    rng = np.random.default_rng(7)
    old = np.array([rng.standard_normal(3) * sig for _ in range(2500)])
    # exact: one noise stream: the same draws, the same ADC codes (integers)
    np.testing.assert_array_equal(p.noise_rows(2500), old)
    # exact: one noise stream: the same draws, the same ADC codes (integers)
    np.testing.assert_array_equal(p.noise_rows(10), old[:10])
    got = np.array([p.sample(np.zeros(3)) for _ in range(2500)])      # crosses the 1024-row refill
    # exact: one noise stream: the same draws, the same ADC codes (integers)
    np.testing.assert_array_equal(got, old)
    p.restart()
    # exact: one noise stream: the same draws, the same ADC codes (integers)
    np.testing.assert_array_equal(p.sample(np.zeros(3)), old[0])
    assert not np.array_equal(loop.SensorPath(noise=sig, seed=8).noise_rows(5), old[:5])


class _Recorder:
    """A law wrapper that keeps every reading it is given."""

    def __init__(self, law):
        self.law, self.inputs = law, []

    def reset(self):
        self.law.reset()
        self.inputs = []

    def step(self, y):
        self.inputs.append(np.array(y, float))
        return np.array(self.law.step(y), float)


def _robust_path(dp, seed=1):
    """The sil robust scenario's sensor path: noise sigma per sensor, 12-bit ADC, one-sample delay."""
    sig = np.array([s.sigma for s in dp.sensors])
    fs = np.full(len(sig), 2.0 * 0.2654 * dp.setup.rom.h)      # sil: 2 x the limit cycle (displacement)
    return loop.SensorPath(noise=sig, adc_bits=12, full_scale=fs, delay=1, seed=seed), fs


@pytest.fixture(scope="module")
def dual():
    d = copy.deepcopy(json.loads((GEN / "design.json").read_text()))
    d["scenario"] = {"t_on_s": 0.1, "t_end_s": 0.25, "dt_s": 1e-4}
    dp = plant_setup.load(d)
    assert all(s.kind == "displacement" for s in dp.sensors)
    return dp, build.build(GEN / "firmware")


def test_both_engines_feed_the_law_the_same_adc_codes(dual):
    """The noisy, quantised, delayed readings are code for code the same in the C loop and the
    numpy loop (1500 samples after the switch-on), and reusing a path restarts its stream."""
    dp, fw = dual
    codes = {}
    path, fs = _robust_path(dp)
    lsb = 2.0 * fs / 2 ** 12
    for engine in ("c", "python", "python"):                 # the second numpy run reuses the path
        rec = _Recorder(fw.controller())
        run_loop("active", dp.setup, dp.Ts, dp.t_on, dp.t_end, firmware=rec, sensors=dp.sensors,
                 path=path, engine=engine)
        y = np.array(rec.inputs)
        q = np.rint(y / lsb)
        assert np.max(np.abs(y / lsb - q)) < 1e-6                  # the readings are ADC codes
        codes.setdefault(engine, []).append(q.astype(np.int64))
    assert codes["c"][0].shape == (1500, 2)
    # exact: one noise stream: the same draws, the same ADC codes (integers)
    np.testing.assert_array_equal(codes["c"][0], codes["python"][0])
    # exact: one noise stream: the same draws, the same ADC codes (integers)
    np.testing.assert_array_equal(codes["python"][0], codes["python"][1])
    other = _Recorder(fw.controller())
    run_loop("active", dp.setup, dp.Ts, dp.t_on, dp.t_end, firmware=other, sensors=dp.sensors,
             path=_robust_path(dp, seed=2)[0], engine="c")
    assert np.mean(np.rint(np.array(other.inputs) / lsb) != codes["c"][0]) > 0.5   # the seed matters


def test_robust_scenario_metrics_agree_to_1e9(dual):
    """The robust scenario with the firmware linked into the C loop, against the numpy loop: the
    same controlled peak and amplitude to 1e-9 relative, the same command peak."""
    dp, fw = dual
    r = {}
    for engine in ("c", "python"):
        r[engine] = run_loop("active", dp.setup, dp.Ts, dp.t_on, dp.t_end, firmware=fw, sensors=dp.sensors,
                             path=_robust_path(dp)[0], engine=engine).metrics
    for k in ("controlled_peak_w_over_h", "controlled_amplitude_w_over_h", "max_command_ratio",
              "uncontrolled_peak_w_over_h"):
        a, b = r["c"][k], r["python"][k]
        assert a > 0 and abs(a - b) <= REL * abs(a), (k, a, b)
