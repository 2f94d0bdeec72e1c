"""The harness verifies what design.json says: it rebuilds the plant from the file, never re-designs.

An edited shunt resistance in design.json must reach both the ideal R-L circuit the SIL run
simulates and the synthetic-shunt law regenerated from the file, with patch placement and
the active/passive design functions made to fail if anything calls them.
"""
from __future__ import annotations

import copy
import json
from pathlib import Path

import numpy as np
import pytest
from flutterquell.codegen import reference
from flutterquell.harness import loop, sil
from flutterquell.harness.plant import cloop, setup as plant_setup

ROOT = Path(__file__).resolve().parent.parent
DUAL = ROOT / "firmware_c" / "generated" / "paper-dual" / "design.json"


@pytest.fixture
def no_design(monkeypatch):
    """Every design entry point raises: the harness may only read design.json."""
    from flutterquell.design import designer, patch_layout, suppression

    def boom(*a, **k):
        raise AssertionError("the harness re-ran a design step")
    for mod, name in ((patch_layout, "apply_placement"), (suppression, "design_active"),
                      (suppression, "design_passive"), (designer, "design_case"),
                      (suppression, "scenario")):
        monkeypatch.setattr(mod, name, boom)


def _short(design: dict, t_on=0.02, t_end=0.03) -> dict:
    """A copy of ``design`` with a short scenario (the timing design.json records)."""
    d = copy.deepcopy(design)
    d["scenario"] = {"t_on_s": t_on, "t_end_s": t_end, "dt_s": 1e-4}
    return d


@pytest.mark.parametrize("engine", ["c", "python"])
def test_edited_shunt_R_reaches_the_ideal_circuit_and_the_synthetic_shunt(no_design, monkeypatch, engine):
    base = _short(json.loads(DUAL.read_text()))
    edited = copy.deepcopy(base)
    edited["shunts"][0]["R_ohm"] *= 3.0
    seen = []
    real_np, real_c = loop.run_shunt, cloop.run_scenario

    def spy_np(setup, firmware, Ts, t_on, t_end, **kw):
        seen.append({"ideal": kw.get("ideal"), "fw": firmware, "t_on": t_on})
        return real_np(setup, firmware, Ts, t_on, t_end, **kw)

    def spy_c(dp, fw, sc, module=None, law=None):
        if sc.kind != "active":
            seen.append({"ideal": (sc.shunts or dp.shunts) if sc.kind == "ideal" else None, "fw": law,
                         "t_on": sc.t_on})
        return real_c(dp, fw, sc, module=module, law=law)
    monkeypatch.setattr(loop, "run_shunt", spy_np)
    monkeypatch.setattr(cloop, "run_scenario", spy_c)

    results, sos = {}, {}
    for key, d in (("base", base), ("edited", edited)):
        seen.clear()
        ref_active, ref_shunt = sil.reference_firmware(d)
        # the scheduled reference's ramp scenarios (harness.ramp, 2.5 s of plant time each) have no shunt: left out
        results[key] = {s.name: s for s in sil.run_scenarios(d, ref_active, ref_shunt, engine=engine, ramps=False)}
        ideal = next(c["ideal"] for c in seen if c["ideal"] is not None)
        assert ideal[0][0] == d["shunts"][0]["R_ohm"]                  # the ideal R-L scenario
        assert ideal[1][0] == d["shunts"][1]["R_ohm"]
        if engine == "python":                                         # the law regenerated from the file
            fw = next(c["fw"] for c in seen if c["fw"] is not None)
            want = reference.ShuntCoefficients.from_design(d).sos
            # exact: the same code on the same inputs (determinism)
            np.testing.assert_array_equal(np.stack([fw.b0, fw.b1, fw.b2, fw.a1, fw.a2], axis=1), want[:, :5])
            sos[key] = want
        assert seen[0]["t_on"] == pytest.approx(0.02)                  # design.json's scenario times
    if engine == "python":
        assert not np.allclose(sos["base"][0], sos["edited"][0])       # R is in the synthetic law
        assert np.allclose(sos["base"][1], sos["edited"][1])
    # the edited R changes the circuit, so the charge path (and w) differ after t_on
    for name in ("passive", "passive-synthetic-vs-ideal"):
        a = results["base"][name].result
        b = results["edited"][name].result
        after = a.t > 0.02 + 1e-9
        assert np.max(np.abs(a.w_over_h[after] - b.w_over_h[after])) > 0
        # exact: the same code on the same inputs (determinism)
        np.testing.assert_array_equal(a.w_over_h[~after], b.w_over_h[~after])


def test_plant_rebuilt_from_design_matches_its_recorded_basis(no_design):
    d = _short(json.loads(DUAL.read_text()))
    dp = plant_setup.load(d)
    # the eigensolver's forward error moves with the BLAS kernel (1.9e-12 seen between two
    # machines); 1e-9 still separates the recorded basis from a foreign one (1 %, the next test)
    np.testing.assert_allclose(dp.setup.rom.omega, d["model"]["omega_rad_s"], rtol=1e-9)
    assert [s.name for s in dp.sensors] == [s["name"] for s in d["active"]["observer"]["sensors"]]
    assert (dp.t_on, dp.t_end) == (0.02, 0.03)


def test_design_json_with_a_foreign_basis_is_refused(no_design):
    d = _short(json.loads(DUAL.read_text()))
    d["model"]["omega_rad_s"] = [w * 1.01 for w in d["model"]["omega_rad_s"]]
    with pytest.raises(plant_setup.DesignFileError, match="omega_rad_s"):
        plant_setup.load(d)
