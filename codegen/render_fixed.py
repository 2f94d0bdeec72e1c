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
from . import reference as ref
from . import ranges as scaling
from .render import (CODEGEN_VERSION, COPIED_FILES, TEMPLATED_FILES, CodegenError, _get, _lines, _names,
                     c_double, check_prefix, comment_text, default_prefix, validate_design)

RANGES_FILE = "signal_ranges.json"


def _ints(values) -> list:
    out = []
    for v in np.asarray(values).ravel():
        v = int(v)
        out.append("TV_INVALID" if v == fx.Q_INVALID else str(v))
    return out


def int_matrix_lines(mat, per_line: int = 6) -> list:
    mat = np.atleast_2d(np.asarray(mat, np.int64))
    out = []
    for r, row in enumerate(mat):
        out.append("    {")
        out.extend(_lines(_ints(row), per_line, indent="        "))
        out.append("    }" + ("," if r + 1 < mat.shape[0] else ""))
    return out


def int_vector_lines(vec, per_line: int = 8) -> list:
    return _lines(_ints(vec), per_line)


def _ceil_lsb(bound, f) -> np.ndarray:
    """Integer LSB tolerance covering ``bound`` plus the rounding of the reference to the grid."""
    return np.ceil(np.ldexp(np.asarray(bound, float), np.asarray(f, int)) + 0.5).astype(np.int64)


def build_fixed_context(design: dict, design_sha256: str, prefix: str | None, ranges: dict,
                        headroom: float = fx.HEADROOM) -> dict:
    sizes = validate_design(design)
    nx, p, m, ns = sizes["nx"], sizes["p"], sizes["m"], sizes["ns"]
    case_name = str(_get(design, "case.name"))
    prefix = check_prefix(prefix) if prefix is not None else \
        check_prefix(default_prefix(case_name), f"default prefix (from case name {case_name!r})")
    names = _names(design, prefix, "fixed")
    P = prefix.upper()
    try:
        scaling.check_ranges(ranges, nx, p, m, ns)
    except ValueError as e:
        raise CodegenError(str(e)) from None
    try:
        cc = ref.ControllerCoefficients.from_design(design, "double")
        sc = ref.ShuntCoefficients.from_design(design, "double")
        F = fx.FixedController.from_coefficients(cc, ranges["controller"], headroom)
        S = fx.FixedShunt.from_coefficients(sc, ranges["shunt"], headroom)
    except ValueError as e:
        raise CodegenError(f"design.json: {e}") from None

    # ---- test vectors: bit-exact model, double reference, bound
    try:
        y = ref.controller_inputs(design, cc)
        v = ref.shunt_inputs(sc, design)
    except ValueError as e:
        raise CodegenError(f"reference run: {e}") from None
    y_raw = fx.to_fixed(y, F.f_y)
    law = ref.controller_law(cc)
    rec = scaling.RecordingController(cc)
    U, VO, UR, fault, bad, sat = [], [], [], [], [], []
    for row, raw in zip(y, y_raw):
        u, vo = F.step_raw(raw)
        U.append(u); VO.append(vo)
        UR.append(law.step(row)); rec.step(row)
        fault.append(F.fault); bad.append(bool(np.any(raw == fx.Q_INVALID)))
        sat.append(bool(np.any(np.abs(u) == F.umax_q)))
    U, VO, UR = np.array(U), np.array(VO), np.array(UR)
    clipped_ctl = dict(F.clipped)
    b = ref.propagate_controller_error(cc, F.local_errors(rec.peak))
    bound_u = b["u"]
    bound_volts = F.volts_error(bound_u)
    err_u = np.max(np.abs(fx.from_fixed(U, F.f_u) - UR), axis=0)
    err_volts = np.max(np.abs(fx.from_fixed(VO, F.f_volts) - UR * cc.V_max), axis=0)
    if np.any(err_u > bound_u) or np.any(err_volts > bound_volts):
        raise CodegenError(f"fixed point: the test-vector error {err_u.tolist()} exceeds the derived bound "
                           f"{bound_u.tolist()} (signals beyond their ranges: {clipped_ctl})")
    UR_raw = fx.to_fixed(UR, F.f_u)
    VR_raw = fx.to_fixed(UR * cc.V_max, F.f_volts)

    v_raw = fx.to_fixed(v, S.f_v)
    slaw = ref.ShuntLaw(sc.sos, sc.i_max)
    srec = scaling.RecordingShunt(sc.sos, sc.i_max)
    I, IR, sfault, sbad, ssat = [], [], [], [], []
    for row, raw in zip(v, v_raw):
        i = S.step_raw(raw)
        I.append(i); IR.append(slaw.step(row)); srec.step(row)
        sfault.append(S.fault); sbad.append(bool(np.any(raw == fx.Q_INVALID)))
        ssat.append(bool(np.any(np.abs(i) == S.imax_q)))
    I, IR = np.array(I), np.array(IR)
    bs = ref.propagate_shunt_error(sc, S.local_errors(srec.peak))
    bound_i = bs["i"]
    err_i = np.max(np.abs(fx.from_fixed(I, S.f_i) - IR), axis=0)
    if np.any(err_i > bound_i):
        raise CodegenError(f"fixed point: the shunt test-vector error {err_i.tolist()} exceeds the derived "
                           f"bound {bound_i.tolist()}")
    IR_raw = fx.to_fixed(IR, S.f_i)
    tol_u, tol_volts, tol_i = _ceil_lsb(bound_u, F.f_u), _ceil_lsb(bound_volts, F.f_volts), _ceil_lsb(bound_i, S.f_i)
    if np.any(np.concatenate([tol_u, tol_volts, tol_i]) > fx.Q_MAX):
        raise CodegenError("fixed point: the back-to-back bound exceeds the full scale of an output")

    # ---- names and comments
    sens = design["active"]["observer"]["sensors"]
    sensors = []
    for i, (n, s) in enumerate(zip(names["sensors"], sens)):
        unit = s.get("unit", "?")
        sensors.append({
            "macro": f"{P}_Y_{n.upper()}", "index": f"{i}u", "name": n,
            "comment": comment_text(f"{s.get('kind', '?')} [{unit}]"
                                    + (f" at x = {s['x']:.6g} m, y = {s['y']:.6g} m" if s.get("x") is not None else "")
                                    + (f" of patch {s['patch']}" if s.get("patch") else "")),
            "frac_macro": f"{P}_Y_{n.upper()}_FRAC", "frac": f"{int(F.f_y[i])}",
            "frac_comment": comment_text(f"fraction bits: full scale +-{2.0 ** (31 - int(F.f_y[i])):.6g} {unit}, "
                                         f"LSB {2.0 ** -int(F.f_y[i]):.3g} {unit}")})
    patches = []
    for i, n in enumerate(names["patches"]):
        patches.append({
            "macro": f"{P}_U_{n.upper()}", "index": f"{i}u", "name": n,
            "comment": comment_text(f"patch {n}: V_max = {cc.V_max[i]:.6g} V"),
            "frac_macro": f"{P}_U_{n.upper()}_FRAC", "frac": f"{int(F.f_u[i])}",
            "frac_comment": comment_text(f"fraction bits of u: LSB {2.0 ** -int(F.f_u[i]):.3g}"),
            "volts_frac_macro": f"{P}_VOLTS_{n.upper()}_FRAC", "volts_frac": f"{int(F.f_volts[i])}",
            "volts_frac_comment": comment_text(f"fraction bits of volts: LSB {2.0 ** -int(F.f_volts[i]):.3g} V")})
    q, shifts = S.table()
    shunt_rows = []
    for j, (n, s) in enumerate(zip(names["shunts"], design["shunts"])):
        shunt_rows.append({
            "macro": f"{P}_SHUNT_{n.upper()}", "index": f"{j}u", "name": n,
            "comment": comment_text(f"patch {n}: R = {float(s['R_ohm']):.9g} ohm, L = {float(s['L_henry']):.9g} H, "
                                    f"f_e = {float(s['electrical_frequency_hz']):.9g} Hz, "
                                    f"limit {float(s['current_limit_A']):.6g} A"),
            "coefs": ", ".join(_ints(q[j])), "shifts": ", ".join(f"{int(x)}u" for x in shifts[j]),
            "sep": "" if j + 1 == ns else ",",
            "v_frac_macro": f"{P}_SHUNT_{n.upper()}_V_FRAC", "v_frac": f"{int(S.f_v[j])}",
            "v_frac_comment": comment_text(f"voltage fraction bits: full scale +-{2.0 ** (31 - int(S.f_v[j])):.6g} V"),
            "i_frac_macro": f"{P}_SHUNT_{n.upper()}_I_FRAC", "i_frac": f"{int(S.f_i[j])}",
            "i_frac_comment": comment_text(f"current fraction bits: LSB {2.0 ** -int(S.f_i[j]):.3g} A")})

    def tab(name, ctype, dims, lines, comment):
        return {"name": f"{prefix}_{name}", "ctype": ctype, "dims": dims, "lines": lines,
                "comment": [comment_text(c) for c in comment]}

    diag = lambda rows, off: np.array([rows.q[k, off + k] for k in range(rows.q.shape[0])])  # noqa: E731
    u8 = lambda vals: _lines([f"{int(x)}u" for x in vals], 16)                                # noqa: E731
    ctl_tables = [
        tab("RC", "int32_t", f"[{P}_NY][{P}_NX]", int_matrix_lines(F.R.q[:, :nx]),
            ["RC: -C (design.json active.discrete_model.C), p x 2n, row-scaled for the innovation sum",
             "r = RY (y - y_offset) + RC xp + RD u_prev."]),
        tab("RD", "int32_t", f"[{P}_NY][{P}_NU]", int_matrix_lines(F.R.q[:, nx:nx + m]),
            ["RD: -D (design.json active.discrete_model.D), p x m, in the innovation rows' scaling."]),
        tab("RY", "int32_t", f"[{P}_NY]", int_vector_lines(diag(F.R, nx + m)),
            ["RY: the unit coefficient of (y - y_offset) in each innovation row's scaling (a power of two)."]),
        tab("R_SHIFT", "uint8_t", f"[{P}_NY]", u8(F.R.shift),
            ["R_SHIFT: rounding shift of each innovation sum to the format of r."]),
        tab("ZX", "int32_t", f"[{P}_NX]", int_vector_lines(diag(F.Z, 0)),
            ["ZX: the unit coefficient of xp in each correction row's scaling (a power of two)."]),
        tab("M", "int32_t", f"[{P}_NX][{P}_NY]", int_matrix_lines(F.Z.q[:, nx:]),
            ["M: Kalman current-estimator gain (design.json active.observer.M), 2n x p, row-scaled;",
             "xh = ZX xp + M r."]),
        tab("Z_SHIFT", "uint8_t", f"[{P}_NX]", u8(F.Z.shift),
            ["Z_SHIFT: rounding shift of each correction sum to the format of xh."]),
        tab("NK", "int32_t", f"[{P}_NU][{P}_NX]", int_matrix_lines(F.Kr.q),
            ["NK: -K, the discrete LQR gain (design.json active.lqr.K), m x 2n, row-scaled; u = NK xh."]),
        tab("K_SHIFT", "uint8_t", f"[{P}_NU]", u8(F.Kr.shift),
            ["K_SHIFT: rounding shift of each command sum to the format of u."]),
        tab("VQ", "int32_t", f"[{P}_NU]", int_vector_lines(np.diag(F.V.q)),
            ["VQ: V_max per patch (design.json active.V_max) scaled for volts = VQ u."]),
        tab("V_SHIFT", "uint8_t", f"[{P}_NU]", u8(F.V.shift),
            ["V_SHIFT: rounding shift of each volts product to the format of volts."]),
        tab("AB", "int32_t", f"[{P}_NX][{P}_NX + {P}_NU]", int_matrix_lines(F.AB.q),
            ["AB: [Ad | Bd] (design.json active.discrete_model.A, B), 2n x (2n+m), row-scaled;",
             "xp = AB [xh; u]; state [q, dq/dt] modal, mass-normalised."]),
        tab("AB_SHIFT", "uint8_t", f"[{P}_NX]", u8(F.AB.shift),
            ["AB_SHIFT: rounding shift of each prediction sum to the format of xp."]),
        tab("y_offset", "int32_t", f"[{P}_NY]", int_vector_lines(F.yoff_q),
            ["y_offset: sensor readings at the linearisation point (design.json active.observer.y_offset,",
             "zeros when absent), in the readings' formats; subtracted from every reading."]),
        tab("u_max", "int32_t", f"[{P}_NU]", int_vector_lines(F.umax_q),
            ["u_max: command limit (design.json active.u_max) in each command's format, rounded toward zero."]),
    ]

    def rows(arr):
        strings = [", ".join(_ints(r)) for r in np.asarray(arr, np.int64)]
        return [{"text": s, "sep": "," if k + 1 < len(strings) else ""} for k, s in enumerate(strings)]

    def flags(arr):
        return _lines([("1u" if x else "0u") for x in np.asarray(arr, bool)], 20)

    header = [
        f"case:              {comment_text(case_name)}",
        f"design.json:       sha256 {design_sha256}",
        f"design generator:  flutterquell {comment_text(design.get('generator', {}).get('version', '?'))} "
        "(design.json generator.version)",
        f"code generator:    flutterquell codegen {CODEGEN_VERSION}",
        f"numeric type:      fixed (32-bit Q-format data, 64-bit accumulators; {prefix}_q)",
        "Generated file: do not edit; regenerate with `flutterquell codegen DIR --type fixed "
        f"--prefix {prefix}` (formats from {RANGES_FILE}).",
    ]
    mac_ctl = p * (nx + m + 1) + nx * (p + 1) + m * nx + m + nx * (nx + m)
    mac_sh = 7 * ns
    model = design.get("model", {})
    tol_note = [
        "tv_u, tv_volts, tv_i: the integer model of codegen/fixed_point.py (same operations: compared",
        "bit for bit). tv_u_ref, tv_volts_ref, tv_i_ref: the double reference (design.control_law.ActiveLaw,",
        "codegen.reference.ShuntLaw on the design's double coefficients) rounded to the output format,",
        "compared within tv_*_ref_tol LSB: the derived first-order bound of coefficient quantisation,",
        "signal rounding (half an LSB per stored signal per step) and input / limit quantisation,",
        "propagated through the law's noise gain (codegen/reference.py, propagate_controller_error),",
        "plus half an LSB for rounding the reference. Bound / measured error on these vectors: u "
        + ", ".join("%.3g / %.3g" % (bb, ee) for bb, ee in zip(bound_u, err_u)) + ";",
        "i " + ", ".join("%.3g / %.3g" % (bb, ee) for bb, ee in zip(bound_i, err_i)) + " A.",
    ]
    tv_description = [
        f"{len(y)} controller steps: two-mode oscillation of the first two basis modes through C",
        "(largest sensor at 300 noise sigmas), unit-sigma noise (deterministic SplitMix64), a",
        f"saturating burst in steps {ref.BURST[0]}..{ref.BURST[1] - 1}, an invalid reading at step {ref.NAN_STEP} "
        f"(sensor 0) and at step {ref.INF_STEP} (sensor {p - 1}) (NaN / +Inf in the floating-point vectors),",
        "converted to the readings' formats.",
        f"{len(v)} shunt steps: sine at each electrical frequency, burst to ~3x current limit, invalid at",
        f"step {ref.NAN_STEP} (shunt 0) and {ref.INF_STEP} (shunt {ns - 1}).",
    ]
    fixed_info = {
        "word_bits": fx.WORD_BITS, "accumulator_bits": fx.ACC_BITS, "rounding": fx.ROUNDING,
        "invalid_code": fx.Q_INVALID, "headroom": float(headroom), "ranges_file": RANGES_FILE,
        "frac_bits": {"controller": F.formats(), "shunt": S.formats()},
        "back_to_back": {
            "reference": "double Python reference on the design's coefficients, the firmware's test vectors",
            "u_max_error": err_u.tolist(), "u_bound": bound_u.tolist(),
            "volts_max_error": err_volts.tolist(), "volts_bound": bound_volts.tolist(),
            "i_max_error": err_i.tolist(), "i_bound": bound_i.tolist(),
            "noise_gain": b["noise_gain"], "spectral_radius": b["rho"]},
        "clipped_signals_in_test_vectors": {**clipped_ctl, **{f"shunt_{k}": c for k, c in S.clipped.items()}},
    }
    files = sorted(TEMPLATED_FILES + COPIED_FILES + (RANGES_FILE,))
    return {
        "header": header, "prefix": prefix, "P": P, "real": "fixed", "headroom_txt": f"{headroom:g}",
        "case_name": comment_text(case_name), "case_name_json": json.dumps(case_name),
        "design_sha256": design_sha256, "codegen_version": CODEGEN_VERSION,
        "nx": f"{nx}u", "ny": f"{p}u", "nu": f"{m}u", "ns": f"{ns}u",
        "nx_int": nx, "ny_int": p, "nu_int": m, "ns_int": ns, "n_modes": nx // 2,
        "modes": comment_text(", ".join(f"({a[0]},{a[1]})" for a in model.get("modes", []))),
        "sample_period": c_double(cc.sample_period_s), "sample_period_txt": f"{cc.sample_period_s:.9g}",
        "rate_txt": f"{1.0 / cc.sample_period_s:.9g}",
        "shunt_sample_period": c_double(sc.sample_period_s), "shunt_sample_period_txt": f"{sc.sample_period_s:.9g}",
        "u_max_txt": f"{cc.u_max:.9g}",
        "sensors": sensors, "patches": patches, "shunts": shunt_rows, "ctl_tables": ctl_tables,
        "shunt_limits": int_vector_lines(S.imax_q),
        "mac_controller": mac_ctl, "mac_shunt": mac_sh,
        "tv_steps": f"{len(y)}u", "tv_shunt_steps": f"{len(v)}u", "tv_steps_int": len(y), "tv_reset_steps": "50u",
        "tv_y": rows(y_raw), "tv_u": rows(U), "tv_volts": rows(VO), "tv_u_ref": rows(UR_raw),
        "tv_volts_ref": rows(VR_raw), "tv_v": rows(v_raw), "tv_i": rows(I), "tv_i_ref": rows(IR_raw),
        "tv_fault": flags(fault), "tv_input_fault": flags(bad),
        "tv_shunt_fault": flags(sfault), "tv_shunt_input_fault": flags(sbad),
        "tv_saturated_steps": int(np.sum(sat)), "tv_shunt_saturated_steps": int(np.sum(ssat)),
        "tv_u_atol": int_vector_lines(tol_u), "tv_volts_atol": int_vector_lines(tol_volts),
        "tv_i_atol": int_vector_lines(tol_i), "tv_u_max": int_vector_lines(F.umax_q),
        "tv_i_max": int_vector_lines(S.imax_q),
        "tol_note": [comment_text(t) for t in tol_note], "tv_description": [comment_text(t) for t in tv_description],
        "tol_u_list": json.dumps([float(t) for t in np.ldexp(tol_u.astype(float), -F.f_u)]),
        "tol_i_list": json.dumps([float(t) for t in np.ldexp(tol_i.astype(float), -S.f_i)]),
        "bound_u_list": json.dumps([float(t) for t in bound_u]),
        "bound_i_list": json.dumps([float(t) for t in bound_i]),
        "sensor_names_json": json.dumps(names["sensors"]), "patch_names_json": json.dumps(names["patches"]),
        "shunt_names_json": json.dumps(names["shunts"]),
        "u_max_json": json.dumps(float(cc.u_max)), "sample_period_json": json.dumps(float(cc.sample_period_s)),
        "i_max_json": json.dumps([float(x) for x in sc.i_max]),
        "V_max_json": json.dumps([float(x) for x in cc.V_max]),
        "files_json": json.dumps(files),
        "fixed_point_json": json.dumps(fixed_info, sort_keys=True),
        "ranges_text": json.dumps(ranges, indent=1, sort_keys=True) + "\n",
    }


def ranges_or_error(ranges) -> dict:
    if ranges is None:
        raise CodegenError("the fixed-point type needs signal ranges (harness.scaling.signal_ranges)")
    if not all(math.isfinite(float(x)) for part in ("controller", "shunt")
               for vals in ranges.get(part, {}).values() for x in vals):
        raise CodegenError("signal ranges: non-finite entries")
    return ranges
