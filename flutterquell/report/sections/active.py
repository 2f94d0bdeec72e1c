"""The active design: LQR gains, regulator and observer poles, patch placement."""
from __future__ import annotations

import math

import numpy as np

from ..content import Para, Section, Table, as_dict, complex_pairs, flatten, float_array, fmt, mode_label
from ..inputs import RunInputs


def _slowest(z: np.ndarray, k: int = 4) -> list:
    """The ``k`` slowest poles (largest |z|), conjugate pairs listed once."""
    zz = z[z.imag >= -1e-15] if z.size else z
    order = np.argsort(-np.abs(zz), kind="stable")
    return [zz[i] for i in order[:k]]


def _pole_rows(z: np.ndarray, ts: float | None, k: int = 4) -> list:
    rows = []
    for p in _slowest(z, k):
        row = [f"{p.real:.6f} {'+' if p.imag >= 0 else '−'} {abs(p.imag):.6f}j", f"{abs(p):.6f}"]
        if ts and abs(p) > 0:
            sc = np.log(complex(p)) / ts
            wn = abs(sc)
            row += [f"{abs(sc.imag) / (2 * math.pi):.2f}", f"{-sc.real / wn:.4f}" if wn else "–"]
        else:
            row += ["–", "–"]
        rows.append(row)
    return rows


def _order_text(red) -> str:
    """The law's order ([control] order; design.json active.reduction)."""
    red = as_dict(red)
    if not red:
        return "full (no reduction record)"
    full = red.get("full_order")
    if red.get("order") == full:
        return f"full, {full} states ([control] order = {red.get('order_setting')})"
    return (f"{red.get('order')} of {full} states ([control] order = {red.get('order_setting')}; balanced "
            f"truncation, error bound {fmt(red.get('error_bound'), 3)} noise sigmas per unit u)")


def build(inp: RunInputs) -> Section:
    """The Active design section: gains, poles and the patch placement."""
    d = inp.design
    s = Section("active", "Active design (LQR + observer)")
    act = d.get("active")
    if not act:
        s.blocks.append(Para("Passive-only design ([control] enabled = false): no active law and no "
                             "controller firmware.", "note"))
        return s
    lqr, obs = act.get("lqr", {}), act.get("observer", {})
    K = float_array(lqr.get("K", [[np.nan]]))
    ts = act.get("sample_period_s")
    pz = complex_pairs(lqr.get("poles", [])) if lqr.get("poles") else np.zeros(0, complex)
    oz = complex_pairs(obs.get("poles", [])) if obs.get("poles") else np.zeros(0, complex)
    pc = complex_pairs(lqr.get("poles_continuous", [])) if lqr.get("poles_continuous") else np.zeros(0, complex)
    names = [p.get("name") for p in d.get("patches", [])]
    rows = [
        ["sample rate", f"{fmt(act.get('rate_hz'), 6)} Hz (T = {fmt(ts)} s)"],
        ["input", str(act.get("input", "–"))],
        ["V_max (V) / u_max", f"{fmt(act.get('V_max'))} / {fmt(act.get('u_max'))}"],
        ["LQR weights q / r", f"{fmt(lqr.get('q_weight'))} / {fmt(lqr.get('r_weight'))}"],
        ["gain K", f"{K.shape[0]} × {K.shape[1] if K.ndim > 1 else 1}, max |K| = {fmt(np.nanmax(np.abs(K)))}"],
        ["law order", _order_text(act.get("reduction"))],
    ]
    for i in range(K.shape[0] if K.ndim > 1 else 0):
        nm = names[i] if i < len(names) else f"input {i + 1}"
        norms = f"max |K| = {fmt(np.nanmax(np.abs(K[i])))}, ‖K‖₂ = {fmt(float(np.linalg.norm(K[i])))}"
        rows.append([f"  row {nm}", norms])
    rows += [
        ["closed loop: max |z|", fmt(float(np.max(np.abs(pz))) if pz.size else None, 6)],
        ["closed loop (continuous design): max Re s", fmt(float(np.max(pc.real)) if pc.size else None, 5)],
        ["observer: form / sensors", f"{obs.get('form', '–')} / {len(obs.get('sensors', []))}"],
        ["observer: max |z|", fmt(float(np.max(np.abs(oz))) if oz.size else None, 6)],
    ]
    s.blocks.append(Table("Gains and poles", ["item", "value"], rows))
    hdr = ["z", "|z|", "f (Hz)", "ζ"]
    s.blocks.append(Table("Slowest closed-loop (regulator) poles", hdr, _pole_rows(pz, ts),
                          note="f and ζ of s = ln(z)/T; conjugate pairs listed once."))
    s.blocks.append(Table("Slowest observer poles", hdr, _pole_rows(oz, ts)))
    stab = as_dict(act.get("stabilisability"))
    for key, what in (("uncontrollable_stable_modes", "the patches cannot move"),
                      ("undetectable_stable_modes", "the sensors cannot see")):
        rows = [r for r in stab.get(key) or [] if isinstance(r, dict)]
        if rows:
            txt = ", ".join(f"{mode_label(r.get('mode'))} (Re s = {fmt((r.get('eigenvalue') or [None])[0], 3)} 1/s)"
                            for r in rows)
            s.blocks.append(Para(f"Modes {what}, accepted because the flow damps them at the case's λ and "
                                 f"temperature (stabilisability): {txt}.", "note"))
    pl = d.get("placement")
    if pl:
        rows = flatten(pl, limit=60)
        s.blocks.append(Table("Patch placement (genetic algorithm)", ["item", "value"], [list(r) for r in rows]))
    else:
        s.blocks.append(Para("Patch placement: not run (the case has no [placement]).", "note"))
    return s
