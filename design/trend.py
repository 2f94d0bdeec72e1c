"""The temperature trend of a two-patch design: residual oscillation over T0 (paper Figs. 14-17).

One reduced model of the case (its thermal distribution, its basis) is evaluated at each
temperature amplitude ``T0`` (°C, the case's distribution, default 0 to 40 in 5 °C steps):

* uncontrolled: the short-circuit response until ``t_on`` (oscillation = half peak-to-peak
  of the last 10 cycles, about the static thermal deflection ``static_w_over_h``);
* passive, ideal R-L circuits over the SIL's passive window (three times the active one),
  with the shunts tuned at each temperature (``passive_case``: ``tune_at = "case"`` for a
  case at that temperature), tuned once at the case's own temperature and kept
  (``passive_fixed``: one design meeting other temperatures), tuned once on the cold flat
  panel at the case's flow (``passive_cold``: ``tune_at = "cold"``), and tuned on the cold
  flat panel at ``paper_tune_lambda`` = 400 (``passive_paper``: what the paper did — its
  Figs. 15 and 17 at lambda = 250 and 20/30 °C name the circuit of Fig. 13, L1 = 27.49 H,
  L2 = 4.93 H, tuned for the unheated panel at lambda = 400);
* active: LQR + Kalman linearised at each temperature, weight ``r_weight``.

For the drift between the shunt and the panel, each row records the heated panel's flutter
frequency (the least damped eigenvalue of the linearisation about its static deflection,
short circuit), the limit-cycle frequency, and each shunt's electrical frequency
``1/(2 pi sqrt(L C_s))``. The paper reports a peak reduction of about 60 % at 20 °C and 30 %
at 30 °C with the limit cycle remaining; ``oscillation_reduction_percent`` is the quantity to
compare (the peak holds the static deflection).

``python -m flutterquell.design.trend CASE --out DIR [--r R] [--temperatures 0,5,...]`` writes
``DIR/trend.json`` (a few minutes).
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
from pathlib import Path

import numpy as np

from . import simulate, statespace, suppression
from .case import load_case
from .lqr import DesignError
from .patch_layout import apply_placement

TEMPERATURES = tuple(float(t) for t in range(0, 45, 5))
"""T0 (°C) of the trend: 0 to 40 in 5 °C steps."""


def _flutter_frequency_hz(setup) -> float:
    """Frequency (Hz) of the least damped eigenvalue of the heated panel about its static state."""
    q0 = suppression.static_state(setup)
    pl = statespace.linearize(setup.rom, setup.case.flow.lambda_, setup.case.flow.mu_over_mach, setup.dT, q0)
    ev = np.linalg.eigvals(pl.A)
    ev = ev[ev.imag > 0]
    return float(ev[np.argmax(ev.real)].imag / (2 * np.pi))


def _measures(res) -> dict:
    m = res.metrics
    return {"oscillation_w_over_h": m["controlled_amplitude_w_over_h"],
            "oscillation_reduction_percent": m["amplitude_reduction_percent"],
            "peak_reduction_percent": m["reduction_percent"], "static_w_over_h": m["static_w_over_h"],
            "settling_cycles": m["settling_cycles"], "max_command_ratio": m["max_command_ratio"]}


def _passive(setup, tuned_setup, sc) -> dict:
    """Shunts tuned on ``tuned_setup`` (same model), run at ``setup``'s temperature."""
    pd = suppression.design_passive(tuned_setup)
    rom = setup.rom
    res = suppression.verify_passive(setup, pd, sc)
    fe = [1.0 / (2 * np.pi * np.sqrt(L * rom.Cs[j, j])) for j, (_, L) in enumerate(pd.shunts)]
    return {**_measures(res), "R_ohm": [r for r, _ in pd.shunts], "L_henry": [ell for _, ell in pd.shunts],
            "electrical_frequency_hz": fe, "tuned_at": pd.tuned_at["reason"]}


def row(setup0, T0: float, r_weight: float | None, cold_setup, paper_setup) -> dict:
    """The trend at one temperature amplitude ``T0`` (°C); ``setup0`` is the case's own."""
    setup = dataclasses.replace(setup0, dT=float(T0))
    out = {"T0": float(T0)}
    try:
        out["flutter_frequency_hz"] = _flutter_frequency_hz(setup)
        act = suppression.design_active(setup, r_weight=r_weight)
        sc = suppression.scenario(setup, act.Ts)
        ra = suppression.verify_active(setup, act, sc)
        m = ra.metrics
        out.update({"uncontrolled_oscillation_w_over_h": m["uncontrolled_amplitude_w_over_h"],
                    "uncontrolled_peak_w_over_h": m["uncontrolled_peak_w_over_h"],
                    "lco_frequency_hz": m["lco_frequency_hz"], "active": _measures(ra)})
        scp = dataclasses.replace(sc, t_end=sc.t_on + 3.0 * (sc.t_end - sc.t_on))
        for key, tuned in (("passive_case", setup), ("passive_fixed", setup0), ("passive_cold", cold_setup),
                           ("passive_paper", paper_setup)):
            try:                  # a tuning that cannot add damping is recorded, not fatal
                out[key] = _passive(setup, tuned, scp)
            except DesignError as e:
                out[key] = {"error": str(e)}
    except (DesignError, ArithmeticError, np.linalg.LinAlgError, RuntimeError) as e:
        out["error"] = str(e)
    return out


def temperature_trend(case, temperatures=TEMPERATURES, r_weight: float | None = None, progress=None,
                      paper_tune_lambda: float = 400.0) -> dict:
    """The trend rows of ``case`` (a case with a thermal distribution and patches)."""
    say = progress or (lambda msg: None)
    if case.thermal.distribution == "none":
        raise DesignError("trend: the case has no [thermal] distribution to vary (use 'sine' or 'uniform')")
    case, _ = apply_placement(case)
    setup0 = simulate.reduced_setup(case)
    cold = dataclasses.replace(setup0, dT=0.0)
    flow = dataclasses.replace(case.flow, lambda_=float(paper_tune_lambda))
    paper = dataclasses.replace(setup0, dT=0.0, case=dataclasses.replace(case, flow=flow))
    rows = []
    for T0 in temperatures:
        say(f"T0 = {T0:g} C")
        rows.append(row(setup0, T0, r_weight, cold, paper))
    return {"case": case.name, "distribution": case.thermal.distribution, "lambda": case.flow.lambda_,
            "case_T0": setup0.dT, "paper_tune_lambda": float(paper_tune_lambda),
            "r_weight": r_weight, "patches": [p.name for p in case.patches],
            "paper": {"20": {"peak_reduction_percent": 60.0}, "30": {"peak_reduction_percent": 30.0,
                                                                   "limit_cycle_remains": True}},
            "rows": rows}


def write(trend: dict, out_dir) -> Path:
    """``DIR/trend.json``, written whole (temporary file, then renamed)."""
    out = Path(out_dir) / "trend.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(trend, indent=1, allow_nan=False, default=float) + "\n", encoding="utf-8")
    os.replace(tmp, out)
    return out


def main(argv=None) -> int:
    """``python -m flutterquell.design.trend CASE --out DIR``: write ``DIR/trend.json``."""
    ap = argparse.ArgumentParser(description="Residual oscillation over temperature (DIR/trend.json).")
    ap.add_argument("case", help="case file or built-in name (with a [thermal] distribution)")
    ap.add_argument("--out", required=True, help="folder to write trend.json into")
    ap.add_argument("--r", type=float, default=None, help="LQR weight on u (default: the case's or 1)")
    ap.add_argument("--temperatures", default=None, help="comma-separated T0 values, °C (default 0,5,...,40)")
    a = ap.parse_args(argv)
    temps = TEMPERATURES if a.temperatures is None else tuple(float(x) for x in a.temperatures.split(","))
    tr = temperature_trend(load_case(a.case), temps, a.r, progress=lambda m: print(m, flush=True))
    print(f"wrote {write(tr, a.out)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
