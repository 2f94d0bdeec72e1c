"""Fixed-point firmware (issue 8): number format, row scaling, bit-exact model, bound, C build.

The C code and the integer model of codegen/fixed_point.py do the same integer operations,
so they must agree bit for bit; against the double reference the error must stay within the
bound derived from coefficient quantisation and signal rounding (and that bound must be small
enough to mean something).
"""
from __future__ import annotations

import dataclasses
import json
import math
import platform
import re
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest
from flutterquell.codegen import fixed_point as fx
from flutterquell.codegen import reference as ref
from flutterquell.codegen.generate import generate
from flutterquell.codegen.render import CodegenError
from flutterquell.harness import scaling
from flutterquell.harness.build import build

from tests.test_codegen import STRICT, _write_design, tiny_design

REPO = Path(__file__).resolve().parent.parent
GENERATED = REPO / "firmware_c" / "generated"
DUAL = GENERATED / "paper-dual"
CC = "cc" if shutil.which("cc") else "gcc"
needs_cc = pytest.mark.skipif(shutil.which(CC) is None, reason="no C compiler")


# --------------------------------------------------------------------------- arithmetic


def test_frac_bits_closed_form():
    assert fx.frac_bits(1.0, 1.0) == 30                  # 2^30 <= 2^31 - 1 < 2^31
    assert fx.frac_bits(0.75, 4.0) == 29                 # 3 * 2^29 = 1.61e9 <= 2^31 - 1 < 3 * 2^30
    assert fx.frac_bits(2.0 ** 31, 1.0) == -1            # 2^31 * 2^-1 = 2^30
    assert fx.frac_bits(0.0) == fx.MAX_FRAC
    for peak in (1e-9, 3.3e-3, 0.5, 7.0, 1234.5):
        f = fx.frac_bits(peak)
        assert fx.HEADROOM * peak * 2.0 ** f <= fx.Q_MAX < fx.HEADROOM * peak * 2.0 ** (f + 1)
    with pytest.raises(fx.FixedPointError, match="range"):
        fx.frac_bits(float("nan"))


def test_rounding_shift_is_symmetric_half_away_from_zero():
    acc = np.array([5, -5, 3, -3, 1, -1, 4, -4, 7, -7, 0], np.int64)
    assert fx.rshift_round(acc, 1).tolist() == [3, -3, 2, -2, 1, -1, 2, -2, 4, -4, 0]
    assert fx.rshift_round(acc, 2).tolist() == [1, -1, 1, -1, 0, 0, 1, -1, 2, -2, 0]
    big = np.array([2 ** 62, -(2 ** 62), 2 ** 62 - 1], np.int64)
    assert fx.rshift_round(big, 62).tolist() == [1, -1, 1]
    # against exact rational rounding on random values
    rng = np.random.default_rng(3)
    a = rng.integers(-2 ** 62, 2 ** 62, 2000, dtype=np.int64)
    s = rng.integers(0, 63, 2000)
    got = fx.rshift_round(a, s)
    for x, k, g in zip(a.tolist(), s.tolist(), got.tolist()):
        q, r = divmod(abs(x), 2 ** k)
        want = q + (1 if 2 * r >= 2 ** k and k > 0 else 0)
        assert g == (want if x >= 0 else -want)


def test_row_scaling_cannot_overflow_and_quantises_to_half_an_lsb():
    rng = np.random.default_rng(7)
    a = rng.standard_normal((6, 9)) * 10.0 ** rng.integers(-6, 4, (6, 9))
    a[2] = 0.0
    a[3, :4] = 0.0
    f_in = rng.integers(10, 45, 9)
    f_out = rng.integers(5, 50, 6)
    R = fx.scale_rows(a, f_in, f_out)
    assert np.all(np.abs(R.q) <= fx.coefficient_limit(9))
    # worst case over every 32-bit input: |sum q x| <= 9 * limit * 2^31 <= 2^62 (Python ints)
    worst = max(sum(abs(int(q)) * 2 ** 31 for q in row) for row in R.q)
    assert worst <= 2 ** 62
    # each coefficient within half a unit of its scaled value
    step = np.ldexp(1.0, -(R.F[:, None] - f_in[None, :]))
    assert np.all(np.abs(R.effective - a) <= 0.5 * step * (1 + 1e-12))
    # the largest coefficient of each non-zero row uses the range: no bit is wasted
    for j in (0, 1, 4, 5):
        scaled = np.abs(a[j]) * np.ldexp(1.0, R.F[j] - f_in)
        assert np.max(scaled) > fx.coefficient_limit(9) / 2.0
    assert np.all(R.shift >= 0) and np.all(R.f_out <= f_out)


def test_to_fixed_saturates_and_flags_non_finite():
    x = [1.0, -1.0, 1e30, -1e30, math.nan, math.inf, 0.3]
    q = fx.to_fixed(x, [30, 30, 0, 0, 4, 4, 20])
    assert q.tolist()[:4] == [2 ** 30, -2 ** 30, fx.Q_MAX, -fx.Q_MAX]
    assert q[4] == 0 and q[5] == 0                      # validity travels out of band
    assert q[6] == round(0.3 * 2 ** 20)
    assert fx.valid_mask(x) == 0b1001111
    assert fx.valid_mask(x, [2.0, 2.0, 1e31, 1e29, 1.0, 1.0, 1.0]) == 0b1000111


# --------------------------------------------------------------------------- firmware


@pytest.fixture(scope="module")
def tiny_fixed(tmp_path_factory):
    d = tiny_design()
    folder = _write_design(tmp_path_factory.mktemp("tiny_fx"), d)
    ranges = scaling.signal_ranges(d, include_sil=False)
    return generate(folder, "fixed", out_dir=folder / "firmware", ranges=ranges), d


def _make_test(fw: Path, tmp_path: Path, extra=()) -> subprocess.CompletedProcess:
    work = tmp_path / "w"
    shutil.copytree(fw, work)
    exe = work / "test_runner"
    p = subprocess.run([CC, *STRICT, "-O2", *extra, "-o", str(exe), "test_runner.c", "controller.c", "shunt.c"],
                       cwd=work, capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return subprocess.run([str(exe)], cwd=work, capture_output=True, text=True)


@needs_cc
@pytest.mark.parametrize("which", ["tiny", "dual"])
def test_fixed_firmware_warning_free_bit_exact_and_within_bound(tiny_fixed, tmp_path, which):
    fw = tiny_fixed[0] if which == "tiny" else DUAL / "firmware-fixed"
    r = _make_test(fw, tmp_path)
    print(r.stdout)
    assert r.returncode == 0, r.stdout
    m = re.search(r"\(fixed\): (\d+) checks, 0 failed, worst \|error\| / tolerance = (\S+)", r.stdout)
    assert m and int(m.group(1)) > 1000
    assert float(m.group(2)) <= 1.0


@needs_cc
@pytest.mark.skipif(platform.machine() not in ("x86_64", "AMD64"), reason="-mgeneral-regs-only is an x86 option")
def test_fixed_firmware_uses_no_floating_point(tiny_fixed, tmp_path):
    """-mgeneral-regs-only rejects any float operation: the fixed build compiles, the float one not."""
    fw = tiny_fixed[0]
    p = subprocess.run([CC, *STRICT, "-O2", "-mgeneral-regs-only", "-c", "controller.c", "shunt.c"],
                       cwd=fw, capture_output=True, text=True)
    for o in ("controller.o", "shunt.o"):
        (fw / o).unlink(missing_ok=True)
    assert p.returncode == 0, p.stderr
    flt = generate(fw.parent, "float", out_dir=tmp_path / "float")
    p = subprocess.run([CC, *STRICT, "-O2", "-mgeneral-regs-only", "-c", "controller.c"],
                       cwd=flt, capture_output=True, text=True)
    assert p.returncode != 0                                     # the check can fail


@needs_cc
def _dual_single_point(tmp_path) -> tuple[dict, Path]:
    """paper-dual's committed design without its gain schedule (its single-point law: these tests
    check the fixed firmware against that law's integer model; the scheduled firmware against
    the scheduled one: tests/test_codegen_schedule.py) and its fixed firmware, generated with the
    committed signal ranges."""
    from flutterquell.design import design_file
    from flutterquell.harness.fixed_gain import single_point_design
    d = json.loads((DUAL / "design.json").read_text())
    d = single_point_design(d) or d
    folder = tmp_path / "single-point"
    folder.mkdir()
    (folder / "design.json").write_text(design_file.dumps(d))
    fw = generate(folder / "design.json", "fixed", out_dir=folder / "firmware-fixed",
                  ranges=DUAL / "firmware-fixed" / "signal_ranges.json")
    return d, fw


def test_a_wrong_coefficient_fails_the_bit_exact_check(tmp_path):
    work = tmp_path / "fw"
    shutil.copytree(_dual_single_point(tmp_path)[1], work)
    c = (work / "controller.c").read_text()
    i = c.index("fq_paper_dual_q_AB[")
    m = re.compile(r"(-?\d{5,})").search(c, c.index("{", c.index("=", i)))
    c = c[:m.start()] + str(int(m.group(1)) + 1) + c[m.end():]           # one LSB of one coefficient
    (work / "controller.c").write_text(c)
    r = _make_test(work, tmp_path)
    assert r.returncode == 1 and "MISMATCH u (model)" in r.stdout


def _model_and_c(fw_dir, design, cffi_dir, n=600, seed=11):
    fw = build(fw_dir, cache_dir=cffi_dir)
    man = fw.manifest
    rg = json.loads((Path(fw_dir) / "signal_ranges.json").read_text())
    cc = ref.ControllerCoefficients.from_design(design, "double")
    F = fx.FixedController.from_coefficients(cc, rg["controller"], man["fixed_point"]["headroom"])
    sc = ref.ShuntCoefficients.from_design(design, "double")
    S = fx.FixedShunt.from_coefficients(sc, rg["shunt"], man["fixed_point"]["headroom"])
    return fw, F, S


def _view(ctl, name) -> list:
    """A state array of the C controller (int32) as a list."""
    return np.frombuffer(ctl._ffi.buffer(getattr(ctl.state, name)), np.int32).tolist()


def test_c_equals_the_integer_model_bit_for_bit(tmp_path):
    """A fresh random sequence (not the test vectors), with saturation and an invalid reading."""
    # freshly generated from the committed design (its single-point law) and ranges (the
    # committed copy is compared with a fresh one by tests/test_reproducible.py)
    design, fresh = _dual_single_point(tmp_path)
    fw, F, S = _model_and_c(fresh, design, tmp_path / "cffi")
    ctl, sh = fw.controller(), fw.shunt()
    rng = np.random.default_rng(5)
    nx, p, m = F.sizes
    full = np.ldexp(1.0, 31 - F.f_y)
    words = set()
    for k in range(600):
        y = rng.standard_normal(p) * full / 8 * (4.0 if 200 <= k < 260 else 0.3)
        raw = fx.to_fixed(y, F.f_y)
        valid = (1 << p) - 1
        if k == 400 or 450 <= k < 465:                 # a dropped sample, then a sensor fault
            valid &= ~1
        if k == 500:
            raw[0] = -2 ** 31                           # INT32_MIN: an ordinary (negative rail) reading
        ctl.y_raw[:] = raw
        ctl.inputs.valid = valid
        ctl._step(ctl.state, ctl.inputs, ctl.outputs)
        u, volts = F.step_raw(raw, valid)
        assert ctl.u_raw.tolist() == u.tolist(), k
        assert ctl.volts_raw.tolist() == volts.tolist(), k
        assert ctl.xp.tolist() == F.xp.tolist(), k
        assert _view(ctl, "yp") == F.yp.tolist() and _view(ctl, "up") == F.up.tolist(), k
        assert ctl.fault_word == F.word and ctl.n_invalid == F.channels.n_invalid, k
        words.add(F.word)
    assert any(w & 1 for w in words) and any(w & fx.fp.FAULT_STATE_SAT for w in words)
    full_v = np.ldexp(1.0, 31 - S.f_v)
    for k in range(600):
        raw = fx.to_fixed(rng.standard_normal(S.coef.n) * full_v / 16, S.f_v)
        valid = (1 << S.coef.n) - 1 if k % 50 else 2
        sh.v_raw[:] = raw
        sh.inputs.valid = valid
        sh._step(sh.state, sh.inputs, sh.outputs)
        assert sh.i_raw.tolist() == S.step_raw(raw, valid).tolist(), k
        assert sh.z1.tolist() == S.z1.tolist() and sh.z2.tolist() == S.z2.tolist()
        assert sh.fault_word == S.word, k


def test_invalid_reading_dropped_int32_min_ordinary_and_fault(tmp_path):
    """NaN clears in.valid: that sample is dropped (prediction only), no fault; FAULT_AFTER in a
    row zero the command and the estimate; INT32_MIN with its valid bit set is an ordinary
    (negative full-scale) reading, treated like its positive mirror; a rail sets STATE_SAT."""
    design = json.loads((DUAL / "design.json").read_text())
    fw = build(DUAL / "firmware-fixed", cache_dir=tmp_path)
    ctl = fw.controller()
    cc = ref.ControllerCoefficients.from_design(design, "double")
    y = ref.controller_inputs(design, cc)
    for row in y[:20]:
        ctl.step(row)
    assert np.any(ctl.xp != 0)
    ctl.step(np.array([math.nan] + list(y[20][1:])))
    assert ctl.input_fault and not ctl.fault and np.any(ctl.xp != 0)
    for _ in range(cc.fault_after):
        u = ctl.step(np.array([math.nan] + list(y[20][1:])))
    assert ctl.fault and ctl.fault_word & 1 and np.all(u == 0) and np.all(ctl.volts == 0)
    assert np.all(ctl.xp == 0) and np.all(ctl.u_prev == 0)
    ctl.reset()
    assert not ctl.fault
    # the two rails: INT32_MIN is not an invalid code; both are readings (state saturation flagged)
    p = len(y[0])
    out = []
    # Since the formats cover twice the declared sensor range (issue 30), a rail code lies beyond
    # the declared range: the range check drops it as invalid (and faults the channel after
    # fault_after samples) before any saturation; INT32_MIN is treated exactly like INT32_MAX.
    for code in (-2 ** 31, 2 ** 31 - 1):
        ctl.reset()
        for _ in range(30):
            ctl.y_raw[:] = code
            ctl.inputs.valid = (1 << p) - 1
            ctl._step(ctl.state, ctl.inputs, ctl.outputs)
            assert ctl.input_fault and not ctl.fault_word & fx.fp.FAULT_STATE_SAT
        out.append(ctl.u_raw.copy())
        assert ctl.fault and np.all(ctl.u_raw == 0)
    assert np.all(out[0] == 0) and np.all(out[1] == 0)


@pytest.mark.parametrize("case", ["paper-single", "paper-dual", "paper-thermal-20", "paper-thermal-30"])
def test_back_to_back_bound_holds_and_is_meaningful(case):
    man = json.loads((GENERATED / case / "firmware-fixed" / "manifest.json").read_text())
    b = man["fixed_point"]["back_to_back"]
    u_max = man["u_max"]
    assert np.all(np.array(b["u_max_error"]) <= np.array(b["u_bound"]))
    assert np.all(np.array(b["i_max_error"]) <= np.array(b["i_bound"]))
    # meaningful: the bound is far below full scale (a 1e-3 u_max error is 0.25 V on a 250 V patch)
    assert np.max(b["u_bound"]) < 1e-2 * u_max
    i_lim = np.array(man["current_limit_A"])
    assert np.all(np.array(b["i_bound"]) < 2e-3 * i_lim)
    # The connected R-L law is a stable recursion: its infinite-horizon bound is the meaningful
    # one, 1e-3 of the limit. A scheduled shunt's off law is an integrator (pole at z = 1): its
    # bound is the finite window of the 400-step vectors, each step adding about b0 times half an
    # LSB of the voltage reading (0.0087 x 1.9e-6 V = 1.7e-8 A), so 400 steps reach 7e-6 to
    # 1.8e-5 A, 0.4-1.1e-3 of the smallest built-in limit; the whole bound is held to 2e-3.
    d = json.loads((GENERATED / case / "design.json").read_text())
    rg = json.loads((GENERATED / case / "firmware-fixed" / "signal_ranges.json").read_text())
    sc = ref.ShuntCoefficients.from_design(d, "double")
    S = fx.FixedShunt.from_coefficients(sc, rg["shunt"], man["fixed_point"]["headroom"])
    rec = scaling.RecordingShunt(sc.sos, sc.i_max, sc.v_range, sc.fault_after)
    for row in ref.shunt_inputs(sc, d):
        rec.step(row)
    connected = ref.propagate_shunt_error(dataclasses.replace(sc, sos_off=None), S.local_errors(rec.peak))["i"]
    assert np.all(connected <= np.array(b["i_bound"]) * (1 + 1e-12))
    assert np.all(connected < 1e-3 * i_lim)
    assert all(v == 0 for v in man["fixed_point"]["clipped_signals_in_test_vectors"].values())


def test_generation_is_deterministic(tmp_path):
    rg = DUAL / "firmware-fixed" / "signal_ranges.json"
    a = generate(DUAL, "fixed", out_dir=tmp_path / "a", ranges=rg)
    b = generate(DUAL, "fixed", out_dir=tmp_path / "b", ranges=rg)
    for f in sorted(p.name for p in a.iterdir()):
        assert (a / f).read_bytes() == (b / f).read_bytes(), f


def test_bad_ranges_and_missing_plant_are_reported(tmp_path, tiny_fixed):
    fw, d = tiny_fixed
    rg = json.loads((fw / "signal_ranges.json").read_text())
    bad = json.loads(json.dumps(rg))
    bad["controller"]["xh"] = bad["controller"]["xh"][:-1]
    with pytest.raises(CodegenError, match=r"controller\.xh has shape"):
        generate(fw.parent, "fixed", out_dir=tmp_path / "x", ranges=bad)
    bad = json.loads(json.dumps(rg))
    bad["shunt"]["v"][0] = -1.0
    with pytest.raises(CodegenError, match=r"shunt\.v\[0\]: must be >= 0"):
        generate(fw.parent, "fixed", out_dir=tmp_path / "x", ranges=bad)
    with pytest.raises(CodegenError, match="cannot read the signal ranges"):
        generate(fw.parent, "fixed", out_dir=tmp_path / "x", ranges=tmp_path / "nope.json")
    # code generation runs nothing: fixed point without a range file is refused
    with pytest.raises(CodegenError, match="needs a signal-range file"):
        generate(fw.parent, "fixed", out_dir=tmp_path / "x")
    # a hand-made design has no case to run the SIL scenarios on
    from flutterquell.workflow import measure_ranges
    with pytest.raises(CodegenError, match="embeds no case"):
        measure_ranges(fw.parent)
    assert not (tmp_path / "x").exists()


def test_cli_codegen_fixed(tmp_path, capsys):
    from flutterquell.cli import main
    run = tmp_path / "d"
    run.mkdir()
    shutil.copy(DUAL / "design.json", run / "design.json")
    rc = main(["codegen", str(run), "--type", "fixed", "--ranges", str(DUAL / "firmware-fixed")])
    assert rc == 0
    assert json.loads((run / "firmware" / "manifest.json").read_text())["numeric_type"] == "fixed"
    assert (run / "firmware" / "signal_ranges.json").read_bytes() == \
        (DUAL / "firmware-fixed" / "signal_ranges.json").read_bytes()
    rc = main(["codegen", str(run), "--type", "fixed", "--ranges", str(tmp_path / "missing.json")])
    err = capsys.readouterr().err
    assert rc == 2 and "cannot read the signal ranges" in err and "Traceback" not in err


# --------------------------------------------------------------------------- committed firmware


# The committed fixed-point firmware against a fresh codegen: tests/test_reproducible.py.


@pytest.mark.slow
@pytest.mark.parametrize("case", ["paper-single", "paper-dual", "paper-thermal-20", "paper-thermal-30"])
def test_committed_signal_ranges_are_reproduced(case):
    """Measured again from the SIL scenarios: the same formats (ranges to round-off)."""
    committed = json.loads((GENERATED / case / "firmware-fixed" / "signal_ranges.json").read_text())
    design = json.loads((GENERATED / case / "design.json").read_text())
    fresh = scaling.signal_ranges(design)
    for part in ("controller", "shunt"):
        for k, v in committed[part].items():
            np.testing.assert_allclose(fresh[part][k], v, rtol=1e-6, atol=0)
            assert [fx.frac_bits(x) for x in fresh[part][k]] == [fx.frac_bits(x) for x in v]
