"""Regenerate the committed firmware of the built-in cases: ``firmware_c/generated/<case>/``.

Every built-in case with at least one patch (paper-single, paper-dual, paper-thermal-20,
paper-thermal-30) is designed with ``verify=False`` (the nonlinear verification runs only
after the design and changes none of its values) into ``firmware_c/generated/<case>/design.json``
and its double firmware generated into ``firmware_c/generated/<case>/firmware/``, the
fixed-point firmware into ``firmware_c/generated/<case>/firmware-fixed/`` (with the
``signal_ranges.json`` its formats come from, measured by the SIL scenarios with the
reference law, ~15 s per case); the SIL suite runs these folders by default.

    python -m flutterquell.regenerate_builtin                 # all four cases
    python -m flutterquell.regenerate_builtin paper-dual      # one case
    python -m flutterquell.regenerate_builtin --out /tmp/gen  # elsewhere (the test does this)
    python -m flutterquell.regenerate_builtin --ranges-from firmware_c/generated   # reuse ranges
    python -m flutterquell.regenerate_builtin --codegen-only  # firmware from the committed design.json

The committed firmware is a pure function of the committed ``design.json`` (and, for fixed
point, of the committed ``signal_ranges.json``): ``--codegen-only`` rewrites ``firmware/``,
``firmware-float/`` and ``firmware-fixed/`` from them without designing anything, and the
test ``tests/test_reproducible.py`` checks those bytes on any machine. ``firmware/`` holds the
double build, the reference the tests are written against; the built-ins target the Cortex-M4F,
so ``flutterquell codegen DIR`` without ``--type`` makes their float build, ``firmware-float/``
(``codegen DIR --type double`` makes ``firmware/``). A fresh design from the
case file is compared with the committed ``design.json`` under physics tolerances instead
(gains, poles and frequencies move in the last digits with the BLAS kernel).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
GENERATED = REPO / "firmware_c" / "generated"


def builtin_cases_with_patches() -> list[str]:
    """Names of the built-in cases that have a patch (so a firmware to commit)."""
    from flutterquell.design.case import builtin_cases, load_case
    return [n for n in sorted(builtin_cases()) if load_case(n).patches]


def design_text(case_name: str) -> str:
    """The design.json text of a built-in case, designed without verification (the LQR weight
    sweep runs on the compiled plant, as ``flutterquell design`` does)."""
    from flutterquell.design import design_file
    from flutterquell.design.case import load_case
    from flutterquell.design.designer import design_case
    from flutterquell.workflow import plant_class, switch_on_runner
    d, _ = design_case(load_case(case_name), verify=False, plant_factory=plant_class("c"),
                       switch_on_runner=switch_on_runner)
    return design_file.dumps(d)


FIXED_DIRNAME = "firmware-fixed"
FLOAT_DIRNAME = "firmware-float"
FIRMWARE_DIRS = {"double": "firmware", "float": FLOAT_DIRNAME, "fixed": FIXED_DIRNAME}
"""The committed firmware folder of each numeric type, beside the case's design.json."""


def codegen_committed(folder, out_root=None, types=("double", "float", "fixed")) -> Path:
    """Generate the firmware of ``folder/design.json`` in every numeric type into
    ``out_root/<case>/`` (default: in place), fixed point from ``folder``'s committed
    ``firmware-fixed/signal_ranges.json``; returns the folder written."""
    import shutil
    import tempfile

    from flutterquell.codegen.generate import generate
    folder = Path(folder)
    dest = folder if out_root is None else Path(out_root) / folder.name
    if dest != folder:
        dest.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(folder / "design.json", dest / "design.json")
    with tempfile.TemporaryDirectory() as tmp:          # the ranges outlive the folder they are rewritten in
        ranges = Path(tmp) / "signal_ranges.json"
        shutil.copyfile(folder / FIXED_DIRNAME / "signal_ranges.json", ranges)
        for t in types:
            generate(dest, t, out_dir=dest / FIRMWARE_DIRS[t], ranges=ranges if t == "fixed" else None)
    return dest


def regenerate(case_name: str, out_root=GENERATED, numeric_type: str = "double", fixed: bool = True,
               ranges_from=None) -> Path:
    """Design ``case_name`` into ``out_root/<case_name>/design.json`` and generate its firmware
    into ``out_root/<case_name>/firmware/`` (the layout ``flutterquell codegen``/``sil`` use)
    and, with ``fixed``, the fixed-point firmware into ``.../firmware-fixed/``: its signal
    ranges are read from ``ranges_from/<case_name>/firmware-fixed/signal_ranges.json`` when
    given, else measured."""
    from flutterquell.codegen.generate import generate
    from flutterquell.design import design_file
    text = design_text(case_name)
    folder = design_file.write_folder(Path(out_root) / case_name, {"design.json": text})
    generate(folder, numeric_type)
    if numeric_type == "double":
        generate(folder, "float", out_dir=folder / FLOAT_DIRNAME)
    if fixed:
        ranges = None
        if ranges_from is not None:
            ranges = Path(ranges_from) / case_name / FIXED_DIRNAME / "signal_ranges.json"
        else:
            from flutterquell.workflow import measure_ranges
            ranges = measure_ranges(folder)
        generate(folder, "fixed", out_dir=folder / FIXED_DIRNAME, ranges=ranges)
    return folder


def main(argv=None) -> int:
    """Regenerate the committed firmware of the given (default: all) built-in cases."""
    ap = argparse.ArgumentParser(description="Regenerate firmware_c/generated/<case>/ for the built-in cases.")
    ap.add_argument("cases", nargs="*", help="built-in case names (default: every case with a patch)")
    ap.add_argument("--out", default=str(GENERATED), help=f"output root (default {GENERATED})")
    ap.add_argument("--type", default="double", choices=["double", "float"])
    ap.add_argument("--codegen-only", action="store_true",
                    help="regenerate every numeric type's firmware from the committed design.json (no design)")
    ap.add_argument("--ranges-from", default=None,
                    help="root holding <case>/firmware-fixed/signal_ranges.json to reuse (default: measure)")
    args = ap.parse_args(argv)
    cases = args.cases or builtin_cases_with_patches()
    for name in cases:
        if args.codegen_only:
            print(f"{name}: {codegen_committed(GENERATED / name, None if args.out == str(GENERATED) else args.out)}")
            continue
        out = regenerate(name, args.out, args.type, ranges_from=args.ranges_from)
        print(f"{name}: {out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
