"""Signal ranges of a design's firmware: what the fixed-point formats are chosen from.

Every internal signal of the active law (readings ``y``, offset-free readings ``d``,
innovation ``r``, corrected estimate ``xh``, command ``u``, predicted state ``xp``) and of
the synthetic inductors (voltage ``v``, current ``i``, TDF-II states ``z1``, ``z2``) is
recorded, entry by entry, as its largest magnitude over

* the SIL scenarios (:func:`harness.sil.run_scenarios`: the plain active loop, the one with
  noise, 12-bit ADC and delay, the half-range actuator, the synthetic-inductor loop), run with
  the double Python reference of the firmware (the law the fixed-point code approximates), and
* the firmware's own test-vector sequences (:mod:`codegen.reference`), whose saturating burst
  drives the estimator harder than the closed loop does.

:func:`signal_ranges` returns the JSON-ready record (``signal_ranges.json`` of a fixed-point
firmware folder); :mod:`codegen.fixed_point` turns it into formats with its headroom.
"""
from __future__ import annotations

import json

import numpy as np

from flutterquell.codegen import reference as ref
from flutterquell.codegen.ranges import (CONTROLLER_SIGNALS, SCHEMA, SHUNT_SIGNALS, RecordingController,
                                        RecordingShunt, check_ranges)

def _merge(into: dict, peaks: dict, source: str, sources: dict) -> None:
    for k, v in peaks.items():
        v = np.asarray(v, float)
        if k not in into:
            into[k] = v.copy()
            sources[k] = [source] * len(v)
            continue
        bigger = v > into[k]
        for idx in np.flatnonzero(bigger):
            sources[k][idx] = source
        into[k] = np.maximum(into[k], v)


def signal_ranges(design: dict, progress=None, include_sil: bool = True) -> dict:
    """Largest magnitude of every firmware signal over the SIL scenarios and the test vectors
    (``include_sil=False``: the test vectors only, for a design without a plant, e.g. a
    hand-made one; the SIL suite then has nothing to check the formats against)."""
    from flutterquell.codegen.parts import completed

    from . import sil
    full = completed(design)          # a one-law design: the stand-in of the missing law (test vectors only)
    coef = ref.ControllerCoefficients.from_design(full, "double")
    sc = ref.ShuntCoefficients.from_design(full, "double")
    ctl, sources = {}, {}
    shunt_peaks, shunt_sources = {}, {}

    rec = RecordingController(coef)
    made = []

    def shunt_factory(Ts):
        d = json.loads(json.dumps(design))
        for s in d["shunts"]:
            s["sample_period_s"] = Ts
        c = ref.ShuntCoefficients.from_design(d, "double")
        law = RecordingShunt(c.sos, c.i_max, c.v_range, c.fault_after)
        made.append(law)
        return law

    scen = []
    if include_sil:
        if not str(design.get("case", {}).get("toml") or "").strip():
            raise ValueError("design.json embeds no case (case.toml): the SIL scenarios cannot be run "
                             "to measure the signal ranges; pass a range file")
        scen = sil.run_scenarios(design, rec, shunt_factory, quick=False, progress=progress)
        _merge(ctl, rec.peak, "sil", sources)
        for law in made:
            _merge(shunt_peaks, law.peak, "sil", shunt_sources)

    rec_tv = RecordingController(coef)
    for row in ref.controller_inputs(full, coef):
        rec_tv.step(row)
    _merge(ctl, rec_tv.peak, "test_vectors", sources)
    for label, c in _schedule_laws(full, coef):
        rec_s = RecordingController(c)
        for row in ref.controller_inputs(full, c):
            rec_s.step(row)
        _merge(ctl, rec_s.peak, label, sources)
    sh_tv = RecordingShunt(sc.sos, sc.i_max, sc.v_range, sc.fault_after)
    for row in ref.shunt_inputs(sc, full):
        sh_tv.step(row)
    _merge(shunt_peaks, sh_tv.peak, "test_vectors", shunt_sources)

    return {
        "schema": SCHEMA,
        "case": design["case"]["name"],
        "controller": {k: [float(x) for x in ctl[k]] for k in CONTROLLER_SIGNALS},
        "controller_source": {k: sources[k] for k in CONTROLLER_SIGNALS},
        "shunt": {k: [float(x) for x in shunt_peaks[k]] for k in SHUNT_SIGNALS},
        "shunt_source": {k: shunt_sources[k] for k in SHUNT_SIGNALS},
        "scenarios": [s.name for s in scen],
        "note": ("largest |signal| per entry over the SIL scenarios (double Python reference of the "
                 "firmware against the nonlinear plant) and the firmware's test-vector sequences"),
    }


def _schedule_laws(design: dict, coef) -> list:
    """(source label, coefficients) of a gain-scheduled design's laws whose test vectors also set the
    ranges: every grid point's and the test vectors' operating point's (:mod:`codegen.scheduled`)."""
    if design.get("schedule") is None:
        return []
    from flutterquell.codegen import scheduled
    S = scheduled.ScheduledCoefficients.from_design(design, "double", coef)
    lam, T = S.test_point()
    return [(f"test_vectors_grid_point_{k}", S.point(k)) for k in range(S.n_points)] + \
        [("test_vectors_test_point", S.at(lam, 1, T, 1)[0])]


__all__ = ["CONTROLLER_SIGNALS", "SCHEMA", "SHUNT_SIGNALS", "RecordingController", "RecordingShunt",
           "check_ranges", "signal_ranges"]
