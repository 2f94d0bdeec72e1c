"""Modes: natural frequencies (short and open circuit) and the mode shapes."""
from __future__ import annotations

from ..content import Para, Section, Table, mode_label
from ..figures import mode_shapes_figure
from ..inputs import RunInputs


def build(inp: RunInputs) -> Section:
    """The Modes section: natural frequencies and the mode-shape figure."""
    a = inp.analysis
    s = Section("modes", "Modes")
    fo = a.get("open_circuit_frequencies_hz") or []
    rows = []
    for i, (lab, f) in enumerate(zip(a.get("mode_labels", []), a.get("frequencies_hz", []))):
        o = fo[i] if i < len(fo) else None
        rows.append([str(i + 1), mode_label(lab), f"{f:.3f}", "–" if o is None else f"{o:.3f}",
                     "–" if o is None else f"{100 * (o - f) / f:+.2f} %"])
    s.blocks.append(Table("Natural frequencies (with the patches)",
                          ["mode", "(m,n)", "short circuit (Hz)", "open circuit (Hz)", "shift"], rows))
    f = mode_shapes_figure(inp)
    if f:
        s.blocks.append(f)
    else:
        s.blocks.append(Para("analysis.json holds no mode shapes (written by `analyze --out`).", "note"))
    return s
