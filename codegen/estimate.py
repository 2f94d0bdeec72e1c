"""The timing estimate code generation prints: cycles per step from the multiply-adds alone.

Each multiply-add of a step needs at least its two operand loads and one multiply-accumulate.
From ARM's cycle tables (Cortex-M4 TRM DDI 0439, Table 3-1 and Table 7-1; Cortex-M3 TRM DDI 0337,
Table 3-1): two loads take 2 + 1 cycles (the second pipelined after the first), SMLAL takes 1
cycle on the M4 and up to 7 on the M3, VMLA.F32 3 cycles on the M4F. The estimate is a lower
bound (loop control, saturation and the fault logic come on top); the harness measures the cycles
(``flutterquell firmware``: QEMU trace weighted with the same tables, harness/pil/cycle_model.py).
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


def estimate_lines(manifest: dict, target: dict | None, periods: dict) -> list[str]:
    """The lines codegen prints: per law, multiply-adds, cycle lower bound and share of its period."""
    t = target or {}
    core, clock, budget = t.get("core", "cortex-m4f"), t.get("clock_hz"), t.get("budget", 0.7)
    per = cycles_per_mac(core, manifest["numeric_type"])
    macs = manifest.get("multiply_adds") or {}
    out = []
    for law, key in (("controller", "controller_step"), ("shunt", "shunt_step")):
        if law not in periods or not macs.get(key):
            continue
        n = macs[key]
        if per is None or not clock:
            out.append(f"estimate: {law} {n} multiply-adds per step ({manifest['numeric_type']} on {core}: "
                       "no cycle estimate; see flutterquell firmware)")
            continue
        cyc = n * per
        share = cyc / (clock * periods[law])
        out.append(f"estimate: {law} >= {cyc} cycles per step ({n} multiply-adds x {per} cycles) = "
                   f"{100 * share:.0f} % of its {1e6 * periods[law]:.4g} us period on {core} at "
                   f"{clock / 1e6:g} MHz (budget {100 * budget:.0f} %; a lower bound, measured by "
                   "flutterquell firmware)")
    return out
