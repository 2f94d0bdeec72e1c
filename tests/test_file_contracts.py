"""Typed file contracts (issue 12 part 3; issue 19 defects 1 and 3): a hand-edited design.json
is a keyed exit 2 for codegen and sil, never a traceback or a silent accept."""
from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from flutterquell.cli import main
from flutterquell.design.files import DesignFile, FileError, FirmwareDesign, check_design, read_design

GEN = Path(__file__).resolve().parents[1] / "firmware_c" / "generated"


@pytest.mark.parametrize("case", ["paper-single", "paper-dual", "paper-thermal-20", "paper-thermal-30"])
def test_committed_designs_fit_the_contract(case):
    d, m = read_design(GEN / case)
    assert isinstance(m, DesignFile) and m.active.u_max <= 1.0
    assert len(m.active.lqr.K) == len(m.patches)


def _edited(tmp_path, edit) -> Path:
    out = tmp_path / "run"
    out.mkdir()
    d = json.loads((GEN / "paper-single" / "design.json").read_text())
    edit(d)
    (out / "design.json").write_text(json.dumps(d))
    return out


EDITS = {
    "model deleted": (lambda d: d.pop("model"), "model: required key is missing"),
    "u_max a list": (lambda d: d["active"].update(u_max=[1.0]), "active.u_max: must be a number"),
    "u_max 1e308": (lambda d: d["active"].update(u_max=1e308), "active.u_max: must be <= 1"),
    "shunt period 0": (lambda d: d["shunts"][0].update(sample_period_s=0), "shunts[0].sample_period_s: must be >="),
    "sensors = 5": (lambda d: d["active"]["observer"].update(sensors=5), "active.observer.sensors: must be an array"),
    "numeric string": (lambda d: d["active"]["lqr"]["K"][0].__setitem__(0, "1e-3"),
                       "active.lqr.K[0][0]: must be a number"),
    "period 1e-300": (lambda d: d["active"].update(sample_period_s=1e-300), "active.sample_period_s: must be >="),
    "K shape": (lambda d: d["active"]["lqr"].update(K=[[1.0]]), "active.lqr.K: shape (1, 1)"),
}


@pytest.mark.parametrize("name", list(EDITS))
def test_codegen_refuses_a_bad_design_with_the_key(tmp_path, capsys, name):
    edit, key = EDITS[name]
    out = _edited(tmp_path, edit)
    assert main(["codegen", str(out)]) == 2
    err = capsys.readouterr().err
    assert key in err and "Traceback" not in err
    assert not (out / "firmware").exists()


@pytest.mark.parametrize("edit, key", [
    (lambda d: d.pop("case"), "case: required key is missing"),
    (lambda d: d["active"].update(sample_period_s=1e-300), "active.sample_period_s"),
    (lambda d: d["shunts"][0].update(patch="nope"), "shunts[0].patch: 'nope' names no patch"),
])
def test_sil_refuses_a_bad_design_with_the_key(tmp_path, capsys, edit, key):
    out = _edited(tmp_path, edit)
    shutil.copytree(GEN / "paper-single" / "firmware", out / "firmware")
    assert main(["sil", str(out), "--quick"]) == 2
    err = capsys.readouterr().err
    assert key in err and "Traceback" not in err


def test_the_codegen_view_reads_only_what_codegen_needs():
    d = json.loads((GEN / "paper-single" / "design.json").read_text())
    d.pop("sweeps"); d.pop("flutter")
    check_design(d, model=FirmwareDesign)
    with pytest.raises(FileError, match="flutter: required key is missing"):
        check_design(d)


def test_the_writer_checks_the_contract_before_writing():
    from flutterquell.design import design_file
    from flutterquell.design.errors import AnalysisFailedError
    d = json.loads((GEN / "paper-single" / "design.json").read_text())
    d["active"]["u_max"] = 2.0
    with pytest.raises(AnalysisFailedError, match="active.u_max"):
        design_file.design_text(d)


def test_signal_ranges_model_names_the_field():
    from flutterquell.codegen.ranges import SCHEMA, check_ranges
    good = {"schema": SCHEMA, "controller": {k: [1.0] * n for k, n in
                                             (("y", 2), ("d", 2), ("r", 2), ("xh", 3), ("u", 1), ("xp", 3))},
            "shunt": {k: [1.0] for k in ("v", "i", "z1", "z2")}}
    assert check_ranges(good, 3, 2, 1, 1) is good
    bad = json.loads(json.dumps(good))
    bad["controller"]["y"] = ["1", 2.0]
    with pytest.raises(ValueError, match=r"controller.y\[0\]: must be a number"):
        check_ranges(bad, 3, 2, 1, 1)
