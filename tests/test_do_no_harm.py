"""Do no harm (issue 30): the per-point linear verdicts, the judgement against the uncontrolled
panel, the point check that refuses a state contradicting its growth, and the envelope's
design point on the grid.

The linear verdicts are checked against an independent computation: the stable lambda
intervals that :func:`harness.stability.boundaries` bisects (a separate scan of the same loops),
and the closed-loop eigenvalues built directly from the design's discrete model.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parent.parent
DUAL = REPO / "firmware_c" / "generated" / "paper-dual"


@pytest.fixture(scope="module")
def dual():
    from flutterquell.harness import operating_point
    return operating_point.load_nominal(DUAL)


def _inside(ivs, x, margin):
    """x inside one interval by more than ``margin`` (None: outside all by more than margin)."""
    for lo, hi in ivs:
        if lo + margin < x and (hi is None or x < hi - margin):
            return True
    if all(x < lo - margin or (hi is not None and x > hi + margin) for lo, hi in ivs):
        return False
    return None                                  # within margin of an edge: not tested


@pytest.mark.slow
@pytest.mark.parametrize("T", [0.0, 10.0])
def test_linear_verdicts_agree_with_the_bisected_intervals(dual, T):
    """At every lambda of a 200..800 grid, linear_at's stable flags are what the stable intervals
    (stability.boundaries, scanned and bisected to 1e-4) say, away from the edges (5 lambda)."""
    from flutterquell.harness import do_no_harm, stability
    b = stability.boundaries(dual, T)
    n = 0
    for lam in np.linspace(200.0, 800.0, 9):
        lin = do_no_harm.linear_at(dual, lam, T)
        for k in ("open", "active", "passive"):
            want = _inside(b[f"stable_lambda_{k}"], lam, 5.0)
            if want is not None:
                assert lin[f"{k}_stable"] is want, (k, lam, T, lin, b[f"stable_lambda_{k}"])
                assert (lin[f"{k}_radius"] < 1.0) is want    # the radius says the same as the flag
                n += 1
    assert n >= 20


def _single_point(nominal):
    """The nominal with its single-point law (design.json ``active``, the fixed-gain firmware's):
    the design without its schedule."""
    import dataclasses
    return dataclasses.replace(nominal, design={k: v for k, v in nominal.design.items() if k != "schedule"})


def test_active_radius_at_the_design_point_is_the_designed_poles(dual):
    """The single-point law (design.json ``active``) at the design point: its loop has the LQR and
    estimator poles (separation principle), linear_at's radius is the largest designed pole's
    modulus, to the 1e-6 of the pole match."""
    from flutterquell.harness import do_no_harm
    fixed = _single_point(dual)
    a = fixed.design["active"]
    poles = [complex(*p) for p in a["lqr"]["poles"]] + [complex(*p) for p in a["observer"]["poles"]]
    lin = do_no_harm.linear_at(fixed, dual.lam, dual.T_case)
    assert lin["active_radius"] == pytest.approx(max(abs(p) for p in poles), abs=1e-6)


def test_scheduled_active_radius_at_each_node_is_that_nodes_designed_poles(dual):
    """The scheduled law (the default) at a grid node is that node's law: linear_at's radius is the
    largest modulus of the node's own regulator and current-estimator poles, eig(A - B K) and
    eig((I - M C) A) of its tables (separation principle), to the 1e-6 of the pole match, at every
    node of the grid (5 x 5 since the session-8 re-design)."""
    from flutterquell.harness import do_no_harm
    sch = dual.design["schedule"]
    assert len(sch["points"]) == sch["lambda"]["n"] * sch["temperature"]["n"] >= 9
    for p in sch["points"]:
        A, B, C, K, M = (np.asarray(p[k], float) for k in "ABCKM")
        poles = np.concatenate([np.linalg.eigvals(A - B @ K), np.linalg.eigvals((np.eye(len(A)) - M @ C) @ A)])
        lin = do_no_harm.linear_at(dual, p["lambda"], p["temperature"])
        assert lin["active_radius"] == pytest.approx(np.max(np.abs(poles)), abs=1e-6), (p["lambda"], p["temperature"])


def test_scheduled_law_at_the_design_point_is_the_firmwares_blend(dual):
    """The design point (lambda 400, T 0) lies between the nodes lambda 350 and 500 on the T = 0
    edge (the 5 x 5 grid 200..800 of the session-8 re-design): law_at there is their bilinear
    blend, weights 2/3 and 1/3 by hand, and it is the blend
    the firmware loads (codegen.scheduled.ScheduledCoefficients.at, its arithmetic replayed), each
    table to 1e-12 of its scale; its loop is stable (design.json's schedule verification)."""
    from flutterquell.codegen import reference as ref
    from flutterquell.codegen import scheduled as sch
    from flutterquell.harness import do_no_harm
    d = dual.design
    pts = d["schedule"]["points"]
    assert (dual.lam, dual.T_case) == (400.0, 0.0)
    # exact: the grid's own nodes, written as given
    assert d["schedule"]["lambda"]["breakpoints"][1:3] == [350.0, 500.0]
    i350, i500 = (next(k for k, p in enumerate(pts) if (p["lambda"], p["temperature"]) == (lam, 0.0))
                  for lam in (350.0, 500.0))
    law = do_no_harm.law_at(d, dual.lam, dual.T_case)
    S = sch.ScheduledCoefficients.from_design(d, "double", ref.ControllerCoefficients.from_design(d, "double"))
    fw, status = S.at(dual.lam, 1, dual.T_case, 1)
    assert status == 0
    for name, got, fw_t in (("K", law.K, fw.K), ("M", law.M, fw.M), ("A", law.Ad, fw.A), ("B", law.Bd, fw.B),
                            ("C", law.C, fw.C)):
        want = 2.0 * np.asarray(pts[i350][name], float) / 3.0 + np.asarray(pts[i500][name], float) / 3.0
        scale = np.max(np.abs(want))
        assert np.max(np.abs(got - want)) <= 1e-12 * scale, name
        assert np.max(np.abs(fw_t - got)) <= 1e-12 * scale, name
    assert do_no_harm.linear_at(dual, dual.lam, dual.T_case)["active_stable"]


def test_law_at_follows_the_schedule(dual):
    """A 2 x 2 schedule whose grid point k carries the design's gains x (1 + 0.1 k): at a node
    law_at gives that node's gains, at the centre their mean (bilinear weights 1/4 by hand),
    and the plant tables, equal at every node, are the design's; without a schedule, the fixed law."""
    from flutterquell.harness import do_no_harm, stability
    a = dual.design["active"]
    dm = a["discrete_model"]
    K = np.asarray(a["lqr"]["K"], float)
    tab = lambda k: {"A": dm["A"], "B": dm["B"], "C": dm["C"], "D": dm["D"], "K": (K * (1 + 0.1 * k)).tolist(),
                     "M": a["observer"]["M"], "y_offset": [0.0] * len(dm["C"])}
    sch = {"lambda": {"lo": 200.0, "hi": 800.0, "n": 2}, "temperature": {"lo": 0.0, "hi": 10.0, "n": 2},
           "points": [tab(k) for k in range(4)], "robust_index": 0}        # k = i_lambda * n_T + j_T
    d = {**dual.design, "schedule": sch}
    fixed = stability.Law.from_design(dual.design)
    for lam, T, factor in ((200.0, 0.0, 1.0), (200.0, 10.0, 1.1), (800.0, 0.0, 1.2), (800.0, 10.0, 1.3),
                           (500.0, 5.0, 1.15)):
        got = do_no_harm.law_at(d, lam, T)
        assert np.max(np.abs(got.K - factor * K)) <= 1e-12 * np.max(np.abs(K)), (lam, T)
        assert np.max(np.abs(got.Ad - fixed.Ad)) <= 1e-12 * np.max(np.abs(fixed.Ad))
    # exact: no schedule, so both read the same design.json lists
    assert np.array_equal(do_no_harm.law_at(_single_point(dual).design, 500.0, 5.0).K, fixed.K)


def _o(state, amp, **kw):
    return {"state": state, "amplitude_w_over_h": amp, **kw}


@pytest.mark.parametrize("unc, law, lin, want", [
    (_o("decay", 1e-9), _o("decay", 1e-10), {"open_stable": True, "active_stable": True}, "ok"),
    (_o("decay", 1e-9), _o("lco", 0.26), {"open_stable": True, "active_stable": False}, "destabilises"),
    # the firmware run decays in its window but the linear loop is unstable: still harm
    (_o("decay", 1e-9), _o("decay", 1e-12), {"open_stable": True, "active_stable": False}, "destabilises"),
    (_o("lco", 0.905), _o("lco", 1.131, within_authority=True), {"open_stable": False}, "worse"),
    (_o("lco", 0.905), _o("lco", 1.131, within_authority=False), {"open_stable": False},
     "worse, beyond authority"),
    (_o("lco", 1.088), _o("lco", 1.122), {"open_stable": False}, "worse"),        # passive: 3.1 % > 2 %
    (_o("lco", 1.088), _o("lco", 1.100), {"open_stable": False}, "ok"),           # 1.1 % < 2 %
    (_o("lco", 0.3), _o("divergent", None), {"open_stable": False}, "worse"),
])
def test_judge(unc, law, lin, want):
    """The issue's own cases: λ 200 at 10 K (an lco where the panel decays), λ 600 (active 1.131
    against 0.905), λ 800 (passive 1.122 against 1.088)."""
    from flutterquell.harness import do_no_harm
    mode = "active" if "active_stable" in lin or "within_authority" in law else "passive"
    got = do_no_harm.judge(unc, law, mode, {"passive_stable": None, "active_stable": None, **lin})
    assert got["do_no_harm"] == want
    assert (got["do_no_harm_reason"] is None) == (want == "ok")


def test_summary_counts_failures_only():
    from flutterquell.harness import do_no_harm
    pts = [{"lambda": 1.0, "temperature": 0.0, "mode": "active", "do_no_harm": v, "do_no_harm_reason": "r"}
           for v in ("ok", "destabilises", "worse", "worse, beyond authority")]
    pts.append({"lambda": 1.0, "temperature": 0.0, "mode": "uncontrolled"})
    s = do_no_harm.summary(pts)
    assert s["failures"] == 2 and len(s["failing_points"]) == 2
    assert s["counts"] == {"active": {"ok": 1, "destabilises": 1, "worse": 1, "worse, beyond authority": 1}}


@pytest.mark.parametrize("point, message", [
    (dict(state="decay", growing=True), "growing"),
    (dict(state="decay", growth_per_cycle=1.0005, verdict_method="trend"), "fitted growth"),
    (dict(state="decay", verdict_method="linear", linear_radius=1.00055), "linear radius"),
    (dict(state="lco", verdict_method="linear", linear_radius=0.99), "linear radius"),
    (dict(state="divergent", amplitude_w_over_h=1.0), "divergent"),
    (dict(state="stable"), "not one of"),
])
def test_check_point_refuses_a_state_that_contradicts_its_growth(point, message):
    """λ 200, T 0 of the issue: 'decay' at a linear radius of 1.00055 is refused, as is any
    decay that grows; a consistent point passes."""
    from flutterquell.design.response import ResponseBug
    from flutterquell.harness.envelope import check_point
    base = {"lambda": 200.0, "temperature": 0.0, "mode": "active", "amplitude_w_over_h": 1e-8}
    with pytest.raises(ResponseBug, match=message):
        check_point({**base, **point})
    check_point({**base, "state": "lco", "growing": True, "growth_per_cycle": 1.0005, "verdict_method": "trend"})
    check_point({**base, "state": "decay", "growth_per_cycle": 0.9, "verdict_method": "trend"})


def test_design_point_is_a_grid_node():
    from flutterquell.harness.envelope import with_point
    g = np.linspace(200.0, 800.0, 9)
    # exact: inserted as given and sorted; 425 is a node of the linspace; 900 is outside the box
    assert list(with_point(g, 400.0)) == sorted([*g, 400.0])
    assert len(with_point(g, 425.0)) == 9 and len(with_point(g, 900.0)) == 9


def _res(failures: int, agrees: bool = True) -> dict:
    pts = [{"lambda": 200.0, "temperature": 0.0, "mode": "active", "do_no_harm": "destabilises",
            "do_no_harm_reason": "r"}] * failures
    from flutterquell.harness import do_no_harm
    return {"do_no_harm": do_no_harm.summary(pts),
            "design": {"sil_agreement": {"modes": {"active": {"envelope": "lco", "sil": "decay", "agrees": agrees}},
                                         "agrees": agrees}}}


@pytest.mark.parametrize("failures, agrees, status", [(0, True, 0), (2, True, 1), (0, False, 1)])
def test_envelope_exit_status_reflects_do_no_harm(tmp_path, monkeypatch, capsys, failures, agrees, status):
    """`flutterquell envelope` exits 1 (after writing) when a point does harm or the design point
    disagrees with SIL, 0 otherwise; each reason on a `not passed:` line."""
    from flutterquell.cli import main
    from flutterquell.harness import envelope
    monkeypatch.setattr(envelope, "run", lambda *a, **k: _res(failures, agrees))
    monkeypatch.setattr(envelope, "format_table", lambda res: "table")
    assert main(["envelope", str(tmp_path)]) == status
    err = capsys.readouterr().err
    assert ("do no harm: 2 point(s)" in err) == (failures == 2)
    assert ("design point disagrees with SIL: active lco (SIL decay)" in err) == (not agrees)


@pytest.mark.slow
def test_envelope_points_carry_do_no_harm(tmp_path):
    """On the tiny case (its design point inserted into the grid), every law point carries a
    do-no-harm verdict consistent with its own linear flag and state, the summary counts the
    failing ones, and the design point's states are those of SIL's nominal scenarios."""
    from flutterquell.cli import main
    from flutterquell.harness import do_no_harm, envelope

    from tests.envelope_helpers import make_tiny
    d = make_tiny(tmp_path / "tiny")
    assert main(["sil", str(d), "--quick"]) in (0, 1)           # sil/results.json, pass or fail
    res = envelope.run(d, "150:300:2", "0:4:2", n_workers=2, progress=False)
    assert 230.0 in res["lambda"]                                 # exact: the design lambda, inserted
    law_pts = [p for p in res["points"] if p["mode"] in do_no_harm.LAWS]
    assert law_pts and all(p["do_no_harm"] in do_no_harm.VERDICTS for p in law_pts)
    unc = {(p["lambda"], p["temperature"]): p for p in res["points"] if p["mode"] == "uncontrolled"}
    for p in law_pts:
        u = unc[(p["lambda"], p["temperature"])]
        if u["state"] == "decay" and p["state"] != "decay":
            assert p["do_no_harm"] == "destabilises"
        if u["linear_stable"] and p["linear_stable"] is False:
            assert p["do_no_harm"] == "destabilises"
        assert (p["linear_radius"] < 1.0) == p["linear_stable"] or abs(p["linear_radius"] - 1.0) < 1e-9
    assert res["do_no_harm"]["failures"] == sum(p["do_no_harm"] in do_no_harm.FAILURES for p in law_pts)
    ag = res["design"]["sil_agreement"]                         # the star's cell is SIL's outcome
    assert set(ag["modes"]) == {"uncontrolled", "active", "passive"} and ag["agrees"], ag
