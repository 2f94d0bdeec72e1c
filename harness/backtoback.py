"""Back-to-back error of a built firmware against the double Python reference.

The firmware's own test-vector input sequences (:func:`codegen.reference.controller_inputs`,
:func:`codegen.reference.shunt_inputs`) are replayed through the compiled C (cffi, any numeric
type: fixed-point firmware converts readings and commands at its formats) and through the
reference laws on the design's *double* coefficients; the largest difference per output is
set against the bound the generator derived for that type (manifest.json: the rounding
bound of float / double, the quantisation-and-rounding bound of fixed point).

The float bound is derived for the coefficients *as stored in float* (arithmetic rounding
only); the measured error here also contains the rounding of the coefficients to float, so
for float the ratio is indicative, not a proof. The fixed-point bound covers quantisation,
rounding and arithmetic against the double coefficients.
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from flutterquell.codegen import reference as ref
from flutterquell.codegen.parts import completed, has_parts
from .build import build


def _law_coefficients(design: dict, cc, fw):
    """The double tables the firmware's controller runs: ``cc`` (design.json ``active``), or for a
    gain-scheduled design its bilinear blend at the test vectors' operating point
    (:meth:`codegen.scheduled.ScheduledCoefficients.test_point`), set on ``fw`` (the scheduled
    firmware otherwise runs its robust set, not the single-point law); fixed point blends the
    points' K M tables where double and float multiply the blended K and M."""
    if design.get("schedule") is None:
        return cc
    from flutterquell.codegen import scheduled as sch
    S = sch.ScheduledCoefficients.from_design(design, "double", cc)
    lam, T = S.test_point()
    fw.set_operating_point(lam, T)
    fw.reset()                                   # the tables load at reset (or the next update)
    if fw.fixed:                                 # its law blends K M too (codegen.scheduled.fixed_law_reals)
        return sch.fixed_law_at(S, lam, T)
    return S.at(lam, 1, T, 1)[0]


def measure(firmware_dir, design: dict | None = None, cache_dir=None) -> dict:
    """{"numeric_type", "u_max_error" (m,), "u_bound" (m,), "i_max_error" (ns,), "i_bound" (ns,),
    "u_ratio", "i_ratio" (worst error / bound), "steps"}; ``design`` defaults to the
    ``design.json`` beside the firmware folder. A one-law design has only its law's keys."""
    fw_dir = Path(firmware_dir)
    if design is None:
        design = json.loads((fw_dir.parent / "design.json").read_text(encoding="utf-8"))
    fw = build(fw_dir, cache_dir=cache_dir)
    man = fw.manifest
    has_ctl, has_sh = has_parts(design)
    full = completed(design)                # the test inputs of the firmware's own generator
    out = {"numeric_type": man["numeric_type"], "steps": 0}
    if man["numeric_type"] == "fixed":
        b = man["fixed_point"]["back_to_back"]
        bu, bi = np.asarray(b["u_bound"], float), np.asarray(b["i_bound"], float)
    else:
        tv = man["test_vectors"]
        # float: the derived bound; double: twice it (firmware and numpy reference each within it);
        # both equal the host test's tolerance (the max covers manifests written before they were one)
        bu = np.maximum(np.asarray(tv["bound_u"], float), np.asarray(tv["tolerance_u"], float))
        bi = np.maximum(np.asarray(tv["bound_i"], float), np.asarray(tv["tolerance_i"], float))
    if has_ctl:
        cc = ref.ControllerCoefficients.from_design(design, "double")
        y = ref.controller_inputs(design, cc)
        ctl = fw.controller()
        law = ref.FirmwareController(_law_coefficients(design, cc, ctl))
        du = np.zeros(cc.sizes[2])
        for row in y:
            uc = np.array(ctl.step(row), dtype=float)
            du = np.maximum(du, np.abs(uc - law.step(row)))
        out.update({"steps": int(len(y)), "u_max_error": du.tolist(), "u_bound": bu.tolist(),
                    "u_ratio": float(np.max(du / bu))})
    if has_sh:
        sc = ref.ShuntCoefficients.from_design(full, "double")
        v = ref.shunt_inputs(sc, full)
        sh, slaw = fw.shunt(), sc.law()
        di = np.zeros(sc.n)
        events = dict(ref.shunt_schedule_events(sc, len(v)))   # a scheduled shunt: switched as the vectors
        for k, row in enumerate(v):
            if k in events and hasattr(sh, "set_operating_point"):
                lam, lv, T, tv = events[k]
                sh.set_operating_point(lam, T, lv, tv); slaw.set_operating_point(lam, T, lv, tv)
            ic = np.array(sh.step(row), dtype=float)
            di = np.maximum(di, np.abs(ic - slaw.step(row)))
        out.update({"steps": out["steps"] or int(len(v)), "i_max_error": di.tolist(), "i_bound": bi.tolist(),
                    "i_ratio": float(np.max(di / bi))})
    return out
