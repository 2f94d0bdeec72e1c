"""The firmware per numeric type: ``flutterquell firmware DIR`` / ``firmware_eval.json`` and its report table.

The evaluation runs once per module on a copy of the committed paper-dual design, with the
committed fixed-point signal ranges (no SIL range measurement): three generations, three host
tests, three back-to-back runs, callgrind counts and four PIL runs, a few seconds in all. The
PIL assertions skip when the cross toolchain or QEMU is missing (the evaluation then records
"not run"), the instruction counts when valgrind is.
"""
from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from flutterquell.harness import firmware_eval
from flutterquell.cli import main

REPO = Path(__file__).resolve().parents[1]
COMMITTED = REPO / "firmware_c" / "generated" / "paper-dual"
RANGES = COMMITTED / "firmware-fixed" / "signal_ranges.json"
PIL_TOOLS = all(shutil.which(t) for t in ("arm-none-eabi-gcc", "arm-none-eabi-size", "arm-none-eabi-nm",
                                          "qemu-system-arm"))
VALGRIND = shutil.which("valgrind") is not None
need_pil = pytest.mark.skipif(not PIL_TOOLS, reason="arm-none-eabi-gcc / qemu-system-arm not installed")


def _design_folder(d: Path) -> Path:
    d.mkdir(parents=True)
    shutil.copy(COMMITTED / "design.json", d / "design.json")
    return d


@pytest.fixture(scope="module")
def eval_cache(tmp_path_factory) -> Path:
    """This module's own cache of evaluations (conftest turns the user's off): ``evaluated``
    measures into it and test_cli_firmware_table reads its float and fixed records back, so
    the CLI's table and verdict are checked on the module's one measurement, not a second one
    (about 90 s). Only those two use it: the tests that inject a broken tool measure anew."""
    return tmp_path_factory.mktemp("fweval-cache")


def _use_cache(mp: pytest.MonkeyPatch, root: Path) -> None:
    """Evaluations kept in ``root`` (the type processes are forked: they see the patch)."""
    mp.setenv("FLUTTERQUELL_FIRMWARE_CACHE", "1")
    mp.setattr(firmware_eval, "cache_dir", lambda: root)


@pytest.fixture(scope="module")
def evaluated(tmp_path_factory, eval_cache):
    d = _design_folder(tmp_path_factory.mktemp("fweval") / "paper-dual")
    lines = []
    with pytest.MonkeyPatch.context() as mp:
        _use_cache(mp, eval_cache)
        obj = firmware_eval.evaluate(d, ranges=RANGES, progress=lines.append)
    assert lines, "no progress lines"
    assert not any(r["cache"]["hit"] for r in obj["types"].values())      # measured, not read back
    return d, obj


def test_file_schema_and_all_types(evaluated):
    d, obj = evaluated
    on_disk = json.loads((d / "firmware_eval.json").read_text(encoding="utf-8"))
    assert set(on_disk) == {"schema", "types"}
    assert on_disk["schema"] == "flutterquell.firmware_eval/1"
    assert set(on_disk["types"]) == {"double", "float", "fixed"}
    assert on_disk == json.loads(json.dumps(obj))
    for t, r in on_disk["types"].items():
        assert "error" not in r, (t, r.get("error"))
        assert r["firmware_dir"] == f"firmware-types/{t}"
        fw = d / "firmware-types" / t
        man = json.loads((fw / "manifest.json").read_text())
        assert man["numeric_type"] == t
        # the host test ran in a copy: no build products in the firmware folder
        assert set(man["files"]) == {p.name for p in fw.iterdir()}
    assert on_disk["types"]["fixed"]["ranges"] == str(RANGES)


def test_host_tests_pass(evaluated):
    _, obj = evaluated
    for t, r in obj["types"].items():
        h = r["host_test"]
        assert h["passed"] is True, (t, h)
        assert h["failed"] == 0 and h["checks"] > 0
        assert f"({t})" in h["summary"]


def test_back_to_back_within_bound(evaluated):
    _, obj = evaluated
    for t, r in obj["types"].items():
        b = r["back_to_back"]
        assert "error" not in b, (t, b)
        assert len(b["u_max_error"]) == len(b["u_bound"]) == 2
        for key in ("u", "i"):
            err, bound = b[f"{key}_max_error"], b[f"{key}_bound"]
            assert all(e <= bd for e, bd in zip(err, bound)), (t, key, err, bound)
        assert b["u_ratio"] <= 1.0 and b["i_ratio"] <= 1.0
    # fixed point carries real quantisation error, double none to speak of
    assert max(obj["types"]["fixed"]["back_to_back"]["u_max_error"]) > \
        max(obj["types"]["double"]["back_to_back"]["u_max_error"])


def test_instruction_counts(evaluated):
    _, obj = evaluated
    for t, r in obj["types"].items():
        ins = r["instructions"]
        if not VALGRIND:
            assert ins == {"not_run": "valgrind not installed"}
            continue
        assert "error" not in ins, (t, ins)
        assert ins["controller"]["instructions_per_step"] > ins["controller"]["multiply_adds"] > 0
        assert ins["shunt"]["instructions_per_step"] > 0
    if not VALGRIND:
        pytest.skip("valgrind not installed")


def test_pil_boards(evaluated):
    _, obj = evaluated
    types = obj["types"]
    assert set(types["fixed"]["pil"]) == {"mps2-an386", "mps2-an385"}
    assert set(types["double"]["pil"]) == set(types["float"]["pil"]) == {"mps2-an386"}
    if not PIL_TOOLS:
        for r in types.values():
            for p in r["pil"].values():
                assert "not_run" in p and "not installed" in p["not_run"]
        pytest.skip("arm-none-eabi-gcc / qemu-system-arm not installed")


@need_pil
def test_pil_results(evaluated):
    _, obj = evaluated
    t = obj["types"]
    m3 = t["fixed"]["pil"]["mps2-an385"]
    assert m3["passed"] is True, m3
    assert m3["float_helpers"] == []                  # integer only on the FPU-less core
    assert m3["cpu"].startswith("Cortex-M3")
    for typ, r in t.items():
        for board, p in r["pil"].items():
            assert p["passed"] is True, (typ, board, p.get("summary") or p.get("error"))
            assert p["footprint"]["text"] > 0
            assert p["stack_bytes"]["step"] > 0 and p["stack_bytes"]["shunt_step"] > 0
            assert p["failed"] == 0 and p["checks"] == r["host_test"]["checks"]
    # double on the M4F (single-precision FPU) goes through libgcc's double routines
    dbl = t["double"]["pil"]["mps2-an386"]
    assert any(h.startswith("__aeabi_d") for h in dbl["float_helpers"]), dbl["float_helpers"]
    assert t["float"]["pil"]["mps2-an386"]["float_helpers"] == []


def test_failures_are_recorded_not_raised(tmp_path, monkeypatch):
    from flutterquell.harness import backtoback
    from flutterquell.harness.pil import instructions

    def boom(*a, **k):
        raise RuntimeError("tool broke")
    monkeypatch.setattr(backtoback, "measure", boom)
    monkeypatch.setattr(instructions, "measure", boom)
    monkeypatch.setattr(instructions, "available", lambda: None)
    # no emulator runs: not what this checks (test_pil_results: the PIL runs; "not run" is no failure)
    monkeypatch.setattr(firmware_eval, "_pil_unavailable", lambda: "qemu-system-arm: not run by this test")
    d = _design_folder(tmp_path / "run")
    obj = firmware_eval.evaluate(d, types=("float", "fixed"), ranges=tmp_path / "no_such_ranges.json")
    fl = obj["types"]["float"]
    assert fl["back_to_back"] == {"error": "tool broke"}
    assert fl["instructions"] == {"error": "tool broke"}
    assert fl["host_test"]["passed"] is True             # the others still ran
    assert set(obj["types"]["fixed"]) >= {"error", "numeric_type"}
    assert "signal ranges" in obj["types"]["fixed"]["error"]
    assert "host_test" not in obj["types"]["fixed"]
    bad = firmware_eval.failures(obj)
    assert len(bad) == 1 and bad[0].startswith("fixed: generation")
    assert (d / "firmware_eval.json").is_file()


def test_cli_firmware_table(evaluated, eval_cache, tmp_path, capsys, monkeypatch):
    """The CLI's table and exit code on the records ``evaluated`` measured (read back from the
    module's cache: the same design text, types, ranges and tools)."""
    _use_cache(monkeypatch, eval_cache)
    d = _design_folder(tmp_path / "run")
    rc = main(["firmware", str(d), "--type", "float", "--type", "fixed", "--ranges", str(RANGES)])
    out = capsys.readouterr().out
    lines = out.splitlines()
    # every host test and PIL run passes; exit 1 only for a law over its budget on the target core
    over = any("OVER" in ln and "not the target core" not in ln for ln in lines)
    assert rc == (1 if over else 0), out
    assert lines[0].split()[:2] == ["type", "board"]
    rows = [ln.split()[:2] for ln in lines[1:] if ln.split() and ln.split()[0] in ("double", "float", "fixed")
            and "cortex-" not in ln]                              # the evaluation table, not the timing table
    if PIL_TOOLS:
        assert rows == [["float", "mps2-an386"], ["fixed", "mps2-an386"], ["fixed", "mps2-an385"]]
    else:
        assert [r[0] for r in rows] == ["float", "fixed", "fixed"]
    assert "firmware_eval.json" in lines[-1]
    written = json.loads((d / "firmware_eval.json").read_text())["types"]
    assert set(written) == {"float", "fixed"}
    assert all(written[t]["cache"]["hit"] for t in written)                 # the module's measurement
    for t in written:                                                      # its firmware, in this run folder
        assert (d / "firmware-types" / t / "manifest.json").is_file()


def test_cli_firmware_exit_code_on_failure(tmp_path, monkeypatch, capsys):
    def failing(fw_dir, timeout=0):
        return {"passed": False, "exit_code": 1, "summary": "x (float): 9 checks, 1 failed, worst |error| / "
                "tolerance = 2", "checks": 9, "failed": 1, "worst_ratio": 2.0, "command": "make test"}
    monkeypatch.setattr(firmware_eval, "host_test", failing)
    # the emulator and callgrind are not what this checks (test_pil_results, test_instruction_counts)
    monkeypatch.setattr(firmware_eval, "_pil_unavailable", lambda: "qemu-system-arm: not run by this test")
    from flutterquell.harness.pil import instructions
    monkeypatch.setattr(instructions, "available", lambda: "valgrind: not run by this test")
    d = _design_folder(tmp_path / "run")
    assert main(["firmware", str(d), "--type", "float"]) == 1
    assert "not passed: float: host test failed" in capsys.readouterr().out


# --------------------------------------------------------------------------- the report


@pytest.fixture(scope="module")
def report_run(evaluated, tmp_path_factory):
    pytest.importorskip("matplotlib")
    src, _ = evaluated
    d = tmp_path_factory.mktemp("fwreport") / "paper-dual"
    assert main(["analyze", "paper-dual", "--out", str(d)]) == 0
    shutil.copy(src / "design.json", d / "design.json")
    return d


def _text(html_path: Path) -> str:
    from html.parser import HTMLParser

    class P(HTMLParser):
        def __init__(self):
            super().__init__(convert_charrefs=True)
            self.text = []

        def handle_data(self, data):
            self.text.append(data)
    p = P()
    p.feed(html_path.read_text(encoding="utf-8"))
    return " ".join(p.text)


def test_report_shows_the_table(evaluated, report_run, monkeypatch):
    from flutterquell import report
    from flutterquell.report import write as report_write
    from flutterquell.report.content import Table
    src, obj = evaluated
    d = report_run
    shutil.copy(src / "firmware_eval.json", d / "firmware_eval.json")
    seen = {}
    build, pdf = report_write.build_sections, report_write.render_pdf

    def spy_build(inp):
        seen["sections"], figs = build(inp)
        return seen["sections"], figs

    def spy_pdf(html_text, *args):
        seen["pdf_html"] = html_text
        return pdf(html_text, *args)
    monkeypatch.setattr(report_write, "build_sections", spy_build)
    monkeypatch.setattr(report_write, "render_pdf", spy_pdf)
    r = report.write_report(d)
    assert seen["pdf_html"] == r.html.read_text(encoding="utf-8")       # the PDF prints the same page
    pdf_tables = [b for s in seen["sections"] for b in s.blocks if isinstance(b, Table)]
    text = _text(r.html)
    assert "Firmware per numeric type" in text and "Firmware per numeric type: not run" not in text
    for want in ("instr / controller step", "max |u − u_ref|", "stack _shunt_step (B)",
                 "Back-to-back against the double reference", "integer only", "firmware_eval.json"):
        assert want in text, want
    tab = next(t for t in pdf_tables if t.title == "Firmware per numeric type")
    rows = [row[:2] for row in tab.rows]
    if PIL_TOOLS:
        assert [(t, b.split(":")[0]) for t, b in rows] == [("double", "mps2-an386"), ("float", "mps2-an386"),
                                                           ("fixed", "mps2-an386"), ("fixed", "mps2-an385")]
        fixed_m3 = tab.rows[3]
        assert fixed_m3[-1] == "0" and fixed_m3[-2] == "PASS"
        assert fixed_m3[2] == str(obj["types"]["fixed"]["pil"]["mps2-an385"]["footprint"]["text"])
    assert [row[11] for row in tab.rows] == ["PASS"] * len(tab.rows)
    assert any("Key numbers" == t.title for t in pdf_tables)


def test_report_not_run_note_and_tool_notes(report_run, tmp_path):
    from flutterquell.report import ReportError
    from flutterquell.report.content import Para, Table
    from flutterquell.report.inputs import load
    from flutterquell.report.sections import build_sections
    d = tmp_path / "run"
    d.mkdir()
    for n in ("design.json", "analysis.json"):
        shutil.copy(report_run / n, d / n)
    paras = [b.text for s in build_sections(load(d))[0] for b in s.blocks if isinstance(b, Para)]
    assert any(p.startswith("Firmware per numeric type: not run") for p in paras), paras
    # a file with items that did not run or failed: still a table, with notes
    ev = {"schema": firmware_eval.SCHEMA, "types": {
        "fixed": {"error": "signal ranges: no scenario"},
        "float": {"numeric_type": "float", "host_test": {"error": "cc not installed"},
                  "back_to_back": {"error": "cffi build failed"},
                  "instructions": {"not_run": "valgrind not installed"},
                  "pil": {"mps2-an386": {"not_run": "arm-none-eabi-gcc is not installed"}}}}}
    (d / "firmware_eval.json").write_text(json.dumps(ev))
    sections, _ = build_sections(load(d))
    blocks = [b for s in sections for b in s.blocks]
    tab = next(b for b in blocks if isinstance(b, Table) and b.title == "Firmware per numeric type")
    assert [r[0] for r in tab.rows] == ["float", "fixed"]
    assert tab.rows[0][7] == "not run" and tab.rows[0][11] == "error" and tab.rows[0][12] == "not run"
    paras = " | ".join(b.text for b in blocks if isinstance(b, Para))
    for want in ("PIL not run (float on mps2-an386): arm-none-eabi-gcc is not installed",
                 "instruction counts not run (float): valgrind not installed",
                 "fixed: generation failed: signal ranges", "float: host test: cc not installed",
                 "float: back-to-back: cffi build failed"):
        assert want in paras, want
    # a broken file names itself
    (d / "firmware_eval.json").write_text(json.dumps({"schema": "something/1"}))
    with pytest.raises(ReportError, match="firmware_eval.json"):
        load(d)


@pytest.mark.slow          # two evaluations of one type (host test, back-to-back, callgrind, PIL)
def test_evaluations_are_cached_by_content(tmp_path, monkeypatch):
    """The same design and tools: the second evaluation copies the first's record and firmware
    (cache hit); another design.json text (a trailing newline) misses. Types run in
    parallel processes: the records are the same as measured."""
    monkeypatch.setenv("FLUTTERQUELL_FIRMWARE_CACHE", "1")
    monkeypatch.setenv("FLUTTERQUELL_CACHE", str(tmp_path / "cache"))
    a = _design_folder(tmp_path / "a")
    first = firmware_eval.evaluate(a, types=("double", "float"))["types"]
    b = _design_folder(tmp_path / "b")
    second = firmware_eval.evaluate(b, types=("double", "float"))["types"]
    for t in ("double", "float"):
        assert first[t]["cache"]["hit"] is False and second[t]["cache"]["hit"] is True
        strip = lambda r: {k: v for k, v in r.items() if k != "cache"}  # noqa: E731
        assert strip(first[t]) == strip(second[t])
        fa, fb = a / "firmware-types" / t, b / "firmware-types" / t
        assert {p.name: p.read_bytes() for p in fa.iterdir()} == {p.name: p.read_bytes() for p in fb.iterdir()}
    c = _design_folder(tmp_path / "c")
    with open(c / "design.json", "a", encoding="utf-8") as f:
        f.write("\n")                          # the same design, another text: the key is the text
    third = firmware_eval.evaluate(c, types=("double",))["types"]
    assert third["double"]["cache"]["hit"] is False
