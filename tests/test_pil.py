"""Processor-in-the-loop: the generated firmware's test vectors on an emulated Cortex-M4F (QEMU).

Marker ``pil`` (``pytest -m pil`` runs only these). The tests that build and run need
arm-none-eabi-gcc (+ newlib) and qemu-system-arm and skip with the reason otherwise; each
PIL run takes about a second.
"""
from __future__ import annotations

import re
import shutil
from pathlib import Path

import pytest
from flutterquell.harness.pil import qemu as pil
from flutterquell.harness.pil.qemu import PILError, main_pil, parse_summary, run_pil

pytestmark = pytest.mark.pil

REPO = Path(__file__).resolve().parents[1]
DESIGN = REPO / "firmware_c" / "generated" / "paper-dual"
FIRMWARE = DESIGN / "firmware"

_missing = [t for t in (pil.ARM_CC, pil.ARM_SIZE, pil.QEMU) if shutil.which(t) is None]
needs_pil = pytest.mark.skipif(
    bool(_missing),
    reason=f"PIL needs {', '.join(_missing)} (Debian: apt-get install -y --no-install-recommends "
           "gcc-arm-none-eabi libnewlib-arm-none-eabi qemu-system-arm)")


def _check_run(r, numeric_type):
    P = "fq_paper_dual_" + {"double": "d", "float": "f", "fixed": "q"}[numeric_type]
    print(r["summary"]["line"] if r["summary"] else r["output"] + r["stderr"])
    print("footprint", r["footprint"], "stack", r["stack_bytes"],
          f"build {r['build_s']:.2f} s run {r['run_s']:.2f} s")
    assert r["exit_code"] == 0, r["output"] + r["stderr"]
    assert r["passed"] and not r["timed_out"]
    s = r["summary"]
    assert s is not None and s["failed"] == 0 and s["checks"] > 0
    assert s["numeric_type"] == numeric_type and s["prefix"] == r["prefix"] == P
    assert 0.0 <= s["worst_ratio"] < 1.0
    fp = r["footprint"]
    assert fp["text"] > 0 and fp["data"] >= 0 and fp["bss"] >= 0
    for m in ("controller", "shunt"):
        assert fp["per_object"][m]["text"] > 0
    assert set(r["stack_bytes"]) == {f"{P}_step", f"{P}_shunt_step"}
    # the whole call tree: step calls output and update, so its worst case exceeds its own frame
    tree = r["stack_call_tree"][f"{P}_step"]
    assert tree["path"][:2] in ([f"{P}_step", f"{P}_update"], [f"{P}_step", f"{P}_output"])
    assert r["stack_bytes"][f"{P}_step"] > r["stack_frame_bytes"][f"{P}_step"]
    assert r["stack_bytes"][f"{P}_step"] >= r["stack_call_tree"][tree["path"][1]]["bytes"]
    assert all(n > 0 for n in r["stack_bytes"].values())
    assert r["stack_kind"][f"{P}_step"] == "static"      # bounded: no VLA / alloca
    assert r["qemu_version"].startswith("QEMU") and "arm-none-eabi-gcc" in r["gcc_version"]


@needs_pil
def test_pil_paper_dual_double_passes_on_cortex_m4f():
    before = sorted(p.name for p in FIRMWARE.iterdir())
    r = run_pil(FIRMWARE, timeout=60)
    _check_run(r, "double")
    assert sorted(p.name for p in FIRMWARE.iterdir()) == before       # built elsewhere


@needs_pil
def test_pil_paper_dual_float_passes_on_cortex_m4f(tmp_path):
    from flutterquell.codegen.generate import generate
    fw = generate(DESIGN, "float", out_dir=tmp_path / "firmware")
    r = run_pil(fw, timeout=60)
    _check_run(r, "float")
    # single precision on the FPU: smaller code and stack than the software-emulated double build;
    # the code alone (.text): the gain-scheduled law's const grid tables are in .rodata
    fp = r["footprint"]
    assert fp["code"] < 9000
    # exact: integer byte counts; Berkeley text is .text + .rodata (the objects have no other sections)
    assert fp["text"] == fp["code"] + fp["rodata"]
    _check_tables(r, fw)


def _check_tables(r, fw):
    """The const tables of a scheduled firmware on the target against the one estimator
    (design/footprint.py): controller.o's .rodata holds the manifest's grid_table_bytes plus the
    fixed-gain law's few constants (the hash and version strings, 92 B, and the fixed-point row
    scalings), and code + the rest fit its CODE_ALLOWANCE_BYTES; the state holds one point's set."""
    import json

    from flutterquell.design import footprint
    man = json.loads((Path(fw) / "manifest.json").read_text())
    grid = man["schedule"]["grid_table_bytes"]
    fp = r["footprint"]
    assert grid <= fp["per_object"]["controller"]["rodata"] <= grid + 1024
    assert fp["code"] + fp["rodata"] - grid <= footprint.CODE_ALLOWANCE_BYTES
    n_points = man["schedule"]["lambda"]["n"] * man["schedule"]["temperature_K"]["n"]
    assert r["state_bytes"]["controller"] >= grid // n_points      # the working tables: one grid point's


@needs_pil
@pytest.mark.parametrize("case", ["paper-single", "paper-dual"])
@pytest.mark.parametrize("folder", ["firmware", "firmware-float", "firmware-fixed"])
def test_scheduled_builtins_fit_the_m4f_part(case, folder):
    """Issue 26's target: the committed (gain-scheduled) firmware of paper-single and paper-dual
    passes PIL on the Cortex-M4F in all three types and fits 256 KiB of flash (code + const
    tables) and 64 KiB of RAM (state structs + both steps' worst-case stacks + static data)."""
    fw = REPO / "firmware_c" / "generated" / case / folder
    r = run_pil(fw, timeout=120)
    b = pil.m4f_budget(r)
    print(case, folder, r["summary"]["line"], r["footprint"], r["state_bytes"], r["stack_bytes"], b)
    assert r["passed"], r["output"] + r["stderr"]
    assert b["flash_bytes"] <= pil.M4F_FLASH_BYTES == 262144 and b["ram_bytes"] <= pil.M4F_RAM_BYTES == 65536
    assert b["fits"]
    _check_tables(r, fw)


@needs_pil
def test_pil_detects_a_wrong_reference_value(tmp_path):
    """A test vector off by 1e-6 relative must fail on the target (exit status 1)."""
    fw = tmp_path / "firmware"
    shutil.copytree(FIRMWARE, fw)
    tv = (fw / "test_vectors.h").read_text()
    start = tv.index("tv_u[TV_STEPS]")
    m = re.compile(r"\{ ([-+0-9.e]+),").search(tv, start)
    bad = float(m.group(1)) * (1.0 + 1e-6)
    (fw / "test_vectors.h").write_text(tv[:m.start(1)] + repr(bad) + tv[m.end(1):])
    r = run_pil(fw, timeout=60)
    assert not r["passed"] and r["exit_code"] == 1
    assert r["summary"]["failed"] >= 1 and "MISMATCH u step 0 [0]" in r["output"]
    assert main_pil(tmp_path) == 1


@needs_pil
def test_main_pil_reports_pass_and_footprint(capsys):
    assert main_pil(DESIGN) == 0
    out = capsys.readouterr().out
    assert "PASS" in out and re.search(r"\b\d{4,} checks, 0 failed", out)   # the adversarial vectors on target
    assert "footprint" in out and "fq_paper_dual_d_step" in out


def test_pil_errors_are_clear(tmp_path, monkeypatch):
    with pytest.raises(PILError, match="not a generated firmware folder"):
        run_pil(tmp_path)
    assert main_pil(tmp_path) == 2
    monkeypatch.setattr(pil.shutil, "which", lambda tool: None)
    with pytest.raises(PILError, match="arm-none-eabi-gcc is not installed"):
        run_pil(FIRMWARE)
    assert main_pil(DESIGN) == 2


def test_parse_summary():
    out = ("controller: 400 steps, 115 saturated (reference: 115)\n"
           "fq_x (float): 12 checks, 3 failed, worst |error| / tolerance = 2.5e+03\n")
    s = parse_summary(out)
    assert s == {"line": "fq_x (float): 12 checks, 3 failed, worst |error| / tolerance = 2.5e+03",
                 "prefix": "fq_x", "numeric_type": "float", "checks": 12, "failed": 3,
                 "worst_ratio": 2500.0}
    assert parse_summary("PIL: CPU fault\n") is None


FIXED = DESIGN / "firmware-fixed"


@needs_pil
@pytest.mark.parametrize("machine", ["mps2-an386", "mps2-an385"])
def test_pil_fixed_point_passes_on_cortex_m4f_and_m3(machine):
    """Integer-only firmware: bit-exact with the model and within the bound, on both cores."""
    r = run_pil(FIXED, timeout=60, machine=machine)
    _check_run(r, "fixed")
    assert r["machine"] == machine
    assert r["summary"]["checks"] > 6000
    # no floating point at all: on the soft-float Cortex-M3 every float operation would be a
    # libgcc call (__aeabi_dadd, __aeabi_fmul, ...); the fixed build calls none
    assert r["float_helpers"] == []
    assert r["footprint"]["data"] == 0 and r["footprint"]["bss"] == 0


@needs_pil
def test_soft_float_check_sees_the_double_build_on_cortex_m3():
    """The check above can fail: the double firmware on the M3 calls libgcc's soft double."""
    r = run_pil(FIRMWARE, timeout=60, machine="mps2-an385")
    _check_run(r, "double")
    assert "__aeabi_dmul" in r["float_helpers"] and "__aeabi_dadd" in r["float_helpers"]


@needs_pil
def test_main_pil_runs_fixed_point_on_both_boards(capsys, tmp_path):
    fw = tmp_path / "firmware"
    shutil.copytree(FIXED, fw)
    assert main_pil(tmp_path) == 0
    out = capsys.readouterr().out
    assert out.count("PASS") == 2 and "mps2-an385" in out and "mps2-an386" in out
    assert "(no floating point)" in out


def test_unknown_machine_is_an_error():
    with pytest.raises(PILError, match="unknown machine"):
        run_pil(FIRMWARE, machine="mps2-an999")


@pytest.mark.slow                 # 26-35 s: a full QEMU trace of the float firmware
@needs_pil
def test_target_instructions_per_step_fit_the_sample_periods(tmp_path):
    """Instructions per step on the Cortex-M4F from the QEMU execution trace: at least one per
    multiply-add (they are all executed) and, at 168 MHz and one cycle per instruction, the
    controller step fits its 100 us period and the shunt step its 50 us period."""
    from flutterquell.codegen.generate import generate
    from flutterquell.harness.pil.target_instructions import measure_target
    fw = generate(FIRMWARE.parent, "float", out_dir=tmp_path / "fw")
    r = measure_target(fw)
    mac = __import__("json").loads((fw / "manifest.json").read_text())["multiply_adds"]
    c, s = r["controller"], r["shunt"]
    print(r)
    from flutterquell.harness.pil.target_instructions import TRACE_STEPS
    assert c["calls"] == TRACE_STEPS and s["calls"] == TRACE_STEPS and not r["lower_bound"]
    assert mac["controller_step"] <= c["instructions_per_step"] <= 20 * mac["controller_step"]
    assert mac["shunt_step"] <= s["instructions_per_step"] <= 100 * mac["shunt_step"]
    assert c["us_at_clock"] < 100.0 and s["us_at_clock"] < 50.0
    # a scheduled law given new inputs before every step blends its tables in every update: at
    # least one instruction per multiply-add of the load (4 per working-table entry) more
    if "controller_schedule_load" in mac:
        w = measure_target(fw, load_every_step=True)["controller"]
        assert w["instructions_per_step"] - c["instructions_per_step"] >= mac["controller_schedule_load"]


@needs_pil
def test_interrupt_example_runs_under_qemu_with_systick(tmp_path):
    """firmware_c/examples/cortex_m4_isr.c built with FQ_EXAMPLE_QEMU: SysTick at 10 kHz runs the
    controller ISR (output -> DAC -> operating point -> update) on the test vectors of the committed
    paper-dual fixed firmware (gain-scheduled): the "air-data computer" sends the vectors' operating
    point before the first sample and every 100 samples, init and the ISR hand it to set_schedule (1 + 4
    times), and every
    command, voltage and fault word matches the vectors bit for bit (the vectors run at that point:
    without it the robust set's commands differ), inside the grid (schedule status 0)."""
    import subprocess
    fw = DESIGN / "firmware-fixed"
    ex = REPO / "firmware_c" / "examples" / "cortex_m4_isr.c"
    flags = ["-std=c99", *pil.CPU_FLAGS, *pil.OPT_FLAGS, f"-I{fw}"]
    objs = []
    for src, extra in ((ex, ["-DFQ_EXAMPLE_QEMU", *pil.WARN_FLAGS]), (fw / "controller.c", []),
                       (fw / "shunt.c", []), (pil.STARTUP, [])):
        o = tmp_path / (src.stem + ".o")
        subprocess.run([pil.ARM_CC, *flags, *extra, "-c", str(src), "-o", str(o)], check=True)
        objs.append(str(o))
    elf = tmp_path / "isr.elf"
    subprocess.run([pil.ARM_CC, *pil.CPU_FLAGS, *pil.LINK_FLAGS, "-T", str(pil.LINKER_SCRIPT), "-o", str(elf),
                    *objs, *pil.LINK_LIBS], check=True)
    r = subprocess.run([pil.QEMU, "-M", "mps2-an386", "-semihosting", "-nographic", "-monitor", "none",
                        "-kernel", str(elf)], capture_output=True, text=True, timeout=60, stdin=subprocess.DEVNULL)
    print(r.stdout)
    assert r.returncode == 0, r.stdout + r.stderr
    assert ("400 samples by SysTick, 0 mismatches, 0 overruns, 5 operating points taken, schedule status 0"
            in r.stdout), r.stdout
