"""A 16-bit-``int`` target: fixed-point firmware on an ATmega2560 under simavr, and the
narrow-type guards of the generated firmware.

paper-dual's committed law is gain-scheduled (issue 26); its 3 x 3 grid's const tables (36.6 kB)
cannot be in the part's 8 KiB of RAM, where avr-gcc puts const data (the C99 firmware has no
PROGMEM): the run refuses it with one error naming the bytes. So the portability proof is made
twice: paper-dual's single-point law (the same design.json without its schedule, the law of
``[envelope] schedule = "none"``), and the scheduled fixed-point code path (grid tables, cell,
blend, status bits, the schedule cases) on the small hand-made scheduled design of
tests/schedule_helpers.py (3 modes, 3 x 3 grid: 4.6 kB of grid tables).

Marker ``avr`` (``pytest -m avr``). The tests that build or run for the AVR need avr-gcc,
avr-libc and simavr (Debian: gcc-avr avr-libc simavr) and skip with the reason otherwise.
One simavr run of the 400-step vectors takes about 7 s of CPU.
"""
from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest
from flutterquell.harness.pil import avr

pytestmark = pytest.mark.avr

REPO = Path(__file__).resolve().parents[1]
DUAL = REPO / "firmware_c" / "generated" / "paper-dual"
WARN = ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Wconversion", "-Wdouble-promotion", "-Werror"]

_missing = avr.missing_tools()
needs_avr = pytest.mark.skipif(
    bool(_missing), reason=f"the AVR run needs {', '.join(_missing)} (Debian: apt-get install -y "
                           "--no-install-recommends gcc-avr avr-libc simavr)")
needs_avr_gcc = pytest.mark.skipif(shutil.which(avr.AVR_CC) is None,
                                   reason="needs avr-gcc (Debian: apt-get install -y gcc-avr avr-libc)")


def _generate(tmp, numeric_type):
    """paper-dual's single-point law (its committed design.json without the schedule) in
    ``numeric_type``; fixed point from the committed signal ranges (which include the
    single-point law's SIL signals, harness/fixed_gain.py)."""
    import json

    from flutterquell.codegen.generate import generate
    from flutterquell.design import design_file
    from flutterquell.harness.fixed_gain import single_point_design
    d = single_point_design(json.loads((DUAL / "design.json").read_text()))
    src = tmp / f"single-point-{numeric_type}"
    design_file.write_folder(src, {"design.json": design_file.dumps(d)})
    ranges = DUAL / "firmware-fixed" / "signal_ranges.json" if numeric_type == "fixed" else None
    return generate(src, numeric_type, out_dir=tmp / numeric_type, ranges=ranges)


@pytest.fixture(scope="module")
def fixed_fw(tmp_path_factory):
    return _generate(tmp_path_factory.mktemp("avr"), "fixed")


def _host_output(fw, tmp):
    """The same runner built for the host (``int`` 32 bits, ``double`` 64): its printed lines."""
    exe = tmp / "host_runner"
    subprocess.run(["cc", *WARN, "-O2", f"-I{fw}", "-o", str(exe), *(str(fw / f"{m}.c") for m in
                    ("test_runner", "controller", "shunt"))], check=True, capture_output=True, timeout=300)
    p = subprocess.run([str(exe)], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stdout
    return p.stdout


def _check_lines(out):
    return [ln for ln in out.splitlines() if ln.startswith(("controller:", "shunt:", "MISMATCH", "FAIL"))]


@needs_avr
def test_fixed_point_paper_dual_is_bit_exact_on_atmega2560(fixed_fw, tmp_path):
    """paper-dual's single-point law: every output equals the integer model's bits on a 16-bit-int
    core, and the run sees exactly what the host run sees (same checks, same saturated-step counts)."""
    r = avr.run_avr(fixed_fw, timeout=600)
    print(r["output"])
    assert "avr: int 16 bits, long 32 bits, double 32 bits" in r["output"]    # the target is what we claim
    assert r["exit_code"] == 0 and not r["timed_out"] and r["passed"], r["output"]
    s = r["summary"]
    assert s["numeric_type"] == "fixed" and s["prefix"] == "fq_paper_dual_q" and s["failed"] == 0
    assert 0.0 <= s["worst_ratio"] < 1.0
    host = _host_output(fixed_fw, tmp_path)
    hs = avr.parse_summary(host)
    assert s["checks"] == hs["checks"] > 9000              # every vector, the adversarial ones included
    assert _check_lines(r["output"]) == _check_lines(host)
    # the tables live in flash, below the 64 KiB that pgm_read_* reach; RAM holds data + stack
    assert r["tables"] == 19 and r["tables_in_ram"] == [] and 0 < r["tables_end"] <= avr.LPM_LIMIT
    assert r["tables_bytes"] > avr.RAM_BYTES               # why they cannot be in RAM
    assert 0 < r["stack_bytes"] and r["ram_static_bytes"] + r["stack_bytes"] <= avr.RAM_BYTES


@pytest.fixture(scope="module")
def scheduled_fw(tmp_path_factory):
    """The hand-made scheduled design (tests/schedule_helpers.py) in fixed point."""
    from flutterquell.codegen.generate import generate
    from tests.schedule_helpers import scheduled_design
    from tests.test_codegen import _write_design, tiny_design
    from tests.test_codegen_schedule import _ranges
    d = _write_design(tmp_path_factory.mktemp("avr_sched"), scheduled_design(tiny_design()))
    return generate(d, "fixed", out_dir=d / "firmware-fixed", ranges=_ranges(d))


@needs_avr
def test_scheduled_fixed_point_is_bit_exact_on_atmega2560(scheduled_fw, tmp_path):
    """The gain-scheduled fixed-point code path on the 16-bit-int core: the vectors at the test
    operating point (set_schedule, then the blended tables), the reset replay and every schedule
    case (inside the grid, clipped on each axis, invalid flags: the robust set) bit for bit, the
    same checks as on the host; the grid tables are in RAM and fit with the stack."""
    import json
    r = avr.run_avr(scheduled_fw, timeout=600)
    print(r["output"])
    assert r["exit_code"] == 0 and not r["timed_out"] and r["passed"], r["output"]
    host = _host_output(scheduled_fw, tmp_path)
    hs = avr.parse_summary(host)
    assert r["summary"]["failed"] == 0 and r["summary"]["checks"] == hs["checks"]
    assert _check_lines(r["output"]) == _check_lines(host)
    man = json.loads((scheduled_fw / "manifest.json").read_text())
    tv = (scheduled_fw / "test_vectors.h").read_text()
    n_cases = int(re.search(r"#define TV_SCHED_CASES \((\d+)u\)", tv).group(1))
    assert f"schedule: {n_cases} cases" in r["output"] and f"schedule: {n_cases} cases" in host and n_cases >= 9
    # the const grid tables are static data on the AVR: at least the estimator's bytes (design/footprint.py)
    assert r["data"] >= man["schedule"]["grid_table_bytes"]
    assert r["ram_static_bytes"] + r["stack_bytes"] <= avr.RAM_BYTES


@needs_avr
def test_a_schedule_too_large_for_the_ram_is_one_clear_error(capsys):
    """paper-dual's committed scheduled fixed firmware: one error naming the static data (at least
    the estimator's grid_table_bytes, known from the manifest before compiling: its 5 x 5 tables
    hold arrays over the AVR's 32 KiB object limit, which avr-gcc itself refuses) against the
    8 KiB of RAM, exit status 2, no compiler or linker dump."""
    import json
    fw = DUAL / "firmware-fixed"
    grid = json.loads((fw / "manifest.json").read_text())["schedule"]["grid_table_bytes"]
    with pytest.raises(avr.AVRError, match=rf"{grid} B of them the gain schedule's const grid tables") as e:
        avr.run_avr(fw)
    static = int(re.search(r"hold (?:at least )?(\d+) B of static data", str(e.value)).group(1))
    assert grid <= static <= grid + 1024 and static > avr.RAM_BYTES
    assert f"against {avr.RAM_BYTES} B of RAM" in str(e.value)
    assert "region" not in str(e.value) and "avr-gcc -std" not in str(e.value)
    assert avr.main([str(DUAL)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: avr: ") and "do not fit" in err and "Traceback" not in err


@needs_avr
@pytest.mark.slow
def test_avr_run_detects_a_one_lsb_error(fixed_fw, tmp_path):
    """One model output off by one LSB must fail on the AVR (the comparison is bit for bit)."""
    fw = tmp_path / "fw"
    shutil.copytree(fixed_fw, fw)
    tv = (fw / "test_vectors.h").read_text()
    m = re.compile(r"\{ (-?\d+),").search(tv, tv.index("tv_u[TV_STEPS]"))
    (fw / "test_vectors.h").write_text(tv[:m.start(1)] + str(int(m.group(1)) + 1) + tv[m.end(1):])
    r = avr.run_avr(fw, timeout=600)
    assert not r["passed"] and r["exit_code"] == 1
    assert "MISMATCH u (model) step 0 [0]" in r["output"]


@needs_avr_gcc
def test_double_firmware_refuses_avr_gcc(tmp_path):
    """avr-gcc's double is 32 bits: the double firmware stops at its guard, the float one builds."""
    fw = _generate(tmp_path, "double")
    for mod in ("controller", "shunt", "test_runner"):
        p = subprocess.run([avr.AVR_CC, f"-mmcu={avr.MCU}", "-Os", *WARN, f"-I{fw}", "-c", str(fw / f"{mod}.c"),
                            "-o", str(tmp_path / f"{mod}.o")], capture_output=True, text=True, timeout=300)
        assert p.returncode != 0
        assert "#error" in p.stderr and "double has fewer than 53 mantissa bits" in p.stderr
    flt = _generate(tmp_path, "float")
    for mod in ("controller", "shunt"):
        subprocess.run([avr.AVR_CC, f"-mmcu={avr.MCU}", "-Os", *WARN, f"-I{flt}", "-c", str(flt / f"{mod}.c"),
                        "-o", str(tmp_path / f"f{mod}.o")], check=True, capture_output=True, timeout=300)


def _fake_header(tmp, name, text):
    d = tmp / "fake"
    d.mkdir(exist_ok=True)
    (d / name).write_text(text)
    return d


@pytest.mark.parametrize("numeric_type,header,text,message", [
    ("float", "float.h", "#define FLT_MANT_DIG 11\n#define DBL_MANT_DIG 53\n", "float has fewer than 24 mantissa bits"),
    ("fixed", "stdint.h", "typedef int int32_t;\ntypedef unsigned int uint32_t;\ntypedef unsigned short "
              "uint_least16_t;\n#define INT32_MAX 2147483647\n#define INT32_MIN (-INT32_MAX - 1)\n",
     "no int32_t / int64_t / uint64_t"),
])
def test_narrow_type_guards(tmp_path, numeric_type, header, text, message):
    """A compiler with a too-narrow float, or without 64-bit integers (a stand-in header shadowing
    the system one), stops at the guard with its message."""
    fw = _generate(tmp_path, numeric_type)
    inc = _fake_header(tmp_path, header, text)
    p = subprocess.run(["cc", "-std=c99", f"-I{inc}", f"-I{fw}", "-fsyntax-only", str(fw / "controller.c")],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode != 0 and message in p.stderr, p.stderr


def test_parse_output_strips_simavr_decoration():
    raw = "\x1b[32mcontroller: 400 steps, 1 saturated (model: 1).\n\x1b[0m\x1b[32mavr exit status 0.\n\x1b[0m"
    out = avr.parse_output(raw)
    assert out.splitlines()[:2] == ["controller: 400 steps, 1 saturated (model: 1)", "avr exit status 0"]
    assert avr.EXIT_RE.search(out).group(1) == "0"


def test_avr_errors_are_clear(tmp_path, capsys, monkeypatch):
    with pytest.raises(avr.AVRError, match="not a generated firmware folder"):
        avr.run_avr(tmp_path)
    with pytest.raises(avr.AVRError, match="for fixed-point firmware"):
        avr.run_avr(DUAL / "firmware")
    assert avr.main([str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: avr: ") and "Traceback" not in err
    monkeypatch.setattr(avr.shutil, "which", lambda tool: None)
    assert avr.missing_tools() == list(avr.TOOLS)
    with pytest.raises(avr.AVRError, match="avr-gcc, avr-nm, simavr not installed .*gcc-avr avr-libc simavr"):
        avr.run_avr(DUAL / "firmware-fixed")
