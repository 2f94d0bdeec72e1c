"""Shared case builders for the physics tests (every expected number comes from outside the code)."""
from __future__ import annotations

import copy
import tomllib
from importlib import resources
from pathlib import Path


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


SINGLE_POINT = '\n[envelope]\nschedule = "none"\n'
"""Appended to a case text: the single-point active law (``[envelope] schedule = "none"``) instead
of the default scheduled one, for a fast-suite fixture that needs a fresh design but is not about
scheduling (a scheduled design of a built-in case takes minutes; the scheduled path of the same
machinery is tested by the slow tests of tests/test_schedule.py and test_schedule_downstream.py)."""


def builtin_text(name: str) -> str:
    """The TOML text of a built-in case."""
    return resources.files("flutterquell.design").joinpath(f"cases/{name}.toml").read_text()


def single_point_file(name: str, folder) -> Path:
    """A case file in ``folder``: built-in ``name`` with :data:`SINGLE_POINT` appended."""
    p = Path(folder) / f"{name}-single-point.toml"
    p.write_text(builtin_text(name) + SINGLE_POINT, encoding="utf-8")
    return p
