"""The plant a design was made for, rebuilt from what ``design.json`` records (never re-designed).

``design.json`` records the case text, the patch elements the design used (after a GA
placement, if the case asked for one), the reduced basis (``model.modes``), the active
sensors (``active.observer.sensors``), the shunts (``shunts[]``: R, L, sample period) and the
scenario times (``scenario.t_on_s`` / ``t_end_s``). The harness builds its plant from
those: the case is parsed only for the panel, material and flow data; patch placement, the
LQR/Kalman design and the shunt tuning are never run again, so an edited ``design.json`` (a
shunt's R, a sensor's noise) is what the harness verifies.

Older ``design.json`` files without ``scenario`` (or ``verification.t_on_s``) fall back to the case's
``[simulation]`` timing (:func:`flutterquell.design.suppression.scenario`, which reads the
case and designs nothing).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from flutterquell.design import simulate, suppression
from flutterquell.design.case import case_from_text
from flutterquell.design.modal import add_sensor_rows
from flutterquell.design.sensors import Sensor


class DesignFileError(ValueError):
    """design.json lacks what the harness needs to rebuild the plant (names the key)."""


@dataclass
class DesignPlant:
    """Everything the harness needs from a design: the case, the reduced setup and the loop data.

    ``sensors``: the active controller's sensors (design.json order); ``Ts``: controller
    period (s); ``Ts_shunt``: the synthetic inductors' period (s); ``shunts``: ideal
    ``(R_ohm, L_henry)`` per patch; ``t_on``, ``t_end``: the scenario (s).
    """

    case: object
    setup: simulate.ReducedSetup
    sensors: list
    Ts: float
    Ts_shunt: float
    shunts: list
    t_on: float
    t_end: float


def _case_with_design_patches(design: dict):
    """The embedded case with the patches at the elements design.json records, placement off."""
    case = case_from_text(design["case"]["toml"], source=design["case"]["source"])
    recorded = {p["name"]: p for p in design.get("patches", [])}
    dA = case.dx * case.dy
    patches = []
    for p in case.patches:
        if p.name not in recorded:
            raise DesignFileError(f"design.json patches: no entry for the case's patch {p.name!r}")
        ij = tuple(tuple(int(v) for v in e) for e in recorded[p.name]["elements"])
        patches.append(dataclasses.replace(p, elements=ij, x=None, y=None, area=len(ij) * dA))
    extra = {k: v for k, v in (case.extra or {}).items() if k != "placement"}
    return dataclasses.replace(case, patches=tuple(patches), extra=extra)


def _basis_spec(design: dict):
    """The basis design.json records: ``model.basis_indices``, else the labels if unique, else None."""
    m = design["model"]
    if m.get("basis_indices") is not None:
        return [int(i) for i in m["basis_indices"]]
    labels = [tuple(int(v) for v in lab) for lab in m["modes"]]
    return [list(lab) for lab in labels] if len(set(labels)) == len(labels) else None


def _reduced(case, design: dict) -> simulate.ReducedSetup:
    """The reduced setup on the basis design.json records, checked against ``model.omega_rad_s``.

    Older files with repeated mode labels and no ``basis_indices`` use the case's own basis
    rule (deterministic; it selects modes, it designs nothing).
    """
    setup = simulate.reduced_setup(case, spec=_basis_spec(design))
    want = np.asarray(design["model"].get("omega_rad_s", setup.rom.omega), float)
    if want.shape != setup.rom.omega.shape or not np.allclose(setup.rom.omega, want, rtol=1e-9):
        raise DesignFileError("design.json model.omega_rad_s: the recorded basis does not match the "
                              "case's model (was the case text in design.json edited?)")
    return setup


def sensors_of(design: dict) -> list[Sensor]:
    """The active sensors design.json records (``active.observer.sensors``)."""
    try:
        raw = design["active"]["observer"]["sensors"]
    except KeyError:
        raise DesignFileError("design.json active.observer.sensors: missing") from None
    return [Sensor(s["name"], s["kind"], s.get("x"), s.get("y"), s.get("patch"), float(s.get("sigma", 0.0)))
            for s in raw]


def load(design: dict) -> DesignPlant:
    """The plant, sensors, shunts and scenario of ``design`` (a loaded design.json)."""
    case = _case_with_design_patches(design)
    setup = _reduced(case, design)
    sens = sensors_of(design)
    add_sensor_rows(setup.rom, setup.model, [(s.x, s.y) for s in sens if s.x is not None])
    Ts = float(design["active"]["sample_period_s"])
    shunts = [(float(s["R_ohm"]), float(s["L_henry"])) for s in design["shunts"]]
    Tsh = float(design["shunts"][0].get("sample_period_s", Ts)) if design["shunts"] else Ts
    ver = design.get("scenario") or design.get("verification") or {}
    if "t_on_s" in ver and "t_end_s" in ver:
        t_on, t_end = float(ver["t_on_s"]), float(ver["t_end_s"])
    else:
        sc = suppression.scenario(setup, Ts)
        t_on, t_end = sc.t_on, sc.t_end
    return DesignPlant(case, setup, sens, Ts, Tsh, shunts, t_on, t_end)
