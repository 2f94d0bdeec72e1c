"""Cycles per step on a Cortex-M core: the executed instructions weighted with the core's
documented cycle counts.

QEMU counts instructions, not cycles ("icount is not cycle accurate"). This model takes the
sequence of instructions a step executed (from QEMU's execution trace, decoded with the
disassembly of the program, :mod:`harness.pil.target_instructions`) and adds up the cycles the
processor's Technical Reference Manual gives each instruction class, at zero wait states:

* Cortex-M4: ARM DDI 0439 (Cortex-M4 TRM r0p1), Table 3-1 "Cortex-M4 instruction set
  summary" (also ARM 100166, Table 3-1) and Table 7-1 "FPU instruction set" (VFPv4-SP);
* Cortex-M3: ARM DDI 0337 (Cortex-M3 TRM r2p0/r2p1), Table 18-1 / 3-1 "Cortex-M3
  instruction set summary" (no FPU).

:data:`CYCLES` is that table (one entry per class, the TRM's figure beside it). Where the
TRM gives a range the model takes its *worst case*: a branch costs 1 + P with the pipeline
refill P = 3 whether or not it is taken (the step is straight-line except for the
saturation and fault branches, so this bounds the path the test vectors did not take);
the data-dependent long multiplies of the M3 (SMULL/UMULL 3-5, SMLAL/UMLAL 4-7) and the
divides (2-12) their largest value. One documented saving is applied, because the
generated dot products depend on it: "LDR [any] are pipelined when possible": a single load
or store that follows a single load whose destination it does not use for its address costs
one cycle less (DDI 0337 and DDI 0439, "Load/store timings"; the TRM examples
``LDR R0,[R1]; LDR R1,[R2]`` = 3 cycles and ``LDR R0,[R1,R5]; LDR R1,[R2]; LDR R2,[R3,#4]``
= 4 cycles are tests of this module). Nothing pipelines after a store, LDRD/STRD or a
multiple load/store.

Not modelled: flash wait states (ST's ART accelerator hides most of them on an STM32F4 at
168 MHz; an STM32F103 at 72 MHz has 2 wait states behind a prefetch buffer), the extra cycle
of a load whose address depends on the instruction just before it, and IT folding. The
library functions a law calls (the soft-float arithmetic of double on the M4F, of float and
double on the M3; memcpy) are counted with the law, with the same table
(:func:`harness.pil.target_instructions._count`).
"""
from __future__ import annotations

import re
import subprocess
from dataclasses import dataclass
from pathlib import Path

CORES = ("cortex-m4f", "cortex-m3")
P_REFILL = 3
"""Worst-case pipeline refill after a branch, cycles (the TRMs' P ranges over 1..3)."""

# class: (Cortex-M4 cycles, Cortex-M3 cycles, the TRM's entry); "N" = registers moved, "P" = refill
CYCLES: dict[str, tuple] = {
    "alu": (1, 1, "MOV, ADD, SUB, logic, shift, compare, extend, bit field, saturate: 1"),
    "it": (1, 1, "IT: 1 (can fold into the previous instruction: 0)"),
    "mul": (1, 1, "MUL: 1"),
    "mla": (1, 2, "MLA, MLS: M4 1, M3 2"),
    "mull": (1, 5, "SMULL, UMULL: M4 1, M3 3 to 5 (data dependent)"),
    "mlal": (1, 7, "SMLAL, UMLAL: M4 1, M3 4 to 7 (data dependent)"),
    "dsp": (1, None, "M4 DSP multiplies (SMLAD, SMMUL, SMLAL<x><y>, ...): 1"),
    "div": (12, 12, "SDIV, UDIV: 2 to 12 (early termination)"),
    "load": (2, 2, "LDR, LDRB, LDRH, LDRSB, LDRSH: 2 (1 when pipelined after a load)"),
    "store": (2, 2, "STR, STRB, STRH: 2 (1 when pipelined after a load)"),
    "load2": (3, 3, "LDRD, STRD: 1 + N, N = 2 (not pipelined)"),
    "multiple": (1, 1, "LDM, STM, PUSH, POP: 1 + N (+ P with PC)"),
    "branch": (1 + P_REFILL, 1 + P_REFILL, "B, BL, BX, BLX, CBZ, CBNZ, B<cond>: 1 + P (not taken: 1)"),
    "table_branch": (2 + 1 + P_REFILL, 2 + 1 + P_REFILL, "TBB, TBH: 2 + 1 + P"),
    "fp": (1, None, "VADD, VSUB, VMUL, VABS, VNEG, VCMP, VCVT, VMOV, VMRS, VMSR (F32): 1"),
    "fp_mac": (3, None, "VMLA, VMLS, VNMLA, VNMLS, VFMA, VFMS, VFNMA, VFNMS (F32): 3"),
    "fp_div": (14, None, "VDIV, VSQRT (F32): 14"),
    "fp_load": (2, None, "VLDR, VSTR: 2"),
    "fp_multiple": (1, None, "VLDM, VSTM, VPUSH, VPOP: 1 + N"),
    "nop": (1, 1, "NOP: 1"),
}
"""Cycles per instruction class (zero wait states) from the TRMs above; None: not on that core."""

_CONDS = ("eq", "ne", "cs", "hs", "cc", "lo", "mi", "pl", "vs", "vc", "hi", "ls", "ge", "lt", "gt", "le", "al")
_ALU = {"mov", "mvn", "movw", "movt", "add", "adc", "adr", "sub", "sbc", "rsb", "neg", "and", "orr", "orn",
        "eor", "bic", "lsl", "lsr", "asr", "ror", "rrx", "cmp", "cmn", "tst", "teq", "uxtb", "uxth", "sxtb", "sxth",
        "uxtab", "uxtah", "sxtab", "sxtah", "ubfx", "sbfx", "bfi", "bfc", "clz", "rev", "rev16", "revsh", "rbit",
        "ssat", "usat", "qadd", "qsub", "qdadd", "qdsub", "sel", "uadd8", "sadd8", "usub8", "ssub8", "addw", "subw"}
_BASE = {**{m: "alu" for m in _ALU}, "mul": "mul", "mla": "mla", "mls": "mla", "smull": "mull", "umull": "mull",
         "smlal": "mlal", "umlal": "mlal", "sdiv": "div", "udiv": "div",
         "ldr": "load", "ldrb": "load", "ldrh": "load", "ldrsb": "load", "ldrsh": "load",
         "str": "store", "strb": "store", "strh": "store", "ldrd": "load2", "strd": "load2",
         "ldm": "multiple", "ldmia": "multiple", "ldmdb": "multiple", "stm": "multiple", "stmia": "multiple",
         "stmdb": "multiple", "push": "multiple", "pop": "multiple",
         "b": "branch", "bl": "branch", "bx": "branch", "blx": "branch", "cbz": "branch", "cbnz": "branch",
         "tbb": "table_branch", "tbh": "table_branch", "nop": "nop", "it": "it",
         "vadd": "fp", "vsub": "fp", "vmul": "fp", "vnmul": "fp", "vabs": "fp", "vneg": "fp", "vcmp": "fp",
         "vcmpe": "fp", "vcvt": "fp", "vcvtr": "fp", "vmov": "fp", "vmrs": "fp", "vmsr": "fp",
         "vmla": "fp_mac", "vmls": "fp_mac", "vnmla": "fp_mac", "vnmls": "fp_mac", "vfma": "fp_mac",
         "vfms": "fp_mac", "vfnma": "fp_mac", "vfnms": "fp_mac", "vdiv": "fp_div", "vsqrt": "fp_div",
         "vldr": "fp_load", "vstr": "fp_load", "vldm": "fp_multiple", "vldmia": "fp_multiple",
         "vstm": "fp_multiple", "vstmia": "fp_multiple", "vstmdb": "fp_multiple", "vpush": "fp_multiple",
         "vpop": "fp_multiple"}
_DSP = re.compile(r"^(smla[bt][bt]|smlaw[bt]|smul[bt][bt]|smulw[bt]|smlald?x?|smlsld?x?|smlsdx?|smuadx?|smusdx?|"
                  r"smmulr?|smmlar?|smmlsr?|umaal|smlal[bt][bt])$")


class CycleModelError(ValueError):
    """An instruction the model has no cycle count for (names it and the core)."""


@dataclass(frozen=True)
class Insn:
    """One decoded instruction: address, mnemonic as disassembled, operand text."""

    addr: int
    mnemonic: str
    operands: str = ""


def base_mnemonic(mnemonic: str) -> str:
    """The mnemonic without width (.w/.n), data type (.f32), flag-setting 's' or condition suffix."""
    m = mnemonic.lower().split(".")[0]
    if re.fullmatch(r"it[te]{0,3}", m):
        return "it"
    if m in _BASE or _DSP.match(m):
        return m
    if m[:1] == "b" and m[1:] in _CONDS:
        return "b"
    for cut in (m[:-1] if m.endswith("s") else None, m[:-2] if m[-2:] in _CONDS else None,
                m[:-3] if m[-3:-1] in _CONDS and m.endswith("s") else None,
                m[:-3] if m[-2:] in _CONDS and m[-3:-2] == "s" else None):      # ands + ne (UAL: andsne)
        if cut and (cut in _BASE or _DSP.match(cut)):
            return cut
    return m


def insn_class(insn: Insn) -> str:
    """The cycle class of an instruction (:data:`CYCLES`); raises :class:`CycleModelError` if unknown."""
    m = base_mnemonic(insn.mnemonic)
    ops = insn.operands.lower()
    writes_pc = re.match(r"\s*pc\b", ops) is not None
    if m in ("pop", "ldm", "ldmia") and re.search(r"\bpc\b", ops):
        return "multiple_pc"
    if m in ("ldr", "mov", "add") and writes_pc:
        return "branch_load" if m == "ldr" else "branch"
    if m not in _BASE and _DSP.match(m):
        return "dsp"
    if m not in _BASE:
        raise CycleModelError(f"no cycle count for {insn.mnemonic!r} at 0x{insn.addr:x}")
    return _BASE[m]


def _registers(ops: str) -> int:
    """Words moved by a register list ``{r4, r5, lr}`` / ``{d8-d9}`` / ``{s16-s31}``."""
    m = re.search(r"\{([^}]*)\}", ops)
    if not m:
        return 1
    n = 0
    for part in m.group(1).split(","):
        part = part.strip().lower()
        r = re.fullmatch(r"([rsd])(\d+)\s*-\s*[rsd](\d+)", part)
        k = (int(r.group(3)) - int(r.group(2)) + 1) if r else 1
        n += 2 * k if part.startswith("d") else k
    return n


def _load_dest(insn: Insn) -> str | None:
    """The destination register of a single load (None for anything else)."""
    m = re.match(r"\s*(r\d+|sb|sl|fp|ip|lr|s\d+)\b", insn.operands.lower())
    return m.group(1) if m else None


def _address_regs(insn: Insn) -> set:
    m = re.search(r"\[([^\]]*)\]", insn.operands.lower())
    return set(re.findall(r"\b(r\d+|sb|sl|fp|ip|lr|sp)\b", m.group(1))) if m else set()


def instruction_cycles(insn: Insn, core: str, prev: Insn | None = None) -> int:
    """Cycles of ``insn`` on ``core`` after ``prev`` (the instruction executed just before)."""
    col = CORES.index(core)
    cls = insn_class(insn)
    if cls == "multiple_pc":
        return 1 + _registers(insn.operands) + P_REFILL
    if cls == "branch_load":
        return CYCLES["load"][col] + P_REFILL
    c = CYCLES[cls][col]
    if c is None:
        raise CycleModelError(f"{insn.mnemonic} at 0x{insn.addr:x}: not an instruction of the {core}")
    if cls in ("multiple", "fp_multiple"):
        return c + _registers(insn.operands)
    if cls in ("load", "store", "fp_load") and prev is not None:
        try:
            pc = insn_class(prev)
        except CycleModelError:                  # outside the law (e.g. a semihosting BKPT): no pipelining
            pc = None
        if pc in ("load", "fp_load") and not base_mnemonic(prev.mnemonic).startswith(("vstr", "str")) \
                and _load_dest(prev) not in _address_regs(insn):
            return c - 1                         # pipelined after a load (TRM "Load/store timings")
    return c


def sequence_cycles(seq, core: str) -> int:
    """Cycles of instructions executed in the order of ``seq`` (an iterable of :class:`Insn`)."""
    total, prev = 0, None
    for insn in seq:
        total += instruction_cycles(insn, core, prev)
        prev = insn
    return total


_OBJDUMP_LINE = re.compile(r"^\s*([0-9a-f]+):\s+([a-z][a-z0-9.]*)\s*([^;@]*)")


def disassemble(elf, objdump: str = "arm-none-eabi-objdump") -> dict:
    """{address: :class:`Insn`} of the code of ``elf`` (``objdump -d --no-show-raw-insn``)."""
    p = subprocess.run([objdump, "-d", "--no-show-raw-insn", str(Path(elf))], capture_output=True, text=True,
                       check=True, timeout=120)
    out = {}
    for line in p.stdout.splitlines():
        m = _OBJDUMP_LINE.match(line)
        if m and not line.rstrip().endswith(">:"):
            out[int(m.group(1), 16)] = Insn(int(m.group(1), 16), m.group(2), m.group(3).strip())
    return out
