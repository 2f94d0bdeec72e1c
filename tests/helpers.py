"""Shared case builders for the physics tests (every expected number comes from outside the code)."""
from __future__ import annotations

import copy
import tomllib
from importlib import resources


from flutterquell.design.case import case_from_dict

AL = {"E": 70e9, "nu": 0.3, "rho": 2700.0, "alpha": 22.5e-6}


def isotropic_case(nx=12, boundary="simply-supported", inplane="immovable", a=0.3, b=0.3, h=0.001):
    """Aluminium square (or rectangular) plate, one ply of thickness h."""
    return case_from_dict({
        "name": "iso",
        "panel": {"length": a, "width": b, "boundary": boundary, "inplane": inplane},
        "laminate": {"material": "al", "angles_deg": [0.0], "ply_thickness": h},
        "mesh": {"nx": nx, "ny": nx},
        "materials": {"al": dict(AL)},
    })


def builtin_dict(name: str) -> dict:
    return tomllib.loads(resources.files("flutterquell.design").joinpath(f"cases/{name}.toml").read_text())


def paper_panel(nx=12, inplane="immovable", patch=False):
    """The paper's [45/-45/90/0]s graphite/epoxy panel, with or without paper-single's patch."""
    d = copy.deepcopy(builtin_dict("paper-single"))
    d["mesh"] = {"nx": nx, "ny": nx}
    d["panel"]["inplane"] = inplane
    if not patch:
        d.pop("patch", None)
    return case_from_dict(d)
