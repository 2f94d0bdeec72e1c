"""Accuracy and cost of the projected perturbed plant against a full rebuild, on campaign samples.

For the first N samples of a campaign (default spec, seed S) of a design folder, each
perturbed structure (E, rho, ply angles as drawn) is built twice:

* projected: the perturbed FE model on the design's nominal mode shapes
  (:func:`flutterquell.design.simulate.projected_setup`, what the campaign runs);
* rebuilt: the perturbed FE model re-eigensolved (40 modes), reduced on its own lowest n
  modes (n the design's basis size), with the full 40-mode boundary as well.

Printed per sample: the largest relative frequency difference (projected / rebuilt - 1:
Rayleigh-Ritz gives >= 0), the damped flutter boundary lambda_cr (mu/M of the case) of the
projected, the rebuilt n-mode and the full 40-mode models, whether the old look-up of the
basis by label fails, and the wall time of each build. Nothing is written.

Usage: ``python benchmarks/perturbed_basis.py DIR [--samples 6] [--seed 1]``
(DIR: a design folder, e.g. a copy of ``firmware_c/generated/paper-single``)
"""
from __future__ import annotations

import argparse
import time

import numpy as np
from flutterquell.design import simulate
from flutterquell.design.case import case_from_dict
from flutterquell.design.modal import ReductionError
from flutterquell.harness import operating_point
from flutterquell.harness.campaign import sample as campaign_sample, spec as campaign_spec
from flutterquell.harness.plant import setup as plant_setup


def _label_lookup_fails(nominal, d: dict) -> bool:
    """Whether the pre-projection rebuild (basis looked up by mode label) raises."""
    try:
        operating_point.build_setup(d, plant_setup.basis_spec(nominal.design, labels_first=True))
    except ReductionError:
        return True
    return False


def compare(nominal, p: dict) -> dict:
    """Projected against rebuilt: frequency difference, damped boundaries, times (s)."""
    d = campaign_sample.perturbed_case(nominal.design_case, p)
    case = operating_point._thermal_case(case_from_dict(d, "<sample>"))
    phi = nominal.setup.rom.phi
    t0 = time.perf_counter()
    pr = simulate.projected_setup(case, phi, boundaries=True)
    t1 = time.perf_counter()
    rb = simulate.reduced_setup(case, spec=list(range(phi.shape[1])))
    t2 = time.perf_counter()
    return {"dfreq": float(np.max(pr.rom.omega / rb.rom.omega - 1.0)),
            "dfreq_min": float(np.min(pr.rom.omega / rb.rom.omega - 1.0)),
            "lam_proj": pr.lambda_cr_reduced_damped, "lam_rebuilt": rb.lambda_cr_reduced_damped,
            "lam_full": rb.lambda_cr_full_damped, "t_proj": t1 - t0, "t_rebuilt": t2 - t1,
            "label_fails": _label_lookup_fails(nominal, d)}


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("dir")
    ap.add_argument("--samples", type=int, default=6)
    ap.add_argument("--seed", type=int, default=1)
    a = ap.parse_args(argv)
    nominal = operating_point.load_nominal(a.dir)
    spec = campaign_spec.load(None).resolved()
    lam0 = nominal.setup.lambda_cr_reduced_damped
    print(f"{a.dir}: {nominal.setup.rom.n} modes, nominal damped lambda_cr {lam0:.3f}")
    print(f"{'id':>3} {'dfreq max':>9} {'dfreq min':>9} {'lam proj':>9} {'rebuilt':>9} {'rel diff':>9} "
          f"{'full 40':>9} {'t proj':>7} {'t rebuilt':>9}  label look-up")
    worst_f = worst_l = 0.0
    for i in range(a.samples):
        r = compare(nominal, campaign_sample.draw(nominal, spec, a.seed, i))
        rel = abs(r["lam_proj"] - r["lam_rebuilt"]) / r["lam_rebuilt"]
        worst_f, worst_l = max(worst_f, abs(r["dfreq"]), abs(r["dfreq_min"])), max(worst_l, rel)
        print(f"{i:>3} {r['dfreq']:>9.2e} {r['dfreq_min']:>9.2e} {r['lam_proj']:>9.3f} {r['lam_rebuilt']:>9.3f} "
              f"{rel:>9.2e} {r['lam_full']:>9.3f} {r['t_proj']:>7.2f} {r['t_rebuilt']:>9.2f}  "
              f"{'FAILS' if r['label_fails'] else 'ok'}")
    print(f"worst |frequency difference| {worst_f:.2e}, worst damped-boundary difference {worst_l:.2e} "
          f"(projected vs rebuilt on the same number of modes)")


if __name__ == "__main__":
    main()
