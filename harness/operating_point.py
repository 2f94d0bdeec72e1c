"""The fixed design of a folder and its plant at other flight conditions (the harness never re-designs).

:func:`load_nominal` reads ``DIR/design.json`` once: the case it embeds, the reduced model on
the design's own basis, the firmware law's matrices, the sensors and the designed shunts —
the part shared with the SIL harness comes from :mod:`harness.plant.setup` (the case with the
design's patch elements, the recorded basis checked against ``model.omega_rad_s``, sensors,
shunts, periods); only the thermal load case and the λ/T variation are added here.
:func:`setup_at` gives the same reduced model at another dynamic pressure ``lambda`` and
temperature amplitude ``T`` (K) — only the flow and the thermal load change, the firmware
gains stay those of ``design.json``.

Temperature: the case's own distribution, or the paper's sine field when the case is
unheated (the reduced model is then built with the sine load case, at zero amplitude for
the nominal point).
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from flutterquell.design import design_file, linear, simulate, thermal
from flutterquell.design.case import case_from_dict
from flutterquell.design.modal import add_sensor_rows

from .plant import setup as plant_setup


class OperatingPointError(ValueError):
    """The design folder cannot be turned into a plant at a flight condition."""


@dataclass
class Nominal:
    """The design folder's fixed objects: design dict, case, reduced setup, sensors, shunts."""

    folder: Path
    design: dict
    case: object
    setup: simulate.ReducedSetup
    sensors: list
    shunts: list              # [(R_ohm, L_henry)] per patch
    Ts: float                 # active firmware period, s
    Tsh: float                # synthetic-inductor period, s
    distribution: str         # thermal distribution of the envelope ("uniform" | "sine")
    T_case: float             # the case's temperature amplitude, K
    T_buckling: float         # buckling amplitude of ``distribution``, K
    design_case: dict         # the case as a dict (:func:`case_dict`), for perturbed rebuilds

    @property
    def lam(self) -> float:
        return float(self.case.flow.lambda_)


def _thermal_case(case):
    """The case, with the paper's sine field (T0 = 0) when it is unheated."""
    if case.thermal.distribution != "none":
        return case
    th = dataclasses.replace(case.thermal, distribution="sine", T0=0.0, dT=None, ratio_to_critical=None)
    return dataclasses.replace(case, thermal=th)


sensors_of = plant_setup.sensors_of
case_dict = plant_setup.case_dict


def build_setup(d: dict, basis, source: str = "<design>") -> simulate.ReducedSetup:
    """Reduced setup of the case dict ``d`` on ``basis`` (indices or [m, n] labels,
    :func:`harness.plant.setup.basis_spec`), the sine field at zero amplitude if unheated."""
    return simulate.reduced_setup(_thermal_case(case_from_dict(d, source)), spec=basis)


def projected_setup(d: dict, phi: np.ndarray, source: str = "<design>") -> simulate.ReducedSetup:
    """Reduced setup of the case dict ``d`` (a perturbed structure) on the span of the fixed
    shapes ``phi`` (the design's nominal basis; :mod:`flutterquell.design.galerkin`), the sine
    field at zero amplitude if unheated; no eigensolve, no flutter boundary."""
    return simulate.projected_setup(_thermal_case(case_from_dict(d, source)), phi, boundaries=False)


def load_nominal(folder, design: dict | None = None) -> Nominal:
    """Read ``folder/design.json`` and rebuild its reduced model (same basis as the design)."""
    folder = Path(folder)
    if design is None:
        p = folder / "design.json"
        if not p.is_file():
            raise OperatingPointError(f"{folder}: no design.json (run flutterquell design CASE --out {folder})")
        design = design_file.read(p)
    try:                        # the shared part: the design's case, basis, sensors, shunts, periods
        cd = plant_setup.case_dict(design)
        sensors, Ts, Tsh, shunts = plant_setup.loop_data(design)
        setup = plant_setup.reduced(_thermal_case(case_from_dict(cd, design["case"]["source"])), design)
    except plant_setup.DesignFileError as e:
        raise OperatingPointError(f"{folder}: {e}") from None
    if setup.rom.labels != [list(m) for m in design["model"]["modes"]]:
        raise OperatingPointError(f"{folder}: the rebuilt reduced basis {setup.rom.labels} is not the design's "
                                  f"{design['model']['modes']}")
    add_sensor_rows(setup.rom, setup.model, [(s.x, s.y) for s in sensors if s.x is not None])
    dist = setup.distribution
    pre = thermal.prestress(setup.model, dist)
    T_buck = float(linear.critical_temperature(setup.model, pre.KG))
    return Nominal(folder, design, setup.case, setup, sensors, shunts, Ts, Tsh, dist, float(setup.dT), T_buck, cd)


def setup_at(setup: simulate.ReducedSetup, lam: float, T: float) -> simulate.ReducedSetup:
    """The same reduced model at flow ``lam`` and temperature amplitude ``T`` (K)."""
    case = setup.case
    flow = dataclasses.replace(case.flow, lambda_=float(lam))
    return dataclasses.replace(setup, case=dataclasses.replace(case, flow=flow), dT=float(T))


def grid(spec: str | None, default: tuple, key: str) -> np.ndarray:
    """``LO:HI:N`` (N >= 2, LO < HI) or the default ``(lo, hi, n)`` as an array."""
    if spec is None:
        lo, hi, n = default
    else:
        parts = str(spec).split(":")
        if len(parts) != 3:
            raise OperatingPointError(f"--{key}: expected LO:HI:N, got {spec!r}")
        try:
            lo, hi, n = float(parts[0]), float(parts[1]), int(parts[2])
        except ValueError:
            raise OperatingPointError(f"--{key}: expected numbers LO:HI:N (N an integer), got {spec!r}") from None
    if not (np.isfinite(lo) and np.isfinite(hi)):
        raise OperatingPointError(f"--{key}: LO and HI must be finite, got {lo!r}:{hi!r}")
    if n < 2:
        raise OperatingPointError(f"--{key}: N must be at least 2, got {n}")
    if lo >= hi:
        raise OperatingPointError(f"--{key}: LO ({lo:g}) must be below HI ({hi:g})")
    if lo < 0:
        raise OperatingPointError(f"--{key}: LO must be >= 0, got {lo:g}")
    return np.linspace(lo, hi, int(n))
