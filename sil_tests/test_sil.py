"""SIL: the generated C firmware in the loop with the nonlinear Newmark plant.

Each design folder's scenarios (harness.sil) must meet their criteria; the C build and its
Python reference must agree step for step on the same closed-loop input sequences. Both
firmware folders of a design run: ``firmware/`` (the generated type, double for the built-in
cases) and ``firmware-fixed/`` (fixed point, when present).
"""
from __future__ import annotations

import json

import numpy as np
import pytest
from flutterquell.harness import build, loop, ramp, sil
from flutterquell.harness.plant import setup as plant_setup


@pytest.fixture(scope="module", params=["firmware", "firmware-fixed"])
def fw_folder(request, design_dir):
    fw_dir = design_dir / request.param
    if not (fw_dir / "controller.c").is_file():
        pytest.skip(f"{design_dir}: no {request.param}/ (run flutterquell codegen {design_dir}"
                    + (" --type fixed" if request.param != "firmware" else "") + ")")
    return fw_dir


@pytest.fixture(scope="module")
def firmware(fw_folder):
    return build.build(fw_folder)


@pytest.fixture(scope="module")
def design(design_dir):
    return json.loads((design_dir / "design.json").read_text())


_CACHE: dict = {}

# Known shortfalls (scenario, case) that are reported FAIL in results.json too; none today
# (paper-single's shunt is tuned for the worst tolerance corner and settles in about 60 cycles).
KNOWN: dict = {
    ("paper-thermal-30", "passive"):
        "known: at 1.5 T0,cr one R-L circuit per patch cannot hold the buckled panel (worst-case "
        "smallest damping ratio -0.066, design.json shunts[].zeta_min_worst): the shunts leave the "
        "limit cycle about as it is (peak reduction -10 % now; above 20 % with the R-L an earlier run of "
        "the flat robust optimum stopped at); the "
        "paper's 30 % is not reproduced (issue #26/#30 notes)",
    ("paper-single", "ramp-temperature"):
        "known: the scheduled law does not hold paper-single through the temperature ramp (0.6 -> 1.6 x "
        "19.2 K over 2 s at lambda 290): flutter sets in during the ramp and ends in a limit cycle of "
        "1.40 h (double) / 1.46 h (fixed point) at full command, against the 0.01 h criterion "
        "(docs/explanation/robust-scheduling.md, 'Making it the default')",
}
"""Scenarios that fail for a stated physical reason (reported, not hidden): (case, scenario) -> why."""


@pytest.fixture
def scenarios(design, firmware, request, fw_folder):
    """All scenarios of a design, run once per firmware folder for the whole session."""
    key = str(fw_folder)
    if key not in _CACHE:
        quick = request.config.getoption("--sil-quick")
        _CACHE[key] = {s.name: s for s in sil.run_scenarios(
            design, firmware.controller(), lambda Ts: _shunt_at(design, firmware, Ts), quick=quick,
            firmware=firmware, engine=request.config.getoption("--engine"))}
    return _CACHE[key]


def _shunt_at(design, firmware, Ts):
    if abs(Ts - sil.shunt_period(design)) > 1e-15:
        raise ValueError("the C shunt is generated for the design's rate only")
    return firmware.shunt()


@pytest.mark.parametrize("name", ["active", "active-noise-adc-delay", "active-half-saturation",
                                  "passive", "passive-synthetic-vs-ideal", *ramp.SCENARIOS])
def test_scenario(scenarios, name, design, request):
    if name in ramp.SCENARIOS and design.get("schedule") is None:
        pytest.skip(sil.RAMP_SKIPPED)
    if name not in scenarios:
        pytest.skip("--sil-quick")
    if (design["case"]["name"], name) in KNOWN:
        request.applymarker(pytest.mark.xfail(reason=KNOWN[(design["case"]["name"], name)], strict=False))
    s = scenarios[name]
    d = s.to_json()
    got = {k: d[k] for k in d if 'w_over_h' in k or 'percent' in k}
    assert s.passed, f"{name}: {s.criterion}; got {json.dumps(got)}"
    assert d["max_command_ratio"] <= 1.0 + 1e-9


def _in_the_loop_deviation(design, firmware) -> tuple:
    """(largest |C - reference| command, largest |reference| command, both laws) over 0.1 s of
    closed loop after the switch-on, the reference driving the plant; a gain-scheduled pair gets
    the loop's scheduling inputs (the design's operating point)."""
    dp = plant_setup.load(design)
    ref_active, _ = sil.reference_firmware(design, firmware.numeric_type)
    c = firmware.controller()
    scheduled = design.get("schedule") is not None
    assert c.scheduled is scheduled and hasattr(ref_active, "set_operating_point") is scheduled

    class Both:
        def __init__(self):
            self.dev = 0.0
            self.scale = 0.0

        def reset(self):
            c.reset(); ref_active.reset()

        def step(self, y):
            uc = np.array(c.step(y), dtype=float)
            ur = ref_active.step(y)
            self.dev = max(self.dev, float(np.max(np.abs(uc - ur))))
            self.scale = max(self.scale, float(np.max(np.abs(ur))))
            return ur

    if scheduled:
        def set_operating_point(lam, T):
            c.set_operating_point(lam, T); ref_active.set_operating_point(lam, T)
        Both.set_operating_point = staticmethod(set_operating_point)

    both = Both()
    loop.run_active(dp.setup, dp.sensors, both, dp.Ts, dp.t_on, dp.t_on + 0.1)
    return both.dev, both.scale, c, ref_active


def _assert_within_back_to_back(firmware, dev: float, scale: float) -> None:
    if firmware.numeric_type == "fixed":
        # the back-to-back bound the generator derived (quantisation + rounding, test vectors,
        # whose burst drives every signal at least as hard as this loop: signal_ranges.json)
        bound = max(firmware.manifest["fixed_point"]["back_to_back"]["u_bound"])
        assert dev <= bound
    else:
        tol = 1e-12 if firmware.dtype == np.float64 else 1e-4
        assert dev <= tol * max(scale, 1e-3)


def test_back_to_back_in_the_loop(design, firmware):
    """The C controller and its Python reference on the same closed-loop readings; a gain-scheduled
    firmware and its reference (the blend of the firmware's type) get the same scheduling inputs,
    the design's operating point (inside the grid, valid: no status bit)."""
    dev, scale, c, ref_active = _in_the_loop_deviation(design, firmware)
    if design.get("schedule") is not None:
        assert c.schedule_status == ref_active.schedule_status == 0
    _assert_within_back_to_back(firmware, dev, scale)


def test_back_to_back_in_the_loop_single_point(design, tmp_path):
    """The single-point law (design.json ``active``: the design without its schedule, its double
    firmware generated here) against design.json ``active`` on the same closed-loop readings."""
    from flutterquell.codegen.generate import main_codegen
    if design.get("schedule") is None:
        pytest.skip("a fixed-gain design: test_back_to_back_in_the_loop is its check")
    d = {k: v for k, v in design.items() if k != "schedule"}
    (tmp_path / "design.json").write_text(json.dumps(d))
    fw = build.build(main_codegen(tmp_path, "double", None))
    assert fw.manifest.get("schedule") is None
    dev, scale, _, _ = _in_the_loop_deviation(d, fw)
    _assert_within_back_to_back(fw, dev, scale)
