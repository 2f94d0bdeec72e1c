"""The fast schedule design (design/schedule.py: candidates best-first, gains designed on demand,
batched peak command) keeps exactly the law the straightforward evaluation keeps
(tests/schedule_reference.py: every candidate a full single-point design, judged in full)."""
from __future__ import annotations

import numpy as np
import pytest

from flutterquell.design import robustness, schedule
from tests import schedule_reference as reference


@pytest.fixture(scope="module")
def tiny(tmp_path_factory):
    """The envelope tests' tiny case (4 modes) with the schedule's thermal load case, its design,
    box and tolerance set (2 ply-angle projections of the 6 x 6 mesh)."""
    from flutterquell.design import simulate, suppression
    from flutterquell.design.case import load_case
    from tests.envelope_helpers import TINY_CASE
    p = tmp_path_factory.mktemp("speed") / "tiny.toml"
    p.write_text(TINY_CASE)
    ts = schedule.thermal_setup(simulate.reduced_setup(load_case(str(p))))
    act = suppression.design_active(ts)
    return ts, act, schedule.box(ts), robustness.tolerance_set(ts, act.sensors)


def test_batched_peak_command_is_the_step_by_step_loop():
    """Stable loops of different decay and one unstable loop, at once: each peak is the one the
    4000-step loop finds (the same products in the same order), the unstable one inf."""
    from types import SimpleNamespace
    rng = np.random.default_rng(7)
    rom = SimpleNamespace(h=1e-3, w_peak=np.array([2.0]))
    Phis = []
    for rho in (0.5, 0.9, 0.999, 1.01):
        Q = np.linalg.qr(rng.standard_normal((6, 6)))[0]
        Phis.append(Q @ np.diag(rho * np.linspace(0.3, 1.0, 6)) @ Q.T + 0.01 * rng.standard_normal((6, 6)))
    got = schedule.peak_commands(np.array(Phis), rom, 1)
    want = [reference.peak_command(P, rom, 1) for P in Phis]
    assert np.isinf(want[-1]) and np.isinf(got[-1])
    # exact: the batched product of each loop is the same matrix-vector product, in the same order
    assert np.array_equal(got, np.array(want))


def _same_law(a, b) -> None:
    assert (a.r_weight, a.process_noise_fraction, a.law) == (b.r_weight, b.process_noise_fraction, b.law)
    for k in ("A", "B", "C", "D", "K", "M", "y_offset", "q_s"):
        # exact: the same Riccati solves of the same matrices (the fast design does not approximate)
        assert np.array_equal(getattr(a, k), getattr(b, k)), k
    # exact: the same eigenvalue calls on the same closed loops; the maximum does not depend on order
    assert (a.rho_nominal, a.rho_worst, a.rho_open, a.within_authority) == \
        (b.rho_nominal, b.rho_worst, b.rho_open, b.within_authority)
    # exact: the same products, in the same order
    assert a.peak_command_ratio == b.peak_command_ratio


@pytest.mark.parametrize("observer, choice, weight", [("design-first", "min-worst", "min-worst"),
                                                      ("min-worst", "min-worst", "min-worst"),
                                                      ("fastest", "design-weight", "min-worst"),
                                                      ("design-first", "min-worst", "design-first")])
def test_fast_point_design_keeps_the_straightforward_choice(tiny, monkeypatch, observer, choice, weight):
    """Three points of the tiny case's box (the low-lambda cold corner, the middle, and the hot
    high-lambda corner where no candidate is robust), under each choice rule (:data:`schedule.WEIGHT`
    "design-first" included): the same law
    (weight, process noise, kind, tables) as every candidate designed and judged in full.
    PEAK_STEPS 400 for time (both evaluations read it)."""
    ts, act, bx, tset = tiny
    monkeypatch.setattr(schedule, "PEAK_STEPS", 400)
    monkeypatch.setattr(schedule, "OBSERVER", observer)
    monkeypatch.setattr(schedule, "CHOICE", choice)
    monkeypatch.setattr(schedule, "WEIGHT", weight)
    r0, u_max = float(act.lqr.weights.r_weight), float(act.u_max)
    for lam, T in ((bx.lam[0], 0.0), (0.5 * (bx.lam[0] + bx.lam[1]), 0.5 * bx.temperature[1]),
                   (bx.lam[1], bx.temperature[1])):
        _same_law(schedule.design_point(ts, lam, T, r0, u_max, tset),
                  reference.design_point(ts, lam, T, r0, u_max, tset))


def test_fast_point_design_switches_off_where_the_reference_does(tiny, monkeypatch):
    """The do-no-harm branch (test_robustness's patch wired the other way round and 100 x
    stronger: no candidate is robust, the stable panel's law is off), both ways."""
    import copy
    ts, act, _, _ = tiny
    monkeypatch.setattr(schedule, "PEAK_STEPS", 400)
    flipped = copy.deepcopy(ts.rom)
    flipped.V_max = -100.0 * flipped.V_max
    bad = robustness.ToleranceSet([robustness.Variant(flipped, 1.0, 1.0)])
    r0, u_max = float(act.lqr.weights.r_weight), float(act.u_max)
    fast = schedule.design_point(ts, 115.0, 0.0, r0, u_max, bad)
    assert fast.law == "off"
    _same_law(fast, reference.design_point(ts, 115.0, 0.0, r0, u_max, bad))


@pytest.mark.slow
def test_fast_grid_is_the_straightforward_grid(tiny):
    """Every point of the tiny case's 3 x 3 grid at the design's settings (4000 steps)."""
    ts, act, bx, tset = tiny
    r0, u_max = float(act.lqr.weights.r_weight), float(act.u_max)
    for lam in np.linspace(*bx.lam, 3):
        for T in np.linspace(*bx.temperature, 3):
            _same_law(schedule.design_point(ts, lam, T, r0, u_max, tset),
                      reference.design_point(ts, lam, T, r0, u_max, tset))


def test_thermal_load_case_added_to_the_basis_is_the_full_reduction():
    """schedule.thermal_setup adds the sine field to the design's reduced model without
    reducing again (modal.with_load_cases): every term equals a reduction from scratch with
    the sine load case (modal.reduce), bit for bit, and the sensor rows are kept."""
    import tomllib
    from dataclasses import fields

    from flutterquell.design import loads, modal, simulate
    from flutterquell.design.case import case_from_dict
    from tests.envelope_helpers import TINY_CASE
    setup = simulate.reduced_setup(case_from_dict(tomllib.loads(TINY_CASE), source="tiny.toml"))
    cases = loads.load_cases(setup.model, "sine")
    full = modal.reduce(setup.model, setup.modes, setup.basis, cases)
    fast = schedule.thermal_setup(setup).rom
    assert fast.thermal_index is not None and fast.load_names == full.load_names
    for f in fields(full):
        a, b = getattr(full, f.name), getattr(fast, f.name)
        if isinstance(a, np.ndarray):
            # exact: the same operations on the same arrays
            assert np.array_equal(a, b), f.name
    assert set(setup.rom.sensor_rows) <= set(fast.sensor_rows)


@pytest.mark.parametrize("seed", range(6))
def test_most_robust_gain_set_is_the_one_every_comparison_finds(seed):
    """Random grids of plants and laws (some laws stabilise few points, ties in the count):
    the pruned search keeps the set the full comparison of every set on every point keeps."""
    from types import SimpleNamespace
    rng = np.random.default_rng(seed)
    nx, m, p = 4, 1, 2
    pts = []
    for _ in range(7):
        A = np.diag(rng.uniform(0.6, 1.02, nx)) + 0.05 * rng.standard_normal((nx, nx))
        pts.append(SimpleNamespace(A=A, B=rng.standard_normal((nx, m)), C=rng.standard_normal((p, nx)),
                                   D=0.1 * rng.standard_normal((p, m)), K=0.3 * rng.standard_normal((m, nx)),
                                   M=0.3 * rng.standard_normal((nx, p))))
    assert schedule.most_robust(None, pts, 1e-4) == reference.most_robust(pts)
