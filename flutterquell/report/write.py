"""Writing the report: read the run folder, build the sections, render, then move both files
(and ``inputs.json``, the record of the inputs read, :mod:`.freshness`) into
``run_dir/report/`` atomically (no partial file, no new empty folder on failure).
"""
from __future__ import annotations

import os
import sys
import tempfile
from pathlib import Path

from .freshness import RECORD, record_bytes
from .inputs import ReportError, load
from .render import render_html, render_pdf, render_png
from .sections import build_sections

__all__ = ["ReportFiles", "main_report", "write_report"]


class ReportFiles(tuple):
    """``(html_path, pdf_path)``; also carries ``figures`` (titles, in order), ``pdf_pages``,
    ``summary_pages`` (the PDF pages of the Summary, before the first section break),
    ``figure_pages`` (the PDF page of each figure, 1-based) and ``section_pages`` (the first
    PDF page of each section, by section key)."""

    def __new__(cls, html_path: Path, pdf_path: Path, figures=(), pdf_pages: int = 0,
                summary_pages: int = 0, figure_pages=(), section_pages=None):
        self = super().__new__(cls, (Path(html_path), Path(pdf_path)))
        self.figures = list(figures)
        self.pdf_pages = int(pdf_pages)
        self.summary_pages = int(summary_pages)
        self.figure_pages = list(figure_pages)
        self.section_pages = dict(section_pages or {})
        return self

    @property
    def html(self) -> Path:
        """The HTML report's path."""
        return self[0]

    @property
    def pdf(self) -> Path:
        """The PDF report's path."""
        return self[1]


def _umask() -> int:
    old = os.umask(0o022)
    os.umask(old)
    return old


def _atomic_write(folder: Path, name: str, data: bytes) -> str:
    """Write ``data`` to a synced temporary file in ``folder``; return its path."""
    fd, tmp = tempfile.mkstemp(prefix=f".{name}.", suffix=".tmp", dir=folder)
    try:
        os.chmod(tmp, 0o666 & ~_umask())
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
    except BaseException:
        _unlink(tmp)
        raise
    return tmp


def _unlink(path) -> None:
    try:
        os.unlink(path)
    except OSError:
        pass


def _install(out: Path, files: dict) -> None:
    """Move ``{name: bytes}`` into ``out`` (created if needed; removed again on failure if new)."""
    created = not out.exists()
    out.mkdir(parents=False, exist_ok=True)
    tmps: dict = {}
    try:
        for name, data in files.items():
            tmps[name] = _atomic_write(out, name, data)
        for name, tmp in tmps.items():
            os.replace(tmp, out / name)
        tmps = {}
    except BaseException:
        for tmp in tmps.values():
            _unlink(tmp)
        if created:
            try:
                out.rmdir()               # only if still empty
            except OSError:
                pass
        raise


def write_report(run_dir, time: str | None = None) -> ReportFiles:
    """Write ``run_dir/report/report.html`` and ``report.pdf``; return ``(html_path, pdf_path)``.

    The result is a :class:`ReportFiles` (a 2-tuple with ``.figures``, ``.pdf_pages``,
    ``.summary_pages`` and ``.figure_pages``). Raises :class:`ReportError` naming the file when
    ``design.json`` or ``analysis.json`` is missing or unreadable (or an optional input is
    present but broken), or when matplotlib or WeasyPrint is missing. ``time`` ("s" or "tau")
    is the time axis of the histories (default: the case's ``[report] time``, else seconds).
    """
    run_dir = Path(run_dir)
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        raise ReportError("the report needs matplotlib: pip install matplotlib") from None
    record = record_bytes(run_dir)          # the inputs as read (report/inputs.json, :mod:`.freshness`)
    inp = load(run_dir, time)
    sections, figs = build_sections(inp)
    for f in figs:
        f.png = render_png(f)
    html_text = render_html(inp, sections)
    pdf = render_pdf(html_text, figs, sections, f"flutterquell report: {inp.case_name}")
    out = run_dir / "report"
    _install(out, {"report.html": html_text.encode("utf-8"), "report.pdf": pdf.data, RECORD: record})
    return ReportFiles(out / "report.html", out / "report.pdf", [f.title for f in figs], pdf.pages,
                       pdf.summary_pages, pdf.figure_pages, pdf.section_pages)


def main_report(run_dir, time: str | None = None) -> int:
    """CLI entry: write the report, print where it is; ``error: ...`` and 2 on a ReportError."""
    try:
        r = write_report(run_dir, time)
    except ReportError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"error: {e.filename or run_dir}: {e.strerror}", file=sys.stderr)
        return 2
    print(f"report written to {r.html}")
    print(f"  pdf: {r.pdf} ({r.pdf_pages} pages, {len(r.figures)} figures)")
    return 0


def refresh(run_dir, out=print) -> bool:
    """Rewrite the report of ``run_dir`` if it exists (a command that wrote new results calls
    this); return whether it did. A missing report is not created: ``flutterquell report DIR``
    does that. A report that fails is reported on ``out`` and left as it was (the results the
    command wrote stand)."""
    d = Path(run_dir)
    if not (d / "report" / "report.html").is_file():
        return False
    try:
        r = write_report(d)
    except (ReportError, OSError) as e:
        out(f"warning: report not refreshed: {e}")
        return False
    out(f"report refreshed: {r.html}")
    return True
