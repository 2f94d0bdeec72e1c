"""Firmware generation (issue 5): templates, numbers, names, C build, test vectors, SIL, MISRA.

Design folders: paper-dual designed in a session fixture (``verify=False``, a few seconds) and
a small hand-made design (3 modes, 3 sensors of which one sees D u_prev, a non-zero y_offset,
2 patches, 3 shunts) that exercises the paths the paper cases do not.
"""
from __future__ import annotations

import errno
import hashlib
import json
import math
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as sla
from flutterquell.codegen import fault_policy as fp
from flutterquell.codegen import reference as ref
from flutterquell.codegen.generate import generate, main_codegen, render, write_tree
from flutterquell.codegen.render import (
    CodegenError,
    c_double,
    c_float,
    check_identifier,
    default_prefix,
)

STRICT = ["-std=c99", "-Wall", "-Wextra", "-Wpedantic", "-Wconversion", "-Wdouble-promotion", "-Werror"]
REPO = Path(__file__).resolve().parent.parent
HAVE_CC = shutil.which("cc") is not None or shutil.which("gcc") is not None
CC = "cc" if shutil.which("cc") else "gcc"
needs_cc = pytest.mark.skipif(not HAVE_CC, reason="no C compiler")


def compile_strict_and_make_test(fw, tmp_path, sources=("controller.c", "shunt.c", "test_runner.c")):
    """Compile ``sources`` of the firmware folder ``fw`` under the strict flags at -O2 (no
    diagnostic at all), then run its ``make test`` in a copy; the finished ``make`` process."""
    for src in sources:
        r = subprocess.run([CC, *STRICT, "-O2", "-c", src, "-o", str(tmp_path / (src + ".o"))],
                           cwd=fw, capture_output=True, text=True)
        assert r.returncode == 0 and r.stderr == "", r.stderr
    work = tmp_path / "make"
    shutil.copytree(fw, work)
    r = subprocess.run(["make", "test"], cwd=work, capture_output=True, text=True)
    assert r.returncode == 0, r.stdout + r.stderr
    return r

# cppcheck 2.10 --addon=misra findings in the generated firmware (controller.*, shunt.*,
# fq_util.h; test runner and vectors excluded), by rule, for paper-dual. Both are advisory:
# 2.5 "unused macro" = the public size / index macros of the API (p + m + n_shunts index
# macros and the two sample-period macros, plus the fault-word macros a caller tests:
# FAULT_SENSOR, FAULT_STATE_SAT and the shunt's CHANNEL, NONFINITE, STATE_SAT, MASK);
# 8.9 "define at block scope" = the coefficient tables, kept at file scope where each is
# documented (AB, C, K, MT, KM, y_range, V_max, u_max, shunt sos, i_max, v_range; D and y_offset
# are structural zeros in paper-dual and not generated).
MISRA_CEILING = {"misra-c2012-2.5": 12, "misra-c2012-8.9": 11}


# --------------------------------------------------------------------------- fixtures


def _write_design(folder: Path, design: dict) -> Path:
    from flutterquell.design import design_file
    design_file.write_folder(folder, {"design.json": design_file.dumps(design)})
    return folder


@pytest.fixture(scope="session")
def dual_dir(tmp_path_factory):
    """paper-dual's committed design.json without its gain schedule: the single-point law these
    tests check the firmware against (design.json ``active``; the scheduled firmware against the
    scheduled reference law: tests/test_codegen_schedule.py). The staleness test checks the
    committed design against a fresh one."""
    from flutterquell.design import design_file
    from flutterquell.harness.fixed_gain import single_point_design
    folder = tmp_path_factory.mktemp("paper_dual")
    d = json.loads((REPO / "firmware_c" / "generated" / "paper-dual" / "design.json").read_text())
    (folder / "design.json").write_text(design_file.dumps(single_point_design(d) or d))
    return folder


def tiny_design(QW: float = 1.0) -> dict:
    """3 modes, sensors: 2 displacements + 1 accelerometer (D != 0), y_offset != 0, 3 patches, one shunt each."""
    Ts = 1e-4
    om = np.array([420.0, 980.0, 1650.0])
    zeta = np.array([0.01, 0.015, 0.02])
    n, m = 3, 3
    bq = np.array([[1.0, 0.4, -0.2], [-0.6, 0.9, 0.5], [0.3, -0.5, 0.8]]) * 30.0
    Ac = np.block([[np.zeros((n, n)), np.eye(n)], [-np.diag(om ** 2), -np.diag(2 * zeta * om)]])
    Bc = np.vstack([np.zeros((n, m)), bq])
    E = sla.expm(np.block([[Ac, Bc], [np.zeros((m, 2 * n + m))]]) * Ts)
    A, B = E[:2 * n, :2 * n], E[:2 * n, 2 * n:]
    phi = np.array([[0.9, 0.5, -0.3], [0.4, -0.8, 0.6]]) * 1e-3        # displacement per modal unit
    C = np.vstack([np.hstack([phi, np.zeros((2, n))]), phi[0] @ Ac[n:, :]])
    D = np.vstack([np.zeros((2, m)), phi[0] @ bq])
    X = sla.solve_discrete_are(A, B, np.eye(2 * n) * QW, np.eye(m))
    K = np.linalg.solve(np.eye(m) + B.T @ X @ B, B.T @ X @ A)
    sig = np.array([1e-6, 1e-6, 1e-3])
    P = sla.solve_discrete_are(A.T, C.T, np.eye(2 * n) * 1e-8, np.diag(sig ** 2))
    M = P @ C.T @ np.linalg.inv(C @ P @ C.T + np.diag(sig ** 2))
    sensors = [{"name": "w_a", "kind": "displacement", "unit": "m", "sigma": 1e-6, "x": 0.1, "y": 0.1, "patch": None},
               {"name": "w_b", "kind": "displacement", "unit": "m", "sigma": 1e-6, "x": 0.2, "y": 0.1, "patch": None},
               {"name": "acc_a", "kind": "acceleration", "unit": "m/s^2", "sigma": 1e-3, "x": 0.1, "y": 0.1,
                "patch": None}]
    return {
        "schema": "flutterquell.design/1",
        "generator": {"name": "flutterquell", "version": "0.1.0"},
        "case": {"name": "tiny case #1", "source": "hand-made", "sha256": "0" * 64, "toml": ""},
        "model": {"modes": [[1, 1], [2, 1], [1, 2]], "omega_rad_s": om.tolist(), "h_m": 1e-3},
        "patches": [{"name": "pa", "V_max": 200.0}, {"name": "pb", "V_max": 150.0}, {"name": "pc", "V_max": 100.0}],
        "active": {"sample_period_s": Ts, "rate_hz": 1 / Ts, "u_max": 0.8, "V_max": [200.0, 150.0, 100.0],
                   "discrete_model": {"A": A.tolist(), "B": B.tolist(), "C": C.tolist(), "D": D.tolist(),
                                      "sample_period_s": Ts},
                   "lqr": {"K": K.tolist()},
                   "observer": {"form": "current", "M": M.tolist(), "sensors": sensors,
                                "y_offset": [2.0e-5, -1.5e-5, 0.0]}},
        "shunts": [{"patch": "pa", "R_ohm": 300.0, "L_henry": 5.0, "electrical_frequency_hz": 150.0,
                    "current_limit_A": 0.01, "Cs_farad": 2.2e-7},
                   {"patch": "pb", "R_ohm": 5.0e4, "L_henry": 14.0, "electrical_frequency_hz": 90.0,
                    "current_limit_A": 0.002, "Cs_farad": 2.2e-7},
                   {"patch": "pc", "R_ohm": 10.0, "L_henry": 1.0, "electrical_frequency_hz": 400.0,
                    "current_limit_A": 0.05, "Cs_farad": 1.6e-7}],
    }


@pytest.fixture(scope="session")
def tiny_dir(tmp_path_factory):
    return _write_design(tmp_path_factory.mktemp("tiny"), tiny_design())


@pytest.fixture(scope="session")
def designs(dual_dir, tiny_dir):
    return {"dual": dual_dir, "tiny": tiny_dir}


@pytest.fixture(scope="session")
def firmware(designs, tmp_path_factory):
    """Generated folders {(design, type): path}."""
    root = tmp_path_factory.mktemp("fw")
    return {(k, t): generate(v, t, out_dir=root / f"{k}_{t}") for k, v in designs.items() for t in ("double", "float")}


@pytest.fixture(scope="session")
def cffi_cache(tmp_path_factory):
    return tmp_path_factory.mktemp("cffi_cache")


def _design(path) -> dict:
    return json.loads((Path(path) / "design.json").read_text())


# --------------------------------------------------------------------------- numbers and names


def test_double_literals_round_trip_exactly():
    rng = np.random.default_rng(1)
    vals = list(rng.standard_normal(200) * 10.0 ** rng.integers(-300, 300, 200))
    vals += [0.0, -0.0, 5e-324, 2.2250738585072014e-308, 1.7976931348623157e308, 0.1, 1.0 / 3.0]
    for v in vals:
        s = c_double(v)
        assert float(s) == v and len(s.split("e")[0].replace("-", "").replace(".", "")) == 17
    with pytest.raises(CodegenError):
        c_double(math.nan)


def test_float_literals_round_trip_through_float32():
    rng = np.random.default_rng(2)
    vals = list(rng.standard_normal(200) * 10.0 ** rng.integers(-40, 38, 200)) + [0.0, 1e-45, 3.4028234e38, 0.1]
    for v in vals:
        s = c_float(v)
        assert s.endswith("f")
        assert np.float32(s[:-1]) == np.float32(v)
        assert len(s[:-1].split("e")[0].replace("-", "").replace(".", "")) == 9
    with pytest.raises(CodegenError, match="not finite in float"):
        c_float(1e39)


@pytest.mark.parametrize("name", ["int", "static", "_Bool", "9lives", "w-response", "", "_x", "a b", "naïve", "x" * 64])
def test_bad_identifiers_are_rejected(name):
    with pytest.raises(CodegenError) as e:
        check_identifier(name, "sensor name")
    assert "sensor name" in str(e.value) and repr(name) in str(e.value)


def test_default_prefix_is_sanitised():
    assert default_prefix("paper-dual") == "fq_paper_dual"
    assert [default_prefix("paper-dual", t) for t in ("double", "float", "fixed")] == \
        ["fq_paper_dual_d", "fq_paper_dual_f", "fq_paper_dual_q"]
    assert default_prefix("tiny case #1") == "fq_tiny_case_1"
    assert default_prefix("Ärger!") == "fq_rger"


def _mutated(tiny_dir, tmp_path, mutate) -> Path:
    d = _design(tiny_dir)
    mutate(d)
    return _write_design(tmp_path / "bad", d)


@pytest.mark.parametrize("mutate, prefix, message", [
    (lambda d: d["active"]["observer"]["sensors"][0].update(name="w-a"), None, "'w-a' is not a valid C identifier"),
    (lambda d: d["active"]["observer"]["sensors"][1].update(name="float"), None, "'float' is a C keyword"),
    (lambda d: (d["patches"][1].update(name="2b"), d["shunts"][1].update(patch="2b")), None,
     "patch name (design.json patches[1].name) '2b'"),
    (lambda d: d["shunts"][0].update(patch="pb"), None, "patch 'pb' already has a shunt (shunts[0])"),  # twice
    (lambda d: (d["patches"][2].update(name="n"), d["shunts"][2].update(patch="n")), None,
     "the shunt-count macro"),                                                             # FQ_..._SHUNT_N
    (lambda d: d["active"]["observer"]["sensors"][1].update(name="W_A"), None, "sensor 'W_A'"),  # upper-case clash
    (lambda d: None, "3x", "prefix '3x' is not a valid C identifier"),
    (lambda d: None, "register", "prefix 'register' is a C keyword"),
    (lambda d: None, "err_ctl", "reserves"),                                               # E... macros (errno.h)
    (lambda d: None, "a_rather_long_prefix_name", "distinct"),                            # 31-char external names
    (lambda d: d["case"].update(name="***"), None, None),                                  # sanitised: fine
])
def test_identifier_errors_name_the_culprit(tiny_dir, tmp_path, mutate, prefix, message):
    folder = _mutated(tiny_dir, tmp_path, mutate)
    if message is None:
        files = render(folder, "double", prefix)
        assert "fq_" in files[next(n for n in files if n.endswith("_controller.h"))]
        return
    with pytest.raises(CodegenError) as e:
        render(folder, "double", prefix)
    assert message in str(e.value)


def test_inconsistent_design_is_reported(tiny_dir, tmp_path):
    folder = _mutated(tiny_dir, tmp_path, lambda d: d["active"]["lqr"].update(K=[[1.0, 2.0]]))
    with pytest.raises(CodegenError, match=r"active.lqr.K: shape \(1, 2\), expected \(3, 6\)"):
        render(folder)
    with pytest.raises(CodegenError, match="numeric type"):
        render(tiny_dir, "half")
    with pytest.raises(CodegenError, match="no design.json"):
        render(tmp_path / "nowhere")


@pytest.mark.parametrize("mutate, needles", [
    (lambda d: d["shunts"][1].update(patch="pz"),
     ["shunts[1].patch", "'pz' names no patch", "'pa', 'pb', 'pc'"]),
    (lambda d: d["shunts"][2].update(patch="pa"),
     ["shunts[2].patch", "patch 'pa' already has a shunt (shunts[0])"]),
])
def test_shunt_on_no_patch_or_twice_is_refused_by_the_cli(tiny_dir, tmp_path, capsys, mutate, needles):
    """A shunt must name a patch of ``patches``, and one patch carries at most one shunt (the
    design tunes one series R-L circuit per patch): exit 2, one keyed message, nothing written."""
    from flutterquell.cli import main
    folder = _mutated(tiny_dir, tmp_path, mutate)
    assert main(["codegen", str(folder)]) == 2
    err = capsys.readouterr().err
    for needle in needles:
        assert needle in err, err
    assert "Traceback" not in err and not (folder / "firmware").exists()


# --------------------------------------------------------------------------- shunt discretisation


def test_shunt_biquad_is_prewarped_tustin_of_the_admittance():
    """Tustin pre-warped at f (scipy.signal.bilinear) times the half-sample lead 1.5 - 0.5 z^-1."""
    from scipy import signal
    R, L, f, Ts = 471.0, 5.73, 142.9, 1e-4
    b0, b1, b2, a1, a2 = ref.shunt_coefficients(R, L, f, Ts)
    w0 = 2 * np.pi * f
    fs_warp = w0 / (2 * np.tan(w0 * Ts / 2))
    bz, az = signal.bilinear([-1.0], [L, R], fs=fs_warp)
    np.testing.assert_allclose([b0, b1, b2], np.convolve(bz, [1.5, -0.5]), rtol=1e-12)
    np.testing.assert_allclose([1.0, a1], az, rtol=1e-12)
    assert a2 == 0.0
    z = np.exp(1j * w0 * Ts)
    tustin = (bz[0] + bz[1] / z) / (1 + a1 / z)
    assert abs(tustin - (-1.0 / (R + 1j * w0 * L))) < 1e-12 * abs(tustin)   # exact at f
    # the lead cancels the zero-order hold's half-sample delay: H ~ Y(j w) e^{+j w T/2},
    # to O((w T)^2) (3/8 (w T)^2 = 0.3 % here)
    H = (b0 + b1 / z + b2 / z**2) / (1 + a1 / z)
    lead = -1.0 / (R + 1j * w0 * L) * np.exp(0.5j * w0 * Ts)
    assert abs(H / lead - 1) < 0.5 * (w0 * Ts) ** 2
    with pytest.raises(ValueError, match="Nyquist"):
        ref.shunt_coefficients(R, L, 6000.0, Ts)


def test_shunt_reference_limits_and_winds_back():
    law = ref.ShuntLaw([ref.shunt_coefficients(100.0, 1.0, 150.0, 1e-4)], [0.01])
    out = np.array([law.step([100.0])[0] for _ in range(200)])
    assert np.all(np.abs(out) <= 0.01) and np.isclose(out[-1], -0.01)
    # anti-windup: after the limit the state is that of the limited current, so the current
    # leaves the limit within a few steps when the voltage reverses
    rev = np.array([law.step([-100.0])[0] for _ in range(50)])
    assert rev[5] > -0.01
    # an invalid voltage zeroes that shunt and restarts it; FAULT_AFTER in a row fault it
    assert np.all(law.step([math.nan]) == 0.0) and not law.fault and law.channels.invalid == 1
    assert np.all(law.z1 == 0.0) and np.all(law.z2 == 0.0)
    for _ in range(9):
        law.step([math.inf])
    assert law.fault and law.word & 1
    law.step([1.0])
    assert law.word & fp.FAULT_MASK == 0 and law.fault          # latched


# --------------------------------------------------------------------------- generated C


@needs_cc
@pytest.mark.parametrize("which", ["dual", "tiny"])
@pytest.mark.parametrize("ntype", ["double", "float"])
def test_sources_compile_warning_free_and_make_test_passes(firmware, tmp_path, which, ntype):
    r = compile_strict_and_make_test(firmware[(which, ntype)], tmp_path)
    print(r.stdout)
    assert "warning" not in r.stderr
    assert ", 0 failed," in r.stdout


@needs_cc
def test_no_mutable_globals_no_library_calls_static_stack(firmware, tmp_path):
    """Objects: only text and read-only data; no undefined symbol (no malloc, no libm); stack static."""
    fw = firmware[("dual", "float")]
    for src in ("controller.c", "shunt.c"):
        obj = tmp_path / (src + ".o")
        subprocess.run([CC, *STRICT, "-O2", "-fstack-usage", "-c", str(fw / src), "-o", str(obj)],
                       cwd=tmp_path, check=True)
        syms = subprocess.run(["nm", str(obj)], capture_output=True, text=True, check=True).stdout.split("\n")
        kinds = {ln.split()[-2] for ln in syms if len(ln.split()) >= 2}
        assert kinds <= {"T", "t", "r", "R"}, syms
        su = next(tmp_path.glob(src + "*.su")).read_text()
        assert all(ln.split()[-1] == "static" for ln in su.strip().splitlines()), su


def test_generation_is_deterministic(designs, firmware, tmp_path):
    """A second generation of each design and type (the session's ``firmware`` is the first,
    made in another folder earlier in the run) gives the same files, byte for byte."""
    for key, folder in designs.items():
        for t in ("double", "float"):
            a = generate(folder, t, out_dir=tmp_path / f"{key}{t}a")
            b = firmware[(key, t)]
            names = sorted(p.name for p in a.iterdir())
            assert names == sorted(p.name for p in b.iterdir())
            for n in names:
                assert (a / n).read_bytes() == (b / n).read_bytes(), n


def test_header_names_case_design_hash_and_version(firmware, designs):
    fw = firmware[("dual", "double")]
    sha = hashlib.sha256((designs["dual"] / "design.json").read_bytes()).hexdigest()
    for name in ("controller.h", "controller.c", "shunt.h", "shunt.c", "test_vectors.h", "test_runner.c", "Makefile"):
        text = (fw / name).read_text()
        head = text[:1500]
        assert "paper-dual" in head and sha in head and "flutterquell codegen 0.1.0" in head, name
        assert not re.search(r"\b20\d\d-\d\d-\d\d\b|\d\d:\d\d:\d\d", text), name
    c = (fw / "controller.c").read_text()
    assert "K: discrete LQR gain (design.json active.lqr.K), m x 2n, row-major" in c
    for table in ("_AB[", "_C[", "_K[", "_MT[", "_y_range[", "_V_max["):
        i = c.index(table)
        assert "design.json" in c[c.rindex("/*", 0, i):i], table
    assert "design.json shunts[j]" in (fw / "shunt.c").read_text()


def test_float_and_double_share_templates(firmware):
    d = (firmware[("tiny", "double")] / "controller.c").read_text()
    f = (firmware[("tiny", "float")] / "controller.c").read_text()
    hd = (firmware[("tiny", "double")] / "fq_tiny_case_1_d_controller.h").read_text()
    hf = (firmware[("tiny", "float")] / "fq_tiny_case_1_f_controller.h").read_text()
    assert "typedef double fq_tiny_case_1_d_real;" in hd
    assert "typedef float fq_tiny_case_1_f_real;" in hf
    lits_f = re.findall(r"[-+]?\d\.\d+e[-+]\d+f?", f)
    assert lits_f and all(x.endswith("f") for x in lits_f)
    assert not any(x.endswith("f") for x in re.findall(r"[-+]?\d\.\d+e[-+]\d+f?", d))


def test_write_is_atomic(tiny_dir, tmp_path, monkeypatch):
    out = generate(tiny_dir, out_dir=tmp_path / "fw")
    before = {p.name: p.read_bytes() for p in out.iterdir()}
    real_rename = os.rename

    def failing_rename(src, dst):
        if Path(dst) == out and ".new." in Path(src).name:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(src))
        return real_rename(src, dst)

    monkeypatch.setattr(os, "rename", failing_rename)
    with pytest.raises(CodegenError, match="cannot write the firmware") as e:
        generate(tiny_dir, "float", out_dir=out)
    assert str(e.value).startswith(f"{out}: ") and ".new." not in str(e.value)
    monkeypatch.undo()
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before          # old folder restored
    assert [p.name for p in tmp_path.iterdir()] == ["fw"]                    # no temporary left
    with pytest.raises(CodegenError):
        write_tree(tmp_path / "x", {"../evil": "x"})
    assert not (tmp_path / "x").exists()


def _fail_in_staging(monkeypatch, where: str, err: int):
    """Make one step of write_tree fail with ``OSError(err)`` naming the staging (temp) path."""
    import flutterquell.codegen.generate as gen

    def boom(path):
        raise OSError(err, os.strerror(err), str(path))
    if where == "write":
        real_open = open
        monkeypatch.setattr(gen, "open", lambda f, *a, **k: boom(f) if ".new." in str(f) else real_open(f, *a, **k),
                            raising=False)
    elif where == "mkdtemp":                      # a read-only or full output parent
        monkeypatch.setattr(gen.tempfile, "mkdtemp", lambda prefix, dir: boom(Path(dir) / (prefix + "x1y2z3")))
    elif where == "chmod":
        monkeypatch.setattr(gen.os, "chmod", lambda p, mode: boom(p))
    elif where == "rename":
        monkeypatch.setattr(gen.os, "rename", lambda src, dst: boom(src))


@pytest.fixture(scope="module")
def tiny_files(tiny_dir) -> dict:
    """The tiny design's double firmware as {name: text}, rendered once for the write tests
    (render is a pure function of the folder: test_generation_is_deterministic)."""
    return render(tiny_dir, "double")


@pytest.mark.parametrize("existing", [False, True])
@pytest.mark.parametrize("where, err", [("write", errno.ENOSPC), ("mkdtemp", errno.EROFS),
                                        ("chmod", errno.EPERM), ("rename", errno.ENOSPC)])
def test_write_failure_names_the_output_folder_and_leaves_no_temp(tiny_files, tmp_path, monkeypatch, where, err,
                                                                  existing):
    """Disk full / read-only while staging or swapping: one CodegenError naming the final folder
    and the OS reason (never the staging path), the previous folder intact, nothing left over.
    (Monkeypatched: the tests run as root, for whom a chmod-ed read-only folder is writable.)"""
    files = dict(tiny_files)
    out = (tmp_path / "fw").resolve()
    if existing:
        write_tree(out, files)
    before = {p.name: p.read_bytes() for p in out.iterdir()} if existing else None
    _fail_in_staging(monkeypatch, where, err)
    with pytest.raises(CodegenError) as e:
        write_tree(out, files)
    monkeypatch.undo()
    msg = str(e.value)
    assert msg.startswith(f"{out}: cannot write the firmware ({os.strerror(err)})"), msg
    assert ".new." not in msg and ".old." not in msg and "x1y2z3" not in msg
    assert [p.name for p in tmp_path.iterdir()] == (["fw"] if existing else [])     # no temp folder left
    if existing:
        assert {p.name: p.read_bytes() for p in out.iterdir()} == before


def test_cli_codegen_disk_full_is_exit_2_naming_the_firmware_folder(tiny_dir, tmp_path, monkeypatch, capsys):
    from flutterquell.cli import main
    d = _write_design(tmp_path / "d", _design(tiny_dir))
    _fail_in_staging(monkeypatch, "write", errno.ENOSPC)
    assert main(["codegen", str(d)]) == 2
    err = capsys.readouterr().err
    assert f"{(d / 'firmware').resolve()}: cannot write the firmware (No space left on device)" in err, err
    assert "Traceback" not in err and ".new." not in err
    assert not any(p.name.startswith(".firmware") for p in d.iterdir())


def test_main_codegen_writes_design_firmware(tiny_dir):
    out = main_codegen(tiny_dir, "float", prefix="ctl_tiny")
    assert out == (tiny_dir / "firmware").resolve()
    h = (out / "ctl_tiny_controller.h").read_text()
    assert '#include "ctl_tiny_controller.h"' in (out / "controller.h").read_text()      # forwarder
    assert "void ctl_tiny_step(ctl_tiny_state *s, const ctl_tiny_inputs *in, ctl_tiny_outputs *out);" in h
    assert "#define CTL_TINY_Y_ACC_A (2u)" in h
    assert "void ctl_tiny_shunt_step(" in (out / "ctl_tiny_shunt.h").read_text()
    assert json.loads((out / "manifest.json").read_text())["numeric_type"] == "float"


# --------------------------------------------------------------------------- cffi: step by step vs the Python reference


def _tolerances(coef, sc, y, v, ntype):
    """(u tolerance (m,), shunt tolerance (ns,), bounds) for the sequences y, v, as the runner's."""
    bc = ref.controller_error_bound(coef, ref.run_controller(coef, y)["local_terms"], ntype)
    bs = ref.shunt_error_bound(sc, ref.run_shunt(sc, v)["local_terms"], ntype)
    if ntype == "double":                # firmware and numpy reference each within the bound
        return 2.0 * bc["u"], 2.0 * bs["i"], bc, bs
    return bc["u"], bs["i"], bc, bs


@pytest.mark.parametrize("which", ["dual", "tiny"])
def test_split_reference_is_the_unsplit_law_with_consistent_precomputes(designs, which):
    """Issue #17: the output / update split (r = (y - y_off) - yp, u = sat(up - KM r), with yp and
    up precomputed by the update) is the same law as u = sat(-K (xp + M (y - y_off - C xp - D u_prev)))
    in exact arithmetic, so in double the two agree to rounding (1e-12 of full scale: a few hundred
    ulps of sums of ~30 terms); after every step, reset and fault, yp = C xp + D u_prev and
    up = -K xp hold (zero after a zeroing). The tiny design has D != 0 and a y_offset."""
    design = _design(designs[which])
    c = ref.ControllerCoefficients.from_design(design, "double")
    law = ref.FirmwareController(c)
    y = ref.controller_inputs(design, c)
    zeroed = 0
    for k, row in enumerate(y):
        xp, u_prev = law.xp.copy(), law.u.copy()
        u = law.step(row)
        if law.word & fp.FAULT_MASK:
            assert np.all(u == 0.0), k
        else:
            r = (row - c.y_offset) - c.C @ xp - c.D @ u_prev if law.corrected else np.zeros(len(row))
            direct = np.clip(-c.K @ (xp + c.M @ r), -c.u_max, c.u_max)
            assert np.allclose(u, direct, rtol=0.0, atol=1e-12 * c.u_max), k
        scale = 1.0 + np.abs(c.C) @ np.abs(law.xp) + np.abs(c.D) @ np.abs(law.u)
        assert np.all(np.abs(law.yp - (c.C @ law.xp + c.D @ law.u)) <= 1e-14 * scale), k
        assert np.all(np.abs(law.up + c.K @ law.xp) <= 1e-14 * (1.0 + np.abs(c.K) @ np.abs(law.xp))), k
        if not np.any(law.xp):
            zeroed += 1
            assert not np.any(law.yp) and not np.any(law.up) and not np.any(law.u), k
    assert zeroed > 0                                 # the fault run of the sequence zeroed the estimate
    law.reset()
    assert not np.any(law.yp) and not np.any(law.up)


@needs_cc
@pytest.mark.parametrize("which", ["dual", "tiny"])
@pytest.mark.parametrize("ntype", ["double", "float"])
def test_cffi_step_matches_active_law(firmware, designs, cffi_cache, which, ntype):
    from flutterquell.design.control_law import ActiveLaw
    from flutterquell.harness.build import build
    fw = build(firmware[(which, ntype)], cache_dir=cffi_cache)
    assert build(firmware[(which, ntype)], cache_dir=cffi_cache).path == fw.path          # cached
    design = _design(designs[which])
    coef = ref.ControllerCoefficients.from_design(design, ntype)
    assert isinstance(ref.controller_law(coef), ActiveLaw)
    law = ref.FirmwareController(coef)
    sc = ref.ShuntCoefficients.from_design(design, ntype)
    # sequences different from the test vectors': reversed, scaled by a random 1 +- 10 %
    rng = np.random.default_rng(7)
    y0 = ref.controller_inputs(design, coef)
    y = y0[::-1].copy() * (1.0 + 0.1 * rng.standard_normal(y0.shape))
    v = ref.shunt_inputs(sc, design)[::-1] * 1.3
    if ntype == "float":
        y = y.astype(np.float32).astype(float)
        v = v.astype(np.float32).astype(float)
    tol_u, tol_i, bc, bs = _tolerances(coef, sc, y, v, ntype)
    rtol = 0.0
    ctl = fw.controller()
    worst = 0.0
    for k, row in enumerate(y):
        u_c = ctl.step(row).astype(float)
        u_p = law.step(row)
        err = np.abs(u_c - u_p)
        assert np.all(err <= rtol * np.abs(u_p) + tol_u), (k, u_c, u_p)
        worst = max(worst, float(np.max(err / (rtol * np.abs(u_p) + tol_u))))
        assert np.all(np.abs(u_c) <= coef.u_max)
        np.testing.assert_allclose(ctl.volts, u_c * coef.V_max, rtol=2 ** -23)
        assert ctl.fault == law.fault and ctl.fault_word == law.word
    sh = fw.shunt()
    slaw = sc.law()            # a scheduled design's: its region and off law, as the firmware's
    if sc.region is not None:  # at the design point, connected (design.json design_point_connected)
        op = (float(design["model"]["lambda"]), float((design["model"].get("thermal") or {}).get("amplitude_K", 0.0)))
        sh.set_operating_point(*op)
        slaw.set_operating_point(*op)
    worst_i = 0.0
    for k, row in enumerate(v):
        i_c = sh.step(row).astype(float)
        i_p = slaw.step(row)
        err = np.abs(i_c - i_p)
        assert np.all(err <= rtol * np.abs(i_p) + tol_i), (k, i_c, i_p)
        worst_i = max(worst_i, float(np.max(err / (rtol * np.abs(i_p) + tol_i))))
        assert np.all(np.abs(i_c) <= sc.i_max) and sh.fault == slaw.fault and sh.fault_word == slaw.word
    print(f"{which} {ntype}: worst |error|/tolerance controller {worst:.3g}, shunt {worst_i:.3g}; "
          f"bound u {bc['u']}, noise gain {bc['noise_gain']:.3g}, rho {bc['rho']:.6f}; bound i {bs['i']}")


@needs_cc
def test_float_firmware_error_against_exact_design(firmware, designs, cffi_cache):
    """Informational: float firmware vs the *unrounded* double design (arithmetic + coefficient rounding)."""
    from flutterquell.harness.build import build
    design = _design(designs["dual"])
    ctl = build(firmware[("dual", "float")], cache_dir=cffi_cache).controller()
    exact = ref.FirmwareController(ref.ControllerCoefficients.from_design(design, "double"))
    coef = ref.ControllerCoefficients.from_design(design, "float")
    y = ref.controller_inputs(design, coef)
    e = max(float(np.max(np.abs(ctl.step(r).astype(float) - exact.step(r)))) for r in y)
    print(f"paper-dual float firmware vs double design: max |u error| = {e:.3g} (u_max = 1)")
    assert e < 0.05


@needs_cc
@pytest.mark.parametrize("ntype", ["double", "float"])
def test_invalid_reading_dropped_then_fault_and_restart(firmware, designs, cffi_cache, ntype):
    """One invalid reading (NaN, +-Inf, beyond the range) is a prediction-only step with no
    fault; FAULT_AFTER in a row give a zero command, the sensor's fault bit and a zero
    estimate; valid data restarts the law from zero (as the reference); reset clears."""
    from flutterquell.harness.build import build
    fw = build(firmware[("tiny", ntype)], cache_dir=cffi_cache)
    design = _design(designs["tiny"])
    coef = ref.ControllerCoefficients.from_design(design, ntype)
    ctl, law = fw.controller(), ref.FirmwareController(coef)
    y = ref.controller_inputs(design, coef)[:40]
    for row in y:
        ctl.step(row); law.step(row)
    assert np.any(ctl.xp != 0) and not ctl.fault
    tol = 1e-5 if ntype == "float" else 1e-12
    for bad in (math.nan, math.inf, -math.inf, 2.0 * coef.y_range[1]):
        xp = ctl.xp.copy()
        u = ctl.step([0.0, bad, 0.0]).copy()
        assert not ctl.fault and ctl.input_fault and ctl.invalid.tolist() == [False, True, False]
        np.testing.assert_allclose(u, law.step([0.0, bad, 0.0]), rtol=tol, atol=1e-7)
        np.testing.assert_allclose(ctl.xp, law.xp, rtol=1e-4 if ntype == "float" else 1e-10, atol=1e-9)
        assert np.any(ctl.xp != xp)                              # predicted, not frozen or zeroed
    for k in range(coef.fault_after):
        u = ctl.step([0.0, math.nan, 0.0])
        law.step([0.0, math.nan, 0.0])
    assert ctl.fault and ctl.fault_word & 2 and np.all(u == 0.0) and np.all(ctl.volts == 0.0)
    assert np.all(ctl.xp == 0.0) and np.all(ctl.u_prev == 0.0) and ctl.n_invalid == 4 + coef.fault_after
    u = ctl.step(y[5]).copy()                    # valid again: restarted from zero, fault stays latched
    assert ctl.fault and not ctl.input_fault and ctl.fault_word & fp.FAULT_MASK == 0
    np.testing.assert_allclose(u, law.step(y[5]), rtol=tol, atol=1e-6)
    ctl.reset()
    assert not ctl.fault and np.all(ctl.xp == 0.0) and ctl.n_invalid == 0
    sh = fw.shunt()
    i0 = sh.step([10.0, 20.0, 30.0]).copy()
    i = sh.step([10.0, math.nan, 30.0])           # each shunt on its own
    assert i[1] == 0.0 and np.all(i[[0, 2]] != 0.0) and not sh.fault and sh.invalid.tolist() == [False, True, False]
    assert sh.z1[1] == 0.0 and sh.z2[1] == 0.0 and i0[1] != 0.0
    for _ in range(coef.fault_after):
        sh.step([10.0, math.nan, 30.0])
    assert sh.fault and sh.fault_word & 2 and not sh.fault_word & 5
    sh.reset()
    assert not sh.fault


@needs_cc
@pytest.mark.parametrize("ntype", ["double", "float"])
def test_saturation_holds(firmware, designs, cffi_cache, ntype):
    from flutterquell.harness.build import build
    fw = build(firmware[("dual", ntype)], cache_dir=cffi_cache)
    design = _design(designs["dual"])
    coef = ref.ControllerCoefficients.from_design(design, ntype)
    sc = ref.ShuntCoefficients.from_design(design, ntype)
    ctl, sh = fw.controller(), fw.shunt()
    hit_u, hit_i = 0, 0
    for k in range(300):
        s = np.sin(0.37 * k)
        u = ctl.step(0.9 * coef.y_range * np.array([s, -s]))       # 0.9 of each sensor's range
        assert np.all(np.abs(u) <= coef.u_max) and np.all(np.abs(ctl.volts) <= coef.u_max * coef.V_max)
        hit_u += int(np.any(np.abs(u) == coef.u_max))
        # a square wave at 0.9 of each voltage range: the inductor current ramps at V/L into its
        # limit within a few samples of each reversal, whatever the design's R and L
        sq = 1.0 if (k // 50) % 2 == 0 else -1.0
        i = sh.step(0.9 * sc.v_range * np.array([sq, -sq]))
        assert np.all(np.abs(i) <= sc.i_max)
        hit_i += int(np.any(np.abs(i) == sc.i_max))
    assert hit_u > 100 and hit_i > 100
    assert np.all(sc.i_max <= np.array([s["current_limit_A"] for s in design["shunts"]]))  # float rounds inward


@needs_cc
def test_sanitizer_build_runs_clean(firmware, cffi_cache):
    from flutterquell.harness.build import sanitizer_env
    script = (
        "import sys, math, numpy as np\n"
        "from flutterquell.harness.build import build\n"
        "fw = build(sys.argv[1], cache_dir=sys.argv[2], sanitize=True)\n"
        "c = fw.controller(); s = fw.shunt()\n"
        "for k in range(500):\n"
        "    c.step([1e-4 * math.sin(0.1 * k), 2e-4, 1e-2]); s.step([100 * math.sin(0.09 * k), 3.0, -50.0])\n"
        "for k in range(12):\n"
        "    c.step([math.nan, 0, 0]); s.step([math.inf, 0, 0]); c.step([1e300, -1e300, math.inf])\n"
        "assert c.fault and s.fault\n"
        "print('sanitized ok')\n")
    r = subprocess.run([sys.executable, "-c", script, str(firmware[("tiny", "double")]), str(cffi_cache)],
                       env=sanitizer_env(), capture_output=True, text=True, timeout=120)
    assert r.returncode == 0 and "sanitized ok" in r.stdout, r.stdout + r.stderr
    assert "runtime error" not in r.stderr and "AddressSanitizer" not in r.stderr


# --------------------------------------------------------------------------- static analysis, cross build


def _misra_rule_texts(path: Path) -> Path:
    """A rule-texts file (one distinct text per rule), so findings on one line do not collapse."""
    lines = ["Appendix A Summary of guidelines", ""]
    for a in range(1, 24):
        for b in range(1, 21):
            lines += [f"Rule {a}.{b} Required", f"MISRA C:2012 rule {a}.{b}", ""]
    lines.append("Appendix B")
    path.write_text("\n".join(lines) + "\n")
    return path


# The fixed-point firmware of paper-dual: the same two advisory rules; 2.5 counts its format
# macros too (p + 2m + 2 n_shunts _FRAC macros: 10 more for paper-dual), 8.9 its
# row-scaled tables and their shift tables (RY, RYP, R_SHIFT, UP, NKM, U_SHIFT, ZX, M, Z_SHIFT,
# YC, YD, YP_SHIFT, NK, K_SHIFT, VQ, V_SHIFT, AB, AB_SHIFT, y_offset, y_range, u_max, shunt q,
# shift, i_max, v_range).
MISRA_CEILING_FIXED = {"misra-c2012-2.5": 28, "misra-c2012-8.9": 25}   # 2.5: + the 4 fault-word macros
# Since the committed paper-dual is gain-scheduled (the default, issue 26): 8.9 is the 25 above
# (the grid axes sched_lo/hi/inv/shift and fq_rows_q's full_scale limit are block-scope statics of
# the one function that uses each; the 7 grid tables G_* replace the 7 fixed-gain tables they are
# blended into); 2.5 + 6: the scheduling inputs' API for the caller (SCHED_LAMBDA_MIN/MAX,
# SCHED_T_MIN_K/MAX_K: the grid's range; SCHED_LAMBDA_FRAC, SCHED_T_FRAC: the inputs' Q formats),
# which the firmware itself has no use for


@pytest.mark.skipif(shutil.which("cppcheck") is None, reason="cppcheck is not installed")
@pytest.mark.parametrize("ntype", ["double", "fixed"])
def test_cppcheck_misra_findings_stay_under_ceiling(firmware, tmp_path, ntype):
    if ntype == "fixed":
        fw, ceiling = REPO / "firmware_c" / "generated" / "paper-dual" / "firmware-fixed", MISRA_CEILING_FIXED
    else:
        fw, ceiling = firmware[("dual", "double")], MISRA_CEILING
    texts = _misra_rule_texts(tmp_path / "rules.txt")
    addon = tmp_path / "misra.json"
    addon.write_text(json.dumps({"script": "misra.py", "args": [f"--rule-texts={texts}"]}))
    # the test runner is analysed too (it is the user of the API), its own findings not counted
    r = subprocess.run(["cppcheck", f"--addon={addon}", "--std=c99", "--enable=style,warning,performance,portability",
                        "-q", "--template={file}:{line}:{column}:{id}", "controller.c", "shunt.c", "test_runner.c"],
                       cwd=fw, capture_output=True, text=True, timeout=600)   # the scheduled fixed firmware:
    found = [ln.split(":") for ln in (r.stdout + r.stderr).splitlines() if ln.count(":") >= 3]   # > 2 min loaded
    firmware_findings = [f for f in found if f[0] in ("controller.c", "controller.h", "shunt.c", "shunt.h", "fq_util.h")
                         or f[0].endswith(("_controller.h", "_shunt.h"))]
    counts: dict = {}
    for f in firmware_findings:
        counts[f[3]] = counts.get(f[3], 0) + 1
    print("cppcheck misra findings in the firmware by rule:", dict(sorted(counts.items())))
    assert "misra-config" not in counts and "syntaxError" not in counts
    for rule, n in counts.items():
        assert n <= ceiling.get(rule, 0), f"{rule}: {n} findings (ceiling {ceiling.get(rule, 0)})"


@pytest.mark.skipif(shutil.which("arm-none-eabi-gcc") is None,
                    reason="arm-none-eabi-gcc is not installed (Debian: gcc-arm-none-eabi libnewlib-arm-none-eabi)")
def test_cortex_m4f_objects_build(firmware, tmp_path):
    work = tmp_path / "m4"
    shutil.copytree(firmware[("dual", "float")], work)
    r = subprocess.run(["make", "cortex-m4"], cwd=work, capture_output=True, text=True)
    print(r.stdout)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "text" in r.stdout and "controller.o" in r.stdout


@pytest.mark.skipif(shutil.which("valgrind") is None, reason="valgrind is not installed")
def test_instruction_count_benchmark(firmware):
    sys.path.insert(0, str(REPO / "benchmarks"))
    try:
        import firmware_speed
    finally:
        sys.path.pop(0)
    r = firmware_speed.measure(firmware[("dual", "double")])
    print(json.dumps(r, indent=1))
    # structural zeros skipped: displacement sensors see only q (14 of 28 columns of C), D = 0;
    # KM r (m p), correction, prediction, yp = C xp, up = -K xp
    assert r["controller"]["multiply_adds"] == 2 * 2 + 28 * 2 + 28 * 30 + 2 * 14 + 2 * 28
    assert r["controller"]["ratio"] < 5.0


# --------------------------------------------------------------------------- committed firmware


# The committed firmware against a fresh codegen of its design.json: tests/test_reproducible.py.


# ------------------------------------------------------------------- issue 17: a firmware a board team can merge


ARM_CC = shutil.which("arm-none-eabi-gcc")
CXX = shutil.which("g++") or shutil.which("clang++")
ARM_M4 = ["-mcpu=cortex-m4", "-mthumb", "-mfpu=fpv4-sp-d16", "-mfloat-abi=hard"]


@pytest.fixture(scope="session")
def firmware_all(designs, tmp_path_factory):
    """paper-dual firmware of every numeric type (fixed from the committed signal ranges)."""
    root = tmp_path_factory.mktemp("fw_all")
    ranges = REPO / "firmware_c" / "generated" / "paper-dual" / "firmware-fixed" / "signal_ranges.json"
    return {t: generate(designs["dual"], t, out_dir=root / t, ranges=ranges if t == "fixed" else None)
            for t in ("double", "float", "fixed")}


def _design_without_ranges(tiny_dir, tmp_path, big: float) -> Path:
    """The tiny design with every sensor range at ``big`` (the range check then only tests finiteness)."""
    d = _design(tiny_dir)
    for s in d["active"]["observer"]["sensors"]:
        s["range"] = big
    return _write_design(tmp_path / "norange", d)


@needs_cc
@pytest.mark.parametrize("ntype, huge", [("double", 3.4e304), ("float", 6.4e34)])
def test_a_huge_finite_reading_does_not_poison_the_law(tiny_dir, tmp_path, cffi_cache, ntype, huge):
    """Defect 1: with no range to reject it, one huge finite sample drove u and the state to
    NaN for good with fault = 0. Now a non-finite state is detected (NONFINITE bit, zero
    command, estimator reset) and 10,000 normal samples later the law is back on the
    trajectory of a law that never saw the sample."""
    from flutterquell.harness.build import build
    big = float(np.finfo(np.float64 if ntype == "double" else np.float32).max)
    fw = build(generate(_design_without_ranges(tiny_dir, tmp_path, big), ntype, out_dir=tmp_path / "fw"),
               cache_dir=cffi_cache)
    design = _design(tiny_dir)
    coef = ref.ControllerCoefficients.from_design(design, ntype)
    y = ref.controller_inputs(design, coef)[:200]
    y = y[np.all(np.isfinite(y) & (np.abs(y) < 1.0), axis=1)]
    hit, clean = fw.controller(), fw.controller()
    words = []
    for k in range(10_000):
        row = y[k % len(y)]
        bad = row.copy()
        if k == 50:
            bad[0] = huge
        u = hit.step(bad)
        words.append(hit.fault_word)
        assert np.all(np.isfinite(u)) and np.all(np.isfinite(hit.xp)), k
        clean.step(row)
    assert any(w & fp.FAULT_NONFINITE for w in words) and hit.fault
    np.testing.assert_allclose(hit.step(y[3]), clean.step(y[3]), rtol=0, atol=1e-6)


@needs_cc
@pytest.mark.parametrize("flag", ["-ffast-math", "-ffinite-math-only"])
def test_fast_math_build_is_refused(firmware_all, tmp_path, flag):
    """Defect 2: -ffast-math deleted the NaN guard; the build now stops with #error."""
    for t in ("double", "float"):
        r = subprocess.run([CC, "-std=c99", "-O2", flag, "-c", "controller.c", "-o", str(tmp_path / "c.o")],
                           cwd=firmware_all[t], capture_output=True, text=True)
        assert r.returncode != 0 and "fast-math" in r.stderr, (t, r.stderr)


@needs_cc
def test_no_exact_width_8bit_types(firmware_all, tmp_path):
    """Defect 3: TI C2000 / SHARC have no 8-bit type; every file compiles with them poisoned."""
    poison = tmp_path / "poison.h"
    poison.write_text("#include <stdint.h>\n#pragma GCC poison uint8_t int8_t\n")
    for t, fw in firmware_all.items():
        P = json.loads((fw / "manifest.json").read_text())["prefix"]
        for name in ("controller.h", f"{P}_controller.h", "controller.c", "shunt.h", f"{P}_shunt.h", "shunt.c",
                     "fq_util.h", "test_vectors.h"):
            assert not re.search(r"\bu?int8_t\b", (fw / name).read_text()), (t, name)
        for src in ("controller.c", "shunt.c", "test_runner.c"):
            r = subprocess.run([CC, *STRICT, "-O2", "-include", str(poison), "-c", src, "-o", str(tmp_path / "x.o")],
                               cwd=fw, capture_output=True, text=True)
            assert r.returncode == 0, (t, src, r.stderr)


@needs_cc
@pytest.mark.parametrize("ntype", ["double", "float", "fixed"])
def test_output_plus_update_equals_step_bit_for_bit(firmware_all, cffi_cache, ntype, dual_dir):
    """Defect 4: the split API; output + update reproduce step exactly (including the faults)."""
    from flutterquell.harness.build import build
    fw = build(firmware_all[ntype], cache_dir=cffi_cache)
    a, b = fw.controller(), fw.controller()
    design = json.loads((dual_dir / "design.json").read_text())
    y = ref.controller_inputs(design, ref.ControllerCoefficients.from_design(design, "double"))
    for k, row in enumerate(y):
        ua = np.array(a.step(row), copy=True)
        ub = np.array(b.output(row), copy=True)
        b.update()
        assert ua.tobytes() == ub.tobytes() and a.fault_word == b.fault_word, k
        assert a.xp.tobytes() == b.xp.tobytes(), k
        for name in ("yp", "up", "r", "u_prev"):             # the precomputes of the split agree too
            assert bytes(fw.ffi.buffer(getattr(a.state, name))) == bytes(fw.ffi.buffer(getattr(b.state, name))), k
    man = fw.manifest["multiply_adds"]
    assert man["controller_output"] + man["controller_update"] == man["controller_step"]
    # paper-dual: 2n = 28 states (14 modes), p = 2 displacement sensors (C sees q only: 14 columns),
    # m = 2 patches, D = 0. Between sample and command only u = sat(up - KM r): m p multiply-adds
    # (fixed point: also r = RY d + RYP yp, 2p, the unit coefficient of up, m, and the volts, m);
    # the update has the correction 2n p (fixed 2n (p + 1)), the prediction 2n (2n + m), the
    # precomputed yp = C xp (+ D u) and up = -K xp.
    nx, p, m = 28, 2, 2
    if ntype == "fixed":
        assert man["controller_output"] == 2 * p + m * (p + 1) + m
        assert man["controller_update"] == nx * (p + 1) + nx * (nx + m) + p * (nx + m) + m * nx
    else:
        assert man["controller_output"] == m * p
        assert man["controller_update"] == nx * p + nx * (nx + m) + p * 14 + m * nx
    h = (firmware_all[ntype] / f"{fw.prefix}_controller.h").read_text()
    assert f"({man['controller_output']} multiply-adds)" in h


def _linear_closed_loop(ctl, design, n_steps: int, nan_every: int, sensor: int = 0):
    """The design's discrete plant (x' = A x + B u, y = C x + D u_prev + y_offset) closed by the
    firmware, from a small modal perturbation; a NaN on one sensor every ``nan_every`` samples.
    Returns |x| at the start and at the end."""
    dm = design["active"]["discrete_model"]
    A, B, C, D = (np.asarray(dm[k], float) for k in "ABCD")
    yoff = np.asarray(design["active"]["observer"].get("y_offset") or np.zeros(C.shape[0]), float)
    x = np.zeros(A.shape[0])
    x[0], x[1] = 1.0, 0.5                                  # the first two modes
    x *= 1e-4 / float(np.max(np.abs(C @ x)))             # largest reading 0.1 mm (0.1 h)
    u = np.zeros(B.shape[1])
    x0 = float(np.linalg.norm(x))
    peak = x0
    for k in range(n_steps):
        y = C @ x + D @ u + yoff
        if k % nan_every == nan_every - 1:
            y[sensor] = math.nan
        u = np.array(ctl.step(y), float)
        x = A @ x + B @ u
        peak = max(peak, float(np.linalg.norm(x)))
        assert np.isfinite(peak), k
    return x0, float(np.linalg.norm(x)), peak


@needs_cc
def test_a_nan_every_20_samples_on_one_sensor_keeps_the_loop_stable(firmware_all, cffi_cache, dual_dir):
    """Defect 5: resetting the whole estimate on every invalid sample made paper-dual's loop
    diverge in the linear plant; dropping the sample (prediction only) keeps it stable over
    10^5 steps (the open-loop plant at the design point is unstable: the loop does the work)."""
    from flutterquell.harness.build import build
    design = json.loads((dual_dir / "design.json").read_text())
    A = np.asarray(design["active"]["discrete_model"]["A"], float)
    rho_open = float(np.max(np.abs(np.linalg.eigvals(A))))
    ctl = build(firmware_all["double"], cache_dir=cffi_cache).controller()
    x0, x_end, peak = _linear_closed_loop(ctl, design, 100_000, 20)
    print(f"open-loop spectral radius {rho_open:.6f}; |x| {x0:.3g} -> {x_end:.3g} (peak {peak:.3g})")
    assert x_end < 1e-3 * x0 and not ctl.fault and ctl.n_invalid == 5000
    # the old policy (design.control_law.ActiveLaw: every NaN resets the estimate) does not decay
    # on paper-single's loop, where the issue found it (it grows to the saturated oscillation);
    # the firmware's policy decays there too
    single = json.loads((REPO / "firmware_c" / "generated" / "paper-single" / "design.json").read_text())
    coef = ref.ControllerCoefficients.from_design(single, "double")
    s0, s_old, _ = _linear_closed_loop(ref.controller_law(coef), single, 20_000, 20)
    _, s_new, _ = _linear_closed_loop(ref.FirmwareController(coef), single, 20_000, 20)
    assert s_old > 100 * s0 and s_new < 1e-3 * s0


@needs_cc
@pytest.mark.skipif(CXX is None, reason="no C++ compiler")
def test_cpp_caller_links_double_and_fixed_in_one_image(firmware_all, tmp_path, dual_dir):
    """Defect 8: extern "C", prefixed (type-encoding) names, the design SHA-256 and the
    generator version readable at run time; the double and fixed builds of one case link
    together into one C++ program; the section macros reach the object file."""
    d, q = firmware_all["double"], firmware_all["fixed"]
    sha = hashlib.sha256((dual_dir / "design.json").read_bytes()).hexdigest()
    main = tmp_path / "main.cpp"
    main.write_text(
        '#include <cstdio>\n#include <cstring>\n'
        f'#include "{d}/fq_paper_dual_d_controller.h"\n#include "{d}/fq_paper_dual_d_shunt.h"\n'
        f'#include "{q}/fq_paper_dual_q_controller.h"\n#include "{q}/fq_paper_dual_q_shunt.h"\n'
        "int main() {\n"
        "  fq_paper_dual_d_state sd; fq_paper_dual_d_inputs id; fq_paper_dual_d_outputs od;\n"
        "  fq_paper_dual_q_state sq; fq_paper_dual_q_inputs iq; fq_paper_dual_q_outputs oq;\n"
        "  std::memset(&id, 0, sizeof id); std::memset(&iq, 0, sizeof iq); iq.valid = 3u;\n"
        "  fq_paper_dual_d_init(&sd); fq_paper_dual_q_init(&sq);\n"
        "  fq_paper_dual_d_step(&sd, &id, &od);\n"
        "  fq_paper_dual_q_output(&sq, &iq, &oq); fq_paper_dual_q_update(&sq, &iq, &oq);\n"
        "  fq_paper_dual_d_shunt_state hs; fq_paper_dual_d_shunt_init(&hs);\n"
        '  std::printf("%s %s %s %u %u\\n", fq_paper_dual_d_design_sha256, fq_paper_dual_q_design_sha256,\n'
        "              fq_paper_dual_d_generator_version, (unsigned)od.fault, (unsigned)oq.fault);\n"
        "  return 0;\n}\n")
    objs = []
    for tag, fw in (("d", d), ("q", q)):
        for src in ("controller.c", "shunt.c"):
            o = tmp_path / f"{tag}_{src}.o"
            subprocess.run([CC, *STRICT, "-O2", "-c", str(fw / src), "-o", str(o)], check=True)
            objs.append(str(o))
    exe = tmp_path / "both"
    r = subprocess.run([CXX, "-std=c++11", "-Wall", "-Wextra", "-Werror", str(main), *objs, "-o", str(exe)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    out = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.split()
    assert out[:2] == [sha, sha] and out[2:5] == ["flutterquell", "codegen", "0.1.0"] and out[5:] == ["0", "0"]
    # section hooks: -D<PREFIX>_RAMFUNC puts the step functions where a linker script wants them
    o = tmp_path / "sect.o"
    subprocess.run([CC, *STRICT, "-O2", '-DFQ_PAPER_DUAL_D_RAMFUNC=__attribute__((section(".ramfunc")))',
                    '-DFQ_PAPER_DUAL_D_DATA_SECTION=__attribute__((section(".fq_tables")))',
                    "-c", str(d / "controller.c"), "-o", str(o)], check=True)
    heads = subprocess.run(["objdump", "-h", str(o)], capture_output=True, text=True, check=True).stdout
    assert ".ramfunc" in heads and ".fq_tables" in heads


@pytest.mark.skipif(ARM_CC is None, reason="arm-none-eabi-gcc is not installed")
@pytest.mark.parametrize("opt", ["-O2", "-Os"])
def test_arm_build_matrix_every_type(firmware_all, tmp_path, opt):
    """Defect 9: arm-none-eabi-gcc -O2 -Werror failed with -Waggressive-loop-optimizations in
    the fq_dot tail loops; every type now builds at -O2 and -Os (Cortex-M4F)."""
    for t, fw in firmware_all.items():
        for src in ("controller.c", "shunt.c"):
            r = subprocess.run([ARM_CC, *STRICT, *ARM_M4, opt, "-c", src, "-o", str(tmp_path / f"{t}{src}.o")],
                               cwd=fw, capture_output=True, text=True)
            assert r.returncode == 0, (t, src, opt, r.stderr)


def test_structural_zeros_skipped_and_integer_build_without_math_h(firmware_all):
    """Defect 10: the velocity half of C (displacement sensors), an all-zero D and y_offset and
    the shunt's a2 = 0 are not multiplied; the integer-only build does not include <math.h>."""
    c = (firmware_all["double"] / "controller.c").read_text()
    assert "fq_dot_d(fq_paper_dual_d_C[i], s->xp, 14u)" in c and "_D[" not in c and "u_prev, FQ_PAPER" not in c
    assert "- (c[4] * i)" not in (firmware_all["double"] / "shunt.c").read_text()
    for name in ("controller.c", "shunt.c"):
        text = (firmware_all["fixed"] / name).read_text()
        assert "#define FQ_INTEGER_ONLY\n#include \"fq_util.h\"" in text
    util = (firmware_all["fixed"] / "fq_util.h").read_text()
    assert "#ifndef FQ_INTEGER_ONLY\n#include <math.h>" in util


@needs_cc
def test_wrappers_refuse_wrong_shapes_and_dtypes(firmware_all, cffi_cache):
    """Issue 19 defect 8: a scalar, a broadcastable length-1 list, a (1, 2) array and strings
    were accepted; now exactly the documented shape of real numbers, else a clear ValueError."""
    from flutterquell.harness.build import build
    for t in ("double", "fixed"):
        fw = build(firmware_all[t], cache_dir=cffi_cache)
        ctl, sh = fw.controller(), fw.shunt()
        for bad, why in ((0.5, "shape"), ([0.5], "shape"), (np.zeros((1, 2)), "shape"),
                         (["1e-3", "1e-3"], "dtype"), ([1 + 0j, 0], "dtype"), ([True, False], "dtype"),
                         ([None, 1.0], "dtype")):
            with pytest.raises(ValueError, match=f"controller readings y: expected .*{why}|{why}"):
                ctl.step(bad)
        with pytest.raises(ValueError, match=r"shunt voltages v: expected shape \(2,\)"):
            sh.step([1.0, 2.0, 3.0])
        ctl.step([1e-4, -2e-4])
        ctl.step(np.array([1, 2], dtype=np.int64) * 0)             # integers are real numbers


@pytest.mark.skipif(ARM_CC is None, reason="arm-none-eabi-gcc is not installed")
def test_interrupt_example_cross_compiles(tmp_path):
    """firmware_c/examples/cortex_m4_isr.c (10 kHz controller ISR: ADC -> output -> DAC ->
    update; 20 kHz shunt ISR; overrun counters) against the committed paper-dual fixed firmware."""
    fw = REPO / "firmware_c" / "generated" / "paper-dual" / "firmware-fixed"
    ex = REPO / "firmware_c" / "examples" / "cortex_m4_isr.c"
    for opt in ("-O2", "-Os"):
        for src in (ex, fw / "controller.c", fw / "shunt.c"):
            r = subprocess.run([ARM_CC, *STRICT, *ARM_M4, opt, "-I", str(fw), "-c", str(src),
                                "-o", str(tmp_path / (src.stem + opt + ".o"))], capture_output=True, text=True)
            assert r.returncode == 0, (src.name, opt, r.stderr)
    syms = subprocess.run(["arm-none-eabi-nm", str(tmp_path / "cortex_m4_isr-O2.o")], capture_output=True,
                          text=True, check=True).stdout
    assert "T CTL_IRQHandler" in syms and "T SHUNT_IRQHandler" in syms and "U fq_paper_dual_q_output" in syms
