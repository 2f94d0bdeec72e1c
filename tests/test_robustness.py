"""The tolerance plants and the robust closed loop of the scheduled active law (design/robustness.py)."""
from __future__ import annotations

import numpy as np
import pytest
from flutterquell.design import robustness, schedule
from flutterquell.design.control_law import ActiveLaw


@pytest.fixture(scope="module")
def tiny_setup(tmp_path_factory):
    """The envelope tests' tiny case (4 modes), with the schedule's thermal load case."""
    from flutterquell.design import simulate
    from flutterquell.design.case import load_case
    from tests.envelope_helpers import TINY_CASE
    p = tmp_path_factory.mktemp("robust") / "tiny.toml"
    p.write_text(TINY_CASE)
    return schedule.thermal_setup(simulate.reduced_setup(load_case(str(p))))


def test_structural_scaling_moves_the_in_vacuo_frequencies_by_sqrt_E_over_rho(tiny_setup):
    """In vacuo (lambda = 0, unheated) the panel's frequencies are sqrt(k/m): scaling every
    modulus by E and the density by rho moves each by sqrt(E/rho) exactly (closed form), read
    from the ZOH plant's eigenvalues z = exp(s Ts) (modes far below Nyquist)."""
    from flutterquell.design import suppression
    act = suppression.design_active(tiny_setup)
    rom, Ts = tiny_setup.rom, act.Ts

    def freqs(E, rho):
        Ad = robustness.scaled_plant(rom, 0.0, 0.01, 0.0, E, rho, Ts, act.sensors)[0]
        w = np.abs(np.angle(np.linalg.eigvals(Ad))) / Ts
        return np.sort(w[w > 0])[::2]
    f0 = freqs(1.0, 1.0)
    assert f0 == pytest.approx(np.sort(rom.omega), rel=1e-9)       # the reduced model's own
    for E, rho in ((1.05, 0.95), (0.95, 1.05), (1.05, 1.05)):
        assert freqs(E, rho) == pytest.approx(f0 * np.sqrt(E / rho), rel=1e-9)


def _random_law(rng, nx=4, m=1, p=2):
    A = np.diag(rng.uniform(0.5, 0.9, nx)) + 0.05 * rng.standard_normal((nx, nx))
    return schedule._Tables(A, rng.standard_normal((nx, m)), rng.standard_normal((p, nx)),
                            0.1 * rng.standard_normal((p, m)), 0.1 * rng.standard_normal((m, nx)),
                            0.1 * rng.standard_normal((nx, p)))


def test_delayed_closed_loop_is_the_reference_law_with_the_command_one_sample_late():
    """Phi^k of the delay-1 loop against the reference law (design.control_law) whose command
    reaches the plant one sample late (harness.loop: u, pending = pending, new); the plant's
    feedthrough reads the command it was driven with the sample before."""
    rng = np.random.default_rng(5)
    law = _random_law(rng)
    Ap = law.A + 0.02 * rng.standard_normal(law.A.shape)
    Bp, Cp, Dp = 1.1 * law.B, 0.9 * law.C, 1.2 * law.D
    Phi = robustness.closed_loop(Ap, Bp, Cp, Dp, law, delay=1)
    ref = ActiveLaw(law.K, law.M, law.A, law.B, law.C, law.D, u_max=1e9)
    x = rng.standard_normal(4)
    z = np.concatenate([x, np.zeros(4), np.zeros(2)])
    applied_prev = pending = np.zeros(1)
    for _ in range(30):
        new = ref.step(Cp @ x + Dp @ applied_prev)
        applied, pending = pending, new
        x = Ap @ x + Bp @ applied
        applied_prev = applied
        z = Phi @ z
        # linear and unsaturated: the two agree to rounding
        assert np.allclose(z[:4], x, rtol=1e-12, atol=1e-12 * np.max(np.abs(x)))
        assert np.allclose(z[-2:-1], new, rtol=1e-12, atol=1e-14)
    # no delay: the same as the schedule's loop
    assert np.array_equal(robustness.closed_loop(Ap, Bp, Cp, Dp, law), schedule.closed_loop(Ap, Bp, Cp, Dp, law))


def test_do_no_harm_switches_the_law_off_where_the_panel_is_stable_and_no_law_is_robust(tiny_setup):
    """At lambda = 115 (half the tiny case's 230, below its flutter boundary) the uncontrolled
    panel is stable. Against a tolerance set holding a plant with the patch wired the other way
    round and 100 times stronger (V_max x -100: every law's feedback is of the wrong sign and
    large there) no candidate stays stable on every plant, so the point's law is off (K = 0: the
    panel alone, stable on each); with no tolerance plants an active law is kept."""
    import copy

    from flutterquell.design import suppression
    act = suppression.design_active(tiny_setup)
    r0, u_max = float(act.lqr.weights.r_weight), float(act.u_max)
    plain = schedule.design_point(tiny_setup, 115.0, 0.0, r0, u_max, None)
    assert plain.law == "lqg" and plain.rho_open < 1.0 and np.any(plain.K != 0)
    flipped = copy.deepcopy(tiny_setup.rom)
    flipped.V_max = -100.0 * flipped.V_max
    bad = robustness.ToleranceSet([robustness.Variant(flipped, 1.0, 1.0)])
    pt = schedule.design_point(tiny_setup, 115.0, 0.0, r0, u_max, bad)
    assert pt.law == "off" and not np.any(pt.K) and pt.rho_worst < 1.0
    assert pt.rho_nominal == pytest.approx(pt.rho_open)     # the panel alone


def test_envelope_authority_is_judged_from_the_limit_cycle_the_law_is_switched_on_into(monkeypatch):
    """The verdict scales the linear peak command to the uncontrolled amplitude (linear), else
    takes the firmware's own decay, else runs the candidate law saturated from the same limit
    cycle (nonlinear-run); beyond authority when none of these recovers it, or no candidate
    stabilises the linear plant."""
    from types import SimpleNamespace

    from flutterquell.harness import envelope
    nominal = SimpleNamespace(design={"active": {"u_max": 1.0, "lqr": {"r_weight": 1.0}}}, Ts=1e-4, sensors=[])
    law = SimpleNamespace(u_max=1.0)
    cand = SimpleNamespace(law=lambda: law)
    runs = []

    def run_outcomes(mode, batch, **kw):      # the batched kernel every envelope run uses
        runs.append(kw["firmware"])
        return [({"state": run_state[0]}, None) for _ in batch]
    monkeypatch.setattr(envelope.engine, "run_outcomes", run_outcomes)
    monkeypatch.setattr(envelope.schedule, "authority_law", lambda *a: (0.05, cand))   # 0.05 per 0.01 h
    run_state = ["lco"]

    def verdict(A, fw_state):
        return envelope.authority_verdict(nominal, None, 300.0, 0.0, {"amplitude_w_over_h": A},
                                          {"state": fw_state}, 0.1, 0.2)
    v = verdict(0.19, "lco")            # 0.05 x 0.19 / 0.01 = 0.95 <= u_max: never saturates
    assert v["within_authority"] and v["authority_basis"] == "linear"
    assert v["authority_peak_at_lco"] == pytest.approx(0.95)
    assert not runs
    v = verdict(0.5, "decay")           # 2.5 > u_max, but the firmware itself recovered
    assert v["authority_basis"] == "firmware" and not runs
    v = verdict(0.5, "lco")             # the candidate, run saturated, does not recover
    assert runs == [law] and not v["within_authority"] and v["authority_basis"] is None
    run_state[0] = "decay"
    v = verdict(0.5, "lco")
    assert v["within_authority"] and v["authority_basis"] == "nonlinear-run"
    monkeypatch.setattr(envelope.schedule, "authority_law", lambda *a: (float("inf"), None))
    v = verdict(0.001, "decay")         # no candidate stabilises the linear plant
    assert not v["within_authority"] and v["authority_peak_command_ratio"] is None
