"""The report's figures: one function per figure, each returning a :class:`Fig` (or None when
its data is absent). Matplotlib's object API only: no pyplot, no global backend switch.

A new figure is one function here returning ``Fig(title, caption, figure)``; the section that
shows it calls it and adds the result.
"""
from __future__ import annotations

import math

import numpy as np

from .content import Fig, float_array, fmt, mode_label
from .inputs import RunInputs, geometry, sensors

__all__ = [
    "COLORS",
    "draw_patches",
    "history_figure",
    "lambda_sweep_figure",
    "mode_shapes_figure",
    "new_figure",
    "panel_figure",
    "shunt_sweep_figure",
]


def new_figure(w: float, h: float):
    """A constrained-layout figure of ``w`` x ``h`` inches on an Agg canvas (no pyplot)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=(w, h), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


COLORS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf"]


def draw_patches(ax, g, fill: bool = True, labels: bool = True):
    """Draw the patches' elements on ``ax`` (filled or outlined, optionally labelled)."""
    from matplotlib.patches import Rectangle
    dx, dy = g["dx"], g["dy"]
    for k, p in enumerate(g["patches"]):
        c = COLORS[k % len(COLORS)]
        els = p.get("elements") or []
        for ix, iy in els:
            ax.add_patch(Rectangle((ix * dx, iy * dy), dx, dy, facecolor=c if fill else "none",
                                   alpha=0.45 if fill else 1.0, edgecolor=c, lw=1.4 if fill else 0.7,
                                   hatch="//" if fill and p.get("side") == "top" else None))
        if labels and els:
            cx = (np.mean([e[0] for e in els]) + 0.5) * dx
            cy = (np.mean([e[1] for e in els]) + 0.5) * dy
            side = f"\n({p['side']})" if p.get("side") else ""
            ax.text(cx, cy, f"{p.get('name')}{side}", ha="center", va="center", fontsize=9,
                    fontweight="bold", color="black")


def panel_figure(inp: RunInputs) -> Fig | None:
    """The panel, its mesh, the PZT patches and the observer's sensors (None without geometry)."""
    g = geometry(inp)
    if not (g.get("a") and g.get("nx")):
        return None
    a, b, nx, ny, dx, dy = g["a"], g["b"], g["nx"], g["ny"], g["dx"], g["dy"]
    fig = new_figure(7.6, 6.4)
    ax = fig.add_subplot()
    for i in range(nx + 1):
        ax.plot([i * dx, i * dx], [0, b], color="0.75", lw=0.6, zorder=0)
    for j in range(ny + 1):
        ax.plot([0, a], [j * dy, j * dy], color="0.75", lw=0.6, zorder=0)
    ax.plot([0, a, a, 0, 0], [0, 0, b, b, 0], color="black", lw=1.5)
    draw_patches(ax, g)
    for k, s in enumerate(sensors(inp)):
        if s.get("x") is None or s.get("y") is None:
            continue
        ax.plot(s["x"], s["y"], marker="X", ms=11, color="black", mec="white", mew=1.2, zorder=5,
                linestyle="none", label="sensor" if k == 0 else None)
        ax.annotate(f"{s.get('name', k)}\n({s.get('kind', '')})", (s["x"], s["y"]), xytext=(7, 7),
                    textcoords="offset points", fontsize=8, zorder=6,
                    bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "0.6", "alpha": 0.85})
    ax.annotate("", xy=(0.35 * a, -0.07 * b), xytext=(0.05 * a, -0.07 * b),
                arrowprops={"arrowstyle": "->", "lw": 1.8}, annotation_clip=False)
    ax.text(0.38 * a, -0.07 * b, "flow (x)", va="center", fontsize=9)
    ax.set_xlim(-0.03 * a, 1.03 * a)
    ax.set_ylim(-0.12 * b, 1.03 * b)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    lam = g.get("laminate") or {}
    layup = "/".join(fmt(v) for v in lam.get("angles_deg", []))
    ax.set_title(f"{inp.design.get('case', {}).get('name', '')}: {a:g} × {b:g} m, {nx} × {ny} elements"
                 + (f", [{layup}]" if layup else ""), fontsize=10)
    if any(s.get("x") is not None for s in sensors(inp)):
        ax.legend(loc="upper right", fontsize=8)
    cap = ("The panel, its finite-element mesh, the PZT patches (filled elements; hatched = top "
           "side) and the observer's sensors (×). Flow along x.")
    return Fig("Panel, mesh, patches and sensors", cap, fig)


def mode_shapes_figure(inp: RunInputs) -> Fig | None:
    """Contours of the short-circuit mode shapes with their (m,n) and frequency (None without shapes)."""
    ms = inp.analysis.get("mode_shapes") or {}
    if not ms.get("w"):
        return None
    x, y = np.asarray(ms["x"], float), np.asarray(ms["y"], float)
    W = float_array(ms["w"])
    labels = inp.analysis.get("mode_labels", [])
    freqs = inp.analysis.get("frequencies_hz", [])
    n = W.shape[0]
    cols = 3 if n > 4 else max(n, 1)
    rows = math.ceil(n / cols)
    g = geometry(inp)
    fig = new_figure(11.0, 3.4 * rows + 0.4)
    axes = fig.subplots(rows, cols, squeeze=False)
    for k in range(rows * cols):
        ax = axes[k // cols][k % cols]
        if k >= n:
            ax.set_axis_off()
            continue
        w = W[k]
        lim = float(np.nanmax(np.abs(w))) or 1.0
        levels = np.linspace(-lim, lim, 21)
        cs = ax.contourf(x, y, w, levels=levels, cmap="RdBu_r")
        ax.contour(x, y, w, levels=levels[::2], colors="k", linewidths=0.3)
        if g.get("dx"):
            draw_patches(ax, g, fill=False, labels=False)
        lab = mode_label(labels[k]) if k < len(labels) else f"mode {k + 1}"
        f = f", {freqs[k]:.2f} Hz" if k < len(freqs) else ""
        ax.set_title(f"mode {k + 1} {lab}{f}", fontsize=10)
        ax.set_aspect("equal")
        ax.tick_params(labelsize=7)
    fig.colorbar(cs, ax=axes, shrink=0.6, label="w (normalised)")
    cap = ("Short-circuit mode shapes of the panel with the patches (contours of w, normalised to "
           "a unit peak; patch outlines drawn), (m, n) labels and natural frequencies.")
    return Fig("Mode shapes", cap, fig)


def lambda_sweep_figure(sweep: dict, marks: list, labels: list, title: str, model: str) -> Fig | None:
    """Frequency and damping ratio versus λ with vertical ``marks`` [(λ, text, style)] (None without a sweep)."""
    if not sweep or not sweep.get("lambda"):
        return None
    lam = np.asarray(sweep["lambda"], float)
    F, Z = float_array(sweep["frequency_hz"]), float_array(sweep["damping_ratio"])
    if F.ndim == 1:
        F, Z = F[:, None], Z[:, None]
    fig = new_figure(10.0, 7.0)
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    for j in range(F.shape[1]):
        lab = mode_label(labels[j]) if j < len(labels) else f"mode {j + 1}"
        c = COLORS[j % len(COLORS)]
        ax1.plot(lam, F[:, j], color=c, lw=1.5, label=lab)
        ax2.plot(lam, Z[:, j], color=c, lw=1.5, label=lab)
    ax2.axhline(0.0, color="k", lw=0.8)
    handles = []
    for value, text, style in marks:
        if value is None or not math.isfinite(value):
            continue
        ax1.axvline(value, color="k", ls=style, lw=1.1)
        handles.append(ax2.axvline(value, color="k", ls=style, lw=1.1, label=f"{text} = {value:.1f}"))
    ax1.set_ylabel("frequency (Hz)")
    ax2.set_ylabel("damping ratio ζ")
    ax2.set_xlabel("non-dimensional dynamic pressure λ")
    ax1.legend(fontsize=8, ncol=3, loc="upper left")
    if handles:
        ax2.legend(handles=handles, fontsize=8, loc="lower left")
    ax1.set_title(title, fontsize=11)
    ax1.grid(alpha=0.3)
    ax2.grid(alpha=0.3)
    cap = (f"Frequency and damping ratio of the lowest aeroelastic eigenvalues versus λ, {model}, "
           "short circuit; the vertical lines mark the flutter boundary (and the design λ).")
    return Fig(title, cap, fig)


def shunt_sweep_figure(sw: dict, xkey: str, title: str, cap: str, chosen: float | None,
               fixed_text: str, guess: float | None, extra_marks=()) -> Fig | None:
    """Frequency and damping of the flutter-band eigenvalues versus L or R (``xkey``), design value and guess
    marked, plus ``extra_marks`` [(value, label, line style, colour)] (the paper's values, the exact optimum)."""
    if not sw or not sw.get(xkey):
        return None
    x = np.asarray(sw[xkey], float)
    F, Z = float_array(sw["frequency_hz"]), float_array(sw["damping_ratio"])
    if F.ndim == 1:
        F, Z = F[:, None], Z[:, None]
    fig = new_figure(10.0, 7.0)
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    for j in range(F.shape[1]):
        c = COLORS[j % len(COLORS)]
        ax1.plot(x, F[:, j], ls="none", marker="o", ms=3, color=c, label=f"eigenvalue {j + 1} (by frequency)")
        ax2.plot(x, Z[:, j], ls="none", marker="o", ms=3, color=c)
    ax2.axhline(0.0, color="k", lw=0.8)
    unit = "H" if xkey == "L_henry" else "Ω"
    lo, hi = float(np.nanmin(x)), float(np.nanmax(x))
    handles = []
    styles = ((chosen, "design", "--", "k"), (guess, "closed-form guess", ":", "k"), *(extra_marks or ()))
    for v, txt, ls, col in styles:
        if v is None or not math.isfinite(v):
            continue
        if lo <= v <= hi:
            ax1.axvline(v, color=col, ls=ls, lw=1.0)
            handles.append(ax2.axvline(v, color=col, ls=ls, lw=1.0, label=f"{txt}: {v:.4g} {unit}"))
        else:
            handles.append(ax2.plot([], [], ls="none", label=f"{txt}: {v:.4g} {unit} (outside the sweep)")[0])
    ax1.set_xscale("log")
    ax2.set_yscale("symlog", linthresh=0.01, linscale=1.5)
    ax1.set_ylabel("frequency (Hz)")
    ax2.set_ylabel("damping ratio ζ (linear within ±0.01)")
    if handles:
        ax2.legend(handles=handles, fontsize=8, loc="best")
    ax2.set_xlabel("inductance L (H)" if xkey == "L_henry" else "resistance R (Ω)")
    ax1.set_title(f"{title} ({fixed_text})", fontsize=11)
    ax1.legend(fontsize=8, loc="best")
    ax1.grid(alpha=0.3, which="both")
    ax2.grid(alpha=0.3, which="both")
    return Fig(title, cap, fig)




def history_figure(t, w, cmd, t_on, title: str, cmd_label: str, cmd_names: list,
                 limits=None, cap: str = "", metrics: dict | None = None, time: str = "s",
                 omega0: float | None = None) -> Fig:
    """w/h and the command(s) versus time (s, or tau = omega0 t with ``time="tau"``, omega0 in
    rad/s), control switched on at ``t_on`` (s; limits dashed)."""
    from flutterquell.paper_figures import time_axis
    t, xlabel = time_axis(np.asarray(t, float).ravel(), time, omega0)
    w = np.asarray(w, float)
    try:
        t_on = None if t_on is None else float(time_axis(float(t_on), time, omega0)[0])
    except (TypeError, ValueError):
        t_on = None
    if w.ndim > 1:
        w = w[:, 0]
    n = min(len(t), len(w))
    fig = new_figure(10.0, 7.0)
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    ax1.plot(t[:n], w[:n], color="#1f77b4", lw=0.8)
    ax1.set_ylabel("w/h")
    if cmd is not None:
        c = np.asarray(cmd, float)
        if c.ndim == 1:
            c = c[:, None]
        m = min(len(t), len(c))
        if len(cmd_names) != c.shape[1]:
            cmd_names = [f"channel {j + 1}" for j in range(c.shape[1])]
        for j in range(c.shape[1]):
            col = COLORS[(j + 1) % len(COLORS)]
            name = cmd_names[j]
            ax2.plot(t[:m], c[:m, j], color=col, lw=0.8, label=name)
            lim = None if limits is None else (limits[j] if j < len(limits) else None)
            if lim is not None and math.isfinite(lim):
                ax2.axhline(lim, color=col, ls="--", lw=0.8)
                ax2.axhline(-lim, color=col, ls="--", lw=0.8)
        ax2.legend(fontsize=8, loc="upper right")
    else:
        ax2.text(0.5, 0.5, "no command history recorded", transform=ax2.transAxes, ha="center")
    ax2.set_ylabel(cmd_label)
    ax2.set_xlabel(xlabel)
    if t_on is not None and math.isfinite(t_on):
        for ax in (ax1, ax2):
            ax.axvspan(float(t[0]) if len(t) else 0.0, t_on, color="0.5", alpha=0.15, lw=0)
            ax.axvline(t_on, color="k", lw=0.8, ls=":")
        ax1.annotate("uncontrolled", (t_on, 1.0), xycoords=("data", "axes fraction"), xytext=(-4, -12),
                     textcoords="offset points", ha="right", fontsize=8)
        ax1.annotate("control on", (t_on, 1.0), xycoords=("data", "axes fraction"), xytext=(4, -12),
                     textcoords="offset points", ha="left", fontsize=8)
    sub = ""
    if metrics:
        sub = (f": peak w/h {fmt(metrics.get('uncontrolled_peak_w_over_h'))} → "
               f"{fmt(metrics.get('controlled_peak_w_over_h'))} "
               f"({fmt(metrics.get('reduction_percent'), 3)} % reduction)")
    ax1.set_title((title + sub).replace("$", r"\$"), fontsize=11)
    ax1.grid(alpha=0.3)
    ax2.grid(alpha=0.3)
    return Fig(title, cap, fig)


