"""results.json records each scenario's durations and rate, and its units once.

Expected values: design.json (the firmware's and the shunt's sample periods, the scenario times
of the case) and the recorded histories themselves (their last time and their step).
"""
from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

GEN = Path(__file__).resolve().parents[1] / "firmware_c" / "generated"


def test_timing_record_is_consistent():
    from flutterquell.harness import sil
    t = sil.timing(1e-4, 0.5, 2.0)
    assert t["sample_rate_hz"] == pytest.approx(1e4) and t["controlled_window_s"] == pytest.approx(1.5)
    # exact: scenario times given by the scenario definition, not computed
    assert t["duration_s"] == t["t_end_s"] == 2.0 and t["t_on_s"] == 0.5


@pytest.mark.slow
def test_results_json_records_durations_and_rates(tmp_path):
    """paper-single, quick scenarios on the compiled loop: the active scenario at the firmware's
    rate over [0, t_end], the passive at the shunt's over three times the controlled window; the
    histories end at t_end_s."""
    from flutterquell.design import design_file
    from flutterquell.harness import sil
    from flutterquell.harness.plant import setup as plant_setup
    from flutterquell.harness.build import build
    d = tmp_path / "run"
    d.mkdir()
    shutil.copy(GEN / "paper-single" / "design.json", d / "design.json")
    design = design_file.read(d / "design.json")
    fw = build(GEN / "paper-single" / "firmware", cache_dir=tmp_path / "cffi")
    scen = sil.run_scenarios(design, None, None, quick=True, firmware=fw, engine="c")
    sil.write_results(d, scen)
    res = json.loads((d / "sil" / "results.json").read_text())
    assert "units" in res and "K" in res["units"]["temperature"] and "A" in res["units"]["command"]
    dp = plant_setup.load(design)
    by = {s["name"]: s for s in res["scenarios"]}
    a, p = by["active"], by["passive"]
    assert a["sample_rate_hz"] == pytest.approx(1.0 / dp.Ts, rel=1e-12)
    assert p["sample_rate_hz"] == pytest.approx(1.0 / dp.Ts_shunt, rel=1e-12)
    assert a["t_on_s"] == p["t_on_s"] == pytest.approx(dp.t_on)
    assert a["t_end_s"] == pytest.approx(dp.t_end)
    assert p["controlled_window_s"] == pytest.approx(3.0 * (dp.t_end - dp.t_on))
    h = np.load(d / "sil" / "histories.npz")
    for name, s in by.items():
        t = h[f"{name}_t"]
        assert abs(t[-1] - s["t_end_s"]) <= 1.5 * np.max(np.diff(t)), name       # within one recorded step
