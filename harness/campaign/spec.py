"""The Monte-Carlo campaign spec (TOML, every key checked) and its defaults.

.. code-block:: toml

    [structure]                  # host laminate; relative half-widths of uniform draws
    E = 0.05                     # every ply modulus (E1, E2, G12 or E) scaled by one factor 1 +- 5 %
    rho = 0.05                   # density 1 +- 5 %
    ply_angle_deg = 2.0          # each ply angle +- 2 degrees (independent)

    [electrical]
    capacitance = 0.10           # each patch's clamped capacitance 1 +- 10 % (drift)
    R = 0.05                     # each shunt resistance 1 +- 5 % (analog R-L circuits, scenario passive-rl)
    L = 0.05                     # each shunt inductance 1 +- 5 %

    [sensors]
    noise_scale = [0.5, 2.0]     # sensor noise = design sigma x U(0.5, 2)
    delay_probability = 0.2      # one extra sample of delay in the active loop
    dropout_probability = 1.0    # one sensor reads 0 for a random interval ...
    dropout_max_fraction = 0.2   # ... of up to 20 % of the suppression window

    [scheduling]                 # the scheduling inputs of a gain-scheduled firmware (a fixed-gain
    lambda_bias = 0.02           # one ignores them): lambda read as lambda x (1 + U(-2 %, 2 %)),
    temperature_bias_K = 1.0     # the temperature amplitude as T + U(-1, 1) K,
    invalid_probability = 0.0    # each reading flagged invalid with this probability (robust set)

    [operating]                  # uniform box (default: lambda 0.9..1.1 x design; T 0.9..1.1 x the
    lambda = [360.0, 440.0]      # case's amplitude, or 0..0.1 x buckling when the case is unheated)
    temperature = [0.0, 2.0]     # K, amplitude of the case's distribution (sine when unheated)

    [run]
    scenarios = ["active", "passive", "passive-rl"]
    time_scale = 1.0             # scales the case's t_on and t_end (shorter runs for smoke tests)
    pass_fraction = 0.05         # pass: decayed, or oscillation < 5 % of the sample's uncontrolled one

"""
from __future__ import annotations

from pathlib import Path
from typing import Literal

import tomllib
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    ValidationError,
    field_validator,
    model_validator,
)


class SpecError(ValueError):
    """A campaign spec problem: ``<file>: <key>: <reason>``."""


class _M(BaseModel):
    model_config = ConfigDict(extra="forbid", populate_by_name=True)


def _tolerance(what: str, v: float) -> float:
    if v < 0:
        raise ValueError(f"a tolerance must be >= 0, got {v!r}")
    if v >= 1.0:
        raise ValueError(f"tolerance {v:g} is 100 % or more: {what} could reach zero or below")
    return v


class Structure(_M):
    """Host-laminate perturbations: relative E and rho tolerances, ply-angle error (degrees)."""

    E: float = 0.05
    rho: float = 0.05
    ply_angle_deg: float = Field(2.0, ge=0.0, le=45.0)

    @field_validator("E")
    @classmethod
    def _e(cls, v):
        return _tolerance("a modulus (negative stiffness)", v)

    @field_validator("rho")
    @classmethod
    def _rho(cls, v):
        return _tolerance("the density (negative mass)", v)


class Electrical(_M):
    """Component tolerances: patch capacitance, shunt R and L (relative)."""

    capacitance: float = 0.10
    R: float = 0.05
    L: float = 0.05

    @field_validator("capacitance", "R", "L")
    @classmethod
    def _tol(cls, v, info):
        return _tolerance(f"the {info.field_name}", v)


class Sensors(_M):
    """Sensor faults: noise scale range, extra-delay probability, dropout of one sensor."""

    noise_scale: tuple[float, float] = (0.5, 2.0)
    delay_probability: float = Field(0.2, ge=0.0, le=1.0)
    dropout_probability: float = Field(1.0, ge=0.0, le=1.0)
    dropout_max_fraction: float = Field(0.2, gt=0.0, le=1.0)

    @field_validator("noise_scale")
    @classmethod
    def _noise(cls, v):
        if not 0 <= v[0] <= v[1]:
            raise ValueError(f"must be [lo, hi] with 0 <= lo <= hi, got {list(v)}")
        return v


class Scheduling(_M):
    """Sensor errors on a gain-scheduled firmware's scheduling inputs (:mod:`harness.schedule_inputs`):
    run-constant biases, uniform in +- the half-width, and the probability that each reading is
    flagged invalid. Defaults: 2 % on lambda (a pitot-static dynamic pressure, about 1-2 %, and
    the Mach number in beta), 1 K on the temperature amplitude (a thermocouple's standard
    tolerance, about 1 K), no invalid readings (a fault, set it to stress the robust gain set)."""

    lambda_bias: float = 0.02
    temperature_bias_K: float = Field(1.0, ge=0.0)
    invalid_probability: float = Field(0.0, ge=0.0, le=1.0)

    @field_validator("lambda_bias")
    @classmethod
    def _lam(cls, v):
        return _tolerance("the lambda reading", v)


def _box(v, what):
    if v is not None and not 0 <= v[0] <= v[1]:
        raise ValueError(f"must be [lo, hi] with 0 <= lo <= hi ({what}), got {list(v)}")
    return v


class Operating(_M):
    """The operating box: lambda and temperature amplitude ranges (uniform)."""

    lambda_: tuple[float, float] | None = Field(None, alias="lambda")
    temperature: tuple[float, float] | None = None

    @field_validator("lambda_")
    @classmethod
    def _lam(cls, v):
        return _box(v, "dynamic pressure")

    @field_validator("temperature")
    @classmethod
    def _t(cls, v):
        return _box(v, "K")


Scenario = Literal["active", "passive", "passive-rl"]


class Run(_M):
    """Run settings of one sample (scenario length and the like)."""

    scenarios: list[Scenario] = ["active", "passive", "passive-rl"]
    time_scale: float = Field(1.0, gt=0.0, le=10.0)
    pass_fraction: float = Field(0.05, gt=0.0, lt=1.0)

    @model_validator(mode="after")
    def _some(self):
        if not self.scenarios or len(set(self.scenarios)) != len(self.scenarios):
            raise ValueError("scenarios: at least one, none twice")
        return self


class CampaignSpec(_M):
    """A campaign spec (TOML): every section and key checked, defaults as documented."""

    structure: Structure = Structure()
    electrical: Electrical = Electrical()
    sensors: Sensors = Sensors()
    scheduling: Scheduling = Scheduling()
    operating: Operating = Operating()
    run: Run = Run()

    def resolved(self) -> dict:
        """Plain dict (JSON-ready; ``operating.lambda`` by its TOML name)."""
        return self.model_dump(mode="json", by_alias=True)


def _key(loc) -> str:
    return ".".join("lambda" if p == "lambda_" else str(p) for p in loc if not str(p).startswith("function-"))


def parse(data: dict, source: str = "<spec>") -> CampaignSpec:
    """Validate a spec dict; every problem is one :class:`SpecError` line naming the key."""
    try:
        return CampaignSpec.model_validate(data)
    except ValidationError as e:
        problems = []
        for err in e.errors():
            key = _key(err["loc"])
            msg = err["msg"].removeprefix("Value error, ")
            if err["type"] == "extra_forbidden":
                msg = "unknown key"
            problems.append(f"{source}: {key}: {msg}")
        raise SpecError("; ".join(problems)) from None


def load(path: str | Path | None) -> CampaignSpec:
    """The spec of a TOML file (None: the defaults)."""
    if path is None:
        return CampaignSpec()
    p = Path(path)
    try:
        data = tomllib.loads(p.read_text(encoding="utf-8"))
    except OSError as e:
        raise SpecError(f"{p}: cannot read ({e.strerror})") from None
    except tomllib.TOMLDecodeError as e:
        raise SpecError(f"{p}: not valid TOML ({e})") from None
    return parse(data, str(p))
