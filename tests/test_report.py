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
def run_dir(tmp_path_factory, paper_dual_run) -> Path:
    """A copy of the session's paper-dual run folder (``flutterquell analyze`` and ``design``:
    tests/conftest.py), this module's to write its report into."""
    d = tmp_path_factory.mktemp("report") / "paper-dual"
    shutil.copytree(paper_dual_run, d)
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
    # no temp files left; inputs.json: the sha256 of what the report read (report --check)
    assert _files_in(run_dir / "report") == {"report.html", "report.pdf", "inputs.json"}


def test_figure_list(report):
    titles = report.figures
    # 9 of the design + the paper side by side (Fig. 8 limit cycle, LQR sweep, GA layout, this run's
    # active against passive); no trend.json, envelope or campaign in this folder, and no GA
    # convergence: paper-dual's layout is a committed GA result, so this design ran no search
    assert len(titles) == 13, titles
    for want in ("mesh", "Mode shapes", "versus λ, full model", "versus λ, reduced model",
                 "versus L", "versus R", "at the optimal R", "Active control", "Passive control",
                 "Limit cycle at short circuit", "LQR weight sweep", "GA patch layout",
                 "Active against passive at a glance"):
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
    assert len(starts) == 13 and starts[0] == 1 and report.summary_pages == starts[1] - 1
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
    # mesh, modes, 2 x lambda, 3 x shunt, one SIL history (no verification npz here), and the paper side by
    # side without Fig. 8 (no uncontrolled history): LQR sweep, GA layout (committed: no convergence),
    # this run's active against passive (no trend.json here: no trend)
    assert len(p.imgs) == 11
    pages = _pdf_pages((d / "report" / "report.pdf").read_bytes())
    assert pages >= 1 + 11


def test_peak_change_is_signed_once():
    """Issue 19 defect 6: a growing oscillation read "−-176 %"; one sign, a real minus."""
    from flutterquell.report.content import change_percent
    assert change_percent(92.7) == "−92.7 %"
    assert change_percent(-176.0) == "+176 %"
    assert change_percent(0.0) == "0 %"
    assert change_percent(float("nan")) == "–"


# --- this round's sections: envelope, the paper side by side, shunt tolerance, SIL, target, time ----------

def _copy_run(run_dir: Path, d: Path, names=("design.json", "analysis.json")) -> Path:
    d.mkdir(parents=True)
    for n in names:
        shutil.copy(run_dir / n, d / n)
    return d


def _blocks(d: Path, time=None):
    from flutterquell.report.inputs import load
    from flutterquell.report.sections import build_sections
    sections, figs = build_sections(load(d, time))
    return {s.key: s for s in sections}, figs


def _tables(section) -> dict:
    from flutterquell.report.content import Table
    return {b.title: b for b in section.blocks if isinstance(b, Table)}


def _notes(section) -> str:
    from flutterquell.report.content import Para
    return " | ".join(b.text for b in section.blocks if isinstance(b, Para))


def _envelope_json() -> dict:
    """A 3 x 2 grid: decay below lambda = 300, a limit cycle above (uncontrolled); active decays everywhere."""
    lam, T = [200.0, 400.0, 600.0], [0.0, 10.0]
    pts = []
    for t in T:
        for a in lam:
            for mode, st in (("uncontrolled", "decay" if a < 300 else "lco"), ("active", "decay"),
                             ("passive", "decay" if a < 500 else "divergent")):
                pts.append({"lambda": a, "temperature": t, "mode": mode, "state": st, "amplitude_w_over_h": 0.1,
                            "max_command_ratio": 0.5, "settling_cycles": 10})
    return {"lambda": lam, "temperature": T, "distribution": "sine", "points": pts,
            "design": {"lambda": 400.0, "temperature": 0.0},
            "linear": {"lambda_cr_open": [300.0, 280.0], "lambda_cr_active": [550.0, 530.0],
                       "lambda_cr_passive": [500.0, None]},
            "margins": {"lambda_design": 400.0, "lambda_margin_active": 1.375, "phase_margin_deg": 29.5,
                        "delay_margin_samples": 3, "note": "simultaneous on every patch"}}


def _campaign_json() -> dict:
    return {"samples": 20, "failures": 1, "pass_fraction": 0.05, "scenarios": ["active", "passive"],
            "failure_probability": {"estimate": 0.05, "ci95": [0.00127, 0.249], "method": "Clopper-Pearson"},
            "scores": [1e-6] * 15 + [1e-3] * 4 + [0.5], "worst": [{"id": 7, "score": 0.5}],
            "sensitivity": {"lambda": {"score": 0.61, "failure": 0.3}, "R_scale[0]": {"score": -0.2, "failure": 0}}}


def test_envelope_section_not_run_notes(run_dir, tmp_path):
    d = _copy_run(run_dir, tmp_path / "run")
    secs, _ = _blocks(d)
    notes = _notes(secs["envelope"])
    assert "Envelope: not run" in notes and "Robustness campaign: not run" in notes
    assert not secs["envelope"].figures()


def test_envelope_section_shows_maps_margins_and_campaign(run_dir, tmp_path):
    import json
    d = _copy_run(run_dir, tmp_path / "run")
    (d / "envelope").mkdir()
    (d / "envelope" / "envelope.json").write_text(json.dumps(_envelope_json()))
    (d / "campaign").mkdir()
    (d / "campaign" / "summary.json").write_text(json.dumps(_campaign_json()))
    secs, _ = _blocks(d)
    env = secs["envelope"]
    assert [f.title for f in env.figures()] == ["Flight envelope: λ × temperature maps",
                                                "Campaign: distribution of the sample scores"]
    tabs = _tables(env)
    margins = dict(tuple(r) for r in tabs["Margins at the design point"].rows)
    assert margins["λ margin, active (λcr,active / λ)"] == "1.375" and margins["delay margin (samples)"] == "3"
    lin = tabs["Linear flutter boundaries per temperature"]
    assert lin.rows == [["0", "300", "550", "500"], ["10", "280", "530", "–"]]
    counts = {r[0]: r[1:] for r in tabs["Nonlinear outcomes over the grid (points)"].rows}
    assert counts["uncontrolled"] == ["2", "4", "0"] and counts["passive"] == ["4", "0", "2"]   # 3 x 2 points
    camp = dict(tuple(r) for r in tabs["Monte-Carlo robustness campaign"].rows)
    assert camp["samples"] == "20" and camp["failures"] == "1" and "0.00127 – 0.249" in camp["failure probability"]
    assert "#7" in camp["worst samples"] and camp[next(k for k in camp if k.startswith("most influential"))] \
        .startswith("lambda +0.61")
    # a broken envelope names its file (exit 2), never a traceback
    (d / "envelope" / "envelope.json").write_text(json.dumps({"lambda": [1, 2], "temperature": [0], "points": []}))
    with pytest.raises(ReportError, match="envelope.json"):
        _blocks(d)


def test_envelope_section_shows_do_no_harm(run_dir, tmp_path):
    """Issue 30: the do-no-harm counts, the failing points, their marks on the law's map, the
    design point against SIL; an envelope of another design.json is not shown."""
    import json

    from flutterquell.harness import do_no_harm
    d = _copy_run(run_dir, tmp_path / "run")
    env = _envelope_json()
    for p in env["points"]:
        if p["mode"] != "uncontrolled":
            p["do_no_harm"] = "ok"
    # exact: the grid node lambda = 200 is written as given
    bad = next(p for p in env["points"] if p["mode"] == "active" and p["lambda"] == 200.0)
    bad.update(state="lco", do_no_harm="destabilises", do_no_harm_reason="the uncontrolled panel decays")
    env["do_no_harm"] = do_no_harm.summary(env["points"])
    env["design"]["sil_agreement"] = {"modes": {"active": {"envelope": "decay", "sil": "decay", "agrees": True}},
                                      "agrees": True}
    (d / "envelope").mkdir()
    (d / "envelope" / "envelope.json").write_text(json.dumps(env))
    secs, _ = _blocks(d)
    tabs = _tables(secs["envelope"])
    counts = {r[0]: r[1:] for r in tabs["Do no harm over the grid (points)"].rows}
    assert counts["active"] == ["5", "1", "0", "0"] and counts["passive"] == ["6", "0", "0", "0"]
    assert tabs["Points where a law does harm"].rows == [["200", "0", "active", "destabilises",
                                                          "the uncontrolled panel decays"]]
    assert "Design point against SIL: active decay (SIL decay)." in _notes(secs["envelope"])
    fig = next(f for f in secs["envelope"].figures() if f.title.startswith("Flight envelope"))
    marks = [ln for ax in fig.figure.axes for ln in ax.get_lines() if ln.get_label() == "do no harm: destabilises"]
    assert len(marks) == 1 and list(marks[0].get_xdata()) == [200.0]      # exact: the grid value
    key = dict(tuple(r) for r in _tables(secs["summary"])["Key numbers"].rows)
    assert key["envelope: points where a law does harm"] == "1 of 12 law points"
    env["design_sha256"] = "0" * 64
    (d / "envelope" / "envelope.json").write_text(json.dumps(env))
    (d / "campaign").mkdir()
    (d / "campaign" / "summary.json").write_text(json.dumps(_campaign_json()))
    (d / "campaign" / "campaign.json").write_text(json.dumps({"design_sha256": "1" * 64}))
    secs, _ = _blocks(d)
    notes = _notes(secs["envelope"])
    assert "Envelope: not shown" in notes and "Robustness campaign: not shown" in notes
    assert not secs["envelope"].figures()


def test_paper_side_by_side(run_dir):
    """Figure index (Fig. 1 .. Fig. 17), Fig. 8 from the verification run, LQR sweep and its cost, GA, trend."""
    import json
    secs, _ = _blocks(run_dir)
    ps = secs["paper_side"]
    tabs = _tables(ps)
    idx = tabs["Figure index: the paper's figures and ours"]
    assert [r[0] for r in idx.rows] == [f"Fig. {i}" for i in range(1, 18)]
    assert all(r[2] != "none" or r[3] for r in idx.rows)            # ours, or the reason we have none
    titles = [f.title for f in ps.figures()]
    for want in ("Limit cycle at short circuit (cf. paper Fig. 8)", "LQR weight sweep", "GA patch layout",
                 "Active against passive at a glance"):
        assert any(t.startswith(want) for t in titles), (want, titles)
    # issue 30: no trend.json in the run folder, so no trend (the checkout's docs/ are not read)
    assert not any(t.startswith("Temperature trend") for t in titles)
    assert "Temperature trend (cf. paper Figs. 14-17): not run (no trend.json in the run folder" in _notes(ps)
    # the cost table reads the sweep's own rows: chosen r and the row nearest r = 1
    sw = json.loads((run_dir / "design.json").read_text())["lqr_sweep"]
    chosen = next(x for x in sw["rows"] if x["r"] == sw["default"]["r"])
    ref = min(sw["rows"], key=lambda x: abs(np.log(x["r"])))
    cost = next(t for k, t in tabs.items() if k.startswith("What the chosen weight"))
    settle = next(r for r in cost.rows if r[0] == "settling (cycles)")
    assert settle[1:] == [str(ref["settling_cycles"]), str(chosen["settling_cycles"])]
    # Fig. 8 is the uncontrolled part only: it ends before the control is switched on
    fig8 = next(f for f in ps.figures() if f.title.startswith("Limit cycle"))
    t_on = json.loads((run_dir / "design.json").read_text())["verification"]["t_on_s"]
    x = fig8.figure.axes[0].get_lines()[0].get_xdata()
    assert 0.9 * t_on < x.max() < t_on


def test_ga_provenance_from_the_run_folder(run_dir, tmp_path, monkeypatch):
    """The GA section reads design.json ``placement`` (method, seed, fitness), never the checkout's docs/."""
    import json

    pl = json.loads((run_dir / "design.json").read_text())["placement"]
    assert pl["method"] == "ga" and pl["seed"] == 0 and pl["committed"] is True
    secs, _ = _blocks(run_dir)
    figs = {f.title: f for f in secs["paper_side"].figures()}
    lay = figs["GA patch layout (cf. paper Fig. 11)"]
    assert "seed 0" in lay.caption and f"fitness {pl['fitness']:.4g}" in lay.caption
    assert "GA convergence" not in figs                       # a committed layout has no search history
    d = _copy_run(run_dir, tmp_path / "run", ("design.json", "analysis.json", "design_verification.npz"))
    design = json.loads((d / "design.json").read_text())
    design["placement"].update(committed=False, generations=2, evaluations=1800, history=[0.5, 0.8, 0.86],
                               mean_history=[0.2, 0.4, 0.5])
    (d / "design.json").write_text(json.dumps(design))
    secs, _ = _blocks(d)
    assert "GA convergence" in {f.title for f in secs["paper_side"].figures()}
    design["placement"] = None
    (d / "design.json").write_text(json.dumps(design))
    secs, _ = _blocks(d)
    assert "GA placement: not used" in _notes(secs["paper_side"])


def test_report_reads_only_the_run_folder(run_dir, tmp_path):
    """Issue 30: the trend is drawn from the run folder's trend.json and nothing else; the
    report's sources never name the checkout (docs/, firmware_c/generated/)."""
    import inspect

    from flutterquell.report import inputs
    from flutterquell.report.sections import paper_side
    for mod in (paper_side, inputs):
        src = inspect.getsource(mod)
        assert "firmware_c" not in src and "__file__" not in src and "trend_p" not in src
    d = _copy_run(run_dir, tmp_path / "run", ("design.json", "analysis.json", "design_verification.npz"))
    shutil.copy(Path(__file__).resolve().parent.parent / "docs" / "trend_paper-thermal-20.json", d / "trend.json")
    secs, _ = _blocks(d)
    fig = next(f for f in secs["paper_side"].figures() if f.title.startswith("Temperature trend"))
    assert "trend.json of this run folder" in fig.caption
    assert "trend.json" in dict(load_read(d))


def load_read(d: Path) -> list:
    from flutterquell.report.inputs import load
    return load(d).read


def test_report_records_its_inputs_and_says_when_stale(run_dir, tmp_path, capsys):
    """report/inputs.json holds the sha256 of every input; a result written, changed or removed
    after the report makes `report --check` name it and exit 1; rewriting the report clears it."""
    import hashlib
    import json

    from flutterquell.report.freshness import stale
    d = _copy_run(run_dir, tmp_path / "run", ("design.json", "analysis.json", "design_verification.npz"))
    assert stale(d) is None                                   # no report yet
    assert main(["report", str(d), "--check"]) == 1
    write_report(d)
    rec = json.loads((d / "report" / "inputs.json").read_text())["inputs"]
    assert rec["design.json"]["sha256"] == hashlib.sha256((d / "design.json").read_bytes()).hexdigest()
    assert rec["envelope/envelope.json"] is None
    assert stale(d) == []
    capsys.readouterr()
    assert main(["report", str(d), "--check"]) == 0 and "up to date" in capsys.readouterr().out
    (d / "envelope").mkdir()
    (d / "envelope" / "envelope.json").write_text(json.dumps(_envelope_json()))
    (d / "design_verification.npz").unlink()
    assert stale(d) == [("design_verification.npz", "removed"), ("envelope/envelope.json", "written")]
    assert main(["report", str(d), "--check"]) == 1
    assert "envelope/envelope.json (written since)" in capsys.readouterr().out
    from flutterquell.report.write import refresh
    assert refresh(d, out=lambda m: None) and stale(d) == []


def test_time_axis_tau(run_dir, tmp_path):
    """--time tau: tau = omega0 t (omega0 from design.json); the case's [report] time is the default."""
    import json
    d = _copy_run(run_dir, tmp_path / "run", ("design.json", "analysis.json", "design_verification.npz"))
    w0 = json.loads((d / "design.json").read_text())["model"]["omega0_rad_s"]

    def fig8_xmax(time=None):
        secs, _ = _blocks(d, time)
        f = next(f for f in secs["paper_side"].figures() if f.title.startswith("Limit cycle"))
        ax = f.figure.axes[0]
        return ax.get_lines()[0].get_xdata().max(), ax.get_xlabel()

    xs, lab_s = fig8_xmax()
    xt, lab_t = fig8_xmax("tau")
    assert lab_s == "time (s)" and "τ" in lab_t
    assert xt == pytest.approx(w0 * xs, rel=1e-12)
    design = json.loads((d / "design.json").read_text())
    design["case"]["toml"] += '\n[report]\ntime = "tau"\n'
    (d / "design.json").write_text(json.dumps(design))
    assert "τ" in fig8_xmax()[1] and fig8_xmax("s")[1] == "time (s)"   # the option overrides the case
    with pytest.raises(ReportError, match="--time"):
        _blocks(d, "minutes")


def test_shunt_tolerance_and_paper_circuits(run_dir):
    import json
    design = json.loads((run_dir / "design.json").read_text())
    secs, _ = _blocks(run_dir)
    pas = secs["passive"]
    tabs = _tables(pas)
    sh = tabs["Shunts"]
    assert "ζ_min worst" in sh.header and "tolerance" in sh.header
    for row, x in zip(sh.rows, design["shunts"]):
        assert float(row[sh.header.index("ζ_min worst")]) == pytest.approx(x["zeta_min_worst"], rel=1e-3)
        assert row[-1].startswith(f"R ±{x['tolerance']['R_percent']:g} %")
    paper = _tables(secs["summary"])["The paper's circuits in our model"]     # beside the paper's numbers
    assert [r[0] for r in paper.rows] == ["ours"] + [c["label"] for c in design["paper_shunt_check"]]
    # the sweeps mark the paper's L (27.49 H for paper-dual's p11) besides ours
    fig5 = next(f for f in pas.figures() if f.title.endswith("versus L"))
    xs = {round(float(ln.get_xdata()[0]), 6) for ln in fig5.figure.axes[1].get_lines() if len(ln.get_xdata()) == 2}
    marks = design["sweeps"]["shunt"]["marks"]
    swept = design["sweeps"]["shunt"]["L_at_fixed_R"]["L_henry"]
    lo, hi = min(swept), max(swept)
    for m in [marks["ours"], marks["nominal_optimum"], *marks["paper"]]:
        if lo <= m["L_henry"] <= hi:
            assert round(m["L_henry"], 6) in xs, m
    assert "λ / λcr = " in _notes(secs["flutter"])


def test_sil_columns_state_and_engine(run_dir, tmp_path):
    import json
    d = _copy_run(run_dir, tmp_path / "run")
    (d / "sil").mkdir()
    scen = [{"name": "hot", "mode": "passive", "uncontrolled_peak_w_over_h": 0.5, "controlled_peak_w_over_h": 0.4,
             "reduction_percent": 20.0, "amplitude_reduction_percent": 61.5, "static_w_over_h": 0.32,
             "max_command_ratio": 0.4, "passed": False, "criterion": "x", "state": "divergent",
             "divergent_step": 1234, "divergent_t_s": 0.0617}]
    (d / "sil" / "results.json").write_text(json.dumps({"scenarios": scen, "engine": "c"}))
    secs, _ = _blocks(d)
    tab = next(iter(_tables(secs["sil"]).values()))
    row = dict(zip(tab.header, tab.rows[0]))
    assert row["amplitude reduction (%)"] == "61.5" and row["static w/h"] == "0.32"
    assert row["state"] == "divergent at step 1234 (t = 0.0617 s)"
    assert "plant engine: c" in tab.note


def test_firmware_target_columns(run_dir, tmp_path):
    import json
    d = _copy_run(run_dir, tmp_path / "run")
    tg = {"controller": {"instructions_per_step": 2345, "us_at_clock": 2345 / 168.0},
          "shunt": {"instructions_per_step": 120, "us_at_clock": 120 / 168.0}}
    ev = {"schema": "flutterquell.firmware_eval/1", "types": {
        "float": {"numeric_type": "float", "host_test": {"passed": True}, "target_instructions": tg}}}
    (d / "firmware_eval.json").write_text(json.dumps(ev))
    secs, _ = _blocks(d)
    tab = _tables(secs["firmware"])["Instructions per step on the Cortex-M4F (168 MHz)"]
    assert tab.rows == [["float", "2345", "13.96", "120", "0.7143"]]
    ev["types"]["float"].pop("target_instructions")
    (d / "firmware_eval.json").write_text(json.dumps(ev))
    assert "Cortex-M4F: not measured" in _notes(_blocks(d)[0]["firmware"])


def _pil_record(cpu: str, passed: bool, worst: float) -> dict:
    return {"passed": passed, "machine": "m", "cpu": cpu, "summary": "x", "checks": 120,
            "failed": 0 if passed else 3, "worst_ratio": worst,
            "footprint": {"text": 5600, "data": 0, "bss": 8}, "stack_bytes": {"step": 176}}


def test_pil_page_reads_firmware_eval(run_dir, tmp_path):
    """The PIL page shows the PIL runs firmware_eval.json holds, per numeric type and board (issue 28:
    it said "not run (no pil/ folder)" beside PIL results of three types)."""
    import json
    d = _copy_run(run_dir, tmp_path / "run")
    m4, m3 = "mps2-an386", "mps2-an385"
    ev = {"schema": "flutterquell.firmware_eval/1", "types": {
        "double": {"host_test": {"passed": True}, "pil": {m4: _pil_record("cortex-m4", True, 0.01)}},
        "float": {"host_test": {"passed": True}, "pil": {m4: _pil_record("cortex-m4", True, 0.2)}},
        "fixed": {"host_test": {"passed": True}, "pil": {m4: _pil_record("cortex-m4", True, 0.3),
                                                          m3: _pil_record("cortex-m3", False, 4.0)}}}}
    (d / "firmware_eval.json").write_text(json.dumps(ev))
    pil = _blocks(d)[0]["pil"]
    assert "not run" not in _notes(pil)
    (title, tab), = [(k, t) for k, t in _tables(pil).items() if k.startswith("PIL runs")]
    assert "3 of 4 passed" in title and "double, float, fixed" in title
    assert [(r[0], r[1], r[-1]) for r in tab.rows] == [("double", m4, "PASS"), ("float", m4, "PASS"),
                                                      ("fixed", m4, "PASS"), ("fixed", m3, "FAIL")]
    assert tab.rows[3][tab.header.index("failed")] == "3"
    ev["types"]["fixed"]["pil"][m3] = {"not_run": "qemu-system-arm not installed"}
    (d / "firmware_eval.json").write_text(json.dumps(ev))
    pil = _blocks(d)[0]["pil"]
    assert "fixed on mps2-an385: PIL not run: qemu-system-arm" in _notes(pil)
    (d / "firmware_eval.json").unlink()
    assert "PIL: not run" in _notes(_blocks(d)[0]["pil"])


def test_stand_in_patch_note_names_both_constraints():
    """paper-single's stand-in patch: the report says why f(1,1) = 64.07 Hz and the closed-form 25 H
    cannot both be met and gives our numbers from the run's files; cases without a note get none."""
    from types import SimpleNamespace

    from flutterquell.report.sections.paper import stand_in_note
    design = {"case": {"name": "paper-single"}, "patches": [{"area_m2": 0.00875}],
              "passive": {"closed_form_guess": [{"L_henry": 29.15, "R_ohm": 4557.0}]}}
    analysis = {"mode_labels": [[1, 1], [2, 1]], "frequencies_hz": [59.52, 148.0],
                "lambda_over_lambda_cr_damped": 1.0075}
    note = stand_in_note(SimpleNamespace(design=design, analysis=analysis))
    for want in ("64.07 Hz", "25 H", "f(1,1) = 59.52 Hz", "closed-form L = 29.15 H", "0.00875 m^2", "1.008"):
        assert want in note.text, want
    design["case"]["name"] = "paper-dual"
    assert stand_in_note(SimpleNamespace(design=design, analysis=analysis)) is None


# --------------------------------------------------------------------------- in a browser
_PROBE_HEAD = """<script>window.__fq = {errors: []};
(function () {
  var err = console.error;
  console.error = function () {
    window.__fq.errors.push(Array.from(arguments).join(" ")); err.apply(console, arguments);
  };
  window.addEventListener("error", function (ev) {
    var t = ev.target;
    window.__fq.errors.push(t && t.tagName ? "failed to load " + t.tagName + " " + String(t.src || t.href).slice(0, 80)
                                            : "uncaught: " + ev.message);
  }, true);
})();</script>"""
_PROBE_BODY = """<pre id="fq-probe"></pre><script>window.addEventListener("load", function () {
  var imgs = Array.from(document.images);
  document.getElementById("fq-probe").textContent = JSON.stringify({images: imgs.length,
    broken: imgs.filter(function (i) { return !(i.complete && i.naturalWidth > 0); })
                .map(function (i) { return i.alt || i.src.slice(0, 60); }),
    errors: window.__fq.errors});
});</script>"""


def _chromium() -> str | None:
    return next((shutil.which(n) for n in ("chromium", "chromium-browser", "google-chrome") if shutil.which(n)), None)


def _headless(exe: str, *args) -> subprocess.CompletedProcess:
    return subprocess.run([exe, "--headless", "--no-sandbox", "--disable-gpu", "--disable-dev-shm-usage",
                           "--hide-scrollbars", "--virtual-time-budget=10000", *args],
                          capture_output=True, text=True, timeout=180)


def test_html_report_in_headless_chromium(report, tmp_path, record_property, request):
    """The HTML report opened in headless Chromium: every image decodes (naturalWidth > 0), no console
    error or failed load, and a screenshot of the page is kept with the test output
    (``$FQ_TEST_OUTPUT``, default ``test-output/`` in the checkout; its path is a JUnit property).
    The page is probed through a copy with two scripts added (an error hook first in <head>, a
    check on load); the screenshot is of the report itself."""
    import json
    import os
    from html import unescape
    exe = _chromium()
    if exe is None:
        pytest.skip("no chromium on PATH (.ci/run installs Debian's chromium)")
    html_path, _ = report
    html = html_path.read_text(encoding="utf-8")
    assert '<meta charset="utf-8">' in html and "</body>" in html
    probed = tmp_path / "probed.html"
    probed.write_text(html.replace('<meta charset="utf-8">', '<meta charset="utf-8">' + _PROBE_HEAD, 1)
                      .replace("</body>", _PROBE_BODY + "</body>", 1), encoding="utf-8")
    dom = _headless(exe, "--dump-dom", probed.as_uri()).stdout
    m = re.search(r'<pre id="fq-probe">(.*?)</pre>', dom, re.S)
    assert m and m.group(1), "the page did not finish loading in Chromium"
    probe = json.loads(unescape(m.group(1)))
    n_imgs = len(_parse(html_path).imgs)
    assert n_imgs >= 5 and probe["images"] == n_imgs             # every figure of the report is an <img>
    assert probe["broken"] == [], probe["broken"]
    assert probe["errors"] == [], probe["errors"]
    keep = Path(os.environ.get("FQ_TEST_OUTPUT") or request.config.rootpath / "test-output")
    keep.mkdir(parents=True, exist_ok=True)
    shot = keep / "report-screenshot.png"
    shot.unlink(missing_ok=True)
    _headless(exe, "--window-size=1280,2400", f"--screenshot={shot}", html_path.as_uri())
    assert shot.is_file() and shot.read_bytes().startswith(PNG_SIGNATURE)
    assert _not_one_colour(shot.read_bytes())                   # something was drawn
    record_property("screenshot", str(shot))
    print(f"screenshot: {shot}")


class _ProseCollector(HTMLParser):
    """The report's prose and table text, without <style>, <script>, <pre> and <code> (the case
    file's TOML and code listings may hold brackets legitimately)."""

    SKIP = {"style", "script", "pre", "code"}

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.depth, self.text = 0, []

    def handle_starttag(self, tag, attrs):
        self.depth += tag in self.SKIP

    def handle_endtag(self, tag):
        self.depth -= tag in self.SKIP

    def handle_data(self, data):
        if self.depth == 0:
            self.text.append(data)


PY_REPR = re.compile(r"(?<![\w\]])\[\s*(?:\[|'|[-+]?\.?\d[\d.]*(?:e[-+]?\d+)?\s*[,\]])|\{\s*'|\bnp\.float|array\(")
"""A Python list repr ("[213.9]", "[[0.95], ...", "['a'"), a dict repr ("{'k'") or a numpy repr; not
index notation (``p11[0]``) nor a layup (``[45/-45/90/0]s``)."""


def test_no_python_list_or_dict_repr_reaches_the_report(report):
    """Issue #31 item 8: "[213.9]", "[250]", "[[0.95],[0.95],0.9]" leaked into the report."""
    p = _ProseCollector()
    p.feed(report.html.read_text(encoding="utf-8"))
    leaks = [m.group(0) + " in: " + t.strip()[:80] for t in p.text for m in PY_REPR.finditer(t)]
    assert leaks == []


def test_sequences_are_written_as_prose():
    from flutterquell.report.content import fmt
    from flutterquell.report.sections.passive import _corner_text
    assert fmt([213.9]) == "213.9" and fmt([250]) == "250"
    assert fmt([[0.95], [0.95], 0.9]) == "0.95; 0.95; 0.9"
    assert _corner_text([[0.95], [0.95], 0.9]) == "R × 0.95, L × 0.95, C_p × 0.9"


def test_firmware_section_names_the_types_run_did_not_evaluate():
    """Issue 24: `run` evaluates the deployed numeric type only; the report says which types are
    not run and the command that evaluates them (not a silent gap)."""
    from flutterquell.report.sections.firmware import _firmware_types_blocks, eval_summary
    ev = {"schema": "flutterquell.firmware_eval/1", "types": {"double": {"host_test": {"passed": True}, "pil": {}}}}
    assert "not run: float, fixed (`flutterquell firmware DIR`)" in eval_summary(ev)
    texts = [getattr(b, "text", "") for b in _firmware_types_blocks(ev)]
    assert any("Firmware in float, fixed: not run" in t and "flutterquell firmware DIR" in t for t in texts)
    every = {"schema": ev["schema"], "types": {t: ev["types"]["double"] for t in ("double", "float", "fixed")}}
    assert "not run" not in eval_summary(every).replace("PIL not run", "")
