"""The scheduling inputs the envelope and the campaign give a gain-scheduled firmware.

A gain-scheduled firmware (design.json ``schedule``) reads the operating point: lambda
(non-dimensional dynamic pressure) and the temperature amplitude (K), each with a validity flag
(``<prefix>_set_schedule``, docs/reference/firmware.md). The harness passes them as a *reading*
``(lambda, T)``: the envelope the exact operating point of each grid point, the campaign the
sample's operating point with the spec's ``[scheduling]`` sensor errors on it (:func:`reading`);
NaN stands for a reading flagged invalid (the firmware then runs its most robust gain set). The
firmware reports what it did in its status bits (:data:`STATUS_BITS`), recorded per point and
per sample as ``schedule_status`` (the integer) and ``schedule_status_bits`` (the names). A
fixed-gain firmware has no scheduling inputs: it ignores the reading and records no status.

The reading is set once per run, before the switch-on (the loop holds one operating point per
run), so a sensor error is a run-constant offset: a bias. Zero-mean noise at the sample rate
would move the blended tables about the true point's, to first order without effect, so it is
not modelled.
"""
from __future__ import annotations

import math

from flutterquell.design.scheduled_law import STATUS_INPUT_INVALID, STATUS_LAMBDA_CLIPPED, STATUS_T_CLIPPED

STATUS_BITS = {STATUS_LAMBDA_CLIPPED: "lambda_clipped", STATUS_T_CLIPPED: "temperature_clipped",
               STATUS_INPUT_INVALID: "input_invalid"}
"""The firmware's scheduling status bits (``<prefix>_SCHED_*``) by name: an input outside the
grid clipped to its edge; an input flagged invalid or not finite (the robust gain set in use)."""


def status_names(bits: int) -> list[str]:
    """The names of the status bits set in ``bits`` (empty: inside the grid, inputs valid)."""
    return [name for bit, name in STATUS_BITS.items() if int(bits) & bit]


def draw(rng, spec: dict) -> dict:
    """The scheduling-input errors of one sample, drawn from ``rng`` in a fixed order (never
    reorder): the relative lambda bias, the temperature bias (K), and whether each reading is
    flagged invalid (``spec["scheduling"]``, :class:`harness.campaign.spec.Scheduling`)."""
    s = spec["scheduling"]
    return {"schedule_lambda_bias": float(s["lambda_bias"] * rng.uniform(-1.0, 1.0)),
            "schedule_temperature_bias_K": float(s["temperature_bias_K"] * rng.uniform(-1.0, 1.0)),
            "schedule_lambda_invalid": bool(rng.uniform() < s["invalid_probability"]),
            "schedule_temperature_invalid": bool(rng.uniform() < s["invalid_probability"])}


def reading(lam: float, T: float, p: dict) -> tuple[float, float]:
    """The ``(lambda, T)`` a sample's firmware reads at its operating point ``(lam, T)``:
    ``lam (1 + bias)`` and ``T + bias_K``, NaN where the reading is flagged invalid (``p``: the
    sample's drawn parameters; a sample without scheduling errors reads the exact point)."""
    lam_r = float(lam) * (1.0 + float(p.get("schedule_lambda_bias", 0.0)))
    T_r = float(T) + float(p.get("schedule_temperature_bias_K", 0.0))
    return (math.nan if p.get("schedule_lambda_invalid") else lam_r,
            math.nan if p.get("schedule_temperature_invalid") else T_r)
