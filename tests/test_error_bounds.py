"""One set of error bounds: the host test's tolerance is the bound the manifest states.

Generated now from the committed paper-dual design (the committed firmware predates the rule):
test_vectors.h's per-output tolerance (tv_u_atol, tv_i_atol) is manifest.json's bound_u /
bound_i, rounded up by at most one unit in the last place of the C literal, with no relative
term; double's bound is twice the first-order rounding bound of one double evaluation
(codegen.reference, computed here independently of the renderer).
"""
from __future__ import annotations

import json
import re
from pathlib import Path

import numpy as np
import pytest
from flutterquell.codegen import reference as ref
from flutterquell.codegen.generate import generate

REPO = Path(__file__).resolve().parent.parent
DUAL = REPO / "firmware_c" / "generated" / "paper-dual"


def _array(text: str, name: str) -> np.ndarray:
    body = re.search(rf"{name}\[[^\]]*\]\s*=\s*\{{(.*?)\}};", text, re.S).group(1)
    return np.array([float(x.rstrip("fF")) for x in re.findall(r"[-+0-9.eE]+[fF]?", body)])


@pytest.mark.parametrize("ntype, ulp", [("double", 2.0 ** -52), ("float", 2.0 ** -23)])
def test_host_tolerance_is_the_stated_bound(tmp_path, ntype, ulp):
    # the single-point law (the reference bound below is of design.json active's tables)
    from flutterquell.design import design_file
    from flutterquell.harness.fixed_gain import single_point_design
    design = json.loads((DUAL / "design.json").read_text())
    design = single_point_design(design) or design
    (tmp_path / "design.json").write_text(design_file.dumps(design))
    fw = generate(tmp_path / "design.json", ntype, out_dir=tmp_path / "fw")
    man = json.loads((fw / "manifest.json").read_text())
    tv = man["test_vectors"]
    text = (fw / "test_vectors.h").read_text()
    assert float(re.search(r"tv_rtol\s*=\s*([-+0-9.eE]+)", text).group(1)) == 0.0   # no relative term
    for atol, bound in ((_array(text, "tv_u_atol"), tv["bound_u"]), (_array(text, "tv_i_atol"), tv["bound_i"])):
        bound = np.asarray(bound, float)
        assert np.all(atol >= bound * (1 - 1e-9)) and np.all(atol <= bound * (1 + 4 * ulp) + 1e-300)
    assert np.allclose(tv["tolerance_u"], tv["bound_u"], rtol=0, atol=0)
    cc = ref.ControllerCoefficients.from_design(design, ntype)
    b = ref.controller_error_bound(cc, ref.run_controller(cc, ref.controller_inputs(design, cc))["local_terms"],
                                   ntype)["u"]
    factor = 2.0 if ntype == "double" else 1.0
    assert np.allclose(tv["bound_u"], factor * b, rtol=1e-12)
    assert "empirical allowance" not in text                  # no 1e-13 floor left
