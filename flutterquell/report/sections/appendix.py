"""Appendix: the case file as recorded in design.json."""
from __future__ import annotations

from ..content import Para, Pre, Section
from ..inputs import RunInputs


def build(inp: RunInputs) -> Section:
    """The Appendix: the case file."""
    s = Section("appendix", "Appendix: the case file")
    text = (inp.design.get("case") or {}).get("toml")
    s.blocks.append(Pre(text) if isinstance(text, str) else Para("design.json holds no case text.", "note"))
    return s
