"""The saturated switch-on run: a law switched on into the uncontrolled panel's limit cycle.

The envelope (harness/envelope.py) judges an active law by the run that matters in flight: the
panel runs uncontrolled from the standard disturbance until ``t_on`` (it settles into its limit
cycle where it flutters), then the law is switched on, its command saturated at ``u_max``, until
``t_end`` (:func:`design.suppression.scenario`). A frozen linear loop that is stable does not
say that this run decays: the saturated loop's region of attraction may not reach the limit
cycle (docs/explanation/robust-scheduling.md). The schedule's design uses this run
(:mod:`design.schedule`):

* in the candidate choice at every grid node where the uncontrolled panel flutters: the
  admissible candidates whose run decays are preferred (:func:`SwitchOn.verdicts`);
* in ``grid = "auto"``'s verification: the blended law's run at the cell midpoints where the
  panel flutters (:func:`design.schedule.verify_switch_on`).

The runs are the harness's compiled plant and loop with the law as a Python reference
(:class:`design.control_law.ActiveLaw`, double), stepped in batches by the same kernel the
envelope uses, on one BLAS thread (the envelope worker's arithmetic). Design does not import the
harness: the caller passes the ``runner`` (:data:`Runner`; the workflow passes
:func:`flutterquell.workflow.switch_on_runner`). A saturated limit cycle is sensitive to
the last bits, so a verdict is asked of two switch-on phases (:data:`PHASES`): the envelope's
``t_on`` and one a quarter of a mode-1 period later.
"""
from __future__ import annotations

import time
from typing import Callable

import numpy as np

from . import response, suppression
from .simulate import ReducedSetup

PHASES = (0.0, 0.25)
"""Switch-on times tried: ``t_on`` (the envelope's) and ``t_on`` + 0.25 mode-1 periods (the same
window length after it)."""
BATCH = 16
"""Runs stepped together by the batched kernel (one call)."""

Runner = Callable[[str, list, "list | None", list], list]
"""``runner(mode, runs, laws, sensors) -> [outcome dict]``: the closed-loop runs of ``mode``
("uncontrolled" | "active"), each run a dict (``setup``, ``Ts``, ``t_on``, ``t_end``, and for
the uncontrolled runs ``linear_radius``), ``laws`` the active laws (one per run, or None); an
outcome has at least ``state``. It raises :class:`design.response.ResponseBug` for a run its
classifier refuses."""


class SwitchOn:
    """The switch-on runs of one schedule design: the uncontrolled outcome of every (lam, T)
    kept (by point), the law runs batched. ``seconds``: wall time spent in runs; ``runs``: how many.

    ``at(lam, T)``: the setup at an operating point (:func:`design.schedule.at_point`);
    ``radius(lam, T)``: the uncontrolled linear spectral radius there, None without a static
    equilibrium (the trend decides); ``runner``: :data:`Runner`. :func:`design.schedule.switch_on_runs`
    builds one for a schedule's design."""

    def __init__(self, Ts: float, sensors, u_max: float, runner: Runner, at: Callable, radius: Callable,
                 phases=PHASES):
        self.Ts, self.sensors, self.u_max = float(Ts), list(sensors or []), float(u_max)
        self.runner, self.at, self.radius = runner, at, radius
        self.phases = tuple(phases)
        self._unc: dict = {}
        self.seconds, self.runs = 0.0, 0

    def window(self, sp: ReducedSetup, phase: float = 0.0) -> tuple[float, float]:
        """(t_on, t_end) of the run switched on ``phase`` mode-1 periods after the envelope's t_on."""
        sc = suppression.scenario(sp, self.Ts)
        shift = phase * 2 * np.pi / float(sp.rom.omega[0])
        shift = round(shift / self.Ts) * self.Ts          # a whole number of law periods
        return sc.t_on + shift, sc.t_end + shift

    def _engine(self, mode: str, runs: list, laws=None) -> list:
        """The outcomes of ``runs`` (batched; a run the classifier refuses,
        :class:`design.response.ResponseBug`, is run alone and its state is "unclassified":
        not a decay)."""
        t0 = time.perf_counter()
        out = []

        def batch(part, lw):
            for law in lw or []:
                law.reset()
            return list(self.runner(mode, part, lw, self.sensors))
        for k in range(0, len(runs), BATCH):
            part, lw = runs[k:k + BATCH], None if laws is None else laws[k:k + BATCH]
            try:
                out += batch(part, lw)
            except response.ResponseBug as e:
                for i in range(len(part)):
                    try:
                        out += batch(part[i:i + 1], None if lw is None else lw[i:i + 1])
                    except response.ResponseBug:
                        out.append({"state": "unclassified", "note": str(e)})
        self.seconds += time.perf_counter() - t0
        self.runs += len(runs)
        return out

    def uncontrolled(self, points) -> list[dict]:
        """The uncontrolled outcome (``state``, ``amplitude_w_over_h``) of each (lam, T) up to
        the envelope's t_on, from the standard disturbance; batched for the points not yet run."""
        keys = [(float(lam), float(T)) for lam, T in points]
        todo = [k for k in dict.fromkeys(keys) if k not in self._unc]
        if todo:
            runs = []
            for k in todo:
                sp = self.at(*k)
                t_on, _ = self.window(sp)
                runs.append({"setup": sp, "Ts": self.Ts, "t_on": t_on, "t_end": t_on, "linear_radius": self.radius(*k)})
            for k, o in zip(todo, self._engine("uncontrolled", runs)):
                self._unc[k] = o
        return [self._unc[k] for k in keys]

    def flutters(self, lam: float, T: float) -> bool:
        """The uncontrolled panel at (lam, T) does not decay (limit cycle, or divergent)."""
        return self.uncontrolled([(lam, T)])[0]["state"] != "decay"

    def states(self, cases: list, phase: float = 0.0) -> list[str]:
        """The state (decay | lco | divergent) of each ``(lam, T, law)`` switched on at ``phase``
        (``law``: a :class:`design.control_law.ActiveLaw`, saturated at ``u_max``)."""
        runs, laws = [], []
        for lam, T, law in cases:
            sp = self.at(lam, T)
            t_on, t_end = self.window(sp, phase)
            law.u_max = self.u_max
            runs.append({"setup": sp, "Ts": self.Ts, "t_on": t_on, "t_end": t_end})
            laws.append(law)
        return [o["state"] for o in self._engine("active", runs, laws)] if runs else []

    def verdicts(self, lam: float, T: float, laws: list) -> list[tuple]:
        """Per law at (lam, T) the states of its runs: the first phase for every law, each
        further phase only for the laws that decayed at every earlier one (the rest are out)."""
        out = [[] for _ in laws]
        alive = list(range(len(laws)))
        for ph in self.phases:
            if not alive:
                break
            for k, st in zip(alive, self.states([(lam, T, laws[k]) for k in alive], ph)):
                out[k].append(st)
            alive = [k for k in alive if out[k][-1] == "decay"]
        return [tuple(o) for o in out]


def failures(states: tuple, phases: int) -> int:
    """How many of ``phases`` switch-on runs did not decay (a phase not run counts as failed)."""
    return phases - sum(s == "decay" for s in states)
