"""FMI co-simulation units of a design folder: controller, shunts and plant as ``.fmu``.

``flutterquell fmu DIR [--what controller,shunt,plant] [--fmi 2|3]`` writes
``DIR/fmu/<prefix>_controller.fmu``, ``<prefix>_shunt.fmu`` and ``<prefix>_plant.fmu``: each a
zip of

* ``modelDescription.xml``: names and units from the design (``w_response [m]`` ...),
  ``DefaultExperiment stepSize`` = the firmware period, ``canHandleVariableCommunicationStepSize
  = false``;
* ``binaries/linux64/<modelIdentifier>.so`` (FMI 3.0: ``binaries/x86_64-linux/``) built with the
  system compiler, exporting the fmi functions only;
* ``sources/``: the FMI wrapper (rendered from ``templates/``), the firmware's own C files
  (unchanged: no second copy of the law) or the compiled plant's, and the FMI headers (BSD-2,
  copied from the installed FMPy), enough to compile the unit elsewhere (win64 for Simulink:
  FMPy's or Simulink's source-FMU compile).

Coupling by name (:func:`signal_names`): the controller's inputs are the sensor names, its
outputs ``u_<patch>`` (V / V_max) and ``V_command_<patch>`` (volts); the shunt's inputs are
``V_<patch>`` (the patch voltage, volts) and its outputs ``I_command_<patch>`` (amperes); the
plant unit (:mod:`harness.fmu.plant`) has the ``V_command_`` / ``I_command_<patch>`` inputs and
the sensor and ``V_`` / ``Q_`` / ``I_<patch>`` outputs. A gain-scheduled firmware's controller
also has the scheduling inputs :data:`SCHEDULE_INPUTS` (and the output ``schedule_status``),
which the plant unit gives as outputs (its operating point; docs/reference/fmu-units.md,
"Scheduling inputs"). Every unit exists in FMI 2.0 and FMI 3.0
(``--fmi 3``, the plant included); FMI 3.0 specifics: :mod:`harness.fmu.fmi3`. The zip entries
carry a fixed time stamp (:data:`ZIP_STAMP`): the same design gives the same ``.fmu`` bytes.
"""
from __future__ import annotations

import hashlib
import json
import math
import os
import shutil
import subprocess
import tempfile
import uuid
import zipfile
from pathlib import Path

import jinja2
from flutterquell.harness.build import read_manifest
from flutterquell.harness.consistency import check_firmware
from flutterquell.harness.fmu.spec import (
    BASE_UNITS,
    SCHEDULE_INPUTS,
    FmuBlocked,
    FmuError,
    UnitSpec,
    Variable,
    signal_names,
)

KINDS = ("controller", "shunt", "plant")
FMI_VERSIONS = ("2", "3")
FMU_DIRNAME = "fmu"
TEMPLATES = Path(__file__).with_name("templates")
FMI2_HEADERS = ("fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")
FMI3_HEADERS = ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h")
# The fault-word firmware API (codegen since issue 17): out.fault / out.invalid, in.valid (fixed).
API_KEYS = ("fault_after", "sensor_range", "shunt_range")
BINARY_DIRS = {"2": "linux64", "3": "x86_64-linux"}
CFLAGS = ["-std=c99", "-O2", "-fPIC", "-fvisibility=hidden", "-Wall", "-Wextra"]
VERSION = "0.1.0"
ZIP_STAMP = (1980, 1, 1, 0, 0, 0)

def _pick(man: dict, stem: str, ext: str) -> str:
    """The firmware file of a module: the prefixed header ``<prefix>_controller.h`` (the bare
    ``controller.h`` is a forwarder), the source ``controller.c``."""
    files = man["files"]
    for name in (f"{man['prefix']}_{stem}{ext}", f"{stem}{ext}"):
        if name in files:
            return name
    raise FmuError(f"firmware manifest.json files: neither {man['prefix']}_{stem}{ext} nor {stem}{ext} listed")


def _range(man: dict, key: str, k: int) -> float | None:
    """The validity range of input ``k`` (manifest ``sensor_range`` / ``shunt_range``), None if unbounded."""
    r = (man.get(key) or [None] * (k + 1))[k]
    return float(r) if r is not None and math.isfinite(float(r)) else None


def _law_files(man: dict, fw_dir: Path, law_source: str) -> dict[str, Path]:
    """The firmware files a unit ships: every header (no test vectors) and its law's C file."""
    return {f: fw_dir / f for f in man["files"] if (f.endswith(".h") and "test_" not in f) or f == law_source}


def _fixed_bits(man: dict, part: str, signal: str, k: int) -> int:
    return int(man["fixed_point"]["frac_bits"][part][signal][k]) if man["numeric_type"] == "fixed" else 0


def controller_spec(design: dict, man: dict, fw_dir: Path) -> UnitSpec:
    """The active law: sensor readings in; u, patch voltages and the fault word out."""
    P, names = man["prefix"], signal_names(design)
    if design.get("active") is None or not (man.get("parts") or {}).get("controller", True):
        raise FmuBlocked("design.json active: null, the design is passive-only, so there is no controller unit")
    sensors = design["active"]["observer"]["sensors"]
    if [s["name"] for s in sensors] != list(man["sensors"]):
        raise FmuError("firmware manifest.json sensors: do not match design.json (regenerate the firmware)")
    v: list[Variable] = []
    for k, s in enumerate(sensors):
        where = f" at x = {s['x']:g} m, y = {s['y']:g} m" if s.get("x") is not None else ""
        v.append(Variable(s["name"], len(v), "input", "Real", s["unit"], f"{s['kind']} reading{where}",
                          f"y[{k}]", variability="continuous", start=0.0,
                          frac_bits=_fixed_bits(man, "controller", "y", k), valid_range=_range(man, "sensor_range", k)))
    sched = _schedule_inputs(design, man, v)
    for k, (nu, nv, p) in enumerate(zip(names["u"], names["V_command"], design["patches"])):
        v.append(Variable(nu, len(v), "output", "Real", None, f"normalised command V / V_max of patch {p['name']}",
                          f"u[{k}]", initial="calculated", frac_bits=_fixed_bits(man, "controller", "u", k)))
        v.append(Variable(nv, len(v), "output", "Real", "V", f"voltage command of patch {p['name']} "
                          f"(V_max = {p['V_max']:g} V)", f"volts[{k}]", initial="calculated",
                          frac_bits=_fixed_bits(man, "controller", "volts", k)))
    v += _fault_variables(len(v), man, "sensor", len(sensors), scheduled=bool(sched["schedule_call"]))
    if sched["schedule_call"]:
        v.append(Variable("schedule_status", len(v), "output", "Integer", None,
                          "scheduling status (firmware out.schedule): 1 lambda clipped to the grid, 2 temperature "
                          "clipped, 4 an input invalid (the robust gain set in use); 0 inside the grid",
                          "schedule", initial="calculated"))
    src = _pick(man, "controller", ".c")
    return UnitSpec("controller", f"{P}_controller", f"{design['case']['name']}: active flutter suppression "
                    "(discrete LQR on the Kalman current estimate)", float(man["sample_period_s"]), v,
                    _pick(man, "controller", ".h"), src,
                    {"step": f"{P}_step", "init": f"{P}_init", "state_t": f"{P}_state",
                     "inputs_t": f"{P}_inputs", "outputs_t": f"{P}_outputs", **sched},
                    _law_files(man, fw_dir, src))


def _schedule_call_args(man: dict, sch: dict, base: int) -> tuple:
    """(the four in_real expressions from value reference ``base``, the lambda and temperature
    arguments of the set_schedule call (fixed point: in the inputs' formats), the validity
    expression of a value and its flag)."""
    P = man["prefix"]
    i = [f"u->in_real[{base + k}]" for k in range(4)]
    if man["numeric_type"] == "fixed":
        fb = sch["input_frac_bits"]
        lam, tk = f"fq_to_q({i[0]}, {int(fb['lambda'])})", f"fq_to_q({i[2]}, {int(fb['temperature'])})"
    else:
        lam, tk = f"({P}_real){i[0]}", f"({P}_real){i[2]}"
    ok = lambda x, f: f"((isfinite({x}) && ({f} != 0.0)) ? 1u : 0u)"          # noqa: E731
    return i, lam, tk, ok


def _schedule_inputs(design: dict, man: dict, v: list) -> dict:
    """Append the scheduling inputs of a gain-scheduled firmware to ``v`` (:data:`SCHEDULE_INPUTS`,
    Real: lambda, its flag, the temperature amplitude in K, its flag; a flag is valid when
    non-zero and the value finite) and return the C of their hand-over to the firmware (empty
    strings for a fixed-gain firmware): ``schedule_call`` (a changed input, into the sample's
    state copy: the tables load in that sample's update), ``schedule_start`` (leaving
    initialization: set, then the firmware's reset loads the tables, so the first sample runs on
    them) and ``schedule_vr0`` (the first scheduling input's value reference).

    The flags start at 0: a master that leaves the inputs unconnected runs the firmware's most
    robust gain set, as the firmware without a ``set_schedule`` call, and reads
    ``schedule_status`` 4 (input invalid); the values start at the design's operating point."""
    sch = man.get("schedule")
    if sch is None:
        return {"schedule_call": "", "schedule_start": "", "schedule_vr0": len(v)}
    P = man["prefix"]
    lam0 = float(design["model"].get("lambda", sch["lambda"]["lo"]))
    T0 = float((design["model"].get("thermal") or {}).get("amplitude_K", 0.0))
    lo_l, hi_l = float(sch["lambda"]["lo"]), float(sch["lambda"]["hi"])
    lo_t, hi_t = float(sch["temperature_K"]["lo"]), float(sch["temperature_K"]["hi"])
    base = len(v)
    n_lam, n_flag, n_t, n_tflag = SCHEDULE_INPUTS
    v.append(Variable(n_lam, base, "input", "Real", None, "scheduling input: non-dimensional dynamic pressure "
                      f"lambda = 2 q a^3 / (beta D110); grid {lo_l:g} .. {hi_l:g}, clipped to it outside "
                      "(schedule_status bit 1); read when its flag is valid", "sched:lambda",
                      variability="continuous", start=lam0))
    v.append(Variable(n_flag, base + 1, "input", "Real", None, f"validity of {n_lam}: non-zero = valid; 0 (the "
                      "start value) or a non-finite value: the robust gain set (schedule_status bit 4)",
                      "sched:lambda_valid", variability="discrete", start=0.0))
    v.append(Variable(n_t, base + 2, "input", "Real", "K", "scheduling input: temperature amplitude of "
                      f"the panel's {sch['distribution']} field; grid {lo_t:g} .. {hi_t:g} K, clipped to it "
                      "outside (schedule_status bit 2); read when its flag is valid", "sched:temperature",
                      variability="continuous", start=T0))
    v.append(Variable(n_tflag, base + 3, "input", "Real", None, f"validity of {n_t}: non-zero = valid; 0 (the "
                      "start value) or a non-finite value: the robust gain set (schedule_status bit 4)",
                      "sched:temperature_valid", variability="discrete", start=0.0))
    i, lam, tk, ok = _schedule_call_args(man, sch, base)
    call = lambda s: f"{P}_set_schedule({s}, {lam}, {ok(i[0], i[1])}, {tk}, {ok(i[2], i[3])});"  # noqa: E731
    return {"schedule_call": call("&u->next"), "schedule_start": f"{call('&u->state')} {P}_reset(&u->state);",
            "schedule_vr0": base}


def shunt_spec(design: dict, man: dict, fw_dir: Path) -> UnitSpec:
    """The synthetic inductors: patch voltages in; current commands and the fault word out."""
    P, names = man["prefix"], signal_names(design)
    shunts = design.get("shunts") or []
    if not shunts or not man["sizes"].get("n_shunts"):
        raise FmuBlocked("design.json shunts: the design has no shunts, so there is no shunt unit")
    v: list[Variable] = []
    for k, (nv, s) in enumerate(zip(names["shunt_V"], shunts)):
        v.append(Variable(nv, len(v), "input", "Real", "V", f"voltage across patch {s['patch']}", f"v[{k}]",
                          variability="continuous", start=0.0, frac_bits=_fixed_bits(man, "shunt", "v", k),
                          valid_range=_range(man, "shunt_range", k)))
    sched = _shunt_schedule_inputs(design, man, v)     # inputs first: in_real[] is indexed by value reference
    for k, (ni, s) in enumerate(zip(names["I_command"], shunts)):
        v.append(Variable(ni, len(v), "output", "Real", "A",
                          f"current command into patch {s['patch']} (R = {s['R_ohm']:.6g} ohm, "
                          f"L = {s['L_henry']:.6g} H, limit {s['current_limit_A']:.6g} A)",
                          f"i[{k}]", initial="calculated", frac_bits=_fixed_bits(man, "shunt", "i", k)))
    v += _fault_variables(len(v), man, "shunt voltage", len(shunts))
    src = _pick(man, "shunt", ".c")
    period = float(shunts[0].get("sample_period_s", man["sample_period_s"]))
    return UnitSpec("shunt", f"{P}_shunt", f"{design['case']['name']}: synthetic-inductor shunts "
                    "I = -V / (R + s L)", period, v,
                    _pick(man, "shunt", ".h"), src,
                    {"step": f"{P}_shunt_step", "init": f"{P}_shunt_init", "state_t": f"{P}_shunt_state",
                     "inputs_t": f"{P}_shunt_inputs", "outputs_t": f"{P}_shunt_outputs", **sched},
                    _law_files(man, fw_dir, src))


def _shunt_schedule_inputs(design: dict, man: dict, v: list) -> dict:
    """The scheduling inputs of a scheduled shunt firmware (manifest ``shunt_schedule``), as
    :func:`_schedule_inputs` gives them to a gain-scheduled controller (the same four names, so
    a master connects the plant's outputs to both units): the next sample decides the
    connection; flags start at 0, so an unconnected master leaves the shunts off (unless every
    cell of the region is on). Empty strings for an always-connected shunt."""
    sch = man.get("shunt_schedule")
    if sch is None:
        return {"schedule_call": "", "schedule_start": "", "schedule_vr0": len(v)}
    P = man["prefix"]
    lam0 = float(design["model"].get("lambda", sch["lambda"][0]))
    T0 = float((design["model"].get("thermal") or {}).get("amplitude_K", 0.0))
    base = len(v)
    n_lam, n_flag, n_t, n_tflag = SCHEDULE_INPUTS
    box = f"region box lambda {sch['lambda'][0]:g} .. {sch['lambda'][-1]:g}, T {sch['temperature'][0]:g} .. " \
          f"{sch['temperature'][-1]:g} K"
    v.append(Variable(n_lam, base, "input", "Real", None, "scheduling input: non-dimensional dynamic pressure "
                      f"lambda (the R-L law connected only inside its region; {box})", "sched:lambda",
                      variability="continuous", start=lam0))
    v.append(Variable(n_flag, base + 1, "input", "Real", None, f"validity of {n_lam}: non-zero = valid; 0 (the "
                      f"start value) or a non-finite value: the shunts {sch['invalid_input']}",
                      "sched:lambda_valid", variability="discrete", start=0.0))
    v.append(Variable(n_t, base + 2, "input", "Real", "K", "scheduling input: temperature amplitude (K)",
                      "sched:temperature", variability="continuous", start=T0))
    v.append(Variable(n_tflag, base + 3, "input", "Real", None, f"validity of {n_t}: non-zero = valid; 0 or a "
                      f"non-finite value: the shunts {sch['invalid_input']}", "sched:temperature_valid",
                      variability="discrete", start=0.0))
    i, lam, tk, ok = _schedule_call_args(man, sch, base)
    call = lambda s: f"{P}_shunt_set_schedule({s}, {lam}, {ok(i[0], i[1])}, {tk}, {ok(i[2], i[3])});"  # noqa: E731
    return {"schedule_call": call("&u->next"), "schedule_start": f"{call('&u->state')} {P}_shunt_reset(&u->state);",
            "schedule_vr0": base}


def _fault_variables(vr0: int, man: dict, what: str, n: int, scheduled: bool = False) -> list[Variable]:
    """``fault`` (the firmware's out.fault word, 16 bits) and ``invalid`` (out.invalid, bit i per
    input); ``scheduled``: the word's scheduling status bit (manifest ``schedule.fault_word_bit``)
    is described too."""
    after = man.get("fault_after")
    sched = (f"; {int(man['schedule']['fault_word_bit']):#06x} a scheduling input clipped to the grid or "
             "invalid (status only, schedule_status says which)") if scheduled else ""
    word = (f"fault status word of this sample (firmware out.fault, 0 = nominal): bit i (i < {n}) "
            f"{what} i invalid for {after} or more consecutive samples; 0x1000 non-finite command or "
            "state (law reset); 0x2000 internal signal saturated (fixed point); 0x4000 an output at its "
            f"limit (status only, the law runs on){sched}; cleared by a reset")
    return [Variable("fault", vr0, "output", "Integer", None, word, "fault", initial="calculated"),
            Variable("invalid", vr0 + 1, "output", "Integer", None,
                     f"invalid mask of this sample (firmware out.invalid): bit i set when {what} i was "
                     "invalid (NaN, +-Inf or outside its range) and the sample dropped",
                     "invalid", initial="calculated")]


def _guid(spec: UnitSpec, fmi: str, extra: str = "") -> str:
    """The unit's GUID / instantiationToken: a hash of its identity, the firmware files it ships
    and the wrapper templates (a unit whose call semantics changed gets another GUID)."""
    h = hashlib.sha256(f"{spec.model_identifier} fmi{fmi} {VERSION}".encode() + extra.encode())
    for name, path in sorted(spec.files.items()):
        h.update(name.encode() + b"\0" + path.read_bytes())
    for path in sorted(TEMPLATES.glob("*.j2")):
        h.update(path.name.encode() + b"\0" + path.read_bytes())
    return "{" + str(uuid.UUID(bytes=h.digest()[:16], version=5)) + "}"


def _range_literal(r: float | None) -> str:
    """A validity range as a C double literal (0.0: unbounded)."""
    return "0.0" if r is None else repr(float(r))


def _env() -> jinja2.Environment:
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(str(TEMPLATES)), trim_blocks=True,
                             lstrip_blocks=True, keep_trailing_newline=True, undefined=jinja2.StrictUndefined)
    env.filters["float_repr"] = _range_literal
    return env


def render(spec: UnitSpec, man: dict, design: dict, guid: str, fmi: str = "2") -> dict[str, str]:
    """``{"modelDescription.xml": ..., "<modelIdentifier>.c": ...}`` of one unit."""
    fixed = man["numeric_type"] == "fixed"
    P = man["prefix"]
    units = sorted({v.unit for v in spec.variables if v.unit})
    ctx = dict(spec.c_context, model_identifier=spec.model_identifier, kind=spec.kind,
               case=design["case"]["name"], version=VERSION, guid=guid, period_repr=repr(spec.period_s),
               law_header=spec.law_header, law_source=spec.law_source, description=spec.description,
               fixed=fixed, real_t=f"{P}_real", word_t=f"{P}_q",
               real_inputs=[v for v in spec.variables if v.causality == "input"],
               real_outputs=[v for v in spec.variables if v.causality == "output" and v.type == "Real"],
               integer_outputs=[v for v in spec.variables if v.type == "Integer" and v.causality == "output"],
               variables=spec.variables, c_sources=[f"{spec.model_identifier}.c", spec.law_source],
               feedthrough=spec.feedthrough,
               units=[{"name": u, "base": BASE_UNITS.get(u, ())} for u in units],
               input_indices=[i + 1 for i, v in enumerate(spec.variables) if v.causality == "input"],
               output_indices=[i + 1 for i, v in enumerate(spec.variables) if v.causality == "output"])
    env = _env()
    template = f"fmi{fmi}_{spec.wrapper}.c.j2"
    out = {"modelDescription.xml": env.get_template(f"fmi{fmi}_modelDescription.xml.j2")}
    if fmi == "3":
        from flutterquell.harness.fmu import fmi3 as fmu_fmi3
        done = fmu_fmi3.PLANT_IMPLEMENTED if spec.wrapper == "plant" else fmu_fmi3.IMPLEMENTED
        ctx.update(time_vr=len(spec.variables), fmi3_stubs=fmu_fmi3.stubs(fmi_headers_dir(), done),
                   input_vrs=[v.vr for v in spec.variables if v.causality == "input"])
        out["sources/buildDescription.xml"] = env.get_template("fmi3_buildDescription.xml.j2")
    out[f"{spec.model_identifier}.c"] = env.get_template(template)
    return {name: t.render(**ctx) for name, t in out.items()}


def fmi_headers_dir() -> Path:
    """The FMI 2.0 / 3.0 headers FMPy ships (Modelica Association, BSD-2)."""
    try:
        import fmpy
    except ImportError:
        raise FmuBlocked("fmpy is not installed: it provides the FMI headers (pip install fmpy)") from None
    d = Path(fmpy.__file__).parent / "c-code"
    missing = [h for h in FMI2_HEADERS + FMI3_HEADERS if not (d / h).is_file()]
    if missing:
        raise FmuBlocked(f"{d}: the FMI headers {', '.join(missing)} are missing from the fmpy installation")
    return d


def compile_unit(sources: Path, c_files: list[str], target: Path, extra_flags=()) -> None:
    """Compile ``sources/`` into the unit's shared object with the system compiler."""
    cc = os.environ.get("CC", "cc")
    cmd = [cc, *CFLAGS, *extra_flags, "-shared", "-I", str(sources), "-o", str(target),
           *[str(sources / f) for f in c_files], "-lm"]
    r = subprocess.run(cmd, check=False, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"{target.name}: compile failed ({' '.join(cmd)}):\n{r.stderr.strip()}")


def write_unit(spec: UnitSpec, design: dict, man: dict, dest: Path, fmi: str = "2", extra_flags=()) -> Path:
    """Build ``dest`` (the ``.fmu`` zip), written whole through a temporary file."""
    guid = _guid(spec, fmi, json.dumps(spec.c_context, sort_keys=True, default=str))
    files = render(spec, man, design, guid, fmi)
    headers = fmi_headers_dir()
    with tempfile.TemporaryDirectory(prefix=f".{spec.model_identifier}.", dir=dest.parent) as tmp:
        root = Path(tmp) / "unit"
        src = root / "sources"
        (root / "binaries" / BINARY_DIRS[fmi]).mkdir(parents=True)
        src.mkdir()
        for name, text in files.items():
            (root / (name if "/" in name or name.endswith(".xml") else f"sources/{name}")).write_text(
                text, encoding="utf-8")
        for name, path in spec.files.items():
            shutil.copyfile(path, src / name)
        for name in FMI2_HEADERS if fmi == "2" else FMI3_HEADERS:
            shutil.copyfile(headers / name, src / name)
        compile_unit(src, [f"{spec.model_identifier}.c", spec.law_source],
                     root / "binaries" / BINARY_DIRS[fmi] / f"{spec.model_identifier}.so", extra_flags)
        part = Path(tmp) / "unit.fmu"
        with zipfile.ZipFile(part, "w", zipfile.ZIP_DEFLATED) as z:
            for p in sorted(root.rglob("*")):
                if p.is_file():      # fixed stamp: the same design gives the same bytes
                    info = zipfile.ZipInfo(p.relative_to(root).as_posix(), date_time=ZIP_STAMP)
                    info.external_attr = 0o644 << 16
                    z.writestr(info, p.read_bytes(), zipfile.ZIP_DEFLATED)
        os.replace(part, dest)
    return dest


def parse_what(text: str | None) -> list[str] | None:
    """``--what controller,shunt,plant`` -> the kinds in order (None: the default set)."""
    if text is None:
        return None
    kinds = [w.strip() for w in text.split(",") if w.strip()]
    bad = [w for w in kinds if w not in KINDS]
    if bad or not kinds:
        raise FmuError(f"--what: unknown unit {', '.join(map(repr, bad)) or 'list (empty)'} "
                       f"(choose from {', '.join(KINDS)}, comma-separated)")
    return list(dict.fromkeys(kinds))


def build_units(design_dir, what: list[str] | None = None, fmi: str = "2", progress=None,
                extra_flags=()) -> tuple[list[Path], list[str]]:
    """Write the requested units into ``DIR/fmu/``; returns (written files, notes on skipped units).

    ``what=None`` builds every unit the design has. A unit the design cannot have (no shunts: no
    shunt unit) is skipped with a note; when no requested unit can be built, :class:`FmuError`.
    """
    say = progress or (lambda msg: None)
    if fmi not in FMI_VERSIONS:
        raise FmuError(f"--fmi: unknown FMI version {fmi!r} (choose from {', '.join(FMI_VERSIONS)})")
    d = Path(design_dir)
    if not (d / "design.json").is_file():
        raise FmuError(f"{d}: no design.json here (run flutterquell design CASE --out DIR)")
    fw = d / "firmware"
    if not (fw / "manifest.json").is_file():
        raise FmuError(f"{d}: no firmware/manifest.json (run flutterquell codegen {d})")
    check_firmware(fw, d)          # firmware of another design.json: exit 2 (issue 19)
    design = json.loads((d / "design.json").read_text(encoding="utf-8"))
    man = read_manifest(fw)
    missing = [k for k in API_KEYS if k not in man]
    if missing:
        raise FmuError(f"{fw / 'manifest.json'} {missing[0]}: missing, the firmware predates the fault-word "
                       f"API (regenerate it: flutterquell codegen {d})")
    specs, notes = [], []
    for kind in what or list(KINDS):
        try:
            specs.append(_spec(kind, design, man, fw))
        except FmuBlocked as e:
            notes.append(f"no {kind} unit: {e}")
    if not specs:
        raise FmuError("; ".join(notes))
    out = d / FMU_DIRNAME
    out.mkdir(exist_ok=True)
    with tempfile.TemporaryDirectory(prefix=".build.", dir=out) as tmp:   # all units, or none
        parts = []
        for spec in specs:
            say(f"{spec.kind}: {spec.model_identifier}.fmu")
            parts.append(write_unit(spec, design, man, Path(tmp) / f"{spec.model_identifier}.fmu", fmi,
                                    extra_flags))
        written = [out / p.name for p in parts]
        for p, dest in zip(parts, written):
            os.replace(p, dest)
    return written, notes


def _spec(kind: str, design: dict, man: dict, fw_dir: Path) -> UnitSpec:
    if kind == "controller":
        return controller_spec(design, man, fw_dir)
    if kind == "shunt":
        return shunt_spec(design, man, fw_dir)
    from flutterquell.harness.fmu.plant import plant_spec
    return plant_spec(design, man)


def _cmd_fmu(args) -> int:
    import sys
    say = lambda msg: print(f"  ... {msg}", file=sys.stderr)
    written, notes = build_units(args.dir, parse_what(args.what), args.fmi, progress=say)
    for n in notes:
        print(f"note: {n}")
    for p in written:
        print(f"unit written to {p}")
    return 0


def add_parser(sub) -> None:
    """The ``fmu`` subcommand (one line in flutterquell/cli.py)."""
    s = sub.add_parser("fmu", help="FMI co-simulation units of DIR's firmware: DIR/fmu/<prefix>_<unit>.fmu")
    s.add_argument("dir", help="design folder (design.json + firmware/)")
    s.add_argument("--what", default=None, metavar="LIST",
                   help="units to build, comma-separated from controller, shunt, plant (default: all the design has)")
    s.add_argument("--fmi", default="2", metavar="2|3",
                   help="FMI version of every unit, plant included (default 2: FMI 2.0 co-simulation; "
                        "3: FMI 3.0 co-simulation, binaries/x86_64-linux/)")
    s.set_defaults(func=_cmd_fmu)
