"""Reduced-order active laws: discrete balanced truncation (design/balanced.py) and ``[control] order``."""
from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg as la

from flutterquell.design import balanced
from flutterquell.design.case_sections import section
from flutterquell.design.validation import CaseError


def _system(seed: int = 3, n: int = 6, unstable: bool = False):
    """A random stable discrete system (poles inside |z| < 0.9), optionally with one pole at 1.2."""
    rng = np.random.default_rng(seed)
    Q, _ = np.linalg.qr(rng.standard_normal((n, n)))
    poles = np.linspace(-0.85, 0.85, n)
    if unstable:
        poles[0] = 1.2
    A = Q @ np.diag(poles) @ Q.T
    return A, rng.standard_normal((n, 2)), rng.standard_normal((2, n)), rng.standard_normal((2, 2))


def _response(A, B, C, D, w):
    return C @ np.linalg.solve(np.exp(1j * w) * np.eye(A.shape[0]) - A, B) + D


def test_first_order_hsv_closed_form():
    # x+ = a x + b u, y = c x: P = b^2 / (1 - a^2), Q = c^2 / (1 - a^2), sigma = |b c| / (1 - a^2)
    a, b, c = 0.7, 2.0, -0.5
    s = balanced.hankel_singular_values(np.array([[a]]), np.array([[b]]), np.array([[c]]))
    assert s[0] == pytest.approx(abs(b * c) / (1 - a * a), rel=1e-12)


def test_hsv_against_direct_hankel_matrix():
    """The HSVs are the singular values of the (infinite) Hankel matrix of Markov parameters
    C A^(i+j) B: a 200 x 200 block truncation is exact to rounding for poles |z| <= 0.85."""
    A, B, C, D = _system()
    N = 200
    mk = [C @ np.linalg.matrix_power(A, k) @ B for k in range(2 * N)]
    H = np.block([[mk[i + j] for j in range(N)] for i in range(N)])
    direct = la.svdvals(H)[:A.shape[0]]
    b = balanced.balance(A, B, C, D)
    assert np.allclose(b.hsv, direct, rtol=1e-8)
    assert np.allclose(balanced.hankel_singular_values(A, B, C), direct, rtol=1e-8)


@pytest.mark.parametrize("r", [1, 2, 3, 4, 5])
def test_truncation_error_within_twice_the_discarded_sum(r):
    A, B, C, D = _system()
    red = balanced.balance(A, B, C, D).truncate(r)
    err = max(la.svdvals(_response(A, B, C, D, w) - _response(red.A, red.B, red.C, red.D, w))[0]
              for w in np.linspace(0, np.pi, 2001))
    assert err <= red.error_bound * (1 + 1e-9)
    # and the bound is not vacuous: the error is at least the first discarded HSV (lower bound)
    assert err >= red.hsv_discarded[0] * (1 - 1e-6)
    assert np.max(np.abs(np.linalg.eigvals(red.A))) < 1.0          # balanced truncation keeps stability


def test_full_order_is_exact_and_unstable_part_kept():
    A, B, C, D = _system(unstable=True)
    b = balanced.balance(A, B, C, D)
    assert b.n_unstable == 1
    full = b.truncate(b.n)
    for w in (0.1, 1.0, 3.0):
        assert np.allclose(_response(full.A, full.B, full.C, full.D, w), _response(A, B, C, D, w), rtol=1e-9)
    red = b.truncate(3)
    ev = np.linalg.eigvals(red.A)
    assert np.any(np.isclose(ev, 1.2, rtol=1e-10))                 # the unstable pole is kept exactly
    # the stable part's error obeys the bound (the unstable part is identical)
    err = max(la.svdvals(_response(A, B, C, D, w) - _response(red.A, red.B, red.C, red.D, w))[0]
              for w in np.linspace(0, np.pi, 2001))
    assert err <= red.error_bound * (1 + 1e-9)
    with pytest.raises(balanced.ReductionError, match="order 0"):
        b.truncate(0)


def test_projections_are_biorthogonal():
    A, B, C, D = _system(unstable=True)
    red = balanced.balance(A, B, C, D).truncate(4)
    assert np.allclose(red.W @ red.V, np.eye(4), atol=1e-10)
    assert np.allclose(red.W @ A @ red.V, red.A, atol=1e-10)


class _Case:
    source = "test.toml"

    def __init__(self, order):
        self.extra = {"control": {"order": order}}


@pytest.mark.parametrize("bad", [0, -2, 1.5, "half", True, [12], 10 ** 6, "FULL"])
def test_bad_order_refused(bad):
    with pytest.raises(CaseError, match=r"control\.order: must be 'full', 'auto' or a number of states"):
        section(_Case(bad), "control")


@pytest.mark.parametrize("good", ["full", "auto", 12])
def test_good_order_accepted(good):
    assert section(_Case(good), "control").order == good


def test_default_order_is_full():
    assert section(_Case("full"), "control").order == "full"
    c = _Case("full")
    c.extra = {}
    assert section(c, "control").order == "full"


def test_margins_kept_rule():
    from flutterquell.design.reduced_order import margins_kept
    full = {"stable": True, "gain_up_db": 6.0, "gain_down_db": 20.0, "phase_deg": 40.0, "delay_samples": 3}
    assert margins_kept(full, dict(full))[0]
    assert not margins_kept(full, {**full, "phase_deg": 30.0})[0]
    assert margins_kept(full, {**full, "delay_samples": 2})[0]           # floor(0.95 x 3) = 2
    assert not margins_kept(full, {**full, "delay_samples": 1})[0]
    assert margins_kept(full, {**full, "gain_up_db": None})[0]          # beyond the search: kept
    assert not margins_kept(full, {**full, "stable": False})[0]


# --------------------------------------------------------------------------- codegen of a reduced law


def _reduced_tiny(order: int = 4) -> dict:
    """tests.test_codegen's hand-made 6-state design with its law reduced to ``order`` states:
    the plant balanced and truncated (outputs in noise sigmas), LQR and current estimator
    redesigned on the reduced plant (as design.reduced_order does), the record beside it."""
    from tests.test_codegen import tiny_design
    d = tiny_design()
    a = d["active"]
    dm = a["discrete_model"]
    A, B, C, D = (np.asarray(dm[k], float) for k in "ABCD")
    sig = np.array([s["sigma"] for s in a["observer"]["sensors"]])
    red = balanced.balance(A, B, C / sig[:, None], D / sig[:, None]).truncate(order)
    Cr, Dr = red.C * sig[:, None], red.D * sig[:, None]
    Q = red.V.T @ red.V
    X = la.solve_discrete_are(red.A, red.B, 0.5 * (Q + Q.T), np.eye(B.shape[1]))
    K = np.linalg.solve(np.eye(B.shape[1]) + red.B.T @ X @ red.B, red.B.T @ X @ red.A)
    W = red.W @ red.W.T * 1e-8
    Cs = Cr / sig[:, None]
    P = la.solve_discrete_are(red.A.T, Cs.T, 0.5 * (W + W.T), np.eye(len(sig)))
    M = (P @ Cs.T @ np.linalg.inv(Cs @ P @ Cs.T + np.eye(len(sig)))) / sig[None, :]
    dm.update({"A": red.A.tolist(), "B": red.B.tolist(), "C": Cr.tolist(), "D": Dr.tolist()})
    a["lqr"]["K"] = K.tolist()
    a["observer"]["M"] = M.tolist()
    a["reduction"] = {"order_setting": str(order), "order": order, "full_order": 6, "n_unstable_kept": 0,
                      "hankel_singular_values_kept": red.hsv_kept.tolist(),
                      "hankel_singular_values_discarded": red.hsv_discarded.tolist(),
                      "error_bound": red.error_bound, "C_modal": C.tolist()}
    return d


def test_design_file_checks_the_reduction_record():
    from flutterquell.design.files import FirmwareDesign
    d = _reduced_tiny()
    FirmwareDesign.model_validate(d)
    rec = d["active"]["reduction"]
    rec["order"] = 5
    with pytest.raises(Exception, match="order 5: n_unstable_kept . kept Hankel singular values = 4"):
        FirmwareDesign.model_validate(d)
    rec["hankel_singular_values_kept"].append(0.0)
    with pytest.raises(Exception, match="active.reduction.order: 5, the law has 4 states"):
        FirmwareDesign.model_validate(d)


@pytest.mark.slow
def test_reduced_law_firmware_bit_exact_and_within_bound(tmp_path):
    """The generated C of a 4-state law (of a 6-state plant): NX and its comment, the modal
    test signal through C_modal, and the C against the reference (double) and the integer model
    (fixed) over the test vectors."""
    import re
    import shutil
    import subprocess

    from flutterquell.codegen.generate import generate
    from flutterquell.harness import scaling
    from tests.test_codegen import STRICT, _write_design
    cc = "cc" if shutil.which("cc") else "gcc"
    if shutil.which(cc) is None:
        pytest.skip("no C compiler")
    d = _reduced_tiny()
    folder = _write_design(tmp_path / "design", d)
    for t in ("double", "fixed"):
        kw = {"ranges": scaling.signal_ranges(d, include_sil=False)} if t == "fixed" else {}
        fw = generate(folder, t, out_dir=tmp_path / t, **kw)
        h = next(p for p in fw.glob("fq_*_controller.h")).read_text()
        assert re.search(r"_NX \(4u\) /\* estimator states \(reduced order 4 of 2 x 3 modes\) \*/", h)
        exe = tmp_path / f"run_{t}"
        p = subprocess.run([cc, *STRICT, "-O2", "-o", str(exe), "test_runner.c", "controller.c", "shunt.c"],
                           cwd=fw, capture_output=True, text=True)
        assert p.returncode == 0, p.stderr
        r = subprocess.run([str(exe)], cwd=fw, capture_output=True, text=True)
        assert r.returncode == 0, r.stdout
        m = re.search(r"\((double|fixed)\): (\d+) checks, 0 failed", r.stdout)
        assert m and int(m.group(2)) > 100, r.stdout


def test_test_signal_of_a_reduced_law_is_the_modal_one():
    """controller_inputs drives a reduced law with the same physical sensor signal as the full
    law (the two-mode oscillation seen through the full sensor matrix), not a signal made in its
    balanced coordinates."""
    from flutterquell.codegen import reference as ref
    from tests.test_codegen import tiny_design
    full, red = tiny_design(), _reduced_tiny()
    cf = ref.ControllerCoefficients.from_design(full, "double")
    cr = ref.ControllerCoefficients.from_design(red, "double")
    assert np.array_equal(ref.modal_sensor_matrix(red, cr), np.asarray(full["active"]["discrete_model"]["C"]))
    assert ref.modal_sensor_matrix(full, cf) is cf.C


# --------------------------------------------------------------------------- order in a design


def _tiny_case(tmp_path, control: str):
    """The envelope tests' tiny case (4 modes, 8 states, fluttering at its lambda 230), active-only,
    the single-point law (a reduced scheduled law: tests/test_reduced_schedule.py)."""
    from flutterquell.design.case import load_case
    from tests.helpers import SINGLE_POINT
    from tests.envelope_helpers import TINY_CASE
    p = tmp_path / "tiny-order.toml"
    p.write_text(TINY_CASE.replace("[shunt]\n", "[shunt]\nenabled = false\n") + "\n[control]\n" + control + "\n"
                 + SINGLE_POINT)
    return load_case(str(p))


@pytest.mark.slow
def test_order_n_in_a_design(tmp_path):
    """order = 6 of 8: the law has 6 states, the record its Hankel singular values and the bound
    recomputed from them; lambda_cr,active of both laws is recorded."""
    from flutterquell.design.designer import design_case
    d, _ = design_case(_tiny_case(tmp_path, "order = 6"), verify=False)
    a = d["active"]
    rec = a["reduction"]
    assert np.asarray(a["discrete_model"]["A"]).shape == (6, 6) and np.asarray(a["lqr"]["K"]).shape[1] == 6
    assert rec["order"] == 6 and rec["full_order"] == 8 and rec["n_unstable_kept"] == 2
    assert len(rec["hankel_singular_values_kept"]) == 4 and len(rec["hankel_singular_values_discarded"]) == 2
    assert rec["error_bound"] == pytest.approx(2 * sum(rec["hankel_singular_values_discarded"]), rel=1e-12)
    assert "balanced" in a["state"]
    assert [c["order"] for c in rec["auto_checks"]] == [8, 6]


@pytest.mark.slow
@pytest.mark.parametrize("order", [9, 1])
def test_order_beyond_the_law_refused(tmp_path, order):
    from flutterquell.design.designer import design_case
    with pytest.raises(CaseError, match=r"control\.order: .*the law has 8"):
        design_case(_tiny_case(tmp_path, f"order = {order}"), verify=False)


@pytest.mark.slow
def test_order_auto_on_a_small_case(tmp_path, monkeypatch):
    """order = "auto" on the 8-state tiny case: every order tried is recorded with the criterion
    it failed. 2 and 4 states lose lambda_cr,active (the closed loop with the full plant), and
    are refused before the margins; with the margin rule relaxed to 0.8 x the full law's, 6
    states meets the cheap criteria, so its SIL scenarios run: the nominal one does not suppress
    the limit cycle to 1 % (the noisy and half-range ones, judged at 5 %, pass), so the law stays
    full order — the SIL step is what refuses it."""
    from flutterquell.design import reduced_order
    from flutterquell.design.designer import design_case
    monkeypatch.setattr(reduced_order, "MARGIN_KEEP", 0.8)
    from flutterquell.workflow import sil_check
    d, _ = design_case(_tiny_case(tmp_path, "order = \"auto\"\nprocess_noise = 0.001"), verify=False,
                       sil_check=sil_check)
    rec = d["active"]["reduction"]
    checks = {c["order"]: c for c in rec["auto_checks"]}
    assert checks[8]["full_order"] and sorted(checks) == [2, 4, 6, 8]
    for r in (2, 4):
        assert not checks[r]["passed"] and "lambda_cr,active" in checks[r]["why"] and "sil" not in checks[r]
    assert abs(checks[6]["lambda_ratio"] - 1.0) <= 0.05 and checks[6]["margins_ok"]
    assert {s["name"]: s["passed"] for s in checks[6]["sil"]} == {
        "active": False, "active-noise-adc-delay": True, "active-half-saturation": True}
    assert not checks[6]["passed"] and "SIL" in checks[6]["why"]
    assert rec["order"] == 8 and rec["order_setting"] == "auto" and len(d["active"]["discrete_model"]["A"]) == 8


@pytest.mark.slow
def test_order_auto_paper_single_slow_estimator(tmp_path):
    """paper-single with process_noise = 0.001 (the default 0.1 leaves no stable law below 34
    states): "auto" finds a reduced law, smaller than full, whose lambda_cr,active is within 5 %
    of the full-order law's and which passes every active SIL scenario (about 15 min)."""
    from flutterquell.design.case import load_case
    from flutterquell.design.designer import case_text, design_case
    base = load_case("paper-single")
    p = tmp_path / "ps-auto.toml"
    p.write_text(case_text(base).replace('name = "paper-single"', 'name = "paper-single-auto"')
                 + '\n[control]\norder = "auto"\nprocess_noise = 0.001\n[envelope]\nschedule = "none"\n')
    from flutterquell.workflow import sil_check
    d, _ = design_case(load_case(str(p)), verify=False, sil_check=sil_check)
    rec = d["active"]["reduction"]
    assert rec["order"] < rec["full_order"] == 42
    last = rec["auto_checks"][-1]
    assert last["order"] == rec["order"] and last["passed"]
    assert abs(last["lambda_ratio"] - 1.0) <= 0.05
    assert all(s["passed"] for s in last["sil"]) and len(last["sil"]) == 3
