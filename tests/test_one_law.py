"""Active-only and passive-only designs: the case keys, the designer's fall-back when no R-L value
adds damping, and the one-law firmware (only that law's files, its host test passing)."""
from __future__ import annotations

import copy
import json
import shutil
from pathlib import Path

import pytest

from flutterquell.codegen import parts
from flutterquell.codegen.generate import generate
from flutterquell.design import designer, suppression
from flutterquell.design.case import CaseError, case_from_dict
from flutterquell.design.case_sections import section
from flutterquell.design.lqr import DesignError, NoPassiveDampingError

from .helpers import builtin_dict

REPO = Path(__file__).resolve().parent.parent
COMMITTED = REPO / "firmware_c" / "generated" / "paper-single" / "design.json"


def _case(**sections):
    d = copy.deepcopy(builtin_dict("paper-single"))
    d.update(sections)
    return case_from_dict(d)


def test_enabled_flags_and_target_defaults():
    c = _case(shunt={"enabled": False}, target={"core": "cortex-m3"})
    assert section(c, "shunt").enabled is False and section(c, "control").enabled is True
    t = section(c, "target")
    assert (t.core, t.clock(), t.budget) == ("cortex-m3", 72.0e6, 0.7)
    # exact: a clock given by the case default, not computed
    assert section(_case(), "target").clock() == 168.0e6


@pytest.mark.parametrize("target, key", [({"core": "m7"}, "target.core"), ({"budget": 1.5}, "target.budget"),
                                         ({"clock": 1e8}, "target.clock")])
def test_target_section_refuses_bad_keys(target, key):
    with pytest.raises(CaseError, match=key.replace(".", r"\.")):
        _case(target=target)


def test_both_laws_disabled_is_impossible():
    c = _case(control={"enabled": False}, shunt={"enabled": False})
    with pytest.raises(DesignError, match="both disabled") as e:
        designer._designs(c, None, lambda m: None)
    assert e.value.exit_code == 4


def test_no_damping_falls_back_to_active_only(monkeypatch):
    """No R-L value adds damping: with active control the design goes on without shunts and says
    why; a passive-only case has no other law and is refused (exit 4)."""
    def no_damping(setup):
        raise NoPassiveDampingError("shunt: no R-L value adds damping to the flutter band")
    monkeypatch.setattr(suppression, "design_passive", no_damping)
    passive, note = designer._passive_part(None, True, lambda m: None)
    assert passive is None and "no R-L value adds damping" in note and "active-only" in note
    with pytest.raises(DesignError, match="enable \\[control\\]") as e:
        designer._passive_part(None, False, lambda m: None)
    assert e.value.exit_code == 4


def _one_law(tmp_path, law: str) -> Path:
    """The committed paper-single design with only ``law`` ("active" or "passive")."""
    d = json.loads(COMMITTED.read_text())
    if law == "active":
        d["shunts"], d["passive"] = [], None
    else:
        d["active"] = None
        d.pop("schedule", None)          # the gain schedule is the active law's (design.files)
    d["parts"] = {"active": law == "active", "passive": law == "passive", "passive_note": None}
    out = tmp_path / law
    out.mkdir()
    (out / "design.json").write_text(json.dumps(d))
    return out


@pytest.mark.skipif(shutil.which("cc") is None, reason="no host C compiler")
@pytest.mark.parametrize("law", ["active", "passive"])
def test_one_law_firmware(tmp_path, law):
    """Only the law's own files; the shared files build and the host test passes."""
    from flutterquell.harness.firmware_eval import host_test
    fw = generate(_one_law(tmp_path, law), "double")
    names = {p.name for p in fw.iterdir()}
    man = json.loads((fw / "manifest.json").read_text())
    own, other = (parts.CONTROLLER_FILES, parts.SHUNT_FILES) if law == "active" else \
        (parts.SHUNT_FILES, parts.CONTROLLER_FILES)
    assert set(own) <= names and not set(other) & names
    assert not any(n.endswith("_shunt.h" if law == "active" else "_controller.h") for n in names)
    assert sorted(man["files"]) == sorted(names)
    assert man["parts"] == {"controller": law == "active", "shunt": law == "passive"}
    assert (man["sizes"]["n_shunts"] == 0) if law == "active" else (man["sizes"]["nx"] == 0)
    r = host_test(fw)
    assert r["passed"], r["summary"]
    assert ("shunt" in (fw / "test_runner.c").read_text()) == (law == "passive")
