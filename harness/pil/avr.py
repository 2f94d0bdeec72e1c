"""The fixed-point firmware's test vectors on a 16-bit-``int`` target: an ATmega2560 under simavr.

The firmware folder's ``test_runner.c`` (bit-for-bit comparison with the integer model of
``codegen/fixed_point.py``, and the bound against the double reference) is built with
``avr-gcc -std=c99 -O2 -mmcu=atmega2560`` and the firmware's warning flags, and run in
``simavr -m atmega2560 -f 16000000``. On this target ``int`` is 16 bits, ``long`` 32 and
``double`` 32, so an integer promotion or shift that silently relies on a 32-bit ``int`` shows
as a mismatch. ``CHAR_BIT`` is 8 (no free toolchain has a 16-bit ``char``).

The 400-step vector set does not fit the 8 KiB of RAM (about 30 KiB of tables), so the tables
stay in flash: ``avr_support/fq_tv_progmem.h`` is force-included before ``test_runner.c`` and
defines the generated header's hooks ``FQ_TV_STORAGE`` (``PROGMEM``), ``FQ_TV_I32`` and
``FQ_TV_U16`` (``pgm_read_dword`` / ``pgm_read_word``). ``avr_support/avr_main.c`` routes
stdout to USART0 (simavr prints each line on its standard error), prints the runner's return
value as ``avr exit status N`` and ends the simulation by sleeping with interrupts off.

Usage: ``run_avr("DIR/firmware-fixed")`` or ``python -m flutterquell.harness.pil.avr DIR``.
"""
from __future__ import annotations

import json
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from flutterquell.design.errors import AnalysisFailedError

from .qemu import _run as pil_run
from .qemu import parse_summary

SUPPORT_DIR = Path(__file__).resolve().parent / "avr_support"
TV_HEADER = SUPPORT_DIR / "fq_tv_progmem.h"
MAIN = SUPPORT_DIR / "avr_main.c"

AVR_CC, AVR_NM, SIMAVR = "avr-gcc", "avr-nm", "simavr"
TOOLS = {AVR_CC: "gcc-avr", AVR_NM: "binutils-avr", SIMAVR: "simavr"}
MCU = "atmega2560"
F_CPU_HZ = 16_000_000
RAM_BYTES = 8192
"""ATmega2560 internal SRAM (bytes): static data + stack must fit."""
LPM_LIMIT = 0x10000
"""pgm_read_* reach the first 64 KiB of flash only."""
RAM_ORIGIN = 0x800000
"""avr-gcc's ELF address of data memory (0x800000 + SRAM address)."""
# -O2, not -Os: avr-gcc 5.4 at -Os misjudges a branch length in the fixed-point output function
# ("relocation truncated to fit: R_AVR_7_PCREL", a BRxx 65 words back); -O2 emits no such branch.
CFLAGS = ["-std=c99", "-O2", f"-mmcu={MCU}", "-Wall", "-Wextra", "-Wpedantic", "-Wconversion",
          "-Wdouble-promotion", "-Werror"]
LINK = [f"-mmcu={MCU}", "-Wl,--gc-sections", "-Wl,-u,vfprintf"]
LIBS = ["-lprintf_flt", "-lm"]          # printf's %g (the runner's worst ratio)
EXIT_RE = re.compile(r"^avr exit status (-?\d+)\s*$", re.MULTILINE)
STACK_RE = re.compile(r"^avr stack (\d+) bytes\s*$", re.MULTILINE)
ANSI_RE = re.compile(r"\x1b\[[0-9;]*m")


class AVRError(AnalysisFailedError):
    """The AVR run could not be made: tools missing, not a fixed-point firmware, build failure."""


def missing_tools() -> list[str]:
    """The tools of :data:`TOOLS` not on PATH, and ``avr-libc`` when avr-gcc finds no libc."""
    miss = [t for t in TOOLS if shutil.which(t) is None]
    if AVR_CC not in miss:
        p = subprocess.run([AVR_CC, f"-mmcu={MCU}", "-print-file-name=libc.a"], capture_output=True, text=True,
                           timeout=30)
        if not Path(p.stdout.strip()).is_absolute():
            miss.append("avr-libc")
    return miss


def _run(cmd, cwd, what: str, timeout: float = 300.0) -> subprocess.CompletedProcess:
    """:func:`harness.pil.qemu._run` (the one runner of cross-build tools), failing as :class:`AVRError`."""
    return pil_run(cmd, cwd, what, timeout, error=AVRError)


def build(fw: Path, bdir: Path) -> Path:
    """Compile the firmware, its runner (tables in flash) and the start-up in ``bdir``; the ELF."""
    grid = _manifest_schedule(fw).get("grid_table_bytes")
    if isinstance(grid, int) and grid > RAM_BYTES:   # before avr-gcc refuses an array over 32 KiB
        raise AVRError(_ram_message(fw, grid, at_least=True))
    objs = []
    for mod, extra in (("controller", []), ("shunt", []),
                       ("test_runner", ["-include", str(TV_HEADER), "-Dmain=fq_avr_runner_main"])):
        obj = bdir / f"{mod}.o"
        _run([AVR_CC, *CFLAGS, f"-I{fw}", *extra, "-c", str(fw / f"{mod}.c"), "-o", str(obj)], bdir,
             f"compiling {mod}.c for the {MCU}")
        objs.append(obj)
    static = static_data_bytes(objs[:2], bdir)
    if static > RAM_BYTES:
        raise AVRError(_ram_message(fw, static))
    start = bdir / "avr_main.o"
    _run([AVR_CC, *CFLAGS, "-c", str(MAIN), "-o", str(start)], bdir, "compiling the AVR start-up")
    elf = bdir / "prog.elf"
    try:
        _run([AVR_CC, *LINK, "-o", str(elf), str(start), *map(str, objs), *LIBS], bdir, "linking the AVR program")
    except AVRError as e:
        if "not within region `data'" in str(e):        # with the runner's own data and libc's
            raise AVRError(_ram_message(fw, static) + " (with the test runner's and libc's data)") from None
        raise
    return elf


DATA_SYMBOLS = frozenset("bBdDrR")
"""``avr-nm`` symbol types of static data: on the AVR all of them (``const`` tables included, the
``.rodata`` of avr-gcc's linker script is in ``.data``) are copied to RAM at start-up."""


def static_data_bytes(objs, bdir: Path) -> int:
    """Bytes of the named static data (tables, ``const`` or not, and state) of object files ``objs``:
    the RAM they take on the AVR (``avr-nm -S``)."""
    total = 0
    for line in _run([AVR_NM, "-S", *map(str, objs)], bdir, "avr-nm").stdout.splitlines():
        f = line.split()
        if len(f) == 4 and f[2] in DATA_SYMBOLS:
            total += int(f[1], 16)
    return total


def _manifest_schedule(fw: Path) -> dict:
    """The ``schedule`` block of ``fw``'s manifest.json ({} for a single-point law or no manifest)."""
    try:
        return json.loads((fw / "manifest.json").read_text()).get("schedule") or {}
    except (OSError, ValueError):
        return {}


def _ram_message(fw: Path, static: int, at_least: bool = False) -> str:
    """The one error of a firmware whose tables cannot be in the part's RAM, with the numbers
    (``at_least``: ``static`` is the manifest's grid tables alone, known before compiling)."""
    sched = _manifest_schedule(fw)
    grid = (f", {sched['grid_table_bytes']} B of them the gain schedule's const grid tables "
            f"(manifest.json schedule.grid_table_bytes)") if "grid_table_bytes" in sched else ""
    return (f"{fw}: the firmware's tables do not fit the {MCU}'s RAM: controller.o and shunt.o hold "
            f"{'at least ' if at_least else ''}{static} B of static data{grid}, against {RAM_BYTES} B of RAM "
            "(avr-gcc copies const data to RAM; "
            "the C99 firmware has no PROGMEM); the AVR check needs a smaller law: the single-point law "
            "([envelope] schedule = \"none\") or a smaller grid or model")


def memory(elf: Path, bdir: Path) -> dict:
    """Flash and RAM use of the program and where the vector tables lie (``avr-nm -S``)."""
    syms, tables = {}, []
    for line in _run([AVR_NM, "-S", str(elf)], bdir, "avr-nm").stdout.splitlines():
        f = line.split()
        if len(f) == 4 and f[3].startswith("tv_"):
            tables.append((int(f[0], 16), int(f[1], 16), f[3]))
        elif len(f) in (3, 4):
            syms[f[-1]] = int(f[0], 16)
    data = syms["__data_end"] - syms["__data_start"]
    bss = syms["__bss_end"] - syms["__bss_start"]
    return {"flash_bytes": syms["__data_load_end"], "ram_static_bytes": data + bss, "data": data, "bss": bss,
            "tables": len(tables), "tables_in_ram": [n for a, _, n in tables if a >= RAM_ORIGIN],
            "tables_end": max((a + n for a, n, _ in tables if a < RAM_ORIGIN), default=0),
            "tables_bytes": sum(n for _, n, _ in tables)}


def parse_output(stderr: str) -> str:
    """The UART text out of simavr's standard error: colour codes dropped, and the '.' simavr
    writes in place of each newline removed."""
    lines = []
    for line in ANSI_RE.sub("", stderr).splitlines():
        lines.append(line[:-1] if line.endswith(".") else line)
    return "\n".join(lines)


def run_avr(firmware_dir, timeout: float = 300.0, keep_dir=None) -> dict:
    """Build ``firmware_dir`` (a fixed-point firmware) for the ATmega2560 and run it in simavr.

    Returns ``passed`` (exit status 0 printed, the summary line with 0 failed checks and
    ``fits``: tables in flash below 64 KiB, static data + measured peak stack ``stack_bytes``
    within the 8 KiB of RAM), ``exit_code`` (the runner's, None when not
    printed), ``timed_out``, ``output`` (the UART text), ``summary`` (:func:`pil.parse_summary`),
    the memory figures of :func:`memory`, ``run_s`` and ``build_s`` (s) and the tool versions.
    Raises :class:`AVRError` when a tool is missing, the folder is not a fixed-point firmware or
    the build fails.
    """
    fw = Path(firmware_dir).resolve()
    man_path = fw / "manifest.json"
    if not man_path.is_file():
        raise AVRError(f"{fw} is not a generated firmware folder (no manifest.json)")
    man = json.loads(man_path.read_text())
    if man.get("numeric_type") != "fixed":
        raise AVRError(f"{fw}: the AVR run is for fixed-point firmware (this one is {man.get('numeric_type')!r}; "
                       "double needs 53 mantissa bits, avr-gcc's double has 24)")
    miss = missing_tools()
    if miss:
        raise AVRError(f"{', '.join(miss)} not installed (Debian: apt-get install -y --no-install-recommends "
                       "gcc-avr avr-libc simavr)")
    tmp = tempfile.mkdtemp(prefix="fq-avr-") if keep_dir is None else None
    bdir = Path(tmp) if tmp else Path(keep_dir).resolve()
    bdir.mkdir(parents=True, exist_ok=True)
    try:
        t0 = time.perf_counter()
        elf = build(fw, bdir)
        build_s = time.perf_counter() - t0
        mem = memory(elf, bdir)
        t1 = time.perf_counter()
        code, timed_out, out = _simulate(elf, bdir, timeout)
        summary = parse_summary(out)
        m = STACK_RE.search(out)
        stack = int(m.group(1)) if m else None
        fits = (not mem["tables_in_ram"] and mem["tables_end"] <= LPM_LIMIT and stack is not None
                and mem["ram_static_bytes"] + stack <= RAM_BYTES)
        return {"passed": bool(code == 0 and summary is not None and summary["failed"] == 0 and fits),
                "exit_code": code, "timed_out": timed_out, "output": out, "summary": summary, **mem,
                "stack_bytes": stack, "fits": bool(fits),
                "mcu": MCU, "f_cpu_hz": F_CPU_HZ, "flags": CFLAGS, "prefix": man.get("prefix"),
                "build_s": build_s, "run_s": time.perf_counter() - t1, "gcc_version": _version(AVR_CC)}
    finally:
        if tmp:
            shutil.rmtree(tmp, ignore_errors=True)


def _simulate(elf: Path, bdir: Path, timeout: float) -> tuple:
    """simavr on the ELF: (the printed exit status or None, timed out, UART text)."""
    cmd = [SIMAVR, "-m", MCU, "-f", str(F_CPU_HZ), str(elf)]
    try:
        p = subprocess.run(cmd, cwd=bdir, capture_output=True, text=True, timeout=timeout,
                           stdin=subprocess.DEVNULL)
        err, timed_out = p.stderr, False
    except subprocess.TimeoutExpired as e:
        err = e.stderr.decode(errors="replace") if isinstance(e.stderr, bytes) else (e.stderr or "")
        timed_out = True
    out = parse_output(err)
    m = None
    for m in EXIT_RE.finditer(out):
        pass
    return (int(m.group(1)) if m else None), timed_out, out


def _version(tool: str) -> str:
    try:
        p = subprocess.run([tool, "--version"], capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired):
        return "unknown"
    lines = (p.stdout or p.stderr).strip().splitlines()
    return lines[0].strip() if lines else "unknown"


def main(argv=None) -> int:
    """``python -m flutterquell.harness.pil.avr DIR`` (DIR: a fixed firmware, or a design folder with
    ``firmware-fixed/`` or ``firmware/``): 0 pass, 1 fail, 2 error."""
    args = sys.argv[1:] if argv is None else argv
    if len(args) != 1:
        print("usage: python -m flutterquell.harness.pil.avr DIR", file=sys.stderr)
        return 2
    base = Path(args[0])
    fw = next((d for d in (base / "firmware-fixed", base / "firmware") if (d / "manifest.json").is_file()), base)
    try:
        r = run_avr(fw)
    except AVRError as e:
        print(f"error: avr: {e}", file=sys.stderr)
        return 2
    print(f"avr {fw}: {'PASS' if r['passed'] else 'FAIL'} on the {MCU} (simavr, {F_CPU_HZ / 1e6:g} MHz), "
          f"exit status {r['exit_code']}")
    print("  " + (r["summary"]["line"] if r["summary"] else "no summary line"))
    print(f"  flash {r['flash_bytes']} B (vector tables {r['tables_bytes']} B, ending at 0x{r['tables_end']:x}), "
          f"RAM {r['ram_static_bytes']} B static + {r['stack_bytes']} B peak stack of {RAM_BYTES} B")
    print(f"  {r['gcc_version']}; build {r['build_s']:.1f} s, run {r['run_s']:.1f} s")
    return 0 if r["passed"] else 1


if __name__ == "__main__":
    raise SystemExit(main())
