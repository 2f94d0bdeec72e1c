"""The signal-range file of fixed-point firmware (``signal_ranges.json``) and the
recording reference laws that measure it.

The harness measures the ranges (:func:`flutterquell.harness.scaling.signal_ranges`, by running
the SIL scenarios); code generation only reads them (:func:`check_ranges`). The recording laws
are the double reference of the firmware with a peak keeper on every internal signal, so the
same code serves the fixed-point test-vector bound here and the closed-loop measurement there.
"""
from __future__ import annotations

from typing import Annotated, Literal

import numpy as np
from pydantic import Field

from flutterquell.design.files import FileModel, validate

from . import reference as ref

SCHEMA = "flutterquell.signal_ranges/1"
CONTROLLER_SIGNALS = ("y", "d", "r", "xh", "u", "xp")
SHUNT_SIGNALS = ("v", "i", "z1", "z2")


class RecordingController:
    """The double reference law (as :class:`design.control_law.ActiveLaw`), keeping the
    largest magnitude of every internal signal; a firmware object for :mod:`harness.loop`."""

    def __init__(self, coef: ref.ControllerCoefficients):
        self.c = coef
        nx, p, m = coef.sizes
        self.peak = {"y": np.zeros(p), "d": np.zeros(p), "r": np.zeros(p), "xh": np.zeros(nx),
                     "u": np.zeros(m), "xp": np.zeros(nx)}
        self.reset()

    def reset(self) -> None:
        nx, p, m = self.c.sizes
        self.xp = np.zeros(nx)
        self.u = np.zeros(m)
        self.fault = False

    def _keep(self, name, x):
        np.maximum(self.peak[name], np.abs(x), out=self.peak[name])

    def step(self, y) -> np.ndarray:
        c = self.c
        y = np.asarray(y, float)
        if not np.all(np.isfinite(y)):
            self.fault = True
            self.xp[:] = 0.0
            self.u = np.zeros_like(self.u)
            return self.u.copy()
        d = y - c.y_offset
        r = d - c.C @ self.xp - c.D @ self.u
        xh = self.xp + c.M @ r
        u = np.clip(-c.K @ xh, -c.u_max, c.u_max)
        for name, x in (("y", y), ("d", d), ("r", r), ("xh", xh), ("u", u), ("xp", self.xp)):
            self._keep(name, x)
        self.xp = c.A @ xh + c.B @ u
        self._keep("xp", self.xp)
        self.u = u
        return u.copy()


class RecordingShunt(ref.ShuntLaw):
    """:class:`codegen.reference.ShuntLaw` keeping the largest |v|, |i|, |z1|, |z2| per shunt."""

    def __init__(self, sos, i_max):
        super().__init__(sos, i_max)
        n = len(self.b0)
        self.peak = {k: np.zeros(n) for k in SHUNT_SIGNALS}

    def step(self, v) -> np.ndarray:
        v = np.asarray(v, float)
        i = super().step(v)
        if np.all(np.isfinite(v)):
            for name, x in (("v", v), ("i", i), ("z1", self.z1), ("z2", self.z2)):
                np.maximum(self.peak[name], np.abs(x), out=self.peak[name])
        return i


NonNegVector = Annotated[list[Annotated[float, Field(ge=0)]], Field(min_length=1)]


class ControllerRanges(FileModel):
    """Largest |value| of each controller signal, per element."""

    y: NonNegVector
    d: NonNegVector
    r: NonNegVector
    xh: NonNegVector
    u: NonNegVector
    xp: NonNegVector


class ShuntRanges(FileModel):
    """Largest |value| of each shunt signal, per shunt."""

    v: NonNegVector
    i: NonNegVector
    z1: NonNegVector
    z2: NonNegVector


class SignalRanges(FileModel):
    """``signal_ranges.json``: written by :mod:`flutterquell.harness.scaling`, read here."""

    schema_: Literal["flutterquell.signal_ranges/1"] = Field(alias="schema")
    controller: ControllerRanges
    shunt: ShuntRanges


def check_ranges(ranges: dict, nx: int, p: int, m: int, ns: int) -> dict:
    """Validate a signal-range record (:class:`SignalRanges`) against the design's sizes;
    raise ValueError naming the field."""
    if not isinstance(ranges, dict) or ranges.get("schema") != SCHEMA:
        raise ValueError(f"signal ranges: schema {ranges.get('schema') if isinstance(ranges, dict) else None!r}, "
                         f"expected {SCHEMA!r}")
    rec = validate(SignalRanges, ranges, "signal ranges", error=ValueError)
    want = {"y": p, "d": p, "r": p, "xh": nx, "u": m, "xp": nx}
    for part, sizes in (("controller", want), ("shunt", {k: ns for k in SHUNT_SIGNALS})):
        for k, n in sizes.items():
            v = getattr(getattr(rec, part), k)
            if len(v) != n:
                raise ValueError(f"signal ranges: {part}.{k} has shape ({len(v)},), expected ({n},)")
    return ranges
