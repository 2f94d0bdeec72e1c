"""The compiled reduced plant (``harness/csrc/fq_plant.c``) behind the numpy plant's interface.

:class:`CPlant` takes the arguments of :class:`flutterquell.design.plant.ReducedPlant` (the
reference), builds that reference once to read its polynomial operators (the same numbers:
``c0``, ``c1``, the tangent's pair operators, the force's pair and triple operators, the
charge operator) and hands them to ``fq_plant_init``; ``step(u)`` then runs in C::

    P = CPlant(rom, lam, mu, dT=dT, dt=1e-4, electrical="voltage", sensors=pts)
    out = P.step(u)          # Outputs with numpy views (reused buffers; copy to keep)

A Newton failure or a divergence raises :class:`PlantDivergence` naming the step and the
time (the C state stays at the last good step). :func:`model_arrays` gives the arrays of
``fq_plant_model`` for other hosts (the FMU unit).

The module is built with cffi (API mode) and cached like the firmware
(:func:`harness.build.default_cache_dir`), keyed by the sources, flags and host CPU.
"""
from __future__ import annotations

import hashlib
import os
import shutil
import sys
import sysconfig
import tempfile
from importlib import resources
from pathlib import Path

import numpy as np
from flutterquell.design.newmark import THETA_REFRESH
from flutterquell.design.plant import ELECTRICAL, Outputs, ReducedPlant

from . import build as fwbuild

CSRC = Path(str(resources.files(__package__).joinpath("csrc")))
FAST_FLAGS = ["-O3", "-march=native", "-fvisibility=hidden", "-std=c99"]
MODES = {name: i for i, name in enumerate(ELECTRICAL)}
STATUS = {1: "Newton did not converge", 2: "the state diverged (non-finite or beyond the limit)",
          3: "inconsistent model", 4: "out of memory", 5: "singular effective tangent"}

PLANT_CDEF = """
typedef struct {
    int mode; int n; int n_patches; int n_sensors;
    double dt; double beta, gamma; double rtol; double theta_refresh; int max_iter; double x_limit;
    const double *c0; const double *c1; const double *c2t; const double *c3p; const double *c2f;
    const double *c3f; const double *Kgi; const double *bi; const double *Mdiag; const double *C;
    const double *scale; const double *rows; const double *Wq; const double *Cs; const double *Csinv;
} fq_plant_model;
typedef struct { double t; double *w, *wd, *wdd; double *V, *Q, *I; } fq_plant_outputs;
typedef struct {
    int mode, n, np, ns, N, m, npair, ntri, nqp;
    long k; double t; long iterations; int status; double last_err;
    double *x, *v, *a, *Qh, *Ih;
    fq_plant_outputs out;
    ...;
} fq_plant;
int fq_plant_init(fq_plant *p, const fq_plant_model *model);
void fq_plant_free(fq_plant *p);
int fq_plant_reset(fq_plant *p, const double *x0, const double *v0, const double *Q0);
void fq_plant_set_state(fq_plant *p, double t, long k, const double *x, const double *v,
                        const double *a, const double *Q, const double *I);
int fq_plant_step(fq_plant *p, const double *u);
void fq_plant_update_outputs(fq_plant *p);
"""


class PlantDivergence(RuntimeError):
    """The compiled plant stopped: Newton failed or the state diverged (``step``, ``t``)."""

    def __init__(self, status: int, step: int, t: float, err: float = float("nan")):
        self.status, self.step, self.t = status, step, t
        super().__init__(f"plant step {step} (t = {t:.6g} s): {STATUS.get(status, status)} "
                         f"(last scaled increment {err:.3g}); the run is divergent")


def _cpu_tag() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith(("model name", "flags")):
                return line
    except OSError:
        pass
    return sysconfig.get_platform()


def compile_module(stem: str, cdef: str, source: str, sources: list, include_dirs: list,
                   flags: list, link: list = (), extra_hash: bytes = b""):
    """Compile (or fetch from the cache) a cffi API-mode module; returns the imported module."""
    import cffi
    h = hashlib.sha256()
    for f in sources:
        data = Path(f).read_bytes()
        h.update(str(Path(f).name).encode() + b"\0" + data)
    for d in include_dirs:
        for hdr in sorted(Path(d).glob("*.h")):
            h.update(hdr.name.encode() + b"\0" + hdr.read_bytes())
    h.update(cdef.encode() + source.encode() + " ".join(list(flags) + list(link)).encode() + extra_hash)
    h.update(f"{sys.implementation.cache_tag} {sysconfig.get_platform()} cffi {cffi.__version__} "
             f"{_cpu_tag()}".encode())
    modname = f"{stem}_{h.hexdigest()[:16]}"
    if modname in sys.modules:
        return sys.modules[modname]
    cache = fwbuild.default_cache_dir()
    cache.mkdir(parents=True, exist_ok=True)
    import importlib.machinery
    target = cache / (modname + importlib.machinery.EXTENSION_SUFFIXES[0])
    if not target.is_file():
        ffi = cffi.FFI()
        ffi.cdef(cdef)
        ffi.set_source(modname, source, sources=[str(s) for s in sources],
                       include_dirs=[str(d) for d in include_dirs], extra_compile_args=list(flags),
                       extra_link_args=list(link))
        tmp = Path(tempfile.mkdtemp(prefix=f".{modname}.", dir=cache))
        try:
            try:
                built = ffi.compile(tmpdir=str(tmp))
            except Exception as e:  # noqa: BLE001 -- setuptools CompileError and friends
                raise fwbuild.BuildError(f"cffi build of {stem} failed: {e}") from None
            os.replace(built, target)
        finally:
            shutil.rmtree(tmp, ignore_errors=True)
    mod = fwbuild._import_path(modname, target)
    sys.modules[modname] = mod
    return mod


def plant_module(flags=None, link=()):
    """The cffi module holding fq_plant.c alone."""
    return compile_module("_fqplant", PLANT_CDEF, '#include "fq_plant.h"\n', [CSRC / "fq_plant.c"], [CSRC],
                          FAST_FLAGS if flags is None else flags, link)


def model_arrays(ref: ReducedPlant) -> dict:
    """The ``fq_plant_model`` arrays of a reference plant (contiguous float64, C order)."""
    n, npch = ref.rom.n, ref.rom.n_patches
    N, m = ref._N, ref._m
    if ref._stacked:
        mN = m * N
        c2t, c3p = ref._W[:mN, 1:1 + N], ref._W[:mN, 1 + N:]
    else:
        c2t, c3p = ref._c2t, ref._c3p
    npair = N * (N + 1) // 2
    voltage = ref.electrical == "voltage"
    c0 = ref._fc if voltage else ref._c0
    c1 = ref._Klin if voltage else ref._c1
    M = ref.integrator.M
    if np.any(M - np.diag(np.diag(M))):
        raise ValueError("the compiled plant takes a diagonal mass matrix")
    arr = {"c0": c0, "c1": c1, "c2t": c2t.T, "c3p": c3p.T,
           "c2f": ref._Wf[:, N:N + npair], "c3f": ref._Wf[:, N + npair:],
           "Kgi": ref._Kgi.reshape(npch, n, n), "bi": ref._bi, "Mdiag": np.diag(M),
           "C": np.asarray(ref.integrator.C, float), "scale": ref.integrator.scale, "rows": ref.rows,
           "Wq": ref._Wq, "Cs": ref._Cs, "Csinv": ref._Csinv}
    return {k: np.ascontiguousarray(v, dtype=np.float64) for k, v in arr.items()}


def fill_model(ffi, md, ref: ReducedPlant, keep: list, x_limit: float = 0.0) -> None:
    """Fill the cffi ``fq_plant_model *md`` from ``ref``; ``keep`` holds the buffers alive."""
    integ = ref.integrator
    md.mode = MODES[ref.electrical]
    md.n, md.n_patches, md.n_sensors = ref.rom.n, ref.rom.n_patches, len(ref.rows)
    md.dt, md.beta, md.gamma, md.rtol = integ.dt, integ.beta, integ.gamma, integ.rtol
    md.theta_refresh, md.max_iter, md.x_limit = THETA_REFRESH, integ.max_iter, x_limit
    for k, v in model_arrays(ref).items():
        keep.append(v)
        setattr(md, k, ffi.cast("const double *", ffi.from_buffer(v)))


class CPlant:
    """``ReducedPlant``'s constructor, ``reset``, ``step``, ``outputs``, ``get_state``/``set_state``."""

    def __init__(self, rom, lam: float, mu_over_mach: float = 0.01, dT: float = 0.0, dt: float = 1e-4,
                 electrical: str = "short", shunts=None, sensors=None, x_limit: float = 0.0, module=None):
        self.ref = ReducedPlant(rom, lam, mu_over_mach, dT, dt, electrical, shunts, sensors)
        self.rom, self.dt, self.dT, self.electrical = rom, dt, dT, electrical
        self._mod = module or plant_module()
        ffi, lib = self._mod.ffi, self._mod.lib
        self._ffi, self._lib = ffi, lib
        md = ffi.new("fq_plant_model *")
        keep: list = []
        fill_model(ffi, md, self.ref, keep, x_limit)
        self._p = ffi.new("fq_plant *")
        st = lib.fq_plant_init(self._p, md)
        if st:
            raise ValueError(f"fq_plant_init: {STATUS.get(st, st)}")
        self._p_owner = ffi.gc(self._p, lib.fq_plant_free)
        p = self._p
        m, npch, ns = p.m, p.np, p.ns
        v = lambda ptr, k: np.frombuffer(ffi.buffer(ptr, 8 * k), np.float64)
        self._x, self._v, self._a = v(p.x, m), v(p.v, m), v(p.a, m)
        self._Q, self._I = v(p.Qh, npch), v(p.Ih, npch)
        o = p.out
        self._out = (v(o.w, ns), v(o.wd, ns), v(o.wdd, ns), v(o.V, npch), v(o.Q, npch), v(o.I, npch))
        self._u = np.zeros(npch)
        self._uptr = ffi.cast("const double *", ffi.from_buffer(self._u))
        self.reset()

    @property
    def t(self) -> float:
        return float(self._p.t)

    @property
    def iterations(self) -> int:
        return int(self._p.iterations)

    def reset(self, x0=None, v0=None) -> None:
        """As :meth:`ReducedPlant.reset` (default: the mode-1 disturbance at rest)."""
        self.ref.reset(x0, v0)
        s = self.ref.state
        ffi = self._ffi
        x, v = np.ascontiguousarray(s.x, float), np.ascontiguousarray(s.v, float)
        Q = np.ascontiguousarray(self.ref.Q, float)
        self._lib.fq_plant_reset(self._p, ffi.cast("double *", ffi.from_buffer(x)),
                                 ffi.cast("double *", ffi.from_buffer(v)),
                                 ffi.cast("double *", ffi.from_buffer(Q)) if len(Q) else ffi.NULL)

    def get_state(self) -> dict:
        return {"t": self.t, "x": self._x.copy(), "v": self._v.copy(), "a": self._a.copy(),
                "Q": self._Q.copy(), "I": self._I.copy()}

    def set_state(self, s: dict) -> None:
        ffi = self._ffi
        arrs = [np.ascontiguousarray(s[k], float) for k in ("x", "v", "a", "Q", "I")]
        ptr = [ffi.cast("double *", ffi.from_buffer(a)) if len(a) else ffi.NULL for a in arrs]
        t = float(s["t"])
        self._lib.fq_plant_set_state(self._p, t, round(t / self.dt), *ptr)

    @property
    def Q(self) -> np.ndarray:
        return self._Q

    @Q.setter
    def Q(self, value) -> None:
        self._Q[:] = value
        self._lib.fq_plant_update_outputs(self._p)

    def step(self, u=None) -> Outputs:
        """One step with ``u`` held (voltages or currents per patch); raises PlantDivergence."""
        if u is not None:
            self._u[:] = u
        else:
            self._u[:] = 0.0
        st = self._lib.fq_plant_step(self._p, self._uptr)
        if st:
            raise PlantDivergence(st, int(self._p.k) + 1, (int(self._p.k) + 1) * self.dt, float(self._p.last_err))
        return self.outputs()

    def outputs(self) -> Outputs:
        w, wd, wdd, V, Q, I = self._out
        return Outputs(self.t, w, wd, wdd, V, Q, I)
