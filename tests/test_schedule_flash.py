"""grid = "auto" stops refining before the grid tables would not fit the target's flash
(design/footprint.py, schedule.refinement), and says so in design.json and in the output."""
from __future__ import annotations

import copy
import dataclasses

import numpy as np
import pytest

from flutterquell.design import footprint, schedule
from flutterquell.design.case import CaseError, case_from_dict
from flutterquell.design.case_sections import section
from tests.helpers import builtin_dict
from flutterquell.workflow import switch_on_runner

ST = {"ncx": 21, "has_D": False, "has_yoff": True}


def test_paper_single_grid_tables_by_type_and_the_largest_decides():
    """paper-single's sizes (42 states, 2 displacement sensors, 1 patch): per point 1976 entries
    in floating point (AB 42 x 43, C 2 x 21, K, M^T, y_offset; no D) and 2022 in fixed point; the
    3 x 3 tables in double are the 142,272 B of the measured 145,398 B controller.o
    (docs/reference/firmware.md); 5 x 5 no longer fits 256 KiB in double, but does in float."""
    assert footprint.point_entries(42, 2, 1, "float", ST) == 42 * 43 + 2 * 21 + 42 + 2 * 42 + 2
    assert footprint.point_entries(42, 2, 1, "fixed", ST) == 42 * 2 + 2 + 42 * 43 + 2 * 42 + 2 + 42 + 2
    assert footprint.table_bytes(9, 42, 2, 1, "double", ST) == 142_272
    f = footprint.fits(25, 42, 2, 1, ST, 256 * 1024)
    assert not f["fits"] and f["largest"] == "double"
    assert f["tables_bytes"]["float"] + footprint.CODE_ALLOWANCE_BYTES < 256 * 1024
    assert footprint.fits(45, 42, 2, 1, ST, None)["fits"]           # the host: no limit


def _v(bad=0):
    return {"grid": [9, 9], "unstable_within_authority": [[1.0, 2.0]] * bad, "unstable_where_uncontrolled_stable": []}


def test_refinement_reasons():
    """fixed grid; auto and clean; auto at AUTO_MAX; auto with the next grid over the flash
    (its size and bytes recorded); auto refining (None)."""
    big = {"grid": [5, 5], **footprint.fits(25, 42, 2, 1, ST, 256 * 1024)}
    small = {"grid": [5, 5], **footprint.fits(25, 42, 2, 1, ST, None)}
    assert schedule.refinement([3, 3], (3, 3), (5, 5), _v(2), big)["stopped"] == "fixed"
    assert schedule.refinement("auto", (3, 3), (5, 5), _v(0), big)["stopped"] == "clean"
    assert schedule.refinement("auto", (9, 5), (9, 5), _v(1), None)["stopped"] == "grid-max"
    r = schedule.refinement("auto", (3, 3), (5, 5), _v(2), big)
    assert r["stopped"] == "flash" and r["next_grid"] == [5, 5] and "395200 B in double" in r["text"]
    assert "2 frozen point(s)" in r["text"]
    assert schedule.refinement("auto", (3, 3), (5, 5), _v(2), small) is None


@pytest.mark.parametrize("value, msg", [(100, "target.flash_bytes: must be >= 4096"),
                                        (1.5e5, "target.flash_bytes")])
def test_bad_flash_budget_is_a_keyed_input_error(value, msg):
    d = copy.deepcopy(builtin_dict("paper-single"))
    d["target"] = {"flash_bytes": value}
    with pytest.raises(CaseError) as e:
        case_from_dict(d, source="t.toml")
    assert msg in str(e.value)


def test_flash_budget_defaults_by_core():
    d = copy.deepcopy(builtin_dict("paper-single"))
    assert section(case_from_dict(d, source="t.toml"), "target").flash() == 256 * 1024
    d["target"] = {"core": "host"}
    assert section(case_from_dict(d, source="t.toml"), "target").flash() is None
    d["target"] = {"flash_bytes": 1 << 20}
    assert section(case_from_dict(d, source="t.toml"), "target").flash() == 1 << 20


def _tiny(tmp_path, extra=""):
    from flutterquell.design import simulate, suppression
    from flutterquell.design.case import load_case
    from tests.envelope_helpers import TINY_CASE
    p = tmp_path / "tiny.toml"
    # the linear rule alone (switch_on = false): these tests are of the flash budget, and fast
    p.write_text(TINY_CASE + '\n[envelope]\nschedule = "scheduled"\nswitch_on = false\n' + extra)
    setup = simulate.reduced_setup(load_case(str(p)))
    return setup, suppression.design_active(setup)


def test_auto_grid_stops_where_the_next_grid_would_not_fit_the_flash(tmp_path, monkeypatch):
    """The tiny case from a 2 x 2 grid: its frozen check (5 x 5) finds an unstable point within
    authority, so auto would refine to 3 x 3; with [target] flash_bytes = 13000 the 3 x 3 tables
    (7632 B in double + the code allowance) do not fit, nor one axis refined (3 x 2 or 2 x 3: 5088 B,
    13280 B with the allowance), the 2 x 2 ones (3392 B) do: the grid stays 2 x 2, design.json's
    verification says why, and so does the output."""
    monkeypatch.setattr(schedule, "AUTO_START", (2, 2))
    setup, act = _tiny(tmp_path, "[target]\nflash_bytes = 13000\n")
    said = []
    sch = schedule.design(setup, act, said.append, switch_on_runner=switch_on_runner)
    v = schedule.to_json(sch)["verification"]
    assert (len(sch.lambdas), len(sch.temps)) == (2, 2)
    assert v["unstable_within_authority"]                     # refinement was wanted
    assert v["refinement"]["stopped"] == "flash" and v["refinement"]["next_grid"] == [3, 3]
    nf = v["refinement"]["next_flash"]
    assert not nf["fits"] and nf["tables_bytes"]["double"] + footprint.CODE_ALLOWANCE_BYTES > 13000
    assert v["flash"]["fits"] and v["flash"]["grid"] == [2, 2]
    assert any("refinement stops before 3 x 3" in s and "[target] flash of 13000 B" in s for s in said)


def test_auto_grid_refines_one_axis_when_both_do_not_fit():
    """schedule.grown: 3 x 3 does not fit 14000 B (7632 B of tables + 8192 B of code), lambda alone
    refined (3 x 2: 5088 + 8192 = 13280 B) does, so auto takes it; with 13000 B neither one-axis
    grid fits and the next grid is both axes' (the refinement then stops on the flash); with the
    default no limit, both. paper-single's sizes: 3 x 3 -> 5 x 3 (237120 B in double + 8192 B of
    code fits 256 KiB; 5 x 5, 395200 B, does not)."""
    rng = np.random.default_rng(0)
    nx, ny, m = 8, 2, 1
    C = np.hstack([rng.random((ny, nx // 2)), np.zeros((ny, nx // 2))])     # displacement readings
    pt = schedule.PointLaw(0.0, 0.0, rng.random((nx, nx)), rng.random((nx, m)), C,
                           np.zeros((ny, m)), rng.random((m, nx)), rng.random((nx, ny)), rng.random(ny),
                           np.zeros(nx // 2), 1.0, True, 0.5, 0.5, 0.1)
    pts = [pt] * 4
    assert schedule.grid_footprint(pts, (3, 3), 14000)["tables_bytes"]["double"] == 9 * 848
    assert schedule.grown((2, 2), pts, 14000) == (3, 2)
    assert schedule.grown((2, 2), pts, 13000) == (3, 3)
    assert schedule.grown((2, 2), pts, None) == (3, 3)
    assert schedule.grown((3, 2), pts, 14000) == (5, 3)               # nothing fits: both
    C42 = np.hstack([np.ones((2, 21)), np.zeros((2, 21))])
    single = [dataclasses.replace(pt, A=np.zeros((42, 42)), B=np.zeros((42, 1)), C=C42, D=np.zeros((2, 1)),
                                  K=np.zeros((1, 42)), M=np.zeros((42, 2)), y_offset=np.ones(2))] * 9
    assert schedule.grid_footprint(single, (5, 3), 1 << 18)["tables_bytes"]["double"] == 237120
    assert schedule.grown((3, 3), single, 1 << 18) == (5, 3)


@pytest.mark.slow
def test_auto_grid_refines_when_the_flash_allows(tmp_path, monkeypatch):
    """The same from 2 x 2 with the default 256 KiB: refined to 3 x 3 (where the check is clean)."""
    monkeypatch.setattr(schedule, "AUTO_START", (2, 2))
    setup, act = _tiny(tmp_path)
    sch = schedule.design(setup, act, switch_on_runner=switch_on_runner)
    assert (len(sch.lambdas), len(sch.temps)) == (3, 3)
    assert sch.verification["refinement"]["stopped"] in ("clean", "grid-max", "flash")


def test_codegen_prints_the_grid_tables_flash():
    """The codegen estimate line of a scheduled firmware gives the manifest's grid-table bytes."""
    from flutterquell.codegen.estimate import estimate_lines
    man = {"numeric_type": "float", "multiply_adds": {},
           "schedule": {"lambda": {"n": 3}, "temperature_K": {"n": 3}, "grid_table_bytes": 71136}}
    lines = estimate_lines(man, None, {})
    assert lines == ["estimate: schedule grid tables 71136 B of const data (flash), 9 points in float "
                     "(design.footprint; the working tables are the state)"]
