"""Where a reduced-order law loses its margins: the reduction or the process noise (issue 27).

For paper-single at two Kalman process-noise levels (the built-in 0.1 and 0.001, each with the
LQR weight r its sweep picks: 1.78 and 0.1), the full-order law's margins and lambda_cr,active
beside those of two reductions of each order:

* ``plant``: the plant balanced and truncated before the design (what ``[control] order`` does,
  :mod:`design.reduced_order`);
* ``controller``: the full-order observer-based controller (y -> u, state [x_pred, u_prev])
  reduced afterwards by closed-loop (frequency-weighted) balanced truncation, Enns' method: the
  controller-state blocks of the Gramians of the closed loop with the full plant (inputs: a
  disturbance at the actuator and each sensor's noise, outputs: the readings in noise sigmas
  and the command) balanced and truncated (Enns 1984; Anderson & Liu 1989, "Controller
  reduction: concepts and approaches"). The loop is stable, so these Gramians exist although the
  controller itself need not be stable.

Every margin is of the law in closed loop with the full-order sampled plant at the design
point (:func:`design.reduced_order.margins`' convention: gain up / down in dB, phase in deg,
delay in whole samples, at the actuator). The baseline of each row is the full-order law of the
same weights and noise, computed in the same process (``vs full``: the reduced law's margin
over the full-order law's).

    python benchmarks/reduction_margins.py                    # about 5-10 minutes
    python benchmarks/reduction_margins.py --orders 12 16 --noise 0.001
"""
from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np
import scipy.linalg as la

from flutterquell.design import reduced_order as ro
from flutterquell.design import effort, statespace, suppression
from flutterquell.design.case import _builtin_files, load_case
from flutterquell.design import simulate

R_OF_NOISE = {0.1: 1.78, 0.001: 0.1}
"""The LQR weight r the built-in sweep picks at each process noise (design.json active.lqr_sweep)."""


def setup_for(noise: float):
    """The reduced setup of the built-in paper-single with ``[control] process_noise = noise``."""
    text = (_builtin_files()["paper-single"].read_text(encoding="utf-8") + f"\n[control]\nprocess_noise = {noise!r}\n")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "paper-single.toml"
        path.write_text(text, encoding="utf-8")
        return simulate.reduced_setup(load_case(path))


def closed_loop_reduced_controller(plant, ctrl, order: int, active):
    """The controller (Ac, Bc, Cc, Dc) truncated to ``order`` states by closed-loop balancing."""
    Ap, Bp, Cp = plant
    Ac, Bc, Cc, Dc = ctrl
    npl, nc, m = Ap.shape[0], Ac.shape[0], Bp.shape[1]
    p = Cp.shape[0]
    sig = ro.noise_scale(active)
    Acl = ro.loop_matrix(plant, ctrl)
    # inputs: actuator disturbance (u units) and sensor noise (one sigma each)
    Bw = np.zeros((npl + nc, m + p))
    Bw[:npl, :m] = Bp
    Bw[npl:, m:] = Bc * sig[None, :]
    # outputs: readings in noise sigmas and the command
    Cz = np.zeros((p + m, npl + nc))
    Cz[:p, :npl] = Cp / sig[:, None]
    Cz[p:, :npl] = Dc @ Cp
    Cz[p:, npl:] = Cc
    P = la.solve_discrete_lyapunov(Acl, Bw @ Bw.T)
    Q = la.solve_discrete_lyapunov(Acl.T, Cz.T @ Cz)
    Pc, Qc = P[npl:, npl:], Q[npl:, npl:]
    Lc = ro.balanced._sqrt_factor(Pc)
    Lo = ro.balanced._sqrt_factor(Qc)
    U, s, Vt = la.svd(Lo.T @ Lc)
    si = 1.0 / np.sqrt(s[:order])
    Tr = Lc @ Vt[:order].T * si[None, :]
    Tl = (si[:, None] * U[:, :order].T) @ Lo.T
    return (Tl @ Ac @ Tr, Tl @ Bc, Cc @ Tr, Dc), s


def margins_of(plant, ctrl) -> dict:
    """:func:`design.reduced_order.margins` for a given (plant, controller) pair."""
    def unstable(g=1.0, d=0):
        return ro._loop_radius(plant, ctrl, g, d) > 1.0 + 1e-9
    if unstable():
        return {"stable": False, "gain_up_db": None, "gain_down_db": None, "phase_deg": None, "delay_samples": 0}
    g_hi = ro._first_crossing(lambda g: unstable(g), 1.0, 100.0, n=200)
    g_lo = ro._first_crossing(lambda x: unstable(1.0 - x), 0.0, 1.0, n=100)
    ph = ro._first_crossing(lambda q: unstable(np.exp(1j * np.radians(q))), 0.0, 180.0, n=181)
    d = next((k for k in range(1, 21) if unstable(1.0, k)), None)
    return {"stable": True, "gain_up_db": None if g_hi is None else float(20 * np.log10(g_hi)),
            "gain_down_db": None if g_lo is None else float(-20 * np.log10(1.0 - g_lo)),
            "phase_deg": ph, "delay_samples": None if d is None else d - 1}


def plant_at(setup, active, lam: float):
    """(Ap, Bp, Cp) of the full sampled plant linearised at ``lam``."""
    pl = statespace.linearize(setup.rom, lam, setup.case.flow.mu_over_mach, setup.dT, active.q_eq)
    Ad, Bd = statespace.discretize(pl.A, pl.B, active.Ts)
    C = active.kalman.C if active.C_plant is None else active.C_plant
    nx, m = Bd.shape
    Ap = np.block([[Ad, np.zeros((nx, m))], [np.zeros((m, nx + m))]])
    return Ap, np.vstack([Bd, np.eye(m)]), np.hstack([C, active.kalman.D])


def lambda_cr(setup, active, ctrl, factor=2.0, steps=40):
    """Lowest lambda above the design's where the loop of ``ctrl`` with the full plant is unstable."""
    lam0 = setup.case.flow.lambda_
    rad = lambda lam: ro._loop_radius(plant_at(setup, active, lam), ctrl)  # noqa: E731
    if rad(lam0) >= 1.0:
        return lam0
    lo = lam0
    for lam in np.linspace(lam0, factor * lam0, steps + 1)[1:]:
        if rad(lam) >= 1.0:
            hi = lam
            for _ in range(25):
                mid = 0.5 * (lo + hi)
                lo, hi = (mid, hi) if rad(mid) < 1.0 else (lo, mid)
            return float(0.5 * (lo + hi))
        lo = lam
    return None


def run(noises, orders) -> list:
    rows = []
    for noise in noises:
        setup = setup_for(noise)
        active = suppression.design_active(setup, r_weight=R_OF_NOISE.get(noise, 1.0))
        assert abs(active.process_noise - noise) < 1e-12, "process noise not applied"
        plant = ro._plant(active)
        full = ro._controller(active)
        m_full = margins_of(plant, full)
        lam_full = effort.lambda_cr_active(setup, active, active.lqr.K)
        n = active.lqr.Ad.shape[0]
        rows.append({"noise": noise, "method": "full", "order": n, "lambda_ratio": 1.0, **m_full})
        bal = ro.balance_plant(active)
        for r in orders:
            try:
                red = ro.reduce_active(active, r, bal)
                lam = effort.lambda_cr_active(setup, red, red.lqr.K)
                m = margins_of(ro._plant(red), ro._controller(red))
            except Exception as e:              # noqa: BLE001 - an experiment: record and go on
                lam, m = None, {"stable": False, "error": str(e)}
            rows.append({"noise": noise, "method": "plant", "order": r,
                         "lambda_ratio": None if lam is None or lam_full is None else lam / lam_full, **m})
            cr, _ = closed_loop_reduced_controller(plant, full, r, active)
            m = margins_of(plant, cr)
            lam = lambda_cr(setup, active, cr) if m["stable"] else None
            rows.append({"noise": noise, "method": "controller", "order": r,
                         "lambda_ratio": None if lam is None or lam_full is None else lam / lam_full, **m})
            print(json.dumps(rows[-2:]), file=sys.stderr, flush=True)
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--noise", nargs="+", type=float, default=[0.1, 0.001])
    ap.add_argument("--orders", nargs="+", type=int, default=[8, 10, 12, 14, 16, 20, 24])
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args(argv)
    rows = run(args.noise, args.orders)
    if args.json:
        print(json.dumps(rows, indent=1))
        return 0
    full = {r["noise"]: r for r in rows if r["method"] == "full"}
    print(f"{'noise':>6} {'method':>10} {'order':>5} {'lam ratio':>9} {'gain up':>8} {'down':>6} {'phase':>6} "
          f"{'delay':>5}  vs full (up, phase, delay)")
    f = lambda x, w=6, p=1: f"{x:{w}.{p}f}" if isinstance(x, (int, float)) else f"{'-':>{w}}"  # noqa: E731
    for r in rows:
        b = full[r["noise"]]
        ratio = lambda k: (r[k] / b[k]) if isinstance(r.get(k), (int, float)) and b.get(k) else None  # noqa: E731
        print(f"{r['noise']:6g} {r['method']:>10} {r['order']:5d} {f(r['lambda_ratio'], 9, 4)} "
              f"{f(r.get('gain_up_db'), 8)} {f(r.get('gain_down_db'))} {f(r.get('phase_deg'))} "
              f"{f(r.get('delay_samples'), 5, 0)}  {f(ratio('gain_up_db'), 5, 2)} {f(ratio('phase_deg'), 5, 2)} "
              f"{f(ratio('delay_samples'), 5, 2)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
