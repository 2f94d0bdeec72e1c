"""Typed contracts of the files the design room writes: ``design.json`` and ``analysis.json``.

One pydantic model per file, shared by the writer (checked before it is written) and every
reader (:func:`read_design`, :func:`flutterquell.codegen.generate.load_design`, the harness).
The models type and bound every key the firmware and the harness use (numbers are numbers,
never numeric strings; rates, limits and periods inside physical ranges; matrix sizes
consistent); the other keys (sweeps, verification, notes) are kept as they are
(``extra="allow"``), so adding a key to a file does not break its readers.
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Any, Literal, Optional

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, StrictInt, StrictStr, ValidationError, model_validator

from .case_sections import ModeLabel
from .errors import BadInputError
from .validation import pydantic_problems

DESIGN_SCHEMA = "flutterquell.design/1"
MAX_FILE_BYTES = 200_000_000
"""Largest JSON file read, bytes."""

PERIOD_MIN_S, PERIOD_MAX_S = 1.0e-6, 1.0e-2
"""Firmware sample periods (1 MHz .. 100 Hz), s."""


class FileModel(BaseModel):
    """A JSON file record: strict numbers, no NaN/Inf; unlisted keys are kept."""

    model_config = ConfigDict(extra="allow", strict=True, allow_inf_nan=False)


PositiveNum = Annotated[float, Field(gt=0)]
Period = Annotated[float, Field(ge=PERIOD_MIN_S, le=PERIOD_MAX_S)]
Vector = list[float]
Matrix = list[list[float]]
Sha256 = Annotated[StrictStr, Field(pattern=r"^[0-9a-f]{64}$")]


class FileError(BadInputError):
    """A file does not fit its contract; the message names the file, the key and why."""


def _shape(name: str, a: Any, shape: tuple) -> None:
    arr = np.asarray(a, float)
    if arr.shape != tuple(shape):
        raise ValueError(f"{name}: shape {arr.shape}, expected {tuple(shape)}")


# --------------------------------------------------------------------------- design.json
class Generator(FileModel):
    """Who wrote the file."""

    name: StrictStr
    version: StrictStr


class CaseRecord(FileModel):
    """The case a design comes from, with its full TOML text (the plant is rebuilt from it)."""

    name: StrictStr
    source: StrictStr
    sha256: Sha256
    toml: StrictStr


class ThermalRecord(FileModel):
    """The case's temperature field."""

    distribution: Literal["none", "uniform", "sine"]
    amplitude_K: float


class ModelRecord(FileModel):
    """The reduced model: mesh, basis, flow, sizes (SI)."""

    mesh: Annotated[list[StrictInt], Field(min_length=2, max_length=2)]
    dofs: Annotated[StrictInt, Field(ge=1)]
    modes: Annotated[list[ModeLabel], Field(min_length=1)]
    omega_rad_s: Annotated[list[PositiveNum], Field(min_length=1)]
    lambda_: Annotated[float, Field(ge=0, alias="lambda")]
    mu_over_mach: Annotated[float, Field(ge=0)]
    thermal: ThermalRecord
    h_m: PositiveNum
    a_m: PositiveNum
    b_m: PositiveNum
    omega0_rad_s: PositiveNum


class PatchRef(FileModel):
    """A patch as the firmware sees it: its name and voltage limit (V).

    (Names are checked as C identifiers when the case is read, and again by code generation
    with the generated identifiers.)"""

    name: Annotated[StrictStr, Field(max_length=64)]
    V_max: PositiveNum


class PatchRecord(PatchRef):
    """One piezoceramic patch: elements, size, capacitances, voltage limit."""

    elements: Annotated[list[Annotated[list[StrictInt], Field(min_length=2, max_length=2)]], Field(min_length=1)]
    area_m2: PositiveNum
    thickness_m: PositiveNum
    Cp_farad: PositiveNum
    Cs_farad: PositiveNum


class DiscreteModel(FileModel):
    """The ZOH model of the plant at the firmware rate (y = C x + D u_prev)."""

    A: Matrix
    B: Matrix
    C: Matrix
    D: Matrix
    sample_period_s: Period


class LQRRecord(FileModel):
    """The state-feedback gain (u = -K x_hat) and its weights."""

    K: Matrix


class SensorRecord(FileModel):
    """One sensor of the observer."""

    name: Annotated[StrictStr, Field(max_length=64)]
    kind: Literal["displacement", "velocity", "acceleration", "patch"]
    sigma: Annotated[float, Field(ge=0)]
    x: Optional[float] = None
    y: Optional[float] = None
    patch: Optional[StrictStr] = None


class ObserverRecord(FileModel):
    """The Kalman current estimator: gain M, sensors, reading offsets."""

    form: Literal["current"] = "current"
    M: Matrix
    sensors: Annotated[list[SensorRecord], Field(min_length=1)]
    y_offset: Optional[Vector] = None


class ReductionRecord(FileModel):
    """``active.reduction``: the order of the law (``[control] order``) and the Hankel singular
    values of the sampled plant's stable part (:mod:`design.reduced_order`)."""

    order_setting: StrictStr
    order: Annotated[StrictInt, Field(ge=1)]
    full_order: Annotated[StrictInt, Field(ge=1)]
    n_unstable_kept: Annotated[StrictInt, Field(ge=0)]
    hankel_singular_values_kept: list[Annotated[float, Field(ge=0)]]
    hankel_singular_values_discarded: list[Annotated[float, Field(ge=0)]]
    error_bound: Annotated[float, Field(ge=0)]
    C_modal: Optional[Matrix] = None

    @model_validator(mode="after")
    def _counts(self):
        if self.order > self.full_order:
            raise ValueError(f"order {self.order} exceeds full_order {self.full_order}")
        if self.order < self.full_order and (
                self.n_unstable_kept + len(self.hankel_singular_values_kept) != self.order):
            raise ValueError(f"order {self.order}: n_unstable_kept + kept Hankel singular values = "
                             f"{self.n_unstable_kept + len(self.hankel_singular_values_kept)}")
        return self


class ActiveRecord(FileModel):
    """The discrete active law the controller firmware implements."""

    sample_period_s: Period
    rate_hz: PositiveNum
    u_max: Annotated[float, Field(gt=0, le=1.0)]
    V_max: Annotated[list[PositiveNum], Field(min_length=1)]
    discrete_model: DiscreteModel
    lqr: LQRRecord
    observer: ObserverRecord
    reduction: Optional[ReductionRecord] = None


def _active_sizes(a: ActiveRecord) -> None:
    """The matrices of the active law have consistent sizes (x: nx, u: m, y: p)."""
    dm = a.discrete_model
    nx = len(dm.A)
    if nx == 0:
        raise ValueError("active.discrete_model.A: empty")
    m, p = len(a.V_max), len(a.observer.sensors)
    for name, arr, shape in (("discrete_model.A", dm.A, (nx, nx)), ("discrete_model.B", dm.B, (nx, m)),
                             ("discrete_model.C", dm.C, (p, nx)), ("discrete_model.D", dm.D, (p, m)),
                             ("lqr.K", a.lqr.K, (m, nx)), ("observer.M", a.observer.M, (nx, p))):
        _shape(f"active.{name}", arr, shape)
    if a.observer.y_offset is not None:
        _shape("active.observer.y_offset", a.observer.y_offset, (p,))
    red = a.reduction
    if red is not None:
        if red.order != nx:
            raise ValueError(f"active.reduction.order: {red.order}, the law has {nx} states")
        if red.C_modal is not None:
            _shape("active.reduction.C_modal", red.C_modal, (p, red.full_order))
    if abs(a.sample_period_s - dm.sample_period_s) > 1e-12 * a.sample_period_s:
        raise ValueError("active.sample_period_s differs from active.discrete_model.sample_period_s")


class ScheduleAxis(FileModel):
    """Evenly spaced breakpoints of one scheduling input: ``n`` from ``lo`` to ``hi``."""

    lo: Annotated[float, Field(ge=0)]
    hi: Annotated[float, Field(ge=0)]
    n: Annotated[StrictInt, Field(ge=2, le=16)]
    breakpoints: list[float]

    @model_validator(mode="after")
    def _even(self):
        if not self.hi > self.lo:
            raise ValueError(f"hi ({self.hi:g}) must be above lo ({self.lo:g})")
        even = np.linspace(self.lo, self.hi, self.n)
        if len(self.breakpoints) != self.n or np.max(np.abs(np.asarray(self.breakpoints) - even)) > 1e-9 * self.hi:
            raise ValueError(f"breakpoints: must be {self.n} evenly spaced values from lo to hi")
        return self


class SchedulePoint(FileModel):
    """The law at one grid point (same state coordinates at every point)."""

    lambda_: Annotated[float, Field(ge=0, alias="lambda")]
    temperature: float
    A: Matrix
    B: Matrix
    C: Matrix
    D: Matrix
    K: Matrix
    M: Matrix
    y_offset: Vector
    q_s: Vector
    within_authority: bool
    r_weight: PositiveNum
    process_noise_fraction: PositiveNum = 0.1
    """Kalman process noise of this point's observer (fraction, ``control.process_noise`` scale)."""
    law: Literal["lqg", "off"] = "lqg"
    """"off": K = 0 here (do no harm: the uncontrolled panel is stable and no active law is robust)."""


class ScheduleRecord(FileModel):
    """``schedule``: the gain-scheduled active law over the envelope (:mod:`design.schedule`);
    ``points`` lambda-major, ``points[i * temperature.n + j]`` at (lambda[i], temperature[j]);
    ``robust_index``: the gain set used when a scheduling input is invalid."""

    kind: Literal["scheduled"]
    lambda_: ScheduleAxis = Field(alias="lambda")
    temperature: ScheduleAxis
    distribution: Literal["uniform", "sine"]
    robust_index: Annotated[StrictInt, Field(ge=0)]
    points: Annotated[list[SchedulePoint], Field(min_length=4)]

    @model_validator(mode="after")
    def _grid(self):
        nl, nt = self.lambda_.n, self.temperature.n
        if len(self.points) != nl * nt:
            raise ValueError(f"points: {len(self.points)} for a {nl} x {nt} grid")
        if self.robust_index >= len(self.points):
            raise ValueError(f"robust_index: {self.robust_index} is not a point index (< {len(self.points)})")
        for k, p in enumerate(self.points):
            lam, T = self.lambda_.breakpoints[k // nt], self.temperature.breakpoints[k % nt]
            if abs(p.lambda_ - lam) > 1e-9 * max(lam, 1.0) or abs(p.temperature - T) > 1e-9 * max(T, 1.0):
                raise ValueError(f"points[{k}]: at ({p.lambda_:g}, {p.temperature:g}), expected ({lam:g}, {T:g})")
        return self


def _schedule_sizes(a: ActiveRecord, s: Optional[ScheduleRecord]) -> None:
    """Every grid point's tables have the sizes of the single-point law's."""
    if s is None:
        return
    dm = a.discrete_model
    for k, p in enumerate(s.points):
        for name in ("A", "B", "C", "D"):
            _shape(f"schedule.points[{k}].{name}", getattr(p, name), np.asarray(getattr(dm, name)).shape)
        _shape(f"schedule.points[{k}].K", p.K, np.asarray(a.lqr.K).shape)
        _shape(f"schedule.points[{k}].M", p.M, np.asarray(a.observer.M).shape)
        _shape(f"schedule.points[{k}].y_offset", p.y_offset, (len(a.observer.sensors),))


class ShuntLaw(FileModel):
    """A shunt as the firmware sees it: the R-L branch and the synthetic inductor's limits."""

    patch: StrictStr
    R_ohm: Annotated[float, Field(ge=0)]
    L_henry: PositiveNum
    electrical_frequency_hz: PositiveNum
    current_limit_A: PositiveNum
    sample_period_s: Optional[Period] = None


class ShuntSchedule(FileModel):
    """``passive.schedule``: where the shunts are connected (:mod:`design.shunt_schedule`):
    lambda and temperature nodes (increasing), ``cell_on[j][i]`` for the cell [lambda[i],
    lambda[i+1]] x [temperature[j], temperature[j+1]], and the hysteresis half-widths."""

    lambda_: Annotated[list[float], Field(alias="lambda", min_length=2)]
    temperature: Annotated[list[float], Field(min_length=2)]
    cell_on: list[list[bool]]
    hysteresis_lambda: Annotated[float, Field(ge=0)]
    hysteresis_temperature: Annotated[float, Field(ge=0)]

    @model_validator(mode="after")
    def _shape(self):
        for name, x in (("lambda", self.lambda_), ("temperature", self.temperature)):
            if any(b <= a for a, b in zip(x, x[1:])):
                raise ValueError(f"passive.schedule.{name}: the nodes must increase")
        if len(self.cell_on) != len(self.temperature) - 1 or any(len(r) != len(self.lambda_) - 1 for r in self.cell_on):
            raise ValueError(f"passive.schedule.cell_on: need {len(self.temperature) - 1} rows of "
                             f"{len(self.lambda_) - 1} cells (temperature x lambda cells)")
        for name, h, x in (("hysteresis_lambda", self.hysteresis_lambda, self.lambda_),
                           ("hysteresis_temperature", self.hysteresis_temperature, self.temperature)):
            if h >= 0.5 * min(b - a for a, b in zip(x, x[1:])):
                raise ValueError(f"passive.schedule.{name}: {h} must be below half the smallest cell")
        return self


class PassiveFirmware(FileModel):
    """What code generation reads of ``passive``: the shunts' connected region, if scheduled."""

    schedule: Optional[ShuntSchedule] = None


class ShuntRecord(ShuntLaw):
    """One series R-L shunt and its synthetic-inductor firmware parameters."""

    mode: ModeLabel
    R_ohm: PositiveNum
    Cp_farad: PositiveNum
    Cs_farad: PositiveNum
    sample_period_s: Period


class FlutterRecord(FileModel):
    """Flutter boundaries of the full and the reduced model (null where none was found)."""

    lambda_cr_full: Optional[float] = None
    lambda_cr_reduced: Optional[float] = None
    lambda_cr_reduced_damped: Optional[float] = None
    lambda_over_lambda_cr: Optional[float] = None          # lambda / lambda_cr_full (undamped)
    lambda_cr_full_damped: Optional[float] = None          # the full model with the case's mu/M
    lambda_over_lambda_cr_damped: Optional[float] = None   # lambda / lambda_cr_full_damped (> 1: flutters)


class CaseName(FileModel):
    """The case a design comes from (its name makes the default C prefix)."""

    name: StrictStr


class ModelModes(FileModel):
    """The basis frequencies (rad/s) the test signals are built from."""

    omega_rad_s: Annotated[list[PositiveNum], Field(min_length=1)]


class PartsRecord(FileModel):
    """Which laws a design has: the active law, the shunts (and why the shunts are missing when
    the case asked for them: no R-L value adds damping; and why the active law is not scheduled
    when the case's ``[control] order`` overrode the default schedule)."""

    active: bool = True
    passive: bool = True
    passive_note: Optional[StrictStr] = None
    schedule_note: Optional[StrictStr] = None


class TargetRecord(FileModel):
    """The processor the firmware is for (``[target]``): core, clock (Hz; None for the host),
    budget (fraction of each law's period) and each law's rate (Hz; None when absent)."""

    core: Literal["cortex-m4f", "cortex-m3", "host"] = "cortex-m4f"
    clock_hz: Optional[PositiveNum] = None
    budget: Annotated[float, Field(gt=0, le=1.0)] = 0.7
    controller_rate_hz: Optional[PositiveNum] = None
    shunt_rate_hz: Optional[PositiveNum] = None


def _parts_agree(active, shunts: list) -> None:
    """A design has at least one law (the active law or one shunt)."""
    if active is None and not shunts:
        raise ValueError("active is null and shunts is empty: a design needs the active law or the shunts")


def _patch_refs(patches: list, active: ActiveRecord | None, shunts: list) -> None:
    """Every name that refers to a patch names one: patch names unique, one ``active.V_max``
    per patch, each shunt on a patch of the list and at most one shunt per patch (the design
    tunes one series R-L circuit per patch, :func:`design.shunt.tune`), each patch sensor on
    a patch of the list."""
    names = [p.name for p in patches]
    if len(set(names)) != len(names):
        raise ValueError(f"patches: duplicate names {names}")
    if active is not None and len(active.V_max) != len(patches):
        raise ValueError(f"active.V_max: {len(active.V_max)} entries for {len(patches)} patches")
    known = ", ".join(repr(n) for n in names)
    first: dict = {}
    for j, s in enumerate(shunts):
        if s.patch not in names:
            raise ValueError(f"shunts[{j}].patch: {s.patch!r} names no patch (the patches are {known})")
        if s.patch in first:
            raise ValueError(f"shunts[{j}].patch: patch {s.patch!r} already has a shunt (shunts[{first[s.patch]}]); "
                             "one series R-L shunt per patch")
        first[s.patch] = j
    for j, s in enumerate(active.observer.sensors if active is not None else []):
        if s.kind == "patch" and s.patch not in names:
            raise ValueError(f"active.observer.sensors[{j}].patch: {s.patch!r} names no patch "
                             f"(the patches are {known})")


class FirmwareDesign(FileModel):
    """What code generation reads of ``design.json``: the active law, the patches' limits
    and the shunts (:func:`flutterquell.codegen.generate.load_design`); ``active`` null or
    ``shunts`` empty for a passive-only or an active-only design."""

    schema_: Literal["flutterquell.design/1"] = Field(alias="schema")
    case: CaseName
    model: ModelModes
    patches: Annotated[list[PatchRef], Field(min_length=1)]
    active: Optional[ActiveRecord]
    shunts: list[ShuntLaw]
    schedule: Optional[ScheduleRecord] = None
    passive: Optional[PassiveFirmware] = None

    @model_validator(mode="after")
    def _sizes(self):
        _parts_agree(self.active, self.shunts)
        if self.active is not None:
            _active_sizes(self.active)
            _schedule_sizes(self.active, self.schedule)
            if len(self.patches) != len(self.active.V_max):
                raise ValueError(f"patches: {len(self.patches)} patches, active.V_max has "
                                 f"{len(self.active.V_max)} entries (one per patch)")
        elif self.schedule is not None:
            raise ValueError("schedule: a scheduled design needs its active law (active is null)")
        _patch_refs(self.patches, self.active, self.shunts)
        return self


class PlacementRecord(FileModel):
    """``placement``: where the patch layout came from (the GA's method, seed and settings) and
    its normalised fitness in [0, 1]; ``committed``: the case's layout is that GA's result (no
    search in this design: ``history`` empty, ``generations`` null)."""

    method: Literal["ga"]
    seed: Annotated[StrictInt, Field(ge=0)]
    fitness: Annotated[float, Field(ge=0, le=1)]
    committed: bool = False
    scheme: Literal["active", "passive"] = "passive"
    elements_per_patch: Annotated[StrictInt, Field(ge=1)]
    population: Annotated[StrictInt, Field(ge=2)]
    crossover: Annotated[float, Field(ge=0, le=1)]
    mutation: Annotated[float, Field(ge=0, le=1)]
    generations: Optional[StrictInt] = None
    history: list[float] = Field(default_factory=list)
    mean_history: list[float] = Field(default_factory=list)


class DesignFile(FileModel):
    """``design.json`` (schema ``flutterquell.design/1``; see :mod:`design.design_file`)."""

    schema_: Literal["flutterquell.design/1"] = Field(alias="schema")
    generator: Generator
    case: CaseRecord
    model: ModelRecord
    flutter: FlutterRecord
    patches: Annotated[list[PatchRecord], Field(min_length=1)]
    active: Optional[ActiveRecord]
    shunts: list[ShuntRecord]
    parts: PartsRecord = Field(default_factory=PartsRecord)
    target: TargetRecord = Field(default_factory=TargetRecord)
    passive: Optional[PassiveFirmware] = Field(default_factory=PassiveFirmware)
    sweeps: dict[str, Any] = Field(default_factory=dict)
    verification: dict[str, Any] = Field(default_factory=dict)
    placement: Optional[PlacementRecord] = None
    schedule: Optional[ScheduleRecord] = None

    @model_validator(mode="after")
    def _cross(self):
        _parts_agree(self.active, self.shunts)
        if self.active is not None:
            _active_sizes(self.active)
            _schedule_sizes(self.active, self.schedule)
        elif self.schedule is not None:
            raise ValueError("schedule: a scheduled design needs its active law (active is null)")
        _patch_refs(self.patches, self.active, self.shunts)
        if self.parts.active != (self.active is not None) or self.parts.passive != bool(self.shunts):
            raise ValueError(f"parts: {{active: {self.parts.active}, passive: {self.parts.passive}}} disagrees with "
                             f"active ({'a law' if self.active is not None else 'null'}) and shunts "
                             f"({len(self.shunts)})")
        return self


# --------------------------------------------------------------------------- analysis.json
class AnalysisFile(FileModel):
    """``analysis.json`` (``flutterquell analyze --out``): modes, buckling, flutter boundary."""

    case: StrictStr
    mesh: Annotated[list[StrictInt], Field(min_length=2, max_length=2)]
    dofs: Annotated[StrictInt, Field(ge=1)]
    frequencies_hz: Annotated[list[float], Field(min_length=1)]
    mode_labels: list[ModeLabel]
    lambda_cr: Optional[float] = None
    lambda_cr_damped: Optional[float] = None
    flutter_frequency_hz: Optional[float] = None
    equilibrium: Optional[Literal["flat", "buckled"]] = None     # the static state at lambda = 0
    static_w_over_h: Optional[float] = None
    instability: Optional[Literal["flutter", "divergence", "snap-through"]] = None
    lambda_divergence: Optional[float] = None
    lambda_cr_unheated: Optional[float] = None
    dT_cr_uniform: Optional[float] = None
    T0_cr_sine: Optional[float] = None


# --------------------------------------------------------------------------- reading
def problems(exc: ValidationError) -> list[str]:
    """``"<key path>: <reason>"`` per error of a file model."""
    return [f"{k}: {r}" if k else r for k, r in pydantic_problems(exc)]


def read_json(path, what: str, error=FileError) -> Any:
    """The JSON value of ``path`` (bounded size); ``error`` naming the file if unreadable."""
    p = Path(path)
    try:
        with open(p, "rb") as fh:
            raw = fh.read(MAX_FILE_BYTES + 1)
    except FileNotFoundError:
        raise error(f"{p}: no {what} here") from None
    except OSError as e:
        raise error(f"{p}: cannot read the {what} ({e.strerror or e})") from None
    if len(raw) > MAX_FILE_BYTES:
        raise error(f"{p}: larger than {MAX_FILE_BYTES} bytes, not a {what}")
    try:
        return json.loads(raw.decode("utf-8-sig"))
    except (UnicodeDecodeError, json.JSONDecodeError, RecursionError) as e:
        raise error(f"{p}: not valid JSON ({e})") from None


def validate(model: type[FileModel], data: Any, source: str, error=FileError):
    """``model`` of ``data`` or ``error`` listing ``"<source>: <key>: <reason>"`` lines."""
    try:
        return model.model_validate(data)
    except ValidationError as exc:
        raise error("\n".join(f"{source}: {p}" for p in problems(exc))) from None


def check_design(design: Any, source: str = "design.json", error=FileError, model=None):
    """The typed ``design.json`` (``model``: :class:`DesignFile` by default, or a reader's view
    such as :class:`FirmwareDesign`); a schema mismatch is named first, as one line."""
    if not isinstance(design, dict) or design.get("schema") != DESIGN_SCHEMA:
        got = design.get("schema") if isinstance(design, dict) else None
        raise error(f"{source}: not a flutterquell design (schema {got!r}, expected {DESIGN_SCHEMA!r})")
    return validate(model or DesignFile, design, source, error)


def read_design(path, error=FileError) -> tuple[dict, DesignFile]:
    """``(dict, typed model)`` of a ``design.json`` (the file, or the folder holding it)."""
    p = Path(path)
    if p.is_dir():
        p = p / "design.json"
    d = read_json(p, "design.json (run flutterquell design CASE --out DIR)", error)
    return d, check_design(d, str(p), error)
