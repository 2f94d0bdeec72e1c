"""Dask execution for envelopes and campaigns: the client, and the design shipped to the workers.

Without an address, a local cluster on this machine's cores (processes, one thread each, no
configuration, no dashboard). With ``tcp://host:8786``, an existing cluster (any started with
``dask scheduler`` / ``dask worker`` or dask-jobqueue); an unreachable address is a
:class:`ClusterError` within :data:`CONNECT_TIMEOUT_S`.

Every task runs with its BLAS/OpenMP thread pools limited to one thread (:func:`single_thread`,
threadpoolctl), wherever it runs: in a local worker (also started with :data:`SINGLE_THREAD`), in
a remote worker whatever its environment, or in the main process. A multi-threaded BLAS sums in
another order, and in a saturated or chaotic loop those last bits grow into another verdict;
pinned, a point's outcome is the same bits in every layout.

The design and the firmware sources travel to the workers as a payload (a dict of texts,
hashed): a worker writes them to its cache and builds the firmware there once
(:func:`harness.build.build` caches by content), so remote workers need no shared disk.
"""
from __future__ import annotations

import contextlib
import functools
import hashlib
import json
import os
import tempfile
import warnings
from pathlib import Path

CONNECT_TIMEOUT_S = 5.0
"""Seconds to reach a scheduler before giving up (the contract is an error within 10 s)."""

FIRMWARE_FILES = ("controller.c", "controller.h", "shunt.c", "shunt.h", "fq_util.h", "manifest.json")
SINGLE_THREAD = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


@contextlib.contextmanager
def single_thread():
    """BLAS and OpenMP pools limited to one thread for the block (threadpoolctl; restored after):
    the arithmetic of a single-threaded Dask worker, in any process."""
    from threadpoolctl import threadpool_limits
    with threadpool_limits(limits=1):
        yield


def pinned(f):
    """``f`` run under :func:`single_thread` (the decorator of every Dask task)."""
    @functools.wraps(f)
    def run(*a, **kw):
        with single_thread():
            return f(*a, **kw)
    return run


class ClusterError(ValueError):
    """The Dask scheduler cannot be reached (bad input: the address)."""


@contextlib.contextmanager
def client(scheduler: str | None = None, n_workers: int | None = None):
    """A ``distributed.Client``: to ``scheduler`` or to a new local cluster (closed on exit)."""
    import logging

    import dask
    from distributed import Client, LocalCluster
    for name in ("distributed", "distributed.nanny", "distributed.scheduler", "distributed.worker"):
        logging.getLogger(name).setLevel(logging.ERROR)
    if scheduler:
        try:
            c = Client(scheduler, timeout=f"{CONNECT_TIMEOUT_S}s")
        except (OSError, TimeoutError, ValueError) as e:
            raise ClusterError(f"--scheduler {scheduler}: unreachable within {CONNECT_TIMEOUT_S:g} s "
                               f"({type(e).__name__}: {e})") from None
        try:
            yield c
        finally:
            c.close()
        return
    n = n_workers or os.cpu_count() or 1
    with dask.config.set({"distributed.nanny.pre-spawn-environ": SINGLE_THREAD,
                          "distributed.worker.daemon": False}), warnings.catch_warnings():
        # a second local cluster on this machine (an envelope while a campaign runs) finds the
        # scheduler's HTTP port taken and moves to another one: nothing for the user to do
        warnings.filterwarnings("ignore", message="Port .* is already in use", category=UserWarning)
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                               silence_logs=logging.ERROR)
    c = Client(cluster)
    try:
        yield c
    finally:
        c.close()
        cluster.close()


def payload(folder) -> dict:
    """design.json and the firmware sources of ``folder`` as texts, with their sha256."""
    folder = Path(folder)
    fw = folder / "firmware"
    try:                                       # a one-law firmware lacks the other law's files
        from .build import law_files
        srcs, hdrs = law_files(json.loads((fw / "manifest.json").read_text(encoding="utf-8")))
        needed = (*srcs, *hdrs, "manifest.json")
    except (OSError, ValueError):
        needed = FIRMWARE_FILES
    missing = [n for n in needed if not (fw / n).is_file()]
    if missing:
        raise FileNotFoundError(2, f"no firmware (missing {missing[0]}; run flutterquell codegen {folder})",
                                str(fw))
    names = list(needed)
    try:                                       # the prefixed headers and whatever else it lists
        listed = json.loads((fw / "manifest.json").read_text(encoding="utf-8")).get("files", [])
    except (OSError, ValueError):
        listed = []
    names += [n for n in listed if n not in names and "/" not in n and (fw / n).is_file()]
    files = {n: (fw / n).read_text(encoding="utf-8") for n in names}
    design = (folder / "design.json").read_text(encoding="utf-8")
    h = hashlib.sha256(design.encode())
    for n in names:
        h.update(n.encode() + b"\0" + files[n].encode())
    return {"design": design, "firmware": files, "sha256": h.hexdigest()}


_WORKER_CACHE: dict = {}


@pinned
def materialise(p: dict):
    """On a worker: (nominal, firmware module) of a payload, built once per process (pinned:
    the nominal model is the same bits in every process)."""
    key = p["sha256"]
    if key not in _WORKER_CACHE:
        from . import operating_point
        root = Path(tempfile.gettempdir()) / f"flutterquell-payload-{key[:16]}"
        fw = _built(root / "firmware", p["firmware"])
        design = json.loads(p["design"])
        nominal = operating_point.load_nominal(root, design)
        _WORKER_CACHE[key] = (nominal, fw)
    return _WORKER_CACHE[key]


def materialise_firmware(p: dict):
    """On a worker: the built firmware of a firmware payload ({"firmware": {name: text},
    "sha256"}, e.g. :func:`harness.fixed_gain.payload`), built once per process."""
    key = "firmware-" + p["sha256"]
    if key not in _WORKER_CACHE:
        root = Path(tempfile.gettempdir()) / f"flutterquell-payload-{p['sha256'][:16]}"
        _WORKER_CACHE[key] = _built(root / "firmware", p["firmware"])
    return _WORKER_CACHE[key]


def _built(fw: Path, files: dict):
    """Write ``files`` into ``fw`` (each file atomically, unchanged ones kept) and build it."""
    from . import build
    fw.mkdir(parents=True, exist_ok=True)
    for n, text in files.items():
        if not (fw / n).is_file() or (fw / n).read_text(encoding="utf-8") != text:
            tmp = fw / f".{n}.{os.getpid()}"
            tmp.write_text(text, encoding="utf-8")
            os.replace(tmp, fw / n)
    return build.build(fw)


def worker_name() -> str:
    """The name of the Dask worker running this task ("local" outside Dask)."""
    try:
        from distributed import get_worker
        return str(get_worker().name)
    except (ImportError, ValueError):
        return "local"
