"""The cycle model against cycle counts ARM documents (Cortex-M3/M4 TRMs, Table 3-1 and the
load/store pipelining examples of "Load/store timings"), and the timing budget arithmetic."""
from __future__ import annotations

import shutil
import subprocess

import pytest

from flutterquell.harness.pil import cycle_model as cm
from flutterquell.harness import timing

AS = shutil.which("arm-none-eabi-as")
needs_as = pytest.mark.skipif(AS is None or shutil.which("arm-none-eabi-objdump") is None,
                              reason="arm-none-eabi binutils not installed")

# (assembly, Cortex-M4 cycles, Cortex-M3 cycles) whose counts the TRMs document
KERNELS = {
    # "LDR R0,[R1]; LDR R1,[R2] - normally three cycles total" (DDI 0337 / DDI 0439, load/store timings)
    "two_loads": ("ldr r0, [r1]\nldr r1, [r2]", 3, 3),
    # "LDR R0,[R1,R5]; LDR R1,[R2]; LDR R2,[R3,#4] - normally four cycles total"
    "three_loads": ("ldr r0, [r1, r5]\nldr r1, [r2]\nldr r2, [r3, #4]", 4, 4),
    # "LDR R0,[R1,R2]; STR R0,[R3,#20] - normally three cycles total"
    "load_store": ("ldr r0, [r1, r2]\nstr r0, [r3, #20]", 3, 3),
    # a load whose address is the previous load's result is not pipelined: 2 + 2
    "dependent_loads": ("ldr r0, [r1]\nldr r2, [r0]", 4, 4),
    # Table 3-1: MLA M4 1 / M3 2; SMLAL M4 1 / M3 4-7 (worst 7); PUSH of 4 registers 1 + N
    "multiplies": ("mla r0, r1, r2, r3\nsmlal r0, r1, r2, r3\npush {r4, r5, r6, lr}", 1 + 1 + 5, 2 + 7 + 5),
}


def _assemble(tmp_path, text: str, fpu: bool = False) -> list:
    src = tmp_path / "k.s"
    src.write_text(".syntax unified\n.thumb\n.text\n" + text + "\n")
    obj = tmp_path / "k.o"
    flags = ["-mcpu=cortex-m4", "-mthumb"] + (["-mfpu=fpv4-sp-d16"] if fpu else [])
    subprocess.run([AS, *flags, str(src), "-o", str(obj)], check=True, capture_output=True)
    d = cm.disassemble(obj)
    return [d[a] for a in sorted(d)]


@needs_as
@pytest.mark.parametrize("name", sorted(KERNELS))
def test_documented_kernels(tmp_path, name):
    """Exact integers: the TRMs give these totals, the model must add up to them."""
    text, m4, m3 = KERNELS[name]
    seq = _assemble(tmp_path, text)
    assert cm.sequence_cycles(seq, "cortex-m4f") == m4
    assert cm.sequence_cycles(seq, "cortex-m3") == m3


@needs_as
def test_fpu_and_worst_case_branches(tmp_path):
    """VMLA.F32 3 and VLDR 2 (DDI 0439 Table 7-1); a branch 1 + P at the worst refill P = 3,
    taken or not; the M3 has no FPU."""
    seq = _assemble(tmp_path, "vmla.f32 s0, s1, s2\nvldr s3, [r0, #4]\nk: bne k", fpu=True)
    assert [cm.instruction_cycles(i, "cortex-m4f") for i in seq] == [3, 2, 1 + cm.P_REFILL]
    with pytest.raises(cm.CycleModelError):
        cm.instruction_cycles(seq[0], "cortex-m3")


@pytest.mark.parametrize("mnemonic, base", [("bls", "b"), ("bl", "bl"), ("adds", "add"), ("ldr.w", "ldr"),
                                            ("itte", "it"), ("movne", "mov"), ("vmla.f32", "vmla"),
                                            ("mls", "mls"), ("lsls", "lsl"), ("smlal", "smlal"),
                                            ("andsne.w", "and"), ("orrseq", "orr"), ("subscs", "sub")])
def test_base_mnemonic(mnemonic, base):
    """Condition, flag and width suffixes are stripped without eating the mnemonic (BLS is B + LS)."""
    assert cm.base_mnemonic(mnemonic) == base


def test_unknown_instruction_is_an_error():
    with pytest.raises(cm.CycleModelError, match="no cycle count"):
        cm.insn_class(cm.Insn(0x100, "wfi", ""))


def test_timing_budget_arithmetic():
    """utilisation = cycles / (clock x period); over the budget fails, a lower bound that fits is
    unknown (None); a board of another core is timed at that core's default clock."""
    design = {"active": {"sample_period_s": 1e-4}, "shunts": [{"sample_period_s": 5e-5}],
              "target": {"core": "cortex-m4f", "clock_hz": 100e6, "budget": 0.5}}
    t = timing.timing(design, "mps2-an386", {"controller": {"cycles_per_step": 4000.0},
                                             "shunt": {"cycles_per_step": 3000.0}})
    assert t["utilisation"]["controller"] == pytest.approx(4000 / (100e6 * 1e-4), rel=1e-12)
    assert t["utilisation"]["shunt"] == pytest.approx(0.6, rel=1e-12)
    assert t["passed"] is False and t["target"] is True
    ok = timing.timing(design, "mps2-an386", {"controller": {"cycles_per_step": 4000.0},
                                              "shunt": {"cycles_per_step": 100.0}, "lower_bound": True})
    assert ok["passed"] is None
    m3 = timing.timing(design, "mps2-an385", {"controller": {"cycles_per_step": 3600.0}, "shunt": None})
    # exact: a clock given by the case default, not computed
    assert m3["clock_hz"] == 72e6 and m3["target"] is False
    assert m3["utilisation"]["controller"] == pytest.approx(0.5, rel=1e-12) and m3["passed"] is True


def test_unknown_previous_instruction_does_not_pipeline():
    """The instruction before a law's first load may be anything (a BKPT of the bench): no credit."""
    ld = cm.Insn(0x200, "ldr", "r0, [r1, #0]")
    assert cm.instruction_cycles(ld, "cortex-m4f", cm.Insn(0x1fe, "bkpt", "0x00ab")) == 2


MAP = """\
 .text          0x00000000        0x0 /tmp/b/controller.o
 .ARM.attributes
                0x000000aa       0x34 /tmp/b/shunt.o
 .text.fq_step
                0x0000030c      0x290 /tmp/b/controller.o
 .text.fq_shunt_step
                0x0000084c      0x154 /tmp/b/shunt.o
 .rodata.fq_AB  0x0000822c     0x1c38 /tmp/b/controller.o
"""


def test_code_ranges_are_text_sections_only():
    """Only .text input sections count (a wrapped name's address is on the next line); attribute
    offsets and read-only tables are not code."""
    from flutterquell.harness.pil.target_instructions import _code_ranges
    assert _code_ranges(MAP, "controller.o") == [(0x30c, 0x30c + 0x290)]
    assert _code_ranges(MAP, "shunt.o") == [(0x84c, 0x84c + 0x154)]


def test_library_calls_count_with_the_law_that_made_them(tmp_path):
    """A law's count includes the library code it calls (soft-float, memcpy): the instructions
    outside every law and the bench, between a law's instruction and the bench's next. Library
    code the bench itself runs (printf, startup) is no law's."""
    from flutterquell.harness.pil.target_instructions import _count
    law, bench = (0x100, 0x200), (0x400, 0x480)         # the library: 0x800..0x900
    pcs = [0x400, 0x804,                  # the bench calls the library itself: nobody's
           0x410, 0x100, 0x104, 0x800, 0x804, 0x808, 0x108,   # a controller step calling a library function
           0x414, 0x300, 0x304, 0x808,    # the shunt's code calls it too
           0x418, 0x80c]                  # the bench again, then the library for the bench
    (tmp_path / "t.log").write_bytes(b"".join(
        f"Trace {i}: 0x7f0000 [00000000/{pc:08x}/00000000/ff200000]\n".encode() for i, pc in enumerate(pcs)))
    counts, _ = _count(tmp_path / "t.log", {"controller": [law], "shunt": [(0x300, 0x380)]}, caller=[bench])
    assert counts == {"controller": 6, "shunt": 3}
    counts, _ = _count(tmp_path / "t.log", {"controller": [law], "shunt": [(0x300, 0x380)]})
    assert counts == {"controller": 3, "shunt": 2}, "without the bench's ranges only the laws' own code counts"


def test_a_law_counts_from_its_step_entry_only(tmp_path):
    """With the step functions' addresses, the law's init (a scheduled law's first table load, in
    the same object, once) is no step's: paper-single's float count over 64 steps held about
    1,600 cycles of it a step before, and agreed with all 381 steps to 0.03 % after."""
    from flutterquell.harness.pil.target_instructions import _count
    pcs = [0x400, 0x180, 0x184, 0x800,    # the bench calls init: law code and a library call, no step
           0x410, 0x100, 0x104, 0x180, 0x800, 0x108,        # a step (entry 0x100) calling into init's code too
           0x418]
    (tmp_path / "t.log").write_bytes(b"".join(
        f"Trace {i}: 0x7f0000 [00000000/{pc:08x}/00000000/ff200000]\n".encode() for i, pc in enumerate(pcs)))
    ranges = {"controller": [(0x100, 0x200)]}
    counts, _ = _count(tmp_path / "t.log", ranges, caller=[(0x400, 0x480)], entry={"controller": 0x100})
    assert counts == {"controller": 5}
    counts, _ = _count(tmp_path / "t.log", ranges, caller=[(0x400, 0x480)])
    assert counts == {"controller": 8}
