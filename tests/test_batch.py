"""The batched plant kernel (harness/plant/csrc/fq_batch.c) and the batched closed loop.

* Batched == unbatched: each lane integrates the same equations with the same Newmark/Newton
  rule as the single compiled plant (fq_plant.c); only the order of the floating-point sums
  differs (fq_plant reassociates its dot products for SIMD, fq_batch sums in index order per
  lane), so trajectories agree to round-off. Over 1500 steps the observed deviation is ~1e-14
  of the signal's range; 1e-12 (the issue's bar) leaves a factor of ~100 and is still 1e7
  below the effect of a 1e-5 change of one coefficient.
* The kernel levels (portable / x86-64-v3 / x86-64-v4) run the same IEEE operations per lane (no
  FMA contraction, no reassociation): their results are equal bit for bit.
* Modified Newton across steps changes only which tangent the iterations use, never the
  convergence test (scaled increment < 1e-10 or the contraction estimate of the remaining
  error below it): the converged state of each step agrees with full Newton to ~1e-10 of the
  state's scale, and the trajectories over 2000 steps within 1e-8 of their range.
"""
from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest
from flutterquell.design.plant import ReducedPlant
from flutterquell.harness import build, loop
from flutterquell.harness.plant import cloop
from flutterquell.harness.plant import setup as plant_setup
from flutterquell.harness.plant.cplant import CPlant, CPlantBatch, batch_level_cap, plant_module

ROOT = Path(__file__).resolve().parent.parent
GEN = ROOT / "firmware_c" / "generated"
REL = 1e-12


@pytest.fixture(scope="module")
def heated():
    """paper-thermal-30: heated panel (thermal load, geometric stiffness), two patches."""
    return plant_setup.load(json.loads((GEN / "paper-thermal-30" / "design.json").read_text()))


def _perturbed(dp, i: int):
    """Lane i's plant arguments: its own reduced matrices (stiffness, quadratic and cubic terms
    scaled differently per lane) and flight condition."""
    s, rom = dp.setup, dp.setup.rom
    r = dataclasses.replace(rom, K=rom.K * (1 + 0.01 * i), Q2=rom.Q2 * (1 - 0.02 * i), C3=rom.C3 * (1 + 0.03 * i))
    return r, s.case.flow.lambda_ * (1 + 0.04 * i), s.case.flow.mu_over_mach, s.dT * (1 - 0.05 * i)


def _lanes(dp, el: str, B: int):
    out = []
    for i in range(B):
        rom, lam, mu, dT = _perturbed(dp, i % 5)
        out.append(CPlant(rom, lam, mu, dT=dT, dt=1e-4, electrical=el,
                          shunts=dp.shunts if el == "shunt" else None, reuse_steps=8))
    return out


def _u(el, k, B, npch):
    s = np.sin(2 * np.pi * 60 * k * 1e-4 + np.arange(npch)[None, :] + np.arange(B)[:, None])
    return {"voltage": 60.0 * s, "current": 2e-4 * s}.get(el)


def _deviation(singles, batch, el, steps):
    """Max over lanes and outputs of |batched - unbatched| / range of the unbatched signal."""
    B = len(singles)
    ref, got = [], []
    for k in range(steps):
        U = _u(el, k, B, batch.np)
        for i, c in enumerate(singles):
            c.step(None if U is None else U[i])
        assert batch.step(U) == 0
        ref.append([np.concatenate([c.outputs().w, c.outputs().V, c.outputs().Q, c.get_state()["x"]])
                    for c in singles])
        got.append([np.concatenate([batch.outputs(i).w, batch.outputs(i).V, batch.outputs(i).Q, batch.state(i)["x"]])
                    for i in range(B)])
    ref, got = np.array(ref), np.array(got)
    span = np.maximum(np.max(np.abs(ref), axis=0), 1e-300)
    return float(np.max(np.abs(got - ref) / span)), [c.iterations for c in singles], list(batch.iterations)


@pytest.mark.parametrize("B", [1, 3, 8, 17])
def test_batched_equals_unbatched_for_any_batch_size(heated, B):
    """Perturbed plants, voltage input per lane, B = 1, 3, 8 (one tile), 17 (three tiles)."""
    singles = _lanes(heated, "voltage", B)
    batch = CPlantBatch([c.ref for c in singles], reuse_steps=8)
    batch.reset()
    assert batch.cubic_scale is None or B == 1       # the lanes' cubic terms differ: stored per lane
    err, it1, itb = _deviation(singles, batch, "voltage", 1500)
    assert err < REL
    assert it1 == itb                                # the same Newton path, lane by lane


@pytest.mark.parametrize("el", ["short", "shunt", "current", "open"])
def test_batched_equals_unbatched_every_mode(heated, el):
    singles = _lanes(heated, el, 5)
    batch = CPlantBatch([c.ref for c in singles], reuse_steps=8)
    batch.reset()
    err, it1, itb = _deviation(singles, batch, el, 800)
    assert err < REL
    assert it1 == itb


def test_a_lane_does_not_depend_on_its_neighbours_or_the_mask(heated):
    """Lane 2 alone, lane 2 among others, and lane 2 with a neighbour masked out half the time:
    the same bits (each lane's arithmetic is its own)."""
    singles = _lanes(heated, "voltage", 6)
    refs = [c.ref for c in singles]
    alone, crowd = CPlantBatch([refs[2]], reuse_steps=8), CPlantBatch(refs, reuse_steps=8)
    alone.reset()
    crowd.reset()
    for k in range(400):
        U = _u("voltage", k, 6, alone.np)
        alone.step(U[2:3])
        mask = np.ones(6, bool)
        mask[3] = k % 2 == 0
        crowd.step(U, mask=mask)
    # exact: identical IEEE operations on lane 2's numbers in both batches
    assert np.array_equal(alone.state(0)["x"], crowd.state(2)["x"])
    assert crowd.k[3] == 200 and crowd.k[2] == 400


def test_shared_cubic_equals_per_lane_storage(heated):
    """Lanes differing only in flight condition share one copy of the cubic operators (auto):
    the same sums in the same order, so the same bits as per-lane storage."""
    s, rom = heated.setup, heated.setup.rom
    refs = [ReducedPlant(rom, s.case.flow.lambda_ * (1 + 0.05 * i), s.case.flow.mu_over_mach, s.dT, 1e-4,
                         "voltage") for i in range(4)]
    shared, own = CPlantBatch(refs, reuse_steps=8), CPlantBatch(refs, reuse_steps=8, cubic_ref=None)
    assert shared.cubic_scale is not None and own.cubic_scale is None
    shared.reset()
    own.reset()
    for k in range(300):
        U = _u("voltage", k, 4, shared.np)
        shared.step(U)
        own.step(U)
    for i in range(4):
        # exact: the shared and per-lane gemv run the same products in the same order (scale 1.0)
        assert np.array_equal(shared.state(i)["x"], own.state(i)["x"])


def test_dispatch_falls_back_to_portable(heated, monkeypatch):
    """$FLUTTERQUELL_KERNEL_DISPATCH=portable simulates a CPU without AVX2: level 0, and the
    same bits as the highest level this CPU runs; a bad value is one clear error."""
    singles = _lanes(heated, "voltage", 3)
    refs = [c.ref for c in singles]
    top = CPlantBatch(refs, reuse_steps=8)
    monkeypatch.setenv("FLUTTERQUELL_KERNEL_DISPATCH", "portable")
    low = CPlantBatch(refs, reuse_steps=8)
    assert low.level == 0
    assert top.level == plant_module().lib.fq_batch_cpu_level()
    top.reset()
    low.reset()
    for k in range(300):
        U = _u("voltage", k, 3, top.np)
        top.step(U)
        low.step(U)
    for i in range(3):
        # exact: every level runs the same IEEE operations per lane (no FMA, no reassociation)
        assert np.array_equal(top.state(i)["x"], low.state(i)["x"])
    monkeypatch.setenv("FLUTTERQUELL_KERNEL_DISPATCH", "avx9000")
    with pytest.raises(Exception, match="FLUTTERQUELL_KERNEL_DISPATCH"):
        batch_level_cap()


@pytest.mark.parametrize("case", ["paper-thermal-30", "paper-dual"])
def test_modified_newton_across_steps_keeps_the_accuracy(case):
    """reuse_steps = 32 against a fresh tangent every step, 2000 steps.

    Both stop each step on the same test (scaled increment < rtol = 1e-10 of each state's
    scale), so each step's states differ by at most ~2 rtol of the scale and the drift over
    2000 steps by at most 2000 * 2 rtol = 4e-7 of it (the stable dynamics do not amplify it);
    at the sensor: 4e-7 * sum_i |row_i| scale_i. Where the stale tangent costs iterations (the heated case) the
    rule falls back to a fresh tangent per step (at most 10 % more iterations); where it
    does not (paper-dual), almost no tangent is evaluated."""
    dp = plant_setup.load(json.loads((GEN / case / "design.json").read_text()))
    s, rom = dp.setup, dp.setup.rom
    args = (rom, s.case.flow.lambda_, s.case.flow.mu_over_mach)
    full, mod = CPlant(*args, dT=s.dT, reuse_steps=0), CPlant(*args, dT=s.dT, reuse_steps=32)
    a, b = full.run(2000), mod.run(2000)
    bound = 2000 * 2 * full.ref.integrator.rtol * float(np.abs(full.ref.rows[0]) @ full.ref.integrator.scale[:rom.n])
    assert np.max(np.abs(a - b)) < bound
    assert full.tangents >= 2000
    assert mod.iterations <= 1.1 * full.iterations
    if case == "paper-dual":
        assert mod.tangents <= 2000 // 16


def test_batched_closed_loop_equals_one_by_one():
    """paper-dual, every scenario kind, three lanes with their own flight condition, switch-on,
    length, noise, delay and (lane 1) a sensor dropout: batched == run_scenario lane by lane."""
    d = json.loads((GEN / "paper-dual" / "design.json").read_text())
    dp = plant_setup.load(d)
    fw = build.build(GEN / "paper-dual" / "firmware")
    lam0 = dp.setup.case.flow.lambda_
    for kind in ("active", "shunt", "ideal"):
        Ts = dp.Ts if kind == "active" else dp.Ts_shunt
        scs = []
        for i in range(3):
            path = loop.SensorPath(noise=np.array([s.sigma for s in dp.sensors]) * (0.5 + 0.1 * i), delay=i % 2,
                                   seed=i) if kind == "active" else None
            scs.append(cloop.ScenarioConfig(kind, Ts, 0.02 + 0.003 * i, 0.06 + 0.01 * i, path=path,
                                            lam=lam0 * (1 + 0.02 * i),
                                            dropout=(0, 10, 60) if (kind == "active" and i == 1) else None))
        ref = [cloop.run_scenario(dp, fw, sc, reuse_steps=cloop.REUSE_STEPS) for sc in scs]
        got = cloop.run_scenarios([dp] * 3, fw, scs)
        for a, b in zip(ref, got):
            assert a.state == b.state and len(a.t) == len(b.t)
            # exact: time is k * dt in both
            assert np.array_equal(a.t, b.t)
            assert np.max(np.abs(a.w_over_h - b.w_over_h)) < REL * np.max(np.abs(a.w_over_h))
            assert np.max(np.abs(a.command - b.command)) <= REL * max(np.max(np.abs(a.command)), 1e-300)


def _same_result(a, b) -> None:
    assert (a.state, a.fail_step, a.reason) == (b.state, b.fail_step, b.reason)
    # exact: the same IEEE operations in the same order (the pre phase run once or per scenario)
    assert np.array_equal(a.t, b.t) and np.array_equal(a.w_over_h, b.w_over_h)
    # exact: as above
    assert np.array_equal(a.command, b.command)
    assert json.dumps(a.metrics, sort_keys=True) == json.dumps(b.metrics, sort_keys=True)


def test_shared_pre_phase_is_the_same_bits_as_one_run():
    """paper-dual, both shunt kinds, four lanes with their own flight condition and switch-on
    (the lane with the latest switch-on is the last the pre phase hands over): a run from a
    pre phase run once (cloop.run_pre_phase) equals the run that steps its own pre phase, bit
    for bit, and one pre phase serves both kinds."""
    d = json.loads((GEN / "paper-dual" / "design.json").read_text())
    dp = plant_setup.load(d)
    fw = build.build(GEN / "paper-dual" / "firmware")
    lam0 = dp.setup.case.flow.lambda_
    Ts = dp.Ts_shunt
    timing = [(0.02 + 0.003 * i, 0.06 + 0.01 * i, lam0 * (1 + 0.02 * i)) for i in (0, 3, 1, 2)]
    pre = None
    for kind in ("shunt", "ideal"):
        scs = [cloop.ScenarioConfig(kind, Ts, t_on, t_end, lam=lam) for t_on, t_end, lam in timing]
        pre = pre or cloop.run_pre_phase([dp] * 4, scs)
        law = fw if kind == "shunt" else None
        alone = cloop.run_scenarios([dp] * 4, law, scs)
        for a, b in zip(alone, cloop.run_scenarios([dp] * 4, law, scs, pre_phase=pre)):
            assert a.state == "ok"
            _same_result(a, b)


def test_shared_pre_phase_keeps_a_divergence_before_switch_on():
    """A lane that diverges before t_on (flow far above flutter, a tight divergence bound) is
    the same divergent outcome with the shared pre phase (harness.engine, ``shared``) as
    without; its neighbour is unaffected."""
    from flutterquell.harness import engine
    d = json.loads((GEN / "paper-dual" / "design.json").read_text())
    dp = plant_setup.load(d)
    fw = build.build(GEN / "paper-dual" / "firmware")
    s = dp.setup
    hot = dataclasses.replace(s, case=dataclasses.replace(s.case, flow=dataclasses.replace(
        s.case.flow, lambda_=60.0 * s.case.flow.lambda_)))
    runs = [{"setup": st, "Ts": dp.Ts_shunt, "t_on": 0.1, "t_end": 0.4, "ideal": list(dp.shunts)}
            for st in (s, hot)]
    shared: dict = {}
    for mode in ("passive", "passive-rl"):
        a = engine.run_outcomes(mode, runs, firmware=fw, sensors=dp.sensors)
        b = engine.run_outcomes(mode, runs, firmware=fw, sensors=dp.sensors, shared=shared)
        assert a[1][0]["state"] == "divergent" and a[0][0]["state"] != "divergent"
        assert json.dumps(a[0][0], sort_keys=True) == json.dumps(b[0][0], sort_keys=True)
        assert json.dumps(a[1][0], sort_keys=True) == json.dumps(b[1][0], sort_keys=True)
        _same_result(a[0][1], b[0][1])
    assert len(shared) == 1
    (_, pre), = shared.values()
    assert list(pre.status != 0) == [False, True]        # the hot lane failed before switch-on
