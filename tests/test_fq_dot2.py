"""fq_util.h's row-pair dot product (fq_dot2_d, fq_dot2_f) against the single one (fq_dot_d, fq_dot_f).

The generated floating-point prediction ``xp = [A B] [xh; u]`` computes its rows in pairs that
share the loads of the vector. Each row must still be fq_dot's sum (four interleaved partial
sums, the n mod 4 tail into the first, ``(s0 + s2) + (s1 + s3)``): the same operations in the same
order, so the reference model (``codegen/scheduled.py``'s ``fq_dot``) and the test vectors hold
for it unchanged. The property is bit identity, so the comparison here is of the bits (printed
as hex floats): any difference means another order of the operations, not a round-off allowance.
"""
from __future__ import annotations

import random
import shutil
import subprocess

import pytest

from flutterquell.codegen.render import UTIL_HEADER

CC = shutil.which("cc") or shutil.which("gcc")
needs_cc = pytest.mark.skipif(CC is None, reason="no C compiler")

LENGTHS = (1, 2, 3, 4, 5, 7, 8, 43, 44, 45)


def _program(rng: random.Random) -> str:
    lines = ['#include <stdio.h>', '#include "fq_util.h"', "int main(void) {"]
    for k, n in enumerate(LENGTHS):
        # terms over 12 decades with both signs: cancellation makes any change of order visible
        vals = [[rng.choice((-1, 1)) * rng.uniform(0.5, 1.0) * 10.0 ** rng.randint(-6, 6) for _ in range(n)]
                for _ in range(3)]
        for name, v in zip("abx", vals):
            lines.append(f"    static const double {name}{k}[] = {{{', '.join(repr(t) for t in v)}}};")
            lines.append(f"    static const float {name}f{k}[] = {{{', '.join(repr(t) + 'f' for t in v)}}};")
        lines += [
            "    {",
            "        double ya; double yb; float fa; float fb;",
            f"        fq_dot2_d(a{k}, b{k}, x{k}, {n}u, &ya, &yb);",
            f"        fq_dot2_f(af{k}, bf{k}, xf{k}, {n}u, &fa, &fb);",
            f'        printf("{n} %a %a %a %a\\n", ya, fq_dot_d(a{k}, x{k}, {n}u), yb, fq_dot_d(b{k}, x{k}, {n}u));',
            f'        printf("{n} %a %a %a %a\\n", (double)fa, (double)fq_dot_f(af{k}, xf{k}, {n}u), (double)fb,'
            f" (double)fq_dot_f(bf{k}, xf{k}, {n}u));",
            "    }",
        ]
    lines += ["    return 0;", "}"]
    return "\n".join(lines) + "\n"


@needs_cc
@pytest.mark.parametrize("opt", ["-O0", "-O2"])
def test_row_pairs_have_the_bits_of_single_rows(tmp_path, opt):
    shutil.copyfile(UTIL_HEADER, tmp_path / "fq_util.h")
    (tmp_path / "t.c").write_text(_program(random.Random(7)))
    exe = tmp_path / "t"
    subprocess.run([CC, "-std=c99", opt, "-ffp-contract=off", "-Wall", "-Wextra", "-Wpedantic", "-Wconversion",
                    "-Werror", "-I", str(tmp_path), str(tmp_path / "t.c"), "-o", str(exe), "-lm"], check=True)
    out = subprocess.run([str(exe)], check=True, capture_output=True, text=True).stdout.split("\n")
    rows = [ln.split() for ln in out if ln]
    assert len(rows) == 2 * len(LENGTHS)
    for n, pa, sa, pb, sb in rows:
        assert (pa, pb) == (sa, sb), f"n = {n}: the row pair differs from fq_dot"
