"""Context building, number formatting and identifier checks of the firmware generator.

Everything the templates print is computed here; the templates only place prepared strings
(loops over prepared lists, no arithmetic, no formatting decisions). The builders return the
typed context of :mod:`codegen.context` (:class:`~codegen.context.FloatContext`; the
fixed-point one is built in :mod:`codegen.render_fixed`), whose fields are the only names a
template can read (``StrictUndefined``: anything else fails at render time). Numbers are printed so
they read back exactly: a double with 17 significant digits (``%.16e``, checked with
``float(text) == value``), a float with 9 significant digits and the ``f`` suffix (checked
through ``numpy.float32``). Every identifier that comes from a design (prefix, sensor and
patch names) is checked to be a C identifier, not a keyword, not reserved, and not to collide
with another generated name; a bad one raises :class:`CodegenError` naming it and where it
came from.
"""
from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
from jinja2 import Environment, FileSystemLoader, StrictUndefined

from flutterquell.design.identifiers import C_KEYWORDS  # one list of C keywords (case names are checked with it)

from . import fault_policy as fp
from .c_text import (  # noqa: F401 (re-exported: codegen's errors and text helpers)
    CodegenError,
    CodegenImpossibleError,
    _lines,
    check_implementable,
    comment_text,
    matrix_lines,
    vector_lines,
)
from . import parts
from . import reference as ref
from .context import (
    CoefficientTable,
    FixedContext,
    FloatContext,
    PatchRow,
    RenderContext,
    SensorRow,
    ShuntRow,
    VectorRow,
)

CODEGEN_VERSION = "0.1.0"
NUMERIC_TYPES = ("double", "float", "fixed")
FLOAT_TYPES = ("double", "float")
TEMPLATE_DIR = Path(__file__).resolve().parent / "templates"
# the hand-written firmware_c/include/fq_util.h, shipped in the package through a link
UTIL_HEADER = Path(__file__).parent / "include" / "fq_util.h"

# the output files, each made by the template of the same name + ".j2"
TEMPLATED_FILES = ("controller.h", "controller.c", "shunt.h", "shunt.c", "test_vectors.h",
                   "test_runner.c", "Makefile", "manifest.json", "api.cdef")
COPIED_FILES = ("fq_util.h",)
# the files whose fixed-point version has its own template (templates/fixed/<name>.j2)
TYPE_SPECIFIC_FILES = ("controller.h", "controller.c", "shunt.c", "test_vectors.h", "test_runner.c")
# the forwarding headers controller.h / shunt.h: one template, its own two variables besides the context
FORWARD_TEMPLATE = "forward.h.j2"
FORWARD_VARS = ("short", "full")
RANGES_FILE = "signal_ranges.json"         # the fixed-point firmware's signal ranges (written beside it)

# names the C standard library reserves as macro prefixes (C11 7.31); the upper-case prefix
# becomes the start of every generated macro, so it must not fall in these
_RESERVED_MACRO_PREFIX = re.compile(
    r"^(E[0-9A-Z]|LC_[A-Z]|SIG_?[A-Z]|FE_[A-Z]|PRI[a-zX]|SCN[a-zX]|TIME_[A-Z]|ATOMIC_[A-Z])")
_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*\Z")
EXTERNAL_SIGNIFICANT = 31      # C99 5.2.4.1 (and MISRA C:2012 rule 5.1): external names distinct in 31 chars
INTERNAL_SIGNIFICANT = 63


# --------------------------------------------------------------------------- identifiers


def check_identifier(name, what: str) -> str:
    """``name`` if it is a usable C identifier, else :class:`CodegenError` naming ``what``."""
    if not isinstance(name, str) or not _IDENT.match(name):
        raise CodegenError(f"{what} {name!r} is not a valid C identifier "
                           "(ASCII letters, digits and '_', not starting with a digit)")
    if name in C_KEYWORDS:
        raise CodegenError(f"{what} {name!r} is a C keyword")
    if name.startswith("_"):
        raise CodegenError(f"{what} {name!r} starts with '_': such identifiers are reserved in C")
    if len(name) > INTERNAL_SIGNIFICANT:
        raise CodegenError(f"{what} {name!r} is longer than {INTERNAL_SIGNIFICANT} characters")
    return name


def check_prefix(prefix, what: str = "prefix") -> str:
    """``prefix`` if it is a valid lower-case C identifier prefix (else CodegenError naming ``what``)."""
    check_identifier(prefix, what)
    if _RESERVED_MACRO_PREFIX.match(prefix.upper()):
        raise CodegenError(f"{what} {prefix!r}: its upper-case form {prefix.upper()!r} starts a "
                           "macro name the C standard library reserves")
    return prefix


TYPE_SUFFIX = {"double": "d", "float": "f", "fixed": "q"}


def default_prefix(case_name: str, numeric_type: str | None = None) -> str:
    """``fq_<case name>_<d|f|q>``: every run of non-alphanumerics turned into one '_', lower
    case, and the numeric type's letter, so the builds of one case can link into one image
    (without ``numeric_type``: no type letter)."""
    body = re.sub(r"[^0-9A-Za-z]+", "_", str(case_name)).strip("_").lower()
    base = f"fq_{body}" if body else "fq"
    return f"{base}_{TYPE_SUFFIX[numeric_type]}" if numeric_type else base


def _unique(names) -> None:
    """``names`` [(identifier, where from)]; raise on two sources giving the same identifier."""
    seen: dict = {}
    for ident, where in names:
        if ident in seen:
            raise CodegenError(f"{where} gives the C name {ident!r}, which {seen[ident]} already uses")
        seen[ident] = where


# --------------------------------------------------------------------------- numbers


def c_double(x) -> str:
    """17 significant digits; the text reads back to exactly ``x``."""
    v = float(x)
    if not math.isfinite(v):
        raise CodegenError(f"non-finite coefficient {v!r}")
    s = "%.16e" % v
    if float(s) != v:                           # pragma: no cover - %.16e always round-trips
        raise CodegenError(f"{v!r} does not round-trip as {s}")
    return s


def c_float(x) -> str:
    """9 significant digits and ``f``; ``numpy.float32(text) == numpy.float32(x)``."""
    with np.errstate(over="ignore"):
        v = np.float32(float(x))
    if not np.isfinite(v):
        raise CodegenError(f"coefficient {float(x)!r} is not finite in float (|x| > 3.4e38 or non-finite)")
    s = "%.8e" % float(v)
    if np.float32(s) != v:                      # pragma: no cover - 9 digits always round-trip
        raise CodegenError(f"{float(x)!r} does not round-trip as {s}f")
    return s + "f"


class Numbers:
    """Literal formatting for one numeric type."""

    def __init__(self, numeric_type: str):
        if numeric_type not in FLOAT_TYPES:
            raise CodegenError(f"floating-point type must be one of {FLOAT_TYPES}, got {numeric_type!r}")
        self.type = numeric_type
        self.fmt = c_double if numeric_type == "double" else c_float

    def lit(self, x) -> str:
        return self.fmt(x)

    def lit_or_special(self, x) -> str:
        """As :meth:`lit`, NaN / Inf as the test-vector macros TV_NAN / TV_INF."""
        v = float(x)
        if math.isnan(v):
            return "TV_NAN"
        if math.isinf(v):
            return "TV_INF" if v > 0 else "(-TV_INF)"
        return self.fmt(v)


# --------------------------------------------------------------------------- context


def validate_design(design: dict) -> dict:
    """Sizes (nx, p, m, ns) of a design completed with both laws (:func:`codegen.parts.completed`),
    read through the one typed model of ``design.json`` (:class:`design.files.FirmwareDesign`):
    its validators are codegen's checks, as for every other reader."""
    from flutterquell.design.files import FirmwareDesign, check_design
    fd = check_design(design, "design.json", error=CodegenError, model=FirmwareDesign)
    if fd.active is None or not fd.shunts:
        raise CodegenError("design.json: internal: a one-law design reached the renderer without its stand-in")
    dm = fd.active.discrete_model
    return {"nx": len(dm.A), "p": len(dm.C), "m": len(fd.active.V_max), "ns": len(fd.shunts)}


def _names(design: dict, prefix: str, numeric_type: str = "double", laws_of: dict | None = None) -> dict:
    """Checked identifiers: sensor, patch and shunt index macros, and the API names (``laws_of``:
    the design whose laws have functions, when ``design`` is completed with a stand-in)."""
    P = prefix.upper()
    sens = design["active"]["observer"]["sensors"]
    patches = design["patches"]
    shunts = design["shunts"]
    for what, n in (("sensors (design.json active.observer.sensors)", len(sens)),
                    ("shunts (design.json shunts)", len(shunts))):
        if n > fp.MAX_CHANNELS:
            raise CodegenError(f"{n} {what}: the fault word has one bit per channel, at most {fp.MAX_CHANNELS}")
    sensor_names = [check_identifier(s.get("name"), f"sensor name (design.json active.observer.sensors[{i}].name)")
                    for i, s in enumerate(sens)]
    patch_names = [check_identifier(q.get("name"), f"patch name (design.json patches[{i}].name)")
                   for i, q in enumerate(patches)]
    shunt_names = [check_identifier(s.get("patch"), f"shunt patch name (design.json shunts[{j}].patch)")
                   for j, s in enumerate(shunts)]
    fixed = {
        f"{P}_CONTROLLER_H": "the controller.h include guard", f"{P}_SHUNT_H": "the shunt.h include guard",
        f"{P}_CONTROLLER_H_FORWARD": "the controller.h forward guard",
        f"{P}_SHUNT_H_FORWARD": "the shunt.h forward guard",
        f"{P}_NX": "the state-size macro", f"{P}_NY": "the sensor-count macro", f"{P}_NU": "the patch-count macro",
        f"{P}_SAMPLE_PERIOD_S": "the sample-period macro", f"{P}_SHUNT_N": "the shunt-count macro",
        f"{P}_SHUNT_SAMPLE_PERIOD_S": "the shunt sample-period macro",
        f"{P}_FAULT_AFTER": "the fault-after macro", f"{P}_FAULT_MASK": "the fault-mask macro",
        f"{P}_FAULT_NONFINITE": "the fault-bit macro", f"{P}_FAULT_STATE_SAT": "the fault-bit macro",
        f"{P}_STATUS_CMD_SAT": "the status-bit macro", f"{P}_FAULT_SENSOR": "the fault-bit macro",
        f"{P}_CODE_SECTION": "a section macro", f"{P}_DATA_SECTION": "a section macro",
        f"{P}_RAMFUNC": "a section macro",
    }
    pairs = [(k, v) for k, v in fixed.items()]
    pairs += [(f"{P}_Y_{n.upper()}", f"sensor {n!r}") for n in sensor_names]
    pairs += [(f"{P}_U_{n.upper()}", f"patch {n!r}") for n in patch_names]
    pairs += [(f"{P}_SHUNT_{n.upper()}", f"shunt of patch {n!r}") for n in shunt_names]
    if numeric_type == "fixed":                 # the format macros of the fixed-point API
        pairs += [(f"{P}_Y_{n.upper()}_FRAC", f"the format of sensor {n!r}") for n in sensor_names]
        pairs += [(f"{P}_U_{n.upper()}_FRAC", f"the command format of patch {n!r}") for n in patch_names]
        pairs += [(f"{P}_VOLTS_{n.upper()}_FRAC", f"the voltage format of patch {n!r}") for n in patch_names]
        pairs += [(f"{P}_SHUNT_{n.upper()}_{k}_FRAC", f"the {k} format of the shunt of patch {n!r}")
                  for n in shunt_names for k in ("V", "I")]
    for ident, where in pairs:
        if len(ident) > INTERNAL_SIGNIFICANT:
            raise CodegenError(f"{where}: the C name {ident!r} is longer than {INTERNAL_SIGNIFICANT} characters")
    _unique(pairs)
    ctl, sh = parts.has_parts(laws_of or design)   # a one-law design: only that law's functions exist
    check_external(prefix, ctl, sh)
    return {"sensors": sensor_names, "patches": patch_names, "shunts": shunt_names}


def check_external(prefix: str, controller: bool = True, shunt: bool = True) -> None:
    """The firmware's external functions (of the laws it has) are distinct in their first 31 characters."""
    funcs = (("init", "reset", "step", "output", "update") if controller else ()) + \
        (("shunt_init", "shunt_reset", "shunt_step") if shunt else ()) + ("design_sha256", "generator_version")
    external = [f"{prefix}_{f}" for f in funcs]
    first = {}
    for e in external:
        key = e[:EXTERNAL_SIGNIFICANT]
        if key in first:
            raise CodegenError(f"prefix {prefix!r} is too long: the functions {first[key]} and {e} are not "
                               f"distinct in their first {EXTERNAL_SIGNIFICANT} characters (C99 5.2.4.1, MISRA C 5.1)")
        first[key] = e


def resolve_prefix(design: dict, numeric_type: str, prefix: str | None) -> str:
    """The checked C prefix: ``prefix`` or :func:`default_prefix` of the case name and type."""
    case_name = str(design["case"]["name"])
    if prefix is None:
        full = check_prefix(default_prefix(case_name, numeric_type), f"default prefix (from case name {case_name!r})")
        base, letter = full.rsplit("_", 1) if numeric_type else (full, "")
        for n in range(len(base), 3, -1):      # a long case name: shortened until the functions stay distinct
            short = f"{base[:n].rstrip('_')}_{letter}" if letter else base[:n].rstrip("_")
            try:
                check_external(short)
                return check_prefix(short)
            except CodegenError:
                continue
        return full
    return check_prefix(prefix)


def header_lines(case_name: str, design: dict, design_sha256: str, numeric_type: str, prefix: str,
                 real_name: str) -> list:
    """The identification block at the top of every generated file."""
    gen_version = design.get("generator", {}).get("version", "?")
    return [
        f"case:              {comment_text(case_name)}",
        f"design.json:       sha256 {design_sha256}",
        f"design generator:  flutterquell {comment_text(gen_version)} (design.json generator.version)",
        f"code generator:    flutterquell codegen {CODEGEN_VERSION}",
        f"numeric type:      {numeric_type} ({real_name})",
        "Generated file: do not edit; regenerate with `flutterquell codegen DIR --type "
        f"{numeric_type} --prefix {prefix}`.",
    ]


def file_names(prefix: str) -> dict:
    """The generated C file names: the headers carry the prefix (``<prefix>_controller.h``,
    ``<prefix>_shunt.h``; ``controller.h`` / ``shunt.h`` only forward to them, for existing
    build files), the sources are controller.c and shunt.c."""
    return {"ctl_header_name": f"{prefix}_controller.h", "ctl_source_name": "controller.c",
            "sh_header_name": f"{prefix}_shunt.h", "sh_source_name": "shunt.c"}


def sensor_rows(design: dict, names: dict, P: str, y_range) -> list:
    """Template rows of the sensors: index macro, name, kind, unit, full-scale range."""
    sens = design["active"]["observer"]["sensors"]
    return [SensorRow(macro=f"{P}_Y_{n.upper()}", index=f"{i}u",
                      comment=comment_text(f"{s.get('kind', '?')} [{s.get('unit', '?')}]"
                                           + (f" at x = {s['x']:.6g} m, y = {s['y']:.6g} m"
                                              if s.get("x") is not None else "")
                                           + (f" of patch {s['patch']}" if s.get("patch") else "")
                                           + f", range +-{float(y_range[i]):.6g}"))
            for i, (n, s) in enumerate(zip(names["sensors"], sens))]


def patch_rows(names: dict, P: str, V_max) -> list:
    """Template rows of the patches: index macro, name and V_max (V)."""
    return [PatchRow(macro=f"{P}_U_{n.upper()}", index=f"{i}u",
                     comment=comment_text(f"patch {n}: V_max = {V_max[i]:.6g} V"))
            for i, n in enumerate(names["patches"])]


def shunt_rows(design: dict, names: dict, P: str, sos, lit) -> list:
    """Template rows of the shunts: patch, mode, R, L and the biquad of the synthetic inductor."""
    out = []
    ns = len(names["shunts"])
    for j, (n, s) in enumerate(zip(names["shunts"], design["shunts"])):
        out.append(ShuntRow(
            macro=f"{P}_SHUNT_{n.upper()}", index=f"{j}u",
            comment=comment_text(f"patch {n}: R = {float(s['R_ohm']):.9g} ohm, L = {float(s['L_henry']):.9g} H, "
                                 f"f_e = {float(s['electrical_frequency_hz']):.9g} Hz, "
                                 f"limit {float(s['current_limit_A']):.6g} A"),
            coefs=", ".join(lit(c) for c in sos[j]) if lit is not None else "",
            sep="" if j + 1 == ns else ",",
        ))
    return out


def structure(cc) -> dict:
    """Structural zeros skipped at generation time: the trailing all-zero columns of C (the
    velocity half for displacement sensors), an all-zero D and y_offset."""
    nz = np.flatnonzero(np.any(cc.C != 0.0, axis=0))
    ncx = int(nz[-1]) + 1 if nz.size else 1
    return {"ncx": ncx, "has_D": bool(np.any(cc.D != 0.0)), "has_yoff": bool(np.any(cc.y_offset != 0.0))}


def float_tables(design: dict, cc, lit, P: str, prefix: str, st: dict, scheduled: bool = False) -> list:
    """The controller's coefficient tables (double / float) with their comments (``scheduled``:
    only the limits and ranges; the law's tables are working tables in the state)."""
    yoff_src = ("active.observer.y_offset, zeros when absent), p; subtracted from every reading."
                if design["active"]["observer"].get("y_offset") is not None else
                "active.observer.y_offset; absent in this design: zeros), p; subtracted from every reading.")
    ncx = st["ncx"]
    t = [
        {"name": f"{prefix}_AB", "dims": f"[{P}_NX][{P}_NX + {P}_NU]",
         "lines": matrix_lines(np.hstack([cc.A, cc.B]), lit),
         "comment": ["AB: the prediction matrices side by side, [Ad | Bd], 2n x (2n+m), row-major:",
                     "Ad discrete state matrix (design.json active.discrete_model.A, 2n x 2n) and Bd input",
                     "matrix (design.json active.discrete_model.B, 2n x m); ZOH at the sample period;",
                     f"state {state_text(design)}; input u = V / V_max per patch."]},
        {"name": f"{prefix}_C", "dims": f"[{P}_NY][{ncx}u]", "lines": matrix_lines(cc.C[:, :ncx], lit),
         "comment": ["C: output matrix (design.json active.discrete_model.C), p x 2n, row-major;",
                     "y = C x + D u_prev in the sensors' units."
                     + (f" Only the first {ncx} columns are stored: the rest are zero in every row."
                        if ncx < cc.C.shape[1] else "")]},
    ]
    if st["has_D"]:
        t.append({"name": f"{prefix}_D", "dims": f"[{P}_NY][{P}_NU]", "lines": matrix_lines(cc.D, lit),
                  "comment": ["D: feed-through of the command held over the last interval",
                              "(design.json active.discrete_model.D), p x m, row-major."]})
    t += [
        {"name": f"{prefix}_K", "dims": f"[{P}_NU][{P}_NX]", "lines": matrix_lines(cc.K, lit),
         "comment": ["K: discrete LQR gain (design.json active.lqr.K), m x 2n, row-major; u = -K xh;",
                     "the update precomputes up = -K xp for the next output."]},
        {"name": f"{prefix}_MT", "dims": f"[{P}_NY][{P}_NX]", "lines": matrix_lines(cc.M.T, lit),
         "comment": ["MT: transpose of the Kalman current-estimator (filter) gain M (design.json",
                     "active.observer.M, 2n x p), p x 2n, row-major (row i is column i of M);",
                     "xh = xp + M (y - y_offset - C xp - D u_prev)."]},
        {"name": f"{prefix}_KM", "dims": f"[{P}_NU][{P}_NY]", "lines": matrix_lines(cc.KM, lit),
         "comment": ["KM: K M (the LQR gain times the estimator gain, computed in double from the stored",
                     "K and M), m x p, row-major; the output's command u = sat(up - KM r) = sat(-K xh)."]},
    ]
    if st["has_yoff"]:
        t.append({"name": f"{prefix}_y_offset", "dims": f"[{P}_NY]", "lines": vector_lines(cc.y_offset, lit),
                  "comment": ["y_offset: sensor readings at the linearisation point (design.json", yoff_src]})
    t += [
        {"name": f"{prefix}_y_range", "dims": f"[{P}_NY]", "lines": vector_lines(cc.y_range, lit),
         "comment": ["y_range: full-scale range of each sensor (design.json active.observer.sensors[i].range);",
                     "a reading is valid when finite and within +-y_range."]},
        {"name": f"{prefix}_V_max", "dims": f"[{P}_NU]", "lines": vector_lines(cc.V_max, lit),
         "comment": ["V_max: full-scale patch voltage, volts per unit command (design.json active.V_max), m."]},
    ]
    if scheduled:
        t = [tb for tb in t if tb["name"] in (f"{prefix}_y_range", f"{prefix}_V_max")]
    return [CoefficientTable(name=tb["name"], dims=tb["dims"], lines=tb["lines"],
                             comment=[comment_text(c) for c in tb["comment"]]) for tb in t]


def float_expressions(prefix: str, P: str, sfx: str, st: dict, tab: str | None = None) -> dict:
    """The innovation and predicted-reading expressions, without the structural-zero
    terms (``tab``: what precedes a table's name, ``<prefix>_`` or ``s->`` for working tables)."""
    tab = f"{prefix}_" if tab is None else tab
    y = f"(in->y[i] - {tab}y_offset[i])" if st["has_yoff"] else "in->y[i]"
    yp = f"fq_dot{sfx}({tab}C[i], s->xp, {st['ncx']}u)"
    if st["has_D"]:
        yp = f"{yp} + fq_dot{sfx}({tab}D[i], s->u_prev, {P}_NU)"
    return {"innovation_expr": f"{y} - s->yp[i]", "yp_expr": yp}


def macs(cc, st: dict) -> dict:
    """Multiply-adds of the controller's output half (the command up - KM r) and update half
    (correction, prediction, the precomputed yp = C xp + D u and up = -K xp; structural zeros skipped)."""
    nx, p, m = cc.sizes
    out = m * p
    upd = nx * p + nx * (nx + m) + p * (st["ncx"] + (m if st["has_D"] else 0)) + m * nx
    return {"mac_output": out, "mac_update": upd, "mac_controller": out + upd}


DOUBLE_BOUND_FACTOR = 2.0
"""Double firmware against the numpy double reference: each within the bound b of the exact
response, so their difference within 2 b (the test tolerance and the stated bound)."""


def float_tolerances(numeric_type: str, cc, sc, bc, bs) -> tuple:
    """(rtol, tol_u, tol_volts, tol_i, note lines) of the test vectors (the tolerances are the
    bounds manifest.json states)."""
    if numeric_type == "double":
        note = ["double: |got - expected| <= 2 b, b the worst-case first-order rounding-error bound",
                "of a double evaluation of the law's recursion (codegen/reference.py, the same derivation",
                "as float with u = 2^-53; spectral radius %.6f). The expected values are numpy's, another"
                % bc["rho"],
                "double evaluation of the same recursion, so each of the two is within b of the exact",
                "response and their difference within 2 b: this tolerance is the stated bound",
                "(manifest.json test_vectors.bound_u / bound_i). 2 b = " + ", ".join("%.3g" % (2 * b) for b in bc["u"])
                + " (u, per patch)."]
        return 0.0, DOUBLE_BOUND_FACTOR * bc["u"], DOUBLE_BOUND_FACTOR * bc["volts"], \
            DOUBLE_BOUND_FACTOR * bs["i"], note
    note = ["float: |got - expected| <= a worst-case first-order rounding-error bound, derived in",
            "codegen/reference.py: per step every dot product of length L errs by at most",
            "gamma_L sum|a_i x_i| (gamma_L = L u/(1 - L u), u = 2^-24); the recursion amplifies",
            "these local errors by its noise gain |F| + sum_i |H J^i G| (J: error propagation of",
            "the controller's own dynamics, spectral radius %.6f; largest gain entry %.3g),"
            % (bc["rho"], bc["noise_gain"]),
            "maximised over fixed saturation patterns. The expected values are the exact (double)",
            "response of the coefficients and inputs as stored in float, so the tolerance covers",
            "float arithmetic only. Shunt: the same with the 2-state TDF-II recursion (spectral",
            "radius %.6f)." % bs["rho"]]
    return 0.0, bc["u"], bc["volts"], bs["i"], note


def vector_description(n_y: int, n_v: int, p: int, ns: int) -> list:
    """The comment lines of test_vectors.h that say what the sequences hold."""
    return [comment_text(t) for t in (
        f"{n_y} controller steps: two-mode oscillation of the first two basis modes through C",
        "(largest sensor at 300 noise sigmas), unit-sigma noise (deterministic SplitMix64), a",
        f"saturating burst in steps {ref.BURST[0]}..{ref.BURST[1] - 1} (within 0.9 of each range);",
        f"adversarial samples: NaN at step {ref.NAN_STEP} and -Inf at {ref.NEG_INF_STEP} (channel 0), 2^100 at "
        f"{ref.HUGE_STEP} and +Inf at {ref.INF_STEP} (channel {p - 1}),",
        f"NaN on channel 0 in steps {ref.NAN_RUN[0]}..{ref.NAN_RUN[1] - 1} (longer than FAULT_AFTER: a fault);",
        "quantised to a power-of-two ADC step; expected values from codegen/reference.py",
        "(FirmwareController: design.control_law.ActiveLaw's equations and the fault policy).",
        f"{n_v} shunt steps: sine at each electrical frequency, burst to ~3x current limit, the same",
        f"adversarial samples (channel 0 and {ns - 1}); expected values from codegen.reference.ShuntLaw.")]


def vector_rows(strings) -> list:
    """:class:`VectorRow` s of the row texts ``strings``, each but the last followed by ','."""
    return [VectorRow(text=t, sep="," if k + 1 < len(strings) else "") for k, t in enumerate(strings)]


def test_vector_rows(num, y, v, rc, rs, lit) -> dict:
    """The test-vector tables (inputs and expected outputs) as C initialiser rows."""
    rows = vector_rows

    def words(arr):
        return _lines([f"{int(b)}u" for b in np.asarray(arr, int)], 16)

    return {"tv_y": rows([", ".join(num.lit_or_special(x) for x in row) for row in y]),
            "tv_u": rows([", ".join(lit(x) for x in row) for row in rc["u"]]),
            "tv_volts": rows([", ".join(lit(x) for x in row) for row in rc["volts"]]),
            "tv_v": rows([", ".join(num.lit_or_special(x) for x in row) for row in v]),
            "tv_i": rows([", ".join(lit(x) for x in row) for row in rs["i"]]),
            "tv_fault": words(rc["fault"]), "tv_input_fault": words(rc["input_fault"]),
            "tv_shunt_fault": words(rs["fault"]), "tv_shunt_input_fault": words(rs["input_fault"])}


def is_reduced(design: dict) -> bool:
    """Whether the active law is of reduced order (its states are then not modal)."""
    red = (design.get("active") or {}).get("reduction") or {}
    return bool(red) and red.get("order") != red.get("full_order")


def state_text(design: dict) -> str:
    """The comment text of the law's state: modal, or the balanced states of a reduced law."""
    if not is_reduced(design):
        return "[q, dq/dt] modal, mass-normalised"
    return f"{design['active']['reduction']['order']} balanced states of the reduced plant (active.reduction)"


def common_context(design: dict, design_sha256: str, numeric_type: str, prefix: str, cc, sc, names: dict,
                   real_name: str, lit) -> dict:
    """The fields of :class:`~codegen.context.RenderContext` (shared by every numeric type: names,
    sizes, rows, manifest facts) as keyword arguments, for a builder to complete or override."""
    P = prefix.upper()
    nx, p, m = cc.sizes
    ns = sc.n
    case_name = str(design["case"]["name"])
    model = design.get("model", {})
    st = structure(cc)
    ctx = {
        "header": header_lines(case_name, design, design_sha256, numeric_type, prefix, real_name),
        "prefix": prefix, "P": P, "real": numeric_type,
        "case_name": comment_text(case_name), "case_name_json": json.dumps(case_name),
        "design_sha256": design_sha256, "codegen_version": CODEGEN_VERSION,
        "nx": f"{nx}u", "ny": f"{p}u", "nu": f"{m}u", "ns": f"{ns}u",
        "nx_int": nx, "ny_int": p, "nu_int": m, "ns_int": ns, "n_modes": len(model.get("modes") or []) or nx // 2,
        "state_txt": "[q, dq/dt]" if not is_reduced(design) else "balanced (a reduced-order law, active.reduction)",
        "nx_note": (f"2 x {len(model.get('modes') or []) or nx // 2} modes" if not is_reduced(design) else
                    f"reduced order {nx} of 2 x {len(model.get('modes') or [])} modes"),
        "modes": comment_text(", ".join(f"({a[0]},{a[1]})" for a in model.get("modes", []))),
        "sample_period_txt": f"{cc.sample_period_s:.9g}", "rate_txt": f"{1.0 / cc.sample_period_s:.9g}",
        "shunt_sample_period_txt": f"{sc.sample_period_s:.9g}",
        "u_max_txt": f"{cc.u_max:.9g}", "fault_after": cc.fault_after,
        "sensors": sensor_rows(design, names, P, cc.y_range), "patches": patch_rows(names, P, cc.V_max),
        "shunts": shunt_rows(design, names, P, sc.sos, lit),
        "mac_shunt": (4 if np.all(sc.sos[:, 4] == 0.0) else 5) * ns,
        "tv_reset_steps": "50u",
        "sensor_names_json": json.dumps(names["sensors"]), "patch_names_json": json.dumps(names["patches"]),
        "shunt_names_json": json.dumps(names["shunts"]),
        "u_max_json": json.dumps(float(cc.u_max)), "sample_period_json": json.dumps(float(cc.sample_period_s)),
        "i_max_json": json.dumps([float(x) for x in sc.i_max]),
        "V_max_json": json.dumps([float(x) for x in cc.V_max]),
        "fault_after_json": json.dumps(cc.fault_after),
        "y_range_json": json.dumps([float(x) for x in cc.y_range]),
        "v_range_json": json.dumps([float(x) for x in sc.v_range]),
        "files_json": json.dumps(sorted(TEMPLATED_FILES + COPIED_FILES
                                        + (f"{prefix}_controller.h", f"{prefix}_shunt.h"))),
        "fixed_point_json": "null", "has_controller": True, "has_shunt": True,
        "stability_json": json.dumps(ref.stability(cc, ref.N_STEPS), sort_keys=True),
        "sha_size": len(design_sha256) + 1, "generator_version": f"flutterquell codegen {CODEGEN_VERSION}",
        "version_size": len(f"flutterquell codegen {CODEGEN_VERSION}") + 1,
    }
    ctx.update(file_names(prefix))
    ctx.update(macs(cc, st))
    from .render_schedule import NO_SCHEDULE
    from .render_shunt_schedule import NO_SHUNT_SCHEDULE
    ctx.update(NO_SCHEDULE, tab=f"{prefix}_")
    ctx.update(NO_SHUNT_SCHEDULE)
    return ctx


def firmware_files(design: dict, prefix: str, extra=()) -> list:
    """The sorted file names of the firmware folder of ``design`` (only its laws' files)."""
    ctl, sh = parts.has_parts(design)
    headers = (() if not ctl else (f"{prefix}_controller.h",)) + (() if not sh else (f"{prefix}_shunt.h",))
    return sorted(parts.kept_files(TEMPLATED_FILES, design) + COPIED_FILES + tuple(extra) + headers)


def one_law_fields(design: dict, prefix: str, extra=()) -> dict:
    """The context fields that describe the laws ``design`` really has (the stand-in of a missing
    law, :func:`codegen.parts.completed`, only fills the others): flags, manifest sizes, files."""
    return {**parts.manifest_overrides(design), "files_json": json.dumps(firmware_files(design, prefix, extra))}


def coefficients(design: dict, numeric_type: str):
    """(controller, shunt) coefficients as a firmware of ``numeric_type`` stores them."""
    try:
        cc = ref.ControllerCoefficients.from_design(design, numeric_type)
        sc = ref.ShuntCoefficients.from_design(design, numeric_type)
    except ValueError as e:
        raise CodegenError(f"design.json: {e}") from None
    for label, arr in (("A", cc.A), ("B", cc.B), ("C", cc.C), ("D", cc.D), ("K", cc.K), ("M", cc.M),
                       ("y_offset", cc.y_offset), ("V_max", cc.V_max), ("shunt biquads", sc.sos),
                       ("current limits", sc.i_max)):
        if not np.all(np.isfinite(arr)):
            raise CodegenError(f"design.json {label}: not representable in {numeric_type} (overflow)")
    check_implementable(cc)
    return cc, sc


def build_float_context(design: dict, design_sha256: str, numeric_type: str = "double",
                        prefix: str | None = None) -> FloatContext:
    """Everything the templates need, for one design and a floating-point type (double, float);
    the fixed-point context is :func:`codegen.render_fixed.build_fixed_context`. A one-law design
    is completed with a stand-in for the missing law (:mod:`codegen.parts`), which no file prints."""
    original, design = design, parts.completed(design)
    num = Numbers(numeric_type)
    validate_design(design)
    prefix = resolve_prefix(design, numeric_type, prefix)
    names = _names(design, prefix, laws_of=original)
    P = prefix.upper()
    lit = num.lit
    cc, sc = coefficients(design, numeric_type)
    sched = None
    if design.get("schedule") is not None:
        from .render_schedule import float_schedule
        cc, st_s, g_tables, sched = float_schedule(design, numeric_type, cc, lit, P, prefix)
    try:
        y = ref.controller_inputs(design, cc)
        rc = ref.run_controller(cc, y)
        bc = ref.controller_error_bound(cc, rc["local_terms"], numeric_type)
        v = ref.shunt_inputs(sc, design)
        rs = ref.run_shunt(sc, v)
        bs = ref.shunt_error_bound(sc, rs["local_terms"], numeric_type)
    except ValueError as e:
        raise CodegenError(f"reference run: {e}") from None
    rtol, tol_u, tol_volts, tol_i, tol_note = float_tolerances(numeric_type, cc, sc, bc, bs)

    # float tolerance lines printed with 9 digits are rounded *up* to stay bounds
    def tol_lines(tol):
        up = np.nextafter(np.asarray(tol, float), np.inf) if numeric_type == "double" else \
            np.nextafter(np.asarray(tol, np.float32), np.float32(np.inf)).astype(float)
        return vector_lines(up, lit)

    ctx = common_context(design, design_sha256, numeric_type, prefix, cc, sc, names, f"{prefix}_real", lit)
    sfx = "_d" if numeric_type == "double" else "_f"
    st = structure(cc) if sched is None else st_s
    if sched is not None:
        ctx.update(sched, tab="s->", sched_tables=g_tables)
        ctx.update(macs(cc, st))
    ctx.update(float_expressions(prefix, P, sfx, st, ctx["tab"]))
    ctx.update(test_vector_rows(num, y, v, rc, rs, lit))
    ctx.update({
        "sfx": sfx, "a2_zero": bool(np.all(sc.sos[:, 4] == 0.0)),
        "sample_period": lit(cc.sample_period_s), "shunt_sample_period": lit(sc.sample_period_s),
        "u_max": lit(cc.u_max), "zero": lit(0.0), "one": lit(1.0),
        "ctl_tables": float_tables(design, cc, lit, P, prefix, st, sched is not None),
        "shunt_limits": vector_lines(sc.i_max, lit),
        "shunt_ranges": vector_lines(sc.v_range, lit),
        "tv_steps": f"{len(y)}u", "tv_shunt_steps": f"{len(v)}u", "tv_steps_int": len(y),
        "tv_saturated_steps": int(np.sum(rc["saturated"])), "tv_shunt_saturated_steps": int(np.sum(rs["saturated"])),
        "tv_rtol": lit(rtol), "tv_sched_tol": (sched or {}).get("tv_sched_tol", lit(0.0)),
        "tv_u_atol": tol_lines(tol_u), "tv_volts_atol": tol_lines(tol_volts),
        "tv_i_atol": tol_lines(tol_i), "tv_u_max": lit(cc.u_max), "tv_i_max": vector_lines(sc.i_max, lit),
        "tol_note": [comment_text(t) for t in tol_note],
        "tv_description": vector_description(len(y), len(v), cc.sizes[1], sc.n),
        "tol_u_list": json.dumps([float(t) for t in tol_u]),
        "tol_i_list": json.dumps([float(t) for t in tol_i]),
        "bound_u_list": json.dumps([float(t) for t in tol_u]),      # the tolerance is the bound
        "bound_i_list": json.dumps([float(t) for t in tol_i]),
    })
    from .render_shunt_schedule import shunt_schedule_fields
    ctx.update(shunt_schedule_fields(sc, lit))
    ctx.update(one_law_fields(original, prefix))
    return FloatContext(**ctx)


def environment() -> Environment:
    """The Jinja2 environment of the firmware templates (strict undefined, no autoescape: C text)."""
    return Environment(loader=FileSystemLoader(str(TEMPLATE_DIR)), undefined=StrictUndefined,
                       keep_trailing_newline=True, trim_blocks=True, lstrip_blocks=True,
                       autoescape=False)


def template_paths(numeric_type: str) -> dict:
    """{output file (before the headers get their prefix): template path under TEMPLATE_DIR} of
    ``numeric_type``; the forwarding headers are rendered from :data:`FORWARD_TEMPLATE` besides."""
    own = TYPE_SPECIFIC_FILES if numeric_type == "fixed" else ()
    return {name: ("fixed/" if name in own else "") + name + ".j2" for name in TEMPLATED_FILES}


def render_files(ctx: RenderContext) -> dict:
    """{file name: text} of one firmware folder (templates rendered, helpers copied) from a
    :class:`~codegen.context.FloatContext` or :class:`~codegen.context.FixedContext`."""
    if not isinstance(ctx, (FloatContext, FixedContext)):
        raise TypeError(f"render_files needs a FloatContext or FixedContext, got {type(ctx).__name__}")
    env = environment()
    files = {}
    tv = ctx.template_vars()
    renamed = {"controller.h": ctx.ctl_header_name, "shunt.h": ctx.sh_header_name}
    skip = (() if ctx.has_controller else parts.CONTROLLER_FILES) + (() if ctx.has_shunt else parts.SHUNT_FILES)
    for name, path in template_paths(ctx.real).items():
        if name not in skip:
            files[renamed.get(name, name)] = env.get_template(path).render(tv)
    for short, full in renamed.items():
        if short in skip:
            continue           # the short names forward to the prefixed headers
        files[short] = env.get_template(FORWARD_TEMPLATE).render(tv, **dict(zip(FORWARD_VARS, (short, full))))
    for name in COPIED_FILES:
        files[name] = UTIL_HEADER.read_text(encoding="utf-8")
    if isinstance(ctx, FixedContext):
        files[RANGES_FILE] = ctx.ranges_text
    for name, text in files.items():
        try:
            text.encode("ascii")
        except UnicodeEncodeError as e:          # pragma: no cover - every input is sanitised
            raise CodegenError(f"{name}: non-ASCII output ({e})") from None
    return files
