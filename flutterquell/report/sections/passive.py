"""The passive design: the R-L shunts, their tuning and the shunt sweeps (paper Figs. 5-7)."""
from __future__ import annotations

import numpy as np

from ..content import Para, Section, Table, fmt, mode_label
from ..figures import shunt_sweep_figure
from ..inputs import RunInputs


def build(inp: RunInputs) -> Section:
    """The Passive design section: shunts, tuning and the L and R sweeps."""
    d = inp.design
    s = Section("passive", "Passive design (R-L shunts)")
    shunts = d.get("shunts") or []
    rows = [[x.get("patch"), mode_label(x.get("mode")), fmt(x.get("R_ohm")), fmt(x.get("L_henry")),
             fmt(x.get("Cp_farad")), fmt(x.get("Cs_farad")), fmt(x.get("area_m2")), fmt(x.get("electrical_frequency_hz")), fmt(x.get("K2")),
             fmt(x.get("current_limit_A"))] for x in shunts]
    s.blocks.append(Table("Shunts", ["patch", "mode", "R (Ω)", "L (H)", "Cp (F)", "Cs (F)", "area (m²)",
                                     "f_e (Hz)", "K²", "I limit (A)"], rows))
    pa = d.get("passive") or {}
    if pa:
        tuned = pa.get("tuned_at") or {}
        prow = [["ζ_min in the flutter band (shunted)", fmt(pa.get("zeta_min"))],
                ["ζ_min short circuit", fmt(pa.get("zeta_short_circuit"))],
                ["flutter band (Hz)", fmt(pa.get("band_hz"))],
                ["tuned at", f"λ = {fmt(tuned.get('lambda'))}, ΔT = {fmt(tuned.get('dT'))} K "
                             f"({tuned.get('reason', '')})"]]
        for i, gss in enumerate(pa.get("closed_form_guess") or []):
            nm = shunts[i].get("patch") if i < len(shunts) else f"shunt {i + 1}"
            prow.append([f"closed-form guess, {nm}", f"R = {fmt(gss.get('R_ohm'))} Ω, L = {fmt(gss.get('L_henry'))} H"])
        s.blocks.append(Table("Tuning", ["item", "value"], prow))
    sw = (d.get("sweeps") or {}).get("shunt") or {}
    if not sw:
        s.blocks.append(Para("design.json holds no shunt sweeps.", "note"))
        return s
    patch = sw.get("patch")
    sh = next((x for x in shunts if x.get("patch") == patch), shunts[0] if shunts else {})
    idx = next((i for i, x in enumerate(shunts) if x.get("patch") == patch), 0)
    cfg = pa.get("closed_form_guess") or []
    guess = cfg[idx] if idx < len(cfg) and isinstance(cfg[idx], dict) else {}
    specs = [
        ("L_at_fixed_R", "L_henry", f"Shunt {patch}: frequency and damping versus L",
         "R_ohm", "paper Fig. 5", sh.get("L_henry"), guess.get("L_henry")),
        ("R_at_optimal_L", "R_ohm", f"Shunt {patch}: frequency and damping versus R",
         "L_henry", "paper Fig. 6", sh.get("R_ohm"), guess.get("R_ohm")),
        ("L_at_optimal_R", "L_henry", f"Shunt {patch}: frequency and damping versus L at the optimal R",
         "R_ohm", "paper Fig. 7", sh.get("L_henry"), guess.get("L_henry")),
    ]
    for key, xkey, title, fixed, ref, chosen, gv in specs:
        one = sw.get(key)
        if not one:
            s.blocks.append(Para(f"design.json has no '{key}' shunt sweep.", "note"))
            continue
        fv = np.asarray(one.get(fixed, [np.nan]), float)
        fixed_text = (f"R = {fmt(fv[0])} Ω" if fixed == "R_ohm" else f"L = {fmt(fv[0])} H")
        cap = (f"Frequencies and damping ratios of the flutter-band eigenvalues of the shunted panel "
               f"({fixed_text} fixed; cf. {ref}); dashed: the design value, dotted: the closed-form guess.")
        f = shunt_sweep_figure(one, xkey, title, cap, chosen, fixed_text, gv)
        if f:
            s.blocks.append(f)
    return s
