"""The design sections of a case file are typed: a typo or a bad value is exit 2 naming the key
(issue 12 part 3, issue 19 defects 1, 3 and 7), checked when the case is read."""
from __future__ import annotations

import copy
from importlib import resources

import pytest

from flutterquell.cli import main
from flutterquell.design.case import CaseError, case_from_dict
from flutterquell.design.case_sections import section
from tests.helpers import builtin_dict

BASE = builtin_dict("paper-single")
BASE_TEXT = resources.files("flutterquell.design").joinpath("cases/paper-single.toml").read_text()


def _with(**sections):
    d = copy.deepcopy(BASE)
    for k, v in sections.items():
        d[k] = v
    return d


def _problem(d) -> str:
    with pytest.raises(CaseError) as e:
        case_from_dict(d, source="t.toml")
    return str(e.value)


@pytest.mark.parametrize("sections, key", [
    ({"control": {"rat_hz": 5000}}, "control.rat_hz: unknown key"),
    ({"control": {"rate_hz": 1e300}}, "control.rate_hz: must be <="),
    ({"control": {"r": 1e-300}}, "control.r: must be >="),
    ({"control": {"u_max": 1e308}}, "control.u_max: must be <= 1"),
    ({"control": {"fault_after": 0}}, "control.fault_after: must be >= 1"),
    ({"control": {"q": "1.0"}}, "control.q: must be a number"),
    ({"shunt": {"targets": 5}}, "shunt.targets: must be an array"),
    ({"shunt": {"targets": "all"}}, "shunt.targets: must be an array"),
    ({"shunt": {"targets": [[1, 1], [2, 1]]}}, "shunt.targets: 2 target(s) for 1 patch(es)"),
    ({"shunt": {"tune_at": "hot"}}, "shunt.tune_at: unknown value 'hot'"),
    ({"shunt": {"tolerance": {"R": 100.0}}}, "shunt.tolerance.R: must be < 100"),
    ({"shunt": {"allow_fragile": 1}}, "shunt.allow_fragile: must be true or false"),
    ({"sensor": [{"kind": "displacement", "x": 0.1, "y": 0.1, "noise": "loud"}]}, "sensor[0].noise: must be a number"),
    ({"sensor": [{"kind": "laser", "x": 0.1, "y": 0.1}]}, "sensor[0].kind: unknown value 'laser'"),
    ({"sensor": [{"kind": "displacement", "x": 0.1}]}, "sensor[0]: a displacement sensor needs numeric x and y"),
    ({"sensor": [{"kind": "displacement", "x": 0.5, "y": 0.1}]}, "sensor[0]: point (0.5, 0.1) m is not inside"),
    ({"sensor": [{"kind": "patch", "patch": "nope"}]}, "sensor[0].patch: must name a patch"),
    ({"sensor": [{"kind": "patch", "patch": "p1", "name": "int"}]}, "sensor[0].name: 'int' is a C keyword"),
    ({"sensor": [{"kind": "patch", "patch": "p1", "name": "a"}, {"kind": "patch", "patch": "p1", "name": "a"}]},
     "sensor[1].name: duplicate sensor name 'a'"),
    ({"sensor": [{"kind": "patch", "patch": "p1", "range": -1.0}]}, "sensor[0].range: must be > 0"),
    ({"simulation": {"t_on": 1e9}}, "simulation.t_on: must be <= 100"),
    ({"simulation": {"dt": 1e-12}}, "simulation.dt: must be >="),
    ({"simulation": {"t_on": 50.0, "t_end": 99.0, "dt": 1e-6}}, "simulation: 197 s at dt = 1e-06 s"),
    ({"simulation": {"t_on": 1.0, "t_end": 0.5}}, "simulation: t_end (0.5 s) must be after t_on (1 s)"),
    ({"placement": {"targets": 5}}, "placement.targets: must be an array"),
    ({"placement": {"population": 0}}, "placement.population: must be >= 2"),
    ({"placement": {"crossover": float("nan")}}, "placement.crossover: must be a finite number"),
    ({"placement": {"generations": -1}}, "placement.generations: must be >= 1"),
    ({"placement": "sa"}, "placement.method: unknown value 'sa'"),
    ({"reduction": {"modes": "some"}}, "reduction.modes: must be 'paper', 'auto'"),
    ({"reduction": {"n_modes": 0}}, "reduction.n_modes: must be >= 1"),
    ({"report": {"time": "ms"}}, "report.time: unknown value 'ms'"),
    ({"sensors": {"kind": "displacement"}}, "sensors: unknown key"),
])
def test_a_bad_design_section_is_a_keyed_input_error(sections, key):
    assert key in _problem(_with(**sections))


@pytest.mark.parametrize("patch, key", [
    ({"name": "return"}, "patch[0].name: 'return' is a C keyword"),
    ({"name": "p" * 5000}, "patch[0].name: must be at most 32 characters"),
    ({"name": 'p"1'}, "patch[0].name: must be a C identifier"),
    ({"thickness": 1e-300}, "patch[0].thickness: must be >= 1e-06"),
    ({"thickness": 1e300}, "patch[0].thickness: must be <= 0.1"),
])
def test_patch_names_and_sizes_are_checked_when_the_case_is_read(patch, key):
    d = copy.deepcopy(BASE)
    d["patch"][0].update(patch)
    assert key in _problem(d)


def test_ply_thickness_overflow_is_keyed():
    d = copy.deepcopy(BASE)
    d["laminate"]["ply_thickness"] = 1e300
    assert "laminate.ply_thickness: must be <= 0.1" in _problem(d)


def test_section_defaults_and_documented_new_keys():
    case = case_from_dict(_with(shunt={"rate_hz": 10000}, control={"rate_hz": 5000}))
    sh, ctl = section(case, "shunt"), section(case, "control")
    assert (sh.rate_hz, sh.tune_at, sh.allow_fragile) == (10000, "case", False)
    assert (sh.tolerance.R, sh.tolerance.L, sh.tolerance.Cp) == (5.0, 5.0, 10.0)   # percent
    assert (ctl.rate_hz, ctl.u_max, ctl.fault_after) == (5000, 1.0, 10)
    assert section(case, "report").time == "s" and section(case, "placement") is None


def test_a_single_sensor_table_and_the_short_placement_form():
    case = case_from_dict(_with(sensor={"kind": "patch", "patch": "p1"}, placement="ga"))
    assert [s.kind for s in section(case, "sensor")] == ["patch"]
    assert section(case, "placement").method == "ga"


def test_cli_exits_2_naming_the_key_before_any_design(tmp_path, capsys):
    """Issue 19 defect 7: [control] errors were exit 4 (design failed) at design time."""
    f = tmp_path / "c.toml"
    f.write_text(BASE_TEXT + '\n[control]\nrate_hz = "fast"\n')
    assert main(["design", str(f), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "control.rate_hz" in err and "Traceback" not in err
    assert not (tmp_path / "o").exists()


def test_utf8_bom_is_accepted(tmp_path):
    from flutterquell.design.case import load_case
    f = tmp_path / "bom.toml"
    f.write_bytes(b"\xef\xbb\xbf" + BASE_TEXT.encode())
    assert load_case(f).name == "paper-single"


def test_oversized_case_file_is_refused(tmp_path):
    from flutterquell.design.case import MAX_CASE_BYTES, load_case
    f = tmp_path / "big.toml"
    f.write_text(BASE_TEXT + "#" * (MAX_CASE_BYTES + 1))
    with pytest.raises(CaseError, match="larger than"):
        load_case(f)


@pytest.mark.parametrize("argv, key", [
    (["simulate", "paper-single", "--dt", "0"], "--dt"),
    (["simulate", "paper-single", "--dt=-1e-4"], "--dt"),
    (["simulate", "paper-single", "--dt", "1e-9"], "--dt"),
    (["simulate", "paper-single", "--tend", "inf"], "--tend"),
    (["simulate", "paper-single", "--tend", "-1"], "--tend"),
    (["simulate", "paper-single", "--tend", "0"], "--tend"),
    (["simulate", "paper-single", "--tend", "1e6"], "--tend"),
    (["simulate", "paper-single", "--tend", "99", "--dt", "1e-5"], "steps"),
    (["simulate", "paper-single", "--lambda", "nan"], "--lambda"),
    (["analyze", "paper-single", "--basis", "0"], "--basis"),
    (["analyze", "/dev/zero"], "larger than"),
])
def test_unbounded_or_silent_options_are_keyed_errors(argv, key, capsys):
    """Issue 19 defects 1-3: these ran for ever, raised, or reported "decay" for zero steps."""
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert key in err and "Traceback" not in err


@pytest.mark.parametrize("table, key", [
    ({"E": 1e300, "nu": 0.3, "rho": 2700.0, "alpha": 2e-5}, "materials.m.E: must be at most"),
    ({"E": 70e9, "nu": 0.3, "rho": 1e-300, "alpha": 2e-5}, "materials.m.rho: must be at least"),
])
def test_unphysical_materials_are_keyed(table, key):
    d = copy.deepcopy(BASE)
    d["materials"] = {"m": table}
    d["laminate"]["material"] = "m"
    assert key in _problem(d)


def test_deeply_nested_toml_is_a_keyed_error(tmp_path):
    """Issue 19 defect 2: bound the nesting depth (a RecursionError was a traceback)."""
    from flutterquell.design.case import load_case
    f = tmp_path / "deep.toml"
    f.write_text("a = " + "[" * 100000 + "]" * 100000 + "\n")
    with pytest.raises(CaseError, match="nested too deeply"):
        load_case(f)
