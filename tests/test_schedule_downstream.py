"""Issue 26, everything downstream: the envelope and the campaign drive a gain-scheduled
firmware's scheduling inputs (the campaign with the spec's ``[scheduling]`` sensor errors), record
its status bits, and the report maps the fixed-gain law beside the scheduled one.

The fast tests use hand-made records; the slow ones the tiny case scheduled on a 3 x 2 grid over
lambda 115..460 (tests/envelope_helpers.py, about two minutes to design, once per module).
"""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from tests.envelope_helpers import make_tiny_scheduled

# ---------------------------------------------------------------------------------- fast


def test_scheduling_spec_defaults_and_keyed_refusals():
    from flutterquell.harness.campaign import spec as cs
    d = cs.CampaignSpec().resolved()["scheduling"]
    assert d == {"lambda_bias": 0.02, "temperature_bias_K": 1.0, "invalid_probability": 0.0}
    for data, msg in (({"scheduling": {"noise": 0.1}}, "scheduling.noise: unknown key"),
                      ({"scheduling": {"lambda_bias": 1.0}}, "scheduling.lambda_bias: tolerance 1 is 100 %"),
                      ({"scheduling": {"lambda_bias": -0.1}}, "scheduling.lambda_bias: a tolerance must be >= 0"),
                      ({"scheduling": {"temperature_bias_K": -1}}, "scheduling.temperature_bias_K"),
                      ({"scheduling": {"invalid_probability": 1.5}}, "scheduling.invalid_probability")):
        with pytest.raises(cs.SpecError, match=msg.replace(".", r"\.").replace("%", "%")):
            cs.parse(data, "spec.toml")


def test_reading_is_the_operating_point_with_the_drawn_errors():
    """lambda (1 + b) and T + b_K; a reading flagged invalid is NaN (the firmware's cleared flag)."""
    from flutterquell.harness.schedule_inputs import reading
    p = {"schedule_lambda_bias": 0.1, "schedule_temperature_bias_K": -2.0}
    assert reading(300.0, 10.0, p) == pytest.approx((330.0, 8.0), rel=1e-15)
    assert reading(300.0, 10.0, {}) == (300.0, 10.0)  # exact: no error, the point itself
    lam, T = reading(300.0, 10.0, {**p, "schedule_lambda_invalid": True})
    assert math.isnan(lam) and T == pytest.approx(8.0)
    lam, T = reading(300.0, 10.0, {**p, "schedule_temperature_invalid": True})
    assert lam == pytest.approx(330.0) and math.isnan(T)


def test_status_names_are_the_firmware_bits():
    from flutterquell.design import scheduled_law as sl
    from flutterquell.harness.schedule_inputs import status_names
    assert status_names(0) == []
    assert status_names(sl.STATUS_LAMBDA_CLIPPED | sl.STATUS_INPUT_INVALID) == ["lambda_clipped", "input_invalid"]
    assert status_names(sl.STATUS_T_CLIPPED) == ["temperature_clipped"]


def test_draws_uniform_within_the_half_widths():
    """The scheduling errors are uniform in +- the spec's half-widths, invalid with its probability."""
    from flutterquell.harness.schedule_inputs import draw
    rng = np.random.default_rng(3)
    spec = {"scheduling": {"lambda_bias": 0.05, "temperature_bias_K": 2.0, "invalid_probability": 0.25}}
    rows = [draw(rng, spec) for _ in range(4000)]
    b = np.array([r["schedule_lambda_bias"] for r in rows])
    t = np.array([r["schedule_temperature_bias_K"] for r in rows])
    inv = np.array([r["schedule_lambda_invalid"] for r in rows])
    assert np.all(np.abs(b) <= 0.05) and np.all(np.abs(t) <= 2.0)
    # uniform on [-a, a]: standard deviation a / sqrt(3), to a few standard errors (n = 4000)
    assert np.std(b) == pytest.approx(0.05 / np.sqrt(3), rel=0.05)
    assert abs(np.mean(inv) - 0.25) < 4 * np.sqrt(0.25 * 0.75 / 4000)


def _env_record():
    """A hand-made envelope.json of a scheduled design: 2 x 2 grid, both active laws; at lambda
    200 the scheduled law suppresses, at 500 (beyond its grid) neither does."""
    pts = []
    for T in (0.0, 10.0):
        for lam, act, bits in ((200.0, "decay", []), (500.0, "lco", ["lambda_clipped"])):
            base = {"lambda": lam, "temperature": T, "amplitude_w_over_h": 0.1, "max_command_ratio": 0.5,
                    "settling_cycles": None}
            pts.append({**base, "mode": "uncontrolled", "state": "lco"})
            pts.append({**base, "mode": "fixed-gain", "state": "lco", "within_authority": True})
            pts.append({**base, "mode": "active", "state": act, "within_authority": True,
                        "schedule_status": int(bool(bits)), "schedule_status_bits": bits})
    return {"lambda": [200.0, 500.0], "temperature": [0.0, 10.0], "distribution": "sine", "linear": {},
            "points": pts, "margins": {}, "design": {"lambda": 230.0, "temperature": 0.0},
            "schedule": {"lambda": [115.0, 460.0], "temperature": [0.0, 29.5], "distribution": "sine",
                         "fixed_gain": {"mode": "fixed-gain", "source": "design.json active",
                                        "numeric_type": "double"}}}


def test_coverage_counts_each_active_law():
    from flutterquell.harness.envelope import coverage
    cov = {c["mode"]: c for c in coverage(_env_record())}
    assert cov["fixed-gain"] == {"mode": "fixed-gain", "fluttering": 4, "within_authority": 4, "suppressed": 0,
                                 "suppressed_within_authority": 0, "schedule_status": None}
    assert cov["active"]["suppressed_within_authority"] == 2
    assert cov["active"]["schedule_status"] == {"lambda_clipped": 2, "temperature_clipped": 0, "input_invalid": 0}


def test_report_shows_both_maps_and_their_coverage(tmp_path):
    """The envelope section of a scheduled design: the fixed-gain map beside the scheduled one, the
    clipped point marked, and the coverage table with a row per law; a fixed-gain design keeps its
    three panels."""
    from flutterquell.harness.envelope import coverage
    from flutterquell.report.content import Fig, Table
    from flutterquell.report.inputs import RunInputs
    from flutterquell.report.sections import envelope as sec
    env = _env_record()
    env["coverage"] = coverage(env)
    (tmp_path / "design.json").write_text("{}", encoding="utf-8")   # the section reads the folder's design hash
    s = sec.build(RunInputs(tmp_path, {}, {}, [], envelope=env))
    fig = next(b for b in s.blocks if isinstance(b, Fig))
    titles = [ax.get_title() for ax in fig.figure.axes]
    assert titles == ["uncontrolled", "active, fixed gain (single point)", "active, gain-scheduled"]
    marks = [ln for ln in fig.figure.axes[2].lines if ln.get_label() == "input clipped to the grid"]
    assert len(marks) == 1 and list(marks[0].get_xdata()) == [500.0, 500.0]  # exact: the points' own lambda
    assert not [ln for ln in fig.figure.axes[1].lines if ln.get_label() == "input clipped to the grid"]
    cov = next(b for b in s.blocks if isinstance(b, Table) and b.title.startswith("Coverage"))
    rows = {r[0]: r for r in cov.rows}
    assert rows["fixed gain (single point)"][2].startswith("0 of 4")
    assert rows["gain-scheduled"][2].startswith("2 of 4") and "lambda_clipped 2" in rows["gain-scheduled"][4]
    assert "design.json active" in cov.note
    fixed = {**env, "points": [p for p in env["points"] if p["mode"] != "fixed-gain"], "schedule": None}
    fixed["coverage"] = coverage(fixed)
    s = sec.build(RunInputs(tmp_path, {}, {}, [], envelope=fixed))
    fig = next(b for b in s.blocks if isinstance(b, Fig))
    assert [ax.get_title() for ax in fig.figure.axes] == ["uncontrolled", "active"]


def test_campaign_summary_counts_the_status_bits():
    from flutterquell.harness.campaign.runner import schedule_status_counts
    def row(i, bits, passed):
        return {"id": i, "passed": passed, "metrics": {"active": {"schedule_status_bits": bits}}}
    rows = [row(0, [], True), row(1, ["lambda_clipped"], False), row(2, ["lambda_clipped", "input_invalid"], True)]
    got = schedule_status_counts(rows)
    assert got["none"] == {"samples": 1, "failures": 0}
    assert got["lambda_clipped"] == {"samples": 2, "failures": 1}
    assert got["input_invalid"] == {"samples": 1, "failures": 0}
    assert got["temperature_clipped"] == {"samples": 0, "failures": 0}
    assert schedule_status_counts([{"id": 0, "passed": True, "metrics": {"active": {}}}]) is None
    from flutterquell.report.sections.envelope import campaign_rows
    rows = dict(campaign_rows({"samples": 3, "failures": 1, "schedule_status": got}))
    assert [v for k, v in rows.items() if k.startswith("gain-scheduled")] == [
        "none 1 (0), lambda_clipped 2 (1), temperature_clipped 0 (0), input_invalid 1 (0)"]


# ---------------------------------------------------------------------------------- slow


@pytest.fixture(scope="module")
def sched_dir(tmp_path_factory):
    return make_tiny_scheduled(tmp_path_factory.mktemp("sched_downstream") / "run")


def _grid(d):
    s = json.loads((d / "design.json").read_text())["schedule"]
    return s, (s["lambda"]["lo"], s["lambda"]["hi"]), (s["temperature"]["lo"], s["temperature"]["hi"])


def _runs(d, lam, T, readings, loop_engine="c", firmware=None):
    """The active run of the folder's firmware at (lam, T) for each scheduling-input reading."""
    from flutterquell.harness import build, engine, operating_point
    nominal = operating_point.load_nominal(d)
    fw = firmware or build.build(d / "firmware")
    s = operating_point.setup_at(nominal.setup, lam, T)
    t_on, t_end = 0.1, 0.2
    return [engine.run_loop("active", s, nominal.Ts, t_on, t_end, firmware=fw, sensors=nominal.sensors,
                            engine=loop_engine, schedule=r) for r in readings]


@pytest.mark.slow
@pytest.mark.parametrize("loop_engine", ["c", "python"])
def test_a_reading_outside_the_grid_is_clipped_and_flagged(sched_dir, loop_engine):
    """lambda 520 > the grid's 460: the firmware runs the edge's tables (the run equals the one
    reading 460 exactly) and sets lambda_clipped; inside the grid no bit, and another reading
    gives another run (the input is really read)."""
    _, (lo, hi), _ = _grid(sched_dir)
    out, edge, inside = _runs(sched_dir, 400.0, 0.0, [(520.0, 0.0), (hi, 0.0), (300.0, 0.0)], loop_engine)
    assert out.schedule_status == 1 and edge.schedule_status == 0 and inside.schedule_status == 0
    assert np.array_equal(out.command, edge.command)  # exact: clipped to the edge = the edge's tables
    assert not np.allclose(out.command, inside.command, rtol=1e-6, atol=0)


@pytest.mark.slow
def test_an_invalid_reading_runs_the_robust_set(sched_dir):
    """A NaN (flag cleared) lambda: input_invalid, and the run is the one reading the robust grid
    point's own (lambda, T) (the same tables, to the rounding of a unit-weight blend)."""
    s, _, _ = _grid(sched_dir)
    rp = s["points"][s["robust_index"]]
    bad, robust = _runs(sched_dir, 300.0, 0.0, [(math.nan, 0.0), (rp["lambda"], rp["temperature"])])
    assert bad.schedule_status == 4 and robust.schedule_status == 0
    np.testing.assert_allclose(bad.command, robust.command, rtol=1e-9, atol=1e-12)


@pytest.mark.slow
def test_envelope_point_drives_the_inputs_and_runs_the_fixed_gain_law_beside(sched_dir):
    """A grid point beyond the schedule: the scheduled law's row says lambda_clipped; the fixed-gain
    row (design.json's single-point law, its own firmware) has no status and is the run of the
    schedule-free firmware."""
    from flutterquell.harness import build, cluster, envelope, fixed_gain
    p, fg = cluster.payload(sched_dir), fixed_gain.payload(sched_dir)
    modes = envelope.design_modes(json.loads((sched_dir / "design.json").read_text()))
    assert modes == ("uncontrolled", "fixed-gain", "active", "passive")
    rows = {r["mode"]: r for r in envelope.point_outcomes(p, 500.0, 0.0, 1.0, modes, "c", fg)}
    assert rows["active"]["schedule_status_bits"] == ["lambda_clipped"]
    assert "schedule_status" not in rows["fixed-gain"] and rows["fixed-gain"]["within_authority"] is not None
    fw = cluster.materialise_firmware(fg)
    assert isinstance(fw, build.Firmware) and fw.manifest.get("schedule") is None
    assert fw.manifest["numeric_type"] == "double"
    inside = {r["mode"]: r for r in envelope.point_outcomes(p, 200.0, 0.0, 1.0, ("uncontrolled", "active"), "c")}
    assert inside["active"]["schedule_status"] == 0


@pytest.mark.slow
def test_campaign_sample_reads_the_spec_errors_and_records_the_bits(sched_dir, tmp_path):
    """With a 50 % lambda bias over lambda 400..450, a sample's firmware reads lambda (1 + b): the
    clipped bit is set exactly when that reading is beyond the grid's 460 (the firmware's rule,
    from design.json's grid); invalid_probability 1 sets input_invalid; the fixed-gain firmware of
    the same design ignores the errors (the same run with and without them)."""
    from flutterquell.harness import cluster, fixed_gain
    from flutterquell.harness.campaign import sample as campaign_sample
    from flutterquell.harness.campaign import spec as campaign_spec
    from flutterquell.design import design_file
    _, (lo, hi), (tlo, thi) = _grid(sched_dir)
    base = {"run": {"scenarios": ["active"], "time_scale": 1.0},
            "operating": {"lambda": [400.0, 450.0], "temperature": [1.0, 2.0]},
            "sensors": {"dropout_probability": 0.0, "delay_probability": 0.0}}
    spec = campaign_spec.parse({**base, "scheduling": {"lambda_bias": 0.5, "temperature_bias_K": 0.5}}).resolved()
    p = cluster.payload(sched_dir)
    nominal, _ = cluster.materialise(p)
    draws = {i: campaign_sample.draw(nominal, spec, 7, i) for i in range(12)}
    lam_r = {i: q["lambda"] * (1 + q["schedule_lambda_bias"]) for i, q in draws.items()}
    over = next(i for i in draws if lam_r[i] > hi)
    under = next(i for i in draws if lo <= lam_r[i] <= hi)
    for i in (over, under):
        row = campaign_sample.run_sample(p, spec, 7, i)
        a = row["metrics"]["active"]
        assert row["parameters"]["schedule_lambda_bias"] == draws[i]["schedule_lambda_bias"]  # exact: same stream
        assert ("lambda_clipped" in a["schedule_status_bits"]) == (lam_r[i] > hi)
        T_r = draws[i]["temperature"] + draws[i]["schedule_temperature_bias_K"]
        assert ("temperature_clipped" in a["schedule_status_bits"]) == (not tlo <= T_r <= thi)
    inv = campaign_spec.parse({**base, "scheduling": {"invalid_probability": 1.0}}).resolved()
    row = campaign_sample.run_sample(p, inv, 7, under)
    assert row["metrics"]["active"]["schedule_status_bits"] == ["input_invalid"]
    # the earlier draws do not depend on the scheduling section (appended after them)
    q = campaign_sample.draw(nominal, inv, 7, under)
    assert {k: v for k, v in q.items() if not k.startswith("schedule_")} == \
        {k: v for k, v in draws[under].items() if not k.startswith("schedule_")}  # exact: same stream
    # a fixed-gain firmware ignores the scheduling inputs
    fg = fixed_gain.payload(sched_dir)
    fdir = tmp_path / "fixed"
    (fdir / "firmware").mkdir(parents=True)
    design_file.write_folder(fdir, {"design.json": design_file.dumps(
        fixed_gain.single_point_design(json.loads((sched_dir / "design.json").read_text())))})
    for n, text in fg["firmware"].items():
        (fdir / "firmware" / n).write_text(text)
    pf = cluster.payload(fdir)
    none = campaign_spec.parse({**base, "scheduling": {"lambda_bias": 0.0, "temperature_bias_K": 0.0}}).resolved()
    a1 = campaign_sample.run_sample(pf, spec, 7, over)["metrics"]["active"]
    a0 = campaign_sample.run_sample(pf, none, 7, over)["metrics"]["active"]
    assert "schedule_status" not in a1
    assert a1["amplitude_w_over_h"] == a0["amplitude_w_over_h"]  # exact: the readings are not read


@pytest.mark.slow
def test_envelope_run_maps_both_laws_and_the_report_shows_them(sched_dir, tmp_path):
    """``envelope.run`` on Dask (one worker) over lambda 270, 500 x T 0, 4: every point has both
    active laws, the fixed-gain one without scheduling status (its own firmware reached the
    worker, not the folder's), the scheduled one clipped at 500 only; the report section draws
    both maps and the coverage table."""
    import shutil

    from flutterquell.harness import envelope
    from flutterquell.report.content import Fig, Table
    from flutterquell.report.inputs import RunInputs
    from flutterquell.report.sections import envelope as sec
    d = shutil.copytree(sched_dir, tmp_path / "d")
    envelope.run(d, "270:500:2", "0:4:2", n_workers=1, progress=False)
    doc = json.loads((d / "envelope" / "envelope.json").read_text())
    by = {(p["lambda"], p["temperature"], p["mode"]): p for p in doc["points"]}
    for lam in (270.0, 500.0):
        for T in (0.0, 4.0):
            assert "schedule_status" not in by[(lam, T, "fixed-gain")]
            assert by[(lam, T, "active")]["schedule_status_bits"] == (["lambda_clipped"] if lam > 460 else [])
    assert doc["schedule"]["fixed_gain"]["mode"] == "fixed-gain"
    assert [c["mode"] for c in doc["coverage"]] == ["fixed-gain", "active"]
    assert doc["coverage"][0]["schedule_status"] is None
    s = sec.build(RunInputs(d, {}, {}, [], envelope=doc))
    fig = next(b for b in s.blocks if isinstance(b, Fig))
    assert [ax.get_title() for ax in fig.figure.axes][1:3] == ["active, fixed gain (single point)",
                                                               "active, gain-scheduled"]
    assert any(isinstance(b, Table) and b.title.startswith("Coverage") and len(b.rows) == 2 for b in s.blocks)
