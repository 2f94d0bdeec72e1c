"""The C LQG law of the compiled loop (harness/plant/lqg_law.py, csrc/fq_lqg.c) against the
design's ActiveLaw: the same four lines, each sum in index order instead of BLAS's order.

Tolerance: a sum of at most n = 42 products differs by at most n eps |a||b| between orders
(eps = 2.2e-16), 1e-14 of the term sizes per step; over 10^4 law periods without any
contraction that grows to 1e-10 of the signal at most: every comparison below is held to that.
"""
from __future__ import annotations

import numpy as np
import pytest
from flutterquell.design.control_law import ActiveLaw
from flutterquell.harness.plant import cloop
from flutterquell.harness.plant.lqg_law import LQGLaw

BOUND = 1e-10


def _matrices(rng, n=12, p=2, m=2):
    A = rng.normal(size=(n, n))
    A *= 0.9 / max(abs(np.linalg.eigvals(A)))
    return (rng.normal(size=(m, n)), 0.3 * rng.normal(size=(n, p)), A, rng.normal(size=(n, m)),
            rng.normal(size=(p, n)), 0.1 * rng.normal(size=(p, m)), rng.normal(size=p))


def test_the_c_step_is_the_active_law_step_including_saturation_and_fault():
    """Stepped through the loop module's function pointers: the commands equal ActiveLaw's to
    the bound, saturate at u_max on the same samples, and a NaN reading zeroes the state and the
    command (ActiveLaw's fault), after which both restart from zero."""
    rng = np.random.default_rng(7)
    K, M, A, B, C, D, y0 = _matrices(rng)
    ref, lq = ActiveLaw(K, M, A, B, C, D, 0.5, y0), LQGLaw.of(ActiveLaw(K, M, A, B, C, D, 0.5, y0))
    mod = cloop._ideal_module()
    ffi, keep = mod.ffi, []
    law = lq.bind(ffi, mod.lib, keep)
    law.reset(law.ctx)
    out = np.zeros(2)
    yin = np.zeros(2)
    py = lambda a: ffi.cast("double *", ffi.from_buffer(a))      # noqa: E731
    saturated = 0
    for k in range(400):
        yin[:] = 3.0 * rng.normal(size=2) if k != 200 else [np.nan, 0.0]
        law.step(law.ctx, py(yin), py(out))
        u = ref.step(yin)
        assert np.all(np.abs(out - u) <= BOUND * max(1.0, np.max(np.abs(u)))), k
        assert np.all(np.abs(out) <= 0.5)
        saturated += int(np.any(np.abs(u) == 0.5))     # exact: np.clip returns the bound itself
        if k == 200:
            assert ref.fault and np.all(out == 0.0)
    assert saturated > 10                       # the clip was exercised
    # a law whose matrices do not fit is refused before C reads them
    with pytest.raises(ValueError, match=r"LQGLaw: M has shape \(12, 3\), expected \(12, 2\)"):
        LQGLaw.of(ActiveLaw(K, np.zeros((12, 3)), A, B, C, D, 0.5, y0))


def test_a_saturated_switch_on_run_in_c_is_the_python_laws_run():
    """paper-single at (470, 15 K): 1 s of the design's law switched on saturated into the
    limit cycle, as the switch-on criterion runs it; the C law and the Python callback give the
    same verdict, and histories within the bound of the largest amplitude."""
    from flutterquell.design import schedule, simulate, suppression
    from flutterquell.design.case import load_case
    from flutterquell.harness import cluster, engine
    setup = simulate.reduced_setup(load_case("paper-single"))
    act = suppression.design_active(setup)
    sp = schedule.at_point(schedule.thermal_setup(setup), 470.0, 15.0)
    sc = suppression.scenario(sp, act.Ts)
    runs = [{"setup": sp, "Ts": act.Ts, "t_on": sc.t_on, "t_end": sc.t_end}]
    law = act.law()
    law.u_max = float(act.u_max)
    with cluster.single_thread():
        (op, rp), = engine.run_outcomes("active", runs, laws=[law], sensors=act.sensors)
        (oc, rc), = engine.run_outcomes("active", runs, laws=[LQGLaw.of(law)], sensors=act.sensors)
    assert op["state"] == oc["state"]
    scale = float(np.max(np.abs(rp.w_over_h)))
    assert np.max(np.abs(np.asarray(rp.w_over_h) - np.asarray(rc.w_over_h))) <= BOUND * scale
    assert np.max(np.abs(np.asarray(rp.command) - np.asarray(rc.command))) <= BOUND
    assert oc["amplitude_w_over_h"] == pytest.approx(op["amplitude_w_over_h"], rel=BOUND)
