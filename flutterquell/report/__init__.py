"""The run report: one self-contained HTML page and one PDF from a run folder.

``write_report(run_dir)`` reads what the other commands left in ``run_dir`` and writes

* ``run_dir/report/report.html``: a single file from the Jinja2 template
  ``templates/report.html.j2`` (autoescaped), the CSS of ``templates/report.css`` inlined,
  every figure embedded as a base64 PNG, no external links or scripts;
* ``run_dir/report/report.pdf``: the same page printed to A4 by WeasyPrint (the print rules
  of the CSS: a page per section, figures and table rows not split).

The report only *reads* results (JSON and NPZ; nothing is recomputed). Required inputs are
``design.json`` and ``analysis.json``; a missing or unreadable one raises
:class:`ReportError` naming the file. Optional inputs (``design_verification.npz``,
``sil/``, ``firmware/``, ``pil/``, ``firmware_eval.json``) add their sections, or a short
"not run" note. The package: :mod:`.content` (blocks, formatting), :mod:`.inputs` (the run
folder), :mod:`.figures`, :mod:`.sections` (one module per section), :mod:`.render`
(HTML, PDF) and :mod:`.write` (files). The paper's numbers come from
:mod:`flutterquell.design.paper`.
"""
from __future__ import annotations

from .inputs import ReportError
from .sections.paper import PAPER_VALUES
from .write import ReportFiles, main_report, write_report

__all__ = ["PAPER_VALUES", "ReportError", "ReportFiles", "main_report", "write_report"]
