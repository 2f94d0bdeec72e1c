"""The closed loop: firmware (C through cffi, or its Python reference) against the nonlinear plant.

Multi-rate: the firmware runs at its fixed period ``Ts``; the plant is integrated with
``substeps`` Newmark steps per period; the command is held (zero-order hold) over the period.
The sensor path can add white noise, ADC quantisation (bits over a full scale, with clipping)
and a one-sample computational delay (the command computed from sample k is applied from
k+1 on instead of at once).

Firmware objects need ``reset()`` and ``step(inputs) -> outputs``:

* active: readings ``y`` (sensor units, order of ``design.json`` sensors) -> ``u = V/V_max``;
* shunt: patch voltages (V) -> currents driven into the patches (A).

Scenario: the panel runs uncontrolled (short circuit) until ``t_on`` so the limit cycle is
established, then the firmware is switched on until ``t_end``.

The plant (``plant=``, :data:`PLANTS`): the numpy reference by default here; the SIL python
engine (:mod:`harness.engine`, :mod:`harness.sil`) passes the compiled one, so that it does
the C loop's floating-point operations exactly.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from flutterquell.design import sensors as sensors_mod
from flutterquell.design.plant import ReducedPlant
from flutterquell.design.suppression import suppression_metrics


@dataclass
class SensorPath:
    """Noise (standard deviation per sensor, sensor units), ADC bits and full scale, delay."""

    noise: np.ndarray | None = None
    adc_bits: int | None = None
    full_scale: np.ndarray | None = None
    delay: int = 0
    seed: int = 0

    _rows: np.ndarray | None = field(default=None, init=False, repr=False, compare=False)
    _k: int = field(default=0, init=False, repr=False, compare=False)

    def __post_init__(self):
        if self.delay not in (0, 1):
            raise ValueError("delay must be 0 or 1 sample")
        self.restart()

    def noise_rows(self, n_rows: int) -> np.ndarray:
        """The noise stream of this path's seed, ``(n_rows, n_in)`` (sensor units): row k is added to
        the law's k-th sample after the switch-on. The one stream of both engines: the numpy loop
        reads it row by row (:meth:`sample`), the C loop gets it whole (:mod:`harness.plant.cloop`)."""
        sigma = np.atleast_1d(np.asarray(self.noise, float))
        z = np.random.default_rng(self.seed).standard_normal((int(n_rows), sigma.size))
        return z * sigma

    def restart(self) -> None:
        """Back to the stream's first row (each run starts there, as the C loop does)."""
        self._rows, self._k = None, 0

    def sample(self, y: np.ndarray) -> np.ndarray:
        y = np.asarray(y, float).copy()
        if self.noise is not None:
            if self._rows is None or self._k >= len(self._rows):
                self._rows = self.noise_rows(max(1024, 2 * self._k))     # a prefix of the same stream
            y = y + self._rows[self._k].reshape(y.shape)
            self._k += 1
        if self.adc_bits:
            fs = np.asarray(self.full_scale, float)
            lsb = 2.0 * fs / 2 ** self.adc_bits
            y = np.clip(np.round(y / lsb) * lsb, -fs, fs - lsb)
        return y


@dataclass
class LoopResult:
    """Time histories (firmware rate) and the suppression metrics."""

    mode: str
    t: np.ndarray
    w_over_h: np.ndarray
    command: np.ndarray
    t_on: float
    metrics: dict
    plant_time_s: float = 0.0
    firmware_time_s: float = 0.0
    schedule_status: int | None = None
    """A gain-scheduled law's scheduling status bits at the end of the run (None: fixed gain)."""


def schedule_status(law) -> int | None:
    """The scheduling status bits of a gain-scheduled firmware (:class:`harness.build.Controller`,
    through wrappers that keep it as ``.fw``); None for a fixed-gain law."""
    while not hasattr(law, "scheduled") and hasattr(law, "fw"):
        law = law.fw
    return int(law.schedule_status) if getattr(law, "scheduled", False) else None


PLANTS = ("c", "numpy")
"""The plant the numpy loop steps: ``"c"`` the compiled kernel (:class:`harness.plant.cplant.CPlant`, the
C loop's own plant, so both engines do the same floating-point operations), ``"numpy"`` the
reference :class:`flutterquell.design.plant.ReducedPlant` (BLAS and LAPACK: equal to round-off,
not bit for bit; see docs/explanation/sil-engine-agreement.md)."""


def _plant(setup, dt, electrical="short", sensors=None, shunts=None, plant="numpy"):
    """A plant of the setup's flow and temperature at step ``dt`` (s), ``plant`` one of :data:`PLANTS`."""
    if plant not in PLANTS:
        raise ValueError(f"plant: must be one of {PLANTS}, got {plant!r}")
    rom, case = setup.rom, setup.case
    if plant == "c":
        from .plant.cplant import CPlant
        cls = CPlant
    else:
        cls = ReducedPlant
    return cls(rom, case.flow.lambda_, case.flow.mu_over_mach, dT=setup.dT, dt=dt, electrical=electrical,
               shunts=shunts, sensors=sensors)


def _zero_voltage_charge(P, setup) -> np.ndarray:
    """Q_mech (C) per patch at the plant's modal coordinates, computed by the plant's own code."""
    if hasattr(P, "mechanical_charge"):
        return P.mechanical_charge()
    return setup.rom.mechanical_charge(P.state.x[:setup.rom.n], setup.dT)


def run_active(setup, sensors, firmware, Ts: float, t_on: float, t_end: float, substeps: int = 1,
               path: SensorPath | None = None, clock=None, plant: str = "numpy",
               schedule: tuple | None = None) -> LoopResult:
    """Active loop: plant driven by the patch voltages ``u V_max`` the firmware commands
    (``plant``: one of :data:`PLANTS`).

    ``schedule``: the scheduling inputs ``(lambda, T)`` a gain-scheduled law reads (NaN: flagged
    invalid); None: the setup's operating point."""
    import time
    clock = clock or time.perf_counter
    rom = setup.rom
    path = path or SensorPath()
    path.restart()
    pts = [(s.x, s.y) for s in sensors if s.x is not None]
    resp = (0.75 * rom.a, 0.5 * rom.b_width)
    P = _plant(setup, Ts / substeps, "voltage", [resp] + pts, plant=plant)
    if hasattr(firmware, "set_operating_point"):      # a gain-scheduled law: its scheduling inputs
        reading = (setup.case.flow.lambda_, setup.dT) if schedule is None else schedule
        firmware.set_operating_point(float(reading[0]), float(reading[1]))
    firmware.reset()
    u = np.zeros(rom.n_patches); pending = u.copy()
    t, w, cmd = [], [], []
    out = P.outputs()
    tp = tf = 0.0
    n = int(round(t_end / Ts))
    k_on = int(round(t_on / Ts))
    for k in range(n):
        if k >= k_on:
            Qs = _zero_voltage_charge(P, setup)
            y = path.sample(sensors_mod.measure(sensors, rom, out.w[1:], out.wd[1:], out.wdd[1:], Qs))
            c0 = clock()
            new = np.array(firmware.step(y), dtype=float)     # a copy: C views are reused
            tf += clock() - c0
            if path.delay:
                u, pending = pending, new
            else:
                u = new
        c0 = clock()
        for _ in range(substeps):
            out = P.step(u * rom.V_max)
        tp += clock() - c0
        t.append(out.t); w.append(out.w[0] / rom.h); cmd.append(u.copy())
    t, w, cmd = np.array(t), np.array(w), np.array(cmd)
    m = suppression_metrics(t, w, t_on, np.max(np.abs(cmd)) if len(cmd) else 0.0)
    return LoopResult("active", t, w, cmd, t_on, m, tp, tf, schedule_status=schedule_status(firmware))


def run_shunt(setup, firmware, Ts: float, t_on: float, t_end: float, substeps: int = 1,
              path: SensorPath | None = None, ideal=None, clock=None, plant: str = "numpy") -> LoopResult:
    """Passive loop: short circuit until ``t_on``, then the patch charges are driven by the
    currents the firmware (synthetic inductor) commands from the sampled patch voltages
    (``plant``: one of :data:`PLANTS`).

    ``ideal = [(R, L), ...]`` instead of ``firmware`` runs the ideal R-L circuits in the plant
    (the reference the synthetic shunt must reproduce).
    """
    import time
    clock = clock or time.perf_counter
    rom = setup.rom
    path = path or SensorPath()
    path.restart()
    P0 = _plant(setup, Ts / substeps, plant=plant)
    t, w, cmd = [], [], []
    k_on = int(round(t_on / Ts))
    for _ in range(k_on):
        for _ in range(substeps):
            o = P0.step()
        t.append(o.t); w.append(o.w[0] / rom.h); cmd.append(np.zeros(rom.n_patches))
    s = P0.get_state()
    n = rom.n
    Q0 = _zero_voltage_charge(P0, setup)
    electrical = "shunt" if ideal is not None else "current"
    P = _plant(setup, Ts / substeps, electrical, shunts=ideal, plant=plant)
    if ideal is not None:
        I0 = np.zeros(rom.n_patches)             # the inductor current starts from zero
        P.reset(np.concatenate([s["x"][:n], Q0]), np.concatenate([s["v"][:n], I0]))
    else:
        P.reset(s["x"][:n], s["v"][:n])
        P.Q = Q0.copy()
        if hasattr(firmware, "set_operating_point"):  # a scheduled shunt: the controller's reading
            firmware.set_operating_point(float(setup.case.flow.lambda_), float(setup.dT))
        firmware.reset()
    P.t, P._k = P0.t, P0._k
    out = P.outputs()
    I = np.zeros(rom.n_patches); pending = I.copy()
    tp = tf = 0.0
    vmax = 0.0
    for _ in range(int(round((t_end - t_on) / Ts))):
        if ideal is None:
            v = path.sample(out.V)
            c0 = clock()
            new = np.array(firmware.step(v), dtype=float)     # a copy: C views are reused
            tf += clock() - c0
            if path.delay:
                I, pending = pending, new
            else:
                I = new
        c0 = clock()
        for _ in range(substeps):
            out = P.step(I if ideal is None else None)
        tp += clock() - c0
        vmax = max(vmax, float(np.max(np.abs(out.V) / rom.V_max)))
        t.append(out.t); w.append(out.w[0] / rom.h); cmd.append(out.I.copy())
    t, w, cmd = np.array(t), np.array(w), np.array(cmd)
    m = suppression_metrics(t, w, t_on, vmax)
    return LoopResult("passive", t, w, cmd, t_on, m, tp, tf)
