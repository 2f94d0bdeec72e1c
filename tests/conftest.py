"""Fixtures of the unit and physics tests (builders live in tests/helpers.py)."""
from __future__ import annotations

import os
import shutil
from pathlib import Path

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


@pytest.fixture(scope="session")
def paper_dual_run(tmp_path_factory) -> Path:
    """paper-dual's run folder as ``flutterquell analyze paper-dual --out D`` then ``flutterquell
    design paper-dual --out D`` write it (analysis.json, the verified design.json and its
    design_verification.npz; about 80 s of CPU): made once per test session and, under
    pytest-xdist, once for all workers (the first makes it under a file lock, the others wait
    for it and read it). test_design, test_report and test_reproducible read it; read only
    (copy it to write into it). The case is paper-dual with ``[envelope] schedule = "none"``
    (tests.helpers.SINGLE_POINT): its readers check the single-point law (the paper's claims, its
    verification, the committed design's single-point part), and the default scheduled design
    takes minutes more; the scheduled law's tests are in test_schedule*.py."""
    worker = os.environ.get("PYTEST_XDIST_WORKER")
    root = tmp_path_factory.getbasetemp()
    root = root.parent if worker else root          # pytest-N/: shared by the workers of one session
    done = root / "paper-dual-run"
    with _file_lock(root / "paper-dual-run.lock"):
        if not (done / "design.json").is_file():
            from flutterquell.cli import main
            tmp = root / f".paper-dual-run.{os.getpid()}"
            shutil.rmtree(tmp, ignore_errors=True)
            from tests.helpers import single_point_file
            case = str(single_point_file("paper-dual", root))   # the single-point law (below)
            assert main(["analyze", case, "--out", str(tmp)]) == 0
            assert main(["design", case, "--out", str(tmp)]) == 0
            try:
                os.replace(tmp, done)
            except OSError:                         # another worker put it there first (no fcntl)
                shutil.rmtree(tmp, ignore_errors=True)
    return done


class _file_lock:
    """An exclusive advisory lock on ``path`` (``fcntl.flock``; the lock is released when the
    file closes, also if the process dies). Without fcntl (Windows) no lock: each worker
    then makes its own folder under its own name, which os.replace settles."""

    def __init__(self, path: Path):
        self.path = path

    def __enter__(self):
        self.f = open(self.path, "a+")
        try:
            import fcntl
            fcntl.flock(self.f.fileno(), fcntl.LOCK_EX)
        except ImportError:
            pass
        return self

    def __exit__(self, *exc):
        self.f.close()
