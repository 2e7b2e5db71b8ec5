"""Write rendered files so that a failure never leaves a half-written output folder."""

from __future__ import annotations

import shutil
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator


def write_files(files: dict[str, str], folder: Path) -> None:
    """Write {relative path: text} into folder (which exists), bytes exactly as given."""
    for rel, text in sorted(files.items()):
        path = folder / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(text.encode("utf-8"))


@contextmanager
def staged(out: Path) -> Iterator[Path]:
    """Yield a staging folder beside `out`; on success it replaces `out`, on error it vanishes.

    Everything (writing and compiling) happens in the staging folder, so an existing
    output is untouched until the new one is complete.
    """
    out = Path(out).resolve()
    out.parent.mkdir(parents=True, exist_ok=True)
    stage = Path(tempfile.mkdtemp(prefix=f".{out.name}.new-", dir=out.parent))
    stage.chmod(0o755)  # mkdtemp makes it private; the output is an ordinary folder
    try:
        yield stage
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
    old = None
    if out.exists():
        old = Path(tempfile.mkdtemp(prefix=f".{out.name}.old-", dir=out.parent))
        out.rename(old / "previous")
    stage.rename(out)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
