"""Monte-Carlo robustness campaign of a design folder's fixed firmware, on Dask.

``DIR/campaign/``:

* ``campaign.json``: the seed, the resolved spec, the design+firmware hash the samples
  belong to and the loop ``engine`` ("c" or "python") that ran them (a rerun with another
  seed, spec, firmware or engine is refused: use another folder);
* ``samples.jsonl``: one JSON object per finished sample, appended as it arrives (``id``,
  ``seed`` {campaign, spawn_key}, ``parameters``, ``metrics`` per scenario, ``verdicts``,
  ``passed``, ``score``, ``error``, ``wall_s``, ``worker``); only ``wall_s`` and ``worker`` differ
  between two runs of the same seed;
* ``summary.json``: ``samples``, ``errors`` (samples that could not be evaluated: their
  ``error`` is in samples.jsonl; ``error_ids``), ``evaluated``, ``failures``,
  ``failure_probability`` {estimate, ci95 [lo, hi] (Clopper-Pearson)} over the evaluated
  samples, ``worst`` (the highest scores, with ids), ``sensitivity`` (Spearman rank
  correlation of every drawn parameter with the score and with failure), ``schedule_status``
  (a gain-scheduled firmware: per status bit, the samples and failures with it set; null for a
  fixed-gain one), ``rules`` (per scenario and verdict rule, ``decay``, ``noise-floor``,
  ``residual``, ``growing``, ``divergent``: the samples it decided and the failures among them);
* ``replay-<id>/``: ``sample.json`` and ``histories.npz`` of ``--replay ID``.

Nothing lost, nothing twice: the client is the only writer; a sample is written once, when its
first result arrives; a rerun skips the ids already in the file (a line cut by a kill is
dropped and its sample recomputed); Dask reruns the tasks of a worker that dies.
"""
from __future__ import annotations

import io
import json
import os
import sys
from pathlib import Path

import numpy as np
from flutterquell.design import design_file

from .. import cluster, consistency
from . import sample as campaign_sample, spec as campaign_spec

DIRNAME = "campaign"
SAMPLES = "samples.jsonl"
SUMMARY = "summary.json"
META = "campaign.json"
N_WORST = 5


class CampaignError(ValueError):
    """Bad campaign input (exit 2)."""


def _dumps(row: dict) -> str:
    return json.dumps(design_file._plain(row), sort_keys=True, allow_nan=False)


def read_samples(path: Path) -> dict:
    """{id: row} of the complete lines of ``samples.jsonl``; a cut or broken line is dropped
    (the file is rewritten without it, so the next append starts on a fresh line)."""
    if not path.is_file():
        return {}
    rows, bad = {}, False
    text = path.read_text(encoding="utf-8")
    for line in text.splitlines(keepends=True):
        try:
            if not line.endswith("\n"):
                raise ValueError("cut line")
            r = json.loads(line)
            rows.setdefault(int(r["id"]), r)
        except (ValueError, KeyError, TypeError):
            bad = True
    if bad or len(rows) != text.count("\n"):
        tmp = path.with_suffix(".jsonl.tmp")
        tmp.write_text("".join(_dumps(rows[k]) + "\n" for k in sorted(rows)), encoding="utf-8")
        os.replace(tmp, path)
    return rows


def _check_meta(out: Path, meta: dict) -> None:
    p = out / META
    if p.is_file():
        old = json.loads(p.read_text(encoding="utf-8"))
        for k in ("seed", "spec", "design_sha256", "engine"):
            if k == "engine" and k not in old:      # a folder from before the engine was recorded
                continue
            if old.get(k) != meta[k]:
                raise CampaignError(f"{out}: the samples there were made with another {k.replace('_', ' ')} "
                                    f"({old.get(k)!r}); rerun with the same one or use another folder")
    else:
        out.mkdir(parents=True, exist_ok=True)
        p.write_text(design_file.dumps(meta), encoding="utf-8")


def run(folder, n: int, seed: int = 0, spec_path=None, scheduler=None, n_workers=None, progress=True,
        loop_engine: str = campaign_sample.engine.DEFAULT_ENGINE) -> dict:
    """Run (or resume) the campaign; returns the summary (also written to summary.json).
    ``loop_engine``: "c" the compiled loop (default), "python" the numpy loop (the reference)."""
    folder = Path(folder)
    if isinstance(n, bool) or int(n) != n or n < 1:
        raise CampaignError(f"--samples: must be a positive integer, got {n!r}")
    spec = campaign_spec.load(spec_path).resolved()
    if not (folder / "design.json").is_file():
        raise CampaignError(f"{folder}: no design.json (run flutterquell design CASE --out {folder})")
    consistency.check_run_folder(folder)                   # firmware / results of another design: exit 2
    p = cluster.payload(folder)
    spec = design_scenarios(json.loads(p["design"]), spec)
    out = folder / DIRNAME
    _check_meta(out, {"seed": int(seed), "spec": spec, "design_sha256": p["sha256"], "engine": loop_engine})
    path = out / SAMPLES
    rows = read_samples(path)
    todo = [i for i in range(int(n)) if i not in rows]
    if todo:
        _compute(p, spec, int(seed), todo, rows, path, scheduler, n_workers, progress, loop_engine)
    summary = summarise([rows[i] for i in range(int(n))], spec)
    design_file.write_folder(out, {SUMMARY: design_file.dumps(summary)})
    return summary


LAW_OF_SCENARIO = {"active": "active", "passive": "shunts", "passive-rl": "shunts"}
"""The design.json part a campaign scenario runs: the active law, or the shunts."""


def design_scenarios(design: dict, spec: dict) -> dict:
    """``spec`` with ``run.scenarios`` cut to the laws ``design`` has: an active-only design
    (``[shunt] enabled = false``) runs no passive scenario, a passive-only one no active scenario.
    Raises :class:`CampaignError` (naming ``run.scenarios``) when none is left."""
    want = list(spec["run"]["scenarios"])
    keep = [n for n in want if design.get(LAW_OF_SCENARIO[n])]
    if not keep:
        laws = [k for k in ("active", "shunts") if design.get(k)] or ["no law"]
        raise CampaignError(f"run.scenarios: {', '.join(want)} need a law the design does not have "
                            f"(it has: {', '.join(laws)})")
    return {**spec, "run": {**spec["run"], "scenarios": keep}}


GROUP = 8
"""Samples per Dask task: stepped together by the batched plant kernel (one tile of
harness/plant/csrc/fq_batch.h); a sample's row does not depend on its group."""


def groups(todo: list, n_workers: int | None, size: int = GROUP) -> list[list]:
    """The ids of ``todo`` in consecutive groups of at most ``size``, smaller when there are too
    few samples to give every worker (default 2) two groups (load balance at the end)."""
    w = max(int(n_workers or 2), 1)
    size = max(1, min(int(size), -(-len(todo) // (2 * w))))
    return [todo[i:i + size] for i in range(0, len(todo), size)]


def _compute(p, spec, seed, todo, rows, path, scheduler, n_workers, progress, loop_engine) -> None:
    from concurrent.futures import CancelledError

    from distributed import KilledWorker, as_completed
    with cluster.client(scheduler, n_workers) as c:
        pf = c.scatter(p, broadcast=True)
        tag = f"fq-samples-{p['sha256'][:12]}-{seed}"
        futs = [c.submit(campaign_sample.run_samples, pf, spec, seed, g, False, loop_engine,
                         key=f"{tag}-{g[0]}-{g[-1]}") for g in groups(todo, n_workers)]
        bar = None
        if progress:
            from tqdm import tqdm
            bar = tqdm(total=len(rows) + len(todo), initial=len(rows), desc="campaign", unit="sample",
                       file=sys.stderr)
        with open(path, "a", encoding="utf-8") as f:
            for fut in as_completed(futs):
                try:
                    got = fut.result()
                except (CancelledError, KilledWorker) as e:    # a worker process died (a crash in C)
                    raise CampaignError(f"a Dask worker died running samples of task {fut.key} "
                                        f"({type(e).__name__}); the {len(rows)} sample(s) written are "
                                        f"kept in {path}: run the command again to resume") from None
                fut.release()
                for row in got:
                    if row["id"] in rows:              # a late duplicate (never written twice)
                        continue
                    f.write(_dumps(row) + "\n")
                    rows[row["id"]] = row
                    if bar is not None:
                        bar.update(1)
                f.flush()
                os.fsync(f.fileno())
        if bar is not None:
            bar.close()


def flat_parameters(row: dict) -> dict:
    """The drawn parameters as scalars (lists split by index; None as NaN)."""
    out = {}
    for k, v in row["parameters"].items():
        if k == "noise_seed":
            continue
        if isinstance(v, list):
            out.update({f"{k}[{i}]": x for i, x in enumerate(v)})
        else:
            out[k] = np.nan if v is None else float(v)
    return out


def clopper_pearson(k: int, n: int, level: float = 0.95) -> tuple[float, float]:
    """Exact binomial confidence interval of a failure probability (k failures in n)."""
    from scipy.stats import beta
    a = (1 - level) / 2
    lo = 0.0 if k == 0 else float(beta.ppf(a, k, n - k + 1))
    hi = 1.0 if k == n else float(beta.ppf(1 - a, k + 1, n - k))
    return lo, hi


def unevaluated(row: dict) -> bool:
    """Whether a sample could not be evaluated (its plant or run raised: ``error`` set)."""
    return row.get("error") is not None


def summarise(rows: list[dict], spec: dict | None = None) -> dict:
    """summary.json from the rows of samples 0..N-1 (and the spec's pass criterion).

    ``samples`` counts every row; ``errors`` the unevaluated ones (``error_ids``), which are
    neither failures nor part of ``failure_probability``, the worst list, the sensitivity or
    the scores (a row of an older campaign with an error and a 1e9 score is read the same way).
    """
    n_all = len(rows)
    bad = [r["id"] for r in rows if unevaluated(r)]
    rows = [r for r in rows if not unevaluated(r)]
    out = _summarise_evaluated(rows, spec)
    return {"samples": n_all, "errors": len(bad), "error_ids": sorted(bad), **out,
            "schedule_status": schedule_status_counts(rows), "rules": rule_counts(rows)}


def rule_counts(rows: list[dict]) -> dict:
    """Per scenario and verdict rule (``metrics.<scenario>.rule``, :data:`sample.RULES`) the
    evaluated samples it decided and the failures among them (rows of a campaign stored before
    the rule was recorded: none)."""
    out: dict = {}
    for r in rows:
        for name, m in (r.get("metrics") or {}).items():
            if "rule" not in m:
                continue
            c = out.setdefault(name, {}).setdefault(m["rule"], {"samples": 0, "failures": 0})
            c["samples"] += 1
            c["failures"] += int(not m["passed"])
    return out


def schedule_status_counts(rows: list[dict]) -> dict | None:
    """Per scheduling status bit of a gain-scheduled firmware (``metrics.active.schedule_status_bits``,
    :mod:`harness.schedule_inputs`; "none": inside the grid, inputs valid) the evaluated samples
    that ended with it set and the failures among them; None for a fixed-gain firmware."""
    from ..schedule_inputs import STATUS_BITS
    act = [(r, (r.get("metrics") or {}).get("active") or {}) for r in rows]
    act = [(r, a) for r, a in act if "schedule_status_bits" in a]
    if not act:
        return None
    out = {}
    for name in ("none", *STATUS_BITS.values()):
        hit = [r for r, a in act
               if name in a["schedule_status_bits"] or (name == "none" and not a["schedule_status_bits"])]
        out[name] = {"samples": len(hit), "failures": sum(not r["passed"] for r in hit)}
    return out


def _summarise_evaluated(rows: list[dict], spec: dict | None) -> dict:
    """The failures, failure probability, worst samples, sensitivity and scores of evaluated rows."""
    from scipy.stats import spearmanr
    n = len(rows)
    k = sum(not r["passed"] for r in rows)
    lo, hi = clopper_pearson(k, n)
    order = sorted(rows, key=lambda r: (-r["score"], r["id"]))
    worst = [{"id": r["id"], "score": r["score"], "passed": r["passed"], "verdicts": r["verdicts"],
              "error": r.get("error"), "lambda": r["parameters"]["lambda"],
              "temperature": r["parameters"]["temperature"]} for r in order[:N_WORST]]
    flat = [flat_parameters(r) for r in rows]
    score = np.array([min(r["score"], 1e9) for r in rows])
    fail = np.array([0.0 if r["passed"] else 1.0 for r in rows])
    sens = {}
    for name in (flat[0] if flat else {}):
        x = np.array([f[name] for f in flat])
        ok = np.isfinite(x)
        entry = {}
        for label, y in (("score", score), ("failure", fail)):
            if ok.sum() < 3 or np.ptp(x[ok]) == 0 or np.ptp(y[ok]) == 0:
                entry[label] = None
            else:
                entry[label] = float(spearmanr(x[ok], y[ok]).statistic)
        sens[name] = entry
    walls = [r["wall_s"] for r in rows]
    run = (spec or {}).get("run", {})
    return {"evaluated": n, "failures": k, "pass_fraction": run.get("pass_fraction"),
            "scenarios": run.get("scenarios"),
            "failure_probability": {"estimate": k / n if n else None, "ci95": [lo, hi],
                                    "method": "Clopper-Pearson (exact binomial), 95 %"},
            "worst": worst, "sensitivity": sens,
            "sensitivity_method": "Spearman rank correlation with the score (worst controlled/uncontrolled "
                                  "oscillation ratio) and with failure (0/1); None when constant",
            "scores": [r["score"] for r in sorted(rows, key=lambda r: r["id"])],
            "wall_s": {"total": float(np.sum(walls)) if walls else 0.0,
                       "mean": float(np.mean(walls)) if walls else 0.0}}


def replay(folder, sample_id: int, seed: int | None = None, spec_path=None) -> dict:
    """Rerun one sample (on a one-worker local cluster) and write ``replay-<id>/sample.json`` and ``histories.npz``."""
    folder = Path(folder)
    out = folder / DIRNAME
    meta_p = out / META
    if meta_p.is_file():
        meta = json.loads(meta_p.read_text(encoding="utf-8"))
        seed = meta["seed"] if seed is None else seed
        spec = meta["spec"] if spec_path is None else campaign_spec.load(spec_path).resolved()
    else:
        seed = 0 if seed is None else seed
        spec = campaign_spec.load(spec_path).resolved()
    if sample_id < 0:
        raise CampaignError(f"--replay: a sample id is >= 0, got {sample_id}")
    consistency.check_run_folder(folder)
    p = cluster.payload(folder)
    spec = design_scenarios(json.loads(p["design"]), spec)
    with cluster.client(None, 1) as c:     # a worker like the campaign's: single-threaded BLAS, same round-off
        row, results = c.submit(campaign_sample.run_sample, p, spec, int(seed), int(sample_id), True,
                                pure=False).result()
    buf = io.BytesIO()
    arrays = {}
    for name, r in results.items():
        if r is not None:
            arrays.update({f"{name}_t": r.t, f"{name}_w_over_h": r.w_over_h, f"{name}_command": r.command})
    np.savez(buf, **arrays)
    stored = read_samples(out / SAMPLES).get(int(sample_id))
    if stored is not None:
        row["matches_stored"] = _same(stored, row)
    design_file.write_folder(out / f"replay-{int(sample_id)}", {"sample.json": design_file.dumps(row),
                                                                "histories.npz": buf.getvalue()})
    return row


def comparable(row: dict) -> dict:
    """A row without the fields that may differ between runs (``wall_s``, ``worker``)."""
    return {k: v for k, v in json.loads(_dumps(row)).items() if k not in ("wall_s", "worker", "matches_stored")}


def _same(a: dict, b: dict) -> bool:
    return comparable(a) == comparable(b)


def format_summary(s: dict) -> str:
    """The campaign summary as a few lines of text (samples, failures, failure probability with
    its interval, worst samples)."""
    fp = s["failure_probability"]
    est = "n/a" if fp["estimate"] is None else f"{fp['estimate']:.3g}"
    lines = [(f"{s['samples']} samples, {s['failures']} failed: failure probability "
              f"{est} (95 % CI {fp['ci95'][0]:.3g} .. {fp['ci95'][1]:.3g}, Clopper-Pearson)"),
             "worst: " + ", ".join(f"#{w['id']} (score {w['score']:.3g})" for w in s["worst"])]
    if s.get("errors"):
        ids = s.get("error_ids", [])
        lines.insert(1, f"{s['errors']} samples could not be evaluated (not counted as failures; ids "
                        f"{', '.join(map(str, ids[:10]))}{' ...' if len(ids) > 10 else ''}): see their "
                        f"'error' in {DIRNAME}/{SAMPLES}")
    for name, rules in (s.get("rules") or {}).items():
        lines.append(f"{name} verdicts by rule (samples, failed): " + ", ".join(
            f"{k} {v['samples']} ({v['failures']})" for k, v in sorted(rules.items())))
    if s.get("schedule_status"):
        lines.append("scheduling status (samples, failed): " + ", ".join(
            f"{k} {v['samples']} ({v['failures']})" for k, v in s["schedule_status"].items()))
    top = sorted(((abs(v["score"]), k, v["score"]) for k, v in s["sensitivity"].items() if v["score"] is not None),
                 reverse=True)[:5]
    if top:
        lines.append("most influential (rank correlation with the score): "
                     + ", ".join(f"{k} {r:+.2f}" for _, k, r in top))
    return "\n".join(lines)
