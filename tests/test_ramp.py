"""Ramp scenarios (harness/ramp.py) and why one fails: the static command of a law for a reading
bias (design.schedule.static_command), the departure of the panel, and the diagnosis of a failed
ramp-temperature on the committed paper-single design (issue 26)."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from flutterquell.design import schedule
from flutterquell.design.control_law import ActiveLaw
from flutterquell.harness import ramp

REPO = Path(__file__).resolve().parent.parent


def test_static_command_of_a_scalar_loop_is_the_closed_form():
    """Scalar plant x+ = a x + b u, y = c x + beta, the law's model the plant's, gains k and m.
    Steady state: x = b u / (1 - a), xp = (a - b k) xh, xh = xp (1 - m c) + m c x + m beta, u = -k xh,
    so u = -k m beta / (1 - (a - b k)(1 - m c) + m c b k / (1 - a))."""
    a, b, c, k, m, beta = 0.9, 0.5, 1.0, 0.8, 0.6, 0.01
    law = schedule._Tables(*(np.array([[v]]) for v in (a, b, c, 0.0, k, m)))
    expected = -k * m * beta / (1.0 - (a - b * k) * (1.0 - m * c) + m * c * b * k / (1.0 - a))
    u = schedule.static_command(law.A, law.B, law.C, law.D, law, [beta])
    assert u.shape == (1,)
    # one 3 x 3 solve against a closed form: rounding only (relative 1e-12)
    assert u[0] == pytest.approx(expected, rel=1e-12)


def test_static_command_is_the_step_by_step_law_at_steady_state():
    """A 4-state plant that differs from the law's model, readings offset by a constant bias: the
    reference law (design.control_law) stepped until steady state settles on static_command."""
    rng = np.random.default_rng(5)
    nx = 4
    A = np.diag(rng.uniform(0.3, 0.7, nx)) + 0.03 * rng.standard_normal((nx, nx))
    B, C = rng.standard_normal((nx, 1)), rng.standard_normal((2, nx))
    D = 0.1 * rng.standard_normal((2, 1))
    law = schedule._Tables(A, B, C, D, 0.1 * rng.standard_normal((1, nx)), 0.1 * rng.standard_normal((nx, 2)))
    Ap, Bp, Cp, Dp = A + 0.01 * rng.standard_normal(A.shape), 1.1 * B, 0.9 * C, 1.2 * D
    assert schedule.spectral_radius(schedule.closed_loop(Ap, Bp, Cp, Dp, law)) < 0.9
    bias, y_off = np.array([0.3, -0.2]), np.array([1.0, 2.0])
    ref = ActiveLaw(law.K, law.M, law.A, law.B, law.C, law.D, u_max=1e9, y_offset=y_off)
    x, u = np.zeros(nx), np.zeros(1)
    for _ in range(600):                          # radius < 0.9: 0.9^600 ~ 1e-27 of the transient left
        u = ref.step(Cp @ x + Dp @ u + y_off + bias)
        x = Ap @ x + Bp @ u
    assert schedule.static_command(Ap, Bp, Cp, Dp, law, bias) == pytest.approx(u, rel=1e-10)


def test_static_command_of_an_unstable_loop_is_nan():
    a = schedule._Tables(*(np.array([[v]]) for v in (1.2, 0.1, 1.0, 0.0, 0.0, 0.5)))
    assert np.isnan(schedule.static_command(a.A, a.B, a.C, a.D, a, [0.01])[0])


def _history(Ts=1e-4, t_end=2.0, t_grow=1.2):
    """w (w/h): the 0.01 h start decaying, a static (buckled) shift of -0.3 h at 0.6 s, then from
    t_grow a 100 Hz sine growing by 5/s from 0.002 h; u: a held 0.4 (a static command)."""
    t = np.arange(1, int(round(t_end / Ts)) + 1) * Ts
    w = 0.01 * np.exp(-20.0 * t) * np.cos(2 * np.pi * 100 * t) - 0.3 * (t >= 0.6)
    grow = t >= t_grow
    w = w + grow * 0.002 * np.exp(5.0 * (t - t_grow)) * np.sin(2 * np.pi * 100 * (t - t_grow))
    return t, w, np.full(len(t), 0.4)


def test_departure_is_where_the_oscillation_regrows_not_a_static_shift():
    """The growing sine's half peak-to-peak reaches 0.01 h at t_grow + ln(5)/5 = 1.522 s (found
    within one 10 ms window); the static shift at 0.6 s is no departure (a run that ends before
    the sine has none); the command before is the held 0.4 (mean), with no oscillation."""
    Ts = 1e-4
    t, w, u = _history(Ts)
    d = ramp.departure(t, w, u, Ts)
    assert abs(d["t_s"] - (1.2 + np.log(5.0) / 5.0)) <= ramp.SEGMENT_S
    assert d["command_mean"][0] == pytest.approx(0.4, rel=1e-12) and d["command_half_pp"][0] == 0.0
    assert ramp.departure(*_history(Ts, t_end=1.1), Ts) is None


@pytest.mark.slow
def test_paper_single_ramp_temperature_says_why_it_fails():
    """The committed paper-single schedule in ramp-temperature (0.6 -> 1.6 x 19.2 K at lambda 290):
    the panel departs inside the grid where the law's static command -- its answer to the
    interpolated y_offset's error, a linear prediction -- reaches u_max: the nonlinear departure
    lies within 0.05 x T_buckling of the linear crossing (u_s = 1) and its command just before
    has a mean near u_max with little oscillation (a static saturation, not a dynamic instability:
    the frozen loop there is stable). At the end point (1.6 x, clipped to the grid's 1.5 x) the law
    in use is unstable while a law within u_max stabilises it: the verdict says so."""
    from flutterquell.design.scheduled_law import ScheduledLaw
    from flutterquell.harness import operating_point
    nominal = operating_point.load_nominal(REPO / "firmware_c" / "generated" / "paper-single")
    d = nominal.design
    o = ramp.run_nominal(nominal, ScheduledLaw(d["schedule"], d["active"]["u_max"]), "ramp-temperature")
    assert not o["passed"] and o["final_amplitude_w_over_h"] > 10 * ramp.PASS_W_OVER_H
    g = o["diagnosis"]
    Tb = nominal.T_buckling
    # the linear crossing of u_s = u_max along the ramp, found here by bisection on T
    law = ScheduledLaw(d["schedule"], d["active"]["u_max"])

    def u_s(f):
        (Ad, Bd, C, D), y_s = schedule.nominal_point(nominal.setup, nominal.Ts, nominal.sensors, nominal.lam, f * Tb)
        law.set_operating_point(nominal.lam, f * Tb)
        return schedule.static_command(Ad, Bd, C, D, law, y_s - law.y_offset)[0] - d["active"]["u_max"]
    lo, hi = 1.0, 1.5
    assert u_s(lo) < 0 < u_s(hi)
    for _ in range(12):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if u_s(mid) < 0 else (lo, mid)
    f_dep = g["departure"]["temperature_K"] / Tb
    assert abs(f_dep - 0.5 * (lo + hi)) <= 0.05, (f_dep, lo, hi)
    assert g["at_departure"]["schedule_status"] == 0 and g["at_departure"]["spectral_radius"] < 1.0
    assert g["departure"]["command_mean"][0] > 0.8 and g["departure"]["command_half_pp"][0] < 0.2
    assert g["outside_grid"]["temperature_K"] > d["schedule"]["temperature"]["hi"]
    assert g["at_end"]["schedule_status"] & 2 and g["at_end"]["spectral_radius"] > 1.0
    assert g["within_authority"] and g["end_authority_peak"] <= d["active"]["u_max"]
    assert "within authority" in g["text"] and "inside the grid" in g["text"]


def test_the_default_box_holds_the_products_own_ramps_and_the_envelope(tmp_path):
    """The schedule's default [envelope] box (tiny case, unheated: T scaled by its buckling
    amplitude) holds every operating point ramp-lambda and ramp-temperature pass through, and
    the box of ``flutterquell envelope`` (lambda 0.5..2 x, T 0..1.5 x): a ramp never runs on a
    law clipped at a grid edge."""
    from types import SimpleNamespace

    from flutterquell.design import simulate
    from flutterquell.design.case import load_case
    from flutterquell.harness import envelope
    from tests.envelope_helpers import TINY_CASE
    p = tmp_path / "tiny.toml"
    p.write_text(TINY_CASE + '\n[envelope]\nschedule = "scheduled"\n')
    ts = schedule.thermal_setup(simulate.reduced_setup(load_case(str(p))))
    bx = schedule.box(ts)
    lam0 = float(ts.case.flow.lambda_)
    for name in ramp.SCENARIOS:
        lam_t, T_t = ramp.schedule_of(name, lam0, bx.T_buckling, 0.0)
        for t in np.linspace(0.0, ramp.RAMP_S + ramp.HOLD_S, 251):
            assert bx.lam[0] <= lam_t(t) <= bx.lam[1] and bx.temperature[0] <= T_t(t) <= bx.temperature[1], (name, t)
    (l0, l1, _), (t0, t1, _) = envelope.default_grids(SimpleNamespace(lam=lam0, T_case=0.0, T_buckling=bx.T_buckling))
    assert bx.lam[0] <= l0 and l1 <= bx.lam[1] and bx.temperature[0] <= t0 and t1 <= bx.temperature[1]
    # the ramp ends on the box's edge: 1.6 x buckling (issue 26's ramp), not beyond
    assert ramp.schedule_of("ramp-temperature", lam0, bx.T_buckling, 0.0)[1](ramp.RAMP_S) == \
        pytest.approx(bx.temperature[1], rel=1e-15)


def test_frozen_check_lists_the_points_whose_static_command_saturates():
    """schedule.verify on a 2 x 2 grid of the scalar loop above (every corner's y_offset 0.1) with
    plants whose static reading is 0.1 + 0.2 lambda T: the interpolated offset's error is 0.2 lambda T,
    the static command -0.15 x that (the closed form: k m / 3.2 with a, b, c, k, m = 0.9, 0.5, 1,
    0.8, 0.6). With u_max = 0.02 the points with 0.03 lambda T >= 0.02 saturate: on the 5 x 5
    check grid (0, 0.25, .., 1), (0.75, 1), (1, 0.75), (1, 1); the worst is 0.03 at (1, 1)."""
    from types import SimpleNamespace
    one = {k: np.array([[v]]) for k, v in zip("ABCDKM", (0.9, 0.5, 1.0, 0.0, 0.8, 0.6))}
    pts = [schedule.PointLaw(lam, T, *(one[k] for k in "ABCDKM"), np.full(1, 0.1), np.zeros(1), 1.0, True,
                             0.5, 0.5, 0.0) for lam in (0.0, 1.0) for T in (0.0, 1.0)]
    sch = schedule.Schedule(np.array([0.0, 1.0]), np.array([0.0, 1.0]), "sine", pts, 0)
    g = np.linspace(0.0, 1.0, 5)
    plants = {(float(lam), float(T)): ((one["A"], one["B"], one["C"], one["D"]), np.array([0.1 + 0.2 * lam * T]))
              for lam in g for T in g}
    v = schedule.verify(None, SimpleNamespace(Ts=1e-4, sensors=[], u_max=0.02), sch, plants=plants)
    assert v["stable"] == 25 and v["grid"] == [5, 5]
    assert [(p[0], p[1]) for p in v["static_command_saturates"]] == [(0.75, 1.0), (1.0, 0.75), (1.0, 1.0)]
    assert v["worst_static_command"] == pytest.approx(0.03, rel=1e-12)
    assert "3 of 25 frozen points" in schedule.static_warning(v, 0.02)
