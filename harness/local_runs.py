"""Closed-loop runs split over this machine's cores, for the design's own runs.

The schedule's switch-on criterion (:mod:`design.switch_on`) asks for batches of saturated
runs, one batch at a time; its candidate laws run in C (:mod:`harness.plant.lqg_law`).
:func:`run_outcomes` cuts each batch into contiguous parts, one per
worker process, and steps each part with :func:`harness.engine.run_outcomes` on one BLAS
thread (:func:`harness.cluster.single_thread`). A run's numbers do not depend on the runs it is
batched with (the batched kernel's contract), nor on the process, so the outcomes are the same
bits as one batch in one process; only the wall time changes.

The pool (stdlib :mod:`concurrent.futures`, spawned processes: no forked BLAS threads) starts
on the first batch of two runs or more and lives until the process exits. Its size is the cores
this process may use, or ``FLUTTERQUELL_RUN_WORKERS`` (1: every batch in this process).
"""
from __future__ import annotations

import atexit
import concurrent.futures as futures
import multiprocessing
import os
import signal

from .cluster import single_thread

WORKERS_ENV = "FLUTTERQUELL_RUN_WORKERS"
_pool: tuple | None = None          # (size, executor)


def workers() -> int:
    """Worker processes: ``FLUTTERQUELL_RUN_WORKERS``, else the cores this process may use."""
    raw = os.environ.get(WORKERS_ENV, "").strip()
    if raw:
        try:
            n = int(raw)
        except ValueError:
            n = 0
        if n < 1:
            raise ValueError(f"{WORKERS_ENV}: must be a whole number >= 1, got {raw!r}")
        return n
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except AttributeError:                       # not on Linux
        return max(1, os.cpu_count() or 1)


def _executor(n: int) -> futures.ProcessPoolExecutor:
    global _pool
    if _pool is None or _pool[0] != n:
        if _pool is not None:
            _pool[1].shutdown(cancel_futures=True)
        _pool = (n, futures.ProcessPoolExecutor(n, mp_context=multiprocessing.get_context("spawn"),
                                                initializer=_quiet_worker))
    return _pool[1]


def _quiet_worker() -> None:
    """A worker leaves Ctrl-C to the main process (which stops the design with one message and
    shuts the pool down): no traceback from each worker."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


@atexit.register
def _close() -> None:
    if _pool is not None:
        _pool[1].shutdown(cancel_futures=True)


def _part(mode: str, runs: list, laws, sensors) -> list:
    """The outcomes of one part, in this process, on one BLAS thread."""
    from .engine import run_outcomes as run
    with single_thread():
        return [o for o, _ in run(mode, runs, sensors=sensors, **({} if laws is None else {"laws": laws}))]


def _in_c(law):
    """An :class:`design.control_law.ActiveLaw` as the C law of the loop
    (:class:`harness.plant.lqg_law.LQGLaw`: the same arithmetic, no Python call per period);
    any other law as it is."""
    from flutterquell.design.control_law import ActiveLaw

    from .plant.lqg_law import LQGLaw
    return LQGLaw.of(law) if type(law) is ActiveLaw else law


def run_outcomes(mode: str, runs: list, laws, sensors) -> list:
    """``[outcome]`` of ``runs`` (:data:`design.switch_on.Runner`), the batch cut over
    :func:`workers` processes; the same outcomes as one :func:`harness.engine.run_outcomes`
    batch. An :class:`design.control_law.ActiveLaw` runs as its C law (:func:`_in_c`). An
    exception of a part (e.g. :class:`design.response.ResponseBug`) is raised here."""
    laws = None if laws is None else [_in_c(lw) for lw in laws]
    n = min(workers(), len(runs))
    if n <= 1:
        return _part(mode, runs, laws, sensors)
    cuts = [len(runs) * k // n for k in range(n + 1)]
    ex = _executor(n)
    jobs = [ex.submit(_part, mode, runs[a:b], None if laws is None else laws[a:b], sensors)
            for a, b in zip(cuts[:-1], cuts[1:])]
    out: list = []
    for j in jobs:
        out += j.result()
    return out
