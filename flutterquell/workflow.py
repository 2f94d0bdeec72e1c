"""The one-command workflow: analyze -> design -> codegen -> sil -> firmware -> report, on one folder
(the envelope and a campaign only when asked: ``run --envelope``, ``--campaign N``).

Each step reads what the previous one wrote into the run folder and writes its own part
(``analysis.json``, ``design.json``, ``firmware/``, ``sil/``, ``firmware-types/`` with
``firmware_eval.json``, ``report/``), so a failure
leaves every completed step intact and names the step that failed.
"""
from __future__ import annotations

import io
from pathlib import Path

import numpy as np
from flutterquell.design.errors import AnalysisFailedError


class StepError(AnalysisFailedError):
    """A workflow step failed; ``step`` names it, the message says why."""

    def __init__(self, step: str, msg: str, exit_code: int | None = None):
        self.step = step
        if exit_code is not None:
            self.exit_code = exit_code
        super().__init__(f"{step}: {msg}")


STEPS = ("analyze", "design", "codegen", "sil", "firmware", "envelope", "campaign", "report")
STEP_OUTPUTS = {"analyze": ("analysis.json",), "design": ("design.json", "design_verification.npz"),
                "codegen": ("firmware",), "sil": ("sil",), "firmware": ("firmware-types", "firmware_eval.json"),
                "envelope": ("envelope",), "campaign": ("campaign",), "report": ("report",)}
"""What each step writes into the run folder."""


def clear_from(out: Path, step: str) -> None:
    """Remove the outputs of ``step`` and of every later step (latest first), so a run over an
    earlier run's folder never leaves one design's results beside another's."""
    import shutil
    out = Path(out)
    for s in reversed(STEPS[STEPS.index(step):]):
        for name in STEP_OUTPUTS[s]:
            p = out / name
            if p.is_dir() and not p.is_symlink():
                shutil.rmtree(p)
            elif p.exists() or p.is_symlink():
                p.unlink()


def report_step(out: Path):
    """The report of ``out``, after checking that its results belong to its design."""
    from flutterquell.harness.consistency import check_run_folder
    from flutterquell.report import write_report
    check_run_folder(out)
    return write_report(out)


def analysis_record(case, result) -> dict:
    """``analysis.json``: the analysis and ``case_sha256``, the sha256 of the case text (the same
    as design.json ``case.sha256``), by which every reader checks that the two belong together."""
    from flutterquell.design import design_file
    from flutterquell.design.designer import case_text
    return {**result.to_json(), "case_sha256": design_file.sha256_text(case_text(case))}


def analyze_step(case, out: Path, n_basis: int = 40) -> dict:
    """Analyse the case (modes, buckling, flutter) and write ``analysis.json``."""
    from flutterquell.design import design_file
    from flutterquell.design.analysis import analyze
    rec = analysis_record(case, analyze(case, n_basis=n_basis, sweep_points=61, shapes=True))
    design_file.write_folder(out, {"analysis.json": design_file.dumps(rec)})
    return rec


def plant_class(engine: str = "c"):
    """The nonlinear plant class of an engine: ``"c"`` the compiled plant, ``"python"`` numpy."""
    if engine == "python":
        from flutterquell.design.plant import ReducedPlant
        return ReducedPlant
    if engine != "c":
        raise ValueError(f"engine must be 'c' or 'python', got {engine!r}")
    from flutterquell.harness.plant.cplant import CPlant
    return CPlant


def design_step(case, out: Path, progress=None, verify: bool = True, engine: str = "c",
                with_analysis: bool = False) -> dict:
    """Design the case, check the design's own verification, write ``design.json`` (and the
    verification histories) as one unit; ``with_analysis``: also ``analysis.json`` (what
    ``flutterquell design`` does, so that ``report`` has it), in the same unit.

    Raises :class:`~flutterquell.design.lqr.DesignError` (exit 4) with the measured numbers,
    and writes nothing, when the verification fails its criterion
    (:func:`flutterquell.design.suppression.verification_problems`).
    """
    from flutterquell.design import design_file
    from flutterquell.design.designer import design_case
    from flutterquell.design.lqr import DesignError
    from flutterquell.design.suppression import verification_problems
    d, hist = design_case(case, verify=verify, progress=progress, plant_factory=plant_class(engine),
                          sil_check=sil_check, switch_on_runner=switch_on_runner)
    u_max = d["active"]["u_max"] if d.get("active") else 1.0
    bad = verification_problems(d["verification"], u_max, d.get("flutter")) if verify else []
    if bad:
        raise DesignError("verification failed: " + "; ".join(bad)
                          + " (`flutterquell design CASE --out DIR --no-verify` writes the design anyway)")
    files = {"design.json": design_file.design_text(d)}
    if with_analysis:
        from flutterquell.design.analysis import analyze
        if progress:
            progress("analysis.json: modes, buckling, flutter boundary")
        files["analysis.json"] = design_file.dumps(analysis_record(case, analyze(case, sweep_points=61, shapes=True)))
    if hist:
        buf = io.BytesIO()
        np.savez(buf, **hist)
        files["design_verification.npz"] = buf.getvalue()
    design_file.write_folder(out, files)
    return d


def measure_ranges(out: Path, progress=None) -> dict:
    """Signal ranges of the design in ``out`` for fixed-point firmware, measured by the harness
    (SIL scenarios with the double reference law, ~15 s per case)."""
    from flutterquell.codegen.generate import load_design
    from flutterquell.harness.scaling import signal_ranges
    design, _ = load_design(out)
    try:
        return signal_ranges(design, progress=progress)
    except ValueError as e:
        from flutterquell.codegen.render import CodegenError
        raise CodegenError(f"signal ranges (SIL run with the reference law): {e}") from None


def target_numeric_type(out: Path) -> str:
    """The numeric type of ``out/design.json``'s target core (``[target] core``: float on the
    Cortex-M4F, fixed on the Cortex-M3, double on the host; double for a design without a target)."""
    from flutterquell.codegen.generate import load_design
    from flutterquell.design.case_sections import TARGET_NUMERIC_TYPE
    design, _ = load_design(out)
    return TARGET_NUMERIC_TYPE.get((design.get("target") or {}).get("core", "host"), "double")


def codegen_step(out: Path, numeric_type: str | None = None, prefix: str | None = None, ranges=None,
                 progress=None) -> Path:
    """Generate ``out/firmware`` in ``numeric_type`` (default: the target core's,
    :func:`target_numeric_type`); fixed point without ``ranges`` measures them first."""
    from flutterquell.codegen.generate import main_codegen
    if numeric_type is None:
        numeric_type = target_numeric_type(out)
    if numeric_type == "fixed" and ranges is None:
        ranges = measure_ranges(out, progress)
    return main_codegen(out, numeric_type, prefix, ranges=ranges)


def switch_on_runner(mode: str, runs: list, laws, sensors) -> list:
    """The saturated switch-on runs of a schedule's design (:data:`design.switch_on.Runner`):
    the harness's batched compiled loop on one BLAS thread, the envelope worker's arithmetic,
    each batch cut over this machine's cores (:func:`harness.local_runs.run_outcomes`: the same
    outcomes as one batch in one process)."""
    from flutterquell.harness import local_runs
    return local_runs.run_outcomes(mode, runs, laws, sensors)


def sil_check(design: dict) -> tuple[bool, list]:
    """The active SIL scenarios of a design dict (``[control] order = "auto"``'s last criterion):
    the Python reference law (:func:`harness.sil.reference_firmware`) in the compiled plant;
    ``(all passed, [{name, passed}])``."""
    import json

    from flutterquell.design import design_file
    from flutterquell.harness import sil
    dd = json.loads(design_file.dumps(design))
    dd["shunts"], dd["passive"] = [], None
    dd.setdefault("parts", {})["passive"] = False
    fw, shunt = sil.reference_firmware(dd)
    rows = [{"name": r.name, "passed": bool(r.passed)} for r in sil.run_scenarios(dd, fw, shunt, engine="python")]
    return all(r["passed"] for r in rows), rows


def codegen_estimate(out: Path, fw_dir: Path) -> list[str]:
    """The timing estimate of a generated firmware against the design's [target] (lines to print)."""
    import json

    from flutterquell.codegen.estimate import estimate_lines
    from flutterquell.design import design_file
    d = design_file.read(out)
    man = json.loads((Path(fw_dir) / "manifest.json").read_text(encoding="utf-8"))
    periods = {}
    if d.get("active") is not None:
        periods["controller"] = float(d["active"]["sample_period_s"])
    if d.get("shunts"):
        periods["shunt"] = float(d["shunts"][0]["sample_period_s"])
    return estimate_lines(man, d.get("target"), periods)


def sil_step(out: Path, quick: bool = False, progress=None, engine: str = "c") -> dict:
    """Build the firmware with cffi, run the SIL scenarios, write ``sil/results.json``.

    Refuses (exit 2) firmware that is not the design's (manifest hash) and an unwritable
    folder before running anything. ``engine="c"``: the compiled plant and loop with the firmware
    linked in (default); ``"python"``: the numpy loop calling the firmware through cffi, stepping
    the same compiled plant (so both engines agree bit for bit)."""
    from flutterquell.design import design_file
    from flutterquell.design.run_folder import check_output_path
    from flutterquell.harness import build, consistency, sil
    out = Path(out)
    d = design_file.read(out)
    fw_dir = out / "firmware"
    if not (fw_dir / "manifest.json").is_file():
        raise StepError("sil", f"{out} has no firmware/ (run flutterquell codegen {out} first)", exit_code=2)
    man = consistency.check_firmware(fw_dir, out)
    check_output_path(out / "sil")
    fw = build.build(fw_dir)
    Ts = sil.shunt_period(d)

    def shunt_at(ts):
        if abs(ts - Ts) > 1e-15:
            raise ValueError("the C shunt runs at the design's rate only")
        return fw.shunt()
    ctl = fw.controller() if d.get("active") is not None else None
    scen = sil.run_scenarios(d, ctl, shunt_at, quick=quick, progress=progress, firmware=fw, engine=engine)
    extra = {"firmware": {"type": fw.numeric_type, "prefix": fw.prefix}, "engine": engine,
             "design_sha256": man.design_sha256}
    if not quick and d.get("active") is not None and d.get("schedule") is None:
        extra["ramp_scenarios_skipped"] = sil.RAMP_SKIPPED
    if not quick and d["shunts"]:
        _, ref_shunt = sil.reference_firmware(d)
        extra["shunt_rate_sweep"] = sil.rate_sweep(d, ref_shunt, engine=engine)
        extra["shunt_rate_sweep_note"] = (("double C firmware of the same synthetic-inductor law generated "
                                           "for each rate (it matches the Python reference to round-off)")
                                          if engine == "c" else
                                          ("Python reference of the same synthetic-inductor law (the C "
                                           "firmware is generated for one rate; it matches the reference "
                                           "there to round-off)"))
    res = {"scenarios": [s.to_json() for s in scen], **extra}
    _check_written(res, "sil/results.json")
    sil.write_results(out, scen, extra)
    return res


def _check_written(obj: dict, name: str) -> None:
    """A results file fits its contract (harness/results.py) before it is written."""
    import json

    from flutterquell.design import design_file
    from flutterquell.design.files import validate
    from flutterquell.harness.results import SilResults
    validate(SilResults, json.loads(design_file.dumps(obj)), f"{name} (as measured)", error=AnalysisFailedError)


def firmware_step(out: Path, progress=None, types=None, ranges=None) -> dict:
    """The firmware in every numeric type: ``firmware-types/<type>/`` and ``firmware_eval.json``
    (host test, back-to-back error, instruction counts, PIL per board;
    :func:`harness.firmware_eval.evaluate`)."""
    from flutterquell.design import design_file
    from flutterquell.design.run_folder import check_output_path
    from flutterquell.harness import firmware_eval
    out = Path(out)
    if not (out / "design.json").is_file():
        raise StepError("firmware", f"{out} has no design.json (run flutterquell design CASE --out {out} first)",
                        exit_code=2)
    design_file.read(out)                       # the typed contract, before anything runs
    if (out / "firmware" / "manifest.json").is_file():   # its ranges may be read: it must be this design's
        from flutterquell.harness.consistency import check_firmware
        check_firmware(out / "firmware", out)
    check_output_path(out / firmware_eval.TYPES_DIRNAME)
    return firmware_eval.evaluate(out, types=types or firmware_eval.NUMERIC_TYPES, progress=progress,
                                  ranges=ranges)


def robustness_step(step: str, out: Path, samples: int = 0) -> dict:
    """``envelope``: a small envelope (5 x 2 points, DIR/envelope/); ``campaign``: ``samples``
    Monte-Carlo samples with seed 0 (DIR/campaign/), both on a local Dask cluster."""
    if step == "envelope":
        from flutterquell.harness import envelope, operating_point
        nom = operating_point.load_nominal(out)
        (l0, l1, _), (t0, t1, _) = envelope.default_grids(nom)
        return envelope.run(out, f"{l0}:{l1}:5", f"{t0}:{t1}:2", progress=False)
    from flutterquell.harness.campaign import runner as campaign
    return campaign.run(out, samples, 0, progress=False)


def next_steps(out: Path, envelope: bool = False, campaign: bool = False) -> list[str]:
    """What ``run`` leaves to other commands (printed after it): the firmware in the numeric
    types it did not build, the robustness studies and the co-simulation units, which a first
    report does not need."""
    lines = ["next:", f"  flutterquell firmware {out}              the firmware in every numeric type (PIL, timing)"]
    if not envelope:
        lines.append(f"  flutterquell envelope {out}              flight envelope (lambda x temperature, Dask)")
    if not campaign:
        lines.append(f"  flutterquell campaign {out} --samples N  Monte-Carlo robustness of the firmware (Dask)")
    lines += [f"  flutterquell fmu {out}                   FMI co-simulation units",
              f"  flutterquell report {out}                the report again, with what those add"]
    return lines


def design_and_generate(spec, out) -> Path:
    """Case -> design.json -> firmware/ in ``out`` (what the SIL suite needs for ``--case``)."""
    from flutterquell.design.case import load_case
    out = Path(out)
    case = load_case(spec)
    design_step(case, out)
    codegen_step(out)
    return out


def verdict_table(results: dict) -> str:
    """The SIL verdicts as a text table (one row per scenario, then the shunt rate sweep)."""
    rows = [f"{'scenario':<28} {'mode':<8} {'uncontrolled':>12} {'controlled':>11} {'reduction':>10} "
            f"{'max cmd':>8}  verdict  criterion"]
    for s in results["scenarios"]:
        red = "n/a" if s.get("note") else f"{s['reduction_percent']:.1f}%"
        rows.append(f"{s['name']:<28} {s['mode']:<8} {s['uncontrolled_peak_w_over_h']:>12.4f} "
                    f"{s['controlled_peak_w_over_h']:>11.4f} {red:>10} "
                    f"{s['max_command_ratio']:>8.3f}  {'PASS' if s['passed'] else 'FAIL':<7}  {s['criterion']}")
        if s.get("note"):
            rows.append(f"  note: {s['note']}")
        if s.get("diagnosis"):
            rows.append(f"  why: {s['diagnosis']['text']}")
    for r in results.get("shunt_rate_sweep", []):
        if "error" in r:
            rows.append(f"  shunt at {r['rate_hz']:>6} Hz: {r['error']}")
        else:
            rows.append(f"  shunt at {r['rate_hz']:>6} Hz: oscillation -{r['amplitude_reduction_percent']:.1f} % "
                        f"({'suppressed' if r['suppressed'] else 'NOT suppressed'})")
    return "\n".join(rows)
