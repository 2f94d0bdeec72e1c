"""The plant error of a reduced scheduled law's one basis over the envelope: for each order, the
L-inf norm over the unit circle of ``G_i - G_i,r`` at every point of the basis grid (9 x 5 over
the schedule's box; ``G_i`` the point's sampled plant from ``u = V/V_max`` to the readings in
noise sigmas, ``G_i,r`` its projection ``(W A V, W B, C V)``), relative to ``||G_i||_inf``, for
the envelope basis (:mod:`design.envelope_basis`) and the design-point basis (the single-point
law's balanced truncation), with the ratio envelope / design-point in the same process.

    nice python benchmarks/reduction_basis_error.py                       # paper-single, 28 20 12
    nice python benchmarks/reduction_basis_error.py --orders 12 --frequencies 256

The L-inf norm is taken on a grid of frequencies refined around its peaks (design.balanced.hinf_norm);
a projected point may be unstable where the full one is not (the error is then still the frequency
response's, on the circle). Not a bound: a measurement (docs/explanation/reduced-order-laws.md).
"""
from __future__ import annotations

import argparse
import sys
import tempfile
import time
from importlib import resources
from pathlib import Path

import numpy as np

from flutterquell.design import balanced, envelope_basis, reduced_order, schedule, simulate, suppression
from flutterquell.design.case import load_case
from flutterquell.design.errors import DesignImpossibleError


def _hinf(A, B, C, D, n_w: int) -> float:
    return balanced.hinf_norm(A, B, C, D, points=n_w)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--case", default="paper-single")
    ap.add_argument("--orders", nargs="+", type=int, default=[28, 20, 12])
    ap.add_argument("--frequencies", type=int, default=512)
    args = ap.parse_args(argv)
    text = resources.files("flutterquell.design").joinpath(f"cases/{args.case}.toml").read_text()
    with tempfile.TemporaryDirectory() as tmp:
        src = Path(tmp) / "case.toml"
        src.write_text(text, encoding="utf-8")
        setup = simulate.reduced_setup(load_case(str(src)))
    act = suppression.design_active(setup)
    sig = reduced_order.noise_scale(act)
    t0 = time.perf_counter()
    g = envelope_basis.envelope_gramians(setup, act)
    S = envelope_basis.balance_gramians(g["P"], g["Q"], 1)[2]
    bal = reduced_order.balance_plant(act)
    ts = schedule.thermal_setup(setup)
    bx = schedule.box(ts)
    plants = []
    for lam in np.linspace(bx.lam[0], bx.lam[1], envelope_basis.BASIS_GRID[0]):
        for T in np.linspace(bx.temperature[0], bx.temperature[1], envelope_basis.BASIS_GRID[1]):
            try:
                (Ad, Bd, C, D), _ = schedule.nominal_point(ts, act.Ts, act.sensors, float(lam), float(T))
            except DesignImpossibleError:
                continue
            Cs, Ds = C / sig[:, None], D / sig[:, None]
            plants.append((float(lam), float(T), Ad, Bd, Cs, Ds, _hinf(Ad, Bd, Cs, Ds, args.frequencies)))
    print(f"{args.case}: {len(plants)} box points (lambda {bx.lam[0]:.4g}..{bx.lam[1]:.4g}, T "
          f"{bx.temperature[0]:.3g}..{bx.temperature[1]:.3g} K); bases in {time.perf_counter() - t0:.0f} s")
    print(f"{'order':>5} {'basis':>12} {'median rel err':>15} {'max rel err':>12} {'at (lambda, T)':>16} "
          f"{'design pt':>10} {'2 sum discarded':>16}")
    for r in args.orders:
        V_e, W_e, _ = envelope_basis.balance_gramians(g["P"], g["Q"], r)
        red = bal.truncate(r)
        rows = {}
        for name, V, W, tail in (("envelope", V_e, W_e, 2 * float(np.sum(S[r:]))),
                                 ("design-point", red.V, red.W, red.error_bound)):
            errs = []
            for lam, T, Ad, Bd, Cs, Ds, norm in plants:
                Ar, Br, Cr = W @ Ad @ V, W @ Bd, Cs @ V
                n, m = Ad.shape[0], Bd.shape[1]
                # the error system G - G_r: blkdiag(A, A_r), [B; B_r], [C, -C_r], 0
                Ae = np.block([[Ad, np.zeros((n, r))], [np.zeros((r, n)), Ar]])
                e = _hinf(Ae, np.vstack([Bd, Br]), np.hstack([Cs, -Cr]), np.zeros((Cs.shape[0], m)), args.frequencies)
                errs.append((e / norm, lam, T))
            at = min(plants, key=lambda p: abs(p[0] - setup.case.flow.lambda_) + abs(p[1] - setup.dT))
            dp = next(e for e, lam, T in errs if (lam, T) == (at[0], at[1]))
            worst = max(errs)
            rows[name] = (float(np.median([e for e, _, _ in errs])), worst)
            print(f"{r:5d} {name:>12} {rows[name][0]:15.3g} {worst[0]:12.3g} ({worst[1]:6.4g}, {worst[2]:5.3g}) "
                  f"{dp:10.3g} {tail:16.4g}")
        print(f"{'':5} {'ratio':>12} {rows['envelope'][0] / rows['design-point'][0]:15.3f} "
              f"{rows['envelope'][1][0] / rows['design-point'][1][0]:12.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
