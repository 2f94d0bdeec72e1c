"""Mesh-convergence study of the flutterquell linear finite-element model.

Meshes 8x8, 12x12, 16x16, 20x20, 24x24 for

(a) an isotropic aluminium, simply supported 0.3 x 0.3 x 0.001 m plate: non-dimensional
    frequencies vs the closed form, lambda_cr vs 512.6, uniform dT_cr vs the closed form;
(b) the same plate clamped: frequencies vs Leissa (1969), lambda_cr vs ~850;
(c) the paper's [45/-45/90/0]s graphite-epoxy panel without its patch: f11, lambda_cr vs
    205, sine T0_cr vs 19.07 (in-plane "immovable" and "normal-only"), uniform dT_cr;
(d) paper-single with its PZT patch: f11 vs the paper's 64.07 Hz and the snapped patch area;

plus the modal-basis convergence of lambda_cr for case (a) at 12x12.  The tables are printed
as markdown and written to ``docs/convergence.md``.

lambda_cr is the undamped coalescence boundary (``flutter_boundary(aero, 0.0)``) on a
40-mode in-vacuo basis unless stated otherwise.

Usage: ``python benchmarks/convergence.py [--output docs/convergence.md]``
"""
from __future__ import annotations

import argparse
import copy
import math
import platform
import sys
import time
import tomllib
from pathlib import Path

import numpy as np
import scipy

from flutterquell.design import linear, thermal
from flutterquell.design.case import case_from_dict
from flutterquell.design.model import build

ROOT = Path(__file__).resolve().parents[1]
PAPER_TOML = ROOT / "design" / "cases" / "paper-single.toml"
DEFAULT_OUT = ROOT / "docs" / "convergence.md"

MESHES = (8, 12, 16, 20, 24)
BASIS_STUDY = (12, 24, 40, 80)
N_BASIS = 40

# isotropic aluminium plate
A = 0.3
H = 0.001
E, NU, RHO, ALPHA = 70e9, 0.3, 2700.0, 22.5e-6
D_ISO = E * H**3 / (12 * (1 - NU**2))

# references
SS_FREQ = [math.pi**2 * (m * m + n * n) for m, n in ((1, 1), (2, 1), (1, 2), (2, 2), (3, 1), (1, 3))]
CL_FREQ = [35.985, 73.394, 73.394, 108.22, 131.58, 132.20]       # Leissa (1969), nu = 0.3
SS_LAMBDA = 512.6
CL_LAMBDA = 850.0
SS_DT = 2 * math.pi**2 * H**2 / (12 * (1 + NU) * ALPHA * A**2)
PAPER_LAMBDA = 205.0
PAPER_T0 = 19.07
PAPER_F11 = 64.07


# --------------------------------------------------------------------------- cases
def iso_dict(boundary: str, n: int) -> dict:
    return {
        "name": f"iso-{'ss' if boundary == 'simply-supported' else 'cl'}-{n}",
        "panel": {"length": A, "width": A, "boundary": boundary, "inplane": "immovable"},
        "laminate": {"material": "al", "angles_deg": [0.0], "ply_thickness": H},
        "mesh": {"nx": n, "ny": n},
        "materials": {"al": {"E": E, "nu": NU, "rho": RHO, "alpha": ALPHA}},
    }


def paper_dict(n: int, patch: bool, inplane: str | None = None) -> dict:
    with open(PAPER_TOML, "rb") as fh:
        d = tomllib.load(fh)
    d = copy.deepcopy(d)
    d["mesh"] = {"nx": n, "ny": n}
    if not patch:
        d.pop("patch", None)
    if inplane is not None:
        d["panel"]["inplane"] = inplane
    return d


# --------------------------------------------------------------------------- analyses
def lambda_cr(model, n_basis: int = N_BASIS) -> float:
    basis = linear.modes(model, n_basis)
    aero = linear.ModalAero.project(model, basis.phi)
    return linear.flutter_boundary(aero, 0.0).lambda_cr


def crit(model, distribution: str) -> float:
    return linear.critical_temperature(model, thermal.prestress(model, distribution).KG)


def nondim(model, n: int = 6) -> np.ndarray:
    md = linear.modes(model, 12)
    return md.omega[:n] * A**2 * math.sqrt(RHO * H / D_ISO)


# --------------------------------------------------------------------------- formatting
def pct(value: float, ref: float) -> str:
    return f"{100.0 * (value - ref) / ref:+.3f}%"


def table(header: list[str], rows: list[list[str]], align: str | None = None) -> str:
    align = align or "l" + "r" * (len(header) - 1)
    sep = ["---:" if a == "r" else ":---" for a in align]
    lines = ["| " + " | ".join(header) + " |", "| " + " | ".join(sep) + " |"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    return "\n".join(lines)


def iso_tables(boundary: str, freq_ref, lam_ref, dt_ref) -> tuple[str, str]:
    frows = [["reference", "", *[f"{r:.3f}" for r in freq_ref]]]
    srows = []
    for n in MESHES:
        m = build(case_from_dict(iso_dict(boundary, n)))
        w = nondim(m)
        frows.append([f"{n}x{n}", str(m.n_free),
                      *[f"{v:.3f} ({pct(v, r)})" for v, r in zip(w, freq_ref)]])
        lam = lambda_cr(m)
        dT = crit(m, "uniform")
        srows.append([f"{n}x{n}", str(m.n_free), f"{lam:.1f}", pct(lam, lam_ref),
                      f"{dT:.5f}", pct(dT, dt_ref) if dt_ref else "–"])
    fh = ["mesh", "DOFs", *[f"Ω{i}" for i in range(1, 7)]]
    sh = ["mesh", "DOFs", f"λ_cr ({N_BASIS} modes)", f"vs {lam_ref:g}",
          "uniform ΔT_cr (K)", f"vs {dt_ref:.5f}" if dt_ref else "reference"]
    return table(fh, frows), table(sh, srows)


def paper_bare_table() -> str:
    rows = []
    for n in MESHES:
        mi = build(case_from_dict(paper_dict(n, patch=False, inplane="immovable")))
        mn = build(case_from_dict(paper_dict(n, patch=False, inplane="normal-only")))
        md = linear.modes(mi, 12)
        f11 = md.frequencies_hz[0]
        lab = md.labels[0]
        lam = lambda_cr(mi)
        t_i, t_n = crit(mi, "sine"), crit(mn, "sine")
        u_i, u_n = crit(mi, "uniform"), crit(mn, "uniform")
        rows.append([f"{n}x{n}", str(mi.n_free),
                     f"{f11:.2f}" + ("" if lab == [1, 1] else f" {lab}"),
                     f"{lam:.1f}", pct(lam, PAPER_LAMBDA),
                     f"{t_i:.3f}", pct(t_i, PAPER_T0), f"{t_n:.3f}", pct(t_n, PAPER_T0),
                     f"{u_i:.3f}", f"{u_n:.3f}"])
    header = ["mesh", "DOFs", "f11 (Hz)", f"λ_cr ({N_BASIS} modes)", f"vs {PAPER_LAMBDA:g}",
              "sine T0_cr immovable (K)", f"vs {PAPER_T0}", "sine T0_cr normal-only (K)",
              f"vs {PAPER_T0}", "uniform ΔT_cr immovable (K)", "uniform ΔT_cr normal-only (K)"]
    return table(header, rows)


def paper_patch_table() -> str:
    patch = tomllib.loads(PAPER_TOML.read_text(encoding="utf-8"))["patch"][0]
    intended = (patch["x"][1] - patch["x"][0]) * (patch["y"][1] - patch["y"][0])
    rows = []
    for n in MESHES:
        case = case_from_dict(paper_dict(n, patch=True))
        m = build(case)
        md = linear.modes(m, 12)
        f11 = md.frequencies_hz[0]
        p = case.patches[0]
        rows.append([f"{n}x{n}", str(m.n_free), f"{f11:.2f}", pct(f11, PAPER_F11),
                     str(len(p.elements)), f"[{p.x[0]:.4f}, {p.x[1]:.4f}]", f"[{p.y[0]:.4f}, {p.y[1]:.4f}]",
                     f"{p.area * 1e4:.2f}", f"{p.area / intended:.3f}"])
    header = ["mesh", "DOFs", "f11 (Hz)", f"vs {PAPER_F11}", "patch elements",
              "snapped x (m)", "snapped y (m)", "patch area (cm²)", f"area / {intended * 1e4:.4g} cm²"]
    return table(header, rows)


def basis_table() -> tuple[str, str]:
    """The table and a one-line timing summary (kept out of the document)."""
    m = build(case_from_dict(iso_dict("simply-supported", 12)))
    rows, times = [], []
    for nb in BASIS_STUDY:
        t0 = time.perf_counter()
        basis = linear.modes(m, nb)
        aero = linear.ModalAero.project(m, basis.phi)
        fb = linear.flutter_boundary(aero, 0.0)
        dt = time.perf_counter() - t0
        pair = " + ".join(str(basis.labels[i]) for i in fb.pair)
        rows.append([str(fb.n_basis), f"{fb.lambda_cr:.2f}", pct(fb.lambda_cr, SS_LAMBDA),
                     f"{fb.frequency_hz:.2f}", pair])
        times.append(f"{fb.n_basis}: {dt:.2f} s")
    header = ["n_basis", "λ_cr", f"vs {SS_LAMBDA}", "f at λ_cr (Hz)", "coalescing modes [m, n]"]
    return table(header, rows), "modes + projection + flutter_boundary per basis: " + ", ".join(times)


# --------------------------------------------------------------------------- document
INTRO = f"""\
# Mesh convergence of the linear panel model

Generated by `python benchmarks/convergence.py` (do not edit by hand).  Meshes are n x n
conforming Bogner–Fox–Schmit rectangles (Hermite bicubic w, bilinear u, v); "DOFs" counts
the free degrees of freedom after the boundary conditions.  Percentages are (FE − reference)/reference.
λ_cr is the undamped
coalescence boundary of `design.linear.flutter_boundary(aero, 0.0)` on a {N_BASIS}-mode
in-vacuo modal basis; temperatures are critical buckling amplitudes from
`design.linear.critical_temperature`.

References:

* **(a) isotropic simply supported plate** (aluminium, E = 70 GPa, ν = 0.3, ρ = 2700 kg/m³,
  α = 22.5e-6 /K, 0.3 × 0.3 × 0.001 m, in-plane edges immovable): the non-dimensional
  frequencies Ω = ω a² √(ρh/D) are the exact Navier values π²(m² + n²) (19.739, 49.348,
  49.348, 78.957, 98.696, 98.696); λ_cr = 512.6 is the converged value usually quoted for
  the square simply supported isotropic plate under first-order piston theory; the
  uniform ΔT_cr is the closed form 2π²h²/(12(1+ν)αa²) = {SS_DT:.5f} K (equal-biaxial buckling
  of the (1,1) mode with N_T = EαhΔT/(1−ν)).
* **(b) the same plate, clamped**: frequencies from Leissa, *Vibration of Plates*
  (NASA SP-160, 1969), for ν = 0.3 (35.985, 73.394, 73.394, 108.22, 131.58, 132.20);
  λ_cr ≈ 850 is the approximate literature value for the clamped square plate.  No
  closed-form ΔT_cr exists; the FE value is listed for the record.
* **(c) the paper's [45/−45/90/0]s graphite-epoxy panel** (Moon & Kim, AIAA J. 2001;
  the built-in `paper-single` case with its patch removed): λ_cr = 205 and the sine-field
  T0_cr = 19.07 °C are the paper's values for the bare panel; the uniform ΔT_cr has no
  published reference here.  T0_cr is given for both in-plane conditions
  (`immovable`: u = v = 0 on all edges; `normal-only`: only the edge-normal displacement held).
* **(d) `paper-single` with its stand-in PZT patch** (0.0875 × 0.1 m, x = 0.1–0.1875 m,
  y = 0.0875–0.1875 m): f11 = 64.07 Hz is the paper's (1,1) frequency with its (unpublished)
  patch.  The patch is given as an x/y rectangle and snaps to the nearest element edges, so its
  area changes with the mesh; only meshes whose edges fall on its edges (24x24, the built-in
  case's) reproduce the intended area, and the f11
  column is comparable only between meshes with the same area.
"""


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--output", type=Path, default=DEFAULT_OUT,
                    help=f"markdown file to write (default {DEFAULT_OUT.relative_to(ROOT)})")
    args = ap.parse_args(argv)

    t_start = time.perf_counter()
    sections: list[str] = []

    def emit(title: str, body: str, seconds: float | None = None):
        # the document gets the tables only (reproducible); stdout also shows the run time
        block = f"## {title}\n\n{body}\n"
        sections.append(block)
        print(block)
        if seconds is not None:
            print(f"_(computed in {seconds:.1f} s)_\n")

    t0 = time.perf_counter()
    f_ss, s_ss = iso_tables("simply-supported", SS_FREQ, SS_LAMBDA, SS_DT)
    dt = time.perf_counter() - t0
    emit("(a) Isotropic plate, simply supported: Ω = ω a² √(ρh/D)", f_ss, dt)
    emit("(a) Isotropic plate, simply supported: flutter and uniform thermal buckling", s_ss)

    t0 = time.perf_counter()
    f_cl, s_cl = iso_tables("clamped", CL_FREQ, CL_LAMBDA, None)
    dt = time.perf_counter() - t0
    emit("(b) Isotropic plate, clamped: Ω = ω a² √(ρh/D) vs Leissa (1969)", f_cl, dt)
    emit("(b) Isotropic plate, clamped: flutter and uniform thermal buckling", s_cl)

    t0 = time.perf_counter()
    emit("(c) Paper laminate [45/−45/90/0]s without patch", paper_bare_table(),
         time.perf_counter() - t0)

    t0 = time.perf_counter()
    emit("(d) paper-single with its PZT patch", paper_patch_table(), time.perf_counter() - t0)

    t0 = time.perf_counter()
    body, timing = basis_table()
    emit("Modal-basis convergence of λ_cr: isotropic simply supported plate, 12x12",
         body, time.perf_counter() - t0)
    print(f"_({timing})_\n")

    total = time.perf_counter() - t_start
    env = (f"Python {platform.python_version()}, NumPy {np.__version__}, "
           f"SciPy {scipy.__version__}")
    doc = INTRO + "\n" + "\n".join(sections) + f"\n_Environment: {env}._\n"
    args.output.parent.mkdir(parents=True, exist_ok=True)
    args.output.write_text(doc, encoding="utf-8")
    print(f"wrote {args.output} (total {total:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
