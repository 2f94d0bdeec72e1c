"""The SIL scenario loop in C (harness/plant/cloop.py) against the numpy loop (harness/loop.py) on the
numpy reference plant (``plant="numpy"``: an independent plant implementation; the python
engine's default, the compiled plant, is bit-identical instead: tests/test_sil_engines.py).

Both run the same firmware (the C loop links it, the numpy loop calls its cffi build) against
the same equations, so every scenario metric agrees to round-off and every verdict is the
same. Tolerance 1e-9 relative to the metric's scale: w/h measures against the uncontrolled
amplitude (a measure near zero, such as the static deflection, has no relative precision of
its own), percentages against 100 %, the rest against themselves. The observed differences
are ~1e-13; fixed point can differ by one LSB of an input in rare samples (a plant value
within round-off of a rounding boundary), and so can float: their residual measures are
compared at the firmware's precision floor (LOW_PRECISION_FLOOR). The 12-bit ADC
scenario is the exception: one flipped code changes the suppressed noise floor's realisation,
so its measures after t_on are compared to one ADC step (see assert_same_scenarios).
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
from flutterquell.harness import build, loop, sil
from flutterquell.harness.plant import cloop, setup as plant_setup

ROOT = Path(__file__).resolve().parent.parent
GEN = ROOT / "firmware_c" / "generated"
REL = 1e-9
CASES = ["paper-single", "paper-dual", "paper-thermal-20", "paper-thermal-30"]
SKIP = {"plant_time_s", "firmware_time_s"}


def _lsb_w_over_h(ja: dict) -> float:
    """One ADC step in w/h of the quantised scenario (full scale 2 max(amp, 0.05) h, see sil)."""
    amp = ja["uncontrolled_amplitude_w_over_h"] + abs(ja["static_w_over_h"])
    return 2.0 * 2.0 * max(amp, 0.05) / 2 ** ja["adc_bits"]


LOW_PRECISION_FLOOR = 1e-5
"""Float and fixed-point firmware round their inputs and every operation to 24 bits or to
their Q formats: a plant difference of round-off (1e-14) occasionally crosses a rounding
boundary, and the closed loop carries that one-ulp (one-LSB) change on. The measures of the
suppressed or slowly decaying residual (observed up to 3.5e-6 of the uncontrolled amplitude,
paper-single's lightly damped shunt in fixed point) and the command peak are then compared
to 1e-5 of the amplitude (of the peak for the command): three orders below the strictest
criterion (1 %), so no verdict can depend on it. Everything measured before the law acts
stays at 1e-9."""


def assert_same_scenarios(ref: list, got: list, low_precision: bool = False) -> None:
    """Metrics within REL of their scale, identical verdicts and settling counts.

    With ADC quantisation a reading within round-off of a code boundary can take the other
    code (one LSB), so the suppressed noise floor is another realisation: there the measures
    after t_on agree to one LSB in w/h (and the verdict is the same), the rest to REL.
    """
    assert [s.name for s in ref] == [s.name for s in got]
    for a, b in zip(ref, got):
        ja, jb = a.to_json(), b.to_json()
        amp = ja["uncontrolled_amplitude_w_over_h"]
        assert ja["passed"] == jb["passed"], a.name
        lsb = _lsb_w_over_h(ja) if ja.get("adc_bits") else 0.0
        for k, va in ja.items():
            vb = jb[k]
            if k in SKIP:
                continue
            if isinstance(va, (str, bool)) or va is None or (isinstance(va, int) and not lsb):
                assert va == vb, (a.name, k)
                continue
            scale = amp if "w_over_h" in k else (100.0 if "percent" in k else abs(va))
            tol = REL * max(scale, 1e-300)
            if low_precision and (k.startswith(("controlled", "static")) or "percent" in k
                                  or "amplitude_difference" in k):
                floor = LOW_PRECISION_FLOOR * amp
                if "percent" in k:
                    floor = 100.0 * floor / max(ja["uncontrolled_peak_w_over_h"], 1e-300)
                tol = max(tol, floor)
            if low_precision and k == "max_command_ratio":
                tol = max(tol, LOW_PRECISION_FLOOR * abs(va))
            if lsb and k.startswith("controlled"):
                tol = max(tol, lsb)
            elif lsb and "percent" in k:
                tol = max(tol, 100.0 * lsb / max(ja["uncontrolled_peak_w_over_h"], 1e-300))
            elif lsb and k in ("static_w_over_h", "max_command_ratio", "settling_cycles"):
                tol = max(tol, lsb if k == "static_w_over_h" else (2.0 if k == "settling_cycles" else 0.05))
            assert abs(va - vb) <= tol, (a.name, k, va, vb)


def _short_design(case: str, t_on: float, t_end: float) -> dict:
    d = copy.deepcopy(json.loads((GEN / case / "design.json").read_text()))
    d["scenario"] = {"t_on_s": t_on, "t_end_s": t_end, "dt_s": 1e-4}
    return d


def _both(design: dict, fw: build.Firmware) -> tuple[list, list]:
    Ts = sil.shunt_period(design)

    def shunt_at(ts):
        assert abs(ts - Ts) < 1e-15
        return fw.shunt()
    # without a scheduled design's ramp scenarios: harness.ramp on the numpy plant in either engine
    # (the same code in both; tests/test_schedule.py checks them)
    ref = sil.run_scenarios(design, fw.controller(), shunt_at, firmware=fw, engine="python", plant="numpy",
                            ramps=False)
    got = sil.run_scenarios(design, fw.controller(), shunt_at, firmware=fw, engine="c", ramps=False)
    for a, b in zip(ref, got):          # the same scheduling inputs: the design's point, inside the grid
        want = 0 if a.mode == "active" and design.get("schedule") is not None else None
        assert a.result.schedule_status == b.result.schedule_status == want, a.name
    return ref, got


@pytest.mark.parametrize("folder", ["firmware", "firmware-fixed"])
def test_scenarios_match_the_numpy_loop_fast(folder):
    """paper-dual, every scenario (noise, ADC, delay, saturation, synthetic and ideal shunts)
    over a shortened window, double and fixed-point firmware."""
    d = _short_design("paper-dual", 0.1, 0.2)
    ref, got = _both(d, build.build(GEN / "paper-dual" / folder))
    assert_same_scenarios(ref, got, low_precision=folder.endswith("fixed"))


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
    assert_same_scenarios(ref, got, low_precision=ntype != "double")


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
    # exact: the same run twice on one machine (determinism)
    np.testing.assert_array_equal(runs[0].command, runs[1].command)
    assert not np.array_equal(runs[0].command, runs[2].command)


SAN_SCRIPT = """
import json, sys
import numpy as np
from flutterquell.harness import build
from flutterquell.harness.plant import cloop, setup as plant_setup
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


def test_drop_in_interface_of_harness_loop():
    """cloop.run_active / run_shunt take harness.loop's arguments (any firmware object, called
    back from C; a build.Firmware is linked in) and give the same results."""
    d = _short_design("paper-dual", 0.05, 0.1)
    dp = plant_setup.load(d)
    fw = build.build(GEN / "paper-dual" / "firmware")
    ref_active, ref_shunt = sil.reference_firmware(d)
    a = loop.run_active(dp.setup, dp.sensors, ref_active, dp.Ts, 0.05, 0.1)
    for firmware in (ref_active, fw):
        b = cloop.run_active(dp.setup, dp.sensors, firmware, dp.Ts, 0.05, 0.1)
        assert abs(a.metrics["controlled_peak_w_over_h"] - b.metrics["controlled_peak_w_over_h"]) \
            <= REL * a.metrics["uncontrolled_amplitude_w_over_h"]
    a = loop.run_shunt(dp.setup, ref_shunt(dp.Ts_shunt), dp.Ts_shunt, 0.05, 0.1)
    b = cloop.run_shunt(dp.setup, ref_shunt(dp.Ts_shunt), dp.Ts_shunt, 0.05, 0.1)
    np.testing.assert_allclose(b.w_over_h, a.w_over_h, rtol=0, atol=REL * np.max(np.abs(a.w_over_h)))
    a = loop.run_shunt(dp.setup, None, dp.Ts_shunt, 0.05, 0.1, ideal=dp.shunts)
    b = cloop.run_shunt(dp.setup, None, dp.Ts_shunt, 0.05, 0.1, ideal=dp.shunts)
    np.testing.assert_allclose(b.w_over_h, a.w_over_h, rtol=0, atol=REL * np.max(np.abs(a.w_over_h)))


def test_a_shunt_scenario_without_shunts_is_refused_not_run():
    """A shunt or ideal R-L batch on an active-only design (no shunts, a firmware without a shunt
    law) is one ValueError before the C loop is entered (it read past the empty shunt arrays)."""
    from types import SimpleNamespace as NS

    from flutterquell.harness.plant.cloop import ScenarioConfig, _batch_kind
    dp = NS(setup=NS(rom=NS(n_patches=2)), shunts=[])
    fw = NS(manifest={"parts": {"controller": True, "shunt": False}})
    with pytest.raises(ValueError, match="needs shunts"):
        _batch_kind([dp], [ScenarioConfig("ideal", 5e-5, 0.1, 0.2)], None, None)
    with pytest.raises(ValueError, match="shunt law"):
        _batch_kind([dp], [ScenarioConfig("shunt", 5e-5, 0.1, 0.2)], fw, None)
