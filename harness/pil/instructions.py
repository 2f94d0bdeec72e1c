"""Instruction counts of a generated firmware: one controller step and one shunt step.

Exact and repeatable: valgrind's callgrind counts the instructions executed inside
``<prefix>_step`` / ``<prefix>_shunt_step`` (``--toggle-collect``, callees included), over
the finite steps of the firmware's own test vectors, and divides by the number of calls.
The program is compiled for the host (x86-64 here) with ``cc -std=c99 <opt>``, so the counts
compare the numeric types and the code shape, not a Cortex-M cycle count.

Usage::

    from flutterquell.harness.pil.instructions import measure
    r = measure("DIR/firmware")          # double, float or fixed
    r["controller"]["instructions_per_step"], r["shunt"]["instructions_per_step"]

Raises :class:`InstructionCountError` when valgrind (or the compiler) is missing or a step
fails. ``benchmarks/firmware_speed.py`` prints these counts as a table.
"""
from __future__ import annotations

import json
import re
import shutil
import subprocess
import tempfile
from pathlib import Path
from flutterquell.design.errors import AnalysisFailedError

BENCH_MAIN = r"""
#include <stdio.h>
#define FQ_BENCH_CTL %(ctl)d
#define FQ_BENCH_SH %(sh)d
#if FQ_BENCH_CTL
#include "controller.h"
#endif
#if FQ_BENCH_SH
#include "shunt.h"
#endif
#include "test_vectors.h"

volatile %(T)s fq_bench_sink;

int main(void)
{
    uint32_t k;
    uint32_t j;
    uint32_t rep;
    unsigned long n_ctl = 0u;
    unsigned long n_sh = 0u;
#if FQ_BENCH_CTL
    %(P)s_state cs;
    %(P)s_inputs ci;
    %(P)s_outputs co;
    %(P)s_init(&cs);
#endif
#if FQ_BENCH_SH
    %(P)s_shunt_state ss;
    %(P)s_shunt_inputs si;
    %(P)s_shunt_outputs so;
    %(P)s_shunt_init(&ss);
#endif
    for (rep = 0u; rep < %(reps)du; rep++) {
#if FQ_BENCH_CTL
        for (k = 0u; k < TV_STEPS; k++) {
            if ((tv_input_fault[k] == 0u) && ((%(cap)du == 0u) || (n_ctl < %(cap)dul))) {
                for (j = 0u; j < %(PU)s_NY; j++) {
                    ci.y[j] = tv_y[k][j];
                }
                %(valid_c)s
                %(sched_c)s
                %(P)s_step(&cs, &ci, &co);
                fq_bench_sink = co.u[0];
                n_ctl++;
            }
        }
#endif
#if FQ_BENCH_SH
        for (k = 0u; k < TV_SHUNT_STEPS; k++) {
            if ((tv_shunt_input_fault[k] == 0u) && ((%(cap)du == 0u) || (n_sh < %(cap)dul))) {
                for (j = 0u; j < %(PU)s_SHUNT_N; j++) {
                    si.v[j] = tv_v[k][j];
                }
                %(valid_s)s
                %(P)s_shunt_step(&ss, &si, &so);
                fq_bench_sink = so.i[0];
                n_sh++;
            }
        }
#endif
    }
    (void)j;
    (void)k;
    printf("%%lu %%lu\n", n_ctl, n_sh);
    return 0;
}
"""
"""The bench program: ``%(P)s`` prefix, ``%(PU)s`` its upper case, ``%(T)s`` the number type
of the firmware's inputs and outputs (``<prefix>_real``, or ``<prefix>_q`` for fixed point);
``FQ_BENCH_CTL`` / ``FQ_BENCH_SH`` say which laws the firmware has (a one-law design)."""

VALGRIND = "valgrind"


class InstructionCountError(AnalysisFailedError):
    """The counts could not be taken: valgrind or the compiler missing, a build or run failure."""


def available() -> str | None:
    """None when valgrind is on the PATH, else the reason it is not (``valgrind not installed``)."""
    return None if shutil.which(VALGRIND) else "valgrind not installed"


def sample_type(manifest: dict) -> str:
    """C type of one input / output sample of the firmware: ``<prefix>_q`` (fixed) or ``<prefix>_real``."""
    P = manifest["prefix"]
    return f"{P}_q" if manifest.get("numeric_type") == "fixed" else f"{P}_real"


def bench_source(manifest: dict, reps: int = 1, max_steps: int = 0, load_every_step: bool = False) -> str:
    """C source of the instruction-count benchmark of a firmware (``reps`` passes over the test
    vectors per module; ``max_steps`` > 0: at most that many steps of each law in all).
    ``load_every_step`` (a scheduled law): new scheduling inputs before every controller step,
    the test vectors' first two schedule cases in turn (both valid, in different cells), so
    that every step's update blends the tables: the worst case of an application that gives
    the operating point every sample."""
    P = manifest["prefix"]
    fixed = manifest.get("numeric_type") == "fixed"
    from ..build import laws
    ctl, sh = laws(manifest)
    sched = ""
    if load_every_step:
        if not manifest.get("schedule"):
            raise InstructionCountError("load_every_step: the firmware has no gain schedule")
        c, t = "tv_sched[k % 2u]", "temperature" if fixed else "temperature_K"
        sched = f"{P}_set_schedule(&cs, {c}.lambda, {c}.lambda_valid, {c}.{t}, {c}.temperature_valid);"
    return BENCH_MAIN % {"P": P, "PU": P.upper(), "T": sample_type(manifest), "reps": int(reps), "cap": int(max_steps),
                         "ctl": int(ctl), "sh": int(sh),
                         "valid_c": "ci.valid = tv_valid[k];" if fixed else "", "sched_c": sched,
                         "valid_s": "si.valid = tv_shunt_valid[k];" if fixed else ""}


def _run(cmd, cwd, what: str, timeout: float) -> subprocess.CompletedProcess:
    try:
        p = subprocess.run(cmd, check=False, cwd=cwd, capture_output=True, text=True, timeout=timeout)
    except FileNotFoundError:
        raise InstructionCountError(f"{what}: {cmd[0]} not installed") from None
    except subprocess.TimeoutExpired:
        raise InstructionCountError(f"{what}: timed out after {timeout:g} s") from None
    if p.returncode != 0:
        msg = (p.stderr or p.stdout).strip()
        raise InstructionCountError(f"{what} failed (exit status {p.returncode}): {msg[-2000:]}")
    return p


def _callgrind(exe: Path, func: str, workdir: Path, timeout: float) -> tuple:
    """(instructions executed inside ``func`` and its callees, calls of each step function)."""
    out = workdir / f"callgrind.{func}.out"
    run = _run([VALGRIND, "--tool=callgrind", f"--toggle-collect={func}", f"--callgrind-out-file={out}",
                str(exe)], workdir, f"callgrind of {func}", timeout)
    text = out.read_text()
    m = re.search(r"^(?:summary|totals):\s+(\d+)", text, re.MULTILINE)
    if not m:
        raise InstructionCountError(f"no instruction total in the callgrind output of {func}")
    try:
        n_ctl, n_sh = (int(x) for x in run.stdout.split())
    except ValueError:
        raise InstructionCountError(f"bench program printed {run.stdout!r}, expected two call counts") from None
    return int(m.group(1)), n_ctl, n_sh


def measure(firmware_dir, opt: str = "-O2", cc: str = "cc", reps: int = 1, timeout: float = 300.0) -> dict:
    """Instructions per call of the two step functions of a generated firmware folder.

    Returns ``{"case", "prefix", "numeric_type", "opt", "cc", "sizes", "controller": {
    "instructions_per_step", "multiply_adds", "ratio", "calls"}, "shunt": {...}}`` (``ratio``:
    instructions per multiply-add the algorithm needs, from manifest.json). The firmware
    folder is only read; the program is built in a temporary directory.
    """
    reason = available()
    if reason is not None:
        raise InstructionCountError(reason)
    fw = Path(firmware_dir)
    man_path = fw / "manifest.json"
    if not man_path.is_file():
        raise InstructionCountError(f"{fw} is not a generated firmware folder (no manifest.json)")
    man = json.loads(man_path.read_text(encoding="utf-8"))
    P = man["prefix"]
    with tempfile.TemporaryDirectory(prefix="fq_bench_") as tmp:
        tmp = Path(tmp)
        for f in fw.iterdir():
            if f.is_file():
                shutil.copy(f, tmp / f.name)
        (tmp / "bench_main.c").write_text(bench_source(man, reps))
        exe = tmp / "bench"
        from ..build import law_files, laws
        has_ctl, has_sh = laws(man)
        _run([cc, "-std=c99", opt, "-o", str(exe), "bench_main.c", *law_files(man)[0], "-lm"],
             tmp, "compiling the bench program", timeout)
        ir_ctl, n_ctl, _ = _callgrind(exe, f"{P}_step", tmp, timeout) if has_ctl else (0, None, None)
        ir_sh, _, n_sh = _callgrind(exe, f"{P}_shunt_step", tmp, timeout) if has_sh else (0, None, None)
    if n_ctl == 0 or n_sh == 0:
        raise InstructionCountError(f"no finite test-vector steps to count (controller {n_ctl}, shunt {n_sh})")
    mac = man["multiply_adds"]

    def law(ir, n, key):
        if n is None:
            return None                         # the firmware has no such law
        return {"instructions_per_step": ir / n, "multiply_adds": mac[key], "ratio": ir / n / mac[key], "calls": n}
    return {"case": man["case"], "prefix": P, "numeric_type": man["numeric_type"], "opt": opt, "cc": cc,
            "sizes": man["sizes"], "controller": law(ir_ctl, n_ctl, "controller_step"),
            "shunt": law(ir_sh, n_sh, "shunt_step")}
