"""The paper's numbers live in one module (flutterquell.design.paper): the report's comparison
table and the SIL suite's passive criterion read them from there, each with its source."""
from __future__ import annotations

import re
from pathlib import Path

from flutterquell.design import paper

REPO = Path(__file__).resolve().parent.parent
ALL_VALUES = [v for vs in paper.CASE_VALUES.values() for v in vs]


def test_every_value_names_its_place_in_the_paper():
    for v in ALL_VALUES + [paper.MU_OVER_MACH, paper.R_FIRST_SWEEP]:
        assert re.search(r"\b(Fig|Figs|Table|Sec)\.", v.source), (v.key, v.source)
        assert v.quantity and v.value > 0


def test_the_headline_numbers():
    """The values the paper prints (Sec. VI; Figs. 5-7, 10, 13, 15, 17; REFERENCE.md)."""
    assert (paper.LAMBDA_CR.value, paper.T0_CR_SINE.value, paper.F11_HZ.value) == (205.0, 19.07, 64.07)
    assert (paper.L_SINGLE.value, paper.R_SINGLE.value) == (25.0, 2800.0)
    assert (paper.L1_DUAL.value, paper.L2_DUAL.value, paper.R1_DUAL.value, paper.R2_DUAL.value) == \
        (27.49, 4.93, 1653.0, 787.0)
    assert paper.PASSIVE_REDUCTION_PERCENT == {"paper-thermal-20": 60.0, "paper-thermal-30": 30.0}


def test_dual_inductances_follow_the_electrical_tuning():
    """Each shunt is tuned to its mode, 1/sqrt(L Cp) = omega, so with the two equal patches (six
    elements each, Fig. 11) sqrt(L1/L2) = f21/f11. For a simply supported square plate that is
    near-isotropic ([45/-45/90/0]s), f_mn is proportional to m^2 + n^2: f21/f11 = 5/2. The
    paper's sqrt(27.49/4.93) = 2.36 is within 10 % of it; a slip in L1 or L2 would not be."""
    ratio = (paper.L1_DUAL.value / paper.L2_DUAL.value) ** 0.5
    assert abs(ratio / 2.5 - 1.0) < 0.10, ratio


def test_cases_are_built_in_cases():
    cases = {p.stem for p in (REPO / "design" / "cases").glob("*.toml")}
    assert set(paper.CASE_VALUES) <= cases
    assert set(paper.PASSIVE_REDUCTION_PERCENT) <= set(paper.CASE_VALUES)


def test_report_and_sil_read_the_one_module():
    from flutterquell.harness import sil

    from flutterquell.report import PAPER_VALUES
    assert sil.PASSIVE_REDUCTION_PERCENT is paper.PASSIVE_REDUCTION_PERCENT
    assert set(PAPER_VALUES) == set(paper.CASE_VALUES)
    for case, rows in PAPER_VALUES.items():
        assert [(r["quantity"], r["paper"], r["unit"], r["source"]) for r in rows] == \
            [(v.quantity, v.value, v.unit, v.source) for v in paper.CASE_VALUES[case]]


def test_no_second_copy_of_the_paper_numbers():
    """The old copies (report.PAPER_VALUES literals, sil.PAPER_PASSIVE_CLAIMS) are gone."""
    for folder in ("flutterquell", "harness", "codegen"):
        for p in (REPO / folder).rglob("*.py"):
            text = p.read_text(encoding="utf-8")
            assert "PAPER_PASSIVE_CLAIMS" not in text, p
            assert not re.search(r"\b27\.49\b|\b1653(\.0)?\b|\b19\.07\b|\b64\.07\b", text), p
