"""Compile an FMU's binary and pack the archive, both reproducibly.

The binary is compiled from the FMU's own sources/ (relative paths, no debug information, so no
build path gets into it); the archive has its entries sorted, one fixed timestamp and fixed
permissions, so the same input gives the same bytes (tests/test_fmu.py builds twice).
"""

from __future__ import annotations

import shlex
import subprocess
import zipfile
from pathlib import Path

from ..bind.compile import compiler
from ..errors import BuildError

# FMI's platform names by (machine, system) of the compiler's target (`cc -dumpmachine`):
# FMI 3's platform tuple and FMI 2's platform folder.
_PLATFORMS = {
    ("x86_64", "linux"): ("x86_64-linux", "linux64", ".so"),
    ("aarch64", "linux"): ("aarch64-linux", "", ".so"),
    ("i686", "linux"): ("x86-linux", "linux32", ".so"),
    ("x86_64", "darwin"): ("x86_64-darwin", "darwin64", ".dylib"),
    ("arm64", "darwin"): ("aarch64-darwin", "", ".dylib"),
    ("aarch64", "darwin"): ("aarch64-darwin", "", ".dylib"),
}
ZIP_TIME = (1980, 1, 1, 0, 0, 0)  # the earliest a zip can say: no build time in the archive
FILE_MODE = 0o100644  # a regular file, rw-r--r--


def platform_folder(fmi: int, cc: str | None = None) -> tuple[str, str]:
    """(binaries/ folder name, shared library suffix) of the compiler's target."""
    cc = cc or compiler()
    try:
        triple = subprocess.run([cc, "-dumpmachine"], capture_output=True, text=True, check=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError) as err:
        raise BuildError(f"cannot ask the C compiler {cc!r} for its target ({err})") from None
    machine, _, rest = triple.partition("-")
    system = next((s for s in ("linux", "darwin") if s in rest), "")
    try:
        fmi3, fmi2, suffix = _PLATFORMS[(machine, system)]
    except KeyError:
        raise BuildError(f"no FMI platform name for the compiler's target {triple!r}") from None
    name = fmi3 if fmi == 3 else fmi2
    if not name:
        raise BuildError(f"FMI {fmi} has no platform name for the compiler's target {triple!r}; use --fmi 3")
    return name, suffix


def compile_binary(folder: Path, sources: tuple[str, ...], flags: tuple[str, ...], out: str) -> None:
    """Compile sources/ of `folder` into `folder/out`, a shared library (libm linked)."""
    cc = compiler()
    cmd = [cc, *flags, "-shared", "-Isources", *[f"sources/{s}" for s in sources], "-o", out, "-lm"]
    (folder / out).parent.mkdir(parents=True, exist_ok=True)
    proc = subprocess.run(cmd, capture_output=True, text=True, cwd=folder)
    if proc.returncode != 0:
        detail = (proc.stderr or proc.stdout).strip().splitlines()
        raise BuildError(f"compile of the FMU binary failed: {detail[0] if detail else proc.returncode} "
                         f"(command: {shlex.join(cmd)})")


def pack(folder: Path, archive: Path) -> None:
    """Zip every file under `folder` into `archive`, reproducibly (sorted, fixed time and modes)."""
    paths = sorted(p for p in folder.rglob("*") if p.is_file())
    with zipfile.ZipFile(archive, "w") as zf:
        for path in paths:
            info = zipfile.ZipInfo(path.relative_to(folder).as_posix(), date_time=ZIP_TIME)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = FILE_MODE << 16
            info.create_system = 3  # unix, whatever the host: the modes above mean the same everywhere
            zf.writestr(info, path.read_bytes(), compresslevel=9)
