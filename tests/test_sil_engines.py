"""The two SIL engines agree bit for bit (issue 29): both step the compiled plant.

``--engine c`` runs the whole loop in C with the firmware linked in; ``--engine python`` runs the
numpy loop (harness/loop.py: noise, ADC, delay, hold, switch-on, hand-over) calling the
firmware's cffi build, stepping the same compiled plant (harness/plant/cplant.py). The two do the
same floating-point operations in the same order, so every history is identical and every
metric agrees to 1e-9 (the issue's criterion) in every scenario, the quantised one included.

Why sharing the plant is needed: with a 12-bit ADC the loop is open below one LSB, so a
round-off difference between two plants grows at the flutter rate (33 1/s) until an ADC code
flips, about 0.53 s after the switch-on on paper-dual (docs/explanation/sil-engine-agreement.md).
The numpy reference plant (``plant="numpy"``) agrees to round-off only; tests/test_cloop.py
keeps comparing it with the C loop.
"""
from __future__ import annotations

import copy
import json
import shutil
from pathlib import Path

import numpy as np
import pytest
from flutterquell.harness import build, loop, sil
from flutterquell.harness.plant import setup as plant_setup

GEN = Path(__file__).resolve().parents[1] / "firmware_c" / "generated"
REL = 1e-9
TIMES = {"plant_time_s", "firmware_time_s"}


def _short(case: str, t_on: float, t_end: float) -> dict:
    d = copy.deepcopy(json.loads((GEN / case / "design.json").read_text()))
    d["scenario"] = {"t_on_s": t_on, "t_end_s": t_end, "dt_s": 1e-4}
    return d


def _run(design, fw, engine):
    """sil's scenarios with the engine's default plant (what ``flutterquell sil --engine`` runs),
    without a scheduled design's ramp scenarios: those run harness.ramp on the numpy reference
    plant whatever the engine (the same code in both; tests/test_schedule.py checks them)."""
    return sil.run_scenarios(design, fw.controller(), lambda ts: fw.shunt(), firmware=fw, engine=engine,
                             ramps=False)


@pytest.mark.parametrize("folder", ["firmware", "firmware-fixed"])
def test_python_engine_is_the_c_engine_bit_for_bit(folder):
    """paper-dual, every scenario (noise + 12-bit ADC + delay, half saturation, synthetic and
    ideal shunts) over a short window: identical histories, metrics to 1e-9. The firmware is
    gain-scheduled: both engines give it the design's operating point (inside the grid, valid:
    status 0, not the robust set's bit), so the same blended law runs in both."""
    d = _short("paper-dual", 0.03, 0.06)
    assert d.get("schedule") is not None
    fw = build.build(GEN / "paper-dual" / folder)
    c, py = _run(d, fw, "c"), _run(d, fw, "python")
    assert [s.name for s in c] == [s.name for s in py] and len(c) == 5
    for a, b in zip(c, py):
        want = 0 if a.mode == "active" else None
        assert a.result.schedule_status == b.result.schedule_status == want, a.name
        for k in ("t", "w_over_h", "command"):
            # exact: both engines do the same floating-point operations in the same order
            np.testing.assert_array_equal(getattr(a.result, k), getattr(b.result, k), err_msg=f"{a.name} {k}")
        _assert_same_json(a.to_json(), b.to_json(), a.name)


def test_numpy_reference_plant_differs_by_round_off_only():
    """The reference plant (BLAS, LAPACK) is not bit-identical but within 1e-9: the bit-for-bit
    check above is a real one, and the independent plant stays reachable."""
    dp = plant_setup.load(_short("paper-dual", 0.03, 0.06))
    fw = build.build(GEN / "paper-dual" / "firmware")
    w = {plant: loop.run_active(dp.setup, dp.sensors, fw.controller(), dp.Ts, dp.t_on, dp.t_end, plant=plant).w_over_h
         for plant in loop.PLANTS}
    dw = np.max(np.abs(w["c"] - w["numpy"]))
    assert 0.0 < dw < REL * np.max(np.abs(w["c"]))


def _assert_same_json(ja: dict, jb: dict, name: str) -> None:
    assert ja.keys() == jb.keys(), name
    for k, va in ja.items():
        if k in TIMES:
            continue
        vb = jb[k]
        if isinstance(va, float) and isinstance(vb, float):
            assert abs(va - vb) <= REL * abs(va) or va == vb, (name, k, va, vb)
        else:
            assert va == vb, (name, k, va, vb)


@pytest.mark.slow
@pytest.mark.parametrize("case", ["paper-dual", "paper-single"])
def test_sil_command_engines_agree_on_the_committed_design(case, tmp_path, capsys):
    """``flutterquell sil`` on the committed design and firmware, full windows: the same
    controlled peak (and every other measure, the shunt-rate sweep included) in every scenario
    to 1e-9 relative with --engine c and --engine python (the sweep's C firmware is generated
    for each rate, the python engine's is the reference law); the same exit code."""
    from flutterquell.cli import main
    res, rc = {}, {}
    for engine in ("c", "python"):
        d = tmp_path / engine
        d.mkdir()
        shutil.copy(GEN / case / "design.json", d / "design.json")
        shutil.copytree(GEN / case / "firmware", d / "firmware")
        rc[engine] = main(["sil", str(d), "--engine", engine, "--json"])
        res[engine] = json.loads(capsys.readouterr().out)
    assert rc["c"] == rc["python"] and rc["c"] in (0, 1)
    a, b = res["c"]["scenarios"], res["python"]["scenarios"]
    assert [s["name"] for s in a] == [s["name"] for s in b]
    if case == "paper-dual":
        assert "active-noise-adc-delay" in [s["name"] for s in a]
    for sa, sb in zip(a, b):
        pa, pb = sa["controlled_peak_w_over_h"], sb["controlled_peak_w_over_h"]
        assert abs(pa - pb) <= REL * abs(pa), (sa["name"], pa, pb)
        _assert_same_json(sa, sb, sa["name"])
    # the sweep: C firmware generated per rate (c) against the Python reference law (python),
    # the same law to round-off
    ra, rb = res["c"].get("shunt_rate_sweep") or [], res["python"].get("shunt_rate_sweep") or []
    assert len(ra) == len(rb)
    for x, y in zip(ra, rb):
        _assert_same_json(x, y, f"shunt_rate_sweep {x.get('rate_hz')}")
