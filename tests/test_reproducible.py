"""The same answer on any machine (issue 23).

Two kinds of check, on purpose apart:

* bytes: the committed firmware of every built-in case, in all three numeric types, is the
  codegen of the committed ``design.json`` (codegen is a pure, deterministic function of it:
  ``flutterquell.design.exact``), compared byte for byte;
* physics: a fresh design from the case file agrees with the committed ``design.json`` under
  stated tolerances (gains normwise, closed-loop poles, flutter boundaries, frequencies),
  never bytes: those numbers come from LAPACK and BLAS and move in their last digits with
  the CPU.

``.ci/run`` runs the tests marked ``repro`` a second time in a foreign numeric environment
(``OPENBLAS_CORETYPE=Prescott`` and every numpy CPU-dispatch group above the baseline
disabled), where both kinds must pass too.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from flutterquell.regenerate_builtin import FIRMWARE_DIRS, GENERATED, codegen_committed
from tests.envelope_helpers import tiny_dir  # noqa: F401 (fixture)

pytestmark = pytest.mark.repro
CASES = ["paper-single", "paper-dual", "paper-thermal-20", "paper-thermal-30"]
REPO = Path(__file__).resolve().parent.parent


def _files(root: Path) -> dict:
    return {str(p.relative_to(root)): p for p in sorted(root.rglob("*")) if p.is_file()}


@pytest.mark.parametrize("case", CASES)
def test_committed_firmware_is_the_codegen_of_its_design(case, tmp_path):
    """Every numeric type's committed firmware, byte for byte, from the committed design.json."""
    fresh = codegen_committed(GENERATED / case, tmp_path)
    for folder in FIRMWARE_DIRS.values():
        new, old = _files(fresh / folder), _files(GENERATED / case / folder)
        assert sorted(new) == sorted(old), f"{case}/{folder}: file lists differ"
        stale = [n for n in new if new[n].read_bytes() != old[n].read_bytes()]
        assert not stale, (f"firmware_c/generated/{case}/{folder}: {stale} differ; run "
                           "python -m flutterquell.regenerate_builtin --codegen-only")


def _poles(a) -> np.ndarray:
    z = np.array([complex(*p) if isinstance(p, (list, tuple)) else complex(p) for p in a])
    return z[np.lexsort((z.imag, z.real))]


def _compare_designs(new: dict, old: dict) -> None:
    """Physics tolerances between two designs of one case (see the module docstring)."""
    na, oa = new["active"], old["active"]
    # gains: a DARE on a lightly damped 28-42-state model is solved to cond * eps ~ 1e-8 in norm
    for path in (("lqr", "K"), ("observer", "M")):
        kn, ko = np.asarray(na[path[0]][path[1]], float), np.asarray(oa[path[0]][path[1]], float)
        assert np.linalg.norm(kn - ko) <= 1e-5 * np.linalg.norm(ko), f"active.{'.'.join(path)}"
    # closed-loop poles (|z| < 1): absolute, the unit circle being the scale
    for part in ("lqr", "observer"):
        pn, po = _poles(na[part]["poles"]), _poles(oa[part]["poles"])
        assert np.max(np.abs(pn - po)) <= 1e-6, f"active.{part}.poles"
    np.testing.assert_allclose(new["model"]["omega_rad_s"], old["model"]["omega_rad_s"], rtol=1e-9)
    for k, v in old["flutter"].items():          # bisected to rtol 1e-6 (design.linear._bisect)
        if isinstance(v, float):
            assert new["flutter"][k] == pytest.approx(v, rel=1e-5), f"flutter.{k}"
    # The robust R-L tuning maximises the worst-case damping over the tolerance box with
    # Nelder-Mead (xatol 1e-3 on log R, log L; design.shunt.tune_robust) on a flat max-min
    # objective: the damping it reaches is defined to 1e-3 of itself, R and L only to a few
    # per cent (R moved 3.9 % between two runs whose worst-case damping agreed to 5e-4).
    # A tuning the do-no-harm constraint moved (design.shunt_harm.tune: Nelder-Mead, xatol 1e-2 on
    # log R, log L, stopped at 400 evaluations on a max-min objective with a constraint wall; the
    # optimum lies on the constraint's boundary, where the damping is first order in R and L) is
    # defined to a few per cent of itself: 5e-2 (a native and a foreign-environment run of
    # paper-dual differed by 1.3 % worst-case, 2.3 % nominal, R by 12 %; rounding the objective to
    # 1e-10 for the search's comparisons did not make the two runs agree: a CPU-independent
    # search is open).
    constrained = bool(((old.get("passive") or {}).get("do_no_harm") or {}).get("constrained"))
    for sn, so in zip(new["shunts"], old["shunts"]):
        for k in ("zeta_min_worst", "zeta_min_nominal"):
            assert sn[k] == pytest.approx(so[k], rel=5e-2 if constrained else 2e-3), f"shunts.{k}"
        for k in ("R_ohm", "L_henry"):      # constrained: R moved 12 % between those two runs
            assert sn[k] == pytest.approx(so[k], rel=0.2 if constrained else 0.1), f"shunts.{k}"


def _compare_schedules(new: dict | None, old: dict | None) -> None:
    """The gain schedules of two designs: the same grid and law kind per point, the point
    gains under the single-point law's tolerance (the candidate choice per point is discrete:
    a worst-case radius within a few 1e-6 of 1 could choose differently on another CPU)."""
    assert (new is None) == (old is None), "schedule: one design has it, the other not"
    if old is None:
        return
    for ax in ("lambda", "temperature"):
        np.testing.assert_allclose(new[ax]["breakpoints"], old[ax]["breakpoints"], rtol=1e-12,
                                   err_msg=f"schedule.{ax}")
    assert new["robust_index"] == old["robust_index"], "schedule.robust_index"
    for k, (pn, po) in enumerate(zip(new["points"], old["points"], strict=True)):
        assert (pn["law"], pn["within_authority"]) == (po["law"], po["within_authority"]), f"schedule.points[{k}]"
        for g in ("K", "M"):
            gn, go = np.asarray(pn[g], float), np.asarray(po[g], float)
            assert np.linalg.norm(gn - go) <= 1e-5 * max(np.linalg.norm(go), 1e-300), f"schedule.points[{k}].{g}"


def _redesign(case: str) -> dict:
    from flutterquell.regenerate_builtin import design_text
    return json.loads(design_text(case))


def test_redesign_matches_the_committed_design_paper_dual(paper_dual_run):
    """The session's fresh paper-dual design (``flutterquell design``, tests/conftest.py: with its
    verification, which adds to the design and changes none of the compared fields; the
    single-point law, which the committed scheduled design keeps beside its schedule: the
    schedule is compared by the slow test below)."""
    new = json.loads((paper_dual_run / "design.json").read_text())
    _compare_designs(new, json.loads((GENERATED / "paper-dual" / "design.json").read_text()))


@pytest.mark.slow
@pytest.mark.parametrize("case", CASES)
def test_redesign_matches_the_committed_design(case):
    new, old = _redesign(case), json.loads((GENERATED / case / "design.json").read_text())
    _compare_designs(new, old)
    _compare_schedules(new.get("schedule"), old.get("schedule"))


def test_committed_designs_have_the_default_law():
    """Every built-in case with patches has an active law, so its committed design carries the
    default law (design.case_sections.DEFAULT_SCHEDULE): with "scheduled", the gain schedule over
    the default box (0.5..2 x the case's lambda); with "none", no schedule."""
    from flutterquell.design.case_sections import DEFAULT_SCHEDULE
    for case in CASES:
        d = json.loads((GENERATED / case / "design.json").read_text())
        s, lam = d.get("schedule"), d["model"]["lambda"]
        if DEFAULT_SCHEDULE == "none":
            assert s is None, case
            continue
        assert s is not None and s["kind"] == "scheduled", case
        assert (s["lambda"]["lo"], s["lambda"]["hi"]) == pytest.approx((0.5 * lam, 2.0 * lam), rel=1e-12), case
        assert d["parts"].get("schedule_note") is None, case


def test_compare_designs_sees_a_wrong_gain():
    """The comparison is not vacuous: a gain off by 1e-4 of its norm is caught."""
    d = json.loads((GENERATED / "paper-dual" / "design.json").read_text())
    bad = json.loads(json.dumps(d))
    K = np.asarray(bad["active"]["lqr"]["K"], float)
    K[0, 0] += 1e-4 * np.linalg.norm(K)
    bad["active"]["lqr"]["K"] = K.tolist()
    with pytest.raises(AssertionError, match="lqr.K"):
        _compare_designs(bad, d)


def test_exact_products_are_order_fixed():
    """design.exact.mm sums left to right (the C firmware's order), table() is correctly rounded."""
    from flutterquell.design import exact
    rng = np.random.default_rng(3)
    a, b = rng.standard_normal((5, 40)) * 10.0 ** rng.integers(-8, 8, (5, 40)), rng.standard_normal(40)
    seq = []
    for row in a:
        s = row[0] * b[0]
        for k in range(1, len(b)):
            s = s + row[k] * b[k]
        seq.append(s)
    assert np.array_equal(exact.mm(a, b), np.array(seq))      # bit-equal by construction, not physics
    import math
    assert np.array_equal(exact.table(a, b[:, None])[:, 0], [math.fsum(r * b) for r in a])
    x = np.linspace(-50.0, 50.0, 2001)
    assert np.max(np.abs(exact.sin(x) - np.sin(x))) < 1e-13       # Taylor after reduction vs libm
    assert np.max(np.abs(exact.cos(x) - np.cos(x))) < 1e-13


def test_plant_kernels_are_not_built_for_the_building_cpu(monkeypatch):
    """No -march=native in anything recorded; the ISA opt-in refuses native by name."""
    from flutterquell.harness import build as fwbuild
    from flutterquell.harness.plant import cplant
    assert not any("native" in f for f in cplant.kernel_flags())
    monkeypatch.setenv(cplant.ISA_ENV, "native")
    with pytest.raises(fwbuild.BuildError, match=cplant.ISA_ENV):
        cplant.kernel_flags()


FOREIGN = {"OPENBLAS_CORETYPE": "Prescott", "NPY_DISABLE_CPU_FEATURES": "X86_V3,X86_V4,AVX512_ICL"}


def test_codegen_bytes_in_a_foreign_numeric_environment(tmp_path):
    """codegen in a subprocess with another BLAS kernel and numpy's dispatch off gives the same bytes."""
    script = ("import sys; from flutterquell.regenerate_builtin import codegen_committed, GENERATED;"
              "codegen_committed(GENERATED / 'paper-dual', sys.argv[1], types=('double', 'fixed'))")
    env = {**os.environ, **FOREIGN, "PYTHONPATH": str(REPO) + os.pathsep + os.environ.get("PYTHONPATH", "")}
    r = subprocess.run([sys.executable, "-c", script, str(tmp_path)], env=env, cwd=REPO,
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr[-2000:]
    for t in ("double", "fixed"):
        new = _files(tmp_path / "paper-dual" / FIRMWARE_DIRS[t])
        old = _files(GENERATED / "paper-dual" / FIRMWARE_DIRS[t])
        assert [n for n in new if new[n].read_bytes() != old[n].read_bytes()] == []


def _numbers_close(a, b, path="") -> list[str]:
    """Paths where two JSON rows differ: numbers beyond 1e-9 relative, anything else unequal."""
    if isinstance(a, dict) and isinstance(b, dict):
        if sorted(a) != sorted(b):
            return [f"{path}: keys {sorted(a)} != {sorted(b)}"]
        return [d for k in a for d in _numbers_close(a[k], b[k], f"{path}.{k}")]
    if isinstance(a, list) and isinstance(b, list) and len(a) == len(b):
        return [d for i, (x, y) in enumerate(zip(a, b)) for d in _numbers_close(x, y, f"{path}[{i}]")]
    if isinstance(a, float) and isinstance(b, (int, float)) and not isinstance(b, bool):
        ok = a == b or abs(a - b) <= 1e-9 * max(abs(a), abs(b)) + 1e-300
        return [] if ok else [f"{path}: {a!r} != {b!r}"]
    return [] if a == b else [f"{path}: {a!r} != {b!r}"]


def _avx2() -> bool:
    try:
        return " avx2 " in Path("/proc/cpuinfo").read_text()
    except OSError:
        return False


@pytest.mark.slow
def test_campaign_rows_agree_on_workers_in_different_numeric_environments(tiny_dir, tmp_path):  # noqa: F811
    """One worker as this process, one with another BLAS kernel, numpy's dispatch off and (where
    the CPU has AVX2) plant kernels built for x86-64-v3: every row as a one-worker local run, to 1e-9."""
    import shutil

    from flutterquell.harness.campaign import runner as campaign
    from tests.envelope_helpers import FAST_SPEC, ExternalCluster
    spec = tmp_path / "spec.toml"
    spec.write_text(FAST_SPEC, encoding="utf-8")
    a, b = tmp_path / "a", tmp_path / "b"
    for d in (a, b):
        shutil.copytree(tiny_dir, d, ignore=shutil.ignore_patterns("campaign", "envelope"))
    campaign.run(a, 4, seed=7, spec_path=spec, n_workers=1, progress=False)
    foreign = {**FOREIGN, **({"FLUTTERQUELL_KERNEL_ISA": "x86-64-v3"} if _avx2() else {})}
    cl = ExternalCluster(tmp_path, 2, worker_env=[{}, foreign])
    try:
        campaign.run(b, 4, seed=7, spec_path=spec, scheduler=cl.address, progress=False)
    finally:
        cl.close()

    def rows(d):
        lines = (d / "campaign" / "samples.jsonl").read_text().splitlines()
        return {json.loads(x)["id"]: campaign.comparable(json.loads(x)) for x in lines}
    ra, rb = rows(a), rows(b)
    workers = {json.loads(x)["worker"] for x in (b / "campaign" / "samples.jsonl").read_text().splitlines()}
    assert "w1" in workers, f"the foreign worker ran no sample ({workers})"
    assert sorted(ra) == sorted(rb) == [0, 1, 2, 3]
    diffs = [d for i in ra for d in _numbers_close(ra[i], rb[i], f"#{i}")]
    assert not diffs, diffs[:10]
