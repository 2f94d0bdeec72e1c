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
} fq_plant_model;
typedef struct { double t; double *w, *wd, *wdd; double *V, *Q, *I; } fq_plant_outputs;
typedef struct {
    int mode, n, np, ns, N, m, npair, nqt, nqp;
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
    """Compile C sources to position-independent objects with their own flags (the plant kernels)."""
    import subprocess
    cc = os.environ.get("CC", "cc")
    objs = []
    for src in sources:
        obj = tmp / (Path(src).stem + ".o")
        cmd = [cc, "-c", "-fPIC", *flags, *[f"-I{d}" for d in include_dirs], str(src), "-o", str(obj)]
        r = subprocess.run(cmd, capture_output=True, text=True, check=False)
        if r.returncode:
            raise fwbuild.BuildError(f"compiling {Path(src).name} failed:\n{r.stderr.strip()}")
        objs.append(str(obj))
    return objs


def compile_module(stem: str, cdef: str, source: str, sources: list, include_dirs: list,
                   flags: list, link: list = (), kernels: list = (), kernel_flags: list = ()):
    """Compile (or fetch from the cache) a cffi API-mode module; returns the imported module.

    ``sources`` are compiled by cffi with ``flags`` (the firmware: as its own build);
    ``kernels`` (the plant and loop) separately with ``kernel_flags`` and linked in.
    """
    import cffi
    h = hashlib.sha256()
    for f in list(sources) + list(kernels):
        h.update(str(Path(f).name).encode() + b"\0" + Path(f).read_bytes())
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
    return compile_module("_fqplant" + ("_san" if sanitize else ""), PLANT_CDEF, '#include "fq_plant.h"\n', [],
                          [CSRC], fwbuild.BASE_FLAGS, link, [CSRC / "fq_plant.c"], k_flags)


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

    def flops_per_step(self, iterations_per_step: float) -> float:
        """Floating-point operations of one step of the C kernel (from the model sizes).

        One tangent evaluation (quadratic 2 N^2 m, symmetric cubic 2 nqp^2, assembly 7 m N),
        one LU (2/3 m^3) and, per further iteration, one force evaluation (2 m N + 2 m npair
        + 2 n nqt plus the monomials) and a residual with two triangular solves (6 m^2).
        """
        p = self._p
        n, m, N, npair, nqp, nqt = p.n, p.m, p.N, p.npair, p.nqp, p.nqt
        system = 2 * N * N * m + 2 * nqp * nqp + 7 * m * N + npair + nqp
        force = 2 * (m * N + m * npair + n * nqt) + npair + nqp + nqt
        return (system + 2 / 3 * m ** 3 + 4 * m * m + 8 * m
                + max(iterations_per_step - 1.0, 0.0) * (force + 6 * m * m + 4 * m))

    def outputs(self) -> Outputs:
        """The outputs of the last step (copies, as :meth:`ReducedPlant.outputs` gives)."""
        w, wd, wdd, V, Q, I = (a.copy() for a in self._out)
        return Outputs(self.t, w, wd, wdd, V, Q, I)
