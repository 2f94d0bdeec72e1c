"""``design.json``: the design the firmware is generated from (schema ``flutterquell.design/1``).

Top-level keys
--------------
``schema``, ``generator`` {name, version}
``case``: {name, source, sha256 of the case text, ``toml`` (the case text itself, so the
    plant can be rebuilt from the design folder alone)}
``model``: mesh, dofs, basis ``modes`` ([m, n]), ``omega_rad_s``, ``lambda``,
    ``mu_over_mach``, ``thermal`` {distribution, amplitude_K}, ``h_m``, ``a_m``, ``b_m``,
    ``omega0_rad_s``
``flutter``: ``lambda_cr_full``, ``lambda_cr_reduced``, ``lambda_cr_reduced_damped``
``patches``: [{name, elements [[ix, iy]], area_m2, thickness_m, Cp_farad, Cs_farad, V_max}]
``active``: ``sample_period_s``, ``rate_hz``, ``state`` ("[q, q'] modal, mass-normalised"),
    ``input`` ("V/V_max per patch"), ``u_max``, ``V_max``,
    ``discrete_model`` {A, B, C, D, sample_period_s} (ZOH; y = C x + D u_prev),
    ``lqr`` {K, K_continuous, Q, R, q_weight, r_weight, poles, poles_continuous},
    ``observer`` {form: "current", M, L_predictor, poles, sensors, process_noise_sigma, Qn, Rn}
``shunts``: [{patch, mode [m, n], R_ohm, L_henry, Cp_farad, Cs_farad, area_m2,
    electrical_frequency_hz, K2, current_limit_A, sample_period_s}]; the shunt law is I = -V / (R + s L) with
    V the patch voltage and I the current driven into the patch (I = dQ/dt)
``passive``: {zeta_min, zeta_short_circuit, band_hz, tuned_at, closed_form_guess}
``sweeps``: L at fixed R, R at fixed L, L at the optimal R (frequency_hz, damping_ratio
    of the flutter-band eigenvalues), and frequency/damping versus lambda
``verification``: the nonlinear-plant metrics of the Python reference (active, passive)
``placement``: the GA result when the case asked for ``[placement]`` (else null)
``lqr_sweep``: {rows: [{r, settling_cycles, peak_command_ratio, suppressed,
    estimator_error_peak_w_over_h, lambda_cr_active, lambda_margin, ...}], default: {r, rule,
    met, source ("case" | "sweep")}, peak_limit, q_weight, t_on_s, t_end_s} (see design.effort)

Complex numbers are ``[re, im]`` pairs; matrices nested lists (row major).
"""
from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
from pathlib import Path

import numpy as np

SCHEMA = "flutterquell.design/1"
VERSION = "0.1.0"


def _plain(x):
    """JSON-ready copy: arrays to lists, complex to [re, im], numpy scalars to Python."""
    if isinstance(x, dict):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, np.ndarray):
        if np.iscomplexobj(x):
            return _plain(np.stack([x.real, x.imag], axis=-1))
        return _plain(x.tolist())
    if isinstance(x, (complex, np.complexfloating)):
        return [float(x.real), float(x.imag)]
    if isinstance(x, (np.floating,)):
        return float(x)
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, float) and not np.isfinite(x):
        return None
    return x


def dumps(design: dict) -> str:
    """Deterministic JSON text (sorted keys, fixed float repr)."""
    return json.dumps(_plain(design), indent=1, sort_keys=True, allow_nan=False) + "\n"


def sha256_text(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def write_folder(out_dir, files: dict) -> Path:
    """Write ``files`` {relative name: str | bytes} into ``out_dir`` all at once.

    Everything goes to a temporary folder beside ``out_dir`` first and is moved into place at
    the end, so a failure leaves neither a partial folder nor partial files.
    """
    out = Path(out_dir).resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    try:
        for name, data in files.items():
            p = tmp / name
            p.parent.mkdir(parents=True, exist_ok=True)
            if isinstance(data, bytes):
                p.write_bytes(data)
            else:
                p.write_text(data, encoding="utf-8")
        out.mkdir(exist_ok=True)
        for name in files:
            dst = out / name
            dst.parent.mkdir(parents=True, exist_ok=True)
            os.replace(tmp / name, dst)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return out


def read(path) -> dict:
    """Load ``design.json`` (a file or the folder holding it) and check its schema."""
    p = Path(path)
    if p.is_dir():
        p = p / "design.json"
    d = json.loads(p.read_text(encoding="utf-8"))
    if d.get("schema") != SCHEMA:
        raise ValueError(f"{p}: not a flutterquell design (schema {d.get('schema')!r}, expected {SCHEMA!r})")
    return d
