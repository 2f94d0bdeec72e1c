"""One Monte-Carlo sample: draw its parameters from its own seed, project the perturbed plant on
the design's nominal basis, run the fixed firmware's scenarios and judge them.

The seed of sample ``id`` of a campaign with seed ``S`` is ``SeedSequence(S, spawn_key=(id,))``
(the ``id``-th child of ``SeedSequence(S)``): a sample's draws do not depend on which worker
runs it, in which order, or how many samples there are.
"""
from __future__ import annotations

import copy
import os
import time

import numpy as np
from flutterquell.design import parametric, suppression
from flutterquell.design.case import case_from_dict
from flutterquell.design.materials import LIBRARY, Ply
from flutterquell.design.modal import add_sensor_rows

from .. import cluster, do_no_harm, engine, loop, noise_floor, operating_point, schedule_inputs

PASSIVE_WINDOW = suppression.PASSIVE_WINDOW   # the one window rule (design/suppression.py)


def seed_sequence(seed: int, sample_id: int) -> np.random.SeedSequence:
    """The independent random stream of sample ``sample_id`` of a campaign seeded ``seed``
    (the same whatever the worker count)."""
    return np.random.SeedSequence(int(seed), spawn_key=(int(sample_id),))


def operating_box(nominal, spec: dict) -> tuple[list, list]:
    """The [lo, hi] boxes of lambda and T (spec, else around the design point)."""
    op = spec["operating"]
    lam = op["lambda"] or [0.9 * nominal.lam, 1.1 * nominal.lam]
    T = op["temperature"] or ([0.9 * nominal.T_case, 1.1 * nominal.T_case] if nominal.T_case > 0
                              else [0.0, 0.1 * nominal.T_buckling])
    return [float(x) for x in lam], [float(x) for x in T]


def draw(nominal, spec: dict, seed: int, sample_id: int) -> dict:
    """The drawn parameters of one sample (fixed order of draws: never reorder)."""
    rng = np.random.default_rng(seed_sequence(seed, sample_id))
    st, el, se = spec["structure"], spec["electrical"], spec["sensors"]
    u = lambda tol, n=None: 1.0 + tol * rng.uniform(-1.0, 1.0, n)
    n_ply = len(nominal.design_case["laminate"]["angles_deg"])
    # every patch has a capacitance, a shunt only where the design has one (none when active-only);
    # a design with shunts has one per patch, so both counts and the stream of draws are the same
    n_c, n_p, n_s = nominal.setup.rom.n_patches, len(nominal.shunts), len(nominal.sensors)
    lam_box, T_box = operating_box(nominal, spec)
    sc = suppression.scenario(nominal.setup, nominal.Ts)
    window = (sc.t_end - sc.t_on) * spec["run"]["time_scale"]
    p = {"E_scale": float(u(st["E"])), "rho_scale": float(u(st["rho"])),
         "ply_angle_offset_deg": (st["ply_angle_deg"] * rng.uniform(-1, 1, n_ply)).tolist(),
         "capacitance_scale": u(el["capacitance"], n_c).tolist(),
         "R_scale": u(el["R"], n_p).tolist(), "L_scale": u(el["L"], n_p).tolist(),
         "noise_scale": float(rng.uniform(*se["noise_scale"])),
         "extra_delay_samples": int(rng.uniform() < se["delay_probability"])}
    drop = rng.uniform() < se["dropout_probability"] and n_s > 0      # a passive-only design has no sensor
    sensor, start, dur = int(rng.integers(max(n_s, 1))), float(rng.uniform(0.0, window)), \
        float(rng.uniform(0.0, se["dropout_max_fraction"] * window))
    p.update({"dropout_sensor": sensor if drop else None, "dropout_start_s": start if drop else None,
              "dropout_duration_s": dur if drop else None,
              "lambda": float(rng.uniform(*lam_box)), "temperature": float(rng.uniform(*T_box)),
              "noise_seed": int(rng.integers(2 ** 31 - 1))})
    p.update(schedule_inputs.draw(rng, _scheduling(spec)))    # after every earlier draw
    return p


def _scheduling(spec: dict) -> dict:
    """A resolved spec with its ``scheduling`` section (a spec stored before the section: none)."""
    if "scheduling" in spec:
        return spec
    return {**spec, "scheduling": {"lambda_bias": 0.0, "temperature_bias_K": 0.0, "invalid_probability": 0.0}}


def perturbed_case(case: dict, p: dict) -> dict:
    """The case dict with the host laminate's moduli, density and ply angles perturbed."""
    d = copy.deepcopy(case)
    lam = d["laminate"]
    name = lam["material"]
    table = dict(d.get("materials", {}).get(name) or _library_table(name))
    for k in ("E", "E1", "E2", "G12"):
        if k in table:
            table[k] = float(table[k]) * p["E_scale"]
    table["rho"] = float(table["rho"]) * p["rho_scale"]
    new = f"{name}-sample"
    d.setdefault("materials", {})[new] = table
    lam["material"] = new
    lam["angles_deg"] = [float(a) + o for a, o in zip(lam["angles_deg"], p["ply_angle_offset_deg"], strict=True)]
    return d


def _library_table(name: str) -> dict:
    m = LIBRARY[name]
    if not isinstance(m, Ply):
        raise TypeError(f"laminate.material: {name!r} is not a ply material")
    if m.isotropic:
        return {"E": m.E1, "nu": m.nu12, "rho": m.rho, "alpha": m.alpha1}
    return {"E1": m.E1, "E2": m.E2, "G12": m.G12, "nu12": m.nu12, "rho": m.rho, "alpha1": m.alpha1,
            "alpha2": m.alpha2}


def plant_of(nominal, p: dict, plant: str = "parametric"):
    """The perturbed reduced setup at the sample's flight condition (capacitance drift applied):
    the perturbed structure on the design's nominal mode shapes (Galerkin; the basis is tracked
    by shape, never looked up by label or order again).

    ``plant = "parametric"`` (the default): the nominal panel's parametric reduced model
    (:mod:`flutterquell.design.parametric`, built once per process), no FE assembly and no
    reduction per sample; ``"rebuild"`` (the check mode, spec ``structure.plant``): the
    perturbed FE model assembled and reduced on the nominal shapes."""
    d = perturbed_case(nominal.design_case, p)
    if plant == "rebuild":
        setup = operating_point.projected_setup(d, nominal.setup.rom.phi)
        add_sensor_rows(setup.rom, setup.model, [(s.x, s.y) for s in nominal.sensors if s.x is not None])
    elif plant == "parametric":
        setup = parametric_plant(nominal).setup_of(operating_point._thermal_case(case_from_dict(d)))
    else:
        raise ValueError(f"structure.plant: {plant!r} is not 'parametric' or 'rebuild'")
    rom = setup.rom
    rom.Cp = rom.Cp * np.asarray(p["capacitance_scale"])
    return operating_point.setup_at(setup, p["lambda"], p["temperature"])


_PARAMETRIC: dict = {}


def parametric_plant(nominal) -> parametric.ParametricPlant:
    """The parametric reduced model of ``nominal``'s panel (built on first use in a process)."""
    hit = _PARAMETRIC.get(id(nominal))
    if hit is None or hit[0] is not nominal:
        hit = _PARAMETRIC[id(nominal)] = (nominal, parametric.ParametricPlant(nominal.setup))
    return hit[1]


def _runs(nominal, setup, p: dict, spec: dict) -> dict:
    """Per scenario of the spec: (mode, run) of one sample (the run dict of
    :func:`harness.engine.run_outcomes`)."""
    run = spec["run"]
    sc = suppression.scenario(setup, nominal.Ts)
    t_on, t_end = sc.t_on * run["time_scale"], sc.t_end * run["time_scale"]
    out = {}
    for name in run["scenarios"]:
        if name == "active":
            path = loop.SensorPath(noise=sensor_sigma(nominal, p), delay=p["extra_delay_samples"], seed=p["noise_seed"])
            k0, k1 = _dropout_steps(nominal, p)
            out[name] = ("active", {"setup": setup, "Ts": nominal.Ts, "t_on": t_on, "t_end": t_end, "path": path,
                                    "dropout": (p["dropout_sensor"], k0, k1),
                                    "schedule": schedule_inputs.reading(p["lambda"], p["temperature"], p)})
        else:
            t_p = t_on + PASSIVE_WINDOW * (t_end - t_on)
            if name == "passive":
                out[name] = ("passive", {"setup": setup, "Ts": nominal.Tsh, "t_on": t_on, "t_end": t_p})
            else:
                ideal = [(R * a, L * b) for (R, L), a, b in zip(nominal.shunts, p["R_scale"], p["L_scale"],
                                                                strict=True)]
                out[name] = ("passive-rl", {"setup": setup, "Ts": nominal.Tsh, "t_on": t_on, "t_end": t_p,
                                            "ideal": ideal})
    return out


RULES = ("decay", "noise-floor", "residual", "growing", "divergent")
"""Which rule decided a scenario's verdict (``rule`` of its metrics): ``decay`` the response decays
(pass); ``noise-floor`` its amplitude is within reach of the noise floor its sensor noise sustains
in the stable linear loop (pass, whatever a trend fitted on it says; :mod:`harness.noise_floor`);
``residual`` a steady oscillation, pass within ``pass_fraction`` of the uncontrolled amplitude;
``growing`` an oscillation that grows (fail); ``divergent`` (fail)."""


def sensor_sigma(nominal, p: dict) -> np.ndarray:
    """The white noise (standard deviation per sensor, sensor units) of a sample's active readings."""
    return np.array([s.sigma for s in nominal.sensors]) * p["noise_scale"]


def active_floor(nominal, setup, p: dict, window: tuple | None = None):
    """The noise floor (:class:`harness.noise_floor.Floor`) of a sample's active loop: its
    perturbed plant linearised at its (lambda, T), the law the firmware runs at the scheduling
    inputs it reads (:func:`harness.do_no_harm.law_at`), its extra delay, its sensor noise; None
    when that loop is unstable or has no static equilibrium (judged as without a floor).
    ``window``: the judged window, law steps after the switch-on ``[k0, k1)``; where the
    sample's dropout overlaps it, the loop with that reading zeroed is judged too, and the
    larger floor of the two is the floor (None if the dropout loop is unstable)."""
    sig = sensor_sigma(nominal, p)
    if not np.any(sig > 0):
        return None
    law = do_no_harm.law_at(nominal.design, *schedule_inputs.reading(p["lambda"], p["temperature"], p))
    loops = [None]
    if p.get("dropout_sensor") is not None and window is not None:
        d0, d1 = _dropout_steps(nominal, p)
        if d0 < window[1] and d1 > window[0]:
            loops.append(int(p["dropout_sensor"]))
    floors = []
    for dropped in loops:
        try:
            Phi, G, h = noise_floor.noisy_loop(setup, nominal.sensors, law, nominal.Ts, p["extra_delay_samples"],
                                               dropped)
        except noise_floor.statespace.EquilibriumError:
            return None
        fl = noise_floor.floor(Phi, G, h, sig)
        if fl is None:
            return None
        floors.append(fl)
    return max(floors, key=lambda f: f.sigma)


def _dropout_steps(nominal, p: dict) -> tuple[int, int]:
    """The law steps after the switch-on ``[k0, k1)`` during which the sample's dropout zeroes its reading."""
    k0 = round((p["dropout_start_s"] or 0.0) / nominal.Ts)
    return k0, k0 + round((p["dropout_duration_s"] or 0.0) / nominal.Ts)


def judged_window(r) -> tuple[int, int]:
    """The amplitude's window of a run (:func:`harness.noise_floor.window_samples`) as law steps
    after the switch-on ``[k0, k1)``."""
    k1 = int(np.count_nonzero(r.t >= r.t_on - 1e-12))
    return k1 - noise_floor.window_samples(r.t, r.metrics["lco_frequency_hz"]), k1


def _judged(o: dict, r, run: dict, fl=None) -> dict:
    """A scenario's outcome with its verdict and the rule that decided it (:data:`RULES`): pass
    when decayed, or within the noise floor's reach (``fl``: the loop's
    :class:`harness.noise_floor.Floor`, None without noise or when the linear loop is unstable),
    or a non-growing limit cycle within ``pass_fraction`` of the uncontrolled amplitude."""
    ref = None if r is None else float(r.metrics["uncontrolled_amplitude_w_over_h"])
    amp = o["amplitude_w_over_h"]
    sigma = limit = factor = None
    if fl is not None and r is not None:
        factor = noise_floor.threshold(fl.rho, noise_floor.window_samples(r.t, r.metrics["lco_frequency_hz"]))
        sigma, limit = fl.sigma, factor * fl.sigma
    if o["state"] == "decay":
        rule, passed = "decay", True
    elif o["state"] == "divergent" or amp is None:
        rule, passed = "divergent", False
    elif limit is not None and amp <= limit:
        rule, passed = "noise-floor", True
    elif o.get("growing"):
        rule, passed = "growing", False
    else:
        rule, passed = "residual", ref is not None and amp <= run["pass_fraction"] * ref
    residual = None if amp is None or not ref else amp / ref
    return {**o, "uncontrolled_amplitude_w_over_h": ref, "residual_ratio": residual,
            "noise_floor_w_over_h": sigma, "noise_floor_factor": factor, "noise_floor_threshold_w_over_h": limit,
            "rule": rule, "passed": bool(passed)}


SHARE_PRE_PHASE_ENV = "FLUTTERQUELL_SHARE_PRE_PHASE"


def share_pre_phase() -> bool:
    """Whether a sample's "passive" and "passive-rl" runs share their uncontrolled phase before
    switch-on (default yes: the same bits either way, :func:`harness.engine.run_outcomes`);
    ``$FLUTTERQUELL_SHARE_PRE_PHASE=0`` runs it per scenario (benchmarks/campaign_speed.py's
    baseline)."""
    return os.environ.get(SHARE_PRE_PHASE_ENV, "1") != "0"


def run_scenarios(nominal, fw, setup, p: dict, spec: dict, keep=False, loop_engine=engine.DEFAULT_ENGINE) -> dict:
    """Each scenario's outcome and verdict ({name: {...}}); ``keep``: also the LoopResults
    (``fw``: the built firmware; ``loop_engine``: "c" compiled loop, "python" numpy loop)."""
    return run_scenarios_batch(nominal, fw, [setup], [p], spec, keep, loop_engine)[0]


def run_scenarios_batch(nominal, fw, setups: list, ps: list, spec: dict, keep=False,
                        loop_engine=engine.DEFAULT_ENGINE) -> list:
    """:func:`run_scenarios` of several samples, each scenario of all of them in one batch
    (:func:`harness.engine.run_outcomes`: B firmware states and B perturbed plants stepped
    together). A sample's numbers do not depend on the batch (see harness/plant/csrc/fq_batch.h)."""
    runs = [_runs(nominal, s, p, spec) for s, p in zip(setups, ps)]
    outs: list = [({}, {}) for _ in runs]
    shared: dict | None = {} if share_pre_phase() else None    # the shunt scenarios' common pre phase, once
    for name in spec["run"]["scenarios"]:
        mode = runs[0][name][0]
        got = engine.run_outcomes(mode, [r[name][1] for r in runs], firmware=fw, sensors=nominal.sensors,
                                  engine=loop_engine, shared=shared)
        floors = [active_floor(nominal, s, p, judged_window(r)) if mode == "active" and r is not None
                  else None for s, p, (_, r) in zip(setups, ps, got)]
        for (metrics, results), (o, r), fl in zip(outs, got, floors):
            metrics[name] = _judged(o, r, spec["run"], fl)
            results[name] = r
    return outs if keep else [m for m, _ in outs]


@cluster.pinned
def run_samples(payload: dict, spec: dict, seed: int, sample_ids, keep: bool = False,
                loop_engine: str = engine.DEFAULT_ENGINE) -> list:
    """The rows of several samples (one Dask task): each sample's plant, then every scenario of
    all of them batched; the rows equal :func:`run_sample`'s one by one (``wall_s``: the group's
    time shared equally)."""
    t0 = time.perf_counter()
    nominal, fw = cluster.materialise(payload)
    ids = [int(i) for i in sample_ids]
    ps = [draw(nominal, spec, seed, i) for i in ids]
    setups, errors = [], {}
    for i, p in zip(ids, ps):
        try:
            setups.append(plant_of(nominal, p, spec["structure"].get("plant", "parametric")))
        except (ValueError, RuntimeError) as e:            # a perturbed structure the model rejects
            setups.append(None)
            errors[i] = f"{type(e).__name__}: {e}"
    ok = [k for k, s in enumerate(setups) if s is not None]
    got = {}
    if ok:
        try:
            res = run_scenarios_batch(nominal, fw, [setups[k] for k in ok], [ps[k] for k in ok], spec, True,
                                      loop_engine)
            got = dict(zip(ok, res))
        except (ValueError, RuntimeError):                 # fall back to one by one: whose run failed
            for k in ok:
                try:
                    got[k] = run_scenarios_batch(nominal, fw, [setups[k]], [ps[k]], spec, True, loop_engine)[0]
                except (ValueError, RuntimeError) as e:
                    errors[ids[k]] = f"{type(e).__name__}: {e}"
    wall = (time.perf_counter() - t0) / len(ids)
    rows = []
    for k, (i, p) in enumerate(zip(ids, ps)):
        metrics, results = got.get(k, ({}, {}))
        error = errors.get(i)
        if error is not None:
            metrics, results = {}, {}
        row = {"id": i, "seed": {"campaign": int(seed), "spawn_key": [i]},
               "parameters": p, "metrics": metrics, "error": error,
               "verdicts": {n: m["passed"] for n, m in metrics.items()},
               "passed": None if error is not None else all(m["passed"] for m in metrics.values()),
               "score": None if error is not None else score(metrics),
               "wall_s": wall, "worker": cluster.worker_name()}
        rows.append((row, results) if keep else row)
    return rows


def run_sample(payload: dict, spec: dict, seed: int, sample_id: int, keep: bool = False,
               loop_engine: str = engine.DEFAULT_ENGINE):
    """One sample's row (a Dask task): id, seed, parameters, metrics, verdicts, passed, score,
    error, wall_s, worker. A sample whose plant or run raised keeps the message in ``error``
    with ``passed`` and ``score`` None (unevaluated, counted apart from the failures)."""
    return run_samples(payload, spec, seed, [sample_id], keep, loop_engine)[0]


def score(metrics: dict) -> float:
    """The sample's worst residual ratio (controlled / uncontrolled oscillation) over the
    scenarios that did not decay (a decayed one, or one decayed to its noise floor, counts 0: the
    ratio means nothing when the uncontrolled panel itself is below its boundary or the residual is
    the sensor noise's); divergence counts 1e9. A sample that
    could not be evaluated has no score (``None``, see :func:`run_sample`): it is not a
    failure of the firmware."""
    vals = [0.0]
    for m in metrics.values():
        if m["state"] == "divergent":
            vals.append(1e9)
        elif m["state"] == "lco" and m.get("rule") != "noise-floor" and m["residual_ratio"] is not None:
            vals.append(m["residual_ratio"])
    return float(max(vals))
