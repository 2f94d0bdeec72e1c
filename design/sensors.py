"""Sensors of the active controller and their output equations ``y = C x + D u_prev``.

Kinds: ``"displacement"`` (m), ``"velocity"`` (m/s), ``"acceleration"`` (m/s^2) of w at a
point (x, y), and ``"patch"``: the charge (C) a short-circuited patch collects, the patch
used as a strain sensor (``Q = b_j . q``, the integral of the in-plane strain under it).
An accelerometer sees the input held over the last interval, hence the ``D u_prev`` term.
Noise ``sigma`` is the standard deviation of the sensor noise in the sensor's unit.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .case_sections import section
from .errors import BadInputError

KINDS = ("displacement", "velocity", "acceleration", "patch")


class SensorError(BadInputError):
    """A sensor specification is invalid (names the sensor and the reason)."""


@dataclass(frozen=True)
class Sensor:
    """One sensor: ``kind``, position ``x``, ``y`` (m) or the ``patch`` name, noise ``sigma``."""

    name: str
    kind: str
    x: float | None = None
    y: float | None = None
    patch: str | None = None
    sigma: float = 0.0
    range: float | None = None    # full scale, sensor unit: |reading| beyond it is invalid (firmware)

    def to_json(self) -> dict:
        return {"name": self.name, "kind": self.kind, "x": self.x, "y": self.y, "patch": self.patch,
                "sigma": self.sigma, "unit": UNITS[self.kind], "range": self.range}


UNITS = {"displacement": "m", "velocity": "m/s", "acceleration": "m/s^2", "patch": "C"}


def default_range(kind: str, h: float, omega1: float) -> float | None:
    """Full-scale range per sensor kind, from the panel: 10 h of displacement and the matching
    velocity (10 h omega_1) and acceleration (10 h omega_1^2); a patch's charge range is left to
    the firmware generator (1e4 noise sigmas, i.e. 10x the charge at 1 h of mode 1)."""
    return {"displacement": 10.0 * h, "velocity": 10.0 * h * omega1,
            "acceleration": 10.0 * h * omega1 ** 2}.get(kind)


def default_sensors(case, h: float, omega1: float) -> list[Sensor]:
    """Two displacement sensors: the response point (0.75a, 0.5b) and (0.3a, 0.4b).

    x = 0.3a sees every (m, 1) mode up to m = 6 and y = 0.4b every n up to 3, so the pair
    is off the nodal lines of the paper's basis. Noise 1e-3 h (1 um on a 1 mm panel).
    """
    a, b = case.panel.length, case.panel.width
    r = default_range("displacement", h, omega1)
    return [Sensor("w_response", "displacement", 0.75 * a, 0.5 * b, sigma=1e-3 * h, range=r),
            Sensor("w_aux", "displacement", 0.3 * a, 0.4 * b, sigma=1e-3 * h, range=r)]


def sensors_from_case(case, h: float, omega1: float) -> list[Sensor]:
    """``[[sensor]]`` entries of the case file, or :func:`default_sensors`.

    The entries are typed and checked when the case is read (kind, point inside the panel, patch
    named, unique names: :class:`design.case_sections.SensorEntry`)."""
    entries = section(case, "sensor")
    if entries is None:
        return default_sensors(case, h, omega1)
    out = []
    ref_sigma = {"displacement": 1e-3 * h, "velocity": 1e-3 * h * omega1,
                 "acceleration": 1e-3 * h * omega1**2, "patch": 0.0}
    for i, s in enumerate(entries):
        name = s.name or f"s{i + 1}"
        # a patch sensor's 0 is filled from the model by the observer (1e-3 of the LCO charge)
        sigma = float(ref_sigma[s.kind] if s.noise is None else s.noise)
        rng = default_range(s.kind, h, omega1) if s.range is None else float(s.range)
        if s.kind == "patch":
            out.append(Sensor(name, s.kind, patch=s.patch, sigma=sigma, range=rng))
        else:
            out.append(Sensor(name, s.kind, float(s.x), float(s.y), sigma=sigma, range=rng))
    return out


def output_matrices(sensors, rom, plant) -> tuple[np.ndarray, np.ndarray]:
    """``(C, D)`` of the sensors for the linear plant (``x = [q, q']``, input u)."""
    n = rom.n
    rows_C, rows_D = [], []
    for s in sensors:
        if s.kind == "patch":
            j = rom.patch_names.index(s.patch)
            r = rom.b[rom.patch_index[j]]
            rows_C.append(np.concatenate([r, np.zeros(n)])); rows_D.append(np.zeros(plant.B.shape[1]))
            continue
        r = rom.w_row(s.x, s.y)
        if s.kind == "displacement":
            rows_C.append(np.concatenate([r, np.zeros(n)])); rows_D.append(np.zeros(plant.B.shape[1]))
        elif s.kind == "velocity":
            rows_C.append(np.concatenate([np.zeros(n), r])); rows_D.append(np.zeros(plant.B.shape[1]))
        else:
            rows_C.append(r @ plant.A[n:, :]); rows_D.append(r @ plant.B[n:, :])
    return np.array(rows_C), np.array(rows_D)


def measure(sensors, rom, outputs_w, outputs_wd, outputs_wdd, Q_short) -> np.ndarray:
    """Sensor readings from plant outputs at the sensor points (same order as ``sensors``)."""
    y, k = [], 0
    for s in sensors:
        if s.kind == "patch":
            y.append(Q_short[rom.patch_names.index(s.patch)])
            continue
        y.append({"displacement": outputs_w, "velocity": outputs_wd, "acceleration": outputs_wdd}[s.kind][k])
        k += 1
    return np.array(y)
