"""Passive R–L shunt tuning against the Hagood & von Flotow closed form (one mode)."""
from __future__ import annotations

import numpy as np
import pytest

from flutterquell.design import shunt


def one_mode(wE=400.0, K2=0.05, Cs=2e-7, damping=0.0):
    """A single mode omega_E with generalised coupling K^2 = b^2 / (Cs omega_E^2)."""
    b = np.sqrt(K2 * Cs) * wE
    return shunt.ShuntModel(np.array([[wE**2]]), np.array([[damping]]), np.array([[b]]),
                            np.array([[Cs]]), 1, 1)


@pytest.mark.parametrize("K2", [0.01, 0.05, 0.2])
def test_pole_placement_reproduces_closed_form(K2):
    """Optimum: delta = 1 + K^2, r delta^2 = 2K sqrt(1 + K^2) (r = R Cs omega_E), zeta = K/2."""
    wE, Cs = 400.0, 2e-7
    m = one_mode(wE, K2, Cs)
    tu = shunt.tune(m, [0], band=10 * wE)
    delta = 1.0 / np.sqrt(tu.L[0] * Cs) / wE
    r = tu.R[0] * Cs * wE
    K = np.sqrt(K2)
    assert delta == pytest.approx(1 + K2, rel=1e-4)
    assert r * delta**2 == pytest.approx(2 * K * np.sqrt(1 + K2), rel=2e-3)
    assert tu.zeta_min == pytest.approx(K / 2, rel=1e-4)
    # at the optimum the two pole pairs coincide (double root)
    s = m.eigenvalues(tu.R, tu.L)
    s = np.sort_complex(s[s.imag > 0])
    assert abs(s[0] - s[1]) < 1e-2 * abs(s[0])


def test_characteristic_polynomial_of_the_model():
    """Eigenvalues equal the roots of s^4 + r d^2 s^3 + (1+K^2+d^2) s^2 + r d^2 (1+K^2) s + d^2."""
    wE, K2, Cs = 300.0, 0.08, 1.5e-7
    m = one_mode(wE, K2, Cs)
    R, L = 1500.0, 1.0 / (Cs * (1.1 * wE) ** 2)
    d = 1.0 / np.sqrt(L * Cs) / wE; r = R * Cs * wE
    roots = np.roots([1, r * d**2, 1 + K2 + d**2, r * d**2 * (1 + K2), d**2]) * wE
    np.testing.assert_allclose(np.sort_complex(m.eigenvalues(R, L)), np.sort_complex(roots), rtol=1e-9)


def test_short_and_open_circuit_limits():
    """R -> 0, L -> 0: short-circuit frequency; R -> inf: open circuit omega_D^2 = omega_E^2 (1 + K^2)."""
    wE, K2, Cs = 300.0, 0.08, 1.5e-7
    m = one_mode(wE, K2, Cs)
    s = m.eigenvalues(1e-9, 1e-12)
    osc = s[(np.abs(s.imag) > 1) & (np.abs(s.imag) < 1e4)]
    assert np.abs(osc.imag).max() == pytest.approx(wE, rel=1e-6)
    s = m.eigenvalues(1e12, 1e-12)
    osc = s[(np.abs(s.imag) > 1) & (np.abs(s.imag) < 1e4)]
    assert np.abs(osc.imag).max() == pytest.approx(wE * np.sqrt(1 + K2), rel=1e-6)


def test_runaway_tuning_is_an_error():
    """A model no R-L value can help (a strongly unstable mode far from any tuning) is refused."""
    from flutterquell.design.lqr import DesignError
    m = one_mode(400.0, 1e-6, 2e-7, damping=-200.0)   # negative damping ~ -0.25, K^2 = 1e-6
    with pytest.raises(DesignError, match="ran away|no R-L value"):
        shunt.tune(m, [0], band=4000.0)
