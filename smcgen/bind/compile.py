"""Compile a generated folder: the strict C core check and the Python extension.

Products go to `<folder>/build/` (naming.BUILD), with a stamp of the sources they came from, so a
loader can tell a stale binary from a current one. Objects are cached by content hash
(bind/objcache.py) outside the folder.
"""

from __future__ import annotations

import hashlib
import json
import os
import shlex
import subprocess
import sysconfig
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import naming
from ..errors import BuildError
from . import objcache

# The generated C meets all of these under gcc and clang (tests/test_c_compilers.py); -Wvla
# makes "no variable-length arrays" a compile error.
STRICT_FLAGS = (
    "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wshadow", "-Wconversion", "-Wdouble-promotion",
    "-Wvla",
)


def compiler() -> str:
    return os.environ.get("CC", "cc")


def simulation_sources(folder: Path, robot: str) -> list[str]:
    """The plant and batch driver files of a folder, when it has them (C files first)."""
    return [n for n in naming.files(robot).simulation if (Path(folder) / n).exists()]


def library_sources(folder: Path, robot: str) -> list[str]:
    """The C files of the static library that the folder has: the controller's and one per model
    function (a model-only folder has its model functions in <robot>.c alone)."""
    return [n for n in naming.files(robot).core_sources if (Path(folder) / n).exists()]


def source_hash(folder: Path, robot: str) -> str:
    h = hashlib.sha256()
    names = naming.files(robot)
    model_header = [names.model_header] if (folder / names.model_header).exists() else []  # a controller's
    for name in (names.header, *model_header, *library_sources(folder, robot), names.binding,
                 *simulation_sources(folder, robot)):
        h.update(name.encode() + b"\0" + (folder / name).read_bytes() + b"\0")
    h.update(sysconfig.get_config_var("EXT_SUFFIX").encode())
    return h.hexdigest()


def extension_path(folder: Path, robot: str) -> Path:
    """The binary's name carries its source hash: a process that loaded an older build
    gets the new code instead of the dynamic loader's cached copy of the same path."""
    tag = source_hash(folder, robot)[:12]
    return folder / naming.BUILD / naming.extension_file(robot, tag, sysconfig.get_config_var("EXT_SUFFIX"))


def _run(cmd: list[str], what: str, cwd: Path | None = None) -> None:
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=cwd)
    if proc.returncode != 0:
        detail = (proc.stderr or proc.stdout).strip().splitlines()
        first = detail[0] if detail else f"exit code {proc.returncode}"
        raise BuildError(f"{what} failed: {first} (command: {shlex.join(cmd)})")


@dataclass(frozen=True)
class Unit:
    """One translation unit to compile: `source` (relative to the folder) into build/<stem>.o."""

    source: str
    flags: tuple[str, ...]
    what: str

    def command(self, cc: str) -> list[str]:
        """Relative paths only (the compiler runs in the folder), so the cache key does not depend
        on where the folder is (a build compiles in a staging folder, then renames it)."""
        return [cc, *self.flags, "-c", self.source, "-o", f"{naming.BUILD}/{Path(self.source).stem}.o"]


def _compile(folder: Path, unit: Unit, cc: str) -> str:
    """Compile one unit, or copy its object from the cache; returns "compiled" or "cached"."""
    cmd = unit.command(cc)
    obj = folder / cmd[-1]
    key = objcache.object_key(cmd, folder / unit.source)
    if objcache.fetch(key, obj):
        return "cached"
    _run(cmd, unit.what, folder)
    objcache.store(key, obj)
    return "compiled"


# Model functions with at least this many operations compile with -Os instead of -O2: for their
# straight-line code gcc's time goes to register allocation, which -Os cuts to about 40 % (arm12's
# Cdot, 13,500 operations: 2.6 s instead of 6.4 s), and the code runs as fast or 2-4 % faster
# (arm12 Cdot 3.63 against 3.74 us, C 1.36 against 1.40 us, Mdot 0.87 against 0.90 us; gcc 12,
# AMD EPYC). The controller's own file (the law, in the step) stays at -O2.
SMALL_CODE_FROM = 1000


def _operations(folder: Path) -> dict[str, int]:
    """Operations per model function, from the folder's manifest ({} when it has none)."""
    try:
        functions = json.loads((folder / naming.MANIFEST).read_text())["functions"]
    except (OSError, ValueError, KeyError):
        return {}
    return {k: int(v.get("operations", 0)) for k, v in functions.items()}


def units(folder: Path, robot: str, python: bool = True) -> list[Unit]:
    """What a build compiles: every C file on its own, the largest first (they run in parallel)."""
    names = naming.files(robot)
    strict = (*STRICT_FLAGS, "-O2", "-fno-math-errno", "-fPIC")
    out = [Unit(names.source, strict, f"strict C99 compile of {names.source}")]
    ops = _operations(folder)
    for quantity, n in zip(naming.MODEL_QUANTITIES, names.model_sources):
        if not (folder / n).exists():  # a model-only folder
            continue
        level = "-Os" if ops.get(quantity, 0) >= SMALL_CODE_FROM else "-O2"
        flags = (*STRICT_FLAGS, level, "-fno-math-errno", "-fPIC")
        out.append(Unit(n, flags, f"strict C99 compile of {n}"))
    sim = [n for n in simulation_sources(folder, robot) if n.endswith(".c")]
    out += [Unit(n, strict, f"strict C99 compile of {n}") for n in sim]
    if (folder / names.example).exists():
        out.append(Unit(names.example, strict, f"strict C99 compile of {names.example}"))
    if python:
        includes = (f"-I{sysconfig.get_paths()['include']}", f"-I{np.get_include()}", "-I.")
        out.append(Unit(names.binding, ("-O2", "-fno-math-errno", "-fPIC", *includes), "compile of the Python binding"))
    return sorted(out, key=lambda u: -(folder / u.source).stat().st_size)


def compile_folder(folder: Path, robot: str, python: bool = True) -> dict[str, str]:
    """Check the core with the strict flags and build the extension from the same objects.

    Every C file is its own translation unit (one per model function: the big straight-line
    functions are most of a build's CPU time), compiled in parallel on the machine's cores, and
    each object is taken from the content-hash cache (bind/objcache.py) when its source, headers,
    flags and compiler are unchanged. The core is compiled once (strict flags, position
    independent) and linked into the extension. Returns {source: "compiled" or "cached"}.
    """
    folder = Path(folder)
    names = naming.files(robot)
    build = folder / naming.BUILD
    build.mkdir(exist_ok=True)
    cc = compiler()
    todo = units(folder, robot, python)
    with ThreadPoolExecutor(max_workers=max(1, min(len(todo), os.cpu_count() or 1))) as pool:
        futures = [(u.source, pool.submit(_compile, folder, u, cc)) for u in todo]
        done = {source: fut.result() for source, fut in futures}
    if python:
        sim = [n for n in simulation_sources(folder, robot) if n.endswith(".c")]
        # Names relative to build/, where the linker runs: a relative folder ("generated/leg") would
        # otherwise be resolved twice, from the caller's directory and again from build/.
        objects = [Path(n).stem + ".o" for n in (*library_sources(folder, robot), names.binding, *sim)]
        _run([cc, "-shared", *objects, "-o", extension_path(folder, robot).name, "-lm"],
             "link of the Python extension", build)
        (build / naming.STAMP).write_text(json.dumps({"sources": source_hash(folder, robot)}) + "\n")
    return done


def is_current(folder: Path, robot: str) -> bool:
    """True when the extension exists and was built from the sources now in the folder."""
    stamp = Path(folder) / naming.BUILD / naming.STAMP
    try:
        return stamp.exists() and extension_path(folder, robot).exists() and (
            json.loads(stamp.read_text()).get("sources") == source_hash(folder, robot)
        )
    except (OSError, ValueError):
        return False
