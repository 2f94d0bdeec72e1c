"""SIL suite options: run the scenarios on your own case or design folder.

    pytest sil_tests                        # the built-in paper cases (committed firmware)
    pytest sil_tests --case my.toml         # design + generate + SIL for a case file
    pytest sil_tests --design DIR           # a design folder (design.json [+ firmware/])
    pytest sil_tests --junitxml=sil.xml     # JUnit XML for your CI
"""
from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
BUILTIN = ROOT / "firmware_c" / "generated"
DEFAULT_CASES = ("paper-single", "paper-dual", "paper-thermal-20", "paper-thermal-30")


def pytest_addoption(parser):
    g = parser.getgroup("flutterquell SIL")
    g.addoption("--case", action="append", default=[], help="case file or built-in name to design and test")
    g.addoption("--design", action="append", default=[], help="design folder (design.json, firmware/)")
    g.addoption("--sil-quick", action="store_true", help="only the nominal scenarios")
    g.addoption("--engine", choices=("c", "python"), default="c",
                help="loop engine of the scenarios: c = compiled loop (default), python = numpy loop "
                     "(both step the compiled plant)")


def _design_dirs(config, tmp_factory):
    dirs = [Path(d) for d in config.getoption("--design")]
    for spec in config.getoption("--case"):
        from flutterquell.workflow import design_and_generate
        out = tmp_factory.mktemp("sil-case")
        design_and_generate(spec, out)
        dirs.append(out)
    if not dirs:
        dirs = [BUILTIN / c for c in DEFAULT_CASES if (BUILTIN / c / "design.json").is_file()]
    return dirs


def pytest_generate_tests(metafunc):
    if "design_dir" in metafunc.fixturenames:
        # resolved lazily in the fixture; here only the ids
        specs = metafunc.config.getoption("--design") + metafunc.config.getoption("--case")
        ids = specs or [c for c in DEFAULT_CASES if (BUILTIN / c / "design.json").is_file()]
        metafunc.parametrize("design_spec", ids, scope="module")


@pytest.fixture(scope="module")
def design_dir(design_spec, request, tmp_path_factory):
    cfg = request.config
    if design_spec in cfg.getoption("--design"):
        return Path(design_spec)
    if design_spec in cfg.getoption("--case"):
        from flutterquell.workflow import design_and_generate
        out = tmp_path_factory.mktemp("sil-case")
        design_and_generate(design_spec, out)
        return out
    return BUILTIN / design_spec
