"""flutterquell: flutter suppression of composite panels with PZT patches, from the finite-element
model to verified firmware.

The installed distribution is one namespace: :mod:`flutterquell.design` (physics and control
design), :mod:`flutterquell.codegen` (design.json -> C), :mod:`flutterquell.harness` (everything
that runs firmware), and this package (command line, workflow, report).
"""
import os as _os

# In a source checkout the design card's folders (design/, codegen/, harness/) stand beside this
# package rather than inside it; with the checkout's root on sys.path (``python -m pytest`` from
# the root) map them as the installed distribution does (setuptools package-dir).
_root = _os.path.dirname(_os.path.dirname(_os.path.abspath(__file__)))
if _os.path.isfile(_os.path.join(_root, "pyproject.toml")) and _os.path.isfile(
        _os.path.join(_root, "design", "__init__.py")):
    __path__.append(_root)  # noqa: F821 (the package's own __path__)
