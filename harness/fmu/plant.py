"""The plant unit: the compiled reduced plant (``harness/plant/csrc/fq_plant.c``, unchanged) as an FMU.

The model handed to ``fq_plant_init`` (the ``fq_plant_model`` arrays of the reference plant
:class:`flutterquell.design.plant.ReducedPlant`, via :func:`harness.plant.cplant.model_arrays`) is
written into the wrapper as constant arrays (exact: ``repr`` of each double), for the three
configurations a master needs: ``voltage`` (drive 1, active control), ``short`` and
``current`` (drive 2, synthetic shunts: short-circuited until ``t_switch_s``, then driven by
the currents, as the SIL passive scenario). The plant is rebuilt from design.json
(:mod:`harness.plant.setup`), never re-designed.

Variables (names by :func:`harness.fmu.units.signal_names`): inputs ``V_command_<patch>`` [V] and
``I_command_<patch>`` [A]; parameters ``lambda`` and ``mu_over_mach`` (default the design point;
the wrapper rescales the stiffness and damping arrays, :func:`_aero_part`), ``dT`` [K] (the
design point the arrays were computed at: another value is refused with fmi2Error / fmi3Error), ``w0_over_h``
(initial mode-1 amplitude, default the SIL scenarios' 0.01), ``dt_s`` [s] (internal step,
default the firmware period), ``t_switch_s`` [s] (default the scenario's t_on) and the
Integer ``drive``; outputs the sensor readings by their design names, ``w_over_h`` at
(0.75 a, 0.5 b), ``V_``, ``Q_``, ``I_<patch>`` (I is NaN under drive 1: not modelled) and the
operating point ``schedule_lambda``, ``schedule_temperature_K`` with their validity flags (the
scheduled controller unit's inputs of the same names: :func:`_operating_point`).

FMI 2.0 and FMI 3.0 units share one C core (``templates/plant_core.c.j2``: the model, the
build, the internal steps, the checks of every value); ``fmi2_plant.c.j2`` / ``fmi3_plant.c.j2``
only map their API's calls onto it (FMI 3.0: ``Float64`` / ``Int32``, the ``time`` variable,
``fmi3SetInt32`` for ``drive``; the fixed internal step ``dt_s`` is the modelDescription's
``fixedInternalStepSize`` at its default).
"""
from __future__ import annotations

from importlib import resources
from pathlib import Path

import numpy as np
from flutterquell.design.plant import INITIAL_W_OVER_H
from flutterquell.harness.plant import setup as plant_setup
from flutterquell.harness.fmu.spec import FmuBlocked, UnitSpec, Variable, signal_names

CONFIGS = {"voltage": 1, "short": 0, "current": 3}   # fq_plant.h FQ_PLANT_* modes
BUILT_AT = ("lambda", "mu_over_mach", "dT")
W0_OVER_H = INITIAL_W_OVER_H
"""The SIL scenarios' initial amplitude (design.plant.INITIAL_W_OVER_H, ReducedPlant.initial_condition's default)."""


def _csrc() -> Path:
    return Path(str(resources.files("flutterquell.harness.plant").joinpath("csrc")))


def _c_array(name: str, a: np.ndarray) -> str:
    flat = np.ascontiguousarray(a, dtype=np.float64).ravel()
    if not np.all(np.isfinite(flat)):
        raise FmuBlocked(f"plant model array {name}: non-finite coefficients")
    body = ",\n".join("    " + ", ".join(repr(float(v)) for v in flat[i:i + 6]) for i in range(0, len(flat), 6))
    return f"static const double {name}[{len(flat)}] = {{\n{body}\n}};\n"


def _aero_part(make, lam0: float, mu0: float) -> np.ndarray | None:
    """``c1(lam0) - c1(0)``, the piston-theory stiffness in the model's linear term, if the
    arrays follow ``c1(lam) = c1(0) + lam / lam0 (c1(lam0) - c1(0))`` and
    ``C(lam, mu) = sqrt(lam mu / (lam0 mu0)) C(lam0, mu0)`` with every other array unchanged
    (checked at a third point to round-off); None if not (lambda, mu/M then stay fixed)."""
    a0, az, a1 = make(lam0, mu0), make(0.0, mu0), make(1.37 * lam0, 0.61 * mu0)
    aero = a0["c1"] - az["c1"]
    others = all(np.array_equal(a0[k], a1[k]) for k in a0 if k not in ("c1", "C"))
    tol = lambda ref: 1e-12 * max(float(np.max(np.abs(ref))), 1e-300)
    ok = (others and float(np.max(np.abs(az["C"]), initial=0.0)) == 0.0
          and float(np.max(np.abs(a1["c1"] - (a0["c1"] + 0.37 * aero)), initial=0.0)) <= tol(a0["c1"])
          and float(np.max(np.abs(a1["C"] - np.sqrt(1.37 * 0.61) * a0["C"]), initial=0.0)) <= tol(a0["C"]))
    return aero if ok else None


def _model_c(tag: str, ref, aero: np.ndarray | None) -> str:
    """C arrays, ``fq_model_<tag>(fq_plant_model *)`` and ``fq_model_<tag>_at`` (the model at
    lambda = rl lambda_0 and the damping scaled by rc) for one reference plant."""
    from flutterquell.design.newmark import THETA_REFRESH
    from flutterquell.harness.plant.cplant import model_arrays
    integ = ref.integrator
    arrays = model_arrays(ref)
    out, fields = [], []
    for k, v in arrays.items():
        if v.size:
            out.append(_c_array(f"fq_{tag}_{k}", v))
            fields.append(f"    m->{k} = fq_{tag}_{k};")
        else:
            fields.append(f"    m->{k} = NULL;")
    out.append(f"""static void fq_model_{tag}(fq_plant_model *m)
{{
    memset(m, 0, sizeof *m);
    m->mode = {CONFIGS[tag]};
    m->n = {ref.rom.n};
    m->n_patches = {ref.rom.n_patches};
    m->n_sensors = {len(ref.rows)};
    m->dt = {float(integ.dt)!r};
    m->beta = {float(integ.beta)!r};
    m->gamma = {float(integ.gamma)!r};
    m->rtol = {float(integ.rtol)!r};
    m->theta_refresh = {float(THETA_REFRESH)!r};
    m->max_iter = {int(integ.max_iter)};
    m->x_limit = 0.0;
{chr(10).join(fields)}
}}
""")
    n1, nC = arrays["c1"].size, arrays["C"].size
    if aero is not None:
        out.append(_c_array(f"fq_{tag}_c1_aero", aero))
    scale = (f"""    if (rl != 1.0) {{
        for (i = 0; i < {n1}u; i++) {{
            c1[i] = fq_{tag}_c1[i] + (rl - 1.0) * fq_{tag}_c1_aero[i];
        }}
        m->c1 = c1;
    }}
    if (rc != 1.0) {{
        for (i = 0; i < {nC}u; i++) {{
            C[i] = rc * fq_{tag}_C[i];
        }}
        m->C = C;
    }}
""" if aero is not None else "    (void)rl; (void)rc; (void)c1; (void)C; (void)i;\n")
    out.append(f"""static void fq_model_{tag}_at(fq_plant_model *m, double rl, double rc, double *c1, double *C)
{{
    size_t i;
    fq_model_{tag}(m);
{scale}}}
""")
    return "\n".join(out)


def _sensor_fields(sensors) -> list[str]:
    """The C expression of each sensor reading (rows: response point first, then the points)."""
    exprs = []
    for k, s in enumerate(sensors):
        if s.kind == "patch" or s.x is None:
            raise FmuBlocked(f"design.json active.observer.sensors: sensor {s.name!r} ({s.kind}) is not a "
                             "point sensor; the plant unit outputs displacement, velocity and acceleration only")
        arr = {"displacement": "w", "velocity": "wd", "acceleration": "wdd"}[s.kind]
        exprs.append(f"p->out.{arr}[{1 + k}]")
    return exprs


def _variables(design: dict, dp, names: dict) -> tuple[list[Variable], list[Variable]]:
    """(all variables in value-reference order, the Real parameters)."""
    case, rom = dp.case, dp.setup.rom
    patches = [p["name"] for p in design["patches"]]
    v: list[Variable] = []
    for nm, p in zip(names["V_command"], patches):
        v.append(Variable(nm, len(v), "input", "Real", "V", f"voltage applied to patch {p} (drive 1)", "",
                          variability="continuous", start=0.0))
    for p in patches:
        v.append(Variable(f"I_command_{p}", len(v), "input", "Real", "A",
                          f"current driven into patch {p} (drive 2, after t_switch_s)", "",
                          variability="continuous", start=0.0))
    pars = [("lambda", None, float(case.flow.lambda_), "nondimensional dynamic pressure (design point)"),
            ("mu_over_mach", None, float(case.flow.mu_over_mach), "mass ratio over Mach number (design point)"),
            ("dT", "K", float(dp.setup.dT), "temperature amplitude of the case's field (design point)"),
            ("w0_over_h", None, W0_OVER_H, "initial mode-1 amplitude, peak |w| / h, at rest"),
            ("dt_s", "s", float(dp.Ts), "internal Newmark step (communication steps are multiples)"),
            ("t_switch_s", "s", float(dp.t_on), "drive 2: short-circuited until this time, then current-driven")]
    par_vars = []
    for nm, unit, start, desc in pars:
        var = Variable(nm, len(v), "parameter", "Real", unit, desc, nm, variability="fixed", start=start)
        v.append(var)
        par_vars.append(var)
    for nm, s, expr in zip(names["sensors"], dp.sensors, _sensor_fields(dp.sensors)):
        unit = {"displacement": "m", "velocity": "m/s", "acceleration": "m/s2"}[s.kind]
        v.append(Variable(nm, len(v), "output", "Real", unit, f"{s.kind} at x = {s.x:g} m, y = {s.y:g} m", expr,
                          initial="calculated"))
    v.append(Variable("w_over_h", len(v), "output", "Real", None,
                      f"w / h at (0.75 a, 0.5 b) = ({0.75 * rom.a:g} m, {0.5 * rom.b_width:g} m)",
                      f"p->out.w[0] / {float(rom.h)!r}", initial="calculated"))
    for j, p in enumerate(patches):
        for sym, unit, what in (("V", "V", "voltage across"), ("Q", "C", "charge of"), ("I", "A", "current into")):
            v.append(Variable(f"{sym}_{p}", len(v), "output", "Real", unit, f"{what} patch {p}",
                              f"p->out.{sym}[{j}]", initial="calculated"))
    return v, par_vars


def _operating_point(vr0: int, names: dict) -> list[Variable]:
    """The plant's operating point as outputs named as a scheduled controller's scheduling inputs
    (:data:`harness.fmu.spec.SCHEDULE_INPUTS`): the ``lambda`` and ``dT`` parameters it runs at,
    flagged valid (1), so a master couples plant and controller by name (variability as the
    controller's inputs; constant over a run: the parameters are fixed)."""
    n_lam, n_flag, n_t, n_tflag = names["schedule"]
    rows = [(n_lam, None, "continuous", "u->par[FQ_PAR_LAMBDA]",
             "operating point: the lambda the plant runs at (parameter lambda), for a scheduled controller"),
            (n_flag, None, "discrete", "1.0", f"validity of {n_lam}: 1 (the plant's own parameter)"),
            (n_t, "K", "continuous", "u->par[FQ_PAR_DT]",
             "operating point: the temperature amplitude the plant runs at (parameter dT), for a scheduled controller"),
            (n_tflag, None, "discrete", "1.0", f"validity of {n_t}: 1 (the plant's own parameter)")]
    return [Variable(nm, vr0 + k, "output", "Real", unit, desc, expr, variability=var, initial="calculated")
            for k, (nm, unit, var, expr, desc) in enumerate(rows)]


def plant_spec(design: dict, man: dict) -> UnitSpec:
    """The plant unit of a design (its model at the design point, three configurations)."""
    from flutterquell.design.plant import ReducedPlant
    csrc = _csrc()
    if not (csrc / "fq_plant.h").is_file():
        raise FmuBlocked(f"{csrc}: no fq_plant.h (the compiled plant is not installed)")
    dp = plant_setup.load(design)
    rom, case = dp.setup.rom, dp.case
    if rom.n_patches == 0:
        raise FmuBlocked("design.json patches: the plant unit needs at least one patch")
    names = signal_names(design)
    variables, par_vars = _variables(design, dp, names)
    pts = [(0.75 * rom.a, 0.5 * rom.b_width)] + [(s.x, s.y) for s in dp.sensors]
    arrays, tunable, sizes = [], True, [1]
    for tag in CONFIGS:
        def make(lam, mu, tag=tag):
            from flutterquell.harness.plant.cplant import model_arrays
            return model_arrays(ReducedPlant(rom, lam, mu, dT=dp.setup.dT, dt=dp.Ts, electrical=tag, sensors=pts))
        ref = ReducedPlant(rom, case.flow.lambda_, case.flow.mu_over_mach, dT=dp.setup.dT, dt=dp.Ts,
                           electrical=tag, sensors=pts)
        aero = _aero_part(make, float(case.flow.lambda_), float(case.flow.mu_over_mach))
        tunable = tunable and aero is not None
        arrays.append((tag, ref, aero))
        sizes += [ref.integrator.C.size, (ref._m * ref._N)]
    arrays = [_model_c(tag, ref, aero if tunable else None) for tag, ref, aero in arrays]
    P = man["prefix"]
    variables += _operating_point(len(variables), names)      # the outputs stay contiguous
    drive = Variable("drive", len(variables), "parameter", "Integer", None,
                     "1: patches driven by V_command_* (active); 2: short-circuited until t_switch_s, then "
                     "driven by I_command_* (synthetic shunts)", "", variability="fixed", start=1)
    variables.append(drive)
    ctx = {"model_arrays": "\n".join(arrays), "real_parameters": par_vars,
           "built_at": ("dT",) if tunable else BUILT_AT, "scaled_size": max(sizes),
           "n_patches": rom.n_patches, "n_in": 2 * rom.n_patches, "n_modes": rom.n,
           "x0_per_w_over_h": repr(float(rom.h / rom.w_peak[0])), "drive_start": 1, "drive_vr": drive.vr,
           "lam_repr": repr(float(case.flow.lambda_)), "mu_repr": repr(float(case.flow.mu_over_mach)),
           "dT_repr": repr(float(dp.setup.dT)), "model_source": "constant arrays below",
           "step": "fq_plant_step", "init": "fq_plant_init", "state_t": "fq_plant", "inputs_t": "", "outputs_t": ""}
    return UnitSpec("plant", f"{P}_plant", f"{design['case']['name']}: nonlinear reduced panel plant "
                    "(von Karman plate, piston theory, thermal load, piezoelectric patches)", float(dp.Ts),
                    variables, "fq_plant.h", "fq_plant.c", ctx,
                    {"fq_plant.c": csrc / "fq_plant.c", "fq_plant.h": csrc / "fq_plant.h"},
                    wrapper="plant", feedthrough=False)
