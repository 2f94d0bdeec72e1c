"""Software-in-the-loop scenarios of a design folder, their pass criteria and results.json.

A design folder holds ``design.json`` (with the case text, patch elements, basis, sensors,
shunts and scenario times, so the nonlinear plant is rebuilt from it alone and nothing is
re-designed: :mod:`harness.plant.setup`) and ``firmware/`` (the generated C). Each scenario runs the firmware
against the nonlinear reduced plant (:mod:`harness.loop`) and is judged by a criterion from
the paper's claims:

* ``complete``: the oscillation (half peak-to-peak over the last 10 cycles) below 1 % of the
  uncontrolled limit cycle's — "completely suppressed" (a heated panel keeps its static
  thermal deflection, which is not flutter);
* ``oscillation reduction >= X``: the oscillation (half peak-to-peak over the last 10 cycles,
  about the mean) reduced by at least the paper's figure minus 10 points (60 % at T0 = 20 °C,
  30 % at 30 °C: the firmware must do at least what the paper claims). A heated panel's peak
  includes its static thermal deflection, which no shunt removes; it is reported separately
  as ``static_w_over_h`` (the mean of the last 10 cycles);
* ``robust``: with sensor noise, 12-bit ADC quantisation and a one-sample delay, or with the
  actuator limited to half its range, the oscillation below 5 % of the uncontrolled one;
* ``equivalent``: the synthetic inductor reproduces the ideal R–L circuit: the same end
  state (oscillation within 1 % of the uncontrolled amplitude) and the same settling time to
  5 % (within 25 % or 3 cycles). (A point-by-point comparison is meaningless for the strongly
  nonlinear transient out of a large limit cycle, where tiny differences change the path.)
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from flutterquell.codegen import reference
from flutterquell.design import design_file
from flutterquell.design.paper import PASSIVE_REDUCTION_PERCENT
from flutterquell.design.suppression import PASSIVE_WINDOW, envelope, has_limit_cycle, settle_index, settled_within

from . import loop, ramp
from .plant import setup as plant_setup

UNITS = {"time": "s (t_on_s, t_end_s, duration_s, controlled_window_s, sample_period_s, *_time_s)",
         "rate": "Hz (sample_rate_hz: the firmware's rate in the scenario)",
         "w_over_h": "deflection over the panel thickness h (dimensionless)",
         "command": "active: u = V / V_max per patch; passive: shunt current in A",
         "temperature": "K (temperature amplitudes and differences)"}
"""The units of results.json, stated once (its ``units`` key)."""
ENGINES = ("c", "python")
"""Loop engines: the compiled plant and loop (default), or the numpy loop with the firmware's cffi
wrappers stepping the same compiled plant (``plant="numpy"`` in :func:`run_scenarios`: the numpy
reference plant instead, equal to round-off only; see docs/explanation/sil-engine-agreement.md)."""


@dataclass
class Scenario:
    """One SIL scenario's result: its name, mode, criterion, loop result, verdict and extra fields."""

    name: str
    mode: str
    criterion: str
    result: loop.LoopResult
    passed: bool
    extra: dict

    def to_json(self) -> dict:
        m = self.result.metrics
        d = {"name": self.name, "mode": self.mode,
             "uncontrolled_peak_w_over_h": m["uncontrolled_peak_w_over_h"],
             "controlled_peak_w_over_h": m["controlled_peak_w_over_h"],
             "reduction_percent": m["reduction_percent"],
             "max_command_ratio": m["max_command_ratio"],
             "passed": bool(self.passed), "criterion": self.criterion,
             "uncontrolled_amplitude_w_over_h": m["uncontrolled_amplitude_w_over_h"],
             "controlled_amplitude_w_over_h": m["controlled_amplitude_w_over_h"],
             "static_w_over_h": m["static_w_over_h"],
             "amplitude_reduction_percent": m["amplitude_reduction_percent"],
             "state": m.get("controlled_state"), "growth_per_cycle": m.get("controlled_growth_per_cycle"),
             "uncontrolled_state": m.get("uncontrolled_state"),
             "t_on_s": float(self.result.t_on), "t_end_s": float(self.result.t[-1]) if len(self.result.t) else None,
             "settled_within_window": settled_within(m, float(self.result.t_on),
                                                     float(self.result.t[-1]) if len(self.result.t) else 0.0),
             "plant_time_s": self.result.plant_time_s, "firmware_time_s": self.result.firmware_time_s}
        d.update(self.extra)
        if not has_limit_cycle(m):
            d["note"] = ("no limit cycle to suppress: the uncontrolled panel decays at this design's flow, "
                         "so no suppression is shown")
        if getattr(self.result, "state", "ok") != "ok":
            d.update({"state": self.result.state, "divergent_step": self.result.fail_step,
                      "divergent_t_s": self.result.fail_t, "divergent_reason": self.result.reason})
        return d


def timing(Ts: float, t_on: float, t_end: float) -> dict:
    """A scenario's durations (s) and rate (Hz), recorded in results.json: the uncontrolled
    stretch ``[0, t_on)``, the controlled window ``[t_on, t_end]``, the firmware sample rate."""
    return {"t_on_s": float(t_on), "t_end_s": float(t_end), "duration_s": float(t_end),
            "controlled_window_s": float(t_end - t_on), "sample_period_s": float(Ts),
            "sample_rate_hz": float(1.0 / Ts)}


def load_setup(design: dict):
    """``(case, reduced setup)`` of a design, rebuilt from design.json (:mod:`harness.plant.setup`)."""
    dp = plant_setup.load(design)
    return dp.case, dp.setup


def _complete(m, frac=0.01):
    """Suppressed: a limit cycle to suppress, and the oscillation after below ``frac`` of it."""
    return has_limit_cycle(m) and m["controlled_amplitude_w_over_h"] < frac * m["uncontrolled_amplitude_w_over_h"]


def passive_criterion(claim: float | None, m: dict) -> tuple[str, bool]:
    """The passive scenario's criterion and verdict: complete, or the paper's claim on the oscillation.

    ``claim`` is the paper's peak reduction (percent) or None where it claims complete
    suppression. The oscillation (not the peak, which holds the static thermal deflection)
    must drop by at least ``claim - 10`` percent.
    """
    if claim is None:
        return "complete: oscillation < 1 % of the uncontrolled", bool(_complete(m))
    crit = f"oscillation reduction >= {claim - 10:.0f} % (paper: about {claim:.0f} %)"
    return crit, bool(has_limit_cycle(m) and m["amplitude_reduction_percent"] >= claim - 10.0)


def run_scenarios(design: dict, active_fw, shunt_fw_factory, quick: bool = False, progress=None,
                  firmware=None, engine: str = "c", plant: str = "c", ramps: bool = True) -> list[Scenario]:
    """All scenarios of one design. ``shunt_fw_factory(Ts)`` builds the shunt firmware at Ts.

    ``firmware`` (a :class:`harness.build.Firmware`) with ``engine="c"`` (the default) runs
    every scenario in C (:mod:`harness.plant.cloop`: the compiled plant with that firmware linked
    in; ``active_fw`` and ``shunt_fw_factory`` are then unused); ``engine="python"`` or no
    ``firmware`` runs the numpy loop (:mod:`harness.loop`) with the firmware objects, stepping
    ``plant`` (:data:`harness.loop.PLANTS`: "c" the compiled plant, "numpy" the reference).
    A gain-scheduled design adds its ramp scenarios (:func:`ramp_scenarios`, unless ``quick`` or
    ``ramps=False``): ``active_fw`` on the numpy reference plant whatever the engine (the compiled
    plant holds one operating point), 2.5 s each.
    """
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {ENGINES}, got {engine!r}")
    if plant not in loop.PLANTS:
        raise ValueError(f"plant must be one of {loop.PLANTS}, got {plant!r}")
    say = progress or (lambda msg: None)
    dp = design_plant(design)
    run = _Runner(dp, active_fw, shunt_fw_factory, firmware if engine == "c" else None, engine, plant)
    out = []

    if design.get("active") is not None:
        out += _active_scenarios(run, dp, quick, say)
        if not quick and ramps:
            out += ramp_scenarios(design, active_fw, say)
    if design.get("shunts"):
        out += _passive_scenarios(run, dp, design["case"]["name"], quick, say)
    return out


def _active_scenarios(run, dp, quick: bool, say) -> list:
    """The active law's scenarios: nominal; with noise, ADC and delay; with half the actuator range."""
    rom, sensors = dp.setup.rom, dp.sensors
    out = []
    say("active")
    r = run.active()
    t_act = timing(dp.Ts, dp.t_on, dp.t_end)
    out.append(Scenario("active", "active", "complete: oscillation < 1 % of the uncontrolled", r,
                        _complete(r.metrics), dict(t_act)))

    if not quick:
        say("active with noise, 12-bit ADC and one-sample delay")
        amp = r.metrics["uncontrolled_amplitude_w_over_h"] + abs(r.metrics["static_w_over_h"])
        sig = np.array([s.sigma for s in sensors])
        # full scale: twice the largest reading of the uncontrolled limit cycle, per sensor
        fs = np.array([2.0 * max(amp, 0.05) * rom.h * (1.0 if s.kind == "displacement" else
                      (2 * np.pi * 150 if s.kind == "velocity" else (2 * np.pi * 150) ** 2)) for s in sensors])
        path = loop.SensorPath(noise=sig, adc_bits=12, full_scale=fs, delay=1, seed=1)
        r2 = run.active(path=path)
        out.append(Scenario("active-noise-adc-delay", "active", "robust: oscillation < 5 % of the uncontrolled",
                            r2, _complete(r2.metrics, 0.05), {**t_act, "adc_bits": 12, "delay_samples": 1}))
        say("active with the actuator limited to half range")
        r3 = run.active(u_limit=0.5)
        out.append(Scenario("active-half-saturation", "active", "robust: oscillation < 5 % of the uncontrolled",
                            r3, _complete(r3.metrics, 0.05), {**t_act, "u_limit": 0.5}))

    return out


RAMP_CRITERION = ("holds: the operating point ramps 0.6 -> 1.6 x the design's over 2 s with the scheduling "
                  "input following it; no divergence and the oscillation over the last 0.2 s below 0.01 h")
RAMP_SKIPPED = ("fixed-gain design (no design.json schedule): ramp-lambda and ramp-temperature are the "
                "scheduled law's scenarios (its input follows the ramp); a fixed-gain law has no input to follow")


class RampScenario(Scenario):
    """A ramp scenario (:mod:`harness.ramp`): the law runs from t = 0 against the standard 0.01 h
    disturbance; "uncontrolled" peak is that start, "controlled" the last 0.2 s."""

    def to_json(self) -> dict:
        e = self.extra
        fin = e.get("final_amplitude_w_over_h")
        start = ramp.PASS_W_OVER_H
        last = self.result.w_over_h[self.result.t > self.result.t[-1] - ramp.JUDGE_S] if len(self.result.t) else []
        last = np.abs(np.asarray(last, float))
        # a divergent run stops at |w| > 20 h (or a non-finite w): its peak is reported as that limit
        peak = float(np.max(last)) if len(last) and np.all(np.isfinite(last)) else 20.0
        fin = fin if fin is not None else peak
        d = {"name": self.name, "mode": "active", "criterion": self.criterion, "passed": bool(self.passed),
             "state": e.get("state"), "uncontrolled_peak_w_over_h": start,
             "controlled_peak_w_over_h": peak, "reduction_percent": 100.0 * (1.0 - fin / start),
             "max_command_ratio": float(e.get("max_command_ratio", 0.0)),
             "final_amplitude_w_over_h": fin, "peak_w_over_h": e.get("peak_w_over_h"),
             "lambda_end": e.get("lambda_end"), "temperature_end_K": e.get("temperature_end"),
             "t_on_s": 0.0, "t_end_s": float(self.result.t[-1]) if len(self.result.t) else None,
             "plant": "numpy reference plant, piecewise constant over 10 ms segments (the compiled plant holds "
                      "one operating point), with the firmware through cffi",
             "note": "the law runs from t = 0 against the standard 0.01 h mode-1 disturbance (the "
                     "'uncontrolled' peak); the scheduling input follows the ramp segment by segment"}
        if e.get("note"):
            d["divergent_reason"] = e["note"]
        if e.get("diagnosis"):          # a failed ramp says why, with numbers (harness.ramp.diagnose)
            d["diagnosis"] = e["diagnosis"]
        return d


def ramp_scenarios(design: dict, law, say=None) -> list:
    """``ramp-lambda`` and ``ramp-temperature`` of a gain-scheduled design, the law (the firmware
    through cffi, or a Python law) getting the ramp's operating point; a fixed-gain design has
    none (:data:`RAMP_SKIPPED`), and a law without ``set_operating_point`` (e.g. the fixed-gain
    reference the signal-range measurement records) has no input to follow: none either."""
    if design.get("schedule") is None or law is None or not hasattr(law, "set_operating_point"):
        return []
    from . import operating_point
    say = say or (lambda msg: None)
    nominal = operating_point.load_nominal(Path("."), design)
    out = []
    for name in ramp.SCENARIOS:
        say(name)
        o = ramp.run_nominal(nominal, law, name, keep=True)
        t, w, u = o.pop("history")
        res = loop.LoopResult("active", t, w, u, 0.0, {})
        out.append(RampScenario(name, "active", RAMP_CRITERION, res, bool(o["passed"]), o))
    return out


def _passive_scenarios(run, dp, case_name: str, quick: bool, say) -> list:
    """The shunts' scenarios: the synthetic inductor; against the ideal R-L circuit."""
    t_on, t_end = dp.t_on, dp.t_end
    out = []
    ideal = dp.shunts
    t_end_p = t_on + PASSIVE_WINDOW * (t_end - t_on)     # the one window rule (design/suppression.py)
    Tsh = dp.Ts_shunt
    say(f"passive: synthetic inductor at {1 / Tsh:.0f} Hz")
    rp = run.shunt(Tsh, t_on, t_end_p)
    claim = PASSIVE_REDUCTION_PERCENT.get(case_name)
    crit, ok = passive_criterion(claim, rp.metrics)
    t_pas = timing(Tsh, t_on, t_end_p)
    out.append(Scenario("passive", "passive", crit, rp, ok, {**t_pas, "paper_reduction_percent": claim}))

    if not quick:
        say("passive: ideal R-L circuits (reference)")
        ri = run.shunt(Tsh, t_on, t_end_p, ideal=ideal)
        amp = rp.metrics["uncontrolled_amplitude_w_over_h"]
        period = 1.0 / (rp.metrics["lco_frequency_hz"] or 100.0)
        ea, eb = envelope(rp.t, rp.w_over_h, t_on, period), envelope(ri.t, ri.w_over_h, t_on, period)
        sa, sb = settle_index(ea, 0.05 * amp), settle_index(eb, 0.05 * amp)
        end_dev = abs(rp.metrics["controlled_amplitude_w_over_h"] - ri.metrics["controlled_amplitude_w_over_h"])
        same_settle = (sa is None and sb is None) or (sa is not None and sb is not None
                                                       and abs(sa - sb) <= max(3, 0.25 * sb))
        out.append(Scenario("passive-synthetic-vs-ideal", "passive",
                            "equivalent: the same end state as the ideal R-L circuit (oscillation within 1 % of "
                            "the uncontrolled amplitude) and the same settling to 5 % (within 25 % or 3 cycles)",
                            rp, bool(end_dev < 0.01 * amp and same_settle),
                            {**t_pas, "settling_cycles_synthetic": sa, "settling_cycles_ideal": sb,
                             "end_amplitude_difference_w_over_h": end_dev}))
    return out


class _Runner:
    """The scenario loops of one design: compiled (``firmware`` given) or numpy."""

    def __init__(self, dp, active_fw, shunt_fw_factory, firmware, engine, plant="c"):
        self.dp, self.active_fw, self.shunt_fw_factory = dp, active_fw, shunt_fw_factory
        self.firmware, self.engine, self.plant = firmware, engine, plant
        self._mod = None

    def _compiled(self, sc):
        from .plant import cloop
        if self._mod is None:
            self._mod = cloop.loop_module(self.firmware) if self.firmware is not None else cloop._ideal_module()
        return cloop.run_scenario(self.dp, self.firmware, sc, module=self._mod)

    def active(self, path=None, u_limit=None):
        dp = self.dp
        if self.firmware is not None:
            from .plant.cloop import ScenarioConfig
            return self._compiled(ScenarioConfig("active", dp.Ts, dp.t_on, dp.t_end, path=path, u_limit=u_limit))
        fw = _Limited(self.active_fw, u_limit) if u_limit else self.active_fw
        return loop.run_active(dp.setup, dp.sensors, fw, dp.Ts, dp.t_on, dp.t_end, path=path, plant=self.plant)

    def shunt(self, Ts, t_on, t_end, ideal=None):
        compiled = self.firmware is not None or (ideal is not None and self.engine == "c")
        if compiled:
            from .plant.cloop import ScenarioConfig
            kind = "ideal" if ideal is not None else "shunt"
            return self._compiled(ScenarioConfig(kind, Ts, t_on, t_end, shunts=ideal))
        fw = None if ideal is not None else self.shunt_fw_factory(Ts)
        return loop.run_shunt(self.dp.setup, fw, Ts, t_on, t_end, ideal=ideal, plant=self.plant)


class _Limited:
    """A firmware wrapper that limits the command further (actuator saturation scenario)."""

    def __init__(self, fw, limit):
        self.fw, self.limit = fw, limit

    def reset(self):
        self.fw.reset()

    def set_operating_point(self, *args, **kw):
        if hasattr(self.fw, "set_operating_point"):
            self.fw.set_operating_point(*args, **kw)

    def step(self, y):
        return np.clip(self.fw.step(y), -self.limit, self.limit)


def shunt_period(design: dict) -> float:
    """The synthetic inductors' sample period (s): design.json shunts[].sample_period_s (an
    active-only design: the controller's period)."""
    if not design["shunts"]:
        return float(design["active"]["sample_period_s"])
    s0 = design["shunts"][0]
    return float(s0["sample_period_s"] if "sample_period_s" in s0 else design["active"]["sample_period_s"])


_PLANT: list = []


def design_plant(design: dict):
    """The design's plant (:func:`harness.plant.setup.load`), built once per process for the
    last design asked (keyed by its content): the scenarios and the rate sweep share it."""
    key = design_file.sha256_text(design_file.dumps(design))
    if not _PLANT or _PLANT[0] != key:
        _PLANT[:] = [key, plant_setup.load(design)]
    return _PLANT[1]


def _codegen_sources() -> str:
    """sha256 of the code generator's and the design package's sources and templates (what
    derives a firmware's bytes from a design.json; part of a generated-firmware key)."""
    import hashlib

    from flutterquell import codegen, design
    h = hashlib.sha256()
    for pkg in (codegen, design):
        root = Path(pkg.__file__).parent
        for f in sorted(p for p in root.rglob("*") if p.is_file() and p.suffix in (".py", ".j2", ".h", ".c")):
            h.update(f"{pkg.__name__}/{f.relative_to(root).as_posix()}".encode() + b"\0" + f.read_bytes())
    return h.hexdigest()


def shunt_firmware_at(design: dict, Ts: float, cache_dir=None):
    """The double C synthetic inductors of ``design`` discretised for the period ``Ts`` (s):
    the same law as the reference :func:`reference_firmware` shunt at ``Ts``, in C. Generated
    for a passive-only copy of the design (the controller is not needed) and kept, with its
    cffi build, in a cache keyed by that design's content and the generator's sources
    (``cache_dir``, default ``<harness.build cache>/../rate-firmware``)."""
    import os
    import shutil
    import tempfile

    from flutterquell.codegen.generate import generate

    from . import build
    d = json.loads(json.dumps(design))
    d["active"] = None
    d.pop("schedule", None)          # the active law's gain schedule goes with it (design.files)
    for s in d["shunts"]:
        s["sample_period_s"] = Ts
    text = design_file.dumps(d)
    key = design_file.sha256_text(text + _codegen_sources())[:32]
    base = Path(cache_dir) if cache_dir is not None else build.default_cache_dir().parent / "rate-firmware"
    root = base / key
    if not (root / "firmware" / "manifest.json").is_file():
        base.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{key}.", dir=base))
        try:
            design_file.write_folder(tmp, {"design.json": text})
            generate(tmp, "double", out_dir=tmp / "firmware")
            try:
                os.replace(tmp, root)
            except OSError:                       # another process put it there first
                pass
        finally:
            if tmp.exists():
                shutil.rmtree(tmp, ignore_errors=True)
    return build.build(root / "firmware")


def rate_sweep(design: dict, shunt_fw_factory, rates=(20000, 10000, 5000, 2500), engine: str = "c",
               plant: str = "c") -> list[dict]:
    """Synthetic-shunt suppression versus its rate (plant step 5e-5 s, or the period if longer).

    ``engine="c"``: the compiled plant and loop with the double C firmware generated for each
    rate (:func:`shunt_firmware_at`; ``shunt_fw_factory`` unused); ``"python"``: the numpy
    loop stepping ``plant`` (as :func:`run_scenarios`) with ``shunt_fw_factory(Ts)`` (the
    Python reference law)."""
    dp = design_plant(design)
    setup, t_on, t_end = dp.setup, dp.t_on, dp.t_end
    t_p = t_on + PASSIVE_WINDOW * (t_end - t_on)
    rows = []
    for rate in rates:
        Ts = 1.0 / rate
        sub = max(round(Ts / 5e-5), 1)
        try:
            if engine == "c":
                from .plant import cloop
                fw = shunt_firmware_at(design, Ts)
                r = cloop.run_scenario(dp, fw, cloop.ScenarioConfig("shunt", Ts, t_on, t_p, substeps=sub))
            else:
                r = loop.run_shunt(setup, shunt_fw_factory(Ts), Ts, t_on, t_p, substeps=sub, plant=plant)
        except ValueError as e:
            rows.append({"rate_hz": rate, "error": str(e)})
            continue
        rows.append({"rate_hz": rate, "amplitude_reduction_percent": r.metrics["amplitude_reduction_percent"],
                     "suppressed": bool(_complete(r.metrics, 0.05))})
    return rows


def reference_firmware(design: dict, numeric_type: str = "double"):
    """The Python reference laws as firmware objects (active, shunt factory), with the
    firmware's input ranges and per-channel fault policy (active None in a passive-only design).

    A gain-scheduled design's active reference is the law its firmware runs
    (:class:`codegen.scheduled.ScheduledReference`: the tables follow ``set_operating_point``, the
    robust set before any), with the blend of the firmware of ``numeric_type`` (fixed point
    blends the points' K M); a fixed-gain design's is design.json ``active``."""
    if design.get("active") is None:
        active = None
    elif design.get("schedule") is not None:
        from flutterquell.codegen.scheduled import ScheduledReference
        active = ScheduledReference(design, numeric_type)
    else:
        active = reference.FirmwareController(reference.ControllerCoefficients.from_design(design))

    def shunt(Ts):
        d = json.loads(json.dumps(design))
        for s in d["shunts"]:
            s["sample_period_s"] = Ts
        return reference.ShuntCoefficients.from_design(d).law()
    return active, shunt


def write_results(design_dir, scenarios: list[Scenario], extra: dict | None = None) -> Path:
    """``DIR/sil/results.json`` and ``DIR/sil/histories.npz``, written whole."""
    import io
    res = {"units": UNITS, "scenarios": [s.to_json() for s in scenarios], **(extra or {})}
    buf = io.BytesIO()
    arrays = {}
    for s in scenarios:
        arrays[f"{s.name}_t"] = s.result.t
        arrays[f"{s.name}_w_over_h"] = s.result.w_over_h
        arrays[f"{s.name}_command"] = s.result.command
    np.savez(buf, **arrays)
    return design_file.write_folder(Path(design_dir) / "sil", {"results.json": design_file.dumps(res),
                                                                "histories.npz": buf.getvalue()})
