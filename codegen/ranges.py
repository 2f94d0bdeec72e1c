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


class RecordingController(ref.FirmwareController):
    """The double reference law (:class:`codegen.reference.FirmwareController`), keeping the
    largest magnitude of every internal signal of the corrected steps (and of the estimate and
    command on every step the law runs); a firmware object for :mod:`harness.loop`."""

    def __init__(self, coef: ref.ControllerCoefficients):
        nx, p, m = coef.sizes
        self.peak = {"y": np.zeros(p), "d": np.zeros(p), "r": np.zeros(p), "xh": np.zeros(nx),
                     "u": np.zeros(m), "xp": np.zeros(nx)}
        super().__init__(coef)

    @property
    def c(self):
        return self.coef

    def _keep(self, name, x):
        np.maximum(self.peak[name], np.abs(x), out=self.peak[name])

    def step(self, y) -> np.ndarray:
        xp = self.xp.copy()
        u = super().step(y)
        if self.word & ref.fp.FAULT_MASK:
            return u
        if self.corrected:
            yy = np.asarray(y, float)
            self._keep("y", yy)
            self._keep("d", yy - self.coef.y_offset)
            self._keep("r", self.r)
        for name, x in (("xh", self.xh), ("u", u), ("xp", xp), ("xp", self.xp)):
            self._keep(name, x)
        return u


class RecordingShunt(ref.ShuntLaw):
    """:class:`codegen.reference.ShuntLaw` keeping the largest |v|, |i|, |z1|, |z2| per shunt
    (valid channels only)."""

    def __init__(self, sos, i_max, v_range=None, fault_after: int = ref.fp.FAULT_AFTER_DEFAULT):
        super().__init__(sos, i_max, v_range, fault_after)
        n = len(self.b0)
        self.peak = {k: np.zeros(n) for k in SHUNT_SIGNALS}

    def step(self, v) -> np.ndarray:
        v = np.asarray(v, float)
        i = super().step(v)
        ok = ~fx_bits(self.channels.invalid, len(self.b0))
        for name, x in (("v", v), ("i", i), ("z1", self.z1), ("z2", self.z2)):
            np.maximum(self.peak[name], np.where(ok, np.abs(np.where(ok, x, 0.0)), 0.0), out=self.peak[name])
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


def fx_bits(mask: int, n: int) -> np.ndarray:
    """The ``n`` low bits of a validity mask as booleans (bit i: input i valid)."""
    return np.array([(int(mask) >> i) & 1 == 1 for i in range(n)], bool)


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
