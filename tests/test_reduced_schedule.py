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


# ------------------------------------------------------------------ the envelope basis


def _quadrature_gramians(A, B, C, n_w: int = 4096):
    """P and Q by the trapezoid rule over the unit circle of (e^jw I - A)^-1 B B^T (.)^* and its
    dual: an independent computation of the L2 Gramians (the integrand is smooth and periodic,
    so the rule converges geometrically; 4096 points for poles at |z| 0.8 and 1.25)."""
    n = A.shape[0]
    P, Q = np.zeros((n, n), complex), np.zeros((n, n), complex)
    for w in np.arange(n_w) * 2 * np.pi / n_w:
        R = np.linalg.inv(np.exp(1j * w) * np.eye(n) - A)
        X, Y = R @ B, C @ R
        P += X @ X.conj().T
        Q += Y.conj().T @ Y
    return (P / n_w).real, (Q / n_w).real


def test_l2_gramians_of_an_unstable_plant():
    """Zhou, Salomon & Wu's L2 Gramians: a scalar a = 2 (anti-stable) has P = b^2 / (a^2 - 1)
    = 1/3 (the anti-causal impulse response, sum of a^-2(k+1)); a 4-state plant with a stable
    pair (|z| = 0.8) and an unstable pair (|z| = 1.25), mixed by a random similarity, has the
    Gramians of the frequency integral (quadrature, to 1e-10 relative)."""
    from flutterquell.design import envelope_basis as eb
    P, Q = eb.frequency_gramians(np.array([[2.0]]), np.array([[1.0]]), np.array([[3.0]]))
    assert P[0, 0] == pytest.approx(1.0 / 3.0, rel=1e-13) and Q[0, 0] == pytest.approx(9.0 / 3.0, rel=1e-13)
    rot = lambda r, t: r * np.array([[np.cos(t), -np.sin(t)], [np.sin(t), np.cos(t)]])  # noqa: E731
    rng = np.random.default_rng(3)
    T = rng.normal(size=(4, 4)) + 3 * np.eye(4)
    A = T @ np.block([[rot(0.8, 0.7), np.zeros((2, 2))], [np.zeros((2, 2)), rot(1.25, 1.9)]]) @ np.linalg.inv(T)
    B, C = rng.normal(size=(4, 2)), rng.normal(size=(3, 4))
    P, Q = eb.frequency_gramians(A, B, C)
    Pq, Qq = _quadrature_gramians(A, B, C)
    assert np.allclose(P, Pq, rtol=0, atol=1e-10 * np.abs(Pq).max())
    assert np.allclose(Q, Qq, rtol=0, atol=1e-10 * np.abs(Qq).max())
    with pytest.raises(eb.ReductionError, match="unit circle"):
        eb.frequency_gramians(rot(1.0, 0.3), np.ones((2, 1)), np.ones((1, 2)))


@pytest.fixture(scope="module")
def tiny_gramians(tiny_point):
    """The mean L2 Gramians of the tiny case's 9 x 5 box."""
    from flutterquell.design import envelope_basis as eb
    ts, act, _ = tiny_point
    return eb.envelope_gramians(ts, act)


def test_balancing_the_envelope_gramians(tiny_point, tiny_gramians, monkeypatch):
    """The mean Gramians of the tiny case's 9 x 5 box, balanced: W V = I, W P W^T = V^T Q V =
    diag(S) (balanced, to 1e-9 of the largest), S descending; a truncation is the leading
    block; and the basis is the same when the Gramians' square-root factors change sign (the
    state signs are fixed, not LAPACK's)."""
    from flutterquell.design import envelope_basis as eb
    g, n = tiny_gramians, tiny_point[1].lqr.Ad.shape[0]
    assert g["points"] + len(g["left_out"]) == 45
    V, W, S = eb.balance_gramians(g["P"], g["Q"], n)
    assert np.allclose(W @ V, np.eye(n), rtol=0, atol=1e-9)
    # the round-off of a congruence X G X^T is at most ~ n eps |X|^2 |G| (any summation order, so
    # any BLAS threading); 10 x that is the allowance, and it is below 1e-6 of the largest value
    eps = np.finfo(float).eps
    for X, G in ((W, g["P"]), (V.T, g["Q"])):
        tol = 10 * n * eps * np.linalg.norm(X, 2) ** 2 * np.linalg.norm(G, 2)
        print("balanced to", np.abs(X @ G @ X.T - np.diag(S)).max() / S[0], "of S[0]; allowance", tol / S[0])
        assert tol < 1e-6 * S[0]
        assert np.allclose(X @ G @ X.T, np.diag(S), rtol=0, atol=tol)
    assert np.all(np.diff(S) <= 0)
    V6, W6, _ = eb.balance_gramians(g["P"], g["Q"], 6)
    assert np.allclose(V6, V[:, :6], rtol=0, atol=1e-9 * np.abs(V).max())
    assert np.allclose(W6, W[:6], rtol=0, atol=1e-9 * np.abs(W).max())
    sqrt_factor = eb._sqrt_factor
    monkeypatch.setattr(eb, "_sqrt_factor", lambda P: sqrt_factor(P) * (-1.0) ** np.arange(P.shape[0]))
    Vf, Wf, _ = eb.balance_gramians(g["P"], g["Q"], 6)
    assert np.allclose(Vf, V6, rtol=0, atol=1e-9 * np.abs(V).max())
    assert np.allclose(Wf, W6, rtol=0, atol=1e-9 * np.abs(W).max())


@pytest.fixture(scope="module")
def tiny_envelope_basis(tiny_point, tiny_gramians):
    """The tiny case's envelope basis with every state kept (V square)."""
    from flutterquell.design import envelope_basis as eb
    n = tiny_point[1].lqr.Ad.shape[0]
    V, W, _ = eb.balance_gramians(tiny_gramians["P"], tiny_gramians["Q"], n)
    return schedule.Basis(V, W)


@pytest.mark.parametrize("lam, T", [(230.0, 0.0), (400.0, 5.0)])
def test_the_full_envelope_basis_reproduces_the_full_order_point_law(tiny_point, tiny_envelope_basis, lam, T):
    """With every state of the envelope basis kept the projected design is the full-order one
    in other coordinates (as with the design point's full balanced basis, above): the same
    candidate, spectral radius and peak command, K V and W M."""
    ts, act, _ = tiny_point
    r0, u_max = float(act.lqr.weights.r_weight), float(act.u_max)
    full = schedule.design_point(ts, lam, T, r0, u_max, None)
    red = schedule.design_point(ts, lam, T, r0, u_max, None, basis=tiny_envelope_basis)
    assert (red.law, red.r_weight, red.process_noise_fraction) == (full.law, full.r_weight,
                                                                   full.process_noise_fraction)
    assert red.rho_nominal == pytest.approx(full.rho_nominal, abs=1e-10)
    assert red.peak_command_ratio == pytest.approx(full.peak_command_ratio, rel=1e-8)
    V, W = tiny_envelope_basis.V, tiny_envelope_basis.W
    assert np.allclose(red.K, full.K @ V, rtol=0, atol=1e-9 * np.max(np.abs(full.K @ V)))
    assert np.allclose(red.M, W @ full.M, rtol=0, atol=1e-9 * np.max(np.abs(W @ full.M)))


@pytest.mark.parametrize("bad", ["Envelope", "design_point", "", 1, True])
def test_bad_reduction_basis_refused(tmp_path, bad):
    from flutterquell.design.validation import CaseError
    val = f'"{bad}"' if isinstance(bad, str) else str(bad).lower()
    with pytest.raises(CaseError, match=r"control\.reduction_basis"):
        _tiny(tmp_path, f"\n[control]\norder = 6\nreduction_basis = {val}\n")


def test_a_reduced_order_is_scheduled(tmp_path):
    """order = N and "auto" with the schedule (default or written) are scheduled, without a note."""
    from flutterquell.design.case_sections import DEFAULT_SCHEDULE, active_schedule
    env = '\n[envelope]\nschedule = "scheduled"\n'
    for order in ("6", '"auto"'):
        assert active_schedule(_tiny(tmp_path, f"\n[control]\norder = {order}\n" + env)) == ("scheduled", None)
        assert active_schedule(_tiny(tmp_path, f"\n[control]\norder = {order}\n")) == (DEFAULT_SCHEDULE, None)


# ---------------------------------------------------------------------------------- slow

BOX = '\n[envelope]\nlambda = [200.0, 260.0]\ntemperature = [0.0, 5.0]\ngrid = [2, 2]\nschedule = "scheduled"\n'
"""A 2 x 2 grid about the tiny case's design point (lambda 230, unheated)."""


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


@pytest.mark.slow
def test_the_envelope_basis_covers_the_box_at_least_as_well_as_the_design_point_basis(tmp_path):
    """The 6-mode tiny case (12 states) reduced to 8 on its default box (lambda 115..460, T
    0..31.5 K = 1.6 x buckling) with a 3 x 3 grid, on either basis: the envelope basis's
    schedule is stable at more frozen points (measured 40 of 81 against the design-point
    basis's 31; full order 74) and is within authority at no fewer grid points (7 of 9 against
    6; full order 9), and it records its own singular values (12 of them, 8 kept), the box and
    no a-priori bound. Two schedule designs: about 80 s."""
    from flutterquell.design.designer import design_case
    env = '\n[envelope]\ngrid = [3, 3]\nschedule = "scheduled"\n'
    out = {}
    for basis in ("envelope", "design-point"):
        case = _tiny(tmp_path, f'\n[control]\norder = 8\nreduction_basis = "{basis}"\n' + env, modes=6)
        out[basis] = design_case(case, verify=False)[0]["schedule"]
    e, p = out["envelope"], out["design-point"]
    assert e["reduction"]["basis_kind"] == "envelope" and p["reduction"]["basis_kind"] == "design-point"
    rec = e["reduction"]
    assert len(rec["singular_values_kept"]) == 8 and len(rec["singular_values_discarded"]) == 4
    assert rec["error_bound"] is None and rec["basis_points"] == 45
    assert rec["basis_lambda"] == pytest.approx([115.0, 460.0]) and rec["basis_temperature"][0] == 0.0
    # strictly more: a basis that fell back to the design point's would give the same count
    assert e["verification"]["stable"] > p["verification"]["stable"]
    assert sum(q["within_authority"] for q in e["points"]) >= sum(q["within_authority"] for q in p["points"])
