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
import tomllib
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


def case_of(design: dict):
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


def basis_spec(design: dict, labels_first: bool = False):
    """The basis design.json records: ``model.basis_indices``, else the mode labels if unique,
    else None (the case's own rule). ``labels_first``: the labels when unique (a perturbed
    structure whose mode order may change), else the indices."""
    m = design["model"]
    labels = [tuple(int(v) for v in lab) for lab in m["modes"]]
    unique = [list(lab) for lab in labels] if len(set(labels)) == len(labels) else None
    if labels_first and unique is not None:
        return unique
    if m.get("basis_indices") is not None:
        return [int(i) for i in m["basis_indices"]]
    return unique


def reduced(case, design: dict) -> simulate.ReducedSetup:
    """The reduced setup on the basis design.json records, checked against ``model.omega_rad_s``.

    Older files with repeated mode labels and no ``basis_indices`` use the case's own basis
    rule (deterministic; it selects modes, it designs nothing).
    """
    setup = simulate.reduced_setup(case, spec=basis_spec(design))
    want = np.asarray(design["model"].get("omega_rad_s", setup.rom.omega), float)
    if want.shape != setup.rom.omega.shape or not np.allclose(setup.rom.omega, want, rtol=1e-9):
        raise DesignFileError("design.json model.omega_rad_s: the recorded basis does not match the "
                              "case's model (was the case text in design.json edited?)")
    return setup


def sensors_of(design: dict) -> list[Sensor]:
    """The active sensors design.json records (``active.observer.sensors``; none in a
    passive-only design, ``active: null``)."""
    if "active" in design and design["active"] is None:
        return []
    try:
        raw = design["active"]["observer"]["sensors"]
    except KeyError:
        raise DesignFileError("design.json active.observer.sensors: missing") from None
    return [Sensor(s["name"], s["kind"], s.get("x"), s.get("y"), s.get("patch"), float(s.get("sigma", 0.0)))
            for s in raw]


def case_dict(design: dict) -> dict:
    """The case of design.json as a TOML-like dict with the design's own patch elements and no
    ``[placement]`` table: the same case as :func:`case_of` (up to the order of a patch's
    elements), in the form a campaign perturbs (materials, ply angles)."""
    d = tomllib.loads(design["case"]["toml"])
    d.pop("placement", None)
    by_name = {p["name"]: p for p in design.get("patches", [])}
    for p in d.get("patch", []):
        if p.get("name") not in by_name or not by_name[p["name"]].get("elements"):
            raise DesignFileError(f"design.json patches: no elements for the case's patch {p.get('name')!r}")
        p.pop("x", None), p.pop("y", None)
        p["elements"] = [[int(v) for v in e] for e in by_name[p["name"]]["elements"]]
    return d


def loop_data(design: dict) -> tuple[list, float, float, list]:
    """(sensors, Ts, Ts_shunt, shunts) of design.json: the active sensors, the controller and
    synthetic-inductor periods (s) and the ideal ``(R_ohm, L_henry)`` per patch. A passive-only
    design has no controller: ``Ts`` is then the verification's plant step (``scenario.dt_s``)."""
    sens = sensors_of(design)
    try:
        Ts = (float(design["active"]["sample_period_s"]) if design["active"] is not None
              else float((design.get("scenario") or {}).get("dt_s") or design["shunts"][0]["sample_period_s"]))
        shunts = [(float(s["R_ohm"]), float(s["L_henry"])) for s in design["shunts"]]
        Tsh = float(design["shunts"][0].get("sample_period_s", Ts)) if design["shunts"] else Ts
    except KeyError as e:
        raise DesignFileError(f"design.json: missing {e.args[0]!r} (active.sample_period_s, "
                              "shunts[].R_ohm / L_henry)") from None
    return sens, Ts, Tsh, shunts


_SETUPS: dict = {}
"""Reduced setups already built in this process, by the design.json parts they depend on."""


def _setup_key(design: dict) -> str:
    import hashlib
    import json
    parts = {"toml": design["case"]["toml"], "source": design["case"]["source"],
             "patches": [(p["name"], p["elements"]) for p in design.get("patches", [])],
             "model": design["model"]}
    return hashlib.sha256(json.dumps(parts, sort_keys=True, default=str).encode()).hexdigest()


def load(design: dict) -> DesignPlant:
    """The plant, sensors, shunts and scenario of ``design`` (a loaded design.json).

    The reduced setup (model, modes, basis: seconds for the paper cases) is built once per
    process for the same case text, patch elements and ``model`` section.
    """
    case = case_of(design)
    key = _setup_key(design)
    if key not in _SETUPS:
        _SETUPS.clear()                              # one at a time: a setup holds the FE model
        _SETUPS[key] = reduced(case, design)
    setup = _SETUPS[key]
    sens, Ts, Tsh, shunts = loop_data(design)
    add_sensor_rows(setup.rom, setup.model, [(s.x, s.y) for s in sens if s.x is not None])
    ver = design.get("scenario") or design.get("verification") or {}
    if "t_on_s" in ver and "t_end_s" in ver:
        t_on, t_end = float(ver["t_on_s"]), float(ver["t_end_s"])
    else:
        sc = suppression.scenario(setup, Ts)
        t_on, t_end = sc.t_on, sc.t_end
    return DesignPlant(case, setup, sens, Ts, Tsh, shunts, t_on, t_end)
