"""The lower bound on a law's cycles per multiply-add on a target core, from ARM's tables.

Each multiply-add of a step needs at least its two operand loads and one multiply-accumulate.
From ARM's cycle tables (Cortex-M4 TRM DDI 0439, Table 3-1 and Table 7-1; Cortex-M3 TRM DDI 0337,
Table 3-1): two loads take 2 + 1 cycles (the second pipelined after the first), SMLAL takes 1
cycle on the M4 and up to 7 on the M3, VMLA.F32 3 cycles on the M4F. Used by the code
generator's estimate (:mod:`codegen.estimate`) and by ``[control] order = "auto"``'s budget
criterion (:mod:`design.reduced_order`).
"""
from __future__ import annotations

LOADS_PER_MAC = 3
"""Cycles of the two operand loads of a multiply-add (2, then 1 pipelined)."""
MAC_CYCLES = {("cortex-m4f", "fixed"): 1, ("cortex-m4f", "float"): 3, ("cortex-m3", "fixed"): 7}
"""Cycles of the multiply-accumulate itself: SMLAL (M4 1, M3 worst 7), VMLA.F32 (M4F 3)."""


def cycles_per_mac(core: str, numeric_type: str) -> int | None:
    """Lower bound on the cycles of one multiply-add (None: soft-float on that core, or the host)."""
    mac = MAC_CYCLES.get((core, numeric_type))
    return None if mac is None else LOADS_PER_MAC + mac
