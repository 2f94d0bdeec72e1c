"""Design a case end to end: reduced plant -> active and passive suppression -> checks.

:func:`design_case` returns the ``design.json`` content (see :mod:`design.design_file`)
and the verification time histories; it raises :class:`~design.lqr.DesignError` (or a
case/reduction error) with one clear reason when a design cannot work.
"""
from __future__ import annotations

from importlib import resources
from pathlib import Path

import numpy as np

from . import design_file, effort, linear, reduced_order, schedule, shunt as shunt_mod, simulate, suppression
from .case_sections import active_schedule, section
from .lqr import DesignError, NoPassiveDampingError
from .validation import CaseError


def case_text(case) -> str:
    """The TOML text of a case (file or built-in), embedded in design.json."""
    src = Path(case.source)
    if src.is_file():
        return src.read_text(encoding="utf-8")
    res = resources.files(__package__).joinpath(f"cases/{case.name}.toml")
    if res.is_file():
        return res.read_text(encoding="utf-8")
    raise DesignError(f"cannot find the text of case {case.name!r} to embed in design.json")


PAPER_SHUNTS = {
    "paper-single": [{"label": "paper (L = 25 H, R = 2.8 kOhm)", "R_ohm": [2800.0], "L_henry": [25.0]}],
    "paper-dual": [
        {"label": "paper, R1, R2 in Ohm", "R_ohm": [1653.0, 787.0], "L_henry": [27.49, 4.93]},
        {"label": "paper, R1, R2 in kOhm (as the OCR prints)", "R_ohm": [1653.0e3, 787.0e3],
         "L_henry": [27.49, 4.93]},
    ],
}
"""The paper's own shunt values (Moon & Kim 2001; R1, R2 of the dual shunts are printed "kOhm")."""


def paper_shunts(case_name: str, n_patches: int) -> list:
    """The paper's shunt sets that fit a case (by name, with as many shunts as patches)."""
    return [p for p in PAPER_SHUNTS.get(case_name, []) if len(p["R_ohm"]) == n_patches]


def _span(values, pad: float, points: int) -> np.ndarray:
    """Log-spaced points from min(values)/pad to max(values)*pad."""
    return np.geomspace(min(values) / pad, max(values) * pad, points)


def _sweeps(passive: suppression.PassiveDesign, paper: list, points: int = 81) -> dict:
    """The data of the paper's Figs. 5-7: eigenvalues versus L (fixed R), R (fixed L), L (optimal R).

    The ranges span both our optimum and the paper's values of the swept (first) shunt;
    ``marks`` gives both points (and the exact-component optimum) for the plots.
    """
    sm, tu = passive.model, passive.tuning
    band = tu.band_rad_s
    j = 0                                        # sweep the first shunt, the others at their optimum
    R0, L0 = tu.R.copy(), tu.L.copy()
    Ls = _span([L0[j]] + [p["L_henry"][j] for p in paper], 10 ** 0.5, points)
    Rs = _span([R0[j]] + [p["R_ohm"][j] for p in paper], 10 ** 1.5, points)

    def path(vary, values, fixed_R, fixed_L):
        R = np.tile(fixed_R, (len(values), 1)); L = np.tile(fixed_L, (len(values), 1))
        (L if vary == "L" else R)[:, j] = values
        F, Z = shunt_mod.sweep(sm, R, L, band)
        return {"R_ohm": R[:, j], "L_henry": L[:, j], "frequency_hz": F, "damping_ratio": Z}

    R_guess = R0.copy(); R_guess[j] = tu.guess_R[j]
    marks = {"ours": {"label": "ours (worst case over the tolerance box)", "R_ohm": float(R0[j]),
                      "L_henry": float(L0[j])},
             "paper": [{"label": p["label"], "R_ohm": p["R_ohm"][j], "L_henry": p["L_henry"][j]} for p in paper]}
    if tu.nominal_R is not None:
        marks["nominal_optimum"] = {"label": "optimum for exact components", "R_ohm": float(tu.nominal_R[j]),
                                    "L_henry": float(tu.nominal_L[j])}
    return {"patch": passive.patch_names[j],
            "L_at_fixed_R": path("L", Ls, R_guess, L0),
            "R_at_optimal_L": path("R", Rs, R0, L0),
            "L_at_optimal_R": path("L", Ls, R0, L0),
            "marks": marks}


def paper_shunt_check(setup, passive: suppression.PassiveDesign, paper: list, sc=None) -> list:
    """The paper's shunt values in our model: smallest damping in the flutter band (exact and
    worst over the tolerance box) and, given a scenario ``sc``, the ideal-circuit nonlinear run."""
    sm, tu = passive.model, passive.tuning
    out = []
    for p in paper:
        R, L = np.array(p["R_ohm"]), np.array(p["L_henry"])
        row = {"label": p["label"], "R_ohm": R, "L_henry": L,
               "zeta_min": shunt_mod.objective(sm, R, L, tu.band_rad_s),
               "zeta_short_circuit": tu.zeta_short}
        if tu.tolerance is not None:
            row["zeta_min_worst"] = shunt_mod.worst_case(sm, R, L, tu.band_rad_s, tu.tolerance)[0]
        if sc is not None:
            trial = suppression.PassiveDesign(tu, passive.targets, passive.patch_names, passive.tuned_at, sm)
            trial.tuning = shunt_mod.replace(tu, R=R, L=L)
            r = suppression.verify_passive(setup, trial, sc)
            row["nonlinear_ideal_circuit"] = {k: r.metrics[k] for k in (
                "reduction_percent", "amplitude_reduction_percent", "uncontrolled_amplitude_w_over_h",
                "controlled_amplitude_w_over_h")}
        out.append(row)
    return out


def _tolerance_json(tu) -> dict | None:
    """The tolerance box of a tuning in percent (``{"R_percent", "L_percent", "Cp_percent"}``)."""
    t = tu.tolerance
    return None if t is None else {"R_percent": 100 * t.R, "L_percent": 100 * t.L, "Cp_percent": 100 * t.Cp}


def _lqr_sweep(setup, active, plant_factory=None) -> dict:
    """design.json ``lqr_sweep``: the rows of :func:`design.effort.sweep` and the weight used.

    ``default.source`` is "case" when ``[control] r`` is set (kept), else "sweep" (the rule
    of :func:`design.effort.choose_weight`).
    """
    sc = suppression.scenario(setup, active.Ts)
    rows = effort.sweep(setup, active, sc, **({"plant_factory": plant_factory} if plant_factory else {}))
    ctl = setup.case.extra.get("control", {}) if getattr(setup.case, "extra", None) else {}
    if "r" in ctl:
        chosen = {"r": float(ctl["r"]), "rule": "[control] r of the case", "met": None, "source": "case"}
    else:
        chosen = {**effort.choose_weight(rows), "source": "sweep"}
    return {"rows": rows, "default": chosen, "peak_limit": effort.PEAK_LIMIT,
            "q_weight": active.lqr.weights.q_weight, "t_on_s": sc.t_on, "t_end_s": sc.t_end}


def _patch_rows(model, rom) -> list:
    """design.json ``patches``: each patch's elements (ix, iy), area, thickness, C_p, C_s, V_max."""
    rows = []
    for p, Cs in zip(model.patches, np.diag(rom.Cs)):
        ij = model.mesh.element_ij()[p.elements]
        rows.append({"name": p.name, "elements": ij.tolist(), "area_m2": p.area, "thickness_m": p.thickness,
                     "Cp_farad": p.Cp, "Cs_farad": float(Cs), "V_max": p.V_max})
    return rows


def _shunt_rows(model, rom, passive) -> list:
    """design.json ``shunts``: one series R-L circuit per patch with its tuning record."""
    tu = passive.tuning
    rows = []
    for j, (R, L) in enumerate(passive.shunts):
        Cs = float(rom.Cs[j, j])
        rows.append({"patch": rom.patch_names[j], "mode": passive.targets[j], "R_ohm": R, "L_henry": L,
                     "Cp_farad": float(rom.Cp[j]), "Cs_farad": Cs, "area_m2": model.patches[j].area,
                     "electrical_frequency_hz": 1.0 / (2 * np.pi * np.sqrt(L * Cs)), "K2": float(tu.K2[j]),
                     # the current the R-L branch draws at the patch's full voltage at resonance
                     "current_limit_A": shunt_mod.current_limit(R, L, Cs, model.patches[j].V_max),
                     "sample_period_s": passive.sample_period_s,
                     "zeta_min_nominal": tu.zeta_min_nominal, "zeta_min_worst": tu.zeta_min_worst,
                     "tolerance": _tolerance_json(tu)})
    return rows


def _active_json(active, rom) -> dict:
    """design.json ``active``: the discrete model at the firmware rate, LQR and observer."""
    lq, kf = active.lqr, active.kalman
    reduced = active.reduction is not None and active.reduction["order"] != active.reduction["full_order"]
    return {
        "sample_period_s": active.Ts, "rate_hz": 1.0 / active.Ts,
        "state": ("[q, dq/dt]: mass-normalised modal coordinates of the basis, physical time" if not reduced else
                  f"{lq.Ad.shape[0]} balanced states of the reduced plant (active.reduction), physical time"),
        "input": "u = V / V_max per patch, saturated at +-u_max",
        "u_max": active.u_max, "V_max": rom.V_max, "fault_after": active.fault_after,
        "discrete_model": {"A": lq.Ad, "B": lq.Bd, "C": kf.C, "D": kf.D, "sample_period_s": active.Ts},
        "lqr": {"K": lq.K, "K_continuous": lq.K_cont, "Q": lq.weights.Q, "R": lq.weights.R,
                "q_weight": lq.weights.q_weight, "r_weight": lq.weights.r_weight,
                "poles": lq.poles, "poles_continuous": lq.poles_cont,
                **({"continuous_note": "K_continuous and poles_continuous: the full-order law's (paper eq. 55)"}
                   if reduced else {})},
        "stabilisability": {
            "rule": "modes the patches cannot move (uncontrollable) or the sensors cannot see (undetectable) "
                    "are accepted when stable at the case's lambda and temperature",
            "uncontrollable_stable_modes": lq.uncontrollable, "undetectable_stable_modes": kf.undetectable},
        "linearisation": {"q_modal": active.q_eq,
                          "w_over_h": float(rom.response_row @ active.q_eq / rom.h)},
        "observer": {"form": "current", "M": kf.M, "L_predictor": kf.L, "poles": kf.poles,
                     "y_offset": active.y_offset,
                     "sensors": [s.to_json() for s in active.sensors],
                     "process_noise_fraction": active.process_noise, "Qn": kf.Qn, "Rn": kf.Rn},
        **({} if active.reduction_json is None else {"reduction": active.reduction_json}),
    }


def _passive_json(passive) -> dict:
    """design.json ``passive``: the flutter-band damping of the tuning, nominal and worst case."""
    tu = passive.tuning
    return {"zeta_min": tu.zeta_min, "zeta_short_circuit": tu.zeta_short, "band_hz": tu.band_rad_s / (2 * np.pi),
            "tuned_at": passive.tuned_at,
            "closed_form_guess": [{"R_ohm": r, "L_henry": l} for r, l in zip(tu.guess_R, tu.guess_L)],
            "zeta_min_nominal": tu.zeta_min_nominal, "zeta_min_worst": tu.zeta_min_worst,
            "tolerance": _tolerance_json(tu), "worst_corner": tu.worst_corner,
            "exact_component_optimum": {"R_ohm": tu.nominal_R, "L_henry": tu.nominal_L,
                                        "zeta_min": tu.zeta_nominal_optimum,
                                        "zeta_min_worst": tu.zeta_worst_of_nominal_optimum},
            "do_no_harm": tu.harm,
            **({"schedule": passive.schedule} if passive.schedule is not None else {})}


def _verify(d: dict, setup, active, passive, paper, sc, plant_factory, say) -> dict:
    """Run the designs in the nonlinear plant; fill ``d["verification"]``; return the histories
    (only the parts the design has: ``active`` or ``passive`` may be None)."""
    pf = {"plant_factory": plant_factory} if plant_factory is not None else {}
    d["verification"] = {"t_on_s": sc.t_on, "t_end_s": sc.t_end, "dt_s": sc.dt,
                         "window_rule": suppression.WINDOW_RULE}
    hist = {}
    if active is not None:
        say("verification: active law in the nonlinear plant")
        ra = suppression.verify_active(setup, active, sc, **pf)
        ra.metrics.update({"t_on_s": sc.t_on, "t_end_s": sc.t_end,
                           "settled_within_window": suppression.settled_within(ra.metrics, sc.t_on, sc.t_end)})
        d["verification"]["active"] = ra.metrics
        hist.update({"t_s": ra.t, "active_w_over_h": ra.w_over_h, "active_command": ra.command})
    if passive is not None:
        say("verification: shunts in the nonlinear plant")
        sp = suppression.passive_scenario(sc)
        rp = suppression.verify_passive(setup, passive, sp, **pf)
        if paper:
            say("verification: the paper's shunt values in the nonlinear plant")
            d["paper_shunt_check"] = paper_shunt_check(setup, passive, paper, sc)
        rp.metrics.update({"t_on_s": sp.t_on, "t_end_s": sp.t_end,
                           "settled_within_window": suppression.settled_within(rp.metrics, sp.t_on, sp.t_end)})
        d["verification"]["passive_t_end_s"] = sp.t_end
        d["verification"]["passive"] = rp.metrics
        hist.update({"passive_t_s": rp.t, "passive_w_over_h": rp.w_over_h, "passive_current_A": rp.command})
    return hist


def _active_part(setup, plant_factory, say):
    """(active design, lqr_sweep) of a case whose ``[control]`` is enabled."""
    say("active: LQR and Kalman filter")
    active = suppression.design_active(setup)
    say("active: LQR weight sweep")
    lqr_sweep = _lqr_sweep(setup, active, plant_factory)
    if lqr_sweep["default"]["source"] == "sweep":
        active = suppression.design_active(setup, r_weight=lqr_sweep["default"]["r"])
    return _fixed_order(setup, active, say), lqr_sweep


def _fixed_order(setup, active, say):
    """The law at ``[control] order`` = "full" or N (the Hankel singular values recorded);
    "auto" returns the full-order law, reduced later by :func:`_auto_order`."""
    order = section(setup.case, "control").order
    bal = reduced_order.balance_plant(active)
    n = int(active.lqr.Ad.shape[0])
    if order in ("full", "auto") or order == n:
        active.reduction = reduced_order.full_record(active, bal)
        active.reduction_json = reduced_order.to_json(active.reduction, str(order))
        return active
    if not bal.n_unstable <= order < n:
        raise CaseError(setup.case.source, [("control.order", f"{order} states: the law has {n} (full order); a "
                                             f"reduced law keeps at least the {bal.n_unstable} unstable or marginal "
                                             "states")])
    say(f"active: reduced to {order} of {n} states (balanced truncation)")
    red = reduced_order.reduce_active(active, order, bal)
    lam_f = effort.lambda_cr_active(setup, active, active.lqr.K)
    lam_r = effort.lambda_cr_active(setup, red, red.lqr.K)
    red.reduction_json = reduced_order.to_json(red.reduction, str(order), [
        {"order": n, "lambda_cr_active": lam_f, "full_order": True},
        {"order": order, "lambda_cr_active": lam_r, "budget": reduced_order.budget_check(setup.case, red)}])
    return red


def _auto_order(d: dict, setup, active, say, sil_check):
    """``order = "auto"``: the smallest order whose cheap criteria pass
    (:func:`design.reduced_order.auto_candidates`) and then every active SIL scenario; the
    full-order law when none does. Sets ``d["active"]``; returns the law chosen."""
    checks: list = []
    for cand in reduced_order.auto_candidates(setup, active, checks, say):
        cand.reduction_json = reduced_order.to_json(cand.reduction, "auto", checks)
        d["active"] = _active_json(cand, setup.rom)
        say(f"order auto: SIL scenarios with {cand.reduction['order']} states")
        ok, rows = sil_check(d)
        checks[-1].update({"sil": rows, "passed": ok,
                           "why": "every criterion met" if ok else "an active SIL scenario failed"})
        if ok:
            cand.reduction_json = reduced_order.to_json(cand.reduction, "auto", checks)
            d["active"] = _active_json(cand, setup.rom)
            return cand
    active.reduction_json = reduced_order.to_json(active.reduction, "auto", checks)
    d["active"] = _active_json(active, setup.rom)
    say("order auto: no reduced order meets every criterion: full order")
    return active


def _passive_part(setup, with_active: bool, say):
    """(passive design or None, note): None with the reason when no R-L value adds damping and
    the case has active control (the design goes on active-only); exit 4 otherwise."""
    say("passive: shunt tuning")
    try:
        return suppression.design_passive(setup), None
    except NoPassiveDampingError as e:
        if not with_active:
            raise DesignError(f"{e}; a passive-only case ([control] enabled = false) has no other law: "
                              "enable [control] for the active-only design") from None
        note = f"{e}: the design is active-only (no shunt firmware)"
        say(f"passive: {note}")
        return None, note


def schedule_basis(setup, active):
    """``(basis, design.json schedule.reduction)`` of a reduced scheduled law
    (:class:`design.schedule.Basis`), ``(None, None)`` for a full-order law. ``[control]
    reduction_basis``: "design-point" (default) the single-point law's, "envelope" the balanced
    truncation of the envelope's mean Gramians (:mod:`design.envelope_basis`)."""
    rec = active.reduction
    if rec is None or rec["order"] == rec["full_order"] or "W" not in rec:
        return None, None
    if section(setup.case, "control").reduction_basis == "design-point":
        return schedule.Basis(rec["V"], rec["W"]), schedule_reduction_json(active)
    from . import envelope_basis
    V, W, erec = envelope_basis.envelope_basis(setup, active, rec["order"])
    return schedule.Basis(V, W), envelope_basis.to_json(erec)


def schedule_reduction_json(active) -> dict:
    """design.json ``schedule.reduction`` of the design-point basis: the order of every grid
    point's law and where its basis is recorded (``active.reduction``: the kept Hankel singular
    values and the bound)."""
    rec = active.reduction
    return {"basis_kind": "design-point", "order": int(rec["order"]), "full_order": int(rec["full_order"]),
            "basis": "active.reduction: the balanced truncation of the sampled plant at the design point "
                     "(x ~= V z, z = W x); every grid point's plant is projected on it (A_r = W A V, B_r = W B, "
                     "C_r = C V) and its LQR (Q_r = V^T Q V) and Kalman filter (G_r = W G) designed there, so "
                     "z means the same at every point",
            "hankel_singular_values_kept": "active.reduction.hankel_singular_values_kept",
            "error_bound": float(rec["error_bound"]),
            "error_bound_meaning": "the design point's (active.reduction.error_bound); the other grid points' "
                                   "projected plants have no such bound"}


def _designs(case, plant_factory, say):
    """(setup, active, passive, lqr_sweep, placement record, parts) of a case; ``active`` or
    ``passive`` is None where the case disables it (``[control]`` / ``[shunt] enabled = false``)
    or, for the shunts, where no R-L value adds damping (``parts["passive_note"]`` says so)."""
    from .patch_layout import apply_placement
    case, placed = apply_placement(case)
    if placed:
        how = f"committed GA layout (seed {placed['seed']})" if placed["committed"] else "GA"
        say(f"patch placement: {how}, fitness {placed['fitness']:.4f}")
    want_active, want_passive = section(case, "control").enabled, section(case, "shunt").enabled
    sched_note = active_schedule(case)[1] if want_active else None   # a bad order/schedule pair: exit 2 first
    if not (want_active or want_passive):
        raise DesignError("[control] and [shunt] are both disabled (enabled = false): there is nothing to design")
    say("reduced model")
    setup = simulate.reduced_setup(case)
    if setup.rom.n_patches == 0:
        raise DesignError("the case has no [[patch]]: there is nothing to design")
    active, lqr_sweep = _active_part(setup, plant_factory, say) if want_active else (None, None)
    passive, note = _passive_part(setup, want_active, say) if want_passive else (None, None)
    if sched_note:
        say(f"schedule: {sched_note}")
    parts = {"active": active is not None, "passive": passive is not None, "passive_note": note,
             "schedule_note": sched_note}
    return setup, active, passive, lqr_sweep, placed, parts


def _target_json(case, active, passive) -> dict:
    """design.json ``target``: core, clock (Hz), budget and each law's rate (Hz, None when absent)."""
    t = section(case, "target")
    return {"core": t.core, "clock_hz": t.clock(), "budget": t.budget,
            "controller_rate_hz": None if active is None else 1.0 / active.Ts,
            "shunt_rate_hz": None if passive is None else 1.0 / passive.sample_period_s}


def design_case(case, verify: bool = True, progress=None, plant_factory=None, sil_check=None,
                switch_on_runner=None):
    """Everything ``flutterquell design`` writes: ``(design dict, {name: array} histories)``.

    ``plant_factory``: the nonlinear plant class of the verification (default the numpy
    :class:`~design.plant.ReducedPlant`; the workflow passes the compiled one). An active-only
    design has ``shunts: []`` and ``passive: null``; a passive-only one ``active: null``.
    ``sil_check(design dict) -> (passed, rows)``: the SIL step of ``[control] order = "auto"``
    (the workflow passes :func:`flutterquell.workflow.sil_check`; design does not import the
    harness). ``switch_on_runner``: the saturated switch-on runs of a scheduled design's
    ``[envelope] switch_on`` (:data:`design.switch_on.Runner`; the workflow passes
    :func:`flutterquell.workflow.switch_on_runner`).
    """
    say = progress or (lambda msg: None)
    setup, active, passive, lqr_sweep, placed, parts = _designs(case, plant_factory, say)
    case, rom, model = setup.case, setup.rom, setup.model
    paper = paper_shunts(case.name, rom.n_patches) if passive is not None else []
    lam = case.flow.lambda_
    lams = np.linspace(0.0, max(1.5 * lam, 1.5 * setup.lambda_cr_full), 61)
    Fl, Zl = linear.sweep(rom.aero(0.0), lams, case.flow.mu_over_mach)   # unheated, short circuit
    text = case_text(case)
    d = {
        "schema": design_file.SCHEMA,
        "generator": {"name": "flutterquell", "version": design_file.VERSION},
        "case": {"name": case.name, "source": str(case.source), "sha256": design_file.sha256_text(text), "toml": text},
        "model": {"mesh": [model.mesh.nx, model.mesh.ny], "dofs": model.n_free, "modes": rom.labels,
                  "basis_indices": [int(i) for i in setup.basis],
                  "omega_rad_s": rom.omega, "lambda": lam, "mu_over_mach": case.flow.mu_over_mach,
                  "thermal": {"distribution": setup.distribution, "amplitude_K": setup.dT},
                  "h_m": rom.h, "a_m": rom.a, "b_m": rom.b_width, "omega0_rad_s": rom.omega0},
        "flutter": {"lambda_cr_full": setup.lambda_cr_full, "lambda_cr_reduced": setup.lambda_cr_reduced,
                    "lambda_cr_reduced_damped": setup.lambda_cr_reduced_damped,
                    "lambda_cr_full_damped": setup.lambda_cr_full_damped,
                    "lambda_over_lambda_cr": lam / setup.lambda_cr_full,
                    "lambda_over_lambda_cr_damped": (lam / setup.lambda_cr_full_damped
                                                     if setup.lambda_cr_full_damped else None)},
        "parts": parts,
        "target": _target_json(case, active, passive),
        "patches": _patch_rows(model, rom),
        "active": None if active is None else _active_json(active, rom),
        "shunts": [] if passive is None else _shunt_rows(model, rom, passive),
        "passive": None if passive is None else _passive_json(passive),
        "paper_shunt_check": paper_shunt_check(setup, passive, paper) if passive is not None else [],
        "basis_warning": setup.basis_warning,
        "sweeps": {"lambda": {"lambda": lams, "frequency_hz": Fl, "damping_ratio": Zl},
                   **({"shunt": _sweeps(passive, paper)} if passive is not None else {})},
        "verification": {},
        "placement": placed,
        "lqr_sweep": lqr_sweep,
    }
    # the plant step of the verification: the active law's period (as a full design has it)
    sc = suppression.scenario(setup, 1.0 / section(case, "control").rate_hz)
    d["scenario"] = {"t_on_s": sc.t_on, "t_end_s": sc.t_end, "dt_s": sc.dt}
    if active is not None and section(case, "control").order == "auto":
        # the order first, by its criteria at the design point (the single-point law's SIL
        # scenarios); a schedule is then designed at that order
        if sil_check is None:
            raise DesignError("[control] order = \"auto\" needs the SIL scenarios of each candidate order: design "
                              "with flutterquell design / run, or pass sil_check (flutterquell.workflow.sil_check)")
        active = _auto_order(d, setup, active, say, sil_check)
    if active is not None and active_schedule(case)[0] == "scheduled":
        say("schedule: a law per envelope grid point")
        basis, basis_json = schedule_basis(setup, active)
        if basis is not None:
            say(f"schedule: {basis.order}-state {basis_json['basis_kind']} basis")
        d["schedule"] = schedule.to_json(schedule.design(setup, active, say, basis, switch_on_runner))
        if basis is not None:
            d["schedule"]["reduction"] = basis_json
    histories = _verify(d, setup, active, passive, paper, sc, plant_factory, say) if verify else {}
    return d, histories
