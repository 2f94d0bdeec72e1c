"""The typed render context of the firmware templates.

The templates (``codegen/templates``) only place prepared text; what they may read is fixed
here as frozen dataclasses, one field per name a template reads, each with a one-line
description (units where the value is physical) in its ``doc`` metadata:

* :class:`FloatContext` (``double`` / ``float``) and :class:`FixedContext` (``fixed``), both
  extending the fields every numeric type shares, :class:`RenderContext`;
* the rows the templates loop over: :class:`SensorRow`, :class:`PatchRow`, :class:`ShuntRow`,
  :class:`CoefficientTable`, :class:`VectorRow` and their fixed-point extensions.

The builders live in :mod:`codegen.render` and :mod:`codegen.render_fixed`; this module holds
no logic beyond the type check of the fields. Constructing a context with a missing or an
unknown field is a ``TypeError``; a field of the wrong type is a :class:`TypeError` naming it
(a list given for a ``tuple[...]`` field is stored as a tuple, so no context is mutable). The
templates are rendered with ``jinja2.StrictUndefined``, so a template reading a name or an
attribute that is not a field fails at render time; ``tests/test_render_context.py`` checks that the
fields are exactly the names the templates read.
"""
from __future__ import annotations

import dataclasses
import typing
from dataclasses import dataclass, field

# the metadata key of the fields that are not template variables (render_files reads them)
NOT_TEMPLATE = "not_template"


def doc(text: str, template: bool = True):
    """A dataclass field described by ``text`` (``template=False``: not read by a template)."""
    return field(metadata={"doc": text, NOT_TEMPLATE: not template})


_HINTS: dict = {}


def _hints(cls) -> dict:
    if cls not in _HINTS:
        _HINTS[cls] = typing.get_type_hints(cls)
    return _HINTS[cls]


def _ok(value, hint) -> bool:
    """``value`` is of type ``hint`` (str, int, bool, a dataclass or tuple[X, ...])."""
    if typing.get_origin(hint) is tuple:
        item = typing.get_args(hint)[0]
        return isinstance(value, tuple) and all(_ok(v, item) for v in value)
    if hint is int:
        return isinstance(value, int) and not isinstance(value, bool)
    return isinstance(value, hint)


class _Checked:
    """Base of the context types: lists stored as tuples, every field type-checked."""

    def __post_init__(self):
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, list):
                value = tuple(value)
                object.__setattr__(self, f.name, value)
            hint = _hints(type(self))[f.name]
            if not _ok(value, hint):
                raise TypeError(f"{type(self).__name__}.{f.name}: expected {hint}, got {value!r:.80}")


Lines = tuple[str, ...]


# --------------------------------------------------------------------------- rows


@dataclass(frozen=True)
class SensorRow(_Checked):
    """One sensor (controller input) as the controller header lists it."""

    macro: str = doc("index macro of the sensor, <P>_Y_<NAME>")
    index: str = doc("its position in the input vector y, as an unsigned C literal ('0u')")
    comment: str = doc("comment text: kind, unit, position x, y [m], patch and full-scale range "
                       "[sensor unit]")


@dataclass(frozen=True)
class FixedSensorRow(SensorRow):
    """A sensor of the fixed-point firmware: its reading's Q format as well."""

    frac_macro: str = doc("the format macro of the reading, <P>_Y_<NAME>_FRAC")
    frac: str = doc("fraction bits of the 32-bit reading (decimal integer text)")
    frac_comment: str = doc("comment text: full scale and LSB of the reading [sensor unit]")


@dataclass(frozen=True)
class PatchRow(_Checked):
    """One patch (controller output) as the controller header lists it."""

    macro: str = doc("index macro of the patch, <P>_U_<NAME>")
    index: str = doc("its position in the command vector u, as an unsigned C literal")
    comment: str = doc("comment text: the patch name and V_max [V]")


@dataclass(frozen=True)
class FixedPatchRow(PatchRow):
    """A patch of the fixed-point firmware: the formats of its command and voltage as well."""

    frac_macro: str = doc("the format macro of the command u, <P>_U_<NAME>_FRAC")
    frac: str = doc("fraction bits of the command u (dimensionless, u = V / V_max)")
    frac_comment: str = doc("comment text: the LSB of u")
    volts_frac_macro: str = doc("the format macro of the patch voltage, <P>_VOLTS_<NAME>_FRAC")
    volts_frac: str = doc("fraction bits of the patch voltage [V]")
    volts_frac_comment: str = doc("comment text: the LSB of the voltage [V]")


@dataclass(frozen=True)
class ShuntRow(_Checked):
    """One synthetic-inductor shunt: index macro and its biquad."""

    macro: str = doc("index macro of the shunt, <P>_SHUNT_<PATCH NAME>")
    index: str = doc("its position in the shunt vectors, as an unsigned C literal")
    comment: str = doc("comment text: patch, R [ohm], L [H], electrical frequency [Hz], current "
                       "limit [A]")
    coefs: str = doc("the biquad coefficients b0, b1, b2, a1, a2 of the admittance (voltage [V] in, "
                     "current [A] out), comma-separated C literals (fixed: the integer coefficients)")
    sep: str = doc("',' after every row but the last (initialiser separator)")


@dataclass(frozen=True)
class FixedShuntRow(ShuntRow):
    """A shunt of the fixed-point firmware: coefficient shifts and signal formats as well."""

    shifts: str = doc("the rounding shifts of the integer biquad coefficients, unsigned C literals")
    v_frac_macro: str = doc("the format macro of the patch voltage, <P>_SHUNT_<NAME>_V_FRAC")
    v_frac: str = doc("fraction bits of the voltage input [V]")
    v_frac_comment: str = doc("comment text: full scale of the voltage [V]")
    i_frac_macro: str = doc("the format macro of the current, <P>_SHUNT_<NAME>_I_FRAC")
    i_frac: str = doc("fraction bits of the current output [A]")
    i_frac_comment: str = doc("comment text: LSB of the current [A]")


@dataclass(frozen=True)
class CoefficientTable(_Checked):
    """One constant coefficient table of controller.c."""

    name: str = doc("the C name of the table (<prefix>_AB, <prefix>_K, ...)")
    dims: str = doc("its C array dimensions ('[<P>_NX][<P>_NX + <P>_NU]')")
    lines: Lines = doc("initialiser lines, one brace group per matrix row")
    comment: Lines = doc("comment lines: what the table is, where in design.json it comes from, its units")


@dataclass(frozen=True)
class FixedCoefficientTable(CoefficientTable):
    """A coefficient table of the fixed-point controller: its integer C type as well."""

    ctype: str = doc("the C element type (int32_t, int64_t, uint_least8_t)")


@dataclass(frozen=True)
class VectorRow(_Checked):
    """One time step of a test-vector sequence."""

    text: str = doc("the step's values, comma-separated C literals (one per channel)")
    sep: str = doc("',' after every row but the last")


# --------------------------------------------------------------------------- contexts


@dataclass(frozen=True)
class RenderContext(_Checked):
    """The template names every numeric type shares (see :class:`FloatContext`, :class:`FixedContext`)."""

    # names, identification
    header: Lines = doc("the identification block at the top of every file (comment lines)")
    prefix: str = doc("the lower-case C prefix of every external name (fq_<case>_<d|f|q>)")
    P: str = doc("the prefix in upper case, the start of every macro")
    real: str = doc("the numeric type: 'double', 'float' or 'fixed'")
    case_name: str = doc("the case name as comment text")
    case_name_json: str = doc("the case name as a JSON string (manifest)")
    design_sha256: str = doc("sha256 of the design.json bytes, 64 hex digits")
    codegen_version: str = doc("version of the code generator")
    generator_version: str = doc("the generator string the firmware reports ('flutterquell codegen X')")
    sha_size: int = doc("size of the design_sha256 char array, terminating NUL included [chars]")
    version_size: int = doc("size of the generator-version char array, NUL included [chars]")
    ctl_header_name: str = doc("file name of the controller header, <prefix>_controller.h")
    ctl_source_name: str = doc("file name of the controller source, controller.c")
    sh_header_name: str = doc("file name of the shunt header, <prefix>_shunt.h")
    sh_source_name: str = doc("file name of the shunt source, shunt.c")
    # the laws of the design (codegen.parts): a one-law firmware has only that law's files and parts
    has_controller: bool = doc("the design has the active law (false: passive-only, no controller files)")
    has_shunt: bool = doc("the design has shunts (false: active-only, no shunt files)")
    # sizes
    nx: str = doc("state size 2n as an unsigned C literal ('28u')")
    ny: str = doc("number of sensors p as an unsigned C literal")
    nu: str = doc("number of patches m as an unsigned C literal")
    ns: str = doc("number of shunts as an unsigned C literal")
    nx_int: int = doc("state size 2n")
    ny_int: int = doc("number of sensors p")
    nu_int: int = doc("number of patches m")
    ns_int: int = doc("number of shunts")
    n_modes: int = doc("number of structural modes n of the reduced model (nx / 2 for a full-order law)")
    state_txt: str = doc("comment text: the law's state ('[q, dq/dt]', or balanced for a reduced-order law)")
    nx_note: str = doc("comment text: where nx comes from ('2 x n modes' or the reduced order)")
    modes: str = doc("comment text: the (m, n) half-wave numbers of the modes")
    # timing and limits
    sample_period: str = doc("controller sample period [s], C literal of the numeric type (fixed: double)")
    sample_period_txt: str = doc("controller sample period [s], 9 significant digits, for comments")
    rate_txt: str = doc("controller sample rate [Hz], 9 significant digits, for comments")
    shunt_sample_period: str = doc("shunt sample period [s], C literal (fixed: double)")
    shunt_sample_period_txt: str = doc("shunt sample period [s], 9 significant digits, for comments")
    u_max_txt: str = doc("command limit |u| <= u_max (dimensionless, u = V / V_max), for comments")
    fault_after: int = doc("consecutive invalid samples after which a channel is faulted [samples]")
    # rows and tables
    sensors: tuple[SensorRow, ...] = doc("the sensors, in input order")
    patches: tuple[PatchRow, ...] = doc("the patches, in command order")
    shunts: tuple[ShuntRow, ...] = doc("the shunts, in design.json order")
    ctl_tables: tuple[CoefficientTable, ...] = doc("the controller's coefficient tables")
    shunt_limits: Lines = doc("initialiser lines of the shunt current limits [A] (fixed: in the "
                              "current formats)")
    shunt_ranges: Lines = doc("initialiser lines of the shunt voltage full-scale ranges [V] (fixed: "
                              "in the voltage formats, int64)")
    # gain schedule (codegen.render_schedule; a fixed-gain firmware: scheduled false, the rest empty)
    scheduled: bool = doc("the law is gain-scheduled (design.json schedule): working tables in the state")
    tab: str = doc("what precedes a working table's name in C: '<prefix>_' (static tables) or 's->' (scheduled)")
    sched_tables: tuple[CoefficientTable, ...] = doc("the const grid tables <prefix>_G_* (one entry per grid point)")
    sched_ncx: int = doc("stored columns of C (the union of every grid point's non-zero columns)")
    sched_has_D: bool = doc("some grid point has a non-zero D (the D table is stored)")
    sched_has_yoff: bool = doc("some grid point has a non-zero y_offset (the y_offset table is stored)")
    sched_header: Lines = doc("controller.h lines: documentation and macros of the scheduling inputs")
    sched_consts: Lines = doc("controller.c lines: the grid axes' lo, hi and scale constants")
    schedule_json: str = doc("JSON: the manifest's schedule entry (grid, robust index, status bits), 'null' if none")
    mac_schedule: int = doc("multiply-adds of one table load (bilinear blend of the working tables and K M)")
    tv_sched: Lines = doc("test_vectors.h rows of the schedule cases: inputs, expected status and K")
    tv_sched_n: str = doc("number of schedule cases, unsigned C literal")
    tv_sched_point: Lines = doc("(lambda, temperature) of the test vectors' operating point, C literals")
    # shunt schedule (codegen.render_shunt_schedule; an always-connected shunt: shunt_scheduled false)
    shunt_scheduled: bool = doc("the shunts are connected only in a region (design.json passive.schedule)")
    sched_sh_off: Lines = doc("shunt.c lines: the off law's biquads, one brace group per shunt")
    sched_sh_lam: Lines = doc("shunt.c lines: the region's lambda nodes")
    sched_sh_t: Lines = doc("shunt.c lines: the region's temperature nodes (K)")
    sched_sh_cells: Lines = doc("shunt.c lines: the cell flags, one brace group per temperature cell")
    sched_sh_h: str = doc("the hysteresis half-widths (lambda, K), C literals")
    sched_sh_n_lam: int = doc("number of lambda nodes")
    sched_sh_n_t: int = doc("number of temperature nodes")
    sched_sh_box: str = doc("the region's box, for comments")
    sched_sh_invalid: str = doc("what an invalid or out-of-box input gives, for comments")
    sched_sh_invalid_value: str = doc("the connection an invalid input gives, C literal")
    sched_sh_events: tuple = doc("test runner: (step, lam, lam_valid, t, t_valid) scheduling events")
    shunt_schedule_json: str = doc("JSON: the manifest's shunt_schedule entry, 'null' if none")
    # operation counts
    mac_output: int = doc("multiply-adds of the controller's output half per step")
    mac_update: int = doc("multiply-adds of the controller's update half per step")
    mac_controller: int = doc("multiply-adds of one controller step (output + update)")
    mac_shunt: int = doc("multiply-adds of one step of all shunts")
    # test vectors
    tv_reset_steps: str = doc("steps after which the test runner resets the law, unsigned C literal")
    tv_steps: str = doc("controller test-vector steps, unsigned C literal")
    tv_shunt_steps: str = doc("shunt test-vector steps, unsigned C literal")
    tv_steps_int: int = doc("controller test-vector steps")
    tv_saturated_steps: int = doc("controller test-vector steps with a saturated command")
    tv_shunt_saturated_steps: int = doc("shunt test-vector steps with a limited current")
    tv_y: tuple[VectorRow, ...] = doc("sensor readings per step [sensor units] (fixed: raw codes)")
    tv_u: tuple[VectorRow, ...] = doc("expected commands per step (dimensionless; fixed: the bit-exact model)")
    tv_volts: tuple[VectorRow, ...] = doc("expected patch voltages per step [V] (fixed: bit-exact model)")
    tv_v: tuple[VectorRow, ...] = doc("shunt voltage inputs per step [V] (fixed: raw codes)")
    tv_i: tuple[VectorRow, ...] = doc("expected shunt currents per step [A] (fixed: bit-exact model)")
    tv_fault: Lines = doc("initialiser lines of the expected controller fault word per step")
    tv_input_fault: Lines = doc("initialiser lines of the expected invalid-input mask per step")
    tv_shunt_fault: Lines = doc("initialiser lines of the expected shunt fault word per step")
    tv_shunt_input_fault: Lines = doc("initialiser lines of the expected shunt invalid-input mask per step")
    tv_u_atol: Lines = doc("initialiser lines of the absolute tolerance on u per patch (fixed: [LSB])")
    tv_volts_atol: Lines = doc("initialiser lines of the absolute tolerance on volts [V] (fixed: [LSB])")
    tv_i_atol: Lines = doc("initialiser lines of the absolute tolerance on i [A] (fixed: [LSB])")
    tv_i_max: Lines = doc("initialiser lines of the shunt current limits [A] (fixed: in i's format)")
    tol_note: Lines = doc("comment lines: how the tolerances are derived")
    tv_description: Lines = doc("comment lines: what the test sequences hold")
    # manifest (JSON text)
    tol_u_list: str = doc("JSON list: the tolerance on u per patch (dimensionless)")
    tol_i_list: str = doc("JSON list: the tolerance on i per shunt [A]")
    bound_u_list: str = doc("JSON list: the derived error bound on u per patch")
    bound_i_list: str = doc("JSON list: the derived error bound on i per shunt [A]")
    sensor_names_json: str = doc("JSON list of the sensor names")
    patch_names_json: str = doc("JSON list of the patch names")
    shunt_names_json: str = doc("JSON list of the shunts' patch names")
    u_max_json: str = doc("JSON number: the command limit (dimensionless)")
    sample_period_json: str = doc("JSON number: the controller sample period [s]")
    i_max_json: str = doc("JSON list: the shunt current limits [A]")
    V_max_json: str = doc("JSON list: the full-scale patch voltages [V per unit command]")
    fault_after_json: str = doc("JSON number: fault_after [samples]")
    y_range_json: str = doc("JSON list: the sensor full-scale ranges [sensor units]")
    v_range_json: str = doc("JSON list: the shunt voltage full-scale ranges [V]")
    files_json: str = doc("JSON list: the names of the files of the firmware folder, sorted")
    fixed_point_json: str = doc("JSON: the fixed-point facts (formats, back-to-back errors), 'null' "
                                "for floating point")
    stability_json: str = doc("JSON: closed_loop_spectral_radius (the design model with the controller: "
                              "must be < 1), controller_spectral_radius (the controller alone: reported), "
                              "controller_stable, closed_loop_stable, error_bound_method")

    def template_vars(self) -> dict:
        """{name: value} of the fields the templates read (shallow: rows stay typed)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)
                if not f.metadata.get(NOT_TEMPLATE)}


@dataclass(frozen=True)
class FloatContext(RenderContext):
    """The render context of a floating-point firmware (``double`` or ``float``)."""

    sfx: str = doc("suffix of the fq_util.h helpers of the type ('_d' or '_f')")
    u_max: str = doc("command limit (dimensionless), C literal")
    zero: str = doc("0 as a C literal of the type")
    one: str = doc("1 as a C literal of the type")
    innovation_expr: str = doc("C expression of the innovation of sensor i, (y - y_offset) - yp")
    yp_expr: str = doc("C expression of the predicted reading yp of sensor i (structural zeros left out)")
    a2_zero: bool = doc("every shunt biquad has a2 = 0 (the a2 term is left out)")
    tv_rtol: str = doc("relative tolerance of the test vectors, C literal")
    tv_u_max: str = doc("the command limit u_max (dimensionless), C literal, for the test runner")
    tv_sched_tol: str = doc("absolute tolerance of the schedule cases' K entries, C literal")

    def __post_init__(self):
        super().__post_init__()
        if self.real not in ("double", "float"):
            raise TypeError(f"FloatContext.real: 'double' or 'float', got {self.real!r}")


@dataclass(frozen=True)
class FixedContext(RenderContext):
    """The render context of the fixed-point firmware (32-bit Q formats)."""

    sensors: tuple[FixedSensorRow, ...] = doc("the sensors, in input order, with their formats")
    patches: tuple[FixedPatchRow, ...] = doc("the patches, in command order, with their formats")
    shunts: tuple[FixedShuntRow, ...] = doc("the shunts, with integer coefficients and formats")
    sched_sh_off_shift: Lines = doc("shunt.c lines: the off law's three shifts per shunt (scheduled shunts)")
    ctl_tables: tuple[FixedCoefficientTable, ...] = doc("the controller's integer tables and shifts")
    sched_tables: tuple[FixedCoefficientTable, ...] = doc("the const integer grid tables <prefix>_G_* (scheduled)")
    headroom_txt: str = doc("headroom factor of the formats over the measured signal ranges")
    input_headroom_txt: str = doc("least full scale of an input's format over its declared range")
    tv_u_ref: tuple[VectorRow, ...] = doc("double reference commands rounded to u's format [codes]")
    tv_volts_ref: tuple[VectorRow, ...] = doc("double reference voltages rounded to volts' format [codes]")
    tv_i_ref: tuple[VectorRow, ...] = doc("double reference currents rounded to i's format [codes]")
    tv_u_max: Lines = doc("initialiser lines of the command limit per patch, in u's format [codes]")
    tv_valid: Lines = doc("initialiser lines of the in.valid sensor mask per step")
    tv_shunt_valid: Lines = doc("initialiser lines of the in.valid shunt-voltage mask per step")
    sched_frac: int = doc("fixed point: fraction bits of the cell fractions (the weights have twice as many)")
    sched_weight_bits: int = doc("fixed point: fraction bits of the four bilinear weights (they sum to 2^this)")
    ranges_text: str = doc("the signal_ranges.json text written beside the firmware", template=False)

    def __post_init__(self):
        super().__post_init__()
        if self.real != "fixed":
            raise TypeError(f"FixedContext.real: 'fixed', got {self.real!r}")


def row_type(ctx_type, name: str):
    """The row type of the ``tuple[Row, ...]`` field ``name`` of ``ctx_type`` (None: not rows)."""
    hint = _hints(ctx_type)[name]
    if typing.get_origin(hint) is tuple:
        item = typing.get_args(hint)[0]
        if dataclasses.is_dataclass(item):
            return item
    return None
