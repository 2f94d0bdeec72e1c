"""Envelope and robustness: the λ x T maps of the fixed firmware, its margins at the design point
and the Monte-Carlo campaign (``envelope/envelope.json``, ``campaign/summary.json``).

The campaign text is formatted here (not with ``harness.campaign.runner.format_summary``, whose module
pulls in the Dask cluster code): the report reads the files, it never imports the harness's runners.
"""
from __future__ import annotations

from flutterquell import envelope_figures

from ..content import Fig, Para, Section, Table, as_dict, fmt
from ..inputs import ReportError, RunInputs

_LAWS = (("open", "open loop"), ("active", "active"), ("fixed_gain", "fixed-gain (single-point) law"),
         ("passive", "passive"))
_MARGINS = [
    ("lambda_design", "design λ"), ("temperature", "design temperature (K)"),
    ("lambda_margin_open", "λ margin, open loop (λcr / λ)"),
    ("lambda_margin_active", "λ margin, active (λcr,active / λ)"),
    ("lambda_margin_fixed_gain", "λ margin, fixed-gain law (λcr / λ)"),
    ("lambda_margin_passive", "λ margin, passive (λcr,passive / λ)"),
    *[(f"lambda_margin_lower_{k}", f"λ margin, {lb}, lower edge (λ stable from / λ)") for k, lb in _LAWS],
    *[(f"stable_lambda_{k}", f"stable λ intervals, {lb}") for k, lb in _LAWS],
    ("gain_margin_lower_db", "gain margin, lower (dB)"), ("gain_margin_upper_db", "gain margin, upper (dB)"),
    ("phase_margin_deg", "phase margin (°)"), ("delay_margin_samples", "delay margin (samples)"),
    ("stable_at_design_point", "active loop stable at the design point"),
    ("active_law", "active law of these margins"),
]
_NOT_ROWS = ("note", "convention")


def intervals_text(ivs) -> str:
    """"[a, b] ∪ [c, d]" of a list of stable λ intervals (∞: stable to the searched limit; "none")."""
    if not isinstance(ivs, list):
        return fmt(ivs)
    if not ivs:
        return "none"
    return " ∪ ".join(f"[{fmt(lo)}, {'∞' if hi is None else fmt(hi)}]" for lo, hi in ivs)


def _cell(k: str, v) -> str:
    return intervals_text(v) if k.startswith("stable_lambda_") else fmt(v)


def _margins_table(env: dict) -> Table:
    m = as_dict(env.get("margins"))
    rows = [[label, _cell(k, m.get(k))] for k, label in _MARGINS if k in m]
    rows += [[k, fmt(v)] for k, v in m.items() if k not in dict(_MARGINS) and k not in _NOT_ROWS]
    conv = m.get("convention") or env.get("convention")
    note = " ".join(x for x in (f"Convention: {conv}." if conv else "", str(m.get("note", ""))) if x)
    return Table("Margins at the design point", ["margin", "value"], rows, note=note)


def _linear_table(env: dict) -> Table:
    lin = as_dict(env.get("linear"))
    keys = [(f"stable_lambda_{k}", f"stable λ, {lb}") for k, lb in _LAWS
            if isinstance(lin.get(f"stable_lambda_{k}"), list)]
    if keys:
        keys += [("lambda_cr_open", "λcr open, full model undamped (reference)")]
    else:                                            # an envelope.json written before the intervals
        keys = [("lambda_cr_open", "λcr open loop"), ("lambda_cr_active", "λcr active"),
                ("lambda_cr_passive", "λcr passive")]
    keys = [(k, lb) for k, lb in keys if isinstance(lin.get(k), list)]
    rows = []
    for i, t in enumerate(env.get("temperature") or []):
        rows.append([fmt(t)] + [_cell(k, lin[k][i] if i < len(lin[k]) else None) for k, _ in keys])
    conv = env.get("convention")
    return Table("Linear flutter boundaries per temperature", ["temperature (K)"] + [lb for _, lb in keys], rows,
                 note=(f"Convention: {conv}. " if conv else "")
                 + "Open loop: the panel short-circuited; active: plant + Kalman estimator + LQR at the "
                   "firmware rate (discrete eigenvalues), the law the firmware runs at each λ (a scheduled "
                   "design's tables blended there); fixed-gain: its single-point law alone; passive: with the "
                   "designed R-L circuits. Each "
                   "law is stable on the listed intervals only: below the lower edge as well as above the "
                   "upper one it is unstable, and a gap between two intervals is a hole. ∞: stable to the "
                   "searched limit; – : no value.")


def _state_counts(env: dict) -> Table:
    counts: dict = {}
    for p in env.get("points") or []:
        c = counts.setdefault(p.get("mode"), {})
        c[p.get("state")] = c.get(p.get("state"), 0) + 1
    states = list(envelope_figures.STATE_CODE)
    rows = [[str(mode)] + [str(c.get(s, 0)) for s in states] for mode, c in counts.items()]
    return Table("Nonlinear outcomes over the grid (points)", ["mode"] + states, rows)


def _do_no_harm_blocks(env: dict) -> list:
    """The do-no-harm counts per law, the failing points, and the design point against SIL."""
    dh = env.get("do_no_harm")
    if not isinstance(dh, dict):
        return [Para("Do no harm: not checked (envelope.json written before the check; rerun "
                     "`flutterquell envelope DIR`).", "note")]
    verdicts = ("ok", "destabilises", "worse", "worse, beyond authority")
    rows = [[m] + [str(as_dict(c).get(v, 0)) for v in verdicts] for m, c in as_dict(dh.get("counts")).items()]
    note = (f"At every grid point, each law against the uncontrolled panel at the same point: where the "
            f"uncontrolled panel decays, the law's run must decay and its linear loop be stable "
            f"(destabilises otherwise); where it flutters, the law's residual oscillation must stay within "
            f"{fmt(1 + float(dh.get('worse_tol', 0.0)), 3)} × the uncontrolled one (worse otherwise; beyond "
            f"authority: no active law within u_max stabilises the point, shown but not counted). "
            f"{dh.get('failures', 0)} failing point(s).")
    out = [Table("Do no harm over the grid (points)", ["law"] + list(verdicts), rows, note=note)]
    fails = dh.get("failing_points") or []
    if fails:
        out.append(Table("Points where a law does harm", ["λ", "temperature (K)", "law", "verdict", "why"],
                         [[fmt(f.get("lambda")), fmt(f.get("temperature")), str(f.get("mode")),
                           str(f.get("do_no_harm")), str(f.get("do_no_harm_reason") or "")] for f in fails]))
    ag = as_dict(as_dict(env.get("design")).get("sil_agreement"))
    if ag.get("modes"):
        out.append(Para("Design point against SIL: " + "; ".join(
            f"{m} {v.get('envelope')} (SIL {v.get('sil')}{'' if v.get('agrees') else ': DISAGREES'})"
            for m, v in as_dict(ag["modes"]).items()) + ".", "p" if ag.get("agrees") else "note"))
    return out

def _coverage_table(env: dict) -> Table | None:
    """The coverage of each active law (envelope.json ``coverage``): the fixed-gain and the
    gain-scheduled law side by side for a scheduled design."""
    cov = [c for c in env.get("coverage") or [] if isinstance(c, dict)]
    if not cov:
        return None
    sch = as_dict(env.get("schedule"))
    names = {"fixed-gain": "fixed gain (single point)", "active": "gain-scheduled" if sch else "active"}
    rows = []
    for c in cov:
        n, k = c.get("within_authority"), c.get("suppressed_within_authority")
        share = f"{k} of {n} ({100.0 * k / n:.0f} %)" if isinstance(n, int) and n and isinstance(k, int) else \
            f"{fmt(k)} of {fmt(n)}"
        st = c.get("schedule_status")
        rows.append([names.get(c.get("mode"), str(c.get("mode"))), fmt(c.get("fluttering")), share,
                     f"{fmt(c.get('suppressed'))} of {fmt(c.get('fluttering'))}",
                     "–" if not isinstance(st, dict) else ", ".join(f"{a} {fmt(b)}" for a, b in st.items())])
    fg = as_dict(sch.get("fixed_gain"))
    note = ("Fluttering: the uncontrolled panel does not decay at the point; within authority: some law within "
            "u_max stabilises it; suppressed: the law's run with the firmware in the loop decays. Scheduling "
            "status: grid points where the gain-scheduled firmware, given the exact operating point, clipped an "
            "input to its grid or ran its robust set.")
    if fg:
        note += f" The fixed-gain law: {fg.get('source')}."
    elif sch:
        note += " No fixed-gain comparison in this envelope (rerun `flutterquell envelope DIR`)."
    return Table("Coverage of the active laws: fluttering points suppressed",
                 ["law", "fluttering points", "suppressed, within authority", "suppressed, all", "scheduling status"],
                 rows, note=note)


def _envelope_blocks(env: dict | None, where, design_sha256: str | None = None) -> list:
    if env is None:
        return [Para("Envelope: not run (no envelope/envelope.json; `flutterquell envelope DIR` writes it).", "note")]
    rec = env.get("design_sha256")
    if rec is not None and design_sha256 is not None and rec != design_sha256:
        return [Para(f"Envelope: not shown: envelope/envelope.json was computed for design sha256 {rec}, not "
                     f"for this design.json ({design_sha256}); rerun `flutterquell envelope DIR`.", "note")]
    cap = ("Nonlinear state of every λ × T grid point with the firmware in the loop (decay / limit cycle / "
           "divergent), uncontrolled, active and passive, with the linear stability edges drawn over "
           "them: upper edges (λcr) as lines, lower edges (stable from) as lines with triangles; "
           "star: the design point (a grid point); diamonds and +: points where the law does harm (see the "
           "do-no-harm table).")
    if any(isinstance(p, dict) and p.get("mode") == "fixed-gain" for p in env.get("points") or []):
        cap += (" Gain-scheduled design: the single-point (fixed-gain) law's map beside the scheduled law's, "
                "both firmware of the same design.json in the same numeric type (x: a scheduling input "
                "clipped to the grid; !: an invalid input, the robust gain set). The linear active edges "
                "are the single-point law's.")
    try:
        fig = envelope_figures.envelope_maps(env)
    except (KeyError, TypeError, ValueError, IndexError) as e:
        raise ReportError(f"{where}: not a complete flutterquell envelope ({type(e).__name__}: {e})") from None
    cov = _coverage_table(env)
    return [Fig("Flight envelope: λ × temperature maps", cap, fig), *([cov] if cov else []), *_do_no_harm_blocks(env),
            _margins_table(env), _linear_table(env), _state_counts(env)]


def campaign_rows(summary: dict) -> list:
    """[item, value] rows of a campaign summary: samples, failures, p_fail with its interval, worst, sensitivity."""
    fp = as_dict(summary.get("failure_probability"))
    ci = fp.get("ci95") or [None, None]
    rows = [["samples", fmt(summary.get("samples"))], ["failures", fmt(summary.get("failures"))],
            ["not evaluated (errors)", fmt(summary.get("errors"))],
            ["failure probability", f"{fmt(fp.get('estimate'), 3)} (95 % CI {fmt(ci[0], 3)} – {fmt(ci[1], 3)}, "
                                    f"{fp.get('method', 'Clopper-Pearson')})"],
            ["scenarios", ", ".join(map(str, summary.get("scenarios") or [])) or "–"],
            ["pass threshold (score)", fmt(summary.get("pass_fraction"))],
            ["worst samples", ", ".join(f"#{w.get('id')} (score {fmt(w.get('score'), 3)})"
                                        for w in summary.get("worst") or []) or "–"]]
    st = summary.get("schedule_status")
    if isinstance(st, dict) and st:
        rows.append(["gain-scheduled firmware: status bits at the end of a sample (samples, of them failed)",
                     ", ".join(f"{k} {fmt(as_dict(v).get('samples'))} ({fmt(as_dict(v).get('failures'))})"
                               for k, v in st.items())])
    sens = as_dict(summary.get("sensitivity"))
    top = sorted(((abs(v["score"]), k, v["score"]) for k, v in sens.items()
                  if isinstance(v, dict) and isinstance(v.get("score"), (int, float))), reverse=True)[:6]
    if top:
        rows.append([f"most influential ({summary.get('sensitivity_method', 'rank correlation')})",
                     ", ".join(f"{k} {r:+.2f}" for _, k, r in top)])
    return rows


def _campaign_blocks(summary: dict | None, where, meta: dict | None = None, design_sha256: str | None = None) -> list:
    if summary is None:
        return [Para("Robustness campaign: not run (no campaign/summary.json; "
                     "`flutterquell campaign DIR --samples N` writes it).", "note")]
    rec = (meta or {}).get("design_sha256")
    if rec is not None and design_sha256 is not None and rec != design_sha256:
        return [Para(f"Robustness campaign: not shown: its samples were made for design sha256 {rec}, not for "
                     f"this design.json ({design_sha256}); rerun `flutterquell campaign DIR` in a new folder.",
                     "note")]
    blocks = [Table("Monte-Carlo robustness campaign", ["item", "value"], campaign_rows(summary),
                    note="Each sample perturbs the structure, the components, the sensors and the flight point; "
                         "the nominal firmware is kept (no sample re-designs it).")]
    if summary.get("scores"):
        cap = ("Scores of the campaign's samples (worst controlled / uncontrolled oscillation ratio, log "
               "scale) with the pass threshold and the failure probability with its 95 % interval.")
        try:
            fig = envelope_figures.campaign_histogram(summary)
        except (KeyError, TypeError, ValueError, IndexError) as e:
            raise ReportError(f"{where}: not a complete campaign summary ({type(e).__name__}: {e})") from None
        blocks.append(Fig("Campaign: distribution of the sample scores", cap, fig))
    return blocks


def build(inp: RunInputs) -> Section:
    """The Envelope and robustness section (maps, margins, boundaries, campaign), or "not run" notes."""
    s = Section("envelope", "Envelope and robustness")
    from flutterquell.harness.consistency import design_sha256
    sha = design_sha256(inp.run_dir)
    s.blocks.extend(_envelope_blocks(inp.envelope, inp.run_dir / "envelope" / "envelope.json", sha))
    s.blocks.extend(_campaign_blocks(inp.campaign, inp.run_dir / "campaign" / "summary.json",
                                     inp.campaign_meta, sha))
    return s
