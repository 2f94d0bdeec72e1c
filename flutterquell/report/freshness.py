"""Is the report up to date with its run folder? ``report/inputs.json`` and :func:`stale`.

Writing the report records, in ``report/inputs.json``, the SHA-256 and size of every input it
can read (:data:`WATCHED`; absent ones as null). :func:`stale` compares that record with the
folder now: an input written, changed or removed since the report makes it stale, and says
which. The comparison is by content, not by modification time (a copied folder keeps its
verdict; a rerun that writes the same bytes is not a change).

``flutterquell envelope`` and ``flutterquell campaign`` rewrite a report that exists after
writing their results (:func:`flutterquell.report.write.refresh`); ``flutterquell report DIR --check`` prints the stale
inputs and exits 1 when there are any.
"""
from __future__ import annotations

import hashlib
import json
from pathlib import Path

RECORD = "inputs.json"
SCHEMA = "flutterquell.report_inputs/1"
WATCHED = ("design.json", "analysis.json", "design_verification.npz", "sil/results.json", "sil/histories.npz",
           "pil/results.json", "firmware_eval.json", "envelope/envelope.json", "campaign/summary.json",
           "campaign/campaign.json", "trend.json")
"""Every input the report reads (relative to the run folder)."""


def _digest(p: Path) -> dict | None:
    if not p.is_file():
        return None
    h = hashlib.sha256()
    with p.open("rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return {"sha256": h.hexdigest(), "bytes": p.stat().st_size}


def snapshot(run_dir) -> dict:
    """{name: {sha256, bytes} or None} of every :data:`WATCHED` input of ``run_dir``."""
    d = Path(run_dir)
    return {name: _digest(d / name) for name in WATCHED}


def record_bytes(run_dir) -> bytes:
    """The ``report/inputs.json`` written beside the report."""
    return (json.dumps({"schema": SCHEMA, "inputs": snapshot(run_dir)}, indent=1, sort_keys=True) + "\n").encode()


def stale(run_dir) -> list | None:
    """[(input, "written" | "changed" | "removed")] since the report was written; None when
    there is no report (or it has no record of its inputs: written before this check)."""
    d = Path(run_dir)
    rp = d / "report" / RECORD
    if not (d / "report" / "report.html").is_file() or not rp.is_file():
        return None
    try:
        then = json.loads(rp.read_text(encoding="utf-8"))["inputs"]
    except (OSError, ValueError, KeyError, TypeError):
        return None
    out = []
    for name, now in snapshot(d).items():
        was = then.get(name)
        if was == now:
            continue
        out.append((name, "written" if was is None else "removed" if now is None else "changed"))
    return out


def describe(items: list) -> str:
    """One line naming the stale inputs."""
    return ", ".join(f"{n} ({why} since)" for n, why in items)
