"""The SIL criteria judge the oscillation, not the peak that holds a heated panel's static deflection."""
import numpy as np
import pytest
from flutterquell.design.suppression import suppression_metrics
from flutterquell.harness.sil import passive_criterion


def _history(static_before, amp_before, static_after, amp_after, f=100.0, t_on=0.5, t_end=1.0, dt=1e-4):
    """w/h: a limit cycle about one mean until t_on, a smaller one about another mean after."""
    t = np.arange(0.0, t_end, dt)
    w = np.where(t < t_on, static_before + amp_before * np.sin(2 * np.pi * f * t),
                 static_after + amp_after * np.sin(2 * np.pi * f * t))
    return t, w, t_on


def test_static_offset_change_does_not_pass_for_oscillation_reduction():
    """Peak 0.7 -> 0.35 (-50 %) but the oscillation only 0.4 -> 0.3 (-25 %): the 60 % claim fails."""
    t, w, t_on = _history(-0.3, 0.4, -0.05, 0.3)
    m = suppression_metrics(t, w, t_on, 0.0)
    assert m["reduction_percent"] == pytest.approx(50.0, abs=0.5)     # what the old criterion saw
    assert m["amplitude_reduction_percent"] == pytest.approx(25.0, abs=0.5)
    assert m["static_w_over_h"] == pytest.approx(-0.05, abs=1e-3)     # mean of whole last cycles
    crit, ok = passive_criterion(60.0, m)
    assert not ok and "oscillation" in crit


def test_oscillation_removed_about_a_static_deflection_passes():
    """The oscillation gone, the static thermal deflection left: 100 % oscillation reduction."""
    t, w, t_on = _history(-0.3, 0.4, -0.3, 0.0)
    m = suppression_metrics(t, w, t_on, 0.0)
    assert m["reduction_percent"] == pytest.approx(100 * (1 - 0.3 / 0.7), abs=0.5)
    assert passive_criterion(30.0, m)[1]
    assert passive_criterion(None, m)[1]            # complete: below 1 % of the uncontrolled
