"""Campaign and envelope throughput of a paper case on this machine (Dask, local cluster).

Measures, in one process run:

* one sample's wall time in this process with each loop engine (``harness/engine.py``): the
  numpy loop (baseline) and the compiled loop (the default), same samples;
* samples per second of a Monte-Carlo campaign (default spec: all three scenarios, compiled
  loop) with one local worker and with two (the baseline is the one-worker run: 2 vs 1);
* the per-sample cost parts (perturbed plant by a rebuild and by the parametric model,
  firmware, scenarios' loop) and the one-off costs of a worker process;
* the wall time of a small envelope (lambda x T grid) with two workers (compiled loop);

and projects them to the issue's targets: 2 workers >= 1.7 samples/s (1,000 samples <= 10 min), a 20 x 10
envelope (<= 5 min), 2 workers vs 1 (>= 1.8x). ``--full`` runs the full-size campaign and
envelope instead of projecting. The campaign groups its samples (``harness.campaign.GROUP``
per Dask task, every scenario of a group in one batched closed loop), the envelope its points
(``harness.envelope.GROUP``). The design is the committed ``firmware_c/generated/<case>``
``design.json`` (``--case``, default paper-single), its firmware generated fresh into a temporary
folder (the committed firmware may be stale against it; nothing in the repository is written).
The in-process rows also split one sample's time into the perturbed plant (FE rebuild and
projection) and the scenarios, to show where a miss comes from.

Usage: ``python benchmarks/campaign_speed.py [--case paper-single] [--samples 16] [--grid 4x2]
[--baseline-samples 2] [--full]``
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
GEN = ROOT / "firmware_c" / "generated"
CASE = {"name": "paper-single"}
TARGET_RATE = 1.7


def _copy(tmp: Path, name: str) -> Path:
    """A fresh design folder: paper-dual's design.json and its double firmware generated now."""
    dst = tmp / name
    if not (tmp / "_base" / "firmware").is_dir():
        (tmp / "_base").mkdir()
        shutil.copy(GEN / CASE["name"] / "design.json", tmp / "_base" / "design.json")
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
    nominal, _ = cluster.materialise(p)
    t0 = time.perf_counter()
    for i in range(k):
        campaign_sample.plant_of(nominal, campaign_sample.draw(nominal, spec, 1, i))
    out["plant"] = (time.perf_counter() - t0) / k
    t0 = time.perf_counter()
    campaign_sample.run_samples(p, spec, 1, list(range(8)))
    out["batch8"] = (time.perf_counter() - t0) / 8
    return out


def breakdown(tmp: Path, k: int) -> dict:
    """Per-sample cost parts in this process (s, means over samples 0..k-1, compiled loop):
    the perturbed plant by a full rebuild (before, ``structure.plant = "rebuild"``) and by the
    parametric model (after), the scenarios' loop; and the one-off costs of a process (the
    nominal model and the firmware build, the parametric model)."""
    p = cluster.payload(_copy(tmp, "parts"))
    spec = campaign_spec.load(None).resolved()
    t0 = time.perf_counter()
    nominal, fw = cluster.materialise(p)
    out = {"materialise": time.perf_counter() - t0}
    t0 = time.perf_counter()
    campaign_sample.parametric_plant(nominal)
    out["parametric_build"] = time.perf_counter() - t0
    acc = {"rebuild": 0.0, "parametric": 0.0, "loop": 0.0}
    for i in range(k):
        par = campaign_sample.draw(nominal, spec, 1, i)
        for mode in ("rebuild", "parametric"):
            t0 = time.perf_counter()
            setup = campaign_sample.plant_of(nominal, par, mode)
            acc[mode] += time.perf_counter() - t0
        t0 = time.perf_counter()
        campaign_sample.run_scenarios(nominal, fw, setup, par, spec)
        acc["loop"] += time.perf_counter() - t0
    return {**out, **{n: v / k for n, v in acc.items()}}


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
    ap.add_argument("--case", default="paper-single", help="the committed design (firmware_c/generated/<case>)")
    ap.add_argument("--samples", type=int, default=16, help="samples per campaign measurement")
    ap.add_argument("--grid", default="4x2", help="envelope grid measured (lambda x T)")
    ap.add_argument("--baseline-samples", type=int, default=2, help="in-process samples per engine")
    ap.add_argument("--full", action="store_true", help="run 1,000 samples and 20 x 10 points")
    a = ap.parse_args()
    nl, nt = (int(x) for x in a.grid.split("x"))
    CASE["name"] = a.case
    with tempfile.TemporaryDirectory() as t:
        tmp = Path(t)
        parts = breakdown(tmp, a.baseline_samples)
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
    print(f"{a.case}, default spec (active + passive firmware + passive R-L), {n} samples per run, "
          f"envelope {nl} x {nt}; load average at the end {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print()
    print("| measure | measured | ratio to baseline | projected | target |")
    print("|---|---|---|---|---|")
    print(f"| one sample in-process, numpy loop (baseline) | {eng['python']:.2f} s | 1.00 | - | - |")
    print(f"| one sample in-process, compiled loop | {eng['c']:.2f} s | {eng['python'] / eng['c']:.1f}x faster | "
          "- | - |")
    print(f"| of which the perturbed plant (FE rebuild + projection) | {eng['plant']:.2f} s | "
          f"{eng['plant'] / eng['c']:.2f} of the sample | - | - |")
    print(f"| 8 samples in-process, batched (per sample) | {eng['batch8']:.2f} s | "
          f"{eng['c'] / eng['batch8']:.2f}x faster than one by one | - | - |")
    print(f"| campaign, 1 worker (baseline of 2 vs 1) | {r1:.3f} samples/s ({per1:.2f} s/sample) | 1.00 | "
          f"1,000 samples: {1000 / r1_run / 60:.1f} min | - |")
    print(f"| campaign, 2 workers | {r2:.3f} samples/s ({per2:.2f} s/sample) | {r2 / r1:.2f} "
          f"(started: {r2_run / r1_run:.2f}) | 1,000 samples: {proj_campaign / 60:.1f} min | "
          f">= {TARGET_RATE} samples/s ({'PASS' if r2_run >= TARGET_RATE else 'MISS'}); >= 1.8x |")
    print(f"| envelope {nl} x {nt}, 2 workers | {te:.1f} s ({te / pts:.2f} s/point) | - | "
          f"20 x 10: {proj_env / 60:.1f} min | <= 5 min |")
    print()
    print()
    print("Per-sample cost breakdown in this process (compiled loop; the firmware is built once per process, "
          "so a sample costs none):")
    print()
    before, after = parts["rebuild"] + parts["loop"], parts["parametric"] + parts["loop"]
    print("| part | before (rebuild) | after (parametric) | ratio |")
    print("|---|---|---|---|")
    print(f"| perturbed plant | {parts['rebuild']:.3f} s | {parts['parametric']:.3f} s | "
          f"{parts['rebuild'] / parts['parametric']:.0f}x |")
    print(f"| firmware | 0 (built once: {parts['materialise']:.1f} s with the nominal model) | 0 | - |")
    print(f"| scenarios loop | {parts['loop']:.3f} s | {parts['loop']:.3f} s | 1.00 |")
    print(f"| sample | {before:.3f} s | {after:.3f} s | {before / after:.2f}x |")
    print(f"| one-off per process: parametric model | - | {parts['parametric_build']:.1f} s | - |")
    print()
    print("ratio 'started' = samples/s from the per-sample wall times (cluster start-up excluded); the campaign "
          "and envelope rows run the compiled loop (harness/engine.py)")


if __name__ == "__main__":
    main()
