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

``--parts``: instead, the cost of one campaign task (``--group`` samples, in this process, CPU s
per sample) split into its parts (draws, perturbed plants, each scenario's batched C loop, the
shunt scenarios' shared pre phase, the firmware calls, the Python rest), with the pre phase per
scenario (the baseline, ``$FLUTTERQUELL_SHARE_PRE_PHASE=0``) and shared (the default); then a
``--samples`` campaign on 2 workers of each, their rates and whether their rows are identical.

Usage: ``python benchmarks/campaign_speed.py [--case paper-single] [--samples 16] [--grid 4x2]
[--baseline-samples 2] [--full] [--parts [--group 8]]``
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


def group_parts(tmp: Path, ids: list, share: bool) -> dict:
    """CPU s per sample of one campaign task (``run_samples`` of ``ids``, in this process, pinned)
    by part: the draws, the perturbed plants (parametric), each scenario's batched C loop
    (the shunt scenarios' shared pre phase apart when ``share``), the firmware calls inside
    them, and the rest (Python: configs, metrics, verdicts). ``share``: the pre phase run once
    for "passive" and "passive-rl" (the default) or per scenario (the baseline)."""
    from flutterquell.harness import engine
    from flutterquell.harness.plant import cloop
    p = cluster.payload(_copy(tmp, f"parts-{int(share)}"))
    spec = campaign_spec.load(None).resolved()
    nominal, fw = cluster.materialise(p)
    campaign_sample.parametric_plant(nominal)
    campaign_sample.run_samples(p, spec, 1, [ids[0]])                  # compile and cache
    k, out = len(ids), {}
    clock = time.process_time
    with cluster.single_thread():
        t0 = clock()
        ps = [campaign_sample.draw(nominal, spec, 1, i) for i in ids]
        out["draw"] = clock() - t0
        t0 = clock()
        setups = [campaign_sample.plant_of(nominal, q) for q in ps]
        out["plant (parametric)"] = clock() - t0
        runs = [campaign_sample._runs(nominal, st, q, spec) for st, q in zip(setups, ps)]
        shared: dict | None = {} if share else None
        law = 0.0
        pre_run = cloop.run_pre_phase
        pre_t = [0.0]

        def timed_pre(*a, **kw):
            t = clock()
            r = pre_run(*a, **kw)
            pre_t[0] += clock() - t
            return r
        cloop.run_pre_phase = timed_pre
        try:
            for name in spec["run"]["scenarios"]:
                mode = runs[0][name][0]
                t0 = clock()
                got = engine.run_outcomes(mode, [r[name][1] for r in runs], firmware=fw, sensors=nominal.sensors,
                                          shared=shared)
                out[f"{name} C loop"] = clock() - t0
                law += sum(r.firmware_time_s for _, r in got if r is not None)
        finally:
            cloop.run_pre_phase = pre_run
        if share:
            out["passive C loop"] -= pre_t[0]
            out["shunt pre phase (shared)"] = pre_t[0]
        out["of the loops: firmware calls (wall)"] = law
        os.environ[campaign_sample.SHARE_PRE_PHASE_ENV] = "1" if share else "0"
        t0 = clock()
        campaign_sample.run_samples(p, spec, 1, ids)
        total = clock() - t0
        os.environ.pop(campaign_sample.SHARE_PRE_PHASE_ENV)
    parts = sum(v for n, v in out.items() if not n.startswith("of the loops"))
    out["rest (Python, metrics, verdicts)"] = max(total - parts, 0.0)
    out["task (run_samples)"] = total
    return {n: v / k for n, v in out.items()}


def campaign_rate(tmp: Path, n: int, workers: int, share: bool = True) -> tuple[float, float, float, dict]:
    """(samples/s over the whole run incl. cluster start, samples/s once started, mean s/sample,
    {id: the row without wall time and worker});
    ``share``: the shunt scenarios' pre phase shared (default) or per scenario (the baseline; the
    workers inherit the environment)."""
    d = _copy(tmp, f"c{workers}-{int(share)}")
    os.environ[campaign_sample.SHARE_PRE_PHASE_ENV] = "1" if share else "0"
    try:
        t0 = time.perf_counter()
        s = campaign.run(d, n, seed=1, n_workers=workers, progress=False)
        wall = time.perf_counter() - t0
    finally:
        os.environ.pop(campaign_sample.SHARE_PRE_PHASE_ENV)
    per = s["wall_s"]["mean"]
    rows = campaign.read_samples(d / campaign.DIRNAME / campaign.SAMPLES)
    return n / wall, workers / per, per, {i: campaign.comparable(r) for i, r in rows.items()}


def parts_main(a) -> None:
    """``--parts``: the per-part table of one task (baseline vs shared pre phase) and the
    2-worker campaign rate of both, with the rows compared."""
    for n, v in cluster.SINGLE_THREAD.items():
        os.environ.setdefault(n, v)
    ids = list(range(a.group))
    with tempfile.TemporaryDirectory() as t:
        tmp = Path(t)
        base, new = group_parts(tmp, ids, False), group_parts(tmp, ids, True)
        r_b, run_b, per_b, rows_b = campaign_rate(tmp, a.samples, 2, share=False)
        r_n, run_n, per_n, rows_n = campaign_rate(tmp, a.samples, 2, share=True)
    same = rows_b == rows_n
    print(f"{a.case}, default spec, one task of {a.group} samples in this process (CPU s per sample, pinned); "
          f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores")
    print()
    print("| part | baseline (pre phase per scenario) | shared pre phase | ratio |")
    print("|---|---|---|---|")
    for name in dict.fromkeys([*base, *new]):
        b, n = base.get(name), new.get(name)
        ratio = f"{b / n:.2f}" if b and n else "-"
        print(f"| {name} | {'-' if b is None else f'{b:.3f} s'} | {'-' if n is None else f'{n:.3f} s'} | {ratio} |")
    print()
    print(f"| campaign, 2 workers, {a.samples} samples | samples/s (whole run) | samples/s (started) | "
          "s/sample in a worker | target |")
    print("|---|---|---|---|---|")
    for label, r, run, per in (("baseline", r_b, run_b, per_b), ("shared pre phase", r_n, run_n, per_n)):
        print(f"| {label} | {r:.3f} | {run:.3f} | {per:.2f} | >= {TARGET_RATE} "
              f"({'PASS' if run >= TARGET_RATE else 'MISS'}) |")
    print(f"| ratio | {r_n / r_b:.2f} | {run_n / run_b:.2f} | {per_b / per_n:.2f} | - |")
    print()
    print(f"rows (parameters, metrics, verdicts, scores) of the two campaigns identical: {same}")
    print(f"cluster start-up, Dask and load imbalance: {1.0 - r_n / run_n:.2f} of the whole run (shared), "
          f"{1.0 - r_b / run_b:.2f} (baseline)")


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
    ap.add_argument("--parts", action="store_true",
                    help="only the per-part table of one task and the 2-worker rate, baseline vs shared pre phase")
    ap.add_argument("--group", type=int, default=8, help="samples of the task measured by --parts")
    a = ap.parse_args()
    nl, nt = (int(x) for x in a.grid.split("x"))
    CASE["name"] = a.case
    if a.parts:
        parts_main(a)
        return
    with tempfile.TemporaryDirectory() as t:
        tmp = Path(t)
        parts = breakdown(tmp, a.baseline_samples)
        eng = per_sample(tmp, a.baseline_samples)
        n = 1000 if a.full else a.samples
        r1, r1_run, per1, _ = campaign_rate(tmp, a.samples, 1)
        r2, r2_run, per2, _ = campaign_rate(tmp, n, 2)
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
