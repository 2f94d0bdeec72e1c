"""The run report: self-contained HTML, PDF page count, readable errors, no partial output.

The run folder is built once per session with the real commands (``analyze`` and ``design``
of paper-dual, about 10 s together); the report itself takes a few seconds.
"""
from __future__ import annotations

import base64
import io
import itertools
import re
import shutil
import subprocess
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("matplotlib")
try:
    import weasyprint  # noqa: F401
except (ImportError, OSError) as e:          # OSError: pango missing (.ci/run installs it)
    pytest.skip(f"WeasyPrint is not usable here: {e}", allow_module_level=True)

from flutterquell.cli import main  # noqa: E402
from flutterquell.report import ReportError, main_report, write_report  # noqa: E402

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
PAGE_OBJECT = re.compile(rb"/Type\s*/Page(?![A-Za-z])")
IMAGE_OBJECT = re.compile(rb"/Subtype\s*/Image")


@pytest.fixture(scope="session")
def run_dir(tmp_path_factory) -> Path:
    d = tmp_path_factory.mktemp("report") / "paper-dual"
    assert main(["analyze", "paper-dual", "--out", str(d)]) == 0
    assert main(["design", "paper-dual", "--out", str(d)]) == 0
    assert {"analysis.json", "design.json", "design_verification.npz"} <= {p.name for p in d.iterdir()}
    return d


@pytest.fixture(scope="session")
def report(run_dir):
    return write_report(run_dir)


class _Collector(HTMLParser):
    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.tags, self.imgs, self.links, self.text = [], [], [], []

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        self.tags.append(tag)
        if tag == "img":
            self.imgs.append(a)
        for k in ("href", "src"):
            if k in a and tag != "img":
                self.links.append(a[k])

    def handle_data(self, data):
        self.text.append(data)


def _parse(path: Path) -> _Collector:
    p = _Collector()
    p.feed(path.read_text(encoding="utf-8"))
    p.close()
    return p


def _not_one_colour(png: bytes) -> bool:
    import matplotlib.image as mpimg
    img = mpimg.imread(io.BytesIO(png), format="png")
    assert img.ndim == 3 and img.shape[0] > 50 and img.shape[1] > 50
    flat = img[..., :3].reshape(-1, 3)
    return bool(np.any(flat.max(axis=0) - flat.min(axis=0) > 0.1))


def _pdf_pages(data: bytes) -> int:
    """Page objects in a PDF, also inside compressed object streams (PDF 1.5, as WeasyPrint writes)."""
    import zlib
    found = len(PAGE_OBJECT.findall(data))
    for m in re.finditer(rb"/Type\s*/ObjStm.*?stream\r?\n", data, re.DOTALL):
        found += len(PAGE_OBJECT.findall(zlib.decompressobj().decompress(data[m.end():])))
    return found


def _files_in(folder: Path) -> set:
    return {p.name for p in folder.iterdir()}


def test_paths_and_no_leftovers(report, run_dir):
    html_path, pdf_path = report
    assert html_path == run_dir / "report" / "report.html"
    assert pdf_path == run_dir / "report" / "report.pdf"
    assert _files_in(run_dir / "report") == {"report.html", "report.pdf"}   # no temp files left


def test_figure_list(report):
    titles = report.figures
    assert len(titles) == 9, titles
    for want in ("mesh", "Mode shapes", "versus λ, full model", "versus λ, reduced model",
                 "versus L", "versus R", "at the optimal R", "Active control", "Passive control"):
        assert any(want in t for t in titles), (want, titles)


def test_html_parses_and_is_self_contained(report):
    html_path = report.html
    p = _parse(html_path)
    assert p.tags[:2] == ["html", "head"] and "style" in p.tags and "body" in p.tags
    assert "script" not in p.tags and "link" not in p.tags and "iframe" not in p.tags
    # links are in-page anchors only
    assert p.links and all(h.startswith("#") for h in p.links), p.links
    raw = html_path.read_text(encoding="utf-8")
    assert "http://" not in raw and "https://" not in raw and "url(" not in raw
    assert len(p.imgs) == len(report.figures)
    for a in p.imgs:
        src = a["src"]
        assert src.startswith("data:image/png;base64,")
        png = base64.b64decode(src.split(",", 1)[1], validate=True)
        assert png[:8] == PNG_SIGNATURE
        assert _not_one_colour(png), a.get("alt")


def test_html_tables_content(report):
    text = " ".join(_parse(report.html).text)
    for want in ("paper-dual", "The paper's numbers beside ours", "27.49", "4.93", "205",
                 "64.07", "19.07", "bare panel", "Shunts", "max |K|", "Slowest observer poles",
                 "Observer sensors", "w_response", "Firmware: not generated", "SIL: not run", "PIL: not run",
                 "Firmware per numeric type: not run"):
        assert want in text, want


def test_pdf_page_count(report):
    """The PDF is the HTML printed by WeasyPrint: the page count it reports is the file's, the
    summary comes first, each section starts a page and every figure is on a page, in order."""
    data = report.pdf.read_bytes()
    assert data.startswith(b"%PDF-") and data.rstrip().endswith(b"%%EOF")
    pages = _pdf_pages(data)
    assert pages == report.pdf_pages
    assert report.summary_pages >= 1
    fp = report.figure_pages
    assert len(fp) == len(report.figures)
    assert all(report.summary_pages < p <= pages for p in fp), fp      # no figure lost or in the summary
    assert fp == sorted(fp)
    # every section starts a new page (the print CSS), the summary on page 1
    starts = list(report.section_pages.values())
    assert len(starts) == 11 and starts[0] == 1 and report.summary_pages == starts[1] - 1
    assert all(a < b for a, b in itertools.pairwise(starts)), report.section_pages
    assert len(IMAGE_OBJECT.findall(data)) >= len(report.figures)


def test_report_is_deterministic(report, run_dir, tmp_path):
    """A second render of the same inputs gives the same bytes (no time stamp, no random id)."""
    d = tmp_path / run_dir.name                        # the folder's name is printed in the report
    shutil.copytree(run_dir, d, ignore=shutil.ignore_patterns("report"))
    again = write_report(d)
    assert again.html.read_bytes() == report.html.read_bytes()
    assert again.pdf.read_bytes() == report.pdf.read_bytes()


def test_html_from_the_template_with_its_css(report):
    """The page comes from templates/report.html.j2 with templates/report.css inlined verbatim
    (the CSS's quotes not HTML-escaped, which would silently drop the print rules)."""
    from importlib import resources
    css = (resources.files("flutterquell.report") / "templates" / "report.css").read_text(encoding="utf-8")
    raw = report.html.read_text(encoding="utf-8")
    assert css in raw
    assert "@page" in css and "break-before: page" in css and "break-inside: avoid" in css


def test_html_escapes_what_it_shows(run_dir, tmp_path):
    """Text from the inputs is escaped (the template is autoescaped): markup in the case's
    description and name shows as text, it adds no element."""
    import json
    d = tmp_path / "run"
    d.mkdir()
    shutil.copy(run_dir / "analysis.json", d / "analysis.json")
    design = json.loads((run_dir / "design.json").read_text(encoding="utf-8"))
    design["case"]["name"] = "<b>bold</b>"
    design["case"]["toml"] = 'description = "<script>alert(1)</script> & <i>x</i>"\n'
    (d / "design.json").write_text(json.dumps(design), encoding="utf-8")
    r = write_report(d)
    p = _parse(r.html)
    assert "script" not in p.tags and "b" not in p.tags and "i" not in p.tags
    text = " ".join(p.text)
    assert "<script>alert(1)</script> & <i>x</i>" in text and "<b>bold</b>" in text


def test_pdf_first_page_not_blank(report, tmp_path):
    exe = shutil.which("pdftoppm")
    if exe is None:
        pytest.skip("pdftoppm (poppler-utils) not installed")
    subprocess.run([exe, "-png", "-r", "40", "-f", "1", "-l", "1", str(report.pdf), str(tmp_path / "p")],
                   check=True, capture_output=True, timeout=60)
    pngs = sorted(tmp_path.glob("p*.png"))
    assert len(pngs) == 1
    png = pngs[0].read_bytes()
    assert png[:8] == PNG_SIGNATURE and _not_one_colour(png)


@pytest.mark.parametrize("missing", ["design.json", "analysis.json"])
def test_missing_required_input_names_it(run_dir, tmp_path, missing, capsys):
    d = tmp_path / "run"
    d.mkdir()
    for name in ("design.json", "analysis.json"):
        if name != missing:
            shutil.copy(run_dir / name, d / name)
    with pytest.raises(ReportError, match=re.escape(missing)):
        write_report(d)
    assert not (d / "report").exists()
    assert main_report(d) == 2
    err = capsys.readouterr().err
    assert err.startswith("error:") and missing in err and "Traceback" not in err
    assert not (d / "report").exists()


def test_unreadable_required_input(run_dir, tmp_path):
    d = tmp_path / "run"
    d.mkdir()
    shutil.copy(run_dir / "analysis.json", d / "analysis.json")
    (d / "design.json").write_text("{ not json", encoding="utf-8")
    with pytest.raises(ReportError, match="design.json"):
        write_report(d)
    assert not (d / "report").exists()


def test_failure_while_writing_leaves_no_partial_report(run_dir, tmp_path, monkeypatch):
    """A failure after rendering (here: the PDF's temp write) removes the temp files and the
    new report folder; an existing report folder keeps its old files untouched."""
    from flutterquell.report import write as rep
    from flutterquell.report.render import PdfResult

    d = tmp_path / "run"
    d.mkdir()
    for name in ("design.json", "analysis.json"):          # no npz: fewer figures, faster
        shutil.copy(run_dir / name, d / name)
    # rendering is covered above: stub it here, this test is about the write stage
    monkeypatch.setattr(rep, "render_png", lambda fig: PNG_SIGNATURE)
    monkeypatch.setattr(rep, "render_pdf", lambda html, figs, sections, title: PdfResult(b"%PDF-1.4 stub", 1, 1, []))
    real = rep._atomic_write

    def failing(folder, name, data):
        if name == "report.pdf":
            raise OSError(28, "No space left on device", str(folder / name))
        return real(folder, name, data)

    monkeypatch.setattr(rep, "_atomic_write", failing)
    with pytest.raises(OSError):
        write_report(d)
    assert not (d / "report").exists()

    (d / "report").mkdir()
    (d / "report" / "report.html").write_text("old", encoding="utf-8")
    with pytest.raises(OSError):
        write_report(d)
    assert _files_in(d / "report") == {"report.html"}
    assert (d / "report" / "report.html").read_text(encoding="utf-8") == "old"


def test_optional_sections_and_main_report(run_dir, tmp_path, capsys):
    """SIL verdicts with histories, firmware listing with footprint, PIL folder."""
    import json

    d = tmp_path / "run"
    d.mkdir()
    for name in ("design.json", "analysis.json"):
        shutil.copy(run_dir / name, d / name)
    (d / "sil").mkdir()
    scen = [{"name": "nominal", "mode": "active", "uncontrolled_peak_w_over_h": 0.3,
             "controlled_peak_w_over_h": 0.001, "reduction_percent": 99.7, "max_command_ratio": 0.9,
             "passed": True, "criterion": "reduction >= 90 %"},
            {"name": "hot", "mode": "passive", "uncontrolled_peak_w_over_h": 0.3,
             "controlled_peak_w_over_h": 0.2, "reduction_percent": 33.3, "max_command_ratio": 0.4,
             "passed": False, "criterion": "reduction >= 50 %"}]
    (d / "sil" / "results.json").write_text(json.dumps({"scenarios": scen}), encoding="utf-8")
    t = np.linspace(0.0, 0.5, 500)
    np.savez(d / "sil" / "histories.npz", nominal_t=t, nominal_w_over_h=0.3 * np.sin(900 * t) * np.exp(-5 * t),
             nominal_command=np.c_[np.sin(900 * t), np.cos(900 * t)])
    fw = d / "firmware"
    (fw / "src").mkdir(parents=True)
    (fw / "src" / "controller.c").write_text("int x;\n" * 10)
    (fw / "footprint.json").write_text(json.dumps({"flash_bytes": 12345, "ram_bytes": 678}))
    (d / "pil").mkdir()
    (d / "pil" / "log.txt").write_text("ok\n")

    assert main_report(d) == 0
    out = capsys.readouterr().out
    assert str(d / "report" / "report.html") in out and str(d / "report" / "report.pdf") in out
    p = _parse(d / "report" / "report.html")
    text = " ".join(p.text)
    for want in ("1 of 2 passed", "PASS", "FAIL", "nominal", "src/controller.c", "flash_bytes", "12345",
                 "log.txt", "No pil/results.json"):
        assert want in text, want
    assert "SIL: not run" not in text and "Firmware: not generated" not in text
    # mesh, modes, 2 x lambda, 3 x shunt, one SIL history (no verification npz here)
    assert len(p.imgs) == 8
    pages = _pdf_pages((d / "report" / "report.pdf").read_bytes())
    assert pages >= 1 + 8


def test_peak_change_is_signed_once():
    """Issue 19 defect 6: a growing oscillation read "−-176 %"; one sign, a real minus."""
    from flutterquell.report.content import change_percent
    assert change_percent(92.7) == "−92.7 %"
    assert change_percent(-176.0) == "+176 %"
    assert change_percent(0.0) == "0 %"
    assert change_percent(float("nan")) == "–"
