"""The command line: contract keys, readable errors, no tracebacks."""
from __future__ import annotations

from pathlib import Path
import json
import subprocess
import sys

import pytest

from flutterquell.cli import main

ANALYZE_KEYS = {"frequencies_hz", "mode_labels", "lambda_cr", "lambda_cr_damped", "flutter_frequency_hz",
                "dT_cr_uniform", "T0_cr_sine", "dofs", "mesh"}


def test_cases_lists_builtins(capsys):
    assert main(["cases"]) == 0
    out = capsys.readouterr().out
    for name in ("paper-fig2", "paper-single", "paper-dual", "paper-thermal-20", "paper-thermal-30"):
        assert name in out


def test_analyze_json_contract(capsys):
    assert main(["analyze", "paper-single", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert ANALYZE_KEYS <= set(d)
    f = d["frequencies_hz"]
    assert len(f) >= 8 and f == sorted(f)
    assert len(d["mode_labels"]) == len(f) and d["mode_labels"][0] == [1, 1]
    assert d["mesh"] == [24, 24] and d["dofs"] > 0
    assert 0 < d["lambda_cr"] < 1000 and d["flutter_frequency_hz"] > f[0]
    assert d["patches"][0]["area_m2"] == pytest.approx(0.0875 * 0.1)
    assert d["lambda_over_lambda_cr"] == pytest.approx(290.0 / d["lambda_cr"])
    assert d["lambda_over_lambda_cr_damped"] == pytest.approx(290.0 / d["lambda_cr_damped"])


def test_analyze_table(capsys):
    assert main(["analyze", "paper-fig2"]) == 0
    out = capsys.readouterr().out
    assert "lambda_cr" in out and "T0_cr" in out


@pytest.mark.parametrize("body, key", [
    ('name = "x"\n[panel]\nlength = -0.3\nwidth = 0.3\n[laminate]\nmaterial = "graphite-epoxy"\n'
     'angles_deg = [0]\nply_thickness = 0.001\n', "panel.length"),
    ('name = "x"\n[panel\n', "not valid TOML"),
])
def test_bad_case_one_clear_line_no_traceback(tmp_path, body, key):
    f = tmp_path / "bad.toml"
    f.write_text(body)
    r = subprocess.run([sys.executable, "-m", "flutterquell.cli", "analyze", str(f)],
                       capture_output=True, text=True)
    assert r.returncode == 2
    assert "Traceback" not in r.stderr and key in r.stderr and r.stderr.startswith("error:")
    assert r.stdout == ""


def test_missing_case_file(capsys):
    assert main(["analyze", "does-not-exist.toml"]) == 2
    assert "does-not-exist" in capsys.readouterr().err


def test_run_stops_at_the_failing_step_and_keeps_the_rest(tmp_path, capsys):
    """A bare panel (no patch) analyses fine and fails at design: analysis.json stays."""
    f = tmp_path / "bare.toml"
    f.write_text('name = "bare"\n[panel]\nlength = 0.3\nwidth = 0.3\n[laminate]\nmaterial = "graphite-epoxy"\n'
                 'angles_deg = [45, -45, 90, 0, 0, 90, -45, 45]\nply_thickness = 0.000125\n[mesh]\nnx = 8\nny = 8\n'
                 '[flow]\nlambda = 290.0\n')
    out = tmp_path / "run"
    assert main(["run", str(f), "--out", str(out)]) == 4   # design impossible (no patch)
    err = capsys.readouterr().err
    assert "design failed" in err and "Traceback" not in err
    assert (out / "analysis.json").is_file() and not (out / "design.json").exists()


def test_package_data_ships_every_template_and_support_file():
    """A non-editable install (the README's main command) must carry every file codegen, the
    harness (and its subpackages), the built-in cases and the report (its Jinja2 template and
    CSS) read: every non-Python file of a room is package-data of the package folder it sits in."""
    import fnmatch
    import tomllib
    repo = Path(__file__).resolve().parent.parent
    setup = tomllib.loads((repo / "pyproject.toml").read_text())["tool"]["setuptools"]
    patterns, packages = setup["package-data"], set(setup["packages"])
    checked = 0
    for folder, room in (("codegen", "flutterquell.codegen"), ("harness", "flutterquell.harness"),
                         ("design", "flutterquell.design"), ("flutterquell", "flutterquell")):
        root = repo / folder
        for d in [root, *(p for p in root.rglob("*") if (p / "__init__.py").is_file())]:
            if "__pycache__" not in d.parts:
                assert ".".join([room, *d.relative_to(root).parts]) in packages, f"{d} is not in packages"
        for f in root.rglob("*"):
            if not f.is_file() or f.suffix in (".py", ".pyc") or "__pycache__" in f.parts:
                continue
            # the pattern may sit with the package folder the file is in or with one above it
            owners = [a for a in f.parents if (a / "__init__.py").is_file() and a.is_relative_to(root)]
            assert any(fnmatch.fnmatchcase(rel, p) and rel.count("/") == p.count("/")
                       for a in owners for rel in [f.relative_to(a).as_posix()]
                       for p in patterns.get(".".join([room, *a.relative_to(root).parts]), ())), \
                f"{folder}/{f.relative_to(root)} is not in package-data"
            checked += 1
    assert checked > 20, checked


def _stub_run(monkeypatch, scenarios, fw_failures):
    from flutterquell import workflow
    from flutterquell.harness import firmware_eval
    monkeypatch.setattr(workflow, "analyze_step", lambda case, out: {})
    monkeypatch.setattr(workflow, "design_step", lambda case, out: {})
    monkeypatch.setattr(workflow, "codegen_step", lambda out, t: out)
    monkeypatch.setattr(workflow, "sil_step", lambda out, quick=False: {"scenarios": scenarios})
    monkeypatch.setattr(workflow, "firmware_step", lambda out, types=None: {"types": {t: {} for t in types}})
    monkeypatch.setattr(firmware_eval, "failures", lambda res: list(fw_failures))
    monkeypatch.setattr(workflow, "robustness_step", lambda step, out, samples=0: {})
    monkeypatch.setattr(workflow, "report_step", lambda out: None)


_SCEN = {"name": "nominal", "mode": "active", "uncontrolled_peak_w_over_h": 1.0, "controlled_peak_w_over_h": 0.1,
         "reduction_percent": 90.0, "max_command_ratio": 0.5, "criterion": "x"}


@pytest.mark.parametrize("passed, fw_bad, code", [(True, [], 0), (False, [], 1), (True, ["double: host test"], 1)])
def test_run_exits_1_when_a_scenario_or_firmware_check_fails(tmp_path, monkeypatch, capsys, passed, fw_bad, code):
    """Issue 12 part 5: `run` exits 1 (a check failed) after writing everything, like `sil`."""
    _stub_run(monkeypatch, [dict(_SCEN, passed=passed)], fw_bad)
    assert main(["run", "paper-single", "--out", str(tmp_path / "r")]) == code


def test_run_exits_1_when_the_envelope_finds_harm(tmp_path, monkeypatch, capsys):
    """Issue 30: `run --envelope`'s envelope step counts like `flutterquell envelope`: a point where a law
    does harm is a failed check (exit 1, after the report)."""
    from flutterquell import workflow
    _stub_run(monkeypatch, [dict(_SCEN, passed=True)], [])
    harm = {"do_no_harm": {"failures": 3}, "design": {}}
    monkeypatch.setattr(workflow, "robustness_step", lambda step, out, samples=0: harm)
    assert main(["run", "paper-single", "--out", str(tmp_path / "r"), "--envelope"]) == 1
    assert "do no harm: 3 point(s)" in capsys.readouterr().out
    monkeypatch.setattr(workflow, "robustness_step", lambda step, out, samples=0: {"do_no_harm": {"failures": 0}})
    assert main(["run", "paper-single", "--out", str(tmp_path / "r2"), "--envelope"]) == 0


def test_run_exits_3_when_campaign_samples_could_not_be_evaluated(tmp_path, monkeypatch, capsys):
    """`run --campaign N` as `campaign`: unevaluable samples are exit 3 (after the report), not failures."""
    from flutterquell import workflow
    _stub_run(monkeypatch, [dict(_SCEN, passed=True)], [])
    monkeypatch.setattr(workflow, "robustness_step",
                        lambda step, out, samples=0: {"errors": 2, "samples": 3} if step == "campaign" else {})
    assert main(["run", "paper-single", "--out", str(tmp_path / "r"), "--campaign", "3"]) == 3
    assert "2 sample(s) could not be evaluated" in capsys.readouterr().err
    monkeypatch.setattr(workflow, "robustness_step", lambda step, out, samples=0: {"errors": 0, "samples": 3})
    assert main(["run", "paper-single", "--out", str(tmp_path / "r2"), "--campaign", "3"]) == 0


def test_simulate_json_gives_the_damped_boundaries(capsys):
    """simulate --json: the full and reduced boundaries with the case's mu/M; the default basis
    "auto" places the damped one within 1 % of the full model's."""
    assert main(["simulate", "paper-dual", "--tend", "0.02", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["lambda_cr_full_damped"] is not None
    assert d["lambda_cr_reduced_damped"] == pytest.approx(d["lambda_cr_full_damped"], rel=0.01)


def test_run_leaves_the_envelope_to_its_command(tmp_path, monkeypatch, capsys):
    """`run` does analyze .. firmware and the report, not the envelope (a robustness study a
    first report does not need) unless `--envelope`, and says how to run what it left out."""
    from flutterquell import workflow
    _stub_run(monkeypatch, [dict(_SCEN, passed=True)], [])
    ran = []
    monkeypatch.setattr(workflow, "robustness_step", lambda step, out, samples=0: ran.append(step) or {})
    out = tmp_path / "r"
    assert main(["run", "paper-single", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert ran == [] and f"flutterquell envelope {out}" in text and f"flutterquell campaign {out}" in text
    assert main(["run", "paper-single", "--out", str(out), "--envelope"]) == 0
    assert ran == ["envelope"] and f"flutterquell envelope {out}" not in capsys.readouterr().out


@pytest.mark.parametrize("numeric_type", ["double", "fixed"])
def test_run_evaluates_the_deployed_type_and_names_the_command_for_the_rest(tmp_path, monkeypatch, capsys,
                                                                           numeric_type):
    """Issue 24: `run` evaluates the firmware of the type it deploys (--type) only; its output says
    which types were not run and names `flutterquell firmware DIR`, which evaluates them."""
    from flutterquell import workflow
    _stub_run(monkeypatch, [dict(_SCEN, passed=True)], [])
    asked = []
    monkeypatch.setattr(workflow, "firmware_step", lambda out, types=None: asked.append(types) or
                        {"types": {t: {} for t in types}})
    out = tmp_path / "r"
    assert main(["run", "paper-single", "--out", str(out), "--type", numeric_type]) == 0
    text = capsys.readouterr().out
    assert asked == [(numeric_type,)]
    rest = [t for t in ("double", "float", "fixed") if t != numeric_type]
    assert f"not run: the firmware in {', '.join(rest)}" in text
    assert f"flutterquell firmware {out}" in text


def test_ctrl_c_is_one_line_and_exit_130(monkeypatch, capsys):
    """Ctrl-C in any command (here analyze, interrupted in its work) ends with one line and the
    shells' 128 + SIGINT status, not a traceback."""
    from flutterquell import cli

    def interrupted(args):
        raise KeyboardInterrupt
    monkeypatch.setattr(cli, "_cmd_analyze", interrupted)
    assert cli.main(["analyze", "paper-single"]) == cli.INTERRUPTED == 130
    err = capsys.readouterr().err
    assert err.strip() == "interrupted (Ctrl-C)" and "Traceback" not in err


def test_a_bad_worker_count_is_one_keyed_error(monkeypatch, capsys):
    """``FLUTTERQUELL_RUN_WORKERS`` that is not a whole number >= 1: exit 2 and one line naming it
    (before any design work uses the pool)."""
    from flutterquell import cli
    from flutterquell.harness import local_runs

    def design_asking_for_workers(args):
        local_runs.workers()
        return 0
    monkeypatch.setattr(cli, "_cmd_design", design_asking_for_workers)
    monkeypatch.setenv(local_runs.WORKERS_ENV, "two")
    assert cli.main(["design", "paper-single", "--out", "x"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: FLUTTERQUELL_RUN_WORKERS: must be a whole number >= 1, got 'two'")


def test_run_deploys_the_target_cores_type_by_default(tmp_path, monkeypatch, capsys):
    """Issue 27: without --type, `run` builds and times the numeric type of the case's [target] core:
    float on the Cortex-M4F (its FPU is single precision), fixed on the Cortex-M3, double on the host."""
    from flutterquell import workflow
    _stub_run(monkeypatch, [dict(_SCEN, passed=True)], [])
    built = []
    monkeypatch.setattr(workflow, "codegen_step", lambda out, t: built.append(t) or out)
    assert main(["run", "paper-single", "--out", str(tmp_path / "r")]) == 0
    case = tmp_path / "host.toml"
    text = (Path(__file__).resolve().parent.parent / "design" / "cases" / "paper-single.toml").read_text()
    assert "[target]" not in text
    case.write_text(text + '\n[target]\ncore = "host"\n')
    assert main(["run", str(case), "--out", str(tmp_path / "h")]) == 0
    assert built == ["float", "double"]


def test_codegen_default_type_is_the_designs_target_core(tmp_path):
    """`codegen DIR` without --type: the type of design.json's target core (the committed built-ins
    target the Cortex-M4F: float); a design without a target keeps double."""
    from flutterquell import workflow
    gen = Path(__file__).resolve().parent.parent / "firmware_c" / "generated"
    d = json.loads((gen / "paper-dual" / "design.json").read_text())
    (tmp_path / "design.json").write_text(json.dumps(d))
    assert workflow.target_numeric_type(tmp_path) == "float"
    for core, t in (("cortex-m3", "fixed"), ("host", "double")):
        d["target"]["core"] = core
        (tmp_path / "design.json").write_text(json.dumps(d))
        assert workflow.target_numeric_type(tmp_path) == t
