"""Template fields of the gain-scheduled firmware (design.json ``schedule``; :mod:`codegen.scheduled`).

The fixed-gain firmware's tables are ``static const``; a scheduled firmware keeps the law's
working tables (AB, C, D, K, MT, KM, y_offset) in its state, loaded by the update from the
``const`` grid tables ``<prefix>_G_*`` (one entry per grid point, lambda-major). These builders
give the grid tables, the header lines of the scheduling inputs and the manifest entry; the
templates only place them (``scheduled`` selects the blocks).
"""
from __future__ import annotations

import json

import numpy as np

from flutterquell.design import footprint

from . import scheduled as sch
from .context import CoefficientTable
from .c_text import CodegenError, CodegenImpossibleError, check_implementable, comment_text, matrix_lines

NO_SCHEDULE = {"scheduled": False, "sched_tables": (), "sched_ncx": 0, "sched_has_D": False, "sched_has_yoff": False,
               "sched_header": (), "sched_consts": (), "schedule_json": "null", "mac_schedule": 0,
               "tv_sched": (), "tv_sched_n": "0u", "tv_sched_point": ("0", "0")}
"""The schedule fields of a fixed-gain firmware (nothing printed)."""


def grid_lines(arrs, lit) -> list:
    """Initialiser lines of a (points, rows, cols) array: one brace group per point."""
    out = []
    for k, a in enumerate(arrs):
        out.append(f"  {{ /* grid point {k} */")
        out.extend("  " + line for line in matrix_lines(a, lit))
        out.append("  }" + ("," if k + 1 < len(arrs) else ""))
    return out


def grid_tables(S: "sch.ScheduledCoefficients", lit, P: str, prefix: str, st: dict) -> list:
    """The ``const`` grid tables (``<prefix>_G_AB``, ...) of the floating-point firmware."""
    T = S.tables
    npts, ncx = S.n_points, st["ncx"]
    G = f"[{P}_SCHED_POINTS]"
    rows = [("AB", f"{G}[{P}_NX][{P}_NX + {P}_NU]", [np.hstack([a, b]) for a, b in zip(T["A"], T["B"])],
             "[Ad | Bd] of each grid point (design.json schedule.points[k].A, B), 2n x (2n+m)"),
            ("C", f"{G}[{P}_NY][{ncx}u]", [c[:, :ncx] for c in T["C"]],
             "C of each grid point (schedule.points[k].C), p x 2n" + (f", first {ncx} columns" if ncx < T["C"].shape[2]
                                                                      else ""))]
    if st["has_D"]:
        rows.append(("D", f"{G}[{P}_NY][{P}_NU]", list(T["D"]), "D of each grid point (schedule.points[k].D), p x m"))
    rows += [("K", f"{G}[{P}_NU][{P}_NX]", list(T["K"]), "LQR gain K of each point (schedule.points[k].K), m x 2n"),
             ("MT", f"{G}[{P}_NY][{P}_NX]", [m.T for m in T["M"]],
              "transposed Kalman gain M^T of each grid point (schedule.points[k].M), p x 2n")]
    if st["has_yoff"]:
        rows.append(("y_offset", f"{G}[{P}_NY]", [y[None, :] for y in T["y_offset"]],
                     "sensor readings at each grid point's equilibrium (schedule.points[k].y_offset), p"))
    out = []
    for name, dims, arrs, what in rows:
        lines = grid_lines(arrs, lit) if name != "y_offset" else \
            [f"  {{ {', '.join(lit(v) for v in a.ravel())} }}" + ("," if k + 1 < npts else "")
             for k, a in enumerate(arrs)]
        out.append(CoefficientTable(name=f"{prefix}_G_{name}", dims=dims, lines=lines,
                                    comment=[comment_text(f"G_{name}: {what};"),
                                             comment_text("points lambda-major: [i * n_temperature + j] is "
                                                          "(lambda[i], temperature[j]).")]))
    return out


def header_lines(design: dict, S: "sch.ScheduledCoefficients", P: str, lit, fixed_fracs=None) -> list:
    """The macros of the scheduling inputs and their documentation (controller.h)."""
    s = design["schedule"]
    model = design.get("model", {})
    a = model.get("a_m")
    lam_b = ", ".join(f"{float(x):.9g}" for x in s["lambda"]["breakpoints"])
    T_b = ", ".join(f"{float(x):.9g}" for x in s["temperature"]["breakpoints"])
    unit = "" if fixed_fracs is None else " (real value; the input is x * 2^FRAC)"
    lines = [
        "/*",
        " * Scheduling inputs (gain-scheduled law, design.json schedule): call",
        f" *   {P.lower()}_set_schedule(s, lambda, lambda_valid, temperature_K, temperature_valid)",
        " * whenever the operating point is known (any rate up to once per sample). The inputs are",
        " *   lambda:        non-dimensional dynamic pressure of piston theory,",
        " *                  lambda = 2 q a^3 / (beta D110), q the dynamic pressure (Pa), beta = sqrt(M^2 - 1),",
        f" *                  a = {a if a is not None else '?'} m the panel length along the flow, D110 the laminate's",
        " *                  bending stiffness (N m); design.json holds neither the Mach number nor D110,",
        " *                  so this firmware takes lambda only (convert q on the caller's side);",
        f" *   temperature_K: amplitude of the panel's {s['distribution']} temperature field, K above the",
        " *                  stress-free temperature (the case's [thermal] amplitude convention);",
        " * each with a validity flag (non-zero: valid). Range (the grid): lambda "
        f"{float(s['lambda']['lo']):.9g} .. {float(s['lambda']['hi']):.9g},",
        f" * temperature {float(s['temperature']['lo']):.9g} .. {float(s['temperature']['hi']):.9g} K{unit}.",
        f" * Grid: {S.lam.n} x {S.temp.n} points, lambda = {lam_b};",
        f" * temperature_K = {T_b}.",
        " * The next update (or reset) blends the four surrounding grid points' tables bilinearly into",
        " * the law's working tables (in the state); the output half then runs on them with the same",
        " * multiply-adds as a fixed-gain law. Inputs given before the update of sample k are used from",
        " * the output of sample k+1. Outside the grid an input is clipped to the nearest edge (never",
        f" * extrapolated: status {P}_SCHED_LAMBDA_CLIPPED / {P}_SCHED_T_CLIPPED); an invalid flag or a",
        f" * non-finite input selects grid point {P}_SCHED_ROBUST, the most robust gain set",
        f" * ({P}_SCHED_INPUT_INVALID). init selects it too (no operating point yet). The status is",
        f" * out.schedule; bit {P}_STATUS_SCHEDULE of the fault word is set while it is non-zero",
        " * (status only: the law runs on).",
        " */",
        f"#define {P}_SCHED_LAMBDA_N ({S.lam.n}u) /* lambda breakpoints */",
        f"#define {P}_SCHED_T_N ({S.temp.n}u) /* temperature breakpoints */",
        f"#define {P}_SCHED_POINTS ({S.n_points}u) /* grid points */",
        f"#define {P}_SCHED_ROBUST ({S.robust}u) /* the gain set of an invalid input */",
        f"#define {P}_SCHED_LAMBDA_MIN ({lit(S.lam.lo)})",
        f"#define {P}_SCHED_LAMBDA_MAX ({lit(S.lam.hi)})",
        f"#define {P}_SCHED_T_MIN_K ({lit(S.temp.lo)})",
        f"#define {P}_SCHED_T_MAX_K ({lit(S.temp.hi)})",
        f"#define {P}_SCHED_LAMBDA_CLIPPED ({sch.STATUS_LAMBDA_CLIPPED}u) /* out.schedule: lambda clipped */",
        f"#define {P}_SCHED_T_CLIPPED ({sch.STATUS_T_CLIPPED}u) /* out.schedule: temperature clipped to the grid */",
        f"#define {P}_SCHED_INPUT_INVALID ({sch.STATUS_INPUT_INVALID}u) /* out.schedule: robust gain set in use */",
    ]
    return [comment_text(x) if not x.startswith(("/*", " *", "#")) else x for x in lines]


def check_points(S) -> None:
    """Each grid point's law must stabilise its own design model (the fixed-gain check, per point)."""
    for k in range(S.n_points):
        try:
            check_implementable(S.point(k))
        except CodegenImpossibleError as e:
            raise CodegenImpossibleError(f"schedule.points[{k}]: {e}") from None


def float_schedule(design: dict, numeric_type: str, base, lit, P: str, prefix: str) -> tuple:
    """(the working tables at the test point, the union structure, the context fields)."""
    try:
        S = sch.ScheduledCoefficients.from_design(design, numeric_type, base)
    except (KeyError, ValueError) as e:
        raise CodegenError(f"design.json schedule: {e}") from None
    for name, arr in S.tables.items():
        if not np.all(np.isfinite(arr)):
            raise CodegenError(f"design.json schedule.points[].{name}: not representable in {numeric_type}")
    check_points(S)
    st = S.union_structure()
    lam, T = S.test_point()
    cc, status = S.at(lam, 1, T, 1)
    nx, p, m = cc.sizes
    cases = []
    for (cl, lv, ct, tv, label) in sch.status_cases(S.lam.lo, S.lam.hi, S.temp.lo, S.temp.hi):
        ccase, stc = S.at(cl, lv, ct, tv)
        cases.append((cl, lv, ct, tv, label, stc, ccase.K))
    kmax = max(float(np.max(np.abs(S.tables["K"]))), 1e-300)
    # the blend is replayed operation by operation; the tolerance only absorbs a compiler that
    # evaluates it in another (IEEE-correct) order: gamma_8 of the largest gain entry
    from .reference import UNIT_ROUNDOFF, gamma
    tol = gamma(8, UNIT_ROUNDOFF[numeric_type]) * kmax

    def num(x):
        import math
        if math.isnan(x):
            return "TV_NAN"
        if math.isinf(x):
            return "TV_INF" if x > 0 else "(-TV_INF)"
        return lit(x)
    rows = []
    for k, (cl, lv, ct, tv, label, stc, K) in enumerate(cases):
        rows.append(f"{{ {num(cl)}, {lv}u, {num(ct)}, {tv}u, {stc}u, {{ " + ", ".join(lit(v) for v in K.ravel())
                    + " } }" + ("," if k + 1 < len(cases) else "") + f" /* {comment_text(label)} */")
    fields = {
        "scheduled": True, "sched_ncx": st["ncx"], "sched_has_D": st["has_D"], "sched_has_yoff": st["has_yoff"],
        "sched_header": header_lines(design, S, P, lit),
        "sched_consts": [f"static const {prefix}_real {prefix}_sched_lo[2] = {{ {lit(S.lam.lo)}, {lit(S.temp.lo)} }};",
                         f"static const {prefix}_real {prefix}_sched_hi[2] = {{ {lit(S.lam.hi)}, {lit(S.temp.hi)} }};",
                         f"static const {prefix}_real {prefix}_sched_scale[2] = {{ {lit(S.lam.scale)}, "
                         f"{lit(S.temp.scale)} }}; /* (n - 1) / (hi - lo) */"],
        "schedule_json": json.dumps({**sch.grid_json(design), "test_point": [lam, T],
                                     "multiply_adds_per_load": sch.multiply_adds(nx, p, m, st),
                                     "grid_table_bytes": footprint.table_bytes(S.n_points, nx, p, m, numeric_type, st)},
                                    sort_keys=True),
        "mac_schedule": sch.multiply_adds(nx, p, m, st),
        "tv_sched": rows, "tv_sched_n": f"{len(rows)}u", "tv_sched_point": (lit(lam), lit(T)), "tv_sched_tol": lit(tol),
    }
    if status != 0:
        raise CodegenError("internal: the test point is outside the grid")      # pragma: no cover
    return cc, st, grid_tables(S, lit, P, prefix, st), fields


def fixed_grid_tables(FS: "sch.FixedSchedule", prefix: str, P: str) -> list:
    """The ``const`` integer grid tables of the fixed-point firmware (row scalings shared by every point)."""
    from .context import FixedCoefficientTable
    from .c_text import int_matrix_lines, int_vector_lines
    G = f"[{P}_SCHED_POINTS]"
    dims = {"M": f"[{P}_NX][{P}_NY]", "NKM": f"[{P}_NU][{P}_NY]", "AB": f"[{P}_NX][{P}_NX + {P}_NU]",
            "YC": f"[{P}_NY][{P}_NX]", "YD": f"[{P}_NY][{P}_NU]", "NK": f"[{P}_NU][{P}_NX]", "y_offset": f"[{P}_NY]"}
    what = {"M": "Kalman gain M (schedule.points[k].M), in the correction rows' scaling (Z_SHIFT)",
            "NKM": "-K M (product in double per point), in the command rows' scaling (U_SHIFT)",
            "AB": "[Ad | Bd] (schedule.points[k].A, B), in the prediction rows' scaling (AB_SHIFT)",
            "YC": "C (schedule.points[k].C), in the predicted-reading rows' scaling (YP_SHIFT)",
            "YD": "D (schedule.points[k].D), in the predicted-reading rows' scaling (YP_SHIFT)",
            "NK": "-K (schedule.points[k].K), in the predicted-command rows' scaling (K_SHIFT)",
            "y_offset": "readings at each point's equilibrium (schedule.points[k].y_offset), readings' formats"}
    out = []
    for name in sch.FIXED_TABLES:
        arrs = FS.grid[name]
        lines = []
        for k, a in enumerate(arrs):
            body = int_vector_lines(a) if name == "y_offset" else int_matrix_lines(a)
            lines.append(f"  {{ /* grid point {k} */")
            lines.extend("  " + x for x in body)
            lines.append("  }" + ("," if k + 1 < len(arrs) else ""))
        out.append(FixedCoefficientTable(
            name=f"{prefix}_G_{name}", ctype="int32_t", dims=G + dims[name], lines=lines,
            comment=[comment_text(f"G_{name}: {what[name]};"),
                     comment_text("one row scaling for every grid point (from the largest |entry| over the grid);"),
                     comment_text("points lambda-major: [i * n_temperature + j] is (lambda[i], temperature[j]).")]))
    return out


def fixed_schedule(design: dict, base, ranges: dict, headroom: float, P: str, prefix: str) -> tuple:
    """(FixedSchedule, the bit-exact controller at the test point, its double reference
    coefficients, the context fields) of a scheduled fixed-point firmware."""
    try:
        FS = sch.FixedSchedule(design, base, ranges["controller"], headroom)
    except (KeyError, ValueError) as e:
        raise CodegenError(f"design.json schedule (fixed point): {e}") from None
    check_points(FS.S)
    lam_q, T_q = FS.test_point()
    F, cc, status, _ = FS.controller_at(lam_q, 1, T_q, 1)
    nx, p, m = cc.sizes
    rows = []
    Q = 2 ** 31 - 1
    for (cl, lv, ct, tv, label) in sch.status_cases(FS.S.lam.lo, FS.S.lam.hi, FS.S.temp.lo, FS.S.temp.hi):
        # a fixed-point input has no NaN / Inf: a non-finite one is a cleared flag (a converter
        # would flag it), an infinite one the full-scale code
        import math
        lq = 0 if math.isnan(cl) else (Q if cl == math.inf else FS.inputs(cl, 0.0)[0])
        tq = 0 if math.isnan(ct) else (Q if ct == math.inf else FS.inputs(0.0, ct)[1])
        lv = lv if not math.isnan(cl) else 0
        tv = tv if not math.isnan(ct) else 0
        _, _, stc, q = FS.controller_at(lq, lv, tq, tv)
        rows.append(f"{{ {lq}, {lv}u, {tq}, {tv}u, {stc}u, {{ " + ", ".join(str(int(v)) for v in q["NK"].ravel())
                    + " } }" + f" /* {comment_text(label)} */")
    rows = [r.replace(" } } /*", " } }, /*") if k + 1 < len(rows) else r for k, r in enumerate(rows)]
    S = FS.S
    hdr = header_lines(design, S, P, lambda v: f"{v:.9g}", fixed_fracs=True)
    hdr += [f"#define {P}_SCHED_LAMBDA_FRAC ({FS.lam.frac}) /* lambda input: round(lambda * 2^FRAC) */",
            f"#define {P}_SCHED_T_FRAC ({FS.temp.frac}) /* temperature input: round(T_K * 2^FRAC) */"]
    st = {"ncx": nx, "has_D": True, "has_yoff": True}
    fields = {
        "scheduled": True, "sched_ncx": nx, "sched_has_D": True, "sched_has_yoff": True,
        "sched_header": hdr,
        "sched_consts": [f"static const int32_t {prefix}_sched_lo[2] = {{ {FS.lam.lo_q}, {FS.temp.lo_q} }};",
                         f"static const int32_t {prefix}_sched_hi[2] = {{ {FS.lam.hi_q}, {FS.temp.hi_q} }};",
                         f"static const uint32_t {prefix}_sched_inv[2] = {{ {FS.lam.inv}u, {FS.temp.inv}u }}; "
                         "/* ceil(2^shift (n - 1) / (hi - lo)) */",
                         f"static const uint32_t {prefix}_sched_shift[2] = {{ {FS.lam.shift}u, {FS.temp.shift}u }};"],
        "schedule_json": json.dumps({**sch.grid_json(design), "test_point_codes": [lam_q, T_q],
                                     "input_frac_bits": {"lambda": FS.lam.frac, "temperature": FS.temp.frac},
                                     "weights": f"Q{2 * sch.WEIGHT_FRAC} (cell fractions Q{sch.WEIGHT_FRAC})",
                                     "multiply_adds_per_load": 4 * footprint.point_entries(nx, p, m, "fixed", st),
                                     "grid_table_bytes": footprint.table_bytes(FS.S.n_points, nx, p, m, "fixed", st)},
                                    sort_keys=True),
        "mac_schedule": 4 * footprint.point_entries(nx, p, m, "fixed", st),
        "tv_sched": rows, "tv_sched_n": f"{len(rows)}u", "tv_sched_point": (str(lam_q), str(T_q)),
        "sched_tables": fixed_grid_tables(FS, prefix, P), "tab": "s->",
    }
    if status != 0:
        raise CodegenError("internal: the test point is outside the grid")      # pragma: no cover
    del st
    return FS, F, cc, fields
