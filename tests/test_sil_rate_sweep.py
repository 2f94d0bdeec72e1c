"""The SIL shunt-rate sweep runs C firmware generated for each rate (harness/sil.py): the same
law as the Python reference at that rate, kept in a content-keyed cache."""
from __future__ import annotations

import json
from pathlib import Path

import pytest

DUAL = Path(__file__).resolve().parents[1] / "firmware_c" / "generated" / "paper-dual"


@pytest.mark.slow          # paper-dual's plant, one generation and two cffi builds (about 20 s of CPU)
def test_rate_sweep_firmware_is_the_reference_law(tmp_path, monkeypatch):
    """paper-dual at 5 kHz (not the design's rate), the generated C shunt in the compiled loop gives the
    amplitude reduction of the Python reference law called back by the same compiled loop
    (the C firmware matches the reference to round-off: 1e-6 relative on the metric); a second
    call reuses the cached firmware folder."""
    from flutterquell.design.suppression import PASSIVE_WINDOW
    from flutterquell.harness import sil
    from flutterquell.harness.plant import cloop
    monkeypatch.setenv("FLUTTERQUELL_CACHE", str(tmp_path / "cache"))
    d = json.loads((DUAL / "design.json").read_text(encoding="utf-8"))
    _, ref = sil.reference_firmware(d)
    [row] = sil.rate_sweep(d, ref, rates=(5000,))
    dp = sil.design_plant(d)
    Ts = 1.0 / 5000
    t_p = dp.t_on + PASSIVE_WINDOW * (dp.t_end - dp.t_on)
    r = cloop.run_scenario(dp, None, cloop.ScenarioConfig("shunt", Ts, dp.t_on, t_p, substeps=4), law=ref(Ts))
    assert row["amplitude_reduction_percent"] == pytest.approx(r.metrics["amplitude_reduction_percent"], rel=1e-6)
    kept = sorted((tmp_path / "cache" / "rate-firmware").iterdir())
    assert len(kept) == 1 and (kept[0] / "firmware" / "manifest.json").is_file()
    assert sil.rate_sweep(d, ref, rates=(5000,)) == [row]
    assert sorted((tmp_path / "cache" / "rate-firmware").iterdir()) == kept
