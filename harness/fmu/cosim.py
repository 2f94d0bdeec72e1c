"""An FMI 2.0 (or 3.0) co-simulation unit driven by FMPy, usable as a firmware object of :mod:`harness.loop`.

FMPy is the master: each ``step(inputs)`` sets the unit's inputs at the communication point
t_k, reads the outputs (the unit has direct feedthrough: the law's sample of t_k) and calls
``fmi2DoStep(t_k, stepSize)`` (``order="set-get-step"``), or sets, steps and then reads
(``order="set-step-get"``, the usual master's order: after the step the law unit holds the
command of sample k; docs/reference/fmu-semantics.md). ``reset()`` is ``fmi2Reset`` + a new initialisation, so the loop
that reruns scenarios reuses one instance. Log messages of the unit land in ``messages``.
"""
from __future__ import annotations

import itertools
import shutil
from pathlib import Path

import numpy as np
from flutterquell.harness.fmu.spec import SCHEDULE_INPUTS

_MESSAGES: dict[str, list] = {}
_SERIAL = itertools.count(1)
_LOGGER: list = [None]
ORDERS = ("set-get-step", "set-step-get")     # the master's calls per communication step


def _log(env, name, status, category, message) -> None:
    """The one logger of every unit: FMPy's native proxy (which formats the printf-style
    arguments) keeps a single Python logger per process, so messages are routed by instance."""
    key = name.decode("utf-8", "replace") if name else ""
    _MESSAGES.get(key, []).append((int(status), message.decode("utf-8", "replace")))


class CosimUnit:
    """One unit (``.fmu``), inputs in modelDescription order, ``outputs`` chosen by name;
    ``order`` (one of :data:`ORDERS`) is the call order of :meth:`step`."""

    def __init__(self, fmu_path, outputs: list[str] = (), instance_name: str = "unit", logging: bool = False,
                 parameters: dict | None = None, order: str = "set-get-step"):
        from fmpy import extract, read_model_description
        if order not in ORDERS:
            raise ValueError(f"order: {order!r} is not one of {', '.join(ORDERS)}")
        self.order = order
        md = read_model_description(str(fmu_path))
        self.model_description = md
        self.fmi3 = md.fmiVersion.startswith("3")
        self.step_size = float(md.defaultExperiment.stepSize)
        by_name = {v.name: v for v in md.modelVariables}
        missing = [n for n in outputs if n not in by_name]
        if missing:
            raise ValueError(f"{fmu_path}: no output named {', '.join(missing)}")
        inputs = [v.name for v in md.modelVariables if v.causality == "input"]
        self.schedule_names = [n for n in SCHEDULE_INPUTS if n in inputs]
        self.scheduled = bool(self.schedule_names)
        self.input_names = [n for n in inputs if n not in self.schedule_names]
        self._in = [by_name[n].valueReference for n in self.input_names]
        self._operating_point: list[float] | None = None
        self._out = [by_name[n].valueReference for n in outputs]
        self._vr = {v.name: v.valueReference for v in md.modelVariables}
        self._type = {v.name: "Integer" if v.type in ("Integer", "Int32") else v.type for v in md.modelVariables}
        self.parameters = dict(parameters or {})
        self.messages: list[tuple[int, str]] = []
        self._unzip = extract(str(fmu_path))
        self._name = f"{instance_name}-{next(_SERIAL)}"          # log messages are routed by name
        _MESSAGES[self._name] = self.messages
        (self._instantiate3 if self.fmi3 else self._instantiate2)(md, logging)
        s = self.slave
        self._set_real = s.setFloat64 if self.fmi3 else s.setReal
        self._get_real = s.getFloat64 if self.fmi3 else s.getReal
        self._set_int = s.setInt32 if self.fmi3 else s.setInteger
        self._get_int = s.getInt32 if self.fmi3 else s.getInteger
        self._initialised = False
        self._k = 0

    def _instantiate2(self, md, logging: bool) -> None:
        from ctypes import byref

        from fmpy import calloc, free
        from fmpy.fmi2 import (
            FMU2Slave,
            fmi2CallbackAllocateMemoryTYPE,
            fmi2CallbackFreeMemoryTYPE,
            fmi2CallbackFunctions,
            fmi2CallbackLoggerTYPE,
        )
        from fmpy.logging import addLoggerProxy
        cb = fmi2CallbackFunctions()
        if _LOGGER[0] is None:                 # one ctypes callback for the process, kept alive
            _LOGGER[0] = fmi2CallbackLoggerTYPE(_log)
        cb.logger = _LOGGER[0]
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(byref(cb))              # formats the unit's printf-style messages
        self._callbacks = cb
        self.slave = FMU2Slave(guid=md.guid, unzipDirectory=self._unzip,
                               modelIdentifier=md.coSimulation.modelIdentifier, instanceName=self._name)
        self.slave.instantiate(callbacks=cb, loggingOn=logging)

    def _instantiate3(self, md, logging: bool) -> None:
        from fmpy.fmi3 import FMU3Slave
        messages = self.messages

        def log3(env, status, category, message):
            messages.append((int(status), message.decode("utf-8", "replace")))
        self.slave = FMU3Slave(guid=md.guid, unzipDirectory=self._unzip,
                               modelIdentifier=md.coSimulation.modelIdentifier, instanceName=self._name)
        self.slave.instantiate(loggingOn=logging, logMessage=log3)

    def _initialise(self) -> None:
        if not self.fmi3:
            self.slave.setupExperiment(startTime=0.0)
        for name, value in self.parameters.items():
            if self._type[name] == "Integer":
                self._set_int([self._vr[name]], [int(value)])
            else:
                self._set_real([self._vr[name]], [float(value)])
        if self.fmi3:
            self.slave.enterInitializationMode(startTime=0.0)
        else:
            self.slave.enterInitializationMode()
        if self._operating_point is not None:      # the scheduling inputs, before the first sample
            self.set(self.schedule_names, self._operating_point)
        self.slave.exitInitializationMode()
        self._initialised, self._k = True, 0

    def reset(self) -> None:
        """fmi2Reset (the firmware's init) and a new initialisation at t = 0."""
        if self._initialised:
            self.slave.reset()
        self._initialise()

    def set_operating_point(self, lam: float, T: float, lam_valid: bool = True, T_valid: bool = True) -> None:
        """The scheduling inputs of a gain-scheduled controller unit (:data:`SCHEDULE_INPUTS`),
        as :meth:`harness.build.Controller.set_operating_point`: lambda and the temperature
        amplitude (K) with their validity flags (NaN: invalid). Set in each initialisation (the
        first sample runs on their tables) and, if the unit is running, now (the tables load in
        the next sample's update). A unit without scheduling inputs ignores the call."""
        if not self.scheduled:
            return
        self._operating_point = [float(lam), 1.0 if lam_valid else 0.0, float(T), 1.0 if T_valid else 0.0]
        if self._initialised:
            self.set(self.schedule_names, self._operating_point)

    @property
    def schedule_status(self) -> int:
        """The ``schedule_status`` output (the firmware's scheduling status bits; 0 without a schedule)."""
        return self.integer("schedule_status") if self.scheduled else 0

    def step(self, x) -> np.ndarray:
        """Inputs at t_k (:attr:`input_names`: every input but the scheduling ones) -> the
        chosen outputs at t_k, and fmi2DoStep(t_k, stepSize): read before the step
        (``set-get-step``) or after it (``set-step-get``)."""
        if not self._initialised:
            self._initialise()
        self._set_real(self._in, [float(v) for v in np.atleast_1d(x)])
        before = self.order == "set-get-step"
        if before:
            out = np.array(self._get_real(self._out), dtype=float)
        self.slave.doStep(self._k * self.step_size, self.step_size)
        self._k += 1
        return out if before else np.array(self._get_real(self._out), dtype=float)

    def set(self, names: list[str], values) -> None:
        """Set Real inputs by name."""
        self._set_real([self._vr[n] for n in names], [float(v) for v in np.atleast_1d(values)])

    def get(self, names: list[str]) -> np.ndarray:
        """Real variables by name."""
        return np.array(self._get_real([self._vr[n] for n in names]), dtype=float)

    def advance(self, h: float | None = None) -> None:
        """fmi2DoStep from the current communication point by ``h`` (default the stepSize)."""
        if not self._initialised:
            self._initialise()
        h = self.step_size if h is None else h
        n = round(h / self.step_size)
        self.slave.doStep(self._k * self.step_size, h)
        self._k += n

    def integer(self, name: str) -> int:
        return int(self._get_int([self._vr[name]])[0])

    def close(self) -> None:
        """fmi2Terminate, fmi2FreeInstance, and the extracted folder removed."""
        if self.slave is not None:
            if self._initialised:
                self.slave.terminate()
            self.slave.freeInstance()
            self.slave = None
            _MESSAGES.pop(self._name, None)
        shutil.rmtree(self._unzip, ignore_errors=True)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def unit_path(design_dir, kind: str) -> Path:
    """``DIR/fmu/<prefix>_<kind>.fmu`` of a design folder (the prefix from the firmware manifest)."""
    from flutterquell.harness.build import read_manifest
    d = Path(design_dir)
    return d / "fmu" / f"{read_manifest(d / 'firmware')['prefix']}_{kind}.fmu"


def active_cosim(controller: CosimUnit, plant: CosimUnit, names: dict, t_on: float, t_end: float):
    """The SIL active scenario with both units: the plant alone until t_on, then the controller.

    Per firmware period: sensor outputs of the plant -> controller inputs (same names), the
    controller's ``V_command_*`` -> the plant's inputs (same names), both advanced by one
    period. A scheduled controller's scheduling inputs are the plant's operating-point outputs
    (``names["schedule"]``, same names), set in the controller's initialisation from the plant
    initialised first: they are the plant's fixed parameters, constant over the run (a master
    that also couples them every step sets unchanged values, which reload nothing). Returns a
    :class:`harness.loop.LoopResult`.
    """
    from flutterquell.design.suppression import suppression_metrics
    from flutterquell.harness.loop import LoopResult
    Ts = controller.step_size
    k_on, n = round(t_on / Ts), round(t_end / Ts)
    sched = controller.schedule_names
    plant.reset()
    if sched:
        lam, lam_ok, T, T_ok = plant.get(sched)
        controller.set_operating_point(lam, T, lam_ok != 0.0, T_ok != 0.0)
    controller.reset()
    t, w, cmd = [], [], []
    u = np.zeros(len(names["u"]))
    for k in range(n):
        if k >= k_on:
            out = controller.step(plant.get(names["sensors"]))
            u = out[:len(names["u"])]
            plant.set(names["V_command"], out[len(names["u"]):])
        plant.advance(Ts)
        t.append((k + 1) * Ts); w.append(plant.get(["w_over_h"])[0]); cmd.append(u.copy())
    t, w, cmd = np.array(t), np.array(w), np.array(cmd)
    return LoopResult("active", t, w, cmd, t_on, suppression_metrics(t, w, t_on, float(np.max(np.abs(cmd)))))


def shunt_cosim(shunt: CosimUnit, plant: CosimUnit, names: dict, V_max, t_on: float, t_end: float):
    """The SIL passive scenario with both units (plant with ``drive = 2``, ``dt_s`` = the shunt
    period, ``t_switch_s = t_on``): patch voltages ``V_*`` -> shunt, ``I_command_*`` -> plant.
    A scheduled shunt unit's scheduling inputs are the plant's operating-point outputs, set in
    its initialisation as :func:`active_cosim` sets the controller's (unset, the flags stay 0 and
    the shunts keep their invalid-input connection)."""
    from flutterquell.design.suppression import suppression_metrics
    from flutterquell.harness.loop import LoopResult
    Ts = shunt.step_size
    k_on, n2 = round(t_on / Ts), round((t_end - t_on) / Ts)
    plant.reset()
    if shunt.schedule_names:
        lam, lam_ok, T, T_ok = plant.get(shunt.schedule_names)
        shunt.set_operating_point(lam, T, lam_ok != 0.0, T_ok != 0.0)
    shunt.reset()
    I_names = [f"I_{n[len('V_'):]}" for n in names["shunt_V"]]
    t, w, cmd = [], [], []
    vmax = 0.0
    for k in range(k_on + n2):
        if k >= k_on:
            plant.set(names["I_command"], shunt.step(plant.get(names["shunt_V"])))
        plant.advance(Ts)
        t.append((k + 1) * Ts); w.append(plant.get(["w_over_h"])[0])
        cmd.append(plant.get(I_names) if k >= k_on else np.zeros(len(I_names)))
        if k >= k_on:
            vmax = max(vmax, float(np.max(np.abs(plant.get(names["shunt_V"])) / np.asarray(V_max))))
    t, w, cmd = np.array(t), np.array(w), np.array(cmd)
    return LoopResult("passive", t, w, cmd, t_on, suppression_metrics(t, w, t_on, vmax))
