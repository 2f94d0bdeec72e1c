"""``design.json``: the design the firmware is generated from (schema ``flutterquell.design/1``).

Top-level keys::

    ``schema``, ``generator`` {name, version}
    ``case``: {name, source, sha256 of the case text, ``toml`` (the case text itself, so the
        plant can be rebuilt from the design folder alone)}
    ``model``: mesh, dofs, basis ``modes`` ([m, n]), ``basis_indices`` (into the computed modes,
        lowest first; labels can repeat), ``omega_rad_s``, ``lambda``,
        ``mu_over_mach``, ``thermal`` {distribution, amplitude_K}, ``h_m``, ``a_m``, ``b_m``,
        ``omega0_rad_s``
    ``flutter``: ``lambda_cr_full``, ``lambda_cr_reduced``, ``lambda_cr_reduced_damped``,
        ``lambda_cr_full_damped`` (with the case's mu/M), ``lambda_over_lambda_cr`` (the case's
        lambda over the full model's undamped lambda_cr) and ``lambda_over_lambda_cr_damped``
        (over the full model's damped one: > 1, the panel flutters)
    ``basis_warning``: null, or the warning when the reduced and full lambda_cr (undamped, or
        with aerodynamic damping) differ by > 2 %
    ``parts``: {active, passive (booleans: which laws the design has), passive_note (null, or why
        the shunts are missing although the case asked for them: no R-L value adds damping, so the
        design is active-only), schedule_note (null, or why the active law is the single-point one
        although the default is scheduled; null since every order is scheduled)}; ``active``
        is null in a passive-only design ([control] enabled = false), ``shunts`` is [] and
        ``passive`` null in an active-only one ([shunt] enabled = false)
    ``target``: {core ("cortex-m4f" | "cortex-m3" | "host"), clock_hz (null for the host), budget
        (fraction of each law's period the law may use), controller_rate_hz, shunt_rate_hz (null
        when the law is absent)} from the case's ``[target]``
    ``patches``: [{name, elements [[ix, iy]], area_m2, thickness_m, Cp_farad, Cs_farad, V_max}]
    ``active``: ``sample_period_s``, ``rate_hz``, ``state`` ("[q, q'] modal, mass-normalised"),
        ``input`` ("V/V_max per patch"), ``u_max``, ``V_max``,
        ``discrete_model`` {A, B, C, D, sample_period_s} (ZOH; y = C x + D u_prev),
        ``lqr`` {K, K_continuous, Q, R, q_weight, r_weight, poles, poles_continuous},
        ``observer`` {form: "current", M, L_predictor, poles, sensors, process_noise_sigma, Qn, Rn},
        ``reduction`` {order_setting, order, full_order, n_unstable_kept, hankel_singular_values_kept,
        hankel_singular_values_discarded, error_bound, auto_checks, C_modal (a reduced law only)},
        ``stabilisability`` {rule, uncontrollable_stable_modes, undetectable_stable_modes}: each
        [{mode [m, n], eigenvalue [re, im] (1/s, continuous, at the case's lambda and temperature),
        stable: true}] (the modes the patches cannot move / the sensors cannot see: accepted
        because they are stable; an unstable one refuses the design, exit 4)
    ``shunts``: [{patch, mode [m, n], R_ohm, L_henry, Cp_farad, Cs_farad, area_m2,
        electrical_frequency_hz, K2, current_limit_A, sample_period_s, zeta_min_nominal,
        zeta_min_worst, tolerance {R_percent, L_percent, Cp_percent}}] (the zeta are the
        smallest flutter-band damping ratio of all shunts together: exact components, and the
        worst corner of the tolerance box the shunts were tuned for); the shunt law is I = -V / (R + s L) with
        V the patch voltage and I the current driven into the patch (I = dQ/dt)
    ``passive``: {zeta_min, zeta_short_circuit, band_hz, tuned_at, closed_form_guess,
        zeta_min_nominal, zeta_min_worst, tolerance, worst_corner [fR, fL, fC],
        exact_component_optimum {R_ohm, L_henry, zeta_min, zeta_min_worst}}
    ``paper_shunt_check``: the paper's shunt values in our model (built-in paper cases; else
        []): [{label, R_ohm, L_henry, zeta_min, zeta_min_worst, zeta_short_circuit,
        nonlinear_ideal_circuit {reduction_percent, amplitude_reduction_percent,
        uncontrolled_amplitude_w_over_h, controlled_amplitude_w_over_h} (when verified)}]
    ``sweeps``: L at fixed R, R at fixed L, L at the optimal R (frequency_hz, damping_ratio
        of the flutter-band eigenvalues; the ranges span our values and the paper's), ``marks``
        {ours, paper [..], nominal_optimum} ({label, R_ohm, L_henry} of the swept shunt), and
        frequency/damping versus lambda
    ``scenario``: {t_on_s, t_end_s, dt_s}: the suppression scenario the harness runs (uncontrolled
        until t_on, suppressed until t_end)
    ``verification``: the nonlinear-plant metrics of the Python reference (active, passive)
    ``placement``: the GA provenance when the case has ``[placement]`` (else null): {method ("ga"),
        seed, fitness (normalised, of the design's layout), committed (the case's elements are that
        GA's committed result, not rerun), scheme, elements_per_patch, targets, population,
        crossover, mutation, generations, evaluations, patches, history, mean_history}
        (:class:`design.files.PlacementRecord`)
    ``lqr_sweep``: {rows: [{r, settling_cycles, peak_command_ratio, suppressed,
        estimator_error_peak_w_over_h, lambda_cr_active, lambda_margin, ...}], default: {r, rule,
        met, source ("case" | "sweep")}, peak_limit, q_weight, t_on_s, t_end_s} (see design.effort)

Complex numbers are ``[re, im]`` pairs; matrices nested lists (row major).
"""
from __future__ import annotations

import hashlib
import json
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
    """sha256 (hex) of ``text`` encoded as UTF-8."""
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def write_folder(out_dir, files: dict) -> Path:
    """Write ``files`` {relative name: str | bytes} into ``out_dir`` as one unit.

    Staged, journalled and swapped in with ``design.json`` last, under the folder's lock
    (:func:`design.run_folder.write_files`): a kill at any moment leaves the old files or a
    write the next run completes, never a new ``design.json`` beside an old
    ``design_verification.npz``; a second concurrent writer gets "folder in use".
    """
    from .run_folder import write_files
    return write_files(out_dir, files, primary="design.json")


def read(path) -> dict:
    """Load ``design.json`` (a file or the folder holding it), checked against its typed
    contract (:class:`design.files.DesignFile`); :class:`design.files.FileError` (exit 2)
    names the key otherwise."""
    from .files import read_design
    return read_design(path)[0]


def design_text(design: dict) -> str:
    """:func:`dumps` of a design, checked against its contract before anything is written."""
    from .errors import AnalysisFailedError
    from .files import check_design
    text = dumps(design)
    check_design(json.loads(text), "design.json (as designed)", error=AnalysisFailedError)
    return text
