"""Gain-scheduled firmware (issue 26): the grid tables, set_schedule, the table load in the
update, the status bits, in double, float and fixed point, against design.scheduled_law (the
Python reference of the interpolated law) and codegen.scheduled (the firmware's own arithmetic).

The design is the hand-made one of test_codegen.py on a 3 x 3 grid (tests/schedule_helpers.py).
"""
from __future__ import annotations

import json
import math
import re
import shutil
import subprocess

import numpy as np
import pytest

from flutterquell.codegen import fault_policy as fp
from flutterquell.codegen import reference as ref
from flutterquell.codegen import scheduled as sch
from flutterquell.codegen.generate import generate
from flutterquell.design import scheduled_law as sl
from tests.schedule_helpers import LAMBDAS, ROBUST, TEMPS, scheduled_design
from tests.test_codegen import STRICT, _write_design, compile_strict_and_make_test, needs_cc, tiny_design

TYPES = ("double", "float", "fixed")
ARM_CC = shutil.which("arm-none-eabi-gcc")
ARM_M4 = ["-mcpu=cortex-m4", "-mthumb", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard"]


@pytest.fixture(scope="module")
def sched_dir(tmp_path_factory):
    return _write_design(tmp_path_factory.mktemp("sched"), scheduled_design(tiny_design()))


@pytest.fixture(scope="module")
def fixed_gain_dir(tmp_path_factory, sched_dir):
    """The same design without its schedule: the fixed-gain law of the same size (the centre point)."""
    d = json.loads((sched_dir / "design.json").read_text())
    d.pop("schedule")
    return _write_design(tmp_path_factory.mktemp("fixedgain"), d)


def _ranges(folder):
    from flutterquell.codegen.generate import load_design
    from flutterquell.harness import scaling
    return scaling.signal_ranges(load_design(folder)[0], include_sil=False)


@pytest.fixture(scope="module")
def sched_fw(sched_dir, tmp_path_factory):
    root = tmp_path_factory.mktemp("sched_fw")
    r = _ranges(sched_dir)
    return {t: generate(sched_dir, t, out_dir=root / t, ranges=r if t == "fixed" else None) for t in TYPES}


FG_TYPES = ("float", "fixed")
"""The fixed-gain comparisons: float stands for double too (one template for both)."""


@pytest.fixture(scope="module")
def fixed_gain_fw(fixed_gain_dir, tmp_path_factory):
    root = tmp_path_factory.mktemp("fg_fw")
    r = _ranges(fixed_gain_dir)
    return {t: generate(fixed_gain_dir, t, out_dir=root / t, ranges=r if t == "fixed" else None) for t in FG_TYPES}


@pytest.fixture(scope="module")
def cffi_cache(tmp_path_factory):
    return tmp_path_factory.mktemp("cffi_sched")


def _law(sched_dir):
    d = json.loads((sched_dir / "design.json").read_text())
    return sl.ScheduledLaw(d["schedule"], d["active"]["u_max"]), d


# --------------------------------------------------------------------------- C build and test vectors


@needs_cc
@pytest.mark.parametrize("ntype", TYPES)
def test_scheduled_sources_compile_warning_free_and_make_test_passes(sched_fw, tmp_path, ntype):
    """The test runner: the test vectors at a held operating point inside a cell (float and double
    within the stated first-order bound of the fixed-gain law on the loaded tables, fixed point bit
    for bit and within its bound), init on the robust set, then the schedule cases: status bits
    (clipped lambda, clipped T, invalid -> robust set), out.schedule, the fault-word bit and the
    loaded gain (codegen.scheduled's replay of the blend; fixed point bit for bit)."""
    r = compile_strict_and_make_test(sched_fw[ntype], tmp_path)
    assert ", 0 failed," in r.stdout and "schedule: 11 cases" in r.stdout


@pytest.mark.skipif(ARM_CC is None, reason="arm-none-eabi-gcc is not installed")
@pytest.mark.parametrize("opt", ["-O2", "-Os"])
def test_scheduled_arm_build_every_type(sched_fw, tmp_path, opt):
    for t, fw in sched_fw.items():
        r = subprocess.run([ARM_CC, *STRICT, *ARM_M4, opt, "-c", "controller.c", "-o", str(tmp_path / f"{t}.o")],
                           cwd=fw, capture_output=True, text=True)
        assert r.returncode == 0 and r.stderr == "", (t, opt, r.stderr)


def test_manifest_lists_the_grid_and_output_macs_are_unchanged(sched_fw, fixed_gain_fw):
    """mac_output of the scheduled law = the fixed-gain law of the same size; the grid is listed."""
    for t in FG_TYPES:
        ms = json.loads((sched_fw[t] / "manifest.json").read_text())
        mf = json.loads((fixed_gain_fw[t] / "manifest.json").read_text())
        assert ms["multiply_adds"]["controller_output"] == mf["multiply_adds"]["controller_output"]
        assert ms["multiply_adds"]["controller_schedule_load"] > 0 and "schedule" not in mf
        g = ms["schedule"]
        assert g["lambda"]["breakpoints"] == list(LAMBDAS) and g["temperature_K"]["breakpoints"] == list(TEMPS)
        assert g["robust_index"] == ROBUST and g["status_bits"]["input_invalid_robust_set"] == sl.STATUS_INPUT_INVALID


def _function(text: str, name: str) -> str:
    i = text.index(f"void {name}(")
    j = text.index("\n}\n", i)
    return text[i:j]


@pytest.mark.parametrize("ntype", FG_TYPES)
def test_output_half_is_the_fixed_gain_output_on_the_working_tables(sched_fw, fixed_gain_fw, ntype):
    """P_output of the scheduled law is the fixed-gain one with the tables read from the state
    (s->KM instead of the static table) plus the status copy: the same multiply-adds, no blend."""
    p = json.loads((sched_fw[ntype] / "manifest.json").read_text())["prefix"]
    out_s = _function((sched_fw[ntype] / "controller.c").read_text(), f"{p}_output")
    out_f = _function((fixed_gain_fw[ntype] / "controller.c").read_text(), f"{p}_output")
    status = re.compile(r"\n    if \(s->sched_status != 0u\) \{\n.*\n    \}\n    out->schedule = s->sched_status;")
    assert "blend" not in out_s and "load_tables" not in out_s
    assert status.sub("", out_s).replace("s->", f"{p}_") == out_f.replace("s->", f"{p}_")


def test_grid_tables_are_const_and_working_tables_in_the_state(sched_fw):
    for t in TYPES:
        c = (sched_fw[t] / "controller.c").read_text()
        p = json.loads((sched_fw[t] / "manifest.json").read_text())["prefix"]
        grids = re.findall(rf"static (const )?\S+ ({p}_G_\w+)\[", c)
        assert grids and all(const for const, _ in grids), grids
        assert f"static const {p}_real {p}_K[" not in c and f"{p}_NK[" not in c.replace(f"{p}_G_NK[", "")


# --------------------------------------------------------------------------- against the Python law


@needs_cc
@pytest.mark.parametrize("ntype", ["double", "float"])
def test_loaded_tables_match_the_scheduled_law(sched_dir, sched_fw, cffi_cache, ntype):
    """At random operating points (inside, outside, on breakpoints) the firmware's working tables are
    design.scheduled_law.ScheduledLaw's within a rounding bound: per entry 16 u max_k |T_k| (u the unit
    roundoff; the blend is 7 roundings of weights and products, the stored grid one more, and the cell
    fraction (x - lo) * scale vs the law's (x - lo) / (hi - lo) * (n - 1) differs by a few u), and
    the status bits are the law's."""
    from flutterquell.harness.build import build
    law, d = _law(sched_dir)
    ctl = build(sched_fw[ntype], cache_dir=cffi_cache).controller()
    u = ref.UNIT_ROUNDOFF[ntype]
    rng = np.random.default_rng(3)
    pts = [(lam, T) for lam in LAMBDAS for T in TEMPS] + [(float(a), float(b)) for a, b in
                                                          zip(rng.uniform(40, 460, 40), rng.uniform(-5, 36, 40))]
    nx = len(d["active"]["discrete_model"]["A"])
    for lam, T in pts:
        st = law.set_operating_point(lam, T)
        ctl.set_operating_point(lam, T)
        ctl.update()
        assert ctl.schedule_status == st, (lam, T)
        K = np.frombuffer(ctl._ffi.buffer(ctl.state.K), dtype=ctl_dtype(ntype)).reshape(law.K.shape)
        AB = np.frombuffer(ctl._ffi.buffer(ctl.state.AB), dtype=ctl_dtype(ntype)).reshape(nx, -1)
        for got, want, name in ((K, law.K, "K"), (AB, np.hstack([law.Ad, law.Bd]), "AB")):
            tab = law.tables[name] if name == "K" else np.concatenate([law.tables["A"], law.tables["B"]], axis=2)
            tol = 16 * u * np.max(np.abs(tab), axis=0)
            assert np.all(np.abs(got - want) <= tol), (name, lam, T, float(np.max(np.abs(got - want) - tol)))


def ctl_dtype(ntype):
    return np.float64 if ntype == "double" else np.float32


def _first_row(ctl, name, n, ntype):
    """The first ``n`` entries of the state's working table ``name`` (its first row: the fixed
    firmware stores each table row-major in one array, the floating one as a 2-D array)."""
    dt = np.int32 if ntype == "fixed" else ctl_dtype(ntype)
    return np.frombuffer(ctl._ffi.buffer(getattr(ctl.state, name)), dtype=dt)[:n].copy()


@needs_cc
@pytest.mark.parametrize("ntype", TYPES)
def test_invalid_or_nonfinite_input_selects_the_robust_set_and_flags_it(sched_dir, sched_fw, cffi_cache, ntype):
    from flutterquell.harness.build import build
    law, d = _law(sched_dir)
    ctl = build(sched_fw[ntype], cache_dir=cffi_cache).controller()
    assert ctl.schedule_status == sl.STATUS_INPUT_INVALID                # init: no operating point yet
    gain = "NK" if ntype == "fixed" else "K"
    nx = len(d["active"]["lqr"]["K"][0])
    if ntype == "fixed":                  # the robust point's own integers (the grid table's entry)
        ranges = json.loads((sched_fw["fixed"] / "signal_ranges.json").read_text())
        FS = sch.FixedSchedule(d, ref.ControllerCoefficients.from_design(d, "double"), ranges["controller"], 4.0)
        robust = FS.grid["NK"][ROBUST][0]
    else:                                 # the robust point's K as the firmware stores it
        robust = ref.stored(d["schedule"]["points"][ROBUST]["K"], ntype)[0]
    got0 = _first_row(ctl, gain, nx, ntype)
    # exact: init selects the robust set with weights (1, 0, 0, 0), a copy of its stored entries
    assert np.array_equal(got0, robust)
    for args in ((210.0, 12.0, False, True), (210.0, 12.0, True, False), (math.nan, 12.0, True, True),
                 (210.0, math.inf, True, True)):
        ctl.set_operating_point(210.0, 12.0)
        ctl.update()
        assert ctl.schedule_status == 0
        ctl.set_operating_point(*args)
        ctl.update()
        assert ctl.schedule_status == sl.STATUS_INPUT_INVALID, args
        got = _first_row(ctl, gain, len(robust), ntype)
        # exact: weights (1, 0, 0, 0) on the robust point copy its stored entries
        assert np.array_equal(got, robust), args
        out = ctl.step(np.zeros(len(d["active"]["observer"]["sensors"])))
        assert out is not None and ctl.outputs.schedule == sl.STATUS_INPUT_INVALID
        assert ctl.outputs.fault & sch.STATUS_SCHEDULE and not ctl.outputs.fault & fp.FAULT_HALT   # status only


@needs_cc
@pytest.mark.parametrize("ntype", TYPES)
def test_clipping_bits_and_no_extrapolation(sched_dir, sched_fw, cffi_cache, ntype):
    """Beyond the grid the tables are the edge's (the law's at the clipped point), the bit is set."""
    from flutterquell.harness.build import build
    ctl = build(sched_fw[ntype], cache_dir=cffi_cache).controller()
    gain = "NK" if ntype == "fixed" else "K"

    def loaded(lam, T):
        ctl.set_operating_point(lam, T)
        ctl.update()
        return ctl.schedule_status, np.array(_first_row(ctl, gain, 6, ntype), float)
    for (lam, T), (lc, Tc), bits in (((20.0, 12.0), (100.0, 12.0), sl.STATUS_LAMBDA_CLIPPED),
                                     ((900.0, 12.0), (400.0, 12.0), sl.STATUS_LAMBDA_CLIPPED),
                                     ((210.0, -4.0), (210.0, 0.0), sl.STATUS_T_CLIPPED),
                                     ((900.0, 50.0), (400.0, 30.0), sl.STATUS_LAMBDA_CLIPPED | sl.STATUS_T_CLIPPED)):
        st, K = loaded(lam, T)
        st_c, K_c = loaded(lc, Tc)
        assert st == bits and st_c == 0
        # exact: the clipped input is the edge value itself, so the same cell and weights
        assert np.array_equal(K, K_c), (lam, T)


@needs_cc
def test_fixed_point_follows_a_moving_operating_point_bit_for_bit(sched_dir, sched_fw, cffi_cache):
    """A ramp of the scheduling inputs across cells and beyond the grid, a new point every 7 samples:
    the fixed-point firmware against the integer model (codegen.scheduled.FixedSchedule with the
    table switch where the update does it), command and fault word bit for bit."""
    from flutterquell.codegen.generate import load_design
    from flutterquell.harness.build import build
    fw = build(sched_fw["fixed"], cache_dir=cffi_cache)
    ctl = fw.controller()
    design = load_design(sched_dir)[0]
    ranges = json.loads((sched_fw["fixed"] / "signal_ranges.json").read_text())
    base = ref.ControllerCoefficients.from_design(design, "double")
    FS = sch.FixedSchedule(design, base, ranges["controller"], 4.0)
    model = sch.ScheduledFixedModel(FS)
    y = ref.controller_inputs(design, base)[:300]
    for k, row in enumerate(y):
        if k % 7 == 0:
            lam, T = 60.0 + 1.4 * k, 33.0 - 0.13 * k
            ctl.set_operating_point(lam, T)
            model.set_operating_point(lam, T)
        u_c = ctl.step(row)
        u_m = model.step(row)
        # exact: integer arithmetic, the same operations
        assert np.array_equal(ctl.u_raw, u_m), (k, ctl.u_raw, u_m)
        assert ctl.fault_word == model.word and ctl.schedule_status == model.status, k
        del u_c


@needs_cc
@pytest.mark.parametrize("ntype", TYPES)
def test_in_the_loop_reference_follows_a_moving_operating_point(sched_dir, sched_fw, cffi_cache, ntype):
    """codegen.scheduled.ScheduledReference (the SIL suite's reference of a scheduled firmware,
    harness.sil.reference_firmware) against the firmware on a ramp of the scheduling inputs across
    cells, beyond the grid and through invalid and NaN readings, a new point every 7 samples: the
    same status bits at every sample (the robust set before the first point) and the command within
    the generator's back-to-back bound (double, float: the test-vector tolerance, the tables
    replayed in double; fixed: the quantisation bound, against the points' K M blend the fixed
    firmware runs). Loading the tables at set_operating_point instead of after the next
    prediction (one sample early) breaks the double check by orders of magnitude."""
    from flutterquell.codegen.generate import load_design
    from flutterquell.harness.build import build
    from tests.schedule_helpers import check_reference_follows_moving_point
    check_reference_follows_moving_point(load_design(sched_dir)[0], build(sched_fw[ntype], cache_dir=cffi_cache),
                                         ntype, lambda k: (60.0 + 1.4 * k, 15.0 + 18.0 * math.sin(0.05 * k)))

# --------------------------------------------------------------------------- FMU controller


@needs_cc
@pytest.mark.parametrize("ntype, fmi", [("double", "2"), pytest.param("double", "3", marks=pytest.mark.slow),
                                        pytest.param("fixed", "2", marks=pytest.mark.slow)])
def test_fmu_controller_takes_the_scheduling_inputs(sched_dir, tmp_path, ntype, fmi):
    """The controller unit has the inputs schedule_lambda, schedule_lambda_valid,
    schedule_temperature_K, schedule_temperature_valid (after the sensors; fmu.SCHEDULE_INPUTS)
    and the output schedule_status: inside the grid 0, lambda beyond it 1,
    a cleared flag 4 (the robust set), T below it 2 -- the firmware's bits, through FMPy. The
    output held over a step is that sample's, whose tables are the previous point's (the inputs
    load in the sample's update): one step of latency, the robust set (4) after init."""
    pytest.importorskip("fmpy")
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    from fmpy.fmi3 import FMU3Slave

    from flutterquell.harness.fmu import units as fmu
    folder = tmp_path / "d"
    folder.mkdir()
    shutil.copyfile(sched_dir / "design.json", folder / "design.json")
    generate(folder, ntype, ranges=_ranges(folder) if ntype == "fixed" else None)
    (path,), _ = fmu.build_units(folder, ["controller"], fmi=fmi)
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    names = [v.name for v in md.modelVariables if v.causality == "input"]
    assert names[-4:] == list(fmu.SCHEDULE_INPUTS) and "schedule_status" in vr
    unit = (FMU2Slave if fmi == "2" else FMU3Slave)(guid=md.guid, unzipDirectory=extract(str(path)),
                                                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="c")
    unit.instantiate()
    if fmi == "2":
        unit.setupExperiment(startTime=0.0)
    unit.enterInitializationMode()
    unit.exitInitializationMode()
    setr, geti = (unit.setReal, unit.getInteger) if fmi == "2" else (unit.setFloat64, unit.getInt32)
    h, t, got = float(md.defaultExperiment.stepSize), 0.0, []
    for lam, lv, T, tv in ((200.0, 1.0, 5.0, 1.0), (900.0, 1.0, 5.0, 1.0), (200.0, 0.0, 5.0, 1.0),
                           (200.0, 1.0, -3.0, 1.0), (200.0, 1.0, math.nan, 1.0)):
        setr([vr[k] for k in fmu.SCHEDULE_INPUTS], [lam, lv, T, tv])
        unit.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        t += h
        got.append(geti([vr["schedule_status"]])[0])
    unit.terminate()
    unit.freeInstance()
    assert got == [sl.STATUS_INPUT_INVALID, 0, sl.STATUS_LAMBDA_CLIPPED, sl.STATUS_INPUT_INVALID,
                   sl.STATUS_T_CLIPPED]


@needs_cc
@pytest.mark.skipif(__import__("platform").machine() not in ("x86_64", "AMD64"),
                    reason="bit-exact replay assumes no fused multiply-add (x86-64 without -march: SSE2, no FMA)")
@pytest.mark.parametrize("ntype", ["double", "float"])
def test_reference_replays_the_loaded_tables_bit_for_bit(sched_dir, sched_fw, cffi_cache, ntype):
    """codegen.scheduled.ScheduledCoefficients.at replays the firmware's blend and K M operation by
    operation in the numeric type: the working tables K, AB and KM are the reference's, bit for bit,
    at random operating points inside and outside the grid (so the test vectors' bound, derived on
    the reference's tables, is derived on the firmware's own)."""
    from flutterquell.harness.build import build
    d = json.loads((sched_dir / "design.json").read_text())
    ctl = build(sched_fw[ntype], cache_dir=cffi_cache).controller()
    dt = ctl_dtype(ntype)
    S = sch.ScheduledCoefficients.from_design(d, ntype, ref.ControllerCoefficients.from_design(d, ntype))
    rng = np.random.default_rng(11)
    for lam, T in zip(rng.uniform(40.0, 460.0, 60), rng.uniform(-5.0, 36.0, 60)):
        lam, T = float(dt(lam)), float(dt(T))
        ctl.set_operating_point(lam, T)
        ctl.update()
        cc, st = S.at(lam, 1, T, 1)
        got = {k: np.frombuffer(ctl._ffi.buffer(getattr(ctl.state, k)), dtype=dt) for k in ("K", "AB", "KM")}
        # exact: the same IEEE operations in the same order (no contraction on this host)
        assert np.array_equal(got["K"], cc.K.ravel()) and np.array_equal(got["KM"], cc.KM.ravel())
        assert np.array_equal(got["AB"], np.hstack([cc.A, cc.B]).ravel()) and ctl.schedule_status == st


@pytest.mark.skipif(ARM_CC is None, reason="arm-none-eabi-gcc is not installed")
def test_grid_table_flash_estimate_is_the_compiled_size(sched_dir, sched_fw, tmp_path):
    """design.footprint (what grid = "auto" stops refining on) against the object the compiler
    makes: the sizes arm-none-eabi-nm gives the const grid tables (<prefix>_G_*) sum to the
    estimate in every type, and the rest of the controller's flash is within the allowance."""
    from flutterquell.design import footprint
    d = json.loads((sched_dir / "design.json").read_text())
    pts = d["schedule"]["points"]
    st = footprint.structure([p["C"] for p in pts], [p["D"] for p in pts], [p["y_offset"] for p in pts])
    nx, m, ny = len(pts[0]["A"]), len(pts[0]["B"][0]), len(pts[0]["C"])
    nm, size = ARM_CC.replace("gcc", "nm"), ARM_CC.replace("gcc", "size")
    for t, fw in sched_fw.items():
        obj = tmp_path / f"{t}.o"
        r = subprocess.run([ARM_CC, *STRICT, *ARM_M4, "-Os", "-c", "controller.c", "-o", str(obj)], cwd=fw,
                           capture_output=True, text=True)
        assert r.returncode == 0, r.stderr
        syms = subprocess.run([nm, "-S", str(obj)], capture_output=True, text=True, check=True).stdout.split("\n")
        grid = sum(int(f[1], 16) for f in (s.split() for s in syms) if len(f) == 4 and "_G_" in f[3])
        assert grid == footprint.table_bytes(len(pts), nx, ny, m, t, st), t
        man = json.loads((fw / "manifest.json").read_text())
        assert man["schedule"]["grid_table_bytes"] == grid, t
        text = int(subprocess.run([size, str(obj)], capture_output=True, text=True, check=True)
                   .stdout.split("\n")[1].split()[0])
        assert grid < text <= grid + footprint.CODE_ALLOWANCE_BYTES, (t, text, grid)
