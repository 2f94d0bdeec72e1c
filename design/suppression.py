"""Suppression design of a case (active LQR + observer, passive R–L shunts) and its check in
the nonlinear plant with the Python reference of the discrete law.

Case-file tables (all optional):

``[control]``: ``rate_hz`` (10000), ``q`` (1.0) and ``r`` (1.0) LQR weights (see
:mod:`design.lqr`), ``process_noise`` (0.1: modal-force noise as a fraction of
``omega_1^2 q_ref``), ``u_max`` (1.0: saturation of ``V/V_max``).
``[shunt]``: ``targets`` (one [m, n] per patch; default (1,1), (2,1), ... in patch order),
``tune_at`` ("case": the case's flow and temperature, linearised about the static
deflection the heat causes; "cold": the unheated flat panel), ``rate_hz`` (20000: the
synthetic inductor's sample rate; at 10 kHz the sampled law already loses the damping of
the lightly damped optima, see the SIL rate sweep), ``allow_fragile`` (false: refuse a
design whose worst tolerance corner is unstable), ``allow_harm`` (false: refuse shunts that
harm the panel somewhere in the envelope box, :mod:`design.shunt_harm`; true: keep them, flagged),
``no_harm_temperature_max`` (K; the box's upper temperature, default the envelope's),
``schedule`` (true: the shunts are the tolerance-robust optimum, connected only in the region of
the box where they are harmless and useful, off elsewhere, :mod:`design.shunt_schedule`;
false: one R-L connected everywhere, tuned to do no harm over the box).
``[shunt.tolerance]``: ``R`` (5), ``L`` (5), ``Cp`` (10), percent, each in [0, 100): the
shunts are tuned for the worst case over this box (:func:`design.shunt.tune_robust`), subject
to doing no harm over the envelope box (:func:`design.shunt_harm.tune`).
``[simulation]``: ``t_on`` (s, when the suppression is switched on; default 60 cycles of
mode 1), ``t_end`` (s; default t_on + 60 cycles), ``dt`` (s, plant step; default the
firmware period).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import control_law, lqr, observer, response, sensors as sensors_mod, shunt as shunt_mod, shunt_harm, statespace
from .case import CaseError
from .case_sections import section
from .lqr import DesignError
from .modal import add_sensor_rows
from .plant import INITIAL_W_OVER_H, ReducedPlant
from .simulate import ReducedSetup, lco_metrics

def _table(case, name):
    """The case's ``[name]`` section as a dict with its defaults (typed and checked when the case
    was read: :mod:`design.case_sections`); keys left unset (None) are omitted."""
    return section(case, name).model_dump(exclude_none=True)


@dataclass
class ActiveDesign:
    """Everything the active firmware is made of (discrete, at ``Ts``)."""

    Ts: float
    plant: statespace.LinearPlant
    lqr: lqr.LQRDesign
    kalman: observer.KalmanDesign
    sensors: list
    u_max: float
    process_noise: float
    q_eq: np.ndarray          # linearisation point (static equilibrium), modal coordinates
    y_offset: np.ndarray      # sensor readings there
    fault_after: int = 10     # consecutive invalid samples of a sensor before the firmware faults
    C_plant: np.ndarray | None = None   # the full-order sensor matrix (a reduced law's C is its own)
    reduction: dict | None = None       # the order record (design.reduced_order.reduce_active / full_record)
    reduction_json: dict | None = None  # design.json active.reduction (design.reduced_order.to_json)

    def law(self) -> control_law.ActiveLaw:
        return control_law.ActiveLaw(self.lqr.K, self.kalman.M, self.lqr.Ad, self.lqr.Bd,
                                     self.kalman.C, self.kalman.D, self.u_max, self.y_offset)


def design_active(setup: ReducedSetup, r_weight: float | None = None) -> ActiveDesign:
    """Discrete LQR + Kalman current estimator for the case of ``setup``.

    ``r_weight`` overrides the weight on u (the designer passes the default it chose from
    the ``lqr_sweep``, see :mod:`design.effort`); otherwise ``[control] r`` or 1.0.
    """
    case, rom = setup.case, setup.rom
    if rom.n_patches == 0:
        raise DesignError("active design: the case has no patch to actuate")
    ctl = _table(case, "control")
    Ts = 1.0 / float(ctl.get("rate_hz", 10000.0))
    q_eq = static_state(setup)
    plant = statespace.linearize(rom, case.flow.lambda_, case.flow.mu_over_mach, setup.dT, q_eq)
    r = r_weight if r_weight is not None else ctl.get("r", 1.0)
    weights = lqr.energy_weights(rom, float(ctl.get("q", 1.0)), float(r))
    gains = lqr.design(plant, rom, Ts, weights)
    sens = sensors_mod.sensors_from_case(case, rom.h, rom.omega[0])
    add_sensor_rows(rom, setup.model, [(s.x, s.y) for s in sens if s.x is not None])
    q_ref = rom.h / rom.w_peak[0]
    sens = [s if s.sigma > 0 or s.kind != "patch" else
            sensors_mod.Sensor(s.name, s.kind, patch=s.patch,
                               sigma=1e-3 * abs(rom.b[rom.patch_index[rom.patch_names.index(s.patch)]][0]) * q_ref,
                               range=s.range)
            for s in sens]
    C, D = sensors_mod.output_matrices(sens, rom, plant)
    pn = float(ctl.get("process_noise", 0.1))
    kf = observer.design(plant, rom, Ts, C, D, sens, pn * rom.omega[0] ** 2 * q_ref)
    y_off = C @ np.concatenate([q_eq, np.zeros(rom.n)])
    fault_after = ctl.get("fault_after", 10)
    if not (isinstance(fault_after, int) and 1 <= fault_after <= 1000):
        raise DesignError(f"control.fault_after: must be an integer 1..1000, got {fault_after!r}")
    return ActiveDesign(Ts, plant, gains, kf, sens, float(ctl.get("u_max", 1.0)), pn, q_eq, y_off, fault_after)


def static_state(setup: ReducedSetup) -> np.ndarray:
    """The linearisation point: the static aeroelastic equilibrium at the case's load."""
    try:
        return statespace.equilibrium(setup.rom, setup.case.flow.lambda_, setup.dT)
    except statespace.EquilibriumError as e:
        raise DesignError(str(e)) from None


@dataclass
class PassiveDesign:
    """Tuned series R–L shunts: one per patch, aimed at ``targets`` (basis mode labels)."""

    tuning: shunt_mod.ShuntTuning
    targets: list
    patch_names: list
    tuned_at: dict
    model: shunt_mod.ShuntModel
    sample_period_s: float = 5e-5   # synthetic-inductor firmware period, s
    schedule: dict | None = None    # design.json passive.schedule (design.shunt_schedule), None: always on

    @property
    def shunts(self) -> list:
        return list(zip(self.tuning.R.tolist(), self.tuning.L.tolist()))


def shunt_tolerance(case, sh: dict) -> tuple:
    """``(Tolerance, allow_fragile)`` from a ``[shunt]`` table (typed and bounded when the case was
    read: ``[shunt.tolerance]`` in percent, :class:`design.case_sections.ShuntTolerance`)."""
    tol = sh["tolerance"]
    return (shunt_mod.Tolerance(tol["R"] / 100.0, tol["L"] / 100.0, tol["Cp"] / 100.0),
            bool(sh["allow_fragile"]))


def _default_targets(n: int) -> list:
    return [[m, 1] for m in range(1, n + 1)]


def design_passive(setup: ReducedSetup) -> PassiveDesign:
    """Joint pole-placement tuning of one R–L shunt per patch."""
    case, rom = setup.case, setup.rom
    if rom.n_patches == 0:
        raise DesignError("passive design: the case has no patch to shunt")
    sh = _table(case, "shunt")
    targets = sh.get("targets", _default_targets(rom.n_patches))
    if len(targets) != rom.n_patches:
        raise DesignError(f"shunt.targets: {len(targets)} target(s) for {rom.n_patches} patch(es)")
    idx = []
    for t in targets:
        lab = [int(v) for v in t]
        if lab not in rom.labels:
            raise CaseError(case.source, [("shunt.targets", f"mode {lab} is not in the reduced basis {rom.labels}")])
        idx.append(rom.labels.index(lab))
    mode = sh.get("tune_at", "case")
    if mode not in ("case", "cold"):
        raise DesignError(f"shunt.tune_at: must be 'case' or 'cold', got {mode!r}")
    if mode == "cold":
        dT, q0, reason = 0.0, None, "unheated flat panel (shunt.tune_at = 'cold')"
    else:
        dT, q0 = setup.dT, static_state(setup)
        reason = ("the case's temperature, about the static deflection it causes" if setup.dT
                  else "the case's flow, flat panel")
    sm = shunt_mod.ShuntModel.from_rom(rom, case.flow.lambda_, case.flow.mu_over_mach, dT, q0)
    tol, fragile = shunt_tolerance(case, sh)
    rate = float(sh.get("rate_hz", 20000.0))
    tuned_at = {"lambda": case.flow.lambda_, "dT": dT, "reason": reason}
    if sh.get("schedule", True):
        return _scheduled_passive(setup, sm, idx, tol, fragile, sh, targets, tuned_at, 1.0 / rate)
    grid = shunt_harm.setup_grid(setup, T_max=sh.get("no_harm_temperature_max"))
    tuning = shunt_harm.tune(sm, idx, tol, grid, allow_fragile=fragile,
                             allow_harm=bool(sh.get("allow_harm", False)))
    return PassiveDesign(tuning, [list(t) for t in targets], rom.patch_names, tuned_at, sm, 1.0 / rate)


def _scheduled_passive(setup, sm, idx, tol, fragile, sh, targets, tuned_at, Ts) -> PassiveDesign:
    """The tolerance-robust shunts with their connected region (:mod:`design.shunt_schedule`):
    the do-no-harm record is the unconstrained one; the design point must be connected."""
    from dataclasses import replace

    from . import shunt_schedule
    grid = shunt_harm.setup_grid(setup, n=shunt_schedule.GRID_N, T_max=sh.get("no_harm_temperature_max"))
    rob = shunt_mod.tune_robust(sm, idx, tol, None, fragile)
    harm = {**grid.record(), "constrained": False, "scheduled": True, **grid.check(rob.R, rob.L, tol),
            "meaning": "the always-connected shunts on the box; passive.schedule connects them only where harmless"}
    Cs = np.diag(setup.rom.Cs)
    region = shunt_schedule.design_region(grid, rob.R, rob.L, Cs, Ts)
    reg = shunt_schedule.Region.from_json(region)
    lam0, T0 = setup.case.flow.lambda_, float(setup.dT)
    if not reg.next_connected(False, lam0, True, T0, True):
        raise lqr.ShuntHarmError(f"shunt: the design point (lambda {lam0:g}, T {T0:g} K) is not inside the region "
                                 f"where the shunts are harmless and useful ({region['cells_on']} of "
                                 f"{region['cells']} cells); set [shunt] schedule = false for the constrained tuning")
    region["design_point_connected"] = True
    return PassiveDesign(replace(rob, harm=harm), [list(t) for t in targets], setup.rom.patch_names, tuned_at,
                         sm, Ts, region)


# --- verification in the nonlinear plant ---------------------------------------------------

@dataclass
class Scenario:
    """Timing of a suppression run: uncontrolled until ``t_on``, suppressed until ``t_end``."""

    t_on: float
    t_end: float
    dt: float


def scenario(setup: ReducedSetup, Ts: float) -> Scenario:
    """The verification timing of ``[simulation]`` (defaults: 60 cycles of mode 1 each side)."""
    sim = _table(setup.case, "simulation")
    f1 = setup.rom.omega[0] / (2 * np.pi)
    t_on = float(sim.get("t_on", max(0.3, 60.0 / f1)))
    t_end = float(sim.get("t_end", t_on + max(0.3, 60.0 / f1)))
    if t_end <= t_on:
        raise DesignError(f"simulation.t_end ({t_end}) must be after simulation.t_on ({t_on})")
    dt = float(sim.get("dt", Ts))
    return Scenario(t_on, t_end, dt)


PASSIVE_WINDOW = 3.0
"""The verification window rule, one for design, SIL, envelope and campaign: the active law is
judged over the scenario's window W = t_end - t_on (60 cycles of mode 1 by default), the
shunts, whose damping is light, over PASSIVE_WINDOW x W from the same switch-on."""
WINDOW_RULE = ("active: t_on..t_end (W = t_end - t_on); passive: t_on..t_on + 3 W; settled when the "
               "settling to 2 % takes at most half the window")


def passive_scenario(sc: Scenario) -> Scenario:
    """The shunts' verification timing under :data:`PASSIVE_WINDOW` (same switch-on and step)."""
    return Scenario(sc.t_on, sc.t_on + PASSIVE_WINDOW * (sc.t_end - sc.t_on), sc.dt)


def settled_within(metrics: dict, t_on: float, t_end: float) -> bool:
    """Whether the suppressed response settled (to 2 %) within the first half of its window."""
    n, f = metrics.get("settling_cycles"), metrics.get("lco_frequency_hz")
    if n is None or not f:
        return False
    return bool(n / f <= 0.5 * (t_end - t_on))


@dataclass
class SuppressionResult:
    """Uncontrolled versus suppressed response (w/h at (0.75a, 0.5b)) and the effort."""

    mode: str
    t: np.ndarray
    w_over_h: np.ndarray
    command: np.ndarray
    t_on: float
    uncontrolled: object
    controlled: object
    settling_cycles: float | None
    max_command_ratio: float
    metrics: dict = field(default_factory=dict)


def oscillation_amplitude(y: np.ndarray) -> float:
    """Half peak-to-peak of y (w/h) — the limit-cycle amplitude about any static deflection."""
    return float(0.5 * (np.max(y) - np.min(y))) if len(y) else 0.0


def envelope(t, w, t_on, period) -> np.ndarray:
    """Half peak-to-peak of w in consecutive windows of one period after t_on."""
    after = t >= t_on
    tt, ww = t[after], w[after]
    n = max(int(round(period / (tt[1] - tt[0]))), 2) if len(tt) > 1 else 2
    return np.array([oscillation_amplitude(ww[i:i + n]) for i in range(0, len(ww) - n + 1, n)])


def settle_index(env: np.ndarray, level: float):
    """Cycles until the envelope stays below ``level`` (None if it never does)."""
    for k in range(len(env)):
        if np.all(env[k:] < level):
            return int(k)
    return None


def suppression_metrics(t, w, t_on, max_command_ratio) -> dict:
    """The suppression measures: the last 10 cycles against the 10 cycles before ``t_on``.

    Peaks and oscillation amplitudes (w/h), reductions (%), the static deflection left, the
    settling time to 2 % of the uncontrolled amplitude (cycles) and the limit-cycle frequency.
    """
    pre_mask = t < t_on
    before = lco_metrics(t[pre_mask], w[pre_mask])
    f = before.frequency_hz
    period = 1.0 / f if f else (t[-1] - t[0]) / 20
    pre = (t > t_on - 10 * period) & pre_mask
    last = t > t[-1] - 10 * period
    peak_u, peak_c = float(np.max(np.abs(w[pre]))), float(np.max(np.abs(w[last])))
    amp_u, amp_c = oscillation_amplitude(w[pre]), oscillation_amplitude(w[last])
    return {"uncontrolled_peak_w_over_h": peak_u, "controlled_peak_w_over_h": peak_c,
            "uncontrolled_amplitude_w_over_h": amp_u, "controlled_amplitude_w_over_h": amp_c,
            "reduction_percent": 100.0 * (1 - peak_c / peak_u) if peak_u else 0.0,
            "amplitude_reduction_percent": 100.0 * (1 - amp_c / amp_u) if amp_u else 0.0,
            "static_w_over_h": float(np.mean(w[last])),
            "settling_cycles": settle_index(envelope(t, w, t_on, period), 0.02 * amp_u),
            "max_command_ratio": float(max_command_ratio), "lco_frequency_hz": f,
            "uncontrolled_state": before.state, "uncontrolled_growth_per_cycle": before.growth_per_cycle,
            # the amplitude cross-check only where its last-ten-cycles window is all after switch-on
            **_controlled_verdict(t[t >= t_on], w[t >= t_on], amp_c if t[last][0] >= t_on else None)}


def _controlled_verdict(t, w, amplitude) -> dict:
    """``controlled_state`` and ``controlled_growth_per_cycle`` of the response after the
    switch-on, from the one classifier (:mod:`design.response`)."""
    if len(t) < 4:
        return {"controlled_state": None, "controlled_growth_per_cycle": None}
    v = response.check(response.classify(t, w), amplitude, where="suppressed response")
    return {"controlled_state": v.state, "controlled_growth_per_cycle": v.growth_per_cycle}


def _summarise(mode, t, w, cmd, t_on, max_cmd) -> SuppressionResult:
    m = suppression_metrics(t, w, t_on, max_cmd)
    period = 1.0 / m["lco_frequency_hz"] if m["lco_frequency_hz"] else (t[-1] - t[0]) / 20
    unc = lco_metrics(t[(t > t_on - 10 * period) & (t < t_on)], w[(t > t_on - 10 * period) & (t < t_on)])
    con = lco_metrics(t[t > t[-1] - 10 * period], w[t > t[-1] - 10 * period])
    return SuppressionResult(mode, t, w, cmd, t_on, unc, con, m["settling_cycles"], max_cmd, m)


def verify_active(setup: ReducedSetup, active: ActiveDesign, sc: Scenario | None = None,
                  plant_factory=ReducedPlant) -> SuppressionResult:
    """Nonlinear plant with the reference discrete law in the loop (ZOH at the firmware rate).

    ``plant_factory``: a class with :class:`ReducedPlant`'s constructor and interface (the
    workflow injects the compiled plant; the numpy plant is the default and the reference).
    """
    sc = sc or scenario(setup, active.Ts)
    rom = setup.rom
    pts = [(s.x, s.y) for s in active.sensors if s.x is not None]
    resp = (0.75 * rom.a, 0.5 * rom.b_width)
    P = plant_factory(rom, setup.case.flow.lambda_, setup.case.flow.mu_over_mach, dT=setup.dT,
                     dt=sc.dt, electrical="voltage", sensors=[resp] + pts)
    sub = max(int(round(active.Ts / sc.dt)), 1)
    law = active.law()
    u = np.zeros(rom.n_patches)
    t, w, cmd = [], [], []
    out = P.outputs()
    n_steps = int(round(sc.t_end / sc.dt))
    for k in range(n_steps):
        if k % sub == 0 and P.t >= sc.t_on - 1e-12:
            Qs = rom.mechanical_charge(P.state.x[:rom.n], setup.dT)
            y = sensors_mod.measure(active.sensors, rom, out.w[1:], out.wd[1:], out.wdd[1:], Qs)
            u = law.step(y)
        out = P.step(u * rom.V_max)
        t.append(out.t); w.append(out.w[0] / rom.h); cmd.append(u.copy())
    t, w, cmd = np.array(t), np.array(w), np.array(cmd)
    return _summarise("active", t, w, cmd, sc.t_on, float(np.max(np.abs(cmd))) if len(cmd) else 0.0)


def passive_current_limits(rom, passive: PassiveDesign) -> np.ndarray:
    """The firmware's current limit of each shunt (A), as design.json ``shunts[].current_limit_A``."""
    Cs = np.diag(rom.Cs)
    return np.array([shunt_mod.current_limit(R, L, Cs[j], rom.V_max[j]) for j, (R, L) in enumerate(passive.shunts)])


def limit_substeps(passive: PassiveDesign, Cs, dt: float, max_phase: float = 0.02) -> int:
    """Plant steps per verification step in the current-limited phase: enough that each shunt's
    electrical resonance advances at most ``max_phase`` rad per step."""
    w_e = max(1.0 / np.sqrt(L * c) for (_, L), c in zip(passive.shunts, Cs))
    return max(1, int(np.ceil(w_e * dt / max_phase)))


def verify_passive(setup: ReducedSetup, passive: PassiveDesign, sc: Scenario,
                   plant_factory=ReducedPlant, current_limits=None) -> SuppressionResult:
    """Short circuit until ``t_on``, then the tuned R–L shunts connected, each current limited to
    the firmware's ``current_limit_A`` (``current_limits``, A per patch, overrides it).

    While every current is inside its limit the circuits are the ideal ones, integrated with the
    structure. The first step that would take a current past its limit is run again, and the
    rest of the window too, with the shunts as the firmware's current-limited synthetic inductor
    (:class:`design.shunt.LimitedShunts`) driving the patches' currents, on a step fine enough
    for the electrical resonance (:func:`limit_substeps`). ``metrics["max_current_ratio"]`` is
    the peak of ``|I| / current_limit_A`` (at most 1); ``metrics["current_limited"]`` whether
    the limit was reached."""
    rom = setup.rom
    lam, mu = setup.case.flow.lambda_, setup.case.flow.mu_over_mach
    i_lim = passive_current_limits(rom, passive) if current_limits is None else np.asarray(current_limits, float)
    P0 = plant_factory(rom, lam, mu, dT=setup.dT, dt=sc.dt)
    t, w, cmd = [], [], []
    for _ in range(int(round(sc.t_on / sc.dt))):
        o = P0.step()
        t.append(o.t); w.append(o.w[0] / rom.h); cmd.append(np.zeros(rom.n_patches))
    P = connect_shunts(setup, passive, sc, plant_factory, P0)
    n_steps = int(round((sc.t_end - sc.t_on) / sc.dt))
    v_ratio, V, limited = 0.0, np.zeros(rom.n_patches), False
    for k in range(n_steps):
        before = P.get_state()
        o = P.step()
        if np.any(np.abs(o.I) > i_lim):           # past a limit: this step again, current-limited
            lt, lw, lc, lv = limited_run(setup, passive, sc, plant_factory, before, V, i_lim, n_steps - k)
            t += lt; w += lw; cmd += lc
            v_ratio, limited = max(v_ratio, lv), True
            break
        t.append(o.t); w.append(o.w[0] / rom.h); cmd.append(o.I.copy())
        v_ratio = max(v_ratio, float(np.max(np.abs(o.V) / rom.V_max)))
        V = o.V.copy()
    t, w, cmd = np.array(t), np.array(w), np.array(cmd)
    after = t > sc.t_on
    i_ratio = float(np.max(np.abs(cmd[after]) / i_lim)) if np.any(after) else 0.0
    res = _summarise("passive", t, w, cmd, sc.t_on, v_ratio)
    res.metrics["max_current_ratio"] = i_ratio
    res.metrics["current_limited"] = bool(limited)
    return res


def connect_shunts(setup, passive: PassiveDesign, sc: Scenario, plant_factory, P0):
    """The plant with the ideal R-L shunts connected, in the state of the short-circuited ``P0``
    (charges as they were, inductor currents zero)."""
    rom, n = setup.rom, setup.rom.n
    P = plant_factory(rom, setup.case.flow.lambda_, setup.case.flow.mu_over_mach, dT=setup.dT, dt=sc.dt,
                      electrical="shunt", shunts=passive.shunts)
    s = P0.get_state()
    Q0 = rom.mechanical_charge(s["x"][:n], setup.dT)           # short circuit: V = 0
    I0 = np.zeros(rom.n_patches)                 # the inductor current starts from zero
    P.reset(np.concatenate([s["x"][:n], Q0]), np.concatenate([s["v"][:n], I0]))
    P.t, P._k = P0.t, P0._k
    return P


def limited_run(setup, passive, sc, plant_factory, state: dict, V0, i_lim, n_steps: int):
    """The rest of :func:`verify_passive`'s window from the shunt-mode ``state`` (voltages ``V0``):
    the patches driven by the current-limited shunts. (t, w/h, current per step, max |V|/V_max)."""
    rom, n = setup.rom, setup.rom.n
    sub = limit_substeps(passive, np.diag(rom.Cs), sc.dt)
    h = sc.dt / sub
    P = plant_factory(rom, setup.case.flow.lambda_, setup.case.flow.mu_over_mach, dT=setup.dT, dt=h,
                      electrical="current")
    x, v, a = state["x"], state["v"], state["a"]
    P.set_state({"t": state["t"], "x": x[:n], "v": v[:n], "a": a[:n], "Q": x[n:], "I": v[n:]})
    R = np.array([r for r, _ in passive.shunts]); L = np.array([ell for _, ell in passive.shunts])
    law = shunt_mod.LimitedShunts(R, L, i_lim, h, v[n:], V0)
    t, w, cmd, v_ratio = [], [], [], 0.0
    for _ in range(n_steps):
        for _ in range(sub):
            o = P.step(law.drive())
            law.observe(o.V)
            v_ratio = max(v_ratio, float(np.max(np.abs(o.V) / rom.V_max)))
        t.append(o.t); w.append(o.w[0] / rom.h); cmd.append(law.I.copy())
    return t, w, cmd, v_ratio


LIMIT_CYCLE_MIN_W_OVER_H = 0.1 * INITIAL_W_OVER_H
"""Below this uncontrolled oscillation at switch-on (w/h: a tenth of the initial disturbance,
so the response decayed) the panel has no limit cycle, and a suppression has nothing to show."""


def has_limit_cycle(metrics: dict) -> bool:
    """Whether the uncontrolled run of a suppression result reached a limit cycle (or grew):
    its ``uncontrolled_state`` (the one classifier, :mod:`design.response`, on the uncontrolled
    phase) is not ``decay``; a record without that state falls back on an oscillation of at
    least :data:`LIMIT_CYCLE_MIN_W_OVER_H` at switch-on."""
    state = metrics.get("uncontrolled_state")
    if state is not None:
        return state != "decay"
    return bool(metrics["uncontrolled_amplitude_w_over_h"] >= LIMIT_CYCLE_MIN_W_OVER_H)


def verification_problems(verification: dict, u_max: float, flutter: dict | None = None) -> list[str]:
    """Why a design's own nonlinear-plant verification fails its criterion (empty: it passes).

    The criterion: each law reduces the oscillation amplitude (a suppression that makes the
    limit cycle larger is no design); the active command stays within the firmware's
    saturation ``u_max`` (the verification runs the saturated law, so a larger ratio means
    the saturation was not applied); the shunted patch voltages stay within V_max and the shunt
    currents within the firmware's ``current_limit_A`` (the verification runs the limited
    circuits, :func:`verify_passive`, so a ratio over 1 means the limit was not applied).
    """
    out = []
    first = next((verification[k] for k in ("active", "passive") if verification.get(k)), None)
    if first is not None and not has_limit_cycle(first):
        ratio = (flutter or {}).get("lambda_over_lambda_cr_damped")
        where = f" (lambda / lambda_cr,damped = {ratio:.3g})" if ratio else ""
        out.append(f"the uncontrolled panel has no limit cycle at the case's flow{where}: its oscillation "
                   f"decays from the initial {INITIAL_W_OVER_H:g} w/h ({first['uncontrolled_amplitude_w_over_h']:.3g} "
                   "at switch-on), so there is nothing to suppress; raise [flow] lambda past the flutter boundary "
                   "(flutterquell analyze CASE)")
        return out
    for mode in ("active", "passive"):
        m = verification.get(mode)
        if not m:
            continue
        red = m["amplitude_reduction_percent"]
        if not red > 0.0:
            out.append(f"the {mode} law does not reduce the oscillation: amplitude "
                       f"{m['uncontrolled_amplitude_w_over_h']:.4g} -> {m['controlled_amplitude_w_over_h']:.4g} w/h "
                       f"({-red:+.1f} %), max |V/V_max| {m['max_command_ratio']:.3g}")
    p = verification.get("passive")
    if p and p["max_command_ratio"] > 1.0:
        out.append(f"the shunts drive the patches to |V/V_max| = {p['max_command_ratio']:.3g}, over their "
                   "voltage limit 1")
    if p and p.get("max_current_ratio", 0.0) > 1.0 + 1e-9:
        out.append(f"the shunt currents reach |I|/current_limit_A = {p['max_current_ratio']:.3g}, over the "
                   "firmware's current limit 1")
    a = verification.get("active")
    if a and a["max_command_ratio"] > u_max * (1 + 1e-9):
        out.append(f"the active command reaches |V/V_max| = {a['max_command_ratio']:.3g}, over the saturation "
                   f"u_max = {u_max:g}")
    return out
