"""The template fields of a scheduled shunt firmware (design.json ``passive.schedule``,
:mod:`design.shunt_schedule`): the off biquads, the region's nodes, cell flags and hysteresis,
the test runner's scheduling events and the manifest entry. A shunt connected everywhere gets
:data:`NO_SHUNT_SCHEDULE` (nothing printed)."""
from __future__ import annotations

import json

import numpy as np

from . import reference as ref

NO_SHUNT_SCHEDULE = {"shunt_scheduled": False, "sched_sh_off": (), "sched_sh_lam": (), "sched_sh_t": (),
                     "sched_sh_cells": (), "sched_sh_h": "0", "sched_sh_n_lam": 0, "sched_sh_n_t": 0,
                     "sched_sh_box": "", "sched_sh_invalid": "", "sched_sh_invalid_value": "0u",
                     "sched_sh_events": (), "shunt_schedule_json": "null"}


def _lines(values, lit, per_line: int = 6) -> tuple:
    vals = [lit(float(x)) for x in values]
    rows = [", ".join(vals[i:i + per_line]) for i in range(0, len(vals), per_line)]
    return tuple("    " + r + ("," if k + 1 < len(rows) else "") for k, r in enumerate(rows))


def shunt_schedule_fields(sc: ref.ShuntCoefficients, lit, event_lit=None) -> dict:
    """The fields of ``sc`` (its ``region`` and ``sos_off`` as stored); ``event_lit`` writes the
    test runner's scheduling inputs (default ``lit``)."""
    r = sc.region
    if r is None:
        return dict(NO_SHUNT_SCHEDULE)
    event_lit = event_lit or lit
    off = tuple("    { " + ", ".join(lit(float(x)) for x in row) + " }" + ("," if j + 1 < len(sc.sos_off) else "")
                for j, row in enumerate(sc.sos_off))
    nc = len(r.cell_on)
    cells = tuple("    { " + ", ".join("1u" if c else "0u" for c in row) + " }" + ("," if j + 1 < nc else "")
                  for j, row in enumerate(r.cell_on))
    everywhere = r.everywhere
    events = tuple({"step": f"{k}u", "lam": event_lit(float(lam)), "lam_valid": "1u" if lv else "0u",
                    "t": event_lit(float(t)), "t_valid": "1u" if tv else "0u"}
                   for k, (lam, lv, t, tv) in ref.shunt_schedule_events(sc, ref.N_STEPS))
    man = {"lambda": [float(x) for x in r.lam], "temperature": [float(x) for x in r.T],
           "cells_on": int(np.sum(r.cell_on)), "cells": int(r.cell_on.size),
           "hysteresis": [float(r.h_lam), float(r.h_T)], "invalid_input": "connected" if everywhere else "off",
           "status_off": "0x8000"}
    return {"shunt_scheduled": True, "sched_sh_off": off, "sched_sh_lam": _lines(r.lam, lit),
            "sched_sh_t": _lines(r.T, lit), "sched_sh_cells": cells,
            "sched_sh_h": f"{lit(float(r.h_lam))}, {lit(float(r.h_T))}",
            "sched_sh_n_lam": len(r.lam), "sched_sh_n_t": len(r.T),
            "sched_sh_box": (f"{float(r.lam[0]):.6g}..{float(r.lam[-1]):.6g}, "
                             f"T {float(r.T[0]):.6g}..{float(r.T[-1]):.6g} K"),
            "sched_sh_invalid": "connected (every cell is on)" if everywhere else "off",
            "sched_sh_invalid_value": "1u" if everywhere else "0u",
            "sched_sh_events": events, "shunt_schedule_json": json.dumps(man)}


def fixed_shunt_schedule_fields(sc: ref.ShuntCoefficients, S) -> dict:
    """The fields of the fixed-point firmware (:class:`codegen.fixed_point.FixedShunt` ``S``):
    the off law's integer rows and shifts, the nodes, hysteresis and test events as codes of
    the scheduling inputs' formats (``S.f_sched``), which the manifest records."""
    if S.region is None:
        return {**NO_SHUNT_SCHEDULE, "sched_sh_off_shift": ()}
    from .c_text import int_vector_lines
    from .fixed_point import to_fixed
    f_l, f_t = S.f_sched

    def code(x, f):
        return str(int(to_fixed(np.array([float(x)]), f)[0]))
    base = shunt_schedule_fields(sc, str, str)
    q, sh = S.table(off=True)
    n = len(q)
    r = S.region
    events = tuple({"step": f"{k}u", "lam": code(lam, f_l), "lam_valid": "1u" if lv else "0u",
                    "t": code(t, f_t), "t_valid": "1u" if tv else "0u"}
                   for k, (lam, lv, t, tv) in ref.shunt_schedule_events(sc, ref.N_STEPS))
    man = json.loads(base["shunt_schedule_json"])
    man["input_frac_bits"] = {"lambda": int(f_l), "temperature": int(f_t)}
    man["codes"] = {"lambda": [int(x) for x in r.lam], "temperature": [int(x) for x in r.T],
                    "hysteresis": [int(r.h_lam), int(r.h_T)]}
    return {**base,
            "sched_sh_off": tuple("    { " + ", ".join(str(int(x)) for x in row) + " }" + ("," if j + 1 < n else "")
                                  for j, row in enumerate(q)),
            "sched_sh_off_shift": tuple("    { " + ", ".join(f"{int(x)}u" for x in row) + " }"
                                        + ("," if j + 1 < n else "") for j, row in enumerate(sh)),
            "sched_sh_lam": tuple(int_vector_lines(r.lam)), "sched_sh_t": tuple(int_vector_lines(r.T)),
            "sched_sh_h": f"{int(r.h_lam)}, {int(r.h_T)}", "sched_sh_events": events,
            "shunt_schedule_json": json.dumps(man)}
