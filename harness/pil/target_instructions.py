"""Instructions per controller and shunt step on the Cortex-M4F target (QEMU, no plugin).

Debian's QEMU 7.2 ships no TCG plugins (no ``libinsn.so``), so the count comes from QEMU's
execution trace: the bench program of :mod:`harness.pil.instructions` (``P_step`` on every valid
test-vector sample, then ``P_shunt_step`` likewise) is cross-compiled with the PIL startup and
flags (:mod:`harness.pil.qemu`: ``-Os``, Cortex-M4F hard-float), and run under
``qemu-system-arm -M mps2-an386 -singlestep -d exec,nochain``: one translation block per
instruction, one trace line per executed instruction. Every executed address inside the
code of ``controller.o`` (``shunt.o``), located from the link map, counts for the controller
(shunt), and so does every instruction of the libraries it calls: the code outside the laws
and the bench, executed between a law's instruction and the bench's next (the software double
arithmetic of a ``double`` build on the single-precision FPU, ``memcpy``). Divided by the calls
the bench reports, that is the instructions per step, inlined helpers and library calls
included; ``lower_bound`` is False (it was True for ``double`` while the library calls were
left out). ``us_at_clock`` is the time at ``clock_hz`` (168 MHz, an STM32F4)
at one cycle per instruction; ``cycles_per_step`` weights each executed instruction with the
core's documented cycle count (:mod:`harness.pil.cycle_model`: ARM's Cortex-M4 / M3 TRM tables,
worst-case branches, load pipelining), the figure the timing budget is checked with.
"""
from __future__ import annotations

import json
import re
import subprocess
import tempfile
from pathlib import Path

from . import cycle_model
from . import qemu as pil
from .instructions import bench_source

CLOCK_HZ = 168e6
_MAP_ENTRY = re.compile(r"^\s*(\.\S+)?\s+0x([0-9a-f]+)\s+0x([0-9a-f]+)\s+(\S+\.o)\s*$")
_MAP_SECTION = re.compile(r"^ (\.\S+)")
_TRACE_PC = re.compile(rb"Trace \d+: 0x[0-9a-f]+ \[[0-9a-f]+/([0-9a-f]+)/")


def _code_ranges(map_text: str, obj: str) -> list:
    """(start, end) of every code (``.text*`` input) section the link map places from object
    ``obj``. A long section name stands on its own line with its address on the next; entries of
    other sections (debug, attributes, comments: offsets, not addresses) are skipped."""
    out, section = [], None
    for line in map_text.splitlines():
        m = _MAP_ENTRY.match(line)
        if m is None:
            s = _MAP_SECTION.match(line)
            section = s.group(1) if s else section
            continue
        name = m.group(1) or section
        start, size, path = int(m.group(2), 16), int(m.group(3), 16), m.group(4)
        if name and name.startswith(".text") and Path(path).name == obj and size > 0 and start > 0:
            out.append((start, start + size))
    return out


def _count(trace: Path, ranges: dict, disasm: dict | None = None, core: str | None = None,
           caller: list | None = None, entry: dict | None = None) -> tuple:
    """(instructions, cycles) of each law: executed inside its code ranges, and, with ``caller``
    (the code ranges of the bench that calls the laws), also every instruction outside both
    executed after the law's own and before the bench's next: the library functions the law
    calls (the software double arithmetic, memcpy). With ``entry`` ({law: address of its step
    function}), a law's call counts from that address only, so its ``init`` (a scheduled law's
    first table load, once) is no step's. Cycles from the cycle model
    (:mod:`harness.pil.cycle_model`) on ``core`` with the disassembly ``disasm`` (else None)."""
    counts = {k: 0 for k in ranges}
    cycles = {k: 0 for k in ranges} if disasm is not None else None
    bounds = {k: sorted(v) for k, v in ranges.items()}
    bench = sorted(caller or ())
    starts = {a: k for k, a in (entry or {}).items()}
    prev = None
    inside = None                              # the law whose call is under way (None: in the bench)
    with open(trace, "rb") as fh:
        for line in fh:
            m = _TRACE_PC.search(line)
            if not m:
                continue
            pc = int(m.group(1), 16)
            insn = disasm.get(pc) if disasm is not None else None
            law = next((k for k, rs in bounds.items() if any(a <= pc < b for a, b in rs)), None)
            if law is not None:
                if entry is None or pc in starts:
                    inside = law
            elif caller is None or any(a <= pc < b for a, b in bench):
                inside = None
            if inside is not None:
                counts[inside] += 1
                if cycles is not None:
                    if insn is None:
                        raise cycle_model.CycleModelError(f"no disassembly at 0x{pc:x}")
                    cycles[inside] += cycle_model.instruction_cycles(insn, core, prev)
            prev = insn
    return counts, cycles


def _step_entries(elf: Path, prefix: str) -> dict:
    """{law: address of its step function} in ``elf`` (``<prefix>_step``, ``<prefix>_shunt_step``;
    the Thumb bit cleared), from ``nm``."""
    p = subprocess.run([pil.ARM_NM, str(elf)], capture_output=True, text=True, check=False)
    if p.returncode != 0:
        raise pil.PILError(f"nm {elf.name}: {(p.stderr or p.stdout)[-300:]}")
    syms = {}
    for line in p.stdout.splitlines():
        f = line.split()
        if len(f) == 3 and f[1] in ("T", "t"):
            syms[f[2]] = int(f[0], 16) & ~1
    names = {"controller": f"{prefix}_step", "shunt": f"{prefix}_shunt_step"}
    return {law: syms[n] for law, n in names.items() if n in syms}


CORE_OF_MACHINE = {"mps2-an386": "cortex-m4f", "mps2-an385": "cortex-m3"}
"""The cycle-model core of each emulated board."""


TRACE_STEPS = 64
"""Steps of each law a ``float`` or ``fixed`` bench traces: the step is straight-line but for its
saturation and fault branches, so a few dozen steps give the mean of all (paper-single float on
the Cortex-M4F: 15,290 cycles a step over the first 64, 15,294 over all 381; 6 s against 31 s)."""
SOFT_FLOAT_STEPS = 8
"""Steps of each law a ``double`` bench traces: its soft-float calls make a step some 30 times
longer than a float one (paper-single on the Cortex-M4F: about 250,000 instructions a step, a
7 GB trace and 15 minutes for all 381 test-vector steps). The soft-float time depends on the
operands, little on these: 418,026 cycles a step over the first 8, 420,336 over all 381 (that
figure still held the init's table load, about 2,000 cycles a step)."""


def measure_target(firmware_dir, machine: str = "mps2-an386", clock_hz: float = CLOCK_HZ,
                   timeout: float = 600.0, max_steps: int | None = None, load_every_step: bool = False) -> dict:
    """Instructions per ``P_step`` and ``P_shunt_step`` on the target; see the module docstring.
    ``max_steps``: at most that many steps of each law (0: every valid test-vector sample; default
    :data:`SOFT_FLOAT_STEPS` for ``double``, :data:`TRACE_STEPS` otherwise). ``load_every_step``: a
    scheduled law given new scheduling inputs before every step, so every step loads its tables
    (:func:`harness.pil.instructions.bench_source`).

    Returns {"machine", "cpu", "core", "flags", "numeric_type", "method", "controller": {"instructions_per_step",
    "us_at_clock", "calls", "cycles_per_step", "us_at_clock_cycles"}, "shunt": {...} (None for a law the
    firmware lacks), "clock_hz", "lower_bound", "max_steps" (0: every step)}.
    """
    fw = Path(firmware_dir).resolve()
    man = json.loads((fw / "manifest.json").read_text(encoding="utf-8"))
    pil.check_toolchain()
    flags = ["-std=c99", *pil.MACHINES[machine]["flags"], *pil.OPT_FLAGS, f"-I{fw}"]
    with tempfile.TemporaryDirectory(prefix="fq-target-") as tmp:
        b = Path(tmp)
        cap = (SOFT_FLOAT_STEPS if man["numeric_type"] == "double" else TRACE_STEPS) if max_steps is None \
            else int(max_steps)
        (b / "bench_main.c").write_text(bench_source(man, 1, cap, load_every_step))
        objs = []
        from ..build import law_files
        for src in (*(fw / f for f in law_files(man)[0]), b / "bench_main.c", pil.STARTUP):
            o = b / (src.stem + ".o")
            pil._run([pil.ARM_CC, *flags, "-c", str(src), "-o", str(o)], b, f"compiling {src.name}")
            objs.append(str(o))
        elf = b / "bench.elf"
        pil._run([pil.ARM_CC, *pil.MACHINES[machine]["flags"], *pil.LINK_FLAGS, "-T", str(pil.LINKER_SCRIPT),
                  f"-Wl,-Map={b / 'bench.map'}", "-o", str(elf), *objs, *pil.LINK_LIBS], b, "linking the bench")
        trace = b / "trace.log"
        p = subprocess.run([pil.QEMU, "-M", machine, "-semihosting", "-nographic", "-monitor", "none",
                            "-singlestep", "-d", "exec,nochain", "-D", str(trace), "-kernel", str(elf)],
                           cwd=b, capture_output=True, text=True, timeout=timeout, stdin=subprocess.DEVNULL,
                           check=False)
        if p.returncode != 0:
            raise pil.PILError(f"target bench failed (exit status {p.returncode}): {(p.stderr or p.stdout)[-500:]}")
        n_ctl, n_sh = (int(x) for x in p.stdout.split()[-2:])
        map_text = (b / "bench.map").read_text()
        core = CORE_OF_MACHINE[machine]
        counts, cycles = _count(trace, {"controller": _code_ranges(map_text, "controller.o"),
                                        "shunt": _code_ranges(map_text, "shunt.o")},
                                cycle_model.disassemble(elf), core, _code_ranges(map_text, "bench_main.o"),
                                _step_entries(elf, man["prefix"]))
    res = {"machine": machine, "cpu": pil.MACHINES[machine]["cpu"], "flags": flags[1:-1],
           "numeric_type": man["numeric_type"], "clock_hz": clock_hz,
           "method": "qemu -singlestep -d exec trace, addresses of controller.o / shunt.o and of the library code "
                     "they call; cycles: harness.pil.cycle_model (TRM cycle counts, worst-case branches)", "core": core,
           "lower_bound": False, "max_steps": cap, "load_every_step": bool(load_every_step)}
    for k, n in (("controller", n_ctl), ("shunt", n_sh)):
        if not n:
            res[k] = None                      # the firmware has no such law (a one-law design)
            continue
        per, cyc = counts[k] / n, cycles[k] / n
        res[k] = {"instructions_per_step": per, "us_at_clock": per / clock_hz * 1e6, "calls": n,
                  "cycles_per_step": cyc, "us_at_clock_cycles": cyc / clock_hz * 1e6}
    return res


if __name__ == "__main__":                         # pragma: no cover - manual use
    import sys
    print(json.dumps(measure_target(sys.argv[1]), indent=1))
