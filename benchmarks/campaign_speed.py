"""Campaign and envelope throughput of paper-dual on this machine (Dask, local cluster).

Measures, in one process run:

* one sample's wall time in this process with each loop engine (``harness/engine.py``): the
  numpy loop (baseline) and the compiled loop (the default), same samples;
* samples per second of a Monte-Carlo campaign (default spec: all three scenarios, compiled
  loop) with one local worker and with two (the baseline is the one-worker run: 2 vs 1);
* the wall time of a small envelope (lambda x T grid) with two workers (compiled loop);

and projects them to the issue's targets: a 1,000-sample campaign (<= 10 min), a 20 x 10
envelope (<= 5 min), 2 workers vs 1 (>= 1.8x). ``--full`` runs the full-size campaign and
envelope instead of projecting. The design is the committed ``firmware_c/generated/paper-dual``
``design.json``, its firmware generated fresh into a temporary folder (the committed firmware
may be stale against it; nothing in the repository is written).

Usage: ``python benchmarks/campaign_speed.py [--samples 6] [--grid 4x2] [--baseline-samples 2] [--full]``
"""
from __future__ import annotations

import argparse
import os
import shutil
import tempfile
import time
from pathlib import Path

from flutterquell.codegen.generate import main_codegen
from flutterquell.harness import cluster, envelope
from flutterquell.harness.campaign import runner as campaign, sample as campaign_sample, spec as campaign_spec

ROOT = Path(__file__).resolve().parents[1]
DUAL = ROOT / "firmware_c" / "generated" / "paper-dual"


def _copy(tmp: Path, name: str) -> Path:
    """A fresh design folder: paper-dual's design.json and its double firmware generated now."""
    dst = tmp / name
    if not (tmp / "_base" / "firmware").is_dir():
        (tmp / "_base").mkdir()
        shutil.copy(DUAL / "design.json", tmp / "_base" / "design.json")
        main_codegen(tmp / "_base", "double", None)
    shutil.copytree(tmp / "_base", dst)
    return dst


def per_sample(tmp: Path, k: int) -> dict:
    """Mean wall time (s) of samples 0..k-1 in this process, per engine (after a warm-up)."""
    for n, v in cluster.SINGLE_THREAD.items():
        os.environ.setdefault(n, v)
    p = cluster.payload(_copy(tmp, "inproc"))
    spec = campaign_spec.load(None).resolved()
    out = {}
    for eng in ("python", "c"):
        campaign_sample.run_sample(p, spec, 1, 0, loop_engine=eng)       # build, compile, cache
        t0 = time.perf_counter()
        for i in range(k):
            campaign_sample.run_sample(p, spec, 1, i, loop_engine=eng)
        out[eng] = (time.perf_counter() - t0) / k
    return out


def campaign_rate(tmp: Path, n: int, workers: int) -> tuple[float, float, float]:
    """(samples/s over the whole run incl. cluster start, samples/s once started, mean s/sample)."""
    d = _copy(tmp, f"c{workers}")
    t0 = time.perf_counter()
    s = campaign.run(d, n, seed=1, n_workers=workers, progress=False)
    wall = time.perf_counter() - t0
    per = s["wall_s"]["mean"]
    return n / wall, workers / per, per


def envelope_time(tmp: Path, nl: int, nt: int, workers: int = 2) -> float:
    d = _copy(tmp, f"e{nl}x{nt}")
    nom_lam = 400.0
    t0 = time.perf_counter()
    envelope.run(d, f"{0.5 * nom_lam}:{2 * nom_lam}:{nl}", f"0:30:{nt}", n_workers=workers, progress=False)
    return time.perf_counter() - t0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=6, help="samples per campaign measurement")
    ap.add_argument("--grid", default="4x2", help="envelope grid measured (lambda x T)")
    ap.add_argument("--baseline-samples", type=int, default=2, help="in-process samples per engine")
    ap.add_argument("--full", action="store_true", help="run 1,000 samples and 20 x 10 points")
    a = ap.parse_args()
    nl, nt = (int(x) for x in a.grid.split("x"))
    with tempfile.TemporaryDirectory() as t:
        tmp = Path(t)
        eng = per_sample(tmp, a.baseline_samples)
        n = 1000 if a.full else a.samples
        r1, r1_run, per1 = campaign_rate(tmp, a.samples, 1)
        r2, r2_run, per2 = campaign_rate(tmp, n, 2)
        if a.full:
            nl, nt = 20, 10
        te = envelope_time(tmp, nl, nt)
    pts = nl * nt
    proj_campaign = 1000 / r2_run
    proj_env = te / pts * 200
    print(f"paper-dual, default spec (active + passive firmware + passive R-L), {n} samples per run, "
          f"envelope {nl} x {nt}; load average at the end {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print()
    print("| measure | measured | ratio to baseline | projected | target |")
    print("|---|---|---|---|---|")
    print(f"| one sample in-process, numpy loop (baseline) | {eng['python']:.2f} s | 1.00 | - | - |")
    print(f"| one sample in-process, compiled loop | {eng['c']:.2f} s | {eng['python'] / eng['c']:.1f}x faster | "
          "- | - |")
    print(f"| campaign, 1 worker (baseline of 2 vs 1) | {r1:.3f} samples/s ({per1:.2f} s/sample) | 1.00 | "
          f"1,000 samples: {1000 / r1_run / 60:.1f} min | - |")
    print(f"| campaign, 2 workers | {r2:.3f} samples/s ({per2:.2f} s/sample) | {r2 / r1:.2f} "
          f"(started: {r2_run / r1_run:.2f}) | 1,000 samples: {proj_campaign / 60:.1f} min | <= 10 min; >= 1.8x |")
    print(f"| envelope {nl} x {nt}, 2 workers | {te:.1f} s ({te / pts:.2f} s/point) | - | "
          f"20 x 10: {proj_env / 60:.1f} min | <= 5 min |")
    print()
    print("ratio 'started' = samples/s from the per-sample wall times (cluster start-up excluded); the campaign "
          "and envelope rows run the compiled loop (harness/engine.py)")


if __name__ == "__main__":
    main()
