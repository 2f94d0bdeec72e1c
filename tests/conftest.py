"""Fixtures of the unit and physics tests (builders live in tests/helpers.py)."""
from __future__ import annotations

import os

import pytest

# every test measures the firmware anew (harness/firmware_eval.py keeps evaluations by content;
# a test that injects a broken tool must not read an earlier run's record): the cache's own
# test turns it on with its own folder
os.environ.setdefault("FLUTTERQUELL_FIRMWARE_CACHE", "0")

from tests.helpers import isotropic_case


@pytest.fixture(scope="session")
def iso_ss_model():
    from flutterquell.design.model import build
    return build(isotropic_case(12))
