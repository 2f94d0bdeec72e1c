"""Template context of the fixed-point firmware (numeric type ``fixed``).

The integer tables, formats and the bit-exact model come from :mod:`codegen.fixed_point`,
the signal ranges from :mod:`harness.scaling`; names, comments and checks are shared with
the floating-point context (:mod:`codegen.render`). The templates are ``templates/fixed/``
(same file names as the floating-point ones) plus the shared Makefile and manifest.
"""
from __future__ import annotations

import json
import math

import numpy as np

from . import fixed_point as fx
from .c_text import _ints, int_flat_matrix_lines, int_matrix_lines, int_vector_lines  # noqa: F401 (re-exported)
from . import parts
from . import ranges as scaling
from . import reference as ref
from .context import FixedCoefficientTable, FixedContext, FixedPatchRow, FixedSensorRow, FixedShuntRow
from .render import (
    RANGES_FILE,
    CodegenError,
    check_implementable,
    _lines,
    _names,
    c_double,
    comment_text,
    common_context,
    one_law_fields,
    resolve_prefix,
    state_text,
    validate_design,
    vector_description,
    vector_rows,
)


def _ceil_lsb(bound, f) -> np.ndarray:
    """Integer LSB tolerance covering ``bound`` plus the rounding of the reference to the grid."""
    return np.ceil(np.ldexp(np.asarray(bound, float), np.asarray(f, int)) + 0.5).astype(np.int64)


def _fixed_models(design: dict, ranges: dict, headroom: float, sizes: dict):
    try:
        scaling.check_ranges(ranges, sizes["nx"], sizes["p"], sizes["m"], sizes["ns"])
    except ValueError as e:
        raise CodegenError(str(e)) from None
    try:
        cc = ref.ControllerCoefficients.from_design(design, "double")
        sc = ref.ShuntCoefficients.from_design(design, "double")
        F = fx.FixedController.from_coefficients(cc, ranges["controller"], headroom)
        S = fx.FixedShunt.from_coefficients(sc, ranges["shunt"], headroom)
    except ValueError as e:
        raise CodegenError(f"design.json: {e}") from None
    check_implementable(cc)
    return cc, sc, F, S


def _controller_vectors(cc, F, y) -> dict:
    """Bit-exact model and double reference on the controller sequence, and the bound."""
    law = ref.FirmwareController(cc)
    rec = scaling.RecordingController(cc)
    raw, valid = zip(*(F.inputs(row) for row in y))
    U, VO, UR, fault, bad, sat = [], [], [], [], [], []
    for row, yq, vm in zip(y, raw, valid):
        u, vo = F.step_raw(yq, vm)
        U.append(u); VO.append(vo)
        UR.append(law.step(row)); rec.step(row)
        fault.append(F.word); bad.append(F.channels.invalid)
        sat.append(bool(np.any(np.abs(u) == F.umax_q)))
    U, VO, UR = np.array(U), np.array(VO), np.array(UR)
    clipped = dict(F.clipped)
    b = ref.propagate_controller_error(cc, F.local_errors(rec.peak))
    bound_u = b["u"]
    bound_volts = F.volts_error(bound_u)
    err_u = np.max(np.abs(fx.from_fixed(U, F.f_u) - UR), axis=0)
    err_volts = np.max(np.abs(fx.from_fixed(VO, F.f_volts) - UR * cc.V_max), axis=0)
    if np.any(err_u > bound_u) or np.any(err_volts > bound_volts):
        raise CodegenError(f"fixed point: the test-vector error {err_u.tolist()} exceeds the derived bound "
                           f"{bound_u.tolist()} (signals beyond their ranges: {clipped})")
    return {"y_raw": np.array(raw), "valid": valid, "U": U, "VO": VO, "UR": UR, "fault": fault, "bad": bad,
            "sat": sat, "clipped": clipped, "b": b, "bound_u": bound_u, "bound_volts": bound_volts,
            "err_u": err_u, "err_volts": err_volts}


def _shunt_vectors(sc, S, v) -> dict:
    slaw = sc.law()
    srec = scaling.RecordingShunt(sc.sos, sc.i_max, sc.v_range, sc.fault_after)
    raw, valid = zip(*(S.inputs(row) for row in v))
    I, IR, sfault, sbad, ssat = [], [], [], [], []
    events = dict(ref.shunt_schedule_events(sc, len(v)))   # a scheduled shunt: switched as the vectors
    for k, (row, vq, vm) in enumerate(zip(v, raw, valid)):
        if k in events:
            lam, lv, T, tv = events[k]
            S.set_operating_point(lam, T, lv, tv); slaw.set_operating_point(lam, T, lv, tv)
        i = S.step_raw(vq, vm)
        I.append(i); IR.append(slaw.step(row)); srec.step(row)
        sfault.append(S.word); sbad.append(S.channels.invalid)
        ssat.append(bool(np.any(np.abs(i) == S.imax_q)))
    I, IR = np.array(I), np.array(IR)
    w_off = S.local_errors_off(srec.peak["v"]) if S.region is not None else None
    bs = ref.propagate_shunt_error(sc, S.local_errors(srec.peak), w_off)
    err_i = np.max(np.abs(fx.from_fixed(I, S.f_i) - IR), axis=0)
    if np.any(err_i > bs["i"]):
        raise CodegenError(f"fixed point: the shunt test-vector error {err_i.tolist()} exceeds the derived "
                           f"bound {bs['i'].tolist()}")
    return {"v_raw": np.array(raw), "valid": valid, "I": I, "IR": IR, "fault": sfault, "bad": sbad, "sat": ssat,
            "bound_i": bs["i"], "err_i": err_i}


def _fixed_rows(ctx: dict, design: dict, cc, F, S, names: dict, P: str) -> None:
    """The shared sensor, patch and shunt rows of ``ctx`` extended by their format macros
    (:class:`FixedSensorRow`, ...; the shunts' coefficients replaced by the integer ones)."""
    sens = design["active"]["observer"]["sensors"]
    rows = []
    for i, row in enumerate(ctx["sensors"]):
        unit = sens[i].get("unit", "?")
        n = names["sensors"][i]
        rows.append(FixedSensorRow(**vars(row), frac_macro=f"{P}_Y_{n.upper()}_FRAC", frac=f"{int(F.f_y[i])}",
                                   frac_comment=comment_text(f"fraction bits: full scale "
                                                             f"+-{2.0 ** (31 - int(F.f_y[i])):.6g} {unit}, "
                                                             f"LSB {2.0 ** -int(F.f_y[i]):.3g} {unit}")))
    ctx["sensors"] = rows
    rows = []
    for i, row in enumerate(ctx["patches"]):
        n = names["patches"][i]
        rows.append(FixedPatchRow(
            **vars(row), frac_macro=f"{P}_U_{n.upper()}_FRAC", frac=f"{int(F.f_u[i])}",
            frac_comment=comment_text(f"fraction bits of u: LSB {2.0 ** -int(F.f_u[i]):.3g}"),
            volts_frac_macro=f"{P}_VOLTS_{n.upper()}_FRAC", volts_frac=f"{int(F.f_volts[i])}",
            volts_frac_comment=comment_text(f"fraction bits of volts: LSB {2.0 ** -int(F.f_volts[i]):.3g} V")))
    ctx["patches"] = rows
    q, shifts = S.table()
    rows = []
    for j, row in enumerate(ctx["shunts"]):
        n = names["shunts"][j]
        shared = {k: v for k, v in vars(row).items() if k != "coefs"}
        rows.append(FixedShuntRow(
            **shared, coefs=", ".join(_ints(q[j])), shifts=", ".join(f"{int(x)}u" for x in shifts[j]),
            v_frac_macro=f"{P}_SHUNT_{n.upper()}_V_FRAC", v_frac=f"{int(S.f_v[j])}",
            v_frac_comment=comment_text(f"voltage fraction bits: full scale +-{2.0 ** (31 - int(S.f_v[j])):.6g} V"),
            i_frac_macro=f"{P}_SHUNT_{n.upper()}_I_FRAC", i_frac=f"{int(S.f_i[j])}",
            i_frac_comment=comment_text(f"current fraction bits: LSB {2.0 ** -int(S.f_i[j]):.3g} A")))
    ctx["shunts"] = rows


def _fixed_tables(F, prefix: str, P: str, scheduled: bool = False,
                  state: str = "[q, dq/dt] modal, mass-normalised") -> list:
    """The integer coefficient tables and rounding shifts of the fixed-point controller
    (``scheduled``: without the working tables M, NKM, AB, YC, YD, NK, y_offset, in the state;
    ``state``: what the estimator state means, for the comments)."""
    nx, p, m = F.sizes

    def tab(name, ctype, dims, lines, comment):
        return FixedCoefficientTable(name=f"{prefix}_{name}", ctype=ctype, dims=dims, lines=lines,
                                     comment=[comment_text(c) for c in comment])

    diag = lambda rows, off: np.array([rows.q[k, off + k] for k in range(rows.q.shape[0])])  # noqa: E731
    u8 = lambda vals: _lines([f"{int(x)}u" for x in vals], 16)                                # noqa: E731
    sh = "uint_least8_t"
    out = [
        tab("RY", "int32_t", f"[{P}_NY]", int_vector_lines(diag(F.R, 0)),
            ["RY: the unit coefficient of d = y - y_offset in each innovation row's scaling (a power of two);",
             "r = RY d + RYP yp."]),
        tab("RYP", "int32_t", f"[{P}_NY]", int_vector_lines(diag(F.R, p)),
            ["RYP: minus the unit coefficient of the predicted reading yp in each innovation row's scaling."]),
        tab("R_SHIFT", sh, f"[{P}_NY]", u8(F.R.shift),
            ["R_SHIFT: rounding shift of each innovation sum to the format of r."]),
        tab("UP", "int32_t", f"[{P}_NU]", int_vector_lines(diag(F.U, 0)),
            ["UP: the unit coefficient of the predicted command up in each command row's scaling (a power of two)."]),
        tab("NKM", "int32_t", f"[{P}_NU * {P}_NY]", int_flat_matrix_lines(F.U.q[:, m:]),
            ["NKM: -K M (the LQR gain times the estimator gain, design.json active.lqr.K and",
             "active.observer.M, product in double), m x p, row-scaled; u = sat(UP up + NKM r) = sat(-K xh)."]),
        tab("U_SHIFT", sh, f"[{P}_NU]", u8(F.U.shift),
            ["U_SHIFT: rounding shift of each command sum to the format of u."]),
        tab("ZX", "int32_t", f"[{P}_NX]", int_vector_lines(diag(F.Z, 0)),
            ["ZX: the unit coefficient of xp in each correction row's scaling (a power of two)."]),
        tab("M", "int32_t", f"[{P}_NX * {P}_NY]", int_flat_matrix_lines(F.Z.q[:, nx:]),
            ["M: Kalman current-estimator gain (design.json active.observer.M), 2n x p, row-scaled;",
             "xh = ZX xp + M r."]),
        tab("Z_SHIFT", sh, f"[{P}_NX]", u8(F.Z.shift),
            ["Z_SHIFT: rounding shift of each correction sum to the format of xh."]),
        tab("YC", "int32_t", f"[{P}_NY * {P}_NX]", int_flat_matrix_lines(F.Y.q[:, :nx]),
            ["YC: C (design.json active.discrete_model.C), p x 2n, row-scaled for the predicted reading",
             "yp = YC xp + YD u (computed by the update for the next output)."]),
        tab("YD", "int32_t", f"[{P}_NY * {P}_NU]", int_flat_matrix_lines(F.Y.q[:, nx:]),
            ["YD: D (design.json active.discrete_model.D), p x m, in the predicted-reading rows' scaling."]),
        tab("YP_SHIFT", sh, f"[{P}_NY]", u8(F.Y.shift),
            ["YP_SHIFT: rounding shift of each predicted-reading sum to the format of yp."]),
        tab("NK", "int32_t", f"[{P}_NU * {P}_NX]", int_flat_matrix_lines(F.Kp.q),
            ["NK: -K, the discrete LQR gain (design.json active.lqr.K), m x 2n, row-scaled; up = NK xp."]),
        tab("K_SHIFT", sh, f"[{P}_NU]", u8(F.Kp.shift),
            ["K_SHIFT: rounding shift of each predicted-command sum to the format of up."]),
        tab("VQ", "int32_t", f"[{P}_NU]", int_vector_lines(np.diag(F.V.q)),
            ["VQ: V_max per patch (design.json active.V_max) scaled for volts = VQ u."]),
        tab("V_SHIFT", sh, f"[{P}_NU]", u8(F.V.shift),
            ["V_SHIFT: rounding shift of each volts product to the format of volts."]),
        tab("AB", "int32_t", f"[{P}_NX * ({P}_NX + {P}_NU)]", int_flat_matrix_lines(F.AB.q),
            ["AB: [Ad | Bd] (design.json active.discrete_model.A, B), 2n x (2n+m), row-scaled;",
             f"xp = AB [xh; u]; state {state}."]),
        tab("AB_SHIFT", sh, f"[{P}_NX]", u8(F.AB.shift),
            ["AB_SHIFT: rounding shift of each prediction sum to the format of xp."]),
        tab("y_offset", "int32_t", f"[{P}_NY]", int_vector_lines(F.yoff_q),
            ["y_offset: sensor readings at the linearisation point (design.json active.observer.y_offset,",
             "zeros when absent), in the readings' formats; subtracted from every reading."]),
        tab("y_range", "int64_t", f"[{P}_NY]", _lines([f"INT64_C({int(x)})" for x in F.yrange_q], 4),
            ["y_range: full-scale range of each sensor (design.json active.observer.sensors[i].range) in",
             "the reading's format (nearest code, at most 2^31: then every code is in range); |y| beyond",
             f"it is invalid. Each reading's format reaches at least {fx.INPUT_RANGE_HEADROOM:g} x its range",
             "(manifest.json fixed_point.input_full_scale): a reading beyond the range is caught here",
             "before it saturates."]),
        tab("u_max", "int32_t", f"[{P}_NU]", int_vector_lines(F.umax_q),
            ["u_max: command limit (design.json active.u_max) in each command's format, rounded toward zero."]),
    ]
    if scheduled:
        work = {f"{prefix}_{k}" for k in ("M", "NKM", "AB", "YC", "YD", "NK", "y_offset")}
        out = [t for t in out if t.name not in work]
    return out


def _fixed_notes(cv: dict, sv: dict, n_y: int, n_v: int, p: int, ns: int) -> tuple:
    tol_note = [
        "tv_u, tv_volts, tv_i: the integer model of codegen/fixed_point.py (same operations: compared",
        "bit for bit). tv_u_ref, tv_volts_ref, tv_i_ref: the double reference (codegen.reference.",
        "FirmwareController / ShuntLaw on the design's double coefficients) rounded to the output format,",
        "compared within tv_*_ref_tol LSB: the derived first-order bound of coefficient quantisation,",
        "signal rounding (half an LSB per stored signal per step) and input / limit quantisation,",
        "propagated through the law's noise gain (codegen/reference.py, propagate_controller_error),",
        "plus half an LSB for rounding the reference. Bound / measured error on these vectors: u "
        + ", ".join(f"{bb:.3g} / {ee:.3g}" for bb, ee in zip(cv["bound_u"], cv["err_u"])) + ";",
        "i " + ", ".join(f"{bb:.3g} / {ee:.3g}" for bb, ee in zip(sv["bound_i"], sv["err_i"])) + " A.",
    ]
    desc = vector_description(n_y, n_v, p, ns) + [
        "Fixed point: converted to the readings' formats (saturated; non-finite -> 0) with in.valid",
        "cleared for non-finite and out-of-range readings, as a converter flags them."]
    return [comment_text(t) for t in tol_note], [comment_text(t) for t in desc]


def build_fixed_context(design: dict, design_sha256: str, prefix: str | None, ranges: dict,
                        headroom: float = fx.HEADROOM) -> FixedContext:
    """Everything the fixed-point templates need (shared entries from :func:`common_context`);
    a one-law design is completed with a stand-in for the missing law (:mod:`codegen.parts`)."""
    original, design = design, parts.completed(design)
    sizes = validate_design(design)
    prefix = resolve_prefix(design, "fixed", prefix)
    names = _names(design, prefix, "fixed", laws_of=original)
    P = prefix.upper()
    cc, sc, F, S = _fixed_models(design, ranges, headroom, sizes)
    sched = None
    if design.get("schedule") is not None:
        from .render_schedule import fixed_schedule
        _, F, cc, sched = fixed_schedule(design, cc, ranges, headroom, P, prefix)
    try:
        y = ref.controller_inputs(design, cc)
        v = ref.shunt_inputs(sc, design)
    except ValueError as e:
        raise CodegenError(f"reference run: {e}") from None
    cv, sv = _controller_vectors(cc, F, y), _shunt_vectors(sc, S, v)
    tol_u = _ceil_lsb(cv["bound_u"], F.f_u)
    tol_volts, tol_i = _ceil_lsb(cv["bound_volts"], F.f_volts), _ceil_lsb(sv["bound_i"], S.f_i)
    if np.any(np.concatenate([tol_u, tol_volts, tol_i]) > fx.Q_MAX):
        raise CodegenError("fixed point: the back-to-back bound exceeds the full scale of an output")
    ctx = common_context(design, design_sha256, "fixed", prefix, cc, sc, names,
                         f"32-bit Q-format data, 64-bit accumulators; {prefix}_q", None)
    _fixed_rows(ctx, design, cc, F, S, names, P)
    nx, p, m, ns = sizes["nx"], sizes["p"], sizes["m"], sizes["ns"]
    mac_out = 2 * p + m * (p + 1) + m                            # r, u = sat(up - KM r), volts
    mac_upd = nx * (p + 1) + nx * (nx + m) + p * (nx + m) + m * nx   # xh, xp, yp, up
    tol_note, tv_description = _fixed_notes(cv, sv, len(y), len(v), p, ns)
    b = cv["b"]
    fixed_info = {
        "word_bits": fx.WORD_BITS, "accumulator_bits": fx.ACC_BITS, "rounding": fx.ROUNDING,
        "validity": "in.valid bit mask (out of band); every code is an ordinary reading",
        "headroom": float(headroom), "ranges_file": RANGES_FILE,
        "frac_bits": {"controller": F.formats(), "shunt": S.formats()},
        "input_range_headroom": fx.INPUT_RANGE_HEADROOM,
        "input_full_scale": {"y": fx.full_scale(F.f_y).tolist(), "v": fx.full_scale(S.f_v).tolist(),
                             "note": "largest |reading| (sensor units) and |shunt voltage| (V) each input's "
                                     "format represents: at least input_range_headroom x sensor_range / "
                                     "shunt_range, so an out-of-range input is flagged invalid, not saturated"},
        "back_to_back": {
            "reference": "double Python reference on the design's coefficients, the firmware's test vectors",
            "u_max_error": cv["err_u"].tolist(), "u_bound": cv["bound_u"].tolist(),
            "volts_max_error": cv["err_volts"].tolist(), "volts_bound": cv["bound_volts"].tolist(),
            "i_max_error": sv["err_i"].tolist(), "i_bound": sv["bound_i"].tolist(),
            "noise_gain": b["noise_gain"], "spectral_radius": b["rho"]},
        "clipped_signals_in_test_vectors": {**cv["clipped"], **{f"shunt_{k}": c for k, c in S.clipped.items()}},
    }

    def rows(arr):
        return vector_rows([", ".join(_ints(r)) for r in np.asarray(arr, np.int64)])

    def words(arr):
        return _lines([f"{int(x)}u" for x in arr], 16)

    from .render_shunt_schedule import fixed_shunt_schedule_fields
    ctx.update(fixed_shunt_schedule_fields(sc, S))
    ctx["header"][-1] = ("Generated file: do not edit; regenerate with `flutterquell codegen DIR --type fixed "
                         f"--prefix {prefix}` (formats from {RANGES_FILE}).")
    ctx.update({
        "headroom_txt": f"{headroom:g}", "input_headroom_txt": f"{fx.INPUT_RANGE_HEADROOM:g}",
        "sample_period": c_double(cc.sample_period_s), "shunt_sample_period": c_double(sc.sample_period_s),
        "ctl_tables": _fixed_tables(F, prefix, P, sched is not None, state_text(design)),
        "shunt_limits": int_vector_lines(S.imax_q),
        "shunt_ranges": _lines([f"INT64_C({int(x)})" for x in S.vrange_q], 4),
        "mac_output": mac_out, "mac_update": mac_upd, "mac_controller": mac_out + mac_upd, "mac_shunt": 7 * ns,
        "tv_steps": f"{len(y)}u", "tv_shunt_steps": f"{len(v)}u", "tv_steps_int": len(y),
        "tv_y": rows(cv["y_raw"]), "tv_u": rows(cv["U"]), "tv_volts": rows(cv["VO"]),
        "tv_u_ref": rows(fx.to_fixed(cv["UR"], F.f_u)),
        "tv_volts_ref": rows(fx.to_fixed(cv["UR"] * cc.V_max, F.f_volts)),
        "tv_v": rows(sv["v_raw"]), "tv_i": rows(sv["I"]), "tv_i_ref": rows(fx.to_fixed(sv["IR"], S.f_i)),
        "tv_valid": words(cv["valid"]), "tv_shunt_valid": words(sv["valid"]),
        "tv_fault": words(cv["fault"]), "tv_input_fault": words(cv["bad"]),
        "tv_shunt_fault": words(sv["fault"]), "tv_shunt_input_fault": words(sv["bad"]),
        "tv_saturated_steps": int(np.sum(cv["sat"])), "tv_shunt_saturated_steps": int(np.sum(sv["sat"])),
        "tv_u_atol": int_vector_lines(tol_u), "tv_volts_atol": int_vector_lines(tol_volts),
        "tv_i_atol": int_vector_lines(tol_i), "tv_u_max": int_vector_lines(F.umax_q),
        "tv_i_max": int_vector_lines(S.imax_q),
        "tol_note": tol_note, "tv_description": tv_description,
        "tol_u_list": json.dumps([float(t) for t in np.ldexp(tol_u.astype(float), -F.f_u)]),
        "tol_i_list": json.dumps([float(t) for t in np.ldexp(tol_i.astype(float), -S.f_i)]),
        "bound_u_list": json.dumps([float(t) for t in cv["bound_u"]]),
        "bound_i_list": json.dumps([float(t) for t in sv["bound_i"]]),
        "fixed_point_json": json.dumps(fixed_info, sort_keys=True),
        "ranges_text": json.dumps(ranges, indent=1, sort_keys=True) + "\n",
    })
    from .scheduled import WEIGHT_FRAC
    ctx.update(sched_frac=WEIGHT_FRAC, sched_weight_bits=2 * WEIGHT_FRAC)
    if sched is not None:
        ctx.update(sched)
    ctx.update(one_law_fields(original, prefix, (RANGES_FILE,)))
    return FixedContext(**ctx)


def ranges_or_error(ranges) -> dict:
    """The signal-range record for fixed point, or CodegenError when none is given."""
    if ranges is None:
        raise CodegenError("the fixed-point type needs signal ranges (harness.scaling.signal_ranges)")
    if not all(math.isfinite(float(x)) for part in ("controller", "shunt")
               for vals in ranges.get(part, {}).values() for x in vals):
        raise CodegenError("signal ranges: non-finite entries")
    return ranges
