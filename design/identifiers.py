"""Names that become C identifiers in the firmware (patch and sensor names): checked when the
case is read, so a bad name is a keyed input error and never reaches code generation."""
from __future__ import annotations

import re

C_KEYWORDS = frozenset("""
    auto break case char const continue default do double else enum extern float for goto if
    inline int long register restrict return short signed sizeof static struct switch typedef
    union unsigned void volatile while _Alignas _Alignof _Atomic _Bool _Complex _Generic
    _Imaginary _Noreturn _Static_assert _Thread_local alignas alignof bool constexpr false
    nullptr static_assert thread_local true typeof typeof_unqual _BitInt _Decimal32 _Decimal64
    _Decimal128
""".split())
"""C99/C11/C23 keywords (and the C23 predefined constants): never usable as names."""

NAME_MAX = 32
"""Longest patch or sensor name, characters (the generated identifiers prefix it)."""

_IDENT = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")


def c_name_problem(name: str) -> str | None:
    """Why ``name`` cannot be a patch/sensor name in C, or None when it can."""
    if len(name) > NAME_MAX:
        return f"must be at most {NAME_MAX} characters (got {len(name)})"
    if not _IDENT.match(name):
        return (f"must be a C identifier: an ASCII letter, then letters, digits or '_' "
                f"(got {name!r})")
    if name in C_KEYWORDS:
        return f"{name!r} is a C keyword"
    return None


def check_c_name(name: str) -> str:
    """``name`` if usable (pydantic after-validator), else ``ValueError`` with the reason."""
    problem = c_name_problem(name)
    if problem:
        raise ValueError(problem)
    return name
