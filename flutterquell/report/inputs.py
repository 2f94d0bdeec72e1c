"""Reading the run folder: what the other commands left there, nothing recomputed.

Required: ``design.json`` and ``analysis.json``. Optional: ``design_verification.npz``,
``sil/results.json`` (+ ``sil/histories.npz``), ``firmware/`` (+ ``footprint.json``),
``pil/`` (+ ``results.json``, ``histories.npz``), ``firmware_eval.json``,
``envelope/envelope.json``, ``campaign/summary.json`` and ``trend.json``. Nothing outside the
run folder is read. A missing
required file, or any present file that cannot be read, raises :class:`ReportError` naming it.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from flutterquell.design.errors import BadInputError

__all__ = ["ReportError", "RunInputs", "geometry", "load", "sensors"]


class ReportError(BadInputError):
    """A required input is missing or unreadable (the message names the file)."""


@dataclass
class RunInputs:
    """The contents of a run folder, as read (JSON as dicts/lists, NPZ as dicts of arrays)."""

    run_dir: Path
    design: dict
    analysis: dict
    read: list                                   # [(relative name, bytes)]
    verification: dict | None = None
    sil: list | None = None
    sil_histories: dict | None = None
    sil_meta: dict | None = None                 # sil/results.json beside its scenarios (engine, firmware)
    firmware: list | None = None                 # [(relative path, bytes)]
    footprint: object = None
    pil_files: list | None = None
    pil: list | None = None
    pil_histories: dict | None = None
    firmware_eval: dict | None = None            # firmware_eval.json
    case_toml: dict | None = None
    envelope: dict | None = None                 # envelope/envelope.json
    campaign: dict | None = None                 # campaign/summary.json
    trend: dict | None = None                    # trend.json (python -m flutterquell.design.trend)
    campaign_meta: dict | None = None            # campaign/campaign.json (seed, spec, design_sha256)
    time: str = "s"                              # time axis of the histories: "s" or "tau"

    @property
    def omega0(self) -> float | None:
        """The reference frequency of tau = omega0 t (rad/s, design.json model), None if absent."""
        w = (self.design.get("model") or {}).get("omega0_rad_s")
        return float(w) if isinstance(w, (int, float)) and w > 0 else None

    @property
    def case_name(self) -> str:
        """The case's name recorded in design.json."""
        return str((self.design.get("case") or {}).get("name", ""))


def _read_json(path: Path, required: bool, hint: str = ""):
    if not path.is_file():
        if required:
            raise ReportError(f"{path}: required input missing{hint}")
        return None
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, ValueError) as e:
        raise ReportError(f"{path}: cannot read it as JSON ({e})") from None


def _read_npz(path: Path):
    if not path.is_file():
        return None
    try:
        with np.load(path, allow_pickle=False) as z:
            return {k: np.asarray(z[k]) for k in z.files}
    except (OSError, ValueError, EOFError) as e:
        raise ReportError(f"{path}: cannot read it as an .npz archive ({e})") from None


def _list_files(folder: Path) -> list:
    return [(p.relative_to(folder).as_posix(), p.stat().st_size)
            for p in sorted(folder.rglob("*")) if p.is_file()]


def _scenarios(obj, path: Path) -> list:
    if isinstance(obj, dict) and isinstance(obj.get("scenarios"), list):
        obj = obj["scenarios"]
    if not isinstance(obj, list) or not all(isinstance(s, dict) for s in obj):
        raise ReportError(f"{path}: expected a list of scenarios or {{\"scenarios\": [...]}}")
    return obj


def _schema(obj) -> object:
    return obj.get("schema") if isinstance(obj, dict) else None


def _required(run_dir: Path) -> RunInputs:
    dp, ap = run_dir / "design.json", run_dir / "analysis.json"
    design = _read_json(dp, True, f" (run `flutterquell design CASE --out {run_dir}`)")
    analysis = _read_json(ap, True, f" (run `flutterquell analyze CASE --out {run_dir}`)")
    if not isinstance(design, dict) or not str(design.get("schema", "")).startswith("flutterquell.design/"):
        raise ReportError(f"{dp}: not a flutterquell design (schema {_schema(design)!r})")
    if not isinstance(analysis, dict) or "frequencies_hz" not in analysis:
        raise ReportError(f"{ap}: not a flutterquell analysis (no 'frequencies_hz')")
    from flutterquell.harness.consistency import check_analysis
    check_analysis(run_dir)                  # another case's analysis.json: exit 2, both hashes named
    read = [("design.json", dp.stat().st_size), ("analysis.json", ap.stat().st_size)]
    return RunInputs(run_dir=run_dir, design=design, analysis=analysis, read=read)


def _load_sil(inp: RunInputs) -> None:
    sp = inp.run_dir / "sil" / "results.json"
    s = _read_json(sp, False)
    if s is None:
        return
    inp.sil = _scenarios(s, sp)
    inp.sil_meta = {k: v for k, v in s.items() if k != "scenarios"} if isinstance(s, dict) else {}
    inp.read.append(("sil/results.json", sp.stat().st_size))
    hp = inp.run_dir / "sil" / "histories.npz"
    inp.sil_histories = _read_npz(hp)
    if inp.sil_histories is not None:
        inp.read.append(("sil/histories.npz", hp.stat().st_size))


def _load_firmware_and_pil(inp: RunInputs) -> None:
    fw = inp.run_dir / "firmware"
    if fw.is_dir():
        inp.firmware = _list_files(fw)
        inp.footprint = _read_json(fw / "footprint.json", False)
    pil = inp.run_dir / "pil"
    if pil.is_dir():
        inp.pil_files = _list_files(pil)
        pp = pil / "results.json"
        p = _read_json(pp, False)
        if p is not None:
            inp.pil = _scenarios(p, pp)
            inp.read.append(("pil/results.json", pp.stat().st_size))
        inp.pil_histories = _read_npz(pil / "histories.npz")


def _load_firmware_eval(inp: RunInputs) -> None:
    ep = inp.run_dir / "firmware_eval.json"
    ev = _read_json(ep, False)
    if ev is None:
        return
    if (not isinstance(ev, dict) or not str(ev.get("schema", "")).startswith("flutterquell.firmware_eval/")
            or not isinstance(ev.get("types"), dict)
            or not all(isinstance(v, dict) for v in ev["types"].values())):
        raise ReportError(f"{ep}: not a flutterquell firmware evaluation (schema {_schema(ev)!r})")
    inp.firmware_eval = ev
    inp.read.append((ep.name, ep.stat().st_size))


def _parse_case_echo(design: dict) -> dict | None:
    text = (design.get("case") or {}).get("toml")
    if not isinstance(text, str):
        return None
    try:
        try:
            import tomllib
        except ModuleNotFoundError:      # Python 3.10
            import tomli as tomllib
        return tomllib.loads(text)
    except (ValueError, TypeError):      # the report never fails on the echo of the case
        return None


def _load_envelope_and_campaign(inp: RunInputs) -> None:
    for attr, rel in (("envelope", "envelope/envelope.json"), ("campaign", "campaign/summary.json"),
                      ("campaign_meta", "campaign/campaign.json"), ("trend", "trend.json")):
        p = inp.run_dir / rel
        obj = _read_json(p, False)
        if obj is None:
            continue
        if not isinstance(obj, dict):
            raise ReportError(f"{p}: expected a JSON object")
        setattr(inp, attr, obj)
        inp.read.append((rel, p.stat().st_size))


def _time_axis(inp: RunInputs, time: str | None) -> str:
    from flutterquell.paper_figures import report_time
    try:
        choice = report_time(inp.case_toml, time)
    except ValueError as e:
        raise ReportError(str(e)) from None
    if choice == "tau" and inp.omega0 is None:
        raise ReportError(f"{inp.run_dir / 'design.json'}: time = 'tau' needs model.omega0_rad_s")
    return choice


def load(run_dir, time: str | None = None) -> RunInputs:
    """Read everything the report shows from ``run_dir``; raise :class:`ReportError` naming a bad file.

    ``time`` ("s" or "tau") overrides the case's ``[report] time`` (default seconds).
    """
    run_dir = Path(run_dir)
    inp = _required(run_dir)
    vp = run_dir / "design_verification.npz"
    inp.verification = _read_npz(vp)
    if inp.verification is not None:
        inp.read.append((vp.name, vp.stat().st_size))
    _load_sil(inp)
    _load_firmware_and_pil(inp)
    _load_firmware_eval(inp)
    _load_envelope_and_campaign(inp)
    inp.case_toml = _parse_case_echo(inp.design)
    inp.time = _time_axis(inp, time)
    return inp


def geometry(inp: RunInputs) -> dict:
    """Panel size, mesh, laminate and patch elements (from analysis.json, else design.json)."""
    g = dict(inp.analysis.get("geometry") or {})
    m = inp.design.get("model", {})
    if "a" not in g:
        g["a"], g["b"] = m.get("a_m"), m.get("b_m")
    if "nx" not in g:
        nx, ny = (m.get("mesh") or inp.analysis.get("mesh") or [None, None])[:2]
        g["nx"], g["ny"] = nx, ny
    if g.get("a") and g.get("nx"):
        g.setdefault("dx", g["a"] / g["nx"])
        g.setdefault("dy", g["b"] / g["ny"])
    if not g.get("patches"):
        g["patches"] = [{"name": p.get("name"), "side": "", "elements": p.get("elements", [])}
                        for p in inp.design.get("patches", [])]
    return g


def sensors(inp: RunInputs) -> list:
    """The observer's sensors recorded in design.json (empty without an active design)."""
    try:
        return list(inp.design["active"]["observer"]["sensors"])
    except (KeyError, TypeError):
        return []
