"""Suppression design (issue 4): LQR + Kalman, shunts, placement, design.json, and the
paper's suppression claims checked in the nonlinear plant with the reference law.

Pass criteria from the paper (Moon & Kim, Figs. 9-17): "completely suppressed" -> the
oscillation amplitude (half peak-to-peak over the last 10 cycles) below 1 % of the
uncontrolled limit cycle's; "peak reduced by about 60 %" -> 60 +- 10 points. A heated panel
with a patch keeps a static thermal deflection, which no oscillation criterion should count.
"""
from __future__ import annotations

import copy
import json

import numpy as np
import pytest
import scipy.signal

from flutterquell.design import design_file, observer, simulate, statespace, suppression
from flutterquell.design.case import case_from_dict, load_case
from flutterquell.design.designer import design_case
from flutterquell.design.lqr import DesignError

from tests.helpers import AL, builtin_dict


@pytest.fixture(scope="module")
def single_setup():
    return simulate.reduced_setup(load_case("paper-single"))


def test_zoh_discretisation_matches_scipy(single_setup):
    rom = single_setup.rom
    lp = statespace.linearize(rom, 290.0, 0.01)
    Ad, Bd = statespace.discretize(lp.A, lp.B, 1e-4)
    Ad2, Bd2, *_ = scipy.signal.cont2discrete((lp.A, lp.B, np.eye(lp.A.shape[0]), 0), 1e-4, method="zoh")
    np.testing.assert_allclose(Ad, Ad2, rtol=1e-10, atol=1e-12)
    np.testing.assert_allclose(Bd, Bd2, rtol=1e-10, atol=1e-12 * np.abs(Bd).max())


def test_active_design_gains_and_current_estimator(single_setup):
    a = suppression.design_active(single_setup)
    # closed loops stable, open loop unstable (the panel flutters at lambda = 290)
    assert np.max(np.real(np.linalg.eigvals(a.plant.A))) > 0
    assert np.max(np.abs(a.lqr.poles)) < 1 and np.max(np.abs(a.kalman.poles)) < 1
    # python-control's dlqe on the unscaled problem gives the predictor gain L = Ad M
    import control
    kf = a.kalman
    Lpc, _, _ = control.dlqe(a.lqr.Ad, kf.Gd, kf.C, kf.Qn, kf.Rn)
    # Normwise, not entrywise: two Riccati solvers on a lightly damped 42-state problem agree to
    # cond(DARE) * eps ~ 1e-8 in norm, while a small entry may move by 1e-6 of itself with the
    # BLAS kernel (K[22, 1] moved 1.7e-6 between two x86-64 machines); 1e-5 keeps a wrong gain
    # (the predictor gain instead of the filter gain differs by O(1)) far outside.
    assert np.linalg.norm(kf.L - np.asarray(Lpc)) <= 1e-5 * np.linalg.norm(kf.L)
    # Riccati: the discrete gain minimises the cost -> K = (R + B'PB)^-1 B'PA
    import scipy.linalg as la
    P = la.solve_discrete_are(a.lqr.Ad, a.lqr.Bd, a.lqr.weights.Q, a.lqr.weights.R)
    B, A_ = a.lqr.Bd, a.lqr.Ad
    K = np.linalg.solve(a.lqr.weights.R + B.T @ P @ B, B.T @ P @ A_)
    assert np.linalg.norm(a.lqr.K - K) <= 1e-5 * np.linalg.norm(K)          # normwise, as above


def _iso_case(sensor_y, patch_x=(0.05, 0.15), lam=0.0, modes=([1, 1], [2, 1], [1, 2]), patch_y=(0.1, 0.15)):
    return case_from_dict({
        "name": "iso-check",
        "panel": {"length": 0.3, "width": 0.3},
        "laminate": {"material": "al", "angles_deg": [0.0], "ply_thickness": 0.001},
        "mesh": {"nx": 12, "ny": 12},
        "flow": {"lambda": lam},
        "materials": {"al": dict(AL)},
        "patch": [{"name": "p1", "thickness": 0.0005, "x": list(patch_x), "y": list(patch_y)}],
        "reduction": {"modes": [list(m) for m in modes]},
        "sensor": [{"kind": "displacement", "x": 0.2, "y": sensor_y}],
    })


def test_sensor_on_a_nodal_line_is_named():
    """A sensor at y = b/2 cannot see the (1, 2) mode: one clear error naming it.

    Checked on the bare plate, whose modes keep their symmetry exactly (a patch that could
    drive the (1, 2) mode would also shift its nodal line).
    """
    from flutterquell.design import sensors as S
    from flutterquell.design.modal import add_sensor_rows
    import dataclasses
    case = _iso_case(0.15)
    bare = dataclasses.replace(case, patches=())
    s = simulate.reduced_setup(bare)
    plant = statespace.linearize(s.rom, 100.0, 0.01)
    sens = S.sensors_from_case(bare, s.rom.h, s.rom.omega[0])
    add_sensor_rows(s.rom, s.model, [(x.x, x.y) for x in sens])
    C, _ = S.output_matrices(sens, s.rom, plant)
    # damped by the flow (lambda = 100, mu/M = 0.01: Re s < 0), the unseen mode is detectable
    rows = observer.check_observable(plant, s.rom, C, sens)
    assert [r["mode"] for r in rows] == [[1, 2]] and rows[0]["stable"] and rows[0]["eigenvalue"][0] < 0
    # without aerodynamic damping it is undamped (Re s = 0): not detectable, named
    still = statespace.linearize(s.rom, 100.0, 0.0)
    with pytest.raises(DesignError, match=r"not detectable.*\(1, 2\)"):
        observer.check_observable(still, s.rom, C, sens)
    # off the nodal line the same sensor sees every mode
    sens2 = [S.Sensor("ok", "displacement", 0.2, 0.1, sigma=1e-6)]
    add_sensor_rows(s.rom, s.model, [(0.2, 0.1)])
    C2, _ = S.output_matrices(sens2, s.rom, plant)
    observer.check_observable(plant, s.rom, C2, sens2)


def test_patch_symmetric_about_a_nodal_line_is_named():
    """A patch centred on x = a/2 exerts no force on the antisymmetric (2, 1) mode: with no
    flow (lambda = 0) nothing damps it, so the design is not stabilisable and names it."""
    s = simulate.reduced_setup(_iso_case(0.1, patch_x=(0.1, 0.2), modes=([1, 1], [2, 1])))
    with pytest.raises(DesignError, match=r"not stabilisable.*\(2, 1\)"):
        suppression.design_active(s)


def test_a_stable_mode_the_patch_cannot_move_is_accepted_and_recorded():
    """Issue #31: stabilisability, not controllability. A patch centred on y = b/2 exerts no force
    on the (1, 2) mode, and the flow (which couples modes along x only) keeps it so; at lambda =
    100 (below flutter) the flow damps it: the design is made and says which mode it leaves."""
    s = simulate.reduced_setup(_iso_case(0.1, lam=100.0, modes=([1, 1], [1, 2]), patch_y=(0.1, 0.2)))
    a = suppression.design_active(s)
    assert [r["mode"] for r in a.lqr.uncontrollable] == [[1, 2]]
    assert a.lqr.uncontrollable[0]["eigenvalue"][0] < 0
    assert np.max(np.abs(a.lqr.poles)) < 1.0


@pytest.mark.parametrize("name", ["paper-single", "paper-dual", "paper-thermal-20", "paper-thermal-30"])
def test_default_sensors_observable_for_builtin_cases(name):
    s = simulate.reduced_setup(load_case(name))
    a = suppression.design_active(s)
    assert len(a.sensors) == 2


@pytest.fixture(scope="module")
def designs(request):
    """paper-dual's from the session's run folder (conftest.paper_dual_run: ``flutterquell
    design`` is design_case(verify=True) on the compiled plant, the same call as below; the
    design and its verification histories, read back), the others designed here when asked."""
    def dual():
        run = request.getfixturevalue("paper_dual_run")
        with np.load(run / "design_verification.npz") as z:
            hist = {k: z[k] for k in z.files}
        return json.loads((run / "design.json").read_text(encoding="utf-8")), hist
    return {"paper-dual": dual, "folder": request.getfixturevalue("tmp_path_factory").mktemp("cases")}


def _design(designs, name):
    """The verified design of a built-in case, on the compiled plant as ``flutterquell design``
    runs it (the numpy plant is the compiled one's reference: tests/test_cplant.py), with the
    single-point law: these are the paper's claims about its one law (the verification is of
    that law; the scheduled law is judged in tests/test_schedule.py)."""
    from flutterquell.workflow import switch_on_runner, plant_class
    from tests.helpers import single_point_file
    if callable(designs.get(name)):
        designs[name] = designs[name]()
    if name not in designs:
        case = load_case(str(single_point_file(name, designs["folder"])))
        designs[name] = design_case(case, verify=True, plant_factory=plant_class("c"),
                                    switch_on_runner=switch_on_runner)
    return designs[name]


# paper-single's verified design (about 45 s) is in the slow set: in the default suite its law
# meets Figs. 9-10 in the loop (sil_tests/test_sil.py::test_scenario[*-paper-single-active] and
# [*-paper-single-passive], the committed design) and the designer's path is the one paper-dual
# takes here; test_reproducible.py::test_redesign_matches_the_committed_design[paper-single]
# (slow) ties a fresh paper-single design to the committed one
SINGLE_SLOW = pytest.param("paper-single", marks=pytest.mark.slow)
SINGLE_SLOW_COMPLETE = pytest.param("paper-single", "complete", marks=pytest.mark.slow)


@pytest.mark.parametrize("name", [SINGLE_SLOW, "paper-dual",
                                  # the heated cases design in ~1 min each: in the slow set
                                  pytest.param("paper-thermal-20", marks=pytest.mark.slow),
                                  pytest.param("paper-thermal-30", marks=pytest.mark.slow)])
def test_active_suppresses_the_paper_limit_cycles(designs, name):
    """Figs. 9, 12, 14, 16: complete suppression, the voltage inside saturation or saturating gracefully."""
    d, hist = _design(designs, name)
    m = d["verification"]["active"]
    assert m["uncontrolled_amplitude_w_over_h"] > 0.05          # there was a limit cycle
    assert m["controlled_amplitude_w_over_h"] < 0.01 * m["uncontrolled_amplitude_w_over_h"]
    assert m["settling_cycles"] is not None and m["settling_cycles"] < 30
    assert m["max_command_ratio"] <= 1.0 + 1e-12
    assert np.all(np.abs(hist["active_command"]) <= 1.0 + 1e-12)


@pytest.mark.parametrize("name, claim", [SINGLE_SLOW_COMPLETE, ("paper-dual", "complete"),
                                         pytest.param("paper-thermal-20", 60.0, marks=pytest.mark.slow)])
def test_shunts_in_the_nonlinear_plant(designs, name, claim):
    """Figs. 10, 13, 15: one shunt / two shunts suppress; at T0 = 20 °C the paper's ~60 % (its
    peak reduction) is judged on the oscillation, as the SIL criterion: at least claim - 10 %
    (the peak holds the static thermal deflection, which no shunt removes)."""
    d, _ = _design(designs, name)
    m = d["verification"]["passive"]
    if claim == "complete":
        # still decaying at the end of the window for the lightly damped single shunt
        assert m["amplitude_reduction_percent"] > 90.0
    else:
        assert m["amplitude_reduction_percent"] >= claim - 10.0
        assert m["static_w_over_h"] < 0.0            # the bottom patches bend the heated panel down
    for s in d["shunts"]:
        assert s["R_ohm"] > 0 and s["L_henry"] > 0 and s["area_m2"] > 0 and s["Cp_farad"] > 0


def test_design_json_contract(designs, paper_dual_run, tmp_path):
    d, hist = _design(designs, "paper-dual")
    # the text flutterquell design wrote of the designed dict (numpy arrays and all)
    text = (paper_dual_run / "design.json").read_text(encoding="utf-8")
    assert design_file.dumps(json.loads(text)) == text        # deterministic round trip
    assert design_file.dumps(d) == text
    j = json.loads(text)
    assert j["schema"] == design_file.SCHEMA
    A = np.array(j["active"]["discrete_model"]["A"]); K = np.array(j["active"]["lqr"]["K"])
    assert A.shape[0] == A.shape[1] == K.shape[1] and K.shape[0] == 2
    assert [s["mode"] for s in j["shunts"]] == [[1, 1], [2, 1]]
    assert set(j["shunts"][0]) >= {"mode", "R_ohm", "L_henry", "Cp_farad", "area_m2"}
    fl = j["flutter"]
    assert fl["lambda_over_lambda_cr_damped"] == pytest.approx(j["model"]["lambda"] / fl["lambda_cr_full_damped"])
    assert fl["lambda_over_lambda_cr_damped"] > 1.0                  # paper-dual flutters at lambda = 400
    sw = j["sweeps"]["shunt"]
    assert len(sw["L_at_fixed_R"]["L_henry"]) == len(sw["L_at_fixed_R"]["frequency_hz"])
    # issue 15: tolerance-robust shunts, the paper's values beside ours, the sweeps span both
    for s in j["shunts"]:
        assert s["tolerance"] == {"R_percent": 5.0, "L_percent": 5.0, "Cp_percent": 10.0}
        assert s["zeta_min_nominal"] >= s["zeta_min_worst"] > 0.0
    assert j["passive"]["zeta_min_worst"] >= j["passive"]["exact_component_optimum"]["zeta_min_worst"]
    for path in ("L_at_fixed_R", "L_at_optimal_R"):
        Ls = sw[path]["L_henry"]
        for mark in [sw["marks"]["ours"], *sw["marks"]["paper"]]:
            assert min(Ls) < mark["L_henry"] < max(Ls)
    Rs = sw["R_at_optimal_L"]["R_ohm"]
    assert all(min(Rs) < mark["R_ohm"] < max(Rs) for mark in [sw["marks"]["ours"], *sw["marks"]["paper"]])
    check = j["paper_shunt_check"]
    assert [c["R_ohm"] for c in check] == [[1653.0, 787.0], [1653.0e3, 787.0e3]]
    assert all("nonlinear_ideal_circuit" in c and "zeta_min" in c for c in check)
    assert j["flutter"]["lambda_over_lambda_cr"] == pytest.approx(400.0 / j["flutter"]["lambda_cr_full"])
    assert j["basis_warning"] is None
    out = design_file.write_folder(tmp_path / "d", {"design.json": text})
    assert design_file.read(out)["case"]["name"] == "paper-dual"


def test_failed_design_leaves_no_folder(tmp_path):
    from flutterquell.cli import main
    f = tmp_path / "bare.toml"
    f.write_text('name = "bare"\n[panel]\nlength = 0.3\nwidth = 0.3\n[laminate]\nmaterial = "graphite-epoxy"\n'
                 'angles_deg = [45, -45, 90, 0, 0, 90, -45, 45]\nply_thickness = 0.000125\n[flow]\nlambda = 290.0\n')
    assert main(["design", str(f), "--out", str(tmp_path / "out")]) == 4
    assert not (tmp_path / "out").exists()


def test_ga_placement_in_a_case_file():
    """placement = "ga" replaces the given layout: six elements per patch, no overlap, on target."""
    from flutterquell.design.patch_layout import apply_placement
    d = copy.deepcopy(builtin_dict("paper-dual"))
    d["placement"] = "ga"
    case, summary = apply_placement(case_from_dict(d))
    p11, p21 = case.patches
    assert len(p11.elements) == len(p21.elements) == 6
    assert not set(p11.elements) & set(p21.elements)
    # (1,1) patch around the middle of the panel, (2,1) patch off the x = a/2 nodal line
    cx11 = np.mean([ix for ix, _ in p11.elements]) + 0.5
    cx21 = np.mean([ix for ix, _ in p21.elements]) + 0.5
    assert abs(cx11 - 4.0) < 2.0 and abs(cx21 - 4.0) > 1.0
    assert summary["fitness"] > 0.5


def test_velocity_acceleration_and_patch_sensors(single_setup):
    """Every sensor kind designs and runs: the accelerometer's D term and the patch charge."""
    import dataclasses
    case = dataclasses.replace(single_setup.case, extra={**single_setup.case.extra, "sensor": [
        {"kind": "velocity", "x": 0.225, "y": 0.15},
        {"kind": "acceleration", "x": 0.09, "y": 0.12},
        {"kind": "patch", "patch": "p1"}]})
    s = dataclasses.replace(single_setup, case=case)
    a = suppression.design_active(s)
    assert [x.kind for x in a.sensors] == ["velocity", "acceleration", "patch"]
    assert np.abs(a.kalman.D[1]).max() > 0 and np.abs(a.kalman.D[0]).max() == 0
    assert all(x.sigma > 0 for x in a.sensors)
    law = a.law()
    u = law.step(np.array([1e-3, 1.0, 1e-8]))
    assert np.all(np.abs(u) <= 1.0)
    assert not law.fault
    u = law.step(np.array([np.nan, 0.0, 0.0]))
    assert law.fault and np.all(u == 0.0)
