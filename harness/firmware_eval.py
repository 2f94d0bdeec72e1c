"""The firmware of a run folder in every numeric type, side by side.

``evaluate(run_dir)`` generates the firmware of ``run_dir/design.json`` once per numeric type
into ``run_dir/firmware-types/<type>/`` (atomically, :func:`codegen.generate.generate`) and
measures each one:

* host test: ``make test`` (the firmware's test runner against its test vectors) in a
  temporary copy of the folder; its summary line, checks and failures;
* back-to-back: the worst |error| of the compiled C against the *double* Python reference
  on the test-vector inputs, and the bound the generator derived
  (:func:`harness.backtoback.measure`);
* instructions per controller step and per shunt step on the host (x86-64, valgrind's
  callgrind, ``-O2``; :func:`harness.pil.instructions.measure`);
* instructions per controller / shunt step on the Cortex-M4F and the µs at 168 MHz (float and
  fixed; :func:`harness.pil.target_instructions.measure_target`), rows keys ``target_instr_step``,
  ``target_us_step``, ``target_instr_shunt_step``, ``target_us_shunt_step``;
* PIL on each default board of the type (:func:`harness.pil.qemu.default_machines`): verdict,
  summary line, footprint text/data/bss of controller.o + shunt.o (``code``: .text, ``rodata``: the
  const tables) and the state structs' sizes (``state_bytes``), the worst-case stack of the
  whole call tree of every public function (``stack_bytes``: ``step`` / ``shunt_step`` and
  ``by_function``; the own frames in ``frame_by_function``, the deepest path and the external
  callees in ``call_tree``; :mod:`harness.pil.stack_depth`) and the soft-float helpers the objects call;
  for float and fixed, the QEMU trace on that board (``target_instructions_by_board``) and its
  ``timing``: {core, clock_hz, budget, period_s, cycles_per_step: {controller, shunt},
  utilisation: {controller, shunt}, lower_bound, target, passed} against the design's
  ``[target]`` (:mod:`harness.timing`, cycles from :mod:`harness.pil.cycle_model`).

A one-law design (active-only or passive-only) has only its law's entries (the other is null).

The types are evaluated in parallel (one process each) and each type's record and firmware
are kept in a cache keyed by content (:func:`cache_key`: design.json, type, ranges, tools'
versions, the generating and measuring sources): a second evaluation of the same design with
the same tools copies them (``"cache": {"hit": true}`` in its record).

Everything is written to ``run_dir/firmware_eval.json`` (schema
``harness.firmware_eval/1``)::

    {"schema": ..., "types": {"double": {...}, "float": {...}, "fixed": {...}}}

Each item of a type is either its result, ``{"not_run": reason}`` (tool not installed) or
``{"error": message}`` (the tool ran and failed); one failing item never stops the others.
A type whose generation fails has only ``"error"``. The report reads this file.

Fixed point needs signal ranges: ``ranges`` when given; else the run folder's main firmware
``firmware/signal_ranges.json`` when ``firmware/`` is a fixed-point build; else they are
measured by the SIL scenarios with the reference law (about 15-25 s).
"""
from __future__ import annotations

import json
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

SCHEMA = "flutterquell.firmware_eval/1"
FILENAME = "firmware_eval.json"
TYPES_DIRNAME = "firmware-types"
NUMERIC_TYPES = ("double", "float", "fixed")
HOST_TEST_TIMEOUT_S = 300.0


def _say(progress, msg: str) -> None:
    if progress is not None:
        progress(msg)


def _err(e: BaseException) -> dict:
    msg = str(e).strip() or type(e).__name__
    return {"error": f"{type(e).__name__}: {msg}" if not isinstance(e, (RuntimeError, ValueError)) else msg}


def _fixed_ranges(run_dir: Path, ranges):
    """(ranges argument for generate, where they came from)."""
    if ranges is not None:
        return ranges, str(ranges) if not isinstance(ranges, dict) else "given"
    main = run_dir / "firmware"
    try:
        man = json.loads((main / "manifest.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        man = None
    if isinstance(man, dict) and man.get("numeric_type") == "fixed" and (main / "signal_ranges.json").is_file():
        return main / "signal_ranges.json", "firmware/signal_ranges.json"
    from flutterquell.codegen.generate import load_design
    from flutterquell.codegen.render import CodegenError
    from .scaling import signal_ranges
    try:
        return signal_ranges(load_design(run_dir)[0]), "measured (SIL scenarios with the reference law)"
    except ValueError as e:
        raise CodegenError(f"signal ranges (SIL run with the reference law): {e}") from None


def host_test(fw_dir, timeout: float = HOST_TEST_TIMEOUT_S) -> dict:
    """``make test`` of a firmware folder in a temporary copy (the folder stays clean).

    Without ``make`` the runner is compiled directly (``cc -std=c99 -O2 ... -lm``). Returns
    ``{"passed", "exit_code", "summary" (line), "checks", "failed", "worst_ratio", "command"}``;
    raises RuntimeError when it cannot be built or prints no summary line.
    """
    from flutterquell.harness.pil.qemu import parse_summary
    fw = Path(fw_dir)
    with tempfile.TemporaryDirectory(prefix="fq-host-") as tmp:
        tmp = Path(tmp)
        for f in fw.iterdir():
            if f.is_file():
                shutil.copy(f, tmp / f.name)
        if shutil.which("make") and (tmp / "Makefile").is_file():
            cmds = [["make", "--no-print-directory", "test"]]
        else:
            cmds = [["cc", "-std=c99", "-O2", "-o", "test_runner", "test_runner.c", "controller.c", "shunt.c", "-lm"],
                    ["./test_runner"]]
        out, code = "", None
        for cmd in cmds:
            try:
                p = subprocess.run(cmd, cwd=tmp, capture_output=True, text=True, timeout=timeout, check=False)
            except FileNotFoundError:
                raise RuntimeError(f"{cmd[0]} not installed") from None
            except subprocess.TimeoutExpired:
                raise RuntimeError(f"{' '.join(cmd)} timed out after {timeout:g} s") from None
            out, code = p.stdout + p.stderr, p.returncode
            if code != 0 and cmd[0] == "cc":
                raise RuntimeError(f"host build failed (exit status {code}): {out.strip()[-2000:]}")
    s = parse_summary(out)
    if s is None:
        raise RuntimeError(f"no summary line from the test runner (exit status {code}): {out.strip()[-2000:]}")
    return {"passed": bool(code == 0 and s["failed"] == 0), "exit_code": code, "summary": s["line"],
            "checks": s["checks"], "failed": s["failed"], "worst_ratio": s["worst_ratio"],
            "command": " ".join(cmds[0])}


def _instructions(fw: Path) -> dict:
    from flutterquell.harness.pil import instructions
    reason = instructions.available()
    if reason is not None:
        return {"not_run": reason}
    r = instructions.measure(fw)
    return {"isa": "host x86-64" if _host_is_x86_64() else "host", "opt": r["opt"], "tool": "valgrind callgrind",
            "controller": r["controller"], "shunt": r["shunt"]}


def _host_is_x86_64() -> bool:
    import platform
    return platform.machine().lower() in ("x86_64", "amd64")


def _pil(fw: Path, machine: str, prefix: str) -> dict:
    from flutterquell.harness.pil.qemu import run_pil
    r = run_pil(fw, machine=machine)
    s = r["summary"]
    fp = r["footprint"]
    return {"passed": r["passed"], "machine": r["machine"], "cpu": r["cpu"], "exit_code": r["exit_code"],
            "timed_out": r["timed_out"], "summary": s["line"] if s else None,
            "checks": s["checks"] if s else None, "failed": s["failed"] if s else None,
            "worst_ratio": s["worst_ratio"] if s else None,
            "footprint": {"text": fp["text"], "code": fp["code"], "rodata": fp["rodata"], "data": fp["data"],
                          "bss": fp["bss"], "per_object": fp["per_object"]},
            "state_bytes": r["state_bytes"],
            "stack_bytes": {"step": r["stack_bytes"].get(f"{prefix}_step"),
                            "shunt_step": r["stack_bytes"].get(f"{prefix}_shunt_step"),
                            "by_function": {fn: t["bytes"] for fn, t in r["stack_call_tree"].items()},
                            "frame_by_function": r["stack_frame_bytes"],
                            "call_tree": r["stack_call_tree"], "method": r["stack_method"]},
            "float_helpers": r["float_helpers"], "flags": r["flags"],
            "gcc_version": r["gcc_version"], "qemu_version": r["qemu_version"],
            "build_s": r["build_s"], "run_s": r["run_s"]}


def _target(fw: Path, machine: str = "mps2-an386") -> dict:
    """Instructions and cycles per step on a board and the implied µs at 168 MHz
    (:func:`harness.pil.target_instructions.measure_target`, the library calls counted with the
    law; double on its first ``SOFT_FLOAT_STEPS`` steps, as tracing its soft-float calls over
    every step takes minutes)."""
    from flutterquell.harness.pil.target_instructions import measure_target
    return measure_target(fw, machine=machine)


def _timed(timings: dict, key: str, fn, *args):
    t0 = time.perf_counter()
    try:
        return fn(*args)
    except Exception as e:  # noqa: BLE001  (one failing tool must not stop the others)
        return _err(e)
    finally:
        timings[key] = round(time.perf_counter() - t0, 3)


def evaluate_type(run_dir, numeric_type: str, design: dict, ranges=None, progress=None,
                  pil_unavailable: str | None = None) -> dict:
    """Generate and measure one numeric type (see the module docstring); never raises for a
    failing tool or generation, the failure is recorded."""
    from flutterquell.harness.backtoback import measure as back_to_back
    from flutterquell.codegen.generate import generate
    from flutterquell.harness.pil.qemu import default_machines
    run_dir = Path(run_dir)
    out_dir = run_dir / TYPES_DIRNAME / numeric_type
    rec: dict = {"numeric_type": numeric_type, "firmware_dir": f"{TYPES_DIRNAME}/{numeric_type}"}
    timings: dict = {}
    rec["seconds"] = timings
    t0 = time.perf_counter()
    try:
        if numeric_type == "fixed":
            rg, src = _fixed_ranges(run_dir, ranges)
            rec["ranges"] = src
            _say(progress, f"{numeric_type}: generating (signal ranges {src})")
            fw = generate(run_dir, numeric_type, out_dir=out_dir, ranges=rg)
        else:
            _say(progress, f"{numeric_type}: generating")
            fw = generate(run_dir, numeric_type, out_dir=out_dir)
        man = json.loads((fw / "manifest.json").read_text(encoding="utf-8"))
    except Exception as e:  # noqa: BLE001  (a failed generation is recorded for its type)
        timings["generate"] = round(time.perf_counter() - t0, 3)
        rec.update(_err(e))
        return rec
    timings["generate"] = round(time.perf_counter() - t0, 3)
    prefix = man["prefix"]
    rec["prefix"] = prefix
    rec["multiply_adds"] = man.get("multiply_adds")
    rec["design_sha256"] = man.get("design_sha256")

    _say(progress, f"{numeric_type}: host test")
    rec["host_test"] = _timed(timings, "host_test", host_test, fw)
    _say(progress, f"{numeric_type}: back-to-back against the double reference")
    rec["back_to_back"] = _timed(timings, "back_to_back", back_to_back, fw, design)
    _say(progress, f"{numeric_type}: instruction counts (callgrind)")
    rec["instructions"] = _timed(timings, "instructions", _instructions, fw)
    rec["pil"], traces = {}, {}
    for machine in default_machines(numeric_type):
        if pil_unavailable is not None:
            rec["pil"][machine] = {"not_run": pil_unavailable}
            continue
        _say(progress, f"{numeric_type}: PIL on {machine}")
        rec["pil"][machine] = _timed(timings, f"pil {machine}", _pil, fw, machine, prefix)
        _say(progress, f"{numeric_type}: instructions and cycles per step on {machine} (QEMU trace)")
        traces[machine] = _timed(timings, f"target_instructions {machine}", _target, fw, machine)
        rec["pil"][machine]["timing"] = _timing(design, machine, traces.get(machine))
    if traces:
        rec["target_instructions"] = traces.get("mps2-an386") or next(iter(traces.values()))
        rec["target_instructions_by_board"] = traces
    return rec


def _timing(design: dict, machine: str, trace: dict | None) -> dict:
    """The ``timing`` record of one board (:func:`harness.timing.timing`), or why there is none."""
    from flutterquell.harness import timing
    if trace is None:
        return {"not_run": "no QEMU trace"}
    if "error" in trace or "not_run" in trace:
        return {"not_run": trace.get("error") or trace.get("not_run")}
    return timing.timing(design, machine, trace)


def _pil_unavailable() -> str | None:
    from flutterquell.harness.pil.qemu import PILError, check_toolchain
    try:
        check_toolchain()
    except PILError as e:
        return str(e)
    except (OSError, subprocess.SubprocessError) as e:
        return f"{type(e).__name__}: {e}"
    return None


def _tool_versions() -> str:
    """The first line of ``--version`` of every external tool an evaluation runs (part of the
    cache key: another compiler, emulator or valgrind measures anew)."""
    out = []
    for tool in ("cc", "make", "valgrind", "arm-none-eabi-gcc", "qemu-system-arm"):
        path = shutil.which(tool)
        line = "absent"
        if path:
            try:
                p = subprocess.run([path, "--version"], capture_output=True, text=True, timeout=30, check=False)
                line = (p.stdout or p.stderr).strip().splitlines()[0] if (p.stdout or p.stderr).strip() else "?"
            except (OSError, subprocess.SubprocessError):
                line = "unrunnable"
        out.append(f"{tool}: {path} {line}")
    return "\n".join(out)


def _sources_hash() -> str:
    """sha256 of the sources that generate and measure a firmware (codegen, design, harness)."""
    import hashlib

    from flutterquell import codegen
    from flutterquell import design as design_pkg
    from flutterquell import harness
    h = hashlib.sha256()
    for pkg in (codegen, design_pkg, harness):
        root = Path(pkg.__file__).parent
        files = (p for p in root.rglob("*") if p.is_file() and p.suffix in (".py", ".j2", ".h", ".c", ".ld", ".S"))
        for f in sorted(files):
            h.update(f"{pkg.__name__}/{f.relative_to(root).as_posix()}".encode() + b"\0" + f.read_bytes())
    return h.hexdigest()


def cache_dir() -> Path:
    """Where evaluations are kept by content: ``<harness.build cache>/../firmware-eval``
    (``$FLUTTERQUELL_CACHE/firmware-eval`` when set). ``FLUTTERQUELL_FIRMWARE_CACHE=0``
    turns the cache off (every type measured anew)."""
    from .build import default_cache_dir
    return default_cache_dir().parent / "firmware-eval"


def cache_key(run_dir: Path, numeric_type: str, design_text: str, ranges, pil_unavailable, context: str) -> str:
    """The content key of one type's evaluation: the design.json text, the type, the fixed-point
    ranges' source (a given file's or dict's content, or the main firmware's measured ranges),
    whether PIL can run, the tools' versions and the sources (``context``)."""
    import hashlib
    h = hashlib.sha256()
    h.update(f"{numeric_type}\0{pil_unavailable}\0{context}\0".encode())
    h.update(design_text.encode())
    if numeric_type == "fixed":
        if isinstance(ranges, dict):
            h.update(json.dumps(ranges, sort_keys=True).encode())
        elif ranges is not None:
            h.update(Path(ranges).read_bytes())
        else:
            main = run_dir / "firmware"
            for n in ("manifest.json", "signal_ranges.json"):
                if (main / n).is_file():
                    h.update(n.encode() + (main / n).read_bytes())
    return h.hexdigest()[:40]


def _cached_type(run_dir: Path, numeric_type: str, design: dict, ranges, pil_unavailable, key: str | None):
    """One type's record: from the cache when ``key`` is there (its firmware copied into the run
    folder), else measured (:func:`evaluate_type`) and stored under ``key``."""
    import os
    out_dir = run_dir / TYPES_DIRNAME / numeric_type
    root = cache_dir() / key if key else None
    if root is not None and (root / "record.json").is_file() and (root / "firmware").is_dir():
        rec = json.loads((root / "record.json").read_text(encoding="utf-8"))
        tmp = Path(tempfile.mkdtemp(prefix=f".{numeric_type}.", dir=out_dir.parent))
        shutil.copytree(root / "firmware", tmp / "fw")
        if out_dir.exists():
            shutil.rmtree(out_dir)
        os.replace(tmp / "fw", out_dir)
        shutil.rmtree(tmp, ignore_errors=True)
        rec["cache"] = {"hit": True, "key": key}
        return rec
    rec = evaluate_type(run_dir, numeric_type, design, ranges=ranges, pil_unavailable=pil_unavailable)
    if root is not None and not _has_error(rec) and out_dir.is_dir():   # a failed tool is measured again
        root.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{key}.", dir=root.parent))
        shutil.copytree(out_dir, tmp / "firmware")
        (tmp / "record.json").write_text(json.dumps(rec), encoding="utf-8")
        try:
            os.replace(tmp, root)
        except OSError:                             # another process stored it first
            shutil.rmtree(tmp, ignore_errors=True)
    rec["cache"] = {"hit": False, "key": key}
    return rec


def _has_error(x) -> bool:
    """Whether a record holds an ``error`` anywhere (such a record is not cached)."""
    if isinstance(x, dict):
        return "error" in x or any(_has_error(v) for v in x.values())
    if isinstance(x, list):
        return any(_has_error(v) for v in x)
    return False


def _evaluate_types(run_dir: Path, types, design: dict, ranges, progress, pil_unavailable) -> dict:
    """Every type's record, the types evaluated in parallel (one process each, up to the CPU
    count: the tools are subprocesses and cffi builds change the working directory, so no
    threads) and cached by content (:func:`cache_key`)."""
    import concurrent.futures as cf
    import multiprocessing as mp
    import os
    use_cache = os.environ.get("FLUTTERQUELL_FIRMWARE_CACHE", "1") != "0"
    context = _tool_versions() + "\n" + _sources_hash() if use_cache else ""
    text = (run_dir / "design.json").read_text(encoding="utf-8")
    keys = {t: cache_key(run_dir, t, text, ranges, pil_unavailable, context) if use_cache else None for t in types}
    (run_dir / TYPES_DIRNAME).mkdir(parents=True, exist_ok=True)
    workers = max(1, min(len(types), os.cpu_count() or 1))
    out = {}
    if workers == 1:
        for t in types:
            _say(progress, f"{t}: generating and measuring")
            out[t] = _cached_type(run_dir, t, design, ranges, pil_unavailable, keys[t])
        return out
    ctx = mp.get_context("fork" if "fork" in mp.get_all_start_methods() else "spawn")
    _say(progress, f"{', '.join(types)}: generating and measuring, {workers} at a time")
    with cf.ProcessPoolExecutor(max_workers=workers, mp_context=ctx) as ex:
        futs = {t: ex.submit(_cached_type, run_dir, t, design, ranges, pil_unavailable, keys[t]) for t in types}
        for t in types:
            out[t] = futs[t].result()
            hit = out[t].get("cache", {}).get("hit")
            _say(progress, f"{t}: {'from the cache' if hit else 'measured'}")
    return out


def evaluate(run_dir, types=NUMERIC_TYPES, progress=None, ranges=None) -> dict:
    """Generate and measure the firmware of ``run_dir`` in each of ``types``; writes and
    returns ``run_dir/firmware_eval.json``'s content.

    ``ranges`` (fixed point only): a ``signal_ranges.json`` path or dict to scale from
    (default: see the module docstring). ``progress``: optional callable taking one line.
    Raises ValueError for an unknown type or a run folder without design.json.
    """
    from flutterquell.design import design_file
    run_dir = Path(run_dir)
    types = tuple(types)
    bad = [t for t in types if t not in NUMERIC_TYPES]
    if bad:
        raise ValueError(f"numeric types must be among {NUMERIC_TYPES}, got {bad}")
    dp = run_dir / "design.json"
    if not dp.is_file():
        raise ValueError(f"{run_dir}: no design.json (run flutterquell design CASE --out {run_dir} first)")
    design = json.loads(dp.read_text(encoding="utf-8"))
    pil_reason = _pil_unavailable()
    if pil_reason is not None:
        _say(progress, f"PIL not run: {pil_reason}")
    res = _evaluate_types(run_dir, types, design, ranges, progress, pil_reason)
    obj = {"schema": SCHEMA, "types": res}
    text = design_file.dumps(obj)
    from flutterquell.design.errors import AnalysisFailedError
    from flutterquell.design.files import validate
    from flutterquell.harness.results import FirmwareEvalFile
    validate(FirmwareEvalFile, json.loads(text), f"{FILENAME} (as measured)", error=AnalysisFailedError)
    design_file.write_folder(run_dir, {FILENAME: text})
    return obj


# --------------------------------------------------------------------------------------
# Verdict and table (the CLI)
# --------------------------------------------------------------------------------------


def failures(obj: dict) -> list:
    """What did not pass: generation errors, host tests not passed (or not built), PIL runs
    that ran and failed. Tools that were not installed ("not_run") do not count."""
    out = []
    for t, r in _ordered(obj.get("types", {}), NUMERIC_TYPES):
        if "error" in r:
            out.append(f"{t}: generation: {r['error']}")
            continue
        h = r.get("host_test") or {}
        if "error" in h:
            out.append(f"{t}: host test: {h['error']}")
        elif not h.get("passed"):
            out.append(f"{t}: host test failed: {h.get('summary')}")
        for m, p in (r.get("pil") or {}).items():
            if "not_run" in p:
                continue
            if "error" in p:
                out.append(f"{t}: PIL on {m}: {p['error']}")
            elif not p.get("passed"):
                out.append(f"{t}: PIL on {m} failed: {p.get('summary')}")
    return out


def deployed_types(run_dir) -> tuple | None:
    """The numeric type of the run folder's own firmware (``firmware/manifest.json``: the one
    ``codegen`` / ``run --type`` made), whose timing budget is a check; None without one (then
    every evaluated type is checked)."""
    try:
        man = json.loads((Path(run_dir) / "firmware" / "manifest.json").read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    t = man.get("numeric_type") if isinstance(man, dict) else None
    return (t,) if t in NUMERIC_TYPES else None


def timing_failures(obj: dict, numeric_types=None) -> list:
    """Laws over their budget on the design's target board (``timing.target``), for the numeric
    types ``numeric_types`` (default all): one line each with the numbers."""
    from flutterquell.harness.timing import describe
    out = []
    for t, r in _ordered(obj.get("types", {}), NUMERIC_TYPES):
        if numeric_types is not None and t not in numeric_types:
            continue
        for m, p in _ordered(r.get("pil") or {}, BOARD_ORDER):
            tm = p.get("timing") or {}
            if tm.get("target") and tm.get("passed") is False:
                out.append(f"timing: {describe(tm, m, t)}")
    return out


def timing_advice(obj: dict, run_dir) -> str:
    """What to change when the deployed type is over budget: the target-board utilisation of each
    evaluated type, and the levers (one line)."""
    fits = []
    for t, r in _ordered(obj.get("types", {}), NUMERIC_TYPES):
        for _m, p in _ordered(r.get("pil") or {}, BOARD_ORDER):
            tm = p.get("timing") or {}
            u = (tm.get("utilisation") or {}).get("controller")
            if tm.get("target") and u is not None:
                fits.append(f"{t} {100 * u:.0f} %")
    rest = [t for t in NUMERIC_TYPES if t not in obj.get("types", {})]
    line = ("the controller on the target: " + ", ".join(fits) + "; " if fits else "")
    line += ("to fit it: [control] order (the work grows as the states squared), a lower [control] rate_hz, "
             "a faster [target] clock_hz, or another numeric type (--type)")
    if rest:
        line += f"; `flutterquell firmware {run_dir}` times {' and '.join(rest)} too"
    return line


BOARD_ORDER = ("mps2-an386", "mps2-an385")


def _ordered(d: dict, order) -> list:
    """Items of ``d`` in ``order`` first (the JSON file is written with sorted keys)."""
    rank = {k: i for i, k in enumerate(order)}
    return sorted(d.items(), key=lambda kv: (rank.get(kv[0], len(rank)), str(kv[0])))


def _first_line(s) -> str:
    s = str(s).strip().splitlines()
    return s[0] if s else ""


def _num(x, fmt: str) -> str:
    return "-" if x is None else format(x, fmt)


def rows(obj: dict) -> list:
    """One row per type and board: the plain values the CLI table and the report show.

    Keys: type, board, cpu, text, data, bss, stack_step, stack_shunt_step, instr_step,
    instr_shunt_step, instr_note, u_err, u_bound, i_err, i_bound, b2b_note, host, pil,
    float_helpers, pil_note.
    """
    out = []
    for t, r in _ordered(obj.get("types", {}), NUMERIC_TYPES):
        if "error" in r:
            out.append({"type": t, "board": "-", "error": r["error"]})
            continue
        b = r.get("back_to_back") or {}
        ins = r.get("instructions") or {}
        h = r.get("host_test") or {}
        tg = r.get("target_instructions") or {}
        base = {"type": t,
                "target_instr_step": (tg.get("controller") or {}).get("instructions_per_step"),
                "target_us_step": (tg.get("controller") or {}).get("us_at_clock"),
                "target_instr_shunt_step": (tg.get("shunt") or {}).get("instructions_per_step"),
                "target_us_shunt_step": (tg.get("shunt") or {}).get("us_at_clock"),
                "u_err": max(b["u_max_error"]) if "u_max_error" in b else None,
                "u_bound": max(b["u_bound"]) if "u_bound" in b else None,
                "u_ratio": b.get("u_ratio"), "i_ratio": b.get("i_ratio"),
                "i_err": max(b["i_max_error"]) if "i_max_error" in b else None,
                "i_bound": max(b["i_bound"]) if "i_bound" in b else None,
                "b2b_note": b.get("error"),
                "instr_step": (ins.get("controller") or {}).get("instructions_per_step"),
                "instr_shunt_step": (ins.get("shunt") or {}).get("instructions_per_step"),
                "instr_note": ins.get("not_run") and f"not run: {ins['not_run']}" or ins.get("error"),
                "host": ("error" if "error" in h else "PASS" if h.get("passed") else "FAIL"),
                "host_note": h.get("error") or h.get("summary")}
        pil = r.get("pil") or {}
        for m, p in (_ordered(pil, BOARD_ORDER) if pil else [("-", {"not_run": "no board"})]):
            row = dict(base, board=m)
            if "not_run" in p:
                row.update(pil="not run", pil_note=f"not run: {p['not_run']}")
            elif "error" in p:
                row.update(pil="error", pil_note=p["error"])
            else:
                fp, st = p.get("footprint") or {}, p.get("stack_bytes") or {}
                row.update(cpu=p.get("cpu"), text=fp.get("text"), data=fp.get("data"), bss=fp.get("bss"),
                           stack_step=st.get("step"), stack_shunt_step=st.get("shunt_step"),
                           float_helpers=list(p.get("float_helpers") or []),
                           pil="PASS" if p.get("passed") else "FAIL", pil_note=p.get("summary"))
            out.append(row)
    return out


def format_table(obj: dict) -> str:
    """The compact text table of ``flutterquell firmware DIR`` (one row per type and board)."""
    hdr = (f"{'type':<7}{'board':<12}{'text':>7}{'data':>6}{'bss':>6}{'stk step':>9}{'stk shunt':>10}"
           f"{'instr/ctl':>11}{'instr/sh':>10}{'|u-uref|':>11}{'bound':>10}  host  pil   soft-float")
    lines = [hdr]
    notes = []
    for r in rows(obj):
        if "error" in r:
            lines.append(f"{r['type']:<7}{'-':<12}generation failed: {_first_line(r['error'])}")
            continue
        fh = r.get("float_helpers")
        fh_s = "-" if fh is None else (f"{len(fh)} ({', '.join(fh[:3])}{', ...' if len(fh) > 3 else ''})"
                                       if fh else "none")
        lines.append(f"{r['type']:<7}{r['board']:<12}{_num(r.get('text'), 'd'):>7}{_num(r.get('data'), 'd'):>6}"
                     f"{_num(r.get('bss'), 'd'):>6}{_num(r.get('stack_step'), 'd'):>9}"
                     f"{_num(r.get('stack_shunt_step'), 'd'):>10}{_num(r.get('instr_step'), '.0f'):>11}"
                     f"{_num(r.get('instr_shunt_step'), '.0f'):>10}{_num(r.get('u_err'), '.3g'):>11}"
                     f"{_num(r.get('u_bound'), '.3g'):>10}  {r['host']:<5} {r['pil']:<5} {fh_s}")
        cand = []
        if r.get("b2b_note"):
            cand.append(f"  {r['type']}: back-to-back: {_first_line(r['b2b_note'])}")
        if r.get("instr_note"):
            cand.append(f"  {r['type']}: instruction counts: {_first_line(r['instr_note'])}")
        if r["host"] != "PASS" and r.get("host_note"):
            cand.append(f"  {r['type']}: host test: {_first_line(r['host_note'])}")
        if r["pil"] in ("error", "not run", "FAIL") and r.get("pil_note"):
            cand.append(f"  {r['type']} on {r['board']}: PIL: {_first_line(r['pil_note'])}")
        notes.extend(n for n in cand if n not in notes)
    return "\n".join(lines + notes)


def timing_rows(obj: dict) -> list:
    """One row per numeric type and board with a timing record: {type, board, core, clock_hz,
    budget, law, cycles, utilisation, instr (1 CPI), verdict} per law the firmware has."""
    out = []
    for t, r in _ordered(obj.get("types", {}), NUMERIC_TYPES):
        by_board = r.get("target_instructions_by_board") or {}
        for m, p in _ordered(r.get("pil") or {}, BOARD_ORDER):
            tm = p.get("timing") or {}
            if "utilisation" not in tm:
                continue
            ti = by_board.get(m) or {}
            for law in ("controller", "shunt"):
                u = tm["utilisation"].get(law)
                if u is None:
                    continue
                ins = (ti.get(law) or {}).get("instructions_per_step")
                v = tm["passed"]
                out.append({"type": t, "board": m, "core": tm["core"], "clock_hz": tm["clock_hz"],
                            "budget": tm["budget"], "law": law, "cycles": tm["cycles_per_step"][law],
                            "utilisation": u, "instr": ins,
                            "utilisation_1cpi": None if ins is None else ins / (tm["clock_hz"] * tm["period_s"][law]),
                            "target": tm["target"], "within": u <= tm["budget"],
                            "verdict": "PASS" if v else ("over budget" if v is False else "lower bound")})
    return out


def format_timing(obj: dict) -> str:
    """The timing table (cycles and utilisation against the budget per type, board and law)."""
    rows = timing_rows(obj)
    if not rows:
        return "timing: no cycle counts (QEMU trace not run)"
    lines = [f"{'type':<7}{'board':<12}{'core':<11}{'MHz':>5}{'law':>11}{'instr':>8}{'1-CPI':>7}{'cycles':>8}"
             f"{'util.':>7}{'budget':>7}  verdict"]
    for r in rows:
        one = "-" if r["utilisation_1cpi"] is None else f"{100 * r['utilisation_1cpi']:.0f}%"
        lines.append(f"{r['type']:<7}{r['board']:<12}{r['core']:<11}{r['clock_hz'] / 1e6:>5.0f}{r['law']:>11}"
                     f"{_num(r['instr'], '.0f'):>8}{one:>7}{r['cycles']:>8.0f}{100 * r['utilisation']:>6.0f}%"
                     f"{100 * r['budget']:>6.0f}%  {'PASS' if r['within'] else 'OVER'}"
                     + ("" if r["target"] else " (not the target core)"))
    return "\n".join(lines)
