"""Write rendered files so that a failure never leaves a half-written output folder.

A build of `out` works in a staging folder `.<out>.new-<token>` beside it and swaps it in at the
end (the previous output passes through `.<out>.old-<token>/previous`). A build killed midway
(kill -9, a power cut) leaves those behind; the next build of the same output removes them, and
puts the previous output back if the build died between the two renames of the swap.

Leftovers are told from the folders of a concurrent build by a lock: each build holds an
exclusive flock on `.<out>.lock-<token>` for as long as its folders exist, and the kernel drops
the lock of a process that is gone, however it went. (POSIX, like the rest of smcgen.)
"""

from __future__ import annotations

import fcntl
import glob
import os
import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator

from ..errors import BuildError


def write_files(files: dict[str, str], folder: Path) -> None:
    """Write {relative path: text} into folder (which exists), bytes exactly as given."""
    for rel, text in sorted(files.items()):
        path = folder / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(text.encode("utf-8"))


def _sibling(out: Path, kind: str, token: str = "") -> Path:
    """`.<out>.<kind>-<token>` beside out: kind is lock, new (staging) or old (the previous output)."""
    return out.parent / f".{out.name}.{kind}-{token}"


def _siblings(out: Path, kind: str) -> dict[str, Path]:
    """The token -> path of every `.<out>.<kind>-*` beside out."""
    prefix = _sibling(out, kind).name
    return {p.name[len(prefix):]: p for p in out.parent.glob(glob.escape(prefix) + "*")}


def _same_file(fd: int, path: Path) -> bool:
    try:
        return os.stat(path).st_ino == os.fstat(fd).st_ino
    except FileNotFoundError:
        return False


@contextmanager
def _lock(out: Path) -> Iterator[str]:
    """Hold a fresh lock beside out for the block; yields its token."""
    while True:
        fd, name = tempfile.mkstemp(prefix=_sibling(out, "lock").name, dir=out.parent)
        fcntl.flock(fd, fcntl.LOCK_EX)
        # A cleaner may have taken the new file for a leftover and removed it before our flock.
        if _same_file(fd, Path(name)):
            break
        os.close(fd)
    try:
        yield Path(name).name[len(_sibling(out, "lock").name):]
    finally:
        Path(name).unlink(missing_ok=True)
        os.close(fd)


def _clean(out: Path, token: str) -> list[Path]:
    """Remove the staging folders of a build that is gone; its previous output back if out is missing."""
    stage, old = _sibling(out, "new", token), _sibling(out, "old", token)
    previous = old / "previous"
    if previous.is_dir() and not out.exists():  # it died between the two renames of its swap
        previous.rename(out)
    found = [p for p in (stage, old) if p.exists()]
    for path in found:
        shutil.rmtree(path, ignore_errors=True)
    return found


def remove_leftovers(out: Path) -> list[Path]:
    """Remove what builds of `out` that are no longer running left beside it; returns those folders.

    Folders whose build still runs (its lock is held) are left alone. Folders without any lock
    file are from an smcgen before the locks, or from a build that died before taking one.
    """
    out = Path(out).resolve()
    removed: list[Path] = []
    for token, lock in sorted(_siblings(out, "lock").items()):
        try:
            fd = os.open(lock, os.O_RDWR)
        except FileNotFoundError:  # its build just finished
            continue
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:  # its build is running
            os.close(fd)
            continue
        try:
            if _same_file(fd, lock):
                removed += _clean(out, token)
                lock.unlink(missing_ok=True)
        finally:
            os.close(fd)
    for kind in ("new", "old"):
        for token in sorted(_siblings(out, kind)):
            # A build takes its lock before it makes its folders, so a folder seen here whose lock
            # does not exist now is nobody's.
            if not _sibling(out, "lock", token).exists():
                removed += _clean(out, token)
    return removed


@contextmanager
def staged(out: Path) -> Iterator[Path]:
    """Yield a staging folder beside `out`; on success it replaces `out`, on error it vanishes.

    Everything (writing and compiling) happens in the staging folder, so an existing output is
    untouched until the new one is complete. Leftovers of earlier builds of `out` that were killed
    are removed first.
    """
    out = Path(out).resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    remove_leftovers(out)
    with _lock(out) as token:
        stage, old = _sibling(out, "new", token), _sibling(out, "old", token)
        stage.mkdir()
        try:
            yield stage
        except BaseException:
            shutil.rmtree(stage, ignore_errors=True)
            raise
        try:
            if out.exists():
                old.mkdir()
                out.rename(old / "previous")
            stage.rename(out)
        except OSError as err:  # e.g. a concurrent build of the same output swapped in first
            _clean(out, token)
            raise BuildError(f"{out}: the new output could not replace the old one ({err})") from None
        shutil.rmtree(old, ignore_errors=True)
