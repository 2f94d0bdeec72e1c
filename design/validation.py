"""One-line, keyed error text for pydantic validation of input files (case, design.json, ...).

``pydantic_problems`` turns a ``ValidationError`` into ``(key path, reason)`` pairs such as
``("control.rate_hz", "must be <= 1e+06 (got 1e+300)")``; :class:`CaseError` carries them.
"""
from __future__ import annotations

import types
import typing
from typing import Annotated, Any, Optional, Union

from pydantic import BaseModel, ValidationError

from .errors import BadInputError


class CaseError(BadInputError):
    """Invalid case; the message lists ``"<source>: <key path>: <reason>"`` per line."""

    def __init__(self, source: str, problems: list[tuple[str, str]]):
        self.source = source
        self.problems = list(problems)
        super().__init__("\n".join(f"{source}: {k}: {r}" if k else f"{source}: {r}"
                                   for k, r in self.problems))


def _path(loc: tuple) -> str:
    out = ""
    for part in loc:
        out += f"[{part}]" if isinstance(part, int) else (f".{part}" if out else str(part))
    return out


def _strip(t: Any) -> Any:
    """Remove Annotated/Optional wrappers from a type annotation."""
    while True:
        origin = typing.get_origin(t)
        if origin is Annotated:
            t = typing.get_args(t)[0]
        elif origin in (Union, types.UnionType):
            args = [a for a in typing.get_args(t) if a is not type(None)]
            if len(args) != 1:
                return t
            t = args[0]
        else:
            return t


def _allowed_keys(root, loc: tuple) -> Optional[list[str]]:
    """Allowed keys of the table at ``loc`` of model ``root`` (None if not a schema table)."""
    t: Any = root
    for part in loc:
        t = _strip(t)
        if isinstance(part, int):
            if typing.get_origin(t) is not list:
                return None
            t = typing.get_args(t)[0]
        elif isinstance(t, type) and issubclass(t, BaseModel):
            fields = {(f.alias or n): f for n, f in t.model_fields.items()}
            if part not in fields:
                return None
            t = fields[part].annotation
        else:
            return None
    t = _strip(t)
    if isinstance(t, type) and issubclass(t, BaseModel):
        return [f.alias or n for n, f in t.model_fields.items()]
    return None


def _got(v: Any) -> str:
    return repr(v) if isinstance(v, str) else f"{v}"


def _reason(err: dict, root=None) -> str:
    """Short reason for one pydantic error."""
    kind, ctx, value = err["type"], err.get("ctx", {}), err.get("input")
    if kind == "missing":
        return "required key is missing"
    if kind == "extra_forbidden":
        allowed = _allowed_keys(root, err["loc"][:-1]) if root is not None else None
        return "unknown key" + (f" (allowed: {', '.join(allowed)})" if allowed else "")
    if kind == "value_error":
        return str(ctx.get("error", err["msg"]))
    if kind == "literal_error":
        return f"unknown value {_got(value)} (allowed: {ctx.get('expected')})"
    if kind == "bool_type":
        return f"must be true or false (got {_got(value)})"
    simple = {"float_type": "must be a number", "int_type": "must be an integer",
              "string_type": "must be a string", "list_type": "must be an array",
              "dict_type": "must be a table", "model_type": "must be a table",
              "finite_number": "must be a finite number"}
    if kind in ("dict_type", "list_type", "model_type") and err["loc"] == ("sensor",):
        return f"must be a table or an array of tables (got {_got(value)})"
    if kind in simple:
        return f"{simple[kind]} (got {_got(value)})"
    ops = {"greater_than": (">", "gt"), "greater_than_equal": (">=", "ge"),
           "less_than": ("<", "lt"), "less_than_equal": ("<=", "le")}
    if kind in ops:
        op, key = ops[kind]
        return f"must be {op} {ctx[key]:g} (got {_got(value)})"
    if kind == "too_short" and ctx.get("min_length") == 1:
        return "must not be empty"
    if kind in ("too_short", "too_long"):
        n = ctx.get("min_length") if kind == "too_short" else ctx.get("max_length")
        return f"must have {n} items (got {ctx.get('actual_length')})"
    return err["msg"][0].lower() + err["msg"][1:]


def pydantic_problems(exc: ValidationError, root=None) -> list[tuple[str, str]]:
    """``(key path, reason)`` per error of a pydantic validation (``root``: the model, for the
    list of allowed keys of an unknown one)."""
    problems, seen = [], set()
    for err in exc.errors():
        loc = err["loc"]
        # a union of table/array reports one error per branch; keep the first per path
        loc = tuple(p for p in loc if not (isinstance(p, str) and p.startswith(
            ("dict[", "list["))))
        key = _path(loc)
        if key in seen and err["type"] in ("dict_type", "list_type"):
            continue
        seen.add(key)
        problems.append((key, _reason(err, root)))
    return problems
