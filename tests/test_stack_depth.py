"""Worst-case stack of the whole call tree (harness.pil.stack_depth) against hand-counted examples.

1. A hand-written disassembly: a relocated call, a tail call (b.w), an unrelocated direct bl
   to another function, an in-function branch (not a call), a libc callee, an indirect call.
2. A small C program compiled for the Cortex-M4 (when arm-none-eabi-gcc is installed): the
   deepest path is known from the source, so the figure is the sum of its frames.
"""
from __future__ import annotations

import shutil
import subprocess

import pytest
from flutterquell.harness.pil import stack_depth as sd

DISASM = """
controller.o:     file format elf32-littlearm

Disassembly of section .text.leaf:

00000000 <leaf>:
   0:	b500      	push	{lr}
   2:	d1fe      	bne.n	2 <leaf+0x2>
   4:	f7ff fffe 	bl	0 <leaf>
			4: R_ARM_THM_CALL	memset
   8:	bd00      	pop	{pc}

Disassembly of section .text.mid:

00000000 <mid>:
   0:	f7ff fffe 	bl	0 <mid>
			0: R_ARM_THM_CALL	leaf
   4:	f7ff bffe 	b.w	0 <mid>
			4: R_ARM_THM_JUMP24	small

Disassembly of section .text:

00000010 <small>:
  10:	4770      	bx	lr

00000020 <top>:
  20:	f7ff fff6 	bl	10 <small>
  24:	f7ff fffe 	bl	0 <top>
			24: R_ARM_THM_CALL	mid
  28:	bd00      	pop	{pc}

00000030 <via_pointer>:
  30:	4798      	blx	r3
  32:	4770      	bx	lr
"""
FRAMES = {"leaf": 40, "mid": 24, "small": 8, "top": 16, "via_pointer": 8}


def test_hand_counted_call_tree():
    """top -> {small, mid -> {leaf -> memset, small (tail)}}: worst = 16 + 24 + 40 = 80 B along
    top, mid, leaf (not 16 + 8 via small; not 16 alone, the top frame GCC reports)."""
    graph, indirect = sd.call_graph(DISASM)
    assert graph["leaf"] == {"memset"}                      # the bne.n back into leaf is no call
    assert graph["mid"] == {"leaf", "small"} and graph["top"] == {"small", "mid"}
    assert indirect == {"via_pointer"}
    w = sd.worst_case("top", FRAMES, graph, indirect)
    assert w["bytes"] == 16 + 24 + 40 and w["path"] == ["top", "mid", "leaf"]
    assert w["external"] == ["memset"] and w["unbounded"] is None
    assert sd.worst_case("small", FRAMES, graph)["bytes"] == 8
    assert sd.worst_case("via_pointer", FRAMES, graph, indirect)["bytes"] is None
    loop = {"a": {"b"}, "b": {"a"}}
    assert "recursion" in sd.worst_case("a", {"a": 8, "b": 8}, loop)["unbounded"]


SOURCE = r"""
#include <stdint.h>
__attribute__((noinline)) static int32_t leaf(volatile int32_t *p, int n) {
    volatile int32_t buf[12];
    for (int i = 0; i < 12; i++) buf[i] = p[i] * n;
    return buf[n % 12];
}
__attribute__((noinline)) static int32_t shallow(int32_t x) { return x * 3 + 1; }
__attribute__((noinline)) static int32_t mid(volatile int32_t *p, int n) {
    volatile int32_t tmp[6];
    for (int i = 0; i < 6; i++) tmp[i] = p[i];
    return leaf(tmp, n) + tmp[n % 6];
}
int32_t api_step(volatile int32_t *p, int n) { return shallow(p[0]) + mid(p, n); }
int32_t api_leafy(volatile int32_t *p) { return shallow(p[1]); }
"""


@pytest.mark.skipif(shutil.which("arm-none-eabi-gcc") is None, reason="no arm-none-eabi-gcc")
def test_compiled_example_is_the_sum_of_the_deepest_path(tmp_path):
    """api_step -> mid -> leaf is the deepest path of the source: its figure is the sum of the
    three .su frames, and exceeds api_step's own frame; api_leafy = its frame + shallow's."""
    (tmp_path / "ex.c").write_text(SOURCE)
    subprocess.run(["arm-none-eabi-gcc", "-std=c99", "-mcpu=cortex-m4", "-mthumb", "-Os", "-ffunction-sections",
                    "-fstack-usage", "-c", "ex.c", "-o", "ex.o"], cwd=tmp_path, check=True)
    frames = sd.stack_frames([tmp_path / "ex.su"])
    got = sd.call_tree_stacks("arm-none-eabi-objdump", "arm-none-eabi-nm", [("ex.o", "ex.su")], tmp_path)
    assert set(got) == {"api_step", "api_leafy"}                      # the public functions
    s = got["api_step"]
    assert s["path"] == ["api_step", "mid", "leaf"]
    assert s["bytes"] == frames["api_step"] + frames["mid"] + frames["leaf"] > frames["api_step"]
    assert frames["leaf"] >= 48 and frames["mid"] >= 24                 # the volatile arrays
    assert got["api_leafy"]["bytes"] == frames["api_leafy"] + frames["shallow"]


def test_report_table_lists_every_public_function():
    """The report's stack table: one row per board and public function, the worst case and the
    own frame from firmware_eval.json, the deepest path and the uncounted external callees."""
    from flutterquell.report.sections.firmware import stack_table
    tree = {"p_step": {"bytes": 136, "path": ["p_step", "p_update", "fq_dot_q"], "external": ["memset"],
                       "unbounded": None},
            "p_update": {"bytes": 120, "path": ["p_update", "fq_dot_q"], "external": [], "unbounded": None}}
    types = {"fixed": {"pil": {"mps2-an385": {"stack_bytes": {"step": 136, "call_tree": tree,
                                                              "frame_by_function": {"p_step": 16, "p_update": 64}}}}}}
    t = stack_table(types)
    assert [r[2:5] for r in t.rows] == [["p_step", "136", "16"], ["p_update", "120", "64"]]
    assert t.rows[0][5] == "p_step → p_update → fq_dot_q" and t.rows[0][6] == "memset"
    assert stack_table({"fixed": {"pil": {"mps2-an385": {"not_run": "no qemu"}}}}) is None
