"""The connected region of scheduled shunts and their off law, as the firmware runs them
(design.json ``passive.schedule``): the region's nodes, cell flags and hysteresis
(:class:`Region`, its switching rule) and the off law's biquad (:func:`off_coefficients`).
numpy only: codegen reads these without the design's FE modules (:mod:`design.shunt_schedule`
designs the region)."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

HYSTERESIS = 0.1
"""Half-width of the switching band, as a fraction of a cell on each axis."""


def off_coefficients(Cs: float, Ts: float) -> tuple:
    """Biquad (b0, b1, b2, a1, a2), a0 = 1, of the off law I/V = -g (2 - z^-1) / (1 - z^-1), g = C_s / Ts."""
    g = float(Cs) / float(Ts)
    return (-2.0 * g, g, 0.0, -1.0, 0.0)


@dataclass
class Region:
    """The connected region on a lambda x T grid: node coordinates, cell flags, hysteresis."""

    lam: np.ndarray        # (N,) lambda nodes, increasing
    T: np.ndarray          # (M,) temperature nodes (K), increasing
    cell_on: np.ndarray    # (M - 1, N - 1) bool, [T cell][lambda cell]
    h_lam: float
    h_T: float

    @classmethod
    def from_nodes(cls, lam, T, node_on, hysteresis: float = HYSTERESIS) -> "Region":
        lam = np.asarray(lam, float); T = np.asarray(T, float)
        on = np.asarray(node_on, bool).reshape(len(T), len(lam))
        cells = on[:-1, :-1] & on[1:, :-1] & on[:-1, 1:] & on[1:, 1:]
        return cls(lam, T, cells, hysteresis * float(lam[1] - lam[0]),
                   hysteresis * float(T[1] - T[0]) if len(T) > 1 else 0.0)

    @classmethod
    def from_json(cls, d: dict) -> "Region":
        return cls(np.asarray(d["lambda"], float), np.asarray(d["temperature"], float),
                   np.asarray(d["cell_on"], bool), float(d["hysteresis_lambda"]), float(d["hysteresis_temperature"]))

    @property
    def everywhere(self) -> bool:
        return bool(np.all(self.cell_on))

    def _in_on_cell(self, lam: float, T: float) -> bool:
        if not (self.lam[0] <= lam <= self.lam[-1] and self.T[0] <= T <= self.T[-1]):
            return False
        i = min(int(np.searchsorted(self.lam, lam, side="right")) - 1, len(self.lam) - 2)
        j = min(int(np.searchsorted(self.T, T, side="right")) - 1, len(self.T) - 2)
        return bool(self.cell_on[j, i])

    def corners(self, lam, T) -> int:
        """How many of the four points (lam +- h_lam, T +- h_T), each clamped to the box, lie in an
        on-cell (0..4); 0 when (lam, T) is outside the box. Arithmetic in the type of the arrays
        (the firmware's: float64, float32 or integer codes)."""
        if not (self.lam[0] <= lam <= self.lam[-1] and self.T[0] <= T <= self.T[-1]):
            return 0
        lo_l, hi_l, lo_t, hi_t = self.lam[0], self.lam[-1], self.T[0], self.T[-1]
        lams = [min(max(lam - self.h_lam, lo_l), hi_l), min(max(lam + self.h_lam, lo_l), hi_l)]
        temps = [min(max(T - self.h_T, lo_t), hi_t), min(max(T + self.h_T, lo_t), hi_t)]
        return sum(self._in_on_cell(x, t) for x in lams for t in temps)

    def next_connected(self, connected: bool, lam: float, lam_valid: bool, T: float, T_valid: bool) -> bool:
        """The connection after reading (lam, T): enter with 4 corners in, leave with 0;
        invalid readings: connected only when every cell is on."""
        if not (lam_valid and T_valid and np.isfinite(lam) and np.isfinite(T)):
            return self.everywhere
        n = self.corners(lam, T)
        return n > 0 if connected else n == 4

    def record(self) -> dict:
        return {"lambda": self.lam.tolist(), "temperature": self.T.tolist(),
                "cell_on": self.cell_on.astype(bool).tolist(),
                "hysteresis_lambda": self.h_lam, "hysteresis_temperature": self.h_T}
