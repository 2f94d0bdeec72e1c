"""Do no harm: at every envelope point, no law leaves the panel worse than uncontrolled.

Two checks per point and law (active, passive), both against the uncontrolled panel at the
same (lambda, T):

* **linear** (:func:`linear_at`): where the open loop is stable (the reduced model,
  short-circuited, linearised about its static equilibrium, :data:`stability.CONVENTION`),
  the law's linear loop must be stable too: the active law's sampled closed loop (the law *at
  that point*: the fixed gains, or the scheduled tables interpolated at (lambda, T) when
  design.json has a ``schedule``) has spectral radius below 1, the passive circuits' loop no
  eigenvalue with a positive real part;
* **firmware in the loop** (:func:`judge`): where the uncontrolled panel decays, the law's run
  must decay (``destabilises`` otherwise: an oscillation or a divergence the panel did not
  have); where it flutters, the law's residual oscillation must not exceed the uncontrolled
  one by more than :data:`WORSE_TOL` (``worse``). An active law that is worse where no law
  within ``u_max`` stabilises the point is ``worse, beyond authority`` (shown, not counted);
  the shunts are passive, always "within authority" (a circuit can always be left open).

``FAILURES`` are the verdicts counted as failures (the envelope's exit status 1).
"""
from __future__ import annotations

import numpy as np

from . import stability

WORSE_TOL = 0.02
"""Relative excess of a law's residual oscillation over the uncontrolled one that counts as
"worse". Both are the half peak-to-peak of the last ten cycles of a limit cycle of the same
plant, read from windows of different lengths; the classifier calls a limit cycle steady within
0.1 % per cycle (:data:`design.response.GROWTH_TOL`), so ten cycles of a still-settling cycle
move it by about 1 %: 2 % is twice that."""
VERDICTS = ("ok", "destabilises", "worse", "worse, beyond authority")
FAILURES = ("destabilises", "worse")
LAWS = ("active", "passive")


def law_at(design: dict, lam: float, T: float) -> stability.Law:
    """The active law the firmware runs at (lam, T): design.json's fixed gains, or its
    ``schedule`` interpolated there (:class:`design.scheduled_law.ScheduledLaw`: at a grid node
    that node's law, between nodes the bilinear blend of every table, the double and float
    firmware's; the fixed-point firmware blends the points' K M products instead,
    :func:`codegen.scheduled.fixed_law_reals`, which this (K, M) pair does not represent)."""
    return stability.Law.of_firmware(design)(lam, T)


def linear_at(nominal, lam: float, T: float) -> dict:
    """The linear verdicts at (lam, T), each as a spectral radius per sample of its loop (below 1:
    stable; continuous eigenvalues s as exp(max Re s x period)) and a flag: ``open_radius`` /
    ``open_stable`` (short circuit, the active period), ``active_radius`` / ``active_stable``,
    ``passive_radius`` / ``passive_stable`` (the synthetic-inductor period); None without that law.
    A point without a static equilibrium is unstable for every loop."""
    s = nominal.setup
    out = {"open_radius": None, "open_stable": False, "active_radius": None, "active_stable": None,
           "passive_radius": None, "passive_stable": None}
    try:
        q0 = stability.statespace.equilibrium(s.rom, lam, T)
    except stability.statespace.EquilibriumError:
        return {**out, **{f"{m}_stable": False for m in LAWS if _has(nominal, m)}}
    ev = np.linalg.eigvals(stability.statespace.linearize(s.rom, lam, s.case.flow.mu_over_mach, T, q0).A)
    out["open_radius"] = _radius(np.max(ev.real), nominal.Ts)
    out["open_stable"] = not stability.open_unstable(s, T)(lam)
    if _has(nominal, "active"):
        ctrl = law_at(nominal.design, lam, T).controller()
        rho = stability.spectral_radius(stability.closed_loop(
            stability.plant_discrete(s, nominal.sensors, nominal.Ts, lam, T), ctrl))
        out["active_radius"], out["active_stable"] = rho, bool(rho <= 1.0 + 1e-9)
    if _has(nominal, "passive"):
        R = np.array([r for r, _ in nominal.shunts]); L = np.array([x for _, x in nominal.shunts])
        sm = stability.ShuntModel.from_rom(s.rom, lam, s.case.flow.mu_over_mach, T, q0)
        re = float(np.max(sm.eigenvalues(R, L).real))
        out["passive_radius"], out["passive_stable"] = _radius(re, nominal.Tsh), bool(re <= 0.0)
    return out


def _has(nominal, mode: str) -> bool:
    return nominal.design.get("active") is not None if mode == "active" else bool(nominal.shunts)


def _radius(max_real: float, period: float) -> float:
    return float(np.exp(max_real * period))


def judge(unc: dict, law: dict, mode: str, linear: dict) -> dict:
    """The do-no-harm verdict of ``law`` (a point's outcome of ``mode``) against ``unc`` (the
    uncontrolled outcome at the same point), with ``linear`` (:func:`linear_at`)."""
    why = []
    if linear["open_stable"] and linear.get(f"{mode}_stable") is False:
        why.append("its linear loop is unstable where the open loop is stable")
    if unc["state"] == "decay":
        if law["state"] != "decay":
            why.append(f"the uncontrolled panel decays, with the law it is {law['state']}")
        verdict = "destabilises" if why else "ok"
    else:
        a_u, a_l = unc.get("amplitude_w_over_h"), law.get("amplitude_w_over_h")
        worse = law["state"] == "divergent" or (a_l is not None and a_u is not None and a_l > (1 + WORSE_TOL) * a_u)
        if why:
            verdict = "destabilises"
        elif worse:
            within = law.get("within_authority", True)
            verdict = "worse" if within else "worse, beyond authority"
            why.append(f"residual {_f(a_l)} h against {_f(a_u)} h uncontrolled"
                       + ("" if within else " (no law within u_max stabilises the point)"))
        else:
            verdict = "ok"
    return {"do_no_harm": verdict, "do_no_harm_reason": "; ".join(why) or None}


def _f(x) -> str:
    return "divergent" if x is None else f"{x:.4g}"


def summary(points: list) -> dict:
    """Counts over an envelope's points: per law and verdict, and the failing points."""
    counts = {m: {v: 0 for v in VERDICTS} for m in LAWS}
    failing = []
    for p in points:
        v = p.get("do_no_harm")
        if v is None:
            continue
        counts[p["mode"]][v] += 1
        if v in FAILURES:
            failing.append({k: p[k] for k in ("lambda", "temperature", "mode", "do_no_harm", "do_no_harm_reason")})
    counts = {m: c for m, c in counts.items() if any(c.values())}
    return {"failures": len(failing), "counts": counts, "failing_points": failing, "worse_tol": WORSE_TOL}
