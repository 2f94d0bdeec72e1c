"""The one classifier of a response: ``decay`` | ``lco`` | ``divergent`` from its trend.

Every command that states what a response does (``simulate``, SIL, the design's own
verification, the envelope, the campaigns, the map) calls :func:`classify`, so a point cannot
be "decay" in one table and "lco" in another.

The verdict comes from the trend, not from a floor on the amplitude:

* the oscillation is taken about the mean of the final half (a heated panel oscillates about
  its static deflection); its per-cycle amplitudes (half peak-to-peak between upward
  crossings) are fitted, over the *last stretch* (the last half of the cycles, at least
  :data:`MIN_CYCLES`), by ``log a_k = c + g k``: ``growth_per_cycle = exp(g)``;
* ``decay``: the fit says shrinking, by more than :data:`GROWTH_TOL` per cycle beyond twice its
  standard error; the fit explains the amplitudes (the fitted fall over the stretch,
  ``|g| (n - 1)`` nats, is at least :data:`TREND_OVER_SCATTER` = 3 times the RMS scatter of
  ``log a_k`` about the fit, so R^2 >= 0.43; a damped sine has scatter ~0, a two-mode decay a
  beat far below its fall); it still falls at the end (the fit of the stretch's last
  quarter, at least :data:`MIN_CYCLES` cycles, is not shallower than ``g / 3`` beyond twice its
  standard error: a sustained irregular motion whose window happens to fit a slope, e.g.
  cross-well cycles and then a run of in-well ones, is level or rising there); and it is not
  slowing down onto a limit cycle (:func:`_settling`: the second half shrinking less than
  half as fast as the first, towards an extrapolated non-zero amplitude); or the oscillation
  is at round-off (:data:`ROUNDOFF_W_OVER_H`) and not growing;
* ``lco``: anything sustained: steady within the tolerance, irregular (a fitted fall smaller
  than :data:`TREND_OVER_SCATTER` x the scatter, or level at the end: a chaotic or quasi-periodic oscillation, e.g.
  a buckled panel hopping between its wells, whose cycle amplitudes jump between the
  cross-well and the in-well size and can happen to fit a shallow negative slope; the note
  says "irregular"), or growing but inside plate theory
  (``growing`` is then true: the oscillation is heading for a limit cycle that von Karman
  stiffening bounds, or for divergence);
* ``divergent``: non-finite, beyond :data:`DIVERGENCE_W_OVER_H`, or a run that stopped on a
  solver failure.

Where the response is tiny (below :data:`TINY_W_OVER_H`, a linear regime that round-off can
blur) and the caller knows the linear spectral radius of the loop (``linear_radius``, per
sample), that radius decides: below 1 ``decay``, else ``lco`` (growing). A longer run of the
same response gives the same verdict: the fit reads a rate, which a longer run only sharpens.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .errors import AnalysisFailedError

DIVERGENCE_W_OVER_H = 20.0
"""|w/h| beyond which a response is declared divergent (far outside plate theory)."""
MIN_CYCLES = 6
"""Fewest cycles in the last stretch for a fitted trend."""
GROWTH_TOL = 1e-3
"""|growth per cycle - 1| within which an oscillation is steady (0.1 % per cycle)."""
ROUNDOFF_W_OVER_H = 1e-12
"""An oscillation (w/h) at this level is round-off of a response that has decayed."""
TINY_W_OVER_H = 1e-6
"""Below this oscillation (w/h) the linear spectral radius, where known, decides."""
TREND_OVER_SCATTER = 3.0
"""A fitted decay must fall, over the stretch, by this many times the RMS scatter of log a_k about it."""
STATES = ("decay", "lco", "divergent")


class ResponseBug(AnalysisFailedError):
    """A verdict that disagrees with its own amplitude or growth (a bug, never a result)."""

    label = "internal error: "


@dataclass
class Verdict:
    """What a response does: state, its fitted growth and the measures of the last stretch."""

    state: str
    growth_per_cycle: float | None
    amplitude_w_over_h: float        # half peak-to-peak of the last cycle (w/h), about the mean
    start_amplitude_w_over_h: float  # the same at the start of the last stretch
    frequency_hz: float | None
    cycles: int                      # cycles in the fitted stretch
    mean_w_over_h: float
    peak_w_over_h: float             # max |w/h| over the last stretch
    max_amplitude_w_over_h: float = 0.0   # the largest cycle amplitude of the whole record
    growing: bool = False
    scatter: float = 0.0             # RMS of log a_k about the fit over the stretch (nats)
    method: str = "trend"            # "trend" | "linear" | "round-off" | "divergent" | "too short"
    notes: list = field(default_factory=list)

    def to_json(self) -> dict:
        return {"state": self.state, "growth_per_cycle": self.growth_per_cycle, "growing": self.growing,
                "method": self.method, "cycles": self.cycles}


def _divergent(y, note: str) -> Verdict:
    finite = np.abs(y[np.isfinite(y)]) if len(y) else np.zeros(1)
    peak = float(np.max(finite)) if len(finite) else float("inf")
    return Verdict("divergent", None, peak, peak, None, 0, 0.0, peak, peak, method="divergent", notes=[note])


def _cycles(t, z):
    """Upward crossings (indices), per-cycle amplitudes and the frequency (Hz) of ``z``."""
    up = np.flatnonzero((z[:-1] < 0) & (z[1:] >= 0))
    if len(up) < 2:
        return up, np.zeros(0), None
    amps = np.array([(z[a:b + 1].max() - z[a:b + 1].min()) / 2 for a, b in zip(up[:-1], up[1:])])
    tc = t[up] - z[up] * (t[up + 1] - t[up]) / (z[up + 1] - z[up])
    return up, amps, float((len(tc) - 1) / (tc[-1] - tc[0]))


def _fit(a: np.ndarray) -> tuple[float, float]:
    """Least-squares slope of log a against the cycle index, and its standard error."""
    g, se, _ = _fit_scatter(a)
    return g, se


def _fit_scatter(a: np.ndarray) -> tuple[float, float, float]:
    """:func:`_fit`'s slope and standard error, and the RMS residual of log a about the fit."""
    k = np.arange(len(a), dtype=float)
    la = np.log(np.maximum(a, 1e-300))
    kc = k - k.mean()
    sxx = float(np.sum(kc * kc))
    g = float(np.sum(kc * (la - la.mean())) / sxx)
    res = la - la.mean() - g * kc
    ss = float(np.sum(res * res))
    se = float(np.sqrt(ss / max(len(a) - 2, 1) / sxx))
    return g, se, float(np.sqrt(ss / len(a)))


def classify(t, y, diverged: str | None = None, linear_radius: float | None = None) -> Verdict:
    """The verdict on the response ``y`` (w/h at one point) sampled at times ``t`` (s).

    ``diverged``: why the run stopped early, if it did; ``linear_radius``: the spectral radius
    (per sample) of the linear loop the response belongs to, used where the response is tiny.
    """
    t, y = np.asarray(t, float), np.asarray(y, float)
    if diverged:
        return _divergent(y, diverged)
    if len(y) == 0 or not np.all(np.isfinite(y)) or np.max(np.abs(y)) > DIVERGENCE_W_OVER_H:
        return _divergent(y, f"|w/h| beyond {DIVERGENCE_W_OVER_H:g} or not finite")
    mean = float(np.mean(y[len(y) // 2:]))
    z = y - mean
    up, amps, freq = _cycles(t, z)
    if len(amps) < 2 * MIN_CYCLES:
        return _short(t, y, z, mean, freq, linear_radius)
    stretch = amps[-max(MIN_CYCLES, len(amps) // 2):]
    n = len(stretch)
    g, se, scatter = _fit_scatter(stretch)
    start = up[len(up) - 1 - n]
    v = Verdict("lco", float(np.exp(g)), float(stretch[-1]), float(stretch[0]), freq, n, mean,
                float(np.max(np.abs(y[start:]))), float(np.max(amps)), scatter=scatter)
    tiny = float(np.max(stretch)) < TINY_W_OVER_H
    if tiny and linear_radius is not None:
        v.method = "linear"
        v.state = "decay" if linear_radius < 1.0 else "lco"
        v.growing = linear_radius >= 1.0
        v.notes.append(f"tiny response ({v.amplitude_w_over_h:.3g} h): the linear spectral radius "
                       f"{linear_radius:.6g} decides")
    elif g > GROWTH_TOL and g > 2.0 * se:
        v.growing = True
        v.notes.append(f"growing by {100 * (np.exp(g) - 1):.3g} % per cycle")
    elif stretch[-1] < ROUNDOFF_W_OVER_H:
        v.state, v.method = "decay", "round-off"
    elif g < -GROWTH_TOL and g + 2.0 * se < 0.0:
        if not explained(g, n, scatter) or not still_falling(stretch, g):
            v.notes.append(f"irregular: a fitted fall of {-g * (n - 1):.3g} nats over {n} cycles against a scatter "
                           f"of {scatter:.3g} nats, or level at its end (chaotic or quasi-periodic), not a decay")
        elif _settling(stretch):
            v.notes.append("settling onto a limit cycle (the decay slows down towards a non-zero amplitude)")
        else:
            v.state = "decay"
    return v


def explained(g: float, n: int, scatter: float) -> bool:
    """Whether a fitted slope ``g`` (nats per cycle) over ``n`` cycles explains amplitudes that
    scatter by ``scatter`` (RMS nats) about it: the fall ``|g| (n - 1)`` is at least
    :data:`TREND_OVER_SCATTER` times the scatter."""
    return abs(g) * (n - 1) >= TREND_OVER_SCATTER * scatter


def still_falling(a: np.ndarray, g: float) -> bool:
    """Whether amplitudes ``a`` fitted by the slope ``g`` (nats per cycle, negative) still fall
    at their end: the slope of the last quarter (at least :data:`MIN_CYCLES` cycles) is not
    shallower than ``g / 3`` beyond twice its standard error."""
    gq, se = _fit(a[-max(len(a) // 4, MIN_CYCLES):])
    return gq - 2.0 * se <= g / 3.0


def _settling(a: np.ndarray) -> bool:
    """Whether shrinking amplitudes ``a`` approach a non-zero limit (a limit cycle) rather than
    zero: the decay slows down (the second half shrinks less than half as fast as the first) and
    Aitken's extrapolation of the thirds' geometric means puts the limit above 0.9 of the last
    (a limit cycle approached exponentially gives about 0.96, a sum of decays at two rates less)."""
    h = len(a) // 2
    if not _fit(a[h:])[0] > 0.5 * _fit(a[:h])[0]:
        return False
    a1, a2, a3 = (float(np.exp(np.mean(np.log(np.maximum(p, 1e-300))))) for p in np.array_split(a, 3))
    d1, d2 = a2 - a1, a3 - a2
    if d2 - d1 <= 0.0:
        return False
    return a3 - d2 * d2 / (d2 - d1) > 0.9 * a3


def _short(t, y, z, mean, freq, linear_radius) -> Verdict:
    """Too few cycles for a fit: the envelope of the last quarter against the quarter before."""
    n = len(z) // 4
    if n < 2:
        amp = float(np.ptp(z) / 2) if len(z) else 0.0
        return Verdict("decay" if amp < ROUNDOFF_W_OVER_H else "lco", None, amp, amp, freq, 0, mean,
                       float(np.max(np.abs(y))) if len(y) else 0.0, amp, method="too short",
                       notes=["too few samples to decide"])
    a1, a0 = float(np.ptp(z[-n:]) / 2), float(np.ptp(z[-2 * n:-n]) / 2)
    v = Verdict("lco", None, a1, a0, freq, 0, mean, float(np.max(np.abs(y[-2 * n:]))), float(np.ptp(z) / 2),
                method="too short",
                notes=["fewer than %d cycles: the last quarter against the one before" % (2 * MIN_CYCLES)])
    if max(a0, a1) < TINY_W_OVER_H and linear_radius is not None:
        v.method, v.state, v.growing = "linear", ("decay" if linear_radius < 1.0 else "lco"), linear_radius >= 1.0
    elif a1 < ROUNDOFF_W_OVER_H or a1 < (1.0 - 10 * GROWTH_TOL) * a0:
        v.state = "decay"
    elif a1 > (1.0 + 10 * GROWTH_TOL) * a0:
        v.growing = True
    return v


def check(verdict: Verdict, amplitude_w_over_h: float | None = None, where: str = "response") -> Verdict:
    """Refuse (:class:`ResponseBug`) a verdict that disagrees with its amplitude or growth: a
    ``decay`` whose fitted growth says growing or whose last cycle is above every cycle before,
    a trend ``decay`` whose fit does not explain its amplitudes (:func:`explained`),
    a state outside :data:`STATES`, or a reported amplitude (``amplitude_w_over_h``, e.g. of the
    last ten cycles) above every cycle of the record while the verdict says decay."""
    s = verdict.state
    if s not in STATES:
        raise ResponseBug(f"{where}: state {s!r} is not one of {STATES}")
    if s == "decay" and verdict.method == "too short" and amplitude_w_over_h is not None and amplitude_w_over_h > (
            verdict.max_amplitude_w_over_h * (1 + 1e-6) + ROUNDOFF_W_OVER_H):
        # a record of a few cycles, shorter than the window of the reported amplitude: it cannot
        # show a decay the amplitude contradicts (not a bug of the response: too short to judge)
        verdict.state = "lco"
        verdict.notes.append(f"too short to judge: the reported amplitude {amplitude_w_over_h:.4g} w/h is above "
                             f"every cycle of the {verdict.cycles}-cycle record; not a decay")
        return verdict
    if s == "decay" and verdict.method not in ("linear", "round-off"):
        grew = verdict.growth_per_cycle is not None and verdict.growth_per_cycle > 1.0
        if verdict.method == "trend" and verdict.growth_per_cycle is not None and not explained(
                float(np.log(verdict.growth_per_cycle)), verdict.cycles, verdict.scatter):
            raise ResponseBug(f"{where}: 'decay' from a fit that does not explain its amplitudes (growth "
                              f"{verdict.growth_per_cycle:.6g} per cycle over {verdict.cycles} cycles, scatter "
                              f"{verdict.scatter:.3g} nats)")
        if grew or verdict.amplitude_w_over_h > verdict.max_amplitude_w_over_h * (1 + 1e-9) + ROUNDOFF_W_OVER_H:
            raise ResponseBug(f"{where}: 'decay' but the oscillation grew ({verdict.start_amplitude_w_over_h:.4g} -> "
                              f"{verdict.amplitude_w_over_h:.4g} w/h, growth {verdict.growth_per_cycle})")
        if amplitude_w_over_h is not None and amplitude_w_over_h > (
                verdict.max_amplitude_w_over_h * (1 + 1e-6) + ROUNDOFF_W_OVER_H):
            raise ResponseBug(f"{where}: 'decay' with an amplitude of {amplitude_w_over_h:.4g} w/h, above every "
                              f"cycle it decayed through ({verdict.max_amplitude_w_over_h:.4g})")
    return verdict
