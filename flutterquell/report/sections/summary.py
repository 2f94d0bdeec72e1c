"""The summary: key numbers, the paper's numbers beside ours, the inputs read."""
from __future__ import annotations

from ..content import Para, Section, Table, change_percent, fmt, size_text
from ..inputs import RunInputs
from .firmware import eval_summary
from .paper import paper_table, stand_in_note
from .passive import paper_shunt_table


def build(inp: RunInputs) -> Section:
    """The Summary section: key numbers, the paper's numbers and the inputs read."""
    d, a = inp.design, inp.analysis
    case = d.get("case", {})
    s = Section("summary", "Summary")
    desc = (inp.case_toml or {}).get("description")
    if desc:
        s.blocks.append(Para(str(desc)))
    fl = d.get("flutter", {})
    rows = [
        ["case", case.get("name", "–")],
        ["source", case.get("source", "–")],
        ["case sha256", str(case.get("sha256", "–"))[:16] + "…"],
        ["design λ", fmt(d.get("model", {}).get("lambda"))],
        ["λcr, full model (analysis)", fmt(a.get("lambda_cr"))],
        ["λcr, full model (design)", fmt(fl.get("lambda_cr_full"))],
        ["λcr, reduced model", fmt(fl.get("lambda_cr_reduced"))],
        ["flutter frequency (Hz)", fmt(a.get("flutter_frequency_hz"))],
        ["reduced basis", f"{len(d.get('model', {}).get('modes', []))} modes"],
    ]
    v = d.get("verification") or {}
    for mode in ("active", "passive"):
        m = v.get(mode)
        if m:
            rows.append([f"{mode}: peak w/h uncontrolled → controlled",
                         (f"{fmt(m.get('uncontrolled_peak_w_over_h'))} → {fmt(m.get('controlled_peak_w_over_h'))}"
                         f" ({change_percent(m.get('reduction_percent'))})")])
    if inp.sil is not None:
        npass = sum(1 for x in inp.sil if x.get("passed"))
        rows.append(["SIL scenarios passed", f"{npass} of {len(inp.sil)}"])
    if inp.pil is not None:
        npass = sum(1 for x in inp.pil if x.get("passed"))
        rows.append(["PIL scenarios passed", f"{npass} of {len(inp.pil)}"])
    if inp.firmware is not None:
        rows.append(["firmware", f"{len(inp.firmware)} files, {size_text(sum(b for _, b in inp.firmware))}"])
    if inp.firmware_eval is not None:
        rows.append(["firmware per numeric type", eval_summary(inp.firmware_eval)])
    env = inp.envelope or {}
    if isinstance(env.get("do_no_harm"), dict):
        dh = env["do_no_harm"]
        rows.append(["envelope: points where a law does harm",
                     f"{dh.get('failures', 0)} of {sum(1 for p in env.get('points') or [] if p.get('do_no_harm'))} "
                     "law points"])
    s.blocks.append(Table("Key numbers", ["quantity", "value"], rows))
    s.blocks.append(paper_table(inp))
    note = stand_in_note(inp)
    if note:
        s.blocks.append(note)
    s.add(paper_shunt_table(inp.design))          # the paper's R-L circuits run in our model, beside ours
    s.blocks.append(Table("Inputs read", ["file", "size"],
                          [[n, size_text(b)] for n, b in inp.read],
                          note="Everything in this report comes from these files of the run folder; their "
                               "sha256 is in report/inputs.json (`flutterquell report DIR --check` says "
                               "whether one changed since)."))
    return s
