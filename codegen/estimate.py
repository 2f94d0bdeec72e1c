"""The timing estimate code generation prints: cycles per step from the multiply-adds alone.

Each multiply-add of a step needs at least its two operand loads and one multiply-accumulate.
From ARM's cycle tables (Cortex-M4 TRM DDI 0439, Table 3-1 and Table 7-1; Cortex-M3 TRM DDI 0337,
Table 3-1): two loads take 2 + 1 cycles (the second pipelined after the first), SMLAL takes 1
cycle on the M4 and up to 7 on the M3, VMLA.F32 3 cycles on the M4F. The estimate is a lower
bound (loop control, saturation and the fault logic come on top); the harness measures the cycles
(``flutterquell firmware``: QEMU trace weighted with the same tables, harness/pil/cycle_model.py).
A scheduled firmware's line adds the flash of its grid tables (manifest ``schedule.grid_table_bytes``,
from :mod:`design.footprint`, the estimate ``grid = "auto"`` stops refining on).
"""
from __future__ import annotations

from flutterquell.design.cycle_bound import LOADS_PER_MAC, MAC_CYCLES, cycles_per_mac  # noqa: F401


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
    sch = manifest.get("schedule") or {}
    if sch.get("grid_table_bytes"):
        npts = sch["lambda"]["n"] * sch["temperature_K"]["n"]
        out.append(f"estimate: schedule grid tables {sch['grid_table_bytes']} B of const data (flash), {npts} "
                   f"points in {manifest['numeric_type']} (design.footprint; the working tables are the state)")
    return out
