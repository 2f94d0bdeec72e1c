"""Helpers of the FMU tests: the modelDescription of a unit, and its reset cycles under ASan."""
from __future__ import annotations

import json
import shutil
import subprocess
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SINGLE = ROOT / "firmware_c" / "generated" / "paper-single"
CYCLES_C = ROOT / "tests" / "data" / "fmu_cycles.c"
CYCLES3_C = ROOT / "tests" / "data" / "fmu3_cycles.c"


def fresh_design(dst: Path, numeric_type: str = "double", design: dict | None = None) -> Path:
    """A design folder ``dst`` with paper-single's design.json (or ``design``) and its firmware
    generated now by the current codegen (the committed firmware may lag the codegen). Fixed
    point takes its formats from the committed signal_ranges.json (measured SIL ranges)."""
    from flutterquell.codegen.generate import generate
    dst.mkdir(parents=True, exist_ok=True)
    if design is None:
        shutil.copyfile(SINGLE / "design.json", dst / "design.json")
    else:
        (dst / "design.json").write_text(json.dumps(design, indent=1), encoding="utf-8")
    ranges = SINGLE / "firmware-fixed" / "signal_ranges.json" if numeric_type == "fixed" else None
    generate(dst, numeric_type, ranges=ranges)
    return dst


def model_description(path: Path) -> ET.Element:
    with zipfile.ZipFile(path) as z:
        return ET.fromstring(z.read("modelDescription.xml"))


def have_cc() -> bool:
    return shutil.which("cc") is not None


def asan_cycles(fmu_path: Path, tmp_path: Path, nan: bool = True) -> subprocess.CompletedProcess:
    """Compile the unit's sources/ with tests/data/fmu_cycles.c under ASan/UBSan (strict warnings
    as errors) and run 50 instantiate -> step -> reset -> step -> terminate -> free cycles."""
    with zipfile.ZipFile(fmu_path) as z:
        z.extractall(tmp_path / "unit")
    src = tmp_path / "unit" / "sources"
    root = model_description(fmu_path)
    var = list(root.iter("ScalarVariable"))
    fmi3 = root.get("fmiVersion").startswith("3")
    if fmi3:                                        # <Float64 .../> and <Int32 .../> elements
        var = [v for v in root.find("ModelVariables") if v.get("causality") != "independent"]
        real = [v for v in var if v.tag == "Float64"]
        ints = [int(v.get("valueReference")) for v in var if v.tag == "Int32"]
        c_files = [f.get("name") for f in ET.parse(src / "buildDescription.xml").getroot().iter("SourceFile")]
    else:
        real = [v for v in var if v.find("Real") is not None]
        ints = [int(v.get("valueReference")) for v in var if v.find("Integer") is not None]
        c_files = [f.get("name") for f in root.iter("File")]
    vr = {c: [int(v.get("valueReference")) for v in real if v.get("causality") == c] for c in ("input", "output")}
    exe = tmp_path / "cycles"
    subprocess.run(["cc", "-std=c99", "-g", "-O1", "-Wall", "-Wextra", "-Wpedantic", "-Wconversion", "-Werror",
                    "-fsanitize=address,undefined", "-fno-sanitize-recover=undefined", "-fno-omit-frame-pointer",
                    "-I", str(src), *[str(src / f) for f in c_files], str(CYCLES3_C if fmi3 else CYCLES_C),
                    "-o", str(exe), "-lm"],
                   check=True)
    period = root.find("DefaultExperiment").get("stepSize")
    token = root.get("instantiationToken") if fmi3 else root.get("guid")
    return subprocess.run([str(exe), token, period, str(len(vr["input"])), str(min(vr["output"])),
                           str(len(vr["output"])), str(min(ints)), str(len(ints)), "1" if nan else "0"],
                          check=False, capture_output=True, text=True,
                          env={"ASAN_OPTIONS": "detect_leaks=1", "PATH": "/usr/bin:/bin"})
