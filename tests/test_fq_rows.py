"""fq_util.h's fixed-point row kernel (fq_round_sat_q, fq_rows_q) against exact integer arithmetic.

The generated fixed-point step computes every row of its tables with ``fq_rows_q`` (the exact
64-bit sum, rounding half away from zero by 2^s, clamp to +-lim with a flag), written without
branches for the Cortex-M pipeline. Its results must be those of the definition: here Python's
unbounded integers compute ``sign(v) floor((|v| + 2^(s-1)) / 2^s)`` clamped to ``lim``, and the
old composition ``fq_satf_q(fq_rshift_q(v, s), lim)`` is run beside it in the same C program.
"""
from __future__ import annotations

import random
import shutil
import subprocess

import pytest

from flutterquell.codegen.render import UTIL_HEADER

CC = shutil.which("cc") or shutil.which("gcc")
needs_cc = pytest.mark.skipif(CC is None, reason="no C compiler")


def exact_round_sat(v: int, s: int, lim: int) -> tuple[int, int]:
    """(result, clipped) of round-half-away(v / 2^s) clamped to [-lim, lim], in exact integers."""
    mag = abs(v)
    q = (mag + (1 << (s - 1))) >> s if s > 0 else mag
    clipped = int(q > lim)
    r = min(q, lim)
    return (-r if v < 0 else r), clipped


def _cases(rng: random.Random) -> list:
    out = []
    for s in (0, 1, 2, 31, 32, 33, 61, 62):
        for v in (0, 1, -1, 2, -2, 3, -3, 2 ** 62, -2 ** 62, 2 ** 62 - 1, -(2 ** 62 - 1)):
            out.append((v, s, 2 ** 31 - 1))
        if s > 0:
            for k in (0, 1, 5, 2 ** 20):                      # exact ties (2k + 1) 2^(s-1): away from zero
                t = (2 * k + 1) << (s - 1)
                if t <= 2 ** 62:
                    out += [(t, s, 2 ** 31 - 1), (-t, s, 2 ** 31 - 1)]
    for _ in range(3000):
        s = rng.randrange(0, 63)
        v = rng.randrange(-2 ** 62, 2 ** 62 + 1) >> rng.randrange(0, 62)
        lim = rng.choice([2 ** 31 - 1, rng.randrange(0, 2 ** 31), 0, 1])
        out.append((v, s, lim))
    return out


def _program(cases, tables) -> str:
    lines = ['#include <stdio.h>', '#define FQ_INTEGER_ONLY', '#include "fq_util.h"', "int main(void) {",
             "    unsigned int c; int32_t r; int32_t o; unsigned int co;"]
    lines += ["    static const int64_t cv[] = {" + ", ".join(f"INT64_C({v})" for v, _, _ in cases) + "};",
              "    static const uint32_t cs[] = {" + ", ".join(f"{q}u" for _, q, _ in cases) + "};",
              "    static const int32_t cl[] = {" + ", ".join(f"{q}" for _, _, q in cases) + "};",
              f"    uint32_t i; for (i = 0u; i < {len(cases)}u; i++) {{",
              "        c = 0u; r = fq_round_sat_q(cv[i], cs[i], cl[i], &c);",
              "        co = 0u; o = fq_satf_q(fq_rshift_q(cv[i], cs[i]), cl[i], &co);",
              '        printf("R %ld %u %ld %u\\n", (long)r, c, (long)o, co);', "    }"]
    for i, (rows, n, n2, step, t, x, t2, x2, sh, lim) in enumerate(tables):
        arr = lambda name, vals, ty="int32_t": (f"    static const {ty} {name}{i}[{max(len(vals), 1)}] = {{"  # noqa: E731
                                               + ", ".join(str(q) for q in vals or [0]) + "};")
        lines += [arr("t", t), arr("x", x), arr("tt", t2), arr("xx", x2), arr("sh", sh, "uint_least8_t"),
                  arr("lim", lim), f"    {{ int32_t y[{rows}]; unsigned int cl = 0u; uint32_t j;",
                  f"      fq_rows_q(y, {rows}u, t{i}, x{i}, {n}u, tt{i}, xx{i}, {n2}u, {step}u, sh{i},",
                  f"                lim{i}, {1 if len(lim) > 1 else 0}u, &cl);",
                  f'      for (j = 0u; j < {rows}u; j++) {{ printf("T %ld\\n", (long)y[j]); }}',
                  '      printf("C %u\\n", cl); }']
    lines += ["    return 0;", "}"]
    return "\n".join(lines) + "\n"


def _tables(rng: random.Random) -> list:
    out = []
    for n in range(0, 10):
        for n2, step in ((0, 0), (1, 1), (2, 0)):
            rows = rng.randrange(1, 5)
            terms = n + n2
            bound = (2 ** 62) // (max(terms, 1) * 2 ** 31)          # the code generator's bound
            t = [rng.randrange(-bound, bound + 1) for _ in range(rows * n)]
            x = [rng.randrange(-2 ** 31, 2 ** 31) for _ in range(n)]
            t2 = [rng.randrange(-bound, bound + 1) for _ in range(rows * n2)]
            x2 = [rng.randrange(-2 ** 31, 2 ** 31) for _ in range(rows * n2 if step else n2)]
            sh = [rng.randrange(0, 63) for _ in range(rows)]
            lim = [rng.randrange(0, 2 ** 31) for _ in range(rows)] if rng.random() < 0.5 else [2 ** 31 - 1]
            out.append((rows, n, n2, step, t, x, t2, x2, sh, lim))
    return out


def _expected_rows(rows, n, n2, step, t, x, t2, x2, sh, lim):
    ys, cl = [], 0
    for j in range(rows):
        v = sum(t[j * n + k] * x[k] for k in range(n)) + sum(t2[j * n2 + k] * x2[j * step + k] for k in range(n2))
        assert abs(v) <= 2 ** 62
        y, c = exact_round_sat(v, sh[j], lim[j] if len(lim) > 1 else lim[0])
        ys.append(y)
        cl |= c
    return ys, cl


@needs_cc
def test_fq_round_sat_and_rows_are_exact(tmp_path):
    rng = random.Random(27)
    cases, tables = _cases(rng), _tables(rng)
    (tmp_path / "fq_util.h").write_text(UTIL_HEADER.read_text())
    (tmp_path / "t.c").write_text(_program(cases, tables))
    subprocess.run([CC, "-std=c99", "-O2", "-Wall", "-Wextra", "-Wpedantic", "-Wconversion", "-Werror",
                    f"-I{tmp_path}", "-o", str(tmp_path / "t"), str(tmp_path / "t.c")], check=True)
    out = subprocess.run([str(tmp_path / "t")], capture_output=True, text=True, check=True).stdout.split("\n")
    it = iter(out)
    for v, s, lim in cases:
        tag, r, c, o, co = next(it).split()
        want = exact_round_sat(v, s, lim)
        assert (int(r), int(c)) == want, (v, s, lim)
        assert (int(o), int(co)) == want, (v, s, lim)                 # the old composition agrees
    for tab in tables:
        want_y, want_c = _expected_rows(*tab)
        got = [int(next(it).split()[1]) for _ in range(tab[0])]
        assert got == want_y, tab[:4]
        assert int(next(it).split()[1]) == want_c
