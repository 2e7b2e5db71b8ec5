"""Bounded time and stack of a generated controller (docs/verification.md).

loops(): every loop of the controller's source <robot>.c with its trip count, read from the C:
a loop passes when its bound is a constant (a literal or one of the robot's size macros) or a
parameter that every call site gives as one (`size` of the finite test, `m` of the sincos
kernel), and the file has no other loop (`while`, `do`) and no `goto`. Then the step's cost
cannot grow with the data: its only data-dependent control flow is the early exit of the
finite test and the branches of the clip and the status bits, each bounded by a constant.

stack_usage(): gcc's -fstack-usage of every function of <robot>.c at the build's own flags,
written to build/stack.json; compiler- and flag-dependent, so it is not in manifest.json (which
must be byte-identical on every machine).
"""

from __future__ import annotations

import json
import re
import shutil
import subprocess
from dataclasses import dataclass
from pathlib import Path

from .. import naming
from ..errors import BuildError

STACK_FILE = "stack.json"  # in the folder's build/
# Parameters of a helper that are loop bounds, and the argument that gives them at each call.
_BOUND_PARAMS = {"size": r"_finite\(([^;]*?),\s*([^,;()]+)\)", "m": r"_sincos4\(([^;]*?),\s*([^,;()]+)\)"}


@dataclass(frozen=True)
class Loop:
    header: str  # the for (...) text
    bound: str  # the bound as written
    constant: bool


def _strip_comments(text: str) -> str:
    return re.sub(r"/\*.*?\*/", " ", re.sub(r"//[^\n]*", " ", text), flags=re.S)


def loops(source: str, robot: str) -> tuple[tuple[Loop, ...], list[str]]:
    """The loops of a controller's C text and the problems found (empty: every loop bounded by a
    constant, no while/do/goto)."""
    code = _strip_comments(source)
    problems = [f"'{kw}' in the controller" for kw in ("while", "goto") if re.search(rf"\b{kw}\b", code)]
    if re.search(r"\bdo\s*\{", code):
        problems.append("'do' loop in the controller")
    prefix = naming.macro_prefix(robot)
    constant = re.compile(rf"^(\d+|{prefix}_[A-Z_]+)$")
    out = []
    for m in re.finditer(r"\bfor\s*\(([^;]*);([^;]*);([^)]*)\)", code):
        cond = m.group(2).strip()
        # i < N, i <= (N - 4) (the sum_finite loops: MISRA 12.1's parentheses, no i + 4 to overflow)
        b = re.match(r"^\w+\s*(<|<=)\s*(\(\S+\s*-\s*\d+\)|\S+)$", cond)
        bound = b.group(2) if b else cond
        core = re.sub(r"^\((\S+)\s*-\s*\d+\)$", r"\1", bound)
        ok = b is not None and (constant.match(core) is not None or bound in _BOUND_PARAMS)
        out.append(Loop(m.group(0), bound, ok))
        if not ok:
            problems.append(f"loop bound not constant: {m.group(0)}")
    for param, call in _BOUND_PARAMS.items():
        for args in re.findall(call, code):
            if args[1].strip().startswith("int "):
                continue  # the helper's own definition
            if not constant.match(args[1].strip()):
                problems.append(f"call with a non-constant {param}: ...{args[1].strip()})")
    return tuple(out), problems


def stack_usage(folder: Path, robot: str, cc: str = "gcc", flags: tuple[str, ...] | None = None) -> dict[str, int]:
    """Bytes of stack frame per function of <robot>.c, compiled with the folder's own flags (the
    Makefile's CFLAGS) and -fstack-usage; also written to build/stack.json. Raises BuildError
    when the compiler is missing or a frame is unbounded (a VLA or alloca; "dynamic,bounded", the
    arguments gcc pushes for a call, is bounded)."""
    from ..emit.context import CORE_CFLAGS

    if shutil.which(cc) is None:
        raise BuildError(f"{cc}: not installed")
    build = Path(folder) / naming.BUILD
    build.mkdir(exist_ok=True)
    src = Path(folder) / naming.files(robot).source
    obj = build / "stack_usage.o"
    # Paths relative to build/, where the compiler runs (a relative folder would be resolved twice).
    cmd = [cc, *(flags or tuple(CORE_CFLAGS.split())), "-fstack-usage", "-c", f"../{src.name}", "-o", obj.name]
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=build)
    if proc.returncode != 0:
        raise BuildError(f"{src}: does not compile: {proc.stderr.strip()[:2000]}")
    frames: dict[str, int] = {}
    for line in obj.with_suffix(".su").read_text().splitlines():
        where, size, kind = line.rsplit("\t", 2)
        if kind not in ("static", "dynamic,bounded"):
            raise BuildError(f"{src}: {where} has a {kind} stack frame")
        frames[where.rsplit(":", 1)[1]] = int(size)
    (build / STACK_FILE).write_text(json.dumps({"compiler": cc, "flags": list(cmd[1:-4]), "frames": frames},
                                               indent=2, sort_keys=True) + "\n")
    return frames
