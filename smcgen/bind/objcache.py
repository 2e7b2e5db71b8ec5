"""Compiled objects cached by content hash, so an unchanged translation unit is never recompiled.

The key of an object is the SHA-256 of everything its bytes depend on: the compiler's identity
(its path and `--version`), the full command line (flags, include folders) and the bytes of the
source and of every header of its folder that it includes (`#include "..."`, followed through the
headers). A model function's file includes none, so its object survives any change of the robot
file that leaves the function alone (a gain, a limit, the observer). A hit is copied into the build folder; a miss is
compiled there and then stored. Entries are written to a temporary name and renamed, so builds
running side by side never see half an object.

Location: `$SMCGEN_CACHE_DIR` if set, else `$XDG_CACHE_HOME/smcgen/objects`, else
`~/.cache/smcgen/objects`; never inside a generated folder. `SMCGEN_CACHE_DIR=off` disables it.
The cache is not pruned: deleting the folder at any time is safe.
"""

from __future__ import annotations

import functools
import hashlib
import os
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

OFF = "off"


def cache_dir() -> Path | None:
    """The cache folder (not created here), or None when caching is switched off."""
    explicit = os.environ.get("SMCGEN_CACHE_DIR")
    if explicit:
        return None if explicit == OFF else Path(explicit)
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "smcgen" / "objects"


@functools.lru_cache(maxsize=None)
def compiler_identity(cc: str) -> str:
    """The compiler's resolved path and version text: a new compiler never reuses old objects."""
    path = shutil.which(cc) or cc
    try:
        version = subprocess.run([cc, "--version"], capture_output=True, text=True, check=False).stdout
    except OSError:
        version = ""
    return f"{os.path.realpath(path)}\n{version}"


_INCLUDE = re.compile(rb'^\s*#\s*include\s+"([^"]+)"', re.M)


def local_includes(source: Path) -> list[Path]:
    """The headers beside source that it includes, directly or through each other (sorted)."""
    seen: set[Path] = set()
    todo = [source]
    while todo:
        for name in _INCLUDE.findall(todo.pop().read_bytes()):
            path = source.parent / name.decode()
            if path.is_file() and path not in seen:
                seen.add(path)
                todo.append(path)
    return sorted(seen)


def object_key(cmd: list[str], source: Path) -> str:
    """The key of the object `cmd` makes from `source` (with the headers it includes)."""
    h = hashlib.sha256()
    h.update(compiler_identity(cmd[0]).encode() + b"\0")
    h.update("\0".join(cmd[1:]).encode() + b"\0")
    for path in [source, *local_includes(source)]:
        h.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()


def fetch(key: str, dest: Path) -> bool:
    """Copy the cached object of `key` to dest; False when there is none (or no cache)."""
    folder = cache_dir()
    if folder is None:
        return False
    entry = folder / key[:2] / f"{key}.o"
    try:
        shutil.copyfile(entry, dest)
    except OSError:
        return False
    return True


def store(key: str, obj: Path) -> None:
    """Keep obj under key; a cache that cannot be written is skipped (it is only a speed-up)."""
    folder = cache_dir()
    if folder is None:
        return
    entry = folder / key[:2] / f"{key}.o"
    tmp: str | None = None
    try:
        entry.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{key}.", dir=entry.parent)
        os.close(fd)
        shutil.copyfile(obj, tmp)
        os.replace(tmp, entry)
        tmp = None
    except OSError:
        pass
    finally:
        if tmp is not None:
            Path(tmp).unlink(missing_ok=True)
