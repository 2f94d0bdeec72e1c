"""Firmware generation from a design folder (``design.json``): C sources, test vectors, build.

* :func:`codegen.generate.generate` / :func:`codegen.generate.main_codegen`: write ``DIR/firmware/``.
* :mod:`codegen.render`: context, number formatting, identifier checks (:class:`CodegenError`).
* :mod:`codegen.reference`: the Python reference of the generated code and its test vectors.
* :mod:`codegen.build`: cffi build of a firmware folder into an importable module (SIL).
"""
from .render import CODEGEN_VERSION, CodegenError

__all__ = ["CODEGEN_VERSION", "CodegenError"]
