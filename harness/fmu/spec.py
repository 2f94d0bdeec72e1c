"""The description of an FMI unit, shared by the unit builders (:mod:`harness.fmu.units` for the
controller and shunt units, :mod:`harness.fmu.plant` for the plant): variables, the unit spec,
the errors, and the coupling contract of names between units."""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

# SI base-unit exponents of the units a design uses (FMI UnitDefinitions / BaseUnit).
BASE_UNITS = {
    "m": (("m", 1),), "m/s": (("m", 1), ("s", -1)), "m/s2": (("m", 1), ("s", -2)),
    "V": (("kg", 1), ("m", 2), ("s", -3), ("A", -1)), "A": (("A", 1),), "C": (("s", 1), ("A", 1)),
    "s": (("s", 1),), "K": (("K", 1),),
}


SCHEDULE_INPUTS = ("schedule_lambda", "schedule_lambda_valid", "schedule_temperature_K", "schedule_temperature_valid")
"""The operating point a gain-scheduled controller unit reads (its last four inputs) and the plant
unit gives (outputs of the same names): lambda, its validity flag, the temperature amplitude (K),
its flag (a flag is valid when non-zero; Real, as the firmware's ``unsigned int`` flags)."""


class FmuError(ValueError):
    """Bad input for the FMU export (exit 2): the message names the field and the reason."""


class FmuBlocked(FmuError):
    """A unit that cannot be built from this design or this installation (named in the message)."""


@dataclass
class Variable:
    """One FMI scalar variable; ``c_field`` is the firmware struct member it maps to."""

    name: str
    vr: int
    causality: str
    type: str
    unit: str | None
    description: str
    c_field: str
    variability: str = "discrete"
    start: float | None = None
    initial: str | None = None
    frac_bits: int = 0
    valid_range: float | None = None   # fixed point: |x| above it clears the reading's in.valid bit

    @property
    def start_repr(self) -> str | None:
        if self.start is None:
            return None
        return str(int(self.start)) if self.type == "Integer" else repr(float(self.start))


@dataclass
class UnitSpec:
    """Everything the templates need to write one unit."""

    kind: str
    model_identifier: str
    description: str
    period_s: float
    variables: list[Variable]
    law_header: str
    law_source: str
    c_context: dict
    files: dict[str, Path] = field(default_factory=dict)
    wrapper: str = "law"          # templates/fmi<2|3>_<wrapper>.c.j2
    feedthrough: bool = True


def signal_names(design: dict) -> dict:
    """The coupling contract: variable names of every unit, by role."""
    sensors = [s["name"] for s in (design.get("active") or {}).get("observer", {}).get("sensors", [])]
    patches = [p["name"] for p in design["patches"]]
    shunts = [s["patch"] for s in design.get("shunts") or []]
    return {
        "sensors": sensors,
        "u": [f"u_{p}" for p in patches],
        "V_command": [f"V_command_{p}" for p in patches],
        "V": [f"V_{p}" for p in patches], "Q": [f"Q_{p}" for p in patches], "I": [f"I_{p}" for p in patches],
        "I_command": [f"I_command_{p}" for p in shunts],
        "shunt_V": [f"V_{p}" for p in shunts],
        "schedule": list(SCHEDULE_INPUTS),
    }
