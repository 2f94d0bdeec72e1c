"""The compiled reduced plant (``harness/plant/csrc/fq_plant.c``) behind the numpy plant's interface.

:class:`CPlant` takes the arguments of :class:`flutterquell.design.plant.ReducedPlant` (the
reference), builds that reference once to read its polynomial operators (the same numbers:
``c0``, ``c1``, the tangent's pair operators, the force's pair and triple operators, the
charge operator) and hands them to ``fq_plant_init``; ``step(u)`` then runs in C::

    P = CPlant(rom, lam, mu, dT=dT, dt=1e-4, electrical="voltage", sensors=pts)
    out = P.step(u)          # Outputs (w, w', w'' at the sensors; V, Q, I per patch)

A Newton failure or a divergence raises :class:`PlantDivergence` naming the step and the
time (the C state stays at the last good step). :func:`model_arrays` gives the arrays of
``fq_plant_model`` for other hosts (the FMU unit).

The module is built with cffi (API mode) and cached like the firmware
(:func:`harness.build.default_cache_dir`), keyed by the sources, the compiler and the flags (:func:`build_key`).
"""
from __future__ import annotations

import functools
import hashlib
import os
import platform
import shutil
import sys
import sysconfig
import tempfile
from importlib import resources
from pathlib import Path

import numpy as np
from flutterquell.design.newmark import THETA_REFRESH, NewmarkError, State
from flutterquell.design.plant import ELECTRICAL, Outputs, ReducedPlant

from .. import build as fwbuild

CSRC = Path(str(resources.files(__package__).joinpath("csrc")))
ISA_ENV = "FLUTTERQUELL_KERNEL_ISA"
"""Opt-in instruction set of the plant kernels (e.g. ``x86-64-v3``); default: the portable baseline."""


def kernel_isa() -> list[str]:
    """The kernels' target flags: the portable x86-64 baseline (``-march=x86-64 -mtune=generic``,
    no FMA, so one binary and one result on every x86-64 CPU), or ``$FLUTTERQUELL_KERNEL_ISA``
    for speed on a known fleet (never ``native``: a recorded result must not depend on the CPU
    that happened to build it)."""
    isa = os.environ.get(ISA_ENV, "").strip()
    if isa == "native":
        raise fwbuild.BuildError(f"{ISA_ENV}=native: a -march=native build makes results depend on the "
                                 "building CPU; name an ISA level such as x86-64-v3")
    if isa:
        return [f"-march={isa}"]
    return ["-march=x86-64", "-mtune=generic"] if platform.machine() in ("x86_64", "AMD64") else []


def kernel_flags() -> list[str]:
    """The flags of the plant and loop kernels (:data:`KERNEL_FLAGS` with :func:`kernel_isa`)."""
    return [*KERNEL_FLAGS[:2], *kernel_isa(), *KERNEL_FLAGS[2:]]


KERNEL_FLAGS = ["-std=c99", "-O3", "-fvisibility=hidden",
                "-fassociative-math", "-fno-signed-zeros", "-fno-trapping-math", "-ffp-contract=off"]
"""The plant and loop kernels: vectorised reductions for the target (results within round-off
of the numpy plant, not bit-equal; the same bits on every machine for one compiler and these
flags); NaN and infinity keep their meaning (no -ffinite-math-only). The firmware linked
beside them is compiled with harness.build.BASE_FLAGS, as its own build."""
MODES = {name: i for i, name in enumerate(ELECTRICAL)}
STATUS = {1: "Newton did not converge", 2: "the state diverged (non-finite or beyond the limit)",
          3: "inconsistent model", 4: "out of memory", 5: "singular effective tangent"}

PLANT_CDEF = """
typedef struct {
    int mode; int n; int n_patches; int n_sensors;
    double dt; double beta, gamma; double rtol; double theta_refresh; int max_iter; double x_limit;
    const double *c0; const double *c1; const double *c2t; const double *c3s; const double *c2f;
    const double *c3f; const double *Kgi; const double *bi; const double *Mdiag; const double *C;
    const double *scale; const double *rows; const double *Wq; const double *Cs; const double *Csinv;
    int reuse_steps;
} fq_plant_model;
typedef struct { double t; double *w, *wd, *wdd; double *V, *Q, *I; } fq_plant_outputs;
typedef struct {
    int mode, n, np, ns, N, m, npair, nqt, nqp;
    int max_iter, reuse_steps; int age; long tangents;
    long k; double t; long iterations; int status; double last_err;
    double *x, *v, *a, *Qh, *Ih;
    fq_plant_outputs out;
    double *Qm;
    ...;
} fq_plant;
int fq_plant_init(fq_plant *p, const fq_plant_model *model);
void fq_plant_free(fq_plant *p);
int fq_plant_reset(fq_plant *p, const double *x0, const double *v0, const double *Q0);
void fq_plant_set_state(fq_plant *p, double t, long k, const double *x, const double *v,
                        const double *a, const double *Q, const double *I);
int fq_plant_step(fq_plant *p, const double *u);
int fq_plant_run(fq_plant *p, long nsteps, const double *u, double *w0);
void fq_plant_update_outputs(fq_plant *p);
"""

BATCH_CDEF = """
typedef struct {
    int mode, n, np, ns, N, m, npair, nqt, nqp;
    int B, tiles, level;
    double dt;
    int max_iter, reuse_steps;
    long *k, *iterations, *tangents;
    int *status, *age;
    double *last_err;
    double *w, *wd, *wdd, *V, *Q, *I, *Qm;
    ...;
} fq_batch;
int fq_batch_init(fq_batch *b, const fq_plant_model *models, int B, int level_cap);
int fq_batch_init_shared(fq_batch *b, const fq_plant_model *models, int B, int level_cap,
                         const fq_plant_model *cubic, const double *cubic_scale);
void fq_batch_free(fq_batch *b);
int fq_batch_cpu_level(void);
void fq_batch_reset(fq_batch *b, const unsigned char *mask, const double *x0, const double *v0, const double *Q0);
int fq_batch_step(fq_batch *b, const double *u, const unsigned char *mask);
int fq_batch_run(fq_batch *b, long nsteps, const double *u, const unsigned char *mask);
void fq_batch_set_k(fq_batch *b, int lane, long k);
void fq_batch_get_state(const fq_batch *b, int lane, double *x, double *v, double *a, double *Q, double *I);
void fq_batch_get_outputs(const fq_batch *b, int lane, double *w, double *wd, double *wdd, double *V,
                          double *Q, double *I, double *Qm);
"""


class PlantDivergence(NewmarkError):
    """The compiled plant stopped: Newton failed or the state diverged (``step``, ``t``)."""

    def __init__(self, status: int, step: int, t: float, err: float = float("nan")):
        self.status, self.step, self.t = status, step, t
        super().__init__(f"plant step {step} (t = {t:.6g} s): {STATUS.get(status, status)} "
                         f"(last scaled increment {err:.3g}); the run is divergent")


@functools.lru_cache(maxsize=None)
def compiler_tag() -> str:
    """The C compiler's identity for the build cache key (``$CC --version``, first line)."""
    import subprocess
    cc = os.environ.get("CC", "cc")
    try:
        r = subprocess.run([cc, "--version"], capture_output=True, text=True, check=False, timeout=30)
        return f"{cc}: {r.stdout.splitlines()[0] if r.stdout else r.returncode}"
    except (OSError, subprocess.SubprocessError) as exc:
        return f"{cc}: {exc}"


def _cpu_features() -> str:
    """The CPU's feature flags (``/proc/cpuinfo``): part of the cache key only for a non-baseline ISA."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("flags"):
                return line
    except OSError:
        pass
    return sysconfig.get_platform()


def build_key(flags) -> str:
    """What besides the sources makes a compiled module: compiler, flags and, when the flags
    name a non-baseline ISA, the CPU features (a portable baseline build is shared by all CPUs)."""
    flags = list(flags)
    portable = not any(f.startswith("-march=") and f not in ("-march=x86-64",) for f in flags)
    return f"{compiler_tag()} | {' '.join(flags)} | " + ("portable" if portable else _cpu_features())


def _compile_objects(sources, include_dirs, flags, tmp: Path) -> list[str]:
    """Compile C sources to position-independent objects with their own flags (the plant kernels);
    an entry ``(source, flags, stem)`` is compiled with its own flags (one level of a kernel
    compiled once per instruction set) instead of ``flags``. The kernels of ``csrc/`` (which
    include only their own headers) are compiled once and kept by content (:func:`_kernel_object`),
    so a module per firmware compiles only its firmware and glue."""
    objs = []
    for entry in sources:
        src, fl, stem = entry if isinstance(entry, tuple) else (entry, flags, Path(entry).stem)
        if Path(src).resolve().parent == CSRC.resolve():
            objs.append(str(_kernel_object(Path(src), list(fl), stem)))
        else:
            objs.append(str(_compile_object(Path(src), list(fl), include_dirs, tmp / (stem + ".o"))))
    return objs


def _compile_object(src: Path, flags: list, include_dirs, obj: Path) -> Path:
    """``cc -c -fPIC flags -I... src -o obj`` (BuildError with the compiler's message)."""
    import subprocess
    cmd = [os.environ.get("CC", "cc"), "-c", "-fPIC", *flags, *[f"-I{d}" for d in include_dirs], str(src),
           "-o", str(obj)]
    r = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if r.returncode:
        raise fwbuild.BuildError(f"compiling {src.name} failed:\n{r.stderr.strip()}")
    return obj


def _kernel_object(src: Path, flags: list, stem: str) -> Path:
    """The object of one ``csrc/`` kernel for ``flags``, from the cache when built before; keyed by
    the source, every header of ``csrc/``, the flags and the compiler (:func:`build_key`)."""
    h = hashlib.sha256()
    h.update(src.name.encode() + b"\0" + src.read_bytes() + b"\0" + build_key(flags).encode())
    for hdr in sorted(CSRC.glob("*.h")):
        h.update(hdr.name.encode() + b"\0" + hdr.read_bytes())
    h.update(os.environ.get("CC", "cc").encode())
    root = fwbuild.default_cache_dir() / "objects"
    obj = root / f"{stem}_{h.hexdigest()[:20]}.o"
    if obj.is_file():
        return obj
    root.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{stem}.", dir=root))
    try:
        os.replace(_compile_object(src, flags, [CSRC], tmp / obj.name), obj)   # atomic: a rival build is equal
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return obj


BATCH_FLAGS = ["-std=gnu99", "-O3", "-fvisibility=hidden", "-fno-trapping-math", "-ffp-contract=off",
               "-fno-strict-aliasing"]
"""The batched kernel: no reassociation and no FMA contraction (its loops vectorise across lanes
without either), so every instruction-set level gives the same bits."""
BATCH_LEVELS = {"portable": 0, "x86-64-v3": 1, "x86-64-v4": 2}
DISPATCH_ENV = "FLUTTERQUELL_KERNEL_DISPATCH"
"""The highest level the batched kernel may use (``portable``, ``x86-64-v3``, ``x86-64-v4``;
default: the highest this CPU runs): set ``portable`` to simulate a CPU without AVX2."""


def batch_level_cap() -> int:
    """The level cap of ``$FLUTTERQUELL_KERNEL_DISPATCH`` (default: no cap)."""
    v = os.environ.get(DISPATCH_ENV, "").strip()
    if not v or v == "auto":
        return max(BATCH_LEVELS.values())
    if v == "native":
        raise fwbuild.BuildError(f"{DISPATCH_ENV}=native: name a level ({', '.join(BATCH_LEVELS)})")
    if v not in BATCH_LEVELS:
        raise fwbuild.BuildError(f"{DISPATCH_ENV}={v!r}: must be one of {', '.join(BATCH_LEVELS)} or auto")
    return BATCH_LEVELS[v]


def batch_kernels(extra=()) -> list:
    """fq_batch.c (portable) and fq_batch_kernel.c once per level (portable, x86-64-v3, x86-64-v4)."""
    x86 = platform.machine() in ("x86_64", "AMD64")
    march = {"portable": ["-march=x86-64", "-mtune=generic"], "v3": ["-march=x86-64-v3"],
             "v4": ["-march=x86-64-v4", "-mprefer-vector-width=512"]}
    out = [(CSRC / "fq_batch.c", [*BATCH_FLAGS, *(march["portable"] if x86 else []), *extra], "fq_batch")]
    for lv, fl in march.items():
        out.append((CSRC / "fq_batch_kernel.c", [*BATCH_FLAGS, *(fl if x86 else []), f"-DFQ_BATCH_SUFFIX={lv}",
                                                 *extra], f"fq_batch_kernel_{lv}"))
    return out


def compile_module(stem: str, cdef: str, source: str, sources: list, include_dirs: list,
                   flags: list, link: list = (), kernels: list = (), kernel_flags: list = ()):
    """Compile (or fetch from the cache) a cffi API-mode module; returns the imported module.

    ``sources`` are compiled by cffi with ``flags`` (the firmware: as its own build);
    ``kernels`` (the plant and loop) separately with ``kernel_flags`` and linked in.
    """
    import cffi
    h = hashlib.sha256()
    for f in list(sources) + list(kernels):
        f, fl, stem = f if isinstance(f, tuple) else (f, (), "")
        h.update(str(Path(f).name).encode() + b"\0" + Path(f).read_bytes() + " ".join([stem, *fl]).encode())
    for d in include_dirs:
        for hdr in sorted(Path(d).glob("*.h")):
            h.update(hdr.name.encode() + b"\0" + hdr.read_bytes())
    h.update((cdef + source + " ".join([*flags, "|", *link, "|", *kernel_flags])).encode())
    h.update(f"{sys.implementation.cache_tag} {sysconfig.get_platform()} cffi {cffi.__version__} "
             f"{build_key([*flags, *kernel_flags])}".encode())
    modname = f"{stem}_{h.hexdigest()[:16]}"
    if modname in sys.modules:
        return sys.modules[modname]
    cache = fwbuild.default_cache_dir()
    cache.mkdir(parents=True, exist_ok=True)
    import importlib.machinery
    target = cache / (modname + importlib.machinery.EXTENSION_SUFFIXES[0])
    if not target.is_file():
        tmp = Path(tempfile.mkdtemp(prefix=f".{modname}.", dir=cache))
        try:
            objs = _compile_objects(kernels, include_dirs, kernel_flags, tmp)
            ffi = cffi.FFI()
            ffi.cdef(cdef)
            ffi.set_source(modname, source, sources=[str(s) for s in sources],
                           include_dirs=[str(d) for d in include_dirs], extra_compile_args=list(flags),
                           extra_link_args=list(link), extra_objects=objs)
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


def plant_module(sanitize: bool = False):
    """The cffi module holding fq_plant.c alone."""
    k_flags = kernel_flags() + (fwbuild.SANITIZE_FLAGS if sanitize else [])
    link = fwbuild.SANITIZE_LINK if sanitize else []
    san = fwbuild.SANITIZE_FLAGS if sanitize else []
    return compile_module("_fqplant" + ("_san" if sanitize else ""), PLANT_CDEF + BATCH_CDEF,
                          '#include "fq_plant.h"\n#include "fq_batch.h"\n', [],
                          [CSRC], fwbuild.BASE_FLAGS, link, [CSRC / "fq_plant.c", *batch_kernels(san)], k_flags)


def _q_block_cubic(ref: ReducedPlant, c3p: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The cubic operators on the modal block: the symmetric tangent form and the force triples.

    Checks what the C kernel relies on: the cubic terms involve the modal coordinates alone
    and their tangent is symmetric (they derive from a potential).
    """
    n, N, m = ref.rom.n, ref._N, ref._m
    iN, jN = np.triu_indices(N)
    pN = np.full((N, N), -1)
    pN[iN, jN] = np.arange(len(iN))
    iq, jq = np.triu_indices(n)
    c3 = c3p.reshape(m, N, -1)
    cq = c3[:n, :n][:, :, pN[iq, jq]]                                    # (n, n, nqp)
    rest = np.abs(c3).sum() - np.abs(cq).sum()
    big = np.abs(cq).max() if cq.size else 0.0
    if rest > 1e-13 * max(big, 1e-300) * c3.size:
        raise ValueError("the compiled plant needs cubic terms on the modal coordinates only")
    if np.abs(cq - cq.transpose(1, 0, 2)).max(initial=0.0) > 1e-10 * max(big, 1e-300):
        raise ValueError("the compiled plant needs a symmetric cubic tangent (a potential)")
    c3s = cq[iq, jq]                                                     # ((r,s), (t,u))
    Wf3 = ref._Wf[:, N + len(iN):]                                       # (m, triples of y)
    triN = [(s_, t_, u_) for s_ in range(N) for t_ in range(s_, N) for u_ in range(t_, N)]
    where = {tr: k for k, tr in enumerate(triN)}
    tq = [where[(s_, t_, u_)] for s_ in range(n) for t_ in range(s_, n) for u_ in range(t_, n)]
    return c3s, Wf3[:n, tq]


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
    c3s, c3f = _q_block_cubic(ref, c3p)
    arr = {"c0": c0, "c1": c1, "c2t": c2t.T, "c3s": c3s, "c2f": ref._Wf[:, N:N + npair], "c3f": c3f,
           "Kgi": ref._Kgi.reshape(npch, n, n), "bi": ref._bi, "Mdiag": np.diag(M),
           "C": np.asarray(ref.integrator.C, float), "scale": ref.integrator.scale, "rows": ref.rows,
           "Wq": ref._Wq, "Cs": ref._Cs, "Csinv": ref._Csinv}
    return {k: np.ascontiguousarray(v, dtype=np.float64) for k, v in arr.items()}


def fill_model(ffi, md, ref: ReducedPlant, keep: list, x_limit: float = 0.0, reuse_steps: int = 0) -> dict:
    """Fill the cffi ``fq_plant_model *md`` from ``ref``; ``keep`` holds the buffers alive;
    returns the arrays (:func:`model_arrays`)."""
    integ = ref.integrator
    md.mode = MODES[ref.electrical]
    md.n, md.n_patches, md.n_sensors = ref.rom.n, ref.rom.n_patches, len(ref.rows)
    md.dt, md.beta, md.gamma, md.rtol = integ.dt, integ.beta, integ.gamma, integ.rtol
    md.theta_refresh, md.max_iter, md.x_limit = THETA_REFRESH, integ.max_iter, x_limit
    md.reuse_steps = int(reuse_steps)
    arrays = model_arrays(ref)
    for k, v in arrays.items():
        keep.append(v)
        setattr(md, k, ffi.cast("const double *", ffi.from_buffer(v)))
    return arrays


def flops_per_step(n: int, m: int, N: int, iterations_per_step: float, tangents_per_step: float = 1.0) -> float:
    """Floating-point operations of one plant step (from the model sizes).

    Per tangent evaluation: quadratic 2 N^2 m, symmetric cubic 2 nqp^2, assembly 7 m N and one
    LU (2/3 m^3); per iteration without one: a force evaluation (2 m N + 2 m npair + 2 n nqt plus
    the monomials); per iteration: a residual and two triangular solves (6 m^2 + 4 m). The first
    iteration of a step with a fresh tangent takes its force from the tangent evaluation.
    """
    npair, nqp, nqt = N * (N + 1) // 2, n * (n + 1) // 2, n * (n + 1) * (n + 2) // 6
    system = 2 * N * N * m + 2 * nqp * nqp + 7 * m * N + npair + nqp + 2 / 3 * m ** 3
    force = 2 * (m * N + m * npair + n * nqt) + npair + nqp + nqt
    t, it = tangents_per_step, iterations_per_step
    return t * system + max(it - t, 0.0) * force + it * (6 * m * m + 4 * m) + 8 * m


class CPlant:
    """``ReducedPlant``'s constructor, ``reset``, ``step``, ``outputs``, ``get_state``/``set_state``."""

    def __init__(self, rom, lam: float, mu_over_mach: float = 0.01, dT: float = 0.0, dt: float = 1e-4,
                 electrical: str = "short", shunts=None, sensors=None, x_limit: float = 0.0, module=None,
                 reuse_steps: int = 0):
        self.ref = ReducedPlant(rom, lam, mu_over_mach, dT, dt, electrical, shunts, sensors)
        self.rom, self.dt, self.dT, self.electrical = rom, dt, dT, electrical
        self._mod = module or plant_module()
        ffi, lib = self._mod.ffi, self._mod.lib
        self._ffi, self._lib = ffi, lib
        md = ffi.new("fq_plant_model *")
        keep: list = []
        fill_model(ffi, md, self.ref, keep, x_limit, reuse_steps)
        self._p = ffi.new("fq_plant *")
        st = lib.fq_plant_init(self._p, md)
        if st:
            raise ValueError(f"fq_plant_init: {STATUS.get(st, st)}")
        self._p_owner = ffi.gc(self._p, lib.fq_plant_free)
        p = self._p
        m, npch, ns = p.m, p.np, p.ns
        v = lambda ptr, k: np.frombuffer(ffi.buffer(ptr, 8 * k), np.float64)
        self._x, self._v, self._a = v(p.x, m), v(p.v, m), v(p.a, m)
        self._Q, self._I, self._Qm = v(p.Qh, npch), v(p.Ih, npch), v(p.Qm, npch)
        o = p.out
        self._out = (v(o.w, ns), v(o.wd, ns), v(o.wdd, ns), v(o.V, npch), v(o.Q, npch), v(o.I, npch))
        self._u = np.zeros(npch)
        self._uptr = ffi.cast("const double *", ffi.from_buffer(self._u))
        self.reset()

    @property
    def t(self) -> float:
        """Time (s) of the current state."""
        return float(self._p.t)

    @t.setter
    def t(self, value: float) -> None:
        self._p.t = float(value)
        self._p.out.t = float(value)

    @property
    def _k(self) -> int:
        """Steps since reset (``t = k dt``), as :class:`ReducedPlant`'s."""
        return int(self._p.k)

    @_k.setter
    def _k(self, value: int) -> None:
        self._p.k = int(value)

    @property
    def state(self) -> State:
        """Displacement, velocity, acceleration (views of the C state)."""
        return State(self._x, self._v, self._a)

    @property
    def iterations(self) -> int:
        """Newton iterations since the last reset."""
        return int(self._p.iterations)

    @property
    def tangents(self) -> int:
        """Tangent evaluations (each with an LU factorisation) since the last reset."""
        return int(self._p.tangents)

    def reset(self, x0=None, v0=None) -> None:
        """As :meth:`ReducedPlant.reset` (default: the mode-1 disturbance at rest)."""
        self.ref.reset(x0, v0)
        s = self.ref.state
        ffi = self._ffi
        x, v = np.ascontiguousarray(s.x, float), np.ascontiguousarray(s.v, float)
        # the held charges start at the C kernel's own Q_mech(x0), as fq_loop's hand-over does
        self._lib.fq_plant_reset(self._p, ffi.cast("double *", ffi.from_buffer(x)),
                                 ffi.cast("double *", ffi.from_buffer(v)), ffi.NULL)

    def get_state(self) -> dict:
        """Copies of t, x, v, a and the held charges Q and currents I (as ReducedPlant's)."""
        return {"t": self.t, "x": self._x.copy(), "v": self._v.copy(), "a": self._a.copy(),
                "Q": self._Q.copy(), "I": self._I.copy()}

    def set_state(self, s: dict) -> None:
        """Restore a :meth:`get_state` dict."""
        ffi = self._ffi
        arrs = [np.ascontiguousarray(s[k], float) for k in ("x", "v", "a", "Q", "I")]
        ptr = [ffi.cast("double *", ffi.from_buffer(a)) if len(a) else ffi.NULL for a in arrs]
        t = float(s["t"])
        self._lib.fq_plant_set_state(self._p, t, round(t / self.dt), *ptr)

    def mechanical_charge(self) -> np.ndarray:
        """Q_mech (C) per patch at the current modal coordinates: the charge at zero voltage, as
        the C kernel computes it (what fq_loop's patch sensors read and its hand-over holds)."""
        return self._Qm.copy()

    @property
    def Q(self) -> np.ndarray:
        """Held patch charges (C) of "current"/"open" (a view of the C state)."""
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

    def run(self, nsteps: int, u=None) -> np.ndarray:
        """``nsteps`` steps in one C call with ``u`` held; w (m) at the first sensor after each."""
        self._u[:] = 0.0 if u is None else u
        w = np.zeros(int(nsteps))
        wptr = self._ffi.cast("double *", self._ffi.from_buffer(w))
        st = self._lib.fq_plant_run(self._p, int(nsteps), self._uptr, wptr)
        if st:
            k = int(self._p.k) + 1
            raise PlantDivergence(st, k, k * self.dt, float(self._p.last_err))
        return w

    def flops_per_step(self, iterations_per_step: float, tangents_per_step: float = 1.0) -> float:
        """Floating-point operations of one step of the C kernel (:func:`flops_per_step`)."""
        p = self._p
        return flops_per_step(p.n, p.m, p.N, iterations_per_step, tangents_per_step)

    def outputs(self) -> Outputs:
        """The outputs of the last step (copies, as :meth:`ReducedPlant.outputs` gives)."""
        w, wd, wdd, V, Q, I = (a.copy() for a in self._out)
        return Outputs(self.t, w, wd, wdd, V, Q, I)


CUBIC_SHARE_RTOL = 1e-13
"""A lane shares the reference cubic when its own differs from the scaled reference by at most
this much relative to its largest coefficient (a few units of round-off of the FE projection;
the trajectories then differ from the lane's own by round-off, far below the 1e-12 check)."""


def cubic_scales(lanes: list[dict], ref: dict) -> np.ndarray | None:
    """Per lane the factor s with lane cubic = s * reference cubic (``c3s`` and ``c3f`` of
    :func:`model_arrays`), or None when some lane's cubic is not a multiple of the reference's.

    s is the ratio at the reference's largest coefficient (one division: the same bits on every
    machine, no BLAS reduction)."""
    out = []
    for a in lanes:
        s = None
        for key in ("c3f", "c3s"):
            r, x = ref[key].ravel(), a[key].ravel()
            if r.shape != x.shape:
                return None
            if not r.size:
                continue
            i = int(np.argmax(np.abs(r)))
            if r[i] == 0.0:
                if np.any(x):
                    return None
                continue
            s = float(x[i] / r[i]) if s is None else s
            if np.max(np.abs(x - s * r)) > CUBIC_SHARE_RTOL * max(float(np.max(np.abs(x))), 1e-300):
                return None
        out.append(1.0 if s is None else s)
    return np.array(out)


class CPlantBatch:
    """B compiled plants stepped together (``harness/plant/csrc/fq_batch.c``): each lane its own model.

    ``refs``: the lanes' :class:`ReducedPlant` references (one electrical mode, sizes, dt and
    Newton settings; every coefficient may differ, e.g. perturbed plants). Lanes are stepped
    under a mask; a lane's numbers do not depend on B, on its position or on the kernel level
    (``level``: 0 portable, 1 x86-64-v3, 2 x86-64-v4, chosen at init within
    ``$FLUTTERQUELL_KERNEL_DISPATCH``) and equal :class:`CPlant`'s to round-off.

    ``cubic_ref``: "auto" (default) stores the cubic operators once when every lane's are lane 0's
    bit for bit (lanes differing in flight condition only: the same numbers as per-lane storage,
    since the sums run in the same order); a :class:`ReducedPlant` shares its cubic, scaled per
    lane (:func:`cubic_scales`; lanes' numbers then change at round-off); None: per lane::

        Bt = CPlantBatch([CPlant(...).ref for ...])
        Bt.reset(); Bt.step(U)          # U: (B, n_patches); raises nothing: see Bt.status
    """

    def __init__(self, refs, x_limit: float = 0.0, reuse_steps: int = 0, module=None, level_cap=None,
                 cubic_ref="auto"):
        refs = list(refs)
        if not refs:
            raise ValueError("CPlantBatch: no plants")
        self.refs, self.B = refs, len(refs)
        self._mod = module or plant_module()
        ffi, lib = self._mod.ffi, self._mod.lib
        self._ffi, self._lib = ffi, lib
        mds = ffi.new("fq_plant_model[]", self.B)
        self._keep: list = []
        arrs = [fill_model(ffi, mds[i], ref, self._keep, x_limit, reuse_steps) for i, ref in enumerate(refs)]
        self._b = ffi.new("fq_batch *")
        cap = batch_level_cap() if level_cap is None else int(level_cap)
        self.cubic_scale = None
        if isinstance(cubic_ref, str):          # "auto": share when every lane's cubic is lane 0's, bit for bit
            same = cubic_ref == "auto" and all(np.array_equal(a[k], arrs[0][k])
                                               for a in arrs[1:] for k in ("c3s", "c3f"))
            if same and self.B > 1:
                self.cubic_scale = np.ones(self.B)
                cub = mds + 0
        elif cubic_ref is not None:
            cub = ffi.new("fq_plant_model *")
            ref_arr = fill_model(ffi, cub, cubic_ref, self._keep, x_limit, reuse_steps)
            self.cubic_scale = cubic_scales(arrs, ref_arr)
        if self.cubic_scale is not None:
            sc = np.ascontiguousarray(self.cubic_scale, float)
            self._keep.append(sc)
            st = lib.fq_batch_init_shared(self._b, mds, self.B, cap, cub, self._ptr(sc))
        else:
            st = lib.fq_batch_init(self._b, mds, self.B, cap)
        if st:
            raise ValueError(f"fq_batch_init: {STATUS.get(st, st)} (one mode, size, dt and Newton setting per batch)")
        self._owner = ffi.gc(self._b, lib.fq_batch_free)
        b = self._b
        self.m, self.np, self.ns, self.dt = b.m, b.np, b.ns, float(b.dt)
        L = b.tiles * 8
        self._status = np.frombuffer(ffi.buffer(b.status, 4 * L), np.int32)[:self.B]
        self._k = np.frombuffer(ffi.buffer(b.k, 8 * L), np.int64)[:self.B]
        self._it = np.frombuffer(ffi.buffer(b.iterations, 8 * L), np.int64)[:self.B]
        self._tan = np.frombuffer(ffi.buffer(b.tangents, 8 * L), np.int64)[:self.B]
        self._u = np.zeros((self.B, max(self.np, 1)))
        self._mask = np.ones(self.B, np.uint8)

    @property
    def level(self) -> int:
        """The kernel level in use (0 portable, 1 x86-64-v3, 2 x86-64-v4)."""
        return int(self._b.level)

    @property
    def status(self) -> np.ndarray:
        """Per lane: 0 or the last step's failure code (:data:`STATUS`)."""
        return self._status.copy()

    @property
    def k(self) -> np.ndarray:
        """Steps per lane since its reset."""
        return self._k.copy()

    @property
    def iterations(self) -> np.ndarray:
        return self._it.copy()

    @property
    def tangents(self) -> np.ndarray:
        return self._tan.copy()

    def _ptr(self, a, ctype="double *"):
        return self._ffi.cast(ctype, self._ffi.from_buffer(a)) if a is not None else self._ffi.NULL

    def _maskp(self, mask):
        if mask is None:
            return self._ffi.NULL
        self._mask[:] = np.asarray(mask, bool)
        return self._ptr(self._mask, "unsigned char *")

    def reset(self, x0=None, v0=None, Q0=None, mask=None) -> None:
        """Reset the masked lanes (default: each reference's mode-1 disturbance at rest)."""
        if x0 is None and v0 is None:
            x0 = np.zeros((self.B, self.m))
            for i, ref in enumerate(self.refs):
                ref.reset()
                x0[i] = ref.state.x
        x0 = None if x0 is None else np.ascontiguousarray(x0, float).reshape(self.B, self.m)
        v0 = None if v0 is None else np.ascontiguousarray(v0, float).reshape(self.B, self.m)
        Q0 = None if Q0 is None or not self.np else np.ascontiguousarray(Q0, float).reshape(self.B, self.np)
        self._lib.fq_batch_reset(self._b, self._maskp(mask), self._ptr(x0), self._ptr(v0), self._ptr(Q0))

    def step(self, u=None, mask=None) -> int:
        """One step of the masked lanes with ``u`` (B, n_patches) held; the number that failed."""
        if u is None:
            self._u[:] = 0.0
        else:
            self._u[:, :self.np] = np.asarray(u, float).reshape(self.B, self.np)
        return int(self._lib.fq_batch_step(self._b, self._ptr(self._u), self._maskp(mask)))

    def run(self, nsteps: int, u=None) -> int:
        """``nsteps`` steps of every lane in one C call with ``u`` (B, n_patches) held; the number
        of lanes that failed (the run stops after that step)."""
        self._u[:] = 0.0
        if u is not None:
            self._u[:, :self.np] = np.asarray(u, float).reshape(self.B, self.np)
        return int(self._lib.fq_batch_run(self._b, int(nsteps), self._ptr(self._u), self._ffi.NULL))

    def flops_per_step(self, iterations_per_step: float, tangents_per_step: float) -> float:
        """Floating-point operations of one lane-step (as :meth:`CPlant.flops_per_step`)."""
        return flops_per_step(self._b.n, self._b.m, self._b.N, iterations_per_step, tangents_per_step)

    def state(self, lane: int) -> dict:
        """Copies of a lane's t, x, v, a, Q, I."""
        x, v, a = (np.zeros(self.m) for _ in range(3))
        Q, I = np.zeros(self.np), np.zeros(self.np)
        self._lib.fq_batch_get_state(self._b, int(lane), self._ptr(x), self._ptr(v), self._ptr(a),
                                     self._ptr(Q) if self.np else self._ffi.NULL,
                                     self._ptr(I) if self.np else self._ffi.NULL)
        return {"t": float(self._k[lane]) * self.dt, "x": x, "v": v, "a": a, "Q": Q, "I": I}

    def outputs(self, lane: int) -> Outputs:
        """A lane's outputs of its last step (as :meth:`CPlant.outputs`)."""
        w, wd, wdd = (np.zeros(self.ns) for _ in range(3))
        V, Q, I, Qm = (np.zeros(self.np) for _ in range(4))
        p = (lambda a: self._ptr(a) if a.size else self._ffi.NULL)
        self._lib.fq_batch_get_outputs(self._b, int(lane), p(w), p(wd), p(wdd), p(V), p(Q), p(I), p(Qm))
        return Outputs(float(self._k[lane]) * self.dt, w, wd, wdd, V, Q, I)
