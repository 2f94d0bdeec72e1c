"""The SIL scenario loop in C (harness/cloop.py) against the numpy loop (harness/loop.py).

Both run the same firmware (the C loop links it, the numpy loop calls its cffi build) against
the same equations, so every scenario metric agrees to round-off and every verdict is the
same. Tolerance 1e-9 relative to the metric's scale: w/h measures against the uncontrolled
amplitude (a measure near zero, such as the static deflection, has no relative precision of
its own), percentages against 100 %, the rest against themselves. The observed differences
are ~1e-13; fixed point can differ by one LSB of an input in rare samples (a plant value
within round-off of a rounding boundary), still far inside the tolerance.
"""
from __future__ import annotations

import copy
import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from flutterquell.harness import build, cloop, loop, plant_setup, sil

ROOT = Path(__file__).resolve().parent.parent
GEN = ROOT / "firmware_c" / "generated"
REL = 1e-9
CASES = ["paper-single", "paper-dual", "paper-thermal-20", "paper-thermal-30"]
SKIP = {"plant_time_s", "firmware_time_s"}


def assert_same_scenarios(ref: list, got: list) -> None:
    """Metrics within REL of their scale, identical verdicts and settling counts."""
    assert [s.name for s in ref] == [s.name for s in got]
    for a, b in zip(ref, got):
        ja, jb = a.to_json(), b.to_json()
        amp = ja["uncontrolled_amplitude_w_over_h"]
        assert ja["passed"] == jb["passed"], a.name
        for k, va in ja.items():
            vb = jb[k]
            if k in SKIP:
                continue
            if isinstance(va, (str, bool)) or va is None:
                assert va == vb, (a.name, k)
                continue
            if isinstance(va, int):
                assert va == vb, (a.name, k)
                continue
            scale = amp if "w_over_h" in k else (100.0 if "percent" in k else abs(va))
            assert abs(va - vb) <= REL * max(scale, 1e-300), (a.name, k, va, vb)


def _short_design(case: str, t_on: float, t_end: float) -> dict:
    d = copy.deepcopy(json.loads((GEN / case / "design.json").read_text()))
    d["scenario"] = {"t_on_s": t_on, "t_end_s": t_end, "dt_s": 1e-4}
    return d


def _both(design: dict, fw: build.Firmware) -> tuple[list, list]:
    Ts = sil.shunt_period(design)

    def shunt_at(ts):
        assert abs(ts - Ts) < 1e-15
        return fw.shunt()
    ref = sil.run_scenarios(design, fw.controller(), shunt_at, firmware=fw, engine="python")
    got = sil.run_scenarios(design, fw.controller(), shunt_at, firmware=fw, engine="c")
    return ref, got


@pytest.mark.parametrize("folder", ["firmware", "firmware-fixed"])
def test_scenarios_match_the_numpy_loop_fast(folder):
    """paper-dual, every scenario (noise, ADC, delay, saturation, synthetic and ideal shunts)
    over a shortened window, double and fixed-point firmware."""
    d = _short_design("paper-dual", 0.1, 0.2)
    ref, got = _both(d, build.build(GEN / "paper-dual" / folder))
    assert_same_scenarios(ref, got)


@pytest.mark.slow
@pytest.mark.parametrize("ntype", ["double", "float", "fixed"])
@pytest.mark.parametrize("case", CASES)
def test_scenarios_match_the_numpy_loop(case, ntype, tmp_path):
    """The four paper cases, the full scenarios, each numeric type."""
    d = json.loads((GEN / case / "design.json").read_text())
    if ntype == "double":
        fw_dir = GEN / case / "firmware"
    elif ntype == "fixed":
        fw_dir = GEN / case / "firmware-fixed"
    else:
        from flutterquell.codegen.generate import main_codegen
        (tmp_path / "design.json").write_text((GEN / case / "design.json").read_text())
        fw_dir = main_codegen(tmp_path, "float", None)
    ref, got = _both(d, build.build(fw_dir))
    assert_same_scenarios(ref, got)


def test_divergent_run_stops_with_state_step_and_time():
    """Far beyond flutter the loop stops: state "divergent", the step and time, finite histories."""
    d = _short_design("paper-dual", 0.05, 0.1)
    dp = plant_setup.load(d)
    fw = build.build(GEN / "paper-dual" / "firmware")
    sc = cloop.ScenarioConfig("active", dp.Ts, 0.05, 0.1, lam=1e6, substeps=1)
    r = cloop.run_scenario(dp, fw, sc)
    assert r.state == "divergent" and r.fail_step > 0
    assert r.fail_t == pytest.approx(r.fail_step * dp.Ts)
    assert np.all(np.isfinite(r.w_over_h)) and len(r.t) < 1000
    assert all(math.isnan(v) for v in r.metrics.values() if v is not None)


def test_noise_is_seeded_and_reproducible():
    d = _short_design("paper-dual", 0.02, 0.04)
    dp = plant_setup.load(d)
    fw = build.build(GEN / "paper-dual" / "firmware")
    path = lambda seed: loop.SensorPath(noise=np.array([s.sigma for s in dp.sensors]), seed=seed)
    runs = [cloop.run_scenario(dp, fw, cloop.ScenarioConfig("active", dp.Ts, 0.02, 0.04, path=path(s)))
            for s in (1, 1, 2)]
    np.testing.assert_array_equal(runs[0].command, runs[1].command)
    assert not np.array_equal(runs[0].command, runs[2].command)


SAN_SCRIPT = """
import json, sys
import numpy as np
from flutterquell.harness import build, cloop, plant_setup
d = json.loads(open(sys.argv[1]).read())
d["scenario"] = {"t_on_s": 0.01, "t_end_s": 0.02, "dt_s": 1e-4}
dp = plant_setup.load(d)
for folder in ("firmware", "firmware-fixed"):
    fw = build.build(sys.argv[2] + "/" + folder)
    mod = cloop.loop_module(fw, sanitize=True)
    for kind, Ts in (("active", dp.Ts), ("shunt", dp.Ts_shunt), ("ideal", dp.Ts_shunt)):
        path = cloop.SensorPath(noise=np.full(2 if kind == "active" else 2, 1e-7), adc_bits=12,
                                full_scale=np.full(2, 1e-2 if kind == "active" else 300.0), delay=1, seed=1)
        r = cloop.run_scenario(dp, fw, cloop.ScenarioConfig(kind, Ts, 0.01, 0.02, path=path, u_limit=0.5),
                               module=mod)
        assert r.state == "ok" and len(r.t) > 0, (folder, kind, r.state)
print("sanitized loop ok")
"""


@pytest.mark.slow
def test_loop_runs_clean_under_address_and_undefined_sanitizers(tmp_path):
    """The plant, the loop and the firmware built with -fsanitize=address,undefined run every
    scenario kind (double and fixed point) without a report (the process aborts on one)."""
    script = tmp_path / "san.py"
    script.write_text(SAN_SCRIPT)
    r = subprocess.run([sys.executable, str(script), str(GEN / "paper-dual" / "design.json"), str(GEN / "paper-dual")],
                       env=build.sanitizer_env(), capture_output=True, text=True, timeout=900, check=False)
    assert r.returncode == 0, r.stderr[-4000:]
    assert "sanitized loop ok" in r.stdout
