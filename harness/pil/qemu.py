"""Processor-in-the-loop: the generated firmware and its test vectors on an emulated Cortex-M4F.

The firmware folder's ``test_runner.c`` (which replays ``test_vectors.h``, computed by the
Python reference, through the generated modules and compares every output with the
runner's own tolerance) is cross-compiled with ``controller.c`` and ``shunt.c`` for a
Cortex-M4F (``-mcpu=cortex-m4 -mthumb -mfpu=fpv4-sp-d16 -mfloat-abi=hard``, newlib with
semihosting: ``--specs=rdimon.specs -lrdimon``), linked with a small hand-written startup
(``qemu_support/startup.c``: vector table at address 0, a reset handler that enables the FPU
before newlib's ``_start``, fault handlers that stop QEMU with status 1) and a linker script
(``qemu_support/m4_qemu.ld``), and run under::

    qemu-system-arm -M mps2-an386 -semihosting -nographic -monitor none -kernel prog.elf

The runner's printf goes to stdout by semihosting and main's return value becomes QEMU's
exit status, so the verdict on the target is the same comparison with the reference as the
host ``make test`` -- the identical code path, now through the M4's compiler, FPU (float
builds) or software double arithmetic (double builds) and newlib's libm.

Usage::

    from flutterquell.harness.pil.qemu import run_pil
    r = run_pil("DIR/firmware")
    r["passed"], r["summary"]["worst_ratio"], r["footprint"], r["stack_bytes"]

Everything is built in a temporary directory; the firmware folder is only read. The
footprint (``arm-none-eabi-size`` of ``controller.o`` and ``shunt.o``) and the worst-case stack
of each public function's call tree (``-fstack-usage`` frames plus the calls of the object code,
:mod:`harness.pil.stack_depth`) are for the flags of the firmware Makefile's ``cortex-m4`` target
(``-Os -ffunction-sections -fdata-sections``).
"""
from __future__ import annotations

import json
import re
import shutil
import subprocess
import tempfile
import time
from pathlib import Path
from flutterquell.design.errors import AnalysisFailedError

from . import stack_depth

SUPPORT_DIR = Path(__file__).resolve().parent / "qemu_support"
STARTUP = SUPPORT_DIR / "startup.c"
LINKER_SCRIPT = SUPPORT_DIR / "m4_qemu.ld"

ARM_CC = "arm-none-eabi-gcc"
ARM_SIZE = "arm-none-eabi-size"
QEMU = "qemu-system-arm"
ARM_NM = "arm-none-eabi-nm"
ARM_OBJDUMP = "arm-none-eabi-objdump"
QEMU_MACHINE = "mps2-an386"

CPU_FLAGS = ["-mcpu=cortex-m4", "-mthumb", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard"]
MACHINES = {
    "mps2-an386": {"cpu": "Cortex-M4F", "flags": CPU_FLAGS},
    "mps2-an385": {"cpu": "Cortex-M3 (no FPU)", "flags": ["-mcpu=cortex-m3", "-mthumb", "-mfloat-abi=soft"]},
}
"""The emulated boards: MPS2 AN386 (Cortex-M4 with single-precision FPU) and AN385 (Cortex-M3,
no FPU: float and double run in libgcc's software emulation, fixed point in integers)."""
# libgcc's soft-float helpers: an object that references none of them does no floating point
# (decisive on the soft-float Cortex-M3 build, where every float operation becomes a call)
FLOAT_HELPER = re.compile(r"^__aeabi_(c?[df][a-z0-9]+|u?[il]2[df]|ul2[df])$|"
                          r"^__(add|sub|mul|div|neg|cmp|eq|ne|lt|le|gt|ge|unord|fix|fixuns|float|floatun|"
                          r"extend|trunc)[a-z]*(sf|df)[0-9]?$")
OPT_FLAGS = ["-Os", "-ffunction-sections", "-fdata-sections"]
"""As ``ARM_CFLAGS`` of the generated Makefile (``make cortex-m4``)."""
WARN_FLAGS = ["-Wall", "-Wextra", "-Wpedantic", "-Wconversion", "-Wdouble-promotion", "-Werror"]
"""As ``WARN`` of the generated Makefile: the sources must also be warning-free for the M4."""
LINK_FLAGS = ["--specs=rdimon.specs", "-Wl,--gc-sections"]
LINK_LIBS = ["-lm", "-lrdimon"]

MODULES = ("controller", "shunt")
SUMMARY_RE = re.compile(
    r"^(?P<prefix>\S+) \((?P<type>\w+)\): (?P<checks>\d+) checks, (?P<failed>\d+) failed, "
    r"worst \|error\| / tolerance = (?P<worst>\S+)\s*$", re.MULTILINE)


class PILError(AnalysisFailedError):
    """The PIL run could not be made: toolchain or QEMU missing, bad folder, build failure."""


def _run(cmd, cwd, what: str, timeout: float = 300.0, error: type = PILError) -> subprocess.CompletedProcess:
    """Run a tool of a cross build; a missing tool, a time-out or a failure is one ``error`` naming ``what``."""
    try:
        p = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=timeout)
    except FileNotFoundError as e:
        raise error(f"{what}: {cmd[0]} not found ({e})") from None
    except subprocess.TimeoutExpired:
        raise error(f"{what}: timed out after {timeout:g} s: {' '.join(map(str, cmd))}") from None
    if p.returncode != 0:
        msg = (p.stderr or p.stdout).strip()
        raise error(f"{what} failed (exit status {p.returncode}): {' '.join(map(str, cmd))}\n{msg}")
    return p


def _version(tool: str) -> str:
    try:
        p = subprocess.run([tool, "--version"], capture_output=True, text=True, timeout=30)
    except (OSError, subprocess.TimeoutExpired):
        return "unknown"
    lines = (p.stdout or p.stderr).strip().splitlines()
    return lines[0].strip() if lines else "unknown"


def modules_of(man: dict) -> tuple:
    """The law modules of a firmware (``controller``, ``shunt``; a one-law design has one)."""
    from ..build import laws
    return tuple(m for m, keep in zip(MODULES, laws(man)) if keep)


def check_toolchain() -> dict:
    """Paths of the cross compiler, ``size`` and QEMU; :class:`PILError` when one is missing."""
    tools = {}
    for tool, pkg in ((ARM_CC, "gcc-arm-none-eabi"), (ARM_SIZE, "binutils-arm-none-eabi"),
                      (ARM_NM, "binutils-arm-none-eabi"), (ARM_OBJDUMP, "binutils-arm-none-eabi"),
                      (QEMU, "qemu-system-arm")):
        path = shutil.which(tool)
        if path is None:
            raise PILError(f"{tool} is not installed (Debian: apt-get install -y "
                           f"--no-install-recommends {pkg}); PIL needs {ARM_CC}, newlib and {QEMU}")
        tools[tool] = path
    specs = subprocess.run([ARM_CC, *CPU_FLAGS, "-print-file-name=rdimon.specs"],
                           capture_output=True, text=True, timeout=30).stdout.strip()
    if not Path(specs).is_absolute() or not Path(specs).is_file():
        raise PILError("newlib's rdimon.specs was not found by arm-none-eabi-gcc (Debian: "
                       "apt-get install -y --no-install-recommends libnewlib-arm-none-eabi)")
    return tools


def _read_manifest(fw: Path) -> dict:
    man_path = fw / "manifest.json"
    if not man_path.is_file():
        raise PILError(f"{fw} is not a generated firmware folder (no manifest.json)")
    man = json.loads(man_path.read_text())
    missing = [f for f in (*(m + ".c" for m in modules_of(man)), "test_runner.c", "test_vectors.h")
               if not (fw / f).is_file()]
    if missing:
        raise PILError(f"{fw}: missing {', '.join(missing)}")
    return man


def _sizes(objs, cwd) -> dict:
    """``arm-none-eabi-size`` (Berkeley) of object files: {name: {text, data, bss}}."""
    out = _run([ARM_SIZE, *map(str, objs)], cwd, "arm-none-eabi-size").stdout
    res = {}
    for line in out.strip().splitlines()[1:]:
        f = line.split()
        res[Path(f[5]).stem] = {"text": int(f[0]), "data": int(f[1]), "bss": int(f[2])}
    return res


M4F_FLASH_BYTES = 256 * 1024
M4F_RAM_BYTES = 64 * 1024
"""The Cortex-M4F part issue 26 targets: 256 KiB of flash, 64 KiB of RAM (every numeric type must fit)."""


def _sections(objs, cwd) -> dict:
    """``arm-none-eabi-size -A`` of object files: {name: {code, rodata, data, bss}}, bytes by section
    (``.text*`` code, ``.rodata*`` const tables: a scheduled firmware's grid tables are there)."""
    out = _run([ARM_SIZE, "-A", *map(str, objs)], cwd, "arm-none-eabi-size -A").stdout
    res, cur = {}, None
    for line in out.splitlines():
        f = line.split()
        if len(f) == 2 and f[1] == ":" or (len(f) == 1 and f[0].endswith(":")):
            cur = res.setdefault(Path(f[0].rstrip(":")).stem, {"code": 0, "rodata": 0, "data": 0, "bss": 0})
        elif cur is not None and len(f) == 3 and f[1].isdigit():
            for kind, pre in (("code", ".text"), ("rodata", ".rodata"), ("data", ".data"), ("bss", ".bss")):
                if f[0] == pre or f[0].startswith(pre + "."):
                    cur[kind] += int(f[1])
    return res


def _state_bytes(fw: Path, bdir: Path, prefix: str, mods, cpu_flags) -> dict:
    """sizeof the caller-owned state struct of each law module on the target, bytes (one object with
    one instance of each, ``arm-none-eabi-nm -S``): RAM the application adds for the firmware."""
    types = {"controller": f"{prefix}_state", "shunt": f"{prefix}_shunt_state"}
    src = bdir / "fq_pil_state_size.c"
    src.write_text("".join(f'#include "{m}.h"\n' for m in mods)
                   + "".join(f"{types[m]} fq_pil_state_{m};\n" for m in mods))
    obj = bdir / "fq_pil_state_size.o"
    _run([ARM_CC, "-std=c99", *cpu_flags, "-fno-common", f"-I{fw}", "-c", str(src), "-o", str(obj)], bdir,
         "compiling the state-size probe")
    sizes = {}
    for line in _run([ARM_NM, "-S", str(obj)], bdir, "arm-none-eabi-nm").stdout.splitlines():
        f = line.split()
        if len(f) == 4 and f[3].startswith("fq_pil_state_"):
            sizes[f[3][len("fq_pil_state_"):]] = int(f[1], 16)
    return {m: sizes[m] for m in mods}


def m4f_budget(r: dict) -> dict:
    """The firmware's flash and RAM on the M4F part (:data:`M4F_FLASH_BYTES`, :data:`M4F_RAM_BYTES`)
    from a :func:`run_pil` result: flash = code + const tables + initialised data of the law
    objects; RAM = their data + bss, the state structs and the worst-case stacks of both step
    functions (the shunt ISR may pre-empt the controller's)."""
    fp = r["footprint"]
    flash = fp["code"] + fp["rodata"] + fp["data"]
    ram = fp["data"] + fp["bss"] + sum(r["state_bytes"].values()) + sum(r["stack_bytes"].values())
    return {"flash_bytes": flash, "ram_bytes": ram, "flash_limit_bytes": M4F_FLASH_BYTES,
            "ram_limit_bytes": M4F_RAM_BYTES, "fits": flash <= M4F_FLASH_BYTES and ram <= M4F_RAM_BYTES}


def _stack_usage(su_files) -> dict:
    """{function: (bytes, kind)} from GCC's ``.su`` files (:func:`harness.pil.stack_depth.stack_usage`)."""
    return stack_depth.stack_usage(su_files)


def parse_summary(output: str) -> dict | None:
    """The runner's last line ``PREFIX (TYPE): N checks, F failed, worst |error| / tolerance = R``."""
    m = None
    for m in SUMMARY_RE.finditer(output):
        pass
    if m is None:
        return None
    return {"line": m.group(0).strip(), "prefix": m.group("prefix"), "numeric_type": m.group("type"),
            "checks": int(m.group("checks")), "failed": int(m.group("failed")),
            "worst_ratio": float(m.group("worst"))}


def _undefined_symbols(objs, cwd) -> list:
    out = _run([ARM_NM, "-u", *map(str, objs)], cwd, "arm-none-eabi-nm").stdout
    syms = set()
    for line in out.splitlines():
        f = line.split()
        if len(f) == 2 and f[0] == "U":
            syms.add(f[1])
    return sorted(syms)


def run_pil(firmware_dir, timeout: float = 120, keep_dir=None, machine: str = QEMU_MACHINE) -> dict:
    """Cross-compile ``firmware_dir`` with its test runner for the board's CPU and run it in QEMU.

    ``machine``: ``mps2-an386`` (Cortex-M4F, default) or ``mps2-an385`` (Cortex-M3, no FPU).

    Returns a dict with ``passed`` (QEMU exit status 0, the summary line printed and 0 failed
    checks), ``exit_code`` (QEMU's, i.e. main's; None on a time-out), ``timed_out``,
    ``output`` (the runner's stdout), ``stderr``, ``summary`` (parsed summary line or None),
    ``footprint`` ({text, data, bss} summed over controller.o and shunt.o (Berkeley: text
    holds the const tables), ``code`` (``.text*`` sections) and ``rodata`` (``.rodata*``: the
    const tables, a scheduled firmware's grid tables among them), plus ``per_object``),
    ``state_bytes`` ({module: sizeof its state struct on the target}, :func:`m4f_budget`),
    ``stack_bytes`` ({``<prefix>_step``: N, ``<prefix>_shunt_step``: N}: the
    worst case of the whole call tree, :mod:`harness.pil.stack_depth`), ``stack_frame_bytes`` (the
    own frame of every public function), ``stack_call_tree`` ({every public function: {bytes,
    path, external, unbounded}}), ``stack_method``, ``stack_kind`` (GCC's static/dynamic
    qualifier), ``elf_size`` (whole program),
    ``prefix``, ``numeric_type``, ``qemu_version``, ``gcc_version``, ``machine``, ``cpu``,
    ``flags``, ``undefined_symbols`` (what controller.o and shunt.o call),
    ``float_helpers`` (those of them that are soft-float routines) and the timings ``build_s``
    and ``run_s``.

    Builds in a temporary directory (``keep_dir``: build there instead and keep the files).
    Raises :class:`PILError` when the toolchain or QEMU is missing or the build fails.
    """
    fw = Path(firmware_dir).resolve()
    if not fw.is_dir():
        raise PILError(f"{fw} is not a directory")
    man = _read_manifest(fw)
    prefix = man.get("prefix")
    if not prefix:
        raise PILError(f"{fw}/manifest.json has no prefix")
    if machine not in MACHINES:
        raise PILError(f"unknown machine {machine!r}: one of {', '.join(MACHINES)}")
    cpu_flags = MACHINES[machine]["flags"]
    check_toolchain()
    if not STARTUP.is_file() or not LINKER_SCRIPT.is_file():
        raise PILError(f"PIL support files missing under {SUPPORT_DIR}")

    tmp = None
    if keep_dir is None:
        tmp = tempfile.mkdtemp(prefix="fq-pil-")
        bdir = Path(tmp)
    else:
        bdir = Path(keep_dir).resolve()
        bdir.mkdir(parents=True, exist_ok=True)
        if bdir == fw:
            raise PILError("keep_dir must not be the firmware folder")
    try:
        t0 = time.perf_counter()
        mods = modules_of(man)
        elf = _build_program(fw, bdir, machine, mods)
        build_s = time.perf_counter() - t0
        measured = _measure_objects(bdir, elf, prefix, mods)
        measured["state_bytes"] = _state_bytes(fw, bdir, prefix, mods, cpu_flags)
        t1 = time.perf_counter()
        exit_code, timed_out, out, err = _run_qemu(elf, bdir, machine, timeout)
        run_s = time.perf_counter() - t1
        summary = parse_summary(out)
        passed = (exit_code == 0 and summary is not None and summary["failed"] == 0)
        return {
            "passed": bool(passed), "exit_code": exit_code, "timed_out": timed_out,
            "output": out, "stderr": err, "summary": summary, **measured,
            "prefix": prefix, "numeric_type": man.get("numeric_type"),
            "qemu_version": _version(QEMU), "gcc_version": _version(ARM_CC),
            "machine": machine, "cpu": MACHINES[machine]["cpu"], "flags": [*cpu_flags, *OPT_FLAGS],
            "build_s": build_s, "run_s": run_s, "firmware_dir": str(fw),
        }
    finally:
        if tmp is not None:
            shutil.rmtree(tmp, ignore_errors=True)


def _build_program(fw: Path, bdir: Path, machine: str, mods=MODULES) -> Path:
    """Cross-compile the firmware, its test runner and the startup code in ``bdir``; the ELF."""
    cpu_flags = MACHINES[machine]["flags"]
    cflags = ["-std=c99", *cpu_flags, *OPT_FLAGS, *WARN_FLAGS, f"-I{fw}"]
    objs = []
    for mod in (*mods, "test_runner"):
        obj = bdir / f"{mod}.o"
        # -fstack-usage writes <obj stem>.su next to the object (GCC >= 10: -dumpbase)
        _run([ARM_CC, *cflags, "-fstack-usage", "-c", str(fw / f"{mod}.c"), "-o", str(obj)],
             bdir, f"compiling {mod}.c for the {MACHINES[machine]['cpu']}")
        objs.append(obj)
    startup = bdir / "startup.o"
    _run([ARM_CC, "-std=c99", *cpu_flags, *OPT_FLAGS, "-Wall", "-Wextra", "-c", str(STARTUP),
          "-o", str(startup)], bdir, "compiling the PIL startup")
    elf = bdir / "prog.elf"
    _run([ARM_CC, *cpu_flags, *LINK_FLAGS, "-T", str(LINKER_SCRIPT), f"-Wl,-Map={bdir / 'prog.map'}",
          "-o", str(elf), str(startup), *map(str, objs), *LINK_LIBS], bdir, "linking the PIL program")
    return elf


def _measure_objects(bdir: Path, elf: Path, prefix: str, mods=MODULES) -> dict:
    """Footprint, worst-case stack of the step functions and library calls of the built objects (``mods``)."""
    per_object = _sizes([bdir / f"{m}.o" for m in mods], bdir)
    for m, sec in _sections([bdir / f"{m}.o" for m in mods], bdir).items():
        per_object[m].update(code=sec["code"], rodata=sec["rodata"])
    footprint = {k: sum(per_object[m][k] for m in mods) for k in ("text", "code", "rodata", "data", "bss")}
    undefined = _undefined_symbols([bdir / f"{m}.o" for m in mods], bdir)
    su = _stack_usage([bdir / f"{m}.su" for m in mods])
    try:
        tree = stack_depth.call_tree_stacks(ARM_OBJDUMP, ARM_NM, [(f"{m}.o", f"{m}.su") for m in mods], bdir)
    except RuntimeError as e:
        raise PILError(f"call graph of the firmware objects: {e}") from None
    stack_bytes, stack_kind = {}, {}
    steps = {"controller": f"{prefix}_step", "shunt": f"{prefix}_shunt_step"}
    for fn in (steps[m] for m in mods):
        if fn not in su or fn not in tree:
            raise PILError(f"no -fstack-usage entry for {fn} (is the prefix {prefix!r} right?)")
        stack_kind[fn] = su[fn][1]
        stack_bytes[fn] = tree[fn]["bytes"]
    stack_frame = {fn: su[fn][0] for fn in tree if fn in su}
    return {"footprint": {**footprint, "per_object": per_object}, "elf_size": _sizes([elf], bdir)["prog"],
            "stack_bytes": stack_bytes, "stack_frame_bytes": stack_frame, "stack_kind": stack_kind,
            "stack_call_tree": tree, "stack_method": stack_depth.METHOD, "undefined_symbols": undefined,
            "float_helpers": [u for u in undefined if FLOAT_HELPER.match(u)]}


def _run_qemu(elf: Path, bdir: Path, machine: str, timeout: float) -> tuple:
    """Run the ELF under QEMU with semihosting: (exit code or None, timed out, stdout, stderr)."""
    cmd = [QEMU, "-M", machine, "-semihosting", "-nographic", "-monitor", "none", "-kernel", str(elf)]
    try:
        p = subprocess.run(cmd, cwd=bdir, capture_output=True, text=True, timeout=timeout,
                           stdin=subprocess.DEVNULL)
        return p.returncode, False, p.stdout, p.stderr
    except subprocess.TimeoutExpired as e:
        out = e.stdout.decode(errors="replace") if isinstance(e.stdout, bytes) else (e.stdout or "")
        err = e.stderr.decode(errors="replace") if isinstance(e.stderr, bytes) else (e.stderr or "")
        return None, True, out, err + f"\nPIL: QEMU timed out after {timeout:g} s"


def default_machines(numeric_type) -> list:
    """Boards a firmware type is run on by default: fixed point on both (it is meant for FPU-less
    cores), floating point on the Cortex-M4F."""
    return ["mps2-an386", "mps2-an385"] if numeric_type == "fixed" else ["mps2-an386"]


def main_pil(design_dir, machines=None) -> int:
    """CLI hook of ``flutterquell pil DIR [--machine NAME]`` (DIR holds ``firmware/``; a firmware
    folder works too).

    Prints, per board, the verdict, the runner's summary line, the footprint and the stack
    usage. Default boards: :func:`default_machines`. Returns 0 when every run passes, 1 when
    one fails, 2 on an error (no toolchain, no QEMU, build failure, not a firmware folder).
    """
    base = Path(design_dir)
    fw = base / "firmware" if (base / "firmware" / "manifest.json").is_file() else base
    try:
        man = _read_manifest(fw.resolve())
    except PILError as e:
        print(f"pil: error: {e}")
        return 2
    status = 0
    for machine in machines or default_machines(man.get("numeric_type")):
        rc = _main_one(fw, machine)
        if rc == 2:
            return 2
        status = max(status, rc)
    return status


def _main_one(fw: Path, machine: str) -> int:
    try:
        r = run_pil(fw, machine=machine)
    except PILError as e:
        print(f"pil: error: {e}")
        return 2
    except OSError as e:
        print(f"pil: error: {e}")
        return 2
    verdict = "PASS" if r["passed"] else "FAIL"
    print(f"pil {fw}: {verdict} on {r['machine']} ({r['cpu']}, {' '.join(r['flags'])}), "
          f"QEMU exit status {r['exit_code'] if not r['timed_out'] else 'timeout'}")
    if r["summary"] is not None:
        print(f"  {r['summary']['line']}")
    else:
        print("  no summary line from the test runner; its output:")
        for line in (r["output"] + r["stderr"]).strip().splitlines()[-20:]:
            print(f"    {line}")
    if not r["passed"] and r["summary"] is not None:
        for line in r["output"].splitlines():
            if line.startswith(("MISMATCH", "FAIL")):
                print(f"    {line}")
    fp = r["footprint"]
    parts = ", ".join(f"{m}.o {v['text']}/{v['data']}/{v['bss']}" for m, v in fp["per_object"].items())
    print(f"  footprint (text/data/bss bytes): {fp['text']}/{fp['data']}/{fp['bss']} ({parts})")
    b = m4f_budget(r)
    print(f"  code {fp['code']} B, const tables {fp['rodata']} B; state {sum(r['state_bytes'].values())} B; "
          f"on the M4F part: flash {b['flash_bytes']} of {b['flash_limit_bytes']} B, RAM {b['ram_bytes']} of "
          f"{b['ram_limit_bytes']} B ({'fits' if b['fits'] else 'does NOT fit'})")
    print("  stack, worst case of the call tree: " + ", ".join(
        f"{fn} {n} B (own frame {r['stack_frame_bytes'][fn]} B, {r['stack_kind'][fn]})"
        for fn, n in r["stack_bytes"].items()))
    print("  calls: " + (", ".join(r["undefined_symbols"]) or "none")
          + (f" (soft-float: {', '.join(r['float_helpers'])})" if r["float_helpers"] else " (no floating point)"))
    print(f"  {r['gcc_version']}; {r['qemu_version']}; build {r['build_s']:.1f} s, run {r['run_s']:.2f} s")
    return 0 if r["passed"] else 1
