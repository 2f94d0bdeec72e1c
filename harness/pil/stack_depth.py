"""Worst-case stack of a function's whole call tree: GCC's frames plus the object code's calls.

A function's own frame is GCC's ``-fstack-usage`` figure (``.su`` files, bytes, "static" when
fixed at compile time). Its callees come from the object code (``objdump -dr``): every call or
tail-call relocation (``R_ARM_THM_CALL``, ``R_ARM_THM_JUMP24``, ``R_ARM_CALL``, ``R_ARM_JUMP24``,
``R_X86_64_PLT32`` / ``PC32`` on a call or jmp) and every direct ``bl`` / ``b`` / ``call`` to
another function's entry that needs no relocation. The worst case is then::

    worst(f) = frame(f) + max over callees c of worst(c)          (0 for a leaf)

along the deepest path. A tail call (``b.w`` to another function) reuses the caller's frame in
the machine code; counting it as a nested call is conservative. Callees with no ``.su`` entry
(libc / libgcc, e.g. ``memset``) are listed as ``external``: their frames are not counted, so a
figure with externals is the bound of the firmware's own code. An indirect call (``blx rN``)
or recursion makes the figure None (``unbounded``).
"""
from __future__ import annotations

import re
import subprocess
from pathlib import Path

_HEADER = re.compile(r"^[0-9a-f]+ <([^>]+)>:\s*$")
_RELOC = re.compile(r"^\s*[0-9a-f]+:\s+(R_ARM_THM_CALL|R_ARM_THM_JUMP24|R_ARM_CALL|R_ARM_JUMP24|"
                    r"R_ARM_THM_JUMP19|R_X86_64_PLT32|R_X86_64_PC32)\s+(\S+?)(?:[+-]0x[0-9a-f]+)?\s*$")
_DIRECT = re.compile(r"^\s*[0-9a-f]+:\s+(?:[0-9a-f]{2,8}\s)+\s*(bl|blx|b|b\.w|b\.n|call|callq|jmp|jmpq)\s+"
                     r"[0-9a-f]+ <([^>+]+)>\s*$")
_INDIRECT = re.compile(r"^\s*[0-9a-f]+:\s+(?:[0-9a-f]{2,8}\s)+\s*(blx\s+r\d+|call[q]?\s+\*)")
_INSN = re.compile(r"^\s*[0-9a-f]+:\s")
METHOD = ("worst(f) = frame(f) + max over callees worst(callee): frames from GCC -fstack-usage, "
          "calls from the object code (objdump -dr: call / tail-call relocations and direct branches "
          "to another function's entry); tail calls counted as nested (conservative); external "
          "library callees listed, their frames not counted")


def stack_usage(su_files) -> dict:
    """{function: (bytes, kind)} from GCC's ``.su`` files (``file:line:col:name<TAB>N<TAB>kind``)."""
    res = {}
    for su in su_files:
        if not Path(su).is_file():
            continue
        for line in Path(su).read_text().splitlines():
            parts = line.split("\t")
            if len(parts) >= 3:
                res[parts[0].rsplit(":", 1)[-1]] = (int(parts[1]), parts[2].strip())
    return res


def stack_frames(su_files) -> dict:
    """{function: bytes} from GCC ``.su`` files (:func:`stack_usage` without the kinds)."""
    return {f: b for f, (b, _) in stack_usage(su_files).items()}


def call_graph(disassembly: str) -> tuple[dict, set]:
    """({function: set of callees}, functions with an indirect call) of ``objdump -dr`` text.

    A relocation names the real target of the branch above it (an unrelocated ``bl 0 <self>``
    of an object file points at its own section until linked); a direct branch to another
    function's entry (no ``+offset``) with no relocation is a call too."""
    graph, indirect = {}, set()
    fn, pending, branch = None, None, False
    for line in disassembly.splitlines():
        m = _HEADER.match(line)
        if m:
            fn, pending, branch = m.group(1), None, False
            graph.setdefault(fn, set())
            continue
        if fn is None:
            continue
        r = _RELOC.match(line)
        if r:
            if branch or r.group(1).startswith("R_ARM_"):
                target = r.group(2)
                graph[fn].add(target[len(".text."):] if target.startswith(".text.") else target)
            pending, branch = None, False
            continue
        if not _INSN.match(line):
            continue
        if pending is not None:                 # the branch above had no relocation: direct
            graph[fn].add(pending)
        if _INDIRECT.match(line):
            indirect.add(fn)
        d = _DIRECT.match(line)
        branch = d is not None
        pending = d.group(2) if d and d.group(2) != fn else None
    if fn is not None and pending is not None:
        graph[fn].add(pending)
    return graph, indirect


def worst_case(fn: str, frames: dict, graph: dict, indirect=frozenset()) -> dict:
    """{bytes, path, external, unbounded} of ``fn``'s call tree (:data:`METHOD`); ``bytes`` None
    when ``fn`` has no frame, an indirect call or recursion on its tree (``unbounded`` says why)."""
    memo: dict = {}

    def walk(f: str, stack: tuple) -> tuple:
        if f in stack:
            return None, [f], set(), f"recursion through {f}"
        if f in memo:
            return memo[f]
        if f not in frames:
            return 0, [], {f}, None
        if f in indirect:
            return None, [f], set(), f"indirect call in {f}"
        best, path, ext, why = 0, [], set(), None
        for c in sorted(graph.get(f, ())):
            b, p, e, w = walk(c, stack + (f,))
            ext |= e
            if w is not None:
                why = why or w
            elif c in frames and (b > best or not path):
                best, path = b, p
        memo[f] = (None if why else frames[f] + best, [f, *path], ext, why)
        return memo[f]

    if fn not in frames:
        return {"bytes": None, "path": [], "external": [], "unbounded": f"no -fstack-usage entry for {fn}"}
    b, path, ext, why = walk(fn, ())
    return {"bytes": b, "path": path, "external": sorted(ext), "unbounded": why}


def disassemble(objdump: str, objs, cwd) -> str:
    """``objdump -dr`` of object files (text)."""
    p = subprocess.run([objdump, "-dr", *map(str, objs)], cwd=cwd, capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(f"{objdump} -dr failed: {p.stderr.strip()[:300]}")
    return p.stdout


def public_functions(nm: str, objs, cwd) -> list:
    """Global function symbols (``T``) defined in ``objs``, sorted."""
    p = subprocess.run([nm, "-g", "--defined-only", *map(str, objs)], cwd=cwd, capture_output=True, text=True)
    if p.returncode != 0:
        raise RuntimeError(f"{nm} failed: {p.stderr.strip()[:300]}")
    return sorted({f[2] for f in (ln.split() for ln in p.stdout.splitlines()) if len(f) == 3 and f[1] == "T"})


def call_tree_stacks(objdump: str, nm: str, objects, cwd) -> dict:
    """{public function: :func:`worst_case`} of ``objects`` [(object file, its .su file)]; each
    object is its own graph (static helpers of the same name in two objects stay apart)."""
    out = {}
    for obj, su in objects:
        frames = stack_frames([Path(cwd) / su])
        graph, indirect = call_graph(disassemble(objdump, [obj], cwd))
        out.update({fn: worst_case(fn, frames, graph, indirect) for fn in public_functions(nm, [obj], cwd)})
    return out
