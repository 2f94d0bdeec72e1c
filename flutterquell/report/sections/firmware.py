"""Firmware: the files, the footprint and the firmware per numeric type (firmware_eval.json)."""
from __future__ import annotations

from ..content import Para, Section, Table, as_dict, flatten, fmt, size_text
from ..inputs import RunInputs


def build(inp: RunInputs) -> Section:
    """The Firmware section: files, footprint and the firmware per numeric type."""
    s = Section("firmware", "Firmware")
    if inp.firmware is None:
        s.blocks.append(Para("Firmware: not generated (no firmware/ folder).", "note"))
    else:
        rows = [[n, str(b), size_text(b)] for n, b in inp.firmware]
        total = sum(b for _, b in inp.firmware)
        s.blocks.append(Table("Files in firmware/", ["file", "bytes", "size"], rows,
                              note=f"{len(rows)} files, {size_text(total)} in all."))
        fp = inp.footprint
        if fp is None:
            s.blocks.append(Para("No firmware/footprint.json.", "note"))
        elif isinstance(fp, list) and fp and all(isinstance(x, dict) for x in fp):
            keys = list(dict.fromkeys(k for x in fp for k in x))
            s.blocks.append(Table("Footprint (firmware/footprint.json)", keys,
                                  [[fmt(x.get(k)) for k in keys] for x in fp]))
        else:
            s.blocks.append(Table("Footprint (firmware/footprint.json)", ["item", "value"],
                                  [list(r) for r in flatten(fp)]))
    s.blocks.extend(_firmware_types_blocks(inp.firmware_eval))
    return s


# Firmware per numeric type (firmware_eval.json) ---------------------------------------

_EVAL_NOTE = (
    "One row per numeric type and PIL board. Footprint: arm-none-eabi-size of controller.o + shunt.o "
    "built for the board's CPU at -Os (as the Makefile's cortex-m4 / cortex-m3 targets), bytes. Stack: "
    "worst case of the whole call tree of <prefix>_step and <prefix>_shunt_step, bytes: GCC -fstack-usage "
    "frames summed along the deepest call path of the object code (harness/pil/stack_depth.py; the table "
    "below lists every public function). Instructions: host x86-64 "
    "instructions per controller step and per shunt step, counted by valgrind callgrind (-O2) over the "
    "test-vector steps; they compare the types, they are not a Cortex-M cycle count. Back-to-back: the "
    "worst |u - u_ref| over the test vectors of the compiled C against the double Python reference, "
    "and its bound from manifest.json (double and float: the host test's tolerance; fixed: the tolerance "
    "adds the reference's rounding to the output grid, at most 1.5 LSB): double, twice the first-order "
    "rounding bound (the firmware and the numpy reference each within it); float, the arithmetic "
    "rounding bound for float-stored coefficients (the measured error also holds the rounding of the "
    "coefficients to float, so the float ratio is indicative, not a proof); fixed, the quantisation, "
    "rounding and arithmetic bound against the double coefficients. Host test: the firmware's "
    "test_runner (make test); PIL: the same runner cross-compiled and run in QEMU on the board. "
    "Soft-float calls: libgcc floating-point routines controller.o and shunt.o call; fixed point is "
    "integer only, so the list must be empty on the FPU-less Cortex-M3 (mps2-an385); double on the "
    "Cortex-M4F is emulated in software (its FPU is single precision).")

_TARGET_NOTE = (
    "Instructions per controller and per shunt step on the Cortex-M4F target (firmware_eval.json "
    "target_instructions: QEMU's one-instruction-per-block execution trace of the law's code) and "
    "the implied time at 168 MHz, the library calls included (double: its soft-float arithmetic), "
    "over the first 64 steps (double: 8) from the step's entry; – where not measured.")


def _maxf(x):
    try:
        v = [float(a) for a in (x if isinstance(x, (list, tuple)) else [x])]
        return max(v) if v else None
    except (TypeError, ValueError):
        return None


def _verdict(item: dict) -> str:
    if "not_run" in item:
        return "not run"
    if "error" in item:
        return "error"
    return "PASS" if item.get("passed") is True else "FAIL" if item.get("passed") is False else "–"


def _first(text) -> str:
    lines = str(text).strip().splitlines()
    return lines[0] if lines else ""


_TYPE_ORDER = ("double", "float", "fixed")


def _ordered(d: dict, order) -> list:
    from flutterquell.harness.firmware_eval import _ordered as ordered
    return ordered(d, order)


def eval_summary(ev: dict) -> str:
    """One line on firmware_eval.json: the types, host tests and PIL runs passed."""
    types = dict(_ordered(as_dict(ev.get("types")), _TYPE_ORDER))
    host = [_verdict(as_dict(r.get("host_test"))) for r in types.values() if "error" not in r]
    pil = [_verdict(as_dict(p)) for r in types.values() if "error" not in r for p in as_dict(r.get("pil")).values()]
    ran = [v for v in pil if v != "not run"]
    gen_err = [t for t, r in types.items() if "error" in r]
    parts = [", ".join(types) or "none",
             f"host tests {host.count('PASS')} of {len(host)} passed"]
    parts.append(f"PIL {ran.count('PASS')} of {len(ran)} passed" if ran else "PIL not run")
    if gen_err:
        parts.append(f"generation failed: {', '.join(gen_err)}")
    rest = not_evaluated(types)
    if rest:
        parts.append(f"not run: {', '.join(rest)} (`flutterquell firmware DIR`)")
    return "; ".join(parts)


def not_evaluated(types: dict) -> list:
    """The numeric types firmware_eval.json has no record of (``run`` evaluates the deployed one)."""
    return [t for t in _TYPE_ORDER if t not in types]


_TARGET_KEYS = ("target_instr_step", "target_us_step", "target_instr_shunt_step", "target_us_shunt_step")


def target_table(types: dict) -> Table | None:
    """Instructions and µs per step on the Cortex-M4F (one row per type), None when none was measured."""
    from flutterquell.harness.firmware_eval import rows as eval_rows
    out: dict = {}
    for r in eval_rows({"types": types}):
        if "error" not in r and r["type"] not in out:
            out[r["type"]] = [r["type"]] + [fmt(r.get(k), 4) for k in _TARGET_KEYS]
    if not any(c != "–" for row in out.values() for c in row[1:]):
        return None
    return Table("Instructions per step on the Cortex-M4F (168 MHz)",
                 ["type", "instr / controller step", "µs / controller step", "instr / shunt step",
                  "µs / shunt step"], list(out.values()), note=_TARGET_NOTE)


def stack_table(types: dict) -> Table | None:
    """Worst-case stack of every public function per type and board (firmware_eval.json
    pil.<board>.stack_bytes.call_tree), None when no PIL run recorded one."""
    rows = []
    for t, r in types.items():
        for m, p in as_dict(as_dict(r).get("pil")).items():
            st = as_dict(as_dict(p).get("stack_bytes"))
            frames = as_dict(st.get("frame_by_function"))
            for fn, tree in sorted(as_dict(st.get("call_tree")).items()):
                tree = as_dict(tree)
                rows.append([t, m, fn, fmt(tree.get("bytes")), fmt(frames.get(fn)),
                             " → ".join(map(str, tree.get("path") or [])) or "–",
                             ", ".join(map(str, tree.get("external") or [])) or "none",
                             str(tree.get("unbounded") or "")])
    if not rows:
        return None
    return Table("Worst-case stack of each public function (whole call tree)",
                 ["type", "board", "function", "worst case (B)", "own frame (B)", "deepest path",
                  "external callees (not counted)", "unbounded"], rows,
                 note="worst(f) = own frame (GCC -fstack-usage) + the largest worst case of its callees, the "
                      "calls read from the object code (arm-none-eabi-objdump -dr: call and tail-call "
                      "relocations, direct branches); a tail call is counted as nested (conservative). "
                      "External library callees (e.g. memset) have no -fstack-usage entry: their frames are "
                      "not in the figure.")


def timing_table(types: dict) -> Table | None:
    """Utilisation of each law's period against the budget, with a verdict per board (from
    :func:`harness.firmware_eval.timing_rows`), None when no cycles were measured."""
    from flutterquell.harness.firmware_eval import timing_rows
    def pct(x):
        return fmt(None if x is None else 100 * x, 3)
    rows = [[r["type"], r["board"] + ("" if r["target"] else " (not the target core)"), r["core"],
             fmt(r["clock_hz"] / 1e6, 4), r["law"], fmt(r["instr"], 5), pct(r["utilisation_1cpi"]),
             fmt(r["cycles"], 5), pct(r["utilisation"]), pct(r["budget"]),
             "PASS" if r["within"] else "OVER BUDGET"] for r in timing_rows({"types": types})]
    if not rows:
        return None
    return Table("Timing: utilisation of each law's period against the budget",
                 ["type", "board", "core", "clock (MHz)", "law", "instr / step", "utilisation at 1 CPI (%)",
                  "cycles / step", "utilisation (%)", "budget (%)", "verdict"], rows,
                 note="Cycles: the executed instructions of the QEMU trace weighted with ARM's documented "
                      "cycle counts (Cortex-M4 TRM DDI 0439, Cortex-M3 TRM DDI 0337; worst-case branches, "
                      "zero wait states; harness/pil/cycle_model.py). Utilisation = cycles / (clock x period); "
                      "the budget is [target] budget of the case (default 0.7). flutterquell firmware and run "
                      "exit 1 when the run folder's own firmware type is over budget on the target core.")


def _board_rows(types: dict, notes: list, not_run: dict) -> list:
    """One table row per type and board (from :func:`harness.firmware_eval.rows`); notes and
    "not run" reasons go to ``notes`` and ``not_run``."""
    from flutterquell.harness.firmware_eval import rows as eval_rows
    rows = []
    for r in eval_rows({"types": types}):
        t, m = r["type"], r["board"]
        if "error" in r:
            rows.append([t, "–"] + ["–"] * 9 + ["error", "–", "–"])
            notes.append(f"{t}: generation failed: {_first(r['error'])}")
            continue
        pil_note = r.get("pil_note") or ""
        if r["pil"] == "not run":
            not_run.setdefault(("PIL", _first(pil_note[len("not run: "):])), []).append(f"{t} on {m}")
        elif r["pil"] in ("error", "FAIL"):
            notes.append(f"{t} on {m}: PIL: {_first(pil_note or 'no summary line')}")
        fh = r.get("float_helpers")
        if fh:
            notes.append((f"{t} on {m}: soft-float calls: {', '.join(map(str, fh))}.", "note" if t == "fixed" else "p"))
        elif fh is not None and t == "fixed":
            notes.append((f"{t} on {m}: no soft-float call (integer only).", "p"))
        instr_na = "not run" if str(r.get("instr_note") or "").startswith("not run") else \
            "error" if r.get("instr_note") else "–"
        rows.append([t, m + (f": {r['cpu']}" if r.get("cpu") else ""), fmt(r.get("text")), fmt(r.get("data")),
                     fmt(r.get("bss")), fmt(r.get("stack_step")), fmt(r.get("stack_shunt_step")),
                     fmt(r["instr_step"], 4) if r.get("instr_step") is not None else instr_na,
                     fmt(r["instr_shunt_step"], 3) if r.get("instr_shunt_step") is not None else instr_na,
                     fmt(r.get("u_err"), 3), fmt(r.get("u_bound"), 3), r["host"], r["pil"],
                     fmt(len(fh)) if fh is not None else "–"])
    return rows


def bound_quote(b2b: list) -> str:
    """"double u 4.81e-12, i ...; float ..." from the back-to-back rows: the caption quotes the table."""
    return "; ".join(f"{r[0]} u {r[3]}, i {r[6]} A" for r in b2b)


def _type_rows(types: dict, notes: list, not_run: dict) -> list:
    """One back-to-back row per type; the per-type notes (back-to-back, instruction counts,
    host test) go to ``notes`` and ``not_run``."""
    b2b = []
    for t, r in types.items():                     # per type (not per board): back-to-back, tools
        if "error" in r:
            continue
        b, ins, h = as_dict(r.get("back_to_back")), as_dict(r.get("instructions")), as_dict(r.get("host_test"))
        if "error" in b:
            notes.append(f"{t}: back-to-back: {_first(b['error'])}")
        else:
            b2b.append([t, fmt(b.get("steps")), fmt(_maxf(b.get("u_max_error")), 3), fmt(_maxf(b.get("u_bound")), 3),
                        fmt(b.get("u_ratio"), 3), fmt(_maxf(b.get("i_max_error")), 3), fmt(_maxf(b.get("i_bound")), 3),
                        fmt(b.get("i_ratio"), 3)])
        if "not_run" in ins:
            not_run.setdefault(("instruction counts", _first(ins["not_run"])), []).append(t)
        elif "error" in ins:
            notes.append(f"{t}: instruction counts: {_first(ins['error'])}")
        if "error" in h:
            notes.append(f"{t}: host test: {_first(h['error'])}")
        elif h.get("passed") is False:
            notes.append(f"{t}: host test: {_first(h.get('summary', ''))}")
    return b2b


def _firmware_types_blocks(ev: dict | None) -> list:
    """The per-type table from :func:`harness.firmware_eval.rows` (the one flattening of
    firmware_eval.json into type x board rows; it reads the file's values, computes nothing)."""
    if ev is None:
        return [Para("Firmware per numeric type: not run (no firmware_eval.json; "
                     "`flutterquell firmware DIR` writes it).", "note")]
    types = dict(_ordered(as_dict(ev.get("types")), _TYPE_ORDER))
    notes, not_run = [], {}
    rows = _board_rows(types, notes, not_run)
    b2b = _type_rows(types, notes, not_run)
    blocks = [Table("Firmware per numeric type",
                    ["type", "board", "text (B)", "data (B)", "bss (B)", "stack _step (B)",
                     "stack _shunt_step (B)", "instr / controller step", "instr / shunt step",
                     "max |u − u_ref|", "bound", "host test", "PIL", "soft-float calls"],
                    rows, note=_EVAL_NOTE)]
    rest = not_evaluated(types)
    if rest:
        blocks.append(Para(f"Firmware in {', '.join(rest)}: not run (`flutterquell run` evaluates the numeric "
                           "type it deploys; `flutterquell firmware DIR` evaluates every type, then "
                           "`flutterquell report DIR`).", "note"))
    st = stack_table(types)
    if st is not None:
        blocks.append(st)
    tt = target_table(types)
    blocks.append(tt if tt is not None else Para("Instructions per step on the Cortex-M4F: not measured "
                                                 "(no target_instructions in firmware_eval.json).", "note"))
    tm = timing_table(types)
    if tm is not None:
        blocks.append(tm)
    if b2b:
        blocks.append(Table("Back-to-back against the double reference (test-vector inputs)",
                            ["type", "steps", "max |u − u_ref|", "bound u", "ratio u", "max |i − i_ref| (A)",
                             "bound i (A)", "ratio i"], b2b,
                            note="Worst over the outputs (u normalised V / V_max, i the shunt current); "
                                 "ratio: the largest error / bound over the outputs. Bounds: "
                                 + bound_quote(b2b) + "."))
    for (what, reason), items in not_run.items():
        blocks.append(Para(f"{what} not run ({', '.join(items)}): {reason}", "note"))
    for n in notes:
        blocks.append(Para(*n) if isinstance(n, tuple) else Para(n, "note"))
    return blocks
