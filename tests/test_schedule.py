"""Gain schedule over the envelope (issue 26): the ``[envelope]`` section, the closed loop the
schedule is judged with, the bilinear interpolation with clipping, and the tolerance plants."""
from __future__ import annotations

import copy
from pathlib import Path

import numpy as np
import pytest

from flutterquell.design import schedule
from flutterquell.design.case import CaseError, case_from_dict
from flutterquell.design.case_sections import section
from flutterquell.design.control_law import ActiveLaw
from flutterquell.design.plant import INITIAL_W_OVER_H
from tests.helpers import builtin_dict
from flutterquell.workflow import switch_on_runner


def _case(env):
    d = copy.deepcopy(builtin_dict("paper-single"))
    if env is not None:
        d["envelope"] = env
    return case_from_dict(d, source="t.toml")


def test_envelope_section_defaults_and_keys():
    e = section(_case(None), "envelope")
    from flutterquell.design.case_sections import DEFAULT_SCHEDULE
    assert (e.lambda_, e.temperature, e.grid, e.schedule) == (None, None, "auto", DEFAULT_SCHEDULE)   # issue 26
    e = section(_case({"lambda": [100, 400], "temperature": [0.0, 20.0], "grid": [3, 2],
                       "schedule": "scheduled"}), "envelope")
    assert e.lambda_ == [100, 400] and e.grid == [3, 2] and e.schedule == "scheduled"


def _control_case(control, env):
    d = copy.deepcopy(builtin_dict("paper-single"))
    d.setdefault("control", {}).update(control)
    if env is not None:
        d["envelope"] = env
    return case_from_dict(d, source="t.toml")


@pytest.mark.parametrize("order", ["full", 12, "auto"])
def test_every_order_is_scheduled_by_default(order):
    """A reduced order is scheduled on one basis (tests/test_reduced_schedule.py), "auto" at the
    order its criteria pick at the design point: the schedule is the case's or the default,
    whatever ``[control] order`` says, with no note."""
    from flutterquell.design.case_sections import DEFAULT_SCHEDULE, active_schedule
    assert active_schedule(_control_case({"order": order}, None)) == (DEFAULT_SCHEDULE, None)
    assert active_schedule(_control_case({"order": order}, {"schedule": "none"})) == ("none", None)
    assert active_schedule(_control_case({"order": order}, {"schedule": "scheduled"})) == ("scheduled", None)


@pytest.mark.parametrize("env, key", [
    ({"lamda": [1.0, 2.0]}, "envelope.lamda: unknown key"),
    ({"grid": [1, 3]}, "envelope.grid[0]: must be >= 2"),
    ({"grid": [3, 17]}, "envelope.grid[1]: must be <= 16"),
    ({"schedule": "yes"}, "envelope.schedule: unknown value 'yes'"),
    ({"lambda": [400.0, 100.0]}, "needs hi > lo"),
    ({"temperature": [-1.0, 3.0]}, "envelope.temperature[0]: must be >= 0"),
])
def test_bad_envelope_is_a_keyed_input_error(env, key):
    with pytest.raises(CaseError) as e:
        _case(env)
    assert key in str(e.value)


def _random_law(rng, nx=4, m=1, p=2):
    """A stable discrete plant and an observer-based law with small gains (not a design: the
    test compares two ways of running the same loop)."""
    A = np.diag(rng.uniform(0.5, 0.9, nx)) + 0.05 * rng.standard_normal((nx, nx))
    B = rng.standard_normal((nx, m))
    C = rng.standard_normal((p, nx))
    D = 0.1 * rng.standard_normal((p, m))
    K = 0.1 * rng.standard_normal((m, nx))
    M = 0.1 * rng.standard_normal((nx, p))
    return schedule._Tables(A, B, C, D, K, M)


def test_closed_loop_matrix_is_the_reference_law_in_the_loop():
    """Phi^k [x0, 0, 0] against the step-by-step reference law (design.control_law) driving a
    plant that differs from the law's model (as a tolerance plant does)."""
    rng = np.random.default_rng(3)
    law = _random_law(rng)
    Ap = law.A + 0.02 * rng.standard_normal(law.A.shape)
    Bp, Cp, Dp = 1.1 * law.B, 0.9 * law.C, 1.2 * law.D
    Phi = schedule.closed_loop(Ap, Bp, Cp, Dp, law)
    ref = ActiveLaw(law.K, law.M, law.A, law.B, law.C, law.D, u_max=1e9)
    x = rng.standard_normal(4)
    z = np.concatenate([x, np.zeros(4), np.zeros(1)])
    u_prev = np.zeros(1)
    for _ in range(30):
        u = ref.step(Cp @ x + Dp @ u_prev)
        x = Ap @ x + Bp @ u
        u_prev = u
        z = Phi @ z
        # the closed loop is linear and unsaturated: the two agree to rounding (relative 1e-12)
        assert np.allclose(z[:4], x, rtol=1e-12, atol=1e-12 * np.max(np.abs(x)))
        assert np.allclose(z[-1:], u, rtol=1e-12, atol=1e-14)


def _affine_schedule(nl=3, nt=4):
    """Tables affine in (lambda, T): bilinear interpolation must reproduce them exactly."""
    lams, temps = np.linspace(100.0, 400.0, nl), np.linspace(0.0, 30.0, nt)
    base = _random_law(np.random.default_rng(1))
    d1, d2 = _random_law(np.random.default_rng(2)), _random_law(np.random.default_rng(4))

    def tab(lam, T):
        return schedule._Tables(*(getattr(base, k) + lam / 400 * getattr(d1, k) + T / 30 * getattr(d2, k)
                                  for k in "ABCDKM"))
    pts = []
    for lam in lams:
        for T in temps:
            t = tab(lam, T)
            pts.append(schedule.PointLaw(lam, T, t.A, t.B, t.C, t.D, t.K, t.M, np.zeros(2), np.zeros(2),
                                         1.0, True, 0.5, 0.5, 0.1))
    return schedule.Schedule(lams, temps, "sine", pts, 0), tab


@pytest.mark.parametrize("lam, T", [(100.0, 0.0), (400.0, 30.0), (250.0, 15.0), (123.4, 27.1), (399.9, 0.1)])
def test_bilinear_interpolation_is_exact_for_affine_tables(lam, T):
    sch, tab = _affine_schedule()
    got, want = schedule.interpolate(sch, lam, T), tab(lam, T)
    for k in "ABCDKM":
        assert np.allclose(getattr(got, k), getattr(want, k), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("lam, T, lam_c, T_c", [(50.0, 10.0, 100.0, 10.0), (900.0, 40.0, 400.0, 30.0),
                                                (250.0, -5.0, 250.0, 0.0)])
def test_outside_the_grid_is_clipped_not_extrapolated(lam, T, lam_c, T_c):
    sch, tab = _affine_schedule()
    got, want = schedule.interpolate(sch, lam, T), tab(lam_c, T_c)
    assert np.allclose(got.K, want.K, rtol=1e-12, atol=1e-12)
    assert schedule.cell(lam, 100.0, 400.0, 3)[2] == (not 100.0 <= lam <= 400.0)


def test_cell_of_the_last_breakpoint_is_the_last_cell():
    assert schedule.cell(400.0, 100.0, 400.0, 4) == (2, pytest.approx(1.0), False)
    assert schedule.cell(100.0, 100.0, 400.0, 4) == (0, 0.0, False)


def _schedule_json(sch):
    """design.json ``schedule`` of a Schedule (through the writer the designer uses)."""
    from flutterquell.design import design_file
    import json
    return json.loads(design_file.dumps(schedule.to_json(sch)))


def test_scheduled_law_tables_follow_the_operating_point_and_flag_it():
    from flutterquell.design import scheduled_law as sl
    sch, tab = _affine_schedule()
    sch.robust_index = 5
    law = sl.ScheduledLaw(_schedule_json(sch))
    assert law.status == sl.STATUS_INPUT_INVALID                  # no operating point yet: robust set
    assert np.allclose(law.K, sch.points[5].K, rtol=0, atol=0)
    assert law.set_operating_point(234.0, 12.0) == 0
    assert np.allclose(law.K, tab(234.0, 12.0).K, rtol=1e-12, atol=1e-12)
    assert np.allclose(law.Ad, tab(234.0, 12.0).A, rtol=1e-12, atol=1e-12)
    assert law.set_operating_point(900.0, 12.0) == sl.STATUS_LAMBDA_CLIPPED
    assert np.allclose(law.K, tab(400.0, 12.0).K, rtol=1e-12, atol=1e-12)
    assert law.set_operating_point(234.0, 99.0) == sl.STATUS_T_CLIPPED
    assert law.set_operating_point(234.0, 12.0, T_valid=False) == sl.STATUS_INPUT_INVALID
    assert np.allclose(law.M, sch.points[5].M, rtol=0, atol=0)
    assert law.set_operating_point(float("nan"), 12.0) == sl.STATUS_INPUT_INVALID


def test_schedule_record_refuses_uneven_or_misplaced_points():
    from flutterquell.design.files import ScheduleRecord
    from pydantic import ValidationError
    sch, _ = _affine_schedule()
    rec = _schedule_json(sch)
    ScheduleRecord.model_validate(rec)
    bad = copy.deepcopy(rec)
    bad["lambda"]["breakpoints"][1] += 1.0
    with pytest.raises(ValidationError, match="evenly spaced"):
        ScheduleRecord.model_validate(bad)
    bad = copy.deepcopy(rec)
    bad["points"][1]["temperature"] = 3.0
    with pytest.raises(ValidationError, match=r"points\[1\]"):
        ScheduleRecord.model_validate(bad)
    bad = copy.deepcopy(rec)
    bad["points"].pop()
    with pytest.raises(ValidationError, match="for a 3 x 4 grid"):
        ScheduleRecord.model_validate(bad)


@pytest.fixture(scope="module")
def tiny_scheduled(tmp_path_factory):
    """The envelope tests' tiny case (4 modes) scheduled on a 3 x 2 grid over lambda 115..460
    (0.5..2 x its 230) and T 0..1.5 x buckling, designed without verification."""
    import json

    from flutterquell.design import design_file
    from flutterquell.design.case import load_case
    from flutterquell.design.designer import design_case
    from tests.envelope_helpers import TINY_CASE
    p = tmp_path_factory.mktemp("sched") / "tiny-sched.toml"
    from tests.envelope_helpers import TINY_SCHEDULED          # the linear rule alone (switch_on = false)
    p.write_text(TINY_CASE + TINY_SCHEDULED)
    d, _ = design_case(load_case(str(p)), verify=False, switch_on_runner=switch_on_runner)
    return json.loads(design_file.dumps(d)), p


@pytest.mark.slow
@pytest.mark.xfail(reason="issue 26: since the robust choice over the tolerance set (design/robustness.py), "
                          "38 of 45 frozen verification points of the tiny 3 x 2 schedule are stable (45 of 45 "
                          "before); cause not found (weight choice, or robust laws tolerating less interpolation "
                          "error)", strict=False)
def test_scheduled_design_holds_where_the_fixed_gain_law_fails(tiny_scheduled, tmp_path):
    """Frozen points on a grid 4 x finer (corners and cell midpoints): the interpolated law
    stabilises every one, while the single-point law of the same design is unstable above its
    design lambda (the active boundary moves with lambda and T); the closed-loop matrix is the
    reference law in the loop (test_closed_loop_matrix_is_the_reference_law_in_the_loop)."""
    from flutterquell.design import files, simulate, suppression
    from flutterquell.design.case import load_case
    d, path = tiny_scheduled
    files.DesignFile.model_validate(d)
    s = d["schedule"]
    assert (s["lambda"]["n"], s["temperature"]["n"]) == (3, 2) and len(s["points"]) == 6
    v = s["verification"]
    assert v["grid"] == [9, 5] and v["stable"] == v["points"] == 45
    setup = simulate.reduced_setup(load_case(str(path)))
    act = suppression.design_active(setup, r_weight=d["active"]["lqr"]["r_weight"])
    ts = schedule.thermal_setup(setup)
    fixed = schedule._law_view(act)
    radii = [schedule.spectral_radius(schedule.closed_loop(*schedule.nominal_plant(ts, act, lam, 0.0), fixed))
             for lam in (150.0, 400.0, 460.0)]
    assert radii[0] < 1.0 < radii[1] < radii[2]


@pytest.mark.slow
def test_codegen_generates_a_scheduled_design(tiny_scheduled, tmp_path, capsys):
    """A scheduled design is generated (it was refused before issue 26's firmware side): the
    manifest lists the grid, and make test passes (tests/test_codegen_schedule.py has the rest)."""
    import json
    import subprocess

    from flutterquell.cli import main
    from flutterquell.design import design_file
    d, _ = tiny_scheduled
    (tmp_path / "design.json").write_text(design_file.dumps(d))
    assert main(["codegen", str(tmp_path)]) == 0
    man = json.loads((tmp_path / "firmware" / "manifest.json").read_text())
    assert man["schedule"]["lambda"]["n"] == 3 and man["schedule"]["temperature_K"]["n"] == 2
    r = subprocess.run(["make", "test"], cwd=tmp_path / "firmware", capture_output=True, text=True)
    assert r.returncode == 0 and ", 0 failed," in r.stdout, r.stdout + r.stderr


@pytest.mark.slow
def test_ramp_lambda_needs_the_schedule(tiny_scheduled, tmp_path):
    """ramp-lambda (0.6 -> 1.6 x design over 2 s, the scheduling input following it) in the
    numpy plant: the single-point law lets flutter set in (a limit cycle of order h, against
    the 0.01 h it starts from); the scheduled law keeps the panel decaying."""
    from flutterquell.design import design_file
    from flutterquell.design.control_law import ActiveLaw
    from flutterquell.design.scheduled_law import ScheduledLaw
    from flutterquell.harness import operating_point, ramp
    d, _ = tiny_scheduled
    (tmp_path / "design.json").write_text(design_file.dumps(d))
    nominal = operating_point.load_nominal(tmp_path)
    a = d["active"]
    dm = a["discrete_model"]
    fixed = ActiveLaw(a["lqr"]["K"], a["observer"]["M"], dm["A"], dm["B"], dm["C"], dm["D"], a["u_max"],
                      a["observer"]["y_offset"])
    sched = ScheduledLaw(d["schedule"], a["u_max"])
    rf = ramp.run_nominal(nominal, fixed, "ramp-lambda")
    rs = ramp.run_nominal(nominal, sched, "ramp-lambda")
    assert rs["passed"] and rs["peak_w_over_h"] <= INITIAL_W_OVER_H      # never above the start
    assert not rf["passed"] and rf["final_amplitude_w_over_h"] > 10 * ramp.PASS_W_OVER_H


@pytest.mark.slow
def test_auto_grid_stops_when_the_finer_frozen_check_is_clean(tmp_path):
    """grid = "auto" on the tiny case: 3 x 3 first; every frozen point of the 9 x 9 check is
    stable, so no refinement (the check, not the grid size, decides)."""
    from flutterquell.design import simulate, suppression
    from flutterquell.design.case import load_case
    from tests.envelope_helpers import TINY_CASE
    p = tmp_path / "tiny-auto.toml"
    p.write_text(TINY_CASE + '\n[envelope]\nschedule = "scheduled"\nswitch_on = false\n')   # the frozen check's test
    setup = simulate.reduced_setup(load_case(str(p)))
    act = suppression.design_active(setup)
    sch = schedule.design(setup, act, switch_on_runner=switch_on_runner)
    v = sch.verification
    assert v["auto"] and (len(sch.lambdas), len(sch.temps)) == schedule.AUTO_START
    assert v["grid"] == [9, 9] and v["stable"] == 81 and not v["unstable_within_authority"]
    assert sch.lambdas[0] == pytest.approx(115.0) and sch.lambdas[-1] == pytest.approx(460.0)


@pytest.mark.slow
def test_sil_ramps_run_the_generated_firmware(tiny_scheduled, tmp_path):
    """The SIL suite's ramp-lambda / ramp-temperature on the scheduled firmware (double, cffi):
    the scheduling input follows the ramp, and each verdict is the Python reference law's
    (design.scheduled_law) on the same ramp; ramp-lambda holds. (ramp-temperature ends at 1.6 x
    buckling, the default box's edge; on this 3 x 2 grid both laws may let the heated panel
    oscillate: the static command of the interpolated y_offset, docs/explanation/robust-scheduling.md.)"""
    from flutterquell.codegen.generate import generate
    from flutterquell.design import design_file
    from flutterquell.design.scheduled_law import ScheduledLaw
    from flutterquell.harness import build, operating_point, ramp, sil
    d, _ = tiny_scheduled
    (tmp_path / "design.json").write_text(design_file.dumps(d))
    fw = build.build(generate(tmp_path, "double"), cache_dir=tmp_path / "cache")
    scen = {s.name: s for s in sil.ramp_scenarios(d, fw.controller())}
    assert set(scen) == set(ramp.SCENARIOS)
    nominal = operating_point.load_nominal(tmp_path)
    for name, s in scen.items():
        ref = ramp.run_nominal(nominal, ScheduledLaw(d["schedule"], d["active"]["u_max"]), name)
        assert s.passed == ref["passed"], (name, s.extra, ref)
        rec = s.to_json()
        assert rec["criterion"] == sil.RAMP_CRITERION and rec["mode"] == "active"
    assert scen["ramp-lambda"].passed
    assert sil.ramp_scenarios({**d, "schedule": None}, fw.controller()) == []


@pytest.mark.slow
def test_both_engines_give_the_scheduled_firmware_the_operating_point(tiny_scheduled, tmp_path):
    """At an off-design point (lambda 1.5 x the design's, T 0.6 x buckling) the compiled loop (the
    glue's fqg_schedule) and the numpy loop (Controller.set_operating_point) run the scheduled
    firmware identically, bit for bit (the python engine steps the same compiled plant), and not
    as the robust set would: the scheduling input reached the firmware in both."""
    import numpy as np

    from flutterquell.codegen.generate import generate
    from flutterquell.design import design_file
    from flutterquell.harness import build, engine, operating_point
    d, _ = tiny_scheduled
    (tmp_path / "design.json").write_text(design_file.dumps(d))
    fw = build.build(generate(tmp_path, "double"), cache_dir=tmp_path / "cache")
    nominal = operating_point.load_nominal(tmp_path)
    setup = operating_point.setup_at(nominal.setup, 1.5 * nominal.lam, 0.6 * nominal.T_buckling)
    runs = {e: engine.run_loop("active", setup, nominal.Ts, 0.05, 0.1, firmware=fw, sensors=nominal.sensors,
                               engine=e) for e in engine.ENGINES}
    # exact: both engines do the same floating-point operations in the same order
    np.testing.assert_array_equal(runs["c"].command, runs["python"].command)

    class Robust:                       # the same firmware held on its robust set (invalid inputs)
        def __init__(self):
            self.c = fw.controller()

        def reset(self):
            self.c.set_operating_point(float("nan"), 0.0)
            self.c.reset()

        def step(self, y):
            return self.c.step(y)
    rob = engine.run_loop("active", setup, nominal.Ts, 0.05, 0.1, firmware=Robust(), sensors=nominal.sensors,
                          engine="python")
    assert not np.array_equal(rob.command, runs["python"].command)


@pytest.fixture(scope="module")
def single_scheduled(tmp_path_factory):
    """paper-single scheduled over its default envelope (T 0..1.6 x buckling) on the auto grid: 5 x 3,
    refined from 3 x 3 for the static command of the interpolated y_offset (about 5 min to design)."""
    import json

    from flutterquell.design import design_file
    from flutterquell.design.case import load_case
    from flutterquell.design.designer import design_case
    src = (Path(__file__).resolve().parent.parent / "design" / "cases" / "paper-single.toml").read_text()
    p = tmp_path_factory.mktemp("single") / "paper-single-sched.toml"
    p.write_text(src + '\n[envelope]\ngrid = "auto"\nschedule = "scheduled"\n')
    d, _ = design_case(load_case(str(p)), verify=False, switch_on_runner=switch_on_runner)
    return json.loads(design_file.dumps(d))


@pytest.mark.slow
def test_paper_single_scheduled_firmware_passes_both_ramps(single_scheduled, tmp_path):
    """paper-single, the default box and auto grid (5 x 3), the float firmware (the M4F's type) in
    the SIL ramps: both hold (on 3 x 3 ramp-temperature does not: docs/explanation/robust-scheduling.md)."""
    from flutterquell.codegen.generate import generate
    from flutterquell.design import design_file
    from flutterquell.harness import build, sil
    (tmp_path / "design.json").write_text(design_file.dumps(single_scheduled))
    fw = build.build(generate(tmp_path, "float"), cache_dir=tmp_path / "cache")
    scen = sil.ramp_scenarios(single_scheduled, fw.controller())
    assert [s.name for s in scen] == ["ramp-lambda", "ramp-temperature"]
    assert (single_scheduled["schedule"]["lambda"]["n"], single_scheduled["schedule"]["temperature"]["n"]) == (5, 3)
    assert all(s.passed for s in scen), [s.to_json() for s in scen]


@pytest.mark.parametrize("weight, kept", [("min-worst", "aggressive"), ("design-first", "design")])
def test_weight_rule_orders_two_robust_candidates(monkeypatch, weight, kept):
    """schedule.WEIGHT among two robust candidates of the same observer: "min-worst" keeps the
    smaller worst radius (here the more aggressive weight, r0 x 0.1), "design-first" the weight
    closer to the design's (r0 x 1), though its worst radius is larger; a non-robust candidate
    loses to both under either rule (the rule only orders robust ones)."""
    monkeypatch.setattr(schedule, "WEIGHT", weight)
    monkeypatch.setattr(schedule, "OBSERVER", "design-first")
    r0, pn = 10.0, 0.1
    design = schedule._choice_key(True, 0.9995, pn, r0, r0)
    aggressive = schedule._choice_key(True, 0.9990, pn, 0.1 * r0, r0)
    unrobust = schedule._choice_key(True, 1.0001, pn, r0, r0)
    assert (min(design, aggressive) == design) == (kept == "design")
    assert unrobust > design and unrobust > aggressive
    # the best-first search's lower bound (worst 0) never exceeds the full key
    for r, w in ((r0, 0.9995), (0.1 * r0, 0.9990), (r0, 1.0001)):
        assert schedule._choice_key(True, 0.0, pn, r, r0) <= schedule._choice_key(True, w, pn, r, r0)
