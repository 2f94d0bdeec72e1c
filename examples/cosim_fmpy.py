"""Co-simulation with FMPy as the master: the controller unit and the plant unit (FMI 2.0).

    flutterquell design paper-single --out runs/ps && flutterquell codegen runs/ps
    flutterquell fmu runs/ps
    python examples/cosim_fmpy.py runs/ps [--out cosim.png] [--shunt] [--order set-step-get]

Each firmware period the master reads the plant unit's sensor outputs, sets them as the
controller unit's inputs (the names match: ``w_response``, ``w_aux`` ...), reads the
controller's ``V_command_p1`` at the same communication point (direct feedthrough), sets it
as the plant's input of the same name and advances both units by one period. ``--order
set-step-get`` reads the controller after its step instead (the usual master's order): the
unit holds the sample's command, so the loop is the same (docs/reference/fmu-semantics.md). The panel runs
uncontrolled until t_on (the limit cycle), then the controller is switched on, as in
``flutterquell sil``'s ``active`` scenario.

``--shunt`` couples the shunt unit instead (plant parameter ``drive = 2``: short-circuited
until ``t_switch_s``, then driven by ``I_command_p1``; the plant's ``V_p1`` feeds the shunt).
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from flutterquell.harness.fmu import cosim, units as fmu
from flutterquell.harness.plant import setup as plant_setup


def run(design_dir: Path, shunt: bool, order: str = "set-get-step"):
    """The scenario with FMPy coupling the units by name; returns (LoopResult, label, channels)."""
    design = json.loads((design_dir / "design.json").read_text())
    kind = "shunt" if shunt else "controller"
    units = [cosim.unit_path(design_dir, k) for k in (kind, "plant")]
    made = (design_dir / "firmware" / "manifest.json").stat().st_mtime
    if not all(u.is_file() and u.stat().st_mtime >= made for u in units):   # missing or older than the firmware
        fmu.build_units(design_dir, [kind, "plant"])
    dp = plant_setup.load(design)
    names = fmu.signal_names(design)
    if shunt:
        with cosim.CosimUnit(cosim.unit_path(design_dir, "shunt"), names["I_command"], order=order) as law, \
                cosim.CosimUnit(cosim.unit_path(design_dir, "plant"),
                                parameters={"drive": 2, "dt_s": dp.Ts_shunt}) as plant:
            r = cosim.shunt_cosim(law, plant, names, dp.setup.rom.V_max, dp.t_on,
                                  dp.t_on + 3 * (dp.t_end - dp.t_on))
        return r, "patch current (A)", names["I"]
    with cosim.CosimUnit(cosim.unit_path(design_dir, "controller"), names["u"] + names["V_command"],
                         order=order) as law, \
            cosim.CosimUnit(cosim.unit_path(design_dir, "plant")) as plant:
        r = cosim.active_cosim(law, plant, names, dp.t_on, dp.t_end)
    return r, "command u = V / V_max", names["u"]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("dir", help="design folder with design.json and firmware/")
    p.add_argument("--out", default="cosim_fmpy.png", help="figure file (default cosim_fmpy.png)")
    p.add_argument("--shunt", action="store_true", help="the shunt unit (passive scenario)")
    p.add_argument("--order", default="set-get-step", choices=cosim.ORDERS,
                   help="the master's calls on the law unit per step (default set-get-step)")
    args = p.parse_args(argv)
    r, label, channels = run(Path(args.dir), args.shunt, args.order)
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
