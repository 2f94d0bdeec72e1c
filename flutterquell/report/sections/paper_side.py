"""The paper side by side: the figure index, Fig. 8's limit cycle, the LQR weight sweep and its
cost, the GA layout and convergence (Fig. 11), the temperature trend and the four-case comparison.

Everything is read from the run folder, nothing recomputed and nothing from elsewhere:
``design.json`` (``lqr_sweep``, ``placement``: the GA provenance), ``design_verification.npz``
or ``sil/histories.npz``, and ``trend.json`` (the temperature trend, when it was run there).
"""
from __future__ import annotations

import numpy as np

from flutterquell import paper_figures as pf

from ..content import Fig, Para, Section, Table, as_dict, fmt
from ..inputs import RunInputs

PAPER_CASES = ("paper-single", "paper-dual", "paper-thermal-20", "paper-thermal-30")
def index_table() -> Table:
    """Each paper figure ("Fig. 1" ... "Fig. 17") and ours, or why we have none."""
    rows = [[e["paper"], e["caption"], e["ours"] or "none", e["reason"] or ""] for e in pf.FIGURE_INDEX]
    return Table("Figure index: the paper's figures and ours", ["paper", "paper's caption", "ours", "why none"],
                 rows)


def _uncontrolled(inp: RunInputs) -> tuple | None:
    """(t, w/h, source) of the short-circuit limit cycle: the verification run before t_on, else a SIL run."""
    t_on = (inp.design.get("verification") or {}).get("t_on_s")
    h = inp.verification
    if h is not None and "t_s" in h and "active_w_over_h" in h and t_on is not None:
        t, w = np.asarray(h["t_s"], float), np.asarray(h["active_w_over_h"], float)
        w = w[:, 0] if w.ndim > 1 else w
        keep = t < float(t_on)
        if keep.sum() > 10:
            return t[keep], w[keep], "design_verification.npz, before t_on"
    for x in inp.sil or []:
        nm, ton = str(x.get("name", "")), x.get("t_on_s")
        hs = inp.sil_histories or {}
        if f"{nm}_t" in hs and ton is not None:
            t, w = np.asarray(hs[f"{nm}_t"], float), np.asarray(hs[f"{nm}_w_over_h"], float)
            w = w[:, 0] if w.ndim > 1 else w
            keep = t < float(ton)
            if keep.sum() > 10:
                return t[keep], w[keep], f"sil/histories.npz '{nm}', before t_on"
    return None


def limit_cycle_block(inp: RunInputs):
    """Fig. 8 (and Fig. 2's style): the short-circuit limit cycle at (0.75a, 0.5b)."""
    got = _uncontrolled(inp)
    if got is None:
        return Para("Short-circuit limit cycle (cf. paper Fig. 8): no uncontrolled history in the run folder "
                    "(design_verification.npz or sil/histories.npz).", "note")
    t, w, src = got
    lam = (inp.design.get("model") or {}).get("lambda")
    fig = pf.limit_cycle(t, w, f"{inp.case_name}: short circuit, λ = {fmt(lam)}", inp.time, inp.omega0)
    paper_fig = "Fig. 2" if inp.case_name == "paper-fig2" else "Fig. 8"
    return Fig(f"Limit cycle at short circuit (cf. paper {paper_fig})",
               f"w/h at the response point against time, uncontrolled (short-circuited patches); from {src}.", fig)


def lqr_blocks(d: dict) -> list:
    """The LQR weight sweep figure and what the chosen weight costs against the paper's r = 1."""
    sw = d.get("lqr_sweep")
    if not isinstance(sw, dict) or not sw.get("rows"):
        return [Para("LQR weight sweep: not in design.json (no active design, or an older design).", "note")]
    fig = pf.lqr_sweep(sw)
    cost = pf.lqr_cost(sw)
    dflt = as_dict(sw.get("default"))
    rows = [[label, fmt(cost[k][0], 3), fmt(cost[k][1], 3)] for k, label in
            (("settling_cycles", "settling (cycles)"), ("peak_command_ratio", "peak |u|/u_max"),
             ("lambda_margin", "λcr,active / λ"))]
    cap = (f"Control weight r swept over {len(sw['rows'])} points: peak command, settling, closed-loop λ margin "
           f"and estimator-error peak; dotted: the chosen r ({dflt.get('rule', dflt.get('source', ''))}); "
           f"dashed: the {fmt(sw.get('peak_limit', 0.8))} u_max limit.")
    blocks = [Fig("LQR weight sweep (control effort against settling and margin)", cap, fig)]
    if fmt(cost["r"], 3) == fmt(cost["reference_r"], 3):
        return blocks + [Para(f"The chosen weight is the paper's r = {fmt(cost['r'], 3)}: nothing to compare.", "note")]
    return blocks + [Table(f"What the chosen weight r = {fmt(cost['r'], 3)} costs against r = "
                           f"{fmt(cost['reference_r'], 3)}",
                           ["quantity", f"r = {fmt(cost['reference_r'], 3)}", f"r = {fmt(cost['r'], 3)} (chosen)"],
                           rows)]


def _ga_source(inp: RunInputs) -> tuple | None:
    """(GA record, layouts, where from) from the run folder's design.json ``placement``, or None
    when the design's patches did not come from the GA."""
    pl = inp.design.get("placement")
    if not isinstance(pl, dict) or pl.get("method") != "ga":
        return None
    lay = pl.get("patches") or {p.get("name"): p.get("elements") or [] for p in inp.design.get("patches") or []}
    if pl.get("committed"):
        return pl, {"GA layout (committed in the case)": lay}, "design.json placement (a committed GA result)"
    return pl, {"GA layout (this design)": lay}, "design.json placement"


def ga_blocks(inp: RunInputs) -> list:
    """Fig. 11: the GA layout beside the stand-in, and the GA convergence, when the design uses a GA layout."""
    got = _ga_source(inp)
    if got is None:
        return [Para("GA placement: not used by this design (hand-placed patches).", "note")]
    ga, layouts, src = got
    g = (inp.analysis.get("geometry") or {})
    m = inp.design.get("model") or {}
    nx, ny = (m.get("mesh") or [g.get("nx"), g.get("ny")])[:2]
    fig = pf.ga_layout(layouts, int(nx), int(ny), float(m.get("a_m", g.get("a"))), float(m.get("b_m", g.get("b"))))
    cap = (f"Patch layouts on the element grid (cf. paper Fig. 11); from {src}: "
           f"population {fmt(ga.get('population'))}, "
           f"crossover {fmt(ga.get('crossover'))}, mutation {fmt(ga.get('mutation'))}, "
           f"{fmt(ga.get('elements_per_patch'))} elements per patch, seed {fmt(ga.get('seed'))}, "
           f"normalised fitness {fmt(ga.get('fitness'), 4)}.")
    out = [Fig("GA patch layout (cf. paper Fig. 11)", cap, fig)]
    if ga.get("committed"):
        out.append(Para("The case commits this GA's layout, so this design did not rerun the search (no "
                        "convergence history); the fitness is that of the committed elements.", "note"))
    if ga.get("history"):
        out.append(Fig("GA convergence", f"Best and mean fitness per generation ({fmt(ga.get('generations'))} "
                                         f"generations, {fmt(ga.get('evaluations'))} evaluations).",
                       pf.ga_convergence(ga["history"], ga.get("mean_history") or [])))
    return out


def trend_block(inp: RunInputs):
    """The residual oscillation over temperature: the run folder's ``trend.json`` (written by
    ``python -m flutterquell.design.trend CASE --out DIR``), else a "not run" note."""
    tr = inp.trend
    if not tr or not tr.get("rows"):
        return Para("Temperature trend (cf. paper Figs. 14-17): not run (no trend.json in the run folder; "
                    f"`python -m flutterquell.design.trend {inp.case_name or 'CASE'} --out DIR` writes it).", "note")
    cap = ("Residual oscillation over T0 (trend.json of this run folder), active and passive, "
           "shunts tuned at each T0, at the case's T0 and cold; below, the heated panel's flutter "
           "frequency against the shunts' electrical frequencies (the drift behind the trend). The "
           "paper reports about 60 % passive reduction at T0 = 20 K and 30 % at 30 K (its 20 °C and 30 °C are "
           "temperature amplitudes, the same in K).")
    return Fig("Temperature trend of the suppression (cf. paper Figs. 14-17)", cap, pf.trend(tr))


def _this_row(inp: RunInputs) -> dict:
    sc = {str(x.get("name")): x for x in inp.sil or []}
    v = inp.design.get("verification") or {}
    a, p = (sc.get("active"), sc.get("passive")) if "active" in sc else (v.get("active"), v.get("passive"))
    a, p = a or {}, p or {}
    return {"case": f"{inp.case_name}\n(this run)", "uncontrolled": a.get("uncontrolled_amplitude_w_over_h"),
            "active": a.get("controlled_amplitude_w_over_h"), "passive": p.get("controlled_amplitude_w_over_h"),
            "active_command": a.get("max_command_ratio"), "passive_command": p.get("max_command_ratio")}


def comparison_block(inp: RunInputs):
    """This run's uncontrolled, active and passive outcome at a glance (the other paper cases
    live in their own run folders: the report reads only this one)."""
    row = _this_row(inp)
    if row["uncontrolled"] is None:
        return Para("Active against passive at a glance: no SIL results and no design verification in the run "
                    "folder.", "note")
    cap = ("Residual oscillation (half peak-to-peak) uncontrolled, active and passive, and the peak command, "
           "from this run's SIL results, else its design verification. The other paper cases are in their own "
           "run folders (the report reads only this one).")
    return Fig("Active against passive at a glance", cap, pf.comparison([row]))


def build(inp: RunInputs) -> Section:
    """The Paper side by side section."""
    s = Section("paper_side", "The paper side by side")
    name = str((inp.design.get("case") or {}).get("name", ""))
    if name in PAPER_CASES or name == "paper-fig2":
        s.add(index_table())
    else:
        s.add(Para(f"Figure index: {name or 'this case'} is not one of the paper's cases, so its figures have "
                   "no counterpart in the paper (the index is shown for the built-in paper cases).", "note"))
    s.add(limit_cycle_block(inp))
    s.blocks.extend(lqr_blocks(inp.design))
    s.blocks.extend(ga_blocks(inp))
    s.add(trend_block(inp), comparison_block(inp))
    return s
