"""The timing budget of a firmware on a board: utilisation = cycles per step / (clock x period).

The design's ``target`` (``[target]`` of the case: core, clock_hz, budget) gives the budget, the
fraction of each law's period the law may use (default 0.7, Embedded Coder's CPU-utilisation
threshold); the active law and the shunts each have their own period. Cycles per step come
from the cycle model on the board's core (:mod:`harness.pil.cycle_model`, through
:func:`harness.pil.target_instructions.measure_target`). A board of another core than the design's
target is timed at that core's default clock (168 MHz Cortex-M4F, 72 MHz Cortex-M3).

``passed`` is True when every law fits its budget, False when one does not, None when the count
is a lower bound that fits (then the fit is unknown; the counts of
:mod:`harness.pil.target_instructions` include the library calls and are not lower bounds).
``max_steps`` says how many steps of each law were traced (0: every test-vector step; a
``double`` build traces its first few, see ``SOFT_FLOAT_STEPS``).
"""
from __future__ import annotations

from flutterquell.design.case_sections import BUDGET_DEFAULT, TARGET_CLOCK_HZ

from .pil.target_instructions import CORE_OF_MACHINE


def periods(design: dict) -> dict:
    """{law: period in s} of the laws the design has (controller, shunt)."""
    out = {}
    if design.get("active") is not None:
        out["controller"] = float(design["active"]["sample_period_s"])
    if design.get("shunts"):
        out["shunt"] = float(design["shunts"][0]["sample_period_s"])
    return out


def board_clock(design: dict, machine: str) -> tuple[str, float, float]:
    """(core, clock in Hz, budget) of a board for ``design``: the target's clock when the board
    is the target's core, else the core's default clock."""
    core = CORE_OF_MACHINE[machine]
    t = design.get("target") or {}
    clock = t.get("clock_hz") if t.get("core", "cortex-m4f") == core and t.get("clock_hz") else TARGET_CLOCK_HZ[core]
    return core, float(clock), float(t.get("budget", BUDGET_DEFAULT))


def is_target(design: dict, machine: str) -> bool:
    """Whether ``machine`` is the board of the design's ``[target]`` core (its budget is a check there)."""
    return CORE_OF_MACHINE.get(machine) == (design.get("target") or {}).get("core", "cortex-m4f")


def timing(design: dict, machine: str, measured: dict) -> dict:
    """The ``timing`` record of one board: {core, clock_hz, budget, period_s, cycles_per_step,
    utilisation, lower_bound, target, passed} (per law: controller, shunt; None when absent)."""
    core, clock, budget = board_clock(design, machine)
    per = periods(design)
    cyc, util = {}, {}
    for law in ("controller", "shunt"):
        m = measured.get(law) if law in per else None
        cyc[law] = None if m is None else float(m["cycles_per_step"])
        util[law] = None if m is None else cyc[law] / (clock * per[law])
    vals = [u for u in util.values() if u is not None]
    lower = bool(measured.get("lower_bound"))
    over = any(u > budget for u in vals)
    passed = False if over else (None if lower or not vals else True)
    return {"core": core, "clock_hz": clock, "budget": budget, "period_s": {k: per.get(k) for k in cyc},
            "cycles_per_step": cyc, "utilisation": util, "lower_bound": lower,
            "target": is_target(design, machine), "passed": passed, "max_steps": int(measured.get("max_steps") or 0)}


def describe(t: dict, board: str, numeric_type: str) -> str:
    """One line: the laws over budget on a board, with the numbers."""
    parts = [f"{law} {t['cycles_per_step'][law]:.0f} cycles/step = {100 * u:.1f} % of its "
             f"{1e6 * t['period_s'][law]:.4g} us period" for law, u in t["utilisation"].items()
             if u is not None and u > t["budget"]]
    return (f"{numeric_type} on {board} ({t['core']} at {t['clock_hz'] / 1e6:g} MHz): " + "; ".join(parts)
            + f" > budget {100 * t['budget']:.0f} %")
