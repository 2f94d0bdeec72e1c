"""The scheduled shunts (design/shunt_schedule.py): the off law reproduces the short circuit at
the modes, the switch is bumpless with hysteresis, the firmware follows the Python reference,
and a point the always-connected shunts destabilise is stable with them scheduled off."""
from __future__ import annotations

import json
import shutil
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from flutterquell.codegen import reference as ref
from flutterquell.codegen.generate import generate
from flutterquell.design import shunt_schedule as ss
from flutterquell.design.shunt import ShuntModel

ROOT = Path(__file__).resolve().parents[1]
SINGLE = ROOT / "firmware_c" / "generated" / "paper-single" / "design.json"
DUAL = ROOT / "firmware_c" / "generated" / "paper-dual"


def _one_mode(w=2 * np.pi * 140.0, zeta=0.01, k2=0.05, C=2.0e-7) -> ShuntModel:
    """One mode (mass-normalised, w rad/s) and one patch of capacitance C whose open circuit
    raises w^2 by the fraction k2: b^2 / C = k2 w^2."""
    b = np.sqrt(k2 * w * w * C)
    return ShuntModel(np.array([[w * w]]), np.array([[2 * zeta * w]]), np.array([[b]]), np.array([[C]]), 1, 1)


def _sampled_eigs(sm, Ts, cf) -> np.ndarray:
    """Continuous-equivalent eigenvalues (log z / Ts) of the sampled loop with biquads ``cf``."""
    Ad, Bd, C = ss.sampled_patch(sm, Ts)
    b0, b1, b2, a1 = (np.diag(cf[:, k]) for k in range(4))
    m, N = C.shape[0], Ad.shape[0]
    top = np.hstack([Ad + Bd @ b0 @ C, Bd, np.zeros((N, m))])
    mid = np.hstack([(b1 - a1 @ b0) @ C, -a1, b2])
    bot = np.hstack([C, np.zeros((m, m)), np.zeros((m, m))])
    z = np.linalg.eigvals(np.vstack([top, mid, bot])).astype(complex)
    return np.log(z[np.abs(z) > 1e-12]) / Ts                 # the deadbeat poles (z = 0) left out


@pytest.mark.parametrize("f_hz", [60.0, 140.0, 400.0])
def test_off_law_is_short_circuit_at_the_mode(f_hz):
    """The off law leaves V(k+1) = d(k) - d(k-1) ~ Ts^2 d2V_open/dt2 = -(w Ts)^2 V_open: at a mode
    it moves the short-circuit frequency towards the open-circuit one by the fraction -(w Ts)^2
    (closed form, first order in k2), i.e. the other way, by 0.2 % at 140 Hz and 20 kHz; its
    decay rate by the next order, (w Ts)^3 of the open-short frequency gap. Tolerances: 25 % of
    (w Ts)^2 on the fraction (measured 7-8 %: the (w Ts)^3 term and k2), 2 (w Ts)^3 on the
    decay rate. A resistive drain I = -V C_s / Ts instead moves the eigenvalue by ~ w Ts of the
    gap: more by the factor 1 / (w Ts) (8 at 400 Hz, 23 at 140 Hz; asserted: half of it)."""
    Ts, w = 5e-5, 2 * np.pi * f_hz
    sm = _one_mode(w)
    s_sc = sm.short_circuit_eigenvalues(); s_sc = s_sc[np.argmax(s_sc.imag)]
    K_oc = sm.Ka + sm.b @ np.linalg.inv(sm.Cs) @ sm.b.T                     # open: no current
    s_oc = np.linalg.eigvals(np.block([[np.zeros((1, 1)), np.eye(1)], [-K_oc, -sm.Cq]]))
    s_oc = s_oc[np.argmax(s_oc.imag)]
    off = np.array([ss.off_coefficients(sm.Cs[0, 0], Ts)])
    s = _sampled_eigs(sm, Ts, off)
    s_off = s[np.argmin(np.abs(s - s_sc))]
    gap = s_oc.imag - s_sc.imag
    frac = (s_off.imag - s_sc.imag) / gap
    wT2 = (w * Ts) ** 2
    assert abs(frac + wT2) <= 0.25 * wT2, (frac, -wT2)
    assert abs(s_off.real - s_sc.real) <= 2 * (w * Ts) ** 3 * abs(gap)
    # the resistive drain (b0 = -g, a1 = 0) is the first-order error the prediction removes
    drain = np.array([[-sm.Cs[0, 0] / Ts, 0.0, 0.0, 0.0, 0.0]])
    s = _sampled_eigs(sm, Ts, drain)
    s_dr = s[np.argmin(np.abs(s - s_sc))]
    assert abs(s_dr - s_sc) > 0.5 / (w * Ts) * abs(s_off - s_sc)


def test_off_law_drains_deadbeat():
    """Without the strain (b = 0) the off loop's poles are at z = 0: the patch charge is gone in
    two samples. With the capacitance C = C_s / a off its nominal value the poles are the roots
    of z^2 - (2 - 2a) z + (1 - a): inside the unit circle for 0 < a < 4/3, i.e. C above 0.75 x
    nominal (the design's tolerance is +-10 %)."""
    Ts = 5e-5
    sm = replace(_one_mode(), b=np.zeros((1, 1)))
    Ad, Bd, C = ss.sampled_patch(sm, Ts)
    assert (C @ Bd)[0, 0] == pytest.approx(Ts / sm.Cs[0, 0], rel=1e-12)   # V(k+1) = V(k) + Ts I / C
    g = sm.Cs[0, 0] / Ts
    for fC in (1.0, 0.7, 0.8, 0.9, 1.1, 2.0, 10.0):
        a = Ts / (fC * sm.Cs[0, 0])
        b0, b1 = -2 * g, g
        # state [V, z1, v_prev]: V' = V + a (b0 V + z1), z1' = b1 V + (b0 V + z1)
        J = np.array([[1 + a * b0, a, 0.0], [b1 + b0, 1.0, 0.0], [1.0, 0.0, 0.0]])
        rho = np.max(np.abs(np.linalg.eigvals(J)))
        # exact: fC is one of the literals of the loop's tuple, never computed
        if fC == 1.0:
            assert rho < 1e-6                        # deadbeat
        assert (rho < 1.0) == (fC > 0.75), (fC, rho)


def _region(on_cells, lam=(200.0, 300.0, 400.0, 500.0), T=(0.0, 10.0, 20.0)) -> ss.Region:
    return ss.Region(np.array(lam), np.array(T), np.array(on_cells, bool), 5.0, 0.5)


def test_region_hysteresis_and_invalid_inputs():
    """Enter with all four shifted points in on-cells, leave with none; outside the box and
    with an invalid input off (not every cell is on), connected when every cell is."""
    r = _region([[False, True, True], [False, True, True]])
    assert not r.next_connected(False, 302.0, True, 5.0, True)       # 2 h from the edge needed
    assert r.next_connected(False, 306.0, True, 5.0, True)
    assert r.next_connected(True, 297.0, True, 5.0, True)            # held within h outside
    assert not r.next_connected(True, 294.0, True, 5.0, True)
    assert r.next_connected(False, 450.0, True, 0.0, True)           # box edge: clamped corners
    assert not r.next_connected(True, 501.0, True, 5.0, True)        # outside the box
    assert not r.next_connected(True, 450.0, False, 5.0, True)
    assert _region([[True] * 3] * 2).next_connected(False, np.nan, False, 0.0, True)


def _scheduled_law(on_cells=((False, True, True), (False, True, True))):
    Ts, Cs = 5e-5, 2e-7
    sos = np.array([ref.shunt_coefficients(700.0, 6.0, 1.0 / (2 * np.pi * np.sqrt(6.0 * Cs)), Ts)])
    off = np.array([ss.off_coefficients(Cs, Ts)])
    return ref.ShuntLaw(sos, [0.04], None, 5, off, _region(on_cells)), sos, off


def test_switch_is_bumpless_and_a_status():
    """A change restarts the recursion: the first current is the new law's b0 v, limited; no
    current beyond the limit at any step; the off bit is a status (not latched as a fault)."""
    law, sos, off = _scheduled_law()
    law.set_operating_point(450.0, 5.0)
    law.reset()
    assert law.connected
    t = np.arange(400) * 5e-5
    v = 20.0 * np.sin(2 * np.pi * 130.0 * t)
    out = []
    for k, vk in enumerate(v):
        if k == 150:
            law.set_operating_point(250.0, 5.0)              # into the off region
        if k == 300:
            law.set_operating_point(450.0, 5.0)
        i = law.step([vk])
        out.append(float(i[0]))
        if k in (150, 300):
            b0 = (off if k == 150 else sos)[0, 0]
            assert i[0] == pytest.approx(np.clip(b0 * vk, -0.04, 0.04), rel=1e-12, abs=0)
        assert abs(i[0]) <= 0.04
        assert bool(law.word & ref.SHUNT_STATUS_OFF) == (150 <= k < 300)
        assert not law.fault                                      # a status: nothing latched
    assert law.switches == 2


def test_unscheduled_law_unchanged():
    """Without a region the law is the always-connected one (the scheduling inputs ignored)."""
    law, sos, _ = _scheduled_law()
    plain = ref.ShuntLaw(sos, [0.04], None, 5)
    plain.set_operating_point(250.0, 5.0)
    v = 5.0 * np.sin(np.arange(50) * 0.3)
    law.set_operating_point(450.0, 5.0); law.reset()
    assert [float(plain.step([x])[0]) for x in v] == [float(law.step([x])[0]) for x in v]


def _scheduled_single(tmp_path, passive_only: bool) -> Path:
    """paper-single (passive only: no controller to generate; the fixed point keeps its
    controller, whose committed signal ranges it needs) with a hand-made region (off below
    lambda 300)."""
    d = json.loads(SINGLE.read_text())
    if passive_only:
        d["active"] = None
        d.pop("schedule", None)
        d["parts"] = {"active": False, "passive": True, "passive_note": None}
    d["passive"]["schedule"] = {"lambda": [200.0, 300.0, 400.0, 500.0], "temperature": [0.0, 10.0, 20.0],
                                "cell_on": [[False, True, True], [False, True, True]],
                                "hysteresis_lambda": 5.0, "hysteresis_temperature": 0.5}
    out = tmp_path / "design"
    out.mkdir()
    (out / "design.json").write_text(json.dumps(d))
    return out


@pytest.mark.skipif(shutil.which("cc") is None, reason="no host C compiler")
@pytest.mark.parametrize("numeric_type", ["double", "float", pytest.param("fixed", marks=pytest.mark.slow)])
def test_firmware_follows_the_reference(tmp_path, numeric_type):
    """Strict-warning-free C whose host test (the vectors switch off and on) passes, and the
    compiled shunt against the Python reference over a sequence that crosses the region's edge
    both ways and reads an invalid input: the same connection at every step, currents within
    the numeric type's rounding (fixed point: bit-exact against its integer model, 30 s: slow)."""
    from flutterquell.harness import build
    from tests.test_codegen import compile_strict_and_make_test
    scheduled_passive = _scheduled_single(tmp_path, numeric_type != "fixed")
    ranges = None
    if numeric_type == "fixed":              # the committed signal ranges (no SIL run here)
        from flutterquell.codegen.generate import load_ranges
        ranges = load_ranges(SINGLE.parent / "firmware-fixed")
    fw_dir = generate(scheduled_passive, numeric_type, ranges=ranges)
    man = json.loads((fw_dir / "manifest.json").read_text())
    assert man["shunt_schedule"]["invalid_input"] == "off"
    srcs = ("shunt.c", "test_runner.c") if numeric_type != "fixed" else ("controller.c", "shunt.c", "test_runner.c")
    r = compile_strict_and_make_test(fw_dir, tmp_path, sources=srcs)
    assert "0 failed" in r.stdout
    fw = build.build(fw_dir)
    sh = fw.shunt()
    design = json.loads((scheduled_passive / "design.json").read_text())
    if numeric_type == "fixed":              # the bit-exact model of the fixed-point shunt
        from flutterquell.codegen import fixed_point as fx
        sc = ref.ShuntCoefficients.from_design(design, "double")
        law = fx.FixedShunt.from_coefficients(sc, ranges["shunt"])
    else:
        law = ref.ShuntCoefficients.from_design(design, numeric_type).law()
    rng = np.random.default_rng(3)
    reads = [(450.0, 5.0, True), (296.0, 5.0, True), (293.0, 5.0, True), (310.0, 15.0, True),
             (310.0, 15.0, False), (480.0, 19.0, True)]
    tol = {"double": 1e-12, "float": 1e-5, "fixed": 0.0}[numeric_type]
    for lam, T, ok in reads:
        sh.set_operating_point(lam, T, ok, True); law.set_operating_point(lam, T, ok, True)
        for _ in range(60):
            v = [float(rng.normal(0.0, 30.0))]
            i_c, i_r = float(sh.step(v)[0]), float(law.step(v)[0])
            assert sh.connected == law.connected
            assert abs(i_c - i_r) <= tol * max(1.0, abs(i_r) / 0.01)   # fixed: bit-exact
            assert int(sh.outputs.fault) == law.word
    assert law.switches >= 3


def _robust_shunts(design: dict) -> list:
    """The tolerance-robust (unconstrained) R-L values of a scheduled-shunt design: its own
    shunts (its do-no-harm record is that of these values always connected, ``constrained: false``)."""
    assert design["passive"]["do_no_harm"]["constrained"] is False and "schedule" in design["passive"]
    return [(s["R_ohm"], s["L_henry"]) for s in design["shunts"]]


@pytest.fixture(scope="module")
def dual_nominal():
    from flutterquell.harness import operating_point
    return operating_point.load_nominal(DUAL)


def test_destabilised_point_is_stable_scheduled_off(dual_nominal):
    """paper-dual at lambda 300, T 0 (the short-circuited panel decays at -11.6 1/s): its
    tolerance-robust shunts, always connected, destabilise it (the documented coalescence of
    shunt 2's 110 Hz with mode 1's branch, +21 1/s); with the region off there the off law's
    sampled loop is stable and within the do-no-harm rule of the short circuit."""
    from flutterquell.design.shunt_harm import HARM_TOL
    from flutterquell.harness import do_no_harm
    nom = dual_nominal
    shunts = _robust_shunts(nom.design)
    always = replace(nom, shunts=shunts, design={**nom.design, "passive": {}})
    a = do_no_harm.linear_at(always, 300.0, 0.0)
    assert a["open_stable"] and not a["passive_stable"]
    region = {"lambda": [200.0, 350.0, 800.0], "temperature": [0.0, 30.0], "cell_on": [[False, True]],
              "hysteresis_lambda": 5.0, "hysteresis_temperature": 1.0}
    sched = replace(always, design={**nom.design, "passive": {"schedule": region}})
    assert not do_no_harm.shunt_connected(sched.design, 300.0, 0.0)
    b = do_no_harm.linear_at(sched, 300.0, 0.0)
    assert b["passive_stable"]
    g_open, g_off = np.log(b["open_radius"]) / nom.Ts, np.log(b["passive_radius"]) / nom.Tsh
    assert g_off <= g_open + HARM_TOL * abs(g_open)
    assert do_no_harm.linear_at(sched, 450.0, 0.0)["passive_radius"] == \
        do_no_harm.linear_at(always, 450.0, 0.0)["passive_radius"]         # exact: the same R-L loop


def test_passive_intervals_know_the_region(dual_nominal):
    """The envelope's passive intervals (harness.stability.passive_unstable) judge each lambda with
    the loop the shunt firmware runs there: the R-L loop where the region connects the shunts, the
    off law's where it disconnects them, as each point's own linear verdict (do_no_harm.linear_at)."""
    from flutterquell.harness import do_no_harm, stability
    nom = dual_nominal
    shunts = _robust_shunts(nom.design)
    region = {"lambda": [200.0, 350.0, 800.0], "temperature": [0.0, 30.0], "cell_on": [[False, True]],
              "hysteresis_lambda": 5.0, "hysteresis_temperature": 1.0}
    sched = replace(nom, shunts=shunts, design={**nom.design, "passive": {"schedule": region}})
    f = stability.passive_unstable(sched.setup, shunts, 0.0, sched.design, sched.Tsh)
    always = stability.passive_unstable(sched.setup, shunts, 0.0)
    assert always(300.0) and not f(300.0)                 # destabilised connected, stable off
    for lam in (300.0, 450.0, 600.0):
        assert f(lam) == (not do_no_harm.linear_at(sched, lam, 0.0)["passive_stable"]), lam


@pytest.mark.parametrize("case", ["paper-single", "paper-dual", "paper-thermal-20", "paper-thermal-30"])
def test_design_prints_the_do_no_harm_line_of_a_scheduled_design(case):
    """``flutterquell design`` prints one line on ``passive.do_no_harm``: for scheduled shunts
    (no ``unconstrained`` record: their values are not moved) it names the schedule and the
    always-connected count, and never fails on the missing key (it raised KeyError)."""
    from flutterquell.cli import harm_line
    repo = Path(__file__).resolve().parent.parent
    d = json.loads((repo / "firmware_c" / "generated" / case / "design.json").read_text())
    harm = d["passive"]["do_no_harm"]
    line = harm_line(harm)
    assert harm["scheduled"] and "unconstrained" not in harm
    assert line.startswith("passive: scheduled shunts over lambda")
    assert (f"would harm {harm['harmed_nodes']} node(s)" in line) if harm["harmed_nodes"] else "harm none" in line
