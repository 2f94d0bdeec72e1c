"""The campaign judge's noise floor (harness/noise_floor.py, harness/campaign/sample.py::_judged).

The floor is the stationary standard deviation of the judged displacement of the linear closed
loop driven by the sample's white sensor noise (discrete Lyapunov equation); a controlled
response within its reach is "decayed to the noise floor". Checked against a closed form (AR(2)),
an independent Monte-Carlo simulation of the same loop written from the law's equations, the
peak statistics of Gaussian sequences, and nonlinear runs of the tiny case (fixed-gain law).
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from tests.envelope_helpers import tiny_dir  # noqa: F401


@pytest.fixture(scope="module")
def tiny(tiny_dir):  # noqa: F811
    from flutterquell.harness import cluster
    from flutterquell.harness.campaign import spec
    nominal, fw = cluster.materialise(cluster.payload(tiny_dir))
    sp = spec.CampaignSpec().resolved()
    sp["run"]["scenarios"] = ["active"]
    return nominal, fw, sp


def _sample(nominal, sp, lam: float, delay: int = 0, noise_scale: float = 2.0) -> dict:
    """Sample 0's draws with the nominal structure at (lam, T = 0), no dropout."""
    from flutterquell.harness.campaign import sample
    p = sample.draw(nominal, sp, 1, 0)
    n_ply = len(p["ply_angle_offset_deg"])
    p.update({"lambda": float(lam), "temperature": 0.0, "E_scale": 1.0, "rho_scale": 1.0,
              "ply_angle_offset_deg": [0.0] * n_ply, "noise_scale": noise_scale, "dropout_sensor": None,
              "dropout_start_s": None, "dropout_duration_s": None, "extra_delay_samples": delay})
    return p


# --------------------------------------------------------------------------- the floor itself

def test_floor_of_an_ar2_sequence_is_its_closed_form():
    """x_k = a1 x_{k-1} + a2 x_{k-2} + e_k: var = (1 - a2) / ((1 + a2) ((1 - a2)^2 - a1^2)) s^2 and
    lag-one correlation a1 / (1 - a2) (Yule-Walker); to round-off."""
    from flutterquell.harness import noise_floor
    r, th, s = 0.995, 0.12, 0.3
    a1, a2 = 2 * r * math.cos(th), -r * r
    Phi = np.array([[a1, a2], [1.0, 0.0]])
    fl = noise_floor.floor(Phi, np.array([[1.0], [0.0]]), np.array([1.0, 0.0]), [s])
    var = (1 - a2) / ((1 + a2) * ((1 - a2) ** 2 - a1 ** 2)) * s * s
    assert fl.sigma == pytest.approx(math.sqrt(var), rel=1e-9)
    assert fl.rho == pytest.approx(a1 / (1 - a2), rel=1e-9)
    assert fl.radius == pytest.approx(r, rel=1e-12)


def _ar2_windows(r, th, n, windows, rng):
    """``windows`` independent stationary windows of n samples of a unit-noise AR(2) sequence."""
    a1, a2 = 2 * r * math.cos(th), -r * r
    burn = int(20 / (1 - r))
    x1 = np.zeros(windows); x2 = np.zeros(windows)
    out = np.empty((n, windows))
    for k in range(burn + n):
        x1, x2 = a1 * x1 + a2 * x2 + rng.standard_normal(windows), x1
        if k >= burn:
            out[k - burn] = x1
    return out


def test_threshold_bounds_the_peak_of_a_stationary_gaussian_window():
    """The half peak-to-peak of a noise-only window exceeds c sigma with probability at most
    alpha (the Boole bound over up-crossings), and not far less (the bound is not vacuous):
    4,000 windows of a narrow-band AR(2) response (10 cycles in 520 samples, as a campaign
    window), alpha = 0.05 so that the frequency is measurable (standard error 0.0034)."""
    from flutterquell.harness import noise_floor
    r, th, n, alpha = 0.995, 2 * math.pi * 10 / 520, 520, 0.05
    a1, a2 = 2 * r * math.cos(th), -r * r
    fl = noise_floor.floor(np.array([[a1, a2], [1.0, 0.0]]), np.array([[1.0], [0.0]]), np.array([1.0, 0.0]), [1.0])
    c = noise_floor.threshold(fl.rho, n, alpha)
    w = _ar2_windows(r, th, n, 4000, np.random.default_rng(5))
    half = 0.5 * (w.max(axis=0) - w.min(axis=0))
    freq = float(np.mean(half > c * fl.sigma))
    se = math.sqrt(alpha * (1 - alpha) / w.shape[1])
    assert freq <= alpha + 3 * se
    assert freq >= alpha / 4
    # Rice's narrow-band estimate, sqrt(2 ln(2 N / alpha)) with N the zero up-crossings in the window
    N = (n - 1) * math.acos(fl.rho) / (2 * math.pi)
    assert c == pytest.approx(math.sqrt(2 * math.log(2 * N / alpha)), rel=0.05)


@pytest.mark.parametrize("lam, delay, dropped", [(230.0, 0, None), (230.0, 1, None), (200.0, 0, 0)])
def test_lyapunov_sigma_is_the_monte_carlo_of_the_loop(tiny, lam, delay, dropped):
    """The tiny case's loop at lambda 230 (200 with sensor 0 dropped out: at 230 that loop is
    unstable) with its law and white sensor noise, simulated as the
    firmware and the plant step (the law's own equations, the readings' noise added, the extra
    delay as a held command, a dropped-out reading set to 0: not the loop matrix), 256 chains x
    6,000 steps after a burn-in of 40 time constants: the variance within 4 standard errors of
    the chains' spread (about 1 %)."""
    from flutterquell.design import statespace
    from flutterquell.design.sensors import output_matrices
    from flutterquell.harness import do_no_harm, noise_floor
    from flutterquell.harness.campaign import sample
    nominal, fw, sp = tiny
    p = _sample(nominal, sp, lam, delay)
    s = sample.plant_of(nominal, p)
    law = do_no_harm.law_at(nominal.design, p["lambda"], p["temperature"])
    sig = sample.sensor_sigma(nominal, p)
    Phi, G, h = noise_floor.noisy_loop(s, nominal.sensors, law, nominal.Ts, delay, dropped)
    fl = noise_floor.floor(Phi, G, h, sig)
    assert fl is not None and fl.radius < 1.0

    rom = s.rom
    q0 = statespace.equilibrium(rom, p["lambda"], p["temperature"])
    lp = statespace.linearize(rom, p["lambda"], s.case.flow.mu_over_mach, p["temperature"], q0)
    Ad, Bd = statespace.discretize(lp.A, lp.B, nominal.Ts)
    C, D = output_matrices(nominal.sensors, rom, lp)
    row = rom.response_row / rom.h
    B = 256
    rng = np.random.default_rng(11)
    x = np.zeros((Ad.shape[0], B)); ua_prev = np.zeros((Bd.shape[1], B)); held = ua_prev.copy()
    xp = np.zeros((law.Ad.shape[0], B)); u_prev = np.zeros_like(ua_prev)
    burn = int(40 / (1.0 - fl.radius)); steps = 6000
    w = np.empty((steps, B))
    for k in range(burn + steps):
        y = C @ x + D @ ua_prev + sig[:, None] * rng.standard_normal((len(sig), B))
        if dropped is not None:
            y[dropped] = 0.0
        xh = xp + law.M @ (y - law.C @ xp - law.D @ u_prev)
        u = -law.K @ xh
        xp, u_prev = law.Ad @ xh + law.Bd @ u, u
        ua = u if delay == 0 else held
        held = u
        if k >= burn:
            w[k - burn] = row @ x[:rom.n]
        x, ua_prev = Ad @ x + Bd @ ua, ua
    var_chain = np.var(w, axis=0)
    var, se = float(np.mean(var_chain)), float(np.std(var_chain, ddof=1) / math.sqrt(B))
    assert se < 0.02 * var
    assert abs(var - fl.sigma ** 2) < 4 * se
    rho_mc = float(np.mean(np.mean(w[1:] * w[:-1], axis=0) / np.mean(w * w, axis=0)))
    assert rho_mc == pytest.approx(fl.rho, abs=2e-4)


def test_an_unstable_loop_has_no_floor(tiny):
    """Lambda 300 is beyond the tiny law's linear boundary: no stationary state, no floor; the
    sample is judged as without noise (here a limit cycle kept: fails on its residual)."""
    from flutterquell.harness import do_no_harm, noise_floor
    from flutterquell.harness.campaign import sample
    nominal, fw, sp = tiny
    p = _sample(nominal, sp, 300.0)
    s = sample.plant_of(nominal, p)
    law = do_no_harm.law_at(nominal.design, 300.0, 0.0)
    Phi, G, h = noise_floor.noisy_loop(s, nominal.sensors, law, nominal.Ts)
    assert np.max(np.abs(np.linalg.eigvals(Phi))) > 1.0
    assert noise_floor.floor(Phi, G, h, sample.sensor_sigma(nominal, p)) is None
    assert sample.active_floor(nominal, s, p) is None
    m = sample.run_scenarios(nominal, fw, s, p, sp)["active"]
    assert m["noise_floor_w_over_h"] is None and m["noise_floor_threshold_w_over_h"] is None
    assert m["state"] == "lco" and m["rule"] == "residual" and not m["passed"]


# --------------------------------------------------------------------------- the verdicts

@pytest.mark.parametrize("delay", [0, 1])
def test_a_noise_sustained_residual_passes_on_the_noise_floor(tiny, delay):
    """Lambda 215, below the tiny panel's boundary (221): the uncontrolled panel barely moves
    (a residual of its start), the stable controlled loop is held at its noise floor by the
    readings' noise. The residual is more than 5 % of the uncontrolled motion (the judge without
    a floor fails it) and of the size the floor predicts (between sigma and the threshold):
    decayed to the noise floor."""
    from flutterquell.harness.campaign import sample
    nominal, fw, sp = tiny
    p = _sample(nominal, sp, 215.0, delay)
    s = sample.plant_of(nominal, p)
    m = sample.run_scenarios(nominal, fw, s, p, sp)["active"]
    amp, ref, sigma = m["amplitude_w_over_h"], m["uncontrolled_amplitude_w_over_h"], m["noise_floor_w_over_h"]
    assert m["state"] == "lco" and amp > sp["run"]["pass_fraction"] * ref
    assert sigma <= amp <= m["noise_floor_threshold_w_over_h"]
    assert m["noise_floor_threshold_w_over_h"] == pytest.approx(m["noise_floor_factor"] * sigma, rel=1e-12)
    assert m["rule"] == "noise-floor" and m["passed"]
    assert sample.score({"active": m}) == 0.0
    quiet = sample.run_scenarios(nominal, fw, s, {**p, "noise_scale": 0.0}, sp)["active"]
    assert quiet["noise_floor_w_over_h"] is None                   # no noise, no floor
    assert quiet["amplitude_w_over_h"] < 0.1 * amp                 # the residual was the noise's


class _Rail:
    """The tiny firmware behind an actuator that saturates at ``r`` x u_max (its linear loop,
    hence its noise floor, unchanged while |u| < r)."""

    def __init__(self, ctrl, r):
        self.ctrl, self.r = ctrl, r

    def reset(self):
        self.ctrl.reset()

    def step(self, y):
        return np.clip(np.array(self.ctrl.step(y), float), -self.r, self.r)


def test_a_limit_cycle_on_the_rail_still_fails(tiny):
    """Lambda 260 with the command limited to 0.2 u_max: the linear loop is stable (a floor of
    about 1e-3 h) but the saturated law cannot pull the panel out of its limit cycle (0.45 of the
    uncontrolled 0.58 h, command on the rail): far above the floor, it fails on its residual."""
    from flutterquell.harness.campaign import sample
    nominal, fw, sp = tiny
    p = _sample(nominal, sp, 260.0)
    s = sample.plant_of(nominal, p)
    m = sample.run_scenarios(nominal, _Rail(fw.controller(), 0.2), s, p, sp)["active"]
    assert m["noise_floor_w_over_h"] > 1e-4 and m["max_command_ratio"] == pytest.approx(0.2)
    assert m["state"] == "lco" and m["amplitude_w_over_h"] > 10 * m["noise_floor_threshold_w_over_h"]
    assert m["rule"] == "residual" and not m["passed"]


def test_a_growth_fitted_below_the_floor_is_not_growth():
    """An outcome the classifier calls growing, with its amplitude below the threshold, passes on
    the floor; the same growth above it fails as growing (the rule order of _judged)."""
    from flutterquell.harness import noise_floor
    from flutterquell.harness.campaign import sample

    class R:
        t = np.arange(2000) * 1e-4
        metrics = {"uncontrolled_amplitude_w_over_h": 0.4, "lco_frequency_hz": 200.0}
    run = {"pass_fraction": 0.05}
    fl = noise_floor.Floor(sigma=1e-4, rho=0.99, radius=0.998)
    o = {"state": "lco", "amplitude_w_over_h": 3e-4, "growing": True}
    low = sample._judged(o, R, run, fl)
    assert low["rule"] == "noise-floor" and low["passed"]
    assert low["noise_floor_factor"] == pytest.approx(noise_floor.threshold(0.99, 500), rel=1e-3)
    high = sample._judged({**o, "amplitude_w_over_h": 0.01}, R, run, fl)
    assert high["rule"] == "growing" and not high["passed"]
    assert sample._judged(o, R, run, None)["rule"] == "growing"


def test_the_summary_counts_the_verdicts_by_rule():
    """summary.json ``rules``: per scenario and rule, the samples it decided and the failures."""
    from flutterquell.harness.campaign.runner import rule_counts
    rows = [{"metrics": {"active": {"rule": r, "passed": ok}, "passive": {"rule": "decay", "passed": True}}}
            for r, ok in (("noise-floor", True), ("noise-floor", True), ("residual", False), ("growing", False))]
    rows.append({"metrics": {"active": {"passed": True}}})          # a row stored before the rule
    got = rule_counts(rows)
    assert got["active"] == {"noise-floor": {"samples": 2, "failures": 0}, "residual": {"samples": 1, "failures": 1},
                             "growing": {"samples": 1, "failures": 1}}
    assert got["passive"] == {"decay": {"samples": 4, "failures": 0}}
