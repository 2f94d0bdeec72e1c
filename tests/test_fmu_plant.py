"""The plant unit (compiled plant as an FMU) coupled by name to the controller and shunt units.

Reference: `flutterquell sil`'s compiled loop (:func:`harness.cloop.run_scenario`: plant and
firmware in C, what `sil` runs by default) and, independently, the numpy loop
(:mod:`harness.loop`: the reference plant). The plant unit integrates the same equations with
the same Newmark/Newton algorithm and tolerance, compiled with other flags (no FMA), so the
trajectories agree to round-off (~1e-13 of the signal's range, the plant equivalence); the
controller and shunt units run the very same firmware C. Hence the closed-loop amplitudes
must agree to 1e-9 relative (observed ~1e-14) with the same verdict.
"""
from __future__ import annotations

import json
import shutil
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")

from flutterquell.harness import build, cloop, cosim, fmu, loop, plant_setup, sil
from fmpy.fmi1 import FMICallException
from fmpy.validation import validate_fmu

from tests.fmu_helpers import asan_cycles, have_cc, model_description

ROOT = Path(__file__).resolve().parent.parent
SINGLE = ROOT / "firmware_c" / "generated" / "paper-single"
REL = 1e-9
METRICS = ("uncontrolled_peak_w_over_h", "controlled_peak_w_over_h", "uncontrolled_amplitude_w_over_h",
           "controlled_amplitude_w_over_h", "max_command_ratio")


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """paper-single's design folder with all three units (the plant build takes ~10-20 s)."""
    d = tmp_path_factory.mktemp("fmu-plant") / "paper-single"
    d.mkdir()
    shutil.copyfile(SINGLE / "design.json", d / "design.json")
    shutil.copytree(SINGLE / "firmware", d / "firmware")
    written, notes = fmu.build_units(d)
    assert notes == []
    design = json.loads((d / "design.json").read_text())
    return d, {p.stem.rsplit("_", 1)[1]: p for p in written}, design, plant_setup.load(design)


def _vars(path, causality):
    return {v.get("name") for v in model_description(path).iter("ScalarVariable") if v.get("causality") == causality}


def test_plant_unit_valid_and_coupled_by_name(built):
    _d, paths, _design, dp = built
    assert validate_fmu(str(paths["plant"])) == []
    plant_in, plant_out = _vars(paths["plant"], "input"), _vars(paths["plant"], "output")
    assert _vars(paths["controller"], "input") <= plant_out                 # sensors by name
    assert {n for n in _vars(paths["controller"], "output") if n.startswith("V_command_")} <= plant_in
    assert _vars(paths["shunt"], "input") <= plant_out                      # V_<patch>
    assert {n for n in _vars(paths["shunt"], "output") if n.startswith("I_command_")} <= plant_in
    root = model_description(paths["plant"])
    assert float(root.find("DefaultExperiment").get("stepSize")) == dp.Ts
    start = {v.get("name"): float(next(iter(v)).get("start")) for v in root.iter("ScalarVariable")
             if v.get("causality") == "parameter"}
    assert start["lambda"] == dp.case.flow.lambda_ and start["mu_over_mach"] == dp.case.flow.mu_over_mach
    assert start["dT"] == dp.setup.dT and start["w0_over_h"] == 0.01 and start["dt_s"] == dp.Ts
    assert start["t_switch_s"] == dp.t_on and start["drive"] == 1


def test_plant_unit_steps_multiples_and_refuses_the_rest(built):
    """Communication step 3 dt_s accepted (= three internal steps, same state as 3 x dt_s);
    1.5 dt_s refused with fmi2Error and a logged message; dT is fixed at the design point."""
    _d, paths, design, dp = built
    with cosim.CosimUnit(paths["plant"]) as a, cosim.CosimUnit(paths["plant"]) as b:
        a.reset(); b.reset()
        a.advance(3 * dp.Ts)
        for _ in range(3):
            b.advance(dp.Ts)
        names = fmu.signal_names(design)["sensors"] + ["w_over_h"]
        assert np.array_equal(a.get(names), b.get(names))
        with pytest.raises(FMICallException):
            a.slave.doStep(3 * dp.Ts, 1.5 * dp.Ts)
        assert a.messages[-1][0] == 3 and "not a multiple of the plant's internal step" in a.messages[-1][1]
    with cosim.CosimUnit(paths["plant"], parameters={"dT": dp.setup.dT + 5.0}) as c:
        with pytest.raises(FMICallException):
            c.reset()
        assert "was built at dT" in c.messages[-1][1]


def test_plant_unit_at_another_flow_matches_the_reference_plant(built):
    """lambda and mu/M away from the design point: the unit rescales its model (stiffness
    proportional to lambda, damping to sqrt(lambda mu/M)) and follows the numpy ReducedPlant
    built at that point (uncontrolled, 3000 steps: growth into the limit cycle)."""
    from flutterquell.design.plant import ReducedPlant
    _d, paths, _design, dp = built
    rom, lam, mu = dp.setup.rom, 1.1 * dp.case.flow.lambda_, 2.0 * dp.case.flow.mu_over_mach
    ref = ReducedPlant(rom, lam, mu, dT=dp.setup.dT, dt=dp.Ts, electrical="voltage",
                       sensors=[(0.75 * rom.a, 0.5 * rom.b_width)] + [(s.x, s.y) for s in dp.sensors])
    want = np.array([ref.step(np.zeros(rom.n_patches)).w[0] / rom.h for _ in range(3000)])
    with cosim.CosimUnit(paths["plant"], parameters={"lambda": lam, "mu_over_mach": mu}) as p:
        p.reset()
        got = []
        for _ in range(3000):
            p.advance(dp.Ts)
            got.append(p.get(["w_over_h"])[0])
    assert np.max(np.abs(want)) > 0.05                      # a real limit-cycle growth, not a decay
    assert np.max(np.abs(np.array(got) - want)) <= REL * np.max(np.abs(want))


def test_plant_failure_is_fmi2_error_naming_the_step(built):
    """A non-finite drive stops the plant with fmi2Error and a message naming the step and the
    input, and further steps are refused (no silent NaN). (A huge but finite voltage is not a
    failure: the membrane stiffening holds the panel near w/h = 0.3 even at 1e12 V.)"""
    _d, paths, design, dp = built
    names = fmu.signal_names(design)
    with cosim.CosimUnit(paths["plant"]) as p:
        p.reset()
        p.advance(dp.Ts)
        p.set(names["V_command"], [float("nan")] * len(names["V_command"]))
        with pytest.raises(FMICallException):
            p.advance(dp.Ts)
        status, msg = p.messages[-1]
        assert status == 3 and f"plant step 2 (t = {2 * dp.Ts:.9g} s): input {names['V_command'][0]} is not finite" in msg
        with pytest.raises(FMICallException):
            p.advance(dp.Ts)


def _same(ref, got):
    for k in METRICS:
        a, b = ref.metrics[k], got.metrics[k]
        assert abs(a - b) <= REL * abs(a) + 1e-300, (k, a, b)
    assert np.max(np.abs(ref.w_over_h - got.w_over_h)) <= REL * np.max(np.abs(ref.w_over_h))


@pytest.mark.slow
def test_controller_and_plant_units_reproduce_sil_active(built):
    """FMPy master, controller unit + plant unit == the SIL `active` scenario (same verdict; ~15 s
    on top of the fixture; the controller unit alone against the plant runs in the default suite)."""
    d, paths, design, dp = built
    fw = build.build(d / "firmware")
    compiled = cloop.run_scenario(dp, fw, cloop.ScenarioConfig("active", dp.Ts, dp.t_on, dp.t_end))
    numpy_loop = loop.run_active(dp.setup, dp.sensors, fw.controller(), dp.Ts, dp.t_on, dp.t_end)
    names = fmu.signal_names(design)
    with cosim.CosimUnit(paths["controller"], names["u"] + names["V_command"]) as c, \
            cosim.CosimUnit(paths["plant"]) as p:
        got = cosim.active_cosim(c, p, names, dp.t_on, dp.t_end)
        assert c.messages == [] and p.messages == []
    for ref in (compiled, numpy_loop):
        assert sil._complete(got.metrics) == sil._complete(ref.metrics) is True
        _same(ref, got)


@pytest.mark.slow
def test_shunt_and_plant_units_reproduce_sil_passive(built):
    """Shunt unit + plant unit (drive 2, dt_s = shunt period) == the SIL `passive` scenario (~50 s)."""
    d, paths, design, dp = built
    t_end = dp.t_on + 3.0 * (dp.t_end - dp.t_on)
    fw = build.build(d / "firmware")
    compiled = cloop.run_scenario(dp, fw, cloop.ScenarioConfig("shunt", dp.Ts_shunt, dp.t_on, t_end))
    numpy_loop = loop.run_shunt(dp.setup, fw.shunt(), dp.Ts_shunt, dp.t_on, t_end)
    names = fmu.signal_names(design)
    with cosim.CosimUnit(paths["shunt"], names["I_command"]) as s, \
            cosim.CosimUnit(paths["plant"], parameters={"drive": 2, "dt_s": dp.Ts_shunt}) as p:
        got = cosim.shunt_cosim(s, p, names, dp.setup.rom.V_max, dp.t_on, t_end)
    for ref in (compiled, numpy_loop):
        assert sil._complete(got.metrics) == sil._complete(ref.metrics) is True
        _same(ref, got)


@pytest.mark.slow
@pytest.mark.skipif(not have_cc(), reason="no C compiler")
def test_plant_reset_cycles_leak_nothing_under_asan(built, tmp_path):
    """The plant unit's 50 reset cycles (fq_plant_init/free each time) under ASan/LSan."""
    r = asan_cycles(built[1]["plant"], tmp_path, nan=False)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "live_blocks 0 errors_logged 50" in r.stdout
