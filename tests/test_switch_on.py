"""The schedule's switch-on criterion (design/switch_on.py, issue 26): at a node where the panel
flutters, the law kept is one whose saturated switch-on run from the uncontrolled limit cycle
decays; ``grid = "auto"`` refines where the blended law's run at a cell midpoint does not.

Each verdict the design used is checked by an independent run: the numpy loop of
harness/loop.py (``engine="python"``), the law stepped from Python, switched on at the
envelope's t_on into the same plant's limit cycle."""
from __future__ import annotations

import numpy as np
import pytest

from flutterquell.design import robustness, schedule, simulate, suppression
from flutterquell.design.case import load_case
from flutterquell.design.control_law import ActiveLaw
from flutterquell.harness import engine
from flutterquell.workflow import switch_on_runner

SWITCH_ON_NODE = (330.0, 0.0)
"""A tiny-case point (lambda, T K) where the panel flutters (a 0.99 h limit cycle) and the linear
rule's law (robust, stable frozen loop) holds the saturated limit cycle, while another admissible
candidate of the family recovers it (docs/explanation/robust-scheduling.md)."""


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    """(thermal setup, single-point design, tolerance set) of the tiny envelope case."""
    from tests.envelope_helpers import TINY_CASE
    p = tmp_path_factory.mktemp("switch_on") / "tiny.toml"
    p.write_text(TINY_CASE + '\n[envelope]\nlambda = [115.0, 460.0]\nschedule = "scheduled"\n')
    setup = simulate.reduced_setup(load_case(str(p)))
    act = suppression.design_active(setup)
    ts = schedule.thermal_setup(setup)
    return ts, act, robustness.tolerance_set(ts, act.sensors)


def _numpy_state(ts, act, lam: float, T: float, law: ActiveLaw) -> str:
    """The state of ``law`` (saturated at the design's u_max) switched on at the envelope's t_on
    at (lam, T), in the numpy loop (not the batched kernel the design's runs use)."""
    sp = schedule.at_point(ts, lam, T)
    sc = suppression.scenario(sp, act.Ts)
    law.u_max = float(act.u_max)
    o, _ = engine.run_outcome("active", sp, act.Ts, sc.t_on, sc.t_end, firmware=law, sensors=act.sensors,
                              engine="python")
    return o["state"]


def _law(p) -> ActiveLaw:
    return ActiveLaw(p.K, p.M, p.A, p.B, p.C, p.D, 1.0, p.y_offset)


def test_the_switch_on_choice_keeps_a_law_that_recovers_the_saturated_limit_cycle(tiny):
    """At :data:`SWITCH_ON_NODE` the linear rule keeps a robust law whose frozen loop is stable,
    yet saturated it holds the panel in its limit cycle; with the switch-on criterion the node
    keeps another admissible candidate, whose run decays at both switch-on phases. The numpy
    loop agrees with both verdicts, and the uncontrolled panel does flutter there."""
    ts, act, tset = tiny
    lam, T = SWITCH_ON_NODE
    r0, u_max = float(act.lqr.weights.r_weight), float(act.u_max)
    so = schedule.switch_on_runs(ts, act.Ts, act.sensors, u_max, switch_on_runner)
    assert so.flutters(lam, T)
    lin = schedule.design_point(ts, lam, T, r0, u_max, tset)
    nl = schedule.design_point(ts, lam, T, r0, u_max, tset, switch_on=so)
    assert lin.switch_on is None and lin.rho_nominal < 1.0 and lin.peak_command_ratio <= u_max
    rec = nl.switch_on
    assert rec["changed"] and rec["chosen"]["states"] == ["decay", "decay"]
    assert rec["linear_choice"]["r_weight"] == pytest.approx(lin.r_weight, rel=1e-12)
    assert (nl.r_weight, nl.process_noise_fraction) != (lin.r_weight, lin.process_noise_fraction)
    assert nl.rho_nominal < 1.0 and nl.peak_command_ratio <= u_max          # admissible
    assert _numpy_state(ts, act, lam, T, _law(lin)) != "decay"
    assert _numpy_state(ts, act, lam, T, _law(nl)) == "decay"


def test_the_switch_on_criterion_is_a_validated_key(tiny):
    """``[envelope] switch_on``: a boolean, true by default; anything else is the keyed error."""
    from flutterquell.design.case import CaseError, case_from_dict
    from flutterquell.design.case_sections import section
    from tests.helpers import builtin_dict
    d = builtin_dict("paper-single")
    assert section(case_from_dict(d, source="t.toml"), "envelope").switch_on is True
    d["envelope"] = {"switch_on": False}
    assert section(case_from_dict(d, source="t.toml"), "envelope").switch_on is False
    d["envelope"] = {"switch_on": "no"}
    with pytest.raises(CaseError, match="envelope.switch_on"):
        case_from_dict(d, source="t.toml")


def test_a_failing_midpoint_within_authority_refines_the_auto_grid(tiny):
    """The tiny case's cell lambda 115..287.5 x T 0..31.5 K, its four corners the linear rule's:
    at the midpoint (201.25, 15.75 K) the panel flutters, the blended law holds the saturated
    limit cycle, and a law of the family (the authority law) recovers it: the midpoint is
    failing within authority, so ``refinement`` refines an auto grid whose frozen check is clean,
    and stops ("clean") without it. The numpy loop agrees with both runs."""
    ts, act, tset = tiny
    r0, u_max = float(act.lqr.weights.r_weight), float(act.u_max)
    lams, temps = np.array([115.0, 287.5]), np.array([0.0, 31.507024225517597])
    pts = schedule.grid_laws(ts, lams, temps, r0, u_max, tset=tset)
    sch = schedule.Schedule(lams, temps, "sine", pts, 0)
    so = schedule.switch_on_runs(ts, act.Ts, act.sensors, u_max, switch_on_runner)
    v = schedule.verify_switch_on(ts, sch, so, r0)
    assert v["midpoints"] == 1 and v["fluttering"] == 1
    (row,) = v["rows"]
    lam, T = row["lambda"], row["temperature"]
    assert (lam, T) == pytest.approx((201.25, 15.753512112758798))
    assert row["blend"] != "decay" and row["within_authority"] and row["authority_basis"] == "nonlinear-run"
    assert v["failing_within_authority"] == [[lam, T]]
    t = schedule.interpolate(sch, lam, T)
    blend = ActiveLaw(t.K, t.M, t.A, t.B, t.C, t.D, u_max, schedule.interpolated_offset(sch, lam, T))
    assert _numpy_state(ts, act, lam, T, blend) != "decay"
    assert _numpy_state(ts, act, lam, T, schedule.authority_law(ts, lam, T, r0)[1].law()) == "decay"
    clean = {"grid": [5, 5], "unstable_within_authority": [], "unstable_where_uncontrolled_stable": [],
             "static_command_saturates": []}
    assert schedule.refinement("auto", (2, 2), (3, 3), {**clean, "switch_on": v}, {"fits": True}) is None
    assert schedule.refinement("auto", (2, 2), (3, 3), clean, {"fits": True})["stopped"] == "clean"
    passed = {**v, "failing_within_authority": []}
    stop = schedule.refinement("auto", (2, 2), (3, 3), {**clean, "switch_on": passed}, {"fits": True})
    assert stop["stopped"] == "clean" and "switch-on check at the 1 cell midpoint(s)" in stop["text"]


def test_a_switch_on_law_whose_blend_fails_the_frozen_check_is_reverted(monkeypatch):
    """The guard (schedule._guard_switch_on): on a 3 x 2 grid where the criterion changed the laws
    of nodes 0 and 4, a frozen point of the cell of node 4 fails only while node 4 holds its
    switch-on law; node 4 (and only it: node 0's cell passes either way) gets the linear rule's law
    back, its record says why, and the cache of designed laws holds the reverted law."""
    from dataclasses import dataclass, field

    @dataclass
    class Law:
        lam: float
        T: float
        kind: str
        switch_on: dict | None = field(default=None)

    lams, temps = np.array([100.0, 200.0, 300.0]), np.array([0.0, 10.0])
    pts = [Law(a, b, "so" if k in (0, 4) else "lin", {"changed": True} if k in (0, 4) else None)
           for k, (a, b) in enumerate((a, b) for a in lams for b in temps)]
    bad = (250.0, 5.0)                       # in the cell of nodes 2..5

    def verify(ts, act, sch, plants=None):
        fails = [list(bad)] if sch.points[4].kind == "so" else []
        return {"unstable_within_authority": fails, "unstable_where_uncontrolled_stable": []}

    monkeypatch.setattr(schedule, "verify", verify)
    monkeypatch.setattr(schedule, "most_robust", lambda ts, pts, Ts: 0)
    monkeypatch.setattr(schedule, "design_point", lambda ts, lam, T, *a: Law(lam, T, "lin"))
    sch = schedule.Schedule(lams, temps, "uniform", pts, 0)
    sch.verification = verify(None, None, sch)
    done: dict = {}
    act = type("Act", (), {"Ts": 1e-4})()
    out = schedule._guard_switch_on(None, act, sch, {}, done, (1.0, 1.0, None, None, None))
    assert [p.kind for p in out.points] == ["so", "lin", "lin", "lin", "lin", "lin"]
    rec = out.points[4].switch_on
    assert rec["changed"] is False and rec["reverted"]["frozen_point"] == list(bad)
    assert out.points[0].switch_on == {"changed": True}
    assert done == {(300.0, 0.0): out.points[4]}
    assert not out.verification["unstable_within_authority"]


def test_the_runner_cut_over_processes_gives_the_one_batch_outcomes(tiny, monkeypatch):
    """:func:`harness.local_runs.run_outcomes` cuts a batch over worker processes; each run's
    outcome is the same bits as in one batch in this process (a run's numbers do not depend on
    the runs it is batched with), so the design does not depend on the core count."""
    from flutterquell.harness import local_runs
    ts, act, _ = tiny
    lam, T = SWITCH_ON_NODE
    sp = schedule.at_point(ts, lam, T)
    sc = suppression.scenario(sp, act.Ts)
    runs = [{"setup": sp, "Ts": act.Ts, "t_on": sc.t_on + k * act.Ts, "t_end": sc.t_end} for k in range(3)]

    def laws():
        out = []
        for r in (0.1, 1.0, 10.0):
            a = suppression.design_active(ts, r_weight=r * float(act.lqr.weights.r_weight))
            lw = a.law()
            lw.u_max = float(act.u_max)
            out.append(lw)
        return out
    monkeypatch.setenv(local_runs.WORKERS_ENV, "1")
    one = local_runs.run_outcomes("active", runs, laws(), act.sensors)
    monkeypatch.setenv(local_runs.WORKERS_ENV, "2")
    cut = local_runs.run_outcomes("active", runs, laws(), act.sensors)
    assert [o["state"] for o in one] == [o["state"] for o in cut]
    assert one == cut                     # every number of every outcome, bit for bit
    monkeypatch.setenv(local_runs.WORKERS_ENV, "0")
    with pytest.raises(ValueError, match="FLUTTERQUELL_RUN_WORKERS: must be a whole number >= 1"):
        local_runs.run_outcomes("active", runs, laws(), act.sensors)
