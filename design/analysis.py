"""Case-level linear analysis: modes, thermal buckling and the flutter boundary of a case.

:func:`analyze` is what ``flutterquell analyze`` prints. The flutter boundary is computed at
the case's thermal load when the heated flat panel is still below buckling; for a case
beyond buckling (the linear flat-panel boundary does not exist there) it is computed for
the unheated panel and ``flutter_thermal_load`` says so.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from . import linear, thermal
from .model import PanelModel, build


@dataclass
class ThermalLoad:
    """The case's temperature field resolved to an amplitude (K) and its ratio to critical."""

    distribution: str
    amplitude: float
    critical: float | None
    ratio_to_critical: float | None


@dataclass
class LinearAnalysis:
    """Everything ``analyze`` reports; :meth:`to_json` gives the documented JSON object."""

    case: str
    mesh: list
    dofs: int
    frequencies_hz: list
    mode_labels: list
    open_circuit_frequencies_hz: list
    lambda_cr: float
    lambda_cr_damped: float | None
    flutter_frequency_hz: float
    flutter_frequency_damped_hz: float | None
    flutter_pair: list
    flutter_thermal_load: str
    dT_cr_uniform: float
    T0_cr_sine: float
    thermal: dict
    patches: list
    reference: dict
    n_basis: int
    mu_over_mach: float
    lambda_over_lambda_cr: float = float("nan")   # the case's lambda over the full lambda_cr (undamped coalescence)
    lambda_over_lambda_cr_damped: float | None = None  # over the boundary with aerodynamic damping (> 1: flutters)
    sweep: dict = field(default_factory=dict)
    mode_shapes: dict = field(default_factory=dict)
    geometry: dict = field(default_factory=dict)

    def to_json(self) -> dict:
        return asdict(self)


def thermal_load(case, model: PanelModel, critical: dict) -> ThermalLoad:
    """Resolve ``[thermal]`` (dT, T0 or ratio_to_critical) to an amplitude in kelvin."""
    th = case.thermal
    dist = th.distribution
    if dist == "none":
        return ThermalLoad("none", 0.0, None, None)
    crit = critical[dist]
    if th.ratio_to_critical is not None:
        amp = th.ratio_to_critical * crit
    else:
        amp = th.dT if dist == "uniform" else th.T0
    return ThermalLoad(dist, float(amp), float(crit), float(amp / crit))


def mode_shape_grid(model: PanelModel, phi: np.ndarray, n_shapes: int = 6) -> dict:
    """Nodal w of the first modes on the mesh grid, each scaled to max |w| = 1 (for plots)."""
    mesh = model.mesh
    full = mesh.expand(phi[:, :n_shapes])
    w = full[4 * np.arange(mesh.n_nodes)].T.reshape(-1, mesh.ny + 1, mesh.nx + 1)
    w = w / np.abs(w).reshape(len(w), -1).max(axis=1)[:, None, None]
    return {"x": (np.arange(mesh.nx + 1) * mesh.dx).tolist(), "y": (np.arange(mesh.ny + 1) * mesh.dy).tolist(),
            "w": w.tolist()}


def geometry(case, model: PanelModel) -> dict:
    """Panel outline, mesh and patch elements (element corner coordinates), for drawings."""
    mesh = model.mesh
    ij = mesh.element_ij()
    return {"a": mesh.a, "b": mesh.b, "nx": mesh.nx, "ny": mesh.ny, "dx": mesh.dx, "dy": mesh.dy,
            "boundary": case.panel.boundary, "inplane": case.panel.inplane,
            "laminate": {"material": case.laminate.material.name, "angles_deg": list(case.laminate.angles_deg),
                         "ply_thickness": case.laminate.ply_thickness},
            "patches": [{"name": p.name, "side": next(q.side for q in case.patches if q.name == p.name),
                         "elements": ij[p.elements].tolist()} for p in model.patches]}


def analyze(case, n_modes: int = 12, n_basis: int = 40, sweep_points: int = 0,
            model: PanelModel | None = None, shapes: bool = False) -> LinearAnalysis:
    """Linear analyses of ``case``: modes (short/open circuit), dTcr, T0cr, flutter boundary.

    ``sweep_points`` > 0 adds frequency and damping versus lambda (0 .. 1.5 lambda_cr);
    ``shapes`` adds the nodal mode shapes and the geometry (what the report draws).
    """
    m = model if model is not None else build(case)
    short = linear.modes(m, n_modes)
    opened = linear.modes(m, n_modes, open_circuit=True) if m.patches else short
    pre = {d: thermal.prestress(m, d) for d in ("uniform", "sine")}
    crit = {d: linear.critical_temperature(m, p.KG) for d, p in pre.items()}
    load = thermal_load(case, m, crit)

    KG, where = None, "none"
    if load.amplitude != 0.0:
        if load.ratio_to_critical is not None and load.ratio_to_critical < 1.0:
            KG, where = load.amplitude * pre[load.distribution].KG, "case"
        else:
            where = "none (the case's temperature is at or beyond buckling)"
    basis = linear.modes(m, n_basis, KG=KG)
    aero = linear.ModalAero.project(m, basis.phi, KG)
    mu = case.flow.mu_over_mach
    fb = linear.flutter_boundary(aero, mu)

    sweep = {}
    if sweep_points:
        lams = np.linspace(0.0, 1.5 * fb.lambda_cr, sweep_points)
        F, Z = linear.sweep(aero, lams, mu)
        sweep = {"lambda": lams.tolist(), "frequency_hz": F.tolist(), "damping_ratio": Z.tolist()}

    patches = []
    for p in m.patches:
        patches.append({"name": p.name, "elements": len(p.elements), "area_m2": p.area,
                        "thickness_m": p.thickness, "Cp_farad": p.Cp, "V_max": p.V_max})
    return LinearAnalysis(
        case=case.name, mesh=[m.mesh.nx, m.mesh.ny], dofs=m.n_free,
        frequencies_hz=short.frequencies_hz.tolist(), mode_labels=short.labels,
        open_circuit_frequencies_hz=opened.frequencies_hz.tolist(),
        lambda_cr=fb.lambda_cr, lambda_cr_damped=fb.lambda_cr_damped,
        flutter_frequency_hz=fb.frequency_hz, flutter_frequency_damped_hz=fb.frequency_damped_hz,
        flutter_pair=[basis.labels[i] for i in fb.pair], flutter_thermal_load=where,
        dT_cr_uniform=crit["uniform"], T0_cr_sine=crit["sine"],
        thermal={"distribution": load.distribution, "amplitude": load.amplitude,
                 "critical": load.critical, "ratio_to_critical": load.ratio_to_critical},
        patches=patches,
        reference={"D110_Nm": m.D110, "omega0_rad_s": m.omega0, "rho_h_kg_m2": m.rho_h,
                   "thickness_m": m.h},
        n_basis=fb.n_basis, mu_over_mach=mu, sweep=sweep,
        lambda_over_lambda_cr=float(case.flow.lambda_ / fb.lambda_cr),
        lambda_over_lambda_cr_damped=(float(case.flow.lambda_ / fb.lambda_cr_damped)
                                      if fb.lambda_cr_damped else None),
        mode_shapes=mode_shape_grid(m, short.phi) if shapes else {},
        geometry=geometry(case, m) if shapes else {},
    )
