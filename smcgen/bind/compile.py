"""Compile a generated folder: the strict C core check and the Python extension.

Products go to `<folder>/build/` (naming.BUILD), with a stamp of the sources they came from, so a
loader can tell a stale binary from a current one.
"""

from __future__ import annotations

import hashlib
import json
import os
import shlex
import subprocess
import sysconfig
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np

from .. import naming
from ..errors import BuildError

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


def source_hash(folder: Path, robot: str) -> str:
    h = hashlib.sha256()
    names = naming.files(robot)
    for name in (names.header, names.source, names.binding, *simulation_sources(folder, robot)):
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


def compile_folder(folder: Path, robot: str, python: bool = True) -> None:
    """Check the core with the strict flags and build the extension from the same object.

    The core is compiled once (strict flags, position independent) and linked into the
    extension: compiling it twice doubled the CPU time of a build, and for 7-12 joints the
    core's big straight-line functions are most of it. The binding compiles alongside.
    """
    folder = Path(folder)
    names = naming.files(robot)
    build = folder / naming.BUILD
    build.mkdir(exist_ok=True)
    cc = compiler()
    sim = [n for n in simulation_sources(folder, robot) if n.endswith(".c")]
    extra = [str(folder / n) for n in sim]
    if (folder / names.example).exists():
        extra.append(str(folder / names.example))
    strict = [cc, *STRICT_FLAGS, "-O2", "-fno-math-errno", "-fPIC", "-c"]  # objects land in build/
    jobs = [([*strict, str(folder / names.source)], "strict C99 compile of the core")]
    if extra:
        jobs.append(([*strict, *extra], "strict C99 compile of the plant, batch and example files"))
    if python:
        includes = [f"-I{sysconfig.get_paths()['include']}", f"-I{np.get_include()}", f"-I{folder}"]
        jobs.append(([cc, "-O2", "-fno-math-errno", "-fPIC", *includes, "-c", str(folder / names.binding)],
                     "compile of the Python binding"))
    with ThreadPoolExecutor(max_workers=len(jobs)) as pool:
        for fut in [pool.submit(_run, cmd, what, build) for cmd, what in jobs]:
            fut.result()
    if python:
        objects = [str(build / (Path(n).stem + ".o")) for n in (names.source, names.binding, *sim)]
        _run([cc, "-shared", *objects, "-o", str(extension_path(folder, robot)), "-lm"],
             "link of the Python extension", build)
        (build / naming.STAMP).write_text(json.dumps({"sources": source_hash(folder, robot)}) + "\n")


def is_current(folder: Path, robot: str) -> bool:
    """True when the extension exists and was built from the sources now in the folder."""
    stamp = Path(folder) / naming.BUILD / naming.STAMP
    try:
        return stamp.exists() and extension_path(folder, robot).exists() and (
            json.loads(stamp.read_text()).get("sources") == source_hash(folder, robot)
        )
    except (OSError, ValueError):
        return False
