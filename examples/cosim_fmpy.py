"""Co-simulation with FMPy as the master: the controller unit (FMI 2.0) suppresses flutter.

    flutterquell design paper-single --out runs/ps && flutterquell codegen runs/ps
    flutterquell fmu runs/ps --what controller
    python examples/cosim_fmpy.py runs/ps [--out cosim.png] [--shunt]

Each firmware period the master reads the plant's sensor outputs, sets them as the unit's
inputs (the names match: ``w_response``, ``w_aux`` ...), reads the unit's command ``u_p1`` at
the same communication point (direct feedthrough), applies it to the plant (zero-order hold)
and calls ``fmi2DoStep`` on the unit, exactly as ``flutterquell sil`` steps the cffi module.
The panel runs uncontrolled until t_on (the limit cycle), then the unit is switched on.

The plant side is the numpy reference plant of the design (``harness.loop``) until the plant
unit (the compiled plant as an FMU) is available. ``--shunt`` runs the shunt unit instead
(patch voltages ``V_p1`` in, current commands ``I_command_p1`` out; the passive scenario).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from flutterquell.design import suppression
from flutterquell.harness import cosim, fmu, loop, sil


def run(design_dir: Path, shunt: bool):
    design = json.loads((design_dir / "design.json").read_text())
    kind = "shunt" if shunt else "controller"
    path = cosim.unit_path(design_dir, kind)
    if not path.is_file():
        fmu.build_units(design_dir, [kind])
    _case, setup = sil.load_setup(design)
    Ts = float(design["active"]["sample_period_s"])
    sc = suppression.scenario(setup, Ts)
    names = fmu.signal_names(design)
    if shunt:
        with cosim.CosimUnit(path, names["I_command"]) as unit:
            r = loop.run_shunt(setup, unit, unit.step_size, sc.t_on, sc.t_on + 3 * (sc.t_end - sc.t_on))
        return r, "patch current (A)", names["I_command"]
    act = suppression.design_active(setup)
    with cosim.CosimUnit(path, names["u"]) as unit:
        r = loop.run_active(setup, act.sensors, unit, unit.step_size, sc.t_on, sc.t_end)
    return r, "command u = V / V_max", names["u"]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("dir", help="design folder with design.json and firmware/")
    p.add_argument("--out", default="cosim_fmpy.png", help="figure file (default cosim_fmpy.png)")
    p.add_argument("--shunt", action="store_true", help="the shunt unit (passive scenario)")
    args = p.parse_args(argv)
    r, label, channels = run(Path(args.dir), args.shunt)
    m = r.metrics
    fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(10, 7))
    ax1.plot(r.t, r.w_over_h, lw=0.8)
    ax1.set_ylabel("w/h")
    ax1.set_title(f"FMPy co-simulation ({r.mode}): peak w/h {m['uncontrolled_peak_w_over_h']:.4g} -> "
                  f"{m['controlled_peak_w_over_h']:.3g} ({m['reduction_percent']:.3g} % reduction)", fontsize=11)
    for j, name in enumerate(channels):
        ax2.plot(r.t, r.command[:, j], lw=0.8, label=name)
    ax2.legend(fontsize=8, loc="upper right")
    ax2.set_ylabel(label)
    ax2.set_xlabel("time (s)")
    for ax in (ax1, ax2):
        ax.axvspan(r.t[0], r.t_on, color="0.5", alpha=0.15, lw=0)
        ax.axvline(r.t_on, color="k", lw=0.8, ls=":")
        ax.grid(alpha=0.3)
    fig.savefig(args.out, dpi=120)
    print(f"{r.mode}: uncontrolled amplitude w/h {m['uncontrolled_amplitude_w_over_h']:.4g}, "
          f"controlled {m['controlled_amplitude_w_over_h']:.3g}; figure {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
