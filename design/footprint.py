"""Flash taken by a gain-scheduled firmware's grid tables, from the table sizes alone.

A scheduled firmware (codegen/render_schedule.py) stores every grid point's tables ``const``
(in flash), in the numeric type; the working tables the update blends into are the law's state
(RAM), of the fixed-gain law's size whatever the grid. Per grid point (2n = ``nx`` states,
``p`` readings, ``m`` patches):

* floating point (``<P>_G_AB``, ``G_C``, ``G_D``, ``G_K``, ``G_MT``, ``G_y_offset``):
  ``nx (nx + m) + p ncx + p m + m nx + p nx + p`` entries of 8 (double) or 4 (float) bytes, where
  ``ncx`` is the number of leading columns of C any point uses, and D, y_offset are left out
  when every point's is zero (:func:`structure`, the codegen's rule);
* fixed point (``G_M``, ``G_NKM``, ``G_AB``, ``G_YC``, ``G_YD``, ``G_NK``, ``G_y_offset``):
  ``nx p + m p + nx (nx + m) + p nx + p m + m nx + p`` int32 entries.

Measured on paper-single at 3 x 3 (arm-none-eabi-gcc -Os, docs/reference/firmware.md):
controller.o text 145,398 / 73,342 / 75,886 B (double / float / fixed) against tables of
142,272 / 71,136 / 72,792 B here: the rest, the law's code, is 2.2 .. 3.1 kB
(:data:`CODE_ALLOWANCE_BYTES` covers it and the shunt law).
"""
from __future__ import annotations

import numpy as np

NUMERIC_TYPES = ("double", "float", "fixed")
WORD_BYTES = {"double": 8, "float": 4, "fixed": 4}
"""Bytes of one stored table entry (fixed point: int32)."""
CODE_ALLOWANCE_BYTES = 8192
"""Flash left for everything but the grid tables (the law's code, 2.2 .. 3.1 kB measured, the
shunt law's 0.4 .. 0.7 kB, constants), bytes."""


def structure(C, D, y_offset) -> dict:
    """What no grid point needs is not stored: ``ncx`` (leading columns of C in use), ``has_D``,
    ``has_yoff``, from the stacks (points, ...) of every point's C, D and y_offset."""
    C, D, yo = (np.asarray(a, float) for a in (C, D, y_offset))
    nz = np.flatnonzero(np.any(C != 0.0, axis=(0, 1)))
    ncx = int(nz[-1]) + 1 if nz.size else 1
    return {"ncx": ncx, "has_D": bool(np.any(D != 0.0)), "has_yoff": bool(np.any(yo != 0.0))}


def point_entries(nx: int, p: int, m: int, numeric_type: str, st: dict) -> int:
    """Stored entries of one grid point's tables in ``numeric_type`` (``st``: :func:`structure`)."""
    if numeric_type == "fixed":
        return nx * p + m * p + nx * (nx + m) + p * nx + p * m + m * nx + p
    return nx * (nx + m) + p * st["ncx"] + (p * m if st["has_D"] else 0) + m * nx + p * nx \
        + (p if st["has_yoff"] else 0)


def table_bytes(n_points: int, nx: int, p: int, m: int, numeric_type: str, st: dict) -> int:
    """Flash of the ``const`` grid tables of ``n_points`` grid points, bytes."""
    return n_points * point_entries(nx, p, m, numeric_type, st) * WORD_BYTES[numeric_type]


def fits(n_points: int, nx: int, p: int, m: int, st: dict, flash_bytes: int | None) -> dict:
    """The grid's tables in every numeric type against ``flash_bytes`` (None: no limit):
    {"tables_bytes": {type: bytes}, "limit_bytes", "fits": every type's tables plus
    :data:`CODE_ALLOWANCE_BYTES` within the limit, "largest": the type that decides}."""
    tb = {t: table_bytes(n_points, nx, p, m, t, st) for t in NUMERIC_TYPES}
    largest = max(NUMERIC_TYPES, key=lambda t: tb[t])
    ok = flash_bytes is None or tb[largest] + CODE_ALLOWANCE_BYTES <= flash_bytes
    return {"tables_bytes": tb, "limit_bytes": flash_bytes, "code_allowance_bytes": CODE_ALLOWANCE_BYTES,
            "fits": bool(ok), "largest": largest}
