"""The same envelope point, the same verdict, whatever the worker/thread layout (session 8).

A multi-threaded BLAS sums in another order than a single-threaded one; at a chaotic point
(paper-dual at lambda 725, 29.9 K: the heated panel hops between its wells) the last-bit
difference grows to an O(1) difference of the response within the window (measured: a
1.21 h and a 0.69 h residual, 2.8 h apart at one sample). Pinned (harness.cluster.pinned) the
main process computes the bits a Dask worker computes, so the tolerance is zero.
"""
from pathlib import Path

import pytest

from flutterquell.harness import cluster, envelope

DUAL = Path(__file__).resolve().parents[1] / "firmware_c" / "generated" / "paper-dual"
POINT = (725.0, 29.935509293182676)       # the envelope's (725, 29.9 K) node of paper-dual


def _threads() -> int:
    from threadpoolctl import threadpool_info
    return max([i["num_threads"] for i in threadpool_info()] or [1])


@pytest.mark.slow
def test_a_chaotic_point_has_one_verdict_in_the_main_process_and_in_a_worker():
    if _threads() == 1:
        pytest.skip("a one-thread BLAS in this process: no other layout to compare")
    p = cluster.payload(DUAL)
    here = envelope.points_outcomes(p, [POINT], modes=("uncontrolled", "active"))[0]
    with cluster.client(n_workers=1) as c:
        there = c.submit(envelope.points_outcomes, p, [POINT], 1.0, ("uncontrolled", "active"), pure=False).result()[0]
    assert [r["mode"] for r in here] == [r["mode"] for r in there]
    for a, b in zip(here, there):
        # exact: pinned, both processes run the same single-threaded arithmetic (same bits)
        assert (a["state"], a["amplitude_w_over_h"], a.get("within_authority")) == \
               (b["state"], b["amplitude_w_over_h"], b.get("within_authority")), a["mode"]
