"""Flight envelope: linear boundaries of the fixed firmware, its margins, nonlinear outcomes.

Expected values come from outside the envelope code: ``analyze`` (the open-loop boundary),
the separation principle (closed-loop eigenvalues of a matched plant = the LQR poles and the
estimator poles the designer reported), the linear boundary of the reduced model (where the
nonlinear uncontrolled panel starts a limit cycle).
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from tests.envelope_helpers import tiny_dir  # noqa: F401  (session fixture)

REPO = Path(__file__).resolve().parent.parent
DUAL = REPO / "firmware_c" / "generated" / "paper-dual"
THERMAL = REPO / "firmware_c" / "generated" / "paper-thermal-20"


@pytest.fixture(scope="module")
def dual():
    from flutterquell.harness import operating_point
    return operating_point.load_nominal(DUAL)


def test_open_boundary_equals_analyze_at_the_case_temperature(tiny_dir):  # noqa: F811
    """lambda_cr_open at the case's temperature is analyze's lambda_cr (heated: paper-thermal-20,
    sine 20 C, beyond buckling as analyze reports it; unheated: the tiny case)."""
    from flutterquell.design.analysis import analyze
    from flutterquell.design.case import load_case
    from flutterquell.harness import operating_point, stability
    nom = operating_point.load_nominal(THERMAL)
    ref = analyze(load_case("paper-thermal-20")).lambda_cr
    got = stability.lambda_cr_open(nom.setup, nom.T_case, nom.T_buckling)
    assert nom.T_case == pytest.approx(20.0)
    assert got == pytest.approx(ref, rel=1e-9)
    tiny = operating_point.load_nominal(tiny_dir)
    from flutterquell.design.case import case_from_text

    from tests.envelope_helpers import TINY_CASE
    assert stability.lambda_cr_open(tiny.setup, 0.0, tiny.T_buckling) == pytest.approx(
        analyze(case_from_text(TINY_CASE)).lambda_cr, rel=1e-9)


def test_rebuilt_plant_is_the_designs_discrete_model(dual):
    """At the design point the harness's own rebuild reproduces design.json's discrete model."""
    from flutterquell.harness import stability
    Ap, Bp, Cp = stability.plant_discrete(dual.setup, dual.sensors, dual.Ts, dual.lam, dual.T_case)
    dm = dual.design["active"]["discrete_model"]
    n = len(dm["A"])
    for got, ref in ((Ap[:n, :n], dm["A"]), (Bp[:n], dm["B"]), (Cp[:, :n], dm["C"])):
        ref = np.asarray(ref)
        assert np.max(np.abs(got - ref)) <= 1e-9 * np.max(np.abs(ref))


def test_closed_loop_at_design_point_has_the_designed_poles(dual):
    """Separation principle: plant + current estimator + LQR on the design's own model has the
    LQR poles, the estimator poles (both from design.json) and one zero per patch and input memory."""
    from flutterquell.harness import stability
    law = stability.Law.from_design(dual.design)
    plant = (np.block([[law.Ad, np.zeros((len(law.Ad), law.Bd.shape[1]))],
                       [np.zeros((law.Bd.shape[1], len(law.Ad) + law.Bd.shape[1]))]]),
             np.vstack([law.Bd, np.eye(law.Bd.shape[1])]), np.hstack([law.C, law.D]))
    eig = np.linalg.eigvals(stability.closed_loop(plant, law.controller()))
    a = dual.design["active"]
    designed = [complex(*p) for p in a["lqr"]["poles"]] + [complex(*p) for p in a["observer"]["poles"]]
    designed += [0.0] * (2 * law.Bd.shape[1])
    assert len(eig) == len(designed)
    left = list(eig)
    for p in designed:                        # match every designed pole to a distinct eigenvalue
        k = int(np.argmin([abs(e - p) for e in left]))
        assert abs(left[k] - p) < 1e-6, (p, left[k])
        left.pop(k)


def test_margins_at_the_design_point(dual):
    """Margins are consistent with the boundaries and with instability just past them."""
    from flutterquell.harness import stability
    b = stability.boundaries(dual, dual.T_case)
    m = stability.margins(dual, b)
    assert m["stable_at_design_point"]
    assert m["lambda_margin_active"] == pytest.approx(b["lambda_cr_active"] / 400.0)
    assert m["lambda_margin_active"] > 1.0            # the active loop holds the design point
    assert m["gain_margin_upper_db"] > 0 > m["gain_margin_lower_db"]
    assert 0 < m["phase_margin_deg"] < 180
    assert m["active_law"] == "scheduled"             # paper-dual's firmware is gain-scheduled
    plant = stability.plant_discrete(dual.setup, dual.sensors, dual.Ts, dual.lam, dual.T_case)
    ctrl = stability.Law.of_firmware(dual.design)(dual.lam, dual.T_case).controller()   # the firmware's law there
    d = m["delay_margin_samples"]
    rho = lambda g=1.0, k=0: stability.spectral_radius(stability.closed_loop(plant, ctrl, g, k))
    assert rho(1.0, d) < 1.0 < rho(1.0, d + 1)
    g = 10 ** (m["gain_margin_upper_db"] / 20)
    assert rho(0.99 * g) < 1.0 < rho(1.01 * g)


def test_scheduled_intervals_are_the_firmware_law_s(dual):
    """A scheduled design's active intervals are those of the law its firmware runs at each lambda
    (the tables blended there), not of the single-point law it was designed around (kept as
    ``fixed_gain``): every scanned lambda inside an active interval is stable with the blend, every
    one outside is not, and the two laws' intervals differ (the single-point law loses the low-lambda
    aerodynamic damping it was designed with)."""
    from flutterquell.harness import stability
    T = 0.0
    b = stability.boundaries(dual, T)
    at = stability.Law.of_firmware(dual.design)
    unstable = stability.active_unstable(dual.setup, dual.sensors, lambda lam: at(lam, T), dual.Ts, T)
    inside = lambda x, ivs: any(lo <= x and (hi is None or x <= hi) for lo, hi in ivs)
    for lam in np.linspace(20.0, 1500.0, 23):
        near_edge = any(abs(lam - e) < 1.0 for iv in b["stable_lambda_active"] for e in iv if e is not None)
        if not near_edge:
            assert inside(lam, b["stable_lambda_active"]) == (not unstable(lam)), lam
    assert b["active_law"] == "scheduled" and "stable_lambda_fixed_gain" in b
    assert b["stable_lambda_fixed_gain"] != b["stable_lambda_active"]


@pytest.mark.slow
def test_envelope_json_contract(tiny_dir, tmp_path):  # noqa: F811
    """envelope.json carries the issue's keys, every mode at every point, the linear boundaries
    per temperature; an active point above the active boundary does not decay, one below does."""
    import shutil

    from flutterquell.harness import envelope
    d = shutil.copytree(tiny_dir, tmp_path / "d")
    res = envelope.run(d, "200:300:2", "0:4:2", n_workers=2, progress=False)
    doc = json.loads((d / "envelope" / "envelope.json").read_text())
    assert {"lambda", "temperature", "linear", "points", "margins"} <= set(doc)
    for k in ("lambda_cr_open", "lambda_cr_active", "lambda_cr_passive"):
        assert len(doc["linear"][k]) == 2
    assert set(doc["points"][0]) >= {"lambda", "temperature", "mode", "state", "amplitude_w_over_h",
                                     "max_command_ratio", "settling_cycles"}
    # the design point (lambda 230, T 0) is inserted as a grid node (issue 30)
    assert sorted({(p["lambda"], p["temperature"], p["mode"]) for p in doc["points"]}) == sorted(
        (a, t, m) for a in (200.0, 230.0, 300.0) for t in (0.0, 4.0) for m in ("uncontrolled", "active", "passive"))
    act = envelope.states(res, "active")
    assert res["linear"]["lambda_cr_active"][0] < 300.0 and act[2, 0] != "decay"
    # issue 26: every active point says whether any law within u_max stabilises it; the
    # single-point law's failure above its boundary at 300 is not for want of authority
    assert all(isinstance(p["within_authority"], bool) for p in doc["points"] if p["mode"] == "active")
    assert all(p["within_authority"] == (p["authority_peak_command_ratio"] is not None and
                                         p["authority_peak_command_ratio"] <= 1.0)
               for p in doc["points"] if p["mode"] == "active")
    assert all("within_authority" not in p for p in doc["points"] if p["mode"] != "active")
    at_300 = [p for p in doc["points"] if p["mode"] == "active"
              and (p["lambda"], p["temperature"]) == (300.0, 0.0)]  # exact: the grid's end points (linspace)
    assert at_300[0]["within_authority"] is True
    assert {"gain_margin_upper_db", "phase_margin_deg", "delay_margin_samples", "lambda_margin_active",
            "lambda_margin_passive"} <= set(doc["margins"])


def test_uncontrolled_state_changes_at_the_linear_boundary(tiny_dir, tmp_path):  # noqa: F811
    """decay below, lco above the reduced model's boundary, to within the grid spacing."""
    import shutil

    from flutterquell.harness import envelope
    d = shutil.copytree(tiny_dir, tmp_path / "d")
    res = envelope.run(d, "150:300:6", "0:4:2", n_workers=2, progress=False, modes=("uncontrolled",))
    lams = np.array(res["lambda"])
    spacing = lams[1] - lams[0]
    st = envelope.states(res, "uncontrolled")
    for j, bound in enumerate(res["linear"]["lambda_cr_open_reduced"]):
        lco = lams[st[:, j] == "lco"]
        assert len(lco) and np.all(st[lams < lco.min(), j] == "decay")
        assert abs(lco.min() - bound) <= spacing, (lco.min(), bound)


@pytest.mark.parametrize("grid, message", [("300:200:5", "LO (300) must be below HI (200)"),
                                           ("100:200:1", "N must be at least 2"),
                                           ("100:200", "expected LO:HI:N")])
def test_bad_grid_is_a_keyed_error_before_any_work(tmp_path, capsys, grid, message):
    from flutterquell.cli import main
    assert main(["envelope", str(tmp_path), "--lambda", grid]) == 2     # no design.json needed to fail
    err = capsys.readouterr().err
    assert "--lambda" in err and message in err
    assert not (tmp_path / "envelope").exists()


def test_maps_draw_the_linear_boundaries_over_the_outcomes():
    """The figure draws each boundary at its envelope.json values, and colours every grid cell."""
    from flutterquell.envelope_figures import envelope_maps
    env = {"lambda": [100.0, 200.0, 300.0], "temperature": [0.0, 5.0], "distribution": "sine",
           "linear": {"lambda_cr_open": [250.0, 210.0], "lambda_cr_active": [None, 280.0],
                      "lambda_cr_passive": [260.0, 220.0]},
           "points": [{"lambda": a, "temperature": t, "mode": m, "state": "decay" if a < 250 else "lco"}
                      for a in (100.0, 200.0, 300.0) for t in (0.0, 5.0)
                      for m in ("uncontrolled", "active", "passive")],
           "design": {"lambda": 200.0, "temperature": 0.0}}
    fig = envelope_maps(env)
    ax = fig.axes[0]
    lines = {ln.get_label(): ln for ln in ax.get_lines()}
    assert np.allclose(lines["open loop (full model)"].get_xdata(), [250.0, 210.0])
    assert np.isnan(lines["active (linear)"].get_xdata()[0])
    mesh = ax.collections[0].get_array()
    assert mesh.size == 6 and sorted(set(np.asarray(mesh).ravel())) == [0.0, 1.0]


def test_campaign_histogram_counts_every_sample():
    from flutterquell.envelope_figures import campaign_histogram
    s = {"samples": 4, "failures": 1, "scores": [1e-3, 2e-2, 0.5, 1e9], "pass_fraction": 0.05,
         "failure_probability": {"estimate": 0.25, "ci95": [0.006, 0.806]}}
    ax = campaign_histogram(s).axes[0]
    assert sum(p.get_height() for p in ax.patches) == 4


def _nominal_is_sil_plant(folder) -> None:
    """operating_point and the SIL harness rebuild one plant from ``folder/design.json``."""
    from flutterquell.design import design_file
    from flutterquell.harness import operating_point
    from flutterquell.harness.plant import setup as plant_setup
    design = design_file.read(folder / "design.json")
    nom = operating_point.load_nominal(folder, design)
    dp = plant_setup.load(design)
    np.testing.assert_allclose(nom.setup.rom.omega, design["model"]["omega_rad_s"], rtol=1e-9)
    np.testing.assert_allclose(nom.setup.rom.omega, dp.setup.rom.omega, rtol=1e-12)
    assert (nom.Ts, nom.Tsh, nom.shunts) == (dp.Ts, dp.Ts_shunt, dp.shunts)
    assert [s.name for s in nom.sensors] == [s.name for s in dp.sensors]


def test_nominal_plant_is_the_sil_plant():
    """operating_point and the SIL harness rebuild one plant from design.json (plant_setup): the
    frequencies, sensors, shunts and periods are those of plant_setup.load, and of the design
    (model.omega_rad_s, to 1e-9)."""
    _nominal_is_sil_plant(REPO / "firmware_c" / "generated" / "paper-single")


@pytest.mark.slow
def test_nominal_plant_is_the_sil_plant_even_with_repeated_mode_labels(tmp_path):
    """A basis that lists one label twice (two distinct FE modes: the former centred 0.09 m patch
    of paper-single on its 20 x 20 mesh lists (3, 2) twice): the recorded basis indices, not the
    labels, select the modes, so the nominal plant is still the SIL plant."""
    from flutterquell.cli import main
    from flutterquell.design import design_file
    text = (REPO / "design" / "cases" / "paper-single.toml").read_text()
    text = (text.replace("nx = 24", "nx = 20").replace("ny = 24", "ny = 20")
            .replace("x = [0.1, 0.1875]", "x = [0.105, 0.195]").replace("y = [0.0875, 0.1875]", "y = [0.105, 0.195]")
            .replace("[shunt]\n", "[shunt]\nallow_fragile = true\n") + "\n[control]\nr = 3.16\n")
    case = tmp_path / "centred.toml"
    case.write_text(text)
    assert main(["design", str(case), "--out", str(tmp_path / "d"), "--no-verify"]) == 0
    labels = [tuple(m) for m in design_file.read(tmp_path / "d" / "design.json")["model"]["modes"]]
    assert len(set(labels)) < len(labels)                         # the case this guards
    _nominal_is_sil_plant(tmp_path / "d")


def test_perturbable_case_dict_is_the_sil_case():
    """The case dict a campaign perturbs is the case the SIL plant is built from (the design's
    patch elements, placement off), up to the order of each patch's elements."""
    from flutterquell.design import design_file
    from flutterquell.design.case import case_from_dict
    from flutterquell.harness.plant import setup as plant_setup
    design = design_file.read(DUAL / "design.json")
    a = plant_setup.case_of(design)
    b = case_from_dict(plant_setup.case_dict(design), design["case"]["source"])
    assert [p.name for p in a.patches] == [p.name for p in b.patches]
    for pa, pb in zip(a.patches, b.patches, strict=True):
        assert sorted(pa.elements) == sorted(pb.elements) and pa.area == pytest.approx(pb.area, rel=1e-12)
    assert (a.laminate, a.flow, a.thermal, a.mesh) == (b.laminate, b.flow, b.thermal, b.mesh)
    assert "placement" not in (b.extra or {})
