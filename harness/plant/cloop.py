"""The whole SIL scenario loop in C: the compiled plant and the generated firmware in one module.

One cffi module per firmware folder links ``csrc/fq_plant.c``, ``csrc/fq_loop.c`` and the
firmware's ``controller.c`` / ``shunt.c``; a small glue (rendered from the firmware's
``manifest.json``: prefix, numeric type, sizes, header names, fixed-point fraction bits)
wraps ``<prefix>_step`` and ``<prefix>_shunt_step`` as :c:type:`fq_law` (physical units in
and out; fixed point converts to and from the Q formats as :class:`harness.build.Controller`
does). Python configures a scenario and makes one call::

    fw = build.build("DIR/firmware")
    r = run_scenario(plant_setup.load(design), fw, ScenarioConfig("active", Ts, t_on, t_end))
    r.t, r.w_over_h, r.command, r.metrics       # numpy histories and the suppression metrics

A Newton failure or a divergence ends the run early with ``r.state == "divergent"`` and
``r.fail_step`` / ``r.fail_t``; the histories stop at the last good period (never NaN).
"""
from __future__ import annotations

from dataclasses import dataclass

from pathlib import Path

import numpy as np
from flutterquell.design.plant import ReducedPlant
from flutterquell.design.simulate import DIVERGENCE_W_OVER_H
from flutterquell.design.suppression import suppression_metrics

from .. import build as fwbuild
from ..loop import LoopResult, SensorPath, schedule_status
from .lqg_law import LQGLaw
from .cplant import BATCH_CDEF, CSRC, PLANT_CDEF, STATUS, CPlant, CPlantBatch, batch_kernels, compile_module, \
    kernel_flags

METRIC_KEYS = ("uncontrolled_peak_w_over_h", "controlled_peak_w_over_h", "uncontrolled_amplitude_w_over_h",
               "controlled_amplitude_w_over_h", "reduction_percent", "amplitude_reduction_percent",
               "static_w_over_h", "settling_cycles", "max_command_ratio", "lco_frequency_hz")
KINDS = {"active": 0, "shunt": 1, "ideal": 2}
SENSE = {"displacement": 0, "velocity": 1, "acceleration": 2, "patch": 3}

LOOP_CDEF = """
typedef struct { void *ctx; void (*reset)(void *ctx); void (*step)(void *ctx, const double *in, double *out); } fq_law;
typedef struct {
    int kind; int substeps; long k_on, n_periods; double h; double u_limit; int n_in;
    const int *sense_kind; const int *sense_index; const double *noise; int adc_bits;
    const double *full_scale; int delay; const double *V_max;
    int dropout_sensor; long dropout_k0, dropout_k1;
} fq_loop_config;
typedef struct {
    int status; long periods_done; long fail_step; double fail_t; double max_command_ratio; double law_seconds;
} fq_loop_result;
void fq_loop_run(fq_plant *pre, fq_plant *post, const fq_law *law, const fq_loop_config *cfg,
                 const double *x0, double *work, double *t, double *w_over_h, double *command,
                 fq_loop_result *res);
typedef struct { ...; } fqg_controller;
typedef struct { ...; } fqg_shunt;
void fqg_bind_controller(fq_law *law, fqg_controller *g);
void fqg_bind_shunt(fq_law *law, fqg_shunt *g);
void fqg_schedule(fqg_controller *g, double lam, double temperature_K);
unsigned int fqg_schedule_status(const fqg_controller *g);
void fqg_shunt_schedule(fqg_shunt *g, double lam, double temperature_K);
typedef struct {
    double *t; double *w_over_h; double *command; long stride; int n_in_max; double *work; unsigned char *mask;
    double *handover_out; const double *handover_in;
} fq_loop_batch_io;
void fq_loop_batch_run(fq_batch *pre, fq_batch *post, const fq_law *laws, const fq_loop_config *cfgs,
                       const double *x0, const fq_loop_batch_io *io, fq_loop_result *res);
typedef struct {
    int n, p, m; const double *K, *M, *A, *B, *C, *D, *y0; double u_max; double *xp, *xh, *u, *r; int fault;
} fq_lqg;
void fq_lqg_bind(fq_law *law, fq_lqg *g);
"""
REUSE_STEPS = 32
"""Modified Newton across steps in the compiled loop: a step starts from the LU factors of the
last fresh effective tangent while they are at most this many steps old; any iteration that
contracts by less than THETA_REFRESH (0.01) refreshes them at once (the convergence test, and so
the accuracy, is the reference's). The effective tangent is dominated by the Newmark mass term
(4 M / dt^2), so the factors stay good for many steps: about 2 iterations per step either way."""


def _header(man: dict, suffix: str) -> str:
    """The firmware header ending in ``suffix`` (``controller.h``; later ``<prefix>_controller.h``)."""
    names = [f for f in man.get("files", []) if f.endswith(suffix)]
    return names[0] if names else suffix


def _source(man: dict, folder, part: str) -> str:
    """The C source of ``part`` ("controller" or "shunt"): ``<part>.c``, or a prefixed
    ``<prefix>_<part>.c`` when a firmware names its sources so."""
    names = sorted({*man.get("files", []), *(f.name for f in Path(folder).glob("*.c"))})
    for name in (f"{part}.c", *[n for n in names if n.endswith(f"_{part}.c")]):
        if name in names:
            return name
    raise FileNotFoundError(f"{folder}: no {part}.c (regenerate the firmware)")


def _conv(man: dict, part: str, inp: str, out: str):
    """C expressions converting a law's input ``x`` (double) and its output ``q`` (firmware type)."""
    if man["numeric_type"] != "fixed":
        real = f"{man['prefix']}_real"
        return f"({real})x", "(double)q", ""
    fb = man["fixed_point"]["frac_bits"][part]
    tabs = (f"static const int fqg_{part}_fin[] = {{{', '.join(str(int(v)) for v in fb[inp])}}};\n"
            f"static const int fqg_{part}_fout[] = {{{', '.join(str(int(v)) for v in fb[out])}}};\n")
    return f"fqg_to_q(x, fqg_{part}_fin[j])", f"ldexp((double)q, -fqg_{part}_fout[j])", tabs


GLUE_HEAD = """
#include <math.h>
#include <stdint.h>
{includes}
#include "fq_loop.h"
#include "fq_loop_batch.h"
#include "fq_lqg.h"

/* round half to even (numpy.rint), saturate to +-(2^31 - 1); a non-finite reading gives 0 here
   and travels as a cleared bit of in.valid (fixed point: validity is out of band) */
static int32_t fqg_to_q(double x, int f) __attribute__((unused));
static int32_t fqg_to_q(double x, int f)
{{
    double v;
    if (!isfinite(x)) {{
        return 0;
    }}
    v = nearbyint(ldexp(x, f));
    if (v > 2147483647.0) {{ v = 2147483647.0; }}
    if (v < -2147483647.0) {{ v = -2147483647.0; }}
    return (int32_t)v;
}}
{tabs}
"""

GLUE_CONTROLLER = """
typedef struct {{ {P}_state s; {P}_inputs in; {P}_outputs out; }} fqg_controller;
static void fqg_ctl_reset(void *c) {{ {P}_reset(&((fqg_controller *)c)->s); }}
static void fqg_ctl_step(void *c, const double *in, double *out)
{{
    fqg_controller *g = (fqg_controller *)c;
    int j;
    for (j = 0; j < {ny}; ++j) {{ double x = in[j]; g->in.y[j] = {cin}; }}
    {cvalid}
    {P}_step(&g->s, &g->in, &g->out);
    for (j = 0; j < {nu}; ++j) {{ double r; {T} q = g->out.u[j]; r = {cout}; out[j] = r; }}
}}
void fqg_bind_controller(fq_law *law, fqg_controller *g)
{{
    {P}_init(&g->s);
    law->ctx = g; law->reset = fqg_ctl_reset; law->step = fqg_ctl_step;
}}
{schedule}
"""

GLUE_SCHEDULE = """
/* the scenario's operating point as the scheduling inputs (loaded by the loop's reset) */
void fqg_schedule(fqg_controller *g, double lam, double temperature_K)
{{
    {P}_set_schedule(&g->s, {lam}, isfinite(lam) ? 1u : 0u, {tk}, isfinite(temperature_K) ? 1u : 0u);
}}
/* the scheduling status bits ({P}_SCHED_*) of the tables in use */
unsigned int fqg_schedule_status(const fqg_controller *g) {{ return (unsigned int)g->s.sched_status; }}
"""
GLUE_NO_SCHEDULE = """
void fqg_schedule(fqg_controller *g, double lam, double temperature_K) {{ (void)g; (void)lam; (void)temperature_K; }}
unsigned int fqg_schedule_status(const fqg_controller *g) {{ (void)g; return 0u; }}
"""
"""The glue's scheduling hook: a gain-scheduled firmware gets the scenario's (lambda, T); a
fixed-gain one ignores it."""

GLUE_SHUNT = """
typedef struct {{ {P}_shunt_state s; {P}_shunt_inputs in; {P}_shunt_outputs out; }} fqg_shunt;
static void fqg_sh_reset(void *c) {{ {P}_shunt_reset(&((fqg_shunt *)c)->s); }}
static void fqg_sh_step(void *c, const double *in, double *out)
{{
    fqg_shunt *g = (fqg_shunt *)c;
    int j;
    for (j = 0; j < {ns}; ++j) {{ double x = in[j]; g->in.v[j] = {sin}; }}
    {svalid}
    {P}_shunt_step(&g->s, &g->in, &g->out);
    for (j = 0; j < {ns}; ++j) {{ double r; {T} q = g->out.i[j]; r = {sout}; out[j] = r; }}
}}
void fqg_bind_shunt(fq_law *law, fqg_shunt *g)
{{
    {P}_shunt_init(&g->s);
    law->ctx = g; law->reset = fqg_sh_reset; law->step = fqg_sh_step;
}}
{schedule}
"""

GLUE_SHUNT_SCHEDULE = """
/* the scenario's operating point as the shunts' scheduling inputs (decided by the loop's reset) */
void fqg_shunt_schedule(fqg_shunt *g, double lam, double temperature_K)
{{
    {P}_shunt_set_schedule(&g->s, {lam}, isfinite(lam) ? 1u : 0u, {tk}, isfinite(temperature_K) ? 1u : 0u);
}}
"""
GLUE_NO_SHUNT_SCHEDULE = """
void fqg_shunt_schedule(fqg_shunt *g, double lam, double temperature_K) {{ (void)g; (void)lam; (void)temperature_K; }}
"""
"""The glue's shunt scheduling hook: a scheduled shunt firmware (manifest ``shunt_schedule``)
gets the scenario's (lambda, T) as the controller does; an always-connected one ignores it."""

GLUE_ABSENT = """
typedef struct {{ int unused; }} fqg_{part};
void fqg_bind_{part}(fq_law *law, fqg_{part} *g) {{ (void)law; (void)g; }}
"""
GLUE_ABSENT_SHUNT_SCHEDULE = """
void fqg_shunt_schedule(fqg_shunt *g, double lam, double temperature_K) { (void)g; (void)lam; (void)temperature_K; }
"""
GLUE_ABSENT_SCHEDULE = """
void fqg_schedule(fqg_controller *g, double lam, double temperature_K) { (void)g; (void)lam; (void)temperature_K; }
unsigned int fqg_schedule_status(const fqg_controller *g) { (void)g; return 0u; }
"""
"""The glue of a law the firmware does not have (a one-law design): binding it does nothing."""


def glue_source(man: dict) -> str:
    """The C glue between fq_loop and one firmware, from its manifest (the only firmware-API code);
    a one-law firmware gets a do-nothing binding for the law it lacks."""
    from ..build import laws
    P, s = man["prefix"], man["sizes"]
    ctl, sh = laws(man)
    fixed = man["numeric_type"] == "fixed"
    T = f"{P}_q" if fixed else f"{P}_real"
    cin, cout, t1 = _conv(man, "controller", "y", "u") if ctl else ("", "", "")
    sin, sout, t2 = _conv(man, "shunt", "v", "i") if sh else ("", "", "")
    includes = [f'#include "{_header(man, h)}"' for h, keep in (("controller.h", ctl), ("shunt.h", sh)) if keep]
    text = GLUE_HEAD.format(includes="\n".join(includes), tabs=t1 + t2)
    text += GLUE_CONTROLLER.format(P=P, T=T, ny=s["ny"], nu=s["nu"], cin=cin, cout=cout,
                                   cvalid=_valid_mask(s["ny"]) if fixed else "",
                                   schedule=_schedule_glue(man)) if ctl else \
        GLUE_ABSENT.format(part="controller") + GLUE_ABSENT_SCHEDULE
    text += GLUE_SHUNT.format(P=P, T=T, ns=s["n_shunts"], sin=sin, sout=sout,
                              svalid=_valid_mask(s["n_shunts"]) if fixed else "",
                              schedule=_shunt_schedule_glue(man)) if sh else \
        GLUE_ABSENT.format(part="shunt") + GLUE_ABSENT_SHUNT_SCHEDULE
    return text


def _schedule_call(man: dict, key: str, on: str, off: str) -> str:
    """The glue's scheduling call of the firmware's ``man[key]`` schedule (``on`` formatted with
    the prefix and the two inputs; fixed point: rounded to their formats), ``off`` without one."""
    sch = man.get(key)
    P = man["prefix"]
    if sch is None:
        return off.format()
    if man["numeric_type"] == "fixed":
        fb = sch["input_frac_bits"]
        lam, tk = f"fqg_to_q(lam, {int(fb['lambda'])})", f"fqg_to_q(temperature_K, {int(fb['temperature'])})"
    else:
        lam, tk = f"({P}_real)lam", f"({P}_real)temperature_K"
    return on.format(P=P, lam=lam, tk=tk)


def _shunt_schedule_glue(man: dict) -> str:
    """``fqg_shunt_schedule``: ``<prefix>_shunt_set_schedule`` for a scheduled shunt firmware, a
    no-op otherwise."""
    return _schedule_call(man, "shunt_schedule", GLUE_SHUNT_SCHEDULE, GLUE_NO_SHUNT_SCHEDULE)


def _schedule_glue(man: dict) -> str:
    """``fqg_schedule`` of a firmware: ``<prefix>_set_schedule`` for a gain-scheduled one, a no-op
    otherwise."""
    return _schedule_call(man, "schedule", GLUE_SCHEDULE, GLUE_NO_SCHEDULE)


def _valid_mask(n: int) -> str:
    """C statement setting ``g->in.valid`` (fixed point): bit j set when input j is finite."""
    return ("g->in.valid = 0u; for (j = 0; j < " + str(n) + "; ++j) { if (isfinite(in[j])) "
            "{ g->in.valid = (uint_least16_t)(g->in.valid | (1u << j)); } }")


def loop_module(fw: fwbuild.Firmware, sanitize: bool = False):
    """The cffi module of plant + loop + this firmware (compiled once, cached by content)."""
    man = fw.manifest
    have = dict(zip(("controller", "shunt"), fwbuild.laws(man)))
    srcs = [fw.firmware_dir / _source(man, fw.firmware_dir, part) for part in ("controller", "shunt") if have[part]]
    san = fwbuild.SANITIZE_FLAGS if sanitize else []
    return compile_module(f"_fqloop_{man['prefix']}_{man['numeric_type']}" + ("_san" if sanitize else ""),
                          PLANT_CDEF + BATCH_CDEF + LOOP_CDEF, glue_source(man), srcs, [CSRC, fw.firmware_dir],
                          fwbuild.BASE_FLAGS + san, fwbuild.SANITIZE_LINK if sanitize else [],
                          _kernels(san), kernel_flags() + san)


def _kernels(san) -> list:
    """The plant, the loop, the batched loop (kernel flags) and the batched plant (one object per level)."""
    return [CSRC / "fq_plant.c", CSRC / "fq_loop.c", CSRC / "fq_loop_batch.c", CSRC / "fq_lqg.c",
            *batch_kernels(san)]


@dataclass
class ScenarioConfig:
    """One closed-loop scenario: ``kind`` "active", "shunt" (synthetic inductor) or "ideal" (R-L).

    ``Ts``: law period (s); ``t_on``, ``t_end`` (s); ``substeps``: plant steps per period;
    ``path``: sensor noise / ADC / delay; ``u_limit``: extra command limit; ``lam``,
    ``mu_over_mach``, ``dT``: flow and temperature overrides (default: the design's case);
    ``shunts``: ideal (R, L) per patch (default: design.json's); ``x_limit``: the run is
    divergent when a state exceeds this many reference magnitudes (a mode's |w| over 20 h, as
    :data:`flutterquell.design.simulate.DIVERGENCE_W_OVER_H`).
    """

    kind: str
    Ts: float
    t_on: float
    t_end: float
    substeps: int = 1
    path: SensorPath | None = None
    u_limit: float | None = None
    lam: float | None = None
    mu_over_mach: float | None = None
    dT: float | None = None
    shunts: list | None = None
    x_limit: float = DIVERGENCE_W_OVER_H
    schedule: tuple | None = None
    """Active, gain-scheduled firmware: the scheduling inputs ``(lambda, temperature K)`` it reads
    (a reading with a sensor error; NaN: flagged invalid); None: the scenario's operating point."""
    dropout: tuple | None = None
    """Active: ``(input j, k0, k1)``, input j reads 0 (a disconnected sensor) for the law's
    samples [k0, k1) counted from the switch-on (after noise and ADC, as a campaign's dropout)."""


@dataclass
class CompiledResult(LoopResult):
    """:class:`harness.loop.LoopResult` plus the run's state (``"ok"`` or ``"divergent"``)."""

    state: str = "ok"
    fail_step: int = 0
    fail_t: float = 0.0
    reason: str = ""
    schedule_status: int | None = None
    """The scheduling status bits of the tables the run ended on (``<prefix>_SCHED_*``,
    :mod:`harness.schedule_inputs`); None: a fixed-gain law (no scheduling inputs)."""


def operating_point(dp, sc: ScenarioConfig) -> tuple:
    """(lambda, temperature amplitude K) of a scenario: its overrides, else the design's case."""
    lam = dp.setup.case.flow.lambda_ if sc.lam is None else sc.lam
    return float(lam), float(dp.setup.dT if sc.dT is None else sc.dT)


def scheduling_reading(dp, sc: ScenarioConfig) -> tuple:
    """The ``(lambda, T)`` a gain-scheduled law reads in a scenario: ``sc.schedule``, else the
    scenario's operating point (:func:`operating_point`)."""
    return operating_point(dp, sc) if sc.schedule is None else (float(sc.schedule[0]), float(sc.schedule[1]))


def _schedule_python_law(law, dp, sc: ScenarioConfig) -> None:
    """Give a scheduled Python law (one with ``set_operating_point``: a gain-scheduled controller
    or a scheduled shunt) the scenario's reading, as the firmware glue gets it (fqg_schedule,
    fqg_shunt_schedule) and as harness.loop gives it to both."""
    if hasattr(law, "set_operating_point"):
        law.set_operating_point(*scheduling_reading(dp, sc))


def _plant_args(dp, sc: ScenarioConfig) -> tuple:
    """(reduced model, lambda, mu/M, dT, plant step s, sensor points, post-switch-on electrics) of a
    scenario: the operating point and the plants' common arguments (:func:`_plants`, :func:`_refs`)."""
    setup, rom = dp.setup, dp.setup.rom
    case = setup.case
    lam = case.flow.lambda_ if sc.lam is None else sc.lam
    mu = case.flow.mu_over_mach if sc.mu_over_mach is None else sc.mu_over_mach
    dT = setup.dT if sc.dT is None else sc.dT
    resp = (0.75 * rom.a, 0.5 * rom.b_width)
    pts = [resp] + [(s.x, s.y) for s in dp.sensors if s.x is not None]
    post = ("shunt", sc.shunts or dp.shunts) if sc.kind == "ideal" else ("current", None)
    return rom, lam, mu, dT, sc.Ts / sc.substeps, pts, post


def _plants(dp, sc: ScenarioConfig, mod, reuse_steps: int = 0):
    rom, lam, mu, dT, dt, pts, post = _plant_args(dp, sc)
    if sc.kind == "active":
        return CPlant(rom, lam, mu, dT, dt, "voltage", sensors=pts, x_limit=sc.x_limit, module=mod,
                      reuse_steps=reuse_steps), None
    return (CPlant(rom, lam, mu, dT, dt, "short", x_limit=sc.x_limit, module=mod, reuse_steps=reuse_steps),
            CPlant(rom, lam, mu, dT, dt, post[0], shunts=post[1], x_limit=sc.x_limit, module=mod,
                   reuse_steps=reuse_steps))


def _refs(dp, sc: ScenarioConfig):
    """The (pre, post) reference plants of a scenario (post None for active), as :func:`_plants`."""
    rom, lam, mu, dT, dt, pts, post = _plant_args(dp, sc)
    if sc.kind == "active":
        return ReducedPlant(rom, lam, mu, dT, dt, "voltage", sensors=pts), None
    return (ReducedPlant(rom, lam, mu, dT, dt, "short"),
            ReducedPlant(rom, lam, mu, dT, dt, post[0], shunts=post[1]))


def _periods(sc: ScenarioConfig) -> tuple[int, int]:
    """(k_on, n_periods) of a scenario (as :func:`run_scenario`)."""
    k_on = round(sc.t_on / sc.Ts)
    n_periods = round(sc.t_end / sc.Ts) if sc.kind == "active" else k_on + round((sc.t_end - sc.t_on) / sc.Ts)
    return k_on, n_periods


def _config(ffi, dp, sc: ScenarioConfig, n_periods: int, k_on: int, keep: list, cfg=None):
    rom = dp.setup.rom
    cfg = ffi.new("fq_loop_config *") if cfg is None else cfg
    cfg.kind, cfg.substeps, cfg.k_on, cfg.n_periods = KINDS[sc.kind], sc.substeps, k_on, n_periods
    cfg.h, cfg.u_limit = rom.h, float(sc.u_limit or 0.0)
    if sc.kind == "active":
        kinds, idx, k = [], [], 1
        for s in dp.sensors:
            kinds.append(SENSE[s.kind])
            if s.kind == "patch":
                idx.append(rom.patch_names.index(s.patch))
            else:
                idx.append(k)
                k += 1
    else:
        kinds, idx = [0] * rom.n_patches, list(range(rom.n_patches))
    cfg.n_in = n_in = len(kinds)
    path = sc.path or SensorPath()

    def arr(a, ctype="double"):
        a = np.ascontiguousarray(a, dtype=np.int32 if ctype == "int" else np.float64)
        keep.append(a)
        return ffi.cast(f"const {ctype} *", ffi.from_buffer(a)) if a.size else ffi.NULL
    cfg.sense_kind, cfg.sense_index = arr(kinds, "int"), arr(idx, "int")
    n_samples = n_periods - k_on
    if path.noise is not None:
        z = path.noise_rows(n_samples)                  # the stream SensorPath.sample reads
        if z.shape != (n_samples, n_in):
            raise ValueError(f"noise: {z.shape[1]} sigmas for {n_in} law inputs")
        cfg.noise = arr(z)
    else:
        cfg.noise = ffi.NULL
    cfg.adc_bits = int(path.adc_bits or 0)
    cfg.full_scale = arr(path.full_scale if path.adc_bits else np.zeros(n_in))
    cfg.delay = int(path.delay)
    cfg.V_max = arr(rom.V_max)
    if sc.dropout is not None:
        j, k0, k1 = (int(v) for v in sc.dropout)
        if not 0 <= j < n_in:
            raise ValueError(f"dropout: input {j} out of range (the law has {n_in} inputs)")
        cfg.dropout_sensor, cfg.dropout_k0, cfg.dropout_k1 = j, k0, k1
    return cfg


def _python_law(ffi, law_obj, n_in: int, n_out: int, keep: list):
    """A Python law (``reset()``, ``step(in) -> out``) behind an fq_law (a cffi callback per call)."""
    law = ffi.new("fq_law *")

    @ffi.callback("void(void *)")
    def reset(ctx):
        law_obj.reset()

    @ffi.callback("void(void *, const double *, double *)")
    def step(ctx, inp, out):
        x = np.frombuffer(ffi.buffer(inp, 8 * n_in), np.float64).copy()
        np.frombuffer(ffi.buffer(out, 8 * n_out), np.float64)[:] = law_obj.step(x)
    keep += [reset, step]
    law.ctx, law.reset, law.step = ffi.NULL, reset, step
    return law


def run_scenario(dp, fw: fwbuild.Firmware | None, sc: ScenarioConfig, module=None, law=None,
                 reuse_steps: int = 0) -> CompiledResult:
    """Run one scenario in C (``dp``: :class:`harness.plant.setup.DesignPlant`); the histories at
    the law's rate and the suppression metrics.

    The law is the firmware ``fw`` linked into the loop, or (``fw=None``) a Python object
    ``law`` with ``reset()`` and ``step(in) -> out`` called back from C (the reference laws,
    e.g. the shunt-rate sweep; a gain-scheduled one, with ``set_operating_point``, gets the
    scheduling inputs the linked firmware would), or nothing for "ideal". ``reuse_steps``: modified Newton across
    steps (:data:`REUSE_STEPS`; default 0: the numpy loop's Newton path, step for step).
    """
    if sc.kind not in KINDS:
        raise ValueError(f"scenario kind must be one of {sorted(KINDS)}, got {sc.kind!r}")
    if fw is None and law is None and sc.kind != "ideal":
        raise ValueError(f"a {sc.kind!r} scenario needs a built firmware or a Python law")
    mod = module or (loop_module(fw) if fw is not None else _ideal_module())
    ffi, lib = mod.ffi, mod.lib
    rom = dp.setup.rom
    pre, post = _plants(dp, sc, mod, reuse_steps)
    k_on = round(sc.t_on / sc.Ts)
    n_periods = round(sc.t_end / sc.Ts) if sc.kind == "active" else \
        k_on + round((sc.t_end - sc.t_on) / sc.Ts)
    keep: list = []
    cfg = _config(ffi, dp, sc, n_periods, k_on, keep)
    npch = rom.n_patches
    py_law = law if sc.kind != "ideal" and fw is None else None
    if isinstance(py_law, LQGLaw):
        law = py_law.bind(ffi, lib, keep)
    elif py_law is not None:
        _schedule_python_law(py_law, dp, sc)
        law = _python_law(ffi, py_law, cfg.n_in, npch, keep)
    else:
        law = ffi.new("fq_law *")
        if sc.kind != "ideal":
            g = ffi.new("fqg_controller *" if sc.kind == "active" else "fqg_shunt *")
            (lib.fqg_bind_controller if sc.kind == "active" else lib.fqg_bind_shunt)(law, g)
            if sc.kind == "active":            # the scheduling inputs (a scheduled firmware)
                lib.fqg_schedule(g, *scheduling_reading(dp, sc))
            else:                              # the shunts read the same inputs (a scheduled shunt)
                lib.fqg_shunt_schedule(g, *scheduling_reading(dp, sc))
    t, w = np.zeros(n_periods), np.zeros(n_periods)
    cmd = np.zeros((n_periods, npch))
    work = np.zeros(cfg.n_in + 6 * npch + 2 * rom.n + 8)
    x0 = np.ascontiguousarray(pre.ref.initial_condition(), float)
    res = ffi.new("fq_loop_result *")
    dptr = lambda a: ffi.cast("double *", ffi.from_buffer(a))
    import time
    w0 = time.perf_counter()
    lib.fq_loop_run(pre._p, post._p if post is not None else ffi.NULL, law if sc.kind != "ideal" else ffi.NULL,
                    cfg, dptr(x0), dptr(work), dptr(t), dptr(w), dptr(cmd), res)
    wall = time.perf_counter() - w0
    done = int(res.periods_done)
    t, w, cmd = t[:done], w[:done], cmd[:done]
    state = "ok" if res.status == 0 else "divergent"
    if state == "ok":
        m = suppression_metrics(t, w, sc.t_on, float(res.max_command_ratio))
    else:                                    # every measure undefined: criteria fail, JSON null
        m = dict.fromkeys(METRIC_KEYS, float("nan"))
    sched = None
    if sc.kind == "active" and fw is not None and fw.manifest.get("schedule") is not None:
        sched = int(lib.fqg_schedule_status(g))
    elif sc.kind == "active" and py_law is not None:
        sched = schedule_status(py_law)
    return CompiledResult("active" if sc.kind == "active" else "passive", t, w, cmd, sc.t_on, m,
                          wall - float(res.law_seconds), float(res.law_seconds), state=state,
                          fail_step=int(res.fail_step), fail_t=float(res.fail_t),
                          reason=STATUS.get(int(res.status), "") if res.status else "",
                          schedule_status=sched)


def _ideal_module(sanitize: bool = False):
    """Plant + loop without firmware (the ideal R-L scenario): a glue with no firmware calls."""
    src = ('#include "fq_loop.h"\n#include "fq_loop_batch.h"\n#include "fq_lqg.h"\n'
           "typedef struct { int unused; } fqg_controller;\n"
           "typedef struct { int unused; } fqg_shunt;\n"
           "void fqg_bind_controller(fq_law *law, fqg_controller *g) { (void)law; (void)g; }\n"
           "void fqg_bind_shunt(fq_law *law, fqg_shunt *g) { (void)law; (void)g; }\n"
           "void fqg_schedule(fqg_controller *g, double lam, double temperature_K) "
           "{ (void)g; (void)lam; (void)temperature_K; }\n"
           "unsigned int fqg_schedule_status(const fqg_controller *g) { (void)g; return 0u; }\n"
           "void fqg_shunt_schedule(fqg_shunt *g, double lam, double temperature_K) "
           "{ (void)g; (void)lam; (void)temperature_K; }\n")
    san = fwbuild.SANITIZE_FLAGS if sanitize else []
    return compile_module("_fqloop_ideal" + ("_san" if sanitize else ""), PLANT_CDEF + BATCH_CDEF + LOOP_CDEF, src,
                          [], [CSRC], fwbuild.BASE_FLAGS + san, fwbuild.SANITIZE_LINK if sanitize else [],
                          _kernels(san), kernel_flags() + san)


# --- the interface of harness.loop (a drop-in engine: ``from . import cloop as engine``) -----

def _as_design_plant(setup, sensors, Ts, t_on, t_end, ideal=None):
    from .setup import DesignPlant
    return DesignPlant(setup.case, setup, list(sensors or []), Ts, Ts, list(ideal or []), t_on, t_end)


def _law_args(firmware):
    """(linked firmware, Python law): a :class:`harness.build.Firmware` is linked into the loop,
    any other object (a cffi-built Controller/Shunt, a reference law, a wrapper) is called back."""
    return (firmware, None) if isinstance(firmware, fwbuild.Firmware) else (None, firmware)


def run_active(setup, sensors, firmware, Ts: float, t_on: float, t_end: float, substeps: int = 1,
               path: SensorPath | None = None, clock=None) -> CompiledResult:
    """:func:`harness.loop.run_active` in C (``clock`` is ignored: C times itself)."""
    fw, law = _law_args(firmware)
    dp = _as_design_plant(setup, sensors, Ts, t_on, t_end)
    return run_scenario(dp, fw, ScenarioConfig("active", Ts, t_on, t_end, substeps=substeps, path=path), law=law)


def run_shunt(setup, firmware, Ts: float, t_on: float, t_end: float, substeps: int = 1,
              path: SensorPath | None = None, ideal=None, clock=None) -> CompiledResult:
    """:func:`harness.loop.run_shunt` in C (``ideal = [(R, L), ...]`` instead of a firmware)."""
    dp = _as_design_plant(setup, [], Ts, t_on, t_end, ideal)
    if ideal is not None:
        return run_scenario(dp, None, ScenarioConfig("ideal", Ts, t_on, t_end, substeps=substeps, shunts=list(ideal)))
    fw, law = _law_args(firmware)
    return run_scenario(dp, fw, ScenarioConfig("shunt", Ts, t_on, t_end, substeps=substeps, path=path), law=law)


@dataclass
class PrePhase:
    """The uncontrolled phase [0, t_on) of B shunt-kind lanes ("shunt" and "ideal" share it:
    the short-circuited plant from the mode-1 disturbance, stepped at the law period), run
    once (:func:`run_pre_phase`) and handed to :func:`run_scenarios` of either kind.

    ``handover``: (B, 2 n + n_patches + 1) the pre plant's x, v, Qm and step count at k_on;
    ``t``, ``w_over_h``: (B, k_on) its histories; ``status``, ``periods_done``, ``fail_step``,
    ``fail_t``: per lane (a lane that failed before k_on is divergent in every scenario)."""

    key: tuple
    handover: np.ndarray
    t: np.ndarray
    w_over_h: np.ndarray
    status: np.ndarray
    periods_done: np.ndarray
    fail_step: np.ndarray
    fail_t: np.ndarray

    def failed(self, i: int, sc: ScenarioConfig, npch: int) -> CompiledResult:
        """Lane i's result when it failed before switch-on (as one run of any shunt kind)."""
        done = int(self.periods_done[i])
        return CompiledResult("passive", self.t[i, :done].copy(), self.w_over_h[i, :done].copy(),
                              np.zeros((done, npch)), sc.t_on, dict.fromkeys(METRIC_KEYS, float("nan")),
                              state="divergent", fail_step=int(self.fail_step[i]), fail_t=float(self.fail_t[i]),
                              reason=STATUS.get(int(self.status[i]), ""))


def pre_phase_key(dps, scs) -> tuple:
    """What a shunt-kind lane's pre phase depends on besides its reduced model (the caller
    keeps the setups alive while the key is in use): per lane the setup's identity, flight
    condition overrides, t_on; and the shared Ts, substeps, x_limit."""
    return (tuple((id(dp.setup), sc.lam, sc.mu_over_mach, sc.dT, sc.t_on) for dp, sc in zip(dps, scs)),
            scs[0].Ts, scs[0].substeps, scs[0].x_limit)


def run_pre_phase(dps, scs, module=None, reuse_steps: int = REUSE_STEPS) -> PrePhase:
    """The shared pre phase of B shunt-kind lanes (``scs``: their "shunt" or "ideal" configs;
    only the timing, flight condition and model are read): the short-circuited plants stepped
    to each lane's k_on, bit for bit those steps of :func:`run_scenarios`."""
    dps, scs = list(dps), list(scs)
    mod = module or _ideal_module()
    ffi, lib = mod.ffi, mod.lib
    B = len(scs)
    cut = [ScenarioConfig("ideal", sc.Ts, sc.t_on, sc.t_on, substeps=sc.substeps, lam=sc.lam,
                          mu_over_mach=sc.mu_over_mach, dT=sc.dT, shunts=[], x_limit=sc.x_limit) for sc in scs]
    refs = [ReducedPlant(*_plant_args(dp, sc)[:5], "short") for dp, sc in zip(dps, cut)]
    pre = CPlantBatch(refs, x_limit=scs[0].x_limit, reuse_steps=reuse_steps, module=mod)
    keep: list = []
    cfgs = ffi.new("fq_loop_config[]", B)
    periods = [_periods(sc) for sc in cut]
    for i, (dp, sc) in enumerate(zip(dps, cut)):
        _config(ffi, dp, sc, periods[i][1], periods[i][0], keep, cfg=cfgs + i)
    n, npch = pre.m, pre.np
    stride = max(max(q[1] for q in periods), 1)
    t, w = np.zeros((B, stride)), np.zeros((B, stride))
    cmd = np.zeros((B, stride, npch))
    hand = np.zeros((B, 2 * n + npch + 1))
    work = np.zeros(B * (1 + 4 * npch + 2 * n) + 2 * n + 3 * npch + 8)
    mask = np.zeros(4 * B, np.uint8)
    x0 = np.ascontiguousarray([r.initial_condition() for r in refs], float)
    dptr = lambda a: ffi.cast("double *", ffi.from_buffer(a))
    io = ffi.new("fq_loop_batch_io *")
    io.t, io.w_over_h, io.command, io.stride, io.n_in_max = dptr(t), dptr(w), dptr(cmd), stride, 1
    io.work, io.mask = dptr(work), ffi.cast("unsigned char *", ffi.from_buffer(mask))
    io.handover_out, io.handover_in = dptr(hand), ffi.NULL
    res = ffi.new("fq_loop_result[]", B)
    lib.fq_loop_batch_run(pre._b, ffi.NULL, ffi.NULL, cfgs, dptr(x0), io, res)
    get = lambda f, dt: np.array([getattr(res[i], f) for i in range(B)], dt)
    return PrePhase(pre_phase_key(dps, scs), hand, t, w, get("status", int), get("periods_done", int),
                    get("fail_step", int), get("fail_t", float))


def _batch_kind(dps, scs, fw, laws) -> str:
    """The kind the lanes of a :func:`run_scenarios` batch share (ValueError when they do not,
    or when the kind needs a law and none is given)."""
    B = len(scs)
    if B == 0 or len(dps) != B:
        raise ValueError("run_scenarios: one DesignPlant per ScenarioConfig, at least one")
    kind = scs[0].kind
    if kind not in KINDS:
        raise ValueError(f"scenario kind must be one of {sorted(KINDS)}, got {kind!r}")
    for sc in scs:
        if (sc.kind, sc.Ts, sc.substeps, sc.x_limit) != (kind, scs[0].Ts, scs[0].substeps, scs[0].x_limit):
            raise ValueError("run_scenarios: the lanes of a batch share kind, Ts, substeps and x_limit")
    if fw is None and laws is None and kind != "ideal":
        raise ValueError(f"a {kind!r} scenario needs a built firmware or Python laws")
    if kind != "active" and any(dp.setup.rom.n_patches == 0 or not (sc.shunts or dp.shunts or kind == "shunt")
                                for dp, sc in zip(dps, scs)):
        raise ValueError(f"a {kind!r} scenario needs shunts: the design has none (an active-only design)")
    if kind == "shunt" and fw is not None and not fwbuild.laws(fw.manifest)[1]:
        raise ValueError("a 'shunt' scenario needs the firmware's shunt law: this firmware has none "
                         "(an active-only design)")
    return kind


def _bind_laws(ffi, lib, kind, dps, scs, fw, laws, cfgs, npch, keep):
    """(the B ``fq_law`` of a batch, the firmware glue states or None): the Python laws, or the
    firmware's controller / shunt per lane with its scheduling inputs (a scheduled firmware)."""
    B = len(scs)
    c_laws, g = ffi.new("fq_law[]", B), None
    if kind == "ideal":
        return c_laws, g
    if fw is None:
        for i, lw in enumerate(laws):
            if isinstance(lw, LQGLaw):
                c_laws[i] = lw.bind(ffi, lib, keep)[0]
                continue
            _schedule_python_law(lw, dps[i], scs[i])
            c_laws[i] = _python_law(ffi, lw, cfgs[i].n_in, npch, keep)[0]
        return c_laws, g
    g = ffi.new(("fqg_controller[]" if kind == "active" else "fqg_shunt[]"), B)
    keep.append(g)
    bind = lib.fqg_bind_controller if kind == "active" else lib.fqg_bind_shunt
    for i in range(B):
        bind(c_laws + i, g + i)
        if kind == "active":
            lib.fqg_schedule(g + i, *scheduling_reading(dps[i], scs[i]))
        else:
            lib.fqg_shunt_schedule(g + i, *scheduling_reading(dps[i], scs[i]))
    return c_laws, g


def run_scenarios(dps, fw: fwbuild.Firmware | None, scs, module=None, laws=None,
                  reuse_steps: int = REUSE_STEPS, pre_phase: PrePhase | None = None) -> list[CompiledResult]:
    """Run B scenarios together (:func:`run_scenario` per lane, the plants batched: one
    :class:`harness.cplant.CPlantBatch` per plant phase, B firmware states).

    ``dps``, ``scs``: per lane the :class:`harness.plant.setup.DesignPlant` (each its own,
    e.g. perturbed, reduced model) and :class:`ScenarioConfig`; the lanes share the kind, the law
    period and the substeps (one plant step). ``fw``: the firmware linked in (one state per
    lane), or ``None`` with ``laws`` (B Python laws) or the kind "ideal". A lane's results do not
    depend on the other lanes, on B or on the kernel level (see fq_batch.h).

    ``pre_phase`` (shunt kinds): the lanes' :func:`run_pre_phase` (its key must match; every
    lane alive at k_on): the run starts at the hand-over, its histories before k_on are the pre
    phase's, and its results equal a run without it bit for bit.
    """
    dps, scs = list(dps), list(scs)
    B = len(scs)
    kind = _batch_kind(dps, scs, fw, laws)
    mod = module or (loop_module(fw) if fw is not None else _ideal_module())
    ffi, lib = mod.ffi, mod.lib
    if pre_phase is not None:
        if kind == "active" or pre_phase.key != pre_phase_key(dps, scs) or np.any(pre_phase.status != 0):
            raise ValueError("run_scenarios: pre_phase is another batch's, has a failed lane, or the kind is active")
        refs = [(None, _refs(dp, sc)[1]) for dp, sc in zip(dps, scs)]
        pre = None
    else:
        refs = [_refs(dp, sc) for dp, sc in zip(dps, scs)]
        pre = CPlantBatch([r[0] for r in refs], x_limit=scs[0].x_limit, reuse_steps=reuse_steps, module=mod)
    post = None if kind == "active" else \
        CPlantBatch([r[1] for r in refs], x_limit=scs[0].x_limit, reuse_steps=reuse_steps, module=mod)
    keep: list = []
    cfgs = ffi.new("fq_loop_config[]", B)
    periods = [_periods(sc) for sc in scs]
    for i, (dp, sc) in enumerate(zip(dps, scs)):
        _config(ffi, dp, sc, periods[i][1], periods[i][0], keep, cfg=cfgs + i)
    npch, n = (pre if pre is not None else post).np, dps[0].setup.rom.n
    c_laws, g = _bind_laws(ffi, lib, kind, dps, scs, fw, laws, cfgs, npch, keep)
    stride = max(max(p[1] for p in periods), 1)
    t, w = np.zeros((B, stride)), np.zeros((B, stride))
    cmd = np.zeros((B, stride, npch))
    n_in_max = max(int(cfgs[i].n_in) for i in range(B))
    m_post = post.m if post is not None else pre.m
    work = np.zeros(B * (n_in_max + 4 * npch + 2 * m_post) + 2 * n + 3 * npch + 8)
    mask = np.zeros(4 * B, np.uint8)
    x0 = np.ascontiguousarray([r[0].initial_condition() for r in refs] if pre is not None else np.zeros((B, n)),
                              float)
    dptr = lambda a: ffi.cast("double *", ffi.from_buffer(a))
    io = ffi.new("fq_loop_batch_io *")
    io.t, io.w_over_h, io.command, io.stride, io.n_in_max = dptr(t), dptr(w), dptr(cmd), stride, n_in_max
    io.work, io.mask = dptr(work), ffi.cast("unsigned char *", ffi.from_buffer(mask))
    io.handover_out = ffi.NULL
    io.handover_in = ffi.NULL if pre_phase is None else dptr(np.ascontiguousarray(pre_phase.handover, float))
    res = ffi.new("fq_loop_result[]", B)
    import time
    w0 = time.perf_counter()
    lib.fq_loop_batch_run(pre._b if pre is not None else ffi.NULL, post._b if post is not None else ffi.NULL,
                          c_laws, cfgs, dptr(x0), io, res)
    wall = (time.perf_counter() - w0) / B
    if pre_phase is not None:                  # the histories before the hand-over: the pre phase's
        for i, (k_on, _) in enumerate(periods):
            t[i, :k_on], w[i, :k_on] = pre_phase.t[i, :k_on], pre_phase.w_over_h[i, :k_on]
    scheduled = kind == "active" and fw is not None and fw.manifest.get("schedule") is not None
    out = []
    for i, sc in enumerate(scs):
        r = res[i]
        done = int(r.periods_done)
        ti, wi, ci = t[i, :done].copy(), w[i, :done].copy(), cmd[i, :done].copy()
        state = "ok" if r.status == 0 else "divergent"
        if state == "ok":
            m = suppression_metrics(ti, wi, sc.t_on, float(r.max_command_ratio))
        else:
            m = dict.fromkeys(METRIC_KEYS, float("nan"))
        out.append(CompiledResult("active" if kind == "active" else "passive", ti, wi, ci, sc.t_on, m,
                                  wall - float(r.law_seconds), float(r.law_seconds), state=state,
                                  fail_step=int(r.fail_step), fail_t=float(r.fail_t),
                                  reason=STATUS.get(int(r.status), "") if r.status else "",
                                  schedule_status=(int(lib.fqg_schedule_status(g + i)) if scheduled else
                                                   schedule_status(laws[i]) if fw is None and kind == "active"
                                                   else None)))
    return out
