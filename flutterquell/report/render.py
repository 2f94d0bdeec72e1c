"""Rendering: the figures to PNG, the sections to one self-contained HTML page (Jinja2,
autoescaped) and that same page to PDF (WeasyPrint, print CSS of ``templates/report.css``).
"""
from __future__ import annotations

import io
import logging
import warnings
from dataclasses import dataclass, field
from importlib import resources

import jinja2
from markupsafe import Markup

from .content import Fig
from .inputs import ReportError, RunInputs

__all__ = ["PdfResult", "render_html", "render_pdf", "render_png"]

_TEMPLATES = resources.files(__package__) / "templates"


def render_png(fig: Fig) -> bytes:
    """The figure as PNG bytes (100 dpi, no software stamp: deterministic)."""
    b = io.BytesIO()
    fig.figure.savefig(b, format="png", dpi=100, metadata={"Software": None})
    return b.getvalue()


def _environment() -> jinja2.Environment:
    loader = jinja2.FunctionLoader(lambda name: (_TEMPLATES / name).read_text(encoding="utf-8"))
    return jinja2.Environment(loader=loader, autoescape=True, undefined=jinja2.StrictUndefined,
                              trim_blocks=False, lstrip_blocks=False, keep_trailing_newline=True)


def render_html(inp: RunInputs, sections: list) -> str:
    """The report page: ``templates/report.html.j2`` with ``templates/report.css`` inlined."""
    gen = inp.design.get("generator") or {}
    generator = f"{gen.get('name', 'flutterquell')} {gen.get('version', '')}".strip()
    # The style sheet is our own file, inlined verbatim (HTML escaping would break its quotes).
    css = Markup((_TEMPLATES / "report.css").read_text(encoding="utf-8"))
    return _environment().get_template("report.html.j2").render(
        case=inp.case_name, generator=generator, run_folder=inp.run_dir.name, css=css, sections=sections)


@dataclass
class PdfResult:
    """The PDF bytes, its page count, the pages of the summary (before the first section
    break), the page of each figure (1-based, in figure order) and the first page of each
    section (by section key)."""

    data: bytes
    pages: int
    summary_pages: int
    figure_pages: list
    section_pages: dict = field(default_factory=dict)


def _import_weasyprint():
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")          # e.g. a missing optional HarfBuzz subsetter
            import weasyprint
    except (ImportError, OSError) as e:              # OSError: pango / fontconfig not installed
        raise ReportError(f"the PDF needs WeasyPrint and its system libraries (pango): {e}") from None
    for name in ("weasyprint", "fontTools"):         # their progress chatter is not the user's business
        logging.getLogger(name).setLevel(logging.ERROR)
    return weasyprint


def _page_of(pages, anchor: str) -> int:
    return next((i for i, p in enumerate(pages, 1) if anchor in p.anchors), 0)


def render_pdf(html_text: str, figs: list, sections: list, title: str) -> PdfResult:
    """The HTML page printed to A4 PDF by WeasyPrint (``@media print`` rules apply)."""
    weasyprint = _import_weasyprint()
    doc = weasyprint.HTML(string=html_text, media_type="print").render()
    doc.metadata.title = title
    doc.metadata.generator = "flutterquell report (WeasyPrint)"
    pages = doc.pages
    starts = {s.key: _page_of(pages, s.key) for s in sections}
    after_summary = min((p for k, p in starts.items() if k != "summary" and p), default=len(pages) + 1)
    return PdfResult(doc.write_pdf(), len(pages), after_summary - 1, [_page_of(pages, f.anchor) for f in figs],
                     starts)
