"""Build a generated firmware folder into an importable Python module (cffi, API mode).

This is what the software-in-the-loop harness uses to call ``<prefix>_step`` from Python::

    from flutterquell.harness.build import build
    fw = build("DIR/firmware")                # compiled once, cached by content hash
    ctl = fw.controller()                     # state, inputs and outputs allocated once
    u = ctl.step(y)                           # numpy view of the outputs (reused buffer)
    sh = fw.shunt(); i = sh.step(v)

The module is compiled with ``-fvisibility=hidden`` (only ``PyInit_*`` is exported, so no
generated symbol can bind to a libc one) and cached under ``cache_dir`` (default
``$FLUTTERQUELL_CACHE`` or ``~/.cache/flutterquell/cffi``) by the sha256 of the sources,
the interface, the flags and the Python/cffi versions; a second build is an import.

``sanitize=True`` adds ``-fsanitize=undefined,address -fno-wrapv`` (compile and link;
Python's own CFLAGS carry ``-fwrapv``, which would hide signed overflow from UBSan). An
ASan module can only be imported by a Python started with the ASan runtime preloaded:
run it in a subprocess with :func:`sanitizer_env`.
"""
from __future__ import annotations

import hashlib
import importlib.machinery
import importlib.util
import json
import os
import shutil
import subprocess
import sys
import sysconfig
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from flutterquell.design.errors import AnalysisFailedError

SOURCES = ("controller.c", "shunt.c")
HEADERS = ("controller.h", "shunt.h", "fq_util.h")
BASE_FLAGS = ["-O2", "-fvisibility=hidden"]
SANITIZE_FLAGS = ["-fsanitize=undefined,address", "-fno-wrapv", "-fno-omit-frame-pointer",
                  "-fno-sanitize-recover=undefined"]
SANITIZE_LINK = ["-fsanitize=undefined,address"]


def laws(man: dict) -> tuple[bool, bool]:
    """(has the controller, has shunts) of a firmware manifest (``parts``; both when absent)."""
    parts = man.get("parts") or {}
    return bool(parts.get("controller", True)), bool(parts.get("shunt", True))


def law_files(man: dict) -> tuple[tuple, tuple]:
    """(sources, unprefixed headers) of a firmware folder: only its laws' files."""
    ctl, sh = laws(man)
    srcs = tuple(f for f, keep in zip(SOURCES, (ctl, sh)) if keep)
    hdrs = tuple(f for f, keep in zip(HEADERS, (ctl, sh, True)) if keep)
    return srcs, hdrs


class BuildError(AnalysisFailedError):
    """The firmware folder could not be compiled into a module."""


def default_cache_dir() -> Path:
    """The cffi build cache: ``$FLUTTERQUELL_CACHE``, else ``$XDG_CACHE_HOME/flutterquell/cffi`` or
    ``~/.cache/flutterquell/cffi``."""
    env = os.environ.get("FLUTTERQUELL_CACHE")
    if env:
        return Path(env) / "cffi"
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "flutterquell" / "cffi"


def read_manifest(firmware_dir) -> dict:
    """The firmware folder's ``manifest.json``, checked against its typed model (BuildError naming the field)."""
    p = Path(firmware_dir) / "manifest.json"
    if not p.is_file():
        raise BuildError(f"{firmware_dir}: no manifest.json (not a generated firmware folder)")
    return json.loads(p.read_text(encoding="utf-8"))


CDEF_FILE = "api.cdef"


def firmware_cdef(firmware_dir, man: dict | None = None) -> str:
    """The cffi declarations of a firmware folder: its ``api.cdef``, rendered by the code
    generator from the same macros (templates/api.j2) as the headers' structs and prototypes."""
    p = Path(firmware_dir) / CDEF_FILE
    if not p.is_file():
        raise BuildError(f"{firmware_dir}: no {CDEF_FILE} (generated before the firmware API of codegen "
                         "0.1.0 with out.fault words; regenerate it with `flutterquell codegen`)")
    return p.read_text(encoding="utf-8")


def content_hash(firmware_dir, man: dict, sanitize: bool) -> str:
    """sha256 of everything that makes the compiled module (sources, flags, Python/cffi versions): the cache key."""
    import cffi
    h = hashlib.sha256()
    prefixed = tuple(f for f in man.get("files", []) if f.endswith(".h") and f not in HEADERS)
    srcs, hdrs = law_files(man)
    for name in srcs + hdrs + prefixed:
        data = (Path(firmware_dir) / name).read_bytes()
        h.update(name.encode() + b"\0" + len(data).to_bytes(8, "little") + data)
    h.update(firmware_cdef(firmware_dir, man).encode())
    h.update(" ".join(BASE_FLAGS + (SANITIZE_FLAGS + SANITIZE_LINK if sanitize else [])).encode())
    h.update(f"{sys.implementation.cache_tag} {sysconfig.get_platform()} cffi {cffi.__version__}".encode())
    return h.hexdigest()


def _import_path(name: str, path: Path):
    loader = importlib.machinery.ExtensionFileLoader(name, str(path))
    spec = importlib.util.spec_from_file_location(name, str(path), loader=loader)
    mod = importlib.util.module_from_spec(spec)
    loader.exec_module(mod)
    return mod


def build(firmware_dir, cache_dir=None, sanitize: bool = False, verbose: bool = False) -> "Firmware":
    """Compile (or fetch from the cache) and import the firmware of ``firmware_dir``."""
    import cffi
    fw = Path(firmware_dir).resolve()
    man = read_manifest(fw)
    srcs, hdrs = law_files(man)
    for name in srcs + hdrs:
        if not (fw / name).is_file():
            raise BuildError(f"{fw}: missing {name}")
    digest = content_hash(fw, man, sanitize)
    modname = f"_fqfw_{man['prefix']}_{digest[:16]}" + ("_san" if sanitize else "")
    cache = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    cache.mkdir(parents=True, exist_ok=True)
    suffix = importlib.machinery.EXTENSION_SUFFIXES[0]
    target = cache / (modname + suffix)
    if modname in sys.modules:
        return Firmware(sys.modules[modname], man, fw, target)
    if not target.is_file():
        ffi = cffi.FFI()
        ffi.cdef(firmware_cdef(fw, man))
        ffi.set_source(
            modname,
            "".join(f'#include "{h}"\n' for h in hdrs if h != "fq_util.h"),
            sources=[str(fw / s) for s in srcs],
            include_dirs=[str(fw)],
            extra_compile_args=BASE_FLAGS + (SANITIZE_FLAGS if sanitize else []),
            extra_link_args=(SANITIZE_LINK if sanitize else []),
        )
        tmp = Path(tempfile.mkdtemp(prefix=f".{modname}.", dir=cache))
        try:
            try:
                built = ffi.compile(tmpdir=str(tmp), verbose=verbose)
            except Exception as e:              # distutils/setuptools CompileError and friends
                raise BuildError(f"{fw}: cffi build failed: {e}") from None
            os.replace(built, target)           # atomic: concurrent builders agree on the content
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    return Firmware(_import_path(modname, target), man, fw, target)


def sanitizer_env(base=None) -> dict:
    """Environment for a subprocess that imports a ``sanitize=True`` module (ASan preloaded)."""
    env = dict(os.environ if base is None else base)
    cc = os.environ.get("CC", "cc")
    libasan = subprocess.run([cc, "-print-file-name=libasan.so"], capture_output=True, text=True).stdout.strip()
    libubsan = subprocess.run([cc, "-print-file-name=libubsan.so"], capture_output=True, text=True).stdout.strip()
    pre = [p for p in (libasan, libubsan) if p and os.path.isabs(p) and os.path.exists(p)]
    if pre:
        env["LD_PRELOAD"] = " ".join(pre + ([env["LD_PRELOAD"]] if env.get("LD_PRELOAD") else []))
    env.setdefault("ASAN_OPTIONS", "detect_leaks=0:abort_on_error=1")
    env.setdefault("UBSAN_OPTIONS", "print_stacktrace=1:halt_on_error=1")
    return env


@dataclass
class Firmware:
    """An imported firmware module: ``ffi``, ``lib`` and helpers with preallocated buffers."""

    module: object
    manifest: dict
    firmware_dir: Path
    path: Path

    @property
    def ffi(self):
        return self.module.ffi

    @property
    def lib(self):
        return self.module.lib

    @property
    def prefix(self) -> str:
        return self.manifest["prefix"]

    @property
    def numeric_type(self) -> str:
        return self.manifest["numeric_type"]

    @property
    def dtype(self):
        return {"double": np.float64, "float": np.float32, "fixed": np.int32}[self.numeric_type]

    def frac_bits(self, part: str, signal: str) -> np.ndarray:
        """Fraction bits of a fixed-point signal (manifest.json fixed_point.frac_bits)."""
        return np.asarray(self.manifest["fixed_point"]["frac_bits"][part][signal], int)

    def controller(self) -> "Controller":
        return Controller(self)

    def shunt(self) -> "Shunt":
        return Shunt(self)


def _view(ffi, arr, dtype) -> np.ndarray:
    return np.frombuffer(ffi.buffer(arr), dtype=dtype)


def checked_signal(x, n: int, what: str) -> np.ndarray:
    """``x`` as float64 of shape exactly (n,): a real-valued numeric array (bool, complex,
    strings and objects refused), else ValueError naming ``what`` and the reason."""
    a = np.asarray(x)
    if a.dtype.kind not in "iuf":
        raise ValueError(f"{what}: expected real numbers (int or float), got dtype {a.dtype}")
    if a.shape != (n,):
        raise ValueError(f"{what}: expected shape ({n},), got {a.shape}")
    return a.astype(np.float64, copy=False)


def _bits(mask: int, n: int) -> np.ndarray:
    return np.array([(int(mask) >> i) & 1 == 1 for i in range(n)], bool)


class _Law:
    """Shared parts of the controller and shunt wrappers: the status fields."""

    @property
    def fault(self) -> bool:
        """A fault latched since reset (state.latched != 0)."""
        return bool(self.state.latched)

    @property
    def fault_word(self) -> int:
        """The fault status word of the last step (out.fault)."""
        return int(self.outputs.fault)

    @property
    def invalid(self) -> np.ndarray:
        """Per channel: invalid in the last step (out.invalid)."""
        return _bits(self.outputs.invalid, self.n_in)

    @property
    def input_fault(self) -> bool:
        """Some input of the last step was invalid (dropped)."""
        return bool(self.outputs.invalid)

    @property
    def n_invalid(self) -> int:
        """Invalid inputs since reset (state.n_invalid)."""
        return int(self.state.n_invalid)

    def reset(self) -> None:
        self._reset(self.state)


def _push_schedule(fw, lam: float, T: float, lam_valid: bool, T_valid: bool) -> None:
    """The scheduling inputs into a scheduled firmware object's ``_set_schedule`` (fixed point:
    converted to the inputs' formats, a non-finite value clearing its flag); a firmware without
    a schedule ignores them."""
    if not fw.scheduled:
        return
    if fw.fixed:
        from flutterquell.codegen.fixed_point import to_fixed
        ok_l, ok_t = bool(lam_valid) and np.isfinite(lam), bool(T_valid) and np.isfinite(T)
        lq = int(to_fixed(lam, fw._sched_frac[0])) if ok_l else 0
        tq = int(to_fixed(T, fw._sched_frac[1])) if ok_t else 0
        fw._set_schedule(fw.state, lq, int(ok_l), tq, int(ok_t))
    else:
        fw._set_schedule(fw.state, float(lam), int(bool(lam_valid)), float(T), int(bool(T_valid)))


class Controller(_Law):
    """``<prefix>_step`` with state, inputs and outputs allocated once.

    ``step(y)`` takes exactly NY real readings (ValueError otherwise), copies them into the
    input struct, calls the C step and returns the command buffer ``u`` (a numpy view that the
    next call overwrites; copy it to keep it); ``volts``, ``fault`` (latched), ``fault_word``,
    ``invalid``, ``n_invalid`` and the state views ``xp`` / ``u_prev`` read the structs.
    ``output(y)`` / ``update()`` call the two halves of the step.

    Fixed-point firmware: ``step(y)`` takes readings in sensor units, converts them to the
    input formats (round, saturate) and sets ``in.valid`` (bit i: reading i finite and within
    its sensor range, as a converter would flag it); it returns ``u`` in float (a new array);
    the raw integer views are ``y_raw``, ``u_raw``, ``volts_raw`` and ``xp`` / ``u_prev``, and
    ``volts`` is converted.
    """

    def __init__(self, fw: Firmware):
        ffi, lib, P = fw.ffi, fw.lib, fw.prefix
        self._ffi = ffi
        self.state = ffi.new(f"{P}_state *")
        self.inputs = ffi.new(f"{P}_inputs *")
        self.outputs = ffi.new(f"{P}_outputs *")
        self._step = getattr(lib, f"{P}_step")
        self._output = getattr(lib, f"{P}_output")
        self._update = getattr(lib, f"{P}_update")
        self._reset = getattr(lib, f"{P}_reset")
        getattr(lib, f"{P}_init")(self.state)
        dt = fw.dtype
        self.fixed = fw.numeric_type == "fixed"
        self.n_in = fw.manifest["sizes"]["ny"]
        y = _view(ffi, self.inputs.y, dt)
        u = _view(ffi, self.outputs.u, dt)
        volts = _view(ffi, self.outputs.volts, dt)
        self.xp = _view(ffi, self.state.xp, dt)
        self.u_prev = _view(ffi, self.state.u_prev, dt)
        if self.fixed:
            from flutterquell.codegen.fixed_point import (
                from_fixed,
                to_fixed,
                valid_mask,
            )
            self._to, self._from, self._valid = to_fixed, from_fixed, valid_mask
            self.y_raw, self.u_raw, self.volts_raw = y, u, volts
            self.f_y, self.f_u = fw.frac_bits("controller", "y"), fw.frac_bits("controller", "u")
            self.f_volts = fw.frac_bits("controller", "volts")
            self.y_range = np.asarray(fw.manifest.get("sensor_range") or np.full(self.n_in, np.inf), float)
        else:
            self.y, self.u, self.volts = y, u, volts
        sched = fw.manifest.get("schedule")
        self.scheduled = sched is not None
        if self.scheduled:
            self._set_schedule = getattr(lib, f"{P}_set_schedule")
            fr = sched.get("input_frac_bits") or {}
            self._sched_frac = (fr.get("lambda"), fr.get("temperature"))

    def set_operating_point(self, lam: float, T: float, lam_valid: bool = True, T_valid: bool = True) -> None:
        """The scheduling inputs of a gain-scheduled firmware (``<prefix>_set_schedule``): lambda
        and the temperature amplitude (K), each with its validity flag; the next update loads
        the tables. Fixed point: converted to the inputs' formats (round, saturate; a non-finite
        value clears its flag). A fixed-gain firmware ignores the call (it has no schedule)."""
        _push_schedule(self, lam, T, lam_valid, T_valid)

    @property
    def schedule_status(self) -> int:
        """The scheduling status bits of the tables in use (0: inside the grid, inputs valid)."""
        return int(self.state.sched_status) if self.scheduled else 0

    def _load(self, y) -> None:
        y = checked_signal(y, self.n_in, "controller readings y")
        if self.fixed:
            self.y_raw[:] = self._to(y, self.f_y)
            self.inputs.valid = self._valid(y, self.y_range)
        else:
            self.y[:] = y

    def _result(self) -> np.ndarray:
        return self._from(self.u_raw, self.f_u) if self.fixed else self.u

    def step(self, y) -> np.ndarray:
        self._load(y)
        self._step(self.state, self.inputs, self.outputs)
        return self._result()

    def output(self, y) -> np.ndarray:
        """The first half of the step (readings -> command); call :meth:`update` after it."""
        self._load(y)
        self._output(self.state, self.inputs, self.outputs)
        return self._result()

    def update(self) -> None:
        """The second half of the step (prediction), for the readings of the last output."""
        self._update(self.state, self.inputs, self.outputs)

    @property
    def volts(self) -> np.ndarray:
        """Patch voltages of the last step, volts (fixed point: converted from volts_raw)."""
        return self._from(self.volts_raw, self.f_volts) if self.fixed else self._volts

    @volts.setter
    def volts(self, view) -> None:
        self._volts = view


class Shunt(_Law):
    """``<prefix>_shunt_step`` with buffers allocated once; ``step(v)`` (exactly N_SHUNT real
    voltages) returns the currents; status fields as :class:`Controller`."""

    def __init__(self, fw: Firmware):
        ffi, lib, P = fw.ffi, fw.lib, fw.prefix
        self.state = ffi.new(f"{P}_shunt_state *")
        self.inputs = ffi.new(f"{P}_shunt_inputs *")
        self.outputs = ffi.new(f"{P}_shunt_outputs *")
        self._step = getattr(lib, f"{P}_shunt_step")
        self._reset = getattr(lib, f"{P}_shunt_reset")
        getattr(lib, f"{P}_shunt_init")(self.state)
        dt = fw.dtype
        self.fixed = fw.numeric_type == "fixed"
        self.n_in = fw.manifest["sizes"]["n_shunts"]
        v = _view(ffi, self.inputs.v, dt)
        i = _view(ffi, self.outputs.i, dt)
        self.z1 = _view(ffi, self.state.z1, dt)
        self.z2 = _view(ffi, self.state.z2, dt)
        if self.fixed:
            from flutterquell.codegen.fixed_point import (
                from_fixed,
                to_fixed,
                valid_mask,
            )
            self._to, self._from, self._valid = to_fixed, from_fixed, valid_mask
            self.v_raw, self.i_raw = v, i
            self.f_v, self.f_i = fw.frac_bits("shunt", "v"), fw.frac_bits("shunt", "i")
            self.v_range = np.asarray(fw.manifest.get("shunt_range") or np.full(self.n_in, np.inf), float)
        else:
            self.v, self.i = v, i
        sched = fw.manifest.get("shunt_schedule")
        self.scheduled = sched is not None
        if self.scheduled:
            self._set_schedule = getattr(lib, f"{P}_shunt_set_schedule")
            fr = sched.get("input_frac_bits") or {}
            self._sched_frac = (fr.get("lambda"), fr.get("temperature"))

    def set_operating_point(self, lam: float, T: float, lam_valid: bool = True, T_valid: bool = True) -> None:
        """The scheduling inputs of a scheduled shunt firmware (``<prefix>_shunt_set_schedule``, as
        :meth:`Controller.set_operating_point`); an always-connected one ignores the call."""
        _push_schedule(self, lam, T, lam_valid, T_valid)

    @property
    def connected(self) -> bool:
        """The R-L law runs (always, unless a scheduled firmware is scheduled off)."""
        return bool(self.state.connected) if self.scheduled else True

    def step(self, v) -> np.ndarray:
        """Patch voltages (V) -> currents (A); fixed point: converted in and out, as Controller.step."""
        v = checked_signal(v, self.n_in, "shunt voltages v")
        if self.fixed:
            self.v_raw[:] = self._to(v, self.f_v)
            self.inputs.valid = self._valid(v, self.v_range)
            self._step(self.state, self.inputs, self.outputs)
            return self._from(self.i_raw, self.f_i)
        self.v[:] = v
        self._step(self.state, self.inputs, self.outputs)
        return self.i
