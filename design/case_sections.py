"""Typed schema of the case file's design sections: ``[control]``, ``[shunt]``, ``[[sensor]]``,
``[simulation]``, ``[placement]``, ``[reduction]``, ``[report]``, ``[target]``, ``[envelope]``.

Every key is checked when the case is read (:func:`design.case.load_case`), so a typo or a
bad value is a keyed input error (exit 2), never a design failure. Adding a key is one line
in the model of its section (name, type with bounds, default). The design code reads a
section with :func:`section`, which returns the model with its defaults filled in.

Bounds are physical or practical (see each field): a sample rate between 100 Hz and 1 MHz, a
plant step between 0.1 us and 10 ms, at most :data:`MAX_STEPS` plant steps per run, a
saturation ``u_max`` that never exceeds the patch voltage limit.
"""
from __future__ import annotations

from typing import Annotated, Any, Literal, Optional, Union

from pydantic import (AfterValidator, BaseModel, BeforeValidator, ConfigDict, Field, StrictBool,
                      StrictInt, StrictStr, TypeAdapter, ValidationError, model_validator)

from .identifiers import check_c_name
from .validation import CaseError, pydantic_problems

MAX_STEPS = 2_000_000
"""Most plant steps one simulated run may take ((t_end)/dt)."""
T_MAX_S = 100.0
"""Longest simulated time, s."""
RATE_MIN_HZ, RATE_MAX_HZ = 100.0, 1.0e6
"""Firmware sample rates, Hz."""
DT_MIN_S, DT_MAX_S = 1.0e-7, 1.0e-2
"""Plant step, s."""
MODE_INDEX_MAX = 50
"""Largest half-wave number m or n of a mode label."""
GA_MAX = 10_000
"""Largest GA population and number of generations."""
BASIS_MAX = 200
"""Largest number of modes computed or kept."""


class SectionModel(BaseModel):
    """Strict table: unknown keys, wrong types and non-finite numbers are errors."""

    model_config = ConfigDict(extra="forbid", strict=True, allow_inf_nan=False, frozen=True,
                              populate_by_name=True)


Positive = Annotated[float, Field(gt=0)]
Fraction = Annotated[float, Field(ge=0, lt=1)]
Percent = Annotated[float, Field(ge=0, lt=100)]
Rate = Annotated[float, Field(ge=RATE_MIN_HZ, le=RATE_MAX_HZ)]
Weight = Annotated[float, Field(ge=1e-12, le=1e12)]
SimTime = Annotated[float, Field(gt=0, le=T_MAX_S)]
ModeIndex = Annotated[StrictInt, Field(ge=1, le=MODE_INDEX_MAX)]
ModeLabel = Annotated[list[ModeIndex], Field(min_length=2, max_length=2)]
CName = Annotated[StrictStr, AfterValidator(check_c_name)]


def _as_list(v: Any) -> Any:
    """A single table where an array of tables is expected: one entry."""
    return [v] if isinstance(v, dict) else v


def _short_form(v: Any) -> Any:
    """``placement = "ga"``: the short form of ``[placement] method = "ga"``."""
    return {"method": v} if isinstance(v, str) else v


ORDER_MAX = 2 * BASIS_MAX
"""Largest state count an active law can have (two states per basis mode)."""


def _order_spec(v: Any) -> Any:
    """``order``: "full", "auto" or a number of states (checked against the law's state count
    when the law is designed, :mod:`design.reduced_order`)."""
    if isinstance(v, str) and v in ("full", "auto"):
        return v
    if isinstance(v, int) and not isinstance(v, bool) and 1 <= v <= ORDER_MAX:
        return v
    raise ValueError(f"must be 'full', 'auto' or a number of states of the active law in 1..{ORDER_MAX} "
                     f"(got {v!r})")


class ControlSection(SectionModel):
    """``[control]``: the active law (LQR weights, rate, saturation, fault handling, ``order``:
    "full", N states or "auto", see :mod:`design.reduced_order`; ``reduction_basis``: the basis of
    a reduced scheduled law); ``enabled = false`` makes a
    passive-only (shunts only) design."""

    enabled: StrictBool = True
    rate_hz: Rate = 10000.0
    q: Weight = 1.0
    r: Weight = 1.0
    process_noise: Annotated[float, Field(ge=1e-6, le=1e3)] = 0.1
    u_max: Annotated[float, Field(gt=0, le=1.0)] = 1.0
    fault_after: Annotated[StrictInt, Field(ge=1, le=1_000_000)] = 10
    order: Annotated[Any, AfterValidator(_order_spec)] = "full"
    reduction_basis: Literal["envelope", "design-point"] = "design-point"
    """The one basis of a reduced scheduled law (``order = N`` with a schedule): the balanced
    truncation of the design point's plant (the single-point law's; the default: on paper-single
    it keeps more of the box than the envelope basis) or of the envelope's mean Gramians
    (:mod:`design.envelope_basis`); docs/explanation/reduced-order-laws.md."""


class ShuntTolerance(SectionModel):
    """``[shunt.tolerance]``: component tolerances in percent of the nominal value, each in
    [0, 100): every R and L, and the clamped patch capacitance C_p (drift with temperature)."""

    R: Percent = 5.0
    L: Percent = 5.0
    Cp: Percent = 10.0


class ShuntSection(SectionModel):
    """``[shunt]``: the passive R-L shunts (targets, tuning point, synthetic-inductor rate);
    ``enabled = false`` makes an active-only design (no shunt firmware)."""

    enabled: StrictBool = True
    targets: Optional[Annotated[list[ModeLabel], Field(min_length=1)]] = None
    tune_at: Literal["case", "cold"] = "case"
    rate_hz: Rate = 20000.0
    tolerance: ShuntTolerance = Field(default_factory=ShuntTolerance)
    allow_fragile: StrictBool = False
    allow_harm: StrictBool = False
    no_harm_temperature_max: Optional[Annotated[float, Field(ge=0, le=1000)]] = None
    schedule: StrictBool = True


SensorKind = Literal["displacement", "velocity", "acceleration", "patch"]


class SensorEntry(SectionModel):
    """One ``[[sensor]]``: a point sensor (x, y in m) or a patch charge sensor."""

    name: Optional[CName] = None
    kind: SensorKind
    x: Optional[float] = None
    y: Optional[float] = None
    patch: Optional[StrictStr] = None
    noise: Optional[Annotated[float, Field(ge=0, le=1e6)]] = None
    range: Optional[Positive] = None

    @model_validator(mode="after")
    def _where(self):
        if self.kind == "patch":
            if self.patch is None:
                raise ValueError("a patch sensor needs patch = \"<patch name>\"")
            if self.x is not None or self.y is not None:
                raise ValueError("a patch sensor takes patch, not x and y")
        else:
            if self.x is None or self.y is None:
                raise ValueError(f"a {self.kind} sensor needs numeric x and y (m)")
            if self.patch is not None:
                raise ValueError(f"a {self.kind} sensor takes x and y, not patch")
        return self


class SimulationSection(SectionModel):
    """``[simulation]``: timing of the verification runs (s)."""

    t_on: Optional[SimTime] = None
    t_end: Optional[SimTime] = None
    dt: Optional[Annotated[float, Field(ge=DT_MIN_S, le=DT_MAX_S)]] = None

    @model_validator(mode="after")
    def _order(self):
        if self.t_on is not None and self.t_end is not None and self.t_end <= self.t_on:
            raise ValueError(f"t_end ({self.t_end:g} s) must be after t_on ({self.t_on:g} s)")
        return self


class PlacementSection(SectionModel):
    """``[placement]`` (or ``placement = "ga"``): genetic-algorithm patch placement."""

    method: Literal["ga"] = "ga"
    elements_per_patch: Annotated[StrictInt, Field(ge=1)] = 6
    targets: Optional[Annotated[list[ModeLabel], Field(min_length=1)]] = None
    scheme: Literal["active", "passive"] = "passive"
    population: Annotated[StrictInt, Field(ge=2, le=GA_MAX)] = 600
    crossover: Annotated[float, Field(ge=0, le=1)] = 0.6
    mutation: Annotated[float, Field(ge=0, le=1)] = 0.03
    generations: Annotated[StrictInt, Field(ge=1, le=GA_MAX)] = 200
    seed: Annotated[StrictInt, Field(ge=0, le=2**32 - 1)] = 0
    committed: StrictBool = False   # true: the [[patch]] elements are this GA's result; record, do not rerun


BasisSize = Annotated[StrictInt, Field(ge=1, le=BASIS_MAX)]


def _basis_spec(v: Any) -> Any:
    """``modes``: "paper", "auto", a number of modes or a non-empty list of [m, n] labels."""
    def label(x):
        return (isinstance(x, list) and len(x) == 2 and all(
            isinstance(i, int) and not isinstance(i, bool) and 1 <= i <= MODE_INDEX_MAX for i in x))
    if v in ("paper", "auto") and isinstance(v, str):
        return v
    if isinstance(v, int) and not isinstance(v, bool) and 1 <= v <= BASIS_MAX:
        return v
    if isinstance(v, list) and v and all(label(x) for x in v):
        return v
    raise ValueError(f"must be 'paper', 'auto', a number of modes in 1..{BASIS_MAX} or a list of [m, n] "
                     f"half-wave numbers in 1..{MODE_INDEX_MAX} (got {v!r})")


class ReductionSection(SectionModel):
    """``[reduction]``: the modal basis ("paper", "auto", N lowest modes, or [m, n] labels)."""

    modes: Annotated[Any, AfterValidator(_basis_spec)] = "auto"   # the converged basis (issue 15)
    n_modes: BasisSize = 40
    min_modes: BasisSize = 2


class ReportSection(SectionModel):
    """``[report]``: presentation of the report (time axis in seconds or in tau)."""

    time: Literal["s", "tau"] = "s"


TARGET_CLOCK_HZ = {"cortex-m4f": 168.0e6, "cortex-m3": 72.0e6, "host": None}
"""Default clock of each target core, Hz (STM32F407 at 168 MHz, STM32F103 at 72 MHz; the host has
no fixed clock: its laws are not checked against a budget)."""
BUDGET_DEFAULT = 0.7
"""Default CPU budget: the fraction of a law's period it may use (Embedded Coder's 70 % threshold)."""
TARGET_NUMERIC_TYPE = {"cortex-m4f": "float", "cortex-m3": "fixed", "host": "double"}
"""The firmware's numeric type on each core when none is asked for (``codegen``, ``run`` without
``--type``): the Cortex-M4F's FPU is single precision (double would be software arithmetic, 20 to
30 times slower), the Cortex-M3 has no FPU (32-bit fixed point, integer only), the host has double."""
TARGET_FLASH_BYTES = {"cortex-m4f": 256 * 1024, "cortex-m3": 256 * 1024, "host": None}
"""Default flash of each target core, bytes (issue 26's 256 KiB part; the host: no limit)."""


class TargetSection(SectionModel):
    """``[target]``: the processor the firmware runs on, its clock (Hz), the fraction of each
    law's period the law may take (``budget``, default 0.7) and its flash (``flash_bytes``,
    default 256 KiB on either Cortex-M, no limit on the host). The active law and the shunts each
    keep their own rate (``[control] rate_hz``, ``[shunt] rate_hz``)."""

    core: Literal["cortex-m4f", "cortex-m3", "host"] = "cortex-m4f"
    clock_hz: Optional[Annotated[float, Field(ge=1.0e6, le=5.0e9)]] = None
    budget: Annotated[float, Field(gt=0, le=1.0)] = BUDGET_DEFAULT
    flash_bytes: Optional[Annotated[StrictInt, Field(ge=4096, le=2 ** 32)]] = None

    def clock(self) -> float | None:
        """The clock, Hz: ``clock_hz`` or the core's default (None for the host)."""
        return self.clock_hz if self.clock_hz is not None else TARGET_CLOCK_HZ[self.core]

    def numeric_type(self) -> str:
        """The firmware's numeric type on this core when none is asked for (:data:`TARGET_NUMERIC_TYPE`)."""
        return TARGET_NUMERIC_TYPE[self.core]

    def flash(self) -> int | None:
        """The flash the firmware may fill, bytes: ``flash_bytes`` or the core's default (None
        for the host: no limit). ``[envelope] grid = "auto"`` stops refining before the grid
        tables would not fit (:mod:`design.footprint`)."""
        return self.flash_bytes if self.flash_bytes is not None else TARGET_FLASH_BYTES[self.core]


GRID_MAX = 16
"""Most breakpoints of a schedule grid along one axis."""
DEFAULT_SCHEDULE = "scheduled"
"""``[envelope] schedule`` when the case does not say: the ONE place the default law is chosen
("scheduled" makes the robust gain-scheduled law every case's default; issue 26)."""
Range = Annotated[list[Annotated[float, Field(ge=0)]], Field(min_length=2, max_length=2)]
GridSize = Annotated[StrictInt, Field(ge=2, le=GRID_MAX)]


class EnvelopeSection(SectionModel):
    """``[envelope]``: the operating box the active law is scheduled over (see
    :mod:`design.schedule`).

    ``lambda``: [lo, hi] dynamic pressure (the case's lambda definition; default 0.5..2 x the
    case's); ``temperature``: [lo, hi] amplitude of the case's distribution, K (the paper's sine
    field when unheated; default 0..1.5 x the case's amplitude, 1.5 x buckling when unheated);
    ``grid``: [n_lambda, n_T] evenly spaced breakpoints (2..16 each) or "auto";
    ``schedule``: "scheduled" (a law per grid point, interpolated by the firmware) or "none"
    (today's single-point law); ``switch_on``: the saturated switch-on criterion of the
    schedule's design (:mod:`design.switch_on`: the node choice where the panel flutters, and
    the auto grid's midpoint check), true by default, false for the linear rule alone."""

    lambda_: Optional[Range] = Field(None, alias="lambda")
    temperature: Optional[Range] = None
    grid: Union[Annotated[list[GridSize], Field(min_length=2, max_length=2)], Literal["auto"]] = "auto"
    schedule: Literal["scheduled", "none"] = DEFAULT_SCHEDULE
    switch_on: StrictBool = True

    @model_validator(mode="after")
    def _ordered(self):
        for key, r in (("lambda", self.lambda_), ("temperature", self.temperature)):
            if r is not None and not r[1] > r[0]:
                raise ValueError(f"{key}: [lo, hi] needs hi > lo (got {r})")
        return self


SensorList = Annotated[list[SensorEntry], BeforeValidator(_as_list), Field(min_length=1)]
Placement = Annotated[PlacementSection, BeforeValidator(_short_form)]

SECTIONS: dict[str, Any] = {
    "control": ControlSection, "shunt": ShuntSection, "sensor": SensorList,
    "simulation": SimulationSection, "placement": Placement, "reduction": ReductionSection,
    "report": ReportSection, "target": TargetSection, "envelope": EnvelopeSection,
}
"""Section name -> its type (as used in the case schema)."""


def section(case, name: str):
    """The typed ``[name]`` section of ``case`` with defaults (``None`` for an absent
    ``sensor`` / ``placement``, which mean "default sensors" / "no placement").

    Raises :class:`design.validation.CaseError` (exit 2) naming the key if the raw table in
    ``case.extra`` (e.g. edited in a test) does not fit the schema.
    """
    raw = (getattr(case, "extra", None) or {}).get(name)
    if raw is None and name in ("sensor", "placement"):
        return None
    try:
        return TypeAdapter(SECTIONS[name]).validate_python({} if raw is None else raw)
    except ValidationError as exc:
        probs = [(f"{name}{'.' if k and not k.startswith('[') else ''}{k}", r) for k, r in pydantic_problems(exc)]
        raise CaseError(getattr(case, "source", "<case>"), probs) from None


def active_schedule(case) -> tuple[str, Optional[str]]:
    """(the active law's schedule, note): ``[envelope] schedule`` as the case gives it or its
    default (:data:`DEFAULT_SCHEDULE`), for every ``[control] order``. A reduced order is
    scheduled on one basis, the design point's balanced truncation (:class:`design.schedule.Basis`),
    so the N-state tables interpolate; ``"auto"`` picks the order by its criteria at the design
    point, and the schedule is then designed at that order. The note is None (kept for
    design.json ``parts.schedule_note``)."""
    return section(case, "envelope").schedule, None
