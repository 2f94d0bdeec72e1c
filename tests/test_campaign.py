"""Monte-Carlo campaigns on a real Dask cluster: reproducible, resumable, nothing lost or twice.

Every cluster here is real: ``distributed.LocalCluster`` processes or ``dask scheduler`` and
``dask worker`` subprocesses on localhost. Samples of the tiny case with the active scenario
only and shortened runs (a few seconds each).
"""
from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from tests.envelope_helpers import FAST_SPEC, ExternalCluster, env, tiny_dir  # noqa: F401


def _spec(tmp_path) -> Path:
    p = tmp_path / "spec.toml"
    p.write_text(FAST_SPEC, encoding="utf-8")
    return p


def _lines(folder) -> list[str]:
    p = Path(folder) / "campaign" / "samples.jsonl"
    return p.read_text(encoding="utf-8").splitlines() if p.is_file() else []


def _ids(folder) -> list[int]:
    return [json.loads(x)["id"] for x in _lines(folder)]


def _copy_design(src, dst) -> Path:
    import shutil
    shutil.copytree(src, dst, ignore=shutil.ignore_patterns("campaign", "envelope"))
    return dst


# --------------------------------------------------------------------------- no cluster needed

def test_clopper_pearson_closed_forms():
    """k = 0 and k = n have closed forms ((alpha/2)^(1/n)); k = 5 of 10 the textbook interval."""
    from flutterquell.harness.campaign.runner import clopper_pearson
    assert clopper_pearson(0, 10) == pytest.approx((0.0, 1 - 0.025 ** 0.1), rel=1e-9)
    assert clopper_pearson(10, 10) == pytest.approx((0.025 ** 0.1, 1.0), rel=1e-9)
    assert clopper_pearson(5, 10) == pytest.approx((0.187086, 0.812914), abs=1e-6)


def test_sample_seeds_are_seedsequence_children():
    from flutterquell.harness.campaign.sample import seed_sequence
    kids = np.random.SeedSequence(42).spawn(5)
    for i, k in enumerate(kids):
        assert seed_sequence(42, i).generate_state(4).tolist() == k.generate_state(4).tolist()


@pytest.mark.parametrize("text, key, reason", [
    ("[structure]\nE = 1.0\n", "structure.E", "negative stiffness"),
    ("[electrical]\nR = 1.5\n", "electrical.R", "100 % or more"),
    ("[structure]\nstiffness = 0.1\n", "structure.stiffness", "unknown key"),
    ("[sensor]\nnoise_scale = [1, 2]\n", "sensor", "unknown key"),
    ("[operating]\nlambda = [500.0, 100.0]\n", "operating.lambda", "lo <= hi"),
])
def test_bad_spec_is_a_keyed_error_before_any_sample(tiny_dir, tmp_path, capsys, text, key, reason):  # noqa: F811
    from flutterquell.cli import main
    spec = tmp_path / "bad.toml"
    spec.write_text(text, encoding="utf-8")
    assert main(["campaign", str(tiny_dir), "--samples", "3", "--spec", str(spec)]) == 2
    err = capsys.readouterr().err
    assert f"{key}:" in err and reason in err
    assert not (Path(tiny_dir) / "campaign" / "samples.jsonl").exists()


def test_unreachable_scheduler_is_a_clear_error_within_10_s(tiny_dir, tmp_path, capsys):  # noqa: F811
    from flutterquell.cli import main
    t0 = time.perf_counter()
    code = main(["campaign", str(tiny_dir), "--samples", "2", "--scheduler", "tcp://127.0.0.1:9",
                 "--spec", str(_spec(tmp_path))])
    assert time.perf_counter() - t0 < 10.0
    assert code == 2
    assert "--scheduler tcp://127.0.0.1:9: unreachable" in capsys.readouterr().err


# --------------------------------------------------------------------------- real clusters

def test_local_campaign_summary_and_replay(tiny_dir, tmp_path):  # noqa: F811
    """A local 2-worker cluster: N rows, a summary consistent with them, a replay equal to its row."""
    from flutterquell.harness.campaign import runner as campaign
    d = _copy_design(tiny_dir, tmp_path / "d")
    s = campaign.run(d, 2, seed=5, spec_path=_spec(tmp_path), n_workers=2, progress=False)
    rows = [json.loads(x) for x in _lines(d)]
    assert sorted(r["id"] for r in rows) == [0, 1]
    assert s["samples"] == 2 and s["failures"] == sum(not r["passed"] for r in rows)
    lo, hi = s["failure_probability"]["ci95"]
    assert lo <= s["failure_probability"]["estimate"] <= hi
    assert {w["id"] for w in s["worst"]} <= {0, 1}
    assert "lambda" in s["sensitivity"] and "E_scale" in s["sensitivity"]
    r = campaign.replay(d, 1)
    assert r["matches_stored"] is True
    assert (d / "campaign" / "replay-1" / "histories.npz").is_file()


@pytest.mark.slow
def test_same_seed_same_results_on_an_external_cluster(tiny_dir, tmp_path):  # noqa: F811
    """dask scheduler + two dask workers (subprocesses) give the rows of a one-worker local run."""
    from flutterquell.harness.campaign import runner as campaign
    spec = _spec(tmp_path)
    a = _copy_design(tiny_dir, tmp_path / "a")
    b = _copy_design(tiny_dir, tmp_path / "b")
    campaign.run(a, 4, seed=11, spec_path=spec, n_workers=1, progress=False)
    cl = ExternalCluster(tmp_path, 2)
    try:
        campaign.run(b, 4, seed=11, spec_path=spec, scheduler=cl.address, progress=False)
    finally:
        cl.close()
    ra = {json.loads(x)["id"]: campaign.comparable(json.loads(x)) for x in _lines(a)}
    rb = {json.loads(x)["id"]: campaign.comparable(json.loads(x)) for x in _lines(b)}
    assert ra == rb
    assert {json.loads(x)["worker"] for x in _lines(b)} <= {"w0", "w1"}


def _start_cli(folder, n, spec, extra=()):
    cmd = [sys.executable, "-m", "flutterquell.cli", "campaign", str(folder), "--samples", str(n),
           "--seed", "3", "--spec", str(spec), *extra]
    return subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env(),
                            start_new_session=True)


def _wait_lines(folder, k, proc, timeout=240):
    t0 = time.time()
    while len(_lines(folder)) < k:
        if proc.poll() is not None:
            raise AssertionError(f"campaign ended early: {proc.stderr.read().decode()[-2000:]}")
        if time.time() - t0 > timeout:
            raise AssertionError("no samples in time")
        time.sleep(0.2)


@pytest.mark.slow
@pytest.mark.parametrize("how", ["SIGINT", "SIGKILL"])
def test_interrupted_run_resumes_without_recomputing(tiny_dir, tmp_path, how):  # noqa: F811
    """Kill the command mid-way, rerun it: exactly N unique samples, the first ones untouched."""
    from flutterquell.harness.campaign import runner as campaign
    d = _copy_design(tiny_dir, tmp_path / "d")
    spec = _spec(tmp_path)
    n = 6
    p = _start_cli(d, n, spec)
    _wait_lines(d, 2, p)
    if how == "SIGINT":
        p.send_signal(signal.SIGINT)
        assert p.wait(timeout=60) == 130
    else:
        os.killpg(p.pid, signal.SIGKILL)
        p.wait(timeout=60)
    before = _lines(d)
    assert 2 <= len(before) < n
    campaign.run(d, n, seed=3, spec_path=spec, n_workers=2, progress=False)
    after = _lines(d)
    ids = _ids(d)
    assert sorted(ids) == list(range(n)) and len(ids) == n
    kept = [x for x in before if x.endswith("}")]
    assert after[:len(kept)] == kept                 # not recomputed, not rewritten


@pytest.mark.slow
def test_killed_worker_loses_nothing_and_duplicates_nothing(tiny_dir, tmp_path):  # noqa: F811
    d = _copy_design(tiny_dir, tmp_path / "d")
    spec = _spec(tmp_path)
    n = 40                   # the compiled loop runs a tiny sample in well under a second: keep w0 busy
    cl = ExternalCluster(tmp_path, 2)
    try:
        p = _start_cli(d, n, spec, ("--scheduler", cl.address))
        _wait_lines(d, 1, p)
        from distributed import Client
        with Client(cl.address, timeout="10s") as c:   # kill w0 while it holds a sample
            t0 = time.time()
            while not any(info["name"] == "w0" and c.processing().get(addr)
                          for addr, info in c.scheduler_info()["workers"].items()):
                assert time.time() - t0 < 120, "w0 never got a sample"
                assert p.poll() is None, "the campaign finished before w0 could be killed (raise n)"
                time.sleep(0.1)
        cl.kill_worker(0)
        _out, err = p.communicate(timeout=300)
        assert p.returncode in (0, 1), err.decode()[-2000:]
    finally:
        cl.close()
    ids = _ids(d)
    assert sorted(ids) == list(range(n))
    assert len(_lines(d)) == n
    assert "w1" in {json.loads(x)["worker"] for x in _lines(d)}


def test_cli_contract(tiny_dir, capsys):  # noqa: F811
    """The subcommands and options of the issue exist; --samples is required without --replay."""
    from flutterquell.cli import build_parser, main
    p = build_parser()
    a = p.parse_args(["campaign", "D", "--samples", "5", "--seed", "2", "--spec", "s.toml",
                      "--scheduler", "tcp://h:8786"])
    assert (a.samples, a.seed, a.spec, a.scheduler, a.replay) == (5, 2, "s.toml", "tcp://h:8786", None)
    a = p.parse_args(["envelope", "D", "--lambda", "1:2:3", "--temperature", "0:1:2", "--json"])
    assert (a.lam, a.temperature, a.json) == ("1:2:3", "0:1:2", True)
    assert p.parse_args(["run", "paper-dual", "--campaign", "7"]).campaign == 7
    assert main(["campaign", str(tiny_dir)]) == 2
    assert "--samples: required" in capsys.readouterr().err


# --------------------------------------------------------------------------- the compiled loop

@pytest.fixture(scope="module")
def tiny_loop(tiny_dir):  # noqa: F811
    """(nominal, firmware, setup above the boundary, scenario) of the tiny case."""
    from flutterquell.design import suppression
    from flutterquell.harness import cluster, operating_point
    nominal, fw = cluster.materialise(cluster.payload(tiny_dir))
    s = operating_point.setup_at(nominal.setup, 1.1 * nominal.lam, 0.0)
    return nominal, fw, s, suppression.scenario(s, nominal.Ts)


@pytest.mark.parametrize("dropout", [None, (0, 20, 60)])
def test_compiled_loop_with_dropout_is_the_numpy_loop(tiny_loop, dropout):
    """The C loop (firmware linked, dropout in fq_loop_config) and the numpy loop (firmware
    wrapped by engine.Dropout, on the numpy reference plant) are independent implementations of
    one scenario: same Newmark/Newton equations, same seeded noise and delay, so they agree to round-off
    (1e-9 of the response, far below any physical effect); the dropout itself changes the run."""
    from flutterquell.harness import engine, loop
    nominal, fw, s, sc = tiny_loop
    sig = np.array([x.sigma for x in nominal.sensors])
    run = {}
    for eng in ("python", "c"):
        path = loop.SensorPath(noise=sig, delay=1, seed=3)
        run[eng] = engine.run_loop("active", s, nominal.Ts, sc.t_on, sc.t_end, firmware=fw,
                                   sensors=nominal.sensors, path=path, engine=eng, dropout=dropout,
                                   plant="numpy" if eng == "python" else "c")
    a, b = run["python"], run["c"]
    assert b.state == "ok" and len(a.t) == len(b.t)
    scale = np.max(np.abs(a.w_over_h))
    assert np.max(np.abs(a.w_over_h - b.w_over_h)) < 1e-9 * scale
    assert np.max(np.abs(a.command - b.command)) < 1e-9
    if dropout is not None:                     # the sensor really went quiet: the commands differ
        clean = engine.run_loop("active", s, nominal.Ts, sc.t_on, sc.t_end, firmware=fw, sensors=nominal.sensors,
                                path=loop.SensorPath(noise=sig, delay=1, seed=3))
        k_on = round(sc.t_on / nominal.Ts)
        assert np.array_equal(clean.command[:k_on + 20], b.command[:k_on + 20])
        assert np.max(np.abs(clean.command[k_on + 21:k_on + 61] - b.command[k_on + 21:k_on + 61])) > 1e-6


@pytest.mark.parametrize("mode", ["uncontrolled", "passive", "passive-rl"])
def test_compiled_engine_outcomes_are_the_numpy_engines(tiny_loop, mode):
    """Each envelope/campaign mode: the same outcome (state, oscillation to 1e-9) in the C engine
    and in the numpy loop on the numpy reference plant."""
    from flutterquell.harness import engine
    nominal, fw, s, sc = tiny_loop
    Ts = nominal.Ts if mode == "uncontrolled" else nominal.Tsh
    o = {eng: engine.run_outcome(mode, s, Ts, sc.t_on, sc.t_end, firmware=fw, sensors=nominal.sensors,
                                 ideal=nominal.shunts, engine=eng, plant="numpy" if eng == "python" else "c")[0]
         for eng in ("python", "c")}
    assert o["c"]["state"] == o["python"]["state"]
    assert o["c"]["amplitude_w_over_h"] == pytest.approx(o["python"]["amplitude_w_over_h"], rel=1e-9)


def test_compiled_divergence_is_the_divergent_outcome():
    """A compiled run that stopped divergent maps to the envelope's divergent outcome (no metrics)."""
    from flutterquell.harness import engine
    from flutterquell.harness.plant import cloop
    r = cloop.CompiledResult("active", np.zeros(3), np.zeros(3), np.zeros((3, 1)), 0.0, {}, state="divergent",
                             fail_t=0.125, reason="state beyond x_limit")
    o = engine.outcome(r)
    assert o["state"] == "divergent" and o["amplitude_w_over_h"] is None
    assert "0.125" in o["note"] and "x_limit" in o["note"]


@pytest.mark.parametrize("cmd", [["campaign", "{d}", "--samples", "1"],
                                 ["envelope", "{d}", "--lambda", "200:260:2", "--temperature", "0:1:2"]])
def test_firmware_of_another_design_is_refused_before_any_work(tiny_dir, tmp_path, capsys, cmd):  # noqa: F811
    """design.json edited after codegen: exit 2 naming both hashes, nothing written."""
    import hashlib

    from flutterquell.cli import main
    d = _copy_design(tiny_dir, tmp_path / "d")
    recorded = hashlib.sha256((d / "design.json").read_bytes()).hexdigest()
    (d / "design.json").write_text((d / "design.json").read_text(encoding="utf-8") + "\n", encoding="utf-8")
    actual = hashlib.sha256((d / "design.json").read_bytes()).hexdigest()
    assert main([c.format(d=d) for c in cmd]) == 2
    err = capsys.readouterr().err
    assert recorded in err and actual in err and "manifest.json" in err
    assert not (d / "campaign").exists() and not (d / "envelope").exists()


def test_campaign_records_the_loop_engine_and_refuses_mixing(tmp_path):
    """campaign.json names the engine that ran the samples; a resume with the other engine is refused
    (its samples would mix two plants), a folder written before the engine was recorded resumes."""
    from flutterquell.harness.campaign import runner as campaign
    meta = {"seed": 1, "spec": {"a": 1}, "design_sha256": "ab" * 32, "engine": "c"}
    out = tmp_path / "campaign"
    campaign._check_meta(out, meta)
    assert json.loads((out / campaign.META).read_text())["engine"] == "c"
    campaign._check_meta(out, dict(meta))                               # same engine: resumes
    with pytest.raises(campaign.CampaignError, match="another engine.*'c'"):
        campaign._check_meta(out, dict(meta, engine="python"))
    old = {k: v for k, v in meta.items() if k != "engine"}
    (out / campaign.META).write_text(json.dumps(old))
    campaign._check_meta(out, dict(meta, engine="python"))


def test_shared_pre_phase_leaves_every_row_unchanged(tiny_dir, monkeypatch):  # noqa: F811
    """A task's rows (the two shunt scenarios, perturbed plants, shortened runs) are the same
    with their pre phase run once (the default) as with it run per scenario
    ($FLUTTERQUELL_SHARE_PRE_PHASE=0): the same operations in the same order, so equal exactly."""
    from flutterquell.harness import cluster
    from flutterquell.harness.campaign import runner, sample as campaign_sample, spec as campaign_spec
    spec = campaign_spec.load(None).resolved()
    spec["run"].update(time_scale=0.1, scenarios=["passive", "passive-rl"])
    p = cluster.payload(tiny_dir)
    rows = {}
    for flag in ("0", "1"):
        monkeypatch.setenv(campaign_sample.SHARE_PRE_PHASE_ENV, flag)
        rows[flag] = [runner.comparable(r) for r in campaign_sample.run_samples(p, spec, 3, [0, 1, 2])]
    assert all(r["error"] is None and set(r["metrics"]) == {"passive", "passive-rl"} for r in rows["1"])
    assert rows["0"] == rows["1"]


def test_the_campaign_runs_the_scenarios_of_the_laws_the_design_has():
    """An active-only design ([shunt] enabled = false) runs no passive scenario, a passive-only one
    no active scenario (they segfaulted in the shunt loop, or failed to draw a dropout sensor);
    a spec that leaves nothing to run is one error naming run.scenarios."""
    from flutterquell.harness.campaign.runner import CampaignError, design_scenarios
    spec = {"run": {"scenarios": ["active", "passive", "passive-rl"], "time_scale": 1.0}}
    assert design_scenarios({"active": {"K": 1}, "shunts": []}, spec)["run"]["scenarios"] == ["active"]
    assert design_scenarios({"active": None, "shunts": [{}]}, spec)["run"]["scenarios"] == ["passive", "passive-rl"]
    full = {"active": {"K": 1}, "shunts": [{"R": 1}]}
    assert design_scenarios(full, spec)["run"]["scenarios"] == spec["run"]["scenarios"]
    with pytest.raises(CampaignError, match="run.scenarios: passive, passive-rl need a law"):
        design_scenarios({"active": {"K": 1}, "shunts": []}, {"run": {"scenarios": ["passive", "passive-rl"]}})
