"""Figures of the envelope and the campaign (matplotlib figures; the report embeds them).

Reads only what the harness wrote: ``DIR/envelope/envelope.json`` (:func:`envelope_maps`) and
``DIR/campaign/summary.json`` (:func:`campaign_histogram`); :func:`load` returns both (None
when absent).
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

STATE_CODE = {"decay": 0, "lco": 1, "divergent": 2}
STATE_COLOURS = ("#cfe8cf", "#f6c86b", "#d9534f")
BOUNDARY_STYLE = {"lambda_cr_open": ("k", "-", "open loop (full model)"),
                  "lambda_cr_open_reduced": ("0.45", ":", "open loop (reduced, damped)"),
                  "lambda_cr_active": ("tab:blue", "--", "active (linear)"),
                  "lambda_cr_passive": ("tab:purple", "-.", "passive R-L (linear)")}
LOWER_STYLE = {"lambda_stable_from_open": ("0.45", ":", "open loop, lower edge"),
               "lambda_stable_from_active": ("tab:blue", "--", "active, lower edge"),
               "lambda_stable_from_passive": ("tab:purple", "-.", "passive R-L, lower edge")}
"""Lower edges of the stable intervals (drawn with triangles where they are above lambda = 0)."""
MAP_MODES = ("uncontrolled", "fixed-gain", "active", "passive")
"""The panels, in order: a gain-scheduled design's fixed-gain (single-point) law beside its scheduled one."""
SCHEDULED_TITLES = {"fixed-gain": "active, fixed gain (single point)", "active": "active, gain-scheduled"}
"""Panel titles of the two active laws of a gain-scheduled design's envelope."""


def load(run_dir) -> tuple[dict | None, dict | None]:
    """(envelope.json, campaign summary.json) of a run folder, None for what is missing."""
    d = Path(run_dir)
    out = []
    for p in (d / "envelope" / "envelope.json", d / "campaign" / "summary.json"):
        out.append(json.loads(p.read_text(encoding="utf-8")) if p.is_file() else None)
    return out[0], out[1]


def _edges(x: np.ndarray) -> np.ndarray:
    mid = 0.5 * (x[1:] + x[:-1])
    return np.concatenate([[x[0] - (mid[0] - x[0])], mid, [x[-1] + (x[-1] - mid[-1])]])


def envelope_maps(env: dict):
    """One panel per mode (uncontrolled, fixed-gain, active, passive; those the envelope has): the
    nonlinear state of every grid point (decay / lco / divergent) in lambda x T, with the linear
    boundaries drawn over them. A gain-scheduled design has the fixed-gain law's map beside the
    scheduled one's (its points with a scheduling status bit set are marked: x clipped to the
    grid, ! an invalid input)."""
    from matplotlib.colors import ListedColormap
    from matplotlib.figure import Figure
    from matplotlib.patches import Patch
    lam, T = np.asarray(env["lambda"], float), np.asarray(env["temperature"], float)
    present = {p["mode"] for p in env["points"]}      # a one-law design has no active or no passive runs
    modes = [m for m in MAP_MODES if m in present]
    scheduled = "fixed-gain" in present
    fig = Figure(figsize=(4.4 * len(modes), 4.2), layout="constrained")
    axes = np.atleast_1d(fig.subplots(1, len(modes), sharey=True))
    cmap = ListedColormap(STATE_COLOURS)
    for ax, mode in zip(axes, modes, strict=True):
        by = {(p["lambda"], p["temperature"]): STATE_CODE[p["state"]] for p in env["points"] if p["mode"] == mode}
        Z = np.array([[by[(a, t)] for a in env["lambda"]] for t in env["temperature"]], float)
        ax.pcolormesh(_edges(lam), _edges(T), Z, cmap=cmap, vmin=-0.5, vmax=2.5, shading="flat")
        for key, (c, ls, label) in BOUNDARY_STYLE.items():
            vals = env["linear"].get(key)
            if vals is None:
                continue
            x = np.array([np.nan if v is None else v for v in vals], float)
            if key == "lambda_cr_open" and "open_thermal_load" in env["linear"]:   # beyond buckling: the
                x[[tl != "case" for tl in env["linear"]["open_thermal_load"]]] = np.nan   # flat panel's, not drawn
            ax.plot(x, T, color=c, ls=ls, lw=1.8, marker="o", ms=3, label=label)
        _lower_edges(ax, env["linear"], T)
        _harm_marks(ax, env["points"], mode)
        d = env.get("design") or {}
        if d:
            ax.plot([d["lambda"]], [d["temperature"]], marker="*", ms=12, color="k", ls="none", label="design point")
        _status_marks(ax, [p for p in env["points"] if p["mode"] == mode])
        ax.set_xlim(_edges(lam)[0], _edges(lam)[-1])
        ax.set_title(SCHEDULED_TITLES.get(mode, mode) if scheduled else mode)
        ax.set_xlabel("λ")
    axes[0].set_ylabel(f"temperature amplitude ({env.get('distribution', '')}), K")
    handles, seen = [], set()
    for ax in axes:                                     # the status marks may be on one panel only
        for h, label in zip(*ax.get_legend_handles_labels(), strict=True):
            if label not in seen:
                seen.add(label)
                handles.append(h)
    handles += [Patch(color=c, label=s) for s, c in zip(STATE_CODE, STATE_COLOURS, strict=True)]
    fig.legend(handles=handles, loc="outside lower center", ncol=4, fontsize=8)
    return fig


def _status_marks(ax, points: list) -> None:
    """Mark the points where a gain-scheduled firmware set a scheduling status bit."""
    for bits, mk, label in ((("lambda_clipped", "temperature_clipped"), "x", "input clipped to the grid"),
                            (("input_invalid",), "$!$", "input invalid: robust set")):
        xy = [(p["lambda"], p["temperature"]) for p in points if set(p.get("schedule_status_bits") or ()) & set(bits)]
        if xy:
            ax.plot(*zip(*xy, strict=True), marker=mk, ms=7, color="k", ls="none", label=label)


def _lower_edges(ax, linear: dict, T: np.ndarray) -> None:
    """The lower edges of the stable intervals (a law stable from lambda = 0 has none to draw)."""
    for key, (c, ls, label) in LOWER_STYLE.items():
        vals = linear.get(key)
        if vals is None:
            continue
        x = np.array([np.nan if v is None or v <= 0.0 else v for v in vals], float)
        if np.all(np.isnan(x)):
            continue
        ax.plot(x, T, color=c, ls=ls, lw=1.2, marker="v", ms=5, label=label)


HARM_STYLE = {"destabilises": ("D", "k", "do no harm: destabilises"),
              "worse": ("+", "k", "do no harm: worse than uncontrolled"),
              "worse, beyond authority": ("+", "0.55", "worse, beyond authority")}
"""Markers of the points where a law fails do-no-harm (envelope.json ``do_no_harm``)."""


def _harm_marks(ax, points: list, mode: str) -> None:
    """Mark, on a law's map, every point whose do-no-harm verdict is not "ok"."""
    for v, (mk, c, label) in HARM_STYLE.items():
        xy = [(p["lambda"], p["temperature"]) for p in points if p["mode"] == mode and p.get("do_no_harm") == v]
        if xy:
            x, y = zip(*xy, strict=True)
            ax.plot(x, y, ls="none", marker=mk, ms=11, mew=2.2, color=c, mfc="none", label=label)


def campaign_histogram(summary: dict):
    """Histogram of the samples' scores (worst controlled / uncontrolled oscillation ratio, log
    scale) with the pass threshold and the failure probability with its 95 % interval."""
    from matplotlib.figure import Figure
    s = np.asarray(summary["scores"], float)
    fig = Figure(figsize=(7.0, 4.0), layout="constrained")
    ax = fig.subplots()
    x = np.log10(np.clip(s, 1e-6, 1e9))
    ax.hist(x, bins=min(40, max(5, len(s) // 5)), color="tab:blue", alpha=0.8)
    thr = summary.get("pass_fraction")
    if thr:
        ax.axvline(np.log10(thr), color="tab:red", ls="--", label=f"pass threshold {thr:g}")
    fp = summary["failure_probability"]
    ax.set_title(f"{summary['samples']} samples, {summary['failures']} failed: p_fail = {fp['estimate']:.3g} "
                 f"(95 % CI {fp['ci95'][0]:.3g}–{fp['ci95'][1]:.3g})", fontsize=9)
    ax.set_xlabel("log10 score (residual oscillation / uncontrolled; -6 = decayed, 9 = divergent)")
    ax.set_ylabel("samples")
    if thr:
        ax.legend(fontsize=8)
    return fig
