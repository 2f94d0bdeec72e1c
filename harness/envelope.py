"""The flight envelope of a design folder: where, in lambda x temperature, the fixed firmware works.

``DIR/envelope/envelope.json`` (written whole)::

    design_sha256 sha256 of the design.json it was computed for
    lambda        [..] grid of dynamic pressures (the case's lambda definition)
    temperature   [..] grid of temperature amplitudes (K) of ``distribution``
    distribution  the case's thermal distribution, or "sine" when the case is unheated
    convention    the one convention of every lambda boundary and margin (:data:`stability.CONVENTION`)
    linear        one entry per temperature of each: stable_lambda_{open,active,passive} (every
                  stable lambda interval [lower, upper], upper null = stable to the searched limit;
                  gaps between intervals are holes), lambda_cr_{open_reduced,active,passive} and
                  lambda_stable_from_{open,active,passive} (upper and lower edge of the interval
                  holding the design lambda), lambda_cr_open (analyze's undamped full model, reference)
    points        [{lambda, temperature, mode, state, amplitude_w_over_h, max_command_ratio,
                    settling_cycles}], mode "uncontrolled" | "fixed-gain" | "active" | "passive"
                  ("fixed-gain": a gain-scheduled design's single-point law, beside its scheduled
                  "active" law, :mod:`harness.fixed_gain`); the active and fixed-gain
                  points also carry ``within_authority`` (bool: some law within u_max recovers
                  the point from the limit cycle the envelope switches on into,
                  :func:`authority_verdict`), so "beyond authority" is told apart from "the
                  firmware fails"; ``authority_basis`` (linear | firmware | nonlinear-run | null),
                  ``authority_peak_command_ratio`` (the smallest peak |u| of a stabilising law
                  for the standard 0.01 h disturbance) and ``authority_peak_at_lco`` (the same
                  scaled to the uncontrolled amplitude)
                  The active points of a gain-scheduled firmware also carry ``schedule_status``
                  and ``schedule_status_bits`` (its status bits at the point's exact operating
                  point given as its scheduling inputs, :mod:`harness.schedule_inputs`)
                  Every point also carries ``linear_stable`` and ``linear_radius`` (its loop's
                  spectral radius per sample, :func:`harness.do_no_harm.linear_at`, which decides
                  a tiny response), ``growth_per_cycle``, ``growing`` and ``verdict_method``; a
                  law's point ``do_no_harm`` ("ok" | "destabilises" | "worse" | "worse, beyond
                  authority") and ``do_no_harm_reason`` (:mod:`harness.do_no_harm`)
    do_no_harm    {failures, counts {mode: {verdict: n}}, failing_points, worse_tol}
    margins       at the design point (:func:`harness.stability.margins`)
    design        {lambda, temperature, T_buckling, lambda_cr_analyze, boundaries, sil_agreement}:
                  the design point is always a grid node (:func:`with_point`);
                  ``sil_agreement`` {modes {mode: {envelope, sil, agrees}}, agrees} against
                  ``sil/results.json`` (None without it)
    coverage      per active law (fixed-gain, active): {mode, fluttering, within_authority,
                  suppressed, suppressed_within_authority, schedule_status} (:func:`coverage`)
    schedule      null for a fixed-gain design; else {lambda, temperature (the grid ranges),
                  fixed_gain (where the "fixed-gain" law comes from, :data:`harness.fixed_gain.SOURCE`)}

A point whose state disagrees with its growth or linear verdict is refused as an internal
error (:func:`check_point`), never written.

Per point the firmware runs in the loop (:mod:`harness.engine`): the panel uncontrolled
(short circuit) until ``t_on`` — the uncontrolled outcome is read over that stretch — then
the active firmware until ``t_end``; the synthetic-inductor firmware from the same start
over three times the window (its damping is light), as the SIL scenarios do.
"""
from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from flutterquell.design import design_file, response, schedule, suppression
from flutterquell.design.plant import INITIAL_W_OVER_H

from . import cluster, consistency, do_no_harm, engine, fixed_gain, operating_point, stability

FILENAME = "envelope.json"
DIRNAME = "envelope"
DEFAULT_N = (9, 5)
"""Default grid sizes (lambda, temperature)."""
PASSIVE_WINDOW = suppression.PASSIVE_WINDOW   # the one window rule (design/suppression.py)
MODES = ("uncontrolled", fixed_gain.MODE, "active", "passive")
"""The modes of a point; ``fixed-gain`` only for a gain-scheduled design (:mod:`harness.fixed_gain`)."""
ACTIVE_MODES = (fixed_gain.MODE, "active")


def default_grids(nominal, n=DEFAULT_N) -> tuple[tuple, tuple]:
    """lambda: 0.5..2 x the design's; T: 0..1.5 x the case's (1.5 x buckling when unheated)."""
    T_hi = schedule.ENVELOPE_T_FACTOR * (nominal.T_case if nominal.T_case > 0 else nominal.T_buckling)
    return (0.5 * nominal.lam, 2.0 * nominal.lam, n[0]), (0.0, T_hi, n[1])


def design_modes(design: dict, modes=MODES) -> tuple:
    """The modes of ``modes`` the design has laws for (a one-law design: no active or no passive runs)."""
    have = {"uncontrolled": True, "active": design.get("active") is not None, "passive": bool(design.get("shunts")),
            fixed_gain.MODE: fixed_gain.single_point_design(design) is not None}
    return tuple(m for m in modes if have[m])


def point_outcomes(p: dict, lam: float, T: float, time_scale: float = 1.0, modes=MODES,
                   loop_engine: str = engine.DEFAULT_ENGINE, fixed: dict | None = None) -> list[dict]:
    """The outcomes of ``modes`` (uncontrolled, fixed-gain, active, passive) at (lam, T) (a Dask
    task; ``loop_engine``: "c" the compiled loop, "python" the numpy one; ``fixed``: the
    fixed-gain firmware payload of a scheduled design, :func:`harness.fixed_gain.payload`). A
    gain-scheduled firmware reads (lam, T) exactly as its scheduling inputs. Each outcome carries
    the linear verdict of its loop; a law's, its do-no-harm verdict (:mod:`harness.do_no_harm`)."""
    return points_outcomes(p, [(lam, T)], time_scale, modes, loop_engine, fixed)[0]


@cluster.pinned
def points_outcomes(p: dict, points, time_scale: float = 1.0, modes=MODES,
                    loop_engine: str = engine.DEFAULT_ENGINE, fixed: dict | None = None) -> list[list[dict]]:
    """:func:`point_outcomes` of several (lam, T) points (one Dask task): each mode's runs of all
    the points stepped together (:func:`harness.engine.run_outcomes`; the points share the
    structure, so the batched plant stores its cubic operators once). A point's outcomes are
    those it has alone."""
    nominal, fw = cluster.materialise(p)
    pts = [(float(lam), float(T)) for lam, T in points]
    setups = [operating_point.setup_at(nominal.setup, lam, T) for lam, T in pts]
    scs = [suppression.scenario(s, nominal.Ts) for s in setups]
    win = [(sc.t_on * time_scale, sc.t_end * time_scale) for sc in scs]
    lins = [do_no_harm.linear_at(nominal, lam, T) for lam, T in pts]
    outs: list[dict] = [{} for _ in pts]

    def uncontrolled_runs(idx):
        return engine.run_outcomes("uncontrolled", [{"setup": setups[k], "Ts": nominal.Ts, "t_on": win[k][0],
                                                     "t_end": win[k][0], "linear_radius": lins[k]["open_radius"]}
                                                    for k in idx],
                                   firmware=fw, sensors=nominal.sensors, engine=loop_engine)

    if "active" in modes:
        got = engine.run_outcomes("active", [{"setup": s, "Ts": nominal.Ts, "t_on": a, "t_end": e, "schedule": pt,
                                              "linear_radius": lin["active_radius"]}
                                             for s, (a, e), pt, lin in zip(setups, win, pts, lins)],
                                  firmware=fw, sensors=nominal.sensors, engine=loop_engine)
        for o, (oa, _) in zip(outs, got):
            o["active"] = oa
    else:                                       # the uncontrolled stretch alone
        got = uncontrolled_runs(range(len(pts)))
        for o, (ou, _) in zip(outs, got):
            o["uncontrolled"] = ou
    for o, (_, ra), lin in zip(outs, got, lins):
        if ra is not None:
            o["uncontrolled"] = _uncontrolled(ra, lin["open_radius"])
    lost = [k for k, o in enumerate(outs) if "uncontrolled" not in o]   # the active run diverged
    for k, (ou, _) in zip(lost, uncontrolled_runs(lost) if lost else []):
        outs[k]["uncontrolled"] = ou
    if "passive" in modes:
        gp = engine.run_outcomes("passive", [{"setup": s, "Ts": nominal.Tsh, "t_on": a,
                                              "t_end": a + PASSIVE_WINDOW * (e - a),
                                              "linear_radius": lin["passive_radius"]}
                                             for s, (a, e), lin in zip(setups, win, lins)],
                                 firmware=fw, engine=loop_engine)
        for o, (op, _) in zip(outs, gp):
            o["passive"] = op
    if fixed_gain.MODE in modes and fixed is not None:
        gf = engine.run_outcomes("active", [{"setup": s, "Ts": nominal.Ts, "t_on": a, "t_end": e}
                                            for s, (a, e) in zip(setups, win)],
                                 firmware=cluster.materialise_firmware(fixed), sensors=nominal.sensors,
                                 engine=loop_engine)
        for o, (of, _) in zip(outs, gf):
            o[fixed_gain.MODE] = of
    rows = []
    for out, s, (lam, T), (t_on, t_end), lin in zip(outs, setups, pts, win, lins):
        if "active" in modes:
            laws = [out[m] for m in ACTIVE_MODES if m in out]
            best = next((o for o in laws if o.get("state") == "decay"), out["active"])
            verdict = authority_verdict(nominal, s, lam, T, out["uncontrolled"], best, t_on, t_end, loop_engine)
            for o in laws:
                o.update(verdict)
        out["uncontrolled"].update(linear_stable=lin["open_stable"], linear_radius=lin["open_radius"])
        for m in do_no_harm.LAWS:
            if m in modes and m in out:
                out[m].update(linear_stable=lin[f"{m}_stable"], linear_radius=lin[f"{m}_radius"],
                              **do_no_harm.judge(out["uncontrolled"], out[m], m, lin))
        base = {"lambda": lam, "temperature": T}
        one = [{**base, "mode": m, **out[m]} for m in MODES if m in modes and m in out]
        for r in one:
            check_point(r)
        rows.append(one)
    return rows


def check_point(r: dict) -> dict:
    """Refuse (:class:`design.response.ResponseBug`, an internal error) a point whose ``state``
    disagrees with its own growth or linear verdict: "decay" while growing or with a fitted
    growth above 1 per cycle, "decay" decided by a linear radius of 1 or more, a state not in
    :data:`design.response.STATES`, or a divergent point with an amplitude."""
    where = f"envelope point ({r['lambda']:g}, {r['temperature']:g} K, {r['mode']})"
    st, g, method = r["state"], r.get("growth_per_cycle"), r.get("verdict_method")
    bad = None
    if st not in response.STATES:
        bad = f"state {st!r} is not one of {response.STATES}"
    elif st == "decay" and r.get("growing"):
        bad = "'decay' but growing"
    elif st == "decay" and method == "trend" and g is not None and g > 1.0:
        bad = f"'decay' with a fitted growth of {g:.6g} per cycle"
    elif method == "linear" and (st == "decay") != (r.get("linear_radius") is not None and r["linear_radius"] < 1.0):
        bad = f"{st!r} decided by a linear radius of {r.get('linear_radius')}"
    elif st == "divergent" and r.get("amplitude_w_over_h") is not None:
        bad = f"'divergent' with a finite residual amplitude {r['amplitude_w_over_h']:.4g}"
    if bad:
        raise response.ResponseBug(f"{where}: {bad}")
    return r



GROUP = 8
"""Grid points per Dask task (stepped together by the batched plant kernel)."""


def authority_peak(nominal, s, lam: float, T: float) -> float:
    """The smallest peak |u| of a stabilising candidate law at (lam, T) for the standard 0.01 h
    disturbance (:func:`design.schedule.authority_peak`, the design's LQR weight as the scale of
    the candidates)."""
    return schedule.authority_peak(s, lam, T, float(nominal.design["active"]["lqr"]["r_weight"]))


def authority_verdict(nominal, s, lam: float, T: float, unc: dict, active: dict, t_on: float, t_end: float,
                      loop_engine: str = engine.DEFAULT_ENGINE) -> dict:
    """``within_authority`` for the disturbance the envelope applies: the law is switched on into
    the uncontrolled panel's established limit cycle (amplitude A, w/h; 0.01 h when it decays).
    Within authority when some candidate law (:func:`design.schedule.authority_law`, the
    design's weights x R_FACTORS) stabilises the nominal linear plant and

    * ``linear``: its linear peak command from A (the 0.01 h peak x A / 0.01) is within u_max
      (the loop never saturates), or
    * ``firmware``: the firmware under test itself decays from the limit cycle (a law within
      u_max does), or
    * ``nonlinear-run``: that candidate, saturated at u_max, run in the same plant from the same
      limit cycle, decays (run by the batched kernel, :func:`harness.engine.run_outcomes`, as
      the envelope's own runs: the single-run kernel differs in the last bits, which a
      saturated limit cycle grows into another verdict).

    Otherwise beyond authority (``authority_basis`` null): no law of the family is shown to
    recover the limit cycle within u_max -- a stated criterion, not a proof that none can."""
    u_max = float(nominal.design["active"]["u_max"])
    peak, act = schedule.authority_law(s, lam, T, float(nominal.design["active"]["lqr"]["r_weight"]))
    A = max(float(unc.get("amplitude_w_over_h") or 0.0), INITIAL_W_OVER_H)
    at_lco = peak * A / INITIAL_W_OVER_H
    basis = None
    if act is not None and at_lco <= u_max:
        basis = "linear"
    elif act is not None and active.get("state") == "decay":
        basis = "firmware"
    elif act is not None:
        law = act.law()
        law.u_max = u_max
        (o, _), = engine.run_outcomes("active", [{"setup": s, "Ts": nominal.Ts, "t_on": t_on, "t_end": t_end}],
                                      firmware=law, sensors=nominal.sensors, engine=loop_engine)
        basis = "nonlinear-run" if o["state"] == "decay" else None
    return {"within_authority": basis is not None, "authority_basis": basis,
            "authority_peak_command_ratio": peak if np.isfinite(peak) else None,
            "authority_peak_at_lco": at_lco if np.isfinite(at_lco) else None}


def within_authority(nominal, s, lam: float, T: float) -> bool:
    """Linear authority for the standard 0.01 h disturbance (:func:`authority_peak` <= u_max);
    the envelope's verdict is :func:`authority_verdict`."""
    return bool(authority_peak(nominal, s, lam, T) <= float(nominal.design["active"]["u_max"]))


def _uncontrolled(r, linear_radius: float | None = None) -> dict:
    """The outcome of the uncontrolled stretch of a run (before the switch-on)."""
    pre = r.t < r.t_on
    amp = float(r.metrics["uncontrolled_amplitude_w_over_h"])
    v = response.check(response.classify(r.t[pre], r.w_over_h[pre], linear_radius=linear_radius), amp,
                       where="uncontrolled stretch")
    return {"state": v.state, "amplitude_w_over_h": amp, "growth_per_cycle": v.growth_per_cycle, "growing": v.growing,
            "verdict_method": v.method, "max_command_ratio": 0.0, "settling_cycles": None}


@cluster.pinned
def linear_task(p: dict, T: float) -> dict:
    """The linear boundaries at temperature amplitude ``T`` (one Dask task; ``p`` the packed design)."""
    nominal, _ = cluster.materialise(p)
    return stability.boundaries(nominal, T)


@cluster.pinned
def run(folder, lam_spec=None, T_spec=None, scheduler=None, n_workers=None, progress=True,
        time_scale: float = 1.0, write: bool = True, modes=MODES, loop_engine: str = engine.DEFAULT_ENGINE) -> dict:
    """Compute the envelope of ``folder`` on Dask and write ``folder/envelope/envelope.json``
    (``modes``: a subset of :data:`MODES` for a quicker look, e.g. the uncontrolled panel only).
    Pinned to one BLAS thread (:func:`harness.cluster.single_thread`), as every task: the
    design point's boundaries computed here are the workers' bits."""
    from distributed import as_completed
    folder = Path(folder)
    for spec, key in ((lam_spec, "lambda"), (T_spec, "temperature")):
        if spec is not None:
            operating_point.grid(spec, None, key)          # bad grids fail before any work
    if (folder / "design.json").is_file():
        consistency.check_run_folder(folder)               # firmware / results of another design: exit 2
    nominal = operating_point.load_nominal(folder)
    modes = design_modes(nominal.design, modes)
    dl, dt = default_grids(nominal)
    lams = with_point(operating_point.grid(lam_spec, dl, "lambda"), nominal.lam)
    temps = with_point(operating_point.grid(T_spec, dt, "temperature"), nominal.T_case)
    p = cluster.payload(folder)
    fg = fixed_gain.payload(folder) if fixed_gain.MODE in modes else None
    with cluster.client(scheduler, n_workers) as c:
        pf = c.scatter(p, broadcast=True)
        # as a list: a scattered dict's keys become Dask keys, and this payload's ("firmware",
        # "sha256") would then be the folder payload's own
        fgf = c.scatter([fg], broadcast=True)[0] if fg is not None else None
        lin = [c.submit(linear_task, pf, float(T), pure=False) for T in temps]
        cells = [(i, j) for j in range(len(temps)) for i in range(len(lams))]
        w = max(int(n_workers or 2), 1)
        size = max(1, min(GROUP, -(-len(cells) // (2 * w))))
        chunks = [cells[k:k + size] for k in range(0, len(cells), size)]
        pts = {c.submit(points_outcomes, pf, [(float(lams[i]), float(temps[j])) for i, j in ch], time_scale,
                        tuple(modes), loop_engine, fgf, pure=False): ch for ch in chunks}
        rows = {}
        for fut in _bar(as_completed(list(pts)), len(pts), progress, "envelope"):
            for cell, r in zip(pts[fut], fut.result()):
                rows[cell] = r
        lin = [f.result() for f in lin]
    points = [r for j in range(len(temps)) for i in range(len(lams)) for r in rows[(i, j)]]
    design_T = nominal.T_case
    at_design = stability.boundaries(nominal, design_T)
    res = {"design_sha256": consistency.design_sha256(folder) if (folder / "design.json").is_file() else None,
           "lambda": lams.tolist(), "temperature": temps.tolist(), "distribution": nominal.distribution,
           "convention": stability.CONVENTION,
           "linear": {k: [b[k] for b in lin] for k in lin[0]},
           "points": points,
           "margins": stability.margins(nominal, at_design),
           "do_no_harm": do_no_harm.summary(points),
           "design": {"lambda": nominal.lam, "temperature": design_T, "T_buckling": nominal.T_buckling,
                      "lambda_cr_analyze": nominal.design["flutter"]["lambda_cr_full"],
                      "boundaries": at_design,
                      "sil_agreement": sil_agreement(folder, points, nominal.lam, design_T)},
           "schedule": _schedule_record(nominal.design, fg)}
    res["coverage"] = coverage(res)
    if write:
        design_file.write_folder(folder / DIRNAME, {FILENAME: design_file.dumps(res)})
    return res


def with_point(grid: np.ndarray, x: float) -> np.ndarray:
    """``grid`` with ``x`` inserted (sorted) when it lies inside and is not already a node (to
    1e-9 relative): the design point is then a grid point, so its cell in the maps is its own
    outcome, the one SIL shows."""
    if not (grid[0] <= x <= grid[-1]) or np.any(np.abs(grid - x) <= 1e-9 * max(abs(x), 1.0)):
        return grid
    return np.sort(np.append(grid, float(x)))


SIL_OF_MODE = {"uncontrolled": ("active", "uncontrolled_state"), "active": ("active", "state"),
               "passive": ("passive", "state")}
"""Where SIL's nominal scenarios (``sil/results.json``) record each mode's state at the design point."""


def sil_agreement(folder, points: list, lam: float, T: float) -> dict | None:
    """Per mode, the design point's envelope state beside SIL's (``sil/results.json``, the
    nominal scenarios), and ``agrees``; None without SIL results or when the design point is
    not on the grid."""
    p = Path(folder) / "sil" / "results.json"
    if not p.is_file():
        return None
    import json
    sc = {x.get("name"): x for x in json.loads(p.read_text(encoding="utf-8")).get("scenarios", [])}
    here = {r["mode"]: r["state"] for r in points
            if abs(r["lambda"] - lam) <= 1e-9 * max(lam, 1.0) and abs(r["temperature"] - T) <= 1e-9 * max(T, 1.0)}
    if not here:
        return None
    out = {}
    for mode, st in here.items():
        if mode not in SIL_OF_MODE:              # the fixed-gain comparison law has no SIL scenario
            continue
        name, key = SIL_OF_MODE[mode]
        sil = (sc.get(name) or {}).get(key)
        if sil is not None:
            out[mode] = {"envelope": st, "sil": sil, "agrees": st == sil}
    return {"modes": out, "agrees": all(v["agrees"] for v in out.values())}


def failed(res: dict) -> list:
    """Why the envelope fails its checks (empty: it passes): do-no-harm failures and a design
    point whose envelope state disagrees with SIL's."""
    out = []
    n = (res.get("do_no_harm") or {}).get("failures", 0)
    if n:
        out.append(f"do no harm: {n} point(s) where a law leaves the panel worse than uncontrolled")
    ag = (res.get("design") or {}).get("sil_agreement")
    if ag and not ag["agrees"]:
        bad = [f"{m} {v['envelope']} (SIL {v['sil']})" for m, v in ag["modes"].items() if not v["agrees"]]
        out.append("design point disagrees with SIL: " + ", ".join(bad))
    return out


def _schedule_record(design: dict, fg: dict | None) -> dict | None:
    """envelope.json ``schedule``: the grid ranges of a gain-scheduled design and where its
    fixed-gain comparison comes from; None for a fixed-gain design."""
    sch = design.get("schedule")
    if sch is None:
        return None
    return {"lambda": [sch["lambda"]["lo"], sch["lambda"]["hi"]],
            "temperature": [sch["temperature"]["lo"], sch["temperature"]["hi"]],
            "distribution": sch.get("distribution"),
            "fixed_gain": None if fg is None else {"mode": fixed_gain.MODE, "source": fg["source"],
                                                   "numeric_type": fg["numeric_type"]}}


def coverage(res: dict) -> list[dict]:
    """Per active law (fixed-gain, active): the points where the uncontrolled panel flutters (not
    decaying), those within authority, and how many of them the law suppresses (its run decays),
    with the scheduling status counts of a gain-scheduled law (issue 26's coverage measure)."""
    pts = res["points"]
    unc = {(r["lambda"], r["temperature"]): r["state"] for r in pts if r["mode"] == "uncontrolled"}
    out = []
    for m in ACTIVE_MODES:
        rows = [r for r in pts if r["mode"] == m and unc.get((r["lambda"], r["temperature"])) != "decay"]
        if not any(r["mode"] == m for r in pts):
            continue
        auth = [r for r in rows if r.get("within_authority")]
        st = [r["schedule_status_bits"] for r in pts if r["mode"] == m and "schedule_status_bits" in r]
        out.append({"mode": m, "fluttering": len(rows), "within_authority": len(auth),
                    "suppressed": sum(r["state"] == "decay" for r in rows),
                    "suppressed_within_authority": sum(r["state"] == "decay" for r in auth),
                    "schedule_status": None if not st else
                    {name: sum(name in b for b in st) for name in ("lambda_clipped", "temperature_clipped",
                                                                    "input_invalid")}})
    return out


def _bar(it, total, progress, desc):
    if not progress:
        return it
    from tqdm import tqdm
    return tqdm(it, total=total, desc=desc, unit="pt", file=sys.stderr)


def format_table(res: dict) -> str:
    """Per temperature: the stable lambda intervals of each law, then a state map (rows lambda)."""
    L = res["linear"]
    lines = [f"stable lambda intervals ({res.get('convention', stability.CONVENTION)})",
             f"{'T (K)':>8} {'open':>22} {'active':>22} {'passive':>30} {'open, full undamped':>20}"]
    for k, T in enumerate(res["temperature"]):
        iv = [_intervals(L.get(f"stable_lambda_{n}", [None] * (k + 1))[k]) for n in ("open", "active", "passive")]
        lines.append(f"{T:8.3g} {iv[0]:>22} {iv[1]:>22} {iv[2]:>30} {_f(L['lambda_cr_open'][k], 20)}")
    code = {"decay": ".", "lco": "o", "divergent": "X"}
    lines.append("")
    shown = [m for m in MODES if m != fixed_gain.MODE or any(r["mode"] == m for r in res["points"])]
    lines.append(f"states ({'/'.join(shown)}; . decay, o lco, X divergent, - no such law)")
    by = {(r["lambda"], r["temperature"], r["mode"]): r["state"] for r in res["points"]}
    lines.append(f"{'lambda':>8}  " + "  ".join(f"{T:>6.3g}" for T in res["temperature"]))
    for lam in res["lambda"]:
        cells = ["".join(code[by[(lam, T, m)]] if (lam, T, m) in by else "-" for m in shown)
                 for T in res["temperature"]]
        lines.append(f"{lam:8.4g}  " + "  ".join(f"{c:>6}" for c in cells))
    dh = res.get("do_no_harm")
    if dh:
        lines.append("")
        lines.append(f"do no harm (worse: residual > {1 + dh['worse_tol']:g} x uncontrolled): "
                     + "; ".join(f"{m} " + ", ".join(f"{v} {n}" for v, n in c.items() if n)
                                 for m, c in dh["counts"].items())
                     + f"; {dh['failures']} failing point(s)")
        for f in dh["failing_points"]:
            lines.append(f"  FAIL lambda {f['lambda']:.4g}, T {f['temperature']:.3g} K, {f['mode']}: "
                         f"{f['do_no_harm']} ({f['do_no_harm_reason']})")
    ag = (res.get("design") or {}).get("sil_agreement")
    if ag:
        lines.append("design point against SIL: " + ", ".join(
            f"{m} {v['envelope']}{'' if v['agrees'] else ' (SIL ' + v['sil'] + ')'}" for m, v in ag["modes"].items())
            + ("" if ag["agrees"] else "  DISAGREES"))
    for c in res.get("coverage") or []:
        sst = c["schedule_status"]
        lines.append(f"{c['mode']:>10}: suppresses {c['suppressed_within_authority']} of the {c['within_authority']} "
                     f"fluttering points within authority ({c['suppressed']} of {c['fluttering']} fluttering)"
                     + ("" if not sst else "; scheduling status " + ", ".join(f"{k} {v}" for k, v in sst.items())))
    m = res["margins"]
    lines.append("")
    lines.append(f"margins at lambda = {m['lambda_design']:g}, T = {m['temperature']:g} K (edge / lambda, "
                 f"lower-upper): open {_pair(m, 'open')}, active {_pair(m, 'active')}, "
                 f"passive {_pair(m, 'passive')}; "
                 f"gain {_f(m.get('gain_margin_lower_db'), 3)}/+{_f(m.get('gain_margin_upper_db'), 3)} dB, "
                 f"phase {_f(m.get('phase_margin_deg'), 3)} deg, delay {m.get('delay_margin_samples')} samples")
    return "\n".join(lines)


def _intervals(ivs) -> str:
    """"[a, b] [c, d]" of a list of stable intervals ("none" when empty, "inf" for an open upper edge)."""
    if ivs is None:
        return "-"
    return " ".join(f"[{lo:.4g}, {'inf' if hi is None else f'{hi:.4g}'}]" for lo, hi in ivs) or "none"


def _pair(m: dict, k: str) -> str:
    lo, hi = m.get(f"lambda_margin_lower_{k}"), m.get(f"lambda_margin_{k}")
    return f"{_f(lo, 3).strip()}-{_f(hi, 3).strip()}"


def _f(x, w=9):
    return f"{'-':>{w}}" if x is None else f"{x:{w}.4g}"


def states(res: dict, mode: str) -> np.ndarray:
    """(n_lambda, n_T) array of the states of ``mode``."""
    by = {(r["lambda"], r["temperature"]): r["state"] for r in res["points"] if r["mode"] == mode}
    return np.array([[by[(lam, T)] for T in res["temperature"]] for lam in res["lambda"]])
