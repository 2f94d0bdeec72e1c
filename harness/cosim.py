"""An FMI 2.0 co-simulation unit driven by FMPy, usable as a firmware object of :mod:`harness.loop`.

FMPy is the master: each ``step(inputs)`` sets the unit's inputs at the communication point
t_k, reads the outputs (the unit has direct feedthrough: the law's sample of t_k) and calls
``fmi2DoStep(t_k, stepSize)``. ``reset()`` is ``fmi2Reset`` + a new initialisation, so the loop
that reruns scenarios reuses one instance. Log messages of the unit land in ``messages``.
"""
from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np


class CosimUnit:
    """One unit (``.fmu``), inputs in modelDescription order, ``outputs`` chosen by name."""

    def __init__(self, fmu_path, outputs: list[str], instance_name: str = "unit", logging: bool = False):
        from ctypes import byref

        from fmpy import calloc, extract, free, read_model_description
        from fmpy.fmi2 import (
            FMU2Slave,
            fmi2CallbackAllocateMemoryTYPE,
            fmi2CallbackFreeMemoryTYPE,
            fmi2CallbackFunctions,
            fmi2CallbackLoggerTYPE,
        )
        from fmpy.logging import addLoggerProxy
        md = read_model_description(str(fmu_path))
        self.model_description = md
        self.step_size = float(md.defaultExperiment.stepSize)
        by_name = {v.name: v for v in md.modelVariables}
        missing = [n for n in outputs if n not in by_name]
        if missing:
            raise ValueError(f"{fmu_path}: no output named {', '.join(missing)}")
        self.input_names = [v.name for v in md.modelVariables if v.causality == "input"]
        self._in = [by_name[n].valueReference for n in self.input_names]
        self._out = [by_name[n].valueReference for n in outputs]
        self._int_vr = {v.name: v.valueReference for v in md.modelVariables if v.type == "Integer"}
        self.messages: list[tuple[int, str]] = []
        self._unzip = extract(str(fmu_path))

        def logger(env, name, status, category, message):
            self.messages.append((int(status), message.decode("utf-8", "replace")))

        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(logger)
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        addLoggerProxy(byref(cb))              # formats the unit's printf-style messages
        self._callbacks = cb
        self.slave = FMU2Slave(guid=md.guid, unzipDirectory=self._unzip,
                               modelIdentifier=md.coSimulation.modelIdentifier, instanceName=instance_name)
        self.slave.instantiate(callbacks=cb, loggingOn=logging)
        self._initialised = False
        self._k = 0

    def _initialise(self) -> None:
        self.slave.setupExperiment(startTime=0.0)
        self.slave.enterInitializationMode()
        self.slave.exitInitializationMode()
        self._initialised, self._k = True, 0

    def reset(self) -> None:
        """fmi2Reset (the firmware's init) and a new initialisation at t = 0."""
        if self._initialised:
            self.slave.reset()
        self._initialise()

    def step(self, x) -> np.ndarray:
        """Inputs at t_k -> the chosen outputs at t_k; then fmi2DoStep(t_k, stepSize)."""
        if not self._initialised:
            self._initialise()
        self.slave.setReal(self._in, [float(v) for v in np.atleast_1d(x)])
        out = np.array(self.slave.getReal(self._out), dtype=float)
        self.slave.doStep(self._k * self.step_size, self.step_size)
        self._k += 1
        return out

    def integer(self, name: str) -> int:
        return int(self.slave.getInteger([self._int_vr[name]])[0])

    def close(self) -> None:
        """fmi2Terminate, fmi2FreeInstance, and the extracted folder removed."""
        if self.slave is not None:
            if self._initialised:
                self.slave.terminate()
            self.slave.freeInstance()
            self.slave = None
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
