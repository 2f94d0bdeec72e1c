"""FMI 2.0 co-simulation units (issue 18): validity, equivalence with the compiled SIL loop,
memory discipline under ASan, and the refusals (bad options, bad step, no shunts).

The units wrap paper-single's firmware, generated afresh by the current codegen into each
test folder (tests.fmu_helpers.fresh_design). The co-simulation tests run the SIL
scenarios of :mod:`harness.loop` (the numpy loop, with its default numpy plant) with
FMPy as the master of the unit in place of the cffi module of the same firmware: the unit
compiles the very same C, so every amplitude must agree to round-off (1e-9 relative: another
compiler invocation may contract or reorder floating-point operations; observed: identical).
The units against the compiled loop (plant unit + law unit): tests/test_fmu_plant.py.
"""
from __future__ import annotations

import ctypes
import hashlib
import json
import re
import shutil
import zipfile
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")

from flutterquell.harness import build, loop, sil  # noqa: E402 (after the importorskip / path set-up above)
from flutterquell.harness.fmu import cosim, units as fmu  # noqa: E402
from flutterquell.harness.plant import setup as plant_setup  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402 (after the importorskip / path set-up above)

from flutterquell.cli import main  # noqa: E402 (after the importorskip / path set-up above)
from tests.fmu_helpers import SINGLE, asan_cycles, fresh_design, have_cc, model_description  # noqa: E402 (after the importorskip / path set-up above)

REL = 1e-9
SENSORS = ["w_response", "w_aux"]
FAULT_MASK = 0x3FFF   # the fault bits of out.fault (0x4000 is the command-at-limit status)
METRICS = ("uncontrolled_peak_w_over_h", "controlled_peak_w_over_h", "uncontrolled_amplitude_w_over_h",
           "controlled_amplitude_w_over_h", "max_command_ratio")


@pytest.fixture(scope="module")
def units(tmp_path_factory):
    d = fresh_design(tmp_path_factory.mktemp("fmu") / "paper-single")
    written, notes = fmu.build_units(d, ["controller", "shunt"])
    return d, {p.stem.rsplit("_", 1)[1]: p for p in written}, notes


@pytest.fixture(scope="module")
def plant_single():
    """The plant, sensors and scenario of paper-single, from its design.json (harness.plant.setup)."""
    return plant_setup.load(json.loads((SINGLE / "design.json").read_text()))


def test_units_written_and_valid(units):
    _d, paths, notes = units
    assert set(paths) == {"controller", "shunt"} and notes == []
    for p in paths.values():
        assert validate_fmu(str(p)) == [], p.name


def test_model_description_from_design(units):
    """Names, units, step size and the fixed-step flag come from design.json and the manifest."""
    d, paths, _ = units
    design = json.loads((d / "design.json").read_text())
    man = json.loads((d / "firmware" / "manifest.json").read_text())
    root = model_description(paths["controller"])
    cs = root.find("CoSimulation")
    assert cs.get("canHandleVariableCommunicationStepSize") == "false"
    assert float(root.find("DefaultExperiment").get("stepSize")) == man["sample_period_s"]
    var = {v.get("name"): v for v in root.iter("ScalarVariable")}
    for s in design["active"]["observer"]["sensors"]:
        assert var[s["name"]].get("causality") == "input"
        assert var[s["name"]].find("Real").get("unit") == s["unit"]
    for p in design["patches"]:
        assert var[f"V_command_{p['name']}"].find("Real").get("unit") == "V"
        assert var[f"u_{p['name']}"].get("causality") == "output"
    sh = model_description(paths["shunt"])
    assert float(sh.find("DefaultExperiment").get("stepSize")) == design["shunts"][0]["sample_period_s"]
    names = {v.get("name") for v in sh.iter("ScalarVariable")}
    assert {f"V_{s['patch']}" for s in design["shunts"]} <= names
    assert {f"I_command_{s['patch']}" for s in design["shunts"]} <= names


def test_firmware_compiled_unchanged(units):
    """The unit ships the firmware's own C files byte for byte (no second copy of the law)."""
    d, paths, _ = units
    for kind, law in (("controller", "controller.c"), ("shunt", "shunt.c")):
        with zipfile.ZipFile(paths[kind]) as z:
            assert z.read(f"sources/{law}") == (d / "firmware" / law).read_bytes()
            assert f"binaries/linux64/{paths[kind].stem}.so" in z.namelist()


def _sample(unit, inputs, x, outputs):
    """One communication step read at t_k: (outputs, fault, invalid) of this sample, then doStep
    (after which the unit holds the same sample until inputs are set again)."""
    unit.set(inputs, x)
    got = unit.get(outputs)
    fault, invalid = unit.integer("fault"), unit.integer("invalid")
    unit.advance()
    return got, fault, invalid


def _same(r_ref, r_fmu):
    for k in METRICS:
        a, b = r_ref.metrics[k], r_fmu.metrics[k]
        assert abs(a - b) <= REL * abs(a) + 1e-300, (k, a, b)
    scale = np.max(np.abs(r_ref.w_over_h))
    assert np.max(np.abs(r_ref.w_over_h - r_fmu.w_over_h)) <= REL * scale


def test_controller_unit_reproduces_sil_active(units, plant_single):
    """FMPy + controller unit against the plant == `flutterquell sil`'s compiled active scenario."""
    d, paths, _ = units
    dp, design = plant_single, json.loads((d / "design.json").read_text())
    fw = build.build(d / "firmware").controller()
    ref = loop.run_active(dp.setup, dp.sensors, fw, dp.Ts, dp.t_on, dp.t_end)
    with cosim.CosimUnit(paths["controller"], fmu.signal_names(design)["u"]) as unit:
        assert unit.step_size == dp.Ts
        got = loop.run_active(dp.setup, dp.sensors, unit, dp.Ts, dp.t_on, dp.t_end)
        assert unit.messages == []
    assert sil._complete(got.metrics) == sil._complete(ref.metrics) is True
    assert got.schedule_status == ref.schedule_status == 0      # the scenario's point, inside the grid
    _same(ref, got)


# The operating points of a scheduled run (lambda, T [K], lambda valid, T valid) and their samples;
# paper-single's grid: lambda 145 .. 580, T 0 .. 28.8 K. The status each point gives by the
# firmware contract (design.scheduled_law STATUS_*): inside 0, lambda beyond the grid 1 (clipped),
# a NaN value or a cleared flag 4 (the robust set).
SCHEDULE_RUN = [((290.0, 0.0, True, True), 8, 0), ((500.0, 10.0, True, True), 8, 0),
                ((700.0, 10.0, True, True), 6, 1), ((np.nan, 10.0, True, True), 6, 4),
                ((290.0, 0.0, False, True), 6, 4), ((200.0, 5.0, True, True), 6, 0)]


def _scheduled_samples(law, status, y):
    """(u_p1, status) per sample of ``law`` (the cffi controller or a controller unit) over
    SCHEDULE_RUN: the first point set before the reset, each next one before its first sample;
    ``status(law)``: the scheduling status of the sample just run."""
    u, st, k = [], [], 0
    for j, (point, n, _) in enumerate(SCHEDULE_RUN):
        law.set_operating_point(*point)
        if j == 0:
            law.reset()
        for _ in range(n):
            u.append(float(law.step(y[k])[0])); st.append(status(law)); k += 1
    return np.array(u), st


def _expected_status():
    """The status per sample by the contract: the first sample runs on the point set before the
    reset; a changed point loads its tables in that sample's update, so each segment's first
    sample still reports the previous point's status."""
    st = []
    for j, (_, n, s) in enumerate(SCHEDULE_RUN):
        st += [SCHEDULE_RUN[j - 1][2] if j else s] + [s] * (n - 1)
    return st


def test_scheduling_inputs_follow_the_firmware_set_schedule(units):
    """The scheduled controller unit's scheduling inputs are the firmware's set_schedule: set
    before the initialisation they rule the first sample (as set_operating_point + reset); a
    changed value rules from the next output; NaN or a cleared flag: the robust set (status 4);
    lambda beyond the grid: clipped (1). Commands to REL and schedule_status exactly (integers)
    against the cffi build of the same C, statuses as the contract says, and the scheduled
    commands are not the robust set's (no silent fallback)."""
    d, paths, _ = units
    fw = build.build(d / "firmware").controller()
    y = 1e-4 * np.sin(np.outer(np.arange(1, 41), [1.0, 0.7]))
    want, want_st = _scheduled_samples(fw, lambda f: int(f.outputs.schedule), y)
    with cosim.CosimUnit(paths["controller"], ["u_p1"]) as unit:
        assert unit.scheduled and unit.input_names == SENSORS
        assert unit.schedule_names == list(fmu.SCHEDULE_INPUTS)
        got, got_st = _scheduled_samples(unit, lambda u: u.integer("schedule_status"), y)
        assert unit.messages == []
    fw.reset()                      # the firmware without set_schedule since init: the robust set
    fw2 = build.build(d / "firmware").controller()
    robust = [float(fw2.step(yk)[0]) for yk in y[:8]]
    with cosim.CosimUnit(paths["controller"], ["u_p1"]) as unit:     # unconnected: flags start 0
        unit.reset()
        assert [float(unit.step(yk)[0]) for yk in y[:8]] == pytest.approx(robust, rel=REL, abs=1e-300)
        assert unit.integer("schedule_status") == 4
    assert got == pytest.approx(want, rel=REL, abs=1e-300)
    assert got_st == want_st == _expected_status()
    # the design point's tables are not the robust set's: the commands differ well above REL
    assert np.max(np.abs(want[:8] - robust)) > 1e-3 * np.max(np.abs(robust))


@pytest.mark.slow
def test_shunt_unit_reproduces_sil_passive(units, plant_single):
    """FMPy + shunt unit against the plant == the compiled `passive` scenario (about 25 s)."""
    d, paths, _ = units
    dp, design = plant_single, json.loads((d / "design.json").read_text())
    t_end = dp.t_on + 3.0 * (dp.t_end - dp.t_on)
    ref = loop.run_shunt(dp.setup, build.build(d / "firmware").shunt(), dp.Ts_shunt, dp.t_on, t_end)
    with cosim.CosimUnit(paths["shunt"], fmu.signal_names(design)["I_command"]) as unit:
        got = loop.run_shunt(dp.setup, unit, dp.Ts_shunt, dp.t_on, t_end)
    assert sil._complete(got.metrics) == sil._complete(ref.metrics) is True
    _same(ref, got)


def test_feedthrough_and_reset(units):
    """Outputs at t_k are the firmware's sample of t_k's inputs; fmi2Reset restarts the law."""
    d, paths, _ = units
    fw = build.build(d / "firmware").controller()
    y = 1e-4 * np.sin(np.outer(np.arange(1, 41), [1.0, 0.7]))
    with cosim.CosimUnit(paths["controller"], ["u_p1", "V_command_p1"]) as unit:
        for rerun in range(2):
            unit.reset(); fw.reset()
            for yk in y:
                got = unit.step(yk)
                want = fw.step(yk).copy()
                assert got[0] == pytest.approx(want[0], rel=REL, abs=1e-300)
                assert got[1] == pytest.approx(fw.volts[0], rel=REL, abs=1e-300)
            assert unit.integer("fault") & FAULT_MASK == 0


@pytest.mark.parametrize("kind", ["controller", "shunt"])
def test_call_order_semantics_against_the_firmware(units, kind):
    """The call-order contract (docs/reference/fmu-semantics.md) against the cffi build of the
    same firmware C: with inputs set, a get is the sample of those inputs and does not advance
    the law (a superseded set and get change nothing); after doStep and until the next set the
    Real outputs and the fault / invalid words hold that sample; a doStep with no set since runs
    the next sample on the held readings. NaN readings make invalid / fault move. Tolerance REL:
    the same C compiled twice (may contract differently; observed identical)."""
    d, paths, _ = units
    fw = getattr(build.build(d / "firmware"), kind)()
    inputs, outs = (SENSORS, ["u_p1"]) if kind == "controller" else (["V_p1"], ["I_command_p1"])
    x = (1e-4 if kind == "controller" else 50.0) * np.sin(np.outer(np.arange(1, 41), [1.0, 0.7][:len(inputs)]))
    x[12:24, 0] = np.nan             # 12 dropped samples (+2 held steps): invalid, fault bit 0 after 10

    def same(got, want):
        assert got == pytest.approx(want, rel=REL, abs=1e-300)
    faults = set()
    with cosim.CosimUnit(paths[kind], outs) as unit:
        unit.reset(); fw.reset()
        for k, xk in enumerate(x):
            unit.set(inputs, 3.0 * np.nan_to_num(xk) + 1e-5)   # superseded before the step
            unit.get(outs); unit.integer("fault")
            unit.set(inputs, xk)
            want = float(fw.step(xk)[0])
            same(unit.get(outs)[0], want)                      # feedthrough of the inputs just set
            unit.advance()
            same(unit.get(outs)[0], want)                      # held: the command of sample k
            assert unit.integer("fault") == fw.fault_word and unit.integer("invalid") == int(fw.outputs.invalid)
            faults.add(unit.integer("fault") & FAULT_MASK)
            if k % 5 == 4:                                     # a step with the readings held
                unit.advance()
                same(unit.get(outs)[0], float(fw.step(xk)[0]))
                assert unit.integer("fault") == fw.fault_word
    assert faults == {0, 1}                               # the NaN run did reach fault bit 0


def test_guid_follows_the_wrapper_templates(units, tmp_path, monkeypatch):
    """The GUID hashes the wrapper templates: a unit whose call semantics change (an edited
    law_core.c.j2) cannot pass for the old one; the same templates give the same GUID."""
    d, _paths, _ = units
    design = json.loads((d / "design.json").read_text())
    man = json.loads((d / "firmware" / "manifest.json").read_text())
    spec = fmu.controller_spec(design, man, d / "firmware")
    before = fmu._guid(spec, "2")
    shutil.copytree(fmu.TEMPLATES, tmp_path / "t")
    monkeypatch.setattr(fmu, "TEMPLATES", tmp_path / "t")
    assert fmu._guid(spec, "2") == before
    core = tmp_path / "t" / "law_core.c.j2"
    core.write_text(core.read_text().replace("u->held = 1;", "u->held = 0;"))
    assert fmu._guid(spec, "2") != before


def test_bad_communication_step_is_refused_and_logged(units):
    _d, paths, _ = units
    from fmpy.fmi1 import FMICallException
    with cosim.CosimUnit(paths["controller"], ["u_p1"]) as unit:
        unit.reset()
        with pytest.raises(FMICallException):
            unit.slave.doStep(0.0, 2.5 * unit.step_size)
        status, msg = unit.messages[-1]
        assert status == 3                                     # fmi2Error
        assert "not the firmware period" in msg and "0.00025" in msg


@pytest.mark.skipif(not have_cc(), reason="no C compiler")
@pytest.mark.parametrize("kind", ["controller", "shunt"])
def test_reset_cycles_leak_nothing_under_asan(units, kind, tmp_path):
    """50 instantiate -> step (a NaN reading mid-run) -> bad step -> reset -> step -> terminate ->
    free cycles from the unit's sources/ under ASan/UBSan (LeakSanitizer on); every callback
    allocation freed and every refused step logged."""
    _d, paths, _ = units
    r = asan_cycles(paths[kind], tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "live_blocks 0 errors_logged 50" in r.stdout


def test_design_without_shunts_gives_no_shunt_unit(tmp_path, capsys):
    """The codegen now requires shunts, so the shunt-less folder is forged: design.json edited
    and the manifest's design_sha256 set to the edited file's (the consistency check passes)."""
    d = fresh_design(tmp_path / "noshunt")
    design = json.loads((d / "design.json").read_text())
    design["shunts"] = []
    (d / "design.json").write_text(json.dumps(design))
    mp = d / "firmware" / "manifest.json"
    mp.write_text(mp.read_text().replace(json.loads(mp.read_text())["design_sha256"],
                                         hashlib.sha256((d / "design.json").read_bytes()).hexdigest()))
    written, notes = fmu.build_units(d, ["controller"])
    prefix = json.loads((d / "firmware" / "manifest.json").read_text())["prefix"]
    assert [p.name for p in written] == [f"{prefix}_controller.fmu"] and notes == []
    assert main(["fmu", str(d), "--what", "controller,shunt"]) == 0
    out = capsys.readouterr().out
    assert "no shunt unit" in out and "has no shunts" in out
    assert not list((d / "fmu").glob("*shunt*"))
    assert main(["fmu", str(d), "--what", "shunt"]) == 2
    assert "design.json shunts" in capsys.readouterr().err


def test_fmi3_units_valid_and_equal_to_the_fmi2_units(units, tmp_path, capsys):
    """--fmi 3: the controller and shunt units validate (FMI 3.0 schema), ship a buildDescription,
    export every fmi3Functions.h function, give the FMI 2.0 unit's outputs bit for bit, in both
    call orders (set -> get -> fmi3DoStep and set -> fmi3DoStep -> get read the same sample), and
    refuse a bad step with fmi3Error and a message (the FMI 3.0 plant unit: tests/test_fmu_plant.py)."""
    from fmpy.fmi1 import FMICallException
    _d, paths2, _ = units
    d3 = fresh_design(tmp_path / "fmi3")
    assert main(["fmu", str(d3), "--fmi", "3", "--what", "controller,shunt"]) == 0
    assert "note:" not in capsys.readouterr().out
    y = 1e-4 * np.sin(np.outer(np.arange(1, 31), [1.0, 0.7]))
    for kind, outs in (("controller", ["u_p1", "V_command_p1"]), ("shunt", ["I_command_p1"])):
        p3 = cosim.unit_path(d3, kind)
        assert validate_fmu(str(p3)) == [], kind
        with zipfile.ZipFile(p3) as z:
            assert "sources/buildDescription.xml" in z.namelist()
            z.extractall(tmp_path / kind)
        lib = ctypes.CDLL(str(tmp_path / kind / "binaries" / "x86_64-linux" / f"{p3.stem}.so"))
        header = (tmp_path / kind / "sources" / "fmi3Functions.h").read_text()
        exported = re.findall(r"FMI3_Export\s+\w+TYPE\s+(fmi3\w+);", header)
        assert len(exported) > 60 and all(hasattr(lib, f) for f in exported)
        with cosim.CosimUnit(p3, outs) as u3, cosim.CosimUnit(paths2[kind], outs) as u2, \
                cosim.CosimUnit(p3, outs, order="set-step-get") as u3s:
            assert u3.fmi3 and not u2.fmi3
            u3.reset(); u2.reset(); u3s.reset()
            for yk in y:
                x = yk if kind == "controller" else 100.0 * yk[:1]
                want = u2.step(x)
                assert np.array_equal(u3.step(x), want) and np.array_equal(u3s.step(x), want)
                assert u3s.integer("fault") == u2.integer("fault")     # both hold sample k after doStep
            assert u3.integer("fault") == u2.integer("fault") and u3.integer("fault") & FAULT_MASK == 0
            with pytest.raises(FMICallException):
                u3.slave.doStep(0.0, 0.5 * u3.step_size)
            assert u3.messages[-1][0] == 3 and "not the firmware period" in u3.messages[-1][1]
            if kind == "controller":                   # the scheduling inputs: the same samples, bit for bit
                st = lambda u: u.integer("schedule_status")     # noqa: E731
                u2.messages.clear(); u3s.messages.clear()
                y40 = 1e-4 * np.sin(np.outer(np.arange(1, 41), [1.0, 0.7]))
                want, want_st = _scheduled_samples(u2, st, y40)
                got, got_st = _scheduled_samples(u3s, st, y40)
                # exact: the same C, the same compiler and flags in both units
                assert np.array_equal(got, want) and got_st == want_st == _expected_status()


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("cmake") is None, reason="no cmake (FMPy's source-FMU build uses it)")
def test_source_fmu_route_rebuilds_the_binary_from_sources_alone(units, tmp_path):
    """The README's route to other platforms: FMPy's CMake build of sources/ (binaries removed)
    gives a unit whose outputs equal the shipped binary's."""
    from fmpy.build import build_platform_binary
    _d, paths, _ = units
    with zipfile.ZipFile(paths["controller"]) as z:
        z.extractall(tmp_path / "unz")
    shutil.rmtree(tmp_path / "unz" / "binaries")
    (tmp_path / "build").mkdir()
    build_platform_binary(tmp_path / "unz", build_dir=tmp_path / "build")
    rebuilt = tmp_path / "rebuilt.fmu"
    with zipfile.ZipFile(rebuilt, "w") as z:
        for f in sorted((tmp_path / "unz").rglob("*")):
            if f.is_file():
                z.write(f, f.relative_to(tmp_path / "unz").as_posix())
    y = 1e-4 * np.sin(np.outer(np.arange(1, 21), [1.0, 0.7]))
    with cosim.CosimUnit(rebuilt, ["u_p1"]) as a, cosim.CosimUnit(paths["controller"], ["u_p1"]) as b:
        a.reset(); b.reset()
        for yk in y:
            assert a.step(yk)[0] == pytest.approx(b.step(yk)[0], rel=REL, abs=1e-300)


@pytest.mark.skipif(not have_cc(), reason="no C compiler")
def test_fmi3_reset_cycles_leak_nothing_under_asan(tmp_path):
    """The FMI 3.0 controller unit's 50 reset cycles under ASan/UBSan/LSan (it allocates with
    calloc/free: FMI 3.0 has no memory callbacks)."""
    d3 = fresh_design(tmp_path / "fmi3")
    (p3,), _ = fmu.build_units(d3, ["controller"], fmi="3")
    r = asan_cycles(p3, tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "errors_logged 50" in r.stdout


@pytest.mark.parametrize("argv, option", [(["--what", "controller,bogus"], "--what"), (["--fmi", "4"], "--fmi"),
                                          (["--what", ""], "--what")])
def test_bad_options_exit_2_naming_the_option(units, argv, option, capsys):
    d, _, _ = units
    assert main(["fmu", str(d), *argv]) == 2
    err = capsys.readouterr().err
    assert re.match(rf"error: {re.escape(option)}: ", err), err
    assert "Traceback" not in err


def test_missing_firmware_is_exit_2(tmp_path, capsys):
    shutil.copyfile(SINGLE / "design.json", tmp_path / "design.json")
    assert main(["fmu", str(tmp_path)]) == 2
    assert "firmware/manifest.json" in capsys.readouterr().err
    assert not (tmp_path / "fmu").exists()


def test_compile_failure_is_exit_3_and_writes_no_unit(tmp_path, monkeypatch, capsys):
    """A unit that does not compile: one error line, exit 3, and no .fmu left behind (not even
    the units built before it)."""
    d = fresh_design(tmp_path / "cc")
    monkeypatch.setenv("CC", "false")
    assert main(["fmu", str(d), "--what", "controller,shunt"]) == 3
    err = capsys.readouterr().err
    assert "compile failed" in err and "Traceback" not in err
    assert list((d / "fmu").rglob("*.fmu")) == [] and list((d / "fmu").iterdir()) == []


def test_fault_and_invalid_variables_follow_the_firmware_api(units):
    """``fault`` is the firmware's 16-bit out.fault word (its bits in the description) and
    ``invalid`` the out.invalid mask (no ``input_fault`` any more); one NaN reading drops that
    sample (invalid bit 0, no fault), FAULT_AFTER consecutive ones set fault bit 0 (sensor 0),
    exactly as the cffi build of the same firmware reports."""
    d, paths, _ = units
    man = json.loads((d / "firmware" / "manifest.json").read_text())
    for kind in ("controller", "shunt"):
        var = {v.get("name"): v for v in model_description(paths[kind]).iter("ScalarVariable")}
        assert "input_fault" not in var
        for name in ("fault", "invalid"):
            assert var[name].get("causality") == "output" and var[name].find("Integer") is not None
        desc = var["fault"].get("description")
        assert all(b in desc for b in ("0x1000", "0x2000", "0x4000", str(man["fault_after"])))
        assert ("0x8000" in desc) == (kind == "controller")     # the scheduled law's status bit
    fw = build.build(d / "firmware").controller()
    after = man["fault_after"]
    with cosim.CosimUnit(paths["controller"], ["u_p1"]) as unit:
        unit.reset(); fw.reset()
        for k in range(after + 2):
            yk = [np.nan, 1e-4] if k >= 2 else [1e-4, 1e-4]
            got, fault, invalid = _sample(unit, SENSORS, yk, ["u_p1"])
            assert got[0] == fw.step(yk)[0]
            assert invalid == int(fw.outputs.invalid) == (1 if k >= 2 else 0)
            assert fault == fw.fault_word
            assert fault & FAULT_MASK == (1 if k - 1 >= after else 0), k
        unit.reset()
        _got, fault, invalid = _sample(unit, SENSORS, [1e-4, 1e-4], ["u_p1"])
        assert fault & FAULT_MASK == 0 and invalid == 0


def test_firmware_of_another_design_is_refused_with_exit_2(tmp_path, capsys):
    """Issue 19 defect 4: a firmware/ whose manifest records another design.json's sha256 is
    refused (exit 2, both hashes named) and no unit (no fmu/ folder) is written."""
    d = fresh_design(tmp_path / "other")
    design = json.loads((d / "design.json").read_text())
    design["case"]["name"] = design["case"]["name"] + "-edited"
    (d / "design.json").write_text(json.dumps(design))
    assert main(["fmu", str(d)]) == 2
    err = capsys.readouterr().err
    assert "another design" in err and "sha256" in err and "Traceback" not in err
    assert not (d / "fmu").exists()


def test_firmware_before_the_fault_word_api_is_refused(tmp_path, capsys):
    d = fresh_design(tmp_path / "old")
    mp = d / "firmware" / "manifest.json"
    man = json.loads(mp.read_text())
    del man["fault_after"]
    mp.write_text(json.dumps(man))
    assert main(["fmu", str(d)]) == 2
    err = capsys.readouterr().err
    assert "fault_after" in err and "regenerate" in err
    assert not (d / "fmu").exists()


def test_float_controller_unit_matches_its_firmware(tmp_path):
    """Single-precision firmware: the unit's commands equal the cffi build's bit for bit."""
    d = fresh_design(tmp_path / "float", "float")
    (unit_path,), _ = fmu.build_units(d, ["controller"])
    assert validate_fmu(str(unit_path)) == []
    fw = build.build(d / "firmware").controller()
    y = 2e-4 * np.sin(np.outer(np.arange(1, 41), [1.0, 0.37]))
    with cosim.CosimUnit(unit_path, ["u_p1", "V_command_p1"]) as unit:
        unit.reset(); fw.reset()
        for yk in y:
            got = unit.step(yk)
            assert got[0] == float(fw.step(yk)[0]) and got[1] == float(fw.volts[0])
        assert unit.integer("fault") & FAULT_MASK == 0


def test_fixed_point_controller_unit_matches_its_firmware(tmp_path):
    """Fixed-point firmware: the wrapper converts sensor units to the input Q formats (round,
    saturate) and sets in.valid (bit i: reading i finite and within its sensor range) as
    harness.build does; same commands bit for bit; a NaN or an out-of-range reading is flagged
    invalid by the firmware (an ordinary code otherwise)."""
    d = fresh_design(tmp_path / "fixed", "fixed")
    (unit_path, shunt_path), _ = fmu.build_units(d, ["controller", "shunt"])
    assert validate_fmu(str(unit_path)) == [] and validate_fmu(str(shunt_path)) == []
    fw = build.build(d / "firmware").controller()
    y = 2e-4 * np.sin(np.outer(np.arange(1, 61), [1.0, 0.37]))
    with cosim.CosimUnit(unit_path, ["u_p1", "V_command_p1"]) as unit:
        unit.reset(); fw.reset()
        for yk in y:
            got = unit.step(yk)
            assert got[0] == fw.step(yk)[0] and got[1] == fw.volts[0]
        assert unit.integer("fault") & FAULT_MASK == 0
        y_range = json.loads((d / "firmware" / "manifest.json").read_text())["sensor_range"]
        for bad, mask in (([np.nan, 0.0], 1), ([0.0, 1.5 * y_range[1]], 2), ([np.inf, -np.inf], 3)):
            got, fault, invalid = _sample(unit, SENSORS, bad, ["u_p1"])
            assert got[0] == fw.step(bad)[0]
            assert invalid == int(fw.outputs.invalid) == mask, bad
            assert fault == fw.fault_word



def _fixed_shunt_check(d: Path, shunt_path: Path) -> None:
    """The fixed-point shunt unit against the cffi build: a voltage beyond the shunt's range
    (manifest shunt_range, here above the format's full scale, so only the wrapper's in.valid
    can flag it) and a NaN are invalid; otherwise the currents agree bit for bit."""
    sh = build.build(d / "firmware").shunt()
    v_range = json.loads((d / "firmware" / "manifest.json").read_text())["shunt_range"][0]
    with cosim.CosimUnit(shunt_path, ["I_command_p1"]) as unit:
        unit.reset(); sh.reset()
        for k, v in enumerate(list(50.0 * np.sin(0.3 * np.arange(1, 41))) + [np.nan, 1.5 * v_range, 10.0]):
            got, fault, invalid = _sample(unit, ["V_p1"], [v], ["I_command_p1"])
            assert got[0] == sh.step([v])[0], k
            assert invalid == int(sh.outputs.invalid) == (1 if not np.isfinite(v) or abs(v) > v_range else 0), k
            assert fault == sh.fault_word


def test_fixed_gain_controller_unit_has_no_scheduling_inputs(tmp_path):
    """The single-point law (design.json without ``schedule``, as ``[envelope] schedule =
    "none"`` designs it): the controller unit's inputs are the sensors only, it has no
    ``schedule_status``, an operating point given to it changes nothing, and it gives the cffi
    build's commands (the single-point firmware has no set_schedule)."""
    design = json.loads((SINGLE / "design.json").read_text())
    design.pop("schedule")
    d = fresh_design(tmp_path / "single-point", design=design)
    (path,), _ = fmu.build_units(d, ["controller"])
    var = {v.get("name"): v for v in model_description(path).iter("ScalarVariable")}
    assert [n for n, v in var.items() if v.get("causality") == "input"] == SENSORS
    assert "schedule_status" not in var and not set(fmu.SCHEDULE_INPUTS) & set(var)
    fw = build.build(d / "firmware").controller()
    assert not fw.scheduled
    y = 1e-4 * np.sin(np.outer(np.arange(1, 21), [1.0, 0.7]))
    with cosim.CosimUnit(path, ["u_p1"]) as unit:
        assert not unit.scheduled and unit.schedule_status == 0
        unit.set_operating_point(700.0, 10.0)
        unit.reset(); fw.reset()
        for yk in y:
            assert unit.step(yk)[0] == pytest.approx(float(fw.step(yk)[0]), rel=REL, abs=1e-300)
