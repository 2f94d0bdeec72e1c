"""FMI 3.0 specifics of the units: headers, binary folder, and stubs of the unsupported functions.

Every function ``fmi3Functions.h`` declares is exported (an importer such as Simulink resolves
them all); those the unit does not implement are generated from the declarations in
``fmi3FunctionTypes.h`` (FMPy's copy of the Modelica Association header) and return
``fmi3Error`` (``NULL`` for the other instantiation kinds).
"""
from __future__ import annotations

import re
from pathlib import Path

HEADERS = ("fmi3Functions.h", "fmi3FunctionTypes.h", "fmi3PlatformTypes.h")
BINARY_DIR = "x86_64-linux"
IMPLEMENTED = {"GetVersion", "SetDebugLogging", "InstantiateCoSimulation", "FreeInstance",
               "EnterInitializationMode", "ExitInitializationMode", "EnterStepMode", "Terminate", "Reset",
               "GetFloat64", "SetFloat64", "GetInt32", "DoStep"}
PLANT_IMPLEMENTED = IMPLEMENTED | {"SetInt32"}   # the plant's Int32 parameter drive

_TYPEDEF = re.compile(r"typedef\s+(fmi3Status|fmi3Instance|void|const\s+char\s*\*)\s*fmi3(\w+)TYPE\s*\(([^;]*)\)\s*;")


def _params(text: str) -> list[tuple[str, str]]:
    """(declaration, name) of each parameter of a C prototype's parameter list."""
    out = []
    for decl in (p.strip() for p in text.split(",")):
        decl = " ".join(decl.split())
        if decl in ("", "void"):
            continue
        m = re.search(r"(\w+)\s*(\[\s*\])?$", decl)
        out.append((decl, m.group(1)))
    return out


def stubs(headers_dir: Path, implemented=IMPLEMENTED) -> str:
    """C definitions of every declared FMI 3.0 function the unit does not implement (not in
    ``implemented``, the names without the ``fmi3`` prefix)."""
    text = (Path(headers_dir) / "fmi3FunctionTypes.h").read_text(encoding="utf-8")
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.DOTALL)
    out = []
    for ret, name, params in _TYPEDEF.findall(text):
        if name in implemented:
            continue
        ps = _params(params)
        voids = " ".join(f"(void){n};" for _, n in ps)
        ret = " ".join(ret.split())
        value = "fmi3Error" if ret == "fmi3Status" else "NULL"
        body = f"    {voids}\n" if voids else ""
        if ret == "void":
            out.append(f"void fmi3{name}({', '.join(d for d, _ in ps)})\n{{\n{body}}}\n")
        else:
            args = ", ".join(d for d, _ in ps) or "void"
            out.append(f"{ret} fmi3{name}({args})\n{{\n{body}    return {value};\n}}\n")
    return "\n".join(out)
