"""A tiny design folder for the envelope and campaign tests, and a real local Dask cluster.

The tiny case: the paper's laminate on a 6 x 6 mesh, one centred 2 x 2-element patch, the
four lowest modes, lambda = 230 (just above the 4-mode model's boundary, 221) and short
scenarios (switch-on at 0.25 s, end at 0.4 s): a sample takes a few seconds.
"""
from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path
from flutterquell.workflow import switch_on_runner

import pytest

TINY_CASE = """
name = "tiny-envelope"
description = "test case: paper laminate, 6 x 6 mesh, one patch, 4 modes, short scenarios"
[panel]
length = 0.3
width = 0.3
boundary = "simply-supported"
inplane = "immovable"
[laminate]
material = "graphite-epoxy"
angles_deg = [45, -45, 90, 0, 0, 90, -45, 45]
ply_thickness = 0.000125
[mesh]
nx = 6
ny = 6
[flow]
lambda = 230.0
mu_over_mach = 0.01
[thermal]
distribution = "none"
[[patch]]
name = "p1"
material = "pzt-5a4e"
thickness = 0.0005
side = "bottom"
elements = [[2, 2], [3, 2], [2, 3], [3, 3]]
[reduction]
modes = 4
[simulation]
t_on = 0.25
t_end = 0.4
[shunt]
allow_fragile = true        # the single patch's shunt is fragile at the tolerance corners
schedule = false            # the scheduled shunts' region leaves out this design point (lambda 230, flat),
                            # which makes the design active-only; tests/test_shunt_schedule.py covers them
"""

FAST_SPEC = """
[run]
scenarios = ["active"]
time_scale = 0.6
"""


def make_tiny(folder: Path) -> Path:
    """Design (no verification) and generate the double firmware of the tiny case in ``folder``,
    with the single-point law (``[envelope] schedule = "none"``: the envelope and campaign
    machinery tests need a design in seconds; :func:`make_tiny_scheduled` is the default law)."""
    from tests.helpers import SINGLE_POINT
    from flutterquell.codegen.generate import main_codegen
    from flutterquell.design import design_file
    from flutterquell.design.case import load_case
    from flutterquell.design.designer import design_case
    folder.mkdir(parents=True, exist_ok=True)
    src = folder.parent / f"{folder.name}-tiny.toml"
    src.write_text(TINY_CASE + SINGLE_POINT, encoding="utf-8")
    d, _ = design_case(load_case(src), verify=False, switch_on_runner=switch_on_runner)
    design_file.write_folder(folder, {"design.json": design_file.dumps(d)})
    main_codegen(folder, "double", None)
    return folder


TINY_SCHEDULED = ('\n[envelope]\nlambda = [115.0, 460.0]\ngrid = [3, 2]\nschedule = "scheduled"\n'
                  'switch_on = false\n')
"""The tiny case scheduled on a 3 x 2 grid over lambda 115..460 (0.5..2 x its 230) and T 0..1.6 x
buckling (the default, design.schedule.BOX_T_FACTOR; tests/test_schedule.py's ``tiny_scheduled``),
with the linear choice rule alone (``switch_on = false``: the machinery tests need the design fast;
the switch-on criterion's own tests are tests/test_switch_on.py)."""


def make_tiny_scheduled(folder: Path, numeric_type: str = "double") -> Path:
    """Design the tiny case gain-scheduled (:data:`TINY_SCHEDULED`, no verification; about two
    minutes) and generate its firmware in ``folder``."""
    from flutterquell.codegen.generate import main_codegen
    from flutterquell.design import design_file
    from flutterquell.design.case import load_case
    from flutterquell.design.designer import design_case
    folder.mkdir(parents=True, exist_ok=True)
    src = folder.parent / f"{folder.name}-tiny-scheduled.toml"
    src.write_text(TINY_CASE + TINY_SCHEDULED, encoding="utf-8")
    d, _ = design_case(load_case(src), verify=False, switch_on_runner=switch_on_runner)
    design_file.write_folder(folder, {"design.json": design_file.dumps(d)})
    main_codegen(folder, numeric_type, None)
    return folder


def env() -> dict:
    e = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
    e["PYTHONPATH"] = os.pathsep.join([str(Path(__file__).resolve().parent.parent), e.get("PYTHONPATH", "")])
    return e


class ExternalCluster:
    """``dask scheduler`` and N ``dask worker`` processes on localhost (real processes)."""

    def __init__(self, tmp: Path, n_workers: int = 2, worker_env: list | None = None):
        """``worker_env[i]``: extra environment of worker i (another numeric environment)."""
        self.file = tmp / "scheduler.json"
        self.procs = []
        self.workers = []
        self.procs.append(self._spawn([sys.executable, "-m", "distributed.cli.dask_scheduler", "--port", "0",
                                       "--no-dashboard", "--scheduler-file", str(self.file)], tmp / "scheduler.log"))
        t0 = time.time()
        while not self.file.is_file():
            if time.time() - t0 > 60:
                raise RuntimeError("dask scheduler did not start")
            time.sleep(0.2)
        import json
        self.address = json.loads(self.file.read_text())["address"]
        for i in range(n_workers):
            w = self._spawn([sys.executable, "-m", "distributed.cli.dask_worker", "--scheduler-file", str(self.file),
                             "--nthreads", "1", "--nworkers", "1", "--no-dashboard", "--name", f"w{i}"],
                            tmp / f"worker{i}.log", (worker_env or [{}] * n_workers)[i])
            self.workers.append(w)
            self.procs.append(w)
        from distributed import Client
        with Client(self.address, timeout="30s") as c:
            c.wait_for_workers(n_workers, timeout=60)

    @staticmethod
    def _spawn(cmd, log, extra=None):
        return subprocess.Popen(cmd, stdout=open(log, "w"), stderr=subprocess.STDOUT, env={**env(), **(extra or {})},
                                start_new_session=True)

    def kill_worker(self, i: int) -> None:
        """SIGKILL worker ``i`` and its nanny (its whole process group)."""
        import signal
        os.killpg(self.workers[i].pid, signal.SIGKILL)
        self.workers[i].wait(timeout=30)

    def close(self) -> None:
        import signal
        for p in reversed(self.procs):
            if p.poll() is None:
                try:
                    os.killpg(p.pid, signal.SIGTERM)
                except ProcessLookupError:
                    pass
        for p in self.procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)



@pytest.fixture(scope="session")
def tiny_dir(tmp_path_factory):
    return make_tiny(tmp_path_factory.mktemp("tiny_envelope"))
