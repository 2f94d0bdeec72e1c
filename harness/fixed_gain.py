"""The fixed-gain comparison of a gain-scheduled design: the single-point law it started from.

A design with ``[envelope] schedule = "scheduled"`` is designed in two steps
(:func:`design.designer.design_case`): the single-point active law at the case's operating
point -- exactly the law ``schedule = "none"`` deploys -- then the grid laws around it, with its
weights, sensors and period (:func:`design.schedule.design`). design.json keeps both: ``active``
is the single-point law, ``schedule`` the grid. So one scheduled run folder holds its own
comparison, and ``flutterquell envelope`` of it runs both laws at every grid point: mode
``active`` the folder's firmware (the scheduled law), mode ``fixed-gain`` the firmware of the
same design.json without its ``schedule`` block (the single-point law), generated here in the
folder firmware's numeric type and prefix (fixed point: from its ``signal_ranges.json``, which
the scheduled firmware's formats were chosen from and which include the single-point law's SIL
signals). It is rendered in memory and shipped to the workers like the folder's firmware;
nothing is written to the run folder. A fixed-gain design has no ``fixed-gain`` mode: its
``active`` already is that law.
"""
from __future__ import annotations

import copy
import hashlib
import json
from pathlib import Path

MODE = "fixed-gain"
"""The envelope mode of the single-point law of a scheduled design."""
SOURCE = ("design.json active: the single-point law the schedule was designed around (the law of "
          "[envelope] schedule = \"none\"), generated without the schedule block in the firmware's "
          "numeric type and prefix")


def single_point_design(design: dict) -> dict | None:
    """design.json without its ``schedule`` (the single-point law alone); None when the design is
    not scheduled (or has no active law)."""
    if design.get("schedule") is None or design.get("active") is None:
        return None
    d = copy.deepcopy(design)
    d.pop("schedule")
    return d


def payload(folder) -> dict | None:
    """{"firmware": {name: text}, "sha256", "numeric_type", "prefix", "source"} of the fixed-gain
    firmware of a scheduled run folder (:data:`SOURCE`), None for a fixed-gain design."""
    from flutterquell.codegen.generate import build_context
    from flutterquell.codegen.render import render_files
    from flutterquell.design import design_file
    folder = Path(folder)
    d = single_point_design(json.loads((folder / "design.json").read_text(encoding="utf-8")))
    if d is None:
        return None
    man = json.loads((folder / "firmware" / "manifest.json").read_text(encoding="utf-8"))
    numeric_type, prefix = man["numeric_type"], man["prefix"]
    ranges = None
    if numeric_type == "fixed":
        ranges = json.loads((folder / "firmware" / "signal_ranges.json").read_text(encoding="utf-8"))
    text = design_file.dumps(d)
    sha = hashlib.sha256(text.encode()).hexdigest()
    files = render_files(build_context(json.loads(text), sha, numeric_type, prefix, ranges))
    h = hashlib.sha256(text.encode())
    for n in sorted(files):
        h.update(n.encode() + b"\0" + files[n].encode())
    return {"firmware": files, "sha256": h.hexdigest(), "numeric_type": numeric_type, "prefix": prefix,
            "source": SOURCE}
