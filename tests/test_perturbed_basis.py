"""Perturbed campaign plants on the design's nominal basis (Galerkin projection), and samples
that cannot be evaluated (counted apart from the failures, exit 3)."""
from __future__ import annotations

import copy
import json
import shutil
from pathlib import Path

import numpy as np
import pytest
import tomllib

from tests.envelope_helpers import FAST_SPEC, TINY_CASE, tiny_dir  # noqa: F401

ROOT = Path(__file__).resolve().parents[1]
PLY_PATTERN = np.array([1.0, -1.0, 0.5, 0.0, -0.5, 1.0, 0.0, -1.0])      # degrees per unit offset


def _tiny_case(offsets=None):
    from flutterquell.design.case import case_from_dict
    d = tomllib.loads(TINY_CASE)
    if offsets is not None:
        d["laminate"]["angles_deg"] = [a + o for a, o in zip(d["laminate"]["angles_deg"], offsets, strict=True)]
    return case_from_dict(d, "<tiny>")


@pytest.fixture(scope="module")
def tiny_nominal():
    from flutterquell.design import simulate
    return simulate.reduced_setup(_tiny_case())


def _rel(a, b) -> float:
    return float(np.linalg.norm(np.ravel(a - b)) / np.linalg.norm(np.ravel(b)))


def test_projection_on_the_nominal_modes_is_the_nominal_model(tiny_nominal):
    """The unperturbed structure projected on its own eigenvectors: the Ritz problem is
    diagonal, so every reduced term is the eigensolved model's (round-off only, 1e-9)."""
    from flutterquell.design import simulate
    nom = tiny_nominal
    pr = simulate.projected_setup(_tiny_case(), nom.rom.phi)
    assert pr.rom.labels == nom.rom.labels
    assert pr.rom.omega == pytest.approx(nom.rom.omega, rel=1e-9)
    for name in ("K", "A", "G", "Q2", "C3", "b", "Kg", "S"):
        assert _rel(getattr(pr.rom, name), getattr(nom.rom, name)) < 1e-9, name
    assert pr.lambda_cr_reduced_damped == pytest.approx(nom.lambda_cr_reduced_damped, rel=1e-6)


def test_ritz_frequencies_bound_the_rebuilt_ones_with_a_second_order_error(tiny_nominal):
    """Ply-angle offsets: the projected frequencies are Rayleigh-Ritz values of the perturbed
    panel, so each is >= the re-eigensolved one (interlacing) and the gap is quadratic in the
    offset (doubling it multiplies the gap by 4 +- 0.5: the eigenvector error is first order)."""
    from flutterquell.design import simulate
    gaps = []
    for delta in (1.0, 2.0):
        case = _tiny_case(delta * PLY_PATTERN)
        pr = simulate.projected_setup(case, tiny_nominal.rom.phi, boundaries=False)
        rb = simulate.reduced_setup(case, spec=tiny_nominal.rom.n)
        gap = pr.rom.omega / rb.rom.omega - 1.0
        assert np.all(gap > -1e-10), gap
        gaps.append(gap.max())
    assert 3.5 < gaps[1] / gaps[0] < 4.5, gaps
    assert gaps[1] < 1e-3                        # 2 degrees: far below the campaign's tolerances


# Sample 4 of the default spec with seed 1 on paper-single (drawn from the committed design):
# these ply offsets relabel the modes, so the look-up of the basis by label found no [2, 3].
PAPER_SINGLE_SAMPLE = {
    "E_scale": 1.0111030934553233, "rho_scale": 0.9886348616978068,
    "ply_angle_offset_deg": [1.3772887470683743, 1.1223374032636517, -1.005767721866032, -1.173139132454465,
                             -1.4476291337587743, -1.2211604554504798, -0.373628056121857, 1.3683101132315976],
    "capacitance_scale": [0.9334207386413337], "R_scale": [0.9597400911000237], "L_scale": [0.9646599675179646],
    "noise_scale": 1.3246825478085782, "extra_delay_samples": 1, "dropout_sensor": 1,
    "dropout_start_s": 0.10178086084520803, "dropout_duration_s": 0.19917260126888486,
    "lambda": 317.07014586898674, "temperature": 0.9178636676953176, "noise_seed": 7349919}


@pytest.mark.slow
def test_a_sample_that_relabels_the_modes_now_evaluates(tmp_path):
    """paper-single, a sample whose perturbed laminate relabels its modes: the label look-up
    fails (the sample used to be lost), the projected plant evaluates, its frequencies are
    within 1e-3 of the re-eigensolved ones (Ritz values, so never below) and its damped
    flutter boundary within 0.2 % of the rebuilt model's on the same number of modes."""
    from flutterquell.design import simulate
    from flutterquell.design.case import case_from_dict
    from flutterquell.design.modal import ReductionError
    from flutterquell.harness import build, operating_point
    from flutterquell.harness.campaign import sample as campaign_sample, spec as campaign_spec
    from flutterquell.harness.plant import setup as plant_setup
    d = shutil.copytree(ROOT / "firmware_c" / "generated" / "paper-single", tmp_path / "d")
    nominal = operating_point.load_nominal(d)
    p = copy.deepcopy(PAPER_SINGLE_SAMPLE)
    case_d = campaign_sample.perturbed_case(nominal.design_case, p)
    with pytest.raises(ReductionError, match="no mode labelled"):
        operating_point.build_setup(case_d, plant_setup.basis_spec(nominal.design, labels_first=True))
    setup = campaign_sample.plant_of(nominal, p)
    rb = simulate.reduced_setup(operating_point._thermal_case(case_from_dict(case_d, "<s>")),
                                spec=list(range(nominal.setup.rom.n)))
    gap = setup.rom.omega / rb.rom.omega - 1.0
    assert np.all(gap > -1e-10) and gap.max() < 1e-3, gap
    pr = simulate.projected_setup(setup.case, nominal.setup.rom.phi, dT=0.0)
    assert pr.lambda_cr_reduced_damped == pytest.approx(rb.lambda_cr_reduced_damped, rel=2e-3)
    spec = campaign_spec.load(None).resolved()
    spec["run"].update(scenarios=["active"], time_scale=0.5)
    out = campaign_sample.run_scenarios(nominal, build.build(d / "firmware"), setup, p, spec)
    assert out["active"]["state"] in ("decay", "lco")


# --------------------------------------------------------------------------- unevaluable samples

def _row(rid: int, passed, score, error=None) -> dict:
    return {"id": rid, "seed": {"campaign": 0, "spawn_key": [rid]}, "error": error, "passed": passed,
            "score": score, "verdicts": {}, "metrics": {}, "wall_s": 1.0, "worker": "w0",
            "parameters": {"lambda": 300.0 + rid, "temperature": 0.1 * rid, "E_scale": 1.0 + 0.01 * rid}}


def test_errors_are_counted_apart_from_failures():
    """Two evaluated samples (one failed) and two errors (one in the format written before
    the errors key: passed false, score 1e9): 2 errors, 1 failure of 2, errors in no statistic."""
    from flutterquell.harness.campaign.runner import clopper_pearson, summarise
    rows = [_row(0, True, 0.01), _row(1, False, 0.5), _row(2, None, None, "ValueError: x"),
            _row(3, False, 1e9, "ReductionError: reduction.modes: no mode labelled [2, 3]")]
    s = summarise(rows, {"run": {"pass_fraction": 0.05}})
    assert (s["samples"], s["errors"], s["error_ids"], s["evaluated"], s["failures"]) == (4, 2, [2, 3], 2, 1)
    assert s["failure_probability"]["estimate"] == pytest.approx(0.5, rel=1e-12)
    assert s["failure_probability"]["ci95"] == pytest.approx(list(clopper_pearson(1, 2)), rel=1e-12)
    assert sorted(w["id"] for w in s["worst"]) == [0, 1] and sorted(s["scores"]) == [0.01, 0.5]


def test_an_unevaluable_sample_keeps_its_error_and_the_command_exits_3(tiny_dir, tmp_path, monkeypatch,  # noqa: F811
                                                                        capsys):
    """A sample whose plant raises (injected) is written with its error, no score and no
    verdict; the campaign command counts it under errors, not failures, and exits 3."""
    from flutterquell.cli import main
    from flutterquell.harness import cluster
    from flutterquell.harness.campaign import runner as campaign, sample as campaign_sample, spec as campaign_spec
    d = shutil.copytree(tiny_dir, tmp_path / "d", ignore=shutil.ignore_patterns("campaign", "envelope"))
    spec_p = tmp_path / "spec.toml"
    spec_p.write_text(FAST_SPEC, encoding="utf-8")
    spec = campaign_spec.load(spec_p).resolved()
    payload = cluster.payload(d)
    good = campaign_sample.run_sample(payload, spec, 7, 0)

    def unbuildable(nominal, p):
        raise ValueError("injected: this perturbed structure cannot be built")
    monkeypatch.setattr(campaign_sample, "plant_of", unbuildable)
    bad = campaign_sample.run_sample(payload, spec, 7, 1)
    assert good["error"] is None and good["passed"] in (True, False)
    assert bad["error"].startswith("ValueError: injected") and bad["passed"] is None and bad["score"] is None
    (d / "campaign").mkdir()
    (d / "campaign" / "samples.jsonl").write_text("".join(campaign._dumps(r) + "\n" for r in (good, bad)),
                                                  encoding="utf-8")
    capsys.readouterr()
    assert main(["campaign", str(d), "--samples", "2", "--seed", "7", "--spec", str(spec_p)]) == 3
    err = capsys.readouterr().err
    assert "1 of 2 samples could not be evaluated" in err
    s = json.loads((d / "campaign" / "summary.json").read_text(encoding="utf-8"))
    assert (s["errors"], s["error_ids"], s["evaluated"]) == (1, [1], 1)
    assert s["failures"] == int(not good["passed"])
    rows = [json.loads(x) for x in (d / "campaign" / "samples.jsonl").read_text(encoding="utf-8").splitlines()]
    assert [r["error"] is not None for r in sorted(rows, key=lambda r: r["id"])] == [False, True]
