"""The run report: one self-contained HTML page and one PDF from a run folder.

``write_report(run_dir)`` reads what the other commands left in ``run_dir`` and writes

* ``run_dir/report/report.html``: a single file, inline CSS, every figure embedded as a
  base64 PNG (``<img src="data:image/png;base64,...">``), no external links or scripts;
* ``run_dir/report/report.pdf``: summary pages with the tables (drawn with matplotlib),
  then one page per figure.

The report only *reads* results: JSON and NPZ files, nothing is recomputed (no import of
the physics in ``design``). Required inputs are ``design.json`` (``flutterquell design``)
and ``analysis.json`` (``flutterquell analyze --out``); a missing or unreadable one raises
``ReportError`` naming the file. Optional inputs add sections when they are present and a
short "not run" note when they are not:

* ``design_verification.npz``: the nonlinear verification time histories;
* ``sil/results.json`` (a list, or ``{"scenarios": [...]}``, of ``{name, mode,
  uncontrolled_peak_w_over_h, controlled_peak_w_over_h, reduction_percent,
  max_command_ratio, passed, criterion}``) and ``sil/histories.npz`` (arrays
  ``<scenario>_t``, ``<scenario>_w_over_h``, ``<scenario>_command``);
* ``firmware/`` (its files with their sizes, and ``firmware/footprint.json`` if present);
* ``pil/`` (its files; ``pil/results.json`` and ``pil/histories.npz`` as for SIL);
* ``firmware_eval.json`` (``flutterquell firmware DIR``: the firmware in each numeric type
  with its host test, back-to-back error, instruction counts and PIL per board).

Both files are written to temporary names in ``run_dir/report`` and moved into place with
``os.replace``; on failure no partial file (and no new empty ``report`` folder) is left.
"""
from __future__ import annotations

import base64
import html
import io
import json
import math
import os
import re
import sys
import tempfile
import textwrap
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from flutterquell.design.errors import BadInputError

__all__ = ["ReportError", "ReportFiles", "write_report", "main_report", "PAPER_VALUES"]


class ReportError(BadInputError):
    """A required input is missing or unreadable (the message names the file)."""


class ReportFiles(tuple):
    """``(html_path, pdf_path)``; also carries ``figures`` (titles, in order), ``pdf_pages``
    and ``summary_pages`` (the table pages before the figure pages)."""

    def __new__(cls, html_path: Path, pdf_path: Path, figures=(), pdf_pages: int = 0,
                summary_pages: int = 0):
        self = super().__new__(cls, (Path(html_path), Path(pdf_path)))
        self.figures = list(figures)
        self.pdf_pages = int(pdf_pages)
        self.summary_pages = int(summary_pages)
        return self

    @property
    def html(self) -> Path:
        return self[0]

    @property
    def pdf(self) -> Path:
        return self[1]


# --------------------------------------------------------------------------------------
# The paper's numbers (Moon & Kim-type panel: SS [45/-45/90/0]s graphite/epoxy, PZT patches)
# --------------------------------------------------------------------------------------

# Values quoted from the paper; ``ours`` says where our number comes from.
_PANEL_ROWS = [
    {"quantity": "λcr, flutter boundary", "paper": 205.0, "unit": "",
     "ours": ("analysis", "lambda_cr"),
     "note": "paper: bare panel; ours: full model with the patches bonded (short circuit)"},
    {"quantity": "T0,cr, sine-temperature buckling", "paper": 19.07, "unit": "°C",
     "ours": ("analysis", "T0_cr_sine"), "note": "ours: with the patches"},
    {"quantity": "f(1,1), first natural frequency", "paper": 64.07, "unit": "Hz",
     "ours": ("mode_frequency", (1, 1)), "note": "ours: with the patches, short circuit, unheated"},
]
_R_NOTE = "printed as kΩ in the OCR text, read as Ω"
PAPER_VALUES = {
    "paper-single": _PANEL_ROWS + [
        {"quantity": "shunt L, mode (1,1)", "paper": 25.0, "unit": "H", "ours": ("shunt", (1, 1), "L_henry")},
        {"quantity": "shunt R, mode (1,1)", "paper": 2800.0, "unit": "Ω", "ours": ("shunt", (1, 1), "R_ohm")},
    ],
    "paper-dual": _PANEL_ROWS + [
        {"quantity": "shunt L1, mode (1,1)", "paper": 27.49, "unit": "H", "ours": ("shunt", (1, 1), "L_henry")},
        {"quantity": "shunt L2, mode (2,1)", "paper": 4.93, "unit": "H", "ours": ("shunt", (2, 1), "L_henry")},
        {"quantity": "shunt R1, mode (1,1)", "paper": 1653.0, "unit": "Ω", "ours": ("shunt", (1, 1), "R_ohm"),
         "note": _R_NOTE},
        {"quantity": "shunt R2, mode (2,1)", "paper": 787.0, "unit": "Ω", "ours": ("shunt", (2, 1), "R_ohm"),
         "note": _R_NOTE},
    ],
    "paper-thermal-20": _PANEL_ROWS + [
        {"quantity": "passive peak reduction, T0 = 20 °C", "paper": 60.0, "unit": "%",
         "ours": ("verification", "passive", "reduction_percent")},
    ],
    "paper-thermal-30": _PANEL_ROWS + [
        {"quantity": "passive peak reduction, T0 = 30 °C", "paper": 30.0, "unit": "%",
         "ours": ("verification", "passive", "reduction_percent")},
    ],
}

# --------------------------------------------------------------------------------------
# Small helpers
# --------------------------------------------------------------------------------------


def _g(x, digits: int = 4) -> str:
    """Compact number text; None/NaN as an en dash."""
    if x is None:
        return "–"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    if isinstance(x, (float, np.floating)):
        if not math.isfinite(float(x)):
            return "–"
        return f"{float(x):.{digits}g}"
    if isinstance(x, (list, tuple)):
        return "[" + ", ".join(_g(v, digits) for v in x) + "]"
    return str(x)


def _label(mn) -> str:
    try:
        return f"({int(mn[0])},{int(mn[1])})"
    except (TypeError, IndexError, ValueError):
        return str(mn)


def _cplx(pairs) -> np.ndarray:
    a = np.asarray(pairs, dtype=float).reshape(-1, 2)
    return a[:, 0] + 1j * a[:, 1]


def _farr(x) -> np.ndarray:
    """Nested lists (JSON null for NaN) to a float array."""
    return np.array(x, dtype=float)


def _size(n: int) -> str:
    return f"{n} B" if n < 1024 else f"{n / 1024:.1f} KiB" if n < 1024 ** 2 else f"{n / 1024 ** 2:.2f} MiB"




def _flatten(obj, prefix: str = "", out=None, limit: int = 400):
    """Nested JSON to [(dotted key, text)] rows."""
    out = [] if out is None else out
    if len(out) >= limit:
        return out
    if isinstance(obj, dict):
        if not obj and prefix:
            out.append((prefix, "{}"))
        for k, v in obj.items():
            _flatten(v, f"{prefix}.{k}" if prefix else str(k), out, limit)
    elif isinstance(obj, list) and any(isinstance(v, (dict, list)) for v in obj):
        for i, v in enumerate(obj):
            _flatten(v, f"{prefix}[{i}]", out, limit)
    else:
        text = _g(obj) if not isinstance(obj, str) else obj
        out.append((prefix or "value", text if len(text) <= 160 else text[:157] + "..."))
    return out


# --------------------------------------------------------------------------------------
# Content model shared by the HTML and the PDF
# --------------------------------------------------------------------------------------


@dataclass
class Table:
    title: str
    header: list
    rows: list
    note: str = ""


@dataclass
class Para:
    text: str
    kind: str = "p"          # "p" | "note" (a "not run" / caveat line)


@dataclass
class Pre:
    text: str


@dataclass
class Fig:
    title: str
    caption: str
    figure: object           # matplotlib.figure.Figure
    number: int = 0
    png: bytes = b""


@dataclass
class Section:
    key: str
    title: str
    blocks: list = field(default_factory=list)


# --------------------------------------------------------------------------------------
# Inputs
# --------------------------------------------------------------------------------------


@dataclass
class _Inputs:
    run_dir: Path
    design: dict
    analysis: dict
    read: list                                   # [(relative name, bytes)]
    verification: dict | None = None
    sil: list | None = None
    sil_histories: dict | None = None
    firmware: list | None = None                 # [(relative path, bytes)]
    footprint: object = None
    pil_files: list | None = None
    pil: list | None = None
    pil_histories: dict | None = None
    firmware_eval: dict | None = None            # firmware_eval.json
    case_toml: dict | None = None




def _read_json(path: Path, required: bool, run_dir: Path, hint: str = ""):
    if not path.is_file():
        if required:
            raise ReportError(f"{path}: required input missing{hint}")
        return None
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as e:
        raise ReportError(f"{path}: cannot read it as JSON ({e})") from None


def _read_npz(path: Path):
    if not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as z:
            return {k: np.asarray(z[k]) for k in z.files}
    except (OSError, ValueError, EOFError) as e:
        raise ReportError(f"{path}: cannot read it as an .npz archive ({e})") from None


def _list_files(folder: Path) -> list:
    out = []
    for p in sorted(folder.rglob("*")):
        if p.is_file():
            out.append((p.relative_to(folder).as_posix(), p.stat().st_size))
    return out


def _scenarios(obj, path: Path) -> list:
    if isinstance(obj, dict) and isinstance(obj.get("scenarios"), list):
        obj = obj["scenarios"]
    if not isinstance(obj, list) or not all(isinstance(s, dict) for s in obj):
        raise ReportError(f"{path}: expected a list of scenarios or {{\"scenarios\": [...]}}")
    return obj


def _load(run_dir: Path) -> _Inputs:
    run_dir = Path(run_dir)
    dp, ap = run_dir / "design.json", run_dir / "analysis.json"
    design = _read_json(dp, True, run_dir, f" (run `flutterquell design CASE --out {run_dir}`)")
    analysis = _read_json(ap, True, run_dir, f" (run `flutterquell analyze CASE --out {run_dir}`)")
    if not isinstance(design, dict) or not str(design.get("schema", "")).startswith("flutterquell.design/"):
        raise ReportError(f"{dp}: not a flutterquell design (schema {design.get('schema') if isinstance(design, dict) else None!r})")
    if not isinstance(analysis, dict) or "frequencies_hz" not in analysis:
        raise ReportError(f"{ap}: not a flutterquell analysis (no 'frequencies_hz')")
    read = [("design.json", dp.stat().st_size), ("analysis.json", ap.stat().st_size)]
    inp = _Inputs(run_dir=run_dir, design=design, analysis=analysis, read=read)

    vp = run_dir / "design_verification.npz"
    inp.verification = _read_npz(vp)
    if inp.verification is not None:
        read.append((vp.name, vp.stat().st_size))

    sp = run_dir / "sil" / "results.json"
    s = _read_json(sp, False, run_dir)
    if s is not None:
        inp.sil = _scenarios(s, sp)
        read.append(("sil/results.json", sp.stat().st_size))
        hp = run_dir / "sil" / "histories.npz"
        inp.sil_histories = _read_npz(hp)
        if inp.sil_histories is not None:
            read.append(("sil/histories.npz", hp.stat().st_size))

    fw = run_dir / "firmware"
    if fw.is_dir():
        inp.firmware = _list_files(fw)
        fp = fw / "footprint.json"
        inp.footprint = _read_json(fp, False, run_dir)

    pil = run_dir / "pil"
    if pil.is_dir():
        inp.pil_files = _list_files(pil)
        pp = pil / "results.json"
        p = _read_json(pp, False, run_dir)
        if p is not None:
            inp.pil = _scenarios(p, pp)
        inp.pil_histories = _read_npz(pil / "histories.npz")

    ep = run_dir / "firmware_eval.json"
    ev = _read_json(ep, False, run_dir)
    if ev is not None:
        if (not isinstance(ev, dict) or not str(ev.get("schema", "")).startswith("flutterquell.firmware_eval/")
                or not isinstance(ev.get("types"), dict)
                or not all(isinstance(v, dict) for v in ev["types"].values())):
            raise ReportError(f"{ep}: not a flutterquell firmware evaluation "
                              f"(schema {ev.get('schema') if isinstance(ev, dict) else None!r})")
        inp.firmware_eval = ev
        read.append((ep.name, ep.stat().st_size))

    text = (design.get("case") or {}).get("toml")
    if isinstance(text, str):
        try:
            try:
                import tomllib
            except ModuleNotFoundError:      # Python 3.10
                import tomli as tomllib
            inp.case_toml = tomllib.loads(text)
        except Exception:                    # the report never fails on the echo of the case
            inp.case_toml = None
    return inp


# --------------------------------------------------------------------------------------
# Figures (matplotlib object API only: no pyplot, no global backend switch)
# --------------------------------------------------------------------------------------

def _figure(w: float, h: float):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=(w, h), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


_COLORS = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b", "#e377c2", "#17becf"]


def _geometry(inp: _Inputs) -> dict:
    g = dict(inp.analysis.get("geometry") or {})
    m = inp.design.get("model", {})
    if "a" not in g:
        g["a"], g["b"] = m.get("a_m"), m.get("b_m")
    if "nx" not in g:
        nx, ny = (m.get("mesh") or inp.analysis.get("mesh") or [None, None])[:2]
        g["nx"], g["ny"] = nx, ny
    if g.get("a") and g.get("nx"):
        g.setdefault("dx", g["a"] / g["nx"])
        g.setdefault("dy", g["b"] / g["ny"])
    if not g.get("patches"):
        g["patches"] = [{"name": p.get("name"), "side": "", "elements": p.get("elements", [])}
                        for p in inp.design.get("patches", [])]
    return g


def _sensors(inp: _Inputs) -> list:
    try:
        return list(inp.design["active"]["observer"]["sensors"])
    except (KeyError, TypeError):
        return []


def _draw_patches(ax, g, fill: bool = True, labels: bool = True):
    from matplotlib.patches import Rectangle
    dx, dy = g["dx"], g["dy"]
    for k, p in enumerate(g["patches"]):
        c = _COLORS[k % len(_COLORS)]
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


def _fig_case(inp: _Inputs) -> Fig | None:
    g = _geometry(inp)
    if not (g.get("a") and g.get("nx")):
        return None
    a, b, nx, ny, dx, dy = g["a"], g["b"], g["nx"], g["ny"], g["dx"], g["dy"]
    fig = _figure(7.6, 6.4)
    ax = fig.add_subplot()
    for i in range(nx + 1):
        ax.plot([i * dx, i * dx], [0, b], color="0.75", lw=0.6, zorder=0)
    for j in range(ny + 1):
        ax.plot([0, a], [j * dy, j * dy], color="0.75", lw=0.6, zorder=0)
    ax.plot([0, a, a, 0, 0], [0, 0, b, b, 0], color="black", lw=1.5)
    _draw_patches(ax, g)
    for k, s in enumerate(_sensors(inp)):
        if s.get("x") is None or s.get("y") is None:
            continue
        ax.plot(s["x"], s["y"], marker="X", ms=11, color="black", mec="white", mew=1.2, zorder=5,
                linestyle="none", label="sensor" if k == 0 else None)
        ax.annotate(f"{s.get('name', k)}\n({s.get('kind', '')})", (s["x"], s["y"]), xytext=(7, 7),
                    textcoords="offset points", fontsize=8, zorder=6,
                    bbox=dict(boxstyle="round,pad=0.2", fc="white", ec="0.6", alpha=0.85))
    ax.annotate("", xy=(0.35 * a, -0.07 * b), xytext=(0.05 * a, -0.07 * b),
                arrowprops=dict(arrowstyle="->", lw=1.8), annotation_clip=False)
    ax.text(0.38 * a, -0.07 * b, "flow (x)", va="center", fontsize=9)
    ax.set_xlim(-0.03 * a, 1.03 * a)
    ax.set_ylim(-0.12 * b, 1.03 * b)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    lam = g.get("laminate") or {}
    layup = "/".join(_g(v) for v in lam.get("angles_deg", []))
    ax.set_title(f"{inp.design.get('case', {}).get('name', '')}: {a:g} × {b:g} m, {nx} × {ny} elements"
                 + (f", [{layup}]" if layup else ""), fontsize=10)
    if any(s.get("x") is not None for s in _sensors(inp)):
        ax.legend(loc="upper right", fontsize=8)
    cap = ("The panel, its finite-element mesh, the PZT patches (filled elements; hatched = top "
           "side) and the observer's sensors (×). Flow along x.")
    return Fig("Panel, mesh, patches and sensors", cap, fig)


def _fig_modes(inp: _Inputs) -> Fig | None:
    ms = inp.analysis.get("mode_shapes") or {}
    if not ms.get("w"):
        return None
    x, y = np.asarray(ms["x"], float), np.asarray(ms["y"], float)
    W = _farr(ms["w"])
    labels = inp.analysis.get("mode_labels", [])
    freqs = inp.analysis.get("frequencies_hz", [])
    n = W.shape[0]
    cols = 3 if n > 4 else max(n, 1)
    rows = int(math.ceil(n / cols))
    g = _geometry(inp)
    fig = _figure(11.0, 3.4 * rows + 0.4)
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
            _draw_patches(ax, g, fill=False, labels=False)
        lab = _label(labels[k]) if k < len(labels) else f"mode {k + 1}"
        f = f", {freqs[k]:.2f} Hz" if k < len(freqs) else ""
        ax.set_title(f"mode {k + 1} {lab}{f}", fontsize=10)
        ax.set_aspect("equal")
        ax.tick_params(labelsize=7)
    fig.colorbar(cs, ax=axes, shrink=0.6, label="w (normalised)")
    cap = ("Short-circuit mode shapes of the panel with the patches (contours of w, normalised to "
           "a unit peak; patch outlines drawn), (m, n) labels and natural frequencies.")
    return Fig("Mode shapes", cap, fig)


def _fig_lambda(sweep: dict, marks: list, labels: list, title: str, model: str) -> Fig | None:
    if not sweep or not sweep.get("lambda"):
        return None
    lam = np.asarray(sweep["lambda"], float)
    F, Z = _farr(sweep["frequency_hz"]), _farr(sweep["damping_ratio"])
    if F.ndim == 1:
        F, Z = F[:, None], Z[:, None]
    fig = _figure(10.0, 7.0)
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    for j in range(F.shape[1]):
        lab = _label(labels[j]) if j < len(labels) else f"mode {j + 1}"
        c = _COLORS[j % len(_COLORS)]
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


def _fig_shunt(sw: dict, xkey: str, title: str, cap: str, chosen: float | None,
               fixed_text: str, guess: float | None) -> Fig | None:
    if not sw or not sw.get(xkey):
        return None
    x = np.asarray(sw[xkey], float)
    F, Z = _farr(sw["frequency_hz"]), _farr(sw["damping_ratio"])
    if F.ndim == 1:
        F, Z = F[:, None], Z[:, None]
    fig = _figure(10.0, 7.0)
    ax1, ax2 = fig.subplots(2, 1, sharex=True)
    for j in range(F.shape[1]):
        c = _COLORS[j % len(_COLORS)]
        ax1.plot(x, F[:, j], ls="none", marker="o", ms=3, color=c, label=f"eigenvalue {j + 1} (by frequency)")
        ax2.plot(x, Z[:, j], ls="none", marker="o", ms=3, color=c)
    ax2.axhline(0.0, color="k", lw=0.8)
    unit = "H" if xkey == "L_henry" else "Ω"
    lo, hi = float(np.nanmin(x)), float(np.nanmax(x))
    handles = []
    for v, txt, ls in ((chosen, "design", "--"), (guess, "closed-form guess", ":")):
        if v is None or not math.isfinite(v):
            continue
        if lo <= v <= hi:
            ax1.axvline(v, color="k", ls=ls, lw=1.0)
            handles.append(ax2.axvline(v, color="k", ls=ls, lw=1.0, label=f"{txt}: {v:.4g} {unit}"))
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




def _fig_history(t, w, cmd, t_on, title: str, cmd_label: str, cmd_names: list,
                 limits=None, cap: str = "", metrics: dict | None = None) -> Fig:
    t = np.asarray(t, float).ravel()
    w = np.asarray(w, float)
    try:
        t_on = None if t_on is None else float(t_on)
    except (TypeError, ValueError):
        t_on = None
    if w.ndim > 1:
        w = w[:, 0]
    n = min(len(t), len(w))
    fig = _figure(10.0, 7.0)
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
            col = _COLORS[(j + 1) % len(_COLORS)]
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
    ax2.set_xlabel("time (s)")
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
        sub = (f": peak w/h {_g(metrics.get('uncontrolled_peak_w_over_h'))} → "
               f"{_g(metrics.get('controlled_peak_w_over_h'))} "
               f"({_g(metrics.get('reduction_percent'), 3)} % reduction)")
    ax1.set_title((title + sub).replace("$", r"\$"), fontsize=11)
    ax1.grid(alpha=0.3)
    ax2.grid(alpha=0.3)
    return Fig(title, cap, fig)


# --------------------------------------------------------------------------------------
# Sections
# --------------------------------------------------------------------------------------


def _section_summary(inp: _Inputs) -> Section:
    d, a = inp.design, inp.analysis
    case = d.get("case", {})
    s = Section("summary", "Summary")
    desc = (inp.case_toml or {}).get("description")
    if desc:
        s.blocks.append(Para(str(desc)))
    fl = d.get("flutter", {})
    rows = [
        ["case", case.get("name", "–")],
        ["source", case.get("source", "–")],
        ["case sha256", str(case.get("sha256", "–"))[:16] + "…"],
        ["design λ", _g(d.get("model", {}).get("lambda"))],
        ["λcr, full model (analysis)", _g(a.get("lambda_cr"))],
        ["λcr, full model (design)", _g(fl.get("lambda_cr_full"))],
        ["λcr, reduced model", _g(fl.get("lambda_cr_reduced"))],
        ["flutter frequency (Hz)", _g(a.get("flutter_frequency_hz"))],
        ["reduced basis", f"{len(d.get('model', {}).get('modes', []))} modes"],
    ]
    v = d.get("verification") or {}
    for mode in ("active", "passive"):
        m = v.get(mode)
        if m:
            rows.append([f"{mode}: peak w/h uncontrolled → controlled",
                         f"{_g(m.get('uncontrolled_peak_w_over_h'))} → {_g(m.get('controlled_peak_w_over_h'))}"
                         f" (−{_g(m.get('reduction_percent'), 3)} %)"])
    if inp.sil is not None:
        npass = sum(1 for x in inp.sil if x.get("passed"))
        rows.append(["SIL scenarios passed", f"{npass} of {len(inp.sil)}"])
    if inp.pil is not None:
        npass = sum(1 for x in inp.pil if x.get("passed"))
        rows.append(["PIL scenarios passed", f"{npass} of {len(inp.pil)}"])
    if inp.firmware is not None:
        rows.append(["firmware", f"{len(inp.firmware)} files, {_size(sum(b for _, b in inp.firmware))}"])
    if inp.firmware_eval is not None:
        rows.append(["firmware per numeric type", _eval_summary(inp.firmware_eval)])
    s.blocks.append(Table("Key numbers", ["quantity", "value"], rows))
    s.blocks.append(_paper_table(inp))
    s.blocks.append(Table("Inputs read", ["file", "size"],
                          [[n, _size(b)] for n, b in inp.read]))
    return s


def _ours(inp: _Inputs, spec):
    kind = spec[0]
    if kind == "analysis":
        return inp.analysis.get(spec[1])
    if kind == "mode_frequency":
        for lab, f in zip(inp.analysis.get("mode_labels", []), inp.analysis.get("frequencies_hz", [])):
            if tuple(lab) == tuple(spec[1]):
                return f
        return None
    if kind == "shunt":
        for sh in inp.design.get("shunts", []):
            if tuple(sh.get("mode", ())) == tuple(spec[1]):
                return sh.get(spec[2])
        return None
    if kind == "verification":
        return ((inp.design.get("verification") or {}).get(spec[1]) or {}).get(spec[2])
    return None


def _paper_table(inp: _Inputs) -> Table:
    name = inp.design.get("case", {}).get("name", "")
    spec = PAPER_VALUES.get(name)
    header = ["quantity", "paper", "ours", "difference", "note"]
    if not spec:
        return Table("The paper's numbers beside ours", header, [],
                     note=f"The paper quotes no numbers for the case '{name}'.")
    rows = []
    flutter_load = inp.analysis.get("flutter_thermal_load", "none")
    for r in spec:
        ours = _ours(inp, r["ours"])
        unit = r["unit"]
        u = f" {unit}" if unit and unit != "%" else (" %" if unit == "%" else "")
        if ours is None:
            diff, ours_t = "–", "not run" if r["ours"][0] == "verification" else "–"
        else:
            ours_t = f"{ours:.4g}{u}"
            diff = f"{100.0 * (ours - r['paper']) / abs(r['paper']):+.1f} %"
        note = r.get("note", "")
        if r["ours"] == ("analysis", "lambda_cr") and flutter_load:
            if flutter_load == "case":
                note += "; ours with the case's thermal load"
            elif flutter_load.startswith("none ("):
                note += "; ours for the unheated panel " + flutter_load[5:]
        rows.append([r["quantity"], f"{r['paper']:g}{u}", ours_t, diff, note])
    return Table("The paper's numbers beside ours", header, rows,
                 note="difference = (ours − paper) / paper.")


def _section_case(inp: _Inputs, figs: list) -> Section:
    d, a = inp.design, inp.analysis
    s = Section("case", "The case")
    g = _geometry(inp)
    m = d.get("model", {})
    lam = g.get("laminate") or {}
    toml = inp.case_toml or {}
    rows = [
        ["panel a × b (m)", f"{_g(g.get('a'))} × {_g(g.get('b'))}"],
        ["thickness h (m)", _g(m.get("h_m", a.get("reference", {}).get("thickness_m")))],
        ["boundary / in-plane", f"{g.get('boundary', '–')} / {g.get('inplane', '–')}"],
        ["laminate material", str(lam.get("material", "–"))],
        ["layup (deg)", "[" + "/".join(_g(v) for v in lam.get("angles_deg", [])) + "]"],
        ["ply thickness (m)", _g(lam.get("ply_thickness"))],
        ["mesh", f"{g.get('nx')} × {g.get('ny')} elements ({_g(g.get('dx'))} × {_g(g.get('dy'))} m), "
                 f"{a.get('dofs', m.get('dofs', '–'))} free DOFs"],
        ["flow", f"λ = {_g(m.get('lambda'))}, μ/M = {_g(m.get('mu_over_mach'))}"],
        ["thermal load", f"{(m.get('thermal') or {}).get('distribution', '–')}, amplitude "
                         f"{_g((m.get('thermal') or {}).get('amplitude_K'))} K"],
        ["buckling", f"uniform ΔTcr = {_g(a.get('dT_cr_uniform'))} K, sine T0,cr = {_g(a.get('T0_cr_sine'))} K"],
    ]
    ref = a.get("reference") or {}
    if ref:
        rows.append(["reference", f"D110 = {_g(ref.get('D110_Nm'))} N·m, ρh = {_g(ref.get('rho_h_kg_m2'))} kg/m², "
                                  f"ω0 = {_g(ref.get('omega0_rad_s'))} rad/s"])
    s.blocks.append(Table("Panel and flow", ["item", "value"], rows))

    mats = toml.get("materials")
    if isinstance(mats, dict) and mats:
        mrows = [[k, ", ".join(f"{p} = {_g(v)}" for p, v in (props or {}).items())] for k, props in mats.items()]
        s.blocks.append(Table("Materials defined in the case", ["material", "properties"], mrows))
    names = {str(lam.get("material", ""))} | {str(p.get("material")) for p in toml.get("patch", []) if p.get("material")}
    names.discard("")
    if names and not (isinstance(mats, dict) and mats):
        s.blocks.append(Para("Materials (built-in library): " + ", ".join(sorted(names)) + ".", "note"))

    side = {p.get("name"): p.get("side", "") for p in g.get("patches", [])}
    tmat = {p.get("name"): p.get("material", "") for p in toml.get("patch", []) if isinstance(p, dict)}
    prow = []
    for p in d.get("patches", []):
        prow.append([p.get("name"), tmat.get(p.get("name"), "–") or "–", side.get(p.get("name"), "–") or "–",
                     str(len(p.get("elements", []))), _g(p.get("area_m2")), _g(p.get("thickness_m")),
                     _g(p.get("Cp_farad")), _g(p.get("Cs_farad")), _g(p.get("V_max"))])
    s.blocks.append(Table("PZT patches", ["patch", "material", "side", "elements", "area (m²)", "thickness (m)",
                                          "Cp (F)", "Cs (F)", "V_max (V)"], prow))
    srow = [[x.get("name"), x.get("kind"), _g(x.get("x")), _g(x.get("y")), str(x.get("patch") or "–"),
             _g(x.get("sigma")), str(x.get("unit", ""))] for x in _sensors(inp)]
    s.blocks.append(Table("Observer sensors", ["sensor", "kind", "x (m)", "y (m)", "patch", "σ", "unit"], srow))
    f = _fig_case(inp)
    if f:
        figs.append(f)
        s.blocks.append(f)
    else:
        s.blocks.append(Para("No geometry in analysis.json: the mesh figure is omitted.", "note"))
    return s


def _section_modes(inp: _Inputs, figs: list) -> Section:
    a = inp.analysis
    s = Section("modes", "Modes")
    fo = a.get("open_circuit_frequencies_hz") or []
    rows = []
    for i, (lab, f) in enumerate(zip(a.get("mode_labels", []), a.get("frequencies_hz", []))):
        o = fo[i] if i < len(fo) else None
        rows.append([str(i + 1), _label(lab), f"{f:.3f}", "–" if o is None else f"{o:.3f}",
                     "–" if o is None else f"{100 * (o - f) / f:+.2f} %"])
    s.blocks.append(Table("Natural frequencies (with the patches)",
                          ["mode", "(m,n)", "short circuit (Hz)", "open circuit (Hz)", "shift"], rows))
    f = _fig_modes(inp)
    if f:
        figs.append(f)
        s.blocks.append(f)
    else:
        s.blocks.append(Para("analysis.json holds no mode shapes (written by `analyze --out`).", "note"))
    return s


def _section_flutter(inp: _Inputs, figs: list) -> Section:
    a, d = inp.analysis, inp.design
    s = Section("flutter", "Flutter boundary")
    fl = d.get("flutter", {})
    rows = [
        ["full model (analysis)", _g(a.get("lambda_cr")), _g(a.get("lambda_cr_damped")),
         _g(a.get("flutter_frequency_hz")), f"{a.get('n_basis', '–')} modes; coalescence "
         + " & ".join(_label(p) for p in a.get("flutter_pair", []))],
        ["full model (design)", _g(fl.get("lambda_cr_full")), "–", "–", ""],
        ["reduced model (design)", _g(fl.get("lambda_cr_reduced")), _g(fl.get("lambda_cr_reduced_damped")), "–",
         f"{len(d.get('model', {}).get('modes', []))} modes"],
    ]
    s.blocks.append(Table("λcr", ["model", "λcr (undamped)", f"λcr (μ/M = {_g(a.get('mu_over_mach'))})",
                                  "flutter frequency (Hz)", "note"], rows))
    lam_d = d.get("model", {}).get("lambda")
    f1 = _fig_lambda(a.get("sweep") or {}, [(a.get("lambda_cr"), "λcr", "--"),
                                            (a.get("lambda_cr_damped"), "λcr damped", "-."),
                                            (lam_d, "design λ", ":")],
                     a.get("mode_labels", []), "Frequency and damping versus λ, full model", "full model")
    sw = (d.get("sweeps") or {}).get("lambda") or {}
    f2 = _fig_lambda(sw, [(fl.get("lambda_cr_reduced"), "λcr", "--"),
                          (fl.get("lambda_cr_reduced_damped"), "λcr damped", "-."),
                          (lam_d, "design λ", ":")],
                     d.get("model", {}).get("modes", []), "Frequency and damping versus λ, reduced model",
                     f"reduced model ({len(d.get('model', {}).get('modes', []))} modes)")
    for f, what in ((f1, "analysis.json has no λ sweep"), (f2, "design.json has no reduced-model λ sweep")):
        if f:
            figs.append(f)
            s.blocks.append(f)
        else:
            s.blocks.append(Para(what + ".", "note"))
    return s


def _slowest(z: np.ndarray, k: int = 4) -> list:
    """The ``k`` slowest poles (largest |z|), conjugate pairs listed once."""
    zz = z[z.imag >= -1e-15] if z.size else z
    order = np.argsort(-np.abs(zz), kind="stable")
    return [zz[i] for i in order[:k]]


def _pole_rows(z: np.ndarray, ts: float | None, k: int = 4) -> list:
    rows = []
    for p in _slowest(z, k):
        row = [f"{p.real:.6f} {'+' if p.imag >= 0 else '−'} {abs(p.imag):.6f}j", f"{abs(p):.6f}"]
        if ts and abs(p) > 0:
            sc = np.log(complex(p)) / ts
            wn = abs(sc)
            row += [f"{abs(sc.imag) / (2 * math.pi):.2f}", f"{-sc.real / wn:.4f}" if wn else "–"]
        else:
            row += ["–", "–"]
        rows.append(row)
    return rows


def _section_active(inp: _Inputs) -> Section:
    d = inp.design
    s = Section("active", "Active design (LQR + observer)")
    act = d.get("active")
    if not act:
        s.blocks.append(Para("design.json holds no active design.", "note"))
        return s
    lqr, obs = act.get("lqr", {}), act.get("observer", {})
    K = _farr(lqr.get("K", [[np.nan]]))
    ts = act.get("sample_period_s")
    pz = _cplx(lqr.get("poles", [])) if lqr.get("poles") else np.zeros(0, complex)
    oz = _cplx(obs.get("poles", [])) if obs.get("poles") else np.zeros(0, complex)
    pc = _cplx(lqr.get("poles_continuous", [])) if lqr.get("poles_continuous") else np.zeros(0, complex)
    names = [p.get("name") for p in d.get("patches", [])]
    rows = [
        ["sample rate", f"{_g(act.get('rate_hz'), 6)} Hz (T = {_g(ts)} s)"],
        ["input", str(act.get("input", "–"))],
        ["V_max (V) / u_max", f"{_g(act.get('V_max'))} / {_g(act.get('u_max'))}"],
        ["LQR weights q / r", f"{_g(lqr.get('q_weight'))} / {_g(lqr.get('r_weight'))}"],
        ["gain K", f"{K.shape[0]} × {K.shape[1] if K.ndim > 1 else 1}, max |K| = {_g(np.nanmax(np.abs(K)))}"],
    ]
    for i in range(K.shape[0] if K.ndim > 1 else 0):
        nm = names[i] if i < len(names) else f"input {i + 1}"
        rows.append([f"  row {nm}", f"max |K| = {_g(np.nanmax(np.abs(K[i])))}, ‖K‖₂ = {_g(float(np.linalg.norm(K[i])))}"])
    rows += [
        ["closed loop: max |z|", _g(float(np.max(np.abs(pz))) if pz.size else None, 6)],
        ["closed loop (continuous design): max Re s", _g(float(np.max(pc.real)) if pc.size else None, 5)],
        ["observer: form / sensors", f"{obs.get('form', '–')} / {len(obs.get('sensors', []))}"],
        ["observer: max |z|", _g(float(np.max(np.abs(oz))) if oz.size else None, 6)],
    ]
    s.blocks.append(Table("Gains and poles", ["item", "value"], rows))
    hdr = ["z", "|z|", "f (Hz)", "ζ"]
    s.blocks.append(Table("Slowest closed-loop (regulator) poles", hdr, _pole_rows(pz, ts),
                          note="f and ζ of s = ln(z)/T; conjugate pairs listed once."))
    s.blocks.append(Table("Slowest observer poles", hdr, _pole_rows(oz, ts)))
    pl = d.get("placement")
    if pl:
        rows = _flatten(pl, limit=60)
        s.blocks.append(Table("Patch placement (genetic algorithm)", ["item", "value"], [list(r) for r in rows]))
    else:
        s.blocks.append(Para("Patch placement: not run (the case has no [placement]).", "note"))
    return s


def _section_passive(inp: _Inputs, figs: list) -> Section:
    d = inp.design
    s = Section("passive", "Passive design (R-L shunts)")
    shunts = d.get("shunts") or []
    rows = [[x.get("patch"), _label(x.get("mode")), _g(x.get("R_ohm")), _g(x.get("L_henry")), _g(x.get("Cp_farad")),
             _g(x.get("Cs_farad")), _g(x.get("area_m2")), _g(x.get("electrical_frequency_hz")), _g(x.get("K2")),
             _g(x.get("current_limit_A"))] for x in shunts]
    s.blocks.append(Table("Shunts", ["patch", "mode", "R (Ω)", "L (H)", "Cp (F)", "Cs (F)", "area (m²)",
                                     "f_e (Hz)", "K²", "I limit (A)"], rows))
    pa = d.get("passive") or {}
    if pa:
        tuned = pa.get("tuned_at") or {}
        prow = [["ζ_min in the flutter band (shunted)", _g(pa.get("zeta_min"))],
                ["ζ_min short circuit", _g(pa.get("zeta_short_circuit"))],
                ["flutter band (Hz)", _g(pa.get("band_hz"))],
                ["tuned at", f"λ = {_g(tuned.get('lambda'))}, ΔT = {_g(tuned.get('dT'))} K ({tuned.get('reason', '')})"]]
        for i, gss in enumerate(pa.get("closed_form_guess") or []):
            nm = shunts[i].get("patch") if i < len(shunts) else f"shunt {i + 1}"
            prow.append([f"closed-form guess, {nm}", f"R = {_g(gss.get('R_ohm'))} Ω, L = {_g(gss.get('L_henry'))} H"])
        s.blocks.append(Table("Tuning", ["item", "value"], prow))
    sw = (d.get("sweeps") or {}).get("shunt") or {}
    if not sw:
        s.blocks.append(Para("design.json holds no shunt sweeps.", "note"))
        return s
    patch = sw.get("patch")
    sh = next((x for x in shunts if x.get("patch") == patch), shunts[0] if shunts else {})
    idx = next((i for i, x in enumerate(shunts) if x.get("patch") == patch), 0)
    cfg = pa.get("closed_form_guess") or []
    guess = cfg[idx] if idx < len(cfg) and isinstance(cfg[idx], dict) else {}
    specs = [
        ("L_at_fixed_R", "L_henry", f"Shunt {patch}: frequency and damping versus L",
         "R_ohm", "paper Fig. 5", sh.get("L_henry"), guess.get("L_henry")),
        ("R_at_optimal_L", "R_ohm", f"Shunt {patch}: frequency and damping versus R",
         "L_henry", "paper Fig. 6", sh.get("R_ohm"), guess.get("R_ohm")),
        ("L_at_optimal_R", "L_henry", f"Shunt {patch}: frequency and damping versus L at the optimal R",
         "R_ohm", "paper Fig. 7", sh.get("L_henry"), guess.get("L_henry")),
    ]
    for key, xkey, title, fixed, ref, chosen, gv in specs:
        one = sw.get(key)
        if not one:
            s.blocks.append(Para(f"design.json has no '{key}' shunt sweep.", "note"))
            continue
        fv = np.asarray(one.get(fixed, [np.nan]), float)
        fixed_text = (f"R = {_g(fv[0])} Ω" if fixed == "R_ohm" else f"L = {_g(fv[0])} H")
        cap = (f"Frequencies and damping ratios of the flutter-band eigenvalues of the shunted panel "
               f"({fixed_text} fixed; cf. {ref}); dashed: the design value, dotted: the closed-form guess.")
        f = _fig_shunt(one, xkey, title, cap, chosen, fixed_text, gv)
        if f:
            figs.append(f)
            s.blocks.append(f)
    return s


_METRICS = [
    ("uncontrolled_peak_w_over_h", "peak w/h, uncontrolled"),
    ("controlled_peak_w_over_h", "peak w/h, controlled"),
    ("reduction_percent", "peak reduction (%)"),
    ("uncontrolled_amplitude_w_over_h", "oscillation amplitude w/h, uncontrolled"),
    ("controlled_amplitude_w_over_h", "oscillation amplitude w/h, controlled"),
    ("amplitude_reduction_percent", "amplitude reduction (%)"),
    ("static_w_over_h", "static w/h"),
    ("settling_cycles", "settling (cycles)"),
    ("max_command_ratio", "max command ratio"),
    ("lco_frequency_hz", "LCO frequency (Hz)"),
]


def _section_verification(inp: _Inputs, figs: list) -> Section:
    d = inp.design
    s = Section("verification", "Nonlinear verification (Python reference)")
    v = d.get("verification") or {}
    modes = [m for m in ("active", "passive") if v.get(m)]
    if not modes:
        s.blocks.append(Para("Verification: not run (design written with --no-verify).", "note"))
        return s
    rows = [[label] + [_g(v[m].get(k)) for m in modes] for k, label in _METRICS]
    s.blocks.append(Table(f"Metrics (control switched on at t_on = {_g(v.get('t_on_s'))} s, "
                          f"end {_g(v.get('t_end_s'))} s)", ["metric"] + modes, rows,
                          note="max command ratio: |V|/V_max (active), |I|/I_limit (passive)."))
    h = inp.verification
    if h is None:
        s.blocks.append(Para("design_verification.npz: not present, so no time histories.", "note"))
        return s
    t = h.get("t_s")
    if t is None:
        raise ReportError(f"{inp.run_dir / 'design_verification.npz'}: no 't_s' array")
    t_on = v.get("t_on_s")
    names = [p.get("name") for p in d.get("patches", [])]
    if "active" in modes and "active_w_over_h" in h:
        u = d.get("active", {}).get("u_max")
        ncmd = h["active_command"].shape[1] if "active_command" in h and h["active_command"].ndim > 1 else 1
        f = _fig_history(t, h["active_w_over_h"], h.get("active_command"), t_on, "Active control",
                         "command V/V_max", names, limits=[u] * ncmd if u is not None else None,
                         metrics=v["active"],
                         cap="Active control (LQR + observer) on the nonlinear plant: w/h at the response "
                             "point and the commanded voltage ratio per patch (dashed: saturation). Shaded: "
                             "uncontrolled limit-cycle flutter before t_on.")
        figs.append(f)
        s.blocks.append(f)
    if "passive" in modes and "passive_w_over_h" in h:
        cur = h.get("passive_current_A")
        lims = [x.get("current_limit_A") for x in d.get("shunts", [])]
        shn = [x.get("patch") for x in d.get("shunts", [])] or names
        tp = h.get("passive_t_s", t)             # the passive run has its own time axis
        f = _fig_history(tp, h["passive_w_over_h"], None if cur is None else 1e3 * np.asarray(cur, float), t_on,
                         "Passive control (R-L shunts)", "shunt current (mA)", shn,
                         limits=[None if x is None else 1e3 * x for x in lims], metrics=v["passive"],
                         cap="Passive R-L shunts on the nonlinear plant: w/h at the response point and the "
                             "shunt current per patch (dashed: current limit). Shaded: short circuit "
                             "(uncontrolled) before t_on.")
        figs.append(f)
        s.blocks.append(f)
    return s


def _section_firmware(inp: _Inputs) -> Section:
    s = Section("firmware", "Firmware")
    if inp.firmware is None:
        s.blocks.append(Para("Firmware: not generated (no firmware/ folder).", "note"))
    else:
        rows = [[n, str(b), _size(b)] for n, b in inp.firmware]
        total = sum(b for _, b in inp.firmware)
        s.blocks.append(Table("Files in firmware/", ["file", "bytes", "size"], rows,
                              note=f"{len(rows)} files, {_size(total)} in all."))
        fp = inp.footprint
        if fp is None:
            s.blocks.append(Para("No firmware/footprint.json.", "note"))
        elif isinstance(fp, list) and fp and all(isinstance(x, dict) for x in fp):
            keys = list(dict.fromkeys(k for x in fp for k in x))
            s.blocks.append(Table("Footprint (firmware/footprint.json)", keys,
                                  [[_g(x.get(k)) for k in keys] for x in fp]))
        else:
            s.blocks.append(Table("Footprint (firmware/footprint.json)", ["item", "value"],
                                  [list(r) for r in _flatten(fp)]))
    s.blocks.extend(_firmware_types_blocks(inp.firmware_eval))
    return s


# Firmware per numeric type (firmware_eval.json) ---------------------------------------

_EVAL_NOTE = (
    "One row per numeric type and PIL board. Footprint: arm-none-eabi-size of controller.o + shunt.o "
    "built for the board's CPU at -Os (as the Makefile's cortex-m4 / cortex-m3 targets), bytes. Stack: "
    "GCC -fstack-usage of <prefix>_step and <prefix>_shunt_step, bytes. Instructions: host x86-64 "
    "instructions per controller step and per shunt step, counted by valgrind callgrind (-O2) over the "
    "test-vector steps; they compare the types, they are not a Cortex-M cycle count. Back-to-back: the "
    "worst |u - u_ref| over the test vectors of the compiled C against the double Python reference, "
    "and its bound from manifest.json: double, the 1e-13 full-scale allowance; float, the arithmetic "
    "rounding bound for float-stored coefficients (the measured error also holds the rounding of the "
    "coefficients to float, so the float ratio is indicative, not a proof); fixed, the quantisation, "
    "rounding and arithmetic bound against the double coefficients. Host test: the firmware's "
    "test_runner (make test); PIL: the same runner cross-compiled and run in QEMU on the board. "
    "Soft-float calls: libgcc floating-point routines controller.o and shunt.o call; fixed point is "
    "integer only, so the list must be empty on the FPU-less Cortex-M3 (mps2-an385); double on the "
    "Cortex-M4F is emulated in software (its FPU is single precision).")


def _d(x) -> dict:
    return x if isinstance(x, dict) else {}


def _maxf(x):
    try:
        v = [float(a) for a in (x if isinstance(x, (list, tuple)) else [x])]
        return max(v) if v else None
    except (TypeError, ValueError):
        return None


def _verdict(item: dict) -> str:
    if "not_run" in item:
        return "not run"
    if "error" in item:
        return "error"
    return "PASS" if item.get("passed") is True else "FAIL" if item.get("passed") is False else "–"


def _first(text) -> str:
    lines = str(text).strip().splitlines()
    return lines[0] if lines else ""


_TYPE_ORDER = ("double", "float", "fixed")


def _ordered(d: dict, order) -> list:
    from flutterquell.harness.firmware_eval import _ordered as ordered
    return ordered(d, order)


def _eval_summary(ev: dict) -> str:
    types = dict(_ordered(_d(ev.get("types")), _TYPE_ORDER))
    host = [_verdict(_d(r.get("host_test"))) for r in types.values() if "error" not in r]
    pil = [_verdict(_d(p)) for r in types.values() if "error" not in r for p in _d(r.get("pil")).values()]
    ran = [v for v in pil if v != "not run"]
    gen_err = [t for t, r in types.items() if "error" in r]
    parts = [", ".join(types) or "none",
             f"host tests {host.count('PASS')} of {len(host)} passed"]
    parts.append(f"PIL {ran.count('PASS')} of {len(ran)} passed" if ran else "PIL not run")
    if gen_err:
        parts.append(f"generation failed: {', '.join(gen_err)}")
    return "; ".join(parts)


def _firmware_types_blocks(ev: dict | None) -> list:
    """The per-type table from :func:`harness.firmware_eval.rows` (the one flattening of
    firmware_eval.json into type x board rows; it reads the file's values, computes nothing)."""
    if ev is None:
        return [Para("Firmware per numeric type: not run (no firmware_eval.json; "
                     "`flutterquell firmware DIR` writes it).", "note")]
    from flutterquell.harness.firmware_eval import rows as eval_rows
    types = dict(_ordered(_d(ev.get("types")), _TYPE_ORDER))
    rows, b2b, notes, not_run = [], [], [], {}
    for r in eval_rows({"types": types}):
        t, m = r["type"], r["board"]
        if "error" in r:
            rows.append([t, "–"] + ["–"] * 9 + ["error", "–", "–"])
            notes.append(f"{t}: generation failed: {_first(r['error'])}")
            continue
        pil_note = r.get("pil_note") or ""
        if r["pil"] == "not run":
            not_run.setdefault(("PIL", _first(pil_note[len("not run: "):])), []).append(f"{t} on {m}")
        elif r["pil"] in ("error", "FAIL"):
            notes.append(f"{t} on {m}: PIL: {_first(pil_note or 'no summary line')}")
        fh = r.get("float_helpers")
        if fh:
            notes.append((f"{t} on {m}: soft-float calls: {', '.join(map(str, fh))}.", "note" if t == "fixed" else "p"))
        elif fh is not None and t == "fixed":
            notes.append((f"{t} on {m}: no soft-float call (integer only).", "p"))
        instr_na = "not run" if str(r.get("instr_note") or "").startswith("not run") else \
            "error" if r.get("instr_note") else "–"
        rows.append([t, m + (f": {r['cpu']}" if r.get("cpu") else ""), _g(r.get("text")), _g(r.get("data")),
                     _g(r.get("bss")), _g(r.get("stack_step")), _g(r.get("stack_shunt_step")),
                     _g(r["instr_step"], 4) if r.get("instr_step") is not None else instr_na,
                     _g(r["instr_shunt_step"], 3) if r.get("instr_shunt_step") is not None else instr_na,
                     _g(r.get("u_err"), 3), _g(r.get("u_bound"), 3), r["host"], r["pil"],
                     _g(len(fh)) if fh is not None else "–"])
    for t, r in types.items():                     # per type (not per board): back-to-back, tools
        if "error" in r:
            continue
        b, ins, h = _d(r.get("back_to_back")), _d(r.get("instructions")), _d(r.get("host_test"))
        if "error" in b:
            notes.append(f"{t}: back-to-back: {_first(b['error'])}")
        else:
            b2b.append([t, _g(b.get("steps")), _g(_maxf(b.get("u_max_error")), 3), _g(_maxf(b.get("u_bound")), 3),
                        _g(b.get("u_ratio"), 3), _g(_maxf(b.get("i_max_error")), 3), _g(_maxf(b.get("i_bound")), 3),
                        _g(b.get("i_ratio"), 3)])
        if "not_run" in ins:
            not_run.setdefault(("instruction counts", _first(ins["not_run"])), []).append(t)
        elif "error" in ins:
            notes.append(f"{t}: instruction counts: {_first(ins['error'])}")
        if "error" in h:
            notes.append(f"{t}: host test: {_first(h['error'])}")
        elif h.get("passed") is False:
            notes.append(f"{t}: host test: {_first(h.get('summary', ''))}")
    blocks = [Table("Firmware per numeric type",
                    ["type", "board", "text (B)", "data (B)", "bss (B)", "stack _step (B)",
                     "stack _shunt_step (B)", "instr / controller step", "instr / shunt step",
                     "max |u − u_ref|", "bound", "host test", "PIL", "soft-float calls"],
                    rows, note=_EVAL_NOTE)]
    if b2b:
        blocks.append(Table("Back-to-back against the double reference (test-vector inputs)",
                            ["type", "steps", "max |u − u_ref|", "bound u", "ratio u", "max |i − i_ref| (A)",
                             "bound i (A)", "ratio i"], b2b,
                            note="Worst over the outputs (u normalised V / V_max, i the shunt current); "
                                 "ratio: the largest error / bound over the outputs."))
    for (what, reason), items in not_run.items():
        blocks.append(Para(f"{what} not run ({', '.join(items)}): {reason}", "note"))
    for n in notes:
        blocks.append(Para(*n) if isinstance(n, tuple) else Para(n, "note"))
    return blocks


def _verdict_rows(scen: list) -> list:
    rows = []
    for x in scen:
        p = x.get("passed")
        rows.append([str(x.get("name", "–")), str(x.get("mode", "–")), _g(x.get("uncontrolled_peak_w_over_h")),
                     _g(x.get("controlled_peak_w_over_h")), _g(x.get("reduction_percent"), 3),
                     _g(x.get("max_command_ratio"), 3), str(x.get("criterion", "–")),
                     "PASS" if p is True else "FAIL" if p is False else "–"])
    return rows


def _scenario_figs(scen: list, hist: dict | None, label: str, d: dict) -> list:
    out = []
    if not hist:
        return out
    names = [p.get("name") for p in d.get("patches", [])]
    for x in scen:
        nm = str(x.get("name", ""))
        t, w = hist.get(f"{nm}_t"), hist.get(f"{nm}_w_over_h")
        if t is None or w is None:
            continue
        mode = x.get("mode", "")
        cl = "command V/V_max" if mode == "active" else "command (shunt current)" if mode == "passive" else "command"
        verdict = "PASS" if x.get("passed") is True else "FAIL" if x.get("passed") is False else ""
        f = _fig_history(t, w, hist.get(f"{nm}_command"), x.get("t_on_s"), f"{label} {nm} ({mode}) {verdict}".strip(),
                         cl, names, metrics=x,
                         cap=f"{label} scenario '{nm}': w/h and the command of the generated firmware in the loop"
                             + (f" (criterion: {x.get('criterion')})." if x.get("criterion") else "."))
        out.append(f)
    return out


def _section_loop(inp: _Inputs, figs: list, which: str) -> Section:
    label = which.upper()
    if which == "sil":
        s = Section("sil", "Software in the loop (SIL)")
        scen, hist = inp.sil, inp.sil_histories
        if scen is None:
            s.blocks.append(Para("SIL: not run (no sil/results.json).", "note"))
            return s
    else:
        s = Section("pil", "Processor in the loop (PIL)")
        scen, hist = inp.pil, inp.pil_histories
        if inp.pil_files is None:
            s.blocks.append(Para("PIL: not run (no pil/ folder).", "note"))
            return s
        s.blocks.append(Table("Files in pil/", ["file", "size"], [[n, _size(b)] for n, b in inp.pil_files]))
        if scen is None:
            s.blocks.append(Para("No pil/results.json: no verdicts.", "note"))
            return s
    npass = sum(1 for x in scen if x.get("passed") is True)
    s.blocks.append(Table(f"{label} verdicts: {npass} of {len(scen)} passed",
                          ["scenario", "mode", "peak w/h uncontrolled", "peak w/h controlled", "reduction (%)",
                           "max command ratio", "criterion", "verdict"], _verdict_rows(scen)))
    fl = _scenario_figs(scen, hist, label, inp.design)
    if hist is None:
        s.blocks.append(Para(f"No {which}/histories.npz: no time histories.", "note"))
    for f in fl:
        figs.append(f)
        s.blocks.append(f)
    return s


def _section_appendix(inp: _Inputs) -> Section:
    s = Section("appendix", "Appendix: the case file")
    text = (inp.design.get("case") or {}).get("toml")
    s.blocks.append(Pre(text) if isinstance(text, str) else Para("design.json holds no case text.", "note"))
    return s


def _build(inp: _Inputs):
    figs: list = []
    sections = [
        _section_summary(inp),
        _section_case(inp, figs),
        _section_modes(inp, figs),
        _section_flutter(inp, figs),
        _section_active(inp),
        _section_passive(inp, figs),
        _section_verification(inp, figs),
        _section_firmware(inp),
        _section_loop(inp, figs, "sil"),
        _section_loop(inp, figs, "pil"),
        _section_appendix(inp),
    ]
    for i, f in enumerate(figs, 1):
        f.number = i
    return sections, figs


# --------------------------------------------------------------------------------------
# HTML
# --------------------------------------------------------------------------------------

_CSS = """
body{font-family:-apple-system,"Segoe UI",Helvetica,Arial,sans-serif;margin:0 auto;max-width:1100px;
padding:1.2em 2em 3em;color:#1b1b1b;line-height:1.4}
h1{font-size:1.7em;margin-bottom:.1em}h2{border-bottom:2px solid #3a6ea5;padding-bottom:.15em;margin-top:1.8em}
.sub{color:#555;margin-top:0}nav ol{columns:2;font-size:.95em}nav a{color:#3a6ea5;text-decoration:none}
table{border-collapse:collapse;margin:.4em 0 1.2em;font-size:.88em}
caption{text-align:left;font-weight:600;padding:.3em 0;font-size:1.02em}
th,td{border:1px solid #c9d3df;padding:.25em .6em;text-align:left;vertical-align:top}
th{background:#e8eef6}tr:nth-child(even) td{background:#f6f8fb}td.num{text-align:right;font-variant-numeric:tabular-nums}
.tnote{font-size:.85em;color:#555;margin:-.9em 0 1.2em}
.note{color:#7a5a00;background:#fff8e1;border-left:4px solid #f0c040;padding:.3em .7em}
figure{margin:1em 0 2em}figure img{max-width:100%;border:1px solid #ddd}
figcaption{font-size:.9em;color:#333;margin-top:.3em}pre{background:#f4f4f4;padding:.8em;overflow-x:auto;font-size:.82em}
.PASS{color:#17692b;font-weight:700}.FAIL{color:#b00020;font-weight:700}
"""

_NUM = re.compile(r"^[+\-−]?(\d+\.?\d*|\.\d+)([eE][+\-]?\d+)?( ?%| [A-Za-zΩ]+)?$")


def _is_num(s: str) -> bool:
    return bool(_NUM.match(s.strip())) or s.strip() == "–"


def _num_cols(t: Table) -> list:
    n = len(t.header)
    out = []
    for j in range(n):
        cells = [r[j] for r in t.rows if j < len(r)]
        out.append(bool(cells) and all(_is_num(str(c)) for c in cells) and
                   any(str(c).strip() != "–" for c in cells))
    return out


def _html_table(t: Table) -> str:
    e = html.escape
    if not t.rows:
        return (f"<p><strong>{e(t.title)}</strong></p>" + (f'<p class="note">{e(t.note)}</p>' if t.note else ""))
    num = _num_cols(t)
    out = [f"<table><caption>{e(t.title)}</caption><thead><tr>"]
    out += [f"<th>{e(str(h))}</th>" for h in t.header]
    out.append("</tr></thead><tbody>")
    for r in t.rows:
        out.append("<tr>")
        for j, c in enumerate(r):
            c = str(c)
            cls = ' class="num"' if j < len(num) and num[j] else ""
            if c in ("PASS", "FAIL"):
                cls = f' class="{c}"'
            out.append(f"<td{cls}>{e(c)}</td>")
        out.append("</tr>")
    out.append("</tbody></table>")
    if t.note:
        out.append(f'<p class="tnote">{e(t.note)}</p>')
    return "".join(out)


def _html(inp: _Inputs, sections: list) -> str:
    e = html.escape
    case = inp.design.get("case", {}).get("name", "")
    gen = inp.design.get("generator", {})
    parts = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
             '<meta name="viewport" content="width=device-width, initial-scale=1">',
             f"<title>flutterquell report: {e(case)}</title><style>{_CSS}</style></head><body>",
             f"<header><h1>Flutter suppression report: {e(case)}</h1>",
             f'<p class="sub">{e(gen.get("name", "flutterquell"))} {e(str(gen.get("version", "")))}'
             f" · run folder {e(inp.run_dir.name)}</p></header>",
             "<nav><ol>" + "".join(f'<li><a href="#{s.key}">{e(s.title)}</a></li>' for s in sections) + "</ol></nav>"]
    for s in sections:
        parts.append(f'<section id="{s.key}"><h2>{e(s.title)}</h2>')
        for b in s.blocks:
            if isinstance(b, Table):
                parts.append(_html_table(b))
            elif isinstance(b, Para):
                cls = ' class="note"' if b.kind == "note" else ""
                parts.append(f"<p{cls}>{e(b.text)}</p>")
            elif isinstance(b, Pre):
                parts.append(f"<pre>{e(b.text)}</pre>")
            elif isinstance(b, Fig):
                data = base64.b64encode(b.png).decode("ascii")
                parts.append(f'<figure id="fig{b.number}"><img alt="{e(b.title)}" src="data:image/png;base64,{data}">'
                             f"<figcaption><strong>Figure {b.number}. {e(b.title)}.</strong> {e(b.caption)}"
                             "</figcaption></figure>")
        parts.append("</section>")
    parts.append("</body></html>\n")
    return "\n".join(parts)


# --------------------------------------------------------------------------------------
# PDF: text pages drawn with matplotlib, then one page per figure
# --------------------------------------------------------------------------------------

class _TextPages:
    W, H = 8.27, 11.69                  # A4 portrait, inches
    M = 0.6                             # margin
    FS = 7.0                            # table font size (pt)

    def __init__(self, pdf, footer: str):
        self.pdf, self.footer = pdf, footer
        self.fig = None
        self.pages = 0
        self.line = self.FS * 1.55 / 72.0
        self.cw = 0.6021 * self.FS / 72.0          # DejaVu Sans Mono advance width
        self.max_chars = int((self.W - 2 * self.M) / self.cw)

    def _new(self):
        self._flush()
        self.fig = _figure_plain(self.W, self.H)
        self.y = self.H - self.M
        self.pages += 1

    def _flush(self):
        if self.fig is not None:
            self.fig.text(0.5, 0.35 / self.H, f"{self.footer} · page {self.pages}", ha="center", va="bottom",
                          fontsize=7, color="0.4")
            self.pdf.savefig(self.fig)
            self.fig = None

    def close(self):
        self._flush()

    def room(self, h: float) -> bool:
        return self.fig is not None and self.y - h >= self.M + 0.2

    def ensure(self, h: float):
        if not self.room(h):
            self._new()

    def _text(self, x, y, s, **kw):
        self.fig.text(x / self.W, y / self.H, s.replace("$", r"\$"), va="top", **kw)

    def title(self, text: str, sub: str):
        self.ensure(0.9)
        self._text(self.M, self.y, text, fontsize=16, fontweight="bold")
        self.y -= 0.34
        self._text(self.M, self.y, sub, fontsize=9, color="0.3")
        self.y -= 0.35

    def heading(self, text: str):
        self.ensure(0.35 + 8 * self.line)       # keep the heading with what follows
        self.y -= 0.08
        self._text(self.M, self.y, text, fontsize=11.5, fontweight="bold", color="#1d4f86")
        self.y -= 0.22
        self.fig.add_artist(_hline(self.M, self.W - self.M, self.y + 0.04, self.W, self.H, "#3a6ea5", 0.8))
        self.y -= 0.06

    def para(self, text: str, note: bool = False):
        lines = textwrap.wrap(text, int(self.max_chars * 0.95)) or [""]
        for ln in lines:
            self.ensure(self.line * 1.1)
            self._text(self.M, self.y, ln, fontsize=self.FS + 0.5, style="italic" if note else "normal",
                       color="#7a5a00" if note else "black")
            self.y -= self.line * 1.1
        self.y -= self.line * 0.4

    def table(self, t: Table):
        if not t.rows:
            self.para(f"{t.title}: {t.note}" if t.note else t.title, note=True)
            return
        ncol = len(t.header)
        cells = [[str(c) for c in r] + [""] * (ncol - len(r)) for r in t.rows]
        head = [str(h) for h in t.header]
        cellw = [max([0] + [len(r[j]) for r in cells]) for j in range(ncol)]
        widths = [max(len(head[j]), cellw[j]) for j in range(ncol)]
        floor = [max(cellw[j], max(len(wd) for wd in (head[j].split() or [""]))) for j in range(ncol)]
        gap = 2
        avail = self.max_chars - gap * (ncol - 1)
        while sum(widths) > avail:
            slack = [w - f for w, f in zip(widths, floor)]
            j = int(np.argmax(slack))
            if slack[j] > 0:                           # first wrap the headers at spaces
                widths[j] -= min(slack[j], sum(widths) - avail)
                continue
            j = int(np.argmax(widths))                 # then narrow the widest column (cells wrap)
            if widths[j] <= 10:
                break
            widths[j] = max(10, widths[j] - (sum(widths) - avail))

        def clip(s, w):
            return s if len(s) <= w else s[:max(1, w - 1)] + "…"

        def wrap(s, w):
            return textwrap.wrap(s, w, break_on_hyphens=False) or [""] if len(s) > w else [s]

        num = _num_cols(t)
        xs = [self.M]
        for w in widths[:-1]:
            xs.append(xs[-1] + (w + gap) * self.cw)
        total_w = (sum(widths) + gap * (ncol - 1)) * self.cw
        lines = [[wrap(c, widths[j]) for j, c in enumerate(r)] for r in cells]
        hlines = [wrap(h, widths[j]) for j, h in enumerate(head)]
        nh = max(len(h) for h in hlines)

        def header(cont: bool):
            self._text(self.M, self.y, t.title + (" (continued)" if cont else ""), fontsize=self.FS + 1.5,
                       fontweight="bold")
            self.y -= self.line * 1.3
            for j, h in enumerate(hlines):
                x = xs[j] + (widths[j] * self.cw if num[j] else 0)
                for k, ln in enumerate(h):
                    self._text(x, self.y - k * self.line, clip(ln, widths[j]), fontsize=self.FS,
                               family="monospace", fontweight="bold", ha="right" if num[j] else "left")
            self.y -= self.line * nh
            self.fig.add_artist(_hline(self.M, self.M + total_w, self.y + 0.2 * self.line, self.W, self.H, "k", 0.6))

        first = sum(max(len(c) for c in r) for r in lines[:3])
        self.ensure(self.line * (1.5 + nh + first))
        header(False)
        for i, r in enumerate(lines):
            nl = max(len(c) for c in r)
            if not self.room(self.line * nl):
                self._new()
                header(True)
            if i % 2 == 1:
                from matplotlib.patches import Rectangle
                self.fig.add_artist(Rectangle((self.M / self.W, (self.y - (nl - 0.2) * self.line) / self.H),
                                              total_w / self.W, nl * self.line / self.H,
                                              transform=self.fig.transFigure, facecolor="#eef2f8",
                                              edgecolor="none", zorder=-1))
            for j, c in enumerate(r):
                x = xs[j] + (widths[j] * self.cw if num[j] else 0)
                for k, ln in enumerate(c):
                    self._text(x, self.y - k * self.line, clip(ln, widths[j]), fontsize=self.FS,
                               family="monospace", ha="right" if num[j] else "left")
            self.y -= self.line * nl
        if t.note:
            self.y -= 0.2 * self.line
            self.para(t.note, note=False)
        else:
            self.y -= self.line * 0.8


def _figure_plain(w, h):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    fig = Figure(figsize=(w, h))
    FigureCanvasAgg(fig)
    return fig


def _hline(x0, x1, y, W, H, color, lw):
    from matplotlib.lines import Line2D
    return Line2D([x0 / W, x1 / W], [y / H, y / H], color=color, lw=lw)


def _pdf(inp: _Inputs, sections: list, figs: list) -> tuple[bytes, int, int]:
    from matplotlib.backends.backend_pdf import PdfPages
    case = inp.design.get("case", {}).get("name", "")
    buf = io.BytesIO()
    meta = {"Title": f"flutterquell report: {case}", "Creator": "flutterquell report",
            "Producer": "matplotlib", "CreationDate": None}
    with PdfPages(buf, metadata=meta) as pdf:
        tp = _TextPages(pdf, f"flutterquell report: {case}")
        tp._new()
        gen = inp.design.get("generator", {})
        tp.title(f"Flutter suppression report: {case}",
                 f"{gen.get('name', 'flutterquell')} {gen.get('version', '')} · run folder {inp.run_dir.name} · "
                 f"{len(figs)} figures follow the tables")
        for s in sections:
            if s.key == "appendix":
                continue
            tp.heading(s.title)
            for b in s.blocks:
                if isinstance(b, Table):
                    tp.table(b)
                elif isinstance(b, Para):
                    tp.para(b.text, note=b.kind == "note")
                elif isinstance(b, Fig):
                    tp.para(f"→ Figure {b.number}: {b.title}.")
        tp.close()
        summary_pages = tp.pages
        for f in figs:
            f.figure.suptitle(f"Figure {f.number}. {f.title}", fontsize=12, fontweight="bold")
            pdf.savefig(f.figure)
        pages = pdf.get_pagecount()
    data = buf.getvalue()
    return data, pages, summary_pages


# --------------------------------------------------------------------------------------
# Entry points
# --------------------------------------------------------------------------------------


def _render_png(fig: Fig) -> bytes:
    b = io.BytesIO()
    fig.figure.savefig(b, format="png", dpi=100, metadata={"Software": None})
    return b.getvalue()


def _umask() -> int:
    old = os.umask(0o022)
    os.umask(old)
    return old


def _atomic_write(folder: Path, name: str, data: bytes) -> str:
    fd, tmp = tempfile.mkstemp(prefix=f".{name}.", suffix=".tmp", dir=folder)
    try:
        os.chmod(tmp, 0o666 & ~_umask())
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    return tmp


def write_report(run_dir) -> ReportFiles:
    """Write ``run_dir/report/report.html`` and ``report.pdf``; return ``(html_path, pdf_path)``.

    The result is a :class:`ReportFiles` (a 2-tuple with ``.figures``, ``.pdf_pages`` and
    ``.summary_pages``). Raises :class:`ReportError` naming the file when ``design.json`` or
    ``analysis.json`` is missing or unreadable (or an optional input is present but broken).
    """
    run_dir = Path(run_dir)
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        raise ReportError("the report needs matplotlib: pip install 'flutterquell[report]'") from None
    inp = _load(run_dir)
    sections, figs = _build(inp)
    # PNGs first (before the PDF pass adds the page titles), then the PDF.
    for f in figs:
        f.png = _render_png(f)
    html_text = _html(inp, sections)
    pdf_bytes, pages, summary_pages = _pdf(inp, sections, figs)

    out = run_dir / "report"
    created = not out.exists()
    out.mkdir(parents=False, exist_ok=True)
    tmps = []
    try:
        tmps.append(_atomic_write(out, "report.html", html_text.encode("utf-8")))
        tmps.append(_atomic_write(out, "report.pdf", pdf_bytes))
        os.replace(tmps[0], out / "report.html")
        os.replace(tmps[1], out / "report.pdf")
        tmps = []
    except BaseException:
        for t in tmps:
            try:
                os.unlink(t)
            except OSError:
                pass
        if created:
            try:
                out.rmdir()               # only if still empty
            except OSError:
                pass
        raise
    return ReportFiles(out / "report.html", out / "report.pdf", [f.title for f in figs], pages, summary_pages)


def main_report(run_dir) -> int:
    """CLI entry: write the report, print where it is; ``error: ...`` and 2 on a ReportError."""
    try:
        r = write_report(run_dir)
    except ReportError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"error: {e.filename or run_dir}: {e.strerror}", file=sys.stderr)
        return 2
    print(f"report written to {r.html}")
    print(f"  pdf: {r.pdf} ({r.pdf_pages} pages, {len(r.figures)} figures)")
    return 0


if __name__ == "__main__":       # python -m flutterquell.report RUN_DIR
    sys.exit(main_report(sys.argv[1] if len(sys.argv) > 1 else "."))
