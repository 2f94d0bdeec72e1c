"""Linear analyses against closed forms, published values and an independent dense solver.

References
----------
* Simply supported isotropic plate: omega_mn = pi^2 [(m/a)^2 + (n/b)^2] sqrt(D / (rho h)).
* Clamped isotropic square: Leissa, *Vibration of Plates*, NASA SP-160 (1969), Table 4.23
  (omega a^2 sqrt(rho h / D) = 35.985, 73.394, 73.394, 108.22, 131.58, 132.20).
* Flutter of a simply supported isotropic square, lambda normalised by D: 512.6
  (Dixon & Mei, AIAA J. 31(4), 1993, and Xue & Mei's FE results); clamped square ≈ 850
  (Xue & Mei / Gray & Mei FE results, as quoted in ../shared/REFERENCE.md).
* Uniform heating with immovable edges: dT_cr = 2 pi^2 h^2 / (12 (1 + nu) alpha a^2).
* The paper (Moon & Kim): lambda_cr = 205, T0_cr = 19.07 °C (sine field) for the bare
  [45/-45/90/0]s panel; (1,1) at 64.07 Hz with its patch.
"""
from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as la

from flutterquell.design import linear, thermal
from flutterquell.design.model import build

from tests.helpers import AL, isotropic_case, paper_panel

H, A = 0.001, 0.3
D_ISO = AL["E"] * H**3 / (12 * (1 - AL["nu"] ** 2))
OMEGA_SCALE = A**2 * np.sqrt(AL["rho"] * H / D_ISO)


def test_simply_supported_frequencies_closed_form(iso_ss_model):
    """12 x 12 mesh: first six frequencies within 0.5 % of pi^2 (m^2 + n^2)."""
    md = linear.modes(iso_ss_model, 8)
    exact = np.sort([np.pi**2 * (m * m + n * n) for m in range(1, 5) for n in range(1, 5)])[:6]
    got = md.omega[:6] * OMEGA_SCALE
    np.testing.assert_allclose(got, exact, rtol=5e-3)
    assert md.labels[0] == [1, 1] and md.labels[3] == [2, 2]
    assert sorted(map(tuple, md.labels[1:3])) == [(1, 2), (2, 1)]


def test_rectangular_plate_frequencies_closed_form():
    """a = 2b, 16 x 16 mesh: the mode order changes, the closed form still holds."""
    m = build(isotropic_case(16, a=0.6, b=0.3))
    md = linear.modes(m, 6)
    D = D_ISO
    exact = np.sort([np.pi**2 * ((i / 0.6) ** 2 + (j / 0.3) ** 2) for i in range(1, 6) for j in range(1, 4)])[:6]
    np.testing.assert_allclose(md.omega[:6], exact * np.sqrt(D / (AL["rho"] * H)), rtol=5e-3)


def test_clamped_frequencies_leissa():
    m = build(isotropic_case(12, boundary="clamped"))
    md = linear.modes(m, 8)
    leissa = [35.985, 73.394, 73.394, 108.22, 131.58, 132.20]
    np.testing.assert_allclose(md.omega[:6] * OMEGA_SCALE, leissa, rtol=5e-3)


def test_flutter_simply_supported_isotropic(iso_ss_model):
    md = linear.modes(iso_ss_model, 40)
    fb = linear.flutter_boundary(linear.ModalAero.project(iso_ss_model, md.phi), 0.01)
    assert fb.lambda_cr == pytest.approx(512.6, rel=0.01)
    assert [md.labels[i] for i in fb.pair] == [[1, 1], [2, 1]]
    # aerodynamic damping (proportional to mass here) delays flutter slightly
    assert fb.lambda_cr < fb.lambda_cr_damped < 1.02 * fb.lambda_cr


def test_flutter_clamped_isotropic():
    m = build(isotropic_case(12, boundary="clamped"))
    md = linear.modes(m, 40)
    fb = linear.flutter_boundary(linear.ModalAero.project(m, md.phi))
    assert fb.lambda_cr == pytest.approx(850.0, rel=0.01)


def test_uniform_buckling_closed_form(iso_ss_model):
    KG = thermal.prestress(iso_ss_model, "uniform").KG
    exact = 2 * np.pi**2 * H**2 / (12 * (1 + AL["nu"]) * AL["alpha"] * A**2)
    assert linear.critical_temperature(iso_ss_model, KG) == pytest.approx(exact, rel=0.01)


def test_uniform_prestress_is_equibiaxial(iso_ss_model):
    """Immovable edges, uniform dT: N = -E alpha dT h / (1 - nu) everywhere, no shear."""
    N = thermal.prestress(iso_ss_model, "uniform").N
    n0 = -AL["E"] * AL["alpha"] * H / (1 - AL["nu"])
    np.testing.assert_allclose(N[..., 0], n0, rtol=1e-9)
    np.testing.assert_allclose(N[..., 1], n0, rtol=1e-9)
    np.testing.assert_allclose(N[..., 2], 0.0, atol=1e-9 * abs(n0))


def _dense_flutter(model, mu=0.0):
    """Independent check: condense the membrane DOFs densely and scan the full-order problem."""
    bm = model.bending_mask
    K = model.K.toarray()
    Kc = K[np.ix_(bm, bm)] - K[np.ix_(bm, ~bm)] @ np.linalg.solve(K[np.ix_(~bm, ~bm)], K[np.ix_(~bm, bm)])
    Mb = model.M.toarray()[np.ix_(bm, bm)]
    Ab = model.A_aero.toarray()[np.ix_(bm, bm)]
    scale = model.D110 / model.mesh.a**3
    w2 = la.eigh(Kc, Mb, eigvals_only=True)
    cutoff = w2[5]

    def flutters(lam):
        ev = la.eigvals(Kc + lam * scale * Ab, Mb)
        return np.any((np.abs(ev.imag) > 1e-7 * np.abs(ev).max()) & (ev.real < cutoff))
    lo, hi = 0.0, 5.0
    while not flutters(hi):
        lo, hi = hi, hi + 5.0
    while hi - lo > 1e-3:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if flutters(mid) else (mid, hi)
    return hi


def test_modal_flutter_matches_full_order_dense():
    """The 40-mode Galerkin boundary equals the full-order one within 0.5 % (laminate + patch)."""
    case = paper_panel(nx=8, patch=False)
    m = build(case)
    md = linear.modes(m, 40)
    fb = linear.flutter_boundary(linear.ModalAero.project(m, md.phi))
    assert fb.lambda_cr == pytest.approx(_dense_flutter(m), rel=5e-3)


def test_paper_bare_panel_flutter_and_sine_buckling():
    """Paper: lambda_cr = 205 and T0_cr = 19.07 °C for the bare panel (within 2 %)."""
    for inplane in ("immovable", "normal-only"):
        m = build(paper_panel(12, inplane=inplane))
        md = linear.modes(m, 40)
        fb = linear.flutter_boundary(linear.ModalAero.project(m, md.phi), 0.01)
        assert fb.lambda_cr == pytest.approx(205.0, rel=0.02)
        T0 = linear.critical_temperature(m, thermal.prestress(m, "sine").KG)
        assert T0 == pytest.approx(19.07, rel=0.02), inplane
        # the uniform field buckles at about half the sine amplitude (REFERENCE.md)
        dT = linear.critical_temperature(m, thermal.prestress(m, "uniform").KG)
        assert 0.4 < dT / T0 < 0.6


def test_paper_single_patch_lowers_first_frequency():
    """The 0.0875 x 0.1 m patch (3.9 kg/m^2 where bonded, 2.5 x the laminate) lowers f11.

    The paper quotes 64.07 Hz with its (unpublished) patch; ours, on the 24 x 24 mesh of the
    built-in case, gives 59.5 Hz: the bare panel's 70.2 Hz minus the patch's mass, partly
    offset by its stiffness. Rayleigh bound: the patch's mass alone (2.5 x the laminate over
    the patch, weighted by the (1,1) shape sin^2 sin^2 averaged over the patch against 1/4
    over the panel, computed here in closed form) would lower f11 by
    1/sqrt(1 + 2.5 * A_p/A * avg_patch / 0.25); its stiffness raises it again, so that bound
    < f_patch / f_bare < 1. The paper's number is kept within 10 %.
    """
    from flutterquell.design.case import load_case
    case = load_case("paper-single")
    bare = linear.modes(build(paper_panel(20, patch=False)), 4)
    m = build(case)
    withp = linear.modes(m, 4)
    (p,) = case.patches
    a, b = case.panel.length, case.panel.width

    def mean_sin2(lo, hi, span):            # mean of sin^2(pi s / span) over [lo, hi]
        return 0.5 - span / (4 * np.pi * (hi - lo)) * (np.sin(2 * np.pi * hi / span) - np.sin(2 * np.pi * lo / span))

    share = m.patches[0].area / (a * b)
    avg = mean_sin2(*p.x, a) * mean_sin2(*p.y, b)
    mass_only = 1.0 / np.sqrt(1.0 + 2.5 * share * avg / 0.25)
    assert m.patches[0].area == pytest.approx((p.x[1] - p.x[0]) * (p.y[1] - p.y[0]))
    assert mass_only < withp.frequencies_hz[0] / bare.frequencies_hz[0] < 1.0
    assert withp.frequencies_hz[0] == pytest.approx(64.07, rel=0.10)


def test_open_circuit_equals_dense_rank_one_update():
    """Open circuit: K + theta theta^T / Cp (dense eig) == Woodbury shift-invert result."""
    m = build(paper_panel(12, patch=True))        # large enough for the sparse (ARPACK) path
    assert m.bending_mask.sum() > 200
    p = m.patches[0]
    Kd = m.K.toarray() + np.outer(p.theta, p.theta) / p.Cp
    bm = m.bending_mask
    Kc = Kd[np.ix_(bm, bm)] - Kd[np.ix_(bm, ~bm)] @ np.linalg.solve(Kd[np.ix_(~bm, ~bm)], Kd[np.ix_(~bm, bm)])
    w2 = la.eigh(Kc, m.M.toarray()[np.ix_(bm, bm)], eigvals_only=True)[:6]
    oc = linear.modes(m, 6, open_circuit=True)
    sc = linear.modes(m, 6)
    np.testing.assert_allclose(oc.omega**2, w2, rtol=1e-8)
    assert np.all(oc.omega >= sc.omega * (1 - 1e-12))
    assert oc.omega[0] > sc.omega[0] * 1.001      # the patch sits on the (1,1) antinode


def test_damped_boundary_found_and_sweep_shapes(iso_ss_model):
    md = linear.modes(iso_ss_model, 20)
    aero = linear.ModalAero.project(iso_ss_model, md.phi)
    F, Z = linear.sweep(aero, [0.0, 300.0, 600.0], 0.0)
    assert F.shape == (3, 6)
    # at lambda = 0 the modes are undamped, past coalescence one branch is unstable
    assert np.allclose(Z[0], 0.0, atol=1e-9)
    assert Z[2].min() < -1e-3


def test_force_per_volt_equals_thermal_analogue():
    """A field V/h_p strains free PZT by d31 V/h_p, like heating a layer with alpha = d31/h_p.

    Heating only the PZT layer (host alpha = 0) by 1 K must load the panel exactly like
    1 V across the patch: two independent code paths (thermal resultants vs. e31).
    """
    from flutterquell.design.case import case_from_dict
    from tests.helpers import builtin_dict
    d = builtin_dict("paper-single")
    hp = d["patch"][0]["thickness"]
    d31 = -190e-12
    d["materials"] = {
        "ply0": {"E1": 155e9, "E2": 8.07e9, "G12": 4.55e9, "nu12": 0.22, "rho": 1550.0, "alpha1": 0.0, "alpha2": 0.0},
        "pzt-analogue": {"E": 66e9, "nu": 0.31, "rho": 7800.0, "alpha": d31 / hp, "d31": d31,
                         "h31": -1.622e9, "E_max": 5e5},
    }
    d["laminate"]["material"] = "ply0"
    d["patch"][0]["material"] = "pzt-analogue"
    m = build(case_from_dict(d))
    load = thermal.prestress(m, "uniform").load
    theta = m.patches[0].theta
    np.testing.assert_allclose(load, theta, rtol=1e-12, atol=1e-12 * np.abs(theta).max())
    assert np.abs(theta).max() > 0


def _sine_galerkin_lambda_cr(n_terms: int = 6) -> float:
    """Undamped lambda_cr of the SS isotropic square on w = sum_m q_m sin(m pi x/a) sin(pi y/b).

    Closed-form integrals (nondimensional x/a, weight 4): stiffness pi^4 (m^2 + 1)^2, unit
    mass, aerodynamic coupling int phi_m d(phi_n)/dx = 2 m n (1 - (-1)^(m+n)) / (m^2 - n^2);
    bisection on the first complex eigenvalue of K + lambda A.
    """
    m = np.arange(1, n_terms + 1)
    K = np.diag(np.pi**4 * (m**2 + 1.0) ** 2)
    mi, ni = np.meshgrid(m, m, indexing="ij")
    with np.errstate(divide="ignore", invalid="ignore"):
        A = np.where(mi != ni, 2.0 * mi * ni * (1.0 - (-1.0) ** (mi + ni)) / (mi**2 - ni**2), 0.0)

    def flutters(lam):
        return np.any(np.abs(np.linalg.eigvals(K + lam * A).imag) > 1e-9)
    lo, hi = 0.0, 2000.0
    while hi - lo > 1e-7 * hi:
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if flutters(mid) else (mid, hi)
    return hi


def test_paper_basis_on_degenerate_square_matches_sine_galerkin(iso_ss_model):
    """Square isotropic panel: (m,1) and (1,m) are degenerate and the eigensolver mixes them;
    the paper basis (whole clusters) must still give the six-term sine Galerkin lambda_cr
    (511.8) within 0.5 % (taking only the best-projecting mode of each pair gives 486)."""
    from flutterquell.design import modal
    md = linear.modes(iso_ss_model, 40)
    idx = modal.paper_basis(md)
    lam = linear.flutter_boundary(linear.ModalAero.project(iso_ss_model, md.phi[:, idx])).lambda_cr
    assert lam == pytest.approx(_sine_galerkin_lambda_cr(6), rel=0.005)
    assert _sine_galerkin_lambda_cr(12) == pytest.approx(512.6, rel=1e-3)   # the published converged value


def test_lambda_over_lambda_cr_in_analysis():
    """analyze reports the case's lambda over the full-model lambda_cr."""
    from flutterquell.design.analysis import analyze
    from flutterquell.design.case import case_from_dict
    from tests.helpers import builtin_dict

    d = builtin_dict("paper-dual")
    r = analyze(case_from_dict(d), n_modes=4)
    assert r.lambda_over_lambda_cr == pytest.approx(d["flow"]["lambda"] / r.lambda_cr, rel=1e-12)
    assert r.to_json()["lambda_over_lambda_cr"] > 1.0          # paper-dual flutters at lambda = 400
