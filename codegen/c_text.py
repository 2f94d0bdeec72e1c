"""C text shared by the renderers: the codegen errors, the implementability check, comment-safe
text and the initialiser lines of float and integer tables (no numeric-type logic here)."""
from __future__ import annotations

import numpy as np
from flutterquell.design.errors import BadInputError, DesignImpossibleError

from . import reference as ref


class CodegenError(BadInputError):
    """The design cannot be turned into firmware (names the offending item and why)."""


class CodegenImpossibleError(DesignImpossibleError):
    """The design cannot be implemented (exit 4): names the part that fails and a remedy."""

    label = "codegen: "


def check_implementable(cc) -> None:
    """The controller must stabilise its design model (closed loop, unsaturated); its own
    stability is reported (:func:`codegen.reference.stability`), not required."""
    rho = ref.closed_loop_radius(cc)
    if not rho < 1.0:
        raise CodegenImpossibleError(
            f"active controller: the closed loop of the design model with the controller is unstable (spectral "
            f"radius {rho:.6g} >= 1 per sample): the law cannot be implemented; redesign it (flutterquell design, "
            "e.g. another [control] r or rate_hz) and check design.json active.lqr.poles and active.observer.poles")


def comment_text(text) -> str:
    """Printable ASCII safe inside a /* */ comment (no '*/', no control characters)."""
    s = "".join(ch if 32 <= ord(ch) < 127 else "?" for ch in str(text))
    while "*/" in s or "/*" in s:
        s = s.replace("*/", "* /").replace("/*", "/ *")
    return s


def _lines(values, per_line: int, indent: str = "    ") -> list:
    """Comma-separated literals wrapped ``per_line`` to a line (no trailing comma)."""
    out = []
    for i in range(0, len(values), per_line):
        chunk = ", ".join(values[i:i + per_line])
        out.append(indent + chunk + ("," if i + per_line < len(values) else ""))
    return out


def matrix_lines(mat, lit, per_line: int = 4) -> list:
    """Initialiser lines of a 2-D array, one brace group per row."""
    mat = np.atleast_2d(np.asarray(mat, float))
    out = []
    for r, row in enumerate(mat):
        body = _lines([lit(v) for v in row], per_line, indent="        ")
        out.append("    {")
        out.extend(body)
        out.append("    }" + ("," if r + 1 < mat.shape[0] else ""))
    return out


def vector_lines(vec, lit, per_line: int = 4) -> list:
    """C initialiser lines of ``vec`` written with the literal formatter ``lit``, ``per_line`` per line."""
    return _lines([lit(v) for v in np.asarray(vec, float).ravel()], per_line)


def _ints(values) -> list:
    out = []
    for v in np.asarray(values).ravel():
        v = int(v)
        out.append(str(v) if v != -2 ** 31 else "INT32_MIN")
    return out


def int_matrix_lines(mat, per_line: int = 6) -> list:
    """C initialiser lines of an integer matrix, ``per_line`` entries a line."""
    mat = np.atleast_2d(np.asarray(mat, np.int64))
    out = []
    for r, row in enumerate(mat):
        out.append("    {")
        out.extend(_lines(_ints(row), per_line, indent="        "))
        out.append("    }" + ("," if r + 1 < mat.shape[0] else ""))
    return out


def int_flat_matrix_lines(mat, per_line: int = 6) -> list:
    """C initialiser lines of an integer matrix stored row-major in a one-dimensional array
    (``T[rows * cols]``: element (j, l) at j * cols + l), each row opened by a ``/* row j */`` line."""
    mat = np.atleast_2d(np.asarray(mat, np.int64))
    out = []
    for r, row in enumerate(mat):
        out.append(f"    /* row {r} */")
        body = _lines(_ints(row), per_line)
        if r + 1 < mat.shape[0]:
            body[-1] += ","
        out.extend(body)
    return out


def int_vector_lines(vec, per_line: int = 8) -> list:
    """C initialiser lines of an integer vector, ``per_line`` entries a line."""
    return _lines(_ints(vec), per_line)
