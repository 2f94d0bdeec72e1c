"""Firmware generation: a pure function ``design.json`` (+ signal ranges for fixed point) -> C.

It runs nothing: no plant, no simulator, no suppression design, no cffi, no harness.


* :func:`codegen.generate.generate` / :func:`codegen.generate.main_codegen`: write ``DIR/firmware/``.
* :mod:`codegen.render`: context building, number formatting, identifier checks (:class:`CodegenError`).
* :mod:`codegen.context`: the typed render context the templates read (frozen dataclasses).
* :mod:`codegen.reference`: the Python reference of the generated code and its test vectors.
"""
from .render import CODEGEN_VERSION, CodegenError

__all__ = ["CODEGEN_VERSION", "CodegenError"]
