"""The compiled plant (harness/plant/csrc/fq_plant.c) against the numpy reference (design/plant.py).

Both integrate the same equations with the same Newmark/Newton algorithm and the same
tolerance (scaled increment 1e-10), so trajectories agree to round-off: 1e-9 relative to the
signal's range is a thousand times the observed difference (~1e-13) and a million times
smaller than any modelling change (a 1 % change of one coefficient moves them by ~1e-3).
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from flutterquell.design.plant import ELECTRICAL, ReducedPlant
from flutterquell.harness.plant import setup as plant_setup
from flutterquell.harness.plant.cplant import CPlant, PlantDivergence

ROOT = Path(__file__).resolve().parent.parent
GEN = ROOT / "firmware_c" / "generated"
REL = 1e-9


def _setup(case: str):
    return plant_setup.load(json.loads((GEN / case / "design.json").read_text()))


@pytest.fixture(scope="module")
def heated():
    """paper-thermal-30: heated panel (thermal load, geometric stiffness), two patches."""
    return _setup("paper-thermal-30")


@pytest.fixture(scope="module")
def dual():
    return _setup("paper-dual")


def _input(el, k, npch, dt):
    s = np.sin(2 * np.pi * 60 * k * dt + np.arange(npch))
    return {"voltage": 60.0 * s, "current": 2e-4 * s}.get(el)


def compare(dp, el, steps, dt=1e-4):
    """Max relative deviation of every output over ``steps`` steps (relative to its range)."""
    s, rom = dp.setup, dp.setup.rom
    pts = [(x.x, x.y) for x in dp.sensors if x.x is not None]
    kw = {"dT": s.dT, "dt": dt, "electrical": el, "shunts": dp.shunts if el == "shunt" else None,
              "sensors": [(0.75 * rom.a, 0.5 * rom.b_width)] + pts}
    lam, mu = s.case.flow.lambda_, s.case.flow.mu_over_mach
    P, C = ReducedPlant(rom, lam, mu, **kw), CPlant(rom, lam, mu, **kw)
    ref, got = [], []
    for k in range(steps):
        u = _input(el, k, rom.n_patches, dt)
        o, oc = P.step(u), C.step(u)
        ref.append(np.concatenate([o.w, o.wd, o.wdd, o.V, o.Q, o.I]))
        got.append(np.concatenate([oc.w, oc.wd, oc.wdd, oc.V, oc.Q, oc.I]))
    ref, got = np.array(ref), np.array(got)
    fin = np.isfinite(ref[0])                   # I is NaN in voltage mode in both
    assert np.array_equal(np.isfinite(got), np.isfinite(ref))
    span = np.maximum(np.max(np.abs(ref[:, fin]), axis=0), 1e-300)
    return float(np.max(np.max(np.abs(got[:, fin] - ref[:, fin]), axis=0) / span)), P.iterations, C.iterations


@pytest.mark.parametrize("el", ELECTRICAL)
def test_heated_case_every_mode_fast(heated, el):
    """2000 steps on the heated case, each electrical mode (the fast representative)."""
    err, it_ref, it_c = compare(heated, el, 2000)
    assert err < REL
    assert it_c == it_ref                       # the same Newton path


@pytest.mark.slow
@pytest.mark.parametrize("case", ["paper-thermal-30", "paper-dual"])
@pytest.mark.parametrize("el", ELECTRICAL)
def test_trajectories_1e4_steps(case, el):
    """>= 1e4 steps, every mode, the heated case and the patched unsymmetric (dual) case."""
    err, _, _ = compare(_setup(case), el, 10000)
    assert err < REL


def test_divergence_stops_with_the_step_and_time(dual):
    """Far beyond flutter (lambda = 3e4) the limit cycle outgrows |w| <= 3 h (x_limit): the run
    stops with an error naming the step and the time, and the state stays the last finite one."""
    s, rom = dual.setup, dual.setup.rom
    C = CPlant(rom, 3e4, s.case.flow.mu_over_mach, dt=1e-4, electrical="short", x_limit=3.0)
    with pytest.raises(PlantDivergence) as e:
        for _ in range(5000):
            C.step()
    assert 1 <= e.value.step < 5000 and e.value.t == pytest.approx(e.value.step * 1e-4)
    assert "divergent" in str(e.value)
    x = C.get_state()["x"]
    assert np.all(np.isfinite(x)) and np.max(np.abs(x / C.ref.integrator.scale)) <= 3.0


def test_simulate_command_engines_agree(capsys):
    """``flutterquell simulate`` runs the compiled plant by default; --engine python the numpy one."""
    from flutterquell.cli import main
    out = {}
    for engine in ("c", "python"):
        assert main(["simulate", "paper-dual", "--tend", "0.05", "--json", "--engine", engine]) == 0
        out[engine] = json.loads(capsys.readouterr().out)
    assert out["c"]["engine"] == "c" and out["python"]["engine"] == "python"
    assert out["c"]["peak_w_over_h"] == pytest.approx(out["python"]["peak_w_over_h"], rel=REL)
    assert out["c"]["state"] == out["python"]["state"]


@pytest.mark.slow
def test_design_verification_with_the_compiled_plant_matches_numpy():
    """The workflow injects the compiled plant into the design's verification (design/ imports
    no harness): the verification metrics equal the numpy plant's to round-off."""
    from flutterquell.design.case import load_case
    from flutterquell.design.designer import design_case

    from flutterquell.workflow import plant_class, switch_on_runner
    got = {e: design_case(load_case("paper-dual"), verify=True, plant_factory=plant_class(e),
                          switch_on_runner=switch_on_runner)[0]["verification"]
           for e in ("c", "python")}
    for mode in ("active", "passive"):
        a, b = got["c"][mode], got["python"][mode]
        amp = b["uncontrolled_amplitude_w_over_h"]
        for k, vb in b.items():
            if isinstance(vb, float):
                scale = amp if "w_over_h" in k else (100.0 if "percent" in k else abs(vb))
                assert abs(a[k] - vb) <= REL * max(scale, 1e-300), (mode, k)
            else:
                assert a[k] == vb, (mode, k)


def _c_outputs(dp, steps=2000, dt=1e-4):
    s, rom = dp.setup, dp.setup.rom
    C = CPlant(rom, s.case.flow.lambda_, s.case.flow.mu_over_mach, dT=s.dT, dt=dt, electrical="voltage")
    return np.array([np.concatenate([o.w, o.wd, o.V]) for o in
                     (C.step(_input("voltage", k, rom.n_patches, dt)) for k in range(steps))])


@pytest.mark.skipif(" avx2 " not in (Path("/proc/cpuinfo").read_text() if Path("/proc/cpuinfo").is_file() else ""),
                    reason="the CPU has no AVX2: no second instruction set to build for")
def test_kernel_builds_with_other_flags_agree(heated, monkeypatch):
    """The portable baseline build and an x86-64-v3 build (FMA, wider vectors) of the plant
    kernels give the same trajectory to 1e-9 of each output's range (reassociated sums and
    FMA differ in the last bits only), and are cached apart."""
    from flutterquell.harness.plant import cplant
    base = _c_outputs(heated)
    monkeypatch.setenv(cplant.ISA_ENV, "x86-64-v3")
    assert "-march=x86-64-v3" in cplant.kernel_flags()
    other = _c_outputs(heated)
    span = np.maximum(np.max(np.abs(base), axis=0), 1e-300)
    assert float(np.max(np.max(np.abs(other - base), axis=0) / span)) < REL


def test_kernel_objects_are_compiled_once_per_content(tmp_path, monkeypatch):
    """Issue 24 (the fixed cost of `sil`): a csrc/ kernel is compiled once per source, headers, flags
    and compiler and then reused by every module (one per firmware); other sources are compiled
    each time (they may include the firmware's headers)."""
    from flutterquell.harness.plant import cplant
    monkeypatch.setenv("FLUTTERQUELL_CACHE", str(tmp_path / "cache"))
    built = []
    real = cplant._compile_object
    monkeypatch.setattr(cplant, "_compile_object", lambda src, *a: built.append(src.name) or real(src, *a))
    other = tmp_path / "fq_other.c"
    other.write_text("int fq_other(void) { return 1; }\n")
    fl = cplant.kernel_flags()
    for k in range(2):
        d = tmp_path / f"m{k}"
        d.mkdir()
        first = cplant._compile_objects([cplant.CSRC / "fq_plant.c", other], [cplant.CSRC], fl, d)
    assert built == ["fq_plant.c", "fq_other.c", "fq_other.c"]
    again = cplant._compile_objects([cplant.CSRC / "fq_plant.c"], [cplant.CSRC], fl + ["-DFQ_TEST_FLAG"], tmp_path)
    assert built[-1] == "fq_plant.c" and again[0] != first[0]       # other flags: another object
