"""Material data: composite plies, isotropic metals and piezoceramics.

All quantities are SI: Pa, kg/m^3, 1/K (= 1/°C for differences), m/V, N/C, F/m, V/m.
The built-in data follow Table 1 of Moon & Kim, "Active and Passive Suppressions of
Nonlinear Panel Flutter Using Finite Element Method" (AIAA J., 2001).

Piezoelectric conventions (poling along the thickness, 3 = z, in-plane isotropic):

* ``e31 = d31*E/(1-nu)``            stress constant under plane stress, C/m^2
* ``h31 = e31/eps33_S``             paper eq. (6), h = d31 (C11+C12)/eps33_S, N/C
* ``eps33_S = eps33_T - 2*d31*e31`` plane-stress, laterally clamped permittivity, F/m
* ``C_p = eps33_S*A/h_p``           inherent patch capacitance used by the shunt model, F
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Union
from .errors import BadInputError

EPS0 = 8.85e-12
"""Vacuum permittivity as rounded in the paper's Table 1, F/m."""


@dataclass(frozen=True)
class Ply:
    """Orthotropic ply (or isotropic material when ``isotropic`` is True).

    Parameters
    ----------
    name : str
        Library or user name.
    E1, E2 : float
        Young's moduli along / across the fibre, Pa.
    G12 : float
        In-plane shear modulus, Pa.
    nu12 : float
        Major Poisson ratio (nu21 = nu12*E2/E1), -.
    rho : float
        Mass density, kg/m^3.
    alpha1, alpha2 : float
        Thermal expansion along / across the fibre, 1/K.
    isotropic : bool
        True for an isotropic material (E1 = E2, G12 = E/(2(1+nu)), alpha1 = alpha2).
    """

    name: str
    E1: float
    E2: float
    G12: float
    nu12: float
    rho: float
    alpha1: float
    alpha2: float
    isotropic: bool = False

    @property
    def nu21(self) -> float:
        """Minor Poisson ratio nu12*E2/E1, -."""
        return self.nu12 * self.E2 / self.E1


@dataclass(frozen=True)
class Piezo:
    """In-plane isotropic piezoceramic, poled through the thickness.

    Parameters
    ----------
    name : str
        Library or user name.
    E, nu, G : float
        Young's modulus (Pa), Poisson ratio (-), shear modulus (Pa).
    rho : float
        Mass density, kg/m^3.
    alpha : float
        Thermal expansion, 1/K.
    d31 : float
        Piezoelectric strain constant, m/V.
    h31 : float
        Piezoelectric stiffness constant, N/C (= V/m per C/m^2); h31 = e31/eps33_S.
    eps33_T : float
        Free (constant-stress) permittivity, F/m.
    eps33_S : float
        Permittivity used for C_p = eps33_S*A/h_p, F/m; always e31/h31.
    k31 : float
        Coupling coefficient (informative), -.
    E_max : float
        Maximum electric field, V/m.
    """

    name: str
    E: float
    nu: float
    G: float
    rho: float
    alpha: float
    d31: float
    h31: float
    eps33_T: float
    eps33_S: float
    k31: float
    E_max: float

    @property
    def e31(self) -> float:
        """Plane-stress piezoelectric stress constant d31*E/(1-nu), C/m^2."""
        return self.d31 * self.E / (1.0 - self.nu)


Material = Union[Ply, Piezo]


class MaterialError(BadInputError):
    """Invalid material table; ``problems`` is a list of ``(key, reason)`` pairs."""

    def __init__(self, problems: list[tuple[str, str]]):
        self.problems = list(problems)
        super().__init__("\n".join(f"{k}: {r}" for k, r in self.problems))


def isotropic(name: str, E: float, nu: float, rho: float, alpha: float) -> Ply:
    """Isotropic material as a :class:`Ply` (E Pa, nu -, rho kg/m^3, alpha 1/K)."""
    return material_from_table(name, {"E": E, "nu": nu, "rho": rho, "alpha": alpha})


# --------------------------------------------------------------------------- tables
_ISO_KEYS = {"E", "nu", "rho", "alpha"}
_ORTHO_KEYS = {"E1", "E2", "G12", "nu12", "rho", "alpha1", "alpha2"}
_PIEZO_REQUIRED = {"E", "nu", "rho", "alpha", "d31", "E_max"}
_PIEZO_ELECTRIC = ("h31", "eps33_S", "eps33_T")
_PIEZO_OPTIONAL = {"G", "k31", *_PIEZO_ELECTRIC}
_ORTHO_ONLY = _ORTHO_KEYS - {"rho"}
_PIEZO_ONLY = {"d31", "E_max", "k31", *_PIEZO_ELECTRIC}


def _fmt(v: Any) -> str:
    return repr(v) if isinstance(v, str) else f"{v}"


def material_from_table(name: str, table: dict) -> Material:
    """Build a user material from a table of SI values.

    The kind is inferred from the keys: ``{E, nu, rho, alpha}`` is an isotropic
    :class:`Ply`; ``{E1, E2, G12, nu12, rho, alpha1, alpha2}`` an orthotropic
    :class:`Ply`; ``{E, nu, rho, alpha, d31, E_max}`` plus one of ``h31 | eps33_S``
    (optionally ``eps33_T``, or ``eps33_T`` alone) and optional ``G, k31`` a
    :class:`Piezo`.  When ``eps33_T`` is not given it is set to
    ``eps33_S + 2*d31*e31`` (inverse of the clamped relation) and ``k31`` defaults to 0.

    Raises
    ------
    MaterialError
        (a ValueError) listing each offending key and the reason.
    """
    if not isinstance(table, dict):
        raise MaterialError([("", f"must be a table (got {_fmt(table)})")])
    keys = set(table)
    if keys & _ORTHO_ONLY and keys & (_PIEZO_ONLY | {"E", "nu", "G"}):
        raise MaterialError([("", "mixes orthotropic keys (E1, E2, ...) with isotropic/"
                                  "piezoelectric keys (E, nu, d31, ...)")])
    if keys & _ORTHO_ONLY:
        return _ortho(name, table)
    if keys & _PIEZO_ONLY:
        return _piezo(name, table)
    return _iso(name, table)


def _numbers(table: dict, required: set[str], optional: set[str], kind: str,
             problems: list[tuple[str, str]]) -> dict[str, float]:
    """Check keys and numeric types; return the valid float values."""
    allowed = ", ".join(sorted(required | optional))
    for k in sorted(set(table) - required - optional):
        problems.append((k, f"unknown key for {kind} material (allowed: {allowed})"))
    for k in sorted(required - set(table)):
        problems.append((k, f"required key is missing for {kind} material"))
    out: dict[str, float] = {}
    for k in sorted(set(table) & (required | optional)):
        v = table[k]
        if isinstance(v, bool) or not isinstance(v, (int, float)):
            problems.append((k, f"must be a number (got {_fmt(v)})"))
        elif not math.isfinite(v):
            problems.append((k, f"must be a finite number (got {v})"))
        else:
            out[k] = float(v)
    _in_range(out, problems)
    return out


_MODULUS = (1e6, 1e13)          # Pa: soft rubber .. diamond
_RANGE = {"E": _MODULUS, "E1": _MODULUS, "E2": _MODULUS, "G12": _MODULUS, "G": _MODULUS,
          "rho": (1.0, 1e5),                    # kg/m^3: aerogel .. osmium x 4
          "alpha": (0.0, 1e-3), "alpha1": (0.0, 1e-3), "alpha2": (0.0, 1e-3),   # 1/K, magnitude
          "d31": (0.0, 1e-8),                   # m/V, magnitude
          "h31": (0.0, 1e12), "eps33_S": (1e-13, 1e-6), "eps33_T": (1e-13, 1e-6),
          "E_max": (1e2, 1e9)}                  # V/m
"""Physical bounds of material constants (SI): a value outside is a typo, not a material."""


def _in_range(v: dict[str, float], problems) -> None:
    for k, x in v.items():
        lo, hi = _RANGE.get(k, (0.0, math.inf))
        if abs(x) > hi:
            problems.append((k, f"must be at most {hi:g} in magnitude (got {x:g})"))
        elif 0 < abs(x) < lo:
            problems.append((k, f"must be at least {lo:g} in magnitude (got {x:g})"))


def _positive(v: dict[str, float], keys: tuple[str, ...], problems) -> None:
    for k in keys:
        if k in v and v[k] <= 0:
            problems.append((k, f"must be > 0 (got {v[k]:g})"))


def _poisson(v: dict[str, float], key: str, problems) -> None:
    if key in v and not -1.0 < v[key] < 0.5:
        problems.append((key, f"must be in (-1, 0.5) for an isotropic material (got {v[key]:g})"))


def _raise(problems) -> None:
    if problems:
        raise MaterialError(problems)


def _iso(name: str, table: dict) -> Ply:
    problems: list[tuple[str, str]] = []
    v = _numbers(table, _ISO_KEYS, set(), "an isotropic", problems)
    _positive(v, ("E", "rho"), problems)
    _poisson(v, "nu", problems)
    _raise(problems)
    E, nu = v["E"], v["nu"]
    return Ply(name=name, E1=E, E2=E, G12=E / (2.0 * (1.0 + nu)), nu12=nu, rho=v["rho"],
               alpha1=v["alpha"], alpha2=v["alpha"], isotropic=True)


def _ortho(name: str, table: dict) -> Ply:
    problems: list[tuple[str, str]] = []
    v = _numbers(table, _ORTHO_KEYS, set(), "an orthotropic", problems)
    _positive(v, ("E1", "E2", "G12", "rho"), problems)
    if {"E1", "E2", "nu12"} <= set(v) and v["E1"] > 0 and v["E2"] > 0:
        if not v["nu12"] ** 2 < v["E1"] / v["E2"]:
            problems.append(("nu12", f"violates positive definiteness: need nu12^2 < E1/E2 "
                                     f"= {v['E1'] / v['E2']:.4g} (got nu12 = {v['nu12']:g})"))
    _raise(problems)
    return Ply(name=name, E1=v["E1"], E2=v["E2"], G12=v["G12"], nu12=v["nu12"],
               rho=v["rho"], alpha1=v["alpha1"], alpha2=v["alpha2"])


def _piezo(name: str, table: dict) -> Piezo:
    problems: list[tuple[str, str]] = []
    v = _numbers(table, _PIEZO_REQUIRED, _PIEZO_OPTIONAL, "a piezoelectric", problems)
    _positive(v, ("E", "rho", "G", "eps33_S", "eps33_T"), problems)
    _poisson(v, "nu", problems)
    if "E_max" in v and v["E_max"] <= 0:
        problems.append(("E_max", f"must be > 0 V/m (got {v['E_max']:g})"))
    if "d31" in v and v["d31"] == 0:
        problems.append(("d31", "must be nonzero"))
    if "k31" in v and not 0 <= v["k31"] < 1:
        problems.append(("k31", f"must be in [0, 1) (got {v['k31']:g})"))
    if "h31" in v and "eps33_S" in v:
        problems.append(("h31", "give only one of h31 or eps33_S (h31 = e31/eps33_S)"))
    if not any(k in table for k in _PIEZO_ELECTRIC):
        problems.append(("h31", "required key is missing: give one of h31, eps33_S or eps33_T"))
    _raise(problems)

    E, nu, d31 = v["E"], v["nu"], v["d31"]
    e31 = d31 * E / (1.0 - nu)
    if "h31" in v:
        h31 = v["h31"]
        if h31 == 0 or e31 / h31 <= 0:
            _raise([("h31", f"must be nonzero with the sign of d31 so that eps33_S = e31/h31 "
                            f"> 0 (got h31 = {h31:g}, e31 = {e31:g} C/m^2)")])
        eps_S = e31 / h31
    elif "eps33_S" in v:
        eps_S = v["eps33_S"]
        h31 = e31 / eps_S
    else:
        eps_S = v["eps33_T"] - 2.0 * d31 * e31
        if eps_S <= 0:
            _raise([("eps33_T", f"too small: clamped permittivity eps33_T - 2*d31^2*E/(1-nu) "
                                f"= {eps_S:g} F/m must be > 0")])
        h31 = e31 / eps_S
    eps_T = v.get("eps33_T", eps_S + 2.0 * d31 * e31)
    if "k31" in v:
        k31 = v["k31"]
    elif "eps33_T" in v:
        k31 = math.sqrt(d31 ** 2 * E / eps_T)
    else:
        k31 = 0.0
    return Piezo(name=name, E=E, nu=nu, G=v.get("G", E / (2.0 * (1.0 + nu))), rho=v["rho"],
                 alpha=v["alpha"], d31=d31, h31=h31, eps33_T=eps_T, eps33_S=eps_S,
                 k31=k31, E_max=v["E_max"])


# --------------------------------------------------------------------------- library
def _pzt_5a4e() -> Piezo:
    E, nu, d31, h31 = 66e9, 0.31, -190e-12, -1.622e9
    return Piezo(name="pzt-5a4e", E=E, nu=nu, G=25.38e9, rho=7800.0, alpha=4e-6,
                 d31=d31, h31=h31, eps33_T=1800 * EPS0,
                 eps33_S=d31 * E / (1.0 - nu) / h31,  # consistent with h31 (paper eq. 6)
                 k31=0.32, E_max=5.0e5)


LIBRARY: dict[str, Material] = {
    "graphite-epoxy": Ply(name="graphite-epoxy", E1=155e9, E2=8.07e9, G12=4.55e9, nu12=0.22,
                          rho=1550.0, alpha1=-0.07e-6, alpha2=30.1e-6),
    "pzt-5a4e": _pzt_5a4e(),
    "aluminium": isotropic("aluminium", E=70e9, nu=0.3, rho=2700.0, alpha=22.5e-6),
}
"""Built-in materials keyed by name (Table 1 of the paper, plus aluminium)."""
