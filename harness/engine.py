"""The one place the envelope and the campaigns choose the closed-loop engine.

``engine="c"`` (default): the compiled plant + loop of :mod:`harness.plant.cloop` with the firmware
linked in (pass the :class:`harness.build.Firmware`); a divergence or a Newton failure is a
result with ``state == "divergent"``, mapped to the ``divergent`` outcome here.
``engine="python"``: the numpy loop of :mod:`harness.loop` (the firmware is called through its
cffi wrappers) stepping the same compiled plant (``plant="c"``, the default: both engines then
do the same floating-point operations and agree bit for bit, the ADC scenarios included), or
the numpy reference plant (``plant="numpy"``: equal to round-off; see
docs/explanation/sil-engine-agreement.md); a :class:`NewmarkError` is the divergent outcome.

A campaign's sensor dropout (``dropout = (input j, k0, k1)``: input j reads exactly 0 for the
law's samples [k0, k1) after the switch-on, after noise and ADC) is a field of the C loop's
configuration (no Python callback per sample); the numpy loop wraps the firmware
(:class:`Dropout`). The envelope and campaign code call nothing else.
"""
from __future__ import annotations

import numpy as np
from flutterquell.design import response
from flutterquell.design.newmark import NewmarkError
from flutterquell.design.simulate import DIVERGENCE_W_OVER_H

from . import build as fwbuild
from .plant import cloop
from . import loop as pyloop

MODES = ("uncontrolled", "active", "passive", "passive-rl")
ENGINES = ("c", "python")
DEFAULT_ENGINE = "c"


def run_loop(mode: str, setup, Ts: float, t_on: float, t_end: float, firmware=None, sensors=None,
             path=None, ideal=None, dropout=None, engine: str = DEFAULT_ENGINE, plant: str = "c",
             schedule=None):
    """One closed-loop run: a ``LoopResult`` (firmware in the loop; ``passive-rl`` = ideal
    circuits ``ideal = [(R, L)]``; ``uncontrolled`` = the short-circuited panel for ``t_end``).

    ``firmware``: a :class:`harness.build.Firmware` (linked into the C loop; its cffi
    Controller / Shunt for the numpy loop) or any law with ``reset()`` / ``step(y)``.
    The C engine returns a :class:`harness.plant.cloop.CompiledResult` (``state``, ``fail_t``).
    ``plant``: the python engine's plant, one of :data:`harness.loop.PLANTS` (the C engine's is "c").
    ``schedule``: active, a gain-scheduled firmware's scheduling inputs ``(lambda, T)`` (readings,
    NaN = flagged invalid; :mod:`harness.schedule_inputs`); None: the setup's operating point. A
    fixed-gain firmware ignores them; the result's ``schedule_status`` holds the status bits.
    """
    if mode not in MODES:
        raise ValueError(f"mode: must be one of {MODES}, got {mode!r}")
    if engine not in ENGINES:
        raise ValueError(f"engine: must be one of {ENGINES}, got {engine!r}")
    if plant not in pyloop.PLANTS:
        raise ValueError(f"plant: must be one of {pyloop.PLANTS}, got {plant!r}")
    if engine == "c":
        if plant != "c":
            raise ValueError(f"plant: the c engine steps the compiled plant, got {plant!r}")
        return _run_c(mode, setup, Ts, t_on, t_end, firmware, sensors, path, ideal, dropout, schedule)
    return _run_python(mode, setup, Ts, t_on, t_end, firmware, sensors, path, ideal, dropout, plant, schedule)


def _run_c(mode, setup, Ts, t_on, t_end, firmware, sensors, path, ideal, dropout, schedule=None):
    from .plant.setup import DesignPlant
    dp = DesignPlant(setup.case, setup, list(sensors or []), Ts, Ts, list(ideal or []), t_on, t_end)
    fw, law = (firmware, None) if isinstance(firmware, fwbuild.Firmware) else (None, firmware)
    if mode == "passive-rl":
        return cloop.run_scenario(dp, None, cloop.ScenarioConfig("ideal", Ts, t_on, t_end, shunts=list(ideal)))
    if mode == "passive":
        return cloop.run_scenario(dp, fw, cloop.ScenarioConfig("shunt", Ts, t_on, t_end, path=path), law=law)
    if mode == "uncontrolled":                    # the law is never stepped (switch-on at t_end)
        if fw is not None and not fwbuild.laws(fw.manifest)[0]:
            fw = None                             # a passive-only firmware has no controller to hold
        if fw is None and law is None:
            law = _Off(setup.rom.n_patches)
        r = cloop.run_scenario(dp, fw, cloop.ScenarioConfig("active", Ts, t_end, t_end), law=law)
        r.mode = "uncontrolled"
        return r
    sc = cloop.ScenarioConfig("active", Ts, t_on, t_end, path=path, dropout=_dropout(dropout), schedule=schedule)
    return cloop.run_scenario(dp, fw, sc, law=law)


def _dropout(d):
    """``(j, k0, k1)`` or None (no sensor, or an empty interval)."""
    if d is None or d[0] is None or d[2] <= d[1]:
        return None
    return tuple(int(v) for v in d)


def _run_python(mode, setup, Ts, t_on, t_end, firmware, sensors, path, ideal, dropout, plant, schedule=None):
    if isinstance(firmware, fwbuild.Firmware):
        firmware = firmware.controller() if mode in ("active", "uncontrolled") else firmware.shunt()
    if mode == "active":
        d = _dropout(dropout)
        law = firmware if d is None else Dropout(firmware, *d)
        return pyloop.run_active(setup, sensors, law, Ts, t_on, t_end, path=path, plant=plant, schedule=schedule)
    if mode == "passive":
        return pyloop.run_shunt(setup, firmware, Ts, t_on, t_end, path=path, plant=plant)
    if mode == "passive-rl":
        return pyloop.run_shunt(setup, None, Ts, t_on, t_end, ideal=ideal, plant=plant)
    r = pyloop.run_active(setup, sensors, _Off(setup.rom.n_patches), Ts, t_end, t_end, plant=plant)
    r.mode = "uncontrolled"
    return r


class _Off:
    """A firmware that never commands (the loop's uncontrolled stretch is all there is)."""

    def __init__(self, n):
        self.u = np.zeros(n)

    def reset(self):
        pass

    def step(self, y):
        return self.u


class Dropout:
    """Firmware wrapper (numpy loop): reading ``sensor`` is 0 for the law's steps [k0, k1)."""

    def __init__(self, fw, sensor, k0, k1):
        self.fw, self.sensor, self.k0, self.k1, self.k = fw, sensor, k0, k1, 0

    def reset(self):
        self.fw.reset()
        self.k = 0

    def set_operating_point(self, *args, **kw):
        if hasattr(self.fw, "set_operating_point"):
            self.fw.set_operating_point(*args, **kw)

    def step(self, y):
        if self.sensor is not None and self.k0 <= self.k < self.k1:
            y = np.array(y, float)
            y[self.sensor] = 0.0
        self.k += 1
        return self.fw.step(y)


def classify(t: np.ndarray, w: np.ndarray, linear_radius: float | None = None) -> str:
    """``decay`` | ``lco`` | ``divergent`` of a stretch of response ``w`` (w/h): the one
    classifier, :func:`flutterquell.design.response.classify` (the fitted trend over the last
    stretch; ``linear_radius``, the loop's spectral radius per sample, where the response is tiny)."""
    return response.check(response.classify(t, w, linear_radius=linear_radius), where="loop").state


def outcome(result, diverged: str | None = None, linear_radius: float | None = None) -> dict:
    """State, residual oscillation (w/h, last 10 cycles), peak command ratio and settling cycles
    of a run after its switch-on (the whole run for ``uncontrolled``); a compiled run that
    stopped divergent (``state == "divergent"``) is the ``divergent`` outcome. ``linear_radius``:
    the spectral radius per sample of the run's linear loop, which decides a tiny response."""
    if diverged is None and result is not None and getattr(result, "state", "ok") == "divergent":
        diverged = f"{result.reason or 'divergent'} at t = {result.fail_t:.6g} s"
    if diverged is not None or result is None:
        return {"state": "divergent", "amplitude_w_over_h": None, "max_command_ratio": None,
                "settling_cycles": None, "note": diverged}
    t, w = result.t, result.w_over_h
    unc = result.mode == "uncontrolled"
    after = np.ones_like(t, bool) if unc else t >= result.t_on - 1e-12
    amp = float(result.metrics["controlled_amplitude_w_over_h"])
    v = response.check(response.classify(t[after], w[after], linear_radius=linear_radius), amp,
                       where=f"{result.mode} run")
    if v.state == "divergent":
        return outcome(None, f"|w/h| beyond {DIVERGENCE_W_OVER_H:g} or not finite")
    return {"state": v.state, "amplitude_w_over_h": amp, "growth_per_cycle": v.growth_per_cycle, "growing": v.growing,
            "verdict_method": v.method, "max_command_ratio": float(result.metrics["max_command_ratio"]),
            "settling_cycles": None if unc else result.metrics.get("settling_cycles")}


def run_outcome(mode, setup, Ts, t_on, t_end, linear_radius: float | None = None, **kw) -> tuple[dict, object]:
    """:func:`run_loop` and its :func:`outcome` (``linear_radius``: see :func:`outcome`); a
    divergent run (a Newmark failure, a compiled run stopped divergent) is a ``divergent``
    outcome and no result."""
    try:
        r = run_loop(mode, setup, Ts, t_on, t_end, **kw)
    except (NewmarkError, FloatingPointError, np.linalg.LinAlgError) as e:
        return outcome(None, f"{type(e).__name__}: {e}"), None
    o = _with_status(mode, outcome(r, linear_radius=linear_radius), r)
    return o, (None if o["state"] == "divergent" else r)


def _with_status(mode: str, o: dict, r) -> dict:
    """``o`` with the scheduling status bits of a gain-scheduled firmware's run (active mode)."""
    if mode == "active" and getattr(r, "schedule_status", None) is not None:
        from .schedule_inputs import status_names
        o["schedule_status"] = int(r.schedule_status)
        o["schedule_status_bits"] = status_names(r.schedule_status)
    return o


def run_outcomes(mode: str, runs: list, firmware=None, sensors=None, engine: str = DEFAULT_ENGINE,
                 shared: dict | None = None, laws: list | None = None) -> list:
    """:func:`run_outcome` for several runs of one ``mode`` at once: ``runs`` is a list of dicts
    with ``setup``, ``Ts``, ``t_on``, ``t_end`` and optionally ``path``, ``ideal``, ``dropout``,
    ``schedule`` (the scheduling inputs) and ``linear_radius`` (as :func:`run_outcome`).

    The compiled engine steps them together (:func:`harness.cloop.run_scenarios`: B firmware
    states and B plants, each run its own reduced model, flight condition and timing; runs with
    another law period go to another batch); a run's numbers are those it has alone, to the last
    bit. The numpy engine runs them one after another. Returns [(outcome, result)] in order.

    ``laws``: instead of ``firmware``, one Python law per run (``reset()`` / ``step(y)``, e.g.
    :class:`design.control_law.ActiveLaw`; the candidates of a schedule node, :mod:`design.switch_on`).

    ``shared`` (compiled engine; a dict the caller keeps for calls on the same setups): the
    shunt modes' uncontrolled phase before t_on, which "passive" and "passive-rl" runs of the
    same setups, flight condition, t_on and period have in common, is run once and kept there
    (:func:`harness.plant.cloop.run_pre_phase`); the results are the same bits as without it.
    """
    if laws is not None and (firmware is not None or len(laws) != len(runs)):
        raise ValueError("run_outcomes: laws needs one law per run and no firmware")
    if mode not in MODES:
        raise ValueError(f"mode: must be one of {MODES}, got {mode!r}")
    if engine != "c" or not runs:
        return [run_outcome(mode, r["setup"], r["Ts"], r["t_on"], r["t_end"],
                            firmware=firmware if laws is None else laws[i], sensors=sensors,
                            path=r.get("path"), ideal=r.get("ideal"), dropout=r.get("dropout"), engine=engine,
                            schedule=r.get("schedule"), linear_radius=r.get("linear_radius"))
                for i, r in enumerate(runs)]
    out: list = [None] * len(runs)
    groups: dict = {}
    for i, r in enumerate(runs):
        groups.setdefault(float(r["Ts"]), []).append(i)
    for Ts, idx in groups.items():
        for i, res in zip(idx, _run_c_batch(mode, [runs[i] for i in idx], Ts, firmware, sensors, shared,
                                            None if laws is None else [laws[i] for i in idx])):
            if isinstance(res, Exception):
                out[i] = (outcome(None, f"{type(res).__name__}: {res}"), None)
            else:
                o = _with_status(mode, outcome(res, linear_radius=runs[i].get("linear_radius")), res)
                out[i] = (o, None if o["state"] == "divergent" else res)
    return out


def _run_c_batch(mode, runs, Ts, firmware, sensors, shared=None, laws=None):
    from .plant.setup import DesignPlant
    fw, law = (firmware, None) if isinstance(firmware, fwbuild.Firmware) else (None, firmware)
    dps, scs = [], []
    for r in runs:
        s = r["setup"]
        dps.append(DesignPlant(s.case, s, list(sensors or []), Ts, Ts, list(r.get("ideal") or []),
                               r["t_on"], r["t_end"]))
        if mode == "passive-rl":
            scs.append(cloop.ScenarioConfig("ideal", Ts, r["t_on"], r["t_end"], shunts=list(r["ideal"])))
        elif mode == "passive":
            scs.append(cloop.ScenarioConfig("shunt", Ts, r["t_on"], r["t_end"], path=r.get("path")))
        elif mode == "uncontrolled":
            scs.append(cloop.ScenarioConfig("active", Ts, r["t_end"], r["t_end"]))
        else:
            scs.append(cloop.ScenarioConfig("active", Ts, r["t_on"], r["t_end"], path=r.get("path"),
                                            dropout=_dropout(r.get("dropout")), schedule=r.get("schedule")))
    if shared is not None and (mode == "passive-rl" or (mode == "passive" and fw is not None)):
        return _run_shared_pre(mode, dps, scs, fw, shared)
    if mode == "passive-rl":
        res = cloop.run_scenarios(dps, None, scs)
    else:
        if mode == "uncontrolled" and fw is not None and not fwbuild.laws(fw.manifest)[0]:
            fw = None
        if laws is None and fw is None and law is not None and len(runs) > 1:
            raise ValueError("run_outcomes: one Python law cannot serve several runs (its state); pass a Firmware")
        if laws is None and fw is None:
            laws = [law if law is not None else _Off(r["setup"].rom.n_patches) for r in runs]
        res = cloop.run_scenarios(dps, fw, scs, laws=laws)
    if mode == "uncontrolled":
        for r in res:
            r.mode = "uncontrolled"
    return res


def _run_shared_pre(mode, dps, scs, fw, shared: dict) -> list:
    """A shunt mode's batch from the pre phase kept in ``shared`` (run and kept on first use):
    lanes that failed before switch-on are divergent (as one run), the others start at k_on."""
    key = cloop.pre_phase_key(dps, scs)
    hit = shared.get(key)
    if hit is None or any(a is not b.setup for a, b in zip(hit[0], dps)):
        hit = shared[key] = ([dp.setup for dp in dps], cloop.run_pre_phase(dps, scs))
    pre = hit[1]
    npch = dps[0].setup.rom.n_patches
    out: list = [None] * len(dps)
    alive = [i for i in range(len(dps)) if pre.status[i] == 0]
    for i in range(len(dps)):
        if pre.status[i] != 0:
            out[i] = pre.failed(i, scs[i], npch)
    if alive:
        sub = cloop.PrePhase(cloop.pre_phase_key([dps[i] for i in alive], [scs[i] for i in alive]),
                             *(a[alive] for a in (pre.handover, pre.t, pre.w_over_h, pre.status, pre.periods_done,
                                                  pre.fail_step, pre.fail_t)))
        got = cloop.run_scenarios([dps[i] for i in alive], None if mode == "passive-rl" else fw,
                                  [scs[i] for i in alive], pre_phase=sub)
        for i, r in zip(alive, got):
            out[i] = r
    return out
