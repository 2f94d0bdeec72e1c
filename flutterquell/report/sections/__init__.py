"""The report's sections, one module each, in the order they appear.

Each entry of :data:`SECTIONS` is a function ``RunInputs -> Section``. A new section is a new
module with a ``build(inp)`` function plus one line in :data:`SECTIONS`.
"""
from __future__ import annotations

from ..content import Section
from ..inputs import RunInputs
from . import (
    active,
    appendix,
    case,
    envelope,
    firmware,
    flutter,
    loop,
    modes,
    paper_side,
    passive,
    summary,
    verification,
)

__all__ = ["SECTIONS", "build_sections"]

SECTIONS = (
    summary.build,
    case.build,
    modes.build,
    flutter.build,
    active.build,
    passive.build,
    verification.build,
    paper_side.build,
    firmware.build,
    loop.build_sil,
    loop.build_pil,
    envelope.build,
    appendix.build,
)


def build_sections(inp: RunInputs) -> tuple[list, list]:
    """All sections and their figures (numbered 1, 2, ... in reading order)."""
    sections: list[Section] = [build(inp) for build in SECTIONS]
    figs = [f for s in sections for f in s.figures()]
    for i, f in enumerate(figs, 1):
        f.number = i
    return sections, figs
