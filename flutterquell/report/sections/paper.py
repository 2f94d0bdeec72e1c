"""The paper's numbers beside ours (the numbers from :mod:`flutterquell.design.paper`)."""
from __future__ import annotations

from flutterquell.design import paper

from ..content import Para, Table, fmt
from ..inputs import RunInputs

__all__ = ["OURS", "PAPER_VALUES", "paper_table", "stand_in_note"]

OURS = {
    "lambda_cr": ("analysis", "lambda_cr"),
    "T0_cr_sine": ("analysis", "T0_cr_sine"),
    "f11_hz": ("mode_frequency", (1, 1)),
    "shunt_L_11": ("shunt", (1, 1), "L_henry"),
    "shunt_R_11": ("shunt", (1, 1), "R_ohm"),
    "shunt_L_21": ("shunt", (2, 1), "L_henry"),
    "shunt_R_21": ("shunt", (2, 1), "R_ohm"),
    "passive_reduction_percent": ("verification", "passive", "reduction_percent"),
}
"""Where our number for each paper quantity (``PaperValue.key``) is in the run folder."""


def _row(v: paper.PaperValue) -> dict:
    row = {"quantity": v.quantity, "paper": v.value, "unit": v.unit, "ours": OURS[v.key], "source": v.source}
    if v.note:
        row["note"] = v.note
    return row


PAPER_VALUES = {case: [_row(v) for v in values] for case, values in paper.CASE_VALUES.items()}
"""Per built-in case: the rows of the comparison table (quantity, paper value, unit, where ours is,
the paper's source, a note), built from :data:`flutterquell.design.paper.CASE_VALUES`."""


def _ours(inp: RunInputs, spec):
    kind = spec[0]
    if kind == "analysis":
        return inp.analysis.get(spec[1])
    if kind == "mode_frequency":
        for lab, f in zip(inp.analysis.get("mode_labels", []), inp.analysis.get("frequencies_hz", [])):
            if tuple(lab) == tuple(spec[1]):
                return f
        return None
    if kind == "shunt":
        for sh in inp.design.get("shunts", []):
            if tuple(sh.get("mode", ())) == tuple(spec[1]):
                return sh.get(spec[2])
        return None
    if kind == "verification":
        return ((inp.design.get("verification") or {}).get(spec[1]) or {}).get(spec[2])
    return None


def paper_table(inp: RunInputs) -> Table:
    """The paper's numbers for this case beside ours, with the difference and the source."""
    name = inp.design.get("case", {}).get("name", "")
    spec = PAPER_VALUES.get(name)
    header = ["quantity", "paper", "ours", "difference", "source in the paper", "note"]
    if not spec:
        return Table("The paper's numbers beside ours", header, [],
                     note=f"The paper quotes no numbers for the case '{name}'.")
    rows = []
    flutter_load = inp.analysis.get("flutter_thermal_load", "none")
    for r in spec:
        ours = _ours(inp, r["ours"])
        unit = r["unit"]
        u = f" {unit}" if unit and unit != "%" else (" %" if unit == "%" else "")
        if ours is None:
            diff, ours_t = "–", "not run" if r["ours"][0] == "verification" else "–"
        else:
            ours_t = f"{ours:.4g}{u}"
            diff = f"{100.0 * (ours - r['paper']) / abs(r['paper']):+.1f} %"
        note = r.get("note", "")
        if r["ours"] == ("analysis", "lambda_cr") and flutter_load:
            if flutter_load == "case":
                note += "; ours with the case's thermal load"
            elif flutter_load.startswith("none ("):
                note += "; ours for the unheated panel " + flutter_load[5:]
        rows.append([r["quantity"], f"{r['paper']:g}{u}", ours_t, diff, r.get("source", ""), note])
    return Table("The paper's numbers beside ours", header, rows,
                 note="difference = (ours − paper) / paper.")


def stand_in_note(inp: RunInputs) -> Para | None:
    """Why the case's stand-in patch was chosen (:data:`flutterquell.design.paper.STAND_IN_PATCHES`),
    with our f(1,1), closed-form (Hagood) L and patch areas beside the paper's f(1,1) and L."""
    d = inp.design
    text = paper.STAND_IN_PATCHES.get(d.get("case", {}).get("name", ""))
    if not text:
        return None
    f11 = _ours(inp, OURS["f11_hz"])
    guess = [g.get("L_henry") for g in (d.get("passive") or {}).get("closed_form_guess") or []]
    areas = [p.get("area_m2") for p in d.get("patches") or []]
    ours = (f" Ours: f(1,1) = {fmt(f11)} Hz, closed-form L = {', '.join(fmt(x) for x in guess) or '–'} H, "
            f"patch area {', '.join(fmt(a) for a in areas) or '–'} m^2, "
            f"λ / λcr,damped = {fmt(inp.analysis.get('lambda_over_lambda_cr_damped'))}.")
    return Para(text + ours, "note")
