"""paper-dual's committed patch layout is the paper's GA (Fig. 11 settings) with its seed."""
import dataclasses

import numpy as np
from flutterquell.design.case import load_case
from flutterquell.design.patch_layout import apply_placement


def test_committed_paper_dual_layout_is_the_seeded_ga_result():
    case = load_case("paper-dual")
    assert "placement" not in case.extra                  # the GA runs only when a case asks
    ask = {"method": "ga", "elements_per_patch": 6, "population": 600, "crossover": 0.6,
           "mutation": 0.03, "seed": 0}
    placed, summary = apply_placement(dataclasses.replace(case, extra={**case.extra, "placement": ask}))
    for committed, ga in zip(case.patches, placed.patches):
        assert sorted(committed.elements) == sorted(ga.elements)
    best, mean = np.array(summary["history"]), np.array(summary["mean_history"])
    assert len(best) == len(mean) == summary["generations"] + 1
    assert np.all(mean <= best + 1e-12) and mean[-1] > mean[0]   # the population improves
