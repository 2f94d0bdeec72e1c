"""A reduced-order gain-scheduled law (issues 26 and 27): every grid point's law designed on its
plant projected on ONE basis, the design point's balanced truncation (design.schedule.Basis,
design.reduced_order.project_active), so the N-state tables interpolate.

The fast tests use the envelope tests' tiny case (4 modes, 8 states) at single points; the slow
ones design a 6-mode (12-state) variant reduced to 8 states on a 2 x 2 grid near its design point
and run its firmware through the scheduled codegen tests' back-to-back checks."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from flutterquell.design import reduced_order, schedule, simulate, suppression
from flutterquell.design.case import load_case
from tests.envelope_helpers import TINY_CASE


def _tiny(tmp_path: Path, extra: str = "", modes: int = 4):
    src = tmp_path / "tiny-reduced-schedule.toml"
    src.write_text(TINY_CASE.replace("[shunt]\n", "[shunt]\nenabled = false\n")
                   .replace("modes = 4", f"modes = {modes}") + extra, encoding="utf-8")
    return load_case(str(src))


@pytest.fixture(scope="module")
def tiny_point(tmp_path_factory):
    """(thermal setup, single-point design, its balanced plant) of the tiny case."""
    case = _tiny(tmp_path_factory.mktemp("tiny_point"), '\n[envelope]\nschedule = "none"\n')
    setup = simulate.reduced_setup(case)
    act = suppression.design_active(setup)
    return schedule.thermal_setup(setup), act, reduced_order.balance_plant(act)


@pytest.mark.parametrize("lam, T", [(230.0, 0.0), (400.0, 5.0)])
def test_the_full_balanced_basis_reproduces_the_full_order_point_law(tiny_point, lam, T):
    """With every balanced state kept (V, W square, W V = I) the projected design is the
    full-order design in other coordinates: the LQR gain and the Kalman gain of a similar plant
    with the transformed weights are K V and W M (Riccati solutions transform congruently), so
    the same candidate is chosen, with the same closed-loop spectral radius and peak command
    (eigenvalues and the command are invariant) -- at the design point and away from it
    (lambda 400, T 5 K: another candidate weight and observer)."""
    ts, act, bal = tiny_point
    assert bal.n == act.lqr.Ad.shape[0]           # every Hankel singular value nonzero: V square
    r0, u_max = float(act.lqr.weights.r_weight), float(act.u_max)
    full = schedule.design_point(ts, lam, T, r0, u_max, None)
    red = schedule.design_point(ts, lam, T, r0, u_max, None, basis=schedule.Basis(bal.V, bal.W))
    assert (red.law, red.r_weight, red.process_noise_fraction) == (full.law, full.r_weight,
                                                                   full.process_noise_fraction)
    # round-off of two Riccati solves in different coordinates (condition of V about 1e3)
    assert red.rho_nominal == pytest.approx(full.rho_nominal, abs=1e-10)
    assert red.peak_command_ratio == pytest.approx(full.peak_command_ratio, rel=1e-8)
    V, W = bal.V, bal.W
    assert np.allclose(red.A, W @ full.A @ V, rtol=0, atol=1e-12)
    assert np.allclose(red.K, full.K @ V, rtol=0, atol=1e-9 * np.max(np.abs(full.K @ V)))
    assert np.allclose(red.M, W @ full.M, rtol=0, atol=1e-9 * np.max(np.abs(W @ full.M)))
    assert np.allclose(red.C, full.C @ V, rtol=0, atol=1e-12 * np.max(np.abs(full.C @ V)))


def test_projection_on_the_plants_own_basis_is_the_single_point_reduced_law(tiny_point):
    """At the design point the one basis is the plant's own balanced truncation, so projecting
    the plant on it (W A V, computed from the full matrices) gives the law reduce_active designs
    on the balanced model (whose unstable and stable blocks are decoupled by the Sylvester
    solution, not by the projection): the same tables to round-off. The tolerance, 1e-6 of each
    table's largest entry: W A V keeps the residual of the Sylvester decoupling, amplified by
    1 / sep(unstable, stable blocks), about 1e3 here (the fluttering pair at |z| = 1.0017, the
    stable modes at 0.999); measured 4e-8 for A, 1e-14 for B, C, 3e-10 for K, M."""
    ts, act, bal = tiny_point
    red = bal.truncate(6)
    a = reduced_order.reduce_active(act, 6, bal)
    p = reduced_order.project_active(act, red.V, red.W)
    for x, y in ((a.lqr.Ad, p.lqr.Ad), (a.lqr.Bd, p.lqr.Bd), (a.kalman.C, p.kalman.C), (a.lqr.K, p.lqr.K),
                 (a.kalman.M, p.kalman.M)):
        assert x.shape == y.shape and np.allclose(x, y, rtol=0, atol=1e-6 * np.max(np.abs(x)))


def test_a_reduced_order_is_scheduled(tmp_path):
    """order = N and "auto" with the schedule (default or written) are scheduled, without a note."""
    from flutterquell.design.case_sections import DEFAULT_SCHEDULE, active_schedule
    env = '\n[envelope]\nschedule = "scheduled"\n'
    for order in ("6", '"auto"'):
        assert active_schedule(_tiny(tmp_path, f"\n[control]\norder = {order}\n" + env)) == ("scheduled", None)
        assert active_schedule(_tiny(tmp_path, f"\n[control]\norder = {order}\n")) == (DEFAULT_SCHEDULE, None)


# ---------------------------------------------------------------------------------- slow

BOX = ('\n[envelope]\nlambda = [200.0, 260.0]\ntemperature = [0.0, 5.0]\ngrid = [2, 2]\nschedule = "scheduled"\n'
       'switch_on = false\n')
"""A 2 x 2 grid about the tiny case's design point (lambda 230, unheated), the linear choice rule
alone (the reduced basis is what these tests are of; tests/test_switch_on.py has the switch-on rule)."""


@pytest.fixture(scope="module")
def reduced_sched(tmp_path_factory):
    """The 6-mode tiny case (12 states) reduced to 8, scheduled on :data:`BOX` (about 40 s):
    (design dict, folder)."""
    from flutterquell.design import design_file
    from flutterquell.design.designer import design_case
    root = tmp_path_factory.mktemp("reduced_sched")
    d, _ = design_case(_tiny(root, "\n[control]\norder = 8\n" + BOX, modes=6), verify=False)
    folder = root / "design"
    design_file.write_folder(folder, {"design.json": design_file.dumps(d)})
    return d, folder


@pytest.mark.slow
def test_reduced_schedule_is_n_state_everywhere_and_frozen_stable(reduced_sched):
    """Every grid point's tables have 8 states; the reduction is recorded once (active.reduction,
    its Hankel singular values and bound; schedule.reduction points to it); and the interpolated
    law is stable with the FULL-order nominal plant at every point of the frozen check (the
    schedule's own verification, 5 x 5 over the grid)."""
    d, _ = reduced_sched
    s, rec = d["schedule"], d["active"]["reduction"]
    assert rec["order"] == 8 and rec["full_order"] == 12
    assert len(rec["hankel_singular_values_kept"]) == 8 - rec["n_unstable_kept"]
    assert rec["error_bound"] == pytest.approx(2 * sum(rec["hankel_singular_values_discarded"]), rel=1e-12)
    assert s["reduction"]["order"] == 8 and s["reduction"]["error_bound"] == rec["error_bound"]
    for p in s["points"]:
        A, B, K, M = (np.asarray(p[k], float) for k in "ABKM")
        assert A.shape == (8, 8) and B.shape[0] == 8 and K.shape[1] == 8 and M.shape[0] == 8
    v = s["verification"]
    assert v["points"] == 25 and v["stable"] == 25 and v["worst_spectral_radius"] < 1.0


@pytest.mark.slow
def test_auto_picks_the_order_at_the_design_point_then_schedules_it(tmp_path, monkeypatch):
    """order = "auto" with a schedule: the order is chosen first, by the single-point criteria
    (the SIL step sees no schedule), and the schedule is then designed on the chosen law's basis.
    The choice is stubbed (8 states, as if every criterion passed at 8) so the test checks the
    order of the steps, not the criteria (tests/test_reduced_order.py's auto tests)."""
    from flutterquell.design import designer
    seen = {}

    def chosen(d, setup, active, say, sil_check):
        seen["schedule_at_choice"] = "schedule" in d
        red = reduced_order.reduce_active(active, 8)
        red.reduction_json = reduced_order.to_json(red.reduction, "auto", [])
        d["active"] = designer._active_json(red, setup.rom)
        return red
    monkeypatch.setattr(designer, "_auto_order", chosen)
    d, _ = designer.design_case(_tiny(tmp_path, '\n[control]\norder = "auto"\n' + BOX, modes=6), verify=False,
                                sil_check=lambda d: (True, []))
    assert seen == {"schedule_at_choice": False}
    assert d["schedule"]["reduction"]["order"] == 8 and len(d["schedule"]["points"][0]["A"]) == 8
    assert d["active"]["reduction"]["order_setting"] == "auto"


@pytest.mark.slow
def test_reduced_grid_tables_shrink_as_the_footprint_formula_says(reduced_sched, tmp_path):
    """The grid tables of the 8-state law as the compiler lays them out (the sizes of the const
    ``<P>_G_*`` arrays in controller.o, ``nm -S``) are the manifest's grid_table_bytes and
    design.footprint's figure, and the closed-form count per point (nx (nx + m) + p ncx + m nx +
    p nx + p, the reduced C dense: ncx = nx) x 4 points x 8 bytes -- less than the 12-state
    law's at its sparsest (C on the displacement half only, ncx = 6)."""
    import shutil
    import subprocess

    from flutterquell.codegen.generate import generate
    from tests.test_codegen import CC
    d, folder = reduced_sched
    fw = generate(folder, "double", out_dir=tmp_path / "fw_double")
    man = json.loads((fw / "manifest.json").read_text())
    p, m = len(d["active"]["observer"]["sensors"]), 1
    has_d = any(np.any(np.asarray(pt["D"]) != 0) for pt in d["schedule"]["points"])
    per_point = 8 * (8 + m) + p * 8 + (p * m if has_d else 0) + m * 8 + p * 8 + p
    assert man["schedule"]["grid_table_bytes"] == 4 * per_point * 8
    assert d["schedule"]["verification"]["flash"]["tables_bytes"]["double"] == 4 * per_point * 8
    full_sparsest = 12 * (12 + m) + p * 6 + m * 12 + p * 12 + p
    assert per_point < full_sparsest
    if CC is None or shutil.which("nm") is None:
        pytest.skip("no C compiler or nm")
    obj = tmp_path / "controller.o"
    subprocess.run([CC, "-std=c99", "-O2", "-c", "controller.c", "-o", str(obj)], cwd=fw, check=True)
    rows = subprocess.run(["nm", "-S", str(obj)], capture_output=True, text=True, check=True).stdout.split()
    sizes = [int(rows[i + 1], 16) for i in range(len(rows) - 3) if "_G_" in rows[i + 3] and rows[i + 2] in "rR"]
    assert sizes and sum(sizes) == 4 * per_point * 8


# The scheduled codegen tests' back-to-back checks, on this design's firmware: compiled
# warning-free under -std=c99 -Wall -Wextra -Wpedantic -Wconversion -Werror with its test
# vectors passing, the fixed-point C bit for bit against the integer model on a moving
# operating point (tests/test_codegen_schedule.py's test, its ramp crosses this grid too), and
# double and fixed against the in-the-loop reference within their bounds.
from tests.test_codegen_schedule import (  # noqa: E402
    cffi_cache,  # noqa: F401
    sched_fw,  # noqa: F401
    test_fixed_point_follows_a_moving_operating_point_bit_for_bit as _fixed_bit_for_bit,
)


@pytest.fixture(scope="module")
def sched_dir(reduced_sched):
    return reduced_sched[1]


@pytest.mark.slow
def test_reduced_schedule_fixed_point_bit_for_bit(sched_dir, sched_fw, cffi_cache):  # noqa: F811
    _fixed_bit_for_bit(sched_dir, sched_fw, cffi_cache)


@pytest.mark.slow
@pytest.mark.parametrize("ntype", ["double", "fixed"])
def test_reduced_schedule_in_the_loop_reference(sched_dir, sched_fw, cffi_cache, ntype):  # noqa: F811
    """tests/test_codegen_schedule.py's in-the-loop check (codegen.scheduled.ScheduledReference
    against the firmware, the command within the generator's back-to-back bound, the same status
    bits at every sample) on a ramp of the scheduling inputs scaled to this grid: across its
    cells, beyond both edges, and through invalid and NaN readings."""
    import math

    from flutterquell.codegen.generate import load_design
    from flutterquell.harness.build import build
    from tests.schedule_helpers import check_reference_follows_moving_point
    design = load_design(sched_dir)[0]
    (l0, l1), (t0, t1) = [(design["schedule"][k]["lo"], design["schedule"][k]["hi"]) for k in ("lambda", "temperature")]
    check_reference_follows_moving_point(
        design, build(sched_fw[ntype], cache_dir=cffi_cache), ntype,
        lambda k: (l0 + (l1 - l0) * (-0.2 + 1.4 * k / 300), t0 + (t1 - t0) * (0.5 + 0.7 * math.sin(0.05 * k))))

@pytest.mark.slow
@pytest.mark.parametrize("ntype", ["double", "fixed"])
def test_reduced_schedule_compiles_strict_and_its_vectors_pass(sched_fw, tmp_path, ntype):  # noqa: F811
    import re

    from tests.test_codegen import CC, compile_strict_and_make_test
    if CC is None:
        pytest.skip("no C compiler")
    fw = sched_fw[ntype]
    h = next(fw.glob("fq_*_controller.h")).read_text()
    assert re.search(r"_NX \(8u\)", h)
    r = compile_strict_and_make_test(fw, tmp_path, ("controller.c", "test_runner.c"))
    assert ", 0 failed," in r.stdout, r.stdout
