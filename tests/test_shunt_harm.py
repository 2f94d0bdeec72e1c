"""Do no harm by construction (design/shunt_harm.py): the shunt tuning's envelope-box constraint.

A two-mode piston-theory panel (K = diag(1, 16), skew aerodynamic stiffness lambda [[0, -1], [1, 0]]:
coalescence at lambda = (16 - 1) / 2 = 7.5, damping 0.1 sqrt(lambda / 7.5)) with one patch, tuned
just past flutter. The growth rates are checked with the generalised eigensolver of
:meth:`ShuntModel.eigenvalues` (scipy QZ on the second-order pencil), independent of the
batched first-order solve the constraint uses.
"""
import numpy as np
import pytest
from flutterquell.design import shunt, shunt_harm
from flutterquell.design.shunt import ShuntModel, Tolerance

LAMBDA_CR = 7.5


def strip(lam: float, b=(0.4, 0.6)) -> ShuntModel:
    K = np.diag([1.0, 16.0]) + lam * np.array([[0.0, -1.0], [1.0, 0.0]])
    Cq = 0.1 * np.sqrt(lam / LAMBDA_CR) * np.eye(2)
    return ShuntModel(K, Cq, np.array([[b[0]], [b[1]]]), np.eye(1), 2, 1, np.array([1.0]))


def box_grid(lam_d: float, b, n: int = 121) -> shunt_harm.HarmGrid:
    lams = np.linspace(0.5 * lam_d, 2.0 * lam_d, n)
    return shunt_harm.HarmGrid.from_models([(x, 0.0) for x in lams], [strip(x, b) for x in lams],
                                           ((0.5 * lam_d, 2.0 * lam_d), (0.0, 0.0)), "none")


def growth(R, L, lam: float, b) -> tuple[float, float]:
    """(shunted, short-circuited) largest real part at lam, from the QZ solve."""
    sm = strip(lam, b)
    return float(np.max(sm.eigenvalues(R, L).real)), float(np.max(sm.short_circuit_eigenvalues().real))


def harmful(R, L, lams, b) -> list:
    out = []
    for x in lams:
        a, a0 = growth(R, L, x, b)
        if a > a0 + shunt_harm.HARM_TOL * abs(a0) + 1e-9:
            out.append((x, a, a0))
    return out


def test_the_open_loop_of_the_strip_flutters_past_the_coalescence():
    # the model's own closed form: coalescence at 7.5 (undamped), damped boundary just above
    assert growth(1e-9, 1e-9, 7.0, (0.4, 0.6))[1] < 0 < growth(1e-9, 1e-9, 7.6, (0.4, 0.6))[1]


@pytest.mark.slow
def test_the_constraint_moves_a_harmful_optimum_to_a_harmless_one_that_still_damps():
    b, lam_d = (0.4, 0.6), 7.6
    g = box_grid(lam_d, b)
    sm = strip(lam_d, b)
    tu = shunt_harm.tune(sm, [0], Tolerance(), g)
    u = tu.harm["unconstrained"]
    # the tolerance-robust optimum harms (checked with the independent solver, at the grid's nodes)
    bad = harmful(np.array(u["R_ohm"]), np.array(u["L_henry"]), g.lam, b)
    assert len(bad) >= 5
    assert tu.harm["constrained"] and tu.harm["satisfied"]
    # the constrained one harms nowhere on the grid, nor between its nodes
    assert harmful(tu.R, tu.L, np.linspace(0.5 * lam_d, 2.0 * lam_d, 301), b) == []
    # where the strip is stable the shunted strip decays
    for x in g.lam[g.open_growth < 0]:
        assert growth(tu.R, tu.L, x, b)[0] < 0
    # and it still adds damping at the design point over the tolerance box
    band = shunt.flutter_band(sm, [0])
    assert shunt.worst_case(sm, tu.R, tu.L, band, Tolerance())[0] > tu.zeta_short + shunt.ADDED_DAMPING_MIN


def test_a_harmless_robust_optimum_is_kept():
    b, lam_d = (0.7, 0.7), 7.55
    g = box_grid(lam_d, b, n=61)
    sm = strip(lam_d, b)
    tu = shunt_harm.tune(sm, [0], Tolerance(), g)
    rob = shunt.tune_robust(sm, [0], Tolerance())
    assert not tu.harm["constrained"] and tu.harm["satisfied"]
    np.testing.assert_allclose(tu.R, rob.R, rtol=1e-12)   # the same deterministic search
    assert harmful(tu.R, tu.L, g.lam, b) == []


@pytest.mark.slow
def test_no_harmless_value_is_refused_or_flagged():
    # a box whose stable part the electrical mode must cross: harm somewhere for every damping value
    b, lam_d = (0.4, 0.6), 7.6
    g = box_grid(lam_d, b)
    g.open_growth = g.open_growth - 50.0      # an uncontrolled panel no shunt can match
    sm = strip(lam_d, b)
    with pytest.raises(shunt_harm.ShuntHarmError, match="allow_harm"):
        shunt_harm.tune(sm, [0], Tolerance(), g)
    tu = shunt_harm.tune(sm, [0], Tolerance(), g, allow_harm=True)
    assert tu.harm["satisfied"] is False and "allow_harm" in tu.harm["note"]


def test_batched_growth_matches_the_qz_solve():
    b = (0.4, 0.6)
    g = box_grid(7.6, b, n=9)
    R, L = np.array([0.3]), np.array([2.0])
    ref = [growth(R, L, x, b)[0] for x in g.lam]
    np.testing.assert_allclose(g.growth(R, L), ref, rtol=1e-8, atol=1e-10)
