"""The one response classifier (design/response.py): verdicts from the fitted trend.

Expected values are closed forms: a damped sine's amplitude ratio per cycle is
exp(-2 pi zeta / sqrt(1 - zeta^2)); a sine of constant amplitude has ratio 1.
"""
import numpy as np
import pytest

from flutterquell.design import response

F = 100.0                      # Hz
DT = 1e-4                      # s, 100 samples per cycle


def _damped(zeta, t_end, a0=0.5, mean=0.0):
    t = np.arange(0.0, t_end, DT)
    wn = 2 * np.pi * F / np.sqrt(1 - zeta ** 2)
    return t, mean + a0 * np.exp(-zeta * wn * t) * np.sin(2 * np.pi * F * t)


@pytest.mark.parametrize("zeta", [0.002, 0.02, -0.001])
def test_growth_per_cycle_matches_the_closed_form(zeta):
    t, y = _damped(zeta, 0.6)
    v = response.classify(t, y)
    expected = np.exp(-2 * np.pi * zeta / np.sqrt(1 - zeta ** 2))
    # per-cycle half peak-to-peak of a sampled damped sine: the sampling (100 per cycle) and the
    # mean removal bias the ratio by far less than 1e-4
    assert v.growth_per_cycle == pytest.approx(expected, abs=1e-4)
    assert v.state == ("decay" if zeta > 0 else "lco")
    assert v.growing == (zeta < 0)


def test_a_steady_oscillation_about_a_static_deflection_is_lco():
    t, y = _damped(0.0, 0.5, a0=0.3, mean=-0.5)
    v = response.classify(t, y)
    assert v.state == "lco" and v.growth_per_cycle == pytest.approx(1.0, abs=1e-6)
    assert v.mean_w_over_h == pytest.approx(-0.5, abs=1e-3)


def test_a_tiny_growing_response_is_not_decay():
    """Issue #30: 3.5e-16 h growing to 4e-8 h (closed-loop spectral radius > 1) is no decay."""
    zeta = -np.log(4e-8 / 3.5e-16) / (2 * np.pi * F * 0.9)
    t, y = _damped(zeta, 0.9, a0=3.5e-16)
    v = response.classify(t, y)
    assert v.state == "lco" and v.growing


def test_the_linear_radius_decides_where_the_response_is_tiny():
    t, y = _damped(0.0, 0.3, a0=1e-9)
    assert response.classify(t, y, linear_radius=0.9999).state == "decay"
    assert response.classify(t, y, linear_radius=1.0005).state == "lco"


def test_decay_to_round_off_is_decay():
    t, y = _damped(0.05, 0.6)          # 0.5 h down to ~1e-40, then exactly representable noise
    y = y + 1e-16 * np.sin(2 * np.pi * 37 * t + 0.3)
    assert response.classify(t, y).state == "decay"


def _settling(t_end):
    """An oscillation settling onto a 0.2 h limit cycle from 0.5 h (time constant 0.4 s)."""
    t = np.arange(0.0, t_end, DT)
    return t, (0.2 + 0.3 * np.exp(-t / 0.4)) * np.sin(2 * np.pi * F * t)


def _irregular(t_end, seed=1):
    """A chaotic-like oscillation: each cycle's amplitude drawn in 1.45 h +- 15 %."""
    rng = np.random.default_rng(seed)
    t = np.arange(0.0, t_end, DT)
    amp = 1.45 * (1 + 0.15 * rng.uniform(-1, 1, int(t_end * F) + 2))
    return t, amp[(t * F).astype(int)] * np.sin(2 * np.pi * F * t)


@pytest.mark.parametrize("make", [_settling, _irregular])
def test_the_verdict_does_not_change_when_the_run_is_longer(make):
    """Issue #31 item 5: the same response at --tend 1.5 and --tend 4 has one state."""
    states = {response.classify(*make(t_end)).state for t_end in (1.5, 4.0)}
    assert states == {"lco"}


def test_divergence_and_a_stopped_run():
    t = np.arange(0.0, 0.1, DT)
    assert response.classify(t, 30 * np.sin(2 * np.pi * F * t)).state == "divergent"
    assert response.classify(t, np.sin(t), diverged="Newton failed").state == "divergent"


def test_a_decay_that_disagrees_with_its_amplitude_is_refused():
    t, y = _damped(0.02, 0.6)
    v = response.classify(t, y)
    assert response.check(v, v.amplitude_w_over_h) is v
    with pytest.raises(response.ResponseBug):
        response.check(v, 1.085)                   # "decay" at 1.085 h after a 0.5 h start
    v.growth_per_cycle = 1.01
    with pytest.raises(response.ResponseBug):
        response.check(v)


def test_a_record_too_short_to_judge_is_not_a_decay_the_amplitude_contradicts():
    """A few cycles of decay (the "too short" verdict) with an amplitude, measured over a longer
    window than the record (e.g. the last ten cycles reaching back before the switch-on), above every
    cycle of it: too short to judge, so "lco" with a note, not an internal error; a fitted decay that
    disagrees so is still refused (the test above)."""
    t, y = _damped(0.05, 0.05)                     # 5 cycles: fewer than a fit needs
    v = response.classify(t, y)
    assert v.method == "too short" and v.state == "decay"
    v = response.check(v, 1.085)
    assert v.state == "lco" and any("too short to judge" in n for n in v.notes)


def test_a_two_rate_decay_is_still_decay():
    """Two modes decaying at different rates (4 and 0.3 1/s: the fast one gone first) slow the decay down but
    head for zero, not for a limit cycle."""
    t = np.arange(0.0, 1.5, DT)
    y = (1.0 * np.exp(-4 * t) + 0.05 * np.exp(-0.3 * t)) * np.sin(2 * np.pi * F * t)
    assert response.classify(t, y).state == "decay"


# --- "decay" means decaying: a fit must explain the amplitudes (issue 30, session 8) ---------

def _per_cycle(amp):
    """A sine at F whose k-th cycle has amplitude ``amp[k]`` (w/h)."""
    t = np.arange(0.0, len(amp) / F, DT)
    return t, amp[np.minimum((t * F).astype(int), len(amp) - 1)] * np.sin(2 * np.pi * F * t)


def _well_hopping(seed, n=400, p=0.03):
    """A buckled panel hopping between its wells, as recorded at paper-dual (725, 29.9 K): cycle
    amplitudes 1.6 h (cross-well) or 0.4 h (in-well), +-20 %, switching with probability ``p``
    per cycle: a sustained irregular oscillation with no trend at all."""
    rng = np.random.default_rng(seed)
    s, st = np.empty(n), 1.0
    for k in range(n):
        st = 1.0 - st if rng.uniform() < p else st
        s[k] = st
    return _per_cycle(np.where(s > 0, 1.6, 0.4) * (1 + 0.2 * rng.uniform(-1, 1, n)))


def test_a_well_hopping_oscillation_is_never_decay():
    """Runs of cross-well and in-well cycles make the last stretch's fit of log a_k happen to
    slope down beyond twice its (independent-residual) standard error in about a quarter of the
    realisations; its scatter (~0.6 nats) is larger than that fall, so it is an irregular lco."""
    irregular = 0
    for seed in range(100):
        v = response.classify(*_well_hopping(seed))
        assert v.state == "lco", (seed, v)
        irregular += any("irregular" in n for n in v.notes)
    assert irregular >= 10          # the fits that slope down significantly: 24 of these 100


def test_a_limit_cycle_with_noise_is_lco():
    rng = np.random.default_rng(7)
    t, y = _per_cycle(0.8 * (1 + 0.1 * rng.uniform(-1, 1, 300)))
    y = y + 1e-3 * rng.standard_normal(len(y))
    assert response.classify(t, y).state == "lco"


def test_a_chaotic_duffing_oscillator_is_lco():
    """The forced two-well Duffing oscillator x'' + 0.3 x' - x + x^3 = 0.5 cos(1.2 t) is chaotic
    (Guckenheimer & Holmes, Nonlinear Oscillations, 1983, sec. 2.2; Moon's buckled beam): a
    sustained motion, whatever its start."""
    from scipy.integrate import solve_ivp
    for x0 in (1.0, -0.3):
        t = np.arange(0.0, 2000.0, 2 * np.pi / 1.2 / 50)
        s = solve_ivp(lambda _, q: [q[1], -0.3 * q[1] + q[0] - q[0] ** 3 + 0.5 * np.cos(1.2 * _)],
                      (0.0, t[-1]), [x0, 0.0], t_eval=t, rtol=1e-7, atol=1e-9)
        assert response.classify(s.t, s.y[0]).state == "lco"


def test_a_slowly_settling_noisy_limit_cycle_is_lco():
    rng = np.random.default_rng(5)
    k = np.arange(400)
    assert response.classify(*_per_cycle((0.2 + 0.3 * np.exp(-k / 80)) *
                                         (1 + 0.02 * rng.uniform(-1, 1, 400)))).state == "lco"


@pytest.mark.parametrize("g", [0.003, 0.01, 0.03])
def test_a_noisy_slow_decay_is_still_decay(g):
    """Amplitudes exp(-g k) +-10 %: the fall over the last stretch (>= 0.45 nats) far exceeds
    the ~0.06 nats scatter, so the rule keeps a real decay, however slow."""
    for seed in range(20):
        rng = np.random.default_rng(seed)
        v = response.classify(*_per_cycle(0.5 * np.exp(-g * np.arange(300)) * (1 + 0.1 * rng.uniform(-1, 1, 300))))
        assert v.state == "decay" and v.growth_per_cycle == pytest.approx(np.exp(-g), abs=2e-3)


def test_a_decaying_two_mode_beat_is_decay():
    """Two modes (100 and 108 Hz, amplitude ratio 0.5, both zeta 0.005): the beat scatters the
    cycle amplitudes by ~0.35 nats, the decay falls by 1.4 nats over the stretch."""
    t = np.arange(0.0, 1.0, DT)
    y = np.exp(-0.005 * 2 * np.pi * F * t) * (np.sin(2 * np.pi * F * t) + 0.5 * np.sin(2 * np.pi * 108 * t + 0.4))
    v = response.classify(t, y)
    assert v.state == "decay"
    # the envelope of the beat decays at the modes' own rate: exp(-2 pi zeta) per 100 Hz cycle
    assert v.growth_per_cycle == pytest.approx(np.exp(-2 * np.pi * 0.005), abs=0.01)


def test_a_decay_the_fit_does_not_explain_is_refused():
    v = response.classify(*_well_hopping(0))
    v.state = "decay"                              # what the rule without the scatter test said
    with pytest.raises(response.ResponseBug, match="does not explain"):
        response.check(v)


def _recorded(lam, T):
    """paper-dual's uncontrolled panel at (lam, T), as the envelope's worker runs it (the
    compiled loop, patches short-circuited until the switch-on, one BLAS thread: a chaotic
    response is another one with other last bits)."""
    from pathlib import Path

    from flutterquell.design import suppression
    from flutterquell.harness import cluster, do_no_harm, engine, operating_point
    folder = Path(__file__).resolve().parents[1] / "firmware_c" / "generated" / "paper-dual"
    nominal, fw = cluster.materialise(cluster.payload(folder))
    with cluster.single_thread():
        s = operating_point.setup_at(nominal.setup, lam, T)
        sc = suppression.scenario(s, nominal.Ts)
        lin = do_no_harm.linear_at(nominal, lam, T)
        (o, r), = engine.run_outcomes("uncontrolled", [{"setup": s, "Ts": nominal.Ts, "t_on": sc.t_on, "t_end": sc.t_on,
                                                        "linear_radius": lin["open_radius"]}],
                                      firmware=fw, sensors=nominal.sensors)
    return o, r


def test_recorded_panel_responses():
    """paper-dual at (725, 29.9 K), heated past buckling: the panel hops between its wells
    (|w/h| up to ~2, cycle amplitudes 0.05..1.9 h), which the fit alone called "decay" at 1.21 h;
    it is an irregular lco. At (200, 0), below flutter (lambda_cr ~ 445), it decays."""
    o, r = _recorded(725.0, 29.935509293182676)
    assert o["state"] == "lco" and o["amplitude_w_over_h"] > 0.5
    assert any("irregular" in n for n in response.classify(r.t[r.t < r.t_on], r.w_over_h[r.t < r.t_on]).notes)
    o, r = _recorded(200.0, 0.0)
    assert o["state"] == "decay"
