"""The parametric perturbed plant (design/parametric.py) against full rebuilds on the nominal
shapes (design/galerkin.py: the perturbed FE model assembled and reduced), and its use by
campaign samples (structure.plant)."""
from __future__ import annotations

import copy

import numpy as np
import pytest
import tomllib

from tests.envelope_helpers import FAST_SPEC, TINY_CASE, tiny_dir  # noqa: F401

PLY_PATTERN = np.array([1.0, -1.0, 0.5, 0.0, -0.5, 1.0, 0.0, -1.0])      # degrees per unit offset


def _hot_tiny() -> dict:
    """The tiny case (finer mesh), heated (sine field, half its buckling amplitude): the thermal load case
    and its geometric stiffness are part of the reduced model."""
    d = tomllib.loads(TINY_CASE)
    d["thermal"] = {"distribution": "sine", "ratio_to_critical": 0.5}
    # a finer mesh than the tiny case's, so that the in-plane space (242 DOFs) is much larger
    # than the Galerkin basis (about 80): the test sees the in-plane projection error
    d["mesh"] = {"nx": 12, "ny": 12}
    d["patch"][0]["elements"] = [[i, j] for i in range(4, 8) for j in range(4, 8)]
    return d


@pytest.fixture(scope="module")
def hot():
    from flutterquell.design import parametric, simulate
    from flutterquell.design.case import case_from_dict
    d = _hot_tiny()
    setup = simulate.reduced_setup(case_from_dict(d, "<tiny-hot>"))
    return d, setup, parametric.ParametricPlant(setup)


def _perturbed(d: dict, E=1.0, rho=1.0, offsets=None) -> dict:
    from flutterquell.harness.campaign.sample import perturbed_case
    offsets = np.zeros(len(d["laminate"]["angles_deg"])) if offsets is None else offsets
    return perturbed_case(d, {"E_scale": E, "rho_scale": rho, "ply_angle_offset_deg": list(offsets)})


def _both(d, setup, pp, dp):
    """(parametric, rebuilt) reduced models of the perturbed case dict ``dp``, the parametric
    one in the rebuilt one's modal coordinates (the two Ritz bases differ by sign only)."""
    from flutterquell.design import simulate
    from flutterquell.design.case import case_from_dict
    case = case_from_dict(dp, "<p>")
    full = simulate.projected_setup(case, setup.rom.phi, boundaries=False).rom
    par, _ = pp.reduced(case.laminate)
    bm = setup.model.bending_mask
    X = np.linalg.lstsq(par.phi[bm], full.phi[bm], rcond=None)[0]
    # same modes, same order: the two Ritz bases differ by sign and a rotation of the size of
    # the model difference itself (1e-5 measured)
    assert np.allclose(np.abs(X), np.eye(len(X)), atol=1e-3)
    return par, full, X


def _to(A: np.ndarray, X: np.ndarray, k: int) -> np.ndarray:
    for ax in range(A.ndim - k, A.ndim):
        A = np.moveaxis(np.tensordot(A, X, axes=([ax], [0])), -1, ax)
    return A


def _rel(a, b) -> float:
    return float(np.abs(a - b).max() / np.abs(b).max())


def test_nominal_point_is_the_nominal_model(hot):
    """At the nominal laminate the in-plane basis holds the exact responses and the Ritz
    transform is the identity: every term equals modal.reduce's (round-off, 1e-8)."""
    d, setup, pp = hot
    rom, T = pp.reduced(setup.case.laminate)
    r0 = setup.rom
    assert np.abs(np.abs(T) - np.eye(r0.n)).max() < 1e-8
    for k in ("omega", "K", "A", "G", "Q2", "C3", "b", "Kg", "S", "response_row", "w_peak"):
        assert _rel(getattr(rom, k), getattr(r0, k)) < 1e-8, k
    assert rom.labels == r0.labels


def test_scaling_the_host_alone_is_exact():
    """A patchless panel, host E x 1.07, rho x 0.93: every stiffness scales by 1.07 (the
    in-plane responses do not change), so omega scales by sqrt(1.07 / 0.93) exactly and the
    parametric model equals the rebuild to round-off (1e-8), thermal terms included."""
    from flutterquell.design import parametric, simulate
    from flutterquell.design.case import case_from_dict
    d = _hot_tiny()
    del d["patch"]
    d["shunt"] = {}
    setup = simulate.reduced_setup(case_from_dict(d, "<bare>"))
    pp = parametric.ParametricPlant(setup)
    par, full, X = _both(d, setup, pp, _perturbed(d, E=1.07, rho=0.93))
    assert _rel(par.omega, setup.rom.omega * np.sqrt(1.07 / 0.93)) < 1e-10
    for k, n in (("Q2", 3), ("C3", 4), ("Kg", 2), ("b", 1)):
        assert _rel(_to(getattr(par, k), X, n), getattr(full, k)) < 1e-8, k
    assert _rel(par.S, full.S) < 1e-8


@pytest.mark.parametrize("E,rho,sign", [(1.05, 0.95, 1.0), (0.95, 1.05, -1.0), (1.05, 1.05, 2.0)])
def test_perturbed_plant_matches_a_rebuild(hot, E, rho, sign):
    """Corners of the default spec box (E, rho +-5 %, plies up to 2 degrees; sign 2: 4 degrees).
    The ABD, thermal resultants and mass are exact; only the in-plane condensation is a
    Galerkin solve. Its basis holds the linear in-plane fields and their first-order
    sensitivities, so the linear model (frequencies, flutter boundary, load terms) is off by
    the square of a first-order remainder: 1e-7 asserted (2e-9 measured at 4 degrees). The
    mode-pair responses have no sensitivity vectors: C3 within 1e-4 of its largest entry,
    Q2 1e-5 (8.5e-6 and 8e-7 measured at 4 degrees)."""
    from flutterquell.design import linear
    d, setup, pp = hot
    par, full, X = _both(d, setup, pp, _perturbed(d, E, rho, sign * PLY_PATTERN))
    assert _rel(par.omega, full.omega) < 1e-7
    mu = setup.case.flow.mu_over_mach
    for T in (0.0, setup.dT):
        fp, ff = linear.flutter_boundary(par.aero(T), mu), linear.flutter_boundary(full.aero(T), mu)
        assert abs(fp.lambda_cr / ff.lambda_cr - 1) < 1e-7
        assert abs(fp.lambda_cr_damped / ff.lambda_cr_damped - 1) < 1e-7
    for k, n, tol in (("Q2", 3, 1e-5), ("C3", 4, 1e-4), ("Kg", 2, 1e-7), ("b", 1, 1e-7), ("response_row", 1, 1e-7)):
        assert _rel(_to(getattr(par, k), X, n), getattr(full, k)) < tol, k
    assert _rel(par.S, full.S) < 1e-7
    assert par.labels == full.labels
    assert par.D110 == pytest.approx(full.D110, rel=1e-14) and par.rho_h == pytest.approx(full.rho_h, rel=1e-14)


def test_galerkin_error_is_quadratic_in_the_ply_offsets(hot):
    """The in-plane Galerkin error of C3 (no sensitivity vectors for the mode pairs) grows as
    the square of the angle offsets: doubling them multiplies it by about 4 (2.5..6)."""
    d, setup, pp = hot
    err = []
    for k in (1.0, 2.0):
        par, full, X = _both(d, setup, pp, _perturbed(d, offsets=k * PLY_PATTERN))
        err.append(_rel(_to(par.C3, X, 4), full.C3))
    assert 2.5 < err[1] / err[0] < 6.0, err


def test_another_stacking_is_refused(hot):
    from flutterquell.design import parametric
    from flutterquell.design.case import case_from_dict
    d, setup, pp = hot
    d2 = copy.deepcopy(d)
    d2["laminate"]["angles_deg"] = d2["laminate"]["angles_deg"][:4]
    with pytest.raises(parametric.ParametricError, match="ply count"):
        pp.reduced(case_from_dict(d2, "<4 plies>").laminate)


def test_spec_plant_key():
    from flutterquell.harness.campaign import spec as campaign_spec
    assert campaign_spec.parse({}).resolved()["structure"]["plant"] == "parametric"
    with pytest.raises(campaign_spec.SpecError, match="structure.plant"):
        campaign_spec.parse({"structure": {"plant": "fast"}})


@pytest.mark.slow          # designs the tiny case (about 25 s of CPU)
def test_a_campaign_sample_is_the_same_with_either_plant(tiny_dir):  # noqa: F811
    """One sample of the tiny design with structure.plant = "parametric" and "rebuild": the
    same draws and the same outcome (the tiny mesh's in-plane space is inside the Galerkin
    basis, so the two plants agree to round-off: amplitudes within 1e-6)."""
    from flutterquell.harness import cluster
    from flutterquell.harness.campaign import sample as campaign_sample, spec as campaign_spec
    payload = cluster.payload(tiny_dir)
    rows = {}
    for plant in ("parametric", "rebuild"):
        spec = campaign_spec.parse({**tomllib.loads(FAST_SPEC), "structure": {"plant": plant}}).resolved()
        rows[plant] = campaign_sample.run_sample(payload, spec, 3, 0)
    a, b = rows["parametric"], rows["rebuild"]
    assert a["error"] is None and b["error"] is None
    assert a["parameters"] == b["parameters"]
    for k, m in b["metrics"].items():
        assert a["metrics"][k]["state"] == m["state"]
        assert a["metrics"][k]["amplitude_w_over_h"] == pytest.approx(m["amplitude_w_over_h"], rel=1e-6)
