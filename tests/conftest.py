"""Fixtures of the unit and physics tests (builders live in tests/helpers.py)."""
from __future__ import annotations

import pytest

from tests.helpers import isotropic_case


@pytest.fixture(scope="session")
def iso_ss_model():
    from flutterquell.design.model import build
    return build(isotropic_case(12))
