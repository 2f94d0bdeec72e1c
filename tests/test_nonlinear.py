"""The reduced nonlinear model and the Newmark plant: structure, accuracy, paper cases.

Independent references: a Galerkin/Ritz calculation of the membrane (cubic) stiffness done
here with sine series (no FE code), ``scipy.integrate.solve_ivp`` (DOP853) on the same modal
ODE, the full-order nonlinear FE integrator, energy conservation of the average-
acceleration rule, and the paper's Figs. 2 and 8.
"""
from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from flutterquell.design import fullorder, linear, loads, modal, plant, simulate
from flutterquell.design.case import load_case
from flutterquell.design.model import build
from flutterquell.design.newmark import Newmark, NewmarkError, State

from tests.helpers import AL, isotropic_case, paper_panel


@pytest.fixture(scope="module")
def single():
    return simulate.reduced_setup(load_case("paper-single"))


def test_modal_tensors_have_energy_symmetry(single):
    """F = dPi/dq: quadratic and cubic tensors fully symmetric, tangent = FD of the force."""
    rom = single.rom
    assert np.allclose(rom.Q2, rom.Q2.transpose(1, 0, 2), atol=1e-10 * np.abs(rom.Q2).max())
    assert np.allclose(rom.C3, rom.C3.transpose(1, 0, 2, 3), atol=1e-10 * np.abs(rom.C3).max())
    # a patch makes the section unsymmetric: quadratic terms exist
    assert np.abs(rom.Q2).max() > 0
    rng = np.random.default_rng(3)
    q = rng.standard_normal(rom.n) * rom.h / rom.w_peak
    p = np.array([12.0])
    T = rom.tangent(q, p)
    eps = 1e-6 * np.abs(q).max()
    Tfd = np.column_stack([(rom.force(q + eps * e, p) - rom.force(q - eps * e, p)) / (2 * eps)
                           for e in np.eye(rom.n)])
    np.testing.assert_allclose(T, Tfd, rtol=1e-6, atol=1e-7 * np.abs(T).max())
    np.testing.assert_allclose(T, T.T, atol=1e-10 * np.abs(T).max())
    # the modal force per volt is the projection of the FE force per volt
    np.testing.assert_allclose(rom.b[0], rom.phi.T @ single.model.patches[0].theta, rtol=1e-10,
                               atol=1e-10 * np.abs(rom.b[0]).max())


def test_symmetric_laminate_has_no_quadratic_terms():
    m = build(paper_panel(8, patch=False))
    md = linear.modes(m, 8)
    rom = modal.reduce(m, md, range(6), [])
    assert np.abs(rom.Q2).max() < 1e-9 * np.abs(rom.C3).max() * rom.h


def _galerkin_cubic(a, b, E, nu, h, M=12, ng=64):
    """Membrane energy k W^4 / 4 of w = W sin(pi x/a) sin(pi y/b) with u = v = 0 on every edge.

    Ritz: u, v as double sine series (M x M terms each) minimising the membrane energy.
    """
    g, wg = np.polynomial.legendre.leggauss(ng)
    x, y = (g + 1) * a / 2, (g + 1) * b / 2
    Wt = np.outer(wg * a / 2, wg * b / 2)
    X, Y = np.meshgrid(x, y, indexing="ij")
    wx = np.pi / a * np.cos(np.pi * X / a) * np.sin(np.pi * Y / b)
    wy = np.pi / b * np.sin(np.pi * X / a) * np.cos(np.pi * Y / b)
    et = np.stack([0.5 * wx**2, 0.5 * wy**2, wx * wy])
    Am = E * h / (1 - nu**2) * np.array([[1, nu, 0], [nu, 1, 0], [0, 0, (1 - nu) / 2]])
    m = np.arange(1, M + 1)
    sx, cx = np.sin(np.pi * m[:, None] * x / a), np.pi * m[:, None] / a * np.cos(np.pi * m[:, None] * x / a)
    sy, cy = np.sin(np.pi * m[:, None] * y / b), np.pi * m[:, None] / b * np.cos(np.pi * m[:, None] * y / b)
    dx_ = np.einsum("ip,jq->ijpq", cx, sy).reshape(M * M, ng, ng)    # d/dx of sin_i sin_j
    dy_ = np.einsum("ip,jq->ijpq", sx, cy).reshape(M * M, ng, ng)
    Z = np.zeros_like(dx_)
    B = np.concatenate([np.stack([dx_, Z, dy_], 1), np.stack([Z, dy_, dx_], 1)])
    AB = np.einsum("ij,njpq->nipq", Am, B)
    H = np.einsum("nipq,kipq,pq->nk", AB, B, Wt, optimize=True)
    gv = np.einsum("nipq,ipq,pq->n", AB, et, Wt, optimize=True)
    e0 = np.einsum("ipq,ij,jpq,pq->", et, Am, et, Wt)
    return 2.0 * (e0 - gv @ np.linalg.solve(H, gv))


def test_single_mode_cubic_matches_galerkin():
    """Isotropic SS square, immovable edges: C3_1111 -> Ritz value as the mesh is refined."""
    k = _galerkin_cubic(0.3, 0.3, AL["E"], AL["nu"], 0.001)
    errs = []
    for nx in (8, 16):
        m = build(isotropic_case(nx))
        md = linear.modes(m, 3)
        rom = modal.reduce(m, md, [0], [])
        c = m.w_operator(0.15, 0.15) @ md.phi[:, 0]          # w = c sin sin for unit q
        errs.append(rom.C3[0, 0, 0, 0] / (k * c**4) - 1.0)
    assert abs(errs[1]) < 0.01          # 16 x 16: within 1 % (0.47 % measured)
    assert abs(errs[1]) < abs(errs[0])  # and converging


def test_free_linear_vibration_keeps_energy():
    """lambda = 0, no damping, small amplitude: energy constant over 100 periods of mode 1."""
    m = build(isotropic_case(8))
    md = linear.modes(m, 6)
    rom = modal.reduce(m, md, range(6), [])
    P = plant.ReducedPlant(rom, 0.0, 0.0, dt=2e-4)
    x0 = np.zeros(rom.n); x0[0] = 1e-6 * rom.h / rom.w_peak[0]; x0[3] = 5e-7 * rom.h / rom.w_peak[3]
    P.reset(x0)
    energy = lambda s: 0.5 * s.v @ s.v + 0.5 * s.x @ rom.K @ s.x  # noqa: E731
    e0 = energy(P.state)
    periods = 100 * 2 * np.pi / rom.omega[0]
    for _ in range(int(periods / P.dt)):
        P.step()
    assert energy(P.state) == pytest.approx(e0, rel=1e-8)


def test_newmark_step_convergence_and_solve_ivp(single):
    """paper-single LCO peak: halving dt moves it < 0.5 %; DOP853 agrees within 0.5 %."""
    rom = single.rom
    peaks = []
    for dt in (1e-4, 5e-5):
        P = plant.ReducedPlant(rom, 290.0, 0.01, dt=dt)
        h = simulate.run(P, 0.4)
        met = simulate.lco_metrics(h.t, h.w_over_h[:, 0])
        assert met.state == "lco"
        peaks.append(met.peak_w_over_h)
    assert peaks[0] == pytest.approx(peaks[1], rel=5e-3)

    P = plant.ReducedPlant(rom, 290.0, 0.01, dt=1e-4)
    n, C, K = rom.n, P.ca * rom.G, P.Kaero
    p0 = np.zeros(len(rom.load_names))
    rhs = lambda t, z: np.concatenate([z[n:], -(C @ z[n:] + rom.force(z[:n], p0) + K @ z[:n])])  # noqa: E731
    z0 = np.concatenate([P.initial_condition(), np.zeros(n)])
    sol = solve_ivp(rhs, (0, 0.4), z0, method="DOP853", rtol=1e-9, atol=1e-13, dense_output=True)
    tt = np.arange(1, 4001) * 1e-4
    y = rom.response_row @ sol.sol(tt)[:n] / rom.h
    ref = simulate.lco_metrics(tt, y).peak_w_over_h
    assert peaks[1] == pytest.approx(ref, rel=5e-3)


@pytest.mark.slow          # 2500 full-order FE steps (about 45 s); the covering default tests: the docstring
def test_reduced_matches_full_order_fe():
    """Coarse 6 x 6 bare panel, lambda = 290: 30-mode reduced model vs full-order FE, < 3 %.

    The paper's six-mode basis is shown to cost accuracy on the same case.

    Slow: in the default suite the reduction is checked by
    test_modal_force_equals_projected_full_order_force (the modal force is the projected
    full-order von Kármán force), test_default_basis_converged_on_test_cases (the basis is
    converged) and test_linear.py::test_modal_flutter_matches_full_order_dense (the flutter
    boundary of the reduced model is the full-order one).
    """
    m = build(paper_panel(6, patch=False))
    md = linear.modes(m, 40)
    out = {}
    for name, sel in (("30", list(range(30))), ("paper", modal.paper_basis(md))):
        rom = modal.reduce(m, md, sel, [])
        P = plant.ReducedPlant(rom, 290.0, 0.01, dt=1e-4)
        h = simulate.run(P, 0.25)
        out[name] = simulate.lco_metrics(h.t, h.w_over_h[:, 0], n_cycles=5).peak_w_over_h
    F = fullorder.FullOrderPlant(m, 290.0, 0.01, dt=1e-4)
    F.reset(md.phi[:, 0] * (0.01 * m.h / rom.w_peak[0]))
    t = np.arange(1, 2501) * 1e-4
    w = np.array([F.step() for _ in t]) / m.h
    full = simulate.lco_metrics(t, w, n_cycles=5).peak_w_over_h
    assert out["30"] == pytest.approx(full, rel=0.03)
    assert abs(out["paper"] / full - 1) > 0.1      # the six-mode basis is markedly off


def test_paper_single_lco_and_decay(single):
    """Fig. 8: short circuit, lambda = 290 -> limit cycle; well below lambda_cr -> decay."""
    P = plant.ReducedPlant(single.rom, 290.0, 0.01, dt=1e-4)
    h = simulate.run(P, 0.5)
    met = simulate.lco_metrics(h.t, h.w_over_h[:, 0])
    assert met.state == "lco" and 0.05 < met.peak_w_over_h < 2.0
    P = plant.ReducedPlant(single.rom, 0.5 * single.lambda_cr_reduced, 0.01, dt=1e-4)
    h = simulate.run(P, 0.5)
    assert simulate.lco_metrics(h.t, h.w_over_h[:, 0]).state == "decay"


def test_paper_fig2_limit_cycle():
    """Fig. 2: [0/45/-45/90]s, lambda = 450, dT/dTcr = 1: a limit cycle inside the figure's ±1.5."""
    s = simulate.reduced_setup(load_case("paper-fig2"))
    P = plant.ReducedPlant(s.rom, 450.0, 0.01, dT=s.dT, dt=1e-4)
    h = simulate.run(P, 0.5)
    met = simulate.lco_metrics(h.t, h.w_over_h[:, 0])
    assert met.state == "lco"
    assert 1.0 < met.peak_w_over_h < 1.5


def test_divergence_and_nonconvergence_are_reported():
    m = build(isotropic_case(6))
    md = linear.modes(m, 4)
    rom = modal.reduce(m, md, range(2), [])
    integ = Newmark(np.eye(2), np.zeros((2, 2)), 1e-3, rom.h / rom.w_peak[:2], max_iter=1)
    s = State(np.array([rom.h / rom.w_peak[0] * 2, 0.0]), np.zeros(2), np.zeros(2))
    with pytest.raises(NewmarkError, match="did not converge"):
        integ.step(s, lambda x: rom.force(x, []), lambda x: rom.tangent(x, []), np.zeros(2))


def test_shunt_plant_limits():
    """R-L shunt with tiny impedance behaves as a short circuit; current mode with I = 0 as open."""
    s = simulate.reduced_setup(load_case("paper-single"))
    runs = {}
    for key, kw in (("short", {}), ("shunt", {"electrical": "shunt", "shunts": [(1e-3, 0.0)]}),
                    ("open", {"electrical": "open"}), ("current", {"electrical": "current"})):
        P = plant.ReducedPlant(s.rom, 150.0, 0.01, dt=1e-4, **kw)
        runs[key] = np.array([P.step().w[0] for _ in range(300)])
    np.testing.assert_allclose(runs["shunt"], runs["short"], rtol=1e-4, atol=1e-9)
    np.testing.assert_allclose(runs["current"], runs["open"], rtol=1e-12)
    assert not np.allclose(runs["open"], runs["short"], rtol=1e-3)


def test_modal_force_equals_projected_full_order_force():
    """F(q, p) of the reduced model == Phi^T f_FE(w = Phi_b q, u solved in-plane) exactly.

    The reduction is exact apart from the truncation of w, so the modal force must equal the
    full-order von Kármán force (an independent code path, design.vonkarman) projected on
    the basis, with the in-plane DOFs in equilibrium: patch (B != 0), heat and voltage on.
    """
    from flutterquell.design.vonkarman import FullOrderForces
    import tomllib
    from importlib import resources
    from flutterquell.design.case import case_from_dict
    d = tomllib.loads(resources.files("flutterquell.design").joinpath("cases/paper-single.toml").read_text())
    d["mesh"] = {"nx": 8, "ny": 8}
    m = build(case_from_dict(d))
    md = linear.modes(m, 10)
    cases = loads.load_cases(m, "sine")
    rom = modal.reduce(m, md, range(8), cases)
    F = FullOrderForces(m, [(lc.N, lc.M) for lc in cases])
    rng = np.random.default_rng(7)
    q = rng.standard_normal(rom.n) * 0.8 * rom.h / rom.w_peak
    p = np.array([15.0, 120.0])                      # 15 K sine field, 120 V on the patch
    bm = m.bending_mask
    x = np.zeros(m.n_free)
    x[bm] = (rom.phi @ q)[bm]
    f, K = F.evaluate(x, p)
    x[~bm] -= np.linalg.solve(K.toarray()[np.ix_(~bm, ~bm)], f[~bm])   # f_m is linear in u
    f, _ = F.evaluate(x, p)
    assert np.abs(f[~bm]).max() < 1e-9 * np.abs(f[bm]).max()
    np.testing.assert_allclose(rom.force(q, p), rom.phi[bm].T @ f[bm], rtol=1e-8,
                               atol=1e-9 * np.abs(rom.force(q, p)).max())


def _default_basis_cases():
    from flutterquell.design.case import builtin_cases, case_from_dict
    from tests.helpers import builtin_dict, isotropic_case, paper_panel

    out = [("iso-square", isotropic_case(12)), ("iso-rect", isotropic_case(12, a=0.45, b=0.3)),
           ("paper-bare", paper_panel(8))]
    for name in sorted(builtin_cases()):
        d = builtin_dict(name)
        d.pop("reduction", None)                   # the default basis
        out.append((name, case_from_dict(d)))
    return out


@pytest.mark.parametrize("name", ["iso-square", "iso-rect", "paper-bare"])
def test_default_basis_converged_on_test_cases(name):
    """No [reduction]: the reduced lambda_cr is within 1 % of the full model's, no warning."""
    from flutterquell.design import simulate
    case = dict(_default_basis_cases())[name]
    s = simulate.reduced_setup(case)
    assert s.lambda_cr_reduced == pytest.approx(s.lambda_cr_full, rel=0.01)
    assert s.basis_warning is None


@pytest.mark.slow
def test_default_basis_converged_on_builtin_cases():
    """Every built-in case with its [reduction] removed: reduced within 1 % of full."""
    from flutterquell.design import simulate
    for name, case in _default_basis_cases()[3:]:
        s = simulate.reduced_setup(case)
        assert s.lambda_cr_reduced == pytest.approx(s.lambda_cr_full, rel=0.01), name


def test_basis_warning_when_reduced_differs():
    """The paper basis on the [45/-45/90/0]s panel misses the bending-twisting coupling: warned."""
    from flutterquell.design import simulate
    from tests.helpers import paper_panel
    s = simulate.reduced_setup(paper_panel(8), spec="paper")
    assert abs(s.lambda_cr_reduced / s.lambda_cr_full - 1) > 0.02
    assert "reduced basis" in s.basis_warning and "lambda_cr" in s.basis_warning


def test_basis_warning_names_the_damped_boundary():
    """Undamped boundaries agree but the boundaries with aerodynamic damping differ by 3 %: warned,
    naming the damped boundary; within 2 % on both: no warning."""
    from flutterquell.design.simulate import basis_warning
    w = basis_warning(300.0, 301.0, [[1, 1]] * 12, 280.0, 288.7)
    assert w and "aerodynamic damping" in w and "-3.0 %" in w
    assert basis_warning(300.0, 301.0, [[1, 1]] * 12, 285.0, 287.8) is None
    assert basis_warning(300.0, 301.0, [[1, 1]] * 12, None, None) is None


def test_paper_single_flutters_in_the_full_damped_model():
    """paper-single's stand-in patch puts lambda = 290 just past the panel's own boundary with
    mu/M = 0.01 (where one shunt can still suppress robustly): the full 40-mode model flutters
    (lambda / lambda_cr_damped > 1) and the reduced basis places that boundary within 1 %."""
    from flutterquell.design import simulate
    from flutterquell.design.case import load_case
    s = simulate.reduced_setup(load_case("paper-single"))
    assert s.lambda_cr_full_damped < 290.0 < s.lambda_cr_full
    assert s.lambda_cr_reduced_damped == pytest.approx(s.lambda_cr_full_damped, rel=0.01)
    assert s.basis_warning is None


def test_auto_basis_needs_the_damped_boundary_converged_too(monkeypatch):
    """"auto" stops at the first basis whose undamped AND damped flutter boundaries are both
    within 1 % of the full model's (scripted boundaries per basis size: the undamped one
    converges at 3 modes, the damped one only at 5)."""
    from types import SimpleNamespace

    from flutterquell.design import linear, modal
    undamped = {2: 250.0, 3: 299.0, 4: 300.5, 5: 300.2, 6: 300.0}
    damped = {2: 240.0, 3: 270.0, 4: 284.0, 5: 289.5, 6: 290.0}
    monkeypatch.setattr(linear.ModalAero, "project", classmethod(lambda cls, model, phi, KG=None: phi.shape[1]))
    monkeypatch.setattr(linear, "flutter_boundary", lambda k, mu=0.0: SimpleNamespace(
        lambda_cr=undamped[k], lambda_cr_damped=damped[k] if mu > 0 else None))
    modes = SimpleNamespace(omega=np.ones(6), phi=np.zeros((4, 6)))
    assert modal.select_basis(None, modes, "auto", full_lambda=300.0) == [0, 1, 2]
    assert modal.select_basis(None, modes, "auto", full_lambda=300.0, full_lambda_damped=290.0,
                              mu_over_mach=0.01) == [0, 1, 2, 3, 4]
    with pytest.raises(modal.ReductionError, match="with aerodynamic damping"):
        modal.select_basis(None, modes, "auto", full_lambda=300.0, full_lambda_damped=200.0, mu_over_mach=0.01)
