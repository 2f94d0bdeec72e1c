"""The one place the envelope and the campaigns choose the closed-loop engine.

Today this is the numpy loop of :mod:`harness.loop`. When the compiled plant + loop lands,
switch :func:`run_loop` to it (one line: the ``from . import loop as engine`` import below);
the envelope and campaign code call nothing else.
"""
from __future__ import annotations

import numpy as np
from flutterquell.design.newmark import NewmarkError
from flutterquell.design.simulate import DIVERGENCE_W_OVER_H

from . import loop as engine  # <- the engine switch (numpy loop today)

MODES = ("uncontrolled", "active", "passive", "passive-rl")


def run_loop(mode: str, setup, Ts: float, t_on: float, t_end: float, firmware=None, sensors=None,
             path=None, ideal=None):
    """One closed-loop run: ``engine.LoopResult`` (firmware in the loop; ``passive-rl`` = ideal
    circuits ``ideal = [(R, L)]``; ``uncontrolled`` = the short-circuited panel for ``t_end``)."""
    if mode == "active":
        return engine.run_active(setup, sensors, firmware, Ts, t_on, t_end, path=path)
    if mode == "passive":
        return engine.run_shunt(setup, firmware, Ts, t_on, t_end, path=path)
    if mode == "passive-rl":
        return engine.run_shunt(setup, None, Ts, t_on, t_end, ideal=ideal)
    if mode == "uncontrolled":
        r = engine.run_active(setup, sensors, _Off(setup.rom.n_patches), Ts, t_end, t_end)
        r.mode = "uncontrolled"
        return r
    raise ValueError(f"mode: must be one of {MODES}, got {mode!r}")


class _Off:
    """A firmware that never commands (the loop's uncontrolled stretch is all there is)."""

    def __init__(self, n):
        self.u = np.zeros(n)

    def reset(self):
        pass

    def step(self, y):
        return self.u


DECAYED_W_OVER_H = 1e-3
"""Residual oscillation (w/h) below which a response has decayed (1 um on a 1 mm panel)."""
SHRINKING = 0.98
"""Last-quarter over previous-quarter amplitude below which a response is still decaying."""


def classify(t: np.ndarray, w: np.ndarray) -> str:
    """``decay`` | ``lco`` | ``divergent`` of a stretch of response ``w`` (w/h).

    ``divergent``: non-finite or beyond :data:`DIVERGENCE_W_OVER_H` (outside plate theory);
    ``decay``: the oscillation (half peak-to-peak) of the last quarter below
    :data:`DECAYED_W_OVER_H` or shrinking against the quarter before; else ``lco`` (a steady,
    growing-to-bounded or irregular sustained oscillation: von Karman stiffening bounds it).
    """
    if len(w) == 0 or not np.all(np.isfinite(w)) or np.max(np.abs(w)) > DIVERGENCE_W_OVER_H:
        return "divergent"
    n = len(w) // 4
    if n < 2:
        return "decay" if np.ptp(w) / 2 < DECAYED_W_OVER_H else "lco"
    a1, a0 = np.ptp(w[-n:]) / 2, np.ptp(w[-2 * n:-n]) / 2
    return "decay" if a1 < DECAYED_W_OVER_H or a1 < SHRINKING * a0 else "lco"


def outcome(result, diverged: str | None = None) -> dict:
    """State, residual oscillation (w/h, last 10 cycles), peak command ratio and settling cycles
    of a run after its switch-on (the whole run for ``uncontrolled``)."""
    if diverged is not None or result is None:
        return {"state": "divergent", "amplitude_w_over_h": None, "max_command_ratio": None,
                "settling_cycles": None, "note": diverged}
    t, w = result.t, result.w_over_h
    unc = result.mode == "uncontrolled"
    after = np.ones_like(t, bool) if unc else t >= result.t_on - 1e-12
    state = classify(t[after], w[after])
    if state == "divergent":
        return outcome(None, f"|w/h| beyond {DIVERGENCE_W_OVER_H:g} or not finite")
    return {"state": state, "amplitude_w_over_h": float(result.metrics["controlled_amplitude_w_over_h"]),
            "max_command_ratio": float(result.metrics["max_command_ratio"]),
            "settling_cycles": None if unc else result.metrics.get("settling_cycles")}


def run_outcome(mode, setup, Ts, t_on, t_end, **kw) -> tuple[dict, object]:
    """:func:`run_loop` and its :func:`outcome`; a Newmark failure is a ``divergent`` outcome."""
    try:
        r = run_loop(mode, setup, Ts, t_on, t_end, **kw)
    except (NewmarkError, FloatingPointError, np.linalg.LinAlgError) as e:
        return outcome(None, f"{type(e).__name__}: {e}"), None
    return outcome(r), r
