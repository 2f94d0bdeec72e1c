"""Run folders stay consistent (issue 19 defects 4, 5, 6, 7, 9): firmware and results are
checked against the design beside them, multi-file writes are one unit, one writer at a time,
and a design whose own verification fails is refused."""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from flutterquell.cli import main
from flutterquell.design import design_file, run_folder
from flutterquell.design.errors import FolderInUseError, InconsistentFolderError
from flutterquell.harness import consistency

GEN = Path(__file__).resolve().parents[1] / "firmware_c" / "generated"


def _folder(tmp_path, design_case="paper-single", firmware_case="paper-single") -> Path:
    out = tmp_path / "run"
    out.mkdir(parents=True)
    shutil.copy(GEN / design_case / "design.json", out / "design.json")
    shutil.copytree(GEN / firmware_case / "firmware", out / "firmware")
    return out


# --------------------------------------------------------------------------- defect 4
def test_sil_refuses_another_designs_firmware_naming_both_hashes(tmp_path, capsys):
    out = _folder(tmp_path, "paper-single", "paper-dual")
    assert main(["sil", str(out), "--quick"]) == 2
    err = capsys.readouterr().err
    own = consistency.design_sha256(out)
    other = json.loads((out / "firmware" / "manifest.json").read_text())["design_sha256"]
    assert own in err and other in err and "Traceback" not in err
    assert not (out / "sil").exists()


def test_pil_and_report_refuse_another_designs_outputs(tmp_path, capsys):
    out = _folder(tmp_path, "paper-single", "paper-dual")
    assert main(["pil", str(out)]) == 2
    assert main(["report", str(out)]) == 2
    assert "belongs to another design" in capsys.readouterr().err
    assert not (out / "report").exists()


def test_the_matching_firmware_passes_the_check(tmp_path):
    out = _folder(tmp_path)
    man = consistency.check_firmware(out / "firmware", out)
    assert man.design_sha256 == consistency.design_sha256(out)


def test_stale_results_are_refused_by_the_report(tmp_path):
    out = _folder(tmp_path)
    (out / "sil").mkdir()
    (out / "sil" / "results.json").write_text(json.dumps({
        "scenarios": [{"name": "active", "mode": "active", "uncontrolled_peak_w_over_h": 1.0,
                       "controlled_peak_w_over_h": 0.0, "reduction_percent": 100.0, "max_command_ratio": 1.0,
                       "passed": True, "criterion": "c"}], "design_sha256": "0" * 64}))
    with pytest.raises(InconsistentFolderError, match="0{64}"):
        consistency.check_run_folder(out)


@pytest.mark.parametrize("edit", [
    lambda m: m.pop("sizes"),
    lambda m: m.update(prefix="bad prefix;"),
    lambda m: m["sizes"].update(nx="38"),
    lambda m: m.update(numeric_type="int8"),
])
def test_corrupted_manifest_is_exit_2_not_1(tmp_path, capsys, edit):
    """Defects 1 and 7: a hand-edited manifest.json was a traceback or exit 1."""
    out = _folder(tmp_path)
    p = out / "firmware" / "manifest.json"
    m = json.loads(p.read_text())
    edit(m)
    p.write_text(json.dumps(m))
    assert main(["sil", str(out), "--quick"]) == 2
    err = capsys.readouterr().err
    assert "manifest.json" in err and "Traceback" not in err


def test_run_clears_stale_step_outputs_before_a_step(tmp_path):
    from flutterquell import workflow
    out = _folder(tmp_path)
    for name in ("firmware-types", "sil", "report"):
        (out / name).mkdir(exist_ok=True)
    (out / "firmware_eval.json").write_text("{}")
    workflow.clear_from(out, "design")
    assert sorted(p.name for p in out.iterdir()) == []
    out2 = _folder(tmp_path / "b")
    workflow.clear_from(out2, "sil")
    assert sorted(p.name for p in out2.iterdir()) == ["design.json", "firmware"]


# --------------------------------------------------------------------------- defect 5
def test_a_kill_between_two_replaces_is_completed_by_the_next_reader(tmp_path, monkeypatch):
    out = tmp_path / "d"
    design_file.write_folder(out, {"design.json": "old\n", "design_verification.npz": b"old"})
    real = os.replace
    calls = []

    def killed(src, dst):
        calls.append(dst)
        if Path(dst).name == "design.json":          # the last replace: the process "dies" here
            raise KeyboardInterrupt
        return real(src, dst)
    monkeypatch.setattr(run_folder.os, "replace", killed)
    with pytest.raises(KeyboardInterrupt):
        design_file.write_folder(out, {"design.json": "new\n", "design_verification.npz": b"new"})
    monkeypatch.setattr(run_folder.os, "replace", real)
    # half-swapped on disk: the journal says what is left to do
    assert (out / run_folder.JOURNAL_NAME).is_file()
    assert (out / "design.json").read_text() == "old\n"
    consistency.design_sha256(out)                     # any reader completes the write first
    assert (out / "design.json").read_text() == "new\n"
    assert (out / "design_verification.npz").read_bytes() == b"new"
    assert sorted(p.name for p in out.iterdir()) == ["design.json", "design_verification.npz"]


def test_stale_staging_folders_are_cleaned(tmp_path):
    out = tmp_path / "d"
    (out / f"{run_folder.STAGE_PREFIX}dead").mkdir(parents=True)
    (tmp_path / ".d.abc123").mkdir()                    # a temp folder of the old writer
    design_file.write_folder(out, {"design.json": "x\n"})
    assert not (out / f"{run_folder.STAGE_PREFIX}dead").exists() and not (tmp_path / ".d.abc123").exists()


# --------------------------------------------------------------------------- defect 9
def test_a_second_writer_gets_folder_in_use(tmp_path):
    out = _folder(tmp_path)
    with run_folder.folder_lock(out):
        r = subprocess.run([sys.executable, "-m", "flutterquell.cli", "codegen", str(out)],
                           capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stderr
    assert "folder in use" in r.stderr and "Traceback" not in r.stderr
    with run_folder.folder_lock(out):                   # re-entrant in one process
        with run_folder.folder_lock(out):
            pass
    assert not (out / run_folder.LOCK_NAME).exists()    # the holder removes its lock file


def test_lock_is_released_when_the_holder_is_killed(tmp_path):
    out = tmp_path / "d"
    out.mkdir()
    code = ("import time, sys; from flutterquell.design.run_folder import folder_lock\n"
            f"cm = folder_lock({str(out)!r}); cm.__enter__(); print('locked', flush=True); time.sleep(60)")
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "locked"
        with pytest.raises(FolderInUseError):
            with run_folder.folder_lock(out):
                pass
    finally:
        p.kill()
        p.wait()
    with run_folder.folder_lock(out):
        pass


# --------------------------------------------------------------------------- defect 6
def _verification(active_red, passive_red, active_cmd=0.9, passive_cmd=0.05):
    def m(red, cmd):
        return {"amplitude_reduction_percent": red, "uncontrolled_amplitude_w_over_h": 1.0,
                "controlled_amplitude_w_over_h": 1.0 - red / 100, "max_command_ratio": cmd}
    return {"active": m(active_red, active_cmd), "passive": m(passive_red, passive_cmd)}


def test_verification_criterion():
    from flutterquell.design.suppression import verification_problems
    assert verification_problems(_verification(99.9, 92.7), 1.0) == []
    bad = verification_problems(_verification(-11.0, 92.7, passive_cmd=4.26), 1.0)
    assert any("active law does not reduce" in b and "+11.0 %" in b for b in bad)
    assert any("4.26" in b for b in bad)
    assert verification_problems(_verification(99.0, 90.0, active_cmd=1.5), 1.0)


def test_design_exits_4_when_its_verification_fails_and_writes_nothing(tmp_path, monkeypatch, capsys):
    from flutterquell.design import designer
    d = json.loads((GEN / "paper-single" / "design.json").read_text())
    d["verification"] = _verification(-11.0, 50.0, passive_cmd=4.26)
    monkeypatch.setattr(designer, "design_case", lambda case, verify=True, progress=None, **k: (d, {}))
    out = tmp_path / "o"
    assert main(["design", "paper-single", "--out", str(out), "--json"]) == 4
    err = capsys.readouterr().err
    assert "verification failed" in err and "+11.0 %" in err and "4.26" in err
    assert not out.exists()
    assert main(["design", "paper-single", "--out", str(out), "--no-verify", "--json"]) == 0
    assert (out / "design.json").is_file()


# --------------------------------------------------------------------------- defect 3/7 paths
def test_empty_out_is_refused(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["design", "paper-single", "--out", ""]) == 2
    assert "--out" in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes into read-only folders")
def test_read_only_folder_is_refused_before_the_work(tmp_path, capsys):
    out = _folder(tmp_path)
    out.chmod(0o555)
    try:
        assert main(["sil", str(out), "--quick"]) == 2
    finally:
        out.chmod(0o755)
    assert "not writable" in capsys.readouterr().err


def test_no_limit_cycle_is_no_verified_suppression():
    """A decayed uncontrolled response (below a tenth of the initial 0.01 h disturbance) is not a
    limit cycle: the verification says there is nothing to suppress (one problem, with the flow's
    margin), instead of reporting a 100 % reduction of nothing."""
    from flutterquell.design.suppression import verification_problems
    v = _verification(99.9, 99.9)
    for m in v.values():
        m["uncontrolled_amplitude_w_over_h"], m["controlled_amplitude_w_over_h"] = 9.2e-8, 1e-17
    bad = verification_problems(v, 1.0, {"lambda_over_lambda_cr_damped": 0.968})
    assert len(bad) == 1 and "no limit cycle" in bad[0] and "0.968" in bad[0] and "[flow] lambda" in bad[0]
    v["active"]["uncontrolled_amplitude_w_over_h"] = v["passive"]["uncontrolled_amplitude_w_over_h"] = 0.002
    assert verification_problems(v, 1.0) == []            # a small but living limit cycle


def test_sil_does_not_pass_a_scenario_without_a_limit_cycle():
    from flutterquell.harness import sil
    lco = {"uncontrolled_amplitude_w_over_h": 0.1, "controlled_amplitude_w_over_h": 1e-6,
           "amplitude_reduction_percent": 99.999}
    none = dict(lco, uncontrolled_amplitude_w_over_h=1e-7, controlled_amplitude_w_over_h=1e-17)
    assert sil._complete(lco) and not sil._complete(none)
    assert sil.passive_criterion(None, lco)[1] and not sil.passive_criterion(None, none)[1]
    assert sil.passive_criterion(60.0, lco)[1] and not sil.passive_criterion(60.0, none)[1]


def test_design_below_the_flutter_boundary_exits_4(tmp_path, capsys):
    """The tiny case at lambda = 150, below its boundary (221; the response decays over its short
    0.25 s uncontrolled phase): exit 4, the reason, nothing written."""
    from tests.envelope_helpers import TINY_CASE
    from tests.helpers import SINGLE_POINT
    case = tmp_path / "below.toml"       # the single-point law: the verification is of it either way
    case.write_text(TINY_CASE.replace("lambda = 230.0", "lambda = 150.0") + SINGLE_POINT)
    out = tmp_path / "o"
    assert main(["design", str(case), "--out", str(out)]) == 4
    assert "no limit cycle" in capsys.readouterr().err
    assert not out.exists()
