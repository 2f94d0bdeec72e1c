"""Render the firmware of a design folder and write it atomically.

``generate(design_dir)`` reads ``design_dir/design.json`` and writes ``design_dir/firmware/``
(or ``out_dir``): controller.[ch], shunt.[ch], fq_util.h, test_vectors.h, test_runner.c,
Makefile, manifest.json. The folder is built in a temporary sibling and renamed into place,
so a failure leaves the previous folder (or nothing) — never a partial one. The same design
gives byte-identical files (no timestamps, no absolute paths, sorted everything).
"""
from __future__ import annotations

import hashlib
import json
import os
import shutil
import tempfile
from pathlib import Path

from .context import RenderContext
from .render import NUMERIC_TYPES, CodegenError, build_float_context, render_files
from .render_fixed import build_fixed_context, ranges_or_error

FIRMWARE_DIRNAME = "firmware"


def load_design(design_dir) -> tuple[dict, str]:
    """(design dict, sha256 of the design.json bytes) of a design folder or file, validated
    against the typed view :class:`flutterquell.design.files.FirmwareDesign` of what code
    generation reads (types, bounds, sizes): :class:`CodegenError` naming the key otherwise."""
    from flutterquell.design.files import MAX_FILE_BYTES, FirmwareDesign, check_design
    p = Path(design_dir)
    if p.is_dir():
        p = p / "design.json"
    if not p.is_file():
        raise CodegenError(f"{p}: no design.json (run `flutterquell design CASE --out DIR` first)")
    with open(p, "rb") as fh:
        raw = fh.read(MAX_FILE_BYTES + 1)
    if len(raw) > MAX_FILE_BYTES:
        raise CodegenError(f"{p}: larger than {MAX_FILE_BYTES} bytes, not a design.json")
    try:
        design = json.loads(raw.decode("utf-8"))
    except (UnicodeDecodeError, json.JSONDecodeError, RecursionError) as e:
        raise CodegenError(f"{p}: not valid JSON ({e})") from None
    check_design(design, str(p), error=CodegenError, model=FirmwareDesign)
    return design, hashlib.sha256(raw).hexdigest()


def load_ranges(path) -> dict:
    """A signal-range file (``signal_ranges.json`` of a fixed-point firmware folder)."""
    p = Path(path)
    if p.is_dir():
        p = p / "signal_ranges.json"
    try:
        return json.loads(p.read_text(encoding="utf-8"))
    except OSError as e:
        raise CodegenError(f"{p}: cannot read the signal ranges ({e.strerror})") from None
    except json.JSONDecodeError as e:
        raise CodegenError(f"{p}: not valid JSON ({e})") from None


def build_context(design: dict, design_sha256: str, numeric_type: str = "double", prefix: str | None = None,
                  ranges: dict | None = None) -> RenderContext:
    """The typed template context of one design and numeric type, a
    :class:`~codegen.context.FloatContext` or :class:`~codegen.context.FixedContext`
    (``ranges``: the signal ranges the fixed-point formats are chosen from,
    :mod:`harness.scaling`; fixed only)."""
    if numeric_type == "fixed":
        return build_fixed_context(design, design_sha256, prefix, ranges_or_error(ranges))
    return build_float_context(design, design_sha256, numeric_type, prefix)


def render(design_dir, numeric_type: str = "double", prefix: str | None = None, ranges=None) -> dict:
    """{file name: text} of the firmware of a design folder (nothing written).

    ``fixed`` needs the signal ranges: ``ranges`` (a dict or a path to a range file), as the
    harness measures them (:func:`flutterquell.harness.scaling.signal_ranges`); code generation
    itself runs nothing.
    """
    if numeric_type not in NUMERIC_TYPES:
        raise CodegenError(f"numeric type must be one of {NUMERIC_TYPES}, got {numeric_type!r}")
    design, sha = load_design(design_dir)
    if numeric_type == "fixed":
        if ranges is None:
            raise CodegenError("the fixed-point type needs a signal-range file (--ranges FILE; "
                               "`flutterquell codegen DIR --type fixed` measures one when none is given)")
        if not isinstance(ranges, dict):
            ranges = load_ranges(ranges)
    return render_files(build_context(design, sha, numeric_type, prefix, ranges))


def write_tree(out_dir, files: dict) -> Path:
    """Replace folder ``out_dir`` by exactly ``files`` {name: text}, atomically.

    The new folder is written in full beside the target, then swapped in with renames; the
    old folder (if any) is removed only after the new one is in place. Any ``OSError`` (disk
    full, read-only or missing permission) is one :class:`CodegenError` naming ``out_dir`` and
    the reason, with the previous folder (or none) in place and no staging folder left behind.
    """
    out = Path(out_dir).resolve()
    for name in files:
        if "/" in name or "\\" in name or name.startswith("."):
            raise CodegenError(f"refusing to write {name!r}: not a plain file name")
    tmp = old = None
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(prefix=f".{out.name}.new.", dir=out.parent))
        for name, text in sorted(files.items()):
            with open(tmp / name, "w", encoding="utf-8", newline="\n") as fh:
                fh.write(text)
        os.chmod(tmp, 0o755)
        old = _swap_in(tmp, out)
    except OSError as e:
        kept = "the previous folder is unchanged" if out.exists() else "nothing was written"
        raise CodegenError(f"{out}: cannot write the firmware ({e.strerror or type(e).__name__}); {kept}") from None
    finally:
        for d in (tmp, old):
            if d is not None and d.exists():
                shutil.rmtree(d, ignore_errors=True)
    return out


def _swap_in(tmp: Path, out: Path) -> Path | None:
    """Rename the finished ``tmp`` to ``out``; the previous ``out`` is moved aside first and
    returned (for removal), or put back if the swap fails."""
    if not out.exists():
        os.rename(tmp, out)
        return None
    old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old.", dir=out.parent))
    os.rmdir(old)
    os.rename(out, old)
    try:
        os.rename(tmp, out)
    except OSError as e:
        try:
            os.rename(old, out)               # put the previous folder back
        except OSError:
            raise CodegenError(f"{out}: cannot write the firmware ({e.strerror or type(e).__name__}), and the "
                               f"previous folder could not be put back: it is kept as {old}") from None
        raise
    return old


def generate(design_dir, numeric_type: str = "double", prefix: str | None = None, out_dir=None,
             ranges=None) -> Path:
    """Generate the firmware of ``design_dir`` into ``out_dir`` (default ``design_dir/firmware``)."""
    files = render(design_dir, numeric_type, prefix, ranges)
    base = Path(design_dir)
    if base.is_file():
        base = base.parent
    return write_tree(out_dir if out_dir is not None else base / FIRMWARE_DIRNAME, files)


def main_codegen(design_dir, numeric_type: str = "double", prefix: str | None = None, ranges=None) -> Path:
    """CLI hook of ``flutterquell codegen DIR [--type double|float|fixed] [--prefix NAME]
    [--ranges FILE]``.

    Writes ``DIR/firmware/`` and returns its path; raises :class:`CodegenError` (a
    ``ValueError``) with a one-line reason for a bad design, type, prefix or range file.
    """
    return generate(design_dir, numeric_type, prefix, ranges=ranges)
